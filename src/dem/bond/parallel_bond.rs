//! Parallel bond of Potyondy & Cundall (2004, Int. J. Rock Mech. Min. Sci. 41, 1329), with an
//! objective incremental update: every step the stored shear force and moments are carried along
//! by the rotation of the bond normal and by the pair's mean spin about it, so a rigid rotation of
//! the pair leaves them unchanged in the pair's frame (the LIGGGHTS bond only projects them).
//!
//! Stiffness per area `kn = E/L0`, `ks = G/L0` on a disc of radius `R = lambda min(Ri, Rj)`:
//! normal force `kn A (L0 - r)` (total), increments `dFs = -ks A dUs`, `dMn = -ks J dtheta_n`,
//! `dMs = -kn I dtheta_s`. Breaks when the peripheral tensile stress `T/A + |Ms| R/I` (tension
//! positive: compression does not break it) reaches sigma_c or `|Fs|/A + |Mn| R/J` reaches
//! tau_c. Lever arms split the centre distance in proportion to the radii, so forces and torques
//! conserve angular momentum. Damping as LIGGGHTS damp_type 1 (`2 beta sqrt(m k)` on the relative
//! velocities), not part of the stress.

use super::{BondEnds, BondHistory, BondLaw, BondResponse, BreakCriterion};
use nalgebra::{Unit, UnitQuaternion, Vector3};
use std::f64::consts::PI;

/// Parameters of a parallel bond (SI units).
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ParallelBond {
    /// Bond radius multiplier lambda: R = lambda min(Ri, Rj).
    pub radius_factor: f64,
    /// Bond Young's modulus (Pa).
    pub youngs_pa: f64,
    /// Bond shear modulus (Pa).
    pub shear_pa: f64,
    /// Damping ratio beta (0 = undamped).
    pub beta: f64,
    /// Tensile strength sigma_c (Pa).
    pub sigma_c_pa: f64,
    /// Shear strength tau_c (Pa).
    pub tau_c_pa: f64,
}

/// Per-bond constants of a parallel bond.
#[derive(Debug, Clone, Copy)]
pub struct ParallelConstants {
    kn: f64,
    ks: f64,
    ktor: f64,
    kben: f64,
    damp_n: f64,
    damp_s: f64,
    damp_tor: f64,
    damp_ben: f64,
    area: f64,
    radius: f64,
    i_area: f64,
    j_polar: f64,
    /// Fraction of the centre distance from sphere i to the contact point.
    lever_i: f64,
}

/// Rotates `v` by `q` (a small rotation of the bond frame).
#[inline]
fn carry(q: &UnitQuaternion<f64>, v: &mut Vector3<f64>) {
    *v = q * *v;
}

impl BondLaw for ParallelBond {
    type Constants = ParallelConstants;
    type Table = Vec<ParallelConstants>;

    fn constants(&self, r_i: f64, r_j: f64, m_i: f64, m_j: f64, l0: f64) -> ParallelConstants {
        let radius = self.radius_factor * r_i.min(r_j);
        let area = PI * radius * radius;
        let i_area = PI * radius.powi(4) / 4.0;
        let j_polar = 2.0 * i_area;
        let (kn_a, ks_a) = (self.youngs_pa / l0, self.shear_pa / l0);
        let (kn, ks, ktor, kben) = (kn_a * area, ks_a * area, ks_a * j_polar, kn_a * i_area);
        let me = m_i * m_j / (m_i + m_j);
        let (ji, jj) = (0.4 * m_i * r_i * r_i, 0.4 * m_j * r_j * r_j);
        let js = ji * jj / (ji + jj);
        let b2 = 2.0 * self.beta;
        ParallelConstants {
            kn,
            ks,
            ktor,
            kben,
            damp_n: b2 * (me * kn).sqrt(),
            damp_s: b2 * (me * ks).sqrt(),
            damp_tor: b2 * (js * ktor).sqrt(),
            damp_ben: b2 * (js * kben).sqrt(),
            area,
            radius,
            i_area,
            j_polar,
            lever_i: r_i / (r_i + r_j),
        }
    }

    // Inlined into the engine's bond loop, so that what a caller does not use (the energies
    // when the budget is off) is not computed.
    #[inline(always)]
    fn evaluate(
        &self,
        c: &ParallelConstants,
        e: &BondEnds,
        h: BondHistory<'_>,
        dt: f64,
    ) -> BondResponse {
        let r = e.d.norm();
        // n points from j to i; sphere i's contact point is at lever_i r toward j.
        let n = e.d / r;
        let (d_i, d_j) = (c.lever_i * r, (1.0 - c.lever_i) * r);
        // Carry the history with the frame: the rotation taking the old normal to the new one,
        // then the mean spin of the pair about the new normal over the step.
        if h.n_prev.norm_squared() > 0.0 {
            let turn = UnitQuaternion::rotation_between(h.n_prev, &n)
                .unwrap_or_else(UnitQuaternion::identity);
            let spin = 0.5 * (e.omega_i + e.omega_j).dot(&n) * dt;
            let q = UnitQuaternion::from_axis_angle(&Unit::new_unchecked(n), spin) * turn;
            carry(&q, h.ft);
            carry(&q, h.mn);
            carry(&q, h.mt);
        }
        *h.n_prev = n;
        let vn = e.v_rel.dot(&n) * n;
        // Relative velocity of the contact points.
        let vs = e.v_rel - vn - (d_i * e.omega_i + d_j * e.omega_j).cross(&n);
        let w = e.omega_i - e.omega_j;
        let wn = w.dot(&n) * n;
        let ws = w - wn;
        // Keep the increments in the bond plane / along the axis after the carry.
        *h.ft -= h.ft.dot(&n) * n;
        *h.ft += -c.ks * vs * dt;
        *h.mn = h.mn.dot(&n) * n - c.ktor * wn * dt;
        *h.mt -= h.mt.dot(&n) * n;
        *h.mt += -c.kben * ws * dt;
        let tension = c.kn * (r - h.l0);
        let f_n = -tension * n;
        let f_d = -c.damp_n * vn - c.damp_s * vs;
        let m_d = -c.damp_tor * wn - c.damp_ben * ws;
        let f = f_n + *h.ft + f_d;
        // Torques of the shear force about each centre, arms to the contact point.
        let arm_t = -n.cross(h.ft);
        let arm_d = -n.cross(&(c.damp_s * -vs));
        let m = *h.mn + *h.mt;
        let sigma = tension / c.area + h.mt.norm() * c.radius / c.i_area;
        let tau = h.ft.norm() / c.area + h.mn.norm() * c.radius / c.j_polar;
        let broke = if sigma >= self.sigma_c_pa {
            Some(BreakCriterion::Sigma)
        } else if tau >= self.tau_c_pa {
            Some(BreakCriterion::Tau)
        } else {
            None
        };
        let elastic_energy = 0.5 * c.kn * (r - h.l0).powi(2)
            + 0.5 * h.ft.norm_squared() / c.ks
            + 0.5 * h.mn.norm_squared() / c.ktor
            + 0.5 * h.mt.norm_squared() / c.kben;
        BondResponse {
            force_i: f,
            torque_i: d_i * (arm_t + arm_d) + m + m_d,
            torque_j: d_j * (arm_t + arm_d) - m - m_d,
            broke,
            sigma,
            tau,
            elastic_energy,
            // The damping acts at the contact points, so its power is on the contact-point
            // velocities: -(F_d . v_s + F_dn . v_n) - M_d . w.
            dissipated: (c.damp_n * vn.norm_squared() + c.damp_s * vs.norm_squared() - m_d.dot(&w))
                * dt,
            contact: super::ContactEnergies::default(),
        }
    }

    fn stiffness(&self, r_i: f64, r_j: f64, l0: f64) -> (f64, f64) {
        let c = self.constants(r_i, r_j, 1.0, 1.0, l0);
        let arm = r_i.max(r_j);
        (
            c.kn.max(c.ks),
            c.ktor.max(c.kben) + c.ks * arm * (r_i + r_j),
        )
    }

    fn damping_ratio(&self) -> f64 {
        self.beta
    }
}
