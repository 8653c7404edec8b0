//! Run outputs: data files (`trajectories.csv`, `summary.json`, traces,
//! tracks, the scenario as run), then the report rendered from those files
//! (SVG figures and `index.html`). Every file is written atomically.

pub mod csv;
pub mod data;
pub mod figures;
pub mod files;
pub mod gates;
pub mod html;
pub mod markdown;
pub mod record_figures;
pub mod summary;

use crate::engine::RunOutput;
use crate::error::{Error, Result};
use crate::model::flight::{FlightResult, Outcome, TraceRow};
use data::RunData;
pub use files::{write_atomic, Staged, MARKER};
use std::path::Path;
pub use summary::{Statistics, Summary};

/// Trajectories drawn in the track figure (the first ones of the run).
pub const TRACK_SAMPLE: u32 = 20;

/// Failures of each kind beyond the first trajectories added to the track
/// figure, so that failures are seen when they occur.
pub const FAILED_SAMPLE: usize = 5;

/// Ids of failed trajectories to add to the track sample.
pub fn failed_sample(results: &[FlightResult]) -> Vec<u32> {
    let first = results.first().map_or(0, |r| r.id);
    let pick = |o: Outcome| {
        results
            .iter()
            .filter(move |r| r.id >= first + TRACK_SAMPLE && r.outcome == o)
            .take(FAILED_SAMPLE)
            .map(|r| r.id)
    };
    pick(Outcome::TimedOut)
        .chain(pick(Outcome::BlownOff))
        .chain(pick(Outcome::Numerical))
        .collect()
}

/// Figures of the report, with their captions, in page order. The trace
/// figures follow them, one per representative trajectory the run has.
pub const FIGURES: &[(&str, &str)] = &[
    ("tracks.svg", "Flown tracks of the first 20 trajectories and of up to 5 failures of each kind more, over the planned path and its corridor (equal aspect); failed tracks in orange (timed out) and red (blown off, numerical), clipped where they leave the view."),
    ("tracks_overview.svg", "The same tracks, framed to show where the failed ones went."),
    ("envelope.svg", "Operating envelope: mission success against the trajectory's mean wind speed (bins with 95 % Wilson intervals, the logistic fit, and the speeds of 90 % and 50 % success) and against the wind direction relative to the first leg of the path."),
    ("outcomes.svg", "Failure breakdown: outcome of every trajectory by mean wind speed, and how far along the path the failed ones got."),
    ("energy_wind.svg", "Electrical energy of completed missions against mean wind speed: median per bin with the P10-P90 band."),
    ("energy.svg", "Electrical energy of completed missions: distribution on a log axis and exceedance probability (CCDF), log-log."),
    ("cross_track.svg", "Path-based tracking error of completed missions: RMS and maximum cross-track error, exceedance probability (CCDF), log-log."),
    ("tradeoff.svg", "Electrical energy against RMS cross-track error of completed missions, as binned density on log axes: the trade-off the energy weight q sets."),
    ("corridor.svg", "Time inside the corridor (completed missions) and progress along the path (every trajectory)."),
    ("wind_rose.svg", "Wind rose of the per-trajectory mean wind (direction it blows from, speed bins), every trajectory."),
    ("wind_speed.svg", "Per-trajectory mean wind speed against the climate's distribution, every trajectory."),
    ("convergence.svg", "Running means of energy and RMS cross-track error of completed missions with their 95 % intervals: whether the number of trajectories was enough."),
];

/// A traced trajectory the page shows, with its role.
pub fn representative_traces(s: &Summary) -> Vec<(&'static str, &'static str, u32)> {
    let r = &s.stats.representatives;
    let mut v = Vec::new();
    if let Some(id) = r.median_energy {
        v.push((
            "trace_median.svg",
            "the completed mission of median energy",
            id,
        ));
    }
    if let Some(id) = r.worst_failure {
        v.push((
            "trace_worst.svg",
            "the worst failure (least progress along the path)",
            id,
        ));
    }
    v
}

/// Writes the data files of a finished run into `dir`; `summary.json` last.
/// `traces` lists the trajectories to write a trace file for; `tracks` the
/// traced trajectories of the track figure, decimated to one point a second.
pub fn write_run(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    traces: &[(u32, &[TraceRow])],
    tracks: &[(u32, &[TraceRow])],
    scenario_toml: &str,
) -> Result<()> {
    for (id, rows) in traces {
        write_atomic(
            &dir.join("traces").join(format!("trace-{id}.csv")),
            csv::trace(rows).as_bytes(),
        )?;
    }
    let mut text = String::from("id,outcome,x_m,y_m\n");
    for (id, rows) in tracks {
        let outcome = out
            .results
            .iter()
            .find(|r| r.id == *id)
            .map_or(Outcome::TimedOut, |r| r.outcome)
            .name();
        // One point a second (whatever resolution the trace has) and the last.
        let last = rows.len().saturating_sub(1);
        let mut second = f64::NEG_INFINITY;
        for (k, r) in rows.iter().enumerate() {
            if r.t_s.floor() > second || k == last {
                second = r.t_s.floor();
                text += &format!("{id},{outcome},{},{}\n", r.x_m, r.y_m);
            }
        }
    }
    write_atomic(&dir.join("tracks.csv"), text.as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), scenario_toml.as_bytes())?;
    write_atomic(
        &dir.join("trajectories.csv"),
        csv::trajectories(&out.results).as_bytes(),
    )?;
    write_atomic(
        &dir.join("summary.md"),
        markdown::summary_md(summary, "").as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

use figures::Plot;

fn figure(name: &str, r: Plot<String>) -> Result<String> {
    r.map_err(|e| Error::Report {
        message: format!("rendering {name} failed: {e}"),
    })
}

/// Renders the figures and `index.html` of the run in `dir` from its files.
pub fn render(dir: &Path) -> Result<()> {
    let d = RunData::load(dir)?;
    let completed = d.completed();
    let energy: Vec<f64> = completed.iter().map(|r| r.energy_j).collect();
    let rms: Vec<f64> = completed.iter().map(|r| r.rms_cross_track_m).collect();
    let max: Vec<f64> = completed.iter().map(|r| r.max_cross_track_m).collect();
    let m = &d.summary.stats.metrics;
    let mut svgs: Vec<(String, Plot<String>)> = vec![
        ("tracks.svg".into(), figures::tracks(&d, false)),
        ("tracks_overview.svg".into(), figures::tracks(&d, true)),
        ("envelope.svg".into(), figures::envelope(&d)),
        ("outcomes.svg".into(), figures::outcomes(&d)),
        ("energy_wind.svg".into(), figures::energy_wind(&d)),
        (
            "energy.svg".into(),
            figures::distribution(
                &[(&energy, m.get("energy_j"), "electrical energy")],
                1e-3,
                "Electrical energy of completed missions",
                "kJ",
            ),
        ),
        (
            "cross_track.svg".into(),
            figures::distribution(
                &[
                    (&rms, m.get("rms_cross_track_m"), "RMS cross-track error"),
                    (&max, m.get("max_cross_track_m"), "max cross-track error"),
                ],
                1.0,
                "Tracking error of completed missions",
                "m",
            ),
        ),
        ("tradeoff.svg".into(), figures::tradeoff(&d)),
        ("corridor.svg".into(), figures::corridor(&d)),
        ("wind_rose.svg".into(), figures::wind_rose(&d)),
        ("wind_speed.svg".into(), figures::wind_speed(&d)),
        ("convergence.svg".into(), figures::convergence(&d)),
    ];
    if d.summary.stats.metrics_tether.is_some() {
        svgs.push(("tension.svg".into(), figures::tension(&d)));
    }
    if let Some(r) = &d.summary.record {
        svgs.push(("record_wind.svg".into(), record_figures::record_wind(&d, r)));
        if r.calendar {
            svgs.push((
                "success_calendar.svg".into(),
                record_figures::success_calendar(&d),
            ));
        }
    }
    for (file, role, id) in representative_traces(&d.summary) {
        if let Some((_, rows)) = d.traces.iter().find(|t| t.0 == id) {
            svgs.push((file.into(), figures::trace(id, role, rows)));
        }
    }
    for (name, svg) in svgs {
        let svg = figure(&name, svg)?;
        write_atomic(&dir.join(&name), svg.as_bytes())?;
    }
    write_atomic(&dir.join("index.html"), html::page(&d).as_bytes())
}
