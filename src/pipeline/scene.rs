//! The scene of `comminute run`: one TOML file naming the material (its table directory and the
//! product's Young's modulus), the mill, the product (initial PSD and concentration), the
//! grinding time and the PBE numerics.
//!
//! Units are in the key names (`tip_speed_m_s`, `x50_um`). A value is a number in that unit, or a
//! string `"<number> <unit>"` whose unit must be the key's (`x50_um = "20 um"`); any other unit is
//! an error (no silent conversion). Every error (missing field, unknown key, wrong unit, value out
//! of range) names the file, the line and the key, and exits with status 2.
//!
//! Relative paths in a scene are relative to the directory of the scene file; for the embedded
//! default scene, relative to `data/scenes/` of the source tree the binary was built from (see
//! [`default_scene_dir`]).

use crate::error::{Error, Result};
use serde::de::{self, Deserializer};
use serde::{Deserialize, Serialize};
use std::marker::PhantomData;
use std::ops::Range;
use std::path::{Path, PathBuf};
use toml::Spanned;

/// The embedded default scene (`data/scenes/default.toml`).
pub const DEFAULT_SCENE_TOML: &str = include_str!("../../data/scenes/default.toml");

/// The directory the embedded default scene's relative paths are resolved against:
/// `data/scenes/` of the source tree the binary was built from (`CARGO_MANIFEST_DIR`, baked in at
/// compile time, so `comminute run` works from any working directory). When that tree is gone (a
/// binary copied elsewhere), the first ancestor of the executable holding `data/scenes/` is used.
pub fn default_scene_dir() -> PathBuf {
    let built = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes");
    if built.is_dir() {
        return built;
    }
    if let Ok(exe) = std::env::current_exe() {
        for dir in exe.ancestors().skip(1) {
            let d = dir.join("data/scenes");
            if d.is_dir() {
                return d;
            }
        }
    }
    built
}

/// A unit named in a key: the canonical spelling and accepted aliases.
pub trait Unit {
    /// Canonical unit string, e.g. `m/s`.
    const NAME: &'static str;
    /// Other spellings of the same unit.
    const ALIASES: &'static [&'static str] = &[];
}

macro_rules! unit {
    ($(#[$m:meta])* $t:ident, $name:expr $(, $alias:expr)*) => {
        $(#[$m])*
        #[derive(Debug, Clone, Copy, PartialEq)]
        pub struct $t;
        impl Unit for $t {
            const NAME: &'static str = $name;
            const ALIASES: &'static [&'static str] = &[$($alias),*];
        }
    };
}
unit!(/// Metres per second.
    MPerS, "m/s", "m s^-1", "m s-1");
unit!(/// Seconds.
    Second, "s");
unit!(/// Micrometres.
    Micrometre, "um", "µm", "micrometre", "micrometer", "micron");
unit!(/// Pascal.
    Pascal, "Pa");
unit!(/// Kilograms per cubic metre.
    KgPerM3, "kg/m3", "kg/m^3", "kg m^-3");
unit!(/// Dimensionless (a ratio or fraction).
    One, "1", "-");

/// A number in the unit `U` with the byte span of its value in the scene text (for messages).
#[derive(Debug, Clone, PartialEq)]
pub struct Q<U> {
    /// The value, in `U`.
    pub value: f64,
    /// Byte range of the value in the scene text.
    pub span: Range<usize>,
    unit: PhantomData<U>,
}

impl<U> Q<U> {
    /// A value without a place in a file (defaults, overrides).
    pub fn new(value: f64) -> Self {
        Self {
            value,
            span: 0..0,
            unit: PhantomData,
        }
    }
}

impl<U> Serialize for Q<U> {
    fn serialize<S: serde::Serializer>(&self, s: S) -> std::result::Result<S::Ok, S::Error> {
        s.serialize_f64(self.value)
    }
}

/// The raw value: a number, or a string with a unit.
#[derive(Deserialize)]
#[serde(untagged)]
enum Raw {
    Num(f64),
    Int(i64),
    Text(String),
}

impl<'de, U: Unit> Deserialize<'de> for Q<U> {
    fn deserialize<D: Deserializer<'de>>(d: D) -> std::result::Result<Self, D::Error> {
        let spanned = Spanned::<Raw>::deserialize(d)?;
        let span = spanned.span();
        let value = match spanned.into_inner() {
            Raw::Num(v) => v,
            Raw::Int(v) => v as f64,
            Raw::Text(t) => parse_with_unit::<U>(&t).map_err(de::Error::custom)?,
        };
        if !value.is_finite() {
            return Err(de::Error::custom(format!(
                "value {value} is not a finite number (unit {})",
                U::NAME
            )));
        }
        Ok(Self {
            value,
            span,
            unit: PhantomData,
        })
    }
}

fn parse_with_unit<U: Unit>(text: &str) -> std::result::Result<f64, String> {
    let t = text.trim();
    let split = t
        .find(|c: char| !(c.is_ascii_digit() || "+-.eE".contains(c)))
        .unwrap_or(t.len());
    let (num, unit) = (t[..split].trim(), t[split..].trim());
    let v: f64 = num.parse().map_err(|_| {
        format!(
            "\"{text}\" is not a number with a unit (write a number in {} or \"<number> {}\")",
            U::NAME,
            U::NAME
        )
    })?;
    if unit == U::NAME || U::ALIASES.contains(&unit) {
        Ok(v)
    } else {
        Err(format!(
            "\"{text}\": wrong unit '{unit}', this key takes {u} (give the value in {u}, as a \
             number or as \"<number> {u}\"; units are not converted)",
            u = U::NAME
        ))
    }
}

/// The whole scene file.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SceneFile {
    /// A title for the report.
    #[serde(default)]
    pub title: Option<String>,
    /// The product material: its tables and Young's modulus (needed for table-driven rates).
    #[serde(default)]
    pub material: Option<Material>,
    /// The mill: a `comminute mill` scene, inline or a path, with overrides.
    #[serde(default)]
    pub mill: Option<MillSection>,
    /// The product: initial PSD and concentration.
    pub product: Product,
    /// Grinding time and output times.
    pub grinding: Grinding,
    /// PBE numerics.
    #[serde(default)]
    pub pbe: PbeSection,
    /// Breakage kernels: from the tables (default) or analytic.
    #[serde(default)]
    pub rates: RatesSection,
}

/// `[material]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Directory of the material's tables (compression, capture; fracture, drag), e.g.
    /// `data/tables/default`.
    pub tables: Spanned<PathBuf>,
    /// The `comminute tables build` config that builds that directory (named in the error when the
    /// tables are missing, and used by `--build-tables`).
    #[serde(default)]
    pub tables_config: Option<Spanned<PathBuf>>,
    /// Young's modulus of the product particles `Y_P` (Pa), for `SE_P = SE_GM (1 + Y_P/Y_GM)^-1`.
    pub young_modulus_pa: Q<Pascal>,
    /// Young's modulus of the grinding media `Y_GM` (Pa) for that ratio: the beads' real
    /// modulus (a mill scene's DEM modulus is often reduced for the time step); default: the
    /// mill scene's.
    #[serde(default)]
    pub media_young_modulus_pa: Option<Q<Pascal>>,
    /// Fractal dimension of the product aggregates (a point on the tables' df axis).
    #[serde(default)]
    pub df: Option<Q<One>>,
    /// Bond strength of the product (Pa; a point on the tables' bond_strength axis).
    #[serde(default)]
    pub bond_strength_pa: Option<Q<Pascal>>,
    /// What a table lookup outside the table's axes does: `error` (default), `clamp` (the
    /// nearest edge) or `extrapolate` (the fit's or the linear continuation).
    #[serde(default)]
    pub outside_tables: Option<Spanned<String>>,
}

impl Material {
    /// The out-of-range policy of the table lookups.
    pub fn policy(&self) -> reduced_models::OutOfRange {
        match self.outside_tables.as_ref().map(|s| s.get_ref().as_str()) {
            Some("clamp") => reduced_models::OutOfRange::Clamp,
            Some("extrapolate") => reduced_models::OutOfRange::Extrapolate,
            _ => reduced_models::OutOfRange::Error,
        }
    }
}

/// `[mill]`: the `comminute mill` scene, inline (`[mill.scene]`) or a file (`file = "..."`).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct MillSection {
    /// Path of a `comminute mill` scene file.
    #[serde(default)]
    pub file: Option<Spanned<PathBuf>>,
    /// The `comminute mill` scene inline.
    #[serde(default)]
    pub scene: Option<Spanned<toml::Table>>,
    /// Overrides the stirrer tip speed of the mill scene (m/s).
    #[serde(default)]
    pub tip_speed_m_s: Option<Q<MPerS>>,
    /// Overrides the simulated mill time of the mill scene (s).
    #[serde(default)]
    pub duration_s: Option<Q<Second>>,
}

/// `[product]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Product {
    /// Initial PSD as a lognormal mass distribution: median diameter (um).
    #[serde(default)]
    pub x50_um: Option<Q<Micrometre>>,
    /// Initial PSD as a lognormal: standard deviation of ln d.
    #[serde(default)]
    pub sigma_ln: Option<Q<One>>,
    /// Initial PSD from a CSV (`size_um,mass_fraction`), instead of the lognormal.
    #[serde(default)]
    pub psd_csv: Option<Spanned<PathBuf>>,
    /// Mass fraction of solids in the suspension (0..1).
    pub solids_mass_fraction: Q<One>,
    /// Density of the product solid (kg/m^3).
    pub density_kg_m3: Q<KgPerM3>,
}

/// `[grinding]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct Grinding {
    /// Total grinding time (s).
    pub time_s: Q<Second>,
    /// Output times (s), ascending, in (0, time_s]; default: 1, 2, 5 x 10^k s from time_s/1000 on.
    #[serde(default)]
    pub output_times_s: Option<Spanned<Vec<f64>>>,
}

/// `[pbe]`.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PbeSection {
    /// Grid ratio of the volume coordinate, `x_{i+1}/x_i` (> 1; default 2^(1/4)).
    #[serde(default = "default_ratio")]
    pub grid_ratio: Q<One>,
    /// `fixed-pivot` or `cell-average`.
    #[serde(default = "default_scheme")]
    pub scheme: Spanned<String>,
    /// Smallest size of the grid (um); default: the finest size of the start / 100.
    #[serde(default)]
    pub d_min_um: Option<Q<Micrometre>>,
}

fn default_ratio() -> Q<One> {
    Q::new(2f64.powf(0.25))
}
fn default_scheme() -> Spanned<String> {
    Spanned::new(0..0, "fixed-pivot".to_string())
}

impl Default for PbeSection {
    fn default() -> Self {
        Self {
            grid_ratio: default_ratio(),
            scheme: default_scheme(),
            d_min_um: None,
        }
    }
}

/// `[rates]`: where the breakage kernels come from.
#[derive(Debug, Clone, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RatesSection {
    /// An analytic selection rate instead of the tables, as `comminute pbe --rate` takes it
    /// (`power:k=K,a=A`, x the particle volume in m^3, S in 1/s).
    #[serde(default)]
    pub analytic_rate: Option<Spanned<String>>,
    /// The analytic breakage function (as `comminute pbe --breakage`); with `analytic_rate`.
    #[serde(default)]
    pub analytic_breakage: Option<Spanned<String>>,
}

/// A parsed and checked scene with its origin.
#[derive(Debug, Clone)]
pub struct Scene {
    /// The parsed file.
    pub file: SceneFile,
    /// The scene text (hashed into the cache keys, shown in the report).
    pub text: String,
    /// Where it came from (`<embedded default>` or the path), for messages.
    pub origin: String,
    /// Directory relative paths are resolved against.
    pub base_dir: PathBuf,
    /// Output times (s), checked.
    pub output_times_s: Vec<f64>,
}

/// The line (1-based) of byte offset `at` in `text`.
pub fn line_of(text: &str, at: usize) -> usize {
    text[..at.min(text.len())].matches('\n').count() + 1
}

impl Scene {
    /// The embedded default scene (`data/scenes/default.toml`).
    pub fn embedded_default() -> Result<Self> {
        Self::from_toml_str(
            DEFAULT_SCENE_TOML,
            "<embedded default scene data/scenes/default.toml>",
            &default_scene_dir(),
        )
    }

    /// Reads and checks a scene file.
    pub fn from_toml_file(path: &Path) -> Result<Self> {
        let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
        let base = path
            .parent()
            .map(Path::to_path_buf)
            .unwrap_or_else(|| PathBuf::from("."));
        let base = if base.as_os_str().is_empty() {
            PathBuf::from(".")
        } else {
            base
        };
        Self::from_toml_str(&text, &path.display().to_string(), &base)
    }

    /// Parses and checks scene text; `origin` names it in messages, `base_dir` resolves paths.
    pub fn from_toml_str(text: &str, origin: &str, base_dir: &Path) -> Result<Self> {
        let file: SceneFile = toml::from_str(text).map_err(|e| {
            let msg = e.message().trim().to_string();
            match e.span() {
                Some(span) => at_span(text, origin, span, &msg),
                None => Error::input(format!("{origin}: {msg}")),
            }
        })?;
        let mut scene = Self {
            file,
            text: text.to_string(),
            origin: origin.to_string(),
            base_dir: base_dir.to_path_buf(),
            output_times_s: Vec::new(),
        };
        scene.check()?;
        Ok(scene)
    }

    /// An error at `span` of this scene's text.
    pub fn error_at(&self, span: Range<usize>, msg: &str) -> Error {
        at_span(&self.text, &self.origin, span, msg)
    }

    /// Resolves a path of the scene against its base directory.
    pub fn resolve(&self, p: &Path) -> PathBuf {
        if p.is_absolute() {
            p.to_path_buf()
        } else {
            self.base_dir.join(p)
        }
    }

    fn check(&mut self) -> Result<()> {
        let f = &self.file;
        let range = |q: &Q<One>, key: &str, ok: bool, want: &str| -> Result<()> {
            if ok {
                Ok(())
            } else {
                Err(self.error_at(q.span.clone(), &format!("{key} = {}: {want}", q.value)))
            }
        };
        let p = &f.product;
        match (&p.x50_um, &p.sigma_ln, &p.psd_csv) {
            (Some(x50), Some(s), None) => {
                if x50.value <= 0.0 {
                    return Err(self.error_at(
                        x50.span.clone(),
                        &format!("product.x50_um = {}: must be > 0", x50.value),
                    ));
                }
                // The PBE grid covers +-6 sigma of ln d (pbe::psd).
                range(
                    s,
                    "product.sigma_ln",
                    s.value > 0.0 && s.value <= 3.0,
                    "need 0 < sigma_ln <= 3",
                )?;
            }
            (None, None, Some(_)) => {}
            _ => {
                return Err(Error::input(format!(
                    "{}: [product]: give the initial PSD either as x50_um and sigma_ln \
                     (lognormal) or as psd_csv (a CSV of size_um,mass_fraction), not both or \
                     neither",
                    self.origin
                )))
            }
        }
        let w = &p.solids_mass_fraction;
        range(
            w,
            "product.solids_mass_fraction",
            w.value > 0.0 && w.value < 1.0,
            "need 0 < fraction < 1",
        )?;
        if p.density_kg_m3.value <= 0.0 {
            return Err(self.error_at(
                p.density_kg_m3.span.clone(),
                &format!(
                    "product.density_kg_m3 = {}: must be > 0",
                    p.density_kg_m3.value
                ),
            ));
        }
        let g = &f.grinding;
        if g.time_s.value <= 0.0 {
            return Err(self.error_at(
                g.time_s.span.clone(),
                &format!("grinding.time_s = {}: must be > 0", g.time_s.value),
            ));
        }
        let output_times_s = match &g.output_times_s {
            Some(ts) => {
                let v = ts.get_ref();
                let ok = !v.is_empty()
                    && v.iter()
                        .all(|t| t.is_finite() && *t > 0.0 && *t <= g.time_s.value)
                    && v.windows(2).all(|w| w[1] > w[0]);
                if !ok {
                    return Err(self.error_at(
                        ts.span(),
                        &format!(
                            "grinding.output_times_s = {v:?}: need strictly ascending times in \
                             (0, time_s = {}]",
                            g.time_s.value
                        ),
                    ));
                }
                v.clone()
            }
            None => default_output_times(g.time_s.value),
        };
        let r = &f.pbe.grid_ratio;
        // Below 1.01 the grid has thousands of classes for a typical PSD; above 4 it is too coarse
        // to resolve a PSD.
        range(
            r,
            "pbe.grid_ratio",
            r.value >= 1.01 && r.value <= 4.0,
            "need 1.01 <= grid_ratio <= 4",
        )?;
        if let Err(e) = crate::pbe::Scheme::parse(f.pbe.scheme.get_ref()) {
            return Err(self.error_at(f.pbe.scheme.span(), &format!("pbe.scheme: {e}")));
        }
        if let Some(d) = &f.pbe.d_min_um {
            if d.value <= 0.0 {
                return Err(self.error_at(
                    d.span.clone(),
                    &format!("pbe.d_min_um = {}: must be > 0", d.value),
                ));
            }
        }
        let rates = &f.rates;
        match (&rates.analytic_rate, &rates.analytic_breakage) {
            (Some(rate), Some(b)) => {
                if let Err(e) = crate::pbe::kernels::parse_rate(rate.get_ref()) {
                    return Err(self.error_at(rate.span(), &format!("rates.analytic_rate: {e}")));
                }
                if let Err(e) = crate::pbe::kernels::parse_breakage(b.get_ref()) {
                    return Err(self.error_at(b.span(), &format!("rates.analytic_breakage: {e}")));
                }
            }
            (None, None) => {
                if f.material.is_none() {
                    return Err(Error::input(format!(
                        "{}: missing [material] (tables and young_modulus_pa): the rates come \
                         from the material's tables unless [rates] gives analytic_rate and \
                         analytic_breakage",
                        self.origin
                    )));
                }
                if f.mill.is_none() {
                    return Err(Error::input(format!(
                        "{}: missing [mill]: table-driven rates need the mill's stress energy \
                         distribution",
                        self.origin
                    )));
                }
            }
            _ => {
                return Err(Error::input(format!(
                    "{}: [rates]: give both analytic_rate and analytic_breakage, or neither \
                     (table-driven rates)",
                    self.origin
                )))
            }
        }
        if let Some(m) = &f.material {
            for (q, key) in [
                (
                    m.media_young_modulus_pa
                        .as_ref()
                        .map(|q| (q.value, &q.span)),
                    "media_young_modulus_pa",
                ),
                (m.df.as_ref().map(|q| (q.value, &q.span)), "df"),
                (
                    m.bond_strength_pa.as_ref().map(|q| (q.value, &q.span)),
                    "bond_strength_pa",
                ),
            ] {
                if let Some((v, span)) = q {
                    if v <= 0.0 {
                        return Err(self.error_at(
                            span.clone(),
                            &format!("material.{key} = {v}: must be > 0"),
                        ));
                    }
                }
            }
            if let Some(q) = &m.df {
                if !(q.value > 1.0 && q.value <= 3.0) {
                    return Err(self.error_at(
                        q.span.clone(),
                        &format!(
                            "material.df = {}: a fractal dimension lies in (1, 3]",
                            q.value
                        ),
                    ));
                }
            }
            if let Some(p) = &m.outside_tables {
                if !["error", "clamp", "extrapolate"].contains(&p.get_ref().as_str()) {
                    return Err(self.error_at(
                        p.span(),
                        &format!(
                            "material.outside_tables = \"{}\": one of error, clamp, extrapolate",
                            p.get_ref()
                        ),
                    ));
                }
            }
            if m.young_modulus_pa.value <= 0.0 {
                return Err(self.error_at(
                    m.young_modulus_pa.span.clone(),
                    &format!(
                        "material.young_modulus_pa = {}: must be > 0",
                        m.young_modulus_pa.value
                    ),
                ));
            }
        }
        if let Some(m) = &f.mill {
            if m.file.is_some() == m.scene.is_some() {
                return Err(Error::input(format!(
                    "{}: [mill]: give the mill scene either as file = \"...\" or inline as \
                     [mill.scene], exactly one",
                    self.origin
                )));
            }
            for (q, key) in [
                (
                    m.tip_speed_m_s.as_ref().map(|q| (q.value, q.span.clone())),
                    "tip_speed_m_s",
                ),
                (
                    m.duration_s.as_ref().map(|q| (q.value, q.span.clone())),
                    "duration_s",
                ),
            ] {
                if let Some((v, span)) = q {
                    if v <= 0.0 {
                        return Err(self.error_at(span, &format!("mill.{key} = {v}: must be > 0")));
                    }
                }
            }
        }
        self.output_times_s = output_times_s;
        Ok(())
    }
}

/// Default output times: 1, 2, 5 x 10^k s from `time_s`/1000 up to `time_s`, and `time_s`.
pub fn default_output_times(time_s: f64) -> Vec<f64> {
    let mut out = Vec::new();
    let mut decade = 10f64.powf((time_s / 1000.0).log10().floor());
    while decade <= time_s {
        for m in [1.0, 2.0, 5.0] {
            // Rounded to 12 digits so that 0.1 x 2 prints as 0.2.
            let t = format!("{:.12e}", m * decade)
                .parse::<f64>()
                .unwrap_or(m * decade);
            if t >= time_s / 1000.0 && t < time_s * (1.0 - 1e-12) {
                out.push(t);
            }
        }
        decade *= 10.0;
    }
    out.push(time_s);
    out
}

fn at_span(text: &str, origin: &str, span: Range<usize>, msg: &str) -> Error {
    if span.is_empty() && span.start == 0 {
        return Error::input(format!("{origin}: {msg}"));
    }
    let line = line_of(text, span.start);
    let src = text.lines().nth(line - 1).unwrap_or("").trim();
    Error::input(format!("{origin}: line {line}: {msg}\n  {line} | {src}"))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn default_times_are_round_and_end_at_the_grinding_time() {
        assert_eq!(
            default_output_times(600.0),
            vec![1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0, 200.0, 500.0, 600.0]
        );
        let t = default_output_times(0.3);
        assert_eq!(t.first(), Some(&5e-4));
        assert_eq!(t.last(), Some(&0.3));
    }

    #[test]
    fn unit_strings_must_match_the_key() {
        assert_eq!(parse_with_unit::<MPerS>("6 m/s"), Ok(6.0));
        assert_eq!(parse_with_unit::<Micrometre>("2.5e1 µm"), Ok(25.0));
        assert!(parse_with_unit::<MPerS>("6 rpm")
            .unwrap_err()
            .contains("m/s"));
        assert!(parse_with_unit::<Second>("ten s").is_err());
    }
}
