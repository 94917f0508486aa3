//! Four f64 lanes: the trait the four-lane kernels are written against, and its `wide`
//! implementation (the build's baseline instruction set).

use crate::dem::lanes::{LaneMath, V};
use wide::{f64x4, CmpGe};

/// Four f64 lanes with the operations of [`LaneMath`] and the lane-mask operations an
/// eight-lane pack made of two of them ([`super::Two`]) needs.
pub trait Pack4: LaneMath + Send + Sync {
    /// All lanes zero.
    const ZERO: Self;
    /// All lanes one.
    const ONE: Self;
    /// The lanes of `a`.
    fn new(a: [f64; 4]) -> Self;
    /// The lanes as an array.
    fn to_array(self) -> [f64; 4];
    /// Lanes where `!(self >= o)` (set where either is NaN).
    fn nge(self, o: Self) -> Self::Mask;
    /// Lanes set in either mask.
    fn mask_or(a: Self::Mask, b: Self::Mask) -> Self::Mask;
    /// Lanes not set.
    fn mask_not(a: Self::Mask) -> Self::Mask;
    /// Bit `k` set where lane `k` is set.
    fn mask_bits(a: Self::Mask) -> u8;
}

impl Pack4 for f64x4 {
    const ZERO: f64x4 = f64x4::ZERO;
    const ONE: f64x4 = f64x4::ONE;
    #[inline(always)]
    fn new(a: [f64; 4]) -> f64x4 {
        f64x4::new(a)
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        f64x4::to_array(self)
    }
    #[inline(always)]
    fn nge(self, o: f64x4) -> f64x4 {
        !self.cmp_ge(o)
    }
    #[inline(always)]
    fn mask_or(a: f64x4, b: f64x4) -> f64x4 {
        a | b
    }
    #[inline(always)]
    fn mask_not(a: f64x4) -> f64x4 {
        !a
    }
    #[inline(always)]
    fn mask_bits(a: f64x4) -> u8 {
        a.move_mask() as u8
    }
}

/// The lanes of each component (`[component][lane]`).
#[inline(always)]
pub fn to_arrays4<P: Pack4>(v: &V<P>) -> [[f64; 4]; 3] {
    [v.0[0].to_array(), v.0[1].to_array(), v.0[2].to_array()]
}

/// Loads a 3-vector of four lanes (`[component][lane]`).
#[inline(always)]
pub fn load_v4<P: Pack4>(a: &[[f64; 4]; 3]) -> V<P> {
    V([P::new(a[0]), P::new(a[1]), P::new(a[2])])
}
