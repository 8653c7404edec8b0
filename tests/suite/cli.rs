//! Bad input: exit status 2, one clear message, no panic, nothing clobbered.

use crate::{root, run_in, skysail, SMALL};
use std::path::Path;
use std::process::Output;

fn assert_fails(out: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&out.stderr);
    assert_eq!(out.status.code(), Some(2), "stderr: {err}");
    assert!(!err.contains("panicked"), "panic: {err}");
    for n in needles {
        assert!(err.contains(n), "`{n}` missing from: {err}");
    }
}

fn scenario_with(dir: &Path, name: &str, extra: &str) -> String {
    let path = dir.join(name);
    std::fs::write(&path, format!("{SMALL}\n{extra}")).unwrap();
    path.to_str().unwrap().to_string()
}

#[test]
fn malformed_toml() {
    let dir = tempfile::tempdir().unwrap();
    let p = dir.path().join("broken.toml");
    std::fs::write(&p, "name = \"x\"\n[mission\nduration_s = 3").unwrap();
    assert_fails(
        &run_in(dir.path(), &["run", p.to_str().unwrap()]),
        &["broken.toml", "line 2"],
    );
}

#[test]
fn unknown_key() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario_with(dir.path(), "typo.toml", "[control]\nmodee = \"sail\"\n");
    assert_fails(
        &run_in(dir.path(), &["run", &p]),
        &["typo.toml", "unknown field `modee`"],
    );
}

#[test]
fn out_of_range_fields() {
    let dir = tempfile::tempdir().unwrap();
    let cases = [
        (
            "[aerostat.sails]\nchord_m = -2.0\n",
            "aerostat.sails.chord_m",
            "-2",
        ),
        (
            "[wind.speed]\ndistribution = \"weibull\"\nk = 0.1\nmean_mps = 4.0\n",
            "wind.speed.k",
            "0.1",
        ),
        (
            "[control]\nmode = \"rudder\"\n",
            "control.mode",
            "\"rudder\"",
        ),
        (
            "[aerostat.engines]\nefficiency = 1.5\n",
            "aerostat.engines.efficiency",
            "1.5",
        ),
    ];
    for (i, (extra, field, value)) in cases.iter().enumerate() {
        let p = scenario_with(dir.path(), &format!("bad{i}.toml"), extra);
        assert_fails(
            &run_in(dir.path(), &["run", &p]),
            &[&format!("bad{i}.toml"), field, value, "must be"],
        );
    }
    let mission = dir.path().join("mission.toml");
    std::fs::write(
        &mission,
        SMALL.replace(
            "duration_s = 120.0",
            "duration_s = 120.0\ncontrol_period_s = 0.07",
        ),
    )
    .unwrap();
    assert_fails(
        &run_in(dir.path(), &["run", mission.to_str().unwrap()]),
        &["mission.control_period_s", "0.07", "whole multiple"],
    );
}

#[test]
fn missing_scenario_and_table_files() {
    let dir = tempfile::tempdir().unwrap();
    assert_fails(
        &run_in(dir.path(), &["run", "nowhere.toml"]),
        &["nowhere.toml"],
    );
    let p = scenario_with(dir.path(), "t.toml", "[aero]\nsource = \"absent.csv\"\n");
    assert_fails(&run_in(dir.path(), &["run", &p]), &["absent.csv"]);
}

const HEADER: &str = "# rho_ref_kg_m3 = 1.225\nbeta_a_deg,gamma_s_deg,speed_mps,p1_n,p2_n,mp_nm\n";

fn grid(skip: Option<(i32, i32, i32)>, nan_at: Option<(i32, i32, i32)>, swap_beta: bool) -> String {
    let mut s = String::from(HEADER);
    for v in [2, 4] {
        for g in [-10, 0, 10] {
            let betas: Vec<i32> = if swap_beta {
                vec![-30, 30, 0]
            } else {
                vec![-30, 0, 30]
            };
            for b in betas {
                if skip == Some((b, g, v)) {
                    continue;
                }
                let p1 = if nan_at == Some((b, g, v)) {
                    "NaN".to_string()
                } else {
                    format!("{}", v * v)
                };
                s += &format!("{b},{g},{v},{p1},{},{}\n", -b, 2 * b);
            }
        }
    }
    s
}

#[test]
fn inconsistent_tables() {
    let dir = tempfile::tempdir().unwrap();
    let good = grid(None, None, false);
    let with_header = |extra: &str| good.replacen("beta_a_deg,", &format!("{extra}beta_a_deg,"), 1);
    let cases = [
        ("nan.csv", grid(None, Some((30, 0, 2)), false), vec!["nan.csv", "line 8", "p1_n", "not finite"]),
        ("nodensity.csv", good.replace("# rho_ref_kg_m3 = 1.225\n", ""), vec!["nodensity.csv", "rho_ref_kg_m3"]),
        ("key.csv", with_header("# force_axis = body\n"), vec!["key.csv", "line 2", "unknown header key `force_axis`"]),
        ("axes.csv", with_header("# force_axes = stability\n"), vec!["axes.csv", "line 2", "force_axes = stability", "`wind` or `body`"]),
        ("coef.csv", with_header("# values = coefficients\n# reference_area_m2 = 14.7\n"), vec!["coef.csv", "line 2", "reference_length_m"]),
        ("area.csv", with_header("# reference_area_m2 = 14.7\n"), vec!["area.csv", "line 2", "the values are dimensional"]),
        ("negative.csv", with_header("# values = coefficients\n# reference_area_m2 = -3\n# reference_length_m = 12\n"), vec!["negative.csv", "line 3", "reference_area_m2 = -3", "outside"]),
        ("twice.csv", with_header("# rho_ref_kg_m3 = 1.2\n"), vec!["twice.csv", "line 2", "contradicts 1.225 on line 1"]),
        ("columns.csv", with_header("# force_axes = body\n"), vec!["columns.csv", "missing column `fx_n`", "in body axes"]),
        ("moment.csv", with_header("# moment_reference_from_nose_m = far\n"), vec!["moment.csv", "line 2", "is not a number"]),
        ("repeat.csv", format!("{good}30,10,4,1,1,1\n"), vec!["repeat.csv", "line 21", "repeats line 20"]),
        ("speed.csv", good.replacen(",2,4,", ",0,4,", 1), vec!["speed.csv", "line 3", "speed_mps = 0 is outside [0.1, 100] m/s"]),
        ("sparse.csv", format!("{HEADER}0,0,2,1,1,1\n1,1,3,1,1,1\n2,2,4,1,1,1\n3,3,5,1,1,1\n4,4,6,1,1,1\n5,5,7,1,1,1\n6,6,8,1,1,1\n7,7,9,1,1,1\n"), vec!["sparse.csv", "do not form a grid", "8 of the 8 x 8 x 8"]),
        (
            "flat.csv",
            format!(
                "{HEADER}{}",
                (0..9).map(|i| format!("0,{},{},1,1,1\n", 10 * (i % 3), 2 + i / 3)).collect::<String>()
            ),
            vec!["flat.csv", "axis beta_a_deg has 1 distinct value(s) (0)"],
        ),
    ];
    for (name, text, needles) in cases {
        std::fs::write(dir.path().join(name), text).unwrap();
        assert_fails(&run_in(dir.path(), &["table", "check", name]), &needles);
        let p = scenario_with(
            dir.path(),
            &format!("{name}.toml"),
            &format!("[aero]\nsource = \"{name}\"\n"),
        );
        assert_fails(&run_in(dir.path(), &["run", &p]), &needles);
    }
    // Rows in any order, and a missing interior combination, are accepted:
    // the combination is interpolated and reported.
    for (name, text, says) in [
        ("good.csv", good.clone(), "0 interpolated"),
        ("order.csv", grid(None, None, true), "0 interpolated"),
        (
            "missing.csv",
            grid(Some((0, 10, 4)), None, false),
            "1 interpolated",
        ),
    ] {
        std::fs::write(dir.path().join(name), text).unwrap();
        let ok = run_in(dir.path(), &["table", "check", name]);
        crate::assert_success(&ok);
        let out = String::from_utf8_lossy(&ok.stdout);
        assert!(
            out.contains(says) && out.contains("every breakpoint on the grid"),
            "{name}: {out}"
        );
    }
}

#[test]
fn bad_flags() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario_with(dir.path(), "s.toml", "");
    assert_fails(
        &run_in(dir.path(), &["run", &p, "--trajectories", "many"]),
        &["--trajectories"],
    );
    assert_fails(
        &run_in(dir.path(), &["run", &p, "--precision", "f16"]),
        &["--precision"],
    );
    assert_fails(
        &run_in(dir.path(), &["run", &p, "--trajectories", "0"]),
        &["--trajectories", "0"],
    );
    assert_fails(
        &run_in(dir.path(), &["run", &p, "--threads", "0"]),
        &["--threads"],
    );
    assert_fails(&run_in(dir.path(), &["frobnicate"]), &["frobnicate"]);
}

#[test]
fn failed_run_keeps_earlier_results() {
    let dir = tempfile::tempdir().unwrap();
    let good = scenario_with(dir.path(), "good.toml", "");
    let ok = run_in(dir.path(), &["run", &good, "--quiet", "--out", "out"]);
    assert!(ok.status.success());
    let before = std::fs::read(dir.path().join("out/summary.json")).unwrap();
    let bad = scenario_with(dir.path(), "bad.toml", "[mission]\nstep_s = 0.0\n");
    let failed = run_in(dir.path(), &["run", &bad, "--out", "out"]);
    assert_eq!(failed.status.code(), Some(2));
    assert_eq!(
        std::fs::read(dir.path().join("out/summary.json")).unwrap(),
        before
    );
    assert!(dir.path().join("out/traces/trace-1.csv").exists());
    let leftovers: Vec<_> = std::fs::read_dir(dir.path().join("out"))
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().contains(".tmp"))
        .collect();
    assert!(leftovers.is_empty());
}

#[test]
fn run_writes_the_promised_files() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario_with(dir.path(), "s.toml", "");
    let ok = run_in(dir.path(), &["run", &p, "--quiet", "--trace", "3"]);
    crate::assert_success(&ok);
    let out = dir.path().join("reports/small");
    let summary: serde_json::Value =
        serde_json::from_slice(&std::fs::read(out.join("summary.json")).unwrap()).unwrap();
    for key in [
        "scenario",
        "backend",
        "adapter",
        "precision",
        "trajectories",
        "seed",
        "steps_per_trajectory",
        "wall_s",
        "throughput_traj_steps_per_s",
        "air_density_kg_m3",
        "outcomes",
        "success",
        "metrics",
        "metrics_flown",
        "wind_limit_mps",
        "representatives",
    ] {
        assert!(summary.get(key).is_some(), "summary.json lacks {key}");
    }
    let outcomes = [
        "completed",
        "off_track",
        "timed_out",
        "blown_off",
        "numerical",
        "pulled_down",
    ];
    for o in outcomes {
        assert!(summary["outcomes"][o].is_u64(), "outcomes lacks {o}");
    }
    let total: u64 = outcomes
        .iter()
        .map(|o| summary["outcomes"][o].as_u64().unwrap())
        .sum();
    assert_eq!(total, 64);
    let success = summary["success"]["p"].as_f64().unwrap();
    let ci = &summary["success"]["ci95"];
    assert!(ci[0].as_f64().unwrap() <= success && success <= ci[1].as_f64().unwrap());
    assert_eq!(summary["metrics"]["over"], "completed");
    assert_eq!(summary["metrics_flown"]["over"], "flown_to_end");
    assert_eq!(
        summary["metrics"]["n"].as_u64(),
        summary["outcomes"]["completed"].as_u64()
    );
    let energy = &summary["metrics"]["energy_j"];
    for key in [
        "n",
        "mean",
        "mean_ci95",
        "std",
        "p05",
        "p50",
        "p50_ci95",
        "p90",
        "p95",
        "p99",
        "min",
        "max",
    ] {
        assert!(energy.get(key).is_some(), "metric lacks {key}");
    }
    for key in ["p90", "p90_ci95", "p50", "p50_ci95"] {
        assert!(
            summary["wind_limit_mps"].get(key).is_some(),
            "wind_limit_mps lacks {key}"
        );
    }
    assert_eq!(summary["trajectories"], 64);
    let csv = std::fs::read_to_string(out.join("trajectories.csv")).unwrap();
    let header = csv.lines().next().unwrap();
    for col in [
        "id",
        "energy_j",
        "work_j",
        "cost",
        "rms_cross_track_m",
        "max_cross_track_m",
        "time_in_corridor_frac",
        "progress_frac",
        "outcome",
        "distance_flown_m",
        "energy_per_km_j",
        "mean_wind_speed_mps",
        "mean_wind_from_deg",
        "table_fallback_frac",
        "saturated_frac",
    ] {
        assert!(
            header.split(',').any(|c| c == col),
            "trajectories.csv lacks {col}"
        );
    }
    assert_eq!(csv.lines().count(), 65);
    for id in 0..3 {
        let t = std::fs::read_to_string(out.join(format!("traces/trace-{id}.csv"))).unwrap();
        assert!(t.starts_with("t_s,x_m,y_m,heading_deg,vx_mps,vy_mps,wind_x_mps,wind_y_mps,sail_deg,f1_n,f2_n,cross_track_m"));
        assert!(t.lines().count() > 100);
    }
    assert!(!out.join("traces/trace-3.csv").exists());
    assert!(out.join("index.html").exists() && out.join("tracks.svg").exists());
    let bare = run_in(
        dir.path(),
        &["run", &p, "--quiet", "--no-report", "--out", "bare"],
    );
    assert!(bare.status.success());
    assert!(
        dir.path().join("bare/summary.json").exists()
            && !dir.path().join("bare/index.html").exists()
    );
}

#[test]
fn wind_and_table_commands() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario_with(dir.path(), "s.toml", "");
    let ok = run_in(
        dir.path(),
        &[
            "wind",
            "sample",
            &p,
            "--trajectories",
            "3",
            "--out",
            "wind.csv",
            "--stride",
            "20",
        ],
    );
    crate::assert_success(&ok);
    let w = std::fs::read_to_string(dir.path().join("wind.csv")).unwrap();
    assert!(w.starts_with("t_s,trajectory,wind_east_mps,wind_north_mps,speed_mps,from_deg"));
    assert_eq!(w.lines().count(), 1 + 3 * 121);
    // The fit of the bundled record: JSON keys, and the block as a file.
    let record = root().join("scenarios/climates/synthetic-farm-2025.csv");
    let record = record.to_str().unwrap();
    let ok = run_in(
        dir.path(),
        &[
            "wind", "fit", record, "--months", "4-9", "--json", "--out", "fit.toml",
        ],
    );
    crate::assert_success(&ok);
    let j: serde_json::Value = serde_json::from_slice(&ok.stdout).unwrap();
    for key in ["k", "c", "calm_frac", "mean_mps", "sectors"] {
        assert!(!j[key].is_null(), "wind fit --json has no `{key}`");
    }
    assert_eq!(j["sectors"].as_array().unwrap().len(), 12);
    assert!(j["k"].as_f64().unwrap() > 1.5 && j["k"].as_f64().unwrap() < 2.5);
    let block = std::fs::read_to_string(dir.path().join("fit.toml")).unwrap();
    assert!(block.contains("[wind.speed]") && block.contains("distribution = \"sectors\""));
    let bad = run_in(dir.path(), &["wind", "fit", record, "--hours", "25"]);
    assert_eq!(bad.status.code(), Some(2));
    let e = String::from_utf8_lossy(&bad.stderr);
    assert!(e.contains("--hours") && e.contains("25"), "{e}");
    let crop = root().join("scenarios/crop-survey.toml");
    let ok = run_in(
        dir.path(),
        &["table", "export", crop.to_str().unwrap(), "--out", "t.csv"],
    );
    assert!(ok.status.success());
    let ok = run_in(dir.path(), &["table", "check", "t.csv"]);
    assert!(ok.status.success());
    let ok = run_in(dir.path(), &["table", "show"]);
    assert!(String::from_utf8_lossy(&ok.stdout).contains("builtin"));
    // A campaign-shaped export, checked back; a bad form flag is refused.
    let ok = run_in(
        dir.path(),
        &[
            "table",
            "export",
            "--out",
            "c.csv",
            "--force-axes",
            "body",
            "--values",
            "coefficients",
            "--reference-area-m2",
            "14.72",
            "--reference-length-m",
            "12",
            "--moment-reference-from-nose-m",
            "0",
            "--beta-deg=-30,-10,0,10,30",
            "--gamma-deg=-15,0,15",
            "--speed-mps",
            "2.5,5,10",
        ],
    );
    crate::assert_success(&ok);
    let c = std::fs::read_to_string(dir.path().join("c.csv")).unwrap();
    assert!(
        c.contains("# force_axes = body")
            && c.contains("beta_a_deg,gamma_s_deg,speed_mps,c_x,c_y,c_n")
    );
    assert_eq!(
        c.lines().filter(|l| !l.starts_with('#')).count(),
        1 + 5 * 3 * 3
    );
    let ok = run_in(dir.path(), &["table", "check", "c.csv"]);
    crate::assert_success(&ok);
    assert!(String::from_utf8_lossy(&ok.stdout).contains("resampling error at the file's 45 rows"));
    let bad = run_in(
        dir.path(),
        &[
            "table",
            "export",
            "--out",
            "x.csv",
            "--values",
            "coefficients",
        ],
    );
    assert_eq!(bad.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&bad.stderr).contains("--reference-area-m2"));
    // The bundled campaign drawn with its own rows over the curves.
    let cfd = root().join("scenarios/cfd-example/scenario.toml");
    let ok = run_in(
        dir.path(),
        &["table", "plot", cfd.to_str().unwrap(), "--out", "cfd.svg"],
    );
    crate::assert_success(&ok);
    let svg = std::fs::read_to_string(dir.path().join("cfd.svg")).unwrap();
    assert!(svg.contains("file&apos;s rows") || svg.contains("file's rows"));
}

#[test]
fn bundled_scenarios_load() {
    for (name, file) in [
        ("crop-survey", "crop-survey.toml"),
        ("forest-transect", "forest-transect.toml"),
        ("crop-survey-measured", "crop-survey-measured.toml"),
        ("cfd-example", "cfd-example/scenario.toml"),
    ] {
        let path = root().join(format!("scenarios/{file}"));
        let run = skysail::scenario::load(&path, &Default::default()).unwrap();
        assert_eq!(run.name, name);
    }
}

#[test]
fn missing_gpu_is_a_clear_error_and_auto_falls_back() {
    let dir = tempfile::tempdir().unwrap();
    let p = scenario_with(dir.path(), "s.toml", "");
    let hidden = |args: &[&str]| {
        skysail()
            .current_dir(dir.path())
            .env("VK_ICD_FILENAMES", "/nonexistent.json")
            .env("VK_DRIVER_FILES", "/nonexistent.json")
            .args(args)
            .output()
            .unwrap()
    };
    assert_fails(
        &hidden(&["run", &p, "--backend", "gpu"]),
        &["no GPU adapter"],
    );
    let auto = hidden(&["run", &p, "--backend", "auto", "--out", "auto"]);
    assert!(auto.status.success());
    assert!(String::from_utf8_lossy(&auto.stderr).contains("backend: cpu"));
    let summary = std::fs::read_to_string(dir.path().join("auto/summary.json")).unwrap();
    assert!(summary.contains("\"backend\": \"cpu\""));
    assert_fails(
        &run_in(
            dir.path(),
            &["run", &p, "--backend", "gpu", "--precision", "f64"],
        ),
        &["--precision", "f32"],
    );
}
