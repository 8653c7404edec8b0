// Path tracking, twin of src/model/path.rs.

struct Tracking {
    seg: u32,
    cross_track: f32,
    progress: f32,
    tangent: vec2<f32>,
    at_end: bool,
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
    let start = vec2<f32>(s.sx, s.sy);
    let tangent = vec2<f32>(s.tx, s.ty);
    let e = cross2(tangent, pos - start);
    let along = min(max(t, 0.0), s.length);
    let at_end = seg == last && t >= s.length - P.corridor && abs(e) <= P.corridor;
    return Tracking(seg, e, s.s0 + along, tangent, at_end);
}
