//! Statistics of a Monte Carlo run, in f64.
//!
//! Means and standard deviations by a two-pass algorithm, a normal-theory
//! 95 % interval of the mean (mean +- 1.96 s / sqrt(n)), and percentiles by
//! linear interpolation between order statistics (Hyndman & Fan type 7, the
//! default of R and NumPy). Diverged trajectories are excluded and counted.

use serde::{Deserialize, Serialize};

/// Summary of one metric over the trajectories that did not diverge.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metric {
    pub n: usize,
    pub mean: f64,
    pub std: f64,
    pub ci95: [f64; 2],
    pub p05: f64,
    pub p50: f64,
    pub p95: f64,
    pub p99: f64,
    pub min: f64,
    pub max: f64,
}

/// Percentile `p` (0..100) of sorted values, type 7.
pub fn percentile(sorted: &[f64], p: f64) -> f64 {
    match sorted.len() {
        0 => f64::NAN,
        1 => sorted[0],
        n => {
            let h = (n - 1) as f64 * p / 100.0;
            let i = h.floor() as usize;
            let f = h - i as f64;
            if i + 1 >= n {
                sorted[n - 1]
            } else {
                sorted[i] + f * (sorted[i + 1] - sorted[i])
            }
        }
    }
}

impl Metric {
    /// Summarises `values`; non-finite values are ignored.
    pub fn of(values: impl IntoIterator<Item = f64>) -> Self {
        let mut v: Vec<f64> = values.into_iter().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self {
                n: 0,
                mean: f64::NAN,
                std: f64::NAN,
                ci95: [f64::NAN; 2],
                p05: f64::NAN,
                p50: f64::NAN,
                p95: f64::NAN,
                p99: f64::NAN,
                min: f64::NAN,
                max: f64::NAN,
            };
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        let std = var.sqrt();
        let half = 1.96 * std / (n as f64).sqrt();
        v.sort_by(f64::total_cmp);
        Self {
            n,
            mean,
            std,
            ci95: [mean - half, mean + half],
            p05: percentile(&v, 5.0),
            p50: percentile(&v, 50.0),
            p95: percentile(&v, 95.0),
            p99: percentile(&v, 99.0),
            min: v[0],
            max: v[n - 1],
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn percentiles_type7() {
        let v = [1.0, 2.0, 3.0, 4.0];
        assert_eq!(percentile(&v, 50.0), 2.5);
        assert_eq!(percentile(&v, 0.0), 1.0);
        assert_eq!(percentile(&v, 100.0), 4.0);
        assert!((percentile(&v, 95.0) - 3.85).abs() < 1e-12);
    }

    #[test]
    fn metric_moments() {
        let m = Metric::of([2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0, f64::NAN]);
        assert_eq!(m.n, 8);
        assert_eq!(m.mean, 5.0);
        assert!((m.std - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!(m.ci95[0] < 5.0 && m.ci95[1] > 5.0);
        assert_eq!((m.min, m.max), (2.0, 9.0));
    }
}
