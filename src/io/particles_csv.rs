//! Reading sphere packings (`x_m,y_m,z_m,r_m`, as `comminute aggregate` writes them, or bare
//! `x,y,z,r`, both in metres) and
//! contact lists (`i,j`, zero-based), with errors that name the file, line, field and value.

use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::path::Path;

/// A reader of the CSV file `path` (fields trimmed) and its header row; errors name the file.
pub(crate) fn open_csv(path: &Path) -> Result<(csv::Reader<std::fs::File>, csv::StringRecord)> {
    let mut rdr = csv::ReaderBuilder::new()
        .trim(csv::Trim::All)
        .from_path(path)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    let headers = rdr
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?
        .clone();
    Ok((rdr, headers))
}

/// Spheres of a packing file: centres (m) and radii (m).
pub fn read_spheres(path: &Path) -> Result<(Vec<Vector3<f64>>, Vec<f64>)> {
    let (mut rdr, headers) = open_csv(path)?;
    // Each column by its name with the unit (x_m) or bare (x); `names` as the file has them.
    let mut names = ["x", "y", "z", "r"].map(String::from);
    let mut idx = [0usize; 4];
    for (c, name) in ["x", "y", "z", "r"].iter().enumerate() {
        let with_unit = format!("{name}_m");
        let (i, found) = headers
            .iter()
            .position(|h| h == with_unit)
            .map(|i| (i, with_unit.clone()))
            .or_else(|| {
                headers
                    .iter()
                    .position(|h| h == *name)
                    .map(|i| (i, name.to_string()))
            })
            .ok_or_else(|| {
                Error::input(format!(
                    "{}: no column '{with_unit}' (or '{name}') in the header (need \
                     x_m,y_m,z_m,r_m)",
                    path.display()
                ))
            })?;
        idx[c] = i;
        names[c] = found;
    }
    let mut pos = Vec::new();
    let mut rad = Vec::new();
    for (k, rec) in rdr.records().enumerate() {
        let line = k + 2;
        let rec = rec.map_err(|e| Error::input(format!("{}: line {line}: {e}", path.display())))?;
        let mut v = [0.0; 4];
        for (c, &i) in idx.iter().enumerate() {
            let field = rec.get(i).unwrap_or("");
            let x: f64 = field.parse().map_err(|_| {
                Error::input(format!(
                    "{}: line {line}, field '{}': '{field}' is not a number",
                    path.display(),
                    names[c]
                ))
            })?;
            if !x.is_finite() {
                return Err(Error::input(format!(
                    "{}: line {line}, field '{}': {field} is not finite",
                    path.display(),
                    names[c]
                )));
            }
            v[c] = x;
        }
        if v[3] <= 0.0 {
            return Err(Error::input(format!(
                "{}: line {line}, field '{}': radius {} must be positive",
                path.display(),
                names[3],
                v[3]
            )));
        }
        pos.push(Vector3::new(v[0], v[1], v[2]));
        rad.push(v[3]);
    }
    if pos.is_empty() {
        return Err(Error::input(format!("{}: no spheres", path.display())));
    }
    check_overlaps(path, &pos, &rad)?;
    Ok((pos, rad))
}

/// Largest overlap of two spheres accepted in an input, as a fraction of the sum of their radii
/// (sinter necks of `comminute aggregate --overlap` reach 0.3).
pub const MAX_OVERLAP_FRACTION: f64 = 0.5;

/// Refuses two spheres that overlap by more than [`MAX_OVERLAP_FRACTION`] of the sum of their
/// radii (coincident spheres among them), naming both lines of `path` (header = line 1).
pub fn check_overlaps(path: &Path, pos: &[Vector3<f64>], rad: &[f64]) -> Result<()> {
    let Some((i, j, d)) = find_overlap(pos, rad, MAX_OVERLAP_FRACTION) else {
        return Ok(());
    };
    Err(Error::input(format!(
        "{}: lines {} and {}: spheres {d:e} m apart overlap by {:.0} % of the sum of their radii \
         (at most {:.0} % accepted{})",
        path.display(),
        i + 2,
        j + 2,
        100.0 * (1.0 - d / (rad[i] + rad[j])),
        100.0 * MAX_OVERLAP_FRACTION,
        if d == 0.0 { "; they coincide" } else { "" }
    )))
}

/// The first pair `(i, j, distance)`, `i < j`, of spheres whose centres are closer than
/// `(1 - max_overlap) (r_i + r_j)` (a cell grid: linear in the number of spheres).
pub fn find_overlap(
    pos: &[Vector3<f64>],
    rad: &[f64],
    max_overlap: f64,
) -> Option<(usize, usize, f64)> {
    let r_max = rad.iter().copied().fold(0.0, f64::max);
    if pos.len() < 2 || !(r_max > 0.0 && r_max.is_finite()) {
        return None;
    }
    let cell = 2.0 * r_max;
    let key = |p: &Vector3<f64>| {
        [
            (p.x / cell).floor() as i64,
            (p.y / cell).floor() as i64,
            (p.z / cell).floor() as i64,
        ]
    };
    let mut grid: std::collections::HashMap<[i64; 3], Vec<usize>> = Default::default();
    for (i, p) in pos.iter().enumerate() {
        grid.entry(key(p)).or_default().push(i);
    }
    let mut found: Option<(usize, usize, f64)> = None;
    for (i, p) in pos.iter().enumerate() {
        let c = key(p);
        for dx in -1..=1 {
            for dy in -1..=1 {
                for dz in -1..=1 {
                    let Some(list) = grid.get(&[c[0] + dx, c[1] + dy, c[2] + dz]) else {
                        continue;
                    };
                    for &j in list.iter().filter(|&&j| j > i) {
                        let d = (pos[j] - p).norm();
                        if d < (1.0 - max_overlap) * (rad[i] + rad[j])
                            && found.is_none_or(|f| (i, j) < (f.0, f.1))
                        {
                            found = Some((i, j, d));
                        }
                    }
                }
            }
        }
        if found.is_some() {
            return found;
        }
    }
    None
}
