//! LIGGGHTS `bond_style gran` of the Flexible-Fibers fork (schrummy14, commit 0fc7c5b), equation
//! for equation with its quirks (shared/reference/liggghts/BOND_GRAN.md): total linear normal
//! force in tension and compression; incremental shear force and moments projected onto the
//! current normal (magnitude kept) each step; damping type 1 on the relative velocities (not part
//! of the stress); torque of the elastic shear force with the sphere radius as lever arm; stress
//! break with |Fn| (compression counts) after the update.

use super::gran_params::{GranConstants, GranTable, LiggghtsGran};
use super::{
    BlockResponse, BlockTopology, BondEnds, BondHistory, BondLaw, BondResponse, BreakCriterion,
    HistoryBlock, SphereView,
};
use crate::dem::simd::Pack8;
use nalgebra::Vector3;

/// Projects `v` onto the plane normal to `n` and rescales it to its old magnitude.
#[inline]
fn project_plane_keep_magnitude(v: &mut Vector3<f64>, n: &Vector3<f64>) {
    let old2 = v.norm_squared();
    *v -= v.dot(n) * n;
    let new2 = v.norm_squared();
    if new2 > 0.0 {
        // One square root for the ratio of the magnitudes.
        *v *= (old2 / new2).sqrt();
    }
}

impl BondLaw for LiggghtsGran {
    type Constants = GranConstants;
    type Table = GranTable;

    fn constants(&self, r_i: f64, r_j: f64, m_i: f64, m_j: f64, l0: f64) -> GranConstants {
        let s = self.section(r_i, r_j);
        let kn = self.youngs_pa * s.a / l0;
        let kt = self.shear_pa * s.a / l0;
        let ktor = self.shear_pa * s.j / l0;
        let kben = self.youngs_pa * s.i / l0;
        let me = m_i * m_j / (m_i + m_j);
        let (ji, jj) = (0.4 * m_i * r_i * r_i, 0.4 * m_j * r_j * r_j);
        let js = ji * jj / (ji + jj);
        let b2 = 2.0 * self.beta;
        GranConstants {
            kn,
            kt,
            ktor,
            kben,
            damp_n: b2 * (me * kn).sqrt(),
            damp_t: b2 * (me * kt).sqrt(),
            damp_tor: b2 * (js * ktor).sqrt(),
            damp_ben: b2 * (js * kben).sqrt(),
            inv_a: 1.0 / s.a,
            half_inv_kt: 0.5 / kt,
            half_inv_ktor: 0.5 / ktor,
            half_inv_kben: 0.5 / kben,
            lever_over_j: (s.r_out - s.r_in) / s.j,
        }
    }

    // Inlined into the engine's bond loop, so that what a caller does not use (the energies
    // when the budget is off) is not computed.
    #[inline(always)]
    fn evaluate(
        &self,
        c: &GranConstants,
        e: &BondEnds,
        h: BondHistory<'_>,
        dt: f64,
    ) -> BondResponse {
        let GranConstants {
            kn, kt, ktor, kben, ..
        } = *c;
        let r = e.d.norm();
        // One division for the three components (the last bits differ from `d / r`).
        let n = e.d * (1.0 / r);
        let vn = e.v_rel.dot(&n) * n;
        let vt = e.v_rel - vn;
        let vtr = vt - (e.r_i * e.omega_i + e.r_j * e.omega_j).cross(&n);
        let w = e.omega_i - e.omega_j;
        let wn = w.dot(&n) * n;
        let wt = w - wn;

        let f_n = -kn * (r - h.l0) * n;
        project_plane_keep_magnitude(h.ft, &n);
        *h.ft += -kt * vtr * dt;
        // Twisting moment: onto n, magnitude kept, sign from the projection.
        let mn_mag = h.mn.norm();
        let proj = h.mn.dot(&n);
        *h.mn = if proj != 0.0 {
            mn_mag * proj.signum() * n
        } else {
            Vector3::zeros()
        };
        *h.mn += -ktor * wn * dt;
        project_plane_keep_magnitude(h.mt, &n);
        *h.mt += -kben * wt * dt;

        let f_d = -c.damp_n * vn - c.damp_t * vtr;
        let m_d = -c.damp_tor * wn - c.damp_ben * wt;

        let f = f_n + *h.ft;
        let t = -n.cross(h.ft);
        let m = *h.mn + *h.mt;
        // abs(kn (r - L0)) is the magnitude of f_n without a square root.
        let sigma = (kn * (r - h.l0)).abs() * c.inv_a + 2.0 * h.mt.norm() * c.lever_over_j;
        let tau = h.ft.norm() * c.inv_a + h.mn.norm() * c.lever_over_j;
        let broke = if sigma > self.sigma_max_pa {
            Some(BreakCriterion::Sigma)
        } else if tau > self.tau_max_pa {
            Some(BreakCriterion::Tau)
        } else {
            None
        };
        let elastic_energy = 0.5 * kn * (r - h.l0).powi(2)
            + h.ft.norm_squared() * c.half_inv_kt
            + h.mn.norm_squared() * c.half_inv_ktor
            + h.mt.norm_squared() * c.half_inv_kben;
        BondResponse {
            force_i: f + f_d,
            torque_i: e.r_i * t + m + m_d,
            torque_j: e.r_j * t - m - m_d,
            broke,
            sigma,
            tau,
            elastic_energy,
            // Power of the damping force and moment on the relative motion (the shear damping
            // acts at the centres, so on v_t, not v_tr: the model's own bookkeeping).
            dissipated: -(f_d.dot(&e.v_rel) + m_d.dot(&w)) * dt,
            contact: super::ContactEnergies::default(),
        }
    }

    // The batched kernel: the same numbers as `evaluate_one_by_one`, eight bonds at a time.
    #[inline(always)]
    fn evaluate_block<P: Pack8, const ENERGY: bool>(
        &self,
        table: &GranTable,
        b0: usize,
        topo: BlockTopology<'_>,
        spheres: &SphereView<'_>,
        hist: &mut HistoryBlock,
        dt: f64,
        out: &mut BlockResponse,
    ) {
        super::gran_lanes::evaluate_block::<P, ENERGY>(
            self, table, b0, topo, spheres, hist, dt, out,
        );
    }

    fn stiffness(&self, r_i: f64, r_j: f64, l0: f64) -> (f64, f64) {
        let s = self.section(r_i, r_j);
        let kn = self.youngs_pa * s.a / l0;
        let kt = self.shear_pa * s.a / l0;
        let krot = (self.shear_pa * s.j / l0).max(self.youngs_pa * s.i / l0);
        // The shear spring also turns the spheres, with their radius as lever arm.
        (kn.max(kt), krot + kt * r_i.max(r_j) * (r_i + r_j))
    }

    fn damping_ratio(&self) -> f64 {
        self.beta
    }
}
