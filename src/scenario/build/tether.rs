//! The tether and its winch, and the checks that the line can reach
//! the path and that its stiffness fits the step.

use super::*;
use crate::model::vertical::{Buoyancy, Vertical};

/// Density of polyester fibre, kg/m^3 (a line's default mass is a solid
/// one of its diameter).
pub const POLYESTER_KG_M3: f64 = 1380.0;

/// The tether of `[tether]`, if any (the stability check needs the mass and
/// comes with `check_tether`, once the plan is built).
pub fn tether(c: &Check, t: &Option<TetherFile>, design: &Design) -> Result<Option<Tether>> {
    let Some(t) = t else { return Ok(None) };
    let anchor = match (&t.anchor_m, &t.anchor_path_m, t.anchor_speed_mps) {
        (Some(p), None, None) => {
            for (i, x) in p.iter().enumerate() {
                c.range(&format!("tether.anchor_m[{i}]"), *x, -1e7, 1e7, false, "m")?;
            }
            Anchor::Fixed(*p)
        }
        (None, Some(pts), Some(v)) => {
            if pts.len() < 2 || pts.len() > 10_000 {
                return Err(c.fail(
                    "tether.anchor_path_m",
                    format!("{} points", pts.len()),
                    "must have 2 to 10000 points",
                ));
            }
            for (i, p) in pts.iter().enumerate() {
                for (j, x) in p.iter().enumerate() {
                    c.range(&format!("tether.anchor_path_m[{i}][{j}]"), *x, -1e7, 1e7, false, "m")?;
                }
            }
            Anchor::Towed {
                points_m: pts.clone(),
                speed_mps: c.range("tether.anchor_speed_mps", v, 0.0, 40.0, false, "m/s")?,
            }
        }
        _ => {
            return Err(c.fail(
                "tether",
                "anchor",
                "give anchor_m = [x, y] for a fixed anchor, or anchor_path_m = [[x, y], ...] with anchor_speed_mps for a towed one",
            ))
        }
    };
    let hull_len = 2.0 * design.hull.semi_length_m;
    Ok(Some(Tether {
        anchor,
        attach_from_nose_m: c.range(
            "tether.attach_from_nose_m",
            t.attach_from_nose_m,
            0.0,
            hull_len,
            false,
            "m (on the hull)",
        )?,
        length_m: match t.length_m {
            Some(l) => Some(c.range(
                "tether.length_m",
                l,
                crate::model::tether::MIN_LENGTH_M,
                t.max_length_m,
                false,
                "m (within the drum, max_length_m)",
            )?),
            None => None,
        },
        max_length_m: c.range(
            "tether.max_length_m",
            t.max_length_m,
            design.altitude_m,
            1e5,
            true,
            "m (longer than the altitude)",
        )?,
        ea_n: c.positive("tether.ea_n", t.ea_n, 1.0, 1e9, "N")?,
        damping_n_s_per_m: c.range(
            "tether.damping_n_s_per_m",
            t.damping_n_s_per_m,
            0.0,
            1e7,
            false,
            "N s/m",
        )?,
        diameter_m: c.range("tether.diameter_m", t.diameter_m, 0.0, 0.1, false, "m")?,
        drag_coefficient: c.range(
            "tether.drag_coefficient",
            t.drag_coefficient,
            0.0,
            3.0,
            false,
            "",
        )?,
        mass_per_length_kg_m: c.range(
            "tether.mass_per_length_kg_m",
            t.mass_per_length_kg_m.unwrap_or(
                POLYESTER_KG_M3 * std::f64::consts::FRAC_PI_4 * t.diameter_m * t.diameter_m,
            ),
            0.0,
            10.0,
            false,
            "kg/m",
        )?,
        ground_friction: c.range(
            "tether.ground_friction",
            t.ground_friction,
            0.0,
            2.0,
            false,
            "(a Coulomb coefficient; 0 frictionless)",
        )?,
        free_lift_n: c.positive("tether.free_lift_n", t.free_lift_n, 0.1, 1e6, "N")?,
        reel_speed_mps: c.range(
            "tether.reel_speed_mps",
            t.reel_speed_mps,
            0.0,
            20.0,
            false,
            "m/s",
        )?,
        reel_accel_mps2: c.range(
            "tether.reel_accel_mps2",
            t.reel_accel_mps2,
            0.0,
            20.0,
            false,
            "m/s^2",
        )?,
        // Electric winches convert at 0.6 to 0.95; below 5 % the winch's
        // energy would be mostly loss and its figure meaningless.
        winch_efficiency: c.range(
            "tether.winch_efficiency",
            t.winch_efficiency,
            0.05,
            1.0,
            true,
            "",
        )?,
        regenerative: t.regenerative,
    }))
}

/// The vertical balance of `[aerostat.vertical]` (on by default for a
/// tethered design and with buoyancy control), its floor from
/// `mission.floor_altitude_m`. A free lift given there is the design's,
/// tethered or not (the tether's then follows it).
pub fn vertical(
    c: &Check,
    f: &crate::scenario::file::ScenarioFile,
    design: &Design,
    tether: &mut Option<Tether>,
) -> Result<Option<Vertical>> {
    let v = &f.aerostat.vertical;
    if !v
        .enabled
        .unwrap_or(tether.is_some() || v.buoyancy.is_some())
    {
        if v.buoyancy.is_some() {
            return Err(c.fail(
                "aerostat.vertical.buoyancy",
                "given",
                "needs the vertical balance: set aerostat.vertical.enabled = true",
            ));
        }
        return Ok(None);
    }
    let free_lift_n = match (tether.as_mut(), v.free_lift_n) {
        (Some(t), Some(l)) => {
            t.free_lift_n =
                c.positive("aerostat.vertical.free_lift_n", l, 0.1, 1e6, "N (tethered)")?;
            l
        }
        (Some(t), None) => t.free_lift_n,
        (None, l) => c.range(
            "aerostat.vertical.free_lift_n",
            l.unwrap_or(0.0),
            -1e6,
            1e6,
            false,
            "N",
        )?,
    };
    let h = design.altitude_m;
    let floor_m = c.range(
        "mission.floor_altitude_m",
        f.mission
            .floor_altitude_m
            .unwrap_or(design.hull.semi_diameter_m),
        0.0,
        h,
        false,
        &format!("m (the flight altitude is {h} m)"),
    )?;
    let buoyancy = match &v.buoyancy {
        None => None,
        Some(b) => {
            let max = c.range(
                "aerostat.vertical.buoyancy.max_free_lift_n",
                b.max_free_lift_n.unwrap_or(free_lift_n),
                -1e6,
                1e6,
                false,
                "N",
            )?;
            let min = c.range(
                "aerostat.vertical.buoyancy.min_free_lift_n",
                b.min_free_lift_n,
                -1e6,
                max,
                false,
                &format!("N (at most max_free_lift_n = {max} N)"),
            )?;
            if free_lift_n < min || free_lift_n > max {
                return Err(c.fail(
                    "aerostat.vertical.buoyancy",
                    format!("range [{min}, {max}] N"),
                    format!("must hold the design's free lift {free_lift_n} N"),
                ));
            }
            let (raise, lower) = match (b.cost_j_per_n, b.raise_j_per_n, b.lower_j_per_n) {
                (Some(_), Some(_), _) | (Some(_), _, Some(_)) => {
                    return Err(c.fail(
                        "aerostat.vertical.buoyancy.cost_j_per_n",
                        "given with raise_j_per_n or lower_j_per_n",
                        "sets both directions at once: give it alone, or the two directions",
                    ))
                }
                (Some(both), None, None) => (both, both),
                (None, r, l) => (
                    r.unwrap_or(crate::model::vertical::RAISE_J_PER_N),
                    l.unwrap_or(crate::model::vertical::LOWER_J_PER_N),
                ),
            };
            // Each direction's energy, named as the file gave it.
            let law = |direction: &str, v: f64| {
                let name = if b.cost_j_per_n.is_some() {
                    "cost_j_per_n"
                } else {
                    direction
                };
                c.range(
                    &format!("aerostat.vertical.buoyancy.{name}"),
                    v,
                    -1e6,
                    1e6,
                    false,
                    "J/N",
                )
            };
            let raise = law("raise_j_per_n", raise)?;
            let lower = law("lower_j_per_n", lower)?;
            if raise + lower < 0.0 {
                return Err(c.fail(
                    "aerostat.vertical.buoyancy",
                    format!(
                        "raise_j_per_n = {} and lower_j_per_n = {}",
                        crate::input::number(raise),
                        crate::input::number(lower)
                    ),
                    "their sum must not be negative: raising and lowering a newton again \
                     would give energy for nothing",
                ));
            }
            Some(Buoyancy {
                min_free_lift_n: min,
                max_free_lift_n: max,
                rate_n_per_s: c.positive(
                    "aerostat.vertical.buoyancy.rate_n_per_s",
                    b.rate_n_per_s,
                    1e-3,
                    1e5,
                    "N/s",
                )?,
                raise_j_per_n: raise,
                lower_j_per_n: lower,
                hold_frequency_rad_s: c.positive(
                    "aerostat.vertical.buoyancy.hold_frequency_rad_s",
                    b.hold_frequency_rad_s,
                    1e-3,
                    5.0,
                    "rad/s",
                )?,
                deadband_n: c.range(
                    "aerostat.vertical.buoyancy.deadband_n",
                    b.deadband_n,
                    0.0,
                    1e4,
                    false,
                    "N",
                )?,
                band_m: c.range(
                    "aerostat.vertical.buoyancy.band_m",
                    b.band_m,
                    0.0,
                    0.5 * (h - floor_m),
                    false,
                    &format!(
                        "m (at most half the {} m between the floor and the flight altitude)",
                        crate::input::number(h - floor_m)
                    ),
                )?,
            })
        }
    };
    Ok(Some(Vertical {
        free_lift_n,
        drag_coefficient: c.range(
            "aerostat.vertical.drag_coefficient",
            v.drag_coefficient
                .unwrap_or(crate::model::vertical::VERTICAL_DRAG_COEFFICIENT),
            0.0,
            5.0,
            false,
            "",
        )?,
        floor_m,
        buoyancy,
    }))
}

/// Largest omega dt of the tether's spring on the aerostat: RK4 is stable
/// to 2.8, and accurate (a few per mille per period) below 1.
pub const TETHER_MAX_OMEGA_DT: f64 = 1.0;

/// Refuses a step the tether's stiffness or damping would make inaccurate:
/// the line's spring k = EA / L0 at its shortest (the altitude) on the
/// aerostat's effective mass at the attachment point,
/// m_eff = 1 / (1 / m_lateral + arm^2 / I), must keep omega dt = sqrt(k /
/// m_eff) dt and the damping's c dt / m_eff within `TETHER_MAX_OMEGA_DT`.
pub fn check_tether(c: &Check, plan: &crate::model::Plan) -> Result<()> {
    let Some(t) = &plan.tether else { return Ok(()) };
    check_reach(c, plan, t)?;
    let m = &plan.mass;
    let lateral = (m.mass_kg + m.added_lateral_kg).min(m.mass_kg + m.added_axial_kg);
    let arm = plan.design.hull.cg_from_nose_m - t.attach_from_nose_m;
    let m_eff = 1.0 / (1.0 / lateral + arm * arm / (m.inertia_kg_m2 + m.added_inertia_kg_m2));
    let k = t.ea_n
        / plan
            .design
            .altitude_m
            .max(crate::model::tether::MIN_LENGTH_M);
    let dt = plan.mission.step_s;
    let omega = (k / m_eff).sqrt();
    if omega * dt > TETHER_MAX_OMEGA_DT {
        let max_dt = TETHER_MAX_OMEGA_DT / omega;
        let max_ea = (TETHER_MAX_OMEGA_DT / dt).powi(2) * m_eff * plan.design.altitude_m;
        return Err(c.fail(
            "mission.step_s, tether.ea_n",
            format!("step_s = {dt} s with ea_n = {} N", t.ea_n),
            format!(
                "the line's spring (k = EA / altitude = {k:.0} N/m on an effective mass of {m_eff:.1} kg) oscillates at {omega:.2} rad/s, and RK4 needs omega dt <= {TETHER_MAX_OMEGA_DT} (here {:.2}): use step_s <= {max_dt:.4} s, or ea_n <= {max_ea:.3e} N (a softer line)",
                omega * dt
            ),
        ));
    }
    let rate = t.damping_n_s_per_m / m_eff;
    if rate * dt > TETHER_MAX_OMEGA_DT {
        return Err(c.fail(
            "mission.step_s, tether.damping_n_s_per_m",
            format!("step_s = {dt} s with damping_n_s_per_m = {}", t.damping_n_s_per_m),
            format!(
                "the line's damping on an effective mass of {m_eff:.1} kg decays at {rate:.1} 1/s, and RK4 needs rate dt <= {TETHER_MAX_OMEGA_DT}: use step_s <= {:.4} s or damping_n_s_per_m <= {:.0}",
                TETHER_MAX_OMEGA_DT / rate,
                TETHER_MAX_OMEGA_DT / dt * m_eff
            ),
        ));
    }
    Ok(())
}

/// Distance from `p` to the segment `a`-`b`, m.
pub(super) fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let u = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - u * d[0]).hypot(p[1] - a[1] - u * d[1])
}

/// Shortest distance between two polylines (a single point is a polyline
/// of one segment of length 0), m.
pub(super) fn polyline_gap(p: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
    let segs = |v: &[[f64; 2]]| -> Vec<([f64; 2], [f64; 2])> {
        if v.len() == 1 {
            vec![(v[0], v[0])]
        } else {
            v.windows(2).map(|w| (w[0], w[1])).collect()
        }
    };
    let mut best = f64::INFINITY;
    for (a, b) in segs(p) {
        for (c, d) in segs(q) {
            let side = |p: [f64; 2], s: [f64; 2], e: [f64; 2]| {
                (e[0] - s[0]) * (p[1] - s[1]) - (e[1] - s[1]) * (p[0] - s[0])
            };
            let crosses =
                side(c, a, b) * side(d, a, b) < 0.0 && side(a, c, d) * side(b, c, d) < 0.0;
            if crosses {
                return 0.0;
            }
            // Two segments that do not cross are closest at an end point.
            for (x, (s0, s1)) in [(a, (c, d)), (b, (c, d)), (c, (a, b)), (d, (a, b))] {
                best = best.min(to_segment(x, s0, s1));
            }
        }
    }
    best
}

/// Refuses an anchor the line cannot reach the path from: the ground
/// distance from the anchor (or the towing vehicle's path) to the mission
/// path must be within sqrt(L^2 - h^2), with L the drum's length stretched
/// by the free lift (L_max (1 + F_lift / EA)) and h the altitude.
pub(super) fn check_reach(c: &Check, plan: &crate::model::Plan, t: &Tether) -> Result<()> {
    let stretched = t.max_length_m * (1.0 + t.free_lift_n / t.ea_n);
    let h = plan.design.altitude_m;
    let reach = (stretched * stretched - h * h).max(0.0).sqrt();
    let (field, anchor): (&str, Vec<[f64; 2]>) = match &t.anchor {
        Anchor::Fixed(p) => ("tether.anchor_m", vec![*p]),
        Anchor::Towed { points_m, .. } => ("tether.anchor_path_m", points_m.clone()),
    };
    let gap = polyline_gap(&anchor, &plan.path.waypoints);
    if gap > reach {
        return Err(c.fail(
            field,
            format!("{gap:.1} m from the path"),
            format!(
                "must be within the line's reach of the path: {reach:.1} m on the ground \
                 (max_length_m = {} m, stretched by the free lift to {stretched:.1} m, at an altitude of {h} m); \
                 move the anchor or lengthen max_length_m",
                t.max_length_m
            ),
        ));
    }
    Ok(())
}
