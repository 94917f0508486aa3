//! `comminute fracture` from the outside: outputs, JSON, and bad input (exit 2, no output).

use std::process::{Command, Output};

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("the comminute binary runs")
}

#[test]
fn runs_orientations_and_writes_records() {
    let tmp = tempfile::tempdir().unwrap();
    let agg = tmp.path().join("agg");
    let o = comminute(&[
        "aggregate",
        "--df",
        "2.1",
        "--kf",
        "1.3",
        "-n",
        "40",
        "--radius",
        "5e-4",
        "--quiet",
        "--out",
        agg.to_str().unwrap(),
    ]);
    assert!(o.status.success());
    let out = tmp.path().join("fr");
    let file = agg.join("aggregate_0000.csv");
    let o = comminute(&[
        "fracture",
        "--aggregate",
        file.to_str().unwrap(),
        "--runs",
        "2",
        "--bead-diameter",
        "5e-3",
        "--velocity",
        "1",
        "--vtk",
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    assert_eq!(j["runs"].as_array().unwrap().len(), 2);
    // The ParaView end state labels every primary with its fragment, heaviest first: the
    // label counts are the fragment sizes of run_KKKK_fragments.csv (equal primaries, so the
    // mass order is the size order).
    for k in 0..2 {
        let vtp = std::fs::read(out.join(format!("run_{k:04}_end.vtp"))).unwrap();
        let labels = comminute::io::vtp::read_array(&vtp, "fragment").unwrap();
        assert_eq!(labels.len(), 40);
        let mut counts = vec![0usize; labels.iter().fold(0.0f64, |a, &b| a.max(b)) as usize + 1];
        labels.iter().for_each(|&f| counts[f as usize] += 1);
        let csv = std::fs::read_to_string(out.join(format!("run_{k:04}_fragments.csv"))).unwrap();
        let sizes: Vec<usize> = csv
            .lines()
            .skip(1)
            .map(|l| l.split(',').nth(1).unwrap().parse().unwrap())
            .collect();
        assert_eq!(counts, sizes, "run {k}");
        assert_eq!(
            comminute::io::vtp::read_array(&vtp, "radius_m").unwrap(),
            vec![5e-4; 40]
        );
    }
    assert_eq!(j["primaries"], 40);
    // Every run's energy budget closes (1 %, the tolerance for a damped impact).
    assert!(j["max_energy_residual"].as_f64().unwrap() < 0.01);
    for f in [
        "runs.csv",
        "summary.json",
        "force_closure.svg",
        "run_0000_timeseries.csv",
        "run_0001_fragments.csv",
    ] {
        assert!(out.join(f).exists(), "{f}");
    }
    let runs = std::fs::read_to_string(out.join("runs.csv")).unwrap();
    assert_eq!(runs.lines().count(), 3);
}

#[test]
fn bad_input_exits_2_naming_the_file_field_and_value() {
    let tmp = tempfile::tempdir().unwrap();
    let bad_nan = tmp.path().join("nan.csv");
    std::fs::write(&bad_nan, "x,y,z,r\n0,0,0,1e-3\n2e-3,0,NaN,1e-3\n").unwrap();
    let bad_r = tmp.path().join("neg.csv");
    std::fs::write(&bad_r, "x,y,z,r\n0,0,0,-1e-3\n").unwrap();
    let good = tmp.path().join("good.csv");
    std::fs::write(&good, "x,y,z,r\n0,0,0,1e-3\n2e-3,0,0,1e-3\n").unwrap();
    let out = tmp.path().join("never");
    let o_s = out.to_str().unwrap();
    let cases: Vec<(Vec<&str>, &str)> = vec![
        (
            vec!["--aggregate", "/nonexistent/agg.csv"],
            "/nonexistent/agg.csv",
        ),
        (
            vec!["--aggregate", bad_nan.to_str().unwrap()],
            "line 3, field 'z'",
        ),
        (
            vec!["--aggregate", bad_r.to_str().unwrap()],
            "field 'r': radius -0.001",
        ),
        (
            vec![
                "--aggregate",
                good.to_str().unwrap(),
                "--dt-fraction",
                "1.5",
            ],
            "--dt-fraction 1.5",
        ),
        (
            vec!["--aggregate", good.to_str().unwrap(), "--velocity", "-1"],
            "--velocity = -1",
        ),
        (
            vec![
                "--aggregate",
                good.to_str().unwrap(),
                "--bead-diameter",
                "0",
            ],
            "--bead-diameter = 0",
        ),
        (
            vec!["--aggregate", good.to_str().unwrap(), "--runs", "0"],
            "--runs 0",
        ),
    ];
    for (args, expect) in cases {
        let mut all = vec!["fracture"];
        all.extend(args.iter().copied());
        all.extend(["--out", o_s]);
        let o = comminute(&all);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(
            err.contains(expect),
            "{args:?}: should name {expect:?}: {err}"
        );
        assert!(!out.exists(), "{args:?}: output written");
    }
}

#[test]
fn shear_flow_mode_runs_and_closes_its_budget() {
    let tmp = tempfile::tempdir().unwrap();
    let agg = tmp.path().join("agg.csv");
    // A bonded triplet of micron spheres in a row, in simple shear: the flow stretches and turns it.
    std::fs::write(
        &agg,
        "x,y,z,r\n0,0,0,1e-6\n2e-6,0,0,1e-6\n4e-6,2e-6,0,1e-6\n",
    )
    .unwrap();
    std::fs::write(&agg, "x,y,z,r\n0,0,0,1e-6\n2e-6,0,0,1e-6\n4e-6,0,0,1e-6\n").unwrap();
    let out = tmp.path().join("shear");
    let o = comminute(&[
        "fracture",
        "--aggregate",
        agg.to_str().unwrap(),
        "--mode",
        "shear",
        "--rate",
        "1e5",
        "--duration",
        "2e-5",
        "--viscosity",
        "1e-3",
        "--runs",
        "2",
        "--json",
        "--quiet",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    // The flow did work on the aggregate, and the budget (fluid work in, damping out) closes.
    assert!(j["runs"][0]["energy_absorbed_j"].as_f64().unwrap() > 0.0);
    assert!(j["max_energy_residual"].as_f64().unwrap() < 0.01);
}
