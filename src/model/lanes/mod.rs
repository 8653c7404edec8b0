//! The model's lane versions: N trajectories side by side in
//! structure-of-arrays form, for the SIMD CPU engine.
//!
//! [`L`] holds one value of each of N trajectories. Every operation on it is
//! the scalar operation of [`Real`] applied lane by lane (the same IEEE
//! operation in the same order), so a lane version of a model function
//! gives, in each lane, exactly what the scalar reference gives for that
//! trajectory; branches become [`L::select`] on a mask [`M`] with both sides
//! computed. The element loops are plain fixed-size array code, which the
//! compiler turns into vector instructions for the target it compiles for.
//! Each function here is the twin of the scalar function of the same name
//! (`dynamics.rs`: `src/model/dynamics.rs`, the line's load of
//! `src/model/tether.rs` and the table lookup of `src/model/aero/table.rs`;
//! `control.rs`: the controller and the engines' power; `path.rs`:
//! guidance and the tracking error; `tether.rs`: the winch; `wind.rs`: the
//! per-step wind generator; `flight.rs`: the step loop of
//! `src/model/flight.rs`). The kernels are tested against the scalar
//! functions bit for bit, and the whole lane engine against the scalar one
//! (`tests/suite/lanes.rs`).

pub mod control;
pub mod dynamics;
pub mod flight;
pub mod path;
pub mod tether;
pub mod wind;

use crate::model::real::Real;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// One value of each of `N` trajectories.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct L<R, const N: usize>(pub [R; N]);

/// A per-lane condition.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct M<const N: usize>(pub [bool; N]);

impl<R: Default, const N: usize> Default for L<R, N> {
    fn default() -> Self {
        Self(std::array::from_fn(|_| R::default()))
    }
}

impl<R: Real, const N: usize> L<R, N> {
    /// Every lane `x`.
    #[inline(always)]
    pub fn splat(x: R) -> Self {
        Self([x; N])
    }
    /// Every lane the constant `x`, rounded once to the precision (as
    /// `Real::c`).
    #[inline(always)]
    pub fn c(x: f64) -> Self {
        Self::splat(R::c(x))
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::splat(R::zero())
    }
    #[inline(always)]
    pub fn one() -> Self {
        Self::splat(R::one())
    }
    /// Lanes from a function of the lane index.
    #[inline(always)]
    pub fn from_fn(f: impl FnMut(usize) -> R) -> Self {
        Self(std::array::from_fn(f))
    }
    /// Applies a scalar function lane by lane.
    #[inline(always)]
    pub fn map(self, f: impl Fn(R) -> R) -> Self {
        // A loop, not `array::map`, which is not always inlined (and then
        // runs without the instruction set of the caller).
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Self(out)
    }
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(R, R) -> R) -> Self {
        Self(std::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(R, R) -> bool) -> M<N> {
        M(std::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
    #[inline(always)]
    pub fn sqrt(self) -> Self {
        self.map(R::sqrt)
    }
    #[inline(always)]
    pub fn abs(self) -> Self {
        self.map(R::abs)
    }
    #[inline(always)]
    pub fn max(self, o: Self) -> Self {
        self.zip(o, R::max)
    }
    #[inline(always)]
    pub fn min(self, o: Self) -> Self {
        self.zip(o, R::min)
    }
    /// `Real::floor_fast` lane by lane.
    #[inline(always)]
    pub fn floor_fast(self) -> Self {
        self.map(R::floor_fast)
    }
    /// `Real::sin_cos_fast` of every lane.
    #[inline(always)]
    pub fn sin_cos(self) -> (Self, Self) {
        let (s, c) = R::sin_cos_lanes(self.0);
        (Self(s), Self(c))
    }
    #[inline(always)]
    pub fn lt(self, o: Self) -> M<N> {
        self.test(o, |a, b| a < b)
    }
    #[inline(always)]
    pub fn gt(self, o: Self) -> M<N> {
        self.test(o, |a, b| a > b)
    }
    #[inline(always)]
    pub fn le(self, o: Self) -> M<N> {
        self.test(o, |a, b| a <= b)
    }
    #[inline(always)]
    pub fn ge(self, o: Self) -> M<N> {
        self.test(o, |a, b| a >= b)
    }
    #[inline(always)]
    pub fn ne(self, o: Self) -> M<N> {
        self.test(o, |a, b| a != b)
    }
    /// Whether each lane is finite.
    #[inline(always)]
    pub fn is_finite(self) -> M<N> {
        let mut m = M::splat(false);
        for i in 0..N {
            m.0[i] = self.0[i].is_finite();
        }
        m
    }
    /// `a` where `m` holds, else `b`, lane by lane.
    #[inline(always)]
    pub fn select(m: M<N>, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
}

impl<const N: usize> M<N> {
    #[inline(always)]
    pub fn splat(b: bool) -> Self {
        Self([b; N])
    }
    /// Whether any lane holds.
    #[inline(always)]
    pub fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    /// `a` where `m` holds, else `b`, lane by lane.
    #[inline(always)]
    pub fn select(m: Self, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
}

impl<const N: usize> BitAnd for M<N> {
    type Output = Self;
    #[inline(always)]
    fn bitand(self, o: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] & o.0[i]))
    }
}

impl<const N: usize> BitOr for M<N> {
    type Output = Self;
    #[inline(always)]
    fn bitor(self, o: Self) -> Self {
        Self(std::array::from_fn(|i| self.0[i] | o.0[i]))
    }
}

impl<const N: usize> Not for M<N> {
    type Output = Self;
    #[inline(always)]
    fn not(self) -> Self {
        Self(self.0.map(|b| !b))
    }
}

macro_rules! lane_op {
    ($tr:ident, $f:ident, $op:tt) => {
        impl<R: Real, const N: usize> $tr for L<R, N> {
            type Output = Self;
            #[inline(always)]
            fn $f(self, o: Self) -> Self {
                Self(std::array::from_fn(|i| self.0[i] $op o.0[i]))
            }
        }
    };
}
lane_op!(Add, add, +);
lane_op!(Sub, sub, -);
lane_op!(Mul, mul, *);
lane_op!(Div, div, /);

impl<R: Real, const N: usize> Neg for L<R, N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        self.map(|x| -x)
    }
}

/// A planar vector of `N` lanes (the twin of `real::V2`).
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct V2<R, const N: usize> {
    pub x: L<R, N>,
    pub y: L<R, N>,
}

impl<R: Real, const N: usize> V2<R, N> {
    #[inline(always)]
    pub fn new(x: L<R, N>, y: L<R, N>) -> Self {
        Self { x, y }
    }
    #[inline(always)]
    pub fn zero() -> Self {
        Self::new(L::zero(), L::zero())
    }
    /// Every lane `v`.
    #[inline(always)]
    pub fn splat(v: crate::model::real::V2<R>) -> Self {
        Self::new(L::splat(v.x), L::splat(v.y))
    }
    /// Lane `i` as a scalar vector.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> crate::model::real::V2<R> {
        crate::model::real::V2::new(self.x.0[i], self.y.0[i])
    }
    /// Lanes from scalar vectors.
    #[inline(always)]
    pub fn from_fn(mut f: impl FnMut(usize) -> crate::model::real::V2<R>) -> Self {
        let v: [crate::model::real::V2<R>; N] = std::array::from_fn(&mut f);
        Self::new(L::from_fn(|i| v[i].x), L::from_fn(|i| v[i].y))
    }
    #[inline(always)]
    pub fn from_angle(a: L<R, N>) -> Self {
        let (s, c) = a.sin_cos();
        Self::new(c, s)
    }
    #[inline(always)]
    pub fn dot(self, o: Self) -> L<R, N> {
        self.x * o.x + self.y * o.y
    }
    #[inline(always)]
    pub fn norm(self) -> L<R, N> {
        self.dot(self).sqrt()
    }
    #[inline(always)]
    pub fn perp(self) -> Self {
        Self::new(-self.y, self.x)
    }
    /// Twin of `real::V2::cross`.
    #[inline(always)]
    pub fn cross(self, o: Self) -> L<R, N> {
        self.x * o.y - self.y * o.x
    }
    /// Twin of `real::V2::angle` (the polynomial atan2).
    #[inline(always)]
    pub fn angle(self) -> L<R, N> {
        fast_atan2(self.y, self.x)
    }
    #[inline(always)]
    pub fn scale(self, s: L<R, N>) -> Self {
        Self::new(self.x * s, self.y * s)
    }
    #[inline(always)]
    pub fn select(m: M<N>, a: Self, b: Self) -> Self {
        Self::new(L::select(m, a.x, b.x), L::select(m, a.y, b.y))
    }
}

impl<R: Real, const N: usize> Add for V2<R, N> {
    type Output = Self;
    #[inline(always)]
    fn add(self, o: Self) -> Self {
        Self::new(self.x + o.x, self.y + o.y)
    }
}

impl<R: Real, const N: usize> Sub for V2<R, N> {
    type Output = Self;
    #[inline(always)]
    fn sub(self, o: Self) -> Self {
        Self::new(self.x - o.x, self.y - o.y)
    }
}

impl<R: Real, const N: usize> Neg for V2<R, N> {
    type Output = Self;
    #[inline(always)]
    fn neg(self) -> Self {
        Self::new(-self.x, -self.y)
    }
}

/// Kahan-compensated running sums of N trajectories (twin of
/// `real::Kahan`).
#[derive(Clone, Copy, Debug, Default)]
pub struct Kahan<R, const N: usize> {
    pub sum: L<R, N>,
    pub comp: L<R, N>,
}

impl<R: Real, const N: usize> Kahan<R, N> {
    /// Adds `x` in the lanes where `m` holds (`real::Kahan::add`).
    #[inline(always)]
    pub fn add(&mut self, x: L<R, N>, m: M<N>) {
        let y = x - self.comp;
        let t = self.sum + y;
        self.comp = L::select(m, (t - self.sum) - y, self.comp);
        self.sum = L::select(m, t, self.sum);
    }
    /// Lane `i` as a scalar sum.
    #[inline(always)]
    pub fn lane(&self, i: usize) -> crate::model::real::Kahan<R> {
        crate::model::real::Kahan {
            sum: self.sum.0[i],
            comp: self.comp.0[i],
        }
    }
    #[inline(always)]
    pub fn set_lane(&mut self, i: usize, k: &crate::model::real::Kahan<R>) {
        self.sum.0[i] = k.sum;
        self.comp.0[i] = k.comp;
    }
}

/// Wraps angles (rad) into [-pi, pi) (twin of `real::wrap_pi`).
#[inline(always)]
pub fn wrap_pi<R: Real, const N: usize>(a: L<R, N>) -> L<R, N> {
    let pi = L::splat(R::PI());
    let two_pi = pi + pi;
    a - two_pi * ((a + pi) * L::c(0.5 / std::f64::consts::PI)).floor_fast()
}

/// The polynomial atan2 of `real::fast_atan2`, lane by lane.
#[inline(always)]
pub fn fast_atan2<R: Real, const N: usize>(y: L<R, N>, x: L<R, N>) -> L<R, N> {
    let (ax, ay) = (x.abs(), y.abs());
    let hi = ax.max(ay).max(L::c(1e-30));
    let a = ax.min(ay) / hi;
    let s = a * a;
    let mut r = a
        * (L::c(0.999_866)
            + s * (L::c(-0.330_299_5)
                + s * (L::c(0.180_141) + s * (L::c(-0.085_133) + s * L::c(0.020_835_1)))));
    r = L::select(ay.gt(ax), L::splat(R::FRAC_PI_2()) - r, r);
    let zero = L::zero();
    r = L::select(x.lt(zero), L::splat(R::PI()) - r, r);
    L::select(y.lt(zero), -r, r)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::real;

    #[test]
    fn lane_helpers_equal_the_scalar_ones_bit_for_bit() {
        let xs: [f32; 8] = [-7.0, -3.2, -0.0, 0.0, 1e-20, 0.7, 3.3, 12.5];
        let ys: [f32; 8] = [0.1, -2.0, 0.0, -0.0, 5.0, -0.3, 3.3, -1e-12];
        let (x, y) = (L(xs), L(ys));
        let a = fast_atan2(y, x);
        let w = wrap_pi(x);
        for i in 0..8 {
            assert_eq!(
                a.0[i].to_bits(),
                real::fast_atan2(ys[i], xs[i]).to_bits(),
                "{i}"
            );
            assert_eq!(w.0[i].to_bits(), real::wrap_pi(xs[i]).to_bits(), "{i}");
        }
    }
}
