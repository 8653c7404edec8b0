//! Wind: climates, per-trajectory draws and the per-step generator.
//!
//! `climate` draws what is constant over a trajectory (in f64, on the CPU,
//! for every backend); `generator` advances the wind one integration step at
//! a time from counter-based random numbers (`philox`). The generator is the
//! twin of `shaders/wind.wgsl`.

pub mod climate;
pub mod generator;
pub mod philox;

pub use climate::{
    Climate, Direction, Drift, Gusts, MeanSpeed, Sigma, TrajectoryWind, Turbulence, Uncertainty,
};
pub use generator::{WindParams, WindState};
