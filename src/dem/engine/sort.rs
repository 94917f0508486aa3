//! The spatial sort of the spheres: slots reordered along the cells of the neighbour grid so
//! that neighbours sit close in memory, every per-sphere and per-pair state carried along.

use super::*;
use crate::dem::particles::permute;

impl<B: BondLaw> Simulation<B> {
    /// True when a spatial sort is due at this neighbour rebuild: `sort_every` steps since the
    /// last (or none yet), in a scene without bonds.
    pub(super) fn sort_due(&self) -> bool {
        self.sort_every > 0
            && self.bonds.is_empty()
            && !self.particles.is_empty()
            && self
                .last_sort
                .is_none_or(|s| self.step >= s + self.sort_every)
    }

    /// Reorders the spheres along space now (cells of the neighbour grid, z-y-x order),
    /// carrying every per-sphere and per-pair state along (`ids` follows), then rebuilds the
    /// neighbour list; a step does it at a neighbour rebuild every `sort_every` steps. Results
    /// do not depend on when it runs except through the summation order of forces (round-off).
    /// A scene with bonds is left as it is.
    pub fn sort_spheres(&mut self) {
        if !self.bonds.is_empty() || self.particles.is_empty() {
            return;
        }
        let p = &self.particles;
        let n = p.len();
        let r_max = p.radius.iter().copied().fold(0.0, f64::max);
        let cell = 2.0 * r_max + self.neighbors.skin;
        let mut lo = Vector3::repeat(f64::INFINITY);
        for x in &p.pos {
            lo = lo.inf(x);
        }
        let key = |x: &Vector3<f64>| {
            let c = (x - lo) / cell;
            ((c.z as u64) << 42) | ((c.y as u64) << 21) | (c.x as u64)
        };
        let mut perm: Vec<u32> = (0..n as u32).collect();
        perm.sort_by_key(|&i| (key(&p.pos[i as usize]), i));
        let mut inv = vec![0u32; n];
        for (new, &old) in perm.iter().enumerate() {
            inv[old as usize] = new as u32;
        }
        self.particles.reorder(&perm);
        permute(&mut self.recorded_force, &perm);
        permute(&mut self.ids, &perm);
        for w in &mut self.walls {
            permute(&mut w.history, &perm);
        }
        if let Some(m) = &mut self.mesh_walls {
            m.reorder(&perm);
        }
        if let Some(s) = &mut self.suspension {
            s.reorder(&perm);
        }
        // Pair states (and marks) under the new indices, sorted, so the rebuild's merge finds
        // them. The tangential displacement is that of the first sphere relative to the second:
        // a pair whose spheres change places takes it with the opposite sign.
        let marks = self.mark_pairs;
        let mut moved: Vec<((u32, u32), ContactState, u32)> = self
            .neighbors
            .pairs
            .iter()
            .zip(&self.pair_contacts.states)
            .enumerate()
            .map(|(k, (&(i, j), &st))| {
                let (a, b) = (inv[i as usize], inv[j as usize]);
                let mark = if marks { self.pair_marks[k] } else { 0 };
                let mut st = st;
                if a > b {
                    st.hist.shear = -st.hist.shear;
                }
                ((a.min(b), a.max(b)), st, mark)
            })
            .collect();
        moved.sort_unstable_by_key(|m| m.0);
        self.neighbors.pairs = moved.iter().map(|m| m.0).collect();
        self.pair_contacts
            .set_states(moved.iter().map(|m| m.1).collect());
        if marks {
            self.pair_marks = moved.iter().map(|m| m.2).collect();
        }
        // The integrator's factors are per slot: made again for the new order.
        self.verlet = Verlet::default();
        self.rebuild_neighbors();
        self.last_sort = Some(self.step);
    }
}
