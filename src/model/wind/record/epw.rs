//! EnergyPlus weather files (EPW; `../shared/reference/MODEL.md` section
//! 11): eight header lines (LOCATION first), then hourly rows of year,
//! month, day, hour (1-24, the hour ending), minute, data source, fourteen
//! thermal and radiation fields, wind direction (field 21, deg from) and
//! wind speed (field 22, m/s), both at 10 m, 999 marking a missing value.
//!
//! A row's time is the end of its hour on the local standard clock the file
//! uses. A typical-year file takes each month from a different year; its
//! rows are placed in one nominal year (2001, not a leap year). A file whose
//! years run on continuously (an actual multi-year record) keeps them.

use super::{check_values, local_seconds, Row};
use crate::error::{Error, Result};

/// Header lines before the first data row.
pub const HEADER_LINES: usize = 8;
/// Value that marks a missing direction or speed.
pub const MISSING: f64 = 999.0;
/// Fields (1-based) of the wind direction and speed.
pub const DIRECTION_FIELD: usize = 21;
pub const SPEED_FIELD: usize = 22;
/// The year typical-year rows are placed in.
pub const NOMINAL_YEAR: i32 = 2001;

struct Parsed {
    line: u64,
    year: i32,
    month: u32,
    day: u32,
    hour: u32,
    minute: u32,
    speed: Option<f64>,
    from: Option<f64>,
}

fn time_of(p: &Parsed, year: i32) -> Option<chrono::NaiveDateTime> {
    let date = chrono::NaiveDate::from_ymd_opt(year, p.month, p.day)?;
    let midnight = date.and_hms_opt(0, 0, 0)?;
    // Minute 0 or 60 is the usual hourly row (the end of hour `hour`); a
    // sub-hourly file gives minutes within the hour.
    let minutes = if p.minute == 0 || p.minute == 60 {
        p.hour as i64 * 60
    } else {
        (p.hour as i64 - 1) * 60 + p.minute as i64
    };
    Some(midnight + chrono::Duration::minutes(minutes))
}

/// Parses an EPW file into rows (local standard time).
pub fn parse(text: &str, file: &str) -> Result<Vec<Row>> {
    let err = |m: String| Error::record(file, m);
    let lines: Vec<&str> = text.lines().collect();
    if !lines
        .first()
        .is_some_and(|l| l.trim_start_matches('\u{feff}').starts_with("LOCATION"))
    {
        return Err(err(
            "line 1: an EPW file starts with its LOCATION header line".into(),
        ));
    }
    if lines.len() <= HEADER_LINES {
        return Err(err(format!(
            "has {} lines: an EPW file has {HEADER_LINES} header lines, then hourly rows",
            lines.len()
        )));
    }
    let mut parsed = Vec::new();
    for (i, l) in lines.iter().enumerate().skip(HEADER_LINES) {
        let line = i as u64 + 1;
        if l.trim().is_empty() {
            continue;
        }
        let f: Vec<&str> = l.split(',').map(str::trim).collect();
        if f.len() < SPEED_FIELD {
            return Err(err(format!(
                "line {line}: has {} fields; an EPW data row has at least {SPEED_FIELD} (wind speed is field {SPEED_FIELD})",
                f.len()
            )));
        }
        let int = |c: usize, name: &str, lo: i64, hi: i64| -> Result<i64> {
            let v = f[c - 1];
            match v.parse::<i64>() {
                Ok(x) if (lo..=hi).contains(&x) => Ok(x),
                Ok(x) => Err(err(format!(
                    "line {line}, field {c} ({name}): {x} is outside [{lo}, {hi}]"
                ))),
                Err(_) => Err(err(format!(
                    "line {line}, field {c} ({name}): \"{}\" is not a whole number",
                    crate::input::shown(v)
                ))),
            }
        };
        let year = int(1, "year", 1800, 2200)? as i32;
        let month = int(2, "month", 1, 12)? as u32;
        let day = int(3, "day", 1, 31)? as u32;
        let hour = int(4, "hour", 1, 24)? as u32;
        let minute = int(5, "minute", 0, 60)? as u32;
        let value = |c: usize, name: &str| -> Result<Option<f64>> {
            let v = f[c - 1];
            match v.parse::<f64>() {
                Ok(x) if x == MISSING => Ok(None),
                Ok(x) => Ok(Some(x)),
                Err(_) => Err(err(format!(
                    "line {line}, field {c} ({name}): \"{}\" is not a number",
                    crate::input::shown(v)
                ))),
            }
        };
        let from = value(DIRECTION_FIELD, "wind direction")?;
        let speed = value(SPEED_FIELD, "wind speed")?;
        check_values(
            file,
            line,
            speed,
            from,
            &format!("{SPEED_FIELD} (wind speed)"),
            &format!("{DIRECTION_FIELD} (wind direction)"),
        )?;
        let p = Parsed {
            line,
            year,
            month,
            day,
            hour,
            minute,
            speed,
            from,
        };
        if time_of(&p, year).is_none() {
            return Err(err(format!(
                "line {line}: {year}-{month:02}-{day:02} is not a date"
            )));
        }
        parsed.push(p);
    }
    // Actual years when they run on without jumps, else one nominal year.
    let actual: Vec<_> = parsed.iter().map(|p| time_of(p, p.year)).collect();
    let continuous = actual.windows(2).all(|w| match (w[0], w[1]) {
        (Some(a), Some(b)) => b > a && (b - a) <= chrono::Duration::days(31),
        _ => false,
    });
    let mut rows = Vec::with_capacity(parsed.len());
    for (p, a) in parsed.iter().zip(actual) {
        let t = if continuous {
            a
        } else {
            time_of(p, NOMINAL_YEAR)
        }
        .ok_or_else(|| {
            err(format!(
                "line {}: {:02}-{:02} does not exist in the nominal year {NOMINAL_YEAR} of a typical-year file",
                p.line, p.month, p.day
            ))
        })?;
        let s = local_seconds(t);
        rows.push(Row {
            line: p.line,
            time_s: s,
            local_s: Some(s),
            speed_mps: p.speed,
            from_deg: p.from,
        });
    }
    Ok(rows)
}
