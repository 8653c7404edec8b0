//! Statistical checks of the wind sampler (fixed seeds, so deterministic).

use skysail::model::wind::generator::{turb_v, wind_init, wind_step, WindParams};
use skysail::model::wind::philox::key_for_seed;
use skysail::model::wind::{Climate, Direction, Drift, MeanSpeed, Sigma, Turbulence, Uncertainty};

fn turbulent_climate(length_m: f64) -> Climate {
    turbulent_climate_of(Sigma::Intensity(0.2), length_m)
}

fn turbulent_climate_of(sigma: Sigma, length_m: f64) -> Climate {
    Climate {
        measured: None,
        speed: MeanSpeed::Fixed(5.0),
        direction: Direction::Fixed { from_rad: 0.0 },
        drift: Drift {
            speed_sigma_mps: 0.0,
            speed_tau_s: 1.0,
            direction_sigma_rad: 0.0,
            direction_tau_s: 1.0,
        },
        turbulence: Some(Turbulence {
            sigma,
            length_m: Some(length_m),
        }),
        gusts: None,
    }
}

/// Longitudinal, lateral and vertical turbulence series of `n` trajectories.
type Series = Vec<(Vec<f64>, Vec<f64>, Vec<f64>)>;

fn series(n: u32, steps: u32, dt: f64, length_m: f64) -> Series {
    series_of(&turbulent_climate(length_m), n, steps, dt)
}

fn series_of(climate: &Climate, n: u32, steps: u32, dt: f64) -> Series {
    let key = key_for_seed(99);
    (0..n)
        .map(|id| {
            let tw = climate.trajectory(key, id, dt, 100.0, &Uncertainty::default());
            let p = WindParams::<f64>::new(&tw, dt);
            let mut s = wind_init(&p, key, id, true);
            let (mut u, mut v, mut w) = (Vec::new(), Vec::new(), Vec::new());
            for k in 0..steps {
                if k > 0 {
                    s = wind_step(&p, &s, key, id, k, true);
                }
                u.push(s.turb_u);
                v.push(turb_v(&p, &s));
                w.push(skysail::model::wind::generator::turb_w(&p, &s));
            }
            (u, v, w)
        })
        .collect()
}

fn autocorrelation(all: &[Vec<f64>], lag: usize) -> f64 {
    let (mut num, mut n) = (0.0, 0usize);
    for x in all {
        for i in 0..x.len() - lag {
            num += x[i] * x[i + lag];
            n += 1;
        }
    }
    num / n as f64
}

#[test]
fn dryden_matches_sigma_and_filter_autocorrelation() {
    let (dt, length, sigma, u) = (0.1, 50.0, 1.0, 5.0);
    let data = series(300, 3000, dt, length);
    let us: Vec<Vec<f64>> = data.iter().map(|d| d.0.clone()).collect();
    let vs: Vec<Vec<f64>> = data.iter().map(|d| d.1.clone()).collect();
    let var_u = autocorrelation(&us, 0);
    let var_v = autocorrelation(&vs, 0);
    assert!(
        (var_u.sqrt() / sigma - 1.0).abs() < 0.03,
        "sigma_u {}",
        var_u.sqrt()
    );
    assert!(
        (var_v.sqrt() / sigma - 1.0).abs() < 0.03,
        "sigma_v {}",
        var_v.sqrt()
    );
    for lag in [5usize, 10, 20, 40] {
        let xi = u * lag as f64 * dt / length;
        // MIL-F-8785C Dryden correlation functions.
        let ru = (-xi).exp();
        let rv = (-xi).exp() * (1.0 - 0.5 * xi);
        let got_u = autocorrelation(&us, lag) / var_u;
        let got_v = autocorrelation(&vs, lag) / var_v;
        assert!(
            (got_u - ru).abs() < 0.04,
            "lag {lag}: longitudinal {got_u} vs {ru}"
        );
        assert!(
            (got_v - rv).abs() < 0.04,
            "lag {lag}: lateral {got_v} vs {rv}"
        );
    }
}

/// IEC 61400-1's turbulence model: sigma_1 = I_ref (0.75 U + 5.6) along the
/// mean wind and sigma_2 = 0.8 sigma_1 across it, measured on the sampled
/// series (category A, U = 5 m/s: sigma_1 = 1.496 m/s).
#[test]
fn iec_turbulence_has_the_standards_sigmas() {
    let i_ref = 0.16;
    let climate = turbulent_climate_of(Sigma::Iec { i_ref }, 50.0);
    let data = series_of(&climate, 300, 3000, 0.1);
    let us: Vec<Vec<f64>> = data.iter().map(|d| d.0.clone()).collect();
    let vs: Vec<Vec<f64>> = data.iter().map(|d| d.1.clone()).collect();
    let ws: Vec<Vec<f64>> = data.iter().map(|d| d.2.clone()).collect();
    let sigma_1 = i_ref * (0.75 * 5.0 + 5.6);
    let (su, sv, sw) = (
        autocorrelation(&us, 0).sqrt(),
        autocorrelation(&vs, 0).sqrt(),
        autocorrelation(&ws, 0).sqrt(),
    );
    // sigma_3 = 0.5 sigma_1 (IEC 61400-1, Kaimal model).
    assert!(
        (sw / (0.5 * sigma_1) - 1.0).abs() < 0.03,
        "sigma_3 {sw} vs {}",
        0.5 * sigma_1
    );
    assert!(
        (su / sigma_1 - 1.0).abs() < 0.03,
        "sigma_1 {su} vs {sigma_1}"
    );
    assert!(
        (sv / (0.8 * sigma_1) - 1.0).abs() < 0.03,
        "sigma_2 {sv} vs {}",
        0.8 * sigma_1
    );
}

#[test]
fn weibull_mean_speed_passes_kolmogorov_smirnov() {
    let (k, c) = (1.8, 6.0);
    let climate = Climate {
        speed: MeanSpeed::Weibull {
            k,
            c_mps: c,
            calm_frac: 0.0,
            calm_below_mps: 0.5,
        },
        ..turbulent_climate(100.0)
    };
    let key = key_for_seed(5);
    let n = 20_000;
    let mut x: Vec<f64> = (0..n).map(|i| climate.sample_speed(key, i)).collect();
    x.sort_by(f64::total_cmp);
    let cdf = |u: f64| 1.0 - (-(u / c).powf(k)).exp();
    let d = x
        .iter()
        .enumerate()
        .map(|(i, &u)| {
            let f = cdf(u);
            (f - i as f64 / n as f64)
                .abs()
                .max(((i + 1) as f64 / n as f64 - f).abs())
        })
        .fold(0.0, f64::max);
    // Critical value of the KS statistic at the 1 % level.
    let critical = 1.628 / (n as f64).sqrt();
    assert!(d < critical, "KS statistic {d} >= {critical}");
    let mean = x.iter().sum::<f64>() / n as f64;
    assert!((mean / climate.mean_speed_mps() - 1.0).abs() < 0.02);
}

#[test]
fn von_mises_directions_concentrate_around_the_mean() {
    let kappa = 4.0;
    let climate = Climate {
        direction: Direction::VonMises {
            mean_from_rad: 1.0,
            kappa,
        },
        ..turbulent_climate(100.0)
    };
    let key = key_for_seed(3);
    let n = 20_000;
    let (mut c, mut s) = (0.0, 0.0);
    for i in 0..n {
        let a = climate.sample_direction(key, i) - 1.0;
        c += a.cos();
        s += a.sin();
    }
    // E[cos] = I1(kappa) / I0(kappa) = 0.8635 for kappa = 4.
    let r = c / n as f64;
    assert!((r - 0.8635).abs() < 0.01, "mean resultant {r}");
    assert!((s / n as f64).abs() < 0.01);
}

/// Gust starts per hour over `n` trajectories of `hours` each, in f32 as the engines fly.
fn gust_rate_per_hour(rate_per_hour: f64, duration_s: f64, dt: f64, n: u32, hours: f64) -> f64 {
    let mut climate = turbulent_climate(50.0);
    climate.turbulence = None;
    climate.gusts = Some(skysail::model::wind::Gusts {
        rate_per_s: rate_per_hour / 3600.0,
        amplitude_mps: 2.0,
        duration_s,
    });
    let key = key_for_seed(5);
    let steps = (hours * 3600.0 / dt) as u32;
    let mut starts = 0u64;
    for id in 0..n {
        let tw = climate.trajectory(key, id, dt, 100.0, &Uncertainty::default());
        let p = WindParams::<f32>::new(&tw, dt);
        let mut s = wind_init(&p, key, id, false);
        for k in 1..=steps {
            s = wind_step(&p, &s, key, id, k, false);
            if s.gust_t == 0.0 {
                starts += 1;
            }
        }
    }
    starts as f64 / (n as f64 * hours)
}

#[test]
fn gusts_arrive_at_the_documented_rate() {
    // 360/h with 8 s gusts is the case where starting only between gusts
    // gave 198/h. 20 trajectories of 200 / rate hours: 4,000 starts
    // expected; the count's standard deviation is below the Poisson
    // sqrt(4000) = 63 (1.6 %), so 5 % is over 3 sigma.
    for (rate, duration, dt) in [
        (360.0, 8.0, 0.05),
        (360.0, 8.0, 0.1),
        (60.0, 5.0, 0.05),
        (900.0, 3.0, 0.1),
    ] {
        let got = gust_rate_per_hour(rate, duration, dt, 20, 200.0 / rate);
        assert!(
            (got / rate - 1.0).abs() < 0.05,
            "rate {rate}/h, {duration} s gusts, dt {dt}: {got:.1}/h"
        );
    }
}
