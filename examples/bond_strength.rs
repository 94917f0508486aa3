//! Does the material's strength change the grinding? The default scene with the bond strength
//! halved, as shipped and doubled (`material.bond_strength_pa` 5, 10, 20 MPa, the compression
//! table's three nodes), each on the default mill with three bead-bed seeds (the noise of the
//! mill's stress distribution): x50 after one hour and the time to reach a target x50, with the
//! mean and the spread over the seeds.
//!
//! ```sh
//! cargo run --release --example bond_strength -- [--out out/bond_strength] [--target-um 1.95]
//! ```
//!
//! Every case is a full `comminute run`; the mill stage of a seed is computed once and reused
//! by the three strengths (its key does not depend on the material).

use comminute::pipeline::{self, RunOptions, Scene};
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

/// Time (s) at which x50 first falls to `target` (log-linear between output times), if it does.
fn time_to(x50: &[(f64, f64)], target: f64) -> Option<f64> {
    x50.windows(2).find_map(|w| {
        let ((t0, a), (t1, b)) = (w[0], w[1]);
        (a > target && b <= target).then(|| {
            let f = (a.ln() - target.ln()) / (a.ln() - b.ln());
            if t0 > 0.0 {
                (t0.ln() + f * (t1.ln() - t0.ln())).exp()
            } else {
                t0 + f * (t1 - t0)
            }
        })
    })
}

fn mean_sd(v: &[f64]) -> (f64, f64) {
    let n = v.len() as f64;
    let m = v.iter().sum::<f64>() / n;
    let sd = (v.iter().map(|x| (x - m).powi(2)).sum::<f64>() / (n - 1.0).max(1.0)).sqrt();
    (m, sd)
}

fn real_main() -> comminute::Result<()> {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let arg = |name: &str| {
        args.iter()
            .position(|a| a == name)
            .and_then(|i| args.get(i + 1))
            .cloned()
    };
    let out_root = PathBuf::from(arg("--out").unwrap_or_else(|| "out/bond_strength".into()));
    let target: f64 = arg("--target-um")
        .map(|s| {
            s.parse()
                .map_err(|_| comminute::Error::input(format!("--target-um {s}")))
        })
        .transpose()?
        .unwrap_or(1.95);
    let base_dir = pipeline::scene::default_scene_dir();
    let mill_path = base_dir.join("default_mill.toml");
    let mill_text =
        std::fs::read_to_string(&mill_path).map_err(|e| comminute::Error::io(&mill_path, e))?;
    let parse = |s: &str, what: &str| -> comminute::Result<toml::Table> {
        toml::from_str(s).map_err(|e| comminute::Error::input(format!("{what}: {e}")))
    };
    let strengths = [5e6, 1e7, 2e7];
    let seeds = [1i64, 2, 3];
    let times: Vec<f64> = (0..=24)
        .map(|k| 10f64 * 360f64.powf(k as f64 / 24.0))
        .collect();
    let mut rows = Vec::new();
    for &seed in &seeds {
        for &sigma in &strengths {
            let mut mill = parse(&mill_text, "default_mill.toml")?;
            set(&mut mill, &["beads", "seed"], seed.into());
            let mut run = parse(pipeline::scene::DEFAULT_SCENE_TOML, "default.toml")?;
            let mut section = toml::Table::new();
            section.insert("scene".into(), toml::Value::Table(mill));
            run.insert("mill".into(), toml::Value::Table(section));
            set(&mut run, &["material", "bond_strength_pa"], sigma.into());
            // The study reports each case's share of the rate from outside the tables (20 MPa
            // is above the 5 % at which a scene without it stops).
            set(&mut run, &["material", "outside_tables"], "clamp".into());
            set(
                &mut run,
                &["grinding", "output_times_s"],
                toml::Value::Array(times.iter().map(|&t| t.into()).collect()),
            );
            let text =
                toml::to_string(&run).map_err(|e| comminute::Error::Internal(e.to_string()))?;
            let label = format!("sigma {sigma:e} Pa, seed {seed}");
            let scene = Scene::from_toml_str(&text, &format!("<{label}>"), &base_dir)?;
            let dir = out_root.join(format!("seed{seed}"));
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
                    quiet: true,
                    yes: false,
                },
            )?;
            let x50: Vec<(f64, f64)> = s.x50_um.iter().map(|r| (r.t_s, r.x50_um)).collect();
            rows.push(serde_json::json!({
                "bond_strength_pa": sigma,
                "seed": seed,
                "x50_start_um": x50.first().map(|p| p.1),
                "x50_1h_um": x50.last().map(|p| p.1),
                "time_to_target_s": time_to(&x50, target),
                "rate_share_outside_tables": s.rate_share_outside_tables,
            }));
        }
    }
    eprintln!(
        "{:>12} {:>22} {:>26} {:>10}",
        "sigma Pa", "x50(1 h) um mean sd", "t(x50 = target) s mean sd", "outside"
    );
    let mut summary = Vec::new();
    for &sigma in &strengths {
        let of = |k: &str| -> Vec<f64> {
            rows.iter()
                .filter(|r| r["bond_strength_pa"].as_f64() == Some(sigma))
                .filter_map(|r| r[k].as_f64())
                .collect()
        };
        let (x, xs) = mean_sd(&of("x50_1h_um"));
        let tt = of("time_to_target_s");
        let (t, ts) = mean_sd(&tt);
        let out = of("rate_share_outside_tables")
            .into_iter()
            .fold(0.0, f64::max);
        eprintln!(
            "{sigma:>12.1e} {x:>12.4} {xs:>9.4} {t:>16.0} {ts:>9.0} {:>9.2}%",
            100.0 * out
        );
        summary.push(serde_json::json!({
            "bond_strength_pa": sigma,
            "x50_1h_um_mean": x, "x50_1h_um_sd": xs,
            "time_to_target_s_mean": t, "time_to_target_s_sd": ts,
            "seeds_reaching_target": tt.len(),
            "rate_share_outside_tables_max": out,
        }));
    }
    let doc = serde_json::json!({ "target_x50_um": target, "runs": rows, "summary": summary });
    std::fs::create_dir_all(&out_root).map_err(|e| comminute::Error::io(&out_root, e))?;
    comminute::io::write_atomic(
        &out_root.join("bond_strength.json"),
        serde_json::to_string_pretty(&doc)
            .unwrap_or_default()
            .as_bytes(),
    )?;
    println!("{}", serde_json::to_string_pretty(&doc).unwrap_or_default());
    Ok(())
}
