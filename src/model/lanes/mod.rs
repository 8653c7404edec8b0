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
//! The model's stages are written once, generic over `num::Num`
//! (docs/architecture.md), so the lane engine runs the scalar engine's
//! bodies at this type; the whole lane engine is tested against the scalar
//! one bit for bit (`tests/suite/lanes.rs`).

use crate::model::num::{Lanes, Mask, Num};
use crate::model::real::Real;
use crate::model::wind::philox;
use std::fmt::Debug;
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
    #[inline(always)]
    fn zip(self, o: Self, f: impl Fn(R, R) -> R) -> Self {
        Self(std::array::from_fn(|i| f(self.0[i], o.0[i])))
    }
    #[inline(always)]
    fn test(self, o: Self, f: impl Fn(R, R) -> bool) -> M<N> {
        M(std::array::from_fn(|i| f(self.0[i], o.0[i])))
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

impl<R: Real, const N: usize> Num for L<R, N> {
    type R = R;
    type Mask = M<N>;
    type Each<X: Copy + Debug + PartialEq + Send + Sync + 'static> = [X; N];
    const LANES: usize = N;

    #[inline(always)]
    fn splat(x: R) -> Self {
        Self([x; N])
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> R {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, x: R) {
        self.0[i] = x;
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> R) -> Self {
        // A loop, not `array::from_fn`, which is not always inlined.
        let mut out = [R::zero(); N];
        for (i, v) in out.iter_mut().enumerate() {
            *v = f(i);
        }
        Self(out)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(R) -> R) -> Self {
        // A loop, not `array::map`, which is not always inlined (and then
        // runs without the instruction set of the caller).
        let mut out = self.0;
        for v in out.iter_mut() {
            *v = f(*v);
        }
        Self(out)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        self.map(R::sqrt)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        self.map(R::abs)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        self.zip(o, R::max)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        self.zip(o, R::min)
    }
    #[inline(always)]
    fn floor_fast(self) -> Self {
        self.map(R::floor_fast)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        let (s, c) = R::sin_cos_lanes(self.0);
        (Self(s), Self(c))
    }
    #[inline(always)]
    #[allow(clippy::needless_range_loop)]
    fn cell(self, top: i32) -> ([usize; N], Self) {
        let (mut idx, mut whole) = ([0usize; N], [R::zero(); N]);
        for k in 0..N {
            let i = self.0[k].floor_i32().min(top);
            (idx[k], whole[k]) = (i as usize, R::from_i32(i));
        }
        (idx, L(whole))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> M<N> {
        self.test(o, |a, b| a < b)
    }
    #[inline(always)]
    fn gt(self, o: Self) -> M<N> {
        self.test(o, |a, b| a > b)
    }
    #[inline(always)]
    fn le(self, o: Self) -> M<N> {
        self.test(o, |a, b| a <= b)
    }
    #[inline(always)]
    fn ge(self, o: Self) -> M<N> {
        self.test(o, |a, b| a >= b)
    }
    #[inline(always)]
    fn ne(self, o: Self) -> M<N> {
        self.test(o, |a, b| a != b)
    }
    #[inline(always)]
    fn is_finite(self) -> M<N> {
        let mut m = [false; N];
        for (m, x) in m.iter_mut().zip(self.0) {
            *m = x.is_finite();
        }
        M(m)
    }
    #[inline(always)]
    fn select(m: M<N>, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> M<N> {
        let mut out = [false; N];
        for (i, v) in out.iter_mut().enumerate() {
            *v = f(i);
        }
        M(out)
    }
    #[inline(always)]
    fn draw(key: [u32; 2], id: [u32; N], stream: u32, k: [u32; N]) -> [[u32; N]; 4] {
        philox::philox4x32_10_lanes([id, [stream; N], k, [0; N]], key)
    }
    #[inline(always)]
    fn normal_pair(a: [u32; N], b: [u32; N]) -> (Self, Self) {
        let (x, y) = philox::normal_pair_lanes::<R, N>(a, b);
        (L(x), L(y))
    }
    #[inline(always)]
    fn uniform01(x: [u32; N]) -> Self {
        Num::from_fn(|i| R::c(philox::uniform01(x[i])))
    }
    #[inline(always)]
    fn each<X: Copy + Debug + PartialEq + Send + Sync + 'static>(x: X) -> [X; N] {
        [x; N]
    }
    #[inline(always)]
    fn get<X: Copy + Debug + PartialEq + Send + Sync + 'static>(e: &[X; N], i: usize) -> X {
        e[i]
    }
    #[inline(always)]
    fn get_mut<X: Copy + Debug + PartialEq + Send + Sync + 'static>(
        e: &mut [X; N],
        i: usize,
    ) -> &mut X {
        &mut e[i]
    }
}

impl<const N: usize> Mask for M<N> {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        M([b; N])
    }
    #[inline(always)]
    fn any(self) -> bool {
        self.0.iter().any(|&b| b)
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> bool {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, b: bool) {
        self.0[i] = b;
    }
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        Self(std::array::from_fn(
            |i| if m.0[i] { a.0[i] } else { b.0[i] },
        ))
    }
}

impl<R: Real, const N: usize> Lanes<R> for L<R, N> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &R) -> Self {
        Self([*one; N])
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> R {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &R) {
        self.0[i] = *one;
    }
}

impl<const N: usize> Lanes<bool> for M<N> {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &bool) -> Self {
        M([*one; N])
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> bool {
        self.0[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &bool) {
        self.0[i] = *one;
    }
}

/// A per-trajectory value of another type (`Num::Each`) in N lanes.
impl<X: Copy, const N: usize> Lanes<X> for [X; N] {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &X) -> Self {
        [*one; N]
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> X {
        self[i]
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &X) {
        self[i] = *one;
    }
}

/// A fixed array of lane values (a filter's coefficients).
impl<R: Real, const N: usize, const K: usize> Lanes<[R; K]> for [L<R, N>; K] {
    const LANES: usize = N;
    #[inline(always)]
    fn splat(one: &[R; K]) -> Self {
        one.map(|x| L([x; N]))
    }
    #[inline(always)]
    fn lane(&self, i: usize) -> [R; K] {
        self.map(|x| x.0[i])
    }
    #[inline(always)]
    fn set_lane(&mut self, i: usize, one: &[R; K]) {
        for (x, v) in self.iter_mut().zip(one) {
            x.0[i] = *v;
        }
    }
}

/// A planar vector of `N` lanes.
pub type V2<R, const N: usize> = crate::model::real::V2<L<R, N>>;

#[cfg(test)]
mod ops {
    use super::*;
    use crate::model::real::{fast_atan2, wrap_pi};

    #[test]
    fn lane_operations_equal_the_scalar_ones_bit_for_bit() {
        let xs: [f32; 8] = [-7.0, -3.2, -0.0, 0.0, 1e-20, 0.7, 3.3, 12.5];
        let ys: [f32; 8] = [0.1, -2.0, 0.0, -0.0, 5.0, -0.3, 3.3, -1e-12];
        let (x, y) = (L(xs), L(ys));
        let a = fast_atan2(y, x);
        let w = wrap_pi(x);
        let (s, c) = Num::sin_cos(x);
        for i in 0..8 {
            assert_eq!(a.0[i].to_bits(), fast_atan2(ys[i], xs[i]).to_bits(), "{i}");
            assert_eq!(w.0[i].to_bits(), wrap_pi(xs[i]).to_bits(), "{i}");
            let (si, ci) = Num::sin_cos(xs[i]);
            assert_eq!(
                (s.0[i].to_bits(), c.0[i].to_bits()),
                (si.to_bits(), ci.to_bits())
            );
        }
    }
}

#[cfg(test)]
mod tests;
