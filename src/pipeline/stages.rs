//! The stages of `comminute run`: tables -> mill -> rates -> pbe (the report is in
//! [`super::report`]). Each reads only its inputs and the outputs of the stages before it, and
//! writes its outputs into its own directory of the run directory (see [`super::cache`]).

use super::cache::{self, KeyBuilder, StageOutcome};
use super::context::Ctx;
use super::scene::Scene;
use crate::error::{Error, Result};
use crate::pbe::{self, psd, Grid, Initial, Scheme, Settings};
use serde::Serialize;
use std::fmt::Write as _;
use std::fs;
use std::path::Path;

/// The initial PSD of the scene.
pub fn initial(scene: &Scene) -> Result<Initial> {
    let p = &scene.file.product;
    match (&p.x50_um, &p.sigma_ln, &p.psd_csv) {
        (Some(x50), Some(s), _) => Ok(Initial::Lognormal {
            d50_um: x50.value,
            sigma: s.value,
        }),
        (_, _, Some(csv)) => psd::read_csv(&scene.resolve(csv.get_ref())),
        _ => Err(Error::Internal("scene PSD not checked".into())),
    }
}

/// The PBE grid of the scene: from `d_min_um` (default: the finest size of the start / 100 in
/// diameter) up to the coarsest size of the start.
pub fn grid(scene: &Scene, initial: &Initial) -> Result<Grid> {
    let (lo, hi) = initial.support();
    let x_min = match &scene.file.pbe.d_min_um {
        Some(d) => psd::volume_of_diameter_um(d.value),
        None => lo * 1e-6,
    };
    Grid::geometric(x_min, hi, scene.file.pbe.grid_ratio.value)
}

/// The PBE grid of a scene whose rates come from the strain-indexed (compression) tables: the
/// smallest pivot is exactly one primary (the grinding limit) and the ratio is the scene's
/// rounded down so that a whole number of ratios spans primary to coarsest size. Other scenes
/// get [`grid`].
pub fn grid_for(scene: &Scene, initial: &Initial, tables: Option<&StageOutcome>) -> Result<Grid> {
    let primary = match tables {
        Some(t)
            if scene.file.rates.analytic_rate.is_none() && scene.file.pbe.d_min_um.is_none() =>
        {
            super::wiring::primary_volume_m3(&t.dir)?
        }
        _ => None,
    };
    let Some(v_p) = primary else {
        return grid(scene, initial);
    };
    let (_, hi) = initial.support();
    let r0 = scene.file.pbe.grid_ratio.value;
    if hi <= v_p {
        return Err(Error::input(format!(
            "{}: the coarsest size of the start ({:.4} um) is not above one primary",
            scene.origin,
            psd::diameter_um_of_volume(hi)
        )));
    }
    let m = ((hi / v_p).ln() / r0.ln()).ceil().max(1.0);
    let r = (hi / v_p).powf(1.0 / m);
    Grid::geometric(v_p, hi, r)
}

/// The stage config that enters the key of the PBE-side stages (grid and start).
#[derive(Debug, Serialize)]
struct GridKey<'a> {
    grid_ratio: f64,
    d_min_um: Option<f64>,
    initial: String,
    psd_csv_hash: Option<String>,
    scheme: &'a str,
}

fn grid_key<'a>(scene: &'a Scene) -> Result<GridKey<'a>> {
    let p = &scene.file.product;
    let psd_csv_hash = match &p.psd_csv {
        Some(csv) => Some(cache::hash_file(&scene.resolve(csv.get_ref()))?),
        None => None,
    };
    Ok(GridKey {
        grid_ratio: scene.file.pbe.grid_ratio.value,
        d_min_um: scene.file.pbe.d_min_um.as_ref().map(|d| d.value),
        initial: format!(
            "{:?}/{:?}",
            p.x50_um.as_ref().map(|q| q.value),
            p.sigma_ln.as_ref().map(|q| q.value)
        ),
        psd_csv_hash,
        scheme: scene.file.pbe.scheme.get_ref(),
    })
}

/// The rates stage: the selection rate `S(x)` (1/s) at the pivots of the PBE grid, from the
/// tables and the mill's stress energy distribution, or from the scene's analytic kernel.
/// Writes `rates.csv` (`class,x_m3,d_um,rate_per_s`) and `rates.json` (where they came from).
pub fn rates(
    ctx: &Ctx,
    tables: Option<&StageOutcome>,
    mill: Option<&StageOutcome>,
) -> Result<StageOutcome> {
    let scene = ctx.scene;
    let initial = initial(scene)?;
    let grid = grid_for(scene, &initial, tables)?;
    let mut key = KeyBuilder::new("rates");
    key.json("grid", &grid_key(scene)?)?;
    key.json("rates", &scene.file.rates)?;
    if let Some(m) = &scene.file.material {
        key.json("young_modulus_pa", &m.young_modulus_pa.value)?;
        key.json(
            "conditions",
            &serde_json::json!({
                "df": m.df.as_ref().map(|q| q.value),
                "bond_strength_pa": m.bond_strength_pa.as_ref().map(|q| q.value),
                "media_young_modulus_pa": m.media_young_modulus_pa.as_ref().map(|q| q.value),
                "outside_tables": m.outside_tables.as_ref().map(|s| s.get_ref().clone()),
                "model": "strain-v1",
            }),
        )?;
    }
    // An analytic kernel does not depend on the tables or the mill.
    if scene.file.rates.analytic_rate.is_none() {
        for (label, up) in [("tables", tables), ("mill", mill)] {
            if let Some(up) = up {
                key.part(label, up.record.output_hash.as_bytes());
            }
        }
    }
    let dir = ctx.stage_dir("rates");
    cache::run_stage(&dir, "rates", &key.finish(), ctx.force, |work| {
        let mut outside: Option<Vec<f64>> = None;
        let mut oblique: Option<Vec<f64>> = None;
        let mut sliding_change: Option<[f64; 2]> = None;
        let mut rate_warnings: Vec<String> = Vec::new();
        let (values, source): (Vec<f64>, String) = match &scene.file.rates.analytic_rate {
            Some(spec) => {
                let rate = pbe::kernels::parse_rate(spec.get_ref())?;
                let v = grid
                    .pivots()
                    .iter()
                    .map(|&x| pbe::SelectionRate::rate(&rate, x))
                    .collect();
                (v, format!("analytic {}", spec.get_ref()))
            }
            None => {
                let (Some(t), Some(m)) = (tables, mill) else {
                    return Err(Error::Internal(
                        "rates: tables and mill stages missing".into(),
                    ));
                };
                if reduced_models::Compression::present(&t.dir) {
                    let (sr, source, head_on, w) =
                        super::wiring::strain_rates(scene, &grid, &t.dir, &m.dir)?;
                    rate_warnings = w;
                    sliding_change = head_on.map(|h| {
                        sr.rate_per_s
                            .iter()
                            .zip(&h)
                            .filter(|(_, h)| **h > 0.0)
                            .map(|(s, h)| s / h - 1.0)
                            .fold([f64::INFINITY, f64::NEG_INFINITY], |[lo, hi], v| {
                                [lo.min(v), hi.max(v)]
                            })
                    });
                    super::wiring::write_strain_outputs(work, &grid, &sr)?;
                    outside = Some(sr.outside_per_s.clone());
                    oblique = Some(sr.oblique_per_s.clone());
                    (sr.rate_per_s, source)
                } else {
                    super::wiring::table_rates(scene, &grid, &t.dir, &m.dir)?
                }
            }
        };
        if let Some((i, v)) = values
            .iter()
            .enumerate()
            .find(|(_, v)| !(v.is_finite() && **v >= 0.0))
        {
            return Err(Error::input(format!(
                "rates: S = {v} 1/s at class {i} (d = {:.4} um) is not a finite rate >= 0 ({source})",
                psd::diameter_um_of_volume(grid.x(i))
            )));
        }
        let mut csv = String::from(
            "class,x_m3,d_um,rate_per_s,rate_outside_tables_per_s,rate_oblique_per_s\n",
        );
        for (i, s) in values.iter().enumerate() {
            let x = grid.x(i);
            let o = outside.as_ref().map(|o| o[i]).unwrap_or(0.0);
            let ob = oblique.as_ref().map(|o| o[i]).unwrap_or(0.0);
            let _ = writeln!(
                csv,
                "{i},{x:e},{:e},{s:e},{o:e},{ob:e}",
                psd::diameter_um_of_volume(x)
            );
        }
        write(work, "rates.csv", csv.as_bytes())?;
        let meta = serde_json::json!({
            "source": source,
            "classes": grid.len(),
            "grid_ratio": grid.ratio(),
            "sliding_rate_change": sliding_change,
            "warnings": rate_warnings,
        });
        write(work, "rates.json", meta.to_string().as_bytes())
    })
}

/// `sum_i x_i n_i part_i / sum_i x_i n_i rate_i` (0 when nothing breaks).
fn mass_weighted_share(grid: &pbe::Grid, n: &[f64], part: &[f64], rate: &[f64]) -> f64 {
    let (mut a, mut b) = (0.0, 0.0);
    for i in 0..grid.len() {
        let m = grid.x(i) * n[i];
        a += m * part[i];
        b += m * rate[i];
    }
    if b > 0.0 {
        a / b
    } else {
        0.0
    }
}

fn write(dir: &Path, name: &str, bytes: &[u8]) -> Result<()> {
    let p = dir.join(name);
    fs::write(&p, bytes).map_err(|e| Error::io(&p, e))
}

/// Reads the `rate_outside_tables_per_s` column of a rates stage (one value per class).
pub fn read_outside_rates(dir: &Path) -> Result<Vec<f64>> {
    read_rates_column(dir, 4, "rate_outside_tables_per_s")
}

/// Reads the `rate_oblique_per_s` column of a rates stage (one value per class).
pub fn read_oblique_rates(dir: &Path) -> Result<Vec<f64>> {
    read_rates_column(dir, 5, "rate_oblique_per_s")
}

fn read_rates_column(dir: &Path, col: usize, name: &str) -> Result<Vec<f64>> {
    let p = dir.join("rates.csv");
    let mut r =
        csv::Reader::from_path(&p).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        let v: f64 = rec
            .get(col)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input(format!("{}: bad {name}", p.display())))?;
        out.push(v);
    }
    Ok(out)
}

/// Reads the `rate_per_s` column of a rates stage (one value per class).
pub fn read_rates(dir: &Path) -> Result<Vec<f64>> {
    let p = dir.join("rates.csv");
    let mut r =
        csv::Reader::from_path(&p).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    let mut out = Vec::new();
    for rec in r.records() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        let v: f64 = rec
            .get(3)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| Error::input(format!("{}: bad rate_per_s", p.display())))?;
        out.push(v);
    }
    Ok(out)
}

/// One output time of the PBE stage.
#[derive(Debug, Clone, Serialize, serde::Deserialize)]
pub struct PsdRecord {
    /// Grinding time (s).
    pub t_s: f64,
    /// Mass quantiles of the diameter (um).
    pub d10_um: f64,
    /// Median diameter of the mass distribution (um).
    pub d50_um: f64,
    /// 90 % mass quantile (um).
    pub d90_um: f64,
    /// Relative change of the total mass since t = 0 (conservation check).
    pub mass_rel_change: f64,
    /// Share of the mass-weighted breakage rate `sum_i x_i n_i S_i` that came from outside the
    /// tables (1).
    #[serde(default)]
    pub rate_share_outside_tables: f64,
    /// Share of the mass-weighted breakage rate from contacts whose surfaces slide faster than
    /// they approach (1).
    #[serde(default)]
    pub rate_share_oblique: f64,
    /// Mass fraction in classes below one primary (1; absent when the rates know no primary).
    #[serde(default)]
    pub mass_below_primary: Option<f64>,
}

/// The PBE stage: PSD(t) from the rates stage's `S(x)` and the breakage function.
/// Writes `psd.csv` (PSD(t): q3, Q3 per class), `moments.csv` (d10/d50/d90 over time) and
/// `pbe.json` (records, integrator statistics).
pub fn pbe_stage(
    ctx: &Ctx,
    rates: &StageOutcome,
    tables: Option<&StageOutcome>,
) -> Result<StageOutcome> {
    let scene = ctx.scene;
    let initial = initial(scene)?;
    let grid = grid_for(scene, &initial, tables)?;
    let mut key = KeyBuilder::new("pbe");
    key.json("grid", &grid_key(scene)?)?;
    key.json("rates_section", &scene.file.rates)?;
    key.json("times", &scene.output_times_s)?;
    key.part("rates", rates.record.output_hash.as_bytes());
    if let Some(t) = tables {
        key.part("tables", t.record.output_hash.as_bytes());
    }
    let dir = ctx.stage_dir("pbe");
    cache::run_stage(&dir, "pbe", &key.finish(), ctx.force, |work| {
        let s = read_rates(&rates.dir)?;
        if s.len() != grid.len() {
            return Err(Error::Internal(format!(
                "pbe: {} rates for {} classes",
                s.len(),
                grid.len()
            )));
        }
        let pivots = grid.pivots().to_vec();
        // S at the pivots, as the rates stage wrote it; the matrix assembly asks only there.
        let rate = move |x: f64| {
            let i = pivots.partition_point(|&p| p < x).min(pivots.len() - 1);
            s[i]
        };
        let class_breakage = rates.dir.join("breakage.csv");
        let breakage: Box<dyn pbe::Breakage> = match &scene.file.rates.analytic_breakage {
            Some(b) => Box::new(pbe::kernels::parse_breakage(b.get_ref())?),
            None if class_breakage.is_file() => {
                super::wiring::read_class_breakage(&rates.dir, &grid)?
            }
            None => {
                let Some(t) = tables else {
                    return Err(Error::Internal("pbe: tables stage missing".into()));
                };
                super::wiring::table_breakage(scene, &t.dir)?
            }
        };
        let scheme = Scheme::parse(scene.file.pbe.scheme.get_ref())?;
        let n0 = initial.project(&grid);
        let run = pbe::simulate(
            &grid,
            &rate,
            breakage.as_ref(),
            scheme,
            &n0,
            &scene.output_times_s,
            Settings::default(),
        )?;
        let mass0 = grid.moments01(&n0).1;
        let outside = read_outside_rates(&rates.dir)?;
        let oblique = read_oblique_rates(&rates.dir)?;
        let s_in = read_rates(&rates.dir)?;
        let primary = super::wiring::primary_volume_m3_of_rates(&rates.dir)?;
        let times: Vec<f64> = std::iter::once(0.0)
            .chain(scene.output_times_s.iter().copied())
            .collect();
        let states: Vec<&Vec<f64>> = std::iter::once(&n0).chain(&run.states).collect();
        let records: Vec<PsdRecord> = times
            .iter()
            .zip(&states)
            .map(|(&t, n)| {
                let d = |q| psd::diameter_um_of_volume(psd::quantile(&grid, n, q));
                PsdRecord {
                    t_s: t,
                    d10_um: d(0.1),
                    d50_um: d(0.5),
                    d90_um: d(0.9),
                    mass_rel_change: grid.moments01(n).1 / mass0 - 1.0,
                    rate_share_outside_tables: mass_weighted_share(&grid, n, &outside, &s_in),
                    rate_share_oblique: mass_weighted_share(&grid, n, &oblique, &s_in),
                    mass_below_primary: primary.map(|v_p| {
                        let total = grid.moments01(n).1;
                        (0..grid.len())
                            .filter(|&i| grid.x(i) < v_p * (1.0 - 1e-9))
                            .map(|i| grid.x(i) * n[i])
                            .sum::<f64>()
                            / total
                            + 0.0 // an empty f64 sum is -0
                    }),
                }
            })
            .collect();
        let mut psd_csv = String::from("t_s,class,d_um,mass_fraction,Q3,q3_per_ln_d\n");
        let mut cum = vec![0.0; grid.len()];
        for (t, n) in times.iter().zip(&states) {
            psd::cumulative_mass(&grid, n, &mut cum);
            let total = grid.moments01(n).1;
            for i in 0..grid.len() {
                let mf = grid.x(i) * n[i] / total;
                // Density per ln d: ln x = 3 ln d, so per ln d is 3 x per ln x.
                let q3 = 3.0 * mf / (grid.hi(i) / grid.lo_log(i)).ln();
                let _ = writeln!(
                    psd_csv,
                    "{t},{i},{:e},{mf:e},{:e},{q3:e}",
                    psd::diameter_um_of_volume(grid.x(i)),
                    cum[i]
                );
            }
        }
        write(work, "psd.csv", psd_csv.as_bytes())?;
        let mut m = String::from("t_s,d10_um,d50_um,d90_um,mass_rel_change\n");
        for r in &records {
            let _ = writeln!(
                m,
                "{},{:e},{:e},{:e},{:e}",
                r.t_s, r.d10_um, r.d50_um, r.d90_um, r.mass_rel_change
            );
        }
        write(work, "moments.csv", m.as_bytes())?;
        let meta = serde_json::json!({
            "classes": grid.len(),
            "grid_ratio": grid.ratio(),
            "scheme": scheme,
            "initial": initial.label(),
            "stats": run.stats,
            "records": records,
        });
        write(work, "pbe.json", meta.to_string().as_bytes())
    })
}

/// Reads the records of a PBE stage.
pub fn read_pbe_records(dir: &Path) -> Result<Vec<PsdRecord>> {
    let p = dir.join("pbe.json");
    let text = fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
    serde_json::from_value(v["records"].clone())
        .map_err(|e| Error::input(format!("{}: records: {e}", p.display())))
}
