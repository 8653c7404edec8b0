//! What a run may never do to a user's files: replace a folder skysail did
//! not write, write where a received scenario chooses, lose the previous
//! run when killed mid-swap, echo the bytes of a file it was pointed at, or
//! merge shards whose files changed. And what it must say instead: a clean
//! exit-2 error naming the field, value and valid range.

use crate::{assert_success, fly, quiet_cpu, root, run_in, skysail, small, snapshot, SMALL};
use std::path::Path;
use std::process::Output;

fn refused(out: &Output, needle: &str) -> String {
    let err = String::from_utf8_lossy(&out.stderr).into_owned();
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(
        err.contains(needle) && !err.contains("panicked"),
        "wanted `{needle}` in: {err}"
    );
    err
}

/// A folder of a user's own: a thesis and its data.
fn user_folder(at: &Path) {
    std::fs::create_dir_all(at.join("data")).unwrap();
    std::fs::write(at.join("thesis.tex"), "\\documentclass{article}\n").unwrap();
    std::fs::write(at.join("data/measurements.csv"), "t,x\n0,1\n").unwrap();
}

#[test]
fn a_folder_skysail_did_not_write_is_refused_and_left_as_it_was() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let thesis = d.join("thesis");
    user_folder(&thesis);
    let before = snapshot(&thesis);
    let out = run_in(d, &["run", "s.toml", "--backend", "cpu", "--out", "thesis"]);
    refused(&out, "skysail did not write");
    assert_eq!(snapshot(&thesis), before);
    // The same folder named absolutely, and by merge, report and sweep.
    let abs = thesis.display().to_string();
    let out = run_in(d, &["run", "s.toml", "--backend", "cpu", "--out", &abs]);
    refused(&out, "skysail did not write");
    let out = run_in(d, &["report", &abs]);
    assert_eq!(out.status.code(), Some(2));
    std::fs::write(
        d.join("study.toml"),
        "base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n",
    )
    .unwrap();
    let out = run_in(
        d,
        &["sweep", "study.toml", "--backend", "cpu", "--out", &abs],
    );
    refused(&out, "skysail did not write");
    let out = run_in(
        d,
        &[
            "sweep",
            "study.toml",
            "--backend",
            "cpu",
            "--case",
            "0",
            "--out",
            &abs,
        ],
    );
    refused(&out, "skysail did not write");
    assert_eq!(snapshot(&thesis), before);
    // A parent of the working directory is never replaced, marked or not.
    let inner = d.join("work");
    std::fs::create_dir_all(&inner).unwrap();
    small(&inner, "");
    std::fs::write(d.join(".skysail"), "").unwrap();
    let out = run_in(
        &inner,
        &[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--out",
            &d.display().to_string(),
        ],
    );
    refused(&out, "holds the working directory");
    assert!(inner.join("s.toml").exists() && thesis.join("thesis.tex").exists());
}

#[test]
fn empty_and_own_folders_are_replaced() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    std::fs::create_dir_all(d.join("empty")).unwrap();
    assert_success(&fly(d, "empty", &[]));
    assert!(d.join("empty/.skysail").is_file() && d.join("empty/summary.json").is_file());
    // A run into its own earlier folder replaces it; a file a person added
    // to it is in the way (tests/suite/ownership.rs), and once moved out the
    // folder is replaced.
    std::fs::write(d.join("empty/notes.txt"), "x").unwrap();
    refused(
        &fly(d, "empty", &["--seed", "5"]),
        "notes.txt (not written by skysail)",
    );
    std::fs::remove_file(d.join("empty/notes.txt")).unwrap();
    assert_success(&fly(d, "empty", &["--seed", "5"]));
    // merge and report write the marker too; a study's folder and cases too.
    assert_success(&run_in(d, &["report", "empty"]));
    assert!(d.join("empty/.skysail").is_file());
    std::fs::write(
        d.join("study.toml"),
        "base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n",
    )
    .unwrap();
    assert_success(&run_in(
        d,
        &[
            "sweep",
            "study.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--case",
            "0",
            "--out",
            "st",
        ],
    ));
    assert_success(&run_in(d, &quiet_cpu("sweep", "study.toml", "st")));
    assert!(d.join("st/.skysail").is_file() && d.join("st/cases/c00-q=0.0/.skysail").is_file());
}

#[test]
fn single_files_replace_only_what_skysail_wrote() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let record = root()
        .join("scenarios/climates/synthetic-farm-2025.csv")
        .display()
        .to_string();
    let scenario = root()
        .join("scenarios/crop-survey.toml")
        .display()
        .to_string();
    for args in [
        vec!["table", "export", "--out", "f"],
        vec!["table", "plot", "--out", "f"],
        vec![
            "wind",
            "sample",
            &scenario,
            "--trajectories",
            "1",
            "--stride",
            "100",
            "--out",
            "f",
        ],
        vec!["wind", "fit", &record, "--out", "f"],
    ] {
        std::fs::write(d.join("f"), "a user's file\n").unwrap();
        refused(&run_in(d, &args), "not a file skysail wrote");
        assert_eq!(
            std::fs::read_to_string(d.join("f")).unwrap(),
            "a user's file\n"
        );
        // Its own file it replaces.
        std::fs::remove_file(d.join("f")).unwrap();
        assert_success(&run_in(d, &args));
        assert_success(&run_in(d, &args));
    }
}

#[test]
fn output_dir_in_a_scenario_stays_below_its_folder() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let victim = d.join("victim");
    user_folder(&victim);
    let before = snapshot(&victim);
    for dir in [
        victim.display().to_string(),
        "../victim".into(),
        "a/../../victim".into(),
        "".into(),
    ] {
        let sub = d.join("received");
        std::fs::create_dir_all(&sub).unwrap();
        let text = SMALL
            .replace("trajectories = 64", "trajectories = 4")
            .replace(
                "[output]\ntraces = 2",
                &format!("[output]\ntraces = 2\ndir = {dir:?}"),
            );
        std::fs::write(sub.join("s.toml"), text).unwrap();
        let out = run_in(d, &["run", "received/s.toml", "--backend", "cpu"]);
        refused(&out, "output.dir");
    }
    assert_eq!(snapshot(&victim), before);
    // A relative dir resolves against the scenario's own folder, and the
    // written scenario.toml no longer names it.
    let sub = d.join("received");
    let text = SMALL
        .replace("trajectories = 64", "trajectories = 4")
        .replace(
            "[output]\ntraces = 2",
            "[output]\ntraces = 2\ndir = \"results/here\"",
        );
    std::fs::write(sub.join("s.toml"), text).unwrap();
    assert_success(&run_in(
        d,
        &["run", "received/s.toml", "--backend", "cpu", "--quiet"],
    ));
    let written = std::fs::read_to_string(sub.join("results/here/scenario.toml")).unwrap();
    assert!(!written.contains("results/here"), "{written}");
}

#[test]
fn symlinks_are_resolved_and_two_spellings_share_one_lock() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "real", &[]));
    std::os::unix::fs::symlink(d.join("real"), d.join("link")).unwrap();
    assert_success(&fly(d, "link", &["--seed", "3"]));
    // The link stays a link, and the folder it points at got the new run.
    assert!(std::fs::symlink_metadata(d.join("link"))
        .unwrap()
        .file_type()
        .is_symlink());
    assert!(std::fs::read_to_string(d.join("real/scenario.toml"))
        .unwrap()
        .contains("seed = 3"));
    // A link to a user's folder is refused like the folder.
    user_folder(&d.join("mine"));
    std::os::unix::fs::symlink(d.join("mine"), d.join("to-mine")).unwrap();
    let out = run_in(
        d,
        &["run", "s.toml", "--backend", "cpu", "--out", "to-mine"],
    );
    refused(&out, "skysail did not write");
    // The lock of `real` holds against `link`, `./real` and the absolute path.
    let lock = std::fs::File::create(d.join(".real.lock")).unwrap();
    lock.lock().unwrap();
    let abs = d.join("real").display().to_string();
    for spelling in ["link", "./real", abs.as_str(), "sub/../real"] {
        std::fs::create_dir_all(d.join("sub")).unwrap();
        let out = run_in(d, &["run", "s.toml", "--backend", "cpu", "--out", spelling]);
        refused(&out, "another skysail process");
    }
}

#[test]
fn a_run_killed_between_its_renames_is_restored_by_the_next() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "out", &[]));
    let before = std::fs::read(d.join("out/trajectories.csv")).unwrap();
    let killed = skysail()
        .current_dir(d)
        .env("SKYSAIL_TEST_ABORT_BETWEEN_RENAMES", "1")
        .args([
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--out",
            "out",
            "--seed",
            "9",
        ])
        .output()
        .unwrap();
    assert!(!killed.status.success());
    assert!(
        !d.join("out").exists(),
        "the kill came after the first rename"
    );
    let left: Vec<String> = std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.starts_with(".out.old-"))
        .collect();
    assert_eq!(left.len(), 1, "{left:?}");
    // The next command on the folder puts the previous run back first.
    let again = run_in(d, &["report", "out"]);
    assert_success(&again);
    let err = String::from_utf8_lossy(&again.stderr);
    assert!(err.contains("restored"), "{err}");
    assert_eq!(
        std::fs::read(d.join("out/trajectories.csv")).unwrap(),
        before
    );
    assert!(!d.join(&left[0]).exists());
}

#[test]
fn errors_about_files_echo_none_of_their_bytes() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let secret = "SKYSAIL_TEST_SECRET=hunter2-do-not-print";
    // skysail run with the secret in its environment.
    let with_secret = |args: &[&str]| {
        skysail()
            .current_dir(d)
            .env("SKYSAIL_TEST_SECRET", "hunter2-do-not-print")
            .args(args)
            .output()
            .unwrap()
    };
    // A record that is not one: the environment, a password-style file, a
    // CSV whose header is a secret.
    std::fs::write(
        d.join("passwd"),
        "root:x:0:0:root-secret-line:/root:/bin/bash\n",
    )
    .unwrap();
    std::fs::write(d.join("secret.csv"), format!("{secret},b\n1,2\n")).unwrap();
    for (file, needle) in [
        ("/proc/self/environ", "hunter2"),
        ("passwd", "root-secret-line"),
        ("secret.csv", "hunter2"),
    ] {
        small(
            d,
            &format!("[wind]\nsource = \"measured\"\nfile = \"{file}\"\n"),
        );
        let out = with_secret(&["run", "s.toml", "--backend", "cpu"]);
        let err = refused(&out, "");
        assert!(!err.contains(needle), "{file}: {err}");
        let out = with_secret(&["wind", "fit", file]);
        let err = refused(&out, "");
        assert!(!err.contains(needle), "wind fit {file}: {err}");
    }
    // A scenario that is not TOML, and a table that is not a table.
    for args in [
        vec!["run", "passwd"],
        vec!["table", "check", "passwd"],
        vec!["table", "check", "/proc/self/environ"],
    ] {
        let out = with_secret(&args);
        let err = refused(&out, "");
        assert!(
            !err.contains("root-secret-line") && !err.contains("hunter2"),
            "{args:?}: {err}"
        );
    }
    // A value of a skysail input is shown, cut to 80 characters.
    let long = "x".repeat(500);
    small(d, &format!("[wind]\nsource = \"{long}\"\n"));
    let err = refused(&run_in(d, &["run", "s.toml"]), "wind.source");
    // The value is shown with its quotes: a quote and 79 characters.
    assert!(
        err.contains(&"x".repeat(79)) && !err.contains(&"x".repeat(80)),
        "{err}"
    );
}

/// Flies `s.toml` as 3 shards into `sh0`..`sh2` of `d`.
fn shards(d: &Path) {
    for i in 0..3 {
        assert_success(&run_in(
            d,
            &[
                "run",
                "s.toml",
                "--backend",
                "cpu",
                "--quiet",
                "--no-report",
                "--shard",
                &format!("{i}/3"),
                "--out",
                &format!("sh{i}"),
            ],
        ));
    }
}

#[test]
fn merge_verifies_what_it_merges() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    shards(d);
    assert!(d.join("sh1/manifest.json").is_file());
    let merge = |out: &str, inputs: &[&str]| {
        let mut args = vec!["merge", out];
        args.extend_from_slice(inputs);
        args.push("--quiet");
        run_in(d, &args)
    };
    assert_success(&merge("whole", &["sh0", "sh1", "sh2"]));
    let whole = snapshot(&d.join("whole"));
    // Into one of its inputs, or a folder holding one: refused, untouched.
    let sh0 = snapshot(&d.join("sh0"));
    refused(
        &merge("sh0", &["sh0", "sh1", "sh2"]),
        "the same folder as the shard sh0",
    );
    refused(
        &merge("./sh0/", &["sh0", "sh1", "sh2"]),
        "the same folder as the shard",
    );
    refused(&merge(".", &["sh0", "sh1", "sh2"]), "");
    assert_eq!(snapshot(&d.join("sh0")), sh0);
    // Energies multiplied by ten, row count intact.
    let csv = d.join("sh1/trajectories.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<String> = text.lines().map(String::from).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let e = header.iter().position(|h| *h == "energy_j").unwrap();
    for l in lines.iter_mut().skip(1) {
        let mut cells: Vec<String> = l.split(',').map(String::from).collect();
        if let Ok(x) = cells[e].parse::<f64>() {
            cells[e] = format!("{}", 10.0 * x);
        }
        *l = cells.join(",");
    }
    std::fs::write(&csv, lines.join("\n") + "\n").unwrap();
    let err = refused(
        &merge("whole", &["sh0", "sh1", "sh2"]),
        "trajectories.csv changed",
    );
    assert!(err.contains("sh1"), "{err}");
    // One NaN cell: refused by the manifest, and by the reader itself when
    // the manifest is rewritten to match.
    std::fs::write(&csv, &text).unwrap();
    let mut rows: Vec<String> = text.lines().map(String::from).collect();
    let mut cells: Vec<String> = rows[2].split(',').map(String::from).collect();
    cells[e] = "NaN".into();
    rows[2] = cells.join(",");
    std::fs::write(&csv, rows.join("\n") + "\n").unwrap();
    refused(&merge("whole", &["sh0", "sh1", "sh2"]), "changed");
    let manifest: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(d.join("sh1/manifest.json")).unwrap())
            .unwrap();
    let bytes = std::fs::read(&csv).unwrap();
    let mut m = manifest.clone();
    m["files"]["trajectories.csv"] =
        serde_json::json!([bytes.len(), skysail::input::sha256_hex(&bytes)]);
    std::fs::write(
        d.join("sh1/manifest.json"),
        serde_json::to_string(&m).unwrap(),
    )
    .unwrap();
    // The folder's own manifest (its marker) rewritten to match too.
    let marker_path = d.join("sh1/.skysail");
    let mut marker: skysail::report::files::Marker =
        serde_json::from_str(&std::fs::read_to_string(&marker_path).unwrap()).unwrap();
    for f in ["trajectories.csv", "manifest.json"] {
        let b = std::fs::read(d.join("sh1").join(f)).unwrap();
        marker
            .files
            .insert(f.into(), (b.len() as u64, skysail::input::sha256_hex(&b)));
    }
    marker.write(&d.join("sh1")).unwrap();
    refused(
        &merge("whole", &["sh0", "sh1", "sh2"]),
        "not a finite number",
    );
    // Nothing refused touched the merged run.
    assert_eq!(snapshot(&d.join("whole")), whole);
    // A shard without its manifest.json is refused.
    std::fs::write(&csv, &text).unwrap();
    std::fs::remove_file(d.join("sh1/manifest.json")).unwrap();
    refused(
        &merge("whole", &["sh0", "sh1", "sh2"]),
        "manifest.json is missing",
    );
}

#[test]
fn a_run_over_the_address_space_limit_is_refused_before_flying() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let t0 = std::time::Instant::now();
    let out = std::process::Command::new("bash")
        .current_dir(d)
        .arg("-c")
        .arg(format!(
            "ulimit -v 4000000 && exec {} run s.toml --backend cpu --trajectories 10000000",
            env!("CARGO_BIN_EXE_skysail")
        ))
        .output()
        .unwrap();
    let err = refused(&out, "RLIMIT_AS");
    assert!(err.contains("--trajectories"), "{err}");
    // Refused at once, not after flying (the refused run would take minutes).
    assert!(t0.elapsed().as_secs() < 20, "{:?}", t0.elapsed());
    assert!(!d.join("reports").exists());
}

#[test]
fn wind_sample_streams_its_rows() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::copy(root().join("scenarios/crop-survey.toml"), d.join("c.toml")).unwrap();
    let mut child = skysail()
        .current_dir(d)
        .args([
            "wind",
            "sample",
            "c.toml",
            "--trajectories",
            "1000",
            "--stride",
            "4",
            "--out",
            "w.csv",
        ])
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    // The resident high-water mark, read while the process runs.
    let status = format!("/proc/{}/status", child.id());
    let mut peak_kib = 0u64;
    loop {
        if let Ok(text) = std::fs::read_to_string(&status) {
            if let Some(v) = text
                .lines()
                .find(|l| l.starts_with("VmHWM:"))
                .and_then(|l| l.split_whitespace().nth(1)?.parse::<u64>().ok())
            {
                peak_kib = peak_kib.max(v);
            }
        }
        if child.try_wait().unwrap().is_some() {
            break;
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    assert!(child.wait().unwrap().success());
    let size = std::fs::metadata(d.join("w.csv")).unwrap().len();
    // The file is far larger than the memory the process held.
    assert!(size > 300 << 20, "{size} bytes");
    assert!(
        peak_kib > 0 && peak_kib < 200 << 10,
        "{peak_kib} KiB resident at most"
    );
}

/// Runs `s.toml` with `extra` appended and expects exit 2 naming `field`.
fn bad_field(d: &Path, extra: &str, field: &str) {
    small(d, extra);
    let out = fly(d, "bad", &[]);
    refused(&out, field);
}

#[test]
fn nonsense_values_are_clean_exit_2_errors() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let record = root()
        .join("scenarios/climates/synthetic-farm-2025.csv")
        .display()
        .to_string();
    let measured = format!("[wind]\nsource = \"measured\"\nfile = \"{record}\"\n");
    let aerostat = |alt: &str| format!("[aerostat]\naltitude_m = {alt}\n");
    // Altitudes on a profile: at or below its lowest height.
    for alt in ["0.0", "1e-30", "0.05"] {
        bad_field(
            d,
            &format!("{}{measured}", aerostat(alt)),
            "aerostat.altitude_m",
        );
        bad_field(
            d,
            &format!("{}[wind]\nclass = \"I\"\n", aerostat(alt)),
            "aerostat.altitude_m",
        );
    }
    bad_field(
        d,
        &format!(
            "{}[wind]\nclass = \"I\"\nroughness_m = 0.1\n",
            aerostat("0.15")
        ),
        "aerostat.altitude_m",
    );
    // Arrays of the wrong length.
    small(d, "");
    let text = std::fs::read_to_string(d.join("s.toml")).unwrap();
    std::fs::write(
        d.join("s.toml"),
        text.replace("[150.0, 60.0]]", "[150.0, 60.0, 1.0]]"),
    )
    .unwrap();
    refused(
        &run_in(d, &["run", "s.toml", "--backend", "cpu"]),
        "path.points_m",
    );
    let survey = "name = \"x\"\n[mission]\nduration_s = 30.0\n[monte_carlo]\ntrajectories = 2\n[path]\norigin_m = [1.0, 2.0, 3.0]\n";
    std::fs::write(d.join("o.toml"), survey).unwrap();
    refused(
        &run_in(d, &["run", "o.toml", "--backend", "cpu"]),
        "path.origin_m",
    );
    let many: Vec<String> = (0..2000).map(|i| format!("{i}.0")).collect();
    std::fs::write(
        d.join("o.toml"),
        survey.replace("[1.0, 2.0, 3.0]", &format!("[{}]", many.join(", "))),
    )
    .unwrap();
    let err = refused(
        &run_in(d, &["run", "o.toml", "--backend", "cpu"]),
        "path.origin_m",
    );
    assert!(err.len() < 2000, "{err}");
    // The tether: an anchor of three values, one out of the line's reach,
    // a winch that turns all its energy to loss.
    let sweep = std::fs::read_to_string(root().join("scenarios/tethered-sweep.toml")).unwrap();
    let anchor = sweep
        .lines()
        .find(|l| l.trim_start().starts_with("anchor_m"))
        .expect("the tethered sweep has a fixed anchor")
        .to_string();
    for (to, field) in [
        ("anchor_m = [0.0, 0.0, 0.0]".to_string(), "tether.anchor_m"),
        ("anchor_m = [1e7, 0.0]".to_string(), "tether.anchor_m"),
        (
            "winch_efficiency = 1e-30".to_string(),
            "tether.winch_efficiency",
        ),
        (
            "winch_efficiency = 5e-324".to_string(),
            "tether.winch_efficiency",
        ),
    ] {
        let from = if to.starts_with("anchor") {
            anchor.as_str()
        } else {
            "winch_efficiency = 0.7"
        };
        assert!(sweep.contains(from));
        std::fs::write(d.join("t.toml"), sweep.replace(from, &to)).unwrap();
        let out = run_in(
            d,
            &["run", "t.toml", "--backend", "cpu", "--trajectories", "2"],
        );
        refused(&out, field);
    }
    // A sail-only mode with a sail that cannot turn.
    bad_field(
        d,
        "[aerostat.sails]\nmax_angle_deg = 0.0\n[control]\nmode = \"sail\"\n",
        "max_angle_deg",
    );
    // End plates beyond a reflection plane's doubling, a wake that takes
    // all the fins' dynamic pressure.
    for (extra, field) in [
        (
            "[aerostat.sails]\nend_plate_factor = 2.5\n",
            "aerostat.sails.end_plate_factor",
        ),
        (
            "[aerostat.fins]\ncount = 2\nend_plate_factor = 0.5\n",
            "aerostat.fins.end_plate_factor",
        ),
        (
            "[aerostat.fins]\ncount = 2\nwake_efficiency = 0.0\n",
            "aerostat.fins.wake_efficiency",
        ),
    ] {
        bad_field(d, extra, field);
    }
    // Gates past their quantity's range after unit scaling.
    small(d, "");
    for gate in [
        "energy_j.p50 <= 1e308 MJ",
        "success.p >= 900 %",
        "outcomes.completed == 1.5",
        "success.p >= 1.5",
        "outcomes.timed_out <= -1",
    ] {
        let out = run_in(d, &["run", "s.toml", "--backend", "cpu", "--require", gate]);
        refused(&out, "--require");
    }
    // A flag is reported as the flag.
    let out = run_in(d, &["run", "s.toml", "--trajectories", "100000001"]);
    let err = refused(&out, "--trajectories");
    assert!(!err.contains("monte_carlo.trajectories"), "{err}");
}

#[test]
fn cfd_campaigns_out_of_range_and_table_check_agree_with_run() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    let campaign =
        std::fs::read_to_string(root().join("scenarios/cfd-example/campaign.csv")).unwrap();
    let scenario =
        std::fs::read_to_string(root().join("scenarios/cfd-example/scenario.toml")).unwrap();
    std::fs::write(
        d.join("scenario.toml"),
        scenario.replace("trajectories = 1000", "trajectories = 2"),
    )
    .unwrap();
    // The last data row's speed, then a cell, made absurd.
    let lines: Vec<&str> = campaign.lines().collect();
    let header = lines.iter().position(|l| l.starts_with("beta")).unwrap();
    let cols: Vec<&str> = lines[header].split(',').collect();
    let speed = cols.iter().position(|c| *c == "speed_mps").unwrap();
    for (col, value) in [
        (speed, "1e300"),
        (speed, "1e-300"),
        (cols.len() - 1, "1e300"),
        (0, "1e-7"),
    ] {
        let mut l: Vec<String> = lines.iter().map(|s| s.to_string()).collect();
        let last = l.len() - 1;
        let mut cells: Vec<String> = l[last].split(',').map(String::from).collect();
        cells[col] = value.into();
        l[last] = cells.join(",");
        std::fs::write(d.join("campaign.csv"), l.join("\n") + "\n").unwrap();
        let check = run_in(
            d,
            &[
                "table",
                "check",
                "campaign.csv",
                "--scenario",
                "scenario.toml",
            ],
        );
        let fly = run_in(
            d,
            &[
                "run",
                "scenario.toml",
                "--backend",
                "cpu",
                "--quiet",
                "--no-report",
                "--out",
                "o",
            ],
        );
        let (c, f) = (check.status.code(), fly.status.code());
        let (ce, fe) = (
            String::from_utf8_lossy(&check.stderr),
            String::from_utf8_lossy(&fly.stderr),
        );
        assert!(
            !ce.contains("panicked") && !fe.contains("panicked"),
            "{ce}\n{fe}"
        );
        assert!(
            matches!(c, Some(0) | Some(2)) && matches!(f, Some(0) | Some(2)),
            "{ce}\n{fe}"
        );
        assert_eq!(
            c, f,
            "table check and run disagree on {value} in column {col}:\n{ce}\n{fe}"
        );
        if value == "1e300" {
            assert_eq!(c, Some(2), "{ce}");
        }
    }
}

#[test]
fn a_u64_seed_round_trips_into_the_written_scenario() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let seed = u64::MAX.to_string();
    assert_success(&run_in(
        d,
        &[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--no-report",
            "--seed",
            &seed,
            "--out",
            "a",
        ],
    ));
    let written = std::fs::read_to_string(d.join("a/scenario.toml")).unwrap();
    assert!(written.contains(&format!("seed = \"{seed}\"")), "{written}");
    assert_success(&run_in(
        d,
        &[
            "run",
            "a/scenario.toml",
            "--backend",
            "cpu",
            "--quiet",
            "--no-report",
            "--out",
            "b",
        ],
    ));
    assert_eq!(
        std::fs::read(d.join("a/trajectories.csv")).unwrap(),
        std::fs::read(d.join("b/trajectories.csv")).unwrap()
    );
    let summary = std::fs::read_to_string(d.join("b/summary.json")).unwrap();
    assert!(summary.contains(&seed), "the summary names the seed");
}

/// Messages name their subject once and print no undefined number.
#[test]
fn messages_name_their_subject_once() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    std::fs::write(
        d.join("two.csv"),
        "time,speed_mps,from_deg\n2025-01-01T00:00,1,2\n2025-01-01T01:00,1,2\n",
    )
    .unwrap();
    let err = refused(
        &run_in(d, &["wind", "fit", "two.csv", "--months", "6"]),
        "two.csv",
    );
    assert_eq!(err.matches("two.csv").count(), 1, "{err}");
    // A run in which nothing completes prints no NaN on stdout.
    let text = SMALL
        .replace("duration_s = 120.0", "duration_s = 10.0")
        .replace("trajectories = 64", "trajectories = 4");
    std::fs::write(d.join("short.toml"), text).unwrap();
    let out = run_in(d, &["run", "short.toml", "--backend", "cpu", "--no-report"]);
    assert_success(&out);
    let said = String::from_utf8_lossy(&out.stdout);
    assert!(
        said.contains("completed missions: none") && !said.contains("NaN"),
        "{said}"
    );
}

/// Slips found in messages before, and the shape of such slips: none may
/// come back. Scans the string literals of the sources.
#[test]
fn messages_carry_no_known_slips() {
    const SLIPS: [&str; 12] = [
        "no an ",
        "a an ",
        "an a ",
        "the the ",
        "a a ",
        "is is ",
        "to to ",
        "of of ",
        "in in ",
        "and and ",
        "has no an",
        "be be ",
    ];
    let mut stack = vec![root().join("src")];
    let mut found = Vec::new();
    while let Some(dir) = stack.pop() {
        for e in std::fs::read_dir(&dir).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
                continue;
            }
            if p.extension().and_then(|x| x.to_str()) != Some("rs") {
                continue;
            }
            let text = std::fs::read_to_string(&p).unwrap();
            for (n, line) in text.lines().enumerate() {
                // Only the string literals of a line.
                for (i, part) in line.split('"').enumerate() {
                    if i % 2 == 1 {
                        let lower = format!(" {} ", part.to_lowercase());
                        for slip in SLIPS {
                            if lower.contains(&format!(" {slip}")) {
                                found.push(format!(
                                    "{}:{}: `{slip}` in \"{part}\"",
                                    p.display(),
                                    n + 1
                                ));
                            }
                        }
                    }
                }
            }
        }
    }
    assert!(found.is_empty(), "{}", found.join("\n"));
}
