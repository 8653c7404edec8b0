//! The integration suite: one test binary, one module per concern.

mod answers;
mod cfd;
mod cli;
mod climates;
mod controller;
mod determinism;
mod docs;
mod fuzz;
mod gates;
mod gpu;
mod lanes;
mod optimize;
mod outputs;
mod ownership;
mod physics;
mod report;
mod safety;
mod scale;
mod study;
mod table_io;
mod tether;
mod vertical;
mod wind_stats;

/// A short scenario used where the bundled ones would be slow.
pub const SMALL: &str = r#"
name = "small"
[mission]
duration_s = 120.0
[path]
kind = "waypoints"
points_m = [[0.0, 0.0], [150.0, 0.0], [150.0, 60.0]]
corridor_half_width_m = 10.0
[monte_carlo]
trajectories = 64
seed = 11
[output]
traces = 2
"#;

/// Path of the `skysail` binary under test.
pub fn skysail() -> std::process::Command {
    std::process::Command::new(env!("CARGO_BIN_EXE_skysail"))
}

/// The repository root (where `scenarios/` lives).
pub fn root() -> std::path::PathBuf {
    std::path::PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// `skysail ARGS` run in `dir`.
pub fn run_in(dir: &std::path::Path, args: &[&str]) -> std::process::Output {
    skysail().current_dir(dir).args(args).output().unwrap()
}

/// The arguments of `skysail COMMAND FILE` on the CPU, quietly, into `out`.
pub fn quiet_cpu<'a>(command: &'a str, file: &'a str, out: &'a str) -> Vec<&'a str> {
    vec![command, file, "--backend", "cpu", "--quiet", "--out", out]
}

/// Writes `SMALL` with 8 trajectories, and `extra` after it, to `dir/s.toml`.
pub fn small(dir: &std::path::Path, extra: &str) {
    let text = SMALL.replace("trajectories = 64", "trajectories = 8");
    std::fs::write(dir.join("s.toml"), format!("{text}\n{extra}")).unwrap();
}

/// Flies `s.toml` of `dir` on the CPU, quietly, into `out`, with `extra` flags.
pub fn fly(dir: &std::path::Path, out: &str, extra: &[&str]) -> std::process::Output {
    let mut args = quiet_cpu("run", "s.toml", out);
    args.extend_from_slice(extra);
    run_in(dir, &args)
}

/// Fails with the command's stderr unless it exited successfully.
pub fn assert_success(out: &std::process::Output) {
    assert!(
        out.status.success(),
        "{}",
        String::from_utf8_lossy(&out.stderr)
    );
}

/// Every file below `dir` with its bytes.
pub fn snapshot(dir: &std::path::Path) -> std::collections::BTreeMap<String, Vec<u8>> {
    let mut out = std::collections::BTreeMap::new();
    let mut stack = vec![dir.to_path_buf()];
    while let Some(d) = stack.pop() {
        for e in std::fs::read_dir(&d).unwrap().flatten() {
            let p = e.path();
            if p.is_dir() {
                stack.push(p);
            } else {
                let rel = p.strip_prefix(dir).unwrap().display().to_string();
                out.insert(rel, std::fs::read(&p).unwrap());
            }
        }
    }
    out
}
