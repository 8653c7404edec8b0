// The flight kernel: each invocation flies trajectories from the chunk's
// work queue, keeping their states in traj_state between dispatches. Twin
// of flight_init / flight_step in src/model/flight/ (mod.rs, and end.rs
// for the step's end).

const TRACE_WIDTH: u32 = 17u;
const ELEVATION_BINS: u32 = 45u;
// 180 / pi / 2 degrees per bin.
const ELEVATION_PER_RAD: f32 = 28.64789;

fn load_state(t: TrajState) -> State {
    return State(vec2<f32>(t.px, t.py), t.heading, vec2<f32>(t.vx, t.vy), t.yaw_rate, t.z, t.vz);
}

fn load_wind(t: TrajState) -> WindState {
    return WindState(t.drift_speed, t.drift_dir, t.turb_u, t.x1, t.x2, t.gust_t, t.gust_amp, t.z1, t.z2);
}

fn elevation_bin(e: f32) -> u32 {
    return min(u32(max(e * ELEVATION_PER_RAD, 0.0)), ELEVATION_BINS - 1u);
}

// Stores the motion, the wind processes and the wind at the step boundary:
// the inverse of load_state and load_wind.
fn store_motion(t: ptr<function, TrajState>, s: State, ws: WindState, w: vec2<f32>) {
    (*t).px = s.pos.x;
    (*t).py = s.pos.y;
    (*t).heading = s.heading;
    (*t).vx = s.vel.x;
    (*t).vy = s.vel.y;
    (*t).yaw_rate = s.yaw_rate;
    (*t).z = s.z;
    (*t).vz = s.vz;
    (*t).z1 = ws.z1;
    (*t).z2 = ws.z2;
    (*t).drift_speed = ws.drift_speed;
    (*t).drift_dir = ws.drift_dir;
    (*t).turb_u = ws.turb_u;
    (*t).x1 = ws.x1;
    (*t).x2 = ws.x2;
    (*t).gust_t = ws.gust_t;
    (*t).gust_amp = ws.gust_amp;
    (*t).w0x = w.x;
    (*t).w0y = w.y;
}

fn is_finite(x: f32) -> bool {
    // NaN fails the comparison; infinities exceed the largest float.
    return abs(x) <= 3.4028235e38;
}

fn write_trace(i: u32, t: TrajState) {
    if (P.traj_offset + i >= P.trace_count) {
        return;
    }
    let base = ((P.traj_offset + i) * (P.steps_total + 1u) + t.flown) * TRACE_WIDTH;
    traces[base + 0u] = f32(t.flown);
    traces[base + 1u] = t.px;
    traces[base + 2u] = t.py;
    traces[base + 3u] = t.heading;
    traces[base + 4u] = t.vx;
    traces[base + 5u] = t.vy;
    traces[base + 6u] = t.w0x;
    traces[base + 7u] = t.w0y;
    traces[base + 8u] = t.sail;
    traces[base + 9u] = t.f1;
    traces[base + 10u] = t.f2;
    traces[base + 11u] = t.path_error;
    traces[base + 12u] = t.tension;
    traces[base + 13u] = t.l0;
    traces[base + 14u] = t.z;
    traces[base + 15u] = t.elevation;
    traces[base + 16u] = t.lift;
}

fn rates(s: State, c: Controls, w: vec2<f32>) -> vec2<f32> {
    let axis = from_angle(s.heading);
    let axial = dot2(s.vel - w, axis);
    let power = engine_power(c.f1, axial) + engine_power(c.f2, axial);
    let work = dot2(axis * (c.f1 + c.f2), s.vel);
    return vec2<f32>(power, work);
}

fn flight_init(p: TrajIn, id: u32) -> TrajState {
    let ws = wind_init(p, id);
    var record_j = p.record_start;
    let w0 = wind_vector(p, ws, mean_wind(p, &record_j, 0u));
    let first = segments[0];
    var heading = angle2(vec2<f32>(first.tx, first.ty));
    if (norm2(w0) > 0.1) {
        heading = angle2(-w0);
    }
    let pos = vec2<f32>(first.sx, first.sy);
    let near = path_nearest(0u, 0.0, pos);
    let s0 = State(pos, heading, vec2<f32>(0.0, 0.0), 0.0, P.v_target, 0.0);
    var wz0 = 0.0;
    if (VERTICAL) {
        wz0 = turb_w(p, ws);
    }
    // The winch starts with the length given, or the line just taut.
    var l0 = 0.0;
    if (TETHER) {
        if (P.t_l_start > 0.0) {
            l0 = P.t_l_start;
        } else {
            let at_rest = TetherStep(anchor_at(0.0), vec2<f32>(0.0, 0.0), 1.0, 0.0, P.v_lift, 0.0, 0.0);
            let line0 = tether_force(at_rest, s0, w0, 0.0);
            l0 = min(max(starting_length(line0.length, line0.horizontal / line0.length), P.t_l_min), P.t_l_max);
        }
    }
    var elevation = 0.0;
    var lift_ff = 0.0;
    var tension = 0.0;
    if (TETHER) {
        let at = TetherStep(anchor_at(0.0), vec2<f32>(0.0, 0.0), l0, 0.0, P.v_lift, wz0, 0.0);
        let line = tether_force(at, s0, w0, 0.0);
        elevation = fast_atan2(line.anchor_up, line.anchor_along);
        lift_ff = line.pull_down;
        tension = line.tension;
    }
    var t: TrajState;
    store_motion(&t, s0, ws, w0);
    t.sail = 0.0;
    t.f1 = 0.0;
    t.f2 = 0.0;
    t.seg = 0u;
    t.saturated_steps = 0u;
    t.mseg = near.mseg;
    t.path_error = near.error;
    t.p0 = 0.0;
    t.wr0 = 0.0;
    t.energy = 0.0;
    t.energy_c = 0.0;
    t.work = 0.0;
    t.work_c = 0.0;
    t.e2 = 0.0;
    t.e2_c = 0.0;
    t.distance = 0.0;
    t.distance_c = 0.0;
    t.corridor_steps = 0u;
    t.max_e = abs(near.error);
    t.progress = near.arc;
    t.covered = 0.0;
    t.fallback = 0u;
    t.flown = 0u;
    t.flags = FLAG_HOLD_AWAKE;
    t.stall_mark = near.arc;
    t.stall_steps = 0u;
    t.window_steps = 0u;
    t.window_saturated = 0u;
    t.window_drum_end = 0u;
    t.window_lift_bound = 0u;
    t.window_sail_bound = 0u;
    t.record_j = record_j;
    t.l0 = l0;
    t.reel = 0.0;
    t.reel_cmd = 0.0;
    t.tension = tension;
    t.max_tension = 0.0;
    t.max_anchor = 0.0;
    t.max_grounded = 0.0;
    t.min_margin = P.t_free_lift;
    t.slack_steps = 0u;
    t.winch_energy = 0.0;
    t.winch_energy_c = 0.0;
    t.lift = P.v_lift;
    t.lift_cmd = P.v_lift;
    t.wz0 = wz0;
    t.elevation = elevation;
    t.alt_e2 = 0.0;
    t.alt_e2_c = 0.0;
    t.max_alt_e = 0.0;
    t.min_alt = s0.z;
    t.min_elev = elevation;
    t.max_elev = elevation;
    t.min_lift = P.v_lift;
    t.max_lift = P.v_lift;
    t.buoyancy_energy = 0.0;
    t.buoyancy_energy_c = 0.0;
    t.lift_ff = lift_ff;
    return t;
}

// The tether over step k of the trajectory in t: the anchor's chord and
// the winch's length (twin of flight::tether_step).
fn tether_step(t: TrajState, k: u32) -> TetherStep {
    let dt = P.dt;
    var ts = TetherStep(vec2<f32>(0.0, 0.0), vec2<f32>(0.0, 0.0), t.l0, t.reel, t.lift, t.wz0, 0.0);
    if (TETHER) {
        let t_k = f32(k) * dt;
        ts.anchor = anchor_at(t_k);
        ts.anchor_vel = (anchor_at(t_k + dt) - ts.anchor) * (1.0 / dt);
    }
    return ts;
}

// The controller at a control instant, step k of the trajectory: guidance,
// the allocation, the winch's and the buoyancy's commands, and the power
// and work rates at the step's start under the new controls (twin of
// step_begin's control instant: step_guide, control_allocate, step_steer).
fn control_phase(p: TrajIn, st: ptr<function, TrajState>, k: u32) {
    var t = *st;
    let s = load_state(t);
    var c = Controls(t.sail, t.f1, t.f2);
    let w0 = vec2<f32>(t.w0x, t.w0y);
    let ts = tether_step(t, k);
    let track = path_track(t.seg, s.pos, norm2(w0));
    t.seg = track.seg;
    let line = line_load(ts, s, w0, 0.0);
    let abandoned = (t.flags & FLAG_ABANDONED) != 0u;
    let al = control_begin(p, s, w0, track, c, abandoned, line);
    let cmd = control_allocate(p, al);
    if (TETHER) {
        t.reel_cmd = winch_command(ts, s, track, line, al.line_wanted, abandoned);
    }
    if (BUOYANCY) {
        let b = buoyancy_command(s, line.pull_down, t.lift_ff, (t.flags & FLAG_HOLD_AWAKE) != 0u);
        t.lift_cmd = b.x;
        t.lift_ff = b.x;
        t.flags = select(t.flags & ~FLAG_HOLD_AWAKE, t.flags | FLAG_HOLD_AWAKE, b.y > 0.0);
    }
    c = cmd.c;
    t.flags = select(t.flags & ~FLAG_SATURATED, t.flags | FLAG_SATURATED, cmd.limited);
    let r0 = rates(s, c, w0);
    t.p0 = r0.x;
    t.wr0 = r0.y;
    t.sail = c.sail;
    t.f1 = c.f1;
    t.f2 = c.f2;
    *st = t;
}

// Step k of the trajectory under the controls in *st: the winch, the wind,
// the RK4 step, outcomes and metrics (twin of the rest of flight_step:
// step_wind, rk4_step, step_end).
fn motion_step(p: TrajIn, id: u32, i: u32, st: ptr<function, TrajState>, k: u32) {
    let dt = P.dt;
    let half_dt = 0.5 * dt;
    var t = *st;
    var s = load_state(t);
    var c = Controls(t.sail, t.f1, t.f2);
    let w0 = vec2<f32>(t.w0x, t.w0y);
    var ts = tether_step(t, k);
    if (TETHER) {
        t.reel = winch_reel(t.reel, t.reel_cmd, t.l0, dt);
        ts.reel = t.reel;
    }
    if (BUOYANCY) {
        ts.lift = buoyancy_lift(t.lift, t.lift_cmd);
    }
    let ws = wind_step(p, load_wind(t), id, k + 1u);
    var record_j = t.record_j;
    let w1 = wind_vector(p, ws, mean_wind(p, &record_j, k + 1u));
    t.record_j = record_j;
    var wz1 = 0.0;
    if (VERTICAL) {
        wz1 = turb_w(p, ws);
        ts.dwz = (wz1 - t.wz0) / dt;
    }
    let step = rk4_step(p, s, c, w0, w1, dt, ts);
    var next = step.s;
    next.heading = wrap_pi(next.heading);
    if (!is_finite(next.pos.x + next.pos.y + next.heading + next.vel.x + next.vel.y + next.yaw_rate)
        || !is_finite(next.z + next.vz)) {
        t.flags = t.flags | FLAG_NUMERICAL;
        *st = t;
        return;
    }
    let inside = next.pos.x >= P.bound_x0 && next.pos.y >= P.bound_y0 && next.pos.x <= P.bound_x1 && next.pos.y <= P.bound_y1;
    if (!inside) {
        t.flags = t.flags | FLAG_BLOWN_OFF;
        *st = t;
        return;
    }
    let r1 = rates(next, c, w1);
    if (TETHER) {
        // The winch's energy joins the engines' (and its work the paper's
        // work term).
        let t0 = tether_force(ts, s, w0, 0.0).tension;
        let end = tether_force(ts, next, w1, dt);
        // The step on which the line's pull exceeds the free lift is flown:
        // its state, energy and (negative) lift margin are the flight's last.
        // With the vertical balance on, the pull moves the aerostat instead
        // and the floor ends the flight.
        var free_lift = P.t_free_lift;
        if (VERTICAL) {
            free_lift = ts.lift;
        } else if (end.pull_down > free_lift) {
            t.flags = t.flags | FLAG_PULLED_DOWN;
        }
        let e_w = half_dt * (winch_power(t0, ts.reel) + winch_power(end.tension, ts.reel));
        let we = kahan_add(t.winch_energy, t.winch_energy_c, e_w);
        t.winch_energy = we.x;
        t.winch_energy_c = we.y;
        let en_w = kahan_add(t.energy, t.energy_c, e_w);
        t.energy = en_w.x;
        t.energy_c = en_w.y;
        let wk_w = kahan_add(t.work, t.work_c, -half_dt * (t0 + end.tension) * ts.reel);
        t.work = wk_w.x;
        t.work_c = wk_w.y;
        t.l0 = t.l0 + ts.reel * dt;
        t.max_tension = max(t.max_tension, end.tension);
        t.max_anchor = max(t.max_anchor, end.anchor_tension);
        t.max_grounded = max(t.max_grounded, end.grounded);
        t.tension = end.tension;
        t.min_margin = min(t.min_margin, free_lift - end.pull_down);
        if (end.tension > 0.0) {
            let slot = tension_bin(end.tension) * P.n_traj + i;
            tension_hist[slot] = tension_hist[slot] + 1u;
        } else {
            t.slack_steps = t.slack_steps + 1u;
        }
        if (VERTICAL) {
            let elevation = fast_atan2(end.anchor_up, end.anchor_along);
            t.elevation = elevation;
            t.min_elev = min(t.min_elev, elevation);
            t.max_elev = max(t.max_elev, elevation);
            let slot = (TENSION_BINS + elevation_bin(elevation)) * P.n_traj + i;
            tension_hist[slot] = tension_hist[slot] + 1u;
        }
    }
    if (VERTICAL) {
        if (next.z < P.v_floor) {
            t.flags = t.flags | FLAG_PULLED_DOWN;
        }
        let e0 = s.z - P.v_target;
        let e1 = next.z - P.v_target;
        let ae = kahan_add(t.alt_e2, t.alt_e2_c, half_dt * (e0 * e0 + e1 * e1));
        t.alt_e2 = ae.x;
        t.alt_e2_c = ae.y;
        t.max_alt_e = max(t.max_alt_e, abs(e1));
        t.min_alt = min(t.min_alt, next.z);
        if (BUOYANCY) {
            let e_b = buoyancy_energy(t.lift, ts.lift);
            let be = kahan_add(t.buoyancy_energy, t.buoyancy_energy_c, e_b);
            t.buoyancy_energy = be.x;
            t.buoyancy_energy_c = be.y;
            let en_b = kahan_add(t.energy, t.energy_c, e_b);
            t.energy = en_b.x;
            t.energy_c = en_b.y;
            let wk_b = kahan_add(t.work, t.work_c, e_b);
            t.work = wk_b.x;
            t.work_c = wk_b.y;
            t.lift = ts.lift;
            t.min_lift = min(t.min_lift, ts.lift);
            t.max_lift = max(t.max_lift, ts.lift);
        }
        t.wz0 = wz1;
    }
    let en = kahan_add(t.energy, t.energy_c, half_dt * (t.p0 + r1.x));
    t.energy = en.x;
    t.energy_c = en.y;
    let wk = kahan_add(t.work, t.work_c, half_dt * (t.wr0 + r1.y));
    t.work = wk.x;
    t.work_c = wk.y;
    let ds = kahan_add(t.distance, t.distance_c, half_dt * (norm2(s.vel) + norm2(next.vel)));
    t.distance = ds.x;
    t.distance_c = ds.y;
    let e_prev = t.path_error;
    let near = path_nearest(t.mseg, t.progress, next.pos);
    let e = near.error;
    let sq = kahan_add(t.e2, t.e2_c, half_dt * (e_prev * e_prev + e * e));
    t.e2 = sq.x;
    t.e2_c = sq.y;
    let on_track = abs(e) <= P.corridor;
    if (on_track) {
        t.corridor_steps = t.corridor_steps + 1u;
    }
    t.max_e = max(t.max_e, abs(e));
    let progress = max(t.progress, near.arc);
    if (on_track) {
        t.covered = t.covered + (progress - t.progress);
    }
    t.progress = progress;
    let gained = t.progress >= t.stall_mark + ABANDON_GAIN_M;
    // What the stall runs into, counted until the mission is abandoned.
    if ((t.flags & FLAG_ABANDONED) == 0u) {
        if (gained) {
            t.window_steps = 0u;
            t.window_saturated = 0u;
            t.window_drum_end = 0u;
            t.window_lift_bound = 0u;
            t.window_sail_bound = 0u;
        } else {
            t.window_steps = t.window_steps + 1u;
            if ((t.flags & FLAG_SATURATED) != 0u) {
                t.window_saturated = t.window_saturated + 1u;
            }
            if (TETHER && t.l0 >= P.t_l_max - DRUM_END_M) {
                t.window_drum_end = t.window_drum_end + 1u;
            }
            if (BUOYANCY && (ts.lift >= P.v_lift_max || ts.lift <= P.v_lift_min)) {
                t.window_lift_bound = t.window_lift_bound + 1u;
            }
            if (P.mode == MODE_SAIL && abs(t.sail) >= P.sail_max) {
                t.window_sail_bound = t.window_sail_bound + 1u;
            }
        }
    }
    if (gained) {
        t.stall_mark = t.progress;
        t.stall_steps = 0u;
    } else {
        t.stall_steps = t.stall_steps + 1u;
        if (t.stall_steps >= P.abandon_steps) {
            t.flags = t.flags | FLAG_ABANDONED;
        }
    }
    let left_s = f32(P.steps_total - (k + 1u)) * dt;
    if (P.total_length - t.progress > P.speed * left_s) {
        t.flags = t.flags | FLAG_ABANDONED;
    }
    if (step.mask > 0.0) {
        t.fallback = t.fallback + 1u;
    }
    if ((t.flags & FLAG_SATURATED) != 0u) {
        t.saturated_steps = t.saturated_steps + 1u;
    }
    t.mseg = near.mseg;
    t.path_error = e;
    store_motion(&t, next, ws, w1);
    t.p0 = r1.x;
    t.wr0 = r1.y;
    t.flown = k + 1u;
    if (path_completed(near)) {
        t.flags = t.flags | FLAG_COMPLETED;
    }
    *st = t;
}

// Whether a trajectory has ended: an outcome, or the mission's time.
fn ended(t: TrajState) -> bool {
    return (t.flags & FLAG_ENDED) != 0u || t.flown >= P.steps_total;
}

const NO_TRAJECTORY: u32 = 0xffffffffu;

// Invocation s flies the chunk's trajectories one after another from the
// work queue, over the dispatch's steps [step_begin, step_end) of the
// queue's clock, one control period at a time: at a control instant of the
// clock (step % control_every == 0) an invocation whose trajectory has
// ended takes the next, then the controller runs, then the period's steps.
// Every busy invocation's trajectory is at a control instant on the same
// step (each trajectory's own step is congruent to the clock's), so the
// controller and a refill run once a period for all invocations together
// instead of sitting in the step under a condition (a CPU adapter such as
// llvmpipe runs the body of every branch, masked, whatever the condition);
// an invocation whose trajectory has ended waits under one control period
// for the next. A trajectory's state is stored under its own index, so
// which invocation flies it, and when, changes no result.
@compute @workgroup_size(64)
fn fly(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) groups: vec3<u32>) {
    let s = gid.x + gid.y * groups.x * 64u;
    if (s >= P.n_slots) {
        return;
    }
    var i = slot_traj[s];
    var p: TrajIn;
    var t: TrajState;
    if (i != NO_TRAJECTORY) {
        p = load_traj_in(i);
        t = load_traj_state(i);
    }
    var g = P.step_begin;
    var drained = false;
    while (g < P.step_end) {
        // A dispatch may begin inside a period; it then finishes that one
        // first.
        if (g % P.control_every == 0u) {
            if (i == NO_TRAJECTORY || ended(t)) {
                if (i != NO_TRAJECTORY) {
                    store_traj_state(i, t);
                    atomicAdd(&queue.done, 1u);
                }
                i = atomicAdd(&queue.next, 1u);
                if (i >= P.n_traj) {
                    i = NO_TRAJECTORY;
                    drained = true;
                    break;
                }
                p = load_traj_in(i);
                t = flight_init(p, P.traj_offset + i);
                if (TRACES) {
                    write_trace(i, t);
                }
            }
            control_phase(p, &t, t.flown);
        }
        let period_end = min(g - g % P.control_every + P.control_every, P.step_end);
        for (; g < period_end; g++) {
            if (i != NO_TRAJECTORY && !ended(t)) {
                motion_step(p, P.traj_offset + i, i, &t, t.flown);
                if (TRACES) {
                    if ((t.flags & FLAG_STOPPED) == 0u) {
                        write_trace(i, t);
                    }
                }
            }
        }
    }
    // llvmpipe ends every loop of an invocation once their iterations
    // together reach 65,535 (an infinite-loop guard), silently; the host
    // sizes dispatches below that, and this tells it if one was not.
    if (!drained && g < P.step_end) {
        atomicAdd(&queue.cut, 1u);
    }
    slot_traj[s] = i;
    if (i != NO_TRAJECTORY) {
        store_traj_state(i, t);
    }
}

// Philox check: invocation i writes the four outputs of counter
// (i, i % 4, 7 i, 0) under the run's key as 16-bit halves (low, high), each
// exact in an f32.
@compute @workgroup_size(64)
fn philox_check(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n_traj) {
        return;
    }
    let r = draw(i, i % 4u, 7u * i);
    for (var j = 0u; j < 4u; j++) {
        traces[8u * i + 2u * j] = f32(r[j] & 0xffffu);
        traces[8u * i + 2u * j + 1u] = f32(r[j] >> 16u);
    }
}

// Function probe: invocation i reads (x, y) from traces[8 i ..] and
// writes the twins of the model's own functions to traces[8 i + 2 ..]:
// sin x, cos x, ln |x|, atan2(y, x), wrap_pi(x), |(x, y)|, so a test can
// hold them to the CPU's bits.
@compute @workgroup_size(64)
fn math_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n_traj) {
        return;
    }
    let x = traces[8u * i];
    let y = traces[8u * i + 1u];
    let sc = sin_cos_f32(x);
    traces[8u * i + 2u] = sc.x;
    traces[8u * i + 3u] = sc.y;
    traces[8u * i + 4u] = ln_f32(abs(x));
    traces[8u * i + 5u] = fast_atan2(y, x);
    traces[8u * i + 6u] = wrap_pi(x);
    traces[8u * i + 7u] = norm2(vec2<f32>(x, y));
}

// Line probe: invocation i reads (span, rise, l0, chord, cos, tension) from
// traces[16 i ..] and writes the catenary of the line of P's weight,
// stiffness and ground friction (H, V, the anchor's tension, the grounded
// length, the radial stiffness) and unstretched_for(chord, cos, tension)
// to traces[16 i + 8 ..], so a test can hold them to the CPU's bits.
@compute @workgroup_size(64)
fn line_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n_traj) {
        return;
    }
    let b = 16u * i;
    let c = catenary(traces[b], traces[b + 1u], traces[b + 2u], P.t_weight, P.t_ea, P.t_friction_w);
    traces[b + 8u] = c.h;
    traces[b + 9u] = c.v;
    traces[b + 10u] = c.anchor_tension;
    traces[b + 11u] = c.grounded;
    traces[b + 12u] = c.radial_stiffness;
    traces[b + 13u] = unstretched_for(traces[b + 3u], traces[b + 4u], traces[b + 5u]);
}

// Table probe: invocation i reads (beta, gamma, speed) from traces[8 i ..]
// and writes the lookup to traces[8 i + 4 ..], so a test can compare the
// device's interpolation with the CPU's.
@compute @workgroup_size(64)
fn table_probe(@builtin(global_invocation_id) gid: vec3<u32>) {
    let i = gid.x;
    if (i >= P.n_traj) {
        return;
    }
    let r = table_lookup(traces[8u * i], traces[8u * i + 1u], traces[8u * i + 2u]);
    traces[8u * i + 4u] = r.x;
    traces[8u * i + 5u] = r.y;
    traces[8u * i + 6u] = r.z;
    traces[8u * i + 7u] = r.w;
}
