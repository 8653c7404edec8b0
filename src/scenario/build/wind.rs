//! The wind: a parametric climate (IEC classes, Weibull, the Dryden or
//! Kaimal turbulence, gusts) or a measured record and its shear.

use super::*;

/// IEC 61400-1 wind classes: reference speed V_ref, m/s (the annual mean at
/// hub height is 0.2 V_ref, Rayleigh distributed).
pub const IEC_CLASSES: [(&str, f64); 3] = [("I", 50.0), ("II", 42.5), ("III", 37.5)];

/// IEC 61400-1 turbulence categories: reference intensity I_ref at 15 m/s.
pub const IEC_CATEGORIES: [(&str, f64); 4] = [("A+", 0.18), ("A", 0.16), ("B", 0.14), ("C", 0.12)];

/// The wind profile of `[wind]`: log law by default.
pub(super) fn shear(c: &Check, w: &WindFile) -> Result<Shear> {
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
pub(super) fn height(c: &Check, v: f64, shear: &Shear) -> Result<f64> {
    c.positive("wind.height_m", v, shear.min_height_m(), MAX_HEIGHT_M, "m")
}

/// The flight altitude where a wind profile carries the wind to it: above
/// the profile's lowest height (twice the roughness length, at least
/// 0.5 m), where the log law is defined.
pub(super) fn flight_height(c: &Check, altitude_m: f64, shear: &Shear) -> Result<()> {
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

pub(super) fn climate(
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

/// Default measurement height of a record, m (the standard 10 m of
/// meteorological stations and of EPW files).
pub const RECORD_HEIGHT_DEFAULT_M: f64 = 10.0;

/// Reads and checks the record of a measured climate.
pub(super) fn measured(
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
