//! Comparison of a study's cases: each case's own statistics and the paired
//! differences against the baseline, always on the same basis.
//!
//! Every case uses the same seed, so trajectory i sees the same random
//! numbers in every case (common random numbers). Tracking and energy are
//! compared over the pairs in which both trajectories completed the mission
//! (the basis of every case's headline metrics); success over every pair.
//! The difference d_i = x_i(case) - x_i(baseline) removes the shared
//! variation. A metric's difference is the Hodges-Lehmann median of the
//! paired differences with its Wilcoxon signed-rank 95 % interval
//! (`stats::rank`), beside the shares of pairs in which the case is higher
//! and lower, and the two-sample (Mann-Whitney) interval the same runs
//! would give unpaired; success, a 0/1 outcome, by its mean paired
//! difference. The mean of d with its percentile-bootstrap interval and the
//! unpaired normal interval 1.96 sqrt(s_a^2 / n_a + s_b^2 / n_b) stay in
//! `study.json` and `cases.csv`.

use crate::model::flight::{FlightResult, Outcome};
use crate::stats::binomial::Proportion;
use crate::stats::bootstrap;
use crate::stats::logistic::WindLimit;
use crate::stats::nullable;
use crate::stats::rank;
use crate::stats::Metric;
use crate::summary::Outcomes;
use crate::summary::Summary;
use serde::{Deserialize, Serialize};

/// A per-trajectory metric.
pub type MetricOf = fn(&FlightResult) -> f64;

/// Metrics compared across cases over pairs of completed missions: (name, getter).
pub const COMPARED: [(&str, MetricOf); 5] = [
    ("energy_j", |r| r.energy_j),
    ("rms_cross_track_m", |r| r.rms_cross_track_m),
    ("max_cross_track_m", |r| r.max_cross_track_m),
    ("time_in_corridor_frac", |r| r.time_in_corridor_frac),
    ("flight_time_s", |r| r.flight_time_s),
];

/// A difference against the baseline.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Difference {
    pub metric: String,
    /// Which pairs: `both_completed` or `all`.
    pub over: String,
    /// Pairs used.
    pub pairs: usize,
    /// The Hodges-Lehmann median of the paired differences, its Wilcoxon
    /// signed-rank 95 % interval, and the Mann-Whitney interval of the
    /// same missions taken unpaired.
    #[serde(with = "nullable")]
    pub median: f64,
    #[serde(with = "nullable::pair")]
    pub median_ci95: [f64; 2],
    #[serde(with = "nullable::pair")]
    pub unpaired_median_ci95: [f64; 2],
    /// Shares of the pairs in which the case is higher, and lower.
    #[serde(with = "nullable")]
    pub case_higher: f64,
    #[serde(with = "nullable")]
    pub case_lower: f64,
    /// The mean paired difference, its percentile-bootstrap interval, and
    /// the unpaired normal interval.
    #[serde(with = "nullable")]
    pub mean: f64,
    #[serde(with = "nullable::pair")]
    pub paired_ci95: [f64; 2],
    #[serde(with = "nullable::pair")]
    pub unpaired_ci95: [f64; 2],
}

/// One case in `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct CaseSummary {
    pub name: String,
    /// Axis name -> level.
    pub levels: Vec<(String, String)>,
    pub trajectories: u32,
    pub outcomes: Outcomes,
    pub success: Proportion,
    /// Whether the case's success reaches the study's threshold.
    pub above_threshold: bool,
    pub wind_limit_mps: WindLimit,
    /// Over the case's completed missions.
    pub energy_j: Metric,
    pub rms_cross_track_m: Metric,
    pub max_cross_track_m: Metric,
    pub time_in_corridor_frac: Metric,
    /// Over every trajectory flown to its end.
    pub energy_flown_j: Metric,
    pub vs_baseline: Vec<Difference>,
    /// Why this case's trajectories are not pairs of the baseline's (another
    /// path, seed or climate); `null` where they are. Where they are not,
    /// only the unpaired intervals of `vs_baseline` apply.
    #[serde(default)]
    pub vs_baseline_unpaired_because: Option<String>,
    /// Whether the case was taken from an earlier run of the study.
    pub reused: bool,
    /// The case's acceptance gates, judged on its summary (docs/ci.md).
    #[serde(default)]
    pub gates: Vec<crate::summary::gates::Verdict>,
}

/// Where and how a study was run.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    pub skysail_version: String,
    pub git_commit: Option<String>,
    pub command_line: String,
    /// Backends and adapters the cases ran on.
    pub engines: Vec<String>,
    pub seed: u64,
    pub trajectories_per_case: u32,
}

/// `study.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudySummary {
    pub study: String,
    pub description: String,
    pub baseline: String,
    pub axes: Vec<String>,
    pub success_threshold: f64,
    pub provenance: Provenance,
    pub cases: Vec<CaseSummary>,
    /// B against A for each `[[contrast]]` (or each case against the
    /// baseline), with a verdict each.
    #[serde(default)]
    pub contrasts: Vec<super::contrast::StudyContrast>,
    /// The contrasts counted per family: the study's answer first.
    #[serde(default)]
    pub rollup: Vec<super::rollup::FamilyRollup>,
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

/// The paired difference of `metric` between `case` and `base`, trajectory
/// by trajectory, over the pairs that `keep` accepts; `seed` drives the bootstrap.
pub fn difference(
    name: &str,
    over: &str,
    metric: MetricOf,
    keep: fn(&FlightResult) -> bool,
    case: &[FlightResult],
    base: &[FlightResult],
    seed: u64,
) -> Difference {
    let pairs: Vec<(&FlightResult, &FlightResult)> = case
        .iter()
        .zip(base)
        .filter(|(c, b)| c.id == b.id && keep(c) && keep(b))
        .collect();
    let d: Vec<f64> = pairs.iter().map(|(c, b)| metric(c) - metric(b)).collect();
    let (mean, _, n) = moments(&d);
    let paired = bootstrap::mean_ci95(&[&d], seed)[0];
    let a: Vec<f64> = case.iter().filter(|r| keep(r)).map(metric).collect();
    let b: Vec<f64> = base.iter().filter(|r| keep(r)).map(metric).collect();
    let ((ma, va, na), (mb, vb, nb)) = (moments(&a), moments(&b));
    let unpaired = 1.96 * (va / na.max(1) as f64 + vb / nb.max(1) as f64).sqrt();
    let shift = rank::paired(&d);
    Difference {
        metric: name.to_string(),
        over: over.to_string(),
        pairs: n,
        median: shift.estimate,
        median_ci95: shift.ci95,
        unpaired_median_ci95: rank::two_sample(&b, &a).ci95,
        case_higher: shift.b_higher,
        case_lower: shift.b_lower,
        mean,
        paired_ci95: paired,
        unpaired_ci95: [ma - mb - unpaired, ma - mb + unpaired],
    }
}

/// Every comparison of a case against the baseline: the tracking and energy
/// metrics over pairs of completed missions, success over every pair.
pub fn differences(case: &[FlightResult], base: &[FlightResult], seed: u64) -> Vec<Difference> {
    let completed: fn(&FlightResult) -> bool = |r| r.outcome == Outcome::Completed;
    let mut v: Vec<Difference> = COMPARED
        .iter()
        .enumerate()
        .map(|(i, (n, f))| {
            difference(
                n,
                "both_completed",
                *f,
                completed,
                case,
                base,
                seed + i as u64,
            )
        })
        .collect();
    v.push(difference(
        "success",
        "all",
        |r| (r.outcome == Outcome::Completed) as u8 as f64,
        |_| true,
        case,
        base,
        seed + 99,
    ));
    v
}

/// The summary of one case against the baseline's results (`unpaired`:
/// why they are not pairs, where they are not).
#[allow(clippy::too_many_arguments)]
pub fn case_summary(
    name: &str,
    levels: &[(String, String)],
    s: &Summary,
    results: &[FlightResult],
    base: &[FlightResult],
    threshold: f64,
    reused: bool,
    unpaired: Option<String>,
) -> CaseSummary {
    let st = &s.stats;
    CaseSummary {
        name: name.to_string(),
        levels: levels.to_vec(),
        trajectories: s.trajectories,
        outcomes: st.outcomes,
        success: st.success,
        above_threshold: st.success.p >= threshold,
        wind_limit_mps: st.wind_limit_mps.clone(),
        energy_j: st.metrics.get("energy_j").clone(),
        rms_cross_track_m: st.metrics.get("rms_cross_track_m").clone(),
        max_cross_track_m: st.metrics.get("max_cross_track_m").clone(),
        time_in_corridor_frac: st.metrics.get("time_in_corridor_frac").clone(),
        energy_flown_j: st.metrics_flown.get("energy_j").clone(),
        vs_baseline: differences(results, base, s.seed),
        vs_baseline_unpaired_because: unpaired,
        reused,
        gates: Vec::new(),
    }
}

/// A text field of a CSV row, quoted where it holds a comma, a quote or a
/// line break (RFC 4180).
fn csv_text(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

fn opt(x: Option<f64>) -> String {
    x.map(|v| v.to_string()).unwrap_or_default()
}

/// `cases.csv`: one row per case (empty cells: undefined).
pub fn cases_csv(s: &StudySummary) -> String {
    use crate::report::csv::num;
    let mut out = String::new();
    let mut header: Vec<String> = vec!["case".into()];
    header.extend(s.axes.iter().cloned());
    header.extend(
        [
            "trajectories",
            "completed",
            "timed_out",
            "blown_off",
            "numerical",
            "pulled_down",
            "off_track",
            "success_p",
            "success_ci95_lo",
            "success_ci95_hi",
            "above_threshold",
            "wind_limit_p90_mps",
            "wind_limit_p90_ci95_lo",
            "wind_limit_p90_ci95_hi",
            "wind_limit_p50_mps",
            "wind_limit_min_p90_mps",
            "wind_limit_min_p90_ci95_lo",
            "wind_limit_min_p90_ci95_hi",
            "wind_limit_p90_status",
            "wind_limit_p90_bound",
        ]
        .map(String::from),
    );
    for m in [
        "energy_j",
        "rms_cross_track_m",
        "max_cross_track_m",
        "time_in_corridor_frac",
    ] {
        for f in [
            "n",
            "mean",
            "mean_ci95_lo",
            "mean_ci95_hi",
            "p50",
            "p50_ci95_lo",
            "p50_ci95_hi",
            "p95",
        ] {
            header.push(format!("{m}_{f}"));
        }
    }
    if let Some(c) = s.cases.first() {
        for d in &c.vs_baseline {
            for f in [
                "pairs",
                "median_diff",
                "median_lo",
                "median_hi",
                "unpaired_median_lo",
                "unpaired_median_hi",
                "case_higher_frac",
                "case_lower_frac",
                "diff",
                "paired_lo",
                "paired_hi",
                "unpaired_lo",
                "unpaired_hi",
            ] {
                header.push(format!("{}_{f}", d.metric));
            }
        }
    }
    header.push("vs_baseline_unpaired_because".into());
    out += &header.join(",");
    out.push('\n');
    for c in &s.cases {
        let w = &c.wind_limit_mps;
        let mut row: Vec<String> = vec![c.name.clone()];
        row.extend(c.levels.iter().map(|l| l.1.clone()));
        let o = &c.outcomes;
        row.extend([
            c.trajectories.to_string(),
            o.completed.to_string(),
            o.timed_out.to_string(),
            o.blown_off.to_string(),
            o.numerical.to_string(),
            o.pulled_down.to_string(),
            o.off_track.to_string(),
            num(c.success.p),
            num(c.success.ci95[0]),
            num(c.success.ci95[1]),
            (c.above_threshold as u8).to_string(),
            opt(w.p90),
            opt(w.p90_ci95.map(|x| x[0])),
            opt(w.p90_ci95.map(|x| x[1])),
            opt(w.p50),
            opt(w.min_p90),
            opt(w.min_p90_ci95.map(|x| x[0])),
            opt(w.min_p90_ci95.map(|x| x[1])),
            w.status_name(),
            w.p90_bound
                .map(|b| format!("{} {}", b.op.symbol(), num(b.mps)))
                .unwrap_or_default(),
        ]);
        for m in [
            &c.energy_j,
            &c.rms_cross_track_m,
            &c.max_cross_track_m,
            &c.time_in_corridor_frac,
        ] {
            row.push(m.n.to_string());
            row.extend(
                [
                    m.mean,
                    m.mean_ci95[0],
                    m.mean_ci95[1],
                    m.p50,
                    m.p50_ci95[0],
                    m.p50_ci95[1],
                    m.p95,
                ]
                .map(num),
            );
        }
        // Not pairs: the paired columns stay empty.
        let paired = c.vs_baseline_unpaired_because.is_none();
        let p = |x: f64| if paired { num(x) } else { String::new() };
        for d in &c.vs_baseline {
            row.push(if paired {
                d.pairs.to_string()
            } else {
                String::new()
            });
            row.extend([
                p(d.median),
                p(d.median_ci95[0]),
                p(d.median_ci95[1]),
                num(d.unpaired_median_ci95[0]),
                num(d.unpaired_median_ci95[1]),
                p(d.case_higher),
                p(d.case_lower),
                p(d.mean),
                p(d.paired_ci95[0]),
                p(d.paired_ci95[1]),
                num(d.unpaired_ci95[0]),
                num(d.unpaired_ci95[1]),
            ]);
        }
        row.push(csv_text(
            c.vs_baseline_unpaired_because.as_deref().unwrap_or(""),
        ));
        out += &row.join(",");
        out.push('\n');
    }
    out
}
