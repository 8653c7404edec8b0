//! Shards and merge: a run split into shards flown as separate processes
//! and merged equals the unsharded run; merge refuses a missing, repeated
//! or foreign shard; a study's cases and case shards flown one per task
//! and then swept equal a plain sweep; the GPU flies a shard's block of ids
//! exactly as in the whole run.

use crate::{skysail, SMALL};
use skysail::engine::gpu::{GpuEngine, Want};
use skysail::engine::Engine;
use skysail::scenario::{self, Overrides};
use std::path::Path;

fn run(dir: &Path, args: &[&str]) -> std::process::Output {
    skysail().current_dir(dir).args(args).output().unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

/// The keys a merged summary may differ in from the unsharded run's.
const TIMING_AND_PROVENANCE: [&str; 3] = ["wall_s", "throughput_traj_steps_per_s", "command_line"];

#[test]
fn merged_shards_equal_the_unsharded_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(
        d.join("s.toml"),
        SMALL.replace("trajectories = 64", "trajectories = 41"),
    )
    .unwrap();
    let ok = run(
        d,
        &[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--out",
            "full",
            "--quiet",
        ],
    );
    crate::assert_success(&ok);
    let full = json(&d.join("full/summary.json"));
    let full_rows = std::fs::read_to_string(d.join("full/trajectories.csv")).unwrap();
    for n in [1u32, 3, 7] {
        let mut dirs = Vec::new();
        // Given in reverse: the order of the folders does not matter.
        for i in (0..n).rev() {
            let out = format!("s{n}-{i}");
            let ok = run(
                d,
                &[
                    "run",
                    "s.toml",
                    "--backend",
                    "cpu",
                    "--shard",
                    &format!("{i}/{n}"),
                    "--out",
                    &out,
                    "--quiet",
                    "--no-report",
                ],
            );
            crate::assert_success(&ok);
            let s = json(&d.join(&out).join("summary.json"));
            assert_eq!(s["shard"]["index"], i);
            dirs.push(out);
        }
        let merged = format!("merged{n}");
        let mut args = vec!["merge", merged.as_str()];
        args.extend(dirs.iter().map(String::as_str));
        args.push("--quiet");
        crate::assert_success(&run(d, &args));
        let rows = std::fs::read_to_string(d.join(&merged).join("trajectories.csv")).unwrap();
        assert_eq!(rows, full_rows, "{n} shards");
        let m = json(&d.join(&merged).join("summary.json"));
        for (k, v) in full.as_object().unwrap() {
            if !TIMING_AND_PROVENANCE.contains(&k.as_str()) {
                assert_eq!(&m[k], v, "{n} shards: summary.json `{k}`");
            }
        }
        assert!(m.get("shard").is_none());
        // The traced trajectories and the report are the whole run's.
        for id in 0..2 {
            let f = format!("traces/trace-{id}.csv");
            assert_eq!(
                std::fs::read(d.join("full").join(&f)).unwrap(),
                std::fs::read(d.join(&merged).join(&f)).unwrap(),
                "{n} shards: {f}"
            );
        }
        assert!(d.join(&merged).join("index.html").exists());
    }
}

#[test]
fn merge_refuses_missing_repeated_and_foreign_shards() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(
        d.join("s.toml"),
        SMALL.replace("trajectories = 64", "trajectories = 12"),
    )
    .unwrap();
    std::fs::write(
        d.join("t.toml"),
        SMALL
            .replace("trajectories = 64", "trajectories = 12")
            .replace("seed = 11", "seed = 12"),
    )
    .unwrap();
    for (file, i, out) in [
        ("s.toml", 0, "a0"),
        ("s.toml", 1, "a1"),
        ("s.toml", 2, "a2"),
        ("t.toml", 1, "b1"),
    ] {
        let ok = run(
            d,
            &[
                "run",
                file,
                "--backend",
                "cpu",
                "--shard",
                &format!("{i}/3"),
                "--out",
                out,
                "--quiet",
                "--no-report",
            ],
        );
        crate::assert_success(&ok);
    }
    crate::assert_success(&run(
        d,
        &[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--out",
            "whole",
            "--quiet",
            "--no-report",
        ],
    ));
    let refuse = |args: &[&str], needles: &[&str]| {
        let out = run(d, args);
        assert_eq!(out.status.code(), Some(2), "{args:?}");
        let e = String::from_utf8_lossy(&out.stderr);
        for n in needles {
            assert!(e.contains(n), "{args:?}: `{n}` missing from {e}");
        }
        assert!(!d.join("m").exists(), "{args:?} wrote output");
    };
    refuse(&["merge", "m", "a0", "a2"], &["missing: 1/3"]);
    refuse(
        &["merge", "m", "a0", "a1", "a1", "a2"],
        &["a1", "repeats shard 1/3"],
    );
    refuse(
        &["merge", "m", "a0", "b1", "a2"],
        &["b1", "belongs to another run", "seed"],
    );
    refuse(&["merge", "m", "a0", "whole"], &["whole", "is not a shard"]);
    // Rows cut from a shard's file.
    let rows = std::fs::read_to_string(d.join("a2/trajectories.csv")).unwrap();
    let cut: String = rows.lines().take(3).map(|l| format!("{l}\n")).collect();
    std::fs::write(d.join("a2/trajectories.csv"), cut).unwrap();
    refuse(&["merge", "m", "a0", "a1", "a2"], &["a2"]);
    let bad = run(d, &["run", "s.toml", "--shard", "3/3"]);
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--shard"));
}

#[test]
fn study_cases_and_case_shards_flown_per_task_equal_a_plain_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(d.join("base.toml"), SMALL).unwrap();
    std::fs::write(
        d.join("study.toml"),
        "base = \"base.toml\"\ntrajectories = 20\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.01, 0.05]\n",
    )
    .unwrap();
    let sweep = |extra: &[&str]| {
        let mut args = vec!["sweep", "study.toml", "--backend", "cpu", "--quiet"];
        args.extend(extra);
        let out = run(d, &args);
        crate::assert_success(&out);
        out
    };
    sweep(&["--out", "plain"]);
    // One job-array task each: case 0 in two shards, case 1 whole; then the
    // sweep merges the shards, reuses case 1 and compares.
    sweep(&["--out", "arr", "--case", "0", "--shard", "1/2"]);
    sweep(&["--out", "arr", "--case", "0", "--shard", "0/2"]);
    sweep(&["--out", "arr", "--case", "c01-q=0.05"]);
    sweep(&["--out", "arr"]);
    let s = json(&d.join("arr/study.json"));
    assert_eq!(s["cases"][1]["reused"], true);
    for case in ["c00-q=0.01", "c01-q=0.05"] {
        let f = |root: &str| {
            std::fs::read_to_string(
                d.join(root)
                    .join("cases")
                    .join(case)
                    .join("trajectories.csv"),
            )
            .unwrap()
        };
        assert_eq!(f("plain"), f("arr"), "{case}");
    }
    let plain = std::fs::read_to_string(d.join("plain/cases.csv")).unwrap();
    let arr = std::fs::read_to_string(d.join("arr/cases.csv")).unwrap();
    assert_eq!(plain, arr);
}

#[test]
fn the_gpu_flies_a_shard_as_in_the_whole_run() {
    let Ok(g) = GpuEngine::open(Want::Any) else {
        assert!(
            std::env::var("SKYSAIL_REQUIRE_GPU").as_deref() != Ok("1"),
            "no GPU adapter"
        );
        eprintln!("SKIPPED: no GPU adapter");
        return;
    };
    let whole = scenario::from_str(SMALL, "s.toml", Path::new("."), &Overrides::default()).unwrap();
    let all = g.run(&whole.plan, 2, &|_| {}).unwrap();
    let shard = whole.clone().sharded(2, 3).unwrap();
    let part = g.run(&shard.plan, 2, &|_| {}).unwrap();
    let s = shard.shard.unwrap();
    assert_eq!(
        part.results,
        all.results[s.first_id as usize..(s.first_id + s.count) as usize].to_vec()
    );
    assert!(
        part.traces.is_empty(),
        "only the shard holding ids below 2 traces them"
    );
    let first = whole.sharded(0, 3).unwrap();
    let part = g.run(&first.plan, 2, &|_| {}).unwrap();
    assert_eq!(part.traces, all.traces);
}
