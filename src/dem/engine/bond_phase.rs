//! The bond phase of the time step: the bonds evaluated a block of eight at a time on the SIMD level
//! in use, on one thread in bond order or in parallel chunks whose forces are gathered per sphere
//! ([`Incidence`]), breaks recorded in bond order.

use super::*;

/// For each sphere, the items (pairs or bonds) that act on it, in item order, as
/// `2 item + side` (side 0: the item's first sphere, 1: its second): the parallel force phases
/// add an item's forces to each sphere in the order the serial loop does, so both give the same
/// numbers to the last bit.
#[derive(Debug, Clone, Default)]
pub(super) struct Incidence {
    /// `start[k]..start[k + 1]` indexes `entries` for sphere k.
    pub(super) start: Vec<u32>,
    /// `2 item + side`.
    pub(super) entries: Vec<u32>,
    /// Items (and spheres) it was built for; rebuilt when they change.
    pub(super) built_for: Option<(usize, usize)>,
}

impl Incidence {
    /// Builds the incidence of `ends` (first and second sphere of each item) on `n` spheres.
    pub(super) fn build(&mut self, n: usize, ends: impl Iterator<Item = (u32, u32)> + Clone) {
        self.start.clear();
        self.start.resize(n + 1, 0);
        let mut items = 0;
        for (i, j) in ends.clone() {
            self.start[i as usize + 1] += 1;
            self.start[j as usize + 1] += 1;
            items += 1;
        }
        for k in 0..n {
            self.start[k + 1] += self.start[k];
        }
        self.entries.clear();
        self.entries.resize(2 * items, 0);
        let mut fill = self.start.clone();
        for (item, (i, j)) in ends.enumerate() {
            for (side, s) in [(0u32, i), (1, j)] {
                self.entries[fill[s as usize] as usize] = 2 * item as u32 + side;
                fill[s as usize] += 1;
            }
        }
        self.built_for = Some((items, n));
    }

    /// The entries of sphere k.
    #[inline]
    pub(super) fn of(&self, k: usize) -> &[u32] {
        &self.entries[self.start[k] as usize..self.start[k + 1] as usize]
    }
}

/// The bonds `b0..b1` of one history block, lanes of broken bonds (and past `b1`) inactive;
/// the contacts of the lanes in `contact_on` evaluated with them.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn block_topology<'a>(
    bi: &'a [u32],
    bj: &'a [u32],
    l0: &'a [f64],
    intact: &[bool],
    contact: &'a HertzMindlin,
    t_over_n: f64,
    contact_on: &[bool],
    b0: usize,
    b1: usize,
) -> BlockTopology<'a> {
    let mut active = [false; LANES];
    for (a, &ok) in active.iter_mut().zip(&intact[b0..b1]) {
        *a = ok;
    }
    let mut on = [false; LANES];
    for (a, &ok) in on.iter_mut().zip(&contact_on[b0..b1]) {
        *a = ok;
    }
    BlockTopology {
        i: &bi[b0..b1],
        j: &bj[b0..b1],
        l0: &l0[b0..b1],
        active,
        contact: on.iter().any(|&o| o).then_some(BondedContact {
            law: contact,
            t_over_n,
            on,
        }),
    }
}

/// The bond blocks of one parallel chunk (bonds from `b_first`), evaluated into `outs`.
pub(super) struct BondChunk<'a, 's, B: BondLaw, const E: bool> {
    law: &'a B,
    constants: &'a B::Table,
    spheres: &'a SphereView<'s>,
    /// Bond ends, lengths and which are intact.
    topology: (&'a [u32], &'a [u32], &'a [f64], &'a [bool]),
    /// Contact law, its `t_over_n` and the bonds whose pair contact is evaluated.
    contact: (&'a HertzMindlin, f64, &'a [bool]),
    b_first: usize,
    nb: usize,
    dt: f64,
    hists: &'a mut [HistoryBlock],
    outs: &'a mut [BondForces],
    extra: &'a mut [Option<BondResponse>],
    broke: &'a mut bool,
}

/// What the parallel bond phase keeps of a bond for the per-sphere gather (one record, so the
/// gather reads one place per bond).
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct BondForces {
    /// Force on i (N).
    force_i: Vector3<f64>,
    /// Torque on i (N m).
    torque_i: Vector3<f64>,
    /// Torque on j (N m).
    torque_j: Vector3<f64>,
    /// The bond (or its pair's contact) acted this step.
    present: bool,
    /// It broke this step (its response is in `bond_extra`).
    broke: bool,
}

impl<B: BondLaw, const E: bool> simd::Kernel8 for BondChunk<'_, '_, B, E> {
    #[inline(always)]
    fn run<P: Pack8>(self) {
        let (bi, bj, l0, intact) = self.topology;
        let (contact, t_over_n, contact_on) = self.contact;
        let mut out = BlockResponse::default();
        for (m, hist) in self.hists.iter_mut().enumerate() {
            let b0 = self.b_first + m * LANES;
            let b1 = (b0 + LANES).min(self.nb);
            let lanes = m * LANES..m * LANES + (b1 - b0);
            let outs = &mut self.outs[lanes.clone()];
            let extra = &mut self.extra[lanes];
            let topo = block_topology(bi, bj, l0, intact, contact, t_over_n, contact_on, b0, b1);
            self.law.evaluate_block::<P, E>(
                self.constants,
                b0,
                topo,
                self.spheres,
                hist,
                self.dt,
                &mut out,
            );
            let broke = out.broke_sigma | out.broke_tau;
            for (k, (o, x)) in outs.iter_mut().zip(extra.iter_mut()).enumerate() {
                let broke_k = broke >> k & 1 == 1;
                *o = BondForces {
                    force_i: out.force_i(k),
                    torque_i: out.torque_i(k),
                    torque_j: out.torque_j(k),
                    present: out.is_present(k),
                    broke: broke_k,
                };
                if E || broke_k {
                    *x = out.get(k);
                }
            }
            *self.broke |= broke != 0;
        }
    }
}

impl<B: BondLaw> Simulation<B> {
    /// Packs the bond list ([`Bonds::pack`]) and its constants in the same order, at a
    /// neighbour rebuild once 1/32 of the bonds (at least a block of [`LANES`]) broke since the
    /// last packing: each packing copies the list once, so its cost stays a small fraction of
    /// the bond phase it shortens.
    pub(super) fn pack_bonds(&mut self) {
        let order = self.bonds.pack();
        let mut table = B::Table::default();
        for &b in &order {
            table.push_bond(self.bond_constants.get(b));
        }
        self.bond_constants = table;
        self.bond_contact_on = order.iter().map(|&b| self.bond_contact_on[b]).collect();
        self.bond_incidence.built_for = None;
        self.broken_since_pack = 0;
    }

    /// Records bond `b` as broken in this step.
    pub(super) fn record_break(&mut self, b: usize, res: &BondResponse, criterion: BreakCriterion) {
        self.bonds.intact[b] = false;
        if self.track_energy {
            self.energy.released_by_breakage_j += res.elastic_energy;
        }
        self.breaks.push(BreakEvent {
            step: self.step,
            time_s: self.time,
            i: self.bonds.i[b],
            j: self.bonds.j[b],
            criterion,
            sigma_pa: res.sigma,
            tau_pa: res.tau,
        });
    }

    /// The bond phase on one thread: the law evaluates a block of bonds at a time, and each
    /// bond's forces are added in bond order.
    // Not inlined into `compute_forces`: inlined, its code changed with unrelated edits of the
    // step (4 % per bond after the wall lists, `examples/dem_probe.rs`).
    #[inline(never)]
    pub(super) fn bonds_serial<const ENERGY: bool>(&mut self) {
        struct Serial<'a, B: BondLaw, const E: bool>(&'a mut Simulation<B>);
        impl<B: BondLaw, const E: bool> simd::Kernel8 for Serial<'_, B, E> {
            #[inline(always)]
            fn run<P: Pack8>(self) {
                self.0.bonds_serial_on::<P, E>()
            }
        }
        simd::run8(Serial::<B, ENERGY>(self))
    }

    /// [`Self::bonds_serial`] on the pack `P`.
    #[inline(always)]
    pub(super) fn bonds_serial_on<P: Pack8, const ENERGY: bool>(&mut self) {
        let dt = self.dt;
        let Particles {
            pos,
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            ..
        } = &mut self.particles;
        let spheres = SphereView {
            pos,
            vel,
            omega,
            radius,
            mass,
        };
        let Bonds {
            i: bi,
            j: bj,
            l0,
            history,
            intact,
        } = &mut self.bonds;
        let nb = bi.len();
        let (step, time) = (self.step, self.time);
        let (energy, breaks) = (&mut self.energy, &mut self.breaks);
        let bond_energy = &mut self.bond_energy;
        let contact_energy = &mut self.contact_energy;
        let t_over_n = self.contact.damping_ratio_t_over_n();
        let live_blocks = self.live_bonds.min(nb).div_ceil(LANES);
        let mut out = BlockResponse::default();
        for (blk, hist) in history.iter_mut().enumerate().take(live_blocks) {
            let b0 = blk * LANES;
            let b1 = (b0 + LANES).min(nb);
            let topo = block_topology(
                bi,
                bj,
                l0,
                intact,
                &self.contact,
                t_over_n,
                &self.bond_contact_on,
                b0,
                b1,
            );
            self.bond_law.evaluate_block::<P, ENERGY>(
                &self.bond_constants,
                b0,
                topo,
                &spheres,
                hist,
                dt,
                &mut out,
            );
            // The present lanes in lane (bond) order.
            let mut lanes = out.present;
            while lanes != 0 {
                let k = lanes.trailing_zeros() as usize;
                lanes &= lanes - 1;
                let b = b0 + k;
                let (i, j) = (bi[b] as usize, bj[b] as usize);
                if ENERGY {
                    energy.bond_dissipated_j += out.dissipated[k];
                    *contact_energy += out.contact_elastic[k];
                    energy.contact_dissipated_j += out.contact_dissipated[k];
                    energy.history_artifact_j += out.contact_artifact[k];
                }
                let f = out.force_i(k);
                force[i] += f;
                force[j] -= f;
                torque[i] += out.torque_i(k);
                torque[j] += out.torque_j(k);
                if let Some(criterion) = out.broke(k) {
                    intact[b] = false;
                    if ENERGY {
                        energy.released_by_breakage_j += out.elastic_energy[k];
                    }
                    breaks.push(BreakEvent {
                        step,
                        time_s: time,
                        i: i as u32,
                        j: j as u32,
                        criterion,
                        sigma_pa: out.sigma[k],
                        tau_pa: out.tau[k],
                    });
                } else if ENERGY {
                    *bond_energy += out.elastic_energy[k];
                }
            }
        }
    }

    /// The bond phase on all threads: every block of bonds on its own, then each sphere sums its
    /// bonds in bond order (the serial loop's order, so the same numbers); breaks and energies
    /// are then taken in bond order.
    pub(super) fn bonds_parallel(&mut self, energy: bool) {
        use rayon::prelude::*;
        let dt = self.dt;
        let nb = self.bonds.len();
        let n = self.particles.len();
        if self.bond_incidence.built_for != Some((nb, n)) {
            let (bi, bj) = (&self.bonds.i, &self.bonds.j);
            self.bond_incidence
                .build(n, bi.iter().copied().zip(bj.iter().copied()));
        }
        self.bond_out.resize(nb, BondForces::default());
        self.bond_extra.resize(nb, None);
        self.chunk_broke.clear();
        self.chunk_broke.resize(nb.div_ceil(CHUNK), false);
        {
            let Particles {
                pos,
                vel,
                omega,
                radius,
                mass,
                ..
            } = &self.particles;
            let spheres = SphereView {
                pos,
                vel,
                omega,
                radius,
                mass,
            };
            let Bonds {
                i: bi,
                j: bj,
                l0,
                history,
                intact,
            } = &mut self.bonds;
            let (bi, bj, l0, intact) = (&*bi, &*bj, &*l0, &*intact);
            let (law, constants) = (&self.bond_law, &self.bond_constants);
            let (contact, contact_on) = (&self.contact, &self.bond_contact_on);
            let t_over_n = contact.damping_ratio_t_over_n();
            history
                .par_chunks_mut(CHUNK / LANES)
                .zip(self.bond_out.par_chunks_mut(CHUNK))
                .zip(self.bond_extra.par_chunks_mut(CHUNK))
                .zip(self.chunk_broke.par_iter_mut())
                .enumerate()
                .for_each(|(c, (((hists, outs), extra), broke))| {
                    macro_rules! chunk {
                        ($e:literal) => {
                            simd::run8(BondChunk::<B, $e> {
                                law,
                                constants,
                                spheres: &spheres,
                                topology: (bi, bj, l0, intact),
                                contact: (contact, t_over_n, contact_on),
                                b_first: c * CHUNK,
                                nb,
                                dt,
                                hists,
                                outs,
                                extra,
                                broke,
                            })
                        };
                    }
                    if energy {
                        chunk!(true)
                    } else {
                        chunk!(false)
                    }
                });
        }
        {
            let (inc, outs) = (&self.bond_incidence, &self.bond_out);
            let Particles { force, torque, .. } = &mut self.particles;
            force
                .par_chunks_mut(CHUNK)
                .zip(torque.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (fs, ts))| {
                    for (m, (f, t)) in fs.iter_mut().zip(ts).enumerate() {
                        for &e in inc.of(c * CHUNK + m) {
                            let res = &outs[(e >> 1) as usize];
                            if !res.present {
                                continue;
                            }
                            if e & 1 == 0 {
                                *f += res.force_i;
                                *t += res.torque_i;
                            } else {
                                *f -= res.force_i;
                                *t += res.torque_j;
                            }
                        }
                    }
                });
        }
        if energy {
            for b in 0..nb {
                let Some(res) = self.bond_extra[b].filter(|_| self.bond_out[b].present) else {
                    continue;
                };
                self.energy.bond_dissipated_j += res.dissipated;
                self.contact_energy += res.contact.elastic;
                self.energy.contact_dissipated_j += res.contact.dissipated;
                self.energy.history_artifact_j += res.contact.artifact;
                if res.broke.is_none() {
                    self.bond_energy += res.elastic_energy;
                }
            }
        }
        for c in 0..self.chunk_broke.len() {
            if !self.chunk_broke[c] {
                continue;
            }
            for b in c * CHUNK..((c + 1) * CHUNK).min(nb) {
                if !self.bond_out[b].broke {
                    continue;
                }
                if let Some(res) = self.bond_extra[b] {
                    if let Some(criterion) = res.broke {
                        self.record_break(b, &res, criterion);
                    }
                }
            }
        }
    }
}
