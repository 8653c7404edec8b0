// Guidance tracking and the path-based tracking error, twins of
// src/model/path.rs.

struct Tracking {
    seg: u32,
    cross_track: f32,
    tangent: vec2<f32>,
}

fn path_track(seg_in: u32, pos: vec2<f32>) -> Tracking {
    let last = P.n_segments - 1u;
    var seg = seg_in;
    var s = segments[seg];
    var t = dot2(pos - vec2<f32>(s.sx, s.sy), vec2<f32>(s.tx, s.ty));
    loop {
        let switch_at = min(P.switch_distance, 0.5 * s.length);
        if (!(seg < last && t > s.length - switch_at)) {
            break;
        }
        seg = seg + 1u;
        s = segments[seg];
        t = dot2(pos - vec2<f32>(s.sx, s.sy), vec2<f32>(s.tx, s.ty));
    }
    let tangent = vec2<f32>(s.tx, s.ty);
    return Tracking(seg, cross2(tangent, pos - vec2<f32>(s.sx, s.sy)), tangent);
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
