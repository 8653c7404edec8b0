// The controller, twin of src/model/control.rs.

const SAIL_CANDIDATES: u32 = 7u;

fn clampf(x: f32, lo: f32, hi: f32) -> f32 {
    return min(max(x, lo), hi);
}

fn signum(x: f32) -> f32 {
    // Rust's f32::signum: +1 for +0.
    return select(1.0, -1.0, x < 0.0);
}

fn control_update(b: TrajIn, s: State, wind: vec2<f32>, track_e: f32, tangent: vec2<f32>, prev: Controls) -> Controls {
    // 1. Guidance.
    let course = angle2(tangent) + fast_atan2(-track_e, P.lookahead);
    let v_des = from_angle(course) * P.speed;
    var f_req = (v_des - s.vel) * (b.control_mass * P.k_v);
    let f_norm = norm2(f_req);
    if (f_norm > P.max_force) {
        f_req = f_req * (P.max_force / f_norm);
    }

    // 2. Heading reference.
    let air = airflow(s.heading, wind - s.vel);
    let upwind = -air.flow;
    let drag = table_lookup(0.0, 0.0, air.speed).x * b.drag_scale;
    let need = f_req + upwind * drag;
    let need_axial = dot2(need, upwind);
    let sail_on = P.mode != MODE_ENGINES;
    var sail_lift = 0.0;
    if (sail_on) {
        sail_lift = 0.5 * abs(table_lookup(0.0, P.sail_max, air.speed).y);
    }
    let lateral = dot2(need, perp(upwind));
    let need_lateral = lateral - clampf(lateral, -sail_lift, sail_lift);
    let forward = need_axial >= 0.0;
    let reversible = P.min_thrust < 0.0;
    var offset = 0.0;
    if (forward || reversible) {
        let sgn = select(-1.0, 1.0, forward);
        offset = fast_atan2(sgn * need_lateral, abs(need_axial) + P.soft_force);
    }
    let munk = abs(table_lookup(P.max_hull_angle, 0.0, air.speed).z);
    let authority = 0.5 * (P.max_thrust - P.min_thrust) * b.arm;
    let max_angle = P.max_hull_angle * min(authority / max(munk, authority), 1.0);
    let to_wind = wrap_pi(clampf(offset, -max_angle, max_angle) - air.beta);
    var to_need = wrap_pi(angle2(need) - s.heading);
    if (reversible && abs(to_need) > HALF_PI) {
        to_need = wrap_pi(to_need + PI);
    }
    let n2 = dot2(need, need);
    let w_need = n2 / (n2 + P.soft_force * P.soft_force);
    let v2 = air.speed * air.speed;
    let w_air = v2 / (v2 + 1.0);
    let turn = w_air * to_wind + (1.0 - w_air) * w_need * to_need;
    let yaw_accel = P.k_p * turn - P.k_d * s.yaw_rate;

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

    var best = Controls(0.0, 0.0, 0.0);
    var best_cost = 3.4028235e38;
    let mid = f32((SAIL_CANDIDATES - 1u) / 2u);
    for (var j = 0u; j < SAIL_CANDIDATES; j++) {
        let frac = (f32(j) - mid) / mid;
        var sail = 0.0;
        if (sail_on) {
            sail = clampf(prev.sail + frac * P.sail_step, -P.sail_max, P.sail_max);
        }
        let a = aero_force(b, air, sail);
        let rest = f_req - a.force;
        var f1 = 0.0;
        var f2 = 0.0;
        let m_req = b.inertia * yaw_accel - a.moment;
        if (engines_on) {
            let diff = clampf(m_req / b.arm, lo2 - hi1, hi2 - lo1);
            let t_star = dot2(rest, axis);
            let t_soft = signum(t_star) * max(abs(t_star) - shrink, 0.0);
            let s_lo = max(lo1 + lo1 + diff, lo2 + lo2 - diff);
            let s_hi = min(hi1 + hi1 + diff, hi2 + hi2 - diff);
            let sum = clampf(t_soft, s_lo, s_hi);
            f1 = clampf(0.5 * (sum - diff), lo1, hi1);
            f2 = clampf(0.5 * (sum + diff), lo2, hi2);
        }
        let residual = rest - axis * (f1 + f2);
        let power = engine_power(f1, axial_airspeed) + engine_power(f2, axial_airspeed);
        let m_left = (m_req - (f2 - f1) * b.arm) / b.arm;
        let cost = (dot2(residual, residual) + m_left * m_left) * inv_ref2 + P.q * power;
        if (cost < best_cost) {
            best_cost = cost;
            best = Controls(sail, f1, f2);
        }
        if (!sail_on) {
            break;
        }
    }
    return best;
}
