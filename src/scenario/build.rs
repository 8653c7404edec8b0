//! From scenario file to a typed, validated run.
//!
//! Every numeric field is checked against its valid range here, and an
//! error names the file, the field, the value and the range. Below this
//! layer nothing knows about TOML.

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

pub fn design(c: &Check, a: &AerostatFile) -> Result<Design> {
    let len = c.range(
        "aerostat.hull_length_m",
        a.hull_length_m,
        0.5,
        500.0,
        false,
        "m",
    )?;
    let dia = c.positive(
        "aerostat.hull_diameter_m",
        a.hull_diameter_m,
        0.1,
        0.95 * len,
        "m (below the hull length: the hull is a prolate ellipsoid)",
    )?;
    let cg = c.positive(
        "aerostat.cg_from_nose_m",
        a.cg_from_nose_m,
        0.01,
        len,
        "m (on the hull, nose = 0)",
    )?;
    if cg >= len {
        return Err(c.fail(
            "aerostat.cg_from_nose_m",
            cg,
            format!("must be in (0, {len}) m"),
        ));
    }
    let mass = match a.mass_kg {
        Some(m) => Some(c.positive("aerostat.mass_kg", m, 0.1, 1e6, "kg")?),
        None => None,
    };
    let payload = c.range("aerostat.payload_kg", a.payload_kg, 0.0, 1e6, false, "kg")?;
    let s = &a.sails;
    if s.count > 8 {
        return Err(c.fail("aerostat.sails.count", s.count, "must be in [0, 8]"));
    }
    let scale = c.range(
        "aerostat.sails.scale",
        s.scale,
        0.0,
        5.0,
        false,
        "(factor on chord and span)",
    )?;
    let chord = c.positive("aerostat.sails.chord_m", s.chord_m, 0.01, 50.0, "m")?;
    let span = c.positive("aerostat.sails.span_m", s.span_m, 0.01, 50.0, "m")?;
    let thick = c.range(
        "aerostat.sails.thickness_m",
        s.thickness_m,
        0.0,
        chord,
        false,
        "m (at most the chord)",
    )?;
    let count = if scale == 0.0 { 0 } else { s.count };
    let scale = if scale == 0.0 { 1.0 } else { scale };
    let sails = Sails {
        count,
        chord_m: chord * scale,
        span_m: span * scale,
        thickness_m: thick * scale,
        pivot_frac: c.range(
            "aerostat.sails.pivot_frac",
            s.pivot_frac,
            0.0,
            1.0,
            false,
            "(fraction of chord from the leading edge)",
        )?,
        max_angle_rad: c
            .range(
                "aerostat.sails.max_angle_deg",
                s.max_angle_deg,
                0.0,
                90.0,
                false,
                "deg",
            )?
            .to_radians(),
        max_rate_rad_s: c
            .positive(
                "aerostat.sails.max_rate_deg_s",
                s.max_rate_deg_s,
                0.1,
                360.0,
                "deg/s",
            )?
            .to_radians(),
        stall_rad: c
            .range(
                "aerostat.sails.stall_deg",
                s.stall_deg,
                5.0,
                45.0,
                false,
                "deg",
            )?
            .to_radians(),
    };
    let f = &a.fins;
    if f.count > 4 {
        return Err(c.fail("aerostat.fins.count", f.count, "must be in [0, 4]"));
    }
    let fin_chord = c.positive("aerostat.fins.chord_m", f.chord_m, 0.01, 50.0, "m")?;
    let fins = Fins {
        count: f.count,
        chord_m: fin_chord,
        span_m: c.positive("aerostat.fins.span_m", f.span_m, 0.01, 50.0, "m")?,
        thickness_m: c.range(
            "aerostat.fins.thickness_m",
            f.thickness_m,
            0.0,
            fin_chord,
            false,
            "m (at most the chord)",
        )?,
        le_from_nose_m: c.range(
            "aerostat.fins.le_from_nose_m",
            f.le_from_nose_m,
            0.0,
            len,
            false,
            "m (on the hull, nose = 0)",
        )?,
        stall_rad: c
            .range(
                "aerostat.fins.stall_deg",
                f.stall_deg,
                5.0,
                45.0,
                false,
                "deg",
            )?
            .to_radians(),
    };
    let e = &a.engines;
    let engines = Engines {
        arm_m: c.positive("aerostat.engines.arm_m", e.arm_m, 0.05, 50.0, "m")?,
        max_thrust_n: c.positive(
            "aerostat.engines.max_thrust_n",
            e.max_thrust_n,
            0.1,
            1e5,
            "N",
        )?,
        reversible: e.reversible,
        disk_area_m2: c.positive(
            "aerostat.engines.disk_area_m2",
            e.disk_area_m2,
            1e-3,
            100.0,
            "m^2",
        )?,
        efficiency: c.positive("aerostat.engines.efficiency", e.efficiency, 0.05, 1.0, "")?,
        slew_n_per_s: c.positive(
            "aerostat.engines.slew_n_per_s",
            e.slew_n_per_s,
            0.1,
            1e6,
            "N/s",
        )?,
    };
    let design = Design {
        hull: Hull {
            semi_length_m: 0.5 * len,
            semi_diameter_m: 0.5 * dia,
            cg_from_nose_m: cg,
        },
        sails,
        fins,
        engines,
        altitude_m: c.range(
            "aerostat.altitude_m",
            a.altitude_m,
            0.0,
            30_000.0,
            false,
            "m",
        )?,
        mass_kg: mass,
        payload_kg: payload,
        added_mass: a.added_mass,
    };
    let total = mass.unwrap_or_else(|| {
        crate::model::atmosphere::glenn(design.altitude_m).density_kg_m3 * design.hull.volume_m3()
    });
    if payload >= total {
        return Err(c.fail(
            "aerostat.payload_kg",
            payload,
            format!("must be below the total mass {total:.2} kg (the payload is part of it)"),
        ));
    }
    Ok(design)
}

fn table_spec(c: &Check, a: &AeroFile, base_dir: &std::path::Path) -> Result<TableSpec> {
    let policy = match a.out_of_range.as_str() {
        "fill" => OutOfRange::Fill,
        "clamp" => OutOfRange::Clamp,
        "error" => OutOfRange::Error,
        other => {
            return Err(c.fail(
                "aero.out_of_range",
                format!("\"{other}\""),
                "must be \"fill\", \"clamp\" or \"error\"",
            ))
        }
    };
    if a.source == "builtin" {
        use crate::model::aero::csv::{MAX_SPEED_MPS, MIN_SPEED_MPS};
        let lo = c.positive(
            "aero.speed_min_mps",
            a.speed_min_mps,
            MIN_SPEED_MPS,
            50.0,
            "m/s",
        )?;
        let hi = c.range(
            "aero.speed_max_mps",
            a.speed_max_mps,
            lo,
            MAX_SPEED_MPS,
            true,
            "m/s (above speed_min_mps)",
        )?;
        Ok(TableSpec::Builtin(GridSpec {
            beta_step_rad: c
                .range(
                    "aero.beta_step_deg",
                    a.beta_step_deg,
                    0.1,
                    30.0,
                    false,
                    "deg",
                )?
                .to_radians(),
            gamma_step_rad: c
                .range(
                    "aero.gamma_step_deg",
                    a.gamma_step_deg,
                    0.1,
                    15.0,
                    false,
                    "deg",
                )?
                .to_radians(),
            speed_min_mps: lo,
            speed_max_mps: hi,
            speed_step_mps: c.range(
                "aero.speed_step_mps",
                a.speed_step_mps,
                0.0,
                hi - lo,
                true,
                "m/s (at most the speed range)",
            )?,
        }))
    } else if a.source.is_empty() {
        Err(c.fail(
            "aero.source",
            "\"\"",
            "must be \"builtin\" or the path of a CSV table",
        ))
    } else {
        let step = |field: &str, v: Option<f64>, hi: f64, unit: &str| -> Result<Option<f64>> {
            v.map(|x| c.range(field, x, 0.0, hi, true, unit))
                .transpose()
        };
        Ok(TableSpec::Csv {
            path: base_dir.join(&a.source),
            policy,
            steps: crate::model::aero::campaign::ResampleSteps {
                beta_deg: step(
                    "aero.resample_beta_step_deg",
                    a.resample_beta_step_deg,
                    90.0,
                    "deg",
                )?,
                gamma_deg: step(
                    "aero.resample_gamma_step_deg",
                    a.resample_gamma_step_deg,
                    90.0,
                    "deg",
                )?,
                speed_mps: step(
                    "aero.resample_speed_step_mps",
                    a.resample_speed_step_mps,
                    50.0,
                    "m/s",
                )?,
            },
        })
    }
}

/// IEC 61400-1 wind classes: reference speed V_ref, m/s (the annual mean at
/// hub height is 0.2 V_ref, Rayleigh distributed).
pub const IEC_CLASSES: [(&str, f64); 3] = [("I", 50.0), ("II", 42.5), ("III", 37.5)];
/// IEC 61400-1 turbulence categories: reference intensity I_ref at 15 m/s.
pub const IEC_CATEGORIES: [(&str, f64); 4] = [("A+", 0.18), ("A", 0.16), ("B", 0.14), ("C", 0.12)];

/// The wind profile of `[wind]`: log law by default.
fn shear(c: &Check, w: &WindFile) -> Result<Shear> {
    match (w.roughness_m, w.shear_exponent) {
        (Some(_), Some(_)) => Err(c.fail(
            "wind.roughness_m, wind.shear_exponent",
            "both",
            "give one: roughness_m for the log law or shear_exponent for the power law",
        )),
        (Some(z0), None) => Ok(Shear::Log {
            roughness_m: c.positive(
                "wind.roughness_m",
                z0,
                ROUGHNESS_RANGE_M.0,
                ROUGHNESS_RANGE_M.1,
                "m",
            )?,
        }),
        (None, Some(a)) => Ok(Shear::Power {
            exponent: c.range(
                "wind.shear_exponent",
                a,
                SHEAR_EXPONENT_RANGE.0,
                SHEAR_EXPONENT_RANGE.1,
                false,
                "",
            )?,
        }),
        (None, None) => Ok(Shear::Log {
            roughness_m: DEFAULT_ROUGHNESS_M,
        }),
    }
}

/// A height of `[wind]` (the record's or the class's), which must lie above
/// the roughness length.
fn height(c: &Check, v: f64, shear: &Shear) -> Result<f64> {
    c.positive("wind.height_m", v, shear.min_height_m(), MAX_HEIGHT_M, "m")
}

/// The flight altitude where a wind profile carries the wind to it: above
/// the profile's lowest height (twice the roughness length, at least
/// 0.5 m), where the log law is defined.
fn flight_height(c: &Check, altitude_m: f64, shear: &Shear) -> Result<()> {
    let lo = shear.min_height_m();
    if altitude_m.is_nan() || altitude_m < lo {
        return Err(c.fail(
            "aerostat.altitude_m",
            altitude_m,
            format!(
                "must be in [{lo}, 30000] m with a wind class or a measured record: the wind profile \
                 carries the wind to the altitude only above twice the roughness length (at least 0.5 m)"
            ),
        ));
    }
    Ok(())
}

fn climate(
    c: &Check,
    w: &WindFile,
    altitude_m: f64,
    mission_s: f64,
    base_dir: &std::path::Path,
) -> Result<Climate> {
    let source = w.source.as_deref().unwrap_or("parametric");
    let measured_only = [
        ("file", w.file.is_some()),
        ("format", w.format.is_some()),
        ("months", w.months.is_some()),
        ("hours", w.hours.is_some()),
        ("bridge_gap_s", w.bridge_gap_s.is_some()),
        ("record_start", w.record_start.is_some()),
    ];
    let measured = match source {
        "parametric" => {
            if let Some((f, _)) = measured_only.iter().find(|m| m.1) {
                return Err(c.fail(
                    &format!("wind.{f}"),
                    "given",
                    "only a measured climate (wind.source = \"measured\") reads a record",
                ));
            }
            None
        }
        "measured" => {
            for (field, given) in [
                ("wind.speed", w.speed.is_some()),
                ("wind.direction", w.direction.is_some()),
                ("wind.class", w.class.is_some()),
            ] {
                if given {
                    return Err(c.fail(
                        field,
                        "given",
                        "a measured climate takes its speed and direction from the record; remove it",
                    ));
                }
            }
            Some(measured(c, w, altitude_m, mission_s, base_dir)?)
        }
        other => {
            return Err(c.fail(
                "wind.source",
                format!("\"{other}\""),
                "must be \"parametric\" or \"measured\"",
            ))
        }
    };
    if source == "parametric" && w.class.is_none() {
        for (f, given) in [
            ("height_m", w.height_m.is_some()),
            ("roughness_m", w.roughness_m.is_some()),
            ("shear_exponent", w.shear_exponent.is_some()),
        ] {
            if given {
                return Err(c.fail(
                    &format!("wind.{f}"),
                    "given",
                    "a parametric climate's speeds are at the flight altitude; heights and shear apply to a wind class or a measured record",
                ));
            }
        }
    }
    let speed = match (&w.class, &w.speed) {
        (Some(_), Some(_)) => {
            return Err(c.fail(
                "wind.class",
                "given with [wind.speed]",
                "a wind class sets the speed distribution; give one of class or [wind.speed]",
            ))
        }
        (Some(class), None) => {
            let Some(&(_, v_ref)) = IEC_CLASSES.iter().find(|(n, _)| n == class) else {
                return Err(c.fail(
                    "wind.class",
                    format!("\"{class}\""),
                    "must be \"I\", \"II\" or \"III\" (IEC 61400-1)",
                ));
            };
            let profile = shear(c, w)?;
            flight_height(c, altitude_m, &profile)?;
            let h = match w.height_m {
                Some(h) => height(c, h, &profile)?,
                None => altitude_m,
            };
            let mean = 0.2 * v_ref * profile.factor(h, altitude_m);
            MeanSpeed::Weibull {
                k: 2.0,
                c_mps: mean / crate::model::wind::climate::gamma_fn(1.5),
                calm_frac: 0.0,
                calm_below_mps: 0.5,
            }
        }
        (None, speed) => match speed.clone().unwrap_or_else(WindFile::default_speed) {
            SpeedFile::Fixed { speed_mps } => MeanSpeed::Fixed(c.range(
                "wind.speed.speed_mps",
                speed_mps,
                0.0,
                60.0,
                false,
                "m/s",
            )?),
            SpeedFile::Weibull {
                k,
                c_mps,
                mean_mps,
                calm_frac,
                calm_below_mps,
            } => {
                let k = c.range("wind.speed.k", k, 0.5, 20.0, false, "(Weibull shape)")?;
                let calm_frac = c.range(
                    "wind.speed.calm_frac",
                    calm_frac.unwrap_or(0.0),
                    0.0,
                    0.99,
                    false,
                    "",
                )?;
                let calm_below_mps = c.positive(
                    "wind.speed.calm_below_mps",
                    calm_below_mps.unwrap_or(0.5),
                    0.01,
                    3.0,
                    "m/s",
                )?;
                let scale = match (c_mps, mean_mps) {
                    (Some(s), None) => c.positive("wind.speed.c_mps", s, 0.01, 60.0, "m/s")?,
                    (None, Some(m)) => {
                        // The mean of the mixture: calms average half
                        // their bound.
                        let m = c.positive("wind.speed.mean_mps", m, 0.01, 60.0, "m/s")?;
                        let rest = (m - calm_frac * 0.5 * calm_below_mps) / (1.0 - calm_frac);
                        if rest <= 0.0 {
                            return Err(c.fail(
                                "wind.speed.mean_mps",
                                m,
                                "must exceed the calms' share, calm_frac * calm_below_mps / 2",
                            ));
                        }
                        rest / crate::model::wind::climate::gamma_fn(1.0 + 1.0 / k)
                    }
                    _ => {
                        return Err(c.fail(
                            "wind.speed",
                            "both or neither of c_mps and mean_mps",
                            "give exactly one of c_mps (scale) or mean_mps",
                        ))
                    }
                };
                MeanSpeed::Weibull {
                    k,
                    c_mps: scale,
                    calm_frac,
                    calm_below_mps,
                }
            }
        },
    };
    let direction = match w
        .direction
        .clone()
        .unwrap_or_else(WindFile::default_direction)
    {
        DirectionFile::Fixed { from_deg } => Direction::Fixed {
            from_rad: c
                .range(
                    "wind.direction.from_deg",
                    from_deg,
                    0.0,
                    360.0,
                    false,
                    "deg",
                )?
                .to_radians(),
        },
        DirectionFile::VonMises {
            mean_from_deg,
            kappa,
        } => Direction::VonMises {
            mean_from_rad: c
                .range(
                    "wind.direction.mean_from_deg",
                    mean_from_deg,
                    0.0,
                    360.0,
                    false,
                    "deg",
                )?
                .to_radians(),
            kappa: c.range("wind.direction.kappa", kappa, 0.0, 1000.0, false, "")?,
        },
        DirectionFile::Sectors { weights } => {
            if weights.is_empty() || weights.len() > 360 {
                return Err(c.fail(
                    "wind.direction.weights",
                    format!("{} sectors", weights.len()),
                    "must have 1 to 360 sectors",
                ));
            }
            for (i, x) in weights.iter().enumerate() {
                c.range(
                    &format!("wind.direction.weights[{i}]"),
                    *x,
                    0.0,
                    1e9,
                    false,
                    "",
                )?;
            }
            if weights.iter().sum::<f64>() <= 0.0 {
                return Err(c.fail(
                    "wind.direction.weights",
                    "all zero",
                    "at least one weight must be positive",
                ));
            }
            Direction::Sectors { weights }
        }
    };
    // A record carries its own slow changes: no drift unless asked for.
    let d = match (&w.drift, &measured) {
        (Some(d), _) => d.clone(),
        (None, None) => DriftFile::default(),
        (None, Some(_)) => DriftFile {
            speed_sigma_mps: 0.0,
            direction_sigma_deg: 0.0,
            ..DriftFile::default()
        },
    };
    let d = &d;
    let drift = Drift {
        speed_sigma_mps: c.range(
            "wind.drift.speed_sigma_mps",
            d.speed_sigma_mps,
            0.0,
            20.0,
            false,
            "m/s",
        )?,
        speed_tau_s: c.positive("wind.drift.speed_tau_s", d.speed_tau_s, 0.1, 1e6, "s")?,
        direction_sigma_rad: c
            .range(
                "wind.drift.direction_sigma_deg",
                d.direction_sigma_deg,
                0.0,
                180.0,
                false,
                "deg",
            )?
            .to_radians(),
        direction_tau_s: c.positive(
            "wind.drift.direction_tau_s",
            d.direction_tau_s,
            0.1,
            1e6,
            "s",
        )?,
    };
    let turbulence = match &w
        .turbulence
        .clone()
        .unwrap_or_else(WindFile::default_turbulence)
    {
        TurbulenceFile::None => None,
        TurbulenceFile::Dryden {
            intensity,
            severity,
            iec_category,
            length_scale_m,
        } => {
            let given =
                intensity.is_some() as u8 + severity.is_some() as u8 + iec_category.is_some() as u8;
            if given != 1 {
                return Err(c.fail(
                    "wind.turbulence",
                    format!("{given} of intensity, severity, iec_category"),
                    "give exactly one of intensity, severity or iec_category",
                ));
            }
            let sigma = if let Some(i) = intensity {
                Sigma::Intensity(c.range(
                    "wind.turbulence.intensity",
                    *i,
                    0.0,
                    1.0,
                    false,
                    "(sigma / mean speed)",
                )?)
            } else if let Some(s) = severity {
                let kt = match s.as_str() {
                    "light" => 15.0,
                    "moderate" => 30.0,
                    "severe" => 45.0,
                    _ => {
                        return Err(c.fail(
                            "wind.turbulence.severity",
                            format!("\"{s}\""),
                            "must be \"light\", \"moderate\" or \"severe\"",
                        ))
                    }
                };
                Sigma::W20(kt * 0.514444)
            } else {
                let s = iec_category.as_deref().unwrap_or("");
                let Some(&(_, i_ref)) = IEC_CATEGORIES.iter().find(|(n, _)| *n == s) else {
                    return Err(c.fail(
                        "wind.turbulence.iec_category",
                        format!("\"{s}\""),
                        "must be \"A+\", \"A\", \"B\" or \"C\" (IEC 61400-1)",
                    ));
                };
                Sigma::Iec { i_ref }
            };
            let length_m = match length_scale_m {
                Some(l) => Some(c.range(
                    "wind.turbulence.length_scale_m",
                    *l,
                    1.0,
                    10_000.0,
                    false,
                    "m",
                )?),
                None => None,
            };
            Some(Turbulence { sigma, length_m })
        }
    };
    let gusts = match &w.gusts {
        None => None,
        Some(g) => Some(Gusts {
            rate_per_s: c.range(
                "wind.gusts.rate_per_hour",
                g.rate_per_hour,
                0.0,
                3600.0,
                false,
                "1/h",
            )? / 3600.0,
            amplitude_mps: c.range(
                "wind.gusts.amplitude_mps",
                g.amplitude_mps,
                0.0,
                30.0,
                false,
                "m/s",
            )?,
            duration_s: c.positive("wind.gusts.duration_s", g.duration_s, 0.1, 600.0, "s")?,
        }),
    };
    if let Some(g) = &gusts {
        // Gusts do not overlap, so at rate * duration >= 1 they would have
        // to follow each other without a gap to arrive at the rate asked.
        if g.rate_per_s * g.duration_s >= 1.0 {
            return Err(c.fail(
                "wind.gusts.rate_per_hour",
                g.rate_per_s * 3600.0,
                format!(
                    "must be below 3600 / duration_s = {:.1} per hour: gusts of {} s do not overlap",
                    3600.0 / g.duration_s,
                    g.duration_s
                ),
            ));
        }
    }
    Ok(Climate {
        measured: measured.map(std::sync::Arc::new),
        speed,
        direction,
        drift,
        turbulence,
        gusts,
    })
}

/// The tether of `[tether]`, if any (the stability check needs the mass and
/// comes with `check_tether`, once the plan is built).
pub fn tether(c: &Check, t: &Option<TetherFile>, design: &Design) -> Result<Option<Tether>> {
    let Some(t) = t else { return Ok(None) };
    let anchor = match (&t.anchor_m, &t.anchor_path_m, t.anchor_speed_mps) {
        (Some(p), None, None) => {
            for (i, x) in p.iter().enumerate() {
                c.range(&format!("tether.anchor_m[{i}]"), *x, -1e7, 1e7, false, "m")?;
            }
            Anchor::Fixed(*p)
        }
        (None, Some(pts), Some(v)) => {
            if pts.len() < 2 || pts.len() > 10_000 {
                return Err(c.fail(
                    "tether.anchor_path_m",
                    format!("{} points", pts.len()),
                    "must have 2 to 10000 points",
                ));
            }
            for (i, p) in pts.iter().enumerate() {
                for (j, x) in p.iter().enumerate() {
                    c.range(&format!("tether.anchor_path_m[{i}][{j}]"), *x, -1e7, 1e7, false, "m")?;
                }
            }
            Anchor::Towed {
                points_m: pts.clone(),
                speed_mps: c.range("tether.anchor_speed_mps", v, 0.0, 40.0, false, "m/s")?,
            }
        }
        _ => {
            return Err(c.fail(
                "tether",
                "anchor",
                "give anchor_m = [x, y] for a fixed anchor, or anchor_path_m = [[x, y], ...] with anchor_speed_mps for a towed one",
            ))
        }
    };
    let hull_len = 2.0 * design.hull.semi_length_m;
    Ok(Some(Tether {
        anchor,
        attach_from_nose_m: c.range(
            "tether.attach_from_nose_m",
            t.attach_from_nose_m,
            0.0,
            hull_len,
            false,
            "m (on the hull)",
        )?,
        length_m: match t.length_m {
            Some(l) => Some(c.range(
                "tether.length_m",
                l,
                crate::model::tether::MIN_LENGTH_M,
                t.max_length_m,
                false,
                "m (within the drum, max_length_m)",
            )?),
            None => None,
        },
        max_length_m: c.range(
            "tether.max_length_m",
            t.max_length_m,
            design.altitude_m,
            1e5,
            true,
            "m (longer than the altitude)",
        )?,
        ea_n: c.positive("tether.ea_n", t.ea_n, 1.0, 1e9, "N")?,
        damping_n_s_per_m: c.range(
            "tether.damping_n_s_per_m",
            t.damping_n_s_per_m,
            0.0,
            1e7,
            false,
            "N s/m",
        )?,
        diameter_m: c.range("tether.diameter_m", t.diameter_m, 0.0, 0.1, false, "m")?,
        drag_coefficient: c.range(
            "tether.drag_coefficient",
            t.drag_coefficient,
            0.0,
            3.0,
            false,
            "",
        )?,
        free_lift_n: c.positive("tether.free_lift_n", t.free_lift_n, 0.1, 1e6, "N")?,
        reel_speed_mps: c.range(
            "tether.reel_speed_mps",
            t.reel_speed_mps,
            0.0,
            20.0,
            false,
            "m/s",
        )?,
        reel_accel_mps2: c.range(
            "tether.reel_accel_mps2",
            t.reel_accel_mps2,
            0.0,
            20.0,
            false,
            "m/s^2",
        )?,
        // Electric winches convert at 0.6 to 0.95; below 5 % the winch's
        // energy would be mostly loss and its figure meaningless.
        winch_efficiency: c.range(
            "tether.winch_efficiency",
            t.winch_efficiency,
            0.05,
            1.0,
            true,
            "",
        )?,
        regenerative: t.regenerative,
    }))
}

/// Largest omega dt of the tether's spring on the aerostat: RK4 is stable
/// to 2.8, and accurate (a few per mille per period) below 1.
pub const TETHER_MAX_OMEGA_DT: f64 = 1.0;

/// Refuses a step the tether's stiffness or damping would make inaccurate:
/// the line's spring k = EA / L0 at its shortest (the altitude) on the
/// aerostat's effective mass at the attachment point,
/// m_eff = 1 / (1 / m_lateral + arm^2 / I), must keep omega dt = sqrt(k /
/// m_eff) dt and the damping's c dt / m_eff within `TETHER_MAX_OMEGA_DT`.
pub fn check_tether(c: &Check, plan: &crate::model::Plan) -> Result<()> {
    let Some(t) = &plan.tether else { return Ok(()) };
    check_reach(c, plan, t)?;
    let m = &plan.mass;
    let lateral = (m.mass_kg + m.added_lateral_kg).min(m.mass_kg + m.added_axial_kg);
    let arm = plan.design.hull.cg_from_nose_m - t.attach_from_nose_m;
    let m_eff = 1.0 / (1.0 / lateral + arm * arm / (m.inertia_kg_m2 + m.added_inertia_kg_m2));
    let k = t.ea_n
        / plan
            .design
            .altitude_m
            .max(crate::model::tether::MIN_LENGTH_M);
    let dt = plan.mission.step_s;
    let omega = (k / m_eff).sqrt();
    if omega * dt > TETHER_MAX_OMEGA_DT {
        let max_dt = TETHER_MAX_OMEGA_DT / omega;
        let max_ea = (TETHER_MAX_OMEGA_DT / dt).powi(2) * m_eff * plan.design.altitude_m;
        return Err(c.fail(
            "mission.step_s, tether.ea_n",
            format!("step_s = {dt} s with ea_n = {} N", t.ea_n),
            format!(
                "the line's spring (k = EA / altitude = {k:.0} N/m on an effective mass of {m_eff:.1} kg) oscillates at {omega:.2} rad/s, and RK4 needs omega dt <= {TETHER_MAX_OMEGA_DT} (here {:.2}): use step_s <= {max_dt:.4} s, or ea_n <= {max_ea:.3e} N (a softer line)",
                omega * dt
            ),
        ));
    }
    let rate = t.damping_n_s_per_m / m_eff;
    if rate * dt > TETHER_MAX_OMEGA_DT {
        return Err(c.fail(
            "mission.step_s, tether.damping_n_s_per_m",
            format!("step_s = {dt} s with damping_n_s_per_m = {}", t.damping_n_s_per_m),
            format!(
                "the line's damping on an effective mass of {m_eff:.1} kg decays at {rate:.1} 1/s, and RK4 needs rate dt <= {TETHER_MAX_OMEGA_DT}: use step_s <= {:.4} s or damping_n_s_per_m <= {:.0}",
                TETHER_MAX_OMEGA_DT / rate,
                TETHER_MAX_OMEGA_DT / dt * m_eff
            ),
        ));
    }
    Ok(())
}

/// Distance from `p` to the segment `a`-`b`, m.
fn to_segment(p: [f64; 2], a: [f64; 2], b: [f64; 2]) -> f64 {
    let d = [b[0] - a[0], b[1] - a[1]];
    let l2 = d[0] * d[0] + d[1] * d[1];
    let u = if l2 > 0.0 {
        (((p[0] - a[0]) * d[0] + (p[1] - a[1]) * d[1]) / l2).clamp(0.0, 1.0)
    } else {
        0.0
    };
    (p[0] - a[0] - u * d[0]).hypot(p[1] - a[1] - u * d[1])
}

/// Shortest distance between two polylines (a single point is a polyline
/// of one segment of length 0), m.
fn polyline_gap(p: &[[f64; 2]], q: &[[f64; 2]]) -> f64 {
    let segs = |v: &[[f64; 2]]| -> Vec<([f64; 2], [f64; 2])> {
        if v.len() == 1 {
            vec![(v[0], v[0])]
        } else {
            v.windows(2).map(|w| (w[0], w[1])).collect()
        }
    };
    let mut best = f64::INFINITY;
    for (a, b) in segs(p) {
        for (c, d) in segs(q) {
            let side = |p: [f64; 2], s: [f64; 2], e: [f64; 2]| {
                (e[0] - s[0]) * (p[1] - s[1]) - (e[1] - s[1]) * (p[0] - s[0])
            };
            let crosses =
                side(c, a, b) * side(d, a, b) < 0.0 && side(a, c, d) * side(b, c, d) < 0.0;
            if crosses {
                return 0.0;
            }
            // Two segments that do not cross are closest at an end point.
            for (x, (s0, s1)) in [(a, (c, d)), (b, (c, d)), (c, (a, b)), (d, (a, b))] {
                best = best.min(to_segment(x, s0, s1));
            }
        }
    }
    best
}

/// Refuses an anchor the line cannot reach the path from: the ground
/// distance from the anchor (or the towing vehicle's path) to the mission
/// path must be within sqrt(L^2 - h^2), with L the drum's length stretched
/// by the free lift (L_max (1 + F_lift / EA)) and h the altitude.
fn check_reach(c: &Check, plan: &crate::model::Plan, t: &Tether) -> Result<()> {
    let stretched = t.max_length_m * (1.0 + t.free_lift_n / t.ea_n);
    let h = plan.design.altitude_m;
    let reach = (stretched * stretched - h * h).max(0.0).sqrt();
    let (field, anchor): (&str, Vec<[f64; 2]>) = match &t.anchor {
        Anchor::Fixed(p) => ("tether.anchor_m", vec![*p]),
        Anchor::Towed { points_m, .. } => ("tether.anchor_path_m", points_m.clone()),
    };
    let gap = polyline_gap(&anchor, &plan.path.waypoints);
    if gap > reach {
        return Err(c.fail(
            field,
            format!("{gap:.1} m from the path"),
            format!(
                "must be within the line's reach of the path: {reach:.1} m on the ground \
                 (max_length_m = {} m, stretched by the free lift to {stretched:.1} m, at an altitude of {h} m); \
                 move the anchor or lengthen max_length_m",
                t.max_length_m
            ),
        ));
    }
    Ok(())
}

/// Default measurement height of a record, m (the standard 10 m of
/// meteorological stations and of EPW files).
pub const RECORD_HEIGHT_DEFAULT_M: f64 = 10.0;

/// Reads and checks the record of a measured climate.
fn measured(
    c: &Check,
    w: &WindFile,
    altitude_m: f64,
    mission_s: f64,
    base_dir: &std::path::Path,
) -> Result<Measured> {
    let Some(file) = &w.file else {
        return Err(c.fail(
            "wind.file",
            "missing",
            "a measured climate needs the record's file (CSV or EPW), relative to the scenario or absolute",
        ));
    };
    let format = match w.format.as_deref() {
        None => None,
        Some("csv") => Some(Format::Csv),
        Some("epw") => Some(Format::Epw),
        Some(other) => {
            return Err(c.fail(
                "wind.format",
                format!("\"{other}\""),
                "must be \"csv\" or \"epw\"",
            ))
        }
    };
    let profile = shear(c, w)?;
    flight_height(c, altitude_m, &profile)?;
    let h = height(c, w.height_m.unwrap_or(RECORD_HEIGHT_DEFAULT_M), &profile)?;
    let bridge_gap_s = match w.bridge_gap_s {
        Some(g) => Some(c.range("wind.bridge_gap_s", g, 0.0, 1e7, false, "s")?),
        None => None,
    };
    let window =
        Window::parse(w.months.as_deref(), w.hours.as_deref()).map_err(|(field, why)| {
            let value = if field == "months" {
                &w.months
            } else {
                &w.hours
            };
            c.fail(
                &format!("wind.{field}"),
                format!("\"{}\"", value.as_deref().unwrap_or("")),
                why,
            )
        })?;
    let path = base_dir.join(file);
    let record = crate::model::wind::record::read(
        &path,
        &path.display().to_string(),
        format,
        &ReadOptions {
            bridge_gap_s,
            record_start: w.record_start.clone(),
        },
    )
    .map_err(|e| match e {
        Error::Io { path, source } => c.fail(
            "wind.file",
            format!("\"{file}\""),
            format!("cannot read {}: {source}", path.display()),
        ),
        other => other,
    })?;
    if !window.is_all() && !record.calendar {
        return Err(c.fail(
            if w.months.is_some() { "wind.months" } else { "wind.hours" },
            format!(
                "\"{}\"",
                w.months.as_deref().or(w.hours.as_deref()).unwrap_or("")
            ),
            format!(
                "{} gives times in seconds without a calendar; give wind.record_start (the local time of time_s = 0) to select months or hours",
                path.display()
            ),
        ));
    }
    Measured::new(record, h, altitude_m, profile, window, mission_s)
        .map_err(|why| c.fail("wind.file", format!("\"{file}\""), why))
}

fn path(c: &Check, p: &PathFile) -> Result<Path> {
    let corridor = c.positive(
        "path.corridor_half_width_m",
        p.corridor_half_width_m
            .unwrap_or(super::file::CORRIDOR_DEFAULT_M),
        0.1,
        1e4,
        "m",
    )?;
    let kind = p.kind.as_deref().unwrap_or("survey");
    let survey_fields = [
        ("origin_m", p.origin_m.is_some()),
        ("length_m", p.length_m.is_some()),
        ("width_m", p.width_m.is_some()),
        ("line_spacing_m", p.line_spacing_m.is_some()),
        ("orientation_deg", p.orientation_deg.is_some()),
    ];
    match kind {
        "survey" => {
            if p.points_m.is_some() {
                return Err(c.fail(
                    "path.points_m",
                    "given",
                    "belongs to kind = \"waypoints\"; a survey is set by origin_m, length_m, width_m, line_spacing_m and orientation_deg",
                ));
            }
            let (length, width, spacing) = super::file::SURVEY_DEFAULT;
            let origin_m = p.origin_m.unwrap_or([0.0, 0.0]);
            for (i, v) in origin_m.iter().enumerate() {
                c.range(&format!("path.origin_m[{i}]"), *v, -1e6, 1e6, false, "m")?;
            }
            let s = Survey {
                origin_m,
                length_m: c.positive(
                    "path.length_m",
                    p.length_m.unwrap_or(length),
                    1.0,
                    1e5,
                    "m",
                )?,
                width_m: c.range(
                    "path.width_m",
                    p.width_m.unwrap_or(width),
                    0.0,
                    1e5,
                    false,
                    "m",
                )?,
                line_spacing_m: c.positive(
                    "path.line_spacing_m",
                    p.line_spacing_m.unwrap_or(spacing),
                    0.1,
                    1e5,
                    "m",
                )?,
                orientation_rad: c
                    .range(
                        "path.orientation_deg",
                        p.orientation_deg.unwrap_or(0.0),
                        -360.0,
                        360.0,
                        false,
                        "deg",
                    )?
                    .to_radians(),
            };
            if s.width_m > 0.0 && s.line_spacing_m > s.width_m {
                return Err(c.fail(
                    "path.line_spacing_m",
                    s.line_spacing_m,
                    format!(
                        "must be at most path.width_m = {} (a larger spacing gives a single line; set width_m = 0 for one line)",
                        s.width_m
                    ),
                ));
            }
            if s.width_m / s.line_spacing_m > 1000.0 {
                return Err(c.fail(
                    "path.line_spacing_m",
                    s.line_spacing_m,
                    "must give at most 1000 survey lines across path.width_m",
                ));
            }
            Ok(Path {
                waypoints: s.waypoints(),
                corridor_half_width_m: corridor,
            })
        }
        "waypoints" => {
            if let Some((name, _)) = survey_fields.iter().find(|f| f.1) {
                return Err(c.fail(
                    &format!("path.{name}"),
                    "given",
                    "belongs to kind = \"survey\"; a waypoint path is set by points_m",
                ));
            }
            let Some(points_m) = &p.points_m else {
                return Err(c.fail(
                    "path.points_m",
                    "missing",
                    "kind = \"waypoints\" needs points_m, 2 to 10000 points [x, y] in m",
                ));
            };
            if points_m.len() < 2 || points_m.len() > 10_000 {
                return Err(c.fail(
                    "path.points_m",
                    format!("{} points", points_m.len()),
                    "must have 2 to 10000 points",
                ));
            }
            for (i, pt) in points_m.iter().enumerate() {
                for (j, v) in pt.iter().enumerate() {
                    c.range(
                        &format!("path.points_m[{i}][{j}]"),
                        *v,
                        -1e6,
                        1e6,
                        false,
                        "m",
                    )?;
                }
                if i > 0 {
                    let q = points_m[i - 1];
                    if ((pt[0] - q[0]).powi(2) + (pt[1] - q[1]).powi(2)).sqrt() < 1e-3 {
                        return Err(c.fail(
                            &format!("path.points_m[{i}]"),
                            format!("{pt:?}"),
                            "must differ from the previous point (segments need a length)",
                        ));
                    }
                }
            }
            Ok(Path {
                waypoints: points_m.clone(),
                corridor_half_width_m: corridor,
            })
        }
        other => Err(c.fail(
            "path.kind",
            format!("\"{other}\""),
            "must be \"survey\" or \"waypoints\"",
        )),
    }
}

fn gains(c: &Check, g: &ControlFile, design: &Design) -> Result<Gains> {
    let mode = match g.mode.as_str() {
        "engines" => Mode::Engines,
        "sail" => Mode::Sail,
        "combined" => Mode::Combined,
        other => {
            return Err(c.fail(
                "control.mode",
                format!("\"{other}\""),
                "must be \"engines\", \"sail\" or \"combined\"",
            ))
        }
    };
    let sails = &design.sails;
    if mode == Mode::Sail && (sails.count == 0 || sails.chord_m * sails.span_m <= 0.0) {
        return Err(c.fail(
            "control.mode",
            "\"sail\"",
            "needs sails, but the design has none (aerostat.sails.count = 0 or scale = 0); use \"engines\" or give the design sails",
        ));
    }
    if mode == Mode::Sail && sails.max_angle_rad <= 0.0 {
        return Err(c.fail(
            "aerostat.sails.max_angle_deg",
            0,
            "must be above 0 deg when control.mode = \"sail\": the sail is the only actuator and must be able to turn",
        ));
    }
    Ok(Gains {
        mode,
        q: c.range("control.q", g.q, 0.0, 1e3, false, "m^2/W")?,
        speed_mps: c.positive("control.speed_mps", g.speed_mps, 0.01, 30.0, "m/s")?,
        lookahead_m: c.positive("control.lookahead_m", g.lookahead_m, 0.1, 1e4, "m")?,
        velocity_gain_per_s: c.positive(
            "control.velocity_gain_per_s",
            g.velocity_gain_per_s,
            1e-3,
            10.0,
            "1/s",
        )?,
        max_force_n: match g.max_force_n {
            Some(f) => c.positive("control.max_force_n", f, 0.1, 1e6, "N")?,
            None => 2.0 * design.engines.max_thrust_n,
        },
        heading_frequency_rad_s: c.positive(
            "control.heading_frequency_rad_s",
            g.heading_frequency_rad_s,
            1e-3,
            20.0,
            "rad/s",
        )?,
        heading_damping: c.positive("control.heading_damping", g.heading_damping, 0.01, 5.0, "")?,
        max_hull_angle_rad: c
            .range(
                "control.max_hull_angle_deg",
                g.max_hull_angle_deg,
                0.0,
                90.0,
                false,
                "deg",
            )?
            .to_radians(),
        max_yaw_rate_rad_s: c
            .positive(
                "control.max_yaw_rate_deg_s",
                g.max_yaw_rate_deg_s,
                0.1,
                180.0,
                "deg/s",
            )?
            .to_radians(),
        max_yaw_accel_rad_s2: c
            .positive(
                "control.max_yaw_accel_deg_s2",
                g.max_yaw_accel_deg_s2,
                0.01,
                360.0,
                "deg/s^2",
            )?
            .to_radians(),
        turn_accel_mps2: c.positive(
            "control.turn_accel_mps2",
            g.turn_accel_mps2,
            1e-3,
            10.0,
            "m/s^2",
        )?,
        abandon_after_s: match c.range(
            "control.abandon_after_s",
            g.abandon_after_s,
            0.0,
            86400.0,
            false,
            "s",
        )? {
            0.0 => None,
            s => Some(s),
        },
    })
}

fn mission(c: &Check, m: &MissionFile) -> Result<Mission> {
    let step = c.positive("mission.step_s", m.step_s, 1e-5, 1.0, "s")?;
    let duration = c.range(
        "mission.duration_s",
        m.duration_s,
        step,
        86_400.0,
        false,
        "s (at least one step)",
    )?;
    let period = c.range(
        "mission.control_period_s",
        m.control_period_s,
        step,
        10.0,
        false,
        "s (at least mission.step_s)",
    )?;
    let ratio = period / step;
    if (ratio - ratio.round()).abs() > 1e-6 * ratio {
        return Err(c.fail(
            "mission.control_period_s",
            period,
            format!("must be a whole multiple of mission.step_s = {step} s"),
        ));
    }
    if duration / step > 4e9 {
        return Err(c.fail(
            "mission.duration_s",
            duration,
            format!("over mission.step_s = {step} gives more than 4e9 steps; shorten the mission or lengthen the step"),
        ));
    }
    Ok(Mission {
        duration_s: duration,
        step_s: step,
        control_period_s: period,
    })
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
    Ok(Model {
        tether: tether(c, &f.tether, &design)?,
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
