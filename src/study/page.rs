//! The comparison page of a study and its figures.

use super::compare::StudySummary;
use super::Study;
use crate::error::{Error, Result};
use crate::report::html::{escape, number};
use crate::report::write_atomic;
use plotters::prelude::*;
use std::path::Path;

use crate::report::figures::{legend, span, svg, Plot, BLUE, FONT, GREEN, ORANGE, PURPLE, RED_};

const PALETTE: [RGBColor; 6] = [BLUE, ORANGE, GREEN, RED_, PURPLE, RGBColor(140, 86, 75)];

/// One row of an interval plot: label, value, interval, optional second interval.
type IntervalRow = (String, f64, [f64; 2], Option<[f64; 2]>);
/// Points of one line of the trade-off plot: (RMS m, energy kJ, q).
type Group = (String, Vec<(f64, f64, f64)>);

/// One row per case: a value with its interval(s).
fn intervals(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    title: &str,
    unit: &str,
    rows: &[IntervalRow],
) -> Plot {
    let (lo, hi) = span(
        rows.iter().flat_map(|r| {
            [
                r.2[0],
                r.2[1],
                r.3.map_or(r.1, |u| u[0]),
                r.3.map_or(r.1, |u| u[1]),
            ]
        }),
        0.08,
    );
    let n = rows.len();
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 16))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(190)
        .build_cartesian_2d(lo..hi, -0.5..n as f64 - 0.5)?;
    let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .y_label_formatter(&|y| {
            let i = y.round();
            if (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[n - 1 - i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_desc(unit)
        .draw()?;
    for (i, r) in rows.iter().enumerate() {
        let y = (n - 1 - i) as f64;
        if let Some(u) = r.3 {
            chart.draw_series(LineSeries::new(
                [(u[0], y - 0.18), (u[1], y - 0.18)],
                ORANGE.stroke_width(2),
            ))?;
        }
        chart.draw_series(LineSeries::new(
            [(r.2[0], y), (r.2[1], y)],
            BLUE.stroke_width(3),
        ))?;
        chart.draw_series([Circle::new((r.1, y), 4, BLUE.filled())])?;
    }
    if rows.iter().any(|r| r.3.is_some()) {
        chart.draw_series(LineSeries::new(
            [(0.0, -0.5), (0.0, n as f64 - 0.5)],
            BLACK.mix(0.5),
        ))?;
    }
    Ok(())
}

fn per_case(s: &StudySummary) -> Plot<String> {
    let h = 120 + 28 * s.cases.len() as u32;
    svg(1000, h.max(320), |root| {
        let root = root.titled("Each case: mean with its 95 % interval", (FONT, 20))?;
        let (l, r) = root.split_horizontally(500);
        let e: Vec<_> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    c.energy_j.mean / 1e3,
                    [c.energy_j.ci95[0] / 1e3, c.energy_j.ci95[1] / 1e3],
                    None,
                )
            })
            .collect();
        let x: Vec<_> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    c.rms_cross_track_m.mean,
                    c.rms_cross_track_m.ci95,
                    None,
                )
            })
            .collect();
        intervals(&l, "electrical energy", "kJ", &e)?;
        intervals(&r, "RMS cross-track error", "m", &x)?;
        Ok(())
    })
}

fn paired(s: &StudySummary) -> Plot<String> {
    let h = 140 + 28 * s.cases.len() as u32;
    svg(1000, h.max(320), |root| {
        let root = root.titled(
            &format!(
                "Against the baseline {}: paired 95 % interval (blue), unpaired (orange)",
                s.baseline
            ),
            (FONT, 18),
        )?;
        let (l, r) = root.split_horizontally(500);
        let pick = |m: usize, k: f64| -> Vec<IntervalRow> {
            s.cases
                .iter()
                .map(|c| {
                    let d = &c.vs_baseline[m];
                    (
                        c.name.clone(),
                        d.mean * k,
                        [d.paired_ci95[0] * k, d.paired_ci95[1] * k],
                        Some([d.unpaired_ci95[0] * k, d.unpaired_ci95[1] * k]),
                    )
                })
                .collect()
        };
        intervals(&l, "energy difference", "kJ", &pick(0, 1e-3))?;
        intervals(&r, "RMS cross-track difference", "m", &pick(1, 1.0))?;
        Ok(())
    })
}

/// Energy against tracking error of the case means, one line per group of
/// the other axes, ordered along the q axis; non-dominated cases ringed.
fn pareto(study: &Study, s: &StudySummary, q_axis: usize) -> Plot<String> {
    let key = |c: &super::compare::CaseSummary| {
        c.levels
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != q_axis)
            .map(|(_, l)| format!("{}={}", l.0, l.1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut groups: Vec<Group> = Vec::new();
    for c in &s.cases {
        let q: f64 = c.levels[q_axis].1.parse().unwrap_or(f64::NAN);
        let p = (c.rms_cross_track_m.mean, c.energy_j.mean / 1e3, q);
        match groups.iter_mut().find(|g| g.0 == key(c)) {
            Some(g) => g.1.push(p),
            None => groups.push((key(c), vec![p])),
        }
    }
    let all: Vec<(f64, f64)> = groups
        .iter()
        .flat_map(|g| g.1.iter().map(|p| (p.0, p.1)))
        .collect();
    let front: Vec<(f64, f64)> = all
        .iter()
        .filter(|a| {
            !all.iter()
                .any(|b| b.0 <= a.0 && b.1 <= a.1 && (b.0 < a.0 || b.1 < a.1))
        })
        .cloned()
        .collect();
    // Log scale in tracking error: sail-only cases can drift orders of
    // magnitude further than powered ones.
    let xs: Vec<f64> = all
        .iter()
        .map(|p| p.0)
        .filter(|x| *x > 0.0 && x.is_finite())
        .collect();
    let x0 = xs.iter().cloned().fold(f64::MAX, f64::min).min(1e9) / 1.3;
    let x1 = (xs.iter().cloned().fold(f64::MIN, f64::max) * 1.3).max(x0 * 10.0);
    let (y0, y1) = span(all.iter().map(|p| p.1), 0.08);
    let _ = study;
    svg(1000, 600, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Energy / tracking-error trade-off across q (case means; ringed: Pareto front)",
                (FONT, 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), y0..y1)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_desc("mean RMS cross-track error (m, log scale)")
            .y_desc("mean electrical energy (kJ)")
            .draw()?;
        for (i, (name, pts)) in groups.iter_mut().enumerate() {
            pts.sort_by(|a, b| a.2.total_cmp(&b.2));
            let color = PALETTE[i % PALETTE.len()];
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|p| (p.0, p.1)),
                    color.stroke_width(2),
                ))?
                .label(if name.is_empty() {
                    "cases".to_string()
                } else {
                    name.clone()
                })
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(
                pts.iter()
                    .map(|p| Circle::new((p.0, p.1), 4, color.filled())),
            )?;
            chart.draw_series(
                pts.iter()
                    .map(|p| Text::new(format!("q={}", p.2), (p.0, p.1), (FONT, 12))),
            )?;
        }
        chart.draw_series(
            front
                .iter()
                .map(|p| Circle::new(*p, 9, BLACK.stroke_width(1))),
        )?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        Ok(())
    })
}

/// Heat maps over the first two axes: completion rate and mean energy.
fn heatmap(study: &Study, s: &StudySummary) -> Plot<String> {
    let (ra, ca) = (&study.axes[0], &study.axes[1]);
    let (nr, nc) = (ra.levels.len(), ca.levels.len());
    let cell = |r: usize, c: usize| {
        s.cases
            .iter()
            .find(|x| x.levels[0].1 == ra.levels[r].0 && x.levels[1].1 == ca.levels[c].0)
    };
    svg(1000, 120 + 60 * nr as u32 + 60, |root| {
        let root = root.titled(&format!("{} by {}", ra.name, ca.name), (FONT, 20))?;
        let (l, r) = root.split_horizontally(500);
        for (area, title, get, fmt) in [
            (
                &l,
                "completion rate",
                (|c: &super::compare::CaseSummary| c.completion_frac)
                    as fn(&super::compare::CaseSummary) -> f64,
                (|v: f64| format!("{:.1} %", 100.0 * v)) as fn(f64) -> String,
            ),
            (
                &r,
                "mean electrical energy",
                |c| c.energy_j.mean / 1e3,
                |v| format!("{} kJ", number(v)),
            ),
        ] {
            let vals: Vec<f64> = (0..nr)
                .flat_map(|i| (0..nc).map(move |j| (i, j)))
                .filter_map(|(i, j)| cell(i, j).map(get))
                .filter(|v| v.is_finite())
                .collect();
            let lo = vals.iter().cloned().fold(f64::MAX, f64::min);
            let hi = vals
                .iter()
                .cloned()
                .fold(f64::MIN, f64::max)
                .max(lo + 1e-12);
            let mut chart = ChartBuilder::on(area)
                .caption(title, (FONT, 16))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(110)
                .build_cartesian_2d(0.0..nc as f64, 0.0..nr as f64)?;
            let cols: Vec<String> = ca.levels.iter().map(|l| l.0.clone()).collect();
            let rows: Vec<String> = ra.levels.iter().map(|l| l.0.clone()).collect();
            chart
                .configure_mesh()
                .disable_mesh()
                .x_labels(nc * 2 + 1)
                .y_labels(nr * 2 + 1)
                .x_label_formatter(&|x| {
                    let i = (x - 0.5).round();
                    if ((x - 0.5) - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < cols.len() {
                        cols[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .y_label_formatter(&|y| {
                    let i = (y - 0.5).round();
                    if ((y - 0.5) - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < rows.len() {
                        rows[i as usize].clone()
                    } else {
                        String::new()
                    }
                })
                .x_desc(ca.name.as_str())
                .y_desc(ra.name.as_str())
                .draw()?;
            for i in 0..nr {
                for j in 0..nc {
                    let Some(c) = cell(i, j) else { continue };
                    let v = get(c);
                    let t = ((v - lo) / (hi - lo)).clamp(0.0, 1.0);
                    let color = RGBColor(
                        (250.0 - 200.0 * t) as u8,
                        (250.0 - 130.0 * t) as u8,
                        (255.0 - 75.0 * t) as u8,
                    );
                    let (x, y) = (j as f64, i as f64);
                    chart.draw_series([Rectangle::new(
                        [(x, y), (x + 1.0, y + 1.0)],
                        color.filled(),
                    )])?;
                    chart.draw_series([Text::new(fmt(v), (x + 0.3, y + 0.55), (FONT, 14))])?;
                }
            }
        }
        Ok(())
    })
}

/// Writes the figures and `index.html` of a study into `out`.
pub fn write(study: &Study, s: &StudySummary, out: &Path) -> Result<()> {
    let fail = |name: &str, e: Box<dyn std::error::Error>| Error::Report {
        message: format!("rendering {name} failed: {e}"),
    };
    let mut figures: Vec<(&str, String, String)> = vec![
        ("cases.svg", per_case(s).map_err(|e| fail("cases.svg", e))?, "Each case's mean energy and RMS cross-track error with 95 % intervals.".into()),
        ("paired.svg", paired(s).map_err(|e| fail("paired.svg", e))?, format!("Differences against the baseline case {}: paired intervals (common random numbers) against unpaired ones.", s.baseline)),
    ];
    if let Some(q) = study.axes.iter().position(|a| a.path == "control.q") {
        figures.push((
            "pareto.svg",
            pareto(study, s, q).map_err(|e| fail("pareto.svg", e))?,
            "Energy against tracking error across q, one line per value of the other axes.".into(),
        ));
    }
    if study.axes.len() >= 2 {
        figures.push((
            "heatmap.svg",
            heatmap(study, s).map_err(|e| fail("heatmap.svg", e))?,
            format!(
                "Completion rate and mean energy by {} and {}.",
                study.axes[0].name, study.axes[1].name
            ),
        ));
    }
    for (name, text, _) in &figures {
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    let mut h = String::from("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    h += &format!("<title>skysail study: {}</title>\n", escape(&s.study));
    h += "<style>body{font-family:sans-serif;max-width:1050px;margin:2em auto;padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.9em}td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}th{background:#eef}td.l{text-align:left}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555}</style>\n</head>\n<body>\n";
    h += &format!("<h1>Study: {}</h1>\n<p>{}</p>\n<p>Baseline case: <a href=\"cases/{b}/index.html\">{b}</a>. Every case uses the same seed (common random numbers).</p>\n", escape(&s.study), escape(&s.description), b = escape(&s.baseline));
    h += "<table>\n<thead><tr><th>case</th>";
    for a in &s.axes {
        h += &format!("<th>{}</th>", escape(a));
    }
    h += "<th>completed</th><th>energy mean (kJ)</th><th>energy 95 % CI</th><th>RMS mean (m)</th><th>RMS 95 % CI</th><th>energy vs baseline (kJ, paired CI)</th><th>RMS vs baseline (m, paired CI)</th></tr></thead>\n<tbody>\n";
    for c in &s.cases {
        h += &format!(
            "<tr><td class=\"l\"><a href=\"cases/{n}/index.html\">{n}</a></td>",
            n = escape(&c.name)
        );
        for l in &c.levels {
            h += &format!("<td>{}</td>", escape(&l.1));
        }
        let (de, dx) = (&c.vs_baseline[0], &c.vs_baseline[1]);
        h += &format!(
            "<td>{:.1} %</td><td>{}</td><td>{} .. {}</td><td>{}</td><td>{} .. {}</td><td>{} [{} .. {}]</td><td>{} [{} .. {}]</td></tr>\n",
            100.0 * c.completion_frac,
            number(c.energy_j.mean / 1e3),
            number(c.energy_j.ci95[0] / 1e3),
            number(c.energy_j.ci95[1] / 1e3),
            number(c.rms_cross_track_m.mean),
            number(c.rms_cross_track_m.ci95[0]),
            number(c.rms_cross_track_m.ci95[1]),
            number(de.mean / 1e3),
            number(de.paired_ci95[0] / 1e3),
            number(de.paired_ci95[1] / 1e3),
            number(dx.mean),
            number(dx.paired_ci95[0]),
            number(dx.paired_ci95[1]),
        );
    }
    h += "</tbody>\n</table>\n<p>Data: <a href=\"cases.csv\">cases.csv</a>, <a href=\"study.json\">study.json</a>.</p>\n";
    for (name, _, caption) in &figures {
        h += &format!(
            "<figure><img src=\"{name}\" alt=\"{c}\"/><figcaption>{c}</figcaption></figure>\n",
            c = escape(caption)
        );
    }
    h += "</body>\n</html>\n";
    write_atomic(&out.join("index.html"), h.as_bytes())
}
