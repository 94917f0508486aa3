//! Checkpoints of a mill run (`comminute mill --checkpoint-every S`, `--max-steps N`,
//! `--resume`): the whole [`MillSim`] (beads, pair and wall contact states with their onset
//! data, candidate lists, neighbour list, body angles, bead order, step counter) and every
//! accumulator of the time loop (onset energies and histograms, the 5-step sampling emulation's
//! snapshot ids, time-series text and running sums, torque and kinetic-energy means, profiles),
//! so that a resumed run writes the same `stress_energy.csv`, `timeseries.csv` and
//! `summary.json` numbers as an uninterrupted one (but for the wall-clock figures).
//!
//! Left out: VTK snapshots written before the checkpoint are not carried over (they were in the
//! stopped run's unfinished output folder); a resumed run writes those from its restart on.

use super::sim::MillSim;
use super::totals::RunTotals;
use super::{build, run_built, MillOptions, MillScene, MillSummary};
use crate::error::Result;
pub use crate::io::checkpoint::CheckpointReport;
use crate::io::checkpoint::{self as ck, Header, Schedule};
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Kind of run in the checkpoint header.
const KIND: &str = "mill";

/// The state of a mill run between two steps, borrowed from the time loop for writing.
#[derive(Serialize)]
pub(super) struct StateRef<'a> {
    /// Steps done.
    pub step: u64,
    /// Wall-clock seconds of the time loop so far.
    pub wall_s: f64,
    /// The simulation.
    pub sim: &'a MillSim,
    /// The time loop's running totals.
    pub totals: &'a RunTotals,
}

/// The state of a mill run read back from a checkpoint (the fields of [`StateRef`], owned).
#[derive(Deserialize)]
pub(super) struct State {
    /// Steps done.
    pub step: u64,
    /// Wall-clock seconds of the time loop so far.
    pub wall_s: f64,
    /// The simulation.
    pub sim: MillSim,
    /// The time loop's running totals.
    pub totals: RunTotals,
}

/// Checkpointing of a mill run.
#[derive(Debug, Clone)]
pub struct MillCheckpoint {
    /// The scene file as given (named in the checkpoint and its messages).
    pub input: String,
    /// Wall-clock seconds between checkpoints (0 = none on the clock).
    pub every_s: f64,
    /// Stop after this many steps, writing a checkpoint there (no outputs are written).
    pub stop_at_step: Option<u64>,
    /// Continue from `OUT/checkpoint.bin` instead of starting afresh.
    pub resume: bool,
    /// Say on stderr when a checkpoint is written or read.
    pub say: bool,
}

/// Checkpoint control handed to the time loop.
pub(super) struct Ctl {
    schedule: Option<Schedule>,
    path: PathBuf,
    stop_at: Option<u64>,
    header: Header,
    resumed: Option<Box<State>>,
    say: bool,
    report: CheckpointReport,
}

impl Ctl {
    /// The state to resume from, once.
    pub(super) fn take_resumed(&mut self) -> Option<Box<State>> {
        self.resumed.take()
    }

    /// True when a checkpoint is due after step `s`: the stop step, or every 200 steps once the
    /// interval has passed.
    #[inline]
    pub(super) fn due(&self, s: u64) -> bool {
        self.stop_at == Some(s)
            || (s.is_multiple_of(200)
                && self
                    .schedule
                    .as_ref()
                    .is_some_and(|c| c.due() || ck::stop_requested()))
    }

    /// Writes `st` (after step `st.step` of `n_total`); true when the run stops here.
    pub(super) fn write(
        &mut self,
        st: &StateRef<'_>,
        n_total: u64,
        pb: &indicatif::ProgressBar,
    ) -> Result<bool> {
        let position = format!(
            "step {} of {n_total} (t = {:.6e} s)",
            st.step,
            st.step as f64 * st.sim.dt
        );
        self.header.position = position.clone();
        self.header.step = st.step;
        let w = ck::write(&self.path, &self.header, st)?;
        if self.say {
            let msg = ck::describe(&self.path, &w, &position);
            pb.suspend(|| eprintln!("{msg}"));
        }
        if let Some(s) = &mut self.schedule {
            s.written();
        }
        self.report.written += 1;
        self.report.last = Some((st.step, w));
        if ck::stop_requested() {
            pb.finish_and_clear();
            return Err(ck::stopped_error(&self.path, &position));
        }
        let stop = self.stop_at == Some(st.step);
        self.report.stopped = stop;
        Ok(stop)
    }
}

/// sha256 of a mill run's input: the scene text and the options that change the run.
fn input_hash(scene_text: &[u8], opts: &MillOptions) -> String {
    let o = format!(
        "tip_speed_m_s={:?} duration_s={:?} vtk_every_steps={:?}",
        opts.tip_speed_m_s, opts.duration_s, opts.vtk_every_steps
    );
    ck::input_sha256(&[scene_text, o.as_bytes()])
}

/// Runs a mill scene as [`super::run`] does, writing `out_dir/checkpoint.bin` and resuming from
/// it as `mc` says. `scene_text` is the scene file's text (hashed into the checkpoint). Returns
/// the summary (`None` when the run stopped at `mc.stop_at_step`: then only the checkpoint is
/// written) and what was checkpointed.
pub fn run_checkpointed(
    scene: &MillScene,
    scene_text: &[u8],
    out_dir: &Path,
    opts: &MillOptions,
    mc: &MillCheckpoint,
) -> Result<(Option<MillSummary>, CheckpointReport)> {
    let path = out_dir.join(ck::FILE_NAME);
    let sha = input_hash(scene_text, opts);
    let mut resumed_from_step = None;
    let resumed = if mc.resume {
        let (h, st): (Header, State) = ck::read(&path, KIND, &mc.input, &sha)?;
        if mc.say {
            eprintln!(
                "resuming from checkpoint {} at {}",
                path.display(),
                h.position
            );
        }
        resumed_from_step = Some(h.step);
        Some(Box::new(st))
    } else {
        None
    };
    let schedule = if mc.every_s != 0.0 {
        Some(Schedule::new(path.clone(), mc.every_s)?)
    } else {
        None
    };
    let built = build(scene, opts)?;
    let mut dir = crate::io::AtomicDir::new(out_dir, &[Path::new(&mc.input)])?;
    dir.adopt(ck::FILE_NAME)?;
    let mut ctl = Ctl {
        schedule,
        path: path.clone(),
        stop_at: mc.stop_at_step,
        header: Header {
            kind: KIND.into(),
            program: ck::program_id(),
            input_sha256: sha,
            input: mc.input.clone(),
            position: String::new(),
            step: 0,
        },
        resumed,
        say: mc.say,
        report: CheckpointReport {
            path,
            resumed_from_step,
            ..Default::default()
        },
    };
    let summary = run_built(scene, built, &dir, opts, Some(&mut ctl))?;
    if summary.is_some() {
        dir.commit()?;
    }
    Ok((summary, ctl.report))
}
