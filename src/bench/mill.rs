//! `comminute bench mill`: the LIGGGHTS disc-mill reference case at several tip speeds
//! (stress-energy KS distance, collision rate, kinetic energy, torque against the reference's
//! summary), throughput at 1 and 2 threads, cost against the bead count on generated
//! analytic mills, and what the suspension's model costs on one mill (dry, imposed swirl,
//! lattice flow).

use crate::error::{Error, Result};
use crate::mill::{self, MillOptions, MillScene, MillSummary};
use serde::Serialize;
use std::path::Path;

/// One tip speed of the reference case.
#[derive(Debug, Clone, Serialize)]
pub struct SpeedRow {
    /// Tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// The run's summary (with the reference comparison where the reference has this speed).
    pub summary: MillSummary,
}

/// Throughput of a short run.
#[derive(Debug, Clone, Serialize)]
pub struct ThroughputRow {
    /// Beads.
    pub n_beads: usize,
    /// Threads.
    pub threads: usize,
    /// Steps timed.
    pub steps: u64,
    /// Bead-steps per second (wall clock).
    pub particle_steps_per_second: f64,
    /// CPU seconds of the process (user + system, all threads) over the timed steps.
    pub cpu_seconds: f64,
    /// Bead-steps per CPU second (the figure comparable with a CPU-time measurement of
    /// LIGGGHTS on a loaded machine; equal to the wall figure on one idle core).
    pub particle_steps_per_cpu_second: f64,
    /// Wall seconds of the timed steps.
    pub wall_seconds: f64,
    /// Fraction of bead-steps that looked at a mesh (the rest skipped it on their clearance).
    pub wall_visit_fraction: f64,
    /// Seconds in the phases: neighbours, bead-bead, walls, integration + fluid (wall clock).
    pub phase_seconds: [f64; 4],
}

/// CPU time of this process so far (s): user + system of all threads, from `/proc/self/stat`
/// (Linux; clock ticks of 1/100 s). `None` elsewhere.
pub fn process_cpu_seconds() -> Option<f64> {
    let s = std::fs::read_to_string("/proc/self/stat").ok()?;
    // Fields after the command name (which may hold spaces) in parentheses.
    let rest = &s[s.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ticks: f64 = f.get(11)?.parse::<f64>().ok()? + f.get(12)?.parse::<f64>().ok()?;
    Some(ticks / 100.0)
}

/// Runs the reference scene at `speed` (the reference folder `vN` beside the scene's one, when it
/// exists, is the comparison).
pub fn run_speed(scene: &MillScene, speed: f64, out: &Path, progress: bool) -> Result<SpeedRow> {
    let mut s = scene.clone();
    s.stirrer.tip_speed_m_s = speed;
    if let Some(r) = &scene.reference {
        let base = Path::new(r)
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_default();
        let cand = base.join(format!("v{speed}"));
        let cand_s = cand.to_string_lossy().into_owned();
        s.reference = s.resolve(&cand_s).exists().then_some(cand_s);
    }
    let summary = mill::run(
        &s,
        &out.join(format!("v{speed}")),
        &MillOptions {
            progress,
            ..Default::default()
        },
    )?;
    Ok(SpeedRow {
        tip_speed_m_s: speed,
        summary,
    })
}

/// Times `steps` steps of a built mill on a pool of `threads`.
pub fn throughput(scene: &MillScene, steps: u64, threads: usize) -> Result<ThroughputRow> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
    pool.install(|| {
        let mut b = mill::build(scene, &MillOptions::default())?;
        b.sim.step();
        let v0 = mill::sim::bodies(&b.sim).visits;
        let ph0 = mill::sim::phase_seconds(&b.sim.timing);
        let c0 = process_cpu_seconds().unwrap_or(f64::NAN);
        let t = std::time::Instant::now();
        b.sim.run(steps);
        let w = t.elapsed().as_secs_f64();
        let cpu = process_cpu_seconds().unwrap_or(f64::NAN) - c0;
        let work = b.sim.particles.len() as f64 * steps as f64;
        Ok(ThroughputRow {
            n_beads: b.sim.particles.len(),
            threads,
            steps,
            particle_steps_per_second: work / w,
            cpu_seconds: cpu,
            particle_steps_per_cpu_second: work / cpu,
            wall_seconds: w,
            wall_visit_fraction: (mill::sim::bodies(&b.sim).visits - v0) as f64 / work,
            phase_seconds: {
                let ph = mill::sim::phase_seconds(&b.sim.timing);
                [0, 1, 2, 3].map(|i| ph[i] - ph0[i])
            },
        })
    })
}

/// The fluid models of [`fluid_cost`].
pub const FLUID_MODELS: [&str; 3] = ["dry", "swirl", "lattice"];

/// One run of [`fluid_cost`].
#[derive(Debug, Clone, Serialize)]
pub struct FluidCostRow {
    /// `dry` (no fluid), `swirl` (imposed) or `lattice` (solved, two-way coupled).
    pub model: String,
    /// Repeat (0-based; the models alternate within a repeat).
    pub repeat: usize,
    /// Wall seconds of the run (build excluded).
    pub wall_seconds: f64,
    /// Wall seconds per simulated second.
    pub wall_seconds_per_simulated_s: f64,
    /// Seconds in the phases: neighbours, bead-bead, walls, integration + fluid (wall clock).
    pub phase_seconds: [f64; 4],
    /// Of the lattice's: bead forces, lattice steps, spreading the beads' reaction and volume
    /// and reading the flow (s).
    pub fluid_seconds: Option<[f64; 3]>,
    /// Bead-bead collisions per second.
    pub collisions_per_s: f64,
}

/// Checks what [`fluid_cost`] needs before any run: every model one of [`FLUID_MODELS`], and a
/// `[fluid]` table in `scene` (read from `path`) for the wet ones. Errors name the flag and the
/// value, or the file.
pub fn check_fluid_models(scene: &MillScene, path: &Path, models: &[String]) -> Result<()> {
    if let Some(m) = models.iter().find(|m| !FLUID_MODELS.contains(&m.as_str())) {
        return Err(Error::input(format!(
            "bench mill --fluids: unknown model {m:?} (one of {})",
            FLUID_MODELS.join(", ")
        )));
    }
    if scene.fluid.is_none() && models.iter().any(|m| m != "dry") {
        return Err(Error::input(format!(
            "bench mill --fluid-scene {}: no [fluid] table to run the wet models with",
            path.display()
        )));
    }
    Ok(())
}

/// Runs `scene` with each model of `models` ([`FLUID_MODELS`]; the scene's `[fluid]` table with
/// its `model` set, or without the table for `dry`), `repeats` times in turn, on the current
/// thread pool, outputs under `out`.
pub fn fluid_cost(
    scene: &MillScene,
    models: &[String],
    repeats: usize,
    out: &Path,
) -> Result<Vec<FluidCostRow>> {
    check_fluid_models(scene, &scene.origin, models)?;
    let fluid = scene.fluid.clone();
    let mut rows = Vec::new();
    for repeat in 0..repeats {
        for m in models {
            let mut s = scene.clone();
            s.fluid = match m.as_str() {
                "dry" => None,
                wet => fluid.clone().map(|mut f| {
                    f.model = if wet == "swirl" {
                        crate::mill::scene::FluidModel::Swirl
                    } else {
                        crate::mill::scene::FluidModel::Lattice
                    };
                    f
                }),
            };
            let summary = mill::run(&s, &out.join(m), &MillOptions::default())?;
            let simulated = summary.steps as f64 * summary.dt_s;
            rows.push(FluidCostRow {
                model: m.clone(),
                repeat,
                wall_seconds: summary.wall_seconds,
                wall_seconds_per_simulated_s: summary.wall_seconds / simulated,
                phase_seconds: summary.timing_s,
                fluid_seconds: summary.fluid.as_ref().map(|f| f.timing_s),
                collisions_per_s: summary.collisions_per_s,
            });
        }
    }
    Ok(rows)
}

/// The human table of [`fluid_cost`]: per model the fastest repeat, its phases, and its cost
/// against the fastest dry run.
pub fn fluid_table(rows: &[FluidCostRow]) -> String {
    let best = |m: &str| {
        rows.iter()
            .filter(|r| r.model == m)
            .min_by(|a, b| a.wall_seconds.total_cmp(&b.wall_seconds))
    };
    let dry = best("dry").map(|r| r.wall_seconds_per_simulated_s);
    let mut t = format!(
        "{:>8} {:>8} {:>10} {:>8} {:>34} {:>26}\n",
        "model",
        "wall s",
        "s per s",
        "x dry",
        "phases s (nbr, pairs, walls, int+fl)",
        "fluid s (beads, lattice, read)"
    );
    for m in FLUID_MODELS {
        let Some(r) = best(m) else { continue };
        let ph = r.phase_seconds;
        t += &format!(
            "{:>8} {:>8.2} {:>10.1} {:>8} {:>34} {:>26}\n",
            m,
            r.wall_seconds,
            r.wall_seconds_per_simulated_s,
            dry.map_or("-".into(), |d| format!(
                "{:.2}",
                r.wall_seconds_per_simulated_s / d
            )),
            format!("{:.2} {:.2} {:.2} {:.2}", ph[0], ph[1], ph[2], ph[3]),
            r.fluid_seconds.map_or("-".into(), |f| format!(
                "{:.2} {:.2} {:.2}",
                f[0], f[1], f[2]
            )),
        );
    }
    t
}

/// An analytic mill of the reference's proportions scaled to hold about `beads` beads of 2 mm
/// at filling 0.7 (the reference: 16 745 beads in D = 80 mm).
pub fn scaled_scene(beads: usize) -> Result<MillScene> {
    let k = (beads as f64 / 16745.0).cbrt();
    let text = format!(
        r#"
[time]
dt_s = 5e-6
spinup_s = 0.001
measure_s = 0.001
[stirrer]
tip_speed_m_s = 4.0
[geometry.analytic]
chamber_diameter_m = {}
chamber_length_m = {}
shaft_diameter_m = {}
disc_diameter_m = {}
disc_thickness_m = {}
disc_z_m = [{}, {}]
[beads]
filling_ratio = 0.7
diameter_m = 0.002
density_kg_m3 = 6000.0
[material]
youngs_pa = 1e8
poisson = 0.3
restitution = 0.5
friction = 0.3
"#,
        0.08 * k,
        0.04 * k,
        0.02 * k,
        0.064 * k,
        0.005 * k,
        0.0125 * k,
        0.0275 * k
    );
    MillScene::from_toml_str(&text, Path::new("."))
}

/// The human table of the speed rows.
pub fn table(rows: &[SpeedRow]) -> String {
    let mut t = format!(
        "{:>6} {:>7} {:>7} {:>11} {:>8} {:>10} {:>8} {:>9} {:>8} {:>10} {:>10} {:>11}\n",
        "v_t",
        "KS",
        "KS_5st",
        "coll/s",
        "d_coll",
        "KE/bead J",
        "d_KE",
        "torque",
        "d_torq",
        "mean SE J",
        "p99 SE J",
        "p-steps/s"
    );
    for r in rows {
        let s = &r.summary;
        let (ks, ks5, dc, dk, dt) = match &s.reference {
            Some(c) => (
                format!("{:.4}", c.ks_onset),
                format!("{:.4}", c.ks_sampled),
                format!("{:+.1}%", 100.0 * c.rel_collisions),
                format!("{:+.1}%", 100.0 * c.rel_kinetic_energy),
                format!("{:+.1}%", 100.0 * c.rel_torque),
            ),
            None => ("-".into(), "-".into(), "-".into(), "-".into(), "-".into()),
        };
        t += &format!(
            "{:>6} {:>7} {:>7} {:>11.4e} {:>8} {:>10.4e} {:>8} {:>9.4} {:>8} {:>10.3e} {:>10.3e} {:>11.3e}\n",
            r.tip_speed_m_s, ks, ks5, s.collisions_per_s, dc, s.mean_kinetic_energy_j, dk, s.stirrer_torque_nm, dt,
            s.stress_energy.mean_j, s.stress_energy.p99_j, s.particle_steps_per_second
        );
    }
    t
}
