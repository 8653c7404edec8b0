//! The floating-point type the model is written over.
//!
//! Every model function is generic over [`Real`] so that the same code runs in
//! `f32` (the precision the GPU uses, and the default) and in `f64` (the
//! reference that measures the `f32` error). Constants enter through
//! [`Real::c`], which rounds an `f64` literal to the working precision once.

use crate::model::lanes::L;
use crate::model::num::{Lanes, Num};
use num_traits::{Float, FloatConst};
use std::fmt::Debug;

/// A working precision for the model: `f32` or `f64`.
pub trait Real: Float + FloatConst + Debug + Default + Send + Sync + 'static {
    /// Name written to `summary.json` (`"f32"` or `"f64"`).
    const NAME: &'static str;
    /// Converts an `f64` constant or parameter to this precision.
    fn c(x: f64) -> Self;
    /// Widens to `f64` for statistics and output.
    fn f64(self) -> f64;
    /// Truncates a non-negative value to an index (like WGSL's `u32()`).
    fn index(self) -> usize;
    /// `floor` to an `i32` for |x| < 2^22 (what the table's cell index, the
    /// angle wrap and the sine's quadrant need), and back: adding 1.5 2^m
    /// (m the mantissa's width) rounds to the nearest integer and leaves it
    /// in the low mantissa bits (musl's `rint` trick), then one comparison
    /// takes the floor. Plain float and integer operations that vectorise,
    /// where a saturating `as i32` does not.
    fn floor_i32(self) -> i32;
    fn from_i32(i: i32) -> Self;
    /// Sine and cosine of each of `x` (rad): the model's own
    /// (`sin_cos_f32`) in f32, which the lane versions compute in the same
    /// operations and compilers vectorise; the library's in f64, the
    /// reference precision.
    fn sin_cos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]);
    /// Natural logarithm of each of `x` (positive, normal): the model's own
    /// (`ln_f32`) in f32, the library's in f64.
    fn ln_lanes<const N: usize>(x: [Self; N]) -> [Self; N];
    /// The four values of a table cell in one vector register (`wide`'s
    /// f32x4 or f64x4), for the lookup's interpolation: the same IEEE
    /// operations as four scalar ones.
    type Cell4: Copy;
    fn cell4(v: [Self; 4]) -> Self::Cell4;
    /// `a + (b - a) t` of each value.
    fn cell4_lerp(a: Self::Cell4, b: Self::Cell4, t: Self) -> Self::Cell4;
    fn cell4_values(v: Self::Cell4) -> [Self; 4];
    /// Sine and cosine of `x` (rad), as `sin_cos_lanes`.
    #[inline(always)]
    fn sin_cos_fast(self) -> (Self, Self) {
        let (s, c) = Self::sin_cos_lanes([self]);
        (s[0], c[0])
    }
    /// `floor` for |x| < 2^22 without a library call (`floor_i32`).
    #[inline(always)]
    fn floor_fast(self) -> Self {
        Self::from_i32(self.floor_i32())
    }
    /// Runs `f` at the lane count this precision fills the registers of
    /// an instruction set with: AVX2's sixteen 256-bit registers or the
    /// x86-64 baseline's sixteen 128-bit ones, each lane vector two
    /// registers (16 or 8 lanes of f32, 8 or 4 of f64). The count is fixed
    /// here per precision, so that only the two widths a precision can run
    /// at are compiled.
    fn at_lane_width<F: LaneWidth<Self>>(avx2: bool, f: F) -> F::Out;
}

/// Work done at a lane count chosen by the precision (`Real::at_lane_width`).
pub trait LaneWidth<R> {
    type Out;
    /// At `N` lanes, compiled for AVX2.
    fn avx2<const N: usize>(self) -> Self::Out;
    /// At `N` lanes, compiled for the x86-64 baseline.
    fn baseline<const N: usize>(self) -> Self::Out;
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn at_lane_width<F: LaneWidth<Self>>(avx2: bool, f: F) -> F::Out {
        if avx2 {
            f.avx2::<16>()
        } else {
            f.baseline::<8>()
        }
    }
    #[inline(always)]
    fn floor_i32(self) -> i32 {
        let m = self + 12_582_912.0;
        let k = (m.to_bits() as i32).wrapping_sub(0x4B40_0000);
        k - ((k as f32 > self) as i32)
    }
    #[inline(always)]
    fn from_i32(i: i32) -> Self {
        i as f32
    }
    #[inline(always)]
    fn sin_cos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]) {
        sin_cos_f32(x)
    }
    #[inline(always)]
    fn ln_lanes<const N: usize>(x: [Self; N]) -> [Self; N] {
        ln_f32(x)
    }
    type Cell4 = wide::f32x4;
    #[inline(always)]
    fn cell4(v: [Self; 4]) -> Self::Cell4 {
        wide::f32x4::from(v)
    }
    #[inline(always)]
    fn cell4_lerp(a: Self::Cell4, b: Self::Cell4, t: Self) -> Self::Cell4 {
        a + (b - a) * wide::f32x4::splat(t)
    }
    #[inline(always)]
    fn cell4_values(v: Self::Cell4) -> [Self; 4] {
        v.to_array()
    }
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn c(x: f64) -> Self {
        x as f32
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    const NAME: &'static str = "f64";
    #[inline(always)]
    fn at_lane_width<F: LaneWidth<Self>>(avx2: bool, f: F) -> F::Out {
        if avx2 {
            f.avx2::<8>()
        } else {
            f.baseline::<4>()
        }
    }
    #[inline(always)]
    fn floor_i32(self) -> i32 {
        let m = self + 6_755_399_441_055_744.0;
        let k = (m.to_bits() as i64).wrapping_sub(0x4338_0000_0000_0000) as i32;
        k - ((k as f64 > self) as i32)
    }
    #[inline(always)]
    fn from_i32(i: i32) -> Self {
        i as f64
    }
    #[inline(always)]
    fn sin_cos_lanes<const N: usize>(x: [Self; N]) -> ([Self; N], [Self; N]) {
        let sc = x.map(f64::sin_cos);
        (sc.map(|v| v.0), sc.map(|v| v.1))
    }
    #[inline(always)]
    fn ln_lanes<const N: usize>(x: [Self; N]) -> [Self; N] {
        x.map(f64::ln)
    }
    type Cell4 = wide::f64x4;
    #[inline(always)]
    fn cell4(v: [Self; 4]) -> Self::Cell4 {
        wide::f64x4::from(v)
    }
    #[inline(always)]
    fn cell4_lerp(a: Self::Cell4, b: Self::Cell4, t: Self) -> Self::Cell4 {
        a + (b - a) * wide::f64x4::splat(t)
    }
    #[inline(always)]
    fn cell4_values(v: Self::Cell4) -> [Self; 4] {
        v.to_array()
    }
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn c(x: f64) -> Self {
        x
    }
    #[inline(always)]
    fn f64(self) -> f64 {
        self
    }
}

/// Sine and cosine in f32, branch-free over an array of angles: reduction
/// to r in [-pi/4, pi/4] about the nearest multiple k pi/2 (pi/2 split in
/// three parts, Cody & Waite, so k pi/2 is subtracted exactly for |x| up
/// to about 2^15), Cephes' minimax polynomials for sin r and cos r, and the
/// quadrant k mod 4 choosing and signing them. Within 2 ulp of the exact
/// values (tested against f64 over +-100 rad).
#[inline(always)]
pub fn sin_cos_f32<const N: usize>(x: [f32; N]) -> ([f32; N], [f32; N]) {
    const TWO_OVER_PI: f32 = std::f32::consts::FRAC_2_PI;
    const PIO2_1: f32 = 1.570_312_5;
    const PIO2_2: f32 = 4.837_513e-4;
    const PIO2_3: f32 = 7.549_79e-8;
    let mut s = [0.0; N];
    let mut c = [0.0; N];
    for i in 0..N {
        let a = x[i];
        let y = a * TWO_OVER_PI + 0.5;
        let k = y.floor_i32();
        let kf = k as f32;
        let r = ((a - kf * PIO2_1) - kf * PIO2_2) - kf * PIO2_3;
        let z = r * r;
        let sr = r + r * z * (-1.666_665_5e-1 + z * (8.332_161e-3 + z * -1.951_529_6e-4));
        let cr =
            1.0 - 0.5 * z + z * z * (4.166_664_6e-2 + z * (-1.388_731_6e-3 + z * 2.443_315_7e-5));
        let q = k & 3;
        let (ss, cc) = if q & 1 == 1 { (cr, sr) } else { (sr, cr) };
        s[i] = if q & 2 == 2 { -ss } else { ss };
        c[i] = if (q + 1) & 2 == 2 { -cc } else { cc };
    }
    (s, c)
}

/// Natural logarithm in f32 of positive normal numbers, branch-free over
/// an array: x = 2^e m with m in [sqrt(1/2), sqrt(2)) from the bits, and
/// Cephes' `logf` minimax polynomial for ln(1 + f), f = m - 1, with ln 2
/// split in two parts. Within 2 ulp of the exact logarithm (tested); the
/// wind's Box-Muller pairs are its only use.
#[inline(always)]
pub fn ln_f32<const N: usize>(x: [f32; N]) -> [f32; N] {
    let mut out = [0.0; N];
    for i in 0..N {
        let bits = x[i].to_bits();
        // m in [0.5, 1), x = 2^e m.
        let mut e = ((bits >> 23) & 0xff) as i32 - 126;
        let m = f32::from_bits((bits & 0x807f_ffff) | 0x3f00_0000);
        let small = m < std::f32::consts::FRAC_1_SQRT_2;
        e -= small as i32;
        let f = if small { m + m - 1.0 } else { m - 1.0 };
        let z = f * f;
        let p = ((((((((7.037_683_6e-2 * f - 1.151_461e-1) * f + 1.167_699_9e-1) * f
            - 1.242_014_1e-1)
            * f
            + 1.424_932_3e-1)
            * f
            - 1.666_805_8e-1)
            * f
            + 2.000_071_5e-1)
            * f
            - 2.499_999_4e-1)
            * f
            + 3.333_333e-1)
            * f
            * z;
        let ef = e as f32;
        let y = p + -2.121_944_4e-4 * ef - 0.5 * z;
        out[i] = f + y + 0.693_359_4 * ef;
    }
    out
}

/// A planar vector in the global frame (x east, y north) or a body frame,
/// of one trajectory or of N lanes.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V2<T> {
    pub x: T,
    pub y: T,
}

impl<R: Real, const N: usize> Lanes<V2<R>> for V2<L<R, N>> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &V2<R>) -> Self {
        V2::new(L::splat(one.x), L::splat(one.y))
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> V2<R> {
        V2::new(self.x.0[i], self.y.0[i])
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &V2<R>) {
        (self.x.0[i], self.y.0[i]) = (one.x, one.y);
    }
}

impl<T: Num> V2<T> {
    #[inline(always)]
    pub fn new(x: T, y: T) -> Self {
        Self { x, y }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(T::zero(), T::zero())
    }
    /// Unit vector at angle `a` (rad, counter-clockwise from +x).
    #[inline(always)]
    pub fn from_angle(a: T) -> Self {
        let (s, c) = a.sin_cos();
        Self::new(c, s)
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> T {
        self.x * o.x + self.y * o.y
    }
    /// z component of the 3D cross product.
    #[inline(always)]
    pub fn cross(self, o: Self) -> T {
        self.x * o.y - self.y * o.x
    }
    #[inline(always)]
    pub fn norm(self) -> T {
        self.dot(self).sqrt()
    }
    /// Rotated by +90 degrees (to the left).
    #[inline(always)]
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
    #[inline(always)]
    pub fn scale(self, s: T) -> Self {
        Self::new(self.x * s, self.y * s)
    }
    /// Direction, rad (the polynomial [`fast_atan2`] on every backend).
    #[inline(always)]
    pub fn angle(self) -> T {
        fast_atan2(self.y, self.x)
    }
    /// `a` where `m` holds, else `b`.
    #[inline(always)]
    pub fn select(m: T::Mask, a: Self, b: Self) -> Self {
        Self::new(T::select(m, a.x, b.x), T::select(m, a.y, b.y))
    }
}

impl<T: Num> std::ops::Add for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl<T: Num> std::ops::Sub for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl<T: Num> std::ops::Neg for V2<T> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// Wraps an angle (rad) into [-pi, pi).
#[inline(always)]
pub fn wrap_pi<T: Num>(a: T) -> T {
    let pi = T::pi();
    let two_pi = pi + pi;
    a - two_pi * ((a + pi) * T::c(0.5 / std::f64::consts::PI)).floor_fast()
}

/// atan2(y, x) by the polynomial of Abramowitz & Stegun 4.4.47 (max error
/// 1e-5 rad), a fraction of the cost of the library call; the same
/// polynomial runs on every backend.
#[inline(always)]
pub fn fast_atan2<T: Num>(y: T, x: T) -> T {
    let (ax, ay) = (x.abs(), y.abs());
    let hi = ax.max(ay).max(T::c(1e-30));
    let a = ax.min(ay) / hi;
    let s = a * a;
    let mut r = a
        * (T::c(0.999_866)
            + s * (T::c(-0.330_299_5)
                + s * (T::c(0.180_141) + s * (T::c(-0.085_133) + s * T::c(0.020_835_1)))));
    r = T::select(ay.gt(ax), T::frac_pi_2() - r, r);
    let zero = T::zero();
    r = T::select(x.lt(zero), T::pi() - r, r);
    T::select(y.lt(zero), -r, r)
}

/// Kahan-compensated running sum: the integrated metrics add thousands of
/// small increments in `f32`, where plain summation loses digits.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Kahan<T> {
    pub sum: T,
    /// The running compensation (what the last additions lost).
    pub comp: T,
}

impl<R: Real, const N: usize> Lanes<Kahan<R>> for Kahan<L<R, N>> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &Kahan<R>) -> Self {
        Kahan {
            sum: L::splat(one.sum),
            comp: L::splat(one.comp),
        }
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> Kahan<R> {
        Kahan {
            sum: self.sum.0[i],
            comp: self.comp.0[i],
        }
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &Kahan<R>) {
        (self.sum.0[i], self.comp.0[i]) = (one.sum, one.comp);
    }
}

impl<T: Num> Kahan<T> {
    /// Adds `x` where `m` holds.
    #[inline(always)]
    pub fn add_where(&mut self, x: T, m: T::Mask) {
        let y = x - self.comp;
        let t = self.sum + y;
        self.comp = T::select(m, (t - self.sum) - y, self.comp);
        self.sum = T::select(m, t, self.sum);
    }
}

impl<R: Real> Kahan<R> {
    #[inline(always)]
    pub fn add(&mut self, x: R) {
        self.add_where(x, true);
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn floor_i32_is_floor_within_its_range() {
        let limit = (1 << 22) as f64;
        let mut x = -limit + 0.25;
        let mut step = 1e-3;
        while x < limit {
            for v in [x, x.next_up(), x.next_down(), x.round(), x.round() + 0.5] {
                assert_eq!(v.floor_i32(), v.floor() as i32, "f64 {v}");
                let f = v as f32;
                if f.abs() < limit as f32 {
                    assert_eq!(f.floor_i32(), f.floor() as i32, "f32 {f}");
                }
            }
            x += step;
            step *= 1.01;
        }
        for v in [
            0.0f32,
            -0.0,
            0.5,
            -0.5,
            1.0 - f32::EPSILON,
            -1e-30,
            4_194_303.5,
        ] {
            assert_eq!(v.floor_i32(), v.floor() as i32, "{v}");
            assert_eq!(
                Real::floor_fast(v).to_bits(),
                (v.floor() + 0.0).to_bits(),
                "{v}"
            );
        }
    }

    #[test]
    fn wrap_pi_range() {
        for i in -50..50 {
            let a = i as f64 * 0.7;
            let w = wrap_pi(a);
            assert!((-std::f64::consts::PI..std::f64::consts::PI).contains(&w));
            assert!(((a - w) / (2.0 * std::f64::consts::PI)).fract().abs() < 1e-9);
        }
    }

    #[test]
    fn fast_atan2_is_accurate() {
        let mut worst = 0.0f64;
        for i in 0..3600 {
            let a = (i as f64 * 0.1 - 180.0).to_radians();
            for r in [1e-3, 1.0, 1e3] {
                let (y, x) = (r * a.sin(), r * a.cos());
                let d = wrap_pi(fast_atan2(y, x) - y.atan2(x)).abs();
                worst = worst.max(d);
            }
        }
        assert!(worst < 1.2e-5, "worst error {worst} rad");
        assert_eq!(fast_atan2(0.0f64, 0.0), 0.0);
    }

    #[test]
    fn the_f32_sine_and_cosine_are_within_2_ulp() {
        let xs: Vec<f32> = (-200_000..=200_000).map(|i| i as f32 * 5e-4).collect();
        let mut worst = 0.0f64;
        for chunk in xs.chunks_exact(8) {
            let a: [f32; 8] = chunk.try_into().unwrap();
            let (s, c) = sin_cos_f32(a);
            for i in 0..8 {
                let (ws, wc) = (a[i] as f64).sin_cos();
                for (got, want) in [(s[i], ws), (c[i], wc)] {
                    let ulp = (want.abs().max(1e-30) as f32).to_bits();
                    let ulp = (f32::from_bits(ulp + 1) - f32::from_bits(ulp)) as f64;
                    worst =
                        worst.max((got as f64 - want).abs() / ulp.max(f32::MIN_POSITIVE as f64));
                }
                // One lane or eight: the same bits.
                let one = a[i].sin_cos_fast();
                assert_eq!(
                    (one.0.to_bits(), one.1.to_bits()),
                    (s[i].to_bits(), c[i].to_bits())
                );
            }
        }
        assert!(worst <= 2.0, "{worst} ulp");
    }

    #[test]
    fn the_f32_logarithm_is_within_2_ulp() {
        // Every (0, 1] input Box-Muller takes (multiples of 2^-24), and a
        // spread of larger ones.
        let xs: Vec<f32> = (1..=1 << 24)
            .step_by(7)
            .map(|i| i as f32 * (1.0 / 16_777_216.0))
            .chain((0..100_000).map(|i| 1.0 + i as f32 * 0.37))
            .collect();
        let mut worst = 0.0f64;
        for chunk in xs.chunks_exact(8) {
            let a: [f32; 8] = chunk.try_into().unwrap();
            let l = ln_f32(a);
            for i in 0..8 {
                let want = (a[i] as f64).ln();
                let ulp = (want.abs().max(1e-30) as f32).to_bits();
                let ulp = (f32::from_bits(ulp + 1) - f32::from_bits(ulp)) as f64;
                worst = worst.max((l[i] as f64 - want).abs() / ulp.max(f32::MIN_POSITIVE as f64));
                assert_eq!(ln_f32([a[i]])[0].to_bits(), l[i].to_bits());
            }
        }
        assert!(worst <= 2.0, "{worst} ulp");
        assert_eq!(ln_f32([1.0])[0], 0.0);
    }

    #[test]
    fn kahan_beats_naive_sum_in_f32() {
        let mut k = Kahan::<f32>::default();
        let mut naive = 0.0f32;
        for _ in 0..1_000_000 {
            k.add(0.1);
            naive += 0.1;
        }
        assert!((k.sum as f64 - 100_000.0).abs() < 0.1);
        assert!((naive as f64 - 100_000.0).abs() > 100.0);
    }
}
