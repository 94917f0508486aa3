//! Assembling the tables of a complete sweep from its case records: the fracture and fragment
//! tables (Bernoulli and fragment fits), the drag table (with its lattice calibration), the
//! capture table and the compression tables, each with the sweep's provenance.

use super::cases::{
    enumerate, CaptureRecord, CaseRecord, CaseSpec, CompressionRecord, DragRecord, FractureRecord,
};
use super::config::Resolved;
use super::sweep::{case_path, xi_grid};
use crate::error::{Error, Result};
use crate::io::write_atomic;
use reduced_models::fit::{fit_bernoulli, fit_fragments};
use reduced_models::table::{FitRecord, Parameter};
use reduced_models::{Axis, Column, Provenance, Table};
use std::fmt::Write as _;
use std::path::Path;

fn read_records(res: &Resolved, dir: &Path) -> Result<Vec<(CaseSpec, CaseRecord)>> {
    enumerate(res)
        .into_iter()
        .enumerate()
        .map(|(i, spec)| {
            let p = case_path(dir, i, &spec);
            let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
            let rec: CaseRecord = serde_json::from_str(&text)
                .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
            Ok((spec, rec))
        })
        .collect()
}

impl From<reduced_models::TableError> for Error {
    fn from(e: reduced_models::TableError) -> Self {
        Error::Input(e.to_string())
    }
}

fn provenance(res: &Resolved, git_revision: Option<String>) -> Provenance {
    Provenance::now(
        "comminute tables build",
        env!("CARGO_PKG_VERSION"),
        git_revision,
        serde_json::to_value(&res.config).unwrap_or_default(),
        vec![res.config.seed],
    )
}

/// Writes the tables of a complete sweep; returns their names.
pub fn assemble(res: &Resolved, dir: &Path, git_revision: Option<String>) -> Result<Vec<String>> {
    let records = read_records(res, dir)?;
    let mut names = Vec::new();
    let fr: Vec<(usize, &FractureRecord)> = records
        .iter()
        .enumerate()
        .filter_map(|(i, (_, r))| match r {
            CaseRecord::Fracture(f) => Some((i, f)),
            _ => None,
        })
        .collect();
    if let Some((dfs, ns, ses)) = &res.fracture {
        fracture_tables(res, dir, &fr, dfs, ns, ses, git_revision.clone())?;
        names.extend(["fracture".to_string(), "fragments".to_string()]);
    }
    let dr: Vec<&DragRecord> = records
        .iter()
        .filter_map(|(_, r)| match r {
            CaseRecord::Drag(d) => Some(d),
            _ => None,
        })
        .collect();
    if let Some((dfs, ns)) = &res.drag {
        drag_table(res, dir, &dr, dfs, ns, git_revision.clone())?;
        names.push("drag".into());
    }
    let cr: Vec<&CaptureRecord> = records
        .iter()
        .filter_map(|(_, r)| match r {
            CaseRecord::Capture(c) => Some(c),
            _ => None,
        })
        .collect();
    if let Some(axes) = &res.capture {
        capture_table(res, dir, &cr, axes, git_revision.clone())?;
        names.push("capture".into());
    }
    let pr: Vec<(usize, &CompressionRecord)> = records
        .iter()
        .enumerate()
        .filter_map(|(i, (_, r))| match r {
            CaseRecord::Compression(c) => Some((i, c)),
            _ => None,
        })
        .collect();
    if let Some(axes) = &res.compression {
        compression_tables(res, dir, &pr, axes, git_revision)?;
        names.extend([
            "compression".to_string(),
            "compression_fragments".to_string(),
        ]);
    }
    Ok(names)
}

#[allow(clippy::too_many_arguments)]
fn fracture_tables(
    res: &Resolved,
    dir: &Path,
    fr: &[(usize, &FractureRecord)],
    dfs: &[f64],
    ns: &[f64],
    ses: &[f64],
    git_revision: Option<String>,
) -> Result<()> {
    let f = res
        .config
        .fracture
        .as_ref()
        .ok_or_else(|| Error::Internal("fracture tables without a study".into()))?;
    let strengths = &res.strength_pa;
    let mut table = Table::new(
        "fracture",
        "fracture probability P_B of an aggregate stressed between two beads, by bond strength, \
         fractal dimension, number of primaries and stress energy; p_b is the fitted curve (see \
         fits), p_b_observed the fraction of runs broken",
        vec![
            Axis::new("bond_strength", "Pa", strengths.clone(), true),
            Axis::new("df", "1", dfs.to_vec(), false),
            Axis::new("n_primaries", "1", ns.to_vec(), true),
            Axis::new("stress_energy", "J", ses.to_vec(), true),
        ],
        vec![
            Column::new("p_b", "1", "fitted fracture probability"),
            Column::new("p_b_observed", "1", "fraction of runs broken"),
            Column::new("runs", "1", "runs at the node"),
            Column::new("broken", "1", "runs broken at the node"),
        ],
        provenance(res, git_revision.clone()),
    )?;
    let xi = xi_grid();
    let mut frag = Table::new(
        "fragments",
        "cumulative mass distribution B(xi) of the fragments of broken runs (xi = fragment mass / \
         aggregate mass), pooled over stress energies; fit: B = xi^p",
        vec![
            Axis::new("bond_strength", "Pa", strengths.clone(), true),
            Axis::new("df", "1", dfs.to_vec(), false),
            Axis::new("n_primaries", "1", ns.to_vec(), true),
            Axis::new("xi", "1", xi.clone(), true),
        ],
        vec![
            Column::new(
                "cum_mass",
                "1",
                "mass fraction of fragments with m/m_parent <= xi",
            ),
            Column::new("parents", "1", "broken runs pooled"),
        ],
        provenance(res, git_revision),
    )?;
    let mut runs_csv = String::from(
        "case,strength_pa,df,n_primaries,stress_energy_j,realisation,velocity_m_s,bonds_initial,\
         broken_sigma,broken_tau,fragments,largest_fragment_fraction,broken,energy_absorbed_j,\
         energy_residual,steps,dt_s\n",
    );
    let mut frags_csv = String::from("case,fragment,primaries,mass_kg\n");
    for (i, r) in fr {
        let _ = writeln!(
            runs_csv,
            "{i},{:e},{},{},{:e},{},{:e},{},{},{},{},{:e},{},{:e},{:e},{},{:e}",
            r.strength_pa,
            r.df,
            r.n_primaries,
            r.stress_energy_j,
            r.realisation,
            r.velocity_m_s,
            r.bonds_initial,
            r.broken_sigma,
            r.broken_tau,
            r.fragment_primaries.len(),
            r.largest_fragment_fraction,
            r.broken,
            r.energy_absorbed_j,
            r.energy_residual,
            r.steps,
            r.dt_s
        );
        for (k, (p, m)) in r
            .fragment_primaries
            .iter()
            .zip(&r.fragment_masses_kg)
            .enumerate()
        {
            let _ = writeln!(frags_csv, "{i},{k},{p},{m:e}");
        }
    }
    table.meta.samples = Some("fracture_runs.csv".into());
    frag.meta.samples = Some("fracture_fragments.csv".into());
    let extra = serde_json::json!({
        "primary_radius_m": res.config.material.primary_radius_m,
        "primary_density_kg_m3": res.config.material.density_kg_m3,
        "primary_youngs_pa": res.config.material.youngs_pa,
        "kf": res.config.material.kf,
        "bond_law": res.config.bond.law,
        "bond_youngs_pa": res.config.bond.youngs_pa,
        "shear_over_tensile": res.config.bond.shear_over_tensile,
        "bead_diameter_m": f.bead_diameter_m,
        "bead_density_kg_m3": f.bead_density_kg_m3,
        "viscosity_pa_s": f.viscosity_pa_s,
        "broken_definition": format!(
            "largest fragment below {} of the aggregate mass",
            crate::fracture::BROKEN_BELOW
        ),
        "realisations": f.realisations,
    });
    table.meta.extra = extra.clone();
    frag.meta.extra = extra;
    for (s, &sv) in strengths.iter().enumerate() {
        for (d, &dv) in dfs.iter().enumerate() {
            for (n, &nv) in ns.iter().enumerate() {
                let node: Vec<&FractureRecord> = fr
                    .iter()
                    .map(|(_, r)| *r)
                    .filter(|r| r.strength_pa == sv && r.df == dv && r.n_primaries == nv)
                    .collect();
                let e: Vec<f64> = node.iter().map(|r| r.stress_energy_j).collect();
                let y: Vec<bool> = node.iter().map(|r| r.broken).collect();
                let fit = fit_bernoulli(&e, &y)?;
                for (l, &se) in ses.iter().enumerate() {
                    let at: Vec<&&FractureRecord> =
                        node.iter().filter(|r| r.stress_energy_j == se).collect();
                    let k = at.iter().filter(|r| r.broken).count();
                    table.set(0, &[s, d, n, l], fit.form.cdf(se));
                    table.set(1, &[s, d, n, l], k as f64 / at.len().max(1) as f64);
                    table.set(2, &[s, d, n, l], at.len() as f64);
                    table.set(3, &[s, d, n, l], k as f64);
                }
                table.meta.fits.push(fit.to_record(
                    "stress_energy",
                    vec![s, d, n],
                    vec![sv, dv, nv],
                ));
                // Fragments of the broken runs.
                let parents: Vec<Vec<f64>> = node
                    .iter()
                    .filter(|r| r.broken)
                    .map(|r| {
                        let tot: f64 = r.fragment_masses_kg.iter().sum();
                        r.fragment_masses_kg.iter().map(|m| m / tot).collect()
                    })
                    .collect();
                for (g, &xg) in xi.iter().enumerate() {
                    let b = if parents.is_empty() {
                        f64::NAN
                    } else {
                        parents
                            .iter()
                            .map(|p| {
                                p.iter()
                                    .filter(|&&v| v <= xg * (1.0 + 1e-12))
                                    .sum::<f64>()
                                    .min(1.0)
                                    + 0.0 // an empty f64 sum is -0
                            })
                            .sum::<f64>()
                            / parents.len() as f64
                    };
                    frag.set(0, &[s, d, n, g], b);
                    frag.set(1, &[s, d, n, g], parents.len() as f64);
                }
                if !parents.is_empty() {
                    if let Ok(ff) = fit_fragments(&parents) {
                        frag.meta.fits.push(FitRecord {
                            along: "xi".into(),
                            node: vec![s, d, n],
                            at: vec![sv, dv, nv],
                            form: "power".into(),
                            parameters: vec![Parameter {
                                name: "exponent".into(),
                                unit: "1".into(),
                                value: ff.exponent,
                                ci95: ff.ci95,
                            }],
                            samples: ff.fragments,
                            log_likelihood: f64::NAN,
                            aic: f64::NAN,
                            alternatives: Vec::new(),
                            goodness: serde_json::json!({
                                "kolmogorov": ff.kolmogorov,
                                "effective_samples": ff.effective_samples,
                                "parents": ff.parents,
                            }),
                            note: None,
                        });
                    }
                }
            }
        }
    }
    write_atomic(&dir.join("fracture_runs.csv"), runs_csv.as_bytes())?;
    write_atomic(&dir.join("fracture_fragments.csv"), frags_csv.as_bytes())?;
    table.write(dir)?;
    frag.write(dir)?;
    Ok(())
}

/// Half width of the 95 % interval of a drag-table cell: Student's t times the standard error of
/// the mean over `m` realisations (NaN for one), plus the systematic relative error
/// `systematic` of the method times the mean, added linearly because it is systematic.
fn drag_ci_half_width(mean: f64, sd: f64, m: usize, systematic: f64) -> f64 {
    // Two-sided 95 % quantiles of Student's t for 1 ... 10 degrees of freedom, then 1.96.
    const T95: [f64; 10] = [
        12.706, 4.303, 3.182, 2.776, 2.571, 2.447, 2.365, 2.306, 2.262, 2.228,
    ];
    let t = T95.get(m.saturating_sub(2)).copied().unwrap_or(1.96);
    t * sd / (m as f64).sqrt() + systematic * mean
}

/// Calibration of RPY against the corrected lattice Boltzmann drag at one node, from the
/// realisations that ran both: the mean of `Rh_RPY / Rh_LBM` and the systematic relative error
/// of the calibrated Rh, [`crate::drag::LBM_RH_RESOLUTION_ERROR`] plus the largest estimated
/// error of the periodic correction plus the largest relative deviation of one realisation's
/// ratio from the mean. `None` when no realisation ran the lattice Boltzmann drag.
fn drag_calibration(v: &[&&DragRecord]) -> Option<(f64, f64)> {
    let c: Vec<(f64, f64)> = v
        .iter()
        .filter_map(|r| {
            r.rh_lbm_m
                .map(|l| (r.rh_m / l, r.lbm_estimated_error.unwrap_or(0.0)))
        })
        .collect();
    if c.is_empty() {
        return None;
    }
    let ratio = c.iter().map(|x| x.0).sum::<f64>() / c.len() as f64;
    let spread = c
        .iter()
        .map(|x| (x.0 / ratio - 1.0).abs())
        .fold(0.0, f64::max);
    let est = c.iter().map(|x| x.1).fold(0.0, f64::max);
    Some((ratio, crate::drag::LBM_RH_RESOLUTION_ERROR + est + spread))
}

fn drag_table(
    res: &Resolved,
    dir: &Path,
    dr: &[&DragRecord],
    dfs: &[f64],
    ns: &[f64],
    git_revision: Option<String>,
) -> Result<()> {
    let study = res.config.drag.as_ref();
    let lbm = study.map_or(0, |d| d.lbm_count()) > 0;
    let mut columns = vec![
        Column::new(
            "rh_over_rg",
            "1",
            if lbm {
                "mean over the realisations of RPY Rh/Rg divided by the node's rpy_over_lbm"
            } else {
                "mean over the realisations"
            },
        ),
        Column::new("rh_over_rg_sd", "1", "sample standard deviation"),
        Column::new("rh_over_a", "1", "mean Rh over the primary radius"),
        Column::new("rg_over_a", "1", "mean Rg over the primary radius"),
        Column::new("realisations", "1", "aggregates"),
        Column::new(
            "rh_over_rg_ci_low",
            "1",
            if lbm {
                "lower end of the 95 % interval: mean - t sd/sqrt(n) - (the lattice Boltzmann \
                 resolution bound + the largest estimated error of its periodic correction + \
                 the largest deviation of one realisation's RPY/LBM ratio) times the mean"
            } else {
                "lower end of the 95 % interval: mean - t sd/sqrt(n) - RPY's bound against \
                 the corrected LBM times the mean"
            },
        ),
        Column::new("rh_over_rg_ci_high", "1", "upper end of the same interval"),
    ];
    if lbm {
        columns.push(Column::new(
            "rpy_over_lbm",
            "1",
            "mean Rh_RPY / Rh_LBM over the realisations that ran the corrected lattice \
             Boltzmann drag",
        ));
        columns.push(Column::new(
            "lbm_realisations",
            "1",
            "realisations with the lattice Boltzmann drag",
        ));
    }
    let description = if lbm {
        "hydrodynamic over gyration radius of fractal aggregates (RPY, orientation-averaged \
         mobility, calibrated at every node by the lattice Boltzmann drag corrected to an \
         unbounded fluid; point-mass Rg)"
    } else {
        "hydrodynamic over gyration radius of fractal aggregates (RPY, orientation-averaged \
         mobility; point-mass Rg)"
    };
    let mut t = Table::new(
        "drag",
        description,
        vec![
            Axis::new("df", "1", dfs.to_vec(), false),
            Axis::new("n_primaries", "1", ns.to_vec(), true),
        ],
        columns,
        provenance(res, git_revision),
    )?;
    let a = res.config.material.primary_radius_m;
    let mut samples = String::from("df,n_primaries,realisation,rh_m,rg_m,rh_over_rg,iterations");
    samples.push_str(if lbm {
        ",rh_lbm_m,lbm_estimated_error\n"
    } else {
        "\n"
    });
    for r in dr {
        let _ = write!(
            samples,
            "{},{},{},{:e},{:e},{:e},{}",
            r.df, r.n_primaries, r.realisation, r.rh_m, r.rg_m, r.rh_over_rg, r.iterations
        );
        if lbm {
            let opt = |x: Option<f64>| x.map(|x| format!("{x:e}")).unwrap_or_default();
            let _ = write!(
                samples,
                ",{},{}",
                opt(r.rh_lbm_m),
                opt(r.lbm_estimated_error)
            );
        }
        samples.push('\n');
    }
    for (d, &df) in dfs.iter().enumerate() {
        for (n, &nv) in ns.iter().enumerate() {
            let v: Vec<&&DragRecord> = dr
                .iter()
                .filter(|r| r.df == df && r.n_primaries == nv)
                .collect();
            let m = v.len() as f64;
            let cal = if lbm { drag_calibration(&v) } else { None };
            // RPY's systematic error is a property of the method on this kind of aggregate; the
            // node's measured ratio replaces the global bound when the lattice Boltzmann drag ran.
            let (scale, systematic) = match cal {
                Some((ratio, sys)) => (1.0 / ratio, sys),
                None => (1.0, crate::drag::RPY_RH_ERROR),
            };
            let mean = scale * v.iter().map(|r| r.rh_over_rg).sum::<f64>() / m;
            let sd = if v.len() > 1 {
                let raw = mean / scale;
                scale
                    * (v.iter().map(|r| (r.rh_over_rg - raw).powi(2)).sum::<f64>() / (m - 1.0))
                        .sqrt()
            } else {
                f64::NAN
            };
            t.set(0, &[d, n], mean);
            t.set(1, &[d, n], sd);
            t.set(
                2,
                &[d, n],
                scale * v.iter().map(|r| r.rh_m / a).sum::<f64>() / m,
            );
            t.set(3, &[d, n], v.iter().map(|r| r.rg_m / a).sum::<f64>() / m);
            t.set(4, &[d, n], m);
            let half = drag_ci_half_width(mean, sd, v.len(), systematic);
            t.set(5, &[d, n], mean - half);
            t.set(6, &[d, n], mean + half);
            if lbm {
                t.set(7, &[d, n], cal.map_or(f64::NAN, |c| c.0));
                t.set(
                    8,
                    &[d, n],
                    v.iter().filter(|r| r.rh_lbm_m.is_some()).count() as f64,
                );
            }
        }
    }
    t.meta.samples = Some("drag_samples.csv".into());
    t.meta.extra = if lbm {
        serde_json::json!({
            "primary_radius_m": a,
            "kf": res.config.material.kf,
            "method": "rpy_calibrated_by_corrected_lbm",
            "lbm_resolution": study.and_then(|d| d.lbm_resolution),
            "lbm_rh_resolution_error": crate::drag::LBM_RH_RESOLUTION_ERROR,
            "rpy_rh_error_bound": crate::drag::RPY_RH_ERROR,
        })
    } else {
        serde_json::json!({
            "primary_radius_m": a,
            "kf": res.config.material.kf,
            "method": "rpy",
            "rpy_rh_error_bound": crate::drag::RPY_RH_ERROR,
        })
    };
    write_atomic(&dir.join("drag_samples.csv"), samples.as_bytes())?;
    t.write(dir)?;
    Ok(())
}

fn capture_table(
    res: &Resolved,
    dir: &Path,
    cr: &[&CaptureRecord],
    axes: &[Vec<f64>; 6],
    git_revision: Option<String>,
) -> Result<()> {
    let mut table_axes = vec![
        Axis::new("velocity", "m/s", axes[0].clone(), true),
        Axis::new("bead_diameter", "m", axes[1].clone(), true),
        Axis::new("size", "m", axes[2].clone(), true),
        Axis::new("df", "1", axes[3].clone(), false),
        Axis::new("viscosity", "Pa s", axes[4].clone(), true),
    ];
    let c = res.config.capture.as_ref();
    if c.is_some_and(|c| c.sliding_ratio.is_some()) {
        table_axes.push(Axis::new("sliding_ratio", "1", axes[5].clone(), false));
    }
    let mut t = Table::new(
        "capture",
        "capture probability P_S of an aggregate between two beads approaching at the normal \
         speed `velocity` (at the start of the approach or at contact: extra.velocity_at), their \
         surfaces sliding at `sliding_ratio` times it (lubrication flow, Monte Carlo over \
         positions in the active volume (pi/4) d x^2); size = 2 sqrt(5/3) Rg",
        table_axes,
        vec![
            Column::new("p_s", "1", "capture probability"),
            Column::new("p_s_lo", "1", "95 % interval, lower"),
            Column::new("p_s_hi", "1", "95 % interval, upper"),
            Column::new("stokes_number", "1", "particle Stokes number"),
            Column::new(
                "energy_share_mean",
                "1",
                "mean share of the bead energy left at capture",
            ),
            Column::new("samples", "1", "Monte Carlo samples"),
        ],
        provenance(res, git_revision),
    )?;
    let shape = t.shape();
    for (k, r) in cr.iter().enumerate() {
        let idx = t.unflat(k);
        debug_assert_eq!(idx.len(), shape.len());
        for (c, v) in [
            r.p_s,
            r.p_s_ci95[0],
            r.p_s_ci95[1],
            r.stokes_number,
            r.energy_share_mean,
            r.samples as f64,
        ]
        .into_iter()
        .enumerate()
        {
            t.set(c, &idx, v);
        }
    }
    t.meta.extra = serde_json::json!({
        "primary_radius_m": res.config.material.primary_radius_m,
        "particle_density_kg_m3": res.config.material.density_kg_m3,
        "kf": res.config.material.kf,
        "bead_density_kg_m3": c.map(|c| c.bead_density_kg_m3),
        "fluid_density_kg_m3": c.map(|c| c.fluid_density_kg_m3),
        "precision": c.and_then(|c| c.precision),
        "velocity_at": c.map(|c| c.velocity_at),
    });
    t.write(dir)?;
    Ok(())
}

/// Mass fraction of the fragments `(mass fractions)` with `m/m_parent <= xi`.
fn cum_at(fractions: &[f64], xi: f64) -> f64 {
    fractions
        .iter()
        .filter(|&&v| v <= xi * (1.0 + 1e-12))
        .sum::<f64>()
        .min(1.0)
        + 0.0 // an empty f64 sum is -0
}

/// The compression tables: `compression` (P_B, work and height by bond strength, Df, N, closure
/// speed and strain) and `compression_fragments` (the cumulative fragment mass of the broken runs
/// at each strain).
fn compression_tables(
    res: &Resolved,
    dir: &Path,
    pr: &[(usize, &CompressionRecord)],
    axes: &[Vec<f64>; 5],
    git_revision: Option<String>,
) -> Result<()> {
    let c = res
        .config
        .compression
        .as_ref()
        .ok_or_else(|| Error::Internal("compression tables without a study".into()))?;
    let mk_axes = || {
        vec![
            Axis::new("bond_strength", "Pa", axes[0].clone(), true),
            Axis::new("df", "1", axes[1].clone(), false),
            Axis::new("n_primaries", "1", axes[2].clone(), true),
            Axis::new("closure_speed", "m/s", axes[3].clone(), true),
            Axis::new("strain", "1", axes[4].clone(), false),
        ]
    };
    let mut table = Table::new(
        "compression",
        "an aggregate compressed between two plates closing at a prescribed speed (the mill's \
         heavy beads): fraction of runs broken (largest fragment < 0.9 of the mass) by the time \
         the closure reaches the strain, mean work done on it up to there, its mean height",
        mk_axes(),
        vec![
            Column::new(
                "p_b",
                "1",
                "fraction of runs broken at or before the strain",
            ),
            Column::new("work", "J", "mean work of the plates up to the strain"),
            Column::new(
                "height",
                "m",
                "mean height of the aggregate along the compression",
            ),
            Column::new("runs", "1", "runs at the node"),
            Column::new(
                "settled",
                "1",
                "share of the runs stopped at their monolayer before the strain (their state at \
                 any larger strain is this one)",
            ),
        ],
        provenance(res, git_revision.clone()),
    )?;
    let xi = xi_grid();
    let mut fa = mk_axes();
    fa.push(Axis::new("xi", "1", xi.clone(), true));
    let mut frag = Table::new(
        "compression_fragments",
        "cumulative mass B(xi) of the fragments (xi = fragment mass / aggregate mass) at each \
         strain, mean over the runs broken by then (over all runs where none is broken, weight 0 \
         in any rate); a fragment holds at least one primary",
        fa,
        vec![
            Column::new(
                "cum_mass",
                "1",
                "mass fraction of fragments with m/m_parent <= xi",
            ),
            Column::new(
                "parents",
                "1",
                "broken runs averaged (0: all runs, none broken)",
            ),
        ],
        provenance(res, git_revision),
    )?;
    let mut runs_csv = String::from(
        "case,strength_pa,df,n_primaries,closure_speed_m_s,realisation,height_m,strain,work_j,\
         broken_bonds,bonds_initial,largest_fragment_fraction,fragments,broken,strain_reached,\
         energy_residual,steps,dt_s\n",
    );
    for (i, r) in pr {
        for (q, &e) in r.strain.iter().enumerate() {
            let _ = writeln!(
                runs_csv,
                "{i},{:e},{},{},{:e},{},{:e},{},{:e},{},{},{:e},{},{},{:e},{:e},{},{:e}",
                r.strength_pa,
                r.df,
                r.n_primaries,
                r.closure_speed_m_s,
                r.realisation,
                r.height_m,
                e,
                r.work_j[q],
                r.broken_bonds[q],
                r.bonds_initial,
                r.largest_fragment_fraction[q],
                r.fragment_primaries[q].len(),
                r.largest_fragment_fraction[q] < crate::fracture::BROKEN_BELOW,
                r.strain_reached,
                r.energy_residual,
                r.steps,
                r.dt_s
            );
        }
    }
    let shape = table.shape();
    for s in 0..shape[0] {
        for d in 0..shape[1] {
            for n in 0..shape[2] {
                for v in 0..shape[3] {
                    let node: Vec<&CompressionRecord> = pr
                        .iter()
                        .map(|(_, r)| *r)
                        .filter(|r| {
                            r.strength_pa == axes[0][s]
                                && r.df == axes[1][d]
                                && r.n_primaries == axes[2][n]
                                && r.closure_speed_m_s == axes[3][v]
                        })
                        .collect();
                    let runs = node.len().max(1) as f64;
                    let height = node.iter().map(|r| r.height_m).sum::<f64>() / runs;
                    for (q, &strain) in axes[4].iter().enumerate() {
                        let broken: Vec<&&CompressionRecord> = node
                            .iter()
                            .filter(|r| {
                                r.largest_fragment_fraction[q] < crate::fracture::BROKEN_BELOW
                            })
                            .collect();
                        let idx = [s, d, n, v, q];
                        table.set(0, &idx, broken.len() as f64 / runs);
                        table.set(
                            1,
                            &idx,
                            node.iter().map(|r| r.work_j[q]).sum::<f64>() / runs,
                        );
                        table.set(2, &idx, height);
                        table.set(3, &idx, node.len() as f64);
                        let settled = node.iter().filter(|r| r.strain_reached < strain).count();
                        table.set(4, &idx, settled as f64 / runs);
                        let parents: Vec<&[f64]> = if broken.is_empty() {
                            node.iter()
                                .map(|r| &r.fragment_mass_fractions[q][..])
                                .collect()
                        } else {
                            broken
                                .iter()
                                .map(|r| &r.fragment_mass_fractions[q][..])
                                .collect()
                        };
                        let mut prev = 0.0f64;
                        for (g, &xg) in xi.iter().enumerate() {
                            let b = if g + 1 == xi.len() {
                                1.0
                            } else {
                                let m = parents.iter().map(|p| cum_at(p, xg)).sum::<f64>()
                                    / parents.len().max(1) as f64;
                                m.max(prev)
                            };
                            prev = b;
                            frag.set(0, &[s, d, n, v, q, g], b);
                            frag.set(1, &[s, d, n, v, q, g], broken.len() as f64);
                        }
                    }
                }
            }
        }
    }
    let extra = serde_json::json!({
        "primary_radius_m": res.config.material.primary_radius_m,
        "primary_density_kg_m3": res.config.material.density_kg_m3,
        "primary_youngs_pa": res.config.material.youngs_pa,
        "kf": res.config.material.kf,
        "bond_law": res.config.bond.law,
        "bond_youngs_pa": res.config.bond.youngs_pa,
        "shear_over_tensile": res.config.bond.shear_over_tensile,
        "viscosity_pa_s": c.viscosity_pa_s,
        "broken_definition": format!(
            "largest fragment below {} of the aggregate mass",
            crate::fracture::BROKEN_BELOW
        ),
        "realisations": c.realisations,
    });
    table.meta.samples = Some("compression_runs.csv".into());
    table.meta.extra = extra.clone();
    frag.meta.extra = extra;
    write_atomic(&dir.join("compression_runs.csv"), runs_csv.as_bytes())?;
    table.write(dir)?;
    frag.write(dir)?;
    Ok(())
}
