//! Bonds between spheres: the bond list (structure of arrays with the per-bond history), the
//! law trait, and one file per law.

pub mod gran_lanes;
pub mod gran_params;
pub mod liggghts_gran;
pub mod no_bonds;
pub mod parallel_bond;

pub use gran_params::LiggghtsGran;
pub use no_bonds::NoBonds;
pub use parallel_bond::ParallelBond;

use crate::dem::contact::bonded_lanes::ContactBlock;
use crate::dem::contact::{ContactHistory, HertzMindlin, PairGeometry};
use crate::dem::simd::{self, Pack8};
use nalgebra::Vector3;

/// Why a bond broke.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum BreakCriterion {
    /// Normal stress `|Fn|/A + |Mt| r/I` reached the tensile strength.
    Sigma,
    /// Shear stress `|Ft|/A + |Mn| r/J` reached the shear strength.
    Tau,
}

/// The incremental history one bond carries from step to step.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct BondState {
    /// Stored shear force (N).
    pub ft: Vector3<f64>,
    /// Stored twisting moment (N m).
    pub mn: Vector3<f64>,
    /// Stored bending moment (N m).
    pub mt: Vector3<f64>,
    /// Unit normal at the last evaluation (zero before the first).
    pub n_prev: Vector3<f64>,
}

/// Bonds per block of the history (and of a law's constant table): the lanes of the batched
/// bond kernels ([`crate::dem::simd::Pack8`]).
pub const LANES: usize = crate::dem::simd::WIDTH;

/// The history of [`LANES`] consecutive bonds, one array per component (`[component][lane]`):
/// structure of arrays at the width of the batched kernels, so that they load and store whole
/// vectors. Lanes past the last bond stay zero.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C, align(64))]
pub struct HistoryBlock {
    /// Stored shear force (N).
    pub ft: [[f64; LANES]; 3],
    /// Stored twisting moment (N m).
    pub mn: [[f64; LANES]; 3],
    /// Stored bending moment (N m).
    pub mt: [[f64; LANES]; 3],
    /// Unit normal at the last evaluation (zero before the first).
    pub n_prev: [[f64; LANES]; 3],
    /// History of the contact between the bonded spheres, when the engine evaluates it with
    /// the bond (see [`BondedContact`]).
    #[serde(default)]
    pub contact: ContactBlock,
}

impl HistoryBlock {
    /// The history of lane `k`.
    #[inline(always)]
    pub fn get(&self, k: usize) -> BondState {
        let v = |a: &[[f64; LANES]; 3]| Vector3::new(a[0][k], a[1][k], a[2][k]);
        BondState {
            ft: v(&self.ft),
            mn: v(&self.mn),
            mt: v(&self.mt),
            n_prev: v(&self.n_prev),
        }
    }

    /// The contact history of lane `k`.
    #[inline(always)]
    pub fn contact_history(&self, k: usize) -> ContactHistory {
        let c = &self.contact;
        ContactHistory {
            shear: Vector3::new(c.shear[0][k], c.shear[1][k], c.shear[2][k]),
            kt: c.kt[k],
        }
    }

    /// Sets the contact history of lane `k`.
    #[inline(always)]
    pub fn set_contact_history(&mut self, k: usize, h: &ContactHistory) {
        for c in 0..3 {
            self.contact.shear[c][k] = h.shear[c];
        }
        self.contact.kt[k] = h.kt;
    }

    /// Sets the history of lane `k`.
    #[inline(always)]
    pub fn set(&mut self, k: usize, s: &BondState) {
        for c in 0..3 {
            self.ft[c][k] = s.ft[c];
            self.mn[c][k] = s.mn[c];
            self.mt[c][k] = s.mt[c];
            self.n_prev[c][k] = s.n_prev[c];
        }
    }
}

/// Bond list: pairs (i < j as created), equilibrium length and the incremental history of each
/// bond (shear force, twisting and bending moments).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Bonds {
    /// First sphere of each bond.
    pub i: Vec<u32>,
    /// Second sphere of each bond.
    pub j: Vec<u32>,
    /// Equilibrium length L0 (m): the centre distance when the bond was made.
    pub l0: Vec<f64>,
    /// Incremental history, bond `b` in lane `b % LANES` of block `b / LANES`
    /// ([`Bonds::state`] reads one bond).
    pub history: Vec<HistoryBlock>,
    /// False once broken.
    pub intact: Vec<bool>,
}

impl Bonds {
    /// Number of bonds ever made (intact or broken).
    pub fn len(&self) -> usize {
        self.i.len()
    }

    /// True when there is no bond.
    pub fn is_empty(&self) -> bool {
        self.i.is_empty()
    }

    /// Adds a bond between `i` and `j` with equilibrium length `l0_m`.
    pub fn push(&mut self, i: usize, j: usize, l0_m: f64) {
        if self.i.len().is_multiple_of(LANES) {
            self.history.push(HistoryBlock::default());
        }
        self.i.push(i as u32);
        self.j.push(j as u32);
        self.l0.push(l0_m);
        self.intact.push(true);
    }

    /// The history of bond `b`.
    pub fn state(&self, b: usize) -> BondState {
        self.history[b / LANES].get(b % LANES)
    }

    /// Sets the history of bond `b`.
    pub fn set_state(&mut self, b: usize, s: &BondState) {
        self.history[b / LANES].set(b % LANES, s);
    }

    /// Number of intact bonds.
    pub fn intact_count(&self) -> usize {
        self.intact.iter().filter(|&&b| b).count()
    }

    /// Moves the broken bonds behind the intact ones, each group in its old order, so the
    /// batched kernels spend no lanes on broken bonds. Returns the old index of the bond now at
    /// each index. Histories (bond and contact) move with their bonds. The intact bonds keep their order, so forces summed in bond order are the
    /// same numbers; bond indices change.
    pub fn pack(&mut self) -> Vec<usize> {
        let order: Vec<usize> = (0..self.len())
            .filter(|&b| self.intact[b])
            .chain((0..self.len()).filter(|&b| !self.intact[b]))
            .collect();
        let old = std::mem::take(self);
        for &b in &order {
            let k = self.len();
            self.push(old.i[b] as usize, old.j[b] as usize, old.l0[b]);
            self.intact[k] = old.intact[b];
            self.set_state(k, &old.state(b));
            self.history[k / LANES].set_contact_history(
                k % LANES,
                &old.history[b / LANES].contact_history(b % LANES),
            );
        }
        order
    }
}

/// What one bond evaluation produced for the two spheres.
#[derive(Debug, Clone, Copy)]
pub struct BondResponse {
    /// Force on sphere i (N); sphere j gets the opposite.
    pub force_i: Vector3<f64>,
    /// Torque on sphere i (N m).
    pub torque_i: Vector3<f64>,
    /// Torque on sphere j (N m).
    pub torque_j: Vector3<f64>,
    /// Set when the bond broke in this evaluation (its forces are still applied).
    pub broke: Option<BreakCriterion>,
    /// Normal stress used by the criterion (Pa). Always given when `broke` is set; a batched
    /// kernel may give NaN for a bond it has proved far from breaking.
    pub sigma: f64,
    /// Shear stress used by the criterion (Pa); NaN as `sigma`.
    pub tau: f64,
    /// Elastic energy stored in the bond after the update (J).
    pub elastic_energy: f64,
    /// Energy the bond's damping took out of the spheres' motion in this step (J).
    pub dissipated: f64,
    /// Energies of the contact between the two spheres when it is evaluated with the bond
    /// ([`BondedContact`]); its force and torques are then in `force_i`, `torque_i`, `torque_j`.
    pub contact: ContactEnergies,
}

/// The responses of one block of [`LANES`] bonds, one array per field (`[component][lane]` for
/// vectors): what [`BondLaw::evaluate_block`] writes, lane `k` for bond `b0 + k`.
#[derive(Debug, Clone, Copy)]
pub struct BlockResponse {
    /// Bit k: lane k has an intact bond or an evaluated contact (the other lanes, and those
    /// past the block's bonds, hold stale values).
    pub present: u8,
    /// Bit k: lane k has an intact bond (its stresses and bond energies mean something).
    pub bonded: u8,
    /// Bit k: lane k's bond broke on its normal stress ([`BreakCriterion::Sigma`]).
    pub broke_sigma: u8,
    /// Bit k: lane k's bond broke on its shear stress only ([`BreakCriterion::Tau`]).
    pub broke_tau: u8,
    /// Force on i (N).
    pub force_i: [[f64; LANES]; 3],
    /// Torque on i (N m).
    pub torque_i: [[f64; LANES]; 3],
    /// Torque on j (N m).
    pub torque_j: [[f64; LANES]; 3],
    /// Normal stress (Pa; NaN where not needed, see [`BondResponse`]; stale without a bond).
    pub sigma: [f64; LANES],
    /// Shear stress (Pa).
    pub tau: [f64; LANES],
    /// Elastic energy of the bond (J; zero without a bond). This and the other energies are
    /// zero where the lane has no bond (contact), and left as they were by a block evaluated
    /// without `ENERGY` (see [`BondLaw::evaluate_block`]).
    pub elastic_energy: [f64; LANES],
    /// Energy dissipated by the bond's damping in the step (J).
    pub dissipated: [f64; LANES],
    /// Elastic energy of the contact (J).
    pub contact_elastic: [f64; LANES],
    /// Energy dissipated by the contact in the step (J).
    pub contact_dissipated: [f64; LANES],
    /// History artifact of the contact in the step (J).
    pub contact_artifact: [f64; LANES],
}

impl Default for BlockResponse {
    fn default() -> Self {
        Self {
            present: 0,
            bonded: 0,
            broke_sigma: 0,
            broke_tau: 0,
            force_i: [[0.0; LANES]; 3],
            torque_i: [[0.0; LANES]; 3],
            torque_j: [[0.0; LANES]; 3],
            sigma: [f64::NAN; LANES],
            tau: [f64::NAN; LANES],
            elastic_energy: [0.0; LANES],
            dissipated: [0.0; LANES],
            contact_elastic: [0.0; LANES],
            contact_dissipated: [0.0; LANES],
            contact_artifact: [0.0; LANES],
        }
    }
}

/// Component `k` of a `[component][lane]` array as a vector.
#[inline(always)]
fn lane_vector(a: &[[f64; LANES]; 3], k: usize) -> Vector3<f64> {
    Vector3::new(a[0][k], a[1][k], a[2][k])
}

impl BlockResponse {
    /// Force on i of lane `k` (N).
    #[inline(always)]
    pub fn force_i(&self, k: usize) -> Vector3<f64> {
        lane_vector(&self.force_i, k)
    }

    /// Torque on i of lane `k` (N m).
    #[inline(always)]
    pub fn torque_i(&self, k: usize) -> Vector3<f64> {
        lane_vector(&self.torque_i, k)
    }

    /// Torque on j of lane `k` (N m).
    #[inline(always)]
    pub fn torque_j(&self, k: usize) -> Vector3<f64> {
        lane_vector(&self.torque_j, k)
    }

    /// Whether lane `k` holds a response.
    #[inline(always)]
    pub fn is_present(&self, k: usize) -> bool {
        self.present >> k & 1 == 1
    }

    /// The break of lane `k` this step, by which criterion.
    #[inline(always)]
    pub fn broke(&self, k: usize) -> Option<BreakCriterion> {
        if self.broke_sigma >> k & 1 == 1 {
            Some(BreakCriterion::Sigma)
        } else if self.broke_tau >> k & 1 == 1 {
            Some(BreakCriterion::Tau)
        } else {
            None
        }
    }

    /// Lane `k` as one response, `None` when absent (stresses NaN and bond energies zero
    /// without a bond).
    pub fn get(&self, k: usize) -> Option<BondResponse> {
        let bonded = self.bonded >> k & 1 == 1;
        self.is_present(k).then(|| BondResponse {
            force_i: self.force_i(k),
            torque_i: self.torque_i(k),
            torque_j: self.torque_j(k),
            broke: self.broke(k),
            sigma: if bonded { self.sigma[k] } else { f64::NAN },
            tau: if bonded { self.tau[k] } else { f64::NAN },
            elastic_energy: if bonded { self.elastic_energy[k] } else { 0.0 },
            dissipated: if bonded { self.dissipated[k] } else { 0.0 },
            contact: ContactEnergies {
                elastic: self.contact_elastic[k],
                dissipated: self.contact_dissipated[k],
                artifact: self.contact_artifact[k],
            },
        })
    }

    /// Sets lane `k` to `r` (present; `bonded` when the lane has an intact bond).
    pub fn set(&mut self, k: usize, r: &BondResponse, bonded: bool) {
        let bit = 1u8 << k;
        self.present |= bit;
        self.bonded = (self.bonded & !bit) | if bonded { bit } else { 0 };
        let (s, t) = match r.broke {
            Some(BreakCriterion::Sigma) => (bit, 0),
            Some(BreakCriterion::Tau) => (0, bit),
            None => (0, 0),
        };
        self.broke_sigma = (self.broke_sigma & !bit) | s;
        self.broke_tau = (self.broke_tau & !bit) | t;
        for c in 0..3 {
            self.force_i[c][k] = r.force_i[c];
            self.torque_i[c][k] = r.torque_i[c];
            self.torque_j[c][k] = r.torque_j[c];
        }
        self.sigma[k] = r.sigma;
        self.tau[k] = r.tau;
        self.elastic_energy[k] = r.elastic_energy;
        self.dissipated[k] = r.dissipated;
        self.contact_elastic[k] = r.contact.elastic;
        self.contact_dissipated[k] = r.contact.dissipated;
        self.contact_artifact[k] = r.contact.artifact;
    }
}

/// Energies of one contact in a step (J).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct ContactEnergies {
    /// Elastic energy of the contact after the step (J).
    pub elastic: f64,
    /// Energy dissipated by damping and friction in the step (J).
    pub dissipated: f64,
    /// History artifact of the step (J), see [`crate::dem::contact::hertz_mindlin::ContactForce`].
    pub artifact: f64,
}

/// The contact law of bonded pairs that a block evaluates with its bonds: a bonded pair's
/// contact shares the bond's sphere state and normal, and its forces are added with the bond's.
#[derive(Debug, Clone, Copy)]
pub struct BondedContact<'a> {
    /// The contact law.
    pub law: &'a HertzMindlin,
    /// [`HertzMindlin::damping_ratio_t_over_n`] of the law.
    pub t_over_n: f64,
    /// Lanes whose contact is evaluated (intact or broken bonds alike).
    pub on: [bool; LANES],
}

/// State of the two spheres a bond joins, as the law needs it.
#[derive(Debug, Clone, Copy)]
pub struct BondEnds {
    /// Position of i minus position of j (m).
    pub d: Vector3<f64>,
    /// Velocity of i minus velocity of j (m/s).
    pub v_rel: Vector3<f64>,
    /// Angular velocities (rad/s).
    pub omega_i: Vector3<f64>,
    /// Angular velocity of j (rad/s).
    pub omega_j: Vector3<f64>,
    /// Radii (m).
    pub r_i: f64,
    /// Radius of j (m).
    pub r_j: f64,
}

impl BondEnds {
    /// The ends of a bond between spheres `i` and `j` of `s`.
    #[inline(always)]
    pub fn of(s: &SphereView<'_>, i: usize, j: usize) -> BondEnds {
        BondEnds {
            d: s.pos[i] - s.pos[j],
            v_rel: s.vel[i] - s.vel[j],
            omega_i: s.omega[i],
            omega_j: s.omega[j],
            r_i: s.radius[i],
            r_j: s.radius[j],
        }
    }
}

/// History of one bond, updated in place by the law.
#[derive(Debug)]
pub struct BondHistory<'a> {
    /// Equilibrium length (m).
    pub l0: f64,
    /// Stored shear force (N).
    pub ft: &'a mut Vector3<f64>,
    /// Stored twisting moment (N m).
    pub mn: &'a mut Vector3<f64>,
    /// Stored bending moment (N m).
    pub mt: &'a mut Vector3<f64>,
    /// Unit normal at the last evaluation (zero before the first), for laws that rotate their
    /// history objectively.
    pub n_prev: &'a mut Vector3<f64>,
}

/// A bond law: computes the forces of one bond from its ends and history.
pub trait BondLaw: Sync {
    /// What a bond needs that does not change while it lives (section, stiffnesses, damping
    /// coefficients), computed once when the bond is made.
    type Constants: Copy + std::fmt::Debug + Send + Sync;

    /// The constants of every bond of a scene, in the layout the law's
    /// [`BondLaw::evaluate_block`] reads (a `Vec` of them, or one array per field).
    type Table: ConstantTable<Self::Constants>;

    /// The constants of a bond between spheres of radii (m) and masses (kg) at length l0 (m).
    fn constants(&self, r_i: f64, r_j: f64, m_i: f64, m_j: f64, l0: f64) -> Self::Constants;

    /// Evaluates one bond for a step of `dt` seconds.
    fn evaluate(
        &self,
        c: &Self::Constants,
        ends: &BondEnds,
        history: BondHistory<'_>,
        dt: f64,
    ) -> BondResponse;

    /// Evaluates the intact bonds of one history block (bonds `b0..b0 + topo.i.len()`,
    /// `b0 = block * LANES`), and the contacts of its pairs in `topo.contact`, for a step of
    /// `dt` seconds; updates their histories and writes each lane's response (bond and contact
    /// together) into `out` for the lanes `0..topo.i.len()`: present for the lanes with an
    /// intact bond or an evaluated contact, absent for the others. The default evaluates them one by one
    /// ([`evaluate_one_by_one`]); a law may override it with a batched kernel that gives the same
    /// numbers and breaks (the stresses of a bond that does not break may be NaN), on the
    /// eight-lane pack `P` (see [`crate::dem::simd`]; [`evaluate_block`] picks it). Without
    /// `ENERGY` the energies of the response (bond and contact) may be left unset; forces,
    /// torques, histories and breaks are the same either way.
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn evaluate_block<P: Pack8, const ENERGY: bool>(
        &self,
        table: &Self::Table,
        b0: usize,
        topo: BlockTopology<'_>,
        spheres: &SphereView<'_>,
        hist: &mut HistoryBlock,
        dt: f64,
        out: &mut BlockResponse,
    ) where
        Self: Sized,
    {
        evaluate_one_by_one(self, table, b0, topo, spheres, hist, dt, out);
    }

    /// Largest stiffnesses of a bond between spheres of radii r_i, r_j at length l0:
    /// (translational N/m, rotational N m/rad), for the critical time step.
    fn stiffness(&self, r_i: f64, r_j: f64, l0: f64) -> (f64, f64);

    /// Damping ratio of the law (0 for none), for the critical time step.
    fn damping_ratio(&self) -> f64;
}

/// The bonds of one history block as [`BondLaw::evaluate_block`] needs them: spheres, lengths,
/// and which lanes to evaluate (intact bonds).
#[derive(Debug, Clone, Copy)]
pub struct BlockTopology<'a> {
    /// First sphere of each bond of the block (1 to [`LANES`] bonds).
    pub i: &'a [u32],
    /// Second sphere of each bond.
    pub j: &'a [u32],
    /// Equilibrium lengths (m).
    pub l0: &'a [f64],
    /// True for the lanes to evaluate (intact bonds); false past the last bond.
    pub active: [bool; LANES],
    /// The contacts evaluated with the bonds, if any.
    pub contact: Option<BondedContact<'a>>,
}

/// The sphere state the bond laws read (positions m, velocities m/s, angular velocities rad/s,
/// radii m), borrowed from [`crate::dem::Particles`].
#[derive(Debug, Clone, Copy)]
pub struct SphereView<'a> {
    /// Centre positions (m).
    pub pos: &'a [Vector3<f64>],
    /// Velocities (m/s).
    pub vel: &'a [Vector3<f64>],
    /// Angular velocities (rad/s).
    pub omega: &'a [Vector3<f64>],
    /// Radii (m).
    pub radius: &'a [f64],
    /// Masses (kg), for the contacts of bonded pairs.
    pub mass: &'a [f64],
}

/// The constants of many bonds, in bond order, in a law's layout.
pub trait ConstantTable<C>: Default + Clone + std::fmt::Debug + Send + Sync {
    /// Appends the constants of the next bond.
    fn push_bond(&mut self, c: C);
    /// Bonds in the table.
    fn bonds(&self) -> usize;
    /// The constants of bond `b`.
    fn get(&self, b: usize) -> C;
    /// Empties the table.
    fn clear_bonds(&mut self);
}

impl<C: Copy + std::fmt::Debug + Send + Sync> ConstantTable<C> for Vec<C> {
    fn push_bond(&mut self, c: C) {
        self.push(c);
    }
    fn bonds(&self) -> usize {
        self.len()
    }
    #[inline(always)]
    fn get(&self, b: usize) -> C {
        self[b]
    }
    fn clear_bonds(&mut self) {
        self.clear();
    }
}

/// [`BondLaw::evaluate_block`] one lane at a time: [`BondLaw::evaluate`] for the intact bonds,
/// the engine's one-pair contact code ([`HertzMindlin::force_with_ratio`]) for the contacts,
/// their forces added (bond first). The reference of the batched kernels.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn evaluate_one_by_one<L: BondLaw>(
    law: &L,
    table: &L::Table,
    b0: usize,
    topo: BlockTopology<'_>,
    spheres: &SphereView<'_>,
    hist: &mut HistoryBlock,
    dt: f64,
    out: &mut BlockResponse,
) {
    out.present = 0;
    for k in 0..topo.i.len() {
        let contact = topo.contact.filter(|c| c.on[k]);
        if !topo.active[k] && contact.is_none() {
            continue;
        }
        let (i, j) = (topo.i[k] as usize, topo.j[k] as usize);
        let mut res = if topo.active[k] {
            let ends = BondEnds::of(spheres, i, j);
            let mut s = hist.get(k);
            let h = BondHistory {
                l0: topo.l0[k],
                ft: &mut s.ft,
                mn: &mut s.mn,
                mt: &mut s.mt,
                n_prev: &mut s.n_prev,
            };
            let res = law.evaluate(&table.get(b0 + k), &ends, h, dt);
            hist.set(k, &s);
            res
        } else {
            BondResponse {
                force_i: Vector3::zeros(),
                torque_i: Vector3::zeros(),
                torque_j: Vector3::zeros(),
                broke: None,
                sigma: f64::NAN,
                tau: f64::NAN,
                elastic_energy: 0.0,
                dissipated: 0.0,
                contact: ContactEnergies::default(),
            }
        };
        if let Some(c) = contact {
            let mut h = hist.contact_history(k);
            let (f, ti, tj, e) = one_pair_contact(&c, spheres, i, j, &mut h, dt);
            hist.set_contact_history(k, &h);
            res.force_i += f;
            res.torque_i += ti;
            res.torque_j += tj;
            res.contact = e;
        }
        out.set(k, &res, topo.active[k]);
    }
}

/// [`BondLaw::evaluate_block`] on the eight-lane pack of the SIMD level in use.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_block<L: BondLaw>(
    law: &L,
    table: &L::Table,
    b0: usize,
    topo: BlockTopology<'_>,
    spheres: &SphereView<'_>,
    hist: &mut HistoryBlock,
    dt: f64,
    out: &mut BlockResponse,
) {
    struct Block<'a, 's, L: BondLaw> {
        law: &'a L,
        table: &'a L::Table,
        b0: usize,
        topo: BlockTopology<'a>,
        spheres: &'a SphereView<'s>,
        hist: &'a mut HistoryBlock,
        dt: f64,
        out: &'a mut BlockResponse,
    }
    impl<L: BondLaw> simd::Kernel8 for Block<'_, '_, L> {
        #[inline(always)]
        fn run<P: Pack8>(self) {
            let k = self;
            k.law
                .evaluate_block::<P, true>(k.table, k.b0, k.topo, k.spheres, k.hist, k.dt, k.out)
        }
    }
    simd::run8(Block {
        law,
        table,
        b0,
        topo,
        spheres,
        hist,
        dt,
        out,
    })
}

/// The engine's one-pair contact code for spheres `i` and `j`: force on i, torques on i and j
/// (N, N m) and energies; the history is reset when they no longer touch.
#[inline(always)]
fn one_pair_contact(
    c: &BondedContact<'_>,
    s: &SphereView<'_>,
    i: usize,
    j: usize,
    h: &mut ContactHistory,
    dt: f64,
) -> (Vector3<f64>, Vector3<f64>, Vector3<f64>, ContactEnergies) {
    let d = s.pos[i] - s.pos[j];
    let rs = s.radius[i] + s.radius[j];
    if d.norm_squared() >= rs * rs {
        let lost = if h.is_active() { h.energy() } else { 0.0 };
        *h = ContactHistory::default();
        let e = ContactEnergies {
            artifact: lost,
            ..ContactEnergies::default()
        };
        return (Vector3::zeros(), Vector3::zeros(), Vector3::zeros(), e);
    }
    let r = d.norm();
    let half_delta = 0.5 * (rs - r);
    let g = PairGeometry {
        n: d * (1.0 / r),
        delta: rs - r,
        r_eff: s.radius[i] * s.radius[j] / rs,
        m_eff: s.mass[i] * s.mass[j] / (s.mass[i] + s.mass[j]),
        v_rel: s.vel[i] - s.vel[j],
        w_lever: (s.radius[i] - half_delta) * s.omega[i] + (s.radius[j] - half_delta) * s.omega[j],
    };
    let f = c.law.force_with_ratio(&g, h, dt, c.t_over_n);
    let n_cross_ft = g.n.cross(&f.tangential);
    let e = ContactEnergies {
        elastic: f.elastic_energy,
        dissipated: f.dissipated,
        artifact: f.history_artifact,
    };
    (
        f.force,
        -((s.radius[i] - half_delta) * n_cross_ft),
        -((s.radius[j] - half_delta) * n_cross_ft),
        e,
    )
}
