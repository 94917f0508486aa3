//! `comminute run`: the whole chain (tables -> mill -> rates -> PBE -> report) for a scene, the
//! embedded default scene when none is given.

use crate::error::Result;
use crate::output::Output;
use crate::pipeline::{self, RunOptions, Scene};
use clap::Args;
use serde::Serialize;
use std::path::PathBuf;

/// Arguments of `comminute run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The scene (TOML: material, mill, product, grinding, pbe); default: the embedded
    /// `data/scenes/default.toml`.
    pub scene: Option<PathBuf>,
    /// Run directory: stages are cached there, `report.html` and the data land there.
    #[arg(long, default_value = "out/run")]
    pub out: PathBuf,
    /// Recompute every stage even if its inputs did not change.
    #[arg(long)]
    pub force: bool,
    /// Build missing tables with `comminute tables build` (the scene's material.tables_config).
    #[arg(long = "build-tables")]
    pub build_tables: bool,
}

#[derive(Debug, Serialize)]
struct JsonSummary<'a> {
    command: &'static str,
    report: String,
    stages: &'a [pipeline::StageLine],
    x50_um: &'a [pipeline::X50Line],
    rate_share_outside_tables: f64,
    rate_share_oblique: [f64; 2],
    mass_below_primary: Option<f64>,
    warnings: &'a [String],
}

/// Runs `comminute run`.
pub fn run(args: RunArgs, out: Output) -> Result<()> {
    let t0 = std::time::Instant::now();
    let scene = match &args.scene {
        Some(p) => Scene::from_toml_file(p)?,
        None => Scene::embedded_default()?,
    };
    out.say(format!(
        "comminute run: {} -> {}",
        scene.origin,
        args.out.display()
    ));
    let s = pipeline::run(
        &scene,
        &RunOptions {
            out_dir: args.out.clone(),
            force: args.force,
            build_tables: args.build_tables,
        },
        out,
    )?;
    for w in &s.warnings {
        out.say(format!("warning: {w}"));
    }
    if let (Some(first), Some(last)) = (s.x50_um.first(), s.x50_um.last()) {
        out.say(format!(
            "x50: {:.3} um at t = 0 -> {:.3} um at t = {} s",
            first.x50_um, last.x50_um, last.t_s
        ));
    }
    out.say(format!(
        "breakage rate from outside the tables: {:.2} %",
        100.0 * s.rate_share_outside_tables
    ));
    out.say(format!(
        "breakage rate from oblique contacts (surfaces sliding faster than they approach): \
         {:.1} - {:.1} %",
        100.0 * s.rate_share_oblique[0],
        100.0 * s.rate_share_oblique[1]
    ));
    out.say(format!(
        "report: {} ({:.1} s)",
        s.report.display(),
        t0.elapsed().as_secs_f64()
    ));
    out.summary(&JsonSummary {
        command: "run",
        report: s.report.display().to_string(),
        stages: &s.stages,
        x50_um: &s.x50_um,
        rate_share_outside_tables: s.rate_share_outside_tables,
        rate_share_oblique: s.rate_share_oblique,
        mass_below_primary: s.mass_below_primary,
        warnings: &s.warnings,
    })
}
