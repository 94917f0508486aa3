//! Checkpoints of a LIGGGHTS script run (`comminute liggghts run --checkpoint-every S`,
//! `--resume`): the whole interpreter (variables, groups, fixes, meshes, the DEM scene with its
//! particles, bonds and their histories, contact and wall histories, neighbour list, time
//! series, breaks, warnings) and the script position: the index of the command (non-blank
//! line, includes counted) whose `run` was in progress, with the steps of it done. A resumed
//! run skips the commands before that one (their effects are in the state; `include`s are
//! followed to find it) and continues that `run` from the next step.
//!
//! The checkpoint is refused when the top-level script text or the program differ, or when
//! an included or STL file read before the checkpoint changed since.

use super::{finish_script, fresh_interp, words, Interp, RunOptions, ScriptFiles, ScriptResult};
use crate::error::{Error, Result};
pub use crate::io::checkpoint::CheckpointReport;
use crate::io::checkpoint::{self as ck, Header, Schedule};
use std::path::{Path, PathBuf};

/// Kind of run in the checkpoint header.
const KIND: &str = "liggghts run";

/// Checkpointing of a script run.
#[derive(Debug, Clone)]
pub struct CheckpointOptions {
    /// The checkpoint file (`DIR/checkpoint.bin`).
    pub path: PathBuf,
    /// Wall-clock seconds between checkpoints (0 = none written); a checkpoint is also written
    /// where `--max-steps` cuts the script.
    pub every_s: f64,
    /// Continue from `path` instead of starting afresh.
    pub resume: bool,
    /// Say on stderr when a checkpoint is written.
    pub say: bool,
}

/// Checkpoint writing state of a run (not itself checkpointed).
#[derive(Debug)]
pub(super) struct Ckpt {
    schedule: Option<Schedule>,
    input: String,
    input_sha256: String,
    say: bool,
    pub(super) report: CheckpointReport,
}

impl Ckpt {
    /// True when the clock says a checkpoint is due, or a stop signal asks for one.
    #[inline]
    pub(super) fn due(&self) -> bool {
        self.schedule
            .as_ref()
            .is_some_and(|s| s.due() || ck::stop_requested())
    }

    /// True when checkpoints are written at all.
    pub(super) fn writes(&self) -> bool {
        self.schedule.is_some()
    }
}

/// A hidden progress bar for a deserialized interpreter (replaced by the caller's).
pub(super) fn hidden_bar<'a>() -> &'a indicatif::ProgressBar {
    static BAR: std::sync::OnceLock<indicatif::ProgressBar> = std::sync::OnceLock::new();
    BAR.get_or_init(indicatif::ProgressBar::hidden)
}

/// Serde of a lattice basis (a `&'static` table) by its number of sites.
pub(super) mod basis {
    use serde::{Deserialize, Deserializer, Serializer};

    /// Writes the basis as its number of sites (1 sc, 2 bcc, 4 fcc).
    pub fn serialize<S: Serializer>(b: &&'static [[f64; 3]], s: S) -> Result<S::Ok, S::Error> {
        s.serialize_u8(b.len() as u8)
    }

    /// Reads the basis back from its number of sites.
    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<&'static [[f64; 3]], D::Error> {
        match u8::deserialize(d)? {
            1 => Ok(&super::super::SC),
            2 => Ok(&super::super::BCC),
            4 => Ok(&super::super::FCC),
            n => Err(serde::de::Error::custom(format!(
                "lattice basis of {n} sites"
            ))),
        }
    }
}

impl Interp<'_> {
    /// Records a file read by the script (include, STL; `name` relative to the script's
    /// directory) with its sha256, checked on resume.
    pub(super) fn note_input(&mut self, name: &str, bytes: &[u8]) {
        if self.replay_to.is_none() {
            self.inputs.push((name.to_string(), ck::sha256_hex(bytes)));
        }
    }

    /// Resuming: a command (`line`, comment stripped, not substituted) before the one of the
    /// checkpoint is skipped (an `include` is followed); at that one, its `run` continues.
    pub(super) fn replay(&mut self, line: &str) -> Result<()> {
        let r = self.replay_to.unwrap_or(0);
        let w = words(line);
        let cmd = w.first().map(String::as_str);
        if self.cmd_index < r {
            if cmd == Some("include") {
                let line = self.substitute(line)?;
                self.command(&words(&line))?;
            }
            let at = self.cmd_index;
            if let Ok(k) = self.flow.trail.binary_search_by_key(&at, |t| t.0) {
                self.flow.pending = Some(self.flow.trail[k].1.clone());
            }
            return Ok(());
        }
        self.replay_to = None;
        if cmd != Some("run") {
            return Err(self.err(
                "--resume: the checkpoint was written in a 'run' at this command's place (an \
                 included file changed?)",
            ));
        }
        let left = self.run_end.saturating_sub(self.lig_step);
        self.run_steps(left)
    }

    /// Writes the checkpoint now (between two steps of a `run` that has been stepping for
    /// `run_seconds` of wall-clock time).
    pub(super) fn write_checkpoint(&mut self, run_seconds: f64) -> Result<()> {
        let Some(c) = &self.ckpt else { return Ok(()) };
        let Some(s) = &c.schedule else { return Ok(()) };
        if self.flow.if_depth > 0 {
            // A run inside an `if` has no command index of its own to resume at; the next
            // run outside one writes the checkpoint.
            return Ok(());
        }
        let position = format!(
            "LIGGGHTS step {} ({}:{}: '{}')",
            self.lig_step,
            self.file.display(),
            self.line,
            self.text.trim()
        );
        let header = Header {
            kind: KIND.into(),
            program: ck::program_id(),
            input_sha256: c.input_sha256.clone(),
            input: c.input.clone(),
            position: position.clone(),
            step: self.lig_step,
        };
        let path = s.path.clone();
        // The stepping time so far, this run's included (wall time, for the speed reported).
        let before = self.stepping_seconds;
        self.stepping_seconds += run_seconds;
        let w = ck::write(&path, &header, &*self);
        self.stepping_seconds = before;
        let w = w?;
        let msg = ck::describe(&path, &w, &position);
        let step = self.lig_step;
        let c = self.ckpt.as_mut().expect("checked above");
        if c.say {
            self.progress.suspend(|| eprintln!("{msg}"));
        }
        if let Some(s) = &mut c.schedule {
            s.written();
        }
        c.report.written += 1;
        c.report.last = Some((step, w));
        if ck::stop_requested() {
            return Err(ck::stopped_error(&path, &position));
        }
        Ok(())
    }
}

/// Runs the script at `path` as [`super::run_script`] does, writing checkpoints and resuming
/// from one as `ckpt` says (`None`: neither).
pub fn run_script_checkpointed(
    path: &Path,
    opts: RunOptions,
    files: ScriptFiles,
    ckpt: Option<&CheckpointOptions>,
    progress: &indicatif::ProgressBar,
) -> Result<ScriptResult> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let Some(c) = ckpt else {
        let mut it = fresh_interp(path, opts, progress);
        it.files = files;
        return finish_script(it, path, &text);
    };
    let input = path.display().to_string();
    let input_sha256 = ck::input_sha256(&[text.as_bytes()]);
    let mut resumed_from_step = None;
    let mut it = if c.resume {
        let (h, mut it): (Header, Interp<'_>) = ck::read(&c.path, KIND, &input, &input_sha256)?;
        let fresh = fresh_interp(path, opts, progress);
        for (name, sha) in &it.inputs {
            let file = fresh.root.join(name);
            let now = std::fs::read(&file).map(|b| ck::sha256_hex(&b));
            if now.as_deref().ok() != Some(sha.as_str()) {
                return Err(Error::input(format!(
                    "--resume: checkpoint {}: {}, read by the script before the checkpoint, \
                     changed since (or is gone); remove the checkpoint and run without --resume",
                    c.path.display(),
                    file.display()
                )));
            }
        }
        it.root = fresh.root;
        it.opts = fresh.opts;
        it.files = files.clone();
        it.progress = progress;
        it.replay_to = Some(it.cmd_index);
        it.cmd_index = 0;
        it.include_depth = 0;
        it.stopped = false;
        if c.say {
            progress.suspend(|| {
                eprintln!(
                    "resuming from checkpoint {} at {}",
                    c.path.display(),
                    h.position
                )
            });
        }
        resumed_from_step = Some(h.step);
        it
    } else {
        let mut it = fresh_interp(path, opts, progress);
        it.files = files;
        it
    };
    let schedule = if c.every_s != 0.0 {
        Some(Schedule::new(c.path.clone(), c.every_s)?)
    } else {
        None
    };
    it.ckpt = Some(Ckpt {
        schedule,
        input,
        input_sha256,
        say: c.say,
        report: CheckpointReport {
            path: c.path.clone(),
            resumed_from_step,
            ..Default::default()
        },
    });
    finish_script(it, path, &text)
}
