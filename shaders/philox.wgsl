// Philox4x32-10, the twin of src/model/wind/philox.rs. WGSL has no 64-bit
// integers, so the 32x32 -> 64-bit product is assembled from 16-bit halves;
// the integer streams match the CPU bit for bit.

const STREAM_TRAJECTORY: u32 = 0u;
const STREAM_STEP_A: u32 = 1u;
const STREAM_STEP_B: u32 = 2u;
const STREAM_INIT: u32 = 3u;
const STREAM_STEP_W: u32 = 4u;

// (hi, lo) of a * b.
fn mulhilo(a: u32, b: u32) -> vec2<u32> {
    let a_lo = a & 0xffffu;
    let a_hi = a >> 16u;
    let b_lo = b & 0xffffu;
    let b_hi = b >> 16u;
    let ll = a_lo * b_lo;
    let hl = a_hi * b_lo;
    let lh = a_lo * b_hi;
    let hh = a_hi * b_hi;
    let mid = (ll >> 16u) + (hl & 0xffffu) + lh;
    let hi = hh + (hl >> 16u) + (mid >> 16u);
    return vec2<u32>(hi, a * b);
}

fn philox4x32_10(counter: vec4<u32>, key: vec2<u32>) -> vec4<u32> {
    var c = counter;
    var k = key;
    for (var round = 0u; round < 10u; round++) {
        if (round > 0u) {
            k.x = k.x + 0x9E3779B9u;
            k.y = k.y + 0xBB67AE85u;
        }
        let p0 = mulhilo(0xD2511F53u, c.x);
        let p1 = mulhilo(0xCD9E8D57u, c.z);
        c = vec4<u32>(p1.x ^ c.y ^ k.x, p1.y, p0.x ^ c.w ^ k.y, p0.y);
    }
    return c;
}

fn draw(trajectory: u32, stream: u32, step: u32) -> vec4<u32> {
    return philox4x32_10(vec4<u32>(trajectory, stream, step, 0u), vec2<u32>(P.key0, P.key1));
}

fn uniform01(x: u32) -> f32 {
    return f32(x >> 8u) * (1.0 / 16777216.0);
}

fn uniform_open0(x: u32) -> f32 {
    return f32((x >> 8u) + 1u) * (1.0 / 16777216.0);
}

fn normal_pair(a: u32, b: u32) -> vec2<f32> {
    let u1 = uniform_open0(a);
    let u2 = uniform01(b);
    let r = sqrt(-2.0 * ln_f32(u1));
    let sc = sin_cos_f32(TWO_PI * u2);
    return vec2<f32>(r * sc.y, r * sc.x);
}
