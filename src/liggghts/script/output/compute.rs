//! The computes of a script: `compute` (property/local of bonds, pair/gran/local, reduce,
//! property/atom, ke, erotate/sphere, com), the per-atom values they and the dumps read, and
//! their values for thermo, `print` and variables.

use super::*;

/// Per-atom values a dump, `compute reduce` or `x[i]` can read.
pub(in super::super) fn atom_field(
    p: &Particles,
    types: &[u32],
    density: &[f64],
    name: &str,
    i: usize,
) -> Option<f64> {
    Some(match name {
        "id" => (i + 1) as f64,
        "type" => types.get(i).copied().unwrap_or(1) as f64,
        "x" | "xu" => p.pos[i].x,
        "y" | "yu" => p.pos[i].y,
        "z" | "zu" => p.pos[i].z,
        "vx" => p.vel[i].x,
        "vy" => p.vel[i].y,
        "vz" => p.vel[i].z,
        "fx" => p.force[i].x,
        "fy" => p.force[i].y,
        "fz" => p.force[i].z,
        "omegax" => p.omega[i].x,
        "omegay" => p.omega[i].y,
        "omegaz" => p.omega[i].z,
        "tqx" => p.torque[i].x,
        "tqy" => p.torque[i].y,
        "tqz" => p.torque[i].z,
        "radius" => p.radius[i],
        "diameter" => 2.0 * p.radius[i],
        "mass" => p.mass[i],
        "density" => density.get(i).copied().unwrap_or(1.0),
        _ => return None,
    })
}

/// Integer-valued columns of a dump custom (`%d`).
pub(super) fn int_field(name: &str) -> bool {
    matches!(name, "id" | "type")
}

/// The columns of `compute pair/gran/local KEYWORDS`, in LIGGGHTS's order whatever the order
/// of the keywords; a keyword this interpreter does not evaluate makes it unsupported.
pub(super) fn pair_gran_local_columns(keys: &[String]) -> Compute {
    let groups: [(&str, &[&str]); 8] = [
        ("pos", &["x0", "x1", "x2", "x_j0", "x_j1", "x_j2"]),
        ("vel", &["v0", "v1", "v2", "v_j0", "v_j1", "v_j2"]),
        ("id", &["id0", "id_j0", "periodic0"]),
        ("force", &["f0", "f1", "f2"]),
        ("force_normal", &["fn0", "fn1", "fn2"]),
        ("force_tangential", &["ft0", "ft1", "ft2"]),
        ("contactArea", &["area0"]),
        ("delta", &["delta0"]),
    ];
    if keys.is_empty() {
        return Compute::Unsupported("pair/gran/local without keywords".into());
    }
    if let Some(k) = keys
        .iter()
        .find(|k| !groups.iter().any(|g| g.0 == k.as_str()) && *k != "contactPoint")
    {
        return Compute::Unsupported(format!(
            "pair/gran/local keyword '{k}' (pos, vel, id, force, force_normal, \
             force_tangential, contactArea, delta, contactPoint are evaluated)"
        ));
    }
    let mut cols: Vec<String> = Vec::new();
    for (key, names) in groups {
        if keys.iter().any(|k| k == key) {
            cols.extend(names.iter().map(|s| s.to_string()));
        }
    }
    if keys.iter().any(|k| k == "contactPoint") {
        cols.extend(["cp0", "cp1", "cp2"].map(String::from));
    }
    Compute::PairGranLocal(cols)
}

impl Interp<'_> {
    /// The value of a `c_ID` or `c_ID[k]` reference (k from 1).
    pub(in super::super) fn compute_value(
        &self,
        id: &str,
        k: Option<usize>,
    ) -> std::result::Result<f64, String> {
        let c = self
            .out
            .computes
            .get(id)
            .ok_or_else(|| format!("unknown compute '{id}'"))?;
        let p = self.particles();
        match (c, k) {
            (Compute::Ke(g), None) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                Ok(m.iter()
                    .map(|&i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                    .sum())
            }
            (Compute::Erotate(g), None) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                Ok(m.iter()
                    .map(|&i| {
                        0.2 * p.mass[i] * p.radius[i] * p.radius[i] * p.omega[i].norm_squared()
                    })
                    .sum())
            }
            (Compute::Com(g), Some(k @ 1..=3)) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                let mass: f64 = m.iter().map(|&i| p.mass[i]).sum();
                if mass == 0.0 {
                    return Ok(0.0);
                }
                Ok(m.iter().map(|&i| p.mass[i] * p.pos[i][k - 1]).sum::<f64>() / mass)
            }
            (
                Compute::Reduce {
                    group,
                    mode,
                    inputs,
                },
                k,
            ) => {
                let idx = match (k, inputs.len()) {
                    (None, 1) => 0,
                    (Some(k), n) if k >= 1 && k <= n => k - 1,
                    _ => return Err(format!("c_{id}: reduce has {} values", inputs.len())),
                };
                let vals = self.reduce_inputs(group, &inputs[idx])?;
                // An empty set: LAMMPS's start values (0, and +-1e20 for min and max).
                Ok(match mode.as_str() {
                    "sum" => vals.iter().fold(0.0, |a, v| a + v),
                    "min" => vals.iter().copied().fold(1e20, f64::min),
                    "max" => vals.iter().copied().fold(-1e20, f64::max),
                    _ => {
                        if vals.is_empty() {
                            0.0
                        } else {
                            vals.iter().sum::<f64>() / vals.len() as f64
                        }
                    }
                })
            }
            (Compute::Unsupported(why), _) => {
                Err(format!("compute '{id}' is not supported: {why}"))
            }
            _ => Err(format!(
                "c_{id}{}: no such value",
                k.map(|k| format!("[{k}]")).unwrap_or_default()
            )),
        }
    }

    /// The values one input of `compute reduce` reads.
    pub(super) fn reduce_inputs(
        &self,
        group: &str,
        input: &str,
    ) -> std::result::Result<Vec<f64>, String> {
        if let Some(rest) = input.strip_prefix("c_") {
            let (cid, col) = match rest.split_once('[') {
                Some((c, k)) => (c, k.trim_end_matches(']').parse::<usize>().ok()),
                None => (rest, None),
            };
            return match self.out.computes.get(cid) {
                Some(Compute::BondLocal(fields) | Compute::PairGranLocal(fields)) => {
                    let c = match col {
                        Some(k) if k >= 1 && k <= fields.len() => k - 1,
                        None if fields.len() == 1 => 0,
                        _ => return Err(format!("'{input}': no such column")),
                    };
                    let rows = self.local_rows(cid).unwrap_or_default();
                    Ok(rows.into_iter().map(|r| r[c]).collect())
                }
                Some(Compute::PropertyAtom(g, fields)) => {
                    let f = match col {
                        Some(k) if k >= 1 && k <= fields.len() => &fields[k - 1],
                        None if fields.len() == 1 => &fields[0],
                        _ => return Err(format!("'{input}': no such column")),
                    };
                    let (mg, mr) = (
                        self.members(g).map_err(|e| e.to_string())?,
                        self.members(group).map_err(|e| e.to_string())?,
                    );
                    let p = self.particles();
                    Ok(mr
                        .iter()
                        .filter(|i| mg.contains(i))
                        .filter_map(|&i| atom_field(p, &self.types, &self.density, f, i))
                        .collect())
                }
                Some(Compute::Unsupported(why)) => {
                    Err(format!("compute '{cid}' is not supported: {why}"))
                }
                _ => Err(format!(
                    "'{input}': compute reduce reads per-atom or local computes"
                )),
            };
        }
        let m = self.members(group).map_err(|e| e.to_string())?;
        if let Some(name) = input.strip_prefix("v_") {
            return self.atom_var_values(name, &m);
        }
        let p = self.particles();
        m.iter()
            .map(|&i| {
                atom_field(p, &self.types, &self.density, input, i)
                    .ok_or_else(|| format!("compute reduce input '{input}' is not supported"))
            })
            .collect()
    }

    /// The rows of local compute `cid` (bond or contact rows), `None` if it is not one.
    pub(super) fn local_rows(&self, cid: &str) -> Option<Vec<Vec<f64>>> {
        match self.out.computes.get(cid)? {
            Compute::BondLocal(f) => Some(self.bond_rows(f)),
            Compute::PairGranLocal(f) => Some(self.contact_rows(f)),
            _ => None,
        }
    }

    /// One row per sphere-sphere contact now, of the columns `cols` of a pair/gran/local.
    pub(super) fn contact_rows(&self, cols: &[String]) -> Vec<Vec<f64>> {
        let Some(sim) = &self.sim else {
            return Vec::new();
        };
        let p = &sim.particles;
        sim.contacts_now()
            .iter()
            .map(|c| {
                let (i, j) = (c.i, c.j);
                let f = c.force_normal_n + c.force_tangential_n;
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let r = (p.pos[i] - p.pos[j]).norm();
                let cp = (p.pos[i] * rj + p.pos[j] * ri) / (ri + rj);
                cols.iter()
                    .map(|col| {
                        let (name, k) = col.split_at(col.len() - 1);
                        let k = k.parse::<usize>().unwrap_or(0);
                        match name {
                            "x" => p.pos[i][k],
                            "x_j" => p.pos[j][k],
                            "v" => p.vel[i][k],
                            "v_j" => p.vel[j][k],
                            "id" => (i + 1) as f64,
                            "id_j" => (j + 1) as f64,
                            "periodic" => 0.0,
                            "f" => f[k],
                            "fn" => c.force_normal_n[k],
                            "ft" => c.force_tangential_n[k],
                            "area" => {
                                let q =
                                    (r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj);
                                -std::f64::consts::PI / 4.0 * q / (r * r)
                            }
                            "delta" => c.delta_m,
                            _ => cp[k],
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The rows of the bond fields `fields`, one per bond LIGGGHTS still lists (intact, or
    /// broken: `bbondbroken` is 1 for those). As in LIGGGHTS, a field list without batom1,
    /// batom2 or btype lists no bond.
    pub(super) fn bond_rows(&self, fields: &[String]) -> Vec<Vec<f64>> {
        let Some(sim) = &self.sim else {
            return Vec::new();
        };
        if !fields
            .iter()
            .any(|f| matches!(f.as_str(), "batom1" | "batom2" | "btype"))
        {
            return Vec::new();
        }
        let b = &sim.bonds;
        let p = &sim.particles;
        let loads = fields
            .iter()
            .any(|f| f.starts_with("bforce") || f.starts_with("btorque"));
        (0..b.len())
            .map(|k| {
                let (i, j) = (b.i[k] as usize, b.j[k] as usize);
                let (force, moment) = match (&self.bond_law, loads && b.intact[k]) {
                    (Some(law), true) => law.elastic_load(
                        p.pos[i] - p.pos[j],
                        p.radius[i],
                        p.radius[j],
                        b.l0[k],
                        &b.state(k),
                    ),
                    _ => (V3::zeros(), V3::zeros()),
                };
                fields
                    .iter()
                    .map(|f| match f.as_str() {
                        "batom1" => (b.i[k] + 1) as f64,
                        "batom2" => (b.j[k] + 1) as f64,
                        "btype" => 1.0,
                        "beqdist" => b.l0[k],
                        "batom1x" => p.pos[i].x,
                        "batom1y" => p.pos[i].y,
                        "batom1z" => p.pos[i].z,
                        "batom2x" => p.pos[j].x,
                        "batom2y" => p.pos[j].y,
                        "batom2z" => p.pos[j].z,
                        "bforceX" => force.x,
                        "bforceY" => force.y,
                        "bforceZ" => force.z,
                        "btorqueX" => moment.x,
                        "btorqueY" => moment.y,
                        "btorqueZ" => moment.z,
                        _ => {
                            if b.intact[k] {
                                0.0
                            } else {
                                1.0
                            }
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// `compute`.
    pub(in super::super) fn cmd_compute(&mut self, w: &[String]) -> Result<()> {
        if w.len() < 4 {
            return Err(self.err("compute needs ID GROUP STYLE"));
        }
        let (id, group, style) = (w[1].clone(), w[2].clone(), w[3].as_str());
        if group != "all" {
            self.members(&group)?;
        }
        let c = match style {
            "property/local" => {
                let fields: Vec<String> = w[4..].to_vec();
                if fields.is_empty() {
                    return Err(self.err("compute property/local needs fields"));
                }
                let known = [
                    "batom1",
                    "batom2",
                    "btype",
                    "beqdist",
                    "bbondbroken",
                    "batom1x",
                    "batom1y",
                    "batom1z",
                    "batom2x",
                    "batom2y",
                    "batom2z",
                    "bforceX",
                    "bforceY",
                    "bforceZ",
                    "btorqueX",
                    "btorqueY",
                    "btorqueZ",
                ];
                match fields.iter().find(|f| !known.contains(&f.as_str())) {
                    None => Compute::BondLocal(fields),
                    Some(f) => Compute::Unsupported(format!(
                        "property/local field '{f}' (only {})",
                        known.join(", ")
                    )),
                }
            }
            "pair/gran/local" => {
                if self.sim.is_some() {
                    return Err(self.err(
                        "compute pair/gran/local must be defined before the first run (LIGGGHTS \
                         refuses it after)",
                    ));
                }
                pair_gran_local_columns(&w[4..])
            }
            "reduce" => {
                let mode = self.arg(w, 4, "reduce mode")?.to_string();
                if !matches!(mode.as_str(), "sum" | "min" | "max" | "ave") {
                    return Err(self.err(format!("unknown reduce mode '{mode}'")));
                }
                if w.len() < 6 {
                    return Err(self.err("compute reduce needs inputs"));
                }
                Compute::Reduce {
                    group,
                    mode,
                    inputs: w[5..].to_vec(),
                }
            }
            "property/atom" => {
                let fields: Vec<String> = w[4..].to_vec();
                let mut q = Particles::default();
                q.push(V3::zeros(), 1.0, 1.0);
                match fields
                    .iter()
                    .find(|f| atom_field(&q, &[1], &[1.0], f, 0).is_none())
                {
                    _ if fields.is_empty() => {
                        return Err(self.err("compute property/atom needs fields"))
                    }
                    None => Compute::PropertyAtom(group, fields),
                    Some(f) => Compute::Unsupported(format!("property/atom field '{f}'")),
                }
            }
            "ke" => Compute::Ke(group),
            "erotate/sphere" => Compute::Erotate(group),
            "com" => Compute::Com(group),
            other => Compute::Unsupported(format!("style '{other}'")),
        };
        self.out.computes.insert(id, c);
        Ok(())
    }
}
