//! `comminute mill SCENE.toml --out DIR`: macro DEM of a disc-stirred media mill;
//! `comminute mill export SCENE.toml --out DIR` writes the scene as a LIGGGHTS deck and
//! `comminute mill import DECK --out DIR` reads that deck's LIGGGHTS outputs back.

use crate::error::Result;
use crate::mill::checkpoint::{run_checkpointed, MillCheckpoint};
use crate::mill::{MillOptions, MillScene};
use crate::output::Output;
use clap::{Args, Subcommand};
use std::path::PathBuf;

/// Arguments of `comminute mill`.
#[derive(Debug, Args)]
#[command(args_conflicts_with_subcommands = true, subcommand_negates_reqs = true)]
pub struct MillArgs {
    /// The mill run both ways with LIGGGHTS (instead of a run).
    #[command(subcommand)]
    pub action: Option<MillAction>,
    /// Scene file (TOML), e.g. data/scenes/liggghts_disc_mill.toml.
    #[arg(required = true)]
    pub scene: Option<PathBuf>,
    /// Output folder (replaced atomically).
    #[arg(long, required = true)]
    pub out: Option<PathBuf>,
    /// A reference run to compare with, overriding the scene's `reference`: a LIGGGHTS
    /// reference case, a folder written by `comminute mill import`, or another `comminute
    /// mill` output.
    #[arg(long, value_name = "DIR")]
    pub reference: Option<PathBuf>,
    /// Stirrer tip speed (m/s), overriding the scene.
    #[arg(long)]
    pub tip_speed: Option<f64>,
    /// Total simulated time (s), overriding the scene (spin-up and measurement keep their
    /// shares).
    #[arg(long)]
    pub duration: Option<f64>,
    /// Write a VTK snapshot of the beads every N steps.
    #[arg(long)]
    pub vtk_every: Option<usize>,
    /// Write the complete state to OUT/checkpoint.bin every this many wall-clock seconds (0 =
    /// none); removed when the run ends.
    #[arg(long, default_value_t = 300.0, value_name = "SECONDS")]
    pub checkpoint_every: f64,
    /// Stop after this many steps with a checkpoint (and no outputs), to continue later with
    /// --resume.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Continue from OUT/checkpoint.bin (same scene, options and program); ends with the same
    /// numbers as an uninterrupted run.
    #[arg(long)]
    pub resume: bool,
}

/// The mill with LIGGGHTS.
#[derive(Debug, Subcommand)]
pub enum MillAction {
    /// Write a mill scene as a LIGGGHTS deck (in.run, beads.data, meshes, mill.json) that the
    /// packaged LIGGGHTS runs serially or under `mpirun -np N liggghts -in in.run`.
    Export(ExportArgs),
    /// Turn the outputs of an exported deck's LIGGGHTS run into stress_energy.csv and
    /// summary.json.
    Import(ImportArgs),
}

/// Arguments of `comminute mill export`.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// Scene file (TOML).
    pub scene: PathBuf,
    /// Deck folder (replaced atomically; LIGGGHTS writes its outputs there).
    #[arg(long)]
    pub out: PathBuf,
    /// Stirrer tip speed (m/s), overriding the scene.
    #[arg(long)]
    pub tip_speed: Option<f64>,
    /// Total simulated time (s), overriding the scene.
    #[arg(long)]
    pub duration: Option<f64>,
    /// Export a wet scene's dry mill (LIGGGHTS has no suspension).
    #[arg(long)]
    pub dry: bool,
}

/// Arguments of `comminute mill import`.
#[derive(Debug, Args)]
pub struct ImportArgs {
    /// Deck folder written by `comminute mill export`, after LIGGGHTS ran in it.
    pub deck: PathBuf,
    /// Output folder (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
}

/// Runs `comminute mill`.
pub fn run(a: MillArgs, out: Output) -> Result<()> {
    match a.action {
        Some(MillAction::Export(e)) => return export(e, out),
        Some(MillAction::Import(i)) => return import(i, out),
        None => {}
    }
    let (Some(scene_path), Some(out_dir)) = (a.scene, a.out) else {
        return Err(crate::Error::input("mill: give SCENE and --out DIR"));
    };
    let scene = MillScene::from_toml_file(&scene_path)?;
    let scene_text = std::fs::read(&scene_path).map_err(|e| crate::Error::io(&scene_path, e))?;
    let opts = MillOptions {
        tip_speed_m_s: a.tip_speed,
        duration_s: a.duration,
        progress: !out.quiet,
        vtk_every_steps: a.vtk_every,
        yes: out.yes,
        reference: a.reference,
    };
    let mc = MillCheckpoint {
        input: scene_path.display().to_string(),
        every_s: a.checkpoint_every,
        stop_at_step: a.max_steps,
        resume: a.resume,
        say: !out.quiet,
    };
    if a.max_steps == Some(0) {
        return Err(crate::Error::input("--max-steps 0: need at least one step"));
    }
    if a.checkpoint_every > 0.0 {
        crate::io::checkpoint::catch_stop_signals();
    }
    // Errors of the scene's content name the scene file.
    let named = scene_path.display().to_string();
    let (s, ck) =
        run_checkpointed(&scene, &scene_text, &out_dir, &opts, &mc).map_err(|e| match e {
            crate::Error::Input(m) if !m.contains(&named) && !m.starts_with("--") => {
                crate::Error::Input(format!("{named}: {m}"))
            }
            e => e,
        })?;
    let ck_line = {
        let mut t = String::new();
        if let Some(r) = ck.resumed_from_step {
            t.push_str(&format!("resumed from step {r}; "));
        }
        match &ck.last {
            Some((step, w)) => t.push_str(&format!(
                "{} checkpoint(s) written, the last at step {step} ({:.3} MB in {:.3} s)",
                ck.written,
                w.bytes as f64 / 1e6,
                w.seconds
            )),
            None => t.push_str("no checkpoint written"),
        }
        t
    };
    let Some(s) = s else {
        out.say(format!(
            "mill: stopped after step {} (--max-steps); {ck_line}; continue with --resume",
            a.max_steps.unwrap_or(0)
        ));
        return out.summary(&ck);
    };
    out.say(format!(
        "mill: {} beads, tip {} m/s, {:.3} s simulated in {:.1} s ({:.3e} particle-steps/s)\n  \
         bead-bead collisions {:.4e} /s (5-step sampling {:.4e} /s), mean onset energy {:.3e} J, \
         p99 {:.3e} J\n  mean bead KE {:.4e} J, stirrer torque {:.4} N m, power {:.3} W",
        s.n_beads,
        s.tip_speed_m_s,
        s.duration_s,
        s.wall_seconds,
        s.particle_steps_per_second,
        s.collisions_per_s,
        s.collisions_per_s_sampled,
        s.stress_energy.mean_j,
        s.stress_energy.p99_j,
        s.mean_kinetic_energy_j,
        s.stirrer_torque_nm,
        s.power_w
    ));
    if let Some(r) = &s.reference {
        out.say(format!(
            "  vs reference: KS {:.4} (sampled {:.4}), collisions {:+.1} % (sampled {:+.1} %), KE {:+.1} %, torque {:+.1} %",
            r.ks_onset,
            r.ks_sampled,
            100.0 * r.rel_collisions,
            100.0 * r.rel_collisions_sampled,
            100.0 * r.rel_kinetic_energy,
            100.0 * r.rel_torque
        ));
    }
    out.say(format!("  {ck_line}; wrote {}", out_dir.display()));
    out.summary(&s)
}

/// Runs `comminute mill export`.
fn export(a: ExportArgs, out: Output) -> Result<()> {
    let scene = MillScene::from_toml_file(&a.scene)?;
    let opts = MillOptions {
        tip_speed_m_s: a.tip_speed,
        duration_s: a.duration,
        progress: false,
        yes: out.yes,
        ..MillOptions::default()
    };
    let named = a.scene.display().to_string();
    let d = crate::mill::liggghts_deck::export(&scene, &a.scene, &opts, &a.out, a.dry).map_err(
        |e| match e {
            crate::Error::Input(m) if !m.contains(&named) && !m.starts_with("--") => {
                crate::Error::Input(format!("{named}: {m}"))
            }
            e => e,
        },
    )?;
    if d.fluid_dropped {
        out.say("mill export: the scene's fluid is not exported (--dry): the deck is its dry mill");
    }
    out.say(format!(
        "mill export: {} beads, {} steps of {:e} s, {} contact window(s) of {} steps, meshes: {}\n  \
         wrote {}; run it there with `liggghts -in in.run` (or `mpirun -np N liggghts -in \
         in.run`), then `comminute mill import {} --out DIR`",
        d.n_beads,
        d.n_total,
        d.dt_s,
        d.windows.len(),
        d.windows.first().map_or(0, |w| w[1]),
        if d.meshes.is_empty() {
            "none".to_string()
        } else {
            d.meshes.join(", ")
        },
        a.out.display(),
        a.out.display()
    ));
    out.summary(&d)
}

/// Runs `comminute mill import`.
fn import(a: ImportArgs, out: Output) -> Result<()> {
    let s = crate::mill::liggghts_import::import(&a.deck, &a.out, !out.quiet)?;
    out.say(format!(
        "mill import: {} beads, {} collisions /s, mean onset energy {:.3e} J, p99 {:.3e} J \
         ({:.1} % rebuilt from the elastic estimate, {} duplicate entries)\n  mean bead KE \
         {:.4e} J, stirrer torque {:.4} N m, power {:.3} W{}\n  wrote {}",
        s.n_beads,
        format_args!("{:.4e}", s.collisions_per_s),
        s.stress_energy.mean_j,
        s.stress_energy.p99_j,
        100.0 * s.sampled_fallback_fraction,
        s.duplicate_entries,
        s.mean_kinetic_energy_j,
        s.stirrer_torque_nm,
        s.power_w,
        match (s.wall_seconds, s.mpi_ranks, s.particle_steps_per_second) {
            (Some(w), Some(r), Some(p)) =>
                format!("\n  LIGGGHTS: {w:.1} s on {r} rank(s), {p:.3e} particle-steps/s"),
            _ => String::new(),
        },
        a.out.display()
    ));
    out.summary(&s)
}
