//! Mission paths: waypoint polylines, the lawnmower survey generator, and
//! the two ways a trajectory is measured against its path.
//!
//! Guidance (`path_track`) steers along one segment at a time and moves to
//! the next half a lookahead before each corner, so that it turns in time.
//! The reported tracking error (`path_nearest`) is measured against the path
//! itself: the signed distance to the nearest point of the polyline within
//! an arc-length window around the progress made so far, positive to the
//! left of the direction of travel (the paper's s - s_bar). The window keeps
//! the parallel lines of a survey apart; the error does not depend on the
//! lookahead or on when guidance switches segments.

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
}

/// The path prepared for the step loop.
#[derive(Clone, Debug)]
pub struct PathGeom<R> {
    pub segments: Vec<Segment<R>>,
    pub total_length: R,
    pub corridor: R,
    /// Distance before a segment's end at which guidance moves to the next, m.
    pub switch_distance: R,
    /// Half-width of the arc-length window of `path_nearest`, m.
    pub window: R,
}

impl<R: Real> PathGeom<R> {
    pub fn new(path: &Path, switch_distance_m: f64) -> Self {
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
            });
            s0 += len;
        }
        Self {
            segments,
            total_length: R::c(s0),
            corridor: R::c(path.corridor_half_width_m),
            switch_distance: R::c(switch_distance_m),
            window: R::c(window),
        }
    }
}

/// Where the aerostat stands relative to the segment guidance steers along.
#[derive(Clone, Copy, Debug)]
pub struct Tracking<R> {
    /// Signed distance to the guidance segment's line, m, positive left.
    pub cross_track: R,
    /// Unit tangent of the guidance segment.
    pub tangent: V2<R>,
}

/// Guidance: advances the segment index `seg` past segments whose end is
/// within the switch distance, then measures the aerostat at `pos` against
/// the current segment.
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
        return Tracking {
            cross_track: s.tangent.cross(pos - s.start),
            tangent: s.tangent,
        };
    }
}

/// The nearest point of the path to the aerostat, within the window.
#[derive(Clone, Copy, Debug)]
pub struct Nearest<R> {
    /// Signed distance to the path, m, positive left of the direction of travel.
    pub error: R,
    /// Arc length of the nearest point, m.
    pub arc: R,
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
pub fn path_nearest<R: Real>(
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
pub fn path_completed<R: Real>(g: &PathGeom<R>, n: &Nearest<R>) -> bool {
    n.arc >= g.total_length - g.corridor && n.error.abs() <= g.corridor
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
        let t = path_track(&g, &mut seg, V2::new(95.0, -1.0));
        assert_eq!(seg, 1);
        assert!(
            (t.cross_track - 5.0).abs() < 1e-12,
            "left of the northbound leg is west"
        );
        // Never goes back.
        path_track(&g, &mut seg, V2::new(0.0, 0.0));
        assert_eq!(seg, 1);
    }

    #[test]
    fn nearest_point_measures_the_corner_to_the_corner() {
        let p = Path {
            waypoints: vec![[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]],
            corridor_half_width_m: 5.0,
        };
        let g = PathGeom::<f64>::new(&p, 10.0);
        assert_eq!(g.window, 25.0);
        let mut mseg = 0;
        // Where guidance has already switched to the second leg (and says 5 m),
        // the path is 1 m to the left.
        let n = path_nearest(&g, &mut mseg, 90.0, V2::new(95.0, -1.0));
        assert!((n.error + 1.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 95.0).abs() < 1e-12);
        // Outside the corner: the distance to the corner point, on the right.
        let n = path_nearest(&g, &mut mseg, 99.0, V2::new(103.0, -4.0));
        assert!((n.error + 5.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 100.0).abs() < 1e-12);
        // Inside the corner, nearer the second leg: 1 m to its left.
        let n = path_nearest(&g, &mut mseg, 100.0, V2::new(99.0, 3.0));
        assert!((n.error - 1.0).abs() < 1e-12, "{n:?}");
        assert!((n.arc - 103.0).abs() < 1e-12);
        assert!(!path_completed(&g, &n));
        let n = path_nearest(&g, &mut mseg, 140.0, V2::new(101.0, 47.0));
        assert!(path_completed(&g, &n));
        // Overshooting the end is measured to the end point.
        let n = path_nearest(&g, &mut mseg, 150.0, V2::new(100.0, 58.0));
        assert!((n.error.abs() - 8.0).abs() < 1e-12 && !path_completed(&g, &n));
    }

    #[test]
    fn lost_path_is_reacquired_further_on() {
        let p = Path {
            waypoints: vec![[0.0, 0.0], [100.0, 0.0], [100.0, 50.0]],
            corridor_half_width_m: 5.0,
        };
        let g = PathGeom::<f64>::new(&p, 10.0);
        let mut mseg = 0;
        // Progress stuck at 20 m while the aerostat is back on the second leg.
        let n = path_nearest(&g, &mut mseg, 20.0, V2::new(102.0, 30.0));
        assert!(
            (n.error + 2.0).abs() < 1e-12 && (n.arc - 130.0).abs() < 1e-12,
            "{n:?}"
        );
        // Far from every part of the path: measured to the window.
        let n = path_nearest(&g, &mut mseg, 20.0, V2::new(150.0, 30.0));
        assert!((n.arc - 45.0).abs() < 1e-12, "{n:?}");
    }

    #[test]
    fn window_keeps_survey_lines_apart() {
        // Two 100 m lines 10 m apart, corridor 3 m: a point 6 m off the first
        // line, 4 m from the second, is still measured to the first.
        let p = survey_path(100.0, 10.0, 10.0, 0.0, 3.0);
        let g = PathGeom::<f64>::new(&p, 10.0);
        let mut mseg = 0;
        let n = path_nearest(&g, &mut mseg, 50.0, V2::new(50.0, 6.0));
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
            let n = path_nearest(g, &mut mseg, progress, V2::new(x, y));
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
            let g = PathGeom::<f64>::new(&p, 0.5 * lookahead);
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
        let reference = measure(&PathGeom::<f64>::new(&p, 2.5), &wavy);
        for lookahead in [20.0, 40.0, 100.0] {
            assert_eq!(
                measure(&PathGeom::<f64>::new(&p, 0.5 * lookahead), &wavy),
                reference
            );
        }
        assert!(reference.0 > 2.0 && reference.0 <= 3.0 * 2f64.sqrt() + 1e-9);
    }
}
