//! Stress events of the bead-bead contacts: a pair's contacts counted as one event until the
//! pair's gap opens beyond a range (the lubrication range, a fraction of the pair's mean radius
//! `2 R*`). Beads of a dense bed touch again and again without leaving the film between them;
//! how often depends on how short their contacts are, that is on the DEM modulus, while the
//! events do not (docs/stressing_model.md, section 10).

use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;

/// The stress-event count of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct StressEvents {
    /// Gap over the pair's mean radius `2 R*` beyond which a pair has left the film (-).
    pub range_over_radius: f64,
    /// Pairs (bead ids, the smaller first) whose gap has not opened beyond the range since their
    /// last contact began.
    in_film: BTreeSet<(u32, u32)>,
    /// Normal onset energy `1/2 m* v_n^2` of each event's first contact (J).
    pub first_onset_energy_j: Vec<f64>,
    /// Slot of each bead id (scratch of [`Self::release`]).
    #[serde(skip)]
    slot_of: Vec<u32>,
}

impl StressEvents {
    /// A count with the range `range_over_radius` (gap over the pair's mean radius, -).
    pub fn new(range_over_radius: f64) -> Self {
        Self {
            range_over_radius,
            ..Default::default()
        }
    }

    /// Events counted so far.
    pub fn events(&self) -> usize {
        self.first_onset_energy_j.len()
    }

    /// Pairs in the film now.
    pub fn pairs_in_film(&self) -> usize {
        self.in_film.len()
    }

    /// Forgets which pairs are in the film (their next contacts are new events).
    pub fn clear_film(&mut self) {
        self.in_film.clear();
    }

    /// A contact of the beads with ids `a` and `b` began with normal onset energy `energy_j`
    /// (J); returns true when it is a new event (the pair was not in the film).
    pub fn onset(&mut self, a: u32, b: u32, energy_j: f64) -> bool {
        let new = self.in_film.insert((a.min(b), a.max(b)));
        if new {
            self.first_onset_energy_j.push(energy_j);
        }
        new
    }

    /// Takes out of the film every pair whose gap now exceeds the range, for beads at `pos` (m)
    /// with radii `radius` (m), `ids[slot]` the id of the bead in each slot.
    pub fn release(&mut self, ids: &[u32], pos: &[nalgebra::Vector3<f64>], radius: &[f64]) {
        if self.in_film.is_empty() {
            return;
        }
        self.slot_of.resize(ids.len(), 0);
        for (slot, &id) in ids.iter().enumerate() {
            self.slot_of[id as usize] = slot as u32;
        }
        let (slot_of, range) = (&self.slot_of, self.range_over_radius);
        self.in_film.retain(|&(a, b)| {
            let (i, j) = (slot_of[a as usize] as usize, slot_of[b as usize] as usize);
            let rs = radius[i] + radius[j];
            let mean_radius = 2.0 * radius[i] * radius[j] / rs;
            (pos[i] - pos[j]).norm() - rs <= range * mean_radius
        });
    }
}
