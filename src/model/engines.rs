//! The two lateral engines: geometry, limits and the energy they use.
//!
//! Thrusts F1 (left) and F2 (right) act along the hull axis at lateral arm d:
//! body force (F1 + F2, 0), yaw moment M_F = (F2 - F1) d (MODEL.md section 5).
//! The paper's work term is thrust times ground velocity and can be
//! negative; the electrical energy from actuator-disk momentum theory is
//! what a battery actually pays, and is never negative.

use crate::model::design::Engines;
use crate::model::real::Real;

/// Engine constants in the working precision.
#[derive(Clone, Copy, Debug)]
pub struct EngineParams<R> {
    /// Lateral arm d, m.
    pub arm: R,
    /// Thrust limits of one engine, N.
    pub max_thrust: R,
    pub min_thrust: R,
    /// Largest thrust change of one engine in one control period, N.
    pub slew_per_period: R,
    /// 2 rho A_disk, kg/m.
    pub two_rho_area: R,
    /// 1 / efficiency.
    pub inv_efficiency: R,
}

impl<R: Real> EngineParams<R> {
    pub fn new(e: &Engines, rho: f64, control_period_s: f64) -> Self {
        Self {
            arm: R::c(e.arm_m),
            max_thrust: R::c(e.max_thrust_n),
            min_thrust: R::c(e.min_thrust_n()),
            slew_per_period: R::c(e.slew_n_per_s * control_period_s),
            two_rho_area: R::c(2.0 * rho * e.disk_area_m2),
            inv_efficiency: R::c(1.0 / e.efficiency),
        }
    }
}

/// Electrical power of one engine, W: P = |T| (V_par + v_i) / eta with the
/// momentum-theory induced velocity v_i = -V_par/2 + sqrt(V_par^2/4 + |T|/(2 rho A)).
/// `axial_airspeed` is the aerostat's airspeed along the hull axis (nose
/// forward positive); V_par is its component along the thrust.
#[inline(always)]
pub fn engine_power<R: Real>(p: &EngineParams<R>, thrust: R, axial_airspeed: R) -> R {
    let t = thrust.abs();
    let v_par = if thrust < R::zero() {
        -axial_airspeed
    } else {
        axial_airspeed
    };
    let half = R::c(0.5) * v_par;
    let vi = -half + (half * half + t / p.two_rho_area).sqrt();
    (t * (v_par + vi) * p.inv_efficiency).max(R::zero())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::design::Design;

    #[test]
    fn static_thrust_power_is_ideal_hover() {
        let e = Design::reference().engines;
        let p = EngineParams::<f64>::new(&e, 1.2, 0.1);
        let t = 40.0;
        let ideal = t * (t / (2.0 * 1.2 * e.disk_area_m2)).sqrt() / e.efficiency;
        assert!((engine_power(&p, t, 0.0) - ideal).abs() < 1e-9);
        assert!((engine_power(&p, -t, 0.0) - ideal).abs() < 1e-9);
        assert_eq!(engine_power(&p, 0.0, 3.0), 0.0);
    }

    #[test]
    fn power_never_negative_and_grows_with_inflow() {
        let p = EngineParams::<f64>::new(&Design::reference().engines, 1.2, 0.1);
        for v in [-10.0, -3.0, 0.0, 2.0, 8.0] {
            for t in [-50.0, -5.0, 5.0, 50.0] {
                assert!(engine_power(&p, t, v) >= 0.0);
            }
        }
        assert!(engine_power(&p, 30.0, 5.0) > engine_power(&p, 30.0, 0.0));
    }
}
