// The tether and its winch, twin of src/model/tether.rs. The anchor's path
// follows the mission path in `segments` (from P.anchor_first).

const TENSION_BINS: u32 = 64u;
const TENSION_LO_N: f32 = 1.0;
// TENSION_BINS / log2(1e5 / 1).
const TENSION_PER_LOG2: f32 = 3.853184;
const WINCH_PULL_MPS: f32 = 0.3;
const WINCH_RADIUS_GAIN_PER_S: f32 = 0.5;
const WINCH_TENSION_GAIN_PER_S: f32 = 2.0;
const WINCH_PRETENSION_N: f32 = 5.0;
const WINCH_CEILING_LIFT_FRAC: f32 = 0.5;
const CONTROL_FLOOR_FACTOR: f32 = 1.0;

struct TetherStep {
    anchor: vec2<f32>,
    anchor_vel: vec2<f32>,
    l0: f32,
    reel: f32,
}

struct TetherLoad {
    force: vec2<f32>,
    moment: f32,
    tension: f32,
    pull_down: f32,
    length: f32,
    length_rate: f32,
    radial: vec2<f32>,
    hold_min: f32,
    hold_max: f32,
}

fn tension_bin(t: f32) -> u32 {
    let x = log2(max(t, TENSION_LO_N) / TENSION_LO_N) * TENSION_PER_LOG2;
    return min(u32(max(x, 0.0)), TENSION_BINS - 1u);
}

fn anchor_at(t: f32) -> vec2<f32> {
    let last = P.anchor_first + P.anchor_count - 1u;
    let total = segments[last].s0 + segments[last].length;
    let s = min(P.anchor_speed * t, total);
    var i = P.anchor_first;
    while (i < last && segments[i + 1u].s0 <= s) {
        i = i + 1u;
    }
    let seg = segments[i];
    return vec2<f32>(seg.sx, seg.sy) + vec2<f32>(seg.tx, seg.ty) * min(s - seg.s0, seg.length);
}

fn no_load() -> TetherLoad {
    return TetherLoad(vec2<f32>(0.0, 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, vec2<f32>(0.0, 0.0), 0.0, 0.0);
}

fn tether_force(ts: TetherStep, s: State, w: vec2<f32>, tau: f32) -> TetherLoad {
    if (P.tether_on == 0u) {
        return no_load();
    }
    let axis = from_angle(s.heading);
    let attach = s.pos + axis * P.t_arm;
    let v_attach = s.vel + perp(axis) * (s.yaw_rate * P.t_arm);
    let anchor = ts.anchor + ts.anchor_vel * tau;
    let rel = attach - anchor;
    let h = P.t_height;
    let length = sqrt(dot2(rel, rel) + h * h);
    let inv_l = 1.0 / length;
    let l_dot = dot2(rel, v_attach - ts.anchor_vel) * inv_l;
    let l0 = ts.l0 + ts.reel * tau;
    var tension = 0.0;
    if (length > l0) {
        tension = max(P.t_ea * (length - l0) / l0 + P.t_damping * (l_dot - ts.reel), 0.0);
    }
    let v_rel = w - (v_attach + ts.anchor_vel) * 0.5;
    let along = dot2(v_rel, rel) * inv_l;
    let vn = v_rel - rel * (along * inv_l);
    let vn_z = -along * h * inv_l;
    let vn_abs = sqrt(dot2(vn, vn) + vn_z * vn_z);
    let drag = 0.5 * P.t_drag_k * length * vn_abs;
    let force = vn * drag - rel * (tension * inv_l);
    let horizontal = sqrt(dot2(rel, rel));
    var taut = 0.0;
    if (tension > 0.0) {
        taut = 1.0;
    }
    return TetherLoad(
        force,
        P.t_arm * (axis.x * force.y - axis.y * force.x),
        tension,
        tension * h * inv_l - drag * vn_z,
        length,
        l_dot,
        rel * (1.0 / (horizontal + 1e-9)),
        CONTROL_FLOOR_FACTOR * WINCH_PRETENSION_N * horizontal * inv_l * taut,
        tension_ceiling(length) * horizontal * inv_l * taut,
    );
}

fn winch_power(t: f32, reel: f32) -> f32 {
    if (reel < 0.0) {
        return -t * reel / P.t_efficiency;
    }
    return -t * reel * P.t_efficiency * P.t_regen;
}

fn tension_ceiling(length: f32) -> f32 {
    return WINCH_CEILING_LIFT_FRAC * P.t_free_lift * length / P.t_height;
}

fn winch_command(ts: TetherStep, s: State, track: Tracking, line: TetherLoad, abandoned: bool) -> f32 {
    if (P.tether_on == 0u || abandoned) {
        return 0.0;
    }
    let nearest = s.pos - perp(track.tangent) * track.cross_track;
    let r = nearest + from_angle(s.heading) * P.t_arm - ts.anchor;
    let path_len = sqrt(dot2(r, r) + P.t_height * P.t_height);
    let path_rate = dot2(track.tangent * track.speed, r) / path_len;
    let stretch = 1.0 + line.tension / P.t_ea;
    let to_path = path_len / stretch;
    let radius = path_rate / stretch + max(WINCH_RADIUS_GAIN_PER_S * (to_path - ts.l0), -WINCH_PULL_MPS);
    let floor = line.length / (1.0 + WINCH_PRETENSION_N / P.t_ea);
    let ceiling = line.length / (1.0 + tension_ceiling(line.length) / P.t_ea);
    let fastest_out = line.length_rate + WINCH_TENSION_GAIN_PER_S * (floor - ts.l0);
    let fastest_in = line.length_rate + WINCH_TENSION_GAIN_PER_S * (ceiling - ts.l0);
    return min(max(max(min(radius, fastest_out), fastest_in), -P.t_reel_max), P.t_reel_max);
}

fn winch_reel(reel: f32, cmd: f32, l0: f32, dt: f32) -> f32 {
    let r = reel + min(max(cmd - reel, -P.t_reel_step), P.t_reel_step);
    return min(max(r, (P.t_l_min - l0) / dt), (P.t_l_max - l0) / dt);
}
