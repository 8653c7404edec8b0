//! The mission controller: guidance, inverse dynamics and control allocation.
//!
//! Paper section 4 poses J = int (s - s_bar)^2 dt + q int F . v dt and leaves
//! its solution to an inverse-dynamics method. skysail's controller runs
//! every control period (zero-order hold in between):
//!
//! 1. Guidance: line-of-sight course at the reference ground speed; desired
//!    force F_req = m k_v (v_des - v), saturated.
//! 2. Heading: the engines push along the hull, so the nose is tilted from
//!    the relative wind towards the lateral part of what the engines must
//!    supply, within a hull-angle limit scaled down linearly by the ratio of
//!    half the engines' yaw authority to the table's yaw moment at the limit
//!    angle (when that moment is larger); the yaw moment follows by
//!    inverse dynamics, M_F = I (w_n^2 heading error - 2 zeta w_n r) - M_P.
//! 3. Allocation: for a fixed set of sail angles reachable within the sail's
//!    rate limit the thrusts follow in closed form (differential thrust for
//!    M_F first, then the common thrust for the axial need, shrunk by q),
//!    within thrust and slew limits; the candidate with the least
//!    (residual / F_ref)^2 + q * electrical power wins.
//!
//! Modes: `engines` holds the sail at zero (the baseline), `sail` uses the
//! sail alone with the engines off (semi-active), `combined` uses both.
//! `docs/model.md` gives the reasoning. `control_update` is the twin of the
//! WGSL function of the same name.

use crate::model::aero::Lookup;
use crate::model::dynamics::{aero_force, airflow, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::path::Tracking;
use crate::model::real::{fast_atan2, wrap_pi, Real, V2};

/// Number of sail-angle candidates evaluated per control update.
pub const SAIL_CANDIDATES: usize = 7;

/// Which actuators the controller may use.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Mode {
    /// Engines only, sail fixed at zero.
    Engines,
    /// Sail only, engines off (semi-active).
    Sail,
    /// Sail and engines together.
    Combined,
}

impl Mode {
    pub fn name(self) -> &'static str {
        match self {
            Self::Engines => "engines",
            Self::Sail => "sail",
            Self::Combined => "combined",
        }
    }
}

/// Controller settings (SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Gains {
    pub mode: Mode,
    /// Energy weight q, m^2/W: J = int e^2 dt + q int F . v dt.
    pub q: f64,
    /// Reference ground speed along the path, m/s.
    pub speed_mps: f64,
    /// Line-of-sight lookahead distance, m.
    pub lookahead_m: f64,
    /// Velocity-loop gain k_v, 1/s.
    pub velocity_gain_per_s: f64,
    /// Saturation of the requested force |F_req|, N.
    pub max_force_n: f64,
    /// Heading-loop natural frequency w_n, rad/s.
    pub heading_frequency_rad_s: f64,
    /// Heading-loop damping ratio zeta.
    pub heading_damping: f64,
    /// Largest hull angle to the relative wind the controller commands, rad.
    pub max_hull_angle_rad: f64,
}

/// Controller constants in the working precision.
#[derive(Clone, Copy, Debug)]
pub struct ControlParams<R> {
    pub mode: Mode,
    pub q: R,
    pub speed: R,
    pub lookahead: R,
    pub k_v: R,
    pub max_force: R,
    pub k_p: R,
    pub k_d: R,
    pub max_hull_angle: R,
    /// Effective translational mass for the velocity loop, kg.
    pub mass: R,
    /// Sail limits: angle (rad) and change per control period (rad).
    pub sail_max: R,
    pub sail_step: R,
    /// Force whose residual counts as 1 m of tracking error, N: a force r
    /// left unmet over the guidance horizon tau = lookahead / speed moves the
    /// aerostat by r tau^2 / (2 m), so force_ref = 2 m / tau^2.
    pub force_ref: R,
    /// Need below which the heading target stays with the relative wind, N.
    pub soft_force: R,
}

impl<R: Real> ControlParams<R> {
    pub fn new(
        g: &Gains,
        body: &Body<R>,
        sail_max_rad: f64,
        sail_rate_rad_s: f64,
        max_thrust_n: f64,
        control_period_s: f64,
    ) -> Self {
        let wn = g.heading_frequency_rad_s;
        let mass = R::c(0.5) * (body.mass_axial + body.mass_lateral);
        let tau = g.lookahead_m / g.speed_mps;
        Self {
            mode: g.mode,
            q: R::c(g.q),
            speed: R::c(g.speed_mps),
            lookahead: R::c(g.lookahead_m),
            k_v: R::c(g.velocity_gain_per_s),
            max_force: R::c(g.max_force_n),
            k_p: R::c(wn * wn),
            k_d: R::c(2.0 * g.heading_damping * wn),
            max_hull_angle: R::c(g.max_hull_angle_rad),
            mass,
            sail_max: R::c(sail_max_rad),
            sail_step: R::c(sail_rate_rad_s * control_period_s),
            force_ref: R::c(2.0 / (tau * tau)) * mass,
            soft_force: R::c(0.1 * max_thrust_n),
        }
    }
}

/// Keeps `x` within [lo, hi] (hi wins if they cross).
#[inline(always)]
fn clamp<R: Real>(x: R, lo: R, hi: R) -> R {
    x.max(lo).min(hi)
}

#[allow(clippy::too_many_arguments)]
/// New controls from the state, the wind at the control instant, the path
/// tracking and the controls in force until now.
#[inline]
pub fn control_update<R: Real>(
    cp: &ControlParams<R>,
    ep: &EngineParams<R>,
    table: &Lookup<R>,
    body: &Body<R>,
    s: &State<R>,
    wind: V2<R>,
    track: &Tracking<R>,
    prev: &Controls<R>,
) -> Controls<R> {
    let zero = R::zero();
    let one = R::one();
    let half = R::c(0.5);

    // 1. Guidance.
    let course = track.tangent.angle() + fast_atan2(-track.cross_track, cp.lookahead);
    let v_des = V2::from_angle(course).scale(cp.speed);
    let mut f_req = (v_des - s.vel).scale(cp.mass * cp.k_v);
    let f_norm = f_req.norm();
    if f_norm > cp.max_force {
        f_req = f_req.scale(cp.max_force / f_norm);
    }

    // 2. Heading reference. The engines push along the hull, so the nose is
    // tilted from the relative wind towards the lateral part of what the
    // engines must supply beyond the drag of an aligned hull (the aligned
    // drag, not the current aerodynamic force: counting the hull's own lift
    // would feed the tilt back on itself). The regulariser `soft_force`
    // keeps the target steady when that need is small and its direction is
    // noise. In light relative wind the hull angle hardly matters and the
    // nose simply turns towards the need, or holds when there is none.
    let air = airflow(s.heading, wind - s.vel);
    let upwind = -air.flow;
    let drag = table.table_lookup(zero, zero, air.speed)[0] * body.drag_scale;
    let need = f_req + upwind.scale(drag);
    let need_axial = need.dot(upwind);
    // With the sail in use, its lift takes the lateral need first; the hull
    // tilts only for the rest.
    let sail_on = cp.mode != Mode::Engines;
    let sail_lift = if sail_on {
        half * table.table_lookup(zero, cp.sail_max, air.speed)[1].abs()
    } else {
        zero
    };
    let lateral = need.dot(upwind.perp());
    let need_lateral = lateral - clamp(lateral, -sail_lift, sail_lift);
    let forward = need_axial >= zero;
    let reversible = ep.min_thrust < zero;
    let offset = if forward || reversible {
        let sign = if forward { one } else { -one };
        fast_atan2(sign * need_lateral, need_axial.abs() + cp.soft_force)
    } else {
        zero
    };
    // The limit angle scales down linearly by the ratio of half the engines'
    // yaw authority to the table's whole yaw moment at the limit angle (a
    // linear scaling, not the angle where the two meet: docs/model.md).
    let munk = table.table_lookup(cp.max_hull_angle, zero, air.speed)[2].abs();
    let authority = R::c(0.5) * (ep.max_thrust - ep.min_thrust) * body.arm;
    let max_angle = cp.max_hull_angle * (authority / munk.max(authority)).min(one);
    let to_wind = wrap_pi(clamp(offset, -max_angle, max_angle) - air.beta);
    let mut to_need = wrap_pi(need.angle() - s.heading);
    if reversible && to_need.abs() > R::FRAC_PI_2() {
        to_need = wrap_pi(to_need + R::PI());
    }
    let n2 = need.dot(need);
    let w_need = n2 / (n2 + cp.soft_force * cp.soft_force);
    let v2 = air.speed * air.speed;
    let w_air = v2 / (v2 + one);
    let turn = w_air * to_wind + (one - w_air) * w_need * to_need;
    let yaw_accel = cp.k_p * turn - cp.k_d * s.yaw_rate;

    // 3. Allocation over reachable sail angles.
    let axis = V2::from_angle(s.heading);
    let axial_airspeed = (s.vel - wind).dot(axis);
    let engines_on = cp.mode != Mode::Sail;
    let (lo1, hi1) = (
        (prev.f1 - ep.slew_per_period).max(ep.min_thrust),
        (prev.f1 + ep.slew_per_period).min(ep.max_thrust),
    );
    let (lo2, hi2) = (
        (prev.f2 - ep.slew_per_period).max(ep.min_thrust),
        (prev.f2 + ep.slew_per_period).min(ep.max_thrust),
    );
    // Power per newton at the current operating point, for the q shrinkage.
    let t_guess = half * (prev.f1.abs() + prev.f2.abs()).max(one);
    let w_per_n = engine_power(ep, t_guess, axial_airspeed) / t_guess;
    let shrink = half * cp.q * w_per_n * cp.force_ref * cp.force_ref;
    let inv_ref2 = one / (cp.force_ref * cp.force_ref);

    let mut best = Controls {
        sail: zero,
        f1: zero,
        f2: zero,
    };
    let mut best_cost = R::max_value();
    let mid = R::c(((SAIL_CANDIDATES - 1) / 2) as f64);
    for j in 0..SAIL_CANDIDATES {
        let frac = (R::c(j as f64) - mid) / mid;
        let sail = if sail_on {
            clamp(prev.sail + frac * cp.sail_step, -cp.sail_max, cp.sail_max)
        } else {
            zero
        };
        let (f_aero, m_aero, _) = aero_force(table, body, &air, sail);
        let rest = f_req - f_aero;
        let (mut f1, mut f2) = (zero, zero);
        let m_req = body.inertia * yaw_accel - m_aero;
        if engines_on {
            let diff = clamp(m_req / body.arm, lo2 - hi1, hi2 - lo1);
            let t_star = rest.dot(axis);
            let t_soft = t_star.signum() * (t_star.abs() - shrink).max(zero);
            let s_lo = (lo1 + lo1 + diff).max(lo2 + lo2 - diff);
            let s_hi = (hi1 + hi1 + diff).min(hi2 + hi2 - diff);
            let sum = clamp(t_soft, s_lo, s_hi);
            f1 = clamp(half * (sum - diff), lo1, hi1);
            f2 = clamp(half * (sum + diff), lo2, hi2);
        }
        let residual = rest - axis.scale(f1 + f2);
        let power = engine_power(ep, f1, axial_airspeed) + engine_power(ep, f2, axial_airspeed);
        let m_left = (m_req - (f2 - f1) * body.arm) / body.arm;
        let cost = (residual.dot(residual) + m_left * m_left) * inv_ref2 + cp.q * power;
        if cost < best_cost {
            best_cost = cost;
            best = Controls { sail, f1, f2 };
        }
        if !sail_on {
            break;
        }
    }
    best
}
