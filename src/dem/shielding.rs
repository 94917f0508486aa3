//! Hydrodynamic shielding of the primaries of an aggregate, from the Rotne-Prager-Yamakawa
//! rigid-body solve of the drag module.
//!
//! Free-draining drag gives every primary `6 pi mu a (u - v)`, as if it were alone; inside an
//! aggregate the neighbours shield it, and the sum over-predicts the aggregate's friction
//! (Rh = N a instead of the RPY or LBM Rh). The correction here: for each fragment (connected
//! component of the intact bonds) held rigid and translated along each axis, the RPY solve gives
//! the force on every primary; the forces for `U = e_l` are the columns of a per-primary
//! resistance `R_i` (in units of `6 pi mu a_i`), so that `sum_i 6 pi mu a_i R_i` is the RPY
//! friction tensor of the fragment. The drag of primary i is then `6 pi mu a_i R_i (u - v)`,
//! with R_i replaced by its symmetric part without negative eigenvalues so that drag can only
//! dissipate, rescaled so that the trace of the sum (hence Rh) is the RPY one exactly; the
//! anisotropy of the sum differs from the RPY tensor's by a few per cent (see
//! [`dissipative_part`] and `tests/fracture_shielding.rs`). This is exact for the translation of a rigid fragment (to the
//! RPY's -1 ... -3 % against LBM, README "drag") and an approximation for rotation, shear and
//! deformation, where the shielding of a moving primary differs; rotational drag of each primary
//! stays free-draining (`8 pi mu a^3`). Recompute when a fragment splits.

use nalgebra::{Matrix3, Vector3};

use crate::error::{Error, Result};

/// Largest fragment (primaries) whose shielding is computed: the RPY product is O(N^2) per
/// iteration, so beyond a few thousand primaries a solve takes minutes.
pub const MAX_FRAGMENT: usize = 4096;

/// Per-primary resistances `R_i` (dimensionless, in units of `6 pi mu a_i`; identity for a lone
/// primary) of spheres at `pos` (m) with radii `r` (m), shielded within each fragment
/// (`fragment[i]` = any label shared by the primaries of one rigid fragment).
pub fn rpy_resistances(
    pos: &[Vector3<f64>],
    r: &[f64],
    fragment: &[usize],
) -> Result<Vec<Matrix3<f64>>> {
    let n = pos.len();
    let mut out = vec![Matrix3::identity(); n];
    // Group the primaries by label, in the order of their first member (deterministic).
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by_key(|&i| (fragment[i], i));
    let mut start = 0;
    while start < n {
        let label = fragment[order[start]];
        let mut end = start;
        while end < n && fragment[order[end]] == label {
            end += 1;
        }
        let members = &order[start..end];
        start = end;
        if members.len() < 2 {
            continue;
        }
        if members.len() > MAX_FRAGMENT {
            return Err(Error::input(format!(
                "drag correction rpy: a fragment of {} primaries is above the {MAX_FRAGMENT} \
                 this O(N^2) solve handles; use the free-draining drag for it",
                members.len()
            )));
        }
        // Lengths in units of the fragment's mean radius about its centroid (conditioning, as
        // in `drag::rpy::friction`).
        let a = members.iter().map(|&i| r[i]).sum::<f64>() / members.len() as f64;
        let c = members.iter().fold(Vector3::zeros(), |s, &i| s + pos[i]) / members.len() as f64;
        let p: Vec<Vector3<f64>> = members.iter().map(|&i| (pos[i] - c) / a).collect();
        let rr: Vec<f64> = members.iter().map(|&i| r[i] / a).collect();
        let mut res = vec![Matrix3::zeros(); members.len()];
        for l in 0..3 {
            let (f, _) = crate::drag::rpy::forces(&p, &rr, Vector3::ith(l, 1.0), 1e-10);
            for (k, fk) in f.iter().enumerate() {
                // Viscosity 1, speed 1, radius rr[k]: Stokes is 6 pi rr[k].
                res[k].set_column(l, &(fk / (6.0 * std::f64::consts::PI * rr[k])));
            }
        }
        // The RPY friction in units of 6 pi mu a: sum_k rr_k R_k before the clamp.
        let weighted = |m: &[Matrix3<f64>]| {
            m.iter()
                .zip(&rr)
                .fold(Matrix3::zeros(), |s, (mk, &rk)| s + mk * rk)
        };
        let friction = weighted(&res);
        let mut kept: Vec<Matrix3<f64>> = res.iter().map(dissipative_part).collect();
        // Rescale so that the trace (the orientation-averaged friction, hence Rh) is the RPY one
        // exactly; only the anisotropy keeps the clamp's error.
        let scale = friction.trace() / weighted(&kept).trace();
        for (k, &i) in members.iter().enumerate() {
            kept[k] *= scale;
            out[i] = kept[k];
        }
    }
    Ok(out)
}

/// The symmetric part of a resistance with its negative eigenvalues set to zero. Deep inside an
/// aggregate the RPY force on a primary can have a small component along the motion in some
/// direction (eigenvalues down to about -0.07 against +0.2 ... 1 on fractal aggregates); as a
/// local drag law that would feed energy into the primary's relative motion, so it is dropped,
/// and the fragment's resistances are rescaled to keep the trace of the RPY friction.
fn dissipative_part(r: &Matrix3<f64>) -> Matrix3<f64> {
    let sym = 0.5 * (r + r.transpose());
    let e = sym.symmetric_eigen();
    if e.eigenvalues.iter().all(|&l| l >= 0.0) {
        return sym;
    }
    let d = Matrix3::from_diagonal(&e.eigenvalues.map(|l| l.max(0.0)));
    e.eigenvectors * d * e.eigenvectors.transpose()
}

/// Largest eigenvalue over the resistances (dimensionless): how much faster than free-draining
/// the stiffest primary relaxes.
pub fn largest_eigenvalue(res: &[Matrix3<f64>]) -> f64 {
    res.iter()
        .map(|m| m.symmetric_eigenvalues().max())
        .fold(1.0, f64::max)
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::PI;

    #[test]
    fn touching_doublet_gets_the_closed_form_rpy_resistance() {
        // RPY at r = 2a: per sphere 8/13 along the axis, 16/23 across (see drag::rpy); CG to
        // 1e-10 on a 6x6 system: 1e-9.
        let pos = [Vector3::zeros(), Vector3::new(2e-6, 0.0, 0.0)];
        let res = rpy_resistances(&pos, &[1e-6, 1e-6], &[0, 0]).unwrap();
        for m in &res {
            assert!((m[(0, 0)] - 8.0 / 13.0).abs() < 1e-9, "{m}");
            assert!((m[(1, 1)] - 16.0 / 23.0).abs() < 1e-9, "{m}");
            assert!((m[(2, 2)] - 16.0 / 23.0).abs() < 1e-9, "{m}");
            assert!(m[(0, 1)].abs() < 1e-12);
        }
    }

    #[test]
    fn lone_primaries_and_separate_fragments_are_not_shielded_by_each_other() {
        let pos = [
            Vector3::zeros(),
            Vector3::new(2e-6, 0.0, 0.0),
            Vector3::new(0.0, 5e-6, 0.0),
        ];
        let r = [1e-6; 3];
        // Sphere 2 is its own fragment: identity, and the doublet is as if alone.
        let res = rpy_resistances(&pos, &r, &[7, 7, 3]).unwrap();
        assert_eq!(res[2], Matrix3::identity());
        assert!((res[0][(0, 0)] - 8.0 / 13.0).abs() < 1e-9);
        // Empty input.
        assert!(rpy_resistances(&[], &[], &[]).unwrap().is_empty());
        // Sum of the shares is the RPY friction of the fragment (here in units of 6 pi mu a).
        let xi = crate::drag::rpy::friction(&pos[..2], &r[..2], 1.0).friction / (6.0 * PI * 1e-6);
        let sum = res[0] + res[1];
        assert!((sum - xi).norm() < 1e-9 * xi.norm(), "{sum} vs {xi}");
    }
}
