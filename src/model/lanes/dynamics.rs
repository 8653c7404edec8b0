//! Lane versions of the equations of motion, the table lookup and the
//! tether: twins of `dynamics::{airflow, aero_force, derivative, rk4_step}`,
//! `Lookup::table_lookup` and `tether::tether_force`, operation for
//! operation.

// Lane code walks several per-lane arrays with one index.
#![allow(clippy::needless_range_loop)]

use super::{fast_atan2, wrap_pi, L, V2};
use crate::model::aero::table::interpolate;
use crate::model::aero::Lookup;
use crate::model::dynamics as scalar;
use crate::model::real::Real;
use crate::model::tether::{
    tension_ceiling, TetherParams, CONTROL_FLOOR_FACTOR, WINCH_PRETENSION_N,
};

/// States of N aerostats (twin of `dynamics::State`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct State<R, const N: usize> {
    pub pos: V2<R, N>,
    pub heading: L<R, N>,
    pub vel: V2<R, N>,
    pub yaw_rate: L<R, N>,
}

impl<R: Real, const N: usize> State<R, N> {
    /// Lanes from scalar states.
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::State<R>) -> Self {
        let s: [scalar::State<R>; N] = std::array::from_fn(&mut f);
        Self {
            pos: V2::from_fn(|i| s[i].pos),
            heading: L::from_fn(|i| s[i].heading),
            vel: V2::from_fn(|i| s[i].vel),
            yaw_rate: L::from_fn(|i| s[i].yaw_rate),
        }
    }
    /// Lane `i` becomes the scalar state `s`.
    pub fn set_lane(&mut self, i: usize, s: &scalar::State<R>) {
        (self.pos.x.0[i], self.pos.y.0[i]) = (s.pos.x, s.pos.y);
        (self.vel.x.0[i], self.vel.y.0[i]) = (s.vel.x, s.vel.y);
        (self.heading.0[i], self.yaw_rate.0[i]) = (s.heading, s.yaw_rate);
    }
    /// Lane `i` as a scalar state.
    pub fn lane(&self, i: usize) -> scalar::State<R> {
        scalar::State {
            pos: self.pos.lane(i),
            heading: self.heading.0[i],
            vel: self.vel.lane(i),
            yaw_rate: self.yaw_rate.0[i],
        }
    }
}

/// Controls of N aerostats (twin of `dynamics::Controls`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Controls<R, const N: usize> {
    pub sail: L<R, N>,
    pub f1: L<R, N>,
    pub f2: L<R, N>,
}

impl<R: Real, const N: usize> Controls<R, N> {
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::Controls<R>) -> Self {
        let c: [scalar::Controls<R>; N] = std::array::from_fn(&mut f);
        Self {
            sail: L::from_fn(|i| c[i].sail),
            f1: L::from_fn(|i| c[i].f1),
            f2: L::from_fn(|i| c[i].f2),
        }
    }
}

/// Mass constants of N trajectories (twin of `dynamics::Body`).
#[derive(Clone, Copy, Debug)]
pub struct Body<R, const N: usize> {
    pub mass_axial: L<R, N>,
    pub mass_lateral: L<R, N>,
    pub added_diff: L<R, N>,
    pub wind_axial: L<R, N>,
    pub wind_lateral: L<R, N>,
    pub inertia: L<R, N>,
    pub arm: L<R, N>,
    pub drag_scale: L<R, N>,
    pub yaw_damping: L<R, N>,
}

impl<R: Real, const N: usize> Body<R, N> {
    pub fn from_fn(mut f: impl FnMut(usize) -> scalar::Body<R>) -> Self {
        let b: [scalar::Body<R>; N] = std::array::from_fn(&mut f);
        Self {
            mass_axial: L::from_fn(|i| b[i].mass_axial),
            mass_lateral: L::from_fn(|i| b[i].mass_lateral),
            added_diff: L::from_fn(|i| b[i].added_diff),
            wind_axial: L::from_fn(|i| b[i].wind_axial),
            wind_lateral: L::from_fn(|i| b[i].wind_lateral),
            inertia: L::from_fn(|i| b[i].inertia),
            arm: L::from_fn(|i| b[i].arm),
            drag_scale: L::from_fn(|i| b[i].drag_scale),
            yaw_damping: L::from_fn(|i| b[i].yaw_damping),
        }
    }
}

/// Relative airflow of N hulls (twin of `dynamics::Airflow`).
#[derive(Clone, Copy, Debug)]
pub struct Airflow<R, const N: usize> {
    pub speed: L<R, N>,
    pub flow: V2<R, N>,
    pub beta: L<R, N>,
}

/// Twin of `dynamics::airflow`.
#[inline(always)]
pub fn airflow<R: Real, const N: usize>(heading: L<R, N>, v_air: V2<R, N>) -> Airflow<R, N> {
    let speed = v_air.norm();
    let moving = speed.gt(L::c(1e-9));
    let inv = L::one() / speed;
    let flow = V2::select(moving, v_air.scale(inv), V2::new(L::one(), L::zero()));
    let from = fast_atan2(-flow.y, -flow.x);
    Airflow {
        speed,
        flow,
        beta: heading - from,
    }
}

#[inline(always)]
fn cell_coord<R: Real, const N: usize>(
    x: L<R, N>,
    x0: R,
    inv_dx: R,
    n: usize,
) -> ([usize; N], L<R, N>) {
    let f = ((x - L::splat(x0)) * L::splat(inv_dx))
        .max(L::zero())
        .min(L::c((n - 1) as f64));
    let (mut idx, mut whole) = ([0usize; N], L::zero());
    for k in 0..N {
        let i = f.0[k].floor_i32().min(n as i32 - 2);
        (idx[k], whole.0[k]) = (i as usize, R::from_i32(i));
    }
    (idx, f - whole)
}

/// Twin of `aero::TableRow`.
#[derive(Clone, Copy, Debug)]
pub struct TableRow<R, const N: usize> {
    ib: [usize; N],
    tb: L<R, N>,
    iv: [usize; N],
    tv: L<R, N>,
    scale: L<R, N>,
}

/// Twin of `Lookup::table_row`.
#[inline(always)]
pub fn table_row<R: Real, const N: usize>(
    t: &Lookup<R>,
    beta: L<R, N>,
    speed: L<R, N>,
) -> TableRow<R, N> {
    let g = &t.grid;
    let (ib, tb) = cell_coord(wrap_pi(beta), g.b0, g.inv_db, t.nb);
    let vc = speed.max(L::splat(g.v_lo)).min(L::splat(g.v_hi));
    let (iv, tv) = cell_coord(vc, g.v0, g.inv_dv, t.nv);
    let ratio = speed / vc;
    TableRow {
        ib,
        tb,
        iv,
        tv,
        scale: ratio * ratio,
    }
}

/// Twin of `Lookup::table_at`: (P1, P2, M_P, mask) of each lane, the cells
/// gathered lane by lane.
#[inline(always)]
pub fn table_at<R: Real, const N: usize>(
    t: &Lookup<R>,
    row: &TableRow<R, N>,
    gamma: L<R, N>,
) -> [L<R, N>; 4] {
    let g = &t.grid;
    let (ig, tg) = cell_coord(gamma, g.g0, g.inv_dg, t.ng);
    let nb = t.nb;
    let plane = nb * t.ng;
    // Each lane's eight cells interpolated as the scalar lookup does, four
    // values at a time (the cells are stored by cell, not by value).
    let mut v: [L<R, N>; 4] = [L::zero(); 4];
    for k in 0..N {
        let base = row.iv[k] * plane + ig[k] * nb + row.ib[k];
        let r = interpolate(
            &t.cells,
            base,
            nb,
            plane,
            (row.tb.0[k], tg.0[k], row.tv.0[k]),
        );
        for j in 0..4 {
            v[j].0[k] = r[j];
        }
    }
    let scale = row.scale;
    [v[0] * scale, v[1] * scale, v[2] * scale, v[3]]
}

/// Twin of `Lookup::table_lookup`.
#[inline(always)]
pub fn table_lookup<R: Real, const N: usize>(
    t: &Lookup<R>,
    beta: L<R, N>,
    gamma: L<R, N>,
    speed: L<R, N>,
) -> [L<R, N>; 4] {
    table_at(t, &table_row(t, beta, speed), gamma)
}

/// Twin of `dynamics::aero_force_at`.
#[inline(always)]
pub fn aero_force_at<R: Real, const N: usize>(
    table: &Lookup<R>,
    body: &Body<R, N>,
    air: &Airflow<R, N>,
    row: &TableRow<R, N>,
    sail: L<R, N>,
) -> (V2<R, N>, L<R, N>, L<R, N>) {
    let [p1, p2, m, mask] = table_at(table, row, sail);
    let p1 = p1 * body.drag_scale;
    (air.flow.scale(p1) + air.flow.perp().scale(p2), m, mask)
}

/// Twin of `dynamics::aero_force`.
#[inline(always)]
pub fn aero_force<R: Real, const N: usize>(
    table: &Lookup<R>,
    body: &Body<R, N>,
    air: &Airflow<R, N>,
    sail: L<R, N>,
) -> (V2<R, N>, L<R, N>, L<R, N>) {
    aero_force_at(
        table,
        body,
        air,
        &table_row(table, air.beta, air.speed),
        sail,
    )
}

/// The tether of N trajectories during one step (twin of
/// `tether::TetherStep`).
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherStep<R, const N: usize> {
    pub anchor: V2<R, N>,
    pub anchor_vel: V2<R, N>,
    pub l0: L<R, N>,
    pub reel: L<R, N>,
}

/// Twin of `tether::TetherLoad`.
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherLoad<R, const N: usize> {
    pub force: V2<R, N>,
    pub moment: L<R, N>,
    pub tension: L<R, N>,
    pub pull_down: L<R, N>,
    pub length: L<R, N>,
    pub length_rate: L<R, N>,
    pub radial: V2<R, N>,
    pub hold_min: L<R, N>,
    pub hold_max: L<R, N>,
}

/// Twin of `tether::tether_force`.
#[inline(always)]
pub fn tether_force<R: Real, const N: usize>(
    tp: &TetherParams<R>,
    ts: &TetherStep<R, N>,
    s: &State<R, N>,
    w: V2<R, N>,
    tau: L<R, N>,
) -> TetherLoad<R, N> {
    if !tp.on {
        return TetherLoad::default();
    }
    let zero = L::zero();
    let arm = L::splat(tp.arm);
    let axis = V2::from_angle(s.heading);
    let attach = s.pos + axis.scale(arm);
    let v_attach = s.vel + axis.perp().scale(s.yaw_rate * arm);
    let anchor = ts.anchor + ts.anchor_vel.scale(tau);
    let rel = attach - anchor;
    let h = L::splat(tp.height);
    let length = (rel.dot(rel) + h * h).sqrt();
    let inv_l = L::one() / length;
    let l_dot = rel.dot(v_attach - ts.anchor_vel) * inv_l;
    let l0 = ts.l0 + ts.reel * tau;
    let stretched =
        (L::splat(tp.ea) * (length - l0) / l0 + L::splat(tp.damping) * (l_dot - ts.reel)).max(zero);
    let tension = L::select(length.gt(l0), stretched, zero);
    let v_rel = w - (v_attach + ts.anchor_vel).scale(L::c(0.5));
    let along = v_rel.dot(rel) * inv_l;
    let vn = v_rel - rel.scale(along * inv_l);
    let vn_z = -along * h * inv_l;
    let vn_abs = (vn.dot(vn) + vn_z * vn_z).sqrt();
    let drag = L::c(0.5) * L::splat(tp.drag_k) * length * vn_abs;
    let force = vn.scale(drag) - rel.scale(tension * inv_l);
    let horizontal = rel.dot(rel).sqrt();
    let taut = L::select(tension.gt(zero), L::one(), zero);
    let ceiling = L::from_fn(|k| tension_ceiling(tp, length.0[k]));
    TetherLoad {
        force,
        moment: arm * (axis.x * force.y - axis.y * force.x),
        tension,
        pull_down: tension * h * inv_l - drag * vn_z,
        length,
        length_rate: l_dot,
        radial: rel.scale(L::one() / (horizontal + L::c(1e-9))),
        hold_min: L::c(CONTROL_FLOOR_FACTOR * WINCH_PRETENSION_N) * horizontal * inv_l * taut,
        hold_max: ceiling * horizontal * inv_l * taut,
    }
}

/// Time derivative of N states (twin of `dynamics::Deriv`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Deriv<R, const N: usize> {
    pub vel: V2<R, N>,
    pub yaw_rate: L<R, N>,
    pub acc: V2<R, N>,
    pub yaw_acc: L<R, N>,
}

/// Twin of `dynamics::derivative`.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn derivative<R: Real, const N: usize>(
    table: &Lookup<R>,
    body: &Body<R, N>,
    s: &State<R, N>,
    c: &Controls<R, N>,
    w: V2<R, N>,
    dw: V2<R, N>,
    tp: &TetherParams<R>,
    ts: &TetherStep<R, N>,
    tau: L<R, N>,
) -> (Deriv<R, N>, L<R, N>) {
    let air = airflow(s.heading, w - s.vel);
    let (f_aero, m_aero, mask) = aero_force(table, body, &air, c.sail);
    let line = tether_force(tp, ts, s, w, tau);
    let axis = V2::from_angle(s.heading);
    let left = axis.perp();
    let ur = s.vel - w;
    let (y1, y2) = (ur.dot(axis), ur.dot(left));
    let rhs = f_aero + axis.scale(c.f1 + c.f2) + line.force;
    let r = s.yaw_rate;
    let b1 = rhs.dot(axis) + body.wind_axial * dw.dot(axis) - r * body.added_diff * y2;
    let b2 = rhs.dot(left) + body.wind_lateral * dw.dot(left) - r * body.added_diff * y1;
    let acc = axis.scale(b1 / body.mass_axial) + left.scale(b2 / body.mass_lateral);
    let m_thrust = (c.f2 - c.f1) * body.arm;
    let m_damp = body.yaw_damping * air.speed * r;
    (
        Deriv {
            vel: s.vel,
            yaw_rate: r,
            acc,
            yaw_acc: (m_aero + m_thrust + line.moment - m_damp) / body.inertia,
        },
        mask,
    )
}

#[inline(always)]
fn advance<R: Real, const N: usize>(s: &State<R, N>, d: &Deriv<R, N>, h: L<R, N>) -> State<R, N> {
    State {
        pos: s.pos + d.vel.scale(h),
        heading: s.heading + d.yaw_rate * h,
        vel: s.vel + d.acc.scale(h),
        yaw_rate: s.yaw_rate + d.yaw_acc * h,
    }
}

/// Twin of `dynamics::rk4_step`: one RK4 step of every lane, each with its
/// own wind, controls and step length.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rk4_step<R: Real, const N: usize>(
    table: &Lookup<R>,
    body: &Body<R, N>,
    s: &State<R, N>,
    c: &Controls<R, N>,
    w0: V2<R, N>,
    w1: V2<R, N>,
    dt: L<R, N>,
    tp: &TetherParams<R>,
    ts: &TetherStep<R, N>,
) -> (State<R, N>, L<R, N>) {
    let half = L::c(0.5) * dt;
    let dw = (w1 - w0).scale(L::one() / dt);
    let wm = (w0 + w1).scale(L::c(0.5));
    let z = L::zero();
    let (k1, mask) = derivative(table, body, s, c, w0, dw, tp, ts, z);
    let (k2, _) = derivative(table, body, &advance(s, &k1, half), c, wm, dw, tp, ts, half);
    let (k3, _) = derivative(table, body, &advance(s, &k2, half), c, wm, dw, tp, ts, half);
    let (k4, _) = derivative(table, body, &advance(s, &k3, dt), c, w1, dw, tp, ts, dt);
    let sixth = dt / L::c(6.0);
    let two = L::c(2.0);
    let comb = |a: L<R, N>, b: L<R, N>, c: L<R, N>, d: L<R, N>| (a + two * (b + c) + d) * sixth;
    let next = State {
        pos: s.pos
            + V2::new(
                comb(k1.vel.x, k2.vel.x, k3.vel.x, k4.vel.x),
                comb(k1.vel.y, k2.vel.y, k3.vel.y, k4.vel.y),
            ),
        heading: s.heading + comb(k1.yaw_rate, k2.yaw_rate, k3.yaw_rate, k4.yaw_rate),
        vel: s.vel
            + V2::new(
                comb(k1.acc.x, k2.acc.x, k3.acc.x, k4.acc.x),
                comb(k1.acc.y, k2.acc.y, k3.acc.y, k4.acc.y),
            ),
        yaw_rate: s.yaw_rate + comb(k1.yaw_acc, k2.yaw_acc, k3.yaw_acc, k4.yaw_acc),
    };
    (next, mask)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::flight::{Context, TrajectoryConsts};
    use crate::model::real::V2 as V;
    use crate::model::tether::TetherStep as ScalarStep;
    use crate::scenario::{self, Overrides};

    /// A small deterministic spread of values in [lo, hi].
    fn spread(i: usize, salt: u32, lo: f64, hi: f64) -> f64 {
        let x = crate::model::wind::philox::draw([7, 11], i as u32, salt, 3)[0];
        lo + (hi - lo) * (x as f64 / u32::MAX as f64)
    }

    fn check<R: Real, const N: usize>(toml: &str) {
        let run = scenario::from_str(
            toml,
            "t.toml",
            std::path::Path::new("."),
            &Overrides::default(),
        )
        .unwrap();
        let plan = &run.plan;
        let ctx = Context::<R>::new(plan);
        let tp = &ctx.tether;
        let body: [scalar::Body<R>; N] =
            std::array::from_fn(|i| TrajectoryConsts::<R>::new(plan, i as u32).body);
        let s: [scalar::State<R>; N] = std::array::from_fn(|i| scalar::State {
            pos: V::new(
                R::c(spread(i, 1, 0.0, 250.0)),
                R::c(spread(i, 2, -40.0, 160.0)),
            ),
            heading: R::c(spread(i, 3, -3.2, 3.2)),
            vel: V::new(R::c(spread(i, 4, -3.0, 3.0)), R::c(spread(i, 5, -3.0, 3.0))),
            yaw_rate: R::c(spread(i, 6, -0.3, 0.3)),
        });
        let c: [scalar::Controls<R>; N] = std::array::from_fn(|i| scalar::Controls {
            sail: R::c(spread(i, 7, -0.5, 0.5)),
            f1: R::c(spread(i, 8, -80.0, 80.0)),
            f2: R::c(spread(i, 9, -80.0, 80.0)),
        });
        // Lane 0 in a calm: the zero-airspeed branch.
        let wind = |i: usize, salt: u32| {
            if i == 0 {
                V::new(s[0].vel.x, s[0].vel.y)
            } else {
                V::new(
                    R::c(spread(i, salt, -9.0, 9.0)),
                    R::c(spread(i, salt + 1, -9.0, 9.0)),
                )
            }
        };
        let w0: [V<R>; N] = std::array::from_fn(|i| wind(i, 10));
        let w1: [V<R>; N] = std::array::from_fn(|i| if i == 0 { w0[0] } else { wind(i, 12) });
        let dt: [R; N] = std::array::from_fn(|i| R::c(if i % 3 == 0 { 0.05 } else { 0.025 }));
        let ts: [ScalarStep<R>; N] = std::array::from_fn(|i| ScalarStep {
            anchor: V::new(R::c(spread(i, 14, -10.0, 10.0)), R::c(60.0)),
            anchor_vel: V::new(R::zero(), R::c(spread(i, 15, 0.0, 0.5))),
            // Some lines taut, some slack.
            l0: R::c(spread(i, 16, 120.0, 300.0)),
            reel: R::c(spread(i, 17, -1.0, 1.0)),
        });
        if tp.on {
            // The spread puts some lines taut and some slack.
            let taut = (0..N)
                .filter(|&i| {
                    crate::model::tether::tether_force(tp, &ts[i], &s[i], w0[i], R::zero()).tension
                        > R::zero()
                })
                .count();
            assert!(taut > 0 && taut < N, "{taut} of {N} taut");
        }
        let lts = TetherStep {
            anchor: V2::from_fn(|i| ts[i].anchor),
            anchor_vel: V2::from_fn(|i| ts[i].anchor_vel),
            l0: L::from_fn(|i| ts[i].l0),
            reel: L::from_fn(|i| ts[i].reel),
        };
        let (next, mask) = rk4_step(
            &ctx.table,
            &Body::from_fn(|i| body[i]),
            &State::from_fn(|i| s[i]),
            &Controls::from_fn(|i| c[i]),
            V2::from_fn(|i| w0[i]),
            V2::from_fn(|i| w1[i]),
            L(dt),
            tp,
            &lts,
        );
        for i in 0..N {
            let (want, want_mask) = scalar::rk4_step(
                &ctx.table, &body[i], &s[i], &c[i], w0[i], w1[i], dt[i], tp, &ts[i],
            );
            let got = next.lane(i);
            let bits = |x: R| x.f64().to_bits();
            for (a, b) in [
                (got.pos.x, want.pos.x),
                (got.pos.y, want.pos.y),
                (got.heading, want.heading),
                (got.vel.x, want.vel.x),
                (got.vel.y, want.vel.y),
                (got.yaw_rate, want.yaw_rate),
                (mask.0[i], want_mask),
            ] {
                assert_eq!(bits(a), bits(b), "lane {i}: {got:?} vs {want:?}");
            }
        }
    }

    #[test]
    fn the_lane_rk4_step_equals_the_scalar_one_bit_for_bit() {
        let tethered = include_str!("../../../scenarios/tethered-sweep.toml");
        let free = include_str!("../../../scenarios/crop-survey.toml");
        for toml in [tethered, free] {
            check::<f32, 8>(toml);
            check::<f64, 4>(toml);
            check::<f32, 16>(toml);
        }
    }
}
