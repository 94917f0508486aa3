//! `comminute tables show DIR`: what a table directory holds, with plots (P_B vs SE with the fit
//! and the observed fractions, Rh/Rg vs Df, P_S vs Stokes number, P_B and the plates' work vs
//! the compressive strain).

use crate::error::Result;
use crate::io::write_atomic;
use crate::plot::{line_plot_svg, Curve, PlotSpec, Scale};
use reduced_models::functions::{
    CaptureProbability, DragCorrection, FractureProbability, FragmentDistribution,
};
use reduced_models::{Compression, OutOfRange, Table};
use serde::Serialize;
use std::path::Path;

/// One fracture node of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct FractureNode {
    /// Bond strength (Pa).
    pub bond_strength_pa: f64,
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Chosen form.
    pub form: String,
    /// Energy of 50 % breakage of the fit (J), if it crosses 1/2.
    pub e50_j: Option<f64>,
    /// 95 % interval of the median (lognormal fits).
    pub e50_ci95_j: Option<[f64; 2]>,
    /// AIC of each form tried.
    pub aic: Vec<(String, f64)>,
    /// Runs and broken runs.
    pub runs: usize,
    /// Broken runs.
    pub broken: usize,
    /// Deviance p-value.
    pub p_value: Option<f64>,
    /// Fragment exponent p of B = xi^p, if any run broke.
    pub fragment_exponent: Option<f64>,
    /// Remark of the fit.
    pub note: Option<String>,
}

/// One drag node.
#[derive(Debug, Clone, Serialize)]
pub struct DragNode {
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Rh/Rg mean.
    pub rh_over_rg: f64,
    /// Its standard deviation over the realisations.
    pub sd: f64,
}

/// One compression node (bond strength, Df, N, closure speed) of the summary.
#[derive(Debug, Clone, Serialize)]
pub struct CompressionNode {
    /// Bond strength (Pa).
    pub bond_strength_pa: f64,
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Closure speed of the plates (m/s).
    pub closure_speed_m_s: f64,
    /// Strain at which half the runs are broken (linear between the strain nodes), if reached.
    pub strain_50: Option<f64>,
    /// Mean work of the plates up to that strain (J): what the aggregate needs.
    pub work_50_j: Option<f64>,
    /// `P_B` at the top strain node (1).
    pub p_b_top: f64,
    /// Share of the runs stopped at their monolayer before the top strain node (1).
    pub settled_top: f64,
}

/// What `tables show` found.
#[derive(Debug, Clone, Serialize, Default)]
pub struct ShowSummary {
    /// Fracture nodes.
    pub fracture: Vec<FractureNode>,
    /// Drag nodes.
    pub drag: Vec<DragNode>,
    /// Capture nodes (count) and the P_S range.
    pub capture: Option<(usize, f64, f64)>,
    /// Compression nodes.
    pub compression: Vec<CompressionNode>,
    /// Plots written.
    pub plots: Vec<String>,
}

/// Reads the tables in `dir` (each checked for its axes and units); with `plots`, writes the
/// plots into that folder (created; the table directory itself is never written).
pub fn show(dir: &Path, plots: Option<&Path>) -> Result<ShowSummary> {
    let mut s = ShowSummary::default();
    let exists = |name: &str| dir.join(format!("{name}.json")).exists();
    let any = ["fracture", "drag", "capture", "compression"]
        .iter()
        .any(|n| exists(n));
    if !any {
        return Err(crate::Error::input(format!(
            "{}: no table here (fracture.json, drag.json, capture.json or compression.json)",
            dir.display()
        )));
    }
    if let Some(p) = plots {
        std::fs::create_dir_all(p).map_err(|e| crate::Error::io(p, e))?;
    }
    if exists("fracture") {
        let fp = FractureProbability::read(dir)?;
        let frag = if exists("fragments") {
            Some(FragmentDistribution::read(dir)?)
        } else {
            None
        };
        let t = &fp.table;
        let se = t.meta.axes[3].points.clone();
        let (c_obs, c_runs, c_broken) = (
            t.column("p_b_observed")?,
            t.column("runs")?,
            t.column("broken")?,
        );
        let mut curves: Vec<Curve> = Vec::new();
        let mut points: Vec<Curve> = Vec::new();
        for fit in &t.meta.fits {
            let node = [fit.node[0], fit.node[1], fit.node[2]];
            let form = fp.form(node);
            let (sv, dv, nv) = (fit.at[0], fit.at[1], fit.at[2]);
            let e50 = fp.e50_j(nv, dv, sv, OutOfRange::Error)?;
            let ci = (fit.form == "lognormal").then(|| fit.parameters[0].ci95);
            let runs: f64 = (0..se.len())
                .map(|l| t.get(c_runs, &[node[0], node[1], node[2], l]))
                .sum();
            let broken: f64 = (0..se.len())
                .map(|l| t.get(c_broken, &[node[0], node[1], node[2], l]))
                .sum();
            let fragment_exponent = frag.as_ref().and_then(|f| {
                f.table
                    .meta
                    .fits
                    .iter()
                    .find(|r| r.node == fit.node)
                    .map(|r| r.parameters[0].value)
            });
            s.fracture.push(FractureNode {
                bond_strength_pa: sv,
                df: dv,
                n_primaries: nv,
                form: fit.form.clone(),
                e50_j: e50,
                e50_ci95_j: ci,
                aic: fit
                    .alternatives
                    .iter()
                    .map(|a| (a.form.clone(), a.aic))
                    .collect(),
                runs: runs as usize,
                broken: broken as usize,
                p_value: fit.goodness.get("p_value").and_then(|v| v.as_f64()),
                fragment_exponent,
                note: fit.note.clone(),
            });
            let label = format!("sigma {sv:.2e} Pa, Df {dv}, N {nv}");
            let (lo, hi) = (se[0].ln() - 0.5, se[se.len() - 1].ln() + 0.5);
            curves.push((
                label.clone(),
                (0..=80)
                    .map(|i| {
                        let e = (lo + (hi - lo) * i as f64 / 80.0).exp();
                        (e, form.cdf(e))
                    })
                    .collect(),
            ));
            points.push((
                label,
                se.iter()
                    .enumerate()
                    .map(|(l, &e)| (e, t.get(c_obs, &[node[0], node[1], node[2], l])))
                    .collect(),
            ));
        }
        let spec = PlotSpec {
            title: "Fracture probability: fit (lines) and observed fractions (points)",
            x_label: "stress energy SE (J)",
            y_label: "P_B",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        };
        if let Some(p) = plots {
            let svg = crate::plot::lines_and_points_svg(&spec, &curves, &points)?;
            write_atomic(&p.join("pb_vs_se.svg"), svg.as_bytes())?;
            s.plots.push("pb_vs_se.svg".into());
        }
    }
    if exists("drag") {
        let dc = DragCorrection::read(dir)?;
        let t: &Table = &dc.table;
        let (c, csd) = (t.column("rh_over_rg")?, t.column("rh_over_rg_sd")?);
        let dfs = t.meta.axes[0].points.clone();
        let ns = t.meta.axes[1].points.clone();
        let mut curves = Vec::new();
        for (n, &nv) in ns.iter().enumerate() {
            let mut pts = Vec::new();
            for (d, &dv) in dfs.iter().enumerate() {
                let v = t.get(c, &[d, n]);
                s.drag.push(DragNode {
                    df: dv,
                    n_primaries: nv,
                    rh_over_rg: v,
                    sd: t.get(csd, &[d, n]),
                });
                pts.push((dv, v));
            }
            curves.push((format!("N = {nv}"), pts));
        }
        let spec = PlotSpec {
            title: "Hydrodynamic over gyration radius (RPY)",
            x_label: "fractal dimension Df",
            y_label: "Rh/Rg",
            x_scale: Scale::Linear,
            y_scale: Scale::Linear,
        };
        if let Some(p) = plots {
            let svg = line_plot_svg(&spec, &curves)?;
            write_atomic(&p.join("rh_rg_vs_df.svg"), svg.as_bytes())?;
            s.plots.push("rh_rg_vs_df.svg".into());
        }
    }
    if exists("capture") {
        let cp = CaptureProbability::read(dir)?;
        let t = &cp.table;
        let (c_p, c_st) = (t.column("p_s")?, t.column("stokes_number")?);
        let mut pts: Vec<(f64, f64)> = t
            .values(c_st)
            .iter()
            .zip(t.values(c_p))
            .map(|(&a, &b)| (a, b))
            .collect();
        pts.sort_by(|a, b| a.0.total_cmp(&b.0));
        let lo = pts.iter().map(|p| p.1).fold(f64::INFINITY, f64::min);
        let hi = pts.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max);
        s.capture = Some((pts.len(), lo, hi));
        let spec = PlotSpec {
            title: "Capture probability against the bead Stokes number",
            x_label: "Stokes number",
            y_label: "P_S",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        };
        if let Some(p) = plots {
            let svg = crate::plot::lines_and_points_svg(&spec, &[], &[("P_S".into(), pts)])?;
            write_atomic(&p.join("ps_vs_stokes.svg"), svg.as_bytes())?;
            s.plots.push("ps_vs_stokes.svg".into());
        }
    }
    if exists("compression") {
        compression(dir, plots, &mut s)?;
    }
    Ok(s)
}

/// The compression part of [`show`]: one summary line per node, and `P_B` and the work against
/// the strain for every N at the middle bond strength, Df and closure speed.
fn compression(dir: &Path, plots: Option<&Path>, s: &mut ShowSummary) -> Result<()> {
    let c = Compression::read(dir)?;
    let ax = |k: usize| c.axis(k).points.clone();
    let (strengths, dfs, ns, speeds) = (ax(0), ax(1), ax(2), ax(3));
    let mid = |v: &[f64]| v[v.len() / 2];
    let (mut pb_curves, mut work_curves): (Vec<Curve>, Vec<Curve>) = (Vec::new(), Vec::new());
    for &sigma in &strengths {
        for &df in &dfs {
            for &n in &ns {
                for &v in &speeds {
                    let k = c.curves(sigma, df, n, v, OutOfRange::Error)?;
                    let nq = k.strain.len();
                    let strain_50 = k.strain_of_p_b(0.5);
                    s.compression.push(CompressionNode {
                        bond_strength_pa: sigma,
                        df,
                        n_primaries: n,
                        closure_speed_m_s: v,
                        strain_50,
                        work_50_j: strain_50.map(|e| k.work_at(e)),
                        p_b_top: k.p_b[nq - 1],
                        settled_top: k.settled_top,
                    });
                    if sigma == mid(&strengths) && df == mid(&dfs) && v == mid(&speeds) {
                        let label = format!("N = {n}");
                        let pts = |y: &[f64]| k.strain.iter().copied().zip(y.to_vec()).collect();
                        pb_curves.push((label.clone(), pts(&k.p_b)));
                        work_curves.push((label, pts(&k.work_j)));
                    }
                }
            }
        }
    }
    if let Some(p) = plots {
        let held = format!(
            "bond strength {:e} Pa, Df {}, closure {} m/s",
            mid(&strengths),
            mid(&dfs),
            mid(&speeds)
        );
        for (file, title, y_label, y_scale, curves) in [
            (
                "pb_vs_strain.svg",
                format!("Breakage under compression ({held})"),
                "P_B",
                Scale::Linear,
                &pb_curves,
            ),
            (
                "work_vs_strain.svg",
                format!("Work of the plates ({held})"),
                "work (J)",
                Scale::Log,
                &work_curves,
            ),
        ] {
            let spec = PlotSpec {
                title: &title,
                x_label: "strain (1)",
                y_label,
                x_scale: Scale::Linear,
                y_scale,
            };
            write_atomic(&p.join(file), line_plot_svg(&spec, curves)?.as_bytes())?;
            s.plots.push(file.into());
        }
    }
    Ok(())
}
