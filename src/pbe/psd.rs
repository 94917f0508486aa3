//! Particle size distributions: the initial state on the grid and the measures of a state
//! (Q3, q3, x10/x50/x90).
//!
//! Sizes reach the user as equivalent-sphere diameters in micrometres; inside, the coordinate is
//! the particle volume in m^3 (`x = pi d^3 / 6`), converted once here. The analytic starts
//! (`exp`, `delta:x=`) are given directly in the coordinate x. A PSD (CSV or lognormal) is
//! normalised to unit total volume, so `N_i` is particles per m^3 of solid.

use super::grid::Grid;
use super::kernels::{param, spec_parts};
use crate::error::{Error, Result};
use std::path::{Path, PathBuf};

/// Allowed deviation of the mass fractions of a CSV from 1 (a rounding allowance for fractions
/// printed with 4-5 digits; a larger gap means a missing or extra row).
pub const SUM_TOLERANCE: f64 = 1e-3;

/// Volume (m^3) of a sphere of diameter `d_um` micrometres.
pub fn volume_of_diameter_um(d_um: f64) -> f64 {
    let d = d_um * 1e-6;
    std::f64::consts::PI / 6.0 * d * d * d
}

/// Diameter (micrometres) of a sphere of volume `x` m^3.
pub fn diameter_um_of_volume(x: f64) -> f64 {
    (6.0 * x / std::f64::consts::PI).cbrt() * 1e6
}

/// The initial distribution.
#[derive(Debug, Clone, PartialEq)]
pub enum Initial {
    /// `n0 = exp(-x)` (unit number and unit mass; x dimensionless).
    Exp,
    /// One particle of mass x (monodisperse start).
    Delta {
        /// Mass of the particle.
        x: f64,
    },
    /// Lognormal volume (mass) distribution in the diameter: median `d50_um`, `sigma` the
    /// standard deviation of ln d.
    Lognormal {
        /// Median diameter of the mass distribution (micrometres).
        d50_um: f64,
        /// Standard deviation of ln d.
        sigma: f64,
    },
    /// Discrete sizes with their mass fractions (from a CSV), as `(volume m^3, fraction)`.
    Points {
        /// `(x, mass fraction)`.
        points: Vec<(f64, f64)>,
        /// The file they came from.
        source: PathBuf,
    },
}

impl Initial {
    /// Parses `--initial`: `exp`, `delta:x=X`, `lognormal:x50=D_UM,sigma=S` or `csv:PATH`
    /// (a path to an existing file also works without the prefix).
    pub fn parse(spec: &str) -> Result<Self> {
        if let Some(path) = spec.strip_prefix("csv:") {
            return read_csv(Path::new(path)).map_err(|e| match e {
                Error::Io { .. } => Error::input(format!("--initial {spec}: {e}")),
                e => e,
            });
        }
        if Path::new(spec).is_file() {
            return read_csv(Path::new(spec));
        }
        let (name, pairs) = spec_parts("--initial", spec, &["x", "x50", "sigma"])?;
        let get = |k: &str| {
            param(&pairs, k, None)
                .ok_or_else(|| Error::input(format!("--initial {spec}: needs {k}=")))
        };
        match name {
            "exp" if pairs.is_empty() => Ok(Self::Exp),
            "delta" => {
                let x = get("x")?;
                if x <= 0.0 {
                    return Err(Error::input(format!("--initial {spec}: x must be > 0")));
                }
                Ok(Self::Delta { x })
            }
            "lognormal" => {
                let (d50_um, sigma) = (get("x50")?, get("sigma")?);
                // sigma <= 3: the grid covers +-6 sigma of ln d, e^18 either side of x50.
                if d50_um <= 0.0 || !(sigma > 0.0 && sigma <= 3.0) {
                    return Err(Error::input(format!(
                        "--initial {spec}: need x50 > 0 (micrometres) and 0 < sigma <= 3"
                    )));
                }
                Ok(Self::Lognormal { d50_um, sigma })
            }
            _ => Err(Error::input(format!(
                "--initial {spec}: unknown initial distribution (known: exp, delta:x=X, \
                 lognormal:x50=UM,sigma=S, csv:FILE)"
            ))),
        }
    }

    /// The range of x the grid must cover: `(x_lo, x_hi)` below and above which the mass is
    /// negligible.
    pub fn support(&self) -> (f64, f64) {
        match self {
            // exp(-60) ~ 1e-26 of the mass beyond 60.
            Self::Exp => (1e-8, 60.0),
            Self::Delta { x } => (*x * 1e-8, *x),
            Self::Lognormal { d50_um, sigma } => {
                // +-6 sigma of ln d: mass beyond ~1e-9.
                let v50 = volume_of_diameter_um(*d50_um);
                (v50 * (-18.0 * sigma).exp(), v50 * (18.0 * sigma).exp())
            }
            Self::Points { points, .. } => {
                let lo = points.iter().map(|p| p.0).fold(f64::INFINITY, f64::min);
                let hi = points.iter().map(|p| p.0).fold(0.0, f64::max);
                (lo, hi)
            }
        }
    }

    /// Projects the distribution on the grid, preserving number and mass: what lies between two
    /// pivots is shared between them by the lever rule; below the first and above the last
    /// pivot, mass is preserved. Returns `N_i`.
    pub fn project(&self, grid: &Grid) -> Vec<f64> {
        let x = grid.pivots();
        let n = x.len();
        let mut out = vec![0.0; n];
        let mut point = |v: f64, number: f64| {
            let mass = v * number;
            if v <= x[0] {
                out[0] += mass / x[0];
            } else if v >= x[n - 1] {
                out[n - 1] += mass / x[n - 1];
            } else {
                grid.share(&mut out, x.partition_point(|&p| p <= v), number, mass);
            }
        };
        match self {
            Self::Delta { x } => point(*x, 1.0),
            Self::Points { points, .. } => {
                for &(v, frac) in points {
                    point(v, frac / v);
                }
            }
            Self::Exp | Self::Lognormal { .. } => {
                let (num, mass) = self.integrals();
                out[0] += mass(0.0, x[0]) / x[0];
                for i in 1..n {
                    let (a, c) = (x[i - 1], x[i]);
                    grid.share(&mut out, i, num(a, c), mass(a, c));
                }
                out[n - 1] += mass(x[n - 1], f64::INFINITY) / x[n - 1];
            }
        }
        out
    }

    /// Number and mass between two x for the continuous distributions.
    #[allow(clippy::type_complexity)]
    fn integrals(&self) -> (Box<dyn Fn(f64, f64) -> f64>, Box<dyn Fn(f64, f64) -> f64>) {
        match *self {
            Self::Lognormal { d50_um, sigma } => {
                // ln x ~ N(mu, s^2) for the mass; the number density is mass / x.
                let (mu, s) = (volume_of_diameter_um(d50_um).ln(), 3.0 * sigma);
                let phi = |z: f64| 0.5 * libm::erfc(-z / std::f64::consts::SQRT_2);
                let lz = |v: f64| if v <= 0.0 { f64::NEG_INFINITY } else { v.ln() };
                let mass = move |a: f64, c: f64| phi((lz(c) - mu) / s) - phi((lz(a) - mu) / s);
                let num = move |a: f64, c: f64| {
                    let m = mu - s * s;
                    (-mu + 0.5 * s * s).exp() * (phi((lz(c) - m) / s) - phi((lz(a) - m) / s))
                };
                (Box::new(num), Box::new(mass))
            }
            _ => {
                let e = |v: f64| if v.is_infinite() { 0.0 } else { (-v).exp() };
                let num = move |a: f64, c: f64| e(a) - e(c);
                let mass = move |a: f64, c: f64| {
                    let f = |v: f64| {
                        if v.is_infinite() {
                            0.0
                        } else {
                            (1.0 + v) * e(v)
                        }
                    };
                    f(a) - f(c)
                };
                (Box::new(num), Box::new(mass))
            }
        }
    }

    /// A short label for summaries.
    pub fn label(&self) -> String {
        match self {
            Self::Exp => "exp".into(),
            Self::Delta { x } => format!("delta:x={x}"),
            Self::Lognormal { d50_um, sigma } => format!("lognormal:x50={d50_um},sigma={sigma}"),
            Self::Points { source, .. } => format!("csv:{}", source.display()),
        }
    }

    /// True if sizes are physical (micrometres on the surface), false for the dimensionless
    /// analytic starts.
    pub fn is_physical(&self) -> bool {
        matches!(self, Self::Lognormal { .. } | Self::Points { .. })
    }
}

/// Reads a PSD CSV: a header that names the columns `size_um` and `mass_fraction` (in either
/// order), then rows of a representative diameter in micrometres and the mass fraction at it;
/// blank lines and `#` comments are skipped. Fractions must sum to 1 within
/// [`SUM_TOLERANCE`]; they are then rescaled to sum to exactly 1.
pub fn read_csv(path: &Path) -> Result<Initial> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut points = Vec::new();
    // Column of size_um and of mass_fraction, from the header (the first line that is not
    // blank or a comment).
    let mut columns: Option<[usize; 2]> = None;
    const NAMES: [&str; 2] = ["size_um", "mass_fraction"];
    for (lineno, line) in text.lines().enumerate() {
        let line_no = lineno + 1;
        let line = line.trim();
        if line.is_empty() || line.starts_with('#') {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(str::trim).collect();
        let Some(cols) = columns else {
            let find = |name: &str| fields.iter().position(|f| *f == name);
            match (find(NAMES[0]), find(NAMES[1]), fields.len()) {
                (Some(i), Some(j), 2) => columns = Some([i, j]),
                _ => {
                    return Err(Error::input(format!(
                        "{}: line {line_no}: the header must name the two columns size_um and \
                         mass_fraction (in either order), found '{line}'",
                        path.display()
                    )))
                }
            }
            continue;
        };
        if fields.len() != 2 {
            return Err(Error::input(format!(
                "{}: line {line_no}: expected 2 fields (size_um,mass_fraction), got {}",
                path.display(),
                fields.len()
            )));
        }
        let mut vals = [0.0; 2];
        for (j, name) in NAMES.iter().enumerate() {
            let field = fields[cols[j]];
            let v = field
                .parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::input(format!(
                        "{}: line {line_no}: field {name} = '{field}' is not a finite number",
                        path.display()
                    ))
                })?;
            let bad = if j == 0 { v <= 0.0 } else { v < 0.0 };
            if bad {
                return Err(Error::input(format!(
                    "{}: line {line_no}: field {name} = {v} must be {}",
                    path.display(),
                    if j == 0 { "> 0" } else { ">= 0" }
                )));
            }
            vals[j] = v;
        }
        points.push((volume_of_diameter_um(vals[0]), vals[1]));
    }
    if points.is_empty() {
        return Err(Error::input(format!(
            "{}: no data rows (expected size_um,mass_fraction)",
            path.display()
        )));
    }
    let sum: f64 = points.iter().map(|p| p.1).sum();
    if (sum - 1.0).abs() > SUM_TOLERANCE {
        return Err(Error::input(format!(
            "{}: mass fractions sum to {sum}, not 1 (tolerance {SUM_TOLERANCE})",
            path.display()
        )));
    }
    points.iter_mut().for_each(|p| p.1 /= sum);
    Ok(Initial::Points {
        points,
        source: path.to_path_buf(),
    })
}

/// Cumulative mass fraction Q3 at the upper edge of each cell.
pub fn cumulative_mass(grid: &Grid, n: &[f64], out: &mut [f64]) {
    let total: f64 = grid.moments01(n).1;
    let mut acc = 0.0;
    for (i, o) in out.iter_mut().enumerate() {
        acc += grid.x(i) * n[i];
        *o = if total > 0.0 { acc / total } else { 0.0 };
    }
}

/// The mass quantile `x_q` (q in (0, 1)): Q3 interpolated linearly in ln x between cell edges
/// (the first cell from its pivot down, as it has no lower edge).
pub fn quantile(grid: &Grid, n: &[f64], q: f64) -> f64 {
    let total: f64 = grid.moments01(n).1;
    if total <= 0.0 || grid.is_empty() {
        return f64::NAN;
    }
    let mut acc = 0.0;
    for (i, &ni) in n.iter().enumerate() {
        let m = grid.x(i) * ni / total;
        if acc + m >= q && m > 0.0 {
            let (lo, hi) = (grid.lo_log(i), grid.hi(i));
            let f = ((q - acc) / m).clamp(0.0, 1.0);
            return (lo.ln() + f * (hi.ln() - lo.ln())).exp();
        }
        acc += m;
    }
    grid.hi(grid.len() - 1)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn projection_keeps_number_and_mass() {
        let g = Grid::geometric(1e-6, 60.0, 2f64.powf(0.25)).unwrap();
        let n = Initial::Exp.project(&g);
        let (m0, m1) = g.moments01(&n);
        // Lost number: below the first pivot mass is kept, not number (~x0/2 = 5e-7).
        assert!((m0 - 1.0).abs() < 2e-6, "m0 {m0}");
        assert!((m1 - 1.0).abs() < 1e-13, "m1 {m1}");
        let d = Initial::Delta { x: 0.3 }.project(&g);
        let (m0, m1) = g.moments01(&d);
        assert!((m0 - 1.0).abs() < 1e-14 && (m1 - 0.3).abs() < 1e-14);
        let ln = Initial::Lognormal {
            d50_um: 10.0,
            sigma: 0.5,
        };
        let (lo, hi) = ln.support();
        let g = Grid::geometric(lo, hi, 2f64.powf(0.125)).unwrap();
        let n = ln.project(&g);
        let (_, m1) = g.moments01(&n);
        // Unit total volume to the erfc round-off.
        assert!((m1 - 1.0).abs() < 1e-12, "{m1}");
        let d50 = diameter_um_of_volume(quantile(&g, &n, 0.5));
        // Median on a 2^(1/8) grid in volume (2^(1/24) in d, 3 %): within 1 %.
        assert!((d50 / 10.0 - 1.0).abs() < 1e-2, "d50 {d50}");
    }

    #[test]
    fn csv_by_header_with_comments_is_read_and_normalised() {
        let dir = std::env::temp_dir().join(format!("comminute-psd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let p = dir.join("feed.csv");
        // Sums to 0.9995: within the 1e-3 allowance, rescaled to 1. The columns are found by
        // the header's names, in either order.
        std::fs::write(
            &p,
            "# sieve analysis\nmass_fraction,size_um\n0.4995,10\n\n0.5 ,20\n",
        )
        .unwrap();
        let Initial::Points { points, .. } = read_csv(&p).unwrap() else {
            panic!("not points")
        };
        assert_eq!(points.len(), 2);
        assert!((points[0].1 + points[1].1 - 1.0).abs() < 1e-15);
        assert!((points[1].0 - volume_of_diameter_um(20.0)).abs() < 1e-30);
        // A bare path works as well as csv:PATH.
        assert!(matches!(
            Initial::parse(p.to_str().unwrap()),
            Ok(Initial::Points { .. })
        ));
        // Without a header the columns cannot be told apart: refused, naming the line.
        std::fs::write(&p, "10,0.5\n20,0.5\n").unwrap();
        let e = read_csv(&p).unwrap_err().to_string();
        assert!(e.contains("line 1") && e.contains("size_um"), "{e}");
        let _ = std::fs::remove_dir_all(&dir);
    }

    #[test]
    fn unit_conversion_round_trips() {
        let v = volume_of_diameter_um(2.0);
        assert!((v - std::f64::consts::PI / 6.0 * 8e-18).abs() < 1e-30);
        assert!((diameter_um_of_volume(v) - 2.0).abs() < 1e-12);
    }
}
