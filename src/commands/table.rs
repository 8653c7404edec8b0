//! `skysail table`: the design's aerodynamic table shown, exported, plotted,
//! and a CFD campaign checked as `run` would read it.

use super::*;

/// A human-readable description of a table.
pub fn describe_table(t: &AeroTable<f64>) -> String {
    let mut s = String::new();
    let src = match &t.source {
        aero::Source::Builtin => "builtin semi-empirical model".to_string(),
        aero::Source::Imported { path, policy } => format!("{path} (out_of_range = {policy})"),
    };
    s += &format!("source: {src}\n");
    s += &format!(
        "reference density: {} kg/m^3, symmetric: {}\n",
        t.rho_ref_kg_m3, t.symmetric
    );
    for (name, a, deg) in [
        ("beta_a", t.beta, true),
        ("gamma_s", t.gamma, true),
        ("speed", t.speed, false),
    ] {
        let k = if deg {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let u = if deg { "deg" } else { "m/s" };
        s += &format!(
            "{name:>8}: {} points, {:.3} .. {:.3} {u}, step {:.4} {u}\n",
            a.n,
            a.start * k,
            a.end() * k,
            a.step * k
        );
    }
    s += &format!(
        "filled or clamped cells: {:.2} %\n",
        100.0 * t.filled_fraction()
    );
    s
}

/// `skysail table plot`.
pub fn table_plot(scenario: Option<&Path>, out: &Path) -> Result<()> {
    let run = run_or_default(scenario)?;
    // An imported table is drawn with the file's own points over it.
    let points = match &run.plan.table.source {
        aero::Source::Imported { path, .. } => {
            Some(aero::csv::read(Path::new(path))?.wind_points(&run.plan.design))
        }
        aero::Source::Builtin => None,
    };
    let svg =
        report::figures::table(&run.plan.table, points.as_deref()).map_err(|e| Error::Report {
            message: format!("rendering {} failed: {e}", out.display()),
        })?;
    report::files::check_owned_file(out, TABLE_PLOT_SIGNATURE)?;
    let svg = [TABLE_PLOT_SIGNATURE, svg.as_bytes()].concat();
    report::write_atomic(out, &svg)?;
    say!("wrote {}", out.display());
    Ok(())
}

/// The first bytes of a `skysail table plot` figure (an XML comment before
/// the SVG element), by which a later plot knows it may replace the file.
const TABLE_PLOT_SIGNATURE: &[u8] = b"<!-- skysail table plot -->\n";

/// `skysail table show`.
pub fn table_show(scenario: Option<&Path>) -> Result<()> {
    let run = run_or_default(scenario)?;
    let t = &run.plan.table;
    emit(&describe_table(t))?;
    let iv = t.speed.index_of(5.0).unwrap_or(t.speed.n / 2);
    let v = t.speed.value(iv);
    let lookup = t.lookup_at_density(t.rho_ref_kg_m3);
    for gamma_deg in [0.0, t.gamma.end().to_degrees()] {
        say!("\nat speed {v} m/s, sail angle {gamma_deg:.1} deg:");
        say!(
            "{:>10} {:>10} {:>10} {:>10} {:>5}",
            "beta_deg",
            "P1_N",
            "P2_N",
            "M_P_Nm",
            "mask"
        );
        for b in (-180..=180).step_by(30) {
            let r = lookup.table_lookup((b as f64).to_radians(), gamma_deg.to_radians(), v);
            say!(
                "{b:>10} {:>10.3} {:>10.3} {:>10.3} {:>5.2}",
                r[0],
                r[1],
                r[2],
                r[3]
            );
        }
    }
    Ok(())
}

/// `skysail table export`: the design's table in any declared form.
pub fn table_export(a: &crate::cli::ExportArgs) -> Result<()> {
    use crate::model::aero::campaign::{ForceAxes, Form, Values};
    let flag = |flag: &str, value: String, valid: &str| Error::Flag {
        flag: flag.into(),
        value,
        valid: valid.into(),
    };
    let axes = match a.force_axes.as_str() {
        "wind" => ForceAxes::Wind,
        "body" => ForceAxes::Body,
        other => return Err(flag("--force-axes", other.into(), "must be wind or body").into()),
    };
    let positive = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(flag(name, x.to_string(), "must be a positive number").into())
            }
            other => Ok(other),
        }
    };
    let area = positive("--reference-area-m2", a.reference_area_m2)?;
    let length = positive("--reference-length-m", a.reference_length_m)?;
    let values = match (a.values.as_str(), area, length) {
        ("dimensional", None, None) => Values::Dimensional,
        ("dimensional", _, _) => {
            return Err(flag(
                "--values",
                "dimensional".into(),
                "a reference area or length is given: use --values coefficients, or drop them",
            )
            .into())
        }
        ("coefficients", Some(area_m2), Some(length_m)) => {
            Values::Coefficients { area_m2, length_m }
        }
        ("coefficients", _, _) => {
            return Err(flag(
                "--values",
                "coefficients".into(),
                "coefficients need --reference-area-m2 and --reference-length-m",
            )
            .into())
        }
        (other, _, _) => {
            return Err(flag(
                "--values",
                other.into(),
                "must be dimensional or coefficients",
            )
            .into())
        }
    };
    if let Some(d) = a.moment_reference_from_nose_m.filter(|d| !d.is_finite()) {
        return Err(flag(
            "--moment-reference-from-nose-m",
            d.to_string(),
            "must be a finite distance, m",
        )
        .into());
    }
    let form = Form {
        axes,
        values,
        moment_reference_from_nose_m: a.moment_reference_from_nose_m,
    };
    let run = run_or_default(a.scenario.as_deref())?;
    let t = &run.plan.table;
    let lists = [
        ("--beta-deg", &a.beta_deg, -180.0, 180.0),
        ("--gamma-deg", &a.gamma_deg, -180.0, 180.0),
        ("--speed-mps", &a.speed_mps, f64::MIN_POSITIVE, 1e3),
    ];
    for (name, list, lo, hi) in lists {
        for w in list.windows(2) {
            if w[1] <= w[0] {
                return Err(flag(
                    name,
                    format!("{} after {}", w[1], w[0]),
                    "breakpoints must increase strictly",
                )
                .into());
            }
        }
        if let Some(x) = list
            .iter()
            .find(|x| !(x.is_finite() && **x >= lo && **x <= hi))
        {
            return Err(flag(name, x.to_string(), &format!("must be within [{lo}, {hi}]")).into());
        }
    }
    let at =
        (!a.beta_deg.is_empty() || !a.gamma_deg.is_empty() || !a.speed_mps.is_empty()).then(|| {
            let or = |v: &Vec<f64>, axis: &aero::Axis, deg: bool| -> Vec<f64> {
                if v.is_empty() {
                    axis.values()
                        .map(|x| if deg { x.to_degrees() } else { x })
                        .collect()
                } else {
                    v.clone()
                }
            };
            [
                or(&a.beta_deg, &t.beta, true),
                or(&a.gamma_deg, &t.gamma, true),
                or(&a.speed_mps, &t.speed, false),
            ]
        });
    let text = aero::csv::to_string(t, &form, run.plan.design.hull.cg_from_nose_m, at.as_ref());
    report::files::check_owned_file(&a.out, aero::csv::SIGNATURE.as_bytes())?;
    report::write_atomic(&a.out, text.as_bytes())?;
    say!(
        "wrote {} ({} rows, {})",
        a.out.display(),
        text.lines().filter(|l| !l.starts_with('#')).count() - 1,
        aero::csv::describe(&form)
    );
    Ok(())
}

/// `skysail table check`: a file validated, resampled and its resampling
/// error measured, for a scenario's design.
pub fn table_check(a: &crate::cli::CheckArgs) -> Result<()> {
    let run = run_or_default(a.scenario.as_deref())?;
    let mut steps = aero::campaign::ResampleSteps::default();
    for (name, v, slot) in [
        ("--beta-step-deg", a.beta_step_deg, &mut steps.beta_deg),
        ("--gamma-step-deg", a.gamma_step_deg, &mut steps.gamma_deg),
        ("--speed-step-mps", a.speed_step_mps, &mut steps.speed_mps),
    ] {
        if let Some(x) = v {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::Flag {
                    flag: name.into(),
                    value: x.to_string(),
                    valid: "must be a positive step".into(),
                }
                .into());
            }
            *slot = Some(x);
        }
    }
    // The scenario's policy and steps where it reads a campaign, so that
    // `table check` accepts exactly the tables `run` accepts.
    let policy = match &run.table_spec {
        aero::TableSpec::Csv {
            policy, steps: s, ..
        } => {
            for (slot, given) in [
                (&mut steps.beta_deg, s.beta_deg),
                (&mut steps.gamma_deg, s.gamma_deg),
                (&mut steps.speed_mps, s.speed_mps),
            ] {
                if slot.is_none() {
                    *slot = given;
                }
            }
            *policy
        }
        aero::TableSpec::Builtin(_) => aero::OutOfRange::Fill,
    };
    let campaign = aero::csv::read(&a.file)?;
    let (t, r) = campaign.to_table(&run.plan.design, policy, &steps)?;
    let table = describe_table(&t);
    // The table the engine would fly: grown to the full circle by the policy.
    aero::extend(&run.plan.design, t, policy, &a.file.display().to_string())?;
    say!("{}: valid table", a.file.display());
    say!("form: {}", aero::csv::describe(&campaign.form));
    emit(&describe_resampling(&r))?;
    emit(&table)?;
    Ok(())
}

/// What resampling did and its error at the file's rows.
pub fn describe_resampling(r: &aero::campaign::Resampling) -> String {
    let mut s = String::new();
    for (k, (name, unit)) in [("beta_a", "deg"), ("gamma_s", "deg"), ("speed", "m/s")]
        .iter()
        .enumerate()
    {
        let b = &r.breakpoints[k];
        s += &format!(
            "{name:>8}: {} breakpoints {} .. {} {unit}, resampled every {} {unit}{}\n",
            b.len(),
            aero::campaign::fmt(b[0]),
            aero::campaign::fmt(b[b.len() - 1]),
            aero::campaign::fmt(r.steps[k]),
            if r.exact[k] {
                " (every breakpoint on the grid)"
            } else {
                " (breakpoints between grid points: not exact there)"
            }
        );
    }
    s += &format!(
        "missing combinations: {} interpolated inside the campaign, {} outside it (out-of-range policy); marked\n",
        r.interpolated, r.outside
    );
    s += &format!(
        "resampling error at the file's {} rows (engine lookup - file): P1 max {:.3e} N, RMS {:.3e} N; P2 max {:.3e} N, RMS {:.3e} N; M_P max {:.3e} N m, RMS {:.3e} N m\n",
        r.rows, r.max_abs[0], r.rms[0], r.max_abs[1], r.rms[1], r.max_abs[2], r.rms[2]
    );
    s
}
