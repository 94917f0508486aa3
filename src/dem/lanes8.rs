//! Eight f64 lanes ([`F`]) for the batched bond kernel (`bond::gran_lanes`), with the 3-vector
//! operations of [`crate::dem::lanes`] on them: IEEE add, mul, div, sqrt per lane, so a lane gets
//! the numbers of the one-bond code to the last bit.
//!
//! Eight lanes, not four, for the bonds: with AVX-512 a block of eight takes half the vector
//! instructions per bond, and the bond phase went from 26-31 to 22-24 ns per bond on the FCC
//! block of `examples/dem_probe.rs`. The contacts of bonded pairs ride on the bond's eight lanes
//! (`contact::bonded_lanes`), on the sphere state the bond gathered. The other contacts stay on
//! four lanes: on eight they were slower (17-18 -> 20-22 ns per pair), as fewer blocks are full
//! and more of them take the Coulomb cut.
//!
//! Hand-written: `std::simd` is not stable, and `wide` has no eight-lane f64 type. Where the
//! build targets AVX-512 (the `target-cpu=native` of `.cargo/config.toml` on a machine that has
//! it) a lane pack is one `zmm` register, its comparisons give `k` masks and sphere state is
//! loaded with the hardware gather; elsewhere it is two `wide::f64x4` halves. Both give the same
//! bits: the operations are the same IEEE operations lane by lane.

use super::lanes::{Lanes, V};
use nalgebra::Vector3;

/// Lanes in a pack.
pub const WIDTH: usize = 8;

#[cfg(all(target_arch = "x86_64", target_feature = "avx512f"))]
mod backend {
    //! One `zmm` register per pack. The intrinsics are `unsafe` to call only because they need
    //! the CPU feature, which this module is compiled with (`cfg(target_feature = "avx512f")`);
    //! the blocks that read memory say why they stay in bounds.
    #![allow(unused_unsafe, clippy::undocumented_unsafe_blocks)]
    use super::{Idx, WIDTH};
    use std::arch::x86_64::*;

    /// Eight f64 lanes.
    #[derive(Clone, Copy)]
    pub struct F(pub(super) __m512d);

    /// A lane mask (a `k` register).
    #[derive(Clone, Copy)]
    pub struct M(pub(super) __mmask8);

    impl F {
        /// All lanes zero.
        pub const ZERO: F =
            F(unsafe { std::mem::transmute::<[f64; WIDTH], __m512d>([0.0; WIDTH]) });
        /// All lanes one.
        pub const ONE: F = F(unsafe { std::mem::transmute::<[f64; WIDTH], __m512d>([1.0; WIDTH]) });

        /// The lanes of `a`.
        #[inline(always)]
        pub fn new(a: [f64; WIDTH]) -> F {
            // SAFETY: `a` holds WIDTH f64s; the load is unaligned.
            F(unsafe { _mm512_loadu_pd(a.as_ptr()) })
        }

        /// `x` in every lane.
        #[inline(always)]
        pub fn splat(x: f64) -> F {
            F(unsafe { _mm512_set1_pd(x) })
        }

        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f64; WIDTH] {
            let mut a = [0.0; WIDTH];
            // SAFETY: `a` has room for WIDTH f64s; the store is unaligned.
            unsafe { _mm512_storeu_pd(a.as_mut_ptr(), self.0) };
            a
        }

        /// Square root per lane (correctly rounded).
        #[inline(always)]
        pub fn sqrt(self) -> F {
            F(unsafe { _mm512_sqrt_pd(self.0) })
        }

        /// `|x|` per lane (sign bit cleared).
        #[inline(always)]
        pub fn abs(self) -> F {
            F(unsafe { _mm512_abs_pd(self.0) })
        }

        /// `-x` per lane, exact (sign bit flipped).
        #[inline(always)]
        pub fn neg(self) -> F {
            F(unsafe {
                _mm512_castsi512_pd(_mm512_xor_si512(
                    _mm512_castpd_si512(self.0),
                    _mm512_set1_epi64(i64::MIN),
                ))
            })
        }

        /// Lanes where `self > o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_gt(self, o: F) -> M {
            M(unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(self.0, o.0) })
        }

        /// Lanes where `self < o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_lt(self, o: F) -> M {
            M(unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(self.0, o.0) })
        }

        /// Lanes where `self == o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_eq(self, o: F) -> M {
            M(unsafe { _mm512_cmp_pd_mask::<_CMP_EQ_OQ>(self.0, o.0) })
        }

        /// Lanes where `!(self >= o)` (set where either is NaN).
        #[inline(always)]
        pub fn cmp_nge(self, o: F) -> M {
            M(unsafe { _mm512_cmp_pd_mask::<_CMP_NGE_UQ>(self.0, o.0) })
        }

        /// `x[idx[k]]` in lane `k`.
        ///
        /// # Panics
        /// When an index is out of bounds.
        #[inline(always)]
        pub fn gather(x: &[f64], idx: &Idx) -> F {
            assert!(idx.end <= x.len());
            // SAFETY: every index is below `idx.end` (checked when `idx` was made), so in bounds.
            F(unsafe { _mm512_i32gather_pd::<8>(lane_index(&idx.lanes, 1), x.as_ptr()) })
        }

        /// Component `c` (0, 1, 2) of `x[idx[k]]` in lane `k`.
        ///
        /// # Panics
        /// When an index is out of bounds.
        #[inline(always)]
        pub fn gather_component(x: &[nalgebra::Vector3<f64>], idx: &Idx, c: usize) -> F {
            assert!(c < 3 && idx.end <= x.len());
            // SAFETY: `Vector3<f64>` is three contiguous f64s (nalgebra's `repr(C)` storage), so
            // component c of element i is f64 number 3 i + c of the slice, in bounds as every
            // index is below `idx.end` (which is below i32::MAX / 3, so 3 i + c does not wrap).
            F(unsafe {
                _mm512_i32gather_pd::<8>(
                    lane_index(&idx.lanes, 3),
                    (x.as_ptr() as *const f64).add(c),
                )
            })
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

    impl M {
        /// `t` where the mask is set, `f` elsewhere.
        #[inline(always)]
        pub fn blend(self, t: F, f: F) -> F {
            F(unsafe { _mm512_mask_blend_pd(self.0, f.0, t.0) })
        }

        /// Lanes set in both masks.
        #[inline(always)]
        pub fn and(self, o: M) -> M {
            M(self.0 & o.0)
        }

        /// Lanes set in either mask.
        #[inline(always)]
        pub fn or(self, o: M) -> M {
            M(self.0 | o.0)
        }

        /// Lanes not set.
        #[inline(always)]
        pub fn not(self) -> M {
            M(!self.0)
        }

        /// Bit `k` set where lane `k` is set.
        #[inline(always)]
        pub fn bits(self) -> u8 {
            self.0
        }
    }

    macro_rules! binary {
        ($tr:ident, $f:ident, $op:ident) => {
            impl std::ops::$tr for F {
                type Output = F;
                #[inline(always)]
                fn $f(self, o: F) -> F {
                    F(unsafe { $op(self.0, o.0) })
                }
            }
        };
    }
    binary!(Add, add, _mm512_add_pd);
    binary!(Sub, sub, _mm512_sub_pd);
    binary!(Mul, mul, _mm512_mul_pd);
    binary!(Div, div, _mm512_div_pd);
}

#[cfg(not(all(target_arch = "x86_64", target_feature = "avx512f")))]
mod backend {
    //! Two `wide::f64x4` halves per pack.
    use super::{Idx, WIDTH};
    use wide::{f64x4, CmpEq, CmpGe, CmpGt, CmpLt};

    /// Eight f64 lanes.
    #[derive(Clone, Copy)]
    pub struct F(pub(super) [f64x4; 2]);

    /// A lane mask (all bits set in the lanes that are set).
    #[derive(Clone, Copy)]
    pub struct M([f64x4; 2]);

    impl F {
        /// All lanes zero.
        pub const ZERO: F = F([f64x4::ZERO; 2]);
        /// All lanes one.
        pub const ONE: F = F([f64x4::ONE; 2]);

        /// The lanes of `a`.
        #[inline(always)]
        pub fn new(a: [f64; WIDTH]) -> F {
            F([
                f64x4::new([a[0], a[1], a[2], a[3]]),
                f64x4::new([a[4], a[5], a[6], a[7]]),
            ])
        }

        /// `x` in every lane.
        #[inline(always)]
        pub fn splat(x: f64) -> F {
            F([f64x4::splat(x); 2])
        }

        /// The lanes as an array.
        #[inline(always)]
        pub fn to_array(self) -> [f64; WIDTH] {
            let (a, b) = (self.0[0].to_array(), self.0[1].to_array());
            [a[0], a[1], a[2], a[3], b[0], b[1], b[2], b[3]]
        }

        /// Square root per lane (correctly rounded).
        #[inline(always)]
        pub fn sqrt(self) -> F {
            F([self.0[0].sqrt(), self.0[1].sqrt()])
        }

        /// `|x|` per lane (sign bit cleared).
        #[inline(always)]
        pub fn abs(self) -> F {
            F([self.0[0].abs(), self.0[1].abs()])
        }

        /// `-x` per lane, exact (sign bit flipped; `wide`'s `0 - x` would turn -0 into +0).
        #[inline(always)]
        pub fn neg(self) -> F {
            let s = f64x4::splat(-0.0);
            F([self.0[0] ^ s, self.0[1] ^ s])
        }

        /// Lanes where `self > o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_gt(self, o: F) -> M {
            M([self.0[0].cmp_gt(o.0[0]), self.0[1].cmp_gt(o.0[1])])
        }

        /// Lanes where `self < o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_lt(self, o: F) -> M {
            M([self.0[0].cmp_lt(o.0[0]), self.0[1].cmp_lt(o.0[1])])
        }

        /// Lanes where `self == o` (false where either is NaN).
        #[inline(always)]
        pub fn cmp_eq(self, o: F) -> M {
            M([self.0[0].cmp_eq(o.0[0]), self.0[1].cmp_eq(o.0[1])])
        }

        /// Lanes where `!(self >= o)` (set where either is NaN).
        #[inline(always)]
        pub fn cmp_nge(self, o: F) -> M {
            M([!self.0[0].cmp_ge(o.0[0]), !self.0[1].cmp_ge(o.0[1])])
        }

        /// `x[idx[k]]` in lane `k`.
        ///
        /// # Panics
        /// When an index is out of bounds.
        #[inline(always)]
        pub fn gather(x: &[f64], idx: &Idx) -> F {
            assert!(idx.end <= x.len());
            F::new(std::array::from_fn(|k| x[idx.lanes[k] as usize]))
        }

        /// Component `c` (0, 1, 2) of `x[idx[k]]` in lane `k`.
        ///
        /// # Panics
        /// When an index is out of bounds.
        #[inline(always)]
        pub fn gather_component(x: &[nalgebra::Vector3<f64>], idx: &Idx, c: usize) -> F {
            assert!(idx.end <= x.len());
            F::new(std::array::from_fn(|k| x[idx.lanes[k] as usize][c]))
        }
    }

    impl M {
        /// `t` where the mask is set, `f` elsewhere.
        #[inline(always)]
        pub fn blend(self, t: F, f: F) -> F {
            F([
                self.0[0].blend(t.0[0], f.0[0]),
                self.0[1].blend(t.0[1], f.0[1]),
            ])
        }

        /// Lanes set in both masks.
        #[inline(always)]
        pub fn and(self, o: M) -> M {
            M([self.0[0] & o.0[0], self.0[1] & o.0[1]])
        }

        /// Lanes set in either mask.
        #[inline(always)]
        pub fn or(self, o: M) -> M {
            M([self.0[0] | o.0[0], self.0[1] | o.0[1]])
        }

        /// Lanes not set.
        #[inline(always)]
        pub fn not(self) -> M {
            M([!self.0[0], !self.0[1]])
        }

        /// Bit `k` set where lane `k` is set.
        #[inline(always)]
        pub fn bits(self) -> u8 {
            (self.0[0].move_mask() | (self.0[1].move_mask() << 4)) as u8
        }
    }

    macro_rules! binary {
        ($tr:ident, $f:ident) => {
            impl std::ops::$tr for F {
                type Output = F;
                #[inline(always)]
                fn $f(self, o: F) -> F {
                    F([
                        std::ops::$tr::$f(self.0[0], o.0[0]),
                        std::ops::$tr::$f(self.0[1], o.0[1]),
                    ])
                }
            }
        };
    }
    binary!(Add, add);
    binary!(Sub, sub);
    binary!(Mul, mul);
    binary!(Div, div);
}

pub use backend::{F, M};

/// The indices of the items in each lane, checked once against the length of the arrays that
/// are gathered with them.
#[derive(Clone, Copy)]
pub struct Idx {
    lanes: [u32; WIDTH],
    end: usize,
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

impl Lanes for F {
    #[inline(always)]
    fn neg(self) -> F {
        F::neg(self)
    }
}

impl super::lanes::LaneMath for F {
    type Mask = M;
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
    fn lt(self, o: F) -> M {
        self.cmp_lt(o)
    }
    #[inline(always)]
    fn gt(self, o: F) -> M {
        self.cmp_gt(o)
    }
    #[inline(always)]
    fn eq(self, o: F) -> M {
        self.cmp_eq(o)
    }
    #[inline(always)]
    fn both(a: M, b: M) -> M {
        a.and(b)
    }
    #[inline(always)]
    fn any(m: M) -> bool {
        m.bits() != 0
    }
    #[inline(always)]
    fn select(m: M, t: F, f: F) -> F {
        m.blend(t, f)
    }
}

/// `x[idx[k]]` of 3-vectors in lane `k`.
///
/// # Panics
/// When an index is out of bounds.
#[inline(always)]
pub fn gather_v(x: &[Vector3<f64>], idx: &Idx) -> V<F> {
    V([
        F::gather_component(x, idx, 0),
        F::gather_component(x, idx, 1),
        F::gather_component(x, idx, 2),
    ])
}

/// The lanes of each component (`[component][lane]`).
#[inline(always)]
pub fn to_arrays(v: &V<F>) -> [[f64; WIDTH]; 3] {
    [v.0[0].to_array(), v.0[1].to_array(), v.0[2].to_array()]
}

/// Loads [`WIDTH`] lanes.
#[inline(always)]
pub fn load(a: &[f64; WIDTH]) -> F {
    F::new(*a)
}

/// Loads a 3-vector of [`WIDTH`] lanes (`[component][lane]`).
#[inline(always)]
pub fn load_v(a: &[[f64; WIDTH]; 3]) -> V<F> {
    V([load(&a[0]), load(&a[1]), load(&a[2])])
}

/// Stores the lanes of `v` where `mask` is set, keeps the others.
#[inline(always)]
pub fn store_v(a: &mut [[f64; WIDTH]; 3], v: &V<F>, mask: M) {
    for (a, &x) in a.iter_mut().zip(&v.0) {
        *a = mask.blend(x, load(a)).to_array();
    }
}

/// `t` where the mask is set, `f` elsewhere.
#[inline(always)]
pub fn select(m: M, t: &V<F>, f: &V<F>) -> V<F> {
    V([
        m.blend(t.0[0], f.0[0]),
        m.blend(t.0[1], f.0[1]),
        m.blend(t.0[2], f.0[2]),
    ])
}
