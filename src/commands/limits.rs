//! What a run may use before it flies: its memory estimated against the
//! smallest of the machine's memory, the address-space limit and the
//! cgroup's, and its full traces against a fixed ceiling.

use super::*;

pub(super) const GIB: f64 = (1u64 << 30) as f64;

/// The `KEY:  N kB` line of a Linux `/proc` file, in bytes, if there.
fn proc_kib_bytes(file: &str, key: &str) -> Option<f64> {
    let text = std::fs::read_to_string(file).ok()?;
    let line = text.lines().find(|l| l.starts_with(key))?;
    let kib: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kib * 1024.0)
}

/// The machine's memory, bytes (Linux `/proc/meminfo`), if known.
fn machine_memory_bytes() -> Option<f64> {
    proc_kib_bytes("/proc/meminfo", "MemTotal:")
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
    let mapped = proc_kib_bytes("/proc/self/status", "VmSize:").unwrap_or(0.0);
    let allowance = (threads as f64 + 1.0) * 72.0 * (1u64 << 20) as f64;
    Some((soft - mapped - allowance).max(0.0))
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

/// A bound on a run's memory: bytes, what sets it, and what the user can
/// do about it beyond flying fewer trajectories.
struct MemoryLimit {
    bytes: f64,
    what: String,
    remedy: &'static str,
}

/// The memory a run may use: the smallest of `--max-memory-gib` (else half
/// the machine's memory), the address space left under RLIMIT_AS and what
/// the cgroup's `memory.max` leaves.
fn memory_limit(limit_gib: Option<f64>, threads: usize) -> Option<MemoryLimit> {
    const RAISE: &str = " or raise --max-memory-gib";
    const SHARD: &str = ", or shard the run (--shard I/N) and merge the shards";
    let mut limits = Vec::new();
    let mut add = |bytes: f64, what: String, remedy| {
        limits.push(MemoryLimit {
            bytes,
            what,
            remedy,
        })
    };
    match limit_gib {
        Some(l) => add(l * GIB, "--max-memory-gib".into(), RAISE),
        None => {
            if let Some(m) = machine_memory_bytes() {
                add(0.5 * m, "half this machine's memory".into(), RAISE);
            }
        }
    }
    if let Some(a) = address_space_left_bytes(threads) {
        add(
            a,
            "the address space the process may still map under its limit (RLIMIT_AS, ulimit -v)"
                .into(),
            SHARD,
        );
    }
    if let Some((c, dir)) = cgroup_memory_left_bytes() {
        add(
            c,
            format!(
                "what the cgroup's memory limit leaves ({})",
                dir.join("memory.max").display()
            ),
            SHARD,
        );
    }
    limits
        .into_iter()
        .min_by(|a, b| a.bytes.total_cmp(&b.bytes))
}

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
pub(super) fn check_memory(
    plan: &crate::model::Plan,
    traces: u32,
    limit_gib: Option<f64>,
    threads: usize,
    count_flag: &str,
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
    let Some(limit) = memory_limit(limit_gib, threads) else {
        return Ok(());
    };
    let need = memory_estimate(plan, traces);
    if need > limit.bytes {
        return Err(Error::Flag {
            flag: count_flag.into(),
            value: plan.trajectories.to_string(),
            valid: format!(
                "the run would need about {:.2} GiB ({} at {:.2} kB each, traces and table), \
                 more than the {:.2} GiB allowed by {}; fly fewer trajectories{}",
                need / GIB,
                crate::input::trajectories(u64::from(plan.trajectories)),
                (need - trace_bytes(traces, plan)) / plan.trajectories.max(1) as f64 / 1e3,
                limit.bytes / GIB,
                limit.what,
                limit.remedy
            ),
        });
    }
    Ok(())
}

/// Refuses, before flying, `need` bytes (what `what` needs, `field` sets)
/// when they exceed what a run may use (`memory_limit`).
pub(super) fn check_memory_bytes(
    need: f64,
    what: &str,
    field: &str,
    value: u64,
    limit_gib: Option<f64>,
    threads: usize,
) -> crate::error::Result<()> {
    let Some(limit) = memory_limit(limit_gib, threads) else {
        return Ok(());
    };
    if need > limit.bytes {
        return Err(Error::Flag {
            flag: field.into(),
            value: value.to_string(),
            valid: format!(
                "{what} would need about {:.2} GiB, more than the {:.2} GiB allowed by {}; give a smaller value{}",
                need / GIB,
                limit.bytes / GIB,
                limit.what,
                limit.remedy
            ),
        });
    }
    Ok(())
}

/// Bytes free for an unprivileged writer on the file system that holds
/// `dir` (or its nearest existing ancestor); `None` where unknown.
fn free_bytes(dir: &Path) -> Option<f64> {
    // For tests: a file system of the given free space.
    if let Some(b) = std::env::var("SKYSAIL_TEST_FREE_BYTES")
        .ok()
        .and_then(|v| v.parse::<f64>().ok())
    {
        return Some(b);
    }
    let mut at = std::path::absolute(dir).ok()?;
    while !at.exists() {
        at = at.parent()?.to_path_buf();
    }
    #[cfg(unix)]
    {
        use std::os::unix::ffi::OsStrExt;
        let c = std::ffi::CString::new(at.as_os_str().as_bytes()).ok()?;
        let mut st: libc::statvfs = unsafe { std::mem::zeroed() };
        // SAFETY: `c` is a NUL-terminated path and `st` a buffer of the
        // type statvfs fills.
        if unsafe { libc::statvfs(c.as_ptr(), &mut st) } != 0 {
            return None;
        }
        Some(st.f_bavail as f64 * st.f_frsize as f64)
    }
    #[cfg(not(unix))]
    {
        None
    }
}

/// Bytes the folder of a run of `plan` with `traces` full traces takes on
/// disk, at most in practice: the trace files, `trajectories.csv` (400 B a
/// trajectory) and the report (4 MB).
pub fn disk_estimate(plan: &crate::model::Plan, traces: u32) -> f64 {
    let rows = traces.min(plan.trajectories) as f64 * (plan.steps() as f64 + 1.0);
    let line = plan.tether.is_some() || plan.vertical.is_some();
    rows * crate::report::csv::trace_row_csv_bytes(line) + plan.trajectories as f64 * 400.0 + 4e6
}

/// Refuses, before flying, a run whose folder would not fit on the file
/// system that is to hold `dir`.
pub(super) fn check_disk(
    dir: &Path,
    plan: &crate::model::Plan,
    traces: u32,
    flag: &str,
) -> crate::error::Result<()> {
    let need = disk_estimate(plan, traces);
    let Some(free) = free_bytes(dir) else {
        return Ok(());
    };
    // The staging folder and the previous run stand side by side.
    if need > free {
        return Err(Error::Flag {
            flag: flag.into(),
            value: traces.to_string(),
            valid: format!(
                "the run would write about {:.3} GiB ({} full traces of {} steps, trajectories.csv and the report) where the file system of {} has {:.3} GiB free; trace fewer trajectories (--trace 0 keeps none), or write elsewhere",
                need / GIB,
                traces.min(plan.trajectories),
                plan.steps(),
                dir.display(),
                free / GIB
            ),
        });
    }
    Ok(())
}

/// Most memory the full-resolution traces of a run may take, bytes.
pub const MAX_TRACE_BYTES: f64 = 4.0 * GIB;

/// Refuses, before flying, full traces of `count` trajectories that would
/// take more than `MAX_TRACE_BYTES`.
pub(super) fn check_trace_memory(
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
                "full traces of {} of {} steps need {:.1} GiB, more than the {} GiB \
                 allowed; trace fewer trajectories (--trace 0 keeps none) or a longer step_s",
                crate::input::trajectories(u64::from(count)),
                plan.steps(),
                bytes / GIB,
                MAX_TRACE_BYTES / GIB
            ),
        });
    }
    Ok(())
}
