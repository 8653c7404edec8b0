//! A finished run as the report reads it back from its directory.
//!
//! `skysail run` and `skysail report` both render from these files, so
//! re-rendering a saved run reproduces the same figures and page.

use super::csv::TRAJECTORY_COLUMNS;
use super::summary::Summary;
use crate::error::{Error, Result};
use crate::model::flight::{FlightResult, TraceRow};
use std::path::{Path, PathBuf};

/// Outcome of a sampled track.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Status {
    Completed,
    Incomplete,
    Diverged,
}

impl Status {
    pub fn of(r: &FlightResult) -> Self {
        if r.diverged {
            Self::Diverged
        } else if r.completed {
            Self::Completed
        } else {
            Self::Incomplete
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::Incomplete => "incomplete",
            Self::Diverged => "diverged",
        }
    }
}

/// A flown track, decimated.
#[derive(Clone, Debug, PartialEq)]
pub struct Track {
    pub id: u32,
    pub status: Status,
    pub points_m: Vec<(f64, f64)>,
}

/// Everything the figures and the page show.
#[derive(Clone, Debug)]
pub struct RunData {
    pub dir: PathBuf,
    pub summary: Summary,
    pub results: Vec<FlightResult>,
    pub tracks: Vec<Track>,
    /// The first trace, if the run kept one.
    pub trace: Option<(u32, Vec<TraceRow>)>,
    /// The scenario text as run.
    pub scenario_toml: String,
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

fn malformed(path: &Path, message: impl Into<String>) -> Error {
    Error::Malformed {
        file: path.display().to_string(),
        message: message.into(),
    }
}

/// Parses a CSV file with a header into rows of named numbers.
fn numeric_csv(path: &Path, required: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = read(path)?;
    let mut reader = ::csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let headers = reader
        .headers()
        .map_err(|e| malformed(path, format!("cannot read the header: {e}")))?
        .clone();
    let mut index = Vec::with_capacity(required.len());
    for name in required {
        index.push(
            headers
                .iter()
                .position(|h| h == *name)
                .ok_or_else(|| malformed(path, format!("missing column `{name}`")))?,
        );
    }
    let mut rows = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| malformed(path, format!("malformed CSV: {e}")))?;
        let line = rec.position().map_or(0, |p| p.line());
        let mut row = Vec::with_capacity(index.len());
        for (k, &i) in index.iter().enumerate() {
            let s = rec.get(i).unwrap_or("");
            row.push(s.parse::<f64>().map_err(|_| {
                malformed(
                    path,
                    format!("line {line}: {} = `{s}` is not a number", required[k]),
                )
            })?);
        }
        rows.push(row);
    }
    Ok(rows)
}

/// Reads `trajectories.csv`.
pub fn read_results(path: &Path) -> Result<Vec<FlightResult>> {
    let rows = numeric_csv(path, &TRAJECTORY_COLUMNS)?;
    Ok(rows
        .into_iter()
        .map(|v| FlightResult {
            id: v[0] as u32,
            energy_j: v[1],
            work_j: v[2],
            cost: v[3],
            rms_cross_track_m: v[4],
            max_cross_track_m: v[5],
            time_in_corridor_frac: v[6],
            progress_frac: v[7],
            completed: v[8] != 0.0,
            diverged: v[9] != 0.0,
            mean_wind_speed_mps: v[10],
            mean_wind_from_deg: v[11],
            table_fallback_frac: v[12],
            flight_time_s: v[13],
            mass_scale: v[14],
            drag_scale: v[15],
        })
        .collect())
}

/// Reads a trace file.
pub fn read_trace(path: &Path) -> Result<Vec<TraceRow>> {
    let rows = numeric_csv(path, &super::csv::TRACE_COLUMNS)?;
    Ok(rows
        .into_iter()
        .map(|v| TraceRow {
            t_s: v[0],
            x_m: v[1],
            y_m: v[2],
            heading_deg: v[3],
            vx_mps: v[4],
            vy_mps: v[5],
            wind_x_mps: v[6],
            wind_y_mps: v[7],
            sail_deg: v[8],
            f1_n: v[9],
            f2_n: v[10],
            cross_track_m: v[11],
        })
        .collect())
}

/// Reads `tracks.csv` (id, status, x_m, y_m).
pub fn read_tracks(path: &Path) -> Result<Vec<Track>> {
    let text = read(path)?;
    let mut reader = ::csv::ReaderBuilder::new().from_reader(text.as_bytes());
    let mut tracks: Vec<Track> = Vec::new();
    for rec in reader.records() {
        let rec = rec.map_err(|e| malformed(path, format!("malformed CSV: {e}")))?;
        let line = rec.position().map_or(0, |p| p.line());
        let bad = || malformed(path, format!("line {line}: expected id,status,x_m,y_m"));
        let id: u32 = rec.get(0).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let status = match rec.get(1) {
            Some("completed") => Status::Completed,
            Some("incomplete") => Status::Incomplete,
            Some("diverged") => Status::Diverged,
            _ => return Err(bad()),
        };
        let x: f64 = rec.get(2).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        let y: f64 = rec.get(3).and_then(|s| s.parse().ok()).ok_or_else(bad)?;
        match tracks.last_mut() {
            Some(t) if t.id == id => t.points_m.push((x, y)),
            _ => tracks.push(Track {
                id,
                status,
                points_m: vec![(x, y)],
            }),
        }
    }
    Ok(tracks)
}

impl RunData {
    /// Loads a finished run; a missing or malformed file is a clear error.
    pub fn load(dir: &Path) -> Result<Self> {
        let summary_path = dir.join("summary.json");
        let summary: Summary = serde_json::from_str(&read(&summary_path)?)
            .map_err(|e| malformed(&summary_path, format!("not a skysail summary: {e}")))?;
        let results = read_results(&dir.join("trajectories.csv"))?;
        if results.len() != summary.trajectories as usize {
            return Err(malformed(
                &dir.join("trajectories.csv"),
                format!(
                    "{} rows, but summary.json says {} trajectories",
                    results.len(),
                    summary.trajectories
                ),
            ));
        }
        let tracks = read_tracks(&dir.join("tracks.csv"))?;
        let trace_path = dir.join("traces").join("trace-0.csv");
        let trace = if trace_path.exists() {
            Some((0, read_trace(&trace_path)?))
        } else {
            None
        };
        Ok(Self {
            dir: dir.to_path_buf(),
            summary,
            results,
            tracks,
            trace,
            scenario_toml: read(&dir.join("scenario.toml"))?,
        })
    }
}
