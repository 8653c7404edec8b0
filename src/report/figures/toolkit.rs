//! The plotting toolkit every figure (and the study page) draws with:
//! colours, ticks and log axes, legends, the SVG frame, binning, bands and
//! binomial rates.

use crate::model::flight::{FlightResult, Outcome};
use crate::stats::binomial::wilson;
use plotters::prelude::*;

/// Result of drawing: plotters' errors boxed.
pub type Plot<T = ()> = std::result::Result<T, Box<dyn std::error::Error>>;

pub const W: u32 = 960;

/// Font family of all figure text (rendered by the viewer).
pub const FONT: &str = "sans-serif";

pub const BLUE: RGBColor = RGBColor(31, 119, 180);

pub const ORANGE: RGBColor = RGBColor(230, 120, 20);

pub const GREEN: RGBColor = RGBColor(44, 160, 44);

pub const RED_: RGBColor = RGBColor(214, 39, 40);

pub const PURPLE: RGBColor = RGBColor(148, 103, 189);

pub const GREY: RGBColor = RGBColor(120, 120, 120);

pub const BROWN: RGBColor = RGBColor(140, 86, 75);
/// Off track: reached the end, path not covered (matplotlib tab:olive).
pub const OLIVE: RGBColor = RGBColor(188, 189, 34);

/// Points kept of a curve with one point per trajectory, so that no figure
/// grows with the trajectory count.
pub const CURVE_POINTS: usize = 600;

/// Points drawn of one flown track (one a second is written to tracks.csv).
pub const TRACK_POINTS: usize = 1500;

/// The colour of each outcome, in every figure.
pub fn outcome_color(o: Outcome) -> RGBColor {
    match o {
        Outcome::Completed => BLUE,
        Outcome::TimedOut => ORANGE,
        Outcome::BlownOff => RED_,
        Outcome::Numerical => PURPLE,
        Outcome::PulledDown => GREY,
        Outcome::OffTrack => OLIVE,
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
        Outcome::OffTrack => "off track (end reached, path not covered)",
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
pub fn log_label(x: &f64) -> String {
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

/// How an entry of a key is drawn.
#[derive(Clone, Copy)]
pub enum Glyph {
    Line(RGBColor),
    Dashed(RGBColor),
    Dot(RGBColor),
    /// An error bar.
    Bar(RGBColor),
    /// A filled area (a band or a bar) in its colour at the opacity given.
    Block(RGBColor, f64),
    /// A cross: a point marked as having no value.
    Cross(RGBColor),
}

/// Rows of `key` for `entries` laid out `columns` a row at `size`.
pub fn key_height(entries: usize, columns: usize, size: u32) -> u32 {
    let rows = entries.div_ceil(columns.max(1)) as u32;
    rows * (size + 8) + 12
}

/// Splits a strip for the key of `entries` off the top of `area`, so that
/// the key sits above the chart drawn on the rest, outside its data.
pub fn keyed<'a>(
    area: &DrawingArea<SVGBackend<'a>, plotters::coord::Shift>,
    entries: &[(String, Glyph)],
    columns: usize,
    size: u32,
) -> Plot<DrawingArea<SVGBackend<'a>, plotters::coord::Shift>> {
    let (strip, rest) = area.split_vertically(key_height(entries.len(), columns, size));
    key(&strip, entries, columns, size)?;
    Ok(rest)
}

/// Draws a key on `area`, a strip beside the chart it explains, so that
/// no entry covers data: `columns` entries a row.
pub fn key(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    entries: &[(String, Glyph)],
    columns: usize,
    size: u32,
) -> Plot {
    let (w, _) = area.dim_in_pixel();
    let column = w as i32 / columns.max(1) as i32;
    let row = size as i32 + 8;
    for (i, (text, glyph)) in entries.iter().enumerate() {
        let x = 12 + (i % columns) as i32 * column;
        let y = 10 + (i / columns) as i32 * row;
        match *glyph {
            Glyph::Line(c) => area.draw(&PathElement::new(
                vec![(x, y), (x + 22, y)],
                c.stroke_width(2),
            ))?,
            Glyph::Dashed(c) => {
                for d in [0, 9, 18] {
                    area.draw(&PathElement::new(
                        vec![(x + d, y), (x + d + 5, y)],
                        c.stroke_width(2),
                    ))?;
                }
            }
            Glyph::Dot(c) => area.draw(&Circle::new((x + 11, y), 4, c.filled()))?,
            Glyph::Bar(c) => area.draw(&PathElement::new(
                vec![(x + 11, y - 6), (x + 11, y + 6)],
                c.stroke_width(2),
            ))?,
            Glyph::Cross(c) => area.draw(&Cross::new((x + 11, y), 5, c.stroke_width(2)))?,
            Glyph::Block(c, opacity) => area.draw(&Rectangle::new(
                [(x, y - 5), (x + 22, y + 5)],
                c.mix(opacity).filled(),
            ))?,
        }
        area.draw(&Text::new(
            text.clone(),
            (x + 30, y),
            (FONT, size).into_font().into_text_style(area).pos(
                plotters::style::text_anchor::Pos::new(
                    plotters::style::text_anchor::HPos::Left,
                    plotters::style::text_anchor::VPos::Center,
                ),
            ),
        ))?;
    }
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

pub fn padded(lo: f64, hi: f64, frac: f64) -> (f64, f64) {
    // An empty fold leaves lo = MAX > hi = MIN: no data, a unit range.
    let (lo, hi) = if lo.is_finite() && hi.is_finite() && lo <= hi {
        (lo, hi)
    } else {
        (0.0, 1.0)
    };
    // A constant (an engine that never ran) gets a range around it, not
    // ticks a rounding apart.
    if hi - lo <= 1e-9 * lo.abs().max(1.0) {
        let half = (0.1 * lo.abs()).max(1.0);
        return (lo - half, hi + half);
    }
    let span = hi - lo;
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

pub fn finite(v: impl IntoIterator<Item = f64>) -> Vec<f64> {
    v.into_iter().filter(|x| x.is_finite()).collect()
}

/// Wind-speed bins over the sampled mean speeds: 0.5 m/s wide, widened so
/// that there are at most 30; (lo, hi) edges, m/s.
pub fn wind_bins(results: &[FlightResult]) -> Vec<(f64, f64)> {
    let u: Vec<f64> = results.iter().map(|r| r.mean_wind_speed_mps).collect();
    crate::stats::envelope::bin_edges(&u)
}

/// The speeds the bins cover, m/s; (0, 1) when there are none.
pub fn bins_span(bins: &[(f64, f64)]) -> (f64, f64) {
    match (bins.first(), bins.last()) {
        (Some(a), Some(b)) => (a.0, b.1),
        _ => (0.0, 1.0),
    }
}

pub fn bin_of(bins: &[(f64, f64)], u: f64) -> Option<usize> {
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
pub fn thin<T: Copy>(v: &[T]) -> Vec<T> {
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

/// A sequential colour scale from light to dark blue, t in [0, 1].
pub fn density_color(t: f64) -> RGBColor {
    let t = t.clamp(0.0, 1.0);
    RGBColor(
        (240.0 - 232.0 * t) as u8,
        (244.0 - 196.0 * t) as u8,
        (250.0 - 143.0 * t) as u8,
    )
}

/// A vertical colour bar for counts from 1 to `peak` on the log scale the
/// density figures use.
pub fn colour_bar(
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

/// The key entries of `draw_band`: the band, then the line.
pub fn band_key(color: RGBColor, band_label: &str, line_label: &str) -> Vec<(String, Glyph)> {
    vec![
        (band_label.to_string(), Glyph::Block(color, 0.3)),
        (line_label.to_string(), Glyph::Line(color)),
    ]
}

/// A line with a shaded band around it (their key: `band_key`); rows are
/// (x, band low, line, band high).
pub fn draw_band<CT>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, CT>,
    rows: &[(f64, f64, f64, f64)],
    color: RGBColor,
) -> Plot
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    if rows.is_empty() {
        return Ok(());
    }
    let mut band: Vec<(f64, f64)> = rows.iter().map(|r| (r.0, r.3)).collect();
    band.extend(rows.iter().rev().map(|r| (r.0, r.1)));
    chart.draw_series([Polygon::new(band, color.mix(0.2).filled())])?;
    chart.draw_series(LineSeries::new(
        rows.iter().map(|r| (r.0, r.2)),
        color.stroke_width(2),
    ))?;
    Ok(())
}

/// A histogram of fractions in percent; `threshold` (a fraction and its
/// name in the key) is drawn as a dashed line.
pub fn fraction_histogram(
    area: &DrawingArea<SVGBackend, plotters::coord::Shift>,
    values: &[f64],
    title: &str,
    color: RGBColor,
    threshold: Option<(f64, &str)>,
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
    if let Some((t, name)) = threshold {
        let x = 100.0 * t;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x, 0.0), (x, top)],
                6,
                4,
                BLACK.stroke_width(2),
            ))?
            .label(format!("{name} ({} %)", (x * 100.0).round() / 100.0))
            .legend(|(x, y)| {
                plotters::element::DashedPathElement::new(
                    vec![(x, y), (x + 24, y)],
                    6,
                    4,
                    BLACK.stroke_width(2),
                )
            });
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 14)?;
    }
    Ok(())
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

/// The key entries of `draw_rates`.
pub fn rates_key() -> Vec<(String, Glyph)> {
    vec![
        ("success per bin".to_string(), Glyph::Dot(BLUE)),
        ("95 % Wilson interval".to_string(), Glyph::Bar(BLACK)),
    ]
}

pub fn draw_rates<CT>(
    chart: &mut ChartContext<'_, SVGBackend<'_>, CT>,
    r: &[Rate],
    half_width: f64,
) -> Plot
where
    CT: plotters::coord::CoordTranslate<From = (f64, f64)>,
{
    chart.draw_series(
        r.iter()
            .map(|p| PathElement::new(vec![(p.0, p.2), (p.0, p.3)], BLACK.stroke_width(2))),
    )?;
    chart.draw_series(r.iter().flat_map(|p| {
        [p.2, p.3].map(|y| {
            PathElement::new(
                vec![(p.0 - half_width, y), (p.0 + half_width, y)],
                BLACK.stroke_width(1),
            )
        })
    }))?;
    chart.draw_series(r.iter().map(|p| Circle::new((p.0, p.1), 4, BLUE.filled())))?;
    Ok(())
}
