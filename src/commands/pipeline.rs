//! The stages of a run, top to bottom: check the limits, stage the folder,
//! fly, summarise, write and render, commit.

use super::*;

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
    check_memory(
        &run.plan,
        run.traces,
        how.max_memory_gib,
        how.threads.unwrap_or_else(rayon::current_num_threads),
        "--trajectories (or monte_carlo.trajectories)",
    )?;
    check_disk(dir, &run.plan, run.traces, "--trace (or output.traces)")?;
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
    let summary = complete_run(run, staged.dir(), &out, wall, how, None)?;
    if let Some(s) = run.shard {
        // What merge verifies: every file of the shard as it was written.
        let ran = format!("{} {}", summary.backend, summary.precision);
        crate::study::Manifest::write(staged.dir(), &shard_key(&s), &ran)?;
    }
    finish(staged.dir(), &summary)?;
    staged.commit()?;
    Ok(summary)
}

/// A precision stopping rule: targets in the gate grammar and the most
/// trajectories a run may fly to meet them.
#[derive(Clone, Debug)]
pub struct StopRule {
    pub targets: Vec<crate::summary::gates::Gate>,
    pub cap: u32,
}

/// The next trajectory count of a run flown to a precision, after `total`
/// with the targets still `open`: a half-width shrinks as 1 / sqrt(n), so
/// an open `.half <=` target asks for total (value / threshold)^2 with a
/// tenth to spare; any other target doubles the count. Between 1.25 and 4
/// times `total`, rounded up to a whole number of first batches (`step`),
/// at most `cap`. The rule reads only the trajectories flown, so the
/// counts, and the run, are deterministic.
pub fn next_count(total: u32, step: u32, cap: u32, open: &[crate::summary::gates::Verdict]) -> u32 {
    let n = total as f64;
    let want = open
        .iter()
        .map(|v| match v.value {
            Some(x) if v.key.ends_with(".half") && v.threshold > 0.0 => {
                1.1 * n * (x / v.threshold).powi(2)
            }
            _ => 2.0 * n,
        })
        .fold(0.0, f64::max)
        .clamp(1.25 * n, 4.0 * n);
    let step = step.max(1) as f64;
    ((want / step).ceil() * step).min(cap as f64) as u32
}

/// Flies `run` in batches of trajectory ids until every target of `rule`
/// holds on all the trajectories flown, or the cap is reached, then writes
/// the folder as `execute` does. Trajectory i draws from its own streams,
/// so the folder equals that of a run of the final count but for its
/// timing and the `until` record.
pub fn execute_until(
    engine: &dyn Engine,
    run: &Run,
    dir: &Path,
    how: &Execution,
    rule: &StopRule,
    finish: &dyn Fn(&Path, &Summary) -> crate::error::Result<()>,
) -> Result<Summary> {
    let step = run.plan.trajectories;
    let mut most = run.clone();
    most.plan.trajectories = rule.cap;
    check_trace_memory(run.traces, &most.plan, "--trace (or output.traces)")?;
    check_memory(
        &most.plan,
        run.traces,
        how.max_memory_gib,
        how.threads.unwrap_or_else(rayon::current_num_threads),
        "--max-trajectories (or a study's max_trajectories)",
    )?;
    check_disk(dir, &most.plan, run.traces, "--trace (or output.traces)")?;
    let staged = report::Staged::begin(dir)?;
    let pb = progress_bar(step as u64, how.quiet);
    let t0 = Instant::now();
    let mut whole = run.clone();
    let mut out: Option<crate::engine::RunOutput> = None;
    let (mut total, mut next, mut batches) = (0u32, step.min(rule.cap), Vec::new());
    let targets = loop {
        let mut batch = run.clone();
        batch.plan.first_id = total;
        batch.plan.trajectories = next - total;
        pb.set_length(next as u64);
        let flown = fly(
            engine,
            &batch,
            run.traces,
            how.threads,
            how.precision,
            how.backend,
            &pb,
        )?;
        match &mut out {
            None => out = Some(flown),
            Some(o) => {
                o.results.extend(flown.results);
                o.traces.extend(flown.traces);
            }
        }
        total = next;
        batches.push(total);
        whole.plan.trajectories = total;
        let o = out.as_ref().expect("one batch flown");
        let summary = whole.summary(o, t0.elapsed().as_secs_f64());
        let value = serde_json::to_value(&summary).context("judging the precision targets")?;
        let targets = crate::summary::gates::evaluate(&rule.targets, &value);
        let open: Vec<_> = targets.iter().filter(|v| !v.pass).cloned().collect();
        if open.is_empty() || total >= rule.cap {
            break targets;
        }
        next = next_count(total, step, rule.cap, &open);
    };
    let wall = t0.elapsed().as_secs_f64();
    pb.finish_and_clear();
    let until = crate::summary::Until {
        met: targets.iter().all(|v| v.pass),
        targets,
        cap: rule.cap,
        batches,
    };
    let out = out.expect("one batch flown");
    let summary = complete_run(&whole, staged.dir(), &out, wall, how, Some(until))?;
    finish(staged.dir(), &summary)?;
    staged.commit()?;
    Ok(summary)
}

/// The key of a shard's manifest.
pub(super) fn shard_key(s: &scenario::Shard) -> String {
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
    until: Option<crate::summary::Until>,
) -> Result<Summary> {
    let mut summary = run.summary(out, wall);
    summary.until = until;
    if run.shard.is_none() {
        summary.stats.sensitivity = Some(crate::summary::sensitivity::Sensitivity::of(
            &run.plan,
            &out.results,
        ));
    }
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
    let first = lo + crate::summary::TRACK_SAMPLE.min(run.plan.trajectories);
    let failed = crate::summary::failed_sample(&out.results);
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

/// Writes a run's data files and, unless `no_report`, renders its report.
pub(super) fn write_and_render(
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

/// Flies a run on `engine`; under `auto`, a GPU that fails mid-run hands
/// the run to the CPU.
#[allow(clippy::too_many_arguments)]
pub(super) fn fly(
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
            note!("warning: {e}; finishing the run on the CPU");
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

pub(super) fn print_summary(s: &Summary, dir: &Path) -> Result<()> {
    say!(
        "{}: {} on {} ({}, {}) in {:.2} s, {:.3e} trajectory-steps/s",
        s.scenario,
        crate::input::trajectories(u64::from(s.trajectories)),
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
    if let Some(u) = &s.until {
        say!("  {}", u.sentence());
    }
    let st = &s.stats;
    let o = &st.outcomes;
    say!(
        "  success {:.1} % (95 % interval {:.1} .. {:.1} %; survey-grade: {}): {}",
        100.0 * st.success.p,
        100.0 * st.success.ci95[0],
        100.0 * st.success.ci95[1],
        crate::summary::success_rule(s),
        o.listing()
    );
    let l = &st.limits;
    if l.total() > 0 {
        say!(
            "  held back ({} not at the end): engines at their limit {}, line too short {}, lift at its limit {}, sail alone at its limit {}, no limit reached {}",
            l.total(),
            l.engines,
            l.line,
            l.lift,
            l.sail,
            l.none
        );
    }
    let w = &st.wind_limit_mps;
    say!("  {}", w.headline());
    if !w.fit_words().is_empty() {
        say!("    envelope: {}", w.fit_words());
    }
    if w.needs_bins() {
        say!("    success by mean wind: {}", w.bins_line());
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
        "  completed missions (n = {}): energy median {:.1} kJ (95 % interval {:.1} .. {:.1}, P90 {:.1}), RMS cross-track median {:.2} m (P90 {:.2}), in corridor {:.1} %",
        m.n,
        e.p50 / 1e3,
        e.p50_ci95[0] / 1e3,
        e.p50_ci95[1] / 1e3,
        e.p90 / 1e3,
        x.p50,
        x.p90,
        100.0 * c.mean
    );
    say!("  wrote {}", dir.display());
    Ok(())
}

/// Rows at most of a representative trajectory's trace (the trace figure
/// draws 2,000 points).
pub const REPRESENTATIVE_ROWS: u32 = 20_000;

#[cfg(test)]
mod tests {
    use super::next_count;
    use crate::summary::gates::{parse, Verdict};

    fn open(gate: &str, value: f64) -> Verdict {
        let g = parse(gate).unwrap();
        Verdict {
            gate: g.text,
            key: g.key,
            op: g.op,
            threshold: g.threshold,
            value: Some(value),
            undefined_because: None,
            pass: false,
            unit: g.unit,
            unit_factor: g.unit_factor,
        }
    }

    #[test]
    fn the_next_batch_aims_at_the_half_width_and_stays_within_bounds() {
        // 0.02 against 0.01: four times the trajectories, with a tenth to
        // spare, held to four times and rounded to whole first batches.
        let v = [open("success.ci95.half <= 0.01", 0.02)];
        assert_eq!(next_count(1000, 1000, 100_000, &v), 4000);
        // Nearly there: at least a quarter more.
        let v = [open("success.ci95.half <= 0.01", 0.0101)];
        assert_eq!(next_count(1000, 500, 100_000, &v), 1500);
        // A 1.5x gap: 1.1 x 2.25 = 2.475 batches, rounded up to 3.
        let v = [open("success.ci95.half <= 1 %", 0.015)];
        assert_eq!(next_count(1000, 1000, 100_000, &v), 3000);
        // Any other target doubles; the cap holds.
        let v = [open("success.ci95.lo >= 0.95", 0.9)];
        assert_eq!(next_count(1000, 1000, 100_000, &v), 2000);
        assert_eq!(next_count(1000, 1000, 1500, &v), 1500);
    }
}
