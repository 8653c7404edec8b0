//! The CPU engine: trajectories in parallel with rayon.
//!
//! Each trajectory is independent and its random numbers are keyed by its
//! index, so the thread count and chunk size change the speed, never the
//! answers. The lane engine (the default) flies each worker's trajectories
//! N at a time (8 in f32, 4 in f64): every step runs `flight::step_begin`
//! per lane, the lane RK4 step (`model::lanes`) for all N, and
//! `flight::step_end` per lane, and a lane whose trajectory ends takes the
//! next one from the worker's queue at once. Each lane computes exactly what
//! the scalar engine (the reference, `--cpu-engine scalar`) computes for its
//! trajectory, so the two write the same bits.

use super::{Engine, Precision, RunOutput, Timings};
use crate::error::{Error, Result};
use crate::model::control::Allocation;
use crate::model::flight::{
    flight_init, flight_result, flight_trace_row, fly, step_end, step_guide, step_steer, step_wind,
    tether_step, Context, Flight, FlightResult, Outcome, StepInput, TraceRow, TrajectoryConsts,
};
use crate::model::lanes::{control as lane_control, dynamics as lanes, L};
use crate::model::real::Real;
use crate::model::tether::TetherStep;
use crate::model::Plan;
use rayon::prelude::*;

/// Rayon backend.
#[derive(Clone, Debug)]
pub struct CpuEngine {
    /// Worker threads; `None` for rayon's default (one per core).
    pub threads: Option<usize>,
    pub precision: Precision,
    /// Smallest number of trajectories a worker takes at once (the lane
    /// engine: `LANES_PER_CHUNK` times as many).
    pub chunk: usize,
    /// Fly the trajectories in lanes (the default) or one by one (the
    /// scalar reference).
    pub lanes: bool,
}

impl Default for CpuEngine {
    fn default() -> Self {
        Self {
            threads: None,
            precision: Precision::F32,
            chunk: 4,
            lanes: true,
        }
    }
}

impl CpuEngine {
    fn thread_count(&self) -> usize {
        self.threads.unwrap_or_else(rayon::current_num_threads)
    }

    fn fly_all<R: Real>(
        &self,
        plan: &Plan,
        ids: &[u32],
        traced: &(dyn Fn(u32) -> bool + Sync),
        stride: u32,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Vec<(FlightResult, Option<Vec<TraceRow>>)> {
        let ctx = Context::<R>::new(plan);
        let capacity = plan.steps() as usize / stride.max(1) as usize + 2;
        if self.lanes {
            return ids
                .par_chunks(self.chunk.max(1) * LANES_PER_CHUNK)
                .flat_map_iter(|chunk| {
                    if R::NAME == "f32" {
                        fly_lanes::<R, 8>(&ctx, chunk, traced, stride, capacity, progress)
                    } else {
                        fly_lanes::<R, 4>(&ctx, chunk, traced, stride, capacity, progress)
                    }
                })
                .collect();
        }
        ids.par_iter()
            .with_min_len(self.chunk.max(1))
            .map(|&id| {
                let mut trace = traced(id).then(|| Vec::with_capacity(capacity));
                let r = fly(&ctx, id, trace.as_mut(), stride);
                progress(1);
                (r, trace)
            })
            .collect()
    }
}

/// A worker of the lane engine takes `LANES_PER_CHUNK` times `chunk`
/// trajectories at once (64 by default), so that its lanes stay full.
const LANES_PER_CHUNK: usize = 16;

/// One lane's trajectory.
struct Slot<R> {
    /// Position of the trajectory in the worker's list.
    at: usize,
    id: u32,
    tc: TrajectoryConsts<R>,
    f: Flight<R>,
    k: u32,
    trace: Option<Vec<TraceRow>>,
}

/// Flies `ids` `N` at a time, each lane refilled from the queue as its
/// trajectory ends; the results in the order of `ids`.
fn fly_lanes<R: Real, const N: usize>(
    ctx: &Context<R>,
    ids: &[u32],
    traced: &(dyn Fn(u32) -> bool + Sync),
    stride: u32,
    capacity: usize,
    progress: &(dyn Fn(u64) + Sync),
) -> Vec<(FlightResult, Option<Vec<TraceRow>>)> {
    let stride = stride.max(1);
    let mut done: Vec<Option<(FlightResult, Option<Vec<TraceRow>>)>> =
        (0..ids.len()).map(|_| None).collect();
    let mut queue = ids.iter().copied().enumerate();
    let finish = |sl: Slot<R>, done: &mut Vec<_>| {
        done[sl.at] = Some((flight_result(ctx, &sl.tc, sl.id, &sl.f), sl.trace));
        progress(1);
    };
    // Starts the next trajectory of the queue (one without steps to fly
    // ends at once, as in `fly`).
    let mut next_slot = |done: &mut Vec<_>| -> Option<Slot<R>> {
        for (at, id) in queue.by_ref() {
            let tc = TrajectoryConsts::<R>::new(ctx.plan, id);
            let f = flight_init(ctx, &tc, id);
            let mut trace = traced(id).then(|| Vec::with_capacity(capacity));
            if let Some(tr) = trace.as_mut() {
                tr.push(flight_trace_row(ctx, &f));
            }
            let sl = Slot {
                at,
                id,
                tc,
                f,
                k: 0,
                trace,
            };
            if ctx.steps > 0 {
                return Some(sl);
            }
            finish(sl, done);
        }
        None
    };
    let mut slots: [Option<Slot<R>>; N] = std::array::from_fn(|_| None);
    let mut inputs: [Option<StepInput<R>>; N] = [None; N];
    let mut guides: [Option<Allocation<R>>; N] = [None; N];
    // Lanes start their trajectories only at control instants of the
    // worker's step count, so that every busy lane is at a control instant
    // at the same step (a refilled lane waits at most one control period).
    let every = ctx.control_every.max(1) as u64;
    let mut g = 0u64;
    loop {
        if g.is_multiple_of(every) {
            for s in slots.iter_mut().filter(|s| s.is_none()) {
                *s = next_slot(&mut done);
            }
        }
        let Some(first) = slots.iter().position(|s| s.is_some()) else {
            if g.is_multiple_of(every) {
                break;
            }
            g += 1;
            continue;
        };
        g += 1;
        let mut tether: [Option<TetherStep<R>>; N] = [None; N];
        for i in 0..N {
            guides[i] = slots[i].as_mut().and_then(|sl| {
                let ts = tether_step(ctx, &sl.f, sl.k);
                tether[i] = Some(ts);
                step_guide(ctx, &sl.tc, &mut sl.f, sl.k, &ts)
            });
        }
        if let Some(j) = guides.iter().position(|a| a.is_some()) {
            let pick: [usize; N] = std::array::from_fn(|i| if guides[i].is_some() { i } else { j });
            let body = lanes::Body::<R, N>::from_fn(|i| slots[pick[i]].as_ref().unwrap().tc.body);
            let alloc = lane_control::Allocation::<R, N>::from_fn(|i| guides[pick[i]].unwrap());
            let (c, limited) =
                lane_control::control_allocate(&ctx.engines, &ctx.table, &body, &alloc);
            for i in 0..N {
                if let (Some(sl), Some(_)) = (slots[i].as_mut(), guides[i]) {
                    let ci = crate::model::dynamics::Controls {
                        sail: c.sail.0[i],
                        f1: c.f1.0[i],
                        f2: c.f2.0[i],
                    };
                    step_steer(ctx, &mut sl.f, ci, limited.0[i]);
                }
            }
        }
        for i in 0..N {
            inputs[i] = slots[i]
                .as_mut()
                .map(|sl| step_wind(ctx, &sl.tc, sl.id, &mut sl.f, sl.k, tether[i].unwrap()));
        }
        // An empty lane flies a copy of the first busy one, unused.
        let lane: [(&Slot<R>, &StepInput<R>); N] = std::array::from_fn(|i| {
            let j = if slots[i].is_some() { i } else { first };
            (slots[j].as_ref().unwrap(), inputs[j].as_ref().unwrap())
        });
        let body = lanes::Body::<R, N>::from_fn(|i| lane[i].0.tc.body);
        let state = lanes::State::<R, N>::from_fn(|i| lane[i].0.f.s);
        let controls = lanes::Controls::<R, N>::from_fn(|i| lane[i].0.f.c);
        let w0 = crate::model::lanes::V2::from_fn(|i| lane[i].0.f.w0);
        let w1 = crate::model::lanes::V2::from_fn(|i| lane[i].1.w1);
        let ts = lanes::TetherStep {
            anchor: crate::model::lanes::V2::from_fn(|i| lane[i].1.ts.anchor),
            anchor_vel: crate::model::lanes::V2::from_fn(|i| lane[i].1.ts.anchor_vel),
            l0: L::from_fn(|i| lane[i].1.ts.l0),
            reel: L::from_fn(|i| lane[i].1.ts.reel),
        };
        let (next, mask) = lanes::rk4_step(
            &ctx.table,
            &body,
            &state,
            &controls,
            w0,
            w1,
            L::splat(ctx.dt),
            &ctx.tether,
            &ts,
        );
        for i in 0..N {
            let Some(sl) = slots[i].as_mut() else {
                continue;
            };
            let k = sl.k;
            step_end(
                ctx,
                &mut sl.f,
                k,
                inputs[i].as_ref().unwrap(),
                next.lane(i),
                mask.0[i],
            );
            sl.k += 1;
            // As `fly`: a blown-off or numerical end leaves no trace row.
            let over = matches!(sl.f.ended, Some(Outcome::BlownOff | Outcome::Numerical));
            if !over {
                let last = sl.f.done() || sl.k == ctx.steps;
                if let Some(tr) = sl.trace.as_mut() {
                    if sl.f.flown.is_multiple_of(stride) || last {
                        tr.push(flight_trace_row(ctx, &sl.f));
                    }
                }
            }
            if over || sl.f.done() || sl.k == ctx.steps {
                let sl = slots[i].take().unwrap();
                finish(sl, &mut done);
            }
        }
    }
    done.into_iter().map(|d| d.unwrap()).collect()
}

impl CpuEngine {
    /// Flies just the trajectories `ids` of `plan` (each with its own random
    /// streams, so each is the same as in a full run) and traces every one,
    /// keeping every `stride`-th step and the last.
    pub fn run_ids(
        &self,
        plan: &Plan,
        ids: &[u32],
        stride: u32,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<RunOutput> {
        self.run_selected(plan, ids, &|_| true, stride, progress)
    }

    fn run_selected(
        &self,
        plan: &Plan,
        ids: &[u32],
        traced: &(dyn Fn(u32) -> bool + Sync),
        stride: u32,
        progress: &(dyn Fn(u64) + Sync),
    ) -> Result<RunOutput> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(self.thread_count())
            .build()
            .map_err(|e| Error::Flag {
                flag: "--threads".into(),
                value: self.thread_count().to_string(),
                valid: format!("a thread pool could not be built: {e}"),
            })?;
        let t0 = std::time::Instant::now();
        let flown = pool.install(|| match self.precision {
            Precision::F32 => self.fly_all::<f32>(plan, ids, traced, stride, progress),
            Precision::F64 => self.fly_all::<f64>(plan, ids, traced, stride, progress),
        });
        let mut results = Vec::with_capacity(flown.len());
        let mut out_traces = Vec::new();
        for (r, t) in flown {
            if let Some(t) = t {
                out_traces.push((r.id, t));
            }
            results.push(r);
        }
        Ok(RunOutput {
            results,
            traces: out_traces,
            backend: self.backend().to_string(),
            adapter: self.adapter(),
            precision: self.precision,
            timings: Timings {
                dispatch_s: t0.elapsed().as_secs_f64(),
                ..Default::default()
            },
        })
    }
}

impl Engine for CpuEngine {
    fn backend(&self) -> &'static str {
        "cpu"
    }

    fn adapter(&self) -> String {
        if self.lanes {
            let n = if self.precision == Precision::F32 {
                8
            } else {
                4
            };
            format!("rayon, {} threads, {n} lanes", self.thread_count())
        } else {
            format!("rayon, {} threads, scalar", self.thread_count())
        }
    }

    fn run(&self, plan: &Plan, traces: u32, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutput> {
        let ids: Vec<u32> = (plan.first_id..plan.first_id + plan.trajectories).collect();
        self.run_selected(plan, &ids, &|id| id < traces, 1, progress)
    }
}
