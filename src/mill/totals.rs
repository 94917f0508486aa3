//! What the time loop of a mill run accumulates: onset energies and their histograms, the
//! sampling emulation's bookkeeping, the time series and its running sums, the torque and
//! kinetic-energy means of the measurement and the velocity profiles. Serialisable whole, so a
//! checkpoint holds it as it is ([`super::checkpoint`]).

use super::stats::{LogHist, SlidingHist};
use super::Profile;
use serde::{Deserialize, Serialize};

/// Running totals of a mill run (energies in J, torques in N m, counts of steps or samples).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub(super) struct RunTotals {
    /// Bead-bead onset normal energies (J).
    pub e_on: Vec<f64>,
    /// Bead-bead onset tangential energies (J).
    pub e_tan: Vec<f64>,
    /// Onset energies reconstructed by the 5-step sampling emulation (J).
    pub e_samp: Vec<f64>,
    /// Onset normal energies against the stirrer (0) and the chamber (1) (J).
    pub e_wall: [Vec<f64>; 2],
    /// Histogram of `e_on`.
    pub h_on: LogHist,
    /// Histogram of `e_samp`.
    pub h_samp: LogHist,
    /// Histogram of `e_tan`.
    pub h_tan: LogHist,
    /// Histograms of `e_wall`.
    pub h_wall: [LogHist; 2],
    /// Onsets by normal energy and sliding ratio: bead-bead, bead-stirrer, bead-chamber.
    #[serde(default)]
    pub h_slide: [SlidingHist; 3],
    /// Sampled contacts whose onset the emulation could not reconstruct (elastic estimate used).
    pub fallback: u64,
    /// Bead-bead contacts that ended in the counting windows.
    pub ended_n: u64,
    /// Sum of their largest overlaps (m).
    pub ended_delta: f64,
    /// Sum of their durations (steps).
    pub ended_steps: u64,
    /// The time-series CSV so far.
    pub ts: String,
    /// Stirrer torque summed since the last time-series row (N m).
    pub acc_tq: f64,
    /// Chamber torque summed since the last row (N m).
    pub acc_tc: f64,
    /// Steps summed since the last row.
    pub acc_n: u64,
    /// Translational kinetic energy summed since the last row (J).
    pub acc_ke: f64,
    /// Rotational kinetic energy summed since the last row (J).
    pub acc_kr: f64,
    /// Kinetic-energy samples since the last row.
    pub acc_kn: u64,
    /// Stirrer torque summed over each half of the measurement (N m).
    pub m_tq: [f64; 2],
    /// Chamber torque summed over the measurement (N m).
    pub m_tc: f64,
    /// Steps in each half of the measurement.
    pub m_n: [u64; 2],
    /// Translational kinetic energy summed over each half (J).
    pub m_ke: [f64; 2],
    /// Rotational kinetic energy summed over the measurement (J).
    pub m_kr: f64,
    /// Kinetic-energy samples in each half.
    pub m_kn: [u64; 2],
    /// Largest bead speed seen (m/s).
    pub vmax_seen: f64,
    /// Radial velocity profile.
    pub prof_r: Profile,
    /// Axial velocity profile.
    pub prof_z: Profile,
    /// Profile samples taken.
    pub prof_samples: usize,
    /// Snapshot id of the sampling emulation.
    pub snap_id: u32,
    /// Sum over the measurement's steps of the fluid's torque about z on the chamber and on the
    /// stirrer (N m; zero without a lattice flow).
    #[serde(default)]
    pub m_fluid_tq: [f64; 2],
    /// Of `m_fluid_tq[1]`, the sum of the part the lattice's wall links carry (N m).
    #[serde(default)]
    pub m_fluid_link_tq: f64,
    /// The walls' work on the lattice flow at the start of the measurement (J;
    /// `LatticeSuspension::walls_work_j`).
    #[serde(default)]
    pub fluid_walls_work_at_start: Option<f64>,
    /// The lattice flow's energy tallies at the start of the measurement (J): viscous
    /// dissipation, bead-fluid exchange dissipation, work of the fluid on the stirrer, fluid
    /// kinetic energy, work of the beads on the fluid (at the beads, at the cells).
    #[serde(default)]
    pub fluid_at_start: Option<[f64; 6]>,
    /// The bead-bead stress events of the counting windows.
    #[serde(default)]
    pub events: super::stress_events::StressEvents,
}

impl RunTotals {
    /// Empty totals with profiles of `nrb` radial and `nzb` axial bins.
    pub fn new(nrb: usize, nzb: usize) -> Self {
        Self {
            e_on: Vec::new(),
            e_tan: Vec::new(),
            e_samp: Vec::new(),
            e_wall: [Vec::new(), Vec::new()],
            h_on: LogHist::default(),
            h_samp: LogHist::default(),
            h_tan: LogHist::default(),
            h_wall: [LogHist::default(), LogHist::default()],
            h_slide: Default::default(),
            fallback: 0,
            ended_n: 0,
            ended_delta: 0.0,
            ended_steps: 0,
            ts: String::from(
                "step,t_s,ke_trans_j,ke_rot_j,torque_stirrer_nm,torque_chamber_nm,power_w,max_speed_m_s\n",
            ),
            acc_tq: 0.0,
            acc_tc: 0.0,
            acc_n: 0,
            acc_ke: 0.0,
            acc_kr: 0.0,
            acc_kn: 0,
            m_tq: [0.0; 2],
            m_tc: 0.0,
            m_n: [0; 2],
            m_ke: [0.0; 2],
            m_kr: 0.0,
            m_kn: [0; 2],
            vmax_seen: 0.0,
            prof_r: Profile::new(nrb),
            prof_z: Profile::new(nzb),
            prof_samples: 0,
            snap_id: 10,
            m_fluid_tq: [0.0; 2],
            m_fluid_link_tq: 0.0,
            fluid_walls_work_at_start: None,
            fluid_at_start: None,
            events: Default::default(),
        }
    }
}
