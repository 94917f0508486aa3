//! `fix ID G check/timestep/gran N fr fh [vmax V]`: every N steps, the time step as fractions
//! of the Rayleigh time and of an estimate of the Hertz contact time, and the distance the
//! fastest relative motion covers in a step as a fraction of the neighbour skin, as
//! LIGGGHTS's `FixCheckTimestepGran` computes them; read as `f_ID[1..3]` (0 before the first
//! check).
//!
//! Rayleigh time: the least over the group's atoms of `pi r sqrt(rho / G) / (0.1631 nu +
//! 0.8766)`, `G = Y / (2 (1 + nu))`. The fastest relative speed: `max(2 v, v + v_mesh)` of
//! the group's fastest atom (or `vmax` when larger) and the fastest moving mesh node. Hertz
//! time: the least over the atoms of `2.87 (m^2 / (r/2 Y*^2 v_rel))^(1/5)` with the atom's own
//! mass `m`.

use super::*;

/// One `fix check/timestep/gran`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct CheckTimestep {
    id: String,
    group: String,
    every: u64,
    vmax_user_m_s: f64,
    /// dt / Rayleigh time, dt / Hertz time, v_rel dt / skin.
    values: [f64; 3],
}

impl CheckTimestep {
    /// The fix's id.
    pub(super) fn id(&self) -> &str {
        &self.id
    }
}

impl Interp<'_> {
    /// `fix ID G check/timestep/gran N fraction_rayleigh fraction_hertz [vmax V] [warn ...]`.
    pub(super) fn fix_check_timestep(&mut self, id: &str, w: &[String]) -> Result<()> {
        let every = self.int(self.arg(w, 4, "check interval")?)?;
        if every == 0 {
            return Err(self.err("fix check/timestep/gran interval 0"));
        }
        for k in [5, 6] {
            self.num(self.arg(w, k, "fraction limit")?)?;
        }
        let mut vmax = 0.0;
        let mut k = 7;
        while k < w.len() {
            match w[k].as_str() {
                "vmax" => {
                    vmax = self.num(self.arg(w, k + 1, "vmax")?)?;
                    k += 2;
                }
                "warn" | "error" => k += 2,
                other => {
                    return Err(self.err(format!(
                        "fix check/timestep/gran keyword '{other}' (vmax, warn, error)"
                    )))
                }
            }
        }
        self.members(&w[2])?;
        self.check_ts.push(CheckTimestep {
            id: id.to_string(),
            group: w[2].clone(),
            every,
            vmax_user_m_s: vmax,
            values: [0.0; 3],
        });
        Ok(())
    }

    /// `f_ID[k]` of a fix check/timestep/gran, if `id` is one.
    pub(super) fn check_timestep_value(&self, id: &str, k: Option<usize>) -> Option<Option<f64>> {
        let c = self.check_ts.iter().find(|c| c.id == id)?;
        Some(match k {
            Some(k @ 1..=3) => Some(c.values[k - 1]),
            _ => None,
        })
    }

    /// Makes the checks due at the current step.
    pub(super) fn check_timesteps_due(&mut self) -> Result<()> {
        let step = self.lig_step;
        for n in 0..self.check_ts.len() {
            if !step.is_multiple_of(self.check_ts[n].every) {
                continue;
            }
            let m = self.members(&self.check_ts[n].group.clone())?;
            let v = self.timestep_fractions(&m, self.check_ts[n].vmax_user_m_s);
            self.check_ts[n].values = v;
        }
        Ok(())
    }

    /// The three fractions for the atoms `m`.
    fn timestep_fractions(&self, m: &[usize], vmax_user: f64) -> [f64; 3] {
        let Some(sim) = &self.sim else {
            return [0.0; 3];
        };
        let p = &sim.particles;
        let (y, nu) = (self.youngs.unwrap_or(0.0), self.poisson.unwrap_or(0.0));
        let g = y / (2.0 * (nu + 1.0));
        let y_eff = y / (2.0 * (1.0 - nu * nu));
        let mut rayleigh = 1e20f64;
        let mut v2 = 0.0f64;
        for &i in m {
            let rho = self.density.get(i).copied().unwrap_or(1.0);
            let t = std::f64::consts::PI * p.radius[i] * (rho / g).sqrt() / (0.1631 * nu + 0.8766);
            rayleigh = rayleigh.min(t);
            v2 = v2.max(p.vel[i].norm_squared());
        }
        v2 = v2.max(vmax_user * vmax_user);
        // The fastest node of a moving mesh.
        let mut v_mesh = 0.0f64;
        for (k, w) in sim.walls.iter().enumerate() {
            if self.wall_meta.get(k).is_some_and(|m| m.mesh.is_some()) {
                let spin = w.spin.map_or(0.0, |s| s.omega_rad_s.abs() * s.reach_m);
                v_mesh = v_mesh.max(w.velocity.norm() + spin);
            }
        }
        let v = v2.sqrt();
        let v_rel = (2.0 * v).max(v + v_mesh);
        let mut hertz = 1e6f64;
        if v_rel != 0.0 {
            for &i in m {
                let rho = self.density.get(i).copied().unwrap_or(1.0);
                let r = p.radius[i];
                let mass = 4.0 * r * r * r * std::f64::consts::PI / 3.0 * rho;
                let t = 2.87 * (mass * mass / (0.5 * r * y_eff * y_eff * v_rel)).powf(0.2);
                hertz = hertz.min(t);
            }
        }
        let dt = sim.dt;
        let skin = sim.neighbors.skin;
        [
            dt / rayleigh,
            dt / hertz,
            if skin > 0.0 { v_rel * dt / skin } else { 0.0 },
        ]
    }
}
