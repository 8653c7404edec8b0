//! From scenario file to a typed, validated run.
//!
//! Every numeric field is checked against its valid range here, and an
//! error names the file, the field, the value and the range. Below this
//! layer nothing knows about TOML.

mod aerostat;
mod mission;
mod tether;
mod wind;

use super::file::*;
use crate::error::{Error, Result};
use crate::model::aero::{self, GridSpec, OutOfRange, TableSpec};
use crate::model::control::{Gains, Mode};
use crate::model::design::{Design, Engines, Fins, Hull, Sails};
use crate::model::path::{Path, Survey};
use crate::model::tether::{Anchor, Tether};
use crate::model::wind::measured::{
    Measured, Shear, Window, DEFAULT_ROUGHNESS_M, MAX_HEIGHT_M, ROUGHNESS_RANGE_M,
    SHEAR_EXPONENT_RANGE,
};
use crate::model::wind::record::{Format, ReadOptions};
use crate::model::wind::{
    Climate, Direction, Drift, Gusts, MeanSpeed, Sigma, Turbulence, Uncertainty,
};
use crate::model::Mission;
pub use aerostat::design;
use aerostat::table_spec;
use mission::{gains, mission, path};
pub use tether::{check_tether, tether, vertical, TETHER_MAX_OMEGA_DT};
use wind::climate;
pub use wind::{IEC_CATEGORIES, IEC_CLASSES, RECORD_HEIGHT_DEFAULT_M};

/// Checks fields of one file.
pub struct Check<'a> {
    pub file: &'a str,
}

impl Check<'_> {
    pub fn fail(
        &self,
        field: &str,
        value: impl std::fmt::Display,
        valid: impl Into<String>,
    ) -> Error {
        Error::Field {
            file: self.file.to_string(),
            field: field.to_string(),
            value: value.to_string(),
            valid: valid.into(),
        }
    }
    /// `lo <= v <= hi` (or `lo < v` when `open_lo`), finite.
    pub fn range(
        &self,
        field: &str,
        v: f64,
        lo: f64,
        hi: f64,
        open_lo: bool,
        unit: &str,
    ) -> Result<f64> {
        let ok = v.is_finite() && (if open_lo { v > lo } else { v >= lo }) && v <= hi;
        if ok {
            Ok(v)
        } else {
            let l = if open_lo { "(" } else { "[" };
            Err(self.fail(
                field,
                v,
                format!("must be in {l}{lo}, {hi}] {unit}")
                    .trim_end()
                    .to_string(),
            ))
        }
    }
    /// A strictly positive quantity with a documented physical lower bound:
    /// `lo <= v <= hi` (values like 1e-30 are refused, not just 0).
    pub fn positive(&self, field: &str, v: f64, lo: f64, hi: f64, unit: &str) -> Result<f64> {
        self.range(field, v, lo, hi, false, unit)
    }
}

/// The scenario's model, before the table is built.
#[derive(Clone, Debug)]
pub struct Model {
    pub design: Design,
    pub tether: Option<Tether>,
    pub vertical: Option<crate::model::vertical::Vertical>,
    pub table: TableSpec,
    pub climate: Climate,
    pub uncertainty: Uncertainty,
    pub path: Path,
    pub gains: Gains,
    pub mission: Mission,
    pub trajectories: u32,
    pub seed: u64,
    pub traces: u32,
}

/// Most trajectories one run flies.
pub const MAX_TRAJECTORIES: u32 = 100_000_000;

/// Validates a parsed scenario file. `base_dir` resolves relative table paths.
pub fn model(c: &Check, f: &ScenarioFile, base_dir: &std::path::Path) -> Result<Model> {
    let design = design(c, &f.aerostat)?;
    let mc = &f.monte_carlo;
    if mc.trajectories == 0 || mc.trajectories > MAX_TRAJECTORIES {
        return Err(c.fail(
            "monte_carlo.trajectories",
            mc.trajectories,
            format!("must be in [1, {MAX_TRAJECTORIES}]"),
        ));
    }
    if f.output.traces > super::MAX_TRACES {
        return Err(c.fail(
            "output.traces",
            f.output.traces,
            format!("must be in [0, {}]", super::MAX_TRACES),
        ));
    }
    let mission = mission(c, &f.mission)?;
    let mut tether = tether(c, &f.tether, &design)?;
    Ok(Model {
        vertical: vertical(c, f, &design, &mut tether)?,
        tether,
        table: table_spec(c, &f.aero, base_dir)?,
        climate: climate(c, &f.wind, design.altitude_m, mission.duration_s, base_dir)?,
        uncertainty: Uncertainty {
            mass_sigma: c.range(
                "monte_carlo.mass_sigma_frac",
                mc.mass_sigma_frac,
                0.0,
                0.3,
                false,
                "",
            )?,
            drag_sigma: c.range(
                "monte_carlo.drag_sigma_frac",
                mc.drag_sigma_frac,
                0.0,
                0.3,
                false,
                "",
            )?,
        },
        path: path(c, &f.path)?,
        gains: gains(c, &f.control, &design)?,
        mission,
        trajectories: mc.trajectories,
        seed: mc.seed,
        traces: f.output.traces,
        design,
    })
}

/// Builds the table of a validated model.
pub fn table(c: &Check, m: &Model) -> Result<aero::AeroTable<f64>> {
    if let TableSpec::Builtin(grid) = &m.table {
        let cells = aero::builtin_cells(&m.design, grid);
        if cells > aero::MAX_TABLE_CELLS as f64 {
            return Err(c.fail(
                "aero.speed_step_mps, aero.beta_step_deg, aero.gamma_step_deg",
                format!(
                    "steps giving {cells:.3e} table cells ({:.3e} MiB in f64)",
                    cells * 32.0 / 1048576.0
                ),
                format!(
                    "the table may have at most {} cells (512 MiB); use coarser steps",
                    aero::MAX_TABLE_CELLS
                ),
            ));
        }
    }
    aero::build(&m.design, &m.table).map_err(|e| match e {
        // Name the scenario that referenced the table.
        Error::Table { file, message } => Error::Table {
            file: format!("{file} (the table of {}, aero.source)", c.file),
            message,
        },
        other => other,
    })
}
