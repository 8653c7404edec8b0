//! The comparison page of a study and its figures.

use super::compare::{CaseSummary, StudySummary};
use super::Study;
use crate::error::{Error, Result};
use crate::report::html::{escape, number};
use crate::report::write_atomic;
use plotters::prelude::*;
use std::path::Path;

use crate::report::figures::{
    density_color, legend, log_axis, span, svg, tick, Plot, BLUE, FONT, GREEN, GREY, ORANGE,
    PURPLE, RED_,
};

const PALETTE: [RGBColor; 6] = [BLUE, ORANGE, GREEN, RED_, PURPLE, RGBColor(140, 86, 75)];

/// One row of an interval plot: label, value, interval, optional second
/// interval, and whether the row is greyed (below the success threshold).
type IntervalRow = (String, f64, [f64; 2], Option<[f64; 2]>, bool);

/// One row per case: a value with its interval(s).
fn intervals(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    title: &str,
    unit: &str,
    rows: &[IntervalRow],
    label_width: u32,
) -> Plot {
    let (lo, hi) = span(
        rows.iter().flat_map(|r| {
            [
                r.1,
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
        .caption(title, (FONT, 15))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(label_width.max(10))
        .build_cartesian_2d(lo..hi, -0.5..n as f64 - 0.5)?;
    let names: Vec<String> = rows.iter().map(|r| r.0.clone()).collect();
    chart
        .configure_mesh()
        .disable_y_mesh()
        .y_labels(n)
        .y_label_formatter(&|y| {
            let i = y.round();
            if label_width > 0 && (y - i).abs() < 1e-6 && i >= 0.0 && (i as usize) < names.len() {
                names[n - 1 - i as usize].clone()
            } else {
                String::new()
            }
        })
        .x_labels(5)
        .x_desc(unit)
        .draw()?;
    for (i, r) in rows.iter().enumerate() {
        let y = (n - 1 - i) as f64;
        let color = if r.4 { GREY } else { BLUE };
        if let Some(u) = r.3 {
            chart.draw_series(LineSeries::new(
                [(u[0], y - 0.18), (u[1], y - 0.18)],
                ORANGE.stroke_width(2),
            ))?;
        }
        if r.2[0].is_finite() && r.2[1].is_finite() {
            chart.draw_series(LineSeries::new(
                [(r.2[0], y), (r.2[1], y)],
                color.stroke_width(3),
            ))?;
        }
        if r.1.is_finite() {
            chart.draw_series([Circle::new((r.1, y), 4, color.filled())])?;
        }
    }
    if lo < 0.0 && 0.0 < hi {
        chart.draw_series(LineSeries::new(
            [(0.0, -0.5), (0.0, n as f64 - 0.5)],
            BLACK.mix(0.5),
        ))?;
    }
    Ok(())
}

/// The study's answer first: its contrasts counted per family.
fn rollup_html(s: &StudySummary) -> String {
    if s.rollup.is_empty() {
        return String::new();
    }
    let mut h = "<h2>The answer</h2>\n<ul id=\"rollup\">\n".to_string();
    for f in &s.rollup {
        h += &format!("<li>{}</li>\n", escape(&f.sentence));
    }
    h + "</ul>\n<p>Each contrast's verdict is under Contrasts below; <code>study.json</code> has the counts (<code>rollup</code>).</p>\n"
}

/// Pixels for the case names of an interval plot (about 7 px a character).
fn label_width(s: &StudySummary) -> u32 {
    let longest = s.cases.iter().map(|c| c.name.len() + 12).max().unwrap_or(8);
    (longest as u32 * 7 + 20).clamp(80, 420)
}

fn per_case(s: &StudySummary) -> Plot<String> {
    let h = 120 + 28 * s.cases.len() as u32;
    let below = |c: &CaseSummary| !c.above_threshold;
    let label = label_width(s);
    svg(1000 + label, h.max(320), |root| {
        let root = root.titled(
            &format!(
                "Each case: success (Wilson interval), wind limit, and medians of completed missions (bootstrap intervals); grey: success below {:.0} %",
                100.0 * s.success_threshold
            ),
            (FONT, 16),
        )?;
        let (names, rest) = root.split_horizontally(250 + label);
        let areas = rest.split_evenly((1, 3));
        let success: Vec<IntervalRow> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    100.0 * c.success.p,
                    c.success.ci95.map(|x| 100.0 * x),
                    None,
                    below(c),
                )
            })
            .collect();
        let limit: Vec<IntervalRow> = s
            .cases
            .iter()
            .map(|c| {
                let w = &c.wind_limit_mps;
                (
                    c.name.clone(),
                    w.p90.unwrap_or(f64::NAN),
                    w.p90_ci95.unwrap_or([f64::NAN; 2]),
                    None,
                    below(c),
                )
            })
            .collect();
        let e: Vec<IntervalRow> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    c.energy_j.p50 / 1e3,
                    c.energy_j.p50_ci95.map(|x| x / 1e3),
                    None,
                    below(c),
                )
            })
            .collect();
        let x: Vec<IntervalRow> = s
            .cases
            .iter()
            .map(|c| {
                (
                    c.name.clone(),
                    c.rms_cross_track_m.p50,
                    c.rms_cross_track_m.p50_ci95,
                    None,
                    below(c),
                )
            })
            .collect();
        intervals(&names, "mission success", "percent", &success, label)?;
        intervals(
            &areas[0],
            "highest mean wind at 90 % success",
            "m/s (blank: not established; the table says why)",
            &limit,
            0,
        )?;
        intervals(&areas[1], "median electrical energy", "kJ", &e, 0)?;
        intervals(&areas[2], "median RMS cross-track error", "m", &x, 0)?;
        Ok(())
    })
}

/// The declared contrasts (each `[[contrast]]` pair, or one factor at a
/// time against the baseline's level): success by the difference of the
/// two proportions, energy and RMS cross-track by the median paired
/// difference, each with the 95 % interval its verdict uses.
fn paired(s: &StudySummary) -> Plot<String> {
    let n = s.contrasts.len().max(1);
    let h = 140 + 28 * n as u32;
    let longest = s
        .contrasts
        .iter()
        .map(|c| c.label.len() + 16)
        .max()
        .unwrap_or(8);
    let label = (longest as u32 * 7 + 20).clamp(80, 760);
    svg(800 + label, h.max(320), |root| {
        let root = root.titled(
            "B against A for each contrast: success by the difference of proportions, energy and RMS cross-track by the median paired difference (Hodges-Lehmann), 95 % intervals; blue: paired, orange: unpaired",
            (FONT, 15),
        )?;
        let (names, rest) = root.split_horizontally(270 + label);
        let areas = rest.split_evenly((1, 2));
        let pick = |metric: &str, k: f64| -> Vec<IntervalRow> {
            s.contrasts
                .iter()
                .map(|sc| {
                    let c = &sc.contrast;
                    let (x, ci) = if metric == "success" {
                        (c.success.difference, c.success.ci95)
                    } else {
                        c.metrics
                            .iter()
                            .find(|m| m.metric == metric)
                            .map_or((f64::NAN, [f64::NAN; 2]), |m| (m.difference, m.ci95))
                    };
                    let both = c.metrics.first().map_or(0, |m| m.n[0]);
                    let (main, other) = if c.paired {
                        (ci.map(|v| v * k), None)
                    } else {
                        ([f64::NAN; 2], Some(ci.map(|v| v * k)))
                    };
                    (
                        format!(
                            "{} ({})",
                            sc.label,
                            if c.paired {
                                format!("{} pairs, {both} both completed", c.success.a.n)
                            } else {
                                "unpaired".to_string()
                            }
                        ),
                        x * k,
                        main,
                        other,
                        false,
                    )
                })
                .collect()
        };
        intervals(
            &names,
            "success: B less A",
            "percentage points",
            &pick("success", 100.0),
            label,
        )?;
        intervals(
            &areas[0],
            "energy: median paired difference",
            "kJ",
            &pick("energy_j", 1e-3),
            0,
        )?;
        intervals(
            &areas[1],
            "RMS cross-track: median paired difference",
            "m",
            &pick("rms_cross_track_m", 1.0),
            0,
        )?;
        Ok(())
    })
}

/// Median energy against median tracking error of the cases, one line per
/// group of the other axes, ordered along the q axis. Only cases whose
/// success reaches the threshold take part; the others are drawn grey and
/// labelled, and only the qualifying ones can be ringed as non-dominated.
fn pareto(s: &StudySummary, q_axis: usize) -> Plot<String> {
    let key = |c: &CaseSummary| {
        c.levels
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != q_axis)
            .map(|(_, l)| format!("{}={}", l.0, l.1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    // (RMS m, energy kJ, q, qualifies)
    type Point = (f64, f64, f64, bool);
    let point = |c: &CaseSummary| {
        (
            c.rms_cross_track_m.p50,
            c.energy_j.p50 / 1e3,
            c.levels[q_axis].1.parse::<f64>().unwrap_or(f64::NAN),
            c.above_threshold,
        )
    };
    let mut groups: Vec<(String, Vec<Point>)> = Vec::new();
    for c in &s.cases {
        let p = point(c);
        if !(p.0 > 0.0 && p.1.is_finite()) {
            continue;
        }
        match groups.iter_mut().find(|g| g.0 == key(c)) {
            Some(g) => g.1.push(p),
            None => groups.push((key(c), vec![p])),
        }
    }
    let all: Vec<Point> = groups.iter().flat_map(|g| g.1.clone()).collect();
    let eligible: Vec<(f64, f64)> = all.iter().filter(|p| p.3).map(|p| (p.0, p.1)).collect();
    let front: Vec<(f64, f64)> = eligible
        .iter()
        .filter(|a| {
            !eligible
                .iter()
                .any(|b| b.0 <= a.0 && b.1 <= a.1 && (b.0 < a.0 || b.1 < a.1))
        })
        .cloned()
        .collect();
    let xs: Vec<f64> = all.iter().map(|p| p.0).collect();
    let x0 = xs.iter().cloned().fold(f64::MAX, f64::min).min(1e9) / 1.3;
    let x1 = (xs.iter().cloned().fold(f64::MIN, f64::max) * 1.3).max(x0 * 10.0);
    let (y0, y1) = span(all.iter().map(|p| p.1), 0.1);
    let excluded = all.iter().filter(|p| !p.3).count();
    svg(1000, 600, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Trade-off across q: medians of completed missions; ringed: non-dominated among cases with success >= {:.0} % ({} greyed below it)",
                    100.0 * s.success_threshold,
                    excluded
                ),
                (FONT, 15),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(log_axis(x0, x1), y0..y1)?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&|x| number(*x))
            .x_desc("median RMS cross-track error of completed missions (m, log scale)")
            .y_desc("median electrical energy (kJ)")
            .draw()?;
        for (i, (name, pts)) in groups.iter_mut().enumerate() {
            pts.sort_by(|a, b| a.2.total_cmp(&b.2));
            let color = PALETTE[i % PALETTE.len()];
            let ok: Vec<(f64, f64)> = pts.iter().filter(|p| p.3).map(|p| (p.0, p.1)).collect();
            chart
                .draw_series(LineSeries::new(ok.clone(), color.stroke_width(2)))?
                .label(if name.is_empty() {
                    "cases".to_string()
                } else {
                    name.clone()
                })
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart.draw_series(ok.iter().map(|p| Circle::new(*p, 4, color.filled())))?;
            chart.draw_series(
                pts.iter()
                    .filter(|p| !p.3)
                    .map(|p| Circle::new((p.0, p.1), 4, GREY.mix(0.6).filled())),
            )?;
            chart.draw_series(
                pts.iter()
                    .filter(|p| p.3)
                    .map(|p| Text::new(format!("q={}", p.2), (p.0, p.1), (FONT, 11))),
            )?;
            // Cases below the threshold: one label per point, listing every q there.
            let mut below: Vec<((f64, f64), Vec<f64>)> = Vec::new();
            for p in pts.iter().filter(|p| !p.3) {
                match below.iter_mut().find(|b| b.0 == (p.0, p.1)) {
                    Some(b) => b.1.push(p.2),
                    None => below.push(((p.0, p.1), vec![p.2])),
                }
            }
            chart.draw_series(below.iter().map(|(at, qs)| {
                let qs: Vec<String> = qs.iter().map(|q| q.to_string()).collect();
                Text::new(
                    format!("{name}, q = {}: success below threshold", qs.join(", ")),
                    // Left of the point: the slowest cases sit at the right edge.
                    (at.0 / 4.0, at.1 + 0.03 * (y1 - y0)),
                    (FONT, 11).into_font().color(&GREY),
                )
            }))?;
        }
        chart.draw_series(
            front
                .iter()
                .map(|p| Circle::new(*p, 9, BLACK.stroke_width(1))),
        )?;
        legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        Ok(())
    })
}

/// For a numeric axis: success, wind limit and median energy against the
/// axis value, one line per group of the other axes, with intervals.
fn along_axis(study: &Study, s: &StudySummary, axis: usize) -> Plot<String> {
    let name = &study.axes[axis].name;
    let key = |c: &CaseSummary| {
        c.levels
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != axis)
            .map(|(_, l)| format!("{}={}", l.0, l.1))
            .collect::<Vec<_>>()
            .join(", ")
    };
    let mut groups: Vec<(String, Vec<&CaseSummary>)> = Vec::new();
    for c in &s.cases {
        match groups.iter_mut().find(|g| g.0 == key(c)) {
            Some(g) => g.1.push(c),
            None => groups.push((key(c), vec![c])),
        }
    }
    let x_of = |c: &CaseSummary| c.levels[axis].1.parse::<f64>().unwrap_or(f64::NAN);
    let (x0, x1) = span(s.cases.iter().map(x_of), 0.05);
    type Get = fn(&CaseSummary) -> (f64, [f64; 2]);
    let panels: [(&str, &str, Get); 3] = [
        ("mission success", "percent", |c| {
            (100.0 * c.success.p, c.success.ci95.map(|x| 100.0 * x))
        }),
        ("wind speed at 90 % success", "m/s", |c| {
            let w = &c.wind_limit_mps;
            (
                w.p90.unwrap_or(f64::NAN),
                w.p90_ci95.unwrap_or([f64::NAN; 2]),
            )
        }),
        ("median energy, completed", "kJ", |c| {
            (c.energy_j.p50 / 1e3, c.energy_j.p50_ci95.map(|x| x / 1e3))
        }),
    ];
    svg(1200, 460, |root| {
        let root = root.titled(
            &format!(
                "Against {name} (bars: 95 % intervals; triangles: a wind limit beyond the winds sampled, drawn at its bound)"
            ),
            (FONT, 18),
        )?;
        let areas = root.split_evenly((1, 3));
        for (area, (title, unit, get)) in areas.iter().zip(panels) {
            let bound = |c: &CaseSummary| match c.wind_limit_mps.p90_bound {
                Some(b)
                    if unit == "m/s"
                        && c.wind_limit_mps.p90.is_none()
                        && c.wind_limit_mps.trend != Some(crate::stats::logistic::Trend::Rises)
                        && b.op == crate::stats::logistic::Side::Above =>
                {
                    b.mps
                }
                _ => f64::NAN,
            };
            let (lo, hi) = span(
                s.cases.iter().flat_map(|c| {
                    let (v, ci) = get(c);
                    [v, ci[0], ci[1], bound(c)]
                }),
                0.1,
            );
            // Success runs from at most 0 to 100 % and carries no legend
            // (the other panels' is the same); elsewhere room above the
            // data for the legend, a line per group.
            let percent = unit == "percent";
            // The key stands in the last panel alone (the series are the
            // same in each), with room above the data for it.
            let keyed = unit == "kJ";
            let (lo, hi) = if percent {
                (lo.clamp(0.0, 90.0), 100.0)
            } else if keyed {
                (lo, hi + 0.12 * groups.len() as f64 * (hi - lo))
            } else {
                (lo, hi)
            };
            let mut chart = ChartBuilder::on(area)
                .caption(title, (FONT, 15))
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(60)
                .build_cartesian_2d(x0..x1, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc(name.as_str())
                .y_desc(unit)
                .draw()?;
            let wind = unit == "m/s";
            let mut drawn = 0usize;
            for (i, (gname, cases)) in groups.iter().enumerate() {
                // Colour, then dash, so that every series differs: six
                // colours solid, the next six dashed, then dotted.
                let color = PALETTE[i % PALETTE.len()];
                let dash = [0u32, 8, 3][(i / PALETTE.len()).min(2)];
                let mut pts: Vec<(f64, f64, [f64; 2])> = cases
                    .iter()
                    .map(|c| {
                        let (v, ci) = get(c);
                        (x_of(c), v, ci)
                    })
                    .filter(|p| p.0.is_finite() && p.1.is_finite())
                    .collect();
                pts.sort_by(|a, b| a.0.total_cmp(&b.0));
                drawn += pts.len();
                let style = color.stroke_width(2);
                if dash == 0 {
                    chart.draw_series(LineSeries::new(pts.iter().map(|p| (p.0, p.1)), style))?
                } else {
                    chart.draw_series(DashedLineSeries::new(
                        pts.iter().map(|p| (p.0, p.1)),
                        dash,
                        4,
                        style,
                    ))?
                }
                .label(if gname.is_empty() {
                    "cases".to_string()
                } else {
                    gname.clone()
                })
                .legend(move |(x, y)| {
                    let gap = if dash == 0 { 0 } else { 4 };
                    EmptyElement::at((x, y))
                        + PathElement::new(vec![(0, 0), (10 - gap / 2, 0)], style)
                        + PathElement::new(vec![(10 + gap / 2, 0), (20, 0)], style)
                });
                chart.draw_series(
                    pts.iter()
                        .filter(|p| p.2[0].is_finite() && p.2[1].is_finite())
                        .map(|p| {
                            PathElement::new(
                                vec![(p.0, p.2[0]), (p.0, p.2[1])],
                                color.stroke_width(1),
                            )
                        }),
                )?;
                chart.draw_series(
                    pts.iter()
                        .map(|p| Circle::new((p.0, p.1), 3, color.filled())),
                )?;
                if wind {
                    // A limit beyond the sampled winds is a bound: an
                    // open triangle at the bound, the limit above it.
                    let bounds: Vec<(f64, f64)> = cases
                        .iter()
                        .map(|c| (x_of(c), bound(c)))
                        .filter(|p| p.1.is_finite())
                        .filter(|p| p.0.is_finite() && (lo..=hi).contains(&p.1))
                        .collect();
                    drawn += bounds.len();
                    chart.draw_series(
                        bounds
                            .iter()
                            .map(|&p| TriangleMarker::new(p, 6, color.stroke_width(2))),
                    )?;
                }
            }
            if drawn == 0 {
                // Nothing to draw: say so rather than leave a blank panel.
                chart.draw_series([Text::new(
                    if wind {
                        "no case establishes a 90 % wind limit (see the case table)"
                    } else {
                        "no case has a value"
                    },
                    (x0 + 0.03 * (x1 - x0), 0.5 * (lo + hi)),
                    (FONT, 12),
                )])?;
            } else if keyed {
                legend(&mut chart, SeriesLabelPosition::UpperRight, 11)?;
            }
        }
        Ok(())
    })
}

/// Heat maps over the first two axes: success, wind limit and median
/// energy, each cell with its value and interval, each map with a colour bar.
fn heatmap(study: &Study, s: &StudySummary) -> Plot<String> {
    let (ra, ca) = (&study.axes[0], &study.axes[1]);
    let (nr, nc) = (ra.levels.len(), ca.levels.len());
    // One row of panels per combination of the other axes' levels.
    let mut slices: Vec<Vec<usize>> = vec![vec![]];
    for a in &study.axes[2..] {
        slices = slices
            .into_iter()
            .flat_map(|c| (0..a.levels.len()).map(move |l| [c.clone(), vec![l]].concat()))
            .collect();
    }
    let slice_name = |sl: &[usize]| -> String {
        sl.iter()
            .enumerate()
            .map(|(k, &l)| {
                format!(
                    "{} {}",
                    study.axes[2 + k].name,
                    study.axes[2 + k].levels[l].0
                )
            })
            .collect::<Vec<_>>()
            .join(", ")
    };
    let cell = |sl: &[usize], r: usize, c: usize| {
        s.cases.iter().find(|x| {
            x.levels[0].1 == ra.levels[r].0
                && x.levels[1].1 == ca.levels[c].0
                && sl
                    .iter()
                    .enumerate()
                    .all(|(k, &l)| x.levels[2 + k].1 == study.axes[2 + k].levels[l].0)
        })
    };
    /// A cell's value for the colour scale (NaN: not coloured), its
    /// interval, and its text with, where the interval is missing, a
    /// second line.
    type Get = fn(&CaseSummary) -> (f64, [f64; 2], String, String);
    let maps: [(&str, Get, f64); 3] = [
        (
            "mission success (%), Wilson interval",
            |c| {
                let (p, ci) = (100.0 * c.success.p, c.success.ci95.map(|x| 100.0 * x));
                (p, ci, format!("{p:.1} %"), String::new())
            },
            1.0,
        ),
        (
            "highest mean wind at 90 % success (m/s)",
            |c| {
                use crate::stats::logistic::{Status, Trend};
                let w = &c.wind_limit_mps;
                let rises = w.trend == Some(Trend::Rises);
                let from = if rises { "from " } else { "" };
                let none = [f64::NAN; 2];
                if let Some(r) = w
                    .ranges_90
                    .iter()
                    .max_by_key(|r| r.trajectories)
                    .filter(|_| w.trend == Some(Trend::Peaks) || w.ranges_90.len() > 1)
                {
                    // Not one limit: the range at 90 % holding the most
                    // trajectories, and how many more there are.
                    let more = match w.ranges_90.len() {
                        1 => String::new(),
                        n => format!(" +{}", n - 1),
                    };
                    return (
                        f64::NAN,
                        none,
                        format!("{:.1}..{:.1}{more}", r.from_mps, r.to_mps),
                        "not monotone".into(),
                    );
                }
                match (w.p90, w.p90_ci95, w.min_p90, w.min_p90_ci95, w.p90_bound) {
                    (Some(v), Some(ci), ..) => (v, ci, format!("{v:.2} m/s"), String::new()),
                    (_, _, Some(v), Some([a, b]), _) => (
                        f64::NAN,
                        none,
                        format!("from {v:.2} m/s"),
                        format!("{a:.2} .. {b:.2}"),
                    ),
                    (.., Some(b)) => (
                        f64::NAN,
                        none,
                        format!("{from}{} {:.2}", b.op.symbol(), b.mps),
                        "a bound".into(),
                    ),
                    _ => (
                        f64::NAN,
                        none,
                        "not established".into(),
                        match w.p90_status {
                            Status::TooFewFailures => match w.failures {
                                1 => "1 failure".into(),
                                n => format!("{n} failures"),
                            },
                            Status::TooFewSuccesses => match w.successes {
                                1 => "1 success".into(),
                                n => format!("{n} successes"),
                            },
                            Status::NotReached => "never 90 %".into(),
                            Status::NoFit => "no fit passes".into(),
                            _ => "no trend".into(),
                        },
                    ),
                }
            },
            1.0,
        ),
        (
            "median energy, completed (kJ)",
            |c| {
                let v = c.energy_j.p50 * 1e-3;
                (
                    v,
                    c.energy_j.p50_ci95.map(|x| x * 1e-3),
                    format!("{v:.1} kJ"),
                    String::new(),
                )
            },
            1.0,
        ),
    ];
    let short = |x: f64| {
        if x.abs() >= 100.0 {
            format!("{x:.0}")
        } else {
            format!("{x:.1}")
        }
    };
    let row_h = 130 + 60 * nr as u32;
    let height = 60 + row_h * slices.len() as u32;
    svg(1260, height, |root| {
        let title = if study.axes.len() > 2 {
            format!(
                "{} by {}: one row of panels per {}",
                ra.name,
                ca.name,
                study.axes[2..]
                    .iter()
                    .map(|a| a.name.as_str())
                    .collect::<Vec<_>>()
                    .join(" and ")
            )
        } else {
            format!("{} by {}", ra.name, ca.name)
        };
        let root = root.titled(&title, (FONT, 20))?;
        let rows = root.split_evenly((slices.len(), 1));
        // One colour scale per metric over every panel, so rows compare.
        let ranges: Vec<(f64, f64)> = maps
            .iter()
            .map(|(_, get, k)| {
                let vals: Vec<f64> = s
                    .cases
                    .iter()
                    .map(|c| get(c).0 * k)
                    .filter(|v| v.is_finite())
                    .collect();
                let lo = vals.iter().cloned().fold(f64::MAX, f64::min);
                let hi = vals
                    .iter()
                    .cloned()
                    .fold(f64::MIN, f64::max)
                    .max(lo + 1e-12);
                (lo, hi)
            })
            .collect();
        for (row, sl) in rows.iter().zip(&slices) {
            let row = if sl.is_empty() {
                row.clone()
            } else {
                row.titled(&slice_name(sl), (FONT, 15))?
            };
            let areas = row.split_evenly((1, 3));
            for ((area, (title, get, k)), &(lo, hi)) in areas.iter().zip(maps).zip(&ranges) {
                let (plot, bar) = area.split_horizontally(area.dim_in_pixel().0 - 80);
                let mut chart = ChartBuilder::on(&plot)
                    .caption(title, (FONT, 13))
                    .margin(8)
                    .x_label_area_size(40)
                    .y_label_area_size(90)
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
                        let Some(c) = cell(sl, i, j) else { continue };
                        let (v, ci, text, second) = get(c);
                        let (v, ci) = (v * k, ci.map(|x| x * k));
                        let (x, y) = (j as f64, i as f64);
                        let fill = if v.is_finite() {
                            density_color(0.1 + 0.8 * ((v - lo) / (hi - lo)).clamp(0.0, 1.0))
                        } else {
                            RGBColor(235, 235, 235)
                        };
                        chart.draw_series([Rectangle::new(
                            [(x, y), (x + 1.0, y + 1.0)],
                            fill.filled(),
                        )])?;
                        let ink = if v.is_finite() && (v - lo) / (hi - lo) > 0.6 {
                            WHITE
                        } else {
                            BLACK
                        };
                        chart.draw_series([Text::new(
                            text,
                            (x + 0.06, y + 0.62),
                            (FONT, 12).into_font().color(&ink),
                        )])?;
                        let second = if ci[0].is_finite() && ci[1].is_finite() {
                            format!("{} .. {}", short(ci[0]), short(ci[1]))
                        } else {
                            second
                        };
                        chart.draw_series([Text::new(
                            second,
                            (x + 0.06, y + 0.3),
                            (FONT, 11).into_font().color(&ink),
                        )])?;
                    }
                }
                if lo == f64::MAX {
                    // No coloured cell: no scale to draw.
                    continue;
                }
                let mut bar_chart = ChartBuilder::on(&bar)
                    .margin_top(34)
                    .margin_bottom(45)
                    .margin_right(14)
                    .y_label_area_size(50)
                    .build_cartesian_2d(0.0..1.0, lo..hi)?;
                bar_chart
                    .configure_mesh()
                    .disable_mesh()
                    .disable_x_axis()
                    .y_labels(5)
                    .y_label_style((FONT, 11))
                    .y_label_formatter(&|v| tick(*v))
                    .draw()?;
                bar_chart.draw_series((0..40).map(|q| {
                    let (a, b) = (
                        lo + (hi - lo) * q as f64 / 40.0,
                        lo + (hi - lo) * (q + 1) as f64 / 40.0,
                    );
                    Rectangle::new(
                        [(0.0, a), (1.0, b)],
                        density_color(0.1 + 0.8 * (q as f64 + 0.5) / 40.0).filled(),
                    )
                }))?;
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
    let mut figures: Vec<(String, String, String)> = vec![
        ("cases.svg".into(), per_case(s).map_err(|e| fail("cases.svg", e))?, "Each case's success probability, wind speed at 90 % success, and median energy and tracking error of its completed missions, with 95 % intervals; cases below the success threshold in grey.".into()),
        ("paired.svg".into(), paired(s).map_err(|e| fail("paired.svg", e))?, "B against A for each declared contrast (the Contrasts section's verdicts): success over all pairs by the difference of the two proportions, energy and tracking over the pairs in which both completed by the median paired difference (Hodges-Lehmann), each with the 95 % interval its verdict rests on.".to_string()),
    ];
    if let Some(q) = study.axes.iter().position(|a| a.path == "control.q") {
        figures.push((
            "pareto.svg".into(),
            pareto(s, q).map_err(|e| fail("pareto.svg", e))?,
            format!("Median energy against median tracking error across q, one line per value of the other axes; only cases with success of at least {:.0} % are joined and can be ringed as non-dominated.", 100.0 * s.success_threshold),
        ));
    }
    for (i, a) in study.axes.iter().enumerate() {
        let numeric = a
            .levels
            .iter()
            .all(|l| l.1.as_float().is_some() || l.1.as_integer().is_some());
        if numeric && a.levels.len() >= 2 {
            let file = format!("axis-{}.svg", crate::study::file::folder(&a.name));
            figures.push((
                file.clone(),
                along_axis(study, s, i).map_err(|e| fail(&file, e))?,
                format!("Success, wind speed at 90 % success and median energy against {}, with 95 % intervals.", a.name),
            ));
        }
    }
    if study.axes.len() >= 2 {
        figures.push((
            "heatmap.svg".into(),
            heatmap(study, s).map_err(|e| fail("heatmap.svg", e))?,
            format!(
                "Success (95 % Wilson interval), the highest mean wind at 90 % success and the median energy of completed missions (95 % bootstrap intervals) by {} and {}{}; one colour scale per quantity across the panels; a wind limit the case does not establish is written in words and not coloured: a lowest wind where success rises with wind (\"from\"), a bound where the limit lies beyond the sampled winds (\"> 9.2, a bound\": the limit is higher still; \"<\" lower still), the range at 90 % holding the most trajectories where success rises and falls (\"2.3..8.3 +1, not monotone\": and one range more, in m/s), \"never 90 %\" where the fitted success stays below it.",
                study.axes[0].name,
                study.axes[1].name,
                if study.axes.len() > 2 {
                    format!(
                        ", one row of panels per {}",
                        study.axes[2..].iter().map(|a| a.name.as_str()).collect::<Vec<_>>().join(" and ")
                    )
                } else {
                    String::new()
                }
            ),
        ));
    }
    for (name, text, _) in &figures {
        write_atomic(&out.join(name), text.as_bytes())?;
    }
    let mut h = String::from("<!DOCTYPE html>\n<html xmlns=\"http://www.w3.org/1999/xhtml\" lang=\"en\">\n<head>\n<meta charset=\"utf-8\"/>\n");
    h += &format!("<title>skysail study: {}</title>\n", escape(&s.study));
    h += "<style>body{font-family:sans-serif;max-width:1250px;margin:2em auto;padding:0 1em;color:#222}table{border-collapse:collapse;margin:1em 0;font-size:0.85em}td,th{border:1px solid #bbb;padding:0.2em 0.5em;text-align:right}th{background:#eef}td.l,th.l{text-align:left}tr.below td{color:#888}figure img{max-width:100%;border:1px solid #ddd}figcaption{color:#555}</style>\n</head>\n<body>\n";
    h += &format!("<h1>Study: {}</h1>\n<p>{}</p>\n{}<p>Baseline case: <a href=\"cases/{b}/index.html\">{b}</a>. Every case uses the same seed (common random numbers). Energy and tracking are summarised over each case's completed missions and compared over pairs in which both trajectories completed; cases whose success is below {:.0} % are greyed and kept out of the trade-off.</p>\n", escape(&s.study), escape(&s.description), rollup_html(s), 100.0 * s.success_threshold, b = escape(&s.baseline));
    h += "<table>\n<thead><tr><th class=\"l\">case</th>";
    for a in &s.axes {
        h += &format!("<th>{}</th>", escape(a));
    }
    h += "<th>success (95 % CI)</th><th>90 % success up to (m/s)</th><th>completed</th><th>median energy (kJ, 95 % CI)</th><th>median RMS (m, 95 % CI)</th><th>success vs baseline: mean paired difference (points, 95 % CI)</th><th>energy vs baseline: median paired difference (kJ, Hodges-Lehmann, signed-rank 95 % CI; pairs higher / lower)</th><th>RMS vs baseline: median paired difference (m, Hodges-Lehmann, signed-rank 95 % CI; pairs higher / lower)</th></tr></thead>\n<tbody>\n";
    let diff = |c: &CaseSummary, m: &str, k: f64| {
        if let Some(why) = &c.vs_baseline_unpaired_because {
            // Not pairs: no paired difference to give.
            return if m == "success" {
                escape(&format!("not paired: {why}"))
            } else {
                "not paired".to_string()
            };
        }
        c.vs_baseline
            .iter()
            .find(|d| d.metric == m)
            .map(|d| {
                if m == "success" {
                    format!(
                        "{} [{} .. {}] ({} pairs)",
                        number(d.mean * k),
                        number(d.paired_ci95[0] * k),
                        number(d.paired_ci95[1] * k),
                        d.pairs
                    )
                } else {
                    format!(
                        "{} [{} .. {}] ({} pairs; {:.0} % / {:.0} %)",
                        number(d.median * k),
                        number(d.median_ci95[0] * k),
                        number(d.median_ci95[1] * k),
                        d.pairs,
                        100.0 * d.case_higher,
                        100.0 * d.case_lower
                    )
                }
            })
            .unwrap_or_default()
    };
    for c in &s.cases {
        h += &format!(
            "<tr class=\"{}\" id=\"case-{n}\"><td class=\"l\"><a href=\"cases/{n}/index.html\">{n}</a></td>",
            if c.above_threshold { "ok" } else { "below" },
            n = escape(&c.name)
        );
        for l in &c.levels {
            h += &format!("<td>{}</td>", escape(&l.1));
        }
        let limit = c.wind_limit_mps.cell();
        h += &format!(
            "<td>{} % [{} .. {}]</td><td>{}</td><td>{} of {}</td><td>{} [{} .. {}]</td><td>{} [{} .. {}]</td><td>{}</td><td>{}</td><td>{}</td></tr>\n",
            number(100.0 * c.success.p),
            number(100.0 * c.success.ci95[0]),
            number(100.0 * c.success.ci95[1]),
            escape(&limit),
            c.outcomes.completed,
            c.trajectories,
            number(c.energy_j.p50 / 1e3),
            number(c.energy_j.p50_ci95[0] / 1e3),
            number(c.energy_j.p50_ci95[1] / 1e3),
            number(c.rms_cross_track_m.p50),
            number(c.rms_cross_track_m.p50_ci95[0]),
            number(c.rms_cross_track_m.p50_ci95[1]),
            escape(&diff(c, "success", 100.0)),
            escape(&diff(c, "energy_j", 1e-3)),
            escape(&diff(c, "rms_cross_track_m", 1.0)),
        );
    }
    h += "</tbody>\n</table>\n<p>Data: <a href=\"cases.csv\">cases.csv</a>, <a href=\"study.json\">study.json</a>.</p>\n";
    let verdicts: Vec<(&CaseSummary, &crate::summary::gates::Verdict)> = s
        .cases
        .iter()
        .flat_map(|c| c.gates.iter().map(move |v| (c, v)))
        .collect();
    if !verdicts.is_empty() {
        let failed = verdicts.iter().filter(|(_, v)| !v.pass).count();
        h += &format!(
            "<h2>Requirements</h2>\n<p id=\"gates\" data-failed=\"{failed}\">{}</p>\n<table>\n<thead><tr><th>case</th><th>requirement</th><th>measured</th><th>verdict</th></tr></thead>\n<tbody>\n",
            if failed == 0 {
                format!("All {} requirements passed.", verdicts.len())
            } else {
                format!("{failed} of {} requirements failed.", verdicts.len())
            }
        );
        for (c, v) in verdicts {
            h += &format!(
                "<tr><td>{}</td><td><code>{}</code></td><td>{}</td><td>{}</td></tr>\n",
                escape(&c.name),
                escape(&v.gate),
                v.value.map_or("undefined".into(), number),
                if v.pass {
                    "passed"
                } else {
                    "<strong>failed</strong>"
                }
            );
        }
        h += "</tbody>\n</table>\n";
    }
    for (name, _, caption) in &figures {
        h += &format!(
            "<figure><img src=\"{name}\" alt=\"{c}\"/><figcaption>{c}</figcaption></figure>\n",
            c = escape(caption)
        );
    }
    if !s.contrasts.is_empty() {
        h += "<h2>Contrasts</h2>\n<p>B against A, paired where the two share random numbers; each difference with its 95 % interval (<code>study.json</code> has every one).</p>\n<ul id=\"contrasts\">\n";
        for c in &s.contrasts {
            h += &format!(
                "<li><b>{}</b>: {}</li>\n",
                escape(&c.label),
                escape(&c.contrast.verdict)
            );
        }
        h += "</ul>\n";
    }
    let p = &s.provenance;
    h += "<h2>Provenance</h2>\n<table>\n";
    for (k, v) in [
        ("skysail version", p.skysail_version.clone()),
        (
            "git commit",
            p.git_commit.clone().unwrap_or_else(|| "unknown".into()),
        ),
        ("engines", p.engines.join("; ")),
        ("seed", p.seed.to_string()),
        ("trajectories per case", p.trajectories_per_case.to_string()),
        ("cases", s.cases.len().to_string()),
        ("study file", study.file.display().to_string()),
        ("command line", p.command_line.clone()),
    ] {
        h += &format!(
            "<tr><th class=\"l\">{k}</th><td class=\"l\">{}</td></tr>\n",
            escape(&v)
        );
    }
    h += "</table>\n</body>\n</html>\n";
    write_atomic(&out.join("index.html"), h.as_bytes())
}
