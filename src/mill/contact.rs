//! The mill's Hertz-Mindlin force: the same arithmetic as
//! [`crate::dem::contact::HertzMindlin::force`] (LIGGGHTS `hertz tangential history`), operation
//! for operation, so forces and histories are bit-identical, without what the mill never reads
//! (the dissipated energy and the history artifact of the engine's energy budget) and with the
//! law's constant factors (`4/3 Y*`, `8 G*`, `2 Y*`, `-2 sqrt(5/6)`, `sqrt(4 G*/Y*)`) computed
//! once instead of per contact (two square roots less per contact). Why here and not in
//! `src/dem`: the engine's version keeps the energy budget its tests check; the mill runs tens of
//! millions of contacts per second of simulated time and needs none of it.

use crate::dem::contact::{ContactHistory, HertzMindlin, PairGeometry};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// State of one contact (bead-bead or bead-wall) kept for its lifetime; one cache line.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
#[repr(align(64))]
pub struct ContactState {
    /// Tangential history.
    pub hist: ContactHistory,
    /// `beta_e` of this contact (wet restitution set at onset).
    pub beta: f64,
    /// Normal approach speed at onset (m/s).
    pub onset_vn: f64,
    /// Largest overlap so far (m).
    pub max_delta: f64,
    /// Step of onset.
    pub onset_step: u64,
}

/// [`HertzMindlin`] with its constant factors precomputed.
#[derive(Debug, Clone, Copy)]
pub struct LeanHertz {
    /// `4/3 Y*` (Pa).
    pub(crate) k_n: f64,
    /// `8 G*` (Pa).
    pub(crate) k_t: f64,
    /// `2 Y*` (Pa).
    pub(crate) s_n: f64,
    /// `-2 sqrt(5/6)` (-).
    pub(crate) c: f64,
    /// `sqrt(4 G*/Y*)` (-).
    pub(crate) t_over_n: f64,
    /// Coulomb friction coefficient (-).
    pub(crate) friction: f64,
    /// Clamp an attractive normal force to zero.
    pub(crate) limit_force: bool,
}

/// What the mill reads of a contact force.
#[derive(Debug, Clone, Copy)]
pub struct LeanForce {
    /// Force on the first body (N).
    pub force: V3,
    /// Its tangential part (N).
    pub tangential: V3,
    /// Elastic energy in the contact (J).
    pub elastic_energy: f64,
}

impl LeanHertz {
    /// The constants of `law`.
    pub fn new(law: &HertzMindlin) -> Self {
        Self {
            k_n: 4.0 / 3.0 * law.y_eff,
            k_t: 8.0 * law.g_eff,
            s_n: 2.0 * law.y_eff,
            c: -2.0 * (5.0f64 / 6.0).sqrt(),
            t_over_n: (4.0 * law.g_eff / law.y_eff).sqrt(),
            friction: law.friction,
            limit_force: law.limit_force,
        }
    }

    /// The force of a contact with restitution parameter `beta` (as `HertzMindlin::force` with
    /// `law.beta = beta`), advancing the tangential history over `dt` (s).
    #[inline]
    pub fn force(
        &self,
        beta: f64,
        g: &PairGeometry,
        hist: &mut ContactHistory,
        dt: f64,
    ) -> LeanForce {
        let shear = &mut hist.shear;
        let sqrt_rd = (g.r_eff * g.delta).sqrt();
        let kn = self.k_n * sqrt_rd;
        let kt = self.k_t * sqrt_rd;
        let sn = self.s_n * sqrt_rd;
        let gamma_n = self.c * beta * (sn * g.m_eff).sqrt();
        let gamma_t = gamma_n * self.t_over_n;
        let vn = g.v_rel.dot(&g.n);
        let mut fn_mag = kn * g.delta - gamma_n * vn;
        if self.limit_force && fn_mag < 0.0 {
            fn_mag = 0.0;
        }
        let vt = g.v_rel - vn * g.n;
        let vtr = vt - g.w_lever.cross(&g.n);
        *shear += vtr * dt;
        *shear -= shear.dot(&g.n) * g.n;
        hist.kt = kt;
        let mut ft = -kt * *shear;
        let ft_friction = self.friction * fn_mag.abs();
        let shrsq = shear.norm_squared();
        if kt * kt * shrsq > ft_friction * ft_friction {
            if shrsq != 0.0 {
                ft *= ft_friction / (kt * shrsq.sqrt());
                *shear = -ft / kt;
            } else {
                ft = V3::zeros();
            }
        } else {
            ft -= gamma_t * vtr;
        }
        LeanForce {
            force: fn_mag * g.n + ft,
            tangential: ft,
            elastic_energy: 0.4 * kn * g.delta * g.delta + 0.5 * kt * hist.shear.norm_squared(),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lean_force_is_the_engine_force_bit_for_bit() {
        // Random contacts (sticking and sliding, approaching and receding, several steps of
        // history) through both versions: forces and histories must agree exactly.
        let mut s = 99u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for &(e, mu) in &[(0.5, 0.3), (0.9, 0.05), (0.1, 1.0)] {
            let mut law = HertzMindlin::new(1e8, 0.3, e, mu);
            let lean = LeanHertz::new(&law);
            for _ in 0..500 {
                let n = V3::new(rnd(), rnd(), rnd()).normalize();
                let mut h1 = ContactHistory::default();
                let mut h2 = h1;
                for _ in 0..5 {
                    let g = PairGeometry {
                        n,
                        delta: 1e-5 * (rnd() + 0.6),
                        r_eff: 5e-4,
                        m_eff: 1.2e-5,
                        v_rel: V3::new(rnd(), rnd(), rnd()),
                        w_lever: 1e-3 * V3::new(rnd(), rnd(), rnd()) * 100.0,
                    };
                    let beta = law.beta * (1.0 + 0.1 * rnd());
                    law.beta = beta;
                    let a = law.force(&g, &mut h1, 5e-6);
                    let b = lean.force(beta, &g, &mut h2, 5e-6);
                    assert_eq!(a.force, b.force);
                    assert_eq!(a.tangential, b.tangential);
                    assert_eq!(a.elastic_energy, b.elastic_energy);
                    assert_eq!(h1, h2);
                }
            }
        }
    }
}
