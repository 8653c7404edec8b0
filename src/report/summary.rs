//! `summary.json`: what was run, how fast, and the statistics of every metric.

use crate::engine::RunOutput;
use crate::model::flight::FlightResult;
use crate::scenario::Run;
use crate::stats::Metric;
use serde::{Deserialize, Serialize};

/// Statistics of each metric column of `trajectories.csv` (non-diverged trajectories).
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
pub struct Metrics {
    pub energy_j: Metric,
    pub work_j: Metric,
    pub cost: Metric,
    pub rms_cross_track_m: Metric,
    pub max_cross_track_m: Metric,
    pub time_in_corridor_frac: Metric,
    pub progress_frac: Metric,
    pub completed: Metric,
    pub mean_wind_speed_mps: Metric,
    pub mean_wind_from_deg: Metric,
    pub table_fallback_frac: Metric,
}

impl Metrics {
    pub fn of(results: &[FlightResult]) -> Self {
        let ok: Vec<&FlightResult> = results.iter().filter(|r| !r.diverged).collect();
        let m = |f: fn(&FlightResult) -> f64| Metric::of(ok.iter().map(|r| f(r)));
        Self {
            energy_j: m(|r| r.energy_j),
            work_j: m(|r| r.work_j),
            cost: m(|r| r.cost),
            rms_cross_track_m: m(|r| r.rms_cross_track_m),
            max_cross_track_m: m(|r| r.max_cross_track_m),
            time_in_corridor_frac: m(|r| r.time_in_corridor_frac),
            progress_frac: m(|r| r.progress_frac),
            completed: m(|r| r.completed as u8 as f64),
            mean_wind_speed_mps: m(|r| r.mean_wind_speed_mps),
            mean_wind_from_deg: m(|r| r.mean_wind_from_deg),
            table_fallback_frac: m(|r| r.table_fallback_frac),
        }
    }

    /// (name, metric) pairs in column order.
    pub fn named(&self) -> [(&'static str, &Metric); 11] {
        [
            ("energy_j", &self.energy_j),
            ("work_j", &self.work_j),
            ("cost", &self.cost),
            ("rms_cross_track_m", &self.rms_cross_track_m),
            ("max_cross_track_m", &self.max_cross_track_m),
            ("time_in_corridor_frac", &self.time_in_corridor_frac),
            ("progress_frac", &self.progress_frac),
            ("completed", &self.completed),
            ("mean_wind_speed_mps", &self.mean_wind_speed_mps),
            ("mean_wind_from_deg", &self.mean_wind_from_deg),
            ("table_fallback_frac", &self.table_fallback_frac),
        ]
    }
}

/// The climate's mean-speed distribution, for the report's overlay.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case")]
pub enum SpeedDistribution {
    Fixed { speed_mps: f64 },
    Weibull { k: f64, c_mps: f64 },
}

/// The contents of `summary.json`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Summary {
    pub scenario: String,
    pub description: String,
    pub skysail_version: String,
    pub backend: String,
    pub adapter: String,
    pub precision: String,
    pub trajectories: u32,
    pub seed: u64,
    pub steps_per_trajectory: u32,
    pub step_s: f64,
    /// Steps actually integrated (trajectories stop when they complete or diverge).
    pub integrated_steps: u64,
    pub wall_s: f64,
    pub throughput_traj_steps_per_s: f64,
    pub air_density_kg_m3: f64,
    pub control_mode: String,
    pub q: f64,
    pub table_source: String,
    pub table_filled_cell_frac: f64,
    pub completed: usize,
    pub diverged: usize,
    /// Planned path (waypoints, m) and corridor half-width (m), for the figures.
    pub path_m: Vec<[f64; 2]>,
    pub corridor_half_width_m: f64,
    pub wind_speed: SpeedDistribution,
    /// The command that produced the run, and the skysail commit when known.
    pub command_line: String,
    pub git_commit: Option<String>,
    pub metrics: Metrics,
}

impl Summary {
    pub fn new(run: &Run, out: &RunOutput, wall_s: f64) -> Self {
        let plan = &run.plan;
        let integrated: u64 = out
            .results
            .iter()
            .map(|r| (r.flight_time_s / plan.mission.step_s).round() as u64)
            .sum();
        let source = match &plan.table.source {
            crate::model::aero::Source::Builtin => "builtin".to_string(),
            crate::model::aero::Source::Imported { path, policy } => format!("{path} ({policy})"),
        };
        Self {
            scenario: run.name.clone(),
            description: run.description.clone(),
            skysail_version: env!("CARGO_PKG_VERSION").to_string(),
            backend: out.backend.clone(),
            adapter: out.adapter.clone(),
            precision: out.precision.name().to_string(),
            trajectories: plan.trajectories,
            seed: plan.seed,
            steps_per_trajectory: plan.steps(),
            step_s: plan.mission.step_s,
            integrated_steps: integrated,
            wall_s,
            throughput_traj_steps_per_s: integrated as f64 / wall_s.max(1e-9),
            air_density_kg_m3: plan.rho_kg_m3,
            control_mode: plan.gains.mode.name().to_string(),
            q: plan.gains.q,
            table_source: source,
            table_filled_cell_frac: plan.table.filled_fraction(),
            completed: out.results.iter().filter(|r| r.completed).count(),
            diverged: out.results.iter().filter(|r| r.diverged).count(),
            path_m: plan.path.waypoints.clone(),
            corridor_half_width_m: plan.path.corridor_half_width_m,
            wind_speed: match plan.climate.speed {
                crate::model::wind::MeanSpeed::Fixed(u) => {
                    SpeedDistribution::Fixed { speed_mps: u }
                }
                crate::model::wind::MeanSpeed::Weibull { k, c_mps } => {
                    SpeedDistribution::Weibull { k, c_mps }
                }
            },
            command_line: std::env::args().collect::<Vec<_>>().join(" "),
            git_commit: option_env!("SKYSAIL_GIT_COMMIT")
                .filter(|c| !c.is_empty())
                .map(String::from),
            metrics: Metrics::of(&out.results),
        }
    }
}
