//! What one trajectory gives: how it ended, its per-trajectory metrics
//! (the row of `trajectories.csv`), its trace rows, and the raw
//! accumulators both engine families deliver, turned into the metrics in
//! f64 by `summarize`.

use crate::model::real::V2;
use crate::model::wind::TrajectoryWind;
use crate::model::Plan;

/// How a trajectory ended.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Hash)]
pub enum Outcome {
    /// Reached the end of the path, with at least the mission's share of
    /// the path covered inside the corridor (`mission.min_corridor_coverage`).
    Completed,
    /// Still flying when the mission time ran out.
    #[default]
    TimedOut,
    /// Left the bounds (the path's box with a margin of its extent, at
    /// least 1 km): blown away by a wind the design could not hold against.
    BlownOff,
    /// The state became non-finite.
    Numerical,
    /// The tether's downward pull exceeded the aerostat's free lift: it
    /// cannot hold its altitude.
    PulledDown,
    /// Reached the end of the path but covered less of it inside the
    /// corridor than the mission asks: the survey has gaps to fly again.
    OffTrack,
}

impl Outcome {
    /// Every outcome, in the order reports list them.
    pub const ALL: [Outcome; 6] = [
        Self::Completed,
        Self::OffTrack,
        Self::TimedOut,
        Self::BlownOff,
        Self::Numerical,
        Self::PulledDown,
    ];
    /// The name written to `trajectories.csv` and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Completed => "completed",
            Self::TimedOut => "timed_out",
            Self::BlownOff => "blown_off",
            Self::Numerical => "numerical",
            Self::PulledDown => "pulled_down",
            Self::OffTrack => "off_track",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|o| o.name() == s)
    }
    /// Whether the trajectory was flown until it reached the path's end or
    /// its time ran out (its energy and time are then whole-mission figures).
    pub fn flown_to_end(self) -> bool {
        matches!(self, Self::Completed | Self::OffTrack | Self::TimedOut)
    }
    /// The name in running text: "off track" for `off_track`.
    pub fn words(self) -> String {
        self.name().replace('_', " ")
    }
    /// The names of every outcome, for messages: "completed, off_track, ...".
    pub fn names() -> String {
        Self::ALL.map(Self::name).join(", ")
    }
}

/// What held a failed mission back: the limit its last stall ran into
/// (`limit_of`).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub enum Limit {
    /// The engines at their thrust or slew limit over most of the stall:
    /// the push the mission needs is beyond them.
    Engines,
    /// The winch at the drum's end: the line too short for the path.
    Line,
    /// The buoyancy control at the end of its range, or the line's pull
    /// beyond the free lift (`pulled_down`).
    Lift,
    /// The sail at its angle limit over most of the stall in the mode that
    /// flies it alone (`sail`, engines off): the force the mission needs is
    /// beyond what the sail gives.
    Sail,
    /// None of these: stalled with thrust, line and lift to spare, the
    /// controller's own failure.
    None,
}

impl Limit {
    pub const ALL: [Limit; 5] = [
        Self::Engines,
        Self::Line,
        Self::Lift,
        Self::Sail,
        Self::None,
    ];
    /// The name written to `trajectories.csv` and `summary.json`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Engines => "engines",
            Self::Line => "line",
            Self::Lift => "lift",
            Self::Sail => "sail",
            Self::None => "none",
        }
    }
    pub fn parse(s: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|l| l.name() == s)
    }
}

/// A stall's window: steps flown since the mission last gained ground
/// (frozen once it is abandoned), and of those the steps under saturated
/// controls, with the winch at the drum's end, with the buoyancy control
/// at the end of its range, and with the sail at its angle limit in the
/// sail-only mode.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct StallWindow {
    pub steps: u32,
    pub saturated: u32,
    pub drum_end: u32,
    pub lift_bound: u32,
    pub sail_bound: u32,
}

/// The limit of a trajectory that did not reach its path's end: `lift` for
/// one pulled down, else the first of the line, the lift, the engines and
/// the sail (sail-only mode) held over more than half of its last stall,
/// else `none`. Completed and
/// off-track missions reached the end: none is named.
pub fn limit_of(outcome: Outcome, w: &StallWindow) -> Option<Limit> {
    let most = |n: u32| 2 * n as u64 > w.steps.max(1) as u64;
    match outcome {
        Outcome::Completed | Outcome::OffTrack => None,
        Outcome::PulledDown => Some(Limit::Lift),
        _ if most(w.drum_end) => Some(Limit::Line),
        _ if most(w.lift_bound) => Some(Limit::Lift),
        _ if most(w.saturated) => Some(Limit::Engines),
        _ if most(w.sail_bound) => Some(Limit::Sail),
        _ => Some(Limit::None),
    }
}

/// Per-trajectory outcome (the row of `trajectories.csv`).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct FlightResult {
    pub id: u32,
    /// Electrical energy of both engines (momentum theory), J.
    pub energy_j: f64,
    /// The paper's work term, integral of F . v, J (can be negative).
    pub work_j: f64,
    /// The paper's objective int e^2 dt + q int F . v dt, m^2 s.
    pub cost: f64,
    /// RMS over time of the path-based cross-track error, m.
    pub rms_cross_track_m: f64,
    /// Largest absolute path-based cross-track error, m.
    pub max_cross_track_m: f64,
    /// Fraction of steps that ended inside the corridor.
    pub time_in_corridor_frac: f64,
    /// Fraction of the path's length first reached inside the corridor.
    pub corridor_coverage_frac: f64,
    /// Furthest arc length reached along the path over its length.
    pub progress_frac: f64,
    pub outcome: Outcome,
    /// What held a mission that did not reach its end back (`limit_of`);
    /// `None` for completed and off-track missions.
    pub limit: Option<Limit>,
    /// Distance flown over the ground, m.
    pub distance_flown_m: f64,
    /// Electrical energy per kilometre flown over the ground, J/km.
    pub energy_per_km_j: f64,
    pub mean_wind_speed_mps: f64,
    pub mean_wind_from_deg: f64,
    pub table_fallback_frac: f64,
    /// Fraction of the flight time under controls limited by the engines'
    /// thrust or slew limits.
    pub saturated_frac: f64,
    /// Time flown until the trajectory ended (any outcome), s.
    pub flight_time_s: f64,
    pub mass_scale: f64,
    pub drag_scale: f64,
    /// Measured climate: where in the record the trajectory started.
    pub start: Option<RecordStartInfo>,
    /// Tethered flight: the line's loads and the winch's energy.
    pub tether: Option<TetherResult>,
    /// The vertical balance on: altitude, line elevation and buoyancy.
    pub vertical: Option<VerticalResult>,
}

/// The vertical columns of a trajectory flown with the vertical balance.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VerticalResult {
    /// RMS over time and largest size of the altitude less the mission
    /// altitude, m, and the lowest altitude, m.
    pub rms_altitude_error_m: f64,
    pub max_altitude_error_m: f64,
    pub min_altitude_m: f64,
    /// Tethered: the line's elevation at the anchor, deg: lowest, median
    /// over the flight time (2-degree histogram), highest.
    pub min_elevation_deg: f64,
    pub median_elevation_deg: f64,
    pub max_elevation_deg: f64,
    /// Smallest and largest free lift in force, N.
    pub min_free_lift_n: f64,
    pub max_free_lift_n: f64,
    /// The buoyancy control's energy (included in `energy_j`), J.
    pub buoyancy_energy_j: f64,
}

/// The tether columns of a tethered trajectory.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TetherResult {
    /// Largest line tension, N, and the tension exceeded 1 % of the
    /// flight time (from a histogram of 20 % wide bins), N.
    pub max_tension_n: f64,
    pub p99_tension_n: f64,
    /// Largest tension at the anchor, N (the line's pull on the anchor:
    /// less than at the aerostat by the line's weight, or by the ground's
    /// friction where it lies on the ground).
    pub max_anchor_tension_n: f64,
    /// Longest length of line lying on the ground, m (0: it always hung
    /// free).
    pub max_grounded_m: f64,
    /// Fraction of the flight time the line was slack.
    pub slack_frac: f64,
    /// The winch's electrical energy (included in `energy_j`), J.
    pub winch_energy_j: f64,
    /// Smallest free lift less the line's downward pull, N.
    pub min_lift_margin_n: f64,
}

/// One sample of a trace (the row of `traces/trace-<id>.csv`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TraceRow {
    pub t_s: f64,
    pub x_m: f64,
    pub y_m: f64,
    pub heading_deg: f64,
    pub vx_mps: f64,
    pub vy_mps: f64,
    pub wind_x_mps: f64,
    pub wind_y_mps: f64,
    pub sail_deg: f64,
    pub f1_n: f64,
    pub f2_n: f64,
    pub cross_track_m: f64,
    /// Tethered flight: the line's tension, N, and the unstretched length
    /// paid out, m.
    pub tension_n: Option<f64>,
    pub line_length_m: Option<f64>,
    /// The vertical balance on: altitude of G, m, the line's elevation at
    /// the anchor (tethered), deg, and the free lift in force, N.
    pub altitude_m: Option<f64>,
    pub elevation_deg: Option<f64>,
    pub free_lift_n: Option<f64>,
}

/// Vertical accumulators at the end of a flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct VerticalAccumulated {
    /// Integral of the squared altitude error, m^2 s.
    pub alt_e2: f64,
    pub max_alt_error_m: f64,
    pub min_altitude_m: f64,
    /// Tethered: lowest, median and highest elevation, deg.
    pub elevation_deg: Option<[f64; 3]>,
    pub min_free_lift_n: f64,
    pub max_free_lift_n: f64,
    pub buoyancy_energy_j: f64,
}

/// Tether accumulators at the end of a flight.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TetherAccumulated {
    pub winch_energy_j: f64,
    pub max_tension_n: f64,
    pub max_anchor_tension_n: f64,
    pub max_grounded_m: f64,
    /// From the tension histogram (`tether::tension_quantile`).
    pub p99_tension_n: f64,
    pub slack_steps: u32,
    pub min_margin_n: f64,
}

/// Raw end-of-flight accumulators, as both backends deliver them.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Accumulated {
    pub energy_j: f64,
    pub work_j: f64,
    /// Integral of the squared cross-track error, m^2 s.
    pub e2: f64,
    /// Ground distance, m.
    pub distance_m: f64,
    pub in_corridor_steps: u32,
    pub max_e: f64,
    pub progress_m: f64,
    /// Path length first reached inside the corridor, m.
    pub covered_m: f64,
    pub fallback: u32,
    /// Steps flown under thrust- or slew-limited controls.
    pub saturated_steps: u32,
    pub flown: u32,
    pub outcome: Outcome,
    pub stall: StallWindow,
    pub tether: Option<TetherAccumulated>,
    pub vertical: Option<VerticalAccumulated>,
}

/// Turns accumulators into the reported metrics (in f64, for every backend).
pub fn summarize(plan: &Plan, id: u32, draws: &TrajectoryWind, a: &Accumulated) -> FlightResult {
    let t = (a.flown as f64 * plan.mission.step_s).max(1e-9);
    let coverage = (a.covered_m / plan.path.length_m()).clamp(0.0, 1.0);
    let outcome = if a.outcome == Outcome::Completed && coverage < plan.mission.min_coverage {
        Outcome::OffTrack
    } else {
        a.outcome
    };
    FlightResult {
        id,
        energy_j: a.energy_j,
        work_j: a.work_j,
        cost: a.e2 + plan.gains.q * a.work_j,
        rms_cross_track_m: (a.e2 / t).sqrt(),
        max_cross_track_m: a.max_e,
        time_in_corridor_frac: a.in_corridor_steps as f64 / a.flown.max(1) as f64,
        corridor_coverage_frac: coverage,
        progress_frac: (a.progress_m / plan.path.length_m()).min(1.0),
        outcome,
        limit: limit_of(outcome, &a.stall),
        distance_flown_m: a.distance_m,
        energy_per_km_j: if a.distance_m > 0.0 {
            a.energy_j / (a.distance_m * 1e-3)
        } else {
            f64::NAN
        },
        mean_wind_speed_mps: draws.mean_speed_mps,
        mean_wind_from_deg: draws.from_rad.to_degrees(),
        table_fallback_frac: a.fallback as f64 / a.flown.max(1) as f64,
        saturated_frac: a.saturated_steps as f64 / a.flown.max(1) as f64,
        flight_time_s: a.flown as f64 * plan.mission.step_s,
        mass_scale: draws.mass_scale,
        drag_scale: draws.drag_scale,
        start: start_of(plan, draws),
        tether: a.tether.map(|t| TetherResult {
            max_tension_n: t.max_tension_n,
            p99_tension_n: t.p99_tension_n,
            max_anchor_tension_n: t.max_anchor_tension_n,
            max_grounded_m: t.max_grounded_m,
            slack_frac: t.slack_steps as f64 / a.flown.max(1) as f64,
            winch_energy_j: t.winch_energy_j,
            min_lift_margin_n: t.min_margin_n,
        }),
        vertical: a.vertical.map(|v| {
            let e = v.elevation_deg.unwrap_or([f64::NAN; 3]);
            VerticalResult {
                rms_altitude_error_m: (v.alt_e2 / t).sqrt(),
                max_altitude_error_m: v.max_alt_error_m,
                min_altitude_m: v.min_altitude_m,
                min_elevation_deg: e[0],
                median_elevation_deg: e[1],
                max_elevation_deg: e[2],
                min_free_lift_n: v.min_free_lift_n,
                max_free_lift_n: v.max_free_lift_n,
                buoyancy_energy_j: v.buoyancy_energy_j,
            }
        }),
    }
}

/// Where in a measured record a trajectory started (`None` for a
/// parametric climate).
fn start_of(plan: &Plan, draws: &TrajectoryWind) -> Option<RecordStartInfo> {
    let (m, r) = (plan.climate.measured.as_ref()?, draws.record?);
    let w = m.wind_at(r.start_s);
    Some(RecordStartInfo {
        start_s: r.start_s,
        local_s: m.record.calendar.then(|| m.record.local_at(r.start_s)),
        speed_mps: w[0].hypot(w[1]),
        from_deg: crate::model::wind::generator::from_deg(V2::new(w[0], w[1])),
    })
}

/// A trajectory's start in a measured record.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct RecordStartInfo {
    /// Start time, s from the record's first sample.
    pub start_s: f64,
    /// The start on the local clock, s since 1970-01-01 00:00 local (`None`
    /// without a calendar).
    pub local_s: Option<f64>,
    /// The record's mean wind at the start at the flight altitude, m/s and
    /// deg from.
    pub speed_mps: f64,
    pub from_deg: f64,
}

/// Columns of `trajectories.csv` (`docs/outputs.md` defines each).
pub const TRAJECTORY_COLUMNS: [&str; 40] = [
    "id",
    "outcome",
    "limit",
    "energy_j",
    "work_j",
    "cost",
    "energy_per_km_j",
    "rms_cross_track_m",
    "max_cross_track_m",
    "time_in_corridor_frac",
    "corridor_coverage_frac",
    "progress_frac",
    "distance_flown_m",
    "flight_time_s",
    "mean_wind_speed_mps",
    "mean_wind_from_deg",
    "table_fallback_frac",
    "saturated_frac",
    "mass_scale",
    "drag_scale",
    "start_time",
    "start_s",
    "start_speed_mps",
    "start_from_deg",
    "max_tension_n",
    "p99_tension_n",
    "max_anchor_tension_n",
    "max_grounded_m",
    "slack_frac",
    "winch_energy_j",
    "min_lift_margin_n",
    "rms_altitude_error_m",
    "max_altitude_error_m",
    "min_altitude_m",
    "min_elevation_deg",
    "median_elevation_deg",
    "max_elevation_deg",
    "min_free_lift_n",
    "max_free_lift_n",
    "buoyancy_energy_j",
];
