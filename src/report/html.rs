//! `index.html`: the page an engineer puts in front of a review.
//!
//! Self-contained (inline CSS, figures as sibling SVG files, no scripts or
//! web fonts), so it opens from the file system without a network. Written
//! as well-formed XHTML so that tests can parse it as XML. Every number in
//! the metric table carries its exact value in `data-value`.

use super::data::RunData;
use super::FIGURES;
use crate::stats::Metric;

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Four significant digits, plain notation where readable.
pub fn number(x: f64) -> String {
    if !x.is_finite() {
        return "n/a".into();
    }
    let a = x.abs();
    if a != 0.0 && !(1e-3..1e6).contains(&a) {
        format!("{x:.3e}")
    } else {
        let digits = if a == 0.0 {
            0
        } else {
            (3 - a.log10().floor() as i32).clamp(0, 6) as usize
        };
        format!("{x:.digits$}")
    }
}

fn cell(id: &str, x: f64) -> String {
    format!("<td id=\"{id}\" data-value=\"{x:e}\">{}</td>", number(x))
}

/// Rows of the metric table: (summary key, label with unit).
pub const METRIC_LABELS: [(&str, &str); 11] = [
    ("energy_j", "electrical energy (J)"),
    ("work_j", "work, paper's F.v term (J)"),
    ("cost", "objective J (m^2 s)"),
    ("rms_cross_track_m", "RMS cross-track error (m)"),
    ("max_cross_track_m", "max cross-track error (m)"),
    ("time_in_corridor_frac", "time in corridor (fraction)"),
    ("progress_frac", "progress (fraction)"),
    ("completed", "completed (fraction)"),
    ("mean_wind_speed_mps", "mean wind speed (m/s)"),
    (
        "mean_wind_from_deg",
        "mean wind from (deg, linear statistics)",
    ),
    ("table_fallback_frac", "table fallback (fraction of steps)"),
];

fn metric_row(key: &str, label: &str, m: &Metric) -> String {
    let id = |f: &str| format!("m-{key}-{f}");
    format!(
        "<tr><th scope=\"row\">{}</th>{}<td id=\"{}\" data-lo=\"{:e}\" data-hi=\"{:e}\">{} .. {}</td>{}{}{}{}{}</tr>\n",
        escape(label),
        cell(&id("mean"), m.mean),
        id("ci95"),
        m.ci95[0],
        m.ci95[1],
        number(m.ci95[0]),
        number(m.ci95[1]),
        cell(&id("p50"), m.p50),
        cell(&id("p95"), m.p95),
        cell(&id("p99"), m.p99),
        cell(&id("min"), m.min),
        cell(&id("max"), m.max),
    )
}

/// The page for a loaded run.
pub fn page(d: &RunData) -> String {
    let s = &d.summary;
    let incomplete = s.trajectories as usize - s.completed - s.diverged;
    let mut h = String::new();
    h += "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n";
    h += &format!("<title>skysail: {}</title>\n", escape(&s.scenario));
    h += "<style>\nbody{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\n\
          table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\n\
          th[scope=row]{text-align:left}thead th{background:#eef}thead th:first-child{text-align:left}\n\
          figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555;font-size:0.95em}\n\
          pre{background:#f6f6f6;padding:1em;overflow-x:auto;font-size:0.85em}.counts td{text-align:left}\n</style>\n</head>\n<body>\n";
    h += &format!(
        "<h1>{}</h1>\n<p id=\"description\">{}</p>\n",
        escape(&s.scenario),
        escape(&s.description)
    );
    h += "<h2>Outcome</h2>\n<table class=\"counts\">\n";
    for (id, label, n) in [
        (
            "count-trajectories",
            "trajectories",
            s.trajectories as usize,
        ),
        ("count-completed", "completed the path", s.completed),
        (
            "count-incomplete",
            "incomplete at the end of the mission",
            incomplete,
        ),
        (
            "count-diverged",
            "diverged (excluded from the statistics)",
            s.diverged,
        ),
    ] {
        h += &format!("<tr><th scope=\"row\">{label}</th><td id=\"{id}\">{n}</td></tr>\n");
    }
    h += "</table>\n<h2>Metrics</h2>\n<table>\n<thead><tr><th>metric</th><th>mean</th><th>95 % interval of the mean</th><th>P50</th><th>P95</th><th>P99</th><th>min</th><th>max</th></tr></thead>\n<tbody>\n";
    for ((key, m), (_, label)) in s.metrics.named().iter().zip(METRIC_LABELS.iter()) {
        h += &metric_row(key, label, m);
    }
    h += "</tbody>\n</table>\n<h2>Figures</h2>\n";
    for (file, caption) in FIGURES {
        if *file == "trace.svg" && d.trace.is_none() {
            continue;
        }
        h += &format!(
            "<figure><img src=\"{file}\" alt=\"{}\"/><figcaption>{}</figcaption></figure>\n",
            escape(caption),
            escape(caption)
        );
    }
    h += "<h2>Provenance</h2>\n<table class=\"counts\">\n";
    let rows: Vec<(&str, String)> = vec![
        ("skysail version", s.skysail_version.clone()),
        (
            "git commit",
            s.git_commit.clone().unwrap_or_else(|| "unknown".into()),
        ),
        ("backend", s.backend.clone()),
        ("adapter", s.adapter.clone()),
        ("precision", s.precision.clone()),
        ("seed", s.seed.to_string()),
        ("trajectories", s.trajectories.to_string()),
        (
            "steps per trajectory",
            format!("{} of {} s", s.steps_per_trajectory, s.step_s),
        ),
        ("wall time", format!("{:.2} s", s.wall_s)),
        (
            "throughput",
            format!("{:.3e} trajectory-steps/s", s.throughput_traj_steps_per_s),
        ),
        ("air density", format!("{:.4} kg/m^3", s.air_density_kg_m3)),
        (
            "aerodynamic table",
            format!(
                "{} ({:.1} % of cells filled)",
                s.table_source,
                100.0 * s.table_filled_cell_frac
            ),
        ),
        ("control", format!("{}, q = {} m^2/W", s.control_mode, s.q)),
        ("command line", s.command_line.clone()),
    ];
    for (k, v) in rows {
        h += &format!(
            "<tr><th scope=\"row\">{k}</th><td>{}</td></tr>\n",
            escape(&v)
        );
    }
    h += "</table>\n<h2>Scenario as run</h2>\n";
    h += &format!("<pre id=\"scenario\">{}</pre>\n", escape(&d.scenario_toml));
    h += "</body>\n</html>\n";
    h
}
