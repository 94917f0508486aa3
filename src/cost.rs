//! Bounds on the cost of a command, checked before the work starts.
//!
//! A command that may run long estimates its work (steps, cells, bytes) from its inputs before
//! the first step, says the estimate when it is more than a few seconds, and refuses:
//! - always, when the memory it needs exceeds this machine's, or the work cannot be counted in
//!   64-bit steps, or it would take more than [`NEVER_S`];
//! - unless `--yes` was given, when it would take more than [`LONG_S`].
//!
//! The rates behind the time estimates are deliberately optimistic (one fast core of the machine
//! this toolkit is developed on), so that a refusal is never for work that is in fact short.

use crate::error::{Error, Result};
use crate::output::Output;

/// Work above this estimated wall time (s) needs `--yes`.
pub const LONG_S: f64 = 3600.0;
/// Work above this estimated wall time (s) is refused outright (a year).
pub const NEVER_S: f64 = 3.2e7;
/// Estimated times above this (s) are said before the work starts.
const SAY_S: f64 = 10.0;
/// Largest step count a run may have (it must fit a 64-bit counter with room to spare).
pub const MAX_STEPS: f64 = 1e15;

/// Bonded or unbonded DEM throughput assumed for the estimates (particle-steps per second).
pub const DEM_PARTICLE_STEPS_PER_S: f64 = 1.5e7;
/// Lattice Boltzmann throughput assumed for the estimates (cell updates per second).
pub const LBM_CELL_UPDATES_PER_S: f64 = 1.2e8;

/// What a command is about to do, in work and memory.
#[derive(Debug, Clone)]
pub struct Estimate {
    /// What the work is, for the messages (e.g. "8 runs x 1.2e6 steps x 150 primaries").
    pub what: String,
    /// Estimated wall time (s).
    pub seconds: f64,
    /// Estimated peak memory (bytes).
    pub bytes: f64,
}

impl Estimate {
    /// An estimate for DEM work of `particle_steps` with `bytes` of state.
    pub fn dem(what: impl Into<String>, particle_steps: f64, bytes: f64) -> Self {
        Self {
            what: what.into(),
            seconds: particle_steps / DEM_PARTICLE_STEPS_PER_S,
            bytes,
        }
    }
}

/// The memory this machine has (bytes): `MemTotal` of `/proc/meminfo`, or `None` where that
/// cannot be read.
pub fn machine_memory_bytes() -> Option<f64> {
    let text = std::fs::read_to_string("/proc/meminfo").ok()?;
    let line = text.lines().find(|l| l.starts_with("MemTotal:"))?;
    let kb: f64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024.0)
}

/// Formats a duration in seconds as the largest fitting unit.
pub fn human_seconds(s: f64) -> String {
    if !s.is_finite() {
        return "forever".into();
    }
    let units = [
        (3.15e7, "years"),
        (86400.0, "days"),
        (3600.0, "hours"),
        (60.0, "minutes"),
    ];
    for (u, name) in units {
        if s >= u {
            return format!("{:.3} {name}", s / u);
        }
    }
    format!("{s:.3} s")
}

/// Formats a byte count in the largest fitting unit.
pub fn human_bytes(b: f64) -> String {
    if !b.is_finite() {
        return "more than can be counted".into();
    }
    for (u, name) in [(1e12, "TB"), (1e9, "GB"), (1e6, "MB"), (1e3, "kB")] {
        if b >= u {
            return format!("{:.3} {name}", b / u);
        }
    }
    format!("{b:.0} B")
}

/// Checks `e` against the bounds (see the module documentation); `flags` names the inputs that
/// set the cost, for the message.
pub fn check(e: &Estimate, flags: &str, yes: bool, out: Output) -> Result<()> {
    if let Some(mem) = machine_memory_bytes() {
        if e.bytes.is_nan() || e.bytes > mem {
            return Err(Error::input(format!(
                "{flags}: {} would need {} of memory, more than this machine has ({}); reduce it",
                e.what,
                human_bytes(e.bytes),
                human_bytes(mem)
            )));
        }
    }
    if e.seconds.is_nan() || e.seconds > NEVER_S {
        return Err(Error::input(format!(
            "{flags}: {} would take about {} at best; reduce it",
            e.what,
            human_seconds(e.seconds)
        )));
    }
    if e.seconds > LONG_S && !yes {
        return Err(Error::input(format!(
            "{flags}: {} would take about {} (estimate); add --yes to run it anyway",
            e.what,
            human_seconds(e.seconds)
        )));
    }
    if e.seconds > SAY_S {
        out.say(format!(
            "estimate: {} takes about {}, {} of memory",
            e.what,
            human_seconds(e.seconds),
            human_bytes(e.bytes)
        ));
    }
    Ok(())
}

/// Converts a step count computed in floating point to an integer, refusing counts that are not
/// finite or exceed [`MAX_STEPS`]; `what` names the inputs that set it.
pub fn steps(count: f64, what: &str) -> Result<u64> {
    if !(0.0..=MAX_STEPS).contains(&count) {
        return Err(Error::input(format!(
            "{what}: {count:e} time steps; at most {MAX_STEPS:e} can be run"
        )));
    }
    Ok(count.ceil() as u64)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn step_counts_beyond_the_limit_or_not_finite_are_refused() {
        assert_eq!(steps(10.2, "x").unwrap(), 11);
        assert!(steps(1e15 * 1.01, "x").is_err());
        assert!(steps(f64::INFINITY, "x").is_err());
        assert!(steps(f64::NAN, "x").is_err());
    }

    #[test]
    fn long_work_needs_yes_and_endless_work_is_refused() {
        let out = Output {
            json: false,
            quiet: true,
            yes: false,
        };
        let e = Estimate::dem("w", 1e6, 1e3);
        assert!(check(&e, "--f", false, out).is_ok());
        let long = Estimate::dem("w", DEM_PARTICLE_STEPS_PER_S * 2.0 * LONG_S, 1e3);
        assert!(check(&long, "--f", false, out).is_err());
        assert!(check(&long, "--f", true, out).is_ok());
        let never = Estimate::dem("w", DEM_PARTICLE_STEPS_PER_S * 2.0 * NEVER_S, 1e3);
        assert!(check(&never, "--f", true, out).is_err());
        let huge = Estimate::dem("w", 1.0, 1e30);
        let msg = check(&huge, "--f", true, out).unwrap_err().to_string();
        assert!(msg.contains("--f") && msg.contains("memory"), "{msg}");
    }
}
