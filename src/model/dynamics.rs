//! Planar 3-DOF equations of motion and the RK4 step.
//!
//! Paper eq. 6, m xdd = P_x + F_x, m ydd = P_y + F_y, I add = M_P + M_F,
//! extended by the added mass of the air (MODEL.md section 2; switched off,
//! this is eq. 6 exactly). With relative velocity u_r = v - w and the added
//! mass tensor A = R diag(a1, a2) R^T, the force of the air on the body is
//! -d(A u_r)/dt plus the displaced-air term rho Vol dw/dt, so
//!     (m + A) vdot = P + F + (rho Vol + A) wdot - Adot u_r,
//!     Adot u_r = R r (a1 - a2) (y2, y1)  with body components y = R^T u_r.
//! The Munk moment is part of the aerodynamic table and is not added here.
//! With the vertical balance on, the altitude and its rate join the state
//! (`vertical::vertical_acc`); else they stay as they start.
//! `derivative` and `rk4_step` are the twins of the WGSL functions.

use crate::model::aero::{Lookup, TableRow};
use crate::model::num::{lanes, Num};
use crate::model::real::{fast_atan2, Real, V2};
pub use crate::model::state::{Controls, State};
use crate::model::tether::{tether_force, TetherParams, TetherStep};
use crate::model::vertical::{vertical_acc, VerticalParams};

lanes! {
/// Mass constants of one trajectory (or N) in the working precision.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Body<T: Num> {
    /// m + a1 and m + a2, kg.
    pub mass_axial: T,
    pub mass_lateral: T,
    /// a1 - a2, kg.
    pub added_diff: T,
    /// rho Vol + a1, rho Vol + a2, kg (coefficients of wdot).
    pub wind_axial: T,
    pub wind_lateral: T,
    /// I + I_a, kg m^2.
    pub inertia: T,
    /// Engine arm d, m.
    pub arm: T,
    /// Multiplier on P1 (parameter uncertainty).
    pub drag_scale: T,
    /// Fin yaw damping, kg m: the moment -yaw_damping V r at airspeed V
    /// and yaw rate r (zero without fins).
    pub yaw_damping: T,
}
}
impl<R: Real> Body<R> {
    /// From mass properties, scaling the rigid mass and inertia by
    /// `mass_scale`; `yaw_damping` in kg m (`SemiEmpirical::fin_yaw_damping`).
    pub fn new(
        m: &crate::model::mass::MassProps,
        arm_m: f64,
        mass_scale: f64,
        drag_scale: f64,
        yaw_damping: f64,
    ) -> Self {
        let mass = m.mass_kg * mass_scale;
        Self {
            mass_axial: R::c(mass + m.added_axial_kg),
            mass_lateral: R::c(mass + m.added_lateral_kg),
            added_diff: R::c(m.added_axial_kg - m.added_lateral_kg),
            wind_axial: R::c(m.displaced_kg + m.added_axial_kg),
            wind_lateral: R::c(m.displaced_kg + m.added_lateral_kg),
            inertia: R::c(m.inertia_kg_m2 * mass_scale + m.added_inertia_kg_m2),
            arm: R::c(arm_m),
            drag_scale: R::c(drag_scale),
            yaw_damping: R::c(yaw_damping),
        }
    }
}

/// Time derivative of a state.
#[derive(Clone, Copy, Debug, Default)]
pub struct Deriv<T: Num> {
    pub vel: V2<T>,
    pub yaw_rate: T,
    pub acc: V2<T>,
    pub yaw_acc: T,
    pub vz: T,
    pub acc_z: T,
}

/// Relative airflow seen by the hull.
#[derive(Clone, Copy, Debug)]
pub struct Airflow<T: Num> {
    /// Airspeed |w - v|, m/s.
    pub speed: T,
    /// Unit vector of the flow (direction the air moves relative to the hull).
    pub flow: V2<T>,
    /// Hull angle beta_a: from where the relative wind comes from to the nose, rad.
    pub beta: T,
}

/// The relative airflow for heading `heading` and relative air velocity `v_air = w - v`.
#[inline(always)]
pub fn airflow<T: Num>(heading: T, v_air: V2<T>) -> Airflow<T> {
    let speed = v_air.norm();
    let moving = speed.gt(T::c(1e-9));
    let flow = V2::select(
        moving,
        v_air.scale(T::one() / speed),
        V2::new(T::one(), T::zero()),
    );
    // The relative wind comes from -flow.
    let from = fast_atan2(-flow.y, -flow.x);
    Airflow {
        speed,
        flow,
        beta: heading - from,
    }
}

/// Aerodynamic force (global, N), yaw moment (N m) and fallback mask.
#[inline(always)]
pub fn aero_force<T: Num>(
    table: &Lookup<T::R>,
    body: &Body<T>,
    air: &Airflow<T>,
    sail: T,
) -> (V2<T>, T, T) {
    aero_force_at(
        table,
        body,
        air,
        &table.table_row(air.beta, air.speed),
        sail,
    )
}

/// `aero_force` at the table row `row` of the airflow `air` (the
/// allocation's sail candidates share one).
#[inline(always)]
pub fn aero_force_at<T: Num>(
    table: &Lookup<T::R>,
    body: &Body<T>,
    air: &Airflow<T>,
    row: &TableRow<T>,
    sail: T,
) -> (V2<T>, T, T) {
    let [p1, p2, m, mask] = table.table_at(row, sail);
    let p1 = p1 * body.drag_scale;
    (air.flow.scale(p1) + air.flow.perp().scale(p2), m, mask)
}

/// State derivative under controls `c`, wind `w` and wind rate `dw` (m/s^2),
/// with the tether (if any) and the vertical balance `tau` seconds into the
/// step. Returns the derivative and the table's fallback mask at this
/// evaluation.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn derivative<T: Num>(
    table: &Lookup<T::R>,
    body: &Body<T>,
    s: &State<T>,
    c: &Controls<T>,
    w: V2<T>,
    dw: V2<T>,
    tp: &TetherParams<T::R>,
    vp: &VerticalParams<T::R>,
    ts: &TetherStep<T>,
    tau: T,
) -> (Deriv<T>, T) {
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
    let (vz, acc_z) = if vp.on {
        let wz = ts.wz + ts.dwz * tau;
        (
            s.vz,
            vertical_acc(vp, body, s, ts.lift, line.pull_down, wz, ts.dwz),
        )
    } else {
        (T::zero(), T::zero())
    };
    (
        Deriv {
            vel: s.vel,
            yaw_rate: r,
            acc,
            yaw_acc: (m_aero + m_thrust + line.moment - m_damp) / body.inertia,
            vz,
            acc_z,
        },
        mask,
    )
}

#[inline(always)]
fn advance<T: Num>(s: &State<T>, d: &Deriv<T>, h: T) -> State<T> {
    State {
        pos: s.pos + d.vel.scale(h),
        heading: s.heading + d.yaw_rate * h,
        vel: s.vel + d.acc.scale(h),
        yaw_rate: s.yaw_rate + d.yaw_acc * h,
        z: s.z + d.vz * h,
        vz: s.vz + d.acc_z * h,
    }
}

/// One classical RK4 step of length `dt` with the wind linear from `w0` to
/// `w1` over the step, controls held and the tether `ts` moving over it
/// (each trajectory with its own wind, controls and step length).
/// Returns the new state and the fallback mask of the first stage.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
pub fn rk4_step<T: Num>(
    table: &Lookup<T::R>,
    body: &Body<T>,
    s: &State<T>,
    c: &Controls<T>,
    w0: V2<T>,
    w1: V2<T>,
    dt: T,
    tp: &TetherParams<T::R>,
    vp: &VerticalParams<T::R>,
    ts: &TetherStep<T>,
) -> (State<T>, T) {
    let half = T::c(0.5) * dt;
    let dw = (w1 - w0).scale(T::one() / dt);
    let wm = (w0 + w1).scale(T::c(0.5));
    let z = T::zero();
    let stage =
        |s: &State<T>, w: V2<T>, tau: T| derivative(table, body, s, c, w, dw, tp, vp, ts, tau);
    let (k1, mask) = stage(s, w0, z);
    let (k2, _) = stage(&advance(s, &k1, half), wm, half);
    let (k3, _) = stage(&advance(s, &k2, half), wm, half);
    let (k4, _) = stage(&advance(s, &k3, dt), w1, dt);
    let sixth = dt / T::c(6.0);
    let two = T::c(2.0);
    let comb = |a: T, b: T, c: T, d: T| (a + two * (b + c) + d) * sixth;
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
        z: s.z + comb(k1.vz, k2.vz, k3.vz, k4.vz),
        vz: s.vz + comb(k1.acc_z, k2.acc_z, k3.acc_z, k4.acc_z),
    };
    (next, mask)
}
