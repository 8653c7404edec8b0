//! The CPU engine: trajectories in parallel with rayon.
//!
//! Each trajectory is independent and its random numbers are keyed by its
//! index, so the thread count and chunk size change the speed, never the
//! answers.

use super::{Engine, Precision, RunOutput, Timings};
use crate::error::{Error, Result};
use crate::model::flight::{fly, Context, FlightResult, TraceRow};
use crate::model::real::Real;
use crate::model::Plan;
use rayon::prelude::*;

/// Rayon backend.
#[derive(Clone, Debug)]
pub struct CpuEngine {
    /// Worker threads; `None` for rayon's default (one per core).
    pub threads: Option<usize>,
    pub precision: Precision,
    /// Smallest number of trajectories a worker takes at once.
    pub chunk: usize,
}

impl Default for CpuEngine {
    fn default() -> Self {
        Self {
            threads: None,
            precision: Precision::F32,
            chunk: 4,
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
        format!("rayon, {} threads", self.thread_count())
    }

    fn run(&self, plan: &Plan, traces: u32, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutput> {
        let ids: Vec<u32> = (plan.first_id..plan.first_id + plan.trajectories).collect();
        self.run_selected(plan, &ids, &|id| id < traces, 1, progress)
    }
}
