//! SVG figures of a run (plotters' SVG backend: text as SVG text, no fonts
//! or system libraries needed). Each function returns one complete SVG.

use super::data::RunData;
use super::summary::SpeedDistribution;
use crate::model::flight::{FlightResult, Outcome};
use crate::stats::binomial::wilson;
use crate::stats::{percentile, Metric};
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
pub const GREY: RGBColor = RGBColor(120, 120, 120);

/// Points kept of a curve with one point per trajectory, so that no figure
/// grows with the trajectory count.
const CURVE_POINTS: usize = 600;

/// Points drawn of one flown track (one a second is written to tracks.csv).
const TRACK_POINTS: usize = 1500;

/// The colour of each outcome, in every figure.
pub fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Completed => BLUE,
        Outcome::TimedOut => ORANGE,
        Outcome::BlownOff => RED_,
        Outcome::Numerical => PURPLE,
        Outcome::PulledDown => GREY,
    }
}

/// Readable name of an outcome for legends.
pub fn outcome_label(o: Outcome) -> &'static str {
    match o {
        Outcome::Completed => "completed",
        Outcome::TimedOut => "timed out",
        Outcome::BlownOff => "blown off",
        Outcome::Numerical => "numerical failure",
        Outcome::PulledDown => "pulled down by the tether",
    }
}

/// A tick label: three significant digits at most, no trailing zeros.
pub fn tick(x: f64) -> String {
    if !x.is_finite() {
        return String::new();
    }
    if x == 0.0 {
        return "0".into();
    }
    let a = x.abs();
    if !(1e-3..1e6).contains(&a) {
        return format!("{x:.0e}");
    }
    let decimals = (2 - a.log10().floor() as i32).max(0) as usize;
    let t = format!("{x:.decimals$}");
    if t.contains('.') {
        t.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        t
    }
}

/// Tick positions of a log axis over [lo, hi]: every decade, and 2 and 5
/// times each decade when the range spans less than two decades.
pub fn log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    if !(lo > 0.0 && hi > lo) {
        return Vec::new();
    }
    let steps: &[f64] = if hi / lo < 100.0 {
        &[1.0, 2.0, 5.0]
    } else {
        &[1.0]
    };
    let mut v = Vec::new();
    let mut decade = 10f64.powf(lo.log10().floor());
    while decade <= hi {
        for m in steps {
            let x = decade * m;
            if x >= lo * (1.0 - 1e-9) && x <= hi * (1.0 + 1e-9) {
                v.push(x);
            }
        }
        decade *= 10.0;
    }
    v
}

/// A log axis over [lo, hi] ticked by `log_ticks`.
pub fn log_axis(
    lo: f64,
    hi: f64,
) -> plotters::coord::combinators::WithKeyPoints<plotters::coord::combinators::LogCoord<f64>> {
    use plotters::coord::combinators::BindKeyPoints;
    (lo..hi).log_scale().with_key_points(log_ticks(lo, hi))
}

/// Labels for a log axis, as plain numbers.
fn log_label(x: &f64) -> String {
    tick(*x)
}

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
    // An empty fold leaves lo = MAX > hi = MIN: no data, a unit range.
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo <= hi {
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

/// Wind-speed bins over the sampled mean speeds: 0.5 m/s wide, widened so
/// that there are at most 30; (lo, hi) edges, m/s.
pub fn wind_bins(results: &[FlightResult]) -> Vec<(f64, f64)> {
    let u = finite(results.iter().map(|r| r.mean_wind_speed_mps));
    if u.is_empty() {
        return Vec::new();
    }
    let lo = u.iter().cloned().fold(f64::MAX, f64::min);
    let hi = u.iter().cloned().fold(f64::MIN, f64::max);
    let mut width = 0.5;
    while (hi - lo) / width > 30.0 {
        width *= 2.0;
    }
    let start = (lo / width).floor() * width;
    let n = (((hi - start) / width).floor() as usize + 1).max(1);
    (0..n)
        .map(|i| (start + i as f64 * width, start + (i + 1) as f64 * width))
        .collect()
}

/// The speeds the bins cover, m/s; (0, 1) when there are none.
fn bins_span(bins: &[(f64, f64)]) -> (f64, f64) {
    match (bins.first(), bins.last()) {
        (Some(a), Some(b)) => (a.0, b.1),
        _ => (0.0, 1.0),
    }
}

fn bin_of(bins: &[(f64, f64)], u: f64) -> Option<usize> {
    let w = bins.first()?.1 - bins.first()?.0;
    let i = ((u - bins[0].0) / w).floor();
    (i >= 0.0 && (i as usize) < bins.len()).then_some(i as usize)
}

/// The wind's direction relative to the first leg of the path, deg in
/// (-180, 180]: 0 = from straight ahead (headwind), 90 = from the left.
pub fn relative_wind_deg(path: &[[f64; 2]], from_deg: f64) -> f64 {
    let leg = match path {
        [a, b, ..] => (b[1] - a[1]).atan2(b[0] - a[0]).to_degrees(),
        _ => 0.0,
    };
    // The from-vector's angle counter-clockwise from east is 90 - from.
    let rel = (90.0 - from_deg - leg).rem_euclid(360.0);
    if rel > 180.0 {
        rel - 360.0
    } else {
        rel
    }
}

/// A sample drawn as at most `CURVE_POINTS` evenly spaced points.
fn thin<T: Copy>(v: &[T]) -> Vec<T> {
    if v.is_empty() {
        return Vec::new();
    }
    let stride = v.len().div_ceil(CURVE_POINTS).max(1);
    let mut out: Vec<T> = v.iter().step_by(stride).cloned().collect();
    if let (Some(l), true) = (v.last(), !(v.len() - 1).is_multiple_of(stride)) {
        out.push(*l);
    }
    out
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
    let counts = |o: Outcome| d.tracks.iter().filter(|t| t.outcome == o).count();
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
        for outcome in Outcome::ALL {
            let (color, width) = match outcome {
                Outcome::Completed => (outcome_color(outcome).mix(0.55), 1),
                _ => (outcome_color(outcome).mix(0.9), 2),
            };
            let mut first = true;
            for t in d.tracks.iter().filter(|t| t.outcome == outcome) {
                // Pieces inside the view: a track that leaves it is broken
                // there rather than drawn along the frame.
                let inside = |p: &(f64, f64)| p.0 >= x0 && p.0 <= x1 && p.1 >= y0 && p.1 <= y1;
                let mut pieces: Vec<Vec<(f64, f64)>> = vec![Vec::new()];
                // At most TRACK_POINTS points a track, whatever the mission length.
                let stride = t.points_m.len().div_ceil(TRACK_POINTS).max(1);
                for p in t.points_m.iter().step_by(stride) {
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
                    s.label(format!("{} ({})", outcome_label(outcome), counts(outcome)))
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

/// Positive finite values, sorted.
fn positive_sorted(values: &[f64], scale: f64) -> Vec<f64> {
    let mut v: Vec<f64> = finite(values.iter().map(|x| x * scale))
        .into_iter()
        .filter(|x| *x > 0.0)
        .collect();
    v.sort_by(f64::total_cmp);
    v
}

/// A log range around `v` (sorted, positive): whole decades when the data
/// span one or more, so that every decade is labelled.
fn log_range(v: &[f64]) -> (f64, f64) {
    match (v.first(), v.last()) {
        (Some(&lo), Some(&hi)) if lo > 0.0 => {
            let (a, b) = (lo.log10().floor(), hi.log10().ceil());
            let b = if b <= a { a + 1.0 } else { b };
            if b - a >= 2.0 {
                (10f64.powf(a), 10f64.powf(b))
            } else {
                (lo / 1.5, hi * 1.5)
            }
        }
        _ => (0.1, 10.0),
    }
}

/// Distributions of heavy-tailed quantities: a histogram on a log axis with
/// P50, P95 and P99 marked (left) and the exceedance probability
/// P(X > x) on log-log axes (right), one curve per sample.
pub fn distribution(
    sets: &[(&[f64], &Metric, &str)],
    scale: f64,
    title: &str,
    unit: &str,
) -> Plot<String> {
    let sorted: Vec<Vec<f64>> = sets.iter().map(|s| positive_sorted(s.0, scale)).collect();
    let all: Vec<f64> = {
        let mut a: Vec<f64> = sorted.iter().flatten().cloned().collect();
        a.sort_by(f64::total_cmp);
        a
    };
    let (lo, hi) = log_range(&all);
    let n_max = sorted.iter().map(|v| v.len()).max().unwrap_or(0);
    let colors = [BLUE, ORANGE, GREEN];
    svg(W, 520, |root| {
        let root = root.titled(&format!("{title}: {n_max} trajectories"), (FONT, 20))?;
        let (left, right) = root.split_horizontally(W / 2);
        // Histogram over 30 log-spaced bins of the first sample.
        let bins = 30usize;
        let (la, lb) = (lo.log10(), hi.log10());
        let edge = |i: usize| 10f64.powf(la + (lb - la) * i as f64 / bins as f64);
        let mut counts = vec![vec![0usize; bins]; sorted.len()];
        for (k, v) in sorted.iter().enumerate() {
            for x in v {
                let i = (((x.log10() - la) / (lb - la)) * bins as f64) as usize;
                counts[k][i.min(bins - 1)] += 1;
            }
        }
        let top = counts.iter().flatten().cloned().max().unwrap_or(1) as f64 * 1.25 + 1.0;
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(log_axis(lo, hi), 0.0..top)?;
        chart
            .configure_mesh()
            .x_label_formatter(&log_label)
            .x_desc(format!("{unit}, log scale"))
            .y_desc("trajectories per bin")
            .draw()?;
        for (k, (set, c)) in sets.iter().zip(&counts).enumerate() {
            let color = colors[k % colors.len()];
            chart
                .draw_series(c.iter().enumerate().filter(|(_, &n)| n > 0).map(|(i, &n)| {
                    Rectangle::new(
                        [(edge(i), 0.0), (edge(i + 1), n as f64)],
                        color.mix(0.35).filled(),
                    )
                }))?
                .label(format!("{} ({})", set.2, sorted[k].len()))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.45).filled())
                });
            for (name, value, dash) in [
                ("P50", set.1.p50 * scale, 2u32),
                ("P95", set.1.p95 * scale, 6),
                ("P99", set.1.p99 * scale, 10),
            ] {
                if value.is_finite() && value > 0.0 {
                    chart
                        .draw_series(DashedLineSeries::new(
                            vec![(value, 0.0), (value, top)],
                            dash,
                            4,
                            color.stroke_width(2),
                        ))?
                        .label(format!(
                            "{} {name} {} {unit}",
                            set.2,
                            super::html::number(value)
                        ))
                        .legend(move |(x, y)| {
                            PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                        });
                }
            }
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        // Exceedance: P(X > x) from 1 down to 1/n.
        let p_lo = 1.0 / (n_max.max(10) as f64) / 2.0;
        let mut chart = ChartBuilder::on(&right)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(65)
            .build_cartesian_2d(log_axis(lo, hi), log_axis(p_lo, 1.2))?;
        chart
            .configure_mesh()
            .x_label_formatter(&log_label)
            .y_label_formatter(&log_label)
            .x_desc(format!("{unit}, log scale"))
            .y_desc("probability of exceeding, log scale")
            .draw()?;
        for (k, v) in sorted.iter().enumerate() {
            let color = colors[k % colors.len()];
            let n = v.len() as f64;
            let pts: Vec<(f64, f64)> = v
                .iter()
                .enumerate()
                .map(|(i, &x)| (x, (n - i as f64) / n))
                .collect();
            chart
                .draw_series(LineSeries::new(thin(&pts), color.stroke_width(2)))?
                .label(format!("{} ({})", sets[k].2, v.len()))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft, 12)?;
        Ok(())
    })
}

/// A sequential colour scale from light to dark blue, t in [0, 1].
pub fn density_color(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (240.0 - 232.0 * t) as u8,
        (244.0 - 196.0 * t) as u8,
        (250.0 - 143.0 * t) as u8,
    )
}

/// Electrical energy against RMS cross-track error of completed missions,
/// as counts in log-spaced cells (a scatter would grow with the run).
pub fn tradeoff(d: &RunData) -> Plot<String> {
    let pts: Vec<(f64, f64)> = d
        .completed()
        .iter()
        .map(|r| (r.rms_cross_track_m, r.energy_j / 1e3))
        .filter(|p| p.0 > 0.0 && p.1 > 0.0 && p.0.is_finite() && p.1.is_finite())
        .collect();
    let sorted = |f: fn(&(f64, f64)) -> f64| {
        let mut v: Vec<f64> = pts.iter().map(f).collect();
        v.sort_by(f64::total_cmp);
        v
    };
    let (x0, x1) = log_range(&sorted(|p| p.0));
    let (y0, y1) = log_range(&sorted(|p| p.1));
    let (nx, ny) = (48usize, 32usize);
    let cell = |v: f64, a: f64, b: f64, n: usize| {
        (((v.log10() - a.log10()) / (b.log10() - a.log10()) * n as f64) as usize).min(n - 1)
    };
    let mut grid = vec![vec![0usize; ny]; nx];
    for p in &pts {
        grid[cell(p.0, x0, x1, nx)][cell(p.1, y0, y1, ny)] += 1;
    }
    let peak = grid.iter().flatten().cloned().max().unwrap_or(1).max(1) as f64;
    let edge = |a: f64, b: f64, n: usize, i: usize| {
        10f64.powf(a.log10() + (b.log10() - a.log10()) * i as f64 / n as f64)
    };
    svg(W, 560, |root| {
        let (plot, bar) = root.split_horizontally(W - 110);
        let mut chart = ChartBuilder::on(&plot)
            .caption(
                format!(
                    "Energy against tracking error, {} completed missions (mode {}, q = {} m^2/W)",
                    pts.len(),
                    d.summary.control_mode,
                    d.summary.q
                ),
                (FONT, 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(log_axis(x0, x1), log_axis(y0, y1))?;
        chart
            .configure_mesh()
            .light_line_style(WHITE.mix(0.0))
            .x_label_formatter(&log_label)
            .y_label_formatter(&log_label)
            .x_desc("RMS cross-track error (m, log scale)")
            .y_desc("electrical energy (kJ, log scale)")
            .draw()?;
        for (i, col) in grid.iter().enumerate() {
            for (j, &c) in col.iter().enumerate() {
                if c == 0 {
                    continue;
                }
                let t = (c as f64).ln_1p() / peak.ln_1p();
                chart.draw_series([Rectangle::new(
                    [
                        (edge(x0, x1, nx, i), edge(y0, y1, ny, j)),
                        (edge(x0, x1, nx, i + 1), edge(y0, y1, ny, j + 1)),
                    ],
                    density_color(0.15 + 0.85 * t).filled(),
                )])?;
            }
        }
        colour_bar(&bar, peak, "per cell")?;
        Ok(())
    })
}

/// A vertical colour bar for counts from 1 to `peak` on the log scale the
/// density figures use.
fn colour_bar(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    peak: f64,
    label: &str,
) -> Plot {
    let scale = peak.ln_1p();
    let mut chart = ChartBuilder::on(area)
        .caption(label, (FONT, 12))
        .margin_top(50)
        .margin_bottom(60)
        .margin_right(40)
        .y_label_area_size(40)
        .build_cartesian_2d(0.0..1.0, 0.0..1.0)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(6)
        .y_label_style((FONT, 12))
        .y_label_formatter(&|p: &f64| tick(((p * scale).exp() - 1.0).round()))
        .draw()?;
    chart.draw_series((0..50).map(|k| {
        let (a, b) = (k as f64 / 50.0, (k + 1) as f64 / 50.0);
        Rectangle::new(
            [(0.0, a), (1.0, b)],
            density_color(0.15 + 0.85 * b).filled(),
        )
    }))?;
    Ok(())
}

/// A line with a shaded band around it, both in the legend; rows are
/// (x, band low, line, band high).
fn draw_band<CT>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, CT>,
    rows: &[(f64, f64, f64, f64)],
    color: RGBColor,
    band_label: &str,
    line_label: &str,
) -> Plot
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    if rows.is_empty() {
        return Ok(());
    }
    let mut band: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.3)).collect();
    band.extend(rows.iter().rev().map(|r| (r.0, r.1)));
    chart
        .draw_series([Polygon::new(band, color.mix(0.2).filled())])?
        .label(band_label)
        .legend(move |(x, y)| {
            Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.3).filled())
        });
    chart
        .draw_series(LineSeries::new(
            rows.iter().map(|r| (r.0, r.2)),
            color.stroke_width(2),
        ))?
        .label(line_label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2)));
    Ok(())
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
        .caption(
            format!("{title} ({} trajectories)", values.len()),
            (FONT, 17),
        )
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

/// Time within the corridor (completed missions) and progress (every trajectory).
pub fn corridor(d: &RunData) -> Plot<String> {
    let o = &d.summary.stats.outcomes;
    svg(W, 480, |root| {
        let root = root.titled(
            &format!(
                "Corridor and progress: {} completed, {} timed out, {} blown off, {} numerical of {}",
                o.completed, o.timed_out, o.blown_off, o.numerical, d.summary.trajectories
            ),
            (FONT, 18),
        )?;
        let (left, right) = root.split_horizontally(W / 2);
        let corridor: Vec<f64> = d
            .completed()
            .iter()
            .map(|r| r.time_in_corridor_frac)
            .collect();
        let progress: Vec<f64> = d.results.iter().map(|r| r.progress_frac).collect();
        fraction_histogram(
            &left,
            &corridor,
            "time inside the corridor, completed",
            GREEN,
        )?;
        fraction_histogram(&right, &progress, "progress along the path, all", BLUE)?;
        Ok(())
    })
}

/// Success with its Wilson interval per bin: (x, p, lo, hi, n).
pub type Rate = (f64, f64, f64, f64, usize);

pub fn rates(groups: &[(f64, usize, usize)]) -> Vec<Rate> {
    groups
        .iter()
        .filter(|g| g.2 > 0)
        .map(|&(x, k, n)| {
            let ci = wilson(k, n);
            (x, k as f64 / n as f64, ci[0], ci[1], n)
        })
        .collect()
}

pub fn draw_rates<CT>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, CT>,
    r: &[Rate],
    half_width: f64,
) -> Plot
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    chart
        .draw_series(
            r.iter()
                .map(|p| PathElement::new(vec![(p.0, p.2), (p.0, p.3)], BLACK.stroke_width(2))),
        )?
        .label("95 % Wilson interval")
        .legend(|(x, y)| {
            PathElement::new(
                vec![(x + 10, y - 6), (x + 10, y + 6)],
                BLACK.stroke_width(2),
            )
        });
    chart.draw_series(r.iter().flat_map(|p| {
        [p.2, p.3].map(|y| {
            PathElement::new(
                vec![(p.0 - half_width, y), (p.0 + half_width, y)],
                BLACK.stroke_width(1),
            )
        })
    }))?;
    chart
        .draw_series(r.iter().map(|p| Circle::new((p.0, p.1), 4, BLUE.filled())))?
        .label("success per bin")
        .legend(|(x, y)| Circle::new((x + 10, y), 4, BLUE.filled()));
    Ok(())
}

/// Success probability against mean wind speed (bins, Wilson intervals,
/// logistic fit, 90 % and 50 % speeds) and against relative wind direction.
pub fn envelope(d: &RunData) -> Plot<String> {
    let bins = wind_bins(&d.results);
    let mut by_speed = vec![(0.0, 0usize, 0usize); bins.len()];
    for (i, b) in bins.iter().enumerate() {
        by_speed[i].0 = 0.5 * (b.0 + b.1);
    }
    let mut by_dir: Vec<(f64, usize, usize)> =
        (0..12).map(|i| (-165.0 + 30.0 * i as f64, 0, 0)).collect();
    for r in &d.results {
        let ok = (r.outcome == Outcome::Completed) as usize;
        if let Some(i) = bin_of(&bins, r.mean_wind_speed_mps) {
            by_speed[i].1 += ok;
            by_speed[i].2 += 1;
        }
        let rel = relative_wind_deg(&d.summary.path_m, r.mean_wind_from_deg);
        let j = (((rel + 180.0) / 30.0) as usize).min(11);
        by_dir[j].1 += ok;
        by_dir[j].2 += 1;
    }
    let w = &d.summary.stats.wind_limit_mps;
    let (u0, u1) = bins_span(&bins);
    svg(W, 520, |root| {
        let head = match (w.p90, w.p50) {
            (Some(a), Some(b)) => {
                format!("90 % success up to {a:.2} m/s, 50 % at {b:.2} m/s mean wind")
            }
            (Some(a), None) => format!("90 % success up to {a:.2} m/s mean wind"),
            _ => w.note.clone().unwrap_or_default(),
        };
        let root = root.titled(
            &format!(
                "Operating envelope, {} trajectories: {head}",
                d.results.len()
            ),
            (FONT, 17),
        )?;
        let (left, right) = root.split_horizontally(W * 3 / 5);
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(u0..u1, 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_desc("trajectory's mean wind speed (m/s)")
            .y_desc("mission success probability")
            .draw()?;
        let half = 0.15 * (bins.first().map_or(1.0, |b| b.1 - b.0));
        draw_rates(&mut chart, &rates(&by_speed), half)?;
        if let Some(f) = w.fit {
            chart
                .draw_series(LineSeries::new(
                    (0..=200).map(|i| {
                        let u = u0 + (u1 - u0) * i as f64 / 200.0;
                        (u, f.p(u))
                    }),
                    RED_.stroke_width(2),
                ))?
                .label("logistic fit")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], RED_.stroke_width(2)));
        }
        for (name, value, ci, color) in [
            ("90 %", w.p90, w.p90_ci95, GREEN),
            ("50 %", w.p50, w.p50_ci95, PURPLE),
        ] {
            let Some(v) = value else { continue };
            if let Some(ci) = ci {
                chart.draw_series([Rectangle::new(
                    [(ci[0], 0.0), (ci[1], 1.05)],
                    color.mix(0.12).filled(),
                )])?;
            }
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(v, 0.0), (v, 1.05)],
                    6,
                    4,
                    color.stroke_width(2),
                ))?
                .label(format!(
                    "{name} success at {v:.2} m/s (band: 95 % interval)"
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::LowerLeft, 12)?;
        let mut chart = ChartBuilder::on(&right)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(-180.0..180.0, 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_labels(9)
            .x_desc("wind from, relative to the first leg (deg; 0 ahead, 90 left)")
            .y_desc("mission success probability")
            .draw()?;
        draw_rates(&mut chart, &rates(&by_dir), 4.0)?;
        Ok(())
    })
}

/// Outcome by wind-speed bin (stacked fractions) and the progress at which
/// failed trajectories ended (stacked counts).
pub fn outcomes(d: &RunData) -> Plot<String> {
    let bins = wind_bins(&d.results);
    let mut counts = vec![[0usize; Outcome::ALL.len()]; bins.len()];
    let mut progress = vec![[0usize; Outcome::ALL.len()]; 20];
    for r in &d.results {
        let k = Outcome::ALL
            .iter()
            .position(|o| *o == r.outcome)
            .unwrap_or(1);
        if let Some(i) = bin_of(&bins, r.mean_wind_speed_mps) {
            counts[i][k] += 1;
        }
        if r.outcome != Outcome::Completed {
            let j = ((r.progress_frac.clamp(0.0, 1.0) * 20.0) as usize).min(19);
            progress[j][k] += 1;
        }
    }
    let o = &d.summary.stats.outcomes;
    let failed = o.timed_out + o.blown_off + o.numerical + o.pulled_down;
    let (u0, u1) = bins_span(&bins);
    let pulled = if o.pulled_down > 0 {
        format!(", {} pulled down", o.pulled_down)
    } else {
        String::new()
    };
    svg(W, 520, |root| {
        let root = root.titled(
            &format!(
                "Failure breakdown: {failed} of {} trajectories failed ({} timed out, {} blown off, {} numerical{pulled})",
                d.results.len(),
                o.timed_out,
                o.blown_off,
                o.numerical
            ),
            (FONT, 17),
        )?;
        let (left, right) = root.split_horizontally(W / 2);
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(u0..u1, 0.0..1.3)?;
        chart
            .configure_mesh()
            .y_labels(7)
            .y_label_formatter(&|y| {
                if *y <= 1.0 + 1e-9 {
                    format!("{y:.1}")
                } else {
                    String::new()
                }
            })
            .x_desc("trajectory's mean wind speed (m/s)")
            .y_desc("fraction of the bin's trajectories")
            .draw()?;
        for (k, outcome) in Outcome::ALL.iter().enumerate() {
            let color = outcome_color(*outcome);
            let series = chart.draw_series(bins.iter().zip(&counts).filter_map(|(b, c)| {
                let n: usize = c.iter().sum();
                if n == 0 || c[k] == 0 {
                    return None;
                }
                let below: usize = c[..k].iter().sum();
                let (y0, y1) = (below as f64 / n as f64, (below + c[k]) as f64 / n as f64);
                Some(Rectangle::new(
                    [(b.0, y0), (b.1, y1)],
                    color.mix(0.7).filled(),
                ))
            }))?;
            series
                .label(format!("{} ({})", outcome_label(*outcome), o.get(*outcome)))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.7).filled())
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        let top = progress
            .iter()
            .map(|c| c.iter().sum::<usize>())
            .max()
            .unwrap_or(0)
            .max(1) as f64
            * 1.35;
        let mut chart = ChartBuilder::on(&right)
            .caption("where the failed trajectories ended", (FONT, 15))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..100.0, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("progress along the path at the end (percent)")
            .y_desc("failed trajectories")
            .draw()?;
        for (k, outcome) in Outcome::ALL.iter().enumerate().skip(1) {
            let color = outcome_color(*outcome);
            chart
                .draw_series(progress.iter().enumerate().filter(|(_, c)| c[k] > 0).map(
                    |(j, c)| {
                        let below: usize = c[1..k].iter().sum();
                        Rectangle::new(
                            [
                                (j as f64 * 5.0, below as f64),
                                ((j + 1) as f64 * 5.0, (below + c[k]) as f64),
                            ],
                            color.mix(0.7).filled(),
                        )
                    },
                ))?
                .label(format!("{} ({})", outcome_label(*outcome), o.get(*outcome)))
                .legend(move |(x, y)| {
                    Rectangle::new([(x, y - 5), (x + 20, y + 5)], color.mix(0.7).filled())
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;
        Ok(())
    })
}

/// Energy of completed missions against mean wind speed: median and P10-P90 per bin.
pub fn energy_wind(d: &RunData) -> Plot<String> {
    let bins = wind_bins(&d.results);
    let mut groups: Vec<Vec<f64>> = vec![Vec::new(); bins.len()];
    let completed = d.completed();
    for r in &completed {
        if let (Some(i), true) = (bin_of(&bins, r.mean_wind_speed_mps), r.energy_j.is_finite()) {
            groups[i].push(r.energy_j / 1e3);
        }
    }
    // (centre, P10, P50, P90, n) of bins with at least 5 missions.
    let rows: Vec<(f64, f64, f64, f64, usize)> = bins
        .iter()
        .zip(groups.iter_mut())
        .filter(|(_, g)| g.len() >= 5)
        .map(|(b, g)| {
            g.sort_by(f64::total_cmp);
            (
                0.5 * (b.0 + b.1),
                percentile(g, 10.0),
                percentile(g, 50.0),
                percentile(g, 90.0),
                g.len(),
            )
        })
        .collect();
    let (u0, u1) = bins_span(&bins);
    let top = rows.iter().map(|r| r.3).fold(1.0, f64::max) * 1.15;
    svg(W, 480, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Electrical energy against mean wind speed, {} completed missions (bins of 5 or more)",
                    completed.len()
                ),
                (FONT, 18),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(u0..u1, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("trajectory's mean wind speed (m/s)")
            .y_desc("electrical energy (kJ)")
            .draw()?;
        let band: Vec<(f64, f64, f64, f64)> = rows.iter().map(|r| (r.0, r.1, r.2, r.3)).collect();
        draw_band(&mut chart, &band, BLUE, "P10 to P90", "median")?;
        chart.draw_series(
            band.iter()
                .map(|r| Circle::new((r.0, r.2), 3, BLUE.filled())),
        )?;
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 13)?;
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
        SpeedDistribution::Weibull {
            k,
            c_mps,
            calm_frac,
            calm_below_mps,
        } => {
            let calm = if u < calm_below_mps {
                calm_frac / calm_below_mps
            } else {
                0.0
            };
            calm + (1.0 - calm_frac)
                * (k / c_mps * (u / c_mps).powf(k - 1.0) * (-(u / c_mps).powf(k)).exp())
        }
        SpeedDistribution::Fixed { .. } | SpeedDistribution::Measured { .. } => 0.0,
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
            SpeedDistribution::Measured { mean_mps } => {
                chart
                    .draw_series(LineSeries::new(
                        vec![(mean_mps, 0.0), (mean_mps, top)],
                        RED_.stroke_width(2),
                    ))?
                    .label(format!(
                        "record mean over the allowed starts: {mean_mps:.2} m/s"
                    ))
                    .legend(|(x, y)| {
                        PathElement::new(vec![(x, y), (x + 20, y)], RED_.stroke_width(2))
                    });
            }
            SpeedDistribution::Weibull {
                k,
                c_mps,
                calm_frac,
                ..
            } => {
                let calms = if calm_frac > 0.0 {
                    format!(", {:.1} % calm", 100.0 * calm_frac)
                } else {
                    String::new()
                };
                chart
                    .draw_series(LineSeries::new(curve, RED_.stroke_width(2)))?
                    .label(format!(
                        "climate: Weibull k = {k:.2}, c = {c_mps:.2} m/s{calms}"
                    ))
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
    let shown = thin(&r[skip.min(r.len())..]);
    let lo = shown.iter().map(|p| p.1 - p.2).fold(f64::MAX, f64::min);
    let hi = shown.iter().map(|p| p.1 + p.2).fold(f64::MIN, f64::max);
    let (lo, hi) = padded(lo, hi, 0.08);
    let nmax = r.len().max(2) as f64;
    let mut chart = ChartBuilder::on(area)
        .caption(format!("{title} ({} completed)", values.len()), (FONT, 16))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(75)
        .build_cartesian_2d(1.0..nmax, lo..hi)?;
    chart
        .configure_mesh()
        .x_desc("trajectories")
        .y_desc(format!("{title} ({unit})"))
        .draw()?;
    let band: Vec<(f64, f64, f64, f64)> = shown
        .iter()
        .map(|p| (p.0, p.1 - p.2, p.1, p.1 + p.2))
        .collect();
    draw_band(&mut chart, &band, color, "95 % interval", "running mean")?;
    legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
    Ok(())
}

/// Running mean of energy and RMS error of completed missions with the 95 % interval.
pub fn convergence(d: &RunData) -> Plot<String> {
    let ok = d.completed();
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
pub fn trace(id: u32, role: &str, rows: &[crate::model::flight::TraceRow]) -> Plot<String> {
    let t1 = rows.last().map_or(1.0, |r| r.t_s).max(1e-3);
    type Get = fn(&crate::model::flight::TraceRow) -> f64;
    type Panel<'a> = (&'a str, &'a str, Vec<(&'a str, Get, RGBColor)>);
    let mut panels: Vec<Panel> = vec![
        (
            "cross-track error to the path",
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
    // Tethered flight: the line's tension and the length paid out.
    if rows.iter().any(|r| r.tension_n.is_some()) {
        panels.push((
            "tether tension",
            "N",
            vec![("tension", |r| r.tension_n.unwrap_or(f64::NAN), ORANGE)],
        ));
        panels.push((
            "tether length paid out",
            "m",
            vec![(
                "unstretched length",
                |r| r.line_length_m.unwrap_or(f64::NAN),
                BLACK,
            )],
        ));
    }
    let stride = (rows.len() / 2000).max(1);
    let height = 225 * panels.len() as u32;
    svg(W, height, |root| {
        let root = root.titled(&format!("Trajectory {id}, {role}"), (FONT, 20))?;
        let areas = root.split_evenly((panels.len(), 1));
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
/// The table's three channels against hull angle at three sail angles and
/// two speeds; with a CFD file's `points` (converted to wind axes about G),
/// the curves are drawn at the file's breakpoints over its hull-angle range
/// and its rows at those breakpoints are marked on them.
pub fn table(
    t: &crate::model::aero::AeroTable<f64>,
    points: Option<&[(crate::model::aero::campaign::Point, [f64; 3])]>,
) -> Plot<String> {
    let lookup = t.lookup_at_density(t.rho_ref_kg_m3);
    let gmax = t.gamma.end().to_degrees();
    let nearest = |values: &[f64], x: f64| {
        values
            .iter()
            .copied()
            .min_by(|a, b| (a - x).abs().total_cmp(&(b - x).abs()))
            .unwrap_or(x)
    };
    let distinct = |f: fn(&crate::model::aero::campaign::Point) -> f64| -> Vec<f64> {
        let mut v: Vec<f64> = points.unwrap_or(&[]).iter().map(|p| f(&p.0)).collect();
        v.sort_by(f64::total_cmp);
        v.dedup();
        v
    };
    let (file_g, file_v, file_b) = (
        distinct(|p| p.gamma_deg),
        distinct(|p| p.speed_mps),
        distinct(|p| p.beta_deg),
    );
    let (gammas_deg, speeds, (b_lo, b_hi)) = if points.is_some() {
        let (lo, hi) = (file_b[0], file_b[file_b.len() - 1]);
        let pad = 0.25 * (hi - lo);
        (
            [file_g[0], nearest(&file_g, 0.0), file_g[file_g.len() - 1]],
            [nearest(&file_v, 5.0), file_v[file_v.len() - 1]],
            ((lo - pad).max(-180.0), (hi + pad).min(180.0)),
        )
    } else {
        (
            [-gmax, 0.0, gmax],
            [5.0f64.clamp(t.speed.start, t.speed.end()), t.speed.end()],
            (-180.0, 180.0),
        )
    };
    let gammas = gammas_deg.map(f64::to_radians);
    let colors = [BLUE, BLACK, RED_];
    let betas: Vec<f64> = (0..=720)
        .map(|i| b_lo + (b_hi - b_lo) * i as f64 / 720.0)
        .collect();
    let names = [
        "P1, along the flow (N)",
        "P2, left of the flow (N)",
        "M_P, yaw moment (N m)",
    ];
    svg(W, 1000, |root| {
        let root = root.titled(
            &format!(
                "Aerodynamic table at rho_ref = {} kg/m^3 (filled cells shaded){}",
                t.rho_ref_kg_m3,
                if points.is_some() {
                    "; dots: the file's rows, in wind axes about G"
                } else {
                    ""
                }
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
                .build_cartesian_2d(b_lo..b_hi, lo..hi)?;
            chart
                .configure_mesh()
                .x_desc("hull angle beta_a (deg)")
                .y_desc(names[k])
                .draw()?;
            // Shade hull-angle intervals that read a filled or clamped cell
            // at zero sail angle.
            let ig = t.gamma.index_of(0.0).unwrap_or(t.gamma.n / 2);
            chart.draw_series(
                (0..t.beta.n - 1)
                    .filter(|&ib| t.cell(ib, ig, 0)[3] > 0.0 || t.cell(ib + 1, ig, 0)[3] > 0.0)
                    .map(|ib| {
                        let (a, b) = (
                            t.beta.value(ib).to_degrees(),
                            t.beta.value(ib + 1).to_degrees(),
                        );
                        (a.max(b_lo), b.min(b_hi))
                    })
                    .filter(|(a, b)| a < b)
                    .map(|(a, b)| Rectangle::new([(a, lo), (b, hi)], GREY.mix(0.15).filled())),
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
            if let Some(pts) = points {
                for (si, &v) in speeds.iter().enumerate() {
                    for (gi, &g) in gammas_deg.iter().enumerate() {
                        let color = colors[gi];
                        let on = pts
                            .iter()
                            .filter(|(p, _)| p.gamma_deg == g && p.speed_mps == v);
                        let marks: Vec<_> = on.map(|(p, w)| (p.beta_deg, w[k])).collect();
                        let series = chart.draw_series(marks.iter().map(|&xy| {
                            if si == 0 {
                                Circle::new(xy, 4, color.filled()).into_dyn()
                            } else {
                                Circle::new(xy, 4, color.stroke_width(1)).into_dyn()
                            }
                        }))?;
                        if si == 0 && gi == 1 {
                            series
                                .label("file's rows")
                                .legend(|(x, y)| Circle::new((x + 10, y), 4, BLACK.filled()));
                        }
                    }
                }
            }
            legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        }
        Ok(())
    })
}

/// Tethered flight: the fraction of trajectories whose largest tension
/// (and whose tension exceeded 1 % of the time) is above T, against T on a
/// log axis, with the free lift marked.
pub fn tension(d: &RunData) -> Plot<String> {
    let mut max: Vec<f64> = finite(
        d.results
            .iter()
            .filter_map(|r| r.tether.map(|t| t.max_tension_n)),
    );
    let mut p99: Vec<f64> = finite(
        d.results
            .iter()
            .filter_map(|r| r.tether.map(|t| t.p99_tension_n)),
    );
    max.retain(|x| *x > 0.0);
    p99.retain(|x| *x > 0.0);
    max.sort_by(f64::total_cmp);
    p99.sort_by(f64::total_cmp);
    let lift = d.summary.free_lift_n.unwrap_or(f64::NAN);
    let lo = max
        .first()
        .copied()
        .unwrap_or(1.0)
        .min(p99.first().copied().unwrap_or(1.0))
        .max(0.1)
        * 0.8;
    let hi = max
        .last()
        .copied()
        .unwrap_or(10.0)
        .max(if lift.is_finite() { lift } else { 0.0 })
        * 1.25;
    let n = d.results.len().max(1) as f64;
    svg(W, 480, |root| {
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!(
                    "Tether tension over {} trajectories (exceedance)",
                    d.results.len()
                ),
                (FONT, 20),
            )
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(log_axis(lo, hi), 0.0..1.05)?;
        chart
            .configure_mesh()
            .x_label_formatter(&log_label)
            .x_desc("tension (N, log scale)")
            .y_desc("fraction of trajectories above")
            .draw()?;
        for (v, label, color) in [
            (&max, "largest tension", RED_),
            (&p99, "tension exceeded 1 % of the time", BLUE),
        ] {
            let pts: Vec<(f64, f64)> = v
                .iter()
                .enumerate()
                .map(|(i, &x)| (x, (v.len() - i) as f64 / n))
                .collect();
            chart
                .draw_series(LineSeries::new(thin(&pts), color.stroke_width(2)))?
                .label(label)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        if lift.is_finite() {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(lift, 0.0), (lift, 1.05)],
                    6,
                    4,
                    BLACK.stroke_width(2),
                ))?
                .label(format!(
                    "free lift {lift} N (pulled down once T h / L > it)"
                ))
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2))
                });
        }
        legend(&mut chart, SeriesLabelPosition::UpperRight, 13)?;
        Ok(())
    })
}
