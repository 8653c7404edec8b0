//! The scenario file as written: serde structures with defaults.
//!
//! Field names carry their units. Unknown keys are rejected. Defaults
//! reproduce the paper's reference aerostat; `docs/scenario.md` documents
//! every field. Nothing here is validated: `build` does that.

use serde::{Deserialize, Serialize};

/// A seed as the scenario file holds it: an integer where TOML can hold it,
/// else a string of decimal digits, so that every u64 round-trips.
pub fn seed_value(seed: u64) -> toml::Value {
    match i64::try_from(seed) {
        Ok(i) => toml::Value::Integer(i),
        Err(_) => toml::Value::String(seed.to_string()),
    }
}

/// Reads a seed written by `seed_value`.
fn seed<'de, D: serde::Deserializer<'de>>(d: D) -> Result<u64, D::Error> {
    #[derive(Deserialize)]
    #[serde(untagged)]
    enum Seed {
        Int(u64),
        Text(String),
    }
    match Seed::deserialize(d) {
        Ok(Seed::Int(v)) => Ok(v),
        Ok(Seed::Text(t)) => t.parse::<u64>().map_err(|_| {
            serde::de::Error::custom(
                "invalid type: expected a whole number 0 to 18446744073709551615",
            )
        }),
        Err(_) => Err(serde::de::Error::custom(
            "invalid type: expected a whole number 0 to 18446744073709551615",
        )),
    }
}

/// `[x, y]`, exactly two numbers (serde alone takes the first two of a
/// longer array and drops the rest).
fn pair<E: serde::de::Error>(v: Vec<f64>) -> Result<[f64; 2], E> {
    match v.as_slice() {
        [x, y] => Ok([*x, *y]),
        _ => Err(E::custom(format!(
            "invalid type: {} numbers, expected exactly two numbers [x, y] in m",
            v.len()
        ))),
    }
}

fn point<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<[f64; 2]>, D::Error> {
    Option::<Vec<f64>>::deserialize(d)?.map(pair).transpose()
}

fn points<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Option<Vec<[f64; 2]>>, D::Error> {
    Option::<Vec<Vec<f64>>>::deserialize(d)?
        .map(|v| v.into_iter().map(pair).collect())
        .transpose()
}

fn seed_out<S: serde::Serializer>(seed: &u64, s: S) -> Result<S::Ok, S::Error> {
    match i64::try_from(*seed) {
        Ok(i) => s.serialize_i64(i),
        Err(_) => s.serialize_str(&seed.to_string()),
    }
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    pub name: Option<String>,
    #[serde(default)]
    pub description: String,
    #[serde(default)]
    pub mission: MissionFile,
    #[serde(default)]
    pub aerostat: AerostatFile,
    #[serde(default)]
    pub aero: AeroFile,
    #[serde(default)]
    pub wind: WindFile,
    #[serde(default)]
    pub path: PathFile,
    #[serde(default)]
    pub control: ControlFile,
    #[serde(default)]
    pub monte_carlo: MonteCarloFile,
    #[serde(default)]
    pub output: OutputFile,
    #[serde(default)]
    pub require: RequireFile,
    /// `[tether]`: present for a tethered design.
    pub tether: Option<TetherFile>,
}

/// `[tether]`: the line, its winch and its anchor (docs/tether.md). Give
/// `anchor_m` for a fixed anchor or `anchor_path_m` with `anchor_speed_mps`
/// for a towed one.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct TetherFile {
    #[serde(deserialize_with = "point")]
    pub anchor_m: Option<[f64; 2]>,
    #[serde(deserialize_with = "points")]
    pub anchor_path_m: Option<Vec<[f64; 2]>>,
    pub anchor_speed_mps: Option<f64>,
    pub attach_from_nose_m: f64,
    pub length_m: Option<f64>,
    pub max_length_m: f64,
    pub ea_n: f64,
    pub damping_n_s_per_m: f64,
    pub diameter_m: f64,
    pub drag_coefficient: f64,
    /// Mass per unit length, kg/m (default: a solid polyester line of the
    /// diameter, 1380 kg/m^3; 0 for a massless one).
    pub mass_per_length_kg_m: Option<f64>,
    /// Friction coefficient of the line lying on the ground (0: frictionless).
    pub ground_friction: f64,
    pub free_lift_n: f64,
    pub reel_speed_mps: f64,
    pub reel_accel_mps2: f64,
    pub winch_efficiency: f64,
    pub regenerative: bool,
}

impl Default for TetherFile {
    fn default() -> Self {
        Self {
            anchor_m: None,
            anchor_path_m: None,
            anchor_speed_mps: None,
            attach_from_nose_m: 2.0,
            length_m: None,
            max_length_m: 500.0,
            ea_n: 3e5,
            damping_n_s_per_m: 100.0,
            diameter_m: 0.002,
            drag_coefficient: 1.1,
            mass_per_length_kg_m: None,
            ground_friction: 0.0,
            free_lift_n: 150.0,
            reel_speed_mps: 1.0,
            reel_accel_mps2: 0.5,
            winch_efficiency: 0.7,
            regenerative: false,
        }
    }
}

/// `[require]`: acceptance gates on the run's summary (docs/ci.md).
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct RequireFile {
    pub gates: Vec<String>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MissionFile {
    pub duration_s: f64,
    pub step_s: f64,
    pub control_period_s: f64,
    /// With the vertical balance on: below this altitude the trajectory
    /// ends `pulled_down`, m (default: the hull's radius, the ground).
    pub floor_altitude_m: Option<f64>,
    /// The share of the path's length a completed mission must have reached
    /// inside the corridor; below it the mission ends `off_track`.
    pub min_corridor_coverage: f64,
}

impl Default for MissionFile {
    fn default() -> Self {
        Self {
            duration_s: 1200.0,
            step_s: 0.05,
            control_period_s: 0.1,
            floor_altitude_m: None,
            min_corridor_coverage: crate::model::MIN_CORRIDOR_COVERAGE,
        }
    }
}

/// `[aerostat.vertical]`: the altitude as a state (docs/model.md, "The
/// vertical balance").
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct VerticalFile {
    /// Default: on for a tethered design or one with buoyancy control,
    /// off (the altitude pinned) otherwise.
    pub enabled: Option<bool>,
    /// The design's free lift, N (default: the tether's
    /// `tether.free_lift_n`, or 0, neutral, in free flight); given here it
    /// is the tether's too.
    pub free_lift_n: Option<f64>,
    /// Default `vertical::VERTICAL_DRAG_COEFFICIENT`.
    pub drag_coefficient: Option<f64>,
    pub buoyancy: Option<BuoyancyFile>,
}

/// `[aerostat.vertical.buoyancy]`: buoyancy control holding the mission
/// altitude.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct BuoyancyFile {
    pub min_free_lift_n: f64,
    /// Default: the design's free lift.
    pub max_free_lift_n: Option<f64>,
    pub rate_n_per_s: f64,
    /// Energy per newton of free lift gained and lost, J/N (defaults
    /// `vertical::RAISE_J_PER_N`, `vertical::LOWER_J_PER_N`).
    pub raise_j_per_n: Option<f64>,
    pub lower_j_per_n: Option<f64>,
    /// Both directions' energy at once, J/N (not with the two above).
    pub cost_j_per_n: Option<f64>,
    pub hold_frequency_rad_s: f64,
    pub deadband_n: f64,
    /// Default `vertical::HOLD_BAND_M`.
    pub band_m: f64,
}

impl Default for BuoyancyFile {
    fn default() -> Self {
        Self {
            min_free_lift_n: 0.0,
            max_free_lift_n: None,
            rate_n_per_s: 5.0,
            raise_j_per_n: None,
            lower_j_per_n: None,
            cost_j_per_n: None,
            hold_frequency_rad_s: 0.2,
            deadband_n: 0.5,
            band_m: crate::model::vertical::HOLD_BAND_M,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct AerostatFile {
    pub altitude_m: f64,
    pub hull_length_m: f64,
    pub hull_diameter_m: f64,
    pub cg_from_nose_m: f64,
    pub mass_kg: Option<f64>,
    pub payload_kg: f64,
    pub added_mass: bool,
    pub sails: SailsFile,
    pub fins: FinsFile,
    pub engines: EnginesFile,
    pub vertical: VerticalFile,
}

impl Default for AerostatFile {
    fn default() -> Self {
        Self {
            altitude_m: 100.0,
            hull_length_m: 12.0,
            hull_diameter_m: 3.0,
            cg_from_nose_m: 5.75,
            mass_kg: None,
            payload_kg: 10.0,
            added_mass: true,
            sails: SailsFile::default(),
            fins: FinsFile::default(),
            engines: EnginesFile::default(),
            vertical: VerticalFile::default(),
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct SailsFile {
    pub count: u32,
    pub chord_m: f64,
    pub span_m: f64,
    pub thickness_m: f64,
    pub pivot_frac: f64,
    pub max_angle_deg: f64,
    pub max_rate_deg_s: f64,
    pub stall_deg: f64,
    pub scale: f64,
    pub end_plate_factor: f64,
}

impl Default for SailsFile {
    fn default() -> Self {
        Self {
            count: 2,
            chord_m: 2.97,
            span_m: 1.995,
            thickness_m: 0.551,
            pivot_frac: 0.15,
            max_angle_deg: 30.0,
            max_rate_deg_s: 40.0,
            stall_deg: 25.0,
            scale: 1.0,
            end_plate_factor: crate::model::design::SAIL_END_PLATE_FACTOR,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct FinsFile {
    pub count: u32,
    pub chord_m: f64,
    pub span_m: f64,
    pub thickness_m: f64,
    pub le_from_nose_m: f64,
    pub stall_deg: f64,
    /// `None`: the slender-body value at the fins' root.
    pub end_plate_factor: Option<f64>,
    pub wake_efficiency: f64,
}

impl Default for FinsFile {
    fn default() -> Self {
        let f = crate::model::design::Fins::none();
        Self {
            count: f.count,
            chord_m: f.chord_m,
            span_m: f.span_m,
            thickness_m: f.thickness_m,
            le_from_nose_m: f.le_from_nose_m,
            stall_deg: f.stall_rad.to_degrees(),
            end_plate_factor: f.end_plate,
            wake_efficiency: f.wake_efficiency,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct EnginesFile {
    pub arm_m: f64,
    pub max_thrust_n: f64,
    pub reversible: bool,
    pub disk_area_m2: f64,
    pub efficiency: f64,
    pub slew_n_per_s: f64,
}

impl Default for EnginesFile {
    fn default() -> Self {
        Self {
            arm_m: 2.5,
            max_thrust_n: 80.0,
            reversible: true,
            disk_area_m2: 0.5,
            efficiency: 0.65,
            slew_n_per_s: 200.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct AeroFile {
    /// `"builtin"` or the path of a CSV table (relative to the scenario file).
    pub source: String,
    pub out_of_range: String,
    pub beta_step_deg: f64,
    pub gamma_step_deg: f64,
    pub speed_min_mps: f64,
    pub speed_max_mps: f64,
    pub speed_step_mps: f64,
    /// Steps of the uniform grid an imported file is resampled onto
    /// (default: chosen to put every breakpoint on the grid).
    pub resample_beta_step_deg: Option<f64>,
    pub resample_gamma_step_deg: Option<f64>,
    pub resample_speed_step_mps: Option<f64>,
}

impl Default for AeroFile {
    fn default() -> Self {
        Self {
            source: "builtin".into(),
            out_of_range: "fill".into(),
            beta_step_deg: 2.5,
            gamma_step_deg: 2.5,
            speed_min_mps: 1.0,
            speed_max_mps: 15.0,
            speed_step_mps: 1.0,
            resample_beta_step_deg: None,
            resample_gamma_step_deg: None,
            resample_speed_step_mps: None,
        }
    }
}

/// `[wind]`: a parametric climate (the default: `[wind.speed]`,
/// `[wind.direction]`, `[wind.drift]`, or an IEC 61400-1 `class`), or a
/// measured record (`source = "measured"`, `file`); turbulence and gusts on
/// top of either. `docs/climates.md` documents every field.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct WindFile {
    /// `"parametric"` (default) or `"measured"`.
    pub source: Option<String>,
    /// The record (CSV or EPW), relative to the scenario file or absolute.
    pub file: Option<String>,
    /// `"csv"` or `"epw"` (default: `.epw` files are EPW, others CSV).
    pub format: Option<String>,
    /// Height of the record's (or the IEC class's) mean wind, m.
    pub height_m: Option<f64>,
    /// Log-law roughness length, m, or power-law exponent (give one).
    pub roughness_m: Option<f64>,
    pub shear_exponent: Option<f64>,
    /// Start windows on the record's local clock: `"4-9"`, `"6-18"`.
    pub months: Option<String>,
    pub hours: Option<String>,
    /// Gaps up to this long are interpolated across, s.
    pub bridge_gap_s: Option<f64>,
    /// Local time of `time_s = 0` of a CSV record with `time_s`.
    pub record_start: Option<String>,
    /// IEC 61400-1 wind class `"I"`, `"II"` or `"III"`.
    pub class: Option<String>,
    pub speed: Option<SpeedFile>,
    pub direction: Option<DirectionFile>,
    pub drift: Option<DriftFile>,
    pub turbulence: Option<TurbulenceFile>,
    pub gusts: Option<GustsFile>,
}

impl WindFile {
    /// The default parametric climate's speed, direction and turbulence.
    pub fn default_speed() -> SpeedFile {
        SpeedFile::Weibull {
            k: 2.0,
            c_mps: None,
            mean_mps: Some(4.0),
            calm_frac: None,
            calm_below_mps: None,
        }
    }
    pub fn default_direction() -> DirectionFile {
        DirectionFile::VonMises {
            mean_from_deg: 270.0,
            kappa: 4.0,
        }
    }
    pub fn default_turbulence() -> TurbulenceFile {
        TurbulenceFile::Dryden {
            intensity: Some(0.15),
            severity: None,
            iec_category: None,
            length_scale_m: None,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum SpeedFile {
    Fixed {
        speed_mps: f64,
    },
    Weibull {
        k: f64,
        c_mps: Option<f64>,
        mean_mps: Option<f64>,
        /// Fraction of calm trajectories and the speed below which a wind
        /// is calm, m/s (default 0.5).
        calm_frac: Option<f64>,
        calm_below_mps: Option<f64>,
    },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum DirectionFile {
    Fixed { from_deg: f64 },
    VonMises { mean_from_deg: f64, kappa: f64 },
    Sectors { weights: Vec<f64> },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct DriftFile {
    pub speed_sigma_mps: f64,
    pub speed_tau_s: f64,
    pub direction_sigma_deg: f64,
    pub direction_tau_s: f64,
}

impl Default for DriftFile {
    fn default() -> Self {
        Self {
            speed_sigma_mps: 0.5,
            speed_tau_s: 300.0,
            direction_sigma_deg: 10.0,
            direction_tau_s: 600.0,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "model", rename_all = "snake_case", deny_unknown_fields)]
pub enum TurbulenceFile {
    None,
    Dryden {
        intensity: Option<f64>,
        severity: Option<String>,
        /// IEC 61400-1 turbulence category `"A+"`, `"A"`, `"B"` or `"C"`.
        #[serde(alias = "iec_class")]
        iec_category: Option<String>,
        length_scale_m: Option<f64>,
    },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GustsFile {
    pub rate_per_hour: f64,
    pub amplitude_mps: f64,
    pub duration_s: f64,
}

/// `[path]`: a lawnmower survey (`kind = "survey"`, the default) or a
/// waypoint polyline (`kind = "waypoints"`). Every survey field is optional
/// (defaults: the 300 m x 120 m survey); a waypoint path needs `points_m`.
/// Fields of the other kind are refused in `build`.
#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PathFile {
    pub kind: Option<String>,
    #[serde(default, deserialize_with = "point")]
    pub origin_m: Option<[f64; 2]>,
    pub length_m: Option<f64>,
    pub width_m: Option<f64>,
    pub line_spacing_m: Option<f64>,
    pub orientation_deg: Option<f64>,
    #[serde(default, deserialize_with = "points")]
    pub points_m: Option<Vec<[f64; 2]>>,
    pub corridor_half_width_m: Option<f64>,
}

/// Defaults of the survey path, m.
pub const SURVEY_DEFAULT: (f64, f64, f64) = (300.0, 120.0, 40.0);
/// Default corridor half-width, m.
pub const CORRIDOR_DEFAULT_M: f64 = 10.0;

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControlFile {
    pub mode: String,
    pub q: f64,
    pub speed_mps: f64,
    pub lookahead_m: f64,
    pub velocity_gain_per_s: f64,
    pub max_force_n: Option<f64>,
    pub heading_frequency_rad_s: f64,
    pub heading_damping: f64,
    pub max_hull_angle_deg: f64,
    pub max_yaw_rate_deg_s: f64,
    pub max_yaw_accel_deg_s2: f64,
    pub turn_accel_mps2: f64,
    pub abandon_after_s: f64,
}

impl Default for ControlFile {
    fn default() -> Self {
        Self {
            mode: "combined".into(),
            q: 0.01,
            speed_mps: 2.5,
            lookahead_m: 20.0,
            velocity_gain_per_s: 0.4,
            max_force_n: None,
            heading_frequency_rad_s: 0.8,
            heading_damping: 0.8,
            max_hull_angle_deg: 25.0,
            max_yaw_rate_deg_s: 6.0,
            max_yaw_accel_deg_s2: 1.2,
            abandon_after_s: 300.0,
            turn_accel_mps2: 0.1,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct MonteCarloFile {
    pub trajectories: u32,
    /// A whole number 0 to 2^64 - 1: a TOML integer up to 2^63 - 1, a
    /// string of digits above (TOML integers are 64-bit signed).
    #[serde(deserialize_with = "seed", serialize_with = "seed_out")]
    pub seed: u64,
    pub mass_sigma_frac: f64,
    pub drag_sigma_frac: f64,
}

impl Default for MonteCarloFile {
    fn default() -> Self {
        Self {
            trajectories: 1000,
            seed: 1,
            mass_sigma_frac: 0.03,
            drag_sigma_frac: 0.1,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields, default)]
pub struct OutputFile {
    pub dir: Option<String>,
    pub traces: u32,
}

impl Default for OutputFile {
    fn default() -> Self {
        Self {
            dir: None,
            traces: 3,
        }
    }
}
