//! The suspension around the spheres of a wet scene (a mill): its modelled flow, the drag and
//! buoyancy it exerts, the collision Stokes number and the wet restitution that sets each
//! contact's damping at its onset, and the squeeze-film lubrication of close approaches.

use super::contact::beta_of_restitution;
use super::contact::touching::OnsetBeta;
use super::contact::wet::{bead_stokes, wet_restitution};
use super::lubrication::Lubrication;
use super::particles::Particles;
use super::rheology::{PowerLaw, Viscosity};
use nalgebra::Vector3;
use rayon::prelude::*;

type V3 = Vector3<f64>;

/// The wet part of a scene: drag toward a modelled flow, buoyancy, wet restitution,
/// lubrication.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct WetModel {
    /// Dynamic viscosity (Pa s): of a Newtonian suspension, or the low-shear plateau of a
    /// power-law one.
    pub viscosity_pa_s: f64,
    /// Shear-thinning power law above `viscosity_pa_s` (`None`: Newtonian; see
    /// [`crate::dem::rheology`]).
    #[serde(default)]
    pub power_law: Option<PowerLaw>,
    /// Fluid density (kg/m3).
    pub density_kg_m3: f64,
    /// Fluid angular velocity inside the disc radius as a fraction of the stirrer's (-): the
    /// modelled flow is `u_theta = f omega r` for `r <= r_disc`, decaying linearly to zero at the
    /// chamber wall.
    pub swirl_fraction: f64,
    /// Disc (tip) radius (m).
    pub disc_radius_m: f64,
    /// Chamber radius (m).
    pub chamber_radius_m: f64,
    /// Reduce the restitution per collision by `exp(-35/St)` (DESIGN 3.4).
    pub wet_restitution: bool,
    /// Squeeze-film lubrication between approaching beads before contact (`None`: off).
    pub lubrication: Option<Lubrication>,
}

impl WetModel {
    /// The suspension's viscosity law.
    #[inline]
    pub fn viscosity(&self) -> Viscosity {
        Viscosity {
            low_shear_pa_s: self.viscosity_pa_s,
            power_law: self.power_law,
        }
    }

    /// Modelled fluid velocity at `x` for a stirrer at `omega` (rad/s about +z) (m/s).
    #[inline]
    pub fn fluid_velocity(&self, x: &V3, omega: f64) -> V3 {
        let r = (x.x * x.x + x.y * x.y).sqrt();
        if r == 0.0 {
            return V3::zeros();
        }
        let rd = self.disc_radius_m;
        let u = if r <= rd {
            self.swirl_fraction * omega * r
        } else {
            let w = ((self.chamber_radius_m - r) / (self.chamber_radius_m - rd)).clamp(0.0, 1.0);
            self.swirl_fraction * omega * rd * w
        };
        V3::new(-x.y / r * u, x.x / r * u, 0.0)
    }

    /// Force and torque of the suspension on a sphere of radius `r` (m) and mass `m` (kg) at
    /// `x` (m) moving at `v` (m/s) and spinning at `w` (rad/s), a stirrer turning at `omega`
    /// (rad/s about +z) and gravity `g` (m/s^2): weight less buoyancy, Schiller-Naumann drag
    /// toward the modelled flow (Re < 800) and rotational Stokes drag (N, N m). A power-law
    /// suspension drags at its apparent viscosity at the slip speed over the diameter, and
    /// resists the spin at its viscosity at the spin rate.
    #[inline]
    #[allow(clippy::too_many_arguments)]
    pub fn force(&self, x: &V3, v: &V3, w: &V3, r: f64, m: f64, omega: f64, g: &V3) -> (V3, V3) {
        let vol = 4.0 / 3.0 * std::f64::consts::PI * r.powi(3);
        let d = 2.0 * r;
        let du = self.fluid_velocity(x, omega) - v;
        let visc = self.viscosity();
        let (mu, mu_spin) = (visc.at(du.norm() / d), visc.at(w.norm()));
        let re = self.density_kg_m3 * du.norm() * d / mu;
        let c = 3.0 * std::f64::consts::PI * mu * d * (1.0 + 0.15 * re.powf(0.687));
        let f = (m - self.density_kg_m3 * vol) * g + c * du;
        (f, -8.0 * std::f64::consts::PI * mu_spin * r.powi(3) * w)
    }

    /// Collision Stokes number `(rho_b + rho_f/2) v d / (9 mu)` of a bead of density `rho_b`,
    /// diameter `d` hitting at normal speed `v` (a power-law suspension at its apparent
    /// viscosity at `v / d`).
    #[inline]
    pub fn stokes(&self, rho_b: f64, d: f64, v: f64) -> f64 {
        bead_stokes(rho_b, self.density_kg_m3, v, d, self.viscosity().at(v / d))
    }
}

/// Gravity and the suspension around the spheres: what a mill's beads feel besides their
/// contacts. The body forces (weight, with buoyancy and drag toward the modelled flow when wet)
/// are the first forces of a step, with each sphere's external force when `external_force` is
/// on; when wet, the suspension also sets each contact's damping at its onset ([`WetOnset`])
/// and lubricates close approaches.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Medium {
    /// Gravity (m/s2).
    pub gravity_m_s2: V3,
    /// The suspension (`None`: dry).
    pub wet: Option<WetModel>,
    /// Dry restitution of the contacts (-), which the wet restitution reduces.
    pub dry_restitution: f64,
    /// Add each sphere's `external_force` to its body forces (off for a scene without external
    /// forces, such as the mill: a pass less over memory each step).
    pub external_force: bool,
}

impl Medium {
    /// The wet restitution's onset damping, when the suspension has it on.
    pub fn onset(&self) -> Option<WetOnset> {
        self.wet.filter(|w| w.wet_restitution).map(|wet| WetOnset {
            wet,
            e_dry: self.dry_restitution,
        })
    }

    /// The lubrication of close approaches, when the suspension has it on.
    pub fn lubrication(&self) -> Option<Lubrication> {
        self.wet.and_then(|w| w.lubrication)
    }
}

/// The wet restitution as the damping of each contact at its onset: `beta_e` of
/// `e_dry exp(-35/St)` at the contact's collision Stokes number (the capture stage's law without
/// its cut-off below the critical Stokes number: the mill's contacts keep their small rebound).
#[derive(Debug, Clone, Copy)]
pub struct WetOnset {
    /// The suspension.
    pub wet: WetModel,
    /// Dry restitution (-).
    pub e_dry: f64,
}

impl OnsetBeta for WetOnset {
    #[inline]
    fn beta(&self, radius_m: f64, mass_kg: f64, vn_m_s: f64) -> f64 {
        let rho = mass_kg / (4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3));
        let st = self.wet.stokes(rho, 2.0 * radius_m, vn_m_s.abs());
        if st <= 0.0 {
            return -1.0;
        }
        beta_of_restitution(wet_restitution(self.e_dry, st, 0.0))
    }
}

/// Spheres per rayon task of [`body_forces`].
const CHUNK: usize = 1024;

/// Sets the force and torque of every sphere of `p` to what gravity `g` (m/s^2) and the
/// suspension `wet` exert on it (weight only when dry; see [`WetModel::force`]) for a stirrer
/// turning at `omega` (rad/s about +z), with its external force when `external` is on: the
/// first forces of a step. From `parallel_from`
/// spheres on the rayon pool (per sphere: the same numbers on any thread count).
pub fn body_forces(
    p: &mut Particles,
    g: &V3,
    wet: Option<&WetModel>,
    omega: f64,
    external: bool,
    parallel_from: usize,
) {
    let n = p.len();
    let Particles {
        pos,
        vel,
        omega: spin,
        force,
        torque,
        radius,
        mass,
        external_force: ext,
        ..
    } = p;
    let (pos, vel, spin, radius, mass, ext) = (&*pos, &*vel, &*spin, &*radius, &*mass, &*ext);
    let one = |k: usize, f: &mut V3, t: &mut V3| match wet {
        None => {
            *f = mass[k] * g;
            *t = V3::zeros();
            if external {
                *f += ext[k];
            }
        }
        Some(w) => {
            (*f, *t) = w.force(&pos[k], &vel[k], &spin[k], radius[k], mass[k], omega, g);
            if external {
                *f += ext[k];
            }
        }
    };
    if n >= parallel_from {
        force
            .par_chunks_mut(CHUNK)
            .zip(torque.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, (fs, ts))| {
                for (j, (f, t)) in fs.iter_mut().zip(ts.iter_mut()).enumerate() {
                    one(c * CHUNK + j, f, t);
                }
            });
    } else {
        for (k, (f, t)) in force.iter_mut().zip(torque.iter_mut()).enumerate() {
            one(k, f, t);
        }
    }
}
