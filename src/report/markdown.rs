//! `summary.md`: the headline numbers, the gates and links to the figures,
//! for the page a CI job shows (docs/ci.md).

use crate::model::flight::FlightResult;
use crate::report::html::number;
use crate::summary::gates::describe;
use crate::summary::Summary;
use std::path::Path;

/// The heading of a section appended to a `--summary-to` file: what was
/// flown, where it was written and when, so that two runs of one scenario
/// appended to one file stay apart.
pub fn section_heading(what: &str, dir: &Path) -> String {
    let now = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs() as i64);
    let when = chrono::DateTime::from_timestamp(now, 0).map_or_else(String::new, |t| {
        t.format("%Y-%m-%d %H:%M:%S UTC").to_string()
    });
    format!("## skysail: {what}, `{}`, {when}", dir.display())
}

/// The links of a summary to those of `files` that exist in `dir` (label,
/// file name), relative to `prefix`, joined with commas.
pub fn links(dir: &Path, prefix: &str, files: &[(&str, &str)]) -> String {
    files
        .iter()
        .filter(|(_, f)| dir.join(f).is_file())
        .map(|(label, f)| format!("[{label}]({prefix}{f})"))
        .collect::<Vec<_>>()
        .join(", ")
}

/// The columns of a replay's rows on its page and in its `summary.md`:
/// (heading, cell).
pub const REPLAY_COLUMNS: [(&str, fn(&FlightResult) -> String); 11] = [
    ("trajectory", |r| r.id.to_string()),
    ("outcome", |r| r.outcome.name().to_string()),
    ("energy (kJ)", |r| number(r.energy_j / 1e3)),
    ("RMS cross-track (m)", |r| number(r.rms_cross_track_m)),
    ("max cross-track (m)", |r| number(r.max_cross_track_m)),
    ("time in corridor (%)", |r| {
        number(100.0 * r.time_in_corridor_frac)
    }),
    ("path covered (%)", |r| {
        number(100.0 * r.corridor_coverage_frac)
    }),
    ("progress (%)", |r| number(100.0 * r.progress_frac)),
    ("flight time (s)", |r| number(r.flight_time_s)),
    ("mean wind (m/s)", |r| number(r.mean_wind_speed_mps)),
    ("wind from (deg)", |r| number(r.mean_wind_from_deg)),
];

/// One trajectory's cells of `REPLAY_COLUMNS`.
pub fn replay_cells(r: &FlightResult) -> Vec<String> {
    REPLAY_COLUMNS.iter().map(|c| (c.1)(r)).collect()
}

/// The Markdown summary of a replay: the run and the chosen ids, and each
/// trajectory's row; no statistic over chosen trajectories.
fn replay_md(s: &Summary, ids: &[u32], rows: &[FlightResult], prefix: &str, dir: &Path) -> String {
    let list: Vec<String> = ids.iter().map(u32::to_string).collect();
    let mut m = format!(
        "## skysail: {}, a replay of trajectories {}\n\nA replay of {} of the run with seed {}{}, flown again on the CPU engine with their traces. They were chosen, not sampled: no success rate, statistic or interval is taken over them.\n\n",
        s.scenario,
        list.join(", "),
        crate::input::trajectories(ids.len() as u64),
        s.seed,
        s.replay_of.map_or(String::new(), |n| format!(" ({n} trajectories)")),
    );
    let head: Vec<&str> = REPLAY_COLUMNS.iter().map(|c| c.0).collect();
    m += &format!("| {} |\n|{}\n", head.join(" | "), "---|".repeat(head.len()));
    for r in rows.iter().filter(|r| ids.contains(&r.id)) {
        m += &format!("| {} |\n", replay_cells(r).join(" | "));
    }
    let report = links(
        dir,
        prefix,
        &[("index.html", "index.html"), ("tracks", "tracks.svg")],
    );
    m += &format!(
        "\n{}data: [trajectories.csv]({prefix}trajectories.csv), [summary.json]({prefix}summary.json).\n",
        if report.is_empty() { String::new() } else { format!("Report: {report}; ") }
    );
    m
}

/// `text` with its first line (its heading) replaced by `heading`.
pub fn with_heading(text: &str, heading: &str) -> String {
    match text.split_once('\n') {
        Some((_, rest)) => format!("{heading}\n{rest}"),
        None => heading.to_string(),
    }
}

/// The Markdown summary of the run in `dir`; links are relative to
/// `prefix` (the run folder as seen from where the text will be read; ""
/// inside it) and name only the files `dir` holds. A replay's rows are
/// `results`, or read from `dir` where they are not given.
pub fn summary_md(
    s: &Summary,
    prefix: &str,
    dir: &Path,
    results: Option<&[FlightResult]>,
) -> String {
    if let Some(ids) = &s.replayed_ids {
        let read;
        let results = match results {
            Some(r) => r,
            None => {
                read = crate::report::data::RunData::load(dir)
                    .map(|d| d.results)
                    .unwrap_or_default();
                &read
            }
        };
        return replay_md(s, ids, results, prefix, dir);
    }
    let st = &s.stats;
    let o = &st.outcomes;
    let mut m = format!("## skysail: {}\n\n", s.scenario);
    if !s.description.is_empty() {
        m += &format!("{}\n\n", s.description);
    }
    m += &format!(
        "- **Mission success** (survey-grade: {}) {} of {} trajectories ({} %, 95 % Wilson interval {} .. {} %): {}\n",
        crate::summary::success_rule(s),
        o.completed,
        s.trajectories,
        number(100.0 * st.success.p),
        number(100.0 * st.success.ci95[0]),
        number(100.0 * st.success.ci95[1]),
        o.listing()
    );
    let w = &st.wind_limit_mps;
    m += &format!("- **Wind limit**: {}\n", w.headline());
    if !w.fit_words().is_empty() {
        m += &format!("  - Fit: {}\n", w.fit_words());
    }
    if w.needs_bins() {
        m += "  - Success by mean wind (95 % Wilson intervals):\n\n    | mean wind (m/s) | trajectories | completed | success (%) | 95 % interval (%) |\n    |---|---|---|---|---|\n";
        for cells in super::html::bin_cells(w) {
            m += &format!("    | {} |\n", cells.join(" | "));
        }
        m += "\n";
    }
    if let Some(u) = &s.until {
        m += &format!("- **Trajectory count**: {}\n", u.sentence());
    }
    let metrics = &st.metrics;
    for (key, label, scale, unit) in [
        ("energy_j", "Electrical energy", 1e-3, "kJ"),
        ("rms_cross_track_m", "RMS cross-track error", 1.0, "m"),
        ("max_cross_track_m", "Max cross-track error", 1.0, "m"),
    ] {
        let x = metrics.get(key);
        if x.n == 0 {
            m += &format!("- **{label}**: no completed mission\n");
            continue;
        }
        m += &format!(
            "- **{label}**, median of {} completed missions: {} {unit} (95 % interval {} .. {} {unit}; P90 {} {unit})\n",
            x.n,
            number(x.p50 * scale),
            number(x.p50_ci95[0] * scale),
            number(x.p50_ci95[1] * scale),
            number(x.p90 * scale),
        );
    }
    if let Some(sens) = &st.sensitivity {
        let [success, energy] = sens.headlines();
        m += &format!("- **What drives failure**: {success}\n- **What drives energy**: {energy}\n");
    }
    if !s.gates.is_empty() {
        let failed = s.failed_gates().count();
        m += &format!(
            "\n### Requirements: {}\n\n",
            if failed == 0 {
                format!("all {} passed", s.gates.len())
            } else {
                format!("{failed} of {} FAILED", s.gates.len())
            }
        );
        for v in &s.gates {
            m += &format!("- {}\n", describe(v));
        }
    }
    let report = links(dir, prefix, &[("index.html", "index.html")]);
    let figures = links(
        dir,
        prefix,
        &[
            ("tracks", "tracks.svg"),
            ("operating envelope", "envelope.svg"),
            ("energy", "energy.svg"),
            ("tracking error", "cross_track.svg"),
            ("outcomes", "outcomes.svg"),
        ],
    );
    // The data files are written before this summary; they are linked
    // whether or not they are there yet.
    let data = format!(
        "[summary.json]({prefix}summary.json), [trajectories.csv]({prefix}trajectories.csv)"
    );
    m +=
        &if report.is_empty() {
            format!(
            "\nNo report (flown with --no-report; `skysail report {}` renders it); data: {data}.\n",
            if prefix.is_empty() { "<this folder>" } else { prefix.trim_end_matches('/') }
        )
        } else if figures.is_empty() {
            format!("\nReport: {report}; data: {data}.\n")
        } else {
            format!("\nReport: {report}; figures: {figures}; data: {data}.\n")
        };
    m
}
