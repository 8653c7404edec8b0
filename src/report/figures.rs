//! SVG figures of a run (plotters' SVG backend: text as SVG text, no fonts
//! or system libraries needed). Each function returns one complete SVG.

use super::data::{RunData, Status};
use super::summary::SpeedDistribution;
use crate::model::flight::FlightResult;
use crate::stats::Metric;
use plotters::prelude::*;

/// Result of drawing: plotters' errors boxed.
pub type Plot<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

const W: u32 = 960;
/// Font family of all figure text (rendered by the viewer).
pub const FONT: &str = "sans-serif";
pub const BLUE: RGBColor = RGBColor(31, 119, 180);
pub const ORANGE: RGBColor = RGBColor(230, 120, 20);
pub const GREEN: RGBColor = RGBColor(44, 160, 44);
pub const RED_: RGBColor = RGBColor(214, 39, 40);
pub const PURPLE: RGBColor = RGBColor(148, 103, 189);
const GREY: RGBColor = RGBColor(120, 120, 120);

/// Draws the series legend of `chart` in the house style.
pub fn legend<'a, DB: DrawingBackend + 'a, CT: plotters::coord::CoordTranslate>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
    size: u32,
) -> Plot
where
    DB::ErrorType: 'static,
{
    chart
        .configure_series_labels()
        .position(position)
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font((FONT, size))
        .draw()?;
    Ok(())
}

/// Draws one SVG of `width` x `height` px with `draw` and returns its text.
pub fn svg(
    width: u32,
    height: u32,
    draw: impl FnOnce(DrawingArea<SVGBackend, plotters::coord::Shift>) -> Plot,
) -> Plot<String> {
    let mut out = String::new();
    {
        let root = SVGBackend::with_string(&mut out, (width, height)).into_drawing_area();
        root.fill(&WHITE)?;
        draw(root.clone())?;
        root.present()?;
    }
    Ok(out)
}

fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    let (lo, hi) = if lo.is_finite() && hi.is_finite() {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    let span = (hi - lo).abs().max(1e-9);
    (lo - frac * span, hi + frac * span)
}

/// The range of the finite `values`, widened by `frac` of its width on
/// each side; (0, 1) when there are none.
pub fn span(values: impl IntoIterator<Item = f64>, frac: f64) -> (f64, f64) {
    let v = finite(values);
    if v.is_empty() {
        return (0.0, 1.0);
    }
    padded(
        v.iter().cloned().fold(f64::MAX, f64::min),
        v.iter().cloned().fold(f64::MIN, f64::max),
        frac,
    )
}

fn finite(v: impl IntoIterator<Item = f64>) -> Vec<f64> {
    v.into_iter().filter(|x| x.is_finite()).collect()
}

fn ok_results(d: &RunData) -> Vec<&FlightResult> {
    d.results.iter().filter(|r| !r.diverged).collect()
}

/// Flown tracks over the planned path and its corridor, equal aspect.
/// `overview` frames every track; otherwise the view is the path with a
/// margin of a quarter of its extent, and tracks leaving it are clipped.
pub fn tracks(d: &RunData, overview: bool) -> Plot<String> {
    let path = &d.summary.path_m;
    let half = d.summary.corridor_half_width_m;
    let mut xs: Vec<f64> = path.iter().map(|p| p[0]).collect();
    let mut ys: Vec<f64> = path.iter().map(|p| p[1]).collect();
    if overview {
        for t in &d.tracks {
            xs.extend(t.points_m.iter().map(|p| p.0));
            ys.extend(t.points_m.iter().map(|p| p.1));
        }
    } else {
        let extent = (xs.iter().cloned().fold(f64::MIN, f64::max)
            - xs.iter().cloned().fold(f64::MAX, f64::min))
        .max(
            ys.iter().cloned().fold(f64::MIN, f64::max)
                - ys.iter().cloned().fold(f64::MAX, f64::min),
        );
        let m = 0.25 * extent + 2.0 * half;
        let (xa, xb) = (
            xs.iter().cloned().fold(f64::MAX, f64::min) - m,
            xs.iter().cloned().fold(f64::MIN, f64::max) + m,
        );
        let (ya, yb) = (
            ys.iter().cloned().fold(f64::MAX, f64::min) - m,
            ys.iter().cloned().fold(f64::MIN, f64::max) + m,
        );
        xs.extend([xa, xb]);
        ys.extend([ya, yb]);
    }
    let (x0, x1) = padded(
        xs.iter().cloned().fold(f64::MAX, f64::min) - half,
        xs.iter().cloned().fold(f64::MIN, f64::max) + half,
        0.04,
    );
    let (y0, y1) = padded(
        ys.iter().cloned().fold(f64::MAX, f64::min) - half,
        ys.iter().cloned().fold(f64::MIN, f64::max) + half,
        0.04,
    );
    // Room above the path for the legend.
    let y1 = y1 + 0.3 * (y1 - y0);
    // Plot area of W - 110 px; choose the height for equal aspect, then widen
    // the short range so one metre is the same length on both axes.
    let plot_w = (W - 110) as f64;
    let aspect = (y1 - y0) / (x1 - x0);
    let plot_h = (plot_w * aspect).clamp(260.0, 900.0);
    let (mut x0, mut x1, mut y0, mut y1) = (x0, x1, y0, y1);
    let scale = ((x1 - x0) / plot_w).max((y1 - y0) / plot_h);
    let (cx, cy) = (0.5 * (x0 + x1), 0.5 * (y0 + y1));
    x0 = cx - 0.5 * scale * plot_w;
    x1 = cx + 0.5 * scale * plot_w;
    y0 = cy - 0.5 * scale * plot_h;
    y1 = cy + 0.5 * scale * plot_h;
    let height = plot_h as u32 + 120;
    let counts = |s: Status| d.tracks.iter().filter(|t| t.status == s).count();
    svg(W, height, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Flown tracks{}: {} of {} trajectories (the first {} and failures)",
                    if overview {
                        ", overview"
                    } else {
                        " over the path"
                    },
                    d.tracks.len(),
                    d.summary.trajectories,
                    super::TRACK_SAMPLE.min(d.summary.trajectories)
                ),
                (FONT, 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(x0..x1, y0..y1)?;
        chart
            .configure_mesh()
            .x_desc("x, east (m)")
            .y_desc("y, north (m)")
            .light_line_style(WHITE.mix(0.0))
            .draw()?;
        // Corridor: one band per segment.
        chart
            .draw_series(path.windows(2).map(|w| {
                let (dx, dy) = (w[1][0] - w[0][0], w[1][1] - w[0][1]);
                let len = (dx * dx + dy * dy).sqrt().max(1e-9);
                let (nx, ny) = (-dy / len * half, dx / len * half);
                Polygon::new(
                    vec![
                        (w[0][0] + nx, w[0][1] + ny),
                        (w[1][0] + nx, w[1][1] + ny),
                        (w[1][0] - nx, w[1][1] - ny),
                        (w[0][0] - nx, w[0][1] - ny),
                    ],
                    GREEN.mix(0.15).filled(),
                )
            }))?
            .label(format!("corridor (+-{half} m)"))
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], GREEN.mix(0.3).filled())
            });
        for (status, color, width) in [
            (Status::Completed, BLUE.mix(0.55), 1),
            (Status::Incomplete, ORANGE.mix(0.9), 2),
            (Status::Diverged, RED_.mix(0.9), 2),
        ] {
            let mut first = true;
            for t in d.tracks.iter().filter(|t| t.status == status) {
                // Pieces inside the view: a track that leaves it is broken
                // there rather than drawn along the frame.
                let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
                let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                for p in &t.points_m {
                    if inside(p) {
                        pieces.last_mut().expect("one piece").push(*p);
                    } else if !pieces.last().expect("one piece").is_empty() {
                        pieces.push(Vec::new());
                    }
                }
                pieces.retain(|piece| piece.len() > 1);
                let Some(first_piece) = pieces.first() else {
                    continue;
                };
                let s = chart.draw_series(LineSeries::new(
                    first_piece.iter().cloned(),
                    color.stroke_width(width),
                ))?;
                if first {
                    s.label(format!("{} ({})", status.name(), counts(status)))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                    first = false;
                }
                for piece in &pieces[1..] {
                    chart.draw_series(LineSeries::new(
                        piece.iter().cloned(),
                        color.stroke_width(width),
                    ))?;
                }
            }
        }
        chart
            .draw_series(LineSeries::new(
                path.iter().map(|p| (p[0], p[1])),
                BLACK.stroke_width(2),
            ))?
            .label("planned path")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        if let (Some(a), Some(b)) = (path.first(), path.last()) {
            chart
                .draw_series([Circle::new((a[0], a[1]), 7, GREEN.filled())])?
                .label("start")
                .legend(|(x, y)| Circle::new((x + 10, y), 5, GREEN.filled()));
            chart
                .draw_series([TriangleMarker::new((b[0], b[1]), 9, BLACK.filled())])?
                .label("end")
                .legend(|(x, y)| TriangleMarker::new((x + 10, y), 6, BLACK.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
        Ok(())
    })
}

/// Histogram with the empirical CDF and mean, P50, P95, P99 marked.
pub fn distribution(
    values: &[f64],
    metric: &Metric,
    scale: f64,
    title: &str,
    unit: &str,
) -> Plot<String> {
    let v: Vec<f64> = finite(values.iter().map(|x| x * scale));
    let mut sorted = v.clone();
    sorted.sort_by(f64::total_cmp);
    let (lo, hi) = padded(
        *sorted.first().unwrap_or(&0.0),
        *sorted.last().unwrap_or(&1.0),
        0.03,
    );
    let bins = 30usize;
    let width = (hi - lo) / bins as f64;
    let mut counts = vec![0usize; bins];
    for x in &v {
        counts[(((x - lo) / width) as usize).min(bins - 1)] += 1;
    }
    let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.12 + 1.0;
    svg(W, 520, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(format!("{title}: {} trajectories", v.len()), (FONT, 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .right_y_label_area_size(60)
            .build_cartesian_2d(lo..hi, 0.0..top)?
            .set_secondary_coord(lo..hi, 0.0..1.0);
        chart
            .configure_mesh()
            .x_desc(format!("{title} ({unit})"))
            .y_desc("trajectories per bin")
            .draw()?;
        chart
            .configure_secondary_axes()
            .y_desc("empirical CDF")
            .draw()?;
        chart
            .draw_series(counts.iter().enumerate().map(|(i, &c)| {
                let x = lo + i as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, c as f64)], BLUE.mix(0.45).filled())
            }))?
            .label("histogram")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.45).filled())
            });
        let n = sorted.len().max(1) as f64;
        chart
            .draw_secondary_series(LineSeries::new(
                sorted
                    .iter()
                    .enumerate()
                    .map(|(i, &x)| (x, (i + 1) as f64 / n)),
                BLACK.stroke_width(2),
            ))?
            .label("empirical CDF")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        for (name, value, color) in [
            ("mean", metric.mean * scale, GREEN),
            ("P50", metric.p50 * scale, PURPLE),
            ("P95", metric.p95 * scale, ORANGE),
            ("P99", metric.p99 * scale, RED_),
        ] {
            if value.is_finite() {
                chart
                    .draw_series(DashedLineSeries::new(
                        vec![(value, 0.0), (value, top)],
                        8,
                        4,
                        color.stroke_width(2),
                    ))?
                    .label(format!("{name} {} {unit}", super::html::number(value)))
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
        }
        legend(&mut chart, SeriesLabelPosition::MiddleRight, 14)?;
        Ok(())
    })
}

/// Electrical energy against RMS cross-track error, one point per trajectory.
pub fn tradeoff(d: &RunData) -> Plot<String> {
    let ok = ok_results(d);
    // Log axes: a few strong-wind trajectories sit orders of magnitude away.
    let xs = finite(ok.iter().map(|r| r.rms_cross_track_m).filter(|x| *x > 0.0));
    let ys = finite(ok.iter().map(|r| r.energy_j / 1e3).filter(|y| *y > 0.0));
    let range = |v: &[f64]| {
        let lo = v.iter().cloned().fold(f64::MAX, f64::min);
        let hi = v.iter().cloned().fold(f64::MIN, f64::max);
        if lo.is_finite() && hi.is_finite() && lo < hi {
            (lo / 1.2, hi * 1.2)
        } else {
            (0.1, 10.0)
        }
    };
    let (x0, x1) = range(&xs);
    let (y0, y1) = range(&ys);
    svg(W, 560, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Energy against tracking error (control mode {}, q = {} m^2/W)",
                    d.summary.control_mode, d.summary.q
                ),
                (FONT, 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d((x0..x1).log_scale(), (y0..y1).log_scale())?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_desc("RMS cross-track error (m, log scale)")
            .y_desc("electrical energy (kJ, log scale)")
            .draw()?;
        for (completed, color, label) in [(true, BLUE, "completed"), (false, ORANGE, "incomplete")]
        {
            let pts: Vec<(f64, f64)> = ok
                .iter()
                .filter(|r| r.completed == completed)
                .map(|r| (r.rms_cross_track_m, r.energy_j / 1e3))
                .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
                .collect();
            let n = pts.len();
            chart
                .draw_series(
                    pts.into_iter()
                        .map(|p| Circle::new(p, 3, color.mix(0.6).filled())),
                )?
                .label(format!("{label} ({n})"))
                .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
        Ok(())
    })
}

fn fraction_histogram(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    values: &[f64],
    title: &str,
    color: RGBColor,
) -> Plot {
    let bins = 20usize;
    let mut counts = vec![0usize; bins];
    for &x in values {
        counts[((x.clamp(0.0, 1.0) * bins as f64) as usize).min(bins - 1)] += 1;
    }
    let top = *counts.iter().max().unwrap_or(&1) as f64 * 1.1 + 1.0;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(60)
        .build_cartesian_2d(0.0..100.0, 0.0..top)?;
    chart
        .configure_mesh()
        .x_desc("percent")
        .y_desc("trajectories")
        .draw()?;
    chart.draw_series(counts.iter().enumerate().map(|(i, &c)| {
        let x = i as f64 * 100.0 / bins as f64;
        Rectangle::new(
            [(x, 0.0), (x + 100.0 / bins as f64, c as f64)],
            color.mix(0.55).filled(),
        )
    }))?;
    Ok(())
}

/// Time within the corridor and path completion.
pub fn corridor(d: &RunData) -> Plot<String> {
    let ok = ok_results(d);
    let s = &d.summary;
    svg(W, 480, |root| {
        let root = root.titled(
            &format!(
                "Corridor and completion: {} completed, {} incomplete, {} diverged of {}",
                s.completed,
                s.trajectories as usize - s.completed - s.diverged,
                s.diverged,
                s.trajectories
            ),
            (FONT, 20),
        )?;
        let (left, right) = root.split_horizontally(W / 2);
        let corridor: Vec<f64> = ok.iter().map(|r| r.time_in_corridor_frac).collect();
        let progress: Vec<f64> = ok.iter().map(|r| r.progress_frac).collect();
        fraction_histogram(&left, &corridor, "time inside the corridor", GREEN)?;
        fraction_histogram(&right, &progress, "progress along the path", BLUE)?;
        Ok(())
    })
}

/// Wind rose of the per-trajectory mean wind: from-direction, speed bins.
pub fn wind_rose(d: &RunData) -> Plot<String> {
    let sectors = 16usize;
    let edges = [0.0, 2.0, 4.0, 6.0, 8.0, f64::INFINITY];
    let colors = [
        RGBColor(198, 219, 239),
        RGBColor(107, 174, 214),
        RGBColor(33, 113, 181),
        RGBColor(8, 69, 148),
        RGBColor(8, 48, 107),
    ];
    let n = d.results.len().max(1) as f64;
    let mut freq = vec![[0.0f64; 5]; sectors];
    for r in &d.results {
        let s = (((r.mean_wind_from_deg.rem_euclid(360.0) + 180.0 / sectors as f64)
            / (360.0 / sectors as f64)) as usize)
            % sectors;
        let b = edges
            .windows(2)
            .position(|e| r.mean_wind_speed_mps < e[1])
            .unwrap_or(4);
        freq[s][b] += 100.0 / n;
    }
    let rmax = freq
        .iter()
        .map(|f| f.iter().sum::<f64>())
        .fold(1.0, f64::max)
        * 1.15;
    let point = |bearing_deg: f64, r: f64| {
        let a = bearing_deg.to_radians();
        (r * a.sin(), r * a.cos())
    };
    svg(720, 720, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                "Wind rose: per-trajectory mean wind (from-direction)",
                (FONT, 20),
            )
            .margin(20)
            .build_cartesian_2d(-rmax..rmax, -rmax..rmax)?;
        // Rings every 5 % (or so) of trajectories.
        let step = ((rmax / 4.0).ceil()).max(1.0);
        let mut ring = step;
        while ring < rmax {
            chart.draw_series(LineSeries::new(
                (0..=72).map(|i| point(i as f64 * 5.0, ring)),
                GREY.mix(0.5),
            ))?;
            chart.draw_series([Text::new(
                format!("{ring:.0} %"),
                point(20.0, ring),
                (FONT, 13).into_font().color(&GREY),
            )])?;
            ring += step;
        }
        for (label, bearing) in [("N", 0.0), ("E", 90.0), ("S", 180.0), ("W", 270.0)] {
            let (x, y) = point(bearing, rmax * 0.93);
            chart.draw_series([Text::new(
                label,
                (x - 0.02 * rmax, y + 0.02 * rmax),
                (FONT, 18),
            )])?;
            chart.draw_series(LineSeries::new(
                [(0.0, 0.0), point(bearing, rmax * 0.86)],
                GREY.mix(0.4),
            ))?;
        }
        let width = 360.0 / sectors as f64;
        for b in 0..5 {
            let color = colors[b];
            let series = chart.draw_series((0..sectors).filter_map(|s| {
                let inner: f64 = freq[s][..b].iter().sum();
                let outer = inner + freq[s][b];
                if freq[s][b] <= 0.0 {
                    return None;
                }
                let c = s as f64 * width;
                let (a0, a1) = (c - 0.45 * width, c + 0.45 * width);
                let mut pts: Vec<(f64, f64)> = (0..=8)
                    .map(|i| point(a0 + (a1 - a0) * i as f64 / 8.0, outer))
                    .collect();
                pts.extend(
                    (0..=8)
                        .rev()
                        .map(|i| point(a0 + (a1 - a0) * i as f64 / 8.0, inner)),
                );
                Some(Polygon::new(pts, color.filled()))
            }))?;
            let label = if edges[b + 1].is_finite() {
                format!("{}-{} m/s", edges[b], edges[b + 1])
            } else {
                format!("> {} m/s", edges[b])
            };
            series.label(label).legend(move |(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.filled())
            });
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 14)?;
        Ok(())
    })
}

/// Histogram of the per-trajectory mean speed with the climate's density.
pub fn wind_speed(d: &RunData) -> Plot<String> {
    let v: Vec<f64> = finite(d.results.iter().map(|r| r.mean_wind_speed_mps));
    let hi = v.iter().cloned().fold(1.0, f64::max) * 1.05;
    let bins = 30usize;
    let width = hi / bins as f64;
    let mut density = vec![0.0f64; bins];
    for x in &v {
        density[((x / width) as usize).min(bins - 1)] += 1.0 / (v.len().max(1) as f64 * width);
    }
    let pdf = |u: f64| match d.summary.wind_speed {
        SpeedDistribution::Weibull { k, c_mps } => {
            k / c_mps * (u / c_mps).powf(k - 1.0) * (-(u / c_mps).powf(k)).exp()
        }
        SpeedDistribution::Fixed { .. } => 0.0,
    };
    let curve: Vec<(f64, f64)> = (1..=300)
        .map(|i| i as f64 * hi / 300.0)
        .map(|u| (u, pdf(u)))
        .filter(|p| p.1.is_finite())
        .collect();
    let top = density
        .iter()
        .cloned()
        .chain(curve.iter().map(|p| p.1))
        .fold(0.01, f64::max)
        * 1.15;
    svg(W, 480, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Per-trajectory mean wind speed: {} trajectories", v.len()),
                (FONT, 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..hi, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("mean wind speed (m/s)")
            .y_desc("probability density (s/m)")
            .draw()?;
        chart
            .draw_series(density.iter().enumerate().map(|(i, &c)| {
                let x = i as f64 * width;
                Rectangle::new([(x, 0.0), (x + width, c)], BLUE.mix(0.45).filled())
            }))?
            .label("sampled")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.45).filled())
            });
        match d.summary.wind_speed {
            SpeedDistribution::Weibull { k, c_mps } => {
                chart
                    .draw_series(LineSeries::new(curve, RED_.stroke_width(2)))?
                    .label(format!("climate: Weibull k = {k:.2}, c = {c_mps:.2} m/s"))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], RED_.stroke_width(2))
                    });
            }
            SpeedDistribution::Fixed { speed_mps } => {
                chart
                    .draw_series(LineSeries::new(
                        vec![(speed_mps, 0.0), (speed_mps, top)],
                        RED_.stroke_width(2),
                    ))?
                    .label(format!("climate: fixed {speed_mps} m/s"))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], RED_.stroke_width(2))
                    });
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 14)?;
        Ok(())
    })
}

fn running(values: &[f64]) -> Vec<(f64, f64, f64)> {
    // (n, mean, half-width of the 95 % interval), Welford's update.
    let (mut mean, mut m2) = (0.0, 0.0);
    let mut out = Vec::with_capacity(values.len());
    for (i, &x) in values.iter().enumerate() {
        let n = (i + 1) as f64;
        let delta = x - mean;
        mean += delta / n;
        m2 += delta * (x - mean);
        let half = if i > 0 {
            1.96 * (m2 / (n - 1.0)).sqrt() / n.sqrt()
        } else {
            0.0
        };
        out.push((n, mean, half));
    }
    out
}

fn convergence_panel(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    values: &[f64],
    title: &str,
    unit: &str,
    color: RGBColor,
) -> Plot {
    let r = running(values);
    let skip = (r.len() / 50).max(2).min(r.len().saturating_sub(1));
    let shown = &r[skip.min(r.len())..];
    let lo = shown.iter().map(|p| p.1 - p.2).fold(f64::MAX, f64::min);
    let hi = shown.iter().map(|p| p.1 + p.2).fold(f64::MIN, f64::max);
    let (lo, hi) = padded(lo, hi, 0.08);
    let nmax = r.len().max(2) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(title, (FONT, 17))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(1.0..nmax, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("trajectories")
        .y_desc(format!("{title} ({unit})"))
        .draw()?;
    let mut band: Vec<(f64, f64)> = shown.iter().map(|p| (p.0, p.1 + p.2)).collect();
    band.extend(shown.iter().rev().map(|p| (p.0, p.1 - p.2)));
    chart
        .draw_series([Polygon::new(band, color.mix(0.2).filled())])?
        .label("95 % interval")
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.3).filled())
        });
    chart
        .draw_series(LineSeries::new(
            shown.iter().map(|p| (p.0, p.1)),
            color.stroke_width(2),
        ))?
        .label("running mean")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    Ok(())
}

/// Running mean of energy and RMS error with the 95 % interval.
pub fn convergence(d: &RunData) -> Plot<String> {
    let ok = ok_results(d);
    let energy: Vec<f64> = ok.iter().map(|r| r.energy_j / 1e3).collect();
    let rms: Vec<f64> = ok.iter().map(|r| r.rms_cross_track_m).collect();
    svg(W, 500, |root| {
        let root = root.titled("Convergence of the Monte Carlo means", (FONT, 20))?;
        let (left, right) = root.split_horizontally(W / 2);
        convergence_panel(&left, &energy, "mean electrical energy", "kJ", BLUE)?;
        convergence_panel(&right, &rms, "mean RMS cross-track error", "m", ORANGE)?;
        Ok(())
    })
}

/// One trace: cross-track error, sail angle, engine thrusts and wind against time.
pub fn trace(id: u32, rows: &[crate::model::flight::TraceRow]) -> Plot<String> {
    let t1 = rows.last().map_or(1.0, |r| r.t_s).max(1e-3);
    type Get = fn(&crate::model::flight::TraceRow) -> f64;
    type Panel<'a> = (&'a str, &'a str, Vec<(&'a str, Get, RGBColor)>);
    let panels: [Panel; 4] = [
        (
            "cross-track error",
            "m",
            vec![("cross-track", |r| r.cross_track_m, BLUE)],
        ),
        ("sail angle", "deg", vec![("sail", |r| r.sail_deg, PURPLE)]),
        (
            "engine thrust",
            "N",
            vec![
                ("F1 (left)", |r| r.f1_n, GREEN),
                ("F2 (right)", |r| r.f2_n, RED_),
            ],
        ),
        (
            "wind speed",
            "m/s",
            vec![(
                "wind",
                |r| (r.wind_x_mps.powi(2) + r.wind_y_mps.powi(2)).sqrt(),
                GREY,
            )],
        ),
    ];
    let stride = (rows.len() / 2000).max(1);
    svg(W, 900, |root| {
        let root = root.titled(&format!("Trace of trajectory {id}"), (FONT, 20))?;
        let areas = root.split_evenly((4, 1));
        for (area, (title, unit, series)) in areas.iter().zip(panels.iter()) {
            let vals: Vec<f64> = series
                .iter()
                .flat_map(|s| rows.iter().map(s.1))
                .filter(|v| v.is_finite())
                .collect();
            let (lo, hi) = span(vals.iter().cloned(), 0.08);
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(35)
                .y_label_area_size(70)
                .build_cartesian_2d(0.0..t1, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("time (s)")
                .y_desc(format!("{title} ({unit})"))
                .draw()?;
            for &(label, get, color) in series {
                chart
                    .draw_series(LineSeries::new(
                        rows.iter().step_by(stride).map(|r| (r.t_s, get(r))),
                        color.stroke_width(1),
                    ))?
                    .label(label)
                    .legend(move |(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                    });
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        }
        Ok(())
    })
}

/// The aerodynamic table: P1, P2, M_P against hull angle for a few sail
/// angles and speeds, with the filled region of an imported table shaded.
pub fn table(t: &crate::model::aero::AeroTable<f64>) -> Plot<String> {
    let lookup = t.lookup_at_density(t.rho_ref_kg_m3);
    let gmax = t.gamma.end();
    let speeds = [5.0f64.clamp(t.speed.start, t.speed.end()), t.speed.end()];
    let gammas = [-gmax, 0.0, gmax];
    let colors = [BLUE, BLACK, RED_];
    let betas: Vec<f64> = (0..=720).map(|i| -180.0 + i as f64 * 0.5).collect();
    let names = [
        "P1, along the flow (N)",
        "P2, left of the flow (N)",
        "M_P, yaw moment (N m)",
    ];
    svg(W, 1000, |root| {
        let root = root.titled(
            &format!(
                "Aerodynamic table at rho_ref = {} kg/m^3 (filled cells shaded)",
                t.rho_ref_kg_m3
            ),
            (FONT, 20),
        )?;
        let areas = root.split_evenly((3, 1));
        for (k, area) in areas.iter().enumerate() {
            let mut vals = Vec::new();
            for &v in &speeds {
                for &g in &gammas {
                    vals.extend(
                        betas
                            .iter()
                            .map(|b| lookup.table_lookup(b.to_radians(), g, v)[k]),
                    );
                }
            }
            let (lo, hi) = span(vals.iter().cloned(), 0.05);
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(75)
                .build_cartesian_2d(-180.0..180.0, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("hull angle beta_a (deg)")
                .y_desc(names[k])
                .draw()?;
            // Shade hull-angle cells that were filled or clamped at zero sail angle.
            let ig = t.gamma.index_of(0.0).unwrap_or(t.gamma.n / 2);
            chart.draw_series(
                (0..t.beta.n - 1)
                    .filter(|&ib| t.cell(ib, ig, 0)[3] > 0.0)
                    .map(|ib| {
                        Rectangle::new(
                            [
                                (t.beta.value(ib).to_degrees(), lo),
                                (t.beta.value(ib + 1).to_degrees(), hi),
                            ],
                            GREY.mix(0.15).filled(),
                        )
                    }),
            )?;
            for (si, &v) in speeds.iter().enumerate() {
                for (gi, &g) in gammas.iter().enumerate() {
                    let color = colors[gi];
                    let pts: Vec<(f64, f64)> = betas
                        .iter()
                        .map(|b| (*b, lookup.table_lookup(b.to_radians(), g, v)[k]))
                        .collect();
                    let label = format!("sail {:+.0} deg, {v} m/s", g.to_degrees());
                    if si == 0 {
                        chart
                            .draw_series(LineSeries::new(pts, color.stroke_width(2)))?
                            .label(label)
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                            });
                    } else {
                        chart
                            .draw_series(DashedLineSeries::new(pts, 6, 4, color.stroke_width(1)))?
                            .label(label)
                            .legend(move |(x, y)| {
                                PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(1))
                            });
                    }
                }
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        }
        Ok(())
    })
}
