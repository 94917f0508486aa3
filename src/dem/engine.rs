//! The DEM time step: neighbours, forces (contacts, bonds, walls, external), integration
//! (velocity Verlet as LIGGGHTS `fix nve/sphere`), observers. One engine for every scene: a scene
//! without bonds or walls pays nothing for them.

use super::bond::{
    BlockResponse, BlockTopology, BondLaw, BondResponse, BondedContact, Bonds, BreakCriterion,
    ConstantTable, HistoryBlock, SphereView, LANES,
};
use super::contact::touching::PairStep;
use super::contact::{ContactHistory, ContactState, HertzMindlin, PairGeometry};
use super::integrate::Verlet;
use super::neighbor::NeighborList;
use super::pairs::PairContacts;
use super::particles::{Motion, Particles};
use super::simd::{self, Pack8};

mod bond_phase;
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
    /// Walls.
    pub walls: Vec<Wall>,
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
    /// Elastic energy in the contacts after the last force evaluation (J).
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
        Self {
            particles,
            bonds: Bonds::default(),
            bond_law,
            bond_constants: B::Table::default(),
            contact,
            material,
            walls: Vec::new(),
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
        let drag_s = match &self.fluid {
            Some(f) => {
                // Rotation relaxes at I / (8 pi mu r^3) = 0.3 m / (6 pi mu r), translation at
                // m / (6 pi mu r c) with c the largest resistance eigenvalue (1 free-draining);
                // explicit integration is stable below twice the faster.
                let fastest = 0.3f64.min(1.0 / f.largest_resistance());
                (0..n)
                    .map(|i| {
                        2.0 * fastest * p.mass[i]
                            / (6.0 * std::f64::consts::PI * f.viscosity_pa_s * p.radius[i])
                    })
                    .fold(f64::INFINITY, f64::min)
            }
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

    fn rebuild_neighbors(&mut self) {
        let old_pairs = std::mem::take(&mut self.neighbors.pairs);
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
        self.neighbors.rebuild(&p.pos, &p.radius, |i, j| {
            bonded.contains(&(i as u32, j as u32))
        });
        let fresh = |pair| ContactState {
            hist: handed.get(&pair).copied().unwrap_or_default(),
            ..ContactState::default()
        };
        let new = &self.neighbors.pairs;
        self.pair_contacts.carry_over(&old_pairs, new, fresh);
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
        let rebuilt = self.bonds_at_rebuild != self.bonds.len()
            || self.neighbors.needs_rebuild(&self.particles.pos);
        if rebuilt {
            self.rebuild_neighbors();
        }
        let lap = |slot: &mut f64, since: &mut std::time::Instant| {
            let now = std::time::Instant::now();
            *slot += (now - *since).as_secs_f64();
            *since = now;
        };
        let mut since = clock;
        lap(&mut self.timing.neighbor_s, &mut since);
        let dt = self.dt;
        let p = &mut self.particles;
        for k in 0..p.len() {
            p.force[k] = p.external_force[k];
            p.torque[k] = Vector3::zeros();
        }
        // Sphere-sphere contacts of the pairs without an intact bond (at the last neighbour
        // rebuild), their forces added in pair order (whatever the thread count).
        self.contact_energy = 0.0;
        if !self.neighbors.pairs.is_empty() {
            let p = &mut self.particles;
            let c = PairStep {
                contact: self.contact,
                t_over_n: self.contact.damping_ratio_t_over_n(),
                onset: None,
                step: self.step,
                dt,
                uniform: PairStep::uniform_of(&p.radius, &p.mass),
            };
            let (pairs, from) = (&self.neighbors.pairs, self.parallel_from_items);
            let pc = &mut self.pair_contacts;
            if self.track_energy {
                let sums = pc.evaluate::<true>(pairs, p, &c, None, None, from);
                self.contact_energy += sums.elastic_j;
                self.energy.contact_dissipated_j += sums.dissipated_j;
                self.energy.history_artifact_j += sums.artifact_j;
            } else {
                pc.evaluate::<false>(pairs, p, &c, None, None, from);
            }
        }
        lap(&mut self.timing.pair_s, &mut since);
        // Walls.
        let p = &mut self.particles;
        let t_over_n = self.contact.damping_ratio_t_over_n();
        let (built_at, skin) = (self.neighbors.built_at(), self.neighbors.skin);
        let walls_rebuilt = rebuilt || self.neighbors.builds != self.walls_checked_at_build;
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
        lap(&mut self.timing.wall_s, &mut since);
        // Bonds with the contacts of their pairs, their forces added in bond order (whatever
        // the thread count).
        self.bond_energy = 0.0;
        let breaks_before = self.breaks.len();
        match (
            self.track_energy,
            run_parallel(self.bonds.len(), self.parallel_from_items),
        ) {
            (true, false) => self.bonds_serial::<true>(),
            (false, false) => self.bonds_serial::<false>(),
            (e, true) => self.bonds_parallel(e),
        }
        self.broken_since_pack += self.breaks.len() - breaks_before;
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
        // Prescribed motions.
        for k in 0..p.len() {
            self.recorded_force[k] = p.force[k];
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
        lap(&mut self.timing.integrate_s, &mut since);
    }

    /// Advances one time step (velocity Verlet, the order of LIGGGHTS: initial integrate,
    /// neighbours, forces, post-force, final integrate).
    pub fn step(&mut self) {
        if !self.set_up {
            // Setup forces, as LIGGGHTS computes them before the first step.
            let before = self.energy;
            self.compute_forces();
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
