//! Squeeze-film lubrication between approaching beads, before they touch (DESIGN 3.4: the
//! Reynolds lubrication force `F = 6 pi mu R_eff^2 v / h` cut off at a minimum gap).
//!
//! The wet restitution `e_dry exp(-35/St)` acts on a collision once the beads touch; what the
//! fluid does before that, slowing the approach, is this force. It is the normal, singular
//! (1/h) term of the lubrication resistance of two spheres (Jeffrey 1982; the tangential and
//! rotational terms go as ln(1/h) and are left out), acting only for surface gaps
//! `0 < h < h_max`, regularised below `h_min` (surface roughness; Ness & Sun 2015 use
//! `h_max = 0.05 a`, `h_min = 0.001 a`, the defaults here with `a` the pair's mean radius
//! `2 R_eff`). Far from contact the beads feel only their own drag. Approaching beads lose
//! `K (ln(h_max/h_min) + 1)` of their normal relative speed, `K = 6 pi mu R_eff^2 / m_eff`,
//! so slow collisions in a viscous fluid never reach contact: that is how the stress energy
//! falls with viscosity.

use super::particles::Particles;
use super::rheology::{PowerLaw, Viscosity};
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// Lubrication range and cut-off as fractions of a pair's mean radius `2 R_eff` (-).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Lubrication {
    /// Dynamic viscosity of the fluid (Pa s): of a Newtonian suspension, or the low-shear
    /// plateau of a power-law one.
    pub viscosity_pa_s: f64,
    /// Shear-thinning power law above `viscosity_pa_s` (`None`: Newtonian). The film then
    /// resists at its apparent viscosity at the approach speed over the gap, `|v_n| / h`.
    #[serde(default)]
    pub power_law: Option<PowerLaw>,
    /// Gap below which the force acts, over the mean radius (-).
    pub range_over_radius: f64,
    /// Gap below which the force stays at its value at that gap, over the mean radius (-).
    pub cutoff_over_radius: f64,
}

impl Lubrication {
    /// Defaults (Ness & Sun 2015): range 0.05, cut-off 0.001 of the mean radius.
    pub const DEFAULT_RANGE: f64 = 0.05;
    /// See [`Self::DEFAULT_RANGE`].
    pub const DEFAULT_CUTOFF: f64 = 0.001;

    /// The force on bead i (N) for centre distance vector `d = x_i - x_j` (m), radii (m) and
    /// relative velocity `v = v_i - v_j` (m/s); zero outside `0 < h < h_max`.
    #[inline]
    pub fn force(&self, d: [f64; 3], ri: f64, rj: f64, v: [f64; 3]) -> Option<[f64; 3]> {
        let r2 = d[0] * d[0] + d[1] * d[1] + d[2] * d[2];
        let rs = ri + rj;
        let reff = ri * rj / rs;
        let a = 2.0 * reff;
        let reach = rs + self.range_over_radius * a;
        if r2 >= reach * reach || r2 <= rs * rs {
            return None;
        }
        let r = r2.sqrt();
        let h = (r - rs).max(self.cutoff_over_radius * a);
        let inv = 1.0 / r;
        let n = [d[0] * inv, d[1] * inv, d[2] * inv];
        let vn = v[0] * n[0] + v[1] * n[1] + v[2] * n[2];
        let mu = Viscosity {
            low_shear_pa_s: self.viscosity_pa_s,
            power_law: self.power_law,
        }
        .at(vn.abs() / h);
        let c = 6.0 * std::f64::consts::PI * mu * reff * reff / h;
        let f = -c * vn;
        Some([f * n[0], f * n[1], f * n[2]])
    }

    /// Largest gap (m) at which a pair of beads of radius up to `r_max` (m) interacts.
    pub fn range_m(&self, r_max: f64) -> f64 {
        self.range_over_radius * r_max
    }

    /// Explicit-update stability number `c_max dt / m_eff` of the stiffest pair (cut-off gap) for
    /// beads of radius `r` (m) and mass `m` (kg): the relative normal velocity is damped by
    /// `1 - that` per step, so it must stay well below 1 (the scene check refuses above 0.5).
    /// At the low-shear viscosity, which a shear-thinning film never exceeds.
    pub fn stability_number(&self, r: f64, m: f64, dt: f64) -> f64 {
        let reff = 0.5 * r;
        let h = self.cutoff_over_radius * r;
        let c = 6.0 * std::f64::consts::PI * self.viscosity_pa_s * reff * reff / h;
        c * dt / (0.5 * m)
    }

    /// Normal relative speed (m/s) that a head-on approach from `h_max` loses before contact,
    /// `K (ln(h_max/h_min) + 1)`, for two beads of radius `r` (m) and mass `m` (kg), when it is
    /// smaller than the approach speed (otherwise the beads stop before touching); Newtonian, at
    /// `viscosity_pa_s`.
    pub fn approach_loss(&self, r: f64, m: f64) -> f64 {
        let reff = 0.5 * r;
        let k = 6.0 * std::f64::consts::PI * self.viscosity_pa_s * reff * reff / (0.5 * m);
        k * ((self.range_over_radius / self.cutoff_over_radius).ln() + 1.0)
    }
}

/// Pairs per rayon task of [`Lubrication::add_near`].
const CHUNK: usize = 1024;

impl Lubrication {
    /// Adds the squeeze-film force of the near pairs `near` (indices into `pairs`, in order) to
    /// `p.force`, in pair order (from `parallel_from` near pairs per pair on the rayon pool into
    /// `scratch`, then summed in pair order: the same numbers for any thread count).
    pub fn add_near(
        &self,
        pairs: &[(u32, u32)],
        near: &[u32],
        p: &mut Particles,
        scratch: &mut Vec<Option<[f64; 3]>>,
        parallel_from: usize,
    ) {
        let nn = near.len();
        let eval = |p: &Particles, k: u32| {
            let (i, j) = (pairs[k as usize].0 as usize, pairs[k as usize].1 as usize);
            let d = p.pos[i] - p.pos[j];
            let v = p.vel[i] - p.vel[j];
            self.force([d.x, d.y, d.z], p.radius[i], p.radius[j], [v.x, v.y, v.z])
                .map(|f| (i, j, f))
        };
        if nn >= parallel_from {
            scratch.resize(nn, None);
            let q = &*p;
            scratch
                .par_chunks_mut(CHUNK)
                .zip(near.par_chunks(CHUNK))
                .for_each(|(out, ks)| {
                    for (o, &k) in out.iter_mut().zip(ks) {
                        *o = eval(q, k).map(|(_, _, f)| f);
                    }
                });
            for (t, f) in scratch.iter().enumerate() {
                if let Some(f) = f {
                    let k = near[t] as usize;
                    let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
                    let f = Vector3::new(f[0], f[1], f[2]);
                    p.force[i] += f;
                    p.force[j] -= f;
                }
            }
        } else {
            // Few near pairs: each force is added as soon as it is made (same order, no buffer).
            for &k in near {
                if let Some((i, j, f)) = eval(p, k) {
                    let f = Vector3::new(f[0], f[1], f[2]);
                    p.force[i] += f;
                    p.force[j] -= f;
                }
            }
        }
    }
}
