// Equations of motion and RK4, twin of src/model/dynamics.rs,
// src/model/vertical.rs and src/model/engines.rs.

struct State {
    pos: vec2<f32>,
    heading: f32,
    vel: vec2<f32>,
    yaw_rate: f32,
    z: f32,
    vz: f32,
}

struct Controls {
    sail: f32,
    f1: f32,
    f2: f32,
}

struct Deriv {
    vel: vec2<f32>,
    yaw_rate: f32,
    acc: vec2<f32>,
    yaw_acc: f32,
    vz: f32,
    acc_z: f32,
    mask: f32,
}

struct Airflow {
    speed: f32,
    flow: vec2<f32>,
    beta: f32,
}

struct Aero {
    force: vec2<f32>,
    moment: f32,
    mask: f32,
}

fn airflow(heading: f32, v_air: vec2<f32>) -> Airflow {
    let speed = norm2(v_air);
    var flow = vec2<f32>(1.0, 0.0);
    if (speed > 1e-9) {
        flow = v_air * (1.0 / speed);
    }
    let from_dir = fast_atan2(-flow.y, -flow.x);
    return Airflow(speed, flow, heading - from_dir);
}

fn aero_force(b: TrajIn, air: Airflow, sail: f32) -> Aero {
    let t = table_lookup(air.beta, sail, air.speed);
    let p1 = t.x * b.drag_scale;
    return Aero(air.flow * p1 + perp(air.flow) * t.y, t.z, t.w);
}

fn derivative(b: TrajIn, s: State, c: Controls, w: vec2<f32>, dw: vec2<f32>, ts: TetherStep, tau: f32) -> Deriv {
    let air = airflow(s.heading, w - s.vel);
    let a = aero_force(b, air, c.sail);
    let line = line_load(ts, s, w, tau);
    let axis = from_angle(s.heading);
    let left = perp(axis);
    let ur = s.vel - w;
    let y1 = dot2(ur, axis);
    let y2 = dot2(ur, left);
    let rhs = a.force + axis * (c.f1 + c.f2) + line.force;
    let r = s.yaw_rate;
    let b1 = dot2(rhs, axis) + b.wind_axial * dot2(dw, axis) - r * b.added_diff * y2;
    let b2 = dot2(rhs, left) + b.wind_lateral * dot2(dw, left) - r * b.added_diff * y1;
    // Kept: the driver's algebra on the two products changes the last bit.
    let acc = vec2<f32>(kept(axis.x * (b1 / b.mass_axial) - axis.y * (b2 / b.mass_lateral)),
        kept(axis.y * (b1 / b.mass_axial) + axis.x * (b2 / b.mass_lateral)));
    let m_thrust = (c.f2 - c.f1) * b.arm;
    let m_damp = b.yaw_damping * air.speed * r;
    var vz = 0.0;
    var acc_z = 0.0;
    if (VERTICAL) {
        vz = s.vz;
        acc_z = vertical_acc(b, s, ts.lift, line.pull_down, ts.wz + ts.dwz * tau, ts.dwz);
    }
    // Kept: the driver regroups the sum with the line's moment (the aero
    // moment and the line's first), which changes the last bit.
    let yaw_acc = (kept(a.moment + m_thrust) + line.moment - m_damp) / b.inertia;
    return Deriv(s.vel, r, acc, yaw_acc, vz, acc_z, a.mask);
}

fn advance(s: State, d: Deriv, h: f32) -> State {
    return State(s.pos + d.vel * h, s.heading + d.yaw_rate * h, s.vel + d.acc * h, s.yaw_rate + d.yaw_acc * h,
        s.z + d.vz * h, s.vz + d.acc_z * h);
}

fn vertical_acc(b: TrajIn, s: State, lift: f32, pull_down: f32, wz: f32, dwz: f32) -> f32 {
    let rel = s.vz - wz;
    let drag = -P.v_drag_k * abs(rel) * rel;
    return (lift - pull_down + drag + b.wind_lateral * dwz) / b.mass_lateral;
}

// The free-lift command and whether the hold is awake (x, and y > 0).
fn buoyancy_command(s: State, pull_down: f32, lift_ff: f32, awake: bool) -> vec2<f32> {
    let e = s.z - P.v_target;
    let off = max(abs(e), abs(e + P.v_lead * s.vz));
    let on = (awake && off >= 0.5 * P.v_band) || off > P.v_band;
    let hold = pull_down - P.v_k_p * e - P.v_k_d * s.vz;
    let raw = select(pull_down, hold, on);
    let cmd = lift_ff + P.v_ff_gain * (raw - lift_ff);
    return vec2<f32>(min(max(cmd, P.v_lift_min), P.v_lift_max), select(0.0, 1.0, on));
}

fn buoyancy_lift(lift: f32, cmd: f32) -> f32 {
    let off = cmd - lift;
    let moved = lift + min(max(off, -P.v_lift_step), P.v_lift_step);
    return select(lift, moved, abs(off) > P.v_deadband);
}

fn buoyancy_energy(before: f32, after: f32) -> f32 {
    let d = after - before;
    return select(-P.v_cost_lower * d, P.v_cost_raise * d, d > 0.0);
}

fn comb(a: f32, b: f32, c: f32, d: f32, sixth: f32) -> f32 {
    return (a + 2.0 * (b + c) + d) * sixth;
}

struct Step {
    s: State,
    mask: f32,
}

fn rk4_step(b: TrajIn, s: State, c: Controls, w0: vec2<f32>, w1: vec2<f32>, dt: f32, ts: TetherStep) -> Step {
    let half = 0.5 * dt;
    let dw = (w1 - w0) * (1.0 / dt);
    let wm = (w0 + w1) * 0.5;
    let k1 = derivative(b, s, c, w0, dw, ts, 0.0);
    let k2 = derivative(b, advance(s, k1, half), c, wm, dw, ts, half);
    let k3 = derivative(b, advance(s, k2, half), c, wm, dw, ts, half);
    let k4 = derivative(b, advance(s, k3, dt), c, w1, dw, ts, dt);
    let sixth = dt / 6.0;
    let pos = s.pos + vec2<f32>(
        comb(k1.vel.x, k2.vel.x, k3.vel.x, k4.vel.x, sixth),
        comb(k1.vel.y, k2.vel.y, k3.vel.y, k4.vel.y, sixth),
    );
    let heading = s.heading + comb(k1.yaw_rate, k2.yaw_rate, k3.yaw_rate, k4.yaw_rate, sixth);
    let vel = s.vel + vec2<f32>(
        comb(k1.acc.x, k2.acc.x, k3.acc.x, k4.acc.x, sixth),
        comb(k1.acc.y, k2.acc.y, k3.acc.y, k4.acc.y, sixth),
    );
    let yaw_rate = s.yaw_rate + comb(k1.yaw_acc, k2.yaw_acc, k3.yaw_acc, k4.yaw_acc, sixth);
    let z = s.z + comb(k1.vz, k2.vz, k3.vz, k4.vz, sixth);
    let vz = s.vz + comb(k1.acc_z, k2.acc_z, k3.acc_z, k4.acc_z, sixth);
    return Step(State(pos, heading, vel, yaw_rate, z, vz), k1.mask);
}

fn engine_power(thrust: f32, axial_airspeed: f32) -> f32 {
    let t = abs(thrust);
    let v = select(axial_airspeed, -axial_airspeed, thrust < 0.0);
    let vh2 = t / P.two_rho_area;
    var vi: f32;
    if (v >= 0.0) {
        let half = 0.5 * v;
        vi = -half + sqrt(half * half + vh2);
    } else {
        let vh = sqrt(vh2);
        if (v <= -2.0 * vh) {
            return 0.0;
        }
        let x = v / vh;
        vi = vh * (1.0 + x * (-1.112 + x * (-1.372 + x * (-1.718 + x * -0.655))));
    }
    return max(t * (v + vi) * P.inv_efficiency, 0.0);
}
