//! The aerodynamic table (`skysail table plot`).

use super::toolkit::BLUE;
use super::toolkit::*;
use plotters::prelude::*;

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
