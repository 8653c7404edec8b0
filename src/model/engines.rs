//! The two lateral engines: geometry, limits and the energy they use.
//!
//! Thrusts F1 (left) and F2 (right) act along the hull axis at lateral arm d:
//! body force (F1 + F2, 0), yaw moment M_F = (F2 - F1) d (MODEL.md section 5).
//! The paper's work term is thrust times ground velocity and can be
//! negative; the electrical energy (actuator-disk momentum theory where it
//! holds, the empirical descent curve where it does not) is what a battery
//! actually pays, and is never negative.

use crate::model::design::Engines;
use crate::model::num::Num;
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

/// Coefficients of the induced-velocity curve in the vortex-ring and
/// turbulent-wake states, v_i / v_h = sum c_k x^k for x = V / v_h in (-2, 0):
/// Leishman's empirical fit (Principles of Helicopter Aerodynamics, 2nd ed.,
/// section 2.14: kappa 1.15, k1 -1.125, k2 -1.372, k3 -1.718, k4 -0.655)
/// with a linear correction that makes it meet ideal momentum theory at both
/// ends (v_i = v_h at x = 0, where the fit gives 1.15; v_i = v_h at x = -2,
/// where it gives 1.176): c1 = k1 - 0.15 / 2 + 0.176 / 2. The induced-power
/// factor is left out in every state alike, so the three states share the
/// ideal-rotor baseline and the power is continuous (docs/model.md).
pub const VRS_COEFFS: [f64; 5] = [1.0, -1.112, -1.372, -1.718, -0.655];

/// Electrical power of one engine, W: P = |T| (V + v_i) / eta, floored at
/// zero (the engine is not a generator), with v_h = sqrt(|T| / (2 rho A)) and
/// V the inflow along the thrust, x = V / v_h:
/// - x >= 0, normal working state: momentum theory,
///   v_i = -V/2 + sqrt(V^2/4 + v_h^2);
/// - -2 < x < 0, vortex-ring and turbulent-wake states: the empirical curve
///   `VRS_COEFFS`;
/// - x <= -2, windmill-brake state: momentum theory gives V + v_i < 0, so the
///   power is zero.
///
/// `axial_airspeed` is the aerostat's airspeed along the hull axis (nose
/// forward positive); V is its component along the thrust.
#[inline(always)]
pub fn engine_power<T: Num>(p: &EngineParams<T::R>, thrust: T, axial_airspeed: T) -> T {
    let zero = T::zero();
    let t = thrust.abs();
    let v = T::select(thrust.lt(zero), -axial_airspeed, axial_airspeed);
    let vh2 = t / T::splat(p.two_rho_area);
    // Both states computed, the one of each trajectory's inflow kept.
    let half = T::c(0.5) * v;
    let vi_up = -half + (half * half + vh2).sqrt();
    let vh = vh2.sqrt();
    let windmill = v.le(T::c(-2.0) * vh);
    let x = v / vh;
    let c = VRS_COEFFS;
    let vi_down =
        vh * (T::c(c[0]) + x * (T::c(c[1]) + x * (T::c(c[2]) + x * (T::c(c[3]) + x * T::c(c[4])))));
    let up = v.ge(zero);
    let vi = T::select(up, vi_up, vi_down);
    let power = (t * (v + vi) * T::splat(p.inv_efficiency)).max(zero);
    T::select(!up & windmill, zero, power)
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

    /// Power of one engine at thrust `t` (N) and inflow ratio x = V / v_h.
    fn at_ratio(p: &EngineParams<f64>, t: f64, x: f64) -> f64 {
        let vh = (t / p.two_rho_area).sqrt();
        engine_power(p, t, x * vh)
    }

    #[test]
    fn climb_follows_momentum_theory_and_strong_reverse_inflow_costs_nothing() {
        let p = EngineParams::<f64>::new(&Design::reference().engines, 1.2, 0.1);
        let t = 30.0;
        let vh = (t / p.two_rho_area).sqrt();
        for x in [0.5, 1.0, 3.0] {
            let v = x * vh;
            let vi = -0.5 * v + (0.25 * v * v + vh * vh).sqrt();
            let ideal = t * (v + vi) * p.inv_efficiency;
            assert!((at_ratio(&p, t, x) - ideal).abs() < 1e-9 * ideal);
        }
        // Windmill-brake state: the flow drives the rotor; no battery power.
        for x in [-2.0, -2.5, -5.0, -50.0] {
            assert_eq!(at_ratio(&p, t, x), 0.0, "x = {x}");
        }
        // Vortex-ring state costs more than the ideal-rotor extrapolation
        // (which gave v_i / v_h = -x/2 + sqrt(x^2/4 + 1)) at x = -1.
        let extrapolated = t * vh * (-0.5 + 1.25f64.sqrt()) * p.inv_efficiency;
        let vrs = at_ratio(&p, t, -1.0);
        assert!((vrs / (t * vh * p.inv_efficiency) - 0.803).abs() < 1e-9);
        assert!(vrs > 1.2 * extrapolated);
        // Ideal autorotation (V + v_i = 0) lies near x = -1.77.
        assert!(at_ratio(&p, t, -1.74) > 0.0 && at_ratio(&p, t, -1.80) == 0.0);
    }

    #[test]
    fn power_is_continuous_across_the_states() {
        let p = EngineParams::<f64>::new(&Design::reference().engines, 1.2, 0.1);
        let t = 30.0;
        let hover = at_ratio(&p, t, 0.0);
        // Meets momentum theory at both ends of the empirical curve.
        assert!((at_ratio(&p, t, -1e-9) - hover).abs() < 1e-6 * hover);
        assert!(at_ratio(&p, t, -2.0 + 1e-9) < 1e-6 * hover);
        // No jump anywhere: a fine scan from -3 to 3 changes by at most the
        // largest slope (about 3.1 hover powers per unit x, where the power reaches zero near x = -1.77) times the spacing.
        let dx = 1e-4;
        let mut prev = at_ratio(&p, t, -3.0);
        let mut x = -3.0 + dx;
        while x < 3.0 {
            let now = at_ratio(&p, t, x);
            assert!((now - prev).abs() < 3.5 * dx * hover, "jump at x = {x}");
            assert!(now >= 0.0);
            prev = now;
            x += dx;
        }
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
