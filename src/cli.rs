//! Command-line flags. Only this module knows about clap; it turns flags
//! into calls of [`crate::commands`].

use clap::{Parser, Subcommand, ValueEnum};
use std::path::PathBuf;

#[derive(Parser, Debug)]
#[command(
    name = "skysail",
    version,
    about = "Monte Carlo mission analyser for sail-equipped aerostats"
)]
pub struct Cli {
    #[command(subcommand)]
    pub command: Command,
}

/// Working precision of the step loop.
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum PrecisionFlag {
    /// Single precision, as on the GPU (default).
    F32,
    /// Double precision, the reference that quantifies the f32 error.
    F64,
}

impl From<PrecisionFlag> for crate::engine::Precision {
    fn from(p: PrecisionFlag) -> Self {
        match p {
            PrecisionFlag::F32 => Self::F32,
            PrecisionFlag::F64 => Self::F64,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// A hardware GPU when there is one, else the CPU.
    Auto,
    /// Any GPU adapter, software ones (Mesa's llvmpipe) included.
    Gpu,
    /// The rayon CPU engine.
    Cpu,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Fly a scenario's Monte Carlo trajectories and write the statistics.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Number of trajectories (overrides monte_carlo.trajectories).
        #[arg(long)]
        trajectories: Option<u32>,
        /// Random seed (overrides monte_carlo.seed).
        #[arg(long)]
        seed: Option<u64>,
        /// Output directory (default: output.dir, else reports/<scenario name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
        /// Worker threads of the CPU engine (default: one per core).
        #[arg(long)]
        threads: Option<usize>,
        /// Trace the first K trajectories (overrides output.traces).
        #[arg(long)]
        trace: Option<u32>,
        /// Working precision of the step loop.
        #[arg(long, value_enum, default_value_t = PrecisionFlag::F32)]
        precision: PrecisionFlag,
        /// No progress bar and no summary on stdout.
        #[arg(long)]
        quiet: bool,
        /// GPU only: read the table through a hardware-filtering sampler
        /// (faster on some GPUs, less accurate; docs/performance.md).
        #[arg(long)]
        filtered_table: bool,
        /// Write the data files only, no figures or page.
        #[arg(long)]
        no_report: bool,
        /// Fly only these trajectory ids (comma-separated), each with its own
        /// random streams, so it is the same trajectory as in the full run;
        /// writes a trace of each (CPU engine; default output
        /// reports/<name>-replay/).
        #[arg(long, value_delimiter = ',', value_name = "ID[,ID...]")]
        only: Option<Vec<u32>>,
    },
    /// List the GPU adapters wgpu finds, with the limits that matter.
    Devices,
    /// Measure throughput: fly a scenario and print the time split.
    Bench {
        /// Scenario file (default: scenarios/crop-survey.toml).
        scenario: Option<PathBuf>,
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
        #[arg(long)]
        trajectories: Option<u32>,
        #[arg(long)]
        threads: Option<usize>,
        /// Print one JSON object instead of text.
        #[arg(long)]
        json: bool,
        /// GPU only: read the table through a hardware-filtering sampler.
        #[arg(long)]
        filtered_table: bool,
    },
    /// Run a study (a sweep of cases) and compare the cases.
    Sweep {
        /// Study file (TOML).
        study: PathBuf,
        #[arg(long)]
        trajectories: Option<u32>,
        #[arg(long, value_enum, default_value_t = Backend::Auto)]
        backend: Backend,
        #[arg(long)]
        threads: Option<usize>,
        /// Output directory (default: reports/studies/<study name>/).
        #[arg(long)]
        out: Option<PathBuf>,
        #[arg(long)]
        quiet: bool,
    },
    /// Re-render the figures and index.html of a finished run from its files.
    Report {
        /// Output directory of a `skysail run`.
        dir: PathBuf,
    },
    /// Show, export or check aerodynamic tables.
    Table {
        #[command(subcommand)]
        action: TableAction,
    },
    /// Write sampled wind histories to CSV.
    Wind {
        scenario: PathBuf,
        #[arg(long, default_value_t = 10)]
        trajectories: u32,
        #[arg(long)]
        out: PathBuf,
        /// Write every K-th step.
        #[arg(long, default_value_t = 1)]
        stride: u32,
        #[arg(long)]
        seed: Option<u64>,
    },
}

#[derive(Subcommand, Debug)]
pub enum TableAction {
    /// Print the table of a scenario's design (or of the default design).
    Show { scenario: Option<PathBuf> },
    /// Write the table of a scenario's design (or of the default design) as CSV.
    Export {
        scenario: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
    /// Validate a table file and summarise it.
    Check { file: PathBuf },
    /// Draw the table of a scenario's design (or of the default design) as SVG.
    Plot {
        scenario: Option<PathBuf>,
        #[arg(long)]
        out: PathBuf,
    },
}
