//! skysail: Monte Carlo mission analysis for sail-equipped aerostats.
//!
//! The pipeline, one module per stage, data flowing one way:
//! `scenario` (TOML -> validated run) -> `model` (physics and the step
//! loop) -> `engine` (backends that fly trajectories) -> `stats` ->
//! `report` (files); `study` runs sweeps of cases through the same
//! pipeline. `commands` strings them together for the CLI.

pub mod cli;
pub mod commands;
pub mod engine;
pub mod error;
pub mod input;
pub mod model;
pub mod optimize;
pub mod report;
pub mod scenario;
pub mod stats;
pub mod study;
pub mod summary;
