//! What acts on atoms directly: `velocity` (set, ramp), `displace_atoms` (move), `delete_atoms`
//! (group, region), and the arguments of the post-force fixes and of `fix move`.

use super::*;
use motion::{ForceKind, MoveFix, MoveStyle};

impl ForceKind {
    /// The LIGGGHTS fix style.
    pub(super) fn style(&self) -> &'static str {
        match self {
            ForceKind::SetForce(_) => "setforce",
            ForceKind::AddForce(_) => "addforce",
            ForceKind::Freeze => "freeze",
            ForceKind::Viscous(_) => "viscous",
            ForceKind::Gravity(_) => "gravity",
        }
    }
}

impl Interp<'_> {
    /// The length scale of `units box|lattice` (LIGGGHTS's default is box; without a
    /// `lattice` command the lattice is `none 1.0`).
    fn move_scale(&self, units: Option<&str>) -> Result<f64> {
        match units {
            Some("box") | None => Ok(1.0),
            Some("lattice") => Ok(self.lattice.map(|l| l.a).unwrap_or(1.0)),
            Some(u) => Err(self.err(format!("unknown units '{u}' (box or lattice)"))),
        }
    }

    /// Splits trailing `keyword value` options off `w` from index `from`: returns them.
    fn options<'a>(&self, w: &'a [String], from: usize) -> Result<Vec<(&'a str, &'a str)>> {
        let rest = w.get(from..).unwrap_or_default();
        if !rest.len().is_multiple_of(2) {
            return Err(self.err(format!(
                "options '{}' are not keyword-value pairs",
                rest.join(" ")
            )));
        }
        Ok(rest
            .chunks(2)
            .map(|c| (c[0].as_str(), c[1].as_str()))
            .collect())
    }

    /// The arguments of `fix ID G setforce|addforce|freeze|viscous|gravity ...`.
    pub(super) fn force_kind(&self, style: &str, w: &[String]) -> Result<ForceKind> {
        let check_expr = |s: &String| -> Result<String> {
            // A v_ reference is evaluated every step; a number now.
            if let Some(name) = s.strip_prefix("v_") {
                if !self.vars.contains_key(name) {
                    return Err(self.err(format!("unknown variable '{name}'")));
                }
            } else {
                self.num(s)?;
            }
            Ok(s.clone())
        };
        match style {
            "setforce" | "addforce" => {
                if w.len() != 7 {
                    return Err(self.err(format!(
                        "'fix ID G {style} fx fy fz' takes three values (options are not supported)"
                    )));
                }
                if style == "setforce" {
                    let mut e: [Option<String>; 3] = [None, None, None];
                    for a in 0..3 {
                        if w[4 + a] != "NULL" {
                            e[a] = Some(check_expr(&w[4 + a])?);
                        }
                    }
                    Ok(ForceKind::SetForce(e))
                } else {
                    let e = [check_expr(&w[4])?, check_expr(&w[5])?, check_expr(&w[6])?];
                    Ok(ForceKind::AddForce(e))
                }
            }
            "freeze" => {
                if w.len() != 4 {
                    return Err(self.err("fix freeze takes no arguments"));
                }
                Ok(ForceKind::Freeze)
            }
            "viscous" => {
                if w.len() != 5 {
                    return Err(self.err("only 'fix ID G viscous GAMMA' is supported (no scale)"));
                }
                let g = self.num(&w[4])?;
                if g < 0.0 {
                    return Err(self.err(format!("viscous gamma {g} must not be negative")));
                }
                Ok(ForceKind::Viscous(g))
            }
            _ => {
                // fix ID G gravity MAGNITUDE vector X Y Z
                if w.len() != 9 || w[5] != "vector" {
                    return Err(
                        self.err("only 'fix ID G gravity MAGNITUDE vector X Y Z' is supported")
                    );
                }
                let m = self.num(&w[4])?;
                let d = V3::new(self.num(&w[6])?, self.num(&w[7])?, self.num(&w[8])?);
                if d.norm() == 0.0 {
                    return Err(self.err("gravity direction vector = 0"));
                }
                Ok(ForceKind::Gravity(m * d / d.norm()))
            }
        }
    }

    /// `fix ID G move linear|wiggle|rotate ... [units box|lattice]`.
    pub(super) fn fix_move(&mut self, id: String, group: &str, w: &[String]) -> Result<()> {
        let members = self.members(group)?;
        let opt = |v: &str| -> Result<Option<f64>> {
            if v == "NULL" {
                Ok(None)
            } else {
                self.num(v).map(Some)
            }
        };
        let style_word = self.arg(w, 4, "move style")?;
        let n = match style_word {
            "linear" => 3,
            "wiggle" => 4,
            "rotate" => 7,
            other => {
                return Err(self.err(format!(
                    "fix move style '{other}' is not supported (linear, wiggle, rotate)"
                )))
            }
        };
        if w.len() < 5 + n {
            return Err(self.err(format!("fix move {style_word} needs {n} values")));
        }
        let mut units = None;
        for (k, v) in self.options(w, 5 + n)? {
            match k {
                "units" => units = Some(v),
                other => return Err(self.err(format!("unknown fix move option '{other}'"))),
            }
        }
        let s = self.move_scale(units)?;
        let a = &w[5..5 + n];
        let style = match style_word {
            "linear" => MoveStyle::Linear([
                opt(&a[0])?.map(|x| x * s),
                opt(&a[1])?.map(|x| x * s),
                opt(&a[2])?.map(|x| x * s),
            ]),
            "wiggle" => {
                let period = self.num(&a[3])?;
                if period <= 0.0 {
                    return Err(self.err(format!("fix move period {period} must be positive")));
                }
                MoveStyle::Wiggle(
                    [
                        opt(&a[0])?.map(|x| x * s),
                        opt(&a[1])?.map(|x| x * s),
                        opt(&a[2])?.map(|x| x * s),
                    ],
                    period,
                )
            }
            _ => {
                let point = V3::new(self.num(&a[0])?, self.num(&a[1])?, self.num(&a[2])?) * s;
                let axis = V3::new(self.num(&a[3])?, self.num(&a[4])?, self.num(&a[5])?);
                let period = self.num(&a[6])?;
                if axis.norm() == 0.0 {
                    return Err(self.err("zero length rotation vector with fix move"));
                }
                if period <= 0.0 {
                    return Err(self.err(format!("fix move period {period} must be positive")));
                }
                MoveStyle::Rotate {
                    point,
                    axis: axis / axis.norm(),
                    omega: 2.0 * std::f64::consts::PI / period,
                }
            }
        };
        let p = self.particles();
        let origin = members.iter().map(|&i| p.pos[i]).collect();
        self.moves.push(MoveFix {
            id,
            members,
            style,
            origin,
            step0: self.lig_step,
        });
        Ok(())
    }

    /// `velocity G set vx vy vz [sum yes|no] [units box|lattice]` and
    /// `velocity G ramp vdim vlo vhi dim clo chi [sum ..] [units ..]`.
    pub(super) fn cmd_velocity(&mut self, w: &[String]) -> Result<()> {
        let members = self.members(self.arg(w, 1, "group")?)?;
        let style = self.arg(w, 2, "velocity style")?;
        let from = match style {
            "set" => 6,
            "ramp" => 9,
            "zero" | "create" | "scale" => {
                return Err(self.err(format!(
                    "velocity {style} is not supported (set and ramp are)"
                )))
            }
            other => return Err(self.err(format!("unknown velocity style '{other}'"))),
        };
        if w.len() < from {
            return Err(self.err(format!("velocity {style}: too few values")));
        }
        let (mut units, mut sum) = (None, false);
        for (k, v) in self.options(w, from)? {
            match (k, v) {
                ("units", u) => units = Some(u),
                ("sum", "yes") => sum = true,
                ("sum", "no") => sum = false,
                _ => return Err(self.err(format!("unsupported velocity option '{k} {v}'"))),
            }
        }
        let s = self.move_scale(units)?;
        let dim = |d: &str| -> Result<usize> {
            match d {
                "vx" | "x" => Ok(0),
                "vy" | "y" => Ok(1),
                "vz" | "z" => Ok(2),
                other => Err(self.err(format!("'{other}' is not a dimension"))),
            }
        };
        if style == "set" {
            let comp: Vec<Option<f64>> = w[3..6]
                .iter()
                .map(|c| {
                    if c == "NULL" {
                        Ok(None)
                    } else {
                        self.num(c).map(|v| Some(v * s))
                    }
                })
                .collect::<Result<_>>()?;
            let p = self.particles_mut();
            for &i in &members {
                for (a, c) in comp.iter().enumerate() {
                    if let Some(v) = c {
                        p.vel[i][a] = if sum { p.vel[i][a] + v } else { *v };
                    }
                }
            }
        } else {
            let vd = dim(&w[3])?;
            let (vlo, vhi) = (self.num(&w[4])? * s, self.num(&w[5])? * s);
            let cd = dim(&w[6])?;
            let (clo, chi) = (self.num(&w[7])? * s, self.num(&w[8])? * s);
            if chi == clo {
                return Err(self.err("velocity ramp with coord_lo = coord_hi"));
            }
            let p = self.particles_mut();
            for &i in &members {
                let f = ((p.pos[i][cd] - clo) / (chi - clo)).clamp(0.0, 1.0);
                let v = vlo + f * (vhi - vlo);
                p.vel[i][vd] = if sum { p.vel[i][vd] + v } else { v };
            }
        }
        Ok(())
    }

    /// `displace_atoms G move dx dy dz [units box|lattice]`.
    pub(super) fn cmd_displace_atoms(&mut self, w: &[String]) -> Result<()> {
        let members = self.members(self.arg(w, 1, "group")?)?;
        if w.get(2).map(String::as_str) != Some("move") || w.len() < 6 {
            return Err(
                self.err("only 'displace_atoms G move dx dy dz [units box|lattice]' is supported")
            );
        }
        let mut units = None;
        for (k, v) in self.options(w, 6)? {
            match k {
                "units" => units = Some(v),
                other => return Err(self.err(format!("unknown displace_atoms option '{other}'"))),
            }
        }
        let s = self.move_scale(units)?;
        let d = V3::new(self.num(&w[3])?, self.num(&w[4])?, self.num(&w[5])?) * s;
        let p = self.particles_mut();
        for &i in &members {
            p.pos[i] += d;
        }
        Ok(())
    }

    /// `delete_atoms group G` or `delete_atoms region R` (before the first `run`: the engine's
    /// bonds and histories are made at the first run).
    pub(super) fn cmd_delete_atoms(&mut self, w: &[String]) -> Result<()> {
        let n = self.particles().len();
        let doomed: Vec<usize> = match (w.get(1).map(String::as_str), w.get(2)) {
            (Some("group"), Some(g)) => self.members(g)?,
            (Some("region"), Some(r)) => {
                let (lo, hi) = self.region(r)?;
                let p = &self.particles().pos;
                (0..n)
                    .filter(|&i| (0..3).all(|a| p[i][a] >= lo[a] && p[i][a] <= hi[a]))
                    .collect()
            }
            _ => {
                return Err(self
                    .err("only 'delete_atoms group G' and 'delete_atoms region R' are supported"))
            }
        };
        let opts = self.options(w, 3)?;
        if let Some((k, v)) = opts
            .iter()
            .find(|(k, v)| !(*k == "compress" && *v == "yes"))
        {
            return Err(self.err(format!(
                "delete_atoms option '{k} {v}' is not supported (atom ids are always compressed)"
            )));
        }
        if self.sim.is_some() {
            return Err(self.err("delete_atoms after the first 'run' is not supported"));
        }
        if self.bonded_style && !doomed.is_empty() {
            return Err(self.err(
                "delete_atoms with atom_style hybrid granular bond/gran is not supported (LIGGGHTS \
                 keeps the other atoms' ids for bonded styles, leaving gaps; here an atom's id is \
                 its place)",
            ));
        }
        // LIGGGHTS's order: each deleted atom is replaced by the last one, then the ids are
        // numbered again in that order.
        let mut dead = vec![false; n];
        for &i in &doomed {
            dead[i] = true;
        }
        let mut order: Vec<usize> = (0..n).collect();
        let (mut i, mut len) = (0, n);
        while i < len {
            if dead[order[i]] {
                order[i] = order[len - 1];
                len -= 1;
            } else {
                i += 1;
            }
        }
        order.truncate(len);
        let p = std::mem::take(&mut self.pending);
        let mut q = Particles::default();
        let (mut density, mut types) = (Vec::new(), Vec::new());
        for &i in &order {
            let k = q.push(p.pos[i], p.radius[i], 1.0);
            q.mass[k] = p.mass[i];
            q.vel[k] = p.vel[i];
            q.omega[k] = p.omega[i];
            density.push(self.density[i]);
            types.push(self.types[i]);
        }
        self.pending = q;
        self.density = density;
        self.types = types;
        self.renumber_atoms(&order, n);
        Ok(())
    }
}
