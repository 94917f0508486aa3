//! The whole chain in one call (`comminute run`): tables -> mill -> rates -> PBE -> report.
//!
//! - [`scene`]: the scene TOML (material, mill, product, grinding, PBE), with errors naming the
//!   key and line.
//! - [`cache`]: each stage in its own directory of the run directory, keyed by a SHA-256 of its
//!   inputs; reused when unchanged, written atomically, so an interrupted run resumes at the stage
//!   it was in.
//! - [`stages`]: rates and PBE; [`wiring`]: the tables and mill stages and the table-driven
//!   kernels; [`report`]: `report.html`, `summary.json`, CSVs.
//!
//! Run directory layout: `DIR/report.html`, `DIR/summary.json`, `DIR/*.csv` (published by the
//! report stage) and `DIR/stages/{tables,mill,rates,pbe,report}/` with each stage's files and
//! `stage.json`.

pub mod cache;
pub mod columns;
pub mod context;
pub mod mill_stage;
pub mod report;
pub mod scaled_mill;
pub mod scene;
pub mod stages;
pub mod wiring;

use crate::error::Result;
use crate::output::Output;
use context::Ctx;
pub use report::{StageLine, X50Line};
pub use scene::Scene;
use serde::Serialize;
use std::path::{Path, PathBuf};

/// Options of a run.
#[derive(Debug, Clone)]
pub struct RunOptions {
    /// The run directory (created if missing).
    pub out_dir: PathBuf,
    /// Recompute every stage.
    pub force: bool,
    /// Build missing tables with `comminute tables build`.
    pub build_tables: bool,
}

/// What a run did: the report's path, the stages (time, cached) and x50 over time.
#[derive(Debug, Clone, Serialize)]
pub struct RunSummary {
    /// Path of `report.html`.
    pub report: PathBuf,
    /// The stages in order, the report last.
    pub stages: Vec<StageLine>,
    /// x50 (um) over grinding time (with the specific energy where known).
    pub x50_um: Vec<X50Line>,
    /// Share of the mass-weighted breakage rate from outside the tables, the largest over the
    /// output times (1); 0 for analytic rates.
    pub rate_share_outside_tables: f64,
    /// Smallest and largest over the output times of the share of the mass-weighted breakage
    /// rate from contacts whose surfaces slide faster than they approach (1).
    pub rate_share_oblique: [f64; 2],
    /// Largest mass fraction below one primary over the output times (1), when the rates know
    /// the primary.
    pub mass_below_primary: Option<f64>,
    /// Warnings of the report.
    pub warnings: Vec<String>,
}

/// Most of the breakage rate that may come from outside the tables unless the scene says
/// `outside_tables = "clamp"` (1).
pub const MAX_SHARE_OUTSIDE_TABLES: f64 = 0.05;

/// Runs the chain for `scene` into `opts.out_dir`.
pub fn run(scene: &Scene, opts: &RunOptions, out: Output) -> Result<RunSummary> {
    let scene_path = std::path::Path::new(&scene.origin);
    let inputs: &[&std::path::Path] = if scene_path.is_file() {
        &[scene_path]
    } else {
        &[]
    };
    crate::io::atomic::claim_dir(&opts.out_dir, inputs)?;
    let ctx = Ctx {
        scene,
        out_dir: opts.out_dir.clone(),
        force: opts.force,
        build_tables: opts.build_tables,
        out,
    };
    let table_driven = scene.file.rates.analytic_rate.is_none();
    let n_stages = 3 + usize::from(table_driven) + usize::from(scene.file.mill.is_some());
    let mut k = 0;
    let mut lines: Vec<StageLine> = Vec::new();
    let mut step = |name: &str, lines: &mut Vec<StageLine>, o: &cache::StageOutcome| {
        k += 1;
        out.say(format!(
            "[{k}/{n_stages}] {name:<7} {}  {:.2} s",
            if o.cached { "cached" } else { "done  " },
            o.seconds_now
        ));
        lines.push(StageLine::from(o));
    };
    let spinner = |name: &str| {
        let pb = if out.quiet {
            indicatif::ProgressBar::hidden()
        } else {
            indicatif::ProgressBar::new_spinner()
        };
        pb.set_message(format!("{name} ..."));
        pb.enable_steady_tick(std::time::Duration::from_millis(200));
        pb
    };
    let tables = if table_driven {
        let pb = spinner("tables");
        let t = wiring::tables_stage(&ctx);
        pb.finish_and_clear();
        let t = t?;
        step("tables", &mut lines, &t);
        Some(t)
    } else {
        None
    };
    let mill = if scene.file.mill.is_some() {
        let m = mill_stage::mill_stage(&ctx)?;
        step("mill", &mut lines, &m);
        Some(m)
    } else {
        None
    };
    let pb = spinner("rates");
    let rates = stages::rates(&ctx, tables.as_ref(), mill.as_ref());
    pb.finish_and_clear();
    let rates = rates?;
    step("rates", &mut lines, &rates);
    let pb = spinner("pbe");
    let pbe = stages::pbe_stage(&ctx, &rates, tables.as_ref());
    pb.finish_and_clear();
    let pbe = pbe?;
    step("pbe", &mut lines, &pbe);
    let records = stages::read_pbe_records(&pbe.dir)?;
    let share = records
        .iter()
        .map(|r| r.rate_share_outside_tables)
        .fold(0.0, f64::max);
    let oblique = records
        .iter()
        .map(|r| r.rate_share_oblique)
        .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], v| {
            [lo.min(v), hi.max(v)]
        });
    let oblique = if records.is_empty() {
        [0.0, 0.0]
    } else {
        oblique
    };
    let below = records
        .iter()
        .filter_map(|r| r.mass_below_primary)
        .reduce(f64::max);
    let clamp = scene
        .file
        .material
        .as_ref()
        .map(|m| m.policy() == reduced_models::OutOfRange::Clamp)
        .unwrap_or(false);
    if share > MAX_SHARE_OUTSIDE_TABLES && !clamp {
        return Err(crate::Error::input(format!(
            "{}: {:.1} % of the breakage rate (mass-weighted, largest over the output times) \
             comes from outside the tables (more than {:.0} %): extend the tables (see \
             {}/terms.csv for the contacts and classes) or set material.outside_tables = \
             \"clamp\" to accept the edge values",
            scene.origin,
            100.0 * share,
            100.0 * MAX_SHARE_OUTSIDE_TABLES,
            rates.dir.display()
        )));
    }
    let pb = spinner("report");
    let rep = report::report(
        &ctx,
        report::Upstream {
            tables: tables.as_ref(),
            mill: mill.as_ref(),
            rates: &rates,
            pbe: &pbe,
        },
        &lines,
    );
    pb.finish_and_clear();
    let rep = rep?;
    step("report", &mut lines, &rep);
    let summary_path = opts.out_dir.join("summary.json");
    let summary: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(&summary_path).map_err(|e| crate::Error::io(&summary_path, e))?,
    )
    .map_err(|e| crate::Error::input(format!("{}: {e}", summary_path.display())))?;
    let x50_um = read_x50(&opts.out_dir.join("x50.csv"))?;
    let warnings = summary["warnings"]
        .as_array()
        .map(|a| {
            a.iter()
                .filter_map(|w| w.as_str().map(str::to_string))
                .collect()
        })
        .unwrap_or_default();
    Ok(RunSummary {
        report: opts.out_dir.join("report.html"),
        stages: lines,
        x50_um,
        rate_share_outside_tables: share,
        rate_share_oblique: oblique,
        mass_below_primary: below,
        warnings,
    })
}

fn read_x50(p: &Path) -> Result<Vec<X50Line>> {
    let (h, c) = columns::read_columns(p)?;
    let get = |name: &str| {
        h.iter()
            .position(|x| x == name)
            .map(|i| c[i].clone())
            .ok_or_else(|| crate::Error::input(format!("{}: no column {name}", p.display())))
    };
    let (t, x10, x50, x90, e) = (
        get("t_s")?,
        get("x10_um")?,
        get("x50_um")?,
        get("x90_um")?,
        get("specific_energy_kj_kg")?,
    );
    Ok((0..t.len())
        .map(|i| X50Line {
            t_s: t[i],
            x50_um: x50[i],
            x10_um: x10[i],
            x90_um: x90[i],
            specific_energy_kj_kg: e[i].is_finite().then_some(e[i]),
        })
        .collect())
}
