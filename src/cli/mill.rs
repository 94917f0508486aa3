//! `comminute mill SCENE.toml --out DIR`: macro DEM of a disc-stirred media mill.

use crate::error::Result;
use crate::mill::checkpoint::{run_checkpointed, MillCheckpoint};
use crate::mill::{MillOptions, MillScene};
use crate::output::Output;
use clap::Args;
use std::path::PathBuf;

/// Arguments of `comminute mill`.
#[derive(Debug, Args)]
pub struct MillArgs {
    /// Scene file (TOML), e.g. data/scenes/liggghts_disc_mill.toml.
    pub scene: PathBuf,
    /// Output folder (replaced atomically).
    #[arg(long)]
    pub out: PathBuf,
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

/// Runs `comminute mill`.
pub fn run(a: MillArgs, out: Output) -> Result<()> {
    let scene = MillScene::from_toml_file(&a.scene)?;
    let scene_text = std::fs::read(&a.scene).map_err(|e| crate::Error::io(&a.scene, e))?;
    let opts = MillOptions {
        tip_speed_m_s: a.tip_speed,
        duration_s: a.duration,
        progress: !out.quiet,
        vtk_every_steps: a.vtk_every,
        yes: out.yes,
    };
    let mc = MillCheckpoint {
        input: a.scene.display().to_string(),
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
    let named = a.scene.display().to_string();
    let (s, ck) =
        run_checkpointed(&scene, &scene_text, &a.out, &opts, &mc).map_err(|e| match e {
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
    out.say(format!("  {ck_line}; wrote {}", a.out.display()));
    out.summary(&s)
}
