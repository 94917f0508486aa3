//! Named f64 columns of the CSV files the stages write.

use crate::error::{Error, Result};
use std::path::Path;

/// Parses a CSV with a header into named f64 columns (non-numeric cells become NaN).
pub fn read_columns(p: &Path) -> Result<(Vec<String>, Vec<Vec<f64>>)> {
    let mut r =
        csv::Reader::from_path(p).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    let head: Vec<String> = r
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", p.display())))?
        .iter()
        .map(str::to_string)
        .collect();
    let mut cols = vec![Vec::new(); head.len()];
    for rec in r.records() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        for (c, v) in cols.iter_mut().zip(rec.iter()) {
            c.push(v.trim().parse().unwrap_or(f64::NAN));
        }
    }
    Ok((head, cols))
}

/// The column `name` of a table read by [`read_columns`] from `file` (for the error message).
pub fn col<'a>(
    head: &[String],
    cols: &'a [Vec<f64>],
    name: &str,
    file: &Path,
) -> Result<&'a [f64]> {
    head.iter()
        .position(|h| h == name)
        .map(|i| cols[i].as_slice())
        .ok_or_else(|| Error::input(format!("{}: no column {name}", file.display())))
}
