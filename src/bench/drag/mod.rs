//! `comminute bench drag`: speed against error of the lattice Boltzmann drag, and its
//! throughput against the machine's memory bandwidth (a STREAM-like triad measured in the same
//! run): MLUPS and the fraction of the D3Q19 roofline (152 B per cell update in f32, 304 B in
//! f64, in place).

mod throughput;

pub use throughput::{throughput, throughputs, triad, ThroughputRow};

use crate::drag::solver::{Precision, RunParams};
use crate::drag::{self, Axis};
use crate::error::{Error, Result};
use serde::Serialize;
use std::time::Instant;

/// One row of the sphere-array convergence study.
#[derive(Debug, Clone, Serialize)]
pub struct ArrayRow {
    /// Solid fraction.
    pub phi: f64,
    /// Requested lattice units per radius.
    pub resolution: f64,
    /// Actual radius (lattice units).
    pub radius: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Measured K.
    pub k: f64,
    /// Zick & Homsy's K.
    pub k_zick_homsy: f64,
    /// Relative error.
    pub relative_error: f64,
    /// Time steps to the steady state.
    pub steps: usize,
    /// Wall time (s).
    pub wall_seconds: f64,
}

/// Sphere array K against Zick & Homsy for each phi and resolution.
pub fn sphere_arrays(phis: &[f64], resolutions: &[f64], p: &RunParams) -> Result<Vec<ArrayRow>> {
    let mut rows = Vec::new();
    for &phi in phis {
        let zh = drag::hasimoto::zick_homsy(phi).ok_or_else(|| {
            Error::input(format!(
                "--phis {phi}: no Zick & Homsy value (0.027, 0.064, 0.125, 0.216)"
            ))
        })?;
        for &r in resolutions {
            let t = Instant::now();
            let s = drag::sphere_array(phi, r, p)?;
            rows.push(ArrayRow {
                phi,
                resolution: r,
                radius: s.radius,
                box_cells: s.box_cells,
                k: s.k,
                k_zick_homsy: zh,
                relative_error: s.k / zh - 1.0,
                steps: s.run.steps,
                wall_seconds: t.elapsed().as_secs_f64(),
            });
        }
    }
    Ok(rows)
}

/// One row of the single-sphere / Hasimoto study.
#[derive(Debug, Clone, Serialize)]
pub struct SphereRow {
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Periodic K.
    pub k_box: f64,
    /// Extrapolated drag over Stokes drag.
    pub unbounded_over_stokes: f64,
    /// Wall time (s).
    pub wall_seconds: f64,
}

/// One row of the doublet study.
#[derive(Debug, Clone, Serialize)]
pub struct DoubletRow {
    /// Gap over radius.
    pub gap: f64,
    /// Along or across.
    pub axis: Axis,
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side in radii.
    pub box_over_a: f64,
    /// Periodic drag per sphere over 6 pi mu a U.
    pub lambda_box: f64,
    /// Corrected by the periodic Stokeslet sum of the measured force distribution.
    pub lambda_per_sphere: f64,
    /// Hasimoto's sphere series at the doublet's Rh (the older correction).
    pub lambda_hasimoto: Option<f64>,
    /// Estimated relative error of the correction.
    pub estimated_error: f64,
    /// Reference: Stimson & Jeffery along, the regularised-Stokeslet solver across
    /// ([`drag::exact`]).
    pub reference: f64,
    /// `lambda_per_sphere / reference - 1`.
    pub relative_error: f64,
    /// Time steps.
    pub steps: usize,
    /// Wall time (s).
    pub wall_seconds: f64,
}

/// Single sphere of radius `radius` in boxes of `boxes` radii.
pub fn single_spheres(radius: f64, boxes: &[f64], p: &RunParams) -> Result<Vec<SphereRow>> {
    boxes
        .iter()
        .map(|&b| {
            let t = Instant::now();
            let s = drag::single_sphere(radius, (b * radius).round() as usize, p)?;
            Ok(SphereRow {
                radius,
                box_cells: s.box_cells,
                k_box: s.k_box,
                unbounded_over_stokes: s.unbounded_over_stokes,
                wall_seconds: t.elapsed().as_secs_f64(),
            })
        })
        .collect()
}

/// Points per sphere of the regularised-Stokeslet reference (extrapolated from this and four
/// times as many).
pub const REFERENCE_POINTS: usize = 300;

/// Reference drag per sphere of a doublet: Stimson & Jeffery along the line of centres, the
/// extrapolated regularised-Stokeslet solver across it.
pub fn doublet_reference(gap: f64, axis: Axis) -> f64 {
    match axis {
        Axis::Along => drag::exact::stimson_jeffery(gap),
        Axis::Across => {
            drag::exact::cluster_lambda_extrapolated(
                &drag::exact::doublet_centres(gap),
                nalgebra::Vector3::y(),
                REFERENCE_POINTS,
            )
            .0
        }
    }
}

/// Doublets at `gaps`, both axes, radius `radius`, box `box_over_a` radii.
pub fn doublets(
    gaps: &[f64],
    radius: f64,
    boxes: &[f64],
    length_boxes: &[f64],
    p: &RunParams,
) -> Result<Vec<DoubletRow>> {
    let mut rows = Vec::new();
    for &g in gaps {
        let boxes: Vec<f64> = if length_boxes.is_empty() {
            boxes.to_vec()
        } else {
            length_boxes
                .iter()
                .map(|f| (f * (4.0 + g)).ceil())
                .collect()
        };
        for axis in [Axis::Along, Axis::Across] {
            for &b in &boxes {
                let t = Instant::now();
                let d = drag::doublet(g, axis, radius, b, p)?;
                let reference = doublet_reference(g, axis);
                rows.push(DoubletRow {
                    gap: g,
                    axis,
                    radius,
                    box_over_a: b,
                    lambda_box: d.lambda_box,
                    lambda_per_sphere: d.lambda_per_sphere,
                    lambda_hasimoto: d.lambda_hasimoto,
                    estimated_error: d.correction.estimated_error,
                    reference,
                    relative_error: d.lambda_per_sphere / reference - 1.0,
                    steps: d.run.steps,
                    wall_seconds: t.elapsed().as_secs_f64(),
                });
            }
        }
    }
    Ok(rows)
}

/// One row of the straight-chain study.
#[derive(Debug, Clone, Serialize)]
pub struct ChainRow {
    /// Touching spheres in the chain.
    pub n: usize,
    /// Along or across the chain's axis.
    pub axis: Axis,
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side in radii.
    pub box_over_a: f64,
    /// Periodic drag per sphere over 6 pi mu a U.
    pub lambda_box: f64,
    /// Corrected by the periodic Stokeslet sum.
    pub lambda_per_sphere: f64,
    /// Hasimoto's sphere series at the chain's Rh.
    pub lambda_hasimoto: Option<f64>,
    /// Estimated relative error of the correction.
    pub estimated_error: f64,
    /// Regularised-Stokeslet reference (extrapolated from [`CHAIN_REFERENCE_POINTS`] and four
    /// times as many points per sphere).
    pub reference: f64,
    /// RPY (rigid-body mobility of the primaries) for comparison.
    pub rpy: f64,
    /// `lambda_per_sphere / reference - 1`.
    pub relative_error: f64,
    /// Time steps.
    pub steps: usize,
    /// Wall time of the LBM run (s).
    pub wall_seconds: f64,
    /// Wall time of the correction (s).
    pub correction_seconds: f64,
}

/// Points per sphere of the chain reference (extrapolated from this and four times as many).
pub const CHAIN_REFERENCE_POINTS: usize = 150;

/// Straight chains of `ns` touching spheres along x, driven along and across, in a cube of
/// `length_box` chain lengths (2 n a), rounded up to whole radii.
pub fn chains(ns: &[usize], radius: f64, length_box: f64, p: &RunParams) -> Result<Vec<ChainRow>> {
    let mut rows = Vec::new();
    for &n in ns {
        let centres = drag::exact::chain_centres(n);
        let c: Vec<[f64; 3]> = centres.iter().map(|v| [v.x, v.y, v.z]).collect();
        let b = (length_box * 2.0 * n as f64).ceil();
        let pos: Vec<nalgebra::Vector3<f64>> = centres.iter().map(|v| v * 1e-7).collect();
        let rpy = drag::rpy::friction(&pos, &vec![1e-7; n], 1.0).friction;
        for (axis, k) in [(Axis::Along, 0usize), (Axis::Across, 1)] {
            let dir = nalgebra::Vector3::ith(k, 1.0);
            let reference =
                drag::exact::cluster_lambda_extrapolated(&centres, dir, CHAIN_REFERENCE_POINTS).0;
            let t = Instant::now();
            let r = drag::cluster(&c, radius, b, k, p)?;
            rows.push(ChainRow {
                n,
                axis,
                radius,
                box_over_a: b,
                lambda_box: r.lambda_box,
                lambda_per_sphere: r.lambda_per_sphere,
                lambda_hasimoto: r.lambda_hasimoto,
                estimated_error: r.correction.estimated_error,
                reference,
                rpy: rpy[(k, k)] / (n as f64 * 6.0 * std::f64::consts::PI * 1e-7),
                relative_error: r.lambda_per_sphere / reference - 1.0,
                steps: r.run.steps,
                wall_seconds: t.elapsed().as_secs_f64(),
                correction_seconds: r.correction.seconds,
            });
        }
    }
    Ok(rows)
}

/// One row of the fast-path comparison on aggregates.
#[derive(Debug, Clone, Serialize)]
pub struct MethodRow {
    /// Target fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n: usize,
    /// LBM resolution (lattice units per radius).
    pub resolution: f64,
    /// LBM Rh over the primary radius (corrected to an unbounded fluid by the periodic
    /// Stokeslet sum).
    pub rh_lbm_a: f64,
    /// LBM Rh over a with Hasimoto's sphere series instead (the older correction).
    pub rh_lbm_hasimoto_a: Option<f64>,
    /// Estimated relative error of the periodic correction.
    pub lbm_estimated_error: f64,
    /// RPY Rh over a.
    pub rh_rpy_a: f64,
    /// KR Rh over a.
    pub rh_kr_a: f64,
    /// RPY relative error against LBM.
    pub rpy_error: f64,
    /// KR relative error against LBM.
    pub kr_error: f64,
    /// LBM wall time (s).
    pub lbm_seconds: f64,
    /// RPY wall time (s).
    pub rpy_seconds: f64,
    /// KR wall time (s).
    pub kr_seconds: f64,
    /// LBM box side (lattice cells).
    pub lbm_box_cells: usize,
    /// Corrected LBM Rh over the box side.
    pub rh_over_l: f64,
    /// LBM time steps, the three axes together.
    pub lbm_steps: usize,
    /// LBM fluid-cell updates per second over the three axes (millions).
    pub lbm_mlups: f64,
}

/// RPY and KR against LBM on generated aggregates (kf 1.3, seed 1, aggregate 0); the LBM box
/// is sized by [`drag::aggregate_box_cells`] with `box_over_extent` and `rh_over_l_max`.
pub fn methods(
    dfs: &[f64],
    ns: &[usize],
    resolution: f64,
    box_over_extent: f64,
    rh_over_l_max: f64,
    p: &RunParams,
) -> Result<Vec<MethodRow>> {
    let mut rows = Vec::new();
    let a = 1e-7;
    for &df in dfs {
        for &n in ns {
            let params = aggregates::FractalParams::new(df, 1.3, n, a);
            params.validate()?;
            let agg = aggregates::generate(&params, 1, 0)?;
            let t = Instant::now();
            let lbm = drag::aggregate_lbm_sized(
                &agg.pos_m,
                &agg.r_m,
                resolution,
                box_over_extent,
                rh_over_l_max,
                1e-3,
                p,
            )?;
            let lbm_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let rpy = drag::rpy::friction(&agg.pos_m, &agg.r_m, 1e-3);
            let rh_rpy = drag::rh_from_friction(&rpy.friction, 1e-3).unwrap_or(f64::NAN);
            let rpy_s = t.elapsed().as_secs_f64();
            let t = Instant::now();
            let rh_kr = drag::kr::hydrodynamic_radius(&agg.pos_m, &agg.r_m);
            let kr_s = t.elapsed().as_secs_f64();
            rows.push(MethodRow {
                df,
                n,
                resolution,
                rh_lbm_a: lbm.rh_m / a,
                rh_lbm_hasimoto_a: lbm.rh_hasimoto_m.map(|r| r / a),
                lbm_estimated_error: lbm.correction.estimated_error,
                rh_rpy_a: rh_rpy / a,
                rh_kr_a: rh_kr / a,
                rpy_error: rh_rpy / lbm.rh_m - 1.0,
                kr_error: rh_kr / lbm.rh_m - 1.0,
                lbm_seconds: lbm_s,
                rpy_seconds: rpy_s,
                kr_seconds: kr_s,
                lbm_box_cells: lbm.box_cells,
                rh_over_l: lbm.rh_m / lbm.dx_m / lbm.box_cells as f64,
                lbm_steps: lbm.runs.iter().map(|r| r.steps).sum(),
                lbm_mlups: lbm
                    .runs
                    .iter()
                    .map(|r| r.fluid_cells as f64 * r.steps as f64)
                    .sum::<f64>()
                    / lbm
                        .runs
                        .iter()
                        .map(|r| r.wall_seconds)
                        .sum::<f64>()
                        .max(1e-9)
                    / 1e6,
            });
        }
    }
    Ok(rows)
}

/// One row of the drag table (RPY).
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// Target fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n: usize,
    /// Aggregates generated.
    pub count: usize,
    /// Mean Rh / Rg (point-mass Rg).
    pub rh_over_rg_mean: f64,
    /// Standard deviation of Rh / Rg over the aggregates.
    pub rh_over_rg_std: f64,
    /// Mean dynamic shape factor Rh / (a N^(1/3)) (Rh over the volume-equivalent radius).
    pub rh_over_rve_mean: f64,
    /// Standard deviation of it.
    pub rh_over_rve_std: f64,
    /// Mean anisotropy of the friction tensor: largest over smallest eigenvalue.
    pub friction_anisotropy_mean: f64,
}

/// Drag table from RPY over an ensemble (kf 1.3, seed 1, aggregates 0..count): Rh/Rg and the
/// dynamic shape factor vs Df and N. Orientation: the friction tensor holds every direction;
/// Rh is its orientation average (mobility trace).
pub fn table(dfs: &[f64], ns: &[usize], count: usize) -> Result<Vec<TableRow>> {
    let a = 1e-7;
    let mut rows = Vec::new();
    for &df in dfs {
        for &n in ns {
            let params = aggregates::FractalParams::new(df, 1.3, n, a);
            params.validate()?;
            let mut g = Vec::new();
            let mut v = Vec::new();
            let mut an = Vec::new();
            for k in 0..count {
                let Ok(agg) = aggregates::generate(&params, 1, k as u64) else {
                    continue;
                };
                let c = aggregates::characterise(&agg);
                let xi = drag::rpy::friction(&agg.pos_m, &agg.r_m, 1e-3).friction;
                let rh = drag::rh_from_friction(&xi, 1e-3).unwrap_or(f64::NAN);
                let ev = xi.symmetric_eigenvalues();
                g.push(rh / c.rg_m);
                v.push(rh / (c.a_m * (n as f64).cbrt()));
                an.push(ev.max() / ev.min());
            }
            let stats = |x: &[f64]| {
                let m = x.iter().sum::<f64>() / x.len().max(1) as f64;
                let s = (x.iter().map(|y| (y - m).powi(2)).sum::<f64>()
                    / (x.len().max(2) - 1) as f64)
                    .sqrt();
                (m, s)
            };
            let (gm, gs) = stats(&g);
            let (vm, vs) = stats(&v);
            rows.push(TableRow {
                df,
                n,
                count: g.len(),
                rh_over_rg_mean: gm,
                rh_over_rg_std: gs,
                rh_over_rve_mean: vm,
                rh_over_rve_std: vs,
                friction_anisotropy_mean: stats(&an).0,
            });
        }
    }
    Ok(rows)
}

/// Arguments of `comminute bench drag`.
#[derive(Debug, clap::Args)]
pub struct DragBenchArgs {
    /// Parts to run: arrays, precision, sphere, doublet, chains, throughput, methods, table.
    #[arg(long, value_delimiter = ',', default_values_t = vec!["arrays".to_string(), "precision".into(), "sphere".into(), "doublet".into(), "throughput".into(), "methods".into()])]
    pub parts: Vec<String>,
    /// Solid fractions of the sphere-array study (Zick & Homsy values).
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.027, 0.064, 0.125, 0.216])]
    pub phis: Vec<f64>,
    /// Lattice units per radius of the sphere-array study.
    #[arg(long, value_delimiter = ',', default_values_t = vec![4.0, 6.0, 8.0, 12.0])]
    pub resolutions: Vec<f64>,
    /// Box sides (cells) of the throughput measurement.
    #[arg(long, value_delimiter = ',', default_values_t = vec![128usize])]
    pub boxes: Vec<usize>,
    /// Precisions of the throughput measurement (mixed: f32 storage, f64 collision).
    #[arg(long, value_delimiter = ',', value_enum, default_values_t = vec![Precision::F32, Precision::F64, Precision::Mixed])]
    pub precisions: Vec<Precision>,
    /// Time steps per throughput measurement.
    #[arg(long, default_value_t = 20)]
    pub steps: usize,
    /// Single sphere: radius (lattice units).
    #[arg(long, default_value_t = 6.0)]
    pub sphere_radius: f64,
    /// Single sphere: box sides in radii.
    #[arg(long, value_delimiter = ',', default_values_t = vec![5.0, 7.0, 10.0])]
    pub sphere_boxes: Vec<f64>,
    /// Doublet gaps over radius.
    #[arg(long, value_delimiter = ',', default_values_t = vec![0.0, 0.5, 2.0])]
    pub gaps: Vec<f64>,
    /// Doublet radius (lattice units).
    #[arg(long, default_value_t = 4.0)]
    pub doublet_radius: f64,
    /// Doublet box sides in radii.
    #[arg(long, value_delimiter = ',', default_values_t = vec![10.0, 14.0])]
    pub doublet_boxes: Vec<f64>,
    /// Chains: numbers of touching spheres.
    #[arg(long, value_delimiter = ',', default_values_t = vec![4usize, 8, 16])]
    pub chain_ns: Vec<usize>,
    /// Chains: radius (lattice units).
    #[arg(long, default_value_t = 4.0)]
    pub chain_radius: f64,
    /// Chains: box side in chain lengths.
    #[arg(long, default_value_t = 1.3)]
    pub chain_box: f64,
    /// Doublet box sides as multiples of the doublet's length (4 + gap) a, rounded up to whole
    /// radii; replaces --doublet-boxes when given.
    #[arg(long, value_delimiter = ',')]
    pub doublet_length_boxes: Vec<f64>,
    /// Aggregates for the method comparison: fractal dimensions.
    #[arg(long, value_delimiter = ',', default_values_t = vec![1.8, 2.1, 2.5])]
    pub dfs: Vec<f64>,
    /// Aggregates for the method comparison: primaries.
    #[arg(long, value_delimiter = ',', default_values_t = vec![32usize])]
    pub ns: Vec<usize>,
    /// LBM resolution of the method comparison.
    #[arg(long, default_value_t = 2.0)]
    pub method_resolution: f64,
    /// Drag table (RPY): fractal dimensions.
    #[arg(long, value_delimiter = ',', default_values_t = vec![1.5, 1.8, 2.1, 2.5, 2.8])]
    pub table_dfs: Vec<f64>,
    /// Drag table: primaries.
    #[arg(long, value_delimiter = ',', default_values_t = vec![32usize, 64, 128, 256])]
    pub table_ns: Vec<usize>,
    /// Drag table: aggregates per (Df, N).
    #[arg(long, default_value_t = 4)]
    pub table_count: usize,
    /// LBM box over aggregate extent in the method comparison (the box is also at least
    /// Rh_KR / 0.15).
    #[arg(long, default_value_t = 1.0)]
    pub method_box: f64,
    /// Largest Rh_KR over the LBM box side in the method comparison (0.15 by default; larger
    /// is a tighter, cheaper box with more left to the periodic correction).
    #[arg(long, default_value_t = drag::RH_OVER_L_MAX)]
    pub method_rh_over_l: f64,
}

/// Runs `comminute bench drag`.
pub fn run(args: DragBenchArgs, out: crate::output::Output) -> Result<()> {
    use std::fmt::Write;
    let p = RunParams {
        progress: drag::solver::convergence_bar(out.quiet),
        ..RunParams::default()
    };
    let mut doc = serde_json::Map::new();
    doc.insert("bench".into(), "drag".into());
    let threads = rayon::current_num_threads();
    for part in &args.parts {
        let mut t = String::new();
        match part.as_str() {
            "arrays" => {
                let rows = sphere_arrays(&args.phis, &args.resolutions, &p)?;
                let _ = writeln!(t, "sphere arrays (CLI walls, tau {}):\n  phi    res  a      L    K        K_ZH   error %   steps  wall s", p.tau);
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<6} {:<4} {:<6.3} {:<4} {:<8.4} {:<6} {:+7.3}  {:>6} {:>7.2}",
                        r.phi,
                        r.resolution,
                        r.radius,
                        r.box_cells,
                        r.k,
                        r.k_zick_homsy,
                        100.0 * r.relative_error,
                        r.steps,
                        r.wall_seconds
                    );
                }
                doc.insert(
                    "sphere_arrays".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "precision" => {
                // f32 storage with f32 and with f64 collision arithmetic against f64, on the
                // sphere arrays at radius 8 (the accuracy cost of the fast kernel).
                let _ = writeln!(t, "f32 storage vs f64 (sphere arrays, radius 8; K and relative difference to f64):\n  phi    K f64        K f32        f32 diff   K mixed      mixed diff  K f32 / K_ZH - 1");
                let mut rows = Vec::new();
                for &phi in &args.phis {
                    let k = |precision| {
                        drag::sphere_array(phi, 8.0, &RunParams {
                            precision,
                            ..p.clone()
                        })
                            .map(|s| (s.k, s.relative_error))
                    };
                    let (b, _) = k(Precision::F64)?;
                    let (a, zh) = k(Precision::F32)?;
                    let (m, _) = k(Precision::Mixed)?;
                    let _ = writeln!(
                        t,
                        "  {:<6} {:<12.8} {:<12.8} {:<10.2e} {:<12.8} {:<11.2e} {:+.4}",
                        phi,
                        b,
                        a,
                        a / b - 1.0,
                        m,
                        m / b - 1.0,
                        zh.unwrap_or(f64::NAN)
                    );
                    rows.push(serde_json::json!({ "phi": phi, "k_f64": b, "k_f32": a, "k_mixed": m, "relative_difference": a / b - 1.0, "relative_difference_mixed": m / b - 1.0, "relative_error_f32": zh }));
                }
                doc.insert("precision".into(), serde_json::Value::Array(rows));
            }
            "sphere" => {
                let rows = single_spheres(args.sphere_radius, &args.sphere_boxes, &p)?;
                let _ = writeln!(
                    t,
                    "single sphere + Hasimoto:\n  a     L    K_box    F/(6 pi mu a U)  wall s"
                );
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<5} {:<4} {:<8.4} {:<16.5} {:.2}",
                        r.radius, r.box_cells, r.k_box, r.unbounded_over_stokes, r.wall_seconds
                    );
                }
                doc.insert(
                    "single_sphere".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "doublet" => {
                let rows = doublets(
                    &args.gaps,
                    args.doublet_radius,
                    &args.doublet_boxes,
                    &args.doublet_length_boxes,
                    &p,
                )?;
                let _ = writeln!(t, "doublets (per sphere / 6 pi mu a U; lambda: periodic Stokeslet sum; ref: Stimson-Jeffery along, regularised Stokeslets across):\n  gap   axis    a    L/a   lambda_box  lambda   est.err   hasimoto  ref      error %  steps  wall s");
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<5} {:<7} {:<4} {:<5} {:<11.5} {:<8.5} {:<9.2e} {:<9.5} {:<8.5} {:<+8.3} {:<6} {:.1}",
                        r.gap,
                        format!("{:?}", r.axis),
                        r.radius,
                        r.box_over_a,
                        r.lambda_box,
                        r.lambda_per_sphere,
                        r.estimated_error,
                        r.lambda_hasimoto.unwrap_or(f64::NAN),
                        r.reference,
                        100.0 * r.relative_error,
                        r.steps,
                        r.wall_seconds
                    );
                }
                doc.insert(
                    "doublets".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "throughput" => {
                let rows = throughputs(&args.boxes, &args.precisions, args.steps, threads)?;
                let _ = writeln!(t, "throughput (AA in place, CLI walls, sphere of L/8):\n  L     prec thr  MLUPS   MLUPS/thr  triad GB/s  roofline MLUPS  fraction");
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<5} {:<4} {:<4} {:<7.1} {:<10.1} {:<11.2} {:<15.1} {:.2}",
                        r.box_cells,
                        format!("{:?}", r.precision),
                        r.threads,
                        r.mlups,
                        r.mlups_per_thread,
                        r.triad_gb_s,
                        r.roofline_mlups,
                        r.fraction_of_roofline
                    );
                }
                doc.insert(
                    "throughput".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "chains" => {
                let rows = chains(&args.chain_ns, args.chain_radius, args.chain_box, &p)?;
                let _ = writeln!(t, "straight chains of touching spheres (per sphere / 6 pi mu a U; ref: regularised Stokeslets):\n  n    axis    a    L/a   lambda_box  lambda   est.err   hasimoto  ref      rpy      error %  steps  wall s  corr s");
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<4} {:<7} {:<4} {:<5} {:<11.5} {:<8.5} {:<9.2e} {:<9.5} {:<8.5} {:<8.5} {:<+8.3} {:<6} {:<7.1} {:.2}",
                        r.n,
                        format!("{:?}", r.axis),
                        r.radius,
                        r.box_over_a,
                        r.lambda_box,
                        r.lambda_per_sphere,
                        r.estimated_error,
                        r.lambda_hasimoto.unwrap_or(f64::NAN),
                        r.reference,
                        r.rpy,
                        100.0 * r.relative_error,
                        r.steps,
                        r.wall_seconds,
                        r.correction_seconds
                    );
                }
                doc.insert(
                    "chains".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "methods" => {
                let rows = methods(
                    &args.dfs,
                    &args.ns,
                    args.method_resolution,
                    args.method_box,
                    args.method_rh_over_l,
                    &p,
                )?;
                let _ = writeln!(t, "RPY and KR against LBM (Rh/a, kf 1.3, seed 1; LBM corrected by the periodic Stokeslet sum, Hasimoto's series beside it):\n  Df   N     LBM     est.err   Hasimoto  RPY     KR      RPY err %  KR err %  LBM s   RPY s   L     Rh/L   steps   MLUPS");
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<4} {:<5} {:<7.3} {:<9.2e} {:<9.3} {:<7.3} {:<7.3} {:+9.2}  {:+8.2}  {:<7.1} {:<7.3} {:<5} {:<6.3} {:<7} {:.1}",
                        r.df,
                        r.n,
                        r.rh_lbm_a,
                        r.lbm_estimated_error,
                        r.rh_lbm_hasimoto_a.unwrap_or(f64::NAN),
                        r.rh_rpy_a,
                        r.rh_kr_a,
                        100.0 * r.rpy_error,
                        100.0 * r.kr_error,
                        r.lbm_seconds,
                        r.rpy_seconds,
                        r.lbm_box_cells,
                        r.rh_over_l,
                        r.lbm_steps,
                        r.lbm_mlups
                    );
                }
                doc.insert(
                    "methods".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            "table" => {
                let rows = table(&args.table_dfs, &args.table_ns, args.table_count)?;
                let _ = writeln!(t, "drag table (RPY, kf 1.3, seed 1):\n  Df   N     count  Rh/Rg          Rh/(a N^1/3)    xi max/min");
                for r in &rows {
                    let _ = writeln!(
                        t,
                        "  {:<4} {:<5} {:<6} {:.4}+-{:.4} {:.4}+-{:.4}  {:.3}",
                        r.df,
                        r.n,
                        r.count,
                        r.rh_over_rg_mean,
                        r.rh_over_rg_std,
                        r.rh_over_rve_mean,
                        r.rh_over_rve_std,
                        r.friction_anisotropy_mean
                    );
                }
                doc.insert(
                    "table".into(),
                    serde_json::to_value(rows).unwrap_or_default(),
                );
            }
            other => {
                return Err(Error::input(format!(
                    "--parts {other}: unknown (arrays, precision, sphere, doublet, chains, throughput, methods, table)"
                )))
            }
        }
        // Cleared, and ready to show the next part's runs.
        p.progress.finish_and_clear();
        p.progress.reset();
        out.say(t);
    }
    out.summary(&serde_json::Value::Object(doc))
}
