//! A trajectory is the same whatever the thread count, chunking or run.

use crate::{skysail, SMALL};
use skysail::engine::cpu::CpuEngine;
use skysail::engine::{Engine, Precision};
use skysail::scenario::{self, Overrides};
use std::path::Path;

fn run_csv(dir: &Path, threads: &str) -> String {
    let scenario = dir.join("small.toml");
    std::fs::write(&scenario, SMALL).unwrap();
    let out = dir.join(format!("out-{threads}"));
    let status = skysail()
        .args([
            "run",
            scenario.to_str().unwrap(),
            "--quiet",
            "--threads",
            threads,
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    std::fs::read_to_string(out.join("trajectories.csv")).unwrap()
}

#[test]
fn identical_csv_for_one_and_two_threads_and_repeated_runs() {
    let dir = tempfile::tempdir().unwrap();
    let one = run_csv(dir.path(), "1");
    let two = run_csv(dir.path(), "2");
    let again = run_csv(dir.path(), "2");
    assert_eq!(one.lines().count(), 65);
    assert_eq!(one, two);
    assert_eq!(two, again);
}

#[test]
fn chunk_size_does_not_change_results() {
    let run =
        scenario::from_str(SMALL, "small.toml", Path::new("."), &Overrides::default()).unwrap();
    let base = CpuEngine {
        threads: Some(2),
        precision: Precision::F32,
        chunk: 1,
        ..Default::default()
    };
    let a = base.run(&run.plan, 2, &|_| {}).unwrap();
    let b = CpuEngine { chunk: 17, ..base }
        .run(&run.plan, 2, &|_| {})
        .unwrap();
    assert_eq!(a.results, b.results);
    assert_eq!(a.traces, b.traces);
}

#[test]
fn f32_stays_close_to_the_f64_reference() {
    let run =
        scenario::from_str(SMALL, "small.toml", Path::new("."), &Overrides::default()).unwrap();
    let f32_run = CpuEngine::default().run(&run.plan, 0, &|_| {}).unwrap();
    let f64_run = CpuEngine {
        precision: Precision::F64,
        ..Default::default()
    }
    .run(&run.plan, 0, &|_| {})
    .unwrap();
    let mean = |r: &[skysail::model::flight::FlightResult],
                f: fn(&skysail::model::flight::FlightResult) -> f64| {
        r.iter().map(f).sum::<f64>() / r.len() as f64
    };
    let e32 = mean(&f32_run.results, |r| r.energy_j);
    let e64 = mean(&f64_run.results, |r| r.energy_j);
    assert!(
        (e32 / e64 - 1.0).abs() < 0.02,
        "mean energy f32 {e32} vs f64 {e64}"
    );
    let x32 = mean(&f32_run.results, |r| r.rms_cross_track_m);
    let x64 = mean(&f64_run.results, |r| r.rms_cross_track_m);
    assert!(
        (x32 - x64).abs() < 0.05 * x64 + 0.05,
        "mean RMS cross-track f32 {x32} vs f64 {x64}"
    );
}

#[test]
fn a_survey_far_from_the_origin_flies_like_one_at_it_in_f32() {
    // Both engines integrate in the path's local frame, so moving the
    // survey 1.4e6 m away leaves every f32 result as it was (before, the
    // RMS cross-track error rose by 18 % there).
    use skysail::engine::cpu::CpuEngine;
    use skysail::engine::{Engine, Precision};
    use skysail::scenario::{self, Overrides};
    let text = std::fs::read_to_string(crate::root().join("scenarios/crop-survey.toml")).unwrap();
    let moved = text.replace("origin_m = [0.0, 0.0]", "origin_m = [1000000.0, 1000000.0]");
    assert_ne!(text, moved);
    let fly = |t: &str| {
        let run = scenario::from_str(
            t,
            "crop-survey.toml",
            &crate::root().join("scenarios"),
            &Overrides {
                trajectories: Some(24),
                ..Default::default()
            },
        )
        .unwrap();
        let engine = CpuEngine {
            precision: Precision::F32,
            ..Default::default()
        };
        engine.run(&run.plan, 1, &|_| {}).unwrap()
    };
    let (a, b) = (fly(&text), fly(&moved));
    for (x, y) in a.results.iter().zip(&b.results) {
        assert_eq!(x.outcome, y.outcome, "trajectory {}", x.id);
        for (name, u, v) in [
            ("energy_j", x.energy_j, y.energy_j),
            (
                "rms_cross_track_m",
                x.rms_cross_track_m,
                y.rms_cross_track_m,
            ),
            (
                "max_cross_track_m",
                x.max_cross_track_m,
                y.max_cross_track_m,
            ),
            ("distance_flown_m", x.distance_flown_m, y.distance_flown_m),
        ] {
            assert_eq!(u, v, "trajectory {} {name}", x.id);
        }
    }
    // Traces are written in the global frame.
    let (ta, tb) = (&a.traces[0].1, &b.traces[0].1);
    assert!((tb[100].x_m - ta[100].x_m - 1e6).abs() < 1e-6);
    assert!((tb[100].y_m - ta[100].y_m - 1e6).abs() < 1e-6);
}
