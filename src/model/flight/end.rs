//! The end of a step and of a flight: the step's outcomes, its metrics
//! accumulated with compensated sums and the tether's and the vertical
//! balance's accounting (`step_end`, one body for the scalar and lane
//! engines, twin of the end of `motion_step` in `shaders/flight.wgsl`), a
//! trajectory's trace row, and its result (`flight_result`).

use super::{finite, rates, Context, Flight, StepInput, TrajectoryConsts};
use crate::model::control::{Mode, ABANDON_GAIN_M};
use crate::model::dynamics::{Controls, State};
use crate::model::num::{Mask, Num};
use crate::model::path::{path_completed, path_nearest};
use crate::model::real::{fast_atan2, wrap_pi, Real, V2};
use crate::model::result::{
    summarize, Accumulated, FlightResult, Outcome, StallWindow, TetherAccumulated, TraceRow,
    VerticalAccumulated,
};
use crate::model::tether::{tension_bin, tension_quantile, tether_force, winch_power, DRUM_END_M};
use crate::model::vertical::{buoyancy_energy, elevation_bin, elevation_quantile};

/// Adds 1 to the counters of the trajectories where `m` holds.
#[inline(always)]
fn count<T: Num>(c: &mut T::Each<u32>, m: T::Mask) {
    for i in 0..T::LANES {
        *T::get_mut(c, i) += m.lane(i) as u32;
    }
}

/// The step from the integrated state `next` (and the table's fallback
/// mask of the step) on, in the trajectories `active`: outcomes, metrics
/// and the tether's accounting; each one's step count moves on.
#[inline(always)]
pub fn step_end<T: Num>(
    ctx: &Context<T::R>,
    f: &mut Flight<T>,
    input: &StepInput<T>,
    next: State<T>,
    mask: T,
    active: T::Mask,
) {
    let zero = T::zero();
    let dt = T::splat(ctx.dt);
    let half_dt = T::c(0.5) * dt;
    let tp = &ctx.tether;
    let vp = &ctx.vertical;
    let (ts, w1) = (input.ts, input.w1);
    let mut next = next;
    next.heading = wrap_pi(next.heading);
    let finite = finite(&next);
    let b = &ctx.bounds;
    let inside = next.pos.x.ge(T::splat(b[0]))
        & next.pos.y.ge(T::splat(b[1]))
        & next.pos.x.le(T::splat(b[2]))
        & next.pos.y.le(T::splat(b[3]));
    let go = active & finite & inside;
    let (p1, wr1) = rates(&ctx.engines, &next, &f.c, w1);
    let mut end_state = T::each(None);
    for i in 0..T::LANES {
        if active.lane(i) && !finite.lane(i) {
            *T::get_mut(&mut end_state, i) = Some(Outcome::Numerical);
        } else if active.lane(i) && !inside.lane(i) {
            *T::get_mut(&mut end_state, i) = Some(Outcome::BlownOff);
        }
    }
    if tp.on {
        // The winch's energy joins the engines' (and its work, tension
        // times reel-in speed, the paper's work term).
        let t0 = tether_force(tp, &ts, &f.s, f.w0, zero).tension;
        let end = tether_force(tp, &ts, &next, w1, dt);
        let free_lift = if vp.on {
            ts.lift
        } else {
            T::splat(tp.free_lift)
        };
        // The step on which the line's pull exceeds the free lift is flown:
        // its state, energy and (negative) lift margin are the flight's last.
        // With the vertical balance on, the pull moves the aerostat instead
        // and the floor ends the flight.
        if !vp.on {
            let pulled = end.pull_down.gt(free_lift);
            for i in 0..T::LANES {
                if go.lane(i) && pulled.lane(i) {
                    *T::get_mut(&mut end_state, i) = Some(Outcome::PulledDown);
                }
            }
        }
        let e_w = half_dt * (winch_power(tp, t0, ts.reel) + winch_power(tp, end.tension, ts.reel));
        f.winch_energy.add_where(e_w, go);
        f.energy.add_where(e_w, go);
        f.work
            .add_where(-half_dt * (t0 + end.tension) * ts.reel, go);
        f.l0 = T::select(go, f.l0 + ts.reel * dt, f.l0);
        f.max_tension = T::select(go, f.max_tension.max(end.tension), f.max_tension);
        f.max_anchor = T::select(go, f.max_anchor.max(end.anchor_tension), f.max_anchor);
        f.max_grounded = T::select(go, f.max_grounded.max(end.grounded), f.max_grounded);
        f.tension = T::select(go, end.tension, f.tension);
        f.min_margin = T::select(
            go,
            f.min_margin.min(free_lift - end.pull_down),
            f.min_margin,
        );
        for i in 0..T::LANES {
            if go.lane(i) {
                let t = end.tension.lane(i);
                if t > <T::R as num_traits::Zero>::zero() {
                    T::get_mut(&mut f.tension_hist, i)[tension_bin(t)] += 1;
                } else {
                    *T::get_mut(&mut f.slack_steps, i) += 1;
                }
            }
        }
        if vp.on {
            let elevation = fast_atan2(end.anchor_up, end.anchor_along);
            f.elevation = T::select(go, elevation, f.elevation);
            f.min_elev = T::select(go, f.min_elev.min(elevation), f.min_elev);
            f.max_elev = T::select(go, f.max_elev.max(elevation), f.max_elev);
            for i in 0..T::LANES {
                if go.lane(i) {
                    T::get_mut(&mut f.elev_hist, i)[elevation_bin(elevation.lane(i))] += 1;
                }
            }
        }
    }
    if vp.on {
        let below = next.z.lt(T::splat(vp.floor));
        for i in 0..T::LANES {
            if go.lane(i) && below.lane(i) {
                *T::get_mut(&mut end_state, i) = Some(Outcome::PulledDown);
            }
        }
        let target = T::splat(vp.target);
        let (e0, e1) = (f.s.z - target, next.z - target);
        f.alt_e2.add_where(half_dt * (e0 * e0 + e1 * e1), go);
        f.max_alt_e = T::select(go, f.max_alt_e.max(e1.abs()), f.max_alt_e);
        f.min_alt = T::select(go, f.min_alt.min(next.z), f.min_alt);
        if vp.control {
            let e_b = buoyancy_energy(vp, f.lift, ts.lift);
            f.buoyancy_energy.add_where(e_b, go);
            f.energy.add_where(e_b, go);
            f.work.add_where(e_b, go);
            f.lift = T::select(go, ts.lift, f.lift);
            f.min_lift = T::select(go, f.min_lift.min(ts.lift), f.min_lift);
            f.max_lift = T::select(go, f.max_lift.max(ts.lift), f.max_lift);
        }
        f.wz0 = T::select(go, input.wz1, f.wz0);
    }
    f.energy.add_where(half_dt * (f.p0 + p1), go);
    f.work.add_where(half_dt * (f.wr0 + wr1), go);
    f.distance
        .add_where(half_dt * (f.s.vel.norm() + next.vel.norm()), go);
    let e_prev = f.path_error;
    let near = path_nearest(&ctx.path, &mut f.mseg, f.progress, next.pos, go);
    let e = near.error;
    f.e2.add_where(half_dt * (e_prev * e_prev + e * e), go);
    let on_track = e.abs().le(T::splat(ctx.path.corridor));
    count::<T>(&mut f.in_corridor, go & on_track);
    f.max_e = T::select(go, f.max_e.max(e.abs()), f.max_e);
    let progress = f.progress.max(near.arc);
    f.covered = T::select(
        go & on_track,
        f.covered + (progress - f.progress),
        f.covered,
    );
    f.progress = T::select(go, progress, f.progress);
    let gained = progress.ge(f.stall_mark + T::c(ABANDON_GAIN_M));
    f.stall_mark = T::select(go & gained, progress, f.stall_mark);
    // Out of time: what is left of the path cannot be flown at the cruise
    // speed in what is left of the mission.
    let left_s =
        T::from_fn(|i| <T::R as Real>::c(ctx.steps.saturating_sub(T::get(&f.k, i) + 1) as f64))
            * dt;
    let late =
        (T::splat(ctx.path.total_length) - progress).gt(T::splat(ctx.path.cruise_speed) * left_s);
    // What the stall runs into, counted until the mission is abandoned.
    let no = T::Mask::splat(false);
    let drum_end = if tp.on {
        f.l0.ge(T::splat(tp.l_max) - T::c(DRUM_END_M))
    } else {
        no
    };
    let lift_bound = if vp.control {
        ts.lift.ge(T::splat(vp.lift_max)) | ts.lift.le(T::splat(vp.lift_min))
    } else {
        no
    };
    // The sail at its angle limit, where it flies alone.
    let sail_bound = if ctx.plan.gains.mode == Mode::Sail {
        f.c.sail.abs().ge(T::splat(<T::R as Real>::c(
            ctx.plan.design.sails.max_angle_rad,
        )))
    } else {
        no
    };
    for i in 0..T::LANES {
        if !go.lane(i) {
            continue;
        }
        if !f.abandoned.lane(i) {
            let w = T::get_mut(&mut f.window, i);
            if gained.lane(i) {
                *w = [0; 5];
            } else {
                w[0] += 1;
                w[1] += f.saturated.lane(i) as u32;
                w[2] += drum_end.lane(i) as u32;
                w[3] += lift_bound.lane(i) as u32;
                w[4] += sail_bound.lane(i) as u32;
            }
        }
        let stall = T::get_mut(&mut f.stall_steps, i);
        if gained.lane(i) {
            *stall = 0;
        } else {
            *stall += 1;
            if *stall >= ctx.abandon_steps {
                f.abandoned.set_lane(i, true);
            }
        }
        if late.lane(i) {
            f.abandoned.set_lane(i, true);
        }
    }
    count::<T>(&mut f.fallback, go & mask.gt(zero));
    count::<T>(&mut f.saturated_steps, go & f.saturated);
    f.path_error = T::select(go, e, f.path_error);
    f.s = State {
        pos: V2::select(go, next.pos, f.s.pos),
        heading: T::select(go, next.heading, f.s.heading),
        vel: V2::select(go, next.vel, f.s.vel),
        yaw_rate: T::select(go, next.yaw_rate, f.s.yaw_rate),
        z: T::select(go, next.z, f.s.z),
        vz: T::select(go, next.vz, f.s.vz),
    };
    f.w0 = V2::select(go, w1, f.w0);
    f.p0 = T::select(go, p1, f.p0);
    f.wr0 = T::select(go, wr1, f.wr0);
    let completed = path_completed(&ctx.path, &near);
    for i in 0..T::LANES {
        let k = T::get(&f.k, i);
        if go.lane(i) {
            *T::get_mut(&mut f.flown, i) = k + 1;
            if completed.lane(i) && T::get(&end_state, i).is_none() {
                *T::get_mut(&mut end_state, i) = Some(Outcome::Completed);
            }
        }
        let ended = T::get(&end_state, i);
        if ended.is_some() {
            *T::get_mut(&mut f.ended, i) = ended;
        }
        if active.lane(i) {
            *T::get_mut(&mut f.k, i) = k + 1;
        }
    }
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
    vertical: Option<(R, R, R)>,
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
        altitude_m: vertical.map(|v| v.0.f64()),
        elevation_deg: vertical
            .filter(|_| tether.is_some())
            .map(|v| v.1.f64().to_degrees()),
        free_lift_n: vertical.map(|v| v.2.f64()),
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
        ctx.vertical.on.then_some((f.s.z, f.elevation, f.lift)),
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
            covered_m: f.covered.f64(),
            fallback: f.fallback,
            saturated_steps: f.saturated_steps,
            flown: f.flown,
            outcome: f.ended.unwrap_or(Outcome::TimedOut),
            stall: StallWindow {
                steps: f.window[0],
                saturated: f.window[1],
                drum_end: f.window[2],
                lift_bound: f.window[3],
                sail_bound: f.window[4],
            },
            tether: ctx.tether.on.then(|| TetherAccumulated {
                winch_energy_j: f.winch_energy.sum.f64(),
                max_tension_n: f.max_tension.f64(),
                max_anchor_tension_n: f.max_anchor.f64(),
                max_grounded_m: f.max_grounded.f64(),
                p99_tension_n: tension_quantile(&f.tension_hist, f.flown, 0.99),
                slack_steps: f.slack_steps,
                min_margin_n: f.min_margin.f64(),
            }),
            vertical: ctx.vertical.on.then(|| VerticalAccumulated {
                alt_e2: f.alt_e2.sum.f64(),
                max_alt_error_m: f.max_alt_e.f64(),
                min_altitude_m: f.min_alt.f64(),
                elevation_deg: ctx.tether.on.then(|| {
                    [
                        f.min_elev.f64().to_degrees(),
                        elevation_quantile(&f.elev_hist, 0.5),
                        f.max_elev.f64().to_degrees(),
                    ]
                }),
                min_free_lift_n: f.min_lift.f64(),
                max_free_lift_n: f.max_lift.f64(),
                buoyancy_energy_j: f.buoyancy_energy.sum.f64(),
            }),
        },
    )
}
