//! A deterministic property test over mutated inputs: the bundled
//! scenarios, a study and a table with values, types, keys removed and
//! unknown keys added. Whatever the mutation, skysail exits 0 or 2, never
//! panics or aborts, never writes NaN or inf, and a failed run leaves the
//! previous output folder byte for byte as it was.

use crate::{root, skysail, snapshot};
use proptest::prelude::*;
use proptest::test_runner::{Config, RngAlgorithm, TestRng, TestRunner};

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
        .args([
            "run",
            "good.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
            "out",
        ])
        .output()
        .unwrap();
    crate::assert_success(&good);
    let before = std::cell::RefCell::new(snapshot(&dir.join("out")));

    let config = Config {
        cases: 120,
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
                .args([
                    "sweep",
                    "study.toml",
                    "--backend",
                    "cpu",
                    "--quiet",
                    "--out",
                    "study",
                ])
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
