//! The element type every stage of the step is written over.
//!
//! A stage is written once, generic over [`Num`]: either a scalar real (f32
//! or f64, one trajectory, its condition a `bool`) or a lane vector
//! [`L`](crate::model::lanes::L) of N of them (N trajectories side by side,
//! the condition a lane mask [`M`](crate::model::lanes::M)). Branches that
//! depend on the trajectory are written as [`Num::select`] on a mask, both
//! sides computed, so that the scalar engine (the body at the scalar type)
//! and the lane engine (the body at the lane type) give each trajectory the
//! same bits. What stays per trajectory in any other type (a step count, a
//! segment index, an outcome) is a [`Num::Each`]: the value itself for a
//! scalar, an array of N for lanes.
//!
//! [`Lanes`] moves a whole structure between the two: a struct of N lanes is
//! written from one trajectory's struct and read back lane by lane. Every
//! state struct is declared once with [`lanes!`], which writes the struct
//! at any element type and its conversions from the one field list.

use crate::model::real::Real;
use crate::model::wind::philox;
use std::fmt::Debug;
use std::ops::{Add, BitAnd, BitOr, Div, Mul, Neg, Not, Sub};

/// A per-trajectory condition: `bool`, or one per lane.
pub trait Mask:
    Copy
    + Debug
    + PartialEq
    + BitAnd<Output = Self>
    + BitOr<Output = Self>
    + Not<Output = Self>
    + Send
    + Sync
    + 'static
{
    fn splat(b: bool) -> Self;
    /// Whether any trajectory's condition holds.
    fn any(self) -> bool;
    /// Trajectory `i`'s condition.
    fn lane(&self, i: usize) -> bool;
    fn set_lane(&mut self, i: usize, b: bool);
    /// `a` where `m` holds, else `b`.
    fn select(m: Self, a: Self, b: Self) -> Self;
}

impl Mask for bool {
    #[inline(always)]
    fn splat(b: bool) -> Self {
        b
    }
    #[inline(always)]
    fn any(self) -> bool {
        self
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> bool {
        *self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, b: bool) {
        *self = b;
    }
    #[inline(always)]
    fn select(m: Self, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
}

/// The values of one quantity of the trajectories a stage works on.
pub trait Num:
    Copy
    + Debug
    + Default
    + PartialEq
    + Add<Output = Self>
    + Sub<Output = Self>
    + Mul<Output = Self>
    + Div<Output = Self>
    + Neg<Output = Self>
    + Send
    + Sync
    + 'static
{
    /// The working precision of one trajectory's value.
    type R: Real;
    type Mask: Mask;
    /// A per-trajectory value of another type: `X` itself, or `[X; N]`.
    type Each<X: Copy + Debug + PartialEq + Send + Sync + 'static>: Copy
        + Debug
        + PartialEq
        + Send
        + Sync
        + 'static;
    /// Trajectories side by side (1 for a scalar).
    const LANES: usize;

    fn splat(x: Self::R) -> Self;
    /// The constant `x`, rounded once to the precision (as `Real::c`).
    #[inline(always)]
    fn c(x: f64) -> Self {
        Self::splat(<Self::R as Real>::c(x))
    }
    #[inline(always)]
    fn zero() -> Self {
        Self::splat(<Self::R as num_traits::Zero>::zero())
    }
    #[inline(always)]
    fn one() -> Self {
        Self::splat(<Self::R as num_traits::One>::one())
    }
    #[inline(always)]
    fn pi() -> Self {
        Self::splat(<Self::R as num_traits::FloatConst>::PI())
    }
    #[inline(always)]
    fn frac_pi_2() -> Self {
        Self::splat(<Self::R as num_traits::FloatConst>::FRAC_PI_2())
    }
    /// The largest finite value.
    #[inline(always)]
    fn max_value() -> Self {
        Self::splat(<Self::R as num_traits::Float>::max_value())
    }
    /// Trajectory `i`'s value.
    fn lane(&self, i: usize) -> Self::R;
    fn set_lane(&mut self, i: usize, x: Self::R);
    /// Values from a function of the trajectory's place.
    fn from_fn(f: impl FnMut(usize) -> Self::R) -> Self;
    /// A scalar function applied to each trajectory's value.
    fn map(self, f: impl Fn(Self::R) -> Self::R) -> Self;
    fn sqrt(self) -> Self;
    fn abs(self) -> Self;
    fn max(self, o: Self) -> Self;
    fn min(self, o: Self) -> Self;
    /// `Real::floor_fast`.
    fn floor_fast(self) -> Self;
    /// `Real::sin_cos_fast` (the model's own polynomials in f32).
    fn sin_cos(self) -> (Self, Self);
    /// A table coordinate `self` (non-negative, below 2^22) split into its
    /// cell, `floor` capped at `top`, as an index and as a value (the
    /// lookup's cell and fraction).
    fn cell(self, top: i32) -> (Self::Each<usize>, Self);
    fn lt(self, o: Self) -> Self::Mask;
    fn gt(self, o: Self) -> Self::Mask;
    fn le(self, o: Self) -> Self::Mask;
    fn ge(self, o: Self) -> Self::Mask;
    fn ne(self, o: Self) -> Self::Mask;
    fn is_finite(self) -> Self::Mask;
    /// `a` where `m` holds, else `b`.
    fn select(m: Self::Mask, a: Self, b: Self) -> Self;
    /// A condition from a function of the trajectory's place.
    fn mask_from_fn(f: impl FnMut(usize) -> bool) -> Self::Mask;

    /// The four Philox words of (trajectory `id`, `stream`, step `k`) of
    /// each trajectory (`philox::draw`, the lanes side by side).
    fn draw(
        key: [u32; 2],
        id: Self::Each<u32>,
        stream: u32,
        k: Self::Each<u32>,
    ) -> [Self::Each<u32>; 4];
    /// `philox::normal_pair` of each trajectory's words.
    fn normal_pair(a: Self::Each<u32>, b: Self::Each<u32>) -> (Self, Self);
    /// `philox::uniform01` of each trajectory's word, in the precision.
    fn uniform01(x: Self::Each<u32>) -> Self;

    /// Every trajectory `x`.
    fn each<X: Copy + Debug + PartialEq + Send + Sync + 'static>(x: X) -> Self::Each<X>;
    /// Trajectory `i`'s value of `e`.
    fn get<X: Copy + Debug + PartialEq + Send + Sync + 'static>(e: &Self::Each<X>, i: usize) -> X;
    fn get_mut<X: Copy + Debug + PartialEq + Send + Sync + 'static>(
        e: &mut Self::Each<X>,
        i: usize,
    ) -> &mut X;
}

impl<R: Real> Num for R {
    type R = R;
    type Mask = bool;
    type Each<X: Copy + Debug + PartialEq + Send + Sync + 'static> = X;
    const LANES: usize = 1;

    #[inline(always)]
    fn splat(x: R) -> Self {
        x
    }
    #[inline(always)]
    fn lane(&self, _: usize) -> R {
        *self
    }
    #[inline(always)]
    fn set_lane(&mut self, _: usize, x: R) {
        *self = x;
    }
    #[inline(always)]
    fn from_fn(mut f: impl FnMut(usize) -> R) -> Self {
        f(0)
    }
    #[inline(always)]
    fn map(self, f: impl Fn(R) -> R) -> Self {
        f(self)
    }
    #[inline(always)]
    fn sqrt(self) -> Self {
        num_traits::Float::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> Self {
        num_traits::Float::abs(self)
    }
    #[inline(always)]
    fn max(self, o: Self) -> Self {
        num_traits::Float::max(self, o)
    }
    #[inline(always)]
    fn min(self, o: Self) -> Self {
        num_traits::Float::min(self, o)
    }
    #[inline(always)]
    fn floor_fast(self) -> Self {
        Real::floor_fast(self)
    }
    #[inline(always)]
    fn sin_cos(self) -> (Self, Self) {
        self.sin_cos_fast()
    }
    #[inline(always)]
    fn cell(self, top: i32) -> (usize, Self) {
        let i = self.floor_i32().min(top);
        (i as usize, R::from_i32(i))
    }
    #[inline(always)]
    fn lt(self, o: Self) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: Self) -> bool {
        self > o
    }
    #[inline(always)]
    fn le(self, o: Self) -> bool {
        self <= o
    }
    #[inline(always)]
    fn ge(self, o: Self) -> bool {
        self >= o
    }
    #[inline(always)]
    fn ne(self, o: Self) -> bool {
        self != o
    }
    #[inline(always)]
    fn is_finite(self) -> bool {
        num_traits::Float::is_finite(self)
    }
    #[inline(always)]
    fn select(m: bool, a: Self, b: Self) -> Self {
        if m {
            a
        } else {
            b
        }
    }
    #[inline(always)]
    fn mask_from_fn(mut f: impl FnMut(usize) -> bool) -> bool {
        f(0)
    }
    #[inline(always)]
    fn draw(key: [u32; 2], id: u32, stream: u32, k: u32) -> [u32; 4] {
        philox::draw(key, id, stream, k)
    }
    #[inline(always)]
    fn normal_pair(a: u32, b: u32) -> (R, R) {
        philox::normal_pair(a, b)
    }
    #[inline(always)]
    fn uniform01(x: u32) -> R {
        <R as Real>::c(philox::uniform01(x))
    }
    #[inline(always)]
    fn each<X: Copy + Debug + PartialEq + Send + Sync + 'static>(x: X) -> X {
        x
    }
    #[inline(always)]
    fn get<X: Copy + Debug + PartialEq + Send + Sync + 'static>(e: &X, _: usize) -> X {
        *e
    }
    #[inline(always)]
    fn get_mut<X: Copy + Debug + PartialEq + Send + Sync + 'static>(e: &mut X, _: usize) -> &mut X {
        e
    }
}

/// A structure of N trajectories' values (`Self`) against the same
/// structure of one (`S`): written from one trajectory, read back lane by
/// lane. [`lanes!`] writes it for a declared struct from its field list, so
/// a field cannot be left out.
pub trait Lanes<S>: Sized {
    const LANES: usize;
    /// Every lane `one`.
    fn splat(one: &S) -> Self;
    /// Lane `i`.
    fn lane(&self, i: usize) -> S;
    /// Lane `i` becomes `one`.
    fn set_lane(&mut self, i: usize, one: &S);
    /// Lanes from a function of the lane's place.
    #[inline(always)]
    fn from_lanes(mut f: impl FnMut(usize) -> S) -> Self {
        let mut out = Self::splat(&f(0));
        for i in 1..Self::LANES {
            out.set_lane(i, &f(i));
        }
        out
    }
}

/// A value the run shares (a mode): the same in every lane.
macro_rules! uniform_lanes {
    ($($t:ty),*) => {$(
        impl $crate::model::num::Lanes<$t> for $t {
            const LANES: usize = 1;
            #[inline(always)]
            fn splat(one: &$t) -> Self {
                *one
            }
            #[inline(always)]
            fn lane(&self, _: usize) -> $t {
                *self
            }
            #[inline(always)]
            fn set_lane(&mut self, _: usize, one: &$t) {
                *self = *one;
            }
        }
    )*};
}
pub(crate) use uniform_lanes;

/// Declares a struct generic over its element type `T: Num` and writes,
/// from the one field list, its [`Lanes`] conversion between N lanes
/// (`T = L<R, N>`) and one trajectory (`T = R`). Each field's type is
/// written in `T` (`T`, `V2<T>`, `T::Mask`, `T::Each<u32>`, `[T; 4]`, or
/// another struct declared here).
macro_rules! lanes {
    (
        $(#[$meta:meta])*
        $vis:vis struct $name:ident<T: Num> {
            $(
                $(#[$fmeta:meta])*
                $fvis:vis $field:ident : $ty:ty
            ),* $(,)?
        }
    ) => {
        $(#[$meta])*
        $vis struct $name<T: $crate::model::num::Num> {
            $(
                $(#[$fmeta])*
                $fvis $field: $ty,
            )*
        }

        impl<R: $crate::model::real::Real, const N: usize>
            $crate::model::num::Lanes<$name<R>> for $name<$crate::model::lanes::L<R, N>>
        {
            const LANES: usize = N;
            #[inline(always)]
            fn splat(one: &$name<R>) -> Self {
                Self {
                    $($field: $crate::model::num::Lanes::splat(&one.$field),)*
                }
            }
            #[inline(always)]
            fn lane(&self, i: usize) -> $name<R> {
                $name {
                    $($field: $crate::model::num::Lanes::lane(&self.$field, i),)*
                }
            }
            #[inline(always)]
            fn set_lane(&mut self, i: usize, one: &$name<R>) {
                $($crate::model::num::Lanes::set_lane(&mut self.$field, i, &one.$field);)*
            }
        }
    };
}
pub(crate) use lanes;
