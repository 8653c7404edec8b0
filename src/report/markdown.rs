//! `summary.md`: the headline numbers, the gates and links to the figures,
//! for the page a CI job shows (docs/ci.md).

use crate::report::gates::describe;
use crate::report::html::number;
use crate::report::summary::Summary;
use crate::study::compare::StudySummary;

/// The Markdown summary of a run; links are relative to `prefix` (the run
/// folder as seen from where the text will be read; "" inside it).
pub fn summary_md(s: &Summary, prefix: &str) -> String {
    let st = &s.stats;
    let o = &st.outcomes;
    let link = |f: &str| format!("{prefix}{f}");
    let mut m = format!("## skysail: {}\n\n", s.scenario);
    if !s.description.is_empty() {
        m += &format!("{}\n\n", s.description);
    }
    m += &format!(
        "- **Mission success** {} of {} trajectories ({} %, 95 % Wilson interval {} .. {} %): completed {}, timed out {}, blown off {}, numerical {}, pulled down {}\n",
        o.completed,
        s.trajectories,
        number(100.0 * st.success.p),
        number(100.0 * st.success.ci95[0]),
        number(100.0 * st.success.ci95[1]),
        o.completed,
        o.timed_out,
        o.blown_off,
        o.numerical,
        o.pulled_down
    );
    let w = &st.wind_limit_mps;
    m += &match (w.p90, w.p90_ci95) {
        (Some(v), Some(ci)) => format!(
            "- **90 % mission success** up to {} m/s mean wind (95 % interval {} .. {} m/s)\n",
            number(v),
            number(ci[0]),
            number(ci[1])
        ),
        (Some(v), None) => format!(
            "- **90 % mission success** up to {} m/s mean wind\n",
            number(v)
        ),
        _ => format!(
            "- **90 % mission success**: no limit within the sampled winds{}\n",
            w.note
                .as_ref()
                .map(|n| format!(" ({n})"))
                .unwrap_or_default()
        ),
    };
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
    m += &format!(
        "\nReport: [index.html]({}); figures: [tracks]({}), [operating envelope]({}), [energy]({}), [tracking error]({}), [outcomes]({}); data: [summary.json]({}), [trajectories.csv]({}).\n",
        link("index.html"),
        link("tracks.svg"),
        link("envelope.svg"),
        link("energy.svg"),
        link("cross_track.svg"),
        link("outcomes.svg"),
        link("summary.json"),
        link("trajectories.csv"),
    );
    m
}

/// The Markdown summary of a study: one row per case and the verdicts of
/// its gates; links relative to `prefix` (the study folder).
pub fn study_md(s: &StudySummary, prefix: &str) -> String {
    let mut m = format!("## skysail study: {}\n\n", s.study);
    if !s.description.is_empty() {
        m += &format!("{}\n\n", s.description);
    }
    m += "| case | success (95 % interval) | 90 % wind limit | energy, median | RMS cross-track, median | requirements |\n|---|---|---|---|---|---|\n";
    for c in &s.cases {
        let failed = c.gates.iter().filter(|v| !v.pass).count();
        m += &format!(
            "| [{}]({prefix}cases/{}/index.html) | {} % ({} .. {} %) | {} | {} | {} | {} |\n",
            c.name,
            c.name,
            number(100.0 * c.success.p),
            number(100.0 * c.success.ci95[0]),
            number(100.0 * c.success.ci95[1]),
            c.wind_limit_mps
                .p90
                .map_or("none in the sampled winds".into(), |v| format!(
                    "{} m/s",
                    number(v)
                )),
            if c.energy_j.n > 0 {
                format!("{} kJ", number(c.energy_j.p50 * 1e-3))
            } else {
                "-".into()
            },
            if c.rms_cross_track_m.n > 0 {
                format!("{} m", number(c.rms_cross_track_m.p50))
            } else {
                "-".into()
            },
            match (c.gates.len(), failed) {
                (0, _) => "-".to_string(),
                (n, 0) => format!("all {n} passed"),
                (n, f) => format!("**{f} of {n} failed**"),
            }
        );
    }
    let failing: Vec<String> = s
        .cases
        .iter()
        .flat_map(|c| {
            c.gates
                .iter()
                .filter(|v| !v.pass)
                .map(move |v| format!("- {}: {}", c.name, describe(v)))
        })
        .collect();
    if !failing.is_empty() {
        m += &format!("\n### Failed requirements\n\n{}\n", failing.join("\n"));
    }
    m += &format!(
        "\nComparison: [index.html]({prefix}index.html); data: [cases.csv]({prefix}cases.csv), [study.json]({prefix}study.json).\n"
    );
    m
}
