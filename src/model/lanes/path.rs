//! Lane versions of guidance and the tracking error: twins of
//! `path::{path_track, path_nearest, path_completed}`, operation for
//! operation. Each lane is on its own segment: the segment search
//! (`path::path_advance`, and the window search of `path_nearest`) runs
//! lane by lane, the geometry at the segment in lanes.

// Lane code walks several per-lane arrays with one index.
#![allow(clippy::needless_range_loop)]

use super::{L, M, V2};
use crate::model::path::{self as scalar, PathGeom, Segment, STOP_MARGIN_M};
use crate::model::real::Real;

/// Twin of `path::Tracking`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Tracking<R, const N: usize> {
    pub cross_track: L<R, N>,
    pub tangent: V2<R, N>,
    pub curvature: L<R, N>,
    pub speed: L<R, N>,
    pub stopping: L<R, N>,
}

/// The segments `idx` of N lanes, field by field.
#[derive(Clone, Copy)]
struct Segments<R, const N: usize> {
    start: V2<R, N>,
    tangent: V2<R, N>,
    length: L<R, N>,
    turn_tangent: L<R, N>,
    turn_speed: L<R, N>,
    turn_curvature: L<R, N>,
}

impl<R: Real, const N: usize> Segments<R, N> {
    #[inline(always)]
    fn gather(segs: &[Segment<R>], idx: [usize; N]) -> Self {
        let s: [&Segment<R>; N] = std::array::from_fn(|i| &segs[idx[i]]);
        Self {
            start: V2::new(L::from_fn(|i| s[i].start.x), L::from_fn(|i| s[i].start.y)),
            tangent: V2::new(
                L::from_fn(|i| s[i].tangent.x),
                L::from_fn(|i| s[i].tangent.y),
            ),
            length: L::from_fn(|i| s[i].length),
            turn_tangent: L::from_fn(|i| s[i].turn_tangent),
            turn_speed: L::from_fn(|i| s[i].turn_speed),
            turn_curvature: L::from_fn(|i| s[i].turn_curvature),
        }
    }
}

/// Twin of `path::arc_tracking`: the arc of the corner where `s` ends and
/// `next` (its start `next_start`) begins.
#[inline(always)]
fn arc_tracking<R: Real, const N: usize>(
    s: &Segments<R, N>,
    next_start: V2<R, N>,
    pos: V2<R, N>,
) -> (L<R, N>, V2<R, N>) {
    let k = s.turn_curvature;
    let sign = k.map(R::signum);
    let radius = L::one() / k.abs();
    let centre =
        next_start - s.tangent.scale(s.turn_tangent) + s.tangent.perp().scale(L::one() / k);
    let r = pos - centre;
    let d = r.norm().max(L::c(1e-6));
    (sign * (radius - d), r.scale(sign / d).perp())
}

/// Twin of `path::path_track`: each lane's segment index in `seg` moves on
/// where `m` holds (the other lanes' indices are left as they are).
#[inline(always)]
pub fn path_track<R: Real, const N: usize>(
    g: &PathGeom<R>,
    seg: &mut [usize; N],
    pos: V2<R, N>,
    wind_speed: L<R, N>,
    m: M<N>,
) -> Tracking<R, N> {
    let zero = L::zero();
    let last = g.segments.len() - 1;
    let mut idx = *seg;
    for i in 0..N {
        scalar::path_advance(g, &mut idx[i], pos.lane(i));
        if m.0[i] {
            seg[i] = idx[i];
        }
    }
    let s = Segments::gather(&g.segments, idx);
    let prev = Segments::gather(&g.segments, idx.map(|i| i.max(1) - 1));
    let next_start = V2::from_fn(|i| g.segments[(idx[i] + 1).min(last)].start);
    let has_prev = M(idx.map(|i| i > 0));
    let has_next = M(idx.map(|i| i < last));
    let along = (pos - s.start).dot(s.tangent);
    let cruise2 = L::splat(g.cruise_speed * g.cruise_speed);
    let a = L::splat(g.turn_accel) * (L::one() + wind_speed * wind_speed / cruise2);
    let two_a = L::c(2.0) * a;
    let go = (two_a * L::c(STOP_MARGIN_M)).sqrt();
    let mut cross_track = s.tangent.cross(pos - s.start);
    let mut tangent = s.tangent;
    let mut curvature = zero;
    // Out of the last corner (from rest at the start of the path) ...
    let arc_in = has_prev & prev.turn_curvature.ne(zero) & along.lt(prev.turn_tangent);
    if arc_in.any() {
        let (ct, tg) = arc_tracking(&prev, s.start, pos);
        cross_track = L::select(arc_in, ct, cross_track);
        tangent = V2::select(arc_in, tg, tangent);
        curvature = L::select(arc_in, prev.turn_curvature, curvature);
    }
    let v_in = L::select(has_prev, prev.turn_speed.max(go), go);
    let arc_start = L::select(has_prev, prev.turn_tangent, zero);
    let up2 = v_in * v_in + two_a * (along - arc_start).max(zero);
    // ... and into the next one (none after the last segment).
    let arc_out = has_next & s.turn_curvature.ne(zero) & along.gt(s.length - s.turn_tangent);
    if arc_out.any() {
        let (ct, tg) = arc_tracking(&s, next_start, pos);
        cross_track = L::select(arc_out, ct, cross_track);
        tangent = V2::select(arc_out, tg, tangent);
        curvature = L::select(arc_out, s.turn_curvature, curvature);
    }
    let v_out = s.turn_speed.max(go);
    let down2 = L::select(
        has_next,
        v_out * v_out + two_a * (s.length - s.turn_tangent - along).max(zero),
        L::splat(R::max_value()),
    );
    let v2 = cruise2.min(up2).min(down2);
    let speed = v2.sqrt();
    Tracking {
        cross_track,
        tangent,
        curvature,
        speed,
        stopping: (L::c(2.0) - L::c(0.5) * speed / go).max(zero).min(L::one()),
    }
}

/// Twin of `path::Nearest`.
#[derive(Clone, Copy, Debug, Default)]
pub struct Nearest<R, const N: usize> {
    pub error: L<R, N>,
    pub arc: L<R, N>,
}

/// Twin of `path::path_nearest`, lane by lane where `m` holds (its window
/// and re-acquisition searches differ in length from lane to lane); the
/// other lanes give zero and keep their `mseg`.
#[inline(always)]
pub fn path_nearest<R: Real, const N: usize>(
    g: &PathGeom<R>,
    mseg: &mut [usize; N],
    progress: L<R, N>,
    pos: V2<R, N>,
    m: M<N>,
) -> Nearest<R, N> {
    let mut out = Nearest::default();
    for i in 0..N {
        if m.0[i] {
            let n = scalar::path_nearest(g, &mut mseg[i], progress.0[i], pos.lane(i));
            out.error.0[i] = n.error;
            out.arc.0[i] = n.arc;
        }
    }
    out
}

/// Twin of `path::path_completed`.
#[inline(always)]
pub fn path_completed<R: Real, const N: usize>(g: &PathGeom<R>, n: &Nearest<R, N>) -> M<N> {
    n.arc.ge(L::splat(g.total_length - g.corridor)) & n.error.abs().le(L::splat(g.corridor))
}
