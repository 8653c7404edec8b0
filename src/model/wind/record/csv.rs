//! Plain CSV records (`docs/climates.md`): a header naming `time_s` (seconds
//! from the record start) or `time` (ISO 8601, with or without an offset),
//! `speed_mps` and `from_deg` (meteorological); other columns are ignored,
//! lines starting with `#` are comments, and an empty field is a missing
//! value.

use super::{check_values, local_seconds, Row};
use crate::error::{Error, Result};

/// A parsed ISO 8601 time: seconds on an absolute scale and on the local
/// clock, and whether the text carried an offset.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct IsoTime {
    pub absolute_s: f64,
    pub local_s: f64,
    pub has_offset: bool,
}

/// Parses `2025-06-01T10:00`, `2025-06-01 10:00:30`, `2025-06-01T10:00:00Z`,
/// `2025-06-01T10:00+02:00` and the like. Without an offset the local clock
/// is the only scale.
pub fn parse_iso(text: &str) -> Option<IsoTime> {
    let t = text.trim();
    let with_z = t
        .strip_suffix('Z')
        .or_else(|| t.strip_suffix('z'))
        .map(|s| format!("{s}+00:00"));
    let t_off = with_z.as_deref().unwrap_or(t);
    const OFFSET: [&str; 4] = [
        "%Y-%m-%dT%H:%M:%S%.f%:z",
        "%Y-%m-%dT%H:%M%:z",
        "%Y-%m-%dT%H:%M:%S%.f%z",
        "%Y-%m-%dT%H:%M%z",
    ];
    for f in OFFSET {
        for text in [t_off.to_string(), t_off.replacen(' ', "T", 1)] {
            if let Ok(d) = chrono::DateTime::parse_from_str(&text, f) {
                let local = d.naive_local();
                return Some(IsoTime {
                    absolute_s: d.timestamp() as f64 + d.timestamp_subsec_nanos() as f64 * 1e-9,
                    local_s: local_seconds(local),
                    has_offset: true,
                });
            }
        }
    }
    const NAIVE: [&str; 2] = ["%Y-%m-%dT%H:%M:%S%.f", "%Y-%m-%dT%H:%M"];
    for f in NAIVE {
        if let Ok(d) = chrono::NaiveDateTime::parse_from_str(&t.replacen(' ', "T", 1), f) {
            let s = local_seconds(d);
            return Some(IsoTime {
                absolute_s: s,
                local_s: s,
                has_offset: false,
            });
        }
    }
    None
}

/// Parses a CSV record; returns its rows and whether local times are known.
pub fn parse(text: &str, file: &str, record_start: Option<&str>) -> Result<(Vec<Row>, bool)> {
    let err = |m: String| Error::record(file, m);
    let mut reader = ::csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(::csv::Trim::All)
        .flexible(true)
        .from_reader(text.as_bytes());
    let header = reader
        .headers()
        .map_err(|e| err(format!("cannot read the header: {e}")))?
        .clone();
    // A column named twice would be read from one of them in silence.
    for (i, h) in header.iter().enumerate() {
        if let Some(j) = header.iter().take(i).position(|g| !h.is_empty() && g == h) {
            return Err(err(format!(
                "line 1, column {}: the header names `{}` again (first in column {}); give each column once",
                i + 1,
                crate::input::shown(h),
                j + 1
            )));
        }
    }
    let col = |name: &str| header.iter().position(|h| h == name);
    let (time_col, iso) = match (col("time_s"), col("time")) {
        (Some(c), None) => (c, false),
        (None, Some(c)) => (c, true),
        (Some(_), Some(_)) => {
            return Err(err(
                "the header has both `time_s` and `time`; give one".into(),
            ))
        }
        (None, None) => {
            return Err(err(format!(
                "line 1: the header (its {} fields) names no `time_s` or `time` column; a record's header names the columns time_s or time, speed_mps, from_deg",
                header.len()
            )))
        }
    };
    let need = |name: &str| {
        col(name).ok_or_else(|| {
            err(format!(
                "line 1: the header names no `{name}` column; a record's header names the columns time_s or time, speed_mps, from_deg"
            ))
        })
    };
    let speed_col = need("speed_mps")?;
    let from_col = need("from_deg")?;
    let start = match record_start {
        Some(s) if !iso => Some(parse_iso(s).ok_or_else(|| {
            err(format!(
                "record_start = \"{}\" is not an ISO 8601 time such as 2025-06-01T00:00",
                crate::input::shown(s)
            ))
        })?),
        _ => None,
    };
    let names = [
        (time_col, if iso { "time" } else { "time_s" }),
        (speed_col, "speed_mps"),
        (from_col, "from_deg"),
    ];
    let label = |c: usize| {
        let name = names.iter().find(|n| n.0 == c).map_or("", |n| n.1);
        format!("{} ({name})", c + 1)
    };
    let mut rows = Vec::new();
    let mut first_offset: Option<bool> = None;
    for rec in reader.records() {
        let rec = rec.map_err(|e| err(format!("{e}")))?;
        let line = rec.position().map_or(0, |p| p.line());
        if rec.len() > header.len() {
            return Err(err(format!(
                "line {line}: has {} fields where the header names {} columns (a decimal comma, or a comma inside a value, splits a field in two); give one field per column",
                rec.len(),
                header.len()
            )));
        }
        let field = |c: usize| -> Result<&str> {
            rec.get(c).ok_or_else(|| {
                err(format!(
                    "line {line}: has {} fields, the header names column {}",
                    rec.len(),
                    label(c)
                ))
            })
        };
        let number = |c: usize| -> Result<Option<f64>> {
            let v = field(c)?;
            if v.is_empty() {
                return Ok(None);
            }
            v.parse::<f64>().map(Some).map_err(|_| {
                err(format!(
                    "line {line}, column {}: \"{}\" is not a number",
                    label(c),
                    crate::input::shown(v)
                ))
            })
        };
        let t = field(time_col)?;
        let (time_s, local_s) = if iso {
            let p = parse_iso(t).ok_or_else(|| {
                err(format!(
                    "line {line}, column {}: \"{}\" is not an ISO 8601 time such as 2025-06-01T10:00 or 2025-06-01T10:00+02:00",
                    label(time_col),
                    crate::input::shown(t)
                ))
            })?;
            match first_offset {
                None => first_offset = Some(p.has_offset),
                Some(had) if had != p.has_offset => {
                    return Err(err(format!(
                        "line {line}, column {}: \"{}\" {}, unlike the first time of the record; give every time with a UTC offset or every time without",
                        label(time_col),
                        crate::input::shown(t),
                        if p.has_offset { "has a UTC offset" } else { "has no UTC offset" }
                    )))
                }
                _ => {}
            }
            (p.absolute_s, Some(p.local_s))
        } else {
            let v = number(time_col)?.ok_or_else(|| {
                err(format!(
                    "line {line}, column {}: the time is empty",
                    label(time_col)
                ))
            })?;
            if !v.is_finite() {
                return Err(err(format!(
                    "line {line}, column {}: time {v} s is not finite",
                    label(time_col)
                )));
            }
            (v, start.map(|s| s.local_s + v))
        };
        let speed = number(speed_col)?;
        let from = number(from_col)?;
        check_values(file, line, speed, from, &label(speed_col), &label(from_col))?;
        rows.push(Row {
            line,
            time_s,
            local_s,
            speed_mps: speed,
            from_deg: from,
        });
    }
    Ok((rows, iso || start.is_some()))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn iso_times_with_and_without_offsets() {
        let a = parse_iso("2025-06-01T10:00").unwrap();
        let b = parse_iso("2025-06-01 10:00:00").unwrap();
        assert_eq!(a, b);
        assert!(!a.has_offset);
        let c = parse_iso("2025-06-01T10:00:00+02:00").unwrap();
        assert!(c.has_offset);
        assert_eq!(c.local_s, a.local_s);
        assert_eq!(c.absolute_s, a.absolute_s - 7200.0);
        let z = parse_iso("2025-06-01T08:00Z").unwrap();
        assert_eq!(z.absolute_s, c.absolute_s);
        assert_eq!(
            parse_iso("2025-06-01T10:00:30.5").unwrap().local_s,
            a.local_s + 30.5
        );
        assert!(parse_iso("2025-13-01T10:00").is_none());
        assert!(parse_iso("yesterday").is_none());
    }
}
