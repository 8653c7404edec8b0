//! The tether and its winch: one massless, straight, elastic line from an
//! anchor on the ground (fixed, or a vehicle driving a ground polyline) to an
//! attachment point on the hull axis at the flight altitude (MODEL.md
//! section 13; Lambert & Nahon's tethered aerostat and KiteModels.jl's KPS3
//! reduce to this with one segment).
//!
//! With the attachment point P at horizontal offset r from the anchor A and
//! altitude h, the line's length is L = sqrt(|r|^2 + h^2) and its tension
//! T = EA (L - L0) / L0 + c (dL/dt - dL0/dt) while L > L0, floored at zero
//! (never compressive), zero when L <= L0 (slack); L0 is the unstretched
//! length the winch pays out. The line pulls P towards A: its horizontal
//! part -T r / L acts on the planar equations (force, and moment about G
//! through the attachment point's lever), its vertical part T h / L is what
//! the aerostat's free lift must carry. The line's normal drag, the
//! integral of 0.5 rho C_d d v_n^2 along it with the relative wind taken
//! uniform at the flight altitude's (conservative: the wind is weaker
//! lower down) and the line moving as the mean of its ends, is lumped half
//! at the aerostat, as lumped tether models do.
//!
//! The winch sets the reel speed dL0/dt within a speed and an acceleration
//! limit; its electrical power is T times the reel-in speed over its
//! efficiency, and reeling out recovers T times the reel-out speed times
//! the efficiency when it is regenerative (else nothing).
//! `tether_force`, `anchor_at` and `winch_power` are the twins of the WGSL
//! functions of the same names.

use crate::model::num::{lanes, Num};
use crate::model::real::{Real, V2};
use crate::model::state::State;

/// Where the tether is anchored, m in the scenario's frame.
#[derive(Clone, Debug, PartialEq)]
pub enum Anchor {
    Fixed([f64; 2]),
    /// A vehicle driving the ground polyline at a constant speed from its
    /// first point, stopping at its last.
    Towed {
        points_m: Vec<[f64; 2]>,
        speed_mps: f64,
    },
}

/// A tethered design's line and winch (validated, SI units).
#[derive(Clone, Debug, PartialEq)]
pub struct Tether {
    pub anchor: Anchor,
    /// Attachment point on the hull axis, m aft of the nose.
    pub attach_from_nose_m: f64,
    /// Unstretched length paid out at the start, m (`None`: the line just
    /// taut), and the most the drum holds, m.
    pub length_m: Option<f64>,
    pub max_length_m: f64,
    /// Axial stiffness E A, N, and damping c, N s/m.
    pub ea_n: f64,
    pub damping_n_s_per_m: f64,
    /// Line diameter, m, and normal drag coefficient.
    pub diameter_m: f64,
    pub drag_coefficient: f64,
    /// Free lift of the aerostat (buoyancy minus weight), N.
    pub free_lift_n: f64,
    /// Winch reel speed and acceleration limits, m/s and m/s^2.
    pub reel_speed_mps: f64,
    pub reel_accel_mps2: f64,
    /// Winch efficiency (electrical to mechanical), and whether reeling out
    /// recovers energy.
    pub winch_efficiency: f64,
    pub regenerative: bool,
}

/// Shortest unstretched length the winch reels in to, m.
pub const MIN_LENGTH_M: f64 = 5.0;

/// Tension histogram of a trajectory: `TENSION_BINS` logarithmic bins from
/// `TENSION_LO_N` to `TENSION_HI_N` (bin 0 also counts tensions below, the
/// last those above); a slack step counts in none.
pub const TENSION_BINS: usize = 64;
pub const TENSION_LO_N: f64 = 1.0;
pub const TENSION_HI_N: f64 = 1e5;

/// Bin of a tension `t` > 0.
#[inline]
pub fn tension_bin<R: Real>(t: R) -> usize {
    let per = R::c(TENSION_BINS as f64 / (TENSION_HI_N / TENSION_LO_N).log2());
    let x = (t.max(R::c(TENSION_LO_N)) / R::c(TENSION_LO_N)).log2() * per;
    (x.max(R::zero()).index()).min(TENSION_BINS - 1)
}

/// The tension exceeded for a fraction `q` of the counted steps, from the
/// histogram (log-linear inside a bin; the bins are 20 % wide).
pub fn tension_quantile(hist: &[u32], steps: u32, q: f64) -> f64 {
    let total = steps as f64;
    if total <= 0.0 {
        return f64::NAN;
    }
    let taut: f64 = hist.iter().map(|&c| c as f64).sum();
    // Slack steps (tension 0) sit below every bin: the quantile's rank
    // among the taut steps.
    let target = q * total - (total - taut);
    if target <= 0.0 {
        return 0.0;
    }
    let ratio = (TENSION_HI_N / TENSION_LO_N).powf(1.0 / TENSION_BINS as f64);
    let mut acc = 0.0;
    for (i, &c) in hist.iter().enumerate() {
        let c = c as f64;
        if acc + c >= target && c > 0.0 {
            let f = (target - acc) / c;
            return TENSION_LO_N * ratio.powf(i as f64 + f);
        }
        acc += c;
    }
    TENSION_HI_N
}

/// One segment of the anchor's ground path in the working precision.
#[derive(Clone, Copy, Debug, Default)]
pub struct AnchorSegment<R> {
    pub start: V2<R>,
    pub tangent: V2<R>,
    pub length: R,
    /// Arc length at the segment's start, m.
    pub s0: R,
}

/// Tether constants in the working precision, in the engines' local frame.
#[derive(Clone, Debug)]
pub struct TetherParams<R> {
    /// Whether the design is tethered (all else zero when not).
    pub on: bool,
    /// Attachment point ahead of G along the hull axis, m.
    pub arm: R,
    /// Altitude of the attachment point above the anchor, m.
    pub height: R,
    pub ea: R,
    pub damping: R,
    /// 0.5 rho C_d d, kg/m^2.
    pub drag_k: R,
    pub free_lift: R,
    pub reel_max: R,
    /// Reel speed change per step, m/s.
    pub reel_step: R,
    pub l_min: R,
    pub l_max: R,
    /// Unstretched length at the start (0: just taut), m.
    pub l_start: R,
    pub efficiency: R,
    /// 1 when reeling out recovers energy, else 0.
    pub regen: R,
    /// The anchor's path (one zero-length segment for a fixed anchor) and
    /// the vehicle's speed, m/s.
    pub anchor: Vec<AnchorSegment<R>>,
    pub anchor_speed: R,
}

impl<R: Real> TetherParams<R> {
    /// The tether of `plan` in a frame with its origin at `origin` (m).
    pub fn new(plan: &crate::model::Plan, origin: [f64; 2]) -> Self {
        let Some(t) = &plan.tether else {
            return Self::off();
        };
        let pts: Vec<[f64; 2]> = match &t.anchor {
            Anchor::Fixed(p) => vec![*p, *p],
            Anchor::Towed { points_m, .. } => points_m.clone(),
        };
        let mut anchor = Vec::new();
        let mut s0 = 0.0;
        for w in pts.windows(2) {
            let (a, b) = (
                [w[0][0] - origin[0], w[0][1] - origin[1]],
                [w[1][0] - origin[0], w[1][1] - origin[1]],
            );
            let d = [b[0] - a[0], b[1] - a[1]];
            let len = d[0].hypot(d[1]);
            let tan = if len > 0.0 {
                [d[0] / len, d[1] / len]
            } else {
                [1.0, 0.0]
            };
            anchor.push(AnchorSegment {
                start: V2::new(R::c(a[0]), R::c(a[1])),
                tangent: V2::new(R::c(tan[0]), R::c(tan[1])),
                length: R::c(len),
                s0: R::c(s0),
            });
            s0 += len;
        }
        let dt = plan.mission.step_s;
        Self {
            on: true,
            arm: R::c(plan.design.hull.cg_from_nose_m - t.attach_from_nose_m),
            height: R::c(plan.design.altitude_m),
            ea: R::c(t.ea_n),
            damping: R::c(t.damping_n_s_per_m),
            drag_k: R::c(0.5 * plan.rho_kg_m3 * t.drag_coefficient * t.diameter_m),
            free_lift: R::c(t.free_lift_n),
            reel_max: R::c(t.reel_speed_mps),
            reel_step: R::c(t.reel_accel_mps2 * dt),
            l_min: R::c(MIN_LENGTH_M),
            l_max: R::c(t.max_length_m),
            l_start: R::c(t.length_m.unwrap_or(0.0)),
            efficiency: R::c(t.winch_efficiency),
            regen: if t.regenerative { R::one() } else { R::zero() },
            anchor,
            anchor_speed: R::c(match &t.anchor {
                Anchor::Fixed(_) => 0.0,
                Anchor::Towed { speed_mps, .. } => *speed_mps,
            }),
        }
    }

    /// An untethered design.
    pub fn off() -> Self {
        Self {
            on: false,
            arm: R::zero(),
            height: R::zero(),
            ea: R::zero(),
            damping: R::zero(),
            drag_k: R::zero(),
            free_lift: R::zero(),
            reel_max: R::zero(),
            reel_step: R::zero(),
            l_min: R::zero(),
            l_max: R::zero(),
            l_start: R::zero(),
            efficiency: R::one(),
            regen: R::zero(),
            anchor: vec![AnchorSegment::default()],
            anchor_speed: R::zero(),
        }
    }
}

/// The anchor's position at time `t` (s): along its path at the vehicle's
/// speed, stopped at the end.
#[inline]
pub fn anchor_at<R: Real>(tp: &TetherParams<R>, t: R) -> V2<R> {
    let last = tp.anchor.len() - 1;
    let total = tp.anchor[last].s0 + tp.anchor[last].length;
    let s = (tp.anchor_speed * t).min(total);
    let mut i = 0;
    while i < last && tp.anchor[i + 1].s0 <= s {
        i += 1;
    }
    let seg = &tp.anchor[i];
    seg.start + seg.tangent.scale((s - seg.s0).min(seg.length))
}

lanes! {
/// The tether during one integration step: the anchor at the step's start
/// and its velocity over the step (the chord), the unstretched length at
/// the start and the reel speed held over the step.
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherStep<T: Num> {
    pub anchor: V2<T>,
    pub anchor_vel: V2<T>,
    pub l0: T,
    pub reel: T,
}
}

/// What the line does to the aerostat at one instant.
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherLoad<T: Num> {
    /// Horizontal force at the attachment point (tension and the lumped
    /// line drag), N, and its moment about G, N m.
    pub force: V2<T>,
    pub moment: T,
    /// Line tension, N (0 when slack).
    pub tension: T,
    /// Downward pull on the aerostat, N: T h / L less the lumped drag's
    /// upward part.
    pub pull_down: T,
    /// Stretched length, m, and its rate, m/s.
    pub length: T,
    pub length_rate: T,
    /// Horizontal unit vector from the anchor to the attachment point.
    pub radial: V2<T>,
    /// The horizontal pull towards the anchor the winch's tension band
    /// holds, N: from `CONTROL_FLOOR_FACTOR` times its floor to its
    /// ceiling while the line is taut (zero when slack or untethered).
    pub hold_min: T,
    pub hold_max: T,
}

/// The line's load on state `s` in wind `w`, `tau` seconds into the step.
#[inline(always)]
pub fn tether_force<T: Num>(
    tp: &TetherParams<T::R>,
    ts: &TetherStep<T>,
    s: &State<T>,
    w: V2<T>,
    tau: T,
) -> TetherLoad<T> {
    if !tp.on {
        return TetherLoad::default();
    }
    let zero = T::zero();
    let arm = T::splat(tp.arm);
    let axis = V2::from_angle(s.heading);
    let attach = s.pos + axis.scale(arm);
    let v_attach = s.vel + axis.perp().scale(s.yaw_rate * arm);
    let anchor = ts.anchor + ts.anchor_vel.scale(tau);
    let rel = attach - anchor;
    let h = T::splat(tp.height);
    let length = (rel.dot(rel) + h * h).sqrt();
    let inv_l = T::one() / length;
    let l_dot = rel.dot(v_attach - ts.anchor_vel) * inv_l;
    let l0 = ts.l0 + ts.reel * tau;
    let stretched =
        (T::splat(tp.ea) * (length - l0) / l0 + T::splat(tp.damping) * (l_dot - ts.reel)).max(zero);
    let tension = T::select(length.gt(l0), stretched, zero);
    // Normal relative wind of the line (unit vector e = (rel, h) / L),
    // drag over its length, half of it here.
    let v_rel = w - (v_attach + ts.anchor_vel).scale(T::c(0.5));
    let along = v_rel.dot(rel) * inv_l;
    let vn = v_rel - rel.scale(along * inv_l);
    let vn_z = -along * h * inv_l;
    let vn_abs = (vn.dot(vn) + vn_z * vn_z).sqrt();
    let drag = T::c(0.5) * T::splat(tp.drag_k) * length * vn_abs;
    let force = vn.scale(drag) - rel.scale(tension * inv_l);
    let horizontal = rel.dot(rel).sqrt();
    // A slack line holds nothing.
    let taut = T::select(tension.gt(zero), T::one(), zero);
    TetherLoad {
        force,
        moment: arm * (axis.x * force.y - axis.y * force.x),
        tension,
        pull_down: tension * h * inv_l - drag * vn_z,
        length,
        length_rate: l_dot,
        radial: rel.scale(T::one() / (horizontal + T::c(1e-9))),
        hold_min: T::c(CONTROL_FLOOR_FACTOR * WINCH_PRETENSION_N) * horizontal * inv_l * taut,
        hold_max: tension_ceiling(tp, length) * horizontal * inv_l * taut,
    }
}

/// Electrical power of the winch at tension `t` and reel speed `reel`
/// (positive paying out), W: negative when it recovers energy.
#[inline(always)]
pub fn winch_power<T: Num>(tp: &TetherParams<T::R>, t: T, reel: T) -> T {
    let eff = T::splat(tp.efficiency);
    T::select(
        reel.lt(T::zero()),
        -t * reel / eff,
        -t * reel * eff * T::splat(tp.regen),
    )
}

/// Fastest the winch reels in beyond the path's own rate to pull the
/// aerostat towards the path, m/s.
pub const WINCH_PULL_MPS: f64 = 0.3;
/// Gain of the winch's radius loop, 1/s.
pub const WINCH_RADIUS_GAIN_PER_S: f64 = 0.5;
/// Gain of the winch's tension band, 1/s: a tension outside the band
/// returns into it with this rate.
pub const WINCH_TENSION_GAIN_PER_S: f64 = 2.0;
/// Floor of the tension band, N: a slack line that snaps taut again loads
/// it many times over, so the winch never lets the line go slack.
pub const WINCH_PRETENSION_N: f64 = 5.0;
/// The controller plans on the line holding at least this multiple of the
/// winch's floor: below it the sail and engines supply the outward pull.
pub const CONTROL_FLOOR_FACTOR: f64 = 1.0;
/// Ceiling of the tension band, as the fraction of the free lift the line's
/// downward pull may take.
pub const WINCH_CEILING_LIFT_FRAC: f64 = 0.5;

/// The tension ceiling of the winch's band at stretched length `length`, N.
#[inline(always)]
pub fn tension_ceiling<T: Num>(tp: &TetherParams<T::R>, length: T) -> T {
    T::c(WINCH_CEILING_LIFT_FRAC) * T::splat(tp.free_lift) * length / T::splat(tp.height)
}

/// The winch's reel-speed command (m/s, positive paying out): a tension
/// servo with a radius loop inside its band. The radius loop reels towards
/// the unstretched length that puts the line, at its present strain, at the
/// radius the attachment point has when G is on the path point abreast of
/// the aerostat (that radius's rate
/// along the path fed forward, pulling in at most `WINCH_PULL_MPS` faster).
/// The band keeps the tension between `WINCH_PRETENSION_N` and
/// `tension_ceiling`: with the line's own rate fed forward, the reel speed
/// stays between the two speeds that bring the unstretched length to the
/// one giving the floor's and the ceiling's tension at the present geometry
/// at `WINCH_TENSION_GAIN_PER_S` (so a slack line is taken in, and taut
/// again at the line's own rate, and an overloaded one paid out). Held
/// (zero) once the mission is abandoned.
#[inline(always)]
pub fn winch_command<T: Num>(
    tp: &TetherParams<T::R>,
    ts: &TetherStep<T>,
    s: &State<T>,
    track: &crate::model::path::Tracking<T>,
    line: &TetherLoad<T>,
    abandoned: T::Mask,
) -> T {
    let zero = T::zero();
    if !tp.on {
        return zero;
    }
    let one = T::one();
    let ea = T::splat(tp.ea);
    let h = T::splat(tp.height);
    // Where the attachment point is when G is on the path point abreast of
    // it, and how fast its radius changes as the profile moves along the
    // path (fed forward).
    let nearest = s.pos - track.tangent.perp().scale(track.cross_track);
    let r = nearest + V2::from_angle(s.heading).scale(T::splat(tp.arm)) - ts.anchor;
    let path_len = (r.dot(r) + h * h).sqrt();
    let path_rate = track.tangent.scale(track.speed).dot(r) / path_len;
    let stretch = one + line.tension / ea;
    let to_path = path_len / stretch;
    let radius = path_rate / stretch
        + (T::c(WINCH_RADIUS_GAIN_PER_S) * (to_path - ts.l0)).max(-T::c(WINCH_PULL_MPS));
    let floor = line.length / (one + T::c(WINCH_PRETENSION_N) / ea);
    let ceiling = line.length / (one + tension_ceiling(tp, line.length) / ea);
    let k = T::c(WINCH_TENSION_GAIN_PER_S);
    let fastest_out = line.length_rate + k * (floor - ts.l0);
    let fastest_in = line.length_rate + k * (ceiling - ts.l0);
    let reel_max = T::splat(tp.reel_max);
    let cmd = radius
        .min(fastest_out)
        .max(fastest_in)
        .max(-reel_max)
        .min(reel_max);
    T::select(abandoned, zero, cmd)
}

/// The reel speed of the next step (m/s): towards the command within the
/// acceleration limit, and within the drum (the line between its shortest
/// and longest lengths at the step's end).
#[inline(always)]
pub fn winch_reel<T: Num>(tp: &TetherParams<T::R>, reel: T, cmd: T, l0: T, dt: T) -> T {
    let step = T::splat(tp.reel_step);
    let r = reel + (cmd - reel).max(-step).min(step);
    r.max((T::splat(tp.l_min) - l0) / dt)
        .min((T::splat(tp.l_max) - l0) / dt)
}
