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
    /// Parts to run: samples, step, table, collapse, oblique, start.
    #[arg(long, value_delimiter = ',', default_values_t = vec!["samples".to_string(), "step".into(), "table".into(), "collapse".into(), "oblique".into(), "start".into()])]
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
    /// Relative half-width of the 95 % interval of each node of the collapse study.
    #[arg(long, default_value_t = 0.05)]
    pub precision: f64,
    /// Samples per case of the table timing.
    #[arg(long, default_value_t = 2000)]
    pub table_samples: usize,
    /// Capture table of the interpolation part (a tables directory).
    #[arg(long, default_value = "data/tables/default")]
    pub table: PathBuf,
    /// Cell centres of the table sampled by the interpolation part.
    #[arg(long, default_value_t = 48)]
    pub cells: usize,
    /// P_S vs the sliding ratio plot of the oblique study (SVG); the impact-angle plot goes
    /// beside it (`_angle` added to the name).
    #[arg(long, default_value = "out/bench/capture_sliding.svg")]
    pub sliding_plot: PathBuf,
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
                let (t2, js) = collapse(&base, &set, args)?;
                t += &t2;
                doc.insert("collapse".into(), js);
            }
            "interpolation" => {
                let (t2, js) = interpolation(&set, args)?;
                t += &t2;
                doc.insert("interpolation".into(), js);
            }
            "oblique" => {
                let (t2, js) = oblique(&base, &set, args)?;
                t += &t2;
                doc.insert("oblique".into(), js);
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
                    "--parts {other}: unknown part (samples, step, table, collapse, oblique, interpolation, start)"
                )))
            }
        }
        out.say(t);
    }
    Ok(serde_json::Value::Object(doc))
}

/// One-parameter sweeps through the particle Stokes number from the base case, each node
/// sampled to `--precision`: particle density (only St changes: the master curve), velocity,
/// size and viscosity (St with the bead Stokes number or x/R). Each node off the master curve
/// is compared with the master interpolated linearly in log St, in units of the combined
/// standard error (half-widths over 1.96, the master's interpolation error not counted).
fn collapse(
    base: &CaptureCase,
    set: &Settings,
    args: &CaptureBenchArgs,
) -> Result<(String, serde_json::Value)> {
    let sampling = to_precision(args.precision);
    // The master curve and the other sweeps take different seeds, so that their errors are
    // independent and the z-scores below are what the sampling error allows.
    let mk_seeded = |f: &dyn Fn(f64) -> CaptureCase, vals: &[f64], seed: u64| {
        let cases: Vec<CaptureCase> = vals.iter().map(|&v| f(v)).collect();
        crate::capture::sweep(&cases, &sampling, seed, set, &|| {})
    };
    let mk = |f: &dyn Fn(f64) -> CaptureCase, vals: &[f64]| mk_seeded(f, vals, 2);
    let decades = |lo: f64, hi: f64, per: usize| -> Vec<f64> {
        let n = ((hi / lo).log10() * per as f64).round() as usize;
        (0..=n)
            .map(|i| lo * (hi / lo).powf(i as f64 / n as f64))
            .collect()
    };
    let t0 = Instant::now();
    // Density 5 - 5e6 kg/m3 takes the base case (St 0.2 at 1e4) from 1e-4 to 1e2.
    let master = mk_seeded(
        &|v| CaptureCase {
            particle_density_kg_m3: v,
            ..base.clone()
        },
        &decades(5.0, 5e6, 3),
        1,
    )?;
    let groups = [
        (
            "velocity 0.01-30 m/s".to_string(),
            mk(
                &|v| CaptureCase {
                    velocity_m_s: v,
                    ..base.clone()
                },
                &decades(0.01, 30.0, 2),
            )?,
        ),
        (
            "size 1-80 um".to_string(),
            mk(
                &|v| CaptureCase {
                    size_m: v,
                    ..base.clone()
                },
                &[1e-6, 2e-6, 5e-6, 1e-5, 2e-5, 4e-5, 8e-5],
            )?,
        ),
        (
            "viscosity 0.1-100 mPa s".to_string(),
            mk(
                &|v| CaptureCase {
                    viscosity_pa_s: v,
                    ..base.clone()
                },
                &decades(1e-4, 1e-1, 2),
            )?,
        ),
        (
            "Df 1.8, density".to_string(),
            mk(
                &|v| CaptureCase {
                    particle_density_kg_m3: v,
                    df: 1.8,
                    ..base.clone()
                },
                &decades(10.0, 1e6, 1),
            )?,
        ),
    ];
    let wall = t0.elapsed().as_secs_f64();
    let sd = |e: &CaptureEstimate| half(e) / 1.959_963_984_540_054;
    let mpts: Vec<(f64, f64, f64)> = master
        .iter()
        .map(|r| {
            (
                r.estimate.stokes_number.ln(),
                r.estimate.p_s,
                sd(&r.estimate),
            )
        })
        .collect();
    let on_master = |st: f64| -> Option<(f64, f64)> {
        let l = st.ln();
        mpts.windows(2)
            .find(|w| w[0].0 <= l && l <= w[1].0)
            .map(|w| {
                let f = (l - w[0].0) / (w[1].0 - w[0].0);
                (
                    w[0].1 + f * (w[1].1 - w[0].1),
                    ((1.0 - f) * w[0].2).hypot(f * w[1].2),
                )
            })
    };
    let mut t = String::new();
    let _ = writeln!(
        t,
        "P_S against the particle Stokes number, every node to +-{:.0} % (95 %), {wall:.1} s:\n  \
         sweep                      St         P_S     CI95               samples  bead St    z vs density",
        100.0 * args.precision
    );
    let mut js = Vec::new();
    let mut worst = Vec::new();
    let all = std::iter::once(("density 5-5e6 kg/m3 (master)".to_string(), &master))
        .chain(groups.iter().map(|(l, r)| (l.clone(), r)));
    for (label, rows) in all {
        let (mut zmax, mut rel_max): (f64, f64) = (0.0, 0.0);
        let mut within = (0usize, 0usize);
        for r in rows.iter() {
            let e = &r.estimate;
            let m = if label.ends_with("(master)") || !e.reaches_size {
                None
            } else {
                on_master(e.stokes_number)
            };
            let z = m.map(|(m, sm)| (e.p_s - m) / sd(e).hypot(sm));
            if let Some((m, _)) = m {
                rel_max = rel_max.max((e.p_s / m - 1.0).abs());
            }
            if let Some(z) = z {
                zmax = zmax.max(z.abs());
                within.1 += 1;
                within.0 += usize::from(z.abs() <= 2.0);
            }
            let _ = writeln!(
                t,
                "  {label:<26} {:<10.3e} {:.4}  [{:.4}, {:.4}]  {:>8}  {:<9.3e}  {}",
                e.stokes_number,
                e.p_s,
                e.p_s_ci95[0],
                e.p_s_ci95[1],
                e.samples,
                e.bead_stokes_number,
                z.map_or("-".to_string(), |z| format!("{z:+.2}"))
            );
            js.push(json!({ "sweep": label, "stokes_number": e.stokes_number, "p_s": e.p_s,
                "p_s_ci95": e.p_s_ci95, "samples": e.samples, "bead_stokes_number": e.bead_stokes_number,
                "reaches_size": e.reaches_size, "z_vs_master": z }));
        }
        if within.1 > 0 {
            worst.push(
                json!({ "sweep": label, "max_abs_z": zmax, "max_relative_deviation": rel_max,
                "within_2_sigma": within.0, "compared": within.1 }),
            );
        }
    }
    let refs: Vec<(String, Vec<&crate::capture::TableRow>)> = std::iter::once((
        "particle density (master)".to_string(),
        master.iter().collect(),
    ))
    .chain(
        groups
            .iter()
            .map(|(l, rows)| (l.clone(), rows.iter().collect())),
    )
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
    Ok((
        t,
        json!({ "rows": js, "collapse": worst, "precision": args.precision, "wall_s": wall,
            "plot": args.plot.display().to_string() }),
    ))
}

/// Stratified sampling to a relative half-width `rel` of the 95 % interval.
fn to_precision(rel: f64) -> crate::capture::Sampling {
    crate::capture::Sampling::Precision(crate::capture::Precision {
        relative_half_width: rel,
        ..Default::default()
    })
}

fn write_svg(path: &std::path::Path, svg: &str) -> Result<()> {
    if let Some(dir) = path.parent().filter(|d| !d.as_os_str().is_empty()) {
        std::fs::create_dir_all(dir).map_err(|e| crate::Error::io(dir, e))?;
    }
    crate::io::write_atomic(path, svg.as_bytes())
}

/// Oblique and spinning collisions at three particle Stokes numbers of the base case (particle
/// density 2.5e3, 1e4, 1e5 kg/m^3), every node sampled to `--precision`:
/// - P_S against the sliding ratio `s = U/v_n` (surface sliding speed over the normal speed) at
///   the base normal speed, the sliding made three ways: an eccentric approach (`e = s/sqrt(1 +
///   s^2)`, speed `v_n sqrt(1 + s^2)`), both beads spinning about an axis normal to the line of
///   centres (`omega = s v_n/(2R)`), and both spinning about the line of centres (swirl,
///   `omega R = s v_n`);
/// - P_S against the impact angle `asin(e)` at the base relative speed (the normal speed falls
///   as `cos`).
fn oblique(
    base: &CaptureCase,
    set: &Settings,
    args: &CaptureBenchArgs,
) -> Result<(String, serde_json::Value)> {
    use crate::capture::SpinAxis;
    let sampling = to_precision(args.precision);
    let big_r = 0.5 * base.bead_diameter_m;
    let vn = base.normal_velocity_m_s();
    let ratios = [0.0, 0.25, 0.5, 1.0, 2.0, 4.0, 8.0];
    let angles_deg = [0.0, 15.0, 30.0, 45.0, 60.0, 75.0];
    let t0 = Instant::now();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "oblique and spinning collisions, every node to +-{:.0} % (95 %):\n  \
         St        made by             s = U/v_n  angle deg  P_S     CI95",
        100.0 * args.precision
    );
    let (mut by_ratio, mut by_angle, mut js) = (Vec::new(), Vec::new(), Vec::new());
    for rho in [2.5e3, 1e4, 1e5] {
        let b = CaptureCase {
            particle_density_kg_m3: rho,
            eccentricity: 0.0,
            bead_spin_rad_s: 0.0,
            ..base.clone()
        };
        let st = b.stokes_number();
        let kinds: [(&str, &dyn Fn(f64) -> CaptureCase); 3] = [
            ("eccentric approach", &|s: f64| CaptureCase {
                velocity_m_s: vn * (1.0 + s * s).sqrt(),
                eccentricity: s / (1.0 + s * s).sqrt(),
                ..b.clone()
            }),
            ("spin, tangential axis", &|s: f64| CaptureCase {
                velocity_m_s: vn,
                bead_spin_rad_s: s * vn / (2.0 * big_r),
                spin_axis: SpinAxis::Tangential,
                ..b.clone()
            }),
            ("spin, normal axis", &|s: f64| CaptureCase {
                velocity_m_s: vn,
                bead_spin_rad_s: s * vn / big_r,
                spin_axis: SpinAxis::Normal,
                ..b.clone()
            }),
        ];
        for (kind, f) in kinds {
            let cases: Vec<CaptureCase> = ratios.iter().map(|&s| f(s)).collect();
            let rows = crate::capture::sweep(&cases, &sampling, 1, set, &|| {})?;
            let mut pts = Vec::new();
            for (&s, r) in ratios.iter().zip(&rows) {
                let e = &r.estimate;
                let _ = writeln!(
                    t,
                    "  {st:<9.3e} {kind:<21} {s:<9} -          {:.4}  [{:.4}, {:.4}]",
                    e.p_s, e.p_s_ci95[0], e.p_s_ci95[1]
                );
                js.push(
                    json!({ "stokes_number": st, "made_by": kind, "sliding_ratio": s,
                    "p_s": e.p_s, "p_s_ci95": e.p_s_ci95, "samples": e.samples }),
                );
                pts.push((s, e.p_s));
            }
            by_ratio.push((format!("St {st:.2}, {kind}"), pts));
        }
        let cases: Vec<CaptureCase> = angles_deg
            .iter()
            .map(|&a: &f64| CaptureCase {
                eccentricity: a.to_radians().sin(),
                ..b.clone()
            })
            .collect();
        let rows = crate::capture::sweep(&cases, &sampling, 1, set, &|| {})?;
        let mut pts = Vec::new();
        for (&a, r) in angles_deg.iter().zip(&rows) {
            let e = &r.estimate;
            let _ = writeln!(
                t,
                "  {st:<9.3e} {:<21} -         {a:<10} {:.4}  [{:.4}, {:.4}]",
                "angle, fixed speed", e.p_s, e.p_s_ci95[0], e.p_s_ci95[1]
            );
            js.push(json!({ "stokes_number": st, "made_by": "impact angle at fixed speed",
                "impact_angle_deg": a, "p_s": e.p_s, "p_s_ci95": e.p_s_ci95, "samples": e.samples }));
            pts.push((a, e.p_s));
        }
        by_angle.push((format!("St {st:.2}"), pts));
    }
    let wall = t0.elapsed().as_secs_f64();
    let spec = |title, x_label| crate::plot::PlotSpec {
        title,
        x_label,
        y_label: "P_S",
        x_scale: crate::plot::Scale::Linear,
        y_scale: crate::plot::Scale::Linear,
    };
    let ratio_plot = &args.sliding_plot;
    let angle_plot = ratio_plot.with_file_name(format!(
        "{}_angle.svg",
        ratio_plot
            .file_stem()
            .and_then(|s| s.to_str())
            .unwrap_or("capture_sliding")
    ));
    write_svg(
        ratio_plot,
        &crate::plot::line_plot_svg(
            &spec(
                "P_S vs sliding of the bead surfaces, at the default normal speed",
                "sliding ratio U / v_n",
            ),
            &by_ratio,
        )?,
    )?;
    write_svg(
        &angle_plot,
        &crate::plot::line_plot_svg(
            &spec(
                "P_S vs impact angle, at the default relative speed",
                "impact angle asin(offset / d) (deg)",
            ),
            &by_angle,
        )?,
    )?;
    let _ = writeln!(
        t,
        "  {wall:.1} s; plots: {}, {}",
        ratio_plot.display(),
        angle_plot.display()
    );
    Ok((
        t,
        json!({ "rows": js, "precision": args.precision, "wall_s": wall,
            "plots": [ratio_plot.display().to_string(), angle_plot.display().to_string()] }),
    ))
}

/// Interpolation error against sampling error of a capture table: at the centres of `--cells`
/// cells drawn at random (seed 1; centres in log for the log axes), `P_S` sampled to the
/// table's precision (or 5 %) against the table's multilinear value. A cell whose difference
/// exceeds the combined half-widths (the table's interpolated from its nodes' intervals) has
/// an interpolation error above the sampling error: its axes want more nodes there.
fn interpolation(set: &Settings, args: &CaptureBenchArgs) -> Result<(String, serde_json::Value)> {
    use rand::{Rng, SeedableRng};
    let tab = reduced_models::CaptureProbability::read(&args.table)
        .map_err(|e| Error::input(e.to_string()))?;
    let meta = &tab.table.meta;
    let num = |k: &str| {
        meta.extra[k].as_f64().ok_or_else(|| {
            Error::input(format!(
                "{}: capture.json: extra.{k} missing (a table built by `comminute tables build`)",
                args.table.display()
            ))
        })
    };
    let rel = meta.extra["precision"].as_f64().unwrap_or(0.05);
    let at_contact = meta.extra["velocity_at"].as_str() == Some("contact");
    let sampling = crate::capture::Sampling::Precision(crate::capture::Precision {
        relative_half_width: rel,
        max_samples: 100_000,
        ..Default::default()
    });
    let base = CaptureCase {
        bead_density_kg_m3: num("bead_density_kg_m3")?,
        fluid_density_kg_m3: num("fluid_density_kg_m3")?,
        particle_density_kg_m3: num("particle_density_kg_m3")?,
        kf: num("kf")?,
        primary_radius_m: num("primary_radius_m")?,
        ..CaptureCase::default()
    };
    let (lo, hi) = (tab.table.column("p_s_lo"), tab.table.column("p_s_hi"));
    let (lo, hi) = (
        lo.map_err(|e| Error::input(e.to_string()))?,
        hi.map_err(|e| Error::input(e.to_string()))?,
    );
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(1);
    let t0 = Instant::now();
    let mut t = String::new();
    let _ = writeln!(
        t,
        "interpolation against sampling error, {} cell centres of {} (each to +-{:.0} %):\n  \
         v_n m/s    d m        x m        mu Pa s    s      table    sampled  [95 %]            over",
        args.cells,
        args.table.display(),
        100.0 * rel
    );
    let (mut over, mut js, mut compared) = (0usize, Vec::new(), 0usize);
    for _ in 0..args.cells {
        let q: Vec<f64> = meta
            .axes
            .iter()
            .map(|a| {
                let p = &a.points;
                if p.len() == 1 {
                    return p[0];
                }
                let k = rng.gen_range(0..p.len() - 1);
                if a.log {
                    (p[k] * p[k + 1]).sqrt()
                } else {
                    0.5 * (p[k] + p[k + 1])
                }
            })
            .collect();
        let s = q.get(5).copied().unwrap_or(0.0);
        let stretch = (1.0 + s * s).sqrt();
        let mut case = CaptureCase {
            bead_diameter_m: q[1],
            size_m: q[2],
            df: q[3],
            viscosity_pa_s: q[4],
            ..base.clone()
        };
        // The table's speed is the normal speed at the start of the approach or at contact.
        let v_start = if at_contact {
            case.approach_speed_for_contact(q[0])
        } else {
            q[0]
        };
        case.velocity_m_s = v_start * stretch;
        case.eccentricity = s / stretch;
        let e = crate::capture::estimate_by(&case, &sampling, 1, set)?;
        let n = q.len();
        let interp = |c: usize| {
            tab.table
                .interpolate(c, &q[..n], reduced_models::OutOfRange::Error)
                .map_err(|e| Error::input(e.to_string()))
        };
        let p_tab = tab
            .p_s_sliding(
                q[0],
                q[1],
                q[2],
                q[3],
                q[4],
                s,
                reduced_models::OutOfRange::Error,
            )
            .map_err(|e| Error::input(e.to_string()))?;
        let h_tab = 0.5 * (interp(hi)? - interp(lo)?);
        let diff = e.p_s - p_tab;
        let exceeds = diff.abs() > half(&e).hypot(h_tab) && (e.p_s > 0.0 || p_tab > 0.0);
        if e.p_s > 0.0 || p_tab > 0.0 {
            compared += 1;
            over += usize::from(exceeds);
        }
        let _ = writeln!(
            t,
            "  {:<10.3e} {:<10.3e} {:<10.3e} {:<10.3e} {s:<6} {p_tab:<8.4} {:<8.4} [{:.4}, {:.4}]  {}",
            q[0],
            q[1],
            q[2],
            q[4],
            e.p_s,
            e.p_s_ci95[0],
            e.p_s_ci95[1],
            if exceeds { "yes" } else { "" }
        );
        js.push(
            json!({ "query": q, "p_s_table": p_tab, "p_s_sampled": e.p_s,
            "p_s_ci95": e.p_s_ci95, "table_half_width": h_tab, "exceeds": exceeds,
            "samples": e.samples }),
        );
    }
    let wall = t0.elapsed().as_secs_f64();
    let _ = writeln!(
        t,
        "  {over} of {compared} cells with captures: interpolation error above the sampling \
         error ({wall:.1} s)"
    );
    Ok((
        t,
        json!({ "rows": js, "cells": args.cells, "compared": compared, "exceeding": over,
            "wall_s": wall, "table": args.table.display().to_string() }),
    ))
}
