//! Lane versions of the controller: twins of `control::control_begin`,
//! `control::control_allocate` and `engines::engine_power`, operation for
//! operation.

use super::dynamics::{
    aero_force_at, airflow, table_at, table_lookup, table_row, Airflow, Body, Controls, State,
    TetherLoad,
};
use super::path::Tracking;
use super::{fast_atan2, wrap_pi, L, M, V2};
use crate::model::aero::Lookup;
use crate::model::control::{
    self as scalar, Mode, CONFLICT_AIRSPEED_MPS, HOLD_AT_RAD, HOLD_FROM_RAD, SAIL_CANDIDATES,
    SLOPE_PROBE_RAD, VANE_AIRSPEED_MPS,
};
use crate::model::engines::{EngineParams, VRS_COEFFS};
use crate::model::real::Real;

/// `control::ControlParams` of N trajectories of one run (the mode is the
/// run's).
#[derive(Clone, Copy, Debug)]
pub struct ControlParams<R, const N: usize> {
    pub mode: Mode,
    pub q: L<R, N>,
    pub lookahead: L<R, N>,
    pub k_v: L<R, N>,
    pub max_force: L<R, N>,
    pub k_p: L<R, N>,
    pub k_d: L<R, N>,
    pub max_yaw_rate: L<R, N>,
    pub max_yaw_accel: L<R, N>,
    pub max_hull_angle: L<R, N>,
    pub mass: L<R, N>,
    pub sail_max: L<R, N>,
    pub sail_step: L<R, N>,
    pub force_ref: L<R, N>,
    pub soft_force: L<R, N>,
}

impl<R: Real, const N: usize> ControlParams<R, N> {
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::ControlParams<R>) -> Self {
        let p: [scalar::ControlParams<R>; N] = std::array::from_fn(&mut f);
        Self {
            mode: p[0].mode,
            q: L::from_fn(|i| p[i].q),
            lookahead: L::from_fn(|i| p[i].lookahead),
            k_v: L::from_fn(|i| p[i].k_v),
            max_force: L::from_fn(|i| p[i].max_force),
            k_p: L::from_fn(|i| p[i].k_p),
            k_d: L::from_fn(|i| p[i].k_d),
            max_yaw_rate: L::from_fn(|i| p[i].max_yaw_rate),
            max_yaw_accel: L::from_fn(|i| p[i].max_yaw_accel),
            max_hull_angle: L::from_fn(|i| p[i].max_hull_angle),
            mass: L::from_fn(|i| p[i].mass),
            sail_max: L::from_fn(|i| p[i].sail_max),
            sail_step: L::from_fn(|i| p[i].sail_step),
            force_ref: L::from_fn(|i| p[i].force_ref),
            soft_force: L::from_fn(|i| p[i].soft_force),
        }
    }
}

/// Keeps `x` within [lo, hi] (hi wins if they cross), as `control::clamp`.
#[inline(always)]
fn clamp<R: Real, const N: usize>(x: L<R, N>, lo: L<R, N>, hi: L<R, N>) -> L<R, N> {
    x.max(lo).min(hi)
}

/// Twin of `control::line_rest`.
#[inline(always)]
fn line_rest<R: Real, const N: usize>(
    v: V2<R, N>,
    radial: V2<R, N>,
    hold_min: L<R, N>,
    hold_max: L<R, N>,
) -> V2<R, N> {
    let wanted = -v.dot(radial);
    v + radial.scale(clamp(wanted, hold_min, hold_max))
}

/// Twin of `engines::engine_power`.
#[inline(always)]
pub fn engine_power<R: Real, const N: usize>(
    p: &EngineParams<R>,
    thrust: L<R, N>,
    axial_airspeed: L<R, N>,
) -> L<R, N> {
    let zero = L::zero();
    let t = thrust.abs();
    let v = L::select(thrust.lt(zero), -axial_airspeed, axial_airspeed);
    let vh2 = t / L::splat(p.two_rho_area);
    let half = L::c(0.5) * v;
    let vi_up = -half + (half * half + vh2).sqrt();
    let vh = vh2.sqrt();
    let windmill = v.le(L::c(-2.0) * vh);
    let x = v / vh;
    let c = VRS_COEFFS;
    let vi_down =
        vh * (L::c(c[0]) + x * (L::c(c[1]) + x * (L::c(c[2]) + x * (L::c(c[3]) + x * L::c(c[4])))));
    let up = v.ge(zero);
    let vi = L::select(up, vi_up, vi_down);
    let power = (t * (v + vi) * L::splat(p.inv_efficiency)).max(zero);
    L::select(!up & windmill, zero, power)
}

/// Twin of `control::control_begin`: the controller's stages 1 and 2 of N
/// trajectories, both sides of every branch computed and selected.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn control_begin<R: Real, const N: usize>(
    cp: &ControlParams<R, N>,
    ep: &EngineParams<R>,
    table: &Lookup<R>,
    body: &Body<R, N>,
    s: &State<R, N>,
    wind: V2<R, N>,
    track: &Tracking<R, N>,
    prev: &Controls<R, N>,
    abandoned: M<N>,
    line: &TetherLoad<R, N>,
) -> Allocation<R, N> {
    let zero = L::zero();
    let one = L::one();
    let half = L::c(0.5);

    // 1. Guidance.
    let course_angle = track.tangent.angle() + fast_atan2(-track.cross_track, cp.lookahead);
    let course = V2::from_angle(course_angle);
    let air = airflow(s.heading, wind - s.vel);
    let upwind = -air.flow;
    let v2 = air.speed * air.speed;
    let w_air = v2 / (v2 + one);
    let reversible = ep.min_thrust < R::zero();
    let tailwind = (wind - course.scale(track.speed)).dot(course);
    let lead = if reversible {
        V2::select(tailwind.gt(L::c(CONFLICT_AIRSPEED_MPS)), -course, course)
    } else {
        course
    };
    let to_course = wrap_pi(lead.angle() - s.heading);
    let force_for = |scale: L<R, N>| {
        let speed = track.speed * scale;
        let v_des = course.scale(speed);
        let ahead = track.tangent.perp().scale(track.curvature * speed * speed);
        let f = ((v_des - s.vel).scale(cp.k_v) + ahead).scale(cp.mass);
        let n = f.norm();
        V2::select(n.gt(cp.max_force), f.scale(cp.max_force / n), f)
    };
    let mut f_req = V2::select(abandoned, V2::zero(), force_for(one));
    let line_rest = |v: V2<R, N>| line_rest(v, line.radial, line.hold_min, line.hold_max);
    let line_across = line.force - line.radial.scale(line.force.dot(line.radial));

    // 2. Heading reference.
    let aligned = table_row(table, zero, air.speed);
    let drag = table_at(table, &aligned, zero)[0] * body.drag_scale;
    let need = line_rest(f_req - line_across + upwind.scale(drag));
    let need_axial = need.dot(upwind);
    let sail_on = cp.mode != Mode::Engines;
    let sail_lift = if sail_on {
        half * table_at(table, &aligned, cp.sail_max)[1].abs()
    } else {
        zero
    };
    let lateral = need.dot(upwind.perp());
    let need_lateral = lateral - clamp(lateral, -sail_lift, sail_lift);
    let taut = line.tension.gt(zero);
    let d = L::c(SLOPE_PROBE_RAD);
    let mut offset = L::select(
        need_axial.ge(zero),
        fast_atan2(need_lateral, need_axial + cp.soft_force),
        zero,
    );
    if taut.any() {
        let slope = (table_lookup(table, d, zero, air.speed)[1]
            - table_lookup(table, -d, zero, air.speed)[1])
            .abs()
            / (d + d);
        let tilt = need_lateral / (slope + need_axial.abs() + cp.soft_force);
        offset = L::select(taut, tilt, offset);
    }
    let munk = table_lookup(table, cp.max_hull_angle, zero, air.speed)[2].abs();
    let authority = L::c(0.5) * L::splat(ep.max_thrust - ep.min_thrust) * body.arm;
    let max_angle = cp.max_hull_angle * (authority / munk.max(authority)).min(one);
    let to_wind = wrap_pi(clamp(offset, -max_angle, max_angle) - air.beta);
    let mut to_need = wrap_pi(need.angle() - s.heading);
    if reversible {
        let flip = to_need.abs().gt(L::splat(R::FRAC_PI_2())) & need.dot(lead).lt(zero);
        to_need = L::select(flip, wrap_pi(to_need + L::splat(R::PI())), to_need);
    }
    let n2 = need.dot(need);
    let w_need = n2 / (n2 + cp.soft_force * cp.soft_force);
    let light = one - w_air;
    let turn = w_air * to_wind + light * (w_need * to_need + (one - w_need) * to_course);
    let hold = clamp(
        (L::c(HOLD_AT_RAD) - turn.abs()) / L::c(HOLD_AT_RAD - HOLD_FROM_RAD),
        zero,
        one,
    );
    let hold = one - track.stopping * (one - hold);
    let slowed = hold.lt(one) & !abandoned;
    if slowed.any() {
        f_req = V2::select(slowed, force_for(hold), f_req);
    }
    let widen = one + L::c(4.0) * v2;
    let accel_limit = cp.max_yaw_accel * widen;
    let stop_rate = (L::c(2.0) * accel_limit * turn.abs()).sqrt();
    let rate_limit = (cp.max_yaw_rate * widen).min(stop_rate);
    let rate = clamp(cp.k_p / cp.k_d * turn, -rate_limit, rate_limit);
    let yaw_accel = cp.k_d * (rate - s.yaw_rate);
    let yaw_accel = L::select(
        (yaw_accel * s.yaw_rate).ge(zero),
        clamp(yaw_accel, -accel_limit, accel_limit),
        yaw_accel,
    );

    // 3. The allocation's limits.
    let axis = V2::from_angle(s.heading);
    let axial_airspeed = (s.vel - wind).dot(axis);
    let engines_on = cp.mode != Mode::Sail;
    let slew = L::splat(ep.slew_per_period);
    let (t_min, t_max) = (L::splat(ep.min_thrust), L::splat(ep.max_thrust));
    let (lo1, hi1) = ((prev.f1 - slew).max(t_min), (prev.f1 + slew).min(t_max));
    let (lo2, hi2) = ((prev.f2 - slew).max(t_min), (prev.f2 + slew).min(t_max));
    let t_guess = half * (prev.f1.abs() + prev.f2.abs()).max(one);
    let w_per_n = engine_power(ep, t_guess, axial_airspeed) / t_guess;
    let shrink = half * cp.q * w_per_n * cp.force_ref * cp.force_ref;
    let inv_ref2 = one / (cp.force_ref * cp.force_ref);
    let tol = L::splat(R::c(1e-3) * ep.max_thrust);
    let m_damp = body.yaw_damping * air.speed * s.yaw_rate;
    let w_vane = v2 / (v2 + L::c(VANE_AIRSPEED_MPS * VANE_AIRSPEED_MPS));
    let vane = if taut.any() {
        let stable = table_lookup(table, d, zero, air.speed)[2].lt(table_lookup(
            table,
            L::c(-SLOPE_PROBE_RAD),
            zero,
            air.speed,
        )[2]);
        taut & air.beta.abs().lt(cp.max_hull_angle) & stable
    } else {
        M::splat(false)
    };
    Allocation {
        sail_on,
        engines_on,
        abandoned,
        vane,
        w_vane,
        air,
        axis,
        axial_airspeed,
        prev_sail: prev.sail,
        sail_step: cp.sail_step,
        sail_max: cp.sail_max,
        f_req,
        line_across,
        line_radial: line.radial,
        hold_min: line.hold_min,
        hold_max: line.hold_max,
        line_moment: line.moment,
        yaw_accel,
        yaw_rate: s.yaw_rate,
        k_d: cp.k_d,
        m_damp,
        lo1,
        hi1,
        lo2,
        hi2,
        shrink,
        tol,
        inv_ref2,
        q: cp.q,
    }
}

/// `control::Allocation` of N trajectories; the mode's flags are the run's.
#[derive(Clone, Copy, Debug)]
pub struct Allocation<R, const N: usize> {
    pub sail_on: bool,
    pub engines_on: bool,
    pub abandoned: M<N>,
    pub vane: M<N>,
    pub w_vane: L<R, N>,
    pub air: Airflow<R, N>,
    pub axis: V2<R, N>,
    pub axial_airspeed: L<R, N>,
    pub prev_sail: L<R, N>,
    pub sail_step: L<R, N>,
    pub sail_max: L<R, N>,
    pub f_req: V2<R, N>,
    pub line_across: V2<R, N>,
    pub line_radial: V2<R, N>,
    pub hold_min: L<R, N>,
    pub hold_max: L<R, N>,
    pub line_moment: L<R, N>,
    pub yaw_accel: L<R, N>,
    pub yaw_rate: L<R, N>,
    pub k_d: L<R, N>,
    pub m_damp: L<R, N>,
    pub lo1: L<R, N>,
    pub hi1: L<R, N>,
    pub lo2: L<R, N>,
    pub hi2: L<R, N>,
    pub shrink: L<R, N>,
    pub tol: L<R, N>,
    pub inv_ref2: L<R, N>,
    pub q: L<R, N>,
}

/// The controls of N trajectories (twin of `dynamics::Controls`) and, per
/// lane, whether the engines' limits kept them from what was asked.
pub type Chosen<R, const N: usize> = (super::dynamics::Controls<R, N>, M<N>);

/// Twin of `control::control_allocate`.
#[inline(always)]
pub fn control_allocate<R: Real, const N: usize>(
    ep: &EngineParams<R>,
    table: &Lookup<R>,
    body: &Body<R, N>,
    a: &Allocation<R, N>,
) -> Chosen<R, N> {
    let zero = L::zero();
    let half = L::c(0.5);
    let line_rest = |v: V2<R, N>| line_rest(v, a.line_radial, a.hold_min, a.hold_max);
    let mut best = super::dynamics::Controls {
        sail: zero,
        f1: zero,
        f2: zero,
    };
    let mut best_limited = M::splat(false);
    let mut best_cost = L::splat(R::max_value());
    let mid = R::c(((SAIL_CANDIDATES - 1) / 2) as f64);
    let (lo1, hi1, lo2, hi2) = (a.lo1, a.hi1, a.lo2, a.hi2);
    let row = table_row(table, a.air.beta, a.air.speed);
    for j in 0..SAIL_CANDIDATES {
        let frac = L::splat((R::c(j as f64) - mid) / mid);
        let sail = if a.sail_on {
            clamp(a.prev_sail + frac * a.sail_step, -a.sail_max, a.sail_max)
        } else {
            zero
        };
        let (f_aero, m_aero, _) = aero_force_at(table, body, &a.air, &row, sail);
        let wanted = a.f_req - a.line_across - f_aero;
        let rest = line_rest(wanted);
        let (mut f1, mut f2) = (zero, zero);
        let mut limited = M::splat(false);
        let held = body.inertia * a.yaw_accel - m_aero - a.line_moment + a.m_damp;
        let free = -body.inertia * a.k_d * a.yaw_rate;
        let m_req = L::select(a.vane, held + a.w_vane * (free - held), held);
        if a.engines_on {
            let wish = m_req / body.arm;
            let diff = clamp(wish, lo2 - hi1, hi2 - lo1);
            let t_star = L::select(a.abandoned, zero, rest.dot(a.axis));
            let t_soft = t_star.map(R::signum) * (t_star.abs() - a.shrink).max(zero);
            let s_lo = (lo1 + lo1 + diff).max(lo2 + lo2 - diff);
            let s_hi = (hi1 + hi1 + diff).min(hi2 + hi2 - diff);
            let sum = clamp(t_soft, s_lo, s_hi);
            f1 = clamp(half * (sum - diff), lo1, hi1);
            f2 = clamp(half * (sum + diff), lo2, hi2);
            limited = (wish - diff).abs().gt(a.tol)
                | (t_soft - sum).abs().gt(a.tol)
                | (f2 - f1 - diff).abs().gt(a.tol)
                | (f1 + f2 - sum).abs().gt(a.tol);
        }
        let residual = line_rest(wanted - a.axis.scale(f1 + f2));
        let power = engine_power(ep, f1, a.axial_airspeed) + engine_power(ep, f2, a.axial_airspeed);
        let m_left = (m_req - (f2 - f1) * body.arm) / body.arm;
        let cost = (residual.dot(residual) + m_left * m_left) * a.inv_ref2 + a.q * power;
        let better = cost.lt(best_cost);
        best_cost = L::select(better, cost, best_cost);
        best = super::dynamics::Controls {
            sail: L::select(better, sail, best.sail),
            f1: L::select(better, f1, best.f1),
            f2: L::select(better, f2, best.f2),
        };
        best_limited = M::select(better, limited, best_limited);
        if !a.sail_on {
            break;
        }
    }
    (best, best_limited)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::design::Design;

    #[test]
    fn the_lane_engine_power_equals_the_scalar_one_in_every_state() {
        let p = EngineParams::<f32>::new(&Design::reference().engines, 1.2, 0.1);
        // Thrusts both ways and airspeeds through the normal, vortex-ring
        // and windmill-brake states (and zero thrust).
        let thrusts = [-80.0, -30.0, -1.0, 0.0, 0.5, 12.0, 45.0, 80.0];
        for v in (-60..=60).map(|i| i as f32 * 0.25) {
            let got = engine_power(&p, L(thrusts), L::splat(v));
            for (i, &t) in thrusts.iter().enumerate() {
                let want = crate::model::engines::engine_power(&p, t, v);
                assert_eq!(got.0[i].to_bits(), want.to_bits(), "T {t} N, V {v} m/s");
            }
        }
    }
}
