//! Table export, import, policies and the fallback count.

use crate::SMALL;
use skysail::engine::cpu::CpuEngine;
use skysail::engine::Engine;
use skysail::model::aero::{self, csv, GridSpec, OutOfRange};
use skysail::model::design::Design;
use skysail::scenario::{self, Overrides};

/// A table file as the engines' table for `d` (no extension).
fn import(text: &str, file: &str, d: &Design) -> aero::AeroTable<f64> {
    csv::parse(text, file)
        .unwrap()
        .to_table(d, OutOfRange::Fill, &Default::default())
        .unwrap()
        .0
}

#[test]
fn export_then_import_round_trips() {
    let d = Design::reference();
    let t = aero::builtin_table(&d, 1.225, &GridSpec::default());
    let text = csv::to_string(&t, &Default::default(), d.hull.cg_from_nose_m, None);
    let back = import(&text, "roundtrip.csv", &d);
    assert_eq!(
        (back.beta, back.gamma, back.speed),
        (t.beta, t.gamma, t.speed)
    );
    assert!(back.symmetric);
    for (a, b) in t.cells.iter().zip(&back.cells) {
        for k in 0..3 {
            assert!((a[k] - b[k]).abs() <= 1e-12 * a[k].abs().max(1.0));
        }
    }
}

/// The paper's CFD range: hull angle -30..30, sail -15..15, 2.5..10 m/s.
fn partial_table_text() -> String {
    let d = Design::reference();
    let full = aero::builtin_table(&d, 1.225, &GridSpec::default());
    let m = aero::SemiEmpirical::new(&d);
    let mut s = String::from("# rho_ref_kg_m3 = 1.225\n# symmetric = true\nbeta_a_deg,gamma_s_deg,speed_mps,p1_n,p2_n,mp_nm\n");
    let _ = full;
    for v in [2.5, 5.0, 7.5, 10.0] {
        for g in (-15..=15).step_by(5) {
            for b in (-30..=30).step_by(5) {
                let [p1, p2, mp] =
                    m.eval((b as f64).to_radians(), (g as f64).to_radians(), v, 1.225);
                s += &format!("{b},{g},{v},{p1},{p2},{mp}\n");
            }
        }
    }
    s
}

#[test]
fn partial_table_is_filled_clamped_or_refused() {
    let d = Design::reference();
    let partial = import(&partial_table_text(), "cfd.csv", &d);
    let filled = aero::extend(&d, partial.clone(), OutOfRange::Fill, "cfd.csv").unwrap();
    assert!((filled.beta.start + std::f64::consts::PI).abs() < 1e-9);
    let f = filled.filled_fraction();
    assert!(f > 0.5 && f < 1.0, "filled fraction {f}");
    // Inside the imported range the file's values are kept and unmasked.
    let ib = filled.beta.index_of(0.0).unwrap();
    let ig = filled.gamma.index_of(0.0).unwrap();
    assert_eq!(filled.cell(ib, ig, 1)[3], 0.0);
    assert_eq!(filled.cell(ib, ig, 1)[0], partial.cell(6, 3, 1)[0]);
    // Outside, fill uses the model and clamp holds the edge.
    let far = filled.beta.index_of(90f64.to_radians()).unwrap();
    assert_eq!(filled.cell(far, ig, 1)[3], 1.0);
    let clamped = aero::extend(&d, partial.clone(), OutOfRange::Clamp, "cfd.csv").unwrap();
    let edge = partial.cell(partial.beta.n - 1, 3, 1);
    assert_eq!(clamped.cell(far, ig, 1)[..3], edge[..3]);
    let err = aero::extend(&d, partial, OutOfRange::Error, "cfd.csv")
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("cfd.csv") && err.contains("-180..180"),
        "{err}"
    );
}

#[test]
fn fallback_fraction_is_counted_in_runs() {
    let dir = tempfile::tempdir().unwrap();
    std::fs::write(dir.path().join("cfd.csv"), partial_table_text()).unwrap();
    let with_table = format!("{SMALL}\n[aero]\nsource = \"cfd.csv\"\nout_of_range = \"fill\"\n");
    let run = scenario::from_str(&with_table, "t.toml", dir.path(), &Overrides::default()).unwrap();
    let out = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
    let mean: f64 = out
        .results
        .iter()
        .map(|r| r.table_fallback_frac)
        .sum::<f64>()
        / out.results.len() as f64;
    assert!(mean > 0.0 && mean <= 1.0, "mean fallback fraction {mean}");
    let builtin = scenario::from_str(SMALL, "s.toml", dir.path(), &Overrides::default()).unwrap();
    let out = CpuEngine::default().run(&builtin.plan, 0, &|_| {}).unwrap();
    assert!(out.results.iter().all(|r| r.table_fallback_frac == 0.0));
}

#[test]
fn sail_scale_zero_removes_the_sail() {
    let mut d = Design::reference();
    d.sails.count = 0;
    let bare = aero::builtin_table(&d, 1.225, &GridSpec::default());
    let ig = bare.gamma.index_of(0.0).unwrap();
    let iv = bare.speed.index_of(5.0).unwrap();
    let ib = bare.beta.index_of(0.0).unwrap();
    let top = bare.gamma.n - 1;
    assert_eq!(bare.cell(ib, ig, iv), bare.cell(ib, top, iv));
}
