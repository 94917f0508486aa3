//! The strain-indexed fracture tables of the mill regime (DESIGN 3.5a): `compression`
//! (`P_B`, work `W` and height `H` of an aggregate compressed between plates at a closing
//! speed, at each compressive strain) and `compression_fragments` (the cumulative fragment mass
//! `B(xi)` at each strain).
//!
//! Both are checked on load: finite sorted axes (by [`Table`]), probabilities and cumulative
//! masses finite in [0, 1], `P_B` non-decreasing in strain (a run broken at a strain stays broken
//! at every larger one), work finite and >= 0, heights finite and > 0, `B` non-decreasing in xi
//! and ending at 1. An error names the file, the column, the node and the value.

use crate::interp::{axis_weights, AxisWeights, OutOfRange};
use crate::table::{Expect, Table};
use crate::TableError;
use std::path::Path;

/// Schema of the compression table.
pub const COMPRESSION: Expect<'static> = Expect {
    axes: &[
        ("bond_strength", "Pa"),
        ("df", "1"),
        ("n_primaries", "1"),
        ("closure_speed", "m/s"),
        ("strain", "1"),
    ],
    columns: &[("p_b", "1"), ("work", "J"), ("height", "m"), ("runs", "1")],
};

/// Schema of the compression fragment table.
pub const COMPRESSION_FRAGMENTS: Expect<'static> = Expect {
    axes: &[
        ("bond_strength", "Pa"),
        ("df", "1"),
        ("n_primaries", "1"),
        ("closure_speed", "m/s"),
        ("strain", "1"),
        ("xi", "1"),
    ],
    columns: &[("cum_mass", "1"), ("parents", "1")],
};

/// The two compression tables of a material, checked.
#[derive(Debug, Clone)]
pub struct Compression {
    /// `compression`.
    pub table: Table,
    /// `compression_fragments`.
    pub fragments: Table,
    /// Primary radius (m).
    pub primary_radius_m: f64,
    /// Primary density (kg/m^3).
    pub primary_density_kg_m3: f64,
    /// Fractal prefactor of the aggregates (1).
    pub kf: f64,
}

/// The compression tables blended at one (bond strength, Df, N, closure speed): curves along
/// the strain axis.
#[derive(Debug, Clone, PartialEq)]
pub struct NodeCurves {
    /// Strain nodes (1), ascending.
    pub strain: Vec<f64>,
    /// `P_B` at each strain node (1).
    pub p_b: Vec<f64>,
    /// Work up to each strain node (J), made non-decreasing (running maximum).
    pub work_j: Vec<f64>,
    /// Mean height (m).
    pub height_m: f64,
    /// `B(xi)` at each strain node: `cum[q][g]` on [`Compression::xi`].
    pub cum: Vec<Vec<f64>>,
    /// Share of the runs that stopped at their monolayer before the top strain node, so that
    /// their state at any larger strain is the top node's (1); 0 for a table without the
    /// `settled` column.
    pub settled_top: f64,
    /// Whether any of the four node coordinates lay outside its axis (then clamped).
    pub outside: bool,
}

fn bad(file: &str, field: &str, message: String) -> TableError {
    TableError::Format {
        file: file.into(),
        field: field.into(),
        message,
    }
}

impl Compression {
    /// Reads `DIR/compression.{csv,json}` and `DIR/compression_fragments.{csv,json}`.
    pub fn read(dir: &Path) -> Result<Self, TableError> {
        Self::from_tables(
            Table::read(dir, "compression", &COMPRESSION)?,
            Table::read(dir, "compression_fragments", &COMPRESSION_FRAGMENTS)?,
        )
    }

    /// True when `dir` holds a compression table.
    pub fn present(dir: &Path) -> bool {
        Table::paths(dir, "compression").1.is_file()
    }

    /// From the two tables, with the checks of the module doc.
    pub fn from_tables(table: Table, fragments: Table) -> Result<Self, TableError> {
        let shape = table.shape();
        let fshape = fragments.shape();
        if fshape[..5] != shape[..] {
            return Err(bad(
                "compression_fragments.json",
                "axes",
                format!("shape {fshape:?} does not extend the compression table's {shape:?}"),
            ));
        }
        for d in 0..5 {
            if table.meta.axes[d].points != fragments.meta.axes[d].points {
                return Err(bad(
                    "compression_fragments.json",
                    &table.meta.axes[d].name,
                    "points differ from the compression table's".into(),
                ));
            }
        }
        let strain = &table.meta.axes[4].points;
        if let Some(e) = strain.iter().find(|e| !(**e > 0.0 && **e < 1.0)) {
            return Err(bad(
                "compression.json",
                "strain",
                format!("point {e}: a compressive strain lies in (0, 1)"),
            ));
        }
        let (cp, cw, ch) = (
            table.column("p_b")?,
            table.column("work")?,
            table.column("height")?,
        );
        let nq = shape[4];
        let cs = table.column("settled").ok();
        for flat in 0..table.nodes() {
            let idx = table.unflat(flat);
            let at = |c: usize| table.values(c)[flat];
            let (p, w, h) = (at(cp), at(cw), at(ch));
            if let Some(v) = cs.map(at) {
                if !(v.is_finite() && (0.0..=1.0).contains(&v)) {
                    return Err(bad(
                        "compression.csv",
                        "settled",
                        format!("node {idx:?}: {v} is not a share in [0, 1]"),
                    ));
                }
            }
            if !(p.is_finite() && (0.0..=1.0).contains(&p)) {
                return Err(bad(
                    "compression.csv",
                    "p_b",
                    format!("node {idx:?}: {p} is not a probability in [0, 1]"),
                ));
            }
            if !(w.is_finite() && w >= 0.0) {
                return Err(bad(
                    "compression.csv",
                    "work",
                    format!("node {idx:?}: {w} J is not a finite work >= 0"),
                ));
            }
            if !(h.is_finite() && h > 0.0) {
                return Err(bad(
                    "compression.csv",
                    "height",
                    format!("node {idx:?}: {h} m is not a finite height > 0"),
                ));
            }
            if idx[4] + 1 < nq {
                let p_next = table.values(cp)[flat + 1];
                if p_next < p {
                    return Err(bad(
                        "compression.csv",
                        "p_b",
                        format!(
                            "node {idx:?}: {p} falls to {p_next} at the next strain (P_B must \
                             not decrease with strain)"
                        ),
                    ));
                }
            }
        }
        let cc = fragments.column("cum_mass")?;
        let ng = fshape[5];
        for flat in (0..fragments.nodes()).step_by(ng) {
            let idx = fragments.unflat(flat);
            let v = &fragments.values(cc)[flat..flat + ng];
            for (g, &b) in v.iter().enumerate() {
                if !(b.is_finite() && (0.0..=1.0).contains(&b)) {
                    return Err(bad(
                        "compression_fragments.csv",
                        "cum_mass",
                        format!("node {idx:?}, xi index {g}: {b} is not a mass fraction in [0, 1]"),
                    ));
                }
                if g > 0 && b < v[g - 1] {
                    return Err(bad(
                        "compression_fragments.csv",
                        "cum_mass",
                        format!(
                            "node {idx:?}, xi index {g}: {b} below {} at the smaller xi (a \
                             cumulative mass must not decrease)",
                            v[g - 1]
                        ),
                    ));
                }
            }
            let last = v[ng - 1];
            if (last - 1.0).abs() > 1e-12 {
                return Err(bad(
                    "compression_fragments.csv",
                    "cum_mass",
                    format!("node {idx:?}: ends at {last}, must end at 1 (xi = 1)"),
                ));
            }
        }
        let extra = |key: &str| {
            table
                .meta
                .extra
                .get(key)
                .and_then(|v| v.as_f64())
                .filter(|v| v.is_finite() && *v > 0.0)
                .ok_or_else(|| {
                    bad(
                        "compression.json",
                        &format!("extra.{key}"),
                        "missing or not a positive number".into(),
                    )
                })
        };
        Ok(Self {
            primary_radius_m: extra("primary_radius_m")?,
            primary_density_kg_m3: extra("primary_density_kg_m3")?,
            kf: extra("kf")?,
            table,
            fragments,
        })
    }

    /// The xi axis of the fragment table (fragment mass / parent mass, ascending, ending at 1).
    pub fn xi(&self) -> &[f64] {
        &self.fragments.meta.axes[5].points
    }

    /// The strain axis.
    pub fn strain(&self) -> &[f64] {
        &self.table.meta.axes[4].points
    }

    /// The axis `k` (0 bond strength, 1 df, 2 n_primaries, 3 closure speed, 4 strain).
    pub fn axis(&self, k: usize) -> &crate::Axis {
        &self.table.meta.axes[k]
    }

    /// Number of primaries of an aggregate of solid volume `x_m3`.
    pub fn n_of_volume(&self, x_m3: f64) -> f64 {
        x_m3 / (4.0 / 3.0 * std::f64::consts::PI * self.primary_radius_m.powi(3))
    }

    /// The curves along strain at bond strength (Pa), Df, N and closure speed (m/s). A
    /// coordinate outside its axis is refused under [`OutOfRange::Error`] and clamped otherwise
    /// (linear extrapolation of probabilities is not offered here), with `outside` set.
    pub fn curves(
        &self,
        bond_strength_pa: f64,
        df: f64,
        n_primaries: f64,
        closure_speed_m_s: f64,
        policy: OutOfRange,
    ) -> Result<NodeCurves, TableError> {
        let ax = &self.table.meta.axes;
        let q = [bond_strength_pa, df, n_primaries, closure_speed_m_s];
        let pol = match policy {
            OutOfRange::Error => OutOfRange::Error,
            _ => OutOfRange::Clamp,
        };
        let mut outside = false;
        let mut w: Vec<AxisWeights> = Vec::with_capacity(4);
        for (d, &v) in q.iter().enumerate() {
            let p = &ax[d].points;
            if !(v >= p[0] && v <= p[p.len() - 1]) {
                outside = true;
            }
            w.push(axis_weights("compression", &ax[d], v, pol)?);
        }
        let shape = self.table.shape();
        let (nq, ng) = (shape[4], self.fragments.shape()[5]);
        let (cp, cw, ch) = (
            self.table.column("p_b")?,
            self.table.column("work")?,
            self.table.column("height")?,
        );
        let cs = self.table.column("settled").ok();
        let cc = self.fragments.column("cum_mass")?;
        let mut settled_top = 0.0;
        let mut p_b = vec![0.0; nq];
        let mut work = vec![0.0; nq];
        let mut height = 0.0;
        let mut cum = vec![vec![0.0; ng]; nq];
        for corner in 0..16usize {
            let mut wt = 1.0;
            let mut idx = [0usize; 5];
            let mut skip = false;
            for (d, aw) in w.iter().enumerate() {
                let bit = (corner >> d) & 1;
                if bit >= aw.len {
                    skip = true;
                    break;
                }
                wt *= aw.weight[bit];
                idx[d] = aw.index[bit];
            }
            if skip || wt == 0.0 {
                continue;
            }
            for s in 0..nq {
                idx[4] = s;
                p_b[s] += wt * self.table.get(cp, &idx);
                work[s] += wt * self.table.get(cw, &idx);
                if s == 0 {
                    height += wt * self.table.get(ch, &idx);
                }
                if let (Some(c), true) = (cs, s + 1 == nq) {
                    settled_top += wt * self.table.get(c, &idx);
                }
                let base = self.fragments.flat(&[idx[0], idx[1], idx[2], idx[3], s, 0]);
                let vals = &self.fragments.values(cc)[base..base + ng];
                for (c, v) in cum[s].iter_mut().zip(vals) {
                    *c += wt * v;
                }
            }
        }
        for s in 1..nq {
            work[s] = work[s].max(work[s - 1]);
            p_b[s] = p_b[s].max(p_b[s - 1]);
        }
        for p in &mut p_b {
            *p = p.clamp(0.0, 1.0);
        }
        for c in &mut cum {
            for g in 1..ng {
                c[g] = c[g].max(c[g - 1]).min(1.0);
            }
            c[ng - 1] = 1.0;
        }
        Ok(NodeCurves {
            strain: ax[4].points.clone(),
            p_b,
            work_j: work,
            height_m: height,
            cum,
            settled_top: settled_top.clamp(0.0, 1.0),
            outside,
        })
    }
}

/// The strain at which the non-decreasing curve `y` on the strain nodes (linear between them,
/// from 0 at zero strain) reaches `target`; `Some(0)` for a target <= 0, `None` when the top
/// node stays below it.
fn inverse(strain: &[f64], y: &[f64], target: f64) -> Option<f64> {
    if target <= 0.0 {
        return Some(0.0);
    }
    if y[y.len() - 1] < target {
        return None;
    }
    let (mut e0, mut y0) = (0.0, 0.0);
    for (&e1, &y1) in strain.iter().zip(y) {
        if y1 >= target {
            if y1 <= y0 {
                return Some(e0);
            }
            return Some(e0 + (e1 - e0) * (target - y0) / (y1 - y0));
        }
        (e0, y0) = (e1, y1);
    }
    None
}

impl NodeCurves {
    /// Position of strain `e` on the strain axis: `(lower node, weight of the upper)`, with
    /// `lower = None` below the first node (between the anchor at zero strain and node 0).
    fn locate(&self, e: f64) -> (Option<usize>, f64) {
        let s = &self.strain;
        if e <= s[0] {
            return (None, (e / s[0]).max(0.0));
        }
        let j = s.partition_point(|&v| v <= e).min(s.len() - 1);
        let i = j - 1;
        if e >= s[s.len() - 1] {
            return (Some(s.len() - 1), 0.0);
        }
        (Some(i), (e - s[i]) / (s[j] - s[i]))
    }

    /// `P_B` at strain `e` (1): linear between nodes, from `P_B(0) = 0` (an aggregate that is not
    /// compressed does not break) to the first node, the top node's value above it.
    pub fn p_b_at(&self, e: f64) -> f64 {
        match self.locate(e) {
            (None, t) => t * self.p_b[0],
            (Some(i), t) if t > 0.0 => self.p_b[i] + t * (self.p_b[i + 1] - self.p_b[i]),
            (Some(i), _) => self.p_b[i],
        }
    }

    /// Work up to strain `e` (J), as [`NodeCurves::p_b_at`] (`W(0) = 0`).
    pub fn work_at(&self, e: f64) -> f64 {
        match self.locate(e) {
            (None, t) => t * self.work_j[0],
            (Some(i), t) if t > 0.0 => self.work_j[i] + t * (self.work_j[i + 1] - self.work_j[i]),
            (Some(i), _) => self.work_j[i],
        }
    }

    /// The strain at which the work reaches `energy_j` (inverse of [`NodeCurves::work_at`] on the
    /// non-decreasing work curve); `None` when the work at the top strain stays below it.
    pub fn strain_of_work(&self, energy_j: f64) -> Option<f64> {
        inverse(&self.strain, &self.work_j, energy_j)
    }

    /// The strain at which `P_B` reaches `p` (inverse of [`NodeCurves::p_b_at`] on the
    /// non-decreasing curve); `None` when `P_B` at the top strain stays below it.
    pub fn strain_of_p_b(&self, p: f64) -> Option<f64> {
        inverse(&self.strain, &self.p_b, p)
    }

    /// Strain-node weights of strain `e` for the fragment curves: the distribution at the
    /// nearest node at or above it below the first node, linear between nodes, the top node
    /// above. Returns `(node, weight)` pairs summing to 1.
    pub fn fragment_weights(&self, e: f64) -> [(usize, f64); 2] {
        match self.locate(e) {
            (None, _) => [(0, 1.0), (0, 0.0)],
            (Some(i), t) if t > 0.0 => [(i, 1.0 - t), (i + 1, t)],
            (Some(i), _) => [(i, 1.0), (i, 0.0)],
        }
    }
}
