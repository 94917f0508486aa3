//! A sweep of capture cases into a capture table (CSV, one row per case) for the reduced
//! models, and the P_S vs particle Stokes number plot.

use super::{estimate_by, CaptureCase, CaptureEstimate, Sampling, Settings, SpinAxis};
use crate::error::Result;
use serde::Serialize;

/// The axes of a sweep: every combination of the values is one case (empty = the base value).
#[derive(Debug, Clone, Default)]
pub struct Sweep {
    /// Relative bead speeds (m/s).
    pub velocities_m_s: Vec<f64>,
    /// Aggregate sizes (m).
    pub sizes_m: Vec<f64>,
    /// Fractal dimensions.
    pub dfs: Vec<f64>,
    /// Viscosities (Pa s).
    pub viscosities_pa_s: Vec<f64>,
    /// Bead diameters (m).
    pub bead_diameters_m: Vec<f64>,
    /// Particle (primary material) densities (kg/m^3).
    pub particle_densities_kg_m3: Vec<f64>,
    /// Eccentricities.
    pub eccentricities: Vec<f64>,
    /// Bead spins (rad/s).
    pub spins_rad_s: Vec<f64>,
}

impl Sweep {
    /// Every case of the sweep around `base`, in a fixed order (the last axis varies fastest).
    pub fn cases(&self, base: &CaptureCase) -> Vec<CaptureCase> {
        let or = |v: &Vec<f64>, b: f64| if v.is_empty() { vec![b] } else { v.clone() };
        let mut out = Vec::new();
        for &d in &or(&self.bead_diameters_m, base.bead_diameter_m) {
            for &mu in &or(&self.viscosities_pa_s, base.viscosity_pa_s) {
                for &df in &or(&self.dfs, base.df) {
                    for &rho in &or(&self.particle_densities_kg_m3, base.particle_density_kg_m3) {
                        for &e in &or(&self.eccentricities, base.eccentricity) {
                            for &w in &or(&self.spins_rad_s, base.bead_spin_rad_s) {
                                for &x in &or(&self.sizes_m, base.size_m) {
                                    for &v in &or(&self.velocities_m_s, base.velocity_m_s) {
                                        out.push(CaptureCase {
                                            bead_diameter_m: d,
                                            viscosity_pa_s: mu,
                                            df,
                                            particle_density_kg_m3: rho,
                                            eccentricity: e,
                                            bead_spin_rad_s: w,
                                            size_m: x,
                                            velocity_m_s: v,
                                            ..base.clone()
                                        });
                                    }
                                }
                            }
                        }
                    }
                }
            }
        }
        out
    }
}

/// One row of a capture table.
#[derive(Debug, Clone, Serialize)]
pub struct TableRow {
    /// The case.
    pub case: CaptureCase,
    /// Its estimate.
    pub estimate: CaptureEstimate,
}

/// Estimates every case (each with the same `seed`: common random numbers, so neighbouring
/// cases differ by their physics, not their noise). `progress` is called after each case.
pub fn sweep(
    cases: &[CaptureCase],
    sampling: &Sampling,
    seed: u64,
    settings: &Settings,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<TableRow>> {
    for c in cases {
        c.validate()?;
    }
    let mut rows = Vec::with_capacity(cases.len());
    for c in cases {
        let e = estimate_by(c, sampling, seed, settings)?;
        rows.push(TableRow {
            case: c.clone(),
            estimate: e,
        });
        progress();
    }
    Ok(rows)
}

/// The capture table as CSV: the axes (SI units in the column names), then `p_s`, its
/// interval, the Stokes numbers and the energy share.
pub fn to_csv(rows: &[TableRow]) -> String {
    let mut s = String::from(
        "bead_diameter_m,bead_density_kg_m3,velocity_m_s,size_m,df,kf,primary_radius_m,\
         viscosity_pa_s,particle_density_kg_m3,fluid_density_kg_m3,eccentricity,bead_spin_rad_s,\
         spin_axis,min_gap_m,p_s,p_s_ci95_lo,p_s_ci95_hi,stokes_number,bead_stokes_number,\
         energy_share_mean,rh_m,mass_kg,samples,captured\n",
    );
    for r in rows {
        let (c, e) = (&r.case, &r.estimate);
        let axis = match c.spin_axis {
            SpinAxis::Tangential => "tangential",
            SpinAxis::Normal => "normal",
        };
        s += &format!(
            "{},{},{},{},{},{},{},{},{},{},{},{},{axis},{},{},{},{},{},{},{},{},{},{},{}\n",
            c.bead_diameter_m,
            c.bead_density_kg_m3,
            c.velocity_m_s,
            c.size_m,
            c.df,
            c.kf,
            c.primary_radius_m,
            c.viscosity_pa_s,
            c.particle_density_kg_m3,
            c.fluid_density_kg_m3,
            c.eccentricity,
            c.bead_spin_rad_s,
            c.min_gap_m,
            e.p_s,
            e.p_s_ci95[0],
            e.p_s_ci95[1],
            e.stokes_number,
            e.bead_stokes_number,
            e.energy_share_mean,
            e.particle.rh_m,
            e.particle.mass_kg,
            e.samples,
            e.captured
        );
    }
    s
}

/// SVG plot of P_S against the particle Stokes number, one curve per labelled group of rows
/// (sorted by Stokes number within a group).
pub fn plot_svg(title: &str, groups: &[(String, Vec<&TableRow>)]) -> Result<String> {
    let curves: Vec<crate::plot::Curve> = groups
        .iter()
        .map(|(label, rows)| {
            let mut pts: Vec<(f64, f64)> = rows
                .iter()
                .map(|r| (r.estimate.stokes_number, r.estimate.p_s))
                .collect();
            pts.sort_by(|a, b| a.0.total_cmp(&b.0));
            (label.clone(), pts)
        })
        .collect();
    crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title,
            x_label: "particle Stokes number tau v_n / x",
            y_label: "P_S",
            x_scale: crate::plot::Scale::Log,
            y_scale: crate::plot::Scale::Linear,
        },
        &curves,
    )
}
