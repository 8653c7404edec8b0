// A table cell read from a storage buffer (--gpu-table storage): the same
// cells as the texture, hull angle fastest, then sail angle, then speed.

@group(0) @binding(9) var<storage, read> table_cells: array<vec4<f32>>;

fn texel(b: u32, g: u32, v: u32) -> vec4<f32> {
    return table_cells[(v * P.ng + g) * P.nb + b];
}
