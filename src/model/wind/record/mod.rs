//! Measured wind records: a time series of mean speed and direction read
//! from a CSV file or an EnergyPlus weather file (EPW), checked row by row,
//! with its missing values and gaps found.
//!
//! A record's timeline is seconds from its first valid sample (`t_s`). Where
//! the file says what the local clock read (ISO times, EPW dates, or a
//! `record_start` for a `time_s` file), every sample also carries its local
//! wall-clock time, so that months and hours of day can be selected and
//! reported. Gaps up to `bridge_gap_s` are interpolated across; longer ones
//! split the record into spans that no trajectory crosses.

pub mod csv;
pub mod epw;

use crate::error::{Error, Result};

/// Largest record file read, bytes (a 10-minute record of 30 years is
/// about 100 MiB of CSV).
pub const MAX_RECORD_BYTES: u64 = 256 << 20;

/// Largest mean wind speed a record may hold, m/s: beyond the strongest
/// ten-minute means ever measured at the surface (about 70 m/s in tropical
/// cyclones); a larger value is a unit or column mistake.
pub const MAX_SPEED_MPS: f64 = 75.0;

/// How a record file is laid out.
#[derive(Clone, Copy, Debug, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Format {
    Csv,
    Epw,
}

impl Format {
    pub fn name(self) -> &'static str {
        match self {
            Format::Csv => "csv",
            Format::Epw => "epw",
        }
    }
}

/// One row as read: where it is in the file and what it says.
#[derive(Clone, Copy, Debug)]
pub struct Row {
    /// Line in the file, from 1.
    pub line: u64,
    /// Time on the file's own scale, s (any origin; only differences count).
    pub time_s: f64,
    /// Local wall-clock time, s since 1970-01-01 00:00 of the local clock,
    /// where the file says it.
    pub local_s: Option<f64>,
    /// Mean speed, m/s; `None` when the file marks it missing.
    pub speed_mps: Option<f64>,
    /// Direction the wind blows from, deg clockwise from north (0..360);
    /// `None` when missing (a calm needs none).
    pub from_deg: Option<f64>,
}

/// One valid sample of a record.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Sample {
    /// Seconds from the record's first valid sample.
    pub t_s: f64,
    /// Mean speed at the measurement height, m/s.
    pub speed_mps: f64,
    /// Direction the wind blows from, deg (0 for a calm).
    pub from_deg: f64,
    /// Local wall-clock seconds (as `Row::local_s`; `t_s` without a calendar).
    pub local_s: f64,
}

/// A stretch between two consecutive valid samples that is longer than the
/// record's step.
#[derive(Clone, Copy, Debug, PartialEq, serde::Serialize)]
pub struct Gap {
    /// Last sample before the gap and first after it, s from the record start.
    pub from_s: f64,
    pub to_s: f64,
    /// Interpolated across (no longer than `bridge_gap_s`), or excluded from
    /// sampling.
    pub bridged: bool,
}

/// A validated record.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// The file as named in the scenario (for messages and reports).
    pub file: String,
    /// SHA-256 of the file's bytes, hex.
    pub sha256: String,
    pub format: Format,
    pub samples: Vec<Sample>,
    /// Whether local times are known (months and hours can be selected).
    pub calendar: bool,
    /// The record's step: the median spacing of its rows, s.
    pub step_s: f64,
    /// Gaps longer than this were excluded, s.
    pub bridge_gap_s: f64,
    pub gaps: Vec<Gap>,
    /// Data rows in the file, and rows with a missing value (dropped).
    pub rows: usize,
    pub missing_rows: usize,
}

/// Reading options shared by both formats.
#[derive(Clone, Debug, Default)]
pub struct ReadOptions {
    /// Gaps up to this long are interpolated across, s; default three
    /// record steps (two missing samples in a row).
    pub bridge_gap_s: Option<f64>,
    /// Local time of `time_s = 0` for a CSV with `time_s`, as ISO 8601.
    pub record_start: Option<String>,
}

/// Reads a record file of either format (`format` or, when `None`, from
/// the extension: `.epw` is EPW, anything else CSV).
pub fn read(
    path: &std::path::Path,
    name: &str,
    format: Option<Format>,
    opts: &ReadOptions,
) -> Result<Record> {
    let bytes = crate::input::read_bytes(path, MAX_RECORD_BYTES)?;
    let format = format.unwrap_or_else(|| match path.extension().and_then(|e| e.to_str()) {
        Some(e) if e.eq_ignore_ascii_case("epw") => Format::Epw,
        _ => Format::Csv,
    });
    let text = String::from_utf8(bytes.clone()).map_err(|e| {
        Error::record(
            name,
            format!(
                "is not UTF-8 text (byte {} is invalid)",
                e.utf8_error().valid_up_to()
            ),
        )
    })?;
    let (rows, calendar) = match format {
        Format::Csv => csv::parse(&text, name, opts.record_start.as_deref())?,
        Format::Epw => (epw::parse(&text, name)?, true),
    };
    Record::new(
        name,
        format,
        &rows,
        calendar,
        crate::input::sha256_hex(&bytes),
        opts,
    )
}

/// Checks a speed and a direction of one row (`what` names the columns).
pub fn check_values(
    file: &str,
    line: u64,
    speed: Option<f64>,
    from: Option<f64>,
    speed_column: &str,
    from_column: &str,
) -> Result<()> {
    if let Some(v) = speed {
        if !(v.is_finite() && (0.0..=MAX_SPEED_MPS).contains(&v)) {
            return Err(Error::record(
                file,
                format!(
                    "line {line}, column {speed_column}: speed {v} m/s is outside [0, {MAX_SPEED_MPS}] m/s"
                ),
            ));
        }
    }
    if let Some(d) = from {
        if !(d.is_finite() && (0.0..=360.0).contains(&d)) {
            return Err(Error::record(
                file,
                format!(
                    "line {line}, column {from_column}: direction {d} deg is outside [0, 360] deg"
                ),
            ));
        }
    }
    Ok(())
}

impl Record {
    /// Validates rows in file order: times strictly increasing, then
    /// missing values dropped and gaps found.
    pub fn new(
        file: &str,
        format: Format,
        rows: &[Row],
        calendar: bool,
        sha256: String,
        opts: &ReadOptions,
    ) -> Result<Self> {
        if rows.len() < 2 {
            return Err(Error::record(
                file,
                format!("has {} data rows; a record needs at least two", rows.len()),
            ));
        }
        for w in rows.windows(2) {
            if w[1].time_s <= w[0].time_s {
                let what = if w[1].time_s == w[0].time_s {
                    "repeats the time of"
                } else {
                    "is earlier than"
                };
                return Err(Error::record(
                    file,
                    format!(
                        "line {}: the time {what} line {} (times must increase strictly)",
                        w[1].line, w[0].line
                    ),
                ));
            }
        }
        let mut spacing: Vec<f64> = rows.windows(2).map(|w| w[1].time_s - w[0].time_s).collect();
        spacing.sort_by(f64::total_cmp);
        let step_s = spacing[spacing.len() / 2];
        let bridge_gap_s = opts.bridge_gap_s.unwrap_or(3.0 * step_s);
        let valid: Vec<&Row> = rows
            .iter()
            // A calm needs no direction.
            .filter(|r| {
                matches!(
                    (r.speed_mps, r.from_deg),
                    (Some(0.0), _) | (Some(_), Some(_))
                )
            })
            .collect();
        if valid.len() < 2 {
            return Err(Error::record(
                file,
                format!(
                    "has {} rows with both a speed and a direction; a record needs at least two",
                    valid.len()
                ),
            ));
        }
        let t0 = valid[0].time_s;
        let samples: Vec<Sample> = valid
            .iter()
            .map(|r| {
                let t_s = r.time_s - t0;
                let speed = r.speed_mps.unwrap_or(0.0);
                Sample {
                    t_s,
                    speed_mps: speed,
                    from_deg: if speed == 0.0 {
                        0.0
                    } else {
                        r.from_deg.unwrap_or(0.0) % 360.0
                    },
                    local_s: r.local_s.unwrap_or(t_s),
                }
            })
            .collect();
        let gaps = samples
            .windows(2)
            .filter(|w| w[1].t_s - w[0].t_s > 1.5 * step_s)
            .map(|w| Gap {
                from_s: w[0].t_s,
                to_s: w[1].t_s,
                bridged: w[1].t_s - w[0].t_s <= bridge_gap_s,
            })
            .collect();
        Ok(Self {
            file: file.to_string(),
            sha256,
            format,
            samples,
            calendar,
            step_s,
            bridge_gap_s,
            gaps,
            rows: rows.len(),
            missing_rows: rows.len() - valid.len(),
        })
    }

    /// Index ranges `[a, b]` (inclusive) of the spans between excluded gaps.
    pub fn spans(&self) -> Vec<(usize, usize)> {
        let mut out = Vec::new();
        let mut a = 0;
        for i in 1..self.samples.len() {
            let d = self.samples[i].t_s - self.samples[i - 1].t_s;
            if d > self.bridge_gap_s && d > 1.5 * self.step_s {
                out.push((a, i - 1));
                a = i;
            }
        }
        out.push((a, self.samples.len() - 1));
        out
    }

    /// Index of the last sample at or before `t_s` (0 before the first).
    pub fn index_at(&self, t_s: f64) -> usize {
        self.samples
            .partition_point(|s| s.t_s <= t_s)
            .saturating_sub(1)
    }

    /// Local wall-clock seconds at `t_s`.
    pub fn local_at(&self, t_s: f64) -> f64 {
        let s = &self.samples[self.index_at(t_s)];
        s.local_s + (t_s - s.t_s)
    }

    /// The wind vector of sample `i` at the measurement height: where the
    /// wind blows towards (x east, y north), m/s.
    pub fn vector(&self, i: usize) -> [f64; 2] {
        let s = &self.samples[i];
        let (sf, cf) = s.from_deg.to_radians().sin_cos();
        [-s.speed_mps * sf, -s.speed_mps * cf]
    }

    /// The wind vector at `t_s`, linear between samples, m/s.
    pub fn vector_at(&self, t_s: f64) -> [f64; 2] {
        let i = self.index_at(t_s).min(self.samples.len() - 2);
        let (a, b) = (&self.samples[i], &self.samples[i + 1]);
        let f = ((t_s - a.t_s) / (b.t_s - a.t_s)).clamp(0.0, 1.0);
        let (va, vb) = (self.vector(i), self.vector(i + 1));
        [va[0] + (vb[0] - va[0]) * f, va[1] + (vb[1] - va[1]) * f]
    }

    /// Seconds from the first to the last sample.
    pub fn length_s(&self) -> f64 {
        self.samples.last().map_or(0.0, |s| s.t_s)
    }

    /// One line on what was read, for the log and the reports.
    pub fn describe(&self) -> String {
        let bridged = self.gaps.iter().filter(|g| g.bridged).count();
        let excluded = self.gaps.len() - bridged;
        let longest = self
            .gaps
            .iter()
            .map(|g| g.to_s - g.from_s)
            .fold(0.0f64, f64::max);
        let mut s = format!(
            "{} ({}): {} rows, {} valid samples every {} over {:.1} days",
            self.file,
            self.format.name(),
            self.rows,
            self.samples.len(),
            duration(self.step_s),
            self.length_s() / 86_400.0,
        );
        if self.missing_rows > 0 {
            s += &format!(", {} rows with a missing value", self.missing_rows);
        }
        if !self.gaps.is_empty() {
            s += &format!(
                "; {} gaps ({bridged} up to {} interpolated across, {excluded} excluded from sampling; longest {})",
                self.gaps.len(),
                duration(self.bridge_gap_s),
                duration(longest)
            );
        }
        s
    }
}

/// A duration in the unit that reads best.
pub fn duration(s: f64) -> String {
    if s >= 86_400.0 && (s / 86_400.0).fract() == 0.0 {
        format!("{} d", s / 86_400.0)
    } else if s >= 3600.0 && (s / 3600.0).fract() == 0.0 {
        format!("{} h", s / 3600.0)
    } else if s >= 60.0 && (s / 60.0).fract() == 0.0 {
        format!("{} min", s / 60.0)
    } else {
        format!("{s} s")
    }
}

/// Local wall-clock seconds since 1970-01-01 00:00 of a calendar time.
pub fn local_seconds(t: chrono::NaiveDateTime) -> f64 {
    t.and_utc().timestamp() as f64 + t.and_utc().timestamp_subsec_nanos() as f64 * 1e-9
}

/// The calendar time of local wall-clock seconds.
pub fn local_time(local_s: f64) -> chrono::NaiveDateTime {
    let whole = local_s.floor();
    let nanos = ((local_s - whole) * 1e9).round().min(999_999_999.0) as u32;
    chrono::DateTime::from_timestamp(whole as i64, nanos)
        .unwrap_or_default()
        .naive_utc()
}
