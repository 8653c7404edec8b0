//! Percentile-bootstrap intervals (Efron & Tibshirani 1993, ch. 13), seeded.
//!
//! Resample r draws from ChaCha8 keyed by (seed, r), so the interval is the
//! same whatever the thread count. Means: `RESAMPLES` resamples of the rows,
//! shared by every column passed together (one pass over the data serves
//! all metrics of a set). Up to `POISSON_FROM` rows each resample draws n
//! row indices (the classical bootstrap); beyond, each row gets an
//! independent Poisson(1) weight in each resample (the Poisson bootstrap,
//! Hanley & MacGibbon 2006, Chamandy et al. 2012), which approximates the
//! multinomial weights to O(1/n) and lets blocks of resamples stream
//! through the data in order instead of reading it at random: at a million
//! trajectories this is the difference between seconds and minutes.
//! Medians: the median of a
//! resample of sorted data is the order statistic at the median index of n
//! uniform indices, and the k-th order statistic of n uniforms is
//! Beta(k, n + 1 - k) (David & Nagaraja 2003, sec. 2.2), so each resampled
//! median is drawn exactly in O(1) instead of O(n).

use rand::{Rng, RngCore, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rand_distr::{Beta, Distribution};
use rayon::prelude::*;

/// Bootstrap resamples per interval.
pub const RESAMPLES: usize = 2000;

/// Rows from which the mean's resamples use Poisson weights.
pub const POISSON_FROM: usize = 20_000;

/// Resamples that stream through the data together (Poisson bootstrap).
const BLOCK: usize = 25;

/// Rows whose weights are drawn at once (Poisson bootstrap).
const CHUNK: usize = 1024;

/// Dot product with four partial sums, which the compiler turns into SIMD.
fn dot(a: &[f64], b: &[f64]) -> f64 {
    let mut acc = [0.0f64; 4];
    let (ca, cb) = (a.chunks_exact(4), b.chunks_exact(4));
    let tail: f64 = ca
        .remainder()
        .iter()
        .zip(cb.remainder())
        .map(|(x, y)| x * y)
        .sum();
    for (x, y) in ca.zip(cb) {
        for t in 0..4 {
            acc[t] += x[t] * y[t];
        }
    }
    acc[0] + acc[1] + acc[2] + acc[3] + tail
}

/// Cumulative Poisson(1) probabilities P(K <= k), k = 0..8, on a 16-bit scale.
const POISSON_CDF_16: [u32; 9] = [
    24109, 48218, 60273, 64291, 65296, 65497, 65530, 65535, 65536,
];

/// A Poisson(1) weight from a 16-bit uniform (probabilities exact to 2^-16):
/// the number of cumulative probabilities the uniform reaches.
#[inline(always)]
fn poisson1(u16: u32) -> u32 {
    POISSON_CDF_16[..8].iter().map(|&c| (u16 >= c) as u32).sum()
}

fn rng(seed: u64, r: usize) -> ChaCha8Rng {
    let mut g = ChaCha8Rng::seed_from_u64(seed);
    g.set_stream(r as u64);
    g
}

/// The central 95 % of the resampled statistics (type-7 percentiles).
fn central95(mut stats: Vec<f64>) -> [f64; 2] {
    stats.retain(|x| x.is_finite());
    if stats.is_empty() {
        return [f64::NAN; 2];
    }
    stats.sort_by(f64::total_cmp);
    [
        super::percentile(&stats, 2.5),
        super::percentile(&stats, 97.5),
    ]
}

/// 95 % intervals of the means of `columns` (rows are trajectories, all
/// columns of one length; a non-finite entry is left out of its column's
/// mean in every resample that draws it).
pub fn mean_ci95(columns: &[&[f64]], seed: u64) -> Vec<[f64; 2]> {
    let m = columns.len();
    let n = columns.first().map_or(0, |c| c.len());
    if n == 0 || m == 0 {
        return vec![[f64::NAN; 2]; m];
    }
    debug_assert!(columns.iter().all(|c| c.len() == n));
    let mean_of = |sum: &[f64], count: &[f64]| -> Vec<f64> {
        sum.iter()
            .zip(count)
            .map(|(s, &c)| if c > 0.0 { s / c } else { f64::NAN })
            .collect()
    };
    let means: Vec<Vec<f64>> = if n <= POISSON_FROM {
        // Row-major, so each drawn row is one contiguous read.
        let rows: Vec<f64> = (0..n)
            .flat_map(|i| columns.iter().map(move |c| c[i]))
            .collect();
        (0..RESAMPLES)
            .into_par_iter()
            .map(|r| {
                let mut g = rng(seed, r);
                let mut sum = vec![0.0f64; m];
                let mut count = vec![0.0f64; m];
                for _ in 0..n {
                    let i = g.random_range(0..n);
                    for (j, x) in rows[i * m..(i + 1) * m].iter().enumerate() {
                        if x.is_finite() {
                            sum[j] += x;
                            count[j] += 1.0;
                        }
                    }
                }
                mean_of(&sum, &count)
            })
            .collect()
    } else {
        // For the streamed resamples, column by column: values with undefined
        // ones as 0, and 1 where a value is defined, so that a weight adds to
        // every column without a branch.
        let clean: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| {
                c.iter()
                    .map(|x| if x.is_finite() { *x } else { 0.0 })
                    .collect()
            })
            .collect();
        let defined: Vec<Vec<f64>> = columns
            .iter()
            .map(|c| c.iter().map(|x| x.is_finite() as u8 as f64).collect())
            .collect();
        (0..RESAMPLES.div_ceil(BLOCK))
            .into_par_iter()
            .flat_map_iter(|b| {
                let nb = BLOCK.min(RESAMPLES - b * BLOCK);
                // One stream per block: for each chunk of rows, the weights of
                // resample 0, then 1, ..., four 16-bit uniforms per 64-bit draw.
                let mut g = rng(seed, b);
                let mut sum = vec![0.0f64; nb * m];
                let mut count = vec![0.0f64; nb * m];
                let mut w = vec![0.0f64; CHUNK];
                for start in (0..n).step_by(CHUNK) {
                    let len = CHUNK.min(n - start);
                    for k in 0..nb {
                        for q in w[..len].chunks_mut(4) {
                            let bits = g.next_u64();
                            for (t, x) in q.iter_mut().enumerate() {
                                *x = poisson1((bits >> (16 * t)) as u32 & 0xffff) as f64;
                            }
                        }
                        for j in 0..m {
                            let range = start..start + len;
                            sum[k * m + j] += dot(&w[..len], &clean[j][range.clone()]);
                            count[k * m + j] += dot(&w[..len], &defined[j][range]);
                        }
                    }
                }
                (0..nb)
                    .map(|k| mean_of(&sum[k * m..(k + 1) * m], &count[k * m..(k + 1) * m]))
                    .collect::<Vec<_>>()
            })
            .collect()
    };
    (0..m)
        .map(|j| central95(means.iter().map(|v| v[j]).collect()))
        .collect()
}

/// 95 % interval of the median (type 7) of `sorted`, ascending and finite.
pub fn median_ci95(sorted: &[f64], seed: u64) -> [f64; 2] {
    let n = sorted.len();
    if n == 0 {
        return [f64::NAN; 2];
    }
    let nf = n as f64;
    let index = |u: f64| ((nf * u) as usize).min(n - 1);
    // Ranks (1-based) of the median: k alone for odd n, k and k + 1 for even n.
    let k = n.div_ceil(2);
    let first = Beta::new(k as f64, (n + 1 - k) as f64).expect("positive shapes");
    let next = n
        .is_multiple_of(2)
        .then(|| Beta::new(1.0, (n - k) as f64).expect("positive shapes"));
    let medians: Vec<f64> = (0..RESAMPLES)
        .map(|r| {
            let mut g = rng(seed, r);
            let u = first.sample(&mut g);
            match &next {
                None => sorted[index(u)],
                Some(b) => {
                    let u2 = u + (1.0 - u) * b.sample(&mut g);
                    0.5 * (sorted[index(u)] + sorted[index(u2)])
                }
            }
        })
        .collect();
    central95(medians)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The plain bootstrap of the median, resampling every value.
    fn brute_median_ci(sorted: &[f64], seed: u64) -> [f64; 2] {
        let n = sorted.len();
        let meds = (0..RESAMPLES)
            .map(|r| {
                let mut g = rng(seed, r);
                let mut v: Vec<f64> = (0..n).map(|_| sorted[g.random_range(0..n)]).collect();
                v.sort_by(f64::total_cmp);
                super::super::percentile(&v, 50.0)
            })
            .collect();
        central95(meds)
    }

    #[test]
    fn order_statistic_median_matches_the_plain_bootstrap() {
        for n in [15usize, 40] {
            // A skewed sample with distinct values.
            let v: Vec<f64> = (0..n).map(|i| ((i + 1) as f64).powf(1.7)).collect();
            let fast = median_ci95(&v, 3);
            let slow = brute_median_ci(&v, 4);
            // Both are order statistics near the same ranks; with 2000
            // resamples they agree to within one rank either side.
            let rank = |x: f64| v.iter().position(|&y| y >= x - 1e-9).unwrap() as i64;
            for k in 0..2 {
                assert!(
                    (rank(fast[k]) - rank(slow[k])).abs() <= 1,
                    "n {n}: {fast:?} vs {slow:?}"
                );
            }
        }
    }

    #[test]
    fn intervals_of_a_non_negative_sample_stay_non_negative() {
        // Mostly zeros with a heavy tail: the normal interval would go negative.
        let mut v = vec![0.0; 95];
        v.extend([10.0, 50.0, 200.0, 900.0, 5000.0]);
        let ci = mean_ci95(&[&v], 7)[0];
        assert!(ci[0] >= 0.0 && ci[1] > ci[0], "{ci:?}");
        let normal_lo = {
            let m = v.iter().sum::<f64>() / 100.0;
            let s = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / 99.0).sqrt();
            m - 1.96 * s / 10.0
        };
        assert!(
            normal_lo < 0.0,
            "the case must be one the normal interval gets wrong"
        );
        let mut sorted = v.clone();
        sorted.sort_by(f64::total_cmp);
        let med = median_ci95(&sorted, 7);
        assert_eq!(med, [0.0, 0.0]);
    }

    #[test]
    fn mean_interval_covers_at_about_the_nominal_rate() {
        // Exponential samples of mean 1 (non-negative, skewed), n = 60.
        let trials = 300;
        let mut covered = 0;
        for t in 0..trials {
            let mut g = rng(1000 + t, 0);
            let v: Vec<f64> = (0..60).map(|_| -(1.0 - g.random::<f64>()).ln()).collect();
            let ci = mean_ci95(&[&v], t)[0];
            assert!(ci[0] > 0.0);
            if ci[0] <= 1.0 && 1.0 <= ci[1] {
                covered += 1;
            }
        }
        let rate = covered as f64 / trials as f64;
        // Percentile bootstrap at n = 60 of a skewed law runs slightly below
        // 95 %; 300 trials give a standard error of 1.3 %.
        assert!((0.89..=0.985).contains(&rate), "coverage {rate}");
    }

    #[test]
    fn poisson_weights_follow_poisson_1() {
        let mut counts = [0usize; 9];
        for u in 0..65536u32 {
            counts[poisson1(u) as usize] += 1;
        }
        let mut p = (-1.0f64).exp();
        for (k, &c) in counts.iter().enumerate().take(7) {
            assert!((c as f64 / 65536.0 - p).abs() < 2e-5, "P(K = {k})");
            p /= (k + 1) as f64;
        }
    }

    #[test]
    fn large_samples_get_the_same_interval_from_poisson_weights() {
        // Above POISSON_FROM the weights are Poisson: the interval of a
        // skewed sample must still match the normal-theory one that holds
        // at this size, and contain the mean.
        let n = POISSON_FROM + 5000;
        let mut g = rng(77, 0);
        let v: Vec<f64> = (0..n).map(|_| -(1.0 - g.random::<f64>()).ln()).collect();
        let mean = v.iter().sum::<f64>() / n as f64;
        let sd = (v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64).sqrt();
        let half = 1.96 * sd / (n as f64).sqrt();
        let ci = mean_ci95(&[&v], 5)[0];
        assert!(ci[0] < mean && mean < ci[1]);
        for (got, want) in [(ci[0], mean - half), (ci[1], mean + half)] {
            assert!(
                (got - want).abs() < 0.15 * half,
                "{ci:?} vs +-{half} around {mean}"
            );
        }
    }

    #[test]
    fn shared_resamples_keep_columns_apart_and_skip_non_finite() {
        let a: Vec<f64> = (0..50).map(|i| i as f64).collect();
        let b: Vec<f64> = (0..50)
            .map(|i| {
                if i % 5 == 0 {
                    f64::NAN
                } else {
                    100.0 + i as f64
                }
            })
            .collect();
        let ci = mean_ci95(&[&a, &b], 1);
        assert!(ci[0][0] < 24.5 && ci[0][1] > 24.5);
        assert!(ci[1][0] > 100.0 && ci[1][1] < 149.0);
        // Same seed, same answer; thread count does not enter.
        assert_eq!(ci, mean_ci95(&[&a, &b], 1));
    }
}
