//! The choice of discretisation of the birth term, and the breakage matrix each gives.

use super::grid::Grid;
use super::kernels::{Breakage, SelectionRate};
use super::system::BreakageMatrix;
use super::{cell_average, fixed_pivot};
use crate::error::{Error, Result};

/// Which discretisation of the birth term.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Scheme {
    /// Kumar & Ramkrishna (1996) fixed pivot.
    FixedPivot,
    /// Kumar et al. (2006) cell average (birth averaged per parent class and cell).
    CellAverage,
}

impl Scheme {
    /// Parses `fixed-pivot` or `cell-average`.
    pub fn parse(s: &str) -> Result<Self> {
        match s {
            "fixed-pivot" => Ok(Self::FixedPivot),
            "cell-average" => Ok(Self::CellAverage),
            _ => Err(Error::input(format!(
                "--scheme {s}: unknown scheme (known: fixed-pivot, cell-average)"
            ))),
        }
    }

    /// The breakage matrix of this scheme.
    pub fn matrix(
        self,
        grid: &Grid,
        rate: &dyn SelectionRate,
        breakage: &dyn Breakage,
    ) -> Result<BreakageMatrix> {
        match self {
            Self::FixedPivot => fixed_pivot::matrix(grid, rate, breakage),
            Self::CellAverage => cell_average::matrix(grid, rate, breakage),
        }
    }
}
