//! One trajectory from start to finish: the step loop.
//!
//! Wind at step boundaries, control at control instants, RK4 in between,
//! metrics accumulated with compensated sums. No allocation inside the loop
//! (a trace, when asked for, is a pre-sized vector). This is the Rust twin
//! of the WGSL kernel `fly` that every GPU invocation runs.

mod end;
pub use end::{flight_result, flight_trace_row, step_end};

use crate::model::aero::Lookup;
use crate::model::control::{control_allocate, control_begin, Allocation, ControlParams};
use crate::model::dynamics::{rk4_step, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::num::{lanes, Mask, Num};
use crate::model::path::{path_nearest, path_track, PathGeom};
use crate::model::real::{fast_atan2, Kahan, Real, V2};
pub use crate::model::result::{
    summarize, Accumulated, FlightResult, Outcome, RecordStartInfo, TetherAccumulated,
    TetherResult, TraceRow, VerticalAccumulated,
};
use crate::model::tether::{
    anchor_at, starting_length, tether_force, winch_command, winch_reel, TetherParams, TetherStep,
    TENSION_BINS, WINCH_EXCESS_THRUST_SHARE,
};
use crate::model::turn_plan::plan_turns;
use crate::model::vertical::{buoyancy_command, buoyancy_lift, VerticalParams, ELEVATION_BINS};
use crate::model::wind::generator::WindState;
use crate::model::wind::generator::{
    mean_wind, record_points, turb_w, wind_init, wind_step, wind_vector, RecordPoint, WindParams,
};
use crate::model::wind::TrajectoryWind;
use crate::model::Plan;

/// Everything the step loop reads, in the working precision.
pub struct Context<'a, R> {
    pub plan: &'a Plan,
    pub table: Lookup<R>,
    pub path: PathGeom<R>,
    pub engines: EngineParams<R>,
    pub dt: R,
    pub steps: u32,
    pub control_every: u32,
    /// Steps without progress after which a mission is abandoned (`u32::MAX`:
    /// never).
    pub abandon_steps: u32,
    /// [min x, min y, max x, max y] beyond which a trajectory is blown off, m
    /// (local frame).
    pub bounds: [R; 4],
    /// The path's first point in the global frame, m: the step loop works in
    /// a frame with its origin there, so that f32 keeps its resolution
    /// wherever the survey is (1e6 m from the global origin an f32 position
    /// would resolve only 6 cm).
    pub origin: [f64; 2],
    /// The measured record's points (empty for a parametric climate).
    pub record: Vec<RecordPoint<R>>,
    /// The tether (`on` false for a free aerostat).
    pub tether: TetherParams<R>,
    /// The vertical balance (`on` false: the altitude pinned).
    pub vertical: VerticalParams<R>,
}

impl<'a, R: Real> Context<'a, R> {
    pub fn new(plan: &'a Plan) -> Self {
        let origin = plan.path.waypoints[0];
        let local = crate::model::path::Path {
            waypoints: plan
                .path
                .waypoints
                .iter()
                .map(|p| [p[0] - origin[0], p[1] - origin[1]])
                .collect(),
            corridor_half_width_m: plan.path.corridor_half_width_m,
        };
        let turns: Vec<_> = plan_turns(plan, &local).iter().map(|t| t.turn).collect();
        let b = local.bounds();
        let extent = (b[2] - b[0]).max(b[3] - b[1]);
        let margin = 1000.0f64.max(extent);
        Self {
            plan,
            table: plan.table.convert::<R>().lookup_at_density(plan.rho_kg_m3),
            path: PathGeom::new(&local, plan.gains.speed_mps, plan.gains.turn_accel_mps2)
                .with_turns(&turns, plan.gains.max_yaw_accel_rad_s2),
            origin,
            engines: EngineParams::new(
                &plan.design.engines,
                plan.rho_kg_m3,
                plan.mission.control_period_s,
            ),
            dt: R::c(plan.mission.step_s),
            steps: plan.steps(),
            control_every: plan.control_every(),
            abandon_steps: plan
                .gains
                .abandon_after_s
                .map_or(u32::MAX, |s| (s / plan.mission.step_s).round() as u32),
            bounds: [
                R::c(b[0] - margin),
                R::c(b[1] - margin),
                R::c(b[2] + margin),
                R::c(b[3] + margin),
            ],
            record: plan
                .climate
                .measured
                .as_ref()
                .map_or_else(Vec::new, |m| record_points(m)),
            tether: TetherParams::new(plan, origin),
            vertical: VerticalParams::new(plan),
        }
    }
}

/// Whether each state is finite.
#[inline(always)]
fn finite<T: Num>(s: &State<T>) -> T::Mask {
    (s.pos.x + s.pos.y + s.heading + s.vel.x + s.vel.y + s.yaw_rate).is_finite()
        & (s.z + s.vz).is_finite()
}

/// The engines' electrical power and their thrust's work rate, W.
#[inline(always)]
fn rates<T: Num>(ep: &EngineParams<T::R>, s: &State<T>, c: &Controls<T>, w: V2<T>) -> (T, T) {
    let axis = V2::from_angle(s.heading);
    let axial = (s.vel - w).dot(axis);
    let power = engine_power(ep, c.f1, axial) + engine_power(ep, c.f2, axial);
    let work = axis.scale(c.f1 + c.f2).dot(s.vel);
    (power, work)
}

/// The per-trajectory draws of trajectory `id`.
pub fn trajectory_wind(plan: &Plan, id: u32) -> TrajectoryWind {
    plan.climate.trajectory(
        plan.key(),
        id,
        plan.mission.step_s,
        plan.design.altitude_m,
        &plan.uncertainty,
    )
}

lanes! {
/// Everything that changes along one trajectory (or N side by side): the
/// state the GPU keeps per invocation between dispatches (`TrajState` in
/// `shaders/flight.wgsl`).
#[derive(Clone, Copy, Debug)]
pub struct Flight<T: Num> {
    /// The step flown next.
    pub k: T::Each<u32>,
    pub s: State<T>,
    pub ws: WindState<T>,
    /// Measured climate: the record point at or before the current time.
    pub record_j: T::Each<u32>,
    /// Wind at the current step boundary.
    pub w0: V2<T>,
    pub c: Controls<T>,
    /// Guidance segment.
    pub seg: T::Each<usize>,
    /// Whether the controls in force were limited by the engines' thrust or
    /// slew limits, and the steps flown under such controls.
    pub saturated: T::Mask,
    pub saturated_steps: T::Each<u32>,
    /// The stall's window until the mission is abandoned (`StallWindow`):
    /// its steps, and those saturated, at the drum's end, at a lift bound.
    pub window: T::Each<[u32; 5]>,
    /// Progress when it last grew by `ABANDON_GAIN_M`, m, the steps flown
    /// since, and whether the mission has been abandoned.
    pub stall_mark: T,
    pub stall_steps: T::Each<u32>,
    pub abandoned: T::Mask,
    /// First segment of the tracking-error window, and the error, m.
    pub mseg: T::Each<usize>,
    pub path_error: T,
    /// Electrical power and thrust work rate at the start of the step, W.
    pub p0: T,
    pub wr0: T,
    pub energy: Kahan<T>,
    pub work: Kahan<T>,
    pub e2: Kahan<T>,
    /// Ground distance, m.
    pub distance: Kahan<T>,
    /// Steps that ended inside the corridor.
    pub in_corridor: T::Each<u32>,
    pub max_e: T,
    /// Furthest arc length of the nearest path point, m (monotone).
    pub progress: T,
    /// Arc length gained on steps that ended inside the corridor, m.
    pub covered: T,
    pub fallback: T::Each<u32>,
    pub flown: T::Each<u32>,
    /// How the trajectory ended, once it has.
    pub ended: T::Each<Option<Outcome>>,
    /// Tether: unstretched length, m, reel speed and its command, m/s.
    pub l0: T,
    pub reel: T,
    pub reel_cmd: T,
    /// Largest tension, N, smallest free-lift margin, N, steps slack, the
    /// winch's electrical energy, J, and the tension histogram (steps per
    /// bin, `tether::TENSION_BINS`).
    pub max_tension: T,
    /// Largest tension at the anchor, N, and longest length of line on the
    /// ground, m.
    pub max_anchor: T,
    pub max_grounded: T,
    /// Tension at the current step boundary, N.
    pub tension: T,
    pub min_margin: T,
    pub slack_steps: T::Each<u32>,
    pub winch_energy: Kahan<T>,
    pub tension_hist: T::Each<[u32; TENSION_BINS]>,
    /// Vertical balance: the free lift in force, N, and its command, the
    /// vertical wind at the step boundary, m/s, the line's elevation at
    /// the anchor there, rad; the integral of the squared altitude error,
    /// m^2 s, its largest size, m, the lowest altitude, m, the line's
    /// lowest and highest elevation, rad, and its histogram, the free
    /// lift's extremes, N, and the buoyancy control's energy, J.
    pub lift: T,
    pub lift_cmd: T,
    /// The buoyancy control's filtered command before its range, N, and
    /// whether its hold is awake (`vertical::buoyancy_command`).
    pub lift_ff: T,
    pub hold_awake: T::Mask,
    pub wz0: T,
    pub elevation: T,
    pub alt_e2: Kahan<T>,
    pub max_alt_e: T,
    pub min_alt: T,
    pub min_elev: T,
    pub max_elev: T,
    pub elev_hist: T::Each<[u32; ELEVATION_BINS]>,
    pub min_lift: T,
    pub max_lift: T,
    pub buoyancy_energy: Kahan<T>,
}
}

impl<R: Real> Flight<R> {
    pub fn done(&self) -> bool {
        self.ended.is_some()
    }
}

lanes! {
/// The per-trajectory constants the step reads (of N lanes, rebuilt when a
/// lane takes a new trajectory).
#[derive(Clone, Copy, Debug)]
pub struct Consts<T: Num> {
    pub id: T::Each<u32>,
    pub wind: WindParams<T>,
    pub body: Body<T>,
    pub control: ControlParams<T>,
}
}

/// Per-trajectory constants of the step loop.
#[derive(Clone, Copy, Debug)]
pub struct TrajectoryConsts<R: Real> {
    pub wind: WindParams<R>,
    pub body: Body<R>,
    pub control: ControlParams<R>,
    /// The f64 draws, for the reported mean wind and scale factors.
    pub draws: TrajectoryWind,
}

impl<R: Real> TrajectoryConsts<R> {
    pub fn new(plan: &Plan, id: u32) -> Self {
        let tw = trajectory_wind(plan, id);
        let body = Body::<R>::new(
            &plan.mass,
            plan.design.engines.arm_m,
            tw.mass_scale,
            tw.drag_scale,
            plan.fin_yaw_damping(),
        );
        let sails = &plan.design.sails;
        let control = ControlParams::new(
            &plan.gains,
            &body,
            sails.max_angle_rad,
            sails.max_rate_rad_s,
            plan.design.engines.max_thrust_n,
            plan.mission.control_period_s,
        );
        Self {
            wind: WindParams::new(&tw, plan.mission.step_s),
            body,
            control,
            draws: tw,
        }
    }

    /// What the step reads of trajectory `id`.
    pub fn consts(&self, id: u32) -> Consts<R> {
        Consts {
            id,
            wind: self.wind,
            body: self.body,
            control: self.control,
        }
    }
}

/// The state of trajectory `id` at t = 0: at rest on the first waypoint,
/// nose into the initial wind.
pub fn flight_init<R: Real>(ctx: &Context<R>, tc: &TrajectoryConsts<R>, id: u32) -> Flight<R> {
    let vp = &ctx.vertical;
    let ws = wind_init(&tc.wind, ctx.plan.key(), id, vp.on);
    let mut record_j = tc.wind.record_start;
    let w0 = wind_vector(
        &tc.wind,
        &ws,
        mean_wind(&tc.wind, 0, &ctx.record, &mut record_j, 0),
    );
    let start = ctx.path.segments[0].start;
    let heading = if w0.norm() > R::c(0.1) {
        (-w0).angle()
    } else {
        ctx.path.segments[0].tangent.angle()
    };
    let s = State {
        pos: start,
        heading,
        vel: V2::zero(),
        yaw_rate: R::zero(),
        z: vp.target,
        vz: R::zero(),
    };
    let wz0 = if vp.on {
        turb_w(&tc.wind, &ws)
    } else {
        R::zero()
    };
    let mut mseg = 0usize;
    let near = path_nearest(&ctx.path, &mut mseg, R::zero(), s.pos, true);
    // The winch starts with the length given, or the line just taut.
    let tp = &ctx.tether;
    let l0 = if tp.on && tp.l_start > R::zero() {
        tp.l_start
    } else if tp.on {
        let at_rest = TetherStep {
            anchor: anchor_at(tp, R::zero()),
            l0: R::one(),
            lift: vp.lift,
            ..TetherStep::default()
        };
        let line = tether_force(tp, &at_rest, &s, w0, R::zero());
        starting_length(tp, line.length, line.horizontal / line.length)
            .max(tp.l_min)
            .min(tp.l_max)
    } else {
        R::zero()
    };
    let (elevation, lift_ff, tension) = if tp.on {
        let at = TetherStep {
            anchor: anchor_at(tp, R::zero()),
            l0,
            lift: vp.lift,
            wz: wz0,
            ..TetherStep::default()
        };
        let line = tether_force(tp, &at, &s, w0, R::zero());
        (
            fast_atan2(line.anchor_up, line.anchor_along),
            line.pull_down,
            line.tension,
        )
    } else {
        (R::zero(), R::zero(), R::zero())
    };
    Flight {
        k: 0,
        s,
        ws,
        record_j,
        w0,
        c: Controls::default(),
        seg: 0,
        saturated: false,
        saturated_steps: 0,
        window: [0; 5],
        stall_mark: near.arc,
        stall_steps: 0,
        abandoned: false,
        mseg,
        path_error: near.error,
        p0: R::zero(),
        wr0: R::zero(),
        energy: Kahan::default(),
        work: Kahan::default(),
        e2: Kahan::default(),
        distance: Kahan::default(),
        in_corridor: 0,
        max_e: near.error.abs(),
        progress: near.arc,
        covered: R::zero(),
        fallback: 0,
        flown: 0,
        ended: None,
        l0,
        reel: R::zero(),
        reel_cmd: R::zero(),
        max_tension: R::zero(),
        max_anchor: R::zero(),
        max_grounded: R::zero(),
        tension,
        min_margin: tp.free_lift,
        slack_steps: 0,
        winch_energy: Kahan::default(),
        tension_hist: [0; TENSION_BINS],
        lift: vp.lift,
        lift_cmd: vp.lift,
        lift_ff,
        hold_awake: true,
        wz0,
        elevation,
        alt_e2: Kahan::default(),
        max_alt_e: R::zero(),
        min_alt: s.z,
        min_elev: elevation,
        max_elev: elevation,
        elev_hist: [0; ELEVATION_BINS],
        min_lift: vp.lift,
        max_lift: vp.lift,
        buoyancy_energy: Kahan::default(),
    }
}

/// What a step integrates over: the tether during the step and the wind
/// at its end (the controls and the wind at its start are in the flight).
#[derive(Clone, Copy, Debug)]
pub struct StepInput<T: Num> {
    pub ts: TetherStep<T>,
    pub w1: V2<T>,
    /// The vertical wind at the step's end, m/s (0 with the vertical
    /// balance off).
    pub wz1: T,
}

/// Integrates step `f.k` (from t_k to t_k+1) of each trajectory where
/// `active` holds: `step_begin`, the RK4 step, `step_end`. A trajectory
/// not active (a lane without one) computes, unused, on what it holds.
#[inline(always)]
pub fn flight_step<T: Num>(
    ctx: &Context<T::R>,
    tc: &Consts<T>,
    f: &mut Flight<T>,
    active: T::Mask,
) {
    let input = step_begin(ctx, tc, f, active);
    let (next, mask) = rk4_step(
        &ctx.table,
        &tc.body,
        &f.s,
        &f.c,
        f.w0,
        input.w1,
        T::splat(ctx.dt),
        &ctx.tether,
        &ctx.vertical,
        &input.ts,
    );
    step_end(ctx, f, &input, next, mask, active);
}

/// The step up to the integration: the controls (at a control instant,
/// `step_guide`, `control_allocate`, `step_steer`), then `step_wind`.
#[inline(always)]
pub fn step_begin<T: Num>(
    ctx: &Context<T::R>,
    tc: &Consts<T>,
    f: &mut Flight<T>,
    active: T::Mask,
) -> StepInput<T> {
    let ts = tether_step(ctx, f);
    let every = ctx.control_every;
    let at_control = active & T::mask_from_fn(|i| T::get(&f.k, i).is_multiple_of(every));
    if at_control.any() {
        let a = step_guide(ctx, tc, f, &ts, at_control);
        let (c, saturated) = control_allocate(&ctx.engines, &ctx.table, &tc.body, &a);
        step_steer(ctx, f, c, saturated, at_control);
    }
    step_wind(ctx, tc, f, ts, active)
}

/// The tether over each trajectory's step: the anchor's chord and the
/// winch's length (what `step_guide` and `step_wind` take; the guide
/// changes neither).
#[inline(always)]
pub fn tether_step<T: Num>(ctx: &Context<T::R>, f: &Flight<T>) -> TetherStep<T> {
    let tp = &ctx.tether;
    let mut ts = TetherStep {
        l0: f.l0,
        reel: f.reel,
        lift: f.lift,
        wz: f.wz0,
        ..TetherStep::default()
    };
    if tp.on {
        let dt = ctx.dt;
        for i in 0..T::LANES {
            let t_k = <T::R as Real>::c(T::get(&f.k, i) as f64) * dt;
            let a0 = anchor_at(tp, t_k);
            let v = (anchor_at(tp, t_k + dt) - a0).scale(<T::R as num_traits::One>::one() / dt);
            ts.anchor.x.set_lane(i, a0.x);
            ts.anchor.y.set_lane(i, a0.y);
            ts.anchor_vel.x.set_lane(i, v.x);
            ts.anchor_vel.y.set_lane(i, v.y);
        }
    }
    ts
}

/// At a control instant (the trajectories `m`, tether `ts`): the guidance,
/// the controller's first stages and the winch's command; what the
/// allocation works from.
#[inline(always)]
pub fn step_guide<T: Num>(
    ctx: &Context<T::R>,
    tc: &Consts<T>,
    f: &mut Flight<T>,
    ts: &TetherStep<T>,
    m: T::Mask,
) -> Allocation<T> {
    let tp = &ctx.tether;
    let track = path_track(&ctx.path, &mut f.seg, f.s.pos, f.w0.norm(), m);
    let line = tether_force(tp, ts, &f.s, f.w0, T::zero());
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
        let excess =
            T::splat(ctx.engines.max_thrust * <T::R as Real>::c(WINCH_EXCESS_THRUST_SHARE));
        let cmd = winch_command(
            tp,
            ts,
            &f.s,
            &track,
            &line,
            a.line_wanted,
            excess,
            f.abandoned,
        );
        f.reel_cmd = T::select(m, cmd, f.reel_cmd);
    }
    let vp = &ctx.vertical;
    if vp.control {
        let (cmd, awake) = buoyancy_command(vp, &f.s, line.pull_down, f.lift_ff, f.hold_awake);
        f.lift_cmd = T::select(m, cmd, f.lift_cmd);
        f.lift_ff = T::select(m, cmd, f.lift_ff);
        f.hold_awake = Mask::select(m, awake, f.hold_awake);
    }
    a
}

/// The allocation's controls `c` (and whether the engines' limits kept them
/// from what was asked) take effect in the trajectories `m`, with the
/// engines' power and work rate at the step's start.
#[inline(always)]
pub fn step_steer<T: Num>(
    ctx: &Context<T::R>,
    f: &mut Flight<T>,
    c: Controls<T>,
    saturated: T::Mask,
    m: T::Mask,
) {
    f.c = Controls {
        sail: T::select(m, c.sail, f.c.sail),
        f1: T::select(m, c.f1, f.c.f1),
        f2: T::select(m, c.f2, f.c.f2),
    };
    f.saturated = Mask::select(m, saturated, f.saturated);
    let (p0, wr0) = rates(&ctx.engines, &f.s, &f.c, f.w0);
    f.p0 = T::select(m, p0, f.p0);
    f.wr0 = T::select(m, wr0, f.wr0);
}

/// The winch's reel speed over the step and the wind at its end, in the
/// trajectories `m`: `step_reel`, the wind processes' step,
/// `step_mean_wind`.
#[inline(always)]
pub fn step_wind<T: Num>(
    ctx: &Context<T::R>,
    tc: &Consts<T>,
    f: &mut Flight<T>,
    ts: TetherStep<T>,
    m: T::Mask,
) -> StepInput<T> {
    let ts = step_reel(ctx, f, ts, m);
    let mut k1 = f.k;
    for i in 0..T::LANES {
        *T::get_mut(&mut k1, i) += 1;
    }
    let next = wind_step(&tc.wind, &f.ws, ctx.plan.key(), tc.id, k1, ctx.vertical.on);
    let ws = &f.ws;
    f.ws = WindState {
        drift_speed: T::select(m, next.drift_speed, ws.drift_speed),
        drift_dir: T::select(m, next.drift_dir, ws.drift_dir),
        turb_u: T::select(m, next.turb_u, ws.turb_u),
        x1: T::select(m, next.x1, ws.x1),
        x2: T::select(m, next.x2, ws.x2),
        gust_t: T::select(m, next.gust_t, ws.gust_t),
        gust_amp: T::select(m, next.gust_amp, ws.gust_amp),
        z1: T::select(m, next.z1, ws.z1),
        z2: T::select(m, next.z2, ws.z2),
    };
    let mean = step_mean_wind(ctx, tc, f, m);
    let w1 = wind_vector(&tc.wind, &next, mean);
    let mut ts = ts;
    let mut wz1 = T::zero();
    if ctx.vertical.on {
        wz1 = turb_w(&tc.wind, &next);
        ts.dwz = (wz1 - f.wz0) / T::splat(ctx.dt);
    }
    StepInput { ts, w1, wz1 }
}

/// The winch's reel speed over the step of tether `ts` in the trajectories
/// `m`, and the free lift the buoyancy control gives the step, and the
/// tether with them (`step_end` takes the free lift on).
#[inline(always)]
pub fn step_reel<T: Num>(
    ctx: &Context<T::R>,
    f: &mut Flight<T>,
    ts: TetherStep<T>,
    m: T::Mask,
) -> TetherStep<T> {
    let tp = &ctx.tether;
    let mut ts = ts;
    if tp.on {
        let reel = winch_reel(tp, f.reel, f.reel_cmd, f.l0, T::splat(ctx.dt));
        f.reel = T::select(m, reel, f.reel);
        ts.reel = f.reel;
    }
    if ctx.vertical.control {
        ts.lift = buoyancy_lift(&ctx.vertical, f.lift, f.lift_cmd);
    }
    ts
}

/// The mean wind (speed, from-direction) at the end of the step: a
/// parametric climate's is each trajectory's own; a measured record's is
/// looked up trajectory by trajectory in `m`.
#[inline(always)]
pub fn step_mean_wind<T: Num>(
    ctx: &Context<T::R>,
    tc: &Consts<T>,
    f: &mut Flight<T>,
    m: T::Mask,
) -> (T, T) {
    let (mut speed, mut from) = (tc.wind.mean_speed, tc.wind.from_rad);
    if ctx.record.is_empty() {
        return (speed, from);
    }
    for i in 0..T::LANES {
        if m.lane(i) {
            let k1 = T::get(&f.k, i) + 1;
            let (v, d) = mean_wind(&tc.wind, i, &ctx.record, T::get_mut(&mut f.record_j, i), k1);
            speed.set_lane(i, v);
            from.set_lane(i, d);
        }
    }
    (speed, from)
}

/// Flies trajectory `id` one step at a time (the scalar engine); appends
/// every `stride`-th step (and the last) to `trace` when given.
pub fn fly<R: Real>(
    ctx: &Context<R>,
    id: u32,
    mut trace: Option<&mut Vec<TraceRow>>,
    stride: u32,
) -> FlightResult {
    let stride = stride.max(1);
    let tc = TrajectoryConsts::<R>::new(ctx.plan, id);
    let consts = tc.consts(id);
    let mut f = flight_init(ctx, &tc, id);
    if let Some(tr) = trace.as_deref_mut() {
        tr.push(flight_trace_row(ctx, &f));
    }
    for _ in 0..ctx.steps {
        flight_step(ctx, &consts, &mut f, true);
        if matches!(f.ended, Some(Outcome::BlownOff | Outcome::Numerical)) {
            break;
        }
        let last = f.done() || f.k == ctx.steps;
        if let Some(tr) = trace.as_deref_mut() {
            if f.flown.is_multiple_of(stride) || last {
                tr.push(flight_trace_row(ctx, &f));
            }
        }
        if f.done() {
            break;
        }
    }
    flight_result(ctx, &tc, id, &f)
}
