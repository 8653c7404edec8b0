//! Mission success against mean wind speed: logistic regression
//! p(U) = 1 / (1 + exp(-(b0 + b1 U))) by Newton's method, the wind speeds
//! at 90 % and 50 % success, U_p = (logit p - b0) / b1, and their
//! percentile-bootstrap intervals (MODEL.md section 14). The fit runs on
//! trajectories grouped by speed in steps of `GROUP_MPS`, so its cost does
//! not grow with the run.
//!
//! The fit runs on the speed standardised to zero mean and unit variance,
//! with a ridge of `RIDGE` on the slope (a penalty RIDGE b^2 / 2 on the
//! log-likelihood, whatever the sample size): when the outcomes separate
//! perfectly (every trajectory below some speed succeeds, every one above
//! fails), the unpenalised estimate runs off to an infinite slope while the
//! limit speed stays well defined; the ridge keeps the slope finite and moves
//! U_50 by far less than the gap between the two groups, and with a few
//! hundred trajectories its pull on a real slope is below the sampling error.

use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Ridge on the standardised slope.
pub const RIDGE: f64 = 1e-2;
/// Bootstrap resamples of the limit speeds.
pub const RESAMPLES: usize = 400;

/// A fitted curve: p(U) = 1 / (1 + exp(-(b0 + b1 U))), U in m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Logistic {
    pub b0: f64,
    /// Per m/s; negative when success falls with wind.
    pub b1: f64,
}

impl Logistic {
    pub fn p(&self, u: f64) -> f64 {
        1.0 / (1.0 + (-(self.b0 + self.b1 * u)).exp())
    }
    /// The speed at success probability `p`, m/s.
    pub fn speed_at(&self, p: f64) -> f64 {
        ((p / (1.0 - p)).ln() - self.b0) / self.b1
    }
}

/// Width of the speed groups the fit runs on, m/s: the trajectories of one
/// group share its centre speed, an error of at most half of this, far
/// below any interval of a limit speed, and the fit costs the number of
/// groups rather than of trajectories.
pub const GROUP_MPS: f64 = 1e-3;

/// Trajectories grouped by speed: (centre speed m/s, successes, trials).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Groups {
    pub speed: Vec<f64>,
    pub ok: Vec<f64>,
    pub n: Vec<f64>,
}

/// Group index of each trajectory and the centre speed of each group.
fn group_index(u: &[f64]) -> (Vec<usize>, Vec<f64>) {
    let key = |x: f64| (x / GROUP_MPS).round() as i64;
    let mut keys: Vec<i64> = u.iter().map(|&x| key(x)).collect();
    keys.sort_unstable();
    keys.dedup();
    let index = u
        .iter()
        .map(|&x| keys.binary_search(&key(x)).expect("every key is listed"))
        .collect();
    (index, keys.iter().map(|&k| k as f64 * GROUP_MPS).collect())
}

impl Groups {
    fn from_counts(centres: &[f64], ok: &[f64], n: &[f64]) -> Self {
        let keep: Vec<usize> = (0..centres.len()).filter(|&g| n[g] > 0.0).collect();
        Self {
            speed: keep.iter().map(|&g| centres[g]).collect(),
            ok: keep.iter().map(|&g| ok[g]).collect(),
            n: keep.iter().map(|&g| n[g]).collect(),
        }
    }
}

/// Fits success (`ok`) against `u`. `None` when the outcomes do not vary.
pub fn fit(u: &[f64], ok: &[bool]) -> Option<Logistic> {
    let (index, centres) = group_index(u);
    let (mut k, mut n) = (vec![0.0; centres.len()], vec![0.0; centres.len()]);
    for (&g, &o) in index.iter().zip(ok) {
        k[g] += o as u8 as f64;
        n[g] += 1.0;
    }
    fit_groups(&Groups::from_counts(&centres, &k, &n))
}

/// Fits grouped outcomes by Newton's method. `None` when they do not vary.
pub fn fit_groups(g: &Groups) -> Option<Logistic> {
    let total: f64 = g.n.iter().sum();
    let k: f64 = g.ok.iter().sum();
    if total < 2.0 || k == 0.0 || k == total {
        return None;
    }
    let mean = g.speed.iter().zip(&g.n).map(|(u, n)| u * n).sum::<f64>() / total;
    let var = g
        .speed
        .iter()
        .zip(&g.n)
        .map(|(u, n)| n * (u - mean).powi(2))
        .sum::<f64>()
        / total;
    let sd = var.sqrt();
    if sd.is_nan() || sd <= 0.0 {
        return None;
    }
    let z: Vec<f64> = g.speed.iter().map(|x| (x - mean) / sd).collect();
    let ridge = RIDGE;
    let (mut a, mut b) = (0.0f64, 0.0f64);
    for _ in 0..100 {
        // Gradient and Hessian of the penalised log-likelihood.
        let (mut g0, mut g1, mut h00, mut h01, mut h11) = (0.0, -ridge * b, 0.0, 0.0, ridge);
        for ((zi, &ki), &ni) in z.iter().zip(&g.ok).zip(&g.n) {
            let p = 1.0 / (1.0 + (-(a + b * zi)).exp());
            let r = ki - ni * p;
            let w = ni * p * (1.0 - p);
            g0 += r;
            g1 += r * zi;
            h00 += w;
            h01 += w * zi;
            h11 += w * zi * zi;
        }
        let det = h00 * h11 - h01 * h01;
        if det.is_nan() || det <= 0.0 {
            break;
        }
        let da = (h11 * g0 - h01 * g1) / det;
        let db = (h00 * g1 - h01 * g0) / det;
        // Damped steps: the likelihood is concave, but a full step from far
        // away can overshoot into the flat tails.
        let scale = (4.0 / da.abs().max(db.abs())).min(1.0);
        a += scale * da;
        b += scale * db;
        if da.abs().max(db.abs()) < 1e-10 {
            break;
        }
    }
    (a.is_finite() && b.is_finite()).then(|| Logistic {
        b0: a - b * mean / sd,
        b1: b / sd,
    })
}

/// The operating wind limit of a run, as written to `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct WindLimit {
    /// Mean wind speed at 90 % mission success, m/s.
    pub p90: Option<f64>,
    pub p90_ci95: Option<[f64; 2]>,
    /// Mean wind speed at 50 % mission success, m/s.
    pub p50: Option<f64>,
    pub p50_ci95: Option<[f64; 2]>,
    /// The fitted curve, when there is one.
    pub fit: Option<Logistic>,
    /// Why a value is missing, when one is.
    pub note: Option<String>,
}

/// A limit estimate is kept only inside the sampled winds: beyond them the
/// fit is an extrapolation.
fn within(x: f64, lo: f64, hi: f64) -> Option<f64> {
    (x.is_finite() && x >= lo && x <= hi).then_some(x)
}

/// Fits success against mean wind speed and bootstraps the limit speeds.
pub fn wind_limit(u: &[f64], ok: &[bool], seed: u64) -> WindLimit {
    let n = u.len();
    let k = ok.iter().filter(|&&o| o).count();
    let lo = u.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = u.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let none = |note: String| WindLimit {
        p90: None,
        p90_ci95: None,
        p50: None,
        p50_ci95: None,
        fit: None,
        note: Some(note),
    };
    if n == 0 {
        return none("no trajectories".into());
    }
    if k == n {
        return none(format!(
            "every trajectory succeeded: the limit lies above the sampled winds (up to {hi:.2} m/s)"
        ));
    }
    if k == 0 {
        return none(format!(
            "no trajectory succeeded: the limit lies below the sampled winds (from {lo:.2} m/s)"
        ));
    }
    let Some(f) = fit(u, ok) else {
        return none("the outcomes do not vary with the sampled wind speed".into());
    };
    if f.b1 >= 0.0 {
        return WindLimit {
            fit: Some(f),
            ..none("success does not fall with mean wind speed in this run".into())
        };
    }
    // Resamples of the trajectories, counted into the speed groups.
    let (index, centres) = group_index(u);
    let limits: Vec<(f64, f64)> = (0..RESAMPLES)
        .into_par_iter()
        .map(|r| {
            let mut g = ChaCha8Rng::seed_from_u64(seed);
            g.set_stream(r as u64);
            let (mut k, mut m) = (vec![0.0; centres.len()], vec![0.0; centres.len()]);
            for _ in 0..n {
                let i = g.random_range(0..n);
                k[index[i]] += ok[i] as u8 as f64;
                m[index[i]] += 1.0;
            }
            match fit_groups(&Groups::from_counts(&centres, &k, &m)) {
                Some(b) if b.b1 < 0.0 => (b.speed_at(0.9), b.speed_at(0.5)),
                _ => (f64::NAN, f64::NAN),
            }
        })
        .collect();
    let interval = |pick: fn(&(f64, f64)) -> f64| -> Option<[f64; 2]> {
        let mut v: Vec<f64> = limits.iter().map(pick).filter(|x| x.is_finite()).collect();
        // Resamples without a falling fit count as unbounded: too many and
        // there is no interval.
        if v.len() < RESAMPLES * 95 / 100 {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some([
            super::percentile(&v, 2.5).max(lo),
            super::percentile(&v, 97.5).min(hi),
        ])
    };
    let p90 = within(f.speed_at(0.9), lo, hi);
    let p50 = within(f.speed_at(0.5), lo, hi);
    let mut notes = Vec::new();
    if p90.is_none() {
        notes.push(format!(
            "90 % success lies outside the sampled winds ({lo:.2} to {hi:.2} m/s)"
        ));
    }
    if p50.is_none() {
        notes.push(format!(
            "50 % success lies outside the sampled winds ({lo:.2} to {hi:.2} m/s)"
        ));
    }
    WindLimit {
        p90,
        p90_ci95: p90.and(interval(|l| l.0)),
        p50,
        p50_ci95: p50.and(interval(|l| l.1)),
        fit: Some(f),
        note: (!notes.is_empty()).then(|| notes.join("; ")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn synthetic(n: usize, truth: Logistic, seed: u64) -> (Vec<f64>, Vec<bool>) {
        let mut g = ChaCha8Rng::seed_from_u64(seed);
        let u: Vec<f64> = (0..n).map(|_| 12.0 * g.random::<f64>()).collect();
        let ok = u.iter().map(|&x| g.random::<f64>() < truth.p(x)).collect();
        (u, ok)
    }

    #[test]
    fn recovers_a_known_threshold() {
        // 50 % at 8.5 m/s, 90 % at 8.5 - ln 9 / 2 = 7.40 m/s.
        let truth = Logistic { b0: 17.0, b1: -2.0 };
        let (u, ok) = synthetic(4000, truth, 5);
        let w = wind_limit(&u, &ok, 9);
        let (p90, p50) = (w.p90.unwrap(), w.p50.unwrap());
        assert!((p50 - 8.5).abs() < 0.1, "{w:?}");
        assert!((p90 - truth.speed_at(0.9)).abs() < 0.15, "{w:?}");
        let ci = w.p50_ci95.unwrap();
        assert!(ci[0] < 8.5 && 8.5 < ci[1] && ci[1] - ci[0] < 0.4, "{ci:?}");
        let ci = w.p90_ci95.unwrap();
        assert!(
            ci[0] < truth.speed_at(0.9) && truth.speed_at(0.9) < ci[1],
            "{ci:?}"
        );
    }

    #[test]
    fn separated_outcomes_give_the_gap() {
        let u: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let ok: Vec<bool> = u.iter().map(|&x| x < 6.0).collect();
        let w = wind_limit(&u, &ok, 1);
        assert!((w.p50.unwrap() - 5.975).abs() < 0.1, "{w:?}");
        assert!(w.p90.unwrap() <= w.p50.unwrap());
    }

    #[test]
    fn no_fit_without_variation_or_inside_the_winds() {
        let u = [3.0, 4.0, 5.0];
        let w = wind_limit(&u, &[true; 3], 1);
        assert!(w.p90.is_none() && w.note.unwrap().contains("above the sampled winds"));
        let w = wind_limit(&u, &[false; 3], 1);
        assert!(w.p50.is_none() && w.note.unwrap().contains("below"));
        // Success falling only slightly over a narrow range: the 90 % speed
        // is far outside the sampled winds.
        let (u, ok) = synthetic(500, Logistic { b0: 3.0, b1: -0.05 }, 2);
        let w = wind_limit(&u, &ok, 3);
        assert!(w.p50.is_none() && w.note.is_some(), "{w:?}");
    }
}
