//! The table: axes, value columns, fits and provenance; stored as `NAME.csv` (long format: one row
//! per node, the axis columns then the value columns, so `pandas.read_csv` gives a tidy frame) and
//! `NAME.json` (the sidecar: units, spacing, fits, the raw-sample pointer, provenance).
//!
//! Numbers are written with Rust's shortest round-trip formatting, so a table written and read
//! back is bit-identical.

use crate::{Axis, TableError};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Format tag of the sidecar; a reader refuses other formats.
pub const FORMAT: &str = "comminute-table/1";

/// One value column: name, unit (`1` for dimensionless) and what it holds.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Column {
    /// Name, e.g. `p_b`.
    pub name: String,
    /// Unit, `1` for a dimensionless quantity.
    pub unit: String,
    /// What the column holds.
    #[serde(default)]
    pub description: String,
}

impl Column {
    /// A column from its name, unit and description.
    pub fn new(name: &str, unit: &str, description: &str) -> Self {
        Self {
            name: name.into(),
            unit: unit.into(),
            description: description.into(),
        }
    }
}

/// Where a table came from.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Provenance {
    /// Program that built it (e.g. `comminute tables build`).
    pub toolkit: String,
    /// Its version.
    pub toolkit_version: String,
    /// Git revision of the toolkit's source, when the caller knew it (this crate never asks git).
    pub git_revision: Option<String>,
    /// The configuration the table was built from, verbatim.
    pub config: serde_json::Value,
    /// The seeds used (the sweep seed; cases derive theirs from it).
    pub seeds: Vec<u64>,
    /// Build date, UTC, ISO 8601.
    pub date_utc: String,
}

impl Provenance {
    /// Provenance stamped with the current UTC date.
    pub fn now(
        toolkit: &str,
        toolkit_version: &str,
        git_revision: Option<String>,
        config: serde_json::Value,
        seeds: Vec<u64>,
    ) -> Self {
        Self {
            toolkit: toolkit.into(),
            toolkit_version: toolkit_version.into(),
            git_revision,
            config,
            seeds,
            date_utc: utc_now(),
        }
    }
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ` (civil-from-days, Hinnant's algorithm; no
/// date crate needed for one timestamp).
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map(|d| d.as_secs() as i64)
        .unwrap_or(0);
    let (days, rem) = (secs.div_euclid(86_400), secs.rem_euclid(86_400));
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        (rem / 60) % 60,
        rem % 60
    )
}

/// JSON has no NaN: serde_json writes it as `null`; read `null` back as NaN.
fn nan_f64<'de, D: serde::Deserializer<'de>>(d: D) -> Result<f64, D::Error> {
    Ok(Option::<f64>::deserialize(d)?.unwrap_or(f64::NAN))
}

fn nan_pair<'de, D: serde::Deserializer<'de>>(d: D) -> Result<[f64; 2], D::Error> {
    let v = <[Option<f64>; 2]>::deserialize(d)?;
    Ok([v[0].unwrap_or(f64::NAN), v[1].unwrap_or(f64::NAN)])
}

fn nan_vec<'de, D: serde::Deserializer<'de>>(d: D) -> Result<Vec<f64>, D::Error> {
    let v = Vec::<Option<f64>>::deserialize(d)?;
    Ok(v.into_iter().map(|x| x.unwrap_or(f64::NAN)).collect())
}

/// One fitted parameter with its 95 % confidence interval.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Parameter {
    /// Name, e.g. `median`.
    pub name: String,
    /// Unit.
    pub unit: String,
    /// Maximum-likelihood value.
    #[serde(deserialize_with = "nan_f64")]
    pub value: f64,
    /// 95 % confidence interval (observed Fisher information, Wald, in the fit's internal
    /// parametrisation: log for positive parameters, so the interval may be asymmetric); NaN
    /// (`null`) when the information is singular.
    #[serde(deserialize_with = "nan_pair")]
    pub ci95: [f64; 2],
}

/// A competing form of a fit and its information criterion.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Alternative {
    /// Form name.
    pub form: String,
    /// Maximised log-likelihood.
    #[serde(deserialize_with = "nan_f64")]
    pub log_likelihood: f64,
    /// Akaike information criterion `2k - 2 ln L`.
    #[serde(deserialize_with = "nan_f64")]
    pub aic: f64,
    /// Its parameter values.
    #[serde(deserialize_with = "nan_vec")]
    pub values: Vec<f64>,
}

/// A function fitted along one axis at one node of the other axes, with its goodness.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FitRecord {
    /// The axis the function runs along (e.g. `stress_energy`).
    pub along: String,
    /// Indices of the node on the other axes (table axis order, the fitted axis left out).
    pub node: Vec<usize>,
    /// Coordinates of that node.
    #[serde(deserialize_with = "nan_vec")]
    pub at: Vec<f64>,
    /// The chosen form.
    pub form: String,
    /// Its parameters.
    pub parameters: Vec<Parameter>,
    /// Records the fit used.
    pub samples: usize,
    /// Maximised log-likelihood (NaN/`null` for a fit without one).
    #[serde(deserialize_with = "nan_f64")]
    pub log_likelihood: f64,
    /// Akaike information criterion of the chosen form.
    #[serde(deserialize_with = "nan_f64")]
    pub aic: f64,
    /// Every form tried (the chosen one among them).
    pub alternatives: Vec<Alternative>,
    /// Goodness of fit (form-specific: deviance, p-value, residuals per level ...).
    pub goodness: serde_json::Value,
    /// Remarks (a parameter at its bound, a degenerate data set ...).
    #[serde(default)]
    pub note: Option<String>,
}

/// Everything about a table except its values: the JSON sidecar.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct TableMeta {
    /// Format tag, [`FORMAT`].
    pub format: String,
    /// Table name (the file stem).
    pub name: String,
    /// What the table holds.
    pub description: String,
    /// The axes, slowest-varying first (the CSV's row order).
    pub axes: Vec<Axis>,
    /// The value columns.
    pub columns: Vec<Column>,
    /// File (relative to the table) with the raw samples it was built from.
    pub samples: Option<String>,
    /// Fitted functions and their goodness.
    pub fits: Vec<FitRecord>,
    /// Where it came from.
    pub provenance: Provenance,
    /// Free-form constants a reader needs (e.g. the primary radius of the material).
    #[serde(default)]
    pub extra: serde_json::Value,
}

/// What a reader needs of a table: axes (in order) and columns, with their units.
#[derive(Debug, Clone, Copy)]
pub struct Expect<'a> {
    /// `(name, unit)` of every axis, in order.
    pub axes: &'a [(&'a str, &'a str)],
    /// `(name, unit)` of the columns it reads (others may exist).
    pub columns: &'a [(&'a str, &'a str)],
}

/// A table: the sidecar plus the values of every column at every node.
#[derive(Debug, Clone, PartialEq)]
pub struct Table {
    /// Metadata (axes, columns, fits, provenance).
    pub meta: TableMeta,
    /// `values[c][node]`, nodes in row-major order (last axis fastest).
    values: Vec<Vec<f64>>,
}

fn fmt_f64(v: f64) -> String {
    // Shortest representation that reads back to the same f64.
    format!("{v:e}")
}

impl Table {
    /// A table of NaNs on the given axes and columns (fill it with [`Table::set`]).
    pub fn new(
        name: &str,
        description: &str,
        axes: Vec<Axis>,
        columns: Vec<Column>,
        provenance: Provenance,
    ) -> Result<Self, TableError> {
        for a in &axes {
            a.validate()?;
        }
        let nodes = axes.iter().map(|a| a.points.len()).product();
        let values = vec![vec![f64::NAN; nodes]; columns.len()];
        Ok(Self {
            meta: TableMeta {
                format: FORMAT.into(),
                name: name.into(),
                description: description.into(),
                axes,
                columns,
                samples: None,
                fits: Vec::new(),
                provenance,
                extra: serde_json::Value::Null,
            },
            values,
        })
    }

    /// Number of nodes (product of the axis lengths).
    pub fn nodes(&self) -> usize {
        self.meta.axes.iter().map(|a| a.points.len()).product()
    }

    /// Shape: points per axis.
    pub fn shape(&self) -> Vec<usize> {
        self.meta.axes.iter().map(|a| a.points.len()).collect()
    }

    /// Flat node index of the multi-index `idx` (last axis fastest).
    pub fn flat(&self, idx: &[usize]) -> usize {
        idx.iter()
            .zip(&self.meta.axes)
            .fold(0, |acc, (&i, a)| acc * a.points.len() + i)
    }

    /// Multi-index of the flat node index.
    pub fn unflat(&self, mut flat: usize) -> Vec<usize> {
        let mut idx = vec![0; self.meta.axes.len()];
        for (d, a) in self.meta.axes.iter().enumerate().rev() {
            idx[d] = flat % a.points.len();
            flat /= a.points.len();
        }
        idx
    }

    /// Index of the column named, or an error naming it.
    pub fn column(&self, name: &str) -> Result<usize, TableError> {
        self.meta
            .columns
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| TableError::Format {
                file: format!("{}.json", self.meta.name),
                field: name.into(),
                message: "no such column".into(),
            })
    }

    /// Index of the axis named, or an error naming it.
    pub fn axis(&self, name: &str) -> Result<usize, TableError> {
        self.meta
            .axes
            .iter()
            .position(|a| a.name == name)
            .ok_or_else(|| TableError::MissingAxis {
                file: format!("{}.json", self.meta.name),
                axis: name.into(),
            })
    }

    /// Sets column `c` at the node with multi-index `idx`.
    pub fn set(&mut self, c: usize, idx: &[usize], v: f64) {
        let k = self.flat(idx);
        self.values[c][k] = v;
    }

    /// Column `c` at the node with multi-index `idx`.
    pub fn get(&self, c: usize, idx: &[usize]) -> f64 {
        self.values[c][self.flat(idx)]
    }

    /// All values of column `c`, row-major.
    pub fn values(&self, c: usize) -> &[f64] {
        &self.values[c]
    }

    /// The CSV text: header of axis then column names, each with its unit (`velocity_m_s`,
    /// `work_j`; a dimensionless one bare, see [`csv_header`]), one row per node.
    pub fn to_csv(&self) -> String {
        let mut s = String::new();
        let names: Vec<String> = self
            .meta
            .axes
            .iter()
            .map(|a| csv_header(&a.name, &a.unit))
            .chain(
                self.meta
                    .columns
                    .iter()
                    .map(|c| csv_header(&c.name, &c.unit)),
            )
            .collect();
        s.push_str(&names.join(","));
        s.push('\n');
        for k in 0..self.nodes() {
            let idx = self.unflat(k);
            let mut first = true;
            for (d, &i) in idx.iter().enumerate() {
                if !first {
                    s.push(',');
                }
                first = false;
                s.push_str(&fmt_f64(self.meta.axes[d].points[i]));
            }
            for col in &self.values {
                let _ = write!(s, ",{}", fmt_f64(col[k]));
            }
            s.push('\n');
        }
        s
    }

    /// The JSON sidecar text.
    pub fn to_json(&self) -> String {
        serde_json::to_string_pretty(&self.meta).unwrap_or_else(|_| "{}".into())
    }

    /// Writes `DIR/NAME.csv` and `DIR/NAME.json` (each through a temporary file and a rename).
    pub fn write(&self, dir: &Path) -> Result<(), TableError> {
        let put = |name: String, text: String| -> Result<(), TableError> {
            let path = dir.join(&name);
            let tmp = dir.join(format!(".{name}.tmp-{}", std::process::id()));
            std::fs::write(&tmp, text)
                .and_then(|_| std::fs::rename(&tmp, &path))
                .map_err(|e| {
                    let _ = std::fs::remove_file(&tmp);
                    TableError::Io {
                        file: path.display().to_string(),
                        message: e.to_string(),
                    }
                })
        };
        put(format!("{}.csv", self.meta.name), self.to_csv())?;
        put(format!("{}.json", self.meta.name), self.to_json())
    }

    /// Reads `DIR/NAME.csv` + `DIR/NAME.json` and checks them against `expect`.
    pub fn read(dir: &Path, name: &str, expect: &Expect) -> Result<Self, TableError> {
        let (csv_path, json_path) = Self::paths(dir, name);
        // The sidecar first: a missing axis or a wrong unit is reported against it.
        let meta = Self::read_meta(&json_path)?;
        check_meta(&meta, &json_path, expect)?;
        Self::read_csv(meta, &csv_path)
    }

    /// Checks that the axes are `expect.axes` in order with those units, and that the expected
    /// columns exist with their units; errors name the file and the field.
    pub fn check(&self, json_path: &Path, expect: &Expect) -> Result<(), TableError> {
        check_meta(&self.meta, json_path, expect)
    }

    /// Reads a table from its CSV and sidecar without a reader's expectations; checks that the
    /// CSV has every axis and column of the sidecar, that every row is a node of the axes and
    /// that every node appears exactly once.
    pub fn read_files(csv_path: &Path, json_path: &Path) -> Result<Self, TableError> {
        let meta = Self::read_meta(json_path)?;
        Self::read_csv(meta, csv_path)
    }

    /// Reads and checks a sidecar (format tag, axes).
    pub fn read_meta(json_path: &Path) -> Result<TableMeta, TableError> {
        let jfile = json_path.display().to_string();
        let text = std::fs::read_to_string(json_path).map_err(|e| TableError::Io {
            file: jfile.clone(),
            message: e.to_string(),
        })?;
        let meta: TableMeta = serde_json::from_str(&text).map_err(|e| TableError::Format {
            file: jfile.clone(),
            field: format!("line {} column {}", e.line(), e.column()),
            message: e.to_string(),
        })?;
        if meta.format != FORMAT {
            return Err(TableError::Format {
                file: jfile,
                field: "format".into(),
                message: format!("'{}', expected '{FORMAT}'", meta.format),
            });
        }
        for a in &meta.axes {
            a.validate().map_err(|e| TableError::Format {
                file: jfile.clone(),
                field: format!("axes.{}", a.name),
                message: e.to_string(),
            })?;
        }
        Ok(meta)
    }

    /// Reads the CSV of a table whose sidecar is `meta`.
    pub fn read_csv(meta: TableMeta, csv_path: &Path) -> Result<Self, TableError> {
        let cfile = csv_path.display().to_string();
        let (mut rdr, header) = open_csv(csv_path)?;
        // The header names a quantity with its unit (as written) or bare (tables written before
        // the units were in the header).
        let find = |name: &str, unit: &str| {
            let with_unit = csv_header(name, unit);
            header.iter().position(|h| *h == with_unit || h == name)
        };
        let mut axis_col = Vec::new();
        for a in &meta.axes {
            axis_col.push(
                find(&a.name, &a.unit).ok_or_else(|| TableError::MissingAxis {
                    file: cfile.clone(),
                    axis: a.name.clone(),
                })?,
            );
        }
        let mut val_col = Vec::new();
        for c in &meta.columns {
            val_col.push(find(&c.name, &c.unit).ok_or_else(|| TableError::Format {
                file: cfile.clone(),
                field: c.name.clone(),
                message: "column declared in the sidecar is missing from the CSV".into(),
            })?);
        }
        let shape: Vec<usize> = meta.axes.iter().map(|a| a.points.len()).collect();
        let nodes: usize = shape.iter().product();
        let mut values = vec![vec![f64::NAN; nodes]; meta.columns.len()];
        let mut seen = vec![false; nodes];
        for (line, rec) in rdr.records().enumerate() {
            let line = line + 2;
            let rec = rec.map_err(|e| TableError::Format {
                file: cfile.clone(),
                field: format!("line {line}"),
                message: e.to_string(),
            })?;
            let num = |col: usize, field: &str| -> Result<f64, TableError> {
                let s = rec.get(col).unwrap_or("").trim();
                s.parse::<f64>().map_err(|_| TableError::Format {
                    file: cfile.clone(),
                    field: format!("{field} (line {line})"),
                    message: format!("'{s}' is not a number"),
                })
            };
            let mut flat = 0;
            for (d, a) in meta.axes.iter().enumerate() {
                let v = num(axis_col[d], &a.name)?;
                // Written with round-trip formatting, nodes read back exactly; a hand-edited
                // file gets a relative slack of 1e-9.
                let i = a
                    .points
                    .iter()
                    .position(|&p| p == v || (p - v).abs() <= 1e-9 * p.abs().max(v.abs()))
                    .ok_or_else(|| TableError::Format {
                        file: cfile.clone(),
                        field: format!("{} (line {line})", a.name),
                        message: format!("{v} is not a point of the axis"),
                    })?;
                flat = flat * a.points.len() + i;
            }
            if seen[flat] {
                return Err(TableError::Format {
                    file: cfile.clone(),
                    field: format!("line {line}"),
                    message: "node appears twice".into(),
                });
            }
            seen[flat] = true;
            for (c, col) in meta.columns.iter().enumerate() {
                values[c][flat] = num(val_col[c], &col.name)?;
            }
        }
        if let Some(k) = seen.iter().position(|s| !s) {
            let mut idx = vec![0; shape.len()];
            let mut f = k;
            for d in (0..shape.len()).rev() {
                idx[d] = f % shape[d];
                f /= shape[d];
            }
            let at: Vec<String> = meta
                .axes
                .iter()
                .zip(&idx)
                .map(|(a, &i)| format!("{} = {}", a.name, a.points[i]))
                .collect();
            return Err(TableError::Format {
                file: cfile,
                field: "rows".into(),
                message: format!(
                    "{} of {nodes} nodes missing, first at {}",
                    seen.iter().filter(|s| !**s).count(),
                    at.join(", ")
                ),
            });
        }
        Ok(Self { meta, values })
    }

    /// Paths of the two files of table `name` in `dir`.
    pub fn paths(dir: &Path, name: &str) -> (PathBuf, PathBuf) {
        (
            dir.join(format!("{name}.csv")),
            dir.join(format!("{name}.json")),
        )
    }
}

fn check_meta(meta: &TableMeta, json_path: &Path, expect: &Expect) -> Result<(), TableError> {
    let file = json_path.display().to_string();
    for (k, &(name, unit)) in expect.axes.iter().enumerate() {
        let Some(pos) = meta.axes.iter().position(|a| a.name == name) else {
            return Err(TableError::MissingAxis {
                file,
                axis: name.into(),
            });
        };
        let a = &meta.axes[pos];
        if a.unit != unit {
            return Err(TableError::UnitMismatch {
                file,
                field: name.into(),
                expected: unit.into(),
                found: a.unit.clone(),
            });
        }
        if pos != k {
            return Err(TableError::Format {
                file,
                field: name.into(),
                message: format!("axis at position {pos}, expected at {k}"),
            });
        }
    }
    if meta.axes.len() != expect.axes.len() {
        let extra = &meta.axes[expect.axes.len().min(meta.axes.len())];
        return Err(TableError::Format {
            file,
            field: extra.name.clone(),
            message: "axis not expected by this reader".into(),
        });
    }
    for &(name, unit) in expect.columns {
        let Some(c) = meta.columns.iter().find(|c| c.name == name) else {
            return Err(TableError::Format {
                file,
                field: name.into(),
                message: "missing column".into(),
            });
        };
        if c.unit != unit {
            return Err(TableError::UnitMismatch {
                file,
                field: name.into(),
                expected: unit.into(),
                found: c.unit.clone(),
            });
        }
    }
    Ok(())
}

/// The CSV column name of quantity `name` in `unit`: the name with the unit's suffix
/// (`m/s` -> `velocity_m_s`, `Pa s` -> `viscosity_pa_s`, `1/s` -> `rate_per_s`), the bare name for
/// a dimensionless quantity (unit `1`) or one whose name already ends in the suffix.
pub fn csv_header(name: &str, unit: &str) -> String {
    let suffix = match unit.trim() {
        "" | "1" => return name.to_string(),
        "1/s" => "per_s".to_string(),
        u => u
            .to_lowercase()
            .replace("^", "")
            .replace(['/', ' ', '*', '.'], "_"),
    };
    if name.ends_with(&format!("_{suffix}")) {
        name.to_string()
    } else {
        format!("{name}_{suffix}")
    }
}

/// Opens a CSV file with a header row: the reader and the trimmed column names (errors name
/// the file).
pub(crate) fn open_csv(
    csv_path: &Path,
) -> Result<(csv::Reader<std::fs::File>, Vec<String>), TableError> {
    let cfile = csv_path.display().to_string();
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_path(csv_path)
        .map_err(|e| TableError::Io {
            file: cfile.clone(),
            message: e.to_string(),
        })?;
    let header: Vec<String> = rdr
        .headers()
        .map_err(|e| TableError::Format {
            file: cfile.clone(),
            field: "header".into(),
            message: e.to_string(),
        })?
        .iter()
        .map(|h| h.trim().to_string())
        .collect();
    Ok((rdr, header))
}

#[cfg(test)]
mod header_tests {
    use super::csv_header;

    #[test]
    fn csv_headers_carry_the_unit() {
        assert_eq!(csv_header("velocity", "m/s"), "velocity_m_s");
        assert_eq!(csv_header("viscosity", "Pa s"), "viscosity_pa_s");
        assert_eq!(csv_header("stress_energy", "J"), "stress_energy_j");
        assert_eq!(csv_header("rate", "1/s"), "rate_per_s");
        assert_eq!(csv_header("p_b", "1"), "p_b");
        assert_eq!(csv_header("mass_kg", "kg"), "mass_kg");
    }
}
