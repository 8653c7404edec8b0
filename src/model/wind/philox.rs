//! Counter-based random numbers shared by every backend.
//!
//! Philox4x32-10 (Salmon et al., "Parallel random numbers: as easy as 1, 2,
//! 3", SC'11; Random123). A draw is a pure function of (seed, trajectory,
//! stream, step), so a trajectory sees the same wind whatever the thread
//! count, chunking or backend. The WGSL twin (`shaders/philox.wgsl`) computes
//! `mulhi` from 16-bit halves and must give the same integers bit for bit.

const M0: u32 = 0xD251_1F53;
const M1: u32 = 0xCD9E_8D57;
const W0: u32 = 0x9E37_79B9;
const W1: u32 = 0xBB67_AE85;

/// Random streams of one trajectory (the second counter word).
pub mod stream {
    /// Every per-trajectory draw, in f64 on the CPU: mean speed, mean
    /// direction (von Mises rejection attempts included, counters 8 on),
    /// mass and drag scale factors.
    pub const TRAJECTORY: u32 = 0;
    /// Per-step normals: drift of speed and direction, longitudinal turbulence.
    pub const STEP_A: u32 = 1;
    /// Per-step draws: lateral turbulence and gusts.
    pub const STEP_B: u32 = 2;
    /// The initial state of the wind processes only (drift and turbulence),
    /// drawn in the working precision by `wind_init` on each backend.
    pub const INIT: u32 = 3;
    /// Per-step normals of the vertical turbulence (vertical balance on).
    pub const STEP_W: u32 = 4;
}

/// Philox4x32 with ten rounds: `counter` under `key`.
#[inline]
pub fn philox4x32_10(counter: [u32; 4], key: [u32; 2]) -> [u32; 4] {
    philox4x32_10_lanes(counter.map(|c| [c]), key).map(|c| c[0])
}

/// `philox4x32_10` of N counters side by side (`counter[word][lane]`): the
/// one body of the generator, whose 32 x 32 -> 64-bit products vectorise.
#[inline(always)]
pub fn philox4x32_10_lanes<const N: usize>(counter: [[u32; N]; 4], key: [u32; 2]) -> [[u32; N]; 4] {
    let mut c = counter;
    let mut k = key;
    for round in 0..10 {
        if round > 0 {
            k[0] = k[0].wrapping_add(W0);
            k[1] = k[1].wrapping_add(W1);
        }
        let mut next = [[0u32; N]; 4];
        for i in 0..N {
            let p0 = M0 as u64 * c[0][i] as u64;
            let p1 = M1 as u64 * c[2][i] as u64;
            next[0][i] = (p1 >> 32) as u32 ^ c[1][i] ^ k[0];
            next[1][i] = p1 as u32;
            next[2][i] = (p0 >> 32) as u32 ^ c[3][i] ^ k[1];
            next[3][i] = p0 as u32;
        }
        c = next;
    }
    c
}

/// The key for a run seed.
#[inline]
pub fn key_for_seed(seed: u64) -> [u32; 2] {
    [seed as u32, (seed >> 32) as u32]
}

/// Four draws for (trajectory, stream, step).
#[inline]
pub fn draw(key: [u32; 2], trajectory: u32, stream: u32, step: u32) -> [u32; 4] {
    #[cfg(test)]
    STREAMS.with(|s| s.borrow_mut().push(stream));
    philox4x32_10([trajectory, stream, step, 0], key)
}

#[cfg(test)]
thread_local! {
    /// The streams drawn from on this thread, for tests that pin which
    /// stream each kind of draw uses.
    pub static STREAMS: std::cell::RefCell<Vec<u32>> = const { std::cell::RefCell::new(Vec::new()) };
}

/// Uniform in [0, 1): `(x >> 8) * 2^-24`.
#[inline(always)]
pub fn uniform01(x: u32) -> f64 {
    (x >> 8) as f64 * (1.0 / 16_777_216.0)
}

/// Uniform in (0, 1]: `((x >> 8) + 1) * 2^-24`, safe for logarithms.
#[inline(always)]
pub fn uniform_open0(x: u32) -> f64 {
    ((x >> 8) + 1) as f64 * (1.0 / 16_777_216.0)
}

/// Two standard normals from two integers (Box-Muller), with the model's
/// own logarithm, sine and cosine (`Real::ln_lanes`, `Real::sin_cos_lanes`).
#[inline]
pub fn normal_pair<R: crate::model::real::Real>(a: u32, b: u32) -> (R, R) {
    let (x, y) = normal_pair_lanes::<R, 1>([a], [b]);
    (x[0], y[0])
}

/// `normal_pair` of N pairs side by side: its one body.
#[inline(always)]
pub fn normal_pair_lanes<R: crate::model::real::Real, const N: usize>(
    a: [u32; N],
    b: [u32; N],
) -> ([R; N], [R; N]) {
    let u1 = a.map(|a| R::c(uniform_open0(a)));
    let ln = R::ln_lanes(u1);
    let angle: [R; N] =
        std::array::from_fn(|i| R::c(2.0 * std::f64::consts::PI) * R::c(uniform01(b[i])));
    let (s, c) = R::sin_cos_lanes(angle);
    let r: [R; N] = std::array::from_fn(|i| (R::c(-2.0) * ln[i]).sqrt());
    (
        std::array::from_fn(|i| r[i] * c[i]),
        std::array::from_fn(|i| r[i] * s[i]),
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_answers() {
        // Random123 known-answer vectors (MODEL.md section 9).
        assert_eq!(
            philox4x32_10([0; 4], [0, 0]),
            [0x6627e8d5, 0xe169c58d, 0xbc57ac4c, 0x9b00dbd8]
        );
        assert_eq!(
            philox4x32_10([u32::MAX; 4], [u32::MAX; 2]),
            [0x408f276d, 0x41c83b0e, 0xa20bc7c6, 0x6d5451fd]
        );
        assert_eq!(
            philox4x32_10(
                [0x243f6a88, 0x85a308d3, 0x13198a2e, 0x03707344],
                [0xa4093822, 0x299f31d0]
            ),
            [0xd16cfe09, 0x94fdcceb, 0x5001e420, 0x24126ea1]
        );
    }

    #[test]
    fn uniform_ranges() {
        assert_eq!(uniform01(0), 0.0);
        assert!(uniform01(u32::MAX) < 1.0);
        assert!(uniform_open0(0) > 0.0);
        assert_eq!(uniform_open0(u32::MAX), 1.0);
    }

    #[test]
    fn normals_have_unit_moments() {
        let key = key_for_seed(7);
        let n = 200_000;
        let (mut s, mut s2) = (0.0f64, 0.0f64);
        for i in 0..n / 2 {
            let r = draw(key, i, 0, 0);
            let (a, b) = normal_pair::<f64>(r[0], r[1]);
            s += a + b;
            s2 += a * a + b * b;
        }
        let mean = s / n as f64;
        let var = s2 / n as f64 - mean * mean;
        assert!(mean.abs() < 4.0 / (n as f64).sqrt(), "mean {mean}");
        assert!((var - 1.0).abs() < 0.02, "var {var}");
    }
}
