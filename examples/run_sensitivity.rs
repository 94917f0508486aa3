//! The sensitivity study a user would do with `comminute run`: the default scene with the tip
//! speed (4, 6, 8 m/s), the bead size (2.5, 3.0, 3.5 mm) and the suspension viscosity (5, 50
//! mPa s) changed one at a time; x50 over grinding time for each, as a table on stderr, an SVG
//! plot and JSON.
//!
//! ```sh
//! cargo run --release --example run_sensitivity -- [--out out/sensitivity] [--json]
//! ```
//!
//! Every case is a full `comminute run` (mill, table-driven rates, PBE, report) in its own run
//! directory under `--out` (cached: rerunning reuses finished cases). Kwade's stress model
//! predicts the direction: the stress energy of the beads `SE_GM ~ d^3 rho v_t^2` and the stress
//! number grow with the tip speed, so x50 must fall faster at 8 than at 4 m/s; bigger beads give
//! each contact more energy (fewer contacts), which speeds up breakage of a product whose
//! fracture energy lies in the upper tail of the distribution; a more viscous suspension damps
//! the bead collisions (Stokes-number restitution, drag), so x50 falls more slowly.

use comminute::pipeline::{self, RunOptions, Scene};
use comminute::plot::{line_plot_svg, PlotSpec, Scale};
use std::path::PathBuf;

fn main() {
    if let Err(e) = real_main() {
        eprintln!("error: {e}");
        std::process::exit(i32::from(e.exit_code()));
    }
}

fn set(t: &mut toml::Table, path: &[&str], v: toml::Value) {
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

fn real_main() -> comminute::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let json = args.iter().any(|a| a == "--json");
    let out_root = args
        .iter()
        .position(|a| a == "--out")
        .and_then(|i| args.get(i + 1))
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("out/sensitivity"));
    let base_dir = pipeline::scene::default_scene_dir();
    let run_text = pipeline::scene::DEFAULT_SCENE_TOML;
    let mill_path = base_dir.join("default_mill.toml");
    let mill_text =
        std::fs::read_to_string(&mill_path).map_err(|e| comminute::Error::io(&mill_path, e))?;
    let parse = |s: &str, what: &str| -> comminute::Result<toml::Table> {
        toml::from_str(s).map_err(|e| comminute::Error::input(format!("{what}: {e}")))
    };
    // (label, group, tip speed m/s, bead diameter m, viscosity Pa s)
    let cases: &[(&str, &str, f64, f64, f64)] = &[
        ("baseline", "all", 6.0, 0.0025, 0.005),
        ("tip 4 m/s", "tip", 4.0, 0.0025, 0.005),
        ("tip 8 m/s", "tip", 8.0, 0.0025, 0.005),
        ("beads 3.0 mm", "beads", 6.0, 0.0030, 0.005),
        ("beads 3.5 mm", "beads", 6.0, 0.0035, 0.005),
        ("viscosity 50 mPa s", "viscosity", 6.0, 0.0025, 0.05),
    ];
    let mut rows = Vec::new();
    let mut curves = Vec::new();
    for &(label, group, tip, bead, mu) in cases {
        let mut mill = parse(&mill_text, "default_mill.toml")?;
        set(&mut mill, &["stirrer", "tip_speed_m_s"], tip.into());
        set(&mut mill, &["beads", "diameter_m"], bead.into());
        set(&mut mill, &["fluid", "viscosity_pa_s"], mu.into());
        let mut run = parse(run_text, "default.toml")?;
        let mut section = toml::Table::new();
        section.insert("scene".into(), toml::Value::Table(mill));
        run.insert("mill".into(), toml::Value::Table(section));
        run.insert("title".into(), format!("sensitivity: {label}").into());
        let text = toml::to_string(&run).map_err(|e| comminute::Error::Internal(e.to_string()))?;
        let scene = Scene::from_toml_str(&text, &format!("<sensitivity {label}>"), &base_dir)?;
        let dir = out_root.join(label.replace([' ', '.', '/'], "_"));
        eprintln!("== {label}: {}", dir.display());
        let s = pipeline::run(
            &scene,
            &RunOptions {
                out_dir: dir.clone(),
                force: false,
                build_tables: false,
            },
            comminute::output::Output {
                json: false,
                quiet: false,
                yes: false,
            },
        )?;
        let summary: serde_json::Value = serde_json::from_str(
            &std::fs::read_to_string(dir.join("summary.json"))
                .map_err(|e| comminute::Error::io(&dir, e))?,
        )
        .map_err(|e| comminute::Error::Internal(e.to_string()))?;
        let mean_se = summary["mill"]["stress_energy"]["mean_j"].as_f64();
        let coll = summary["mill"]["collisions_per_s"].as_f64();
        curves.push((
            label.to_string(),
            s.x50_um
                .iter()
                .filter(|r| r.t_s > 0.0)
                .map(|r| (r.t_s, r.x50_um))
                .collect::<Vec<_>>(),
        ));
        rows.push(serde_json::json!({
            "case": label,
            "group": group,
            "tip_speed_m_s": tip,
            "bead_diameter_m": bead,
            "viscosity_pa_s": mu,
            "mean_stress_energy_j": mean_se,
            "collisions_per_s": coll,
            "x50_um": s.x50_um,
            "run_dir": dir.display().to_string(),
        }));
    }
    eprintln!(
        "{:<22} {:>10} {:>12} {:>12} {:>12} {:>12}",
        "case", "mean SE J", "coll/s", "x50(0) um", "x50(mid) um", "x50(end) um"
    );
    for r in &rows {
        let x = r["x50_um"].as_array().cloned().unwrap_or_default();
        let at = |i: usize| {
            x.get(i)
                .and_then(|v| v["x50_um"].as_f64())
                .unwrap_or(f64::NAN)
        };
        eprintln!(
            "{:<22} {:>10.3e} {:>12.3e} {:>12.4} {:>12.4} {:>12.4}",
            r["case"].as_str().unwrap_or(""),
            r["mean_stress_energy_j"].as_f64().unwrap_or(f64::NAN),
            r["collisions_per_s"].as_f64().unwrap_or(f64::NAN),
            at(0),
            at(x.len() / 2),
            at(x.len().saturating_sub(1))
        );
    }
    let svg = line_plot_svg(
        &PlotSpec {
            title: "Sensitivity of x50(t): tip speed, bead size, viscosity",
            x_label: "grinding time t (s)",
            y_label: "x50 (um)",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        },
        &curves,
    )?;
    std::fs::create_dir_all(&out_root).map_err(|e| comminute::Error::io(&out_root, e))?;
    let plot = out_root.join("x50_sensitivity.svg");
    comminute::io::write_atomic(&plot, svg.as_bytes())?;
    let doc = serde_json::json!({ "cases": rows, "plot": plot.display().to_string() });
    comminute::io::write_atomic(
        &out_root.join("sensitivity.json"),
        serde_json::to_string_pretty(&doc)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    eprintln!("plot: {}", plot.display());
    if json {
        println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    }
    Ok(())
}
