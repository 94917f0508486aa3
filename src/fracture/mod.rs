//! The stressing study: a bonded aggregate between two grinding beads (dynamic, energy-driven,
//! or at a prescribed speed) or two plates, in an optional fluid at rest; one run per random
//! orientation, with its breaks, fragments and energy budget.

use crate::dem::bond::{BondLaw, BreakCriterion, LiggghtsGran, ParallelBond};
use crate::dem::contact::HertzMindlin;
use crate::dem::fragments::fragments;
use crate::dem::{EnergyBudget, Particles, Simulation, Wall, WallShape};
use crate::error::{Error, Result};
use nalgebra::{UnitQuaternion, Vector3};
use serde::Serialize;

/// Material of the primaries and their contacts (SI).
#[derive(Debug, Clone, Copy, Serialize)]
pub struct PrimaryMaterial {
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
    /// Young's modulus for the Hertz contacts (Pa).
    pub youngs_pa: f64,
    /// Poisson ratio.
    pub poisson: f64,
    /// Restitution coefficient of a contact.
    pub restitution: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
}

/// How the aggregate is stressed.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum Stressing {
    /// Two free beads of diameter d and density rho approach at the relative velocity and slow
    /// down as they do work on the aggregate; stress energy `1/2 (m/2) v^2`.
    Beads {
        /// Bead diameter (m).
        diameter_m: f64,
        /// Bead density (kg/m^3).
        density_kg_m3: f64,
        /// Relative normal velocity (m/s).
        velocity_m_s: f64,
    },
    /// The hydrodynamic route: the aggregate alone in a prescribed flow (simple shear or
    /// extension) of the fluid given by `viscosity_pa_s`, for `duration_s`; the hydrodynamic
    /// stress scale is `mu G`.
    Flow {
        /// The flow.
        flow: crate::dem::fluid::Flow,
        /// Simulated time (s).
        duration_s: f64,
    },
    /// Two beads (or, with `diameter_m` = infinity, two plates) close at a prescribed
    /// relative speed until the closure reaches `max_closure` of the aggregate's height.
    Prescribed {
        /// Bead diameter (m); infinite for plates.
        diameter_m: f64,
        /// Relative closing speed (m/s).
        speed_m_s: f64,
        /// Closure at which the run stops, as a fraction of the aggregate's height.
        max_closure: f64,
    },
}

/// Which bond law joins the primaries.
#[derive(Debug, Clone, Copy, Serialize)]
pub enum BondChoice {
    /// LIGGGHTS `bond_style gran`, quirks included (for one-to-one comparisons).
    Liggghts(LiggghtsGran),
    /// Potyondy & Cundall parallel bond with objective history (the physical default).
    Parallel(ParallelBond),
}

/// Drag of the fluid on the primaries.
#[derive(Debug, Clone, Copy, Default, PartialEq, Eq, Serialize)]
pub enum DragModel {
    /// Every primary as if alone: `6 pi mu a (u - v)` (over-predicts an aggregate's drag).
    #[default]
    FreeDraining,
    /// Primaries shielded within their fragment by the RPY rigid-body solve
    /// ([`crate::dem::shielding`]), recomputed whenever a bond breaks.
    RpyShielded,
}

/// Everything a fracture run needs besides the aggregate.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct FractureConfig {
    /// Primaries and contacts.
    pub material: PrimaryMaterial,
    /// The bond law.
    pub bond: BondChoice,
    /// Bonds join primaries closer than this factor times the sum of their radii.
    pub bond_factor: f64,
    /// How the aggregate is stressed.
    pub stressing: Stressing,
    /// Fluid viscosity (Pa s) for Stokes drag on the primaries; `None` = dry.
    pub viscosity_pa_s: Option<f64>,
    /// Drag model of the primaries when there is a fluid.
    pub drag: DragModel,
    /// Time step as a fraction of the critical step (at most 1).
    pub dt_fraction: f64,
    /// Time-series samples per run (about).
    pub samples: usize,
}

/// One sample of a run's time series.
#[derive(Debug, Clone, Copy, Serialize)]
pub struct Sample {
    /// Time (s).
    pub t_s: f64,
    /// Closure of the two walls since the start of contact (m).
    pub closure_m: f64,
    /// Compressive force on the upper wall (N).
    pub force_n: f64,
    /// Bonds broken so far.
    pub broken: usize,
    /// Relative velocity of the walls (m/s), positive when closing.
    pub closing_velocity_m_s: f64,
}

/// Result of one run.
#[derive(Debug, Clone, Serialize)]
pub struct FractureRun {
    /// Stress energy given: the beads' relative kinetic energy (J); `None` at prescribed speed.
    pub stress_energy_j: Option<f64>,
    /// Energy taken from the beads or done by the walls (J).
    pub energy_absorbed_j: f64,
    /// Bonds at the start.
    pub bonds_initial: usize,
    /// Bonds broken by the normal-stress criterion.
    pub broken_sigma: usize,
    /// Bonds broken by the shear-stress criterion.
    pub broken_tau: usize,
    /// Fragment sizes, largest first (primaries).
    pub fragment_sizes: Vec<usize>,
    /// Fragment masses, largest first (kg).
    pub fragment_masses_kg: Vec<f64>,
    /// Largest fragment mass over the aggregate mass.
    pub largest_fragment_fraction: f64,
    /// The run's verdict with the default definition: largest fragment below 0.9 of the mass.
    pub broken: bool,
    /// Energy budget (J).
    pub energy: EnergyBudget,
    /// Relative residual of the energy budget.
    pub energy_residual: f64,
    /// Time step used (s) and the critical one (s).
    pub dt_s: f64,
    /// Critical step (s).
    pub dt_critical_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Particle-steps per second of the run.
    pub particle_steps_per_s: f64,
    /// Time series.
    #[serde(skip)]
    pub series: Vec<Sample>,
    /// The primaries at the end of the run.
    #[serde(skip)]
    pub end_state: EndState,
}

/// The primaries at the end of a run, in the aggregate's order, for the ParaView frame.
#[derive(Debug, Clone, Default)]
pub struct EndState {
    /// Centres (m), in the frame of the stressing (the run's orientation applied).
    pub pos_m: Vec<Vector3<f64>>,
    /// Velocities (m/s).
    pub vel_m_s: Vec<Vector3<f64>>,
    /// Radii (m).
    pub radius_m: Vec<f64>,
    /// The fragment of each primary, ranked by mass: 0 is the heaviest (the order of
    /// [`FractureRun::fragment_masses_kg`]).
    pub fragment: Vec<i64>,
}

/// A uniformly random rotation (Shoemake 1992): the orientation of a stressing run.
pub fn random_rotation<R: rand::Rng>(rng: &mut R) -> UnitQuaternion<f64> {
    let (u1, u2, u3): (f64, f64, f64) = (rng.gen(), rng.gen(), rng.gen());
    let tau = std::f64::consts::TAU;
    let (a, b) = ((1.0 - u1).sqrt(), u1.sqrt());
    UnitQuaternion::from_quaternion(nalgebra::Quaternion::new(
        b * (tau * u3).cos(),
        a * (tau * u2).sin(),
        a * (tau * u2).cos(),
        b * (tau * u3).sin(),
    ))
}

/// Largest fragment fraction below which a run counts as broken.
pub const BROKEN_BELOW: f64 = 0.9;

/// Runs one stressing of the aggregate (`pos` m, `r` m, centre anywhere) turned by `orientation`.
pub fn run(
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
) -> Result<FractureRun> {
    // The law is picked once per run; the time-step loop is monomorphised for it.
    match cfg.bond {
        BondChoice::Liggghts(law) => run_with(law, pos, r, orientation, cfg),
        BondChoice::Parallel(law) => run_with(law, pos, r, orientation, cfg),
    }
}

/// Sets the RPY resistances of the primaries from the fragments of the intact bonds (a no-op
/// without a fluid or with free-draining drag).
fn shield<B: BondLaw>(sim: &mut Simulation<B>, drag: DragModel) -> Result<()> {
    if drag != DragModel::RpyShielded || sim.fluid.is_none() {
        return Ok(());
    }
    let (_, label) = fragments(sim.particles.len(), &sim.bonds);
    let res =
        crate::dem::shielding::rpy_resistances(&sim.particles.pos, &sim.particles.radius, &label)?;
    if let Some(f) = sim.fluid.as_mut() {
        f.resistance = res;
    }
    Ok(())
}

/// After a step: if bonds broke since `seen`, the fragments changed, so the shielding is
/// recomputed on the current positions.
fn reshield_on_break<B: BondLaw>(
    sim: &mut Simulation<B>,
    drag: DragModel,
    seen: &mut usize,
) -> Result<()> {
    if sim.breaks.len() != *seen {
        *seen = sim.breaks.len();
        if drag == DragModel::RpyShielded && sim.fluid.is_some() {
            shield(sim, drag)?;
            // A split fragment's primaries are less shielded and relax faster.
            sim.check_time_step()?;
        }
    }
    Ok(())
}

fn bonded_aggregate<B: BondLaw>(
    law: B,
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
) -> Result<Bonded<B>> {
    if pos.is_empty() {
        return Err(Error::input("the aggregate has no primaries"));
    }
    if !(cfg.dt_fraction > 0.0 && cfg.dt_fraction <= 1.0) {
        return Err(Error::input(format!(
            "--dt-fraction {}: must lie in (0, 1]",
            cfg.dt_fraction
        )));
    }
    let m = &cfg.material;
    let mut p = Particles::default();
    let com: Vector3<f64> = pos
        .iter()
        .zip(r)
        .map(|(x, ri)| x * ri.powi(3))
        .sum::<Vector3<f64>>()
        / r.iter().map(|ri| ri.powi(3)).sum::<f64>();
    for (x, &ri) in pos.iter().zip(r) {
        p.push(orientation * (x - com), ri, m.density_kg_m3);
    }
    let z_top = p
        .pos
        .iter()
        .zip(&p.radius)
        .map(|(x, ri)| x.z + ri)
        .fold(f64::NEG_INFINITY, f64::max);
    let z_bot = p
        .pos
        .iter()
        .zip(&p.radius)
        .map(|(x, ri)| x.z - ri)
        .fold(f64::INFINITY, f64::min);
    let height = z_top - z_bot;
    let r_min = p.radius.iter().copied().fold(f64::INFINITY, f64::min);
    let gap = 0.05 * r_min;
    let n = p.len();
    let contact = HertzMindlin::new(m.youngs_pa, m.poisson, m.restitution, m.friction);
    let mut sim = Simulation::new(p, law, contact, (m.youngs_pa, m.poisson), 1.0);
    sim.fluid = cfg
        .viscosity_pa_s
        .map(|mu| crate::dem::fluid::Fluid::free_draining(mu, crate::dem::fluid::Flow::Rest));
    let bonds_initial = sim.bond_touching(cfg.bond_factor);
    shield(&mut sim, cfg.drag)?;
    Ok(Bonded {
        sim,
        bonds_initial,
        z_top,
        z_bot,
        height,
        r_min,
        gap,
        n,
    })
}

/// A bonded aggregate turned and centred, with its extent.
struct Bonded<B: BondLaw> {
    sim: Simulation<B>,
    bonds_initial: usize,
    z_top: f64,
    z_bot: f64,
    height: f64,
    r_min: f64,
    gap: f64,
    n: usize,
}

/// A stressing between two beads or plates, ready to run: the simulation with its bonds, walls
/// (bottom first) and time step, and the geometry the run's stopping rules use.
pub struct ContactScene<B: BondLaw> {
    /// The simulation (bonds made, walls placed and moving, `dt` set and checked).
    pub sim: Simulation<B>,
    /// Bonds at the start.
    pub bonds_initial: usize,
    /// Initial gap between each wall and the aggregate (m).
    pub gap_m: f64,
    /// Height of the turned aggregate along z (m).
    pub height_m: f64,
    /// Smallest primary radius (m).
    pub r_min_m: f64,
    /// Mass of each bead (kg) when the beads are free; `None` at prescribed speed.
    pub bead_mass_kg: Option<f64>,
    /// Initial relative closing speed of the walls (m/s).
    pub closing_speed_m_s: f64,
    /// Closure at which a prescribed run stops (m); infinite for free beads.
    pub max_closure_m: f64,
    /// The critical time step (s).
    pub dt_critical_s: f64,
}

/// Builds the bead or plate stressing of `cfg` for the aggregate (`pos` m, `r` m) turned by
/// `orientation` (what [`run`] runs; the LIGGGHTS export writes the same scene).
pub fn contact_scene<B: BondLaw>(
    law: B,
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
) -> Result<ContactScene<B>> {
    let Bonded {
        mut sim,
        bonds_initial,
        z_top,
        z_bot,
        height,
        r_min,
        gap,
        n,
    } = bonded_aggregate(law, pos, r, orientation, cfg)?;
    let (diameter, v_rel, bead_mass, max_closure) = match cfg.stressing {
        Stressing::Flow { .. } => {
            return Err(Error::input(
                "a flow stressing has no beads or plates (use fracture::run)",
            ))
        }
        Stressing::Beads {
            diameter_m,
            density_kg_m3,
            velocity_m_s,
        } => {
            let mass = density_kg_m3 * std::f64::consts::PI / 6.0 * diameter_m.powi(3);
            (diameter_m, velocity_m_s, Some(mass), f64::INFINITY)
        }
        Stressing::Prescribed {
            diameter_m,
            speed_m_s,
            max_closure,
        } => (diameter_m, speed_m_s, None, max_closure * height),
    };
    if !(v_rel > 0.0 && v_rel.is_finite()) {
        return Err(Error::input(format!(
            "--velocity {v_rel}: the beads must approach (> 0 m/s)"
        )));
    }
    if diameter.is_nan() || diameter <= 0.0 {
        return Err(Error::input(format!(
            "--bead-diameter {diameter}: must be positive"
        )));
    }
    let wall = |z: f64, up: bool| {
        if diameter.is_finite() {
            let rb = 0.5 * diameter;
            let c = if up { z + rb } else { z - rb };
            WallShape::Sphere {
                centre: Vector3::new(0.0, 0.0, c),
                radius: rb,
            }
        } else {
            WallShape::Plane {
                point: Vector3::new(0.0, 0.0, z),
                normal: if up { -Vector3::z() } else { Vector3::z() },
            }
        }
    };
    let mut top = Wall::new(
        wall(z_top + gap, true),
        Vector3::new(0.0, 0.0, -0.5 * v_rel),
        n,
    );
    let mut bot = Wall::new(
        wall(z_bot - gap, false),
        Vector3::new(0.0, 0.0, 0.5 * v_rel),
        n,
    );
    top.mass_kg = bead_mass;
    bot.mass_kg = bead_mass;
    sim.walls = vec![bot, top];
    let crit = sim.critical_time_step();
    sim.dt = cfg.dt_fraction * crit.dt_s;
    sim.check_time_step()?;
    Ok(ContactScene {
        sim,
        bonds_initial,
        gap_m: gap,
        height_m: height,
        r_min_m: r_min,
        bead_mass_kg: bead_mass,
        closing_speed_m_s: v_rel,
        max_closure_m: max_closure,
        dt_critical_s: crit.dt_s,
    })
}

fn run_with<B: BondLaw>(
    law: B,
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
) -> Result<FractureRun> {
    if let Stressing::Flow { .. } = cfg.stressing {
        let Bonded {
            mut sim,
            bonds_initial,
            ..
        } = bonded_aggregate(law, pos, r, orientation, cfg)?;
        let Stressing::Flow { flow, duration_s } = cfg.stressing else {
            unreachable!("matched above")
        };
        let mu = cfg.viscosity_pa_s.ok_or_else(|| {
            Error::input("--viscosity is needed to stress an aggregate in a flow")
        })?;
        if !(duration_s > 0.0 && duration_s.is_finite()) {
            return Err(Error::input(format!(
                "--duration {duration_s}: must be positive (s)"
            )));
        }
        sim.fluid = Some(crate::dem::fluid::Fluid::free_draining(mu, flow));
        shield(&mut sim, cfg.drag)?;
        let crit = sim.critical_time_step();
        sim.dt = cfg.dt_fraction * crit.dt_s;
        sim.check_time_step()?;
        let steps = (duration_s / sim.dt).ceil() as u64;
        let every = (steps / cfg.samples.max(1) as u64).max(1);
        let mut series = Vec::with_capacity(cfg.samples + 2);
        let t0 = std::time::Instant::now();
        let mut breaks_seen = sim.breaks.len();
        while sim.step < steps {
            sim.step();
            reshield_on_break(&mut sim, cfg.drag, &mut breaks_seen)?;
            if sim.step % every == 0 {
                series.push(Sample {
                    t_s: sim.time,
                    closure_m: 0.0,
                    force_n: 0.0,
                    broken: sim.breaks.len(),
                    closing_velocity_m_s: 0.0,
                });
            }
        }
        // The energy the flow put into the aggregate.
        let absorbed = -sim.energy.fluid_dissipated_j;
        return Ok(finish(
            &sim,
            bonds_initial,
            None,
            absorbed,
            series,
            crit.dt_s,
            t0.elapsed().as_secs_f64(),
        ));
    }
    let ContactScene {
        mut sim,
        bonds_initial,
        gap_m: gap,
        height_m: height,
        r_min_m: r_min,
        bead_mass_kg: bead_mass,
        closing_speed_m_s: v_rel,
        max_closure_m: max_closure,
        dt_critical_s,
    } = contact_scene(law, pos, r, orientation, cfg)?;
    let stress_energy = bead_mass.map(|mb| 0.5 * (0.5 * mb) * v_rel * v_rel);
    // Duration: the time to close the gap and the aggregate's height at the initial speed, twice
    // over (beads slow down and rebound); a prescribed run stops at its closure.
    let t_max = 2.0 * (2.0 * gap + height) / v_rel;
    let steps_max = (t_max / sim.dt).ceil() as u64;
    let every = (steps_max / cfg.samples.max(1) as u64).max(1);
    let mut series = Vec::with_capacity(cfg.samples + 2);
    let t0 = std::time::Instant::now();
    let closing = |sim: &Simulation<B>| sim.walls[0].velocity.z - sim.walls[1].velocity.z;
    let closure =
        |sim: &Simulation<B>| sim.walls[0].displacement.z - sim.walls[1].displacement.z - 2.0 * gap;
    let mut breaks_seen = sim.breaks.len();
    while sim.step < steps_max {
        sim.step();
        reshield_on_break(&mut sim, cfg.drag, &mut breaks_seen)?;
        if sim.step % every == 0 {
            series.push(Sample {
                t_s: sim.time,
                closure_m: closure(&sim),
                force_n: sim.walls[1].force.z,
                broken: sim.breaks.len(),
                closing_velocity_m_s: closing(&sim),
            });
        }
        if closure(&sim) >= max_closure {
            break;
        }
        // Beads that rebound and have left the aggregate: done.
        let touching = sim.walls.iter().any(|w| w.force.norm_squared() > 0.0);
        if bead_mass.is_some() && closing(&sim) < 0.0 && !touching {
            break;
        }
        // Beads that would meet each other (the aggregate squeezed flat): stop before.
        if closure(&sim) > height - 2.0 * r_min {
            break;
        }
    }
    let wall_s = t0.elapsed().as_secs_f64();
    let bead_ke_now: f64 = sim
        .walls
        .iter()
        .filter_map(|w| Some(0.5 * w.mass_kg? * w.velocity.norm_squared()))
        .sum();
    let absorbed = match stress_energy {
        // Energy taken from the beads: their kinetic energy lost (in the centre-of-mass frame
        // the beads' total kinetic energy is the stress energy).
        Some(se) => se - bead_ke_now,
        None => sim.energy.wall_work_j,
    };
    Ok(finish(
        &sim,
        bonds_initial,
        stress_energy,
        absorbed,
        series,
        dt_critical_s,
        wall_s,
    ))
}

/// The record of a finished run: fragments, breaks by criterion, energy budget.
fn finish<B: BondLaw>(
    sim: &Simulation<B>,
    bonds_initial: usize,
    stress_energy: Option<f64>,
    absorbed: f64,
    series: Vec<Sample>,
    dt_critical_s: f64,
    wall_s: f64,
) -> FractureRun {
    let n = sim.particles.len();
    let (sizes, roots) = fragments(n, &sim.bonds);
    let mut mass_of_root = std::collections::BTreeMap::new();
    for (k, &root) in roots.iter().enumerate() {
        *mass_of_root.entry(root).or_insert(0.0) += sim.particles.mass[k];
    }
    // Heaviest first; equal masses by root, so the ranking is deterministic.
    let mut ranked: Vec<(usize, f64)> = mass_of_root.into_iter().collect();
    ranked.sort_by(|a, b| b.1.total_cmp(&a.1).then(a.0.cmp(&b.0)));
    let rank: std::collections::HashMap<usize, i64> = ranked
        .iter()
        .enumerate()
        .map(|(i, &(root, _))| (root, i as i64))
        .collect();
    let masses: Vec<f64> = ranked.iter().map(|&(_, m)| m).collect();
    let end_state = EndState {
        pos_m: sim.particles.pos.clone(),
        vel_m_s: sim.particles.vel.clone(),
        radius_m: sim.particles.radius.clone(),
        fragment: roots.iter().map(|r| rank[r]).collect(),
    };
    let total: f64 = sim.particles.mass.iter().sum();
    let largest = masses.first().copied().unwrap_or(0.0) / total;
    FractureRun {
        stress_energy_j: stress_energy,
        energy_absorbed_j: absorbed,
        bonds_initial,
        broken_sigma: sim
            .breaks
            .iter()
            .filter(|b| b.criterion == BreakCriterion::Sigma)
            .count(),
        broken_tau: sim
            .breaks
            .iter()
            .filter(|b| b.criterion == BreakCriterion::Tau)
            .count(),
        fragment_sizes: sizes,
        fragment_masses_kg: masses,
        largest_fragment_fraction: largest,
        broken: largest < BROKEN_BELOW,
        energy: sim.energy,
        energy_residual: sim.energy_residual(),
        dt_s: sim.dt,
        dt_critical_s,
        steps: sim.step,
        particle_steps_per_s: (n as u64 * sim.step) as f64 / wall_s.max(1e-12),
        series,
        end_state,
    }
}

/// The state of a compression run when the closure first reached a given strain.
#[derive(Debug, Clone, Serialize)]
pub struct StrainSnapshot {
    /// Compressive strain: closure over the aggregate's initial height (1).
    pub strain: f64,
    /// Work done by the plates on the aggregate up to this strain (J).
    pub work_j: f64,
    /// Bonds broken so far.
    pub broken_bonds: usize,
    /// Fragment masses over the aggregate mass, largest first (1).
    pub fragment_mass_fractions: Vec<f64>,
    /// Fragment sizes in primaries, largest first (same order as the masses).
    pub fragment_primaries: Vec<usize>,
    /// Largest fragment over the aggregate mass (1).
    pub largest_fragment_fraction: f64,
    /// The default verdict at this strain: largest fragment below [`BROKEN_BELOW`].
    pub broken: bool,
}

/// A displacement-controlled compression: two plates close at a prescribed speed and the
/// aggregate's state is recorded at each strain of a list (the mill regime: beads 1e6-1e10
/// times heavier than an aggregate and 100-1000 times larger are flat plates that do not slow
/// down over its height).
#[derive(Debug, Clone, Serialize)]
pub struct CompressionRun {
    /// Height of the turned aggregate along the compression axis (m).
    pub height_m: f64,
    /// Closing speed of the plates (m/s).
    pub speed_m_s: f64,
    /// Bonds at the start.
    pub bonds_initial: usize,
    /// One snapshot per requested strain, in the order asked (ascending).
    pub snapshots: Vec<StrainSnapshot>,
    /// Largest strain reached (1): the run stops one smallest primary diameter before the
    /// plates would meet; strains above it repeat the last state (a monolayer cannot be
    /// compressed further without crushing primaries).
    pub strain_reached: f64,
    /// Relative residual of the energy budget at the end.
    pub energy_residual: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Steps taken.
    pub steps: u64,
}

/// Fragment mass fractions and sizes (largest first) of the current bonds.
fn fragment_state<B: BondLaw>(sim: &Simulation<B>) -> (Vec<f64>, Vec<usize>) {
    let n = sim.particles.len();
    let (_, roots) = fragments(n, &sim.bonds);
    let mut by_root: std::collections::BTreeMap<usize, (f64, usize)> = Default::default();
    for (k, &root) in roots.iter().enumerate() {
        let e = by_root.entry(root).or_insert((0.0, 0));
        e.0 += sim.particles.mass[k];
        e.1 += 1;
    }
    let total: f64 = sim.particles.mass.iter().sum();
    let mut v: Vec<(f64, usize)> = by_root.into_values().collect();
    v.sort_by(|a, b| b.0.total_cmp(&a.0).then(b.1.cmp(&a.1)));
    (
        v.iter().map(|(m, _)| m / total).collect(),
        v.iter().map(|(_, c)| *c).collect(),
    )
}

/// Compresses the aggregate (`pos` m, `r` m) turned by `orientation` between two plates closing
/// at `speed_m_s` and records its state at each of `strains` (ascending, in (0, 1)). The
/// stressing of `cfg` is ignored (plates at the given speed are used); its material, bond,
/// fluid and time step apply.
pub fn compress(
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
    speed_m_s: f64,
    strains: &[f64],
) -> Result<CompressionRun> {
    match cfg.bond {
        BondChoice::Liggghts(law) => {
            compress_with(law, pos, r, orientation, cfg, speed_m_s, strains)
        }
        BondChoice::Parallel(law) => {
            compress_with(law, pos, r, orientation, cfg, speed_m_s, strains)
        }
    }
}

fn compress_with<B: BondLaw>(
    law: B,
    pos: &[Vector3<f64>],
    r: &[f64],
    orientation: &UnitQuaternion<f64>,
    cfg: &FractureConfig,
    speed_m_s: f64,
    strains: &[f64],
) -> Result<CompressionRun> {
    if strains.is_empty()
        || strains
            .windows(2)
            .any(|w| w[1].partial_cmp(&w[0]) != Some(std::cmp::Ordering::Greater))
        || strains.iter().any(|&e| !(e > 0.0 && e < 1.0))
    {
        return Err(Error::input(format!(
            "compression strains {strains:?}: need ascending values in (0, 1)"
        )));
    }
    let top = strains[strains.len() - 1];
    let mut c = *cfg;
    c.stressing = Stressing::Prescribed {
        diameter_m: f64::INFINITY,
        speed_m_s,
        max_closure: top,
    };
    let ContactScene {
        mut sim,
        bonds_initial,
        gap_m: gap,
        height_m: height,
        r_min_m: r_min,
        ..
    } = contact_scene(law, pos, r, orientation, &c)?;
    let closure =
        |sim: &Simulation<B>| sim.walls[0].displacement.z - sim.walls[1].displacement.z - 2.0 * gap;
    let limit = (height - 2.0 * r_min).min(top * height);
    let t_max = 2.0 * (2.0 * gap + height) / speed_m_s;
    let steps_max = (t_max / sim.dt).ceil() as u64;
    let mut snapshots = Vec::with_capacity(strains.len());
    let mut breaks_seen = sim.breaks.len();
    let snap = |sim: &Simulation<B>, strain: f64| {
        let (fractions, sizes) = fragment_state(sim);
        let largest = fractions.first().copied().unwrap_or(0.0);
        StrainSnapshot {
            strain,
            work_j: sim.energy.wall_work_j,
            broken_bonds: sim.breaks.len(),
            fragment_mass_fractions: fractions,
            fragment_primaries: sizes,
            largest_fragment_fraction: largest,
            broken: largest < BROKEN_BELOW,
        }
    };
    let mut next = 0;
    while sim.step < steps_max && next < strains.len() {
        sim.step();
        reshield_on_break(&mut sim, cfg.drag, &mut breaks_seen)?;
        let z = closure(&sim);
        while next < strains.len() && z >= strains[next] * height {
            snapshots.push(snap(&sim, strains[next]));
            next += 1;
        }
        if z >= limit {
            break;
        }
    }
    let reached = (closure(&sim) / height).max(0.0);
    // Strains beyond the monolayer repeat the last state.
    while next < strains.len() {
        let mut s = snap(&sim, strains[next]);
        s.strain = strains[next];
        snapshots.push(s);
        next += 1;
    }
    Ok(CompressionRun {
        height_m: height,
        speed_m_s,
        bonds_initial,
        snapshots,
        strain_reached: reached,
        energy_residual: sim.energy_residual(),
        dt_s: sim.dt,
        steps: sim.step,
    })
}
