//! Bonds between spheres: the bond list (structure of arrays with the per-bond history), the
//! law trait, and one file per law.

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
    /// Incremental history of each bond.
    pub history: Vec<BondState>,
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
        self.i.push(i as u32);
        self.j.push(j as u32);
        self.l0.push(l0_m);
        self.history.push(BondState::default());
        self.intact.push(true);
    }

    /// Number of intact bonds.
    pub fn intact_count(&self) -> usize {
        self.intact.iter().filter(|&&b| b).count()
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
    /// Normal stress used by the criterion (Pa).
    pub sigma: f64,
    /// Shear stress used by the criterion (Pa).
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

    /// Largest stiffnesses of a bond between spheres of radii r_i, r_j at length l0:
    /// (translational N/m, rotational N m/rad), for the critical time step.
    fn stiffness(&self, r_i: f64, r_j: f64, l0: f64) -> (f64, f64);

    /// Damping ratio of the law (0 for none), for the critical time step.
    fn damping_ratio(&self) -> f64;
}
