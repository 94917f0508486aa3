//! The steady-state driver of the drag solver: steps until the momentum-exchange drag and the
//! superficial velocity settle, with the Aitken rescaling of the periodic box's slow mean-flow
//! mode and a convergence bar.

use super::collision::MAGIC_LAMBDA;
use super::geometry::Dims;
use super::lattice::Q;
use super::solver::Lattice;
use super::storage::{F32Wide, Precision};
use super::wall_link::Boundary;
use crate::error::{Error, Result};
use serde::Serialize;
use std::time::Instant;

/// Settings of a steady-state run.
#[derive(Debug, Clone)]
pub struct RunParams {
    /// Symmetric relaxation time tau+ (> 1/2); viscosity (tau - 1/2)/3.
    pub tau: f64,
    /// TRT magic parameter (3/16 by default).
    pub lambda: f64,
    /// Relative change of drag and velocity per check below which the run is steady.
    pub tolerance: f64,
    /// Time steps between checks (even; 0 = automatic, about the box length).
    pub check_every: usize,
    /// Upper bound on time steps.
    pub max_steps: usize,
    /// Storage precision.
    pub precision: Precision,
    /// Wall treatment.
    pub boundary: Boundary,
    /// Mean-flow acceleration: when the velocity sum decays geometrically between checks (the
    /// slow momentum mode of a body-force-driven periodic box), move the whole fluid to the
    /// extrapolated steady mean velocity (see [`MeanFlowExtrapolation`]). The steady state and
    /// the criterion are unchanged; only the transient is shortened.
    pub accelerate: bool,
    /// Where to show the convergence of long runs (hidden by default): the bar goes from the
    /// first check's relative change to `tolerance` on a log scale; its prefix is left to the
    /// caller (e.g. the axis of an aggregate's run).
    pub progress: indicatif::ProgressBar,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            tau: 10.0,
            lambda: MAGIC_LAMBDA,
            tolerance: 1e-6,
            check_every: 0,
            max_steps: 2_000_000,
            precision: Precision::F32,
            boundary: Boundary::Cli,
            accelerate: true,
            progress: indicatif::ProgressBar::hidden(),
        }
    }
}

impl RunParams {
    /// Checks the settings; bad values are input errors.
    pub fn validate(&self) -> Result<()> {
        if self.tau.partial_cmp(&0.5) != Some(std::cmp::Ordering::Greater) || !self.tau.is_finite()
        {
            return Err(Error::input(format!(
                "--tau {}: must be > 0.5 (tau = 0.5 is zero viscosity)",
                self.tau
            )));
        }
        if self.lambda.is_nan() || self.lambda <= 0.0 || !self.lambda.is_finite() {
            return Err(Error::input(format!(
                "--lambda {}: must be > 0",
                self.lambda
            )));
        }
        if self.tolerance.is_nan() || self.tolerance <= 0.0 || self.tolerance >= 1.0 {
            return Err(Error::input(format!(
                "--steady-tol {}: must be in (0, 1)",
                self.tolerance
            )));
        }
        Ok(())
    }
}

/// Result of a steady-state run (lattice units).
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Force on all solid cells by momentum exchange.
    pub force_me: [f64; 3],
    /// Body force per fluid cell times the number of fluid cells (the force balance).
    pub force_body: [f64; 3],
    /// Superficial velocity: sum of fluid velocities over all cells of the box.
    pub u_superficial: [f64; 3],
    /// Time steps run.
    pub steps: usize,
    /// Whether the steady-state criterion was met before `max_steps`.
    pub converged: bool,
    /// Last relative change per check.
    pub last_change: f64,
    /// Times the mean flow was moved to its extrapolated steady value
    /// ([`RunParams::accelerate`]).
    pub mean_flow_shifts: usize,
    /// Fluid cells.
    pub fluid_cells: usize,
    /// All cells.
    pub cells: usize,
    /// Wall time of the time loop (s).
    pub wall_seconds: f64,
    /// Million fluid-cell updates per second.
    pub mlups: f64,
    /// Momentum-exchange force on the walls from each boundary (fluid) cell at the steady state:
    /// (where it acts: the mean wall point `x + q c_i` of the cell's links weighted by the
    /// magnitude of their force, force), lattice units, in the order of the cells; the force distribution
    /// that the periodic-image correction (`super::images`) sums over. Not serialised.
    #[serde(skip)]
    pub wall_forces: Vec<([f64; 3], [f64; 3])>,
}

/// Positions of the convergence bar ([`RunParams::progress`]).
pub(super) const PROGRESS_LEN: u64 = 1000;

/// Shows a check on the convergence bar: `log(change) / log(tolerance)` of the way, the change
/// against its target, steps and speed.
pub(super) fn show_progress(
    pb: &indicatif::ProgressBar,
    change: f64,
    tolerance: f64,
    steps: usize,
    t0: Instant,
    fluid_cells: usize,
) {
    if pb.is_hidden() {
        return;
    }
    let done = if change.is_finite() && change > 0.0 {
        (change.ln() / tolerance.ln()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    pb.set_length(PROGRESS_LEN);
    pb.set_position((done * PROGRESS_LEN as f64) as u64);
    let mlups = fluid_cells as f64 * steps as f64 / t0.elapsed().as_secs_f64().max(1e-9) / 1e6;
    pb.set_message(format!(
        "change {change:.1e} -> {tolerance:.0e}, {steps} steps, {mlups:.0} MLUPS"
    ));
}

/// A convergence bar for [`RunParams::progress`] on stderr (hidden when `quiet` or when stderr
/// is not a terminal).
pub fn convergence_bar(quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(PROGRESS_LEN);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>14} [{bar:30}] {msg} ({elapsed})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb
}

/// Runs a steady-state problem: box `dims`, solid mask, body force per fluid cell (lattice
/// units), with the precision given in `p`.
pub fn solve(
    dims: Dims,
    solid: &[bool],
    walls: Option<&[(usize, [f32; Q])]>,
    force: [f64; 3],
    p: &RunParams,
) -> Result<RunResult> {
    p.validate()?;
    Ok(match p.precision {
        Precision::F32 => {
            Lattice::<f32>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
        Precision::F64 => {
            Lattice::<f64>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
        Precision::Mixed => {
            Lattice::<F32Wide>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
    })
}

/// Extrapolation of the slow mode of a body-force-driven periodic box.
///
/// The fluid's total momentum obeys `dP/dt = F_body - F_drag` exactly; once the flow around the
/// object is quasi-steady, the whole field is nearly proportional to the steady one and
/// `F_drag` to the mean velocity, so the mean velocity relaxes to its steady value as one
/// exponential whose time scale (the fluid mass over the friction, `L^3 / (6 pi nu Rh)`) is far
/// longer than the diffusion time of the box, `L^2 / (4 pi^2 nu)`, when `Rh` is a sizeable
/// fraction of `L`. With the velocity sums `U1, U2, U3` (along the force) of three successive
/// checks, `r = (U3 - U2)/(U2 - U1)` is that mode's decay per check; when two successive
/// ratios agree (the faster modes have died out), Aitken's extrapolation
/// `U_inf = U3 + (U3 - U2) r / (1 - r)` gives the steady sum, and the field is scaled by
/// `U_inf / U3` in one step. The criterion then restarts, so the result is the same steady
/// state; only the transient is shorter.
#[derive(Debug, Default)]
pub struct MeanFlowExtrapolation {
    history: Vec<f64>,
    ratio: Option<f64>,
}

impl MeanFlowExtrapolation {
    /// Agreement of two successive decay ratios required before extrapolating (relative).
    const RATIO_AGREEMENT: f64 = 0.01;

    /// Records the velocity sum along the force of a check; returns the factor to scale the
    /// field by when the extrapolation is ready (and then forgets the history).
    pub fn push(&mut self, usum: f64, tolerance: f64) -> Option<f64> {
        self.history.push(usum);
        if self.history.len() > 3 {
            self.history.remove(0);
        }
        if self.history.len() < 3 {
            return None;
        }
        let [u1, u2, u3] = [self.history[0], self.history[1], self.history[2]];
        let d1 = u2 - u1;
        if d1.abs() <= 1e-12 * u3.abs() || u3 == 0.0 {
            return None;
        }
        let r = (u3 - u2) / d1;
        let prev = self.ratio.replace(r)?;
        let steady = r > 0.0 && r < 0.98 && (r - prev).abs() <= Self::RATIO_AGREEMENT * r;
        if !steady {
            return None;
        }
        let factor = 1.0 + (u3 - u2) * r / (1.0 - r) / u3;
        // Not worth it when the remaining change is near the criterion already.
        if (factor - 1.0).abs() <= 10.0 * tolerance {
            return None;
        }
        self.history.clear();
        self.ratio = None;
        Some(factor)
    }
}
