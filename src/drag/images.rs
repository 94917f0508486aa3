//! Periodic-image correction of a body's drag from its own force distribution.
//!
//! A body in a periodic cube of side `L` driven through the fluid feels the flow of its images.
//! With the force density of the body on the fluid `f_i` at points `x_i` (here the
//! momentum-exchange force of each boundary cell, binned), the velocity the images induce at
//! `x_i` is `u_i = sum_j dG(x_i - x_j) f_j`, with `dG = G_per - G_0` the periodic Stokeslet
//! (zero mean velocity over the box, the uniform back-force `-F/V` of Hasimoto 1959) minus the
//! free-space Oseen tensor. `G_per` is summed by Ewald's method in Hasimoto's split
//! (`docs/drag_periodic_correction.md`):
//!
//! - real space, every image `r = x + n L`:
//!   `mu G_r(r) = erfc(xi r)/(8 pi r) (I + rr) + xi exp(-xi^2 r^2)/(4 pi^1.5) (rr - I)`;
//! - reciprocal space, `k = 2 pi m / L`, `m != 0`:
//!   `mu G_k = (1/V) (1 + k^2/(4 xi^2)) exp(-k^2/(4 xi^2)) (I - kk)/k^2`;
//! - the `n = 0` real term minus Oseen is the smooth
//!   `-erf(xi r)/(8 pi r) (I + rr) + xi exp(-xi^2 r^2)/(4 pi^1.5) (rr - I)`, which tends to
//!   `-xi/(2 pi^1.5) I` at `r = 0`.
//!
//! With `xi = 5/L`, images `|n_k| <= 1` and `|m|^2 <= 100` the sum is converged to about 1e-10
//! of `1/(mu L)` for any pair inside the box (tested: independent of `xi`, and `dG(0)` gives
//! Hasimoto's `-2.837297/(6 pi mu L)`).
//!
//! The correction (a variational estimate): for a rigid body the translational mobility along
//! `e` is the minimum of `f.M.f / F^2` over force distributions of total `F e`, reached by the
//! true distribution. So with the distribution measured in the periodic box, the unbounded
//! mobility tensor is `M_inf = M_box - C`, `C_ab = sum_ij n^a_i . dG_ij . n^b_j`, `n^a` the
//! distribution per unit total force of the run driven along `a`; the error is second order in
//! the change of the distribution between the periodic and the unbounded flow. For a sphere
//! (uniform traction) this is Hasimoto's series through `(a/L)^3` (`1 - 2.8373 x + 4.19 x^3`),
//! leaving his `27.4 x^6`. The change of the distribution is driven by the non-uniform part of
//! the image flow over the body, `du_i = u_i - <u>`; the estimate of the remaining relative
//! error is `(6 pi mu R)^2 <|du|^2>` (weights `|f_i|`), which is `O(x^6)` for a sphere and grows
//! for elongated bodies.

use nalgebra::{Matrix3, Vector3};
use rayon::prelude::*;
use std::collections::BTreeMap;
use std::f64::consts::PI;

/// Ewald sum of the periodic Stokeslet minus the free-space one in a cube (viscosity 1).
#[derive(Debug, Clone)]
pub struct PeriodicStokeslet {
    /// Box side.
    pub l: f64,
    /// Ewald splitting parameter (1/length).
    pub xi: f64,
    /// Half of the reciprocal vectors (`k` and `-k` together) with their coefficient, already
    /// doubled and divided by the box volume.
    kvecs: Vec<(Vector3<f64>, f64)>,
}

/// The real-space Ewald kernel at `r` (excluding nothing): `mu G_r(r)`.
fn real_kernel(r: &Vector3<f64>, xi: f64) -> Matrix3<f64> {
    let d = r.norm();
    let rr = r * r.transpose() / (d * d);
    let eye = Matrix3::identity();
    let a = libm::erfc(xi * d) / (8.0 * PI * d);
    let b = xi * (-(xi * d).powi(2)).exp() / (4.0 * PI.powf(1.5));
    (eye + rr) * a + (rr - eye) * b
}

/// The `n = 0` real-space term minus the Oseen tensor (smooth at `r = 0`).
fn regular_kernel(r: &Vector3<f64>, xi: f64) -> Matrix3<f64> {
    let d = r.norm();
    let eye = Matrix3::identity();
    if d * xi < 1e-6 {
        // -erf(xi r)/r -> -2 xi/sqrt(pi); the direction-dependent parts cancel to O((xi r)^2).
        return eye * (-xi / (2.0 * PI.powf(1.5)));
    }
    let rr = r * r.transpose() / (d * d);
    let a = -libm::erf(xi * d) / (8.0 * PI * d);
    let b = xi * (-(xi * d).powi(2)).exp() / (4.0 * PI.powf(1.5));
    (eye + rr) * a + (rr - eye) * b
}

impl PeriodicStokeslet {
    /// The sum for a cube of side `l` with the default splitting `xi = 5/l`.
    pub fn new(l: f64) -> Self {
        Self::with_xi(l, 5.0 / l)
    }

    /// The sum with splitting parameter `xi` (1/length); the reciprocal sum runs to
    /// `k^2/(4 xi^2) = 40` (terms below 2e-16 of the first).
    pub fn with_xi(l: f64, xi: f64) -> Self {
        let v = l * l * l;
        let kmax2 = 160.0 * xi * xi;
        let mmax = ((kmax2.sqrt() * l / (2.0 * PI)).ceil() as i64).max(1);
        let mut kvecs = Vec::new();
        for mx in -mmax..=mmax {
            for my in -mmax..=mmax {
                for mz in -mmax..=mmax {
                    // Half space: (mx, my, mz) > 0 lexicographically.
                    if (mx, my, mz) <= (0, 0, 0) {
                        continue;
                    }
                    let k = Vector3::new(mx as f64, my as f64, mz as f64) * (2.0 * PI / l);
                    let k2 = k.norm_squared();
                    if k2 > kmax2 {
                        continue;
                    }
                    let s = k2 / (4.0 * xi * xi);
                    kvecs.push((k, 2.0 * (1.0 + s) * (-s).exp() / (k2 * v)));
                }
            }
        }
        PeriodicStokeslet { l, xi, kvecs }
    }

    /// `dG(r) = G_per(r) - G_0(r)` (viscosity 1) for a separation `r` inside the box
    /// (`|r_k| < l`).
    pub fn delta(&self, r: &Vector3<f64>) -> Matrix3<f64> {
        let mut g = self.real_images(r);
        for (k, c) in &self.kvecs {
            let kk = k * k.transpose() / k.norm_squared();
            g += (Matrix3::identity() - kk) * (c * k.dot(r).cos());
        }
        g
    }

    /// Real-space part of `dG(r)`: the smooth `n = 0` term and the images `|n_k| <= 1`.
    fn real_images(&self, r: &Vector3<f64>) -> Matrix3<f64> {
        let mut g = regular_kernel(r, self.xi);
        for nx in -1i32..=1 {
            for ny in -1i32..=1 {
                for nz in -1i32..=1 {
                    if (nx, ny, nz) == (0, 0, 0) {
                        continue;
                    }
                    let s = r + Vector3::new(nx as f64, ny as f64, nz as f64) * self.l;
                    g += real_kernel(&s, self.xi);
                }
            }
        }
        g
    }

    /// Image velocities `u_i = sum_j dG(x_i - x_j) f_j` (viscosity 1) of point forces `f` at
    /// `pos` (all within one box); the self term `j = i` included. Real-space pairs O(M^2), the
    /// reciprocal part through structure factors O(M K); rows summed in a fixed order.
    pub fn velocities(&self, pos: &[Vector3<f64>], f: &[Vector3<f64>]) -> Vec<Vector3<f64>> {
        // Structure factors S(k) = sum_j f_j exp(-i k.x_j), projected on the plane normal to k.
        let sk: Vec<(Vector3<f64>, Vector3<f64>)> = self
            .kvecs
            .par_iter()
            .map(|(k, _)| {
                let mut re = Vector3::zeros();
                let mut im = Vector3::zeros();
                for (x, fj) in pos.iter().zip(f) {
                    let ph = k.dot(x);
                    re += fj * ph.cos();
                    im -= fj * ph.sin();
                }
                let kh = k / k.norm();
                (re - kh * kh.dot(&re), im - kh * kh.dot(&im))
            })
            .collect();
        pos.par_iter()
            .map(|xi| {
                let mut u = Vector3::zeros();
                for (xj, fj) in pos.iter().zip(f) {
                    u += self.real_images(&(xi - xj)) * fj;
                }
                for ((k, c), (re, im)) in self.kvecs.iter().zip(&sk) {
                    // Re[(re + i im) exp(i k.x)]: the k and -k terms together.
                    let ph = k.dot(xi);
                    u += (re * ph.cos() - im * ph.sin()) * *c;
                }
                u
            })
            .collect()
    }
}

/// Force distribution of a body: points and forces (lattice units).
#[derive(Debug, Clone, Default)]
pub struct Distribution {
    /// Points (lattice units, unwrapped about the box centre).
    pub pos: Vec<Vector3<f64>>,
    /// Force at each point.
    pub force: Vec<Vector3<f64>>,
}

impl Distribution {
    /// Bins per-cell forces `(cell centre, force)` of a box of side `l` into cubes of side `bin`
    /// cells: each bin at the mean of its cells' centres with the sum of their forces. Cell
    /// points are taken as the minimum image about the box centre (the body sits in the middle
    /// and does not wrap). Deterministic order (bins sorted by index).
    pub fn binned(cells: &[([f64; 3], [f64; 3])], l: f64, bin: f64) -> Self {
        let c = (l - 1.0) / 2.0;
        let mut map: BTreeMap<[i64; 3], (Vector3<f64>, Vector3<f64>, usize)> = BTreeMap::new();
        for (p, f) in cells {
            let q = Vector3::from_fn(|k, _| {
                let d = p[k] - c;
                c + d - l * (d / l).round()
            });
            let key = [0, 1, 2].map(|k| (q[k] / bin).floor() as i64);
            let e = map
                .entry(key)
                .or_insert((Vector3::zeros(), Vector3::zeros(), 0));
            e.0 += q;
            e.1 += Vector3::from(*f);
            e.2 += 1;
        }
        let mut d = Distribution::default();
        for (_, (s, f, n)) in map {
            d.pos.push(s / n as f64);
            d.force.push(f);
        }
        d
    }

    /// Total force.
    pub fn total(&self) -> Vector3<f64> {
        self.force.iter().sum()
    }
}

/// Factor on the second-order estimate `(6 pi mu R du_rms)^2` in the reported estimated error:
/// calibrated on the doublet along its axis at gap 5.52 radii, 4 lattice units per radius, in
/// boxes of 1.2 and 1.5 doublet lengths, where the remainder after the correction (against the
/// same run in a box of 2 lengths) was 5.0 and 3.1 times the bare estimate (`comminute bench
/// drag --parts doublet`; see the README). Across the axis the bare estimate was already above
/// the remainder.
pub const ERROR_FACTOR: f64 = 5.0;

/// Bin side (cells) used for a box of side `l`: about `l/48`, at least one cell, so that the
/// pair sum stays at a few thousand points; the binning error is second order in the bin size
/// over the box side (`dG` varies on the scale of `l`).
pub fn bin_side(l: f64) -> f64 {
    (l / 48.0).max(1.0)
}

/// The correction of one or more runs of the same body.
#[derive(Debug, Clone)]
pub struct Correction {
    /// `C_ab = n^a . dG . n^b` over the runs given (viscosity 1, lattice units: 1/length).
    pub c: Vec<Vec<f64>>,
    /// Per run: root mean square of the non-uniform part of the image velocity over the body,
    /// per unit force (viscosity 1: 1/length).
    pub du_rms: Vec<f64>,
    /// Points in the binned distribution.
    pub points: usize,
}

/// The correction matrix for force distributions `runs` (one per drive direction, on the same
/// body) in a cube of side `l`; each distribution is normalised to unit total force along
/// its own drive direction `axes[a]`.
pub fn correction(l: f64, runs: &[&Distribution], axes: &[usize]) -> Correction {
    let g = PeriodicStokeslet::new(l);
    let n: Vec<Vec<Vector3<f64>>> = runs
        .iter()
        .zip(axes)
        .map(|(d, &a)| {
            let t = d.total()[a];
            d.force.iter().map(|f| f / t).collect()
        })
        .collect();
    let mut c = vec![vec![0.0; runs.len()]; runs.len()];
    let mut du_rms = Vec::new();
    for (b, (d, nb)) in runs.iter().zip(&n).enumerate() {
        let u = g.velocities(&d.pos, nb);
        for (a, na) in n.iter().enumerate() {
            c[a][b] = na.iter().zip(&u).map(|(p, q)| p.dot(q)).sum();
        }
        let w: Vec<f64> = nb.iter().map(|v| v.norm()).collect();
        let ws: f64 = w.iter().sum();
        let mean: Vector3<f64> = u
            .iter()
            .zip(&w)
            .map(|(v, wi)| v * *wi)
            .sum::<Vector3<f64>>()
            / ws;
        let var: f64 = u
            .iter()
            .zip(&w)
            .map(|(v, wi)| wi * (v - mean).norm_squared())
            .sum::<f64>()
            / ws;
        du_rms.push(var.sqrt());
    }
    // The exact C is symmetric (dG is); average the two estimates of the off-diagonal terms.
    for a in 0..c.len() {
        for b in 0..a {
            let s = 0.5 * (c[a][b] + c[b][a]);
            c[a][b] = s;
            c[b][a] = s;
        }
    }
    Correction {
        c,
        du_rms,
        points: runs.first().map_or(0, |d| d.pos.len()),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn self_term_is_hasimoto() {
        // Hasimoto (1959): the image velocity of a point force at its own position is
        // -2.837297 F/(6 pi mu L); the Ewald sum converges to ~1e-10, the constant is quoted to
        // 7 digits.
        let g = PeriodicStokeslet::new(10.0);
        let d = g.delta(&Vector3::zeros());
        for k in 0..3 {
            let c = d[(k, k)] * 6.0 * PI * 10.0;
            assert!((c + 2.837297).abs() < 2e-6, "{c}");
        }
        assert!(d[(0, 1)].abs() < 1e-12);
    }

    #[test]
    fn independent_of_the_splitting() {
        // The Ewald split changes only how the sum is shared between real and reciprocal
        // space: three xi give the same dG to 1e-9 of 1/L at pairs across most of the box.
        let l = 7.0;
        let rs = [
            Vector3::new(0.3, -1.1, 2.0),
            Vector3::new(5.5, 0.2, 0.1),
            Vector3::new(-4.0, 4.0, -3.5),
        ];
        let gs: Vec<_> = [4.0, 5.0, 6.5]
            .iter()
            .map(|x| PeriodicStokeslet::with_xi(l, x / l))
            .collect();
        for r in &rs {
            let d0 = gs[1].delta(r);
            for g in [&gs[0], &gs[2]] {
                assert!((g.delta(r) - d0).norm() * l < 1e-9, "{r:?}");
            }
        }
    }

    #[test]
    fn periodic_and_symmetric() {
        // G_per is periodic and dG = G_per - G_0: dG(r + L e) - dG(r) = G_0(r) - G_0(r + L e).
        let l = 6.0;
        let g = PeriodicStokeslet::new(l);
        let r = Vector3::new(-2.0, 1.0, 0.5);
        let s = r + Vector3::new(l, 0.0, 0.0);
        let oseen = |v: &Vector3<f64>| {
            let d = v.norm();
            (Matrix3::identity() + v * v.transpose() / (d * d)) / (8.0 * PI * d)
        };
        let lhs = g.delta(&s) - g.delta(&r);
        let rhs = oseen(&r) - oseen(&s);
        assert!((lhs - rhs).norm() * l < 1e-9);
        assert!((g.delta(&r) - g.delta(&-r)).norm() * l < 1e-12);
    }

    #[test]
    fn uniform_sphere_traction_gives_hasimoto_to_third_order() {
        // A sphere's Stokes traction is uniform: the mobility correction of a uniform surface
        // distribution must be Hasimoto's 2.8373 x - 4.19 x^3 (4.19 = 4 pi/3; derivation in the
        // docs). 2000 Fibonacci points of a sphere of radius 1 in a box of 8 (x = 0.125):
        // the quadrature error of the x^3 term is ~1e-3 of it; the neglected 27.4 x^6 is not in
        // the variational correction. Tolerance 2e-5 on 6 pi a C (the x^3 term is 8.2e-3).
        let (l, a, m) = (8.0, 1.0, 2000);
        let golden = PI * (3.0 - 5f64.sqrt());
        let pos: Vec<Vector3<f64>> = (0..m)
            .map(|i| {
                let z = 1.0 - 2.0 * (i as f64 + 0.5) / m as f64;
                let s = (1.0 - z * z).sqrt();
                let t = golden * i as f64;
                Vector3::new(s * t.cos(), s * t.sin(), z) * a
            })
            .collect();
        let f = vec![Vector3::new(1.0 / m as f64, 0.0, 0.0); m];
        let d = Distribution { pos, force: f };
        let c = correction(l, &[&d], &[0]);
        let x = a / l;
        let want = -(2.837297 * x - 4.0 * PI / 3.0 * x.powi(3));
        let got = 6.0 * PI * a * c.c[0][0];
        assert!((got - want).abs() < 2e-5, "{got} vs {want}");
        // Non-uniformity of the image flow over a sphere is O(x^3) per unit Stokes mobility.
        let e = (6.0 * PI * a * c.du_rms[0]).powi(2);
        assert!(e < 1e-3 * x.powi(2), "{e}");
    }
}
