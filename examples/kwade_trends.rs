//! Kwade's classic trends from the whole chain: x50 at fixed specific energies against bead size
//! (the stress-energy optimum, where one exists) and against tip speed, each case a full
//! `comminute run` of the default scene on a scaled mill (`comminute::pipeline::scaled_mill`).
//!
//! - `bead size, fixed mill`: one mill (the default one at half its lengths, a 25 mm chamber)
//!   with beads of 0.5-2.0 mm at the same filling ratio (1 500 to 95 000 beads);
//! - `bead size, similar mills`: beads of 0.2-3.2 mm, every length of the mill in proportion to
//!   the bead diameter (about 1 500 beads in each);
//! - `chamber scale`: whether the similar mills stand for one mill: 0.8 mm beads in the similar
//!   mill and in one twice as large (eight times the beads);
//! - `tip speed`: 4, 6, 8 m/s in the default mill (3 mm beads) and in the fixed mill (1 mm).
//!
//! ```sh
//! cargo run --release --example kwade_trends -- [--out out/kwade_trends] [--energy-kj-kg 3000]
//!     [--beads-mm 0.2,0.3,...] [--fixed-beads-mm 0.5,0.7,...] (an empty list: none)
//!     [--studies bead,tip,scale] [--bead-tip-speed 6 (m/s, of the bead-size studies)]
//!     [--seed 1 (of the bead beds)]
//!     [--scene FILE (a run scene; default: the embedded one)]
//!     [--tables DIR --tables-config FILE]
//! ```
//!
//! Writes `kwade_trends.csv` (one row per case: mill, stress energies, power, product mass,
//! share of the rate from outside the tables, the rate-weighted `<P_B>` and energy-limited
//! share, x50 at each specific energy), `x50_vs_bead_diameter_*.svg`,
//! `x50_vs_energy_tip_speed_*.svg` and `kwade_trends.json`, and prints the tables. The bead sizes
//! lie in the capture table (beads 0.2-3.2 mm; a bead against a wall is looked up as a pair of
//! beads twice its diameter, up to the table's 6.4 mm).

use comminute::pipeline::scaled_mill::{run_case, StudyCase, StudyResult, TablesOverride};
use comminute::pipeline::{self};
use comminute::plot::{line_plot_svg, Curve, PlotSpec, Scale};
use std::fmt::Write as _;
use std::path::PathBuf;

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(i32::from(e.exit_code()));
    }
}

/// The studies.
const FIXED: &str = "bead size, fixed mill";
const SIMILAR: &str = "bead size, similar mills";
const TIP_DEFAULT: &str = "tip speed, default mill";
const TIP_FIXED: &str = "tip speed, fixed mill";
const SCALE: &str = "chamber scale";
/// The fixed mill: the default mill's lengths times this (a 25 mm chamber).
const FIXED_SCALE: f64 = 0.5;

/// Specific energies (kJ/kg) at which x50 is read.
const ENERGIES_KJ_KG: [f64; 6] = [100.0, 300.0, 1000.0, 3000.0, 10000.0, 30000.0];

fn real_main() -> comminute::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let out_root = PathBuf::from(arg("--out").unwrap_or_else(|| "out/kwade_trends".into()));
    // A number option, or its default.
    let number = |name: &str, default: f64| -> comminute::Result<f64> {
        arg(name).map_or(Ok(default), |s| {
            s.parse()
                .map_err(|_| comminute::Error::input(format!("{name} {s}")))
        })
    };
    let e_star = number("--energy-kj-kg", 3000.0)?;
    // The run scene (the embedded default one, or --scene FILE) and the mill it names.
    let (run_text, base_dir) = match arg("--scene") {
        None => (
            pipeline::scene::DEFAULT_SCENE_TOML.to_string(),
            pipeline::scene::default_scene_dir(),
        ),
        Some(f) => {
            let p = PathBuf::from(&f);
            let text = std::fs::read_to_string(&p).map_err(|e| comminute::Error::io(&p, e))?;
            let dir = p
                .parent()
                .map(|d| d.to_path_buf())
                .unwrap_or_else(|| PathBuf::from("."));
            (text, dir)
        }
    };
    let mill_file = toml::from_str::<toml::Table>(&run_text)
        .ok()
        .and_then(|t| {
            t.get("mill")?
                .get("file")?
                .as_str()
                .map(std::string::ToString::to_string)
        })
        .unwrap_or_else(|| "default_mill.toml".into());
    let mill_path = base_dir.join(mill_file);
    let mill_text =
        std::fs::read_to_string(&mill_path).map_err(|e| comminute::Error::io(&mill_path, e))?;
    let mut energies = ENERGIES_KJ_KG.to_vec();
    if !energies.contains(&e_star) {
        energies.push(e_star);
        energies.sort_by(f64::total_cmp);
    }
    let list = |name: &str, default: &[f64]| -> comminute::Result<Vec<f64>> {
        match arg(name) {
            None => Ok(default.to_vec()),
            Some(s) if s.trim().is_empty() => Ok(Vec::new()),
            Some(s) => s
                .split(',')
                .map(|x| {
                    x.trim()
                        .parse()
                        .map_err(|_| comminute::Error::input(format!("{name} {s}")))
                })
                .collect(),
        }
    };
    let beads_mm = list("--beads-mm", &[0.2, 0.3, 0.4, 0.6, 0.8, 1.2, 1.6, 2.4, 3.2])?;
    let studies = arg("--studies").unwrap_or_else(|| "bead,tip,scale".into());
    let tables = match (arg("--tables"), arg("--tables-config")) {
        (Some(t), Some(c)) => Some(TablesOverride {
            tables: t.into(),
            tables_config: c.into(),
        }),
        (None, None) => None,
        _ => {
            return Err(comminute::Error::input(
                "--tables and --tables-config go together",
            ))
        }
    };
    let fixed_mm = list("--fixed-beads-mm", &[0.5, 0.7, 1.0, 1.4, 2.0])?;
    let bead_tip = number("--bead-tip-speed", 6.0)?;
    let seed = number("--seed", 1.0)? as i64;
    let case = |d_mm: f64, v: f64, scale: f64, fixed: bool| StudyCase {
        bead_diameter_m: d_mm * 1e-3,
        tip_speed_m_s: v,
        chamber_scale: scale,
        fixed_chamber: fixed,
        seed,
    };
    let mut cases: Vec<(&str, StudyCase)> = Vec::new();
    if studies.contains("bead") {
        for &d in &fixed_mm {
            cases.push((FIXED, case(d, bead_tip, FIXED_SCALE, true)));
        }
        for &d in &beads_mm {
            cases.push((SIMILAR, case(d, bead_tip, 1.0, false)));
        }
    }
    if studies.contains("tip") {
        for v in [4.0, 6.0, 8.0] {
            cases.push((TIP_DEFAULT, case(3.0, v, 1.0, true)));
        }
        for v in [4.0, 6.0, 8.0] {
            cases.push((TIP_FIXED, case(1.0, v, FIXED_SCALE, true)));
        }
    }
    if studies.contains("scale") {
        cases.push((SCALE, case(0.8, 6.0, 2.0, false)));
    }
    let mut results: Vec<(&str, StudyResult)> = Vec::new();
    for (study, c) in &cases {
        let label = format!(
            "d{:.2}mm_v{}_s{}{}_seed{}",
            c.bead_diameter_m * 1e3,
            c.tip_speed_m_s,
            c.chamber_scale,
            if c.fixed_chamber { "fixed" } else { "" },
            c.seed
        );
        let dir = out_root.join(&label);
        eprintln!("== {study}: {label}");
        let r = run_case(
            &run_text,
            &mill_text,
            &base_dir,
            c,
            121,
            &energies,
            &dir,
            tables.as_ref(),
        )?;
        results.push((study, r));
    }
    // The CSV: one row per case.
    let mut csv = String::from(
        "study,bead_diameter_m,tip_speed_m_s,chamber_scale_1,fixed_chamber,seed,chamber_diameter_m,n_beads_1,\
         power_w,product_mass_kg,specific_power_w_kg,se_median_j,se_p10_j,se_p90_j,\
         contacts_per_bead_per_s,wall_contacts_per_bead_contact_1,rate_share_outside_tables_1,\
         energy_limited_share_of_rate_1,p_b_rate_weighted_1,x50_start_um",
    );
    for e in &energies {
        let _ = write!(csv, ",x50_um_at_{e}_kj_kg");
    }
    csv.push('\n');
    for (study, r) in &results {
        let _ = write!(
            csv,
            "{study},{:e},{},{},{},{},{:e},{},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{:e},{}",
            r.bead_diameter_m,
            r.tip_speed_m_s,
            r.chamber_scale,
            r.fixed_chamber,
            r.seed,
            r.chamber_diameter_m,
            r.n_beads,
            r.power_w,
            r.product_mass_kg,
            r.power_w / r.product_mass_kg,
            r.se_median_j,
            r.se_p10_j,
            r.se_p90_j,
            r.contacts_per_bead_per_s,
            r.wall_contacts_per_bead_contact,
            r.rate_share_outside_tables,
            r.energy_limited_share_of_rate,
            r.p_b_rate_weighted,
            r.x50_start_um
        );
        for (_, x) in &r.x50_at_energy_um {
            let _ = write!(csv, ",{x}");
        }
        csv.push('\n');
    }
    std::fs::create_dir_all(&out_root).map_err(|e| comminute::Error::io(&out_root, e))?;
    comminute::io::write_atomic(&out_root.join("kwade_trends.csv"), csv.as_bytes())?;

    // Tables on stderr.
    let at = |r: &StudyResult, e: f64| {
        r.x50_at_energy_um
            .iter()
            .find(|p| p.0 == e)
            .map(|p| p.1)
            .unwrap_or(f64::NAN)
    };
    eprintln!(
        "\n{:>14} {:>6} {:>6} {:>7} {:>9} {:>10} {:>10} {:>9} {:>8}  x50 um at E_m kJ/kg {:?}",
        "study",
        "d mm",
        "v m/s",
        "D mm",
        "beads",
        "SE50 J",
        "P/m W/kg",
        "wall/bb",
        "outside",
        energies
    );
    for (study, r) in &results {
        let xs: Vec<String> = energies
            .iter()
            .map(|&e| format!("{:.4}", at(r, e)))
            .collect();
        eprintln!(
            "{study:>14} {:>6.2} {:>6.1} {:>7.1} {:>9.0} {:>10.3e} {:>10.3e} {:>9.3} {:>7.2}% {:>6.3} \
             {:>7.3}%  {}",
            r.bead_diameter_m * 1e3,
            r.tip_speed_m_s,
            r.chamber_diameter_m * 1e3,
            r.n_beads,
            r.se_median_j,
            r.power_w / r.product_mass_kg,
            r.wall_contacts_per_bead_contact,
            100.0 * r.rate_share_outside_tables,
            r.p_b_rate_weighted,
            100.0 * r.energy_limited_share_of_rate,
            xs.join(" ")
        );
    }

    // Bead size at fixed energies, and tip speeds at fixed energy.
    let mut bead_docs = Vec::new();
    for (study, file) in [
        (FIXED, "x50_vs_bead_diameter_fixed_mill.svg"),
        (SIMILAR, "x50_vs_bead_diameter_similar_mills.svg"),
    ] {
        let sizes: Vec<&StudyResult> = results
            .iter()
            .filter(|(s, _)| *s == study)
            .map(|(_, r)| r)
            .collect();
        if sizes.is_empty() {
            continue;
        }
        let curves: Vec<Curve> = energies
            .iter()
            .map(|&e| {
                (
                    format!("E_m = {e} kJ/kg"),
                    sizes
                        .iter()
                        .map(|r| (r.bead_diameter_m * 1e3, at(r, e)))
                        .collect(),
                )
            })
            .collect();
        let title =
            format!("x50 at fixed specific energy against bead size ({study}, {bead_tip} m/s)");
        let svg = line_plot_svg(
            &PlotSpec {
                title: &title,
                x_label: "bead diameter (mm)",
                y_label: "x50 (um)",
                x_scale: Scale::Log,
                y_scale: Scale::Linear,
            },
            &curves,
        )?;
        comminute::io::write_atomic(&out_root.join(file), svg.as_bytes())?;
        let x_star: Vec<(f64, f64)> = sizes
            .iter()
            .map(|r| (r.bead_diameter_m, at(r, e_star)))
            .collect();
        let imin = x_star
            .iter()
            .enumerate()
            .filter(|(_, p)| p.1.is_finite())
            .min_by(|a, b| a.1 .1.total_cmp(&b.1 .1))
            .map(|(i, _)| i);
        let interior = imin.is_some_and(|i| i > 0 && i + 1 < x_star.len());
        eprintln!(
            "\n{study}, E_m = {e_star} kJ/kg: smallest x50 {:.4} um at d = {:.2} mm ({})",
            imin.map(|i| x_star[i].1).unwrap_or(f64::NAN),
            imin.map(|i| x_star[i].0 * 1e3).unwrap_or(f64::NAN),
            if interior {
                "an interior minimum"
            } else {
                "at an end of the range: no interior minimum"
            }
        );
        bead_docs.push(serde_json::json!({
            "study": study,
            "x50_um_at_energy": x_star.iter().map(|p| serde_json::json!({
                "bead_diameter_m": p.0, "x50_um": p.1 })).collect::<Vec<_>>(),
            "interior_minimum": interior,
        }));
    }
    let mut tip_docs = Vec::new();
    for (study, file) in [
        (TIP_DEFAULT, "x50_vs_energy_tip_speed_default_mill.svg"),
        (TIP_FIXED, "x50_vs_energy_tip_speed_fixed_mill.svg"),
    ] {
        let tips: Vec<&StudyResult> = results
            .iter()
            .filter(|(s, _)| *s == study)
            .map(|(_, r)| r)
            .collect();
        if tips.is_empty() {
            continue;
        }
        let reductions: Vec<(f64, f64)> = tips
            .iter()
            .map(|r| (r.tip_speed_m_s, r.x50_start_um - at(r, e_star)))
            .collect();
        let mean = reductions.iter().map(|p| p.1).sum::<f64>() / reductions.len() as f64;
        let spread = reductions
            .iter()
            .map(|p| (p.1 / mean - 1.0).abs())
            .fold(0.0, f64::max);
        eprintln!();
        for (v, dx) in &reductions {
            eprintln!(
                "{study}, tip speed {v} m/s: x50 reduction at E_m = {e_star} kJ/kg {dx:.4} um"
            );
        }
        eprintln!(
            "{study}: largest deviation of a tip speed's reduction from their mean: {:.1} %",
            100.0 * spread
        );
        let title = format!(
            "x50 against specific energy, {} mm beads, {study}",
            tips[0].bead_diameter_m * 1e3
        );
        let svg = line_plot_svg(
            &PlotSpec {
                title: &title,
                x_label: "specific energy E_m (kJ/kg)",
                y_label: "x50 (um)",
                x_scale: Scale::Log,
                y_scale: Scale::Linear,
            },
            &tips
                .iter()
                .map(|r| (format!("{} m/s", r.tip_speed_m_s), r.curve.clone()))
                .collect::<Vec<Curve>>(),
        )?;
        comminute::io::write_atomic(&out_root.join(file), svg.as_bytes())?;
        tip_docs.push(serde_json::json!({
            "study": study,
            "x50_reduction_um": reductions.iter().map(|p| serde_json::json!({
                "tip_speed_m_s": p.0, "x50_reduction_um": p.1 })).collect::<Vec<_>>(),
            "largest_relative_deviation_from_mean": spread,
        }));
    }

    // The chamber scale: the same beads in the similar mill and in one twice as large.
    let scaled = results.iter().find(|(s, _)| *s == SCALE).map(|(_, r)| r);
    let similar = results
        .iter()
        .filter(|(s, _)| *s == SIMILAR)
        .map(|(_, r)| r)
        .find(|r| scaled.is_some_and(|s| s.bead_diameter_m == r.bead_diameter_m));
    let mut scale_doc = serde_json::Value::Null;
    if let (Some(a), Some(b)) = (similar, scaled) {
        let rel = |x: f64, y: f64| y / x - 1.0;
        eprintln!(
            "\nchamber scale x2 ({} -> {} beads of {} mm): SE median {:+.1} %, SE p90 {:+.1} %, \
             contacts per bead {:+.1} %, wall contacts per bead contact {:+.1} %, specific \
             power {:+.1} %, x50 at E_m = {e_star} kJ/kg {:.4} -> {:.4} um",
            a.n_beads,
            b.n_beads,
            a.bead_diameter_m * 1e3,
            100.0 * rel(a.se_median_j, b.se_median_j),
            100.0 * rel(a.se_p90_j, b.se_p90_j),
            100.0 * rel(a.contacts_per_bead_per_s, b.contacts_per_bead_per_s),
            100.0
                * rel(
                    a.wall_contacts_per_bead_contact,
                    b.wall_contacts_per_bead_contact
                ),
            100.0 * rel(a.power_w / a.product_mass_kg, b.power_w / b.product_mass_kg),
            at(a, e_star),
            at(b, e_star),
        );
        scale_doc = serde_json::json!({
            "bead_diameter_m": a.bead_diameter_m,
            "n_beads": [a.n_beads, b.n_beads],
            "se_median_j": [a.se_median_j, b.se_median_j],
            "se_p90_j": [a.se_p90_j, b.se_p90_j],
            "contacts_per_bead_per_s": [a.contacts_per_bead_per_s, b.contacts_per_bead_per_s],
            "wall_contacts_per_bead_contact":
                [a.wall_contacts_per_bead_contact, b.wall_contacts_per_bead_contact],
            "specific_power_w_kg": [a.power_w / a.product_mass_kg, b.power_w / b.product_mass_kg],
            "x50_um_at_energy": [at(a, e_star), at(b, e_star)],
        });
    }
    let doc = serde_json::json!({
        "energy_kj_kg": e_star,
        "bead_size": bead_docs,
        "tip_speed": tip_docs,
        "chamber_scale": scale_doc,
        "cases": results.iter().map(|(s, r)| serde_json::json!({ "study": s, "result": r }))
            .collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&doc).unwrap_or_default();
    comminute::io::write_atomic(&out_root.join("kwade_trends.json"), text.as_bytes())?;
    println!("{text}");
    Ok(())
}
