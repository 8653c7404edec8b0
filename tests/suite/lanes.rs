//! The lane CPU engine against the scalar reference: the same bits for
//! every trajectory and trace, whatever the lanes' trajectories end at.

use skysail::engine::cpu::{CpuEngine, Isa};
use skysail::engine::{Engine, Precision, RunOutput};
use skysail::scenario::{self, Overrides};
use std::path::Path;

/// A bundled scenario shortened to 600 s (so that lanes end at different
/// steps: completed, timed out, blown off) with `n` trajectories, 3 traced.
fn bundled(name: &str, n: u32) -> skysail::scenario::Run {
    let text = std::fs::read_to_string(crate::root().join(format!("scenarios/{name}.toml")))
        .unwrap()
        .replace("duration_s = 1200.0", "duration_s = 600.0");
    scenario::from_str(
        &text,
        &format!("{name}.toml"),
        Path::new("."),
        &Overrides {
            trajectories: Some(n),
            ..Default::default()
        },
    )
    .unwrap()
}

/// The instruction sets this CPU runs the lane engine on (the baseline
/// always, AVX2 where the CPU has it).
fn isas() -> Vec<Isa> {
    let mut v = vec![Isa::Baseline];
    if Isa::detect() == Isa::Avx2 {
        v.push(Isa::Avx2);
    }
    v
}

fn fly(run: &scenario::Run, precision: Precision, lanes: bool, threads: usize) -> RunOutput {
    fly_on(run, precision, lanes, threads, None)
}

fn fly_on(
    run: &scenario::Run,
    precision: Precision,
    lanes: bool,
    threads: usize,
    isa: Option<Isa>,
) -> RunOutput {
    CpuEngine {
        threads: Some(threads),
        precision,
        lanes,
        isa,
        ..Default::default()
    }
    .run(&run.plan, 3, &|_| {})
    .unwrap()
}

/// Every field of every result and trace row, as text (NaN and -0 kept).
fn bits(out: &RunOutput) -> (String, String) {
    (format!("{:?}", out.results), format!("{:?}", out.traces))
}

#[test]
fn the_lane_engine_writes_the_scalar_engines_bits() {
    for name in [
        "crop-survey",
        "forest-transect",
        "tethered-sweep",
        "towed-survey",
    ] {
        let run = bundled(name, 40);
        for precision in [Precision::F32, Precision::F64] {
            let scalar = fly(&run, precision, false, 2);
            // Lanes end at different steps and are refilled.
            let mut ends: Vec<u64> = scalar
                .results
                .iter()
                .map(|r| r.flight_time_s.to_bits())
                .collect();
            ends.sort();
            ends.dedup();
            assert!(ends.len() > 5, "{name}: trajectories end at {ends:?}");
            assert_eq!(scalar.traces.len(), 3);
            for isa in isas() {
                let lanes = fly_on(&run, precision, true, 2, Some(isa));
                let (a, b) = (bits(&scalar), bits(&lanes));
                assert!(a.0 == b.0, "{name} {precision:?} {isa:?}: results differ");
                assert!(a.1 == b.1, "{name} {precision:?} {isa:?}: traces differ");
            }
        }
    }
}

#[test]
fn the_lane_engine_writes_the_scalar_engines_bits_in_every_mode() {
    // The tethered sweep flown with the sail alone and with the engines
    // alone (the allocation's single-candidate and engines-off paths).
    for mode in ["sail", "engines"] {
        let mut run = bundled("tethered-sweep", 24);
        run.plan.gains.mode = match mode {
            "sail" => skysail::model::control::Mode::Sail,
            _ => skysail::model::control::Mode::Engines,
        };
        let scalar = bits(&fly(&run, Precision::F32, false, 2));
        for isa in isas() {
            let lanes = bits(&fly_on(&run, Precision::F32, true, 2, Some(isa)));
            assert!(scalar == lanes, "{mode} {isa:?}: results differ");
        }
    }
}

#[test]
fn the_lane_engine_does_not_depend_on_the_thread_count() {
    let run = bundled("crop-survey", 100);
    let one = bits(&fly(&run, Precision::F32, true, 1));
    let two = bits(&fly(&run, Precision::F32, true, 2));
    let three = bits(&fly(&run, Precision::F32, true, 3));
    assert!(one == two && two == three);
}

#[test]
fn bench_compares_the_cpu_engines_in_one_invocation() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), crate::SMALL).unwrap();
    let out = crate::skysail()
        .current_dir(tmp.path())
        .args([
            "bench",
            "s.toml",
            "--compare",
            "cpu-scalar,cpu",
            "--rounds",
            "2",
            "--trajectories",
            "16",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
    let j: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    let e = j["engines"].as_array().unwrap();
    assert_eq!(e.len(), 2);
    assert!(e[0]["engine"].as_str().unwrap().contains("scalar"));
    assert!(e[1]["engine"].as_str().unwrap().contains(" lanes "));
    assert_eq!(e[0]["traj_steps_per_s"].as_array().unwrap().len(), 2);
    // The same trajectories flown: the same steps integrated.
    assert_eq!(e[0]["integrated_steps"], e[1]["integrated_steps"]);
    assert_eq!(e[0]["against_first"].as_f64(), Some(1.0));
}
