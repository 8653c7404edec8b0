//! Design optimisation with the Monte Carlo in the loop (`skysail
//! optimize`, docs/optimize.md).
//!
//! `file` validates an optimisation into a `Problem`; `search` is the
//! method (CMA-ES) behind one interface; this module scores candidates:
//! every design flies the same seeds (common random numbers), is screened
//! at a small trajectory count, and the promising ones of a generation are
//! confirmed at a larger one, where the constraints are judged on their
//! 95 % intervals. `page` writes the folder's summaries and figures.

pub mod file;
pub mod flat;
pub mod objective;
pub mod page;
pub mod search;

pub use file::{load, Goal, Problem};

use crate::summary::gates;
use serde::{Deserialize, Serialize};
use serde_json::Value;

/// What an evaluation is for.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Stage {
    /// The base scenario's design, screened and confirmed first.
    Base,
    /// A candidate of the search at the screening count.
    Screen,
    /// A promising candidate at the confirmation count.
    Confirm,
    /// A point of a slice through the optimum, at the screening count.
    Slice,
}

impl Stage {
    pub fn word(self) -> &'static str {
        match self {
            Self::Base => "base",
            Self::Screen => "screen",
            Self::Confirm => "confirm",
            Self::Slice => "slice",
        }
    }
}

/// One constraint on one evaluation.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Judged {
    /// The constraint as written.
    pub gate: String,
    /// Its key's point estimate.
    pub value: Option<f64>,
    /// The key it is judged by (the hard end of the interval) and its value.
    pub judged_key: String,
    pub judged: Option<f64>,
    /// Whether it holds on the interval, and at the point estimate.
    pub holds: bool,
    pub holds_point: bool,
    /// The key's 95 % interval, where the summary has one.
    pub ci95: Option<[f64; 2]>,
    /// How far the point estimate misses, relative to the threshold (0
    /// where it holds, 1 where there is no value, at most 1).
    pub violation: f64,
}

/// A generation as `summary.json` writes it: `usize::MAX`, the slices' "no
/// generation", as `null`.
mod generation {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(g: &usize, s: S) -> Result<S::Ok, S::Error> {
        match *g {
            usize::MAX => s.serialize_none(),
            g => s.serialize_u64(g as u64),
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<usize, D::Error> {
        Ok(Option::<usize>::deserialize(d)?.unwrap_or(usize::MAX))
    }
}

/// One flown design: a row of `evaluations.csv`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Evaluation {
    /// Folder under `evaluations/`.
    pub folder: String,
    pub stage: Stage,
    /// The search's generation (0: the base design, before the search);
    /// `null` in `summary.json` for a slice point, which belongs to none.
    #[serde(with = "generation")]
    pub generation: usize,
    /// The variables' values, in the file's order.
    pub values: Vec<f64>,
    pub trajectories: u32,
    /// The objective's value; where the run establishes none, a one-sided
    /// bound on the safe side stands in (`objective_bound`).
    pub objective: Option<f64>,
    pub objective_ci95: Option<[f64; 2]>,
    /// `"> 11.2 m/s"` when the value is such a bound, or why there is none.
    pub objective_note: Option<String>,
    pub constraints: Vec<Judged>,
    /// Every constraint holds on its interval (and the objective has a value).
    pub feasible: bool,
    /// Every constraint holds at its point estimate.
    pub feasible_point: bool,
    pub success_p: f64,
    /// The two Pareto objectives' values, when the file names them.
    pub pareto: Vec<Option<f64>>,
}

/// The penalty that ranks a candidate without a value or with a violated
/// constraint behind every candidate with both: CMA-ES uses only ranks.
pub const PENALTY: f64 = 1e12;

impl Evaluation {
    /// The score the search minimises: the objective (negated to
    /// maximise) where it has a value and the constraints hold at their
    /// point estimates, else the penalty plus the relative violation.
    pub fn score(&self, goal: Goal) -> f64 {
        match self.objective {
            Some(v) if self.feasible_point => goal.sign() * v,
            _ => {
                let violation: f64 = self.constraints.iter().map(|c| c.violation).sum();
                PENALTY * (1.0 + f64::from(self.objective.is_none() as u8)) + violation
            }
        }
    }
}

/// The number at `key` of `summary`.
pub fn value(summary: &Value, key: &str) -> Option<f64> {
    gates::value_at(summary, key)
}

/// The objective of `summary`: its value, interval and a note.
fn objective_of(
    o: &file::Objective,
    summary: &Value,
) -> (Option<f64>, Option<[f64; 2]>, Option<String>) {
    let v = value(summary, &o.key);
    let ci = o.interval.as_ref().and_then(|i| {
        Some([
            value(summary, &format!("{i}.lo"))?,
            value(summary, &format!("{i}.hi"))?,
        ])
    });
    if v.is_some() {
        return (v, ci, None);
    }
    // A wind limit the run does not place: a bound on the safe side
    // stands in, else none.
    let Some(stat) = o.key.strip_prefix("wind_limit_mps.") else {
        return (None, None, Some("not defined for this run".into()));
    };
    let w = &summary["wind_limit_mps"];
    let rises = w["trend"].as_str() == Some("rises");
    let level = if stat.ends_with("p90") { "p90" } else { "p50" };
    let on_side = stat.starts_with("min_") == rises;
    let bound = &w[format!("{level}_bound")];
    let why = w["note"].as_str().unwrap_or("not established").to_string();
    match (bound["op"].as_str(), bound["mps"].as_f64()) {
        (Some(op), Some(mps)) if on_side => {
            let safe = match o.goal {
                Goal::Maximize => op == ">",
                Goal::Minimize => op == "<",
            };
            if safe {
                (Some(mps), None, Some(format!("{op} {mps:.2} m/s")))
            } else {
                (None, None, Some(format!("{op} {mps:.2} m/s: {why}")))
            }
        }
        _ => (None, None, Some(why)),
    }
}

/// Scores the run whose `summary.json` is `summary` as an evaluation.
pub fn assess(
    p: &Problem,
    summary: &Value,
    folder: &str,
    stage: Stage,
    generation: usize,
    values: &[f64],
    trajectories: u32,
) -> Evaluation {
    let (objective, objective_ci95, objective_note) = objective_of(&p.objective, summary);
    let constraints: Vec<Judged> = p
        .constraints
        .iter()
        .map(|c| {
            let point = &gates::evaluate([&c.gate], summary)[0];
            let judged = &gates::evaluate([&c.judged], summary)[0];
            let violation = match point.value {
                _ if point.pass => 0.0,
                Some(v) => {
                    ((v - c.gate.threshold).abs() / c.gate.threshold.abs().max(1e-9)).min(1.0)
                }
                None => 1.0,
            };
            let ci95 = file::interval_of(&c.gate.key).and_then(|i| {
                Some([
                    value(summary, &format!("{i}.lo"))?,
                    value(summary, &format!("{i}.hi"))?,
                ])
            });
            Judged {
                ci95,
                violation,
                gate: c.gate.text.clone(),
                value: point.value,
                judged_key: c.judged.key.clone(),
                judged: judged.value,
                holds: judged.pass,
                holds_point: point.pass,
            }
        })
        .collect();
    let pareto = p
        .pareto
        .iter()
        .flatten()
        .map(|o| value(summary, &o.key))
        .collect();
    Evaluation {
        folder: folder.to_string(),
        stage,
        generation,
        values: values.to_vec(),
        trajectories,
        objective,
        objective_ci95,
        objective_note,
        feasible: objective.is_some() && constraints.iter().all(|c| c.holds),
        feasible_point: constraints.iter().all(|c| c.holds_point),
        constraints,
        success_p: value(summary, "success.p").unwrap_or(f64::NAN),
        pareto,
    }
}

/// The folder of the design `values` flown at `trajectories`: the same
/// design at the same count is the same folder, whatever asked for it.
pub fn folder_of(values: &[f64], trajectories: u32) -> String {
    let text = values
        .iter()
        .map(|v| format!("{v:e}"))
        .collect::<Vec<_>>()
        .join(",");
    format!(
        "d{}-n{trajectories}",
        &crate::study::fingerprint(&text)[..10]
    )
}

/// The indices of `points` (each to be maximised in both coordinates)
/// that no other point dominates.
pub fn non_dominated(points: &[[f64; 2]]) -> Vec<usize> {
    (0..points.len())
        .filter(|&i| {
            let a = points[i];
            a.iter().all(|x| x.is_finite())
                && !points
                    .iter()
                    .any(|b| b[0] >= a[0] && b[1] >= a[1] && (b[0] > a[0] || b[1] > a[1]))
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_non_dominated_set_keeps_only_points_nothing_beats_in_both() {
        let pts = [[1.0, 1.0], [2.0, 0.5], [0.5, 2.0], [0.9, 0.9], [2.0, 0.5]];
        assert_eq!(non_dominated(&pts), vec![0, 1, 2, 4]);
    }

    #[test]
    fn a_design_has_one_folder_per_count() {
        assert_eq!(folder_of(&[1.0, 2.5], 200), folder_of(&[1.0, 2.5], 200));
        assert_ne!(folder_of(&[1.0, 2.5], 200), folder_of(&[1.0, 2.5], 1000));
        assert_ne!(folder_of(&[1.0, 2.5], 200), folder_of(&[1.0, 2.6], 200));
    }
}
