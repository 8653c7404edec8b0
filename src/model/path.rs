//! Mission paths: waypoint polylines, the lawnmower survey generator, and
//! along-track / cross-track bookkeeping.
//!
//! A trajectory tracks one segment at a time and only moves forward
//! (`path_track`), so the parallel lines of a survey are never confused. The
//! cross-track error is the signed distance to the current segment's line,
//! positive to the left of the direction of travel: the paper's s - s_bar.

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
}

/// The path prepared for the step loop.
#[derive(Clone, Debug)]
pub struct PathGeom<R> {
    pub segments: Vec<Segment<R>>,
    pub total_length: R,
    pub corridor: R,
    /// Distance before a segment's end at which tracking moves to the next, m.
    pub switch_distance: R,
}

impl<R: Real> PathGeom<R> {
    pub fn new(path: &Path, switch_distance_m: f64) -> Self {
        let mut segments = Vec::new();
        let mut s0 = 0.0;
        for w in path.waypoints.windows(2) {
            let d = [w[1][0] - w[0][0], w[1][1] - w[0][1]];
            let len = (d[0] * d[0] + d[1] * d[1]).sqrt();
            segments.push(Segment {
                start: V2::new(R::c(w[0][0]), R::c(w[0][1])),
                tangent: V2::new(R::c(d[0] / len), R::c(d[1] / len)),
                length: R::c(len),
                s0: R::c(s0),
            });
            s0 += len;
        }
        Self {
            segments,
            total_length: R::c(s0),
            corridor: R::c(path.corridor_half_width_m),
            switch_distance: R::c(switch_distance_m),
        }
    }
}

/// Where the aerostat stands relative to its current segment.
#[derive(Clone, Copy, Debug)]
pub struct Tracking<R> {
    /// Signed cross-track error, m, positive left of the path.
    pub cross_track: R,
    /// Along-track progress (arc length of the projection), m.
    pub progress: R,
    /// Unit tangent of the current segment.
    pub tangent: V2<R>,
    /// Whether the aerostat has reached the end of the path.
    pub at_end: bool,
}

/// Advances the segment index `seg` past segments whose end is within the
/// switch distance, then measures the aerostat at `pos` against the current segment.
#[inline]
pub fn path_track<R: Real>(g: &PathGeom<R>, seg: &mut usize, pos: V2<R>) -> Tracking<R> {
    let last = g.segments.len() - 1;
    loop {
        let s = &g.segments[*seg];
        let t = (pos - s.start).dot(s.tangent);
        let switch = g.switch_distance.min(R::c(0.5) * s.length);
        if *seg < last && t > s.length - switch {
            *seg += 1;
            continue;
        }
        let e = s.tangent.cross(pos - s.start);
        let along = t.max(R::zero()).min(s.length);
        let at_end = *seg == last && t >= s.length - g.corridor && e.abs() <= g.corridor;
        return Tracking {
            cross_track: e,
            progress: s.s0 + along,
            tangent: s.tangent,
            at_end,
        };
    }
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

    #[test]
    fn tracking_signs_and_switching() {
        let p = Path {
            waypoints: vec![[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]],
            corridor_half_width_m: 5.0,
        };
        let g = PathGeom::<f64>::new(&p, 10.0);
        let mut seg = 0;
        let t = path_track(&g, &mut seg, V2::new(30.0, 2.0));
        assert_eq!(seg, 0);
        assert!((t.cross_track - 2.0).abs() < 1e-12);
        assert!((t.progress - 30.0).abs() < 1e-12);
        let t = path_track(&g, &mut seg, V2::new(95.0, -1.0));
        assert_eq!(seg, 1);
        assert!(
            (t.cross_track - 5.0).abs() < 1e-12,
            "left of the northbound leg is west"
        );
        assert!(!t.at_end);
        let t = path_track(&g, &mut seg, V2::new(101.0, 48.0));
        assert!(t.at_end);
        // Never goes back.
        path_track(&g, &mut seg, V2::new(0.0, 0.0));
        assert_eq!(seg, 1);
    }
}
