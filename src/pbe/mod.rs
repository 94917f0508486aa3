//! Population balance of breakage: `dn(x)/dt = -S(x) n(x) + integral_x^inf b(x,y) S(y) n(y) dy`
//! with x a mass (volume) coordinate, discretised on a geometric grid (fixed pivot or cell
//! average) and integrated exactly enough and positively (see [`integrate`]).
//!
//! - [`grid`]: the geometric grid; [`kernels`]: S(x) and b(x,y); [`table_rate`]: the rate from
//!   stress-energy, capture and fracture functions (the tables of the reduced-models stage).
//! - [`fixed_pivot`], [`cell_average`]: the two discretisations; [`system`]: the triangular matrix.
//! - [`integrate`]: extrapolated implicit Euler; [`psd`]: initial PSD, Q3 and quantiles;
//!   [`analytic`]: Ziff-McGrady solutions.

pub mod analytic;
pub mod cell_average;
pub mod exact;
pub mod fixed_pivot;
pub mod from_tables;
pub mod grid;
pub mod integrate;
pub mod kernels;
pub mod mill_contacts;
pub mod plot;
pub mod psd;
pub mod scheme;
pub mod stressing;
pub mod system;
pub mod table_rate;

pub use grid::Grid;
pub use integrate::{Settings, Stats};
pub use kernels::{Breakage, PowerLawRate, PowerSumBreakage, SelectionRate, TabulatedBreakage};
pub use psd::Initial;
pub use scheme::Scheme;
pub use system::BreakageMatrix;

use crate::error::Result;

/// The states at the output times and what the integration cost.
#[derive(Debug, Clone)]
pub struct Run {
    /// `N_i` at each output time.
    pub states: Vec<Vec<f64>>,
    /// Integrator statistics.
    pub stats: Stats,
}

/// Builds the matrix of `scheme` and integrates from `n0` (on `grid`) to each of `times` (s).
pub fn simulate(
    grid: &Grid,
    rate: &dyn SelectionRate,
    breakage: &dyn Breakage,
    scheme: Scheme,
    n0: &[f64],
    times: &[f64],
    settings: Settings,
) -> Result<Run> {
    let matrix = scheme.matrix(grid, rate, breakage)?;
    let (states, stats) = integrate::solve(&matrix, grid.pivots(), n0, times, settings)?;
    Ok(Run { states, stats })
}
