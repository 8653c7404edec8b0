//! A contrast of two runs, or of two cases of a study: B against A, each
//! metric's difference with its 95 % interval and a verdict in words.
//!
//! Where the two share random numbers (the same path, climate, seed and
//! parameter draws, so that trajectory i of A and of B drew the same
//! streams, which their drawn inputs confirm), the differences are paired
//! trajectory by trajectory over the ids both flew: energy, tracking and
//! time over the pairs in which both completed, success over every pair
//! with McNemar's exact test on the discordant pairs. Otherwise they are
//! unpaired, and said so, and success is compared by Newcombe's hybrid
//! score interval of the two proportions.
//!
//! A metric's verdict rests on the Hodges-Lehmann shift of B against A
//! with its distribution-free 95 % interval (`stats::rank`): paired, the
//! median of the Walsh averages of the paired differences with the
//! Wilcoxon signed-rank interval; unpaired, the median of all differences
//! with the Mann-Whitney interval. Beside it stands the share of pairs in
//! which B is higher, so that a shift a few pairs carry cannot pass for
//! one most pairs show. The mean difference (paired: percentile bootstrap;
//! unpaired: the normal interval 1.96 sqrt(s_a^2 / n_a + s_b^2 / n_b))
//! stays in `compare.json` for whoever needs it, and is never the verdict:
//! on skewed outcomes a few long missions carry it. A difference whose
//! interval holds zero is "no difference".

use super::compare::{difference, MetricOf};
use crate::error::{Error, Result};
use crate::model::flight::{FlightResult, Outcome};
use crate::report::data::RunData;
use crate::stats::binomial::{mcnemar_p, newcombe, Proportion};
use crate::stats::nullable;
use crate::stats::rank;
use crate::summary::Summary;
use serde::{Deserialize, Serialize};
use std::path::Path;

/// The metrics a contrast compares over completed missions: (name, what it
/// is in words, unit shown, scale from the base unit, getter).
const METRICS: [(&str, &str, &str, f64, MetricOf); 5] = [
    ("energy_j", "energy", "kJ", 1e-3, |r| r.energy_j),
    (
        "rms_cross_track_m",
        "RMS cross-track error",
        "m",
        1.0,
        |r| r.rms_cross_track_m,
    ),
    (
        "max_cross_track_m",
        "maximum cross-track error",
        "m",
        1.0,
        |r| r.max_cross_track_m,
    ),
    (
        "time_in_corridor_frac",
        "time in corridor",
        "%",
        100.0,
        |r| r.time_in_corridor_frac,
    ),
    ("flight_time_s", "flight time", "s", 1.0, |r| {
        r.flight_time_s
    }),
];

/// The statistic of a paired metric verdict, as `compare.json` names it.
pub const PAIRED_STATISTIC: &str = "hodges_lehmann_signed_rank";

/// The statistic of an unpaired metric verdict.
pub const UNPAIRED_STATISTIC: &str = "hodges_lehmann_mann_whitney";

/// The statistic in words, as every verdict sentence names it.
pub fn statistic_words(paired: bool) -> &'static str {
    if paired {
        "median paired difference (Hodges-Lehmann, Wilcoxon signed-rank 95 % interval)"
    } else {
        "median difference (Hodges-Lehmann, Mann-Whitney 95 % interval)"
    }
}

/// Success of B against A.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SuccessContrast {
    pub a: Proportion,
    pub b: Proportion,
    /// B's success less A's, as a fraction.
    #[serde(with = "nullable")]
    pub difference: f64,
    /// Its 95 % interval: the bootstrap of the paired 0/1 differences, or
    /// Newcombe's interval when unpaired.
    #[serde(with = "nullable::pair")]
    pub ci95: [f64; 2],
    /// Paired only: trajectories that completed in A but not in B, and in
    /// B but not in A, and McNemar's exact two-sided p-value on them.
    pub a_only: Option<usize>,
    pub b_only: Option<usize>,
    pub mcnemar_p: Option<f64>,
}

/// One metric of B against A, in the metric's base unit.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct MetricContrast {
    pub metric: String,
    /// Missions compared, of A and of B: paired, the pairs in which both
    /// completed (the two counts are equal); unpaired, each one's
    /// completed missions.
    pub n: [usize; 2],
    /// The statistic of `difference`: `PAIRED_STATISTIC` or
    /// `UNPAIRED_STATISTIC`.
    pub statistic: String,
    /// The Hodges-Lehmann shift of B against A (the verdict's statistic).
    #[serde(with = "nullable")]
    pub difference: f64,
    /// Its distribution-free 95 % interval (undefined with five pairs or
    /// fewer).
    #[serde(with = "nullable::pair")]
    pub ci95: [f64; 2],
    /// Share of the pairs (unpaired: of all couples of an A and a B
    /// mission) in which B is higher, and in which it is lower.
    #[serde(with = "nullable")]
    pub b_higher: f64,
    #[serde(with = "nullable")]
    pub b_lower: f64,
    /// Medians of A and of B over those missions.
    #[serde(with = "nullable")]
    pub median_a: f64,
    #[serde(with = "nullable")]
    pub median_b: f64,
    /// Means of A and of B over those missions.
    #[serde(with = "nullable")]
    pub mean_a: f64,
    #[serde(with = "nullable")]
    pub mean_b: f64,
    /// Mean of B less mean of A (paired: the mean paired difference), and
    /// its 95 % interval (paired: percentile bootstrap; unpaired: normal).
    #[serde(with = "nullable")]
    pub mean_difference: f64,
    #[serde(with = "nullable::pair")]
    pub mean_ci95: [f64; 2],
}

/// `compare.json`, and a study's contrast.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Contrast {
    pub a: String,
    pub b: String,
    /// Whether the differences are paired (A and B share random numbers).
    pub paired: bool,
    /// Why they are not, when not.
    pub unpaired_because: Option<String>,
    pub trajectories: [usize; 2],
    pub success: SuccessContrast,
    /// Over completed missions.
    pub metrics: Vec<MetricContrast>,
    /// The contrast in one paragraph.
    pub verdict: String,
}

/// The trajectories of A and B that share random numbers: those of the
/// ids both flew, when their seeds agree (results are in id order).
pub fn common(ra: &[FlightResult], rb: &[FlightResult]) -> (Vec<FlightResult>, Vec<FlightResult>) {
    let ids: std::collections::BTreeSet<u32> = ra.iter().map(|r| r.id).collect();
    let both: std::collections::BTreeSet<u32> = rb
        .iter()
        .map(|r| r.id)
        .filter(|id| ids.contains(id))
        .collect();
    let keep = |rs: &[FlightResult]| -> Vec<FlightResult> {
        rs.iter()
            .filter(|r| both.contains(&r.id))
            .cloned()
            .collect()
    };
    (keep(ra), keep(rb))
}

/// The first field in which two scenario tables differ, in words
/// ("`length_m` 300 and 120", "`speed` only in A"), or `None` where they
/// are the same; `at` is the table's dotted name.
fn first_difference(at: &str, a: Option<&toml::Value>, b: Option<&toml::Value>) -> Option<String> {
    let name = |k: &str| {
        if at.is_empty() {
            k.to_string()
        } else {
            format!("{at}.{k}")
        }
    };
    match (a, b) {
        (None, None) => None,
        (Some(_), None) => Some(format!("`{at}` only in A")),
        (None, Some(_)) => Some(format!("`{at}` only in B")),
        (Some(toml::Value::Table(x)), Some(toml::Value::Table(y))) => x
            .keys()
            .chain(y.keys().filter(|k| !x.contains_key(*k)))
            .find_map(|k| first_difference(&name(k), x.get(k), y.get(k))),
        (Some(x), Some(y)) if x == y => None,
        (Some(x), Some(y)) => Some(format!("`{at}` {x} and {y}")),
    }
}

/// What two runs' scenarios as run (`scenario.toml` of each folder) say
/// of pairing their trajectories: the path that makes the mission, and
/// the climate and parameter draws that make each trajectory's inputs.
/// The design (aerostat, control, tether, step) may differ: that is what
/// a comparison is for.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Scenarios {
    /// How the paths differ ("`[path]` field ..."), where they do.
    pub mission: Option<String>,
    /// Why the inputs are not shared, where the paths are the same.
    pub inputs: Option<String>,
}

impl Scenarios {
    /// From the two scenario texts; a text that does not parse counts as
    /// nothing in common.
    pub fn of(a: &str, b: &str) -> Self {
        let (Ok(ta), Ok(tb)) = (a.parse::<toml::Table>(), b.parse::<toml::Table>()) else {
            return Self {
                mission: None,
                inputs: Some("their scenarios could not be read as TOML".into()),
            };
        };
        let field = |key: &str| first_difference(key, ta.get(key), tb.get(key));
        let mission = field("path").map(|d| format!("they fly different paths ({d})"));
        let inputs = field("wind")
            .map(|d| format!("their climates differ ({d})"))
            .or_else(|| {
                ["mass_sigma_frac", "drag_sigma_frac"]
                    .iter()
                    .find_map(|k| {
                        let get =
                            |t: &toml::Table| t.get("monte_carlo").and_then(|m| m.get(*k)).cloned();
                        first_difference(
                            &format!("monte_carlo.{k}"),
                            get(&ta).as_ref(),
                            get(&tb).as_ref(),
                        )
                    })
                    .map(|d| format!("their parameter draws differ ({d})"))
            });
        Self { mission, inputs }
    }
}

/// The first common trajectory whose drawn inputs differ between A and B
/// (bit for bit; the same where both are undefined), in words: the mean
/// wind's direction, the mass and drag factors and a measured climate's
/// start, which no design field moves (the mean speed is the climate's at
/// the flight altitude, which a design may change).
fn drawn_apart(ca: &[FlightResult], cb: &[FlightResult]) -> Option<String> {
    let same = |x: f64, y: f64| x.to_bits() == y.to_bits() || (x.is_nan() && y.is_nan());
    ca.iter().zip(cb).find_map(|(x, y)| {
        let draws = [
            (
                "mean wind direction",
                x.mean_wind_from_deg,
                y.mean_wind_from_deg,
            ),
            ("mass scale", x.mass_scale, y.mass_scale),
            ("drag scale", x.drag_scale, y.drag_scale),
            (
                "start",
                x.start.map_or(f64::NAN, |s| s.start_s),
                y.start.map_or(f64::NAN, |s| s.start_s),
            ),
        ];
        draws.iter().find(|d| !same(d.1, d.2)).map(|(what, u, v)| {
            format!("trajectory {} drew a different {what} ({u} and {v})", x.id)
        })
    })
}

/// Why B's trajectories are not pairs of A's, or `None` where they are:
/// one mission, one seed, the same inputs (`scenarios`), and the same
/// drawn inputs for every common id (`ca`, `cb`, the runs' common ids in
/// order).
pub fn unpaired_because(
    sa: &Summary,
    ca: &[FlightResult],
    sb: &Summary,
    cb: &[FlightResult],
    scenarios: &Scenarios,
) -> Option<String> {
    if let Some(m) = &scenarios.mission {
        Some(m.clone())
    } else if sa.seed != sb.seed {
        Some(format!("their seeds differ ({} and {})", sa.seed, sb.seed))
    } else if let Some(m) = &scenarios.inputs {
        Some(m.clone())
    } else if ca.is_empty() {
        Some("they flew no trajectory id in common".to_string())
    } else {
        drawn_apart(ca, cb)
    }
}

/// B (`sb`, `rb`) against A (`sa`, `ra`), paired unless `scenarios` or
/// the results say the trajectories are not pairs; `seed` drives the
/// bootstraps.
#[allow(clippy::too_many_arguments)]
pub fn contrast(
    a: &str,
    sa: &Summary,
    ra: &[FlightResult],
    b: &str,
    sb: &Summary,
    rb: &[FlightResult],
    scenarios: &Scenarios,
    seed: u64,
) -> Contrast {
    let trajectories = [ra.len(), rb.len()];
    let (ca, cb) = common(ra, rb);
    let why = unpaired_because(sa, &ca, sb, &cb, scenarios);
    let paired = why.is_none();
    let (ra, rb) = if paired { (&ca[..], &cb[..]) } else { (ra, rb) };
    let completed: fn(&FlightResult) -> bool = |r| r.outcome == Outcome::Completed;
    let rate = |rs: &[FlightResult]| {
        Proportion::new(
            rs.iter()
                .filter(|r| r.outcome == Outcome::Completed)
                .count(),
            rs.len(),
        )
    };
    let (pa, pb) = (rate(ra), rate(rb));
    let success = if paired {
        let d = difference(
            "success",
            "all",
            |r| (r.outcome == Outcome::Completed) as u8 as f64,
            |_| true,
            rb,
            ra,
            seed + 99,
        );
        let a_only = ra
            .iter()
            .zip(rb)
            .filter(|(x, y)| completed(x) && !completed(y))
            .count();
        let b_only = ra
            .iter()
            .zip(rb)
            .filter(|(x, y)| !completed(x) && completed(y))
            .count();
        SuccessContrast {
            a: pa,
            b: pb,
            difference: pb.p - pa.p,
            ci95: d.paired_ci95,
            a_only: Some(a_only),
            b_only: Some(b_only),
            mcnemar_p: Some(mcnemar_p(a_only, b_only)),
        }
    } else {
        SuccessContrast {
            a: pa,
            b: pb,
            difference: pb.p - pa.p,
            ci95: newcombe(&pb, &pa),
            a_only: None,
            b_only: None,
            mcnemar_p: None,
        }
    };
    let metrics = METRICS
        .iter()
        .enumerate()
        .map(|(i, &(name, _, _, _, f))| {
            let d = difference(
                name,
                "both_completed",
                f,
                completed,
                rb,
                ra,
                seed + i as u64,
            );
            let values = |rs: &[FlightResult], keep: &dyn Fn(usize) -> bool| -> Vec<f64> {
                rs.iter()
                    .enumerate()
                    .filter(|(j, r)| completed(r) && keep(*j))
                    .map(|(_, r)| f(r))
                    .collect()
            };
            let both = |j: usize| completed(&ra[j]) && completed(&rb[j]);
            let keep: &dyn Fn(usize) -> bool = if paired { &both } else { &|_| true };
            let (va, vb) = (values(ra, keep), values(rb, keep));
            let (shift, statistic, mean_difference, mean_ci95) = if paired {
                let diffs: Vec<f64> = vb.iter().zip(&va).map(|(b, a)| b - a).collect();
                (
                    rank::paired(&diffs),
                    PAIRED_STATISTIC,
                    d.mean,
                    d.paired_ci95,
                )
            } else {
                (
                    rank::two_sample(&va, &vb),
                    UNPAIRED_STATISTIC,
                    mean_of(&vb) - mean_of(&va),
                    d.unpaired_ci95,
                )
            };
            MetricContrast {
                metric: name.into(),
                n: [va.len(), vb.len()],
                statistic: statistic.into(),
                difference: shift.estimate,
                ci95: shift.ci95,
                b_higher: shift.b_higher,
                b_lower: shift.b_lower,
                median_a: median_of(&va),
                median_b: median_of(&vb),
                mean_a: mean_of(&va),
                mean_b: mean_of(&vb),
                mean_difference,
                mean_ci95,
            }
        })
        .collect();
    let mut c = Contrast {
        a: a.into(),
        b: b.into(),
        paired,
        unpaired_because: why,
        trajectories,
        success,
        metrics,
        verdict: String::new(),
    };
    c.verdict = verdict(&c);
    c
}

fn mean_of(v: &[f64]) -> f64 {
    v.iter().sum::<f64>() / v.len() as f64
}

fn median_of(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    crate::stats::percentile(&s, 50.0)
}

/// The name a folder goes by in a contrast: its last component.
fn name_of(dir: &Path) -> String {
    dir.file_name().map_or_else(
        || dir.display().to_string(),
        |n| n.to_string_lossy().into_owned(),
    )
}

/// Whether a comparison may be of runs that fly different paths.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Missions {
    /// Refused (`skysail compare` without `--unpaired`).
    Same,
    /// Compared unpaired, with the reason (`--unpaired`, and a study's or
    /// an optimisation's contrasts, whose cases a study's axes made).
    MayDiffer,
}

/// B against A, from their folders (`skysail compare`, and a study's
/// contrasts from its case folders, so the two agree); the bootstraps are
/// seeded from A's seed.
pub fn contrast_of(a: &Path, b: &Path, missions: Missions) -> Result<Contrast> {
    contrast_named(a, &name_of(a), b, &name_of(b), missions)
}

/// `contrast_of`, the two runs called `name_a` and `name_b` in the verdict.
pub fn contrast_named(
    a: &Path,
    name_a: &str,
    b: &Path,
    name_b: &str,
    missions: Missions,
) -> Result<Contrast> {
    // Every file as skysail wrote it, before anything of it is read.
    crate::report::files::verify_for_reading(a)?;
    crate::report::files::verify_for_reading(b)?;
    let (da, db) = (RunData::load(a)?, RunData::load(b)?);
    for d in [&da, &db] {
        if d.summary.replayed_ids.is_some() {
            return Err(Error::Malformed {
                file: d.dir.display().to_string(),
                message: "is a replay of a few trajectories (--only), not a run to compare".into(),
            });
        }
    }
    let scenarios = Scenarios::of(&da.scenario_toml, &db.scenario_toml);
    if let (Some(d), Missions::Same) = (&scenarios.mission, missions) {
        return Err(Error::Incomparable {
            message: format!(
                "{} and {}: {d}, so they are different missions and their trajectories are \
                 not pairs; pass --unpaired to compare them unpaired",
                a.display(),
                b.display()
            ),
        });
    }
    Ok(contrast(
        name_a,
        &da.summary,
        &da.results,
        name_b,
        &db.summary,
        &db.results,
        &scenarios,
        da.summary.seed ^ 0xc0_ffee,
    ))
}

/// A contrast of a study, with what it contrasts in words.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct StudyContrast {
    pub label: String,
    /// Its family in the study's roll-up.
    #[serde(default)]
    pub family: String,
    #[serde(flatten)]
    pub contrast: Contrast,
}

/// A number in the unit's resolution (a zero without its sign).
fn show(x: f64) -> String {
    let x = if x == 0.0 { 0.0 } else { x };
    let a = x.abs();
    if !x.is_finite() {
        "-".into()
    } else if a >= 100.0 {
        format!("{x:.0}")
    } else if a >= 10.0 {
        format!("{x:.1}")
    } else {
        format!("{x:.2}")
    }
}

/// The shares of pairs in which B is higher and lower, in words: "higher
/// in 72 % of pairs, lower in 28 %" (unpaired: "of couples").
fn share_words(m: &MetricContrast, paired: bool) -> String {
    format!(
        "higher in {:.0} % of {}, lower in {:.0} %",
        100.0 * m.b_higher,
        if paired { "pairs" } else { "couples" },
        100.0 * m.b_lower,
    )
}

/// One metric's difference in words: "B uses 11.3 kJ (4.8 .. 17.9) less
/// energy (higher in 20 % of pairs, lower in 80 %)", or "no difference in
/// energy (+0.4 kJ, -1.2 .. 2.0; higher in ...)".
fn metric_words(m: &MetricContrast, paired: bool) -> String {
    let Some(&(_, words, unit, scale, _)) = METRICS.iter().find(|x| x.0 == m.metric) else {
        return String::new();
    };
    let (d, [lo, hi]) = (m.difference * scale, m.ci95.map(|x| x * scale));
    if !d.is_finite() {
        return format!("{words}: no missions to compare");
    }
    if !lo.is_finite() {
        return format!(
            "{words}: too few to compare ({} and {}; a 95 % interval needs six)",
            m.n[0], m.n[1]
        );
    }
    let share = share_words(m, paired);
    if lo <= 0.0 && 0.0 <= hi {
        return format!(
            "no difference in {words} ({}{} {unit}, {} .. {}; {share})",
            if show(d).starts_with('-') { "" } else { "+" },
            show(d),
            show(lo),
            show(hi)
        );
    }
    let (more, a, b) = if d > 0.0 {
        ("more", lo, hi)
    } else {
        ("less", -hi, -lo)
    };
    let verb = if m.metric == "energy_j" {
        "uses"
    } else {
        "has"
    };
    format!(
        "B {verb} {} {unit} ({} .. {}) {more} {words} ({share})",
        show(d.abs()),
        show(a),
        show(b)
    )
}

/// The contrast in one paragraph.
fn verdict(c: &Contrast) -> String {
    let s = &c.success;
    let pct = |x: f64| format!("{:.1} %", 100.0 * x);
    let points = |x: f64| format!("{}{:.1}", if x >= 0.0 { "+" } else { "" }, 100.0 * x);
    let basis = if c.paired {
        let n = c.success.a.n;
        let of = if c.trajectories == [n, n] {
            String::new()
        } else {
            format!(
                " (the ids both flew, of {} and {})",
                c.trajectories[0], c.trajectories[1]
            )
        };
        format!("paired over {n} trajectories that share random numbers{of}")
    } else {
        format!(
            "unpaired, as {}, over {} and {} trajectories",
            c.unpaired_because
                .as_deref()
                .unwrap_or("no common random numbers"),
            c.trajectories[0],
            c.trajectories[1]
        )
    };
    let same = s.ci95[0] <= 0.0 && 0.0 <= s.ci95[1];
    let test = match (s.a_only, s.b_only, s.mcnemar_p) {
        (Some(a), Some(b), Some(p)) => format!(
            "; {a} completed in A only, {b} in B only, McNemar p {}",
            if p < 0.001 {
                "< 0.001".to_string()
            } else {
                format!("= {p:.3}")
            }
        ),
        _ => String::new(),
    };
    let success = format!(
        "success {} against {}: {} (difference {} points, {} .. {}{test})",
        pct(s.b.p),
        pct(s.a.p),
        if same {
            "no difference"
        } else if s.difference > 0.0 {
            "B succeeds more often"
        } else {
            "B succeeds less often"
        },
        points(s.difference),
        points(s.ci95[0]),
        points(s.ci95[1]),
    );
    let over = if c.paired {
        format!(
            "over the {} pairs in which both completed, by the {}",
            c.metrics.first().map_or(0, |m| m.n[0]),
            statistic_words(true)
        )
    } else {
        format!(
            "over each one's completed missions, by the {}",
            statistic_words(false)
        )
    };
    let metrics: Vec<String> = c
        .metrics
        .iter()
        .map(|m| metric_words(m, c.paired))
        .collect();
    let all_same = same
        && c.metrics
            .iter()
            .all(|m| m.ci95[0].is_finite() && m.ci95[0] <= 0.0 && 0.0 <= m.ci95[1]);
    format!(
        "B ({}) against A ({}), {basis}: {}{success}; {over}, {}.",
        c.b,
        c.a,
        if all_same {
            "no difference in any metric; "
        } else {
            ""
        },
        metrics.join("; ")
    )
}

/// `summary.md` of a contrast: the verdict and a table of every
/// difference with its statistic named.
pub fn markdown(c: &Contrast) -> String {
    let mut m = format!(
        "## skysail compare: {} against {}\n\n{}\n\n",
        c.b, c.a, c.verdict
    );
    let (stat, mean_stat) = if c.paired {
        (
            "median paired difference B - A (Hodges-Lehmann; Wilcoxon signed-rank 95 % interval)",
            "mean paired difference (bootstrap 95 % interval)",
        )
    } else {
        (
            "median difference B - A (Hodges-Lehmann; Mann-Whitney 95 % interval)",
            "difference of means (normal 95 % interval)",
        )
    };
    let share = if c.paired {
        "pairs with B higher / lower"
    } else {
        "couples with B higher / lower"
    };
    m += &format!("| metric | A: median | B: median | {stat} | {share} | {mean_stat} | missions |\n|---|---|---|---|---|---|---|\n");
    let s = &c.success;
    let discordant = match (s.a_only, s.b_only) {
        (Some(a), Some(b)) => format!("{b} / {a} (completed in B only / in A only)"),
        _ => "-".into(),
    };
    m += &format!(
        "| success (%) | {:.1} ({} of {}) | {:.1} ({} of {}) | - | {discordant} | {:+.1} ({:.1} .. {:.1}) points | {} and {} |\n",
        100.0 * s.a.p,
        s.a.k,
        s.a.n,
        100.0 * s.b.p,
        s.b.k,
        s.b.n,
        100.0 * s.difference,
        100.0 * s.ci95[0],
        100.0 * s.ci95[1],
        s.a.n,
        s.b.n
    );
    for x in &c.metrics {
        let Some(&(_, words, unit, scale, _)) = METRICS.iter().find(|y| y.0 == x.metric) else {
            continue;
        };
        m += &format!(
            "| {words} ({unit}) | {} | {} | {} ({} .. {}) | {:.0} % / {:.0} % | {} ({} .. {}) | {} |\n",
            show(x.median_a * scale),
            show(x.median_b * scale),
            show(x.difference * scale),
            show(x.ci95[0] * scale),
            show(x.ci95[1] * scale),
            100.0 * x.b_higher,
            100.0 * x.b_lower,
            show(x.mean_difference * scale),
            show(x.mean_ci95[0] * scale),
            show(x.mean_ci95[1] * scale),
            if c.paired {
                format!("{} pairs, both completed", x.n[0])
            } else {
                format!("{} and {} completed", x.n[0], x.n[1])
            }
        );
    }
    m
}
