//! The search method, behind one small interface: `ask` gives the next
//! generation of points in the unit cube whose scores are not yet known;
//! the caller scores them (flying them, several at once) and asks again.
//!
//! The method is CMA-ES (Hansen, "The CMA Evolution Strategy: A Tutorial",
//! arXiv:1604.00772), from the `cmaes` crate. It suits a noisy, rugged
//! objective of 2 to 8 variables: it uses only the ranking of a
//! generation's scores (so a penalty for infeasible candidates needs only
//! to rank them last), needs no gradient, adapts its step to the
//! objective's scale, and tolerates the plateaus and steps that counted
//! outcomes give. A surrogate method (efficient global optimisation) would
//! spend fewer evaluations on a smooth objective but models the noise it
//! should average; with common random numbers and evaluations of seconds,
//! the generations' few hundred evaluations are minutes.

use cmaes::{CMAESOptions, DVector};
use std::cell::RefCell;
use std::collections::HashMap;

/// How the search starts.
#[derive(Clone, Debug)]
pub struct Settings {
    /// The first mean, in the unit cube.
    pub start: Vec<f64>,
    /// The first step, in units of the cube's side.
    pub step: f64,
    pub population: usize,
    pub seed: u64,
}

/// The first step of the search, a quarter of each variable's range
/// (Hansen's tutorial: a quarter to a third of the range where the optimum
/// is expected).
pub const FIRST_STEP: f64 = 0.25;

/// The name of the method and the crate that implements it, for the
/// summary.
pub const METHOD: &str = "CMA-ES (cmaes crate 0.2)";

/// The scores known so far, by point (its coordinates' bits).
pub type Scores = HashMap<Vec<u64>, f64>;

/// The key of a point in `Scores`.
pub fn key(point: &[f64]) -> Vec<u64> {
    point.iter().map(|x| x.to_bits()).collect()
}

/// What the search wants next.
#[derive(Clone, Debug, PartialEq)]
pub enum Ask {
    /// The points of `generation` (from 1) whose scores are not known, in
    /// the order the method drew them.
    Score {
        generation: usize,
        points: Vec<Vec<f64>>,
    },
    /// The method's own criterion ended the search after `generations`,
    /// in its words.
    Converged { generations: usize, why: String },
}

/// The next generation the search needs scored, given the scores known.
///
/// CMA-ES is deterministic for its seed and the scores it is told, so the
/// search is replayed from its start over the known scores until the first
/// generation with a point not scored yet: an ask-and-tell interface over
/// a crate that asks for a score function, replays costing microseconds
/// against evaluations of seconds. A point not scored gets a stand-in
/// while the rest of its generation is drawn; that replay stops there.
pub fn ask(settings: &Settings, scores: &Scores) -> Ask {
    let missing: RefCell<Vec<Vec<f64>>> = RefCell::default();
    let objective = |x: &DVector<f64>| match scores.get(&key(x.as_slice())) {
        Some(&v) => v,
        None => {
            missing.borrow_mut().push(x.as_slice().to_vec());
            0.0
        }
    };
    let built = CMAESOptions::new(settings.start.clone(), settings.step)
        .population_size(settings.population)
        .seed(settings.seed)
        // The budget is the caller's, counted in designs flown.
        .max_generations(usize::MAX)
        .build(objective);
    let Ok(mut cma) = built else {
        return Ask::Converged {
            generations: 0,
            why: "the method refused its settings".into(),
        };
    };
    for generation in 1.. {
        let ended = cma.next();
        let points = std::mem::take(&mut *missing.borrow_mut());
        if !points.is_empty() {
            return Ask::Score { generation, points };
        }
        if let Some(data) = ended {
            return Ask::Converged {
                generations: generation,
                why: data
                    .reasons
                    .iter()
                    .map(|r| format!("{r:?}"))
                    .collect::<Vec<_>>()
                    .join(", "),
            };
        }
    }
    unreachable!("the generations run until one asks or the search ends")
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Scores every point the search asks for with `f` until `generations`.
    fn run(f: impl Fn(&[f64]) -> f64, generations: usize) -> (Scores, Vec<Vec<f64>>) {
        let s = Settings {
            start: vec![0.5, 0.5],
            step: FIRST_STEP,
            population: 6,
            seed: 3,
        };
        let (mut scores, mut asked) = (Scores::new(), Vec::new());
        while let Ask::Score { generation, points } = ask(&s, &scores) {
            if generation > generations {
                break;
            }
            assert_eq!(points.len(), 6, "a whole generation at a time");
            for p in points {
                scores.insert(key(&p), f(&p));
                asked.push(p);
            }
        }
        (scores, asked)
    }

    #[test]
    fn finds_the_minimum_of_a_bowl_and_repeats_itself() {
        let bowl = |x: &[f64]| (x[0] - 0.3).powi(2) + 4.0 * (x[1] - 0.7).powi(2);
        let (scores, asked) = run(bowl, 40);
        let best = asked
            .iter()
            .min_by(|a, b| bowl(a).total_cmp(&bowl(b)))
            .unwrap();
        assert!(bowl(best) < 1e-6, "{best:?}");
        assert_eq!(scores.len(), asked.len(), "no point asked twice");
        assert_eq!(
            run(bowl, 40).1,
            asked,
            "the same seed and scores, the same points"
        );
    }
}
