//! Output folders: one transaction per run, a lock against a second run,
//! no stale files, and names that stay inside the folder the user named.

use crate::{quiet_cpu, skysail, snapshot, SMALL};
use std::path::Path;

fn scenario(dir: &Path, extra: &str) -> std::path::PathBuf {
    let p = dir.join("s.toml");
    std::fs::write(&p, format!("{SMALL}\n{extra}")).unwrap();
    p
}

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    skysail()
        .current_dir(dir)
        .args(["run", "s.toml", "--quiet", "--backend", "cpu"])
        .args(args)
        .output()
        .unwrap()
}

fn assert_refused(out: &std::process::Output, needle: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(err.contains(needle) && !err.contains("panicked"), "{err}");
}

#[test]
fn a_run_killed_while_writing_leaves_the_previous_folder_intact() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(tmp.path(), "");
    crate::assert_success(&run(tmp.path(), &["--out", "out", "--seed", "1"]));
    let before = snapshot(&tmp.path().join("out"));
    // A different run, aborted (as by kill -9) after writing three files.
    let killed = skysail()
        .current_dir(tmp.path())
        .args([
            "run",
            "s.toml",
            "--quiet",
            "--backend",
            "cpu",
            "--out",
            "out",
            "--seed",
            "2",
        ])
        .env("SKYSAIL_TEST_ABORT_AFTER_FILES", "3")
        .output()
        .unwrap();
    assert!(!killed.status.success());
    assert_eq!(snapshot(&tmp.path().join("out")), before);
    let staging: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".staging-"))
        .collect();
    assert_eq!(staging.len(), 1, "the killed run's staging folder");
    // The next run clears it and says so.
    let next = run(tmp.path(), &["--out", "out", "--seed", "3"]);
    crate::assert_success(&next);
    assert!(String::from_utf8_lossy(&next.stderr).contains("left by an interrupted run"));
    let left: Vec<String> = std::fs::read_dir(tmp.path())
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains(".staging-") || n.contains(".old-"))
        .collect();
    assert!(left.is_empty(), "{left:?}");
}

#[test]
fn a_second_run_into_a_locked_folder_fails_at_once() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(tmp.path(), "");
    let lock = std::fs::File::create(tmp.path().join(".out.lock")).unwrap();
    lock.lock().unwrap();
    let second = run(tmp.path(), &["--out", "out"]);
    assert_refused(&second, "another skysail process is writing this folder");
    assert!(!tmp.path().join("out").exists());
    drop(lock);
    crate::assert_success(&run(tmp.path(), &["--out", "out"]));
}

#[test]
fn nothing_of_an_earlier_run_survives_a_later_one() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(tmp.path(), "");
    crate::assert_success(&run(tmp.path(), &["--out", "out", "--trace", "5"]));
    assert!(tmp.path().join("out/traces/trace-4.csv").exists());
    crate::assert_success(&run(
        tmp.path(),
        &["--out", "out", "--trace", "0", "--no-report"],
    ));
    let out = tmp.path().join("out");
    assert!(!out.join("index.html").exists(), "old page beside new data");
    assert!(!out.join("tracks.svg").exists());
    let s: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    let reps: Vec<u64> = ["median_energy", "worst_failure"]
        .iter()
        .filter_map(|k| s["representatives"][k].as_u64())
        .collect();
    for id in 0..5u64 {
        assert_eq!(
            out.join(format!("traces/trace-{id}.csv")).exists(),
            reps.contains(&id),
            "trace {id}"
        );
    }
}

#[test]
fn names_and_locations_that_escape_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    for name in ["..", "../../..", ".hidden", "a/b", ""] {
        std::fs::write(
            tmp.path().join("s.toml"),
            format!(
                "name = \"{name}\"\n{}",
                &SMALL[SMALL.find("[mission]").unwrap()..]
            ),
        )
        .unwrap();
        assert_refused(&run(tmp.path(), &[]), "name");
    }
    scenario(tmp.path(), "");
    for out in ["/", ".", "./."] {
        assert_refused(
            &run(tmp.path(), &["--out", out]),
            "not a usable output folder",
        );
    }
    // A scenario's output.dir stays below its own folder (tests/suite/safety.rs).
    for dir in ["", "/", ".", "..", "/tmp"] {
        scenario(tmp.path(), &format!("dir = \"{dir}\""));
        assert_refused(&run(tmp.path(), &[]), "output.dir");
    }
    scenario(tmp.path(), "");
    // An output location under a file is refused before anything is flown.
    std::fs::write(tmp.path().join("file"), "x").unwrap();
    let under = run(tmp.path(), &["--out", "file/out"]);
    assert_eq!(under.status.code(), Some(2));
    assert!(!tmp.path().join("file/out").exists());
    // Study names too.
    std::fs::write(tmp.path().join("base.toml"), SMALL).unwrap();
    std::fs::write(
        tmp.path().join("study.toml"),
        "name = \"../up\"\nbase = \"base.toml\"\n[[axis]]\npath = \"control.q\"\nvalues = [0.0]\n",
    )
    .unwrap();
    let st = skysail()
        .current_dir(tmp.path())
        .args(["sweep", "study.toml", "--backend", "cpu"])
        .output()
        .unwrap();
    assert_refused(&st, "study.toml");
    assert!(!tmp.path().join("up").exists() && !tmp.path().join("reports").exists());
}

#[test]
fn thread_counts_are_bounded_for_every_command() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(tmp.path(), "");
    for threads in ["0", "100000"] {
        assert_refused(&run(tmp.path(), &["--threads", threads]), "--threads");
        let bench = skysail()
            .current_dir(tmp.path())
            .args(["bench", "s.toml", "--backend", "cpu", "--threads", threads])
            .output()
            .unwrap();
        assert_refused(&bench, "--threads");
    }
}

#[test]
fn inputs_that_would_exhaust_memory_are_refused_before_allocating() {
    let tmp = tempfile::tempdir().unwrap();
    // A device that never ends: refused before it is opened.
    let zero = skysail()
        .args(["run", "/dev/zero", "--backend", "cpu", "--quiet"])
        .output()
        .unwrap();
    assert_refused(&zero, "is not a regular file");
    // A regular file too large for a scenario.
    let large = tmp.path().join("large.toml");
    std::fs::File::create(&large)
        .unwrap()
        .set_len(17 << 20)
        .unwrap();
    let out = skysail()
        .args([
            "run",
            large.to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
        ])
        .output()
        .unwrap();
    assert_refused(&out, "larger than 16 MiB");
    // Table steps that would ask for gigabytes (or overflow an index).
    for step in ["1e-30", "0.0001"] {
        scenario(tmp.path(), &format!("[aero]\nspeed_step_mps = {step}\n"));
        assert_refused(&run(tmp.path(), &[]), "aero.speed_step_mps");
    }
    // A table that is valid on its own but would grow past the limit when
    // extended to the full hull-angle circle at its own tiny step.
    // Grid order: hull angle fastest, then sail angle, then speed.
    let mut table =
        String::from("# rho_ref_kg_m3 = 1.225\nbeta_a_deg,gamma_s_deg,speed_mps,p1_n,p2_n,mp_nm\n");
    for v in [2.0, 10.0] {
        for g in [-30.0, 30.0] {
            for b in [0.0, 1e-5] {
                table += &format!("{b},{g},{v},1,0,0\n");
            }
        }
    }
    std::fs::write(tmp.path().join("tiny.csv"), &table).unwrap();
    let check = skysail()
        .current_dir(tmp.path())
        .args(["table", "check", "tiny.csv"])
        .output()
        .unwrap();
    // `table check` accepts exactly what `run` accepts.
    assert_refused(&check, "cells");
    scenario(tmp.path(), "[aero]\nsource = \"tiny.csv\"\n");
    let r = run(tmp.path(), &[]);
    assert_refused(&r, "cells");
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(err.contains("tiny.csv") && err.contains("s.toml"), "{err}");
}

#[test]
fn full_traces_are_refused_before_flying_when_they_would_not_fit() {
    let tmp = tempfile::tempdir().unwrap();
    let text = SMALL.replace(
        "duration_s = 120.0",
        "duration_s = 86400.0\nstep_s = 0.0001\ncontrol_period_s = 0.1",
    );
    std::fs::write(tmp.path().join("s.toml"), text).unwrap();
    let r = run(tmp.path(), &["--trace", "2"]);
    assert_refused(&r, "GiB");
    let r = run(tmp.path(), &["--only", "3"]);
    assert_refused(&r, "--only");
}

#[test]
fn meaningless_values_and_combinations_are_refused() {
    let tmp = tempfile::tempdir().unwrap();
    // Positive quantities refuse 1e-30 as well as 0.
    for (section, field) in [
        ("[aerostat.engines]", "max_thrust_n"),
        ("[aerostat.engines]", "disk_area_m2"),
        ("[aerostat.sails]", "chord_m"),
        ("[control]", "speed_mps"),
        ("[control]", "lookahead_m"),
        ("[wind.drift]", "speed_tau_s"),
    ] {
        for v in ["1e-30", "0.0"] {
            scenario(tmp.path(), &format!("{section}\n{field} = {v}\n"));
            assert_refused(&run(tmp.path(), &[]), field);
        }
    }
    // Sail-only control without sails.
    scenario(
        tmp.path(),
        "[aerostat.sails]\ncount = 0\n[control]\nmode = \"sail\"\n",
    );
    assert_refused(&run(tmp.path(), &[]), "control.mode");
    std::fs::write(
        tmp.path().join("s.toml"),
        "[path]\nwidth_m = 30.0\nline_spacing_m = 40.0\n[monte_carlo]\ntrajectories = 2\n",
    )
    .unwrap();
    assert_refused(&run(tmp.path(), &[]), "path.line_spacing_m");
    // The table checker refuses duplicate columns and contradictory or absurd densities.
    let body = "beta_a_deg,gamma_s_deg,speed_mps,p1_n,p2_n,mp_nm\n0,0,5,1,0,0\n";
    for (name, text, needle) in [
        (
            "dup.csv",
            format!("# rho_ref_kg_m3 = 1.225\nbeta_a_deg,{body}"),
            "appears twice",
        ),
        (
            "two.csv",
            format!("# rho_ref_kg_m3 = 1.225\n# rho_ref_kg_m3 = 1.0\n{body}"),
            "contradicts",
        ),
        (
            "tiny.csv",
            format!("# rho_ref_kg_m3 = 1e-30\n{body}"),
            "rho_ref_kg_m3",
        ),
    ] {
        std::fs::write(tmp.path().join(name), text).unwrap();
        let out = skysail()
            .current_dir(tmp.path())
            .args(["table", "check", name])
            .output()
            .unwrap();
        assert_refused(&out, needle);
    }
}

#[test]
fn messages_name_the_field_once() {
    let tmp = tempfile::tempdir().unwrap();
    for (text, field, valid) in [
        ("[path]\nlength_m = \"x\"\n", "`path.length_m`", "a number"),
        (
            "[wind.speed]\ndistribution = \"weibull\"\nk = \"x\"\nmean_mps = 4.0\n",
            "`wind.speed.k`",
            "a number",
        ),
        (
            "[wind.direction]\ndistribution = \"sectors\"\nweights = [1, \"a\"]\n",
            "`wind.direction.weights`",
            "an array of numbers",
        ),
        (
            "[wind.gusts]\nrate_per_hour = true\namplitude_mps = 1.0\nduration_s = 5.0\n",
            "`wind.gusts.rate_per_hour`",
            "a number",
        ),
        (
            "[monte_carlo]\ntrajectories = \"many\"\n",
            "`monte_carlo.trajectories`",
            "a whole number",
        ),
    ] {
        std::fs::write(tmp.path().join("s.toml"), text).unwrap();
        let out = run(tmp.path(), &[]);
        assert_refused(&out, field);
        assert!(
            String::from_utf8_lossy(&out.stderr).contains(valid),
            "{text}"
        );
    }
    // A flag is reported as the flag, not as the file's field.
    scenario(tmp.path(), "");
    let out = run(tmp.path(), &["--trace", "1001"]);
    assert_refused(&out, "option `--trace`");
    // An I/O error says the OS message once.
    let out = skysail()
        .args(["run", "/nonexistent/s.toml"])
        .output()
        .unwrap();
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2));
    assert_eq!(err.matches("No such file").count(), 1, "{err}");
}

#[test]
fn runs_estimated_beyond_the_memory_limit_are_refused_before_flying() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(tmp.path(), "");
    let out = run(tmp.path(), &["--max-memory-gib", "0.001", "--out", "out"]);
    assert_refused(&out, "--max-memory-gib");
    assert!(!tmp.path().join("out").exists());
    // 1e8 trajectories: tens of GiB, more than half of any CI machine.
    let out = run(tmp.path(), &["--trajectories", "100000000", "--out", "out"]);
    assert_refused(&out, "GiB");
    crate::assert_success(&run(tmp.path(), &["--max-memory-gib", "1", "--out", "out"]));
}

#[test]
fn a_study_is_locked_and_its_comparison_replaced_whole() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("base.toml"), SMALL).unwrap();
    let write = |axis: &str| {
        std::fs::write(
            tmp.path().join("study.toml"),
            format!("base = \"base.toml\"\ntrajectories = 6\n{axis}"),
        )
        .unwrap()
    };
    let sweep = || {
        skysail()
            .current_dir(tmp.path())
            .args(quiet_cpu("sweep", "study.toml", "st"))
            .output()
            .unwrap()
    };
    write("[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.3]\n");
    crate::assert_success(&sweep());
    assert!(tmp.path().join("st/axis-q.svg").exists());
    // A study whose only axis is not numeric draws no axis figure: the old
    // one must not stay beside the new comparison.
    write("[[axis]]\nname = \"mode\"\npath = \"control.mode\"\nvalues = [\"engines\", \"combined\"]\n");
    crate::assert_success(&sweep());
    assert!(!tmp.path().join("st/axis-q.svg").exists());
    assert!(tmp.path().join("st/index.html").exists());
    // A sweep killed between carrying the cases over and the swap left them
    // in its staging folder: the next sweep moves them back and reuses them.
    let staging = tmp.path().join(".st.staging-999999");
    std::fs::create_dir_all(&staging).unwrap();
    // A staging folder holds skysail's marker from its start.
    let m: skysail::report::files::Marker = serde_json::from_str(
        r#"{"written_by": "skysail", "about": "", "state": "staging", "files": {}}"#,
    )
    .unwrap();
    m.write(&staging).unwrap();
    std::fs::rename(tmp.path().join("st/cases"), staging.join("cases")).unwrap();
    let again = skysail()
        .current_dir(tmp.path())
        .args(["sweep", "study.toml", "--backend", "cpu", "--out", "st"])
        .output()
        .unwrap();
    crate::assert_success(&again);
    let text = String::from_utf8_lossy(&again.stdout);
    assert_eq!(text.matches("reused").count(), 2, "{text}");
    assert!(!staging.exists());
    // A second sweep into the folder while one holds it fails at once.
    let lock = std::fs::File::create(tmp.path().join(".st.lock")).unwrap();
    lock.lock().unwrap();
    let out = sweep();
    assert_refused(&out, "another skysail process");
}
