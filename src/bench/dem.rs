//! `comminute bench dem`: the LIGGGHTS plate cases run in full, with the outcome (bonds broken,
//! fragments, peak plate force, first break) beside the reference's, its spread over runs with
//! the primaries perturbed by 1e-9 m (as the reference measured LIGGGHTS's own), and the speed in
//! particle-steps per second beside LIGGGHTS's, with the time breakdown.

use crate::dem::fragments::fragments;
use crate::dem::Timing;
use crate::error::{Error, Result};
use crate::liggghts::reference_case::plates_scene;
use rand::{Rng, SeedableRng};
use serde::Serialize;
use std::path::Path;
use std::time::Instant;

/// Outcome of one full plate run.
#[derive(Debug, Clone, Serialize)]
pub struct PlateRun {
    /// Largest perturbation of the primary positions (m); 0 for the unperturbed case.
    pub perturbation_m: f64,
    /// Bonds broken.
    pub bonds_broken: usize,
    /// Fragments (connected components of intact bonds).
    pub fragments: usize,
    /// Largest fragment sizes (spheres), up to eight.
    pub largest_fragments: Vec<usize>,
    /// Peak force on the top plate (N).
    pub peak_force_n: f64,
    /// LIGGGHTS step number of the first break.
    pub first_break_step: Option<u64>,
    /// Breaks by the normal-stress criterion.
    pub sigma_breaks: usize,
    /// Wall time (s).
    pub wall_s: f64,
    /// Particle-steps per second.
    pub particle_steps_per_s: f64,
    /// Where the time went.
    pub timing: Timing,
}

/// Runs a plates case of `dir` for `steps` steps (all of the reference's when `None`),
/// once unperturbed and `perturbed` more times.
pub fn run_plates(
    dir: &Path,
    steps: Option<u64>,
    perturbed: usize,
    progress: &indicatif::ProgressBar,
) -> Result<Vec<PlateRun>> {
    let params: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("params.json"))
            .map_err(|e| Error::io(&dir.join("params.json"), e))?,
    )
    .map_err(|e| Error::input(format!("{}: {e}", dir.join("params.json").display())))?;
    let steps = steps.unwrap_or_else(|| params["nsteps"].as_u64().unwrap_or(0));
    let mut out = Vec::new();
    for k in 0..=perturbed {
        let mut sim = plates_scene(dir)?;
        let eps = if k == 0 { 0.0 } else { 1e-9 };
        if k > 0 {
            // Perturb after the bonds are made, as the reference did to its input positions
            // (L0 then follows the perturbed positions: re-bond).
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(k as u64);
            for p in &mut sim.particles.pos {
                for c in 0..3 {
                    p[c] += rng.gen_range(-eps..=eps);
                }
            }
            sim.clear_bonds();
            sim.bond_touching(params["bond_cutoff_norm"].as_f64().unwrap_or(1.001));
        }
        sim.check_time_step()?;
        // The bench reports forces, breaks and fragments, not the energy budget.
        sim.track_energy = false;
        let t = Instant::now();
        let mut peak: f64 = 0.0;
        for s in 0..steps {
            sim.step();
            peak = peak.max(sim.walls[1].force.z);
            if s % 10_000 == 0 {
                progress.set_position(s + (k as u64) * steps);
            }
        }
        let wall_s = t.elapsed().as_secs_f64();
        let (sizes, _) = fragments(sim.particles.len(), &sim.bonds);
        out.push(PlateRun {
            perturbation_m: eps,
            bonds_broken: sim.breaks.len(),
            fragments: sizes.len(),
            largest_fragments: sizes.iter().copied().take(8).collect(),
            peak_force_n: peak,
            first_break_step: sim.breaks.first().map(|b| b.step + 1),
            sigma_breaks: sim
                .breaks
                .iter()
                .filter(|b| b.criterion == crate::dem::bond::BreakCriterion::Sigma)
                .count(),
            wall_s,
            particle_steps_per_s: (sim.particles.len() as u64 * steps) as f64 / wall_s,
            timing: sim.timing,
        });
    }
    Ok(out)
}

/// CPU time (s) of the calling thread (`which` = `libc::CLOCK_THREAD_CPUTIME_ID`) or of the
/// whole process (`libc::CLOCK_PROCESS_CPUTIME_ID`). The machine is shared: CPU seconds are a
/// steadier measure of the work than wall seconds. No crate offers per-thread CPU time, so it is
/// the POSIX call.
fn cpu_seconds(which: libc::clockid_t) -> f64 {
    let mut t = libc::timespec {
        tv_sec: 0,
        tv_nsec: 0,
    };
    // SAFETY: `t` is a valid timespec for the call to fill; the clock ids are POSIX constants.
    let rc = unsafe { libc::clock_gettime(which, &mut t) };
    if rc != 0 {
        return f64::NAN;
    }
    t.tv_sec as f64 + 1e-9 * t.tv_nsec as f64
}

/// Speed of a run on a given number of threads.
#[derive(Debug, Clone, Serialize)]
pub struct Speed {
    /// Threads of the rayon pool.
    pub threads: usize,
    /// Steps timed.
    pub steps: u64,
    /// Wall time (s).
    pub wall_s: f64,
    /// CPU time of the process over the run (s): all threads' work (and rayon's idle spinning).
    pub cpu_s: f64,
    /// Particle-steps per wall second.
    pub particle_steps_per_s: f64,
    /// Particle-steps per CPU second of the process (on one thread: the single-core speed,
    /// less disturbed by other jobs on the machine than the wall-clock figure).
    pub particle_steps_per_cpu_s: f64,
    /// Where the wall time went.
    pub timing: Timing,
}

impl Speed {
    /// Shares of the step (%) in neighbour search, pairs, walls, bonds, integration.
    pub fn shares(&self) -> [f64; 5] {
        let t = &self.timing;
        let parts = [t.neighbor_s, t.pair_s, t.wall_s, t.bond_s, t.integrate_s];
        let sum: f64 = parts.iter().sum();
        parts.map(|x| 100.0 * x / sum)
    }
}

/// Times `steps` steps of `sim` on a pool of `threads` threads (the scene is moved in and out).
pub fn time_steps<B: crate::dem::bond::BondLaw + Send>(
    sim: &mut crate::dem::Simulation<B>,
    steps: u64,
    threads: usize,
) -> Result<Speed>
where
    B::Constants: Send,
{
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(e.to_string()))?;
    let (wall_s, cpu_s) = pool.install(|| {
        let (t, c) = (Instant::now(), cpu_seconds(libc::CLOCK_PROCESS_CPUTIME_ID));
        sim.run(steps);
        (
            t.elapsed().as_secs_f64(),
            cpu_seconds(libc::CLOCK_PROCESS_CPUTIME_ID) - c,
        )
    });
    let work = (sim.particles.len() as u64 * steps) as f64;
    Ok(Speed {
        threads,
        steps,
        wall_s,
        cpu_s,
        particle_steps_per_s: work / wall_s,
        particle_steps_per_cpu_s: work / cpu_s,
        timing: sim.timing,
    })
}

/// Speed of a plates case on each of `threads`: `steps` steps of the unperturbed scene from the
/// start, without the energy budget, as the full run.
pub fn plates_speed(dir: &Path, steps: u64, threads: &[usize]) -> Result<Vec<Speed>> {
    let mut out = Vec::new();
    for &t in threads {
        let mut sim = plates_scene(dir)?;
        sim.check_time_step()?;
        sim.track_energy = false;
        out.push(time_steps(&mut sim, steps, t)?);
    }
    Ok(out)
}

/// Throughput of one FCC block impact (LIGGGHTS case d).
#[derive(Debug, Clone, Serialize)]
pub struct FccRun {
    /// Unit cells per edge.
    pub cells: usize,
    /// Spheres.
    pub spheres: usize,
    /// Bonds.
    pub bonds: usize,
    /// Steps timed.
    pub steps: u64,
    /// Particle-steps per second on one thread.
    pub one_thread: f64,
    /// Particle-steps per second on all threads.
    pub all_threads: f64,
    /// Threads of the second figure.
    pub threads: usize,
    /// Every timed run (one thread, then all threads, `repeats` times each), with CPU times.
    pub speeds: Vec<Speed>,
    /// LIGGGHTS particle-steps per second, serial, from the reference log (if found).
    pub liggghts: Option<f64>,
}

/// LIGGGHTS throughput from a reference log: the longest `Loop time of T on 1 procs for N steps
/// with M atoms` line, as M N / T.
pub fn liggghts_throughput(log: &Path) -> Option<f64> {
    let text = std::fs::read_to_string(log).ok()?;
    text.lines()
        .filter_map(|l| {
            let w: Vec<&str> = l.split_whitespace().collect();
            if !l.starts_with("Loop time of") || w.len() < 12 {
                return None;
            }
            let (t, n, m): (f64, f64, f64) =
                (w[3].parse().ok()?, w[8].parse().ok()?, w[11].parse().ok()?);
            Some((n, m * n / t))
        })
        .max_by(|a, b| a.0.total_cmp(&b.0))
        .map(|x| x.1)
}

/// The LIGGGHTS throughput scene: an FCC block of `n^3` unit cells of bonded spheres (R = 0.5 mm,
/// the reference cases' bond and contact parameters) moving at 1 m/s onto a plane 1 um below it.
pub fn fcc_impact_scene(n: usize) -> crate::dem::Simulation<crate::dem::bond::LiggghtsGran> {
    use crate::dem::bond::LiggghtsGran;
    use crate::dem::contact::HertzMindlin;
    use crate::dem::lattice::fcc_block;
    use crate::dem::{Particles, Simulation, Wall, WallShape};
    use nalgebra::Vector3;
    let r = 0.5e-3;
    let mut p = Particles::default();
    for x in fcc_block(n, r) {
        let k = p.push(x, r, 2500.0);
        p.vel[k] = Vector3::new(0.0, 0.0, -1.0);
    }
    let law = LiggghtsGran::REFERENCE_CASES;
    let z_lo = p.pos.iter().map(|x| x.z).fold(f64::INFINITY, f64::min) - r - 1e-6;
    let count = p.len();
    let mut sim = Simulation::new(
        p,
        law,
        HertzMindlin::new(1e9, 0.25, 0.5, 0.5),
        (1e9, 0.25),
        1e-8,
    );
    sim.neighbors.skin = 1e-4;
    sim.bond_touching(1.001);
    let plane = WallShape::Plane {
        point: Vector3::new(0.0, 0.0, z_lo),
        normal: Vector3::z(),
    };
    sim.walls.push(Wall::new(plane, Vector3::zeros(), count));
    sim
}

/// Times FCC blocks of `cells^3` unit cells hitting a plane at 1 m/s (the LIGGGHTS throughput
/// case: R = 0.5 mm, its bond and contact parameters), `steps` steps each from the start, on one
/// thread and on `threads`, `repeats` times each; the figures are the best of the repeats (the
/// machine is shared: the best is the least disturbed).
pub fn run_fcc(
    cells: &[usize],
    steps: u64,
    threads: usize,
    repeats: usize,
    reference_dir: &Path,
) -> Result<Vec<FccRun>> {
    let mut out = Vec::new();
    for &n in cells {
        let mut speeds = Vec::new();
        let (mut spheres, mut bonds) = (0, 0);
        for _ in 0..repeats.max(1) {
            for t in [1, threads] {
                let mut sim = fcc_impact_scene(n);
                // As LIGGGHTS's throughput case: no energy budget.
                sim.track_energy = false;
                (spheres, bonds) = (sim.particles.len(), sim.bonds.len());
                speeds.push(time_steps(&mut sim, steps, t)?);
            }
        }
        let best = |t: usize| {
            speeds
                .iter()
                .filter(|s| s.threads == t)
                .map(|s| s.particle_steps_per_s)
                .fold(0.0, f64::max)
        };
        out.push(FccRun {
            cells: n,
            spheres,
            bonds,
            steps,
            one_thread: best(1),
            all_threads: best(threads),
            threads,
            speeds,
            liggghts: liggghts_throughput(&reference_dir.join(format!("log.fcc{n}"))),
        });
    }
    Ok(out)
}
