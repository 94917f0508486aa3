//! `comminute bench <what>`: speed-vs-error benchmarks.

use crate::error::Result;
use crate::output::Output;
use clap::{Args, Subcommand};
use serde_json::json;

/// Arguments of `comminute bench`.
#[derive(Debug, Args)]
pub struct BenchArgs {
    /// Which benchmark.
    #[command(subcommand)]
    pub what: BenchKind,
}

/// The benchmarks.
#[derive(Debug, Subcommand)]
pub enum BenchKind {
    /// Aggregate generation: time per aggregate vs N, one thread and all threads.
    Aggregates {
        /// Fractal dimension.
        #[arg(long, default_value_t = 1.8)]
        df: f64,
        /// Fractal prefactor.
        #[arg(long, default_value_t = 1.3)]
        kf: f64,
        /// Sizes to time.
        #[arg(long, value_delimiter = ',', default_values_t = vec![128usize, 1024, 16384])]
        sizes: Vec<usize>,
        /// Aggregates per size (the largest size uses at least 2).
        #[arg(long, default_value_t = 8)]
        count: usize,
        /// Seed.
        #[arg(long, default_value_t = 1)]
        seed: u64,
    },
    /// DEM: the LIGGGHTS plate case run in full, outcome and speed beside LIGGGHTS's.
    Dem {
        /// Reference case folder (params.json, atoms.in, results.json).
        #[arg(long, default_value = "data/reference/liggghts/c3_compact_plates")]
        case: std::path::PathBuf,
        /// Steps to run (default: the reference's).
        #[arg(long)]
        steps: Option<u64>,
        /// Extra runs with the primaries perturbed by up to 1e-9 m.
        #[arg(long, default_value_t = 0)]
        perturbed: usize,
        /// Steps of the speed runs on one and two threads (default: `--steps`, else the
        /// reference's full run, the steps LIGGGHTS's figure is over; 0: none).
        #[arg(long)]
        speed_steps: Option<u64>,
    },
    /// DEM throughput: FCC blocks of bonded spheres hitting a plane (LIGGGHTS case d), one
    /// thread and all threads, beside LIGGGHTS's serial figure from its log.
    DemFcc {
        /// Unit cells per edge of each block (4 n^3 spheres).
        #[arg(long, value_delimiter = ',', default_values_t = vec![5usize, 8, 12])]
        cells: Vec<usize>,
        /// Steps timed per block.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Timed runs per block and thread count (the best is reported).
        #[arg(long, default_value_t = 1)]
        repeats: usize,
        /// Folder with the LIGGGHTS logs (log.fccN).
        #[arg(
            long,
            default_value = "data/reference/liggghts/d_throughput_fcc_impact"
        )]
        reference: std::path::PathBuf,
    },
    /// Population balance: a 200-class grinding run (time, steps, error vs a fine reference),
    /// error vs integrator tolerance, and error vs cost for the grid ratio and both schemes.
    Pbe {
        /// Classes of the grinding run.
        #[arg(long, default_value_t = 200)]
        classes: usize,
        /// Timed repeats (the best is reported).
        #[arg(long, default_value_t = 5)]
        repeats: usize,
    },
    /// Mill: the LIGGGHTS disc-mill case at several tip speeds (KS distance of the stress-energy
    /// distribution, collision rate, kinetic energy, torque vs the reference), throughput at 1
    /// and 2 threads, and cost vs bead count on scaled analytic mills.
    Mill {
        /// Scene of the reference case.
        #[arg(long, default_value = "data/scenes/liggghts_disc_mill.toml")]
        scene: std::path::PathBuf,
        /// Tip speeds for full runs (m/s); `--speeds` without a value = none.
        #[arg(long, value_delimiter = ',', num_args = 0.., default_values_t = vec![4.0, 6.0, 5.0])]
        speeds: Vec<f64>,
        /// Folder for the full runs' outputs.
        #[arg(long, default_value = "out/bench_mill")]
        out: std::path::PathBuf,
        /// Steps timed for the throughput rows.
        #[arg(long, default_value_t = 2000)]
        steps: u64,
        /// Thread counts of the throughput rows.
        #[arg(long, value_delimiter = ',', default_values_t = vec![1usize, 2])]
        threads: Vec<usize>,
        /// Bead counts of the scaling rows (analytic mills of the reference's proportions);
        /// `--scale` without a value = none.
        #[arg(long, alias = "scaling", value_delimiter = ',', num_args = 0.., default_values_t = vec![16745usize, 100000])]
        scale: Vec<usize>,
        /// Fluid models timed on `--fluid-scene`, in turn (dry, swirl, lattice); `--fluids`
        /// without a value = none.
        #[arg(long, value_delimiter = ',', num_args = 0.., default_values_t = vec!["dry".to_string(), "swirl".to_string(), "lattice".to_string()])]
        fluids: Vec<String>,
        /// Mill scene of the fluid models' runs (its `[fluid]` table with each model).
        #[arg(long, default_value = "data/scenes/default_mill.toml")]
        fluid_scene: std::path::PathBuf,
        /// Repeats of the fluid models' runs (the fastest of each is compared).
        #[arg(long, default_value_t = 3)]
        fluid_repeats: usize,
    },
    /// Resolved drag: sphere-array error vs resolution, single sphere + Hasimoto, doublets,
    /// and MLUPS against the measured memory bandwidth (roofline).
    Drag(Box<crate::bench::drag::DragBenchArgs>),
    /// Capture probability: P_S vs Monte Carlo samples and vs time step (speed vs error),
    /// the cost of a capture table, the collapse on the particle Stokes number (SVG).
    Capture(Box<crate::bench::capture::CaptureBenchArgs>),
}

/// Runs `comminute bench`.
#[allow(clippy::too_many_lines)]
pub fn run(args: BenchArgs, out: Output) -> Result<()> {
    match args.what {
        BenchKind::Aggregates {
            df,
            kf,
            sizes,
            count,
            seed,
        } => {
            if count == 0 {
                return Err(crate::Error::input(
                    "--count 0: need at least one aggregate",
                ));
            }
            let rows = crate::bench::aggregates::run(df, kf, &sizes, count, seed)?;
            out.say(format!(
                "aggregate generation, Df {df}, kf {kf} (seed {seed}):\n{}",
                crate::bench::aggregates::table(&rows)
            ));
            out.summary(&json!({ "bench": "aggregates", "df": df, "kf": kf, "rows": rows }))
        }
        BenchKind::Mill {
            scene,
            speeds,
            out: dir,
            steps,
            threads,
            scale,
            fluids,
            fluid_scene,
            fluid_repeats,
        } => {
            let sc = crate::mill::MillScene::from_toml_file(&scene)?;
            let fluid_sc = if fluids.is_empty() {
                None
            } else {
                let fs = crate::mill::MillScene::from_toml_file(&fluid_scene)?;
                crate::bench::mill::check_fluid_models(&fs, &fluid_scene, &fluids)?;
                Some(fs)
            };
            let mut rows = Vec::new();
            for &v in &speeds {
                rows.push(crate::bench::mill::run_speed(&sc, v, &dir, !out.quiet)?);
                out.say(crate::bench::mill::table(&rows));
            }
            let mut tp = Vec::new();
            for &t in &threads {
                tp.push(crate::bench::mill::throughput(&sc, steps, t)?);
            }
            let mut sr = Vec::new();
            for &n in &scale {
                let s = crate::bench::mill::scaled_scene(n)?;
                for &t in &threads {
                    sr.push(crate::bench::mill::throughput(&s, steps.min(500), t)?);
                }
            }
            let mut t = String::from(
                "throughput (reference case, then scaled analytic mills):
",
            );
            for r in tp.iter().chain(&sr) {
                t += &format!(
                    "  {:>7} beads {:>2} threads {:>6} steps: {:.3e} particle-steps/s wall, \
                     {:.3e} per CPU second ({:.1} s CPU, {:.1} s wall, {:.0} ns CPU per \
                     bead-step); phases (s) neighbours \
                     {:.2} pairs {:.2} walls {:.2} integration {:.2}; beads at a mesh {:.1} %\n",
                    r.n_beads,
                    r.threads,
                    r.steps,
                    r.particle_steps_per_second,
                    r.particle_steps_per_cpu_second,
                    r.cpu_seconds,
                    r.wall_seconds,
                    1e9 / r.particle_steps_per_cpu_second,
                    r.phase_seconds[0],
                    r.phase_seconds[1],
                    r.phase_seconds[2],
                    r.phase_seconds[3],
                    100.0 * r.wall_visit_fraction
                );
            }
            out.say(t);
            let mut fc = Vec::new();
            if let Some(fs) = &fluid_sc {
                let t = threads.iter().copied().max().unwrap_or(1);
                let pool = rayon::ThreadPoolBuilder::new()
                    .num_threads(t)
                    .build()
                    .map_err(|e| crate::Error::Internal(format!("thread pool: {e}")))?;
                fc = pool.install(|| {
                    crate::bench::mill::fluid_cost(fs, &fluids, fluid_repeats, &dir.join("fluids"))
                })?;
                out.say(format!(
                    "fluid models on {} ({t} threads, fastest of {fluid_repeats}):\n{}",
                    fluid_scene.display(),
                    crate::bench::mill::fluid_table(&fc)
                ));
            }
            out.summary(&json!({
                "bench": "mill", "speeds": rows, "throughput": tp, "scaling": sr, "fluids": fc
            }))
        }
        BenchKind::Dem {
            case,
            steps,
            perturbed,
            speed_steps,
        } => {
            let results_path = case.join("results.json");
            let reference: serde_json::Value = std::fs::read_to_string(&results_path)
                .map_err(|e| crate::Error::io(&results_path, e))
                .and_then(|t| {
                    serde_json::from_str(&t).map_err(|e| {
                        crate::Error::input(format!("{}: {e}", results_path.display()))
                    })
                })?;
            let total =
                steps.or_else(|| reference["steps"].as_u64()).unwrap_or(0) * (perturbed as u64 + 1);
            let pb = out.progress(total, "dem steps");
            let runs = crate::bench::dem::run_plates(&case, steps, perturbed, &pb)?;
            pb.finish_and_clear();
            let mut table = format!(
                "{:>12} {:>7} {:>9} {:>9} {:>11} {:>10} {:>12}\n",
                "perturb m", "broken", "fragments", "peak N", "1st break", "wall s", "p-steps/s"
            );
            for r in &runs {
                table += &format!(
                    "{:>12.1e} {:>7} {:>9} {:>9.4} {:>11} {:>10.2} {:>12.3e}\n",
                    r.perturbation_m,
                    r.bonds_broken,
                    r.fragments,
                    r.peak_force_n,
                    r.first_break_step
                        .map(|s| s.to_string())
                        .unwrap_or_default(),
                    r.wall_s,
                    r.particle_steps_per_s
                );
            }
            let t = &runs[0].timing;
            let sum = t.neighbor_s + t.pair_s + t.wall_s + t.bond_s + t.integrate_s;
            table += &format!(
                "LIGGGHTS: broken {}, fragments {}, peak {} N, {} particle-steps/s\n\
                 time breakdown (first run): neighbour {:.0} %, pair {:.0} %, wall {:.0} %, bond {:.0} %, integrate {:.0} %\n",
                reference["broken_total"],
                reference["fragments_final"],
                reference["peak_force_top_N"],
                reference["particle_steps_per_s"],
                100.0 * t.neighbor_s / sum,
                100.0 * t.pair_s / sum,
                100.0 * t.wall_s / sum,
                100.0 * t.bond_s / sum,
                100.0 * t.integrate_s / sum
            );
            // Over the same steps as LIGGGHTS's figure (the bonds of c3 all hold for its first
            // 71 000 steps, the costliest part), unless asked otherwise.
            let speed_steps = speed_steps
                .or(steps)
                .or_else(|| reference["steps"].as_u64())
                .unwrap_or(0);
            let speeds = if speed_steps > 0 {
                crate::bench::dem::plates_speed(&case, speed_steps, &[1, 2])?
            } else {
                Vec::new()
            };
            let lig = reference["particle_steps_per_s"].as_f64();
            for s in &speeds {
                table += &format!(
                    "speed, {} thread(s), {} steps: {:.3e} particle-steps/s ({:.3e} per CPU second){}\n",
                    s.threads,
                    s.steps,
                    s.particle_steps_per_s,
                    s.particle_steps_per_cpu_s,
                    lig.map(|l| format!(", {:.2}x LIGGGHTS's {l:.3e}", s.particle_steps_per_s / l))
                        .unwrap_or_default()
                );
            }
            out.say(format!("DEM plate case {}:\n{table}", case.display()));
            out.summary(&json!({ "bench": "dem", "case": case.display().to_string(), "runs": runs, "speeds": speeds, "liggghts": reference }))
        }
        BenchKind::DemFcc {
            cells,
            steps,
            repeats,
            reference,
        } => {
            let threads = rayon::current_num_threads();
            let runs = crate::bench::dem::run_fcc(&cells, steps, threads, repeats, &reference)?;
            let mut t = format!(
                "{:>6} {:>8} {:>8} {:>14} {:>14} {:>14} {:>14} {:>10} {:>11}\n",
                "cells",
                "spheres",
                "bonds",
                "1 thread",
                "1thr per CPU s",
                format!("{threads} threads"),
                "LIGGGHTS",
                "ratio 1thr",
                "ratio CPU s"
            );
            for r in &runs {
                let per_cpu = r
                    .speeds
                    .iter()
                    .filter(|s| s.threads == 1)
                    .map(|s| s.particle_steps_per_cpu_s)
                    .fold(0.0, f64::max);
                t += &format!(
                    "{:>6} {:>8} {:>8} {:>14.3e} {:>14.3e} {:>14.3e} {:>14} {:>10} {:>11}\n",
                    r.cells,
                    r.spheres,
                    r.bonds,
                    r.one_thread,
                    per_cpu,
                    r.all_threads,
                    r.liggghts
                        .map(|x| format!("{x:.3e}"))
                        .unwrap_or_else(|| "-".into()),
                    r.liggghts
                        .map(|x| format!("{:.2}", r.one_thread / x))
                        .unwrap_or_else(|| "-".into()),
                    r.liggghts
                        .map(|x| format!("{:.2}", per_cpu / x))
                        .unwrap_or_else(|| "-".into())
                );
            }
            for r in &runs {
                if let Some(s) = r.speeds.iter().find(|s| s.threads == 1) {
                    let [nb, pa, wa, bo, it] = s.shares();
                    t += &format!(
                        "{:>6} cells, 1 thread: neighbour {nb:.0} %, pair {pa:.0} %, wall {wa:.0} %, bond {bo:.0} %, integrate {it:.0} %\n",
                        r.cells
                    );
                }
            }
            out.say(format!(
                "DEM throughput, particle-steps per second ({steps} steps each, best of {repeats}; \
                 per CPU s = per CPU second of the process, steadier on a shared machine):\n{t}"
            ));
            out.summary(&json!({ "bench": "dem-fcc", "runs": runs }))
        }
        BenchKind::Pbe { classes, repeats } => {
            let b = crate::bench::pbe::run(classes, repeats)?;
            out.say(crate::bench::pbe::table(&b));
            out.summary(&json!({ "bench": "pbe", "results": b }))
        }
        BenchKind::Drag(a) => crate::bench::drag::run(*a, out),
        BenchKind::Capture(a) => {
            let doc = crate::bench::capture::run(&a, &out)?;
            out.summary(&doc)
        }
    }
}
