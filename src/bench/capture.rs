//! `comminute bench capture`: convergence of the capture probability with the number of Monte
//! Carlo samples and with the time step (speed against error), the cost of a capture table,
//! the collapse of P_S on the particle Stokes number (SVG), and the sensitivity to the start
//! gap of the aggregates.

use crate::capture::{estimate_with, CaptureCase, CaptureEstimate, Settings};
use crate::error::{Error, Result};
use serde::Serialize;
use serde_json::json;
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `comminute bench capture`.
#[derive(Debug, clap::Args)]
pub struct CaptureBenchArgs {
    /// Parts to run: samples, step, table, collapse, start.
    #[arg(long, value_delimiter = ',', default_values_t = vec!["samples".to_string(), "step".into(), "table".into(), "collapse".into(), "start".into()])]
    pub parts: Vec<String>,
    /// Particle density of the benchmark case (kg/m^3): 1e4 puts the default case at
    /// St = 0.2, in the rise of P_S.
    #[arg(long, default_value_t = 1e4)]
    pub particle_density: f64,
    /// Sample counts of the sample study.
    #[arg(long, value_delimiter = ',', default_values_t = vec![250usize, 500, 1000, 2000, 4000, 8000, 16000])]
    pub sample_counts: Vec<usize>,
    /// Seeds per sample count (the spread of P_S over seeds is the measured error).
    #[arg(long, default_value_t = 8)]
    pub seeds: u64,
    /// Time steps (fraction of the gap closing time) of the step study; the smallest is the
    /// reference.
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.4, 0.2, 0.1, 0.05, 0.025, 0.0125, 0.003125])]
    pub time_steps: Vec<f64>,
    /// Samples of the step, collapse and start studies.
    #[arg(long, default_value_t = 4000)]
    pub samples: usize,
    /// Samples per case of the table timing.
    #[arg(long, default_value_t = 2000)]
    pub table_samples: usize,
    /// P_S vs Stokes number plot of the collapse study (SVG).
    #[arg(long, default_value = "out/bench/capture_collapse.svg")]
    pub plot: PathBuf,
}

/// One row of a convergence study.
#[derive(Debug, Clone, Serialize)]
pub struct Row {
    /// Samples.
    pub samples: usize,
    /// Time step.
    pub time_step: f64,
    /// Mean P_S (over seeds for the sample study).
    pub p_s: f64,
    /// Measured error: standard deviation over seeds (samples) or |P_S - reference| (step).
    pub error: f64,
    /// Mean half-width of the 95 % interval.
    pub ci_half_width: f64,
    /// Wall time per estimate (s).
    pub wall_s: f64,
    /// Step study: mean closest approach of the trajectories and its error against the finest
    /// step (a smooth measure; P_S itself is a count that flips only samples at the boundary).
    pub closest_approach: Option<[f64; 2]>,
}

fn half(e: &CaptureEstimate) -> f64 {
    0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0])
}

/// Runs the benchmark; prints tables on stderr and returns the JSON document.
pub fn run(args: &CaptureBenchArgs, out: &crate::output::Output) -> Result<serde_json::Value> {
    let base = CaptureCase {
        particle_density_kg_m3: args.particle_density,
        ..CaptureCase::default()
    };
    base.validate()?;
    // Warm the RPY cache so that it is not timed.
    let _ = base.particle()?;
    let set = Settings::default();
    let mut doc = serde_json::Map::new();
    doc.insert("bench".into(), "capture".into());
    doc.insert("threads".into(), rayon::current_num_threads().into());
    doc.insert("stokes_number".into(), base.stokes_number().into());
    for part in &args.parts {
        let mut t = String::new();
        match part.as_str() {
            "samples" => {
                let mut rows = Vec::new();
                let _ = writeln!(t, "P_S vs samples (St {:.3}, {} seeds, time step {}):\n  samples  mean P_S  sd over seeds  mean CI half  wall s/estimate", base.stokes_number(), args.seeds, set.time_step);
                for &n in &args.sample_counts {
                    let t0 = Instant::now();
                    let es: Vec<CaptureEstimate> = (0..args.seeds)
                        .map(|s| estimate_with(&base, n, 1000 + s, &set))
                        .collect::<Result<_>>()?;
                    let wall = t0.elapsed().as_secs_f64() / args.seeds as f64;
                    let m = es.iter().map(|e| e.p_s).sum::<f64>() / es.len() as f64;
                    let sd = (es.iter().map(|e| (e.p_s - m).powi(2)).sum::<f64>()
                        / (es.len() as f64 - 1.0).max(1.0))
                    .sqrt();
                    let h = es.iter().map(half).sum::<f64>() / es.len() as f64;
                    let _ = writeln!(t, "  {n:>7}  {m:>8.4}  {sd:>13.4}  {h:>12.4}  {wall:>10.4}");
                    rows.push(Row {
                        samples: n,
                        time_step: set.time_step,
                        p_s: m,
                        error: sd,
                        ci_half_width: h,
                        wall_s: wall,
                        closest_approach: None,
                    });
                }
                doc.insert(
                    "samples".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "step" => {
                let mut steps = args.time_steps.clone();
                steps.sort_by(|a, b| b.total_cmp(a));
                let fine = *steps
                    .last()
                    .ok_or_else(|| Error::input("--time-steps: empty"))?;
                let reference = estimate_with(
                    &base,
                    args.samples,
                    1,
                    &Settings {
                        time_step: fine,
                        ..set
                    },
                )?;
                let _ = writeln!(t, "P_S vs time step ({} samples, same seed: the difference to the finest step {fine} is the discretisation error):\n  step      steps  P_S      |error|   closest   |error|      wall s", args.samples);
                let mut rows = Vec::new();
                for &dt in &steps {
                    let t0 = Instant::now();
                    let e = estimate_with(
                        &base,
                        args.samples,
                        1,
                        &Settings {
                            time_step: dt,
                            ..set
                        },
                    )?;
                    let wall = t0.elapsed().as_secs_f64();
                    let err = (e.p_s - reference.p_s).abs();
                    let ca_err = (e.closest_approach_mean - reference.closest_approach_mean).abs();
                    let _ = writeln!(
                        t,
                        "  {dt:<8}  {:>5}  {:.4}  {err:.5}   {:.6}  {ca_err:.2e}     {wall:.4}",
                        e.steps, e.p_s, e.closest_approach_mean
                    );
                    rows.push(Row {
                        samples: args.samples,
                        time_step: dt,
                        p_s: e.p_s,
                        error: err,
                        ci_half_width: half(&e),
                        wall_s: wall,
                        closest_approach: Some([e.closest_approach_mean, ca_err]),
                    });
                }
                doc.insert(
                    "time_step".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "table" => {
                // A table of 5 velocities x 4 sizes x 2 viscosities x 2 Df = 80 cases.
                let sweep = crate::capture::Sweep {
                    velocities_m_s: vec![0.1, 0.3, 1.0, 3.0, 10.0],
                    sizes_m: vec![1e-6, 3e-6, 1e-5, 3e-5],
                    viscosities_pa_s: vec![1e-3, 1e-2],
                    dfs: vec![1.8, 2.5],
                    ..Default::default()
                };
                let cases = sweep.cases(&base);
                let t0 = Instant::now();
                for c in &cases {
                    let _ = c.particle()?;
                }
                let rpy = t0.elapsed().as_secs_f64();
                let t1 = Instant::now();
                let rows = crate::capture::sweep(
                    &cases,
                    &crate::capture::Sampling::Fixed(args.table_samples),
                    1,
                    &set,
                    &|| {},
                )?;
                let wall = t1.elapsed().as_secs_f64();
                let _ = writeln!(
                    t,
                    "capture table: {} cases x {} samples: {wall:.2} s on {} threads ({:.1} ms per case), plus {rpy:.2} s for the RPY drag of the distinct aggregates",
                    rows.len(),
                    args.table_samples,
                    rayon::current_num_threads(),
                    1e3 * wall / rows.len() as f64
                );
                doc.insert(
                    "table".into(),
                    json!({ "cases": rows.len(), "samples": args.table_samples, "wall_s": wall, "rpy_s": rpy }),
                );
            }
            "collapse" => {
                // One-parameter sweeps through the Stokes number from the base case.
                let mk = |f: &dyn Fn(f64) -> CaptureCase,
                          vals: &[f64]|
                 -> Result<Vec<crate::capture::TableRow>> {
                    let cases: Vec<CaptureCase> = vals.iter().map(|&v| f(v)).collect();
                    crate::capture::sweep(
                        &cases,
                        &crate::capture::Sampling::Fixed(args.samples),
                        1,
                        &set,
                        &|| {},
                    )
                };
                let groups = vec![
                    (
                        "velocity 0.03-30 m/s".to_string(),
                        mk(
                            &|v| CaptureCase {
                                velocity_m_s: v,
                                ..base.clone()
                            },
                            &[0.03, 0.1, 0.3, 1.0, 3.0, 10.0, 30.0],
                        )?,
                    ),
                    (
                        "particle density 250-1e6 kg/m3".to_string(),
                        mk(
                            &|v| CaptureCase {
                                particle_density_kg_m3: v,
                                ..base.clone()
                            },
                            &[250.0, 1e3, 3e3, 1e4, 3e4, 1e5, 3e5, 1e6],
                        )?,
                    ),
                    (
                        "size 1-40 um".to_string(),
                        mk(
                            &|v| CaptureCase {
                                size_m: v,
                                ..base.clone()
                            },
                            &[1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 4e-5],
                        )?,
                    ),
                    (
                        "viscosity 0.1-100 mPa s".to_string(),
                        mk(
                            &|v| CaptureCase {
                                viscosity_pa_s: v,
                                ..base.clone()
                            },
                            &[1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 1e-1],
                        )?,
                    ),
                    (
                        "Df 1.8, velocity".to_string(),
                        mk(
                            &|v| CaptureCase {
                                velocity_m_s: v,
                                df: 1.8,
                                ..base.clone()
                            },
                            &[0.1, 0.3, 1.0, 3.0, 10.0, 30.0],
                        )?,
                    ),
                ];
                let _ = writeln!(t, "collapse of P_S on the particle Stokes number ({} samples):\n  sweep                            St        P_S     CI95             bead St", args.samples);
                let mut js = Vec::new();
                for (label, rows) in &groups {
                    for r in rows {
                        let e = &r.estimate;
                        let _ = writeln!(
                            t,
                            "  {label:<32} {:<9.3e} {:.4}  [{:.4}, {:.4}]  {:.3e}",
                            e.stokes_number,
                            e.p_s,
                            e.p_s_ci95[0],
                            e.p_s_ci95[1],
                            e.bead_stokes_number
                        );
                        js.push(json!({ "sweep": label, "stokes_number": e.stokes_number, "p_s": e.p_s, "p_s_ci95": e.p_s_ci95, "bead_stokes_number": e.bead_stokes_number, "reaches_size": e.reaches_size }));
                    }
                }
                let refs: Vec<(String, Vec<&crate::capture::TableRow>)> = groups
                    .iter()
                    .map(|(l, rows)| (l.clone(), rows.iter().collect()))
                    .collect();
                let svg = crate::capture::table::plot_svg(
                    "P_S vs particle Stokes number: one-parameter sweeps from the default case",
                    &refs,
                )?;
                if let Some(dir) = args.plot.parent().filter(|d| !d.as_os_str().is_empty()) {
                    std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir, e))?;
                }
                crate::io::write_atomic(&args.plot, svg.as_bytes())?;
                let _ = writeln!(t, "  plot: {}", args.plot.display());
                doc.insert(
                    "collapse".into(),
                    json!({ "rows": js, "plot": args.plot.display().to_string() }),
                );
            }
            "start" => {
                let _ = writeln!(t, "start gap of the aggregates (x = 1 is the V_act convention; larger: uniform at an earlier gap, bulk-normalised) ({} samples):\n  St         start/x  P_S     CI95", args.samples);
                let mut js = Vec::new();
                for rho in [0.1, 2500.0, 1e4, 1e5, 1e9] {
                    for sg in [1.0, 1.5, 3.0, 10.0] {
                        let c = CaptureCase {
                            particle_density_kg_m3: rho,
                            ..base.clone()
                        };
                        let e = estimate_with(
                            &c,
                            args.samples,
                            1,
                            &Settings {
                                start_gap_over_size: sg,
                                ..set
                            },
                        )?;
                        let _ = writeln!(
                            t,
                            "  {:<9.3e}  {sg:<7}  {:.4}  [{:.4}, {:.4}]",
                            e.stokes_number, e.p_s, e.p_s_ci95[0], e.p_s_ci95[1]
                        );
                        js.push(json!({ "stokes_number": e.stokes_number, "start_gap_over_size": sg, "p_s": e.p_s, "p_s_ci95": e.p_s_ci95 }));
                    }
                }
                doc.insert("start_gap".into(), json!(js));
            }
            other => {
                return Err(Error::input(format!(
                    "--parts {other}: unknown part (samples, step, table, collapse, start)"
                )))
            }
        }
        out.say(t);
    }
    Ok(serde_json::Value::Object(doc))
}
