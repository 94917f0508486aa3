//! The time step as LIGGGHTS's Verlet makes it, driven from the interpreter: the integrators on
//! groups (`fix nve/sphere`), `fix move` (linear, wiggle, rotate), the post-force fixes in the
//! order they were defined (`fix setforce`, `addforce`, `freeze`, `viscous`, `gravity`), and
//! the setup force computation at the start of every `run`.
//!
//! One step: the integrators' initial integrate (half kick, drift) and `fix move`'s, the walls
//! moved, the engine's forces (pairs, walls, bonds), the post-force fixes, the integrators'
//! final integrate (half kick) and `fix move`'s. Every particle's engine [`Motion`] is `Free`:
//! the interpreter integrates, so a sphere no integrator owns stays where it is with the
//! velocity it has (which its contacts and bonds see), as in LIGGGHTS.

use super::*;

/// A `fix ID GROUP nve/sphere`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct Integrator {
    /// Fix id.
    pub id: String,
    /// Member atoms (indices).
    pub members: Vec<usize>,
}

/// What a post-force fix does to the force of its members.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) enum ForceKind {
    /// `fix setforce fx fy fz`: each component set (N) or left (`NULL`); expressions are
    /// evaluated every step.
    SetForce([Option<String>; 3]),
    /// `fix addforce fx fy fz` (N per atom), expressions evaluated every step.
    AddForce([String; 3]),
    /// `fix freeze`: force and torque zeroed (velocities by the integrator's zero kick).
    Freeze,
    /// `fix viscous gamma`: F -= gamma v (gamma in N s/m).
    Viscous(f64),
    /// `fix gravity`: m g added, g in m/s^2.
    Gravity(V3),
}

/// A post-force fix.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct ForceFix {
    /// Fix id.
    pub id: String,
    /// Member atoms (indices).
    pub members: Vec<usize>,
    /// What it does.
    pub kind: ForceKind,
    /// Sum over the members of the force before this fix acted at the last step (N):
    /// `f_ID[1..3]` of setforce, addforce and freeze.
    pub original: [f64; 3],
    /// The force per atom applied at the last step (N), for addforce.
    pub applied: [f64; 3],
}

/// How `fix move` moves its group.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) enum MoveStyle {
    /// Constant velocity per component (m/s), `NULL` components integrated from the force.
    Linear([Option<f64>; 3]),
    /// X = X0 + A sin(w t) per component (m), `NULL` components integrated; w = 2 pi / period.
    Wiggle([Option<f64>; 3], f64),
    /// Rotation about the axis through `point` (m) along `axis` (unit) at w = 2 pi / period
    /// (rad/s), right-hand rule; the angular velocity of the spheres is set too.
    Rotate { point: V3, axis: V3, omega: f64 },
}

/// A `fix ID GROUP move ...`.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub(super) struct MoveFix {
    /// Fix id.
    pub id: String,
    /// Member atoms (indices).
    pub members: Vec<usize>,
    /// The motion.
    pub style: MoveStyle,
    /// Positions of the members when the fix was defined (m).
    pub origin: Vec<V3>,
    /// LIGGGHTS step when the fix was defined.
    pub step0: u64,
}

impl MoveFix {
    /// Components this fix sets (the others it integrates from the force).
    fn sets(&self) -> [bool; 3] {
        match &self.style {
            MoveStyle::Linear(v) => [v[0].is_some(), v[1].is_some(), v[2].is_some()],
            MoveStyle::Wiggle(a, _) => [a[0].is_some(), a[1].is_some(), a[2].is_some()],
            MoveStyle::Rotate { .. } => [true; 3],
        }
    }
}

impl Interp<'_> {
    /// The setup of a `run` (LIGGGHTS's `Verlet::setup`): forces computed at the current state
    /// (the engine's bond histories advance by this computation as LIGGGHTS's `bond_style gran`
    /// ones do; contact histories advance too, where LIGGGHTS leaves them), then the
    /// post-force fixes.
    pub(super) fn setup_forces(&mut self) -> Result<()> {
        let sim = self.sim.as_mut().expect("built");
        for m in sim.particles.motion.iter_mut() {
            *m = Motion::Free;
        }
        for f in sim.particles.external_force.iter_mut() {
            *f = V3::zeros();
        }
        // LIGGGHTS's setup builds the neighbour lists (the pairs of bonds broken since the
        // last build become contacts) and computes the forces without advancing the contacts'
        // tangential histories (bonds' histories advance as in any step).
        sim.refresh_neighbors();
        // The walls of a moved mesh see it at rest when its move has not yet taken a step, or
        // when the move's fix comes before the wall's (whose setup then zeroes the velocity).
        let mut at_rest = Vec::new();
        for (k, m) in self.wall_meta.iter().enumerate() {
            let Some(mesh) = &m.mesh else { continue };
            if self.mesh_moves.values().any(|x| x == mesh)
                && (m.move_first || self.meshes_unmoved.contains(mesh))
            {
                let w = &mut sim.walls[k];
                at_rest.push((k, w.velocity, w.spin.map(|s| s.omega_rad_s)));
                w.velocity = V3::zeros();
                if let Some(s) = &mut w.spin {
                    s.omega_rad_s = 0.0;
                }
            }
        }
        sim.contact.history_frozen = true;
        sim.compute_forces();
        sim.contact.history_frozen = false;
        for (k, v, omega) in at_rest {
            let w = &mut sim.walls[k];
            w.velocity = v;
            if let (Some(s), Some(o)) = (&mut w.spin, omega) {
                s.omega_rad_s = o;
            }
        }
        self.post_force()
    }

    /// One LIGGGHTS step (see the module documentation); `lig_step` is advanced here.
    pub(super) fn step_once(&mut self) -> Result<()> {
        self.lig_step += 1;
        let sim = self.sim.as_mut().expect("built");
        sim.step += 1;
        sim.time += sim.dt;
        let dt = sim.dt;
        let h = 0.5 * dt;
        let p = &mut sim.particles;
        for ig in &self.integrators {
            for &i in &ig.members {
                let inv_i = 1.0 / (0.4 * p.mass[i] * p.radius[i] * p.radius[i]);
                p.vel[i] += (h / p.mass[i]) * p.force[i];
                p.omega[i] += (h * inv_i) * p.torque[i];
                p.pos[i] += dt * p.vel[i];
            }
        }
        for mv in &self.moves {
            let delta = (self.lig_step - mv.step0) as f64 * dt;
            let sets = mv.sets();
            for (k, &i) in mv.members.iter().enumerate() {
                let x0 = mv.origin[k];
                match &mv.style {
                    MoveStyle::Linear(v) => {
                        for a in 0..3 {
                            if let Some(va) = v[a] {
                                p.vel[i][a] = va;
                                p.pos[i][a] = x0[a] + va * delta;
                            }
                        }
                    }
                    MoveStyle::Wiggle(amp, period) => {
                        let w = 2.0 * std::f64::consts::PI / period;
                        let (s, c) = (w * delta).sin_cos();
                        for a in 0..3 {
                            if let Some(am) = amp[a] {
                                p.vel[i][a] = am * w * c;
                                p.pos[i][a] = x0[a] + am * s;
                            }
                        }
                    }
                    MoveStyle::Rotate { point, axis, omega } => {
                        let (s, c) = (omega * delta).sin_cos();
                        let d = x0 - point;
                        let cc = d.dot(axis) * axis;
                        let aa = d - cc;
                        let bb = axis.cross(&aa);
                        let disp = aa * c + bb * s;
                        p.pos[i] = point + cc + disp;
                        p.vel[i] = *omega * axis.cross(&disp);
                        p.omega[i] = *omega * axis;
                    }
                }
                for (a, _) in sets.iter().enumerate().filter(|(_, &set)| !set) {
                    p.vel[i][a] += h / p.mass[i] * p.force[i][a];
                    p.pos[i][a] += dt * p.vel[i][a];
                }
            }
        }
        for w in &mut sim.walls {
            w.advance(dt);
        }
        self.meshes_unmoved.clear();
        if std::mem::take(&mut self.mesh_rebuild_due) {
            sim.refresh_neighbors();
        }
        sim.compute_forces();
        self.mesh_moved_check();
        self.post_force()?;
        let sim = self.sim.as_mut().expect("built");
        let p = &mut sim.particles;
        for ig in &self.integrators {
            for &i in &ig.members {
                let inv_i = 1.0 / (0.4 * p.mass[i] * p.radius[i] * p.radius[i]);
                p.vel[i] += (h / p.mass[i]) * p.force[i];
                p.omega[i] += (h * inv_i) * p.torque[i];
            }
        }
        for mv in &self.moves {
            let sets = mv.sets();
            for &i in &mv.members {
                for (a, _) in sets.iter().enumerate().filter(|(_, &set)| !set) {
                    p.vel[i][a] += h / p.mass[i] * p.force[i][a];
                }
            }
        }
        Ok(())
    }

    /// LIGGGHTS rebuilds the neighbour lists at the next step when a node of a moving mesh
    /// moved more than half the skin since the last build (`MultiNodeMesh::decideRebuild`):
    /// the wall positions are noted at each build and checked at the other steps.
    fn mesh_moved_check(&mut self) {
        let sim = self.sim.as_ref().expect("built");
        let builds = sim.neighbors.builds;
        let state = |w: &Wall| (w.displacement, w.spin.map_or(0.0, |s| s.turned_rad));
        if builds != self.mesh_at_build.0 || self.mesh_at_build.1.len() != sim.walls.len() {
            self.mesh_at_build = (builds, sim.walls.iter().map(state).collect());
            return;
        }
        let half = 0.5 * sim.neighbors.skin;
        let moved = sim
            .walls
            .iter()
            .zip(&self.mesh_at_build.1)
            .any(|(w, (d0, t0))| {
                if !matches!(w.shape, WallShape::Mesh(_)) {
                    return false;
                }
                let (d, t) = state(w);
                // A turn by dt moves the farthest node by the chord 2 r sin(dt / 2).
                let chord = w
                    .spin
                    .map_or(0.0, |s| 2.0 * s.reach_m * (0.5 * (t - t0)).abs().sin());
                (d - d0).norm() + chord > half
            });
        self.mesh_rebuild_due = moved;
    }

    /// The post-force fixes in the order they were defined, on the engine's forces.
    pub(super) fn post_force(&mut self) -> Result<()> {
        if self.force_fixes.is_empty() {
            return Ok(());
        }
        let mut fixes = std::mem::take(&mut self.force_fixes);
        let r = self.apply_force_fixes(&mut fixes);
        self.force_fixes = fixes;
        r
    }

    fn apply_force_fixes(&mut self, fixes: &mut [ForceFix]) -> Result<()> {
        for fx in fixes.iter_mut() {
            let exprs: Option<[Option<&String>; 3]> = match &fx.kind {
                ForceKind::SetForce(e) => Some([e[0].as_ref(), e[1].as_ref(), e[2].as_ref()]),
                ForceKind::AddForce(e) => Some([Some(&e[0]), Some(&e[1]), Some(&e[2])]),
                _ => None,
            };
            let mut values = [None; 3];
            if let Some(ex) = exprs {
                for a in 0..3 {
                    if let Some(s) = ex[a] {
                        values[a] = Some(
                            evaluate(s, self)
                                .map_err(|m| self.err(format!("fix {}: {m}", fx.id)))?,
                        );
                    }
                }
            }
            let sim = self.sim.as_mut().expect("built");
            let p = &mut sim.particles;
            let mut orig = V3::zeros();
            for &i in &fx.members {
                orig += p.force[i];
            }
            fx.original = [orig.x, orig.y, orig.z];
            match &fx.kind {
                ForceKind::SetForce(_) => {
                    let v = values;
                    for &i in &fx.members {
                        for (a, x) in v.iter().enumerate() {
                            if let Some(x) = x {
                                p.force[i][a] = *x;
                            }
                        }
                    }
                }
                ForceKind::AddForce(_) => {
                    let v = values;
                    let add = V3::new(
                        v[0].unwrap_or(0.0),
                        v[1].unwrap_or(0.0),
                        v[2].unwrap_or(0.0),
                    );
                    fx.applied = [add.x, add.y, add.z];
                    for &i in &fx.members {
                        p.force[i] += add;
                    }
                }
                ForceKind::Freeze => {
                    for &i in &fx.members {
                        p.force[i] = V3::zeros();
                        p.torque[i] = V3::zeros();
                    }
                }
                ForceKind::Viscous(g) => {
                    for &i in &fx.members {
                        let v = p.vel[i];
                        p.force[i] -= *g * v;
                    }
                }
                ForceKind::Gravity(g) => {
                    for &i in &fx.members {
                        let m = p.mass[i];
                        p.force[i] += m * g;
                    }
                }
            }
        }
        Ok(())
    }

    /// `f_ID[k]` (k from 1) of a fix with a global vector, or `f_ID` of one with a scalar.
    pub(super) fn fix_value(&self, id: &str, k: Option<usize>) -> Option<f64> {
        if let Some(fx) = self.force_fixes.iter().find(|f| f.id == id) {
            return match (k, &fx.kind) {
                (
                    Some(k @ 1..=3),
                    ForceKind::SetForce(_) | ForceKind::AddForce(_) | ForceKind::Freeze,
                ) => Some(fx.original[k - 1]),
                _ => None,
            };
        }
        // A mesh (fix mesh/surface/stress) or primitive wall: the total force on it.
        let sim = self.sim.as_ref()?;
        let walls: Vec<usize> = (0..self.wall_meta.len())
            .filter(|&j| {
                self.wall_meta[j].mesh.as_deref() == Some(id)
                    || (self.wall_meta[j].mesh.is_none() && self.wall_meta[j].fix == id)
            })
            .collect();
        if walls.is_empty() {
            return None;
        }
        let f: V3 = walls.iter().map(|&j| sim.walls[j].force).sum();
        match k {
            Some(k @ 1..=3) => Some(f[k - 1]),
            // fix mesh/surface/stress: the torque about its reference point (which moves with
            // the mesh's translation).
            Some(k @ 4..=6) => {
                let mesh = self.meshes.get(id)?;
                let r = mesh.reference_point + sim.walls[walls[0]].displacement;
                let m: V3 = walls.iter().map(|&j| sim.walls[j].moment).sum();
                Some((m - r.cross(&f))[k - 4])
            }
            _ => None,
        }
    }

    /// Every index list the fixes and groups keep, after the atoms were deleted and reordered:
    /// `order` lists the old index of the atom now at each index (the deleted are absent).
    /// Member lists stay in increasing index order, the order LIGGGHTS visits atoms in.
    pub(super) fn renumber_atoms(&mut self, order: &[usize], old_len: usize) {
        let mut new = vec![usize::MAX; old_len];
        for (k, &i) in order.iter().enumerate() {
            new[i] = k;
        }
        let map = |v: &[usize]| -> Vec<usize> {
            let mut m: Vec<usize> = v
                .iter()
                .filter(|&&i| i < old_len && new[i] != usize::MAX)
                .map(|&i| new[i])
                .collect();
            m.sort_unstable();
            m
        };
        for ig in &mut self.integrators {
            ig.members = map(&ig.members);
        }
        for f in &mut self.force_fixes {
            f.members = map(&f.members);
        }
        for mv in &mut self.moves {
            let mut pairs: Vec<(usize, V3)> = mv
                .members
                .iter()
                .zip(&mv.origin)
                .filter(|(&i, _)| new[i] != usize::MAX)
                .map(|(&i, x)| (new[i], *x))
                .collect();
            pairs.sort_unstable_by_key(|p| p.0);
            mv.members = pairs.iter().map(|p| p.0).collect();
            mv.origin = pairs.iter().map(|p| p.1).collect();
        }
        for g in self.groups.values_mut() {
            *g = order
                .iter()
                .map(|&i| g.get(i).copied().unwrap_or(false))
                .collect();
        }
    }
}
