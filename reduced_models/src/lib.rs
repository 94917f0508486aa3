//! Tables between the scales of comminute: named axes with units, values, the fit that produced
//! them and provenance. Every stage writes and reads these; no stage reaches into another.
//!
//! - [`table`]: the [`Table`] type, its CSV (long format, pandas-readable) + JSON sidecar storage
//!   and the checks on load (axes, units).
//! - [`interp`]: multilinear interpolation in the stated (linear or log) coordinates with an
//!   explicit [`OutOfRange`] policy.
//! - [`fit`]: maximum-likelihood fits of fracture probability curves (lognormal, Weibull, Vogel &
//!   Peukert) to broken/not-broken records, chosen by AIC, and of fragment distributions.
//! - [`functions`]: the typed tabulated functions the mill and the PBE read: fracture probability,
//!   fragment distribution, capture probability, drag correction, the mill's stress energies.
#![warn(missing_docs)]

pub mod compression;
pub mod fit;
pub mod functions;
pub mod interp;
pub mod optimize;
pub mod table;

pub use compression::{Compression, NodeCurves};
pub use fit::{BernoulliFit, CdfForm, FragmentFit};
pub use functions::{
    CaptureProbability, DragCorrection, FractureProbability, FragmentDistribution,
    StressEnergyDistribution,
};
pub use interp::OutOfRange;
pub use table::{csv_header, Column, Expect, FitRecord, Provenance, Table, TableMeta};

use serde::{Deserialize, Serialize};

/// One axis of a table: a name, a unit, the grid points and how they are spaced.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Axis {
    /// Name, e.g. `stress_energy`.
    pub name: String,
    /// SI unit, e.g. `J`.
    pub unit: String,
    /// Grid points, strictly increasing.
    pub points: Vec<f64>,
    /// True when interpolation is linear in log(value).
    pub log: bool,
}

/// What went wrong with a table: every variant names the file and/or the field concerned.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableError {
    /// The axis named has a problem at the index and value given.
    #[error("axis '{axis}': point {index} = {value}: {reason}")]
    BadAxis {
        /// Axis name.
        axis: String,
        /// Index of the offending point.
        index: usize,
        /// Its value.
        value: f64,
        /// What is wrong.
        reason: &'static str,
    },
    /// A file could not be read or written.
    #[error("{file}: {message}")]
    Io {
        /// The file.
        file: String,
        /// What the system said.
        message: String,
    },
    /// A file is malformed at the field named.
    #[error("{file}: field '{field}': {message}")]
    Format {
        /// The file.
        file: String,
        /// The field (column, key or line).
        field: String,
        /// What is wrong.
        message: String,
    },
    /// A table lacks an axis its reader needs (or its CSV lacks an axis column).
    #[error("{file}: missing axis '{axis}'")]
    MissingAxis {
        /// The file.
        file: String,
        /// The axis name.
        axis: String,
    },
    /// A field has a unit other than the one its reader works in.
    #[error("{file}: field '{field}' is in '{found}', expected '{expected}'")]
    UnitMismatch {
        /// The file.
        file: String,
        /// The axis or column.
        field: String,
        /// The unit the reader needs.
        expected: String,
        /// The unit in the file.
        found: String,
    },
    /// A query lies outside an axis and the policy is [`OutOfRange::Error`].
    #[error("{table}: {axis} = {value:.4e} lies outside the table's range [{lo:.4e}, {hi:.4e}]")]
    OutOfRange {
        /// The table.
        table: String,
        /// The axis.
        axis: String,
        /// The query value.
        value: f64,
        /// Smallest point.
        lo: f64,
        /// Largest point.
        hi: f64,
    },
    /// A query or a fit is invalid (wrong arity, no data, ...).
    #[error("{0}")]
    Invalid(String),
}

impl Axis {
    /// An axis from its name, unit, points and spacing.
    pub fn new(name: &str, unit: &str, points: Vec<f64>, log: bool) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            points,
            log,
        }
    }

    /// Checks that the points are finite, strictly increasing, and positive on a log axis.
    pub fn validate(&self) -> Result<(), TableError> {
        if self.points.is_empty() {
            return Err(TableError::BadAxis {
                axis: self.name.clone(),
                index: 0,
                value: f64::NAN,
                reason: "an axis needs at least one point",
            });
        }
        for (i, &v) in self.points.iter().enumerate() {
            let bad = |reason| TableError::BadAxis {
                axis: self.name.clone(),
                index: i,
                value: v,
                reason,
            };
            if !v.is_finite() {
                return Err(bad("not a finite number"));
            }
            if self.log && v <= 0.0 {
                return Err(bad("a log axis needs positive points"));
            }
            if i > 0 && v <= self.points[i - 1] {
                return Err(bad("points must increase strictly"));
            }
        }
        Ok(())
    }

    /// The coordinate interpolation works in: `ln v` on a log axis, `v` otherwise.
    pub fn coord(&self, v: f64) -> f64 {
        if self.log {
            v.ln()
        } else {
            v
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn axis_rejects_nan_and_disorder() {
        let mut a = Axis {
            name: "x".into(),
            unit: "m".into(),
            points: vec![1.0, 2.0, f64::NAN],
            log: true,
        };
        assert!(matches!(
            a.validate(),
            Err(TableError::BadAxis { index: 2, .. })
        ));
        a.points = vec![1.0, 0.5];
        assert!(matches!(
            a.validate(),
            Err(TableError::BadAxis { index: 1, .. })
        ));
        a.points = vec![0.0, 1.0];
        assert!(a.validate().is_err());
        a.points = vec![0.1, 1.0];
        assert!(a.validate().is_ok());
        a.points = vec![];
        assert!(a.validate().is_err());
    }
}
