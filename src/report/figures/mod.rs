//! SVG figures of a run (plotters' SVG backend: text as SVG text, no fonts
//! or system libraries needed), drawn from the run's files alone.
//!
//! [`FIGURES`] is the one list of the page's figures: each one's file, its
//! caption, the section of the page it stands in, when a run has it and the
//! function that draws it. `report::render` draws and writes every figure
//! the run has from it, and the page shows them from it; the traces of the
//! representative trajectories follow, one per role the run has. The
//! figures themselves are in a few files by family, and `toolkit` holds
//! what they (and the study page) draw with.

pub mod distributions;
pub mod envelope;
pub mod record;
pub mod sensitivity;
pub mod table;
pub mod toolkit;
pub mod tracks;

pub use table::table;
pub use toolkit::*;
pub use tracks::trace;

use crate::report::data::RunData;

/// Where a figure stands on the run's page.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Section {
    /// The page's list of figures.
    Figures,
    /// The tether's section (tethered and towed runs).
    Tether,
    /// The measured climate's section.
    Record,
}

/// One figure of the report.
pub struct Figure {
    /// File name in the run's folder.
    pub file: &'static str,
    pub caption: &'static str,
    pub section: Section,
    /// Whether a run has this figure.
    pub shown: fn(&RunData) -> bool,
    pub draw: fn(&RunData) -> Plot<String>,
}

fn always(_: &RunData) -> bool {
    true
}

fn tethered(d: &RunData) -> bool {
    d.summary.stats.metrics_tether.is_some()
}

fn measured(d: &RunData) -> bool {
    d.summary.record.is_some()
}

fn calendar(d: &RunData) -> bool {
    d.summary.record.as_ref().is_some_and(|r| r.calendar)
}

/// The figures of the report, in page order within each section.
pub const FIGURES: &[Figure] = &[
    Figure {
        file: "tracks.svg",
        caption: "Flown tracks of the first 20 trajectories and of up to 5 failures of each kind more, over the planned path and its corridor (equal aspect); failed tracks in orange (timed out) and red (blown off, numerical), clipped where they leave the view. Failures are over-drawn on purpose, to show where they go: the key gives how many of each outcome are drawn of how many were flown.",
        section: Section::Figures,
        shown: always,
        draw: |d| tracks::tracks(d, false),
    },
    Figure {
        file: "tracks_overview.svg",
        caption: "The same tracks, framed to show where the failed ones went.",
        section: Section::Figures,
        shown: always,
        draw: |d| tracks::tracks(d, true),
    },
    Figure {
        file: "envelope.svg",
        caption: "Operating envelope: mission success against the trajectory's mean wind speed (bins with 95 % Wilson intervals; the fit the data support, a logistic where success is monotone in wind and the logistic fits, a penalised spline otherwise, with its pointwise 95 % band; the limits of 90 % and 50 % success with their intervals, the winds where the band holds the level) and against the wind direction relative to the first leg of the path.",
        section: Section::Figures,
        shown: always,
        draw: envelope::envelope,
    },
    Figure {
        file: "outcomes.svg",
        caption: "Failure breakdown: outcome of every trajectory by mean wind speed, and how far along the path the failed ones got.",
        section: Section::Figures,
        shown: always,
        draw: envelope::outcomes,
    },
    Figure {
        file: "sensitivity.svg",
        caption: "What drives failure and energy: each sampled input's effect on success (change in log-odds per standard deviation, logistic regression on all inputs at once) and on the energy of completed missions (partial rank correlation), ranked, with 95 % intervals; grey where the interval includes no effect.",
        section: Section::Figures,
        shown: |d| d.summary.stats.sensitivity.is_some(),
        draw: sensitivity::sensitivity,
    },
    Figure {
        file: "energy_wind.svg",
        caption: "Electrical energy of completed missions against mean wind speed: median per bin with the P10-P90 band.",
        section: Section::Figures,
        shown: always,
        draw: distributions::energy_wind,
    },
    Figure {
        file: "energy.svg",
        caption: "Electrical energy of completed missions: distribution on a log axis and exceedance probability (CCDF), log-log.",
        section: Section::Figures,
        shown: always,
        draw: distributions::energy,
    },
    Figure {
        file: "cross_track.svg",
        caption: "Path-based tracking error of completed missions: RMS and maximum cross-track error, exceedance probability (CCDF), log-log.",
        section: Section::Figures,
        shown: always,
        draw: distributions::cross_track,
    },
    Figure {
        file: "tradeoff.svg",
        caption: "Electrical energy against RMS cross-track error of completed missions, as binned density on log axes: the trade-off the energy weight q sets.",
        section: Section::Figures,
        shown: always,
        draw: distributions::tradeoff,
    },
    Figure {
        file: "corridor.svg",
        caption: "The share of the path covered inside the corridor by the missions that reached its end (completed: at least mission.min_corridor_coverage, the dashed line; off track: less), and progress along the path (every trajectory).",
        section: Section::Figures,
        shown: always,
        draw: distributions::corridor,
    },
    Figure {
        file: "wind_rose.svg",
        caption: "Wind rose of the per-trajectory mean wind (direction it blows from, speed bins), every trajectory.",
        section: Section::Figures,
        shown: always,
        draw: envelope::wind_rose,
    },
    Figure {
        file: "wind_speed.svg",
        caption: "Per-trajectory mean wind speed against the climate's distribution, every trajectory.",
        section: Section::Figures,
        shown: always,
        draw: envelope::wind_speed,
    },
    Figure {
        file: "convergence.svg",
        caption: "Running means of energy and RMS cross-track error of completed missions with their 95 % intervals: whether the number of trajectories was enough.",
        section: Section::Figures,
        shown: always,
        draw: distributions::convergence,
    },
    Figure {
        file: "tension.svg",
        caption: "Exceedance of the largest and the 1 %-of-the-time tether tension at the aerostat, and of the largest tension at the anchor, over every trajectory: the loads the line, the winch and the anchor must carry.",
        section: Section::Tether,
        shown: tethered,
        draw: distributions::tension,
    },
    Figure {
        file: "ground.svg",
        caption: "The line on the ground over every tethered trajectory: the share whose longest length lying on the ground exceeded a length (the anchor's end of a sagging line touches down where the catenary would pass below the ground), and the share whose lowest and median elevation of the line at the anchor was at or below an angle (0 deg while the line lies on the ground).",
        section: Section::Tether,
        shown: tethered,
        draw: distributions::ground,
    },
    Figure {
        file: "lift_margin.svg",
        caption: "Each trajectory's smallest lift margin over its flight, the free lift less the line's downward pull (its vertical tension T h / L and the downward part of its drag), as the share of trajectories at or below a margin: below 0 N the line pulls the aerostat down and the trajectory ends pulled_down.",
        section: Section::Tether,
        shown: tethered,
        draw: distributions::lift_margin,
    },
    Figure {
        file: "record_wind.svg",
        caption: "The record's wind rose and speed distribution over the allowed start times (at the flight altitude) beside those of the sampled starts: the resampling is faithful when they agree within sampling noise.",
        section: Section::Record,
        shown: measured,
        draw: |d| match &d.summary.record {
            Some(r) => record::record_wind(d, r),
            None => Err("the run has no measured record".into()),
        },
    },
    Figure {
        file: "success_calendar.svg",
        caption: "Mission success probability by the start's month and hour of day (local clock of the record), with 95 % Wilson intervals; bars: trajectories started.",
        section: Section::Record,
        shown: calendar,
        draw: record::success_calendar,
    },
];

/// The figures of `section` that the run `d` has.
pub fn shown_in(d: &RunData, section: Section) -> impl Iterator<Item = &'static Figure> + '_ {
    FIGURES
        .iter()
        .filter(move |f| f.section == section && has(d, f))
}

/// Whether the run in `d` has figure `f`: the figure's own test, and for a
/// replay only the track figures (the others are distributions or fits,
/// which chosen trajectories do not make).
pub fn has(d: &RunData, f: &Figure) -> bool {
    (f.shown)(d) && (d.summary.replayed_ids.is_none() || f.file.starts_with("tracks"))
}
