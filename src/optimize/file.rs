//! Optimisation files: a base scenario, the decision variables with their
//! bounds, one objective, constraints in the gate grammar, a budget and a
//! seed, validated into a `Problem` before anything flies.

use crate::error::{Error, Result};
use crate::scenario::{self, Overrides, Run};
use crate::summary::gates::{self, Gate, Op};
use serde::Deserialize;
use std::path::{Path, PathBuf};

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct OptimizeFile {
    name: Option<String>,
    #[serde(default)]
    description: String,
    /// Base scenario, relative to the optimisation file.
    base: String,
    seed: Option<u64>,
    objective: ObjectiveFile,
    /// Constraints on every candidate, in the gate grammar.
    #[serde(default)]
    constraints: Vec<String>,
    /// Two objectives whose non-dominated set is drawn against the
    /// evaluated cloud: `["maximize KEY", "minimize KEY"]`.
    #[serde(default)]
    pareto: Vec<String>,
    budget: BudgetFile,
    #[serde(default)]
    variable: Vec<VariableFile>,
    /// Fields of the base scenario set for the whole optimisation, by
    /// dotted path (`"wind.speed.mean_mps" = 5.0`).
    #[serde(default)]
    set: toml::Table,
    /// Gates on the optimum (`--require` adds to them).
    #[serde(default)]
    require: crate::scenario::file::RequireFile,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct ObjectiveFile {
    key: String,
    goal: String,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct BudgetFile {
    /// Designs screened, the base design included.
    evaluations: u32,
    /// Trajectories of a screening evaluation.
    screen_trajectories: u32,
    /// Trajectories of a confirmation, of the optimum and of the base.
    confirm_trajectories: u32,
    /// Most candidates of a generation confirmed (default 2).
    confirm_per_generation: Option<u32>,
    /// Candidates per generation (default CMA-ES's 4 + 3 ln n).
    population: Option<u32>,
    /// Points of each slice figure through the optimum (default 5; 0: none).
    slice_points: Option<u32>,
}

#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
struct VariableFile {
    /// Label (default: the last part of the path).
    name: Option<String>,
    /// Dotted path of a numeric scenario field.
    path: String,
    min: Option<f64>,
    max: Option<f64>,
    #[serde(default)]
    integer: bool,
    /// A choice among these values instead of a range.
    values: Option<Vec<f64>>,
}

/// Where a variable's values lie.
#[derive(Clone, Debug, PartialEq)]
pub enum Domain {
    Continuous { lo: f64, hi: f64 },
    Integer { lo: i64, hi: i64 },
    Choice(Vec<f64>),
}

/// One decision variable.
#[derive(Clone, Debug)]
pub struct Variable {
    pub name: String,
    pub path: String,
    pub domain: Domain,
    /// The base scenario's value, when it has one.
    pub base: Option<f64>,
    /// Whether the scenario writes the field as an integer.
    pub integer_field: bool,
}

impl Variable {
    /// The value at `u` of the unit interval (reflected into it first, so
    /// that the search may step past a bound and come back).
    pub fn value(&self, u: f64) -> f64 {
        let u = reflect(u);
        match &self.domain {
            Domain::Continuous { lo, hi } => lo + u * (hi - lo),
            Domain::Integer { lo, hi } => (*lo as f64 + u * (hi - lo) as f64).round(),
            Domain::Choice(v) => v[((u * v.len() as f64) as usize).min(v.len() - 1)],
        }
    }

    /// Where `value` lies in the unit interval (the centre of its cell for
    /// an integer or a choice).
    pub fn unit(&self, value: f64) -> f64 {
        match &self.domain {
            Domain::Continuous { lo, hi } => ((value - lo) / (hi - lo)).clamp(0.0, 1.0),
            Domain::Integer { lo, hi } => ((value - *lo as f64) / (hi - lo) as f64).clamp(0.0, 1.0),
            Domain::Choice(v) => {
                let i = v
                    .iter()
                    .enumerate()
                    .min_by(|a, b| (a.1 - value).abs().total_cmp(&(b.1 - value).abs()))
                    .map_or(0, |(i, _)| i);
                (i as f64 + 0.5) / v.len() as f64
            }
        }
    }

    /// `n` values spread over the domain, for a slice (every value of a
    /// choice, every integer when there are no more than `n`).
    pub fn spread(&self, n: usize) -> Vec<f64> {
        let n = n.max(2);
        let mut v: Vec<f64> = match &self.domain {
            Domain::Choice(v) => v.clone(),
            Domain::Integer { lo, hi } if (hi - lo + 1) as usize <= n => {
                (*lo..=*hi).map(|x| x as f64).collect()
            }
            _ => (0..n)
                .map(|i| self.value(i as f64 / (n - 1) as f64))
                .collect(),
        };
        v.dedup();
        v
    }

    /// The domain in words, for tables.
    pub fn describe(&self) -> String {
        match &self.domain {
            Domain::Continuous { lo, hi } => format!("{lo} to {hi}"),
            Domain::Integer { lo, hi } => format!("integers {lo} to {hi}"),
            Domain::Choice(v) => format!(
                "one of {}",
                v.iter()
                    .map(|x| x.to_string())
                    .collect::<Vec<_>>()
                    .join(", ")
            ),
        }
    }
}

/// `u` folded into 0..1 by reflection at the bounds.
fn reflect(u: f64) -> f64 {
    if !u.is_finite() {
        return 0.5;
    }
    let m = u.rem_euclid(2.0);
    if m > 1.0 {
        2.0 - m
    } else {
        m
    }
}

/// Whether the objective is to be made large or small.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Goal {
    Maximize,
    Minimize,
}

impl Goal {
    fn parse(text: &str) -> Option<Self> {
        match text {
            "maximize" | "maximise" | "max" => Some(Self::Maximize),
            "minimize" | "minimise" | "min" => Some(Self::Minimize),
            _ => None,
        }
    }
    /// Whether `a` is better than `b`.
    pub fn better(self, a: f64, b: f64) -> bool {
        match self {
            Self::Maximize => a > b,
            Self::Minimize => a < b,
        }
    }
    /// The objective as a quantity to minimise.
    pub fn sign(self) -> f64 {
        match self {
            Self::Maximize => -1.0,
            Self::Minimize => 1.0,
        }
    }
    pub fn word(self) -> &'static str {
        match self {
            Self::Maximize => "maximize",
            Self::Minimize => "minimize",
        }
    }
}

/// An objective: a summary key and its goal.
#[derive(Clone, Debug)]
pub struct Objective {
    /// The key as `summary.json` names it.
    pub key: String,
    pub goal: Goal,
    /// The key of its 95 % interval, where the summary has one.
    pub interval: Option<String>,
}

/// A constraint: the gate as written and the gate it is judged by, on the
/// end of the quantity's 95 % interval that makes it hardest to meet.
#[derive(Clone, Debug)]
pub struct Constraint {
    pub gate: Gate,
    pub judged: Gate,
    /// Whether `judged` is on an interval (false: the summary has no
    /// interval for the key, and the point estimate is judged).
    pub on_interval: bool,
}

/// What the optimisation may spend.
#[derive(Clone, Copy, Debug, serde::Serialize)]
pub struct Budget {
    pub evaluations: u32,
    pub screen_trajectories: u32,
    pub confirm_trajectories: u32,
    pub confirm_per_generation: u32,
    pub population: u32,
    pub slice_points: u32,
}

/// A validated optimisation.
#[derive(Clone, Debug)]
pub struct Problem {
    pub name: String,
    pub description: String,
    pub file: PathBuf,
    /// The base scenario, its input files made absolute.
    pub base: toml::Table,
    /// The folder the base scenario's relative paths resolve against.
    pub base_dir: PathBuf,
    pub variables: Vec<Variable>,
    pub objective: Objective,
    pub constraints: Vec<Constraint>,
    pub pareto: Option<[Objective; 2]>,
    pub budget: Budget,
    pub seed: u64,
    /// Gates on the optimum.
    pub gates: Vec<Gate>,
}

fn err(file: &str, field: &str, value: impl std::fmt::Display, valid: &str) -> Error {
    Error::Field {
        file: file.to_string(),
        field: field.to_string(),
        value: value.to_string(),
        valid: valid.to_string(),
    }
}

/// The key of the 95 % interval of the point statistic `key`, if the
/// summary has one.
pub fn interval_of(key: &str) -> Option<String> {
    if key == "success.p" {
        return Some("success.ci95".into());
    }
    let (head, stat) = key.rsplit_once('.')?;
    match stat {
        "p50" | "mean" => Some(format!("{head}.{stat}_ci95")),
        "p90" | "min_p90" | "min_p50" if head == "wind_limit_mps" => {
            Some(format!("{head}.{stat}_ci95"))
        }
        _ => None,
    }
}

/// The gate `g` judged on the hard end of its key's interval.
fn on_interval(g: &Gate) -> (Gate, bool) {
    let last = g.key.rsplit('.').next().unwrap_or("");
    if ["lo", "hi", "half"].contains(&last) {
        return (g.clone(), true);
    }
    let end = match g.op {
        Op::Ge | Op::Gt => "lo",
        Op::Le | Op::Lt => "hi",
        Op::Eq => return (g.clone(), false),
    };
    match interval_of(&g.key) {
        Some(i) => (
            Gate {
                key: format!("{i}.{end}"),
                ..g.clone()
            },
            true,
        ),
        None => (g.clone(), false),
    }
}

/// The canonical form of an objective key, or why it is not one.
fn objective_key(key: &str) -> std::result::Result<String, String> {
    gates::resolve_key(key.trim())
}

/// `"maximize KEY"` of `pareto`.
fn pareto_objective(text: &str) -> std::result::Result<Objective, String> {
    let (goal, key) = text
        .trim()
        .split_once(char::is_whitespace)
        .ok_or_else(|| "must be \"maximize KEY\" or \"minimize KEY\"".to_string())?;
    let goal = Goal::parse(goal)
        .ok_or_else(|| format!("`{goal}` is not a goal; use maximize or minimize"))?;
    let key = objective_key(key)?;
    Ok(Objective {
        interval: interval_of(&key),
        key,
        goal,
    })
}

/// `name[i]`: a field and an index into its array.
fn indexed(part: &str) -> Option<(&str, usize)> {
    let (name, rest) = part.split_once('[')?;
    let i = rest.strip_suffix(']')?.parse().ok()?;
    Some((name, i))
}

/// The number at dotted `path` of `t` (whose last part may index an
/// array: `tether.anchor_m[0]`), and whether it is written as an integer.
fn number_at(t: &toml::Table, path: &str) -> Option<(f64, bool)> {
    let mut v: Option<&toml::Value> = None;
    let mut table = Some(t);
    for p in path.split('.') {
        v = match indexed(p) {
            Some((name, i)) => table?.get(name)?.as_array()?.get(i),
            None => table?.get(p),
        };
        table = v.and_then(|x| x.as_table());
    }
    match v? {
        toml::Value::Integer(i) => Some((*i as f64, true)),
        toml::Value::Float(f) => Some((*f, false)),
        _ => None,
    }
}

/// Sets the number at `path` of `t`: a field, or an element of an array
/// the base scenario already has.
fn set_number(
    t: &mut toml::Table,
    path: &str,
    value: toml::Value,
) -> std::result::Result<(), String> {
    let (head, last) = path.rsplit_once('.').map_or(("", path), |(h, l)| (h, l));
    let Some((name, i)) = indexed(last) else {
        return crate::study::file::apply(t, path, &value, false);
    };
    let mut table = t;
    for p in head.split('.').filter(|p| !p.is_empty()) {
        table = table
            .get_mut(p)
            .and_then(|x| x.as_table_mut())
            .ok_or_else(|| format!("`{p}` is not a table of the base scenario"))?;
    }
    let slot = table
        .get_mut(name)
        .and_then(|x| x.as_array_mut())
        .and_then(|a| a.get_mut(i))
        .ok_or_else(|| format!("the base scenario has no element {i} of `{name}`"))?;
    *slot = value;
    Ok(())
}

/// Whether dotted `path` of `t` is a table.
fn table_at(t: &toml::Table, path: &str) -> bool {
    let mut table = Some(t);
    let mut last = None;
    for p in path.split('.') {
        last = table.and_then(|x| x.get(p));
        table = last.and_then(|x| x.as_table());
    }
    last.is_some_and(|v| v.is_table())
}

/// Reads and validates an optimisation: every variable's bounds flown as
/// scenarios (so that a bound outside a field's valid range is refused
/// here, naming the field), the objective and the constraints checked as
/// keys, before anything flies.
/// Most candidates a generation screens (`budget.population`).
pub const MAX_POPULATION: u32 = 200;
/// Most designs a search screens (`budget.evaluations`).
pub const MAX_EVALUATIONS: u32 = 100_000;
/// Most points of one slice through the optimum (`budget.slice_points`).
pub const MAX_SLICE_POINTS: u32 = 25;
/// Intervals each variable's range is checked at, bounds included.
const INTERIOR_CHECKS: usize = 16;
/// Longest variable name: it becomes part of a file name (`slice-NAME.svg`).
pub const MAX_VARIABLE_NAME: usize = 64;

pub fn load(path: &Path, require: &[String]) -> Result<Problem> {
    let file = path.display().to_string();
    let crate::study::file::WithBase {
        file: f,
        mut base,
        base_dir,
    } = crate::study::file::read_with_base(path, |f: &OptimizeFile| &f.base)?;
    for (path, value) in &f.set {
        if path.is_empty() || path.split('.').any(str::is_empty) {
            return Err(err(
                &file,
                "set",
                format!("\"{path}\""),
                "keys must be dotted scenario paths such as \"wind.speed.mean_mps\"",
            ));
        }
        crate::study::file::refuse_tool_field(path)
            .and_then(|()| crate::study::file::apply(&mut base, path, value, false))
            .map_err(|m| err(&file, &format!("set.\"{path}\""), value, &m))?;
    }

    let name = crate::study::file::named(f.name.clone(), path, "optimize")?;

    let goal = Goal::parse(f.objective.goal.trim()).ok_or_else(|| {
        err(
            &file,
            "objective.goal",
            format!("\"{}\"", f.objective.goal),
            "must be \"maximize\" or \"minimize\"",
        )
    })?;
    let key = objective_key(&f.objective.key).map_err(|why| {
        err(
            &file,
            "objective.key",
            format!("\"{}\"", f.objective.key),
            &why,
        )
    })?;
    let objective = Objective {
        interval: interval_of(&key),
        key,
        goal,
    };
    let constraints = f
        .constraints
        .iter()
        .enumerate()
        .map(|(i, t)| {
            let g = gates::parse(t)
                .and_then(|g| match g.case {
                    Some(_) => Err(format!(
                        "requirement `{t}`: a constraint applies to every candidate; give it without `case:NAME:`"
                    )),
                    None => Ok(g),
                })
                .map_err(|why| err(&file, &format!("constraints[{i}]"), format!("\"{t}\""), &why))?;
            let (judged, on_interval) = on_interval(&g);
            Ok(Constraint {
                gate: g,
                judged,
                on_interval,
            })
        })
        .collect::<Result<Vec<_>>>()?;
    let pareto = match f.pareto.as_slice() {
        [] => None,
        [a, b] => {
            let one = |i: usize, t: &str| {
                pareto_objective(t)
                    .map_err(|why| err(&file, &format!("pareto[{i}]"), format!("\"{t}\""), &why))
            };
            Some([one(0, a)?, one(1, b)?])
        }
        other => {
            return Err(err(
                &file,
                "pareto",
                format!("{} objectives", other.len()),
                "give exactly two, as [\"maximize KEY\", \"minimize KEY\"]",
            ))
        }
    };

    let b = &f.budget;
    let positive = |field: &str, v: u32, valid: &str| {
        if v == 0 {
            Err(err(&file, &format!("budget.{field}"), v, valid))
        } else {
            Ok(())
        }
    };
    let most = crate::scenario::build::MAX_TRAJECTORIES;
    if b.screen_trajectories == 0 || b.screen_trajectories > most {
        return Err(err(
            &file,
            "budget.screen_trajectories",
            b.screen_trajectories,
            &format!("must be 1 to {most} trajectories"),
        ));
    }
    if b.confirm_trajectories > most {
        return Err(err(
            &file,
            "budget.confirm_trajectories",
            b.confirm_trajectories,
            &format!("must be at most {most} trajectories (and at least screen_trajectories)"),
        ));
    }
    if b.confirm_trajectories < b.screen_trajectories {
        return Err(err(
            &file,
            "budget.confirm_trajectories",
            b.confirm_trajectories,
            &format!(
                "must be at least screen_trajectories ({})",
                b.screen_trajectories
            ),
        ));
    }
    if f.variable.is_empty() {
        return Err(err(
            &file,
            "variable",
            "none",
            "an optimisation needs at least one [[variable]]",
        ));
    }
    let n = f.variable.len();
    let default_population = 4 + (3.0 * (n as f64).ln()).floor() as u32;
    let population = b.population.unwrap_or(default_population);
    if !(2..=MAX_POPULATION).contains(&population) {
        return Err(err(
            &file,
            "budget.population",
            population,
            &format!("must be 2 to {MAX_POPULATION} candidates a generation (default 4 + 3 ln n for n variables: {default_population})"),
        ));
    }
    if b.evaluations > MAX_EVALUATIONS {
        return Err(err(
            &file,
            "budget.evaluations",
            b.evaluations,
            &format!("must be at most {MAX_EVALUATIONS} designs (and at least one generation and the base design)"),
        ));
    }
    if b.evaluations < population + 1 {
        return Err(err(
            &file,
            "budget.evaluations",
            b.evaluations,
            &format!(
                "must be at least one generation and the base design ({})",
                population + 1
            ),
        ));
    }
    let confirm_per_generation = b.confirm_per_generation.unwrap_or(2);
    positive(
        "confirm_per_generation",
        confirm_per_generation,
        "must be at least 1",
    )?;
    if confirm_per_generation > population {
        return Err(err(
            &file,
            "budget.confirm_per_generation",
            confirm_per_generation,
            &format!("must be 1 to the population ({population})"),
        ));
    }
    let slice_points = b.slice_points.unwrap_or(5);
    if slice_points == 1 || slice_points > MAX_SLICE_POINTS {
        return Err(err(
            &file,
            "budget.slice_points",
            slice_points,
            &format!("must be 0 (no slices) or 2 to {MAX_SLICE_POINTS} points a slice"),
        ));
    }
    let budget = Budget {
        evaluations: b.evaluations,
        screen_trajectories: b.screen_trajectories,
        confirm_trajectories: b.confirm_trajectories,
        confirm_per_generation,
        population,
        slice_points,
    };

    let mut variables: Vec<Variable> = Vec::with_capacity(n);
    for (i, v) in f.variable.iter().enumerate() {
        let field = format!("variable[{i}]");
        let bad_index =
            v.path.contains('[') && v.path.rsplit('.').next().and_then(indexed).is_none();
        if v.path.is_empty() || v.path.split('.').any(str::is_empty) || bad_index {
            return Err(err(
                &file,
                &format!("{field}.path"),
                format!("\"{}\"", v.path),
                "must be a dotted scenario path such as \"aerostat.sails.span_m\" (its last part may index an array: \"tether.anchor_m[0]\")",
            ));
        }
        crate::study::file::refuse_tool_field(&v.path).map_err(|why| {
            err(
                &file,
                &format!("{field}.path"),
                format!("\"{}\"", v.path),
                &why,
            )
        })?;
        if variables.iter().any(|w| w.path == v.path) {
            return Err(err(
                &file,
                &format!("{field}.path"),
                format!("\"{}\"", v.path),
                "names a field another variable already sets",
            ));
        }
        let at = number_at(&base, &v.path);
        if at.is_none() && table_at(&base, &v.path) {
            return Err(err(
                &file,
                &format!("{field}.path"),
                format!("\"{}\"", v.path),
                "names a table; a variable sets one numeric field",
            ));
        }
        let domain = match (v.min, v.max, &v.values) {
            (Some(lo), Some(hi), None) => {
                if !(lo.is_finite() && hi.is_finite() && lo < hi && (hi - lo).is_finite()) {
                    return Err(err(
                        &file,
                        &format!("{field}.min"),
                        format!("{} (max {})", crate::input::number(lo), crate::input::number(hi)),
                        "bounds must be finite with min < max, and max - min finite",
                    ));
                }
                if v.integer {
                    if lo.fract() != 0.0 || hi.fract() != 0.0 {
                        return Err(err(
                            &file,
                            &format!("{field}.min"),
                            format!("{} (max {})", crate::input::number(lo), crate::input::number(hi)),
                            "an integer variable's bounds must be whole numbers",
                        ));
                    }
                    Domain::Integer {
                        lo: lo as i64,
                        hi: hi as i64,
                    }
                } else {
                    Domain::Continuous { lo, hi }
                }
            }
            (None, None, Some(values)) => {
                if values.len() < 2 || values.iter().any(|x| !x.is_finite()) {
                    return Err(err(
                        &file,
                        &format!("{field}.values"),
                        format!("{values:?}"),
                        "a choice needs at least two finite values",
                    ));
                }
                let mut sorted = values.clone();
                sorted.sort_by(f64::total_cmp);
                sorted.dedup();
                if sorted.len() != values.len() {
                    return Err(err(
                        &file,
                        &format!("{field}.values"),
                        format!("{values:?}"),
                        "values must differ",
                    ));
                }
                Domain::Choice(sorted)
            }
            _ => {
                return Err(err(
                    &file,
                    &field,
                    v.path.clone(),
                    "give `min` and `max` (with `integer = true` for whole numbers), or `values` for a choice",
                ))
            }
        };
        variables.push(Variable {
            name: v
                .name
                .clone()
                .unwrap_or_else(|| v.path.rsplit('.').next().unwrap_or(&v.path).to_string()),
            path: v.path.clone(),
            domain,
            base: at.map(|a| a.0),
            integer_field: at.is_some_and(|a| a.1),
        });
    }
    for (i, v) in variables.iter().enumerate() {
        if v.name.is_empty()
            || v.name.chars().count() > MAX_VARIABLE_NAME
            || v.name.chars().any(char::is_control)
        {
            return Err(err(
                &file,
                &format!("variable[{i}].name"),
                format!("\"{}\"", v.name),
                &format!("must be 1 to {MAX_VARIABLE_NAME} characters without control characters (it names the slice's figure)"),
            ));
        }
        if variables[..i].iter().any(|w| w.name == v.name) {
            return Err(err(
                &file,
                &format!("variable[{i}].name"),
                format!("\"{}\"", v.name),
                "names another variable; give each a name of its own",
            ));
        }
    }

    let gates = crate::scenario::parse_gates(&file, &f.require.gates, require, |g| {
        match g.case {
        Some(_) => Err(format!(
            "requirement `{}`: the optimisation's gates apply to its optimum; give them without `case:NAME:`",
            g.text
        )),
        None => Ok(()),
    }
    })?;
    let problem = Problem {
        name,
        description: f.description,
        file: path.to_path_buf(),
        base,
        base_dir,
        variables,
        objective,
        constraints,
        pareto,
        budget,
        seed: f.seed.unwrap_or(1),
        gates,
    };
    // The slices fly each variable's points and the optimum's value, within
    // the budget of designs.
    let sp = problem.budget.slice_points;
    let slices: usize = if sp == 0 {
        0
    } else {
        problem
            .variables
            .iter()
            .map(|v| v.spread(sp as usize).len() + 1)
            .sum()
    };
    if slices > problem.budget.evaluations as usize {
        return Err(err(
            &file,
            "budget.slice_points",
            sp,
            &format!(
                "the slices would fly up to {slices} designs (each variable's points and the optimum's value), more than the budget's {} evaluations; give fewer points, or 0 for none",
                problem.budget.evaluations
            ),
        ));
    }
    // Every bound of every variable and points between them, the others at
    // the base design's values, give valid scenarios: a value a field
    // cannot take (or one that breaks a rule between fields, such as a
    // control period that must be a whole number of steps) is refused now,
    // with the field's own message, not after designs have flown.
    let start = problem.start();
    for (i, v) in problem.variables.iter().enumerate() {
        for u in (0..=INTERIOR_CHECKS).map(|k| k as f64 / INTERIOR_CHECKS as f64) {
            let mut values = start.clone();
            values[i] = v.value(u);
            problem
                .scenario(&values, problem.budget.screen_trajectories)
                .map_err(|e| {
                    err(
                        &file,
                        &format!("variable[{i}]"),
                        format!("{} = {}", v.path, values[i]),
                        &format!(
                            "every value from min to max must give a valid scenario (a field tied to another one, such as mission.step_s to mission.control_period_s, can be varied only through `values` that keep the rule): {e}"
                        ),
                    )
                })?;
        }
    }
    Ok(problem)
}

impl Problem {
    /// The base design's values (the middle of a variable's domain where
    /// the base scenario does not set it or sets it outside the bounds).
    pub fn start(&self) -> Vec<f64> {
        self.variables
            .iter()
            .map(|v| {
                let mid = v.value(0.5);
                match (v.base, &v.domain) {
                    (Some(b), Domain::Continuous { lo, hi }) if (*lo..=*hi).contains(&b) => b,
                    (Some(b), Domain::Integer { lo, hi })
                        if b.fract() == 0.0 && (*lo as f64..=*hi as f64).contains(&b) =>
                    {
                        b
                    }
                    (Some(b), Domain::Choice(c)) if c.contains(&b) => b,
                    _ => mid,
                }
            })
            .collect()
    }

    /// Where the base scenario does not give the base design in full, what
    /// stood in for it: "span: not set by the base scenario, 2.5 (the middle
    /// of its range) used; q: 3.0 in the base scenario, outside 0.1 .. 2,
    /// 1.05 used". `None` where it gives every value.
    pub fn base_note(&self) -> Option<String> {
        let notes: Vec<String> = self
            .variables
            .iter()
            .zip(self.start())
            .filter(|(v, s)| v.base != Some(*s))
            .map(|(v, s)| match v.base {
                None => format!(
                    "{}: not set by the base scenario, {s} (the middle of its range) used",
                    v.name
                ),
                Some(b) => format!(
                    "{}: {b} in the base scenario, outside its domain, {s} (the middle of its range) used",
                    v.name
                ),
            })
            .collect();
        (!notes.is_empty()).then(|| notes.join("; "))
    }

    /// Whether the base scenario's own design lies in the domain (it is
    /// then the design the optimum is compared with as it stands).
    pub fn base_in_domain(&self) -> bool {
        self.variables
            .iter()
            .zip(self.start())
            .all(|(v, s)| v.base == Some(s))
    }

    /// The scenario of the design `values` at `trajectories`: its text
    /// (which reproduces it alone) and the run it validates into.
    pub fn scenario(&self, values: &[f64], trajectories: u32) -> Result<(String, Run)> {
        let mut t = self.base.clone();
        let mut settings = Vec::with_capacity(values.len());
        for (v, &x) in self.variables.iter().zip(values) {
            let value = if v.integer_field && x.fract() == 0.0 {
                toml::Value::Integer(x as i64)
            } else {
                toml::Value::Float(x)
            };
            set_number(&mut t, &v.path, value)
                .map_err(|m| err(&self.file.display().to_string(), &v.name, &v.path, &m))?;
            settings.push(format!("{} = {}", v.path, x));
        }
        let base_name = self
            .base
            .get("name")
            .and_then(|v| v.as_str())
            .unwrap_or("design");
        t.insert(
            "name".into(),
            toml::Value::String(format!("{base_name}-{}", self.name)),
        );
        // The optimisation's own description, not the base scenario's: the
        // optimisation may fly the base in another climate or mission.
        let about = if self.description.is_empty() {
            String::new()
        } else {
            format!(" ({})", self.description.trim_end_matches('.'))
        };
        t.insert(
            "description".into(),
            toml::Value::String(format!(
                "A design of optimisation {}{about}: {}.",
                self.name,
                settings.join(", ")
            )),
        );
        for (path, value) in [
            (
                "monte_carlo.trajectories",
                toml::Value::Integer(trajectories as i64),
            ),
            (
                "monte_carlo.seed",
                crate::scenario::file::seed_value(self.seed),
            ),
        ] {
            crate::study::file::apply(&mut t, path, &value, false)
                .map_err(|m| err(&self.file.display().to_string(), path, "", &m))?;
        }
        let text = toml::to_string(&t).map_err(|e| {
            err(
                &self.file.display().to_string(),
                "design",
                format!("{values:?}"),
                &e.to_string(),
            )
        })?;
        let label = format!("{} (design {values:?})", self.file.display());
        let run = scenario::from_str(&text, &label, &self.base_dir, &Overrides::default())?;
        Ok((text, run))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn var(domain: Domain) -> Variable {
        Variable {
            name: "x".into(),
            path: "a.x".into(),
            domain,
            base: None,
            integer_field: false,
        }
    }

    #[test]
    fn values_reflect_at_the_bounds_and_round_for_integers_and_choices() {
        let c = var(Domain::Continuous { lo: 2.0, hi: 4.0 });
        assert_eq!(c.value(0.25), 2.5);
        assert_eq!(c.value(1.25), c.value(0.75));
        assert_eq!(c.value(-0.25), c.value(0.25));
        assert_eq!(c.unit(3.0), 0.5);
        let i = var(Domain::Integer { lo: 1, hi: 3 });
        assert_eq!(i.value(0.0), 1.0);
        assert_eq!(i.value(0.74), 2.0);
        assert_eq!(i.value(1.0), 3.0);
        let k = var(Domain::Choice(vec![0.5, 1.0, 2.0]));
        assert_eq!(k.value(0.0), 0.5);
        assert_eq!(k.value(0.5), 1.0);
        assert_eq!(k.value(1.0), 2.0);
        assert_eq!(k.value(k.unit(2.0)), 2.0);
        assert_eq!(k.spread(5), vec![0.5, 1.0, 2.0]);
        assert_eq!(c.spread(3), vec![2.0, 3.0, 4.0]);
    }

    #[test]
    fn constraints_are_judged_on_the_hard_end_of_their_interval() {
        let judged = |t: &str| {
            let (g, on) = on_interval(&gates::parse(t).unwrap());
            (g.key, on)
        };
        assert_eq!(judged("success.p >= 0.9"), ("success.ci95.lo".into(), true));
        assert_eq!(
            judged("energy_j.p50 <= 150 kJ"),
            ("metrics.energy_j.p50_ci95.hi".into(), true)
        );
        assert_eq!(
            judged("success.ci95.lo >= 0.9"),
            ("success.ci95.lo".into(), true)
        );
        assert_eq!(
            judged("energy_j.p90 <= 150 kJ"),
            ("metrics.energy_j.p90".into(), false)
        );
        assert_eq!(
            judged("wind_limit_mps.p90 >= 6"),
            ("wind_limit_mps.p90_ci95.lo".into(), true)
        );
    }
}
