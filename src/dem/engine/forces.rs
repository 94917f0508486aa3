//! The force computation of the time step: the neighbour rebuild (with the spatial sort when it
//! is due), then the forces in a fixed order: external and body forces (gravity, the medium's
//! buoyancy and drag, or the lattice suspension's), sphere-sphere contacts with the lubrication
//! of near pairs, plane walls, mesh walls, bonds, the prescribed fluid's drag, prescribed
//! motions.

use super::*;
use crate::dem::contact::touching::OnsetBeta;
use crate::dem::neighbor::carry_over;
use crate::dem::wet::body_forces;

/// The mark of a pair new to the neighbour list (see [`Simulation::swap_pair_mark`]).
pub(super) const FRESH_MARK: u32 = u32::MAX - 1;

impl<B: BondLaw> Simulation<B> {
    pub(super) fn rebuild_neighbors(&mut self) {
        // The previous lists become the spares of the next rebuild: no allocation once the
        // buffers have grown to the scene's pair count.
        let (spare_pairs, spare_marks) = std::mem::take(&mut self.spare_pair_lists);
        let mut old_pairs = std::mem::replace(&mut self.neighbors.pairs, spare_pairs);
        let mut old_marks = std::mem::replace(&mut self.pair_marks, spare_marks);
        self.pair_marks.clear();
        let old_states = &self.pair_contacts.states;
        // The pair-list contact of `pair` before the rebuild, if it had one.
        let in_list = |pair: (u32, u32)| {
            old_pairs
                .binary_search(&pair)
                .ok()
                .map(|k| old_states[k].hist)
                .filter(|h| h.is_active())
        };
        let nb = self.bonds.len();
        let (bi, bj) = (&self.bonds.i, &self.bonds.j);
        let key = |b: usize| (bi[b].min(bj[b]), bi[b].max(bj[b]));
        // New bonds (and every bond of a checkpoint that did not have the field) start with
        // their contact off, so they take it over from the pair list below.
        self.bond_contact_on.resize(nb, false);
        // The contacts of bonds broken since the last rebuild go to the pair list.
        let mut handed: HashMap<(u32, u32), ContactHistory> = HashMap::new();
        for b in 0..nb {
            if !self.bonds.intact[b] && self.bond_contact_on[b] {
                let (blk, k) = (&mut self.bonds.history[b / LANES], b % LANES);
                let h = blk.contact_history(k);
                if h.is_active() {
                    handed.insert(key(b), h);
                }
                blk.set_contact_history(k, &ContactHistory::default());
                self.bond_contact_on[b] = false;
            }
        }
        // Each intact bonded pair's contact is evaluated with its (first) bond, or not at all
        // with `disable_bonded_contact` (LIGGGHTS `disableNormalContact`).
        let mut bonded: HashSet<(u32, u32)> = HashSet::new();
        for b in 0..nb {
            if !self.bonds.intact[b] {
                continue;
            }
            let first = bonded.insert(key(b));
            let on = first && !self.disable_bonded_contact;
            if on != self.bond_contact_on[b] {
                let h = if on {
                    handed
                        .remove(&key(b))
                        .or_else(|| in_list(key(b)))
                        .unwrap_or_default()
                } else {
                    ContactHistory::default()
                };
                self.bonds.history[b / LANES].set_contact_history(b % LANES, &h);
                self.bond_contact_on[b] = on;
            }
        }
        self.bonds_at_rebuild = nb;
        let p = &self.particles;
        self.r_max_m = p.radius.iter().copied().fold(0.0, f64::max);
        if bonded.is_empty() {
            self.neighbors.rebuild(&p.pos, &p.radius, |_, _| false);
        } else {
            self.neighbors.rebuild(&p.pos, &p.radius, |i, j| {
                bonded.contains(&(i as u32, j as u32))
            });
        }
        let new = &self.neighbors.pairs;
        if handed.is_empty() {
            self.pair_contacts
                .carry_over(&old_pairs, new, |_| ContactState::default());
        } else {
            let fresh = |pair| ContactState {
                hist: handed.get(&pair).copied().unwrap_or_default(),
                ..ContactState::default()
            };
            self.pair_contacts.carry_over(&old_pairs, new, fresh);
        }
        if self.mark_pairs {
            // Marks switched on since the last rebuild start fresh.
            old_marks.resize(old_pairs.len(), FRESH_MARK);
            carry_over(
                &old_pairs,
                &old_marks,
                new,
                |_| FRESH_MARK,
                &mut self.pair_marks,
            );
        }
        if self.contact.keep_ended_history {
            // LIGGGHTS keeps an ended contact's history only until the next rebuild, which
            // restores the histories of the pairs touching at that moment.
            let p = &self.particles;
            self.pair_contacts.clear_states_where(|k| {
                let (i, j) = (new[k].0 as usize, new[k].1 as usize);
                let rs = p.radius[i] + p.radius[j];
                (p.pos[i] - p.pos[j]).norm_squared() >= rs * rs
            });
        }
        old_pairs.clear();
        old_marks.clear();
        self.spare_pair_lists = (old_pairs, old_marks);
        if self.pack_broken_bonds && self.broken_since_pack >= (nb / 32).max(LANES) {
            self.pack_bonds();
        }
        // Until the next rebuild, bonds only break and contacts only end: none past the last
        // bond that is intact or carries its contact acts.
        let (intact, on) = (&self.bonds.intact, &self.bond_contact_on);
        self.live_bonds = (0..nb)
            .rposition(|b| intact[b] || on[b])
            .map_or(0, |b| b + 1);
    }

    /// Computes all forces and torques on the spheres at the current state.
    pub fn compute_forces(&mut self) {
        if self.neighbors.skin == 0.0 {
            let r_min = self
                .particles
                .radius
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            self.neighbors.skin = if r_min.is_finite() { 0.4 * r_min } else { 0.0 };
        }
        if self.bond_constants.bonds() != self.bonds.len() {
            // Bonds edited directly through the public list.
            self.bond_constants.clear_bonds();
            self.refresh_bond_constants();
        }
        let clock = std::time::Instant::now();
        let lubrication = self.medium.as_ref().and_then(|m| m.lubrication());
        // Pairs within the lubrication's reach stay in the list between rebuilds.
        let margin = lubrication.map_or(0.0, |l| l.range_m(self.r_max_m));
        let rebuilt = self.bonds_at_rebuild != self.bonds.len()
            || self
                .neighbors
                .needs_rebuild_within(&self.particles.pos, margin);
        if rebuilt {
            if self.sort_due() {
                self.sort_spheres();
            } else {
                self.rebuild_neighbors();
            }
        }
        let lap = |slot: &mut f64, since: &mut std::time::Instant| {
            let now = std::time::Instant::now();
            *slot += (now - *since).as_secs_f64();
            *since = now;
        };
        let mut since = clock;
        lap(&mut self.timing.neighbor_s, &mut since);
        let (dt, step, from) = (self.dt, self.step, self.parallel_from_items);
        self.log.clear();
        let omega = self.mesh_walls.as_ref().map_or(0.0, |w| w.stirrer_omega());
        let p = &mut self.particles;
        match (&self.medium, &mut self.suspension) {
            (Some(m), Some(s)) => s.bead_forces(p, &m.gravity_m_s2, m.external_force),
            (Some(m), None) => {
                let (g, wet, ext) = (&m.gravity_m_s2, m.wet.as_ref(), m.external_force);
                body_forces(p, g, wet, omega, ext, from)
            }
            (None, _) => {
                for k in 0..p.len() {
                    p.force[k] = p.external_force[k];
                    p.torque[k] = Vector3::zeros();
                }
            }
        }
        // The wet restitution sets each contact's damping at its onset.
        let wet_onset = self.medium.as_ref().and_then(|m| m.onset());
        let onset = wet_onset.as_ref().map(|o| o as &dyn OnsetBeta);
        // Sphere-sphere contacts of the pairs without an intact bond (at the last neighbour
        // rebuild), their forces added in pair order (whatever the thread count), with the
        // lubrication's near pairs.
        self.contact_energy = 0.0;
        if !self.neighbors.pairs.is_empty() {
            let p = &mut self.particles;
            let c = PairStep {
                contact: self.contact,
                t_over_n: self.contact.damping_ratio_t_over_n(),
                onset,
                step,
                dt,
                uniform: PairStep::uniform_of(&p.radius, &p.mass),
            };
            let near = lubrication.map(|l| (1.0 + 0.5 * l.range_over_radius).powi(2));
            let log = self.log_contacts.then_some(&mut self.log);
            let pairs = &self.neighbors.pairs;
            let pc = &mut self.pair_contacts;
            let sums = if self.track_energy {
                let sums = pc.evaluate::<true>(pairs, p, &c, near, log, from);
                self.energy.contact_dissipated_j += sums.dissipated_j;
                self.energy.history_artifact_j += sums.artifact_j;
                sums
            } else {
                pc.evaluate::<false>(pairs, p, &c, near, log, from)
            };
            self.contact_energy += sums.elastic_j;
            if let Some(l) = lubrication {
                l.add_near(pairs, pc.near(), p, &mut self.lub_force, from);
            }
        }
        lap(&mut self.timing.pair_s, &mut since);
        self.plane_walls();
        if let Some(w) = &mut self.mesh_walls {
            let log = self.log_contacts.then_some(&mut self.log);
            w.phase(
                &mut self.particles,
                &self.contact,
                onset,
                step,
                dt,
                log,
                from,
            );
        }
        lap(&mut self.timing.wall_s, &mut since);
        // Bonds with the contacts of their pairs, their forces added in bond order (whatever
        // the thread count).
        self.bond_energy = 0.0;
        if !self.bonds.is_empty() {
            let breaks_before = self.breaks.len();
            match (self.track_energy, run_parallel(self.bonds.len(), from)) {
                (true, false) => self.bonds_serial::<true>(),
                (false, false) => self.bonds_serial::<false>(),
                (e, true) => self.bonds_parallel(e),
            }
            self.broken_since_pack += self.breaks.len() - breaks_before;
        }
        let p = &mut self.particles;
        if let Some(fluid) = &self.fluid {
            for k in 0..p.len() {
                let (f, t) = fluid.drag(k, &p.pos[k], p.radius[k], &p.vel[k], &p.omega[k]);
                p.force[k] += f;
                p.torque[k] += t;
                // Energy the fluid takes from the spheres (negative where the flow drives them).
                self.energy.fluid_dissipated_j -= (f.dot(&p.vel[k]) + t.dot(&p.omega[k])) * dt;
            }
        }
        lap(&mut self.timing.bond_s, &mut since);
        self.prescribed_motions();
        lap(&mut self.timing.integrate_s, &mut since);
    }

    /// The sphere-plane and sphere-mesh contacts of [`Simulation::walls`], in wall order.
    fn plane_walls(&mut self) {
        if self.walls.is_empty() {
            return;
        }
        let dt = self.dt;
        let p = &mut self.particles;
        let t_over_n = self.contact.damping_ratio_t_over_n();
        let (built_at, skin) = (self.neighbors.built_at(), self.neighbors.skin);
        let walls_rebuilt = self.neighbors.builds != self.walls_checked_at_build;
        self.walls_checked_at_build = self.neighbors.builds;
        for w in &mut self.walls {
            w.force = Vector3::zeros();
            w.moment = Vector3::zeros();
            // The spheres that may touch the wall: the others have no contact and no history.
            w.refresh_near(walls_rebuilt, built_at, &p.radius, skin);
            let near = std::mem::take(&mut w.near.spheres);
            for &i in &near {
                let i = i as usize;
                let Some((n, delta, r_wall)) = w.touch(&p.pos[i], p.radius[i]) else {
                    let h = &mut w.history[i];
                    if h.is_active() {
                        if self.track_energy {
                            self.energy.history_artifact_j += h.energy();
                        }
                        *h = ContactHistory::default();
                    }
                    continue;
                };
                let r_eff = if r_wall.is_finite() {
                    p.radius[i] * r_wall / (p.radius[i] + r_wall)
                } else {
                    p.radius[i]
                };
                let g = PairGeometry {
                    n,
                    delta,
                    r_eff,
                    m_eff: p.mass[i],
                    // The wall's point at the contact (the closest point to the centre) moves
                    // with the wall's translation and turn.
                    v_rel: p.vel[i] - w.velocity_at(&(p.pos[i] - (p.radius[i] - delta) * n)),
                    // LIGGGHTS's wall lever arm is R - delta/2 too (surface_model_default).
                    w_lever: (p.radius[i] - 0.5 * delta) * p.omega[i],
                };
                let c = self
                    .contact
                    .force_with_ratio(&g, &mut w.history[i], dt, t_over_n);
                p.force[i] += c.force;
                p.torque[i] -= (p.radius[i] - 0.5 * delta) * n.cross(&c.tangential);
                w.force -= c.force;
                w.moment -= (p.pos[i] - (p.radius[i] - delta) * n).cross(&c.force);
                if self.track_energy {
                    self.contact_energy += c.elastic_energy;
                    self.energy.contact_dissipated_j += c.dissipated;
                    self.energy.history_artifact_j += c.history_artifact;
                }
            }
            w.near.spheres = near;
        }
    }

    /// Records each sphere's force before its prescribed motion (when `record_forces`), then
    /// zeroes the forces of the spheres whose motion is prescribed (and the velocities of the
    /// frozen ones).
    fn prescribed_motions(&mut self) {
        let p = &mut self.particles;
        if self.record_forces {
            self.recorded_force.clone_from(&p.force);
        }
        if p.motion.iter().all(|m| *m == Motion::Free) {
            return;
        }
        for k in 0..p.len() {
            match p.motion[k] {
                Motion::Free => {}
                Motion::PrescribedVelocity => {
                    p.force[k] = Vector3::zeros();
                    p.torque[k] = Vector3::zeros();
                }
                Motion::Frozen => {
                    p.force[k] = Vector3::zeros();
                    p.torque[k] = Vector3::zeros();
                    p.vel[k] = Vector3::zeros();
                    p.omega[k] = Vector3::zeros();
                }
            }
        }
    }
}
