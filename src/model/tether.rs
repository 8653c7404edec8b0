//! The tether and its winch: one elastic line from an anchor on the ground
//! (fixed, or a vehicle driving a ground polyline) to an attachment point
//! on the hull axis at the aerostat's altitude (MODEL.md sections 13 and
//! 15).
//!
//! With the attachment point P at horizontal offset r from the anchor A and
//! altitude h (the state's with the vertical balance on, else the flight
//! altitude), the chord is L = sqrt(|r|^2 + h^2); L0 is the unstretched
//! length the winch pays out. A massless line is straight: its tension is
//! T = EA (L - L0) / L0 + c (dL/dt - dL0/dt) while L > L0, floored at zero
//! (never compressive), zero when L <= L0 (slack), and it pulls P towards
//! A. A line with weight w per unit length hangs in Irvine's elastic
//! catenary (Cable Structures, 1981), solved at every evaluation for the
//! horizontal and vertical tension (H, V) at P that put P at (|r|, h)
//! (`catenary`); its damping acts on the strain rate, the chord's rate
//! times the part of the chord's compliance that is the line's stretch.
//! The catenary is quasi-static (the line's own waves, at several hertz on
//! these lines, are faster than the aerostat's motion): a few Newton steps
//! per evaluation instead of a lumped-mass line's stiff states and short
//! steps. The line's pull at P, horizontal -H r / |r| on the planar
//! equations (force, and moment about G through the attachment point's
//! lever) and vertical V down, is what the free lift carries. Its normal
//! drag, the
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
    /// Mass per unit length, kg/m (0: a massless, straight line).
    pub mass_per_length_kg_m: f64,
    /// Coulomb friction coefficient of the line lying on the ground (0:
    /// frictionless, the anchor then carries the whole horizontal tension).
    pub ground_friction: f64,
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
    /// Whether the attachment point's altitude is the state's (the vertical
    /// balance on) rather than `height`.
    pub vertical: bool,
    /// The line's weight per unit length, N/m (0: massless).
    pub weight: R,
    /// The ground friction's fall of tension along a grounded line, N/m:
    /// the friction coefficient times `weight`.
    pub friction_w: R,
    /// Attachment point ahead of G along the hull axis, m.
    pub arm: R,
    /// Altitude of the attachment point above the anchor, m.
    pub height: R,
    pub ea: R,
    pub damping: R,
    /// 0.5 rho C_d d, kg/m^2.
    pub drag_k: R,
    pub free_lift: R,
    /// The free lift the winch's tension ceiling is a share of, N: the
    /// buoyancy control's most when there is one, else the design's.
    pub ceiling_lift: R,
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
            vertical: plan.vertical.is_some(),
            weight: R::c(t.mass_per_length_kg_m * crate::model::vertical::G_MPS2),
            friction_w: R::c(
                t.ground_friction * t.mass_per_length_kg_m * crate::model::vertical::G_MPS2,
            ),
            arm: R::c(plan.design.hull.cg_from_nose_m - t.attach_from_nose_m),
            height: R::c(plan.design.altitude_m),
            ea: R::c(t.ea_n),
            damping: R::c(t.damping_n_s_per_m),
            drag_k: R::c(0.5 * plan.rho_kg_m3 * t.drag_coefficient * t.diameter_m),
            free_lift: R::c(t.free_lift_n),
            ceiling_lift: R::c(
                plan.vertical
                    .as_ref()
                    .and_then(|v| v.buoyancy.as_ref())
                    .map_or(t.free_lift_n, |b| b.max_free_lift_n),
            ),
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
            vertical: false,
            weight: R::zero(),
            friction_w: R::zero(),
            arm: R::zero(),
            height: R::zero(),
            ea: R::zero(),
            damping: R::zero(),
            drag_k: R::zero(),
            free_lift: R::zero(),
            ceiling_lift: R::zero(),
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
/// The tether and the vertical balance during one integration step: the
/// anchor at the step's start and its velocity over the step (the chord),
/// the unstretched length at the start and the reel speed held over the
/// step; the free lift held over the step, N, and the vertical wind at the
/// step's start, m/s, and its rate over the step, m/s^2.
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherStep<T: Num> {
    pub anchor: V2<T>,
    pub anchor_vel: V2<T>,
    pub l0: T,
    pub reel: T,
    pub lift: T,
    pub wz: T,
    pub dwz: T,
}
}

/// Newton steps of the catenary solve: from the straight line's tension
/// the residual falls below f32's resolution in 4 on a taut line and in 6
/// from a slack one (`catenary_solves_irvines_equations`).
pub const CATENARY_ITERATIONS: usize = 8;

/// Irvine's elastic catenary at its upper end.
#[derive(Clone, Copy, Debug, Default)]
pub struct Catenary<T: Num> {
    /// Horizontal and vertical tension at the upper end, N.
    pub h: T,
    pub v: T,
    /// The line's stretch compliance L0 / EA over the chord's compliance
    /// along itself (1 for a straight line, towards 0 as it sags).
    pub stretch_share: T,
    /// How fast the horizontal tension grows as the upper end moves away
    /// horizontally at the same height, dH / dspan, N/m (EA / L0 for a
    /// taut line, a few newtons per metre for one that sags).
    pub radial_stiffness: T,
    /// The tension at the lower end, N, and its vertical part, N (0 where
    /// the line lies on the ground there).
    pub anchor_tension: T,
    pub anchor_v: T,
    /// How far the line lies on the ground from its lower end to the
    /// touchdown point, m (0 when it hangs free).
    pub grounded: T,
}

/// The cube root of `x` >= 0 to about 1e-4: x^(1/4) and four of
/// Newton's steps (the catenary's start needs no more).
#[inline(always)]
fn cbrt<T: Num>(x: T) -> T {
    let mut y = x.sqrt().sqrt().max(T::c(1e-6));
    for _ in 0..4 {
        y = (T::c(2.0) * y + x / (y * y)) / T::c(3.0);
    }
    y
}

/// asinh(y) / y for |y| up to a few: the series below 0.25 (error below
/// 1e-8), the logarithm above, through `Real::ln_lanes` (the twin of the
/// WGSL `ln_f32`).
#[inline(always)]
fn asinh_over<T: Num>(y: T) -> T {
    let y2 = y * y;
    let series = T::one()
        + y2 * (T::c(-1.0 / 6.0)
            + y2 * (T::c(3.0 / 40.0) + y2 * (T::c(-5.0 / 112.0) + y2 * T::c(35.0 / 1152.0))));
    let a = y.abs().max(T::c(0.25));
    let big = (a + (a * a + T::one()).sqrt()).map(|x| <T::R as Real>::ln_lanes([x])[0]) / a;
    T::select(y.abs().lt(T::c(0.25)), series, big)
}

/// The tension (H, V) at the upper end of a line of unstretched length
/// `l0` (m), weight `w` (N/m) and stiffness `ea` (N) whose upper end is
/// `span` (m) along and `rise` (m) above its lower end on flat ground.
/// Hanging free (V >= W, W = w L0), Irvine's equations
///     span = H L0 / EA + (H L0 / W) [asinh a - asinh b],
///     rise = (V - W / 2) L0 / EA + (H L0 / W) [sqrt(1 + a^2) - sqrt(1 + b^2)],
/// a = V / H, b = (V - W) / H, are written without the differences of
/// nearly equal terms that a taut line gives them (the difference of the
/// asinh is asinh of a sqrt(1 + b^2) - b sqrt(1 + a^2), of the roots
/// (a + b)(a - b) / (sum of the roots)). Where the free line would leave
/// its lower end downwards (V < W) it lies on the ground instead (the
/// mooring line's catenary with bottom contact, Faltinsen 1990, ch. 8):
/// the suspended length is L_s = V / w, touching down horizontally, and the
/// rest L_g = L0 - L_s lies straight along the ground, its tension falling
/// from H at the touchdown point by `mu_w` (the ground friction
/// coefficient times w, N/m) per metre towards the lower end, never below
/// zero; then
///     span = L_g + S_g + H L_s / EA + (H / w) asinh a,
///     rise = w L_s^2 / (2 EA) + (H / w) (sqrt(1 + a^2) - 1),
/// with S_g the grounded part's stretch, the integral of its tension over
/// EA. The two meet with their Jacobians at V = W, so one Newton iteration
/// serves both, from the straight line's tension, the horizontal tension
/// kept within a factor 4 of its last value per step and V, on the ground,
/// first put on the rise's curve (a step of Newton's method on the span
/// alone, which the two-dimensional step does not survive where most of
/// the line lies on the ground). A line longer than the span and the rise
/// together would heap on the ground: H falls towards zero and V towards
/// the weight of the line hanging straight down, w times the rise.
#[inline(always)]
pub fn catenary<T: Num>(span: T, rise: T, l0: T, w: T, ea: T, mu_w: T) -> Catenary<T> {
    let one = T::one();
    let zero = T::zero();
    let total = w * l0;
    let chord = (span * span + rise * rise).sqrt();
    let cos = span / chord;
    let sin = rise / chord;
    // The start, from the shallow-sag cable equation chord = L0 (1 + T /
    // EA) - b / T^2, b = q^2 chord^3 / 24 with the transverse load q = w
    // cos: a taut line's stretch tension EA (chord - L0) / L0, a slack
    // one's sag tension sqrt(b / (L0 - chord)), and where the two meet
    // (chord = L0) the root (EA b / L0)^(1/3), which bounds the first
    // from below and the second from above.
    let q = w * cos;
    let b = q * q * chord * chord * chord / T::c(24.0);
    let stretch = ea * (chord - l0) / l0;
    let sag = (b / (l0 - chord).max(T::c(1e-9) * l0)).sqrt();
    let meet = cbrt(ea * b / l0);
    let t0 = T::select(chord.gt(l0), stretch.max(meet), sag.min(meet));
    let mut h = (t0 * cos).max(T::c(1e-3) * (total + one));
    let mut v = t0 * sin + T::c(0.5) * total;
    let inv_ea = one / ea;
    let mut share = one;
    let mut stiffness = zero;
    for _ in 0..CATENARY_ITERATIONS {
        // On the ground, V first set to what lifts the suspended part to
        // the rise at this H (L_s = sqrt(r^2 + 2 r H / w), r the rise less
        // the part's stretch at the last L_s): the step then moves H
        // along the rise's own curve, where the span is monotone in it.
        let c = h / w;
        let s_last = v / w;
        let r = (rise - T::c(0.5) * w * s_last * s_last * inv_ea).max(zero);
        v = T::select(v.lt(total), w * (r * (r + T::c(2.0) * c)).sqrt(), v);
        let a = v / h;
        let b = (v - total) / h;
        let sa = (one + a * a).sqrt();
        let sb = (one + b * b).sqrt();
        // g = sinh(asinh a - asinh b) / W, without cancellation.
        let same = (a * b).gt(zero);
        let g = T::select(
            same,
            (a + b) / (h * (a * sb + b * sa)),
            (a * sb - b * sa) / total,
        );
        let y = g * total;
        let s_y = asinh_over(y);
        let prod = sa * sb;
        let ground = v.lt(total);
        let lie = lying(l0, w, mu_w, h, v, inv_ea);
        let x = T::select(ground, lie.x, h * l0 * (inv_ea + g * s_y));
        let z = T::select(
            ground,
            lie.z,
            l0 * ((v - T::c(0.5) * total) * inv_ea + (a + b) / (sa + sb)),
        );
        // d span / dH, d span / dV, d rise / dH, d rise / dV.
        let j11 = T::select(ground, lie.j11, l0 * (inv_ea + g * (s_y - one / prod)));
        let j12f = -l0 * (a + b) / (h * (sa + sb) * prod);
        let j12 = T::select(ground, lie.j12, j12f);
        let j21 = T::select(ground, lie.j21, j12f);
        let j22 = T::select(ground, lie.j22, l0 * (inv_ea + g / prod));
        let (fx, fz) = (x - span, z - rise);
        let det = j11 * j22 - j12 * j21;
        let dh = (j22 * fx - j12 * fz) / det;
        let dv = (j11 * fz - j21 * fx) / det;
        h = (h - dh).max(T::c(0.25) * h).min(T::c(4.0) * h);
        v = v - dv;
        // Along the chord (cos, sin): u^T J u.
        let along = j11 * cos * cos + (j12 + j21) * cos * sin + j22 * sin * sin;
        share = (l0 * inv_ea / along).min(one);
        stiffness = j22 / det;
    }
    let ground = v.lt(total);
    let lie = lying(l0, w, mu_w, h, v, inv_ea);
    let v_a = v - total;
    Catenary {
        h,
        v,
        stretch_share: share,
        radial_stiffness: stiffness,
        anchor_tension: T::select(ground, lie.anchor, (h * h + v_a * v_a).sqrt()),
        anchor_v: T::select(ground, zero, v_a),
        grounded: T::select(ground, lie.grounded, zero),
    }
}

/// A line partly on the ground (`catenary`): its upper end's offsets and
/// their Jacobian in (H, V), the tension at its lower end and how far it
/// lies on the ground, m.
#[derive(Clone, Copy, Debug, Default)]
struct Lying<T: Num> {
    x: T,
    z: T,
    j11: T,
    j12: T,
    j21: T,
    j22: T,
    anchor: T,
    grounded: T,
}

/// The line of `catenary` lying on the ground from its lower end at
/// horizontal tension `h` and vertical tension `v` at the top: the
/// suspended length L_s = V / w (V kept above a millionth of the line's
/// weight), the grounded L_g = L0 - L_s, the length over which the grounded
/// part carries tension min(L_g, H / mu_w) (all of it without friction).
#[inline(always)]
fn lying<T: Num>(l0: T, w: T, mu_w: T, h: T, v: T, inv_ea: T) -> Lying<T> {
    let one = T::one();
    let v = v.max(T::c(1e-6) * w * l0);
    let a = v / h;
    let sa = (one + a * a).sqrt();
    let s = v / w;
    let lg = (l0 - s).max(T::zero());
    let loaded = lg.min(h / mu_w.max(T::c(1e-30)));
    let anchor = h - mu_w * loaded;
    let stretch = (h - T::c(0.5) * mu_w * loaded) * loaded * inv_ea;
    let s_a = asinh_over(a);
    let over = s / h;
    let j12 = -over * a / (sa * (sa + one));
    Lying {
        x: lg + stretch + s * (h * inv_ea + s_a),
        z: s * (T::c(0.5) * v * inv_ea + a / (sa + one)),
        j11: (loaded + s) * inv_ea + over * (s_a - one / sa),
        j12: j12 + (h - anchor) * inv_ea / w,
        j21: j12,
        j22: s * inv_ea + over / sa,
        anchor,
        grounded: lg + stretch,
    }
}

/// What the line does to the aerostat at one instant.
#[derive(Clone, Copy, Debug, Default)]
pub struct TetherLoad<T: Num> {
    /// Horizontal force at the attachment point (tension and the lumped
    /// line drag), N, and its moment about G, N m.
    pub force: V2<T>,
    pub moment: T,
    /// Line tension at the aerostat, N (0 when slack).
    pub tension: T,
    /// The line's tension at the anchor, N, its direction there as its
    /// vertical and horizontal parts (any positive multiple; the chord for
    /// a massless line, (0, 1) where it lies on the ground), and how far it
    /// lies on the ground from the anchor, m.
    pub anchor_tension: T,
    pub anchor_up: T,
    pub anchor_along: T,
    pub grounded: T,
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
    /// Altitude of the attachment point above the anchor, m, and its
    /// horizontal distance from it, m.
    pub height: T,
    pub horizontal: T,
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
    let h = if tp.vertical {
        s.z
    } else {
        T::splat(tp.height)
    };
    let length = (rel.dot(rel) + h * h).sqrt();
    let inv_l = T::one() / length;
    let mut l_dot = rel.dot(v_attach - ts.anchor_vel) * inv_l;
    if tp.vertical {
        l_dot = l_dot + h * s.vz * inv_l;
    }
    let l0 = ts.l0 + ts.reel * tau;
    let horizontal = rel.dot(rel).sqrt();
    let (pull, tension, pull_v, held, anchor) = if tp.weight > <T::R as num_traits::Zero>::zero() {
        // The catenary's (H, V) at P, the strain rate's damping along its
        // tangent there, the whole never compressive. The horizontal pull
        // falls by only its radial stiffness per metre the aerostat gives
        // towards the anchor: what it keeps over `LINE_GIVE_M` is held
        // whatever the winch's band allows.
        let cat = catenary(
            horizontal,
            h,
            l0,
            T::splat(tp.weight),
            T::splat(tp.ea),
            T::splat(tp.friction_w),
        );
        let top = (cat.h * cat.h + cat.v * cat.v).sqrt();
        let damped = top + T::splat(tp.damping) * (l_dot - ts.reel) * cat.stretch_share;
        let k = damped.max(zero) / top;
        let radial = rel.scale(T::one() / (horizontal + T::c(1e-9)));
        let held = cat.h * k - cat.radial_stiffness * T::c(LINE_GIVE_M);
        (
            radial.scale(cat.h * k),
            top * k,
            cat.v * k,
            held,
            [cat.anchor_tension * k, cat.anchor_v, cat.h, cat.grounded],
        )
    } else {
        let stretched = (T::splat(tp.ea) * (length - l0) / l0
            + T::splat(tp.damping) * (l_dot - ts.reel))
            .max(zero);
        let tension = T::select(length.gt(l0), stretched, zero);
        (
            rel.scale(tension * inv_l),
            tension,
            tension * h * inv_l,
            zero,
            [tension, h, horizontal, zero],
        )
    };
    // Normal relative wind of the line (unit vector e = (rel, h) / L),
    // drag over its length, half of it here.
    let v_rel = w - (v_attach + ts.anchor_vel).scale(T::c(0.5));
    let (along, vn_z) = if tp.vertical {
        let vr_z = ts.wz + ts.dwz * tau - T::c(0.5) * s.vz;
        let along = (v_rel.dot(rel) + vr_z * h) * inv_l;
        (along, vr_z - along * h * inv_l)
    } else {
        let along = v_rel.dot(rel) * inv_l;
        (along, -along * h * inv_l)
    };
    let vn = v_rel - rel.scale(along * inv_l);
    let vn_abs = (vn.dot(vn) + vn_z * vn_z).sqrt();
    let drag = T::c(0.5) * T::splat(tp.drag_k) * length * vn_abs;
    let force = vn.scale(drag) - pull;
    // A slack line holds nothing.
    let taut = T::select(tension.gt(zero), T::one(), zero);
    TetherLoad {
        force,
        moment: arm * (axis.x * force.y - axis.y * force.x),
        tension,
        anchor_tension: anchor[0],
        anchor_up: anchor[1],
        anchor_along: anchor[2],
        grounded: anchor[3],
        pull_down: pull_v - drag * vn_z,
        length,
        length_rate: l_dot,
        radial: rel.scale(T::one() / (horizontal + T::c(1e-9))),
        hold_min: (T::c(CONTROL_FLOOR_FACTOR * WINCH_PRETENSION_N) * horizontal * inv_l).max(held)
            * taut,
        hold_max: tension_ceiling(tp, h, length) * horizontal * inv_l * taut,
        height: h,
        horizontal,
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

/// The line counts as at the drum's end within this of its longest
/// unstretched length, m (`result::limit_of`: the line too short).
pub const DRUM_END_M: f64 = 0.5;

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
/// How far towards the anchor the controller lets a heavy line draw the
/// aerostat before it counts on the line's pull falling, m: the tracking
/// error a unit of the allocation's residual stands for (`force_ref`).
/// A taut line sheds its pull within millimetres; a sagging one keeps
/// nearly all of it over this metre, and the engines must push against it.
pub const LINE_GIVE_M: f64 = 1.0;
/// How much harder than the controller wants a heavy line may pull before
/// the winch pays it out, as a share of one engine's largest thrust: a
/// quarter (an eighth of both engines') leaves the engines their authority
/// against a line that would draw the aerostat in, and a line held at the
/// pull it has otherwise keeps its stiffness for tracking (docs/model.md,
/// "The winch's planning", gives the trade as measured).
pub const WINCH_EXCESS_THRUST_SHARE: f64 = 0.25;
/// Ceiling of the tension band, as the fraction of the free lift the line's
/// downward pull may take.
pub const WINCH_CEILING_LIFT_FRAC: f64 = 0.5;

/// The tension ceiling of the winch's band with the attachment point
/// `height` m up and the chord `length` (m), N.
#[inline(always)]
pub fn tension_ceiling<T: Num>(tp: &TetherParams<T::R>, height: T, length: T) -> T {
    T::c(WINCH_CEILING_LIFT_FRAC) * T::splat(tp.ceiling_lift) * length / height.max(T::one())
}

/// The winch's reel-speed command (m/s, positive paying out): a tension
/// servo with a radius loop inside its band. The radius loop reels towards
/// the unstretched length that puts the line, at its present strain, at the
/// radius the attachment point has when G is on the path point abreast of
/// the aerostat at its altitude, with a heavy line's sag added (the
/// shallow-sag excess q^2 L^3 / (24 T^2) of the transverse weight q, or
/// the line lying on the ground); a heavy line is planned on no more than
/// the pull `wanted` (N) the controller asks of it with `excess` (N) on
/// top, so that a line pulling harder is paid out (that
/// radius's rate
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
    wanted: T,
    excess: T,
    abandoned: T::Mask,
) -> T {
    let zero = T::zero();
    if !tp.on {
        return zero;
    }
    let one = T::one();
    let ea = T::splat(tp.ea);
    let h = line.height;
    // Where the attachment point is when G is on the path point abreast of
    // it, and how fast its radius changes as the profile moves along the
    // path (fed forward).
    let nearest = s.pos - track.tangent.perp().scale(track.cross_track);
    let r = nearest + V2::from_angle(s.heading).scale(T::splat(tp.arm)) - ts.anchor;
    let path_len = (r.dot(r) + h * h).sqrt();
    let path_rate = track.tangent.scale(track.speed).dot(r) / path_len;
    let stretch = one + line.tension / ea;
    let cos_path = r.dot(r).sqrt() / path_len;
    let cos_line = line.horizontal / line.length;
    // A heavy line is planned on no more than the pull the controller
    // wants from it and `WINCH_EXCESS_THRUST_SHARE` of one engine's thrust
    // (a top tension of that pull and the weight of the line's height, as
    // a line touching down has): where the line pulls harder than that, the
    // winch pays it out towards the pull that leaves the engines their
    // thrust, and elsewhere it keeps the present tension, which keeps the
    // line stiff for tracking.
    let planned = if tp.weight > <T::R as num_traits::Zero>::zero() {
        let w = T::splat(tp.weight);
        line.tension.min(wanted + w * h + excess)
    } else {
        line.tension
    };
    let to_path = unstretched_for(tp, path_len, cos_path, planned);
    let radius = path_rate / stretch
        + (T::c(WINCH_RADIUS_GAIN_PER_S) * (to_path - ts.l0)).max(-T::c(WINCH_PULL_MPS));
    let floor = unstretched_for(tp, line.length, cos_line, T::c(WINCH_PRETENSION_N));
    let ceiling = unstretched_for(
        tp,
        line.length,
        cos_line,
        tension_ceiling(tp, h, line.length),
    );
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

/// The unstretched length that gives tension `t` (N) at the aerostat with
/// the chord `chord` (m) at `cos` from the horizontal, m: chord / (1 + T /
/// EA) for a massless line. A heavy one is planned on at least
/// `WINCH_PRETENSION_N` of horizontal pull (a top tension of that and the
/// weight of the line's height, w h, what a line lying on the ground with
/// that pull has), with the shorter of the shallow-sag cable equation,
/// chord = L0 (1 + T / EA) - q^2 chord^3 / (24 T^2), q = w cos, and, where
/// a line of that pull touches down short of the anchor, the line on the
/// ground (MODEL.md section 17): H = T - w h, a = H / w, L_s = sqrt(h^2 + 2
/// h a) hanging over x_s = a asinh(L_s / a), L0 = span - x_s + L_s (the
/// winch's planning, not the catenary's solve: the shallow-sag form alone
/// asks for ever more line as the pull falls, and a line lying on the
/// ground only lies longer).
#[inline(always)]
pub fn unstretched_for<T: Num>(tp: &TetherParams<T::R>, chord: T, cos: T, t: T) -> T {
    let stretch = T::one() + t / T::splat(tp.ea);
    if tp.weight > <T::R as num_traits::Zero>::zero() {
        let w = T::splat(tp.weight);
        let q = w * cos;
        let span = chord * cos;
        let h = (chord * chord - span * span).max(T::zero()).sqrt();
        let t = t.max(w * h + T::c(WINCH_PRETENSION_N));
        let sag = (chord + (q * q) * (chord * chord * chord) / (T::c(24.0) * (t * t))) / stretch;
        let a = (t - w * h) / w;
        let hanging = (h * h + T::c(2.0) * h * a).sqrt();
        let reach = hanging * asinh_over(hanging / a);
        let lying = (span - reach + hanging) / stretch;
        T::select(reach.lt(span), sag.min(lying), sag)
    } else {
        chord / stretch
    }
}

/// The unstretched length a winch starts with when the scenario gives
/// none, m: the line just taut, or a heavy line at the tension of its own
/// weight (at least the pretension).
#[inline(always)]
pub fn starting_length<T: Num>(tp: &TetherParams<T::R>, chord: T, cos: T) -> T {
    if tp.weight > <T::R as num_traits::Zero>::zero() {
        unstretched_for(tp, chord, cos, T::splat(tp.weight) * chord)
    } else {
        chord
    }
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
