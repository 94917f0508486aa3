//! The sweep configuration (TOML): the material, its bond law, the axes of each study, the
//! realisations and the seed. Every value is checked on load; an error names the file and the
//! field (`default.toml: fracture.stress_energy_j: empty axis`).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::path::Path;

/// An axis in the config: an explicit list or a range.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum AxisSpec {
    /// Explicit points, strictly increasing.
    List(Vec<f64>),
    /// `count` points from `from` to `to`, log-spaced when `log`.
    Range {
        /// First point.
        from: f64,
        /// Last point.
        to: f64,
        /// Number of points (>= 1).
        count: usize,
        /// Log spacing.
        #[serde(default)]
        log: bool,
    },
}

impl AxisSpec {
    /// The points; `field` names the axis in errors (`FILE: field: ...`).
    pub fn points(&self, file: &str, field: &str, positive: bool) -> Result<Vec<f64>> {
        let bad = |msg: String| Error::input(format!("{file}: {field}: {msg}"));
        let pts = match self {
            AxisSpec::List(v) => v.clone(),
            AxisSpec::Range {
                from,
                to,
                count,
                log,
            } => {
                if *count == 0 {
                    return Err(bad("empty axis (count = 0)".into()));
                }
                if *log && !(*from > 0.0 && *to > 0.0) {
                    return Err(bad(format!(
                        "log range {from} .. {to}: needs positive ends"
                    )));
                }
                (0..*count)
                    .map(|i| {
                        let t = if *count == 1 {
                            0.0
                        } else {
                            i as f64 / (*count - 1) as f64
                        };
                        if *log {
                            (from.ln() + t * (to / from).ln()).exp()
                        } else {
                            from + t * (to - from)
                        }
                    })
                    .collect()
            }
        };
        if pts.is_empty() {
            return Err(bad("empty axis".into()));
        }
        for (i, &v) in pts.iter().enumerate() {
            if !v.is_finite() || (positive && v <= 0.0) {
                return Err(bad(format!(
                    "point {i} = {v}: must be a finite{} number",
                    if positive { " positive" } else { "" }
                )));
            }
            if i > 0 && v <= pts[i - 1] {
                return Err(bad(format!(
                    "point {i} = {v}: points must increase strictly"
                )));
            }
        }
        Ok(pts)
    }
}

/// The primaries and their contacts.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MaterialConfig {
    /// Geometric-mean primary radius (m).
    pub primary_radius_m: f64,
    /// Primary density (kg/m^3).
    pub density_kg_m3: f64,
    /// Young's modulus of the primaries for their Hertz contacts (Pa).
    pub youngs_pa: f64,
    /// Poisson ratio.
    pub poisson: f64,
    /// Restitution coefficient of primary contacts.
    pub restitution: f64,
    /// Friction coefficient of primary contacts.
    pub friction: f64,
    /// Fractal prefactor of the aggregates.
    pub kf: f64,
    /// Geometric standard deviation of the primary radii (1 = monodisperse).
    #[serde(default = "one")]
    pub sigma_g: f64,
}

fn one() -> f64 {
    1.0
}

/// The bond law and its parameters; the bond strength is an axis of the fracture study.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BondConfig {
    /// `parallel` (Potyondy & Cundall) or `liggghts` (`bond_style gran`).
    pub law: String,
    /// Bond Young's modulus (Pa).
    pub youngs_pa: f64,
    /// Bond shear modulus (Pa); default 0.4 x the Young's modulus.
    #[serde(default)]
    pub shear_pa: Option<f64>,
    /// Bond radius over the smaller primary radius.
    pub radius_factor: f64,
    /// Bond damping ratio.
    #[serde(default = "half")]
    pub damping: f64,
    /// Tensile strength sigma_c (Pa): an axis.
    pub strength_pa: AxisSpec,
    /// Shear strength over tensile strength (tau_c = ratio x sigma_c).
    #[serde(default = "one")]
    pub shear_over_tensile: f64,
    /// Primaries closer than this factor times the sum of their radii are bonded.
    #[serde(default = "bond_factor")]
    pub bond_factor: f64,
}

fn half() -> f64 {
    0.5
}

fn bond_factor() -> f64 {
    1.001
}

fn dt_fraction() -> f64 {
    0.2
}

/// The fracture study: bead stressing at given stress energies.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FractureSweep {
    /// Fractal dimensions.
    pub df: AxisSpec,
    /// Primaries per aggregate.
    pub n_primaries: AxisSpec,
    /// Stress energies `SE = 1/2 (m_bead/2) v^2` (J).
    pub stress_energy_j: AxisSpec,
    /// Realisations (aggregate + orientation) per node.
    pub realisations: usize,
    /// Diameter of the two stressing beads (m).
    pub bead_diameter_m: f64,
    /// Their density (kg/m^3).
    pub bead_density_kg_m3: f64,
    /// Fluid viscosity for Stokes drag on the primaries (Pa s); dry if absent.
    #[serde(default)]
    pub viscosity_pa_s: Option<f64>,
    /// Time step as a fraction of the critical one.
    #[serde(default = "dt_fraction")]
    pub dt_fraction: f64,
}

/// The compression study (the mill regime, DESIGN 3.5a): aggregates compressed between two
/// plates closing at prescribed speeds, their state recorded at each strain of an axis.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CompressionSweep {
    /// Bond tensile strengths (Pa); the bond law's other parameters are those of `[bond]`.
    pub strength_pa: AxisSpec,
    /// Fractal dimensions.
    pub df: AxisSpec,
    /// Primaries per aggregate.
    pub n_primaries: AxisSpec,
    /// Closing speeds of the plates (m/s): the normal onset velocities of the mill's contacts.
    pub closure_speed_m_s: AxisSpec,
    /// Compressive strains at which the state is recorded (1, ascending in (0, 1)).
    pub strain: AxisSpec,
    /// Realisations (aggregate + orientation) per node.
    pub realisations: usize,
    /// Fluid viscosity for Stokes drag on the primaries (Pa s); dry if absent.
    #[serde(default)]
    pub viscosity_pa_s: Option<f64>,
    /// Time step as a fraction of the critical one.
    #[serde(default = "dt_fraction")]
    pub dt_fraction: f64,
}

/// The drag study: Rh/Rg of generated aggregates (RPY).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DragSweep {
    /// Fractal dimensions.
    pub df: AxisSpec,
    /// Primaries per aggregate.
    pub n_primaries: AxisSpec,
    /// Aggregates per node.
    pub realisations: usize,
    /// Lattice units per primary radius of the corrected lattice Boltzmann drag (at least 2)
    /// that calibrates RPY at every node; absent: RPY alone.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lbm_resolution: Option<f64>,
    /// Realisations per node (the first ones) whose drag also runs the corrected lattice
    /// Boltzmann solve when `lbm_resolution` is given (1 by default, at most `realisations`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lbm_realisations: Option<usize>,
}

impl DragSweep {
    /// Realisations per node that run the corrected lattice Boltzmann drag (0 without
    /// `lbm_resolution`).
    pub fn lbm_count(&self) -> usize {
        match self.lbm_resolution {
            Some(_) => self.lbm_realisations.unwrap_or(1).min(self.realisations),
            None => 0,
        }
    }
}

/// Where the normal speed of a capture node is taken.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum VelocityAt {
    /// At the start of the approach.
    #[default]
    Approach,
    /// When the beads touch.
    Contact,
}

/// The capture study (two beads squeezing fluid and an aggregate).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct CaptureSweep {
    /// Relative bead velocities (m/s).
    pub velocity_m_s: AxisSpec,
    /// Bead diameters (m).
    pub bead_diameter_m: AxisSpec,
    /// Aggregate sizes (m).
    pub size_m: AxisSpec,
    /// Fractal dimensions.
    pub df: AxisSpec,
    /// Fluid viscosities (Pa s).
    pub viscosity_pa_s: AxisSpec,
    /// Sliding ratios of the bead surfaces, sliding speed at the contact point over the normal
    /// approach speed (an eccentric approach at the same normal speed); absent: head-on only,
    /// a five-axis table.
    #[serde(default)]
    pub sliding_ratio: Option<AxisSpec>,
    /// Monte Carlo samples per node (with `precision`: the most per node).
    pub samples: usize,
    /// Sample each node until the half-width of its 95 % interval is at most this fraction of
    /// P_S (stratified sampling); absent: `samples` plain samples.
    #[serde(default)]
    pub precision: Option<f64>,
    /// Where `velocity_m_s` is the beads' normal speed: `"approach"` (default) at the start of
    /// the approach (a gap of 0.05 bead diameters), or `"contact"` when they touch, as the mill
    /// logs its contacts (the approach then starts at `v + k ln(h0/h_min)`, the exact solution
    /// of the lubrication approach, so that every node's beads touch at `v`).
    #[serde(default)]
    pub velocity_at: VelocityAt,
    /// Bead density (kg/m^3).
    pub bead_density_kg_m3: f64,
    /// Fluid density (kg/m^3).
    pub fluid_density_kg_m3: f64,
}

/// A whole sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SweepConfig {
    /// Name of the material (goes into the tables).
    pub name: String,
    /// Seed of every random stream (case k's streams derive from it and k's coordinates).
    pub seed: u64,
    /// The material.
    pub material: MaterialConfig,
    /// Its bonds.
    pub bond: BondConfig,
    /// The fracture study.
    #[serde(default)]
    pub fracture: Option<FractureSweep>,
    /// The drag study.
    #[serde(default)]
    pub drag: Option<DragSweep>,
    /// The capture study.
    #[serde(default)]
    pub capture: Option<CaptureSweep>,
    /// The compression study (strain-indexed fracture at the mill's closure speeds).
    #[serde(default)]
    pub compression: Option<CompressionSweep>,
}

/// The config with its axes expanded and checked.
#[derive(Debug, Clone, PartialEq)]
pub struct Resolved {
    /// The config as read.
    pub config: SweepConfig,
    /// Its text (stored with the sweep: a resumed or merged sweep must have the same).
    pub text: String,
    /// Bond strengths (Pa).
    pub strength_pa: Vec<f64>,
    /// Fracture axes: df, N, SE.
    pub fracture: Option<(Vec<f64>, Vec<f64>, Vec<f64>)>,
    /// Drag axes: df, N.
    pub drag: Option<(Vec<f64>, Vec<f64>)>,
    /// Capture axes: v, d_GM, size, df, mu, sliding ratio (`[0]` without a sliding axis).
    pub capture: Option<[Vec<f64>; 6]>,
    /// Compression axes: bond strength, df, N, closure speed, strain.
    pub compression: Option<[Vec<f64>; 5]>,
}

fn positive(file: &str, field: &str, v: f64) -> Result<()> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(Error::input(format!(
            "{file}: {field} = {v}: must be a positive number"
        )))
    }
}

/// Every capture node can be sampled: its aggregate holds at least two primaries and is below
/// [`crate::capture::MAX_SIZE_OVER_BEAD`] of the bead diameter, checked before any case runs.
fn capture_sizes_fit(file: &str, m: &MaterialConfig, axes: &[Vec<f64>; 6]) -> Result<()> {
    let (beads, sizes, dfs) = (&axes[1], &axes[2], &axes[3]);
    let d_min = beads.iter().copied().fold(f64::INFINITY, f64::min);
    let ratio = crate::capture::MAX_SIZE_OVER_BEAD;
    if let Some(x) = sizes.iter().find(|&&x| x >= ratio * d_min) {
        return Err(Error::input(format!(
            "{file}: capture.size_m: {x} m is not below {ratio} x the smallest \
             capture.bead_diameter_m ({d_min} m), a tenth: the lubrication-gap model needs \
             aggregates much smaller than the beads"
        )));
    }
    for &x in sizes {
        for &df in dfs {
            let n = crate::capture::particle::primaries_of_size(x, df, m.kf, m.primary_radius_m);
            if n.is_nan() || n < 2.0 {
                return Err(Error::input(format!(
                    "{file}: capture.size_m: {x} m holds N = {n:.3} primaries of \
                     material.primary_radius_m = {} m at capture.df = {df} (kf {}); an \
                     aggregate needs at least 2",
                    m.primary_radius_m, m.kf
                )));
            }
        }
    }
    Ok(())
}

fn df_axis(file: &str, field: &str, spec: &AxisSpec) -> Result<Vec<f64>> {
    let v = spec.points(file, field, true)?;
    if let Some(d) = v.iter().find(|d| !(**d > 1.0 && **d <= 3.0)) {
        return Err(Error::input(format!(
            "{file}: {field}: {d}: a fractal dimension lies in (1, 3]"
        )));
    }
    Ok(v)
}

fn n_axis(file: &str, field: &str, spec: &AxisSpec) -> Result<Vec<f64>> {
    let v = spec.points(file, field, true)?;
    if let Some(n) = v.iter().find(|n| n.fract() != 0.0 || **n < 2.0) {
        return Err(Error::input(format!(
            "{file}: {field}: {n}: a number of primaries is a whole number >= 2"
        )));
    }
    Ok(v)
}

impl Resolved {
    /// Parses and checks a config text; `file` names it in errors.
    pub fn parse(text: &str, file: &str) -> Result<Self> {
        let config: SweepConfig =
            toml::from_str(text).map_err(|e| Error::input(format!("{file}: {e}")))?;
        let m = &config.material;
        for (f, v) in [
            ("material.primary_radius_m", m.primary_radius_m),
            ("material.density_kg_m3", m.density_kg_m3),
            ("material.youngs_pa", m.youngs_pa),
            ("material.restitution", m.restitution),
            ("material.kf", m.kf),
            ("material.sigma_g", m.sigma_g),
            ("bond.youngs_pa", config.bond.youngs_pa),
            ("bond.radius_factor", config.bond.radius_factor),
            ("bond.shear_over_tensile", config.bond.shear_over_tensile),
            ("bond.bond_factor", config.bond.bond_factor),
        ] {
            positive(file, f, v)?;
        }
        if !(0.0..0.5).contains(&m.poisson) {
            return Err(Error::input(format!(
                "{file}: material.poisson = {}: must lie in [0, 0.5)",
                m.poisson
            )));
        }
        if m.restitution > 1.0
            || m.friction.is_nan()
            || m.friction < 0.0
            || config.bond.damping.is_nan()
            || config.bond.damping < 0.0
        {
            return Err(Error::input(format!(
                "{file}: material.restitution in (0, 1], material.friction and bond.damping >= 0"
            )));
        }
        if !matches!(config.bond.law.as_str(), "parallel" | "liggghts") {
            return Err(Error::input(format!(
                "{file}: bond.law = '{}': expected 'parallel' or 'liggghts'",
                config.bond.law
            )));
        }
        let strength_pa = config
            .bond
            .strength_pa
            .points(file, "bond.strength_pa", true)?;
        let fracture = match &config.fracture {
            Some(f) => {
                positive(file, "fracture.bead_diameter_m", f.bead_diameter_m)?;
                positive(file, "fracture.bead_density_kg_m3", f.bead_density_kg_m3)?;
                if let Some(mu) = f.viscosity_pa_s {
                    positive(file, "fracture.viscosity_pa_s", mu)?;
                }
                if !(f.dt_fraction > 0.0 && f.dt_fraction <= 1.0) {
                    return Err(Error::input(format!(
                        "{file}: fracture.dt_fraction = {}: must lie in (0, 1]",
                        f.dt_fraction
                    )));
                }
                if f.realisations == 0 {
                    return Err(Error::input(format!(
                        "{file}: fracture.realisations = 0: need at least one"
                    )));
                }
                Some((
                    df_axis(file, "fracture.df", &f.df)?,
                    n_axis(file, "fracture.n_primaries", &f.n_primaries)?,
                    f.stress_energy_j
                        .points(file, "fracture.stress_energy_j", true)?,
                ))
            }
            None => None,
        };
        let drag = match &config.drag {
            Some(d) => {
                if d.realisations == 0 {
                    return Err(Error::input(format!(
                        "{file}: drag.realisations = 0: need at least one"
                    )));
                }
                if let Some(r) = d.lbm_resolution {
                    if !(r.is_finite() && r >= 2.0) {
                        return Err(Error::input(format!(
                            "{file}: drag.lbm_resolution = {r}: need at least 2 lattice units \
                             per primary radius"
                        )));
                    }
                }
                match d.lbm_realisations {
                    Some(k) if d.lbm_resolution.is_none() => {
                        return Err(Error::input(format!(
                            "{file}: drag.lbm_realisations = {k} without drag.lbm_resolution"
                        )));
                    }
                    Some(k) if k == 0 || k > d.realisations => {
                        return Err(Error::input(format!(
                            "{file}: drag.lbm_realisations = {k}: need 1 ... drag.realisations \
                             ({})",
                            d.realisations
                        )));
                    }
                    _ => {}
                }
                Some((
                    df_axis(file, "drag.df", &d.df)?,
                    n_axis(file, "drag.n_primaries", &d.n_primaries)?,
                ))
            }
            None => None,
        };
        let capture = match &config.capture {
            Some(c) => {
                positive(file, "capture.bead_density_kg_m3", c.bead_density_kg_m3)?;
                positive(file, "capture.fluid_density_kg_m3", c.fluid_density_kg_m3)?;
                if c.samples == 0 {
                    return Err(Error::input(format!(
                        "{file}: capture.samples = 0: need at least one"
                    )));
                }
                if let Some(p) = c.precision {
                    crate::capture::Precision {
                        relative_half_width: p,
                        max_samples: c.samples,
                        ..Default::default()
                    }
                    .validate()
                    .map_err(|e| {
                        Error::input(format!("{file}: capture.precision, capture.samples: {e}"))
                    })?;
                }
                let sliding = match &c.sliding_ratio {
                    None => vec![0.0],
                    Some(a) => {
                        let v = a.points(file, "capture.sliding_ratio", false)?;
                        if let Some(x) = v.iter().find(|x| !(**x >= 0.0 && **x <= 1e3)) {
                            return Err(Error::input(format!(
                                "{file}: capture.sliding_ratio: {x}: must lie in [0, 1000]"
                            )));
                        }
                        v
                    }
                };
                let axes = [
                    c.velocity_m_s.points(file, "capture.velocity_m_s", true)?,
                    c.bead_diameter_m
                        .points(file, "capture.bead_diameter_m", true)?,
                    c.size_m.points(file, "capture.size_m", true)?,
                    df_axis(file, "capture.df", &c.df)?,
                    c.viscosity_pa_s
                        .points(file, "capture.viscosity_pa_s", true)?,
                    sliding,
                ];
                capture_sizes_fit(file, &config.material, &axes)?;
                Some(axes)
            }
            None => None,
        };
        let compression = match &config.compression {
            Some(c) => {
                if let Some(mu) = c.viscosity_pa_s {
                    positive(file, "compression.viscosity_pa_s", mu)?;
                }
                if !(c.dt_fraction > 0.0 && c.dt_fraction <= 1.0) {
                    return Err(Error::input(format!(
                        "{file}: compression.dt_fraction = {}: must lie in (0, 1]",
                        c.dt_fraction
                    )));
                }
                if c.realisations == 0 {
                    return Err(Error::input(format!(
                        "{file}: compression.realisations = 0: need at least one"
                    )));
                }
                let strain = c.strain.points(file, "compression.strain", true)?;
                if let Some(e) = strain.iter().find(|e| **e >= 1.0) {
                    return Err(Error::input(format!(
                        "{file}: compression.strain: {e}: a compressive strain lies in (0, 1)"
                    )));
                }
                Some([
                    c.strength_pa
                        .points(file, "compression.strength_pa", true)?,
                    df_axis(file, "compression.df", &c.df)?,
                    n_axis(file, "compression.n_primaries", &c.n_primaries)?,
                    c.closure_speed_m_s
                        .points(file, "compression.closure_speed_m_s", true)?,
                    strain,
                ])
            }
            None => None,
        };
        if fracture.is_none() && drag.is_none() && capture.is_none() && compression.is_none() {
            return Err(Error::input(format!(
                "{file}: no study: give at least one of [fracture], [drag], [capture], \
                 [compression]"
            )));
        }
        Ok(Self {
            config,
            text: text.to_string(),
            strength_pa,
            fracture,
            drag,
            capture,
            compression,
        })
    }

    /// Reads and checks a config file.
    pub fn read(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        Self::parse(&text, &path.display().to_string())
    }
}
