//! Comparison of a study's cases: each case's own statistics and the paired
//! differences against the baseline.
//!
//! Every case uses the same seed, so trajectory i sees the same wind history
//! in every case of the same climate (common random numbers). The
//! difference d_i = x_i(case) - x_i(baseline) then removes the shared
//! variation, and its 95 % interval, mean(d) +- 1.96 sd(d) / sqrt(n), is far
//! tighter than the unpaired 1.96 sqrt(s_a^2 / n_a + s_b^2 / n_b), reported
//! beside it. Pairs where either trajectory diverged are left out.

use crate::model::flight::FlightResult;
use crate::report::Summary;
use crate::stats::Metric;
use serde::{Deserialize, Serialize};

/// A per-trajectory metric.
pub type MetricOf = fn(&FlightResult) -> f64;

/// Metrics compared across cases: (name, getter).
pub const COMPARED: [(&str, MetricOf); 4] = [
    ("energy_j", |r| r.energy_j),
    ("rms_cross_track_m", |r| r.rms_cross_track_m),
    ("time_in_corridor_frac", |r| r.time_in_corridor_frac),
    ("completed", |r| r.completed as u8 as f64),
];

/// A difference against the baseline.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    pub metric: String,
    /// Pairs used (neither trajectory diverged).
    pub pairs: usize,
    pub mean: f64,
    pub paired_ci95: [f64; 2],
    pub unpaired_ci95: [f64; 2],
}

/// One case in `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    pub name: String,
    /// Axis name -> level.
    pub levels: Vec<(String, String)>,
    pub trajectories: u32,
    pub completed: usize,
    pub diverged: usize,
    pub completion_frac: f64,
    pub energy_j: Metric,
    pub rms_cross_track_m: Metric,
    pub time_in_corridor_frac: Metric,
    pub vs_baseline: Vec<Difference>,
    /// Whether the case was taken from an earlier run of the study.
    pub reused: bool,
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    pub study: String,
    pub description: String,
    pub baseline: String,
    pub axes: Vec<String>,
    pub cases: Vec<CaseSummary>,
}

fn moments(v: &[f64]) -> (f64, f64, usize) {
    let n = v.len();
    if n == 0 {
        return (f64::NAN, f64::NAN, 0);
    }
    let mean = v.iter().sum::<f64>() / n as f64;
    let var = if n > 1 {
        v.iter().map(|x| (x - mean).powi(2)).sum::<f64>() / (n - 1) as f64
    } else {
        0.0
    };
    (mean, var, n)
}

/// The paired difference of `metric` between `case` and `base`, trajectory by trajectory.
pub fn difference(
    name: &str,
    metric: fn(&FlightResult) -> f64,
    case: &[FlightResult],
    base: &[FlightResult],
) -> Difference {
    let d: Vec<f64> = case
        .iter()
        .zip(base)
        .filter(|(c, b)| !c.diverged && !b.diverged)
        .map(|(c, b)| metric(c) - metric(b))
        .collect();
    let (mean, var, n) = moments(&d);
    let half = 1.96 * (var / n.max(1) as f64).sqrt();
    let a: Vec<f64> = case.iter().filter(|r| !r.diverged).map(metric).collect();
    let b: Vec<f64> = base.iter().filter(|r| !r.diverged).map(metric).collect();
    let ((ma, va, na), (mb, vb, nb)) = (moments(&a), moments(&b));
    let unpaired = 1.96 * (va / na.max(1) as f64 + vb / nb.max(1) as f64).sqrt();
    Difference {
        metric: name.to_string(),
        pairs: n,
        mean,
        paired_ci95: [mean - half, mean + half],
        unpaired_ci95: [ma - mb - unpaired, ma - mb + unpaired],
    }
}

/// The summary of one case against the baseline's results.
pub fn case_summary(
    name: &str,
    levels: &[(String, String)],
    s: &Summary,
    results: &[FlightResult],
    base: &[FlightResult],
    reused: bool,
) -> CaseSummary {
    CaseSummary {
        name: name.to_string(),
        levels: levels.to_vec(),
        trajectories: s.trajectories,
        completed: s.completed,
        diverged: s.diverged,
        completion_frac: s.completed as f64 / s.trajectories.max(1) as f64,
        energy_j: s.metrics.energy_j.clone(),
        rms_cross_track_m: s.metrics.rms_cross_track_m.clone(),
        time_in_corridor_frac: s.metrics.time_in_corridor_frac.clone(),
        vs_baseline: COMPARED
            .iter()
            .map(|(n, f)| difference(n, *f, results, base))
            .collect(),
        reused,
    }
}

/// `cases.csv`: one row per case.
pub fn cases_csv(s: &StudySummary) -> String {
    let mut out = String::new();
    let mut header: Vec<String> = vec!["case".into()];
    header.extend(s.axes.iter().cloned());
    header.extend(["trajectories", "completed", "diverged", "completion_frac"].map(String::from));
    for m in ["energy_j", "rms_cross_track_m", "time_in_corridor_frac"] {
        for f in ["mean", "ci95_lo", "ci95_hi", "p50", "p95", "p99"] {
            header.push(format!("{m}_{f}"));
        }
    }
    for (m, _) in COMPARED {
        for f in [
            "diff",
            "paired_lo",
            "paired_hi",
            "unpaired_lo",
            "unpaired_hi",
        ] {
            header.push(format!("{m}_{f}"));
        }
    }
    out += &header.join(",");
    out.push('\n');
    for c in &s.cases {
        let mut row: Vec<String> = vec![c.name.clone()];
        row.extend(c.levels.iter().map(|l| l.1.clone()));
        row.extend([
            c.trajectories.to_string(),
            c.completed.to_string(),
            c.diverged.to_string(),
            c.completion_frac.to_string(),
        ]);
        for m in [&c.energy_j, &c.rms_cross_track_m, &c.time_in_corridor_frac] {
            row.extend([m.mean, m.ci95[0], m.ci95[1], m.p50, m.p95, m.p99].map(|x| x.to_string()));
        }
        for d in &c.vs_baseline {
            row.extend(
                [
                    d.mean,
                    d.paired_ci95[0],
                    d.paired_ci95[1],
                    d.unpaired_ci95[0],
                    d.unpaired_ci95[1],
                ]
                .map(|x| x.to_string()),
            );
        }
        out += &row.join(",");
        out.push('\n');
    }
    out
}
