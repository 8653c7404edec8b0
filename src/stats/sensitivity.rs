//! Sensitivity of an outcome to several inputs at once (docs/outputs.md,
//! "What drives failure and energy").
//!
//! - Of a yes/no outcome: logistic regression on every input together,
//!   each standardised (less its mean, over its standard deviation), so
//!   that a coefficient is the change in the log-odds of the outcome per
//!   standard deviation of that input with the others held; fitted by
//!   Newton's method (iteratively reweighted least squares) with Wald 95 %
//!   intervals from the inverse Fisher information (Hosmer, Lemeshow &
//!   Sturdivant, *Applied Logistic Regression*, 3rd ed., 2013, ch. 1-2).
//! - Of a quantity: partial rank correlation coefficients (PRCC; Marino,
//!   Hogue, Ray & Kirschner, J. Theor. Biol. 254, 2008): the correlation of
//!   the ranks of the quantity and of one input once the ranks of the
//!   other inputs are regressed out of both, read off the inverse of the
//!   rank correlation matrix, with Fisher's z interval on n - 2 - (p - 1)
//!   degrees of freedom.

// Matrix code reads as its formulas, by index; `!(x < y)` is true for a
// NaN, which is what the checks below need.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

/// Why a sensitivity could not be estimated.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Refusal {
    /// The inputs are (nearly) linearly dependent: one is a combination
    /// of the others, so their separate effects are not identified.
    Collinear,
    /// The outcome is predicted perfectly by the inputs (or nearly): the
    /// likelihood has no finite maximum.
    Separation,
}

/// One input's estimated effect and its 95 % interval.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Estimate {
    pub value: f64,
    pub ci95: [f64; 2],
}

/// The mean and (sample) standard deviation of `x`.
pub fn mean_sd(x: &[f64]) -> (f64, f64) {
    let n = x.len() as f64;
    let mean = x.iter().sum::<f64>() / n.max(1.0);
    let ss: f64 = x.iter().map(|v| (v - mean) * (v - mean)).sum();
    (mean, (ss / (n - 1.0).max(1.0)).sqrt())
}

/// `x` less its mean over its standard deviation.
fn standardised(x: &[f64]) -> Vec<f64> {
    let (m, s) = mean_sd(x);
    x.iter().map(|v| (v - m) / s).collect()
}

/// The inverse of the symmetric positive definite matrix `a` (by its
/// Cholesky factor), or `None` when it is not positive definite to within
/// rounding: a pivot below `1e-10` of its diagonal entry.
pub fn spd_inverse(a: &[Vec<f64>]) -> Option<Vec<Vec<f64>>> {
    let n = a.len();
    let mut l = vec![vec![0.0; n]; n];
    for i in 0..n {
        for j in 0..=i {
            let s: f64 = (0..j).map(|k| l[i][k] * l[j][k]).sum();
            if i == j {
                let d = a[i][i] - s;
                if !(d > 1e-10 * a[i][i].abs()) {
                    return None;
                }
                l[i][i] = d.sqrt();
            } else {
                l[i][j] = (a[i][j] - s) / l[j][j];
            }
        }
    }
    // Columns of L^-T L^-1 by forward and back substitution.
    let mut inv = vec![vec![0.0; n]; n];
    for c in 0..n {
        let mut y = vec![0.0; n];
        for i in 0..n {
            let s: f64 = (0..i).map(|k| l[i][k] * y[k]).sum();
            y[i] = ((i == c) as u8 as f64 - s) / l[i][i];
        }
        for i in (0..n).rev() {
            let s: f64 = (i + 1..n).map(|k| l[k][i] * inv[k][c]).sum();
            inv[i][c] = (y[i] - s) / l[i][i];
        }
    }
    Some(inv)
}

/// Standardised coefficients larger than this (a change in odds of e^15
/// per standard deviation) mean the fit is running away: separation.
const RUNAWAY: f64 = 15.0;

/// Logistic regression of `y` on the columns `x` (every column the same
/// length as `y`, each with spread), standardised: per column, the change
/// in log-odds of `y` per standard deviation of the column, with its Wald
/// 95 % interval.
pub fn logistic(x: &[Vec<f64>], y: &[bool]) -> Result<Vec<Estimate>, Refusal> {
    let n = y.len();
    let p = x.len() + 1;
    let z: Vec<Vec<f64>> = x.iter().map(|c| standardised(c)).collect();
    let row = |i: usize, j: usize| if j == 0 { 1.0 } else { z[j - 1][i] };
    let k = y.iter().filter(|v| **v).count() as f64;
    let mut beta = vec![0.0; p];
    beta[0] = (k / (n as f64 - k)).ln();
    let loglik = |b: &[f64]| -> f64 {
        (0..n)
            .map(|i| {
                let eta: f64 = (0..p).map(|j| b[j] * row(i, j)).sum();
                // log(1 + e^eta) without overflow.
                let soft = eta.max(0.0) + (-eta.abs()).exp().ln_1p();
                if y[i] {
                    eta - soft
                } else {
                    -soft
                }
            })
            .sum()
    };
    let mut ll = loglik(&beta);
    let mut info_inv = None;
    for _ in 0..100 {
        let mut info = vec![vec![0.0; p]; p];
        let mut grad = vec![0.0; p];
        for i in 0..n {
            let eta: f64 = (0..p).map(|j| beta[j] * row(i, j)).sum();
            let mu = 1.0 / (1.0 + (-eta).exp());
            let w = mu * (1.0 - mu);
            let r = y[i] as u8 as f64 - mu;
            for a in 0..p {
                grad[a] += row(i, a) * r;
                for b in 0..=a {
                    info[a][b] += w * row(i, a) * row(i, b);
                }
            }
        }
        for a in 0..p {
            for b in 0..a {
                info[b][a] = info[a][b];
            }
        }
        let inv = spd_inverse(&info).ok_or(Refusal::Separation)?;
        let delta: Vec<f64> = (0..p)
            .map(|a| (0..p).map(|b| inv[a][b] * grad[b]).sum())
            .collect();
        // Newton's step, halved until the likelihood does not fall.
        let mut t = 1.0;
        let mut next;
        loop {
            next = (0..p).map(|a| beta[a] + t * delta[a]).collect::<Vec<_>>();
            let l = loglik(&next);
            if l >= ll - 1e-12 * ll.abs() || t < 1e-6 {
                ll = l;
                break;
            }
            t *= 0.5;
        }
        let step = delta.iter().fold(0.0f64, |m, d| m.max((t * d).abs()));
        beta = next;
        if beta.iter().skip(1).any(|b| !(b.abs() < RUNAWAY)) {
            return Err(Refusal::Separation);
        }
        info_inv = Some(inv);
        if step < 1e-9 {
            break;
        }
        info_inv = None;
    }
    let inv = info_inv.ok_or(Refusal::Separation)?;
    Ok((1..p)
        .map(|j| {
            let se = inv[j][j].sqrt();
            Estimate {
                value: beta[j],
                ci95: [beta[j] - Z95 * se, beta[j] + Z95 * se],
            }
        })
        .collect())
}

/// The 97.5 % point of the standard normal distribution.
const Z95: f64 = 1.959_963_984_540_054;

/// Ranks of `x` from 1, ties given their mean rank.
pub fn ranks(x: &[f64]) -> Vec<f64> {
    let mut order: Vec<usize> = (0..x.len()).collect();
    order.sort_by(|a, b| x[*a].total_cmp(&x[*b]));
    let mut r = vec![0.0; x.len()];
    let mut i = 0;
    while i < order.len() {
        let mut j = i;
        while j + 1 < order.len() && x[order[j + 1]] == x[order[i]] {
            j += 1;
        }
        let mean = 0.5 * (i + j) as f64 + 1.0;
        for o in &order[i..=j] {
            r[*o] = mean;
        }
        i = j + 1;
    }
    r
}

/// Partial rank correlation of `y` with each column of `x` (every column
/// the same length as `y`, each with spread), the others held, with Fisher's
/// z 95 % interval.
pub fn prcc(x: &[Vec<f64>], y: &[f64]) -> Result<Vec<Estimate>, Refusal> {
    let p = x.len();
    let n = y.len() as f64;
    let cols: Vec<Vec<f64>> = x
        .iter()
        .chain(std::iter::once(&y.to_vec()))
        .map(|c| standardised(&ranks(c)))
        .collect();
    let m = p + 1;
    let mut corr = vec![vec![0.0; m]; m];
    for a in 0..m {
        for b in 0..=a {
            let c = cols[a]
                .iter()
                .zip(&cols[b])
                .map(|(u, v)| u * v)
                .sum::<f64>()
                / (n - 1.0);
            corr[a][b] = c;
            corr[b][a] = c;
        }
    }
    let inv = spd_inverse(&corr).ok_or(Refusal::Collinear)?;
    // Degrees of freedom of a correlation with p - 1 variables held.
    let dof = n - 3.0 - (p as f64 - 1.0);
    let half = Z95 / dof.max(1.0).sqrt();
    Ok((0..p)
        .map(|j| {
            let r = (-inv[j][p] / (inv[j][j] * inv[p][p]).sqrt()).clamp(-1.0, 1.0);
            let z = r.clamp(-0.999_999, 0.999_999).atanh();
            Estimate {
                value: r,
                ci95: [(z - half).tanh(), (z + half).tanh()],
            }
        })
        .collect())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::wind::philox;

    /// n standard normal draws of stream `s`.
    fn normals(n: usize, s: u32) -> Vec<f64> {
        (0..n)
            .map(|i| {
                let r = philox::draw([3, 5], i as u32, s, 0);
                philox::normal_pair::<f64>(r[0], r[1]).0
            })
            .collect()
    }

    fn uniform(n: usize, s: u32) -> Vec<f64> {
        (0..n)
            .map(|i| philox::uniform01(philox::draw([3, 5], i as u32, s, 1)[2]))
            .collect()
    }

    #[test]
    fn the_inverse_of_a_positive_definite_matrix_times_it_is_the_identity() {
        let a = vec![
            vec![4.0, 1.0, 0.5],
            vec![1.0, 3.0, 0.2],
            vec![0.5, 0.2, 2.0],
        ];
        let inv = spd_inverse(&a).unwrap();
        for i in 0..3 {
            for j in 0..3 {
                let e: f64 = (0..3).map(|k| a[i][k] * inv[k][j]).sum();
                assert!((e - (i == j) as u8 as f64).abs() < 1e-12, "{i} {j} {e}");
            }
        }
        let singular = vec![vec![1.0, 2.0], vec![2.0, 4.0]];
        assert!(spd_inverse(&singular).is_none());
    }

    #[test]
    fn logistic_regression_recovers_known_coefficients_within_their_intervals() {
        let n = 20_000;
        let x: Vec<Vec<f64>> = (0..3).map(|s| normals(n, 10 + s)).collect();
        let u = uniform(n, 20);
        // log-odds 1 + 1.5 x0 - 0.7 x1 + 0 x2; the x are standard already
        // (to sampling error), so the standardised truth is about the same.
        let truth = [1.5, -0.7, 0.0];
        let y: Vec<bool> = (0..n)
            .map(|i| {
                let eta = 1.0 + truth[0] * x[0][i] + truth[1] * x[1][i];
                u[i] < 1.0 / (1.0 + (-eta).exp())
            })
            .collect();
        let est = logistic(&x, &y).unwrap();
        for (j, (e, t)) in est.iter().zip(truth).enumerate() {
            let sd = mean_sd(&x[j]).1;
            assert!(
                e.ci95[0] - 0.05 < t * sd && t * sd < e.ci95[1] + 0.05,
                "{e:?} against {t}"
            );
        }
        assert!(est[0].value.abs() > est[1].value.abs());
        assert!(est[2].ci95[0] < 0.0 && 0.0 < est[2].ci95[1], "{:?}", est[2]);
    }

    #[test]
    fn an_outcome_an_input_predicts_perfectly_is_separation() {
        let n = 500;
        let x = vec![normals(n, 1), normals(n, 2)];
        let y: Vec<bool> = x[0].iter().map(|v| *v > 0.0).collect();
        assert_eq!(logistic(&x, &y), Err(Refusal::Separation));
    }

    #[test]
    fn ranks_share_ties() {
        assert_eq!(ranks(&[3.0, 1.0, 3.0, 2.0]), vec![3.5, 1.0, 3.5, 2.0]);
    }

    #[test]
    fn partial_rank_correlation_ranks_monotone_effects_and_finds_none_where_there_is_none() {
        let n = 5_000;
        let x: Vec<Vec<f64>> = (0..3).map(|s| uniform(n, 30 + s)).collect();
        let noise = normals(n, 40);
        // Monotone but not linear in x0; weaker in x1; none in x2.
        let y: Vec<f64> = (0..n)
            .map(|i| (3.0 * x[0][i]).exp() + 2.0 * x[1][i] + 0.5 * noise[i])
            .collect();
        let est = prcc(&x, &y).unwrap();
        assert!(est[0].value > est[1].value && est[1].value > 0.3, "{est:?}");
        assert!(est[2].ci95[0] < 0.0 && 0.0 < est[2].ci95[1], "{:?}", est[2]);
        assert!(est
            .iter()
            .all(|e| e.ci95[0] <= e.value && e.value <= e.ci95[1]));
        // A copy of an input leaves the effects unidentified.
        let copy = vec![x[0].clone(), x[0].clone()];
        assert_eq!(prcc(&copy, &y), Err(Refusal::Collinear));
    }
}
