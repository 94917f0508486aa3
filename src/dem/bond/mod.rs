//! Bonds between spheres: the bond list (structure of arrays with the per-bond history), the
//! law trait, and one file per law.

pub mod gran_lanes;
pub mod liggghts_gran;
pub mod parallel_bond;

pub use liggghts_gran::LiggghtsGran;
pub use parallel_bond::ParallelBond;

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
/// bond kernels ([`crate::dem::lanes8::F`]).
pub const LANES: usize = crate::dem::lanes8::WIDTH;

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
    /// each index. The intact bonds keep their order, so forces summed in bond order are the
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
    /// `b0 = block * LANES`) for a step of `dt` seconds, updates their history and hands each
    /// response to `sink(lane, response)` in lane (bond) order. The default evaluates them one by
    /// one with [`BondLaw::evaluate`]; a law may override it with a batched kernel that gives the
    /// same numbers and breaks (the stresses of a bond that does not break may be NaN).
    #[inline(always)]
    #[allow(clippy::too_many_arguments)]
    fn evaluate_block(
        &self,
        table: &Self::Table,
        b0: usize,
        topo: BlockTopology<'_>,
        spheres: &SphereView<'_>,
        hist: &mut HistoryBlock,
        dt: f64,
        mut sink: impl FnMut(usize, &BondResponse),
    ) {
        for k in 0..topo.i.len() {
            if !topo.active[k] {
                continue;
            }
            let (i, j) = (topo.i[k] as usize, topo.j[k] as usize);
            let ends = BondEnds {
                d: spheres.pos[i] - spheres.pos[j],
                v_rel: spheres.vel[i] - spheres.vel[j],
                omega_i: spheres.omega[i],
                omega_j: spheres.omega[j],
                r_i: spheres.radius[i],
                r_j: spheres.radius[j],
            };
            let mut s = hist.get(k);
            let h = BondHistory {
                l0: topo.l0[k],
                ft: &mut s.ft,
                mn: &mut s.mn,
                mt: &mut s.mt,
                n_prev: &mut s.n_prev,
            };
            let res = self.evaluate(&table.get(b0 + k), &ends, h, dt);
            hist.set(k, &s);
            sink(k, &res);
        }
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
