//! The wall phase of the time step: per sphere (in parallel), the contacts with the mesh
//! bodies through the sphere's candidate triangles (renewed when it has moved a wall skin),
//! then the torques on the bodies and the contact log in sphere order.

use super::*;
use crate::dem::contact::touching::OnsetBeta;
use crate::dem::contact::{HertzMindlin, PairGeometry};
use crate::dem::mesh_grid::MeshContact;
use crate::dem::particles::Particles;
use crate::dem::simd::prefetch;
use crate::par::SyncPtr;
use rayon::prelude::*;

/// Spheres per rayon task.
const CHUNK: usize = 1024;

impl MeshWalls {
    /// The sphere-wall forces of step `step` (time step `dt`, s) on the spheres `p` with the
    /// contact law `contact` (each contact's damping from `onset` where given), added to
    /// `p.force` and `p.torque`; onsets and ends logged in `log` when given. From
    /// `parallel_from` spheres the per-sphere work runs on the rayon pool.
    #[allow(clippy::too_many_arguments)]
    pub fn phase(
        &mut self,
        p: &mut Particles,
        contact: &HertzMindlin,
        onset: Option<&dyn OnsetBeta>,
        step: u64,
        dt: f64,
        log: Option<&mut ContactLog>,
        parallel_from: usize,
    ) {
        let n = p.len();
        if !self.bodies.is_empty() {
            let bodies = &self.bodies;
            let contact = *contact;
            let t_over_n = contact.damping_ratio_t_over_n();
            let (pos, vel, om, radius, mass) = (&p.pos, &p.vel, &p.omega, &p.radius, &p.mass);
            let frc = SyncPtr(p.force.as_mut_ptr());
            let trq = SyncPtr(p.torque.as_mut_ptr());
            // Rotation of each body this step (computed once, not per bead).
            let mut rot = [(1.0, 0.0, true); 2];
            for (b, body) in bodies.iter().enumerate() {
                rot[b] = (
                    body.angle.cos(),
                    body.angle.sin(),
                    body.omega_z == 0.0 && body.angle == 0.0,
                );
            }
            let flat = &self.flat;
            let skin_w = self.skin_m;
            let per_bead = |k: usize,
                            states: &mut [ContactState; MAX_WALL_CONTACTS],
                            out: &mut BeadWallOut,
                            meta: &mut WallMeta,
                            lists: &mut WallLists| {
                meta.busy = 0;
                let x = pos[k];
                let r = radius[k];
                // Since the last force evaluation the bead moved `dt v` (v is the drift
                // velocity), and a body turning by `omega dt` moved the bead's body-frame
                // position by at most `|omega| dt rho` more; 1e-12 m covers round-off.
                let moved = dt * vel[k].norm() + 1e-12;
                let rho = (x.x * x.x + x.y * x.y).sqrt();
                let mut renew = [false; 2];
                let mut any = false;
                for (b, body) in bodies.iter().enumerate() {
                    let turn = if meta.axial[b] {
                        0.0
                    } else {
                        body.omega_z.abs() * dt * rho
                    };
                    meta.clear[b] -= moved + turn;
                    renew[b] = meta.clear[b] <= 0.0;
                    any |= renew[b] || meta.n_cand[b] > 0;
                }
                // A bead touching a body has that body's triangle in its list.
                if !any {
                    debug_assert!(meta.held == 0);
                    return;
                }
                meta.busy = 1;
                let mut dropped = 0u8;
                let mut found = [MeshContact {
                    region: 0,
                    normal: V3::zeros(),
                    delta_m: 0.0,
                }; MAX_WALL_CONTACTS];
                let mut hits = [(0u8, 0usize); 2];
                let mut nf = 0;
                for (b, body) in bodies.iter().enumerate() {
                    if !renew[b] && meta.n_cand[b] == 0 {
                        continue;
                    }
                    let (c, s, fixed) = rot[b];
                    // Body frame: rotate by -angle about z.
                    let xb = if fixed {
                        x
                    } else {
                        V3::new(c * x.x + s * x.y, -s * x.x + c * x.y, x.z)
                    };
                    // A bead far from a turning body's profile about its axis keeps clear of it
                    // for as long as it moves less than that distance: no gather, no turn.
                    // (A zero skin turns every shortcut off: the reference of the tests.)
                    let ax = if renew[b] && body.omega_z != 0.0 && skin_w > 0.0 {
                        // 1e-9 m covers round-off.
                        flat[b].axial_clearance(rho, x.z, r + AXIAL_CAP_M) - r - 1e-9
                    } else {
                        0.0
                    };
                    if renew[b] && ax > skin_w {
                        meta.n_cand[b] = 0;
                        meta.clear[b] = ax;
                        meta.axial[b] = true;
                        continue;
                    }
                    if renew[b] {
                        meta.axial[b] = false;
                        match flat[b].gather(&xb, r + skin_w, &mut lists.cand[b]) {
                            Some(m) => {
                                meta.n_cand[b] = m as u8;
                                meta.clear[b] = skin_w;
                            }
                            None => {
                                meta.n_cand[b] = u8::MAX;
                                meta.clear[b] = 0.0;
                            }
                        }
                    }
                    let nc = meta.n_cand[b];
                    if nc == 0 {
                        continue;
                    }
                    let cb = &lists.cand[b];
                    let query = |o: &mut [MeshContact]| {
                        if nc == u8::MAX {
                            body.grid.touch(&xb, r, o)
                        } else {
                            flat[b].touch_entries(&body.grid, &xb, r, &cb[..nc as usize], o)
                        }
                    };
                    let room = MAX_WALL_CONTACTS - nf;
                    if room == 0 {
                        let mut spare = [found[0]; 1];
                        dropped += query(&mut spare) as u8;
                        continue;
                    }
                    let m = query(&mut found[nf..]);
                    hits[b] = (m as u8, nf);
                    nf += m;
                }
                if nf == 0 && meta.held == 0 {
                    return;
                }
                meta.busy = 2;
                out.tz = [0.0; 2];
                out.n_onsets = 0;
                out.n_ended = 0;
                out.dropped = dropped;
                let held = meta.held as usize;
                let mut fresh_key = [u32::MAX; MAX_WALL_CONTACTS];
                let mut fresh = [ContactState::default(); MAX_WALL_CONTACTS];
                let mut f_sum = V3::zeros();
                let mut t_sum = V3::zeros();
                let mut q = 0;
                for (b, body) in bodies.iter().enumerate() {
                    let (c, s, _) = rot[b];
                    let (m, at) = hits[b];
                    for fc in &found[at..at + m as usize] {
                        let nb = fc.normal;
                        let nrm = V3::new(c * nb.x - s * nb.y, s * nb.x + c * nb.y, nb.z);
                        let cp = x - (r - fc.delta_m) * nrm;
                        let v_wall = body.omega_z * V3::new(-cp.y, cp.x, 0.0);
                        let g = PairGeometry {
                            n: nrm,
                            delta: fc.delta_m,
                            r_eff: r,
                            m_eff: mass[k],
                            v_rel: vel[k] - v_wall,
                            // LIGGGHTS 3.x wall lever `r - delta/2`.
                            w_lever: (r - 0.5 * fc.delta_m) * om[k],
                        };
                        let key = ((b as u32) << 24) | fc.region;
                        let mut st = lists.keys[..held]
                            .iter()
                            .position(|&w| w == key)
                            .map(|i| states[i])
                            .unwrap_or_default();
                        if !st.hist.is_active() {
                            let vn = -g.v_rel.dot(&nrm);
                            st.beta = match onset {
                                Some(o) => o.beta(r, mass[k], vn),
                                None => contact.beta,
                            };
                            st.onset_vn = vn;
                            st.onset_step = step;
                            st.max_delta = 0.0;
                            let vt = (g.v_rel - g.v_rel.dot(&nrm) * nrm).norm();
                            // The bead's surface point at the contact is -r n from its centre.
                            let v_surf = g.v_rel - r * om[k].cross(&nrm);
                            let vs = (v_surf - v_surf.dot(&nrm) * nrm).norm();
                            let i = out.n_onsets as usize;
                            out.onsets[i] = (body.kind as u8, vn, vt, vs);
                            out.n_onsets += 1;
                        }
                        st.max_delta = st.max_delta.max(fc.delta_m);
                        let cf = contact.force_with_beta(st.beta, &g, &mut st.hist, dt, t_over_n);
                        f_sum += cf.force;
                        t_sum -= (r - 0.5 * fc.delta_m) * nrm.cross(&cf.tangential);
                        // Torque on the body about the origin from the force on it at cp.
                        out.tz[b] += -(cp.x * cf.force.y - cp.y * cf.force.x);
                        fresh_key[q] = key;
                        fresh[q] = st;
                        q += 1;
                    }
                }
                // Contacts that ended.
                for (&w, ws) in lists.keys[..held].iter().zip(&states[..held]) {
                    if w == u32::MAX {
                        break;
                    }
                    if !fresh_key[..q].contains(&w) {
                        let i = out.n_ended as usize;
                        let kind = bodies[(w >> 24) as usize].kind as u8;
                        out.ended[i] = (kind, ws.max_delta, step - ws.onset_step, ws.onset_vn);
                        out.n_ended += 1;
                    }
                }
                // Only the slots in use change (the rest stay empty).
                lists.keys[..q].copy_from_slice(&fresh_key[..q]);
                states[..q].copy_from_slice(&fresh[..q]);
                let old = lists.keys.iter_mut().zip(states.iter_mut());
                for (w, ws) in old.take(held).skip(q) {
                    *w = u32::MAX;
                    *ws = ContactState::default();
                }
                meta.held = q as u8;
                if q > 0 {
                    // SAFETY: each bead index k is visited by exactly one task.
                    unsafe {
                        *frc.get().add(k) += f_sum;
                        *trq.get().add(k) += t_sum;
                    }
                }
            };
            let mut acc = WallSums {
                torque_z: [0.0; 2],
                visits: 0,
                dropped: 0,
                log,
            };
            if n >= parallel_from && rayon::current_num_threads() > 1 {
                self.block_sums.clear();
                self.block_sums
                    .resize(n.div_ceil(CHUNK), BlockSums::default());
                self.states
                    .par_chunks_mut(CHUNK)
                    .zip(self.out.par_chunks_mut(CHUNK))
                    .zip(self.meta.par_chunks_mut(CHUNK))
                    .zip(self.lists.par_chunks_mut(CHUNK))
                    .zip(self.block_sums.par_iter_mut())
                    .enumerate()
                    .for_each(|(c, ((((sl, ou), me), ca), sums))| {
                        let mut part = BlockSums::default();
                        for (j, (((s, o), m), a)) in sl
                            .iter_mut()
                            .zip(ou.iter_mut())
                            .zip(me.iter_mut())
                            .zip(ca.iter_mut())
                            .enumerate()
                        {
                            per_bead(c * CHUNK + j, s, o, m, a);
                            part.add(m.busy, o);
                        }
                        *sums = part;
                    });
                // The blocks in order; the beads of the blocks with something to log.
                for (c, part) in self.block_sums.iter().enumerate() {
                    acc.take(part);
                    if part.logged && acc.log.is_some() {
                        let (first, last) = (c * CHUNK, n.min((c + 1) * CHUNK));
                        let block = self.meta[first..last]
                            .iter()
                            .zip(&self.out[first..last])
                            .zip(&mass[first..last]);
                        for (j, ((m, o), &mk)) in block.enumerate() {
                            acc.log_bead(first + j, m.busy, o, mk);
                        }
                    }
                }
            } else {
                // One thread: each bead's output is summed and logged as soon as it is made,
                // block by block as the parallel phase sums, from one scratch entry that
                // stays in cache.
                let mut o = BeadWallOut::default();
                let mut part = BlockSums::default();
                for (k, &mk) in mass.iter().enumerate() {
                    if let Some(m) = self.meta.get(k + PREFETCH_AHEAD) {
                        let a = k + PREFETCH_AHEAD;
                        if m.n_cand != [0, 0] || m.clear[0] <= 0.0 || m.clear[1] <= 0.0 {
                            prefetch(self.lists.as_ptr().wrapping_add(a));
                        }
                        if m.held > 0 {
                            prefetch(self.states.as_ptr().wrapping_add(a));
                        }
                    }
                    let m = &mut self.meta[k];
                    per_bead(k, &mut self.states[k], &mut o, m, &mut self.lists[k]);
                    part.add(m.busy, &o);
                    acc.log_bead(k, m.busy, &o, mk);
                    if (k + 1) % CHUNK == 0 || k + 1 == n {
                        acc.take(&part);
                        part = BlockSums::default();
                    }
                }
            }
            self.torque_z = acc.torque_z;
            self.visits += acc.visits;
            self.dropped += acc.dropped;
        }
    }
}
