//! Breakage rates and the breakage function from the material tables and a mill run:
//! `S_i = sum_k f_k V_act(x_i) P_S(x_i, k) P_B(x_i, SE_P,k)` (DESIGN.md 3.6).
//!
//! - `f_k`: contacts per second in stress-energy bin k of the mill run over its chamber volume
//!   (`stress_energy.csv`, `summary.json`), 1/(m^3 s);
//! - `V_act(x) = (pi/4) d_GM x_s^2`, `x_s` the aggregate size `2 sqrt(5/3) Rg` (the capture
//!   table's convention) of an aggregate of solid volume x: `N = x / v_primary`,
//!   `Rg = a (N/kf)^(1/Df)`;
//! - `P_S(x, k)` from the capture table at the relative bead velocity of bin k
//!   (`v_k = sqrt(2 SE_k / (m/2))`), the mill's bead diameter, `x_s`, Df and the viscosity;
//! - `P_B(x, SE_P)` from the fracture table at `N(x)`, Df and the bond strength, at Kwade's
//!   product-related stress energy `SE_P = SE_GM (1 + Y_P/Y_GM)^-1`;
//! - b from the fragment table (`B(xi)` pooled over sizes, self-similar).
//!
//! Aggregates of fewer than two primaries do not break (`S = 0`).

use super::grid::Grid;
use super::kernels::{SelectionRate, TabulatedBreakage};
use super::table_rate::TableDrivenRate;
use crate::error::{Error, Result};
use reduced_models::functions::{
    CaptureProbability, FractureProbability, FragmentDistribution, StressEnergyDistribution,
};
use reduced_models::OutOfRange;
use std::path::Path;
use std::sync::Arc;

/// What the tables do not fix: the product and process conditions.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Conditions {
    /// Fractal dimension of the product aggregates.
    pub df: f64,
    /// Bond strength of the product (Pa).
    pub bond_strength_pa: f64,
    /// Fluid viscosity (Pa s): of a Newtonian suspension, or the low-shear plateau of a
    /// power-law one.
    pub viscosity_pa_s: f64,
    /// Shear-thinning power law above `viscosity_pa_s` (`None`: Newtonian).
    pub power_law: Option<crate::dem::rheology::PowerLaw>,
    /// Young's modulus of the product (Pa), for `SE_P`.
    pub young_product_pa: f64,
    /// Young's modulus of the grinding media (Pa), for `SE_P`.
    pub young_media_pa: f64,
    /// Policy outside the tables' axes.
    pub policy: OutOfRange,
}

impl Conditions {
    /// The viscosity (Pa s) at which the capture table is read for an aggregate of size
    /// `size_m` (m) between beads closing at `v_m_s` (m/s): a power-law suspension at its
    /// apparent viscosity at the closing speed over the aggregate's size.
    #[inline]
    pub fn capture_viscosity_pa_s(&self, v_m_s: f64, size_m: f64) -> f64 {
        crate::dem::rheology::Viscosity {
            low_shear_pa_s: self.viscosity_pa_s,
            power_law: self.power_law,
        }
        .at(v_m_s / size_m)
    }
}

/// The tables and the mill run behind a table-driven rate.
#[derive(Debug, Clone)]
pub struct Sources {
    /// Fracture probability.
    pub fracture: FractureProbability,
    /// Capture probability.
    pub capture: CaptureProbability,
    /// Fragment distribution.
    pub fragments: FragmentDistribution,
    /// The mill's stress energies.
    pub stress: StressEnergyDistribution,
    /// Fractal prefactor of the product (from the fracture table).
    pub kf: f64,
}

impl Sources {
    /// Reads `fracture`, `capture`, `fragments` from `tables_dir` and the mill run in
    /// `mill_out_dir`.
    pub fn read(tables_dir: &Path, mill_out_dir: &Path) -> Result<Self> {
        let fracture = FractureProbability::read(tables_dir)?;
        let kf = fracture
            .table
            .meta
            .extra
            .get("kf")
            .and_then(|v| v.as_f64())
            .ok_or_else(|| {
                Error::input(format!(
                    "{}: field 'extra.kf' missing",
                    tables_dir.join("fracture.json").display()
                ))
            })?;
        Ok(Self {
            fracture,
            capture: CaptureProbability::read(tables_dir)?,
            fragments: FragmentDistribution::read(tables_dir)?,
            stress: StressEnergyDistribution::read(mill_out_dir)?,
            kf,
        })
    }

    /// Number of primaries of an aggregate of solid volume `x_m3`.
    pub fn n_primaries(&self, x_m3: f64) -> f64 {
        self.fracture.n_of_volume(x_m3)
    }

    /// Aggregate size `2 sqrt(5/3) Rg` (m) of solid volume `x_m3` at fractal dimension `df`.
    pub fn size_m(&self, x_m3: f64, df: f64) -> f64 {
        let n = self.n_primaries(x_m3).max(1.0);
        let rg = self.fracture.primary_radius_m * (n / self.kf).powf(1.0 / df);
        2.0 * (5.0f64 / 3.0).sqrt() * rg
    }

    /// Active volume `(pi/4) d_GM x_s^2` (m^3).
    pub fn active_volume_m3(&self, x_m3: f64, df: f64) -> f64 {
        std::f64::consts::FRAC_PI_4 * self.stress.bead_diameter_m * self.size_m(x_m3, df).powi(2)
    }

    /// `P_S` of an aggregate of volume `x_m3` in stress-energy bin `k`.
    pub fn p_s(&self, x_m3: f64, k: usize, c: &Conditions) -> Result<f64> {
        let (v, size) = (self.stress.velocity_m_s(k), self.size_m(x_m3, c.df));
        Ok(self.capture.p_s(
            v,
            self.stress.bead_diameter_m,
            size,
            c.df,
            c.capture_viscosity_pa_s(v, size),
            c.policy,
        )?)
    }

    /// `P_B` of an aggregate of volume `x_m3` at product stress energy `se_p_j`.
    pub fn p_b(&self, x_m3: f64, se_p_j: f64, c: &Conditions) -> Result<f64> {
        let n = self.n_primaries(x_m3);
        if n < 2.0 {
            return Ok(0.0);
        }
        Ok(self
            .fracture
            .p_b(se_p_j, n, c.df, c.bond_strength_pa, c.policy)?)
    }
}

/// A selection rate built by [`rates_from_tables`].
pub type TablesRate = TableDrivenRate<
    Box<dyn Fn(f64) -> f64 + Send + Sync>,
    Box<dyn Fn(f64, usize) -> f64 + Send + Sync>,
    Box<dyn Fn(f64, f64) -> f64 + Send + Sync>,
>;

/// The table-driven selection rate and breakage function for a PBE on `grid` (volume
/// coordinate, m^3). Every table lookup the PBE will make at the grid's pivots is done once here,
/// so a pivot outside a table under [`OutOfRange::Error`] fails now with a message naming the
/// table, the axis and the value, not later inside the solver.
pub fn rates_from_tables(
    tables_dir: &Path,
    mill_out_dir: &Path,
    conditions: &Conditions,
    grid: &Grid,
) -> Result<(TablesRate, TabulatedBreakage)> {
    let src = Arc::new(Sources::read(tables_dir, mill_out_dir)?);
    rates_from_sources(src, conditions, grid)
}

/// [`rates_from_tables`] from tables already read.
pub fn rates_from_sources(
    src: Arc<Sources>,
    c: &Conditions,
    grid: &Grid,
) -> Result<(TablesRate, TabulatedBreakage)> {
    let bins = &src.stress.bins;
    let se: Vec<f64> = bins.iter().map(|b| b.energy_j()).collect();
    let freq: Vec<f64> = (0..bins.len())
        .map(|k| src.stress.frequency_per_m3_s(k))
        .collect();
    for &x in grid.pivots() {
        for (k, &e) in se.iter().enumerate() {
            src.p_s(x, k, c)?;
            let se_p =
                super::table_rate::product_stress_energy(e, c.young_product_pa, c.young_media_pa);
            src.p_b(x, se_p, c)?;
        }
    }
    let (xi, cum) = src.fragments.pooled(c.df, c.bond_strength_pa, c.policy)?;
    let breakage = TabulatedBreakage::new(xi, cum)?;
    let cond = *c;
    let (s1, s2, s3) = (src.clone(), src.clone(), src);
    let rate = TableDrivenRate::new(
        se,
        freq,
        c.young_product_pa,
        c.young_media_pa,
        Box::new(move |x| s1.active_volume_m3(x, cond.df)) as Box<dyn Fn(f64) -> f64 + Send + Sync>,
        Box::new(move |x, k| s2.p_s(x, k, &cond).unwrap_or(f64::NAN))
            as Box<dyn Fn(f64, usize) -> f64 + Send + Sync>,
        Box::new(move |x, se_p| s3.p_b(x, se_p, &cond).unwrap_or(f64::NAN))
            as Box<dyn Fn(f64, f64) -> f64 + Send + Sync>,
    )?;
    Ok((rate, breakage))
}

/// The rate at each pivot of `grid` (1/s), for reports.
pub fn rates_on(rate: &dyn SelectionRate, grid: &Grid) -> Vec<f64> {
    grid.pivots().iter().map(|&x| rate.rate(x)).collect()
}

// ---------------------------------------------------------------------------------------------
// The strain-indexed rates of the mill regime (DESIGN 3.5a, 3.6; docs/stressing_model.md).
// ---------------------------------------------------------------------------------------------

pub use super::mill_contacts::{ContactClass, Counted, MillContacts};
use super::stressing::receive;
use reduced_models::Compression;

/// One term of a class's rate: contact kind c, energy bin k.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct RateTerm {
    /// PBE class.
    pub class: usize,
    /// Index into [`MillContacts::classes`].
    pub contact: usize,
    /// Normal onset energy of the bin (J).
    pub se_j: f64,
    /// Normal onset velocity (m/s).
    pub velocity_m_s: f64,
    /// Stresses (stress events, or collisions for a run without events) per second in the
    /// whole mill.
    pub stresses_per_s: f64,
    /// Active volume (m^3).
    pub active_volume_m3: f64,
    /// Capture probability (1).
    pub p_s: f64,
    /// Mean breakage probability over the offsets (1).
    pub p_b: f64,
    /// Mean received strain (1).
    pub mean_strain: f64,
    /// Share of the offsets where the energy set the strain (1).
    pub energy_limited_share: f64,
    /// This term's part of `S` (1/s): `f V_act P_S P_B / V_susp`.
    pub rate_per_s: f64,
    /// The part of it from outside the tables (1/s).
    pub outside_per_s: f64,
    /// The part of it from contacts whose surfaces slide faster than they approach (sliding
    /// ratio above 1; 1/s).
    pub oblique_per_s: f64,
}

/// The breakage functions of the classes: class i's fragments, the mix over its contacts of
/// the tables' fragment distributions at the strains received, stopped at one primary.
#[derive(Debug, Clone)]
pub struct ClassBreakage {
    pivots: Vec<f64>,
    /// Per class: the `xi` grid (ascending, ending at 1) and the cumulative mass on it; below
    /// `xi_primary` nothing, the mass the table puts below is an atom at one primary.
    classes: Vec<(Vec<f64>, Vec<f64>)>,
    primary_volume_m3: f64,
}

impl ClassBreakage {
    /// From the pivots (m^3), one `(xi, B)` per class and the primary volume (m^3). Each `B`
    /// must be finite, non-decreasing in [0, 1] and end at 1 on an ascending `xi` ending at 1.
    pub fn new(
        pivots: Vec<f64>,
        classes: Vec<(Vec<f64>, Vec<f64>)>,
        primary_volume_m3: f64,
    ) -> Result<Self> {
        if pivots.len() != classes.len() {
            return Err(Error::Internal(
                "class breakage: one curve per class".into(),
            ));
        }
        for (i, (xi, b)) in classes.iter().enumerate() {
            let ok = xi.len() == b.len()
                && !xi.is_empty()
                && xi.windows(2).all(|w| w[1] > w[0])
                && xi[0] > 0.0
                && *xi.last().unwrap_or(&0.0) == 1.0
                && b.iter().all(|v| v.is_finite() && (0.0..=1.0).contains(v))
                && b.windows(2).all(|w| w[1] >= w[0])
                && *b.last().unwrap_or(&0.0) == 1.0;
            if !ok {
                return Err(Error::input(format!(
                    "class breakage of class {i}: need ascending xi ending at 1 and a \
                     non-decreasing cumulative mass in [0, 1] ending at 1"
                )));
            }
        }
        Ok(Self {
            pivots,
            classes,
            primary_volume_m3,
        })
    }

    /// Position of the one-primary atom in `u = x/y` for a parent of volume y, a hair below the
    /// exact ratio so that a pivot placed at the primary volume receives it whole.
    fn atom(&self, y: f64) -> f64 {
        (self.primary_volume_m3 / y).min(1.0) * (1.0 - 1e-12)
    }

    fn class_of(&self, y: f64) -> usize {
        let i = self.pivots.partition_point(|&p| p < y * (1.0 - 1e-12));
        i.min(self.pivots.len() - 1)
    }

    /// Cumulative mass fraction of class `i`'s fragments lighter than `u` parent masses.
    fn cumulative(&self, i: usize, u: f64, u_p: f64) -> f64 {
        let (xi, b) = &self.classes[i];
        if u < u_p {
            return 0.0;
        }
        let u = u.min(1.0);
        if u <= xi[0] {
            return b[0] * u / xi[0];
        }
        let j = xi.partition_point(|&v| v <= u).clamp(1, xi.len() - 1);
        let (x0, x1) = (xi[j - 1], xi[j]);
        b[j - 1] + (b[j] - b[j - 1]) * (u - x0) / (x1 - x0)
    }

    /// The (xi, B) of class i.
    pub fn curve(&self, i: usize) -> (&[f64], &[f64]) {
        (&self.classes[i].0, &self.classes[i].1)
    }
}

impl super::kernels::Breakage for ClassBreakage {
    fn number_between(&self, a: f64, c: f64, y: f64) -> f64 {
        let i = self.class_of(y);
        let u_p = self.atom(y);
        let (ua, uc) = ((a / y).max(0.0), (c / y).min(1.0));
        let mut sum = 0.0;
        // The atom at one primary, counted in (a, c] as the cumulative mass counts it.
        if ua < u_p && u_p <= uc {
            sum += self.cumulative(i, u_p, u_p) / u_p;
        }
        // The continuous part above it: B piecewise linear in u, number density B'(u)/u.
        let (xi, b) = &self.classes[i];
        let mut prev: (f64, f64) = (0.0, 0.0);
        for (&x1, &b1) in xi.iter().zip(b) {
            let (l, r) = (prev.0.max(ua).max(u_p), x1.min(uc));
            if r > l && l > 0.0 {
                let slope = (b1 - prev.1) / (x1 - prev.0);
                if slope > 0.0 {
                    sum += slope * (r / l).ln();
                }
            }
            prev = (x1, b1);
        }
        sum
    }

    fn mass_between(&self, a: f64, c: f64, y: f64) -> f64 {
        let i = self.class_of(y);
        let u_p = self.atom(y);
        let cum = |u: f64| {
            if u >= 1.0 {
                1.0
            } else {
                self.cumulative(i, u, u_p)
            }
        };
        y * (cum(c / y) - cum(a / y))
    }
}

/// The strain-indexed rates and breakage functions on a grid.
#[derive(Debug, Clone)]
pub struct StressingRates {
    /// `S_i` (1/s).
    pub rate_per_s: Vec<f64>,
    /// The part of `S_i` from outside the tables (1/s).
    pub outside_per_s: Vec<f64>,
    /// The part of `S_i` from contacts whose surfaces slide faster than they approach (1/s).
    pub oblique_per_s: Vec<f64>,
    /// Every non-zero term.
    pub terms: Vec<RateTerm>,
    /// The breakage functions.
    pub breakage: ClassBreakage,
    /// Primary volume (m^3).
    pub primary_volume_m3: f64,
}

/// Capture size `2 sqrt(5/3) Rg` (m) of `n` primaries of radius `a_m` at `df`, `kf`.
pub fn capture_size_m(n: f64, a_m: f64, df: f64, kf: f64) -> f64 {
    2.0 * (5.0f64 / 3.0).sqrt() * a_m * (n.max(1.0) / kf).powf(1.0 / df)
}

/// `S_i = sum_c sum_k (f_ck / V_susp) V_act,c(x_i) P_S(v_ck, 4 R_c, x_i) <P_B>_ck(x_i)` with
/// `<P_B>` the mean over the offsets of the strain received ([`super::stressing::receive`]),
/// and class i's breakage function the same terms' mix of the fragment distributions. A term
/// is outside the tables when a node coordinate (bond strength, Df, N, closure speed) or the
/// capture lookup lies outside an axis (then clamped), or, for its part above the top strain
/// node, when `P_B` there is below 1. Classes of fewer than two primaries do not break.
pub fn stressing_rates(
    compression: &Compression,
    capture: &CaptureProbability,
    mill: &MillContacts,
    c: &Conditions,
    grid: &Grid,
) -> Result<StressingRates> {
    let a = compression.primary_radius_m;
    let v_p = 4.0 / 3.0 * std::f64::consts::PI * a.powi(3);
    let xi = compression.xi().to_vec();
    let ng = xi.len();
    let pivots = grid.pivots().to_vec();
    let cap_axes = capture.table.meta.axes.clone();
    let cap_inside = |q: [f64; 5]| {
        cap_axes
            .iter()
            .zip(q)
            .all(|(ax, v)| v >= ax.points[0] && v <= ax.points[ax.points.len() - 1])
    };
    // A sliding ratio beyond the sliding axis (when the table has one) is outside.
    let cap_slide_inside = |ratio: f64| {
        cap_axes
            .get(5)
            .is_none_or(|ax| ratio >= ax.points[0] && ratio <= ax.points[ax.points.len() - 1])
    };
    type ClassResult = Result<(f64, f64, f64, Vec<RateTerm>, Vec<f64>)>;
    let per_class: Vec<ClassResult> = {
        use rayon::prelude::*;
        pivots
            .par_iter()
            .enumerate()
            .map(|(i, &x)| {
                let n = compression.n_of_volume(x);
                let mut cum = vec![0.0; ng];
                let mut terms = Vec::new();
                if n < 2.0 - 1e-9 {
                    // One primary: does not break (the parent whole, weight 0).
                    cum[ng - 1] = 1.0;
                    return Ok((0.0, 0.0, 0.0, terms, cum));
                }
                let size = capture_size_m(n, a, c.df, compression.kf);
                let (mut s, mut out, mut obl, mut wsum) = (0.0, 0.0, 0.0, 0.0);
                for (ci, cc) in mill.classes.iter().enumerate() {
                    let g = &cc.geometry;
                    let v_act = g.active_volume_m3(size);
                    for (b, &(se, f)) in cc.bins.iter().enumerate() {
                        let v = g.velocity_m_s(se);
                        let curves = compression.curves(
                            c.bond_strength_pa,
                            c.df,
                            n,
                            v,
                            OutOfRange::Clamp,
                        )?;
                        let q = [
                            v,
                            g.capture_diameter_m,
                            size,
                            c.df,
                            c.capture_viscosity_pa_s(v, size),
                        ];
                        // P_S over the bin's sliding distribution (head-on without one; a
                        // head-on table gives every ratio its head-on P_S), and the part from
                        // sliding ratios above 1.
                        let head_on = [(0.0, 1.0)];
                        let shares = match cc.sliding.get(b) {
                            Some(v) if !v.is_empty() => v.as_slice(),
                            _ => &head_on,
                        };
                        let (mut p_s, mut p_oblique, mut slide_inside) = (0.0, 0.0, true);
                        for &(ratio, share) in shares {
                            let p = capture.p_s_sliding(
                                q[0],
                                q[1],
                                q[2],
                                q[3],
                                q[4],
                                ratio,
                                OutOfRange::Clamp,
                            )?;
                            p_s += share * p;
                            if ratio > 1.0 {
                                p_oblique += share * p;
                            }
                            slide_inside &= cap_slide_inside(ratio);
                        }
                        if p_s <= 0.0 {
                            continue;
                        }
                        // Without a sliding split, the share of the bin's contacts above 1 is
                        // not known: none is counted oblique.
                        let oblique_share = p_oblique / p_s;
                        let rec = receive(g, se, size, &curves);
                        let base = f * v_act * p_s / mill.suspension_volume_m3;
                        let term = base * rec.p_b;
                        if term <= 0.0 {
                            continue;
                        }
                        let inside = !curves.outside && cap_inside(q) && slide_inside;
                        let o = if inside { base * rec.p_b_outside } else { term };
                        s += term;
                        out += o;
                        obl += term * oblique_share;
                        for (qn, &wq) in rec.strain_node_weights.iter().enumerate() {
                            let w = base * wq;
                            if w > 0.0 {
                                wsum += w;
                                for (g2, cg) in cum.iter_mut().enumerate() {
                                    *cg += w * curves.cum[qn][g2];
                                }
                            }
                        }
                        terms.push(RateTerm {
                            class: i,
                            contact: ci,
                            se_j: se,
                            velocity_m_s: v,
                            stresses_per_s: f,
                            active_volume_m3: v_act,
                            p_s,
                            p_b: rec.p_b,
                            mean_strain: rec.mean_strain,
                            energy_limited_share: rec.energy_limited_share,
                            rate_per_s: term,
                            outside_per_s: o,
                            oblique_per_s: term * oblique_share,
                        });
                    }
                }
                if wsum > 0.0 {
                    for v in &mut cum {
                        *v /= wsum;
                    }
                } else {
                    // Never broken: any distribution (weight 0); the parent whole.
                    cum.iter_mut().for_each(|v| *v = 0.0);
                }
                for g2 in 1..ng {
                    cum[g2] = cum[g2].max(cum[g2 - 1]).min(1.0);
                }
                cum[ng - 1] = 1.0;
                Ok((s, out, obl, terms, cum))
            })
            .collect()
    };
    let mut rate = Vec::with_capacity(pivots.len());
    let mut outside = Vec::with_capacity(pivots.len());
    let mut oblique = Vec::with_capacity(pivots.len());
    let mut terms = Vec::new();
    let mut curves = Vec::with_capacity(pivots.len());
    for r in per_class {
        let (s, o, ob, t, cum) = r?;
        rate.push(s);
        outside.push(o);
        oblique.push(ob);
        terms.extend(t);
        curves.push((xi.clone(), cum));
    }
    let breakage = ClassBreakage::new(pivots, curves, v_p)?;
    Ok(StressingRates {
        rate_per_s: rate,
        outside_per_s: outside,
        oblique_per_s: oblique,
        terms,
        breakage,
        primary_volume_m3: v_p,
    })
}
