//! Figures of a run in a measured climate: the record's wind beside the
//! sampled starts' (so that the resampling can be seen to be faithful), and
//! mission success by month and by hour of day of the start.

use super::toolkit::{
    draw_rates, keyed, legend, rates, rates_key, svg, Glyph, Plot, BLUE, FONT, GREY, ORANGE,
};
use crate::model::flight::Outcome;
use crate::model::wind::fit::{sector_of, SECTORS};
use crate::report::data::RunData;
use crate::summary::{RecordSummary, CALM_MPS, RECORD_SPEED_BIN_MPS};
use chrono::{Datelike, Timelike};
use plotters::prelude::*;

const W: u32 = 960;

/// The sampled starts' sector fractions (calms apart) and speed fractions in
/// the record summary's bins.
fn sampled(d: &RunData, bins: usize) -> (Vec<f64>, Vec<f64>, f64, usize) {
    let starts: Vec<_> = d.results.iter().filter_map(|r| r.start).collect();
    let n = starts.len().max(1) as f64;
    let mut sectors = vec![0.0; SECTORS];
    let mut speeds = vec![0.0; bins];
    let mut calm = 0.0;
    for s in &starts {
        if s.speed_mps < CALM_MPS {
            calm += 1.0 / n;
        } else {
            sectors[sector_of(s.from_deg)] += 1.0 / n;
        }
        let b = ((s.speed_mps / RECORD_SPEED_BIN_MPS) as usize).min(bins - 1);
        speeds[b] += 1.0 / n;
    }
    (sectors, speeds, calm, starts.len())
}

/// Wind rose (12 sectors) and speed distribution of the record over the
/// allowed start times beside those of the sampled starts.
pub fn record_wind(d: &RunData, r: &RecordSummary) -> Plot<String> {
    let bins = r.speed_frac.len().max(1);
    let (sectors, speeds, calm, n) = sampled(d, bins);
    svg(W, 480, |root| {
        let root = root.titled(
            &format!(
                "Measured climate: the record over the allowed starts ({:.0} days) and the {n} sampled starts, at {} m",
                r.allowed_start_days, r.altitude_m
            ),
            (FONT, 17),
        )?;
        let (left, right) = root.split_horizontally(W / 2);
        let top = sectors
            .iter()
            .chain(r.sector_frac.iter())
            .cloned()
            .fold(0.01, f64::max)
            * 1.2;
        let mut chart = ChartBuilder::on(&left)
            .caption(
                format!(
                    "Wind rose (calm below {CALM_MPS} m/s: record {:.1} %, sampled {:.1} %)",
                    100.0 * r.calm_frac,
                    100.0 * calm
                ),
                (FONT, 14),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(-15.0..345.0, 0.0..100.0 * top)?;
        chart
            .configure_mesh()
            .x_labels(13)
            .x_label_formatter(&|x| format!("{x:.0}"))
            .x_desc("wind from (deg, sector centre)")
            .y_desc("share of starts (%)")
            .draw()?;
        chart
            .draw_series((0..SECTORS).map(|i| {
                let c = 30.0 * i as f64;
                Rectangle::new(
                    [(c - 13.0, 0.0), (c, 100.0 * r.sector_frac[i])],
                    GREY.mix(0.55).filled(),
                )
            }))?
            .label("record")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], GREY.mix(0.55).filled())
            });
        chart
            .draw_series((0..SECTORS).map(|i| {
                let c = 30.0 * i as f64;
                Rectangle::new([(c, 0.0), (c + 13.0, 100.0 * sectors[i])], BLUE.filled())
            }))?
            .label("sampled starts")
            .legend(|(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.filled()));
        legend(&mut chart, SeriesLabelPosition::UpperLeft, 12)?;

        let hi = bins as f64 * RECORD_SPEED_BIN_MPS;
        let density = |f: f64| f / RECORD_SPEED_BIN_MPS;
        let top = speeds
            .iter()
            .chain(r.speed_frac.iter())
            .map(|&f| density(f))
            .fold(0.01, f64::max)
            * 1.15;
        let mut chart = ChartBuilder::on(&right)
            .caption(
                format!(
                    "Mean wind speed at the start (record x {:.3}: {})",
                    r.height_factor, r.shear
                ),
                (FONT, 14),
            )
            .margin(10)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d(0.0..hi, 0.0..top)?;
        chart
            .configure_mesh()
            .x_desc(format!("mean wind speed at {} m (m/s)", r.altitude_m))
            .y_desc("probability density (s/m)")
            .draw()?;
        chart
            .draw_series(speeds.iter().enumerate().map(|(i, &f)| {
                let x = i as f64 * RECORD_SPEED_BIN_MPS;
                Rectangle::new(
                    [(x, 0.0), (x + RECORD_SPEED_BIN_MPS, density(f))],
                    BLUE.mix(0.45).filled(),
                )
            }))?
            .label("sampled starts")
            .legend(|(x, y)| {
                Rectangle::new([(x, y - 5), (x + 20, y + 5)], BLUE.mix(0.45).filled())
            });
        let mut step = Vec::new();
        for (i, &f) in r.speed_frac.iter().enumerate() {
            let x = i as f64 * RECORD_SPEED_BIN_MPS;
            step.push((x, density(f)));
            step.push((x + RECORD_SPEED_BIN_MPS, density(f)));
        }
        chart
            .draw_series(LineSeries::new(step, BLACK.stroke_width(2)))?
            .label("record")
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::UpperRight, 12)?;
        Ok(())
    })
}

/// Success probability by month and by hour of day of the start (local
/// clock), each with its 95 % Wilson interval and trajectory count.
pub fn success_calendar(d: &RunData) -> Plot<String> {
    let mut by_month = vec![(0.0, 0usize, 0usize); 12];
    let mut by_hour = vec![(0.0, 0usize, 0usize); 24];
    for (i, m) in by_month.iter_mut().enumerate() {
        m.0 = (i + 1) as f64;
    }
    for (i, h) in by_hour.iter_mut().enumerate() {
        h.0 = i as f64 + 0.5;
    }
    let mut n = 0;
    for r in &d.results {
        let Some(local) = r.start.and_then(|s| s.local_s) else {
            continue;
        };
        let t = crate::model::wind::record::local_time(local);
        let ok = (r.outcome == Outcome::Completed) as usize;
        by_month[t.month0() as usize].1 += ok;
        by_month[t.month0() as usize].2 += 1;
        by_hour[t.hour() as usize].1 += ok;
        by_hour[t.hour() as usize].2 += 1;
        n += 1;
    }
    svg(W, 490, |root| {
        let root = root.titled(
            &format!("Mission success by the start's month and hour of day (local clock), {n} trajectories"),
            (FONT, 17),
        )?;
        let mut entries = vec![(
            "trajectories started (right axis)".to_string(),
            Glyph::Block(ORANGE, 0.3),
        )];
        entries.extend(rates_key());
        let root = keyed(&root, &entries, 3, 12)?;
        let (left, right) = root.split_horizontally(W / 2);
        for (area, groups, x0, x1, desc) in [
            (
                &left,
                &by_month,
                0.5,
                12.5,
                "month of the start (1 = January)",
            ),
            (
                &right,
                &by_hour,
                0.0,
                24.0,
                "hour of day of the start (local clock)",
            ),
        ] {
            let mut chart = ChartBuilder::on(area)
                .margin(12)
                .x_label_area_size(45)
                .y_label_area_size(60)
                .right_y_label_area_size(50)
                .build_cartesian_2d(x0..x1, 0.0..1.0)?
                .set_secondary_coord(
                    x0..x1,
                    0.0..(groups.iter().map(|g| g.2).max().unwrap_or(1) as f64 * 3.0).max(1.0),
                );
            chart
                .configure_mesh()
                .x_labels(if x1 > 20.0 { 13 } else { 12 })
                .x_label_formatter(&|x| format!("{x:.0}"))
                .x_desc(desc)
                .y_desc("mission success")
                .y_label_formatter(&|p| format!("{:.0} %", 100.0 * p))
                .draw()?;
            chart
                .configure_secondary_axes()
                .y_label_formatter(&|y| format!("{y:.0}"))
                .y_desc("trajectories started")
                .draw()?;
            chart.draw_secondary_series(groups.iter().filter(|g| g.2 > 0).map(|g| {
                Rectangle::new(
                    [(g.0 - 0.35, 0.0), (g.0 + 0.35, g.2 as f64)],
                    ORANGE.mix(0.3).filled(),
                )
            }))?;
            draw_rates(&mut chart, &rates(groups), 0.25)?;
        }
        Ok(())
    })
}
