//! Reference drags of sphere clusters in an unbounded fluid, independent of the lattice:
//! Stimson & Jeffery's exact series for two equal spheres along their line of centres, and a
//! regularised-Stokeslet boundary solver for any cluster of spheres and any direction (used for
//! doublets across their line of centres and for straight chains).

use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Drag per sphere over `6 pi mu a U` of two equal spheres translating along their line of
/// centres with surface gap `gap` radii (Stimson & Jeffery 1926, bispherical coordinates):
/// `lambda = 4/3 sinh(alpha) sum_n n(n+1)/((2n-1)(2n+3)) [1 - (4 sinh^2((n+1/2) alpha)
/// - (2n+1)^2 sinh^2(alpha)) / (2 sinh((2n+1) alpha) + (2n+1) sinh(2 alpha))]`,
/// `cosh(alpha) = 1 + gap/2`. The series is summed in an overflow-free form until its terms
/// fall below 1e-16 of the sum; `gap = 0` is taken as `gap = 1e-10` (the touching limit, which
/// the series approaches as `sqrt(gap)`: the difference is below 1e-7).
pub fn stimson_jeffery(gap: f64) -> f64 {
    let g = gap.max(1e-10);
    let alpha = (1.0 + g / 2.0).acosh();
    let (sh, sh2) = (alpha.sinh(), (2.0 * alpha).sinh());
    let mut sum = 0.0;
    let mut n = 1u64;
    loop {
        let nf = n as f64;
        let m = 2.0 * nf + 1.0;
        // Bracket divided through by exp((2n+1) alpha).
        let e1 = (-m * alpha).exp();
        let e2 = e1 * e1;
        let num = 1.0 - 2.0 * e1 + e2 - m * m * sh * sh * e1;
        let den = 1.0 - e2 + m * sh2 * e1;
        let term = nf * (nf + 1.0) / ((2.0 * nf - 1.0) * (2.0 * nf + 3.0)) * (1.0 - num / den);
        sum += term;
        if term.abs() < 1e-16 * sum.abs() && m * alpha > 40.0 {
            break;
        }
        n += 1;
        if n > 100_000_000 {
            break;
        }
    }
    4.0 / 3.0 * sh * sum
}

/// `n` nearly uniform points on the unit sphere (Fibonacci lattice).
pub fn fibonacci_sphere(n: usize) -> Vec<Vector3<f64>> {
    let golden = PI * (3.0 - 5f64.sqrt());
    (0..n)
        .map(|i| {
            let z = 1.0 - 2.0 * (i as f64 + 0.5) / n as f64;
            let s = (1.0 - z * z).max(0.0).sqrt();
            let t = golden * i as f64;
            Vector3::new(s * t.cos(), s * t.sin(), z)
        })
        .collect()
}

/// Regularised Stokeslet (Cortez, Fauci & Medovikov 2005) of blob `eps`, viscosity 1, applied
/// to `f`: `((r^2 + 2 eps^2) f + (r.f) r) / (8 pi (r^2 + eps^2)^1.5)`.
#[inline]
fn reg_stokeslet(r: &Vector3<f64>, f: &Vector3<f64>, eps2: f64) -> Vector3<f64> {
    let r2 = r.norm_squared();
    let d = r2 + eps2;
    (f * (r2 + 2.0 * eps2) + r * r.dot(f)) / (8.0 * PI * d * d.sqrt())
}

/// Total force (viscosity 1) on unit spheres at `centres`, translating rigidly at `u`, by the
/// method of regularised Stokeslets: `m` Fibonacci points per sphere (points inside another
/// sphere dropped), blob `eps = eps_over_h h`, `h = sqrt(4 pi / m)` the point spacing; the
/// forces solve `sum_j S_eps(x_i - x_j) f_j = u` by conjugate gradients (the matrix is
/// symmetric positive definite) to a relative residual of 1e-10. Returns the total force and
/// the CG iterations.
pub fn regularised_stokeslet_force(
    centres: &[Vector3<f64>],
    m: usize,
    eps_over_h: f64,
    u: Vector3<f64>,
) -> (Vector3<f64>, usize) {
    let unit = fibonacci_sphere(m);
    let mut pts = Vec::new();
    for (k, c) in centres.iter().enumerate() {
        for p in &unit {
            let x = c + p;
            let inside = centres
                .iter()
                .enumerate()
                .any(|(j, cj)| j != k && (x - cj).norm() < 1.0 - 1e-12);
            if !inside {
                pts.push(x);
            }
        }
    }
    let h = (4.0 * PI / m as f64).sqrt();
    let eps2 = (eps_over_h * h).powi(2);
    let n = pts.len();
    let apply = |x: &[Vector3<f64>], y: &mut [Vector3<f64>]| {
        y.par_iter_mut().enumerate().for_each(|(i, yi)| {
            let mut s = Vector3::zeros();
            for j in 0..n {
                s += reg_stokeslet(&(pts[i] - pts[j]), &x[j], eps2);
            }
            *yi = s;
        });
    };
    let dot = |a: &[Vector3<f64>], b: &[Vector3<f64>]| -> f64 {
        a.iter().zip(b).map(|(p, q)| p.dot(q)).sum()
    };
    // Diagonal (self) term 2 eps^2 / (8 pi eps^3) = 1/(4 pi eps): Jacobi preconditioner.
    let pinv = 4.0 * PI * eps2.sqrt();
    let b = vec![u; n];
    let mut x: Vec<Vector3<f64>> = b.iter().map(|v| v * pinv / n as f64).collect();
    let mut ax = vec![Vector3::zeros(); n];
    apply(&x, &mut ax);
    let mut r: Vec<Vector3<f64>> = b.iter().zip(&ax).map(|(p, q)| p - q).collect();
    let mut z: Vec<Vector3<f64>> = r.iter().map(|v| v * pinv).collect();
    let mut p = z.clone();
    let mut rz = dot(&r, &z);
    let bn = dot(&b, &b).sqrt();
    let mut ap = vec![Vector3::zeros(); n];
    let mut it = 0;
    while it < 5000 && dot(&r, &r).sqrt() > 1e-10 * bn {
        apply(&p, &mut ap);
        let al = rz / dot(&p, &ap);
        for k in 0..n {
            x[k] += p[k] * al;
            r[k] -= ap[k] * al;
            z[k] = r[k] * pinv;
        }
        let rz2 = dot(&r, &z);
        let be = rz2 / rz;
        rz = rz2;
        for k in 0..n {
            p[k] = z[k] + p[k] * be;
        }
        it += 1;
    }
    (x.iter().sum(), it)
}

/// Drag per sphere over `6 pi mu a U` of a rigid cluster of unit spheres at `centres` moving
/// along `dir`, from the regularised-Stokeslet solver at `m` points per sphere, divided by the
/// same solver's drag of one sphere (so that the discretisation error of the single sphere,
/// O(eps), cancels to first order).
pub fn cluster_lambda(centres: &[Vector3<f64>], dir: Vector3<f64>, m: usize) -> f64 {
    const EPS_OVER_H: f64 = 0.25;
    let (f, _) = regularised_stokeslet_force(centres, m, EPS_OVER_H, dir);
    let (f1, _) = regularised_stokeslet_force(&[Vector3::zeros()], m, EPS_OVER_H, dir);
    f.dot(&dir) / (centres.len() as f64 * f1.dot(&dir))
}

/// [`cluster_lambda`] at `m` and `4 m` points per sphere, extrapolated linearly in the point
/// spacing `h ~ m^-1/2` (the leading error of the ratio): returns (extrapolated, at 4 m).
pub fn cluster_lambda_extrapolated(
    centres: &[Vector3<f64>],
    dir: Vector3<f64>,
    m: usize,
) -> (f64, f64) {
    let l1 = cluster_lambda(centres, dir, m);
    let l2 = cluster_lambda(centres, dir, 4 * m);
    // h2 = h1/2: l = l_inf + c h -> l_inf = 2 l2 - l1.
    (2.0 * l2 - l1, l2)
}

/// Centres of a doublet of unit spheres with surface gap `gap`, on the x axis.
pub fn doublet_centres(gap: f64) -> Vec<Vector3<f64>> {
    let h = 1.0 + gap / 2.0;
    vec![Vector3::new(-h, 0.0, 0.0), Vector3::new(h, 0.0, 0.0)]
}

/// Centres of a straight chain of `n` touching unit spheres on the x axis.
pub fn chain_centres(n: usize) -> Vec<Vector3<f64>> {
    (0..n)
        .map(|k| Vector3::new(2.0 * k as f64 - (n as f64 - 1.0), 0.0, 0.0))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn stimson_jeffery_touching_and_far() {
        // Touching: 0.6451 (Stimson & Jeffery's own value, 4 digits).
        let t = stimson_jeffery(0.0);
        assert!((t - 0.6451).abs() < 6e-5, "{t}");
        // Far apart the spheres see each other's Stokeslet: lambda = 1/(1 + 3a/(2d)) + O(a/d)^3.
        // At d = 40a, (a/d)^3 = 1.6e-5.
        let d = 40.0;
        let far = stimson_jeffery(d - 2.0);
        assert!((far - 1.0 / (1.0 + 1.5 / d)).abs() < 5e-5, "{far}");
        // Monotonic in the gap between the two limits.
        let mut last = t;
        for g in [0.1, 0.5, 1.0, 2.0, 5.0, 10.0] {
            let v = stimson_jeffery(g);
            assert!(v > last && v < 1.0);
            last = v;
        }
    }

    #[test]
    fn regularised_stokeslets_reproduce_stimson_jeffery() {
        // The across-axis reference is validated on the along-axis case, where the exact series
        // is known: extrapolated from 150 and 600 points per sphere, measured +0.02 % (touching)
        // and +0.03 % (gap 2); the unextrapolated 600-point values are +0.6 %. 0.1 %.
        for g in [0.0, 2.0] {
            let (l, l600) = cluster_lambda_extrapolated(&doublet_centres(g), Vector3::x(), 150);
            let sj = stimson_jeffery(g);
            assert!((l / sj - 1.0).abs() < 1e-3, "gap {g}: {l} vs {sj}");
            assert!((l600 / sj - 1.0).abs() > 2e-3, "extrapolation does nothing");
        }
        // One sphere: the ratio is 1 by construction; a chain of two is the doublet.
        let one = cluster_lambda(&[Vector3::zeros()], Vector3::z(), 150);
        assert!((one - 1.0).abs() < 1e-12);
    }
}
