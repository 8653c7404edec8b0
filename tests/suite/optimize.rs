//! `skysail optimize`: against a brute-force grid of the same variables at
//! the same count, constraints on intervals, common random numbers, resume
//! after a kill, job-array steps, and malformed files refused before
//! anything flies.

use crate::{root, skysail, SMALL};
use std::path::Path;

/// The small scenario cut to 60 s: every trajectory is timed out, and the
/// energy per kilometre of all of them is smooth in the variables.
fn base(dir: &Path) {
    std::fs::write(
        dir.join("base.toml"),
        SMALL.replace("duration_s = 120.0", "duration_s = 60.0")
            + "\n[control]\nspeed_mps = 2.5\n\n[aerostat.sails]\nscale = 1.0\n",
    )
    .unwrap();
}

const PROBLEM: &str = r#"
base = "base.toml"
seed = 11
constraints = ["flown.progress_frac.mean <= 0.55"]
[objective]
key = "flown.energy_per_km_j.mean"
goal = "minimize"
[budget]
evaluations = 22
screen_trajectories = 64
confirm_trajectories = 64
slice_points = 3
[[variable]]
name = "speed"
path = "control.speed_mps"
min = 1.0
max = 3.5
[[variable]]
name = "scale"
path = "aerostat.sails.scale"
min = 0.25
max = 2.5
"#;

fn write(dir: &Path, name: &str, body: &str) -> std::path::PathBuf {
    let p = dir.join(name);
    std::fs::write(&p, body).unwrap();
    p
}

fn optimize(dir: &Path, file: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    skysail()
        .current_dir(dir)
        .args([
            "optimize",
            file.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out,
        ])
        .args(extra)
        .output()
        .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

fn get(v: &serde_json::Value, key: &str) -> f64 {
    key.split('.')
        .fold(v, |v, k| &v[k])
        .as_f64()
        .unwrap_or_else(|| panic!("{key} in {v}"))
}

#[test]
fn the_optimum_is_the_grids_best_with_a_fifth_of_its_evaluations() {
    let tmp = tempfile::tempdir().unwrap();
    base(tmp.path());
    let file = write(tmp.path(), "opt.toml", PROBLEM);
    let out = optimize(tmp.path(), &file, "opt", &["--quiet"]);
    crate::assert_success(&out);
    let s = json(&tmp.path().join("opt/summary.json"));
    let screened = s["spent"]["screened"].as_u64().unwrap();

    // The same variables on a grid of 11 x 10 at the same count and seed.
    let speeds: Vec<f64> = (0..11).map(|i| 1.0 + 0.25 * i as f64).collect();
    let scales: Vec<f64> = (1..=10).map(|i| 0.25 * i as f64).collect();
    let list = |v: &[f64]| {
        v.iter()
            .map(|x| format!("{x:?}"))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let study = write(
        tmp.path(),
        "grid.toml",
        &format!(
            "base = \"base.toml\"\ntrajectories = 64\nseed = 11\n[[axis]]\nname = \"speed\"\npath = \"control.speed_mps\"\nvalues = [{}]\n[[axis]]\nname = \"scale\"\npath = \"aerostat.sails.scale\"\nvalues = [{}]\n",
            list(&speeds),
            list(&scales)
        ),
    );
    let grid = skysail()
        .current_dir(tmp.path())
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            "grid",
            "--quiet",
        ])
        .output()
        .unwrap();
    crate::assert_success(&grid);
    let cells = speeds.len() * scales.len();
    assert!(
        screened as usize * 5 <= cells,
        "{screened} designs screened for a grid of {cells}"
    );
    // The grid's best cell among those feasible on the interval.
    let mut best: Option<(f64, f64, f64, f64)> = None;
    let mut base_cell = None;
    for e in std::fs::read_dir(tmp.path().join("grid/cases"))
        .unwrap()
        .flatten()
        .filter(|e| e.path().join("summary.json").exists())
    {
        let name = e.file_name().to_string_lossy().into_owned();
        let c = json(&e.path().join("summary.json"));
        let speed: f64 = name
            .split("speed=")
            .nth(1)
            .unwrap()
            .split('-')
            .next()
            .unwrap()
            .parse()
            .unwrap();
        let scale: f64 = name.split("scale=").nth(1).unwrap().parse().unwrap();
        let value = get(&c, "metrics_flown.energy_per_km_j.mean");
        let hi = c["metrics_flown"]["energy_per_km_j"]["mean_ci95"][1]
            .as_f64()
            .unwrap();
        if (speed, scale) == (2.5, 1.0) {
            base_cell = Some(c.clone());
        }
        let progress_hi = c["metrics_flown"]["progress_frac"]["mean_ci95"][1]
            .as_f64()
            .unwrap();
        if progress_hi <= 0.55 && best.is_none_or(|b| value < b.2) {
            best = Some((speed, scale, value, hi));
        }
    }
    let (speed, scale, value, hi) = best.expect("a feasible cell");
    let opt = &s["optimum"]["evaluation"];
    let (os, oc) = (
        opt["values"][0].as_f64().unwrap(),
        opt["values"][1].as_f64().unwrap(),
    );
    let found = opt["objective"].as_f64().unwrap();
    let in_cell = (os - speed).abs() <= 0.25 && (oc - scale).abs() <= 0.25;
    assert!(
        in_cell || found <= hi,
        "optimum {found} at ({os}, {oc}); the grid's best {value} (95 % up to {hi}) at ({speed}, {scale})"
    );
    // Constraints hold on the interval at the optimum.
    for c in opt["constraints"].as_array().unwrap() {
        assert_eq!(c["holds"], true, "{c}");
        assert!(c["judged"].as_f64().unwrap() <= 0.55, "{c}");
    }
    assert_eq!(opt["feasible"], true);
    // Common random numbers: the base design flown by the optimiser is
    // the grid's cell of the same design, exactly.
    let base_cell = base_cell.expect("the base design is a grid cell");
    let base_eval = json(
        &tmp.path()
            .join("opt/evaluations")
            .join(s["base"]["screen"]["folder"].as_str().unwrap())
            .join("summary.json"),
    );
    for key in [
        "success.p",
        "metrics_flown.energy_per_km_j.mean",
        "metrics_flown.progress_frac.mean",
    ] {
        assert_eq!(get(&base_eval, key), get(&base_cell, key), "{key}");
    }
    // The folder: every file the page links, the optimum's full run.
    for f in [
        "evaluations.csv",
        "optimum.toml",
        "summary.md",
        "index.html",
        "convergence.svg",
        "slice-speed.svg",
        "slice-scale.svg",
        "optimum/index.html",
        "optimum/summary.json",
    ] {
        assert!(tmp.path().join("opt").join(f).exists(), "{f}");
    }
    let html = std::fs::read_to_string(tmp.path().join("opt/index.html")).unwrap();
    // Each variable with its unit, and flagged where the optimum sits
    // within 5 % of its range from a bound.
    let vars = s["variables"].as_array().unwrap();
    assert_eq!(
        (vars[0]["unit"].as_str(), vars[1]["unit"].as_str()),
        (Some("m/s"), Some(""))
    );
    for (i, (value, lo, hi)) in [(os, 1.0, 3.5), (oc, 0.25, 2.5)].into_iter().enumerate() {
        let share = (value - lo) / (hi - lo);
        let flagged = vars[i]["optimum_at_bound"].as_str();
        assert_eq!(
            flagged.is_some(),
            !(0.05..0.95).contains(&share),
            "{} at {value}: {flagged:?}",
            vars[i]
        );
        assert_eq!(
            html.contains(&format!("id=\"bound-{i}\"")),
            flagged.is_some()
        );
        if share >= 0.95 {
            assert!(flagged.unwrap().starts_with("at its upper bound"));
        }
    }
    // Each value with its flat range, written to the digits it supports,
    // on the page and in the headline.
    for (i, value) in [os, oc].into_iter().enumerate() {
        let f = &vars[i]["flat"];
        let (lo, hi) = (
            f["range"][0].as_f64().unwrap(),
            f["range"][1].as_f64().unwrap(),
        );
        assert!(lo <= value && value <= hi, "{f}");
        let place = f["place"].as_f64().unwrap();
        let width = hi - lo;
        assert!(
            width <= 0.0 || (place <= width && width < 10.0 * place),
            "a place of {place} for a range {width} wide"
        );
        let decimals = (-place.log10().round()).max(0.0) as usize;
        let rounded = if place >= 1.0 {
            format!("{:.0}", (value / place).round() * place)
        } else {
            format!("{value:.decimals$}")
        };
        let text = f["text"].as_str().unwrap();
        assert!(text.starts_with(&rounded), "{text} for {value}");
        assert!(html.contains(text), "{text} not on the page");
        assert!(
            s["headline"].as_str().unwrap().contains(&rounded),
            "{}",
            s["headline"]
        );
    }
    assert!(html.contains("id=\"flat\""));
    // The objective's own paired difference, optimum less base.
    let d = &s["optimum"]["objective"];
    assert!(
        d["key"].as_str().unwrap().ends_with("energy_per_km_j.mean"),
        "{d}"
    );
    assert_eq!(d["paired"], true);
    let (a, b) = (get(d, "a"), get(d, "b"));
    let near = |x: f64, y: f64| (x - y).abs() <= 1e-9 * y.abs();
    assert!(near(a, get(&s["base"]["confirm"], "objective")), "{d}");
    assert!(near(b, found), "{d}");
    assert!(near(get(d, "difference"), b - a), "{d}");
    let (lo, hi) = (
        d["ci95"][0].as_f64().unwrap(),
        d["ci95"][1].as_f64().unwrap(),
    );
    assert!(lo <= b - a && b - a <= hi, "{d}");
    assert!(html.contains("The objective itself"), "{html}");
    // A slice point belongs to no generation: its cell is empty.
    let csv = std::fs::read_to_string(tmp.path().join("opt/evaluations.csv")).unwrap();
    let slices: Vec<&str> = csv
        .lines()
        .filter(|l| l.split(',').nth(1) == Some("slice"))
        .collect();
    assert!(!slices.is_empty());
    for l in slices {
        assert_eq!(l.split(',').nth(2), Some(""), "{l}");
    }
    // ... and summary.json's designs carry their real generations.
    for e in [&s["base"]["confirm"], &s["optimum"]["evaluation"]] {
        assert!(e["generation"].as_u64().is_some_and(|g| g < 1000), "{e}");
    }
    // Labels in words, and the slices say what they show.
    assert!(
        html.contains("mean energy per km (flown to the end)"),
        "{html}"
    );
    assert!(
        html.contains("screening estimates at"),
        "the slices' captions say so"
    );
    roxmltree::Document::parse_with_options(
        &html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .expect("the page is well-formed XHTML");
    for svg in ["convergence.svg", "slice-speed.svg", "slice-scale.svg"] {
        let text = std::fs::read_to_string(tmp.path().join("opt").join(svg)).unwrap();
        roxmltree::Document::parse(&text).expect(svg);
    }
}

#[test]
fn common_random_numbers_one_design_twice_and_two_designs_on_the_same_seeds() {
    let tmp = tempfile::tempdir().unwrap();
    base(tmp.path());
    let file = write(
        tmp.path(),
        "opt.toml",
        &PROBLEM.replace("evaluations = 22", "evaluations = 8"),
    );
    crate::assert_success(&optimize(tmp.path(), &file, "opt", &["--quiet"]));
    let s = json(&tmp.path().join("opt/summary.json"));
    // The optimum flown alone from optimum.toml equals its evaluation.
    let alone = skysail()
        .current_dir(tmp.path())
        .args([
            "run",
            "opt/optimum.toml",
            "--backend",
            "cpu",
            "--no-report",
            "--quiet",
            "--out",
            "alone",
        ])
        .output()
        .unwrap();
    crate::assert_success(&alone);
    let a = json(&tmp.path().join("alone/summary.json"));
    let folder = s["optimum"]["evaluation"]["folder"].as_str().unwrap();
    let e = json(
        &tmp.path()
            .join("opt/evaluations")
            .join(folder)
            .join("summary.json"),
    );
    for key in [
        "success.p",
        "metrics_flown.energy_per_km_j.mean",
        "metrics_flown.energy_j.p90",
    ] {
        assert_eq!(get(&a, key), get(&e, key), "{key}");
    }
    // Two different designs: every trajectory meets the same wind.
    let wind = |dir: &Path| -> Vec<String> {
        let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
        let mut lines = text.lines();
        let head: Vec<&str> = lines.next().unwrap().split(',').collect();
        let col = head
            .iter()
            .position(|h| *h == "mean_wind_speed_mps")
            .unwrap();
        lines
            .map(|l| l.split(',').nth(col).unwrap().to_string())
            .collect()
    };
    let evals: Vec<_> = std::fs::read_dir(tmp.path().join("opt/evaluations"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("trajectories.csv").exists())
        .collect();
    assert!(evals.len() >= 3);
    let first = wind(&evals[0]);
    assert_eq!(first.len(), 64);
    for other in &evals[1..] {
        assert_eq!(wind(other), first, "{}", other.display());
    }
}

#[test]
fn resume_after_a_kill_gives_the_same_evaluations() {
    let tmp = tempfile::tempdir().unwrap();
    base(tmp.path());
    let file = write(
        tmp.path(),
        "opt.toml",
        &PROBLEM.replace("evaluations = 22", "evaluations = 14"),
    );
    crate::assert_success(&optimize(tmp.path(), &file, "clean", &["--quiet"]));
    let clean = std::fs::read(tmp.path().join("clean/evaluations.csv")).unwrap();

    // Killed once some evaluations are finished, then run again.
    let mut child = skysail()
        .current_dir(tmp.path())
        .args([
            "optimize",
            file.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            "killed",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let evals = tmp.path().join("killed/evaluations");
    let t0 = std::time::Instant::now();
    loop {
        let finished = std::fs::read_dir(&evals)
            .map(|d| {
                d.flatten()
                    .filter(|e| e.path().join("manifest.json").exists())
                    .count()
            })
            .unwrap_or(0);
        if finished >= 4 || t0.elapsed().as_secs() > 120 {
            break;
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    let _ = child.kill();
    let _ = child.wait();
    let again = optimize(tmp.path(), &file, "killed", &[]);
    crate::assert_success(&again);
    assert_eq!(
        String::from_utf8_lossy(&std::fs::read(tmp.path().join("killed/evaluations.csv")).unwrap()),
        String::from_utf8_lossy(&clean)
    );
}

#[test]
fn job_array_steps_with_shards_give_the_same_evaluations() {
    let tmp = tempfile::tempdir().unwrap();
    base(tmp.path());
    let file = write(
        tmp.path(),
        "opt.toml",
        &PROBLEM.replace("evaluations = 22", "evaluations = 8"),
    );
    crate::assert_success(&optimize(tmp.path(), &file, "whole", &["--quiet"]));
    let mut steps = 0;
    loop {
        let listed = optimize(tmp.path(), &file, "array", &["--pending", "--quiet"]);
        crate::assert_success(&listed);
        let pending: Vec<String> = String::from_utf8_lossy(&listed.stdout)
            .lines()
            .map(String::from)
            .collect();
        if pending.is_empty() {
            break;
        }
        for name in &pending {
            for shard in ["0/2", "1/2"] {
                crate::assert_success(&optimize(
                    tmp.path(),
                    &file,
                    "array",
                    &["--evaluation", name, "--shard", shard, "--quiet"],
                ));
            }
        }
        steps += 1;
        assert!(steps < 20, "the steps do not end");
    }
    assert!(steps >= 2, "{steps} steps");
    crate::assert_success(&optimize(tmp.path(), &file, "array", &["--quiet"]));
    assert_eq!(
        std::fs::read_to_string(tmp.path().join("array/evaluations.csv")).unwrap(),
        std::fs::read_to_string(tmp.path().join("whole/evaluations.csv")).unwrap()
    );
}

#[test]
fn malformed_optimisations_fail_before_anything_flies() {
    let tmp = tempfile::tempdir().unwrap();
    base(tmp.path());
    let cases: [(&str, String, &str); 6] = [
        (
            "unknown field",
            PROBLEM.replace("seed = 11", "seed = 11\ncolour = \"red\""),
            "colour",
        ),
        (
            "inverted bounds",
            PROBLEM.replace("min = 1.0\nmax = 3.5", "min = 3.5\nmax = 1.0"),
            "variable[0].min",
        ),
        (
            "unknown objective key",
            PROBLEM.replace(
                "flown.energy_per_km_j.mean\"",
                "flown.energy_per_parsec.mean\"",
            ),
            "objective.key",
        ),
        (
            "constraint of the wrong unit",
            PROBLEM.replace(
                "flown.progress_frac.mean <= 0.55",
                "flown.energy_j.mean <= 3 m/s",
            ),
            "constraints[0]",
        ),
        (
            "a bound the field cannot take",
            PROBLEM.replace("min = 0.25\nmax = 2.5", "min = -1.0\nmax = 2.5"),
            "variable[1]",
        ),
        (
            "no goal",
            PROBLEM.replace("goal = \"minimize\"", "goal = \"lowest\""),
            "objective.goal",
        ),
    ];
    for (what, body, names) in cases {
        let file = write(tmp.path(), "bad.toml", &body);
        let out = optimize(tmp.path(), &file, "bad-out", &[]);
        let err = String::from_utf8_lossy(&out.stderr);
        assert_eq!(out.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains(names), "{what}: {err}");
        assert!(!err.contains("panicked"), "{what}: {err}");
        assert!(
            !tmp.path().join("bad-out").exists(),
            "{what}: nothing is written"
        );
    }
}

#[test]
fn bundled_optimisations_load() {
    for name in ["optimise-sails.toml", "optimise-tether.toml"] {
        let p = root().join("scenarios/studies").join(name);
        skysail::optimize::load(&p, &[]).unwrap_or_else(|e| panic!("{name}: {e}"));
    }
}
