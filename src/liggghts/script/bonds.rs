//! Bonds: `bond_style gran`, `bond_coeff` and the bonds `fix bond/create/gran` makes.

use super::*;

impl Interp<'_> {
    pub(super) fn cmd_bond_coeff(&mut self, w: &[String]) -> Result<()> {
        if w.len() != 11 {
            return Err(self.err(
                "expected 'bond_coeff 1 ro ri Yb Gb damp_type damp_val break_type sigma tau'",
            ));
        }
        if self.int(&w[1])? != 1 {
            return Err(self.err("only bond type 1 is supported"));
        }
        let v: Vec<f64> = w[2..].iter().map(|s| self.num(s)).collect::<Result<_>>()?;
        let beta = match v[4] as i64 {
            0 => 0.0,
            1 => v[5],
            d => return Err(self.err(format!("damp_type {d}: only 0 and 1 are supported"))),
        };
        if v[6] != 1.0 {
            return Err(self.err(format!("break_type {}: only 1 (stress) is supported", w[8])));
        }
        if v[0] <= 0.0 || v[1] < 0.0 || v[1] >= v[0] || v[2] <= 0.0 || v[3] <= 0.0 {
            return Err(self.err("bond_coeff needs ro > ri >= 0, Yb > 0, Gb > 0"));
        }
        self.bond_law = Some(LiggghtsGran {
            ro: v[0],
            ri: v[1],
            youngs_pa: v[2],
            shear_pa: v[3],
            beta,
            sigma_max_pa: v[7],
            tau_max_pa: v[8],
        });
        Ok(())
    }

    pub(super) fn create_bonds(&mut self) -> Result<()> {
        let Some(bc) = self.bond_create.clone() else {
            return Ok(());
        };
        if bc.done {
            if bc.active {
                return Err(self.err(format!(
                    "fix {} bond/create/gran is still active in a later run: comminute makes bonds once; add 'fix_modify {} every 0' after the first run",
                    bc.id, bc.id
                )));
            }
            return Ok(());
        }
        if self.bond_law.is_none() || !self.bonded_style {
            return Err(self.err(
                "bond/create/gran needs 'atom_style hybrid granular bond/gran' and 'bond_coeff'",
            ));
        }
        let moving = {
            let p = self.particles();
            p.vel.iter().chain(&p.omega).any(|v| v.norm_squared() > 0.0)
        };
        if moving {
            return Err(self.err(
                "bonds are made at rest only: set velocities after the run that creates the bonds",
            ));
        }
        let sim = self.sim.as_mut().expect("built");
        let made = sim.bond_touching(bc.factor);
        self.bonds_initial = made;
        let mut count = vec![0usize; sim.particles.len()];
        for b in 0..sim.bonds.len() {
            count[sim.bonds.i[b] as usize] += 1;
            count[sim.bonds.j[b] as usize] += 1;
        }
        if let Some(c) = count.iter().copied().max().filter(|&c| c > bc.max_per_atom) {
            self.warnings.push(format!(
                "a sphere got {c} bonds, more than the {} allowed by bond/create/gran: LIGGGHTS would drop some",
                bc.max_per_atom
            ));
        }
        if let Some(b) = self.bond_create.as_mut() {
            b.done = true;
        }
        Ok(())
    }
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "bond_style" => cmd_bond_style,
        "bond_coeff" => |it, w| it.cmd_bond_coeff(w),
        _ => return None,
    };
    Some(run(it, w))
}

/// `bond_style`.
fn cmd_bond_style(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    match w.get(1).map(String::as_str) {
        Some("gran") if w.len() == 2 => Ok(()),
        _ => Err(it.err("only 'bond_style gran' is supported")),
    }
}
