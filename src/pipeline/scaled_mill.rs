//! The default scene on a mill scaled to another bead size or tip speed, for process studies
//! (Kwade's trends: x50 at a fixed specific energy against bead size and tip speed).
//!
//! A mill of beads of diameter `d` is the default mill (beads `d0`) with every length multiplied
//! by `g = (d/d0) s` (`s` an extra chamber scale, 1 for the geometrically similar mill with the
//! same number of beads; `s = 2` has 8 times the beads), or by `g = s` for a fixed chamber (one
//! mill for every bead size, `(d0/d)^3 s^3` times the beads): chamber, shaft, disc, disc
//! positions and the neighbour skin. The filling ratio, porosity, bead density, moduli, fluid and tip speed
//! stay. The time step follows the Hertz contact time at the collision velocity
//! (`t_c ~ d v^-1/5` at a fixed modulus and density): `dt = dt0 (d/d0) (v0/v)^(1/5)`; spin-up and
//! measuring time keep the number of stirrer turns (`t = t0 g v0/v`), so every mill makes the
//! same number of steps and each bead about the same number of collisions.
//!
//! [`run_case`] runs the whole chain (`pipeline::run`) on such a mill and reads x50 at given
//! specific energies `E_m = P t / m_P` from the PBE's output times (log-linear interpolation
//! in `E_m`).

use super::{RunOptions, Scene, X50Line};
use crate::error::{Error, Result};
use crate::output::Output;
use std::path::{Path, PathBuf};

/// One mill of a study.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StudyCase {
    /// Bead diameter (m).
    pub bead_diameter_m: f64,
    /// Stirrer tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Extra linear scale of the chamber over the geometrically similar one (1), or, with
    /// `fixed_chamber`, over the default chamber whatever the bead size.
    pub chamber_scale: f64,
    /// The chamber does not follow the bead size (`g = s`): one mill, different beads.
    pub fixed_chamber: bool,
    /// Bead-bed seed.
    pub seed: i64,
}

/// What a case gave.
#[derive(Debug, Clone, serde::Serialize)]
pub struct StudyResult {
    /// The case's bead diameter (m).
    pub bead_diameter_m: f64,
    /// Tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Extra chamber scale (1).
    pub chamber_scale: f64,
    /// Whether the chamber was fixed.
    pub fixed_chamber: bool,
    /// Bead-bed seed.
    pub seed: i64,
    /// Chamber diameter (m).
    pub chamber_diameter_m: f64,
    /// Beads in the mill.
    pub n_beads: f64,
    /// Stirrer power (W).
    pub power_w: f64,
    /// Product solids in the mill (kg).
    pub product_mass_kg: f64,
    /// Median bead-bead normal onset stress energy (J).
    pub se_median_j: f64,
    /// 10 % and 90 % quantiles of it (J).
    pub se_p10_j: f64,
    /// 90 % quantile (J).
    pub se_p90_j: f64,
    /// Bead-bead contacts per bead and second (1/s).
    pub contacts_per_bead_per_s: f64,
    /// Bead-wall (chamber + stirrer) contacts per bead-bead contact (1).
    pub wall_contacts_per_bead_contact: f64,
    /// Share of the mass-weighted breakage rate from outside the tables (1).
    pub rate_share_outside_tables: f64,
    /// Share of the breakage rate (at the start) from offsets where the beads' energy, not
    /// their gap, set the strain (1).
    pub energy_limited_share_of_rate: f64,
    /// Mean `<P_B>` of the contacts, weighted by their part of the rate (1).
    pub p_b_rate_weighted: f64,
    /// x50 at the start (um).
    pub x50_start_um: f64,
    /// `(E_m kJ/kg, x50 um)` at the requested energies (NaN where the run did not reach it).
    pub x50_at_energy_um: Vec<(f64, f64)>,
    /// The run's whole curve `(E_m kJ/kg, x50 um)`.
    pub curve: Vec<(f64, f64)>,
}

fn get_f64(t: &toml::Table, path: &[&str]) -> Result<f64> {
    let mut cur = t;
    for k in &path[..path.len() - 1] {
        cur = cur
            .get(*k)
            .and_then(|v| v.as_table())
            .ok_or_else(|| Error::input(format!("mill scene: no table [{k}]")))?;
    }
    let key = path[path.len() - 1];
    cur.get(key)
        .and_then(|v| v.as_float().or_else(|| v.as_integer().map(|i| i as f64)))
        .ok_or_else(|| Error::input(format!("mill scene: no number {}", path.join("."))))
}

/// Sets `path` in `t` to `v`, creating tables on the way.
pub fn set(t: &mut toml::Table, path: &[&str], v: toml::Value) {
    let mut cur = t;
    for k in &path[..path.len() - 1] {
        cur = cur
            .entry(k.to_string())
            .or_insert_with(|| toml::Value::Table(toml::Table::new()))
            .as_table_mut()
            .expect("a table");
    }
    cur.insert(path[path.len() - 1].to_string(), v);
}

/// The mill scene `base` (with analytic geometry) scaled to `case` (module documentation).
pub fn scaled_mill(base: &toml::Table, case: &StudyCase) -> Result<toml::Table> {
    let d0 = get_f64(base, &["beads", "diameter_m"])?;
    let v0 = get_f64(base, &["stirrer", "tip_speed_m_s"])?;
    let (d, v, s) = (case.bead_diameter_m, case.tip_speed_m_s, case.chamber_scale);
    if !(d > 0.0 && v > 0.0 && s > 0.0) {
        return Err(Error::input(format!(
            "scaled mill: bead diameter {d} m, tip speed {v} m/s, scale {s}: need positive numbers"
        )));
    }
    let g = if case.fixed_chamber { s } else { d / d0 * s };
    let mut m = base.clone();
    for key in [
        "chamber_diameter_m",
        "chamber_length_m",
        "shaft_diameter_m",
        "disc_diameter_m",
        "disc_thickness_m",
    ] {
        let x = get_f64(base, &["geometry", "analytic", key])?;
        set(&mut m, &["geometry", "analytic", key], (x * g).into());
    }
    let z = base
        .get("geometry")
        .and_then(|g| g.get("analytic"))
        .and_then(|a| a.get("disc_z_m"))
        .and_then(|z| z.as_array())
        .ok_or_else(|| Error::input("mill scene: no geometry.analytic.disc_z_m"))?;
    let z: Vec<toml::Value> = z
        .iter()
        .map(|v| {
            v.as_float()
                .map(|x| (x * g).into())
                .ok_or_else(|| Error::input("mill scene: disc_z_m holds a non-number"))
        })
        .collect::<Result<_>>()?;
    set(
        &mut m,
        &["geometry", "analytic", "disc_z_m"],
        toml::Value::Array(z),
    );
    let skin = get_f64(base, &["skin_m"])?;
    set(&mut m, &["skin_m"], (skin * g).into());
    let dt = get_f64(base, &["time", "dt_s"])?;
    set(
        &mut m,
        &["time", "dt_s"],
        (dt * d / d0 * (v0 / v).powf(0.2)).into(),
    );
    for key in ["spinup_s", "measure_s"] {
        let t = get_f64(base, &["time", key])?;
        set(&mut m, &["time", key], (t * g * v0 / v).into());
    }
    set(&mut m, &["beads", "diameter_m"], d.into());
    set(&mut m, &["beads", "seed"], case.seed.into());
    set(&mut m, &["stirrer", "tip_speed_m_s"], v.into());
    Ok(m)
}

/// x50 (um) at specific energy `e_kj_kg`, log-linear in `E_m` between the output times around
/// it (the start counts as `E_m = 0` only for `e_kj_kg = 0`); `None` beyond the last output.
pub fn x50_at_energy(lines: &[X50Line], e_kj_kg: f64) -> Option<f64> {
    if e_kj_kg <= 0.0 {
        return lines.first().map(|l| l.x50_um);
    }
    let pts: Vec<(f64, f64)> = lines
        .iter()
        .filter_map(|l| l.specific_energy_kj_kg.map(|e| (e, l.x50_um)))
        .filter(|(e, _)| *e > 0.0)
        .collect();
    pts.windows(2).find_map(|w| {
        let ((e0, a), (e1, b)) = (w[0], w[1]);
        (e0 <= e_kj_kg && e_kj_kg <= e1).then(|| {
            let f = (e_kj_kg.ln() - e0.ln()) / (e1.ln() - e0.ln());
            a + f * (b - a)
        })
    })
}

/// Where the tables of a study come from, when not the default scene's.
#[derive(Debug, Clone)]
pub struct TablesOverride {
    /// The tables directory.
    pub tables: PathBuf,
    /// Its config.
    pub tables_config: PathBuf,
}

/// Runs the default run scene (`run_toml`, relative paths against `base_dir`) on the mill
/// `mill_toml` scaled to `case` in `out_dir`, and reads x50 at `energies_kj_kg`. A first pass
/// of one second of grinding gives the specific power `P/m_P`; the second grinds to 1.05 times
/// the largest energy with `outputs` output times log-spaced over six decades up to there (the
/// mill stage of the first pass is reused), so the share of the rate from outside the tables is
/// that of the energies studied.
#[allow(clippy::too_many_arguments)]
pub fn run_case(
    run_toml: &str,
    mill_toml: &str,
    base_dir: &Path,
    case: &StudyCase,
    outputs: usize,
    energies_kj_kg: &[f64],
    out_dir: &Path,
    tables: Option<&TablesOverride>,
) -> Result<StudyResult> {
    run_pass(run_toml, mill_toml, base_dir, case, 1.0, 2, out_dir, tables)?;
    let summary = crate::io::read_json(&out_dir.join("summary.json"))?;
    let specific_power = summary["stirrer_power_w"].as_f64().unwrap_or(f64::NAN)
        / summary["product_mass_kg"].as_f64().unwrap_or(f64::NAN);
    let e_max = energies_kj_kg.iter().copied().fold(0.0, f64::max);
    let time_s = 1.05 * e_max * 1e3 / specific_power;
    if !(time_s.is_finite() && time_s > 0.0) {
        return Err(Error::input(format!(
            "{}: no specific power ({specific_power} W/kg) to reach {e_max} kJ/kg",
            out_dir.display()
        )));
    }
    let s = run_pass(
        run_toml, mill_toml, base_dir, case, time_s, outputs, out_dir, tables,
    )?;
    collect(mill_toml, case, energies_kj_kg, out_dir, &s)
}

#[allow(clippy::too_many_arguments)]
fn run_pass(
    run_toml: &str,
    mill_toml: &str,
    base_dir: &Path,
    case: &StudyCase,
    time_s: f64,
    outputs: usize,
    out_dir: &Path,
    tables: Option<&TablesOverride>,
) -> Result<super::RunSummary> {
    let parse = |s: &str, what: &str| -> Result<toml::Table> {
        toml::from_str(s).map_err(|e| Error::input(format!("{what}: {e}")))
    };
    let mill = scaled_mill(&parse(mill_toml, "mill scene")?, case)?;
    let mut run = parse(run_toml, "run scene")?;
    let mut section = toml::Table::new();
    section.insert("scene".into(), toml::Value::Table(mill));
    run.insert("mill".into(), toml::Value::Table(section));
    // A study reports the share from outside the tables of every case instead of stopping.
    set(&mut run, &["material", "outside_tables"], "clamp".into());
    if let Some(t) = tables {
        set(
            &mut run,
            &["material", "tables"],
            t.tables.display().to_string().into(),
        );
        set(
            &mut run,
            &["material", "tables_config"],
            t.tables_config.display().to_string().into(),
        );
    }
    let n = outputs.max(2);
    let times: Vec<f64> = (0..n)
        .map(|k| time_s * 1e-6 * 1e6f64.powf(k as f64 / (n - 1) as f64))
        .collect();
    set(&mut run, &["grinding", "time_s"], time_s.into());
    set(
        &mut run,
        &["grinding", "output_times_s"],
        toml::Value::Array(times.iter().map(|&t| t.into()).collect()),
    );
    let text = toml::to_string(&run).map_err(|e| Error::Internal(e.to_string()))?;
    let label = format!(
        "bead {} m, tip {} m/s, scale {}, seed {}",
        case.bead_diameter_m, case.tip_speed_m_s, case.chamber_scale, case.seed
    );
    let scene = Scene::from_toml_str(&text, &format!("<{label}>"), base_dir)?;
    super::run(
        &scene,
        &RunOptions {
            out_dir: out_dir.to_path_buf(),
            force: false,
            build_tables: false,
        },
        Output {
            json: false,
            quiet: true,
            yes: false,
        },
    )
}

/// The rate-weighted means of the energy-limited share and of `<P_B>` over `terms.csv`.
fn term_means(path: &Path) -> Result<(f64, f64)> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    let h = r
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?
        .clone();
    let col = |n: &str| {
        h.iter()
            .position(|x| x == n)
            .ok_or_else(|| Error::input(format!("{}: no column {n}", path.display())))
    };
    let (cr, ce, cp) = (
        col("rate_per_s")?,
        col("energy_limited_share")?,
        col("p_b")?,
    );
    let (mut w, mut e, mut p) = (0.0, 0.0, 0.0);
    for rec in r.records() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
        let num = |c: usize| {
            rec.get(c)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .unwrap_or(f64::NAN)
        };
        let rate = num(cr);
        w += rate;
        e += rate * num(ce);
        p += rate * num(cp);
    }
    Ok((e / w, p / w))
}

fn collect(
    mill_toml: &str,
    case: &StudyCase,
    energies_kj_kg: &[f64],
    out_dir: &Path,
    s: &super::RunSummary,
) -> Result<StudyResult> {
    let parse = |s: &str, what: &str| -> Result<toml::Table> {
        toml::from_str(s).map_err(|e| Error::input(format!("{what}: {e}")))
    };
    let summary = crate::io::read_json(&out_dir.join("summary.json"))?;
    let mill = &summary["mill"];
    let num = |v: &serde_json::Value, what: &str| {
        v.as_f64()
            .ok_or_else(|| Error::input(format!("{}: no {what}", out_dir.display())))
    };
    let n_beads = num(&mill["n_beads"], "mill.n_beads")?;
    let bb = num(&mill["collisions_per_s"], "mill.collisions_per_s")?;
    let walls: f64 = mill["wall_collisions_per_s"]
        .as_array()
        .map(|a| a.iter().filter_map(|v| v.as_f64()).sum())
        .unwrap_or(f64::NAN);
    let scaled = scaled_mill(&parse(mill_toml, "mill scene")?, case)?;
    let chamber_d = get_f64(&scaled, &["geometry", "analytic", "chamber_diameter_m"])?;
    let (energy_limited, p_b) = term_means(&out_dir.join("stages/rates/terms.csv"))?;
    Ok(StudyResult {
        bead_diameter_m: case.bead_diameter_m,
        tip_speed_m_s: case.tip_speed_m_s,
        chamber_scale: case.chamber_scale,
        fixed_chamber: case.fixed_chamber,
        seed: case.seed,
        chamber_diameter_m: chamber_d,
        n_beads,
        power_w: num(&summary["stirrer_power_w"], "stirrer_power_w")?,
        product_mass_kg: num(&summary["product_mass_kg"], "product_mass_kg")?,
        se_median_j: num(&mill["stress_energy"]["median_j"], "stress_energy.median_j")?,
        se_p10_j: num(&mill["stress_energy"]["p10_j"], "stress_energy.p10_j")?,
        se_p90_j: num(&mill["stress_energy"]["p90_j"], "stress_energy.p90_j")?,
        contacts_per_bead_per_s: bb / n_beads,
        wall_contacts_per_bead_contact: walls / bb,
        rate_share_outside_tables: s.rate_share_outside_tables,
        energy_limited_share_of_rate: energy_limited,
        p_b_rate_weighted: p_b,
        x50_start_um: s.x50_um.first().map(|l| l.x50_um).unwrap_or(f64::NAN),
        x50_at_energy_um: energies_kj_kg
            .iter()
            .map(|&e| (e, x50_at_energy(&s.x50_um, e).unwrap_or(f64::NAN)))
            .collect(),
        curve: s
            .x50_um
            .iter()
            .filter_map(|l| l.specific_energy_kj_kg.map(|e| (e, l.x50_um)))
            .collect(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    const MILL: &str = r#"
skin_m = 0.001
[time]
dt_s = 5e-6
spinup_s = 0.05
measure_s = 0.05
[stirrer]
tip_speed_m_s = 6.0
[geometry.analytic]
chamber_diameter_m = 0.05
chamber_length_m = 0.03
shaft_diameter_m = 0.012
disc_diameter_m = 0.04
disc_thickness_m = 0.004
disc_z_m = [0.015]
[beads]
filling_ratio = 0.7
diameter_m = 0.003
seed = 1
"#;

    fn num(t: &toml::Table, path: &[&str]) -> f64 {
        get_f64(t, path).unwrap()
    }

    /// Lengths follow the bead diameter times the chamber scale, the time step the Hertz time
    /// `d v^-1/5`, the spin-up and measuring times keep the stirrer turns `t v / (g D)`.
    #[test]
    fn the_scaled_mill_is_similar_to_the_default_one() {
        let base: toml::Table = toml::from_str(MILL).unwrap();
        let case = StudyCase {
            bead_diameter_m: 0.3e-3,
            tip_speed_m_s: 8.0,
            chamber_scale: 2.0,
            fixed_chamber: false,
            seed: 7,
        };
        let m = scaled_mill(&base, &case).unwrap();
        let g = 0.3e-3 / 3e-3 * 2.0;
        let rel = |a: f64, b: f64| (a / b - 1.0).abs();
        // 1e-14: a few roundings of a product of three factors.
        for key in [
            "chamber_diameter_m",
            "chamber_length_m",
            "shaft_diameter_m",
            "disc_diameter_m",
            "disc_thickness_m",
        ] {
            let p = ["geometry", "analytic", key];
            assert!(rel(num(&m, &p), num(&base, &p) * g) < 1e-14, "{key}");
        }
        let z = m["geometry"]["analytic"]["disc_z_m"].as_array().unwrap()[0]
            .as_float()
            .unwrap();
        assert!(rel(z, 0.015 * g) < 1e-14);
        assert!(rel(num(&m, &["skin_m"]), 0.001 * g) < 1e-14);
        assert!(
            rel(
                num(&m, &["time", "dt_s"]),
                5e-6 * 0.1 * (6.0f64 / 8.0).powf(0.2)
            ) < 1e-14
        );
        // Stirrer turns over the run: omega t = v t / (D/2), the same as the default mill's.
        let turns = |t: &toml::Table| {
            num(t, &["time", "spinup_s"]) * num(t, &["stirrer", "tip_speed_m_s"])
                / num(t, &["geometry", "analytic", "disc_diameter_m"])
        };
        assert!(rel(turns(&m), turns(&base)) < 1e-14);
        assert_eq!(num(&m, &["beads", "diameter_m"]), 0.3e-3);
        assert_eq!(m["beads"]["seed"].as_integer(), Some(7));
        // A fixed chamber: the lengths follow the chamber scale alone.
        let f = scaled_mill(
            &base,
            &StudyCase {
                fixed_chamber: true,
                ..case
            },
        )
        .unwrap();
        let p = ["geometry", "analytic", "chamber_diameter_m"];
        assert!(rel(num(&f, &p), 0.05 * 2.0) < 1e-14);
        assert!(rel(num(&f, &["time", "dt_s"]), num(&m, &["time", "dt_s"])) < 1e-14);
        assert!(scaled_mill(
            &base,
            &StudyCase {
                bead_diameter_m: -1.0,
                ..case
            }
        )
        .is_err());
    }

    #[test]
    fn x50_at_an_energy_interpolates_in_log_energy() {
        let line = |t: f64, e: Option<f64>, x: f64| X50Line {
            t_s: t,
            x50_um: x,
            x10_um: x,
            x90_um: x,
            specific_energy_kj_kg: e,
        };
        let lines = [
            line(0.0, Some(0.0), 3.0),
            line(1.0, Some(10.0), 2.0),
            line(10.0, Some(1000.0), 1.0),
        ];
        assert_eq!(x50_at_energy(&lines, 0.0), Some(3.0));
        assert_eq!(x50_at_energy(&lines, 10.0), Some(2.0));
        // 100 kJ/kg is half-way between 10 and 1000 in log E: 1e-15 for the logarithms.
        assert!((x50_at_energy(&lines, 100.0).unwrap() - 1.5).abs() < 1e-15);
        assert_eq!(x50_at_energy(&lines, 2000.0), None);
    }
}
