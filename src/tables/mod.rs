//! Material property tables from sweeps of the micro and meso studies (`comminute tables`).
//!
//! - [`config`]: the TOML config (material, bond law, axes, realisations, seed).
//! - [`cases`]: the cases of a sweep, their deterministic seeds, one case run.
//! - [`sweep`]: build (parallel, resumable, sharded), merge, and the assembly of the tables
//!   (format and fits in crate `reduced_models`).
//! - [`show`]: a summary of a table directory and its plots.

mod assemble;
pub mod cases;
pub mod config;
pub mod show;
pub mod sweep;

pub use config::{Resolved, SweepConfig};
pub use sweep::{build, merge, SweepReport};

/// The git revision of the source tree this binary was built from, if that tree is still a git
/// checkout (provenance only; `None` otherwise).
pub fn git_revision() -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["-C", env!("CARGO_MANIFEST_DIR"), "rev-parse", "HEAD"])
        .output()
        .ok()?;
    if !out.status.success() {
        return None;
    }
    let s = String::from_utf8(out.stdout).ok()?.trim().to_string();
    (!s.is_empty()).then_some(s)
}
