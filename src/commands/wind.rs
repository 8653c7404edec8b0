//! `skysail wind`: the sampled wind histories as the engines see them, and a
//! record's statistics fitted to a parametric climate.

use super::*;

/// `skysail wind`: the sampled wind histories, exactly as the engines see them.
pub fn wind(
    scenario: &Path,
    trajectories: u32,
    out: &Path,
    stride: u32,
    seed: Option<u64>,
) -> Result<()> {
    if trajectories == 0 || stride == 0 {
        let (flag, v) = if trajectories == 0 {
            ("--trajectories", trajectories)
        } else {
            ("--stride", stride)
        };
        return Err(Error::Flag {
            flag: flag.into(),
            value: v.to_string(),
            valid: "must be at least 1".into(),
        }
        .into());
    }
    let run = scenario::load(
        scenario,
        &Overrides {
            trajectories: Some(trajectories),
            seed,
            ..Default::default()
        },
    )?;
    let plan = &run.plan;
    let key = plan.key();
    let dt = plan.mission.step_s;
    let record = plan
        .climate
        .measured
        .as_ref()
        .map_or_else(Vec::new, |m| record_points::<f64>(m));
    let rows = trajectories as f64 * (plan.steps() / stride + 1) as f64;
    let estimate = rows * WIND_ROW_BYTES;
    if estimate > GIB {
        note!(
            "writing about {:.1} GiB to {} ({rows:.3e} rows); --stride or fewer --trajectories make it smaller",
            estimate / GIB,
            out.display()
        );
    }
    report::files::check_owned_file(out, WIND_SAMPLE_HEADER)?;
    // Streamed row by row: memory stays bounded whatever the count.
    report::files::write_atomic_with(out, |w| {
        w.write_all(WIND_SAMPLE_HEADER)?;
        for id in 0..trajectories {
            let p = WindParams::<f64>::new(&trajectory_wind(plan, id), dt);
            let mut s = wind_init(&p, key, id, plan.vertical.is_some());
            let mut j = p.record_start;
            for k in 0..=plan.steps() {
                if k > 0 {
                    s = wind_step(&p, &s, key, id, k, plan.vertical.is_some());
                }
                let mean = mean_wind(&p, 0, &record, &mut j, k);
                if k % stride == 0 {
                    let v = wind_vector(&p, &s, mean);
                    writeln!(
                        w,
                        "{:.3},{id},{},{},{},{}",
                        k as f64 * dt,
                        v.x,
                        v.y,
                        v.norm(),
                        from_deg(v)
                    )?;
                }
            }
        }
        Ok(())
    })?;
    say!(
        "wrote {} ({trajectories} {}, {} s each)",
        out.display(),
        if trajectories == 1 {
            "trajectory"
        } else {
            "trajectories"
        },
        plan.mission.duration_s
    );
    Ok(())
}

/// The header of `skysail wind sample`'s file, also its signature.
const WIND_SAMPLE_HEADER: &[u8] =
    b"t_s,trajectory,wind_east_mps,wind_north_mps,speed_mps,from_deg\n";

/// Bytes of one row of `skysail wind sample` (about: the times, id and four
/// numbers printed in full), for the size said before a large file.
const WIND_ROW_BYTES: f64 = 90.0;

/// `skysail wind fit`: a record's wind-atlas statistics and the equivalent
/// parametric climate.
pub fn wind_fit(a: &crate::cli::FitArgs) -> Result<()> {
    use crate::model::wind::measured::{
        Shear, Window, DEFAULT_ROUGHNESS_M, MAX_HEIGHT_M, ROUGHNESS_RANGE_M, SHEAR_EXPONENT_RANGE,
    };
    use crate::model::wind::record::{self, Format, ReadOptions};
    let flag = |flag: &str, value: String, valid: &str| Error::Flag {
        flag: flag.into(),
        value,
        valid: valid.into(),
    };
    let format = match a.format.as_deref() {
        None => None,
        Some("csv") => Some(Format::Csv),
        Some("epw") => Some(Format::Epw),
        Some(other) => return Err(flag("--format", other.into(), "must be csv or epw").into()),
    };
    let inside = |v: f64, r: (f64, f64)| v.is_finite() && (r.0..=r.1).contains(&v);
    let shear = match (a.roughness, a.shear_exponent) {
        (Some(z0), _) if !inside(z0, ROUGHNESS_RANGE_M) => {
            let valid = format!(
                "must be in [{}, {}] m",
                ROUGHNESS_RANGE_M.0, ROUGHNESS_RANGE_M.1
            );
            return Err(flag("--roughness", z0.to_string(), &valid).into());
        }
        (Some(z0), _) => Shear::Log { roughness_m: z0 },
        (None, Some(e)) if !inside(e, SHEAR_EXPONENT_RANGE) => {
            let valid = format!(
                "must be in [{}, {}]",
                SHEAR_EXPONENT_RANGE.0, SHEAR_EXPONENT_RANGE.1
            );
            return Err(flag("--shear-exponent", e.to_string(), &valid).into());
        }
        (None, Some(e)) => Shear::Power { exponent: e },
        (None, None) => Shear::Log {
            roughness_m: DEFAULT_ROUGHNESS_M,
        },
    };
    let lo = shear.min_height_m();
    for (name, v) in [("--height", a.height), ("--altitude", a.altitude)] {
        if !inside(v, (lo, MAX_HEIGHT_M)) {
            let valid = format!("must be in [{lo}, {MAX_HEIGHT_M}] m");
            return Err(flag(name, v.to_string(), &valid).into());
        }
    }
    if !(a.calm_below.is_finite() && (0.0..=5.0).contains(&a.calm_below)) {
        return Err(flag(
            "--calm-below",
            a.calm_below.to_string(),
            "must be in [0, 5] m/s",
        )
        .into());
    }
    let bare_key = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    };
    if !a.under.split('.').all(bare_key) {
        return Err(flag(
            "--under",
            a.under.clone(),
            "must be a dotted TOML table name such as wind or axis.options.fitted",
        )
        .into());
    }
    let window = Window::parse(a.months.as_deref(), a.hours.as_deref()).map_err(|(f, why)| {
        let v = if f == "months" { &a.months } else { &a.hours };
        flag(&format!("--{f}"), v.clone().unwrap_or_default(), &why)
    })?;
    let rec = record::read(
        &a.file,
        &a.file.display().to_string(),
        format,
        &ReadOptions {
            bridge_gap_s: None,
            record_start: a.record_start.clone(),
        },
    )?;
    if !window.is_all() && !rec.calendar {
        return Err(flag(
            if a.months.is_some() { "--months" } else { "--hours" },
            a.months.clone().or(a.hours.clone()).unwrap_or_default(),
            &format!(
                "{} gives times in seconds without a calendar; give --record-start to select months or hours",
                a.file.display()
            ),
        )
        .into());
    }
    let fit =
        crate::model::wind::fit::fit(&rec, &window, a.calm_below, a.height, a.altitude, shear)
            .map_err(|m| Error::record(a.file.display().to_string(), m))?;
    let block = fit.toml(&a.under);
    if a.json {
        say!(
            "{}",
            serde_json::to_string_pretty(&fit).expect("fit serialises")
        );
    } else {
        say!("{}\n{block}", fit.text());
    }
    if let Some(out) = &a.out {
        report::files::check_owned_file(out, crate::model::wind::fit::SIGNATURE.as_bytes())?;
        report::write_atomic(out, block.as_bytes())?;
        note!("wrote {}", out.display());
    }
    Ok(())
}
