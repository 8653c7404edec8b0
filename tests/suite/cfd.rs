//! CFD campaigns in: non-uniform breakpoints resampled exactly at the
//! breakpoints and within the linear-interpolation bound between them,
//! every declared form round-tripping to the engine's table, the moment
//! transfer against a hand computation, and a campaign from the built-in
//! model flying like the built-in table.

use crate::SMALL;
use skysail::engine::cpu::CpuEngine;
use skysail::engine::Engine;
use skysail::model::aero::campaign::{ForceAxes, Form, Values};
use skysail::model::aero::{self, csv, GridSpec, OutOfRange};
use skysail::model::design::Design;
use skysail::model::flight::Outcome;
use skysail::model::wind::philox;
use skysail::scenario::{self, Overrides};

const BETAS: [f64; 11] = [
    -30.0, -20.0, -10.0, -5.0, -2.5, 0.0, 2.5, 5.0, 10.0, 20.0, 30.0,
];
const GAMMAS: [f64; 7] = [-15.0, -10.0, -5.0, 0.0, 5.0, 10.0, 15.0];
const SPEEDS: [f64; 4] = [2.5, 5.0, 7.5, 10.0];

/// A smooth field in wind axes about G: each channel C(beta, gamma) V^2.
fn field(b: f64, g: f64, v: f64) -> [f64; 3] {
    let (b, g) = (b.to_radians(), g.to_radians());
    let v2 = v * v;
    [
        v2 * (1.2 - b.cos() * (1.0 + 0.5 * g.sin())),
        v2 * (b.sin() + 0.3 * g.sin()),
        v2 * 2.0 * (2.0 * b).sin() * (1.0 - 0.2 * g.cos()),
    ]
}

fn campaign_text(betas: &[f64]) -> String {
    let mut s =
        String::from("# rho_ref_kg_m3 = 1.225\nbeta_a_deg,gamma_s_deg,speed_mps,p1_n,p2_n,mp_nm\n");
    // Rows in no particular order: speed fastest.
    for &b in betas {
        for &g in &GAMMAS {
            for &v in &SPEEDS {
                let f = field(b, g, v);
                s += &format!("{b},{g},{v},{},{},{}\n", f[0], f[1], f[2]);
            }
        }
    }
    s
}

#[test]
fn non_uniform_breakpoints_resample_exactly_at_them_and_within_the_bound_between() {
    let d = Design::reference();
    let c = csv::parse(&campaign_text(&BETAS), "field.csv").unwrap();
    let (t, r) = c
        .to_table(&d, OutOfRange::Error, &Default::default())
        .unwrap();
    assert_eq!(r.exact, [true; 3]);
    assert_eq!((r.steps[0], r.steps[1]), (2.5, 5.0));
    assert!(r.steps[2] <= aero::campaign::MAX_SPEED_STEP_MPS);
    assert_eq!((r.interpolated, r.outside, r.rows), (0, 0, 11 * 7 * 4));
    for k in 0..3 {
        assert!(
            r.max_abs[k] < 1e-10,
            "channel {k}: {:e} at a breakpoint",
            r.max_abs[k]
        );
    }
    // Between breakpoints: the bound of linear interpolation, h^2 / 8 times
    // the largest second derivative, per axis (hull angle on 10 deg
    // intervals, sail angle on 5 deg; the V^2 law is exact between speeds,
    // and the engine's linear step between resampled speeds adds
    // h_v^2 / 8 x 2 C).
    let (hb, hg, hv) = (10f64.to_radians(), 5f64.to_radians(), r.steps[2]);
    // Largest |d2/db2|, |d2/dg2| of C and largest |C| over the domain, per channel.
    let c_bb = [1.5, 1.0, 8.0 * 0.8];
    let c_gg = [
        0.5 * 15f64.to_radians().sin(),
        0.3 * 15f64.to_radians().sin(),
        2.0 * 2.0 * 0.2,
    ];
    let c_max = [1.2, 1.0 + 0.3 * 15f64.to_radians().sin(), 2.0 * 1.2];
    let lookup = t.lookup_at_density(1.225);
    let key = philox::key_for_seed(3);
    for i in 0..4000 {
        let u = philox::draw(key, i, 5, 0).map(philox::uniform01);
        let (b, g, v) = (-30.0 + 60.0 * u[0], -15.0 + 30.0 * u[1], 2.5 + 7.5 * u[2]);
        let got = lookup.table_lookup(b.to_radians(), g.to_radians(), v);
        let want = field(b, g, v);
        for k in 0..3 {
            let bound = v * v * (hb * hb / 8.0 * c_bb[k] + hg * hg / 8.0 * c_gg[k])
                + hv * hv / 8.0 * 2.0 * c_max[k];
            assert!(
                (got[k] - want[k]).abs() <= bound * 1.001,
                "channel {k} at ({b}, {g}, {v}): {} vs {}, bound {bound}",
                got[k],
                want[k]
            );
        }
    }
    // Breakpoints the uniform grid cannot hit: reported as not exact, with
    // the error measured at the file's rows.
    let odd = [-30.0, -17.3, -4.1, 0.0, 6.2, 30.0];
    let c = csv::parse(&campaign_text(&odd), "odd.csv").unwrap();
    let (_, r) = c
        .to_table(&d, OutOfRange::Error, &Default::default())
        .unwrap();
    assert!(!r.exact[0] && r.exact[1]);
    assert!(r.max_abs[0] > 1e-6 && r.rms[0] <= r.max_abs[0]);
}

#[test]
fn every_form_round_trips_to_the_engines_table() {
    let d = Design::reference();
    let t = aero::builtin_table(&d, 1.225, &GridSpec::default());
    let scale = t
        .cells
        .iter()
        .flat_map(|c| [c[0].abs(), c[1].abs(), c[2].abs()])
        .fold(0.0, f64::max);
    for axes in [ForceAxes::Wind, ForceAxes::Body] {
        for values in [
            Values::Dimensional,
            Values::Coefficients {
                area_m2: 14.72,
                length_m: 12.0,
            },
        ] {
            for moment in [None, Some(0.0), Some(8.3)] {
                let form = Form {
                    axes,
                    values,
                    moment_reference_from_nose_m: moment,
                };
                let text = csv::to_string(&t, &form, d.hull.cg_from_nose_m, None);
                let c = csv::parse(&text, "form.csv").unwrap();
                assert_eq!(c.form, form);
                let (back, r) = c
                    .to_table(&d, OutOfRange::Error, &Default::default())
                    .unwrap();
                assert_eq!(
                    (back.beta.n, back.gamma.n, back.speed.n),
                    (t.beta.n, t.gamma.n, t.speed.n)
                );
                assert_eq!(r.exact, [true; 3]);
                let worst = t
                    .cells
                    .iter()
                    .zip(&back.cells)
                    .flat_map(|(a, b)| (0..3).map(move |k| (a[k] - b[k]).abs()))
                    .fold(0.0, f64::max);
                assert!(
                    worst <= 1e-12 * scale,
                    "{form:?}: {worst:e} N (scale {scale:e})"
                );
            }
        }
    }
}

#[test]
fn moments_about_the_nose_are_carried_to_g() {
    let mut d = Design::reference();
    d.hull.cg_from_nose_m = 5.75;
    let rows = |fx: f64, fy: f64, m: f64| {
        let mut s = String::new();
        for b in [0.0, 90.0] {
            for g in [0.0, 10.0] {
                for v in [2.0, 4.0] {
                    s += &format!("{b},{g},{v},{fx},{fy},{m}\n");
                }
            }
        }
        s
    };
    let at = |text: String| {
        let c = csv::parse(&text, "hand.csv").unwrap();
        c.to_table(&d, OutOfRange::Error, &Default::default())
            .unwrap()
            .0
    };
    // A side force of 10 N at the nose, 5.75 m ahead of G: 57.5 N m about G
    // (counter-clockwise, nose to the left).
    let t = at(format!("# rho_ref_kg_m3 = 1.225\n# force_axes = body\n# moment_reference_from_nose_m = 0\nbeta_a_deg,gamma_s_deg,speed_mps,fx_n,fy_n,mp_nm\n{}", rows(0.0, 10.0, 0.0)));
    let nose_on = t.cell(0, 0, 0);
    assert!((nose_on[2] - 57.5).abs() < 1e-12, "{nose_on:?}");
    // At beta = 0 the nose points into the wind: the body's left is the
    // flow's right, so P2 = -Fy, P1 = -Fx.
    assert!((nose_on[0] - 0.0).abs() < 1e-12 && (nose_on[1] + 10.0).abs() < 1e-12);
    // At beta = 90 deg the body's left is downstream: P1 = Fy.
    let broadside = t.cell(t.beta.index_of(90f64.to_radians()).unwrap(), 0, 0);
    assert!((broadside[0] - 10.0).abs() < 1e-12 && broadside[1].abs() < 1e-12);
    // About a point 8 m aft of the nose, 2.25 m behind G: -22.5 N m.
    let t = at(format!("# rho_ref_kg_m3 = 1.225\n# force_axes = body\n# moment_reference_from_nose_m = 8\nbeta_a_deg,gamma_s_deg,speed_mps,fx_n,fy_n,mp_nm\n{}", rows(0.0, 10.0, 1.0)));
    let iv = t.speed.index_of(4.0).unwrap();
    assert!((t.cell(0, 0, iv)[2] - (1.0 - 22.5)).abs() < 1e-12);
    // Coefficients: q = rho V^2 / 2 = 2.45 Pa at 2 m/s; S = 2 m^2, L = 3 m.
    let t = at(format!("# rho_ref_kg_m3 = 1.225\n# force_axes = body\n# values = coefficients\n# reference_area_m2 = 2\n# reference_length_m = 3\nbeta_a_deg,gamma_s_deg,speed_mps,c_x,c_y,c_n\n{}", rows(0.0, 1.0, 0.5)));
    let c = t.cell(0, 0, 0);
    assert!(
        (c[1] + 4.9).abs() < 1e-12 && (c[2] - 0.5 * 2.45 * 2.0 * 3.0).abs() < 1e-12,
        "{c:?}"
    );
}

/// (outcome, energy) per trajectory of `scenario_text` flown on the CPU.
fn fly(text: &str, base: &std::path::Path) -> Vec<(Outcome, f64)> {
    let run = scenario::from_str(text, "cfd.toml", base, &Overrides::default()).unwrap();
    CpuEngine::default()
        .run(&run.plan, 0, &|_| {})
        .unwrap()
        .results
        .iter()
        .map(|r| (r.outcome, r.energy_j))
        .collect()
}

#[test]
fn a_campaign_of_the_builtin_model_flies_like_the_builtin_table() {
    let d = Design::reference();
    let t = aero::builtin_table(&d, 1.225, &GridSpec::default());
    let dir = tempfile::tempdir().unwrap();
    // The whole built-in grid as body-axis coefficients about the nose:
    // the same table, so the same flights.
    let form = Form {
        axes: ForceAxes::Body,
        values: Values::Coefficients {
            area_m2: 14.72,
            length_m: 12.0,
        },
        moment_reference_from_nose_m: Some(0.0),
    };
    std::fs::write(
        dir.path().join("full.csv"),
        csv::to_string(&t, &form, d.hull.cg_from_nose_m, None),
    )
    .unwrap();
    let builtin = fly(SMALL, dir.path());
    let full = fly(
        &format!("{SMALL}\n[aero]\nsource = \"full.csv\"\n"),
        dir.path(),
    );
    assert_eq!(builtin, full);
    // The bundled campaign (the paper's ranges at non-uniform breakpoints,
    // four combinations missing, the rest filled from the model): the
    // crop survey's per-trajectory energy within 2 % at the median and the
    // completions within 3 %.
    let root = crate::root().join("scenarios");
    let crop = std::fs::read_to_string(root.join("crop-survey.toml"))
        .unwrap()
        .replace("trajectories = 1000", "trajectories = 200");
    let campaign = std::fs::read_to_string(root.join("cfd-example/scenario.toml"))
        .unwrap()
        .replace("trajectories = 1000", "trajectories = 200");
    let a = fly(&crop, &root);
    let b = fly(&campaign, &root.join("cfd-example"));
    let done = |x: &[(Outcome, f64)]| x.iter().filter(|r| r.0 == Outcome::Completed).count() as i64;
    assert!(
        (done(&a) - done(&b)).abs() <= 6,
        "{} vs {} completed",
        done(&a),
        done(&b)
    );
    let mut d: Vec<f64> = a
        .iter()
        .zip(&b)
        .filter(|(x, y)| x.0 == Outcome::Completed && y.0 == Outcome::Completed)
        .map(|(x, y)| (x.1 - y.1).abs() / x.1)
        .collect();
    d.sort_by(f64::total_cmp);
    let median = d[d.len() / 2];
    eprintln!("bundled campaign vs built-in: median per-trajectory energy difference {median:.2e}, p90 {:.2e}", d[d.len() * 9 / 10]);
    assert!(median < 0.02, "median {median}");
}
