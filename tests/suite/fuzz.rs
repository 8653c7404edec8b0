//! A deterministic property test over mutated inputs: the bundled
//! scenarios, a study and a table with values, types, keys removed and
//! unknown keys added. Whatever the mutation, skysail exits 0 or 2, never
//! panics or aborts, never writes NaN or inf, and a failed run leaves the
//! previous output folder byte for byte as it was.

use crate::{quiet_cpu, root, skysail, snapshot};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

/// `n` cases, times `SKYSAIL_FUZZ_SCALE` (default 1): scripts/reliability.sh
/// runs the same property tests with more cases than the suite.
fn scaled(n: u32) -> u32 {
    n * std::env::var("SKYSAIL_FUZZ_SCALE")
        .ok()
        .and_then(|v| v.parse::<u32>().ok())
        .filter(|k| *k >= 1)
        .unwrap_or(1)
}

/// Replacement values: boundaries, absurd magnitudes, wrong types.
const VALUES: &[&str] = &[
    "0",
    "0.0",
    "-1.0",
    "1e-30",
    "1e30",
    "nan",
    "inf",
    "-inf",
    "0.5",
    "1e6",
    "3",
    "\"x\"",
    "true",
    "[]",
    "[1.0, 2.0]",
    "{}",
];

/// Every dotted path to a value (tables included) of `t`.
fn paths(t: &toml::Table, prefix: &str, out: &mut Vec<String>) {
    for (k, v) in t {
        let p = if prefix.is_empty() {
            k.clone()
        } else {
            format!("{prefix}.{k}")
        };
        out.push(p.clone());
        if let toml::Value::Table(inner) = v {
            paths(inner, &p, out);
        }
    }
}

/// Applies one mutation to the value at `path`: 0 replace, 1 remove, 2 add an
/// unknown key beside it.
fn mutate(doc: &mut toml::Table, path: &str, kind: u8, value: &str) {
    let mut keys: Vec<&str> = path.split('.').collect();
    let last = keys.pop().unwrap();
    let mut t = doc;
    for k in keys {
        match t.get_mut(k) {
            Some(toml::Value::Table(inner)) => t = inner,
            _ => return,
        }
    }
    match kind {
        0 => {
            let parsed: toml::Table =
                toml::from_str(&format!("v = {value}")).expect("replacement values are TOML");
            t.insert(last.to_string(), parsed["v"].clone());
        }
        1 => {
            t.remove(last);
        }
        _ => {
            t.insert(format!("{last}_unknown"), toml::Value::Integer(1));
        }
    }
}

fn assert_clean_exit(out: &std::process::Output, what: &str) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        matches!(out.status.code(), Some(0) | Some(2)),
        "{what}: exit {:?}: {err}",
        out.status.code()
    );
    assert!(!err.contains("panicked"), "{what}: {err}");
}

#[test]
fn mutated_inputs_exit_cleanly_and_never_corrupt_outputs() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // A short base so that valid mutants fly in milliseconds.
    let mut bases = Vec::new();
    for name in ["crop-survey", "forest-transect"] {
        let text = std::fs::read_to_string(root().join(format!("scenarios/{name}.toml"))).unwrap();
        let mut doc: toml::Table = toml::from_str(&text).unwrap();
        doc["mission"]["duration_s"] = toml::Value::Float(30.0);
        doc["monte_carlo"]["trajectories"] = toml::Value::Integer(3);
        bases.push(doc);
    }
    std::fs::write(dir.join("base.toml"), toml::to_string(&bases[0]).unwrap()).unwrap();
    // A previous good run whose folder every mutant run writes over.
    std::fs::write(dir.join("good.toml"), toml::to_string(&bases[0]).unwrap()).unwrap();
    let good = skysail()
        .current_dir(dir)
        .args(quiet_cpu("run", "good.toml", "out"))
        .output()
        .unwrap();
    crate::assert_success(&good);
    let before = std::cell::RefCell::new(snapshot(&dir.join("out")));

    let config = Config {
        cases: scaled(120),
        failure_persistence: None,
        ..Config::default()
    };
    let mut runner =
        TestRunner::new_with_rng(config, TestRng::deterministic_rng(RngAlgorithm::ChaCha));
    let strategy = (
        0usize..2,
        prop::collection::vec(
            (any::<prop::sample::Index>(), 0u8..3, 0..VALUES.len()),
            1..4,
        ),
    );
    let (ran, refused) = (std::cell::Cell::new(0), std::cell::Cell::new(0));
    runner
        .run(&strategy, |(base, mutations)| {
            let mut doc = bases[base].clone();
            let mut all = Vec::new();
            paths(&doc, "", &mut all);
            for (at, kind, v) in &mutations {
                let path = at.get(&all).clone();
                mutate(&mut doc, &path, *kind, VALUES[*v]);
            }
            let text = toml::to_string(&doc).unwrap();
            std::fs::write(dir.join("mutant.toml"), &text).unwrap();
            // Keep valid mutants short: refuse to fly what would take long.
            let quick = skysail::scenario::from_str(&text, "mutant.toml", dir, &Default::default())
                .map(|r| r.plan.steps() as u64 * r.plan.trajectories.min(3) as u64 <= 400_000)
                .unwrap_or(true);
            if !quick {
                return Ok(());
            }
            let out = skysail()
                .current_dir(dir)
                .args([
                    "run",
                    "mutant.toml",
                    "--backend",
                    "cpu",
                    "--quiet",
                    "--trajectories",
                    "3",
                    "--out",
                    "out",
                ])
                .output()
                .unwrap();
            assert_clean_exit(&out, &text);
            if out.status.success() {
                ran.set(ran.get() + 1);
                let after = snapshot(&dir.join("out"));
                for (file, bytes) in &after {
                    if file.ends_with(".csv") || file.ends_with(".json") {
                        let t = String::from_utf8_lossy(bytes);
                        assert!(
                            !t.contains("NaN") && !t.contains("inf"),
                            "{file} of a run of\n{text}"
                        );
                    }
                }
                *before.borrow_mut() = after;
            } else {
                refused.set(refused.get() + 1);
                assert_eq!(
                    snapshot(&dir.join("out")),
                    *before.borrow(),
                    "a refused run changed the folder:\n{text}"
                );
            }
            Ok(())
        })
        .unwrap();
    let (ran, refused) = (ran.get(), refused.get());
    assert!(
        ran > 5 && refused > 20,
        "{ran} mutants ran, {refused} refused"
    );

    // Study files: validation only (exit 0 or 2, no panic).
    let study = "base = \"base.toml\"\ntrajectories = 2\nbaseline = { q = 0.0 }\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n";
    let sdoc: toml::Table = toml::from_str(study).unwrap();
    let mut spaths = Vec::new();
    paths(&sdoc, "", &mut spaths);
    for (i, p) in spaths.iter().enumerate() {
        for (k, v) in [(0u8, i % VALUES.len()), (1, 0), (2, 0)] {
            let mut d = sdoc.clone();
            mutate(&mut d, p, k, VALUES[v]);
            std::fs::write(dir.join("study.toml"), toml::to_string(&d).unwrap()).unwrap();
            let out = skysail()
                .current_dir(dir)
                .args(quiet_cpu("sweep", "study.toml", "study"))
                .output()
                .unwrap();
            assert_clean_exit(&out, &format!("study with {p} mutated ({k})"));
        }
    }

    // Tables: cells replaced, lines dropped or doubled.
    let export = skysail()
        .current_dir(dir)
        .args(["table", "export", "--out", "table.csv"])
        .output()
        .unwrap();
    crate::assert_success(&export);
    let table = std::fs::read_to_string(dir.join("table.csv")).unwrap();
    let lines: Vec<&str> = table.lines().collect();
    for i in (0..lines.len()).step_by(lines.len() / 40 + 1) {
        for edit in 0..3 {
            let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
            match edit {
                0 => l[i] = l[i].replacen(',', ",nan,", 1),
                1 => {
                    l.remove(i);
                }
                _ => l.insert(i, lines[i].to_string()),
            }
            std::fs::write(dir.join("bad.csv"), l.join("\n")).unwrap();
            let out = skysail()
                .current_dir(dir)
                .args(["table", "check", "bad.csv"])
                .output()
                .unwrap();
            assert_clean_exit(&out, &format!("table line {i} edit {edit}"));
        }
    }
}

/// A value longer than any message may show of an input (80 characters).
const LONG: &str =
    "LONGVALUE-0123456789-0123456789-0123456789-0123456789-0123456789-0123456789-0123456789-TAIL";

/// Cell replacements for CSV inputs.
const CELLS: &[&str] = &[
    "",
    "nan",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e30",
    "1e300",
    "1e-300",
    "-1e300",
    "x",
    "2025-13-01T00:00",
    "1e400",
    LONG,
];

/// One line-level mutation of CSV text: 0 replace a cell, 1 drop the line,
/// 2 repeat it, 3 swap it with the next, 4 cut it after its first field.
fn mutate_lines(lines: &[String], at: usize, kind: u8, cell: usize, value: &str) -> Vec<String> {
    let mut l = lines.to_vec();
    let i = at % l.len();
    match kind {
        0 => {
            let mut cells: Vec<String> = l[i].split(',').map(String::from).collect();
            let c = cell % cells.len();
            cells[c] = value.to_string();
            l[i] = cells.join(",");
        }
        1 => {
            l.remove(i);
        }
        2 => l.insert(i, lines[i].clone()),
        3 if i + 1 < l.len() => l.swap(i, i + 1),
        _ => {
            let first = l[i].split(',').next().unwrap_or("").to_string();
            l[i] = first;
        }
    }
    l
}

/// Exit 0 or 2 without a panic, and no more of `LONG` in the messages than
/// a field's value may show.
fn assert_clean_and_quiet(out: &std::process::Output, what: &str) {
    assert_clean_exit(out, what);
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(
        !err.contains("TAIL"),
        "{what}: an input's bytes beyond 80 characters: {err}"
    );
}

fn no_nan_written(dir: &std::path::Path, what: &str) {
    for (file, bytes) in snapshot(dir) {
        if file.ends_with(".csv") || file.ends_with(".json") {
            let t = String::from_utf8_lossy(&bytes);
            assert!(!t.contains("NaN") && !t.contains("inf"), "{file} of {what}");
        }
    }
}

#[test]
fn mutated_records_campaigns_tethers_gates_and_shards_exit_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    // A fresh deterministic runner for each family of inputs.
    let runner = || {
        TestRunner::new_with_rng(
            Config {
                cases: scaled(40),
                failure_persistence: None,
                ..Config::default()
            },
            TestRng::deterministic_rng(RngAlgorithm::ChaCha),
        )
    };
    let edits = prop::collection::vec(
        (any::<usize>(), 0u8..5, any::<usize>(), 0..CELLS.len()),
        1..4,
    );
    let run_quiet = |args: &[&str]| skysail().current_dir(dir).args(args).output().unwrap();

    // Wind records, CSV and EPW, flown by a 30 s measured scenario.
    let record =
        std::fs::read_to_string(root().join("scenarios/climates/synthetic-farm-2025.csv")).unwrap();
    let csv: Vec<String> = record.lines().take(400).map(String::from).collect();
    let mut epw: Vec<String> = vec![
        "LOCATION,Testville,-,XX,synthetic,000000,52.0,5.0,1.0,10.0".into(),
        "DESIGN CONDITIONS,0".into(),
        "TYPICAL/EXTREME PERIODS,0".into(),
        "GROUND TEMPERATURES,0".into(),
        "HOLIDAYS/DAYLIGHT SAVINGS,No,0,0,0".into(),
        "COMMENTS 1,synthetic".into(),
        "COMMENTS 2,for tests".into(),
        "DATA PERIODS,1,1,Data,Sunday, 1/ 1,12/31".into(),
    ];
    for h in 1..=72u32 {
        let (d, hh) = (1 + (h - 1) / 24, 1 + (h - 1) % 24);
        epw.push(format!(
            "2025,6,{d},{hh},60,A7A7A7A7*0?9?9?9?9?9?9?9,10.0,5.0,80,101000,0,0,300,0,0,0,0,0,0,0,{},{},5,5,10.0,77777,9,999999999,0,0.1,0,88,0.0,0.0,0.0",
            (h * 37) % 360,
            3.0 + (h % 5) as f64
        ));
    }
    let measured = |file: &str| {
        format!(
            "name = \"m\"\n[mission]\nduration_s = 30.0\n[monte_carlo]\ntrajectories = 2\n[wind]\nsource = \"measured\"\nfile = \"{file}\"\n"
        )
    };
    let tally = std::cell::RefCell::new(std::collections::BTreeMap::<String, [u32; 2]>::new());
    let count = |what: &str, ok: bool| {
        tally.borrow_mut().entry(what.to_string()).or_default()[usize::from(!ok)] += 1;
    };
    for (name, lines) in [("bad.csv", &csv), ("bad.epw", &epw)] {
        std::fs::write(dir.join("m.toml"), measured(name)).unwrap();
        runner()
            .run(&edits, |e| {
                let mut l = lines.clone();
                for (at, kind, cell, v) in &e {
                    l = mutate_lines(&l, *at, *kind, *cell, CELLS[*v]);
                }
                std::fs::write(dir.join(name), l.join("\n") + "\n").unwrap();
                let what = format!("{name} edited by {e:?}");
                let out = run_quiet(&quiet_cpu("run", "m.toml", "rec"));
                assert_clean_and_quiet(&out, &what);
                count(name, out.status.success());
                if out.status.success() {
                    no_nan_written(&dir.join("rec"), &what);
                }
                let fit = run_quiet(&["wind", "fit", name]);
                assert_clean_and_quiet(&fit, &what);
                Ok(())
            })
            .unwrap();
    }

    // CFD campaigns: `table check` and `run` agree on every mutant.
    let campaign =
        std::fs::read_to_string(root().join("scenarios/cfd-example/campaign.csv")).unwrap();
    let scenario =
        std::fs::read_to_string(root().join("scenarios/cfd-example/scenario.toml")).unwrap();
    let scenario = scenario
        .replace("campaign.csv", "cfd.csv")
        .replace("trajectories = 1000", "trajectories = 2");
    let scenario = {
        let mut doc: toml::Table = toml::from_str(&scenario).unwrap();
        doc["mission"]["duration_s"] = toml::Value::Float(20.0);
        toml::to_string(&doc).unwrap()
    };
    std::fs::write(dir.join("cfd.toml"), scenario).unwrap();
    let lines: Vec<String> = campaign.lines().map(String::from).collect();
    runner()
        .run(&edits, |e| {
            let mut l = lines.clone();
            for (at, kind, cell, v) in &e {
                l = mutate_lines(&l, *at, *kind, *cell, CELLS[*v]);
            }
            std::fs::write(dir.join("cfd.csv"), l.join("\n") + "\n").unwrap();
            let what = format!("campaign edited by {e:?}");
            let check = run_quiet(&["table", "check", "cfd.csv", "--scenario", "cfd.toml"]);
            assert_clean_and_quiet(&check, &what);
            let fly = run_quiet(&[
                "run",
                "cfd.toml",
                "--backend",
                "cpu",
                "--quiet",
                "--no-report",
                "--out",
                "cfd",
            ]);
            assert_clean_and_quiet(&fly, &what);
            assert_eq!(
                check.status.code(),
                fly.status.code(),
                "{what}: table check and run disagree:\n{}\n{}",
                String::from_utf8_lossy(&check.stderr),
                String::from_utf8_lossy(&fly.stderr)
            );
            count("campaign", fly.status.success());
            if fly.status.success() {
                no_nan_written(&dir.join("cfd"), &what);
            }
            Ok(())
        })
        .unwrap();

    // [tether]: every field of the tethered and towed missions replaced.
    for name in ["tethered-sweep", "towed-survey"] {
        let text = std::fs::read_to_string(root().join(format!("scenarios/{name}.toml"))).unwrap();
        let mut doc: toml::Table = toml::from_str(&text).unwrap();
        doc["mission"]["duration_s"] = toml::Value::Float(20.0);
        let mut all = Vec::new();
        paths(doc["tether"].as_table().unwrap(), "tether", &mut all);
        let before = snapshot_or_empty(&dir.join("teth"));
        let mut kept = before;
        for (i, p) in all.iter().enumerate() {
            for kind in [0u8, 1] {
                let mut d = doc.clone();
                mutate(
                    &mut d,
                    p,
                    kind,
                    VALUES[(i * 7 + kind as usize) % VALUES.len()],
                );
                std::fs::write(dir.join("t.toml"), toml::to_string(&d).unwrap()).unwrap();
                let what = format!("{name} with {p} mutated ({kind})");
                let out = run_quiet(&[
                    "run",
                    "t.toml",
                    "--backend",
                    "cpu",
                    "--quiet",
                    "--trajectories",
                    "2",
                    "--out",
                    "teth",
                ]);
                assert_clean_and_quiet(&out, &what);
                count(name, out.status.success());
                if out.status.success() {
                    no_nan_written(&dir.join("teth"), &what);
                    kept = snapshot(&dir.join("teth"));
                } else {
                    assert_eq!(
                        snapshot_or_empty(&dir.join("teth")),
                        kept,
                        "{what} changed the folder"
                    );
                }
            }
        }
    }

    // Each input family had mutants that flew and mutants that were refused.
    for (what, [ran, refused]) in tally.borrow().iter() {
        eprintln!("{what}: {ran} ran, {refused} refused");
        assert!(
            *ran > 0 && *refused > 0,
            "{what}: {ran} ran, {refused} refused"
        );
    }

    // Gates: composed from keys, comparisons, numbers and units; parsing
    // never panics, and a gate that parses has a finite threshold.
    let keys = [
        "success.p",
        "success.ci95.lo",
        "outcomes.completed",
        "energy_j.p50",
        "flown.energy_j.max",
        "wind_limit_mps.p90",
        "time_in_corridor_frac.mean",
        "x.y",
        "",
    ];
    let ops = ["<=", ">=", "==", "<", ">", "=>", "=", ""];
    let nums = [
        "0", "0.95", "1.5", "-1", "1e308", "1e400", "nan", "inf", "900", "1_000", "x", "",
    ];
    let units = [
        "", " %", " kJ", " MJ", " m/s", " kn", " J", " s", " h", " m", " x",
    ];
    for (i, k) in keys.iter().enumerate() {
        for (j, o) in ops.iter().enumerate() {
            for (m, n) in nums.iter().enumerate() {
                let u = units[(i + j + m) % units.len()];
                let g = format!("{k} {o} {n}{u}");
                if let Ok(gate) = skysail::summary::gates::parse(&g) {
                    assert!(gate.threshold.is_finite(), "{g}");
                }
            }
        }
    }
    std::fs::write(
        dir.join("g.toml"),
        crate::SMALL.replace("trajectories = 64", "trajectories = 2"),
    )
    .unwrap();
    for g in [
        "success.p >= 900 %",
        "energy_j.p50 <= 1e308 MJ",
        "outcomes.completed == 1.5",
        "success.p >= 0.5",
    ] {
        let out = run_quiet(&[
            "run",
            "g.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--no-report",
            "--require",
            g,
            "--out",
            "g",
        ]);
        assert_clean_and_quiet(&out, g);
    }

    // Merge with tampered shards: any changed byte of any file is refused,
    // and the merged folder stays as it was.
    std::fs::write(
        dir.join("sh.toml"),
        crate::SMALL.replace("trajectories = 64", "trajectories = 9"),
    )
    .unwrap();
    for i in 0..3 {
        let shard = format!("{i}/3");
        let out_dir = format!("sh{i}");
        let out = run_quiet(&[
            "run",
            "sh.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--no-report",
            "--shard",
            &shard,
            "--out",
            &out_dir,
        ]);
        crate::assert_success(&out);
    }
    crate::assert_success(&run_quiet(&[
        "merge",
        "merged",
        "sh0",
        "sh1",
        "sh2",
        "--quiet",
        "--no-report",
    ]));
    let merged = snapshot(&dir.join("merged"));
    let pristine: Vec<_> = (0..3)
        .map(|i| snapshot(&dir.join(format!("sh{i}"))))
        .collect();
    runner()
        .run(
            &(
                0usize..3,
                any::<prop::sample::Index>(),
                any::<usize>(),
                0u8..3,
            ),
            |(s, file, at, how)| {
                let shard = dir.join(format!("sh{s}"));
                let files: Vec<&String> = pristine[s].keys().collect();
                let name = file.get(&files).to_string();
                let mut bytes = pristine[s][&name].clone();
                match how {
                    0 if !bytes.is_empty() => {
                        let k = at % bytes.len();
                        bytes[k] = if bytes[k] == b'9' { b'8' } else { b'9' };
                    }
                    1 => bytes.truncate(at % (bytes.len() + 1)),
                    _ => bytes.extend_from_slice(b"\n1"),
                }
                if bytes == pristine[s][&name] {
                    return Ok(());
                }
                std::fs::write(shard.join(&name), &bytes).unwrap();
                let out = run_quiet(&[
                    "merge",
                    "merged",
                    "sh0",
                    "sh1",
                    "sh2",
                    "--quiet",
                    "--no-report",
                ]);
                let what = format!("shard {s}'s {name} tampered ({how} at {at})");
                assert_clean_and_quiet(&out, &what);
                assert_eq!(out.status.code(), Some(2), "{what} was merged");
                assert_eq!(snapshot(&dir.join("merged")), merged, "{what}");
                count("tampered shard", false);
                std::fs::write(shard.join(&name), &pristine[s][&name]).unwrap();
                Ok(())
            },
        )
        .unwrap();
    assert!(
        tally.borrow()["tampered shard"][1] > 20,
        "{:?}",
        tally.borrow()
    );
}

fn snapshot_or_empty(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    if dir.exists() {
        snapshot(dir)
    } else {
        Default::default()
    }
}

/// Optimisation files and their job-array steps, `compare` inputs (edited,
/// duplicated, foreign folders), studies' `[[contrast]]` and `until`
/// fields, and run folders with files added: over 2,000 generated cases,
/// every command exits 0, 1 or 2 without a panic, accepts nothing outside
/// the documented ranges, and never changes a folder it refused or read.
#[test]
fn mutated_searches_comparisons_and_folders_exit_cleanly() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path();
    let runner = |cases: u32| {
        TestRunner::new_with_rng(
            Config {
                cases: scaled(cases),
                failure_persistence: None,
                ..Config::default()
            },
            TestRng::deterministic_rng(RngAlgorithm::ChaCha),
        )
    };
    let run = |args: &[&str]| skysail().current_dir(dir).args(args).output().unwrap();
    let clean = |out: &std::process::Output, what: &str| {
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(
            matches!(out.status.code(), Some(0..=2)) && !err.contains("panicked"),
            "{what}: exit {:?}: {err}",
            out.status.code()
        );
    };
    std::fs::write(
        dir.join("s.toml"),
        crate::SMALL
            .replace("trajectories = 64", "trajectories = 4")
            .replace("duration_s = 120.0", "duration_s = 30.0"),
    )
    .unwrap();
    let total = std::cell::Cell::new(0u32);

    // 1. Optimisation files, planned with --pending (validation and the
    //    first step): accepted files keep every budget field in range.
    let problem = "base = \"s.toml\"\nseed = 3\nconstraints = [\"success.p >= 0\"]\n[objective]\nkey = \"energy_j.p50\"\ngoal = \"minimize\"\n[budget]\nevaluations = 8\nscreen_trajectories = 2\nconfirm_trajectories = 4\npopulation = 3\nslice_points = 2\nconfirm_per_generation = 1\n[[variable]]\nname = \"speed\"\npath = \"control.speed_mps\"\nmin = 1.0\nmax = 3.0\n[[variable]]\npath = \"control.q\"\nvalues = [0.0, 0.1]\n";
    let pdoc: toml::Table = toml::from_str(problem).unwrap();
    let mut ppaths = Vec::new();
    paths(&pdoc, "", &mut ppaths);
    let budget_values: &[&str] = &[
        "0",
        "1",
        "2",
        "25",
        "26",
        "200",
        "201",
        "4294967295",
        "100000",
        "100001",
        "-1",
        "1e6",
        "\"x\"",
    ];
    runner(800)
        .run(
            &(
                prop::collection::vec(
                    (any::<prop::sample::Index>(), 0u8..3, 0..VALUES.len()),
                    1..3,
                ),
                any::<prop::sample::Index>(),
                0..budget_values.len(),
            ),
            |(mutations, field, value)| {
                let mut d = pdoc.clone();
                for (at, kind, v) in &mutations {
                    let path: &String = at.get(&ppaths[..]);
                    mutate(&mut d, path, *kind, VALUES[*v]);
                }
                // And one budget field at a boundary.
                let keys = [
                    "evaluations",
                    "screen_trajectories",
                    "confirm_trajectories",
                    "population",
                    "slice_points",
                    "confirm_per_generation",
                ];
                let key: &&str = field.get(&keys[..]);
                mutate(&mut d, &format!("budget.{key}"), 0, budget_values[value]);
                let text = toml::to_string(&d).unwrap();
                std::fs::write(dir.join("opt.toml"), &text).unwrap();
                let out = run(&[
                    "optimize",
                    "opt.toml",
                    "--backend",
                    "cpu",
                    "--quiet",
                    "--pending",
                    "--out",
                    "opt",
                ]);
                clean(&out, &text);
                if out.status.success() {
                    let b = &d["budget"];
                    let int = |k: &str| b.get(k).and_then(|v| v.as_integer());
                    let pop = int("population").unwrap_or(4);
                    assert!(
                        (2..=200).contains(&pop),
                        "accepted population {pop}:\n{text}"
                    );
                    let sp = int("slice_points").unwrap_or(5);
                    assert!(
                        sp == 0 || (2..=25).contains(&sp),
                        "accepted slices {sp}:\n{text}"
                    );
                    let ev = int("evaluations").unwrap_or(0);
                    assert!(
                        ev > pop && ev <= 100_000,
                        "accepted evaluations {ev}:\n{text}"
                    );
                    let st = int("screen_trajectories").unwrap_or(0);
                    let ct = int("confirm_trajectories").unwrap_or(0);
                    assert!(st >= 1 && ct >= st && ct <= 100_000_000, "{text}");
                }
                total.set(total.get() + 1);
                Ok(())
            },
        )
        .unwrap();

    // 2. Job-array steps: the optimisation's and the study's flags in any
    //    combination, refused or run, never a panic.
    std::fs::write(dir.join("opt.toml"), problem).unwrap();
    std::fs::write(
        dir.join("study.toml"),
        "base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n",
    )
    .unwrap();
    let flags: &[&[&str]] = &[
        &["--pending"],
        &["--evaluation", "nope"],
        &["--evaluation", "../x"],
        &["--shard", "0/2"],
        &["--shard", "2/2"],
        &["--shard", "1/0"],
        &["--shard", "x"],
        &["--case", "0"],
        &["--case", "99"],
        &["--case", "c01-q=0.1"],
        &["--trajectories", "0"],
        &["--trajectories", "3"],
        &["--summary-to", "/nonexistent/s.md"],
        &["--summary-to", "sum.md"],
        &["--require", "success.p >= 2"],
        &["--max-memory-gib", "0"],
        &["--max-memory-gib", "nan"],
        &["--threads", "0"],
    ];
    runner(400)
        .run(
            &(
                0u8..2,
                prop::collection::vec(any::<prop::sample::Index>(), 0..4),
            ),
            |(command, picks)| {
                let mut args: Vec<&str> = if command == 0 {
                    quiet_cpu("optimize", "opt.toml", "o")
                } else {
                    quiet_cpu("sweep", "study.toml", "st")
                };
                for p in &picks {
                    let pick: &&[&str] = p.get(flags);
                    args.extend_from_slice(pick);
                }
                // Whole searches and sweeps are flown elsewhere: here only
                // a step (a case, an evaluation, a listing) or a refusal.
                let step = args
                    .iter()
                    .any(|a| ["--pending", "--evaluation", "--case"].contains(a));
                let refused_early = args
                    .iter()
                    .any(|a| ["0", "x", "nan", "/nonexistent/s.md", "2/2", "1/0"].contains(a));
                if !step && !refused_early {
                    return Ok(());
                }
                let out = run(&args);
                clean(&out, &args.join(" "));
                total.set(total.get() + 1);
                Ok(())
            },
        )
        .unwrap();

    // 3. compare over edited, duplicated and foreign folders: exit 0 only
    //    when every file each manifest lists is as written; neither input
    //    ever changes.
    for (name, seed) in [("a", "1"), ("b", "2")] {
        crate::assert_success(&run(&[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--seed",
            seed,
            "--out",
            name,
        ]));
    }
    let pristine = [snapshot(&dir.join("a")), snapshot(&dir.join("b"))];
    runner(400)
        .run(
            &(
                0usize..2,
                any::<prop::sample::Index>(),
                any::<usize>(),
                0u8..6,
            ),
            |(side, file, at, how)| {
                let target = dir.join(["a", "b"][side]);
                let names: Vec<&String> = pristine[side].keys().collect();
                let name = file.get(&names[..]).to_string();
                let mut bytes = pristine[side][&name].clone();
                let listed = name != ".skysail";
                let changed = match how {
                    0 if !bytes.is_empty() => {
                        let k = at % bytes.len();
                        bytes[k] = bytes[k].wrapping_add(1);
                        true
                    }
                    1 => {
                        bytes.truncate(at % (bytes.len() + 1));
                        bytes != pristine[side][&name]
                    }
                    2 if name == "trajectories.csv" => {
                        let text = String::from_utf8_lossy(&bytes).into_owned();
                        let mut l: Vec<&str> = text.lines().collect();
                        if l.len() > 2 {
                            l.insert(2, l[1]);
                        }
                        bytes = (l.join("\n") + "\n").into_bytes();
                        true
                    }
                    3 => {
                        std::fs::write(target.join(format!("extra-{at}.txt")), "mine").unwrap();
                        false
                    }
                    4 => {
                        std::fs::remove_file(target.join(&name)).unwrap();
                        bytes.clear();
                        true
                    }
                    _ => false,
                };
                if how != 4 && how != 3 {
                    std::fs::write(target.join(&name), &bytes).unwrap();
                }
                let before = (snapshot(&dir.join("a")), snapshot(&dir.join("b")));
                let out = run(&["compare", "a", "b", "--quiet", "--out", "cmp"]);
                let what = format!("{name} of {side} edited ({how} at {at})");
                clean(&out, &what);
                if (changed && listed) || how == 4 {
                    assert_eq!(out.status.code(), Some(2), "{what} was read");
                }
                if !changed {
                    assert_eq!(
                        out.status.code(),
                        Some(0),
                        "{what}: {}",
                        String::from_utf8_lossy(&out.stderr)
                    );
                }
                assert_eq!(
                    (snapshot(&dir.join("a")), snapshot(&dir.join("b"))),
                    before,
                    "{what}"
                );
                // Put the folder back as it was written.
                if target.exists() {
                    std::fs::remove_dir_all(&target).unwrap();
                }
                for (rel, b) in &pristine[side] {
                    let p = target.join(rel);
                    std::fs::create_dir_all(p.parent().unwrap()).unwrap();
                    std::fs::write(p, b).unwrap();
                }
                total.set(total.get() + 1);
                Ok(())
            },
        )
        .unwrap();

    // 4. Studies' [[contrast]] and until fields: validated (a case that
    //    does not exist is asked for, so nothing flies), never a panic.
    let contrast_values: &[&str] = &[
        "{ q = 0.0 }",
        "{ q = 0.1 }",
        "{ q = 0.5 }",
        "{ x = 0.0 }",
        "{}",
        "[]",
        "\"q\"",
        "0",
    ];
    let until_values: &[&str] = &[
        "[\"success.ci95.half <= 0.1\"]",
        "[\"energy_j.p50.half <= 1 kJ\"]",
        "[\"case:c00:success.p >= 0.5\"]",
        "[\"x <=\"]",
        "[]",
        "\"success.p\"",
        "0",
    ];
    runner(300)
        .run(
            &(
                prop::collection::vec((0..contrast_values.len(), 0..contrast_values.len()), 0..3),
                0..until_values.len() + 1,
                prop::sample::select(vec![
                    "",
                    "max_trajectories = 1",
                    "max_trajectories = 100",
                    "max_trajectories = -1",
                ]),
            ),
            |(contrasts, until, cap)| {
                let mut text = String::from("base = \"s.toml\"\ntrajectories = 2\n");
                if until < until_values.len() {
                    text += &format!("until = {}\n", until_values[until]);
                }
                text += cap;
                text += "\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n";
                for (a, b) in &contrasts {
                    text += &format!(
                        "[[contrast]]\na = {}\nb = {}\n",
                        contrast_values[*a], contrast_values[*b]
                    );
                }
                std::fs::write(dir.join("c.toml"), &text).unwrap();
                let out = run(&[
                    "sweep",
                    "c.toml",
                    "--backend",
                    "cpu",
                    "--case",
                    "none",
                    "--out",
                    "cst",
                ]);
                clean(&out, &text);
                assert_eq!(out.status.code(), Some(2), "{text}");
                assert!(
                    !dir.join("cst").exists(),
                    "a refused case left a folder:\n{text}"
                );
                total.set(total.get() + 1);
                Ok(())
            },
        )
        .unwrap();

    // 5. Run folders with something added anywhere: refused, listed, kept.
    crate::assert_success(&run(&quiet_cpu("run", "s.toml", "r")));
    let folders: Vec<String> = {
        let mut f = vec![String::new()];
        for e in std::fs::read_dir(dir.join("r")).unwrap().flatten() {
            if e.path().is_dir() {
                f.push(e.file_name().to_string_lossy().into_owned());
            }
        }
        f
    };
    runner(300)
        .run(
            &(any::<prop::sample::Index>(), 0u8..4, any::<u16>()),
            |(at, kind, n)| {
                let sub: &String = at.get(&folders[..]);
                let base = dir.join("r").join(sub);
                let entry = base.join(format!("added-{n}"));
                match kind {
                    0 => std::fs::write(&entry, format!("note {n}")).unwrap(),
                    1 => std::fs::create_dir_all(&entry).unwrap(),
                    2 => {
                        std::fs::create_dir_all(&entry).unwrap();
                        std::fs::write(entry.join("inner.txt"), "x").unwrap();
                    }
                    _ => std::os::unix::fs::symlink("/etc/hostname", &entry).unwrap(),
                }
                let before = snapshot(&dir.join("r"));
                let out = run(&quiet_cpu("run", "s.toml", "r"));
                let what = format!("{} added", entry.display());
                clean(&out, &what);
                assert_eq!(out.status.code(), Some(2), "{what}: replaced");
                assert!(
                    String::from_utf8_lossy(&out.stderr).contains(&format!("added-{n}")),
                    "{what}: not listed"
                );
                assert_eq!(snapshot(&dir.join("r")), before, "{what}");
                if std::fs::symlink_metadata(&entry).is_ok_and(|m| m.is_dir()) {
                    std::fs::remove_dir_all(&entry).unwrap();
                } else {
                    std::fs::remove_file(&entry).unwrap();
                }
                total.set(total.get() + 1);
                Ok(())
            },
        )
        .unwrap();
    let total = total.get();
    eprintln!("{total} generated cases");
    assert!(total >= scaled(2000), "{total} generated cases");
}
