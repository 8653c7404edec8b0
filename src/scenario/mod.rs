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

/// Most trajectories a run traces step by step (`output.traces`, `--trace`).
pub const MAX_TRACES: u32 = 1000;

/// Command-line values that replace scenario fields.
#[derive(Clone, Debug, Default)]
pub struct Overrides {
    pub trajectories: Option<u32>,
    pub seed: Option<u64>,
    pub traces: Option<u32>,
    /// Gates from the command line (`--require`), added to the file's.
    pub require: Vec<String>,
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
    /// Acceptance gates: the file's `[require]` and `--require`.
    pub gates: Vec<crate::summary::gates::Gate>,
    /// The folder relative input paths (a record, a table) resolve against.
    pub base_dir: PathBuf,
    /// The part of the run this is, when it is one shard of it.
    pub shard: Option<Shard>,
    /// The table the scenario names (`[aero]`), as checked: what
    /// `table check --scenario` resamples a campaign by.
    pub table_spec: crate::model::aero::TableSpec,
}

pub use crate::summary::Shard;

impl Run {
    /// The summary stage of this run, which gave `out` in `wall_s` seconds,
    /// judged by its gates.
    pub fn summary(&self, out: &crate::engine::RunOutput, wall_s: f64) -> crate::summary::Summary {
        crate::summary::Summary::new(
            &self.name,
            &self.description,
            &self.plan,
            &self.gates,
            out,
            wall_s,
        )
    }

    /// This run cut down to `shard` of it.
    pub fn sharded(mut self, index: u32, shards: u32) -> Result<Self> {
        let total = self.plan.trajectories;
        if shards == 0 || index >= shards || shards > total {
            return Err(Error::Flag {
                flag: "--shard".into(),
                value: format!("{index}/{shards}"),
                valid: format!(
                    "must be I/N with 0 <= I < N and 1 <= N <= {total} (the run's trajectories)"
                ),
            });
        }
        let s = Shard::of(index, shards, total);
        self.plan.first_id = s.first_id;
        self.plan.trajectories = s.count;
        self.shard = Some(s);
        Ok(self)
    }
    /// Trajectories of the whole run (of every shard together).
    pub fn total_trajectories(&self) -> u32 {
        self.shard.map_or(self.plan.trajectories, |s| s.total)
    }
}

/// Parses scenario text; `file` names it in errors.
pub fn parse(text: &str, file: &str) -> Result<ScenarioFile> {
    toml::from_str(text).map_err(|e: toml::de::Error| {
        tagged_type_error(text, file)
            .or_else(|| field_error(text, file, &e))
            .unwrap_or_else(|| crate::input::toml_error(file, text, &e))
    })
}

/// A wrong type reported at a `key = value` line, named as the field
/// (`section.key`) with its value and what was expected.
fn field_error(text: &str, file: &str, e: &toml::de::Error) -> Option<Error> {
    let span = e.span()?;
    let message = e.message();
    if !message.starts_with("invalid type") {
        return None;
    }
    let line_start = text[..span.start].rfind('\n').map_or(0, |i| i + 1);
    let line_end = text[span.start..]
        .find('\n')
        .map_or(text.len(), |i| span.start + i);
    let (key, value) = text[line_start..line_end].split_once('=')?;
    let key = key.trim();
    if key.is_empty() || key.starts_with('[') {
        return None;
    }
    let section = text[..line_start]
        .lines()
        .rev()
        .map(str::trim)
        .find(|l| l.starts_with('[') && !l.starts_with("[["))
        .map(|l| l.trim_matches(|c| c == '[' || c == ']').trim().to_string());
    let field = match section {
        Some(s) if !s.is_empty() => format!("{s}.{key}"),
        _ => key.to_string(),
    };
    let expected = message.rsplit("expected ").next().unwrap_or("another type");
    let expected = match expected {
        "f64" | "f32" => "a number",
        "u32" | "u64" | "usize" => "a whole number",
        "a boolean" | "bool" => "true or false",
        other => other,
    };
    Some(Error::Field {
        file: file.to_string(),
        field,
        value: value.trim().to_string(),
        valid: format!("must be {expected}"),
    })
}

/// The sections whose `distribution` or `model` selects their fields: serde
/// reports a wrong type there against the section, so the field is found
/// here. (section, field, expected type)
const TAGGED_FIELDS: &[(&str, &str, &str)] = &[
    ("wind.speed", "distribution", "a string"),
    ("wind.speed", "speed_mps", "a number"),
    ("wind.speed", "k", "a number"),
    ("wind.speed", "c_mps", "a number"),
    ("wind.speed", "mean_mps", "a number"),
    ("wind.speed", "calm_frac", "a number"),
    ("wind.speed", "calm_below_mps", "a number"),
    ("wind.direction", "distribution", "a string"),
    ("wind.direction", "from_deg", "a number"),
    ("wind.direction", "mean_from_deg", "a number"),
    ("wind.direction", "kappa", "a number"),
    ("wind.direction", "weights", "an array of numbers"),
    ("wind.turbulence", "model", "a string"),
    ("wind.turbulence", "intensity", "a number"),
    ("wind.turbulence", "severity", "a string"),
    ("wind.turbulence", "iec_category", "a string"),
    ("wind.turbulence", "iec_class", "a string"),
    ("wind.turbulence", "length_scale_m", "a number"),
];

/// A field of a tagged section whose value has the wrong type, if any.
fn tagged_type_error(text: &str, file: &str) -> Option<Error> {
    let raw: toml::Table = toml::from_str(text).ok()?;
    let number = |v: &toml::Value| v.is_float() || v.is_integer();
    for (section, field, expected) in TAGGED_FIELDS {
        let v = section
            .split('.')
            .try_fold(&raw, |t, part| t.get(part)?.as_table())
            .and_then(|t| t.get(*field));
        let Some(v) = v else { continue };
        let ok = match *expected {
            "a number" => number(v),
            "a string" => v.is_str(),
            _ => v.as_array().is_some_and(|a| a.iter().all(number)),
        };
        if !ok {
            return Some(Error::Field {
                file: file.to_string(),
                field: format!("{section}.{field}"),
                value: v.to_string(),
                valid: format!("must be {expected}"),
            });
        }
    }
    None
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
        if n == 0 || n > build::MAX_TRAJECTORIES {
            return Err(Error::Flag {
                flag: "--trajectories".into(),
                value: n.to_string(),
                valid: format!("must be 1 to {}", build::MAX_TRAJECTORIES),
            });
        }
        parsed.monte_carlo.trajectories = n;
    }
    if let Some(s) = overrides.seed {
        parsed.monte_carlo.seed = s;
    }
    if let Some(t) = overrides.traces {
        if t > MAX_TRACES {
            return Err(Error::Flag {
                flag: "--trace".into(),
                value: t.to_string(),
                valid: format!("must be 0 to {MAX_TRACES}"),
            });
        }
        parsed.output.traces = t;
    }
    let check = Check { file };
    let gates = gates(file, &parsed.require.gates, &overrides.require)?;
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
    let mut plan = Plan::new(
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
    plan.set_balance(model.tether, model.vertical);
    build::check_tether(&check, &plan)?;
    Ok(Run {
        name,
        description: parsed.description.clone(),
        file: path,
        toml: text,
        plan,
        traces: model.traces.min(model.trajectories),
        output_dir: match &parsed.output.dir {
            Some(d) => Some(output_dir(&check, d, base)?),
            None => None,
        },
        gates,
        base_dir: base.to_path_buf(),
        shard: None,
        table_spec: model.table,
    })
}

/// `output.dir` of a scenario, resolved against `base` (the file's own
/// folder): it must stay below that folder, so that a file received from
/// someone else cannot choose a folder elsewhere on the machine.
fn output_dir(check: &Check, dir: &str, base: &Path) -> Result<PathBuf> {
    use std::path::Component;
    let p = Path::new(dir);
    let below = !dir.is_empty()
        && p.components()
            .all(|c| matches!(c, Component::Normal(_) | Component::CurDir))
        && p.components().any(|c| matches!(c, Component::Normal(_)));
    if !below {
        return Err(check.fail(
            "output.dir",
            format!("\"{dir}\""),
            "must be a folder below the scenario file's own folder: relative, without '..'; \
             --out on the command line may name any place",
        ));
    }
    Ok(base.join(p))
}

/// The gates of a run: `[require] gates` of `file`, then `--require`, each
/// parsed and checked against the keys a summary has and by `check` (what
/// the gate's `case:` may name), errors naming the file's field or the flag.
pub fn parse_gates(
    file: &str,
    in_file: &[String],
    flags: &[String],
    check: impl Fn(&crate::summary::gates::Gate) -> std::result::Result<(), String>,
) -> Result<Vec<crate::summary::gates::Gate>> {
    let parse =
        |g: &String| crate::summary::gates::parse(g).and_then(|gate| check(&gate).map(|()| gate));
    let from_file = in_file.iter().enumerate().map(|(i, g)| {
        parse(g).map_err(|why| Error::Field {
            file: file.to_string(),
            field: format!("require.gates[{i}]"),
            value: format!("\"{g}\""),
            valid: why,
        })
    });
    let from_flags = flags.iter().map(|g| {
        parse(g).map_err(|why| Error::Flag {
            flag: "--require".into(),
            value: format!("'{g}'"),
            valid: why,
        })
    });
    from_file.chain(from_flags).collect()
}

/// The gates of a scenario's run, which may not name a study case.
fn gates(
    file: &str,
    in_file: &[String],
    flags: &[String],
) -> Result<Vec<crate::summary::gates::Gate>> {
    parse_gates(file, in_file, flags, |g| {
        match g.case {
        Some(_) => Err(format!(
            "requirement `{}`: `case:` names a case of a study; a scenario's gates apply to its run",
            g.text
        )),
        None => Ok(()),
    }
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

/// The scenario fields that name input files: (table, key).
pub const INPUT_FILES: [(&str, &str); 2] = [("wind", "file"), ("aero", "source")];

/// The value of input field `table` (of `INPUT_FILES`) made absolute against
/// `base`; `None` when it stays as it is (absolute already, or the built-in
/// table).
pub fn absolute_input(table: &str, value: &str, base: &Path) -> Option<String> {
    if (table, value) == ("aero", "builtin") || Path::new(value).is_absolute() {
        return None;
    }
    let joined = base.join(value);
    Some(
        std::path::absolute(&joined)
            .unwrap_or(joined)
            .display()
            .to_string(),
    )
}

/// The scenario text with the seed and trajectory count a run actually used
/// (command-line overrides included) and its input files (a record, a
/// table) made absolute against `base`, comments and layout kept, so that
/// running the written file from anywhere reproduces the run.
pub fn effective_toml(text: &str, seed: u64, trajectories: u32, base: &Path) -> String {
    let Ok(mut doc) = text.parse::<toml_edit::DocumentMut>() else {
        return text.to_string();
    };
    for (table, key) in INPUT_FILES {
        let abs = doc
            .get(table)
            .and_then(|t| t.get(key))
            .and_then(|v| v.as_str())
            .and_then(|v| absolute_input(table, v, base));
        if let Some(abs) = abs {
            doc[table][key] = toml_edit::value(abs);
        }
    }
    if !doc.contains_key("monte_carlo") {
        doc["monte_carlo"] = toml_edit::table();
    }
    // Where a run's folder goes is not part of its result: the written
    // file, run again, writes to the default place or to --out.
    if let Some(out) = doc.get_mut("output").and_then(|t| t.as_table_like_mut()) {
        out.remove("dir");
    }
    let mc = &mut doc["monte_carlo"];
    // TOML integers are i64: a larger seed is written as a string of digits,
    // which the scenario file reads back exactly.
    mc["seed"] = match i64::try_from(seed) {
        Ok(s) => toml_edit::value(s),
        Err(_) => toml_edit::value(seed.to_string()),
    };
    mc["trajectories"] = toml_edit::value(trajectories as i64);
    doc.to_string()
}
