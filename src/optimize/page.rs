//! An optimisation's folder: `evaluations.csv`, `optimum.toml`,
//! `summary.json`, `summary.md`, `index.html` and its figures (the
//! convergence, one slice per variable through the optimum, and the
//! Pareto set where the file names two objectives).

use super::file::{Goal, Objective, Problem};
use super::{Evaluation, Stage};
use crate::error::{Error, Result};
use crate::optimize::objective::ObjectiveContrast;
use crate::report::figures::toolkit::{
    key, padded, span, svg, Glyph, Plot, BLUE, FONT, GREEN, GREY, ORANGE, RED_,
};
use crate::report::html::{escape, number};
use crate::report::write_atomic;
use crate::study::contrast::Contrast;
use crate::summary::gates::Verdict;
use plotters::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The base design at both counts.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Base {
    pub screen: Evaluation,
    pub confirm: Evaluation,
    /// Whether the base scenario's own values lie in the bounds (else the
    /// middle of a variable's range stood in for them).
    pub in_domain: bool,
    /// What stood in for the values the base scenario does not give.
    #[serde(default)]
    pub note: Option<String>,
}

/// The optimum: its confirmation, its gates, and its paired contrast with
/// the base design at the confirmation count.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Optimum {
    /// Its confirmation, and its screening evaluation (the search's view
    /// of it, biased upwards as the best of many noisy screens).
    pub evaluation: Evaluation,
    pub screen: Evaluation,
    pub gates: Vec<Verdict>,
    pub contrast: Contrast,
    /// The objective's own difference, optimum against base, where the
    /// objective is a statistic of the trajectories.
    #[serde(default)]
    pub objective: Option<ObjectiveContrast>,
    #[serde(skip)]
    pub scenario: String,
}

/// The state after the base design and after each generation.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Progress {
    /// Designs screened so far, the base included.
    pub screened: usize,
    pub confirmed: usize,
    /// Trajectories of every evaluation so far.
    pub trajectories: u64,
    /// The incumbent's objective (confirmed feasible), if any.
    pub best: Option<f64>,
    pub best_folder: Option<String>,
}

/// One slice through the optimum: the folders of its points.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Slice {
    pub variable: String,
    pub folders: Vec<String>,
}

/// What the optimisation found, for the files.
pub struct Found {
    pub base: Base,
    pub optimum: Option<Optimum>,
    pub convergence: Vec<Progress>,
    pub slices: Vec<Slice>,
    pub evaluations: Vec<Evaluation>,
    pub generations: usize,
    pub ended: String,
}

/// `summary.json`.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Summary {
    pub optimisation: String,
    pub description: String,
    pub file: String,
    pub method: Method,
    pub objective: ObjectiveSummary,
    pub constraints: Vec<ConstraintSummary>,
    pub variables: Vec<VariableSummary>,
    pub budget: BudgetSummary,
    pub spent: Spent,
    pub base: Base,
    pub optimum: Option<Optimum>,
    pub pareto: Option<Pareto>,
    pub convergence: Vec<Progress>,
    pub slices: Vec<Slice>,
    /// The result in one sentence.
    pub headline: String,
    pub skysail_version: String,
    pub command_line: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Method {
    pub name: String,
    pub population: u32,
    /// First step, as a fraction of each variable's range.
    pub first_step: f64,
    pub seed: u64,
    /// Every design flies this seed: common random numbers.
    pub common_random_numbers: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ObjectiveSummary {
    pub key: String,
    pub goal: Goal,
    pub interval: Option<String>,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ConstraintSummary {
    pub gate: String,
    pub judged_key: String,
    pub on_interval: bool,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct VariableSummary {
    pub name: String,
    pub path: String,
    pub domain: String,
    pub base: Option<f64>,
    /// The unit of its values (empty: a number without one).
    #[serde(default)]
    pub unit: String,
    /// Where the optimum lies within `BOUND_SHARE` of the variable's range
    /// from a bound: which bound, in words.
    #[serde(default)]
    pub optimum_at_bound: Option<String>,
    /// The stretch of its slice over which the objective is no worse than
    /// the optimum's confirmed interval, and the digits it supports
    /// (`optimize::flat`); absent without a slice.
    #[serde(default)]
    pub flat: Option<super::flat::Flat>,
}

/// Share of a variable's range within which an optimum counts as at its
/// bound: the search would go further if it could.
pub const BOUND_SHARE: f64 = 0.05;

/// The unit of a scenario field by its name's suffix (`span_m`: m), and
/// the control weight q's.
pub fn unit_of(path: &str) -> &'static str {
    let last = path.rsplit('.').next().unwrap_or(path);
    // An element of an array field has the field's unit: `anchor_m[0]`.
    let last = last.split('[').next().unwrap_or(last);
    for (suffix, unit) in [
        ("_mps", "m/s"),
        ("_deg", "deg"),
        ("_kg", "kg"),
        ("_n", "N"),
        ("_m", "m"),
        ("_s", "s"),
        ("_j", "J"),
    ] {
        if last.ends_with(suffix) {
            return unit;
        }
    }
    if last == "q" {
        "m^2 s/J"
    } else {
        ""
    }
}

/// Where `x` lies within `BOUND_SHARE` of a bound of `domain`, in words.
fn at_bound(v: &super::file::Variable, x: f64) -> Option<String> {
    let (lo, hi) = match &v.domain {
        super::file::Domain::Continuous { lo, hi } => (*lo, *hi),
        super::file::Domain::Integer { lo, hi } => (*lo as f64, *hi as f64),
        super::file::Domain::Choice(_) => return None,
    };
    let unit = unit_of(&v.path);
    let unit = if unit.is_empty() {
        String::new()
    } else {
        format!(" {unit}")
    };
    let share = (x - lo) / (hi - lo);
    if share >= 1.0 - BOUND_SHARE {
        Some(format!("at its upper bound ({}{unit})", number(hi)))
    } else if share <= BOUND_SHARE {
        Some(format!("at its lower bound ({}{unit})", number(lo)))
    } else {
        None
    }
}

/// An optimum's value in the design table: at the digits its flat range
/// supports, with the range, or in full where no slice gives one.
fn optimum_cell(x: f64, v: &VariableSummary, unit: &str) -> String {
    match &v.flat {
        Some(f) => f.text.clone(),
        None => format!("{}{unit} (no slice: no flat range)", number(x)),
    }
}

/// What a flat range is, under the design table.
const FLAT_MEANS: &str = "Each optimum value is written to the digit its flat range supports: the stretch of its slice (screening count, the optimum's seeds, read as a paired shift from the slice's point at the optimum) over which the objective is no worse than the worse end of the optimum's confirmed 95 % interval (its low end when maximising) and every constraint holds at its point estimate. Anywhere in a wide flat range serves about as well: a weak preference of the search, not a finding (docs/optimize.md).";

/// What a bound-held optimum means, for the page and `summary.md`.
const AT_BOUND_MEANS: &str = "the optimum is the bound: widen the range, or add the cost the model leaves out (for example, a longer engine arm weighs and drags nothing in the model; docs/optimize.md)";

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct BudgetSummary {
    pub evaluations: u32,
    pub screen_trajectories: u32,
    pub confirm_trajectories: u32,
    pub confirm_per_generation: u32,
    pub slice_points: u32,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Spent {
    /// Designs screened, the base included.
    pub screened: usize,
    /// Confirmations, the base's included.
    pub confirmed: usize,
    /// Slice points beyond designs already flown.
    pub slice_points: usize,
    pub generations: usize,
    /// Trajectories of every evaluation, the optimum's report run aside.
    pub trajectories: u64,
    pub ended: String,
}

#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct Pareto {
    pub objectives: [String; 2],
    pub goals: [Goal; 2],
    /// Folders of the screened designs no other screened design (feasible
    /// at its point estimates) beats in both objectives.
    pub front: Vec<String>,
}

/// A quantity's label, the factor to its display unit and the unit.
pub fn display(key: &str) -> (String, f64, &'static str) {
    let (factor, unit) =
        if key.starts_with("success.") || key.ends_with("_frac") || key.contains("_frac.") {
            (100.0, "%")
        } else if key.contains("energy_per_km_j") {
            (1e-3, "kJ/km")
        } else if key.contains("_j.") || key.ends_with("_j") {
            (1e-3, "kJ")
        } else if key.contains("_mps") {
            (1.0, "m/s")
        } else if key.contains("_n.") {
            (1.0, "N")
        } else if key.contains("_deg") {
            (1.0, "deg")
        } else if key.contains("_s.") || key == "wall_s" {
            (1.0, "s")
        } else if key.contains("_m.") {
            (1.0, "m")
        } else {
            (1.0, "")
        };
    // The short forms a gate accepts.
    let short = [
        ("metrics.", ""),
        ("metrics_flown.", "flown."),
        ("metrics_tether.", "tether."),
        ("metrics_vertical.", "vertical."),
    ]
    .iter()
    .find_map(|(long, short)| key.strip_prefix(long).map(|rest| format!("{short}{rest}")))
    .unwrap_or_else(|| key.to_string());
    (words(&short), factor, unit)
}

/// A summary key in words: `wind_limit_mps.p90` "highest mean wind at 90 %
/// success", `energy_j.p50` "median energy (completed)", `success.ci95.lo`
/// "mission success, lower end of its 95 % interval"; a key it does not
/// know keeps its name.
pub fn words(key: &str) -> String {
    let parts: Vec<&str> = key.split('.').collect();
    let (set, parts) = match parts.as_slice() {
        ["flown", rest @ ..] => (" (flown to the end)", rest.to_vec()),
        ["tether", rest @ ..] | ["vertical", rest @ ..] => (" (all trajectories)", rest.to_vec()),
        rest => (" (completed)", rest.to_vec()),
    };
    let end = |e: &str| match e {
        "lo" => ", lower end of its 95 % interval",
        "hi" => ", upper end of its 95 % interval",
        "half" => ", half-width of its 95 % interval",
        _ => "",
    };
    let stat = |s: &str| -> Option<String> {
        Some(match s {
            "mean" => "mean".into(),
            "min" => "least".into(),
            "max" => "greatest".into(),
            "p50" => "median".into(),
            _ => format!("{}th percentile", s.strip_prefix('p')?.parse::<u32>().ok()?),
        })
    };
    let metric = |m: &str| {
        let m = m
            .trim_end_matches("_frac")
            .trim_end_matches("_mps")
            .trim_end_matches("_j")
            .trim_end_matches("_m")
            .trim_end_matches("_n")
            .trim_end_matches("_s");
        m.replace('_', " ").replace("rms", "RMS")
    };
    match parts.as_slice() {
        ["success", "p"] => "mission success".into(),
        ["success", "ci95", e] => format!("mission success{}", end(e)),
        ["wind_limit_mps", level, rest @ ..] => {
            let (side, pct) = match level.trim_end_matches("_ci95") {
                "p90" => ("highest", 90),
                "p50" => ("highest", 50),
                "min_p90" => ("lowest", 90),
                "min_p50" => ("lowest", 50),
                _ => return key.to_string(),
            };
            format!(
                "{side} mean wind at {pct} % success{}",
                rest.first().map_or("", |e| end(e))
            )
        }
        [m, s, rest @ ..] => match stat(s.trim_end_matches("_ci95")) {
            Some(st) => format!(
                "{st} {}{set}{}",
                metric(m),
                rest.first().map_or("", |e| end(e))
            ),
            None => key.to_string(),
        },
        _ => key.to_string(),
    }
}

fn with_unit(value: f64, key: &str) -> String {
    let (_, f, u) = display(key);
    if u.is_empty() {
        number(value * f)
    } else {
        format!("{} {u}", number(value * f))
    }
}

/// The objective's own difference in words: "The objective, `energy_j.p50`:
/// 81.2 kJ for the optimum against 95.0 kJ for the base design, a
/// difference of -13.8 kJ (-16.0 .. -11.1; percentile bootstrap of 1000
/// paired resamples)."
pub fn objective_difference_text(d: &ObjectiveContrast) -> String {
    let (label, f, u) = display(&d.key);
    let u = if u.is_empty() {
        String::new()
    } else {
        format!(" {u}")
    };
    let interval = if d.ci95[0].is_finite() {
        format!(
            "{} .. {}; percentile bootstrap of {} {} resamples",
            number(d.ci95[0] * f),
            number(d.ci95[1] * f),
            d.resamples,
            if d.paired { "paired" } else { "unpaired" }
        )
    } else {
        format!(
            "no interval: more than 5 % of {} resamples gave no value",
            d.resamples
        )
    };
    format!(
        "The objective itself, `{label}`: {}{u} for the optimum against {}{u} for the base design, a difference of {}{}{u} ({interval}).",
        number(d.b * f),
        number(d.a * f),
        if d.difference >= 0.0 { "+" } else { "" },
        number(d.difference * f),
    )
}

/// The objective of `e` in words: "7.72 m/s (7.45 .. 7.99)".
pub fn objective_text(p: &Problem, e: &Evaluation) -> String {
    let key = &p.objective.key;
    let (label, f, u) = display(key);
    match (e.objective, e.objective_ci95, &e.objective_note) {
        (Some(v), Some([a, b]), _) => {
            format!(
                "{label} {} {u} ({} .. {})",
                number(v * f),
                number(a * f),
                number(b * f)
            )
        }
        (Some(_), None, Some(note)) => format!("{label} {note}"),
        (Some(v), None, None) => format!("{label} {} {u}", number(v * f)),
        (None, _, note) => format!(
            "{label} none ({})",
            note.clone().unwrap_or_else(|| "no value".into())
        ),
    }
}

/// `value` and its unit, if it has one: "2.5 m".
fn with_space(value: String, unit: &str) -> String {
    if unit.is_empty() {
        value
    } else {
        format!("{value} {unit}")
    }
}

fn design_text(p: &Problem, values: &[f64]) -> String {
    p.variables
        .iter()
        .zip(values)
        .map(|(v, x)| format!("{} = {}", v.name, with_space(number(*x), unit_of(&v.path))))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The optimum's values at the digits their flat ranges support, where
/// the slices give them: "sail span = 2 m, engine arm = 3.4 m".
fn optimum_text(p: &Problem, values: &[f64], flats: &[Option<super::flat::Flat>]) -> String {
    p.variables
        .iter()
        .zip(values)
        .zip(flats)
        .map(|((v, x), f)| {
            let unit = unit_of(&v.path);
            match f {
                Some(f) => format!("{} = {}", v.name, super::flat::at(*x, f.place, unit)),
                None => format!("{} = {}", v.name, with_space(number(*x), unit)),
            }
        })
        .collect::<Vec<_>>()
        .join(", ")
}

/// Each variable's flat range at the optimum, from its slice.
fn flats(p: &Problem, r: &Found) -> Vec<Option<super::flat::Flat>> {
    p.variables
        .iter()
        .enumerate()
        .map(|(i, v)| {
            let o = r.optimum.as_ref()?;
            let sl = r.slices.iter().find(|s| s.variable == v.name)?;
            let points: Vec<&Evaluation> = sl.folders.iter().filter_map(|f| find(r, f)).collect();
            let confirmed = (o.evaluation.objective?, o.evaluation.objective_ci95?);
            o.evaluation.objective_note.is_none().then_some(())?;
            super::flat::flat_range(
                p.objective.goal,
                v,
                i,
                &points,
                o.evaluation.values[i],
                confirmed,
                o.screen.objective?,
                unit_of(&v.path),
            )
        })
        .collect()
}

/// `evaluations.csv`: one row per design and count, in the order the
/// search used them.
fn csv(p: &Problem, r: &Found) -> Result<Vec<u8>> {
    let mut w = csv::Writer::from_writer(Vec::new());
    let mut head: Vec<String> = ["index", "stage", "generation", "folder"]
        .iter()
        .map(|s| s.to_string())
        .collect();
    head.extend(p.variables.iter().map(|v| v.name.clone()));
    head.extend(
        [
            "trajectories",
            "objective",
            "objective_lo",
            "objective_hi",
            "objective_note",
            "success_p",
        ]
        .iter()
        .map(|s| s.to_string()),
    );
    for c in &p.constraints {
        head.push(format!("{} [value]", c.gate.text));
        head.push(format!("{} [judged: {}]", c.gate.text, c.judged.key));
        head.push(format!("{} [holds]", c.gate.text));
    }
    head.push("feasible_on_intervals".into());
    head.push("feasible_at_points".into());
    for o in p.pareto.iter().flatten() {
        head.push(format!("pareto {}", o.key));
    }
    let fail = |e: csv::Error| Error::Report {
        message: format!("evaluations.csv: {e}"),
    };
    w.write_record(&head).map_err(fail)?;
    let opt = |x: Option<f64>| x.map_or(String::new(), |v| format!("{v}"));
    for (i, e) in r.evaluations.iter().enumerate() {
        let mut row = vec![
            i.to_string(),
            e.stage.word().to_string(),
            // A slice point belongs to no generation of the search.
            if e.stage == Stage::Slice {
                String::new()
            } else {
                e.generation.to_string()
            },
            e.folder.clone(),
        ];
        row.extend(e.values.iter().map(|v| format!("{v}")));
        row.push(e.trajectories.to_string());
        row.push(opt(e.objective));
        row.push(opt(e.objective_ci95.map(|c| c[0])));
        row.push(opt(e.objective_ci95.map(|c| c[1])));
        row.push(e.objective_note.clone().unwrap_or_default());
        row.push(format!("{}", e.success_p));
        for c in &e.constraints {
            row.push(opt(c.value));
            row.push(opt(c.judged));
            row.push(c.holds.to_string());
        }
        row.push(e.feasible.to_string());
        row.push(e.feasible_point.to_string());
        row.extend(e.pareto.iter().map(|x| opt(*x)));
        w.write_record(&row).map_err(fail)?;
    }
    w.into_inner().map_err(|e| Error::Report {
        message: format!("evaluations.csv: {e}"),
    })
}

/// The screened designs no other beats in both Pareto objectives, among
/// those whose constraints hold at their point estimates.
fn pareto_front(p: &Problem, r: &Found) -> Option<Pareto> {
    let [a, b] = p.pareto.as_ref()?;
    let screened: Vec<&Evaluation> = r
        .evaluations
        .iter()
        .filter(|e| e.trajectories == p.budget.screen_trajectories && e.feasible_point)
        .collect();
    let oriented = |o: &Objective, v: Option<f64>| {
        v.map_or(f64::NAN, |x| match o.goal {
            Goal::Maximize => x,
            Goal::Minimize => -x,
        })
    };
    let points: Vec<[f64; 2]> = screened
        .iter()
        .map(|e| [oriented(a, e.pareto[0]), oriented(b, e.pareto[1])])
        .collect();
    let mut front: Vec<String> = super::non_dominated(&points)
        .into_iter()
        .map(|i| screened[i].folder.clone())
        .collect();
    front.dedup();
    Some(Pareto {
        objectives: [a.key.clone(), b.key.clone()],
        goals: [a.goal, b.goal],
        front,
    })
}

fn headline(p: &Problem, r: &Found, spent: &Spent, flats: &[Option<super::flat::Flat>]) -> String {
    let effort = format!(
        "{} designs screened at {} trajectories, {} confirmed at {}; {}",
        spent.screened,
        p.budget.screen_trajectories,
        spent.confirmed,
        p.budget.confirm_trajectories,
        spent.ended
    );
    match &r.optimum {
        Some(o) => format!(
            "Optimum {} at {}; the base design ({}) gives {}. {effort}.",
            objective_text(p, &o.evaluation),
            optimum_text(p, &o.evaluation.values, flats),
            design_text(p, &r.base.confirm.values),
            objective_text(p, &r.base.confirm)
                .split_once(' ')
                .map_or(String::new(), |x| x.1.to_string()),
        ),
        None => format!(
            "No design met every constraint on its 95 % interval with a value of {}. {effort}.",
            p.objective.key
        ),
    }
}

/// Writes the optimisation's files into `out` and returns its summary.
pub fn write(p: &Problem, r: &Found, out: &Path) -> Result<Summary> {
    let count = |s: Stage| r.evaluations.iter().filter(|e| e.stage == s).count();
    let spent = Spent {
        screened: count(Stage::Screen) + 1,
        confirmed: count(Stage::Confirm) + 1,
        slice_points: count(Stage::Slice),
        generations: r.generations,
        trajectories: r
            .evaluations
            .iter()
            .map(|e| u64::from(e.trajectories))
            .sum(),
        ended: r.ended.clone(),
    };
    let flats = flats(p, r);
    let s = Summary {
        optimisation: p.name.clone(),
        description: p.description.clone(),
        file: p.file.display().to_string(),
        method: Method {
            name: super::search::METHOD.into(),
            population: p.budget.population,
            first_step: super::search::FIRST_STEP,
            seed: p.seed,
            common_random_numbers: true,
        },
        objective: ObjectiveSummary {
            key: p.objective.key.clone(),
            goal: p.objective.goal,
            interval: p.objective.interval.clone(),
        },
        constraints: p
            .constraints
            .iter()
            .map(|c| ConstraintSummary {
                gate: c.gate.text.clone(),
                judged_key: c.judged.key.clone(),
                on_interval: c.on_interval,
            })
            .collect(),
        variables: p
            .variables
            .iter()
            .enumerate()
            .map(|(i, v)| VariableSummary {
                name: v.name.clone(),
                path: v.path.clone(),
                domain: v.describe(),
                base: v.base,
                unit: unit_of(&v.path).to_string(),
                optimum_at_bound: r
                    .optimum
                    .as_ref()
                    .and_then(|o| at_bound(v, o.evaluation.values[i])),
                flat: flats[i].clone(),
            })
            .collect(),
        budget: BudgetSummary {
            evaluations: p.budget.evaluations,
            screen_trajectories: p.budget.screen_trajectories,
            confirm_trajectories: p.budget.confirm_trajectories,
            confirm_per_generation: p.budget.confirm_per_generation,
            slice_points: p.budget.slice_points,
        },
        headline: headline(p, r, &spent, &flats),
        spent,
        base: r.base.clone(),
        optimum: r.optimum.clone(),
        pareto: pareto_front(p, r),
        convergence: r.convergence.clone(),
        slices: r.slices.clone(),
        skysail_version: env!("CARGO_PKG_VERSION").to_string(),
        command_line: std::env::args().collect::<Vec<_>>().join(" "),
    };
    write_atomic(&out.join("evaluations.csv"), &csv(p, r)?)?;
    if let Some(o) = &r.optimum {
        let text = format!(
            "# The optimum of {} ({}): `skysail run optimum.toml` flies it again.\n{}",
            p.name,
            design_text(p, &o.evaluation.values),
            o.scenario
        );
        write_atomic(&out.join("optimum.toml"), text.as_bytes())?;
    }
    write_atomic(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&s)
            .expect("serialises")
            .as_bytes(),
    )?;
    write_atomic(&out.join("summary.md"), markdown(p, &s, "").as_bytes())?;
    let fail = |name: &str, e: Box<dyn std::error::Error>| Error::Report {
        message: format!("rendering {name} failed: {e}"),
    };
    let mut figures: Vec<(String, String)> = Vec::new();
    let text = convergence(p, r).map_err(|e| fail("convergence.svg", e))?;
    write_atomic(&out.join("convergence.svg"), text.as_bytes())?;
    figures.push((
        "convergence.svg".into(),
        format!(
            "The best design confirmed feasible so far ({} at {} trajectories, 95 % interval as bars) against the designs screened and against the trajectories flown; grey dots: every screened design's value at {} trajectories, red where a constraint fails at its point estimate.",
            words(&p.objective.key), p.budget.confirm_trajectories, p.budget.screen_trajectories
        ),
    ));
    for (i, sl) in r.slices.iter().enumerate() {
        let name = format!(
            "slice-{}.svg",
            crate::report::files::safe_chars(&sl.variable)
        );
        let text = slice(p, r, i).map_err(|e| fail(&name, e))?;
        write_atomic(&out.join(&name), text.as_bytes())?;
        figures.push((
            name,
            format!(
                "Through the optimum along {} (the other variables held at the optimum): screening estimates at {} trajectories, the objective and each constraint's quantity with its 95 % interval; dashed: the constraint's threshold; dotted: the optimum's value. A constraint is judged on the hard end of its 95 % interval at {} trajectories, not on these points, so where a curve crosses its threshold here is not where the search drew the line.",
                sl.variable, p.budget.screen_trajectories, p.budget.confirm_trajectories
            ),
        ));
    }
    if let Some(par) = &s.pareto {
        let text = pareto(p, r, par).map_err(|e| fail("pareto.svg", e))?;
        write_atomic(&out.join("pareto.svg"), text.as_bytes())?;
        figures.push((
            "pareto.svg".into(),
            format!(
                "{} against {} for every screened design at {} trajectories (grey: a constraint fails at its point estimate); ringed and joined: the designs no other feasible one beats in both.",
                par.objectives[1], par.objectives[0], p.budget.screen_trajectories
            ),
        ));
    }
    write_atomic(&out.join("index.html"), html(p, &s, &figures).as_bytes())?;
    Ok(s)
}

fn verdict_rows(p: &Problem, e: &Evaluation) -> Vec<String> {
    e.constraints
        .iter()
        .zip(&p.constraints)
        .map(|(j, c)| {
            let value = j.value.map_or("none".into(), |v| with_unit(v, &c.gate.key));
            let verdict = if j.holds { "holds" } else { "fails" };
            if c.on_interval && c.judged.key != c.gate.key {
                let end = if c.judged.key.ends_with(".lo") {
                    "low"
                } else {
                    "high"
                };
                format!(
                    "{value}, {end} end of its 95 % interval {}: {verdict}",
                    j.judged
                        .map_or("none".into(), |v| with_unit(v, &c.judged.key))
                )
            } else if c.on_interval {
                format!("{value}: {verdict}")
            } else {
                format!("{value} (no interval; the point estimate is judged): {verdict}")
            }
        })
        .collect()
}

/// `summary.md`, its links prefixed with `prefix`.
pub fn markdown(p: &Problem, s: &Summary, prefix: &str) -> String {
    let mut m = format!("## Optimisation {}\n\n{}\n\n", s.optimisation, s.headline);
    m += &format!(
        "Objective: {} `{}`; constraints judged on the hard end of their 95 % intervals. Every design flies seed {} (common random numbers).\n\n",
        s.objective.goal.word(),
        s.objective.key,
        s.method.seed
    );
    if let Some(n) = &s.base.note {
        m += &format!("The base scenario does not give the whole base design: {n}.\n\n");
    }
    m += "| | base design | optimum (flat range) |\n|---|---|---|\n";
    let opt = s.optimum.as_ref().map(|o| &o.evaluation);
    for (i, (v, vs)) in p.variables.iter().zip(&s.variables).enumerate() {
        let unit = if vs.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", vs.unit)
        };
        m += &format!(
            "| {} | {}{unit} | {}{} |\n",
            v.name,
            number(s.base.confirm.values[i]),
            opt.map_or("-".into(), |o| optimum_cell(o.values[i], vs, &unit)),
            vs.optimum_at_bound
                .as_ref()
                .map_or(String::new(), |b| format!(" (**{b}**: {AT_BOUND_MEANS})"))
        );
    }
    m += &format!(
        "| objective | {} | {} |\n",
        objective_text(p, &s.base.confirm),
        opt.map_or("-".into(), |o| objective_text(p, o))
    );
    for (k, c) in p.constraints.iter().enumerate() {
        let cell = |e: &Evaluation| verdict_rows(p, e)[k].clone();
        m += &format!(
            "| `{}` | {} | {} |\n",
            c.gate.text,
            cell(&s.base.confirm),
            opt.map_or("-".into(), cell)
        );
    }
    if s.variables.iter().any(|v| v.flat.is_some()) {
        m += &format!("\n{FLAT_MEANS}\n");
    }
    if let Some(o) = &s.optimum {
        m += &format!("\nPaired, optimum against base: {}\n", o.contrast.verdict);
        if let Some(d) = &o.objective {
            m += &format!("\n{}\n", objective_difference_text(d));
        }
        if !o.gates.is_empty() {
            m += "\nRequirements on the optimum:\n\n";
            for v in &o.gates {
                m += &format!("- {}\n", crate::summary::gates::describe(v));
            }
        }
    }
    m += &format!(
        "\nFiles: [page]({prefix}index.html), [evaluations.csv]({prefix}evaluations.csv), [summary.json]({prefix}summary.json){}\n",
        if s.optimum.is_some() {
            format!(", [optimum.toml]({prefix}optimum.toml), [the optimum's run]({prefix}optimum/index.html)")
        } else {
            String::new()
        }
    );
    m
}

fn html(p: &Problem, s: &Summary, figures: &[(String, String)]) -> String {
    let mut h = String::from("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    h += &format!(
        "<title>skysail optimisation: {}</title>\n",
        escape(&s.optimisation)
    );
    h += "<style>.warn{color:#a30}body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}th{background:#eef}td.l,th.l{text-align:left}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555}</style>\n</head>\n<body>\n";
    h += &format!(
        "<h1>Optimisation: {}</h1>\n<p>{}</p>\n<p id=\"headline\"><b>{}</b></p>\n",
        escape(&s.optimisation),
        escape(&s.description),
        escape(&s.headline)
    );
    h += &format!(
        "<p>Method: {}, {} candidates a generation, first step {} of each range, seed {}. Every design flies the scenario's seed {} (common random numbers); candidates are screened at {} trajectories and the {} most promising of a generation confirmed at {}, where a design is feasible only when each constraint holds on the hard end of its 95 % interval (docs/optimize.md).</p>\n",
        escape(&s.method.name),
        s.method.population,
        s.method.first_step,
        s.method.seed,
        p.seed,
        s.budget.screen_trajectories,
        s.budget.confirm_per_generation,
        s.budget.confirm_trajectories
    );
    if let Some(n) = &s.base.note {
        h += &format!(
            "<p class=\"warn\" id=\"base-note\">The base scenario does not give the whole base design: {}.</p>\n",
            escape(n)
        );
    }
    h += "<table>\n<thead><tr><th class=\"l\"></th><th class=\"l\">domain</th><th>base design</th><th>optimum (flat range)</th></tr></thead>\n<tbody>\n";
    let opt = s.optimum.as_ref().map(|o| &o.evaluation);
    for (i, v) in s.variables.iter().enumerate() {
        let unit = if v.unit.is_empty() {
            String::new()
        } else {
            format!(" {}", v.unit)
        };
        h += &format!(
            "<tr><td class=\"l\">{} (<code>{}</code>)</td><td class=\"l\">{}</td><td>{}{unit}</td><td>{}{}</td></tr>\n",
            escape(&v.name),
            escape(&v.path),
            escape(&v.domain),
            number(s.base.confirm.values[i]),
            escape(&opt.map_or("-".into(), |o| optimum_cell(o.values[i], v, &unit))),
            v.optimum_at_bound.as_ref().map_or(String::new(), |b| format!(
                "<br/><strong class=\"warn\" id=\"bound-{i}\">{}</strong>: {}",
                escape(b),
                escape(AT_BOUND_MEANS)
            ))
        );
    }
    h += &format!(
        "<tr><td class=\"l\">objective: {} <code>{}</code></td><td class=\"l\">95 % interval</td><td>{}</td><td>{}</td></tr>\n",
        s.objective.goal.word(),
        escape(&s.objective.key),
        escape(&objective_text(p, &s.base.confirm)),
        escape(&opt.map_or("-".into(), |o| objective_text(p, o)))
    );
    for (k, c) in s.constraints.iter().enumerate() {
        let cell = |e: &Evaluation| verdict_rows(p, e)[k].clone();
        h += &format!(
            "<tr><td class=\"l\">constraint <code>{}</code></td><td class=\"l\">judged by <code>{}</code></td><td class=\"l\">{}</td><td class=\"l\">{}</td></tr>\n",
            escape(&c.gate),
            escape(&c.judged_key),
            escape(&cell(&s.base.confirm)),
            escape(&opt.map_or("-".into(), cell))
        );
    }
    h += &format!(
        "<tr><td class=\"l\">mission success</td><td class=\"l\">over all trajectories</td><td>{} %</td><td>{}</td></tr>\n</tbody>\n</table>\n",
        number(100.0 * s.base.confirm.success_p),
        opt.map_or("-".into(), |o| format!("{} %", number(100.0 * o.success_p)))
    );
    if s.variables.iter().any(|v| v.flat.is_some()) {
        h += &format!("<p id=\"flat\">{}</p>\n", escape(FLAT_MEANS));
    }
    if let Some(o) = &s.optimum {
        h += &format!(
            "<h2>Optimum against the base design</h2>\n<p id=\"objective-difference\">{}</p>\n<p id=\"verdict\">{}</p>\n<p>Both at {} trajectories with the same seed: {}. <a href=\"optimum/index.html\">The optimum's run</a>, <a href=\"optimum.toml\">optimum.toml</a> (a scenario that flies it again).</p>\n",
            escape(
                &o.objective
                    .as_ref()
                    .map(objective_difference_text)
                    .unwrap_or_else(|| "The objective is not a statistic of the trajectories; its two values stand in the table above.".into())
            ),
            escape(&o.contrast.verdict),
            s.budget.confirm_trajectories,
            if o.contrast.paired {
                "paired differences, success by McNemar's test"
            } else {
                "unpaired"
            }
        );
        if !o.gates.is_empty() {
            let failed = o.gates.iter().filter(|v| !v.pass).count();
            h += &format!(
                "<h2>Requirements on the optimum</h2>\n<p id=\"gates\" data-failed=\"{failed}\">{}</p>\n<ul>\n",
                if failed == 0 {
                    format!("All {} requirements passed.", o.gates.len())
                } else {
                    format!("{failed} of {} requirements failed.", o.gates.len())
                }
            );
            for v in &o.gates {
                h += &format!("<li>{}</li>\n", escape(&crate::summary::gates::describe(v)));
            }
            h += "</ul>\n";
        }
    }
    for (name, caption) in figures {
        h += &format!(
            "<figure><img src=\"{name}\" alt=\"{c}\"/><figcaption>{c}</figcaption></figure>\n",
            c = escape(caption)
        );
    }
    h += &format!(
        "<h2>Effort</h2>\n<p>{} designs screened, {} confirmed, {} slice points, {} generations, {} trajectories in all; {}. Every evaluation: <a href=\"evaluations.csv\">evaluations.csv</a> (its folder under <code>evaluations/</code>); <a href=\"summary.json\">summary.json</a>.</p>\n",
        s.spent.screened,
        s.spent.confirmed,
        s.spent.slice_points,
        s.spent.generations,
        s.spent.trajectories,
        escape(&s.spent.ended)
    );
    h += &format!(
        "<h2>Provenance</h2>\n<table>\n<tr><th class=\"l\">skysail version</th><td class=\"l\">{}</td></tr>\n<tr><th class=\"l\">optimisation file</th><td class=\"l\">{}</td></tr>\n<tr><th class=\"l\">command line</th><td class=\"l\">{}</td></tr>\n</table>\n</body>\n</html>\n",
        escape(&s.skysail_version),
        escape(&s.file),
        escape(&s.command_line)
    );
    h
}

fn find<'a>(r: &'a Found, folder: &str) -> Option<&'a Evaluation> {
    r.evaluations.iter().find(|e| e.folder == folder)
}

/// Best confirmed objective against designs screened and trajectories.
fn convergence(p: &Problem, r: &Found) -> Plot<String> {
    let (label, f, unit) = display(&p.objective.key);
    // Each screened design at the count of designs screened after its
    // generation; coloured by where its constraints hold.
    let after = |g: usize| r.convergence.get(g).map_or(f64::NAN, |c| c.screened as f64);
    let screened: Vec<(f64, f64, RGBColor)> = r
        .evaluations
        .iter()
        .filter(|e| e.trajectories == p.budget.screen_trajectories && e.stage != Stage::Slice)
        .filter_map(|e| {
            let colour = if e.feasible {
                GREEN
            } else if e.feasible_point {
                GREY
            } else {
                RED_
            };
            e.objective.map(|v| (after(e.generation), v * f, colour))
        })
        .collect();
    let best = |c: &Progress| c.best.map(|v| v * f);
    let ci_of = |c: &Progress| {
        c.best_folder
            .as_deref()
            .and_then(|b| find(r, b))
            .and_then(|e| e.objective_ci95)
            .map(|[a, b]| [a * f, b * f])
    };
    let (lo, hi) = span(
        screened
            .iter()
            .map(|s| s.1)
            .chain(r.convergence.iter().filter_map(best))
            .chain(r.convergence.iter().filter_map(ci_of).flatten()),
        0.08,
    );
    svg(1200, 480, |root| {
        let root = root.titled(
            &format!("Convergence: {} {label}", p.objective.goal.word()),
            (FONT, 18),
        )?;
        let (strip, rest) = root.split_vertically(56);
        key(
            &strip,
            &[
                (
                    format!(
                        "best confirmed feasible ({} traj.)",
                        p.budget.confirm_trajectories
                    ),
                    Glyph::Line(BLUE),
                ),
                ("its 95 % interval".into(), Glyph::Bar(BLUE)),
                (
                    format!(
                        "screened ({} traj.): feasible on the intervals",
                        p.budget.screen_trajectories
                    ),
                    Glyph::Dot(GREEN),
                ),
                ("feasible at the points only".into(), Glyph::Dot(GREY)),
                ("a constraint fails at its point".into(), Glyph::Dot(RED_)),
            ],
            3,
            12,
        )?;
        let areas = rest.split_evenly((1, 2));
        for (k, area) in areas.iter().enumerate() {
            let xs: Vec<f64> = r
                .convergence
                .iter()
                .map(|c| {
                    if k == 0 {
                        c.screened as f64
                    } else {
                        c.trajectories as f64 / 1e3
                    }
                })
                .collect();
            let (x0, x1) = padded(0.0, xs.iter().cloned().fold(1.0, f64::max), 0.03);
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(42)
                .y_label_area_size(70)
                .build_cartesian_2d(x0.max(0.0)..x1, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc(if k == 0 {
                    "designs screened"
                } else {
                    "trajectories flown (thousands)"
                })
                .y_desc(format!("{label} ({unit})"))
                .axis_desc_style((FONT, 14))
                .draw()?;
            if k == 0 {
                chart.draw_series(
                    screened
                        .iter()
                        .map(|&(x, y, c)| Circle::new((x, y), 3, c.mix(0.7).filled())),
                )?;
            }
            // A step line: the best holds until the next is confirmed.
            let mut pts: Vec<(f64, f64)> = Vec::new();
            for (c, &x) in r.convergence.iter().zip(&xs) {
                if let Some(y) = best(c) {
                    if let Some(&(_, prev)) = pts.last() {
                        pts.push((x, prev));
                    }
                    pts.push((x, y));
                }
            }
            chart.draw_series(LineSeries::new(pts, BLUE.stroke_width(2)))?;
            let mut last: Option<String> = None;
            for (c, &x) in r.convergence.iter().zip(&xs) {
                if c.best_folder != last {
                    if let Some([a, b]) = ci_of(c) {
                        chart.draw_series(std::iter::once(PathElement::new(
                            vec![(x, a), (x, b)],
                            BLUE.stroke_width(2),
                        )))?;
                    }
                    last = c.best_folder.clone();
                }
            }
        }
        Ok(())
    })
}

/// The objective and each constraint's quantity along one variable.
fn slice(p: &Problem, r: &Found, which: usize) -> Plot<String> {
    let sl = &r.slices[which];
    let vi = p
        .variables
        .iter()
        .position(|v| v.name == sl.variable)
        .unwrap_or(0);
    let v = &p.variables[vi];
    let points: Vec<&Evaluation> = sl.folders.iter().filter_map(|f| find(r, f)).collect();
    let optimum_x = r.optimum.as_ref().map(|o| o.evaluation.values[vi]);
    type Row = (f64, f64, Option<[f64; 2]>);
    // (title, key, threshold, rows)
    let mut panels: Vec<(String, String, Option<f64>, Vec<Row>)> = Vec::new();
    panels.push((
        format!(
            "objective: {} {}",
            p.objective.goal.word(),
            display(&p.objective.key).0
        ),
        p.objective.key.clone(),
        None,
        points
            .iter()
            .filter_map(|e| e.objective.map(|y| (e.values[vi], y, e.objective_ci95)))
            .collect(),
    ));
    for (k, c) in p.constraints.iter().enumerate() {
        let rows = points
            .iter()
            .filter_map(|e| {
                let j = &e.constraints[k];
                Some((e.values[vi], j.value?, j.ci95))
            })
            .collect();
        panels.push((
            format!("constraint: {}", c.gate.text),
            c.gate.key.clone(),
            Some(c.gate.threshold),
            rows,
        ));
    }
    let n = panels.len();
    let cols = n.min(3);
    let rows_n = n.div_ceil(cols);
    let xs: Vec<f64> = points.iter().map(|e| e.values[vi]).collect();
    let (x0, x1) = span(xs.iter().cloned(), 0.06);
    svg(
        (440 * cols as u32).max(900),
        96 + 340 * rows_n as u32,
        |root| {
            let root = root.titled(
                &format!(
                    "Slice through the optimum along {}: screening estimates at {} trajectories (bars: 95 % intervals)",
                    v.name, p.budget.screen_trajectories
                ),
                (FONT, 18),
            )?;
            let (strip, rest) = root.split_vertically(56);
            key(
                &strip,
                &[
                    ("point estimate".into(), Glyph::Dot(BLUE)),
                    ("95 % interval".into(), Glyph::Bar(BLUE)),
                    (
                        format!(
                            "the constraint's threshold (judged on its interval at {} trajectories)",
                            p.budget.confirm_trajectories
                        ),
                        Glyph::Dashed(RED_),
                    ),
                    ("the optimum's value".into(), Glyph::Dashed(GREY)),
                    (
                        "no value at this count (evaluations.csv says why)".into(),
                        Glyph::Cross(RED_),
                    ),
                ],
                3,
                12,
            )?;
            let areas = rest.split_evenly((rows_n, cols));
            for (i, (area, (title, key, threshold, rows))) in areas.iter().zip(&panels).enumerate()
            {
                let (_, f, unit) = display(key);
                let (lo, hi) = span(
                    rows.iter()
                        .flat_map(|r| [Some(r.1), r.2.map(|c| c[0]), r.2.map(|c| c[1])])
                        .flatten()
                        .chain(*threshold)
                        .map(|y| y * f),
                    0.1,
                );
                let (lo, hi) = if unit == "%" {
                    (lo.max(0.0), hi.min(100.0).max(lo.max(0.0) + 1.0))
                } else {
                    (lo, hi)
                };
                let mut chart = ChartBuilder::on(area)
                    .caption(title, (FONT, 13))
                    .margin(10)
                    .x_label_area_size(38)
                    .y_label_area_size(62)
                    .build_cartesian_2d(x0..x1, lo..hi)?;
                chart
                    .configure_mesh()
                    .x_desc(format!("{} ({})", v.name, v.path))
                    .y_desc(if unit.is_empty() {
                        key.to_string()
                    } else {
                        unit.to_string()
                    })
                    .axis_desc_style((FONT, 12))
                    .draw()?;
                if let Some(t) = threshold {
                    let t = t * f;
                    for d in 0..40 {
                        let a = x0 + (x1 - x0) * d as f64 / 40.0;
                        let b = a + (x1 - x0) / 80.0;
                        chart.draw_series(std::iter::once(PathElement::new(
                            vec![(a, t), (b, t)],
                            RED_.stroke_width(1),
                        )))?;
                    }
                }
                if let Some(xo) = optimum_x {
                    for d in 0..30 {
                        let a = lo + (hi - lo) * d as f64 / 30.0;
                        let b = a + (hi - lo) / 90.0;
                        chart.draw_series(std::iter::once(PathElement::new(
                            vec![(xo, a), (xo, b)],
                            GREY.stroke_width(1),
                        )))?;
                    }
                }
                let mut pts: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.1 * f)).collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                chart.draw_series(LineSeries::new(pts.clone(), BLUE.stroke_width(2)))?;
                chart.draw_series(rows.iter().filter_map(|r| {
                    r.2.map(|[a, b]| {
                        PathElement::new(vec![(r.0, a * f), (r.0, b * f)], BLUE.stroke_width(1))
                    })
                }))?;
                chart.draw_series(pts.iter().map(|&p| Circle::new(p, 3, BLUE.filled())))?;
                // Designs without a value (a limit the count does not
                // establish) are marked on the axis, not left out unseen.
                let at = lo + 0.04 * (hi - lo);
                chart.draw_series(
                    points
                        .iter()
                        .filter(|e| match i {
                            0 => e.objective.is_none(),
                            k => e.constraints[k - 1].value.is_none(),
                        })
                        .map(|e| Cross::new((e.values[vi], at), 5, RED_.stroke_width(2))),
                )?;
            }
            Ok(())
        },
    )
}

/// Two objectives over the screened designs, the non-dominated set joined.
fn pareto(p: &Problem, r: &Found, par: &Pareto) -> Plot<String> {
    let (la, fa, ua) = display(&par.objectives[0]);
    let (lb, fb, ub) = display(&par.objectives[1]);
    let pts: Vec<(f64, f64, bool, &str)> = r
        .evaluations
        .iter()
        .filter(|e| e.trajectories == p.budget.screen_trajectories)
        .filter_map(|e| {
            Some((
                e.pareto[0]? * fa,
                e.pareto[1]? * fb,
                e.feasible_point,
                e.folder.as_str(),
            ))
        })
        .collect();
    let (x0, x1) = span(pts.iter().map(|p| p.0), 0.08);
    let (y0, y1) = span(pts.iter().map(|p| p.1), 0.08);
    svg(900, 620, |root| {
        let root = root.titled(
            &format!(
                "Non-dominated designs: {} {la}, {} {lb}",
                par.goals[0].word(),
                par.goals[1].word()
            ),
            (FONT, 18),
        )?;
        let (strip, rest) = root.split_vertically(34);
        key(
            &strip,
            &[
                ("screened, feasible at the point".into(), Glyph::Dot(BLUE)),
                ("a constraint fails at the point".into(), Glyph::Dot(GREY)),
                ("non-dominated".into(), Glyph::Line(ORANGE)),
            ],
            3,
            12,
        )?;
        let mut chart = ChartBuilder::on(&rest)
            .margin(14)
            .x_label_area_size(44)
            .y_label_area_size(72)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc(format!("{la} ({ua})"))
            .y_desc(format!("{lb} ({ub})"))
            .axis_desc_style((FONT, 14))
            .draw()?;
        chart.draw_series(pts.iter().map(|&(x, y, ok, _)| {
            Circle::new(
                (x, y),
                3,
                if ok { BLUE.mix(0.7) } else { GREY.mix(0.5) }.filled(),
            )
        }))?;
        let mut front: Vec<(f64, f64)> = pts
            .iter()
            .filter(|p| par.front.iter().any(|f| f == p.3))
            .map(|p| (p.0, p.1))
            .collect();
        front.sort_by(|a, b| a.0.total_cmp(&b.0));
        chart.draw_series(LineSeries::new(front.clone(), ORANGE.stroke_width(2)))?;
        chart.draw_series(
            front
                .iter()
                .map(|&q| Circle::new(q, 6, ORANGE.stroke_width(2))),
        )?;
        Ok(())
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn keys_read_as_words() {
        for (key, words_of) in [
            ("wind_limit_mps.p90", "highest mean wind at 90 % success"),
            ("wind_limit_mps.min_p50", "lowest mean wind at 50 % success"),
            (
                "wind_limit_mps.p90_ci95.lo",
                "highest mean wind at 90 % success, lower end of its 95 % interval",
            ),
            ("success.p", "mission success"),
            (
                "success.ci95.lo",
                "mission success, lower end of its 95 % interval",
            ),
            ("metrics.energy_j.p50", "median energy (completed)"),
            (
                "flown.energy_j.p90",
                "90th percentile energy (flown to the end)",
            ),
            ("rms_cross_track_m.mean", "mean RMS cross track (completed)"),
            ("wall_s", "wall_s"),
        ] {
            assert_eq!(display(key).0, words_of, "{key}");
        }
        assert_eq!(display("metrics.energy_j.p50").2, "kJ");
    }
}
