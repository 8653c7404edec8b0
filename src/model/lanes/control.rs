//! Lane versions of the controller's allocation: twins of
//! `control::control_allocate` and `engines::engine_power`, operation for
//! operation.

use super::dynamics::{aero_force, Airflow, Body};
use super::{L, M, V2};
use crate::model::aero::Lookup;
use crate::model::control::{self as scalar, SAIL_CANDIDATES};
use crate::model::engines::{EngineParams, VRS_COEFFS};
use crate::model::real::Real;

/// Keeps `x` within [lo, hi] (hi wins if they cross), as `control::clamp`.
#[inline(always)]
fn clamp<R: Real, const N: usize>(x: L<R, N>, lo: L<R, N>, hi: L<R, N>) -> L<R, N> {
    x.max(lo).min(hi)
}

/// Twin of `engines::engine_power`.
#[inline(always)]
pub fn engine_power<R: Real, const N: usize>(
    p: &EngineParams<R>,
    thrust: L<R, N>,
    axial_airspeed: L<R, N>,
) -> L<R, N> {
    let zero = L::zero();
    let t = thrust.abs();
    let v = L::select(thrust.lt(zero), -axial_airspeed, axial_airspeed);
    let vh2 = t / L::splat(p.two_rho_area);
    let half = L::c(0.5) * v;
    let vi_up = -half + (half * half + vh2).sqrt();
    let vh = vh2.sqrt();
    let windmill = v.le(L::c(-2.0) * vh);
    let x = v / vh;
    let c = VRS_COEFFS;
    let vi_down =
        vh * (L::c(c[0]) + x * (L::c(c[1]) + x * (L::c(c[2]) + x * (L::c(c[3]) + x * L::c(c[4])))));
    let up = v.ge(zero);
    let vi = L::select(up, vi_up, vi_down);
    let power = (t * (v + vi) * L::splat(p.inv_efficiency)).max(zero);
    L::select(!up & windmill, zero, power)
}

/// `control::Allocation` of N trajectories; the mode's flags are the run's.
#[derive(Clone, Copy, Debug)]
pub struct Allocation<R, const N: usize> {
    pub sail_on: bool,
    pub engines_on: bool,
    pub abandoned: M<N>,
    pub vane: M<N>,
    pub w_vane: L<R, N>,
    pub air: Airflow<R, N>,
    pub axis: V2<R, N>,
    pub axial_airspeed: L<R, N>,
    pub prev_sail: L<R, N>,
    pub sail_step: L<R, N>,
    pub sail_max: L<R, N>,
    pub f_req: V2<R, N>,
    pub line_across: V2<R, N>,
    pub line_radial: V2<R, N>,
    pub hold_min: L<R, N>,
    pub hold_max: L<R, N>,
    pub line_moment: L<R, N>,
    pub yaw_accel: L<R, N>,
    pub yaw_rate: L<R, N>,
    pub k_d: L<R, N>,
    pub m_damp: L<R, N>,
    pub lo1: L<R, N>,
    pub hi1: L<R, N>,
    pub lo2: L<R, N>,
    pub hi2: L<R, N>,
    pub shrink: L<R, N>,
    pub tol: L<R, N>,
    pub inv_ref2: L<R, N>,
    pub q: L<R, N>,
}

impl<R: Real, const N: usize> Allocation<R, N> {
    /// Lanes from the scalar allocations of N trajectories of one run.
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::Allocation<R>) -> Self {
        let a: [scalar::Allocation<R>; N] = std::array::from_fn(&mut f);
        #[inline(always)]
        fn lane<R: Real, const N: usize>(
            a: &[scalar::Allocation<R>; N],
            g: impl Fn(&scalar::Allocation<R>) -> R,
        ) -> L<R, N> {
            L::from_fn(|i| g(&a[i]))
        }
        #[inline(always)]
        fn vector<R: Real, const N: usize>(
            a: &[scalar::Allocation<R>; N],
            g: impl Fn(&scalar::Allocation<R>) -> crate::model::real::V2<R>,
        ) -> V2<R, N> {
            V2::from_fn(|i| g(&a[i]))
        }
        let l = |g: fn(&scalar::Allocation<R>) -> R| lane(&a, g);
        let v = |g: fn(&scalar::Allocation<R>) -> crate::model::real::V2<R>| vector(&a, g);
        Self {
            sail_on: a[0].sail_on,
            engines_on: a[0].engines_on,
            abandoned: M(std::array::from_fn(|i| a[i].abandoned)),
            vane: M(std::array::from_fn(|i| a[i].vane)),
            w_vane: l(|a| a.w_vane),
            air: Airflow {
                speed: l(|a| a.air.speed),
                flow: v(|a| a.air.flow),
                beta: l(|a| a.air.beta),
            },
            axis: v(|a| a.axis),
            axial_airspeed: l(|a| a.axial_airspeed),
            prev_sail: l(|a| a.prev_sail),
            sail_step: l(|a| a.sail_step),
            sail_max: l(|a| a.sail_max),
            f_req: v(|a| a.f_req),
            line_across: v(|a| a.line_across),
            line_radial: v(|a| a.line_radial),
            hold_min: l(|a| a.hold_min),
            hold_max: l(|a| a.hold_max),
            line_moment: l(|a| a.line_moment),
            yaw_accel: l(|a| a.yaw_accel),
            yaw_rate: l(|a| a.yaw_rate),
            k_d: l(|a| a.k_d),
            m_damp: l(|a| a.m_damp),
            lo1: l(|a| a.lo1),
            hi1: l(|a| a.hi1),
            lo2: l(|a| a.lo2),
            hi2: l(|a| a.hi2),
            shrink: l(|a| a.shrink),
            tol: l(|a| a.tol),
            inv_ref2: l(|a| a.inv_ref2),
            q: l(|a| a.q),
        }
    }
}

/// The controls of N trajectories (twin of `dynamics::Controls`) and, per
/// lane, whether the engines' limits kept them from what was asked.
pub type Chosen<R, const N: usize> = (super::dynamics::Controls<R, N>, M<N>);

/// Twin of `control::control_allocate`.
#[inline(always)]
pub fn control_allocate<R: Real, const N: usize>(
    ep: &EngineParams<R>,
    table: &Lookup<R>,
    body: &Body<R, N>,
    a: &Allocation<R, N>,
) -> Chosen<R, N> {
    let zero = L::zero();
    let half = L::c(0.5);
    let line_rest = |v: V2<R, N>| {
        let wanted = -v.dot(a.line_radial);
        v + a.line_radial.scale(clamp(wanted, a.hold_min, a.hold_max))
    };
    let mut best = super::dynamics::Controls {
        sail: zero,
        f1: zero,
        f2: zero,
    };
    let mut best_limited = M::splat(false);
    let mut best_cost = L::splat(R::max_value());
    let mid = R::c(((SAIL_CANDIDATES - 1) / 2) as f64);
    let (lo1, hi1, lo2, hi2) = (a.lo1, a.hi1, a.lo2, a.hi2);
    for j in 0..SAIL_CANDIDATES {
        let frac = L::splat((R::c(j as f64) - mid) / mid);
        let sail = if a.sail_on {
            clamp(a.prev_sail + frac * a.sail_step, -a.sail_max, a.sail_max)
        } else {
            zero
        };
        let (f_aero, m_aero, _) = aero_force(table, body, &a.air, sail);
        let wanted = a.f_req - a.line_across - f_aero;
        let rest = line_rest(wanted);
        let (mut f1, mut f2) = (zero, zero);
        let mut limited = M::splat(false);
        let held = body.inertia * a.yaw_accel - m_aero - a.line_moment + a.m_damp;
        let free = -body.inertia * a.k_d * a.yaw_rate;
        let m_req = L::select(a.vane, held + a.w_vane * (free - held), held);
        if a.engines_on {
            let wish = m_req / body.arm;
            let diff = clamp(wish, lo2 - hi1, hi2 - lo1);
            let t_star = L::select(a.abandoned, zero, rest.dot(a.axis));
            let t_soft = t_star.map(R::signum) * (t_star.abs() - a.shrink).max(zero);
            let s_lo = (lo1 + lo1 + diff).max(lo2 + lo2 - diff);
            let s_hi = (hi1 + hi1 + diff).min(hi2 + hi2 - diff);
            let sum = clamp(t_soft, s_lo, s_hi);
            f1 = clamp(half * (sum - diff), lo1, hi1);
            f2 = clamp(half * (sum + diff), lo2, hi2);
            limited = (wish - diff).abs().gt(a.tol)
                | (t_soft - sum).abs().gt(a.tol)
                | (f2 - f1 - diff).abs().gt(a.tol)
                | (f1 + f2 - sum).abs().gt(a.tol);
        }
        let residual = line_rest(wanted - a.axis.scale(f1 + f2));
        let power = engine_power(ep, f1, a.axial_airspeed) + engine_power(ep, f2, a.axial_airspeed);
        let m_left = (m_req - (f2 - f1) * body.arm) / body.arm;
        let cost = (residual.dot(residual) + m_left * m_left) * a.inv_ref2 + a.q * power;
        let better = cost.lt(best_cost);
        best_cost = L::select(better, cost, best_cost);
        best = super::dynamics::Controls {
            sail: L::select(better, sail, best.sail),
            f1: L::select(better, f1, best.f1),
            f2: L::select(better, f2, best.f2),
        };
        best_limited = M::select(better, limited, best_limited);
        if !a.sail_on {
            break;
        }
    }
    (best, best_limited)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::design::Design;

    #[test]
    fn the_lane_engine_power_equals_the_scalar_one_in_every_state() {
        let p = EngineParams::<f32>::new(&Design::reference().engines, 1.2, 0.1);
        // Thrusts both ways and airspeeds through the normal, vortex-ring
        // and windmill-brake states (and zero thrust).
        let thrusts = [-80.0, -30.0, -1.0, 0.0, 0.5, 12.0, 45.0, 80.0];
        for v in (-60..=60).map(|i| i as f32 * 0.25) {
            let got = engine_power(&p, L(thrusts), L::splat(v));
            for (i, &t) in thrusts.iter().enumerate() {
                let want = crate::model::engines::engine_power(&p, t, v);
                assert_eq!(got.0[i].to_bits(), want.to_bits(), "T {t} N, V {v} m/s");
            }
        }
    }
}
