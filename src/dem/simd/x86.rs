//! The x86-64 packs: four lanes in a `ymm` register ([`Avx2F4`], AVX2) and eight in a `zmm`
//! register ([`Avx512F8`], AVX-512F, with `k` masks and the hardware gather).
//!
//! Their methods are `unsafe` inside only because the intrinsics need the CPU feature. They
//! are compiled without it and inlined (`inline(always)`) into the kernels' entry points,
//! which carry `#[target_feature]` and are called only when [`super::level`] found the
//! feature on the CPU; the blocks that read memory say why they stay in bounds.
#![allow(unused_unsafe, clippy::undocumented_unsafe_blocks)]

use super::pack8::{Idx, Mask8, Pack8, WIDTH};
use super::Pack4;
use crate::dem::lanes::{LaneMath, Lanes};
use std::arch::x86_64::*;
use std::ops::{Add, Div, Mul, Sub};

/// Four f64 lanes in one `ymm` register (AVX).
#[derive(Clone, Copy)]
pub struct Avx2F4(__m256d);

macro_rules! binary {
    ($t:ident, $tr:ident, $f:ident, $op:ident) => {
        impl $tr for $t {
            type Output = $t;
            #[inline(always)]
            fn $f(self, o: $t) -> $t {
                $t(unsafe { $op(self.0, o.0) })
            }
        }
    };
}
binary!(Avx2F4, Add, add, _mm256_add_pd);
binary!(Avx2F4, Sub, sub, _mm256_sub_pd);
binary!(Avx2F4, Mul, mul, _mm256_mul_pd);
binary!(Avx2F4, Div, div, _mm256_div_pd);

impl Lanes for Avx2F4 {
    #[inline(always)]
    fn neg(self) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_xor_pd(self.0, _mm256_set1_pd(-0.0)) })
    }
}

impl LaneMath for Avx2F4 {
    /// All bits set in the lanes that are set.
    type Mask = Avx2F4;
    #[inline(always)]
    fn splat(x: f64) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_set1_pd(x) })
    }
    #[inline(always)]
    fn sqrt(self) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_andnot_pd(_mm256_set1_pd(-0.0), self.0) })
    }
    #[inline(always)]
    fn lt(self, o: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_cmp_pd::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gt(self, o: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_cmp_pd::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn eq(self, o: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_cmp_pd::<_CMP_EQ_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn both(a: Avx2F4, b: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_and_pd(a.0, b.0) })
    }
    #[inline(always)]
    fn any(m: Avx2F4) -> bool {
        unsafe { _mm256_movemask_pd(m.0) != 0 }
    }
    #[inline(always)]
    fn select(m: Avx2F4, t: Avx2F4, f: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_blendv_pd(f.0, t.0, m.0) })
    }
}

impl Pack4 for Avx2F4 {
    const ZERO: Avx2F4 = Avx2F4(unsafe { std::mem::transmute::<[f64; 4], __m256d>([0.0; 4]) });
    const ONE: Avx2F4 = Avx2F4(unsafe { std::mem::transmute::<[f64; 4], __m256d>([1.0; 4]) });
    #[inline(always)]
    fn new(a: [f64; 4]) -> Avx2F4 {
        // SAFETY: `a` holds four f64s; the load is unaligned.
        Avx2F4(unsafe { _mm256_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; 4] {
        let mut a = [0.0; 4];
        // SAFETY: `a` has room for four f64s; the store is unaligned.
        unsafe { _mm256_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn nge(self, o: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_cmp_pd::<_CMP_NGE_UQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn mask_or(a: Avx2F4, b: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_or_pd(a.0, b.0) })
    }
    #[inline(always)]
    fn mask_not(a: Avx2F4) -> Avx2F4 {
        Avx2F4(unsafe { _mm256_xor_pd(a.0, _mm256_castsi256_pd(_mm256_set1_epi64x(-1))) })
    }
    #[inline(always)]
    fn mask_bits(a: Avx2F4) -> u8 {
        unsafe { _mm256_movemask_pd(a.0) as u8 }
    }
}

/// Eight f64 lanes in one `zmm` register (AVX-512F).
#[derive(Clone, Copy)]
pub struct Avx512F8(__m512d);

/// A lane mask of [`Avx512F8`] (a `k` register).
#[derive(Clone, Copy)]
pub struct KMask(__mmask8);

binary!(Avx512F8, Add, add, _mm512_add_pd);
binary!(Avx512F8, Sub, sub, _mm512_sub_pd);
binary!(Avx512F8, Mul, mul, _mm512_mul_pd);
binary!(Avx512F8, Div, div, _mm512_div_pd);

impl Lanes for Avx512F8 {
    #[inline(always)]
    fn neg(self) -> Avx512F8 {
        Avx512F8(unsafe {
            _mm512_castsi512_pd(_mm512_xor_si512(
                _mm512_castpd_si512(self.0),
                _mm512_set1_epi64(i64::MIN),
            ))
        })
    }
}

impl LaneMath for Avx512F8 {
    type Mask = KMask;
    #[inline(always)]
    fn splat(x: f64) -> Avx512F8 {
        Avx512F8(unsafe { _mm512_set1_pd(x) })
    }
    #[inline(always)]
    fn sqrt(self) -> Avx512F8 {
        Avx512F8(unsafe { _mm512_sqrt_pd(self.0) })
    }
    #[inline(always)]
    fn abs(self) -> Avx512F8 {
        Avx512F8(unsafe { _mm512_abs_pd(self.0) })
    }
    #[inline(always)]
    fn lt(self, o: Avx512F8) -> KMask {
        self.cmp_lt(o)
    }
    #[inline(always)]
    fn gt(self, o: Avx512F8) -> KMask {
        self.cmp_gt(o)
    }
    #[inline(always)]
    fn eq(self, o: Avx512F8) -> KMask {
        self.cmp_eq(o)
    }
    #[inline(always)]
    fn both(a: KMask, b: KMask) -> KMask {
        a.and(b)
    }
    #[inline(always)]
    fn any(m: KMask) -> bool {
        m.0 != 0
    }
    #[inline(always)]
    fn select(m: KMask, t: Avx512F8, f: Avx512F8) -> Avx512F8 {
        m.blend(t, f)
    }
}

impl Mask8<Avx512F8> for KMask {
    #[inline(always)]
    fn blend(self, t: Avx512F8, f: Avx512F8) -> Avx512F8 {
        Avx512F8(unsafe { _mm512_mask_blend_pd(self.0, f.0, t.0) })
    }
    #[inline(always)]
    fn and(self, o: KMask) -> KMask {
        KMask(self.0 & o.0)
    }
    #[inline(always)]
    fn or(self, o: KMask) -> KMask {
        KMask(self.0 | o.0)
    }
    #[inline(always)]
    fn not(self) -> KMask {
        KMask(!self.0)
    }
    #[inline(always)]
    fn bits(self) -> u8 {
        self.0
    }
}

/// `stride * idx[k]` (stride 1 or 3) as 32-bit lanes.
#[inline(always)]
fn lane_index(idx: &[u32; WIDTH], stride: i32) -> __m256i {
    // SAFETY: `idx` holds eight u32s (32 bytes); the load is unaligned.
    let i = unsafe { _mm256_loadu_si256(idx.as_ptr() as *const __m256i) };
    if stride == 1 {
        i
    } else {
        unsafe { _mm256_add_epi32(_mm256_slli_epi32::<1>(i), i) }
    }
}

impl Pack8 for Avx512F8 {
    type M = KMask;
    const ZERO: Avx512F8 =
        Avx512F8(unsafe { std::mem::transmute::<[f64; WIDTH], __m512d>([0.0; WIDTH]) });
    const ONE: Avx512F8 =
        Avx512F8(unsafe { std::mem::transmute::<[f64; WIDTH], __m512d>([1.0; WIDTH]) });
    #[inline(always)]
    fn new(a: [f64; WIDTH]) -> Avx512F8 {
        // SAFETY: `a` holds WIDTH f64s; the load is unaligned.
        Avx512F8(unsafe { _mm512_loadu_pd(a.as_ptr()) })
    }
    #[inline(always)]
    fn to_array(self) -> [f64; WIDTH] {
        let mut a = [0.0; WIDTH];
        // SAFETY: `a` has room for WIDTH f64s; the store is unaligned.
        unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
        a
    }
    #[inline(always)]
    fn cmp_gt(self, o: Avx512F8) -> KMask {
        KMask(unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn cmp_lt(self, o: Avx512F8) -> KMask {
        KMask(unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn cmp_eq(self, o: Avx512F8) -> KMask {
        KMask(unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn cmp_nge(self, o: Avx512F8) -> KMask {
        KMask(unsafe { _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, o.0) })
    }
    #[inline(always)]
    fn gather(x: &[f64], idx: &Idx) -> Avx512F8 {
        assert!(idx.end <= x.len());
        // SAFETY: every index is below `idx.end` (checked when `idx` was made), so in bounds.
        Avx512F8(unsafe { _mm512_i32gather_pd::<8>(lane_index(&idx.lanes, 1), x.as_ptr()) })
    }
    #[inline(always)]
    fn gather_component(x: &[nalgebra::Vector3<f64>], idx: &Idx, c: usize) -> Avx512F8 {
        assert!(c < 3 && idx.end <= x.len());
        // SAFETY: `Vector3<f64>` is three contiguous f64s (nalgebra's `repr(C)` storage), so
        // component c of element i is f64 number 3 i + c of the slice, in bounds as every
        // index is below `idx.end` (which is below i32::MAX / 3, so 3 i + c does not wrap).
        Avx512F8(unsafe {
            _mm512_i32gather_pd::<8>(lane_index(&idx.lanes, 3), (x.as_ptr() as *const f64).add(c))
        })
    }
}
