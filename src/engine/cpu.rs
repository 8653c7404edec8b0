//! The CPU engine: trajectories in parallel with rayon.
//!
//! Each trajectory is independent and its random numbers are keyed by its
//! index, so the thread count and chunk size change the speed, never the
//! answers. The lane engine (the default) flies each worker's trajectories
//! N at a time in lane form (the step of `model::flight` at the lane type; 16 x f32 or 8 x f64
//! with AVX2, 8 x f32 or 4 x f64 on the baseline, `Isa`), and a lane whose
//! trajectory ends takes the next one from the worker's queue at the next
//! control instant. Each lane computes exactly what the scalar engine (the
//! reference, `--backend cpu-scalar`) computes for its trajectory, so the
//! two write the same bits.

use super::{Engine, Precision, RunOutput, Timings};
use crate::error::{Error, Result};
use crate::model::flight::{
    flight_init, flight_result, flight_trace_row, fly, Context, Flight, FlightResult, Outcome,
    TraceRow, TrajectoryConsts,
};
use crate::model::flight::{flight_step, Consts};
use crate::model::lanes::{L, M};
use crate::model::num::{Lanes, Mask};
use crate::model::real::{LaneWidth, Real};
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
    /// The lane engine's instruction set (`None`: the widest the CPU runs,
    /// `Isa::detect`).
    pub isa: Option<Isa>,
}

impl Default for CpuEngine {
    fn default() -> Self {
        Self {
            threads: None,
            precision: Precision::F32,
            chunk: 4,
            lanes: true,
            isa: None,
        }
    }
}

impl CpuEngine {
    /// The instruction set the lane engine runs on.
    pub fn isa(&self) -> Isa {
        self.isa.unwrap_or_else(Isa::detect)
    }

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
            let isa = self.isa();
            return ids
                .par_chunks(self.chunk.max(1) * LANES_PER_CHUNK)
                .flat_map_iter(|chunk| {
                    fly_chunk(
                        isa,
                        &Work {
                            ctx: &ctx,
                            ids: chunk,
                            traced,
                            stride,
                            capacity,
                            progress,
                        },
                    )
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

/// The instruction set the lane engine runs on, chosen at run time: the
/// lane code is one generic body, compiled once for the x86-64 baseline
/// (SSE2, 16 vector registers of 4 f32) and once with AVX2 enabled (16
/// registers of 8 f32), where each lane vector fills two registers. The
/// arithmetic is the same IEEE operations in the same order either way (no
/// fused multiply-add), so both give the scalar engine's bits.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Isa {
    /// 8 x f32 or 4 x f64 lanes in SSE2.
    Baseline,
    /// 16 x f32 or 8 x f64 lanes in AVX2.
    Avx2,
}

impl Isa {
    /// The widest this CPU runs.
    pub fn detect() -> Self {
        #[cfg(target_arch = "x86_64")]
        if std::arch::is_x86_feature_detected!("avx2") {
            return Self::Avx2;
        }
        Self::Baseline
    }
    /// Trajectories side by side in `precision`.
    pub fn lanes(self, precision: Precision) -> usize {
        let f32_lanes = match self {
            Self::Baseline => 8,
            Self::Avx2 => 16,
        };
        match precision {
            Precision::F32 => f32_lanes,
            Precision::F64 => f32_lanes / 2,
        }
    }
    pub fn name(self) -> &'static str {
        match self {
            Self::Baseline => "SSE2",
            Self::Avx2 => "AVX2",
        }
    }
}

/// One worker's share of a run: its trajectories and what to trace.
struct Work<'a, R> {
    ctx: &'a Context<'a, R>,
    ids: &'a [u32],
    traced: &'a (dyn Fn(u32) -> bool + Sync),
    stride: u32,
    /// Rows a trace is sized for.
    capacity: usize,
    progress: &'a (dyn Fn(u64) + Sync),
}

/// What a worker returns: each trajectory's result and trace, in order.
type Flown = Vec<(FlightResult, Option<Vec<TraceRow>>)>;

/// Flies one worker's chunk in the lanes of `isa`, at the lane count the
/// precision fixes for it (`Real::at_lane_width`): two widths compiled per
/// precision, one per instruction set.
fn fly_chunk<R: Real>(isa: Isa, w: &Work<R>) -> Flown {
    #[cfg(target_arch = "x86_64")]
    let avx2 = isa == Isa::Avx2 && std::arch::is_x86_feature_detected!("avx2");
    #[cfg(not(target_arch = "x86_64"))]
    let avx2 = {
        let _ = isa;
        false
    };
    R::at_lane_width(avx2, Chunk(w))
}

/// A worker's chunk, flown at the lane width `Real::at_lane_width` picks.
struct Chunk<'w, 'a, R>(&'w Work<'a, R>);

impl<R: Real> LaneWidth<R> for Chunk<'_, '_, R> {
    type Out = Flown;
    fn avx2<const N: usize>(self) -> Flown {
        #[cfg(target_arch = "x86_64")]
        {
            // SAFETY: `fly_chunk` asks for AVX2 only where the CPU has it.
            unsafe { fly_lanes_avx2::<R, N>(self.0) }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            fly_lanes::<R, N>(self.0)
        }
    }
    fn baseline<const N: usize>(self) -> Flown {
        fly_lanes::<R, N>(self.0)
    }
}

/// `fly_lanes` compiled with AVX2 enabled.
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2")]
unsafe fn fly_lanes_avx2<R: Real, const N: usize>(w: &Work<R>) -> Flown {
    fly_lanes::<R, N>(w)
}

/// One lane's trajectory.
struct Slot<R: Real> {
    /// Position of the trajectory in the worker's list.
    at: usize,
    id: u32,
    tc: TrajectoryConsts<R>,
    trace: Option<Vec<TraceRow>>,
}

/// Flies `w.ids` `N` at a time in lane form (`flight_step` at `L<R, N>`), each lane
/// refilled from the queue as its trajectory ends; the results in the
/// order of `ids`.
#[inline(always)]
#[allow(clippy::needless_range_loop)]
fn fly_lanes<R: Real, const N: usize>(w: &Work<R>) -> Flown {
    let Work {
        ctx,
        ids,
        traced,
        stride,
        capacity,
        progress,
    } = *w;
    let stride = stride.max(1);
    let mut done: Vec<Option<(FlightResult, Option<Vec<TraceRow>>)>> =
        (0..ids.len()).map(|_| None).collect();
    let mut queue = ids.iter().copied().enumerate();
    let finish = |sl: Slot<R>, f: &Flight<R>, done: &mut Vec<_>| {
        done[sl.at] = Some((flight_result(ctx, &sl.tc, sl.id, f), sl.trace));
        progress(1);
    };
    // Starts the next trajectory of the queue (one without steps to fly
    // ends at once, as in `fly`).
    let mut next_slot = |done: &mut Vec<_>| -> Option<(Slot<R>, Flight<R>)> {
        for (at, id) in queue.by_ref() {
            let tc = TrajectoryConsts::<R>::new(ctx.plan, id);
            let f = flight_init(ctx, &tc, id);
            let mut trace = traced(id).then(|| Vec::with_capacity(capacity));
            if let Some(tr) = trace.as_mut() {
                tr.push(flight_trace_row(ctx, &f));
            }
            let sl = Slot { at, id, tc, trace };
            if ctx.steps > 0 {
                return Some((sl, f));
            }
            finish(sl, &f, done);
        }
        None
    };
    let Some((first, f)) = next_slot(&mut done) else {
        return done.into_iter().map(|d| d.unwrap()).collect();
    };
    // Every lane starts as a copy of the first trajectory; a lane without
    // a trajectory keeps flying, unused, what it last held.
    let mut flights = Flight::<L<R, N>>::splat(&f);
    let mut consts_now: [Consts<R>; N] = std::array::from_fn(|_| first.tc.consts(first.id));
    let mut slots: [Option<Slot<R>>; N] = std::array::from_fn(|_| None);
    slots[0] = Some(first);
    let mut active: M<N> = Mask::splat(false);
    active.0[0] = true;
    let mut fresh = false;
    // Lanes start their trajectories only at control instants of the
    // worker's step count, so that every busy lane is at a control instant
    // at the same step (a refilled lane waits at most one control period).
    let every = ctx.control_every.max(1) as u64;
    let mut g = 0u64;
    let mut consts = Consts::<L<R, N>>::from_lanes(|i| consts_now[i]);
    loop {
        if g.is_multiple_of(every) {
            for i in 0..N {
                if slots[i].is_some() {
                    continue;
                }
                let Some((sl, f)) = next_slot(&mut done) else {
                    break;
                };
                flights.set_lane(i, &f);
                consts_now[i] = sl.tc.consts(sl.id);
                slots[i] = Some(sl);
                active.0[i] = true;
                fresh = true;
            }
            if fresh {
                consts = Consts::from_lanes(|i| consts_now[i]);
                fresh = false;
            }
        }
        if !active.any() {
            if g.is_multiple_of(every) {
                break;
            }
            g += 1;
            continue;
        }
        g += 1;
        flight_step(ctx, &consts, &mut flights, active);
        for i in 0..N {
            if !active.0[i] {
                continue;
            }
            let (k, ended) = (flights.k[i], flights.ended[i]);
            // As `fly`: a blown-off or numerical end leaves no trace row.
            let over = matches!(ended, Some(Outcome::BlownOff | Outcome::Numerical));
            let end = ended.is_some() || k == ctx.steps;
            let sl = slots[i].as_mut().unwrap();
            if !over {
                if let Some(tr) = sl.trace.as_mut() {
                    if flights.flown[i].is_multiple_of(stride) || end {
                        tr.push(flight_trace_row(ctx, &flights.lane(i)));
                    }
                }
            }
            if end {
                let sl = slots[i].take().unwrap();
                finish(sl, &flights.lane(i), &mut done);
                active.0[i] = false;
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
            let isa = self.isa();
            format!(
                "rayon, {} threads, {} lanes {}",
                self.thread_count(),
                isa.lanes(self.precision),
                isa.name()
            )
        } else {
            format!("rayon, {} threads, scalar", self.thread_count())
        }
    }

    fn run(&self, plan: &Plan, traces: u32, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutput> {
        let ids: Vec<u32> = (plan.first_id..plan.first_id + plan.trajectories).collect();
        self.run_selected(plan, &ids, &|id| id < traces, 1, progress)
    }
}
