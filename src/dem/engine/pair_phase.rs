//! The sphere-sphere contacts of the time step: groups of pairs on one thread, or in parallel
//! chunks whose forces are summed in pair order.

use super::*;

impl<B: BondLaw> Simulation<B> {
    /// The pair phase on one thread: four pairs at a time, their forces added in pair order.
    pub(super) fn pairs_serial<const ENERGY: bool>(&mut self) {
        let dt = self.dt;
        let t_over_n = self.contact.damping_ratio_t_over_n();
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
        let spheres = PairSpheres {
            pos,
            vel,
            omega,
            radius,
            mass,
        };
        // Groups of 64: the outputs stay in the first-level cache.
        const GROUP: usize = 64;
        let mut outs = [PairOut::default(); GROUP];
        for (ps, hs) in self
            .neighbors
            .pairs
            .chunks(GROUP)
            .zip(self.pair_history.chunks_mut(GROUP))
        {
            let outs = &mut outs[..ps.len()];
            pair_group::<ENERGY>(&self.contact, t_over_n, &spheres, ps, hs, dt, outs);
            for (&(i, j), out) in ps.iter().zip(outs.iter()) {
                if ENERGY {
                    self.energy.history_artifact_j += out.artifact;
                }
                if !out.touching {
                    continue;
                }
                let (i, j) = (i as usize, j as usize);
                force[i] += out.force;
                force[j] -= out.force;
                torque[i] -= (spheres.radius[i] - out.half_delta) * out.n_cross_ft;
                torque[j] -= (spheres.radius[j] - out.half_delta) * out.n_cross_ft;
                if ENERGY {
                    self.contact_energy += out.elastic;
                    self.energy.contact_dissipated_j += out.dissipated;
                }
            }
        }
    }

    /// The pair phase on all threads: every pair on its own, then each sphere sums its pairs in
    /// pair order (the serial loop's order, so the same numbers).
    pub(super) fn pairs_parallel(&mut self, energy: bool) {
        use rayon::prelude::*;
        let dt = self.dt;
        let t_over_n = self.contact.damping_ratio_t_over_n();
        let n_pairs = self.neighbors.pairs.len();
        let n = self.particles.len();
        if self.pair_incidence.built_for != Some((n_pairs, n)) {
            self.pair_incidence
                .build(n, self.neighbors.pairs.iter().copied());
        }
        self.pair_out.resize(n_pairs, PairOut::default());
        {
            let Particles {
                pos,
                vel,
                omega,
                radius,
                mass,
                ..
            } = &self.particles;
            let (pairs, contact) = (&self.neighbors.pairs, &self.contact);
            let spheres = PairSpheres {
                pos,
                vel,
                omega,
                radius,
                mass,
            };
            self.pair_history
                .par_chunks_mut(CHUNK)
                .zip(self.pair_out.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (hs, outs))| {
                    let ps = &pairs[c * CHUNK..c * CHUNK + hs.len()];
                    if energy {
                        pair_group::<true>(contact, t_over_n, &spheres, ps, hs, dt, outs);
                    } else {
                        pair_group::<false>(contact, t_over_n, &spheres, ps, hs, dt, outs);
                    }
                });
        }
        {
            let (inc, outs) = (&self.pair_incidence, &self.pair_out);
            let Particles {
                force,
                torque,
                radius,
                ..
            } = &mut self.particles;
            let radius = &*radius;
            force
                .par_chunks_mut(CHUNK)
                .zip(torque.par_chunks_mut(CHUNK))
                .enumerate()
                .for_each(|(c, (fs, ts))| {
                    for (m, (f, t)) in fs.iter_mut().zip(ts).enumerate() {
                        let k = c * CHUNK + m;
                        for &e in inc.of(k) {
                            let out = &outs[(e >> 1) as usize];
                            if !out.touching {
                                continue;
                            }
                            if e & 1 == 0 {
                                *f += out.force;
                            } else {
                                *f -= out.force;
                            }
                            *t -= (radius[k] - out.half_delta) * out.n_cross_ft;
                        }
                    }
                });
        }
        if energy {
            for out in &self.pair_out {
                self.energy.history_artifact_j += out.artifact;
                if out.touching {
                    self.contact_energy += out.elastic;
                    self.energy.contact_dissipated_j += out.dissipated;
                }
            }
        }
    }
}
