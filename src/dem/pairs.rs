//! The sphere-sphere contacts of the time step: which neighbour pairs touch (a flag pass over
//! the pair list), then the touching ones four at a time ([`super::contact::touching`]), then
//! their forces added in pair order. One thread or several, the same numbers: per-pair work in
//! parallel, each sphere's forces added in pair order (on several threads per block of spheres,
//! `pairs/by_sphere.rs`), the energies summed per chunk of [`CHUNK`] touching pairs in pair
//! order and the chunks in order.

mod by_sphere;

use super::contact::touching::{PairForce, PairSpheres, PairStep, TouchingPairs};
use super::contact::ContactState;
use super::contact_log::{ContactKind, ContactLog, Ended, Onset};
use super::neighbor::carry_over;
use super::particles::Particles;
use crate::par::SyncPtr;
use by_sphere::BlockSums;
use nalgebra::Vector3;
use rayon::prelude::*;

type V3 = Vector3<f64>;

/// Touching pairs per chunk: per rayon task, and the unit of the energy sums (each chunk summed
/// in pair order, then the chunks in order, on any thread count).
pub const CHUNK: usize = 1024;

/// Pairs per block of the parallel flag and list passes.
const BLOCK: usize = 4 * CHUNK;

/// The energies of a pair phase (J): zero unless the energy budget is kept, except `elastic_j`.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairSums {
    /// Elastic energy in the touching contacts.
    pub elastic_j: f64,
    /// Dissipated in the step by damping and friction.
    pub dissipated_j: f64,
    /// History artifact of the step, with the tangential energy of the contacts that ended.
    pub artifact_j: f64,
}

/// The contact state of each neighbour pair and the scratch of the pair phase.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct PairContacts {
    /// State of each pair of the neighbour list (parallel to its pairs).
    pub states: Vec<ContactState>,
    /// Per pair: bit 0 = touching at this force evaluation, bit 1 = at the last one (its state
    /// is active), so that ends are found without reading every pair's state.
    touch: Vec<u8>,
    /// The touching pairs of the last evaluation (indices into the pair list, in order).
    touching: Vec<u32>,
    /// Pairs near but not touching at the last evaluation, in pair order (scratch).
    #[serde(skip)]
    near: Vec<u32>,
    /// Per touching pair: its contribution (scratch).
    #[serde(skip)]
    out: Vec<PairForce>,
    /// The state list before the last rebuild, kept for the next (no allocation once grown).
    #[serde(skip)]
    spare: Vec<ContactState>,
    /// Per block of the parallel list passes: its touching, near and ended pairs (scratch).
    #[serde(skip)]
    block_counts: Vec<[u32; 3]>,
    /// The pairs whose contact ended at the last evaluation, in pair order (scratch of the
    /// parallel list passes).
    #[serde(skip)]
    ended: Vec<u32>,
    /// Scratch of the parallel force sum.
    #[serde(skip)]
    block_sums: BlockSums,
    /// Per chunk of touching pairs: its energies and onsets (scratch of the parallel sum).
    #[serde(skip)]
    chunk_sums: Vec<ChunkSums>,
}

/// The energies (J) of one chunk of touching pairs, summed in pair order, and its onsets.
#[derive(Debug, Clone, Copy, Default)]
struct ChunkSums {
    elastic: f64,
    dissipated: f64,
    artifact: f64,
    onsets: u32,
}

impl ChunkSums {
    /// The sums of the chunk `outs`; the dissipated and artifact energies only with `ENERGY`.
    fn of<const ENERGY: bool>(outs: &[PairForce]) -> Self {
        let mut c = ChunkSums::default();
        for o in outs {
            c.elastic += o.elastic;
            if ENERGY {
                c.dissipated += o.dissipated;
                c.artifact += o.artifact;
            }
            c.onsets += o.onset as u32;
        }
        c
    }
}

impl PairContacts {
    /// Carries the states over from the pair list `old` to the rebuilt `new` (both sorted):
    /// a pair in both keeps its state, a new one gets `fresh(pair)`.
    pub fn carry_over(
        &mut self,
        old: &[(u32, u32)],
        new: &[(u32, u32)],
        fresh: impl FnMut((u32, u32)) -> ContactState,
    ) {
        let before = std::mem::replace(&mut self.states, std::mem::take(&mut self.spare));
        self.states.clear();
        carry_over(old, &before, new, fresh, &mut self.states);
        self.spare = before;
        self.spare.clear();
        self.touch.clear();
        self.touch
            .extend(self.states.iter().map(|s| !s.awaits_onset() as u8));
    }

    /// Resets to the fresh state every pair `k` for which `clear(k)` holds (its history gone).
    pub fn clear_states_where(&mut self, clear: impl Fn(usize) -> bool) {
        for (k, s) in self.states.iter_mut().enumerate() {
            if clear(k) {
                *s = ContactState::default();
                self.touch[k] = 0;
            }
        }
    }

    /// Replaces the states (a reordering of the spheres: `states` parallel to the new pair list).
    pub fn set_states(&mut self, states: Vec<ContactState>) {
        self.states = states;
        self.touch.clear();
        self.touch
            .extend(self.states.iter().map(|s| !s.awaits_onset() as u8));
    }

    /// The touching pairs of the last evaluation (indices into the pair list).
    pub fn touching(&self) -> &[u32] {
        &self.touching
    }

    /// The pairs of the last evaluation that were near but not touching (indices into the pair
    /// list, in order; only when [`PairContacts::evaluate`] was given a reach).
    pub fn near(&self) -> &[u32] {
        &self.near
    }

    /// The contacts of the neighbour pairs `pairs` of the spheres `p` for step `c`: forces and
    /// torques added to `p.force` and `p.torque` in pair order, the states updated, ends and
    /// onsets logged in `log` when given. With `near_reach` = `(reach / (ri + rj))^2` the pairs
    /// closer than that without touching are listed in [`PairContacts::near`]. From
    /// `parallel_from` pairs the per-pair work runs on the rayon pool. Without `ENERGY` only the
    /// elastic energy is summed.
    pub fn evaluate<const ENERGY: bool>(
        &mut self,
        pairs: &[(u32, u32)],
        p: &mut Particles,
        c: &PairStep<'_>,
        near_reach: Option<f64>,
        mut log: Option<&mut ContactLog>,
        parallel_from: usize,
    ) -> PairSums {
        let np = pairs.len();
        assert!(self.states.len() == np && self.touch.len() == np);
        let step = c.step;
        let mut sums = PairSums::default();
        let threads = rayon::current_num_threads() > 1;
        // Bit 2: near but not touching, within the reach bound.
        let loose2 = near_reach.unwrap_or(1.0);
        {
            /// Bits 0 (touching) and 2 (near, see above) of pair `(i, j)`'s flag.
            #[inline(always)]
            fn flag_of(p: &Particles, (i, j): (u32, u32), loose2: f64) -> u8 {
                let (i, j) = (i as usize, j as usize);
                let rs = p.radius[i] + p.radius[j];
                let d2 = (p.pos[i] - p.pos[j]).norm_squared();
                let touch = d2 < rs * rs;
                touch as u8 | (((!touch) & (d2 < rs * rs * loose2)) as u8) << 2
            }
            let pp = &*p;
            let flag = |k: usize| flag_of(pp, pairs[k], loose2);
            let want_near = near_reach.is_some();
            // A contact that ended: whatever its tangential spring held is lost (unless the
            // law keeps it, as LIGGGHTS does). Called in pair order.
            let keep = c.contact.keep_ended_history;
            let mut end = |s: &mut ContactState, log: &mut Option<&mut ContactLog>| {
                if ENERGY {
                    sums.artifact_j += s.hist.energy();
                }
                if let Some(log) = log.as_deref_mut() {
                    log.ended.push(Ended {
                        kind: ContactKind::Bead,
                        max_delta: s.max_delta,
                        steps: step - s.onset_step,
                        onset_vn: s.onset_vn,
                    });
                }
                *s = if keep {
                    ContactState::ended_keeping(s.hist)
                } else {
                    ContactState::default()
                };
            };
            self.touching.clear();
            self.touching.reserve(np);
            self.near.clear();
            if np >= parallel_from && threads {
                // Pass 1, per block of pairs on the rayon pool: the flags, and how many of the
                // block's pairs touch, are near and have ended.
                let blocks = np.div_ceil(BLOCK);
                let counts = &mut self.block_counts;
                counts.clear();
                counts.resize(blocks, [0; 3]);
                self.touch
                    .par_chunks_mut(BLOCK)
                    .zip(counts.par_iter_mut())
                    .enumerate()
                    .for_each(|(b, (fl, count))| {
                        let mut n = [0u32; 3];
                        for (j, f) in fl.iter_mut().enumerate() {
                            *f = flag(b * BLOCK + j) | ((*f & 1) << 1);
                            n[0] += (*f & 1) as u32;
                            n[1] += (want_near && *f & 4 != 0) as u32;
                            n[2] += (*f & 3 == 2) as u32;
                        }
                        *count = n;
                    });
                // Each block's first place in the three lists.
                let mut at = [0u32; 3];
                for count in counts.iter_mut() {
                    let n = *count;
                    *count = at;
                    for l in 0..3 {
                        at[l] += n[l];
                    }
                }
                let [nt, nn, ne] = at.map(|x| x as usize);
                self.near.reserve(nn);
                self.ended.clear();
                self.ended.reserve(ne);
                // Pass 2, per block on the rayon pool: the block's entries of the three lists
                // at its places, in pair order.
                let lists = [
                    SyncPtr(self.touching.as_mut_ptr()),
                    SyncPtr(self.near.as_mut_ptr()),
                    SyncPtr(self.ended.as_mut_ptr()),
                ];
                self.touch
                    .par_chunks(BLOCK)
                    .zip(counts.par_iter())
                    .enumerate()
                    .for_each(|(b, (fl, first))| {
                        let mut at = first.map(|x| x as usize);
                        for (j, &f) in fl.iter().enumerate() {
                            let k = (b * BLOCK + j) as u32;
                            let put = [f & 1 != 0, want_near && f & 4 != 0, f & 3 == 2];
                            for l in 0..3 {
                                if put[l] {
                                    // SAFETY: the blocks' places are disjoint ranges within
                                    // the reserved capacity of each list.
                                    unsafe { *lists[l].get().add(at[l]) = k };
                                    at[l] += 1;
                                }
                            }
                        }
                    });
                // SAFETY: every place 0..n of each list was written above.
                unsafe {
                    self.touching.set_len(nt);
                    self.near.set_len(nn);
                    self.ended.set_len(ne);
                }
                for &k in &self.ended {
                    end(&mut self.states[k as usize], &mut log);
                }
            } else {
                // One pass: flags and lists. The touching list is written without a branch
                // (the next slot is always written, the count moves on when the pair touches):
                // whether a pair touches is not predictable.
                let slots = &mut self.touching.spare_capacity_mut()[..np];
                let (states, near) = (&mut self.states, &mut self.near);
                let mut nt = 0;
                for (k, f) in self.touch.iter_mut().enumerate() {
                    *f = flag(k) | ((*f & 1) << 1);
                    let f = *f;
                    slots[nt].write(k as u32);
                    nt += (f & 1) as usize;
                    if want_near && f & 4 != 0 {
                        near.push(k as u32);
                    }
                    if f & 3 == 2 {
                        end(&mut states[k], &mut log);
                    }
                }
                // SAFETY: slots 0..nt were written above (nt <= np <= the capacity).
                unsafe { self.touching.set_len(nt) };
            }
        }
        let nt = self.touching.len();
        let touching = &self.touching;
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            ..
        } = p;
        let spheres = PairSpheres {
            pos,
            vel,
            omega,
            radius,
            mass,
        };
        let (radius, vel, pos, mass, omega) = (&*radius, &*vel, &*pos, &*mass, &*omega);
        // SAFETY: `touching` lists each touching pair once.
        let tp = unsafe { TouchingPairs::new(c, spheres, pairs, touching, &mut self.states) };
        // The onsets of touching pairs `t0..` with contributions `outs`, logged in pair order.
        let log_onsets = |t0: usize, outs: &[PairForce], log: &mut ContactLog| {
            for (l, _) in outs.iter().enumerate().filter(|(_, o)| o.onset) {
                let k = touching[t0 + l] as usize;
                let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
                let v_rel = vel[i] - vel[j];
                let dd = pos[i] - pos[j];
                let nrm = dd / dd.norm();
                let vt = (v_rel - v_rel.dot(&nrm) * nrm).norm();
                // Surface points at the contact: -r_i n on i, +r_j n on j (n from j to i).
                let v_surf =
                    v_rel - radius[i] * omega[i].cross(&nrm) - radius[j] * omega[j].cross(&nrm);
                let vs = (v_surf - v_surf.dot(&nrm) * nrm).norm();
                log.onsets.push(Onset {
                    kind: ContactKind::Bead,
                    vn: tp.onset_vn(t0 + l),
                    vt,
                    vs,
                    m_eff: mass[i] * mass[j] / (mass[i] + mass[j]),
                    beads: [i as u32, j as u32],
                });
            }
        };
        // Each chunk's energies are summed in pair order, then the chunks in order; the forces
        // and torques of each sphere are added in pair order, whichever way they were made.
        let mut add_chunk = |t0: usize, outs: &[PairForce], cs: &ChunkSums| {
            sums.elastic_j += cs.elastic;
            if ENERGY {
                sums.dissipated_j += cs.dissipated;
                sums.artifact_j += cs.artifact;
            }
            if let (Some(log), true) = (log.as_deref_mut(), cs.onsets > 0) {
                log_onsets(t0, outs, log);
            }
        };
        // Touching pair `t`'s force and torques added to its spheres.
        let add_pair = |t: usize, o: &PairForce, force: &mut [V3], torque: &mut [V3]| {
            let k = touching[t] as usize;
            let (i, j) = (pairs[k].0 as usize, pairs[k].1 as usize);
            force[i] += o.force;
            force[j] -= o.force;
            torque[i] -= o.lever_torque(radius[i]);
            torque[j] -= o.lever_torque(radius[j]);
        };
        let out = &mut self.out;
        if nt >= parallel_from && threads {
            out.resize(nt, PairForce::default());
            self.chunk_sums
                .resize(nt.div_ceil(CHUNK), ChunkSums::default());
            // SAFETY: the chunks are disjoint ranges, and no onset is read meanwhile.
            out.par_chunks_mut(CHUNK)
                .zip(self.chunk_sums.par_iter_mut())
                .enumerate()
                .for_each(|(c, (outs, cs))| {
                    unsafe { tp.eval_range::<ENERGY>(c * CHUNK, outs) };
                    *cs = ChunkSums::of::<ENERGY>(outs);
                });
            if !self
                .block_sums
                .add(pairs, touching, out, radius, force, torque)
            {
                for (t, o) in out.iter().enumerate() {
                    add_pair(t, o, force, torque);
                }
            }
            for (c, cs) in self.chunk_sums.iter().enumerate() {
                let t0 = c * CHUNK;
                add_chunk(t0, &out[t0..(t0 + CHUNK).min(nt)], cs);
            }
        } else {
            // One thread: each chunk's forces are added as soon as they are made, pair by pair
            // (the same arithmetic in the same order as the gather), in a buffer of one chunk.
            out.resize(CHUNK.min(nt), PairForce::default());
            for t0 in (0..nt).step_by(CHUNK) {
                let outs = &mut out[..CHUNK.min(nt - t0)];
                // SAFETY: one range at a time, on this thread.
                unsafe { tp.eval_range::<ENERGY>(t0, outs) };
                for (l, o) in outs.iter().enumerate() {
                    add_pair(t0 + l, o, force, torque);
                }
                add_chunk(t0, outs, &ChunkSums::of::<ENERGY>(outs));
            }
        }
        sums
    }
}
