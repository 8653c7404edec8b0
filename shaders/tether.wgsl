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
const WINCH_EXCESS_THRUST_SHARE: f32 = 0.25;
const CONTROL_FLOOR_FACTOR: f32 = 1.0;
const LINE_GIVE_M: f32 = 1.0;
const DRUM_END_M: f32 = 0.5;

const CATENARY_ITERATIONS: u32 = 8u;

struct TetherStep {
    anchor: vec2<f32>,
    anchor_vel: vec2<f32>,
    l0: f32,
    reel: f32,
    lift: f32,
    wz: f32,
    dwz: f32,
}

struct TetherLoad {
    force: vec2<f32>,
    moment: f32,
    tension: f32,
    anchor_tension: f32,
    anchor_up: f32,
    anchor_along: f32,
    grounded: f32,
    pull_down: f32,
    length: f32,
    length_rate: f32,
    radial: vec2<f32>,
    hold_min: f32,
    hold_max: f32,
    height: f32,
    horizontal: f32,
}

struct Catenary {
    h: f32,
    v: f32,
    stretch_share: f32,
    radial_stiffness: f32,
    anchor_tension: f32,
    anchor_v: f32,
    grounded: f32,
}

fn asinh_over(y: f32) -> f32 {
    let y2 = y * y;
    let series = 1.0 + y2 * (-0.16666667 + y2 * (0.075 + y2 * (-0.044642857 + y2 * 0.030381944)));
    let a = max(abs(y), 0.25);
    let big = ln_f32(a + sqrt(a * a + 1.0)) / a;
    return select(big, series, abs(y) < 0.25);
}

fn cbrt(x: f32) -> f32 {
    var y = max(sqrt(sqrt(x)), 1e-6);
    for (var i = 0u; i < 4u; i++) {
        y = (2.0 * y + x / (y * y)) / 3.0;
    }
    return y;
}

struct Lying {
    x: f32,
    z: f32,
    j11: f32,
    j12: f32,
    j21: f32,
    j22: f32,
    anchor: f32,
    grounded: f32,
}

fn lying(l0: f32, w: f32, mu_w: f32, h: f32, v_top: f32, inv_ea: f32) -> Lying {
    let v = max(v_top, 1e-6 * w * l0);
    let a = v / h;
    let sa = sqrt(1.0 + a * a);
    let s = v / w;
    let lg = max(l0 - s, 0.0);
    let loaded = min(lg, h / max(mu_w, 1e-30));
    let anchor = h - mu_w * loaded;
    let stretch = (h - 0.5 * mu_w * loaded) * loaded * inv_ea;
    let s_a = asinh_over(a);
    let over = s / h;
    let j12 = -over * a / (sa * (sa + 1.0));
    return Lying(
        lg + stretch + s * (h * inv_ea + s_a),
        s * (0.5 * v * inv_ea + a / (sa + 1.0)),
        (loaded + s) * inv_ea + over * (s_a - 1.0 / sa),
        j12 + (h - anchor) * inv_ea / w,
        j12,
        s * inv_ea + over / sa,
        anchor,
        lg + stretch,
    );
}

fn catenary(span: f32, rise: f32, l0: f32, w: f32, ea: f32, mu_w: f32) -> Catenary {
    let total = w * l0;
    let chord = sqrt(span * span + rise * rise);
    let cos = span / chord;
    let sin = rise / chord;
    let q = w * cos;
    let b = q * q * chord * chord * chord / 24.0;
    let stretch = ea * (chord - l0) / l0;
    let sag = sqrt(b / max(l0 - chord, 1e-9 * l0));
    let meet = cbrt(ea * b / l0);
    let t0 = select(min(sag, meet), max(stretch, meet), chord > l0);
    var h = max(t0 * cos, 1e-3 * (total + 1.0));
    var v = t0 * sin + 0.5 * total;
    let inv_ea = 1.0 / ea;
    var share = 1.0;
    var stiffness = 0.0;
    for (var i = 0u; i < CATENARY_ITERATIONS; i++) {
        let c = h / w;
        let s_last = v / w;
        let r = max(rise - 0.5 * w * s_last * s_last * inv_ea, 0.0);
        v = select(v, w * sqrt(r * (r + 2.0 * c)), v < total);
        let a = v / h;
        let b = (v - total) / h;
        let sa = sqrt(1.0 + a * a);
        let sb = sqrt(1.0 + b * b);
        let g = select((a * sb - b * sa) / total, (a + b) / (h * (a * sb + b * sa)), a * b > 0.0);
        let y = g * total;
        let s_y = asinh_over(y);
        let prod = sa * sb;
        let ground = v < total;
        let lie = lying(l0, w, mu_w, h, v, inv_ea);
        let x = select(h * l0 * (inv_ea + g * s_y), lie.x, ground);
        let z = select(l0 * ((v - 0.5 * total) * inv_ea + (a + b) / (sa + sb)), lie.z, ground);
        let j11 = select(l0 * (inv_ea + g * (s_y - 1.0 / prod)), lie.j11, ground);
        let j12f = -l0 * (a + b) / (h * (sa + sb) * prod);
        let j12 = select(j12f, lie.j12, ground);
        let j21 = select(j12f, lie.j21, ground);
        let j22 = select(l0 * (inv_ea + g / prod), lie.j22, ground);
        let fx = x - span;
        let fz = z - rise;
        let det = j11 * j22 - j12 * j21;
        let dh = (j22 * fx - j12 * fz) / det;
        let dv = (j11 * fz - j21 * fx) / det;
        h = min(max(h - dh, 0.25 * h), 4.0 * h);
        v = v - dv;
        let along = j11 * cos * cos + (j12 + j21) * cos * sin + j22 * sin * sin;
        share = min(l0 * inv_ea / along, 1.0);
        stiffness = j22 / det;
    }
    let ground = v < total;
    let lie = lying(l0, w, mu_w, h, v, inv_ea);
    let v_a = v - total;
    return Catenary(
        h,
        v,
        share,
        stiffness,
        select(sqrt(h * h + v_a * v_a), lie.anchor, ground),
        select(v_a, 0.0, ground),
        select(0.0, lie.grounded, ground),
    );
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
    return TetherLoad(vec2<f32>(0.0, 0.0), 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, vec2<f32>(0.0, 0.0), 0.0, 0.0, 0.0, 0.0);
}

// The line's load, or none without a tether (a pipeline without one holds
// no line code).
fn line_load(ts: TetherStep, s: State, w: vec2<f32>, tau: f32) -> TetherLoad {
    if (TETHER) {
        return tether_force(ts, s, w, tau);
    }
    return no_load();
}

fn tether_force(ts: TetherStep, s: State, w: vec2<f32>, tau: f32) -> TetherLoad {
    let axis = from_angle(s.heading);
    let attach = s.pos + axis * P.t_arm;
    let v_attach = s.vel + perp(axis) * (s.yaw_rate * P.t_arm);
    let anchor = ts.anchor + ts.anchor_vel * tau;
    let rel = attach - anchor;
    var h = P.t_height;
    if (P.t_vertical != 0u) {
        h = s.z;
    }
    let length = sqrt(dot2(rel, rel) + h * h);
    let inv_l = 1.0 / length;
    // Kept: with the vertical rate's term below, the driver's
    // a * c + b * c -> (a + b) * c parts from the CPU's bits.
    var l_dot = kept(dot2(rel, v_attach - ts.anchor_vel) * inv_l);
    if (P.t_vertical != 0u) {
        l_dot = l_dot + h * s.vz * inv_l;
    }
    let l0 = ts.l0 + ts.reel * tau;
    // Kept: the catenary squares it, and the driver's sqrt(a) * sqrt(a) -> a
    // parts from the CPU's bits.
    let horizontal = kept(sqrt(dot2(rel, rel)));
    var pull: vec2<f32>;
    var tension = 0.0;
    var pull_v: f32;
    var held = 0.0;
    var anchor_tension: f32;
    var anchor_up = h;
    var anchor_along = horizontal;
    var grounded = 0.0;
    if (P.t_weight > 0.0) {
        let cat = catenary(horizontal, h, l0, P.t_weight, P.t_ea, P.t_friction_w);
        let top = sqrt(cat.h * cat.h + cat.v * cat.v);
        let damped = top + P.t_damping * (l_dot - ts.reel) * cat.stretch_share;
        let k = max(damped, 0.0) / top;
        let radial = rel * (1.0 / (horizontal + 1e-9));
        pull = radial * (cat.h * k);
        tension = top * k;
        pull_v = cat.v * k;
        held = cat.h * k - cat.radial_stiffness * LINE_GIVE_M;
        anchor_tension = cat.anchor_tension * k;
        anchor_up = cat.anchor_v;
        anchor_along = cat.h;
        grounded = cat.grounded;
    } else {
        if (length > l0) {
            tension = max(P.t_ea * (length - l0) / l0 + P.t_damping * (l_dot - ts.reel), 0.0);
        }
        pull = rel * (tension * inv_l);
        pull_v = tension * h * inv_l;
        anchor_tension = tension;
    }
    let v_rel = w - (v_attach + ts.anchor_vel) * 0.5;
    var along: f32;
    var vn_z: f32;
    if (P.t_vertical != 0u) {
        let vr_z = ts.wz + ts.dwz * tau - 0.5 * s.vz;
        along = (dot2(v_rel, rel) + vr_z * h) * inv_l;
        vn_z = vr_z - along * h * inv_l;
    } else {
        along = dot2(v_rel, rel) * inv_l;
        vn_z = -along * h * inv_l;
    }
    let vn = v_rel - rel * (along * inv_l);
    let vn_abs = sqrt(dot2(vn, vn) + vn_z * vn_z);
    let drag = 0.5 * P.t_drag_k * length * vn_abs;
    let force = vn * drag - pull;
    var taut = 0.0;
    if (tension > 0.0) {
        taut = 1.0;
    }
    return TetherLoad(
        force,
        P.t_arm * (axis.x * force.y - axis.y * force.x),
        tension,
        anchor_tension,
        anchor_up,
        anchor_along,
        grounded,
        pull_v - drag * vn_z,
        length,
        l_dot,
        rel * (1.0 / (horizontal + 1e-9)),
        max(CONTROL_FLOOR_FACTOR * WINCH_PRETENSION_N * horizontal * inv_l, held) * taut,
        tension_ceiling(h, length) * horizontal * inv_l * taut,
        h,
        horizontal,
    );
}

fn winch_power(t: f32, reel: f32) -> f32 {
    if (reel < 0.0) {
        return -t * reel / P.t_efficiency;
    }
    return -t * reel * P.t_efficiency * P.t_regen;
}

fn tension_ceiling(height: f32, length: f32) -> f32 {
    return WINCH_CEILING_LIFT_FRAC * P.t_ceiling_lift * length / max(height, 1.0);
}

fn winch_command(ts: TetherStep, s: State, track: Tracking, line: TetherLoad, wanted: f32, abandoned: bool) -> f32 {
    if (abandoned) {
        return 0.0;
    }
    let nearest = s.pos - perp(track.tangent) * track.cross_track;
    let r = nearest + from_angle(s.heading) * P.t_arm - ts.anchor;
    let h = line.height;
    let path_len = sqrt(dot2(r, r) + h * h);
    let path_rate = dot2(track.tangent * track.speed, r) / path_len;
    let stretch = 1.0 + line.tension / P.t_ea;
    let cos_path = sqrt(dot2(r, r)) / path_len;
    // A heavy line planned on no more than the wanted pull and a quarter
    // of one engine's thrust.
    var planned = line.tension;
    if (P.t_weight > 0.0) {
        planned = min(line.tension, wanted + P.t_weight * h + P.max_thrust * WINCH_EXCESS_THRUST_SHARE);
    }
    let to_path = unstretched_for(path_len, cos_path, planned);
    let radius = path_rate / stretch + max(WINCH_RADIUS_GAIN_PER_S * (to_path - ts.l0), -WINCH_PULL_MPS);
    let cos_line = line.horizontal / line.length;
    let floor = unstretched_for(line.length, cos_line, WINCH_PRETENSION_N);
    let ceiling = unstretched_for(line.length, cos_line, tension_ceiling(h, line.length));
    let fastest_out = line.length_rate + WINCH_TENSION_GAIN_PER_S * (floor - ts.l0);
    let fastest_in = line.length_rate + WINCH_TENSION_GAIN_PER_S * (ceiling - ts.l0);
    return min(max(max(min(radius, fastest_out), fastest_in), -P.t_reel_max), P.t_reel_max);
}

fn unstretched_for(chord_in: f32, cos: f32, t_top: f32) -> f32 {
    // Opaque here and below: the driver regroups the callers' products
    // with the chord, these products (with chord * chord in the height and
    // the constant 24), h * h into the root's argument and the sum of the
    // lying length, each parting from the CPU's bits.
    let chord = opaque(chord_in);
    let stretch = 1.0 + t_top / P.t_ea;
    if (P.t_weight > 0.0) {
        let w = P.t_weight;
        let q = w * cos;
        let span = chord * cos;
        let h = sqrt(max(chord * chord - span * span, 0.0));
        let t = max(t_top, w * h + WINCH_PRETENSION_N);
        let q3 = opaque(q * q) * opaque(chord * chord * chord);
        let sag = (chord + q3 / (24.0 * opaque(t * t))) / stretch;
        let a = (t - w * h) / w;
        let hanging = sqrt(opaque(h) * h + 2.0 * h * a);
        let reach = hanging * asinh_over(hanging / a);
        let lying = (opaque(span - reach) + hanging) / stretch;
        return select(sag, min(sag, lying), reach < span);
    }
    return chord / stretch;
}
fn starting_length(chord: f32, cos: f32) -> f32 {
    if (P.t_weight > 0.0) {
        return unstretched_for(chord, cos, P.t_weight * chord);
    }
    return chord;
}

fn winch_reel(reel: f32, cmd: f32, l0: f32, dt: f32) -> f32 {
    let r = reel + min(max(cmd - reel, -P.t_reel_step), P.t_reel_step);
    return min(max(r, (P.t_l_min - l0) / dt), (P.t_l_max - l0) / dt);
}
