//! `trajectories.csv` and the trace files.

use crate::model::flight::{FlightResult, TraceRow};

/// Columns of `trajectories.csv`.
pub const TRAJECTORY_COLUMNS: [&str; 16] = [
    "id",
    "energy_j",
    "work_j",
    "cost",
    "rms_cross_track_m",
    "max_cross_track_m",
    "time_in_corridor_frac",
    "progress_frac",
    "completed",
    "diverged",
    "mean_wind_speed_mps",
    "mean_wind_from_deg",
    "table_fallback_frac",
    "flight_time_s",
    "mass_scale",
    "drag_scale",
];

/// Columns of `traces/trace-<id>.csv`.
pub const TRACE_COLUMNS: [&str; 12] = [
    "t_s",
    "x_m",
    "y_m",
    "heading_deg",
    "vx_mps",
    "vy_mps",
    "wind_x_mps",
    "wind_y_mps",
    "sail_deg",
    "f1_n",
    "f2_n",
    "cross_track_m",
];

fn line(out: &mut String, values: &[String]) {
    out.push_str(&values.join(","));
    out.push('\n');
}

pub fn trajectories(results: &[FlightResult]) -> String {
    let mut out = String::with_capacity(200 * (results.len() + 1));
    out.push_str(&TRAJECTORY_COLUMNS.join(","));
    out.push('\n');
    for r in results {
        line(
            &mut out,
            &[
                r.id.to_string(),
                r.energy_j.to_string(),
                r.work_j.to_string(),
                r.cost.to_string(),
                r.rms_cross_track_m.to_string(),
                r.max_cross_track_m.to_string(),
                r.time_in_corridor_frac.to_string(),
                r.progress_frac.to_string(),
                (r.completed as u8).to_string(),
                (r.diverged as u8).to_string(),
                r.mean_wind_speed_mps.to_string(),
                r.mean_wind_from_deg.to_string(),
                r.table_fallback_frac.to_string(),
                r.flight_time_s.to_string(),
                r.mass_scale.to_string(),
                r.drag_scale.to_string(),
            ],
        );
    }
    out
}

pub fn trace(rows: &[TraceRow]) -> String {
    let mut out = String::with_capacity(120 * (rows.len() + 1));
    out.push_str(&TRACE_COLUMNS.join(","));
    out.push('\n');
    for r in rows {
        line(
            &mut out,
            &[
                format!("{:.3}", r.t_s),
                r.x_m.to_string(),
                r.y_m.to_string(),
                r.heading_deg.to_string(),
                r.vx_mps.to_string(),
                r.vy_mps.to_string(),
                r.wind_x_mps.to_string(),
                r.wind_y_mps.to_string(),
                r.sail_deg.to_string(),
                r.f1_n.to_string(),
                r.f2_n.to_string(),
                r.cross_track_m.to_string(),
            ],
        );
    }
    out
}
