//! `index.html`: the page an engineer puts in front of a review.
//!
//! Self-contained (inline CSS, figures as sibling SVG files, no scripts or
//! web fonts), so it opens from the file system without a network. Written
//! as well-formed XHTML so that tests can parse it as XML. Every number in
//! the metric table carries its exact value in `data-value`.

use super::data::RunData;
use super::figures::{shown_in, Section};
use crate::model::result::Limit;
use crate::summary::sensitivity::{signed, Part, Sensitivity};
use crate::summary::{MetricSet, Summary};

/// Escapes text for HTML.
pub fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
        .replace('"', "&quot;")
}

/// Four significant digits, plain notation where readable.
/// The cells of the envelope's bins table, the page's and `summary.md`'s:
/// mean wind (m/s), trajectories, completed, success (%), 95 % Wilson
/// interval (%).
pub fn bin_cells(w: &crate::stats::logistic::WindLimit) -> Vec<[String; 5]> {
    w.bins
        .iter()
        .map(|b| {
            [
                format!("{:.1} .. {:.1}", b.from_mps, b.to_mps),
                b.trajectories.to_string(),
                b.completed.to_string(),
                number(100.0 * b.completed as f64 / b.trajectories as f64),
                format!(
                    "{} .. {}",
                    number(100.0 * b.ci95[0]),
                    number(100.0 * b.ci95[1])
                ),
            ]
        })
        .collect()
}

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

/// Label with the unit the page shows it in of every metric `summary.json`
/// summarises (`docs/outputs.md`; `shown_factor` converts).
pub fn metric_label(key: &str) -> &'static str {
    match key {
        "energy_j" => "electrical energy (kJ)",
        "work_j" => "work, paper's F.v term (kJ)",
        "cost" => "objective J (m^2 s)",
        "energy_per_km_j" => "energy per km flown (kJ/km)",
        "rms_cross_track_m" => "RMS cross-track error (m)",
        "max_cross_track_m" => "max cross-track error (m)",
        "time_in_corridor_frac" => "time in corridor (%)",
        "corridor_coverage_frac" => "path covered inside the corridor (%)",
        "flight_time_s" => "flight time (s)",
        "distance_flown_m" => "distance flown (m)",
        "progress_frac" => "progress along the path (%)",
        "mean_wind_speed_mps" => "mean wind speed (m/s)",
        "table_fallback_frac" => "table fallback (% of steps)",
        "saturated_frac" => "thrust or slew saturated (% of time)",
        "max_tension_n" => "largest tether tension (N)",
        "p99_tension_n" => "tether tension exceeded 1 % of the time (N)",
        "max_anchor_tension_n" => "largest tension at the anchor (N)",
        "max_grounded_m" => "longest line on the ground (m)",
        "slack_frac" => "tether slack (% of time)",
        "winch_energy_j" => "winch energy (kJ)",
        "min_lift_margin_n" => "smallest free-lift margin (N)",
        "rms_altitude_error_m" => "RMS altitude error (m)",
        "max_altitude_error_m" => "largest altitude error (m)",
        "min_altitude_m" => "lowest altitude (m)",
        "min_elevation_deg" => "lowest line elevation at the anchor (deg)",
        "median_elevation_deg" => "median line elevation at the anchor (deg)",
        "max_elevation_deg" => "highest line elevation at the anchor (deg)",
        "min_free_lift_n" => "smallest free lift (N)",
        "max_free_lift_n" => "largest free lift (N)",
        "buoyancy_energy_j" => "buoyancy-control energy (kJ)",
        _ => "",
    }
}

/// The factor from a metric's value in `summary.json` to the unit of its
/// label on the page: energies in kJ, fractions in %.
fn shown_factor(key: &str) -> f64 {
    if key.ends_with("_frac") {
        100.0
    } else if key.ends_with("_j") {
        1e-3
    } else {
        1.0
    }
}

/// Decimals that give the first non-zero finite value of `values` (the
/// row's typical one: its median, then its mean) four significant digits,
/// at most 6, so that a row of a table reads in one format.
fn row_decimals(values: &[f64]) -> usize {
    match values.iter().find(|x| x.is_finite() && **x != 0.0) {
        Some(x) => (3 - x.abs().log10().floor() as i32).clamp(0, 6) as usize,
        None => 0,
    }
}

/// A table cell showing `x` times `factor` at `d` decimals, with the exact
/// value in its unit of `summary.json` in `data-value`.
fn shown_cell(id: &str, x: f64, factor: f64, d: usize) -> String {
    format!(
        "<td id=\"{id}\" data-value=\"{x:e}\">{}</td>",
        fixed(x * factor, d)
    )
}

fn shown_interval(id: &str, ci: [f64; 2], factor: f64, d: usize) -> String {
    format!(
        "<td id=\"{id}\" data-lo=\"{:e}\" data-hi=\"{:e}\">{} .. {}</td>",
        ci[0],
        ci[1],
        fixed(ci[0] * factor, d),
        fixed(ci[1] * factor, d)
    )
}

fn fixed(x: f64, d: usize) -> String {
    if x.is_finite() {
        format!("{x:.d$}")
    } else {
        "n/a".into()
    }
}

fn metric_table(prefix: &str, set: &MetricSet) -> String {
    let mut h = String::from("<table>\n<thead><tr><th>metric</th><th>n</th><th>mean</th><th>95 % interval of the mean</th><th>median</th><th>95 % interval of the median</th><th>P90</th><th>P95</th><th>P99</th><th>min</th><th>max</th></tr></thead>\n<tbody>\n");
    for nm in &set.metrics {
        let (key, m) = (nm.name.as_str(), &nm.stats);
        let id = |f: &str| format!("{prefix}-{key}-{f}");
        let k = shown_factor(key);
        let d = row_decimals(&[m.p50, m.mean, m.max].map(|x| x * k));
        let c = |f: &str, x: f64| shown_cell(&id(f), x, k, d);
        h += &format!(
            "<tr><th scope=\"row\">{}</th><td>{}</td>{}{}{}{}{}{}{}{}{}</tr>\n",
            escape(metric_label(key)),
            m.n,
            c("mean", m.mean),
            shown_interval(&id("mean_ci95"), m.mean_ci95, k, d),
            c("p50", m.p50),
            shown_interval(&id("p50_ci95"), m.p50_ci95, k, d),
            c("p90", m.p90),
            c("p95", m.p95),
            c("p99", m.p99),
            c("min", m.min),
            c("max", m.max),
        );
    }
    h + "</tbody>\n</table>\n"
}

/// The command that replays trajectories `ids` of the run on its own.
pub fn replay_command(s: &Summary, ids: &[u32]) -> String {
    let list: Vec<String> = ids.iter().map(|i| i.to_string()).collect();
    format!(
        "skysail run scenario.toml --only {} --backend cpu --precision {} --out replay",
        list.join(","),
        s.precision
    )
}

fn figure(file: &str, caption: &str) -> String {
    format!(
        "<figure><img src=\"{file}\" alt=\"{}\"/><figcaption>{}</figcaption></figure>\n",
        escape(caption),
        escape(caption)
    )
}

/// What drives failure and energy: a sentence per outcome and one table
/// of every input.
fn sensitivity_section(s: &Sensitivity) -> String {
    let mut h = format!(
        "<h2>What drives failure and energy</h2>\n<p>Over {}, all sampled inputs taken together: each one's effect on success (logistic regression on the standardised inputs: the change in log-odds of success per standard deviation of the input, the others held; 95 % Wald intervals) and on the electrical energy of completed missions (partial rank correlation coefficient, PRCC, from -1 to 1; 95 % Fisher z intervals). Rank 1 is the largest effect in size; an effect whose interval includes 0 is not told from none (docs/outputs.md).</p>\n",
        escape(&s.sample())
    );
    for (id, line) in ["sensitivity-success", "sensitivity-energy"]
        .iter()
        .zip(s.headlines())
    {
        h += &format!("<p id=\"{id}\">{}</p>\n", escape(&line));
    }
    h += "<table id=\"sensitivity\">\n<thead><tr><th>input</th><th>unit</th><th>mean</th><th>standard deviation</th><th>success: log-odds per SD (95 % CI)</th><th>rank</th><th>energy: PRCC (95 % CI)</th><th>rank</th></tr></thead>\n";
    for i in &s.inputs {
        let cell = |p: &Part| {
            p.effects.iter().find(|e| e.key == i.key).map_or(
                ("-".to_string(), "-".to_string()),
                |e| {
                    (
                        format!(
                            "{} ({} .. {})",
                            signed(e.value),
                            signed(e.ci95[0]),
                            signed(e.ci95[1])
                        ),
                        e.rank.to_string(),
                    )
                },
            )
        };
        let (a, ar) = cell(&s.success);
        let (b, br) = cell(&s.energy);
        h += &format!(
            "<tr><th scope=\"row\">{}</th><td>{}</td><td>{}</td><td>{}</td><td>{a}</td><td>{ar}</td><td>{b}</td><td>{br}</td></tr>\n",
            escape(&i.name),
            escape(&i.unit),
            fixed(i.mean, 3),
            fixed(i.sd, 3)
        );
    }
    h += "</table>\n";
    if !s.held.is_empty() {
        h += &format!(
            "<p>Held fixed in this run, so left out: <code>{}</code>.</p>\n",
            s.held.join("</code>, <code>")
        );
    }
    h
}

/// The page for a loaded run.
/// A replay's headline and rows: which run, which ids, and each
/// trajectory's outcome and metrics as `trajectories.csv` gives them; no
/// rate, statistic or interval over chosen trajectories.
fn replay_rows(d: &RunData, ids: &[u32]) -> String {
    let s = &d.summary;
    let list: Vec<String> = ids.iter().map(u32::to_string).collect();
    let mut h = format!(
        "<p class=\"headline\" id=\"replay\">A replay of {} of the run of <code>{}</code> with seed {}{}: trajectories {}, flown again on the CPU engine with their traces. They were chosen, not sampled, so no success rate, statistic or interval is taken over them; the run's own folder has those.</p>\n",
        crate::input::trajectories(ids.len() as u64),
        escape(&s.scenario),
        s.seed,
        s.replay_of
            .map_or(String::new(), |n| format!(" ({} trajectories)", n)),
        escape(&list.join(", "))
    );
    use super::markdown::{replay_cells, REPLAY_COLUMNS};
    h += "<table>\n<thead><tr>";
    for (head, _) in REPLAY_COLUMNS {
        h += &format!("<th>{}</th>", escape(head));
    }
    h += "</tr></thead>\n<tbody>\n";
    for r in &d.results {
        h += &format!("<tr id=\"row-{}\">", r.id);
        for cell in replay_cells(r) {
            h += &format!("<td>{}</td>", escape(&cell));
        }
        h += "</tr>\n";
    }
    h + "</tbody>\n</table>\n"
}

pub fn page(d: &RunData) -> String {
    let s = &d.summary;
    let st = &s.stats;
    let o = &st.outcomes;
    let mut h = String::new();
    h += "<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n";
    h += &format!("<title>skysail: {}</title>\n", escape(&s.scenario));
    h += "<style>\nbody{font-family:sans-serif;max-width:1000px;margin:2em auto;padding:0 1em;color:#222}\n\
          table{border-collapse:collapse;margin:1em 0}td,th{border:1px solid #bbb;padding:0.25em 0.6em;text-align:right}\n\
          th[scope=row]{text-align:left}thead th{background:#eef}thead th:first-child{text-align:left}\n\
          figure{margin:1.5em 0}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555;font-size:0.95em}\n\
          pre,code.cmd{background:#f6f6f6;padding:0.2em 0.4em;font-size:0.85em}pre{padding:1em;overflow-x:auto}\n\
          .counts td{text-align:left}.headline{font-size:1.15em}.warn{color:#a30}\n</style>\n</head>\n<body>\n";
    h += &format!(
        "<h1>{}</h1>\n<p id=\"description\">{}</p>\n",
        escape(&s.scenario),
        escape(&s.description)
    );
    let n = s.trajectories as usize;
    if let Some(ids) = &s.replayed_ids {
        h += &replay_rows(d, ids);
    } else {
        h += &format!(
        "<p class=\"headline\" id=\"success\" data-value=\"{:e}\" data-lo=\"{:e}\" data-hi=\"{:e}\">Mission success: {} of {} trajectories completed the path, {} % (95 % Wilson interval {} .. {} %). A mission counts as completed by the survey-grade rule: {} (docs/outputs.md, \"Outcomes\").</p>\n",
        st.success.p,
        st.success.ci95[0],
        st.success.ci95[1],
        o.completed,
        n,
        number(100.0 * st.success.p),
        number(100.0 * st.success.ci95[0]),
        number(100.0 * st.success.ci95[1]),
        escape(&crate::summary::success_rule(s)),
    );
        let w = &st.wind_limit_mps;
        h += &format!(
            "<p class=\"headline\" id=\"wind-limit\">{}.</p>\n",
            escape(&w.headline())
        );
        if !w.fit_words().is_empty() {
            h += &format!(
                "<p id=\"wind-fit\">Envelope: {}.</p>\n",
                escape(&w.fit_words())
            );
        }
        if w.needs_bins() {
            h += "<table id=\"wind-bins\">\n<thead><tr><th>mean wind (m/s)</th><th>trajectories</th><th>completed</th><th>success (%)</th><th>95 % Wilson interval (%)</th></tr></thead>\n<tbody>\n";
            for cells in bin_cells(w) {
                h += &format!("<tr><td>{}</td></tr>\n", cells.join("</td><td>"));
            }
            h += "</tbody>\n</table>\n";
        }
        if let Some(u) = &s.until {
            h += &format!(
                "<p class=\"headline{}\" id=\"until\">Trajectory count: {}.</p>\n",
                if u.met { "" } else { " warn" },
                escape(&u.sentence())
            );
        }
        if !s.gates.is_empty() {
            let failed = s.failed_gates().count();
            h += &format!(
            "<h2>Requirements</h2>\n<p class=\"headline{}\" id=\"gates\" data-failed=\"{failed}\">{}</p>\n<table class=\"counts\">\n<thead><tr><th>requirement</th><th>key</th><th>measured</th><th>required</th><th>verdict</th></tr></thead>\n",
            if failed > 0 { " warn" } else { "" },
            if failed == 0 {
                format!("All {} requirements passed.", s.gates.len())
            } else {
                format!("{failed} of {} requirements failed.", s.gates.len())
            }
        );
            for v in &s.gates {
                h += &format!(
                "<tr><td><code>{}</code></td><td><code>{}</code></td><td>{}</td><td>{} {}</td><td>{}</td></tr>\n",
                escape(&v.gate),
                escape(&v.key),
                v.value.map_or("undefined".into(), number),
                escape(v.op.symbol()),
                number(v.threshold),
                if v.pass { "passed" } else { "<strong class=\"warn\">failed</strong>" }
            );
            }
            h += "</table>\n";
        }
        if o.completed == 0 {
            h += "<p class=\"warn\" id=\"nothing-completed\">No trajectory completed the mission: the metrics over completed missions are empty; see the outcomes, the failure breakdown and the worst failure below.</p>\n";
        }
        h += "<h2>Outcomes</h2>\n<table class=\"counts\">\n";
        for (id, label, count) in [
            ("count-trajectories", "trajectories flown", n),
            ("count-completed", "completed the path", o.completed),
            (
                "count-off_track",
                "off track (reached the end with too little of the path inside the corridor)",
                o.off_track,
            ),
            (
                "count-timed_out",
                "timed out (mission time ran out)",
                o.timed_out,
            ),
            (
                "count-blown_off",
                "blown off (left the bounds)",
                o.blown_off,
            ),
            (
                "count-numerical",
                "numerical (non-finite state)",
                o.numerical,
            ),
            (
                "count-pulled_down",
                "pulled down (the tether's pull beat the free lift)",
                o.pulled_down,
            ),
        ] {
            h += &format!("<tr><th scope=\"row\">{label}</th><td id=\"{id}\">{count}</td></tr>\n");
        }
        h += "</table>\n";
        let l = &st.limits;
        if l.total() > 0 {
            h += &format!(
            "<h3>What held back the {} missions that did not reach their end</h3>\n<p>Read from each one's last stall, the steps since it last gained ground until it was abandoned (docs/outputs.md, <code>limit</code>): a limit is named when it held over more than half of them.</p>\n<table class=\"counts\">\n",
            l.total()
        );
            for (limit, label) in [
            (Limit::Engines, "the engines at their thrust or slew limit: the push needed is beyond them"),
            (Limit::Line, "the winch at the drum's end: the line too short"),
            (Limit::Lift, "the buoyancy control at the end of its range, or pulled down"),
            (Limit::Sail, "the sail at its angle limit, flown alone with the engines off: the force needed is beyond the sail"),
            (Limit::None, "none of these: stalled with thrust, line and lift to spare (the controller's own failure)"),
        ] {
            h += &format!(
                "<tr><th scope=\"row\">{label}</th><td id=\"limit-{}\">{}</td></tr>\n",
                limit.name(),
                l.get(limit)
            );
        }
            h += "</table>\n";
        }
        h += &format!(
        "<h2>Metrics over completed missions (n = {})</h2>\n<p>The headline: every tracking and energy figure of the {} trajectories that completed the path. Intervals are 95 % percentile-bootstrap intervals (2,000 resamples, seeded from the run).</p>\n",
        st.metrics.n, st.metrics.n
    );
        h += &metric_table("m", &st.metrics);
        h += &format!(
        "<h2>Energy and time over every trajectory flown to its end (n = {})</h2>\n<p>Completed, off-track and timed-out trajectories together: what a mission costs whatever its outcome. Blown-off, numerical and pulled-down failures ended early and are left out.</p>\n",
        st.metrics_flown.n
    );
        h += &metric_table("f", &st.metrics_flown);
        if let Some(t) = &st.metrics_tether {
            h += &format!(
            "<h2>Tether over every trajectory (n = {})</h2>\n<p>The line's loads and the winch's energy of every trajectory, failures included (a pulled-down trajectory ends at the load that ended it). The design's free lift is {} N.</p>\n",
            t.n,
            s.free_lift_n.map_or("unknown".into(), number)
        );
            h += &metric_table("t", t);
            for f in shown_in(d, Section::Tether) {
                h += &figure(f.file, f.caption);
            }
        }
        if let Some(v) = &st.metrics_vertical {
            h += &format!(
            "<h2>Altitude and buoyancy over every trajectory (n = {})</h2>\n<p>The vertical balance is on: the altitude is a state, moved by the free lift, the line's pull and weight, the hull's vertical drag and the vertical wind (docs/model.md, \"Vertical balance\"). Altitude errors are against the mission altitude; a trajectory below the floor altitude ends pulled down.</p>\n",
            v.n
        );
            h += &metric_table("v", v);
        }
        if let Some(sens) = &st.sensitivity {
            h += &sensitivity_section(sens);
        }
    }
    h += "<h2>Figures</h2>\n";
    for f in shown_in(d, Section::Figures) {
        h += &figure(f.file, f.caption);
    }
    if let Some(r) = &s.record {
        h += &format!(
            "<h2>Measured climate</h2>\n<p id=\"record\">Record {}. Each trajectory starts at a time drawn uniformly over the allowed starts ({}, {} days, every mission inside the record and clear of excluded gaps) and follows the record from there, its mean wind carried from {} m to {} m by the {} (x {}); turbulence and gusts on top. SHA-256 of the record: <code>{}</code>.</p>\n",
            escape(&r.description),
            escape(&r.window),
            number(r.allowed_start_days),
            number(r.height_m),
            number(r.altitude_m),
            escape(&r.shear),
            number(r.height_factor),
            escape(&r.sha256),
        );
        for f in shown_in(d, Section::Record) {
            h += &figure(f.file, f.caption);
        }
    }
    if s.replayed_ids.is_some() {
        h += "<h2>Replayed trajectories</h2>\n";
    } else {
        h += "<h2>Representative trajectories</h2>\n";
    }
    let reps = super::representative_traces(s);
    if reps.is_empty() {
        h += "<p>No trajectory to show.</p>\n";
    }
    for (file, role, id) in &reps {
        h += &format!(
            "<p id=\"replay-{id}\">Trajectory {id}, {}. Replay it on its own: <code class=\"cmd\">{}</code></p>\n",
            escape(role),
            escape(&replay_command(s, &[*id]))
        );
        let (file, role) = (file.as_str(), role.as_str());
        if d.traces.iter().any(|t| t.0 == *id) {
            h += &figure(
                file,
                &format!("Trajectory {id}, {role}: path-based cross-track error, sail angle, engine thrusts and wind speed against time."),
            );
        }
    }
    if s.backend != "cpu" && !reps.is_empty() {
        h += "<p>These traces are flown again on the CPU engine, the reference; the GPU engine agrees with it to f32 noise for most trajectories (docs/performance.md).</p>\n";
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
    h += "</table>\n<h2>Scenario as run</h2>\n<p>With the seed and trajectory count of this run: <code class=\"cmd\">skysail run scenario.toml</code> reproduces it.</p>\n";
    h += &format!("<pre id=\"scenario\">{}</pre>\n", escape(&d.scenario_toml));
    h += "</body>\n</html>\n";
    h
}
