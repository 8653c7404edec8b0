//! Mission paths: waypoint polylines, the lawnmower survey generator, and
//! the two ways a trajectory is measured against its path.
//!
//! Guidance (`path_track`) steers along one segment at a time, or along the
//! arc of a corner the controller plans to turn at a radius, and gives the
//! speed profile of the turn plan (`turn_plan::plan_turns`): braking into a
//! corner and accelerating out of it. It moves to the next segment where the
//! aerostat crosses the corner's bisector. The reported tracking error (`path_nearest`) is measured against the path
//! itself: the signed distance to the nearest point of the polyline within
//! an arc-length window around the progress made so far, positive to the
//! left of the direction of travel (the paper's s - s_bar). The window keeps
//! the parallel lines of a survey apart; the error does not depend on the
//! lookahead or on when guidance switches segments.

use crate::model::num::{Mask, Num};
use crate::model::real::{Real, V2};

/// A planned path in the global frame, m.
#[derive(Clone, Debug, PartialEq)]
pub struct Path {
    pub waypoints: Vec<[f64; 2]>,
    /// Half-width of the corridor the aerostat should stay inside, m.
    pub corridor_half_width_m: f64,
}

/// A lawnmower survey of a rectangle.
#[derive(Clone, Debug, PartialEq)]
pub struct Survey {
    /// Corner where the first line starts, m.
    pub origin_m: [f64; 2],
    /// Length of each survey line, m.
    pub length_m: f64,
    /// Extent across the lines, m.
    pub width_m: f64,
    /// Distance between adjacent lines, m.
    pub line_spacing_m: f64,
    /// Direction of the first line, rad counter-clockwise from east.
    pub orientation_rad: f64,
}

impl Survey {
    /// Waypoints of the survey: lines alternate direction, stepping to the left.
    pub fn waypoints(&self) -> Vec<[f64; 2]> {
        let (s, c) = self.orientation_rad.sin_cos();
        let along = [c, s];
        let across = [-s, c];
        let lines = (self.width_m / self.line_spacing_m + 1e-9).floor() as usize + 1;
        let mut pts = Vec::with_capacity(2 * lines);
        for j in 0..lines {
            let off = j as f64 * self.line_spacing_m;
            let (a, b) = if j % 2 == 0 {
                (0.0, self.length_m)
            } else {
                (self.length_m, 0.0)
            };
            for t in [a, b] {
                pts.push([
                    self.origin_m[0] + along[0] * t + across[0] * off,
                    self.origin_m[1] + along[1] * t + across[1] * off,
                ]);
            }
        }
        pts
    }
}

impl Path {
    pub fn length_m(&self) -> f64 {
        self.waypoints
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .sum()
    }
    /// Half-width of the arc-length window in which the tracking error looks
    /// for the nearest point of the path, m: half the shortest segment, so
    /// that a point of the path closer along the path than any other leg is
    /// never confused with a neighbouring leg (the lines of a survey are at
    /// least one connecting segment apart along the path).
    pub fn metric_window_m(&self) -> f64 {
        let shortest = self
            .waypoints
            .windows(2)
            .map(|w| ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt())
            .fold(f64::INFINITY, f64::min);
        0.5 * shortest
    }
    /// Bounding box (min x, min y, max x, max y), m.
    pub fn bounds(&self) -> [f64; 4] {
        let mut b = [f64::MAX, f64::MAX, f64::MIN, f64::MIN];
        for p in &self.waypoints {
            b = [
                b[0].min(p[0]),
                b[1].min(p[1]),
                b[2].max(p[0]),
                b[3].max(p[1]),
            ];
        }
        b
    }
}

/// One segment in the working precision.
#[derive(Clone, Copy, Debug, Default)]
pub struct Segment<R> {
    pub start: V2<R>,
    pub tangent: V2<R>,
    pub length: R,
    /// Arc length at the segment start, m.
    pub s0: R,
    /// The turn planned at the corner where this segment ends (none after
    /// the last): distance from the corner to where its arc begins, m (0 for
    /// a stop-and-pivot), ...
    pub turn_tangent: R,
    /// ... the speed at which the corner is passed, m/s (0 for a pivot) ...
    pub turn_speed: R,
    /// ... and the signed curvature of its arc, 1/m (positive turning left, 0
    /// for a pivot).
    pub turn_curvature: R,
}

/// The path prepared for the step loop.
#[derive(Clone, Debug)]
pub struct PathGeom<R> {
    pub segments: Vec<Segment<R>>,
    pub total_length: R,
    pub corridor: R,
    /// Half-width of the arc-length window of `path_nearest`, m.
    pub window: R,
    /// Reference ground speed between turns, m/s.
    pub cruise_speed: R,
    /// Acceleration of the speed profile into and out of turns in calm
    /// air, m/s^2 (`path_track` raises it in wind).
    pub turn_accel: R,
    /// Yaw acceleration at which guidance's curvature ramps into and out of
    /// a planned arc, rad/s^2 (the heading loop's limit; infinite: a step).
    pub yaw_accel: R,
}

/// The turn planned at one corner (f64, before conversion).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Turn {
    /// Distance from the corner to where the arc begins, m (0: no arc).
    pub tangent: f64,
    /// Speed at which the corner is passed, m/s (0: stop and pivot).
    pub speed: f64,
    /// Signed curvature of the arc, 1/m (positive left; 0: no arc).
    pub curvature: f64,
}

/// How far beyond a pivot corner the braking profile aims, m: the profile
/// stops and starts at the speed of this much of its ramp, so that guidance
/// passes the corner and a start from rest gets going.
pub const STOP_MARGIN_M: f64 = 0.2;

impl<R: Real> PathGeom<R> {
    /// The path's geometry with a stop-and-pivot planned at every corner
    /// (`turn_plan::plan_turns` replaces the plan).
    pub fn new(path: &Path, cruise_speed_mps: f64, turn_accel_mps2: f64) -> Self {
        let mut segments = Vec::new();
        let mut s0 = 0.0;
        let window = path.metric_window_m();
        for w in path.waypoints.windows(2) {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            segments.push(Segment {
                start: V2::new(R::c(w[0][0]), R::c(w[0][1])),
                tangent: V2::new(R::c(d[0] / len), R::c(d[1] / len)),
                length: R::c(len),
                s0: R::c(s0),
                turn_tangent: R::zero(),
                turn_speed: R::zero(),
                turn_curvature: R::zero(),
            });
            s0 += len;
        }
        Self {
            segments,
            total_length: R::c(s0),
            corridor: R::c(path.corridor_half_width_m),
            window: R::c(window),
            cruise_speed: R::c(cruise_speed_mps),
            turn_accel: R::c(turn_accel_mps2),
            yaw_accel: R::c(f64::INFINITY),
        }
    }

    /// The geometry with `turns[k]` planned at the corner where segment k
    /// ends, their curvature ramped in and out at `yaw_accel_rad_s2`.
    pub fn with_turns(mut self, turns: &[Turn], yaw_accel_rad_s2: f64) -> Self {
        self.yaw_accel = R::c(yaw_accel_rad_s2);
        for (s, t) in self.segments.iter_mut().zip(turns) {
            s.turn_tangent = R::c(t.tangent);
            s.turn_speed = R::c(t.speed);
            s.turn_curvature = R::c(t.curvature);
        }
        self
    }
}

/// What guidance steers along: the current segment, or the arc of a corner.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tracking<T: Num> {
    /// Signed distance to the reference line or arc, m, positive left.
    pub cross_track: T,
    /// Unit tangent of the reference at the aerostat.
    pub tangent: V2<T>,
    /// Signed curvature guidance feeds forward, 1/m (positive turning
    /// left): the planned arc's, ramped linearly across each of its ends
    /// (`arc_ramp`).
    pub curvature: T,
    /// Ground speed the turn plan allows here, m/s.
    pub speed: T,
    /// 1 where the profile stops or starts (up to twice the speed of the stop
    /// margin's ramp, 3 margins along it), falling to 0 at four times that
    /// speed (15 margins along).
    pub stopping: T,
    /// How far the aerostat is past the path's end along the last segment,
    /// m (0 short of it and on every other segment).
    pub beyond: T,
    /// The speed from which the profile's acceleration brakes to rest
    /// across the distance back to the path, sqrt(2 a (|e| + beyond)) with
    /// e the cross-track error, at most the cruise speed, m/s: the speed
    /// back of an aerostat drawn off the path where the profile itself is
    /// slow or has ended (guidance on a tether: at a pivot, past the end).
    pub recover: T,
}

/// The segments of each trajectory, field by field (gathered from the
/// path at each trajectory's own index).
#[derive(Clone, Copy)]
struct Segments<T: Num> {
    start: V2<T>,
    tangent: V2<T>,
    length: T,
    turn_tangent: T,
    turn_speed: T,
    turn_curvature: T,
}

impl<T: Num> Segments<T> {
    #[inline(always)]
    fn gather(segs: &[Segment<T::R>], idx: &T::Each<usize>) -> Self {
        let z = T::zero();
        let mut out = Self {
            start: V2::new(z, z),
            tangent: V2::new(z, z),
            length: z,
            turn_tangent: z,
            turn_speed: z,
            turn_curvature: z,
        };
        for i in 0..T::LANES {
            let s = &segs[T::get(idx, i)];
            out.start.x.set_lane(i, s.start.x);
            out.start.y.set_lane(i, s.start.y);
            out.tangent.x.set_lane(i, s.tangent.x);
            out.tangent.y.set_lane(i, s.tangent.y);
            out.length.set_lane(i, s.length);
            out.turn_tangent.set_lane(i, s.turn_tangent);
            out.turn_speed.set_lane(i, s.turn_speed);
            out.turn_curvature.set_lane(i, s.turn_curvature);
        }
        out
    }
}

/// The reference arc of the corner where segment `s` ends and the next
/// (starting at `next_start`) begins.
#[inline(always)]
fn arc_tracking<T: Num>(s: &Segments<T>, next_start: V2<T>, pos: V2<T>) -> (T, V2<T>) {
    let k = s.turn_curvature;
    let sign = k.map(num_traits::Float::signum);
    let radius = T::one() / k.abs();
    let centre =
        next_start - s.tangent.scale(s.turn_tangent) + s.tangent.perp().scale(T::one() / k);
    let r = pos - centre;
    let d = r.norm().max(T::c(1e-6));
    (sign * (radius - d), r.scale(sign / d).perp())
}

/// The share of a planned arc's curvature fed forward at `x` metres into
/// the arc from its end (negative before it): rising linearly from 0 to 1
/// over 2 d centred on the end, with d = |k| u^2 / (2 a) for an arc of
/// curvature `k` passed at `speed` u, so that the yaw rate k u builds up at
/// the yaw acceleration a (`yaw_accel`) instead of in a step, which the
/// heading loop would meet with a burst of differential thrust. The shares
/// of two arcs whose ends meet add up to 1 there.
#[inline(always)]
fn arc_ramp<T: Num>(k: T, speed: T, x: T, yaw_accel: T::R) -> T {
    let d = (k.abs() * speed * speed / T::splat(yaw_accel + yaw_accel)).max(T::c(1e-3));
    (T::c(0.5) + x / (d + d)).max(T::zero()).min(T::one())
}

/// Moves the guidance segment index `seg` past the corners whose bisector
/// the aerostat at `pos` has crossed (the first stage of `path_track`).
#[inline]
pub fn path_advance<R: Real>(g: &PathGeom<R>, seg: &mut usize, pos: V2<R>) {
    let last = g.segments.len() - 1;
    while *seg < last {
        let s = &g.segments[*seg];
        let next = &g.segments[*seg + 1];
        let mut bisector = s.tangent + next.tangent;
        if bisector.dot(bisector) < R::c(1e-6) {
            // A reversal: the corner's normal is the incoming tangent.
            bisector = s.tangent;
        }
        if (pos - next.start).dot(bisector) <= R::zero() {
            break;
        }
        *seg += 1;
    }
}

/// Guidance: moves each trajectory's segment index in `seg` (where `m`
/// holds; the others keep theirs) past corners whose bisector the
/// aerostat at `pos` has crossed, then measures it against the reference
/// there (the segment's line, or the arc of a corner planned as a turn at a
/// radius) and gives the speed profile of the turn plan: the cruise speed,
/// limited by braking into the coming corner's passing speed and by
/// accelerating out of the last corner's. The profile's acceleration is
/// `turn_accel` in calm air and grows as 1 + (W / v)^2 with the wind speed W
/// (`wind_speed`, m/s) over the cruise speed v: a gentle ramp saves the
/// induced loss of its thrust, but in wind every second spent slow is spent
/// holding against a drag that grows with W^2, so the best ramp shortens.
#[inline(always)]
pub fn path_track<T: Num>(
    g: &PathGeom<T::R>,
    seg: &mut T::Each<usize>,
    pos: V2<T>,
    wind_speed: T,
    m: T::Mask,
) -> Tracking<T> {
    let zero = T::zero();
    let last = g.segments.len() - 1;
    let mut idx = *seg;
    for i in 0..T::LANES {
        let at = T::get_mut(&mut idx, i);
        path_advance(g, at, V2::new(pos.x.lane(i), pos.y.lane(i)));
        if m.lane(i) {
            *T::get_mut(seg, i) = *at;
        }
    }
    let s = Segments::<T>::gather(&g.segments, &idx);
    let mut prev_idx = idx;
    let mut next_start = V2::new(T::zero(), T::zero());
    for i in 0..T::LANES {
        let at = T::get(&idx, i);
        *T::get_mut(&mut prev_idx, i) = at.max(1) - 1;
        let start = g.segments[(at + 1).min(last)].start;
        next_start.x.set_lane(i, start.x);
        next_start.y.set_lane(i, start.y);
    }
    let prev = Segments::<T>::gather(&g.segments, &prev_idx);
    let has_prev = T::mask_from_fn(|i| T::get(&idx, i) > 0);
    let has_next = T::mask_from_fn(|i| T::get(&idx, i) < last);
    let along = (pos - s.start).dot(s.tangent);
    let cruise2 = T::splat(g.cruise_speed * g.cruise_speed);
    let a = T::splat(g.turn_accel) * (T::one() + wind_speed * wind_speed / cruise2);
    let two_a = T::c(2.0) * a;
    let go = (two_a * T::c(STOP_MARGIN_M)).sqrt();
    let mut cross_track = s.tangent.cross(pos - s.start);
    let mut tangent = s.tangent;
    let mut curvature = zero;
    // Out of the last corner (from rest at the start of the path) ...
    let arc_in = has_prev & prev.turn_curvature.ne(zero) & along.lt(prev.turn_tangent);
    if arc_in.any() {
        let (ct, tg) = arc_tracking(&prev, s.start, pos);
        cross_track = T::select(arc_in, ct, cross_track);
        tangent = V2::select(arc_in, tg, tangent);
    }
    let ramp_in = has_prev & prev.turn_curvature.ne(zero);
    if ramp_in.any() {
        let share = arc_ramp(
            prev.turn_curvature,
            prev.turn_speed,
            prev.turn_tangent - along,
            g.yaw_accel,
        );
        curvature = T::select(ramp_in, prev.turn_curvature * share, curvature);
    }
    let v_in = T::select(has_prev, prev.turn_speed.max(go), go);
    let arc_start = T::select(has_prev, prev.turn_tangent, zero);
    let up2 = v_in * v_in + two_a * (along - arc_start).max(zero);
    // ... and into the next one (none after the last segment).
    let arc_out = has_next & s.turn_curvature.ne(zero) & along.gt(s.length - s.turn_tangent);
    if arc_out.any() {
        let (ct, tg) = arc_tracking(&s, next_start, pos);
        cross_track = T::select(arc_out, ct, cross_track);
        tangent = V2::select(arc_out, tg, tangent);
    }
    let ramp_out = has_next & s.turn_curvature.ne(zero);
    if ramp_out.any() {
        let share = arc_ramp(
            s.turn_curvature,
            s.turn_speed,
            along - (s.length - s.turn_tangent),
            g.yaw_accel,
        );
        curvature = T::select(ramp_out, curvature + s.turn_curvature * share, curvature);
    }
    let v_out = s.turn_speed.max(go);
    let down2 = T::select(
        has_next,
        v_out * v_out + two_a * (s.length - s.turn_tangent - along).max(zero),
        T::max_value(),
    );
    let v2 = cruise2.min(up2).min(down2);
    let speed = v2.sqrt();
    let beyond = T::select(has_next, zero, (along - s.length).max(zero));
    Tracking {
        cross_track,
        tangent,
        curvature,
        speed,
        stopping: (T::c(2.0) - T::c(0.5) * speed / go).max(zero).min(T::one()),
        beyond,
        recover: (two_a * (cross_track.abs() + beyond))
            .sqrt()
            .min(T::splat(g.cruise_speed)),
    }
}

/// The nearest point of the path to the aerostat, within the window.
#[derive(Clone, Copy, Debug, Default)]
pub struct Nearest<T: Num> {
    /// Signed distance to the path, m, positive left of the direction of travel.
    pub error: T,
    /// Arc length of the nearest point, m.
    pub arc: T,
}

/// `nearest_point` of each trajectory where `m` holds (its searches differ
/// in length from one trajectory to the next); the others give zero and
/// keep their `mseg`.
#[inline(always)]
pub fn path_nearest<T: Num>(
    g: &PathGeom<T::R>,
    mseg: &mut T::Each<usize>,
    progress: T,
    pos: V2<T>,
    m: T::Mask,
) -> Nearest<T> {
    let mut out = Nearest::<T>::default();
    for i in 0..T::LANES {
        if m.lane(i) {
            let p = V2::new(pos.x.lane(i), pos.y.lane(i));
            let n = nearest_point(g, T::get_mut(mseg, i), progress.lane(i), p);
            out.error.set_lane(i, n.error);
            out.arc.set_lane(i, n.arc);
        }
    }
    out
}

/// Tracking error: the nearest point to `pos` of the part of the path with
/// arc length in [progress - window, progress + window]. `mseg` is the first
/// segment reaching into the window; it only moves forward because the
/// progress does.
///
/// When that point is outside the corridor, the rest of the path beyond the
/// window is searched too, and a point there within the corridor and nearer
/// wins: an aerostat blown off the path and back onto a later part of it is
/// measured against that part (re-acquisition), instead of against where it
/// left. This needs the parts of the path to be more than a corridor width
/// apart, as the lines of a survey are.
#[inline]
pub fn nearest_point<R: Real>(
    g: &PathGeom<R>,
    mseg: &mut usize,
    progress: R,
    pos: V2<R>,
) -> Nearest<R> {
    let lo = progress - g.window;
    let hi = progress + g.window;
    let last = g.segments.len() - 1;
    while *mseg < last && g.segments[*mseg].s0 + g.segments[*mseg].length < lo {
        *mseg += 1;
    }
    let mut best = R::max_value();
    let mut side = R::one();
    let mut arc = progress;
    let mut i = *mseg;
    loop {
        let s = &g.segments[i];
        let rel = pos - s.start;
        let t_lo = (lo - s.s0).max(R::zero());
        let t_hi = (hi - s.s0).min(s.length);
        let t = rel.dot(s.tangent).max(t_lo).min(t_hi);
        let d = rel - s.tangent.scale(t);
        let d2 = d.dot(d);
        if d2 < best {
            best = d2;
            side = if s.tangent.cross(rel) < R::zero() {
                -R::one()
            } else {
                R::one()
            };
            arc = s.s0 + t;
        }
        if i == last || g.segments[i + 1].s0 > hi {
            break;
        }
        i += 1;
    }
    let corridor2 = g.corridor * g.corridor;
    if best > corridor2 {
        let mut j = i;
        loop {
            let s = &g.segments[j];
            let rel = pos - s.start;
            let t = rel
                .dot(s.tangent)
                .max((hi - s.s0).max(R::zero()))
                .min(s.length);
            let d = rel - s.tangent.scale(t);
            let d2 = d.dot(d);
            if d2 <= corridor2 && d2 < best {
                best = d2;
                side = if s.tangent.cross(rel) < R::zero() {
                    -R::one()
                } else {
                    R::one()
                };
                arc = s.s0 + t;
            }
            if j == last {
                break;
            }
            j += 1;
        }
    }
    Nearest {
        error: side * best.sqrt(),
        arc,
    }
}

/// Whether a trajectory whose nearest point is `n` has completed the path:
/// inside the corridor, with its nearest point on the last corridor
/// half-width of the path (so neither an earlier pass near the end point nor
/// an overshoot beyond it counts).
#[inline(always)]
pub fn path_completed<T: Num>(g: &PathGeom<T::R>, n: &Nearest<T>) -> T::Mask {
    n.arc.ge(T::splat(g.total_length - g.corridor)) & n.error.abs().le(T::splat(g.corridor))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn survey_lines_alternate() {
        let s = Survey {
            origin_m: [0.0, 0.0],
            length_m: 100.0,
            width_m: 40.0,
            line_spacing_m: 20.0,
            orientation_rad: 0.0,
        };
        let w = s.waypoints();
        assert_eq!(w.len(), 6);
        assert_eq!(w[1], [100.0, 0.0]);
        assert_eq!(w[2], [100.0, 20.0]);
        assert_eq!(w[3], [0.0, 20.0]);
        let p = Path {
            waypoints: w,
            corridor_half_width_m: 5.0,
        };
        assert!((p.length_m() - 340.0).abs() < 1e-9);
    }

    fn corner() -> Path {
        Path {
            waypoints: vec![[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]],
            corridor_half_width_m: 5.0,
        }
    }

    #[test]
    fn tracking_signs_and_switching_at_the_bisector() {
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1);
        let mut seg = 0;
        let t = path_track(&g, &mut seg, V2::new(30.0, 2.0), 0.0, true);
        assert_eq!(seg, 0);
        assert!((t.cross_track - 2.0).abs() < 1e-12);
        // Short of the corner's bisector: still the first leg.
        let t = path_track(&g, &mut seg, V2::new(95.0, -1.0), 0.0, true);
        assert_eq!(seg, 0);
        assert!((t.cross_track + 1.0).abs() < 1e-12);
        // Past it (inside the corner, 1 m before it): the second leg, on
        // whose left (west) the aerostat is.
        let t = path_track(&g, &mut seg, V2::new(99.0, 2.0), 0.0, true);
        assert_eq!(seg, 1);
        assert!((t.cross_track - 1.0).abs() < 1e-12, "{t:?}");
        // Never goes back.
        path_track(&g, &mut seg, V2::new(0.0, 0.0), 0.0, true);
        assert_eq!(seg, 1);
    }

    #[test]
    fn speed_profile_brakes_into_a_pivot_and_grows_with_wind() {
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1);
        let speed = |x: f64, wind: f64| path_track(&g, &mut 0, V2::new(x, 0.0), wind, true).speed;
        // From rest at the start, at the speed of the stop margin's ramp.
        let go = (2.0 * 0.1 * STOP_MARGIN_M).sqrt();
        assert!((speed(0.0, 0.0) - go).abs() < 1e-12);
        assert!((speed(10.0, 0.0) - (go * go + 2.0 * 0.1 * 10.0).sqrt()).abs() < 1e-12);
        assert_eq!(speed(50.0, 0.0), 2.5);
        // 10 m before a pivot: braking to the margin beyond the corner.
        assert!((speed(90.0, 0.0) - (2.0 * 0.1 * (10.0 + STOP_MARGIN_M)).sqrt()).abs() < 1e-12);
        // In a wind equal to the cruise speed the ramps are twice as steep.
        assert!((speed(90.0, 2.5) - (2.0 * 0.2 * (10.0 + STOP_MARGIN_M)).sqrt()).abs() < 1e-12);
        // The last segment does not brake at the end of the path.
        let t = path_track(&g, &mut 1, V2::new(100.0, 49.0), 0.0, true);
        assert_eq!(t.speed, 2.5);
    }

    #[test]
    fn the_speed_back_brakes_across_the_distance_to_the_path() {
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1);
        // 8 m off the first leg: sqrt(2 a 8), nothing past the end.
        let t = path_track(&g, &mut 0, V2::new(30.0, 8.0), 0.0, true);
        assert_eq!(t.beyond, 0.0);
        assert!((t.recover - (2.0 * 0.1 * 8.0f64).sqrt()).abs() < 1e-12);
        // 6 m past the path's end and 3 m beside the last leg: the distance
        // back counts both; far off, the cruise speed at most.
        let t = path_track(&g, &mut 1, V2::new(103.0, 56.0), 0.0, true);
        assert!((t.beyond - 6.0).abs() < 1e-12);
        assert!((t.recover - (2.0 * 0.1 * 9.0f64).sqrt()).abs() < 1e-12);
        let t = path_track(&g, &mut 1, V2::new(100.0, 150.0), 0.0, true);
        assert_eq!(t.recover, 2.5);
        // Past the end of the first leg the next one takes over: only the
        // path's end has a beyond.
        let t = path_track(&g, &mut 0, V2::new(104.0, 1.0), 0.0, true);
        assert_eq!(t.beyond, 0.0);
    }

    #[test]
    fn an_arc_is_tracked_through_the_corner() {
        // A left turn of 90 degrees on an arc of radius 10 m, tangent 10 m
        // either side of the corner, passed at 1 m/s.
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1).with_turns(
            &[Turn {
                tangent: 10.0,
                speed: 1.0,
                curvature: 0.1,
            }],
            f64::INFINITY,
        );
        let centre = V2::new(90.0, 10.0);
        let h = std::f64::consts::FRAC_1_SQRT_2;
        for (seg_in, r, seg_out) in [(0, 10.0, 0), (0, 11.0, 0), (0, 9.0, 0)] {
            // On the bisector the first leg still guides, and the arc is the reference.
            let mut seg = seg_in;
            let p = centre + V2::new(h, -h).scale(r);
            let t = path_track(&g, &mut seg, p - V2::new(1e-9, 0.0), 0.0, true);
            assert_eq!(seg, seg_out);
            assert!((t.cross_track - (10.0 - r)).abs() < 1e-6, "r {r}: {t:?}");
            assert!((t.tangent.x - h).abs() < 1e-6 && (t.tangent.y - h).abs() < 1e-6);
            assert_eq!(t.curvature, 0.1);
            assert!((t.speed - 1.0).abs() < 1e-12);
        }
        // Beyond the bisector, the second leg guides round the same arc.
        let mut seg = 0;
        let p = centre + V2::from_angle(-0.3).scale(10.0);
        let t = path_track(&g, &mut seg, p, 0.0, true);
        assert_eq!(seg, 1);
        assert!(t.cross_track.abs() < 1e-9 && t.curvature == 0.1);
        // Past the arc, the leg's line again, accelerating from the passing speed.
        let t = path_track(&g, &mut seg, V2::new(100.0, 30.0), 0.0, true);
        assert_eq!(t.curvature, 0.0);
        assert!((t.speed - (1.0 + 2.0 * 0.1 * 20.0f64).sqrt()).abs() < 1e-12);
    }

    #[test]
    fn nearest_point_measures_the_corner_to_the_corner() {
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1);
        assert_eq!(g.window, 25.0);
        let mut mseg = 0;
        // Where guidance has already switched to the second leg (and says 5 m),
        // the path is 1 m to the left.
        let n = path_nearest(&g, &mut mseg, 90.0, V2::new(95.0, -1.0), true);
        assert!((n.error + 1.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 95.0).abs() < 1e-12);
        // Outside the corner: the distance to the corner point, on the right.
        let n = path_nearest(&g, &mut mseg, 99.0, V2::new(103.0, -4.0), true);
        assert!((n.error + 5.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 100.0).abs() < 1e-12);
        // Inside the corner, nearer the second leg: 1 m to its left.
        let n = path_nearest(&g, &mut mseg, 100.0, V2::new(99.0, 3.0), true);
        assert!((n.error - 1.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 103.0).abs() < 1e-12);
        assert!(!path_completed(&g, &n));
        let n = path_nearest(&g, &mut mseg, 140.0, V2::new(101.0, 47.0), true);
        assert!(path_completed(&g, &n));
        // Overshooting the end is measured to the end point.
        let n = path_nearest(&g, &mut mseg, 150.0, V2::new(100.0, 58.0), true);
        assert!((n.error.abs() - 8.0).abs() < 1e-12 && !path_completed(&g, &n));
    }

    #[test]
    fn lost_path_is_reacquired_further_on() {
        let g = PathGeom::<f64>::new(&corner(), 2.5, 0.1);
        let mut mseg = 0;
        // Progress stuck at 20 m while the aerostat is back on the second leg.
        let n = path_nearest(&g, &mut mseg, 20.0, V2::new(102.0, 30.0), true);
        assert!(
            (n.error + 2.0).abs() < 1e-12 && (n.arc - 130.0).abs() < 1e-12,
            "{n:?}"
        );
        // Far from every part of the path: measured to the window.
        let n = path_nearest(&g, &mut mseg, 20.0, V2::new(150.0, 30.0), true);
        assert!((n.arc - 45.0).abs() < 1e-12, "{n:?}");
    }

    #[test]
    fn window_keeps_survey_lines_apart() {
        // Two 100 m lines 10 m apart, corridor 3 m: a point 6 m off the first
        // line, 4 m from the second, is still measured to the first.
        let p = survey_path(100.0, 10.0, 10.0, 0.0, 3.0);
        let g = PathGeom::<f64>::new(&p, 2.5, 0.1);
        let mut mseg = 0;
        let n = path_nearest(&g, &mut mseg, 50.0, V2::new(50.0, 6.0), true);
        assert!((n.error - 6.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 50.0).abs() < 1e-12);
    }

    /// A lawnmower path from the origin: line length, width, spacing (m),
    /// orientation (rad) and corridor half-width (m).
    fn survey_path(length: f64, width: f64, spacing: f64, orientation: f64, corridor: f64) -> Path {
        let s = Survey {
            origin_m: [0.0, 0.0],
            length_m: length,
            width_m: width,
            line_spacing_m: spacing,
            orientation_rad: orientation,
        };
        Path {
            waypoints: s.waypoints(),
            corridor_half_width_m: corridor,
        }
    }

    /// Measures a recorded track against `g` the way the step loop does:
    /// (max |error|, final progress).
    fn measure(g: &PathGeom<f64>, track: &[(f64, f64)]) -> (f64, f64) {
        let (mut mseg, mut progress, mut max_e) = (0usize, 0.0f64, 0.0f64);
        for &(x, y) in track {
            let n = path_nearest(g, &mut mseg, progress, V2::new(x, y), true);
            max_e = max_e.max(n.error.abs());
            progress = progress.max(n.arc);
        }
        (max_e, progress)
    }

    #[test]
    fn a_track_along_the_path_has_zero_error_whatever_the_lookahead() {
        let p = survey_path(300.0, 120.0, 40.0, 0.3, 10.0);
        // Exactly along the polyline, corners included, every 0.25 m.
        let mut track = Vec::new();
        for w in p.waypoints.windows(2) {
            let len = ((w[1][0] - w[0][0]).powi(2) + (w[1][1] - w[0][1]).powi(2)).sqrt();
            let n = (len / 0.25) as usize;
            for i in 0..n {
                let f = i as f64 / n as f64;
                track.push((
                    w[0][0] + f * (w[1][0] - w[0][0]),
                    w[0][1] + f * (w[1][1] - w[0][1]),
                ));
            }
        }
        let end = p.waypoints.last().unwrap();
        track.push((end[0], end[1]));
        for lookahead in [5.0, 20.0, 40.0, 100.0] {
            let g = PathGeom::<f64>::new(&p, 0.5 * lookahead, 0.1);
            let (max_e, progress) = measure(&g, &track);
            assert!(max_e < 1e-9, "lookahead {lookahead}: max error {max_e}");
            assert!((progress - p.length_m()).abs() < 1e-9);
        }
        // A wavy track 3 m either side: every metric the same for every lookahead.
        let wavy: Vec<(f64, f64)> = track
            .iter()
            .enumerate()
            .map(|(i, &(x, y))| {
                (
                    x + 3.0 * (i as f64 * 0.01).sin(),
                    y + 3.0 * (i as f64 * 0.013).cos(),
                )
            })
            .collect();
        let reference = measure(&PathGeom::<f64>::new(&p, 2.5, 0.1), &wavy);
        for lookahead in [20.0, 40.0, 100.0] {
            assert_eq!(
                measure(&PathGeom::<f64>::new(&p, 0.5 * lookahead, 0.1), &wavy),
                reference
            );
        }
        assert!(reference.0 > 2.0 && reference.0 <= 3.0 * 2f64.sqrt() + 1e-9);
    }
}
