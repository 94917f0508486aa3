//! `comminute pbe`: population balance of breakage with analytic kernels.

use crate::error::{Error, Result};
use crate::io::AtomicDir;
use crate::output::Output;
use crate::pbe::{
    analytic, integrate, kernels, psd, simulate, Grid, Initial, Scheme, Settings, Stats,
};
use clap::Args;
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;
use std::time::Instant;

/// Arguments of `comminute pbe`.
#[derive(Debug, Args)]
pub struct PbeArgs {
    /// Selection rate: `power:k=K,a=A` for S = k x^a (1/s, x the coordinate below).
    #[arg(long, default_value = "power:k=1,a=1")]
    pub rate: String,
    /// Breakage function: `binary-uniform` (b = 2/y), `power:nu=NU` (b = (nu+2) x^nu/y^(nu+1)),
    /// `austin:phi=F,gamma=G,beta=B` (cumulative mass phi (x/y)^gamma + (1-phi) (x/y)^beta).
    #[arg(long, default_value = "binary-uniform")]
    pub breakage: String,
    /// Initial distribution: `exp` (n0 = exp(-x)), `delta:x=X` (one particle of mass X),
    /// `lognormal:x50=UM,sigma=S` (mass distribution, median diameter in micrometres, S the
    /// standard deviation of ln d) or `csv:FILE` (rows size_um,mass_fraction). exp and delta use
    /// the dimensionless coordinate x; lognormal and CSV the particle volume in m^3.
    #[arg(long, default_value = "exp")]
    pub initial: String,
    /// Output times (s), ascending, comma-separated.
    #[arg(long, value_delimiter = ',', required = true)]
    pub times: Vec<f64>,
    /// Grid ratio r = x_{i+1}/x_i of the mass (volume) coordinate, > 1.
    #[arg(long = "grid-ratio", default_value_t = 2f64.powf(0.25))]
    pub grid_ratio: f64,
    /// Discretisation: `fixed-pivot` or `cell-average`.
    #[arg(long, default_value = "fixed-pivot")]
    pub scheme: String,
    /// Smallest pivot: x for exp/delta, diameter in micrometres for lognormal/CSV (default: the
    /// finest size of the start / 100 in diameter, 1e-8 x_max for exp/delta).
    #[arg(long = "x-min")]
    pub x_min: Option<f64>,
    /// Largest pivot, units as --x-min (default: the coarsest size of the start).
    #[arg(long = "x-max")]
    pub x_max: Option<f64>,
    /// Relative tolerance of the time integration (local error per class mass).
    #[arg(long, default_value_t = 1e-4)]
    pub tol: f64,
    /// Extrapolation order of the integrator (2 ... 8).
    #[arg(long, default_value_t = 6)]
    pub order: usize,
    /// Net specific power input to the product (W per kg of solids): when given, each output
    /// time also gets its specific energy `E_m = P_m t` (kJ/kg), to plot x50 against E_m.
    #[arg(long = "specific-power")]
    pub specific_power_w_kg: Option<f64>,
    /// Output directory for psd.csv, moments.csv, summary.json and q3.svg (replaced atomically).
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// One output time in the summary.
#[derive(Debug, Serialize)]
struct TimeRecord {
    t_s: f64,
    m0: f64,
    m1: f64,
    mass_rel_change: f64,
    x10: f64,
    x50: f64,
    x90: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    d10_um: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    d50_um: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    d90_um: Option<f64>,
    min_number: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    specific_energy_kj_kg: Option<f64>,
    m0_exact: Option<f64>,
    m0_rel_error: Option<f64>,
}

#[derive(Debug, Serialize)]
struct GridRecord {
    ratio: f64,
    classes: usize,
    x_min: f64,
    x_max: f64,
}

#[derive(Debug, Serialize)]
struct Summary {
    command: &'static str,
    coordinate: &'static str,
    scheme: Scheme,
    rate: kernels::PowerLawRate,
    breakage: String,
    initial: String,
    grid: GridRecord,
    settings: Settings,
    stats: Stats,
    times: Vec<TimeRecord>,
    analytic_reference: Option<&'static str>,
    /// What looks like a mistake in the input (a rate that breaks nothing).
    warnings: Vec<String>,
    out_dir: Option<String>,
    wall_seconds: f64,
}

/// Runs `comminute pbe`.
pub fn run(args: PbeArgs, out: Output) -> Result<()> {
    let t0 = Instant::now();
    let rate = kernels::parse_rate(&args.rate)?;
    let breakage = kernels::parse_breakage(&args.breakage)?;
    let initial = Initial::parse(&args.initial)?;
    let scheme = Scheme::parse(&args.scheme)?;
    integrate::check_times(&args.times)?;
    if let Some(p) = args.specific_power_w_kg {
        if !(p.is_finite() && p >= 0.0) {
            return Err(Error::input(format!(
                "--specific-power {p}: need a finite power >= 0 W/kg"
            )));
        }
    }
    let physical = initial.is_physical();
    let to_x = |v: f64, flag: &str| -> Result<f64> {
        if !(v.is_finite() && v > 0.0) {
            return Err(Error::input(format!(
                "{flag} {v}: must be a finite number > 0"
            )));
        }
        Ok(if physical {
            psd::volume_of_diameter_um(v)
        } else {
            v
        })
    };
    let (lo, hi) = initial.support();
    let x_max = match args.x_max {
        Some(v) => to_x(v, "--x-max")?,
        None => hi,
    };
    let x_min = match args.x_min {
        Some(v) => to_x(v, "--x-min")?,
        None if physical => lo * 1e-6,
        None => x_max * 1e-8,
    };
    let grid = Grid::geometric(x_min, x_max, args.grid_ratio)?;
    let n0 = initial.project(&grid);
    let settings = Settings {
        rtol: args.tol,
        columns: args.order,
        ..Settings::default()
    };
    let warnings = negligible_rate_warning(&grid, &rate, &n0, &args.times, physical)
        .into_iter()
        .collect::<Vec<_>>();
    for w in &warnings {
        out.say(format!("warning: {w}"));
    }
    let run = simulate(&grid, &rate, &breakage, scheme, &n0, &args.times, settings)?;
    for (t, n) in args.times.iter().zip(&run.states) {
        if let Some(i) = n.iter().position(|v| !v.is_finite()) {
            return Err(Error::Internal(format!(
                "pbe: the number in class {i} is not finite at t = {t} s"
            )));
        }
    }
    let mass0 = grid.moments01(&n0).1;
    let binary = breakage == kernels::PowerSumBreakage::binary_uniform();
    let records: Vec<TimeRecord> = args
        .times
        .iter()
        .zip(&run.states)
        .map(|(&t, n)| {
            let (m0, m1) = grid.moments01(n);
            let q = |p| psd::quantile(&grid, n, p);
            let (x10, x50, x90) = (q(0.1), q(0.5), q(0.9));
            let d = |x: f64| physical.then(|| psd::diameter_um_of_volume(x));
            let exact = if binary {
                analytic::m0(&initial, rate.k, rate.a, t)
            } else {
                None
            };
            TimeRecord {
                t_s: t,
                m0,
                m1,
                mass_rel_change: m1 / mass0 - 1.0,
                x10,
                x50,
                x90,
                d10_um: d(x10),
                d50_um: d(x50),
                d90_um: d(x90),
                min_number: n.iter().cloned().fold(f64::INFINITY, f64::min),
                specific_energy_kj_kg: args.specific_power_w_kg.map(|p| p * t / 1e3),
                m0_exact: exact,
                m0_rel_error: exact.map(|e| m0 / e - 1.0),
            }
        })
        .collect();
    let mut msg = format!(
        "pbe: {} classes (ratio {:.4}), {:?}, {} steps ({} rejected, {} solves)\n{:>10} {:>14} \
         {:>14} {:>12} {:>12}\n",
        grid.len(),
        grid.ratio(),
        scheme,
        run.stats.steps,
        run.stats.rejected,
        run.stats.solves,
        "t (s)",
        "m0",
        "m1",
        if physical { "d50 (um)" } else { "x50" },
        "m0 rel err"
    );
    for r in &records {
        let _ = writeln!(
            msg,
            "{:>10.4} {:>14.8e} {:>14.8e} {:>12.4e} {:>12}",
            r.t_s,
            r.m0,
            r.m1,
            r.d50_um.unwrap_or(r.x50),
            r.m0_rel_error
                .map(|e| format!("{e:.3e}"))
                .unwrap_or_else(|| "-".into())
        );
    }
    out.say(msg.trim_end());
    let mut summary = Summary {
        command: "pbe",
        coordinate: if physical {
            "particle volume x (m^3); sizes d in micrometres"
        } else {
            "dimensionless mass x of the analytic cases"
        },
        scheme,
        rate,
        breakage: args.breakage.clone(),
        initial: initial.label(),
        grid: GridRecord {
            ratio: grid.ratio(),
            classes: grid.len(),
            x_min: grid.x(0),
            x_max: grid.x(grid.len() - 1),
        },
        settings,
        stats: run.stats,
        times: records,
        analytic_reference: (binary && analytic::m0(&initial, rate.k, rate.a, 0.0).is_some())
            .then_some("Ziff & McGrady 1985 (b = 2/y; S = k x or k x^2; exp or delta start)"),
        warnings,
        out_dir: None,
        wall_seconds: 0.0,
    };
    if let Some(dir_path) = &args.out {
        let csv_input = args.initial.strip_prefix("csv:").map(std::path::Path::new);
        let dir = AtomicDir::new(dir_path, csv_input.as_slice())?;
        dir.write(
            "psd.csv",
            psd_csv(&grid, &args.times, &run.states, physical).as_bytes(),
        )?;
        dir.write(
            "moments.csv",
            moments_csv(&summary.times, physical).as_bytes(),
        )?;
        let curves: Vec<_> = std::iter::once(&0.0)
            .chain(&args.times)
            .zip(std::iter::once(&n0).chain(&run.states))
            .map(|(t, n)| (format!("t = {t} s"), q3_points(&grid, n, physical)))
            .collect();
        let svg = crate::pbe::plot::q3_svg(
            &format!("comminute pbe: {}, {}", args.rate, args.breakage),
            if physical { "d (um)" } else { "x" },
            &curves,
        )?;
        dir.write("q3.svg", svg.as_bytes())?;
        summary.out_dir = Some(dir_path.display().to_string());
        summary.wall_seconds = t0.elapsed().as_secs_f64();
        let json = serde_json::to_string_pretty(&summary)
            .map_err(|e| Error::Internal(format!("summary: {e}")))?;
        dir.write("summary.json", json.as_bytes())?;
        let path = dir.commit()?;
        out.say(format!("wrote {}", path.display()));
    }
    summary.wall_seconds = t0.elapsed().as_secs_f64();
    out.summary(&summary)
}

/// A warning when the rate breaks less than a millionth of any class that holds mass by the
/// last output time (`S(x) t_end < 1e-6`): usually `k` given for the wrong coordinate (a
/// lognormal or CSV start puts x in m^3, where `k x^a` with `a > 0` is tiny).
fn negligible_rate_warning(
    grid: &Grid,
    rate: &kernels::PowerLawRate,
    n0: &[f64],
    times: &[f64],
    physical: bool,
) -> Option<String> {
    let t_end = times.iter().cloned().fold(0.0, f64::max);
    let (mut s_max, mut x_at) = (0.0f64, 0.0);
    for (i, &n) in n0.iter().enumerate() {
        let s = kernels::SelectionRate::rate(rate, grid.x(i));
        if n > 0.0 && s > s_max {
            (s_max, x_at) = (s, grid.x(i));
        }
    }
    if t_end <= 0.0 || s_max * t_end >= 1e-6 {
        return None;
    }
    let coordinate = if physical {
        format!(
            "x is the particle volume in m^3 (the largest rate at x = {:.3e} m^3, d = {:.3} um)",
            x_at,
            psd::diameter_um_of_volume(x_at)
        )
    } else {
        format!("x is the dimensionless mass (the largest rate at x = {x_at:.3e})")
    };
    Some(format!(
        "--rate {}: S = k x^a is at most {s_max:.3e} 1/s where the start holds mass, so by t = \
         {t_end} s less than 1e-6 of any class breaks; {coordinate}",
        rate_label(rate)
    ))
}

fn rate_label(r: &kernels::PowerLawRate) -> String {
    format!("power:k={},a={}", r.k, r.a)
}

/// `(size, q3 per ln x)` at the pivots; size is d in micrometres for physical starts.
fn q3_points(grid: &Grid, n: &[f64], physical: bool) -> Vec<(f64, f64)> {
    let total = grid.moments01(n).1;
    (0..grid.len())
        .map(|i| {
            let q3 = grid.x(i) * n[i] / total / (grid.hi(i) / grid.lo_log(i)).ln();
            let s = if physical {
                psd::diameter_um_of_volume(grid.x(i))
            } else {
                grid.x(i)
            };
            (s, q3)
        })
        .collect()
}

/// PSD(t): one row per output time and class.
fn psd_csv(grid: &Grid, times: &[f64], states: &[Vec<f64>], physical: bool) -> String {
    let mut s = String::from(if physical {
        "t_s,class,x_m3,d_um,number,mass_fraction,Q3,q3_per_ln_x\n"
    } else {
        "t_s,class,x,number,mass_fraction,Q3,q3_per_ln_x\n"
    });
    let mut q3cum = vec![0.0; grid.len()];
    for (t, n) in times.iter().zip(states) {
        psd::cumulative_mass(grid, n, &mut q3cum);
        let q3 = q3_points(grid, n, physical);
        let total = grid.moments01(n).1;
        for i in 0..grid.len() {
            let x = grid.x(i);
            let _ = write!(s, "{t},{i},{x:e},");
            if physical {
                let _ = write!(s, "{:e},", psd::diameter_um_of_volume(x));
            }
            let _ = writeln!(
                s,
                "{:e},{:e},{:e},{:e}",
                n[i],
                x * n[i] / total,
                q3cum[i],
                q3[i].1
            );
        }
    }
    s
}

/// Moments and quantiles over time.
fn moments_csv(records: &[TimeRecord], physical: bool) -> String {
    let mut s = String::from("t_s,m0,m1,x10,x50,x90");
    if physical {
        s.push_str(",d10_um,d50_um,d90_um");
    }
    let energy = records.iter().any(|r| r.specific_energy_kj_kg.is_some());
    if energy {
        s.push_str(",specific_energy_kj_kg");
    }
    s.push('\n');
    for r in records {
        let _ = write!(
            s,
            "{},{:e},{:e},{:e},{:e},{:e}",
            r.t_s, r.m0, r.m1, r.x10, r.x50, r.x90
        );
        if let (Some(a), Some(b), Some(c)) = (r.d10_um, r.d50_um, r.d90_um) {
            let _ = write!(s, ",{a:e},{b:e},{c:e}");
        }
        if let Some(e) = r.specific_energy_kj_kg {
            let _ = write!(s, ",{e:e}");
        }
        s.push('\n');
    }
    s
}
