// The controller, twin of src/model/control.rs.

const SAIL_CANDIDATES: u32 = 7u;
const SAIL_TURN_SHARE: f32 = 0.8;
const VANE_AIRSPEED_MPS: f32 = 2.0;
const SLOPE_PROBE_RAD: f32 = 0.05;
const CONFLICT_AIRSPEED_MPS: f32 = 0.5;
// 45 degrees, and the 25 degrees from 20 to 45 (rounded once from the exact
// difference, as the CPU's constant is: the difference of the two rounded
// constants would be one unit in the last place off).
const HOLD_AT_RAD: f32 = 0.7853982;
const HOLD_SPAN_RAD: f32 = 0.43633232;

fn clampf(x: f32, lo: f32, hi: f32) -> f32 {
    return min(max(x, lo), hi);
}

fn signum(x: f32) -> f32 {
    // Rust's f32::signum: +1 for +0.
    return select(1.0, -1.0, x < 0.0);
}

// The controls and whether thrust or slew limits kept them from what the
// allocation asked.
struct Command {
    c: Controls,
    limited: bool,
}

// The force that flies the course at a fraction `scale` of the profile's
// speed, with the arc's centripetal acceleration fed forward, saturated.
fn force_for(b: TrajIn, s: State, course: vec2<f32>, track: Tracking, scale: f32) -> vec2<f32> {
    let speed = track.speed * scale;
    let v_des = course * speed;
    // The centripetal force of a turn with the hull along the path is
    // (m + a1) v^2 / R: the lateral added mass does not enter.
    let ahead = perp(track.tangent) * (track.curvature * kept(speed) * speed * (b.mass_axial / b.control_mass));
    let f = ((v_des - s.vel) * P.k_v + ahead) * b.control_mass;
    let n = norm2(f);
    if (n > P.max_force) {
        return f * (P.max_force / n);
    }
    return f;
}

// What is left of a force v wanted from the line, sail and engines once the
// line takes its part towards the anchor within the winch's tension band.
fn line_rest(v: vec2<f32>, line: TetherLoad) -> vec2<f32> {
    let wanted = -dot2(v, line.radial);
    return v + line.radial * clampf(wanted, line.hold_min, line.hold_max);
}

// What the allocation over sail angles works from (twin of
// control::Allocation; the run's constants stay in P).
struct Allocation {
    sail_on: bool,
    engines_on: bool,
    abandoned: bool,
    vane: bool,
    w_vane: f32,
    air: Airflow,
    axis: vec2<f32>,
    axial_airspeed: f32,
    prev_sail: f32,
    f_req: vec2<f32>,
    line_across: vec2<f32>,
    line_wanted: f32,
    line: TetherLoad,
    yaw_accel: f32,
    yaw_rate: f32,
    m_damp: f32,
    lo1: f32,
    hi1: f32,
    lo2: f32,
    hi2: f32,
    shrink: f32,
    tol: f32,
    inv_ref2: f32,
}

// Stages 1 and 2 of the controller: guidance, heading and the allocation's
// limits (twin of control::control_begin).
fn control_begin(b: TrajIn, s: State, wind: vec2<f32>, track: Tracking, prev: Controls, abandoned: bool, line: TetherLoad) -> Allocation {
    // 1. Guidance.
    let course_angle = angle2(track.tangent) + fast_atan2(-track.cross_track, P.lookahead);
    var course = from_angle(course_angle);
    // On a taut line past the path's end: back along the last segment.
    let past = line.tension > 0.0 && track.beyond > 0.0;
    if (past) {
        course = from_angle(angle2(-track.tangent) + fast_atan2(track.cross_track, P.lookahead));
    }
    let air = airflow(s.heading, wind - s.vel);
    let upwind = -air.flow;
    let v2 = kept(air.speed) * air.speed;
    let w_air = v2 / (v2 + 1.0);
    let reversible = P.min_thrust < 0.0;
    let tailwind = dot2(wind - course * track.speed, course);
    var lead = course;
    if (reversible && tailwind > CONFLICT_AIRSPEED_MPS) {
        lead = -course;
    }
    let to_course = wrap_pi(angle2(lead) - s.heading);
    // On a taut line the profile's speed is at least the speed back to the
    // path.
    var profile = track;
    if (line.tension > 0.0) {
        profile.speed = max(track.speed, track.recover);
    }
    if (past) {
        profile.speed = track.recover;
    }
    var f_req = vec2<f32>(0.0, 0.0);
    if (!abandoned) {
        f_req = force_for(b, s, course, profile, 1.0);
    }

    // 2. Heading reference.
    let drag = table_lookup(0.0, 0.0, air.speed).x * b.drag_scale;
    let line_across = line.force - line.radial * dot2(line.force, line.radial);
    let need = line_rest(f_req - line_across + upwind * drag, line);
    let need_axial = dot2(need, upwind);
    let sail_on = P.mode != MODE_ENGINES;
    var sail_lift = 0.0;
    if (sail_on) {
        var share = 0.5;
        if (track.curvature != 0.0) {
            share = SAIL_TURN_SHARE;
        }
        sail_lift = share * abs(table_lookup(0.0, P.sail_max, air.speed).y);
    }
    let lateral = dot2(need, perp(upwind));
    let need_lateral = lateral - clampf(lateral, -sail_lift, sail_lift);
    var offset = 0.0;
    if (line.tension > 0.0) {
        let slope = abs(table_lookup(SLOPE_PROBE_RAD, 0.0, air.speed).y
            - table_lookup(-SLOPE_PROBE_RAD, 0.0, air.speed).y) / (SLOPE_PROBE_RAD + SLOPE_PROBE_RAD);
        offset = need_lateral / (slope + abs(need_axial) + P.soft_force);
    } else if (need_axial >= 0.0) {
        offset = fast_atan2(need_lateral, need_axial + P.soft_force);
    }
    let munk = abs(table_lookup(P.max_hull_angle, 0.0, air.speed).z);
    let authority = 0.5 * (P.max_thrust - P.min_thrust) * b.arm;
    let max_angle = P.max_hull_angle * min(authority / max(munk, authority), 1.0);
    let to_wind = wrap_pi(clampf(offset, -max_angle, max_angle) - air.beta);
    var light_need = need;
    if (track.curvature != 0.0) {
        light_need = need - perp(upwind) * (lateral - need_lateral);
    }
    var to_need = wrap_pi(angle2(light_need) - s.heading);
    if (reversible && abs(to_need) > HALF_PI && dot2(light_need, lead) < 0.0) {
        to_need = wrap_pi(to_need + PI);
    }
    let n2 = dot2(light_need, light_need);
    let w_need = n2 / (n2 + P.soft_force * P.soft_force);
    let light = 1.0 - w_air;
    let turn = w_air * to_wind + light * (w_need * to_need + (1.0 - w_need) * to_course);
    let hold0 = clampf((HOLD_AT_RAD - abs(turn)) / HOLD_SPAN_RAD, 0.0, 1.0);
    let hold = 1.0 - track.stopping * (1.0 - hold0);
    if (hold < 1.0 && !abandoned) {
        f_req = force_for(b, s, course, profile, hold);
    }
    let widen = 1.0 + 4.0 * v2;
    let accel_limit = P.max_yaw_accel * widen;
    let stop_rate = sqrt(2.0 * accel_limit * abs(turn));
    let rate_limit = min(P.max_yaw_rate * widen, stop_rate);
    var rate = clampf(P.k_p / P.k_d * turn, -rate_limit, rate_limit);
    if (track.curvature != 0.0) {
        let ur = s.vel - wind;
        let acc = perp(track.tangent) * (track.curvature * kept(track.speed) * track.speed);
        rate = rate + cross2(ur, acc) / max(dot2(ur, ur), 0.25);
    }
    var yaw_accel = P.k_d * (rate - s.yaw_rate);
    if (yaw_accel * s.yaw_rate >= 0.0) {
        yaw_accel = clampf(yaw_accel, -accel_limit, accel_limit);
    }

    // 3. Allocation over reachable sail angles.
    let axis = from_angle(s.heading);
    let axial_airspeed = dot2(s.vel - wind, axis);
    let engines_on = P.mode != MODE_SAIL;
    let lo1 = max(prev.f1 - P.slew_per_period, P.min_thrust);
    let hi1 = min(prev.f1 + P.slew_per_period, P.max_thrust);
    let lo2 = max(prev.f2 - P.slew_per_period, P.min_thrust);
    let hi2 = min(prev.f2 + P.slew_per_period, P.max_thrust);
    let t_guess = 0.5 * max(abs(prev.f1) + abs(prev.f2), 1.0);
    let w_per_n = engine_power(t_guess, axial_airspeed) / t_guess;
    let shrink = 0.5 * P.q * w_per_n * b.force_ref * b.force_ref;
    let inv_ref2 = 1.0 / (b.force_ref * b.force_ref);
    let tol = 1e-3 * P.max_thrust;

    let m_damp = b.yaw_damping * air.speed * s.yaw_rate;
    var w_vane = v2 / (v2 + VANE_AIRSPEED_MPS * VANE_AIRSPEED_MPS);
    if (!sail_on) {
        let l2 = need_lateral * need_lateral;
        w_vane = w_vane * (1.0 - l2 / (l2 + need_axial * need_axial + P.soft_force * P.soft_force));
    }
    let vane = line.tension > 0.0
        && abs(air.beta) < P.max_hull_angle
        && table_lookup(SLOPE_PROBE_RAD, 0.0, air.speed).z < table_lookup(-SLOPE_PROBE_RAD, 0.0, air.speed).z;
    // What the line should take, from the aerodynamic force at the sail
    // angle in force.
    var line_wanted = 0.0;
    if (line.tension > 0.0) {
        let a = aero_force(b, air, prev.sail);
        line_wanted = -dot2(f_req - line_across - a.force, line.radial);
    }
    return Allocation(sail_on, engines_on, abandoned, vane, w_vane, air, axis, axial_airspeed, prev.sail, f_req, line_across, line_wanted, line, yaw_accel, s.yaw_rate, m_damp, lo1, hi1, lo2, hi2, shrink, tol, inv_ref2);
}

// Stage 3: for each sail angle reachable within the sail's rate limit the
// thrusts in closed form, the cheapest candidate (twin of
// control::control_allocate).
fn control_allocate(b: TrajIn, al: Allocation) -> Command {
    let air = al.air;
    let line = al.line;
    let axis = al.axis;
    let lo1 = al.lo1;
    let hi1 = al.hi1;
    let lo2 = al.lo2;
    let hi2 = al.hi2;
    var best = Controls(0.0, 0.0, 0.0);
    var best_limited = false;
    var best_cost = 3.4028235e38;
    let mid = f32((SAIL_CANDIDATES - 1u) / 2u);
    for (var j = 0u; j < SAIL_CANDIDATES; j++) {
        let frac = (f32(j) - mid) / mid;
        var sail = 0.0;
        if (al.sail_on) {
            sail = clampf(al.prev_sail + frac * P.sail_step, -P.sail_max, P.sail_max);
        }
        let a = aero_force(b, air, sail);
        let wanted = al.f_req - al.line_across - a.force;
        let rest = line_rest(wanted, line);
        var f1 = 0.0;
        var f2 = 0.0;
        var limited = false;
        // Kept: the driver regroups the candidate's moment with the line's,
        // which the loop does not change, and the last bit moves.
        let held = kept(b.inertia * al.yaw_accel - a.moment) - line.moment + al.m_damp;
        var m_req = held;
        if (al.vane) {
            let free = -b.inertia * P.k_d * al.yaw_rate;
            m_req = held + al.w_vane * (free - held);
        }
        if (al.engines_on) {
            let wish = m_req / b.arm;
            let diff = clampf(wish, lo2 - hi1, hi2 - lo1);
            var t_star = dot2(rest, axis);
            if (al.abandoned) {
                t_star = 0.0;
            }
            let t_soft = signum(t_star) * max(abs(t_star) - al.shrink, 0.0);
            let s_lo = max(lo1 + lo1 + diff, lo2 + lo2 - diff);
            let s_hi = min(hi1 + hi1 + diff, hi2 + hi2 - diff);
            let sum = clampf(t_soft, s_lo, s_hi);
            f1 = clampf(0.5 * (sum - diff), lo1, hi1);
            f2 = clampf(0.5 * (sum + diff), lo2, hi2);
            limited = abs(wish - diff) > al.tol
                || abs(t_soft - sum) > al.tol
                || abs(f2 - f1 - diff) > al.tol
                || abs(f1 + f2 - sum) > al.tol;
        }
        let residual = line_rest(wanted - axis * (f1 + f2), line);
        let power = engine_power(f1, al.axial_airspeed) + engine_power(f2, al.axial_airspeed);
        let m_left = (m_req - (f2 - f1) * b.arm) / b.arm;
        let cost = (dot2(residual, residual) + m_left * m_left) * al.inv_ref2 + P.q * power;
        if (cost < best_cost) {
            best_cost = cost;
            best = Controls(sail, f1, f2);
            best_limited = limited;
        }
        if (!al.sail_on) {
            break;
        }
    }
    return Command(best, best_limited);
}
