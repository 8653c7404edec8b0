//! Success against the wind: the operating envelope, the outcomes by wind
//! speed, and the winds sampled.

use super::toolkit::*;
use super::toolkit::{BLUE, GREEN};
use crate::model::flight::Outcome;
use crate::report::data::RunData;
use crate::summary::SpeedDistribution;
use plotters::prelude::*;

/// Success probability against mean wind speed (bins, Wilson intervals,
/// the fit with its band, 90 % and 50 % limits) and against relative wind
/// direction.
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
    svg(W, 580, |root| {
        let head = format!("90 % success {}", w.cell());
        let root = root.titled(
            &format!(
                "Operating envelope, {} trajectories: {head}",
                d.results.len()
            ),
            (FONT, 17),
        )?;
        let (left, right) = root.split_horizontally(W * 3 / 5);
        let (left, strip) = left.split_vertically(480);
        let mut chart = ChartBuilder::on(&left)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(u0..u1, 0.0..1.0)?;
        chart
            .configure_mesh()
            .x_desc("trajectory's mean wind speed (m/s)")
            .y_desc("mission success")
            .y_label_formatter(&|p| format!("{:.0} %", 100.0 * p))
            .draw()?;
        let half = 0.15 * (bins.first().map_or(1.0, |b| b.1 - b.0));
        draw_rates(&mut chart, &rates(&by_speed), half)?;
        let mut entries = rates_key();
        if !w.band.is_empty() {
            // The band: upper edge left to right, lower edge back.
            let band: Vec<(f64, f64)> = w
                .band
                .iter()
                .map(|b| (b[0], b[3]))
                .chain(w.band.iter().rev().map(|b| (b[0], b[2])))
                .collect();
            chart.draw_series([Polygon::new(band, RED_.mix(0.15).filled())])?;
            chart.draw_series(LineSeries::new(
                w.band.iter().map(|b| (b[0], b[1])),
                RED_.stroke_width(2),
            ))?;
            let shape = w.shape.map_or("fit", |s| s.words());
            entries.push((shape.to_string(), Glyph::Line(RED_)));
            entries.push(("its 95 % band".into(), Glyph::Block(RED_, 0.15)));
        }
        chart.draw_series(DashedLineSeries::new(
            vec![(u0, 0.9), (u1, 0.9)],
            3,
            3,
            BLACK.mix(0.5).stroke_width(1),
        ))?;
        entries.push(("the 90 % level".into(), Glyph::Dashed(GREY)));
        let (values, bounds) = w.drawn();
        let color = |level: u8| if level == 90 { GREEN } else { PURPLE };
        for (level, v, ci) in values {
            let color = color(level);
            chart.draw_series([Rectangle::new(
                [(ci[0], 0.0), (ci[1], 1.0)],
                color.mix(0.12).filled(),
            )])?;
            chart.draw_series(DashedLineSeries::new(
                vec![(v, 0.0), (v, 1.0)],
                6,
                4,
                color.stroke_width(2),
            ))?;
            entries.push((
                format!("{level} % success at {v:.2} m/s (shade: its 95 % interval)"),
                Glyph::Dashed(color),
            ));
        }
        for (level, b) in bounds {
            let color = color(level);
            if (u0..=u1).contains(&b.mps) {
                chart.draw_series(DashedLineSeries::new(
                    vec![(b.mps, 0.0), (b.mps, 1.0)],
                    2,
                    4,
                    color.stroke_width(2),
                ))?;
            }
            entries.push((
                format!(
                    "{level} % success: {} {:.2} m/s, a bound, not a value",
                    b.op.symbol(),
                    b.mps
                ),
                Glyph::Dashed(color),
            ));
        }
        key(&strip, &entries, 2, 12)?;
        let mut chart = ChartBuilder::on(&right)
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(50)
            .build_cartesian_2d(-180.0..180.0, 0.0..1.0)?;
        chart
            .configure_mesh()
            .y_label_formatter(&|p| format!("{:.0} %", 100.0 * p))
            .x_labels(9)
            .x_desc("wind from, relative to the first leg (deg; 0 ahead, 90 left)")
            .y_desc("mission success")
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
    let failed = o.failed();
    let (u0, u1) = bins_span(&bins);
    // The failures by outcome, those that occurred (every outcome has its
    // count in the legends).
    let kinds: Vec<String> = Outcome::ALL
        .iter()
        .filter(|&&k| k != Outcome::Completed && o.get(k) > 0)
        .map(|&k| format!("{} {}", o.get(k), k.words()))
        .collect();
    let kinds = if kinds.is_empty() {
        String::new()
    } else {
        format!(" ({})", kinds.join(", "))
    };
    svg(W, 520, |root| {
        let root = root.titled(
            &format!(
                "Failure breakdown: {failed} of {} trajectories failed{kinds}",
                d.results.len(),
            ),
            (FONT, 17),
        )?;
        // One key for both panels, above them.
        let entries: Vec<(String, Glyph)> = Outcome::ALL
            .iter()
            .map(|&k| {
                (
                    format!("{} ({})", outcome_label(k), o.get(k)),
                    Glyph::Block(outcome_color(k), 0.7),
                )
            })
            .collect();
        let root = keyed(&root, &entries, 3, 12)?;
        let (left, right) = root.split_horizontally(W / 2);
        let mut chart = ChartBuilder::on(&left)
            .caption("outcome by the trajectory's mean wind speed", (FONT, 15))
            .margin(12)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(u0..u1, 0.0..1.0)?;
        chart
            .configure_mesh()
            .y_label_formatter(&|y| format!("{:.0} %", 100.0 * y))
            .x_desc("trajectory's mean wind speed (m/s)")
            .y_desc("share of the bin's trajectories")
            .draw()?;
        for (k, outcome) in Outcome::ALL.iter().enumerate() {
            let color = outcome_color(*outcome);
            chart.draw_series(bins.iter().zip(&counts).filter_map(|(b, c)| {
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
        }
        let top = progress
            .iter()
            .map(|c| c.iter().sum::<usize>())
            .max()
            .unwrap_or(0)
            .max(1) as f64
            * 1.08;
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
            chart.draw_series(progress.iter().enumerate().filter(|(_, c)| c[k] > 0).map(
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
            ))?;
        }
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
        * 1.05;
    let climate = match d.summary.wind_speed {
        SpeedDistribution::Measured { mean_mps } => {
            format!("record mean over the allowed starts: {mean_mps:.2} m/s")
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
            format!("climate: Weibull k = {k:.2}, c = {c_mps:.2} m/s{calms}")
        }
        SpeedDistribution::Fixed { speed_mps } => format!("climate: fixed {speed_mps} m/s"),
    };
    let entries = [
        ("sampled".to_string(), Glyph::Block(BLUE, 0.45)),
        (climate, Glyph::Line(RED_)),
    ];
    svg(W, 500, |root| {
        let root = root.titled(
            &format!("Per-trajectory mean wind speed: {} trajectories", v.len()),
            (FONT, 20),
        )?;
        let root = keyed(&root, &entries, 2, 13)?;
        let mut chart = ChartBuilder::on(&root)
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(0.0..hi, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc("mean wind speed (m/s)")
            .y_desc("probability density (s/m)")
            .draw()?;
        chart.draw_series(density.iter().enumerate().map(|(i, &c)| {
            let x = i as f64 * width;
            Rectangle::new([(x, 0.0), (x + width, c)], BLUE.mix(0.45).filled())
        }))?;
        match d.summary.wind_speed {
            SpeedDistribution::Measured { mean_mps: u }
            | SpeedDistribution::Fixed { speed_mps: u } => {
                chart.draw_series(LineSeries::new(
                    vec![(u, 0.0), (u, top)],
                    RED_.stroke_width(2),
                ))?;
            }
            SpeedDistribution::Weibull { .. } => {
                chart.draw_series(LineSeries::new(curve, RED_.stroke_width(2)))?;
            }
        }
        Ok(())
    })
}
