//! Fixes: integrators, properties, meshes and walls, motion and forces (`fix`, `fix_modify`,
//! `unfix`, `velocity`).

use super::*;

impl Interp<'_> {
    pub(super) fn known_fix(&self, id: &str) -> bool {
        self.integrators.iter().any(|f| f.id == id)
            || self.bond_create.as_ref().is_some_and(|b| b.id == id)
            || self.meshes.contains_key(id)
            || self.wall_meta.iter().any(|m| m.fix == id)
            || self.mesh_moves.contains_key(id)
            || self.force_fixes.iter().any(|f| f.id == id)
            || self.moves.iter().any(|f| f.id == id)
            || self.other_fixes.iter().any(|f| f == id)
    }

    pub(super) fn cmd_fix(&mut self, w: &[String]) -> Result<()> {
        if w.len() < 4 {
            return Err(self.err("fix needs ID GROUP STYLE"));
        }
        let (id, group, style) = (w[1].clone(), w[2].as_str(), w[3].as_str());
        // Redefining a fix of the same style replaces it, in its place among the post-force
        // fixes (LIGGGHTS's fix replacement); other redefinitions are refused.
        let mut slot = None;
        if self.known_fix(&id) {
            let same = match style {
                "nve/sphere" => self.integrators.iter().any(|f| f.id == id),
                "setforce" | "addforce" | "freeze" | "viscous" | "gravity" => self
                    .force_fixes
                    .iter()
                    .any(|f| f.id == id && f.kind.style() == style),
                "move" => self.moves.iter().any(|f| f.id == id),
                "print" => self.out_has_print(&id),
                _ => false,
            };
            if !same {
                return Err(self.err(format!(
                    "fix '{id}' redefined with another style (or a style that cannot be \
                     replaced): unfix it first"
                )));
            }
            slot = self.force_fixes.iter().position(|f| f.id == id);
            self.integrators.retain(|f| f.id != id);
            self.force_fixes.retain(|f| f.id != id);
            self.moves.retain(|f| f.id != id);
            self.unfix_output(&id)?;
            self.other_fixes.retain(|f| *f != id);
        }
        match style {
            "property/global" => self.fix_property(&id, w),
            "nve/sphere" => {
                if w.len() != 4 {
                    return Err(
                        self.err("only 'fix ID GROUP nve/sphere' (no options) is supported")
                    );
                }
                let members = self.members(group)?;
                self.integrators.push(motion::Integrator { id, members });
                Ok(())
            }
            "bond/create/gran" => {
                // fix ID G bond/create/gran Nevery itype jtype Rmin btype maxbonds doNorm yes
                let ok = w.len() == 12 && w[10] == "doNorm" && w[11] == "yes" && group == "all";
                if !ok {
                    return Err(self.err(
                        "only 'fix ID all bond/create/gran 1 1 1 FACTOR 1 MAXBONDS doNorm yes' is supported",
                    ));
                }
                let factor = self.num(&w[7])?;
                let max_per_atom = self.int(&w[9])? as usize;
                if self.bond_create.as_ref().is_some_and(|b| b.done) {
                    return Err(self.err("a second bond/create/gran is not supported"));
                }
                self.bond_create = Some(BondCreate {
                    id,
                    factor,
                    max_per_atom,
                    active: true,
                    done: false,
                });
                Ok(())
            }
            "mesh/surface" | "mesh/surface/stress" => self.fix_mesh(&id, w),
            "wall/gran" => self.fix_wall(&id, w),
            "move/mesh" => {
                // fix ID G move/mesh mesh M linear vx vy vz
                // fix ID G move/mesh mesh M rotate origin ox oy oz axis ax ay az period T
                let mesh = self.arg(w, 5, "mesh id")?.to_string();
                if w[4] != "mesh" {
                    return Err(self.err("expected 'fix ID G move/mesh mesh M linear|rotate ...'"));
                }
                if !self.meshes.contains_key(&mesh) {
                    return Err(self.err(format!("unknown mesh '{mesh}'")));
                }
                if self.mesh_moves.values().any(|x| *x == mesh) {
                    return Err(self.err("a second move/mesh on one mesh is not supported"));
                }
                match w.get(6).map(String::as_str) {
                    Some("linear") if w.len() == 10 => {
                        let v = V3::new(self.num(&w[7])?, self.num(&w[8])?, self.num(&w[9])?);
                        if let Some(m) = self.meshes.get_mut(&mesh) {
                            m.velocity = v;
                        }
                        self.set_mesh_velocity(&mesh, v);
                    }
                    Some("rotate")
                        if w.len() == 17
                            && w[7] == "origin"
                            && w[11] == "axis"
                            && w[15] == "period" =>
                    {
                        let o = V3::new(self.num(&w[8])?, self.num(&w[9])?, self.num(&w[10])?);
                        let a = V3::new(self.num(&w[12])?, self.num(&w[13])?, self.num(&w[14])?);
                        let period = self.num(&w[16])?;
                        if a.norm() == 0.0 || period == 0.0 {
                            return Err(self.err("move/mesh rotate: a zero axis or period"));
                        }
                        let omega = 2.0 * std::f64::consts::PI / period;
                        let a = a.normalize();
                        if let Some(m) = self.meshes.get_mut(&mesh) {
                            m.spin = Some((o, a, omega));
                        }
                        let idx: Vec<usize> = (0..self.wall_meta.len())
                            .filter(|&k| self.wall_meta[k].mesh.as_deref() == Some(mesh.as_str()))
                            .collect();
                        let walls = self.walls_mut();
                        for k in idx {
                            walls[k].set_spin(o, a, omega);
                        }
                    }
                    _ => return Err(self.err(
                        "only 'fix ID G move/mesh mesh M linear vx vy vz' and '... rotate origin \
                             ox oy oz axis ax ay az period T' are supported",
                    )),
                }
                self.meshes_unmoved.insert(mesh.clone());
                self.mesh_moves.insert(id, mesh);
                Ok(())
            }
            "setforce" | "addforce" | "freeze" | "viscous" | "gravity" => {
                let members = self.members(group)?;
                let kind = self.force_kind(style, w)?;
                let fx = motion::ForceFix {
                    id,
                    members,
                    kind,
                    original: [0.0; 3],
                    applied: [0.0; 3],
                };
                match slot {
                    Some(k) => self.force_fixes.insert(k, fx),
                    None => self.force_fixes.push(fx),
                }
                Ok(())
            }
            "move" => self.fix_move(id, group, w),
            "print" => {
                let id = id.clone();
                self.fix_print(&id, w)
            }
            "ave/time" => {
                let id = id.clone();
                self.fix_ave_time(&id, w)
            }
            "check/timestep/gran" => {
                self.fix_check_timestep(&id, w)?;
                self.other_fixes.push(id);
                Ok(())
            }
            "check/timestep/bond" => {
                self.other_fixes.push(id);
                Ok(())
            }
            _ => Err(self.err(format!("unsupported fix style '{style}'"))),
        }
    }

    pub(super) fn fix_property(&mut self, id: &str, w: &[String]) -> Result<()> {
        let what = self.arg(w, 4, "property name")?;
        let kind = self.arg(w, 5, "peratomtype or peratomtypepair")?;
        let vals: Vec<&String> = match kind {
            "peratomtype" => w[6..].iter().collect(),
            "peratomtypepair" => w.get(7..).map(|s| s.iter().collect()).unwrap_or_default(),
            _ => return Err(self.err(format!("unsupported property/global kind '{kind}'"))),
        };
        let v: Vec<f64> = vals.iter().map(|s| self.num(s)).collect::<Result<_>>()?;
        let Some(&first) = v.first() else {
            return Err(self.err("property/global without values"));
        };
        if v.iter().any(|&x| x != first) {
            return Err(self.err(
                "different materials per atom type are not supported (all values must be equal)",
            ));
        }
        let slot = match what {
            "youngsModulus" => &mut self.youngs,
            "poissonsRatio" => &mut self.poisson,
            "coefficientRestitution" => &mut self.restitution,
            "coefficientFriction" => &mut self.friction,
            other => return Err(self.err(format!("unsupported property/global '{other}'"))),
        };
        *slot = Some(first);
        self.other_fixes.push(id.to_string());
        Ok(())
    }

    pub(super) fn fix_mesh(&mut self, id: &str, w: &[String]) -> Result<()> {
        // fix ID G mesh/surface file F type T [scale s] [move dx dy dz] [curvature c]
        if w.len() < 8 || w[4] != "file" || w[6] != "type" {
            return Err(self.err("expected 'fix ID G mesh/surface file F.stl type T ...'"));
        }
        let path = self.root.join(&w[5]);
        if !path.is_file() {
            return Err(self.err(format!("STL file {} not found", path.display())));
        }
        let mut tris = read_stl(&path).map_err(|e| self.err(e))?;
        if let Ok(bytes) = std::fs::read(&path) {
            self.note_input(&w[5], &bytes);
        }
        let mut k = 8;
        let mut reference_point = V3::zeros();
        while k < w.len() {
            match w[k].as_str() {
                "reference_point" if k + 3 < w.len() => {
                    reference_point = V3::new(
                        self.num(&w[k + 1])?,
                        self.num(&w[k + 2])?,
                        self.num(&w[k + 3])?,
                    );
                    k += 4;
                }
                "scale" if k + 1 < w.len() => {
                    let s = self.num(&w[k + 1])?;
                    for t in &mut tris {
                        for v in t.iter_mut() {
                            *v *= s;
                        }
                    }
                    k += 2;
                }
                "move" if k + 3 < w.len() => {
                    let d = V3::new(
                        self.num(&w[k + 1])?,
                        self.num(&w[k + 2])?,
                        self.num(&w[k + 3])?,
                    );
                    for t in &mut tris {
                        for v in t.iter_mut() {
                            *v += d;
                        }
                    }
                    k += 4;
                }
                "curvature" | "stress" | "verbose" | "heal" if k + 1 < w.len() => k += 2,
                other => return Err(self.err(format!("unsupported mesh/surface option '{other}'"))),
            }
        }
        self.mesh_order.retain(|m| m != id);
        self.mesh_order.push(id.to_string());
        self.meshes.insert(
            id.to_string(),
            Mesh {
                triangles: tris,
                velocity: V3::zeros(),
                spin: None,
                reference_point,
            },
        );
        Ok(())
    }

    pub(super) fn fix_wall(&mut self, id: &str, w: &[String]) -> Result<()> {
        let ok = w.len() > 8
            && w[4] == "model"
            && w[5] == "hertz"
            && w[6] == "tangential"
            && w[7] == "history";
        if !ok {
            return Err(self
                .err("only 'fix ID G wall/gran model hertz tangential history ...' is supported"));
        }
        if w[2] != "all" {
            return Err(self.err("only walls acting on group 'all' are supported"));
        }
        let mut k = 8;
        while k + 1 < w.len() && matches!(w[k].as_str(), "rolling_friction" | "cohesion") {
            if w[k + 1] != "off" {
                return Err(self.err(format!("{} {} is not supported", w[k], w[k + 1])));
            }
            k += 2;
        }
        let n = self.particles().len();
        match w.get(k).map(String::as_str) {
            Some("mesh") => {
                if w.get(k + 1).map(String::as_str) != Some("n_meshes") {
                    return Err(self.err("expected 'mesh n_meshes N meshes M1 ...'"));
                }
                let nm = self.int(self.arg(w, k + 2, "n_meshes")?)? as usize;
                if w.get(k + 3).map(String::as_str) != Some("meshes") || w.len() < k + 4 + nm {
                    return Err(self.err("expected 'mesh n_meshes N meshes M1 ... MN'"));
                }
                let names = w[k + 4..k + 4 + nm].to_vec();
                self.trailing_wall_options(&w[k + 4 + nm..])?;
                for m in names {
                    let mesh = self
                        .meshes
                        .get(&m)
                        .ok_or_else(|| self.err(format!("unknown mesh '{m}'")))?;
                    let (vel, spin) = (mesh.velocity, mesh.spin);
                    let shapes: Vec<WallShape> = regions(&mesh.triangles)
                        .into_iter()
                        .map(|r| WallShape::Mesh(Box::new(r)))
                        .collect();
                    for s in shapes {
                        let mut wall = Wall::new(s, vel, n);
                        if let Some((o, a, om)) = spin {
                            wall.set_spin(o, a, om);
                        }
                        self.walls_mut().push(wall);
                        let move_first = self.mesh_moves.values().any(|x| x.as_str() == m.as_str());
                        self.wall_meta.push(WallMeta {
                            fix: id.to_string(),
                            mesh: Some(m.clone()),
                            move_first,
                        });
                    }
                }
                Ok(())
            }
            Some("primitive") => {
                // primitive type T {x,y,z}plane C
                if w.get(k + 1).map(String::as_str) != Some("type") || w.len() < k + 5 {
                    return Err(self.err("expected 'primitive type T xplane|yplane|zplane C'"));
                }
                let axis = match w[k + 3].as_str() {
                    "xplane" => 0,
                    "yplane" => 1,
                    "zplane" => 2,
                    other => {
                        return Err(self.err(format!(
                            "primitive wall '{other}' is not supported (only x/y/zplane)"
                        )))
                    }
                };
                let c = self.num(&w[k + 4])?;
                self.trailing_wall_options(&w[k + 5..])?;
                // The side of the spheres: LIGGGHTS planes act on both sides; the normal points to
                // where the spheres' centroid is.
                let p = self.particles();
                let mean = if p.is_empty() {
                    c + 1.0
                } else {
                    p.pos.iter().map(|x| x[axis]).sum::<f64>() / p.len() as f64
                };
                let mut normal = V3::zeros();
                normal[axis] = if mean >= c { 1.0 } else { -1.0 };
                let mut point = V3::zeros();
                point[axis] = c;
                self.walls_mut().push(Wall::new(
                    WallShape::Plane { point, normal },
                    V3::zeros(),
                    n,
                ));
                self.wall_meta.push(WallMeta {
                    fix: id.to_string(),
                    mesh: None,
                    move_first: false,
                });
                Ok(())
            }
            _ => Err(self.err("wall/gran needs 'mesh ...' or 'primitive ...'")),
        }
    }

    pub(super) fn trailing_wall_options(&self, rest: &[String]) -> Result<()> {
        if rest.len().is_multiple_of(2)
            && rest
                .chunks(2)
                .all(|c| c[0] == "store_force" && matches!(c[1].as_str(), "yes" | "no"))
        {
            Ok(())
        } else {
            Err(self.err(format!(
                "unsupported wall/gran options '{}'",
                rest.join(" ")
            )))
        }
    }

    pub(super) fn set_mesh_velocity(&mut self, mesh: &str, v: V3) {
        let idx: Vec<usize> = (0..self.wall_meta.len())
            .filter(|&k| self.wall_meta[k].mesh.as_deref() == Some(mesh))
            .collect();
        let walls = self.walls_mut();
        for k in idx {
            walls[k].velocity = v;
        }
    }

    pub(super) fn cmd_unfix(&mut self, w: &[String]) -> Result<()> {
        let id = self.arg(w, 1, "fix id")?.to_string();
        if !self.known_fix(&id) {
            return Err(self.err(format!("unknown fix '{id}'")));
        }
        self.integrators.retain(|f| f.id != id);
        self.force_fixes.retain(|f| f.id != id);
        self.moves.retain(|f| f.id != id);
        self.unfix_output(&id)?;
        self.unfix_ave_time(&id)?;
        self.check_ts.retain(|c| c.id() != id);
        if self.meshes.contains_key(&id) {
            if self
                .wall_meta
                .iter()
                .any(|m| m.mesh.as_deref() == Some(id.as_str()))
            {
                return Err(self.err("unfix of a mesh still used by a wall/gran is not supported"));
            }
            self.meshes.remove(&id);
            self.mesh_order.retain(|m| *m != id);
        }
        if let Some(mesh) = self.mesh_moves.remove(&id) {
            if let Some(m) = self.meshes.get_mut(&mesh) {
                m.velocity = V3::zeros();
                m.spin = None;
            }
            self.set_mesh_velocity(&mesh, V3::zeros());
            let idx: Vec<usize> = (0..self.wall_meta.len())
                .filter(|&k| self.wall_meta[k].mesh.as_deref() == Some(mesh.as_str()))
                .collect();
            // The walls stop where they are (the angle turned is kept for the mesh dumps).
            let walls = self.walls_mut();
            for k in idx {
                if let Some(s) = &mut walls[k].spin {
                    s.omega_rad_s = 0.0;
                }
            }
        }
        if self.wall_meta.iter().any(|m| m.fix == id) {
            let keep: Vec<bool> = self.wall_meta.iter().map(|m| m.fix != id).collect();
            let mut k = 0;
            self.walls_mut().retain(|_| {
                k += 1;
                keep[k - 1]
            });
            self.wall_meta.retain(|m| m.fix != id);
        }
        if self.bond_create.as_ref().is_some_and(|b| b.id == id) {
            if let Some(b) = self.bond_create.as_mut() {
                b.active = false;
                b.id.clear();
            }
        }
        self.other_fixes.retain(|f| *f != id);
        Ok(())
    }
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "fix" => |it, w| it.cmd_fix(w),
        "fix_modify" => cmd_fix_modify,
        "unfix" => |it, w| it.cmd_unfix(w),
        "velocity" => |it, w| it.cmd_velocity(w),
        "displace_atoms" => |it, w| it.cmd_displace_atoms(w),
        "delete_atoms" => |it, w| it.cmd_delete_atoms(w),
        _ => return None,
    };
    Some(run(it, w))
}

/// `fix_modify`.
fn cmd_fix_modify(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let id = it.arg(w, 1, "fix id")?;
    if let Some(bc) = it.bond_create.as_mut().filter(|b| b.id == id) {
        if w.len() == 4 && w[2] == "every" && w[3] == "0" {
            bc.active = false;
            return Ok(());
        }
    }
    if it.known_fix(id) && w.len() >= 4 && w[2] == "energy" {
        return Ok(());
    }
    Err(it.err("only 'fix_modify BONDCREATE every 0' is supported"))
}
