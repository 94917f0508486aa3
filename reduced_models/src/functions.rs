//! The typed tabulated functions that the mill and the PBE read. Each has a fixed table name,
//! axes and units; loading refuses a table whose axes or units differ, naming file and field.
//!
//! | function | table | axes (unit) |
//! |---|---|---|
//! | [`FractureProbability`] `P_B` | `fracture` | bond_strength (Pa), df, n_primaries, stress_energy (J) |
//! | [`FragmentDistribution`] `B(xi)` | `fragments` | bond_strength (Pa), df, n_primaries, xi |
//! | [`CaptureProbability`] `P_S` | `capture` | velocity (m/s), bead_diameter (m), size (m), df, viscosity (Pa s) |
//! | [`DragCorrection`] `Rh/Rg` | `drag` | df, n_primaries |
//! | [`StressEnergyDistribution`] | the mill's `stress_energy.csv` + `summary.json` | bins of stress energy (J) |

use crate::fit::{BernoulliFit, CdfForm};
use crate::interp::{axis_weights, blend, AxisWeights, OutOfRange};
use crate::table::{Expect, Table};
use crate::TableError;
use std::path::Path;

/// Schema of the fracture table.
pub const FRACTURE: Expect<'static> = Expect {
    axes: &[
        ("bond_strength", "Pa"),
        ("df", "1"),
        ("n_primaries", "1"),
        ("stress_energy", "J"),
    ],
    columns: &[
        ("p_b", "1"),
        ("p_b_observed", "1"),
        ("runs", "1"),
        ("broken", "1"),
    ],
};

/// Schema of the fragment table.
pub const FRAGMENTS: Expect<'static> = Expect {
    axes: &[
        ("bond_strength", "Pa"),
        ("df", "1"),
        ("n_primaries", "1"),
        ("xi", "1"),
    ],
    columns: &[("cum_mass", "1"), ("parents", "1")],
};

/// Schema of the capture table.
pub const CAPTURE: Expect<'static> = Expect {
    axes: &[
        ("velocity", "m/s"),
        ("bead_diameter", "m"),
        ("size", "m"),
        ("df", "1"),
        ("viscosity", "Pa s"),
    ],
    columns: &[
        ("p_s", "1"),
        ("p_s_lo", "1"),
        ("p_s_hi", "1"),
        ("stokes_number", "1"),
    ],
};

/// Schema of a capture table with the sliding of the bead surfaces as a sixth axis
/// (`sliding_ratio`: sliding speed at the contact point over the normal approach speed).
pub const CAPTURE_SLIDING: Expect<'static> = Expect {
    axes: &[
        ("velocity", "m/s"),
        ("bead_diameter", "m"),
        ("size", "m"),
        ("df", "1"),
        ("viscosity", "Pa s"),
        ("sliding_ratio", "1"),
    ],
    columns: CAPTURE.columns,
};

/// Schema of the drag table.
pub const DRAG: Expect<'static> = Expect {
    axes: &[("df", "1"), ("n_primaries", "1")],
    columns: &[("rh_over_rg", "1"), ("rh_over_rg_sd", "1")],
};

fn extra_f64(t: &Table, key: &str) -> Result<f64, TableError> {
    t.meta
        .extra
        .get(key)
        .and_then(|v| v.as_f64())
        .ok_or_else(|| TableError::Format {
            file: format!("{}.json", t.meta.name),
            field: format!("extra.{key}"),
            message: "missing or not a number".into(),
        })
}

/// Rounding allowed in a cumulative mass fraction read from a table.
const CUM_TOL: f64 = 1e-9;

/// Calls `f` with every multi-index of `shape` (last index fastest), stopping at its first error.
fn for_each_node(
    shape: &[usize],
    mut f: impl FnMut(&[usize]) -> Result<(), TableError>,
) -> Result<(), TableError> {
    if shape.contains(&0) {
        return Ok(());
    }
    let mut idx = vec![0usize; shape.len()];
    loop {
        f(&idx)?;
        let mut k = shape.len();
        loop {
            if k == 0 {
                return Ok(());
            }
            k -= 1;
            idx[k] += 1;
            if idx[k] < shape[k] {
                break;
            }
            idx[k] = 0;
        }
    }
}

/// Refuses a probability column with a value that is not finite or outside [0, 1], naming the
/// file, the column and the node.
fn check_probabilities(table: &Table, file: &str, column: &str) -> Result<(), TableError> {
    let c = table.column(column)?;
    for_each_node(&table.shape(), |idx| {
        let v = table.get(c, idx);
        if (0.0..=1.0).contains(&v) {
            Ok(())
        } else {
            Err(TableError::Format {
                file: file.into(),
                field: column.into(),
                message: format!("node {idx:?}: {v} is not a probability in [0, 1]"),
            })
        }
    })
}

fn check_non_negative(table: &Table, file: &str, column: &str) -> Result<(), TableError> {
    let c = table.column(column)?;
    for_each_node(&table.shape(), |idx| {
        let v = table.get(c, idx);
        if v.is_finite() && v >= 0.0 {
            Ok(())
        } else {
            Err(TableError::Format {
                file: file.into(),
                field: column.into(),
                message: format!("node {idx:?}: {v} is not a finite number >= 0"),
            })
        }
    })
}

/// Fracture probability `P_B(SE; N, Df, bond strength)` from the fitted curves: at each node of
/// (bond strength, Df, N) the fitted CDF in stress energy, blended multilinearly between nodes.
#[derive(Debug, Clone)]
pub struct FractureProbability {
    /// The table (its `p_b` column is the fit at the tabulated energies).
    pub table: Table,
    forms: Vec<CdfForm>,
    /// Primary radius (m) of the material.
    pub primary_radius_m: f64,
    /// Primary density (kg/m^3).
    pub primary_density_kg_m3: f64,
}

impl FractureProbability {
    /// Reads `DIR/fracture.{csv,json}`.
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        Self::from_table(Table::read(dir, "fracture", &FRACTURE)?)
    }

    /// From a table with the fracture schema and a fit per (bond strength, Df, N) node.
    pub fn from_table(table: Table) -> Result<Self, TableError> {
        check_probabilities(&table, "fracture.csv", "p_b")?;
        let shape = table.shape();
        let nodes = shape[0] * shape[1] * shape[2];
        let mut forms = vec![None; nodes];
        for f in &table.meta.fits {
            if f.along != "stress_energy" || f.node.len() != 3 {
                continue;
            }
            if f.node.iter().zip(&shape).any(|(&i, &n)| i >= n) {
                return Err(TableError::Format {
                    file: "fracture.json".into(),
                    field: "fits.node".into(),
                    message: format!("node {:?} outside the axes", f.node),
                });
            }
            let k = (f.node[0] * shape[1] + f.node[1]) * shape[2] + f.node[2];
            forms[k] = Some(BernoulliFit::form_of(f)?);
        }
        let forms = forms
            .into_iter()
            .enumerate()
            .map(|(k, f)| {
                f.ok_or_else(|| TableError::Format {
                    file: "fracture.json".into(),
                    field: "fits".into(),
                    message: format!("no fit for node {k}"),
                })
            })
            .collect::<Result<Vec<_>, _>>()?;
        Ok(Self {
            primary_radius_m: extra_f64(&table, "primary_radius_m")?,
            primary_density_kg_m3: extra_f64(&table, "primary_density_kg_m3")?,
            table,
            forms,
        })
    }

    fn node_weights(
        &self,
        n_primaries: f64,
        df: f64,
        bond_strength_pa: f64,
        policy: OutOfRange,
    ) -> Result<[AxisWeights; 3], TableError> {
        let ax = &self.table.meta.axes;
        Ok([
            axis_weights("fracture", &ax[0], bond_strength_pa, policy)?,
            axis_weights("fracture", &ax[1], df, policy)?,
            axis_weights("fracture", &ax[2], n_primaries, policy)?,
        ])
    }

    /// The fitted curve at node `(i_bond, i_df, i_n)`.
    pub fn form(&self, idx: [usize; 3]) -> CdfForm {
        let s = self.table.shape();
        self.forms[(idx[0] * s[1] + idx[1]) * s[2] + idx[2]]
    }

    /// `P_B` at stress energy `se_j` (J) for an aggregate of `n_primaries` primaries, fractal
    /// dimension `df` and bond strength `bond_strength_pa` (Pa). Outside the sampled energies,
    /// `Error` refuses, `Clamp` uses the edge energy and `Extrapolate` the fitted curve itself.
    pub fn p_b(
        &self,
        se_j: f64,
        n_primaries: f64,
        df: f64,
        bond_strength_pa: f64,
        policy: OutOfRange,
    ) -> Result<f64, TableError> {
        let w = self.node_weights(n_primaries, df, bond_strength_pa, policy)?;
        let se_axis = &self.table.meta.axes[3];
        let (lo, hi) = (se_axis.points[0], se_axis.points[se_axis.points.len() - 1]);
        if !(se_j.is_finite() && se_j > 0.0) {
            return Err(TableError::Invalid(format!(
                "fracture: stress_energy = {se_j} J must be positive"
            )));
        }
        let se = match policy {
            _ if (lo..=hi).contains(&se_j) => se_j,
            OutOfRange::Error => {
                return Err(TableError::OutOfRange {
                    table: "fracture".into(),
                    axis: "stress_energy".into(),
                    value: se_j,
                    lo,
                    hi,
                })
            }
            OutOfRange::Clamp => se_j.clamp(lo, hi),
            OutOfRange::Extrapolate => se_j,
        };
        let p = blend(&w, |i| self.form([i[0], i[1], i[2]]).cdf(se));
        Ok(p.clamp(0.0, 1.0))
    }

    /// Number of primaries of an aggregate of solid volume `x_m3`.
    pub fn n_of_volume(&self, x_m3: f64) -> f64 {
        x_m3 / (4.0 / 3.0 * std::f64::consts::PI * self.primary_radius_m.powi(3))
    }

    /// Stress energy of 50 % breakage (J) by bisection of the blended curve in ln SE over
    /// `[1e-6, 1e6]` times the tabulated range; `None` when P_B does not cross 1/2 there.
    pub fn e50_j(
        &self,
        n_primaries: f64,
        df: f64,
        bond_strength_pa: f64,
        policy: OutOfRange,
    ) -> Result<Option<f64>, TableError> {
        let ax = &self.table.meta.axes[3];
        let (mut a, mut b) = (
            (ax.points[0] * 1e-6).ln(),
            (ax.points[ax.points.len() - 1] * 1e6).ln(),
        );
        let p = |l: f64| {
            self.p_b(
                l.exp(),
                n_primaries,
                df,
                bond_strength_pa,
                OutOfRange::Extrapolate,
            )
        };
        // Validate the node query under the caller's policy once.
        self.node_weights(n_primaries, df, bond_strength_pa, policy)?;
        if p(a)? >= 0.5 || p(b)? < 0.5 {
            return Ok(None);
        }
        for _ in 0..200 {
            let m = 0.5 * (a + b);
            if p(m)? < 0.5 {
                a = m;
            } else {
                b = m;
            }
            if b - a < 1e-12 {
                break;
            }
        }
        Ok(Some((0.5 * (a + b)).exp()))
    }
}

/// The fragment distribution: cumulative mass fraction `B(xi)` of fragments lighter than
/// `xi = m/m_parent`, averaged over the broken runs of each (bond strength, Df, N) node.
#[derive(Debug, Clone)]
pub struct FragmentDistribution {
    /// The table.
    pub table: Table,
}

impl FragmentDistribution {
    /// Reads `DIR/fragments.{csv,json}`; at every node with broken parents the cumulative mass
    /// must be finite, within [0, 1], non-decreasing in xi and end at 1.
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        let table = Table::read(dir, "fragments", &FRAGMENTS)?;
        let (c_cum, c_par) = (table.column("cum_mass")?, table.column("parents")?);
        let shape = table.shape();
        let bad = |idx: &[usize], message: String| TableError::Format {
            file: "fragments.csv".into(),
            field: "cum_mass".into(),
            message: format!("node {idx:?}: {message}"),
        };
        for_each_node(&shape[..3], |node| {
            let parents = table.get(c_par, &[node[0], node[1], node[2], 0]);
            if !(parents.is_finite() && parents >= 0.0) {
                return Err(TableError::Format {
                    file: "fragments.csv".into(),
                    field: "parents".into(),
                    message: format!("node {node:?}: {parents} is not a count"),
                });
            }
            if parents == 0.0 {
                return Ok(());
            }
            let mut prev = 0.0;
            for g in 0..shape[3] {
                let idx = [node[0], node[1], node[2], g];
                let v = table.get(c_cum, &idx);
                if !(0.0..=1.0 + CUM_TOL).contains(&v) {
                    return Err(bad(&idx, format!("{v} is not a mass fraction in [0, 1]")));
                }
                if v < prev - CUM_TOL {
                    return Err(bad(
                        &idx,
                        format!("{v} after {prev}: the cumulative mass decreases"),
                    ));
                }
                prev = v;
            }
            if (prev - 1.0).abs() > CUM_TOL {
                return Err(bad(
                    &[node[0], node[1], node[2], shape[3] - 1],
                    format!("the cumulative mass ends at {prev}, not 1"),
                ));
            }
            Ok(())
        })?;
        Ok(Self { table })
    }

    /// `(xi, B(xi))` on the table's xi axis at the given bond strength and Df, pooled over the
    /// N nodes that have broken parents (weighted by their number of parents); suits
    /// `pbe::TabulatedBreakage` (self-similar breakage). Errors when no parent broke.
    pub fn pooled(
        &self,
        df: f64,
        bond_strength_pa: f64,
        policy: OutOfRange,
    ) -> Result<(Vec<f64>, Vec<f64>), TableError> {
        let ax = &self.table.meta.axes;
        let wb = axis_weights("fragments", &ax[0], bond_strength_pa, policy)?;
        let wd = axis_weights("fragments", &ax[1], df, policy)?;
        let c_cum = self.table.column("cum_mass")?;
        let c_par = self.table.column("parents")?;
        let xi = ax[3].points.clone();
        let mut cum = vec![0.0; xi.len()];
        let mut total = 0.0;
        for n in 0..ax[2].points.len() {
            let par = blend(&[wb, wd], |i| self.table.get(c_par, &[i[0], i[1], n, 0]));
            let ok = blend(&[wb, wd], |i| {
                if self.table.get(c_par, &[i[0], i[1], n, 0]) > 0.0 {
                    0.0
                } else {
                    1.0
                }
            });
            if par.is_nan() || par <= 0.0 || ok != 0.0 {
                continue;
            }
            for (g, c) in cum.iter_mut().enumerate() {
                *c += par * blend(&[wb, wd], |i| self.table.get(c_cum, &[i[0], i[1], n, g]));
            }
            total += par;
        }
        if total.is_nan() || total <= 0.0 {
            return Err(TableError::Invalid(format!(
                "fragments: no broken parent at df = {df}, bond_strength = {bond_strength_pa} Pa"
            )));
        }
        for c in &mut cum {
            *c = (*c / total).clamp(0.0, 1.0);
        }
        // Monotone by construction up to rounding; the last point is exactly 1.
        for g in 1..cum.len() {
            cum[g] = cum[g].max(cum[g - 1]);
        }
        if let Some(last) = cum.last_mut() {
            *last = 1.0;
        }
        Ok((xi, cum))
    }
}

/// Capture probability `P_S(v, d_GM, x, Df, mu)` interpolated from the capture table.
#[derive(Debug, Clone)]
pub struct CaptureProbability {
    /// The table.
    pub table: Table,
}

impl CaptureProbability {
    /// Reads `DIR/capture.{csv,json}` (every `p_s` finite and >= 0: a count of stressed
    /// aggregates over those in the active volume, which sliding surfaces or inertia can take
    /// above 1): a head-on table
    /// ([`CAPTURE`]) or one with the sliding axis ([`CAPTURE_SLIDING`]).
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        let (_, json_path) = Table::paths(dir, "capture");
        let meta = Table::read_meta(&json_path)?;
        let expect = if meta.axes.iter().any(|a| a.name == "sliding_ratio") {
            &CAPTURE_SLIDING
        } else {
            &CAPTURE
        };
        let table = Table::read(dir, "capture", expect)?;
        check_non_negative(&table, "capture.csv", "p_s")?;
        Ok(Self { table })
    }

    /// Whether the table has the sliding axis.
    pub fn has_sliding(&self) -> bool {
        self.table.meta.axes.len() == CAPTURE_SLIDING.axes.len()
    }

    /// `P_S` for relative bead velocity `velocity_m_s`, bead diameter `bead_diameter_m`,
    /// aggregate size `size_m`, fractal dimension `df` and viscosity `viscosity_pa_s` (>= 0):
    /// a head-on approach (sliding ratio 0).
    pub fn p_s(
        &self,
        velocity_m_s: f64,
        bead_diameter_m: f64,
        size_m: f64,
        df: f64,
        viscosity_pa_s: f64,
        policy: OutOfRange,
    ) -> Result<f64, TableError> {
        self.p_s_sliding(
            velocity_m_s,
            bead_diameter_m,
            size_m,
            df,
            viscosity_pa_s,
            0.0,
            policy,
        )
    }

    /// [`CaptureProbability::p_s`] at normal approach speed `velocity_m_s` with the surfaces
    /// sliding at `sliding_ratio` times it; a head-on table ignores the sliding.
    #[allow(clippy::too_many_arguments)]
    pub fn p_s_sliding(
        &self,
        velocity_m_s: f64,
        bead_diameter_m: f64,
        size_m: f64,
        df: f64,
        viscosity_pa_s: f64,
        sliding_ratio: f64,
        policy: OutOfRange,
    ) -> Result<f64, TableError> {
        let c = self.table.column("p_s")?;
        let q = [
            velocity_m_s,
            bead_diameter_m,
            size_m,
            df,
            viscosity_pa_s,
            sliding_ratio,
        ];
        let n = self.table.meta.axes.len();
        let p = self.table.interpolate(c, &q[..n], policy)?;
        Ok(p.max(0.0))
    }
}

/// Drag correction `Rh/Rg(Df, N)` from the drag table.
#[derive(Debug, Clone)]
pub struct DragCorrection {
    /// The table.
    pub table: Table,
}

impl DragCorrection {
    /// Reads `DIR/drag.{csv,json}`.
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        Ok(Self {
            table: Table::read(dir, "drag", &DRAG)?,
        })
    }

    /// Hydrodynamic over gyration radius at fractal dimension `df` and `n_primaries`.
    pub fn rh_over_rg(
        &self,
        df: f64,
        n_primaries: f64,
        policy: OutOfRange,
    ) -> Result<f64, TableError> {
        let c = self.table.column("rh_over_rg")?;
        self.table.interpolate(c, &[df, n_primaries], policy)
    }
}

/// One bin of the mill's stress energy distribution.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StressBin {
    /// Lower edge (J).
    pub e_lo_j: f64,
    /// Upper edge (J).
    pub e_hi_j: f64,
    /// Contacts logged in the bin.
    pub count: f64,
    /// Contacts per second in the whole chamber.
    pub rate_per_s: f64,
}

impl StressBin {
    /// Representative energy of the bin (J): the geometric centre, or the arithmetic one for a
    /// bin starting at 0.
    pub fn energy_j(&self) -> f64 {
        if self.e_lo_j > 0.0 {
            (self.e_lo_j * self.e_hi_j).sqrt()
        } else {
            0.5 * self.e_hi_j
        }
    }
}

/// The mill's stress energy distribution: `stress_energy.csv` (columns `e_lo_j,e_hi_j,count,
/// rate_per_s`) and the chamber volume and bead properties from the run's `summary.json`.
#[derive(Debug, Clone, PartialEq)]
pub struct StressEnergyDistribution {
    /// The bins, ascending.
    pub bins: Vec<StressBin>,
    /// Chamber (fluid) volume (m^3).
    pub chamber_volume_m3: f64,
    /// Bead diameter (m).
    pub bead_diameter_m: f64,
    /// Bead density (kg/m^3).
    pub bead_density_kg_m3: f64,
}

/// The first number under any of `keys`, searched depth-first through objects and arrays.
fn find_number(v: &serde_json::Value, keys: &[&str]) -> Option<f64> {
    match v {
        serde_json::Value::Object(m) => {
            for k in keys {
                if let Some(x) = m.get(*k).and_then(|x| x.as_f64()) {
                    return Some(x);
                }
            }
            m.values().find_map(|c| find_number(c, keys))
        }
        serde_json::Value::Array(a) => a.iter().find_map(|c| find_number(c, keys)),
        _ => None,
    }
}

impl StressEnergyDistribution {
    /// Reads `DIR/stress_energy.csv` and `DIR/summary.json` of a mill run. The summary must hold
    /// (at any depth) `chamber_volume_m3`, `bead_diameter_m` and `bead_density_kg_m3`.
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        let csv_path = dir.join("stress_energy.csv");
        let json_path = dir.join("summary.json");
        let cfile = csv_path.display().to_string();
        let jfile = json_path.display().to_string();
        let text = std::fs::read_to_string(&json_path).map_err(|e| TableError::Io {
            file: jfile.clone(),
            message: e.to_string(),
        })?;
        let v: serde_json::Value = serde_json::from_str(&text).map_err(|e| TableError::Format {
            file: jfile.clone(),
            field: format!("line {}", e.line()),
            message: e.to_string(),
        })?;
        let get = |keys: &[&str]| -> Result<f64, TableError> {
            let x = find_number(&v, keys).ok_or_else(|| TableError::Format {
                file: jfile.clone(),
                field: keys[0].into(),
                message: "missing".into(),
            })?;
            if x.is_finite() && x > 0.0 {
                Ok(x)
            } else {
                Err(TableError::Format {
                    file: jfile.clone(),
                    field: keys[0].into(),
                    message: format!("{x} must be positive"),
                })
            }
        };
        let chamber_volume_m3 = get(&["chamber_volume_m3", "fluid_volume_m3"])?;
        let bead_diameter_m = get(&["bead_diameter_m"])?;
        let bead_density_kg_m3 = get(&["bead_density_kg_m3"])?;
        let (mut rdr, header) = crate::table::open_csv(&csv_path)?;
        let mut col = [0usize; 4];
        for (k, name) in ["e_lo_j", "e_hi_j", "count", "rate_per_s"]
            .iter()
            .enumerate()
        {
            col[k] = header
                .iter()
                .position(|h| h == name)
                .ok_or_else(|| TableError::Format {
                    file: cfile.clone(),
                    field: (*name).into(),
                    message: "missing column".into(),
                })?;
        }
        let mut bins = Vec::new();
        for (i, rec) in rdr.records().enumerate() {
            let line = i + 2;
            let rec = rec.map_err(|e| TableError::Format {
                file: cfile.clone(),
                field: format!("line {line}"),
                message: e.to_string(),
            })?;
            let mut x = [0.0; 4];
            for (k, name) in ["e_lo_j", "e_hi_j", "count", "rate_per_s"]
                .iter()
                .enumerate()
            {
                let s = rec.get(col[k]).unwrap_or("").trim();
                x[k] = s
                    .parse::<f64>()
                    .ok()
                    .filter(|v| v.is_finite() && *v >= 0.0)
                    .ok_or_else(|| TableError::Format {
                        file: cfile.clone(),
                        field: format!("{name} (line {line})"),
                        message: format!("'{s}' is not a finite number >= 0"),
                    })?;
            }
            if x[1] <= x[0] {
                return Err(TableError::Format {
                    file: cfile.clone(),
                    field: format!("e_hi_j (line {line})"),
                    message: format!("{} must exceed e_lo_j = {}", x[1], x[0]),
                });
            }
            bins.push(StressBin {
                e_lo_j: x[0],
                e_hi_j: x[1],
                count: x[2],
                rate_per_s: x[3],
            });
        }
        if bins.is_empty() {
            return Err(TableError::Format {
                file: cfile,
                field: "rows".into(),
                message: "no stress-energy bins".into(),
            });
        }
        Ok(Self {
            bins,
            chamber_volume_m3,
            bead_diameter_m,
            bead_density_kg_m3,
        })
    }

    /// Contact frequency per volume in bin k, `f_k = rate_k / V` (1/(m^3 s)).
    pub fn frequency_per_m3_s(&self, k: usize) -> f64 {
        self.bins[k].rate_per_s / self.chamber_volume_m3
    }

    /// Mass of one bead (kg).
    pub fn bead_mass_kg(&self) -> f64 {
        self.bead_density_kg_m3 * std::f64::consts::PI / 6.0 * self.bead_diameter_m.powi(3)
    }

    /// Relative normal velocity of two equal beads (effective mass m/2) whose stress energy is
    /// that of bin k: `v = sqrt(2 SE / m_eff)` (m/s).
    pub fn velocity_m_s(&self, k: usize) -> f64 {
        (2.0 * self.bins[k].energy_j() / (0.5 * self.bead_mass_kg())).sqrt()
    }
}
