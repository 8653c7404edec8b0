// Guidance tracking and the path-based tracking error, twins of
// src/model/path.rs.

const STOP_MARGIN_M: f32 = 0.2;

struct Tracking {
    seg: u32,
    cross_track: f32,
    tangent: vec2<f32>,
    curvature: f32,
    speed: f32,
    stopping: f32,
    beyond: f32,
    recover: f32,
}

struct ArcTrack {
    cross_track: f32,
    tangent: vec2<f32>,
}

fn arc_tracking(s: Segment, next: Segment, pos: vec2<f32>) -> ArcTrack {
    let k = s.turn_curvature;
    let sgn = signum(k);
    let radius = 1.0 / abs(k);
    let t = vec2<f32>(s.tx, s.ty);
    let centre = vec2<f32>(next.sx, next.sy) - t * s.turn_tangent + perp(t) * (1.0 / k);
    let r = pos - centre;
    let d = max(norm2(r), 1e-6);
    return ArcTrack(sgn * (radius - d), perp(r * (sgn / d)));
}

// Twin of path::arc_ramp (the yaw acceleration is the heading loop's).
fn arc_ramp(k: f32, speed: f32, x: f32) -> f32 {
    let d = max(abs(k) * kept(speed) * speed / (P.max_yaw_accel + P.max_yaw_accel), 1e-3);
    return min(max(0.5 + x / (d + d), 0.0), 1.0);
}

fn path_track(seg_in: u32, pos: vec2<f32>, wind_speed: f32) -> Tracking {
    let last = P.n_segments - 1u;
    var seg = seg_in;
    loop {
        if (seg >= last) {
            break;
        }
        let s = segments[seg];
        let next = segments[seg + 1u];
        var bisector = vec2<f32>(s.tx + next.tx, s.ty + next.ty);
        if (dot2(bisector, bisector) < 1e-6) {
            bisector = vec2<f32>(s.tx, s.ty);
        }
        if (dot2(pos - vec2<f32>(next.sx, next.sy), bisector) <= 0.0) {
            break;
        }
        seg = seg + 1u;
    }
    let s = segments[seg];
    let t = vec2<f32>(s.tx, s.ty);
    let along = dot2(pos - vec2<f32>(s.sx, s.sy), t);
    let cruise2 = P.speed * P.speed;
    let a = P.turn_accel * (1.0 + kept(wind_speed) * wind_speed / cruise2);
    let two_a = 2.0 * a;
    let go = sqrt(two_a * STOP_MARGIN_M);
    var track = Tracking(seg, cross2(t, pos - vec2<f32>(s.sx, s.sy)), t, 0.0, 0.0, 0.0, 0.0, 0.0);
    var v_in = go;
    var arc_in = 0.0;
    if (seg > 0u) {
        let prev = segments[seg - 1u];
        if (prev.turn_curvature != 0.0 && along < prev.turn_tangent) {
            let arc = arc_tracking(prev, s, pos);
            track.cross_track = arc.cross_track;
            track.tangent = arc.tangent;
        }
        if (prev.turn_curvature != 0.0) {
            track.curvature = prev.turn_curvature * arc_ramp(prev.turn_curvature, prev.turn_speed, prev.turn_tangent - along);
        }
        v_in = max(prev.turn_speed, go);
        arc_in = prev.turn_tangent;
    }
    let up2 = kept(v_in) * v_in + two_a * max(along - arc_in, 0.0);
    var down2 = 3.4028235e38;
    if (seg < last) {
        if (s.turn_curvature != 0.0 && along > s.length - s.turn_tangent) {
            let arc = arc_tracking(s, segments[seg + 1u], pos);
            track.cross_track = arc.cross_track;
            track.tangent = arc.tangent;
        }
        if (s.turn_curvature != 0.0) {
            track.curvature = track.curvature + s.turn_curvature * arc_ramp(s.turn_curvature, s.turn_speed, along - (s.length - s.turn_tangent));
        }
        let v_out = max(s.turn_speed, go);
        down2 = kept(v_out) * v_out + two_a * max(s.length - s.turn_tangent - along, 0.0);
    }
    let v2 = min(min(cruise2, up2), down2);
    track.speed = sqrt(v2);
    track.stopping = min(max(2.0 - 0.5 * track.speed / go, 0.0), 1.0);
    if (seg >= last) {
        track.beyond = max(along - s.length, 0.0);
    }
    track.recover = min(sqrt(two_a * (abs(track.cross_track) + track.beyond)), P.speed);
    return track;
}

struct Nearest {
    mseg: u32,
    error: f32,
    arc: f32,
}

fn path_nearest(mseg_in: u32, progress: f32, pos: vec2<f32>) -> Nearest {
    let lo = progress - P.window;
    let hi = progress + P.window;
    let last = P.n_segments - 1u;
    var mseg = mseg_in;
    loop {
        let s = segments[mseg];
        if (!(mseg < last && s.s0 + s.length < lo)) {
            break;
        }
        mseg = mseg + 1u;
    }
    var best = 3.4028235e38;
    var side = 1.0;
    var arc = progress;
    var i = mseg;
    loop {
        let s = segments[i];
        let tangent = vec2<f32>(s.tx, s.ty);
        let rel = pos - vec2<f32>(s.sx, s.sy);
        let t_lo = max(lo - s.s0, 0.0);
        let t_hi = min(hi - s.s0, s.length);
        let t = min(max(dot2(rel, tangent), t_lo), t_hi);
        let d = rel - tangent * t;
        let d2 = dot2(d, d);
        if (d2 < best) {
            best = d2;
            side = select(1.0, -1.0, cross2(tangent, rel) < 0.0);
            arc = s.s0 + t;
        }
        if (i == last || segments[i + 1u].s0 > hi) {
            break;
        }
        i = i + 1u;
    }
    let corridor2 = P.corridor * P.corridor;
    if (best > corridor2) {
        var j = i;
        loop {
            let s = segments[j];
            let tangent = vec2<f32>(s.tx, s.ty);
            let rel = pos - vec2<f32>(s.sx, s.sy);
            let t = min(max(dot2(rel, tangent), max(hi - s.s0, 0.0)), s.length);
            let d = rel - tangent * t;
            let d2 = dot2(d, d);
            if (d2 <= corridor2 && d2 < best) {
                best = d2;
                side = select(1.0, -1.0, cross2(tangent, rel) < 0.0);
                arc = s.s0 + t;
            }
            if (j == last) {
                break;
            }
            j = j + 1u;
        }
    }
    return Nearest(mseg, side * sqrt(best), arc);
}

fn path_completed(n: Nearest) -> bool {
    return n.arc >= P.total_length - P.corridor && abs(n.error) <= P.corridor;
}
