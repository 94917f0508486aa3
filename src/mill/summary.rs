//! What a mill run measured ([`MillSummary`], written as `summary.json`) and its parts.

use super::stats;
use serde::Serialize;

/// Statistics of a set of stress energies (J).
#[derive(Debug, Clone, Copy, Default, Serialize)]
pub struct EnergyStats {
    /// Events.
    pub count: u64,
    /// Mean (J).
    pub mean_j: f64,
    /// Median (J).
    pub median_j: f64,
    /// 10th percentile (J).
    pub p10_j: f64,
    /// 90th percentile (J).
    pub p90_j: f64,
    /// 99th percentile (J).
    pub p99_j: f64,
    /// Largest (J).
    pub max_j: f64,
}

impl EnergyStats {
    pub(crate) fn of(v: &mut [f64]) -> Self {
        if v.is_empty() {
            return Self::default();
        }
        let mean = v.iter().sum::<f64>() / v.len() as f64;
        Self {
            count: v.len() as u64,
            mean_j: mean,
            median_j: stats::percentile(v, 50.0),
            p10_j: stats::percentile(v, 10.0),
            p90_j: stats::percentile(v, 90.0),
            p99_j: stats::percentile(v, 99.0),
            max_j: v.iter().copied().fold(0.0, f64::max),
        }
    }
}

/// The comparison with a LIGGGHTS reference case.
#[derive(Debug, Clone, Serialize)]
pub struct ReferenceComparison {
    /// Reference folder as given in the scene.
    pub folder: String,
    /// KS distance of the onset normal-energy distribution (every-step onsets) vs the reference
    /// (binned, 0.1 decade).
    pub ks_onset: f64,
    /// KS distance of the 5-step sampling emulation vs the reference.
    pub ks_sampled: f64,
    /// Reference collisions per second.
    pub ref_collisions_per_s: f64,
    /// Reference mean translational kinetic energy per bead (J).
    pub ref_mean_kinetic_energy_j: f64,
    /// Reference stirrer torque (N m).
    pub ref_stirrer_torque_nm: f64,
    /// Reference mean onset energy (J).
    pub ref_mean_stress_energy_j: f64,
    /// Reference 99th percentile (J).
    pub ref_p99_stress_energy_j: f64,
    /// Relative differences (ours/ref - 1): collision rate (every-step onsets), the same for the
    /// sampling emulation, kinetic energy, torque.
    pub rel_collisions: f64,
    /// See `rel_collisions`.
    pub rel_collisions_sampled: f64,
    /// See `rel_collisions`.
    pub rel_kinetic_energy: f64,
    /// See `rel_collisions`.
    pub rel_torque: f64,
    /// Reference speed (particle-steps/s, whole run incl. dumps).
    pub ref_particle_steps_per_second: f64,
}

/// What a mill run measured.
#[derive(Debug, Clone, Serialize)]
pub struct MillSummary {
    /// Bead-bead collisions (onsets in the counting windows, every step) per second.
    pub collisions_per_s: f64,
    /// The same from the 5-step sampling emulation (the reference's method).
    pub collisions_per_s_sampled: f64,
    /// Bead-bead stress events per second: a pair's contacts counted once until its gap opens
    /// beyond `stress_event_range_over_radius` of the pair's mean radius (the lubrication
    /// range). Unlike `collisions_per_s` it does not grow with the DEM modulus
    /// (docs/stressing_model.md, section 10).
    pub stress_events_per_s: f64,
    /// The range of the stress events (gap over the pair's mean radius, over the bead radius
    /// against a wall, -).
    pub stress_event_range_over_radius: f64,
    /// Bead-bead stress events: the largest normal onset energy of each event's contacts (J).
    pub stress_event_energy: EnergyStats,
    /// Bead-bead contacts per bead-bead stress event (-).
    pub contacts_per_stress_event: f64,
    /// Bead-stirrer and bead-chamber stress events per second (the order of
    /// `wall_collisions_per_s`).
    pub wall_stress_events_per_s: [f64; 2],
    /// Bead-bead collisions per bead and second (2 x collisions / beads; the LIGGGHTS
    /// reference's stress frequency).
    pub stress_frequency_per_bead_per_s: f64,
    /// Bead-bead collisions per second and m3 of free volume, twice counted as the reference
    /// does (2 x collisions / free volume).
    pub stress_frequency_per_m3_s: f64,
    /// Mean translational kinetic energy per bead over the measurement (J).
    pub mean_kinetic_energy_j: f64,
    /// Mean translational kinetic energy of all beads, first and second half (J).
    pub kinetic_energy_halves_j: [f64; 2],
    /// Mean rotational kinetic energy of all beads (J).
    pub rotational_kinetic_energy_j: f64,
    /// Mean torque z on the stirrer from the beads over the measurement (N m; negative =
    /// resisting a positive rotation).
    pub stirrer_torque_nm: f64,
    /// Stirrer torque, first and second half of the measurement (N m).
    pub stirrer_torque_halves_nm: [f64; 2],
    /// Mean torque z on the chamber (N m).
    pub chamber_torque_nm: f64,
    /// Power drawn: -torque x omega (W).
    pub power_w: f64,
    /// Bead-steps per wall-clock second of the time loop.
    pub particle_steps_per_second: f64,
    /// Wall-clock seconds of the time loop.
    pub wall_seconds: f64,
    /// Worker threads.
    pub threads: usize,
    /// Net free volume, fluid + beads (m3).
    pub chamber_volume_m3: f64,
    /// Bead diameter (m) (the first bead's).
    pub bead_diameter_m: f64,
    /// Bead density (kg/m3).
    pub bead_density_kg_m3: f64,
    /// Tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Spin-up (s).
    pub spinup_s: f64,
    /// Steps.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Critical steps: Rayleigh time and one tenth of the Hertz contact time at twice the tip
    /// speed (s).
    pub rayleigh_time_s: f64,
    /// See `rayleigh_time_s`.
    pub hertz_time_tenth_s: f64,
    /// Beads.
    pub n_beads: usize,
    /// Triangles of the chamber and stirrer meshes.
    pub n_triangles: [usize; 2],
    /// Degenerate triangles dropped from the meshes.
    pub degenerate_triangles_dropped: usize,
    /// Seconds over which onsets were counted.
    pub counting_time_s: f64,
    /// Bead-bead onset normal energy 1/2 m_eff v_n^2, every-step onsets.
    pub stress_energy: EnergyStats,
    /// The same from the 5-step sampling emulation with the backward reconstruction.
    pub stress_energy_sampled: EnergyStats,
    /// Fraction of sampled collisions whose reconstruction fell back to the elastic estimate.
    pub sampled_fallback_fraction: f64,
    /// Bead-bead onset tangential energy 1/2 m_eff v_t^2 (J).
    pub stress_energy_tangential: EnergyStats,
    /// Bead-stirrer onsets: normal energy 1/2 m v_n^2 (J).
    pub stirrer_stress_energy: EnergyStats,
    /// Bead-chamber onsets (J).
    pub chamber_stress_energy: EnergyStats,
    /// Bead-stirrer and bead-chamber collisions per second.
    pub wall_collisions_per_s: [f64; 2],
    /// Mean of the largest overlap of bead-bead contacts that ended in the windows (m).
    pub mean_max_overlap_m: f64,
    /// Mean duration of those contacts (s).
    pub mean_contact_duration_s: f64,
    /// Kwade's stress energy of the grinding media `SE_GM = d^3 rho v_t^2` (J).
    pub se_gm_j: f64,
    /// Largest bead speed seen (m/s).
    pub max_bead_speed_m_s: f64,
    /// Bead snapshots averaged in `radial_profile.csv` and `axial_profile.csv` (their
    /// `u_theta` is positive in the stirrer's direction).
    pub profile_snapshots: usize,
    /// Wall contacts ignored (more than the slots per bead; should be 0).
    pub dropped_wall_contacts: u64,
    /// Wet operation on.
    pub wet: bool,
    /// The suspension's flow: `none` (dry), the imposed swirl or the lattice flow.
    pub fluid_model: String,
    /// The suspension's viscosity: its low-shear value and its power law, if any (`None`: dry).
    pub fluid_viscosity: Option<crate::dem::rheology::Viscosity>,
    /// The lattice flow's figures over the measurement (lattice model only).
    pub fluid: Option<FluidSummary>,
    /// Seconds in neighbours, bead-bead, walls, integration + external forces.
    pub timing_s: [f64; 4],
    /// Comparison with the scene's reference case, if any.
    pub reference: Option<ReferenceComparison>,
}

/// The lattice flow of a wet run over its measurement.
#[derive(Debug, Clone, Serialize)]
pub struct FluidSummary {
    /// Cells along x, y, z.
    pub cells: [usize; 3],
    /// Fluid cells.
    pub fluid_cells: usize,
    /// Cell size (m).
    pub cell_size_m: f64,
    /// Lattice time step (s) and bead steps per lattice step.
    pub lattice_dt_s: f64,
    /// Bead steps per lattice step.
    pub substeps: u32,
    /// Molecular relaxation time (lattice units).
    pub tau: f64,
    /// Smagorinsky constant (-).
    pub smagorinsky: f64,
    /// How the walls act on the flow (`fluid.wall_model`).
    pub wall_model: crate::dem::suspension::WallModel,
    /// Mean torque about z of the fluid on the stirrer (N m), included in `stirrer_torque_nm`.
    pub stirrer_fluid_torque_nm: f64,
    /// Mean torque about z of the fluid on the chamber (N m), included in `chamber_torque_nm`.
    pub chamber_fluid_torque_nm: f64,
    /// Mean power the stirrer's walls give the fluid directly (W).
    pub stirrer_to_fluid_w: f64,
    /// Mean viscous dissipation in the flow, molecular and eddy (W).
    pub viscous_dissipation_w: f64,
    /// Mean dissipation of the bead-fluid exchange (drag and pressure-gradient force) (W).
    pub exchange_dissipation_w: f64,
    /// Mean power the beads give the fluid, at the beads (W).
    pub beads_to_fluid_w: f64,
    /// Mean power of the beads' reaction on the fluid, at the cells (W).
    pub body_force_power_w: f64,
    /// Mean rate of change of the fluid's kinetic energy over the measurement (W).
    pub fluid_kinetic_energy_change_w: f64,
    /// The fluid's energy balance: (stirrer to fluid + body force power - viscous dissipation -
    /// change of kinetic energy) / (stirrer to fluid + body force power) (-).
    pub fluid_energy_residual: f64,
    /// Of `stirrer_fluid_torque_nm`, the part the lattice's wall links carry (N m): all of it
    /// with no-slip walls; with the wall model the rest is the modelled wall stress, and the
    /// links reflect with the fluid's own tangential velocity, so their torque's power on the
    /// stirrer is not work done on the fluid.
    pub stirrer_link_torque_nm: f64,
    /// Mean power of the walls' forces on the fluid at the velocities they act with (W): the
    /// wall model's stress at the wall's velocity, each link at the velocity it reflects with.
    pub walls_work_w: f64,
    /// The fluid's energy balance against the walls' work: (walls' work + body force power -
    /// viscous dissipation - change of kinetic energy) / (walls' work + body force power) (-).
    pub fluid_energy_residual_walls_work: f64,
    /// Kinetic energy of the fluid at the end (J).
    pub kinetic_energy_j: f64,
    /// Largest fluid speed at the end (m/s).
    pub max_speed_m_s: f64,
    /// Seconds spent: bead forces, lattice steps, spreading the beads' reaction and volume on
    /// the cells and reading the flow.
    pub timing_s: [f64; 3],
}
