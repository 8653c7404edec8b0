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
//! `vertical_acc`, `buoyancy_command`, `buoyancy_lift` and
//! `buoyancy_energy` are the twins of the WGSL functions of the same names.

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
/// within a range at a rate limit, and each newton changed costs energy,
/// by its own law in each direction. The mass stays the design's (a volume
/// change, as the authors' tensegrity aerostat makes, moves no mass).
#[derive(Clone, Debug, PartialEq)]
pub struct Buoyancy {
    pub min_free_lift_n: f64,
    pub max_free_lift_n: f64,
    /// Fastest change, N/s.
    pub rate_n_per_s: f64,
    /// Energy per newton of free lift gained and per newton lost, J/N
    /// (negative: energy recovered; a cycle never gains: their sum is not
    /// negative).
    pub raise_j_per_n: f64,
    pub lower_j_per_n: f64,
    /// Natural frequency of the altitude-hold loop, rad/s (critically damped).
    pub hold_frequency_rad_s: f64,
    /// The free lift moves only while the command is more than this away, N.
    pub deadband_n: f64,
    /// Altitude band of the hold, m: the loop wakes when the altitude
    /// leaves the mission altitude by more than this, and rests (the free
    /// lift held) once it is back within half of it.
    pub band_m: f64,
}

/// Energy of raising the free lift by one newton and of lowering it by one
/// (`raise_j_per_n`, `lower_j_per_n`) by default: the bundled hull changes
/// its lift against its envelope's superpressure, 300 Pa (a ballonet's
/// blower filling it with air, or the tensegrity's members drawing the
/// envelope in, at 50 % efficiency: dp / (rho g eta) at 1.2 kg/m^3, MODEL.md
/// section 17), and raises it by letting the superpressure push the air out
/// or the envelope back (a valve, or members let out), which costs nothing.
pub const RAISE_J_PER_N: f64 = 0.0;
pub const LOWER_J_PER_N: f64 = 50.0;

/// Altitude band of the hold by default, m: 2 % of the bundled 100 m
/// flight altitude, within which a survey camera's ground footprint
/// changes by 2 %.
pub const HOLD_BAND_M: f64 = 2.0;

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
    /// N, the energy per newton gained and lost, J/N, and the hold loop's
    /// gains, N/m and N s/m.
    pub control: bool,
    pub lift_min: R,
    pub lift_max: R,
    pub lift_step: R,
    pub cost_raise: R,
    pub cost_lower: R,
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
    /// The hold's altitude band, m (`Buoyancy::band_m`), and the lead
    /// of the altitude it is judged on, s (1 / omega: the altitude the
    /// vertical rate reaches in the loop's time).
    pub band: R,
    pub lead: R,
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
            cost_raise: R::c(b.map_or(0.0, |b| b.raise_j_per_n)),
            cost_lower: R::c(b.map_or(0.0, |b| b.lower_j_per_n)),
            k_p: R::c(m_z * w * w),
            k_d: R::c(2.0 * m_z * w),
            ff_gain: R::c(1.0 - (-w * plan.mission.control_period_s).exp()),
            deadband: R::c(b.map_or(0.0, |b| b.deadband_n)),
            band: R::c(b.map_or(0.0, |b| b.band_m)),
            lead: R::c(if w > 0.0 { 1.0 / w } else { 0.0 }),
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
            cost_raise: R::zero(),
            cost_lower: R::zero(),
            k_p: R::zero(),
            k_d: R::zero(),
            ff_gain: R::zero(),
            deadband: R::zero(),
            band: R::zero(),
            lead: R::zero(),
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

/// The buoyancy control's free-lift command, N, and whether the hold is
/// awake, from the filter's state `lift_ff` and whether the hold was
/// awake. Awake, the command is the line's pull down `pull_down` fed
/// forward and a critically damped hold of the mission altitude (a PD
/// loop: with the pull fed forward no static error is left for an integral
/// to remove); resting, it is the pull alone, the free lift that balances
/// the line where the aerostat is. Either passes through a first-order
/// filter at the loop's frequency and stays within the range. The hold
/// wakes when the altitude, or the altitude its vertical rate reaches in
/// the loop's time (`lead`), leaves the mission altitude by more than the
/// band, and rests once both are back within half the band. Awake
/// throughout, the PD loop answers the vertical rate's noise and the
/// deadband's steps, and each newton it moves is paid for.
#[inline(always)]
pub fn buoyancy_command<T: Num>(
    vp: &VerticalParams<T::R>,
    s: &State<T>,
    pull_down: T,
    lift_ff: T,
    awake: T::Mask,
) -> (T, T::Mask) {
    let e = s.z - T::splat(vp.target);
    let off = e.abs().max((e + T::splat(vp.lead) * s.vz).abs());
    let band = T::splat(vp.band);
    let awake = (awake & off.ge(T::c(0.5) * band)) | off.gt(band);
    let hold = pull_down - T::splat(vp.k_p) * e - T::splat(vp.k_d) * s.vz;
    let raw = T::select(awake, hold, pull_down);
    let cmd = lift_ff + T::splat(vp.ff_gain) * (raw - lift_ff);
    (
        cmd.max(T::splat(vp.lift_min)).min(T::splat(vp.lift_max)),
        awake,
    )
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

/// Energy of moving the free lift from `from` to `to`, J: the raising law
/// per newton gained, the lowering law per newton lost.
#[inline(always)]
pub fn buoyancy_energy<T: Num>(vp: &VerticalParams<T::R>, from: T, to: T) -> T {
    let d = to - from;
    T::select(
        d.gt(T::zero()),
        T::splat(vp.cost_raise) * d,
        -T::splat(vp.cost_lower) * d,
    )
}
