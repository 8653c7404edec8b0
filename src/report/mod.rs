//! Run outputs: `trajectories.csv`, `summary.json` and traces, written atomically.

pub mod csv;
pub mod files;
pub mod summary;

use crate::engine::RunOutput;
use crate::error::Result;
pub use files::write_atomic;
use std::path::Path;
pub use summary::{Metrics, Summary};

/// Writes the data files of a finished run into `dir`; `summary.json` last.
pub fn write_run(dir: &Path, out: &RunOutput, summary: &Summary) -> Result<()> {
    for (id, rows) in &out.traces {
        write_atomic(
            &dir.join("traces").join(format!("trace-{id}.csv")),
            csv::trace(rows).as_bytes(),
        )?;
    }
    write_atomic(
        &dir.join("trajectories.csv"),
        csv::trajectories(&out.results).as_bytes(),
    )?;
    let json = serde_json::to_string_pretty(summary).expect("summary serialises");
    write_atomic(&dir.join("summary.json"), json.as_bytes())
}
