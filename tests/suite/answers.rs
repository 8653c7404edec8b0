//! The answers layer: outcome classes, runs in which nothing completes,
//! replay of single trajectories, and the scenario as run.

use crate::{skysail, SMALL};
use skysail::model::flight::{flight_init, flight_step, Context, Outcome, TrajectoryConsts};
use skysail::scenario::{self, Overrides};
use std::path::{Path, PathBuf};

/// A wind the reference aerostat cannot hold against, from ahead of the path.
const GALE: &str = "[wind.speed]\ndistribution = \"fixed\"\nspeed_mps = 20.0\n[wind.direction]\ndistribution = \"fixed\"\nfrom_deg = 60.0\n";

/// SMALL with `mission` and extra sections replaced or added.
fn scenario(dir: &Path, file: &str, duration_s: f64, extra: &str) -> PathBuf {
    let text = SMALL.replace("duration_s = 120.0", &format!("duration_s = {duration_s}"));
    let p = dir.join(file);
    std::fs::write(&p, format!("{text}\n{extra}")).unwrap();
    p
}

fn run(dir: &Path, scenario: &Path, out: &str, extra: &[&str]) -> std::process::Output {
    skysail()
        .current_dir(dir)
        .arg("run")
        .arg(scenario)
        .args(["--quiet", "--backend", "cpu", "--out", out])
        .args(extra)
        .output()
        .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn constructed_states_are_classified() {
    let run =
        scenario::from_str(SMALL, "small.toml", Path::new("."), &Overrides::default()).unwrap();
    let ctx = Context::<f64>::new(&run.plan);
    let tc = TrajectoryConsts::<f64>::new(&run.plan, 0);
    let start = flight_init(&ctx, &tc, 0);
    assert!(!start.done());
    let mut f = start;
    f.s.vel.x = f64::NAN;
    flight_step(&ctx, &tc.consts(0), &mut f, true);
    assert_eq!(f.ended, Some(Outcome::Numerical));
    let mut f = start;
    f.s.pos.x = 1e6;
    flight_step(&ctx, &tc.consts(0), &mut f, true);
    assert_eq!(f.ended, Some(Outcome::BlownOff));
    // At rest on the end point with the progress made: completed.
    let mut f = start;
    f.s.pos = skysail::model::real::V2::new(150.0, 60.0);
    f.progress = 205.0;
    f.mseg = 1;
    flight_step(&ctx, &tc.consts(0), &mut f, true);
    assert_eq!(f.ended, Some(Outcome::Completed));
    // Past the end by more than the corridor half-width: not completed.
    let mut f = start;
    f.s.pos = skysail::model::real::V2::new(150.0, 75.0);
    f.progress = 205.0;
    f.mseg = 1;
    flight_step(&ctx, &tc.consts(0), &mut f, true);
    assert_eq!(f.ended, None);
}

#[test]
fn nothing_completes_and_all_blown_off_runs_still_render() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        (
            scenario(tmp.path(), "gale.toml", 400.0, GALE),
            "gale",
            "blown_off",
        ),
        (
            scenario(tmp.path(), "short.toml", 20.0, ""),
            "short",
            "timed_out",
        ),
    ];
    for (file, out, outcome) in &cases {
        let ok = run(tmp.path(), file, out, &[]);
        crate::assert_success(&ok);
        let dir = tmp.path().join(out);
        let s = json(&dir.join("summary.json"));
        assert_eq!(s["outcomes"]["completed"], 0, "{out}");
        assert_eq!(s["outcomes"][*outcome], 64, "{out}");
        assert_eq!(s["metrics"]["n"], 0);
        assert!(s["metrics"]["energy_j"]["mean"].is_null());
        assert_eq!(s["success"]["p"], 0.0);
        assert!(s["wind_limit_mps"]["p90"].is_null());
        assert!(s["wind_limit_mps"]["note"].is_string());
        assert!(s["representatives"]["median_energy"].is_null());
        let worst = s["representatives"]["worst_failure"].as_u64().unwrap();
        assert!(dir.join(format!("traces/trace-{worst}.csv")).exists());
        let html = std::fs::read_to_string(dir.join("index.html")).unwrap();
        assert!(html.contains("id=\"nothing-completed\""), "{out}");
        assert!(html.contains(&format!("--only {worst}")));
        // Every number in every output is finite or absent.
        let csv = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
        assert!(!csv.contains("NaN") && !csv.contains("inf"));
        let again = skysail().arg("report").arg(&dir).output().unwrap();
        crate::assert_success(&again);
    }
    // A timed-out run's energy is summarised over the trajectories flown to
    // their end; a blown-off run has none.
    let s = json(&tmp.path().join("short/summary.json"));
    assert_eq!(s["metrics_flown"]["n"], 64);
    assert!(
        s["metrics_flown"]["energy_j"]["mean_ci95"][0]
            .as_f64()
            .unwrap()
            > 0.0
    );
    let s = json(&tmp.path().join("gale/summary.json"));
    assert_eq!(s["metrics_flown"]["n"], 0);
}

/// The rows of a run's `trajectories.csv` as (outcome, coverage, progress).
fn coverage_rows(dir: &Path) -> Vec<(String, f64, f64)> {
    let text = std::fs::read_to_string(dir.join("trajectories.csv")).unwrap();
    let header: Vec<&str> = text.lines().next().unwrap().split(',').collect();
    let col = |name: &str| header.iter().position(|c| *c == name).unwrap();
    let (o, c, p) = (
        col("outcome"),
        col("corridor_coverage_frac"),
        col("progress_frac"),
    );
    text.lines()
        .skip(1)
        .map(|l| {
            let v: Vec<&str> = l.split(',').collect();
            (
                v[o].to_string(),
                v[c].parse().unwrap(),
                v[p].parse().unwrap(),
            )
        })
        .collect()
}

#[test]
fn a_mission_that_reaches_the_end_outside_its_corridor_is_off_track() {
    let tmp = tempfile::tempdir().unwrap();
    // A corridor of 2 m: the turbulent wind takes many missions out of it
    // on the way, and some of them back in by the end.
    let tight = SMALL.replace(
        "corridor_half_width_m = 10.0",
        "corridor_half_width_m = 2.0",
    );
    let file = tmp.path().join("tight.toml");
    std::fs::write(&file, &tight).unwrap();
    let out = skysail()
        .current_dir(tmp.path())
        .arg("run")
        .arg(&file)
        .args(["--backend", "cpu", "--out", "tight"])
        .args(["--require", "outcomes.off_track >= 1"])
        .output()
        .unwrap();
    crate::assert_success(&out);
    let rows = coverage_rows(&tmp.path().join("tight"));
    let off = rows.iter().filter(|r| r.0 == "off_track").count();
    let done = rows.iter().filter(|r| r.0 == "completed").count();
    assert!(
        off >= 5 && done >= 5,
        "{done} completed, {off} off track of {}",
        rows.len()
    );
    for (outcome, coverage, progress) in &rows {
        assert!((0.0..=1.0).contains(coverage) && coverage <= &(progress + 1e-9));
        match outcome.as_str() {
            "off_track" => assert!(*coverage < 0.95 && *progress > 0.9, "{coverage} {progress}"),
            "completed" => assert!(*coverage >= 0.95, "{coverage}"),
            _ => {}
        }
    }
    // Every outcome class in the console line, with its count.
    let console = String::from_utf8_lossy(&out.stdout);
    assert!(
        console.contains(&format!("completed {done}, off track {off}, timed out ")),
        "{console}"
    );
    let s = json(&tmp.path().join("tight/summary.json"));
    assert_eq!(s["outcomes"]["off_track"], off);
    assert!(
        s["metrics"]["corridor_coverage_frac"]["min"]
            .as_f64()
            .unwrap()
            >= 0.95
    );
    // The off-track tracks are drawn, and a replay prints the outcome.
    let tracks = std::fs::read_to_string(tmp.path().join("tight/tracks.csv")).unwrap();
    assert!(tracks.contains(",off_track,"));
    let id = rows.iter().position(|r| r.0 == "off_track").unwrap();
    let replay = run(tmp.path(), &file, "replay", &["--only", &id.to_string()]);
    crate::assert_success(&replay);
    assert_eq!(coverage_rows(&tmp.path().join("replay"))[0], rows[id]);
    // Asking for no coverage: the same trajectories, all of them completed.
    let lax = tmp.path().join("lax.toml");
    std::fs::write(
        &lax,
        tight.replace("[mission]\n", "[mission]\nmin_corridor_coverage = 0.0\n"),
    )
    .unwrap();
    crate::assert_success(&run(tmp.path(), &lax, "lax", &[]));
    let lax_rows = coverage_rows(&tmp.path().join("lax"));
    assert_eq!(lax_rows.len(), rows.len());
    for (a, b) in rows.iter().zip(&lax_rows) {
        assert_eq!((a.1, a.2), (b.1, b.2));
        let expected = if a.0 == "off_track" {
            "completed"
        } else {
            &a.0
        };
        assert_eq!(b.0, expected);
    }
}

#[test]
fn only_replays_the_same_trajectories() {
    let tmp = tempfile::tempdir().unwrap();
    let file = scenario(tmp.path(), "s.toml", 120.0, "");
    crate::assert_success(&run(tmp.path(), &file, "full", &["--trace", "64"]));
    let ok = run(tmp.path(), &file, "replay", &["--only", "5,40,17"]);
    crate::assert_success(&ok);
    let rows = |dir: &str| -> Vec<String> {
        std::fs::read_to_string(tmp.path().join(dir).join("trajectories.csv"))
            .unwrap()
            .lines()
            .map(String::from)
            .collect()
    };
    let (full, replay) = (rows("full"), rows("replay"));
    assert_eq!(replay.len(), 4);
    assert_eq!(full[0], replay[0]);
    for (k, id) in [5usize, 17, 40].iter().enumerate() {
        assert_eq!(replay[k + 1], full[id + 1], "trajectory {id}");
        let trace = |dir: &str| {
            std::fs::read(tmp.path().join(dir).join(format!("traces/trace-{id}.csv"))).unwrap()
        };
        assert_eq!(trace("replay"), trace("full"), "trace {id}");
    }
    let s = json(&tmp.path().join("replay/summary.json"));
    assert_eq!(s["replayed_ids"], serde_json::json!([5, 17, 40]));
    assert_eq!(s["trajectories"], 3);
    assert_eq!(s["replay_of"], 64);
    // Its page and summary.md say what it is, name the run and the ids, and
    // give each trajectory's row: no rate or interval over chosen ones, and
    // only the track figures and each one's trace.
    let page = std::fs::read_to_string(tmp.path().join("replay/index.html")).unwrap();
    let md = std::fs::read_to_string(tmp.path().join("replay/summary.md")).unwrap();
    for (text, what) in [(&page, "page"), (&md, "summary.md")] {
        assert!(
            text.contains("A replay of 3 trajectories of the run")
                && text.contains("(64 trajectories)"),
            "{what}: {text}"
        );
        assert!(
            !text.contains("Wilson") && !text.contains("Mission success"),
            "{what}: {text}"
        );
    }
    assert!(page.contains("trajectories 5, 17, 40"), "{page}");
    for id in [5, 17, 40] {
        assert!(page.contains(&format!("<tr id=\"row-{id}\">")), "{page}");
        assert!(md.contains(&format!("\n| {id} | ")), "{md}");
        assert!(tmp.path().join(format!("replay/trace-{id}.svg")).is_file());
    }
    assert!(tmp.path().join("replay/tracks.svg").is_file());
    for absent in ["envelope.svg", "energy.svg", "trace_median.svg"] {
        assert!(!tmp.path().join("replay").join(absent).exists(), "{absent}");
    }
    // The console gives each replayed trajectory's row: its outcome as in
    // the full run's trajectories.csv.
    let loud = skysail()
        .current_dir(tmp.path())
        .arg("run")
        .arg(&file)
        .args(["--backend", "cpu", "--out", "loud", "--only", "40,5"])
        .output()
        .unwrap();
    crate::assert_success(&loud);
    let console = String::from_utf8_lossy(&loud.stdout);
    for id in [5usize, 40] {
        let outcome = full[id + 1].split(',').nth(1).unwrap().to_string();
        assert!(
            console.contains(&format!("trajectory {id}: {outcome}, energy ")),
            "{console}"
        );
    }
    assert!(!console.contains("mission success"), "{console}");
    let bad = run(tmp.path(), &file, "bad", &["--only", "64"]);
    assert_eq!(bad.status.code(), Some(2));
    let err = String::from_utf8_lossy(&bad.stderr);
    assert!(err.contains("--only") && err.contains("0 to 63"), "{err}");
}

#[test]
fn written_scenario_reproduces_the_run_with_its_overrides() {
    let tmp = tempfile::tempdir().unwrap();
    let file = scenario(tmp.path(), "s.toml", 60.0, "");
    let ok = run(
        tmp.path(),
        &file,
        "a",
        &["--seed", "77", "--trajectories", "9"],
    );
    crate::assert_success(&ok);
    let written = tmp.path().join("a/scenario.toml");
    let text = std::fs::read_to_string(&written).unwrap();
    assert!(
        text.contains("seed = 77") && text.contains("trajectories = 9"),
        "{text}"
    );
    assert!(
        text.contains("name = \"small\""),
        "the rest of the text is kept"
    );
    crate::assert_success(&run(tmp.path(), &written, "b", &[]));
    let csv =
        |d: &str| std::fs::read_to_string(tmp.path().join(d).join("trajectories.csv")).unwrap();
    assert_eq!(csv("a"), csv("b"));
    let s = json(&tmp.path().join("b/summary.json"));
    assert_eq!(
        (s["seed"].as_u64(), s["trajectories"].as_u64()),
        (Some(77), Some(9))
    );
}

#[test]
fn a_study_with_a_case_that_never_completes_finishes() {
    let tmp = tempfile::tempdir().unwrap();
    scenario(
        tmp.path(),
        "base.toml",
        400.0,
        "[wind.direction]\ndistribution = \"fixed\"\nfrom_deg = 60.0\n",
    );
    let study = tmp.path().join("study.toml");
    std::fs::write(
        &study,
        "base = \"base.toml\"\ntrajectories = 8\n[[axis]]\nname = \"wind\"\npath = \"wind.speed\"\nreplace = true\n[axis.options]\ncalm = { distribution = \"fixed\", speed_mps = 0.5 }\ngale = { distribution = \"fixed\", speed_mps = 20.0 }\n",
    )
    .unwrap();
    let ok = skysail()
        .current_dir(tmp.path())
        .args([
            "sweep",
            "study.toml",
            "--backend",
            "cpu",
            "--out",
            "out",
            "--quiet",
        ])
        .output()
        .unwrap();
    crate::assert_success(&ok);
    let s = json(&tmp.path().join("out/study.json"));
    let gale = &s["cases"][1];
    assert_eq!(gale["outcomes"]["completed"], 0);
    assert_eq!(gale["above_threshold"], false);
    assert!(gale["energy_j"]["mean"].is_null());
    let html = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    assert!(html.contains("class=\"below\""));
    assert!(s["provenance"]["engines"][0]
        .as_str()
        .unwrap()
        .starts_with("cpu"));
}

#[test]
fn outputs_reference_names_every_column_and_key() {
    let doc = std::fs::read_to_string(crate::root().join("docs/outputs.md")).unwrap();
    let named = |k: &str| doc.contains(&format!("`{k}`"));
    for c in skysail::report::csv::TRAJECTORY_COLUMNS
        .iter()
        .chain(skysail::report::csv::TRACE_COLUMNS.iter())
    {
        assert!(named(c), "docs/outputs.md does not define column `{c}`");
    }
    let tmp = tempfile::tempdir().unwrap();
    let file = scenario(tmp.path(), "s.toml", 60.0, "");
    crate::assert_success(&run(tmp.path(), &file, "out", &["--trajectories", "8"]));
    let s = json(&tmp.path().join("out/summary.json"));
    for (key, value) in s.as_object().unwrap() {
        assert!(
            doc.contains(key.as_str()),
            "docs/outputs.md does not define `{key}`"
        );
        if let Some(inner) = value.as_object() {
            for k in inner.keys() {
                assert!(
                    doc.contains(k.as_str()),
                    "docs/outputs.md does not define `{key}.{k}`"
                );
            }
        }
    }
}

#[test]
fn a_wind_limit_is_stated_only_where_the_run_establishes_it() {
    let tmp = tempfile::tempdir().unwrap();
    let limit = |file: &Path, out: &str| {
        let ok = skysail()
            .current_dir(tmp.path())
            .arg("run")
            .arg(file)
            .args(["--backend", "cpu", "--no-report", "--out", out])
            .output()
            .unwrap();
        crate::assert_success(&ok);
        let console = String::from_utf8_lossy(&ok.stdout).to_string();
        let s = json(&tmp.path().join(out).join("summary.json"));
        (s["wind_limit_mps"].clone(), console)
    };
    // Long enough that 3 of 64 fail: too few failures for a limit.
    let (w, console) = limit(&scenario(tmp.path(), "long.toml", 400.0, ""), "long");
    assert_eq!(w["p90_status"], "too_few_failures", "{w}");
    assert!(w["p90"].is_null() && w["min_p90"].is_null() && w["fit"].is_null());
    let why = format!("{} failures of 64, fewer than the 5", w["failures"]);
    assert!(w["note"].as_str().unwrap().contains(&why), "{w}");
    assert!(
        console.contains("90 % wind limit not established"),
        "{console}"
    );
    // Short: light winds time out and a few missions in the strongest
    // winds fail too. The monotonicity test refuses one logistic curve;
    // the spline holds 90 % from about 2 to about 7 m/s, but with 11
    // failures in 64 its band cannot tell the two ends apart: no limit
    // is claimed, and the page gives the bins.
    let (w, console) = limit(&scenario(tmp.path(), "short.toml", 100.0, ""), "short");
    assert_eq!(
        (&w["shape"], &w["trend"], &w["p90_status"]),
        (&"spline".into(), &"peaks".into(), &"unseparated".into()),
        "{}",
        w["checks"]
    );
    assert!(w["checks"]["monotone"]["p"].as_f64().unwrap() < 0.05, "{w}");
    assert!(w["min_p90"].is_null() && w["p90"].is_null(), "{w}");
    let r = &w["ranges_90"][0];
    let (from, to) = (
        r["from_mps"].as_f64().unwrap(),
        r["to_mps"].as_f64().unwrap(),
    );
    assert!(1.5 < from && from < 3.0 && 6.0 < to && to < 8.0, "{r}");
    assert!(
        console.contains("cannot tell the range's two ends apart"),
        "{console}"
    );
    assert!(
        console.contains("success by mean wind: 0.0-0.5 m/s 0 % of 2"),
        "{console}"
    );
    // The bundled towed survey loses missions as the wind grows (off its
    // lines in fresh wind): its highest wind for 90 % success is
    // established, and a gate reads it.
    let towed = crate::root().join("scenarios/towed-survey.toml");
    let ok = skysail()
        .current_dir(tmp.path())
        .arg("run")
        .arg(&towed)
        .args([
            "--backend",
            "cpu",
            "--no-report",
            "--quiet",
            "--trajectories",
            "200",
        ])
        .args([
            "--out",
            "towed",
            "--require",
            "wind_limit_mps.p90_ci95.lo >= 2 m/s",
        ])
        .output()
        .unwrap();
    crate::assert_success(&ok);
    let s = json(&tmp.path().join("towed/summary.json"));
    let w = &s["wind_limit_mps"];
    assert_eq!(
        (&w["trend"], &w["p90_status"]),
        (&"falls".into(), &"established".into()),
        "{w}"
    );
    let (v, ci) = (w["p90"].as_f64().unwrap(), &w["p90_ci95"]);
    assert!(
        ci[0].as_f64().unwrap() < v && v < ci[1].as_f64().unwrap(),
        "{w}"
    );
    assert!(w["min_p90"].is_null());
    assert_eq!(s["gates"][0]["pass"], true, "{}", s["gates"]);
}

#[test]
fn sensitivity_ranks_the_input_a_constructed_case_makes_dominant() {
    let tmp = tempfile::tempdir().unwrap();
    // One wind direction, no turbulence or drift, and the spread put in
    // one input at a time: the input given the spread must rank first.
    let case = |name: &str, speed: &str, drag: f64, n: u32| {
        let extra = format!(
            "[wind.speed]\n{speed}\n[wind.direction]\ndistribution = \"fixed\"\nfrom_deg = 250.0\n\
             [wind.turbulence]\nmodel = \"none\"\n[wind.drift]\nspeed_sigma_mps = 0.0\ndirection_sigma_deg = 0.0\n\
             [monte_carlo]\ntrajectories = {n}\nseed = 5\nmass_sigma_frac = 0.1\ndrag_sigma_frac = {drag}\n"
        );
        let text = SMALL.replace("[monte_carlo]\ntrajectories = 64\nseed = 11\n", "");
        let p = tmp.path().join(format!("{name}.toml"));
        std::fs::write(&p, format!("{text}\n{extra}")).unwrap();
        let out = run(tmp.path(), &p, name, &["--no-report"]);
        crate::assert_success(&out);
        let s = json(&tmp.path().join(name).join("summary.json"));
        let md = std::fs::read_to_string(tmp.path().join(name).join("summary.md")).unwrap();
        (s["sensitivity"].clone(), md)
    };
    let effect = |s: &serde_json::Value, part: &str, key: &str| {
        s[part]["effects"]
            .as_array()
            .unwrap()
            .iter()
            .find(|e| e["key"] == key)
            .unwrap_or_else(|| panic!("no {key} in {s}"))
            .clone()
    };
    // A fixed mean wind, the drag factor spread wide (sigma 0.3) and the
    // mass factor less (0.1).
    let (s, md) = case(
        "drag",
        "distribution = \"fixed\"\nspeed_mps = 6.5",
        0.3,
        160,
    );
    assert_eq!(s["energy"]["status"], "established", "{s}");
    let drag = effect(&s, "energy", "drag_scale");
    assert_eq!(drag["rank"], 1, "{s}");
    assert!(drag["ci95"][0].as_f64().unwrap() > 0.5, "{drag}");
    assert_eq!(effect(&s, "energy", "mass_scale")["rank"], 2, "{s}");
    let held: Vec<&str> = s["held"]
        .as_array()
        .unwrap()
        .iter()
        .map(|v| v.as_str().unwrap())
        .collect();
    for k in [
        "mean_wind_speed_mps",
        "wind_offset_sin",
        "turbulence_rms_mps",
        "drift_mean_mps",
        "gust_mean_mps",
    ] {
        assert!(held.contains(&k), "{k} varies in {s}");
    }
    assert!(md.contains("most sensitive to drag scale"), "{md}");
    // No failure: success is said not to be estimated, and why.
    assert_eq!(s["success"]["status"], "too_few_events", "{s}");
    assert!(s["success"]["effects"].as_array().unwrap().is_empty());
    let why = s["success"]["reason"].as_str().unwrap();
    assert!(why.contains("0 failures for 2 inputs"), "{why}");
    // The spread moved to the mean wind (Weibull, k = 2): it ranks first for
    // energy and for success (fewer successes in stronger wind), and the
    // drag factor, nearly fixed now, ranks below it.
    let (s, _) = case(
        "wind",
        "distribution = \"weibull\"\nk = 2.0\nmean_mps = 10.0",
        0.02,
        300,
    );
    assert_eq!(
        effect(&s, "energy", "mean_wind_speed_mps")["rank"],
        1,
        "{s}"
    );
    assert!(effect(&s, "energy", "drag_scale")["rank"].as_u64().unwrap() > 1);
    assert_eq!(s["success"]["status"], "established", "{s}");
    let wind = effect(&s, "success", "mean_wind_speed_mps");
    assert_eq!(wind["rank"], 1, "{s}");
    assert!(wind["ci95"][1].as_f64().unwrap() < 0.0, "{wind}");
}

/// `skysail bench --coverage`: disjoint batches of one pool, each batch's
/// interval of the 90 % wind limit counted against the pool's limit. At a
/// CI-sized count the study shows its bookkeeping; its level is measured
/// at 200 batches (docs/outputs.md, "How far to trust the wind limit") and
/// the method's in the unit test `the_limits_interval_covers_the_true_limit`.
#[test]
fn the_coverage_study_counts_intervals_against_the_pools_limit() {
    let towed = crate::root().join("scenarios/towed-survey.toml");
    let out = skysail()
        .arg("bench")
        .arg(&towed)
        .args(["--backend", "cpu", "--coverage", "8", "--batch", "150,250"])
        .arg("--json")
        .output()
        .unwrap();
    crate::assert_success(&out);
    let r: serde_json::Value = serde_json::from_slice(&out.stdout).unwrap();
    assert_eq!(r["pool"], 2000, "{r}");
    let limit = r["long_run"]["limit_mps"].as_f64().unwrap();
    assert!(limit > 1.0 && limit < 20.0, "{r}");
    let batches = r["batches"].as_array().unwrap();
    assert_eq!(batches.len(), 2, "{r}");
    for (b, size) in batches.iter().zip([150, 250]) {
        assert_eq!(
            (b["trajectories"].as_u64(), b["replications"].as_u64()),
            (Some(size), Some(8)),
            "{b}"
        );
        let n = |k: &str| b[k].as_u64().unwrap();
        assert!(n("established") >= 4, "{b}");
        assert_eq!(
            n("covered") + n("above") + n("below"),
            n("established"),
            "{b}"
        );
        assert!(
            n("logistic") + n("spline") <= 8 && n("success_covered") <= 8,
            "{b}"
        );
        let c = b["coverage"].as_f64().unwrap();
        assert!(
            (c - n("covered") as f64 / n("established") as f64).abs() < 1e-12,
            "{b}"
        );
    }
    // No batches: refused, naming the flag.
    let calm = skysail()
        .args(["bench", "--backend", "cpu", "--coverage", "0"])
        .output()
        .unwrap();
    assert_eq!(calm.status.code(), Some(2));
    assert!(
        String::from_utf8_lossy(&calm.stderr).contains("--coverage"),
        "{calm:?}"
    );
}
