//! Mission success against mean wind speed, as a run reports it: the
//! envelope (`envelope`: a logistic where the data are monotone and the
//! logistic fits them, a penalised spline otherwise, with a 95 % band), the
//! ranges of wind where the fitted success is at least 90 % and 50 %, and
//! the limits that bound them, each with its 95 % interval (the winds around
//! it where the level lies inside the band; for the logistic, Fieller's
//! interval), MODEL.md sections 14 and 18. The fit runs on trajectories
//! grouped by speed in steps of `GROUP_MPS`, so its cost does not grow with
//! the run. A limit is reported only where the run establishes it: at least
//! `MIN_EVENTS` failures and successes, a fit that passes its checks, and
//! the limit with its whole interval inside the sampled winds; otherwise the
//! run says why, with a one-sided bound where the data give one, and gives
//! the success by wind bins.
//!
//! `p90` and `min_p90` keep their meaning for the range of winds at 90 %
//! success that holds the most trajectories: the highest wind at 90 %
//! success (where success falls beyond it) and the lowest (where success
//! rises to it, a sail that needs wind). Where success rises and falls both
//! are given; `ranges_90` lists every range.

use super::envelope::{self, Bin, Checks, Fit, Shape};
use serde::{Deserialize, Serialize};

/// A fitted curve: p(U) = 1 / (1 + exp(-(b0 + b1 U))), U in m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Logistic {
    pub b0: f64,
    /// Per m/s; negative when success falls with wind.
    pub b1: f64,
}

impl Logistic {
    pub fn p(&self, u: f64) -> f64 {
        1.0 / (1.0 + (-(self.b0 + self.b1 * u)).exp())
    }
    /// The speed at success probability `p`, m/s.
    pub fn speed_at(&self, p: f64) -> f64 {
        ((p / (1.0 - p)).ln() - self.b0) / self.b1
    }
}

/// Width of the speed groups the fit runs on, m/s: the trajectories of one
/// group share its centre speed, an error of at most half of this, far
/// below any interval of a limit speed, and the fit costs the number of
/// groups rather than of trajectories.
pub const GROUP_MPS: f64 = 1e-3;

/// Trajectories grouped by speed: (centre speed m/s, successes, trials).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Groups {
    pub speed: Vec<f64>,
    pub ok: Vec<f64>,
    pub n: Vec<f64>,
}

/// Group index of each trajectory and the centre speed of each group.
fn group_index(u: &[f64]) -> (Vec<usize>, Vec<f64>) {
    let key = |x: f64| (x / GROUP_MPS).round() as i64;
    let mut keys: Vec<i64> = u.iter().map(|&x| key(x)).collect();
    keys.sort_unstable();
    keys.dedup();
    let index = u
        .iter()
        .map(|&x| keys.binary_search(&key(x)).expect("every key is listed"))
        .collect();
    (index, keys.iter().map(|&k| k as f64 * GROUP_MPS).collect())
}

impl Groups {
    fn from_counts(centres: &[f64], ok: &[f64], n: &[f64]) -> Self {
        let keep: Vec<usize> = (0..centres.len()).filter(|&g| n[g] > 0.0).collect();
        Self {
            speed: keep.iter().map(|&g| centres[g]).collect(),
            ok: keep.iter().map(|&g| ok[g]).collect(),
            n: keep.iter().map(|&g| n[g]).collect(),
        }
    }
}

/// The logistic a degree-1 fit describes, in m/s.
fn as_logistic(f: &Fit) -> Option<Logistic> {
    match f.basis {
        envelope::Basis::Poly {
            degree: 1,
            mean,
            sd,
        } => Some(Logistic {
            b0: f.beta[0] - f.beta[1] * mean / sd,
            b1: f.beta[1] / sd,
        }),
        _ => None,
    }
}

impl Groups {
    /// The trajectories' outcomes counted into their speed groups.
    pub fn of(u: &[f64], ok: &[bool]) -> Self {
        let (index, centres) = group_index(u);
        let (mut k, mut n) = (vec![0.0; centres.len()], vec![0.0; centres.len()]);
        for (&g, &o) in index.iter().zip(ok) {
            k[g] += o as u8 as f64;
            n[g] += 1.0;
        }
        Self::from_counts(&centres, &k, &n)
    }
}

/// Fewest failures, and fewest successes, from which a limit speed is
/// estimated: five events of the rarer outcome per fitted slope
/// (Vittinghoff & McCulloch, Am. J. Epidemiol. 165, 2007: from five to nine
/// events per variable, bias and coverage are no worse than at the ten of
/// Peduzzi et al., J. Clin. Epidemiol. 49, 1996). The replication study
/// (`skysail bench --coverage`, docs/outputs.md) measures it: at ten, the
/// runs of 400 trajectories that establish a limit are those with more
/// failures than their share, and their intervals miss the long-run limit
/// too often.
pub const MIN_EVENTS: usize = 5;

/// Which way success goes with mean wind speed in the fit.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Trend {
    /// Success falls with wind: the limits are the highest winds at 90 %
    /// and 50 % success (`p90`, `p50`).
    Falls,
    /// Success rises with wind (a sail needs wind): the limits are the
    /// lowest winds at 90 % and 50 % success (`min_p90`, `min_p50`).
    Rises,
    /// Success rises and then falls: the range at 90 % success has a lowest
    /// (`min_p90`) and a highest wind (`p90`).
    Peaks,
}

/// Whether a limit speed is established, and if not, why.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum Status {
    /// The estimate and its whole 95 % interval lie inside the sampled winds.
    Established,
    /// Fewer than `MIN_EVENTS` failures.
    TooFewFailures,
    /// Fewer than `MIN_EVENTS` successes.
    TooFewSuccesses,
    /// The band does not separate the level from the winds sampled: the
    /// level lies inside the band at both ends of the sampled winds.
    #[default]
    NoTrend,
    /// The estimate or its interval reaches beyond the sampled winds: the
    /// run gives a one-sided bound (`bound`) instead of a value.
    BeyondSampled,
    /// The fitted success stays below the level at every sampled wind.
    NotReached,
    /// Neither the logistic nor the spline passes its checks: the run gives
    /// the bins only.
    NoFit,
    /// The two ends of a range lie inside one stretch where the level is
    /// within the band: the band cannot tell them apart, so the range may
    /// be empty.
    Unseparated,
}

/// A one-sided bound on a limit speed the run cannot place: `>` 11.25 m/s.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Bound {
    /// `>` or `<`.
    pub op: Side,
    pub mps: f64,
}

/// The side of a bound.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
pub enum Side {
    #[serde(rename = ">")]
    Above,
    #[serde(rename = "<")]
    Below,
}

impl Side {
    pub fn symbol(self) -> &'static str {
        match self {
            Self::Above => ">",
            Self::Below => "<",
        }
    }
}

/// One end of a range of wind that is a limit (a crossing of the level by
/// the fit inside the sampled winds), judged: its value and 95 % interval
/// where established, else why, with a one-sided bound where there is one.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct End {
    pub mps: Option<f64>,
    pub ci95: Option<[f64; 2]>,
    pub status: Status,
    pub bound: Option<Bound>,
    /// The fit's crossing, m/s, whether established or not.
    pub estimate_mps: f64,
}

/// A range of mean wind over which the fitted success is at least a level.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
pub struct Range {
    /// Its lowest and highest wind, m/s: a limit, or the edge of the
    /// sampled winds.
    pub from_mps: f64,
    pub to_mps: f64,
    /// The ends that are limits; `null` where the range runs to the edge of
    /// the sampled winds.
    pub from: Option<End>,
    pub to: Option<End>,
    /// Trajectories flown in mean winds of the range.
    pub trajectories: usize,
}

/// The operating wind envelope of a run, as written to `summary.json`.
/// Every speed is a trajectory's mean wind speed, m/s. A speed is given
/// only where the run establishes it (`Status::Established`); otherwise it
/// is `null`, its status says why, and where the data allow, `*_bound`
/// gives a one-sided bound.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(default)]
pub struct WindLimit {
    /// Highest mean wind at 90 % mission success, where success falls with
    /// wind (or rises and falls).
    pub p90: Option<f64>,
    pub p90_ci95: Option<[f64; 2]>,
    /// Highest mean wind at 50 % mission success.
    pub p50: Option<f64>,
    pub p50_ci95: Option<[f64; 2]>,
    /// Lowest mean wind at 90 % mission success, where success rises with
    /// wind (or rises and falls).
    pub min_p90: Option<f64>,
    pub min_p90_ci95: Option<[f64; 2]>,
    /// Lowest mean wind at 50 % mission success.
    pub min_p50: Option<f64>,
    pub min_p50_ci95: Option<[f64; 2]>,
    /// Which way success goes with wind over the range at 90 % success;
    /// `null` when no limit is fitted.
    pub trend: Option<Trend>,
    /// Whether the 90 % speed on the trend's side is established (the
    /// highest wind where success peaks).
    pub p90_status: Status,
    pub p90_bound: Option<Bound>,
    /// Whether the 50 % speed on the trend's side is established.
    pub p50_status: Status,
    pub p50_bound: Option<Bound>,
    /// Trajectories that failed and that succeeded.
    pub failures: usize,
    pub successes: usize,
    /// The lowest and highest mean wind of the run's trajectories, m/s.
    pub sampled_mps: Option<[f64; 2]>,
    /// The shape fitted, and the checks that chose it.
    pub shape: Option<Shape>,
    pub checks: Option<Checks>,
    /// The fitted logistic, where the shape is the logistic.
    pub fit: Option<Logistic>,
    /// Every range of wind at 90 % and at 50 % fitted success.
    pub ranges_90: Vec<Range>,
    pub ranges_50: Vec<Range>,
    /// The fit and its pointwise 95 % band across the sampled winds:
    /// [speed m/s, success, lower edge, upper edge], success as a fraction.
    pub band: Vec<[f64; 4]>,
    /// Success by wind bin with Wilson intervals: the data beside the fit.
    pub bins: Vec<Bin>,
    /// Why a speed is missing, when one is.
    pub note: Option<String>,
}

/// The established speeds and the bounds of `WindLimit::drawn`.
pub type Drawn = (Vec<(u8, f64, [f64; 2])>, Vec<(u8, Bound)>);

/// Judges the estimate `x` at one success level with its interval (`None`
/// when there is none) against the sampled winds `lo..hi`.
fn judge(x: f64, ci: Option<[f64; 2]>, lo: f64, hi: f64) -> End {
    let end = |mps, ci95, status, bound| End {
        mps,
        ci95,
        status,
        bound,
        estimate_mps: x,
    };
    let beyond = |op, mps| end(None, None, Status::BeyondSampled, Some(Bound { op, mps }));
    let Some([a, b]) = ci.filter(|_| x.is_finite()) else {
        return end(None, None, Status::NoTrend, None);
    };
    if x > hi {
        beyond(Side::Above, hi)
    } else if x < lo {
        beyond(Side::Below, lo)
    } else if a < lo && b > hi {
        end(None, None, Status::NoTrend, None)
    } else if b > hi {
        beyond(Side::Above, a)
    } else if a < lo {
        beyond(Side::Below, b)
    } else {
        end(Some(x), Some([a, b]), Status::Established, None)
    }
}

/// "7.72 m/s (7.45 .. 7.99)", or "> 7.45 m/s" for a bound, or "?".
fn end_text(e: &End) -> String {
    match (e.mps, e.ci95, e.bound) {
        (Some(v), Some([a, b]), _) => format!("{v:.2} m/s ({a:.2} .. {b:.2})"),
        (.., Some(b)) => format!("{} {:.2} m/s", b.op.symbol(), b.mps),
        _ => format!("about {:.2} m/s", e.estimate_mps),
    }
}

impl WindLimit {
    /// The speed at `level` (90 or 50 % success) on the trend's side (the
    /// highest where success peaks).
    fn at(&self, level: u8) -> (Option<f64>, Option<[f64; 2]>, Status, Option<Bound>) {
        let rises = self.trend == Some(Trend::Rises);
        match (level, rises) {
            (90, false) => (self.p90, self.p90_ci95, self.p90_status, self.p90_bound),
            (90, true) => (
                self.min_p90,
                self.min_p90_ci95,
                self.p90_status,
                self.p90_bound,
            ),
            (_, false) => (self.p50, self.p50_ci95, self.p50_status, self.p50_bound),
            (_, true) => (
                self.min_p50,
                self.min_p50_ci95,
                self.p50_status,
                self.p50_bound,
            ),
        }
    }

    /// The fit's name and its checks, in one clause.
    pub fn fit_words(&self) -> String {
        match (self.shape, &self.checks) {
            (Some(s), Some(c)) => format!("{}: {}", s.words(), c.words()),
            (None, Some(c)) => format!("no fit passes its checks: {}", c.words()),
            _ => String::new(),
        }
    }

    /// Success by wind bin in one line: "4.0-4.5 m/s 82 % of 33
    /// (66 .. 91 %)", bin after bin.
    pub fn bins_line(&self) -> String {
        self.bins
            .iter()
            .map(|b| {
                format!(
                    "{:.1}-{:.1} m/s {:.0} % of {} ({:.0} .. {:.0} %)",
                    b.from_mps,
                    b.to_mps,
                    100.0 * b.completed as f64 / b.trajectories as f64,
                    b.trajectories,
                    100.0 * b.ci95[0],
                    100.0 * b.ci95[1]
                )
            })
            .collect::<Vec<_>>()
            .join("; ")
    }

    /// The highest fitted success and where, from the band.
    fn peak(&self) -> Option<(f64, f64)> {
        self.band
            .iter()
            .max_by(|a, b| a[1].total_cmp(&b[1]))
            .map(|b| (b[1], b[0]))
    }

    /// Why the speed at `level` is not established, in words.
    fn reason(&self, status: Status, bound: Option<Bound>) -> String {
        let n = self.failures + self.successes;
        let [lo, hi] = self.sampled_mps.unwrap_or([f64::NAN; 2]);
        let side = |op: Side| {
            if op == Side::Above {
                "highest"
            } else {
                "lowest"
            }
        };
        match (status, bound) {
            (Status::Established, _) => String::new(),
            _ if n == 0 => "no trajectories".into(),
            (Status::TooFewFailures, _) if self.failures == 0 => {
                format!("every trajectory succeeded, in mean winds of {lo:.2} to {hi:.2} m/s")
            }
            (Status::TooFewSuccesses, _) if self.successes == 0 => {
                format!("no trajectory succeeded, in mean winds of {lo:.2} to {hi:.2} m/s")
            }
            (Status::TooFewFailures, _) => format!(
                "{} failures of {n}, fewer than the {MIN_EVENTS} a limit is estimated from",
                self.failures
            ),
            (Status::TooFewSuccesses, _) => format!(
                "{} successes of {n}, fewer than the {MIN_EVENTS} a limit is estimated from",
                self.successes
            ),
            (Status::BeyondSampled, Some(b)) if b.mps == hi || b.mps == lo => {
                format!("beyond the {} wind sampled, {:.2} m/s", side(b.op), b.mps)
            }
            (Status::BeyondSampled, Some(b)) => format!(
                "its 95 % interval reaches beyond the {} wind sampled, {:.2} m/s",
                side(b.op),
                if b.op == Side::Above { hi } else { lo }
            ),
            (Status::NotReached, _) => match self.peak() {
                Some((p, u)) => format!(
                    "the fitted success stays below the level at every sampled wind (at most {:.0} % near {u:.2} m/s)",
                    100.0 * p
                ),
                None => "the fitted success stays below the level at every sampled wind".into(),
            },
            (Status::NoFit, _) => self.fit_words(),
            (Status::Unseparated, _) => {
                "the band cannot tell the range's two ends apart, so success may not reach the level at all".into()
            }
            _ => "the band does not separate the level within the winds sampled".into(),
        }
    }

    /// The 95 % Wilson interval of the run's success.
    pub fn success_interval(&self) -> [f64; 2] {
        super::binomial::wilson(self.successes, self.successes + self.failures)
    }

    /// The 90 % speed's status as `summary.json` spells it.
    pub fn status_name(&self) -> String {
        serde_json::to_value(self.p90_status)
            .ok()
            .and_then(|v| v.as_str().map(String::from))
            .unwrap_or_default()
    }

    /// Whether the envelope needs its bins beside it in words: not a
    /// monotone curve, or no fit at all.
    pub fn needs_bins(&self) -> bool {
        self.shape == Some(Shape::Spline)
            || matches!(self.p90_status, Status::NoFit | Status::NotReached)
    }

    /// The ranges at 90 % in words: "2.10 m/s (1.80 .. 2.40) to 7.20 m/s
    /// (6.90 .. 7.60)", an edge as "the lowest wind sampled, 0.42 m/s".
    fn ranges_text(&self) -> String {
        let [lo, hi] = self.sampled_mps.unwrap_or([f64::NAN; 2]);
        self.ranges_90
            .iter()
            .map(|r| {
                let from = r
                    .from
                    .as_ref()
                    .map_or(format!("the lowest sampled, {lo:.2} m/s"), end_text);
                let to =
                    r.to.as_ref()
                        .map_or(format!("the highest sampled, {hi:.2} m/s"), end_text);
                format!("{from} to {to}")
            })
            .collect::<Vec<_>>()
            .join(", and ")
    }

    /// The 90 % (and, where established, 50 %) speed in one sentence: the
    /// console, `summary.md` and the page print this.
    pub fn headline(&self) -> String {
        let rises = self.trend == Some(Trend::Rises);
        let shape = self.shape.map_or("", Shape::words);
        if self.ranges_90.len() > 1
            || (self.trend == Some(Trend::Peaks) && self.ranges_90.len() == 1)
        {
            let unseparated = self
                .ranges_90
                .iter()
                .flat_map(|r| [r.from, r.to])
                .flatten()
                .any(|e| e.status == Status::Unseparated);
            return format!(
                "90 % mission success in mean winds from {} ({shape}): success is not monotone in wind{}, see the bins",
                self.ranges_text(),
                if unseparated {
                    format!("; {}", self.reason(Status::Unseparated, None))
                } else {
                    String::new()
                }
            );
        }
        let (v, ci, status, bound) = self.at(90);
        let mut s = match (v, ci, bound) {
            (Some(v), Some([a, b]), _) if rises => format!(
                "90 % mission success from {v:.2} m/s mean wind up (95 % interval {a:.2} .. {b:.2} m/s, {shape}): success rises with wind"
            ),
            (Some(v), Some([a, b]), _) => format!(
                "90 % mission success up to {v:.2} m/s mean wind (95 % interval {a:.2} .. {b:.2} m/s, {shape})"
            ),
            (_, _, Some(b)) => format!(
                "90 % mission success {} {} {:.2} m/s mean wind ({})",
                if rises { "from" } else { "up to" },
                if b.op == Side::Above { "more than" } else { "less than" },
                b.mps,
                self.reason(status, Some(b))
            ),
            _ => format!(
                "90 % wind limit not established: {}",
                self.reason(status, None)
            ),
        };
        match (self.trend, self.min_p50, self.min_p50_ci95, self.at(50)) {
            (Some(Trend::Peaks), Some(l), Some([c, d]), (Some(v), Some([a, b]), ..)) => {
                s += &format!(
                    "; 50 % from {l:.2} m/s ({c:.2} .. {d:.2}) to {v:.2} m/s ({a:.2} .. {b:.2})"
                );
            }
            (_, _, _, (Some(v), Some([a, b]), ..)) => {
                s += &format!("; 50 % at {v:.2} m/s ({a:.2} .. {b:.2})");
            }
            _ => {}
        }
        s
    }

    /// The 90 % speed in a table cell: "7.72 m/s (7.45 .. 7.99)",
    /// "from 4.10 m/s (...)" where success rises, "4.10 .. 7.72 m/s" where
    /// it peaks, "> 11.25 m/s", or why not.
    pub fn cell(&self) -> String {
        let from = if self.trend == Some(Trend::Rises) {
            "from "
        } else {
            ""
        };
        if !self.ranges_90.is_empty()
            && (self.trend == Some(Trend::Peaks) || self.ranges_90.len() > 1)
        {
            let ends: Vec<String> = self
                .ranges_90
                .iter()
                .map(|r| format!("{:.2} .. {:.2}", r.from_mps, r.to_mps))
                .collect();
            return format!("{} m/s (not monotone)", ends.join(", "));
        }
        match self.at(90) {
            (Some(v), Some([a, b]), ..) => format!("{from}{v:.2} m/s ({a:.2} .. {b:.2})"),
            (_, _, _, Some(b)) => format!("{from}{} {:.2} m/s", b.op.symbol(), b.mps),
            (_, _, Status::TooFewFailures, _) => {
                format!("not established ({} failures)", self.failures)
            }
            (_, _, Status::TooFewSuccesses, _) => {
                format!("not established ({} successes)", self.successes)
            }
            (_, _, Status::NotReached, _) => match self.peak() {
                Some((p, _)) => format!("never 90 % (at most {:.0} %)", 100.0 * p),
                None => "never 90 %".into(),
            },
            (_, _, Status::NoFit, _) => "not established (no fit passes)".into(),
            _ => "not established (no trend)".into(),
        }
    }

    /// The established limits at 90 % and 50 % success, for figures:
    /// (success level, value, interval), and the bounds as (level, bound).
    pub fn drawn(&self) -> Drawn {
        let (mut values, mut bounds) = (Vec::new(), Vec::new());
        for (level, ranges) in [(90, &self.ranges_90), (50, &self.ranges_50)] {
            for e in ranges.iter().flat_map(|r| [r.from, r.to]).flatten() {
                match (e.mps, e.ci95, e.bound) {
                    (Some(v), Some(ci), _) => values.push((level, v, ci)),
                    (.., Some(b)) => bounds.push((level, b)),
                    _ => {}
                }
            }
        }
        (values, bounds)
    }
}

/// The range of `ranges` that holds the most trajectories.
fn main_range(ranges: &[Range]) -> Option<&Range> {
    ranges.iter().max_by_key(|r| r.trajectories)
}

/// Trajectories flown in mean winds of the span `s`.
fn held(g: &Groups, s: &envelope::Span) -> usize {
    g.speed
        .iter()
        .zip(&g.n)
        .filter(|(u, _)| (s.lo_mps..=s.hi_mps).contains(*u))
        .map(|(_, n)| *n as usize)
        .sum()
}

/// The ranges of wind at `level` success under the fit `f`, judged against
/// the sampled winds lo..hi; those holding no trajectory left out.
fn ranges_at(f: &Fit, g: &Groups, level: f64, lo: f64, hi: f64) -> Vec<Range> {
    envelope::spans(f, level, lo, hi)
        .iter()
        .map(|s| {
            // Ends whose stretches meet are not two limits.
            let apart = match (s.from, s.to) {
                (Some(a), Some(b)) => a.ci[1] < b.ci[0],
                _ => true,
            };
            let end = |c: &envelope::Crossing| {
                if apart {
                    judge(c.mps, Some(c.ci), lo, hi)
                } else {
                    End {
                        mps: None,
                        ci95: None,
                        status: Status::Unseparated,
                        bound: None,
                        estimate_mps: c.mps,
                    }
                }
            };
            Range {
                from_mps: s.lo_mps,
                to_mps: s.hi_mps,
                from: s.from.as_ref().map(end),
                to: s.to.as_ref().map(end),
                trajectories: held(g, s),
            }
        })
        // A range no trajectory flew in is the curve between two sparse
        // points, not a finding.
        .filter(|r| r.trajectories > 0)
        .collect()
}

/// The trend of the main range at 90 %, and whether the fit falls overall
/// (for a range across every sampled wind).
fn trend_of(main: &Range, f: &Fit, lo: f64, hi: f64) -> Trend {
    match (main.from.is_some(), main.to.is_some()) {
        (true, true) => Trend::Peaks,
        (true, false) => Trend::Rises,
        (false, true) => Trend::Falls,
        (false, false) if f.p(hi) > f.p(lo) => Trend::Rises,
        _ => Trend::Falls,
    }
}

/// The fitted shape of the run `w` refitted to other outcomes (a resample
/// of its trajectories), and the speed `key` names of it (`p90`, `p50`,
/// `min_p90`, `min_p50`): NaN where the refit does not give one inside the
/// run's sampled winds.
pub fn refit_speed(w: &WindLimit, u: &[f64], ok: &[bool], key: &str) -> f64 {
    let (Some(shape), Some([lo, hi])) = (w.shape, w.sampled_mps) else {
        return f64::NAN;
    };
    let g = Groups::of(u, ok);
    let f = match shape {
        Shape::Logistic => envelope::poly(&g, 1),
        Shape::Spline => w
            .checks
            .as_ref()
            .and_then(|c| c.spline_lambda)
            .and_then(|l| envelope::spline_with(&g, lo, hi, l)),
    };
    let Some(f) = f else {
        return f64::NAN;
    };
    let (level, upper) = match key {
        "p90" => (0.9, true),
        "p50" => (0.5, true),
        "min_p90" => (0.9, false),
        "min_p50" => (0.5, false),
        _ => return f64::NAN,
    };
    let spans = envelope::spans(&f, level, lo, hi);
    let main = spans.iter().max_by_key(|s| held(&g, s));
    main.and_then(|s| if upper { s.to } else { s.from })
        .map_or(f64::NAN, |c| c.mps)
}

/// Fits success against mean wind speed and finds the limit speeds.
pub fn wind_limit(u: &[f64], ok: &[bool], seed: u64) -> WindLimit {
    let n = u.len();
    let successes = ok.iter().filter(|&&o| o).count();
    let failures = n - successes;
    let lo = u.iter().cloned().fold(f64::INFINITY, f64::min);
    let hi = u.iter().cloned().fold(f64::NEG_INFINITY, f64::max);
    let mut w = WindLimit {
        failures,
        successes,
        sampled_mps: (n > 0).then_some([lo, hi]),
        bins: envelope::bins(u, ok),
        ..WindLimit::default()
    };
    // The rarer outcome decides.
    let status = if failures.min(successes) >= MIN_EVENTS {
        None
    } else if failures <= successes {
        Some(Status::TooFewFailures)
    } else {
        Some(Status::TooFewSuccesses)
    };
    let g = Groups::of(u, ok);
    let assessed = status.is_none().then(|| envelope::assess(&g, seed));
    let Some((chosen, checks)) = assessed else {
        let s = status.unwrap_or(Status::NoTrend);
        (w.p90_status, w.p50_status) = (s, s);
        w.note = Some(w.reason(s, None));
        return w;
    };
    w.checks = Some(checks);
    let Some((shape, f)) = chosen else {
        (w.p90_status, w.p50_status) = (Status::NoFit, Status::NoFit);
        w.note = Some(w.reason(Status::NoFit, None));
        return w;
    };
    w.shape = Some(shape);
    w.fit = as_logistic(&f);
    w.band = envelope::band(&f, lo, hi);
    w.ranges_90 = ranges_at(&f, &g, 0.9, lo, hi);
    w.ranges_50 = ranges_at(&f, &g, 0.5, lo, hi);
    let Some(main) = main_range(&w.ranges_90).copied() else {
        (w.p90_status, w.p50_status) = (Status::NotReached, Status::NotReached);
        if let Some(m) = main_range(&w.ranges_50).copied() {
            // Success reaches 50 % but never 90 %.
            let t = trend_of(&m, &f, lo, hi);
            w.trend = Some(t);
            set_level(&mut w, 50, &m, t, lo, hi);
        }
        w.note = Some(format!(
            "90 % success: {}",
            w.reason(Status::NotReached, None)
        ));
        return w;
    };
    let trend = trend_of(&main, &f, lo, hi);
    w.trend = Some(trend);
    set_level(&mut w, 90, &main, trend, lo, hi);
    match main_range(&w.ranges_50).copied() {
        Some(m) => set_level(&mut w, 50, &m, trend, lo, hi),
        None => w.p50_status = Status::NotReached,
    }
    let notes: Vec<String> = [
        ("90 %", w.p90_status, w.p90_bound),
        ("50 %", w.p50_status, w.p50_bound),
    ]
    .iter()
    .filter(|(_, s, _)| *s != Status::Established)
    .map(|(level, s, b)| format!("{level} success: {}", w.reason(*s, *b)))
    .collect();
    w.note = (!notes.is_empty()).then(|| notes.join("; "));
    w
}

/// Sets the limits at `level` (90 or 50) from the range `r` on the side
/// `trend` names: its upper end where success falls (and where it peaks),
/// its lower end where it rises (and where it peaks). A range across every
/// sampled wind gives a bound beyond the sampled winds.
fn set_level(w: &mut WindLimit, level: u8, r: &Range, trend: Trend, lo: f64, hi: f64) {
    let edge = |op, mps| End {
        mps: None,
        ci95: None,
        status: Status::BeyondSampled,
        bound: Some(Bound { op, mps }),
        estimate_mps: f64::NAN,
    };
    let upper = r.to.unwrap_or_else(|| edge(Side::Above, hi));
    let lower = r.from.unwrap_or_else(|| edge(Side::Below, lo));
    let (main, other) = match trend {
        Trend::Rises => (lower, None),
        Trend::Falls => (upper, None),
        Trend::Peaks => (upper, Some(lower)),
    };
    let upper_side = !matches!(trend, Trend::Rises);
    if level == 90 {
        (w.p90_status, w.p90_bound) = (main.status, main.bound);
        if upper_side {
            (w.p90, w.p90_ci95) = (main.mps, main.ci95);
        } else {
            (w.min_p90, w.min_p90_ci95) = (main.mps, main.ci95);
        }
        if let Some(o) = other {
            (w.min_p90, w.min_p90_ci95) = (o.mps, o.ci95);
        }
    } else {
        // The 50 % range keeps the 90 % trend's side; where it peaks, both.
        let main = if upper_side { upper } else { lower };
        (w.p50_status, w.p50_bound) = (main.status, main.bound);
        if upper_side {
            (w.p50, w.p50_ci95) = (main.mps, main.ci95);
        } else {
            (w.min_p50, w.min_p50_ci95) = (main.mps, main.ci95);
        }
        if trend == Trend::Peaks {
            (w.min_p50, w.min_p50_ci95) = (lower.mps, lower.ci95);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use rand::{Rng, SeedableRng};
    use rand_chacha::ChaCha8Rng;

    fn synthetic(n: usize, truth: Logistic, seed: u64) -> (Vec<f64>, Vec<bool>) {
        let mut g = ChaCha8Rng::seed_from_u64(seed);
        let u: Vec<f64> = (0..n).map(|_| 12.0 * g.random::<f64>()).collect();
        let ok = u.iter().map(|&x| g.random::<f64>() < truth.p(x)).collect();
        (u, ok)
    }

    #[test]
    fn recovers_a_known_threshold() {
        // 50 % at 8.5 m/s, 90 % at 8.5 - ln 9 / 2 = 7.40 m/s.
        let truth = Logistic { b0: 17.0, b1: -2.0 };
        let (u, ok) = synthetic(4000, truth, 5);
        let w = wind_limit(&u, &ok, 9);
        let (p90, p50) = (w.p90.unwrap(), w.p50.unwrap());
        assert!((p50 - 8.5).abs() < 0.1, "{w:?}");
        assert!((p90 - truth.speed_at(0.9)).abs() < 0.15, "{w:?}");
        let ci = w.p50_ci95.unwrap();
        assert!(ci[0] < 8.5 && 8.5 < ci[1] && ci[1] - ci[0] < 0.4, "{ci:?}");
        let ci = w.p90_ci95.unwrap();
        assert!(
            ci[0] < truth.speed_at(0.9) && truth.speed_at(0.9) < ci[1],
            "{ci:?}"
        );
    }

    #[test]
    fn separated_outcomes_give_the_gap() {
        let u: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let ok: Vec<bool> = u.iter().map(|&x| x < 6.0).collect();
        let w = wind_limit(&u, &ok, 1);
        assert!((w.p50.unwrap() - 5.975).abs() < 0.1, "{w:?}");
        assert!(w.p90.unwrap() <= w.p50.unwrap());
        assert_eq!(w.trend, Some(Trend::Falls));
    }

    #[test]
    fn no_limit_from_too_few_events() {
        let u = [3.0, 4.0, 5.0];
        let w = wind_limit(&u, &[true; 3], 1);
        assert_eq!(w.p90_status, Status::TooFewFailures);
        assert!(w.p90.is_none() && w.note.unwrap().contains("every trajectory succeeded"));
        let w = wind_limit(&u, &[false; 3], 1);
        assert_eq!(w.p90_status, Status::TooFewSuccesses);
        assert!(
            w.headline().contains("no trajectory succeeded"),
            "{}",
            w.headline()
        );
        // 3 failures in 200, all in strong wind: a fit would place a limit,
        // but three events cannot carry it.
        let u: Vec<f64> = (0..200).map(|i| i as f64 * 0.05).collect();
        let ok: Vec<bool> = (0..200).map(|i| i < 197).collect();
        let w = wind_limit(&u, &ok, 1);
        assert_eq!(
            (w.p90_status, w.p90, w.fit),
            (Status::TooFewFailures, None, None)
        );
        assert!(
            w.headline().contains("3 failures of 200, fewer than the 5"),
            "{}",
            w.headline()
        );
        assert_eq!(w.cell(), "not established (3 failures)");
    }

    #[test]
    fn a_limit_beyond_the_sampled_winds_is_a_bound() {
        // 90 % success at 14 m/s, winds sampled up to 12 m/s.
        let truth = Logistic {
            b0: 9.0_f64.ln() + 0.5 * 14.0,
            b1: -0.5,
        };
        let (u, ok) = synthetic(4000, truth, 4);
        let w = wind_limit(&u, &ok, 2);
        let hi = w.sampled_mps.unwrap()[1];
        assert!(w.failures >= MIN_EVENTS, "{w:?}");
        assert_eq!(
            (w.p90, w.p90_status),
            (None, Status::BeyondSampled),
            "{w:?}"
        );
        let b = w.p90_bound.unwrap();
        assert!(b.op == Side::Above && b.mps <= hi, "{w:?}");
        assert!(w.cell().starts_with("> "), "{}", w.cell());
        assert!(
            w.headline().contains("up to more than "),
            "{}",
            w.headline()
        );
        let json = serde_json::to_value(&w).unwrap();
        assert_eq!(json["p90_status"], "beyond_sampled");
        assert_eq!(json["p90_bound"]["op"], ">");
    }

    #[test]
    fn rising_success_gives_the_minimum_wind() {
        // A sail that needs wind: 50 % at 4 m/s, 90 % at 4 + ln 9 / 2.
        let truth = Logistic { b0: -8.0, b1: 2.0 };
        let (u, ok) = synthetic(4000, truth, 6);
        let w = wind_limit(&u, &ok, 3);
        assert_eq!(w.trend, Some(Trend::Rises));
        assert!(w.p90.is_none() && w.p50.is_none(), "{w:?}");
        let v = w.min_p90.unwrap();
        assert!((v - truth.speed_at(0.9)).abs() < 0.15, "{w:?}");
        let ci = w.min_p90_ci95.unwrap();
        assert!(
            ci[0] < truth.speed_at(0.9) && truth.speed_at(0.9) < ci[1],
            "{ci:?}"
        );
        assert!(w.cell().starts_with("from "), "{}", w.cell());
        assert!(w.headline().contains("rises with wind"), "{}", w.headline());
    }

    #[test]
    fn a_flat_success_has_no_trend() {
        let (u, ok) = synthetic(500, Logistic { b0: 0.0, b1: 0.0 }, 2);
        let w = wind_limit(&u, &ok, 3);
        assert!(
            w.p90.is_none() && w.min_p90.is_none() && w.note.is_some(),
            "{w:?}"
        );
        assert_ne!(w.p90_status, Status::Established);
    }

    #[test]
    fn a_rise_then_fall_claims_no_monotone_limit_and_finds_its_range() {
        // Success peaks at 97 % at 5 m/s and is at least 90 % from 4.22 to
        // 5.78 m/s: 0.95 exp(-(U - 5)^2 / 8) + 0.02.
        let truth = |u: f64| 0.95 * (-(u - 5.0f64).powi(2) / 8.0).exp() + 0.02;
        let mut g = ChaCha8Rng::seed_from_u64(11);
        let u: Vec<f64> = (0..4000).map(|_| 12.0 * g.random::<f64>()).collect();
        let ok: Vec<bool> = u.iter().map(|&x| g.random::<f64>() < truth(x)).collect();
        let w = wind_limit(&u, &ok, 3);
        let c = w.checks.clone().unwrap();
        assert!(
            !c.monotone.unwrap().passes() && c.peaks == Some(true),
            "{c:?}"
        );
        assert_eq!(w.shape, Some(Shape::Spline), "{c:?}");
        assert_eq!(w.trend, Some(Trend::Peaks), "{w:?}");
        assert_eq!(w.ranges_90.len(), 1, "{:?}", w.ranges_90);
        let r = w.ranges_90[0];
        let (from, to) = (r.from.unwrap(), r.to.unwrap());
        for (end, truth) in [(from, 4.22), (to, 5.78)] {
            let [a, b] = end.ci95.unwrap();
            assert!(a < truth && truth < b, "{end:?} against {truth}");
            assert!((end.mps.unwrap() - truth).abs() < 0.5, "{end:?}");
        }
        assert_eq!((w.min_p90, w.p90), (from.mps, to.mps));
        // No single limit is claimed: the headline gives the range and
        // says the envelope is not monotone; the 50 % range is wider.
        let h = w.headline();
        assert!(
            h.contains("not monotone") && h.contains("see the bins"),
            "{h}"
        );
        assert!(w.needs_bins() && w.bins.len() >= 20, "{:?}", w.bins);
        let r50 = w.ranges_50[0];
        assert!(
            r50.from_mps < r.from_mps && r50.to_mps > r.to_mps,
            "{r50:?}"
        );
        assert!(w.cell().contains("not monotone"), "{}", w.cell());
    }

    #[test]
    fn an_envelope_below_the_level_everywhere_says_so() {
        // At most 80 %, rising then falling.
        let truth = |u: f64| 0.8 * (-(u - 5.0f64).powi(2) / 6.0).exp();
        let mut g = ChaCha8Rng::seed_from_u64(12);
        let u: Vec<f64> = (0..2000).map(|_| 10.0 * g.random::<f64>()).collect();
        let ok: Vec<bool> = u.iter().map(|&x| g.random::<f64>() < truth(x)).collect();
        let w = wind_limit(&u, &ok, 3);
        assert_eq!(w.p90_status, Status::NotReached, "{w:?}");
        assert!(w.p90.is_none() && w.min_p90.is_none() && w.ranges_90.is_empty());
        assert!(
            w.headline().contains("stays below the level"),
            "{}",
            w.headline()
        );
        assert!(w.cell().starts_with("never 90 %"), "{}", w.cell());
        // The 50 % range is found on both sides of the peak.
        assert_eq!(w.trend, Some(Trend::Peaks), "{w:?}");
        assert!(w.min_p50.is_some() && w.p50.is_some(), "{w:?}");
    }

    /// The 95 % interval of the 90 % limit holds its level: over 200
    /// replications of 400 trajectories from a known logistic, it contains
    /// the true limit in at least 92 % of the runs that establish one, and
    /// lies wholly above it (the aerostat said to hold 90 % success in more
    /// wind than it does) in at most 4 %.
    #[test]
    fn the_limits_interval_covers_the_true_limit() {
        let truth = Logistic { b0: 17.0, b1: -2.0 };
        let t90 = truth.speed_at(0.9);
        let (mut est, mut cov, mut above) = (0, 0, 0);
        for r in 0..200u64 {
            let (u, ok) = synthetic(400, truth, 1000 + r);
            let w = wind_limit(&u, &ok, r);
            if let (Some(_), Some([a, b])) = (w.p90, w.p90_ci95) {
                est += 1;
                cov += (a <= t90 && t90 <= b) as usize;
                above += (a > t90) as usize;
            }
        }
        assert!(est >= 180, "{est}");
        assert!(cov as f64 >= 0.92 * est as f64, "covered {cov} of {est}");
        assert!(above as f64 <= 0.04 * est as f64, "above {above} of {est}");
    }
}
