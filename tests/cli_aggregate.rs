//! `comminute aggregate` from the outside: files, summary, exit codes, no partial output.

use std::path::Path;
use std::process::{Command, Output};

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("the comminute binary runs")
}

fn out_arg(dir: &Path) -> String {
    dir.to_string_lossy().into_owned()
}

#[test]
fn writes_aggregates_contacts_and_summary() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("agg");
    let o = comminute(&[
        "aggregate",
        "--df",
        "1.8",
        "--kf",
        "1.3",
        "-n",
        "60,120",
        "--count",
        "2",
        "--seed",
        "4",
        "--radius",
        "2e-7",
        "--vtk",
        "--json",
        "--quiet",
        "--out",
        &out_arg(&dir),
    ]);
    assert!(
        o.status.success(),
        "stderr: {}",
        String::from_utf8_lossy(&o.stderr)
    );
    let json: serde_json::Value =
        serde_json::from_slice(&o.stdout).expect("--json prints one JSON document");
    assert_eq!(json["ensemble"]["generated"], 4);
    // Two sizes: the ensemble fit of Df and kf is defined; the law holds per aggregate, so the
    // fit recovers the targets (tolerance 2 %: four points, exact law on each).
    let df = json["ensemble"]["fitted_df"].as_f64().unwrap();
    let kf = json["ensemble"]["fitted_kf"].as_f64().unwrap();
    assert!(
        (df / 1.8 - 1.0).abs() < 0.02 && (kf / 1.3 - 1.0).abs() < 0.02,
        "fit {df} {kf}"
    );
    for k in 0..4 {
        let csv = std::fs::read_to_string(dir.join(format!("aggregate_{k:04}.csv"))).unwrap();
        let mut lines = csv.lines();
        assert_eq!(lines.next(), Some("x_m,y_m,z_m,r_m"));
        let n = if k < 2 { 60 } else { 120 };
        assert_eq!(lines.clone().count(), n);
        let r: f64 = lines
            .next()
            .unwrap()
            .split(',')
            .nth(3)
            .unwrap()
            .parse()
            .unwrap();
        assert_eq!(r, 2e-7, "monodisperse radius from --radius");
        let contacts = std::fs::read_to_string(dir.join(format!("contacts_{k:04}.csv"))).unwrap();
        assert!(contacts.starts_with("i,j\n"));
        // A connected aggregate of n primaries has at least n - 1 contacts.
        assert!(contacts.lines().count() > n - 1);
        assert!(dir.join(format!("aggregate_{k:04}.vtk")).exists());
    }
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["target"]["df"], 1.8);
    assert!(
        summary["aggregates"][0]["characterisation"]["rg_m"]
            .as_f64()
            .unwrap()
            > 0.0
    );
    // No temporary directory left behind.
    let leftovers: Vec<_> = std::fs::read_dir(tmp.path())
        .unwrap()
        .filter_map(|e| e.ok())
        .filter(|e| e.file_name().to_string_lossy().starts_with('.'))
        .collect();
    assert!(leftovers.is_empty(), "temporary files left: {leftovers:?}");
}

#[test]
fn bad_input_exits_2_with_the_flag_and_value_and_writes_nothing() {
    let tmp = tempfile::tempdir().unwrap();
    let dir = tmp.path().join("never");
    let cases: &[(&[&str], &str)] = &[
        (&["--df", "3.2", "--kf", "1.3", "-n", "100"], "--df = 3.2"),
        (&["--df", "NaN", "--kf", "1.3", "-n", "100"], "--df = NaN"),
        (&["--df", "1.8", "--kf", "0", "-n", "100"], "--kf = 0"),
        (&["--df", "1.8", "--kf", "-1", "-n", "100"], "--kf = -1"),
        (&["--df", "1.8", "--kf", "1.3", "-n", "0"], "-n = 0"),
        (
            &[
                "--df", "1.8", "--kf", "1.3", "-n", "10", "--radius", "-1e-7",
            ],
            "--radius = -0.0000001",
        ),
        (
            &["--df", "1.8", "--kf", "1.3", "-n", "10", "--count", "0"],
            "--count 0",
        ),
        (
            &["--df", "3.0", "--kf", "2.5", "-n", "500"],
            "geometrically impossible",
        ),
        (&["--df", "1.8", "--kf", "1.3", "-n", "ten"], "ten"),
    ];
    for (args, expect) in cases {
        let mut all = vec!["aggregate"];
        all.extend_from_slice(args);
        let out = out_arg(&dir);
        all.extend_from_slice(&["--out", &out]);
        let o = comminute(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(expect),
            "{args:?}: message should name {expect:?}: {err}"
        );
        assert!(!err.contains("panicked"), "{args:?}: {err}");
        assert!(!dir.exists(), "{args:?}: output written despite the error");
    }
}

#[test]
fn help_is_there_for_every_subcommand() {
    for sub in [
        &["aggregate", "--help"][..],
        &["bench", "aggregates", "--help"],
        &["--help"],
    ] {
        let o = comminute(sub);
        assert!(o.status.success(), "{sub:?}");
        assert!(!o.stdout.is_empty());
    }
    let o = comminute(&["aggregate", "--help"]);
    let text = String::from_utf8_lossy(&o.stdout);
    assert!(
        text.contains("[default: 0.0000001]"),
        "the help states the default radius: {text}"
    );
}
