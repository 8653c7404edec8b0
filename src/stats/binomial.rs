//! Proportions with Wilson score intervals (Wilson 1927; Brown, Cai &
//! DasGupta 2001 recommend it over the normal interval, which leaves [0, 1]
//! and collapses to zero width at 0 and 1).

use super::nullable;
use serde::{Deserialize, Serialize};

/// A proportion k / n with its 95 % Wilson interval.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Proportion {
    /// Trials.
    pub n: usize,
    /// Successes.
    pub k: usize,
    #[serde(with = "nullable")]
    pub p: f64,
    #[serde(with = "nullable::pair")]
    pub ci95: [f64; 2],
}

/// The 95 % Wilson score interval of k successes in n trials.
pub fn wilson(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [f64::NAN; 2];
    }
    let z = 1.959_963_984_540_054;
    let nf = n as f64;
    let p = k as f64 / nf;
    let z2 = z * z;
    let centre = p + z2 / (2.0 * nf);
    let half = z * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    let d = 1.0 + z2 / nf;
    [
        ((centre - half) / d).max(0.0),
        ((centre + half) / d).min(1.0),
    ]
}

impl Proportion {
    pub fn new(k: usize, n: usize) -> Self {
        Self {
            n,
            k,
            p: if n > 0 { k as f64 / n as f64 } else { f64::NAN },
            ci95: wilson(k, n),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn wilson_known_values() {
        // Brown, Cai & DasGupta's example scale: 0 of 20 and 20 of 20.
        let lo = wilson(0, 20);
        assert_eq!(lo[0], 0.0);
        assert!((lo[1] - 0.16113).abs() < 1e-4, "{lo:?}");
        let hi = wilson(20, 20);
        assert!((hi[0] - 0.83887).abs() < 1e-4 && hi[1] == 1.0, "{hi:?}");
        let mid = wilson(50, 100);
        assert!((mid[0] - 0.40383).abs() < 1e-4 && (mid[1] - 0.59617).abs() < 1e-4);
        assert!(wilson(0, 0)[0].is_nan());
    }
}
