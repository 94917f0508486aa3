//! The report stage: `report.html` (one self-contained page, inline SVG plots from
//! [`crate::plot`]), `summary.json` and the data as CSV, written into the report stage's directory
//! and then published (atomically, file by file) at the top of the run directory.
//!
//! Specific energy is `E_m(t) = P t / m_P`: the stirrer power `P` of the mill stage (torque x
//! angular speed, W) times the grinding time over the mass of product solids in the mill `m_P`
//! (kg), in kJ/kg. It is the gross energy into the mill chamber per product mass (no idle power
//! subtracted: the DEM stirrer has no bearings or seals).

mod page;

use super::cache::{self, KeyBuilder, StageOutcome};
use super::columns::{col, read_columns};
use super::context::Ctx;
use super::stages::{self, PsdRecord};
use crate::error::{Error, Result};
use crate::plot::{
    line_plot_svg, plot_svg, step_curve, tick_label, Curve, Palette, PlotSpec, Scale,
};
use page::{esc, html};
use serde::Serialize;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The plots of a report, by id (`figure#plot-<id>` in `report.html`).
pub const CORE_PLOTS: &[&str] = &["rates", "q3", "Q3", "x50-time"];

/// One stage in the report and the `--json` summary.
#[derive(Debug, Clone, Serialize)]
pub struct StageLine {
    /// Stage name.
    pub name: String,
    /// Time of this run of the stage (s): the computation, or the cache check when cached.
    pub seconds: f64,
    /// True if its outputs were reused.
    pub cached: bool,
    /// Time the stage took when it was computed (s).
    pub computed_seconds: f64,
}

impl StageLine {
    /// From a stage outcome.
    pub fn from(o: &StageOutcome) -> Self {
        Self {
            name: o.record.stage.clone(),
            seconds: o.seconds_now,
            cached: o.cached,
            computed_seconds: o.record.seconds,
        }
    }
}

/// One output time with its specific energy.
#[derive(Debug, Clone, Serialize)]
pub struct X50Line {
    /// Grinding time (s).
    pub t_s: f64,
    /// Median diameter of the mass distribution (um).
    pub x50_um: f64,
    /// 10 % mass quantile (um).
    pub x10_um: f64,
    /// 90 % mass quantile (um).
    pub x90_um: f64,
    /// Specific energy `P t / m_P` (kJ/kg), when the scene has a mill.
    pub specific_energy_kj_kg: Option<f64>,
}

/// The upstream stages the report reads.
#[derive(Debug, Clone, Copy)]
pub struct Upstream<'a> {
    /// Tables stage (table-driven rates only).
    pub tables: Option<&'a StageOutcome>,
    /// Mill stage.
    pub mill: Option<&'a StageOutcome>,
    /// Rates stage.
    pub rates: &'a StageOutcome,
    /// PBE stage.
    pub pbe: &'a StageOutcome,
}

/// Files the report stage publishes at the top of the run directory.
pub const PUBLISHED: &[&str] = &[
    "report.html",
    "summary.json",
    "x50.csv",
    "psd.csv",
    "rates.csv",
    "stress_energy.csv",
];

fn read(p: &Path) -> Result<String> {
    fs::read_to_string(p).map_err(|e| Error::io(p, e))
}

/// One plot of the page: its id, caption and inline SVG.
struct Figure {
    id: String,
    caption: String,
    svg: String,
}

fn figure(id: &str, caption: &str, spec: &PlotSpec, curves: &[Curve]) -> Result<Figure> {
    Ok(Figure {
        id: id.to_string(),
        caption: caption.to_string(),
        svg: line_plot_svg(spec, curves)?,
    })
}

/// A figure of curves ordered in time (one sequential colour map, dark to light).
fn time_figure(id: &str, caption: &str, spec: &PlotSpec, curves: &[Curve]) -> Result<Figure> {
    Ok(Figure {
        id: id.to_string(),
        caption: caption.to_string(),
        svg: plot_svg(spec, curves, &[], Palette::Sequential)?,
    })
}

/// Runs the report stage and publishes its files in the run directory.
pub fn report(ctx: &Ctx, up: Upstream, earlier: &[StageLine]) -> Result<StageOutcome> {
    let scene = ctx.scene;
    let mut key = KeyBuilder::new("report");
    key.part("scene", scene.text.as_bytes());
    key.part("origin", scene.origin.as_bytes());
    for (label, o) in [
        ("tables", up.tables),
        ("mill", up.mill),
        ("rates", Some(up.rates)),
        ("pbe", Some(up.pbe)),
    ] {
        if let Some(o) = o {
            key.part(label, o.record.output_hash.as_bytes());
        }
    }
    let dir = ctx.stage_dir("report");
    let outcome = cache::run_stage(&dir, "report", &key.finish(), ctx.force, |work| {
        write_report(ctx, up, earlier, work)
    })?;
    for name in PUBLISHED {
        let src = dir.join(name);
        if !src.exists() {
            continue;
        }
        let dst = ctx.out_dir.join(name);
        let same = dst.exists() && cache::hash_file(&dst)? == cache::hash_file(&src)?;
        if !same {
            let bytes = fs::read(&src).map_err(|e| Error::io(&src, e))?;
            crate::io::write_atomic(&dst, &bytes)?;
        }
    }
    // The run's own stage times (the report stage's copy, cached with it, is the run that
    // computed it).
    let mut st = String::from("stage,seconds_this_run,computed_seconds,cached_in_this_run\n");
    for s in earlier.iter().chain([&StageLine::from(&outcome)]) {
        let _ = writeln!(
            st,
            "{},{},{},{}",
            s.name, s.seconds, s.computed_seconds, s.cached
        );
    }
    crate::io::write_atomic(&ctx.out_dir.join("stage_times.csv"), st.as_bytes())?;
    Ok(outcome)
}

fn write_report(ctx: &Ctx, up: Upstream, earlier: &[StageLine], work: &Path) -> Result<()> {
    let scene = ctx.scene;
    let mut warnings: Vec<String> = Vec::new();
    // What the rates stage found worth a warning (rates.json `warnings`).
    if let Ok(text) = std::fs::read_to_string(up.rates.dir.join("rates.json")) {
        if let Ok(v) = serde_json::from_str::<serde_json::Value>(&text) {
            if let Some(a) = v["warnings"].as_array() {
                warnings.extend(a.iter().filter_map(|w| w.as_str().map(String::from)));
            }
        }
    }
    let mut figures: Vec<Figure> = Vec::new();
    let mut mill_summary = serde_json::Value::Null;
    // Mill: stress energy distribution and power.
    let mut power_w = None;
    if let Some(m) = up.mill {
        let sp = m.dir.join("summary.json");
        mill_summary = serde_json::from_str(&read(&sp)?)
            .map_err(|e| Error::input(format!("{}: {e}", sp.display())))?;
        power_w = mill_summary["power_w"].as_f64().map(f64::abs);
        let se = m.dir.join("stress_energy.csv");
        let (h, c) = read_columns(&se)?;
        let (lo, hi, rate) = (
            col(&h, &c, "e_lo_j", &se)?,
            col(&h, &c, "e_hi_j", &se)?,
            col(&h, &c, "rate_per_s", &se)?,
        );
        // The collisions and, where the run counted them, the stress events (the rates read
        // these), both bead-bead.
        let mut series = vec![("collisions", lo.to_vec(), hi.to_vec(), rate.to_vec())];
        let sev = m.dir.join("stress_events.csv");
        if sev.exists() {
            let (h, c) = read_columns(&sev)?;
            series.push((
                "stress events",
                col(&h, &c, "e_lo_j", &sev)?.to_vec(),
                col(&h, &c, "e_hi_j", &sev)?.to_vec(),
                col(&h, &c, "rate_bead_bead_per_s", &sev)?.to_vec(),
            ));
        }
        let (mut density, mut cumulative) = (Vec::new(), Vec::new());
        for (name, lo, hi, rate) in &series {
            let total: f64 = rate.iter().sum();
            // A step per bin; an empty bin leaves a gap on the log axis.
            density.push((
                name.to_string(),
                step_curve((0..lo.len()).map(|i| (lo[i], hi[i], rate[i] / (hi[i] / lo[i]).ln()))),
            ));
            let mut acc = 0.0;
            let cum: Vec<(f64, f64)> = (0..lo.len())
                .map(|i| {
                    acc += rate[i];
                    (hi[i], acc / total)
                })
                .collect();
            cumulative.push((name.to_string(), cum));
        }
        figures.push(figure(
            "se",
            "Stress energy distribution of the bead-bead contacts (onset normal energy 1/2 m_eff \
             v_n^2, log bins, drawn as steps; a gap is an empty bin), per second and ln SE: every \
             collision, and the stress events (a pair's contacts counted once until its gap opens \
             beyond the lubrication range, at the largest of their energies), which the \
             breakage rates read.",
            &PlotSpec {
                title: "Stress energy distribution",
                x_label: "stress energy SE (J)",
                y_label: "per s per ln SE",
                x_scale: Scale::Log,
                y_scale: Scale::Log,
            },
            &density,
        )?);
        figures.push(figure(
            "se-cumulative",
            "Cumulative share of the collisions and of the stress events below SE.",
            &PlotSpec {
                title: "Stress energy: cumulative",
                x_label: "stress energy SE (J)",
                y_label: "share below SE",
                x_scale: Scale::Log,
                y_scale: Scale::Linear,
            },
            &cumulative,
        )?);
        fs::copy(&se, work.join("stress_energy.csv")).map_err(|e| Error::io(&se, e))?;
    }
    // Tables: the compression, fracture, capture and drag tables used.
    if let Some(t) = up.tables {
        for (id, caption, spec, curves) in super::wiring::table_plots(&t.dir)? {
            figures.push(figure(&id, &caption, &spec.as_spec(), &curves)?);
        }
    }
    // Rates.
    let rp = up.rates.dir.join("rates.csv");
    let (h, c) = read_columns(&rp)?;
    let rate_pts: Vec<(f64, f64)> = col(&h, &c, "d_um", &rp)?
        .iter()
        .zip(col(&h, &c, "rate_per_s", &rp)?)
        .map(|(&d, &s)| (d, s))
        .collect();
    fs::copy(&rp, work.join("rates.csv")).map_err(|e| Error::io(&rp, e))?;
    figures.push(figure(
        "rates",
        "Selection rate S(d) the PBE used (1/s), at the pivots of its grid.",
        &PlotSpec {
            title: "Breakage rate",
            x_label: "particle size d (um)",
            y_label: "S (1/s)",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &[("S(d)".into(), rate_pts)],
    )?);
    // Where the product's needs lie on the mill's distribution (strain-indexed rates).
    let tp = up.rates.dir.join("terms.csv");
    if tp.is_file() {
        figures.push(needs_figure(&tp, &up.pbe.dir.join("psd.csv"))?);
        fs::copy(&tp, work.join("terms.csv")).map_err(|e| Error::io(&tp, e))?;
    }
    // PSD(t).
    let pp = up.pbe.dir.join("psd.csv");
    let (h, c) = read_columns(&pp)?;
    let (t, d, q3, cq3) = (
        col(&h, &c, "t_s", &pp)?,
        col(&h, &c, "d_um", &pp)?,
        col(&h, &c, "q3_per_ln_d", &pp)?,
        col(&h, &c, "Q3", &pp)?,
    );
    let mut q3_curves: Vec<Curve> = Vec::new();
    let mut cq3_curves: Vec<Curve> = Vec::new();
    let mut i = 0;
    while i < t.len() {
        let t0 = t[i];
        let mut a = Vec::new();
        let mut b = Vec::new();
        while i < t.len() && t[i] == t0 {
            a.push((d[i], q3[i]));
            b.push((d[i], cq3[i]));
            i += 1;
        }
        q3_curves.push((format!("t = {} s", tick_label(&t0)), a));
        cq3_curves.push((format!("t = {} s", tick_label(&t0)), b));
    }
    fs::copy(&pp, work.join("psd.csv")).map_err(|e| Error::io(&pp, e))?;
    figures.push(time_figure(
        "q3",
        "Mass density q3 per ln d of the product at the output times.",
        &PlotSpec {
            title: "PSD(t): q3",
            x_label: "particle size d (um)",
            y_label: "q3 (per ln d)",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        },
        &q3_curves,
    )?);
    figures.push(time_figure(
        "Q3",
        "Cumulative mass distribution Q3 of the product at the output times.",
        &PlotSpec {
            title: "PSD(t): Q3",
            x_label: "particle size d (um)",
            y_label: "Q3",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        },
        &cq3_curves,
    )?);
    // x50 over time and specific energy.
    let records: Vec<PsdRecord> = stages::read_pbe_records(&up.pbe.dir)?;
    let product_mass_kg = match up.mill {
        Some(m) => super::wiring::product_mass_kg(scene, &m.dir)?,
        None => None,
    };
    let per_kg = match (power_w, product_mass_kg) {
        (Some(p), Some(m)) if m > 0.0 => Some(p / m),
        _ => None,
    };
    let x50: Vec<X50Line> = records
        .iter()
        .map(|r| X50Line {
            t_s: r.t_s,
            x50_um: r.d50_um,
            x10_um: r.d10_um,
            x90_um: r.d90_um,
            specific_energy_kj_kg: per_kg.map(|p| p * r.t_s / 1e3),
        })
        .collect();
    let worst_mass = records
        .iter()
        .map(|r| r.mass_rel_change.abs())
        .fold(0.0, f64::max);
    // The schemes conserve mass to round-off; more means a bug or a broken kernel.
    if worst_mass > 1e-9 {
        warnings.push(format!(
            "PBE mass balance: total mass changed by {worst_mass:.2e} (relative)"
        ));
    }
    if let (Some(first), Some(last)) = (records.first(), records.last()) {
        if (last.d50_um / first.d50_um - 1.0).abs() < 1e-3 {
            warnings.push(format!(
                "x50 did not change over the grinding time ({:.4} um -> {:.4} um): the stresses \
                 are below what breaks this product, or the grinding time is too short",
                first.d50_um, last.d50_um
            ));
        }
    }
    let share = records
        .iter()
        .map(|r| r.rate_share_outside_tables)
        .fold(0.0, f64::max);
    if share > 0.0 {
        warnings.push(format!(
            "{:.2} % of the breakage rate (mass-weighted, largest over the output times) came \
             from outside the tables (edge values used; terms.csv lists every term)",
            100.0 * share
        ));
    }
    let mut x50csv = String::from("t_s,x10_um,x50_um,x90_um,specific_energy_kj_kg\n");
    for r in &x50 {
        let _ = writeln!(
            x50csv,
            "{},{:e},{:e},{:e},{}",
            r.t_s,
            r.x10_um,
            r.x50_um,
            r.x90_um,
            r.specific_energy_kj_kg
                .map(|e| format!("{e:e}"))
                .unwrap_or_default()
        );
    }
    fs::write(work.join("x50.csv"), &x50csv).map_err(|e| Error::io(work, e))?;
    let quant = |f: fn(&X50Line) -> f64, name: &str| -> Curve {
        (
            name.into(),
            x50.iter()
                .filter(|r| r.t_s > 0.0)
                .map(|r| (r.t_s, f(r)))
                .collect(),
        )
    };
    figures.push(figure(
        "x50-time",
        "Mass quantiles x10, x50, x90 of the product against grinding time.",
        &PlotSpec {
            title: "x50 over grinding time",
            x_label: "grinding time t (s)",
            y_label: "size (um)",
            x_scale: Scale::Log,
            y_scale: Scale::Log,
        },
        &[
            quant(|r| r.x10_um, "x10"),
            quant(|r| r.x50_um, "x50"),
            quant(|r| r.x90_um, "x90"),
        ],
    )?);
    if per_kg.is_some() {
        let pts: Vec<(f64, f64)> = x50
            .iter()
            .filter_map(|r| r.specific_energy_kj_kg.map(|e| (e, r.x50_um)))
            .filter(|p| p.0 > 0.0)
            .collect();
        figures.push(figure(
            "x50-energy",
            "x50 against the specific energy E_m = P t / m_P (stirrer power times grinding time \
             over the mass of product solids in the mill).",
            &PlotSpec {
                title: "x50 over specific energy",
                x_label: "specific energy E_m (kJ/kg)",
                y_label: "x50 (um)",
                x_scale: Scale::Log,
                y_scale: Scale::Log,
            },
            &[("x50".into(), pts)],
        )?);
    } else if up.mill.is_some() {
        warnings.push("no stirrer power or product mass: x50 vs specific energy not drawn".into());
    }
    // Stage times: the stages before the report, as the run that computes it saw them.
    let mut st = String::from("stage,computed_seconds,cached_in_this_run\n");
    for s in earlier {
        let _ = writeln!(st, "{},{},{}", s.name, s.computed_seconds, s.cached);
    }
    fs::write(work.join("stage_times.csv"), &st).map_err(|e| Error::io(work, e))?;
    let plots: Vec<&str> = figures.iter().map(|f| f.id.as_str()).collect();
    let summary = serde_json::json!({
        "title": scene.file.title,
        "scene": scene.origin,
        "stages": earlier,
        "mill": mill_summary,
        "product_mass_kg": product_mass_kg,
        "stirrer_power_w": power_w,
        "specific_energy_definition": "E_m = P t / m_P: stirrer power (torque x angular speed) \
            times grinding time over the mass of product solids in the mill, kJ/kg",
        "x50_um": x50,
        "rate_share_outside_tables": records
            .iter()
            .map(|r| r.rate_share_outside_tables)
            .fold(0.0, f64::max),
        "warnings": warnings,
        "plots": plots,
    });
    let text = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    fs::write(work.join("summary.json"), text).map_err(|e| Error::io(work, e))?;
    let tables_html = match up.tables {
        Some(t) => tables_section(&t.dir)?,
        None => String::new(),
    };
    let html = html(
        scene,
        &figures,
        earlier,
        &x50,
        &warnings,
        &mill_summary,
        product_mass_kg,
        &tables_html,
        records
            .iter()
            .map(|r| r.rate_share_outside_tables)
            .fold(0.0, f64::max),
    );
    fs::write(work.join("report.html"), html).map_err(|e| Error::io(work, e))
}

/// The plot of where the breakage comes from on the mill's distribution: against the normal
/// onset energy SE, the cumulative share of the contacts, the cumulative share of the breakage
/// rate weighted by the start PSD's mass, and the mean P_B over the offsets of the class that
/// carries most of it.
fn needs_figure(terms: &Path, psd: &Path) -> Result<Figure> {
    let (h, c) = read_columns(terms)?;
    let (class, se, f, p_b, rate) = (
        col(&h, &c, "class", terms)?,
        col(&h, &c, "se_j", terms)?,
        col(&h, &c, "stresses_per_s", terms)?,
        col(&h, &c, "p_b", terms)?,
        col(&h, &c, "rate_per_s", terms)?,
    );
    let (hp, cp) = read_columns(psd)?;
    let (t, mf) = (
        col(&hp, &cp, "t_s", psd)?,
        col(&hp, &cp, "mass_fraction", psd)?,
    );
    // Mass fractions of the start (the rows of t = 0 are the first, one per class).
    let n0: Vec<f64> = t
        .iter()
        .zip(mf)
        .take_while(|(t, _)| **t == 0.0)
        .map(|(_, m)| *m)
        .collect();
    let mass = |k: usize| n0.get(class[k] as usize).copied().unwrap_or(0.0);
    let mut by_class = vec![0.0; n0.len().max(1)];
    for k in 0..class.len() {
        if let Some(b) = by_class.get_mut(class[k] as usize) {
            *b += mass(k) * rate[k];
        }
    }
    let top = by_class
        .iter()
        .enumerate()
        .max_by(|a, b| a.1.total_cmp(b.1))
        .map(|(i, _)| i as f64)
        .unwrap_or(0.0);
    let mut energies: Vec<f64> = se.to_vec();
    energies.sort_by(f64::total_cmp);
    energies.dedup();
    let cumulative = |w: &dyn Fn(usize) -> f64| -> Vec<(f64, f64)> {
        let per: Vec<f64> = energies
            .iter()
            .map(|e| (0..se.len()).filter(|&k| se[k] == *e).map(w).sum())
            .collect();
        let total: f64 = per.iter().sum();
        let mut acc = 0.0;
        energies
            .iter()
            .zip(&per)
            .map(|(e, p)| {
                acc += p;
                (*e, if total > 0.0 { acc / total } else { 0.0 })
            })
            .collect()
    };
    // Contacts: each (contact kind, bin) once, from the top class's terms.
    let contacts = cumulative(&|k| if class[k] == top { f[k] } else { 0.0 });
    let rates = cumulative(&|k| mass(k) * rate[k]);
    let pb: Vec<(f64, f64)> = energies
        .iter()
        .map(|e| {
            let (mut a, mut b) = (0.0, 0.0);
            for k in 0..se.len() {
                if class[k] == top && se[k] == *e {
                    a += f[k] * p_b[k];
                    b += f[k];
                }
            }
            (*e, if b > 0.0 { a / b } else { 0.0 })
        })
        .collect();
    figure(
        "needs",
        &format!(
            "Where the product's breakage lies on the mill's distribution: against the normal \
             onset energy SE of the stresses (bead-bead, bead-chamber, bead-stirrer; the \
             run's stress events), the cumulative share of the stresses, of the breakage rate \
             (weighted by the start PSD's mass), and the mean P_B over the offsets in the gap \
             for class {top} (the class carrying most of the rate)."
        ),
        &PlotSpec {
            title: "Stressing: contacts, breakage rate and P_B over SE",
            x_label: "normal onset energy SE (J)",
            y_label: "share / P_B",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        },
        &[
            ("stresses below SE".into(), contacts),
            ("breakage rate below SE".into(), rates),
            (format!("mean P_B, class {top}"), pb),
        ],
    )
}

/// The tables used: name, description, axes and provenance of every table sidecar.
fn tables_section(dir: &Path) -> Result<String> {
    let mut h = String::from(
        "<h2>Tables used</h2>\n<table><tr><th>table</th><th>axes</th><th>built</th></tr>\n",
    );
    for rel in cache::list_files(dir)? {
        if rel.extension().and_then(|e| e.to_str()) != Some("json") {
            continue;
        }
        let p = dir.join(&rel);
        let Ok(v) = serde_json::from_str::<serde_json::Value>(&read(&p)?) else {
            continue;
        };
        let Some(axes) = v["axes"].as_array() else {
            continue;
        };
        let axes: Vec<String> = axes
            .iter()
            .map(|a| {
                let pts = a["points"].as_array().map(Vec::len).unwrap_or(0);
                let first = a["points"][0].as_f64().unwrap_or(f64::NAN);
                let last = a["points"][pts.saturating_sub(1)]
                    .as_f64()
                    .unwrap_or(f64::NAN);
                format!(
                    "{} ({}): {pts} points {} .. {}",
                    a["name"].as_str().unwrap_or("?"),
                    a["unit"].as_str().unwrap_or("?"),
                    crate::plot::tick_label(&first),
                    crate::plot::tick_label(&last)
                )
            })
            .collect();
        let prov = &v["provenance"];
        let _ = writeln!(
            h,
            "<tr><td style=\"text-align:left\"><b>{}</b><br>{}</td><td style=\"text-align:left\">{}</td>\
             <td style=\"text-align:left\">{} {}<br>{}<br>git {}</td></tr>",
            esc(&rel.to_string_lossy()),
            esc(v["description"].as_str().unwrap_or("")),
            esc(&axes.join("<br>")).replace("&lt;br&gt;", "<br>"),
            esc(prov["toolkit"].as_str().unwrap_or("")),
            esc(prov["toolkit_version"].as_str().unwrap_or("")),
            esc(prov["date_utc"].as_str().unwrap_or("")),
            esc(prov["git_revision"].as_str().unwrap_or("-")),
        );
    }
    h.push_str("</table>\n");
    Ok(h)
}
