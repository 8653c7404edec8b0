//! The vertical balance: the altitude of G and its rate as a state, moved
//! by the free lift (buoyancy less weight), the line's downward pull, the
//! hull's vertical drag and the vertical wind (MODEL.md section 15), and
//! the optional buoyancy control that holds the mission altitude by
//! changing the free lift within a range at a limited rate.
//!
//! The hull stays level (the model is planar in its attitude): the vertical
//! equation is (m + a2) zdd = FL - P_line + D_z + (rho Vol + a2) w_z', with
//! a2 Lamb's transverse added mass (the hull is axisymmetric, so the
//! vertical added mass is the lateral one), P_line the line's downward
//! pull at the attachment point (`tether::TetherLoad::pull_down`) and the
//! crossflow drag D_z = -0.5 rho C_z A_side |vz - w_z| (vz - w_z).
//! `vertical_acc`, `buoyancy_command` and `buoyancy_lift` are the twins of
//! the WGSL functions of the same names.

use crate::model::dynamics::Body;
use crate::model::num::Num;
use crate::model::real::Real;
use crate::model::state::State;

/// Standard gravity, m/s^2 (the free lift's weight equivalent).
pub const G_MPS2: f64 = 9.80665;

/// Vertical crossflow drag coefficient of the hull on its side area: a
/// circular cylinder's subcritical 1.2 (Hoerner, Fluid-Dynamic Drag, 1965,
/// ch. 3) times Allen and Perkins' end effect 0.65 for fineness 4-6 (NACA
/// TR 1048, 1951), the `aero::builtin::CROSSFLOW_ETA` of the lateral
/// crossflow. Vertical speeds stay below 1 m/s, where the hull's Reynolds
/// number (about 2e5) is subcritical.
pub const VERTICAL_DRAG_COEFFICIENT: f64 = 1.2 * crate::model::aero::builtin::CROSSFLOW_ETA;

/// The vertical balance of a design (validated, SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Vertical {
    /// Free lift at the start (the design's), N.
    pub free_lift_n: f64,
    /// Vertical drag coefficient on the hull's side area.
    pub drag_coefficient: f64,
    /// Below this altitude the trajectory ends `pulled_down`, m.
    pub floor_m: f64,
    pub buoyancy: Option<Buoyancy>,
}

/// Buoyancy control (ballonet or volume change): the free lift moves
/// within a range at a rate limit, and each newton changed costs energy.
/// The mass stays the design's (a volume change, as the authors'
/// tensegrity aerostat makes, moves no mass).
#[derive(Clone, Debug, PartialEq)]
pub struct Buoyancy {
    pub min_free_lift_n: f64,
    pub max_free_lift_n: f64,
    /// Fastest change, N/s.
    pub rate_n_per_s: f64,
    /// Energy per newton of free lift changed (either way), J/N.
    pub cost_j_per_n: f64,
    /// Natural frequency of the altitude-hold loop, rad/s (critically damped).
    pub hold_frequency_rad_s: f64,
    /// The free lift moves only while the command is more than this away, N.
    pub deadband_n: f64,
}

/// Line elevation histogram: `ELEVATION_BINS` bins of 2 degrees from 0 to
/// 90 degrees at the anchor (bin 0 also counts the line below the
/// horizontal, the last the vertical).
pub const ELEVATION_BINS: usize = 45;
pub const ELEVATION_BIN_DEG: f64 = 2.0;

/// Bin of an elevation `e` (rad).
#[inline]
pub fn elevation_bin<R: Real>(e: R) -> usize {
    let x = e * R::c(180.0 / std::f64::consts::PI / ELEVATION_BIN_DEG);
    (x.max(R::zero()).index()).min(ELEVATION_BINS - 1)
}

/// The elevation (deg) below which a fraction `q` of the counted steps
/// lie, from the histogram (linear inside a bin).
pub fn elevation_quantile(hist: &[u32], q: f64) -> f64 {
    let total: f64 = hist.iter().map(|&c| c as f64).sum();
    if total <= 0.0 {
        return f64::NAN;
    }
    let target = q * total;
    let mut acc = 0.0;
    for (i, &c) in hist.iter().enumerate() {
        let c = c as f64;
        if c > 0.0 && acc + c >= target {
            return (i as f64 + (target - acc) / c) * ELEVATION_BIN_DEG;
        }
        acc += c;
    }
    90.0
}

/// Vertical constants in the working precision.
#[derive(Clone, Copy, Debug)]
pub struct VerticalParams<R> {
    /// Whether the altitude is a state (all else unused when not).
    pub on: bool,
    /// 0.5 rho C_z A_side, kg/m.
    pub drag_k: R,
    /// Free lift at the start, N.
    pub lift: R,
    /// The mission altitude, m, and the floor, m.
    pub target: R,
    pub floor: R,
    /// Buoyancy control: on, the free lift's range, its change per step,
    /// N, the energy per newton, J/N, and the hold loop's gains, N/m and
    /// N s/m.
    pub control: bool,
    pub lift_min: R,
    pub lift_max: R,
    pub lift_step: R,
    pub cost: R,
    pub k_p: R,
    pub k_d: R,
    /// The share of the way the filtered command moves towards the loop's
    /// at each control instant, 1 - exp(-omega T_c): a first-order filter
    /// at the loop's frequency, so that the free lift does not chase the
    /// line's own oscillation (near 2 rad/s on the bundled lines) and the
    /// turbulence's fast part.
    pub ff_gain: R,
    /// The free lift moves only while the command is more than this away,
    /// N (the valves' and blowers' band).
    pub deadband: R,
}

impl<R: Real> VerticalParams<R> {
    /// The vertical balance of `plan` (off when it has none, the target
    /// still the flight altitude, where the altitude then stays).
    pub fn new(plan: &crate::model::Plan) -> Self {
        let Some(v) = &plan.vertical else {
            return Self {
                target: R::c(plan.design.altitude_m),
                ..Self::off()
            };
        };
        let hull = &plan.design.hull;
        // The loop's mass: the design's with the vertical added mass.
        let m_z = plan.mass.mass_kg + plan.mass.added_lateral_kg;
        let b = v.buoyancy.as_ref();
        let w = b.map_or(0.0, |b| b.hold_frequency_rad_s);
        Self {
            on: true,
            drag_k: R::c(0.5 * plan.rho_kg_m3 * v.drag_coefficient * hull.side_area_m2()),
            lift: R::c(v.free_lift_n),
            target: R::c(plan.design.altitude_m),
            floor: R::c(v.floor_m),
            control: b.is_some(),
            lift_min: R::c(b.map_or(v.free_lift_n, |b| b.min_free_lift_n)),
            lift_max: R::c(b.map_or(v.free_lift_n, |b| b.max_free_lift_n)),
            lift_step: R::c(b.map_or(0.0, |b| b.rate_n_per_s) * plan.mission.step_s),
            cost: R::c(b.map_or(0.0, |b| b.cost_j_per_n)),
            k_p: R::c(m_z * w * w),
            k_d: R::c(2.0 * m_z * w),
            ff_gain: R::c(1.0 - (-w * plan.mission.control_period_s).exp()),
            deadband: R::c(b.map_or(0.0, |b| b.deadband_n)),
        }
    }

    /// The altitude pinned at the flight altitude.
    pub fn off() -> Self {
        Self {
            on: false,
            drag_k: R::zero(),
            lift: R::zero(),
            target: R::zero(),
            floor: R::zero(),
            control: false,
            lift_min: R::zero(),
            lift_max: R::zero(),
            lift_step: R::zero(),
            cost: R::zero(),
            k_p: R::zero(),
            k_d: R::zero(),
            ff_gain: R::zero(),
            deadband: R::zero(),
        }
    }
}

/// Vertical acceleration of state `s`, m/s^2: free lift `lift` (N), the
/// line's downward pull `pull_down` (N), the vertical wind `wz` (m/s) and
/// its rate `dwz` (m/s^2).
#[inline(always)]
pub fn vertical_acc<T: Num>(
    vp: &VerticalParams<T::R>,
    body: &Body<T>,
    s: &State<T>,
    lift: T,
    pull_down: T,
    wz: T,
    dwz: T,
) -> T {
    let rel = s.vz - wz;
    let drag = -T::splat(vp.drag_k) * rel.abs() * rel;
    (lift - pull_down + drag + body.wind_lateral * dwz) / body.mass_lateral
}

/// The buoyancy control's free-lift command, N, filtered on from
/// `lift_ff`: the line's pull down `pull_down` fed forward and a
/// critically damped hold of the mission altitude (a PD loop: with the
/// pull fed forward no static error is left for an integral to remove),
/// through a first-order filter at the loop's frequency, within the range.
#[inline(always)]
pub fn buoyancy_command<T: Num>(
    vp: &VerticalParams<T::R>,
    s: &State<T>,
    pull_down: T,
    lift_ff: T,
) -> T {
    let raw = pull_down + T::splat(vp.k_p) * (T::splat(vp.target) - s.z) - T::splat(vp.k_d) * s.vz;
    let cmd = lift_ff + T::splat(vp.ff_gain) * (raw - lift_ff);
    cmd.max(T::splat(vp.lift_min)).min(T::splat(vp.lift_max))
}

/// The free lift of the next step, N: towards the command `cmd` within the
/// rate limit, once the command is more than the deadband away.
#[inline(always)]
pub fn buoyancy_lift<T: Num>(vp: &VerticalParams<T::R>, lift: T, cmd: T) -> T {
    let step = T::splat(vp.lift_step);
    let off = cmd - lift;
    let moved = lift + off.max(-step).min(step);
    T::select(off.abs().gt(T::splat(vp.deadband)), moved, lift)
}
