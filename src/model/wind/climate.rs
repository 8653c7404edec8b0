//! Wind climates and the per-trajectory draws from them.
//!
//! A climate says how the mean wind of a trajectory is distributed (Weibull
//! or fixed speed; von Mises, sector or fixed direction), how it drifts
//! (Ornstein-Uhlenbeck in speed and direction), how turbulent it is (Dryden,
//! MIL-F-8785C) and how often 1-cosine gusts arrive. Everything that is
//! constant over one trajectory is drawn and reduced to filter coefficients
//! here, once, in f64 ([`TrajectoryWind`]); both engines receive the same
//! numbers, the GPU as f32.

use super::measured::{Measured, RecordStart};
use super::philox::{self, stream};
use std::f64::consts::PI;

/// Distribution of the per-trajectory mean wind speed.
#[derive(Clone, Debug, PartialEq)]
pub enum MeanSpeed {
    /// Every trajectory sees this speed, m/s.
    Fixed(f64),
    /// Weibull with shape `k` and scale `c` (m/s): mean = c Gamma(1 + 1/k).
    /// A fraction `calm_frac` of trajectories is calm instead, with a speed
    /// uniform below `calm_below_mps` (as a wind atlas separates calms
    /// before fitting the Weibull to the rest).
    Weibull {
        k: f64,
        c_mps: f64,
        calm_frac: f64,
        calm_below_mps: f64,
    },
}

/// Distribution of the per-trajectory mean wind direction (meteorological:
/// where the wind blows from, clockwise from north).
#[derive(Clone, Debug, PartialEq)]
pub enum Direction {
    Fixed {
        from_rad: f64,
    },
    /// Von Mises around `mean_from_rad` with concentration `kappa`.
    VonMises {
        mean_from_rad: f64,
        kappa: f64,
    },
    /// A wind rose: sector i is centred on i * 360/n deg from north, with
    /// relative weight `weights[i]`; uniform within a sector.
    Sectors {
        weights: Vec<f64>,
    },
}

/// Slow Ornstein-Uhlenbeck drift of speed and direction.
#[derive(Clone, Debug, PartialEq)]
pub struct Drift {
    pub speed_sigma_mps: f64,
    pub speed_tau_s: f64,
    pub direction_sigma_rad: f64,
    pub direction_tau_s: f64,
}

/// How turbulence intensity is specified.
#[derive(Clone, Debug, PartialEq)]
pub enum Sigma {
    /// sigma = I * U for the trajectory's mean speed U.
    Intensity(f64),
    /// MIL-F-8785C low-altitude model from the wind at 20 ft, m/s
    /// (light 15 kt, moderate 30 kt, severe 45 kt).
    W20(f64),
    /// IEC 61400-1 normal turbulence model: sigma = I_ref (0.75 U + 5.6).
    Iec { i_ref: f64 },
}

impl Sigma {
    /// The lateral standard deviation over the longitudinal: 0.8 in IEC
    /// 61400-1's turbulence model (sigma_2 = 0.8 sigma_1, Kaimal spectra,
    /// annex C), 1 in MIL-F-8785C's low-altitude Dryden model and for a
    /// given intensity (isotropic turbulence).
    pub fn lateral_ratio(&self) -> f64 {
        match self {
            Sigma::Iec { .. } => 0.8,
            Sigma::Intensity(_) | Sigma::W20(_) => 1.0,
        }
    }

    /// The vertical standard deviation over the longitudinal at `h_m`:
    /// 0.5 in IEC 61400-1 (sigma_3), (0.177 + 0.000823 h)^0.4 (h in ft) in
    /// MIL-F-8785C's low-altitude model (sigma_w = 0.1 W20, sigma_u =
    /// sigma_w / that), 1 for a given intensity.
    pub fn vertical_ratio(&self, h_m: f64) -> f64 {
        match self {
            Sigma::Iec { .. } => 0.5,
            Sigma::W20(_) => {
                let h_ft = (h_m / 0.3048).clamp(10.0, 1000.0);
                (0.177 + 0.000823 * h_ft).powf(0.4)
            }
            Sigma::Intensity(_) => 1.0,
        }
    }
}

/// Dryden turbulence.
#[derive(Clone, Debug, PartialEq)]
pub struct Turbulence {
    pub sigma: Sigma,
    /// Length scale L_u = L_v, m; `None` for MIL-F-8785C at the altitude.
    pub length_m: Option<f64>,
}

/// Discrete 1-cosine gusts along the mean wind.
#[derive(Clone, Debug, PartialEq)]
pub struct Gusts {
    /// Mean arrival rate, 1/s (gusts do not overlap; `gust_start_probability`).
    pub rate_per_s: f64,
    /// Nominal peak amplitude, m/s; each gust draws 0.5..1.5 times this.
    pub amplitude_mps: f64,
    /// Duration of one gust, s.
    pub duration_s: f64,
}

/// A wind climate.
#[derive(Clone, Debug, PartialEq)]
pub struct Climate {
    /// A measured record, which replaces `speed` and `direction`: each
    /// trajectory starts at a time drawn in the record and follows it.
    pub measured: Option<std::sync::Arc<Measured>>,
    pub speed: MeanSpeed,
    pub direction: Direction,
    pub drift: Drift,
    pub turbulence: Option<Turbulence>,
    pub gusts: Option<Gusts>,
}

/// Per-trajectory constants of the wind generator (f64 master copy).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct TrajectoryWind {
    /// Mean speed U, m/s.
    pub mean_speed_mps: f64,
    /// Mean direction the wind blows from, rad clockwise from north.
    pub from_rad: f64,
    /// OU speed drift: x+ = a x + b n.
    pub drift_speed_a: f64,
    pub drift_speed_b: f64,
    pub drift_speed_sigma: f64,
    /// OU direction drift, rad.
    pub drift_dir_a: f64,
    pub drift_dir_b: f64,
    pub drift_dir_sigma: f64,
    /// Longitudinal Dryden AR(1): u+ = a u + b n, stationary sigma_u.
    pub turb_u_a: f64,
    pub turb_u_b: f64,
    pub turb_u_sigma: f64,
    /// Lateral Dryden in scaled states (unit stationary covariance):
    /// x+ = Phi x + L n, output `turb_v_gain * (x1 + sqrt(3) x2)`.
    pub turb_v_phi: [f64; 4],
    pub turb_v_chol: [f64; 3],
    pub turb_v_gain: f64,
    /// Vertical Dryden in the lateral's form (`turb_w` in the generator),
    /// with L_w and sigma_w (`Sigma::vertical_ratio`).
    pub turb_w_phi: [f64; 4],
    pub turb_w_chol: [f64; 3],
    pub turb_w_gain: f64,
    /// Probability that a gust starts in one step.
    pub gust_p: f64,
    pub gust_amplitude_mps: f64,
    pub gust_duration_s: f64,
    /// Parameter uncertainty: mass and drag scale factors.
    pub mass_scale: f64,
    pub drag_scale: f64,
    /// Where the trajectory starts in a measured record.
    pub record: Option<RecordStart>,
}

/// MIL-F-8785C low-altitude length scale and sigma factor at `h_m`.
/// Returns (L in m, sigma / W20). The low-altitude formulas hold below
/// 1000 ft; above that skysail holds the 1000 ft values.
pub fn mil_low_altitude(h_m: f64) -> (f64, f64) {
    let h_ft = (h_m / 0.3048).clamp(10.0, 1000.0);
    let d = 0.177 + 0.000823 * h_ft;
    let l_ft = h_ft / d.powf(1.2);
    (l_ft * 0.3048, 0.1 / d.powf(0.4))
}

/// Exact discretisation of the lateral Dryden filter with w0 = U / L_v over
/// `dt`, in states scaled to unit stationary variance (MODEL.md section 7):
/// returns (Phi row-major, lower Cholesky factor (l11, l21, l22) of Q).
pub fn dryden_lateral(w0: f64, dt: f64) -> ([f64; 4], [f64; 3]) {
    let x = w0 * dt;
    let e = (-x).exp();
    // Phi of the unscaled companion form, conjugated by D = diag(2 w0^1.5, 2 w0^0.5).
    let phi = [e * (1.0 + x), e * x, -e * x, e * (1.0 - x)];
    // Scaled P_inf = I, so Q = I - Phi Phi^T.
    let q11 = 1.0 - (phi[0] * phi[0] + phi[1] * phi[1]);
    let q12 = -(phi[0] * phi[2] + phi[1] * phi[3]);
    let q22 = 1.0 - (phi[2] * phi[2] + phi[3] * phi[3]);
    let l11 = q11.max(0.0).sqrt();
    let l21 = if l11 > 0.0 { q12 / l11 } else { 0.0 };
    let l22 = (q22 - l21 * l21).max(0.0).sqrt();
    (phi, [l11, l21, l22])
}

/// Best & Fisher (1979) rejection sampler for the von Mises distribution.
fn von_mises(key: [u32; 2], trajectory: u32, mean: f64, kappa: f64) -> f64 {
    if kappa < 1e-6 {
        let r = philox::draw(key, trajectory, stream::TRAJECTORY, 1);
        return mean + 2.0 * PI * philox::uniform01(r[0]);
    }
    let tau = 1.0 + (1.0 + 4.0 * kappa * kappa).sqrt();
    let rho = (tau - (2.0 * tau).sqrt()) / (2.0 * kappa);
    let r = (1.0 + rho * rho) / (2.0 * rho);
    for attempt in 0..64 {
        let d = philox::draw(key, trajectory, stream::TRAJECTORY, 8 + attempt);
        let z = (PI * philox::uniform01(d[0])).cos();
        let f = (1.0 + r * z) / (r + z);
        let c = kappa * (r - f);
        let u2 = philox::uniform_open0(d[1]);
        if c * (2.0 - c) - u2 > 0.0 || (c / u2).ln() + 1.0 - c >= 0.0 {
            let s = if philox::uniform01(d[2]) < 0.5 {
                -1.0
            } else {
                1.0
            };
            return mean + s * f.clamp(-1.0, 1.0).acos();
        }
    }
    mean
}

/// Parameter uncertainty of a run.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Uncertainty {
    /// Standard deviation of the mass scale factor 1 + sigma n, n a normal
    /// clipped to [-3, 3].
    pub mass_sigma: f64,
    /// Standard deviation of the drag (P1) scale factor, clipped the same way.
    pub drag_sigma: f64,
}

impl Climate {
    /// Draws the mean speed of `trajectory` (m/s).
    pub fn sample_speed(&self, key: [u32; 2], trajectory: u32) -> f64 {
        let r = philox::draw(key, trajectory, stream::TRAJECTORY, 0);
        match self.speed {
            MeanSpeed::Fixed(u) => u,
            MeanSpeed::Weibull {
                k,
                c_mps,
                calm_frac,
                calm_below_mps,
            } => {
                let u = philox::uniform_open0(r[0]);
                if u <= calm_frac {
                    calm_below_mps * u / calm_frac
                } else {
                    c_mps * (-((u - calm_frac) / (1.0 - calm_frac)).ln()).powf(1.0 / k)
                }
            }
        }
    }

    /// Draws the mean from-direction of `trajectory` (rad, clockwise from north, 0..2 pi).
    pub fn sample_direction(&self, key: [u32; 2], trajectory: u32) -> f64 {
        let r = philox::draw(key, trajectory, stream::TRAJECTORY, 0);
        let a = match &self.direction {
            Direction::Fixed { from_rad } => *from_rad,
            Direction::VonMises {
                mean_from_rad,
                kappa,
            } => von_mises(key, trajectory, *mean_from_rad, *kappa),
            Direction::Sectors { weights } => {
                let total: f64 = weights.iter().sum();
                let u = philox::uniform01(r[1]) * total;
                let mut acc = 0.0;
                let mut sector = weights.len() - 1;
                for (i, w) in weights.iter().enumerate() {
                    acc += w;
                    if u < acc {
                        sector = i;
                        break;
                    }
                }
                let width = 2.0 * PI / weights.len() as f64;
                let inner =
                    philox::uniform01(philox::draw(key, trajectory, stream::TRAJECTORY, 1)[1]);
                (sector as f64 - 0.5 + inner) * width
            }
        };
        a.rem_euclid(2.0 * PI)
    }

    /// Everything constant over one trajectory, drawn from the climate.
    pub fn trajectory(
        &self,
        key: [u32; 2],
        trajectory: u32,
        dt: f64,
        altitude_m: f64,
        uncertainty: &Uncertainty,
    ) -> TrajectoryWind {
        // A measured climate's trajectory mean is the record's time-mean
        // over the mission from its drawn start.
        let start = self
            .measured
            .as_ref()
            .map(|m| (m.draw_start(key, trajectory), m));
        let (u, from) = match start {
            Some((s, m)) => m.mean_over(s.start_s, m.mission_s),
            None => (
                self.sample_speed(key, trajectory),
                self.sample_direction(key, trajectory),
            ),
        };
        let r = philox::draw(key, trajectory, stream::TRAJECTORY, 0);
        let (n_mass, n_drag) = philox::normal_pair::<f64>(r[2], r[3]);
        let factor = |sigma: f64, n: f64| 1.0 + sigma * n.clamp(-3.0, 3.0);

        let ou = |sigma: f64, tau: f64| {
            if sigma <= 0.0 || tau <= 0.0 {
                (1.0, 0.0)
            } else {
                let a = (-dt / tau).exp();
                (a, sigma * (1.0 - a * a).sqrt())
            }
        };
        let (dsa, dsb) = ou(self.drift.speed_sigma_mps, self.drift.speed_tau_s);
        let (dda, ddb) = ou(self.drift.direction_sigma_rad, self.drift.direction_tau_s);

        let mut w = TrajectoryWind {
            mean_speed_mps: u,
            from_rad: from,
            drift_speed_a: dsa,
            drift_speed_b: dsb,
            drift_speed_sigma: if dsb > 0.0 {
                self.drift.speed_sigma_mps
            } else {
                0.0
            },
            drift_dir_a: dda,
            drift_dir_b: ddb,
            drift_dir_sigma: if ddb > 0.0 {
                self.drift.direction_sigma_rad
            } else {
                0.0
            },
            turb_u_a: 1.0,
            turb_v_phi: [1.0, 0.0, 0.0, 1.0],
            turb_w_phi: [1.0, 0.0, 0.0, 1.0],
            mass_scale: factor(uncertainty.mass_sigma, n_mass),
            drag_scale: factor(uncertainty.drag_sigma, n_drag),
            record: start.map(|(s, _)| s),
            ..Default::default()
        };
        if let Some(t) = &self.turbulence {
            let (l_mil, per_w20) = mil_low_altitude(altitude_m);
            let l = t.length_m.unwrap_or(l_mil);
            let sigma = match t.sigma {
                Sigma::Intensity(i) => i * u,
                Sigma::W20(w20) => per_w20 * w20,
                Sigma::Iec { i_ref } => i_ref * (0.75 * u + 5.6),
            };
            let sigma_lateral = sigma * t.sigma.lateral_ratio();
            // Taylor's frozen turbulence convected at the mean wind (MODEL.md
            // section 7); a floor keeps the filters defined in calm air.
            let convection = u.max(0.5);
            let a = (-convection * dt / l).exp();
            w.turb_u_a = a;
            w.turb_u_b = sigma * (1.0 - a * a).sqrt();
            w.turb_u_sigma = sigma;
            let (phi, chol) = dryden_lateral(convection / l, dt);
            w.turb_v_phi = phi;
            w.turb_v_chol = chol;
            w.turb_v_gain = 0.5 * sigma_lateral;
            // Vertical: L_w = h below 1000 ft (MIL-F-8785C), or the given
            // scale (isotropic), IEC's Kaimal L_3 = 0.66 Lambda_1.
            let l_w = match (t.length_m, &t.sigma) {
                (_, Sigma::Iec { .. }) => 0.66 * 0.7 * altitude_m.clamp(1.0, 60.0),
                (Some(l), _) => l,
                (None, _) => (altitude_m).clamp(10.0 * 0.3048, 1000.0 * 0.3048),
            };
            let (phi_w, chol_w) = dryden_lateral(convection / l_w, dt);
            w.turb_w_phi = phi_w;
            w.turb_w_chol = chol_w;
            w.turb_w_gain = 0.5 * sigma * t.sigma.vertical_ratio(altitude_m);
        }
        if let Some(g) = &self.gusts {
            w.gust_p = gust_start_probability(g.rate_per_s, g.duration_s, dt);
            w.gust_amplitude_mps = g.amplitude_mps;
            w.gust_duration_s = g.duration_s;
        }
        w
    }

    /// Mean of the mean-speed distribution (of the record inside its
    /// windows, for a measured climate), m/s.
    pub fn mean_speed_mps(&self) -> f64 {
        if let Some(m) = &self.measured {
            return m.mean_speed_mps();
        }
        match self.speed {
            MeanSpeed::Fixed(u) => u,
            MeanSpeed::Weibull {
                k,
                c_mps,
                calm_frac,
                calm_below_mps,
            } => {
                calm_frac * 0.5 * calm_below_mps
                    + (1.0 - calm_frac) * c_mps * gamma_fn(1.0 + 1.0 / k)
            }
        }
    }
}

/// Steps from a gust's start to the earliest step at which the next can
/// start (`wind_step` ends a gust once it has run D - dt/2).
pub fn gust_block_steps(duration_s: f64, dt: f64) -> f64 {
    (duration_s / dt).round().max(1.0)
}

/// Per-step start probability, while no gust is active, that makes gusts
/// arrive at `rate_per_s` on average. A gust blocks the next for M steps, so
/// starts form a renewal process with mean spacing (M - 1 + 1/p) dt; setting
/// that to 1/rate gives p = rate dt / (1 - rate dt (M - 1)). Validation keeps
/// rate * duration below 1, so p stays below 1.
pub fn gust_start_probability(rate_per_s: f64, duration_s: f64, dt: f64) -> f64 {
    let m = gust_block_steps(duration_s, dt);
    let x = rate_per_s * dt;
    (x / (1.0 - x * (m - 1.0))).clamp(0.0, 1.0)
}

/// Gamma function (Lanczos, g = 7), accurate to about 1e-13 for x > 0.
pub fn gamma_fn(x: f64) -> f64 {
    const C: [f64; 9] = [
        0.999_999_999_999_809_9,
        676.520_368_121_885_1,
        -1_259.139_216_722_402_8,
        771.323_428_777_653_1,
        -176.615_029_162_140_6,
        12.507_343_278_686_905,
        -0.138_571_095_265_720_12,
        9.984_369_578_019_572e-6,
        1.505_632_735_149_311_6e-7,
    ];
    if x < 0.5 {
        return PI / ((PI * x).sin() * gamma_fn(1.0 - x));
    }
    let x = x - 1.0;
    let t = x + 7.5;
    let mut a = C[0];
    for (i, c) in C.iter().enumerate().skip(1) {
        a += c / (x + i as f64);
    }
    (2.0 * PI).sqrt() * t.powf(x + 0.5) * (-t).exp() * a
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::wind::generator::{wind_init, WindParams};

    fn climate(direction: Direction) -> Climate {
        Climate {
            measured: None,
            speed: MeanSpeed::Weibull {
                k: 2.0,
                c_mps: 5.0,
                calm_frac: 0.0,
                calm_below_mps: 0.5,
            },
            direction,
            drift: Drift {
                speed_sigma_mps: 0.5,
                speed_tau_s: 300.0,
                direction_sigma_rad: 0.1,
                direction_tau_s: 600.0,
            },
            turbulence: Some(Turbulence {
                sigma: Sigma::Intensity(0.15),
                length_m: None,
            }),
            gusts: Some(Gusts {
                rate_per_s: 0.01,
                amplitude_mps: 2.0,
                duration_s: 8.0,
            }),
        }
    }

    fn streams_of(f: impl FnOnce()) -> Vec<u32> {
        philox::STREAMS.with(|s| s.borrow_mut().clear());
        f();
        let mut v = philox::STREAMS.with(|s| s.borrow().clone());
        v.sort_unstable();
        v.dedup();
        v
    }

    #[test]
    fn every_per_trajectory_draw_comes_from_stream_0() {
        let key = philox::key_for_seed(3);
        let u = Uncertainty {
            mass_sigma: 0.03,
            drag_sigma: 0.1,
        };
        for direction in [
            Direction::Fixed { from_rad: 1.0 },
            // A low concentration makes the rejection sampler retry.
            Direction::VonMises {
                mean_from_rad: 4.7,
                kappa: 0.3,
            },
            Direction::Sectors {
                weights: vec![1.0, 0.0, 2.0, 5.0],
            },
        ] {
            let c = climate(direction);
            for id in 0..200 {
                let seen = streams_of(|| {
                    c.trajectory(key, id, 0.05, 100.0, &u);
                });
                assert_eq!(seen, vec![stream::TRAJECTORY], "trajectory {id}");
            }
            // Stream 3 seeds only the initial state of the wind processes.
            let tw = c.trajectory(key, 7, 0.05, 100.0, &u);
            let p = WindParams::<f32>::new(&tw, 0.05);
            assert_eq!(
                streams_of(|| {
                    wind_init(&p, key, 7, false);
                }),
                vec![stream::INIT]
            );
        }
    }

    #[test]
    fn scale_factors_are_clipped_at_three_sigma() {
        let key = philox::key_for_seed(11);
        let u = Uncertainty {
            mass_sigma: 0.03,
            drag_sigma: 0.1,
        };
        let c = climate(Direction::Fixed { from_rad: 0.0 });
        let n = 200_000;
        let (mut at_bound, mut beyond) = (0usize, 0usize);
        for id in 0..n {
            let d = c.trajectory(key, id, 0.05, 100.0, &u).drag_scale;
            let z = (d - 1.0) / 0.1;
            if (z.abs() - 3.0).abs() < 1e-12 {
                at_bound += 1;
            } else if z.abs() > 3.0 {
                beyond += 1;
            }
        }
        assert_eq!(beyond, 0);
        // P(|n| > 3) = 0.27 %: 540 expected of 200,000, sd 23.
        assert!(
            (440..=640).contains(&at_bound),
            "{at_bound} draws at +-3 sigma"
        );
    }
}
