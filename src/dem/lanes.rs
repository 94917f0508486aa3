//! Three-vectors on four f64 lanes (`wide::f64x4`) for the batched force kernels of the DEM
//! engine (bonds in `bond::gran_lanes`, contacts in `contact::hertz_lanes`): each operation in
//! the order nalgebra does it on one `Vector3<f64>`, so a lane gets the numbers of the one-item
//! code to the last bit (IEEE add, mul, div, sqrt per lane; no FMA).
//!
//! Hand-written: `std::simd` is not stable, and `wide`'s `f64x4` gives the vector instructions
//! without relying on the auto-vectoriser. Its negation is `0 - x`, which turns -0 into +0, so
//! [`neg`] flips the sign bit instead.

use wide::f64x4 as F;

/// A 3-vector on four lanes: components x, y, z.
#[derive(Clone, Copy)]
pub struct V(pub [F; 3]);

/// Loads four lanes.
#[inline(always)]
pub fn load(a: &[f64; 4]) -> F {
    F::from(*a)
}

/// Loads a 3-vector of four lanes (`[component][lane]`).
#[inline(always)]
pub fn load_v(a: &[[f64; 4]; 3]) -> V {
    V([load(&a[0]), load(&a[1]), load(&a[2])])
}

/// Stores the lanes of `v` where `mask` is set, keeps the others.
#[inline(always)]
pub fn store_v(a: &mut [[f64; 4]; 3], v: &V, mask: F) {
    for (a, &x) in a.iter_mut().zip(&v.0) {
        *a = mask.blend(x, load(a)).to_array();
    }
}

/// `-x`, exact (sign bit flipped; `wide`'s `0 - x` would turn -0 into +0).
#[inline(always)]
pub fn neg(x: F) -> F {
    x ^ F::splat(-0.0)
}

/// `a + b`.
#[inline(always)]
pub fn add(a: &V, b: &V) -> V {
    V([a.0[0] + b.0[0], a.0[1] + b.0[1], a.0[2] + b.0[2]])
}

/// `a - b`.
#[inline(always)]
pub fn sub(a: &V, b: &V) -> V {
    V([a.0[0] - b.0[0], a.0[1] - b.0[1], a.0[2] - b.0[2]])
}

/// `s v`.
#[inline(always)]
pub fn scale(s: F, v: &V) -> V {
    V([s * v.0[0], s * v.0[1], s * v.0[2]])
}

/// `v s`, as nalgebra's `v * s`.
#[inline(always)]
pub fn times(v: &V, s: F) -> V {
    V([v.0[0] * s, v.0[1] * s, v.0[2] * s])
}

/// `a . b` in nalgebra's order: `(a.x b.x + a.y b.y) + a.z b.z`.
#[inline(always)]
pub fn dot(a: &V, b: &V) -> F {
    a.0[0] * b.0[0] + a.0[1] * b.0[1] + a.0[2] * b.0[2]
}

/// `a x b`, as nalgebra.
#[inline(always)]
pub fn cross(a: &V, b: &V) -> V {
    V([
        a.0[1] * b.0[2] - a.0[2] * b.0[1],
        a.0[2] * b.0[0] - a.0[0] * b.0[2],
        a.0[0] * b.0[1] - a.0[1] * b.0[0],
    ])
}
