//! Atoms, regions, lattices and groups: `atom_style`, `region`, `create_box`, `lattice`,
//! `create_atoms`, `set`, `group`.

use super::*;

impl Interp<'_> {
    pub(super) fn cmd_atom_style(&mut self, w: &[String]) -> Result<()> {
        let s: Vec<&str> = w[1..].iter().map(String::as_str).collect();
        match s.as_slice() {
            ["granular"] | ["sphere"] => Ok(()),
            ["hybrid", "granular", "bond/gran", rest @ ..] => {
                self.bonded_style = true;
                let mut k = 0;
                while k < rest.len() {
                    let v = rest
                        .get(k + 1)
                        .ok_or_else(|| self.err(format!("'{}' needs a value", rest[k])))?;
                    match rest[k] {
                        "n_bondtypes" => {
                            if self.int(v)? != 1 {
                                return Err(self.err("only one bond type is supported"));
                            }
                        }
                        "bonds_per_atom" => {
                            self.int(v)?;
                        }
                        "disableNormalContact" => {
                            self.disable_normal_contact = match *v {
                                "0" => false,
                                "1" => true,
                                _ => return Err(self.err("disableNormalContact takes 0 or 1")),
                            }
                        }
                        other => {
                            return Err(self.err(format!("unsupported atom_style keyword '{other}'")))
                        }
                    }
                    k += 2;
                }
                Ok(())
            }
            _ => Err(self.err(
                "only 'atom_style granular' or 'atom_style hybrid granular bond/gran ...' is supported",
            )),
        }
    }

    pub(super) fn lattice_scale(&self, units: Option<&str>) -> Result<f64> {
        match units {
            // LIGGGHTS's default is box units (LAMMPS's is lattice).
            Some("box") | None => Ok(1.0),
            Some("lattice") => self.lattice.map(|l| l.a).ok_or_else(|| {
                self.err("lattice units without a 'lattice' command (add 'units box')")
            }),
            Some(u) => Err(self.err(format!("unknown units '{u}'"))),
        }
    }

    pub(super) fn units_kw(&self, rest: &[String]) -> Result<Option<String>> {
        match rest {
            [] => Ok(None),
            [k, v] if k == "units" => Ok(Some(v.clone())),
            _ => Err(self.err(format!("unsupported options '{}'", rest.join(" ")))),
        }
    }

    pub(super) fn cmd_region(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "region id")?.to_string();
        if w.get(2).map(String::as_str) != Some("block") || w.len() < 9 {
            return Err(self.err(
                "only 'region ID block xlo xhi ylo yhi zlo zhi' (numbers, INF or EDGE) is supported",
            ));
        }
        let units = self.units_kw(&w[9..])?;
        let s = self.lattice_scale(units.as_deref())?;
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        // INF: unbounded (LAMMPS's 1e20), EDGE: the box's bound.
        let bound = |it: &Self, text: &str, a: usize, upper: bool| -> Result<f64> {
            let sign = if upper { 1.0 } else { -1.0 };
            match text {
                "INF" => Ok(sign * 1e20),
                "EDGE" => {
                    let (blo, bhi) = it
                        .box_lohi
                        .ok_or_else(|| it.err("region bound EDGE before the box is defined"))?;
                    Ok(if upper { bhi[a] } else { blo[a] })
                }
                _ => Ok(it.num(text)? * s),
            }
        };
        for a in 0..3 {
            lo[a] = bound(self, &w[3 + 2 * a], a, false)?;
            hi[a] = bound(self, &w[4 + 2 * a], a, true)?;
            if hi[a] < lo[a] {
                return Err(self.err("region block with hi < lo"));
            }
        }
        self.regions.insert(name, (lo, hi));
        Ok(())
    }

    pub(super) fn cmd_lattice(&mut self, w: &[String]) -> Result<()> {
        let basis: &'static [[f64; 3]] = match w.get(1).map(String::as_str) {
            Some("fcc") => &FCC,
            Some("bcc") => &BCC,
            Some("sc") => &SC,
            _ => return Err(self.err("only 'lattice fcc|bcc|sc A [origin x y z]' is supported")),
        };
        let a = self.num(self.arg(w, 2, "lattice constant")?)?;
        if a <= 0.0 {
            return Err(self.err(format!("lattice constant {a} must be positive")));
        }
        let mut origin = [0.0; 3];
        match &w[3..] {
            [] => {}
            [k, x, y, z] if k == "origin" => {
                origin = [self.num(x)?, self.num(y)?, self.num(z)?];
            }
            _ => return Err(self.err("only the 'origin' option of lattice is supported")),
        }
        self.lattice = Some(Lattice { a, origin, basis });
        Ok(())
    }

    pub(super) fn cmd_create_atoms(&mut self, w: &[String]) -> Result<()> {
        let ty = self.int(self.arg(w, 1, "atom type")?)? as u32;
        match w.get(2).map(String::as_str) {
            Some("single") if w.len() >= 6 => {
                let units = self.units_kw(&w[6..])?;
                let s = self.lattice_scale(units.as_deref())?;
                let x = V3::new(self.num(&w[3])?, self.num(&w[4])?, self.num(&w[5])?) * s;
                if let Some((lo, hi)) = self.box_lohi {
                    if (0..3).any(|a| x[a] < lo[a] || x[a] >= hi[a]) {
                        return Err(self.err("create_atoms single: the point is outside the box"));
                    }
                }
                self.add_atom(ty, x)
            }
            Some("region") if w.len() == 4 => {
                let (lo, hi) = self.region(&w[3])?;
                let lat = self
                    .lattice
                    .ok_or_else(|| self.err("create_atoms region without a 'lattice'"))?;
                let (blo, bhi) = self
                    .box_lohi
                    .ok_or_else(|| self.err("create_atoms before create_box"))?;
                let range = |a: usize| {
                    (
                        (lo[a] / lat.a).floor() as i64 - 1,
                        (hi[a] / lat.a).ceil() as i64 + 1,
                    )
                };
                let (rx, ry, rz) = (range(0), range(1), range(2));
                let sites = [rx, ry, rz]
                    .iter()
                    .map(|r| (r.1 - r.0 + 1) as f64)
                    .product::<f64>()
                    * lat.basis.len() as f64;
                if sites.is_nan() || sites > MAX_ATOMS {
                    return Err(self.err(format!(
                        "create_atoms region {}: {sites:.3e} lattice sites, more atoms than the \
                         {MAX_ATOMS:e} a script may create; use a larger lattice spacing or a \
                         smaller region",
                        w[3]
                    )));
                }
                // LAMMPS order: k (z) outer, then j, i, basis.
                for k in rz.0..=rz.1 {
                    for j in ry.0..=ry.1 {
                        for i in rx.0..=rx.1 {
                            for b in lat.basis {
                                let x = V3::new(
                                    (i as f64 + b[0] + lat.origin[0]) * lat.a,
                                    (j as f64 + b[1] + lat.origin[1]) * lat.a,
                                    (k as f64 + b[2] + lat.origin[2]) * lat.a,
                                );
                                let inside = (0..3).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
                                let in_box = (0..3).all(|a| x[a] >= blo[a] && x[a] < bhi[a]);
                                if inside && in_box {
                                    self.add_atom(ty, x)?;
                                }
                            }
                        }
                    }
                }
                Ok(())
            }
            _ => Err(self.err(
                "only 'create_atoms T single x y z [units box]' and 'create_atoms T region R' are supported",
            )),
        }
    }

    pub(super) fn cmd_set(&mut self, w: &[String]) -> Result<()> {
        if self.sim.is_some() {
            return Err(self.err("'set' after the first 'run' is not supported"));
        }
        let what = self.arg(w, 1, "set style")?;
        let who = self.arg(w, 2, "set target")?;
        let idx: Vec<usize> = match what {
            "group" => self.members(who)?,
            "atom" => vec![(self.int(who)? as usize).wrapping_sub(1)],
            "type" => {
                let t = self.int(who)? as u32;
                (0..self.types.len())
                    .filter(|&i| self.types[i] == t)
                    .collect()
            }
            _ => return Err(self.err("only 'set group|atom|type ...' is supported")),
        };
        let n = self.particles().len();
        if idx.iter().any(|&i| i >= n) {
            return Err(self.err(format!("no atom {who}")));
        }
        let mut k = 3;
        if w.len() < 5 {
            return Err(self.err("set needs KEYWORD VALUE pairs"));
        }
        while k + 1 < w.len() {
            if w[k] == "omega" {
                // omega wx wy wz (rad/s).
                if k + 3 >= w.len() {
                    return Err(self.err("set omega takes three values"));
                }
                let om = V3::new(
                    self.num(&w[k + 1])?,
                    self.num(&w[k + 2])?,
                    self.num(&w[k + 3])?,
                );
                for &i in &idx {
                    self.particles_mut().omega[i] = om;
                }
                k += 4;
                continue;
            }
            let v = self.num(&w[k + 1])?;
            match w[k].as_str() {
                "density" => {
                    if v <= 0.0 {
                        return Err(self.err(format!("invalid density {v}: must be positive")));
                    }
                    for &i in &idx {
                        self.density[i] = v;
                    }
                }
                "diameter" => {
                    if v <= 0.0 {
                        return Err(self.err(format!("invalid diameter {v}: must be positive")));
                    }
                    for &i in &idx {
                        self.particles_mut().radius[i] = 0.5 * v;
                    }
                }
                other => return Err(self.err(format!("unsupported set keyword '{other}'"))),
            }
            k += 2;
        }
        if k != w.len() {
            return Err(self.err("set needs KEYWORD VALUE pairs"));
        }
        // Mass from density and radius (LIGGGHTS keeps the per-atom density).
        for &i in &idx {
            let r = self.particles().radius[i];
            let m = self.density[i] * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            self.particles_mut().mass[i] = m;
        }
        Ok(())
    }

    pub(super) fn cmd_group(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "group name")?.to_string();
        if name == "all" {
            return Err(self.err("group 'all' cannot be redefined"));
        }
        let n = self.particles().len();
        let mut m = vec![false; n];
        match w.get(2).map(String::as_str) {
            Some("id") if w.len() > 3 => {
                for a in &w[3..] {
                    let (lo, hi) = match a.split_once(':') {
                        Some((l, h)) => (self.int(l)?, self.int(h)?),
                        None => (self.int(a)?, self.int(a)?),
                    };
                    for id in lo.max(1)..=hi {
                        if let Some(x) = m.get_mut(id as usize - 1) {
                            *x = true;
                        }
                    }
                }
            }
            Some("type") if w.len() > 3 => {
                for a in &w[3..] {
                    let t = self.int(a)? as u32;
                    for (i, x) in m.iter_mut().enumerate() {
                        *x |= self.types[i] == t;
                    }
                }
            }
            Some("region") if w.len() == 4 => {
                let (lo, hi) = self.region(&w[3])?;
                let p = &self.particles().pos;
                for (i, x) in m.iter_mut().enumerate() {
                    *x = (0..3).all(|a| p[i][a] >= lo[a] && p[i][a] <= hi[a]);
                }
            }
            Some(op @ ("subtract" | "union" | "intersect")) if w.len() > 3 => {
                let sets: Vec<Vec<usize>> = w[3..]
                    .iter()
                    .map(|g| self.members(g))
                    .collect::<Result<_>>()?;
                if op == "subtract" && sets.len() < 2 {
                    return Err(self.err("group subtract needs two groups or more"));
                }
                if op == "intersect" && sets.len() < 2 {
                    return Err(self.err("group intersect needs two groups or more"));
                }
                let mut count = vec![0usize; n];
                for (k, set) in sets.iter().enumerate() {
                    for &i in set {
                        match op {
                            "subtract" if k > 0 => m[i] = false,
                            "subtract" => m[i] = true,
                            "union" => m[i] = true,
                            _ => count[i] += 1,
                        }
                    }
                }
                if op == "intersect" {
                    for i in 0..n {
                        m[i] = count[i] == sets.len();
                    }
                }
            }
            Some("delete" | "clear") if w.len() == 3 => {
                if self.groups.remove(&name).is_none() {
                    return Err(self.err(format!("unknown group '{name}'")));
                }
                if w[2] == "clear" {
                    self.groups.insert(name, vec![false; n]);
                }
                return Ok(());
            }
            _ => return Err(self.err(
                "only 'group NAME id|type|region|subtract|union|intersect ...' and 'group NAME \
                     delete|clear' are supported",
            )),
        }
        // Groups are static, as in LIGGGHTS: atoms made later are not members.
        let old = self.groups.remove(&name);
        if let Some(old) = old {
            for (i, x) in m.iter_mut().enumerate() {
                *x |= old.get(i).copied().unwrap_or(false);
            }
        }
        self.groups.insert(name, m);
        Ok(())
    }

    pub(super) fn add_atom(&mut self, ty: u32, x: V3) -> Result<()> {
        if self.sim.is_some() {
            return Err(self.err("creating atoms after the first 'run' is not supported"));
        }
        let nt = self
            .ntypes
            .ok_or_else(|| self.err("create_atoms before create_box"))?;
        if ty == 0 || ty > nt {
            return Err(self.err(format!("atom type {ty} is not in 1..{nt}")));
        }
        // LIGGGHTS defaults for a granular atom: diameter 1, density 1.
        self.pending.push(x, 0.5, 1.0);
        self.density.push(1.0);
        self.types.push(ty);
        Ok(())
    }

    pub(super) fn region(&self, name: &str) -> Result<([f64; 3], [f64; 3])> {
        self.regions
            .get(name)
            .copied()
            .ok_or_else(|| self.err(format!("unknown region '{name}'")))
    }

    pub(super) fn members(&self, group: &str) -> Result<Vec<usize>> {
        let n = self.particles().len();
        if group == "all" {
            return Ok((0..n).collect());
        }
        let g = self
            .groups
            .get(group)
            .ok_or_else(|| self.err(format!("unknown group '{group}'")))?;
        Ok((0..n)
            .filter(|&i| g.get(i).copied().unwrap_or(false))
            .collect())
    }
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "atom_style" => |it, w| it.cmd_atom_style(w),
        "region" => |it, w| it.cmd_region(w),
        "create_box" => cmd_create_box,
        "lattice" => |it, w| it.cmd_lattice(w),
        "create_atoms" => |it, w| it.cmd_create_atoms(w),
        "set" => |it, w| it.cmd_set(w),
        "group" => |it, w| it.cmd_group(w),
        _ => return None,
    };
    Some(run(it, w))
}

/// `create_box`.
fn cmd_create_box(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let n = it.int(it.arg(w, 1, "number of atom types")?)?;
    let r = it.region(it.arg(w, 2, "region")?)?;
    it.ntypes = Some(n as u32);
    it.box_lohi = Some(r);
    Ok(())
}
