// The hardware-filtered table lookup (opt-in): one textureSampleLevel with
// a linear sampler instead of eight texel loads. Texel centres sit at
// (i + 0.5) / n, so the continuous grid index f maps to (f + 0.5) / n. The
// sampler's interpolation weights have limited precision (8 fractional
// bits on common hardware), and without FLOAT32_FILTERABLE the table is
// rgba16float; docs/performance.md gives the measured error.

@group(0) @binding(6) var table_sampler: sampler;

fn grid_index(x: f32, x0: f32, inv_dx: f32, n: u32) -> f32 {
    return min(max((x - x0) * inv_dx, 0.0), f32(n - 1u));
}

fn table_lookup(beta: f32, gamma: f32, speed: f32) -> vec4<f32> {
    let vc = min(max(speed, P.v_lo), P.v_hi);
    let f = vec3<f32>(
        grid_index(wrap_pi(beta), P.b0, P.inv_db, P.nb),
        grid_index(gamma, P.g0, P.inv_dg, P.ng),
        grid_index(vc, P.v0, P.inv_dv, P.nv),
    );
    let uvw = (f + 0.5) / vec3<f32>(f32(P.nb), f32(P.ng), f32(P.nv));
    let r = textureSampleLevel(table_tex, table_sampler, uvw, 0.0);
    let ratio = speed / vc;
    let scale = ratio * ratio;
    return vec4<f32>(r.x * scale, r.y * scale, r.z * scale, r.w);
}
