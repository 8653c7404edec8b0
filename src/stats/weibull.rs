//! Maximum-likelihood Weibull fit, as wind-atlas tools fit the non-calm
//! speeds of a record.
//!
//! For speeds x_1..x_n > 0 the likelihood equations reduce to one equation
//! in the shape k (Cohen 1965):
//!   sum x^k ln x / sum x^k - 1/k - mean(ln x) = 0,
//! solved by Newton's method on ln k, then c = (mean x^k)^(1/k). The
//! asymptotic standard errors come from the inverse Fisher information:
//! sd(k) = 0.7797 k / sqrt(n), sd(c) = 1.0530 c / (k sqrt(n)) (the
//! constants are sqrt(6)/pi and sqrt(1 + 6 (1 - gamma)^2 / pi^2)).

/// A fitted Weibull distribution.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct WeibullFit {
    /// Shape, and its asymptotic standard error.
    pub k: f64,
    pub k_se: f64,
    /// Scale, m/s, and its asymptotic standard error.
    pub c: f64,
    pub c_se: f64,
    /// Number of values fitted.
    pub n: usize,
}

/// Fits a Weibull to the positive values of `x`; `None` with fewer than
/// two distinct positive values.
pub fn fit(x: &[f64]) -> Option<WeibullFit> {
    let v: Vec<f64> = x
        .iter()
        .copied()
        .filter(|&x| x > 0.0 && x.is_finite())
        .collect();
    let n = v.len();
    if n < 2 {
        return None;
    }
    let ln: Vec<f64> = v.iter().map(|x| x.ln()).collect();
    let mean_ln = ln.iter().sum::<f64>() / n as f64;
    if ln.iter().all(|&l| (l - mean_ln).abs() < 1e-12) {
        return None;
    }
    // Scale the values to a unit geometric mean so that x^k stays finite.
    let z: Vec<f64> = ln.iter().map(|l| l - mean_ln).collect();
    let g = |k: f64| {
        let (mut s0, mut s1, mut s2) = (0.0, 0.0, 0.0);
        for &zi in &z {
            let w = (k * zi).exp();
            s0 += w;
            s1 += w * zi;
            s2 += w * zi * zi;
        }
        // g(k) = s1/s0 - 1/k (mean of z is 0); g'(k) = s2/s0 - (s1/s0)^2 + 1/k^2.
        let m1 = s1 / s0;
        (m1 - 1.0 / k, s2 / s0 - m1 * m1 + 1.0 / (k * k))
    };
    // Start from the moment estimate of the log-variance: Var(ln x) = pi^2 / (6 k^2).
    let var = z.iter().map(|zi| zi * zi).sum::<f64>() / n as f64;
    let mut k = (std::f64::consts::PI / (6.0 * var).sqrt()).clamp(0.05, 50.0);
    for _ in 0..100 {
        let (f, df) = g(k);
        let step = f / df;
        let next = (k - step).clamp(k * 0.2, k * 5.0);
        if (next - k).abs() < 1e-12 * k {
            k = next;
            break;
        }
        k = next;
    }
    let mean_w = z.iter().map(|zi| (k * zi).exp()).sum::<f64>() / n as f64;
    let c = mean_ln.exp() * mean_w.powf(1.0 / k);
    let sn = (n as f64).sqrt();
    Some(WeibullFit {
        k,
        k_se: 0.7797 * k / sn,
        c,
        c_se: 1.0530 * c / (k * sn),
        n,
    })
}

/// Weibull cumulative distribution function.
pub fn cdf(x: f64, k: f64, c: f64) -> f64 {
    if x <= 0.0 {
        0.0
    } else {
        1.0 - (-(x / c).powf(k)).exp()
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn recovers_known_parameters() {
        // Inverse-CDF samples at evenly spaced probabilities: the fit is
        // then close to exact.
        let (k, c) = (2.3, 6.1);
        let n = 20_000;
        let x: Vec<f64> = (0..n)
            .map(|i| {
                let u = (i as f64 + 0.5) / n as f64;
                c * (-(1.0 - u).ln()).powf(1.0 / k)
            })
            .collect();
        let f = fit(&x).unwrap();
        assert!((f.k - k).abs() < 0.01, "{f:?}");
        assert!((f.c - c).abs() < 0.01, "{f:?}");
        assert!(fit(&[3.0, 3.0, 3.0]).is_none());
        assert!(fit(&[0.0, 2.0]).is_none());
    }
}
