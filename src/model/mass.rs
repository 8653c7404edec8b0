//! Mass, yaw inertia and the added mass of the surrounding air.
//!
//! A neutrally buoyant aerostat displaces as much air as it weighs, so the
//! air it drags along is a large fraction of its own mass. Lamb's
//! coefficients for a prolate ellipsoid (Lamb, Hydrodynamics, 1932, sec. 373;
//! MODEL.md section 2) give the added mass along (k1) and across (k2) the
//! axis and the added yaw inertia (k').

use super::design::Design;

/// Lamb's inertia coefficients of a prolate ellipsoid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Lamb {
    /// Axial added-mass coefficient.
    pub k1: f64,
    /// Transverse added-mass coefficient.
    pub k2: f64,
    /// Rotational added-inertia coefficient.
    pub k_rot: f64,
}

/// Lamb's coefficients for fineness `a/b` (> 1).
pub fn lamb(fineness: f64) -> Lamb {
    let e2 = 1.0 - 1.0 / (fineness * fineness);
    let e = e2.sqrt();
    let l = ((1.0 + e) / (1.0 - e)).ln();
    let e3 = e2 * e;
    let alpha0 = 2.0 * (1.0 - e2) / e3 * (0.5 * l - e);
    let beta0 = 1.0 / e2 - (1.0 - e2) / (2.0 * e3) * l;
    let d = beta0 - alpha0;
    Lamb {
        k1: alpha0 / (2.0 - alpha0),
        k2: beta0 / (2.0 - beta0),
        k_rot: e2 * e2 * d / ((2.0 - e2) * (2.0 * e2 - (2.0 - e2) * d)),
    }
}

/// Rigid-body and added-mass properties used by the equations of motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct MassProps {
    /// Total mass m, kg.
    pub mass_kg: f64,
    /// Yaw inertia about G, kg m^2.
    pub inertia_kg_m2: f64,
    /// Added mass along the hull axis, kg (0 without added mass).
    pub added_axial_kg: f64,
    /// Added mass across the hull axis, kg.
    pub added_lateral_kg: f64,
    /// Added yaw inertia, kg m^2.
    pub added_inertia_kg_m2: f64,
    /// Mass of displaced air rho * Vol, kg (the Froude-Krylov term).
    pub displaced_kg: f64,
    /// Lamb coefficients of the hull.
    pub lamb: Lamb,
}

impl MassProps {
    /// Mass properties of `design` in air of density `rho` (kg/m^3) with
    /// free lift `free_lift_n` (N): unless the design gives its mass, the
    /// aerostat weighs its displaced air less its free lift, m = rho Vol -
    /// FL / g (MODEL.md section 15).
    ///
    /// The non-payload mass is spread as a uniform solid ellipsoid (yaw
    /// inertia m (a^2 + b^2) / 5); the payload sits at G. The added inertia is
    /// k' times the yaw inertia of the displaced air taken as the same solid.
    pub fn new(design: &Design, rho: f64, free_lift_n: f64) -> Self {
        let hull = &design.hull;
        let vol = hull.volume_m3();
        let displaced = rho * vol;
        let mass = design
            .mass_kg
            .unwrap_or(displaced - free_lift_n / crate::model::vertical::G_MPS2);
        let (a, b) = (hull.semi_length_m, hull.semi_diameter_m);
        let shell = (a * a + b * b) / 5.0;
        let inertia = (mass - design.payload_kg).max(0.0) * shell;
        let lamb = lamb(hull.fineness());
        let on = if design.added_mass { 1.0 } else { 0.0 };
        Self {
            mass_kg: mass,
            inertia_kg_m2: inertia,
            added_axial_kg: on * lamb.k1 * displaced,
            added_lateral_kg: on * lamb.k2 * displaced,
            added_inertia_kg_m2: on * lamb.k_rot * displaced * shell,
            displaced_kg: on * displaced,
            lamb,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lamb_matches_reference_values() {
        // MODEL.md section 2.
        let cases = [
            (3.0, 0.122, 0.804, 0.466),
            (4.0, 0.0816, 0.8598, 0.6079),
            (5.0, 0.059, 0.894, 0.700),
            (6.0, 0.045, 0.917, 0.762),
        ];
        for (f, k1, k2, kr) in cases {
            let l = lamb(f);
            assert!((l.k1 - k1).abs() < 1.5e-3, "k1({f}) = {}", l.k1);
            assert!((l.k2 - k2).abs() < 1.5e-3, "k2({f}) = {}", l.k2);
            assert!((l.k_rot - kr).abs() < 1.5e-3, "k'({f}) = {}", l.k_rot);
        }
    }

    #[test]
    fn neutral_buoyancy_mass() {
        let d = Design::reference();
        let m = MassProps::new(&d, 1.2, 0.0);
        assert!((d.hull.volume_m3() - 56.55).abs() < 0.01);
        assert!((m.mass_kg - 1.2 * 56.549).abs() < 0.01);
        assert!(m.added_lateral_kg > 10.0 * m.added_axial_kg);
    }
}
