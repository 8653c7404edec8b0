//! Mission success against mean wind speed: the shape of the curve that
//! the data support, its confidence band, and the winds where success holds
//! a level (MODEL.md sections 14 and 18).
//!
//! 1. A logistic in the wind speed (a straight line in the log-odds) is
//!    accepted only where two checks pass, each at the 5 % level:
//!    - monotonicity: the likelihood ratio of the best unimodal step curve
//!      (a rise then a fall, or a fall then a rise) against the best
//!      monotone one (both by pool-adjacent-violators over the speed
//!      groups), its p-value from `MONOTONE_RESAMPLES` parametric resamples
//!      of the monotone fit (Robertson, Wright & Dykstra, "Order Restricted
//!      Statistical Inference", 1988, ch. 1-2);
//!    - goodness of fit: Hosmer-Lemeshow, up to `HL_GROUPS` groups by fitted
//!      probability, chi-square on g - 2 degrees of freedom (Hosmer,
//!      Lemeshow & Sturdivant, "Applied Logistic Regression", 3rd ed. 2013,
//!      section 5.2.2), the groups of equal expected count of the rarer
//!      outcome, at least `HL_EVENTS` each; and the logistic's shape: a
//!      quadratic term in the log-odds must not improve it (the likelihood
//!      ratio on one degree of freedom).
//! 2. Otherwise a penalised-spline logistic (Eilers & Marx, Stat. Sci. 11,
//!    1996): cubic B-splines on `SEGMENTS` equal segments of the sampled
//!    winds, a second-difference penalty (whose unpenalised limit is the
//!    logistic itself), the smoothing chosen by the Laplace approximate
//!    restricted likelihood (REML, Wood, "Generalized Additive Models", 2nd
//!    ed. 2017, section 6.2). The spline passes its check where its own
//!    Hosmer-Lemeshow test does.
//!
//! The band is pointwise, 95 %, on the log-odds: eta(U) +- 1.96 se(U), with
//! se from the inverse of the penalised information (X'WX + S)^-1 (the
//! Bayesian covariance for the spline, Wood 2017 section 6.10). The winds
//! where success holds a level are those where the fit is at least that
//! level; each end of such a range that lies inside the sampled winds is a
//! limit, and its 95 % interval is the stretch of wind around it where the
//! level lies inside the band. For the logistic that stretch is Fieller's
//! interval for the inverse prediction (Collett, "Modelling Binary Data",
//! 2nd ed. 2003, section 4.2); its inner end is where the band's lower edge
//! reaches the level, so the band shows success of at least the level over
//! the range up to the interval's inner end.

use super::binomial::wilson;
use super::logistic::Groups;
use super::sensitivity::spd_inverse;
use rand::SeedableRng;
use rand_chacha::ChaCha8Rng;
use rand_distr::{Binomial, Distribution};
use serde::{Deserialize, Serialize};
use statrs::distribution::{ChiSquared, ContinuousCDF};

/// The two-sided 95 % normal quantile.
pub const Z95: f64 = 1.959_963_984_540_054;
/// The size of each check: a shape is refused where its p-value is below.
pub const CHECK_LEVEL: f64 = 0.05;
/// Groups of the Hosmer-Lemeshow test.
pub const HL_GROUPS: usize = 10;
/// Parametric resamples of the monotonicity test's p-value.
pub const MONOTONE_RESAMPLES: usize = 199;
/// Equal segments of the sampled winds the spline is built on.
pub const SEGMENTS: usize = 10;
/// Ridge on the standardised slope of the logistic (a penalty RIDGE b^2 / 2
/// on the log-likelihood): it keeps the slope finite when the outcomes
/// separate perfectly, and with a few hundred trajectories its pull on a
/// real slope is far below the sampling error.
pub const RIDGE: f64 = 1e-2;
/// Points at which the band is evaluated across the sampled winds.
const GRID: usize = 400;
/// Points of the band written to `summary.json` for the figures.
pub const BAND_POINTS: usize = 101;

/// The curve the envelope was fitted with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Shape {
    /// A logistic in the mean wind speed: both checks passed.
    Logistic,
    /// A penalised-spline logistic: the logistic failed a check.
    Spline,
}

impl Shape {
    pub fn words(self) -> &'static str {
        match self {
            Self::Logistic => "logistic fit",
            Self::Spline => "penalised-spline fit",
        }
    }
}

/// A test statistic and its p-value.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Test {
    pub statistic: f64,
    pub p: f64,
}

impl Test {
    pub fn passes(&self) -> bool {
        !(self.p < CHECK_LEVEL)
    }
}

/// The checks that chose the shape, as `summary.json` writes them.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct Checks {
    /// Unimodal against monotone step curves: twice the log-likelihood
    /// gained by letting success rise and fall, and its parametric p-value.
    pub monotone: Option<Test>,
    /// Whether the better unimodal curve peaks (rises then falls) rather
    /// than dips.
    pub peaks: Option<bool>,
    /// Hosmer-Lemeshow of the logistic, and its degrees of freedom.
    pub logistic_hl: Option<Test>,
    pub logistic_hl_df: Option<usize>,
    /// The likelihood ratio of a quadratic against the linear log-odds.
    pub logistic_curvature: Option<Test>,
    /// Hosmer-Lemeshow of the spline, where it was fitted.
    pub spline_hl: Option<Test>,
    /// The spline's effective degrees of freedom and smoothing parameter.
    pub spline_edf: Option<f64>,
    pub spline_lambda: Option<f64>,
}

impl Checks {
    /// The checks in one clause: "monotone (p = 0.41), logistic fits
    /// (Hosmer-Lemeshow p = 0.52)".
    pub fn words(&self) -> String {
        let mut s = Vec::new();
        if let Some(t) = self.monotone {
            s.push(if t.passes() {
                format!("monotone (p = {:.2})", t.p)
            } else {
                format!(
                    "not monotone: success {} with wind (p = {:.3})",
                    if self.peaks == Some(true) {
                        "rises and falls"
                    } else {
                        "falls and rises"
                    },
                    t.p
                )
            });
        }
        if self.logistic_hl.is_none() && self.monotone.is_some() {
            s.push("too few events to test the logistic's fit".into());
        }
        if let Some(t) = self.logistic_hl {
            s.push(format!(
                "the logistic {} (Hosmer-Lemeshow p = {:.3})",
                if t.passes() { "fits" } else { "does not fit" },
                t.p
            ));
        }
        if let Some(t) = self.logistic_curvature.filter(|t| !t.passes()) {
            s.push(format!(
                "a curved log-odds fits better than the logistic's line (p = {:.3})",
                t.p
            ));
        }
        if let Some(t) = self.spline_hl {
            s.push(format!(
                "the spline ({:.1} degrees of freedom) {} (p = {:.3})",
                self.spline_edf.unwrap_or(f64::NAN),
                if t.passes() { "fits" } else { "does not fit" },
                t.p
            ));
        }
        s.join("; ")
    }
}

/// The speeds a fit is written in terms of.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Basis {
    /// 1, z, ..., z^degree, with z the speed standardised by the groups'
    /// mean and standard deviation.
    Poly { degree: usize, mean: f64, sd: f64 },
    /// Cubic B-splines on `SEGMENTS` equal segments of lo..hi.
    Spline { lo: f64, hi: f64 },
}

impl Basis {
    pub fn len(&self) -> usize {
        match self {
            Self::Poly { degree, .. } => degree + 1,
            Self::Spline { .. } => SEGMENTS + 3,
        }
    }

    /// The basis functions at speed `u`.
    pub fn row(&self, u: f64) -> Vec<f64> {
        let mut r = vec![0.0; self.len()];
        match *self {
            Self::Poly { mean, sd, .. } => {
                let z = (u - mean) / sd;
                let mut x = 1.0;
                for v in r.iter_mut() {
                    *v = x;
                    x *= z;
                }
            }
            Self::Spline { lo, hi } => {
                // Uniform cubic B-splines: on segment s with local t in
                // [0, 1], functions s..s+3 are non-zero.
                let h = (hi - lo) / SEGMENTS as f64;
                let x = ((u - lo) / h).clamp(0.0, SEGMENTS as f64);
                let s = (x.floor() as usize).min(SEGMENTS - 1);
                let t = x - s as f64;
                r[s] = (1.0 - t).powi(3) / 6.0;
                r[s + 1] = (3.0 * t.powi(3) - 6.0 * t * t + 4.0) / 6.0;
                r[s + 2] = (-3.0 * t.powi(3) + 3.0 * t * t + 3.0 * t + 1.0) / 6.0;
                r[s + 3] = t.powi(3) / 6.0;
            }
        }
        r
    }

    /// The penalty matrix S of the log-likelihood's penalty beta' S beta / 2.
    fn penalty(&self, lambda: f64) -> Vec<Vec<f64>> {
        let k = self.len();
        let mut s = vec![vec![0.0; k]; k];
        match self {
            Self::Poly { .. } => {
                for (i, row) in s.iter_mut().enumerate().skip(1) {
                    row[i] = RIDGE;
                }
            }
            Self::Spline { .. } => {
                // lambda D'D with D the second differences.
                for j in 0..k - 2 {
                    let d = [(j, 1.0), (j + 1, -2.0), (j + 2, 1.0)];
                    for &(a, da) in &d {
                        for &(b, db) in &d {
                            s[a][b] += lambda * da * db;
                        }
                    }
                }
            }
        }
        s
    }
}

/// A fitted curve of success against mean wind, with its covariance.
#[derive(Clone, Debug, PartialEq)]
pub struct Fit {
    pub basis: Basis,
    pub beta: Vec<f64>,
    /// (X'WX + S)^-1 at the fit.
    pub cov: Vec<Vec<f64>>,
    pub loglik: f64,
    /// Effective degrees of freedom, tr((X'WX + S)^-1 X'WX).
    pub edf: f64,
    /// X'WX at the fit.
    pub info: Vec<Vec<f64>>,
}

impl Fit {
    /// X'WX + S, the penalised information.
    fn hessian(&self, s: &[Vec<f64>]) -> Vec<Vec<f64>> {
        self.info
            .iter()
            .zip(s)
            .map(|(a, b)| a.iter().zip(b).map(|(x, y)| x + y).collect())
            .collect()
    }

    /// The log-odds of success at speed `u`.
    pub fn eta(&self, u: f64) -> f64 {
        self.basis
            .row(u)
            .iter()
            .zip(&self.beta)
            .map(|(x, b)| x * b)
            .sum()
    }
    /// The log-odds and its standard error at `u`.
    pub fn eta_se(&self, u: f64) -> (f64, f64) {
        let x = self.basis.row(u);
        let eta = x.iter().zip(&self.beta).map(|(x, b)| x * b).sum();
        let mut v = 0.0;
        for (i, xi) in x.iter().enumerate().filter(|(_, x)| **x != 0.0) {
            for (j, xj) in x.iter().enumerate() {
                v += xi * self.cov[i][j] * xj;
            }
        }
        (eta, v.max(0.0).sqrt())
    }
    pub fn p(&self, u: f64) -> f64 {
        expit(self.eta(u))
    }
}

pub fn expit(x: f64) -> f64 {
    1.0 / (1.0 + (-x).exp())
}

pub fn logit(p: f64) -> f64 {
    (p / (1.0 - p)).ln()
}

/// ln(1 + e^x) without overflow.
fn softplus(x: f64) -> f64 {
    x.max(0.0) + (-x.abs()).exp().ln_1p()
}

/// The binomial log-likelihood of the groups at log-odds `eta`.
fn loglik(g: &Groups, eta: &[f64]) -> f64 {
    eta.iter()
        .zip(g.ok.iter().zip(&g.n))
        .map(|(&e, (&k, &n))| k * e - n * softplus(e))
        .sum()
}

/// Maximises the penalised log-likelihood by Newton's method with step
/// halving. `None` when the information matrix is singular.
pub fn penalised(g: &Groups, basis: Basis, s: &[Vec<f64>], start: Option<&[f64]>) -> Option<Fit> {
    let k = basis.len();
    let x: Vec<Vec<f64>> = g.speed.iter().map(|&u| basis.row(u)).collect();
    let eta_of = |b: &[f64]| -> Vec<f64> {
        x.iter()
            .map(|r| r.iter().zip(b).map(|(x, b)| x * b).sum())
            .collect()
    };
    let quad = |b: &[f64]| -> f64 {
        (0..k)
            .map(|i| (0..k).map(|j| b[i] * s[i][j] * b[j]).sum::<f64>())
            .sum()
    };
    let objective = |b: &[f64]| loglik(g, &eta_of(b)) - 0.5 * quad(b);
    // The information X'WX at `b`, and the gradient of the objective.
    let info = |b: &[f64]| -> (Vec<Vec<f64>>, Vec<f64>) {
        let (mut h, mut grad) = (vec![vec![0.0; k]; k], vec![0.0; k]);
        for ((r, e), (&ki, &ni)) in x.iter().zip(eta_of(b)).zip(g.ok.iter().zip(&g.n)) {
            let p = expit(e);
            let w = ni * p * (1.0 - p);
            let res = ki - ni * p;
            for i in 0..k {
                if r[i] == 0.0 {
                    continue;
                }
                grad[i] += r[i] * res;
                for j in 0..k {
                    h[i][j] += w * r[i] * r[j];
                }
            }
        }
        for i in 0..k {
            grad[i] -= (0..k).map(|j| s[i][j] * b[j]).sum::<f64>();
        }
        (h, grad)
    };
    let plus = |a: &[Vec<f64>]| -> Vec<Vec<f64>> {
        (0..k)
            .map(|i| (0..k).map(|j| a[i][j] + s[i][j]).collect())
            .collect()
    };
    let mut beta = start.map_or_else(|| vec![0.0; k], <[f64]>::to_vec);
    let mut f0 = objective(&beta);
    for _ in 0..200 {
        let (h, grad) = info(&beta);
        let hinv = spd_inverse(&plus(&h))?;
        let step: Vec<f64> = (0..k)
            .map(|i| (0..k).map(|j| hinv[i][j] * grad[j]).sum())
            .collect();
        let mut t = 1.0;
        let (mut next, mut f1);
        loop {
            next = beta
                .iter()
                .zip(&step)
                .map(|(b, d)| b + t * d)
                .collect::<Vec<_>>();
            f1 = objective(&next);
            if f1 >= f0 - 1e-12 * f0.abs() || t < 1e-8 {
                break;
            }
            t *= 0.5;
        }
        let moved = step.iter().fold(0.0f64, |m, d| m.max((t * d).abs()));
        beta = next;
        f0 = f1;
        if moved < 1e-9 {
            break;
        }
    }
    let (h, _) = info(&beta);
    let cov = spd_inverse(&plus(&h))?;
    let edf = (0..k)
        .map(|i| (0..k).map(|j| cov[i][j] * h[j][i]).sum::<f64>())
        .sum();
    let loglik = loglik(g, &eta_of(&beta));
    beta.iter().all(|b| b.is_finite()).then_some(Fit {
        basis,
        beta,
        cov,
        loglik,
        edf,
        info: h,
    })
}

/// The weighted mean and standard deviation of the groups' speeds.
fn moments(g: &Groups) -> (f64, f64) {
    let total: f64 = g.n.iter().sum();
    let mean = g.speed.iter().zip(&g.n).map(|(u, n)| u * n).sum::<f64>() / total;
    let var = g
        .speed
        .iter()
        .zip(&g.n)
        .map(|(u, n)| n * (u - mean).powi(2))
        .sum::<f64>()
        / total;
    (mean, var.sqrt())
}

/// The logistic (degree 1) or quadratic (degree 2) in the log-odds.
pub fn poly(g: &Groups, degree: usize) -> Option<Fit> {
    let (mean, sd) = moments(g);
    if !(sd > 0.0) {
        return None;
    }
    let basis = Basis::Poly { degree, mean, sd };
    penalised(g, basis, &basis.penalty(0.0), None)
}

/// The log-determinant of a symmetric positive definite matrix, by its
/// Cholesky factor; `None` when it is not positive definite.
fn log_det(a: &[Vec<f64>]) -> Option<f64> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    let mut sum = 0.0;
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 0.0) {
                    return None;
                }
                l[i][i] = d.sqrt();
                sum += 2.0 * l[i][i].ln();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    Some(sum)
}

/// The penalised spline at the smoothing parameter of greatest Laplace
/// approximate restricted likelihood (REML; Wood, J. R. Stat. Soc. B 73,
/// 2011): l(b) - b'Sb/2 + (K - 2) ln(lambda)/2 - ln|X'WX + S|/2, the K - 2
/// penalised directions of the second differences; tried from smooth to
/// rough over 10^8 .. 10^-2 in half decades. With that parameter.
pub fn spline(g: &Groups) -> Option<(Fit, f64)> {
    let lo = g.speed.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = g.speed.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    if !(hi > lo) {
        return None;
    }
    let basis = Basis::Spline { lo, hi };
    let k = basis.len();
    let mut best: Option<(f64, f64, Fit)> = None;
    let mut start: Option<Vec<f64>> = None;
    for e in 0..=20 {
        let lambda = 10f64.powf(8.0 - 0.5 * e as f64);
        let s = basis.penalty(lambda);
        let Some(f) = penalised(g, basis, &s, start.as_deref()) else {
            continue;
        };
        start = Some(f.beta.clone());
        let Some(h) = log_det(&f.hessian(&s)) else {
            continue;
        };
        let quad: f64 = (0..k)
            .map(|i| (0..k).map(|j| f.beta[i] * s[i][j] * f.beta[j]).sum::<f64>())
            .sum();
        let reml = f.loglik - 0.5 * quad + 0.5 * (k - 2) as f64 * lambda.ln() - 0.5 * h;
        if best.as_ref().is_none_or(|b| reml > b.0) {
            best = Some((reml, lambda, f));
        }
    }
    best.map(|b| (b.2, b.1))
}

/// The penalised spline over lo..hi at the smoothing parameter `lambda`
/// (a resample refits at the full run's).
pub fn spline_with(g: &Groups, lo: f64, hi: f64, lambda: f64) -> Option<Fit> {
    let basis = Basis::Spline { lo, hi };
    penalised(g, basis, &basis.penalty(lambda), None)
}

/// Fewest expected events of the rarer outcome per Hosmer-Lemeshow group
/// (Cochran's rule for a chi-square cell).
pub const HL_EVENTS: f64 = 5.0;

/// Hosmer-Lemeshow: the groups ordered by fitted probability `p` and cut
/// into at most `HL_GROUPS` of about equal expected count of the outcome
/// rarer at each probability (n min(p, 1 - p), summed), at least
/// `HL_EVENTS` each, so that each group expects both outcomes at least
/// about that often (Cochran's rule); the statistic
/// sum (O - E)^2 / (E (1 - E/N)) on (groups - 2) degrees of freedom.
/// Groups of equal trajectory count would put a run's few failures in one
/// group and leave the test blind to them. `None` where there are too few
/// events for three groups.
pub fn hosmer_lemeshow(g: &Groups, p: &[f64]) -> Option<(Test, usize)> {
    let mut order: Vec<usize> = (0..p.len()).collect();
    order.sort_by(|&a, &b| p[a].total_cmp(&p[b]));
    // Each trajectory counts by its expected count of the outcome rarer at
    // its probability, so that every group expects both outcomes.
    let weight = |i: usize| g.n[i] * p[i].min(1.0 - p[i]);
    let expected: f64 = (0..p.len()).map(weight).sum();
    let groups = ((expected / HL_EVENTS).floor() as usize).min(HL_GROUPS);
    if groups < 3 {
        return None;
    }
    let mut cells = vec![(0.0, 0.0, 0.0); groups];
    let mut before = 0.0;
    for &i in &order {
        let w = weight(i);
        let d = (((before + 0.5 * w) / expected * groups as f64) as usize).min(groups - 1);
        cells[d].0 += g.ok[i];
        cells[d].1 += g.n[i] * p[i];
        cells[d].2 += g.n[i];
        before += w;
    }
    let used: Vec<&(f64, f64, f64)> = cells.iter().filter(|c| c.2 > 0.0).collect();
    let df = used.len().checked_sub(2).filter(|&d| d > 0)?;
    let statistic: f64 = used
        .iter()
        .map(|&&(o, e, m)| {
            let v = e * (1.0 - e / m);
            if v > 0.0 {
                (o - e).powi(2) / v
            } else {
                0.0
            }
        })
        .sum();
    let p = ChiSquared::new(df as f64).ok()?.sf(statistic);
    Some((Test { statistic, p }, df))
}

/// The binomial log-likelihood of a block of `k` successes in `n` at its
/// own rate.
fn block_ll(k: f64, n: f64) -> f64 {
    let term = |a: f64| if a > 0.0 { a * (a / n).ln() } else { 0.0 };
    term(k) + term(n - k)
}

/// The log-likelihood of the best monotone step curve over each prefix of
/// the groups (`out[m]` over the first m; `out[0] = 0`), non-decreasing or
/// non-increasing, by pool-adjacent-violators; with the fitted rates of the
/// whole.
fn isotonic(k: &[f64], n: &[f64], rising: bool) -> (Vec<f64>, Vec<f64>) {
    let mut blocks: Vec<(f64, f64, usize)> = Vec::new();
    let (mut total, mut out) = (0.0, vec![0.0]);
    let violates = |a: &(f64, f64, usize), b: &(f64, f64, usize)| {
        let (ra, rb) = (a.0 / a.1, b.0 / b.1);
        if rising {
            ra > rb
        } else {
            ra < rb
        }
    };
    for (&ki, &ni) in k.iter().zip(n) {
        let mut b = (ki, ni, 1);
        total += block_ll(ki, ni);
        while let Some(a) = blocks.last().filter(|a| violates(a, &b)).copied() {
            blocks.pop();
            total -= block_ll(a.0, a.1) + block_ll(b.0, b.1);
            b = (a.0 + b.0, a.1 + b.1, a.2 + b.2);
            total += block_ll(b.0, b.1);
        }
        blocks.push(b);
        out.push(total);
    }
    let rates = blocks
        .iter()
        .flat_map(|b| std::iter::repeat_n(b.0 / b.1, b.2))
        .collect();
    (out, rates)
}

/// Twice the log-likelihood a unimodal step curve gains over a monotone
/// one; whether the better unimodal curve peaks; the monotone fit's rates.
fn unimodal_gain(k: &[f64], n: &[f64]) -> (f64, bool, Vec<f64>) {
    let m = k.len();
    let rev = |v: &[f64]| v.iter().rev().copied().collect::<Vec<f64>>();
    let (kr, nr) = (rev(k), rev(n));
    let (up, up_rates) = isotonic(k, n, true);
    let (down, down_rates) = isotonic(k, n, false);
    // A curve falling over groups i.. rises over the reversed suffix.
    let (up_rev, _) = isotonic(&kr, &nr, true);
    let (down_rev, _) = isotonic(&kr, &nr, false);
    let peak = (0..=m)
        .map(|i| up[i] + up_rev[m - i])
        .fold(f64::NEG_INFINITY, f64::max);
    let dip = (0..=m)
        .map(|i| down[i] + down_rev[m - i])
        .fold(f64::NEG_INFINITY, f64::max);
    let (mono, rates) = if up[m] >= down[m] {
        (up[m], up_rates)
    } else {
        (down[m], down_rates)
    };
    (2.0 * (peak.max(dip) - mono).max(0.0), peak >= dip, rates)
}

/// The monotonicity test: the unimodal gain and its p-value from
/// `MONOTONE_RESAMPLES` outcome sets drawn from the monotone fit.
pub fn monotonicity(g: &Groups, seed: u64) -> (Test, bool) {
    let (gain, peaks, rates) = unimodal_gain(&g.ok, &g.n);
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let mut above = 0usize;
    let mut k = vec![0.0; rates.len()];
    for _ in 0..MONOTONE_RESAMPLES {
        for ((ki, &p), &n) in k.iter_mut().zip(&rates).zip(&g.n) {
            *ki = match Binomial::new(n as u64, p.clamp(0.0, 1.0)) {
                Ok(b) => b.sample(&mut rng) as f64,
                Err(_) => n * p,
            };
        }
        if unimodal_gain(&k, &g.n).0 >= gain - 1e-9 {
            above += 1;
        }
    }
    let p = (1 + above) as f64 / (1 + MONOTONE_RESAMPLES) as f64;
    (Test { statistic: gain, p }, peaks)
}

/// The fit the data support and the checks that chose it; `None` when no
/// fit passes (then the run gives the bins).
pub fn assess(g: &Groups, seed: u64) -> (Option<(Shape, Fit)>, Checks) {
    let mut checks = Checks::default();
    let (mono, peaks) = monotonicity(g, seed);
    checks.monotone = Some(mono);
    checks.peaks = Some(peaks);
    let logistic = poly(g, 1);
    if let Some(f) = &logistic {
        let p: Vec<f64> = g.speed.iter().map(|&u| f.p(u)).collect();
        if let Some((t, df)) = hosmer_lemeshow(g, &p) {
            checks.logistic_hl = Some(t);
            checks.logistic_hl_df = Some(df);
        }
    }
    // The logistic's shape: a quadratic term in the log-odds must not
    // improve it (the likelihood ratio on one degree of freedom). A
    // survey's success stays near 1 and then drops faster than a logistic
    // can, which Hosmer-Lemeshow with a few failures does not see.
    if let (Some(l), Some(q)) = (&logistic, poly(g, 2)) {
        let statistic = (2.0 * (q.loglik - l.loglik)).max(0.0);
        if let Ok(chi) = ChiSquared::new(1.0) {
            checks.logistic_curvature = Some(Test {
                statistic,
                p: chi.sf(statistic),
            });
        }
    }
    let fits = checks.logistic_hl.is_none_or(|t| t.passes())
        && checks.logistic_curvature.is_none_or(|t| t.passes());
    if let (Some(f), true, true) = (logistic, mono.passes(), fits) {
        return (Some((Shape::Logistic, f)), checks);
    }
    let Some((s, lambda)) = spline(g) else {
        return (None, checks);
    };
    let p: Vec<f64> = g.speed.iter().map(|&u| s.p(u)).collect();
    let hl = hosmer_lemeshow(g, &p).map(|h| h.0);
    checks.spline_hl = hl;
    checks.spline_edf = Some(s.edf);
    checks.spline_lambda = Some(lambda);
    if hl.is_some_and(|t| !t.passes()) {
        return (None, checks);
    }
    (Some((Shape::Spline, s)), checks)
}

/// One end of a range of winds: where the fit crosses the level, with the
/// stretch around it where the level lies inside the band (each side
/// infinite where the stretch reaches the sampled edge).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Crossing {
    pub mps: f64,
    pub ci: [f64; 2],
}

/// A range of winds where the fit is at least the level; `None` at an end
/// that is the edge of the sampled winds rather than a crossing.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Span {
    pub from: Option<Crossing>,
    pub to: Option<Crossing>,
    /// The range's winds, m/s (a crossing or the sampled edge).
    pub lo_mps: f64,
    pub hi_mps: f64,
}

/// The ranges of `lo..hi` where the fit's success is at least `level`,
/// with the band's interval of each crossing.
pub fn spans(f: &Fit, level: f64, lo: f64, hi: f64) -> Vec<Span> {
    let target = logit(level);
    let at = |i: usize| lo + (hi - lo) * i as f64 / GRID as f64;
    let held: Vec<bool> = (0..=GRID).map(|i| f.eta(at(i)) >= target).collect();
    // Bisection of a sign change of `h` between a (sign of h(a)) and b.
    let bisect = |h: &dyn Fn(f64) -> f64, mut a: f64, mut b: f64| {
        let sa = h(a) >= 0.0;
        for _ in 0..60 {
            let m = 0.5 * (a + b);
            if (h(m) >= 0.0) == sa {
                a = m;
            } else {
                b = m;
            }
        }
        0.5 * (a + b)
    };
    let inside = |u: f64| {
        let (e, se) = f.eta_se(u);
        Z95 * se - (e - target).abs()
    };
    let crossing = |i: usize| -> Crossing {
        let mps = bisect(&|u| f.eta(u) - target, at(i), at(i + 1));
        // Walk out from the crossing while the level lies inside the band.
        let (mut a, mut b) = (f64::NEG_INFINITY, f64::INFINITY);
        let mut j = i;
        loop {
            if inside(at(j)) < 0.0 {
                a = bisect(&inside, at(j), at(j + 1).min(mps));
                break;
            }
            if j == 0 {
                break;
            }
            j -= 1;
        }
        let mut j = i + 1;
        loop {
            if inside(at(j)) < 0.0 {
                b = bisect(&inside, at(j), at(j - 1).max(mps));
                break;
            }
            if j == GRID {
                break;
            }
            j += 1;
        }
        Crossing {
            mps,
            ci: [a.min(mps), b.max(mps)],
        }
    };
    let mut out = Vec::new();
    let mut i = 0;
    while i <= GRID {
        if !held[i] {
            i += 1;
            continue;
        }
        let start = i;
        while i < GRID && held[i + 1] {
            i += 1;
        }
        let from = (start > 0).then(|| crossing(start - 1));
        let to = (i < GRID).then(|| crossing(i));
        out.push(Span {
            from,
            to,
            lo_mps: from.map_or(lo, |c| c.mps),
            hi_mps: to.map_or(hi, |c| c.mps),
        });
        i += 1;
    }
    out
}

/// The fit and its band at `BAND_POINTS` speeds across lo..hi:
/// [speed m/s, success, band's lower edge, band's upper edge].
pub fn band(f: &Fit, lo: f64, hi: f64) -> Vec<[f64; 4]> {
    (0..BAND_POINTS)
        .map(|i| {
            let u = lo + (hi - lo) * i as f64 / (BAND_POINTS - 1) as f64;
            let (e, se) = f.eta_se(u);
            [u, expit(e), expit(e - Z95 * se), expit(e + Z95 * se)]
        })
        .collect()
}

/// A bin of mean wind with its trajectories, successes and 95 % Wilson
/// interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bin {
    pub from_mps: f64,
    pub to_mps: f64,
    pub trajectories: usize,
    pub completed: usize,
    pub ci95: [f64; 2],
}

/// Bins of mean wind: 0.5 m/s wide, widened by doubling until there are at
/// most 30, starting at a multiple of the width.
pub fn bin_edges(u: &[f64]) -> Vec<(f64, f64)> {
    let u: Vec<f64> = u.iter().copied().filter(|x| x.is_finite()).collect();
    if u.is_empty() {
        return Vec::new();
    }
    let lo = u.iter().cloned().fold(f64::MAX, f64::min);
    let hi = u.iter().cloned().fold(f64::MIN, f64::max);
    let mut width = 0.5;
    while (hi - lo) / width > 30.0 {
        width *= 2.0;
    }
    let start = (lo / width).floor() * width;
    let n = (((hi - start) / width).floor() as usize + 1).max(1);
    (0..n)
        .map(|i| (start + i as f64 * width, start + (i + 1) as f64 * width))
        .collect()
}

/// The trajectories binned by mean wind, with Wilson intervals; empty bins
/// left out.
pub fn bins(u: &[f64], ok: &[bool]) -> Vec<Bin> {
    let edges = bin_edges(u);
    let Some(&(start, end)) = edges.first() else {
        return Vec::new();
    };
    let w = end - start;
    let mut counts = vec![(0usize, 0usize); edges.len()];
    for (&x, &o) in u.iter().zip(ok) {
        let i = ((x - start) / w).floor();
        if x.is_finite() && i >= 0.0 && (i as usize) < edges.len() {
            counts[i as usize].0 += 1;
            counts[i as usize].1 += o as usize;
        }
    }
    edges
        .iter()
        .zip(counts)
        .filter(|(_, c)| c.0 > 0)
        .map(|(&(a, b), (n, k))| Bin {
            from_mps: a,
            to_mps: b,
            trajectories: n,
            completed: k,
            ci95: wilson(k, n),
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The best monotone step curve by brute force over every partition
    /// into blocks (small n): pool-adjacent-violators must match it.
    #[test]
    fn pool_adjacent_violators_is_the_best_monotone_curve() {
        let k = [3.0, 1.0, 4.0, 1.0, 5.0, 2.0];
        let n = [5.0, 4.0, 6.0, 3.0, 7.0, 6.0];
        let m = k.len();
        for rising in [true, false] {
            let mut best = f64::NEG_INFINITY;
            for cuts in 0u32..(1 << (m - 1)) {
                let (mut blocks, mut start) = (Vec::new(), 0);
                for i in 0..m {
                    if i == m - 1 || cuts & (1 << i) != 0 {
                        let kb: f64 = k[start..=i].iter().sum();
                        let nb: f64 = n[start..=i].iter().sum();
                        blocks.push((kb, nb));
                        start = i + 1;
                    }
                }
                let ordered = blocks.windows(2).all(|w| {
                    let (a, b) = (w[0].0 / w[0].1, w[1].0 / w[1].1);
                    if rising {
                        a <= b
                    } else {
                        a >= b
                    }
                });
                if ordered {
                    best = best.max(blocks.iter().map(|b| block_ll(b.0, b.1)).sum());
                }
            }
            let (prefix, rates) = isotonic(&k, &n, rising);
            assert!(
                (prefix[m] - best).abs() < 1e-9,
                "{rising}: {} against {best}",
                prefix[m]
            );
            assert_eq!(rates.len(), m);
        }
    }

    #[test]
    fn b_splines_sum_to_one_and_the_penalty_spares_a_line() {
        let b = Basis::Spline { lo: 1.0, hi: 9.0 };
        for i in 0..=80 {
            let r = b.row(1.0 + 0.1 * i as f64);
            assert!((r.iter().sum::<f64>() - 1.0).abs() < 1e-12);
        }
        // Second differences vanish on coefficients linear in the index.
        let s = b.penalty(1.0);
        let line: Vec<f64> = (0..b.len()).map(|j| 2.0 - 0.5 * j as f64).collect();
        let q: f64 = (0..b.len())
            .map(|i| {
                (0..b.len())
                    .map(|j| line[i] * s[i][j] * line[j])
                    .sum::<f64>()
            })
            .sum();
        assert!(q.abs() < 1e-12, "{q}");
    }

    #[test]
    fn hosmer_lemeshow_rejects_a_wrong_curve_and_keeps_the_right_one() {
        // 100 groups of 50 at success 0.2 .. 0.98, rising linearly.
        let speed: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
        let truth: Vec<f64> = speed.iter().map(|u| 0.2 + 0.078 * u).collect();
        let g = Groups {
            speed: speed.clone(),
            ok: truth.iter().map(|p| (50.0 * p).round()).collect(),
            n: vec![50.0; 100],
        };
        let (right, df) = hosmer_lemeshow(&g, &truth).unwrap();
        assert_eq!(df, HL_GROUPS - 2);
        assert!(right.passes(), "{right:?}");
        let flat = vec![0.59; 100];
        let (wrong, _) = hosmer_lemeshow(&g, &flat).unwrap();
        assert!(!wrong.passes(), "{wrong:?}");
    }
}
