//! A measured record as a climate: which start times a trajectory may draw
//! (inside the record, inside the months and hours asked for, with the
//! whole mission before the record's end or an excluded gap), how the
//! record's mean wind is carried from its measurement height to the flight
//! altitude, and the record's wind at any time (linear in the wind vector
//! between samples).
//!
//! Start times are drawn uniformly over the allowed set from the
//! trajectory's own Philox counter, so they do not depend on backend,
//! threads or shards. A mission that would run past the record's end (or
//! into an excluded gap) is never drawn: its start is drawn elsewhere, so no
//! trajectory flies across a seam that the record does not contain.

use super::philox::{self, stream};
use super::record::{local_time, Record};
use chrono::{Datelike, Timelike};

/// How the mean wind changes with height.
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Shear {
    /// Logarithmic profile U(z) ~ ln(z / z0) with roughness length z0, m.
    Log { roughness_m: f64 },
    /// Power law U(z) ~ z^alpha.
    Power { exponent: f64 },
}

/// Roughness length of the default log profile, m (open farmland,
/// MODEL.md section 11).
pub const DEFAULT_ROUGHNESS_M: f64 = 0.03;

/// Valid roughness lengths, m, and power-law exponents.
pub const ROUGHNESS_RANGE_M: (f64, f64) = (1e-5, 5.0);
pub const SHEAR_EXPONENT_RANGE: (f64, f64) = (0.0, 1.0);
/// Highest height a profile carries the wind from or to, m.
pub const MAX_HEIGHT_M: f64 = 2000.0;

impl Shear {
    /// Lowest height the profile is used at, m: twice the roughness length
    /// (the log law is meaningless near z0), and at least 0.5 m.
    pub fn min_height_m(&self) -> f64 {
        match self {
            Shear::Log { roughness_m } => (2.0 * roughness_m).max(0.5),
            Shear::Power { .. } => 0.5,
        }
    }

    /// U(to_m) / U(from_m).
    pub fn factor(&self, from_m: f64, to_m: f64) -> f64 {
        match *self {
            Shear::Log { roughness_m } => (to_m / roughness_m).ln() / (from_m / roughness_m).ln(),
            Shear::Power { exponent } => (to_m / from_m).powf(exponent),
        }
    }

    pub fn describe(&self) -> String {
        match self {
            Shear::Log { roughness_m } => format!("log law, roughness length {roughness_m} m"),
            Shear::Power { exponent } => format!("power law, exponent {exponent}"),
        }
    }
}

/// Months of the year and hours of the day (local clock) a start may fall in.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Window {
    pub months: [bool; 12],
    pub hours: [bool; 24],
}

impl Default for Window {
    fn default() -> Self {
        Self {
            months: [true; 12],
            hours: [true; 24],
        }
    }
}

/// Parses a list of values and inclusive ranges, `"4-9"`, `"1,2,12"`,
/// `"11-2"` (wrapping), each within `lo..=hi`.
fn parse_list(text: &str, lo: u32, hi: u32, what: &str) -> Result<Vec<u32>, String> {
    let bad = |part: &str| {
        format!(
            "`{part}` is not a {what} or a range of them: give {what}s {lo}-{hi} as a list of values and ranges, e.g. \"{}\"",
            if what == "month" { "4-9" } else { "6-18" }
        )
    };
    let mut out = Vec::new();
    for part in text.split(',').map(str::trim) {
        if part.is_empty() {
            return Err(bad(part));
        }
        let (a, b) = match part.split_once('-') {
            Some((a, b)) => (a.trim(), b.trim()),
            None => (part, part),
        };
        let (a, b) = match (a.parse::<u32>(), b.parse::<u32>()) {
            (Ok(a), Ok(b)) if (lo..=hi).contains(&a) && (lo..=hi).contains(&b) => (a, b),
            _ => return Err(bad(part)),
        };
        let mut x = a;
        loop {
            out.push(x);
            if x == b {
                break;
            }
            x = if x == hi { lo } else { x + 1 };
        }
    }
    Ok(out)
}

impl Window {
    /// Months `"4-9"` (1-12, inclusive ranges, `"11-2"` wraps over the new
    /// year) and hours `"6-18"` (start hours 0-23 of the local clock: 6-18
    /// is 06:00 to 19:00; `"20-4"` wraps over midnight).
    pub fn parse(months: Option<&str>, hours: Option<&str>) -> Result<Self, (String, String)> {
        let mut w = Self::default();
        if let Some(m) = months {
            w.months = [false; 12];
            for x in parse_list(m, 1, 12, "month").map_err(|e| ("months".to_string(), e))? {
                w.months[x as usize - 1] = true;
            }
        }
        if let Some(h) = hours {
            w.hours = [false; 24];
            for x in parse_list(h, 0, 23, "hour").map_err(|e| ("hours".to_string(), e))? {
                w.hours[x as usize] = true;
            }
        }
        Ok(w)
    }

    pub fn is_all(&self) -> bool {
        self.months.iter().all(|&m| m) && self.hours.iter().all(|&h| h)
    }

    /// Whether local wall-clock seconds `local_s` fall in the window.
    pub fn contains(&self, local_s: f64) -> bool {
        let t = local_time(local_s);
        self.months[t.month0() as usize] && self.hours[t.hour() as usize]
    }

    /// `"months 4-9, hours 6-17"`, or `"all year, all day"`.
    pub fn describe(&self) -> String {
        fn ranges(on: &[bool], first: usize) -> String {
            let mut out = Vec::new();
            let mut i = 0;
            while i < on.len() {
                if on[i] {
                    let a = i;
                    while i + 1 < on.len() && on[i + 1] {
                        i += 1;
                    }
                    out.push(if a == i {
                        format!("{}", a + first)
                    } else {
                        format!("{}-{}", a + first, i + first)
                    });
                }
                i += 1;
            }
            out.join(",")
        }
        let m = if self.months.iter().all(|&x| x) {
            "all year".to_string()
        } else {
            format!("months {}", ranges(&self.months, 1))
        };
        let h = if self.hours.iter().all(|&x| x) {
            "all day".to_string()
        } else {
            format!("hours {} (local clock)", ranges(&self.hours, 0))
        };
        format!("{m}, {h}")
    }
}

/// Where a trajectory starts in the record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordStart {
    /// Start time, s from the record's first sample.
    pub start_s: f64,
    /// The last sample at or before the start, and the start's offset
    /// from it, s.
    pub index: u32,
    pub offset_s: f64,
}

/// A measured climate, ready to draw from.
#[derive(Clone, Debug, PartialEq)]
pub struct Measured {
    pub record: Record,
    /// Measurement height of the record and flight altitude, m.
    pub height_m: f64,
    pub altitude_m: f64,
    pub shear: Shear,
    /// U(altitude) / U(height).
    pub factor: f64,
    pub window: Window,
    /// Mission duration every start leaves room for, s.
    pub mission_s: f64,
    /// Allowed start intervals [a, b), s from the record start, and the
    /// total length before each (one more entry than intervals).
    pub starts: Vec<[f64; 2]>,
    pub cum: Vec<f64>,
}

impl Measured {
    /// The climate of `record`; an error when no start time is allowed.
    pub fn new(
        record: Record,
        height_m: f64,
        altitude_m: f64,
        shear: Shear,
        window: Window,
        mission_s: f64,
    ) -> Result<Self, String> {
        let starts = allowed_starts(&record, &window, mission_s);
        let mut cum = vec![0.0];
        for s in &starts {
            cum.push(cum.last().unwrap() + (s[1] - s[0]));
        }
        if *cum.last().unwrap() <= 0.0 {
            return Err(format!(
                "no start time in {} leaves a whole mission of {mission_s} s inside the record ({:.1} days{}) within {}",
                record.file,
                record.length_s() / 86_400.0,
                if record.gaps.iter().any(|g| !g.bridged) {
                    ", split by excluded gaps"
                } else {
                    ""
                },
                window.describe()
            ));
        }
        Ok(Self {
            factor: shear.factor(height_m, altitude_m),
            record,
            height_m,
            altitude_m,
            shear,
            window,
            mission_s,
            starts,
            cum,
        })
    }

    /// Total length of the allowed start times, s.
    pub fn allowed_s(&self) -> f64 {
        *self.cum.last().unwrap()
    }

    /// Maps u in [0, 1) uniformly onto the allowed start times.
    pub fn start_at(&self, u: f64) -> RecordStart {
        let x = u * self.allowed_s();
        let k = (self.cum[1..].partition_point(|&c| c <= x)).min(self.starts.len() - 1);
        let [a, b] = self.starts[k];
        let t0 = (a + (x - self.cum[k])).clamp(a, b);
        let index = self.record.index_at(t0).min(self.record.samples.len() - 2);
        RecordStart {
            start_s: t0,
            index: index as u32,
            offset_s: t0 - self.record.samples[index].t_s,
        }
    }

    /// The start of `trajectory`: one uniform from 64 bits of counter 2 of
    /// its per-trajectory stream (counters 0 and 1 hold the parametric
    /// draws and the scale factors).
    pub fn draw_start(&self, key: [u32; 2], trajectory: u32) -> RecordStart {
        let r = philox::draw(key, trajectory, stream::TRAJECTORY, 2);
        let u = (r[0] as f64 + r[1] as f64 / 4_294_967_296.0) / 4_294_967_296.0;
        self.start_at(u)
    }

    /// The mean wind at the flight altitude at record time `t_s` (where it
    /// blows towards, x east, y north), m/s.
    pub fn wind_at(&self, t_s: f64) -> [f64; 2] {
        let v = self.record.vector_at(t_s);
        [v[0] * self.factor, v[1] * self.factor]
    }

    /// Time-mean speed over `[t0, t0 + d]` at the flight altitude (m/s) and
    /// the from-direction of the mean vector (rad), by Simpson's rule on
    /// 30 s panels.
    pub fn mean_over(&self, t0: f64, d: f64) -> (f64, f64) {
        let n = (2.0 * (d / 60.0).ceil()).max(2.0) as usize;
        let h = d / n as f64;
        let (mut s, mut vx, mut vy) = (0.0, 0.0, 0.0);
        for i in 0..=n {
            let w = if i == 0 || i == n {
                1.0
            } else if i % 2 == 1 {
                4.0
            } else {
                2.0
            };
            let v = self.wind_at(t0 + i as f64 * h);
            s += w * v[0].hypot(v[1]);
            vx += w * v[0];
            vy += w * v[1];
        }
        let norm = 3.0 * n as f64;
        (s / norm, (-vx).atan2(-vy).rem_euclid(std::f64::consts::TAU))
    }

    /// Mean speed of the record's samples inside the allowed start times, at
    /// the flight altitude, m/s.
    pub fn mean_speed_mps(&self) -> f64 {
        let (mut sum, mut n) = (0.0, 0usize);
        for s in &self.record.samples {
            let k = self.starts.partition_point(|iv| iv[1] <= s.t_s);
            if k < self.starts.len() && self.starts[k][0] <= s.t_s {
                sum += s.speed_mps;
                n += 1;
            }
        }
        if n == 0 {
            let s = &self.record.samples;
            sum = s.iter().map(|x| x.speed_mps).sum();
            n = s.len();
        }
        self.factor * sum / n as f64
    }

    /// The mean wind at the flight altitude at evenly spaced points of the
    /// allowed start times (a quarter of the record step apart, at most
    /// 200,000 points): the distribution uniform starts draw from.
    pub fn reference_winds(&self) -> Vec<[f64; 2]> {
        let total = self.allowed_s();
        let n = ((total / (0.25 * self.record.step_s)).ceil() as usize).clamp(1, 200_000);
        (0..n)
            .map(|i| self.wind_at(self.start_at((i as f64 + 0.5) / n as f64).start_s))
            .collect()
    }

    /// The local calendar time of record time `t_s`.
    pub fn local_time(&self, t_s: f64) -> chrono::NaiveDateTime {
        local_time(self.record.local_at(t_s))
    }
}

/// The start times whose missions lie inside one span of the record and
/// start inside the window.
fn allowed_starts(record: &Record, window: &Window, mission_s: f64) -> Vec<[f64; 2]> {
    let s = &record.samples;
    let mut out: Vec<[f64; 2]> = Vec::new();
    let mut push = |a: f64, b: f64| {
        if b <= a {
            return;
        }
        match out.last_mut() {
            Some(last) if last[1] == a => last[1] = b,
            _ => out.push([a, b]),
        }
    };
    for (a, b) in record.spans() {
        let (lo, hi) = (s[a].t_s, s[b].t_s - mission_s);
        if hi <= lo {
            continue;
        }
        if window.is_all() || !record.calendar {
            push(lo, hi);
            continue;
        }
        for i in a..b {
            let (t_a, t_b) = (s[i].t_s.max(lo), s[i + 1].t_s.min(hi));
            let mut u = t_a;
            while u < t_b {
                // Split at the local clock's hour boundaries: inside a piece
                // month and hour are fixed.
                let local = s[i].local_s + (u - s[i].t_s);
                let next_hour = ((local / 3600.0).floor() + 1.0) * 3600.0;
                let v = (s[i].t_s + (next_hour - s[i].local_s)).min(t_b).max(u);
                let v = if v <= u { t_b } else { v };
                if window.contains(s[i].local_s + (0.5 * (u + v) - s[i].t_s)) {
                    push(u, v);
                }
                u = v;
            }
        }
    }
    out
}
