//! The DEM time step: neighbours, forces (contacts, bonds, walls, external), integration
//! (velocity Verlet as LIGGGHTS `fix nve/sphere`), observers. One engine for every scene, the
//! fracture study's bonded aggregates and the mill's beads alike; what a scene does not have
//! (bonds, plane walls, mesh bodies, a medium, a lattice suspension, the contact log) costs it
//! nothing.

use super::bond::{
    BlockResponse, BlockTopology, BondLaw, BondResponse, BondedContact, Bonds, BreakCriterion,
    ConstantTable, HistoryBlock, SphereView, LANES,
};
use super::contact::touching::PairStep;
use super::contact::{ContactHistory, ContactState, HertzMindlin, PairGeometry};
use super::contact_log::ContactLog;
use super::integrate::Verlet;
use super::mesh_walls::MeshWalls;
use super::neighbor::NeighborList;
use super::pairs::PairContacts;
use super::particles::{Motion, Particles};
use super::simd::{self, Pack8};
use super::suspension::LatticeSuspension;
use super::wet::Medium;

mod bond_phase;
mod forces;
mod sort;
use super::wall::Wall;
use crate::error::{Error, Result};
use bond_phase::{BondForces, Incidence};
use nalgebra::Vector3;
use serde::Serialize;
use std::collections::{HashMap, HashSet};

/// One broken bond.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct BreakEvent {
    /// Step at which it broke (steps since the start, 1 = the first step).
    pub step: u64,
    /// Time (s).
    pub time_s: f64,
    /// Sphere indices (zero-based).
    pub i: u32,
    /// Second sphere.
    pub j: u32,
    /// Which criterion.
    pub criterion: BreakCriterion,
    /// Normal stress at the break (Pa).
    pub sigma_pa: f64,
    /// Shear stress at the break (Pa).
    pub tau_pa: f64,
}

/// Critical time step of a scene and what limits it.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct CriticalStep {
    /// The largest stable step (s).
    pub dt_s: f64,
    /// From the bonds: `2/omega_max (sqrt(1+beta^2) - beta)` with a Gershgorin bound on
    /// omega_max over every sphere's bonds (s); infinite without bonds.
    pub bonds_s: f64,
    /// Rayleigh time of the smallest sphere (s), the Hertz contact limit.
    pub rayleigh_s: f64,
    /// Explicit fluid drag: `2 m / (6 pi mu r)` of the fastest-relaxing sphere (s); infinite
    /// when dry.
    pub drag_s: f64,
}

/// The energy budget of a run, accumulated step by step (J). Closed when
/// `initial + wall_work = kinetic + elastic + dissipated + released` (see [`Simulation::energy_residual`]).
#[derive(Debug, Clone, Copy, Default, Serialize, serde::Deserialize)]
pub struct EnergyBudget {
    /// Mechanical energy at the start (kinetic of spheres and massive walls, elastic) (J).
    pub initial_j: f64,
    /// Work done on the spheres by walls that move with a prescribed velocity (J).
    pub wall_work_j: f64,
    /// Dissipated by contact damping and friction (J).
    pub contact_dissipated_j: f64,
    /// Dissipated by bond damping (J).
    pub bond_dissipated_j: f64,
    /// Elastic energy that vanished with bonds as they broke (J).
    pub released_by_breakage_j: f64,
    /// Taken from the spheres by the fluid's drag (J): dissipation at rest, negative where a
    /// flow drives the spheres.
    pub fluid_dissipated_j: f64,
    /// Lost (negative: gained) by the tangential contact springs without work by the spheres:
    /// rotation of the tangent plane, stiffness change with the overlap, history dropped when a
    /// contact ends (J). A feature of the history model, not of the integrator.
    pub history_artifact_j: f64,
}

/// Wall-clock seconds spent in each part of the step (LIGGGHTS-style breakdown).
#[derive(Debug, Clone, Copy, Default, Serialize, serde::Deserialize)]
pub struct Timing {
    /// Neighbour-list checks and rebuilds.
    pub neighbor_s: f64,
    /// Sphere-sphere contacts.
    pub pair_s: f64,
    /// Sphere-wall contacts.
    pub wall_s: f64,
    /// Bonds.
    pub bond_s: f64,
    /// Integration and prescribed motions.
    pub integrate_s: f64,
}

/// Default of [`Simulation::parallel_from_items`]: items (pairs or bonds) from which a force
/// phase runs on several threads, when rayon has more than one. Below, the serial loop (one
/// pass, forces added as they are computed) is faster than the two passes of the parallel one.
/// Two threads on the FCC blocks (2430 / 10 800 / 38 088 bonds, `comminute --threads 2 bench
/// dem-fcc --cells 5,8,12`, quiet machine), against one thread in the same session: from 1024
/// items 4.80e6 / 3.72e6 / 4.93e6 against 5.13e6 / 4.70e6 / 4.43e6 particle-steps/s; from
/// 30 000 items 5.29e6 / 4.16e6 / 5.05e6 against 5.36e6 / 4.75e6 / 4.41e6 (the 2048 block is
/// still slower on two threads through the other phases).
pub const PARALLEL_FROM: usize = 30_000;

/// Items per task of a parallel force phase.
const CHUNK: usize = 256;

/// True when a phase of `items` items runs on several threads (from `from` items on).
fn run_parallel(items: usize, from: usize) -> bool {
    items >= from && rayon::current_num_threads() > 1
}

/// One sphere-sphere contact as [`Simulation::contacts_now`] reports it: the spheres, the
/// normal and tangential force on `i` (N) and the overlap (m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ContactReport {
    /// First sphere (index).
    pub i: usize,
    /// Second sphere (index).
    pub j: usize,
    /// Normal force on `i` (N).
    pub force_normal_n: Vector3<f64>,
    /// Tangential force on `i` (N).
    pub force_tangential_n: Vector3<f64>,
    /// Overlap (m).
    pub delta_m: f64,
}

/// A DEM scene and its state. Serialized whole (scratch buffers and what is derived from the
/// scene skipped) by the checkpoints of [`super::checkpoint`].
#[derive(Debug, Serialize, serde::Deserialize)]
#[serde(bound(
    serialize = "B: Serialize",
    deserialize = "B: serde::de::DeserializeOwned"
))]
pub struct Simulation<B: BondLaw> {
    /// The spheres.
    pub particles: Particles,
    /// The bonds.
    pub bonds: Bonds,
    /// Law of every bond.
    pub bond_law: B,
    /// Constants of each bond (parallel to `bonds`), made with the bond, in the law's layout
    /// (remade from the bonds after a checkpoint is read).
    #[serde(skip)]
    bond_constants: B::Table,
    /// Contact law (sphere-sphere and sphere-wall).
    pub contact: HertzMindlin,
    /// Young's modulus (Pa) and Poisson ratio of the spheres, for the Rayleigh time.
    pub material: (f64, f64),
    /// Walls: planes, bead walls and meshes, each with a contact history per sphere.
    pub walls: Vec<Wall>,
    /// Mesh bodies with sparse per-sphere contact slots (a mill's static chamber and turning
    /// stirrer); `None` = none.
    pub mesh_walls: Option<MeshWalls>,
    /// Gravity and the suspension around the spheres (a mill's beads): body forces, the wet
    /// restitution at each contact's onset, lubrication; `None` = only the external forces.
    pub medium: Option<Medium>,
    /// The suspension's flow solved on a lattice and coupled with the spheres (taken with
    /// `medium`, whose gravity it uses): it replaces the drag toward the medium's modelled flow;
    /// the medium keeps the restitution and lubrication.
    pub suspension: Option<LatticeSuspension>,
    /// Record each contact's onset and end in `log` (an observer, off by default).
    pub log_contacts: bool,
    /// The onsets and ends of the last force evaluation (filled when `log_contacts` is on).
    #[serde(default)]
    pub log: ContactLog,
    /// Keep a mark per neighbour pair, carried over the rebuilds (an observer's: the mill's
    /// sampling emulation keeps the snapshot at which a pair was last sampled).
    pub mark_pairs: bool,
    /// The marks, parallel to `neighbors.pairs` when `mark_pairs` is on.
    pair_marks: Vec<u32>,
    /// Steps between spatial sorts of the spheres (0 = never), as LIGGGHTS `atom_modify sort`;
    /// a scene with bonds is not sorted.
    pub sort_every: u64,
    /// Step of the last spatial sort.
    last_sort: Option<u64>,
    /// Index in the input of the sphere now in each slot (the sort reorders the spheres).
    pub ids: Vec<u32>,
    /// Copy the forces into `recorded_force` at each evaluation (default on).
    pub record_forces: bool,
    /// Largest sphere radius at the last neighbour rebuild (m).
    r_max_m: f64,
    /// Lubrication force on the first sphere of each near pair (scratch).
    #[serde(skip)]
    lub_force: Vec<Option<[f64; 3]>>,
    /// Scratch of the neighbour rebuild (pairs, marks; empty between rebuilds).
    #[serde(skip)]
    spare_pair_lists: (Vec<(u32, u32)>, Vec<u32>),
    /// The neighbour build for which the walls' near-sphere lists were last checked: a build
    /// made outside the force computation ([`Simulation::refresh_neighbors`]) makes them again.
    #[serde(default)]
    walls_checked_at_build: u64,
    /// Neighbour list.
    pub neighbors: NeighborList,
    /// Contact state of each neighbour pair (parallel to `neighbors.pairs`) and the pair
    /// phase's scratch.
    pair_contacts: PairContacts,
    /// Per-bond forces of the parallel force phase, gathered afterwards per sphere.
    #[serde(skip)]
    bond_out: Vec<BondForces>,
    /// Per-bond responses of the parallel force phase for the energy budget (every bond, when
    /// it is kept) and the breaks (the bonds that broke), read afterwards in bond order.
    #[serde(skip)]
    bond_extra: Vec<Option<BondResponse>>,
    /// Bonds acting on each sphere, for the parallel bond phase.
    #[serde(skip)]
    bond_incidence: Incidence,
    /// Per task of the parallel bond phase: true if one of its bonds broke.
    #[serde(skip)]
    chunk_broke: Vec<bool>,
    /// Keep the energy budget ([`Simulation::energy`], `contact_energy`, `bond_energy`) step by
    /// step (default). Off, those stay zero and the force phases skip the energy terms: for
    /// scenes that do not ask for the budget (an observer that costs nothing when unused).
    pub track_energy: bool,
    /// Pairs or bonds from which a force phase runs on several threads ([`PARALLEL_FROM`] by
    /// default; the results are the same either way, only the speed differs).
    pub parallel_from_items: usize,
    /// Move broken bonds behind the intact ones from time to time ([`Bonds::pack`]; default
    /// on), so the bond phase spends no lanes on them. The results are the same numbers either
    /// way; only bond indices change.
    #[serde(default = "default_true")]
    pub pack_broken_bonds: bool,
    /// Bonds broken since the bond list was last packed.
    #[serde(default)]
    broken_since_pack: usize,
    /// Per bond: its pair's contact is evaluated with it, in the bond phase (set at neighbour
    /// rebuilds: the first bond of each intact bonded pair, unless `disable_bonded_contact`;
    /// a bond that breaks keeps its contact until the next rebuild hands it to the pair list).
    #[serde(default)]
    bond_contact_on: Vec<bool>,
    /// Bonds there were at the last neighbour rebuild (a change forces one).
    #[serde(default = "unknown_count")]
    bonds_at_rebuild: usize,
    /// Bonds from this index on are broken with their contact handed over (set at neighbour
    /// rebuilds; after a packing, the broken tail): the serial bond phase stops there.
    #[serde(default = "unknown_count")]
    live_bonds: usize,
    /// Bonded pairs skip the contact law (LIGGGHTS `disableNormalContact 1`); the exclusion is
    /// refreshed at neighbour rebuilds, as in LIGGGHTS.
    pub disable_bonded_contact: bool,
    /// Time step (s).
    pub dt: f64,
    /// Steps taken.
    pub step: u64,
    /// Simulated time (s).
    pub time: f64,
    /// Every bond break so far.
    pub breaks: Vec<BreakEvent>,
    /// Elastic energy in the contacts after the last force evaluation (J): the sphere-sphere
    /// contacts always, the walls' when the energy budget is kept.
    pub contact_energy: f64,
    /// Elastic energy in the bonds after the last force evaluation (J).
    pub bond_energy: f64,
    /// Fluid around the spheres (free-draining Stokes drag toward a prescribed flow); `None` = dry.
    pub fluid: Option<super::fluid::Fluid>,
    /// Force on each sphere before a prescribed motion zeroed it (N), last step.
    pub recorded_force: Vec<Vector3<f64>>,
    /// True once the setup forces (before the first step) have been computed.
    set_up: bool,
    /// The integrator (its per-sphere factors are remade at the first step after a read).
    #[serde(skip)]
    verlet: Verlet,
    /// Where the time went.
    pub timing: Timing,
    /// The energy budget since the start.
    pub energy: EnergyBudget,
}

impl<B: BondLaw> Simulation<B> {
    /// A scene of `particles` with a bond law, a contact law (material E in Pa and Poisson
    /// ratio for the Rayleigh time) and a time step (s).
    pub fn new(
        particles: Particles,
        bond_law: B,
        contact: HertzMindlin,
        material: (f64, f64),
        dt: f64,
    ) -> Self {
        let n = particles.len();
        let r_max_m = particles.radius.iter().copied().fold(0.0, f64::max);
        Self {
            particles,
            bonds: Bonds::default(),
            bond_law,
            bond_constants: B::Table::default(),
            contact,
            material,
            walls: Vec::new(),
            mesh_walls: None,
            medium: None,
            suspension: None,
            log_contacts: false,
            log: ContactLog::default(),
            mark_pairs: false,
            pair_marks: Vec::new(),
            sort_every: 0,
            last_sort: None,
            ids: (0..n as u32).collect(),
            record_forces: true,
            r_max_m,
            lub_force: Vec::new(),
            spare_pair_lists: Default::default(),
            walls_checked_at_build: 0,
            neighbors: NeighborList::new(0.0),
            pair_contacts: PairContacts::default(),
            bond_out: Vec::new(),
            bond_extra: Vec::new(),
            bond_incidence: Incidence::default(),
            chunk_broke: Vec::new(),
            track_energy: true,
            parallel_from_items: PARALLEL_FROM,
            pack_broken_bonds: true,
            broken_since_pack: 0,
            bond_contact_on: Vec::new(),
            bonds_at_rebuild: 0,
            live_bonds: 0,
            disable_bonded_contact: false,
            dt,
            step: 0,
            time: 0.0,
            breaks: Vec::new(),
            contact_energy: 0.0,
            bond_energy: 0.0,
            fluid: None,
            recorded_force: vec![Vector3::zeros(); n],
            set_up: false,
            verlet: Verlet::default(),
            timing: Timing::default(),
            energy: EnergyBudget::default(),
        }
    }

    /// Bonds every pair whose centre distance is below `factor (Ri + Rj)`, with L0 = the current
    /// distance (LIGGGHTS `fix bond/create/gran ... 1.001`). Returns the number made.
    pub fn bond_touching(&mut self, factor: f64) -> usize {
        let p = &self.particles;
        let mut nl = NeighborList::new(0.0);
        let reach_extra =
            p.radius.iter().copied().fold(0.0, f64::max) * 2.0 * (factor - 1.0).max(0.0);
        nl.skin = reach_extra;
        nl.rebuild(&p.pos, &p.radius, |_, _| false);
        let mut made = 0;
        for &(i, j) in &nl.pairs {
            let (i, j) = (i as usize, j as usize);
            let r = (p.pos[i] - p.pos[j]).norm();
            if r < factor * (p.radius[i] + p.radius[j]) {
                self.bonds.push(i, j, r);
                made += 1;
            }
        }
        self.refresh_bond_constants();
        made
    }

    /// Bonds `i` and `j` with equilibrium length `l0_m` (m).
    pub fn add_bond(&mut self, i: usize, j: usize, l0_m: f64) {
        self.add_bonds(&[(i, j, l0_m)]);
    }

    /// Bonds each pair `(i, j, l0_m)`: spheres i and j with equilibrium length l0_m (m).
    pub fn add_bonds(&mut self, bonds: &[(usize, usize, f64)]) {
        for &(i, j, l0) in bonds {
            self.bonds.push(i, j, l0);
        }
        self.refresh_bond_constants();
    }

    /// Every sphere-sphere contact now (pairs overlapping and not held by an intact bond), each
    /// with its force evaluated at the current state without advancing its history: what
    /// LIGGGHTS's `compute pair/gran/local` reports (it evaluates the pair style the same way
    /// when asked). In pair-list order, then the contacts of broken bonds not yet moved to it.
    pub fn contacts_now(&self) -> Vec<ContactReport> {
        let p = &self.particles;
        let mut law = self.contact;
        law.history_frozen = true;
        let t_over_n = law.damping_ratio_t_over_n();
        let report = |i: usize, j: usize, h: ContactHistory| -> Option<ContactReport> {
            let d = p.pos[i] - p.pos[j];
            let r = d.norm();
            let rs = p.radius[i] + p.radius[j];
            if r >= rs || r == 0.0 {
                return None;
            }
            let delta = rs - r;
            let half = 0.5 * delta;
            let g = PairGeometry {
                n: d * (1.0 / r),
                delta,
                r_eff: p.radius[i] * p.radius[j] / rs,
                m_eff: p.mass[i] * p.mass[j] / (p.mass[i] + p.mass[j]),
                v_rel: p.vel[i] - p.vel[j],
                w_lever: (p.radius[i] - half) * p.omega[i] + (p.radius[j] - half) * p.omega[j],
            };
            let mut h = h;
            let f = law.force_with_ratio(&g, &mut h, self.dt, t_over_n);
            Some(ContactReport {
                i,
                j,
                force_normal_n: f.normal * g.n,
                force_tangential_n: f.tangential,
                delta_m: delta,
            })
        };
        let mut out = Vec::new();
        for (k, &(i, j)) in self.neighbors.pairs.iter().enumerate() {
            let states = &self.pair_contacts.states;
            let h = if k < states.len() {
                states[k].hist
            } else {
                ContactHistory::default()
            };
            out.extend(report(i as usize, j as usize, h));
        }
        let b = &self.bonds;
        for k in 0..b.len().min(self.bond_contact_on.len()) {
            if self.bond_contact_on[k] && !b.intact[k] {
                let h = b.history[k / LANES].contact_history(k % LANES);
                out.extend(report(b.i[k] as usize, b.j[k] as usize, h));
            }
        }
        out
    }

    /// The contact history between spheres `i` and `j`, wherever the engine keeps it (with the
    /// pair's bond, or in the neighbour list); `None` when the pair has none.
    pub fn contact_history(&self, i: usize, j: usize) -> Option<ContactHistory> {
        let key = (i.min(j) as u32, i.max(j) as u32);
        let bonds = &self.bonds;
        let in_bond = (0..bonds.len().min(self.bond_contact_on.len())).find(|&b| {
            self.bond_contact_on[b]
                && (bonds.i[b].min(bonds.j[b]), bonds.i[b].max(bonds.j[b])) == key
        });
        if let Some(b) = in_bond {
            return Some(bonds.history[b / LANES].contact_history(b % LANES));
        }
        let p = self
            .neighbors
            .pairs
            .iter()
            .position(|&(a, b)| (a.min(b), a.max(b)) == key)?;
        Some(self.pair_contacts.states[p].hist)
    }

    /// Rebuilds the neighbour list now, as a step does once spheres moved past the skin or the
    /// bonds changed (the contacts of bonds broken since the last rebuild move to the list).
    pub fn refresh_neighbors(&mut self) {
        self.rebuild_neighbors();
    }

    /// The sphere-sphere pairs in contact at the last force evaluation (indices into
    /// `neighbors.pairs`, in order).
    pub fn touching_pairs(&self) -> &[u32] {
        self.pair_contacts.touching()
    }

    /// The mark of neighbour pair `k` (see `mark_pairs`; a pair new to the list has
    /// `u32::MAX - 1`), replaced by `mark`.
    pub fn swap_pair_mark(&mut self, k: usize, mark: u32) -> u32 {
        std::mem::replace(&mut self.pair_marks[k], mark)
    }

    /// Torque about z on the mesh bodies (N m): `[chamber, stirrer]`, from the spheres' contacts
    /// of the last force evaluation and the lattice suspension's last step.
    pub fn body_torque_z(&self) -> [f64; 2] {
        let mut t = self.mesh_walls.as_ref().map_or([0.0; 2], |m| m.torque_z);
        if let Some(s) = &self.suspension {
            t[0] += s.last.torque_z_nm[0];
            t[1] += s.last.torque_z_nm[1];
        }
        t
    }

    /// Drops every bond (the contacts of the pairs they joined start afresh in the pair list at
    /// the next step).
    pub fn clear_bonds(&mut self) {
        self.bonds = Bonds::default();
        self.bond_constants.clear_bonds();
    }

    fn refresh_bond_constants(&mut self) {
        if self.bond_constants.bonds() > self.bonds.len() {
            self.bond_constants.clear_bonds();
        }
        let p = &self.particles;
        for b in self.bond_constants.bonds()..self.bonds.len() {
            let (i, j) = (self.bonds.i[b] as usize, self.bonds.j[b] as usize);
            let c = self.bond_law.constants(
                p.radius[i],
                p.radius[j],
                p.mass[i],
                p.mass[j],
                self.bonds.l0[b],
            );
            self.bond_constants.push_bond(c);
        }
    }

    /// The critical time step of the scene as it is now.
    pub fn critical_time_step(&self) -> CriticalStep {
        let p = &self.particles;
        let n = p.len();
        let mut k_t = vec![0.0; n];
        let mut k_r = vec![0.0; n];
        for b in 0..self.bonds.len() {
            if !self.bonds.intact[b] {
                continue;
            }
            let (i, j) = (self.bonds.i[b] as usize, self.bonds.j[b] as usize);
            let (kt, kr) = self
                .bond_law
                .stiffness(p.radius[i], p.radius[j], self.bonds.l0[b]);
            k_t[i] += kt;
            k_t[j] += kt;
            k_r[i] += kr;
            k_r[j] += kr;
        }
        let mut omega2: f64 = 0.0;
        for i in 0..n {
            if p.motion[i] == Motion::Free {
                omega2 = omega2
                    .max(2.0 * k_t[i] / p.mass[i])
                    .max(2.0 * k_r[i] / p.inertia(i));
            }
        }
        let beta = self.bond_law.damping_ratio();
        let bonds_s = if omega2 > 0.0 {
            2.0 / omega2.sqrt() * ((1.0 + beta * beta).sqrt() - beta)
        } else {
            f64::INFINITY
        };
        let (e, nu) = self.material;
        let rayleigh_s = (0..n)
            .map(|i| {
                HertzMindlin::rayleigh_time(
                    e,
                    nu,
                    p.radius[i],
                    p.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * p.radius[i].powi(3)),
                )
            })
            .fold(f64::INFINITY, f64::min);
        // Rotation relaxes at I / (8 pi mu r^3) = 0.3 m / (6 pi mu r), translation at
        // m / (6 pi mu r c) with c the largest resistance eigenvalue (1 free-draining, at least
        // 1 for a medium's drag); explicit integration is stable below twice the faster.
        let wet = self.medium.and_then(|m| m.wet);
        let drag = match (&self.fluid, wet) {
            (Some(f), _) => Some((f.viscosity_pa_s, 0.3f64.min(1.0 / f.largest_resistance()))),
            (None, Some(w)) => Some((w.viscosity_pa_s, 0.3)),
            (None, None) => None,
        };
        let drag_s = match drag {
            Some((mu, fastest)) => (0..n)
                .map(|i| {
                    2.0 * fastest * p.mass[i] / (6.0 * std::f64::consts::PI * mu * p.radius[i])
                })
                .fold(f64::INFINITY, f64::min),
            None => f64::INFINITY,
        };
        CriticalStep {
            dt_s: bonds_s.min(rayleigh_s).min(drag_s),
            bonds_s,
            rayleigh_s,
            drag_s,
        }
    }

    /// Errors if the time step exceeds the critical one (never a silent blow-up).
    pub fn check_time_step(&self) -> Result<()> {
        let c = self.critical_time_step();
        if !(self.dt > 0.0 && self.dt.is_finite()) {
            return Err(Error::input(format!(
                "time step = {} s: must be positive",
                self.dt
            )));
        }
        if self.dt > c.dt_s {
            return Err(Error::input(format!(
                "time step = {:e} s exceeds the critical step {:e} s (bonds {:e} s, Rayleigh {:e} s, drag {:e} s)",
                self.dt, c.dt_s, c.bonds_s, c.rayleigh_s, c.drag_s
            )));
        }
        Ok(())
    }

    /// Total energy now: kinetic (spheres and massive walls) + contact elastic + bond elastic (J).
    pub fn mechanical_energy(&self) -> f64 {
        let walls: f64 = self
            .walls
            .iter()
            .filter_map(|w| Some(0.5 * w.mass_kg? * w.velocity.norm_squared()))
            .sum();
        self.particles.kinetic_energy() + walls + self.contact_energy + self.bond_energy
    }

    /// `(in - out) / in` of the energy budget: in = initial + wall work + the fluid's net work
    /// where a flow drives the spheres, out = mechanical now +
    /// dissipated + released by breakage. Zero for a closed budget.
    pub fn energy_residual(&self) -> f64 {
        let e = &self.energy;
        // The fluid's net work is an input where a flow drives the spheres, a loss where they
        // move through fluid at rest.
        let fluid_in = (-e.fluid_dissipated_j).max(0.0);
        let input = e.initial_j + e.wall_work_j + fluid_in;
        let out = self.mechanical_energy()
            + e.contact_dissipated_j
            + e.bond_dissipated_j
            + e.released_by_breakage_j
            + e.fluid_dissipated_j.max(0.0)
            + e.history_artifact_j;
        if input == 0.0 {
            return 0.0;
        }
        (input - out) / input
    }

    /// Advances one time step (velocity Verlet, the order of LIGGGHTS: initial integrate,
    /// neighbours, forces, post-force, final integrate).
    pub fn step(&mut self) {
        if !self.set_up {
            // Setup forces, as LIGGGHTS computes them before the first step (no contact is
            // logged there: the first step's log has them).
            let (before, log) = (self.energy, self.log_contacts);
            self.log_contacts = false;
            self.compute_forces();
            self.log_contacts = log;
            self.energy = before;
            self.energy.initial_j = self.mechanical_energy();
            self.set_up = true;
        }
        self.step += 1;
        self.time += self.dt;
        // Initial integrate: half kick, drift.
        let clock = std::time::Instant::now();
        let dt = self.dt;
        self.verlet.half_kick(&mut self.particles, dt, false, true);
        // Walls: a massive wall (a free grinding bead) gets a half kick from the force on it;
        // a kinematic one does work on the spheres (trapezoid rule over the step).
        for w in &mut self.walls {
            if let Some(m) = w.mass_kg {
                w.velocity += 0.5 * dt / m * w.force;
            } else {
                self.energy.wall_work_j -= 0.5 * dt * w.force.dot(&w.velocity);
            }
            w.advance(dt);
        }
        if let Some(m) = &mut self.mesh_walls {
            m.turn(dt);
        }
        self.timing.integrate_s += clock.elapsed().as_secs_f64();
        self.compute_forces();
        for w in &mut self.walls {
            if let Some(m) = w.mass_kg {
                w.velocity += 0.5 * dt / m * w.force;
            } else {
                self.energy.wall_work_j -= 0.5 * dt * w.force.dot(&w.velocity);
            }
        }
        // Final integrate: half kick.
        let clock = std::time::Instant::now();
        self.verlet.half_kick(&mut self.particles, dt, true, false);
        if let Some(s) = &mut self.suspension {
            let omega = self.mesh_walls.as_ref().map_or(0.0, |m| m.stirrer_omega());
            s.advance(&self.particles, omega);
        }
        self.timing.integrate_s += clock.elapsed().as_secs_f64();
    }

    /// Runs `n` steps.
    pub fn run(&mut self, n: u64) {
        for _ in 0..n {
            self.step();
        }
    }
}

/// `true`, the serde default of the options that are on unless a scene says otherwise.
fn default_true() -> bool {
    true
}

/// An unknown count: a checkpoint written before the field existed forces a neighbour rebuild.
fn unknown_count() -> usize {
    usize::MAX
}
