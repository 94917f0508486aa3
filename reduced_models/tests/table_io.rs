//! Round trip, interpolation accuracy and the load-time checks of the table format.

use reduced_models::functions::{FractureProbability, StressEnergyDistribution, FRACTURE};
use reduced_models::table::{Expect, Parameter};
use reduced_models::{Axis, Column, FitRecord, OutOfRange, Provenance, Table, TableError};
use std::path::Path;

fn prov() -> Provenance {
    Provenance::now(
        "test",
        "0",
        Some("abc".into()),
        serde_json::json!({"k": 1}),
        vec![7],
    )
}

/// f(u, w) with u = ln(e), w = df: smooth, with known second derivatives.
fn known(e: f64, df: f64) -> f64 {
    (0.7 * e.ln()).sin() * (0.5 * df).exp()
}

fn sample_table() -> Table {
    let e: Vec<f64> = (0..9).map(|i| 1e-12 * 10f64.powf(0.5 * i as f64)).collect();
    let df = vec![1.8, 2.0, 2.2, 2.4, 2.6];
    let mut t = Table::new(
        "sample",
        "a known function on a log x linear grid",
        vec![
            Axis::new("stress_energy", "J", e.clone(), true),
            Axis::new("df", "1", df.clone(), false),
        ],
        vec![
            Column::new("f", "1", "sin(0.7 ln E) exp(df/2)"),
            Column::new("g", "J", "E (an irrational column for the round trip)"),
        ],
        prov(),
    )
    .unwrap();
    for (i, &ei) in e.iter().enumerate() {
        for (j, &dj) in df.iter().enumerate() {
            t.set(0, &[i, j], known(ei, dj));
            t.set(1, &[i, j], ei * std::f64::consts::PI / 3.0);
        }
    }
    t
}

#[test]
fn round_trip_is_bit_identical() {
    let dir = tempfile::tempdir().unwrap();
    let mut t = sample_table();
    t.set(1, &[0, 0], f64::NAN);
    t.meta.samples = Some("runs.csv".into());
    t.meta.fits.push(FitRecord {
        along: "stress_energy".into(),
        node: vec![0],
        at: vec![1.8],
        form: "lognormal".into(),
        parameters: vec![Parameter {
            name: "median".into(),
            unit: "J".into(),
            value: 1.234e-10,
            ci95: [1e-10, 1.5e-10],
        }],
        samples: 10,
        log_likelihood: -3.2,
        aic: 10.4,
        alternatives: vec![],
        goodness: serde_json::json!({"deviance": 1.5}),
        note: None,
    });
    t.write(dir.path()).unwrap();
    let back = Table::read_files(
        &dir.path().join("sample.csv"),
        &dir.path().join("sample.json"),
    )
    .unwrap();
    assert_eq!(back.meta, t.meta);
    for c in 0..2 {
        for (a, b) in t.values(c).iter().zip(back.values(c)) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
    }
    // The CSV is long format: a header (units in the names) and one row per node.
    let csv = std::fs::read_to_string(dir.path().join("sample.csv")).unwrap();
    assert_eq!(csv.lines().next().unwrap(), "stress_energy_j,df,f,g_j");
    assert_eq!(csv.lines().count(), 1 + 9 * 5);
}

#[test]
fn interpolation_exact_at_nodes_and_within_the_bound_between() {
    let t = sample_table();
    let e = t.meta.axes[0].points.clone();
    let df = t.meta.axes[1].points.clone();
    for &ei in &e {
        for &dj in &df {
            let v = t.interpolate(0, &[ei, dj], OutOfRange::Error).unwrap();
            assert_eq!(v, known(ei, dj), "node ({ei}, {dj})");
        }
    }
    // Error bound of multilinear interpolation: sum_d h_d^2/8 max|f_dd| with u = ln E
    // (h = 0.5 ln 10, f_uu <= 0.49 e^{0.5 df}) and df (h = 0.2, f_ww <= 0.25 e^{0.5 df}).
    let hu = 0.5 * 10f64.ln();
    let bound = |dfv: f64| {
        let s = (0.5 * (dfv + 0.2)).exp();
        hu * hu / 8.0 * 0.49 * s + 0.2 * 0.2 / 8.0 * 0.25 * s
    };
    let mut worst = 0.0f64;
    for k in 0..400 {
        let u = (1e-12f64).ln() + (k as f64 * 0.618_034).fract() * 8.0 * 0.5 * 10f64.ln();
        let w = 1.8 + (k as f64 * 0.414_214).fract() * 0.8;
        let v = t.interpolate(0, &[u.exp(), w], OutOfRange::Error).unwrap();
        let err = (v - known(u.exp(), w)).abs();
        assert!(
            err <= bound(w),
            "at ({}, {w}): error {err} > bound {}",
            u.exp(),
            bound(w)
        );
        worst = worst.max(err / bound(w));
    }
    // The bound is not vacuous: the worst point uses a fair share of it.
    assert!(worst > 0.2, "worst error / bound = {worst}");
}

#[test]
fn out_of_range_policies() {
    let t = sample_table();
    let below = 1e-13;
    match t.interpolate(0, &[below, 2.0], OutOfRange::Error) {
        Err(TableError::OutOfRange { axis, .. }) => assert_eq!(axis, "stress_energy"),
        other => panic!("{other:?}"),
    }
    let clamped = t.interpolate(0, &[below, 2.0], OutOfRange::Clamp).unwrap();
    assert_eq!(clamped, known(1e-12, 2.0));
    // Linear continuation of the edge cell in ln E.
    let ex = t
        .interpolate(0, &[below, 2.0], OutOfRange::Extrapolate)
        .unwrap();
    let (f0, f1) = (known(1e-12, 2.0), known(1e-12 * 10f64.sqrt(), 2.0));
    let tpar = (below / 1e-12).ln() / (0.5 * 10f64.ln());
    assert!((ex - (f0 + tpar * (f1 - f0))).abs() < 1e-12);
    assert!(t.interpolate(0, &[-1.0, 2.0], OutOfRange::Clamp).is_err());
}

#[test]
fn missing_axis_and_unit_mismatch_name_file_and_field() {
    let dir = tempfile::tempdir().unwrap();
    let t = sample_table();
    t.write(dir.path()).unwrap();
    let want = Expect {
        axes: &[("stress_energy", "J"), ("df", "1")],
        columns: &[("f", "1")],
    };
    assert!(Table::read(dir.path(), "sample", &want).is_ok());
    let bad_unit = Expect {
        axes: &[("stress_energy", "eV"), ("df", "1")],
        columns: &[],
    };
    let e = Table::read(dir.path(), "sample", &bad_unit).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("sample.json") && msg.contains("stress_energy") && msg.contains("eV"),
        "{msg}"
    );
    let missing = Expect {
        axes: &[("stress_energy", "J"), ("df", "1"), ("n_primaries", "1")],
        columns: &[],
    };
    let msg = Table::read(dir.path(), "sample", &missing)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("missing axis 'n_primaries'") && msg.contains("sample.json"),
        "{msg}"
    );
    // A CSV without one of the sidecar's axis columns.
    let csv = std::fs::read_to_string(dir.path().join("sample.csv")).unwrap();
    let cut: String = csv
        .lines()
        .map(|l| l.split_once(',').unwrap().1.to_string() + "\n")
        .collect();
    std::fs::write(dir.path().join("sample.csv"), cut).unwrap();
    let msg = Table::read(dir.path(), "sample", &want)
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("sample.csv") && msg.contains("missing axis 'stress_energy'"),
        "{msg}"
    );
    // A column unit in the sidecar edited to another unit.
    t.write(dir.path()).unwrap();
    let js = std::fs::read_to_string(dir.path().join("sample.json")).unwrap();
    std::fs::write(
        dir.path().join("sample.json"),
        js.replacen(
            "\"unit\": \"1\",\n      \"description\": \"sin",
            "\"unit\": \"m\",\n      \"description\": \"sin",
            1,
        ),
    )
    .unwrap();
    let msg = Table::read(dir.path(), "sample", &want)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("field 'f'") && msg.contains("'m'"), "{msg}");
}

#[test]
fn fracture_probability_blends_the_fitted_curves() {
    let dir = tempfile::tempdir().unwrap();
    let se: Vec<f64> = (0..5).map(|i| 1e-13 * 10f64.powi(i)).collect();
    let mut t = Table::new(
        "fracture",
        "synthetic",
        vec![
            Axis::new("bond_strength", "Pa", vec![1e6], true),
            Axis::new("df", "1", vec![1.8, 2.6], false),
            Axis::new("n_primaries", "1", vec![64.0], true),
            Axis::new("stress_energy", "J", se.clone(), true),
        ],
        FRACTURE
            .columns
            .iter()
            .map(|(n, u)| Column::new(n, u, ""))
            .collect(),
        prov(),
    )
    .unwrap();
    t.meta.extra = serde_json::json!({"primary_radius_m": 1e-7, "primary_density_kg_m3": 2500.0});
    for (j, median) in [(0usize, 1e-11), (1, 1e-10)] {
        t.meta.fits.push(FitRecord {
            along: "stress_energy".into(),
            node: vec![0, j, 0],
            at: vec![1e6, [1.8, 2.6][j], 64.0],
            form: "lognormal".into(),
            parameters: vec![
                Parameter {
                    name: "median".into(),
                    unit: "J".into(),
                    value: median,
                    ci95: [0.0; 2],
                },
                Parameter {
                    name: "sigma".into(),
                    unit: "1".into(),
                    value: 0.5,
                    ci95: [0.0; 2],
                },
            ],
            samples: 1,
            log_likelihood: 0.0,
            aic: 0.0,
            alternatives: vec![],
            goodness: serde_json::Value::Null,
            note: None,
        });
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
    t.write(dir.path()).unwrap();
    let fp = FractureProbability::read(dir.path()).unwrap();
    let p = |e: f64, df: f64| fp.p_b(e, 64.0, df, 1e6, OutOfRange::Error).unwrap();
    assert!((p(1e-11, 1.8) - 0.5).abs() < 1e-12);
    assert!((p(1e-10, 2.6) - 0.5).abs() < 1e-12);
    // Half way in df: the mean of the two curves.
    let mid = 0.5 * (fp.form([0, 0, 0]).cdf(3e-11) + fp.form([0, 1, 0]).cdf(3e-11));
    assert!((p(3e-11, 2.2) - mid).abs() < 1e-12);
    assert!(fp.p_b(1e-14, 64.0, 2.0, 1e6, OutOfRange::Error).is_err());
    let ex = fp
        .p_b(1e-14, 64.0, 1.8, 1e6, OutOfRange::Extrapolate)
        .unwrap();
    assert!(ex > 0.0 && ex < 1e-5);
    let e50 = fp
        .e50_j(64.0, 1.8, 1e6, OutOfRange::Error)
        .unwrap()
        .unwrap();
    assert!((e50 / 1e-11 - 1.0).abs() < 1e-9);
    // n of a volume: 64 primaries of 100 nm.
    let v = 64.0 * 4.0 / 3.0 * std::f64::consts::PI * 1e-21;
    assert!((fp.n_of_volume(v) - 64.0).abs() < 1e-9);
}

fn write(p: &Path, s: &str) {
    std::fs::write(p, s).unwrap();
}

#[test]
fn stress_energy_reader() {
    let dir = tempfile::tempdir().unwrap();
    write(
        &dir.path().join("stress_energy.csv"),
        "e_lo_j,e_hi_j,count,rate_per_s\n1e-9,1e-8,10,1000\n1e-8,1e-7,5,500\n",
    );
    write(
        &dir.path().join("summary.json"),
        r#"{"scene": {"chamber_volume_m3": 2e-4, "beads": {"bead_diameter_m": 1e-3, "bead_density_kg_m3": 6000}}}"#,
    );
    let s = StressEnergyDistribution::read(dir.path()).unwrap();
    assert_eq!(s.bins.len(), 2);
    assert!((s.frequency_per_m3_s(0) - 1000.0 / 2e-4).abs() < 1e-6);
    assert!((s.bins[0].energy_j() - 1e-9 * 10f64.sqrt()).abs() < 1e-20);
    // 1/2 (m/2) v^2 = SE.
    let m = s.bead_mass_kg();
    let v = s.velocity_m_s(1);
    assert!((0.25 * m * v * v / s.bins[1].energy_j() - 1.0).abs() < 1e-12);
    write(
        &dir.path().join("stress_energy.csv"),
        "e_lo_j,e_hi_j,count\n1e-9,1e-8,10\n",
    );
    let msg = StressEnergyDistribution::read(dir.path())
        .unwrap_err()
        .to_string();
    assert!(
        msg.contains("stress_energy.csv") && msg.contains("rate_per_s"),
        "{msg}"
    );
    write(
        &dir.path().join("stress_energy.csv"),
        "e_lo_j,e_hi_j,count,rate_per_s\n1e-9,1e-8,10,NaN\n",
    );
    let msg = StressEnergyDistribution::read(dir.path())
        .unwrap_err()
        .to_string();
    assert!(msg.contains("rate_per_s (line 2)"), "{msg}");
}

#[test]
fn tables_with_bare_header_names_still_read() {
    // Tables written before the units were in the CSV header name their columns bare.
    let t = sample_table();
    let dir = tempfile::tempdir().unwrap();
    t.write(dir.path()).unwrap();
    let p = dir.path().join("sample.csv");
    let text = std::fs::read_to_string(&p).unwrap();
    let bare = text.replacen("stress_energy_j,df,f,g_j", "stress_energy,df,f,g", 1);
    assert_ne!(bare, text);
    std::fs::write(&p, bare).unwrap();
    let back = Table::read_files(&p, &dir.path().join("sample.json")).unwrap();
    for c in 0..2 {
        for (a, b) in t.values(c).iter().zip(back.values(c)) {
            assert!(a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan()));
        }
    }
}
