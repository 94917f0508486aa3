//! Macro DEM of a disc-stirred media mill (DESIGN 3.5): beads in a chamber with a rotating
//! stirrer (STL meshes or an analytic mill), Hertz-Mindlin contacts as LIGGGHTS computes them,
//! gravity, optional wet operation (drag toward a modelled flow, buoyancy, Stokes-number
//! restitution), and a contact-onset logger giving the stress-energy distribution.
//!
//! [`run`] writes into an output folder (atomically): `stress_energy.csv` (bead-bead onsets,
//! `e_lo_j,e_hi_j,count,rate_per_s`), `stress_energy_detail.csv` (also the 5-step sampling
//! emulation and the tangential part), `wall_stress_energy.csv`, `summary.json`,
//! `timeseries.csv`, `radial_profile.csv`, `axial_profile.csv`, `stress_energy.svg`,
//! `velocity_profile.svg` and, on request, ParaView frames in `vtk/` ([`vtk_frames`]).

pub mod checkpoint;
pub mod geometry;
pub mod liggghts_deck;
pub mod liggghts_import;
pub use crate::dem::lubrication;
pub mod scene;
pub mod sim;
pub mod stats;
mod totals;
pub mod vtk_frames;
pub use crate::dem::wet;

pub use scene::MillScene;
pub use sim::{ContactKind, MillSim};
pub use wet::WetModel;

use crate::dem::contact::HertzMindlin;
use crate::dem::mesh::Triangle;
use crate::dem::mesh_grid::MeshGrid;
use crate::dem::particles::Particles;
use crate::error::{Error, Result};
use lubrication::Lubrication;
use nalgebra::Vector3;
use serde::Serialize;
use sim::Body;
use stats::{BinaryCollision, LogHist};
use std::fmt::Write as _;
use std::path::Path;
use totals::RunTotals;

type V3 = Vector3<f64>;

/// Run-time options that override or extend the scene.
#[derive(Debug, Clone, Default)]
pub struct MillOptions {
    /// Tip speed (m/s) instead of the scene's.
    pub tip_speed_m_s: Option<f64>,
    /// Total duration (s) instead of the scene's spin-up + measurement: the measurement keeps
    /// its share of the scene's total, the windows scale with it.
    pub duration_s: Option<f64>,
    /// Show a progress bar with ETA on stderr.
    pub progress: bool,
    /// Steps between VTK snapshots (overrides the scene; 0 = none).
    pub vtk_every_steps: Option<usize>,
    /// Go on when the cost estimate is long (`--yes`, see [`crate::cost`]).
    pub yes: bool,
    /// Reference folder to compare with instead of the scene's `reference` (a path from the
    /// working directory).
    pub reference: Option<std::path::PathBuf>,
}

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
    /// Stress events per bead and second (2 x collisions / beads).
    pub stress_frequency_per_bead_per_s: f64,
    /// Bead-bead stress events per second and m3 of free volume.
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
    /// The lattice flow's figures over the measurement (lattice model only).
    pub fluid: Option<FluidSummary>,
    /// Seconds in neighbours, bead-bead, walls, integration + external forces.
    pub timing_s: [f64; 4],
    /// Comparison with the scene's reference case, if any.
    pub reference: Option<ReferenceComparison>,
}

/// Lattice speed of the stirrer's tip (lattice units): low enough for a small Mach number.
const LATTICE_TIP_SPEED: f64 = 0.08;

/// The suspension's flow on a lattice over the analytic mill `a`: cells of `fluid.cell_size_m`
/// (default two thirds of the largest bead's diameter), one lattice step every `n` bead steps of
/// `dt` with `n` the most that keeps the tip speed `tip` (m/s) at [`LATTICE_TIP_SPEED`] lattice
/// units or below.
fn lattice_suspension(
    a: &geometry::AnalyticGeometry,
    f: &scene::FluidSpec,
    beads: &Particles,
    tip: f64,
    dt: f64,
) -> Result<crate::dem::suspension::LatticeSuspension> {
    use crate::dem::suspension::{DiscMill, LatticeSuspension};
    let r_max = beads.radius.iter().copied().fold(0.0, f64::max);
    let dx = f.cell_size_m.unwrap_or(4.0 / 3.0 * r_max);
    if dx.is_nan() || dx <= 0.0 {
        return Err(Error::input(
            "fluid.cell_size_m: give it when there are no beads",
        ));
    }
    let substeps = ((LATTICE_TIP_SPEED * dx / (tip.abs().max(1e-9) * dt)).floor() as u32).max(1);
    let rc = 0.5 * a.chamber_diameter_m;
    let shape = DiscMill {
        chamber_radius_m: rc,
        length_m: a.chamber_length_m,
        shaft_radius_m: 0.5 * a.shaft_diameter_m,
        disc_radius_m: 0.5 * a.disc_diameter_m,
        disc_half_thickness_m: 0.5 * a.disc_thickness_m,
        disc_z_m: a.disc_z_m.clone(),
    };
    // The box: whole cells around the chamber (the walls lie inside it, found by the links).
    let half = 0.5 * (2.0 * rc / dx).ceil() * dx;
    let top = (a.chamber_length_m / dx).ceil() * dx;
    let mut s = LatticeSuspension::new(
        &shape,
        Vector3::new(-half, -half, 0.0),
        Vector3::new(half, half, top),
        dx,
        dt,
        substeps,
        f.density_kg_m3,
        f.viscosity_pa_s,
        f.smagorinsky,
    )?;
    s.update_solid_fraction(beads);
    s.read_flow(beads);
    Ok(s)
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
    /// Kinetic energy of the fluid at the end (J).
    pub kinetic_energy_j: f64,
    /// Largest fluid speed at the end (m/s).
    pub max_speed_m_s: f64,
    /// Seconds spent: bead forces, lattice steps, solid fraction and reading the flow.
    pub timing_s: [f64; 3],
}

/// A built mill: the simulation and what the run needs to know about it.
#[derive(Debug)]
pub struct BuiltMill {
    /// The simulation at t = 0.
    pub sim: MillSim,
    /// Tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_s: f64,
    /// Chamber radius and length (m).
    pub chamber_radius_m: f64,
    /// Chamber length (m).
    pub chamber_length_m: f64,
    /// Free volume (m3).
    pub free_volume_m3: f64,
    /// Mesh sizes.
    pub n_triangles: [usize; 2],
    /// Degenerate triangles dropped.
    pub degenerate_dropped: usize,
    /// Rayleigh time (s).
    pub rayleigh_time_s: f64,
    /// Hertz contact time / 10 at twice the tip speed (s).
    pub hertz_time_tenth_s: f64,
}

fn read_beads(path: &Path) -> Result<Particles> {
    let mut rdr = csv::ReaderBuilder::new()
        .from_path(path)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    let headers = rdr
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?
        .clone();
    let need = [
        "x_m",
        "y_m",
        "z_m",
        "vx_m_s",
        "vy_m_s",
        "vz_m_s",
        "omegax_rad_s",
        "omegay_rad_s",
        "omegaz_rad_s",
        "radius_m",
        "density_kg_m3",
    ];
    let mut idx = [0usize; 11];
    for (k, name) in need.iter().enumerate() {
        idx[k] = headers
            .iter()
            .position(|h| h == *name)
            .ok_or_else(|| Error::input(format!("{}: no column {name}", path.display())))?;
    }
    let mut p = Particles::default();
    for (row, rec) in rdr.records().enumerate() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
        let mut v = [0.0; 11];
        for k in 0..11 {
            v[k] = rec
                .get(idx[k])
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|x| x.is_finite())
                .ok_or_else(|| {
                    Error::input(format!(
                        "{}: row {}: column {}: not a finite number",
                        path.display(),
                        row + 2,
                        need[k]
                    ))
                })?;
        }
        if v[9] <= 0.0 || v[10] <= 0.0 {
            return Err(Error::input(format!(
                "{}: row {}: radius {} m and density {} kg/m3 must be positive",
                path.display(),
                row + 2,
                v[9],
                v[10]
            )));
        }
        let k = p.push(V3::new(v[0], v[1], v[2]), v[9], v[10]);
        p.vel[k] = V3::new(v[3], v[4], v[5]);
        p.omega[k] = V3::new(v[6], v[7], v[8]);
    }
    if p.is_empty() {
        return Err(Error::input(format!("{}: no beads", path.display())));
    }
    Ok(p)
}

fn read_mesh(scene: &MillScene, field: &str, p: &str) -> Result<(Vec<Triangle>, usize)> {
    let path = scene.resolve(p);
    crate::dem::mesh::read_stl_dropping_degenerate(&path)
        .map_err(|e| Error::input(format!("geometry.{field}: {e}")))
}

/// Hertz contact time of two like beads (or a bead and a wall with `wall`) at impact speed `v`
/// (s): `2.87 (m*^2 / (R* Y*^2 v))^0.2`.
pub fn hertz_time(y_eff: f64, r: f64, m: f64, v: f64, wall: bool) -> f64 {
    let (r_eff, m_eff) = if wall { (r, m) } else { (0.5 * r, 0.5 * m) };
    // LIGGGHTS's wall formula uses 2 Y*; the bead-bead one is the smaller: take the min below.
    2.87 * (m_eff * m_eff / (r_eff * y_eff * y_eff * v)).powf(0.2)
}

/// Builds the scene's simulation (geometry, beads, contact law, time-step check).
pub fn build(scene: &MillScene, opts: &MillOptions) -> Result<BuiltMill> {
    let tip = opts.tip_speed_m_s.unwrap_or(scene.stirrer.tip_speed_m_s);
    if !tip.is_finite() {
        return Err(Error::input(format!("--tip-speed {tip}: must be finite")));
    }
    let g = &scene.geometry;
    let gravity = V3::from(scene.gravity_m_s2);
    let (chamber, stirrer, tip_r, rc, lc, vfree, dropped);
    if let Some(a) = &g.analytic {
        chamber = Some(a.chamber());
        stirrer = Some(a.stirrer());
        tip_r = scene
            .stirrer
            .tip_radius_m
            .unwrap_or(0.5 * a.disc_diameter_m);
        rc = 0.5 * a.chamber_diameter_m;
        lc = a.chamber_length_m;
        vfree = a.free_volume_m3();
        dropped = 0;
    } else {
        let mut d = 0;
        chamber = match &g.chamber_stl {
            Some(p) => {
                let (t, k) = read_mesh(scene, "chamber_stl", p)?;
                d += k;
                Some(t)
            }
            None => None,
        };
        stirrer = match &g.stirrer_stl {
            Some(p) => {
                let (t, k) = read_mesh(scene, "stirrer_stl", p)?;
                d += k;
                Some(t)
            }
            None => None,
        };
        dropped = d;
        tip_r = scene.stirrer.tip_radius_m.unwrap_or(1.0);
        let (mut rmax, mut zlo, mut zhi) = (0.0f64, f64::INFINITY, f64::NEG_INFINITY);
        for t in chamber.iter().flatten() {
            for v in t {
                rmax = rmax.max((v.x * v.x + v.y * v.y).sqrt());
                zlo = zlo.min(v.z);
                zhi = zhi.max(v.z);
            }
        }
        rc = g.chamber_radius_m.unwrap_or(rmax);
        lc = g
            .chamber_length_m
            .unwrap_or(if zhi > zlo { zhi - zlo } else { 0.0 });
        vfree = g
            .free_volume_m3
            .unwrap_or(std::f64::consts::PI * rc * rc * lc);
    }
    let particles = match (&scene.beads.file, scene.beads.filling_ratio) {
        (Some(f), _) => {
            read_beads(&scene.resolve(f)).map_err(|e| Error::input(format!("beads.file: {e}")))?
        }
        (None, Some(fill)) => {
            let a = g
                .analytic
                .as_ref()
                .ok_or_else(|| Error::input("beads.filling_ratio: needs geometry.analytic"))?;
            let d = scene.beads.diameter_m.unwrap_or(f64::NAN);
            let rho = scene.beads.density_kg_m3.unwrap_or(f64::NAN);
            let vb = std::f64::consts::PI / 6.0 * d * d * d;
            let count = (fill * (1.0 - scene.beads.porosity) * vfree / vb).round();
            bead_count_fits(count, d, vfree)?;
            let count = count as usize;
            let sites = a.bead_bed(count, 0.5 * d, &gravity, scene.beads.seed)?;
            let mut p = Particles::default();
            for s in sites {
                p.push(s, 0.5 * d, rho);
            }
            p
        }
        _ => {
            return Err(Error::input(
                "beads: give beads.file or beads.filling_ratio",
            ))
        }
    };
    let r_max = particles.radius.iter().copied().fold(0.0, f64::max);
    let omega = tip / tip_r;
    let mut bodies = Vec::new();
    let mut n_tri = [0usize; 2];
    if let Some(t) = &chamber {
        n_tri[0] = t.len();
        bodies.push(Body {
            grid: MeshGrid::new(t, r_max, r_max)?,
            omega_z: 0.0,
            angle: 0.0,
            kind: ContactKind::Chamber,
        });
    }
    if let Some(t) = &stirrer {
        n_tri[1] = t.len();
        bodies.push(Body {
            grid: MeshGrid::new(t, r_max, r_max)?,
            omega_z: omega,
            angle: 0.0,
            kind: ContactKind::Stirrer,
        });
    }
    let m = &scene.material;
    let mut contact = HertzMindlin::new(m.youngs_pa, m.poisson, m.restitution, m.friction);
    contact.keep_ended_history = m.keep_ended_history;
    let dt = scene.time.dt_s;
    let mut sim = sim::new_mill_sim(
        particles,
        contact,
        (m.youngs_pa, m.poisson),
        m.restitution,
        gravity,
        bodies,
        dt,
        scene.skin_m,
    );
    // Time-step check: the engine's critical step (the Rayleigh time of the smallest bead),
    // and ten steps per collision at twice the tip speed (the fastest bead-bead or
    // bead-stirrer impact the stirrer drives).
    let rayleigh = sim.critical_time_step().rayleigh_s;
    let particles = &sim.particles;
    let mut hertz_tenth = f64::INFINITY;
    let v_imp = (2.0 * tip.abs()).max(1.0);
    if let Some(k) =
        (0..particles.len()).min_by(|&a, &b| particles.radius[a].total_cmp(&particles.radius[b]))
    {
        let (r, ms) = (particles.radius[k], particles.mass[k]);
        let th = hertz_time(contact.y_eff, r, ms, v_imp, false).min(hertz_time(
            contact.y_eff,
            r,
            ms,
            v_imp,
            true,
        ));
        hertz_tenth = 0.1 * th;
    }
    if dt > rayleigh || dt > hertz_tenth {
        return Err(Error::input(format!(
            "time.dt_s = {dt:e} s exceeds the critical step: Rayleigh time {rayleigh:e} s, \
             Hertz contact time / 10 at {v_imp} m/s = {hertz_tenth:e} s"
        )));
    }
    if let Some(f) = &scene.fluid {
        sim::set_wet(
            &mut sim,
            Some(WetModel {
                viscosity_pa_s: f.viscosity_pa_s,
                density_kg_m3: f.density_kg_m3,
                swirl_fraction: f.swirl_fraction,
                disc_radius_m: tip_r,
                chamber_radius_m: rc,
                wet_restitution: f.wet_restitution_on(),
                lubrication: f.lubrication.then_some(Lubrication {
                    viscosity_pa_s: f.viscosity_pa_s,
                    range_over_radius: f.lubrication_range_over_radius,
                    cutoff_over_radius: f.lubrication_cutoff_over_radius,
                }),
            }),
        );
        if let Some(l) = sim::wet(&sim).and_then(|w| w.lubrication) {
            let p = &sim.particles;
            let r_max = p.radius.iter().copied().fold(0.0, f64::max);
            // Pairs within the lubrication range must stay in the pair list between rebuilds.
            if scene.skin_m < 2.0 * l.range_m(r_max) {
                return Err(Error::input(format!(
                    "skin_m = {:e} m: lubrication needs a skin of at least twice its range, \
                     {:e} m (fluid.lubrication_range_over_radius = {})",
                    scene.skin_m,
                    2.0 * l.range_m(r_max),
                    l.range_over_radius
                )));
            }
            // The stiffest pair (at the cut-off gap) must be damped stably by the explicit step.
            let worst = (0..p.len())
                .map(|k| l.stability_number(p.radius[k], p.mass[k], dt))
                .fold(0.0, f64::max);
            if worst > 0.5 {
                return Err(Error::input(format!(
                    "time.dt_s = {dt:e} s: the lubrication force at the cut-off gap \
                     (fluid.lubrication_cutoff_over_radius = {}) damps {:.2} of the approach \
                     speed per step (at most 0.5); lower dt_s or raise the cut-off",
                    l.cutoff_over_radius, worst
                )));
            }
        }
        if f.model == scene::FluidModel::Lattice {
            if let Some(a) = &scene.geometry.analytic {
                sim.suspension = Some(lattice_suspension(a, f, &sim.particles, tip, dt)?);
            }
        }
        // Explicit drag is stable below twice the relaxation time of the fastest-relaxing
        // bead (the engine's critical step).
        let drag_s = sim.critical_time_step().drag_s;
        if dt > drag_s {
            return Err(Error::input(format!(
                "time.dt_s = {dt:e} s exceeds the drag stability limit {drag_s:e} s"
            )));
        }
    }
    Ok(BuiltMill {
        sim,
        tip_speed_m_s: tip,
        omega_rad_s: omega,
        chamber_radius_m: rc,
        chamber_length_m: lc,
        free_volume_m3: vfree,
        n_triangles: n_tri,
        degenerate_dropped: dropped,
        rayleigh_time_s: rayleigh,
        hertz_time_tenth_s: hertz_tenth,
    })
}

/// One counting window: steps `(start, start + len]`, snapshots every `every` steps from
/// `start`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    /// Step at which the window opens (its first snapshot).
    pub start: u64,
    /// Steps in the window.
    pub len: u64,
}

/// The steps of a run: spin-up, measurement, and the counting windows in the measurement.
#[derive(Debug, Clone)]
pub(crate) struct Schedule {
    /// Spin-up steps (a multiple of the snapshot interval when the sampling emulation is on).
    pub n_spin: u64,
    /// Measurement steps.
    pub n_meas: u64,
    /// All steps.
    pub n_total: u64,
    /// Counting windows.
    pub windows: Vec<Window>,
}

/// The step schedule of `scene` at time step `dt` (s), with `--duration` applied.
pub(crate) fn schedule(scene: &MillScene, dt: f64, opts: &MillOptions) -> Result<Schedule> {
    let (mut t_spin, mut t_meas) = (scene.time.spinup_s, scene.time.measure_s);
    if let Some(d) = opts.duration_s {
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::input(format!("--duration {d}: must be positive")));
        }
        let f = d / (t_spin + t_meas);
        t_spin *= f;
        t_meas *= f;
    }
    let l = &scene.logging;
    let nc = l.sample_every.max(1) as u64;
    let (spin_label, meas_label) = if opts.duration_s.is_some() {
        ("--duration", "--duration")
    } else {
        ("time.spinup_s / time.dt_s", "time.measure_s / time.dt_s")
    };
    let mut n_spin = crate::cost::steps((t_spin / dt).round(), spin_label)?;
    if l.sample_every > 0 {
        n_spin -= n_spin % nc;
    }
    let n_meas = crate::cost::steps((t_meas / dt).round(), meas_label)?.max(1);
    Ok(Schedule {
        n_spin,
        n_meas,
        n_total: n_spin + n_meas,
        windows: windows(n_spin, n_meas, l),
    })
}

/// The counting windows: one centred in each of `l.windows` equal segments of the
/// measurement, starting on a snapshot step, or the whole measurement when `l.windows` is 0.
fn windows(n_spin: u64, n_meas: u64, l: &scene::LoggingSpec) -> Vec<Window> {
    if l.windows == 0 {
        return vec![Window {
            start: n_spin,
            len: n_meas,
        }];
    }
    let k = l.windows as u64;
    let nc = l.sample_every.max(1) as u64;
    let w = nc * (l.window_snapshots as u64 - 1);
    let seg = n_meas / k;
    let w = w.min(seg);
    (0..k)
        .map(|j| {
            let mut s = seg * j + (seg - w) / 2;
            s -= s % nc;
            Window {
                start: n_spin + s,
                len: w,
            }
        })
        .collect()
}

/// Velocity sums per bin of a radial or axial profile (counts, m/s, m^2/s^2).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Profile {
    n: Vec<f64>,
    ut: Vec<f64>,
    ut2: Vec<f64>,
    ur: Vec<f64>,
    uz: Vec<f64>,
    v2: Vec<f64>,
}

impl Profile {
    fn new(bins: usize) -> Self {
        Self {
            n: vec![0.0; bins],
            ut: vec![0.0; bins],
            ut2: vec![0.0; bins],
            ur: vec![0.0; bins],
            uz: vec![0.0; bins],
            v2: vec![0.0; bins],
        }
    }
    fn add(&mut self, b: usize, ut: f64, ur: f64, uz: f64, v2: f64) {
        self.n[b] += 1.0;
        self.ut[b] += ut;
        self.ut2[b] += ut * ut;
        self.ur[b] += ur;
        self.uz[b] += uz;
        self.v2[b] += v2;
    }
    fn csv(
        &self,
        name: &str,
        edges: &[f64],
        samples: usize,
        vol: impl Fn(usize) -> f64,
        vb: f64,
        tip: f64,
    ) -> String {
        let mut s = format!(
            "{name}_lo_m,{name}_hi_m,mean_beads_in_bin,solid_fraction,u_theta_mean_m_s,\
             u_theta_over_vtip,u_theta_rms_fluct_m_s,u_r_mean_m_s,u_z_mean_m_s,v2_mean_m2_s2\n"
        );
        for b in 0..self.n.len() {
            let n = self.n[b];
            let nb = n / samples.max(1) as f64;
            if n > 0.0 {
                let mu = self.ut[b] / n;
                let fl = (self.ut2[b] / n - mu * mu).max(0.0).sqrt();
                let _ = writeln!(
                    s,
                    "{:.4},{:.4},{:.2},{:.4},{:.5e},{:.5e},{:.5e},{:.5e},{:.5e},{:.5e}",
                    edges[b],
                    edges[b + 1],
                    nb,
                    nb * vb / vol(b),
                    mu,
                    if tip != 0.0 { mu / tip } else { 0.0 },
                    fl,
                    self.ur[b] / n,
                    self.uz[b] / n,
                    self.v2[b] / n
                );
            } else {
                let _ = writeln!(s, "{:.4},{:.4},0,0,0,0,0,0,0,0", edges[b], edges[b + 1]);
            }
        }
        s
    }
}

/// Largest bed a mill scene may have (beads).
pub const MAX_BEADS: f64 = 5e7;
/// Memory a bead takes in the engine, with its neighbour list and contact history (bytes).
const BYTES_PER_BEAD: f64 = 2e3;

/// Refuses a bed of `count` beads of diameter `d` (m) in the free volume `vfree` (m^3) that is
/// larger than [`MAX_BEADS`] or than this machine's memory holds.
fn bead_count_fits(count: f64, d: f64, vfree: f64) -> Result<()> {
    let mem = crate::cost::machine_memory_bytes().unwrap_or(f64::INFINITY);
    if count.is_nan() || count > MAX_BEADS || count * BYTES_PER_BEAD > mem {
        return Err(Error::input(format!(
            "beads.diameter_m = {d:e} in a free volume of {vfree:.3e} m^3 gives {count:.3e} beads \
             ({} of memory); at most {MAX_BEADS:e} beads and this machine's {} are possible: \
             use larger beads or a smaller chamber",
            crate::cost::human_bytes(count * BYTES_PER_BEAD),
            crate::cost::human_bytes(mem)
        )));
    }
    Ok(())
}

/// Runs a mill scene and writes its outputs into `out_dir` (replaced atomically).
pub fn run(scene: &MillScene, out_dir: &Path, opts: &MillOptions) -> Result<MillSummary> {
    let built = build(scene, opts)?;
    let dir = crate::io::AtomicDir::new(out_dir, &[])?;
    let summary = run_built(scene, built, &dir, opts, None)?
        .ok_or_else(|| Error::Internal("mill: stopped without a checkpoint".into()))?;
    dir.commit()?;
    Ok(summary)
}

/// The time loop and the outputs; `None` when `ck` stopped the run at a checkpoint.
fn run_built(
    scene: &MillScene,
    built: BuiltMill,
    dir: &crate::io::AtomicDir,
    opts: &MillOptions,
    mut ck: Option<&mut checkpoint::Ctl>,
) -> Result<Option<MillSummary>> {
    let BuiltMill {
        mut sim,
        tip_speed_m_s: tip,
        omega_rad_s: omega,
        chamber_radius_m: rc,
        chamber_length_m: lc,
        free_volume_m3: vfree,
        n_triangles,
        degenerate_dropped,
        rayleigh_time_s,
        hertz_time_tenth_s,
    } = built;
    let dt = sim.dt;
    let l = &scene.logging;
    let nc = l.sample_every.max(1) as u64;
    let Schedule {
        n_spin,
        n_meas,
        n_total,
        windows: wins,
    } = schedule(scene, dt, opts)?;
    crate::cost::check(
        &crate::cost::Estimate::dem(
            format!("{n_total} steps of {} beads", sim.particles.len()),
            n_total as f64 * sim.particles.len() as f64,
            sim.particles.len() as f64 * BYTES_PER_BEAD,
        ),
        "time.spinup_s, time.measure_s, time.dt_s (or --duration)",
        opts.yes,
        crate::output::Output {
            json: false,
            quiet: !opts.progress,
            yes: opts.yes,
        },
    )?;
    let counting_steps: u64 = wins.iter().map(|w| w.len).sum();
    let counting_time = counting_steps as f64 * dt;
    let vtk_every = opts.vtk_every_steps.unwrap_or(l.vtk_every_steps) as u64;
    let mut frames = vtk_frames::VtkFrames::new(vtk_every, sim.particles.len());
    // Reconstruction model of the sampling emulation (bead-bead, like beads: the first bead's).
    let (r0, m0) = (sim.particles.radius[0], sim.particles.mass[0]);
    let hz = BinaryCollision {
        y_eff: sim.contact.y_eff,
        r_eff: 0.5 * r0,
        m_eff: 0.5 * m0,
        beta: sim.contact.beta,
    };
    let n = sim.particles.len();
    let dr = 0.002;
    let nrb = ((rc / dr).ceil() as usize).max(1);
    let redges: Vec<f64> = (0..=nrb).map(|k| k as f64 * dr).collect();
    let nzb = ((lc / dr).ceil() as usize).max(1);
    let zedges: Vec<f64> = (0..=nzb).map(|k| k as f64 * dr).collect();
    let mut tot = RunTotals::new(nrb, nzb);
    let pb = if opts.progress {
        crate::output::Output {
            json: false,
            quiet: false,
            yes: false,
        }
        .progress(n_total, "mill")
    } else {
        indicatif::ProgressBar::hidden()
    };
    // Resuming: the state and accumulators of the checkpoint, and its step.
    let (mut first, mut wall_before) = (1, 0.0);
    if let Some(st) = ck.as_deref_mut().and_then(checkpoint::Ctl::take_resumed) {
        let checkpoint::State {
            step,
            wall_s,
            sim: resumed_sim,
            totals,
        } = *st;
        (sim, tot, wall_before) = (resumed_sim, totals, wall_s);
        first = step + 1;
        pb.set_position(step);
    }
    let clock = std::time::Instant::now();
    for s in first..=n_total {
        let win = wins.iter().find(|w| s > w.start && s <= w.start + w.len);
        sim.log_contacts = win.is_some() || frames.enabled();
        sim.step();
        frames.record_onsets(&sim);
        if let Some(_w) = win {
            for o in &sim.log.onsets {
                let en = 0.5 * o.m_eff * o.vn * o.vn;
                tot.h_slide[o.kind as usize].add(en, o.vs / o.vn);
                match o.kind {
                    ContactKind::Bead => {
                        let et = 0.5 * o.m_eff * o.vt * o.vt;
                        tot.e_on.push(en);
                        tot.e_tan.push(et);
                        tot.h_on.add(en);
                        tot.h_tan.add(et);
                    }
                    k => {
                        let b = if k == ContactKind::Stirrer { 0 } else { 1 };
                        tot.e_wall[b].push(en);
                        tot.h_wall[b].add(en);
                    }
                }
            }
            for e in &sim.log.ended {
                if e.kind == ContactKind::Bead {
                    tot.ended_n += 1;
                    tot.ended_delta += e.max_delta;
                    tot.ended_steps += e.steps;
                }
            }
        }
        // 5-step sampling emulation: snapshots at start + k nc, k = 0..
        if l.sample_every > 0 {
            if let Some(w) = wins.iter().find(|w| s >= w.start && s <= w.start + w.len) {
                if (s - w.start) % nc == 0 {
                    let first = s == w.start;
                    if first {
                        tot.snap_id += 2;
                    } else {
                        tot.snap_id += 1;
                    }
                    let nt = sim.touching_pairs().len();
                    for t in 0..nt {
                        let k = sim.touching_pairs()[t] as usize;
                        let prev = sim.swap_pair_mark(k, tot.snap_id);
                        if first || prev == tot.snap_id - 1 {
                            continue;
                        }
                        let (i, j) = sim.neighbors.pairs[k];
                        let p = &sim.particles;
                        let (i, j) = (i as usize, j as usize);
                        let d = p.pos[j] - p.pos[i];
                        let dist = d.norm();
                        let nv = d / dist;
                        let vn = (p.vel[i] - p.vel[j]).dot(&nv);
                        let dn = p.radius[i] + p.radius[j] - dist;
                        let v = match hz.onset_velocity(dn, vn, dt / 20.0, 1.2 * nc as f64 * dt) {
                            Some(v) => v,
                            None => {
                                tot.fallback += 1;
                                hz.elastic_estimate(dn, vn)
                            }
                        };
                        let e = 0.5 * hz.m_eff * v * v;
                        tot.e_samp.push(e);
                        tot.h_samp.add(e);
                    }
                }
            }
        }
        // Time series.
        let torque = sim.body_torque_z();
        tot.acc_tq += torque[1];
        tot.acc_tc += torque[0];
        tot.acc_n += 1;
        let in_meas = s > n_spin;
        let half = if s > n_spin + n_meas / 2 { 1 } else { 0 };
        if in_meas {
            tot.m_tq[half] += torque[1];
            tot.m_n[half] += 1;
            tot.m_tc += torque[0];
            if let Some(fl) = &sim.suspension {
                tot.m_fluid_tq[0] += fl.last.torque_z_nm[0];
                tot.m_fluid_tq[1] += fl.last.torque_z_nm[1];
                if tot.fluid_at_start.is_none() {
                    tot.fluid_at_start = Some(fl.tallies_j());
                }
            }
        }
        if s % 5 == 0 {
            let (kt, kr) = sim.particles.kinetic_energy_parts();
            tot.acc_ke += kt;
            tot.acc_kr += kr;
            tot.acc_kn += 1;
            if in_meas {
                tot.m_ke[half] += kt;
                tot.m_kr += kr;
                tot.m_kn[half] += 1;
            }
            tot.vmax_seen = tot.vmax_seen.max(sim.particles.max_speed());
            if !(kt.is_finite()) {
                return Err(Error::Internal(format!(
                    "mill: kinetic energy not finite at step {s}: unstable"
                )));
            }
        }
        if s % l.timeseries_every_steps as u64 == 0 || s == n_total {
            let tq = tot.acc_tq / tot.acc_n.max(1) as f64;
            let tc = tot.acc_tc / tot.acc_n.max(1) as f64;
            let (ke, kr) = if tot.acc_kn > 0 {
                (
                    tot.acc_ke / tot.acc_kn as f64,
                    tot.acc_kr / tot.acc_kn as f64,
                )
            } else {
                sim.particles.kinetic_energy_parts()
            };
            let _ = writeln!(
                tot.ts,
                "{s},{:.7e},{ke:.6e},{kr:.6e},{tq:.6e},{tc:.6e},{:.6e},{:.4e}",
                s as f64 * dt,
                -tq * omega,
                sim.particles.max_speed()
            );
            (
                tot.acc_tq, tot.acc_tc, tot.acc_n, tot.acc_ke, tot.acc_kr, tot.acc_kn,
            ) = (0.0, 0.0, 0, 0.0, 0.0, 0);
        }
        if in_meas && (s - n_spin).is_multiple_of(l.profile_every_steps as u64) {
            tot.prof_samples += 1;
            let p = &sim.particles;
            for k in 0..n {
                let x = p.pos[k];
                let v = p.vel[k];
                let r = (x.x * x.x + x.y * x.y).sqrt();
                if r == 0.0 {
                    continue;
                }
                let ut = (-x.y * v.x + x.x * v.y) / r;
                let ur = (x.x * v.x + x.y * v.y) / r;
                let (br, bz) = ((r / dr) as usize, (x.z / dr).floor());
                if br < nrb {
                    tot.prof_r.add(br, ut, ur, v.z, v.norm_squared());
                }
                if bz >= 0.0 && (bz as usize) < nzb {
                    tot.prof_z.add(bz as usize, ut, ur, v.z, v.norm_squared());
                }
            }
        }
        frames.write_if_due(&sim, s, dir)?;
        if s % 200 == 0 {
            pb.set_position(s);
        }
        if let Some(c) = ck.as_deref_mut().filter(|c| c.due(s)) {
            let st = checkpoint::StateRef {
                step: s,
                wall_s: wall_before + clock.elapsed().as_secs_f64(),
                sim: &sim,
                totals: &tot,
            };
            if c.write(&st, n_total, &pb)? {
                pb.finish_and_clear();
                return Ok(None);
            }
        }
    }
    pb.finish_and_clear();
    let wall = wall_before + clock.elapsed().as_secs_f64();
    let p = &sim.particles;
    let d0 = 2.0 * p.radius[0];
    let rho0 = p.mass[0] / (std::f64::consts::PI / 6.0 * d0 * d0 * d0);
    let vb = std::f64::consts::PI / 6.0 * d0 * d0 * d0;
    let mean2 = |a: [f64; 2], c: [u64; 2]| [a[0] / c[0].max(1) as f64, a[1] / c[1].max(1) as f64];
    let ke_h = mean2(tot.m_ke, tot.m_kn);
    let tq_h = mean2(tot.m_tq, tot.m_n);
    let ke_mean = (tot.m_ke[0] + tot.m_ke[1]) / (tot.m_kn[0] + tot.m_kn[1]).max(1) as f64;
    let tq_mean = (tot.m_tq[0] + tot.m_tq[1]) / (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
    let tc_mean = tot.m_tc / (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
    let cps = tot.e_on.len() as f64 / counting_time;
    let cps_s = tot.e_samp.len() as f64 / counting_time;
    let st_on = EnergyStats::of(&mut tot.e_on);
    let st_samp = EnergyStats::of(&mut tot.e_samp);
    let st_tan = EnergyStats::of(&mut tot.e_tan);
    let st_w = [
        EnergyStats::of(&mut tot.e_wall[0]),
        EnergyStats::of(&mut tot.e_wall[1]),
    ];
    // Outputs.
    let mut sed = String::from(
        "e_lo_j,e_hi_j,count_onset,rate_onset_per_s,cumfrac_onset,count_sampled,rate_sampled_per_s,cumfrac_sampled,count_tangential,rate_tangential_per_s\n",
    );
    let mut sw = String::from(
        "e_lo_j,e_hi_j,count_stirrer,rate_stirrer_per_s,count_chamber,rate_chamber_per_s\n",
    );
    let (cdf_on, cdf_s) = (tot.h_on.cdf(), tot.h_samp.cdf());
    for k in 0..stats::N_BINS {
        let (lo, hi) = (stats::edge(k), stats::edge(k + 1));
        let c = tot.h_on.counts[k];
        let _ = writeln!(
            sed,
            "{lo:.4e},{hi:.4e},{c},{:.6e},{:.6e},{},{:.6e},{:.6e},{},{:.6e}",
            c as f64 / counting_time,
            cdf_on[k],
            tot.h_samp.counts[k],
            tot.h_samp.counts[k] as f64 / counting_time,
            cdf_s[k],
            tot.h_tan.counts[k],
            tot.h_tan.counts[k] as f64 / counting_time
        );
        let _ = writeln!(
            sw,
            "{lo:.4e},{hi:.4e},{},{:.6e},{},{:.6e}",
            tot.h_wall[0].counts[k],
            tot.h_wall[0].counts[k] as f64 / counting_time,
            tot.h_wall[1].counts[k],
            tot.h_wall[1].counts[k] as f64 / counting_time
        );
    }
    dir.write(
        "stress_energy.csv",
        tot.h_on.rate_csv(counting_time).as_bytes(),
    )?;
    dir.write("stress_energy_detail.csv", sed.as_bytes())?;
    dir.write("wall_stress_energy.csv", sw.as_bytes())?;
    dir.write(
        "stress_energy_sliding.csv",
        sliding_csv(&tot.h_slide, counting_time).as_bytes(),
    )?;
    dir.write("timeseries.csv", tot.ts.as_bytes())?;
    frames.write_index(dir, dt)?;
    let pi = std::f64::consts::PI;
    dir.write(
        "radial_profile.csv",
        tot.prof_r
            .csv(
                "r",
                &redges,
                tot.prof_samples,
                |b| pi * (redges[b + 1].powi(2) - redges[b].powi(2)) * lc,
                vb,
                tip,
            )
            .as_bytes(),
    )?;
    dir.write(
        "axial_profile.csv",
        tot.prof_z
            .csv(
                "z",
                &zedges,
                tot.prof_samples,
                |_| pi * rc * rc * dr,
                vb,
                tip,
            )
            .as_bytes(),
    )?;
    // Reference comparison.
    let mut reference = None;
    let mut ref_curve = None;
    let mut ref_profile = None;
    let reference_folder = match (&opts.reference, &scene.reference) {
        (Some(p), _) => Some((p.display().to_string(), p.clone())),
        (None, Some(rf)) => Some((rf.clone(), scene.resolve(rf))),
        (None, None) => None,
    };
    if let Some((rf, folder)) = &reference_folder {
        let r = stats::read_reference(folder)?;
        let (rh, ref_cps, ref_ke, ref_tq) = (&r.hist, r.collisions_per_s, r.ke_j, r.torque_nm);
        let ks_on = stats::ks_binned(&cdf_on, &rh.cumfrac);
        let ks_s = stats::ks_binned(&cdf_s, &rh.cumfrac);
        let ntot: f64 = rh.count.iter().sum();
        ref_curve = Some(
            (0..stats::N_BINS)
                .map(|k| {
                    (
                        (stats::edge(k) * stats::edge(k + 1)).sqrt(),
                        rh.count[k] / ntot.max(1.0),
                    )
                })
                .collect::<Vec<_>>(),
        );
        if let Ok(t) = std::fs::read_to_string(folder.join("radial_profile.csv")) {
            ref_profile = Some(
                t.lines()
                    .filter(|l| !l.starts_with('#') && !l.starts_with('r'))
                    .filter_map(|l| {
                        let f: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
                        (f.len() >= 6).then(|| (0.5 * (f[0] + f[1]), f[5]))
                    })
                    .collect::<Vec<_>>(),
            );
        }
        reference = Some(ReferenceComparison {
            folder: rf.clone(),
            ks_onset: ks_on,
            ks_sampled: ks_s,
            ref_collisions_per_s: ref_cps,
            ref_mean_kinetic_energy_j: ref_ke,
            ref_stirrer_torque_nm: ref_tq,
            ref_mean_stress_energy_j: r.mean_j,
            ref_p99_stress_energy_j: r.p99_j,
            rel_collisions: cps / ref_cps - 1.0,
            rel_collisions_sampled: cps_s / ref_cps - 1.0,
            rel_kinetic_energy: (ke_mean / n as f64) / ref_ke - 1.0,
            rel_torque: tq_mean / ref_tq - 1.0,
            ref_particle_steps_per_second: r.particle_steps_per_s,
        });
    }
    // Plots.
    let frac = |h: &LogHist| {
        let t = h.total().max(1) as f64;
        (0..stats::N_BINS)
            .map(|k| {
                (
                    (stats::edge(k) * stats::edge(k + 1)).sqrt(),
                    h.counts[k] as f64 / t,
                )
            })
            .collect::<Vec<_>>()
    };
    let mut curves = vec![
        ("comminute, onset every step".to_string(), frac(&tot.h_on)),
        ("comminute, 5-step sampling".to_string(), frac(&tot.h_samp)),
    ];
    if let Some(c) = ref_curve {
        curves.push(("LIGGGHTS reference".to_string(), c));
    }
    let svg = crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title: &format!("Bead-bead stress energy, tip speed {tip} m/s"),
            x_label: "onset normal energy 1/2 m* v_n^2 (J)",
            y_label: "fraction of collisions per 0.1 decade",
            x_scale: crate::plot::Scale::Log,
            y_scale: crate::plot::Scale::Log,
        },
        &curves,
    )?;
    dir.write("stress_energy.svg", svg.as_bytes())?;
    let mut pc = vec![(
        "comminute".to_string(),
        (0..nrb)
            .filter(|&b| tot.prof_r.n[b] > 0.0)
            .map(|b| {
                (
                    0.5 * (redges[b] + redges[b + 1]),
                    tot.prof_r.ut[b] / tot.prof_r.n[b] / tip,
                )
            })
            .collect::<Vec<_>>(),
    )];
    if let Some(c) = ref_profile {
        pc.push(("LIGGGHTS reference".to_string(), c));
    }
    let svg = crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title: "Bead tangential velocity over the radius",
            x_label: "r (m)",
            y_label: "u_theta / v_tip",
            x_scale: crate::plot::Scale::Linear,
            y_scale: crate::plot::Scale::Linear,
        },
        &pc,
    )?;
    dir.write("velocity_profile.svg", svg.as_bytes())?;
    let fluid_model = match (&scene.fluid, &sim.suspension) {
        (None, _) => "none".to_string(),
        (Some(_), Some(_)) => scene::FluidModel::Lattice.name().to_string(),
        (Some(_), None) => scene::FluidModel::Swirl.name().to_string(),
    };
    let fluid = sim.suspension.as_ref().map(|fl| {
        let m = (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
        let now = fl.tallies_j();
        let start = tot.fluid_at_start.unwrap_or(now);
        let t = (n_meas as f64 * dt).max(f64::MIN_POSITIVE);
        let l = &fl.lattice;
        FluidSummary {
            cells: l.n,
            fluid_cells: l.fluid_cells(),
            cell_size_m: l.dx_m,
            lattice_dt_s: l.dt_s,
            substeps: fl.substeps,
            tau: l.tau(),
            smagorinsky: l.smagorinsky,
            stirrer_fluid_torque_nm: tot.m_fluid_tq[1] / m,
            chamber_fluid_torque_nm: tot.m_fluid_tq[0] / m,
            stirrer_to_fluid_w: -(now[2] - start[2]) / t,
            viscous_dissipation_w: (now[0] - start[0]) / t,
            exchange_dissipation_w: (now[1] - start[1]) / t,
            beads_to_fluid_w: (now[4] - start[4]) / t,
            body_force_power_w: (now[5] - start[5]) / t,
            fluid_kinetic_energy_change_w: (now[3] - start[3]) / t,
            fluid_energy_residual: {
                let input = -(now[2] - start[2]) + (now[5] - start[5]);
                (input - (now[0] - start[0]) - (now[3] - start[3])) / input
            },
            kinetic_energy_j: now[3],
            max_speed_m_s: fl.last.max_speed_m_s,
            timing_s: fl.timing_s,
        }
    });
    let summary = MillSummary {
        collisions_per_s: cps,
        collisions_per_s_sampled: cps_s,
        profile_snapshots: tot.prof_samples,
        stress_frequency_per_bead_per_s: 2.0 * cps / n as f64,
        stress_frequency_per_m3_s: 2.0 * cps / vfree,
        mean_kinetic_energy_j: ke_mean / n as f64,
        kinetic_energy_halves_j: ke_h,
        rotational_kinetic_energy_j: tot.m_kr / (tot.m_kn[0] + tot.m_kn[1]).max(1) as f64,
        stirrer_torque_nm: tq_mean,
        stirrer_torque_halves_nm: tq_h,
        chamber_torque_nm: tc_mean,
        power_w: -tq_mean * omega,
        particle_steps_per_second: n as f64 * n_total as f64 / wall,
        wall_seconds: wall,
        threads: rayon::current_num_threads(),
        chamber_volume_m3: vfree,
        bead_diameter_m: d0,
        bead_density_kg_m3: rho0,
        tip_speed_m_s: tip,
        omega_rad_s: omega,
        duration_s: n_total as f64 * dt,
        spinup_s: n_spin as f64 * dt,
        steps: n_total,
        dt_s: dt,
        rayleigh_time_s,
        hertz_time_tenth_s,
        n_beads: n,
        n_triangles,
        degenerate_triangles_dropped: degenerate_dropped,
        counting_time_s: counting_time,
        stress_energy: st_on,
        stress_energy_sampled: st_samp,
        sampled_fallback_fraction: tot.fallback as f64 / st_samp.count.max(1) as f64,
        stress_energy_tangential: st_tan,
        stirrer_stress_energy: st_w[0],
        chamber_stress_energy: st_w[1],
        wall_collisions_per_s: [
            st_w[0].count as f64 / counting_time,
            st_w[1].count as f64 / counting_time,
        ],
        mean_max_overlap_m: tot.ended_delta / tot.ended_n.max(1) as f64,
        mean_contact_duration_s: tot.ended_steps as f64 * dt / tot.ended_n.max(1) as f64,
        se_gm_j: d0.powi(3) * rho0 * tip * tip,
        max_bead_speed_m_s: tot.vmax_seen,
        dropped_wall_contacts: sim::bodies(&sim).dropped,
        wet: sim::wet(&sim).is_some(),
        fluid_model,
        fluid,
        timing_s: sim::phase_seconds(&sim.timing),
        reference,
    };
    for (what, v) in [
        ("mean kinetic energy", summary.mean_kinetic_energy_j),
        ("stirrer torque", summary.stirrer_torque_nm),
        ("chamber torque", summary.chamber_torque_nm),
        ("largest bead speed", summary.max_bead_speed_m_s),
    ] {
        if !v.is_finite() {
            return Err(Error::input(format!(
                "the {what} is not finite after {} steps: the run is unstable (lower time.dt_s)",
                summary.steps
            )));
        }
    }
    let js = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    dir.write("summary.json", js.as_bytes())?;
    Ok(Some(summary))
}

/// `stress_energy_sliding.csv`: onsets per second of each contact kind and normal-energy bin,
/// split by the sliding ratio `U/v_n` of the surfaces at the contact point (spins included):
/// columns `contact,e_lo_j,e_hi_j`, then `rate_sliding_LO_HI_per_s` per ratio bin. Rows with no
/// onset are left out.
fn sliding_csv(h: &[stats::SlidingHist; 3], counting_time_s: f64) -> String {
    let mut s = String::from("contact,e_lo_j,e_hi_j");
    let mut lo = 0.0;
    for hi in stats::SLIDING_EDGES {
        let _ = write!(s, ",rate_sliding_{lo}_{hi}_per_s");
        lo = hi;
    }
    s.push('\n');
    for (kind, hist) in ["bead-bead", "bead-stirrer", "bead-chamber"].iter().zip(h) {
        for k in 0..stats::N_BINS {
            let row = hist.row(k);
            if row.iter().all(|&c| c == 0) {
                continue;
            }
            let _ = write!(
                s,
                "{kind},{:.4e},{:.4e}",
                stats::edge(k),
                stats::edge(k + 1)
            );
            for &c in row {
                let _ = write!(s, ",{:.6e}", c as f64 / counting_time_s);
            }
            s.push('\n');
        }
    }
    s
}
