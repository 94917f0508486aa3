//! `comminute._core`: the Rust side of the Python package.
//!
//! Three kinds of entry point, each a thin layer over the library the CLI uses, so the package
//! and the `comminute` binary give the same numbers:
//! - [`cli`] runs one command in-process, as the binary would (the Python `run`, `mill`, `pbe`
//!   read the files it writes);
//! - [`aggregate`] returns one fractal aggregate's primaries;
//! - [`Tables`] reads a table directory and interpolates its fracture, capture and drag
//!   functions with the engine's own interpolation.
//!
//! Long work runs with the interpreter released, so other Python threads go on.

use pyo3::create_exception;
use pyo3::exceptions::PyException;
use pyo3::prelude::*;
use reduced_models::{CaptureProbability, DragCorrection, FractureProbability, OutOfRange};
use std::path::PathBuf;

create_exception!(
    _core,
    ComminuteError,
    PyException,
    "An error of a comminute command; args are (message, exit status): 2 for bad input, 1 for an internal error."
);

fn to_py(e: comminute::Error) -> PyErr {
    ComminuteError::new_err((e.to_string(), e.exit_code()))
}

fn table_err(e: reduced_models::TableError) -> PyErr {
    ComminuteError::new_err((e.to_string(), 2u8))
}

/// Runs one `comminute` command given as its words (without the program name), in this
/// process, with the interpreter released. Raises `ComminuteError(message, exit_status)`.
#[pyfunction]
fn cli(py: Python<'_>, words: Vec<String>) -> PyResult<()> {
    py.detach(|| comminute::cli::run_words(words))
        .map_err(to_py)
}

/// One fractal aggregate (tunable particle-cluster + cluster-cluster aggregation): the rows
/// `(x_m, y_m, z_m, r_m)` of its primaries, centre of mass at the origin, in metres.
#[pyfunction]
#[pyo3(signature = (df, kf, n, seed=1, index=0, radius_m=1e-7, sigma_g=1.0, overlap=0.0))]
#[allow(clippy::too_many_arguments)]
fn aggregate(
    py: Python<'_>,
    df: f64,
    kf: f64,
    n: usize,
    seed: u64,
    index: u64,
    radius_m: f64,
    sigma_g: f64,
    overlap: f64,
) -> PyResult<Vec<[f64; 4]>> {
    let params = aggregates::FractalParams {
        sigma_g,
        overlap,
        ..aggregates::FractalParams::new(df, kf, n, radius_m)
    };
    let agg = py
        .detach(|| aggregates::generate(&params, seed, index))
        .map_err(|e| to_py(e.into()))?;
    Ok(agg
        .pos_m
        .iter()
        .zip(&agg.r_m)
        .map(|(p, &r)| [p.x, p.y, p.z, r])
        .collect())
}

fn policy(name: &str) -> PyResult<OutOfRange> {
    match name {
        "error" => Ok(OutOfRange::Error),
        "clamp" => Ok(OutOfRange::Clamp),
        "extrapolate" => Ok(OutOfRange::Extrapolate),
        other => Err(ComminuteError::new_err((
            format!("outside = {other:?}: expected \"error\", \"clamp\" or \"extrapolate\""),
            2u8,
        ))),
    }
}

/// Applies `f` to the i-th element of every argument column (all of one length).
fn columns<const K: usize>(
    name: &str,
    cols: [&[f64]; K],
    mut f: impl FnMut([f64; K]) -> Result<f64, reduced_models::TableError>,
) -> PyResult<Vec<f64>> {
    let len = cols[0].len();
    if cols.iter().any(|c| c.len() != len) {
        return Err(ComminuteError::new_err((
            format!("{name}: the argument columns differ in length"),
            2u8,
        )));
    }
    (0..len)
        .map(|i| f(std::array::from_fn(|k| cols[k][i])).map_err(table_err))
        .collect()
}

/// A material's tables (`fracture`, `capture`, `drag` in one directory), interpolated as the
/// mill's rates interpolate them. Each method takes equal-length columns (the Python layer
/// broadcasts) and returns one value per row.
#[pyclass(frozen)]
struct Tables {
    dir: PathBuf,
    fracture: FractureProbability,
    capture: CaptureProbability,
    drag: Option<DragCorrection>,
}

impl Tables {
    /// The drag table, or the error that there is none.
    fn drag(&self) -> PyResult<&DragCorrection> {
        self.drag.as_ref().ok_or_else(|| {
            ComminuteError::new_err((
                format!("{}: no drag table (drag.json)", self.dir.display()),
                2u8,
            ))
        })
    }
}

#[pymethods]
impl Tables {
    /// Reads the tables in `dir` (the drag table is optional).
    #[new]
    fn new(dir: PathBuf) -> PyResult<Self> {
        let fracture = FractureProbability::read(&dir).map_err(table_err)?;
        let capture = CaptureProbability::read(&dir).map_err(table_err)?;
        let drag = if dir.join("drag.json").is_file() {
            Some(DragCorrection::read(&dir).map_err(table_err)?)
        } else {
            None
        };
        Ok(Self {
            dir,
            fracture,
            capture,
            drag,
        })
    }

    /// The directory read.
    #[getter]
    fn dir(&self) -> PathBuf {
        self.dir.clone()
    }

    /// Primary radius of the fracture table's aggregates (m).
    #[getter]
    fn primary_radius_m(&self) -> f64 {
        self.fracture.primary_radius_m
    }

    /// The axes of table `name` ("fracture", "capture", "drag"): `(axis, unit, points)`.
    fn axes(&self, name: &str) -> PyResult<Vec<(String, String, Vec<f64>)>> {
        let table = match name {
            "fracture" => &self.fracture.table,
            "capture" => &self.capture.table,
            "drag" => &self.drag()?.table,
            other => {
                return Err(ComminuteError::new_err((
                    format!("table {other:?}: expected \"fracture\", \"capture\" or \"drag\""),
                    2u8,
                )))
            }
        };
        Ok(table
            .meta
            .axes
            .iter()
            .map(|a| (a.name.clone(), a.unit.clone(), a.points.clone()))
            .collect())
    }

    /// Breakage probability `P_B` at stress energy `stress_energy_j` (J) of an aggregate of
    /// `n_primaries` primaries, fractal dimension `df` and bond strength `bond_strength_pa`.
    fn p_b(
        &self,
        stress_energy_j: Vec<f64>,
        n_primaries: Vec<f64>,
        df: Vec<f64>,
        bond_strength_pa: Vec<f64>,
        outside: &str,
    ) -> PyResult<Vec<f64>> {
        let pol = policy(outside)?;
        columns(
            "p_b",
            [&stress_energy_j, &n_primaries, &df, &bond_strength_pa],
            |[e, n, d, s]| self.fracture.p_b(e, n, d, s, pol),
        )
    }

    /// Stress energy of 50 % breakage (J), NaN where the curve does not cross 1/2.
    fn e50_j(
        &self,
        n_primaries: Vec<f64>,
        df: Vec<f64>,
        bond_strength_pa: Vec<f64>,
        outside: &str,
    ) -> PyResult<Vec<f64>> {
        let pol = policy(outside)?;
        columns(
            "e50_j",
            [&n_primaries, &df, &bond_strength_pa],
            |[n, d, s]| Ok(self.fracture.e50_j(n, d, s, pol)?.unwrap_or(f64::NAN)),
        )
    }

    /// Capture probability `P_S` between two beads approaching at the normal speed
    /// `velocity_m_s`, of diameter `bead_diameter_m`, for an aggregate of size `size_m` and
    /// fractal dimension `df` in a fluid of viscosity `viscosity_pa_s`, the surfaces sliding at
    /// `sliding_ratio` times the normal speed (a head-on table ignores it).
    #[allow(clippy::too_many_arguments)]
    fn p_s(
        &self,
        velocity_m_s: Vec<f64>,
        bead_diameter_m: Vec<f64>,
        size_m: Vec<f64>,
        df: Vec<f64>,
        viscosity_pa_s: Vec<f64>,
        sliding_ratio: Vec<f64>,
        outside: &str,
    ) -> PyResult<Vec<f64>> {
        let pol = policy(outside)?;
        columns(
            "p_s",
            [
                &velocity_m_s,
                &bead_diameter_m,
                &size_m,
                &df,
                &viscosity_pa_s,
                &sliding_ratio,
            ],
            |[v, b, s, d, mu, sl]| self.capture.p_s_sliding(v, b, s, d, mu, sl, pol),
        )
    }

    /// Hydrodynamic over gyration radius `Rh/Rg` at fractal dimension `df` and `n_primaries`.
    fn rh_over_rg(&self, df: Vec<f64>, n_primaries: Vec<f64>, outside: &str) -> PyResult<Vec<f64>> {
        let pol = policy(outside)?;
        let drag = self.drag()?;
        columns("rh_over_rg", [&df, &n_primaries], |[d, n]| {
            drag.rh_over_rg(d, n, pol)
        })
    }
}

/// The directory of the shipped default tables (`data/tables/default` of the source tree the
/// module was built from).
#[pyfunction]
fn default_tables_dir() -> PathBuf {
    comminute::pipeline::scene::default_scene_dir().join("../tables/default")
}

/// The embedded default scene's TOML text.
#[pyfunction]
fn default_scene_toml() -> &'static str {
    comminute::pipeline::scene::DEFAULT_SCENE_TOML
}

/// A scalar a scene key takes (booleans before integers: Python's `True` is also an `int`).
#[derive(FromPyObject)]
enum SceneValue {
    Bool(bool),
    Int(i64),
    Float(f64),
    Text(String),
}

impl From<SceneValue> for toml::Value {
    fn from(v: SceneValue) -> Self {
        match v {
            SceneValue::Bool(b) => toml::Value::Boolean(b),
            SceneValue::Int(i) => toml::Value::Integer(i),
            SceneValue::Float(f) => toml::Value::Float(f),
            SceneValue::Text(s) => toml::Value::String(s),
        }
    }
}

/// The scene keys that hold paths (resolved against the scene file's directory).
const SCENE_PATH_KEYS: [[&str; 2]; 4] = [
    ["material", "tables"],
    ["material", "tables_config"],
    ["mill", "file"],
    ["product", "psd_csv"],
];

/// Writes a scene file at `path`: the scene `base` (default: the embedded default scene) with
/// its relative paths made absolute, so the copy runs from anywhere, and each
/// `("section.key", value)` of `overrides` set. The result is checked as `comminute run` would
/// check it before it is written. Returns `path`.
#[pyfunction]
#[pyo3(signature = (path, base=None, overrides=Vec::new()))]
fn write_scene(
    path: PathBuf,
    base: Option<PathBuf>,
    overrides: Vec<(String, SceneValue)>,
) -> PyResult<PathBuf> {
    use comminute::pipeline::scene::{default_scene_dir, Scene, DEFAULT_SCENE_TOML};
    let (text, origin, dir) = match &base {
        Some(b) => (
            std::fs::read_to_string(b).map_err(|e| to_py(comminute::Error::io(b, e)))?,
            b.display().to_string(),
            b.parent().map_or_else(|| PathBuf::from("."), PathBuf::from),
        ),
        None => (
            DEFAULT_SCENE_TOML.to_string(),
            "the embedded default scene".to_string(),
            default_scene_dir(),
        ),
    };
    let dir = std::path::absolute(&dir).map_err(|e| to_py(comminute::Error::io(&dir, e)))?;
    let mut table: toml::Table = toml::from_str(&text)
        .map_err(|e| ComminuteError::new_err((format!("{origin}: {}", e.message().trim()), 2u8)))?;
    for [section, key] in SCENE_PATH_KEYS {
        let Some(v) = table
            .get_mut(section)
            .and_then(|s| s.as_table_mut())
            .and_then(|s| s.get_mut(key))
        else {
            continue;
        };
        if let Some(p) = v.as_str().map(PathBuf::from) {
            if p.is_relative() {
                *v = toml::Value::String(dir.join(p).display().to_string());
            }
        }
    }
    for (key, value) in overrides {
        let parts: Vec<&str> = key.split('.').collect();
        if parts.len() < 2 || parts.iter().any(|p| p.is_empty()) {
            return Err(ComminuteError::new_err((
                format!("override {key:?}: expected \"section.key\", e.g. \"material.bond_strength_pa\""),
                2u8,
            )));
        }
        comminute::pipeline::scaled_mill::set(&mut table, &parts, value.into());
    }
    let out = toml::to_string(&table)
        .map_err(|e| ComminuteError::new_err((format!("scene: {e}"), 1u8)))?;
    let here = path.display().to_string();
    Scene::from_toml_str(&out, &here, &dir).map_err(to_py)?;
    std::fs::write(&path, out).map_err(|e| to_py(comminute::Error::io(&path, e)))?;
    Ok(path)
}

/// The module.
#[pymodule]
fn _core(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add("ComminuteError", m.py().get_type::<ComminuteError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    m.add_function(wrap_pyfunction!(cli, m)?)?;
    m.add_function(wrap_pyfunction!(aggregate, m)?)?;
    m.add_function(wrap_pyfunction!(default_tables_dir, m)?)?;
    m.add_function(wrap_pyfunction!(default_scene_toml, m)?)?;
    m.add_function(wrap_pyfunction!(write_scene, m)?)?;
    m.add_class::<Tables>()?;
    Ok(())
}
