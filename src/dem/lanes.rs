//! Three-vectors on packs of f64 lanes ([`Lanes`]: the four-lane packs of the contacts in
//! `contact::touching`, the eight-lane packs of the bonds in
//! `bond::gran_lanes`, see [`crate::dem::simd`]): each operation in the order nalgebra does it on one `Vector3<f64>`, so
//! a lane gets the numbers of the one-item code to the last bit (IEEE add, mul, div, sqrt per
//! lane; no FMA).
//!
//! Hand-written: `std::simd` is not stable, and `wide`'s `f64x4` gives the vector instructions
//! without relying on the auto-vectoriser. Its negation is `0 - x`, which turns -0 into +0, so
//! [`neg`] flips the sign bit instead.

use std::ops::{Add, Mul, Sub};
use wide::f64x4 as F;

/// A pack of f64 lanes with IEEE arithmetic per lane (the packs of [`crate::dem::simd`]).
pub trait Lanes: Copy + Add<Output = Self> + Sub<Output = Self> + Mul<Output = Self> {
    /// `-x` per lane, exact (sign bit flipped).
    fn neg(self) -> Self;
}

impl Lanes for F {
    #[inline(always)]
    fn neg(self) -> F {
        // `wide`'s `0 - x` would turn -0 into +0.
        self ^ F::splat(-0.0)
    }
}

/// A 3-vector on a pack of lanes (four by default): components x, y, z.
#[derive(Clone, Copy)]
pub struct V<L = F>(pub [L; 3]);

/// `-x`, exact (sign bit flipped).
#[inline(always)]
pub fn neg<L: Lanes>(x: L) -> L {
    x.neg()
}

/// `a + b`.
#[inline(always)]
pub fn add<L: Lanes>(a: &V<L>, b: &V<L>) -> V<L> {
    V([a.0[0] + b.0[0], a.0[1] + b.0[1], a.0[2] + b.0[2]])
}

/// `a - b`.
#[inline(always)]
pub fn sub<L: Lanes>(a: &V<L>, b: &V<L>) -> V<L> {
    V([a.0[0] - b.0[0], a.0[1] - b.0[1], a.0[2] - b.0[2]])
}

/// `s v`.
#[inline(always)]
pub fn scale<L: Lanes>(s: L, v: &V<L>) -> V<L> {
    V([s * v.0[0], s * v.0[1], s * v.0[2]])
}

/// `v s`, as nalgebra's `v * s`.
#[inline(always)]
pub fn times<L: Lanes>(v: &V<L>, s: L) -> V<L> {
    V([v.0[0] * s, v.0[1] * s, v.0[2] * s])
}

/// `a . b` in nalgebra's order: `(a.x b.x + a.y b.y) + a.z b.z`.
#[inline(always)]
pub fn dot<L: Lanes>(a: &V<L>, b: &V<L>) -> L {
    a.0[0] * b.0[0] + a.0[1] * b.0[1] + a.0[2] * b.0[2]
}

/// `a x b`, as nalgebra.
#[inline(always)]
pub fn cross<L: Lanes>(a: &V<L>, b: &V<L>) -> V<L> {
    V([
        a.0[1] * b.0[2] - a.0[2] * b.0[1],
        a.0[2] * b.0[0] - a.0[0] * b.0[2],
        a.0[0] * b.0[1] - a.0[1] * b.0[0],
    ])
}

/// The rest of what the contact law needs of a lane pack: square root, absolute value, division,
/// comparisons giving a lane mask, and selection by a mask (all exact per lane).
pub trait LaneMath: Lanes + std::ops::Div<Output = Self> {
    /// A lane mask.
    type Mask: Copy;
    /// `x` in every lane.
    fn splat(x: f64) -> Self;
    /// Square root per lane.
    fn sqrt(self) -> Self;
    /// Absolute value per lane.
    fn abs(self) -> Self;
    /// Lanes where `self < o`.
    fn lt(self, o: Self) -> Self::Mask;
    /// Lanes where `self > o`.
    fn gt(self, o: Self) -> Self::Mask;
    /// Lanes where `self == o`.
    fn eq(self, o: Self) -> Self::Mask;
    /// Lanes set in both masks.
    fn both(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// True when some lane of the mask is set.
    fn any(m: Self::Mask) -> bool;
    /// `t` where the mask is set, `f` elsewhere.
    fn select(m: Self::Mask, t: Self, f: Self) -> Self;
}

impl LaneMath for F {
    type Mask = F;
    #[inline(always)]
    fn splat(x: f64) -> F {
        F::splat(x)
    }
    #[inline(always)]
    fn sqrt(self) -> F {
        F::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> F {
        F::abs(self)
    }
    #[inline(always)]
    fn lt(self, o: F) -> F {
        wide::CmpLt::cmp_lt(self, o)
    }
    #[inline(always)]
    fn gt(self, o: F) -> F {
        wide::CmpGt::cmp_gt(self, o)
    }
    #[inline(always)]
    fn eq(self, o: F) -> F {
        wide::CmpEq::cmp_eq(self, o)
    }
    #[inline(always)]
    fn both(a: F, b: F) -> F {
        a & b
    }
    #[inline(always)]
    fn any(m: F) -> bool {
        m.move_mask() != 0
    }
    #[inline(always)]
    fn select(m: F, t: F, f: F) -> F {
        m.blend(t, f)
    }
}

/// One lane: the one-item code of a kernel written for any pack.
impl Lanes for f64 {
    #[inline(always)]
    fn neg(self) -> f64 {
        -self
    }
}

impl LaneMath for f64 {
    type Mask = bool;
    #[inline(always)]
    fn splat(x: f64) -> f64 {
        x
    }
    #[inline(always)]
    fn sqrt(self) -> f64 {
        f64::sqrt(self)
    }
    #[inline(always)]
    fn abs(self) -> f64 {
        f64::abs(self)
    }
    #[inline(always)]
    fn lt(self, o: f64) -> bool {
        self < o
    }
    #[inline(always)]
    fn gt(self, o: f64) -> bool {
        self > o
    }
    #[inline(always)]
    fn eq(self, o: f64) -> bool {
        self == o
    }
    #[inline(always)]
    fn both(a: bool, b: bool) -> bool {
        a && b
    }
    #[inline(always)]
    fn any(m: bool) -> bool {
        m
    }
    #[inline(always)]
    fn select(m: bool, t: f64, f: f64) -> f64 {
        if m {
            t
        } else {
            f
        }
    }
}

/// `t` where the mask is set, `f` elsewhere, per component.
#[inline(always)]
pub fn select_v<L: LaneMath>(m: L::Mask, t: &V<L>, f: &V<L>) -> V<L> {
    V([
        L::select(m, t.0[0], f.0[0]),
        L::select(m, t.0[1], f.0[1]),
        L::select(m, t.0[2], f.0[2]),
    ])
}

/// `V([e(0), e(1), e(2)])` with the component index bound to `$c` in `$e`, written out without
/// a closure (a closure would be compiled apart from the kernel's instruction set, see
/// [`crate::dem::simd`]).
macro_rules! each3 {
    ($c:ident => $e:expr) => {{
        let x = {
            let $c = 0;
            $e
        };
        let y = {
            let $c = 1;
            $e
        };
        let z = {
            let $c = 2;
            $e
        };
        $crate::dem::lanes::V([x, y, z])
    }};
}
pub(crate) use each3;
