//! One trajectory from start to finish: the step loop.
//!
//! Wind at step boundaries, control at control instants, RK4 in between,
//! metrics accumulated with compensated sums. No allocation inside the loop
//! (a trace, when asked for, is a pre-sized vector). This is the Rust twin
//! of the WGSL kernel `fly` that every GPU invocation runs.

use crate::model::aero::Lookup;
use crate::model::control::{control_update, ControlParams};
use crate::model::dynamics::{rk4_step, Body, Controls, State};
use crate::model::engines::{engine_power, EngineParams};
use crate::model::path::{path_track, PathGeom};
use crate::model::real::{wrap_pi, Kahan, Real, V2};
use crate::model::wind::generator::{wind_init, wind_step, wind_vector, WindParams};
use crate::model::wind::TrajectoryWind;
use crate::model::Plan;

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
    pub rms_cross_track_m: f64,
    pub max_cross_track_m: f64,
    pub time_in_corridor_frac: f64,
    pub progress_frac: f64,
    pub completed: bool,
    pub diverged: bool,
    pub mean_wind_speed_mps: f64,
    pub mean_wind_from_deg: f64,
    pub table_fallback_frac: f64,
    /// Time flown until completion, divergence or the end of the mission, s.
    pub flight_time_s: f64,
    pub mass_scale: f64,
    pub drag_scale: f64,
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
}

/// Everything the step loop reads, in the working precision.
pub struct Context<'a, R> {
    pub plan: &'a Plan,
    pub table: Lookup<R>,
    pub path: PathGeom<R>,
    pub engines: EngineParams<R>,
    pub dt: R,
    /// [min x, min y, max x, max y] beyond which a trajectory is diverged, m.
    pub bounds: [R; 4],
}

impl<'a, R: Real> Context<'a, R> {
    pub fn new(plan: &'a Plan) -> Self {
        let b = plan.path.bounds();
        let extent = (b[2] - b[0]).max(b[3] - b[1]);
        let margin = 1000.0f64.max(extent);
        Self {
            plan,
            table: plan.table.convert::<R>().lookup_at_density(plan.rho_kg_m3),
            path: PathGeom::new(&plan.path, plan.gains.lookahead_m * 0.5),
            engines: EngineParams::new(
                &plan.design.engines,
                plan.rho_kg_m3,
                plan.mission.control_period_s,
            ),
            dt: R::c(plan.mission.step_s),
            bounds: [
                R::c(b[0] - margin),
                R::c(b[1] - margin),
                R::c(b[2] + margin),
                R::c(b[3] + margin),
            ],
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

fn trace_row<R: Real>(t: f64, s: &State<R>, w: V2<R>, c: &Controls<R>, e: R) -> TraceRow {
    TraceRow {
        t_s: t,
        x_m: s.pos.x.f64(),
        y_m: s.pos.y.f64(),
        heading_deg: wrap_pi(s.heading).f64().to_degrees(),
        vx_mps: s.vel.x.f64(),
        vy_mps: s.vel.y.f64(),
        wind_x_mps: w.x.f64(),
        wind_y_mps: w.y.f64(),
        sail_deg: c.sail.f64().to_degrees(),
        f1_n: c.f1.f64(),
        f2_n: c.f2.f64(),
        cross_track_m: e.f64(),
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

/// Flies trajectory `id`; appends every step to `trace` when given.
pub fn fly<R: Real>(
    ctx: &Context<R>,
    id: u32,
    mut trace: Option<&mut Vec<TraceRow>>,
) -> FlightResult {
    let plan = ctx.plan;
    let tw = trajectory_wind(plan, id);
    let wp = WindParams::<R>::new(&tw, plan.mission.step_s);
    let body = Body::<R>::new(
        &plan.mass,
        plan.design.engines.arm_m,
        tw.mass_scale,
        tw.drag_scale,
    );
    let sails = &plan.design.sails;
    let cp = ControlParams::new(
        &plan.gains,
        &body,
        sails.max_angle_rad,
        sails.max_rate_rad_s,
        plan.design.engines.max_thrust_n,
        plan.mission.control_period_s,
    );
    let key = plan.key();
    let dt = ctx.dt;
    let steps = plan.steps();
    let control_every = plan.control_every();

    let mut ws = wind_init(&wp, key, id);
    let mut w0 = wind_vector(&wp, &ws);
    let start = ctx.path.segments[0].start;
    let heading = if w0.norm() > R::c(0.1) {
        (-w0).angle()
    } else {
        ctx.path.segments[0].tangent.angle()
    };
    let mut s = State {
        pos: start,
        heading,
        vel: V2::zero(),
        yaw_rate: R::zero(),
    };
    let mut c = Controls::default();
    let mut seg = 0usize;
    let mut track = path_track(&ctx.path, &mut seg, s.pos);

    let (mut energy, mut work, mut e2, mut in_corridor) = (
        Kahan::<R>::default(),
        Kahan::<R>::default(),
        Kahan::<R>::default(),
        Kahan::<R>::default(),
    );
    let mut max_e = track.cross_track.abs();
    let mut progress = track.progress;
    let mut fallback = 0u32;
    let mut flown = 0u32;
    let (mut completed, mut diverged) = (false, false);
    let half_dt = R::c(0.5) * dt;
    let (mut p0, mut wr0) = (R::zero(), R::zero());

    if let Some(tr) = trace.as_deref_mut() {
        tr.push(trace_row(0.0, &s, w0, &c, track.cross_track));
    }
    for k in 0..steps {
        if k % control_every == 0 {
            c = control_update(&cp, &ctx.engines, &ctx.table, &body, &s, w0, &track, &c);
            (p0, wr0) = rates(&ctx.engines, &s, &c, w0);
        }
        ws = wind_step(&wp, &ws, key, id, k + 1);
        let w1 = wind_vector(&wp, &ws);
        let (mut next, mask) = rk4_step(&ctx.table, &body, &s, &c, w0, w1, dt);
        next.heading = wrap_pi(next.heading);
        let b = &ctx.bounds;
        if !finite(&next)
            || next.pos.x < b[0]
            || next.pos.y < b[1]
            || next.pos.x > b[2]
            || next.pos.y > b[3]
        {
            diverged = true;
            break;
        }
        let (p1, wr1) = rates(&ctx.engines, &next, &c, w1);
        energy.add(half_dt * (p0 + p1));
        work.add(half_dt * (wr0 + wr1));
        let e_prev = track.cross_track;
        track = path_track(&ctx.path, &mut seg, next.pos);
        let e = track.cross_track;
        e2.add(half_dt * (e_prev * e_prev + e * e));
        if e.abs() <= ctx.path.corridor {
            in_corridor.add(dt);
        }
        max_e = max_e.max(e.abs());
        progress = progress.max(track.progress);
        if mask > R::zero() {
            fallback += 1;
        }
        s = next;
        w0 = w1;
        (p0, wr0) = (p1, wr1);
        flown = k + 1;
        if let Some(tr) = trace.as_deref_mut() {
            tr.push(trace_row(flown as f64 * plan.mission.step_s, &s, w0, &c, e));
        }
        if track.at_end {
            completed = true;
            break;
        }
    }
    let t = (flown as f64 * plan.mission.step_s).max(1e-9);
    let e2 = e2.sum.f64();
    let work = work.sum.f64();
    FlightResult {
        id,
        energy_j: energy.sum.f64(),
        work_j: work,
        cost: e2 + plan.gains.q * work,
        rms_cross_track_m: (e2 / t).sqrt(),
        max_cross_track_m: max_e.f64(),
        time_in_corridor_frac: in_corridor.sum.f64() / t,
        progress_frac: (progress / ctx.path.total_length).f64().min(1.0),
        completed,
        diverged,
        mean_wind_speed_mps: tw.mean_speed_mps,
        mean_wind_from_deg: tw.from_rad.to_degrees(),
        table_fallback_frac: fallback as f64 / flown.max(1) as f64,
        flight_time_s: flown as f64 * plan.mission.step_s,
        mass_scale: tw.mass_scale,
        drag_scale: tw.drag_scale,
    }
}
