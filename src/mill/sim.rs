//! The mill's beads on the engine ([`Simulation`]): beads without bonds under the engine's
//! Hertz-Mindlin pair phase (LIGGGHTS `hertz tangential history`), the mesh bodies of
//! [`MeshWalls`] (a static chamber, a stirrer turning about +z), gravity with the suspension's
//! buoyancy and drag ([`Medium`]), the wet restitution per contact and the lubrication of close
//! approaches, the contact log, the per-pair sampling mark of the 5-step emulation and the
//! spatial sort of the beads. Deterministic whatever the thread count: per-item work in
//! parallel, sums in a fixed order.

pub use crate::dem::contact_log::{ContactKind, ContactLog, Ended, Onset};
pub use crate::dem::mesh_walls::{Body, MAX_WALL_CONTACTS};

use crate::dem::bond::NoBonds;
use crate::dem::contact::HertzMindlin;
use crate::dem::engine::{Simulation, Timing};
use crate::dem::mesh_walls::MeshWalls;
use crate::dem::particles::Particles;
use crate::dem::wet::{Medium, WetModel};
use nalgebra::Vector3;

/// Items from which the per-item phases run on the rayon pool.
const PARALLEL_FROM: usize = 2048;

/// Steps between spatial sorts of the beads.
const SORT_EVERY: u64 = 1000;

/// The mill simulation: the engine with beads that carry no bonds. Serialized whole by the
/// checkpoints of [`super::checkpoint`].
pub type MillSim = Simulation<NoBonds>;

/// A mill of beads with a contact law (dry restitution `e`), material (E in Pa, nu), gravity
/// (m/s2), bodies (at most a chamber and a stirrer), time step (s) and neighbour skin (m); dry
/// until a suspension is given ([`set_wet`]).
#[allow(clippy::too_many_arguments)]
pub fn new_mill_sim(
    particles: Particles,
    contact: HertzMindlin,
    material: (f64, f64),
    restitution: f64,
    gravity: Vector3<f64>,
    bodies: Vec<Body>,
    dt: f64,
    skin_m: f64,
) -> MillSim {
    let n = particles.len();
    let r_max = particles.radius.iter().copied().fold(0.0, f64::max);
    let mut sim = Simulation::new(particles, NoBonds, contact, material, dt);
    sim.neighbors.skin = skin_m;
    sim.mesh_walls = Some(MeshWalls::new(bodies, n, r_max));
    sim.medium = Some(Medium {
        gravity_m_s2: gravity,
        wet: None,
        dry_restitution: restitution,
        external_force: false,
    });
    sim.track_energy = false;
    sim.record_forces = false;
    sim.parallel_from_items = PARALLEL_FROM;
    sim.mark_pairs = true;
    sim.sort_every = SORT_EVERY;
    sim.log = ContactLog {
        onsets: Vec::with_capacity(1 << 16),
        ended: Vec::with_capacity(1 << 16),
    };
    sim
}

/// The mill's mesh bodies (every mill has them).
pub fn bodies(sim: &MillSim) -> &MeshWalls {
    sim.mesh_walls
        .as_ref()
        .expect("a mill simulation has its mesh bodies")
}

/// The mill's suspension, when wet.
pub fn wet(sim: &MillSim) -> Option<WetModel> {
    sim.medium.and_then(|m| m.wet)
}

/// Sets the mill's suspension (`None`: dry).
pub fn set_wet(sim: &mut MillSim, wet: Option<WetModel>) {
    if let Some(m) = &mut sim.medium {
        m.wet = wet;
    }
}

/// Seconds spent in the mill's phases: neighbours, bead-bead contacts (with the body forces
/// and lubrication), walls, integration with the fluid.
pub fn phase_seconds(t: &Timing) -> [f64; 4] {
    [t.neighbor_s, t.pair_s, t.wall_s, t.bond_s + t.integrate_s]
}

#[cfg(test)]
mod tests {
    use crate::mill::{self, MillOptions};

    #[test]
    fn wall_candidate_lists_change_nothing() {
        // A small analytic mill (about 4000 beads, the stirrer turning at 4 m/s) with the wall
        // skin, against the same mill with no skin (every bead queries the meshes every step):
        // bead for bead, bit for bit, the same state after 300 steps.
        let scene = crate::bench::mill::scaled_scene(4000).unwrap();
        let mut a = mill::build(&scene, &MillOptions::default()).unwrap().sim;
        let mut b = mill::build(&scene, &MillOptions::default()).unwrap().sim;
        b.mesh_walls.as_mut().unwrap().skin_m = 0.0;
        a.run(300);
        b.run(300);
        assert!(super::bodies(&a).visits < super::bodies(&b).visits);
        assert_eq!(a.particles.pos, b.particles.pos);
        assert_eq!(a.particles.omega, b.particles.omega);
        assert_eq!(super::bodies(&a).torque_z, super::bodies(&b).torque_z);
    }
}
