//! The mission controller: turn planning, guidance, inverse dynamics and
//! control allocation.
//!
//! Paper section 4 poses J = int (s - s_bar)^2 dt + q int F . v dt and leaves
//! its solution to an inverse-dynamics method. skysail's controller plans
//! every corner of the path before flight and then runs every control period
//! (zero-order hold in between):
//!
//! 0. Turn plan (`turn_plan::plan_turns`): for each corner, the cheaper by J of a
//!    stop-and-pivot and a turn at a radius the aerostat can fly, from the
//!    controller's own estimate of the energy and tracking error of each.
//! 1. Guidance (`path::path_track`): line-of-sight course to the segment or
//!    arc; ground speed from the turn plan's speed profile, held while the
//!    hull is still far from its heading target; desired force
//!    F_req = m k_v (v_des - v) plus the centripetal force on an arc,
//!    saturated.
//! 2. Heading: in relative wind the nose is tilted from the wind towards the
//!    lateral part of what the engines must supply, within a hull-angle
//!    limit scaled down linearly by the ratio of half the engines' yaw
//!    authority to the table's yaw moment at the limit angle (when that
//!    moment is larger); in light relative wind the nose turns to the course.
//!    The yaw moment follows by inverse dynamics from a rate- and
//!    acceleration-limited heading loop,
//!    M_F = I clamp(k_d (clamp(k_p / k_d err, +-r_lim) - r), +-a_max) - M_P
//!    with r_lim = min(r_max, sqrt(2 a_max |err|)).
//! 3. Allocation: for a fixed set of sail angles reachable within the sail's
//!    rate limit the thrusts follow in closed form (differential thrust for
//!    M_F first, then the common thrust for the axial need, shrunk by q),
//!    within thrust and slew limits; the candidate with the least
//!    (residual / F_ref)^2 + q * electrical power wins.
//!
//! Modes: `engines` holds the sail at zero (the baseline), `sail` uses the
//! sail alone with the engines off (semi-active), `combined` uses both.
//! `docs/controller.md` gives the reasoning. `control_begin` and
//! `control_allocate` are the twins of the WGSL functions of the same names;
//! each is one body for the scalar and the lane engines (`model::num`).

use crate::model::aero::Lookup;
use crate::model::dynamics::{aero_force_at, airflow, Airflow, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::num::{lanes, uniform_lanes, Mask, Num};
use crate::model::path::Tracking;
use crate::model::real::{fast_atan2, wrap_pi, Real, V2};
use crate::model::tether::TetherLoad;

/// A mission is abandoned when its progress along the path has not grown by
/// `ABANDON_GAIN_M` in `Gains::abandon_after_s` (the design cannot make
/// headway against the wind, and holding on at full thrust only spends
/// energy), or when what is left of the path can no longer be flown at the
/// cruise speed in what is left of the mission. The engines then hold the
/// nose into the wind and the aerostat drifts (docs/controller.md, "Beyond
/// the design's limit").
pub const ABANDON_GAIN_M: f64 = 10.0;

/// Number of sail-angle candidates evaluated per control update.
pub const SAIL_CANDIDATES: usize = 7;

/// Share of the sails' largest side force that a planned arc may ask of
/// them: the rest is left to the loops for gusts and tracking.
pub const SAIL_TURN_SHARE: f64 = 0.8;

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
    /// Largest yaw rate the heading loop commands, rad/s.
    pub max_yaw_rate_rad_s: f64,
    /// Largest yaw acceleration the heading loop commands, rad/s^2 (on top
    /// of balancing the aerodynamic yaw moment).
    pub max_yaw_accel_rad_s2: f64,
    /// Acceleration of the speed profile into and out of turns and the
    /// centripetal acceleration of an arc, m/s^2.
    pub turn_accel_mps2: f64,
    /// Time without progress after which the mission is abandoned, s (None:
    /// never).
    pub abandon_after_s: Option<f64>,
}

lanes! {
/// Controller constants in the working precision (the mode is the run's).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ControlParams<T: Num> {
    pub mode: Mode,
    pub q: T,
    pub speed: T,
    pub lookahead: T,
    pub k_v: T,
    pub max_force: T,
    pub k_p: T,
    pub k_d: T,
    /// Yaw-rate and yaw-acceleration limits of the heading loop, rad/s and
    /// rad/s^2.
    pub max_yaw_rate: T,
    pub max_yaw_accel: T,
    pub max_hull_angle: T,
    /// Effective translational mass for the velocity loop, kg.
    pub mass: T,
    /// Sail limits: angle (rad) and change per control period (rad).
    pub sail_max: T,
    pub sail_step: T,
    /// Force whose residual counts as 1 m of tracking error, N: a force r
    /// left unmet over the guidance horizon tau = lookahead / speed moves the
    /// aerostat by r tau^2 / (2 m), so force_ref = 2 m / tau^2.
    pub force_ref: T,
    /// Need below which the heading target stays with the relative wind, N.
    pub soft_force: T,
}
}

uniform_lanes!(Mode);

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
            max_yaw_rate: R::c(g.max_yaw_rate_rad_s),
            max_yaw_accel: R::c(g.max_yaw_accel_rad_s2),
            max_hull_angle: R::c(g.max_hull_angle_rad),
            mass,
            sail_max: R::c(sail_max_rad),
            sail_step: R::c(sail_rate_rad_s * control_period_s),
            force_ref: R::c(2.0 / (tau * tau)) * mass,
            soft_force: R::c(0.1 * max_thrust_n),
        }
    }
}

/// Tailwind beyond the profile's speed from which reversible engines fly a
/// leg tail first, m/s: on a leg flown slower than the wind the hull stays
/// into the wind and the engines push backwards, instead of turning the nose
/// downwind into a wind that is still felt.
pub const CONFLICT_AIRSPEED_MPS: f64 = 0.5;
/// Heading error up to which the commanded speed is not reduced, and from
/// which the aerostat holds its position until the hull has turned (as in a
/// stop-and-pivot), rad.
pub const HOLD_FROM_RAD: f64 = 20.0 * std::f64::consts::PI / 180.0;
pub const HOLD_AT_RAD: f64 = 45.0 * std::f64::consts::PI / 180.0;

/// Relative airspeed at which a weathervaning hull on a taut line is left
/// half to its fins and half to the heading loop, m/s: the fins' restoring
/// moment grows as V^2, and in light air the engines hold the heading.
pub const VANE_AIRSPEED_MPS: f64 = 2.0;

/// Half the hull-angle step over which the table's slopes are taken on a
/// taut line (side force for the tilt, yaw moment for the weathervane), rad.
pub const SLOPE_PROBE_RAD: f64 = 0.05;

/// Keeps `x` within [lo, hi] (hi wins if they cross).
#[inline(always)]
fn clamp<T: Num>(x: T, lo: T, hi: T) -> T {
    x.max(lo).min(hi)
}

/// What is left of the force `v` once the line takes its part towards the
/// anchor (along `radial`, the horizontal unit vector from the anchor)
/// within the winch's band [`hold_min`, `hold_max`], N.
#[inline(always)]
fn line_rest<T: Num>(v: V2<T>, radial: V2<T>, hold_min: T, hold_max: T) -> V2<T> {
    let wanted = -v.dot(radial);
    v + radial.scale(clamp(wanted, hold_min, hold_max))
}

/// What the allocation over sail angles works from (stages 1 and 2 of
/// the controller, and the allocation's limits); the mode's flags are the
/// run's.
#[derive(Clone, Copy, Debug)]
pub struct Allocation<T: Num> {
    pub sail_on: bool,
    pub engines_on: bool,
    pub abandoned: T::Mask,
    /// Whether the hull weathervanes on a taut line, and the blend's weight.
    pub vane: T::Mask,
    pub w_vane: T,
    pub air: Airflow<T>,
    pub axis: V2<T>,
    pub axial_airspeed: T,
    pub prev_sail: T,
    pub sail_step: T,
    pub sail_max: T,
    pub f_req: V2<T>,
    pub line_across: V2<T>,
    /// The pull towards the anchor that would leave the sail and engines
    /// only the rest of the requested force (the aerodynamic force at the
    /// sail angle in force and the guidance's request, the line's drag
    /// across itself aside), N, zero on a slack line: what the winch plans
    /// its length on (`tether::winch_command`).
    pub line_wanted: T,
    pub line_radial: V2<T>,
    pub hold_min: T,
    pub hold_max: T,
    pub line_moment: T,
    pub yaw_accel: T,
    pub yaw_rate: T,
    pub k_d: T,
    pub m_damp: T,
    /// Thrust limits of each engine this period, N.
    pub lo1: T,
    pub hi1: T,
    pub lo2: T,
    pub hi2: T,
    pub shrink: T,
    pub tol: T,
    pub inv_ref2: T,
    pub q: T,
}

/// The controller's stages 1 and 2 from the state, the wind at the control
/// instant, the guidance reference and the controls in force until now:
/// guidance, heading and the allocation's limits. `control_allocate` then
/// gives the new controls and whether the engines' thrust or slew limits
/// kept them from what it asked.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn control_begin<T: Num>(
    cp: &ControlParams<T>,
    ep: &EngineParams<T::R>,
    table: &Lookup<T::R>,
    body: &Body<T>,
    s: &State<T>,
    wind: V2<T>,
    track: &Tracking<T>,
    prev: &Controls<T>,
    abandoned: T::Mask,
    line: &TetherLoad<T>,
) -> Allocation<T> {
    let zero = T::zero();
    let one = T::one();
    let half = T::c(0.5);

    // 1. Guidance: the course, and the force that flies it.
    let course_angle = track.tangent.angle() + fast_atan2(-track.cross_track, cp.lookahead);
    let mut course = V2::from_angle(course_angle);
    // On a taut line an aerostat carried past the path's end off its
    // corridor turns back along the last segment towards the end (line of
    // sight reversed), at the speed back (`Tracking::recover`): following
    // the last segment on would carry it away until the drum ran out.
    let taut = line.tension.gt(zero);
    let past = taut & track.beyond.gt(zero);
    if past.any() {
        let back = (-track.tangent).angle() + fast_atan2(track.cross_track, cp.lookahead);
        course = V2::select(past, V2::from_angle(back), course);
    }
    let air = airflow(s.heading, wind - s.vel);
    let upwind = -air.flow;
    let v2 = air.speed * air.speed;
    let w_air = v2 / (v2 + one);
    // The end of the hull that leads: with reversible engines a leg flown
    // slower than the wind along it is flown tail first, nose into the wind
    // and the engines pushing backwards. Decided from the wind and the
    // profile's speed, not the aerostat's own velocity, which is noise when
    // it nearly moves with the air.
    let reversible = ep.min_thrust < <T::R as num_traits::Zero>::zero();
    let tailwind = (wind - course.scale(track.speed)).dot(course);
    let lead = if reversible {
        V2::select(tailwind.gt(T::c(CONFLICT_AIRSPEED_MPS)), -course, course)
    } else {
        course
    };
    let to_course = wrap_pi(lead.angle() - s.heading);
    // On a taut line the profile's speed is at least the speed back to the
    // path (`Tracking::recover`): the line draws the aerostat off the path
    // while its hull turns at a pivot, where the profile is at rest, and
    // the velocity loop alone would leave it there.
    let profile = T::select(taut, track.speed.max(track.recover), track.speed);
    let profile = T::select(past, track.recover, profile);
    // The force that flies the course at a fraction `scale` of the
    // profile's speed, with the arc's centripetal acceleration fed forward,
    // saturated.
    let force_for = |scale: T| {
        let speed = profile * scale;
        let v_des = course.scale(speed);
        // The centripetal force of a turn with the hull along the path is
        // (m + a1) v^2 / R: the lateral added mass does not enter.
        let ahead = track
            .tangent
            .perp()
            .scale(track.curvature * speed * speed * (body.mass_axial / cp.mass));
        let f = ((v_des - s.vel).scale(cp.k_v) + ahead).scale(cp.mass);
        let n = f.norm();
        V2::select(n.gt(cp.max_force), f.scale(cp.max_force / n), f)
    };
    // An abandoned mission asks for no force: the engines only hold the
    // nose into the wind and the aerostat drifts.
    let mut f_req = V2::select(abandoned, V2::zero(), force_for(one));
    // A tether holds the radius (the winch sets it) and pulls towards the
    // anchor with whatever its winch's tension band allows: of a force v
    // still wanted from the line, sail and engines, the line takes the part
    // towards the anchor within the band, and the sail and engines answer
    // for the rest (across the line, and outward when the line would
    // otherwise go slack, or inward beyond the ceiling). Without a tether
    // the band is empty and nothing is taken.
    let line_rest = |v: V2<T>| line_rest(v, line.radial, line.hold_min, line.hold_max);
    // The line's force across itself (its drag), which acts whatever the
    // winch does.
    let line_across = line.force - line.radial.scale(line.force.dot(line.radial));

    // 2. Heading reference. The engines push along the hull, so the nose is
    // tilted from the relative wind towards the lateral part of what the
    // engines must supply beyond the drag of an aligned hull (the aligned
    // drag, not the current aerodynamic force: counting the hull's own lift
    // would feed the tilt back on itself). The regulariser `soft_force`
    // keeps the target steady when that need is small and its direction is
    // noise. In light relative wind the hull angle hardly matters and the
    // nose turns to the need or the course, which the turn plan keeps
    // continuous: along a leg, round an arc, or from one leg to the next at
    // a pivot.
    // The aligned hull's row of the table (its drag and the sail's lift).
    let aligned = table.table_row(zero, air.speed);
    let drag = table.table_at(&aligned, zero)[0] * body.drag_scale;
    // A tether's pull is part of what acts: the sail and engines supply the
    // rest (zero without one).
    let need = line_rest(f_req - line_across + upwind.scale(drag));
    let need_axial = need.dot(upwind);
    // With the sail in use, its lift takes the lateral need first (half of
    // its lift at the angle limit, and on a planned arc the share the turn
    // plan gave it, `SAIL_TURN_SHARE`); the hull tilts only for the rest.
    let sail_on = cp.mode != Mode::Engines;
    let on_arc = track.curvature.ne(zero);
    let sail_lift = if sail_on {
        let share = T::select(on_arc, T::c(SAIL_TURN_SHARE), half);
        share * table.table_at(&aligned, cp.sail_max)[1].abs()
    } else {
        zero
    };
    let lateral = need.dot(upwind.perp());
    let need_lateral = lateral - clamp(lateral, -sail_lift, sail_lift);
    // Only a need into the relative wind tilts the hull. Reverse thrust
    // could make side force too, with the nose turned away from the need,
    // but the yawed hull's own lift then points the other way and grows
    // faster than the thrust's share: braking into a corner, that tilt ran
    // away (the aerostat drifted off while the hull turned ever further).
    // On a taut tether the line takes the pull and the sail the lateral
    // need; what the sail cannot give tilts the hull by the small angle at
    // which the hull's side force (the table's slope of P2, fins included)
    // and the engines' share of their thrust supply it: the tilt of free
    // flight, sized for engines alone, would load the line with the hull's
    // lift many times over.
    let d = T::c(SLOPE_PROBE_RAD);
    let mut offset = T::select(
        need_axial.ge(zero),
        fast_atan2(need_lateral, need_axial + cp.soft_force),
        zero,
    );
    if taut.any() {
        let slope = (table.table_lookup(d, zero, air.speed)[1]
            - table.table_lookup(-d, zero, air.speed)[1])
            .abs()
            / (d + d);
        let tilt = need_lateral / (slope + need_axial.abs() + cp.soft_force);
        offset = T::select(taut, tilt, offset);
    }
    // The limit angle scales down linearly by the ratio of half the engines'
    // yaw authority to the table's whole yaw moment at the limit angle (a
    // linear scaling, not the angle where the two meet: docs/model.md).
    let munk = table.table_lookup(cp.max_hull_angle, zero, air.speed)[2].abs();
    let authority = T::c(0.5) * T::splat(ep.max_thrust - ep.min_thrust) * body.arm;
    let max_angle = cp.max_hull_angle * (authority / munk.max(authority)).min(one);
    let to_wind = wrap_pi(clamp(offset, -max_angle, max_angle) - air.beta);
    // In light air the nose turns to the need, and along the leading
    // direction where there is little need (a pivot's hold). With reversible
    // engines a need against the leading direction (braking) is met by
    // reverse thrust, the tail towards it; a need along it is met by the
    // leading end, so that at a corner the hull turns with the path.
    // On a planned arc the need the nose turns to is the engines': the
    // sail's share of the lateral need is taken off (the nose turned to the
    // turn's centre would yaw the hull into it, against its Munk moment).
    let light_need = V2::select(
        on_arc,
        need - upwind.perp().scale(lateral - need_lateral),
        need,
    );
    let mut to_need = wrap_pi(light_need.angle() - s.heading);
    if reversible {
        let flip = to_need.abs().gt(T::frac_pi_2()) & light_need.dot(lead).lt(zero);
        to_need = T::select(flip, wrap_pi(to_need + T::pi()), to_need);
    }
    let n2 = light_need.dot(light_need);
    let w_need = n2 / (n2 + cp.soft_force * cp.soft_force);
    let light = one - w_air;
    let turn = w_air * to_wind + light * (w_need * to_need + (one - w_need) * to_course);
    // Where the profile stops or starts (a pivot) and the hull is still far
    // from its heading target, the commanded speed is reduced, down to
    // holding position: the engines push along the hull, so pushing before
    // it has turned would push the wrong way. Elsewhere the speed command
    // does not depend on the heading error (that coupling would make every
    // gust's heading swing a speed change).
    let hold = clamp(
        (T::c(HOLD_AT_RAD) - turn.abs()) / T::c(HOLD_AT_RAD - HOLD_FROM_RAD),
        zero,
        one,
    );
    let hold = one - track.stopping * (one - hold);
    let slowed = hold.lt(one) & !abandoned;
    if slowed.any() {
        f_req = V2::select(slowed, force_for(hold), f_req);
    }
    // Rate-limited heading loop: k_p turn - k_d r while the commanded rate
    // k_p / k_d turn is within the limits, a gentle slew beyond: at most the
    // rate limit, and at most the rate from which the acceleration limit
    // stops the turn on the target, sqrt(2 a_max |turn|). The limits shape
    // turns in light air (a slow pivot costs little); in a felt wind the
    // heading must be held against the hull's unstable yaw moment with the
    // loop's full authority, so both grow as 1 + (V / 0.5 m/s)^2 with the
    // relative airspeed V.
    let widen = one + T::c(4.0) * v2;
    let accel_limit = cp.max_yaw_accel * widen;
    let stop_rate = (T::c(2.0) * accel_limit * turn.abs()).sqrt();
    let rate_limit = (cp.max_yaw_rate * widen).min(stop_rate);
    let mut rate = clamp(cp.k_p / cp.k_d * turn, -rate_limit, rate_limit);
    // On a planned arc the relative wind turns with the planned centripetal
    // acceleration a, at the rate u_r x a / |u_r|^2 (u_r the velocity
    // through the air), which is fed forward: the hull turns with the flow
    // instead of lagging it by k_d / k_p of that rate, yawed against the
    // turn.
    if on_arc.any() {
        let ur = s.vel - wind;
        let acc = track
            .tangent
            .perp()
            .scale(track.curvature * track.speed * track.speed);
        let ahead = ur.cross(acc) / ur.dot(ur).max(T::c(0.25));
        rate = T::select(on_arc, rate + ahead, rate);
    }
    // The acceleration limit shapes only the spin-up of a commanded turn:
    // an acceleration against the current yaw rate (damping a disturbance,
    // or stopping) keeps the loop's full authority.
    let yaw_accel = cp.k_d * (rate - s.yaw_rate);
    let yaw_accel = T::select(
        (yaw_accel * s.yaw_rate).ge(zero),
        clamp(yaw_accel, -accel_limit, accel_limit),
        yaw_accel,
    );

    // 3. Allocation over reachable sail angles.
    let axis = V2::from_angle(s.heading);
    let axial_airspeed = (s.vel - wind).dot(axis);
    let engines_on = cp.mode != Mode::Sail;
    let slew = T::splat(ep.slew_per_period);
    let (t_min, t_max) = (T::splat(ep.min_thrust), T::splat(ep.max_thrust));
    let (lo1, hi1) = ((prev.f1 - slew).max(t_min), (prev.f1 + slew).min(t_max));
    let (lo2, hi2) = ((prev.f2 - slew).max(t_min), (prev.f2 + slew).min(t_max));
    // Power per newton at the current operating point, for the q shrinkage.
    let t_guess = half * (prev.f1.abs() + prev.f2.abs()).max(one);
    let w_per_n = engine_power(ep, t_guess, axial_airspeed) / t_guess;
    let shrink = half * cp.q * w_per_n * cp.force_ref * cp.force_ref;
    let inv_ref2 = one / (cp.force_ref * cp.force_ref);
    // A thrust differing by more than this from what was asked is limited, N.
    let tol = T::c(1e-3) * t_max;

    // The fins' damping of the current yaw rate, which the engines' moment
    // makes up (zero without fins).
    let m_damp = body.yaw_damping * air.speed * s.yaw_rate;
    // On a taut line a hull that is stable in yaw (its table moment falls
    // with the hull angle: fins) weathervanes to where the table's and the
    // line's moments balance; holding the nose in the relative wind
    // against the line's pull at the nose costs engine energy for nothing.
    // Within the limit angle the engines' moment is blended from holding
    // the heading towards only damping the yaw rate, by
    // V^2 / (V^2 + V_vane^2) with V the relative airspeed: the fins' moment
    // grows as V^2, and in light air the heading loop keeps the hull where
    // the sail and engines need it.
    let mut w_vane = v2 / (v2 + T::c(VANE_AIRSPEED_MPS * VANE_AIRSPEED_MPS));
    // Without the sail the hull's tilt is the only side force there is: the
    // fins' share gives way to the heading loop by the lateral part of the
    // need, l^2 / (l^2 + a^2 + F_soft^2) (the engines push along the hull,
    // so a hull left to weathervane into the relative wind cannot move the
    // aerostat across it).
    if !sail_on {
        let l2 = need_lateral * need_lateral;
        w_vane =
            w_vane * (one - l2 / (l2 + need_axial * need_axial + cp.soft_force * cp.soft_force));
    }
    let vane = if taut.any() {
        let stable = table.table_lookup(d, zero, air.speed)[2]
            .lt(table.table_lookup(-d, zero, air.speed)[2]);
        taut & air.beta.abs().lt(cp.max_hull_angle) & stable
    } else {
        Mask::splat(false)
    };
    // What the line should take: the pull towards the anchor that leaves
    // the sail and engines only the rest of the request, from the
    // aerodynamic force at the sail angle in force (the sail's lift and
    // drag are the line's to hold as much as the hull's).
    let line_wanted = if taut.any() {
        let row = table.table_row(air.beta, air.speed);
        let (f_aero, _, _) = aero_force_at(table, body, &air, &row, prev.sail);
        T::select(taut, -(f_req - line_across - f_aero).dot(line.radial), zero)
    } else {
        zero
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
        line_wanted,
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

/// Stage 3: for each sail angle reachable within the
/// sail's rate limit the thrusts in closed form, the cheapest candidate by
/// (residual / F_ref)^2 + q * electrical power. Returns the controls and
/// whether the engines' limits kept them from what was asked.
#[inline(always)]
pub fn control_allocate<T: Num>(
    ep: &EngineParams<T::R>,
    table: &Lookup<T::R>,
    body: &Body<T>,
    a: &Allocation<T>,
) -> (Controls<T>, T::Mask) {
    let zero = T::zero();
    let half = T::c(0.5);
    let line_rest = |v: V2<T>| line_rest(v, a.line_radial, a.hold_min, a.hold_max);
    let mut best = Controls {
        sail: zero,
        f1: zero,
        f2: zero,
    };
    let mut best_limited = T::Mask::splat(false);
    let mut best_cost = T::max_value();
    let mid = ((SAIL_CANDIDATES - 1) / 2) as f64;
    let (lo1, hi1, lo2, hi2) = (a.lo1, a.hi1, a.lo2, a.hi2);
    let row = table.table_row(a.air.beta, a.air.speed);
    for j in 0..SAIL_CANDIDATES {
        let frac = (T::c(j as f64) - T::c(mid)) / T::c(mid);
        let sail = if a.sail_on {
            clamp(a.prev_sail + frac * a.sail_step, -a.sail_max, a.sail_max)
        } else {
            zero
        };
        let (f_aero, m_aero, _) = aero_force_at(table, body, &a.air, &row, sail);
        let wanted = a.f_req - a.line_across - f_aero;
        let rest = line_rest(wanted);
        let (mut f1, mut f2) = (zero, zero);
        let mut limited = T::Mask::splat(false);
        let held = body.inertia * a.yaw_accel - m_aero - a.line_moment + a.m_damp;
        let free = -body.inertia * a.k_d * a.yaw_rate;
        let m_req = T::select(a.vane, held + a.w_vane * (free - held), held);
        if a.engines_on {
            let wish = m_req / body.arm;
            let diff = clamp(wish, lo2 - hi1, hi2 - lo1);
            let t_star = T::select(a.abandoned, zero, rest.dot(a.axis));
            let t_soft =
                t_star.map(num_traits::Float::signum) * (t_star.abs() - a.shrink).max(zero);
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
        best_cost = T::select(better, cost, best_cost);
        best = Controls {
            sail: T::select(better, sail, best.sail),
            f1: T::select(better, f1, best.f1),
            f2: T::select(better, f2, best.f2),
        };
        best_limited = Mask::select(better, limited, best_limited);
        if !a.sail_on {
            break;
        }
    }
    (best, best_limited)
}
