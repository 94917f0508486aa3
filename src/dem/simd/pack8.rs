//! Eight f64 lanes: the trait the eight-lane kernels (the bonds and the contacts riding on
//! them) are written against, with the 3-vector loads and stores they use, and [`Two`], a pack
//! of two four-lane packs.

use super::Pack4;
use crate::dem::lanes::{LaneMath, Lanes, V};
use nalgebra::Vector3;
use std::ops::{Add, Div, Mul, Sub};

/// Lanes in a pack.
pub const WIDTH: usize = 8;

/// The indices of the items in each lane, checked once against the length of the arrays that
/// are gathered with them.
#[derive(Clone, Copy)]
pub struct Idx {
    pub(in crate::dem::simd) lanes: [u32; WIDTH],
    pub(in crate::dem::simd) end: usize,
}

impl Idx {
    /// `lanes`, to gather from arrays of `len` items.
    ///
    /// # Panics
    /// When an index is not below `len`, or `len` exceeds `i32::MAX / 3` (the gather's
    /// 32-bit offsets).
    #[inline(always)]
    pub fn new(lanes: [u32; WIDTH], len: usize) -> Idx {
        let max = lanes.iter().copied().max().unwrap_or(0) as usize;
        assert!(max < len && len <= (i32::MAX / 3) as usize);
        Idx {
            lanes,
            end: max + 1,
        }
    }
}

/// A mask of eight lanes of the pack `P`.
pub trait Mask8<P>: Copy {
    /// `t` where the mask is set, `f` elsewhere.
    fn blend(self, t: P, f: P) -> P;
    /// Lanes set in both masks.
    fn and(self, o: Self) -> Self;
    /// Lanes set in either mask.
    fn or(self, o: Self) -> Self;
    /// Lanes not set.
    fn not(self) -> Self;
    /// Bit `k` set where lane `k` is set.
    fn bits(self) -> u8;
}

/// Eight f64 lanes with IEEE arithmetic per lane.
pub trait Pack8: LaneMath<Mask = <Self as Pack8>::M> + Send + Sync {
    /// Its lane mask.
    type M: Mask8<Self>;
    /// All lanes zero.
    const ZERO: Self;
    /// All lanes one.
    const ONE: Self;
    /// The lanes of `a`.
    fn new(a: [f64; WIDTH]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; WIDTH];
    /// Lanes where `self > o` (false where either is NaN).
    fn cmp_gt(self, o: Self) -> Self::M;
    /// Lanes where `self < o` (false where either is NaN).
    fn cmp_lt(self, o: Self) -> Self::M;
    /// Lanes where `self == o` (false where either is NaN).
    fn cmp_eq(self, o: Self) -> Self::M;
    /// Lanes where `!(self >= o)` (set where either is NaN).
    fn cmp_nge(self, o: Self) -> Self::M;
    /// `x[idx[k]]` in lane `k`.
    ///
    /// # Panics
    /// When an index is out of bounds.
    fn gather(x: &[f64], idx: &Idx) -> Self;
    /// Component `c` (0, 1, 2) of `x[idx[k]]` in lane `k`.
    ///
    /// # Panics
    /// When an index is out of bounds.
    fn gather_component(x: &[Vector3<f64>], idx: &Idx, c: usize) -> Self;
}

/// Eight lanes as two four-lane packs (lanes 0-3, 4-7).
#[derive(Clone, Copy)]
pub struct Two<P>(pub [P; 2]);

/// The mask of [`Two`].
#[derive(Clone, Copy)]
pub struct TwoMask<M>([M; 2]);

macro_rules! two_binary {
    ($tr:ident, $f:ident) => {
        impl<P: Pack4> $tr for Two<P> {
            type Output = Two<P>;
            #[inline(always)]
            fn $f(self, o: Two<P>) -> Two<P> {
                Two([$tr::$f(self.0[0], o.0[0]), $tr::$f(self.0[1], o.0[1])])
            }
        }
    };
}
two_binary!(Add, add);
two_binary!(Sub, sub);
two_binary!(Mul, mul);
two_binary!(Div, div);

impl<P: Pack4> Lanes for Two<P> {
    #[inline(always)]
    fn neg(self) -> Two<P> {
        Two([self.0[0].neg(), self.0[1].neg()])
    }
}

impl<P: Pack4> LaneMath for Two<P> {
    type Mask = TwoMask<P::Mask>;
    #[inline(always)]
    fn splat(x: f64) -> Two<P> {
        Two([P::splat(x); 2])
    }
    #[inline(always)]
    fn sqrt(self) -> Two<P> {
        Two([self.0[0].sqrt(), self.0[1].sqrt()])
    }
    #[inline(always)]
    fn abs(self) -> Two<P> {
        Two([self.0[0].abs(), self.0[1].abs()])
    }
    #[inline(always)]
    fn lt(self, o: Two<P>) -> Self::Mask {
        TwoMask([self.0[0].lt(o.0[0]), self.0[1].lt(o.0[1])])
    }
    #[inline(always)]
    fn gt(self, o: Two<P>) -> Self::Mask {
        TwoMask([self.0[0].gt(o.0[0]), self.0[1].gt(o.0[1])])
    }
    #[inline(always)]
    fn eq(self, o: Two<P>) -> Self::Mask {
        TwoMask([self.0[0].eq(o.0[0]), self.0[1].eq(o.0[1])])
    }
    #[inline(always)]
    fn both(a: Self::Mask, b: Self::Mask) -> Self::Mask {
        TwoMask([P::both(a.0[0], b.0[0]), P::both(a.0[1], b.0[1])])
    }
    #[inline(always)]
    fn any(m: Self::Mask) -> bool {
        P::any(m.0[0]) || P::any(m.0[1])
    }
    #[inline(always)]
    fn select(m: Self::Mask, t: Two<P>, f: Two<P>) -> Two<P> {
        Two([
            P::select(m.0[0], t.0[0], f.0[0]),
            P::select(m.0[1], t.0[1], f.0[1]),
        ])
    }
}

impl<P: Pack4> Mask8<Two<P>> for TwoMask<P::Mask> {
    #[inline(always)]
    fn blend(self, t: Two<P>, f: Two<P>) -> Two<P> {
        Two::<P>::select(self, t, f)
    }
    #[inline(always)]
    fn and(self, o: Self) -> Self {
        Two::<P>::both(self, o)
    }
    #[inline(always)]
    fn or(self, o: Self) -> Self {
        TwoMask([P::mask_or(self.0[0], o.0[0]), P::mask_or(self.0[1], o.0[1])])
    }
    #[inline(always)]
    fn not(self) -> Self {
        TwoMask([P::mask_not(self.0[0]), P::mask_not(self.0[1])])
    }
    #[inline(always)]
    fn bits(self) -> u8 {
        P::mask_bits(self.0[0]) | (P::mask_bits(self.0[1]) << 4)
    }
}

impl<P: Pack4> Pack8 for Two<P> {
    type M = TwoMask<P::Mask>;
    const ZERO: Two<P> = Two([P::ZERO; 2]);
    const ONE: Two<P> = Two([P::ONE; 2]);
    #[inline(always)]
    fn new(a: [f64; WIDTH]) -> Two<P> {
        Two([
            P::new([a[0], a[1], a[2], a[3]]),
            P::new([a[4], a[5], a[6], a[7]]),
        ])
    }
    #[inline(always)]
    fn to_array(self) -> [f64; WIDTH] {
        let (a, b) = (self.0[0].to_array(), self.0[1].to_array());
        [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
    }
    #[inline(always)]
    fn cmp_gt(self, o: Two<P>) -> Self::M {
        self.gt(o)
    }
    #[inline(always)]
    fn cmp_lt(self, o: Two<P>) -> Self::M {
        self.lt(o)
    }
    #[inline(always)]
    fn cmp_eq(self, o: Two<P>) -> Self::M {
        self.eq(o)
    }
    #[inline(always)]
    fn cmp_nge(self, o: Two<P>) -> Self::M {
        TwoMask([self.0[0].nge(o.0[0]), self.0[1].nge(o.0[1])])
    }
    #[inline(always)]
    fn gather(x: &[f64], idx: &Idx) -> Two<P> {
        assert!(idx.end <= x.len());
        Self::new(std::array::from_fn(|k| x[idx.lanes[k] as usize]))
    }
    #[inline(always)]
    fn gather_component(x: &[Vector3<f64>], idx: &Idx, c: usize) -> Two<P> {
        assert!(idx.end <= x.len());
        Self::new(std::array::from_fn(|k| x[idx.lanes[k] as usize][c]))
    }
}

/// `x[idx[k]]` of 3-vectors in lane `k`.
///
/// # Panics
/// When an index is out of bounds.
#[inline(always)]
pub fn gather_v<P: Pack8>(x: &[Vector3<f64>], idx: &Idx) -> V<P> {
    V([
        P::gather_component(x, idx, 0),
        P::gather_component(x, idx, 1),
        P::gather_component(x, idx, 2),
    ])
}

/// The lanes of each component (`[component][lane]`).
#[inline(always)]
pub fn to_arrays<P: Pack8>(v: &V<P>) -> [[f64; WIDTH]; 3] {
    [v.0[0].to_array(), v.0[1].to_array(), v.0[2].to_array()]
}

/// Loads [`WIDTH`] lanes.
#[inline(always)]
pub fn load<P: Pack8>(a: &[f64; WIDTH]) -> P {
    P::new(*a)
}

/// Loads a 3-vector of [`WIDTH`] lanes (`[component][lane]`).
#[inline(always)]
pub fn load_v<P: Pack8>(a: &[[f64; WIDTH]; 3]) -> V<P> {
    V([load(&a[0]), load(&a[1]), load(&a[2])])
}

/// Stores the lanes of `v` where `mask` is set, keeps the others.
#[inline(always)]
pub fn store_v<P: Pack8>(a: &mut [[f64; WIDTH]; 3], v: &V<P>, mask: P::M) {
    for (a, &x) in a.iter_mut().zip(&v.0) {
        *a = mask.blend(x, load(a)).to_array();
    }
}

/// `t` where the mask is set, `f` elsewhere.
#[inline(always)]
pub fn select<P: Pack8>(m: P::M, t: &V<P>, f: &V<P>) -> V<P> {
    V([
        m.blend(t.0[0], f.0[0]),
        m.blend(t.0[1], f.0[1]),
        m.blend(t.0[2], f.0[2]),
    ])
}
