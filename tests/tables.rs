//! `comminute tables` from the outside: a resumed sweep and merged shards equal an uninterrupted
//! single run byte for byte; `show` summarises and plots; bad input exits with status 2 naming
//! the file and the field.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Output};

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("the comminute binary runs")
}

/// A small but real sweep: fracture of 16-primary aggregates at energies around their
/// breakage (fast runs: light beads, high velocities) and RPY drag of two sizes.
const CONFIG: &str = r#"
name = "test material"
seed = 11

[material]
primary_radius_m = 1e-7
density_kg_m3 = 2500
youngs_pa = 1e8
poisson = 0.25
restitution = 0.5
friction = 0.5
kf = 1.3

[bond]
law = "parallel"
youngs_pa = 1e8
radius_factor = 0.5
strength_pa = [1e7]

[fracture]
df = [1.8, 2.6]
n_primaries = [16]
stress_energy_j = { from = 3e-15, to = 3e-13, count = 3, log = true }
realisations = 2
bead_diameter_m = 1e-5
bead_density_kg_m3 = 6000
dt_fraction = 0.5

[drag]
df = [1.8, 2.6]
n_primaries = [16, 32]
realisations = 2

[capture]
velocity_m_s = [0.1, 1.0]
bead_diameter_m = [1e-4]
size_m = [2e-6]
df = [2.2]
viscosity_pa_s = [1e-3]
samples = 32
bead_density_kg_m3 = 6000
fluid_density_kg_m3 = 1000
"#;

/// Every file under `dir` (relative path -> bytes), table sidecars without their build date.
fn snapshot(dir: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, d: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        for e in std::fs::read_dir(d).unwrap() {
            let p = e.unwrap().path();
            let name = p.file_name().unwrap().to_string_lossy().into_owned();
            if name.starts_with('.') || name.ends_with(".svg") {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out);
            } else {
                let mut bytes = std::fs::read(&p).unwrap();
                if name.ends_with(".json") {
                    let text = String::from_utf8(bytes).unwrap();
                    bytes = text
                        .lines()
                        .filter(|l| !l.contains("\"date_utc\""))
                        .collect::<Vec<_>>()
                        .join("\n")
                        .into_bytes();
                }
                out.insert(p.strip_prefix(root).unwrap().to_path_buf(), bytes);
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(dir, dir, &mut m);
    m
}

fn assert_same(a: &Path, b: &Path) {
    let (sa, sb) = (snapshot(a), snapshot(b));
    assert_eq!(
        sa.keys().collect::<Vec<_>>(),
        sb.keys().collect::<Vec<_>>(),
        "file lists differ"
    );
    for (k, v) in &sa {
        assert!(
            v == &sb[k],
            "{} differs between {} and {}",
            k.display(),
            a.display(),
            b.display()
        );
    }
}

fn ok(o: &Output) {
    assert!(
        o.status.success(),
        "status {:?}\n{}",
        o.status,
        String::from_utf8_lossy(&o.stderr)
    );
}

fn s(p: &Path) -> &str {
    p.to_str().unwrap()
}

#[test]
fn resumed_and_sharded_sweeps_equal_the_single_run() {
    let tmp = tempfile::tempdir().unwrap();
    let cfg = tmp.path().join("m.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    // The uninterrupted run, two threads.
    let single = tmp.path().join("single");
    let o = comminute(&[
        "tables",
        "build",
        s(&cfg),
        "--out",
        s(&single),
        "--threads",
        "2",
        "--quiet",
        "--json",
    ]);
    ok(&o);
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rep["cases_total"], 2 * 3 * 2 + 2 * 2 * 2 + 2);
    assert_eq!(rep["tables"].as_array().unwrap().len(), 4);
    for f in [
        "fracture.csv",
        "fracture.json",
        "fragments.csv",
        "drag.csv",
        "fracture_runs.csv",
        "capture.csv",
    ] {
        assert!(single.join(f).exists(), "{f}");
    }

    // Interrupted: a budget of 5 cases (no tables yet), then a real kill of a running sweep,
    // then the resumption, one thread.
    let resumed = tmp.path().join("resumed");
    let o = comminute(&[
        "tables",
        "build",
        s(&cfg),
        "--out",
        s(&resumed),
        "--max-cases",
        "5",
        "--threads",
        "1",
        "--quiet",
        "--json",
    ]);
    ok(&o);
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(rep["cases_present"], 5);
    assert!(!resumed.join("fracture.csv").exists());
    let mut child = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args([
            "tables",
            "build",
            s(&cfg),
            "--out",
            s(&resumed),
            "--threads",
            "1",
            "--quiet",
        ])
        .spawn()
        .unwrap();
    let count = || std::fs::read_dir(resumed.join("cases")).unwrap().count();
    let t0 = std::time::Instant::now();
    while count() < 7 && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(5));
    }
    let _ = child.kill();
    let _ = child.wait();
    let o = comminute(&[
        "tables",
        "build",
        s(&cfg),
        "--out",
        s(&resumed),
        "--threads",
        "1",
        "--quiet",
        "--json",
    ]);
    ok(&o);
    let rep: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(rep["cases_already_done"].as_u64().unwrap() >= 5);
    assert_same(&single, &resumed);

    // Three shards, merged.
    let mut shards = Vec::new();
    for k in 1..=3 {
        let d = tmp.path().join(format!("shard{k}"));
        let spec = format!("{k}/3");
        ok(&comminute(&[
            "tables",
            "build",
            s(&cfg),
            "--out",
            s(&d),
            "--shard",
            &spec,
            "--threads",
            "1",
            "--quiet",
        ]));
        assert!(!d.join("fracture.csv").exists());
        shards.push(d);
    }
    let merged = tmp.path().join("merged");
    let mut args = vec!["tables", "merge"];
    args.extend(shards.iter().map(|d| s(d)));
    args.extend(["--out", s(&merged), "--quiet"]);
    ok(&comminute(&args));
    assert_same(&single, &merged);

    // show: a summary with the fits and the plots.
    let before = snapshot(&single);
    let plots = tmp.path().join("plots");
    let o = comminute(&["tables", "show", s(&single), "--out", s(&plots), "--json"]);
    ok(&o);
    // The table directory is only read (snapshot leaves plots out, so they are checked apart).
    assert_eq!(snapshot(&single), before);
    assert!(!single.join("pb_vs_se.svg").exists());
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["fracture"].as_array().unwrap().len(), 2);
    assert_eq!(j["drag"].as_array().unwrap().len(), 4);
    assert_eq!(j["capture"][0], 2);
    for p in ["pb_vs_se.svg", "rh_rg_vs_df.svg", "ps_vs_stokes.svg"] {
        let svg = std::fs::read_to_string(plots.join(p)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<text"), "{p}");
    }
    // Drag: compact aggregates have the larger Rh/Rg (a solid sphere: sqrt(5/3) = 1.29 with the
    // point-mass Rg of its volume; open DLCA-like aggregates about 0.9-1).
    let rr = |df: f64, n: f64| {
        j["drag"]
            .as_array()
            .unwrap()
            .iter()
            .find(|d| d["df"] == df && d["n_primaries"] == n)
            .unwrap()["rh_over_rg"]
            .as_f64()
            .unwrap()
    };
    assert!(rr(2.6, 32.0) > rr(1.8, 32.0));

    // Bad input against the finished directory.
    bad_tables(&single, tmp.path());
}

fn expect_exit_2(o: &Output, needles: &[&str]) {
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in needles {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
}

fn bad_tables(good: &Path, tmp: &Path) {
    let copy = |name: &str| {
        let d = tmp.join(name);
        std::fs::create_dir_all(&d).unwrap();
        for f in ["fracture.csv", "fracture.json"] {
            std::fs::copy(good.join(f), d.join(f)).unwrap();
        }
        d
    };
    // Missing axis: the sidecar's stress_energy axis renamed.
    let d = copy("missing_axis");
    let js = std::fs::read_to_string(d.join("fracture.json")).unwrap();
    std::fs::write(
        d.join("fracture.json"),
        js.replace("\"name\": \"stress_energy\"", "\"name\": \"energy\""),
    )
    .unwrap();
    expect_exit_2(
        &comminute(&["tables", "show", s(&d)]),
        &["fracture.json", "missing axis 'stress_energy'"],
    );
    // Unit mismatch: stress energies declared in eV.
    let d = copy("unit");
    let js = std::fs::read_to_string(d.join("fracture.json")).unwrap();
    std::fs::write(
        d.join("fracture.json"),
        js.replace("\"unit\": \"J\"", "\"unit\": \"eV\""),
    )
    .unwrap();
    expect_exit_2(
        &comminute(&["tables", "show", s(&d)]),
        &["fracture.json", "stress_energy", "'eV'", "expected 'J'"],
    );
    // A CSV row lost.
    let d = copy("rows");
    let csv = std::fs::read_to_string(d.join("fracture.csv")).unwrap();
    let cut: Vec<&str> = csv.lines().take(csv.lines().count() - 1).collect();
    std::fs::write(d.join("fracture.csv"), cut.join("\n") + "\n").unwrap();
    expect_exit_2(
        &comminute(&["tables", "show", s(&d)]),
        &["fracture.csv", "nodes missing"],
    );
}

#[test]
fn bad_configs_exit_2_naming_file_and_field() {
    let tmp = tempfile::tempdir().unwrap();
    let out = tmp.path().join("never");
    let run = |name: &str, text: String| {
        let p = tmp.path().join(name);
        std::fs::write(&p, text).unwrap();
        comminute(&["tables", "build", s(&p), "--out", s(&out), "--quiet"])
    };
    let o = run(
        "empty.toml",
        CONFIG.replace("n_primaries = [16, 32]", "n_primaries = []"),
    );
    expect_exit_2(&o, &["empty.toml", "drag.n_primaries", "empty axis"]);
    let o = run(
        "count0.toml",
        CONFIG.replace("count = 3, log = true", "count = 0, log = true"),
    );
    expect_exit_2(
        &o,
        &["count0.toml", "fracture.stress_energy_j", "empty axis"],
    );
    let o = run(
        "df.toml",
        CONFIG.replace(
            "df = [1.8, 2.6]\nn_primaries = [16]",
            "df = [1.8, 3.4]\nn_primaries = [16]",
        ),
    );
    expect_exit_2(&o, &["df.toml", "fracture.df", "3.4"]);
    let o = run(
        "neg.toml",
        CONFIG.replace("primary_radius_m = 1e-7", "primary_radius_m = -1e-7"),
    );
    expect_exit_2(&o, &["neg.toml", "material.primary_radius_m", "-0.0000001"]);
    let o = run(
        "typo.toml",
        CONFIG.replace("realisations = 2\nbead", "realizations = 2\nbead"),
    );
    expect_exit_2(&o, &["typo.toml", "realizations"]);
    let o = run(
        "precision.toml",
        CONFIG.replace("samples = 32\n", "samples = 32\nprecision = 1.5\n"),
    );
    expect_exit_2(&o, &["precision.toml", "capture.precision", "1.5"]);
    let o = run(
        "sliding.toml",
        CONFIG.replace("samples = 32\n", "sliding_ratio = [-1.0]\nsamples = 32\n"),
    );
    expect_exit_2(&o, &["sliding.toml", "capture.sliding_ratio", "-1"]);
    // Capture nodes that no case could sample are refused before any case runs.
    let o = run(
        "capsize.toml",
        CONFIG.replace("size_m = [2e-6]", "size_m = [2e-6, 2e-5]"),
    );
    expect_exit_2(
        &o,
        &["capsize.toml", "capture.size_m", "0.00002", "a tenth"],
    );
    let o = run(
        "capn.toml",
        CONFIG.replace("size_m = [2e-6]", "size_m = [2e-7, 2e-6]"),
    );
    expect_exit_2(
        &o,
        &["capn.toml", "capture.size_m", "0.0000002", "at least 2"],
    );
    assert!(!out.exists(), "no output for bad input");
    let cfg = tmp.path().join("ok.toml");
    std::fs::write(&cfg, CONFIG).unwrap();
    expect_exit_2(
        &comminute(&[
            "tables",
            "build",
            s(&cfg),
            "--out",
            s(&out),
            "--shard",
            "4/3",
        ]),
        &["--shard 4/3"],
    );
    expect_exit_2(
        &comminute(&["tables", "show", s(tmp.path())]),
        &["no table here"],
    );
    // A directory of one config refuses another config.
    let o = comminute(&[
        "tables",
        "build",
        s(&cfg),
        "--out",
        s(&out),
        "--max-cases",
        "0",
        "--quiet",
    ]);
    assert!(o.status.success());
    let other = tmp.path().join("other.toml");
    std::fs::write(&other, CONFIG.replace("seed = 11", "seed = 12")).unwrap();
    expect_exit_2(
        &comminute(&["tables", "build", s(&other), "--out", s(&out), "--quiet"]),
        &["sweep.json", "another config"],
    );
}

mod pbe_from_tables {
    //! Issue 8 item 4: table-driven rates from small synthetic tables, against the sum done by
    //! hand, and the limiting cases (P_B = 0 changes nothing; doubling the contact frequency
    //! halves the time to a given x50).
    use comminute::pbe::from_tables::{rates_from_tables, Conditions};
    use comminute::pbe::{psd, simulate, Grid, Initial, Scheme, SelectionRate, Settings};
    use reduced_models::functions::{CAPTURE, FRACTURE, FRAGMENTS};
    use reduced_models::table::{Expect, Parameter};
    use reduced_models::{Axis, Column, FitRecord, OutOfRange, Provenance, Table};
    use std::f64::consts::PI;
    use std::path::Path;

    const A: f64 = 1e-7;
    const KF: f64 = 1.3;

    fn prov() -> Provenance {
        Provenance::now("test", "0", None, serde_json::Value::Null, vec![])
    }

    fn cols(e: &Expect) -> Vec<Column> {
        e.columns
            .iter()
            .map(|(n, u)| Column::new(n, u, ""))
            .collect()
    }

    /// Fracture: lognormal P_B with median 1e-15 J x (N/64) at every node (or P_B = 0).
    fn write_tables(dir: &Path, zero_pb: bool) {
        let mut t = Table::new(
            "fracture",
            "synthetic",
            vec![
                Axis::new("bond_strength", "Pa", vec![1e7], true),
                Axis::new("df", "1", vec![2.0, 2.4], false),
                Axis::new("n_primaries", "1", vec![2.0, 4096.0], true),
                Axis::new("stress_energy", "J", vec![1e-17, 1e-10], true),
            ],
            cols(&FRACTURE),
            prov(),
        )
        .unwrap();
        t.meta.extra =
            serde_json::json!({"primary_radius_m": A, "primary_density_kg_m3": 2500.0, "kf": KF});
        for d in 0..2 {
            for n in 0..2 {
                let nv = [2.0, 4096.0][n];
                let (form, params) = if zero_pb {
                    ("constant", vec![("p", 0.0)])
                } else {
                    (
                        "lognormal",
                        vec![("median", 1e-15 * nv / 64.0), ("sigma", 0.8)],
                    )
                };
                t.meta.fits.push(FitRecord {
                    along: "stress_energy".into(),
                    node: vec![0, d, n],
                    at: vec![1e7, [2.0, 2.4][d], nv],
                    form: form.into(),
                    parameters: params
                        .into_iter()
                        .map(|(name, value)| Parameter {
                            name: name.into(),
                            unit: "".into(),
                            value,
                            ci95: [0.0; 2],
                        })
                        .collect(),
                    samples: 0,
                    log_likelihood: 0.0,
                    aic: 0.0,
                    alternatives: vec![],
                    goodness: serde_json::Value::Null,
                    note: None,
                });
            }
        }
        // The p_b column holds the fitted curves at the tabulated energies, as `tables build` writes it.
        let c_pb = t.column("p_b").unwrap();
        let energies = t.meta.axes[3].points.clone();
        for f in t.meta.fits.clone() {
            let form = reduced_models::BernoulliFit::form_of(&f).unwrap();
            for (k, &e) in energies.iter().enumerate() {
                t.set(c_pb, &[f.node[0], f.node[1], f.node[2], k], form.cdf(e));
            }
        }
        t.write(dir).unwrap();
        // Capture: P_S = 0.3 at 1 mm/s rising to 0.6 at 1 m/s (linear in ln v), any size.
        let mut c = Table::new(
            "capture",
            "synthetic",
            vec![
                Axis::new("velocity", "m/s", vec![1e-3, 1.0], true),
                Axis::new("bead_diameter", "m", vec![1e-4], true),
                Axis::new("size", "m", vec![1e-8, 1e-3], true),
                Axis::new("df", "1", vec![2.2], false),
                Axis::new("viscosity", "Pa s", vec![1e-3], true),
            ],
            cols(&CAPTURE),
            prov(),
        )
        .unwrap();
        for v in 0..2 {
            for s in 0..2 {
                let p = [0.3, 0.6][v];
                for (col, val) in [p, p - 0.05, p + 0.05, 1.0].into_iter().enumerate() {
                    c.set(col, &[v, 0, s, 0, 0], val);
                }
            }
        }
        c.write(dir).unwrap();
        // Fragments: binary uniform in mass, B(xi) = xi^2 on the grid.
        let xi: Vec<f64> = (0..=10).rev().map(|k| 0.5f64.powi(k)).collect();
        let mut f = Table::new(
            "fragments",
            "synthetic",
            vec![
                Axis::new("bond_strength", "Pa", vec![1e7], true),
                Axis::new("df", "1", vec![2.0, 2.4], false),
                Axis::new("n_primaries", "1", vec![2.0, 4096.0], true),
                Axis::new("xi", "1", xi.clone(), true),
            ],
            cols(&FRAGMENTS),
            prov(),
        )
        .unwrap();
        for d in 0..2 {
            for n in 0..2 {
                for (g, &x) in xi.iter().enumerate() {
                    f.set(0, &[0, d, n, g], x * x);
                    f.set(1, &[0, d, n, g], 10.0);
                }
            }
        }
        f.write(dir).unwrap();
    }

    fn write_mill(dir: &Path, rate_scale: f64) {
        std::fs::create_dir_all(dir).unwrap();
        std::fs::write(
            dir.join("stress_energy.csv"),
            format!(
                "e_lo_j,e_hi_j,count,rate_per_s\n1e-15,1e-14,100,{}\n1e-14,1e-13,10,{}\n",
                2e6 * rate_scale,
                2e5 * rate_scale
            ),
        )
        .unwrap();
        std::fs::write(
            dir.join("summary.json"),
            r#"{"chamber_volume_m3": 1e-6, "bead_diameter_m": 1e-4, "bead_density_kg_m3": 6000}"#,
        )
        .unwrap();
    }

    fn cond() -> Conditions {
        Conditions {
            df: 2.2,
            bond_strength_pa: 1e7,
            viscosity_pa_s: 1e-3,
            power_law: None,
            young_product_pa: 7e10,
            young_media_pa: 2.1e11,
            policy: OutOfRange::Error,
        }
    }

    fn grid() -> Grid {
        let vp = 4.0 / 3.0 * PI * A.powi(3);
        Grid::geometric(4.0 * vp, 2048.0 * vp, 2f64.powf(0.25)).unwrap()
    }

    #[test]
    fn rate_is_the_sum_over_bins_and_limits_hold() {
        let tmp = tempfile::tempdir().unwrap();
        let (tables, mill, mill2) = (
            tmp.path().join("t"),
            tmp.path().join("m"),
            tmp.path().join("m2"),
        );
        std::fs::create_dir_all(&tables).unwrap();
        write_tables(&tables, false);
        write_mill(&mill, 1.0);
        write_mill(&mill2, 2.0);
        let g = grid();
        let (rate, breakage) = rates_from_tables(&tables, &mill, &cond(), &g).unwrap();
        // By hand at N = 256: Rg = a (N/kf)^(1/Df), size 2 sqrt(5/3) Rg, V_act = pi/4 d size^2;
        // bins at sqrt(lo hi), v = sqrt(2 SE/(m/2)), P_S linear in ln v between 0.3 and 0.6;
        // SE_P = SE/(1 + 70/210); P_B = Phi(ln(SE_P/median)/0.8), median blended linearly in
        // ln N between the nodes 2 and 4096 (the fits' curves are blended, not their medians).
        let vp = 4.0 / 3.0 * PI * A.powi(3);
        let n = 256.0;
        let x = n * vp;
        let size = 2.0 * (5.0f64 / 3.0).sqrt() * A * (n / KF).powf(1.0 / 2.2);
        let v_act = PI / 4.0 * 1e-4 * size * size;
        let m_bead = 6000.0 * PI / 6.0 * 1e-12;
        let phi = |z: f64| 0.5 * libm::erfc(-z / 2f64.sqrt());
        let t = (n / 2.0).ln() / (4096.0f64 / 2.0).ln();
        let mut want = 0.0;
        for (lo, hi, r) in [(1e-15f64, 1e-14f64, 2e6), (1e-14, 1e-13, 2e5)] {
            let se = (lo * hi).sqrt();
            let v = (2.0 * se / (0.5 * m_bead)).sqrt();
            let p_s = 0.3 + 0.3 * (v / 1e-3).ln() / 1000f64.ln();
            let se_p = se / (1.0 + 7e10 / 2.1e11);
            let p_b = (1.0 - t) * phi((se_p / (1e-15 * 2.0 / 64.0)).ln() / 0.8)
                + t * phi((se_p / (1e-15 * 4096.0 / 64.0)).ln() / 0.8);
            want += r / 1e-6 * v_act * p_s * p_b;
        }
        let got = rate.rate(x);
        // Same formula, different operation order: rounding only.
        assert!(
            (got / want - 1.0).abs() < 1e-12,
            "S = {got}, by hand {want}"
        );
        // Doubling the contact frequency doubles every rate and halves the time to an x50.
        let (rate2, _) = rates_from_tables(&tables, &mill2, &cond(), &g).unwrap();
        for &xi in g.pivots() {
            let (a, b) = (rate.rate(xi), rate2.rate(xi));
            assert!((b - 2.0 * a).abs() <= 1e-12 * a.abs(), "{a} {b}");
        }
        let n0 = Initial::Delta {
            x: g.pivots()[g.len() - 1],
        }
        .project(&g);
        // Times of about two and four mean lifetimes of the largest class.
        let t1 = 2.0 / rate.rate(g.pivots()[g.len() - 1]);
        let run1 = simulate(
            &g,
            &rate,
            &breakage,
            Scheme::FixedPivot,
            &n0,
            &[t1, 2.0 * t1],
            Settings::default(),
        )
        .unwrap();
        let run2 = simulate(
            &g,
            &rate2,
            &breakage,
            Scheme::FixedPivot,
            &n0,
            &[0.5 * t1, t1],
            Settings::default(),
        )
        .unwrap();
        let x50 = |n: &[f64]| psd::quantile(&g, n, 0.5);
        for k in 0..2 {
            let (a, b) = (x50(&run1.states[k]), x50(&run2.states[k]));
            // Integrator tolerance 1e-4 per step: the two runs agree to ~1e-4 relative.
            assert!((a / b - 1.0).abs() < 1e-3, "x50 {a} vs {b}");
        }
        assert!(
            x50(&run1.states[1]) < 0.5 * g.pivots()[g.len() - 1],
            "the PSD fines"
        );
        // P_B = 0: no rate, no change.
        write_tables(&tables, true);
        let (rate0, b0) = rates_from_tables(&tables, &mill, &cond(), &g).unwrap();
        assert!(g.pivots().iter().all(|&x| rate0.rate(x) == 0.0));
        let run0 = simulate(
            &g,
            &rate0,
            &b0,
            Scheme::FixedPivot,
            &n0,
            &[1.0],
            Settings::default(),
        )
        .unwrap();
        assert_eq!(run0.states[0], n0);
        // A pivot beyond the fracture table's sizes (4096 primaries) under the Error policy fails up front.
        let too_big = Grid::geometric(4.0 * vp, 1e-9, 2.0).unwrap();
        let err = rates_from_tables(&tables, &mill, &cond(), &too_big)
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("fracture") && err.contains("n_primaries") && err.contains("outside"),
            "{err}"
        );
    }
}

/// A study added to a finished sweep (here: capture) runs only its own cases, and the result is
/// the sweep built in one go; changing a study that already ran is refused.
#[test]
fn adding_a_study_extends_the_sweep() {
    let tmp = tempfile::tempdir().unwrap();
    let cut = CONFIG
        .find("[capture]")
        .expect("the test config has a capture study");
    let without = tmp.path().join("without.toml");
    std::fs::write(&without, &CONFIG[..cut]).unwrap();
    let full = tmp.path().join("full.toml");
    std::fs::write(&full, CONFIG).unwrap();
    let ext = tmp.path().join("extended");
    ok(&comminute(&[
        "tables",
        "build",
        s(&without),
        "--out",
        s(&ext),
        "--quiet",
    ]));
    let o = comminute(&[
        "tables",
        "build",
        s(&full),
        "--out",
        s(&ext),
        "--quiet",
        "--json",
    ]);
    ok(&o);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let added = j["cases_run"].as_u64().unwrap();
    assert_eq!(
        added + j["cases_already_done"].as_u64().unwrap(),
        j["cases_total"].as_u64().unwrap()
    );
    assert_eq!(
        added, 2,
        "only the two capture cases of the test config run"
    );
    let once = tmp.path().join("once");
    ok(&comminute(&[
        "tables",
        "build",
        s(&full),
        "--out",
        s(&once),
        "--quiet",
    ]));
    assert_same(&ext, &once);
    // A changed study that already ran is another sweep.
    let changed = tmp.path().join("changed.toml");
    std::fs::write(&changed, CONFIG.replace("seed = 11", "seed = 12")).unwrap();
    let o = comminute(&["tables", "build", s(&changed), "--out", s(&ext), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another config"));
}

/// Builds config `old` into `DIR/extended`, extends that with config `new` (the JSON summary of
/// the extension is returned), builds `new` in one go into `DIR/once`, and checks that the two
/// directories are the same.
fn extend_and_rebuild(dir: &Path, old: &Path, new: &Path) -> (serde_json::Value, PathBuf, PathBuf) {
    let ext = dir.join("extended");
    ok(&comminute(&[
        "tables",
        "build",
        s(old),
        "--out",
        s(&ext),
        "--quiet",
    ]));
    let o = comminute(&[
        "tables",
        "build",
        s(new),
        "--out",
        s(&ext),
        "--quiet",
        "--json",
    ]);
    ok(&o);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let once = dir.join("once");
    ok(&comminute(&[
        "tables",
        "build",
        s(new),
        "--out",
        s(&once),
        "--quiet",
    ]));
    assert_same(&ext, &once);
    (j, ext, once)
}

/// A compression study for the extension test: 4-primary aggregates closed at 1 m/s.
const COMPRESSION: &str = r#"
[compression]
strength_pa = [1e7]
df = [2.2]
n_primaries = [4]
closure_speed_m_s = [1.0]
strain = [0.2, 0.5, 0.8]
realisations = 2
viscosity_pa_s = 1e-3
dt_fraction = 0.5
"#;

/// Nodes added to the compression axes (before and after the old ones) and a study added in
/// front of it in the case numbering (capture) run only the new cases: the finished compression
/// cases take their new numbers, and the directory equals the sweep built in one go.
#[test]
fn adding_compression_nodes_runs_only_the_new_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let cut = CONFIG.find("[fracture]").unwrap();
    let head = &CONFIG[..cut];
    let capture = &CONFIG[CONFIG.find("[capture]").unwrap()..];
    let old = tmp.path().join("old.toml");
    std::fs::write(&old, format!("{head}{COMPRESSION}")).unwrap();
    let extended = COMPRESSION
        .replace("strength_pa = [1e7]", "strength_pa = [5e6, 1e7]")
        .replace("n_primaries = [4]", "n_primaries = [2, 4]")
        .replace(
            "closure_speed_m_s = [1.0]",
            "closure_speed_m_s = [0.5, 1.0, 2.0]",
        );
    let new = tmp.path().join("new.toml");
    std::fs::write(&new, format!("{head}{capture}{extended}")).unwrap();
    let (j, ext, once) = extend_and_rebuild(tmp.path(), &old, &new);
    // 2 capture cases + 2 x 1 x 2 x 3 x 2 = 24 compression cases, 2 of them done before.
    assert_eq!(j["cases_total"].as_u64(), Some(26));
    assert_eq!(j["cases_already_done"].as_u64(), Some(2));
    assert_eq!(j["cases_run"].as_u64(), Some(24));
    // `settled`: the share of a node's runs that stopped at their monolayer before the strain,
    // recounted from the runs' `strain_reached` in compression_runs.csv.
    let comp = reduced_models::Compression::read(&once).unwrap();
    let (t, cs) = (&comp.table, comp.table.column("settled").unwrap());
    let runs = std::fs::read_to_string(once.join("compression_runs.csv")).unwrap();
    let names: Vec<&str> = runs.lines().next().unwrap().split(',').collect();
    let col = |n: &str| names.iter().position(|h| *h == n).unwrap();
    let rows: Vec<Vec<f64>> = runs
        .lines()
        .skip(1)
        .map(|l| {
            l.split(',')
                .map(|v| v.parse().unwrap_or(f64::NAN))
                .collect()
        })
        .collect();
    let mut seen_settled = false;
    for flat in 0..t.nodes() {
        let idx = t.unflat(flat);
        let at = |d: usize| t.meta.axes[d].points[idx[d]];
        let node: Vec<&Vec<f64>> = rows
            .iter()
            .filter(|r| {
                r[col("strength_pa")] == at(0)
                    && r[col("n_primaries")] == at(2)
                    && r[col("closure_speed_m_s")] == at(3)
                    && r[col("strain")] == at(4)
            })
            .collect();
        let want = node
            .iter()
            .filter(|r| r[col("strain_reached")] < at(4))
            .count() as f64
            / node.len() as f64;
        assert_eq!(t.values(cs)[flat], want, "node {idx:?}");
        seen_settled |= want > 0.0;
    }
    // Dimers lie flat long before 0.8 of their height.
    assert!(seen_settled);
    // show: one line per (bond strength, Df, N, closure speed) node, and the strain plots.
    let plots = tmp.path().join("plots");
    let o = comminute(&["tables", "show", s(&once), "--out", s(&plots), "--json"]);
    ok(&o);
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let nodes = j["compression"].as_array().unwrap();
    assert_eq!(nodes.len(), 2 * 2 * 3);
    assert!(nodes
        .iter()
        .all(|n| (0.0..=1.0).contains(&n["settled_top"].as_f64().unwrap())));
    for p in ["pb_vs_strain.svg", "work_vs_strain.svg"] {
        let svg = std::fs::read_to_string(plots.join(p)).unwrap();
        assert!(svg.starts_with("<svg") && svg.contains("<text"), "{p}");
    }
    // A removed node is another sweep.
    let fewer = tmp.path().join("fewer.toml");
    std::fs::write(
        &fewer,
        format!(
            "{head}{capture}{}",
            extended.replace("[0.5, 1.0, 2.0]", "[0.5, 2.0]")
        ),
    )
    .unwrap();
    let o = comminute(&["tables", "build", s(&fewer), "--out", s(&ext), "--quiet"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("another config"));
}

/// A capture study replaced by one with a sliding axis and sampling to a precision (in a sweep
/// with a compression study after it): only the capture cases run again, the compression cases
/// keep their records under their new numbers, the directory equals the sweep built in one go,
/// and the capture table has the sixth axis.
#[test]
fn replacing_the_capture_study_reruns_only_its_cases() {
    let tmp = tempfile::tempdir().unwrap();
    let cut = CONFIG.find("[fracture]").unwrap();
    let head = &CONFIG[..cut];
    let capture = &CONFIG[CONFIG.find("[capture]").unwrap()..];
    let old = tmp.path().join("old.toml");
    std::fs::write(&old, format!("{head}{capture}{COMPRESSION}")).unwrap();
    let sliding = capture.replace(
        "samples = 32",
        "sliding_ratio = [0.0, 2.0, 8.0]\nsamples = 4000\nprecision = 0.2",
    );
    let new = tmp.path().join("new.toml");
    std::fs::write(&new, format!("{head}{sliding}{COMPRESSION}")).unwrap();
    let (j, ext, _) = extend_and_rebuild(tmp.path(), &old, &new);
    // 2 x 3 capture cases + 2 compression cases, the 2 compression cases done before.
    assert_eq!(j["cases_total"].as_u64(), Some(8));
    assert_eq!(j["cases_already_done"].as_u64(), Some(2));
    assert_eq!(j["cases_run"].as_u64(), Some(6));
    let cap = reduced_models::CaptureProbability::read(&ext).unwrap();
    assert!(cap.has_sliding());
    let p0 = cap
        .p_s_sliding(
            1.0,
            1e-4,
            2e-6,
            2.2,
            1e-3,
            0.0,
            reduced_models::OutOfRange::Error,
        )
        .unwrap();
    assert_eq!(
        p0,
        cap.p_s(
            1.0,
            1e-4,
            2e-6,
            2.2,
            1e-3,
            reduced_models::OutOfRange::Error
        )
        .unwrap()
    );
}
