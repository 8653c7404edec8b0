//! N trajectories from start to finish in lane form: the twin of
//! `flight.rs`'s step loop.
//!
//! The flights stay in structure-of-arrays form from their first step to
//! their last: a lane is written from a scalar `flight::Flight` when its
//! trajectory starts (`Flight::set_lane`) and read back when it ends or a
//! trace row is due (`Flight::lane`). Every stage of the step is the lane
//! twin of the scalar stage of the same name; what a lane writes is masked
//! by whether it is flying (`active`), so a lane without a trajectory keeps
//! its last state and computes, unused, on it. The searches along the path
//! and a measured record's mean wind run lane by lane.

// Lane code walks several per-lane arrays with one index.
#![allow(clippy::needless_range_loop)]

use super::control::{control_allocate, control_begin, engine_power, ControlParams};
use super::dynamics::{rk4_step, tether_force, Body, Controls, State, TetherStep};
use super::path::{path_completed, path_nearest, path_track};
use super::tether::{winch_command, winch_power, winch_reel};
use super::wind::{wind_step, wind_vector, WindParams, WindState};
use super::{wrap_pi, Kahan, L, M, V2};
use crate::model::control::ABANDON_GAIN_M;
use crate::model::engines::EngineParams;
use crate::model::flight::{self as scalar, Context, Outcome, TrajectoryConsts};
use crate::model::real::Real;
use crate::model::tether::{anchor_at, tension_bin, TENSION_BINS};
use crate::model::wind::generator::{self, mean_wind};

/// The per-trajectory constants of N lanes (twin of
/// `flight::TrajectoryConsts`), rebuilt when a lane takes a new trajectory.
#[derive(Clone, Debug)]
pub struct Consts<R, const N: usize> {
    pub id: [u32; N],
    pub wind: WindParams<R, N>,
    /// Each lane's scalar wind constants (a measured record's mean wind is
    /// looked up lane by lane) and its parametric mean wind.
    pub scalar_wind: [generator::WindParams<R>; N],
    pub mean_speed: L<R, N>,
    pub from_rad: L<R, N>,
    pub body: Body<R, N>,
    pub control: ControlParams<R, N>,
}

impl<R: Real, const N: usize> Consts<R, N> {
    /// The lanes of trajectories `id[i]` with constants `tc[i]`.
    pub fn new(id: [u32; N], tc: &[TrajectoryConsts<R>; N]) -> Self {
        Self {
            id,
            wind: WindParams::from_fn(|i| tc[i].wind),
            scalar_wind: std::array::from_fn(|i| tc[i].wind),
            mean_speed: L::from_fn(|i| tc[i].wind.mean_speed),
            from_rad: L::from_fn(|i| tc[i].wind.from_rad),
            body: Body::from_fn(|i| tc[i].body),
            control: ControlParams::from_fn(|i| tc[i].control),
        }
    }
}

/// Twin of `flight::Flight` for N trajectories, with the step each lane
/// flies next.
#[derive(Clone, Debug)]
pub struct Flight<R, const N: usize> {
    pub k: [u32; N],
    pub s: State<R, N>,
    pub ws: WindState<R, N>,
    pub record_j: [u32; N],
    pub w0: V2<R, N>,
    pub c: Controls<R, N>,
    pub seg: [usize; N],
    pub saturated: M<N>,
    pub saturated_steps: [u32; N],
    pub stall_mark: L<R, N>,
    pub stall_steps: [u32; N],
    pub abandoned: M<N>,
    pub mseg: [usize; N],
    pub path_error: L<R, N>,
    pub p0: L<R, N>,
    pub wr0: L<R, N>,
    pub energy: Kahan<R, N>,
    pub work: Kahan<R, N>,
    pub e2: Kahan<R, N>,
    pub distance: Kahan<R, N>,
    pub in_corridor: [u32; N],
    pub max_e: L<R, N>,
    pub progress: L<R, N>,
    pub fallback: [u32; N],
    pub flown: [u32; N],
    pub ended: [Option<Outcome>; N],
    pub l0: L<R, N>,
    pub reel: L<R, N>,
    pub reel_cmd: L<R, N>,
    pub max_tension: L<R, N>,
    pub tension: L<R, N>,
    pub min_margin: L<R, N>,
    pub slack_steps: [u32; N],
    pub winch_energy: Kahan<R, N>,
    pub tension_hist: [[u32; TENSION_BINS]; N],
}

impl<R: Real, const N: usize> Flight<R, N> {
    /// Every lane the flight `f` at step `k`.
    pub fn splat(f: &scalar::Flight<R>, k: u32) -> Self {
        let l = L::splat;
        let kahan = |x: &crate::model::real::Kahan<R>| Kahan {
            sum: l(x.sum),
            comp: l(x.comp),
        };
        Self {
            k: [k; N],
            s: State::from_fn(|_| f.s),
            ws: WindState::from_fn(|_| f.ws),
            record_j: [f.record_j; N],
            w0: V2::splat(f.w0),
            c: Controls::from_fn(|_| f.c),
            seg: [f.seg; N],
            saturated: M::splat(f.saturated),
            saturated_steps: [f.saturated_steps; N],
            stall_mark: l(f.stall_mark),
            stall_steps: [f.stall_steps; N],
            abandoned: M::splat(f.abandoned),
            mseg: [f.mseg; N],
            path_error: l(f.path_error),
            p0: l(f.p0),
            wr0: l(f.wr0),
            energy: kahan(&f.energy),
            work: kahan(&f.work),
            e2: kahan(&f.e2),
            distance: kahan(&f.distance),
            in_corridor: [f.in_corridor; N],
            max_e: l(f.max_e),
            progress: l(f.progress),
            fallback: [f.fallback; N],
            flown: [f.flown; N],
            ended: [f.ended; N],
            l0: l(f.l0),
            reel: l(f.reel),
            reel_cmd: l(f.reel_cmd),
            max_tension: l(f.max_tension),
            tension: l(f.tension),
            min_margin: l(f.min_margin),
            slack_steps: [f.slack_steps; N],
            winch_energy: kahan(&f.winch_energy),
            tension_hist: [f.tension_hist; N],
        }
    }

    /// Lane `i` becomes the flight `f` at step `k`.
    pub fn set_lane(&mut self, i: usize, f: &scalar::Flight<R>, k: u32) {
        self.k[i] = k;
        self.s.set_lane(i, &f.s);
        self.ws.set_lane(i, &f.ws);
        self.record_j[i] = f.record_j;
        (self.w0.x.0[i], self.w0.y.0[i]) = (f.w0.x, f.w0.y);
        (self.c.sail.0[i], self.c.f1.0[i], self.c.f2.0[i]) = (f.c.sail, f.c.f1, f.c.f2);
        self.seg[i] = f.seg;
        self.saturated.0[i] = f.saturated;
        self.saturated_steps[i] = f.saturated_steps;
        self.stall_mark.0[i] = f.stall_mark;
        self.stall_steps[i] = f.stall_steps;
        self.abandoned.0[i] = f.abandoned;
        self.mseg[i] = f.mseg;
        self.path_error.0[i] = f.path_error;
        self.p0.0[i] = f.p0;
        self.wr0.0[i] = f.wr0;
        self.energy.set_lane(i, &f.energy);
        self.work.set_lane(i, &f.work);
        self.e2.set_lane(i, &f.e2);
        self.distance.set_lane(i, &f.distance);
        self.in_corridor[i] = f.in_corridor;
        self.max_e.0[i] = f.max_e;
        self.progress.0[i] = f.progress;
        self.fallback[i] = f.fallback;
        self.flown[i] = f.flown;
        self.ended[i] = f.ended;
        self.l0.0[i] = f.l0;
        self.reel.0[i] = f.reel;
        self.reel_cmd.0[i] = f.reel_cmd;
        self.max_tension.0[i] = f.max_tension;
        self.tension.0[i] = f.tension;
        self.min_margin.0[i] = f.min_margin;
        self.slack_steps[i] = f.slack_steps;
        self.winch_energy.set_lane(i, &f.winch_energy);
        self.tension_hist[i] = f.tension_hist;
    }

    /// Lane `i` as a scalar flight.
    pub fn lane(&self, i: usize) -> scalar::Flight<R> {
        scalar::Flight {
            s: self.s.lane(i),
            ws: self.ws.lane(i),
            record_j: self.record_j[i],
            w0: self.w0.lane(i),
            c: crate::model::dynamics::Controls {
                sail: self.c.sail.0[i],
                f1: self.c.f1.0[i],
                f2: self.c.f2.0[i],
            },
            seg: self.seg[i],
            saturated: self.saturated.0[i],
            saturated_steps: self.saturated_steps[i],
            stall_mark: self.stall_mark.0[i],
            stall_steps: self.stall_steps[i],
            abandoned: self.abandoned.0[i],
            mseg: self.mseg[i],
            path_error: self.path_error.0[i],
            p0: self.p0.0[i],
            wr0: self.wr0.0[i],
            energy: self.energy.lane(i),
            work: self.work.lane(i),
            e2: self.e2.lane(i),
            distance: self.distance.lane(i),
            in_corridor: self.in_corridor[i],
            max_e: self.max_e.0[i],
            progress: self.progress.0[i],
            fallback: self.fallback[i],
            flown: self.flown[i],
            ended: self.ended[i],
            l0: self.l0.0[i],
            reel: self.reel.0[i],
            reel_cmd: self.reel_cmd.0[i],
            max_tension: self.max_tension.0[i],
            tension: self.tension.0[i],
            min_margin: self.min_margin.0[i],
            slack_steps: self.slack_steps[i],
            winch_energy: self.winch_energy.lane(i),
            tension_hist: self.tension_hist[i],
        }
    }
}

/// Twin of `flight::rates`.
#[inline(always)]
fn rates<R: Real, const N: usize>(
    ep: &EngineParams<R>,
    s: &State<R, N>,
    c: &Controls<R, N>,
    w: V2<R, N>,
) -> (L<R, N>, L<R, N>) {
    let axis = V2::from_angle(s.heading);
    let axial = (s.vel - w).dot(axis);
    let power = engine_power(ep, c.f1, axial) + engine_power(ep, c.f2, axial);
    let work = axis.scale(c.f1 + c.f2).dot(s.vel);
    (power, work)
}

/// Twin of `flight::finite`.
#[inline(always)]
fn finite<R: Real, const N: usize>(s: &State<R, N>) -> M<N> {
    (s.pos.x + s.pos.y + s.heading + s.vel.x + s.vel.y + s.yaw_rate).is_finite()
}

/// Twin of `flight::StepInput`.
#[derive(Clone, Copy, Debug)]
pub struct StepInput<R, const N: usize> {
    pub ts: TetherStep<R, N>,
    pub w1: V2<R, N>,
}

/// Twin of `flight::flight_step`: step `f.k[i]` of every lane where
/// `active` holds.
#[inline(always)]
pub fn flight_step<R: Real, const N: usize>(
    ctx: &Context<R>,
    tc: &Consts<R, N>,
    f: &mut Flight<R, N>,
    active: M<N>,
) {
    let input = step_begin(ctx, tc, f, active);
    let (next, mask) = rk4_step(
        &ctx.table,
        &tc.body,
        &f.s,
        &f.c,
        f.w0,
        input.w1,
        L::splat(ctx.dt),
        &ctx.tether,
        &input.ts,
    );
    step_end(ctx, f, &input, next, mask, active);
}

/// Twin of `flight::step_begin`.
#[inline(always)]
pub fn step_begin<R: Real, const N: usize>(
    ctx: &Context<R>,
    tc: &Consts<R, N>,
    f: &mut Flight<R, N>,
    active: M<N>,
) -> StepInput<R, N> {
    let ts = tether_step(ctx, f);
    let every = ctx.control_every;
    let at_control = active & M(f.k.map(|k| k.is_multiple_of(every)));
    if at_control.any() {
        let a = step_guide(ctx, tc, f, &ts, at_control);
        let (c, saturated) = control_allocate(&ctx.engines, &ctx.table, &tc.body, &a);
        step_steer(ctx, f, c, saturated, at_control);
    }
    step_wind(ctx, tc, f, ts, active)
}

/// Twin of `flight::tether_step` (each lane at its own step).
#[inline(always)]
pub fn tether_step<R: Real, const N: usize>(
    ctx: &Context<R>,
    f: &Flight<R, N>,
) -> TetherStep<R, N> {
    let tp = &ctx.tether;
    let mut ts = TetherStep {
        l0: f.l0,
        reel: f.reel,
        ..TetherStep::default()
    };
    if tp.on {
        let dt = ctx.dt;
        for i in 0..N {
            let t_k = R::c(f.k[i] as f64) * dt;
            let a0 = anchor_at(tp, t_k);
            let v = (anchor_at(tp, t_k + dt) - a0).scale(R::one() / dt);
            (ts.anchor.x.0[i], ts.anchor.y.0[i]) = (a0.x, a0.y);
            (ts.anchor_vel.x.0[i], ts.anchor_vel.y.0[i]) = (v.x, v.y);
        }
    }
    ts
}

/// Twin of `flight::step_guide`, in the lanes `m` at a control instant.
#[inline(always)]
pub fn step_guide<R: Real, const N: usize>(
    ctx: &Context<R>,
    tc: &Consts<R, N>,
    f: &mut Flight<R, N>,
    ts: &TetherStep<R, N>,
    m: M<N>,
) -> super::control::Allocation<R, N> {
    let tp = &ctx.tether;
    let track = path_track(&ctx.path, &mut f.seg, f.s.pos, f.w0.norm(), m);
    let line = tether_force(tp, ts, &f.s, f.w0, L::zero());
    let a = control_begin(
        &tc.control,
        &ctx.engines,
        &ctx.table,
        &tc.body,
        &f.s,
        f.w0,
        &track,
        &f.c,
        f.abandoned,
        &line,
    );
    if tp.on {
        let cmd = winch_command(tp, ts, &f.s, &track, &line, f.abandoned);
        f.reel_cmd = L::select(m, cmd, f.reel_cmd);
    }
    a
}

/// Twin of `flight::step_steer`, in the lanes `m`.
#[inline(always)]
pub fn step_steer<R: Real, const N: usize>(
    ctx: &Context<R>,
    f: &mut Flight<R, N>,
    c: Controls<R, N>,
    saturated: M<N>,
    m: M<N>,
) {
    f.c = Controls {
        sail: L::select(m, c.sail, f.c.sail),
        f1: L::select(m, c.f1, f.c.f1),
        f2: L::select(m, c.f2, f.c.f2),
    };
    f.saturated = M::select(m, saturated, f.saturated);
    let (p0, wr0) = rates(&ctx.engines, &f.s, &f.c, f.w0);
    f.p0 = L::select(m, p0, f.p0);
    f.wr0 = L::select(m, wr0, f.wr0);
}

/// Twin of `flight::step_wind`, in the lanes `m`.
#[inline(always)]
pub fn step_wind<R: Real, const N: usize>(
    ctx: &Context<R>,
    tc: &Consts<R, N>,
    f: &mut Flight<R, N>,
    ts: TetherStep<R, N>,
    m: M<N>,
) -> StepInput<R, N> {
    let ts = step_reel(ctx, f, ts, m);
    let next = wind_step(&tc.wind, &f.ws, ctx.plan.key(), tc.id, f.k.map(|k| k + 1));
    let ws = &mut f.ws;
    ws.drift_speed = L::select(m, next.drift_speed, ws.drift_speed);
    ws.drift_dir = L::select(m, next.drift_dir, ws.drift_dir);
    ws.turb_u = L::select(m, next.turb_u, ws.turb_u);
    ws.x1 = L::select(m, next.x1, ws.x1);
    ws.x2 = L::select(m, next.x2, ws.x2);
    ws.gust_t = L::select(m, next.gust_t, ws.gust_t);
    ws.gust_amp = L::select(m, next.gust_amp, ws.gust_amp);
    let mean = step_mean_wind(ctx, tc, f, m);
    let w1 = wind_vector(&tc.wind, &next, mean);
    StepInput { ts, w1 }
}

/// Twin of `flight::step_reel`, in the lanes `m`.
#[inline(always)]
pub fn step_reel<R: Real, const N: usize>(
    ctx: &Context<R>,
    f: &mut Flight<R, N>,
    ts: TetherStep<R, N>,
    m: M<N>,
) -> TetherStep<R, N> {
    let tp = &ctx.tether;
    let mut ts = ts;
    if tp.on {
        let reel = winch_reel(tp, f.reel, f.reel_cmd, f.l0, L::splat(ctx.dt));
        f.reel = L::select(m, reel, f.reel);
        ts.reel = f.reel;
    }
    ts
}

/// Twin of `flight::step_mean_wind`: a parametric climate's mean wind is
/// each lane's own; a measured record's is looked up lane by lane in the
/// lanes `m`.
#[inline(always)]
pub fn step_mean_wind<R: Real, const N: usize>(
    ctx: &Context<R>,
    tc: &Consts<R, N>,
    f: &mut Flight<R, N>,
    m: M<N>,
) -> (L<R, N>, L<R, N>) {
    if ctx.record.is_empty() {
        return (tc.mean_speed, tc.from_rad);
    }
    let (mut speed, mut from) = (tc.mean_speed, tc.from_rad);
    for i in 0..N {
        if m.0[i] {
            let p = &tc.scalar_wind[i];
            (speed.0[i], from.0[i]) = mean_wind(p, &ctx.record, &mut f.record_j[i], f.k[i] + 1);
        }
    }
    (speed, from)
}

/// Adds 1 to the counters of the lanes where `m` holds.
#[inline(always)]
fn count<const N: usize>(c: &mut [u32; N], m: M<N>) {
    for i in 0..N {
        c[i] += m.0[i] as u32;
    }
}

/// Twin of `flight::step_end`, in the lanes `active`; each lane's step
/// count moves on.
#[inline(always)]
pub fn step_end<R: Real, const N: usize>(
    ctx: &Context<R>,
    f: &mut Flight<R, N>,
    input: &StepInput<R, N>,
    next: State<R, N>,
    mask: L<R, N>,
    active: M<N>,
) {
    let zero = L::zero();
    let dt = L::splat(ctx.dt);
    let half_dt = L::c(0.5) * dt;
    let tp = &ctx.tether;
    let (ts, w1) = (input.ts, input.w1);
    let mut next = next;
    next.heading = wrap_pi(next.heading);
    let finite = finite(&next);
    let b = &ctx.bounds;
    let inside = next.pos.x.ge(L::splat(b[0]))
        & next.pos.y.ge(L::splat(b[1]))
        & next.pos.x.le(L::splat(b[2]))
        & next.pos.y.le(L::splat(b[3]));
    let mut go = active & finite & inside;
    let (p1, wr1) = rates(&ctx.engines, &next, &f.c, w1);
    let mut end_state = [None; N];
    for i in 0..N {
        if active.0[i] && !finite.0[i] {
            end_state[i] = Some(Outcome::Numerical);
        } else if active.0[i] && !inside.0[i] {
            end_state[i] = Some(Outcome::BlownOff);
        }
    }
    if tp.on {
        let t0 = tether_force(tp, &ts, &f.s, f.w0, zero).tension;
        let end = tether_force(tp, &ts, &next, w1, dt);
        let pulled = end.pull_down.gt(L::splat(tp.free_lift));
        for i in 0..N {
            if go.0[i] && pulled.0[i] {
                end_state[i] = Some(Outcome::PulledDown);
            }
        }
        go = go & !pulled;
        let e_w = half_dt * (winch_power(tp, t0, ts.reel) + winch_power(tp, end.tension, ts.reel));
        f.winch_energy.add(e_w, go);
        f.energy.add(e_w, go);
        f.work.add(-half_dt * (t0 + end.tension) * ts.reel, go);
        f.l0 = L::select(go, f.l0 + ts.reel * dt, f.l0);
        f.max_tension = L::select(go, f.max_tension.max(end.tension), f.max_tension);
        f.tension = L::select(go, end.tension, f.tension);
        f.min_margin = L::select(
            go,
            f.min_margin.min(L::splat(tp.free_lift) - end.pull_down),
            f.min_margin,
        );
        for i in 0..N {
            if go.0[i] {
                let t = end.tension.0[i];
                if t > R::zero() {
                    f.tension_hist[i][tension_bin(t)] += 1;
                } else {
                    f.slack_steps[i] += 1;
                }
            }
        }
    }
    f.energy.add(half_dt * (f.p0 + p1), go);
    f.work.add(half_dt * (f.wr0 + wr1), go);
    f.distance
        .add(half_dt * (f.s.vel.norm() + next.vel.norm()), go);
    let e_prev = f.path_error;
    let near = path_nearest(&ctx.path, &mut f.mseg, f.progress, next.pos, go);
    let e = near.error;
    f.e2.add(half_dt * (e_prev * e_prev + e * e), go);
    count(
        &mut f.in_corridor,
        go & e.abs().le(L::splat(ctx.path.corridor)),
    );
    f.max_e = L::select(go, f.max_e.max(e.abs()), f.max_e);
    let progress = f.progress.max(near.arc);
    f.progress = L::select(go, progress, f.progress);
    let gained = progress.ge(f.stall_mark + L::c(ABANDON_GAIN_M));
    f.stall_mark = L::select(go & gained, progress, f.stall_mark);
    let left_s = L::from_fn(|i| R::c(ctx.steps.saturating_sub(f.k[i] + 1) as f64)) * dt;
    let late =
        (L::splat(ctx.path.total_length) - progress).gt(L::splat(ctx.path.cruise_speed) * left_s);
    for i in 0..N {
        if !go.0[i] {
            continue;
        }
        if gained.0[i] {
            f.stall_steps[i] = 0;
        } else {
            f.stall_steps[i] += 1;
            if f.stall_steps[i] >= ctx.abandon_steps {
                f.abandoned.0[i] = true;
            }
        }
        if late.0[i] {
            f.abandoned.0[i] = true;
        }
    }
    count(&mut f.fallback, go & mask.gt(zero));
    count(&mut f.saturated_steps, go & f.saturated);
    f.path_error = L::select(go, e, f.path_error);
    f.s = State {
        pos: V2::select(go, next.pos, f.s.pos),
        heading: L::select(go, next.heading, f.s.heading),
        vel: V2::select(go, next.vel, f.s.vel),
        yaw_rate: L::select(go, next.yaw_rate, f.s.yaw_rate),
    };
    f.w0 = V2::select(go, w1, f.w0);
    f.p0 = L::select(go, p1, f.p0);
    f.wr0 = L::select(go, wr1, f.wr0);
    let completed = path_completed(&ctx.path, &near);
    for i in 0..N {
        if go.0[i] {
            f.flown[i] = f.k[i] + 1;
            if completed.0[i] {
                end_state[i] = Some(Outcome::Completed);
            }
        }
        if end_state[i].is_some() {
            f.ended[i] = end_state[i];
        }
        if active.0[i] {
            f.k[i] += 1;
        }
    }
}
