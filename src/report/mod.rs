//! Run outputs: data files (`trajectories.csv`, `summary.json`, traces,
//! tracks, the scenario as run), then the report rendered from those files
//! (SVG figures and `index.html`). Every file is written atomically.

pub mod csv;
pub mod data;
pub mod figures;
pub mod files;
pub mod html;
pub mod summary;

use crate::engine::RunOutput;
use crate::error::{Error, Result};
use data::{RunData, Status};
pub use files::write_atomic;
use std::path::Path;
pub use summary::{Metrics, Summary};

/// Trajectories drawn in the track figure (the first ones of the run).
pub const TRACK_SAMPLE: u32 = 20;

/// Incomplete and diverged trajectories beyond the first ones added to the
/// track figure (each kind), so that failures are seen when they occur.
pub const FAILED_SAMPLE: usize = 5;

/// Ids of failed trajectories to add to the track sample.
pub fn failed_sample(results: &[crate::model::flight::FlightResult]) -> Vec<u32> {
    let pick = |s: Status| {
        results
            .iter()
            .filter(move |r| r.id >= TRACK_SAMPLE && Status::of(r) == s)
            .take(FAILED_SAMPLE)
            .map(|r| r.id)
    };
    pick(Status::Incomplete)
        .chain(pick(Status::Diverged))
        .collect()
}

/// Figures of the report, with their captions, in page order.
pub const FIGURES: &[(&str, &str)] = &[
    ("tracks.svg", "Flown tracks of the first 20 trajectories and of up to 5 incomplete and 5 diverged ones more, over the planned path and its corridor (equal aspect); incomplete and diverged tracks in orange and red, clipped where they leave the view."),
    ("tracks_overview.svg", "The same tracks, framed to show where the failed ones went."),
    ("energy.svg", "Distribution of the electrical energy of both engines (momentum theory), with the empirical CDF."),
    ("cross_track.svg", "Distribution of the RMS cross-track error, with the empirical CDF."),
    ("tradeoff.svg", "Electrical energy against RMS cross-track error, one point per trajectory: the trade-off the energy weight q sets."),
    ("corridor.svg", "Time inside the corridor and progress along the path."),
    ("wind_rose.svg", "Wind rose of the per-trajectory mean wind (direction it blows from, speed bins)."),
    ("wind_speed.svg", "Per-trajectory mean wind speed against the climate's distribution."),
    ("convergence.svg", "Running means of energy and RMS cross-track error with their 95 % intervals: whether the number of trajectories was enough."),
    ("trace.svg", "The first trajectory against time: cross-track error, sail angle, engine thrusts and wind speed."),
];

/// Writes the data files of a finished run into `dir`; `summary.json` last.
/// `traces` is how many trace files to write (the engine may have traced
/// more, for the track sample); `extra_tracks` are further traced
/// trajectories for the track figure.
pub fn write_run(
    dir: &Path,
    out: &RunOutput,
    summary: &Summary,
    traces: u32,
    extra_tracks: &[(u32, Vec<crate::model::flight::TraceRow>)],
    scenario_toml: &str,
    step_s: f64,
) -> Result<()> {
    for (id, rows) in out.traces.iter().filter(|(id, _)| *id < traces) {
        write_atomic(
            &dir.join("traces").join(format!("trace-{id}.csv")),
            csv::trace(rows).as_bytes(),
        )?;
    }
    let stride = ((1.0 / step_s).round() as usize).max(1);
    let mut tracks = String::from("id,status,x_m,y_m\n");
    let sampled = out.traces.iter().filter(|(id, _)| *id < TRACK_SAMPLE);
    for (id, rows) in sampled.chain(extra_tracks) {
        let status = Status::of(&out.results[*id as usize]).name();
        let last = rows.len().saturating_sub(1);
        for (k, r) in rows
            .iter()
            .enumerate()
            .filter(|(k, _)| k % stride == 0 || *k == last)
        {
            let _ = k;
            tracks += &format!("{id},{status},{},{}\n", r.x_m, r.y_m);
        }
    }
    write_atomic(&dir.join("tracks.csv"), tracks.as_bytes())?;
    write_atomic(&dir.join("scenario.toml"), scenario_toml.as_bytes())?;
    write_atomic(
        &dir.join("trajectories.csv"),
        csv::trajectories(&out.results).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}

fn figure(
    name: &str,
    r: std::result::Result<String, Box<dyn std::error::Error>>,
) -> Result<String> {
    r.map_err(|e| Error::Report {
        message: format!("rendering {name} failed: {e}"),
    })
}

/// Renders the figures and `index.html` of the run in `dir` from its files.
pub fn render(dir: &Path) -> Result<()> {
    let d = RunData::load(dir)?;
    let ok: Vec<&crate::model::flight::FlightResult> =
        d.results.iter().filter(|r| !r.diverged).collect();
    let m = &d.summary.metrics;
    let energy: Vec<f64> = ok.iter().map(|r| r.energy_j).collect();
    let rms: Vec<f64> = ok.iter().map(|r| r.rms_cross_track_m).collect();
    let mut svgs = vec![
        (
            "tracks.svg",
            figure("tracks.svg", figures::tracks(&d, false))?,
        ),
        (
            "tracks_overview.svg",
            figure("tracks_overview.svg", figures::tracks(&d, true))?,
        ),
        (
            "energy.svg",
            figure(
                "energy.svg",
                figures::distribution(&energy, &m.energy_j, 1e-3, "Electrical energy", "kJ"),
            )?,
        ),
        (
            "cross_track.svg",
            figure(
                "cross_track.svg",
                figures::distribution(
                    &rms,
                    &m.rms_cross_track_m,
                    1.0,
                    "RMS cross-track error",
                    "m",
                ),
            )?,
        ),
        (
            "tradeoff.svg",
            figure("tradeoff.svg", figures::tradeoff(&d))?,
        ),
        (
            "corridor.svg",
            figure("corridor.svg", figures::corridor(&d))?,
        ),
        (
            "wind_rose.svg",
            figure("wind_rose.svg", figures::wind_rose(&d))?,
        ),
        (
            "wind_speed.svg",
            figure("wind_speed.svg", figures::wind_speed(&d))?,
        ),
        (
            "convergence.svg",
            figure("convergence.svg", figures::convergence(&d))?,
        ),
    ];
    if let Some((id, rows)) = &d.trace {
        svgs.push(("trace.svg", figure("trace.svg", figures::trace(*id, rows))?));
    }
    for (name, svg) in &svgs {
        write_atomic(&dir.join(name), svg.as_bytes())?;
    }
    write_atomic(&dir.join("index.html"), html::page(&d).as_bytes())
}
