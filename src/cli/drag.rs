//! `comminute drag`: resolved drag of sphere arrays, doublets and aggregates.

use crate::drag::{self, solver::Boundary, solver::Precision, solver::RunParams, Axis};
use crate::drag::{KR_RH_ERROR, RPY_RH_ERROR};
use crate::error::{Error, Result};
use crate::output::Output;
use clap::{ArgGroup, Args, ValueEnum};
use nalgebra::Matrix3;
use serde_json::json;
use std::f64::consts::PI;
use std::path::PathBuf;
use std::time::Instant;

/// Drag method for an aggregate.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Method {
    /// Lattice Boltzmann (the reference).
    Lbm,
    /// Rotne-Prager-Yamakawa rigid-body mobility.
    Rpy,
    /// Kirkwood-Riseman (preaveraged Oseen).
    Kr,
    /// The cheapest method whose measured error meets --tolerance.
    Auto,
}

/// Choice of the periodic-image correction.
#[derive(Debug, Clone, Copy, PartialEq, Eq, ValueEnum)]
pub enum Correction {
    /// One box; a second, larger one when the estimated error exceeds [`TWO_BOX_ABOVE`].
    Auto,
    /// The periodic Stokeslet sum in one box.
    OneBox,
    /// The periodic Stokeslet sum in two boxes (the larger one reported, the difference as the
    /// residual).
    TwoBoxes,
}

/// Estimated relative error of the one-box correction above which `--correction auto` runs a
/// second box.
pub const TWO_BOX_ABOVE: f64 = 0.005;

/// Arguments of `comminute drag`.
#[derive(Debug, Args)]
#[command(group(ArgGroup::new("problem").required(true).args(["sphere_array", "sphere", "doublet", "aggregate"])))]
pub struct DragArgs {
    /// Periodic simple cubic array of spheres at solid fraction --phi (prints K).
    #[arg(long)]
    pub sphere_array: bool,
    /// Solid fraction of the sphere array, 0 < phi <= pi/6.
    #[arg(long, default_value_t = 0.125)]
    pub phi: f64,
    /// One sphere in a periodic cube of --box radii (prints K and the Hasimoto-corrected drag).
    #[arg(long)]
    pub sphere: bool,
    /// Rigid doublet of equal spheres (prints lambda_per_sphere).
    #[arg(long)]
    pub doublet: bool,
    /// Doublet surface gap over the sphere radius (0 = touching).
    #[arg(long, default_value_t = 0.0)]
    pub gap: f64,
    /// Periodic-image correction of --doublet and --sphere: `one-box` removes the images by the
    /// periodic Stokeslet sum of the measured force distribution; `two-boxes` also runs a box
    /// 1.4 times larger, reports its corrected value and takes the difference of the two as the
    /// measured residual; `auto` runs the second box only when the one-box estimated error
    /// exceeds 0.5 %.
    #[arg(long, value_enum, default_value_t = Correction::Auto)]
    pub correction: Correction,
    /// Doublet motion along or across its line of centres.
    #[arg(long, value_enum, default_value_t = Axis::Along)]
    pub axis: Axis,
    /// Aggregate CSV (header x,y,z,r in metres, as written by `comminute aggregate`).
    #[arg(long)]
    pub aggregate: Option<PathBuf>,
    /// Method for --aggregate.
    #[arg(long, value_enum, default_value_t = Method::Lbm)]
    pub method: Method,
    /// Relative error on Rh accepted by --method auto.
    #[arg(long, default_value_t = 0.05)]
    pub tolerance: f64,
    /// Lattice units per (mean primary) radius, >= 2.
    #[arg(long, default_value_t = 8.0)]
    pub resolution: f64,
    /// Box size: cube side in radii (--sphere, --doublet) or in aggregate extents (--aggregate).
    #[arg(long)]
    pub r#box: Option<f64>,
    /// Symmetric relaxation time tau+ (> 0.5); the steady result does not depend on it (TRT at
    /// fixed Lambda with CLI or halfway walls), larger values converge in fewer steps.
    #[arg(long, default_value_t = 10.0)]
    pub tau: f64,
    /// Steady state: relative change of drag and velocity per check below this.
    #[arg(long, default_value_t = 1e-6)]
    pub steady_tol: f64,
    /// Switch off the mean-flow acceleration (Aitken extrapolation of the slow momentum mode of
    /// the periodic box; same steady state, fewer steps).
    #[arg(long)]
    pub no_accelerate: bool,
    /// Wall treatment: halfway bounce-back or interpolated (bfl, cli).
    #[arg(long, value_enum, default_value_t = Boundary::Cli)]
    pub boundary: Boundary,
    /// Lattice storage precision.
    #[arg(long, value_enum, default_value_t = Precision::F32)]
    pub precision: Precision,
    /// Fluid dynamic viscosity (Pa s) for the SI friction tensor.
    #[arg(long, default_value_t = 1e-3)]
    pub viscosity: f64,
}

/// Runs `comminute drag`.
pub fn run(args: DragArgs, out: Output) -> Result<()> {
    let t0 = Instant::now();
    let p = RunParams {
        tau: args.tau,
        tolerance: args.steady_tol,
        precision: args.precision,
        boundary: args.boundary,
        accelerate: !args.no_accelerate,
        progress: drag::solver::convergence_bar(out.quiet),
        ..RunParams::default()
    };
    p.validate()?;
    if args.viscosity.is_nan() || args.viscosity <= 0.0 || !args.viscosity.is_finite() {
        return Err(Error::input(format!(
            "--viscosity {}: must be > 0",
            args.viscosity
        )));
    }
    let warn = |out: &Output, r: &drag::solver::RunResult| {
        if !r.converged {
            out.say(format!(
                "warning: not steady after {} steps (last relative change {:.2e})",
                r.steps, r.last_change
            ));
        }
    };
    if args.sphere_array {
        let s = drag::sphere_array(args.phi, args.resolution, &p)?;
        warn(&out, &s.run);
        out.say(format!(
            "sphere array phi {}: K = {:.5} (box {}^3, a = {:.3} cells{}), {} steps, {:.1} MLUPS",
            s.phi,
            s.k,
            s.box_cells,
            s.radius,
            s.zick_homsy
                .map(|z| format!(", Zick & Homsy {z}: {:+.3} %", 100.0 * (s.k / z - 1.0)))
                .unwrap_or_default(),
            s.run.steps,
            s.run.mlups
        ));
        p.progress.finish_and_clear();
        return out.summary(&json!({
            "problem": "sphere_array", "K": s.k, "resolution": args.resolution, "method": "lbm",
            "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": s.run.mlups, "detail": s,
        }));
    }
    if args.sphere {
        let b = args.r#box.unwrap_or(10.0);
        let cells = (b * args.resolution).round() as usize;
        let s = drag::single_sphere(args.resolution, cells, &p)?;
        warn(&out, &s.run);
        out.say(format!(
            "single sphere a = {} in {}^3: K = {:.5}, Hasimoto K = {:.5}, unbounded drag / Stokes = {:.5} (periodic Stokeslet sum; Hasimoto's series: {:.5})",
            s.radius, s.box_cells, s.k_box, s.k_hasimoto, s.corrected_over_stokes, s.unbounded_over_stokes
        ));
        p.progress.finish_and_clear();
        return out.summary(&json!({
            "problem": "sphere", "K": s.k_box, "unbounded_over_stokes": s.corrected_over_stokes,
            "hasimoto_over_stokes": s.unbounded_over_stokes,
            "correction": s.correction.method,
            "estimated_relative_error": s.correction.estimated_error,
            "resolution": args.resolution, "method": "lbm",
            "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": s.run.mlups, "detail": s,
        }));
    }
    if args.doublet {
        let b = args.r#box.unwrap_or(12.0);
        let d = drag::doublet(args.gap, args.axis, args.resolution, b, &p)?;
        warn(&out, &d.run);
        let two = match args.correction {
            Correction::OneBox => false,
            Correction::TwoBoxes => true,
            Correction::Auto => d.correction.estimated_error > TWO_BOX_ABOVE,
        };
        let mut mlups = d.run.mlups;
        let mut corr = d.correction.clone();
        let mut lam = d.lambda_per_sphere;
        let mut second = None;
        if two {
            let d2 = drag::doublet(args.gap, args.axis, args.resolution, 1.4 * b, &p)?;
            warn(&out, &d2.run);
            mlups = (mlups + d2.run.mlups) / 2.0;
            let residual = (d2.lambda_per_sphere / d.lambda_per_sphere - 1.0).abs();
            corr = d2.correction.clone();
            corr.method = "periodic_stokeslet_sum_two_boxes".into();
            corr.estimated_error = corr.estimated_error.max(residual);
            lam = d2.lambda_per_sphere;
            second = Some(d2);
        }
        if !lam.is_finite() || lam <= 0.0 {
            return Err(Error::input(
                "the box is too small for the periodic correction (corrected drag not positive): raise --box",
            ));
        }
        out.say(format!(
            "doublet gap {} {:?}: lambda per sphere = {:.5} +- {:.2} % ({}; box {}^3: periodic {:.5}, corrected {:.5}{})",
            d.gap,
            d.axis,
            lam,
            100.0 * corr.estimated_error,
            corr.method,
            d.box_cells,
            d.lambda_box,
            d.lambda_per_sphere,
            second
                .as_ref()
                .map(|s| format!(
                    "; box {}^3: periodic {:.5}, corrected {:.5}",
                    s.box_cells, s.lambda_box, s.lambda_per_sphere
                ))
                .unwrap_or_default()
        ));
        p.progress.finish_and_clear();
        return out.summary(&json!({
            "problem": "doublet", "lambda_per_sphere": lam, "resolution": args.resolution,
            "method": "lbm", "correction": corr.method,
            "estimated_relative_error": corr.estimated_error,
            "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": mlups,
            "detail": d, "detail_larger_box": second,
        }));
    }
    let path = args
        .aggregate
        .as_ref()
        .ok_or_else(|| Error::input("no problem given"))?;
    let (pos, r) = drag::read_primaries(path)?;
    let method = match args.method {
        Method::Auto => {
            if args.tolerance.is_nan() || args.tolerance <= 0.0 {
                return Err(Error::input(format!(
                    "--tolerance {}: must be > 0",
                    args.tolerance
                )));
            }
            if args.tolerance >= KR_RH_ERROR {
                Method::Kr
            } else if args.tolerance >= RPY_RH_ERROR {
                Method::Rpy
            } else {
                Method::Lbm
            }
        }
        m => m,
    };
    let mu = args.viscosity;
    let (xi, rh, mlups, detail, correction, est) = match method {
        Method::Lbm => {
            let b = args.r#box.unwrap_or(2.0);
            let res = drag::aggregate_lbm(&pos, &r, args.resolution, b, mu, &p)?;
            for run in &res.runs {
                warn(&out, run);
            }
            let mlups = res.runs.iter().map(|r| r.mlups).sum::<f64>() / 3.0;
            let (c, e) = (
                Some(res.correction.method.clone()),
                res.correction.estimated_error,
            );
            (
                res.friction,
                res.rh_m,
                mlups,
                serde_json::to_value(&res).unwrap_or_default(),
                c,
                e,
            )
        }
        Method::Rpy => {
            let res = drag::rpy::friction(&pos, &r, mu);
            let rh = drag::rh_from_friction(&res.friction, mu)
                .ok_or_else(|| Error::Internal("singular RPY friction".into()))?;
            let m = res.friction;
            let arr = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
            (
                arr,
                rh,
                0.0,
                json!({ "cg_iterations": res.iterations }),
                None,
                RPY_RH_ERROR,
            )
        }
        Method::Kr | Method::Auto => {
            let rh = drag::kr::hydrodynamic_radius(&pos, &r);
            let m = Matrix3::identity() * (6.0 * PI * mu * rh);
            let arr = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
            (arr, rh, 0.0, json!({}), None, KR_RH_ERROR)
        }
    };
    let name = format!("{method:?}").to_lowercase();
    out.say(format!(
        "aggregate {} ({} primaries), {name}: Rh = {:.5e} m +- {:.2} % ({}), Rh/a = {:.4}",
        path.display(),
        pos.len(),
        rh,
        100.0 * est,
        correction
            .as_deref()
            .unwrap_or("measured bound of the method against LBM"),
        rh * pos.len() as f64 / r.iter().sum::<f64>()
    ));
    p.progress.finish_and_clear();
    out.summary(&json!({
        "problem": "aggregate", "file": path.display().to_string(), "n": pos.len(),
        "rh_m": rh, "friction_tensor": xi, "viscosity_pa_s": mu,
        "correction": correction, "estimated_relative_error": est,
        "resolution": args.resolution, "method": name,
        "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": mlups, "detail": detail,
    }))
}
