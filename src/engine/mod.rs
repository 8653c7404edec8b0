//! Engines fly a plan's trajectories and return per-trajectory results.
//!
//! Every backend implements [`Engine`] and must give the same answers for
//! the same plan: the CPU path (`cpu`, rayon) is the reference.

pub mod cpu;
pub mod gpu;

use crate::error::Result;
use crate::model::flight::{FlightResult, TraceRow};
use crate::model::Plan;

/// Working precision of the step loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Precision {
    /// Single precision, as on the GPU (default).
    F32,
    /// Double precision, the reference that quantifies the f32 error.
    F64,
}

impl Precision {
    pub fn name(self) -> &'static str {
        match self {
            Self::F32 => "f32",
            Self::F64 => "f64",
        }
    }
}

/// What an engine returns for a plan.
#[derive(Clone, Debug)]
pub struct RunOutput {
    /// One result per trajectory, in id order.
    pub results: Vec<FlightResult>,
    /// Traces of the first K trajectories, in id order.
    pub traces: Vec<(u32, Vec<TraceRow>)>,
    pub backend: String,
    pub adapter: String,
    pub precision: Precision,
    pub timings: Timings,
}

/// Where an engine's time went, s.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Timings {
    /// Context, table conversion and device uploads of the table and path.
    pub setup_s: f64,
    /// Per-trajectory constants: drawing them and uploading them.
    pub upload_s: f64,
    /// Flying (the dispatches, or the CPU workers).
    pub dispatch_s: f64,
    /// Copying results back.
    pub readback_s: f64,
    /// Number of dispatches (GPU).
    pub dispatches: u32,
    /// Longest single dispatch, s (GPU).
    pub longest_dispatch_s: f64,
    /// Compiling the run's flight pipeline, s (GPU; 0 when compiled before).
    pub compile_s: f64,
    /// Invocations of the flight kernel, of the last chunk (GPU).
    pub slots: u32,
    /// Most steps a dispatch may integrate on this adapter and run (GPU).
    pub steps_per_dispatch_cap: u32,
}

/// A backend that flies trajectories.
pub trait Engine {
    /// Short backend name written to `summary.json` (`"cpu"`, `"gpu"`).
    fn backend(&self) -> &'static str;
    /// Human-readable device description.
    fn adapter(&self) -> String;
    /// Flies all trajectories of `plan`, tracing the first `traces`;
    /// `progress` is called with the number of trajectories just finished.
    fn run(&self, plan: &Plan, traces: u32, progress: &(dyn Fn(u64) + Sync)) -> Result<RunOutput>;
}
