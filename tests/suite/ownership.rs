//! A folder is skysail's only as far as its manifest goes: every file a
//! user adds, edits or copies in is refused byte for byte as it was, a
//! copied marker proves nothing, and every new input surface (compare,
//! optimisation budgets, job-array steps, records, flags) is checked
//! before anything flies. One test per case of docs/safety.md's table.

use crate::{assert_success, fly, quiet_cpu, root, run_in, skysail, small, snapshot, SMALL};
use std::path::Path;
use std::process::Output;

fn stderr(out: &Output) -> String {
    String::from_utf8_lossy(&out.stderr).into_owned()
}

/// Exit 2 without a panic, naming every one of `needles`.
fn refused(out: &Output, needles: &[&str]) -> String {
    let err = stderr(out);
    assert_eq!(out.status.code(), Some(2), "{err}");
    assert!(!err.contains("panicked"), "{err}");
    for n in needles {
        assert!(err.contains(n), "wanted `{n}` in: {err}");
    }
    err
}

fn marker(dir: &Path) -> serde_json::Value {
    serde_json::from_str(&std::fs::read_to_string(dir.join(".skysail")).unwrap()).unwrap()
}

fn sha256(bytes: &[u8]) -> String {
    use sha2::Digest;
    sha2::Sha256::digest(bytes)
        .iter()
        .map(|b| format!("{b:02x}"))
        .collect()
}

#[test]
fn the_manifest_lists_every_file_and_refuses_any_change() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "out", &[]));
    let out = d.join("out");
    // Every file written, with its size and SHA-256; nothing else.
    let m = marker(&out);
    assert_eq!(m["state"], "complete");
    let files = m["files"].as_object().unwrap();
    let on_disk = snapshot(&out);
    assert_eq!(
        files.keys().cloned().collect::<Vec<_>>(),
        on_disk
            .keys()
            .filter(|k| k.as_str() != ".skysail")
            .cloned()
            .collect::<Vec<_>>()
    );
    for (rel, entry) in files {
        let bytes = &on_disk[rel];
        assert_eq!(entry[0].as_u64().unwrap(), bytes.len() as u64, "{rel}");
        assert_eq!(entry[1].as_str().unwrap(), sha256(bytes), "{rel}");
    }
    // Unchanged, it is replaced.
    assert_success(&fly(d, "out", &["--seed", "3"]));
    // A changed byte is refused, and so is an added file; both stay.
    let md = out.join("summary.md");
    let mut text = std::fs::read(&md).unwrap();
    text[0] ^= 0x20;
    std::fs::write(&md, &text).unwrap();
    let before = snapshot(&out);
    refused(
        &fly(d, "out", &[]),
        &[
            "summary.md (changed since skysail wrote it)",
            "move these out",
        ],
    );
    assert_eq!(snapshot(&out), before);
    text[0] ^= 0x20;
    std::fs::write(&md, &text).unwrap();
    std::fs::write(out.join("extra.txt"), "mine").unwrap();
    refused(&fly(d, "out", &[]), &["extra.txt (not written by skysail)"]);
    std::fs::remove_file(out.join("extra.txt")).unwrap();
    assert_success(&fly(d, "out", &[]));
    // The manifest is sealed: a byte of its own changed (here in its
    // note to a reader, which no check reads) and it proves nothing, so
    // the folder is not skysail's to replace or to read.
    assert_success(&fly(d, "b", &[]));
    let path = out.join(".skysail");
    let text = std::fs::read_to_string(&path).unwrap();
    let pristine = snapshot(&out);
    std::fs::write(&path, text.replacen("This folder", "this folder", 1)).unwrap();
    let before = snapshot(&out);
    refused(
        &fly(d, "out", &[]),
        &[".skysail (not a manifest skysail wrote: changed since it was written"],
    );
    assert_eq!(snapshot(&out), before);
    refused(
        &run_in(d, &["compare", "out", "b", "--out", "cmp"]),
        &["has no .skysail manifest"],
    );
    std::fs::write(&path, &text).unwrap();
    assert_eq!(snapshot(&out), pristine);
    assert_success(&fly(d, "out", &[]));
}

#[test]
fn r1_notes_and_figures_added_to_finished_folders_are_kept() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "run", &[]));
    let run = d.join("run");
    std::fs::write(run.join("notes.md"), "# what I saw\n").unwrap();
    std::fs::write(run.join("traces/fig.svg"), "<svg/>").unwrap();
    std::fs::create_dir_all(run.join("analysis")).unwrap();
    std::fs::write(run.join("analysis/fit.py"), "print(1)\n").unwrap();
    let before = snapshot(&run);
    let err = refused(
        &fly(d, "run", &[]),
        &["notes.md", "traces/fig.svg", "analysis/fit.py"],
    );
    assert!(err.contains("not written by skysail"), "{err}");
    assert_eq!(snapshot(&run), before);
    // An empty folder of the user's is in the way too.
    std::fs::remove_dir_all(run.join("analysis")).unwrap();
    std::fs::remove_file(run.join("notes.md")).unwrap();
    std::fs::remove_file(run.join("traces/fig.svg")).unwrap();
    std::fs::create_dir(run.join("drafts")).unwrap();
    refused(&fly(d, "run", &[]), &["drafts/ (an empty folder"]);
    assert!(run.join("drafts").is_dir());
    // `report` replaces the folder too: refused the same way.
    std::fs::write(run.join("notes.md"), "mine").unwrap();
    refused(&run_in(d, &["report", "run"]), &["notes.md"]);
    assert!(run.join("notes.md").exists());

    // A study's folder, and a case inside it.
    std::fs::write(
        d.join("study.toml"),
        "base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n",
    )
    .unwrap();
    let sweep = |d: &Path| run_in(d, &quiet_cpu("sweep", "study.toml", "st"));
    assert_success(&sweep(d));
    let st = d.join("st");
    std::fs::write(st.join("notes.md"), "study notes").unwrap();
    let before = snapshot(&st);
    refused(&sweep(d), &["notes.md (not written by skysail)"]);
    assert_eq!(snapshot(&st), before);
    std::fs::remove_file(st.join("notes.md")).unwrap();
    let case = std::fs::read_dir(st.join("cases"))
        .unwrap()
        .flatten()
        .map(|e| e.path())
        .find(|p| p.is_dir())
        .unwrap();
    std::fs::write(case.join("notes.md"), "case notes").unwrap();
    refused(&sweep(d), &["notes.md"]);
    assert_eq!(std::fs::read(case.join("notes.md")).unwrap(), b"case notes");
    std::fs::remove_file(case.join("notes.md")).unwrap();
    assert_success(&sweep(d));
}

#[test]
fn r2_a_copied_marker_proves_nothing_about_other_files() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "run", &[]));
    // `cp -a run/. paper/` into a thesis folder.
    let paper = d.join("paper");
    std::fs::create_dir_all(paper.join("chapters")).unwrap();
    std::fs::write(paper.join("thesis.tex"), "\\documentclass{book}\n").unwrap();
    std::fs::write(paper.join("chapters/one.tex"), "\\chapter{One}\n").unwrap();
    for (rel, bytes) in snapshot(&d.join("run")) {
        let to = paper.join(&rel);
        std::fs::create_dir_all(to.parent().unwrap()).unwrap();
        std::fs::write(to, bytes).unwrap();
    }
    let before = snapshot(&paper);
    refused(
        &fly(d, "paper", &[]),
        &["thesis.tex (not written by skysail)", "chapters/one.tex"],
    );
    assert_eq!(snapshot(&paper), before);
    // A marker copied alone into a home folder, named from elsewhere.
    let home = d.join("home");
    std::fs::create_dir_all(home.join("Documents")).unwrap();
    std::fs::write(home.join(".bashrc"), "export A=1\n").unwrap();
    std::fs::write(home.join("Documents/cv.txt"), "me\n").unwrap();
    std::fs::copy(d.join("run/.skysail"), home.join(".skysail")).unwrap();
    let before = snapshot(&home);
    let abs = home.display().to_string();
    refused(&fly(d, &abs, &[]), &[".bashrc", "Documents/cv.txt"]);
    assert_eq!(snapshot(&home), before);
    // The marker of an older skysail (a line of text) proves nothing either.
    std::fs::write(
        home.join(".skysail"),
        "This folder was written by skysail.\n",
    )
    .unwrap();
    refused(
        &fly(d, &abs, &[]),
        &[".skysail (not a manifest skysail wrote"],
    );
    assert!(home.join(".bashrc").exists());
}

#[test]
fn r3_r7_compare_reads_verified_runs_and_never_writes_over_one() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "a", &[]));
    assert_success(&fly(d, "b", &["--seed", "4"]));
    for out in ["a", "b", "."] {
        let before = (snapshot(&d.join("a")), snapshot(&d.join("b")));
        refused(
            &run_in(d, &["compare", "a", "b", "--out", out, "--quiet"]),
            &["--out", "compared run"],
        );
        assert_eq!((snapshot(&d.join("a")), snapshot(&d.join("b"))), before);
    }
    assert_success(&run_in(d, &["compare", "a", "b", "--out", "ab", "--quiet"]));
    // A run whose trajectories.csv repeats an id: its edit is seen first...
    assert_success(&fly(d, "c", &["--seed", "5"]));
    let csv = d.join("c/trajectories.csv");
    let text = std::fs::read_to_string(&csv).unwrap();
    let mut lines: Vec<&str> = text.lines().collect();
    lines[2] = lines[1];
    let edited = lines.join("\n") + "\n";
    std::fs::write(&csv, &edited).unwrap();
    refused(
        &run_in(d, &["compare", "a", "c", "--out", "ac"]),
        &["trajectories.csv changed since skysail wrote it"],
    );
    // ... and with its manifest made to match, the repeated id itself.
    let mut m: skysail::report::files::Marker =
        serde_json::from_value(marker(&d.join("c"))).unwrap();
    m.files.insert(
        "trajectories.csv".into(),
        (edited.len() as u64, sha256(edited.as_bytes())),
    );
    m.write(&d.join("c")).unwrap();
    refused(
        &run_in(d, &["compare", "a", "c", "--out", "ac"]),
        &["trajectories.csv", "appears again (first in row 1)"],
    );
    // A folder skysail did not write is not read at all.
    std::fs::create_dir_all(d.join("mine")).unwrap();
    std::fs::copy(
        d.join("a/trajectories.csv"),
        d.join("mine/trajectories.csv"),
    )
    .unwrap();
    std::fs::copy(d.join("a/summary.json"), d.join("mine/summary.json")).unwrap();
    refused(
        &run_in(d, &["compare", "a", "mine", "--out", "am"]),
        &["is not a folder skysail finished"],
    );
    assert!(!d.join("am").exists() && !d.join("ac").exists());
}

/// A small optimisation of `s.toml` with `budget` and `variables` as given.
fn problem(dir: &Path, budget: &str, variables: &str) -> std::path::PathBuf {
    let p = dir.join("opt.toml");
    std::fs::write(
        &p,
        format!(
            "base = \"s.toml\"\nseed = 3\n[objective]\nkey = \"energy_j.p50\"\ngoal = \"minimize\"\n[budget]\n{budget}\n{variables}"
        ),
    )
    .unwrap();
    p
}

const BUDGET: &str = "evaluations = 8\nscreen_trajectories = 2\nconfirm_trajectories = 2";
const SPEED: &str =
    "[[variable]]\nname = \"speed\"\npath = \"control.speed_mps\"\nmin = 1.0\nmax = 3.0\n";

fn optimize(dir: &Path, extra: &[&str]) -> Output {
    let mut args = quiet_cpu("optimize", "opt.toml", "opt");
    args.extend_from_slice(extra);
    run_in(dir, &args)
}

#[test]
fn r4_r9_r10_search_budgets_and_variables_are_bounded_before_flying() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let cases: [(&str, &str, &[&str]); 9] = [
        (
            "slice_points = 4294967295",
            SPEED,
            &["budget.slice_points", "0 (no slices) or 2 to 25"],
        ),
        (
            "slice_points = 20",
            SPEED,
            &[
                "budget.slice_points",
                "more than the budget's 8 evaluations",
            ],
        ),
        (
            "population = 1000",
            SPEED,
            &["budget.population", "2 to 200"],
        ),
        (
            "confirm_trajectories = 200000000",
            SPEED,
            &["budget.confirm_trajectories", "at most 100000000"],
        ),
        (
            "",
            "[[variable]]\npath = \"monte_carlo.trajectories\"\nmin = 1\nmax = 9\ninteger = true\n",
            &["variable[0].path", "sets itself"],
        ),
        (
            "",
            "[[variable]]\npath = \"name\"\nvalues = [1.0, 2.0]\n",
            &["variable[0].path", "sets itself"],
        ),
        (
            "",
            "[[variable]]\npath = \"mission.step_s\"\nmin = 0.00001\nmax = 0.05\n",
            &[
                "variable[0]",
                "every value from min to max must give a valid scenario",
                "whole multiple",
            ],
        ),
        (
            "",
            &format!(
                "[[variable]]\nname = \"{}\"\npath = \"control.speed_mps\"\nmin = 1.0\nmax = 3.0\n",
                "n".repeat(300)
            ),
            &["variable[0].name", "1 to 64 characters"],
        ),
        (
            "",
            &format!("{SPEED}[set]\n\"monte_carlo.seed\" = 7\n"),
            &["set.\"monte_carlo.seed\"", "sets itself"],
        ),
    ];
    for (extra, vars, needles) in cases {
        let budget = if extra.starts_with("confirm") {
            format!("evaluations = 8\nscreen_trajectories = 2\n{extra}")
        } else if extra.is_empty() {
            BUDGET.to_string()
        } else {
            format!("{BUDGET}\n{extra}")
        };
        // [set] must come after the variables' tables in TOML: keep it last.
        problem(d, &budget, vars);
        let out = optimize(d, &[]);
        refused(&out, needles);
        assert!(!d.join("opt").exists(), "{extra} {vars}: a folder was made");
    }
    // A confirmation count above the memory allowed, refused before the base flies.
    problem(
        d,
        "evaluations = 8\nscreen_trajectories = 2\nconfirm_trajectories = 30000000",
        SPEED,
    );
    refused(
        &optimize(d, &["--max-memory-gib", "1"]),
        &["budget.confirm_trajectories", "GiB"],
    );
    assert!(!d.join("opt").exists());
    // A study axis on a field the study sets itself.
    std::fs::write(
        d.join("study.toml"),
        "base = \"s.toml\"\n[[axis]]\nname = \"seed\"\npath = \"monte_carlo.seed\"\nvalues = [1, 2]\n",
    )
    .unwrap();
    refused(
        &run_in(
            d,
            &["sweep", "study.toml", "--backend", "cpu", "--out", "st"],
        ),
        &["axis[0].path", "monte_carlo.seed", "sets itself"],
    );
    assert!(!d.join("st").exists());
}

#[test]
fn r5_r16_job_array_steps_merge_one_complete_split_and_refuse_contradictions() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    problem(
        d,
        "evaluations = 8\nscreen_trajectories = 6\nconfirm_trajectories = 6",
        SPEED,
    );
    let pending = optimize(d, &["--pending"]);
    assert_success(&pending);
    let first = String::from_utf8_lossy(&pending.stdout)
        .lines()
        .next()
        .expect("a pending evaluation")
        .to_string();
    for shard in ["0/3", "0/2", "1/2"] {
        assert_success(&optimize(d, &["--evaluation", &first, "--shard", shard]));
    }
    // The complete split /2 is merged; the evaluation is no longer pending.
    let again = optimize(d, &["--pending"]);
    assert_success(&again);
    let listed = String::from_utf8_lossy(&again.stdout).into_owned();
    assert!(
        !listed.lines().any(|l| l == first),
        "{listed}\n{}",
        stderr(&again)
    );
    assert!(
        stderr(&again).contains("other splits"),
        "{}",
        stderr(&again)
    );
    // An evaluation edited after it was flown is named, not re-listed in silence.
    let eval = d.join("opt/evaluations").join(&first);
    let summary = eval.join("summary.md");
    let mut text = std::fs::read(&summary).unwrap();
    text.push(b'\n');
    std::fs::write(&summary, text).unwrap();
    // Its folder holds an edit, so it is not flown over either: named, exit 2.
    let edited = optimize(d, &["--pending"]);
    refused(
        &edited,
        &[&format!(
            "evaluations/{first}/summary.md (changed since skysail wrote it)"
        )],
    );
    // Contradictory flags, refused before anything is touched.
    let before = snapshot(&d.join("opt"));
    refused(&optimize(d, &["--pending", "--shard", "0/2"]), &["--shard"]);
    assert_eq!(snapshot(&d.join("opt")), before);
    // A case that does not exist leaves no folder behind.
    std::fs::write(
        d.join("study.toml"),
        "base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n",
    )
    .unwrap();
    refused(
        &run_in(
            d,
            &[
                "sweep",
                "study.toml",
                "--backend",
                "cpu",
                "--case",
                "99",
                "--out",
                "st",
            ],
        ),
        &["--case", "99"],
    );
    assert!(!d.join("st").exists());
    // `cases = []` and a repeated contrast.
    let study = |extra: &str| {
        std::fs::write(
            d.join("study2.toml"),
            format!("base = \"s.toml\"\ntrajectories = 2\n{extra}\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n"),
        )
        .unwrap();
        run_in(
            d,
            &["sweep", "study2.toml", "--backend", "cpu", "--out", "st2"],
        )
    };
    refused(&study("cases = []"), &["cases", "lists no case"]);
    let contrast = "[[contrast]]\na = { q = 0.0 }\nb = { q = 0.1 }\n";
    std::fs::write(
        d.join("study2.toml"),
        format!("base = \"s.toml\"\ntrajectories = 2\n[[axis]]\nname = \"q\"\npath = \"control.q\"\nvalues = [0.0, 0.1]\n{contrast}{contrast}"),
    )
    .unwrap();
    refused(
        &run_in(
            d,
            &["sweep", "study2.toml", "--backend", "cpu", "--out", "st2"],
        ),
        &["contrast[1]", "give each contrast once"],
    );
    assert!(!d.join("st2").exists());
}

#[test]
fn r6_a_folder_that_cannot_be_renamed_is_found_before_flying() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let mnt = d.join("mnt");
    std::fs::create_dir_all(&mnt).unwrap();
    let src = d.join("volume");
    std::fs::create_dir_all(&src).unwrap();
    // A real mount point where the machine allows one (root with
    // CAP_SYS_ADMIN), else a folder whose rename is made to fail.
    let mounted = std::process::Command::new("mount")
        .args(["--bind", src.to_str().unwrap(), mnt.to_str().unwrap()])
        .output()
        .is_ok_and(|o| o.status.success());
    let t0 = std::time::Instant::now();
    let out = if mounted {
        fly(d, "mnt", &[])
    } else {
        skysail()
            .current_dir(d)
            .env("SKYSAIL_TEST_RENAME_FAILS", "1")
            .args(quiet_cpu("run", "s.toml", "mnt"))
            .output()
            .unwrap()
    };
    let err = refused(&out, &["name a folder inside it", "mnt/run"]);
    assert!(
        err.contains(if mounted {
            "is a mount point"
        } else {
            "cannot be renamed"
        }),
        "{err}"
    );
    if mounted {
        // Inside the mount point a run is written as usual.
        assert_success(&fly(d, "mnt/run", &[]));
        assert!(src.join("run/summary.json").exists());
        let _ = std::process::Command::new("umount").arg(&mnt).output();
    }
    // Refused before flying: no staging folder left, nothing written.
    assert!(std::fs::read_dir(d)
        .unwrap()
        .flatten()
        .all(|e| !e.file_name().to_string_lossy().contains("staging")));
    assert!(t0.elapsed().as_secs() < 60);
}

#[test]
fn r8_a_summary_file_that_cannot_be_written_is_found_before_flying() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    let out = fly(
        d,
        "out",
        &[
            "--require",
            "outcomes.completed >= 100",
            "--summary-to",
            "/nonexistent/s.md",
        ],
    );
    refused(&out, &["--summary-to", "/nonexistent", "does not exist"]);
    assert!(!d.join("out").exists());
    std::fs::create_dir(d.join("adir")).unwrap();
    refused(
        &fly(d, "out", &["--summary-to", "adir"]),
        &["not a regular file"],
    );
    // A writable one: the failing gate is the answer (exit 1), the summary written.
    let out = fly(
        d,
        "out",
        &[
            "--require",
            "outcomes.completed >= 100",
            "--summary-to",
            "s.md",
        ],
    );
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(stderr(&out).contains("FAIL"), "{}", stderr(&out));
    assert!(std::fs::read_to_string(d.join("s.md"))
        .unwrap()
        .contains("success"));
}

#[test]
fn r12_r13_a_closed_stderr_and_the_umask_are_respected() {
    use std::os::unix::fs::PermissionsExt;
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    // stderr into a pipe whose reader has gone: the run's own exit status.
    for (gate, code) in [("success.p >= 0", 0), ("outcomes.completed >= 100", 1)] {
        let mut child = skysail()
            .current_dir(d)
            .args([
                "run",
                "s.toml",
                "--backend",
                "cpu",
                "--out",
                "out",
                "--require",
                gate,
            ])
            .stdout(std::process::Stdio::piped())
            .stderr(std::process::Stdio::piped())
            .spawn()
            .unwrap();
        drop(child.stderr.take());
        drop(child.stdout.take());
        let status = child.wait().unwrap();
        assert_eq!(status.code(), Some(code), "{gate}");
    }
    // Files take the umask's mode.
    for (umask, mode) in [("022", 0o644), ("077", 0o600)] {
        let out = std::process::Command::new("sh")
            .current_dir(d)
            .arg("-c")
            .arg(format!(
                "umask {umask}; exec \"$0\" run s.toml --backend cpu --quiet --out u{umask}"
            ))
            .arg(env!("CARGO_BIN_EXE_skysail"))
            .output()
            .unwrap();
        assert_success(&out);
        for f in ["summary.json", "trajectories.csv", ".skysail", "index.html"] {
            let m = std::fs::metadata(d.join(format!("u{umask}/{f}"))).unwrap();
            assert_eq!(
                m.permissions().mode() & 0o777,
                mode,
                "{f} under umask {umask}"
            );
        }
    }
}

#[test]
fn r14_record_rows_and_headers_are_read_as_written() {
    use skysail::model::wind::record::csv::parse;
    let head = "time_s,speed_mps,from_deg,note\n";
    // A decimal comma splits a field: more fields than the header names.
    let e = parse(&format!("{head}0,3,5,\n600,3,5,55,\n"), "r.csv", None)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("line 3: has 5 fields where the header names 4 columns"),
        "{e}"
    );
    let e = parse(
        "time_s,speed_mps,from_deg,speed_mps\n0,3,5,4\n",
        "r.csv",
        None,
    )
    .unwrap_err()
    .to_string();
    assert!(
        e.contains("column 4: the header names `speed_mps` again (first in column 2)"),
        "{e}"
    );
    // The bundled record reads as before.
    let text =
        std::fs::read_to_string(root().join("scenarios/climates/synthetic-farm-2025.csv")).unwrap();
    assert!(parse(&text, "farm.csv", None).unwrap().0.len() > 8000);
}

#[test]
fn r15_only_skysails_own_set_aside_folders_are_restored() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    assert_success(&fly(d, "r15", &[]));
    // A user's backup, named like a leftover but not skysail's.
    std::fs::rename(d.join("r15"), d.join(".r15.old-backup")).unwrap();
    let backup = snapshot(&d.join(".r15.old-backup"));
    assert_success(&fly(d, "r15", &["--seed", "2"]));
    assert_eq!(snapshot(&d.join(".r15.old-backup")), backup);
    // A set-aside folder whose files changed is left as it is, not restored.
    std::fs::remove_dir_all(d.join("r15")).unwrap();
    std::fs::rename(d.join(".r15.old-backup"), d.join(".r15.old-424242")).unwrap();
    std::fs::write(d.join(".r15.old-424242/summary.md"), "edited").unwrap();
    let out = fly(d, "r15", &[]);
    assert_success(&out);
    assert!(stderr(&out).contains("left"), "{}", stderr(&out));
    assert_eq!(
        std::fs::read(d.join(".r15.old-424242/summary.md")).unwrap(),
        b"edited"
    );
}

#[test]
fn r17_r18_messages_inputs_and_paths() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    small(d, "");
    // A FIFO given as a scenario is refused at once, not read forever.
    let fifo = d.join("fifo.toml");
    assert!(std::process::Command::new("mkfifo")
        .arg(&fifo)
        .status()
        .unwrap()
        .success());
    let mut child = skysail()
        .current_dir(d)
        .args(["run", "fifo.toml", "--backend", "cpu"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let t0 = std::time::Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().unwrap() {
            break s;
        }
        if t0.elapsed().as_secs() > 30 {
            let _ = child.kill();
            panic!("a FIFO as scenario blocked");
        }
        std::thread::sleep(std::time::Duration::from_millis(20));
    };
    assert_eq!(status.code(), Some(2));
    // Numbers in messages: at most 12 significant digits.
    std::fs::write(
        d.join("big.toml"),
        SMALL.replace("duration_s = 120.0", "duration_s = 1e300"),
    )
    .unwrap();
    let err = refused(
        &run_in(d, &["run", "big.toml", "--backend", "cpu"]),
        &["mission.duration_s"],
    );
    assert!(
        err.contains("1e300") && !err.contains("000000000000000"),
        "{err}"
    );
    // `y/../c2` with `y` missing is `c2`, and shares c2's lock.
    assert_success(&fly(d, "y/../c2", &[]));
    assert!(d.join("c2/summary.json").exists() && !d.join("y").exists());
    // Bounds of +-1e308: refused for their span, no NaN said.
    problem(
        d,
        BUDGET,
        "[[variable]]\nname = \"speed\"\npath = \"control.speed_mps\"\nmin = -1e308\nmax = 1e308\n",
    );
    let err = refused(&optimize(d, &[]), &["variable[0].min", "max - min finite"]);
    assert!(!err.contains("NaN") && err.contains("-1e308"), "{err}");
    // An objective no free flight has: said as what it is, not as
    // constraints nobody gave.
    std::fs::write(
        d.join("opt.toml"),
        format!(
            "base = \"s.toml\"\nseed = 3\n[objective]\nkey = \"max_tension_n.max\"\ngoal = \"minimize\"\n[budget]\n{BUDGET}\nslice_points = 0\n{SPEED}"
        ),
    )
    .unwrap();
    let out = optimize(d, &[]);
    assert_eq!(out.status.code(), Some(1), "{}", stderr(&out));
    assert!(
        stderr(&out)
            .contains("no design gave the objective `metrics_tether.max_tension_n.max` a value"),
        "{}",
        stderr(&out)
    );
    // One trajectory is one trajectory.
    let one = run_in(
        d,
        &[
            "run",
            "s.toml",
            "--backend",
            "cpu",
            "--trajectories",
            "1",
            "--out",
            "one",
        ],
    );
    assert_success(&one);
    let all = format!("{}{}", String::from_utf8_lossy(&one.stdout), stderr(&one));
    assert!(!all.contains("1 trajectories"), "{all}");
}

#[test]
fn r11_long_traces_are_counted_on_disk_and_read_back_as_a_sample() {
    let tmp = tempfile::tempdir().unwrap();
    let d = tmp.path();
    // A mission that lasts (a path far longer than it can fly), traced in full.
    std::fs::write(
        d.join("long.toml"),
        SMALL
            .replace("trajectories = 64", "trajectories = 2")
            .replace("duration_s = 120.0", "duration_s = 3600.0")
            .replace(
                "points_m = [[0.0, 0.0], [150.0, 0.0], [150.0, 60.0]]",
                "points_m = [[0.0, 0.0], [100000.0, 0.0]]",
            ),
    )
    .unwrap();
    let args = [
        "run",
        "long.toml",
        "--backend",
        "cpu",
        "--quiet",
        "--trace",
        "2",
        "--out",
        "long",
    ];
    // On a file system with too little space: refused before flying.
    let out = skysail()
        .current_dir(d)
        .env("SKYSAIL_TEST_FREE_BYTES", "1000000")
        .args(args)
        .output()
        .unwrap();
    refused(&out, &["--trace", "would write about", "GiB free"]);
    assert!(!d.join("long").exists());
    // With room: flown, each trace every step; the page's trace figures
    // drawn from a sample of at most 100,000 rows (plus the last).
    let out = skysail().current_dir(d).args(args).output().unwrap();
    assert_success(&out);
    let rows = std::fs::read_to_string(d.join("long/traces/trace-0.csv"))
        .unwrap()
        .lines()
        .count();
    assert_eq!(rows, 72_002, "a header and 72,001 rows");
    let sampled = skysail::report::data::read_trace_sampled(
        &d.join("long/traces/trace-0.csv"),
        skysail::report::data::FIGURE_TRACE_ROWS,
    )
    .unwrap();
    let full = skysail::report::data::read_trace(&d.join("long/traces/trace-0.csv")).unwrap();
    assert_eq!(full.len(), 72_001);
    assert_eq!(
        sampled.len(),
        72_001,
        "under the figure's budget: every row"
    );
    let few = skysail::report::data::read_trace_sampled(&d.join("long/traces/trace-0.csv"), 1000)
        .unwrap();
    assert!(few.len() <= 1001 && few.len() >= 900, "{}", few.len());
    assert_eq!(few.last().unwrap().t_s, full.last().unwrap().t_s);
    assert_eq!(few[1].t_s, full[73].t_s);
}
