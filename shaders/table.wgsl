// The aerodynamic table lookup, twin of src/model/aero/table.rs: the same
// trilinear formula on the eight cells around the point, each read by
// texel() (texel_texture.wgsl or texel_storage.wgsl, the read path).

struct CellCoord {
    i: u32,
    t: f32,
}

fn cell_coord(x: f32, x0: f32, inv_dx: f32, n: u32) -> CellCoord {
    let f = min(max((x - x0) * inv_dx, 0.0), f32(n - 1u));
    let i = min(u32(f), n - 2u);
    return CellCoord(i, f - f32(i));
}

fn lerp4(a: vec4<f32>, b: vec4<f32>, t: f32) -> vec4<f32> {
    return a + (b - a) * t;
}

fn table_lookup(beta: f32, gamma: f32, speed: f32) -> vec4<f32> {
    let cb = cell_coord(wrap_pi(beta), P.b0, P.inv_db, P.nb);
    let cg = cell_coord(gamma, P.g0, P.inv_dg, P.ng);
    let vc = min(max(speed, P.v_lo), P.v_hi);
    let cv = cell_coord(vc, P.v0, P.inv_dv, P.nv);
    let ratio = speed / vc;
    let scale = ratio * ratio;
    let c00 = lerp4(texel(cb.i, cg.i, cv.i), texel(cb.i + 1u, cg.i, cv.i), cb.t);
    let c10 = lerp4(texel(cb.i, cg.i + 1u, cv.i), texel(cb.i + 1u, cg.i + 1u, cv.i), cb.t);
    let c01 = lerp4(texel(cb.i, cg.i, cv.i + 1u), texel(cb.i + 1u, cg.i, cv.i + 1u), cb.t);
    let c11 = lerp4(texel(cb.i, cg.i + 1u, cv.i + 1u), texel(cb.i + 1u, cg.i + 1u, cv.i + 1u), cb.t);
    let c0 = lerp4(c00, c10, cg.t);
    let c1 = lerp4(c01, c11, cg.t);
    let r = lerp4(c0, c1, cv.t);
    return vec4<f32>(r.x * scale, r.y * scale, r.z * scale, r.w);
}
