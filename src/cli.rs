//! Command-line flags. Only this module knows about clap: it declares the
//! flags, and the commands take its `Args` structs as they are (the flags
//! every flying command shares, `FlyFlags`, are declared once and
//! flattened into each).

use clap::{Args, Parser, Subcommand, ValueEnum};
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

/// One engine of `bench --compare`: a backend and, for the GPU, its table
/// path (`gpu:storage`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct EngineChoice {
    pub backend: Backend,
    pub table: Option<GpuTable>,
}

impl std::str::FromStr for EngineChoice {
    type Err = String;

    fn from_str(s: &str) -> Result<Self, String> {
        let (b, t) = match s.split_once(':') {
            Some((b, t)) => (b, Some(t)),
            None => (s, None),
        };
        let backend = Backend::from_str(b, false)?;
        let table = t
            .map(|t| GpuTable::from_str(t, false))
            .transpose()
            .map_err(|_| {
                format!("'{s}': the table path after ':' is one of texels, storage, filtered")
            })?;
        if table.is_some() && backend != Backend::Gpu {
            return Err(format!("'{s}': a table path is for the gpu backend only"));
        }
        Ok(Self { backend, table })
    }
}

/// How the GPU kernel reads the table (`engine::gpu::TableRead`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum GpuTable {
    /// Eight exact texel loads from a texture (the default).
    Texels,
    /// The same eight cells from a storage buffer.
    Storage,
    /// One hardware-filtered sample (less accurate).
    Filtered,
}

impl From<GpuTable> for crate::engine::gpu::TableRead {
    fn from(t: GpuTable) -> Self {
        match t {
            GpuTable::Texels => Self::Texels,
            GpuTable::Storage => Self::Storage,
            GpuTable::Filtered => Self::Filtered,
        }
    }
}

#[derive(Clone, Copy, Debug, PartialEq, Eq, ValueEnum)]
pub enum Backend {
    /// A hardware GPU when there is one, else the CPU.
    Auto,
    /// Any GPU adapter, software ones (Mesa's llvmpipe) included.
    Gpu,
    /// The rayon CPU engine, trajectories in SIMD lanes.
    Cpu,
    /// The rayon CPU engine, trajectories one by one: the scalar reference
    /// (the same bits as `cpu`, slower).
    CpuScalar,
}

/// The flags of every command that flies trajectories and writes them:
/// the engine and its threads, what it prints, the memory it may use, its
/// gates and where its summary goes. Flattened into `run` and `sweep`.
#[derive(Args, Clone, Debug)]
pub struct FlyFlags {
    /// Engine: a hardware GPU when there is one (auto), any GPU adapter, or the CPU.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Worker threads of the CPU engine (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// No progress bar and no summary on stdout.
    #[arg(long)]
    pub quiet: bool,
    /// Memory a run (a study's case) may need, GiB; one estimated above it
    /// is refused before flying (default: half the machine's memory, and at
    /// most what the address-space and cgroup limits leave).
    #[arg(long, value_name = "GIB")]
    pub max_memory_gib: Option<f64>,
    /// A gate on the summary, for example 'success.ci95.lo >= 0.9' or
    /// 'energy_j.p50 <= 150 kJ' (repeatable; added to the file's [require];
    /// in a study on every case, or on one with 'case:NAME:' in front); a
    /// failing gate makes the exit status 1 (docs/ci.md).
    #[arg(long, value_name = "EXPR")]
    pub require: Vec<String>,
    /// Append the summary.md to this file (for example the file named by
    /// GITHUB_STEP_SUMMARY).
    #[arg(long, value_name = "FILE")]
    pub summary_to: Option<PathBuf>,
}

/// `skysail run`.
#[derive(Args, Clone, Debug)]
pub struct RunArgs {
    /// Scenario file (TOML).
    pub scenario: PathBuf,
    /// Number of trajectories (overrides monte_carlo.trajectories).
    #[arg(long)]
    pub trajectories: Option<u32>,
    /// Random seed (overrides monte_carlo.seed).
    #[arg(long)]
    pub seed: Option<u64>,
    /// Output directory (default: output.dir, else reports/<scenario name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fly: FlyFlags,
    /// Trace the first K trajectories (overrides output.traces).
    #[arg(long)]
    pub trace: Option<u32>,
    /// Working precision of the step loop.
    #[arg(long, value_enum, default_value_t = PrecisionFlag::F32)]
    pub precision: PrecisionFlag,
    /// GPU only: how the kernel reads the aerodynamic table (texels:
    /// exact loads from a texture, the default; storage: the same from a
    /// storage buffer; filtered: one hardware-filtered sample, faster on
    /// some GPUs, less accurate; docs/performance.md).
    #[arg(long, value_enum, value_name = "PATH")]
    pub gpu_table: Option<GpuTable>,
    /// Write the data files only, no figures or page.
    #[arg(long)]
    pub no_report: bool,
    /// Fly only these trajectory ids (comma-separated), each with its own
    /// random streams, so it is the same trajectory as in the full run;
    /// writes a trace of each (CPU engine; default output
    /// reports/<name>-replay/).
    #[arg(long, value_delimiter = ',', value_name = "ID[,ID...]")]
    pub only: Option<Vec<u32>>,
    /// Fly only shard I of N (0 <= I < N): a contiguous block of the run's
    /// trajectory ids, each with its own random streams; `skysail merge`
    /// joins the shards into the whole run (docs/scale-out.md).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
    /// Fly in batches until this target holds, for example
    /// 'success.ci95.half <= 0.01' (the gate grammar, docs/ci.md;
    /// repeatable: until every one holds); the first batch is the run's
    /// trajectory count, and the result equals a run of the final count.
    #[arg(long, value_name = "EXPR")]
    pub until: Vec<String>,
    /// With --until: most trajectories to fly; a target still open there is
    /// reported as open.
    #[arg(long, value_name = "N", default_value_t = DEFAULT_UNTIL_CAP, requires = "until")]
    pub max_trajectories: u32,
}

/// Default cap of a run flown with `--until`.
pub const DEFAULT_UNTIL_CAP: u32 = 100_000;

/// `skysail sweep`.
#[derive(Args, Clone, Debug)]
pub struct SweepArgs {
    /// Study file (TOML, docs/study.md).
    pub study: PathBuf,
    /// Trajectories per case (overrides the study's and the base scenario's).
    #[arg(long)]
    pub trajectories: Option<u32>,
    /// Output directory (default: reports/studies/<study name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fly: FlyFlags,
    /// Fly only this case (its name, or its index from 0) into its folder and stop: one
    /// job-array task per case; a later sweep without --case reuses it (docs/scale-out.md).
    #[arg(long, value_name = "CASE")]
    pub case: Option<String>,
    /// With --case: fly only shard I of N of the case; a later sweep merges the case's
    /// shards once all are there.
    #[arg(long, value_name = "I/N", requires = "case")]
    pub shard: Option<String>,
}

/// `skysail optimize`.
#[derive(Args, Clone, Debug)]
pub struct OptimizeArgs {
    /// Optimisation file (TOML, docs/optimize.md).
    pub file: PathBuf,
    /// Output directory (default: reports/optimize/<name>/).
    #[arg(long)]
    pub out: Option<PathBuf>,
    #[command(flatten)]
    pub fly: FlyFlags,
    /// List the evaluations the search needs next that are not flown yet, a folder name a
    /// line, and stop: the tasks of one job-array step (docs/optimize.md).
    #[arg(long, conflicts_with = "evaluation")]
    pub pending: bool,
    /// Fly only this pending evaluation (a name `--pending` lists) into its folder and stop;
    /// a later `skysail optimize` reuses it.
    #[arg(long, value_name = "FOLDER")]
    pub evaluation: Option<String>,
    /// With --evaluation: fly only shard I of N of it; a later `skysail optimize` merges the
    /// shards once all are there.
    #[arg(long, value_name = "I/N", requires = "evaluation")]
    pub shard: Option<String>,
}

/// `skysail bench`.
#[derive(Args, Clone, Debug)]
pub struct BenchArgs {
    /// Scenario file (default: scenarios/crop-survey.toml).
    pub scenario: Option<PathBuf>,
    /// Engine: a hardware GPU when there is one (auto), any GPU adapter, or the CPU.
    #[arg(long, value_enum, default_value_t = Backend::Auto)]
    pub backend: Backend,
    /// Number of trajectories (overrides monte_carlo.trajectories).
    #[arg(long)]
    pub trajectories: Option<u32>,
    /// Worker threads of the CPU engine (default: one per core).
    #[arg(long)]
    pub threads: Option<usize>,
    /// Print one JSON object instead of text.
    #[arg(long)]
    pub json: bool,
    /// GPU only: how the kernel reads the table (texels, storage,
    /// filtered; `skysail run --help`).
    #[arg(long, value_enum, value_name = "PATH")]
    pub gpu_table: Option<GpuTable>,
    /// Fly the mission once in calm air and print its electrical energy
    /// against the physical floor (drag along the legs, speed-ups of the
    /// turns).
    #[arg(long)]
    pub calm: bool,
    /// Time the integration step alone (RK4 with its table lookups and
    /// the tether) in the scalar model and in its lane version (8 x f32),
    /// on one thread, and print both rates.
    #[arg(long)]
    pub kernel: bool,
    /// Fly the scenario on each of these engines in turn, `rounds`
    /// times (interleaved), and print each one's rate against the first
    /// (e.g. `cpu-scalar,cpu,gpu`; `gpu:storage` names the GPU's table
    /// path, as --gpu-table does).
    #[arg(long, value_delimiter = ',', value_name = "ENGINES")]
    pub compare: Vec<EngineChoice>,
    /// Rounds of `--compare`.
    #[arg(long, default_value_t = 1)]
    pub rounds: u32,
    /// Replication study of the 90 % wind limit's 95 % interval: fly N
    /// disjoint batches of each `--batch` size (one pool of N times the
    /// largest batch, each batch its own trajectory ids, so its own random
    /// numbers) and count how often a batch's interval holds the whole
    /// pool's limit.
    #[arg(long, value_name = "N")]
    pub coverage: Option<u32>,
    /// With --coverage: trajectories per batch.
    #[arg(
        long,
        value_delimiter = ',',
        default_value = "400,1000",
        value_name = "SIZES",
        requires = "coverage"
    )]
    pub batch: Vec<u32>,
}

#[derive(Subcommand, Debug)]
pub enum Command {
    /// Fly a scenario's Monte Carlo trajectories and write the statistics.
    #[command(
        after_help = "Writes trajectories.csv, summary.json, traces/, tracks.csv, scenario.toml (as run, with the\n\
        effective seed and trajectory count), the SVG figures and index.html (docs/outputs.md).\n\n\
        Examples:\n  \
        skysail run scenarios/crop-survey.toml\n  \
        skysail run scenarios/crop-survey.toml --trajectories 20000 --backend cpu --out reports/big\n  \
        skysail run reports/crop-survey/scenario.toml --only 134,987 --out replay"
    )]
    Run(RunArgs),
    /// Join the shards of a run (`skysail run --shard I/N`) into the whole run.
    #[command(
        after_help = "Checks that the shards belong to one run (scenario, seed, version, engine) and that none is
        missing or repeated, then writes trajectories.csv and summary.json as the unsharded run would, and
        its report (docs/scale-out.md).

        Example:
  skysail merge reports/crop-survey reports/crop-survey-shard-0-of-3 reports/crop-survey-shard-1-of-3 \\\n            reports/crop-survey-shard-2-of-3"
    )]
    Merge {
        /// Output folder of the merged run.
        out: PathBuf,
        /// The shards' folders, in any order.
        #[arg(required = true)]
        shards: Vec<PathBuf>,
        /// Skip the report (figures and index.html).
        #[arg(long)]
        no_report: bool,
        /// Print only errors.
        #[arg(long)]
        quiet: bool,
        /// A gate on the merged run's summary (repeatable; added to the scenario's [require]).
        #[arg(long, value_name = "EXPR")]
        require: Vec<String>,
    },
    /// List the GPU adapters wgpu finds, with the limits that matter.
    #[command(after_help = "Example:\n  skysail devices")]
    Devices,
    /// Measure throughput: fly a scenario and print the time split.
    #[command(
        after_help = "Writes nothing; prints trajectory-steps per second and where the time went.\n\n\
        Examples:\n  \
        skysail bench --backend cpu\n  \
        skysail bench scenarios/bench/crop-survey-60s.toml --compare cpu-scalar,cpu,gpu --rounds 3\n  \
        skysail bench scenarios/bench/crop-survey-60s.toml --backend gpu --trajectories 100000 --json\n  \
        skysail bench --backend cpu --coverage 200 --batch 400,1000"
    )]
    Bench(BenchArgs),
    /// Run a study (a sweep of cases) and compare the cases.
    #[command(
        after_help = "Writes cases/<case>/ (a full run each), cases.csv, study.json and index.html;\n\
        cases finished earlier with the same settings are reused (docs/study.md).\n\n\
        Examples:\n  \
        skysail sweep scenarios/studies/sail-size.toml --backend cpu\n  \
        skysail sweep scenarios/studies/q-tradeoff.toml --trajectories 50 --out reports/q-quick"
    )]
    Sweep(SweepArgs),
    /// Find the design that maximises (or minimises) a summary key under constraints,
    /// with the Monte Carlo in the loop.
    #[command(
        after_help = "Writes evaluations/<design>/ (a run each), evaluations.csv, optimum.toml, optimum/\n\
        (the optimum's full run), summary.json, summary.md and index.html; evaluations finished\n\
        earlier with the same settings are reused (docs/optimize.md).\n\n\
        Examples:\n  \
        skysail optimize scenarios/studies/optimise-sails.toml --backend cpu\n  \
        skysail optimize scenarios/studies/optimise-tether.toml --pending"
    )]
    Optimize(OptimizeArgs),
    /// Compare two runs (or two study cases): B against A, paired where they share random numbers,
    /// path and climate.
    #[command(
        after_help = "Writes compare.json and summary.md (the verdict and every difference with its 95 %\n\
        interval) into --out (default reports/compare/<A>-vs-<B>/); prints the verdict (docs/outputs.md).\n\n\
        Examples:\n  \
        skysail compare reports/crop-survey reports/crop-survey-big-sails\n  \
        skysail compare reports/studies/sail-size/cases/c04-sail_scale=1.0-climate=moderate \\\n    \
        reports/studies/sail-size/cases/c06-sail_scale=1.5-climate=moderate"
    )]
    Compare {
        /// Folder of run A (a `skysail run` folder or a study's case folder).
        a: PathBuf,
        /// Folder of run B.
        b: PathBuf,
        /// Output folder (default reports/compare/<A>-vs-<B>/).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Compare runs of different missions (different paths), unpaired;
        /// without it such a comparison is refused.
        #[arg(long)]
        unpaired: bool,
        /// Print nothing but errors.
        #[arg(long)]
        quiet: bool,
    },
    /// Re-render the figures and index.html of a finished run from its files.
    #[command(after_help = "Example:\n  skysail report reports/crop-survey")]
    Report {
        /// Output directory of a `skysail run`.
        dir: PathBuf,
    },
    /// Show, export, check or plot aerodynamic tables.
    #[command(after_help = "Examples:\n  \
        skysail table show scenarios/crop-survey.toml\n  \
        skysail table export --out table.csv\n  \
        skysail table check table.csv\n  \
        skysail table plot --out table.svg")]
    Table {
        #[command(subcommand)]
        action: TableAction,
    },
    /// Sample a scenario's wind, or fit a measured record.
    #[command(after_help = "Examples:\n  \
        skysail wind sample scenarios/crop-survey.toml --trajectories 5 --stride 20 --out wind.csv\n  \
        skysail wind fit scenarios/climates/synthetic-farm-2025.csv --months 4-9 --hours 6-18")]
    Wind {
        #[command(subcommand)]
        action: WindAction,
    },
}

#[derive(Subcommand, Debug)]
pub enum WindAction {
    /// Write sampled wind histories to CSV, exactly as the engines see them.
    #[command(
        after_help = "Writes t_s, trajectory, wind_east_mps, wind_north_mps, speed_mps, from_deg per sample.\n\n\
        Example:\n  skysail wind sample scenarios/crop-survey.toml --trajectories 5 --stride 20 --out wind.csv"
    )]
    Sample {
        /// Scenario file (TOML) whose climate is sampled.
        scenario: PathBuf,
        /// Number of trajectories to sample (ids 0 to N-1).
        #[arg(long, default_value_t = 10)]
        trajectories: u32,
        /// Output CSV file.
        #[arg(long)]
        out: PathBuf,
        /// Write every K-th step.
        #[arg(long, default_value_t = 1)]
        stride: u32,
        /// Random seed (overrides monte_carlo.seed).
        #[arg(long)]
        seed: Option<u64>,
    },
    /// Fit a measured record: calm fraction, Weibull by maximum likelihood,
    /// 12 sectors; prints the equivalent parametric climate as TOML.
    #[command(
        after_help = "Prints the record's statistics and the parametric climate block (or, with --json,\n\
        the statistics as JSON: k, c, calm_frac, mean_mps, sectors, ...); --out writes the block to a file.\n\n\
        Example:\n  skysail wind fit scenarios/climates/synthetic-farm-2025.csv --months 4-9 --hours 6-18 --out fitted.toml"
    )]
    Fit(FitArgs),
}

/// Options of `skysail wind fit`.
#[derive(clap::Args, Debug)]
pub struct FitArgs {
    /// The record: CSV (time_s or time, speed_mps, from_deg) or EPW.
    pub file: PathBuf,
    /// Record format: csv or epw (default: .epw files are EPW, others CSV).
    #[arg(long)]
    pub format: Option<String>,
    /// Measurement height of the record, m.
    #[arg(long, default_value_t = 10.0)]
    pub height: f64,
    /// Flight altitude the parametric block is for, m.
    #[arg(long, default_value_t = 100.0)]
    pub altitude: f64,
    /// Log-law roughness length, m (default 0.03, open farmland).
    #[arg(long, conflicts_with = "shear_exponent")]
    pub roughness: Option<f64>,
    /// Power-law shear exponent, instead of the log law.
    #[arg(long)]
    pub shear_exponent: Option<f64>,
    /// Months to fit (local clock), e.g. 4-9 or 1,2,12.
    #[arg(long)]
    pub months: Option<String>,
    /// Hours of day to fit (local clock, start hours 0-23), e.g. 6-18.
    #[arg(long)]
    pub hours: Option<String>,
    /// Speed below which a sample is calm, m/s.
    #[arg(long, default_value_t = 0.5)]
    pub calm_below: f64,
    /// Local time of time_s = 0, for a CSV with time_s.
    #[arg(long)]
    pub record_start: Option<String>,
    /// TOML table the block is written under (wind, or axis.options.NAME for a study).
    #[arg(long, default_value = "wind")]
    pub under: String,
    /// Print the statistics as JSON instead of text.
    #[arg(long)]
    pub json: bool,
    /// Write the parametric climate block to this file.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

#[derive(Subcommand, Debug)]
pub enum TableAction {
    /// Print the table of a scenario's design (or of the default design).
    #[command(after_help = "Example:\n  skysail table show scenarios/crop-survey.toml")]
    Show {
        /// Scenario file whose design's table is shown (default: the built-in default scenario).
        scenario: Option<PathBuf>,
    },
    /// Write the table of a scenario's design (or of the default design) as CSV, in any declared form.
    #[command(
        after_help = "Writes the engine's table (wind-axis forces, moments about G) by default; the options write it as a\n\
        CFD campaign would: body axes, coefficients, moments about a point of the hull axis, at chosen breakpoints.\n\n\
        Examples:\n  skysail table export scenarios/crop-survey.toml --out table.csv\n  \
        skysail table export --out campaign.csv --force-axes body --values coefficients --reference-area-m2 36 \\\n    \
        --reference-length-m 12 --moment-reference-from-nose-m 0 --beta-deg=-30,-10,0,10,30 --gamma-deg=-15,0,15 --speed-mps 2.5,5,10"
    )]
    Export(ExportArgs),
    /// Validate a table file and summarise it, with the error of its resampling onto the engine's grid.
    #[command(
        after_help = "Example:\n  skysail table check scenarios/cfd-example/campaign.csv --scenario scenarios/cfd-example/scenario.toml"
    )]
    Check(CheckArgs),
    /// Draw the table of a scenario's design (or of the default design) as SVG.
    #[command(
        after_help = "Example:\n  skysail table plot scenarios/crop-survey.toml --out table.svg"
    )]
    Plot {
        /// Scenario file whose design's table is drawn (default: the built-in default scenario).
        scenario: Option<PathBuf>,
        /// Output SVG file.
        #[arg(long)]
        out: PathBuf,
    },
}

/// Options of `skysail table export`.
#[derive(clap::Args, Debug)]
pub struct ExportArgs {
    /// Scenario file whose design's table is written (default: the built-in default scenario).
    pub scenario: Option<PathBuf>,
    /// Output CSV file (docs/table-format.md).
    #[arg(long)]
    pub out: PathBuf,
    /// Force axes: wind (P1, P2) or body (Fx towards the nose, Fy to its left).
    #[arg(long, default_value = "wind")]
    pub force_axes: String,
    /// Values: dimensional (N, N m) or coefficients (with the reference area and length).
    #[arg(long, default_value = "dimensional")]
    pub values: String,
    /// Reference area of coefficients, m^2.
    #[arg(long)]
    pub reference_area_m2: Option<f64>,
    /// Reference length of the moment coefficient, m.
    #[arg(long)]
    pub reference_length_m: Option<f64>,
    /// Write moments about this point of the hull axis (m aft of the nose) instead of G.
    #[arg(long)]
    pub moment_reference_from_nose_m: Option<f64>,
    /// Hull-angle breakpoints, deg, comma-separated (default: the table's grid).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub beta_deg: Vec<f64>,
    /// Sail-angle breakpoints, deg, comma-separated (default: the table's grid).
    #[arg(long, value_delimiter = ',', allow_hyphen_values = true)]
    pub gamma_deg: Vec<f64>,
    /// Speed breakpoints, m/s, comma-separated (default: the table's grid).
    #[arg(long, value_delimiter = ',')]
    pub speed_mps: Vec<f64>,
}

/// Options of `skysail table check`.
#[derive(clap::Args, Debug)]
pub struct CheckArgs {
    /// Table CSV file (docs/table-format.md).
    pub file: PathBuf,
    /// Scenario whose design (G, for moments about another point; the model, for filling) is used
    /// (default: the built-in default scenario).
    #[arg(long)]
    pub scenario: Option<PathBuf>,
    /// Hull-angle step of the resampled grid, deg (default: chosen).
    #[arg(long)]
    pub beta_step_deg: Option<f64>,
    /// Sail-angle step of the resampled grid, deg (default: chosen).
    #[arg(long)]
    pub gamma_step_deg: Option<f64>,
    /// Speed step of the resampled grid, m/s (default: chosen).
    #[arg(long)]
    pub speed_step_mps: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use clap::CommandFactory;

    fn check(cmd: &clap::Command, path: &str) {
        let subs: Vec<&clap::Command> = cmd.get_subcommands().collect();
        if subs.is_empty() || !path.is_empty() {
            if subs.is_empty() {
                let after = cmd
                    .get_after_help()
                    .map(|h| h.to_string())
                    .unwrap_or_default();
                assert!(after.contains("Example"), "`{path}` --help has no example");
            }
            for arg in cmd.get_arguments() {
                let id = arg.get_id().as_str();
                if id == "help" || id == "version" {
                    continue;
                }
                assert!(
                    arg.get_help()
                        .is_some_and(|h| !h.to_string().trim().is_empty()),
                    "`{path}`: `{id}` has no help text"
                );
            }
        }
        for sub in subs {
            check(sub, format!("{path} {}", sub.get_name()).trim());
        }
    }

    #[test]
    fn every_option_is_documented_and_every_command_has_an_example() {
        let cmd = Cli::command();
        cmd.clone().debug_assert();
        check(&cmd, "");
    }
}
