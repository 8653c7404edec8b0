//! Statistics of a Monte Carlo run, in f64.
//!
//! Every summary says over which trajectories it was taken and how many
//! (`n`). Percentiles interpolate between order statistics (Hyndman & Fan
//! type 7, the default of R and NumPy). Intervals of the mean and of the
//! median are percentile-bootstrap intervals (`bootstrap`), seeded from the
//! run, so a report is reproducible and an interval never leaves the range
//! of the data: a non-negative quantity never gets a negative bound.
//! Proportions get Wilson intervals (`binomial`); success against wind speed
//! is a checked fit with a confidence band (`envelope`) from which a run
//! states its wind limits (`logistic`); shifts between two runs are
//! Hodges-Lehmann estimates with rank-test intervals (`rank`).

pub mod binomial;
pub mod bootstrap;
pub mod envelope;
pub mod logistic;
pub mod rank;
pub mod sensitivity;
pub mod weibull;

use serde::{Deserialize, Serialize};

/// Serialises non-finite numbers as `null` and reads `null` back as NaN, so
/// that an empty summary is still valid JSON that `skysail report` reads.
pub mod nullable {
    use serde::{Deserialize, Deserializer, Serializer};

    pub fn serialize<S: Serializer>(x: &f64, s: S) -> Result<S::Ok, S::Error> {
        if x.is_finite() {
            s.serialize_f64(*x)
        } else {
            s.serialize_none()
        }
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
        Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
    }

    /// The same for a pair (an interval).
    pub mod pair {
        use serde::{Deserialize, Deserializer, Serialize, Serializer};

        pub fn serialize<S: Serializer>(x: &[f64; 2], s: S) -> Result<S::Ok, S::Error> {
            if x[0].is_finite() && x[1].is_finite() {
                x.serialize(s)
            } else {
                s.serialize_none()
            }
        }

        pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
            Ok(Option::<[f64; 2]>::deserialize(d)?.unwrap_or([f64::NAN; 2]))
        }
    }
}

/// Summary of one metric over a stated set of trajectories.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Metric {
    /// Trajectories summarised (those of the set with a finite value).
    pub n: usize,
    #[serde(with = "nullable")]
    pub mean: f64,
    /// 95 % percentile-bootstrap interval of the mean.
    #[serde(with = "nullable::pair")]
    pub mean_ci95: [f64; 2],
    #[serde(with = "nullable")]
    pub std: f64,
    #[serde(with = "nullable")]
    pub p05: f64,
    #[serde(with = "nullable")]
    pub p50: f64,
    /// 95 % percentile-bootstrap interval of the median.
    #[serde(with = "nullable::pair")]
    pub p50_ci95: [f64; 2],
    #[serde(with = "nullable")]
    pub p90: f64,
    #[serde(with = "nullable")]
    pub p95: f64,
    #[serde(with = "nullable")]
    pub p99: f64,
    #[serde(with = "nullable")]
    pub min: f64,
    #[serde(with = "nullable")]
    pub max: f64,
}

impl Default for Metric {
    fn default() -> Self {
        Self::empty()
    }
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
    /// The summary of no trajectories: `n = 0`, every statistic NaN (null in JSON).
    pub fn empty() -> Self {
        Self {
            n: 0,
            mean: f64::NAN,
            mean_ci95: [f64::NAN; 2],
            std: f64::NAN,
            p05: f64::NAN,
            p50: f64::NAN,
            p50_ci95: [f64::NAN; 2],
            p90: f64::NAN,
            p95: f64::NAN,
            p99: f64::NAN,
            min: f64::NAN,
            max: f64::NAN,
        }
    }

    /// Summarises `values` (non-finite ones are ignored) with the bootstrap
    /// interval of the mean computed elsewhere (`mean_ci95`, for resamples
    /// shared between metrics) and that of the median drawn here from `seed`.
    pub fn with_mean_ci(values: &[f64], mean_ci95: [f64; 2], seed: u64) -> Self {
        let mut v: Vec<f64> = values.iter().cloned().filter(|x| x.is_finite()).collect();
        let n = v.len();
        if n == 0 {
            return Self::empty();
        }
        let mean = v.iter().sum::<f64>() / n as f64;
        let var = if n > 1 {
            v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
        } else {
            0.0
        };
        v.sort_by(f64::total_cmp);
        Self {
            n,
            mean,
            mean_ci95,
            std: var.sqrt(),
            p05: percentile(&v, 5.0),
            p50: percentile(&v, 50.0),
            p50_ci95: bootstrap::median_ci95(&v, seed),
            p90: percentile(&v, 90.0),
            p95: percentile(&v, 95.0),
            p99: percentile(&v, 99.0),
            min: v[0],
            max: v[n - 1],
        }
    }

    /// Summarises one sample on its own (its own bootstrap of the mean).
    pub fn of(values: &[f64], seed: u64) -> Self {
        let ci = bootstrap::mean_ci95(&[values], seed)[0];
        Self::with_mean_ci(values, ci, seed ^ 0x6d65_6469_616e)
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
        let m = Metric::of(&[2.0, 4.0, 4.0, 4.0, 5.0, 5.0, 7.0, 9.0, f64::NAN], 1);
        assert_eq!(m.n, 8);
        assert_eq!(m.mean, 5.0);
        assert!((m.std - (32.0f64 / 7.0).sqrt()).abs() < 1e-12);
        assert!(m.mean_ci95[0] < 5.0 && m.mean_ci95[1] > 5.0);
        assert!(m.p50_ci95[0] <= 4.5 && m.p50_ci95[1] >= 4.5);
        assert_eq!((m.min, m.max), (2.0, 9.0));
    }

    #[test]
    fn empty_metric_round_trips_through_json() {
        let m = Metric::of(&[], 1);
        let json = serde_json::to_string(&m).unwrap();
        assert!(json.contains("\"mean\":null"), "{json}");
        let back: Metric = serde_json::from_str(&json).unwrap();
        assert_eq!(back.n, 0);
        assert!(back.mean.is_nan() && back.p50_ci95[0].is_nan());
    }
}
