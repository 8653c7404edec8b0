//! Air density at the flight altitude.
//!
//! NASA Glenn Research Center "Earth Atmosphere Model" (metric version),
//! <https://www.grc.nasa.gov/www/k-12/airplane/atmosmet.html>, the model the
//! paper used for its CFD runs. Three layers; T in deg C, p in kPa.

/// Atmospheric state at one altitude.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Air {
    /// Temperature, deg C.
    pub temperature_c: f64,
    /// Static pressure, kPa.
    pub pressure_kpa: f64,
    /// Density, kg/m^3.
    pub density_kg_m3: f64,
}

/// The Glenn model at geometric altitude `h_m` (m).
pub fn glenn(h_m: f64) -> Air {
    let (t, p) = if h_m < 11_000.0 {
        let t = 15.04 - 0.00649 * h_m;
        (t, 101.29 * ((t + 273.1) / 288.08).powf(5.256))
    } else if h_m < 25_000.0 {
        (-56.46, 22.65 * (1.73 - 0.000157 * h_m).exp())
    } else {
        let t = -131.21 + 0.00299 * h_m;
        (t, 2.488 * ((t + 273.1) / 216.6).powf(-11.388))
    };
    Air {
        temperature_c: t,
        pressure_kpa: p,
        density_kg_m3: p / (0.2869 * (t + 273.1)),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn glenn_against_us_standard_1976() {
        // US Standard Atmosphere 1976, geometric altitude; the Glenn model is
        // documented as 0.07-0.19 % above these (MODEL.md section 8).
        let reference = [
            (0.0, 1.22500),
            (1000.0, 1.11166),
            (2000.0, 1.00655),
            (5000.0, 0.73643),
            (11000.0, 0.36480),
            (20000.0, 0.08891),
        ];
        for (h, rho76) in reference {
            let rho = glenn(h).density_kg_m3;
            let rel = rho / rho76 - 1.0;
            assert!(
                (0.0005..0.0025).contains(&rel),
                "h = {h} m: {rho} vs {rho76} ({:.3} %)",
                rel * 100.0
            );
        }
    }

    #[test]
    fn layers_meet_within_the_models_own_step() {
        // The published fits meet with steps of under 2 % in density.
        for h in [11_000.0, 25_000.0] {
            let below = glenn(h - 1.0).density_kg_m3;
            let above = glenn(h + 1.0).density_kg_m3;
            assert!(
                (below / above - 1.0).abs() < 0.02,
                "h = {h} m: {below} vs {above}"
            );
        }
    }
}
