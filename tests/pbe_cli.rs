//! `comminute pbe` from the outside: the documented example, outputs, and bad input (exit 2,
//! a message naming the file, line, field or flag and the value, no output left behind).

use std::path::PathBuf;
use std::process::{Command, Output};

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("run comminute")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("comminute-pbe-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON document on stdout")
}

/// Exit status 2 and every `needles` in the message.
fn rejects(args: &[&str], needles: &[&str]) {
    let o = comminute(args);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
    for n in needles {
        assert!(err.contains(n), "{args:?}: '{n}' not in: {err}");
    }
    assert!(!err.contains("panicked"), "{err}");
}

#[test]
fn documented_example_prints_m0_and_m1() {
    let base = [
        "pbe",
        "--rate",
        "power:k=1,a=1",
        "--breakage",
        "binary-uniform",
        "--times",
        "0.5,1,2",
        "--grid-ratio",
        "1.19",
        "--scheme",
        "fixed-pivot",
        "--json",
    ];
    for initial in ["exp", "delta:x=1"] {
        let mut args = base.to_vec();
        args.extend(["--initial", initial]);
        let v = json(&comminute(&args));
        let times = v["times"].as_array().unwrap();
        assert_eq!(times.len(), 3);
        for (rec, t) in times.iter().zip([0.5, 1.0, 2.0]) {
            let m0 = rec["m0"].as_f64().unwrap();
            let m1 = rec["m1"].as_f64().unwrap();
            // M0 = 1 + t for both starts (S = x, b = 2/y); the scheme is exact for M0 here up
            // to the integrator tolerance 1e-6 and the number below the first pivot.
            assert!(
                (m0 - (1.0 + t)).abs() < 1e-5 * (1.0 + t),
                "{initial} t {t}: {m0}"
            );
            // Unit mass for both starts, conserved to round-off.
            assert!((m1 - 1.0).abs() < 1e-12, "{initial} t {t}: {m1}");
            assert!(rec["m0_rel_error"].as_f64().unwrap().abs() < 1e-5);
        }
    }
}

#[test]
fn out_dir_holds_csv_json_and_svg() {
    let d = scratch("out");
    let csv = d.join("feed.csv");
    std::fs::write(&csv, "size_um,mass_fraction\n10,0.25\n20,0.5\n40,0.25\n").unwrap();
    let out = d.join("run");
    let spec = format!("csv:{}", csv.display());
    let v = json(&comminute(&[
        "pbe",
        "--rate",
        "power:k=1e12,a=0.6667",
        "--initial",
        &spec,
        "--times",
        "1,10,100",
        "--specific-power",
        "500",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    // E_m = P_m t: 500 W/kg for 100 s is 50 kJ/kg.
    assert_eq!(v["times"][2]["specific_energy_kj_kg"].as_f64(), Some(50.0));
    let moments = std::fs::read_to_string(out.join("moments.csv")).unwrap();
    assert!(moments.starts_with("t_s,m0,m1,x10,x50,x90,d10_um,d50_um,d90_um,specific_energy_kj_kg"));
    for f in ["psd.csv", "moments.csv", "summary.json", "q3.svg"] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    let d50: Vec<f64> = v["times"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["d50_um"].as_f64().unwrap())
        .collect();
    // Breakage only makes particles finer: d50 falls with time and starts below the feed's 40.
    assert!(
        d50[0] < 40.0 && d50[1] < d50[0] && d50[2] < d50[1],
        "{d50:?}"
    );
    let psd = std::fs::read_to_string(out.join("psd.csv")).unwrap();
    assert!(psd.starts_with("t_s,class,x_m3,d_um,number,mass_fraction,Q3,q3_per_ln_x"));
    let svg = std::fs::read_to_string(out.join("q3.svg")).unwrap();
    assert!(svg.contains("<svg") && svg.contains("t = 100 s"));
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn single_class_grid_keeps_its_particle() {
    // One class: fragments can only go back into it, mass-preserving, so nothing changes.
    let v = json(&comminute(&[
        "pbe",
        "--initial",
        "delta:x=1",
        "--x-min",
        "1",
        "--x-max",
        "1",
        "--times",
        "1,10",
        "--json",
    ]));
    assert_eq!(v["grid"]["classes"].as_u64(), Some(1));
    for rec in v["times"].as_array().unwrap() {
        assert_eq!(rec["m0"].as_f64(), Some(1.0));
        assert_eq!(rec["m1"].as_f64(), Some(1.0));
    }
}

#[test]
fn bad_input_exits_2_and_writes_nothing() {
    let d = scratch("bad");
    let write = |name: &str, text: &str| {
        let p = d.join(name);
        std::fs::write(&p, text).unwrap();
        format!("csv:{}", p.display())
    };
    let out = d.join("never");
    let out_s = out.to_str().unwrap();
    let cases: Vec<(String, Vec<&str>)> = vec![
        (
            write("sum.csv", "size_um,mass_fraction\n10,0.5\n20,0.4\n"),
            vec!["sum.csv", "0.9", "tolerance 0.001"],
        ),
        (
            write("neg.csv", "size_um,mass_fraction\n10,0.5\n-20,0.5\n"),
            vec!["neg.csv", "line 3", "size_um", "-20"],
        ),
        (
            write("nan.csv", "size_um,mass_fraction\n10,NaN\n20,1\n"),
            vec!["nan.csv", "line 2", "mass_fraction", "NaN"],
        ),
        (
            write("negf.csv", "size_um,mass_fraction\n10,1.5\n20,-0.5\n"),
            vec!["negf.csv", "line 3", "mass_fraction", "-0.5"],
        ),
        (
            write("empty.csv", "size_um,mass_fraction\n"),
            vec!["empty.csv", "no data rows"],
        ),
        (
            write("cols.csv", "size_um,mass_fraction\n10,0.5,3\n"),
            vec!["cols.csv", "line 2", "2 fields"],
        ),
    ];
    for (spec, needles) in &cases {
        rejects(
            &["pbe", "--initial", spec, "--times", "1", "--out", out_s],
            needles,
        );
        assert!(!out.exists(), "{spec}: output written");
    }
    let flags: &[(&[&str], &[&str])] = &[
        (&["--grid-ratio", "1"], &["--grid-ratio", "1"]),
        (&["--grid-ratio", "0.5"], &["--grid-ratio", "0.5"]),
        (&["--x-min", "2", "--x-max", "1"], &["empty grid"]),
        (&["--rate", "quadratic:k=1"], &["--rate", "quadratic"]),
        (&["--breakage", "ternary"], &["--breakage", "ternary"]),
        (&["--scheme", "moving-pivot"], &["--scheme", "moving-pivot"]),
        (&["--initial", "gauss"], &["--initial", "gauss"]),
        (
            &["--initial", "delta:x=-1"],
            &["--initial", "x must be > 0"],
        ),
        (
            &["--initial", "lognormal:x50=10,sigma=40"],
            &["--initial", "sigma <= 3"],
        ),
        (&["--tol", "0"], &["--tol", "0"]),
        (&["--order", "9"], &["--order", "9"]),
        (&["--specific-power=-1"], &["--specific-power", "-1"]),
        (&["--times", "2,1"], &["--times", "1"]),
    ];
    for (extra, needles) in flags {
        let mut args = vec!["pbe", "--out", out_s];
        if !extra.contains(&"--times") {
            args.extend(["--times", "1"]);
        }
        args.extend_from_slice(extra);
        rejects(&args, needles);
        assert!(!out.exists(), "{extra:?}: output written");
    }
    let missing = d.join("missing.csv");
    rejects(
        &[
            "pbe",
            "--initial",
            &format!("csv:{}", missing.display()),
            "--times",
            "1",
        ],
        &["missing.csv"],
    );
    let _ = std::fs::remove_dir_all(&d);
}

#[test]
fn a_rate_that_breaks_nothing_is_named_in_a_warning() {
    // k = 1e-3 per m^3 on a lognormal start of 5 um: S <= 5e-16 1/s, nothing breaks in 600 s.
    let o = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args([
            "pbe",
            "--rate",
            "power:k=1e-3,a=1",
            "--initial",
            "lognormal:x50=5,sigma=0.5",
            "--times",
            "60,600",
            "--json",
        ])
        .output()
        .unwrap();
    assert!(o.status.success());
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let w = v["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(w.contains("power:k=0.001,a=1") && w.contains("m^3"), "{w}");
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning: --rate"));
    // The analytic case (S = x, exp start) breaks: no warning.
    let o = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(["pbe", "--times", "1", "--json"])
        .output()
        .unwrap();
    let v: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert!(v["warnings"].as_array().unwrap().is_empty());
}
