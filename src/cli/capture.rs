//! `comminute capture`: the capture (stressing) probability between two approaching beads, one
//! case, or `comminute capture sweep` for a capture table.

use crate::capture::{self, CaptureCase, Settings, SpinAxis, Sweep};
use crate::error::{Error, Result};
use crate::output::Output;
use clap::{Args, Subcommand};
use serde_json::json;
use std::path::PathBuf;
use std::time::Instant;

/// One capture case (SI units: m, kg/m^3, m/s, Pa s, rad/s).
#[derive(Debug, Clone, Args)]
pub struct CaseArgs {
    /// Bead diameter d_GM (m).
    #[arg(long, default_value_t = CaptureCase::default().bead_diameter_m)]
    pub bead_diameter: f64,
    /// Bead density (kg/m^3).
    #[arg(long, default_value_t = CaptureCase::default().bead_density_kg_m3)]
    pub bead_density: f64,
    /// Relative speed of the beads at the start of the approach (m/s).
    #[arg(long, default_value_t = CaptureCase::default().velocity_m_s)]
    pub velocity: f64,
    /// Aggregate size x = 2 sqrt(5/3) Rg (m).
    #[arg(long, default_value_t = CaptureCase::default().size_m)]
    pub size: f64,
    /// Fractal dimension of the aggregate.
    #[arg(long, default_value_t = CaptureCase::default().df)]
    pub df: f64,
    /// Fractal prefactor.
    #[arg(long, default_value_t = CaptureCase::default().kf)]
    pub kf: f64,
    /// Primary radius (m).
    #[arg(long, default_value_t = CaptureCase::default().primary_radius_m)]
    pub primary_radius: f64,
    /// Rh/Rg of the aggregate (e.g. from a drag table); default: RPY of generated aggregates.
    #[arg(long)]
    pub rh_over_rg: Option<f64>,
    /// Fluid dynamic viscosity (Pa s).
    #[arg(long, default_value_t = CaptureCase::default().viscosity_pa_s)]
    pub viscosity: f64,
    /// Density of the primaries' material (kg/m^3).
    #[arg(long, default_value_t = CaptureCase::default().particle_density_kg_m3)]
    pub particle_density: f64,
    /// Fluid density (kg/m^3).
    #[arg(long, default_value_t = CaptureCase::default().fluid_density_kg_m3)]
    pub fluid_density: f64,
    /// Offset of the line of centres from the relative velocity over the bead diameter, [0, 1).
    #[arg(long, default_value_t = 0.0)]
    pub eccentricity: f64,
    /// Spin of each bead (rad/s), both in the same sense.
    #[arg(long, default_value_t = 0.0)]
    pub spin: f64,
    /// Spin axis: tangential (normal to the line of centres: sliding surfaces) or normal
    /// (about the line of centres: swirl).
    #[arg(long, value_enum, default_value_t = SpinAxis::Tangential)]
    pub spin_axis: SpinAxis,
    /// Closest gap of the beads, where they touch (m).
    #[arg(long, default_value_t = CaptureCase::default().min_gap_m)]
    pub min_gap: f64,
    /// Gap where the approach at --velocity starts, over the bead diameter.
    #[arg(long, default_value_t = CaptureCase::default().approach_gap_over_diameter)]
    pub approach_gap: f64,
    /// Dry restitution coefficient of the beads.
    #[arg(long, default_value_t = CaptureCase::default().dry_restitution)]
    pub dry_restitution: f64,
    /// Bead Stokes number below which beads do not rebound.
    #[arg(long, default_value_t = CaptureCase::default().critical_stokes)]
    pub critical_stokes: f64,
    /// Monte Carlo samples (plain sampling; ignored with --precision).
    #[arg(long, default_value_t = 2000)]
    pub samples: usize,
    /// Sample until the half-width of the 95 % interval is at most this fraction of P_S
    /// (stratified sampling), e.g. 0.05.
    #[arg(long)]
    pub precision: Option<f64>,
    /// Most samples of one case with --precision.
    #[arg(long, default_value_t = capture::Precision::default().max_samples)]
    pub max_samples: usize,
    /// Seed of the start positions.
    #[arg(long, default_value_t = 1)]
    pub seed: u64,
    /// Time step as a fraction of the gap closing time, (0, 0.5].
    #[arg(long, default_value_t = Settings::default().time_step)]
    pub time_step: f64,
    /// Sampled radius over sqrt(R x), minus 1 (the margin around the active volume), [0, 2].
    #[arg(long, default_value_t = Settings::default().margin)]
    pub margin: f64,
    /// Centre gap at which the aggregates start, over x (>= 1; 1 = the V_act convention).
    #[arg(long, default_value_t = Settings::default().start_gap_over_size)]
    pub start_gap: f64,
}

impl CaseArgs {
    /// The case these flags describe.
    pub fn case(&self) -> CaptureCase {
        CaptureCase {
            bead_diameter_m: self.bead_diameter,
            bead_density_kg_m3: self.bead_density,
            velocity_m_s: self.velocity,
            size_m: self.size,
            df: self.df,
            viscosity_pa_s: self.viscosity,
            particle_density_kg_m3: self.particle_density,
            fluid_density_kg_m3: self.fluid_density,
            eccentricity: self.eccentricity,
            bead_spin_rad_s: self.spin,
            spin_axis: self.spin_axis,
            kf: self.kf,
            primary_radius_m: self.primary_radius,
            rh_over_rg: self.rh_over_rg,
            min_gap_m: self.min_gap,
            approach_gap_over_diameter: self.approach_gap,
            dry_restitution: self.dry_restitution,
            critical_stokes: self.critical_stokes,
        }
    }

    /// Fixed samples, or stratified to `--precision`.
    pub fn sampling(&self) -> capture::Sampling {
        match self.precision {
            None => capture::Sampling::Fixed(self.samples),
            Some(r) => capture::Sampling::Precision(capture::Precision {
                relative_half_width: r,
                max_samples: self.max_samples,
                ..Default::default()
            }),
        }
    }

    /// The numerical settings.
    pub fn settings(&self) -> Settings {
        Settings {
            time_step: self.time_step,
            margin: self.margin,
            start_gap_over_size: self.start_gap,
        }
    }
}

/// Arguments of `comminute capture`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true)]
pub struct CaptureArgs {
    /// `sweep`: a capture table over lists of values.
    #[command(subcommand)]
    pub sub: Option<CaptureSub>,
    /// The case.
    #[command(flatten)]
    pub case: CaseArgs,
}

/// Subcommands of `comminute capture`.
#[derive(Debug, Subcommand)]
pub enum CaptureSub {
    /// Every combination of the listed values (comma-separated; an axis not given keeps the
    /// single-case flag's value) -> a capture table (CSV) and a P_S vs Stokes number plot.
    Sweep(Box<SweepArgs>),
}

/// Arguments of `comminute capture sweep`.
#[derive(Debug, Args)]
pub struct SweepArgs {
    /// The base case.
    #[command(flatten)]
    pub case: CaseArgs,
    /// Relative bead speeds (m/s).
    #[arg(long, value_delimiter = ',')]
    pub velocities: Vec<f64>,
    /// Aggregate sizes (m).
    #[arg(long, value_delimiter = ',')]
    pub sizes: Vec<f64>,
    /// Fractal dimensions.
    #[arg(long, value_delimiter = ',')]
    pub dfs: Vec<f64>,
    /// Viscosities (Pa s).
    #[arg(long, value_delimiter = ',')]
    pub viscosities: Vec<f64>,
    /// Bead diameters (m).
    #[arg(long, value_delimiter = ',')]
    pub bead_diameters: Vec<f64>,
    /// Particle densities (kg/m^3).
    #[arg(long, value_delimiter = ',')]
    pub particle_densities: Vec<f64>,
    /// Eccentricities.
    #[arg(long, value_delimiter = ',')]
    pub eccentricities: Vec<f64>,
    /// Bead spins (rad/s).
    #[arg(long, value_delimiter = ',')]
    pub spins: Vec<f64>,
    /// Capture table to write (CSV, replaced atomically); its provenance (version, base case,
    /// axes, samples, seed, settings) goes beside it as `<name>.meta.json`.
    #[arg(long)]
    pub out: PathBuf,
    /// P_S vs particle Stokes number plot (SVG), one curve per combination of the axes other
    /// than the velocity.
    #[arg(long)]
    pub plot: Option<PathBuf>,
}

/// Runs `comminute capture`.
pub fn run(args: CaptureArgs, out: Output) -> Result<()> {
    match args.sub {
        Some(CaptureSub::Sweep(s)) => run_sweep(*s, out),
        None => run_case(&args.case, out),
    }
}

/// Monte Carlo samples of the capture model per second assumed for the cost estimates (one
/// fast core; a sample is one trajectory of the aggregate in the squeeze flow).
const SAMPLES_PER_S: f64 = 2e4;

/// Refuses a capture run of `samples` samples in each of `cases` cases beyond the bounds of
/// [`crate::cost`].
fn check_cost(samples: usize, cases: usize, out: Output) -> Result<()> {
    let total = samples as f64 * cases as f64;
    crate::cost::check(
        &crate::cost::Estimate {
            what: format!("{cases} capture case(s) x {samples} samples"),
            seconds: total / SAMPLES_PER_S,
            bytes: 0.0,
        },
        "--samples",
        out.yes,
        out,
    )
}

fn run_case(a: &CaseArgs, out: Output) -> Result<()> {
    let t0 = Instant::now();
    let case = a.case();
    let sampling = a.sampling();
    check_cost(sampling.max_samples(), 1, out)?;
    let e = capture::estimate_by(&case, &sampling, a.seed, &a.settings())?;
    let wall = t0.elapsed().as_secs_f64();
    out.say(format!(
        "capture: d {} m, v {} m/s, x {} m, Df {}, mu {} Pa s\n  \
         P_S = {:.4} [{:.4}, {:.4}] (95 %), {} of {} samples captured (sampled volume {:.3} V_act)\n  \
         particle St = {:.4e} (tau {:.3e} s, Rh {:.3e} m, m {:.3e} kg, N {:.0}), bead St = {:.2}, \
         e_wet = {:.3}\n  gap closes to x: {}, closest gap {:.3e} m, geometric limit {:.4}, \
         energy share {:.4}; {:.2} s",
        case.bead_diameter_m,
        case.velocity_m_s,
        case.size_m,
        case.df,
        case.viscosity_pa_s,
        e.p_s,
        e.p_s_ci95[0],
        e.p_s_ci95[1],
        e.captured,
        e.samples,
        e.sample_volume_over_active,
        e.stokes_number,
        e.particle.relaxation_time_s,
        e.particle.rh_m,
        e.particle.mass_kg,
        e.particle.n_primaries,
        e.bead_stokes_number,
        e.wet_restitution,
        e.reaches_size,
        e.closest_gap_m,
        e.p_s_geometric,
        e.energy_share_mean,
        wall
    ));
    if e.captured_near_margin > 0.05 {
        out.say(format!(
            "warning: {:.0} % of the captured samples started in the outer 10 % of the sampled \
             radius: raise --margin",
            100.0 * e.captured_near_margin
        ));
    }
    out.summary(&json!({
        "p_s": e.p_s, "p_s_ci95": e.p_s_ci95, "stokes_number": e.stokes_number,
        "energy_share_mean": e.energy_share_mean, "samples": e.samples, "seed": a.seed,
        "case": case, "settings": a.settings(), "detail": e, "wall_seconds": wall,
    }))
}

fn run_sweep(s: SweepArgs, out: Output) -> Result<()> {
    let t0 = Instant::now();
    let sweep = Sweep {
        velocities_m_s: s.velocities.clone(),
        sizes_m: s.sizes.clone(),
        dfs: s.dfs.clone(),
        viscosities_pa_s: s.viscosities.clone(),
        bead_diameters_m: s.bead_diameters.clone(),
        particle_densities_kg_m3: s.particle_densities.clone(),
        eccentricities: s.eccentricities.clone(),
        spins_rad_s: s.spins.clone(),
    };
    let base = s.case.case();
    let cases = sweep.cases(&base);
    for c in &cases {
        c.validate()?;
    }
    let sampling = s.case.sampling();
    if let capture::Sampling::Precision(p) = &sampling {
        p.validate()?;
    }
    check_cost(sampling.max_samples(), cases.len(), out)?;
    if let Some(p) = &s.plot {
        if p.extension().and_then(|e| e.to_str()) != Some("svg") {
            return Err(Error::input(format!(
                "--plot {}: the plot is SVG, name it *.svg",
                p.display()
            )));
        }
    }
    let meta_path = s.out.with_extension("meta.json");
    crate::io::atomic::prepare_file("--out", &s.out)?;
    if let Some(p) = &s.plot {
        crate::io::atomic::prepare_file("--plot", p)?;
    }
    let pb = out.progress(cases.len() as u64, "cases");
    let rows = capture::sweep(&cases, &sampling, s.case.seed, &s.case.settings(), &|| {
        pb.inc(1)
    })?;
    pb.finish_and_clear();
    let csv = capture::table::to_csv(&rows);
    let wall = t0.elapsed().as_secs_f64();
    // Provenance beside the table: toolkit version, base case, axes, samples, seed, settings.
    let meta = json!({
        "table": "capture", "toolkit": concat!("comminute ", env!("CARGO_PKG_VERSION")),
        "columns_unit": "SI, in the column names", "p_s_reference_volume": "(pi/4) d x^2",
        "base_case": base, "samples": s.case.samples, "sampling": sampling, "seed": s.case.seed,
        "settings": s.case.settings(), "cases": rows.len(), "wall_seconds": wall,
        "axes": {
            "velocity_m_s": s.velocities, "size_m": s.sizes, "df": s.dfs,
            "viscosity_pa_s": s.viscosities, "bead_diameter_m": s.bead_diameters,
            "particle_density_kg_m3": s.particle_densities,
            "eccentricity": s.eccentricities, "bead_spin_rad_s": s.spins,
        },
    });
    let meta_text = serde_json::to_string_pretty(&meta)
        .map_err(|e| Error::Internal(format!("table provenance: {e}")))?;
    let mut files: Vec<(&std::path::Path, Vec<u8>)> = vec![
        (&meta_path, meta_text.into_bytes()),
        (&s.out, csv.into_bytes()),
    ];
    if let Some(p) = &s.plot {
        // One curve per combination of everything but the velocity.
        let mut groups: Vec<(String, Vec<&capture::TableRow>)> = Vec::new();
        for r in &rows {
            let c = &r.case;
            let label = format!(
                "d {:.2e} x {:.2e} Df {} mu {:.1e} rho {} e {} w {}",
                c.bead_diameter_m,
                c.size_m,
                c.df,
                c.viscosity_pa_s,
                c.particle_density_kg_m3,
                c.eccentricity,
                c.bead_spin_rad_s
            );
            match groups.iter_mut().find(|g| g.0 == label) {
                Some(g) => g.1.push(r),
                None => groups.push((label, vec![r])),
            }
        }
        let svg =
            capture::table::plot_svg("capture probability vs particle Stokes number", &groups)?;
        files.push((p, svg.into_bytes()));
    }
    let views: Vec<(&std::path::Path, &[u8])> =
        files.iter().map(|(p, b)| (*p, b.as_slice())).collect();
    crate::io::atomic::write_all_atomic(&views)?;
    out.say(format!(
        "capture table: {} cases x {} samples in {:.2} s -> {}",
        rows.len(),
        s.case.samples,
        wall,
        s.out.display()
    ));
    out.summary(&json!({
        "cases": rows.len(), "samples": s.case.samples, "seed": s.case.seed,
        "table": s.out.display().to_string(), "wall_seconds": wall,
        "rows": rows.iter().map(|r| json!({
            "velocity_m_s": r.case.velocity_m_s, "size_m": r.case.size_m, "df": r.case.df,
            "viscosity_pa_s": r.case.viscosity_pa_s, "p_s": r.estimate.p_s,
            "p_s_ci95": r.estimate.p_s_ci95, "stokes_number": r.estimate.stokes_number,
        })).collect::<Vec<_>>(),
    }))
}
