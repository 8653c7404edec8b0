//! Studies: sweeps over designs, climates, control modes, q and any scalar
//! field, with paired comparisons.
//!
//! `file` expands a study into validated cases, `run` flies them (reusing
//! cases finished earlier with the same settings), `compare` computes the
//! paired statistics and `page` draws the comparison.

pub mod compare;
pub mod contrast;
pub mod file;
pub mod markdown;
pub mod page;
pub mod rollup;

use crate::error::{Error, Result};
use crate::report;
use crate::summary::Summary;
use compare::{case_summary, CaseSummary, Provenance, StudySummary};
pub use file::{load, Case, Study};
use std::path::Path;

/// FNV-1a, 64-bit: a stable fingerprint of a case's settings.
pub fn fingerprint(text: &str) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for b in text.bytes() {
        h ^= b as u64;
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

/// What identifies a finished case: its scenario, the contents of the
/// record it reads, its size, seed and how it was run.
pub fn case_key(case: &Case, how: &str) -> String {
    let record = case
        .run
        .plan
        .climate
        .measured
        .as_ref()
        .map_or("", |m| m.record.sha256.as_str());
    fingerprint(&format!(
        "{}\n{record}\n{}\n{}\n{}\n{}{}",
        case.toml,
        case.run.plan.trajectories,
        case.run.plan.seed,
        how,
        env!("CARGO_PKG_VERSION"),
        // Empty for a fixed count, so that those keys stay as they were.
        if case.until.is_empty() {
            String::new()
        } else {
            format!("\n{}", case.until)
        }
    ))
}

/// The manifest a finished case leaves (`manifest.json`): its key, the
/// engine that actually flew it, and the size and SHA-256 of every file it
/// produced, so that resume can trust nothing it has not checked.
#[derive(Clone, Debug, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct Manifest {
    pub key: String,
    /// Backend and precision that flew the case (`cpu f32` after a GPU
    /// failure under `--backend auto`, whatever was asked for).
    pub engine: String,
    /// Path relative to the case folder -> (bytes, SHA-256 in hex).
    pub files: std::collections::BTreeMap<String, (u64, String)>,
}

/// The files below `dir`, but the folder's marker (`report::MARKER`, which
/// its commit rewrites with the folder's own manifest).
fn files_below(dir: &Path, rel: &Path, out: &mut Vec<std::path::PathBuf>) -> Result<()> {
    for e in std::fs::read_dir(dir.join(rel)).map_err(|e| Error::io(dir, e))? {
        let e = e.map_err(|err| Error::io(dir, err))?;
        let r = rel.join(e.file_name());
        if e.path().is_dir() {
            files_below(dir, &r, out)?;
        } else if r.as_os_str() != report::MARKER {
            out.push(r);
        }
    }
    Ok(())
}

impl Manifest {
    /// The manifest of every file now in `dir`.
    pub fn of(dir: &Path, key: &str, engine: &str) -> Result<Self> {
        let mut paths = Vec::new();
        files_below(dir, Path::new(""), &mut paths)?;
        let mut files = std::collections::BTreeMap::new();
        for rel in paths {
            let path = dir.join(&rel);
            let sum = report::files::sha256_file(&path).map_err(|e| Error::io(&path, e))?;
            files.insert(rel.to_string_lossy().replace('\\', "/"), sum);
        }
        Ok(Self {
            key: key.to_string(),
            engine: engine.to_string(),
            files,
        })
    }

    /// Writes the manifest of `dir` into it.
    pub fn write(dir: &Path, key: &str, engine: &str) -> Result<()> {
        let m = Self::of(dir, key, engine)?;
        report::write_atomic(
            &dir.join("manifest.json"),
            serde_json::to_string_pretty(&m)
                .expect("serialises")
                .as_bytes(),
        )
    }
}

/// The manifest of `dir`, with every file it lists checked to be there
/// with its size and SHA-256 as written, and each of `required` listed;
/// `Err` says which file is not, for the message.
pub fn verified(dir: &Path, required: &[&str]) -> std::result::Result<Manifest, String> {
    let path = dir.join("manifest.json");
    let text = std::fs::read_to_string(&path).map_err(|_| "has no manifest.json".to_string())?;
    let m: Manifest =
        serde_json::from_str(&text).map_err(|_| "its manifest.json is not readable".to_string())?;
    for r in required {
        if !m.files.contains_key(*r) {
            return Err(format!("its manifest does not list {r}"));
        }
    }
    for (rel, (size, hash)) in &m.files {
        let (n, h) =
            report::files::sha256_file(&dir.join(rel)).map_err(|_| format!("{rel} is missing"))?;
        if n != *size || h != *hash {
            return Err(format!("{rel} changed since it was written"));
        }
    }
    Ok(m)
}

/// Whether `dir` holds this case finished with the same key and its files
/// exactly as they were written; `Err` says why not, for the log.
pub fn finished(dir: &Path, key: &str) -> std::result::Result<(), String> {
    if !dir.join("manifest.json").exists() {
        return Err("not finished earlier".into());
    }
    let m = verified(dir, &["summary.json", "trajectories.csv"])?;
    if m.key != key {
        return Err("its settings or engine changed".into());
    }
    Ok(())
}

fn read_summary(dir: &Path) -> Result<Summary> {
    let path = dir.join("summary.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    serde_json::from_str(&text).map_err(|e| Error::Malformed {
        file: path.display().to_string(),
        message: format!(
            "not a skysail summary: {}",
            crate::input::cut_quotes(&e.to_string())
        ),
    })
}

/// Builds `study.json`, `cases.csv` and the comparison page from the case
/// folders under `out/cases/`.
/// The comparison files are rendered completely into `into` (a staging
/// folder) from the case folders under `out/cases/`.
pub fn compare(study: &Study, out: &Path, into: &Path, reused: &[bool]) -> Result<StudySummary> {
    let dir = |c: &Case| out.join("cases").join(&c.name);
    let base_dir = dir(&study.cases[study.baseline]);
    let base_results = report::data::read_results(&base_dir.join("trajectories.csv"))?;
    let base_summary = read_summary(&base_dir)?;
    let scenario_text = |d: &Path| -> Result<String> {
        std::fs::read_to_string(d.join("scenario.toml")).map_err(|e| {
            Error::Io {
                path: d.join("scenario.toml"),
                source: e,
            }
            .into()
        })
    };
    let base_scenario = scenario_text(&base_dir)?;
    let mut cases: Vec<CaseSummary> = Vec::with_capacity(study.cases.len());
    let mut engines: Vec<String> = Vec::new();
    for (i, c) in study.cases.iter().enumerate() {
        let d = dir(c);
        let summary = read_summary(&d)?;
        let results = report::data::read_results(&d.join("trajectories.csv"))?;
        let engine = format!(
            "{} ({}, {})",
            summary.backend, summary.adapter, summary.precision
        );
        if !engines.contains(&engine) {
            engines.push(engine);
        }
        // The table's case-against-baseline columns are paired only where
        // the two runs' trajectories are pairs, as a contrast's are.
        let scenarios = contrast::Scenarios::of(&scenario_text(&d)?, &base_scenario);
        let (cc, cb) = contrast::common(&results, &base_results);
        let unpaired = contrast::unpaired_because(&summary, &cc, &base_summary, &cb, &scenarios);
        let mut case = case_summary(
            &c.name,
            &c.labels,
            &summary,
            &results,
            &base_results,
            study.success_threshold,
            reused[i],
            unpaired,
        );
        // Judged afresh, so that a reused case meets the gates of this sweep.
        case.gates = summary.judged(&study.gates_of(c)).gates;
        cases.push(case);
    }
    let contrasts = study
        .contrasts
        .iter()
        .map(|p| {
            Ok(contrast::StudyContrast {
                label: p.label.clone(),
                family: p.family.clone(),
                contrast: contrast::contrast_of(
                    &dir(&study.cases[p.a]),
                    &dir(&study.cases[p.b]),
                    contrast::Missions::MayDiffer,
                )
                .map_err(|e| Error::Malformed {
                    file: out.display().to_string(),
                    message: format!("contrast {}: {e}", p.label),
                })?,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let plan = &study.cases[study.baseline].run.plan;
    let s = StudySummary {
        study: study.name.clone(),
        description: study.description.clone(),
        baseline: study.cases[study.baseline].name.clone(),
        axes: study.axes.iter().map(|a| a.name.clone()).collect(),
        success_threshold: study.success_threshold,
        provenance: Provenance {
            skysail_version: env!("CARGO_PKG_VERSION").to_string(),
            git_commit: option_env!("SKYSAIL_GIT_COMMIT")
                .filter(|c| !c.is_empty())
                .map(String::from),
            command_line: std::env::args().collect::<Vec<_>>().join(" "),
            engines,
            seed: plan.seed,
            trajectories_per_case: plan.trajectories,
        },
        cases,
        rollup: rollup::rollup(&contrasts),
        contrasts,
    };
    report::write_atomic(&into.join("cases.csv"), compare::cases_csv(&s).as_bytes())?;
    report::write_atomic(
        &into.join("study.json"),
        serde_json::to_string_pretty(&s)
            .expect("serialises")
            .as_bytes(),
    )?;
    page::write(study, &s, into)?;
    report::write_atomic(
        &into.join("summary.md"),
        markdown::study_md(&s, "").as_bytes(),
    )?;
    Ok(s)
}
