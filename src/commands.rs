//! The jobs behind each subcommand, readable top to bottom:
//! load the scenario, build the engine, fly, summarise, write.

use crate::cli::Backend;
use crate::engine::cpu::CpuEngine;
use crate::engine::gpu::{GpuEngine, Want};
use crate::engine::{Engine, Precision};
use crate::error::Error;
use crate::model::aero::{self, AeroTable};
use crate::model::flight::trajectory_wind;
use crate::model::wind::generator::{
    from_deg, mean_wind, record_points, wind_init, wind_step, wind_vector, WindParams,
};
use crate::report::{self, Summary};
use crate::scenario::{self, Overrides, Run};
use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Writes to stdout; a closed pipe (`skysail table show | head`) is not an error.
fn emit(text: &str) -> Result<()> {
    match std::io::stdout().lock().write_all(text.as_bytes()) {
        Err(e) if e.kind() != std::io::ErrorKind::BrokenPipe => Err(e.into()),
        _ => Ok(()),
    }
}

macro_rules! say {
    ($($arg:tt)*) => { emit(&format!("{}\n", format_args!($($arg)*)))? };
}

/// Options of `skysail run`.
#[derive(Clone, Debug)]
pub struct RunArgs {
    pub backend: Backend,
    pub filtered_table: bool,
    pub scenario: PathBuf,
    pub trajectories: Option<u32>,
    pub seed: Option<u64>,
    pub out: Option<PathBuf>,
    pub threads: Option<usize>,
    pub trace: Option<u32>,
    pub precision: Precision,
    pub quiet: bool,
    pub no_report: bool,
    /// Fly only these trajectory ids (replay).
    pub only: Option<Vec<u32>>,
    /// Fly only this shard, `I/N`.
    pub shard: Option<String>,
    /// Memory a run may need, GiB (default: half the machine's).
    pub max_memory_gib: Option<f64>,
    /// Gates from the command line.
    pub require: Vec<String>,
    /// File to append summary.md to.
    pub summary_to: Option<PathBuf>,
}

fn progress_bar(n: u64, quiet: bool) -> ProgressBar {
    let target = if quiet {
        ProgressDrawTarget::hidden()
    } else {
        ProgressDrawTarget::stderr()
    };
    let pb = ProgressBar::with_draw_target(Some(n), target);
    pb.set_style(
        ProgressStyle::with_template(
            "{spinner} [{elapsed_precise}] {bar:40} {pos}/{len} trajectories, eta {eta}",
        )
        .expect("valid template"),
    );
    pb
}

/// `skysail run`.
pub fn run(args: &RunArgs) -> Result<()> {
    check_threads(args.threads)?;
    let overrides = Overrides {
        trajectories: args.trajectories,
        seed: args.seed,
        traces: args.trace,
        require: args.require.clone(),
    };
    let mut run = scenario::load(&args.scenario, &overrides)?;
    if let Some(ids) = &args.only {
        if args.shard.is_some() {
            return Err(Error::Flag {
                flag: "--shard".into(),
                value: "with --only".into(),
                valid: "a replay flies the ids it names; give one of --only or --shard".into(),
            }
            .into());
        }
        return replay(args, &run, ids);
    }
    if let Some(text) = &args.shard {
        let (i, n) = parse_shard(text)?;
        run = run.sharded(i, n)?;
    }
    let dir = args
        .out
        .clone()
        .or_else(|| run.output_dir.clone())
        .unwrap_or_else(|| {
            let name = match run.shard {
                Some(s) => format!("{}-shard-{}-of-{}", run.name, s.index, s.shards),
                None => run.name.clone(),
            };
            Path::new("reports").join(name)
        });
    let engine = choose_engine(
        args.backend,
        args.threads,
        args.precision,
        args.filtered_table,
        args.quiet,
    )?;
    let how = Execution {
        backend: args.backend,
        threads: args.threads,
        precision: args.precision,
        quiet: args.quiet,
        no_report: args.no_report,
        max_memory_gib: args.max_memory_gib,
    };
    let summary = execute(engine.as_ref(), &run, &dir, &how, &|_, _| Ok(()))?;
    if !args.quiet {
        print_summary(&summary, &dir)?;
    }
    if let Some(file) = &args.summary_to {
        append_summary(file, &summary, &dir)?;
    }
    judge(
        summary.gates.iter().map(|v| ("", v)),
        &dir.display().to_string(),
    )
}

/// `I/N` of `--shard`.
fn parse_shard(text: &str) -> crate::error::Result<(u32, u32)> {
    let bad = || Error::Flag {
        flag: "--shard".into(),
        value: text.to_string(),
        valid: "must be I/N with whole numbers 0 <= I < N, for example 0/4".into(),
    };
    let (i, n) = text.split_once('/').ok_or_else(bad)?;
    let (i, n) = (
        i.trim().parse::<u32>().map_err(|_| bad())?,
        n.trim().parse::<u32>().map_err(|_| bad())?,
    );
    Ok((i, n))
}

/// Appends the Markdown summary of the run in `dir` to `file` (created if
/// missing), its links made relative to the working directory.
fn append_summary(file: &Path, summary: &Summary, dir: &Path) -> Result<()> {
    let prefix = format!("{}/", dir.display());
    append_text(file, &report::markdown::summary_md(summary, &prefix))
}

/// Appends `text` and a blank line to `file` (created if missing).
fn append_text(file: &Path, text: &str) -> Result<()> {
    use std::io::Write;
    std::fs::OpenOptions::new()
        .create(true)
        .append(true)
        .open(file)
        .and_then(|mut f| f.write_all(format!("{text}\n").as_bytes()))
        .map_err(|e| Error::io(file, e))
        .context("--summary-to")?;
    Ok(())
}

/// Lists the verdicts on stderr, each after its label (a study's case name,
/// or nothing); an error (exit status 1) when any failed.
fn judge<'a>(
    verdicts: impl IntoIterator<Item = (&'a str, &'a report::gates::Verdict)>,
    where_: &str,
) -> Result<()> {
    let (mut failed, mut total) = (0, 0);
    for (label, v) in verdicts {
        let sep = if label.is_empty() { "" } else { ": " };
        eprintln!("{label}{sep}{}", report::gates::describe(v));
        total += 1;
        failed += usize::from(!v.pass);
    }
    if failed > 0 {
        return Err(Error::GatesFailed {
            failed,
            total,
            where_: where_.to_string(),
        }
        .into());
    }
    Ok(())
}

/// `skysail run --only`: flies just the listed trajectories on the CPU
/// engine (the reference) and writes their traces and a report.
fn replay(args: &RunArgs, run: &Run, ids: &[u32]) -> Result<()> {
    let n = run.plan.trajectories;
    let mut ids = ids.to_vec();
    ids.sort_unstable();
    ids.dedup();
    if let Some(bad) = ids.iter().find(|&&id| id >= n) {
        return Err(Error::Flag {
            flag: "--only".into(),
            value: bad.to_string(),
            valid: format!(
                "trajectory ids 0 to {} (the run has {n} trajectories)",
                n - 1
            ),
        }
        .into());
    }
    if args.backend == Backend::Gpu || args.filtered_table {
        return Err(Error::Flag {
            flag: "--only".into(),
            value: "with --backend gpu".into(),
            valid: "replays fly on the CPU engine, the reference; use --backend cpu or auto".into(),
        }
        .into());
    }
    let dir = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("reports").join(format!("{}-replay", run.name)));
    if !args.quiet {
        eprintln!(
            "replaying {} of {n} trajectories on the CPU engine",
            ids.len()
        );
    }
    check_trace_memory(ids.len() as u32, &run.plan, "--only")?;
    let staged = report::Staged::begin(&dir)?;
    let engine = CpuEngine {
        threads: args.threads,
        precision: args.precision,
        ..Default::default()
    };
    let pb = progress_bar(ids.len() as u64, args.quiet);
    let t0 = Instant::now();
    let out = engine.run_ids(&run.plan, &ids, 1, &|k| pb.inc(k))?;
    pb.finish_and_clear();
    // A replay's few trajectories are not the run's population: its gates
    // are not judged on them.
    let mut summary = Summary::new(run, &out, t0.elapsed().as_secs_f64()).judged(&[]);
    summary.replayed_ids = Some(ids.clone());
    let traces: Vec<(u32, &[crate::model::flight::TraceRow])> = out
        .traces
        .iter()
        .map(|(id, t)| (*id, t.as_slice()))
        .collect();
    write_and_render(
        run,
        staged.dir(),
        &out,
        &summary,
        &traces,
        &traces,
        args.no_report,
    )?;
    staged.commit()?;
    if !args.quiet {
        print_summary(&summary, &dir)?;
    }
    Ok(())
}

/// Writes a run's data files and, unless `no_report`, renders its report.
fn write_and_render(
    run: &Run,
    dir: &Path,
    out: &crate::engine::RunOutput,
    summary: &Summary,
    traces: &[(u32, &[crate::model::flight::TraceRow])],
    tracks: &[(u32, &[crate::model::flight::TraceRow])],
    no_report: bool,
) -> Result<()> {
    let toml = scenario::effective_toml(
        &run.toml,
        run.plan.seed,
        run.total_trajectories(),
        &run.base_dir,
    );
    report::write_run(dir, out, summary, traces, tracks, &toml)
        .with_context(|| format!("writing the results of {}", run.name))?;
    if !no_report {
        report::render(dir).with_context(|| format!("rendering the report of {}", run.name))?;
    }
    Ok(())
}

/// How a run is executed (the parts of the command line below the scenario).
#[derive(Clone, Copy, Debug)]
pub struct Execution {
    pub backend: Backend,
    pub threads: Option<usize>,
    pub precision: Precision,
    pub quiet: bool,
    pub no_report: bool,
    /// Memory a run may need, GiB (default: half the machine's).
    pub max_memory_gib: Option<f64>,
}

/// Flies `run` on `engine` and writes its data files and report into `dir`
/// as one transaction: `finish` adds its files to the staging folder last,
/// and `dir` is replaced only when everything succeeded.
pub fn execute(
    engine: &dyn Engine,
    run: &Run,
    dir: &Path,
    how: &Execution,
    finish: &dyn Fn(&Path, &Summary) -> crate::error::Result<()>,
) -> Result<Summary> {
    check_trace_memory(run.traces, &run.plan, "--trace (or output.traces)")?;
    check_memory(&run.plan, run.traces, how.max_memory_gib)?;
    let staged = report::Staged::begin(dir)?;
    let pb = progress_bar(run.plan.trajectories as u64, how.quiet);
    let t0 = Instant::now();
    // Only the traces asked for are kept at every step; the figures' tracks
    // and representative traces are flown again below at their resolution.
    let out = fly(
        engine,
        run,
        run.traces,
        how.threads,
        how.precision,
        how.backend,
        &pb,
    )?;
    let wall = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let summary = complete_run(run, staged.dir(), &out, wall, how)?;
    if let Some(s) = run.shard {
        // What merge verifies: every file of the shard as it was written.
        let ran = format!("{} {}", summary.backend, summary.precision);
        crate::study::Manifest::write(staged.dir(), &shard_key(&s), &ran)?;
    }
    finish(staged.dir(), &summary)?;
    staged.commit()?;
    Ok(summary)
}

/// The key of a shard's manifest.
fn shard_key(s: &scenario::Shard) -> String {
    format!(
        "shard {}/{} (trajectories {} to {} of {})",
        s.index,
        s.shards,
        s.first_id,
        (s.first_id + s.count).saturating_sub(1),
        s.total
    )
}

/// Writes the data files and report of a flown (or merged) run into `dir`:
/// its summary, the track sample and the representative trajectories flown
/// again on the CPU at their resolution. Returns the summary.
pub fn complete_run(
    run: &Run,
    dir: &Path,
    out: &crate::engine::RunOutput,
    wall: f64,
    how: &Execution,
) -> Result<Summary> {
    let mut summary = Summary::new(run, out, wall);
    if let Some(s) = run.shard {
        // A shard's trajectories are not the run's population: its gates
        // are judged on the merged run.
        summary = summary.judged(&[]);
        summary.shard = Some(s);
    }
    // The track sample (the first trajectories and some failures) at one
    // point a second and the representative trajectories at up to
    // REPRESENTATIVE_ROWS rows, re-flown on the CPU (the same model,
    // deterministic) unless already traced in full.
    let reps = &summary.stats.representatives;
    let lo = run.plan.first_id;
    let first = lo + report::TRACK_SAMPLE.min(run.plan.trajectories);
    let failed = report::failed_sample(&out.results);
    let new = |ids: Vec<u32>| -> Vec<u32> {
        let mut v: Vec<u32> = ids.into_iter().filter(|id| *id >= run.traces).collect();
        v.sort_unstable();
        v.dedup();
        v
    };
    let cpu = CpuEngine {
        threads: how.threads,
        precision: how.precision,
        ..Default::default()
    };
    let step_s = run.plan.mission.step_s;
    let track_stride = ((1.0 / step_s).round() as u32).max(1);
    let rep_stride = run.plan.steps().div_ceil(REPRESENTATIVE_ROWS).max(1);
    let track_ids = new((lo..first).chain(failed.iter().cloned()).collect());
    let rep_ids = new(reps
        .median_energy
        .iter()
        .chain(reps.worst_failure.iter())
        .cloned()
        .collect());
    let tracked = cpu
        .run_ids(&run.plan, &track_ids, track_stride, &|_| {})?
        .traces;
    let represented = cpu
        .run_ids(&run.plan, &rep_ids, rep_stride, &|_| {})?
        .traces;
    let full: Vec<(u32, &[crate::model::flight::TraceRow])> = out
        .traces
        .iter()
        .map(|(id, t)| (*id, t.as_slice()))
        .collect();
    let traces: Vec<(u32, &[crate::model::flight::TraceRow])> = full
        .iter()
        .cloned()
        .chain(represented.iter().map(|(id, t)| (*id, t.as_slice())))
        .collect();
    let tracks: Vec<(u32, &[crate::model::flight::TraceRow])> = full
        .iter()
        .cloned()
        .filter(|(id, _)| (lo..first).contains(id) || failed.contains(id))
        .chain(tracked.iter().map(|(id, t)| (*id, t.as_slice())))
        .collect();
    write_and_render(run, dir, out, &summary, &traces, &tracks, how.no_report)?;
    Ok(summary)
}

/// The machine's memory, bytes (Linux `/proc/meminfo`), if known.
fn machine_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// Address space a run may still map, bytes: the soft RLIMIT_AS (`ulimit
/// -v`, from `/proc/self/limits`) less what the process maps now
/// (`VmSize`) and an allowance for the allocator's per-thread arenas and
/// the threads' stacks; `None` when unlimited or unknown.
fn address_space_left_bytes(threads: usize) -> Option<f64> {
    let limits = std::fs::read_to_string("/proc/self/limits").ok()?;
    let line = limits
        .lines()
        .find(|l| l.starts_with("Max address space"))?;
    let soft: f64 = line
        .trim_start_matches("Max address space")
        .split_whitespace()
        .next()?
        .parse()
        .ok()?;
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let vm_kib: f64 = status
        .lines()
        .find(|l| l.starts_with("VmSize:"))
        .and_then(|l| l.split_whitespace().nth(1)?.parse().ok())
        .unwrap_or(0.0);
    let allowance = (threads as f64 + 1.0) * 72.0 * (1u64 << 20) as f64;
    Some((soft - vm_kib * 1024.0 - allowance).max(0.0))
}

/// Memory the process's cgroup (v2) may still use, bytes: its `memory.max`
/// less its `memory.current`, with the cgroup's folder; `None` when there
/// is no limit or no cgroup v2.
fn cgroup_memory_left_bytes() -> Option<(f64, PathBuf)> {
    let cgroup = std::fs::read_to_string("/proc/self/cgroup").ok()?;
    let rel = cgroup.lines().find_map(|l| l.strip_prefix("0::"))?;
    let dir = Path::new("/sys/fs/cgroup").join(rel.trim_start_matches('/'));
    let max: f64 = std::fs::read_to_string(dir.join("memory.max"))
        .ok()?
        .trim()
        .parse()
        .ok()?;
    let current: f64 = std::fs::read_to_string(dir.join("memory.current"))
        .ok()
        .and_then(|t| t.trim().parse().ok())
        .unwrap_or(0.0);
    Some(((max - current).max(0.0), dir))
}

/// The memory a run may use, bytes, and what sets it: the smallest of
/// `--max-memory-gib` (else half the machine's memory), the address space
/// left under RLIMIT_AS and what the cgroup's `memory.max` leaves.
fn memory_limit(limit_gib: Option<f64>, threads: usize) -> Option<(f64, String)> {
    let mut limits: Vec<(f64, String)> = Vec::new();
    match limit_gib {
        Some(l) => limits.push((l * GIB, "--max-memory-gib".into())),
        None => {
            if let Some(m) = machine_memory_bytes() {
                limits.push((0.5 * m, "half this machine's memory".into()));
            }
        }
    }
    if let Some(a) = address_space_left_bytes(threads) {
        limits.push((
            a,
            "the address space the process may still map under its limit (RLIMIT_AS, ulimit -v)"
                .into(),
        ));
    }
    if let Some((c, dir)) = cgroup_memory_left_bytes() {
        limits.push((
            c,
            format!(
                "what the cgroup's memory limit leaves ({})",
                dir.join("memory.max").display()
            ),
        ));
    }
    limits.into_iter().min_by(|a, b| a.0.total_cmp(&b.0))
}

const GIB: f64 = (1u64 << 30) as f64;

/// Bytes of full-resolution traces of `count` trajectories of `plan`.
fn trace_bytes(count: u32, plan: &crate::model::Plan) -> f64 {
    let row = std::mem::size_of::<crate::model::flight::TraceRow>() as f64;
    count as f64 * (plan.steps() as f64 + 1.0) * row
}

/// Memory a run of `plan` tracing `traces` trajectories in full needs,
/// bytes: per trajectory its result, the engine's state and constants
/// (152 + 128 B on the GPU) and the statistics' working copies (three f64
/// per metric); the full traces; the table in f64 and f32.
pub fn memory_estimate(plan: &crate::model::Plan, traces: u32) -> f64 {
    let per_trajectory =
        std::mem::size_of::<crate::model::flight::FlightResult>() + 152 + 128 + 16 * 8 * 3;
    plan.trajectories as f64 * per_trajectory as f64
        + trace_bytes(traces, plan)
        + plan.table.cells.len() as f64 * (32.0 + 16.0)
}

/// Refuses, before flying, a run whose estimated memory exceeds what it may
/// use (`memory_limit`), naming the limit that binds.
fn check_memory(
    plan: &crate::model::Plan,
    traces: u32,
    limit_gib: Option<f64>,
) -> crate::error::Result<()> {
    if let Some(l) = limit_gib {
        if !(l.is_finite() && l > 0.0) {
            return Err(Error::Flag {
                flag: "--max-memory-gib".into(),
                value: l.to_string(),
                valid: "must be a positive number of GiB".into(),
            });
        }
    }
    let threads = rayon::current_num_threads();
    let Some((limit, what)) = memory_limit(limit_gib, threads) else {
        return Ok(());
    };
    let need = memory_estimate(plan, traces);
    if need > limit {
        return Err(Error::Flag {
            flag: "--trajectories (or monte_carlo.trajectories)".into(),
            value: plan.trajectories.to_string(),
            valid: format!(
                "the run would need about {:.2} GiB ({} trajectories at {:.2} kB each, traces and table), \
                 more than the {:.2} GiB allowed by {what}; fly fewer trajectories{}",
                need / GIB,
                plan.trajectories,
                (need - trace_bytes(traces, plan)) / plan.trajectories.max(1) as f64 / 1e3,
                limit / GIB,
                if what.starts_with("--max") || what.starts_with("half") {
                    " or raise --max-memory-gib"
                } else {
                    ", or shard the run (--shard I/N) and merge the shards"
                }
            ),
        });
    }
    Ok(())
}

/// Rows at most of a representative trajectory's trace (the trace figure
/// draws 2,000 points).
pub const REPRESENTATIVE_ROWS: u32 = 20_000;

/// Most memory the full-resolution traces of a run may take, bytes.
pub const MAX_TRACE_BYTES: f64 = 4.0 * GIB;

/// Refuses, before flying, full traces of `count` trajectories that would
/// take more than `MAX_TRACE_BYTES`.
fn check_trace_memory(
    count: u32,
    plan: &crate::model::Plan,
    flag: &str,
) -> crate::error::Result<()> {
    let bytes = trace_bytes(count, plan);
    if bytes > MAX_TRACE_BYTES {
        return Err(Error::Flag {
            flag: flag.into(),
            value: count.to_string(),
            valid: format!(
                "full traces of {count} trajectories of {} steps need {:.1} GiB, more than the {} GiB \
                 allowed; trace fewer trajectories (--trace 0 keeps none) or a longer step_s",
                plan.steps(),
                bytes / GIB,
                MAX_TRACE_BYTES / GIB
            ),
        });
    }
    Ok(())
}

/// Most CPU worker threads a run may ask for.
pub const MAX_THREADS: usize = 1024;

fn check_threads(threads: Option<usize>) -> crate::error::Result<()> {
    match threads {
        Some(t) if t == 0 || t > MAX_THREADS => Err(Error::Flag {
            flag: "--threads".into(),
            value: t.to_string(),
            valid: format!("must be 1 to {MAX_THREADS}"),
        }),
        _ => Ok(()),
    }
}

/// The engine for a `--backend` choice. `auto` takes a hardware GPU when
/// there is one and the CPU otherwise, and says which on stderr.
pub fn choose_engine(
    backend: Backend,
    threads: Option<usize>,
    precision: Precision,
    filtered_table: bool,
    quiet: bool,
) -> Result<Box<dyn Engine>> {
    check_threads(threads)?;
    let open = |want| -> crate::error::Result<GpuEngine> {
        GpuEngine::new(
            std::sync::Arc::new(crate::engine::gpu::Gpu::open(want)?),
            filtered_table,
        )
    };
    if filtered_table && matches!(backend, Backend::Cpu | Backend::CpuScalar) {
        return Err(Error::Flag {
            flag: "--filtered-table".into(),
            value: "with --backend cpu".into(),
            valid: "the filtered table is a GPU sampler path; use --backend gpu or auto".into(),
        }
        .into());
    }
    let cpu = || -> Box<dyn Engine> {
        Box::new(CpuEngine {
            threads,
            precision,
            ..Default::default()
        })
    };
    let engine: Box<dyn Engine> = match backend {
        Backend::Cpu => cpu(),
        Backend::CpuScalar => Box::new(CpuEngine {
            threads,
            precision,
            lanes: false,
            ..Default::default()
        }),
        Backend::Gpu => {
            if precision == Precision::F64 {
                return Err(Error::Flag {
                    flag: "--precision".into(),
                    value: "f64".into(),
                    valid: "the GPU engine runs in f32; use --backend cpu for the f64 reference"
                        .into(),
                }
                .into());
            }
            Box::new(open(Want::Any)?)
        }
        Backend::Auto => match (precision, open(Want::Hardware)) {
            (Precision::F32, Ok(gpu)) => Box::new(gpu),
            _ => cpu(),
        },
    };
    if !quiet {
        eprintln!("backend: {} ({})", engine.backend(), engine.adapter());
    }
    Ok(engine)
}

/// Flies a run on `engine`; under `auto`, a GPU that fails mid-run hands
/// the run to the CPU.
#[allow(clippy::too_many_arguments)]
fn fly(
    engine: &dyn Engine,
    run: &Run,
    traces: u32,
    threads: Option<usize>,
    precision: Precision,
    backend: Backend,
    pb: &ProgressBar,
) -> Result<crate::engine::RunOutput> {
    match engine.run(&run.plan, traces, &|n| pb.inc(n)) {
        Err(e @ (Error::Gpu { .. } | Error::GpuLost { .. })) if backend == Backend::Auto => {
            eprintln!("warning: {e}; finishing the run on the CPU");
            pb.reset();
            let cpu = CpuEngine {
                threads,
                precision,
                ..Default::default()
            };
            Ok(cpu.run(&run.plan, traces, &|n| pb.inc(n))?)
        }
        other => Ok(other?),
    }
}

fn print_summary(s: &Summary, dir: &Path) -> Result<()> {
    say!(
        "{}: {} trajectories on {} ({}, {}) in {:.2} s, {:.3e} trajectory-steps/s",
        s.scenario,
        s.trajectories,
        s.backend,
        s.adapter,
        s.precision,
        s.wall_s,
        s.throughput_traj_steps_per_s
    );
    if let Some(r) = &s.record {
        say!(
            "  measured climate: {}; starts {} ({:.1} days allowed), wind carried from {} m to {} m by the {} (x {:.3})",
            r.description,
            r.window,
            r.allowed_start_days,
            r.height_m,
            r.altitude_m,
            r.shear,
            r.height_factor
        );
    }
    let st = &s.stats;
    let o = &st.outcomes;
    say!(
        "  success {:.1} % (95 % interval {:.1} .. {:.1} %): completed {}, timed out {}, blown off {}, numerical {}",
        100.0 * st.success.p,
        100.0 * st.success.ci95[0],
        100.0 * st.success.ci95[1],
        o.completed,
        o.timed_out,
        o.blown_off,
        o.numerical
    );
    let w = &st.wind_limit_mps;
    match (w.p90, w.p90_ci95) {
        (Some(v), Some(ci)) => say!(
            "  90 % mission success up to {v:.2} m/s mean wind (95 % interval {:.2} .. {:.2} m/s)",
            ci[0],
            ci[1]
        ),
        (Some(v), None) => say!("  90 % mission success up to {v:.2} m/s mean wind"),
        _ => say!(
            "  90 % mission success: no limit within the sampled winds ({})",
            w.note.as_deref().unwrap_or("no fit")
        ),
    }
    let m = &st.metrics;
    let (e, x, c) = (
        m.get("energy_j"),
        m.get("rms_cross_track_m"),
        m.get("time_in_corridor_frac"),
    );
    if m.n == 0 {
        say!("  completed missions: none, so no energy or tracking statistics of completed missions (summary.json has those of every trajectory flown under metrics_flown)");
        say!("  wrote {}", dir.display());
        return Ok(());
    }
    say!(
        "  completed missions (n = {}): energy median {:.1} kJ (95 % interval {:.1} .. {:.1}, P95 {:.1}), RMS cross-track median {:.2} m (P95 {:.2}), in corridor {:.1} %",
        m.n,
        e.p50 / 1e3,
        e.p50_ci95[0] / 1e3,
        e.p50_ci95[1] / 1e3,
        e.p95 / 1e3,
        x.p50,
        x.p95,
        100.0 * c.mean
    );
    say!("  wrote {}", dir.display());
    Ok(())
}

fn run_or_default(scenario: Option<&Path>) -> Result<Run> {
    Ok(match scenario {
        Some(p) => scenario::load(p, &Overrides::default())?,
        None => scenario::default_run(&Overrides::default())?,
    })
}

/// A human-readable description of a table.
pub fn describe_table(t: &AeroTable<f64>) -> String {
    let mut s = String::new();
    let src = match &t.source {
        aero::Source::Builtin => "builtin semi-empirical model".to_string(),
        aero::Source::Imported { path, policy } => format!("{path} (out_of_range = {policy})"),
    };
    s += &format!("source: {src}\n");
    s += &format!(
        "reference density: {} kg/m^3, symmetric: {}\n",
        t.rho_ref_kg_m3, t.symmetric
    );
    for (name, a, deg) in [
        ("beta_a", t.beta, true),
        ("gamma_s", t.gamma, true),
        ("speed", t.speed, false),
    ] {
        let k = if deg {
            180.0 / std::f64::consts::PI
        } else {
            1.0
        };
        let u = if deg { "deg" } else { "m/s" };
        s += &format!(
            "{name:>8}: {} points, {:.3} .. {:.3} {u}, step {:.4} {u}\n",
            a.n,
            a.start * k,
            a.end() * k,
            a.step * k
        );
    }
    s += &format!(
        "filled or clamped cells: {:.2} %\n",
        100.0 * t.filled_fraction()
    );
    s
}

/// `skysail devices`.
pub fn devices() -> Result<()> {
    let list = crate::engine::gpu::device::adapters();
    if list.is_empty() {
        say!("no GPU adapters found (on Linux: apt-get install mesa-vulkan-drivers libvulkan1 gives a software one)");
    }
    for a in list {
        let i = a.get_info();
        let l = a.limits();
        say!("{}", crate::engine::gpu::device::describe(&i));
        say!("  driver: {} {}", i.driver, i.driver_info);
        say!(
            "  max storage binding {} MiB, max buffer {} MiB, max workgroups per dimension {}, \
             max invocations per workgroup {}, max 3D texture {}, FLOAT32_FILTERABLE {}",
            l.max_storage_buffer_binding_size >> 20,
            l.max_buffer_size >> 20,
            l.max_compute_workgroups_per_dimension,
            l.max_compute_invocations_per_workgroup,
            l.max_texture_dimension_3d,
            a.features().contains(wgpu::Features::FLOAT32_FILTERABLE)
        );
    }
    Ok(())
}

/// Options of `skysail bench`.
#[derive(Clone, Debug)]
pub struct BenchArgs {
    pub scenario: Option<PathBuf>,
    pub backend: Backend,
    pub trajectories: Option<u32>,
    pub threads: Option<usize>,
    pub json: bool,
    pub filtered_table: bool,
    /// Fly the scenario once in calm air and compare with the physical floor.
    pub calm: bool,
    /// Time the integration step of the scalar and the lane model.
    pub kernel: bool,
    /// Backends to compare in one invocation, and the rounds.
    pub compare: Vec<Backend>,
    pub rounds: u32,
}

/// `skysail bench --compare A,B,...`: the scenario flown on each backend in
/// turn, `rounds` times, each backend's median rate against the first's.
fn bench_compare(
    path: &Path,
    trajectories: Option<u32>,
    threads: Option<usize>,
    backends: &[Backend],
    rounds: u32,
    json: bool,
) -> Result<()> {
    let run = scenario::load(
        path,
        &Overrides {
            trajectories,
            traces: Some(0),
            ..Default::default()
        },
    )?;
    let engines = backends
        .iter()
        .map(|&b| choose_engine(b, threads, Precision::F32, false, true))
        .collect::<Result<Vec<_>>>()?;
    let rounds = rounds.max(1);
    let mut rates = vec![Vec::new(); engines.len()];
    let mut names = vec![String::new(); engines.len()];
    let mut steps = vec![0u64; engines.len()];
    for _ in 0..rounds {
        for (i, e) in engines.iter().enumerate() {
            let t0 = Instant::now();
            let out = e.run(&run.plan, 0, &|_| {})?;
            let wall = t0.elapsed().as_secs_f64();
            let summary = Summary::new(&run, &out, wall);
            rates[i].push(summary.throughput_traj_steps_per_s);
            names[i] = format!("{} ({})", out.backend, out.adapter);
            steps[i] = summary.integrated_steps;
        }
    }
    let median = |v: &[f64]| {
        let mut v = v.to_vec();
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let base = median(&rates[0]);
    if json {
        let rows: Vec<_> = (0..engines.len())
            .map(|i| {
                serde_json::json!({
                    "engine": names[i],
                    "traj_steps_per_s": rates[i],
                    "median_traj_steps_per_s": median(&rates[i]),
                    "against_first": median(&rates[i]) / base,
                    "integrated_steps": steps[i],
                })
            })
            .collect();
        say!(
            "{}",
            serde_json::json!({"scenario": run.name, "trajectories": run.plan.trajectories, "rounds": rounds, "engines": rows})
        );
    } else {
        say!(
            "{}: {} trajectories x up to {} steps, {} rounds (median trajectory-steps/s)",
            run.name,
            run.plan.trajectories,
            run.plan.steps(),
            rounds
        );
        for i in 0..engines.len() {
            say!(
                "  {:<40} {:.3e}  {:.2}x  ({} steps integrated)",
                names[i],
                median(&rates[i]),
                median(&rates[i]) / base,
                steps[i]
            );
        }
    }
    Ok(())
}

/// `skysail bench --kernel`: the RK4 step (table lookups and tether
/// included) of the scalar model against its lane version, 8 x f32, on one
/// thread, each lane a trajectory of the scenario in its own mean wind,
/// restarted at rest every 2,000 steps.
fn bench_kernel(path: &Path, json: bool) -> Result<()> {
    use crate::model::dynamics as scalar;
    use crate::model::flight::{Context, TrajectoryConsts};
    use crate::model::lanes::{dynamics as lanes, L, V2 as LV2};
    use crate::model::real::V2;
    use crate::model::tether::TetherStep;
    const N: usize = 8;
    const STEPS: u32 = 400_000;
    const RESTART: u32 = 2_000;
    let run = scenario::load(path, &Overrides::default())?;
    let plan = &run.plan;
    let ctx = Context::<f32>::new(plan);
    let tc: Vec<TrajectoryConsts<f32>> = (0..N as u32)
        .map(|i| TrajectoryConsts::new(plan, i))
        .collect();
    let wind: Vec<V2<f32>> = tc
        .iter()
        .map(|t| {
            let (s, c) = t.wind.from_rad.sin_cos();
            V2::new(-s, -c).scale(t.wind.mean_speed)
        })
        .collect();
    let rest = |i: usize| scalar::State {
        heading: (-wind[i]).angle(),
        ..Default::default()
    };
    let controls = scalar::Controls {
        sail: 0.1,
        f1: 10.0,
        f2: 12.0,
    };
    let dt = ctx.dt;
    let ts = TetherStep {
        anchor: crate::model::tether::anchor_at(&ctx.tether, 0.0),
        l0: 1e4,
        ..Default::default()
    };
    let t0 = Instant::now();
    let mut check = 0.0f64;
    for i in 0..N {
        let mut s = rest(i);
        for k in 0..STEPS / N as u32 {
            if k % RESTART == 0 {
                s = rest(i);
            }
            s = scalar::rk4_step(
                &ctx.table,
                &tc[i].body,
                &s,
                &controls,
                wind[i],
                wind[i],
                dt,
                &ctx.tether,
                &ts,
            )
            .0;
        }
        check += s.pos.x as f64;
    }
    let scalar_rate = STEPS as f64 / t0.elapsed().as_secs_f64();
    let body = lanes::Body::<f32, N>::from_fn(|i| tc[i].body);
    let c = lanes::Controls::<f32, N>::from_fn(|_| controls);
    let w = LV2::<f32, N>::from_fn(|i| wind[i]);
    let lts = lanes::TetherStep::<f32, N> {
        anchor: LV2::splat(ts.anchor),
        anchor_vel: LV2::zero(),
        l0: L::splat(ts.l0),
        reel: L::zero(),
    };
    let start = lanes::State::<f32, N>::from_fn(rest);
    let fly = || {
        let mut s = start;
        for k in 0..STEPS / N as u32 {
            if k % RESTART == 0 {
                s = start;
            }
            s = lanes::rk4_step(
                &ctx.table,
                &body,
                &s,
                &c,
                w,
                w,
                L::splat(dt),
                &ctx.tether,
                &lts,
            )
            .0;
        }
        s
    };
    let t0 = Instant::now();
    let s = fly();
    let lane_rate = STEPS as f64 / t0.elapsed().as_secs_f64();
    let lane_check: f64 = s.pos.x.0.iter().map(|&x| x as f64).sum();
    // Both flew the same steps: the lane version gives the scalar's bits.
    let same = lane_check == check;
    if json {
        say!(
            "{}",
            serde_json::json!({
                "scenario": run.name,
                "scalar_steps_per_s": scalar_rate,
                "lanes": N,
                "lane_steps_per_s": lane_rate,
                "same_result": same,
            })
        );
    } else {
        say!(
            "{}: RK4 step on one thread: scalar {:.3e} steps/s, lanes (8 x f32) {:.3e} steps/s ({:.1}x){}",
            run.name,
            scalar_rate,
            lane_rate,
            lane_rate / scalar_rate,
            if same { "" } else { "; the results differ" }
        );
    }
    Ok(())
}

/// `skysail bench --calm`: the scenario's mission in calm air (nominal
/// aerostat, f64, CPU) against its energy floor (`model::ideal`).
fn bench_calm(path: &Path, json: bool) -> Result<()> {
    let run = scenario::load(path, &Overrides::default())?;
    let t0 = Instant::now();
    let (flown, floor) = crate::model::ideal::calm_check(&run.plan);
    let wall = t0.elapsed().as_secs_f64();
    let ratio = flown.energy_j / floor.total_j();
    if json {
        say!(
            "{}",
            serde_json::json!({
                "scenario": run.name,
                "outcome": flown.outcome.name(),
                "energy_j": flown.energy_j,
                "ideal_j": floor.total_j(),
                "ideal_drag_j": floor.drag_j,
                "ideal_kinetic_j": floor.kinetic_j,
                "ratio": ratio,
                "target_ratio": CALM_TARGET_RATIO,
                "rms_cross_track_m": flown.rms_cross_track_m,
                "max_cross_track_m": flown.max_cross_track_m,
                "flight_time_s": flown.flight_time_s,
                "wall_s": wall,
            })
        );
    } else {
        say!(
            "{} in calm air (nominal aerostat, f64): {}, {:.0} s, RMS cross-track {:.2} m, max {:.2} m",
            run.name,
            flown.outcome.name(),
            flown.flight_time_s,
            flown.rms_cross_track_m,
            flown.max_cross_track_m
        );
        say!(
            "  electrical energy {:.2} kJ; ideal {:.2} kJ (drag along the legs {:.2} kJ, speed-ups of the planned turns {:.2} kJ)",
            flown.energy_j * 1e-3,
            floor.total_j() * 1e-3,
            floor.drag_j * 1e-3,
            floor.kinetic_j * 1e-3
        );
        say!(
            "  ratio {:.2} (target at most {:.1})",
            ratio,
            CALM_TARGET_RATIO
        );
    }
    Ok(())
}

/// The calm-air energy ratio the controller is held to (docs/controller.md).
pub const CALM_TARGET_RATIO: f64 = 1.5;

/// `skysail bench`.
pub fn bench(args: &BenchArgs) -> Result<()> {
    let BenchArgs {
        ref scenario,
        backend,
        trajectories,
        threads,
        json,
        filtered_table,
        calm,
        kernel,
        ref compare,
        rounds,
    } = *args;
    let t_build = Instant::now();
    let default = Path::new("scenarios/crop-survey.toml");
    let path = scenario.as_deref().unwrap_or(default);
    if calm {
        return bench_calm(path, json);
    }
    if kernel {
        return bench_kernel(path, json);
    }
    if !compare.is_empty() {
        return bench_compare(path, trajectories, threads, compare, rounds, json);
    }
    let run = scenario::load(
        path,
        &Overrides {
            trajectories,
            traces: Some(0),
            ..Default::default()
        },
    )?;
    let table_build_s = t_build.elapsed().as_secs_f64();
    let engine = choose_engine(backend, threads, Precision::F32, filtered_table, json)?;
    let t0 = Instant::now();
    let out = engine.run(&run.plan, 0, &|_| {})?;
    let wall = t0.elapsed().as_secs_f64();
    let t_stats = Instant::now();
    let summary = Summary::new(&run, &out, wall);
    let stats_s = t_stats.elapsed().as_secs_f64();
    let t = &out.timings;
    let report = serde_json::json!({
        "scenario": run.name,
        "backend": out.backend,
        "adapter": out.adapter,
        "trajectories": run.plan.trajectories,
        "steps_per_trajectory": run.plan.steps(),
        "integrated_steps": summary.integrated_steps,
        "wall_s": wall,
        "traj_steps_per_s": summary.throughput_traj_steps_per_s,
        "table_build_s": table_build_s,
        "setup_upload_s": t.setup_s,
        "trajectory_upload_s": t.upload_s,
        "dispatch_s": t.dispatch_s,
        "readback_s": t.readback_s,
        "statistics_s": stats_s,
        "filtered_table": filtered_table,
        "dispatches": t.dispatches,
        "longest_dispatch_s": t.longest_dispatch_s,
        "outcomes": summary.stats.outcomes,
    });
    if json {
        say!("{report}");
    } else {
        say!(
            "{} on {} ({}): {} trajectories x up to {} steps",
            run.name,
            out.backend,
            out.adapter,
            run.plan.trajectories,
            run.plan.steps()
        );
        say!(
            "  {:.3e} trajectory-steps/s ({} steps integrated in {:.3} s)",
            summary.throughput_traj_steps_per_s,
            summary.integrated_steps,
            wall
        );
        say!(
            "  table build {:.3} s, setup and upload {:.3} s, per-trajectory upload {:.3} s, flying {:.3} s, readback {:.3} s, statistics {:.3} s",
            table_build_s, t.setup_s, t.upload_s, t.dispatch_s, t.readback_s, stats_s
        );
        if t.dispatches > 0 {
            say!(
                "  {} dispatches, longest {:.3} s",
                t.dispatches,
                t.longest_dispatch_s
            );
        }
    }
    Ok(())
}

/// Options of `skysail sweep`.
#[derive(Clone, Debug)]
pub struct SweepArgs {
    pub study: PathBuf,
    pub trajectories: Option<u32>,
    pub backend: Backend,
    pub threads: Option<usize>,
    pub out: Option<PathBuf>,
    pub quiet: bool,
    /// Memory one case may need, GiB (default: half the machine's).
    pub max_memory_gib: Option<f64>,
    /// Gates from the command line, for every case or `case:NAME:`.
    pub require: Vec<String>,
    /// File to append the study's summary.md to.
    pub summary_to: Option<PathBuf>,
    /// Fly only this case (name or index), or a shard `I/N` of it.
    pub case: Option<String>,
    pub shard: Option<String>,
}

/// Folder of the shards of a study case.
fn case_shards_dir(out: &Path, case: &crate::study::Case) -> PathBuf {
    out.join("cases").join(format!("{}.shards", case.name))
}

/// Flies one case of a study (or one shard of it) into its folder: one
/// job-array task. A whole case leaves its manifest, so that a later sweep
/// reuses it.
fn sweep_one(
    study: &crate::study::Study,
    out: &Path,
    engine: &dyn Engine,
    how: &Execution,
    which: &str,
    shard: Option<&str>,
) -> Result<()> {
    let index = which
        .parse::<usize>()
        .ok()
        .filter(|i| *i < study.cases.len());
    let case = index
        .map(|i| &study.cases[i])
        .or_else(|| study.cases.iter().find(|c| c.name == which))
        .ok_or_else(|| Error::Flag {
            flag: "--case".into(),
            value: which.to_string(),
            valid: format!(
                "a case name or an index 0 to {}; the cases: {}",
                study.cases.len() - 1,
                study
                    .cases
                    .iter()
                    .map(|c| c.name.as_str())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        })?;
    let run = Run {
        gates: study.gates_of(case),
        ..case.run.clone()
    };
    let summary = match shard {
        Some(text) => {
            let (i, n) = parse_shard(text)?;
            let run = run.sharded(i, n)?;
            let dir = case_shards_dir(out, case).join(format!("{i}-of-{n}"));
            execute(engine, &run, &dir, how, &|_, _| Ok(()))?
        }
        None => {
            let dir = out.join("cases").join(&case.name);
            execute(engine, &run, &dir, how, &|d, s| {
                let ran = format!("{} {}", s.backend, s.precision);
                crate::study::Manifest::write(d, &crate::study::case_key(case, &ran), &ran)
            })?
        }
    };
    if !how.quiet {
        say!(
            "{}{}: success {:.1} % ({} of {}) in {:.1} s",
            case.name,
            summary.shard.map_or(String::new(), |s| format!(
                " shard {}/{}",
                s.index, s.shards
            )),
            100.0 * summary.stats.success.p,
            summary.stats.outcomes.completed,
            summary.trajectories,
            summary.wall_s
        );
    }
    Ok(())
}

/// Merges the shards of `case` into its folder when every shard is there
/// and was flown from this case's settings; `Ok(false)` when there are none
/// (or not all yet).
fn merge_case_shards(
    case: &crate::study::Case,
    run: &Run,
    out: &Path,
    dir: &Path,
    how: &Execution,
) -> Result<bool> {
    let shards = case_shards_dir(out, case);
    let Ok(entries) = std::fs::read_dir(&shards) else {
        return Ok(false);
    };
    let mut dirs: Vec<PathBuf> = entries
        .flatten()
        .map(|e| e.path())
        .filter(|p| p.join("summary.json").exists())
        .collect();
    dirs.sort();
    if dirs.is_empty() {
        return Ok(false);
    }
    let (joined, output, wall, _) = match join_shards(&dirs, &[]) {
        Ok(j) => j,
        // Incomplete or mixed: the case is flown whole instead.
        Err(_) => return Ok(false),
    };
    let want = scenario::effective_toml(
        &run.toml,
        run.plan.seed,
        run.plan.trajectories,
        &run.base_dir,
    );
    if joined.toml != want {
        return Ok(false);
    }
    let how = Execution {
        precision: output.precision,
        ..*how
    };
    let staged = report::Staged::begin(dir)?;
    complete_run(run, staged.dir(), &output, wall, &how)?;
    let ran = format!("{} {}", output.backend, output.precision.name());
    crate::study::Manifest::write(staged.dir(), &crate::study::case_key(case, &ran), &ran)?;
    staged.commit()?;
    Ok(true)
}

/// `skysail sweep`: every case into its own folder (finished cases with the
/// same settings are reused), then the comparison.
pub fn sweep(args: &SweepArgs) -> Result<()> {
    let study = crate::study::load(&args.study, args.trajectories, &args.require)?;
    let out = args
        .out
        .clone()
        .unwrap_or_else(|| Path::new("reports").join("studies").join(&study.name));
    let engine = choose_engine(
        args.backend,
        args.threads,
        Precision::F32,
        false,
        args.quiet,
    )?;
    let how = Execution {
        backend: args.backend,
        threads: args.threads,
        precision: Precision::F32,
        quiet: args.quiet,
        no_report: false,
        max_memory_gib: args.max_memory_gib,
    };
    // The study's folder stays in place while its cases are flown into
    // it: it must be skysail's (or new, or empty) before any case is.
    report::files::claim(&out)?;
    if let Some(which) = &args.case {
        return sweep_one(
            &study,
            &out,
            engine.as_ref(),
            &how,
            which,
            args.shard.as_deref(),
        );
    }
    // Held for the whole study: a second sweep into the same folder fails at once.
    let staged = report::Staged::begin(&out)?;
    let engine_key = format!("{} {}", engine.backend(), Precision::F32.name());
    let mut reused = Vec::with_capacity(study.cases.len());
    for (i, case) in study.cases.iter().enumerate() {
        let dir = out.join("cases").join(&case.name);
        let key = crate::study::case_key(case, &engine_key);
        match crate::study::finished(&dir, &key) {
            Ok(()) => {
                if !args.quiet {
                    say!(
                        "[{}/{}] {}: finished earlier, files verified, reused",
                        i + 1,
                        study.cases.len(),
                        case.name
                    );
                }
                reused.push(true);
                continue;
            }
            Err(why) if dir.join("manifest.json").exists() && !args.quiet => {
                say!(
                    "[{}/{}] {}: {why}; recomputing",
                    i + 1,
                    study.cases.len(),
                    case.name
                );
            }
            Err(_) => {}
        }
        // Keyed by the engine that actually flew the case: one that fell
        // back to the CPU under `auto` is recorded as CPU.
        let run = Run {
            gates: study.gates_of(case),
            ..case.run.clone()
        };
        if merge_case_shards(case, &run, &out, &dir, &how)? {
            if !args.quiet {
                say!(
                    "[{}/{}] {}: merged from its shards",
                    i + 1,
                    study.cases.len(),
                    case.name
                );
            }
            reused.push(false);
            continue;
        }
        let summary = execute(engine.as_ref(), &run, &dir, &how, &|d, s| {
            let ran = format!("{} {}", s.backend, s.precision);
            crate::study::Manifest::write(d, &crate::study::case_key(case, &ran), &ran)
        })?;
        reused.push(false);
        if !args.quiet {
            let m = &summary.stats.metrics;
            say!(
                "[{}/{}] {}: success {:.1} % ({} of {}), completed missions: energy median {:.1} kJ, RMS cross-track median {:.2} m ({:.1} s)",
                i + 1,
                study.cases.len(),
                case.name,
                100.0 * summary.stats.success.p,
                summary.stats.outcomes.completed,
                summary.trajectories,
                m.get("energy_j").p50 / 1e3,
                m.get("rms_cross_track_m").p50,
                summary.wall_s
            );
        }
    }
    // The comparison is rendered completely beside the study folder, which
    // it then replaces in one swap, the finished cases carried over.
    let compared = crate::study::compare(&study, &out, staged.dir(), &reused)?;
    staged.commit_keeping("cases")?;
    if !args.quiet {
        say!("wrote {}", out.join("index.html").display());
    }
    if let Some(file) = &args.summary_to {
        let prefix = format!("{}/", out.display());
        append_text(file, &report::markdown::study_md(&compared, &prefix))?;
    }
    judge(
        compared
            .cases
            .iter()
            .flat_map(|c| c.gates.iter().map(|v| (c.name.as_str(), v))),
        &out.display().to_string(),
    )
}

/// `skysail report DIR`: re-renders figures and page from a finished run.
pub fn report_dir(dir: &Path) -> Result<()> {
    // Re-rendered as a transaction too: a copy is rendered and replaces the
    // folder only when every figure and the page succeeded. Staged first,
    // so that a run killed mid-swap is restored before the folder is read.
    let staged = report::Staged::begin(dir)?;
    if !dir.is_dir() {
        return Err(Error::io(dir, std::io::Error::from(std::io::ErrorKind::NotFound)).into());
    }
    report::data::RunData::load(dir)
        .with_context(|| format!("re-rendering the report in {}", dir.display()))?;
    report::files::copy_tree(dir, staged.dir())?;
    report::render(staged.dir())
        .with_context(|| format!("re-rendering the report in {}", dir.display()))?;
    staged.commit()?;
    say!("wrote {}", dir.join("index.html").display());
    Ok(())
}

/// `skysail table plot`.
pub fn table_plot(scenario: Option<&Path>, out: &Path) -> Result<()> {
    let run = run_or_default(scenario)?;
    // An imported table is drawn with the file's own points over it.
    let points = match &run.plan.table.source {
        aero::Source::Imported { path, .. } => {
            Some(aero::csv::read(Path::new(path))?.wind_points(&run.plan.design))
        }
        aero::Source::Builtin => None,
    };
    let svg =
        report::figures::table(&run.plan.table, points.as_deref()).map_err(|e| Error::Report {
            message: format!("rendering {} failed: {e}", out.display()),
        })?;
    report::files::check_owned_file(out, TABLE_PLOT_SIGNATURE)?;
    let svg = [TABLE_PLOT_SIGNATURE, svg.as_bytes()].concat();
    report::write_atomic(out, &svg)?;
    say!("wrote {}", out.display());
    Ok(())
}

/// The first bytes of a `skysail table plot` figure (an XML comment before
/// the SVG element), by which a later plot knows it may replace the file.
const TABLE_PLOT_SIGNATURE: &[u8] = b"<!-- skysail table plot -->\n";

/// `skysail table show`.
pub fn table_show(scenario: Option<&Path>) -> Result<()> {
    let run = run_or_default(scenario)?;
    let t = &run.plan.table;
    emit(&describe_table(t))?;
    let iv = t.speed.index_of(5.0).unwrap_or(t.speed.n / 2);
    let v = t.speed.value(iv);
    let lookup = t.lookup_at_density(t.rho_ref_kg_m3);
    for gamma_deg in [0.0, t.gamma.end().to_degrees()] {
        say!("\nat speed {v} m/s, sail angle {gamma_deg:.1} deg:");
        say!(
            "{:>10} {:>10} {:>10} {:>10} {:>5}",
            "beta_deg",
            "P1_N",
            "P2_N",
            "M_P_Nm",
            "mask"
        );
        for b in (-180..=180).step_by(30) {
            let r = lookup.table_lookup((b as f64).to_radians(), gamma_deg.to_radians(), v);
            say!(
                "{b:>10} {:>10.3} {:>10.3} {:>10.3} {:>5.2}",
                r[0],
                r[1],
                r[2],
                r[3]
            );
        }
    }
    Ok(())
}

/// `skysail table export`: the design's table in any declared form.
pub fn table_export(a: &crate::cli::ExportArgs) -> Result<()> {
    use crate::model::aero::campaign::{ForceAxes, Form, Values};
    let flag = |flag: &str, value: String, valid: &str| Error::Flag {
        flag: flag.into(),
        value,
        valid: valid.into(),
    };
    let axes = match a.force_axes.as_str() {
        "wind" => ForceAxes::Wind,
        "body" => ForceAxes::Body,
        other => return Err(flag("--force-axes", other.into(), "must be wind or body").into()),
    };
    let positive = |name: &str, v: Option<f64>| -> Result<Option<f64>> {
        match v {
            Some(x) if !(x.is_finite() && x > 0.0) => {
                Err(flag(name, x.to_string(), "must be a positive number").into())
            }
            other => Ok(other),
        }
    };
    let area = positive("--reference-area-m2", a.reference_area_m2)?;
    let length = positive("--reference-length-m", a.reference_length_m)?;
    let values = match (a.values.as_str(), area, length) {
        ("dimensional", None, None) => Values::Dimensional,
        ("dimensional", _, _) => {
            return Err(flag(
                "--values",
                "dimensional".into(),
                "a reference area or length is given: use --values coefficients, or drop them",
            )
            .into())
        }
        ("coefficients", Some(area_m2), Some(length_m)) => {
            Values::Coefficients { area_m2, length_m }
        }
        ("coefficients", _, _) => {
            return Err(flag(
                "--values",
                "coefficients".into(),
                "coefficients need --reference-area-m2 and --reference-length-m",
            )
            .into())
        }
        (other, _, _) => {
            return Err(flag(
                "--values",
                other.into(),
                "must be dimensional or coefficients",
            )
            .into())
        }
    };
    if let Some(d) = a.moment_reference_from_nose_m.filter(|d| !d.is_finite()) {
        return Err(flag(
            "--moment-reference-from-nose-m",
            d.to_string(),
            "must be a finite distance, m",
        )
        .into());
    }
    let form = Form {
        axes,
        values,
        moment_reference_from_nose_m: a.moment_reference_from_nose_m,
    };
    let run = run_or_default(a.scenario.as_deref())?;
    let t = &run.plan.table;
    let lists = [
        ("--beta-deg", &a.beta_deg, -180.0, 180.0),
        ("--gamma-deg", &a.gamma_deg, -180.0, 180.0),
        ("--speed-mps", &a.speed_mps, f64::MIN_POSITIVE, 1e3),
    ];
    for (name, list, lo, hi) in lists {
        for w in list.windows(2) {
            if w[1] <= w[0] {
                return Err(flag(
                    name,
                    format!("{} after {}", w[1], w[0]),
                    "breakpoints must increase strictly",
                )
                .into());
            }
        }
        if let Some(x) = list
            .iter()
            .find(|x| !(x.is_finite() && **x >= lo && **x <= hi))
        {
            return Err(flag(name, x.to_string(), &format!("must be within [{lo}, {hi}]")).into());
        }
    }
    let at =
        (!a.beta_deg.is_empty() || !a.gamma_deg.is_empty() || !a.speed_mps.is_empty()).then(|| {
            let or = |v: &Vec<f64>, axis: &aero::Axis, deg: bool| -> Vec<f64> {
                if v.is_empty() {
                    axis.values()
                        .map(|x| if deg { x.to_degrees() } else { x })
                        .collect()
                } else {
                    v.clone()
                }
            };
            [
                or(&a.beta_deg, &t.beta, true),
                or(&a.gamma_deg, &t.gamma, true),
                or(&a.speed_mps, &t.speed, false),
            ]
        });
    let text = aero::csv::to_string(t, &form, run.plan.design.hull.cg_from_nose_m, at.as_ref());
    report::files::check_owned_file(&a.out, aero::csv::SIGNATURE.as_bytes())?;
    report::write_atomic(&a.out, text.as_bytes())?;
    say!(
        "wrote {} ({} rows, {})",
        a.out.display(),
        text.lines().filter(|l| !l.starts_with('#')).count() - 1,
        aero::csv::describe(&form)
    );
    Ok(())
}

/// `skysail table check`: a file validated, resampled and its resampling
/// error measured, for a scenario's design.
pub fn table_check(a: &crate::cli::CheckArgs) -> Result<()> {
    let run = run_or_default(a.scenario.as_deref())?;
    let mut steps = aero::campaign::ResampleSteps::default();
    for (name, v, slot) in [
        ("--beta-step-deg", a.beta_step_deg, &mut steps.beta_deg),
        ("--gamma-step-deg", a.gamma_step_deg, &mut steps.gamma_deg),
        ("--speed-step-mps", a.speed_step_mps, &mut steps.speed_mps),
    ] {
        if let Some(x) = v {
            if !(x.is_finite() && x > 0.0) {
                return Err(Error::Flag {
                    flag: name.into(),
                    value: x.to_string(),
                    valid: "must be a positive step".into(),
                }
                .into());
            }
            *slot = Some(x);
        }
    }
    // The scenario's policy and steps where it reads a campaign, so that
    // `table check` accepts exactly the tables `run` accepts.
    let spec = match &run.file {
        Some(f) => {
            let name = f.display().to_string();
            let parsed = scenario::parse(&run.toml, &name)?;
            let check = scenario::build::Check { file: &name };
            Some(scenario::build::table_spec(
                &check,
                &parsed.aero,
                &run.base_dir,
            )?)
        }
        None => None,
    };
    let policy = match &spec {
        Some(aero::TableSpec::Csv {
            policy, steps: s, ..
        }) => {
            for (slot, given) in [
                (&mut steps.beta_deg, s.beta_deg),
                (&mut steps.gamma_deg, s.gamma_deg),
                (&mut steps.speed_mps, s.speed_mps),
            ] {
                if slot.is_none() {
                    *slot = given;
                }
            }
            *policy
        }
        _ => aero::OutOfRange::Fill,
    };
    let campaign = aero::csv::read(&a.file)?;
    let (t, r) = campaign.to_table(&run.plan.design, policy, &steps)?;
    // The table the engine would fly: grown to the full circle by the policy.
    aero::extend(
        &run.plan.design,
        t.clone(),
        policy,
        &a.file.display().to_string(),
    )?;
    say!("{}: valid table", a.file.display());
    say!("form: {}", aero::csv::describe(&campaign.form));
    emit(&describe_resampling(&r))?;
    emit(&describe_table(&t))?;
    Ok(())
}

/// What resampling did and its error at the file's rows.
pub fn describe_resampling(r: &aero::campaign::Resampling) -> String {
    let mut s = String::new();
    for (k, (name, unit)) in [("beta_a", "deg"), ("gamma_s", "deg"), ("speed", "m/s")]
        .iter()
        .enumerate()
    {
        let b = &r.breakpoints[k];
        s += &format!(
            "{name:>8}: {} breakpoints {} .. {} {unit}, resampled every {} {unit}{}\n",
            b.len(),
            aero::campaign::fmt(b[0]),
            aero::campaign::fmt(b[b.len() - 1]),
            aero::campaign::fmt(r.steps[k]),
            if r.exact[k] {
                " (every breakpoint on the grid)"
            } else {
                " (breakpoints between grid points: not exact there)"
            }
        );
    }
    s += &format!(
        "missing combinations: {} interpolated inside the campaign, {} outside it (out-of-range policy); marked\n",
        r.interpolated, r.outside
    );
    s += &format!(
        "resampling error at the file's {} rows (engine lookup - file): P1 max {:.3e} N, RMS {:.3e} N; P2 max {:.3e} N, RMS {:.3e} N; M_P max {:.3e} N m, RMS {:.3e} N m\n",
        r.rows, r.max_abs[0], r.rms[0], r.max_abs[1], r.rms[1], r.max_abs[2], r.rms[2]
    );
    s
}

/// `skysail wind`: the sampled wind histories, exactly as the engines see them.
pub fn wind(
    scenario: &Path,
    trajectories: u32,
    out: &Path,
    stride: u32,
    seed: Option<u64>,
) -> Result<()> {
    if trajectories == 0 || stride == 0 {
        let (flag, v) = if trajectories == 0 {
            ("--trajectories", trajectories)
        } else {
            ("--stride", stride)
        };
        return Err(Error::Flag {
            flag: flag.into(),
            value: v.to_string(),
            valid: "must be at least 1".into(),
        }
        .into());
    }
    let run = scenario::load(
        scenario,
        &Overrides {
            trajectories: Some(trajectories),
            seed,
            ..Default::default()
        },
    )?;
    let plan = &run.plan;
    let key = plan.key();
    let dt = plan.mission.step_s;
    let record = plan
        .climate
        .measured
        .as_ref()
        .map_or_else(Vec::new, |m| record_points::<f64>(m));
    let rows = trajectories as f64 * (plan.steps() / stride + 1) as f64;
    let estimate = rows * WIND_ROW_BYTES;
    if estimate > GIB {
        eprintln!(
            "writing about {:.1} GiB to {} ({rows:.3e} rows); --stride or fewer --trajectories make it smaller",
            estimate / GIB,
            out.display()
        );
    }
    report::files::check_owned_file(out, WIND_SAMPLE_HEADER)?;
    // Streamed row by row: memory stays bounded whatever the count.
    report::files::write_atomic_with(out, |w| {
        w.write_all(WIND_SAMPLE_HEADER)?;
        for id in 0..trajectories {
            let p = WindParams::<f64>::new(&trajectory_wind(plan, id), dt);
            let mut s = wind_init(&p, key, id);
            let mut j = p.record_start;
            for k in 0..=plan.steps() {
                if k > 0 {
                    s = wind_step(&p, &s, key, id, k);
                }
                let mean = mean_wind(&p, &record, &mut j, k);
                if k % stride == 0 {
                    let v = wind_vector(&p, &s, mean);
                    writeln!(
                        w,
                        "{:.3},{id},{},{},{},{}",
                        k as f64 * dt,
                        v.x,
                        v.y,
                        v.norm(),
                        from_deg(v)
                    )?;
                }
            }
        }
        Ok(())
    })?;
    say!(
        "wrote {} ({trajectories} {}, {} s each)",
        out.display(),
        if trajectories == 1 {
            "trajectory"
        } else {
            "trajectories"
        },
        plan.mission.duration_s
    );
    Ok(())
}

/// The header of `skysail wind sample`'s file, also its signature.
const WIND_SAMPLE_HEADER: &[u8] =
    b"t_s,trajectory,wind_east_mps,wind_north_mps,speed_mps,from_deg\n";

/// Bytes of one row of `skysail wind sample` (about: the times, id and four
/// numbers printed in full), for the size said before a large file.
const WIND_ROW_BYTES: f64 = 90.0;

/// `skysail wind fit`: a record's wind-atlas statistics and the equivalent
/// parametric climate.
pub fn wind_fit(a: &crate::cli::FitArgs) -> Result<()> {
    use crate::model::wind::measured::{
        Shear, Window, DEFAULT_ROUGHNESS_M, MAX_HEIGHT_M, ROUGHNESS_RANGE_M, SHEAR_EXPONENT_RANGE,
    };
    use crate::model::wind::record::{self, Format, ReadOptions};
    let flag = |flag: &str, value: String, valid: &str| Error::Flag {
        flag: flag.into(),
        value,
        valid: valid.into(),
    };
    let format = match a.format.as_deref() {
        None => None,
        Some("csv") => Some(Format::Csv),
        Some("epw") => Some(Format::Epw),
        Some(other) => return Err(flag("--format", other.into(), "must be csv or epw").into()),
    };
    let inside = |v: f64, r: (f64, f64)| v.is_finite() && (r.0..=r.1).contains(&v);
    let shear = match (a.roughness, a.shear_exponent) {
        (Some(z0), _) if !inside(z0, ROUGHNESS_RANGE_M) => {
            let valid = format!(
                "must be in [{}, {}] m",
                ROUGHNESS_RANGE_M.0, ROUGHNESS_RANGE_M.1
            );
            return Err(flag("--roughness", z0.to_string(), &valid).into());
        }
        (Some(z0), _) => Shear::Log { roughness_m: z0 },
        (None, Some(e)) if !inside(e, SHEAR_EXPONENT_RANGE) => {
            let valid = format!(
                "must be in [{}, {}]",
                SHEAR_EXPONENT_RANGE.0, SHEAR_EXPONENT_RANGE.1
            );
            return Err(flag("--shear-exponent", e.to_string(), &valid).into());
        }
        (None, Some(e)) => Shear::Power { exponent: e },
        (None, None) => Shear::Log {
            roughness_m: DEFAULT_ROUGHNESS_M,
        },
    };
    let lo = shear.min_height_m();
    for (name, v) in [("--height", a.height), ("--altitude", a.altitude)] {
        if !inside(v, (lo, MAX_HEIGHT_M)) {
            let valid = format!("must be in [{lo}, {MAX_HEIGHT_M}] m");
            return Err(flag(name, v.to_string(), &valid).into());
        }
    }
    if !(a.calm_below.is_finite() && (0.0..=5.0).contains(&a.calm_below)) {
        return Err(flag(
            "--calm-below",
            a.calm_below.to_string(),
            "must be in [0, 5] m/s",
        )
        .into());
    }
    let bare_key = |k: &str| {
        !k.is_empty()
            && k.chars()
                .all(|c| c.is_ascii_alphanumeric() || c == '_' || c == '-')
    };
    if !a.under.split('.').all(bare_key) {
        return Err(flag(
            "--under",
            a.under.clone(),
            "must be a dotted TOML table name such as wind or axis.options.fitted",
        )
        .into());
    }
    let window = Window::parse(a.months.as_deref(), a.hours.as_deref()).map_err(|(f, why)| {
        let v = if f == "months" { &a.months } else { &a.hours };
        flag(&format!("--{f}"), v.clone().unwrap_or_default(), &why)
    })?;
    let rec = record::read(
        &a.file,
        &a.file.display().to_string(),
        format,
        &ReadOptions {
            bridge_gap_s: None,
            record_start: a.record_start.clone(),
        },
    )?;
    if !window.is_all() && !rec.calendar {
        return Err(flag(
            if a.months.is_some() { "--months" } else { "--hours" },
            a.months.clone().or(a.hours.clone()).unwrap_or_default(),
            &format!(
                "{} gives times in seconds without a calendar; give --record-start to select months or hours",
                a.file.display()
            ),
        )
        .into());
    }
    let fit =
        crate::model::wind::fit::fit(&rec, &window, a.calm_below, a.height, a.altitude, shear)
            .map_err(|m| Error::record(a.file.display().to_string(), m))?;
    let block = fit.toml(&a.under);
    if a.json {
        println!(
            "{}",
            serde_json::to_string_pretty(&fit).expect("fit serialises")
        );
    } else {
        println!("{}\n{block}", fit.text());
    }
    if let Some(out) = &a.out {
        report::files::check_owned_file(out, crate::model::wind::fit::SIGNATURE.as_bytes())?;
        report::write_atomic(out, block.as_bytes())?;
        eprintln!("wrote {}", out.display());
    }
    Ok(())
}

/// The shards in `dirs`, checked to belong to one run and to cover it
/// exactly once, joined: the run (from the shards' scenario, with
/// `require` added to its gates), its flown output and the shards' summed
/// flying time.
pub fn join_shards(
    dirs: &[PathBuf],
    require: &[String],
) -> Result<(Run, crate::engine::RunOutput, f64, u32)> {
    use crate::report::data::{read_trace, RunData};
    let malformed = |dir: &Path, message: String| Error::Malformed {
        file: dir.display().to_string(),
        message,
    };
    let mut parts: Vec<(PathBuf, RunData, scenario::Shard)> = Vec::new();
    for dir in dirs {
        // A folder without a manifest that is a whole run: say so.
        if !dir.join("manifest.json").exists() {
            if let Ok(d) = RunData::load(dir) {
                if d.summary.shard.is_none() {
                    return Err(malformed(
                        dir,
                        "is not a shard: its summary.json has no `shard` (merge joins the folders of `skysail run --shard I/N`)".into(),
                    )
                    .into());
                }
            }
        }
        // Every file as the shard wrote it, before anything of it is read.
        let manifest = crate::study::verified(
            dir,
            &["summary.json", "trajectories.csv", "scenario.toml"],
        )
        .map_err(|why| {
            malformed(
                dir,
                format!(
                    "cannot be merged: {why} (a shard's manifest.json lists the size and SHA-256 of every file it wrote; fly the shard again)"
                ),
            )
        })?;
        let data = RunData::load(dir)?;
        let shard = data.summary.shard.ok_or_else(|| {
            malformed(
                dir,
                "is not a shard: its summary.json has no `shard` (merge joins the folders of `skysail run --shard I/N`)".into(),
            )
        })?;
        if manifest.key != shard_key(&shard) {
            return Err(malformed(
                dir,
                "cannot be merged: its manifest.json belongs to another shard than its summary.json says".into(),
            )
            .into());
        }
        if let Some((first, d0, s0)) = parts.first() {
            let (a, b) = (&d0.summary, &data.summary);
            for (field, x, y) in [
                ("scenario", a.scenario.clone(), b.scenario.clone()),
                ("seed", a.seed.to_string(), b.seed.to_string()),
                (
                    "skysail_version",
                    a.skysail_version.clone(),
                    b.skysail_version.clone(),
                ),
                ("backend", a.backend.clone(), b.backend.clone()),
                ("precision", a.precision.clone(), b.precision.clone()),
                (
                    "shard.shards",
                    s0.shards.to_string(),
                    shard.shards.to_string(),
                ),
                ("shard.total", s0.total.to_string(), shard.total.to_string()),
            ] {
                if x != y {
                    return Err(malformed(
                        dir,
                        format!(
                            "belongs to another run: its {field} is {y}, but {} has {x}",
                            first.display()
                        ),
                    )
                    .into());
                }
            }
            if d0.scenario_toml != data.scenario_toml {
                return Err(malformed(
                    dir,
                    format!(
                        "belongs to another run: its scenario.toml differs from that of {}",
                        first.display()
                    ),
                )
                .into());
            }
        }
        if let Some((other, _, _)) = parts.iter().find(|p| p.2.index == shard.index) {
            return Err(malformed(
                dir,
                format!(
                    "repeats shard {}/{} of {}; give each shard once",
                    shard.index,
                    shard.shards,
                    other.display()
                ),
            )
            .into());
        }
        let want = shard.first_id..shard.first_id + shard.count;
        let ids: Vec<u32> = data.results.iter().map(|r| r.id).collect();
        if ids.len() != shard.count as usize || !ids.iter().copied().eq(want.clone()) {
            return Err(malformed(
                &dir.join("trajectories.csv"),
                format!(
                    "shard {}/{} should hold trajectories {} to {}, one row each in order",
                    shard.index,
                    shard.shards,
                    want.start,
                    want.end.saturating_sub(1)
                ),
            )
            .into());
        }
        parts.push((dir.clone(), data, shard));
    }
    let n = parts[0].2.shards;
    let missing: Vec<String> = (0..n)
        .filter(|i| !parts.iter().any(|p| p.2.index == *i))
        .map(|i| format!("{i}/{n}"))
        .collect();
    if !missing.is_empty() {
        return Err(Error::Flag {
            flag: "SHARD_DIR".into(),
            value: format!("{} folders", parts.len()),
            valid: format!(
                "the run has {n} shards; missing: {} (run them with `skysail run ... --shard I/{n}`)",
                missing.join(", ")
            ),
        }
        .into());
    }
    parts.sort_by_key(|p| p.2.index);
    let (dir0, d0, _) = &parts[0];
    let run = scenario::from_str(
        &d0.scenario_toml,
        &dir0.join("scenario.toml").display().to_string(),
        dir0,
        &Overrides {
            require: require.to_vec(),
            ..Default::default()
        },
    )?;
    let total = parts[0].2.total;
    if run.plan.trajectories != total {
        return Err(malformed(
            &dir0.join("scenario.toml"),
            format!(
                "has {} trajectories, but the shards cover {total}",
                run.plan.trajectories
            ),
        )
        .into());
    }
    let mut results = Vec::with_capacity(total as usize);
    let mut traces = Vec::new();
    for (dir, data, shard) in &parts {
        results.extend(data.results.iter().cloned());
        for id in shard.first_id..(shard.first_id + shard.count).min(run.traces) {
            let p = dir.join("traces").join(format!("trace-{id}.csv"));
            traces.push((id, read_trace(&p)?));
        }
    }
    let precision = if d0.summary.precision == "f64" {
        Precision::F64
    } else {
        Precision::F32
    };
    let output = crate::engine::RunOutput {
        results,
        traces,
        backend: d0.summary.backend.clone(),
        adapter: d0.summary.adapter.clone(),
        precision,
        timings: Default::default(),
    };
    let wall: f64 = parts.iter().map(|p| p.1.summary.wall_s).sum();
    Ok((run, output, wall, n))
}

/// `skysail merge`: the shards of a run joined into the whole run, checked
/// to belong together and to cover it exactly once.
pub fn merge(
    out: &Path,
    dirs: &[PathBuf],
    no_report: bool,
    quiet: bool,
    require: &[String],
) -> Result<()> {
    // The output may be none of the inputs, nor hold one: replacing it
    // would remove a shard.
    let target = report::files::resolved(out)?;
    for d in dirs {
        let input = report::files::resolved(d)?;
        if input.starts_with(&target) {
            return Err(Error::Flag {
                flag: "OUT (the merged run's folder, the first argument)".into(),
                value: out.display().to_string(),
                valid: format!(
                    "is {} the shard {}; merge into a folder that is no shard and holds none",
                    if input == target {
                        "the same folder as"
                    } else {
                        "a folder holding"
                    },
                    d.display()
                ),
            }
            .into());
        }
    }
    let (run, output, wall, n) = join_shards(dirs, require)?;
    let how = Execution {
        backend: Backend::Cpu,
        threads: None,
        precision: output.precision,
        quiet,
        no_report,
        max_memory_gib: None,
    };
    let staged = report::Staged::begin(out)?;
    let summary = complete_run(&run, staged.dir(), &output, wall, &how)?;
    staged.commit()?;
    if !quiet {
        say!(
            "merged {n} shards of {} trajectories",
            run.plan.trajectories
        );
        print_summary(&summary, out)?;
    }
    judge(
        summary.gates.iter().map(|v| ("", v)),
        &out.display().to_string(),
    )
}
