//! Studies: common random numbers, table changes with sail size, agreement
//! with single runs, resume, and errors before anything runs.

use crate::{root, skysail, SMALL};
use skysail::model::aero::{self, GridSpec};
use skysail::model::design::Design;
use std::path::Path;

fn write_study(dir: &Path, body: &str) -> std::path::PathBuf {
    std::fs::write(dir.join("base.toml"), SMALL).unwrap();
    let p = dir.join("study.toml");
    std::fs::write(
        &p,
        format!("base = \"base.toml\"\ntrajectories = 24\n{body}"),
    )
    .unwrap();
    p
}

fn sweep(dir: &Path, study: &Path, out: &str) -> std::process::Output {
    skysail()
        .current_dir(dir)
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--backend",
            "cpu",
            "--out",
            out,
        ])
        .output()
        .unwrap()
}

fn json(path: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(path).unwrap()).unwrap()
}

#[test]
fn identical_cases_have_exactly_zero_paired_difference() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"scale\"\npath = \"aerostat.sails.scale\"\nvalues = [1.0, 1.0]\n",
    );
    let ok = sweep(tmp.path(), &study, "out");
    crate::assert_success(&ok);
    let s = json(&tmp.path().join("out/study.json"));
    let second = &s["cases"][1];
    for d in second["vs_baseline"].as_array().unwrap() {
        assert_eq!(d["mean"].as_f64().unwrap(), 0.0, "{d}");
        assert_eq!(d["paired_ci95"][0].as_f64().unwrap(), 0.0);
        assert_eq!(d["paired_ci95"][1].as_f64().unwrap(), 0.0);
    }
    let csv = std::fs::read_to_string(tmp.path().join("out/cases.csv")).unwrap();
    assert_eq!(csv.lines().count(), 3);
    let html = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    roxmltree::Document::parse_with_options(
        &html,
        roxmltree::ParsingOptions {
            allow_dtd: true,
            ..Default::default()
        },
    )
    .unwrap();
    for f in ["cases.svg", "paired.svg"] {
        roxmltree::Document::parse(
            &std::fs::read_to_string(tmp.path().join("out").join(f)).unwrap(),
        )
        .unwrap();
    }
}

#[test]
fn sail_scale_changes_the_table_as_geometry_says() {
    let table = |scale: f64| {
        let mut d = Design::reference();
        d.sails.chord_m *= scale;
        d.sails.span_m *= scale;
        d.sails.thickness_m *= scale;
        if scale == 0.0 {
            d.sails.count = 0;
        }
        aero::builtin_table(&d, 1.225, &GridSpec::default()).lookup_at_density(1.225)
    };
    let g = 20f64.to_radians();
    // Scale 0: no sail contribution, whatever the sail angle.
    let bare = table(0.0);
    for b in [-1.0, 0.0, 0.4, 2.5] {
        assert_eq!(bare.table_lookup(b, g, 5.0), bare.table_lookup(b, 0.0, 5.0));
    }
    // Larger sails: more side force and more yaw authority per sail angle.
    let (one, big) = (table(1.0), table(1.5));
    let side = |t: &aero::Lookup<f64>| t.table_lookup(0.0, g, 5.0)[1].abs();
    let yaw = |t: &aero::Lookup<f64>| {
        (t.table_lookup(0.0, g, 5.0)[2] - t.table_lookup(0.0, -g, 5.0)[2]).abs()
    };
    assert!(
        side(&big) > 1.5 * side(&one),
        "side force {} vs {}",
        side(&big),
        side(&one)
    );
    assert!(
        yaw(&big) > yaw(&one),
        "yaw authority {} vs {}",
        yaw(&big),
        yaw(&one)
    );
    // The scenario field does the same through the study path.
    let run = skysail::scenario::from_str(
        &format!("{SMALL}\n[aerostat.sails]\nscale = 0.0\n"),
        "s.toml",
        Path::new("."),
        &Default::default(),
    )
    .unwrap();
    assert_eq!(run.plan.design.sails.count, 0);
}

#[test]
fn a_case_equals_the_same_scenario_run_alone_and_resume_skips_it() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.3]\n",
    );
    let ok = sweep(tmp.path(), &study, "out");
    crate::assert_success(&ok);
    let case = tmp.path().join("out/cases/c01-q=0.3");
    let alone = skysail()
        .current_dir(tmp.path())
        .args([
            "run",
            case.join("scenario.toml").to_str().unwrap(),
            "--backend",
            "cpu",
            "--quiet",
            "--no-report",
            "--out",
            "alone",
        ])
        .output()
        .unwrap();
    crate::assert_success(&alone);
    assert_eq!(
        std::fs::read_to_string(case.join("trajectories.csv")).unwrap(),
        std::fs::read_to_string(tmp.path().join("alone/trajectories.csv")).unwrap()
    );
    // Re-running reuses both cases; removing one recomputes only that one.
    let again = sweep(tmp.path(), &study, "out");
    let text = String::from_utf8_lossy(&again.stdout);
    assert_eq!(text.matches("reused").count(), 2, "{text}");
    std::fs::remove_dir_all(tmp.path().join("out/cases/c00-q=0.0")).unwrap();
    let third = sweep(tmp.path(), &study, "out");
    let text = String::from_utf8_lossy(&third.stdout);
    assert_eq!(text.matches("reused").count(), 1, "{text}");
    assert!(
        json(&tmp.path().join("out/study.json"))["cases"][1]["reused"]
            .as_bool()
            .unwrap()
    );
    // Different settings are not reused.
    let bigger = skysail()
        .current_dir(tmp.path())
        .args([
            "sweep",
            study.to_str().unwrap(),
            "--backend",
            "cpu",
            "--trajectories",
            "30",
            "--out",
            "out",
        ])
        .output()
        .unwrap();
    assert_eq!(
        String::from_utf8_lossy(&bigger.stdout)
            .matches("reused")
            .count(),
        0
    );
}

#[test]
fn malformed_studies_fail_before_anything_runs() {
    let tmp = tempfile::tempdir().unwrap();
    let cases = [
        ("[[axis]]\npath = \"control.speeed_mps\"\nvalues = [1.0]\n", "speeed_mps"),
        ("[[axis]]\npath = \"control.q\"\nvalues = []\n", "at least one value"),
        ("[[axis]]\npath = \"control.q\"\nvalues = [-1.0]\n", "control.q"),
        ("[[axis]]\npath = \"control.q\"\n", "exactly one of `values` or `options`"),
        ("", "at least one axis"),
        ("baseline = { q = 5.0 }\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0]\n", "baseline.q"),
        ("[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 1.0]\n[[contrast]]\na = { q = 0.0 }\nb = { qq = 1.0 }\n", "contrast[0].b.qq"),
        ("[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 1.0]\n[[contrast]]\na = { q = 0.0 }\nb = { q = 0.0 }\n", "contrast[0]"),
        ("[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 1.0]\n[[contrast]]\na = { q = 0.0 }\nb = { q = 2.0 }\n", "contrast[0].b.q"),
        ("until = [\"success.ci95.half <= \"]\n[[axis]]\npath = \"control.q\"\nvalues = [0.0]\n", "until[0]"),
        ("until = [\"case:c00-q=0.0:success.p >= 0.5\"]\n[[axis]]\npath = \"control.q\"\nvalues = [0.0]\n", "until[0]"),
        ("until = [\"success.ci95.half <= 0.1\"]\nmax_trajectories = 10\n[[axis]]\npath = \"control.q\"\nvalues = [0.0]\n", "max_trajectories"),
        ("max_trajectories = 100\n[[axis]]\npath = \"control.q\"\nvalues = [0.0]\n", "max_trajectories"),
    ];
    for (i, (body, needle)) in cases.iter().enumerate() {
        let study = write_study(tmp.path(), body);
        let out = format!("out{i}");
        let r = sweep(tmp.path(), &study, &out);
        let err = String::from_utf8_lossy(&r.stderr);
        assert_eq!(r.status.code(), Some(2), "case {i}: {err}");
        assert!(
            err.contains(needle) && err.contains("study.toml") && !err.contains("panicked"),
            "case {i}: {err}"
        );
        assert!(!tmp.path().join(out).exists(), "case {i} wrote output");
    }
}

#[test]
fn bundled_studies_load() {
    for name in ["sail-size", "q-tradeoff", "climates", "free-vs-tethered"] {
        let s = skysail::study::load(
            &root().join(format!("scenarios/studies/{name}.toml")),
            Some(10),
            &[],
        )
        .unwrap();
        assert!(s.cases.len() >= 10, "{name}: {} cases", s.cases.len());
    }
}

#[test]
fn an_empty_replacing_option_removes_the_table() {
    // free-vs-tethered's `free` option is an empty `[tether]` with replace:
    // those cases fly free, the others on the base's line.
    let s = skysail::study::load(
        &root().join("scenarios/studies/free-vs-tethered.toml"),
        Some(10),
        &[],
    )
    .unwrap();
    assert_eq!(s.cases.len(), 36);
    for c in &s.cases {
        let free = c.labels.iter().any(|(a, l)| a == "flight" && l == "free");
        assert_eq!(c.run.plan.tether.is_none(), free, "{}", c.name);
        // The free-lift axis reaches free and tethered cases alike, and
        // the buoyancy control holds the altitude in both.
        let lift: f64 = c
            .labels
            .iter()
            .find(|(a, _)| a == "free lift")
            .unwrap()
            .1
            .parse()
            .unwrap();
        assert_eq!(c.run.plan.free_lift_n(), lift, "{}", c.name);
        assert!(c.run.plan.vertical.as_ref().unwrap().buoyancy.is_some());
        assert_eq!(c.toml.contains("[tether]"), !free, "{}", c.name);
        assert_eq!(c.run.plan.design.fins.count, 2, "{}", c.name);
    }
}

#[test]
fn resume_refuses_a_changed_case_and_recomputes_it_once_moved_out() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.3]\n",
    );
    crate::assert_success(&sweep(tmp.path(), &study, "out"));
    let cases_csv = || std::fs::read_to_string(tmp.path().join("out/cases.csv")).unwrap();
    let original = cases_csv();
    let case = tmp.path().join("out/cases/c01-q=0.3");
    let other = tmp.path().join("out/cases/c00-q=0.0");
    let manifest = json(&case.join("manifest.json"));
    assert_eq!(manifest["engine"], "cpu f32");
    assert!(
        manifest["files"]["trajectories.csv"][1]
            .as_str()
            .unwrap()
            .len()
            == 64
    );
    let csv = std::fs::read_to_string(case.join("trajectories.csv")).unwrap();
    let half: String = csv
        .lines()
        .take(csv.lines().count() / 2)
        .map(|l| format!("{l}\n"))
        .collect();
    type Tamper<'a> = (&'a str, Box<dyn Fn() + 'a>);
    let tampered: [Tamper; 3] = [
        (
            "trajectories.csv",
            Box::new(|| std::fs::write(case.join("trajectories.csv"), &half).unwrap()),
        ),
        (
            "summary.json",
            Box::new(|| {
                let s = std::fs::read_to_string(case.join("summary.json")).unwrap();
                std::fs::write(
                    case.join("summary.json"),
                    s.replacen("\"seed\": 1", "\"seed\": 1 ", 1),
                )
                .unwrap()
            }),
        ),
        (
            "trajectories.csv",
            Box::new(|| {
                std::fs::copy(
                    other.join("trajectories.csv"),
                    case.join("trajectories.csv"),
                )
                .map(|_| ())
                .unwrap()
            }),
        ),
    ];
    for (file, tamper) in tampered {
        tamper();
        // A changed file is in the way: named, and the study left as it is
        // (docs/safety.md) ...
        let before = crate::snapshot(&tmp.path().join("out"));
        let refused = sweep(tmp.path(), &study, "out");
        let err = String::from_utf8_lossy(&refused.stderr);
        assert_eq!(refused.status.code(), Some(2), "{err}");
        assert!(
            err.contains(&format!(
                "cases/c01-q=0.3/{file} (changed since skysail wrote it)"
            )),
            "{err}"
        );
        assert_eq!(crate::snapshot(&tmp.path().join("out")), before);
        // ... until it is moved out: then the case is verified, found
        // incomplete and flown again.
        std::fs::remove_file(case.join(file)).unwrap();
        let again = sweep(tmp.path(), &study, "out");
        crate::assert_success(&again);
        let text = String::from_utf8_lossy(&again.stdout);
        assert!(
            text.contains(&format!("{file} is missing; recomputing")),
            "{text}"
        );
        assert_eq!(text.matches("reused").count(), 1, "{text}");
        assert_eq!(
            cases_csv(),
            original,
            "cases.csv restored after {file} was tampered with"
        );
    }
}

#[test]
fn a_measured_case_reads_its_record_from_the_study_and_reproduces_alone() {
    let tmp = tempfile::tempdir().unwrap();
    // The record beside the study, named relative to it.
    let data = tmp.path().join("data");
    std::fs::create_dir(&data).unwrap();
    std::fs::copy(
        root().join("scenarios/climates/synthetic-farm-2025.csv"),
        data.join("farm.csv"),
    )
    .unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"climate\"\npath = \"wind\"\nreplace = true\n\
         [axis.options.record]\nsource = \"measured\"\nfile = \"data/farm.csv\"\nmonths = \"6\"\n\
         [axis.options.breeze]\nspeed = { distribution = \"fixed\", speed_mps = 3.0 }\n",
    );
    let ok = sweep(tmp.path(), &study, "out");
    crate::assert_success(&ok);
    let case = tmp.path().join("out/cases/c00-climate=record");
    let rows = std::fs::read_to_string(case.join("trajectories.csv")).unwrap();
    let column = rows
        .lines()
        .next()
        .unwrap()
        .split(',')
        .position(|c| c == "start_time")
        .unwrap();
    let starts: Vec<&str> = rows
        .lines()
        .skip(1)
        .map(|l| l.split(',').nth(column).unwrap())
        .collect();
    assert_eq!(starts.len(), 24);
    assert!(
        starts.iter().all(|s| s.starts_with("2025-06-")),
        "{starts:?}"
    );
    // The case's own scenario runs from anywhere and gives the same rows.
    let elsewhere = tempfile::tempdir().unwrap();
    std::fs::copy(
        case.join("scenario.toml"),
        elsewhere.path().join("case.toml"),
    )
    .unwrap();
    let alone = skysail()
        .current_dir(elsewhere.path())
        .args([
            "run",
            "case.toml",
            "--backend",
            "cpu",
            "--out",
            "alone",
            "--quiet",
            "--no-report",
        ])
        .output()
        .unwrap();
    crate::assert_success(&alone);
    assert_eq!(
        std::fs::read_to_string(elsewhere.path().join("alone/trajectories.csv")).unwrap(),
        rows
    );
    // A changed record changes the case's key: resume flies it again.
    let mut text = std::fs::read_to_string(data.join("farm.csv")).unwrap();
    text = text.replacen("2025-06-01T12:00+01:00,", "2025-06-01T12:00+01:00,1", 1);
    std::fs::write(data.join("farm.csv"), text).unwrap();
    let again = sweep(tmp.path(), &study, "out");
    crate::assert_success(&again);
    let s = json(&tmp.path().join("out/study.json"));
    assert_eq!(s["cases"][0]["reused"], false);
    assert_eq!(s["cases"][1]["reused"], true);
}

#[test]
fn a_contrast_of_two_cases_equals_compare_of_their_folders() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"scale\"\npath = \"aerostat.sails.scale\"\nvalues = [0.5, 1.0]\n\
         [[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.5, 2.0]\n\
         [[contrast]]\na = { scale = 0.5 }\nb = { scale = 1.0 }\n",
    );
    crate::assert_success(&sweep(tmp.path(), &study, "out"));
    let s = json(&tmp.path().join("out/study.json"));
    let contrasts = s["contrasts"].as_array().unwrap();
    // One contrast per level of the axis the contrast does not name.
    assert_eq!(contrasts.len(), 2, "{contrasts:?}");
    assert!(contrasts[0]["label"].as_str().unwrap().contains("(q 0.5)"));
    let md = std::fs::read_to_string(tmp.path().join("out/summary.md")).unwrap();
    assert!(md.contains("### Contrasts"), "{md}");
    for c in contrasts {
        let (a, b) = (c["a"].as_str().unwrap(), c["b"].as_str().unwrap());
        let cases = tmp.path().join("out/cases");
        let out = format!("cmp-{a}");
        let r = skysail()
            .current_dir(tmp.path())
            .arg("compare")
            .arg(cases.join(a))
            .arg(cases.join(b))
            .args(["--out", &out, "--quiet"])
            .output()
            .unwrap();
        crate::assert_success(&r);
        let mut alone = json(&tmp.path().join(&out).join("compare.json"));
        let mut of_study = c.clone();
        of_study.as_object_mut().unwrap().remove("label");
        of_study.as_object_mut().unwrap().remove("family");
        alone.as_object_mut().unwrap().remove("label");
        assert_eq!(alone, of_study);
        assert_eq!(alone["paired"], true);
        assert!(md.contains(alone["verdict"].as_str().unwrap()));
    }
    // The answer first: one family for the one [[contrast]], its counts
    // those of the contrasts' own intervals, on the page and in summary.md.
    let rollup = s["rollup"].as_array().unwrap();
    assert_eq!(rollup.len(), 1, "{rollup:?}");
    let f = &rollup[0];
    assert_eq!(f["family"], "scale: 1.0 against 0.5");
    assert_eq!(
        (f["contrasts"].as_u64(), f["paired"].as_u64()),
        (Some(2), Some(2))
    );
    for t in f["tallies"].as_array().unwrap() {
        let q = t["quantity"].as_str().unwrap();
        let (mut higher, mut lower, mut same, mut none) = (0, 0, 0, 0);
        for c in contrasts {
            let (d, ci) = if q == "success" {
                (&c["success"]["difference"], &c["success"]["ci95"])
            } else {
                let m = c["metrics"]
                    .as_array()
                    .unwrap()
                    .iter()
                    .find(|m| m["metric"] == q)
                    .unwrap();
                (&m["difference"], &m["ci95"])
            };
            let (Some(d), Some(lo), Some(hi)) = (d.as_f64(), ci[0].as_f64(), ci[1].as_f64()) else {
                none += 1;
                continue;
            };
            if lo <= 0.0 && 0.0 <= hi {
                same += 1;
            } else if d > 0.0 {
                higher += 1;
            } else {
                lower += 1;
            }
        }
        assert_eq!(
            (
                t["b_higher"].as_u64(),
                t["b_lower"].as_u64(),
                t["no_difference"].as_u64(),
                t["not_compared"].as_u64()
            ),
            (Some(higher), Some(lower), Some(same), Some(none)),
            "{q}: {t}"
        );
    }
    let sentence = f["sentence"].as_str().unwrap();
    assert!(
        md.contains(&format!("### The answer\n\n- {sentence}")),
        "{md}"
    );
    let page = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    assert!(page.contains("<ul id=\"rollup\">"), "{page}");
    // Without a [[contrast]], one factor at a time: each case against the
    // case with the baseline's level of one axis, the other held.
    let plain = write_study(
        tmp.path(),
        "[[axis]]\nname = \"scale\"\npath = \"aerostat.sails.scale\"\nvalues = [0.5, 1.0]\n\
         [[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.5, 2.0]\n",
    );
    crate::assert_success(&sweep(tmp.path(), &plain, "plain"));
    let s = json(&tmp.path().join("plain/study.json"));
    let labels: Vec<&str> = s["contrasts"]
        .as_array()
        .unwrap()
        .iter()
        .map(|c| c["label"].as_str().unwrap())
        .collect();
    assert_eq!(
        labels,
        [
            "scale: 1.0 against 0.5 (q 0.5)",
            "scale: 1.0 against 0.5 (q 2.0)",
            "q: 2.0 against 0.5 (scale 0.5)",
            "q: 2.0 against 0.5 (scale 1.0)",
        ]
    );
    let families: Vec<&str> = s["rollup"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f["family"].as_str().unwrap())
        .collect();
    assert_eq!(families, ["scale: 1.0 against 0.5", "q: 2.0 against 0.5"]);
}

#[test]
fn compare_pairs_only_runs_of_one_mission_in_one_climate() {
    let tmp = tempfile::tempdir().unwrap();
    let base = SMALL.replace("trajectories = 64", "trajectories = 8");
    let variants = [
        ("a", String::new()),
        // Another design: paired.
        ("design", "[control]\nq = 0.5\n".to_string()),
        // Another climate on the same path: unpaired, with the reason.
        (
            "climate",
            "[wind.speed]\ndistribution = \"weibull\"\nk = 2.0\nmean_mps = 6.0\n".to_string(),
        ),
    ];
    let fly = |name: &str, text: &str| {
        std::fs::write(tmp.path().join(format!("{name}.toml")), text).unwrap();
        let file = format!("{name}.toml");
        let mut args = crate::quiet_cpu("run", &file, name);
        args.push("--no-report");
        crate::assert_success(&crate::run_in(tmp.path(), &args));
    };
    for (name, extra) in &variants {
        fly(name, &format!("{base}\n{extra}"));
    }
    // Another mission: the same aerostat and climate on another path.
    fly("path", &base.replace("[150.0, 60.0]]", "[150.0, 90.0]]"));
    let compare = |b: &str, extra: &[&str]| {
        let out = format!("a-{b}");
        let mut args = vec!["compare", "a", b, "--out", out.as_str()];
        args.extend_from_slice(extra);
        let r = crate::run_in(tmp.path(), &args);
        (r, tmp.path().join(&out))
    };
    let (r, out) = compare("design", &[]);
    crate::assert_success(&r);
    assert_eq!(json(&out.join("compare.json"))["paired"], true);
    let (r, out) = compare("climate", &[]);
    crate::assert_success(&r);
    let c = json(&out.join("compare.json"));
    assert_eq!(c["paired"], false);
    let why = c["unpaired_because"].as_str().unwrap();
    assert!(why.starts_with("their climates differ (`wind"), "{why}");
    assert!(c["verdict"]
        .as_str()
        .unwrap()
        .contains("unpaired, as their climates differ"));
    // Different missions are refused, naming both and the remedy, and
    // nothing is written ...
    let (r, out) = compare("path", &[]);
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    let err = String::from_utf8_lossy(&r.stderr);
    assert!(
        err.contains("they fly different paths (`path.points_m`") && err.contains("--unpaired"),
        "{err}"
    );
    assert!(!out.exists());
    // ... unless asked for, unpaired, with the reason.
    let (r, out) = compare("path", &["--unpaired"]);
    crate::assert_success(&r);
    let c = json(&out.join("compare.json"));
    assert_eq!(c["paired"], false);
    assert!(c["success"]["mcnemar_p"].is_null());
    assert!(c["verdict"]
        .as_str()
        .unwrap()
        .contains("unpaired, as they fly different paths"));
}

/// The sail-size study's half sails (c02) against the paper's (c04) in the
/// moderate climate: the half sails use more energy and track worse in
/// most pairs, and the verdict says so on the median paired difference,
/// naming it, where the mean paired difference once called it no
/// difference.
#[test]
fn half_sails_use_more_energy_by_the_median_paired_difference() {
    let tmp = tempfile::tempdir().unwrap();
    let bundled = std::fs::read_to_string(root().join("scenarios/studies/sail-size.toml")).unwrap();
    let study = bundled
        .replace(
            "base = \"../crop-survey.toml\"",
            &format!("base = {:?}", root().join("scenarios/crop-survey.toml")),
        )
        .replace("values = [0.0, 0.5, 1.0, 1.5, 2.0]", "values = [0.5, 1.0]");
    // The moderate climate only: the gusty one is the table's last.
    let study = study[..study.find("[axis.options.gusty]").unwrap()].to_string();
    std::fs::write(tmp.path().join("sail-size.toml"), &study).unwrap();
    crate::assert_success(&sweep(tmp.path(), &tmp.path().join("sail-size.toml"), "s"));
    let case = |scale: &str| {
        format!(
            "s/cases/c0{}-sail_scale={scale}-climate=moderate",
            if scale == "0.5" { 0 } else { 1 }
        )
    };
    let r = crate::run_in(
        tmp.path(),
        &["compare", &case("1.0"), &case("0.5"), "--out", "c"],
    );
    crate::assert_success(&r);
    let c = json(&tmp.path().join("c/compare.json"));
    assert_eq!(c["paired"], true);
    let metric = |name: &str| {
        c["metrics"]
            .as_array()
            .unwrap()
            .iter()
            .find(|m| m["metric"] == name)
            .unwrap()
            .clone()
    };
    for name in ["energy_j", "rms_cross_track_m"] {
        let m = metric(name);
        assert_eq!(m["statistic"], "hodges_lehmann_signed_rank", "{m}");
        let (lo, higher) = (
            m["ci95"][0].as_f64().unwrap(),
            m["b_higher"].as_f64().unwrap(),
        );
        assert!(lo > 0.0 && higher > 0.6, "{name}: {m}");
        // The median paired difference lies inside its interval, and the
        // mean stays in the file.
        let d = m["difference"].as_f64().unwrap();
        assert!(lo <= d && d <= m["ci95"][1].as_f64().unwrap(), "{m}");
        assert!(m["mean_difference"].as_f64().is_some(), "{m}");
    }
    let verdict = c["verdict"].as_str().unwrap();
    assert!(
        verdict.contains(
            "by the median paired difference (Hodges-Lehmann, Wilcoxon signed-rank 95 % interval)"
        ) && verdict.contains("more energy (higher in")
            && !verdict.contains("no difference in energy"),
        "{verdict}"
    );
}

#[test]
fn compare_of_a_run_with_itself_finds_no_difference() {
    let tmp = tempfile::tempdir().unwrap();
    std::fs::write(tmp.path().join("s.toml"), SMALL).unwrap();
    let fly = |out: &str, seed: &str| {
        let r = skysail()
            .current_dir(tmp.path())
            .args([
                "run",
                "s.toml",
                "--backend",
                "cpu",
                "--no-report",
                "--quiet",
                "--seed",
                seed,
                "--out",
                out,
            ])
            .output()
            .unwrap();
        crate::assert_success(&r);
    };
    fly("a", "11");
    fly("b", "12");
    let compare = |a: &str, b: &str, out: &str| {
        let r = skysail()
            .current_dir(tmp.path())
            .args(["compare", a, b, "--out", out])
            .output()
            .unwrap();
        crate::assert_success(&r);
        (
            json(&tmp.path().join(out).join("compare.json")),
            String::from_utf8_lossy(&r.stdout).to_string(),
        )
    };
    let (c, stdout) = compare("a", "a", "self");
    assert_eq!(c["paired"], true);
    assert_eq!(c["success"]["difference"], 0.0);
    assert_eq!(c["success"]["mcnemar_p"], 1.0);
    for m in c["metrics"].as_array().unwrap() {
        assert_eq!(m["difference"], 0.0, "{m}");
        assert_eq!(
            (&m["ci95"][0], &m["ci95"][1]),
            (&0.0.into(), &0.0.into()),
            "{m}"
        );
    }
    assert!(stdout.contains("no difference in any metric"), "{stdout}");
    let md = std::fs::read_to_string(tmp.path().join("self/summary.md")).unwrap();
    assert!(
        md.contains("median paired difference B - A (Hodges-Lehmann"),
        "{md}"
    );
    assert!(
        md.contains("mean paired difference (bootstrap 95 % interval)"),
        "{md}"
    );
    // Another seed shares no random numbers: unpaired, and said so.
    let (c, stdout) = compare("a", "b", "other");
    assert_eq!(c["paired"], false);
    assert!(c["success"]["mcnemar_p"].is_null());
    assert!(
        stdout.contains("unpaired, as their seeds differ (11 and 12)"),
        "{stdout}"
    );
    // A folder that is not a run is refused, naming it.
    let r = skysail()
        .current_dir(tmp.path())
        .args(["compare", "a", "nowhere", "--out", "x"])
        .output()
        .unwrap();
    assert_eq!(
        r.status.code(),
        Some(2),
        "{}",
        String::from_utf8_lossy(&r.stderr)
    );
    assert!(String::from_utf8_lossy(&r.stderr).contains("nowhere"));
    assert!(!tmp.path().join("x").exists());
}

#[test]
fn until_flies_each_case_to_its_precision_and_resume_reuses_it() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "until = [\"success.ci95.half <= 0.05\"]\nmax_trajectories = 400\n\
         [[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.3]\n",
    );
    let ok = sweep(tmp.path(), &study, "out");
    crate::assert_success(&ok);
    for case in ["c00-q=0.0", "c01-q=0.3"] {
        let dir = tmp.path().join("out/cases").join(case);
        let s = json(&dir.join("summary.json"));
        let u = &s["until"];
        let batches = u["batches"].as_array().unwrap();
        // The first batch is the study's 24; the last is the count flown.
        assert_eq!(batches[0], 24, "{u}");
        assert_eq!(batches.last().unwrap(), &s["trajectories"], "{u}");
        let half = (s["success"]["ci95"][1].as_f64().unwrap()
            - s["success"]["ci95"][0].as_f64().unwrap())
            / 2.0;
        assert_eq!(u["met"], half <= 0.05, "{s}");
        let n = s["trajectories"].as_u64().unwrap();
        assert!(n > 24 && n <= 400, "{n}");
        // The case's folder is a fixed-count run of the count it needed.
        let fixed = skysail()
            .current_dir(tmp.path())
            .args(["run", dir.join("scenario.toml").to_str().unwrap()])
            .args(["--backend", "cpu", "--quiet", "--no-report", "--out"])
            .arg(format!("fixed-{case}"))
            .output()
            .unwrap();
        crate::assert_success(&fixed);
        assert_eq!(
            std::fs::read_to_string(dir.join("trajectories.csv")).unwrap(),
            std::fs::read_to_string(tmp.path().join(format!("fixed-{case}/trajectories.csv")))
                .unwrap()
        );
    }
    let again = sweep(tmp.path(), &study, "out");
    let text = String::from_utf8_lossy(&again.stdout);
    assert_eq!(text.matches("reused").count(), 2, "{text}");
    // Other targets are other settings: nothing is reused.
    let tighter = std::fs::read_to_string(&study)
        .unwrap()
        .replace("<= 0.05", "<= 0.04");
    std::fs::write(&study, tighter).unwrap();
    let third = sweep(tmp.path(), &study, "out");
    let text = String::from_utf8_lossy(&third.stdout);
    assert_eq!(text.matches("reused").count(), 0, "{text}");
}

/// The case table's columns against the baseline are paired only where
/// the case's trajectories are pairs of the baseline's: a case in another
/// climate is not, says why, and gives no paired difference.
#[test]
fn a_case_in_another_climate_is_not_paired_with_the_baseline() {
    let tmp = tempfile::tempdir().unwrap();
    let study = write_study(
        tmp.path(),
        "[[axis]]\nname = \"wind\"\npath = \"wind.speed\"\nreplace = true\n\
         [axis.options]\nlight = { distribution = \"fixed\", speed_mps = 3.0 }\n\
         fresh = { distribution = \"fixed\", speed_mps = 6.0 }\n\
         [[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.5, 2.0]\n",
    );
    crate::assert_success(&sweep(tmp.path(), &study, "out"));
    let s = json(&tmp.path().join("out/study.json"));
    let cases = s["cases"].as_array().unwrap();
    let baseline = s["baseline"].as_str().unwrap();
    let wind = |c: &serde_json::Value| c["levels"][0][1].as_str().unwrap().to_string();
    let base_wind = wind(cases.iter().find(|c| c["name"] == baseline).unwrap());
    let csv = std::fs::read_to_string(tmp.path().join("out/cases.csv")).unwrap();
    let header: Vec<&str> = csv.lines().next().unwrap().split(',').collect();
    let col = |k: &str| header.iter().position(|h| *h == k).unwrap();
    let page = std::fs::read_to_string(tmp.path().join("out/index.html")).unwrap();
    for c in cases {
        let why = &c["vs_baseline_unpaired_because"];
        let row = csv
            .lines()
            .find(|l| l.starts_with(&format!("{},", c["name"].as_str().unwrap())))
            .unwrap();
        let cell = |k: &str| row.split(',').nth(col(k)).unwrap().to_string();
        if wind(c) == base_wind {
            assert!(why.is_null(), "{c}");
            assert!(!cell("energy_j_median_diff").is_empty(), "{row}");
        } else {
            let why = why.as_str().unwrap();
            assert!(why.starts_with("their climates differ"), "{why}");
            assert_eq!(cell("energy_j_median_diff"), "", "{row}");
            // The unpaired interval of success stays (no mission in the
            // fresh wind completes, so energy has none).
            assert!(!cell("success_unpaired_lo").is_empty(), "{row}");
            assert!(row.contains("their climates differ"), "{row}");
        }
    }
    assert!(
        page.contains("not paired: their climates differ"),
        "the page says why"
    );
}
