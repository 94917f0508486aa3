//! The dumps of a script: `dump custom`, `dump local` and `dump mesh/stl`, in LIGGGHTS's text
//! formats, and what they cannot write.

use super::*;

impl Interp<'_> {
    /// `dump`, `dump_modify`, `undump`, `write_dump`.
    pub(in super::super) fn cmd_dump(&mut self, w: &[String]) -> Result<()> {
        match w[0].as_str() {
            "dump" => {
                if w.len() < 6 {
                    return Err(self.err("dump needs ID GROUP STYLE N FILE ..."));
                }
                let id = w[1].clone();
                if self.out.dumps.iter().any(|d| d.id == id) {
                    return Err(self.err(format!("dump '{id}' already exists: undump it first")));
                }
                self.members(&w[2])?;
                let style = match w[3].as_str() {
                    "custom" => DumpStyle::Custom,
                    "local" => DumpStyle::Local,
                    "mesh/stl" => DumpStyle::MeshStl,
                    other => {
                        self.not_written(
                            &format!("dump {id}"),
                            &format!(
                                "dump style '{other}': only custom, local and mesh/stl are written"
                            ),
                        );
                        return Ok(());
                    }
                };
                let every = self.int(&w[4])?;
                let fields = w[6..].to_vec();
                if style == DumpStyle::MeshStl {
                    if !w[5].contains('*') {
                        return Err(self.err(
                            "dump mesh/stl writes one file per step: its file name needs a '*'",
                        ));
                    }
                    if let Some(m) = fields.iter().find(|m| !self.meshes.contains_key(*m)) {
                        return Err(self.err(format!(
                            "dump mesh/stl: '{m}' is not a mesh (fix mesh/surface)"
                        )));
                    }
                } else if fields.is_empty() {
                    return Err(self.err("dump without fields"));
                }
                if let Some(why) = self.dump_unsupported(style, &fields) {
                    self.not_written(&format!("dump {id}"), &why);
                    return Ok(());
                }
                let file = w[5].clone();
                let out = (!file.contains('*')).then(|| OutFile::new(&file));
                self.out.dumps.push(Dump {
                    id,
                    group: w[2].clone(),
                    style,
                    every,
                    file,
                    fields,
                    format: None,
                    out,
                    last: None,
                    first: false,
                });
                Ok(())
            }
            "dump_modify" => {
                let id = self.arg(w, 1, "dump id")?.to_string();
                let Some(k) = self.out.dumps.iter().position(|d| d.id == id) else {
                    if self.out.said.contains(&format!("dump {id}")) {
                        return Ok(());
                    }
                    return Err(self.err(format!("unknown dump '{id}'")));
                };
                let mut j = 2;
                while j < w.len() {
                    let v = self
                        .arg(w, j + 1, &format!("value of '{}'", w[j]))?
                        .to_string();
                    match w[j].as_str() {
                        "format" => {
                            let f: Vec<String> = v.split_whitespace().map(str::to_string).collect();
                            if f.len() != self.out.dumps[k].fields.len() {
                                return Err(self.err(format!(
                                    "dump_modify format has {} conversions for {} columns",
                                    f.len(),
                                    self.out.dumps[k].fields.len()
                                )));
                            }
                            self.out.dumps[k].format = Some(f);
                        }
                        // Atoms are written in id order anyway.
                        "sort" if v == "id" || v == "off" => {}
                        "first" => self.out.dumps[k].first = v == "yes",
                        "flush" => {}
                        other => self.not_written(
                            &format!("dump_modify {id} {other}"),
                            &format!("dump_modify '{other}' is not taken; the dump is written without it"),
                        ),
                    }
                    j += 2;
                }
                Ok(())
            }
            "undump" => {
                let id = self.arg(w, 1, "dump id")?.to_string();
                match self.out.dumps.iter().position(|d| d.id == id) {
                    Some(k) => {
                        let mut d = self.out.dumps.remove(k);
                        if let Some(f) = &mut d.out {
                            if let Some(dir) = &self.files.workdir {
                                f.flush(dir)?;
                            }
                        }
                        Ok(())
                    }
                    None if self.out.said.contains(&format!("dump {id}")) => Ok(()),
                    None => Err(self.err(format!("unknown dump '{id}'"))),
                }
            }
            _ => {
                // write_dump G custom FILE fields... [modify ...]
                if w.len() < 5 {
                    return Err(self.err("write_dump needs GROUP STYLE FILE fields"));
                }
                self.members(&w[1])?;
                let end = w.iter().position(|s| s == "modify").unwrap_or(w.len());
                let fields = w[4..end].to_vec();
                let style = match w[2].as_str() {
                    "custom" => DumpStyle::Custom,
                    "local" => DumpStyle::Local,
                    other => {
                        self.not_written(
                            &format!("write_dump {}", self.line),
                            &format!("dump style '{other}': only custom and local are written"),
                        );
                        return Ok(());
                    }
                };
                if let Some(why) = self.dump_unsupported(style, &fields) {
                    self.not_written(&format!("write_dump {}", self.line), &why);
                    return Ok(());
                }
                let mut format = None;
                let mut j = end + 1;
                while j < w.len() {
                    match w[j].as_str() {
                        "sort" => j += 2,
                        "format" => {
                            let f: Vec<String> = self
                                .arg(w, j + 1, "format")?
                                .split_whitespace()
                                .map(str::to_string)
                                .collect();
                            format = Some(f);
                            j += 2;
                        }
                        other => {
                            return Err(
                                self.err(format!("write_dump modify '{other}' is not supported"))
                            )
                        }
                    }
                }
                let mut d = Dump {
                    id: String::new(),
                    group: w[1].clone(),
                    style,
                    every: 0,
                    file: w[3].clone(),
                    fields,
                    format,
                    out: None,
                    last: None,
                    first: false,
                };
                if self.replay_to.is_none() {
                    self.write_dump(&mut d)?;
                }
                Ok(())
            }
        }
    }

    /// Why a dump's fields cannot be written, if they cannot.
    pub(super) fn dump_unsupported(&self, style: DumpStyle, fields: &[String]) -> Option<String> {
        match style {
            DumpStyle::MeshStl => None,
            DumpStyle::Custom => {
                let p = Particles::default();
                let mut q = p.clone();
                q.push(V3::zeros(), 1.0, 1.0);
                fields
                    .iter()
                    .find(|f| {
                        atom_field(&q, &[1], &[1.0], f, 0).is_none()
                            && !f.strip_prefix("v_").is_some_and(|v| self.is_atom_var(v))
                    })
                    .map(|f| format!("dump custom field '{f}' is not supported"))
            }
            DumpStyle::Local => {
                let mut cid = None;
                for f in fields {
                    let Some(rest) = f.strip_prefix("c_") else {
                        return Some(format!(
                            "dump local field '{f}': only c_ID[k] of a property/local compute"
                        ));
                    };
                    let c = rest.split('[').next().unwrap_or(rest);
                    if cid.is_some_and(|x| x != c) {
                        return Some("dump local of two computes".into());
                    }
                    cid = Some(c);
                    match self.out.computes.get(c) {
                        Some(Compute::BondLocal(_) | Compute::PairGranLocal(_)) => {}
                        Some(Compute::Unsupported(why)) => {
                            return Some(format!("compute '{c}' is not supported: {why}"))
                        }
                        _ => return Some(format!("'{f}' is not a property/local compute")),
                    }
                }
                None
            }
        }
    }

    /// The ASCII STL of the meshes `names` (all when empty) where they are now, as LIGGGHTS's
    /// `dump mesh/stl` writes it.
    pub(super) fn mesh_stl(&self, names: &[String]) -> String {
        let mut t = String::from("solid LIGGGHTS_STL_EXPORT\n");
        let g = |v: f64| c_format("%g", v);
        for m in &self.mesh_order {
            if !names.is_empty() && !names.contains(m) {
                continue;
            }
            let Some(mesh) = self.meshes.get(m) else {
                continue;
            };
            // A mesh moves rigidly: every wall of it has its displacement and its turn.
            let wall = self.sim.as_ref().and_then(|s| {
                let k = self
                    .wall_meta
                    .iter()
                    .position(|w| w.mesh.as_deref() == Some(m.as_str()))?;
                s.walls.get(k)
            });
            let shift = wall.map_or_else(V3::zeros, |w| w.displacement);
            let turn = wall.and_then(|w| w.spin).map(|s| {
                let axis = nalgebra::Unit::new_normalize(s.axis);
                (
                    s.origin,
                    nalgebra::Rotation3::from_axis_angle(&axis, s.turned_rad),
                )
            });
            for tri in &mesh.triangles {
                let v: Vec<V3> = tri
                    .iter()
                    .map(|x| match &turn {
                        Some((o, r)) => o + r * (x - o),
                        None => x + shift,
                    })
                    .collect();
                let n = (v[1] - v[0]).cross(&(v[2] - v[0]));
                let n = if n.norm() > 0.0 { n / n.norm() } else { n };
                let _ = writeln!(t, "  facet normal {} {} {}", g(n.x), g(n.y), g(n.z));
                t.push_str("    outer loop\n");
                for x in &v {
                    let _ = writeln!(t, "      vertex {} {} {}", g(x.x), g(x.y), g(x.z));
                }
                t.push_str("    endloop\n  endfacet\n");
            }
        }
        t.push_str("endsolid LIGGGHTS_STL_EXPORT\n");
        t
    }

    /// Writes one snapshot of dump `d` at the current step.
    pub(super) fn write_dump(&mut self, d: &mut Dump) -> Result<()> {
        let step = self.lig_step;
        if d.style == DumpStyle::MeshStl {
            let Some(dir) = self.files.workdir.clone() else {
                self.not_written(&format!("dump {}", d.file), NO_DIR);
                return Ok(());
            };
            let path = dir.join(d.file.replace('*', &step.to_string()));
            std::fs::write(&path, self.mesh_stl(&d.fields)).map_err(|e| Error::io(&path, e))?;
            d.last = Some(step);
            return Ok(());
        }
        let (lo, hi) = self.box_lohi.unwrap_or(([0.0; 3], [0.0; 3]));
        let mut t = String::new();
        let _ = writeln!(t, "ITEM: TIMESTEP\n{step}");
        let rows: Vec<Vec<f64>>;
        let ints: Vec<bool>;
        match d.style {
            DumpStyle::Custom => {
                let m = self.members(&d.group)?;
                let p = self.particles();
                // Atom-style variables, one column each.
                let mut var_cols = Vec::new();
                for f in &d.fields {
                    if let Some(v) = f.strip_prefix("v_") {
                        let vals = self.atom_var_values(v, &m).map_err(|e| self.err(e))?;
                        var_cols.push(vals);
                    }
                }
                rows = m
                    .iter()
                    .enumerate()
                    .map(|(r, &i)| {
                        let mut vc = var_cols.iter();
                        d.fields
                            .iter()
                            .map(|f| match atom_field(p, &self.types, &self.density, f, i) {
                                Some(v) => v,
                                None => vc.next().map_or(0.0, |c| c[r]),
                            })
                            .collect()
                    })
                    .collect();
                ints = d.fields.iter().map(|f| int_field(f)).collect();
                let _ = writeln!(t, "ITEM: NUMBER OF ATOMS\n{}", rows.len());
            }
            DumpStyle::Local | DumpStyle::MeshStl => {
                let cid = d.fields[0][2..]
                    .split('[')
                    .next()
                    .unwrap_or_default()
                    .to_string();
                let cf = match self.out.computes.get(&cid) {
                    Some(Compute::BondLocal(cf) | Compute::PairGranLocal(cf)) => cf.clone(),
                    _ => return Err(self.err(format!("dump {}: compute '{cid}' is gone", d.id))),
                };
                let cols: Vec<String> = d
                    .fields
                    .iter()
                    .map(|f| {
                        let k = f
                            .split_once('[')
                            .and_then(|(_, k)| k.trim_end_matches(']').parse::<usize>().ok())
                            .unwrap_or(1);
                        cf.get(k.wrapping_sub(1)).cloned().unwrap_or_default()
                    })
                    .collect();
                let picks: Vec<usize> = d
                    .fields
                    .iter()
                    .map(|f| {
                        f.split_once('[')
                            .and_then(|(_, k)| k.trim_end_matches(']').parse::<usize>().ok())
                            .unwrap_or(1)
                            .saturating_sub(1)
                            .min(cf.len().saturating_sub(1))
                    })
                    .collect();
                rows = self
                    .local_rows(&cid)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|r| picks.iter().map(|&k| r[k]).collect())
                    .collect();
                ints = vec![false; cols.len()];
                let _ = writeln!(t, "ITEM: NUMBER OF ENTRIES\n{}", rows.len());
            }
        }
        let _ = writeln!(t, "ITEM: BOX BOUNDS ff ff ff");
        for a in 0..3 {
            let _ = writeln!(t, "{} {}", c_format("%g", lo[a]), c_format("%g", hi[a]));
        }
        let head = if d.style == DumpStyle::Custom {
            "ATOMS"
        } else {
            "ENTRIES"
        };
        // LIGGGHTS ends the column list with a space.
        let _ = writeln!(t, "ITEM: {head} {} ", d.fields.join(" "));
        for r in &rows {
            for (c, v) in r.iter().enumerate() {
                let spec = match &d.format {
                    Some(f) => f[c].as_str(),
                    None if ints[c] => "%d",
                    None => "%g",
                };
                t.push_str(&c_format(spec, *v));
                t.push(' ');
            }
            t.push('\n');
        }
        let Some(dir) = self.files.workdir.clone() else {
            let tag = format!("dump {}", d.file);
            self.not_written(&tag, NO_DIR);
            return Ok(());
        };
        let prev = self.files.previous_outputs.clone();
        match &mut d.out {
            Some(f) => f.write(&dir, prev.as_deref(), &t)?,
            None => {
                let name = d.file.replace('*', &step.to_string());
                let path = dir.join(&name);
                std::fs::write(&path, t).map_err(|e| Error::io(&path, e))?;
            }
        }
        d.last = Some(step);
        Ok(())
    }
}
