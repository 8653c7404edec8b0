//! Scenario files: TOML in, a typed and validated [`Run`] out.
//!
//! `file` holds the serde structures as written; `build` checks every field
//! and builds the model. Command-line overrides are applied to the parsed
//! file before validation, so they are checked like any other value.

pub mod build;
pub mod file;

use crate::error::{Error, Result};
use crate::model::Plan;
use build::Check;
use file::ScenarioFile;
use std::path::{Path, PathBuf};

/// Command-line values that replace scenario fields.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub trajectories: Option<u32>,
    pub seed: Option<u64>,
    pub traces: Option<u32>,
}

/// A validated run: the built plan plus what the reports need to say about it.
#[derive(Clone, Debug)]
pub struct Run {
    pub name: String,
    pub description: String,
    /// The scenario file, or `None` for the built-in default.
    pub file: Option<PathBuf>,
    /// The scenario text as run.
    pub toml: String,
    pub plan: Plan,
    /// Number of trajectories to trace.
    pub traces: u32,
    /// Output directory from the scenario, if it names one.
    pub output_dir: Option<PathBuf>,
}

/// Parses scenario text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<ScenarioFile> {
    toml::from_str(text).map_err(|e| Error::Syntax {
        file: file.to_string(),
        message: e.to_string().trim_end().to_string(),
    })
}

/// Reads, validates and builds a scenario file.
pub fn load(path: &Path, overrides: &Overrides) -> Result<Run> {
    let text = crate::input::read_text(path, crate::input::MAX_SCENARIO_BYTES)?;
    let file = path.display().to_string();
    let parsed = parse(&text, &file)?;
    let base = path.parent().unwrap_or(Path::new("."));
    let stem = path.file_stem().map(|s| s.to_string_lossy().into_owned());
    from_file(
        parsed,
        &file,
        base,
        stem,
        text,
        Some(path.to_path_buf()),
        overrides,
    )
}

/// Builds a run from a parsed scenario.
pub fn from_file(
    mut parsed: ScenarioFile,
    file: &str,
    base: &Path,
    stem: Option<String>,
    text: String,
    path: Option<PathBuf>,
    overrides: &Overrides,
) -> Result<Run> {
    if let Some(n) = overrides.trajectories {
        if n == 0 {
            return Err(Error::Flag {
                flag: "--trajectories".into(),
                value: "0".into(),
                valid: "must be at least 1".into(),
            });
        }
        parsed.monte_carlo.trajectories = n;
    }
    if let Some(s) = overrides.seed {
        parsed.monte_carlo.seed = s;
    }
    if let Some(t) = overrides.traces {
        parsed.output.traces = t;
    }
    let check = Check { file };
    let model = build::model(&check, &parsed, base)?;
    let table = build::table(&check, &model)?;
    // A name given in the file must be a slug; one taken from the file
    // name is made one.
    let name = match (&parsed.name, stem) {
        (Some(n), _) => n.clone(),
        (None, Some(stem)) => crate::report::files::slug_of(&stem),
        (None, None) => "default".to_string(),
    };
    if !crate::report::files::is_slug(&name) {
        return Err(check.fail("name", format!("\"{name}\""), crate::report::files::SLUG));
    }
    let plan = Plan::new(
        model.design,
        table,
        model.climate,
        model.uncertainty,
        model.path,
        model.gains,
        model.mission,
        model.seed,
        model.trajectories,
    );
    Ok(Run {
        name,
        description: parsed.description.clone(),
        file: path,
        toml: text,
        plan,
        traces: model.traces.min(model.trajectories),
        output_dir: parsed.output.dir.as_ref().map(PathBuf::from),
    })
}

/// The built-in default scenario (the paper's aerostat on the default survey).
pub fn default_run(overrides: &Overrides) -> Result<Run> {
    from_file(
        ScenarioFile::default(),
        "<default scenario>",
        Path::new("."),
        Some("default".into()),
        String::new(),
        None,
        overrides,
    )
}

/// Builds a run from scenario text (relative table paths resolve against `base`).
pub fn from_str(text: &str, file: &str, base: &Path, overrides: &Overrides) -> Result<Run> {
    let parsed = parse(text, file)?;
    from_file(parsed, file, base, None, text.to_string(), None, overrides)
}

/// The scenario text with the seed and trajectory count a run actually used
/// (command-line overrides included), comments and layout kept, so that
/// running the written file reproduces the run.
pub fn effective_toml(text: &str, seed: u64, trajectories: u32) -> String {
    let Ok(mut doc) = text.parse::<toml_edit::DocumentMut>() else {
        return text.to_string();
    };
    if !doc.contains_key("monte_carlo") {
        doc["monte_carlo"] = toml_edit::table();
    }
    let mc = &mut doc["monte_carlo"];
    // toml integers are i64; larger seeds are written as the scenario
    // file accepts them (it reads u64), so keep the text when one is out of range.
    let Ok(seed) = i64::try_from(seed) else {
        return text.to_string();
    };
    mc["seed"] = toml_edit::value(seed);
    mc["trajectories"] = toml_edit::value(trajectories as i64);
    doc.to_string()
}
