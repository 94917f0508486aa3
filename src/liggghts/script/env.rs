//! What the expression evaluator reads of the script's state: variables, thermo keywords,
//! per-atom values and group functions.

use super::*;

impl Env for Interp<'_> {
    fn variable(&self, name: &str) -> Option<String> {
        self.formula_of(name)
    }

    fn keyword(&self, name: &str) -> Option<f64> {
        let dt = self.dt.unwrap_or(0.0);
        match name {
            "step" => Some(self.lig_step as f64),
            "dt" => Some(dt),
            "time" => Some(self.lig_step as f64 * dt),
            "atoms" => Some(self.particles().len() as f64),
            // Intact bonds.
            "numbonds" => Some(
                self.sim
                    .as_ref()
                    .map_or(0, |s| s.bonds.intact.iter().filter(|&&b| b).count())
                    as f64,
            ),
            // LIGGGHTS's thermo ke: translational kinetic energy (compute ke).
            "ke" => {
                let p = self.particles();
                Some(
                    (0..p.len())
                        .map(|i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                        .sum(),
                )
            }
            _ => None,
        }
    }

    fn atom_value(&self, name: &str, id: usize) -> Option<f64> {
        let p = self.particles();
        let i = id.checked_sub(1).filter(|&i| i < p.len())?;
        Some(match name {
            "x" => p.pos[i].x,
            "y" => p.pos[i].y,
            "z" => p.pos[i].z,
            "vx" => p.vel[i].x,
            "vy" => p.vel[i].y,
            "vz" => p.vel[i].z,
            "mass" => p.mass[i],
            "radius" => p.radius[i],
            "fx" => p.force[i].x,
            "fy" => p.force[i].y,
            "fz" => p.force[i].z,
            "omegax" => p.omega[i].x,
            "omegay" => p.omega[i].y,
            "omegaz" => p.omega[i].z,
            _ => return None,
        })
    }

    fn group_function(&self, name: &str, args: &[String]) -> Option<f64> {
        let m = self.members(args.first()?).ok()?;
        let p = self.particles();
        match (name, args.len()) {
            ("count", 1) => Some(m.len() as f64),
            ("xcm" | "vcm" | "fcm", 2) => {
                let a = match args[1].as_str() {
                    "x" => 0,
                    "y" => 1,
                    "z" => 2,
                    _ => return None,
                };
                if name == "fcm" {
                    // The total force on the group.
                    return Some(m.iter().map(|&i| p.force[i][a]).sum());
                }
                let mass: f64 = m.iter().map(|&i| p.mass[i]).sum();
                if mass == 0.0 {
                    return Some(0.0);
                }
                let v = |i: usize| {
                    if name == "xcm" {
                        p.pos[i][a]
                    } else {
                        p.vel[i][a]
                    }
                };
                Some(m.iter().map(|&i| p.mass[i] * v(i)).sum::<f64>() / mass)
            }
            ("mass", 1) => Some(m.iter().map(|&i| p.mass[i]).sum()),
            ("bound", 2) => {
                let (a, max) = match args[1].as_str() {
                    "xmin" => (0, false),
                    "xmax" => (0, true),
                    "ymin" => (1, false),
                    "ymax" => (1, true),
                    "zmin" => (2, false),
                    "zmax" => (2, true),
                    _ => return None,
                };
                let it = m.iter().map(|&i| p.pos[i][a]);
                Some(if max {
                    it.fold(f64::NEG_INFINITY, f64::max)
                } else {
                    it.fold(f64::INFINITY, f64::min)
                })
            }
            _ => None,
        }
    }

    fn fix_value(&self, id: &str, k: Option<usize>) -> std::result::Result<f64, String> {
        if let Some(v) = self.ave_time_value(id, k) {
            return v;
        }
        if let Some(v) = self.check_timestep_value(id, k) {
            return v
                .ok_or_else(|| format!("check/timestep/gran '{id}' has the values f_{id}[1..3]"));
        }
        Interp::fix_value(self, id, k).ok_or_else(|| {
            format!(
                "'f_{id}{}' (fix output) is not supported or names no fix",
                k.map(|k| format!("[{k}]")).unwrap_or_default()
            )
        })
    }

    fn compute_value(&self, id: &str, k: Option<usize>) -> std::result::Result<f64, String> {
        Interp::compute_value(self, id, k)
    }

    fn ramp_fraction(&self) -> f64 {
        if self.run_end > self.run_begin {
            (self.lig_step as f64 - self.run_begin as f64)
                / (self.run_end as f64 - self.run_begin as f64)
        } else {
            0.0
        }
    }
}
