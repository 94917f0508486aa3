//! Stress events: the contacts of a bead pair, or of a bead and a wall body, counted as one
//! event until the gap between them opens beyond a range (the lubrication range: a fraction
//! of the pair's mean radius `2 R*`, of the bead's radius against a wall). Beads of a dense bed
//! touch again and again without leaving the film between them; how often depends on how
//! short their contacts are, that is on the DEM modulus, while the events do not
//! (docs/stressing_model.md, section 10). An event carries the largest normal onset energy of
//! its contacts: the deepest closure its beads reached on what lies between them.

use crate::dem::contact_log::ContactKind;
use crate::dem::mesh_walls::MeshWalls;
use nalgebra::Vector3;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::collections::HashMap;
use std::hash::{BuildHasherDefault, DefaultHasher};

type V3 = Vector3<f64>;

/// One stress event.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct StressEvent {
    /// Contact kind ([`ContactKind`] as u8: bead-bead 0, bead-stirrer 1, bead-chamber 2).
    pub kind: u8,
    /// Normal onset energy `1/2 m* v_n^2` of its first contact (J).
    pub first_energy_j: f64,
    /// The largest normal onset energy of its contacts (J).
    pub energy_j: f64,
    /// Surface sliding speed over normal speed at the onset of that contact (-).
    pub sliding_ratio: f64,
    /// Contacts it holds.
    pub contacts: u32,
}

/// The stress-event count of a run.
#[derive(Debug, Clone, Default, Serialize, Deserialize)]
pub struct StressEvents {
    /// Gap over the pair's mean radius `2 R*` (over the bead radius against a wall) beyond
    /// which the two have left the film (-).
    pub range_over_radius: f64,
    /// The pairs in the film: key (bead ids, the smaller first; a bead id and
    /// `u32::MAX - body` for a wall body of [`MeshWalls::bodies`]) and their event's index,
    /// in an order fixed by the run's history.
    in_film: Vec<((u32, u32), u32)>,
    /// Position of each key in `in_film` (rebuilt from it when read back).
    #[serde(skip)]
    position: FilmMap,
    /// The events counted so far.
    pub events: Vec<StressEvent>,
    /// Slot of each bead id (scratch of [`Self::release`]).
    #[serde(skip)]
    slot_of: Vec<u32>,
    /// Per pair in the film: still in it (scratch of [`Self::release`]).
    #[serde(skip)]
    keep: Vec<bool>,
}

/// Positions of the pairs in the film, by key (a fixed hasher: the same on every run).
type FilmMap = HashMap<(u32, u32), u32, BuildHasherDefault<DefaultHasher>>;

/// Pairs in the film from which [`StressEvents::release`] checks them on the rayon pool.
const PARALLEL_FROM: usize = 4096;

/// The key of a bead and wall body `body`.
fn wall_key(id: u32, body: usize) -> (u32, u32) {
    (id, u32::MAX - body as u32)
}

/// The wall body of a key's second entry, `None` for a bead (a mill holds at most two
/// bodies, and bead ids stay far below `u32::MAX - 1`).
fn wall_of(second: u32) -> Option<usize> {
    (second >= u32::MAX - 1).then_some((u32::MAX - second) as usize)
}

impl StressEvents {
    /// A count with the range `range_over_radius` (-).
    pub fn new(range_over_radius: f64) -> Self {
        Self {
            range_over_radius,
            ..Default::default()
        }
    }

    /// Events of kind `kind` counted so far.
    pub fn count(&self, kind: ContactKind) -> usize {
        self.events.iter().filter(|e| e.kind == kind as u8).count()
    }

    /// Pairs in the film now.
    pub fn pairs_in_film(&self) -> usize {
        self.in_film.len()
    }

    /// Forgets which pairs are in the film (their next contacts are new events).
    pub fn clear_film(&mut self) {
        self.in_film.clear();
        self.position.clear();
    }

    /// The positions of the pairs in the film, again after a read back from a checkpoint
    /// (which does not hold them).
    fn index_positions(&mut self) {
        if self.position.len() != self.in_film.len() {
            self.position = (self.in_film.iter().enumerate())
                .map(|(i, &(k, _))| (k, i as u32))
                .collect();
        }
    }

    fn onset_key(
        &mut self,
        key: (u32, u32),
        kind: ContactKind,
        energy_j: f64,
        sliding: f64,
    ) -> bool {
        self.index_positions();
        match self.position.get(&key) {
            Some(&i) => {
                let e = self.in_film[i as usize].1;
                let ev = &mut self.events[e as usize];
                ev.contacts += 1;
                if energy_j > ev.energy_j {
                    ev.energy_j = energy_j;
                    ev.sliding_ratio = sliding;
                }
                false
            }
            None => {
                self.position.insert(key, self.in_film.len() as u32);
                self.in_film.push((key, self.events.len() as u32));
                self.events.push(StressEvent {
                    kind: kind as u8,
                    first_energy_j: energy_j,
                    energy_j,
                    sliding_ratio: sliding,
                    contacts: 1,
                });
                true
            }
        }
    }

    /// A contact of the beads with ids `a` and `b` began with normal onset energy `energy_j`
    /// (J) and sliding ratio `sliding` (-); true when it is a new event (the pair was not in
    /// the film).
    pub fn onset(&mut self, a: u32, b: u32, energy_j: f64, sliding: f64) -> bool {
        self.onset_key((a.min(b), a.max(b)), ContactKind::Bead, energy_j, sliding)
    }

    /// A contact of the bead with id `id` and wall body `body` (index in
    /// [`MeshWalls::bodies`], of kind `kind`) began; as [`Self::onset`].
    pub fn onset_wall(
        &mut self,
        id: u32,
        body: usize,
        kind: ContactKind,
        energy_j: f64,
        sliding: f64,
    ) -> bool {
        self.onset_key(wall_key(id, body), kind, energy_j, sliding)
    }

    /// Takes out of the film every pair whose gap now exceeds the range, for beads at `pos` (m)
    /// with velocities `vel` (m/s) over the last step `dt` (s) and radii `radius` (m),
    /// `ids[slot]` the id of the bead in each slot; the wall bodies `walls` (needed when a bead
    /// is in the film of one).
    pub fn release(
        &mut self,
        ids: &[u32],
        pos: &[V3],
        vel: &[V3],
        radius: &[f64],
        walls: Option<&MeshWalls>,
        dt: f64,
    ) {
        if self.in_film.is_empty() {
            return;
        }
        self.index_positions();
        self.slot_of.resize(ids.len(), 0);
        for (slot, &id) in ids.iter().enumerate() {
            self.slot_of[id as usize] = slot as u32;
        }
        let (slot_of, range) = (&self.slot_of, self.range_over_radius);
        let n_bodies = walls.map_or(0, |w| w.bodies.len());
        let stays = |&((a, b), _): &((u32, u32), u32)| -> bool {
            let i = slot_of[a as usize] as usize;
            match wall_of(b) {
                Some(body) => walls.is_some_and(|w| {
                    body < n_bodies
                        && w.within(i, body, &pos[i], &vel[i], radius[i], range * radius[i], dt)
                }),
                None => {
                    let j = slot_of[b as usize] as usize;
                    let rs = radius[i] + radius[j];
                    let mean_radius = 2.0 * radius[i] * radius[j] / rs;
                    (pos[i] - pos[j]).norm() - rs <= range * mean_radius
                }
            }
        };
        if self.in_film.len() >= PARALLEL_FROM && rayon::current_num_threads() > 1 {
            self.in_film
                .par_iter()
                .map(stays)
                .collect_into_vec(&mut self.keep);
        } else {
            self.keep.clear();
            self.keep.extend(self.in_film.iter().map(stays));
        }
        // The pairs that left, from the last: each takes the last pair's place.
        for i in (0..self.in_film.len()).rev() {
            if self.keep[i] {
                continue;
            }
            let (key, _) = self.in_film.swap_remove(i);
            self.position.remove(&key);
            if let Some(&(moved, _)) = self.in_film.get(i) {
                self.position.insert(moved, i as u32);
            }
        }
    }
}
