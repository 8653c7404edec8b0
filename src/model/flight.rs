//! One trajectory from start to finish: the step loop.
//!
//! Wind at step boundaries, control at control instants, RK4 in between,
//! metrics accumulated with compensated sums. No allocation inside the loop
//! (a trace, when asked for, is a pre-sized vector). This is the Rust twin
//! of the WGSL kernel `fly` that every GPU invocation runs.

use crate::model::aero::Lookup;
use crate::model::control::{
    control_allocate, control_begin, plan_turns, Allocation, ControlParams, ABANDON_GAIN_M,
};
use crate::model::dynamics::{rk4_step, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::path::{path_completed, path_nearest, path_track, PathGeom};
use crate::model::real::{wrap_pi, Kahan, Real, V2};
use crate::model::tether::{
    anchor_at, tension_bin, tension_quantile, tether_force, winch_command, winch_power, winch_reel,
    TetherParams, TetherStep, TENSION_BINS,
};
use crate::model::wind::generator::WindState;
use crate::model::wind::generator::{
    mean_wind, record_points, wind_init, wind_step, wind_vector, RecordPoint, WindParams,
};
use crate::model::wind::TrajectoryWind;
use crate::model::Plan;

/// How a trajectory ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// Reached the end of the path inside the corridor.
    Completed,
    /// Still flying when the mission time ran out.
    #[default]
    TimedOut,
    /// Left the bounds (the path's box with a margin of its extent, at
    /// least 1 km): blown away by a wind the design could not hold against.
    BlownOff,
    /// The state became non-finite.
    Numerical,
    /// The tether's downward pull exceeded the aerostat's free lift: it
    /// cannot hold its altitude.
    PulledDown,
}

impl Outcome {
    /// Every outcome, in the order reports list them.
    pub const ALL: [Outcome; 5] = [
        Self::Completed,
        Self::TimedOut,
        Self::BlownOff,
        Self::Numerical,
        Self::PulledDown,
    ];
    /// The name written to `trajectories.csv` and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::TimedOut => "timed_out",
            Self::BlownOff => "blown_off",
            Self::Numerical => "numerical",
            Self::PulledDown => "pulled_down",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
    /// Whether the trajectory was flown until it completed or its time ran
    /// out (its energy and time are then whole-mission figures).
    pub fn flown_to_end(self) -> bool {
        matches!(self, Self::Completed | Self::TimedOut)
    }
}

/// Per-trajectory outcome (the row of `trajectories.csv`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlightResult {
    pub id: u32,
    /// Electrical energy of both engines (momentum theory), J.
    pub energy_j: f64,
    /// The paper's work term, integral of F . v, J (can be negative).
    pub work_j: f64,
    /// The paper's objective int e^2 dt + q int F . v dt, m^2 s.
    pub cost: f64,
    /// RMS over time of the path-based cross-track error, m.
    pub rms_cross_track_m: f64,
    /// Largest absolute path-based cross-track error, m.
    pub max_cross_track_m: f64,
    /// Fraction of steps that ended inside the corridor.
    pub time_in_corridor_frac: f64,
    /// Furthest arc length reached along the path over its length.
    pub progress_frac: f64,
    pub outcome: Outcome,
    /// Distance flown over the ground, m.
    pub distance_flown_m: f64,
    /// Electrical energy per kilometre flown over the ground, J/km.
    pub energy_per_km_j: f64,
    pub mean_wind_speed_mps: f64,
    pub mean_wind_from_deg: f64,
    pub table_fallback_frac: f64,
    /// Fraction of the flight time under controls limited by the engines'
    /// thrust or slew limits.
    pub saturated_frac: f64,
    /// Time flown until the trajectory ended (any outcome), s.
    pub flight_time_s: f64,
    pub mass_scale: f64,
    pub drag_scale: f64,
    /// Measured climate: where in the record the trajectory started.
    pub start: Option<RecordStartInfo>,
    /// Tethered flight: the line's loads and the winch's energy.
    pub tether: Option<TetherResult>,
}

/// The tether columns of a tethered trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TetherResult {
    /// Largest line tension, N, and the tension exceeded 1 % of the
    /// flight time (from a histogram of 20 % wide bins), N.
    pub max_tension_n: f64,
    pub p99_tension_n: f64,
    /// Fraction of the flight time the line was slack.
    pub slack_frac: f64,
    /// The winch's electrical energy (included in `energy_j`), J.
    pub winch_energy_j: f64,
    /// Smallest free lift less the line's downward pull, N.
    pub min_lift_margin_n: f64,
}

/// One sample of a trace (the row of `traces/trace-<id>.csv`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub heading_deg: f64,
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub wind_x_mps: f64,
    pub wind_y_mps: f64,
    pub sail_deg: f64,
    pub f1_n: f64,
    pub f2_n: f64,
    pub cross_track_m: f64,
    /// Tethered flight: the line's tension, N, and the unstretched length
    /// paid out, m.
    pub tension_n: Option<f64>,
    pub line_length_m: Option<f64>,
}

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
                .with_turns(&turns),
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
        }
    }
}

#[inline(always)]
fn finite<R: Real>(s: &State<R>) -> bool {
    (s.pos.x + s.pos.y + s.heading + s.vel.x + s.vel.y + s.yaw_rate).is_finite()
}

#[inline(always)]
fn rates<R: Real>(ep: &EngineParams<R>, s: &State<R>, c: &Controls<R>, w: V2<R>) -> (R, R) {
    let axis = V2::from_angle(s.heading);
    let axial = (s.vel - w).dot(axis);
    let power = engine_power(ep, c.f1, axial) + engine_power(ep, c.f2, axial);
    let work = axis.scale(c.f1 + c.f2).dot(s.vel);
    (power, work)
}

#[allow(clippy::too_many_arguments)]
fn trace_row<R: Real>(
    t: f64,
    origin: [f64; 2],
    s: &State<R>,
    w: V2<R>,
    c: &Controls<R>,
    e: R,
    tether: Option<(R, R)>,
) -> TraceRow {
    TraceRow {
        t_s: t,
        x_m: origin[0] + s.pos.x.f64(),
        y_m: origin[1] + s.pos.y.f64(),
        heading_deg: wrap_pi(s.heading).f64().to_degrees(),
        vx_mps: s.vel.x.f64(),
        vy_mps: s.vel.y.f64(),
        wind_x_mps: w.x.f64(),
        wind_y_mps: w.y.f64(),
        sail_deg: c.sail.f64().to_degrees(),
        f1_n: c.f1.f64(),
        f2_n: c.f2.f64(),
        cross_track_m: e.f64(),
        tension_n: tether.map(|t| t.0.f64()),
        line_length_m: tether.map(|t| t.1.f64()),
    }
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

/// Everything that changes along one trajectory: the state the GPU keeps
/// per invocation between dispatches (`TrajState` in `shaders/flight.wgsl`).
#[derive(Clone, Copy, Debug)]
pub struct Flight<R> {
    pub s: State<R>,
    pub ws: WindState<R>,
    /// Measured climate: the record point at or before the current time.
    pub record_j: u32,
    /// Wind at the current step boundary.
    pub w0: V2<R>,
    pub c: Controls<R>,
    /// Guidance segment.
    pub seg: usize,
    /// Whether the controls in force were limited by the engines' thrust or
    /// slew limits, and the steps flown under such controls.
    pub saturated: bool,
    pub saturated_steps: u32,
    /// Progress when it last grew by `ABANDON_GAIN_M`, m, the steps flown
    /// since, and whether the mission has been abandoned.
    pub stall_mark: R,
    pub stall_steps: u32,
    pub abandoned: bool,
    /// First segment of the tracking-error window, and the error, m.
    pub mseg: usize,
    pub path_error: R,
    /// Electrical power and thrust work rate at the start of the step, W.
    pub p0: R,
    pub wr0: R,
    pub energy: Kahan<R>,
    pub work: Kahan<R>,
    pub e2: Kahan<R>,
    /// Ground distance, m.
    pub distance: Kahan<R>,
    /// Steps that ended inside the corridor.
    pub in_corridor: u32,
    pub max_e: R,
    /// Furthest arc length of the nearest path point, m (monotone).
    pub progress: R,
    pub fallback: u32,
    pub flown: u32,
    /// How the trajectory ended, once it has.
    pub ended: Option<Outcome>,
    /// Tether: unstretched length, m, reel speed and its command, m/s.
    pub l0: R,
    pub reel: R,
    pub reel_cmd: R,
    /// Largest tension, N, smallest free-lift margin, N, steps slack, the
    /// winch's electrical energy, J, and the tension histogram (steps per
    /// bin, `tether::TENSION_BINS`).
    pub max_tension: R,
    /// Tension at the current step boundary, N.
    pub tension: R,
    pub min_margin: R,
    pub slack_steps: u32,
    pub winch_energy: Kahan<R>,
    pub tension_hist: [u32; TENSION_BINS],
}

impl<R: Real> Flight<R> {
    pub fn done(&self) -> bool {
        self.ended.is_some()
    }
}

/// Per-trajectory constants of the step loop.
#[derive(Clone, Copy, Debug)]
pub struct TrajectoryConsts<R> {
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
}

/// The state of trajectory `id` at t = 0: at rest on the first waypoint,
/// nose into the initial wind.
pub fn flight_init<R: Real>(ctx: &Context<R>, tc: &TrajectoryConsts<R>, id: u32) -> Flight<R> {
    let ws = wind_init(&tc.wind, ctx.plan.key(), id);
    let mut record_j = tc.wind.record_start;
    let w0 = wind_vector(
        &tc.wind,
        &ws,
        mean_wind(&tc.wind, &ctx.record, &mut record_j, 0),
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
    };
    let mut mseg = 0usize;
    let near = path_nearest(&ctx.path, &mut mseg, R::zero(), s.pos);
    // The winch starts with the length given, or the line just taut.
    let tp = &ctx.tether;
    let l0 = if tp.on && tp.l_start > R::zero() {
        tp.l_start
    } else if tp.on {
        let at_rest = TetherStep {
            anchor: anchor_at(tp, R::zero()),
            anchor_vel: V2::zero(),
            l0: R::one(),
            reel: R::zero(),
        };
        tether_force(tp, &at_rest, &s, w0, R::zero())
            .length
            .max(tp.l_min)
            .min(tp.l_max)
    } else {
        R::zero()
    };
    Flight {
        s,
        ws,
        record_j,
        w0,
        c: Controls::default(),
        seg: 0,
        saturated: false,
        saturated_steps: 0,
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
        fallback: 0,
        flown: 0,
        ended: None,
        l0,
        reel: R::zero(),
        reel_cmd: R::zero(),
        max_tension: R::zero(),
        tension: R::zero(),
        min_margin: tp.free_lift,
        slack_steps: 0,
        winch_energy: Kahan::default(),
        tension_hist: [0; TENSION_BINS],
    }
}

/// What step `k` integrates over: the tether during the step and the wind
/// at its end (the controls and the wind at its start are in the flight).
#[derive(Clone, Copy, Debug)]
pub struct StepInput<R> {
    pub ts: TetherStep<R>,
    pub w1: V2<R>,
}

/// Integrates step `k` (from t_k to t_k+1) of a trajectory that is not done:
/// `step_begin`, the RK4 step, `step_end`.
#[inline]
pub fn flight_step<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    id: u32,
    f: &mut Flight<R>,
    k: u32,
) {
    let input = step_begin(ctx, tc, id, f, k);
    let (next, mask) = rk4_step(
        &ctx.table,
        &tc.body,
        &f.s,
        &f.c,
        f.w0,
        input.w1,
        ctx.dt,
        &ctx.tether,
        &input.ts,
    );
    step_end(ctx, f, k, &input, next, mask);
}

/// Step `k` up to the integration: the controls (at a control instant,
/// `step_guide`, `control_allocate`, `step_steer`), then `step_wind`.
#[inline]
pub fn step_begin<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    id: u32,
    f: &mut Flight<R>,
    k: u32,
) -> StepInput<R> {
    let ts = tether_step(ctx, f, k);
    if let Some(a) = step_guide(ctx, tc, f, k, &ts) {
        let (c, saturated) = control_allocate(&ctx.engines, &ctx.table, &tc.body, &a);
        step_steer(ctx, f, c, saturated);
    }
    step_wind(ctx, tc, id, f, k, ts)
}

/// The tether over step `k`: the anchor's chord and the winch's length
/// (what `step_guide` and `step_wind` take; the guide changes neither).
#[inline(always)]
pub fn tether_step<R: Real>(ctx: &Context<R>, f: &Flight<R>, k: u32) -> TetherStep<R> {
    let dt = ctx.dt;
    let tp = &ctx.tether;
    let t_k = R::c(k as f64) * dt;
    let a0 = anchor_at(tp, t_k);
    TetherStep {
        anchor: a0,
        anchor_vel: (anchor_at(tp, t_k + dt) - a0).scale(R::one() / dt),
        l0: f.l0,
        reel: f.reel,
    }
}

/// At a control instant of step `k` (tether `ts`): the guidance, the
/// controller's first stages and the winch's command; what the allocation
/// works from (`None` between control instants).
#[inline]
pub fn step_guide<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    f: &mut Flight<R>,
    k: u32,
    ts: &TetherStep<R>,
) -> Option<Allocation<R>> {
    if !k.is_multiple_of(ctx.control_every) {
        return None;
    }
    let tp = &ctx.tether;
    let track = path_track(&ctx.path, &mut f.seg, f.s.pos, f.w0.norm());
    let line = tether_force(tp, ts, &f.s, f.w0, R::zero());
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
    f.reel_cmd = winch_command(tp, ts, &f.s, &track, &line, f.abandoned);
    Some(a)
}

/// The allocation's controls `c` (and whether the engines' limits kept them
/// from what was asked) take effect, with the engines' power and work rate
/// at the step's start.
#[inline]
pub fn step_steer<R: Real>(ctx: &Context<R>, f: &mut Flight<R>, c: Controls<R>, saturated: bool) {
    (f.c, f.saturated) = (c, saturated);
    (f.p0, f.wr0) = rates(&ctx.engines, &f.s, &f.c, f.w0);
}

/// The winch's reel speed over step `k` and the wind at its end:
/// `step_reel`, the wind processes' step, `step_mean_wind`.
#[inline]
pub fn step_wind<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    id: u32,
    f: &mut Flight<R>,
    k: u32,
    ts: TetherStep<R>,
) -> StepInput<R> {
    let ts = step_reel(ctx, f, ts);
    f.ws = wind_step(&tc.wind, &f.ws, ctx.plan.key(), id, k + 1);
    let mean = step_mean_wind(ctx, tc, f, k);
    let w1 = wind_vector(&tc.wind, &f.ws, mean);
    StepInput { ts, w1 }
}

/// The winch's reel speed over the step of tether `ts`, and the tether
/// with it.
#[inline]
pub fn step_reel<R: Real>(ctx: &Context<R>, f: &mut Flight<R>, ts: TetherStep<R>) -> TetherStep<R> {
    let tp = &ctx.tether;
    let mut ts = ts;
    if tp.on {
        f.reel = winch_reel(tp, f.reel, f.reel_cmd, f.l0, ctx.dt);
        ts.reel = f.reel;
    }
    ts
}

/// The mean wind (speed, from-direction) at the end of step `k`.
#[inline]
pub fn step_mean_wind<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    f: &mut Flight<R>,
    k: u32,
) -> (R, R) {
    mean_wind(&tc.wind, &ctx.record, &mut f.record_j, k + 1)
}

/// Step `k` from the integrated state `next` (and the table's fallback mask
/// of the step) on: outcomes, metrics and the tether's accounting.
#[inline]
pub fn step_end<R: Real>(
    ctx: &Context<R>,
    f: &mut Flight<R>,
    k: u32,
    input: &StepInput<R>,
    next: State<R>,
    mask: R,
) {
    let dt = ctx.dt;
    let half_dt = R::c(0.5) * dt;
    let tp = &ctx.tether;
    let (ts, w1) = (input.ts, input.w1);
    let mut next = next;
    next.heading = wrap_pi(next.heading);
    if !finite(&next) {
        f.ended = Some(Outcome::Numerical);
        return;
    }
    let b = &ctx.bounds;
    if next.pos.x < b[0] || next.pos.y < b[1] || next.pos.x > b[2] || next.pos.y > b[3] {
        f.ended = Some(Outcome::BlownOff);
        return;
    }
    let (p1, wr1) = rates(&ctx.engines, &next, &f.c, w1);
    if tp.on {
        // The winch's energy joins the engines' (and its work, tension
        // times reel-in speed, the paper's work term).
        let t0 = tether_force(tp, &ts, &f.s, f.w0, R::zero()).tension;
        let end = tether_force(tp, &ts, &next, w1, dt);
        if end.pull_down > tp.free_lift {
            f.ended = Some(Outcome::PulledDown);
            return;
        }
        let e_w = half_dt * (winch_power(tp, t0, ts.reel) + winch_power(tp, end.tension, ts.reel));
        f.winch_energy.add(e_w);
        f.energy.add(e_w);
        f.work.add(-half_dt * (t0 + end.tension) * ts.reel);
        f.l0 = f.l0 + ts.reel * dt;
        f.max_tension = f.max_tension.max(end.tension);
        f.tension = end.tension;
        f.min_margin = f.min_margin.min(tp.free_lift - end.pull_down);
        if end.tension > R::zero() {
            f.tension_hist[tension_bin(end.tension)] += 1;
        } else {
            f.slack_steps += 1;
        }
    }
    f.energy.add(half_dt * (f.p0 + p1));
    f.work.add(half_dt * (f.wr0 + wr1));
    f.distance.add(half_dt * (f.s.vel.norm() + next.vel.norm()));
    let e_prev = f.path_error;
    let near = path_nearest(&ctx.path, &mut f.mseg, f.progress, next.pos);
    let e = near.error;
    f.e2.add(half_dt * (e_prev * e_prev + e * e));
    if e.abs() <= ctx.path.corridor {
        f.in_corridor += 1;
    }
    f.max_e = f.max_e.max(e.abs());
    f.progress = f.progress.max(near.arc);
    if f.progress >= f.stall_mark + R::c(ABANDON_GAIN_M) {
        f.stall_mark = f.progress;
        f.stall_steps = 0;
    } else {
        f.stall_steps += 1;
        if f.stall_steps >= ctx.abandon_steps {
            f.abandoned = true;
        }
    }
    // Out of time: what is left of the path cannot be flown at the cruise
    // speed in what is left of the mission.
    let left_s = R::c((ctx.steps - (k + 1)) as f64) * dt;
    if ctx.path.total_length - f.progress > ctx.path.cruise_speed * left_s {
        f.abandoned = true;
    }
    if mask > R::zero() {
        f.fallback += 1;
    }
    if f.saturated {
        f.saturated_steps += 1;
    }
    f.path_error = e;
    f.s = next;
    f.w0 = w1;
    (f.p0, f.wr0) = (p1, wr1);
    f.flown = k + 1;
    if path_completed(&ctx.path, &near) {
        f.ended = Some(Outcome::Completed);
    }
}

/// The trace row of a trajectory's current state.
pub fn flight_trace_row<R: Real>(ctx: &Context<R>, f: &Flight<R>) -> TraceRow {
    trace_row(
        f.flown as f64 * ctx.plan.mission.step_s,
        ctx.origin,
        &f.s,
        f.w0,
        &f.c,
        f.path_error,
        ctx.tether.on.then_some((f.tension, f.l0)),
    )
}

/// The per-trajectory result of a finished (or timed-out) trajectory.
pub fn flight_result<R: Real>(
    ctx: &Context<R>,
    tc: &TrajectoryConsts<R>,
    id: u32,
    f: &Flight<R>,
) -> FlightResult {
    summarize(
        ctx.plan,
        id,
        &tc.draws,
        &Accumulated {
            energy_j: f.energy.sum.f64(),
            work_j: f.work.sum.f64(),
            e2: f.e2.sum.f64(),
            distance_m: f.distance.sum.f64(),
            in_corridor_steps: f.in_corridor,
            max_e: f.max_e.f64(),
            progress_m: f.progress.f64(),
            fallback: f.fallback,
            saturated_steps: f.saturated_steps,
            flown: f.flown,
            outcome: f.ended.unwrap_or(Outcome::TimedOut),
            tether: ctx.tether.on.then(|| TetherAccumulated {
                winch_energy_j: f.winch_energy.sum.f64(),
                max_tension_n: f.max_tension.f64(),
                p99_tension_n: tension_quantile(&f.tension_hist, f.flown, 0.99),
                slack_steps: f.slack_steps,
                min_margin_n: f.min_margin.f64(),
            }),
        },
    )
}

/// Tether accumulators at the end of a flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TetherAccumulated {
    pub winch_energy_j: f64,
    pub max_tension_n: f64,
    /// From the tension histogram (`tether::tension_quantile`).
    pub p99_tension_n: f64,
    pub slack_steps: u32,
    pub min_margin_n: f64,
}

/// Raw end-of-flight accumulators, as both backends deliver them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Accumulated {
    pub energy_j: f64,
    pub work_j: f64,
    /// Integral of the squared cross-track error, m^2 s.
    pub e2: f64,
    /// Ground distance, m.
    pub distance_m: f64,
    pub in_corridor_steps: u32,
    pub max_e: f64,
    pub progress_m: f64,
    pub fallback: u32,
    /// Steps flown under thrust- or slew-limited controls.
    pub saturated_steps: u32,
    pub flown: u32,
    pub outcome: Outcome,
    pub tether: Option<TetherAccumulated>,
}

/// Turns accumulators into the reported metrics (in f64, for every backend).
pub fn summarize(plan: &Plan, id: u32, draws: &TrajectoryWind, a: &Accumulated) -> FlightResult {
    let t = (a.flown as f64 * plan.mission.step_s).max(1e-9);
    FlightResult {
        id,
        energy_j: a.energy_j,
        work_j: a.work_j,
        cost: a.e2 + plan.gains.q * a.work_j,
        rms_cross_track_m: (a.e2 / t).sqrt(),
        max_cross_track_m: a.max_e,
        time_in_corridor_frac: a.in_corridor_steps as f64 / a.flown.max(1) as f64,
        progress_frac: (a.progress_m / plan.path.length_m()).min(1.0),
        outcome: a.outcome,
        distance_flown_m: a.distance_m,
        energy_per_km_j: if a.distance_m > 0.0 {
            a.energy_j / (a.distance_m * 1e-3)
        } else {
            f64::NAN
        },
        mean_wind_speed_mps: draws.mean_speed_mps,
        mean_wind_from_deg: draws.from_rad.to_degrees(),
        table_fallback_frac: a.fallback as f64 / a.flown.max(1) as f64,
        saturated_frac: a.saturated_steps as f64 / a.flown.max(1) as f64,
        flight_time_s: a.flown as f64 * plan.mission.step_s,
        mass_scale: draws.mass_scale,
        drag_scale: draws.drag_scale,
        start: start_of(plan, draws),
        tether: a.tether.map(|t| TetherResult {
            max_tension_n: t.max_tension_n,
            p99_tension_n: t.p99_tension_n,
            slack_frac: t.slack_steps as f64 / a.flown.max(1) as f64,
            winch_energy_j: t.winch_energy_j,
            min_lift_margin_n: t.min_margin_n,
        }),
    }
}

/// Where in a measured record a trajectory started (`None` for a
/// parametric climate).
fn start_of(plan: &Plan, draws: &TrajectoryWind) -> Option<RecordStartInfo> {
    let (m, r) = (plan.climate.measured.as_ref()?, draws.record?);
    let w = m.wind_at(r.start_s);
    Some(RecordStartInfo {
        start_s: r.start_s,
        local_s: m.record.calendar.then(|| m.record.local_at(r.start_s)),
        speed_mps: w[0].hypot(w[1]),
        from_deg: crate::model::wind::generator::from_deg(V2::new(w[0], w[1])),
    })
}

/// A trajectory's start in a measured record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordStartInfo {
    /// Start time, s from the record's first sample.
    pub start_s: f64,
    /// The start on the local clock, s since 1970-01-01 00:00 local (`None`
    /// without a calendar).
    pub local_s: Option<f64>,
    /// The record's mean wind at the start at the flight altitude, m/s and
    /// deg from.
    pub speed_mps: f64,
    pub from_deg: f64,
}

/// Flies trajectory `id`; appends every `stride`-th step (and the last) to
/// `trace` when given.
pub fn fly<R: Real>(
    ctx: &Context<R>,
    id: u32,
    mut trace: Option<&mut Vec<TraceRow>>,
    stride: u32,
) -> FlightResult {
    let stride = stride.max(1);
    let tc = TrajectoryConsts::<R>::new(ctx.plan, id);
    let mut f = flight_init(ctx, &tc, id);
    if let Some(tr) = trace.as_deref_mut() {
        tr.push(flight_trace_row(ctx, &f));
    }
    for k in 0..ctx.steps {
        flight_step(ctx, &tc, id, &mut f, k);
        if matches!(f.ended, Some(Outcome::BlownOff | Outcome::Numerical)) {
            break;
        }
        let last = f.done() || k + 1 == ctx.steps;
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
