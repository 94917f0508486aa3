//! Where the human messages and the machine-readable summary of a command go.
//!
//! Humans read stderr (messages, progress bars); `--json` prints exactly one JSON document on
//! stdout, so `comminute ... --json | jq` always works.

use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

/// Output settings shared by all subcommands.
#[derive(Debug, Clone, Copy)]
pub struct Output {
    /// Print the summary as JSON on stdout.
    pub json: bool,
    /// Suppress human messages and progress bars.
    pub quiet: bool,
    /// Go on with work estimated to be long (`--yes`; see [`crate::cost`]).
    pub yes: bool,
}

impl Output {
    /// A human message on stderr (unless quiet).
    pub fn say(&self, msg: impl AsRef<str>) {
        if !self.quiet {
            eprintln!("{}", msg.as_ref());
        }
    }

    /// Prints the summary on stdout when `--json` was given.
    pub fn summary<T: Serialize>(&self, value: &T) -> crate::Result<()> {
        if self.json {
            let s = serde_json::to_string_pretty(value)
                .map_err(|e| crate::Error::Internal(format!("JSON summary: {e}")))?;
            use std::io::Write;
            let mut stdout = std::io::stdout().lock();
            writeln!(stdout, "{s}")
                .and_then(|()| stdout.flush())
                .map_err(|e| crate::Error::io(std::path::Path::new("<stdout>"), e))?;
        }
        Ok(())
    }

    /// A progress bar with ETA on stderr for `len` steps (hidden when quiet or not a terminal).
    pub fn progress(&self, len: u64, what: &str) -> ProgressBar {
        if self.quiet {
            return ProgressBar::hidden();
        }
        let pb = ProgressBar::new(len);
        pb.set_style(
            ProgressStyle::with_template(
                "{msg:>12} [{bar:40}] {pos}/{len} ({elapsed} elapsed, ETA {eta})",
            )
            .unwrap_or_else(|_| ProgressStyle::default_bar())
            .progress_chars("=> "),
        );
        pb.set_message(what.to_string());
        pb
    }
}
