//! The objective's own difference between the optimum and the base design:
//! the statistic the optimisation ranks designs by, taken of each run, and
//! the 95 % interval of its difference from resamples that draw the same
//! trajectory ids from both runs where they share random numbers (a paired
//! percentile bootstrap, Efron & Tibshirani 1993, ch. 13 and 16), or from
//! each run apart where they do not.
//!
//! A metric's median contrast says how a typical pair moves; this says how
//! the objective itself moves, which is what the search maximised or
//! minimised: the two can differ (a design can lower the median paired
//! energy and raise the 90th percentile).

use crate::model::flight::{FlightResult, Outcome};
use crate::stats::logistic::{refit_speed, wind_limit};
use crate::stats::{nullable, percentile};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Resamples of the objective's interval.
pub const RESAMPLES: usize = 1000;

/// The objective of the optimum (B) against the base design (A).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ObjectiveContrast {
    /// The objective's key, as `summary.json` names it.
    pub key: String,
    /// The objective of A and of B, in the key's base unit.
    #[serde(with = "nullable")]
    pub a: f64,
    #[serde(with = "nullable")]
    pub b: f64,
    /// B less A, and its 95 % percentile-bootstrap interval (undefined
    /// where more than 5 % of the resamples give no value, as for a wind
    /// limit that a resample does not establish).
    #[serde(with = "nullable")]
    pub difference: f64,
    #[serde(with = "nullable::pair")]
    pub ci95: [f64; 2],
    /// Whether the resamples drew the same ids from both.
    pub paired: bool,
    pub resamples: usize,
}

/// A statistic of a run's trajectories.
type Statistic = Box<dyn Fn(&[&FlightResult]) -> f64 + Sync>;

/// The statistic `key` names, where it is one of a run's trajectories that
/// a resample can recompute: `success.p`, a completed-mission metric's (or,
/// under `flown.`, a flown-to-the-end metric's) `mean`, `min`, `max` or
/// percentile `pNN`, or a wind limit's speed
/// (`wind_limit_mps.p90`, `p50`, `min_p90`, `min_p50`: each resample
/// refitted with the shape the run's envelope chose, `run`).
fn statistic(key: &str, run: &[FlightResult]) -> Option<Statistic> {
    let parts: Vec<&str> = key.split('.').collect();
    use crate::summary::{Column, COMPLETED_METRICS, FLOWN_METRICS};
    type Keep = fn(&FlightResult) -> bool;
    let completed: Keep = |r| r.outcome == Outcome::Completed;
    let flown: Keep = |r| r.outcome.flown_to_end();
    let (set, keep, parts): (&[Column], Keep, Vec<&str>) = match parts.as_slice() {
        ["metrics", rest @ ..] => (&COMPLETED_METRICS, completed, rest.to_vec()),
        ["flown" | "metrics_flown", rest @ ..] => (&FLOWN_METRICS, flown, rest.to_vec()),
        _ => (&COMPLETED_METRICS, completed, parts),
    };
    match parts.as_slice() {
        ["success", "p"] => Some(Box::new(|rs: &[&FlightResult]| {
            rs.iter()
                .filter(|r| r.outcome == Outcome::Completed)
                .count() as f64
                / rs.len() as f64
        })),
        ["wind_limit_mps", level] => {
            if !["p90", "p50", "min_p90", "min_p50"].contains(level) {
                return None;
            }
            // The run's own envelope fixes the shape (and a spline's
            // smoothing) that each resample is refitted with.
            let level = level.to_string();
            let u: Vec<f64> = run.iter().map(|r| r.mean_wind_speed_mps).collect();
            let ok: Vec<bool> = run
                .iter()
                .map(|r| r.outcome == Outcome::Completed)
                .collect();
            let w = wind_limit(&u, &ok, 3);
            Some(Box::new(move |rs: &[&FlightResult]| {
                let u: Vec<f64> = rs.iter().map(|r| r.mean_wind_speed_mps).collect();
                let ok: Vec<bool> = rs.iter().map(|r| r.outcome == Outcome::Completed).collect();
                refit_speed(&w, &u, &ok, &level)
            }))
        }
        [name, stat] => {
            let (_, get) = *set.iter().find(|(n, _)| n == name)?;
            let pick: fn(&[f64]) -> f64 = match *stat {
                "mean" => |v| v.iter().sum::<f64>() / v.len() as f64,
                "min" => |v| v.first().copied().unwrap_or(f64::NAN),
                "max" => |v| v.last().copied().unwrap_or(f64::NAN),
                _ => {
                    let q: f64 = stat.strip_prefix('p')?.parse().ok()?;
                    if !(0.0..=100.0).contains(&q) {
                        return None;
                    }
                    return Some(Box::new(move |rs: &[&FlightResult]| {
                        percentile(&sorted_values(rs, keep, get), q)
                    }));
                }
            };
            Some(Box::new(move |rs: &[&FlightResult]| {
                pick(&sorted_values(rs, keep, get))
            }))
        }
        _ => None,
    }
}

/// A metric's finite values over the trajectories `keep` accepts, sorted.
fn sorted_values(
    rs: &[&FlightResult],
    keep: fn(&FlightResult) -> bool,
    get: fn(&FlightResult) -> f64,
) -> Vec<f64> {
    let mut v: Vec<f64> = rs
        .iter()
        .filter(|r| keep(r))
        .map(|r| get(r))
        .filter(|x| x.is_finite())
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

fn all(rs: &[FlightResult]) -> Vec<&FlightResult> {
    rs.iter().collect()
}

fn pick<'a>(rs: &'a [FlightResult], idx: &[usize]) -> Vec<&'a FlightResult> {
    idx.iter().map(|&i| &rs[i]).collect()
}

/// The objective `key` of B against A, or `None` where the key is not a
/// statistic of the trajectories (`wall_s`, a count). `paired` runs share
/// random numbers and are given in id order over the same ids.
pub fn objective_contrast(
    key: &str,
    ra: &[FlightResult],
    rb: &[FlightResult],
    paired: bool,
    seed: u64,
) -> Option<ObjectiveContrast> {
    let (fa, fb) = (statistic(key, ra)?, statistic(key, rb)?);
    let (a, b) = (fa(&all(ra)), fb(&all(rb)));
    let paired = paired && ra.len() == rb.len() && ra.iter().zip(rb).all(|(x, y)| x.id == y.id);
    let diffs: Vec<f64> = (0..RESAMPLES)
        .into_par_iter()
        .map(|r| {
            let mut g = ChaCha8Rng::seed_from_u64(seed);
            g.set_stream(r as u64);
            let draw = |g: &mut ChaCha8Rng, n: usize| -> Vec<usize> {
                (0..n).map(|_| g.random_range(0..n)).collect()
            };
            let ia = draw(&mut g, ra.len());
            let ib = if paired {
                ia.clone()
            } else {
                draw(&mut g, rb.len())
            };
            fb(&pick(rb, &ib)) - fa(&pick(ra, &ia))
        })
        .collect();
    let mut v: Vec<f64> = diffs.into_iter().filter(|x| x.is_finite()).collect();
    v.sort_by(f64::total_cmp);
    let ci95 = if v.len() >= RESAMPLES * 95 / 100 && (ra.len().min(rb.len()) > 0) {
        [percentile(&v, 2.5), percentile(&v, 97.5)]
    } else {
        [f64::NAN; 2]
    };
    Some(ObjectiveContrast {
        key: key.to_string(),
        a,
        b,
        difference: b - a,
        ci95,
        paired,
        resamples: RESAMPLES,
    })
}
