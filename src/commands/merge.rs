//! `skysail merge`: the shards of a run verified and joined into the whole
//! run.

use super::*;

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
        let not_a_shard = || {
            malformed(
                dir,
                "is not a shard: its summary.json has no `shard` (merge joins the folders of `skysail run --shard I/N`)".into(),
            )
        };
        // Every file as the shard wrote it, before anything of it is read.
        report::files::verify_for_reading(dir)?;
        let manifest = match crate::study::verified(
            dir,
            &["summary.json", "trajectories.csv", "scenario.toml"],
        ) {
            Ok(m) => m,
            // A whole run has no manifest: say what it is.
            Err(_)
                if !dir.join("manifest.json").exists()
                    && RunData::load(dir).is_ok_and(|d| d.summary.shard.is_none()) =>
            {
                return Err(not_a_shard().into())
            }
            Err(why) => {
                return Err(malformed(
                    dir,
                    format!(
                        "cannot be merged: {why} (a shard's manifest.json lists the size and SHA-256 of every file it wrote; fly the shard again)"
                    ),
                )
                .into())
            }
        };
        let data = RunData::load(dir)?;
        let shard = data.summary.shard.ok_or_else(not_a_shard)?;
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
    refuse_input_as_output(
        out,
        dirs,
        "OUT (the merged run's folder, the first argument)",
        "shard",
        "merge into a folder that is no shard and holds none",
    )?;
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
    let summary = complete_run(&run, staged.dir(), &output, wall, &how, None)?;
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
