//! `comminute fracture`: stress a bonded aggregate between two grinding beads (or plates) in
//! random orientations and report breaks, fragments and the energy budget of each run.

use crate::dem::bond::{LiggghtsGran, ParallelBond};
use crate::error::{Error, Result};
use crate::fracture::{
    run as run_one, BondChoice, FractureConfig, FractureRun, PrimaryMaterial, Stressing,
};
use crate::io::particles_csv::read_spheres;
use crate::io::AtomicDir;
use crate::output::Output;
use clap::{Args, ValueEnum};
use nalgebra::{UnitQuaternion, Vector3};
use rand::SeedableRng;
use rayon::prelude::*;
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;

/// How the aggregate is stressed.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum Mode {
    /// Two free beads approach at --velocity and slow down as they do work (energy-driven).
    Beads,
    /// Two beads close at the prescribed --velocity until --max-closure.
    Prescribed,
    /// Two plates close at the prescribed --velocity until --max-closure.
    Plates,
    /// The aggregate alone in simple shear at --rate for --duration (needs --viscosity).
    Shear,
    /// The aggregate alone in uniaxial extension at --rate for --duration (needs --viscosity).
    Extension,
}

/// Which bond law.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum Law {
    /// Potyondy & Cundall parallel bond, objective history, tension-only normal break.
    Parallel,
    /// LIGGGHTS `bond_style gran`, quirks included (compare with LIGGGHTS one to one).
    Liggghts,
}

/// Drag on the primaries in a fluid.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum, Serialize)]
pub enum DragArg {
    /// Every primary as if alone, `6 pi mu a (u - v)`.
    FreeDraining,
    /// Shielded within each fragment by the Rotne-Prager-Yamakawa rigid-body solve.
    Rpy,
}

/// Arguments of `comminute fracture` (SI units throughout).
#[derive(Debug, Args)]
pub struct FractureArgs {
    /// Aggregate file with header x,y,z,r (metres), e.g. from `comminute aggregate`.
    #[arg(long)]
    pub aggregate: PathBuf,
    /// Stressing mode.
    #[arg(long, value_enum, default_value_t = Mode::Beads)]
    pub mode: Mode,
    /// Runs, each in its own random orientation.
    #[arg(long, default_value_t = 8)]
    pub runs: usize,
    /// Seed of the orientations (run k always gets the same one).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Bead diameter (m).
    #[arg(long, default_value_t = 1e-3, allow_hyphen_values = true)]
    pub bead_diameter: f64,
    /// Bead density (kg/m^3).
    #[arg(long, default_value_t = 6000.0)]
    pub bead_density: f64,
    /// Relative normal velocity of the beads, or closing speed (m/s).
    #[arg(long, default_value_t = 1.0, allow_hyphen_values = true)]
    pub velocity: f64,
    /// Shear or extension rate of a flow mode (1/s).
    #[arg(long, default_value_t = 1e4)]
    pub rate: f64,
    /// Simulated time of a flow mode (s).
    #[arg(long, default_value_t = 1e-3)]
    pub duration: f64,
    /// Closure at which a prescribed run stops, fraction of the aggregate height.
    #[arg(long, default_value_t = 0.5)]
    pub max_closure: f64,
    /// Primary density (kg/m^3).
    #[arg(long, default_value_t = 2500.0)]
    pub density: f64,
    /// Young's modulus of the primaries for the Hertz contacts (Pa).
    #[arg(long, default_value_t = 1e9)]
    pub youngs: f64,
    /// Poisson ratio of the primaries.
    #[arg(long, default_value_t = 0.25)]
    pub poisson: f64,
    /// Restitution coefficient of primary contacts.
    #[arg(long, default_value_t = 0.5)]
    pub restitution: f64,
    /// Friction coefficient of primary contacts.
    #[arg(long, default_value_t = 0.5)]
    pub friction: f64,
    /// Bond law.
    #[arg(long, value_enum, default_value_t = Law::Parallel)]
    pub bond_law: Law,
    /// Bond Young's modulus (Pa).
    #[arg(long, default_value_t = 1e9)]
    pub bond_youngs: f64,
    /// Bond shear modulus (Pa); default 0.4 x the bond Young's modulus.
    #[arg(long)]
    pub bond_shear: Option<f64>,
    /// Bond radius over the smaller primary radius.
    #[arg(long, default_value_t = 0.5)]
    pub bond_radius: f64,
    /// Bond damping ratio (LIGGGHTS damp_type 1).
    #[arg(long, default_value_t = 0.5)]
    pub bond_damping: f64,
    /// Bond tensile strength (Pa).
    #[arg(long, default_value_t = 5e6)]
    pub sigma: f64,
    /// Bond shear strength (Pa).
    #[arg(long, default_value_t = 5e6)]
    pub tau: f64,
    /// Bonds join primaries closer than this factor times the sum of their radii.
    #[arg(long, default_value_t = 1.001)]
    pub bond_factor: f64,
    /// Fluid viscosity for Stokes drag on the primaries (Pa s); dry if absent.
    #[arg(long)]
    pub viscosity: Option<f64>,
    /// Drag on the primaries in a fluid: free-draining, or shielded within each fragment by the
    /// RPY rigid-body solve (recomputed when a bond breaks).
    #[arg(long, value_enum, default_value_t = DragArg::FreeDraining)]
    pub drag: DragArg,
    /// Time step as a fraction of the critical one, in (0, 1].
    #[arg(long, default_value_t = 0.2)]
    pub dt_fraction: f64,
    /// Output directory.
    #[arg(long)]
    pub out: PathBuf,
    /// Also write each run's end state for ParaView, `run_KKKK_end.vtp`: the primaries with
    /// their fragment (0 = heaviest), radius and velocity.
    #[arg(long)]
    pub vtk: bool,
}

fn positive(name: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{name} = {v}: must be a positive number"
        )))
    }
}

#[derive(Debug, Serialize)]
struct Summary<'a> {
    command: &'static str,
    aggregate: String,
    primaries: usize,
    mode: Mode,
    config: &'a FractureConfig,
    runs: &'a [FractureRun],
    broken_fraction: f64,
    broken_definition: String,
    mean_bonds_broken: f64,
    max_energy_residual: f64,
    wall_seconds: f64,
}

/// The checked configuration of the scene the arguments describe.
pub(crate) fn config(a: &FractureArgs) -> Result<FractureConfig> {
    for (name, v) in [
        ("--bead-diameter", a.bead_diameter),
        ("--bead-density", a.bead_density),
        ("--velocity", a.velocity),
        ("--density", a.density),
        ("--youngs", a.youngs),
        ("--bond-youngs", a.bond_youngs),
        ("--bond-radius", a.bond_radius),
        ("--sigma", a.sigma),
        ("--tau", a.tau),
        ("--max-closure", a.max_closure),
        ("--rate", a.rate),
        ("--duration", a.duration),
    ] {
        positive(name, v)?;
    }
    if !(0.0..0.5).contains(&a.poisson) {
        return Err(Error::input(format!(
            "--poisson = {}: must lie in [0, 0.5)",
            a.poisson
        )));
    }
    if !(a.restitution > 0.0 && a.restitution <= 1.0) {
        return Err(Error::input(format!(
            "--restitution = {}: must lie in (0, 1]",
            a.restitution
        )));
    }
    if !(a.friction >= 0.0 && a.bond_damping >= 0.0) {
        return Err(Error::input(
            "--friction and --bond-damping must not be negative",
        ));
    }
    if let Some(mu) = a.viscosity {
        positive("--viscosity", mu)?;
    }
    let stressing = match a.mode {
        Mode::Beads => Stressing::Beads {
            diameter_m: a.bead_diameter,
            density_kg_m3: a.bead_density,
            velocity_m_s: a.velocity,
        },
        Mode::Prescribed => Stressing::Prescribed {
            diameter_m: a.bead_diameter,
            speed_m_s: a.velocity,
            max_closure: a.max_closure,
        },
        Mode::Shear => Stressing::Flow {
            flow: crate::dem::fluid::Flow::SimpleShear { rate_per_s: a.rate },
            duration_s: a.duration,
        },
        Mode::Extension => Stressing::Flow {
            flow: crate::dem::fluid::Flow::Extension { rate_per_s: a.rate },
            duration_s: a.duration,
        },
        Mode::Plates => Stressing::Prescribed {
            diameter_m: f64::INFINITY,
            speed_m_s: a.velocity,
            max_closure: a.max_closure,
        },
    };
    let cfg = FractureConfig {
        material: PrimaryMaterial {
            density_kg_m3: a.density,
            youngs_pa: a.youngs,
            poisson: a.poisson,
            restitution: a.restitution,
            friction: a.friction,
        },
        bond: match a.bond_law {
            Law::Liggghts => BondChoice::Liggghts(LiggghtsGran {
                ro: a.bond_radius,
                ri: 0.0,
                youngs_pa: a.bond_youngs,
                shear_pa: a.bond_shear.unwrap_or(0.4 * a.bond_youngs),
                beta: a.bond_damping,
                sigma_max_pa: a.sigma,
                tau_max_pa: a.tau,
            }),
            Law::Parallel => BondChoice::Parallel(ParallelBond {
                radius_factor: a.bond_radius,
                youngs_pa: a.bond_youngs,
                shear_pa: a.bond_shear.unwrap_or(0.4 * a.bond_youngs),
                beta: a.bond_damping,
                sigma_c_pa: a.sigma,
                tau_c_pa: a.tau,
            }),
        },
        bond_factor: a.bond_factor,
        stressing,
        viscosity_pa_s: a.viscosity,
        drag: match a.drag {
            DragArg::FreeDraining => crate::fracture::DragModel::FreeDraining,
            DragArg::Rpy => crate::fracture::DragModel::RpyShielded,
        },
        dt_fraction: a.dt_fraction,
        samples: 400,
    };
    Ok(cfg)
}

/// Largest closure of the beads or plates in one time step, in primary radii: above it a bead
/// would cross a primary's contact zone in a few steps and the contact forces would be wrong.
const MAX_CLOSURE_PER_STEP_RADII: f64 = 0.1;

/// Builds the first run's scene before any step: refuses an aggregate without bonds, a closing
/// speed that crosses a primary in a few steps, and work beyond the bounds of [`crate::cost`].
fn preflight(
    a: &FractureArgs,
    pos: &[Vector3<f64>],
    r: &[f64],
    cfg: &FractureConfig,
    out: Output,
) -> Result<()> {
    // A flow stressing has no walls: its time step is estimated on the same aggregate between
    // plates (walls only shorten the critical step, so the estimate errs long).
    let mut probe = *cfg;
    let flow_s = match cfg.stressing {
        Stressing::Flow { duration_s, .. } => {
            probe.stressing = Stressing::Prescribed {
                diameter_m: f64::INFINITY,
                speed_m_s: 1.0,
                max_closure: 0.5,
            };
            Some(duration_s)
        }
        _ => None,
    };
    let q = orientation(a.seed, 0);
    let (bonds, dt, gap, height, v_rel, r_min) = match probe.bond {
        BondChoice::Liggghts(law) => {
            scene_facts(crate::fracture::contact_scene(law, pos, r, &q, &probe)?)
        }
        BondChoice::Parallel(law) => {
            scene_facts(crate::fracture::contact_scene(law, pos, r, &q, &probe)?)
        }
    };
    if bonds == 0 {
        return Err(Error::input(format!(
            "{}: no two primaries are closer than --bond-factor {} times the sum of their radii, \
             so the aggregate has no bonds to break; raise --bond-factor or check the file",
            a.aggregate.display(),
            a.bond_factor
        )));
    }
    let steps = match flow_s {
        Some(d) => d / dt,
        None => {
            let per_step = 0.5 * v_rel * dt / r_min;
            if per_step > MAX_CLOSURE_PER_STEP_RADII {
                return Err(Error::input(format!(
                    "--velocity {}: each bead would move {per_step:.3e} primary radii per time \
                     step ({dt:.3e} s), more than {MAX_CLOSURE_PER_STEP_RADII}; lower the velocity",
                    a.velocity
                )));
            }
            2.0 * (2.0 * gap + height) / v_rel / dt
        }
    };
    let flags = if flow_s.is_some() {
        "--duration, --runs"
    } else {
        "--velocity, --runs"
    };
    crate::cost::steps(steps, flags)?;
    let n = pos.len() as f64;
    crate::cost::check(
        &crate::cost::Estimate::dem(
            format!(
                "{} runs x {steps:.3e} steps x {} primaries",
                a.runs,
                pos.len()
            ),
            a.runs as f64 * steps * n,
            // Particles, bonds and neighbour lists: about 2 kB per primary and run in flight.
            2e3 * n * rayon::current_num_threads() as f64,
        ),
        flags,
        out.yes,
        out,
    )
}

/// Refuses a run whose record holds a number that is not finite, naming the run, the first
/// sample (time) where it appeared and the quantity.
fn check_finite_run(k: usize, run: &FractureRun) -> Result<()> {
    let bad = |what: &str, at: String| {
        Err(Error::input(format!(
            "run {k}: the {what} is not finite {at}; the run is unstable (lower --dt-fraction or \
             --velocity, or check the aggregate for overlapping primaries)"
        )))
    };
    for s in &run.series {
        for (what, v) in [
            ("closure", s.closure_m),
            ("wall force", s.force_n),
            ("closing velocity", s.closing_velocity_m_s),
        ] {
            if !v.is_finite() {
                return bad(what, format!("at t = {:e} s", s.t_s));
            }
        }
    }
    for (what, v) in [
        ("absorbed energy", run.energy_absorbed_j),
        ("energy residual", run.energy_residual),
        ("largest fragment fraction", run.largest_fragment_fraction),
    ] {
        if !v.is_finite() {
            return bad(what, format!("at the end (step {})", run.steps));
        }
    }
    Ok(())
}

/// Bonds, time step (s), gap (m), height (m), closing speed (m/s) and smallest radius (m) of a
/// stressing scene.
fn scene_facts<B: crate::dem::bond::BondLaw>(
    s: crate::fracture::ContactScene<B>,
) -> (usize, f64, f64, f64, f64, f64) {
    (
        s.bonds_initial,
        s.sim.dt,
        s.gap_m,
        s.height_m,
        s.closing_speed_m_s,
        s.r_min_m,
    )
}

/// The orientation of run `k` of seed `seed` (the same in `fracture` and `liggghts export`).
pub(crate) fn orientation(seed: u64, k: usize) -> UnitQuaternion<f64> {
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
    rng.set_stream(k as u64);
    crate::fracture::random_rotation(&mut rng)
}

/// The ParaView file of a run's end state (primaries coloured by fragment).
fn end_state_vtp(e: &crate::fracture::EndState) -> Vec<u8> {
    use crate::io::vtp::{particles, Values};
    particles(
        &e.pos_m,
        &[
            ("fragment", Values::Label(&e.fragment)),
            ("radius_m", Values::Scalar(&e.radius_m)),
            ("velocity_m_s", Values::Vector(&e.vel_m_s)),
        ],
    )
}

/// Runs `comminute fracture`.
pub fn run(a: FractureArgs, out: Output) -> Result<()> {
    let t0 = std::time::Instant::now();
    let cfg = config(&a)?;
    if a.runs == 0 {
        return Err(Error::input("--runs 0: need at least one run"));
    }
    let (pos, r) = read_spheres(&a.aggregate)?;
    preflight(&a, &pos, &r, &cfg, out)?;
    let dir = AtomicDir::new(&a.out, &[&a.aggregate])?;
    let pb = out.progress(a.runs as u64, "fracture runs");
    let runs: Vec<FractureRun> = (0..a.runs)
        .into_par_iter()
        .map(|k| {
            let res = run_one(&pos, &r, &orientation(a.seed, k), &cfg);
            pb.inc(1);
            res
        })
        .collect::<Result<_>>()?;
    pb.finish_and_clear();
    for (k, run) in runs.iter().enumerate() {
        check_finite_run(k, run)?;
    }
    let mut table = String::from(
        "run,stress_energy_j,energy_absorbed_j,bonds_initial,broken_sigma,broken_tau,fragments,largest_fragment_fraction,broken,energy_residual,steps,dt_s\n",
    );
    for (k, run) in runs.iter().enumerate() {
        let _ = writeln!(
            table,
            "{k},{},{:e},{},{},{},{},{:.6},{},{:e},{},{:e}",
            run.stress_energy_j
                .map(|e| format!("{e:e}"))
                .unwrap_or_default(),
            run.energy_absorbed_j,
            run.bonds_initial,
            run.broken_sigma,
            run.broken_tau,
            run.fragment_sizes.len(),
            run.largest_fragment_fraction,
            run.broken,
            run.energy_residual,
            run.steps,
            run.dt_s
        );
        let mut ts = String::from("t_s,closure_m,force_n,broken_bonds,closing_velocity_m_s\n");
        for s in &run.series {
            let _ = writeln!(
                ts,
                "{:e},{:e},{:e},{},{:e}",
                s.t_s, s.closure_m, s.force_n, s.broken, s.closing_velocity_m_s
            );
        }
        dir.write(&format!("run_{k:04}_timeseries.csv"), ts.as_bytes())?;
        let mut fr = String::from("fragment,primaries,mass_kg\n");
        for (f, (n, m)) in run
            .fragment_sizes
            .iter()
            .zip(&run.fragment_masses_kg)
            .enumerate()
        {
            let _ = writeln!(fr, "{f},{n},{m:e}");
        }
        dir.write(&format!("run_{k:04}_fragments.csv"), fr.as_bytes())?;
        if a.vtk {
            dir.write(
                &format!("run_{k:04}_end.vtp"),
                &end_state_vtp(&run.end_state),
            )?;
        }
    }
    dir.write("runs.csv", table.as_bytes())?;
    let curves: Vec<crate::plot::Curve> = runs
        .iter()
        .take(8)
        .enumerate()
        .map(|(k, run)| {
            (
                format!("run {k}"),
                run.series
                    .iter()
                    .filter(|s| s.closure_m > 0.0)
                    .map(|s| (s.closure_m, s.force_n))
                    .collect(),
            )
        })
        .collect();
    let spec = crate::plot::PlotSpec {
        title: "Force on the upper bead against closure",
        x_label: "closure (m)",
        y_label: "force (N)",
        x_scale: crate::plot::Scale::Linear,
        y_scale: crate::plot::Scale::Linear,
    };
    dir.write(
        "force_closure.svg",
        crate::plot::line_plot_svg(&spec, &curves)?.as_bytes(),
    )?;
    let n_broken = runs.iter().filter(|r| r.broken).count();
    let summary = Summary {
        command: "fracture",
        aggregate: a.aggregate.display().to_string(),
        primaries: pos.len(),
        mode: a.mode,
        config: &cfg,
        runs: &runs,
        broken_fraction: n_broken as f64 / runs.len() as f64,
        broken_definition: format!(
            "largest fragment below {} of the aggregate mass",
            crate::fracture::BROKEN_BELOW
        ),
        mean_bonds_broken: runs
            .iter()
            .map(|r| (r.broken_sigma + r.broken_tau) as f64)
            .sum::<f64>()
            / runs.len() as f64,
        max_energy_residual: runs
            .iter()
            .map(|r| r.energy_residual.abs())
            .fold(0.0, f64::max),
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    dir.write("summary.json", json.as_bytes())?;
    let path = dir.commit()?;
    out.say(format!(
        "{} of {} runs broke the aggregate ({}), {:.1} bonds broken on average; energy budgets closed to {:.1e}; written to {}",
        n_broken,
        runs.len(),
        summary.broken_definition,
        summary.mean_bonds_broken,
        summary.max_energy_residual,
        path.display()
    ));
    out.summary(&summary)
}
