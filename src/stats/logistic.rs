//! Mission success against mean wind speed: logistic regression
//! p(U) = 1 / (1 + exp(-(b0 + b1 U))) by Newton's method, the wind speeds
//! at 90 % and 50 % success, U_p = (logit p - b0) / b1, and their
//! percentile-bootstrap intervals (MODEL.md section 14). The fit runs on
//! trajectories grouped by speed in steps of `GROUP_MPS`, so its cost does
//! not grow with the run. A speed is reported only where the run
//! establishes it: at least `MIN_EVENTS` failures and successes, a trend
//! the resamples agree on, and the estimate with its whole interval inside
//! the sampled winds; otherwise the run says why, with a one-sided bound
//! where the data give one. Where success rises with wind (a sail that
//! needs wind), the speeds are the lowest winds for the given success.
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

/// Fewest failures, and fewest successes, from which a limit speed is
/// estimated: ten events of the rarer outcome per fitted parameter beyond
/// the intercept (Peduzzi et al., J. Clin. Epidemiol. 49, 1996: below ten
/// events per variable logistic coefficients are biased and their
/// intervals wrong).
pub const MIN_EVENTS: usize = 10;

/// Which way success goes with mean wind speed in the fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Trend {
    /// Success falls with wind: the limits are the highest winds at 90 %
    /// and 50 % success (`p90`, `p50`).
    Falls,
    /// Success rises with wind (a sail needs wind): the limits are the
    /// lowest winds at 90 % and 50 % success (`min_p90`, `min_p50`).
    Rises,
}

/// Whether a limit speed is established, and if not, why.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The estimate and its whole 95 % interval lie inside the sampled winds.
    Established,
    /// Fewer than `MIN_EVENTS` failures.
    TooFewFailures,
    /// Fewer than `MIN_EVENTS` successes.
    TooFewSuccesses,
    /// Success shows no trend with wind the resamples agree on.
    #[default]
    NoTrend,
    /// The estimate or its interval reaches beyond the sampled winds: the
    /// run gives a one-sided bound (`bound`) instead of a value.
    BeyondSampled,
}

/// A one-sided bound on a limit speed the run cannot place: `>` 11.25 m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// `>` or `<`.
    pub op: Side,
    pub mps: f64,
}

/// The side of a bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    #[serde(rename = ">")]
    Above,
    #[serde(rename = "<")]
    Below,
}

impl Side {
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Above => ">",
            Self::Below => "<",
        }
    }
}

/// The operating wind envelope of a run, as written to `summary.json`.
/// Every speed is a trajectory's mean wind speed, m/s. A speed is given
/// only where the run establishes it (`Status::Established`); otherwise it
/// is `null`, its status says why, and where the data allow, `*_bound`
/// gives a one-sided bound.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WindLimit {
    /// Highest mean wind at 90 % mission success, where success falls with
    /// wind.
    pub p90: Option<f64>,
    pub p90_ci95: Option<[f64; 2]>,
    /// Highest mean wind at 50 % mission success.
    pub p50: Option<f64>,
    pub p50_ci95: Option<[f64; 2]>,
    /// Lowest mean wind at 90 % mission success, where success rises with
    /// wind.
    pub min_p90: Option<f64>,
    pub min_p90_ci95: Option<[f64; 2]>,
    /// Lowest mean wind at 50 % mission success.
    pub min_p50: Option<f64>,
    pub min_p50_ci95: Option<[f64; 2]>,
    /// Which way success goes with wind; `null` when a limit is not fitted.
    pub trend: Option<Trend>,
    /// Whether the 90 % speed on the trend's side is established.
    pub p90_status: Status,
    pub p90_bound: Option<Bound>,
    /// Whether the 50 % speed on the trend's side is established.
    pub p50_status: Status,
    pub p50_bound: Option<Bound>,
    /// Trajectories that failed and that succeeded.
    pub failures: usize,
    pub successes: usize,
    /// The lowest and highest mean wind of the run's trajectories, m/s.
    pub sampled_mps: Option<[f64; 2]>,
    /// The fitted curve, when both outcomes are frequent enough to fit one.
    pub fit: Option<Logistic>,
    /// Why a speed is missing, when one is.
    pub note: Option<String>,
}

/// The established speeds and the bounds of `WindLimit::drawn`.
pub type Drawn = (Vec<(u8, f64, [f64; 2])>, Vec<(u8, Bound)>);

/// One limit speed: the value and interval where established, else the
/// status and bound.
type Judged = (Option<f64>, Option<[f64; 2]>, Status, Option<Bound>);

/// Judges the estimate `x` at one success level with its bootstrap
/// interval (`None` when too few resamples show the trend) against the
/// sampled winds `lo..hi`.
fn judge(x: f64, ci: Option<[f64; 2]>, lo: f64, hi: f64) -> Judged {
    let beyond = |op, mps| (None, None, Status::BeyondSampled, Some(Bound { op, mps }));
    let Some([a, b]) = ci.filter(|_| x.is_finite()) else {
        return (None, None, Status::NoTrend, None);
    };
    if x > hi {
        beyond(Side::Above, hi)
    } else if x < lo {
        beyond(Side::Below, lo)
    } else if a < lo && b > hi {
        (None, None, Status::NoTrend, None)
    } else if b > hi {
        beyond(Side::Above, a)
    } else if a < lo {
        beyond(Side::Below, b)
    } else {
        (Some(x), Some([a, b]), Status::Established, None)
    }
}

impl WindLimit {
    /// The speed at `level` (90 or 50 % success) on the trend's side.
    fn at(&self, level: u8) -> Judged {
        let rises = self.trend == Some(Trend::Rises);
        match (level, rises) {
            (90, false) => (self.p90, self.p90_ci95, self.p90_status, self.p90_bound),
            (90, true) => (
                self.min_p90,
                self.min_p90_ci95,
                self.p90_status,
                self.p90_bound,
            ),
            (_, false) => (self.p50, self.p50_ci95, self.p50_status, self.p50_bound),
            (_, true) => (
                self.min_p50,
                self.min_p50_ci95,
                self.p50_status,
                self.p50_bound,
            ),
        }
    }

    /// Why the speed at `level` is not established, in words.
    fn reason(&self, status: Status, bound: Option<Bound>) -> String {
        let n = self.failures + self.successes;
        let [lo, hi] = self.sampled_mps.unwrap_or([f64::NAN; 2]);
        match (status, bound) {
            (Status::Established, _) => String::new(),
            _ if n == 0 => "no trajectories".into(),
            (Status::TooFewFailures, _) if self.failures == 0 => {
                format!("every trajectory succeeded, in mean winds of {lo:.2} to {hi:.2} m/s")
            }
            (Status::TooFewSuccesses, _) if self.successes == 0 => {
                format!("no trajectory succeeded, in mean winds of {lo:.2} to {hi:.2} m/s")
            }
            (Status::TooFewFailures, _) => format!(
                "{} failures of {n}, fewer than the {MIN_EVENTS} a limit is estimated from",
                self.failures
            ),
            (Status::TooFewSuccesses, _) => format!(
                "{} successes of {n}, fewer than the {MIN_EVENTS} a limit is estimated from",
                self.successes
            ),
            (Status::BeyondSampled, Some(b)) if b.mps == hi || b.mps == lo => format!(
                "beyond the {} wind sampled, {:.2} m/s",
                if b.op == Side::Above {
                    "highest"
                } else {
                    "lowest"
                },
                b.mps
            ),
            (Status::BeyondSampled, Some(b)) => format!(
                "its 95 % interval reaches beyond the {} wind sampled, {:.2} m/s",
                if b.op == Side::Above {
                    "highest"
                } else {
                    "lowest"
                },
                if b.op == Side::Above { hi } else { lo }
            ),
            _ => "success shows no trend with wind that the bootstrap resamples agree on".into(),
        }
    }

    /// The 90 % speed's status as `summary.json` spells it.
    pub fn status_name(&self) -> String {
        serde_json::to_value(self.p90_status)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    }

    /// The 90 % (and, where established, 50 %) speed in one sentence: the
    /// console, `summary.md` and the page print this.
    pub fn headline(&self) -> String {
        let rises = self.trend == Some(Trend::Rises);
        let (v, ci, status, bound) = self.at(90);
        let mut s = match (v, ci, bound) {
            (Some(v), Some([a, b]), _) if rises => format!(
                "90 % mission success from {v:.2} m/s mean wind up (95 % interval {a:.2} .. {b:.2} m/s): success rises with wind"
            ),
            (Some(v), Some([a, b]), _) => format!(
                "90 % mission success up to {v:.2} m/s mean wind (95 % interval {a:.2} .. {b:.2} m/s)"
            ),
            (_, _, Some(b)) => format!(
                "90 % mission success {} {} {:.2} m/s mean wind ({})",
                if rises { "from" } else { "up to" },
                if b.op == Side::Above { "more than" } else { "less than" },
                b.mps,
                self.reason(status, Some(b))
            ),
            _ => format!(
                "90 % wind limit not established: {}",
                self.reason(status, None)
            ),
        };
        if let (Some(v), Some([a, b]), ..) = self.at(50) {
            s += &format!("; 50 % at {v:.2} m/s ({a:.2} .. {b:.2})");
        }
        s
    }

    /// The 90 % speed in a table cell: "7.72 m/s (7.45 .. 7.99)",
    /// "from 4.10 m/s (...)" where success rises, "> 11.25 m/s", or why not.
    pub fn cell(&self) -> String {
        let from = if self.trend == Some(Trend::Rises) {
            "from "
        } else {
            ""
        };
        match self.at(90) {
            (Some(v), Some([a, b]), ..) => format!("{from}{v:.2} m/s ({a:.2} .. {b:.2})"),
            (_, _, _, Some(b)) => format!("{from}{} {:.2} m/s", b.op.symbol(), b.mps),
            (_, _, Status::TooFewFailures, _) => {
                format!("not established ({} failures)", self.failures)
            }
            (_, _, Status::TooFewSuccesses, _) => {
                format!("not established ({} successes)", self.successes)
            }
            _ => "not established (no trend)".into(),
        }
    }

    /// The established speeds on the trend's side, for figures:
    /// (success level, value, interval) and the bounds as (level, bound).
    pub fn drawn(&self) -> Drawn {
        let (mut values, mut bounds) = (Vec::new(), Vec::new());
        for level in [90, 50] {
            match self.at(level) {
                (Some(v), Some(ci), ..) => values.push((level, v, ci)),
                (.., Some(b)) => bounds.push((level, b)),
                _ => {}
            }
        }
        (values, bounds)
    }
}

/// Fits success against mean wind speed and bootstraps the limit speeds.
pub fn wind_limit(u: &[f64], ok: &[bool], seed: u64) -> WindLimit {
    let n = u.len();
    let successes = ok.iter().filter(|&&o| o).count();
    let failures = n - successes;
    let lo = u.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = u.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mut w = WindLimit {
        failures,
        successes,
        sampled_mps: (n > 0).then_some([lo, hi]),
        ..WindLimit::default()
    };
    // The rarer outcome decides.
    let status = if failures.min(successes) >= MIN_EVENTS {
        None
    } else if failures <= successes {
        Some(Status::TooFewFailures)
    } else {
        Some(Status::TooFewSuccesses)
    };
    let Some(f) = status.is_none().then(|| fit(u, ok)).flatten() else {
        let s = status.unwrap_or(Status::NoTrend);
        (w.p90_status, w.p50_status) = (s, s);
        w.note = Some(w.reason(s, None));
        return w;
    };
    let falls = f.b1 < 0.0;
    w.fit = Some(f);
    w.trend = Some(if falls { Trend::Falls } else { Trend::Rises });
    // Resamples of the trajectories, counted into the speed groups; a
    // resample whose fit does not go the full fit's way has no speeds.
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
                Some(b) if (b.b1 < 0.0) == falls && b.b1 != 0.0 => {
                    (b.speed_at(0.9), b.speed_at(0.5))
                }
                _ => (f64::NAN, f64::NAN),
            }
        })
        .collect();
    let interval = |pick: fn(&(f64, f64)) -> f64| -> Option<[f64; 2]> {
        let mut v: Vec<f64> = limits.iter().map(pick).filter(|x| x.is_finite()).collect();
        // Resamples without the trend count as unbounded: too many and
        // there is no interval.
        if v.len() < RESAMPLES * 95 / 100 {
            return None;
        }
        v.sort_by(f64::total_cmp);
        Some([super::percentile(&v, 2.5), super::percentile(&v, 97.5)])
    };
    let j90 = judge(f.speed_at(0.9), interval(|l| l.0), lo, hi);
    let j50 = judge(f.speed_at(0.5), interval(|l| l.1), lo, hi);
    if falls {
        (w.p90, w.p90_ci95, w.p50, w.p50_ci95) = (j90.0, j90.1, j50.0, j50.1);
    } else {
        (w.min_p90, w.min_p90_ci95, w.min_p50, w.min_p50_ci95) = (j90.0, j90.1, j50.0, j50.1);
    }
    (w.p90_status, w.p90_bound, w.p50_status, w.p50_bound) = (j90.2, j90.3, j50.2, j50.3);
    let notes: Vec<String> = [("90 %", j90), ("50 %", j50)]
        .iter()
        .filter(|(_, j)| j.2 != Status::Established)
        .map(|(level, j)| format!("{level} success: {}", w.reason(j.2, j.3)))
        .collect();
    w.note = (!notes.is_empty()).then(|| notes.join("; "));
    w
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
        assert_eq!(w.trend, Some(Trend::Falls));
    }

    #[test]
    fn no_limit_from_too_few_events() {
        let u = [3.0, 4.0, 5.0];
        let w = wind_limit(&u, &[true; 3], 1);
        assert_eq!(w.p90_status, Status::TooFewFailures);
        assert!(w.p90.is_none() && w.note.unwrap().contains("every trajectory succeeded"));
        let w = wind_limit(&u, &[false; 3], 1);
        assert_eq!(w.p90_status, Status::TooFewSuccesses);
        assert!(
            w.headline().contains("no trajectory succeeded"),
            "{}",
            w.headline()
        );
        // 3 failures in 200, all in strong wind: a fit would place a limit,
        // but three events cannot carry it.
        let u: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let ok: Vec<bool> = (0..200).map(|i| i < 197).collect();
        let w = wind_limit(&u, &ok, 1);
        assert_eq!(
            (w.p90_status, w.p90, w.fit),
            (Status::TooFewFailures, None, None)
        );
        assert!(
            w.headline()
                .contains("3 failures of 200, fewer than the 10"),
            "{}",
            w.headline()
        );
        assert_eq!(w.cell(), "not established (3 failures)");
    }

    #[test]
    fn a_limit_beyond_the_sampled_winds_is_a_bound() {
        // 90 % success at 14 m/s, winds sampled up to 12 m/s.
        let truth = Logistic {
            b0: 9.0_f64.ln() + 0.5 * 14.0,
            b1: -0.5,
        };
        let (u, ok) = synthetic(4000, truth, 4);
        let w = wind_limit(&u, &ok, 2);
        let hi = w.sampled_mps.unwrap()[1];
        assert!(w.failures >= MIN_EVENTS, "{w:?}");
        assert_eq!(
            (w.p90, w.p90_status),
            (None, Status::BeyondSampled),
            "{w:?}"
        );
        let b = w.p90_bound.unwrap();
        assert!(b.op == Side::Above && b.mps <= hi, "{w:?}");
        assert!(w.cell().starts_with("> "), "{}", w.cell());
        assert!(
            w.headline().contains("up to more than "),
            "{}",
            w.headline()
        );
        let json = serde_json::to_value(&w).unwrap();
        assert_eq!(json["p90_status"], "beyond_sampled");
        assert_eq!(json["p90_bound"]["op"], ">");
    }

    #[test]
    fn rising_success_gives_the_minimum_wind() {
        // A sail that needs wind: 50 % at 4 m/s, 90 % at 4 + ln 9 / 2.
        let truth = Logistic { b0: -8.0, b1: 2.0 };
        let (u, ok) = synthetic(4000, truth, 6);
        let w = wind_limit(&u, &ok, 3);
        assert_eq!(w.trend, Some(Trend::Rises));
        assert!(w.p90.is_none() && w.p50.is_none(), "{w:?}");
        let v = w.min_p90.unwrap();
        assert!((v - truth.speed_at(0.9)).abs() < 0.15, "{w:?}");
        let ci = w.min_p90_ci95.unwrap();
        assert!(
            ci[0] < truth.speed_at(0.9) && truth.speed_at(0.9) < ci[1],
            "{ci:?}"
        );
        assert!(w.cell().starts_with("from "), "{}", w.cell());
        assert!(w.headline().contains("rises with wind"), "{}", w.headline());
    }

    #[test]
    fn a_flat_success_has_no_trend() {
        let (u, ok) = synthetic(500, Logistic { b0: 0.0, b1: 0.0 }, 2);
        let w = wind_limit(&u, &ok, 3);
        assert!(
            w.p90.is_none() && w.min_p90.is_none() && w.note.is_some(),
            "{w:?}"
        );
        assert_ne!(w.p90_status, Status::Established);
    }
}
