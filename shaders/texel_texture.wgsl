// A table cell read from the rgba32float 3D texture (x = hull angle,
// y = sail angle, z = speed; rgba = P1, P2, M_P, mask): the default read
// path of table.wgsl.

fn texel(b: u32, g: u32, v: u32) -> vec4<f32> {
    return textureLoad(table_tex, vec3<i32>(i32(b), i32(g), i32(v)), 0);
}
