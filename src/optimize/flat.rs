//! How precisely the optimum is known along each variable: its flat range,
//! the stretch of the variable's slice over which the objective stays
//! within the optimum's confirmed 95 % interval (or beyond it on the better
//! side: a design no worse than the optimum serves as well), and the digits
//! that range supports.
//!
//! The slice's points fly at the screening count on the optimum's seeds,
//! so a point's objective is read as a paired shift from the slice's own
//! point at the optimum (the optimum's screening run): the point at `x` is
//! within when `confirmed + (slice(x) - slice(optimum))` is no worse than
//! the interval's worse end (its low end when maximising) and every
//! constraint holds at its point estimate.
//! An end of the range lies between the last point within and the first
//! beyond, where the shifted objective crosses the interval (linearly
//! between the two), or at the last point within where the point beyond
//! fails a constraint or has no value; an end at the slice's last point is
//! the variable's bound.

use super::file::{Domain, Goal, Variable};
use super::Evaluation;
use serde::{Deserialize, Serialize};

/// The flat range of one variable.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Flat {
    /// Lowest and highest values that serve as well as the optimum (for a
    /// choice, the lowest and highest such choice).
    pub range: [f64; 2],
    /// Whether each end is the variable's bound (the objective is within
    /// its interval up to where the domain stops).
    pub to_bound: [bool; 2],
    /// For a choice: every choice within (not necessarily adjacent).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub choices: Vec<f64>,
    /// The place of the last digit the range supports: that of the leading
    /// digit of its width (a range 0.8 wide gives 0.1, one 201 wide 100).
    pub place: f64,
    /// The optimum's value to that place, with its unit and range (its
    /// ends a digit finer):
    /// "2.4 m (flat 1.9 .. 2.7 m)".
    pub text: String,
}

/// The place of the last digit a range `width` wide supports: that of its
/// leading digit, so that the last digit printed is about the range's size.
pub fn place_for(width: f64) -> f64 {
    if !(width.is_finite() && width > 0.0) {
        return 1e-3;
    }
    10f64.powi(width.log10().floor().clamp(-6.0, 15.0) as i32)
}

/// `x` rounded to `place`, with the unit: "2.4 m", "500 m".
pub fn at(x: f64, place: f64, unit: &str) -> String {
    let decimals = (-place.log10().round()).max(0.0) as usize;
    let x = if place >= 1.0 {
        (x / place).round() * place
    } else {
        x
    };
    let v = format!("{x:.decimals$}");
    let v = if v.starts_with('-') && v.trim_start_matches(['-', '0', '.']).is_empty() {
        v[1..].to_string()
    } else {
        v
    };
    if unit.is_empty() {
        v
    } else {
        format!("{v} {unit}")
    }
}

/// The flat range of `v` at the optimum `x_opt`, from the slice's points
/// (any order), the optimum's confirmed objective and interval, and its
/// screening objective (the slice's point at the optimum). `None` where
/// the slice or the confirmed interval gives no range.
#[allow(clippy::too_many_arguments)]
pub fn flat_range(
    goal: Goal,
    v: &Variable,
    vi: usize,
    points: &[&Evaluation],
    x_opt: f64,
    confirmed: (f64, [f64; 2]),
    screened_at_optimum: f64,
    unit: &str,
) -> Option<Flat> {
    let (value, [lo, hi]) = confirmed;
    if !(value.is_finite() && lo.is_finite() && hi.is_finite() && screened_at_optimum.is_finite()) {
        return None;
    }
    // (x, the shifted objective where the point is usable)
    let mut rows: Vec<(f64, Option<f64>)> = points
        .iter()
        .map(|e| {
            let y = e
                .objective
                .filter(|_| e.feasible_point && e.objective_note.is_none())
                .map(|y| value + (y - screened_at_optimum));
            (e.values[vi], y)
        })
        .collect();
    rows.sort_by(|a, b| a.0.total_cmp(&b.0));
    rows.dedup_by(|a, b| a.0 == b.0);
    // The interval's worse end: a point is within when no worse than it.
    let edge = match goal {
        Goal::Maximize => lo,
        Goal::Minimize => hi,
    };
    let inside = |y: Option<f64>| y.is_some_and(|y| !goal.better(edge, y));
    let centre = rows.iter().position(|r| r.0 == x_opt).or_else(|| {
        // The optimum is not among the points: the nearest stands in.
        (0..rows.len()).min_by(|&a, &b| {
            (rows[a].0 - x_opt)
                .abs()
                .total_cmp(&(rows[b].0 - x_opt).abs())
        })
    })?;
    if let Domain::Choice(_) = v.domain {
        let choices: Vec<f64> = rows
            .iter()
            .enumerate()
            .filter(|(i, r)| *i == centre || inside(r.1))
            .map(|(_, r)| r.0)
            .collect();
        let (a, b) = (choices[0], *choices.last().expect("the centre is in"));
        let listed = choices
            .iter()
            .map(|c| c.to_string())
            .collect::<Vec<_>>()
            .join(", ");
        let text = if choices.len() == 1 {
            format!(
                "{} (the only choice within)",
                at(x_opt, place_of(x_opt), unit)
            )
        } else {
            format!("{} ({listed} within)", at(x_opt, place_of(x_opt), unit))
        };
        return Some(Flat {
            range: [a, b],
            to_bound: [rows[0].0 == a, rows[rows.len() - 1].0 == b],
            choices,
            place: place_of(x_opt),
            text,
        });
    }
    // Walk out from the centre on each side.
    let end = |step: isize| -> (f64, bool) {
        let mut i = centre as isize;
        loop {
            let j = i + step;
            if j < 0 || j as usize >= rows.len() {
                return (rows[i as usize].0, true);
            }
            let (xi, yi) = rows[i as usize];
            let (xj, yj) = rows[j as usize];
            if inside(yj) {
                i = j;
                continue;
            }
            return match (yi, yj) {
                (Some(yi), Some(yj)) if yi != yj => {
                    let t = ((edge - yi) / (yj - yi)).clamp(0.0, 1.0);
                    (xi + t * (xj - xi), false)
                }
                _ => (xi, false),
            };
        }
    };
    let (a, a_bound) = end(-1);
    let (b, b_bound) = end(1);
    let (a, b) = match v.domain {
        Domain::Integer { .. } => (a.ceil(), b.floor()),
        _ => (a, b),
    };
    let place = match v.domain {
        Domain::Integer { .. } => place_for(b - a).max(1.0),
        _ => place_for(b - a),
    };
    // The ends a digit finer than the value, so that rounding does not
    // move them by more than a twentieth of the range.
    let end_place = match v.domain {
        Domain::Integer { .. } => (place / 10.0).max(1.0),
        _ => place / 10.0,
    };
    let (lo_text, hi_text) = (at(a, end_place, unit), at(b, end_place, unit));
    let range = match (a_bound, b_bound) {
        (false, false) => format!("flat {} .. {hi_text}", at(a, end_place, "")),
        (false, true) => format!("flat from {lo_text} to the bound, {hi_text}"),
        (true, false) => format!("flat from the bound, {lo_text}, to {hi_text}"),
        (true, true) => format!("flat over the whole range, {lo_text} .. {hi_text}"),
    };
    let text = format!("{} ({range})", at(x_opt, place, unit));
    Some(Flat {
        range: [a, b],
        to_bound: [a_bound, b_bound],
        choices: Vec::new(),
        place,
        text,
    })
}

/// The place of a choice's last digit as written (0.003: 0.001).
fn place_of(x: f64) -> f64 {
    let s = x.to_string();
    10f64.powi(-(s.split_once('.').map_or(0, |(_, d)| d.len()) as i32))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::optimize::Stage;

    fn variable(domain: Domain) -> Variable {
        Variable {
            name: "span".into(),
            path: "aerostat.sails.span_m".into(),
            domain,
            base: None,
            integer_field: false,
        }
    }

    fn point(x: f64, y: Option<f64>, feasible: bool) -> Evaluation {
        Evaluation {
            folder: format!("x{x}"),
            stage: Stage::Slice,
            generation: usize::MAX,
            values: vec![x],
            trajectories: 100,
            objective: y,
            objective_ci95: None,
            objective_note: None,
            constraints: Vec::new(),
            feasible,
            feasible_point: feasible,
            success_p: 1.0,
            pareto: Vec::new(),
        }
    }

    #[test]
    fn the_range_ends_where_the_shifted_objective_leaves_the_interval() {
        let v = variable(Domain::Continuous { lo: 1.0, hi: 3.0 });
        // Maximising. Screening 8.0 at the optimum 2.0, confirmed 7.5
        // (7.3 .. 7.7): a point is within where its screening value is at
        // least 7.8; above 8.2 it is better, and within too.
        let pts = [
            point(1.0, Some(7.0), true),
            point(1.5, Some(7.9), true),
            point(2.0, Some(8.0), true),
            point(2.5, Some(8.1), true),
            point(3.0, Some(8.5), true),
        ];
        let refs: Vec<&Evaluation> = pts.iter().collect();
        let f = flat_range(
            Goal::Maximize,
            &v,
            0,
            &refs,
            2.0,
            (7.5, [7.3, 7.7]),
            8.0,
            "m",
        )
        .unwrap();
        // Below: from 1.5 (7.4 shifted) to 1.0 (6.5) the low end 7.3 is
        // crossed at t = 0.1 / 0.9.
        let want = 1.5 - 0.5 * (0.1 / 0.9);
        assert!((f.range[0] - want).abs() < 1e-12, "{f:?}");
        assert_eq!(f.range[1], 3.0);
        assert_eq!(f.to_bound, [false, true]);
        // 1.44 .. 3.0 is 1.56 wide: whole units.
        assert_eq!(f.place, 1.0);
        assert_eq!(f.text, "2 m (flat from 1.4 m to the bound, 3.0 m)");
    }

    #[test]
    fn a_failed_constraint_ends_the_range_at_the_last_point_within() {
        let v = variable(Domain::Continuous { lo: 1.0, hi: 3.0 });
        let pts = [
            point(1.9, Some(8.0), false),
            point(2.0, Some(8.0), true),
            point(2.05, Some(8.0), true),
            point(2.1, Some(9.0), true),
        ];
        let refs: Vec<&Evaluation> = pts.iter().collect();
        // Minimising: 9.0 is worse, and crosses the high end 8.1 a tenth of
        // the way from 2.05.
        let f = flat_range(
            Goal::Minimize,
            &v,
            0,
            &refs,
            2.0,
            (8.0, [7.9, 8.1]),
            8.0,
            "",
        )
        .unwrap();
        assert_eq!(f.range[0], 2.0);
        let want = 2.05 + 0.05 * 0.1;
        assert!((f.range[1] - want).abs() < 1e-12, "{f:?}");
        // 0.055 wide: two decimals.
        assert_eq!(f.place, 0.01);
        assert_eq!(f.text, "2.00 (flat 2.000 .. 2.055)");
    }

    #[test]
    fn choices_list_those_within() {
        let v = variable(Domain::Choice(vec![0.003, 0.01, 0.03, 0.1]));
        let pts = [
            point(0.003, Some(5.0), true),
            point(0.01, Some(8.0), true),
            point(0.03, Some(8.05), true),
            point(0.1, Some(7.95), true),
        ];
        let refs: Vec<&Evaluation> = pts.iter().collect();
        let f = flat_range(
            Goal::Maximize,
            &v,
            0,
            &refs,
            0.01,
            (8.0, [7.9, 8.1]),
            8.0,
            "",
        )
        .unwrap();
        assert_eq!(f.choices, vec![0.01, 0.03, 0.1]);
        assert_eq!(f.range, [0.01, 0.1]);
        assert_eq!(f.text, "0.01 (0.01, 0.03, 0.1 within)");
    }

    #[test]
    fn the_place_follows_the_leading_digit_of_the_width() {
        assert_eq!(place_for(1.75), 1.0);
        assert_eq!(place_for(0.8), 0.1);
        assert_eq!(place_for(0.1), 0.1);
        assert_eq!(place_for(0.099), 0.01);
        assert_eq!(place_for(201.0), 100.0);
        assert_eq!(at(527.0, 100.0, "m"), "500 m");
        assert_eq!(at(-33.0, 10.0, ""), "-30");
        assert_eq!(at(2.2446, 0.01, "m"), "2.24 m");
        assert_eq!(at(-0.04, 0.1, ""), "0.0");
        assert_eq!(place_of(0.003), 0.001);
    }
}
