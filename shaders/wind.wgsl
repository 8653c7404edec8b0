// The per-step wind generator, twin of src/model/wind/generator.rs.

struct WindState {
    drift_speed: f32,
    drift_dir: f32,
    turb_u: f32,
    x1: f32,
    x2: f32,
    gust_t: f32,
    gust_amp: f32,
    z1: f32,
    z2: f32,
}

fn wind_init(p: TrajIn, id: u32) -> WindState {
    let a = draw(id, STREAM_INIT, 0u);
    let b = draw(id, STREAM_INIT, 1u);
    let n01 = normal_pair(a.x, a.y);
    let n23 = normal_pair(a.z, a.w);
    let n4 = normal_pair(b.x, b.y).x;
    let unit = select(0.0, 1.0, p.turb_u_sigma > 0.0);
    var zw = vec2<f32>(0.0, 0.0);
    if (VERTICAL) {
        let c = draw(id, STREAM_INIT, 2u);
        zw = unit * normal_pair(c.x, c.y);
    }
    return WindState(
        p.drift_speed_sigma * n01.x,
        p.drift_dir_sigma * n01.y,
        p.turb_u_sigma * n23.x,
        unit * n23.y,
        unit * n4,
        -1.0,
        0.0,
        zw.x,
        zw.y,
    );
}

fn wind_step(p: TrajIn, s: WindState, id: u32, k: u32) -> WindState {
    let a = draw(id, STREAM_STEP_A, k);
    let b = draw(id, STREAM_STEP_B, k);
    let n01 = normal_pair(a.x, a.y);
    let n23 = normal_pair(a.z, a.w);
    let n4 = normal_pair(b.x, b.y).x;
    let x1 = p.phi0 * s.x1 + p.phi1 * s.x2 + p.chol0 * n23.y;
    let x2 = p.phi2 * s.x1 + p.phi3 * s.x2 + p.chol1 * n23.y + p.chol2 * n4;
    var gust_t = s.gust_t;
    var gust_amp = s.gust_amp;
    if (GUSTS) {
        if (gust_t >= 0.0) {
            gust_t = gust_t + P.dt;
            if (gust_t > p.gust_duration - 0.5 * P.dt) {
                gust_t = -1.0;
            }
        }
        if (gust_t < 0.0 && uniform01(b.z) < p.gust_p) {
            gust_t = 0.0;
            gust_amp = p.gust_amplitude * (0.5 + uniform01(b.w));
        }
    }
    var z1 = s.z1;
    var z2 = s.z2;
    if (VERTICAL) {
        let c = draw(id, STREAM_STEP_W, k);
        let m = normal_pair(c.x, c.y);
        z1 = p.phi_w0 * s.z1 + p.phi_w1 * s.z2 + p.chol_w0 * m.x;
        z2 = p.phi_w2 * s.z1 + p.phi_w3 * s.z2 + p.chol_w1 * m.x + p.chol_w2 * m.y;
    }
    return WindState(
        p.drift_speed_a * s.drift_speed + p.drift_speed_b * n01.x,
        p.drift_dir_a * s.drift_dir + p.drift_dir_b * n01.y,
        p.turb_u_a * s.turb_u + p.turb_u_b * n23.x,
        x1,
        x2,
        gust_t,
        gust_amp,
        z1,
        z2,
    );
}

fn turb_v(p: TrajIn, s: WindState) -> f32 {
    return p.turb_v_gain * (s.x1 + 1.7320508 * s.x2);
}

fn turb_w(p: TrajIn, s: WindState) -> f32 {
    return p.turb_w_gain * (s.z1 + 1.7320508 * s.z2);
}

fn gust(p: TrajIn, s: WindState) -> f32 {
    if (s.gust_t < 0.0) {
        return 0.0;
    }
    let phase = TWO_PI * s.gust_t / p.gust_duration;
    return 0.5 * s.gust_amp * (1.0 - sin_cos_f32(phase).y);
}

const NO_RECORD: u32 = 0xffffffffu;

fn record_since(i: u32, j: u32) -> f32 {
    return (wind_record[j].x - wind_record[i].x) + (wind_record[j].y - wind_record[i].y);
}

// The mean wind (speed, from-direction) at step boundary k; *j is the record
// point at or before the time, carried along the trajectory.
fn mean_wind(p: TrajIn, j: ptr<function, u32>, k: u32) -> vec2<f32> {
    if (RECORD) {
        if (p.record_start != NO_RECORD) {
            return record_mean_wind(p, j, k);
        }
    }
    return vec2<f32>(p.mean_speed, p.from_rad);
}

// The mean wind of a trajectory in the measured record.
fn record_mean_wind(p: TrajIn, j: ptr<function, u32>, k: u32) -> vec2<f32> {
    let i0 = p.record_start;
    let t = p.record_offset + f32(k) * P.dt;
    var i = max(*j, i0);
    while (i + 2u < P.record_len && record_since(i0, i + 1u) <= t) {
        i = i + 1u;
    }
    *j = i;
    let a = wind_record[i];
    let b = wind_record[i + 1u];
    let t_a = record_since(i0, i);
    let span = record_since(i0, i + 1u) - t_a;
    let f = min(max((t - t_a) / span, 0.0), 1.0);
    let vx = a.z + (b.z - a.z) * f;
    let vy = a.w + (b.w - a.w) * f;
    let speed = sqrt(vx * vx + vy * vy);
    if (speed < 1e-3) {
        return vec2<f32>(speed, p.from_rad);
    }
    return vec2<f32>(speed, fast_atan2(-vx, -vy));
}

fn wind_vector(p: TrajIn, s: WindState, mean: vec2<f32>) -> vec2<f32> {
    // Without gusts the sum adds the 0 that gust() would return.
    var g = 0.0;
    if (GUSTS) {
        g = gust(p, s);
    }
    let along = max(mean.x + s.drift_speed, 0.0) + s.turb_u + g;
    let lateral = turb_v(p, s);
    let f = mean.y + s.drift_dir;
    let sc = sin_cos_f32(f);
    let to = vec2<f32>(-sc.x, -sc.y);
    return to * along + perp(to) * lateral;
}
