//! `comminute aggregate`: generate and characterise an ensemble of fractal aggregates.

use crate::error::{Error, Result};
use crate::io::{vtk::spheres_vtk, AtomicDir};
use crate::output::Output;
use aggregates::characterise::self_similar_range;
use aggregates::{
    characterise, contacts, ensemble_fit, generate, mass_radius_slope, FractalParams,
};
use clap::Args;
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Default primary radius (m).
pub const DEFAULT_RADIUS_M: f64 = 1e-7;
/// Smallest N for which the per-aggregate mass-radius slope is computed (below it there is no
/// self-similar range to fit).
pub const SLOPE_FROM_N: usize = 500;

/// Arguments of `comminute aggregate`.
#[derive(Debug, Args)]
pub struct AggregateArgs {
    /// Fractal dimension Df, in (1, 3] (tested 1.4 ... 3.0).
    #[arg(long, allow_hyphen_values = true)]
    pub df: f64,
    /// Fractal prefactor kf > 0 (tested 0.8 ... 2.5); refers to the point-mass, mass-weighted Rg.
    #[arg(long, allow_hyphen_values = true)]
    pub kf: f64,
    /// Primaries per aggregate; a comma-separated list makes an ensemble over several sizes
    /// (needed for the ensemble fit of Df and kf).
    #[arg(
        short = 'n',
        long = "primaries",
        value_delimiter = ',',
        required = true
    )]
    pub n: Vec<usize>,
    /// Aggregates per size.
    #[arg(long, default_value_t = 1)]
    pub count: usize,
    /// Seed of the random streams (aggregate k always gets the same stream).
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Geometric-mean primary radius a in metres.
    #[arg(long, default_value_t = DEFAULT_RADIUS_M, allow_hyphen_values = true)]
    pub radius: f64,
    /// Geometric standard deviation of the lognormal primary radii (1 = monodisperse).
    #[arg(long = "sigma-g", default_value_t = 1.0, allow_hyphen_values = true)]
    pub sigma_g: f64,
    /// Controlled overlap of touching primaries, centre distance (1 - overlap)(ri + rj).
    #[arg(long, default_value_t = 0.0, allow_hyphen_values = true)]
    pub overlap: f64,
    /// Output directory (created; replaced atomically when the run completes).
    #[arg(long)]
    pub out: PathBuf,
    /// Also write legacy VTK files (spheres with radius, contacts as lines) for ParaView.
    #[arg(long)]
    pub vtk: bool,
}

#[derive(Debug, Serialize)]
struct AggregateRecord {
    index: usize,
    file: Option<String>,
    contacts_file: Option<String>,
    n: usize,
    attempts: u32,
    error: Option<String>,
    characterisation: Option<aggregates::Characterisation>,
    kf_relative_error: Option<f64>,
    mass_radius_slope: Option<f64>,
    mass_radius_range_a: Option<[f64; 2]>,
    /// Pair-correlation integral (r/a, C(r)) for the structure plot (first few aggregates).
    #[serde(skip)]
    curve: Option<Vec<(f64, f64)>>,
}

/// Aggregates drawn in `structure.svg`.
const PLOTTED: usize = 4;

#[derive(Debug, Serialize)]
struct Ensemble {
    requested: usize,
    generated: usize,
    failed: usize,
    success_rate: f64,
    kf_mean: Option<f64>,
    kf_max_relative_error: Option<f64>,
    rg_mean_m: Option<f64>,
    coordination_mean: Option<f64>,
    anisotropy_mean: Option<f64>,
    fitted_df: Option<f64>,
    fitted_kf: Option<f64>,
    fit_r_squared: Option<f64>,
    fit_note: &'static str,
}

#[derive(Debug, Serialize)]
struct Summary {
    command: &'static str,
    out_dir: String,
    rg_convention: &'static str,
    target: Target,
    aggregates: Vec<AggregateRecord>,
    ensemble: Ensemble,
    wall_seconds: f64,
}

#[derive(Debug, Serialize)]
struct Target {
    df: f64,
    kf: f64,
    n: Vec<usize>,
    count_per_size: usize,
    radius_m: f64,
    sigma_g: f64,
    overlap: f64,
    seed: u64,
}

/// Most aggregates one run generates (each is a file).
const MAX_AGGREGATES: f64 = 1e6;
/// Primaries placed per second assumed for the cost estimates (one fast core).
const PRIMARIES_PER_S: f64 = 2e5;

/// Runs `comminute aggregate`.
pub fn run(args: AggregateArgs, out: Output) -> Result<()> {
    let t0 = Instant::now();
    if args.count == 0 {
        return Err(Error::input("--count 0: need at least one aggregate"));
    }
    let params: Vec<FractalParams> = args
        .n
        .iter()
        .map(|&n| FractalParams {
            df: args.df,
            kf: args.kf,
            n,
            radius_m: args.radius,
            sigma_g: args.sigma_g,
            overlap: args.overlap,
        })
        .collect();
    for p in &params {
        p.validate()?;
        if p.n < 3 {
            return Err(Error::input(format!(
                "-n = {}: one or two primaries cannot follow N = kf (Rg/a)^Df (their Rg is fixed \
                 by their size: 0 for one, the half distance for two); give -n 3 or more",
                p.n
            )));
        }
    }
    let aggregates = args.count as f64 * params.len() as f64;
    if aggregates > MAX_AGGREGATES {
        return Err(Error::input(format!(
            "--count {}: {aggregates:e} aggregates, more than the {MAX_AGGREGATES:e} one run \
             writes (a file each); split the ensemble into several runs",
            args.count
        )));
    }
    let primaries: f64 = params.iter().map(|p| p.n as f64 * args.count as f64).sum();
    crate::cost::check(
        &crate::cost::Estimate {
            what: format!("{aggregates} aggregates of {primaries:e} primaries in all"),
            seconds: primaries / PRIMARIES_PER_S,
            bytes: 0.0,
        },
        "--count, -n",
        out.yes,
        out,
    )?;
    let jobs: Vec<(usize, FractalParams)> = params
        .iter()
        .flat_map(|p| std::iter::repeat_n(*p, args.count))
        .enumerate()
        .collect();
    let dir = AtomicDir::new(&args.out, &[])?;
    let pb = out.progress(jobs.len() as u64, "aggregates");
    use rayon::prelude::*;
    let results: Vec<Result<AggregateRecord>> = jobs
        .par_iter()
        .map(|(k, p)| {
            let rec = one(*k, p, args.seed, &dir, args.vtk);
            pb.inc(1);
            rec
        })
        .collect();
    pb.finish_and_clear();
    let records = results.into_iter().collect::<Result<Vec<_>>>()?;
    let ok: Vec<&aggregates::Characterisation> = records
        .iter()
        .filter_map(|r| r.characterisation.as_ref())
        .collect();
    if ok.is_empty() {
        let why = records
            .iter()
            .find_map(|r| r.error.clone())
            .unwrap_or_default();
        return Err(Error::input(format!(
            "no aggregate could be generated: {why}"
        )));
    }
    let mean = |f: &dyn Fn(&aggregates::Characterisation) -> Option<f64>| {
        let v: Vec<f64> = ok.iter().filter_map(|c| f(c)).collect();
        (!v.is_empty()).then(|| v.iter().sum::<f64>() / v.len() as f64)
    };
    let fit = ensemble_fit(&ok.iter().map(|c| (*c).clone()).collect::<Vec<_>>());
    let ensemble = Ensemble {
        requested: records.len(),
        generated: ok.len(),
        failed: records.len() - ok.len(),
        success_rate: ok.len() as f64 / records.len() as f64,
        kf_mean: mean(&|c| c.kf_measured),
        kf_max_relative_error: records
            .iter()
            .filter_map(|r| r.kf_relative_error)
            .reduce(f64::max),
        rg_mean_m: mean(&|c| Some(c.rg_m)),
        coordination_mean: mean(&|c| Some(c.coordination)),
        anisotropy_mean: mean(&|c| Some(c.anisotropy)),
        fitted_df: fit.map(|f| f.0),
        fitted_kf: fit.map(|f| f.1),
        fit_r_squared: fit.map(|f| f.2),
        fit_note: if fit.is_some() {
            "least squares of ln N on ln(Rg/a) over the ensemble"
        } else {
            "one size only: give several sizes with -n N1,N2,... to fit Df and kf"
        },
    };
    let summary = Summary {
        command: "aggregate",
        out_dir: args.out.display().to_string(),
        rg_convention: "point-mass, mass-weighted Rg (no 3/5 r^2 term); kf refers to it; \
                        a = geometric-mean primary radius",
        target: Target {
            df: args.df,
            kf: args.kf,
            n: args.n.clone(),
            count_per_size: args.count,
            radius_m: args.radius,
            sigma_g: args.sigma_g,
            overlap: args.overlap,
            seed: args.seed,
        },
        aggregates: records,
        ensemble,
        wall_seconds: t0.elapsed().as_secs_f64(),
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    dir.write("summary.json", json.as_bytes())?;
    let mut curves: Vec<crate::plot::Curve> = summary
        .aggregates
        .iter()
        .filter_map(|r| {
            Some((
                format!("aggregate {} (N = {})", r.index, r.n),
                r.curve.clone()?,
            ))
        })
        .collect();
    // Reference power law r^Df through the first curve at its middle point.
    if let Some((r0, c0)) = curves.first().and_then(|c| c.1.get(c.1.len() / 2).copied()) {
        let pts = curves[0]
            .1
            .iter()
            .map(|&(r, _)| (r, c0 * (r / r0).powf(args.df)))
            .collect();
        curves.push((format!("slope Df = {}", args.df), pts));
    }
    if !curves.is_empty() {
        let spec = crate::plot::PlotSpec {
            title: &format!("Pair-correlation integral, target Df = {}", args.df),
            x_label: "r / a",
            y_label: "pairs closer than r",
            x_scale: crate::plot::Scale::Log,
            y_scale: crate::plot::Scale::Log,
        };
        dir.write(
            "structure.svg",
            crate::plot::line_plot_svg(&spec, &curves)?.as_bytes(),
        )?;
    }
    let path = dir.commit()?;
    let e = &summary.ensemble;
    out.say(format!(
        "{} of {} aggregates generated (Df {}, kf {}), mean kf {:.4}, mean coordination {:.3}; \
         written to {}",
        e.generated,
        e.requested,
        args.df,
        args.kf,
        e.kf_mean.unwrap_or(f64::NAN),
        e.coordination_mean.unwrap_or(f64::NAN),
        path.display()
    ));
    out.summary(&summary)
}

fn one(
    k: usize,
    p: &FractalParams,
    seed: u64,
    dir: &AtomicDir,
    vtk: bool,
) -> Result<AggregateRecord> {
    let agg = match generate(p, seed, k as u64) {
        Ok(a) => a,
        Err(e @ aggregates::AggregateError::GenerationFailed { .. }) => {
            return Ok(AggregateRecord {
                index: k,
                file: None,
                contacts_file: None,
                n: p.n,
                attempts: aggregates::generate::MAX_ATTEMPTS,
                error: Some(e.to_string()),
                characterisation: None,
                kf_relative_error: None,
                mass_radius_slope: None,
                mass_radius_range_a: None,
                curve: None,
            })
        }
        Err(e) => return Err(e.into()),
    };
    let c = characterise(&agg);
    let pairs = contacts(&agg);
    let name = format!("aggregate_{k:04}.csv");
    let cname = format!("contacts_{k:04}.csv");
    let mut s = String::with_capacity(80 * agg.len());
    s.push_str("x_m,y_m,z_m,r_m\n");
    for (q, r) in agg.pos_m.iter().zip(&agg.r_m) {
        let _ = writeln!(s, "{:e},{:e},{:e},{:e}", q.x, q.y, q.z, r);
    }
    dir.write(&name, s.as_bytes())?;
    let mut s = String::with_capacity(16 * pairs.len());
    s.push_str("i,j\n");
    for (i, j) in &pairs {
        let _ = writeln!(s, "{i},{j}");
    }
    dir.write(&cname, s.as_bytes())?;
    if vtk {
        let v = spheres_vtk(
            &format!("comminute aggregate {k}"),
            &agg.pos_m,
            &agg.r_m,
            &pairs,
        );
        dir.write(&format!("aggregate_{k:04}.vtk"), v.as_bytes())?;
    }
    let (slope, range) = if agg.len() >= SLOPE_FROM_N {
        let range = self_similar_range(c.rg_m / c.a_m);
        let fit = mass_radius_slope(&agg, range[0], range[1], 12);
        (Some(fit.slope), Some(range))
    } else {
        (None, None)
    };
    let curve = (k < PLOTTED && agg.len() >= 8).then(|| {
        let rg_a = c.rg_m / c.a_m;
        mass_radius_slope(&agg, 1.5, (2.0 * rg_a).max(3.0), 24).points
    });
    Ok(AggregateRecord {
        curve,
        index: k,
        file: Some(name),
        contacts_file: Some(cname),
        n: agg.len(),
        attempts: agg.attempts,
        error: None,
        kf_relative_error: c
            .kf_measured
            .filter(|_| agg.len() >= 3)
            .map(|kf| (kf / p.kf - 1.0).abs()),
        characterisation: Some(c),
        mass_radius_slope: slope,
        mass_radius_range_a: range,
    })
}
