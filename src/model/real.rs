//! The floating-point type the model is written over.
//!
//! Every model function is generic over [`Real`] so that the same code runs in
//! `f32` (the precision the GPU uses, and the default) and in `f64` (the
//! reference that measures the `f32` error). Constants enter through
//! [`Real::c`], which rounds an `f64` literal to the working precision once.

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
    /// `floor` for |x| < 2^31 without a library call.
    #[inline(always)]
    fn floor_fast(self) -> Self {
        let t = Self::c(self.f64() as i64 as f64);
        if t > self {
            t - Self::one()
        } else {
            t
        }
    }
}

impl Real for f32 {
    const NAME: &'static str = "f32";
    #[inline(always)]
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn floor_fast(self) -> Self {
        let t = self as i64 as f32;
        if t > self {
            t - 1.0
        } else {
            t
        }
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
    fn index(self) -> usize {
        self as usize
    }
    #[inline(always)]
    fn floor_fast(self) -> Self {
        let t = self as i64 as f64;
        if t > self {
            t - 1.0
        } else {
            t
        }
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

/// A planar vector in the global frame (x east, y north) or a body frame.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V2<R> {
    pub x: R,
    pub y: R,
}

impl<R: Real> V2<R> {
    #[inline(always)]
    pub fn new(x: R, y: R) -> Self {
        Self { x, y }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(R::zero(), R::zero())
    }
    /// Unit vector at angle `a` (rad, counter-clockwise from +x).
    #[inline(always)]
    pub fn from_angle(a: R) -> Self {
        let (s, c) = a.sin_cos();
        Self::new(c, s)
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> R {
        self.x * o.x + self.y * o.y
    }
    /// z component of the 3D cross product.
    #[inline(always)]
    pub fn cross(self, o: Self) -> R {
        self.x * o.y - self.y * o.x
    }
    #[inline(always)]
    pub fn norm(self) -> R {
        self.dot(self).sqrt()
    }
    /// Rotated by +90 degrees (to the left).
    #[inline(always)]
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
    #[inline(always)]
    pub fn scale(self, s: R) -> Self {
        Self::new(self.x * s, self.y * s)
    }
    /// Direction, rad (the polynomial [`fast_atan2`] on every backend).
    #[inline(always)]
    pub fn angle(self) -> R {
        fast_atan2(self.y, self.x)
    }
}

impl<R: Real> std::ops::Add for V2<R> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl<R: Real> std::ops::Sub for V2<R> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl<R: Real> std::ops::Neg for V2<R> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// Wraps an angle (rad) into [-pi, pi).
#[inline(always)]
pub fn wrap_pi<R: Real>(a: R) -> R {
    let two_pi = R::PI() + R::PI();
    a - two_pi * ((a + R::PI()) * R::c(0.5 / std::f64::consts::PI)).floor_fast()
}

/// atan2(y, x) by the polynomial of Abramowitz & Stegun 4.4.47 (max error
/// 1e-5 rad), a fraction of the cost of the library call; the same
/// polynomial runs on every backend.
#[inline(always)]
pub fn fast_atan2<R: Real>(y: R, x: R) -> R {
    let (ax, ay) = (x.abs(), y.abs());
    let hi = ax.max(ay).max(R::c(1e-30));
    let a = ax.min(ay) / hi;
    let s = a * a;
    let mut r = a
        * (R::c(0.999_866)
            + s * (R::c(-0.330_299_5)
                + s * (R::c(0.180_141) + s * (R::c(-0.085_133) + s * R::c(0.020_835_1)))));
    if ay > ax {
        r = R::FRAC_PI_2() - r;
    }
    if x < R::zero() {
        r = R::PI() - r;
    }
    if y < R::zero() {
        -r
    } else {
        r
    }
}

/// Kahan-compensated running sum: the integrated metrics add thousands of
/// small increments in `f32`, where plain summation loses digits.
#[derive(Clone, Copy, Debug, Default)]
pub struct Kahan<R> {
    pub sum: R,
    comp: R,
}

impl<R: Real> Kahan<R> {
    #[inline(always)]
    pub fn add(&mut self, x: R) {
        let y = x - self.comp;
        let t = self.sum + y;
        self.comp = (t - self.sum) - y;
        self.sum = t;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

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
