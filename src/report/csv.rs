//! `trajectories.csv` and the trace files.

use crate::model::flight::{FlightResult, TraceRow};

pub use crate::model::result::TRAJECTORY_COLUMNS;

/// Local wall-clock seconds as ISO 8601 (`2025-06-01T10:00:00`), empty when none.
pub fn local_iso(local_s: Option<f64>) -> String {
    match local_s {
        Some(t) if t.is_finite() => crate::model::wind::record::local_time(t)
            .format("%Y-%m-%dT%H:%M:%S")
            .to_string(),
        _ => String::new(),
    }
}

/// A number for a CSV cell: empty when it is not finite (undefined).
pub fn num(x: f64) -> String {
    if x.is_finite() {
        x.to_string()
    } else {
        String::new()
    }
}

/// Columns of `traces/trace-<id>.csv`.
pub const TRACE_COLUMNS: [&str; 17] = [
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
    "tension_n",
    "line_length_m",
    "altitude_m",
    "elevation_deg",
    "free_lift_n",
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
                r.outcome.name().to_string(),
                r.limit.map_or("", |l| l.name()).to_string(),
                num(r.energy_j),
                num(r.work_j),
                num(r.cost),
                num(r.energy_per_km_j),
                num(r.rms_cross_track_m),
                num(r.max_cross_track_m),
                num(r.time_in_corridor_frac),
                num(r.corridor_coverage_frac),
                num(r.progress_frac),
                num(r.distance_flown_m),
                num(r.flight_time_s),
                num(r.mean_wind_speed_mps),
                num(r.mean_wind_from_deg),
                num(r.table_fallback_frac),
                num(r.saturated_frac),
                num(r.mass_scale),
                num(r.drag_scale),
                local_iso(r.start.and_then(|s| s.local_s)),
                num(r.start.map_or(f64::NAN, |s| s.start_s)),
                num(r.start.map_or(f64::NAN, |s| s.speed_mps)),
                num(r.start.map_or(f64::NAN, |s| s.from_deg)),
                num(r.tether.map_or(f64::NAN, |t| t.max_tension_n)),
                num(r.tether.map_or(f64::NAN, |t| t.p99_tension_n)),
                num(r.tether.map_or(f64::NAN, |t| t.max_anchor_tension_n)),
                num(r.tether.map_or(f64::NAN, |t| t.max_grounded_m)),
                num(r.tether.map_or(f64::NAN, |t| t.slack_frac)),
                num(r.tether.map_or(f64::NAN, |t| t.winch_energy_j)),
                num(r.tether.map_or(f64::NAN, |t| t.min_lift_margin_n)),
                num(r.vertical.map_or(f64::NAN, |v| v.rms_altitude_error_m)),
                num(r.vertical.map_or(f64::NAN, |v| v.max_altitude_error_m)),
                num(r.vertical.map_or(f64::NAN, |v| v.min_altitude_m)),
                num(r.vertical.map_or(f64::NAN, |v| v.min_elevation_deg)),
                num(r.vertical.map_or(f64::NAN, |v| v.median_elevation_deg)),
                num(r.vertical.map_or(f64::NAN, |v| v.max_elevation_deg)),
                num(r.vertical.map_or(f64::NAN, |v| v.min_free_lift_n)),
                num(r.vertical.map_or(f64::NAN, |v| v.max_free_lift_n)),
                num(r.vertical.map_or(f64::NAN, |v| v.buoyancy_energy_j)),
            ],
        );
    }
    out
}

/// Writes `traces/trace-<id>.csv` of `rows` into `w`, a row at a time, so
/// that a long trace never stands in memory twice (rows and text).
pub fn write_trace(w: &mut dyn std::io::Write, rows: &[TraceRow]) -> std::io::Result<()> {
    writeln!(w, "{}", TRACE_COLUMNS.join(","))?;
    for r in rows {
        write!(w, "{:.3}", r.t_s)?;
        for x in [
            r.x_m,
            r.y_m,
            r.heading_deg,
            r.vx_mps,
            r.vy_mps,
            r.wind_x_mps,
            r.wind_y_mps,
            r.sail_deg,
            r.f1_n,
            r.f2_n,
            r.cross_track_m,
            r.tension_n.unwrap_or(f64::NAN),
            r.line_length_m.unwrap_or(f64::NAN),
            r.altitude_m.unwrap_or(f64::NAN),
            r.elevation_deg.unwrap_or(f64::NAN),
            r.free_lift_n.unwrap_or(f64::NAN),
        ] {
            if x.is_finite() {
                write!(w, ",{x}")?;
            } else {
                w.write_all(b",")?;
            }
        }
        w.write_all(b"\n")?;
    }
    Ok(())
}

/// Bytes a trace row takes in `traces/trace-<id>.csv` at most in practice:
/// the time, 11 numbers of up to 20 characters each (the shortest form
/// that reads back as the same f64, for values of the size a trace holds),
/// and 5 more where the flight has a tether or a vertical balance (empty
/// cells otherwise), with their commas and the newline. A free flight's
/// rows measured 216 B on average (a day at every step, 14 traces).
pub fn trace_row_csv_bytes(line_columns: bool) -> f64 {
    let numbers = if line_columns { 16.0 } else { 11.0 };
    10.0 + numbers * 21.0 + 6.0
}
