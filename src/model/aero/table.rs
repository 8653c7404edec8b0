//! The aerodynamic table and its trilinear lookup.
//!
//! Axes are uniform so a lookup is O(1) on every backend: beta_a (hull angle,
//! rad, the full circle for the engine), gamma_s (sail angle relative to the
//! hull, rad) and airspeed V (m/s). Each cell holds (P1, P2, M_P, mask): the
//! mask is 1 where an imported table was filled or clamped. The layout, beta
//! fastest, then gamma, then V, is also the layout of the GPU's 3D texture
//! (x = beta, y = gamma, z = V), and `lookup` is the twin of the WGSL
//! `table_lookup`.

use crate::model::num::Num;
use crate::model::real::{wrap_pi, Real};

/// One uniform axis: `n` points `start + i * step`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Axis {
    pub start: f64,
    pub step: f64,
    pub n: usize,
}

impl Axis {
    pub fn new(start: f64, step: f64, n: usize) -> Self {
        Self { start, step, n }
    }
    /// The uniform axis from `lo` to `hi` with about `step` spacing, exactly hitting both ends.
    pub fn spanning(lo: f64, hi: f64, step: f64) -> Self {
        let n = (((hi - lo) / step).round() as usize).max(1) + 1;
        Self::new(lo, (hi - lo) / (n - 1) as f64, n)
    }
    pub fn value(&self, i: usize) -> f64 {
        self.start + self.step * i as f64
    }
    pub fn end(&self) -> f64 {
        self.value(self.n - 1)
    }
    pub fn values(&self) -> impl Iterator<Item = f64> + '_ {
        (0..self.n).map(|i| self.value(i))
    }
    /// Index of the grid point equal to `x` within a small tolerance.
    pub fn index_of(&self, x: f64) -> Option<usize> {
        let f = (x - self.start) / self.step;
        let i = f.round();
        (i >= 0.0 && (i as usize) < self.n && (f - i).abs() < 1e-6).then_some(i as usize)
    }
}

/// Where a table came from, for reports.
#[derive(Clone, Debug, PartialEq)]
pub enum Source {
    /// Built from the semi-empirical model of the design.
    Builtin,
    /// Imported from a CSV file, extended to the engine's range by a policy.
    Imported { path: String, policy: String },
}

/// An aerodynamic table of one design at a reference density.
#[derive(Clone, Debug)]
pub struct AeroTable<R> {
    /// Hull-angle axis, rad.
    pub beta: Axis,
    /// Sail-angle axis, rad.
    pub gamma: Axis,
    /// Airspeed axis, m/s.
    pub speed: Axis,
    /// Density the forces are given at, kg/m^3.
    pub rho_ref_kg_m3: f64,
    /// (P1 N, P2 N, M_P N m, mask) per cell, beta fastest.
    pub cells: Vec<[R; 4]>,
    pub source: Source,
    /// Whether the table declares (and was checked for) mirror symmetry.
    pub symmetric: bool,
}

/// Precomputed lookup constants in the working precision.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Grid<R> {
    pub(crate) b0: R,
    pub(crate) inv_db: R,
    pub(crate) g0: R,
    pub(crate) inv_dg: R,
    pub(crate) v0: R,
    pub(crate) inv_dv: R,
    pub(crate) v_lo: R,
    pub(crate) v_hi: R,
}

/// A table ready for the step loop: cells in the working precision, already
/// scaled to the flight density.
#[derive(Clone, Debug)]
pub struct Lookup<R> {
    pub(crate) grid: Grid<R>,
    pub(crate) nb: usize,
    pub(crate) ng: usize,
    pub(crate) nv: usize,
    pub(crate) cells: Vec<[R; 4]>,
}

impl<R: Real> AeroTable<R> {
    pub fn index(&self, ib: usize, ig: usize, iv: usize) -> usize {
        (iv * self.gamma.n + ig) * self.beta.n + ib
    }
    pub fn cell(&self, ib: usize, ig: usize, iv: usize) -> [R; 4] {
        self.cells[self.index(ib, ig, iv)]
    }
    /// Fraction of cells that were filled or clamped.
    pub fn filled_fraction(&self) -> f64 {
        let n = self.cells.iter().filter(|c| c[3] > R::zero()).count();
        n as f64 / self.cells.len() as f64
    }
    /// The same table in another precision.
    pub fn convert<S: Real>(&self) -> AeroTable<S> {
        AeroTable {
            beta: self.beta,
            gamma: self.gamma,
            speed: self.speed,
            rho_ref_kg_m3: self.rho_ref_kg_m3,
            cells: self
                .cells
                .iter()
                .map(|c| c.map(|v| S::c(v.f64())))
                .collect(),
            source: self.source.clone(),
            symmetric: self.symmetric,
        }
    }
    /// The lookup for flight at density `rho` (forces scale with rho / rho_ref).
    pub fn lookup_at_density(&self, rho: f64) -> Lookup<R> {
        let k = R::c(rho / self.rho_ref_kg_m3);
        Lookup {
            grid: Grid {
                b0: R::c(self.beta.start),
                inv_db: R::c(1.0 / self.beta.step),
                g0: R::c(self.gamma.start),
                inv_dg: R::c(1.0 / self.gamma.step),
                v0: R::c(self.speed.start),
                inv_dv: R::c(1.0 / self.speed.step),
                v_lo: R::c(self.speed.start),
                v_hi: R::c(self.speed.end()),
            },
            nb: self.beta.n,
            ng: self.gamma.n,
            nv: self.speed.n,
            cells: self
                .cells
                .iter()
                .map(|c| [c[0] * k, c[1] * k, c[2] * k, c[3]])
                .collect(),
        }
    }
}

impl AeroTable<f64> {
    /// Tabulates `f(beta, gamma, speed) -> (P1, P2, M_P)` with an empty mask.
    pub fn from_fn(
        beta: Axis,
        gamma: Axis,
        speed: Axis,
        rho_ref_kg_m3: f64,
        source: Source,
        f: impl Fn(f64, f64, f64) -> [f64; 3],
    ) -> Self {
        let mut cells = Vec::with_capacity(beta.n * gamma.n * speed.n);
        for v in speed.values() {
            for g in gamma.values() {
                for b in beta.values() {
                    let [p1, p2, m] = f(b, g, v);
                    cells.push([p1, p2, m, 0.0]);
                }
            }
        }
        Self {
            beta,
            gamma,
            speed,
            rho_ref_kg_m3,
            cells,
            source,
            symmetric: false,
        }
    }
}

/// Splits a coordinate into a clamped cell index and fraction (each
/// trajectory's index its own).
#[inline(always)]
fn cell_coord<T: Num>(x: T, x0: T::R, inv_dx: T::R, n: usize) -> (T::Each<usize>, T) {
    let f = ((x - T::splat(x0)) * T::splat(inv_dx))
        .max(T::zero())
        .min(T::c((n - 1) as f64));
    let (idx, whole) = f.cell(n as i32 - 2);
    (idx, f - whole)
}

/// The eight cells from `base` (`nb` apart in sail angle, `plane` apart
/// in speed) interpolated by the fractions `tb`, `tg`, `tv`: hull angle
/// first, then sail angle, then speed, the four values of a cell at a time
/// (`Real::cell4`). The one body of the scalar and the lane lookups.
#[inline(always)]
pub(crate) fn interpolate<R: Real>(
    cells: &[[R; 4]],
    base: usize,
    nb: usize,
    plane: usize,
    (tb, tg, tv): (R, R, R),
) -> [R; 4] {
    let w = &cells[base..base + plane + nb + 2];
    let q = |i: usize| R::cell4(w[i]);
    let c00 = R::cell4_lerp(q(0), q(1), tb);
    let c10 = R::cell4_lerp(q(nb), q(nb + 1), tb);
    let c01 = R::cell4_lerp(q(plane), q(plane + 1), tb);
    let c11 = R::cell4_lerp(q(plane + nb), q(plane + nb + 1), tb);
    let c0 = R::cell4_lerp(c00, c10, tg);
    let c1 = R::cell4_lerp(c01, c11, tg);
    R::cell4_values(R::cell4_lerp(c0, c1, tv))
}

impl<R: Real> Lookup<R> {
    /// Cells at the flight density, hull angle fastest (the GPU texture's texels).
    pub fn cells(&self) -> &[[R; 4]] {
        &self.cells
    }
    /// (hull-angle, sail-angle, speed) point counts.
    pub fn dims(&self) -> [usize; 3] {
        [self.nb, self.ng, self.nv]
    }

    /// (P1, P2, M_P, mask) at hull angle `beta` (rad, any value), sail angle
    /// `gamma` (rad, clamped to the axis) and airspeed `speed` (m/s).
    /// Outside the speed axis, forces scale with V^2 from the nearest speed,
    /// so they vanish smoothly as V -> 0.
    #[inline(always)]
    pub fn table_lookup<T: Num<R = R>>(&self, beta: T, gamma: T, speed: T) -> [T; 4] {
        self.table_at(&self.table_row(beta, speed), gamma)
    }

    /// The hull-angle and speed coordinates of a lookup, which lookups at
    /// several sail angles share.
    #[inline(always)]
    pub fn table_row<T: Num<R = R>>(&self, beta: T, speed: T) -> TableRow<T> {
        let g = &self.grid;
        let (ib, tb) = cell_coord(wrap_pi(beta), g.b0, g.inv_db, self.nb);
        let vc = speed.max(T::splat(g.v_lo)).min(T::splat(g.v_hi));
        let (iv, tv) = cell_coord(vc, g.v0, g.inv_dv, self.nv);
        let ratio = speed / vc;
        TableRow {
            ib,
            tb,
            iv,
            tv,
            scale: ratio * ratio,
        }
    }

    /// `table_lookup` at sail angle `gamma` on the row `row`: each
    /// trajectory's eight cells gathered and interpolated on its own.
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    pub fn table_at<T: Num<R = R>>(&self, row: &TableRow<T>, gamma: T) -> [T; 4] {
        let g = &self.grid;
        let (ig, tg) = cell_coord(gamma, g.g0, g.inv_dg, self.ng);
        let nb = self.nb;
        let plane = nb * self.ng;
        let mut v = [T::zero(); 4];
        for k in 0..T::LANES {
            let base = T::get(&row.iv, k) * plane + T::get(&ig, k) * nb + T::get(&row.ib, k);
            let r = interpolate(
                &self.cells,
                base,
                nb,
                plane,
                (row.tb.lane(k), tg.lane(k), row.tv.lane(k)),
            );
            for j in 0..4 {
                v[j].set_lane(k, r[j]);
            }
        }
        let scale = row.scale;
        [v[0] * scale, v[1] * scale, v[2] * scale, v[3]]
    }
}

/// A lookup's cell index and fraction in hull angle and in speed, and the
/// V^2 scaling beyond the speed axis.
#[derive(Clone, Copy, Debug)]
pub struct TableRow<T: Num> {
    ib: T::Each<usize>,
    tb: T,
    iv: T::Each<usize>,
    tv: T,
    scale: T,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::aero::builtin::SemiEmpirical;
    use crate::model::design::Design;

    fn reference_table() -> AeroTable<f64> {
        crate::model::aero::builtin_table(&Design::reference(), 1.225, &Default::default())
    }

    #[test]
    fn exact_on_grid_points() {
        let t = reference_table();
        let l = t.lookup_at_density(t.rho_ref_kg_m3);
        for iv in [0, 3, t.speed.n - 1] {
            for ig in [0, t.gamma.n / 2, t.gamma.n - 1] {
                for ib in (0..t.beta.n).step_by(7) {
                    let want = t.cell(ib, ig, iv);
                    let got =
                        l.table_lookup(t.beta.value(ib), t.gamma.value(ig), t.speed.value(iv));
                    for k in 0..3 {
                        let tol = 1e-9 * want[k].abs().max(1.0);
                        assert!(
                            (got[k] - want[k]).abs() < tol,
                            "cell {ib},{ig},{iv} value {k}"
                        );
                    }
                }
            }
        }
    }

    #[test]
    fn symmetric_where_the_geometry_is() {
        let t = reference_table();
        let l = t.lookup_at_density(1.225);
        for &(b, g, v) in &[
            (0.3, 0.1, 4.2),
            (1.7, -0.2, 7.9),
            (-2.9, 0.33, 2.6),
            (0.05, 0.0, 11.0),
        ] {
            let p = l.table_lookup(b, g, v);
            let m = l.table_lookup(-b, -g, v);
            let tol = 1e-9 * p[0].abs().max(p[1].abs()).max(p[2].abs()).max(1.0);
            assert!((p[0] - m[0]).abs() < tol);
            assert!((p[1] + m[1]).abs() < tol);
            assert!((p[2] + m[2]).abs() < tol);
        }
    }

    #[test]
    fn interpolation_close_to_model_between_points() {
        let d = Design::reference();
        let model = SemiEmpirical::new(&d);
        let t = reference_table();
        let l = t.lookup_at_density(1.225);
        let got = l.table_lookup(0.1, 0.05, 5.5);
        let want = model.eval(0.1, 0.05, 5.5, 1.225);
        assert!((got[0] - want[0]).abs() < 0.02 * want[0].abs() + 0.05);
    }

    #[test]
    fn speed_scaling_outside_axis_and_density() {
        let t = reference_table();
        let l = t.lookup_at_density(1.225);
        let lo = t.speed.start;
        let at = l.table_lookup(0.2, 0.1, lo);
        let half = l.table_lookup(0.2, 0.1, lo / 2.0);
        assert!((half[0] - at[0] / 4.0).abs() < 1e-9 * at[0].abs());
        assert_eq!(l.table_lookup(0.2, 0.1, 0.0)[0], 0.0);
        let hi = t.speed.end();
        let at = l.table_lookup(0.2, 0.1, hi);
        let twice = l.table_lookup(0.2, 0.1, 2.0 * hi);
        assert!((twice[1] - 4.0 * at[1]).abs() < 1e-9 * at[1].abs().max(1.0));
        let thin = t.lookup_at_density(1.225 / 2.0).table_lookup(0.2, 0.1, 5.0);
        let full = l.table_lookup(0.2, 0.1, 5.0);
        assert!((thin[2] - full[2] / 2.0).abs() < 1e-9 * full[2].abs());
    }

    #[test]
    fn periodic_in_hull_angle() {
        let t = reference_table();
        let l = t.lookup_at_density(1.225);
        let a = l.table_lookup(3.0, 0.1, 5.0);
        let b = l.table_lookup(3.0 - 2.0 * std::f64::consts::PI, 0.1, 5.0);
        assert!((a[0] - b[0]).abs() < 1e-9 && (a[2] - b[2]).abs() < 1e-9);
    }
}
