//! `comminute drag`: resolved drag of sphere arrays, doublets and aggregates.

use crate::drag::{self, solver::Boundary, solver::Precision, solver::RunParams, Axis};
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
    /// Doublet: also run a box 1.4 times larger and extrapolate the Hasimoto-corrected values
    /// assuming an O(L^-3) remainder (the next term of the series).
    #[arg(long)]
    pub extrapolate: bool,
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

/// Largest relative error on Rh of RPY against LBM measured by `comminute bench drag --parts
/// methods --method-resolution 2` (kf 1.3, seed 1, N 32 ... 256; largest: Df 2.5 N 32 -2.55 %,
/// -3.29 % at 3 units per radius; N 64 ... 256 -2.15 ... +0.22 %) and the Df 1.4 chain of
/// `tests/drag_aggregate.rs` (-1.0 %), rounded up. Used by `--method auto`.
pub const RPY_RH_ERROR: f64 = 0.04;
/// Largest relative error on Rh of Kirkwood-Riseman against LBM in the same runs: it grows with
/// N for compact aggregates (Df 2.5: -13.4 %, -15.0 %, -15.2 %, -15.6 % at N 32, 64, 128, 256;
/// Df 2.1 down to -13.4 %, Df 1.8 to -11.3 % at N 128, chain -4.8 %), rounded up likewise
/// (measured for N = 32 ... 256 at Df 1.8, 2.1, 2.5; at N = 256: -11.4 %, -13.2 %, -15.6 %).
pub const KR_RH_ERROR: f64 = 0.16;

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
            "single sphere a = {} in {}^3: K = {:.5}, Hasimoto K = {:.5}, unbounded drag / Stokes = {:.5}",
            s.radius, s.box_cells, s.k_box, s.k_hasimoto, s.unbounded_over_stokes
        ));
        p.progress.finish_and_clear();
        return out.summary(&json!({
            "problem": "sphere", "K": s.k_box, "unbounded_over_stokes": s.unbounded_over_stokes,
            "resolution": args.resolution, "method": "lbm",
            "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": s.run.mlups, "detail": s,
        }));
    }
    if args.doublet {
        let b = args.r#box.unwrap_or(12.0);
        let d = drag::doublet(args.gap, args.axis, args.resolution, b, &p)?;
        warn(&out, &d.run);
        let too_small =
            || Error::input("the box is too small for the periodic correction: raise --box");
        let lam1 = d.lambda_per_sphere.ok_or_else(too_small)?;
        let mut mlups = d.run.mlups;
        let mut second = None;
        let lam = if args.extrapolate {
            let d2 = drag::doublet(args.gap, args.axis, args.resolution, 1.4 * b, &p)?;
            warn(&out, &d2.run);
            let lam2 = d2.lambda_per_sphere.ok_or_else(too_small)?;
            let (l1, l2) = (d.box_cells as f64, d2.box_cells as f64);
            mlups = (mlups + d2.run.mlups) / 2.0;
            let ex = (lam2 * l2.powi(3) - lam1 * l1.powi(3)) / (l2.powi(3) - l1.powi(3));
            second = Some(d2);
            ex
        } else {
            lam1
        };
        out.say(format!(
            "doublet gap {} {:?}: lambda per sphere = {:.5} (box {}^3: periodic {:.5}, corrected {:.5}{})",
            d.gap,
            d.axis,
            lam,
            d.box_cells,
            d.lambda_box,
            lam1,
            second
                .as_ref()
                .map(|s| format!(
                    "; box {}^3: corrected {:.5}",
                    s.box_cells,
                    s.lambda_per_sphere.unwrap_or(f64::NAN)
                ))
                .unwrap_or_default()
        ));
        p.progress.finish_and_clear();
        return out.summary(&json!({
            "problem": "doublet", "lambda_per_sphere": lam, "resolution": args.resolution,
            "method": "lbm", "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": mlups,
            "extrapolated": args.extrapolate, "detail": d, "detail_larger_box": second,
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
    let (xi, rh, mlups, detail) = match method {
        Method::Lbm => {
            let b = args.r#box.unwrap_or(2.0);
            let res = drag::aggregate_lbm(&pos, &r, args.resolution, b, mu, &p)?;
            for run in &res.runs {
                warn(&out, run);
            }
            let mlups = res.runs.iter().map(|r| r.mlups).sum::<f64>() / 3.0;
            (
                res.friction,
                res.rh_m,
                mlups,
                serde_json::to_value(&res).unwrap_or_default(),
            )
        }
        Method::Rpy => {
            let res = drag::rpy::friction(&pos, &r, mu);
            let rh = drag::rh_from_friction(&res.friction, mu)
                .ok_or_else(|| Error::Internal("singular RPY friction".into()))?;
            let m = res.friction;
            let arr = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
            (arr, rh, 0.0, json!({ "cg_iterations": res.iterations }))
        }
        Method::Kr | Method::Auto => {
            let rh = drag::kr::hydrodynamic_radius(&pos, &r);
            let m = Matrix3::identity() * (6.0 * PI * mu * rh);
            let arr = std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
            (arr, rh, 0.0, json!({}))
        }
    };
    let name = format!("{method:?}").to_lowercase();
    out.say(format!(
        "aggregate {} ({} primaries), {name}: Rh = {:.5e} m, Rh/a = {:.4}",
        path.display(),
        pos.len(),
        rh,
        rh * pos.len() as f64 / r.iter().sum::<f64>()
    ));
    p.progress.finish_and_clear();
    out.summary(&json!({
        "problem": "aggregate", "file": path.display().to_string(), "n": pos.len(),
        "rh_m": rh, "friction_tensor": xi, "viscosity_pa_s": mu,
        "resolution": args.resolution, "method": name,
        "wall_seconds": t0.elapsed().as_secs_f64(), "mlups": mlups, "detail": detail,
    }))
}
