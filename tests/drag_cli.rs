//! `comminute drag` input errors: exit status 2, a message naming the problem, no panic.

use std::process::Command;

fn run(args: &[&str]) -> (i32, String, String) {
    let out = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("runs");
    (
        out.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&out.stdout).into_owned(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

fn tmp(name: &str, text: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("comminute-drag-cli-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p
}

#[test]
fn bad_input_exits_2_with_a_clear_message() {
    let nan = tmp("nan.csv", "x,y,z,r\n0,0,0,1e-7\n2e-7,NaN,0,1e-7\n");
    let neg = tmp("neg.csv", "x,y,z,r\n0,0,0,-1e-7\n");
    let text = tmp("text.csv", "x,y,z,r\n0,0,zero,1e-7\n");
    let good = tmp("good.csv", "x,y,z,r\n0,0,0,1e-7\n2e-7,0,0,1e-7\n");
    let cases: Vec<(Vec<String>, &str)> = vec![
        (
            vec!["--aggregate".into(), "/nonexistent/agg.csv".into()],
            "/nonexistent/agg.csv",
        ),
        (
            vec!["--aggregate".into(), nan.display().to_string()],
            "line 3: field 'y' = 'NaN'",
        ),
        (
            vec!["--aggregate".into(), neg.display().to_string()],
            "line 2: field 'r' = -0.0000001",
        ),
        (
            vec!["--aggregate".into(), text.display().to_string()],
            "field 'z' = 'zero'",
        ),
        (
            vec!["--sphere-array".into(), "--resolution".into(), "1.5".into()],
            "--resolution 1.5",
        ),
        (
            vec!["--sphere-array".into(), "--tau".into(), "0.5".into()],
            "--tau 0.5",
        ),
        (
            vec!["--sphere-array".into(), "--phi".into(), "0.6".into()],
            "--phi 0.6",
        ),
        (vec!["--doublet".into(), "--gap=-1".into()], "--gap -1"),
        (
            vec!["--doublet".into(), "--correction".into(), "hasimoto".into()],
            "--correction",
        ),
        (
            vec!["--sphere-array".into(), "--steady-tol".into(), "2".into()],
            "--steady-tol 2",
        ),
        (
            vec!["--sphere-array".into(), "--viscosity=-1".into()],
            "--viscosity -1",
        ),
        (
            vec!["--sphere".into(), "--box".into(), "1.5".into()],
            "cannot hold a sphere",
        ),
        (
            vec!["--doublet".into(), "--box".into(), "3".into()],
            "--box 3",
        ),
        (
            vec![
                "--aggregate".into(),
                good.display().to_string(),
                "--box".into(),
                "0.5".into(),
            ],
            "--box 0.5",
        ),
    ];
    for (args, want) in cases {
        let mut a: Vec<&str> = vec!["drag"];
        a.extend(args.iter().map(|s| s.as_str()));
        let (code, _out, err) = run(&a);
        assert_eq!(code, 2, "{a:?}: exit {code}, stderr {err}");
        assert!(err.contains(want), "{a:?}: stderr {err:?} lacks {want:?}");
        assert!(!err.contains("panicked"), "{a:?}: {err}");
    }
}

#[test]
fn sphere_array_json_has_the_keys() {
    let (code, out, err) = run(&[
        "drag",
        "--sphere-array",
        "--phi",
        "0.216",
        "--resolution",
        "3",
        "--json",
        "--quiet",
    ]);
    assert_eq!(code, 0, "{err}");
    let v: serde_json::Value = serde_json::from_str(&out).unwrap();
    for k in ["K", "resolution", "method", "wall_seconds", "mlups"] {
        assert!(v.get(k).is_some(), "missing {k} in {out}");
    }
    assert!(v["K"].as_f64().unwrap() > 1.0);
}

#[test]
fn auto_picks_the_cheapest_method_meeting_the_tolerance() {
    let two = tmp("two.csv", "x,y,z,r\n0,0,0,1e-7\n2e-7,0,0,1e-7\n");
    let f = two.display().to_string();
    // Measured errors against LBM: KR up to 15.2 % (limit 16 %), RPY up to 3.3 % (limit 4 %).
    for (tol, want) in [("0.2", "kr"), ("0.05", "rpy")] {
        let (code, out, err) = run(&[
            "drag",
            "--aggregate",
            &f,
            "--method",
            "auto",
            "--tolerance",
            tol,
            "--json",
            "--quiet",
        ]);
        assert_eq!(code, 0, "{err}");
        let v: serde_json::Value = serde_json::from_str(&out).unwrap();
        assert_eq!(v["method"], want, "tolerance {tol}");
        for k in [
            "rh_m",
            "friction_tensor",
            "resolution",
            "wall_seconds",
            "mlups",
            "correction",
        ] {
            assert!(v.get(k).is_some(), "missing {k}");
        }
        // The fast paths report their measured bound against the corrected LBM as the error.
        let e = v["estimated_relative_error"].as_f64().unwrap();
        assert!(e > 0.0 && e <= tol.parse::<f64>().unwrap(), "error {e}");
        // Touching doublet: Rh between one sphere (1e-7) and two free spheres (2e-7).
        let rh = v["rh_m"].as_f64().unwrap();
        assert!(rh > 1e-7 && rh < 2e-7, "rh {rh}");
    }
}

#[test]
fn doublet_says_which_correction_ran_and_its_error() {
    // Touching doublet, 3 units per radius, box 6 radii: the one-box estimate is above the
    // 0.5 % at which `auto` runs a second box (measured 1.1 %), so auto takes two boxes.
    let base = [
        "drag",
        "--doublet",
        "--resolution",
        "3",
        "--box",
        "6",
        "--json",
        "--quiet",
    ];
    let get = |extra: &str| {
        let mut a = base.to_vec();
        a.extend(["--correction", extra]);
        let (code, out, err) = run(&a);
        assert_eq!(code, 0, "{err}");
        serde_json::from_str::<serde_json::Value>(&out).unwrap()
    };
    let one = get("one-box");
    assert_eq!(one["correction"], "periodic_stokeslet_sum");
    assert!(one["detail_larger_box"].is_null());
    let e1 = one["estimated_relative_error"].as_f64().unwrap();
    assert!(e1 > 0.005 && e1 < 0.05, "{e1}");
    let auto = get("auto");
    assert_eq!(auto["correction"], "periodic_stokeslet_sum_two_boxes");
    let d2 = &auto["detail_larger_box"];
    assert!(d2.is_object());
    // The two-box error is at least the measured difference of the two corrected values.
    let l1 = auto["detail"]["lambda_per_sphere"].as_f64().unwrap();
    let l2 = d2["lambda_per_sphere"].as_f64().unwrap();
    let e2 = auto["estimated_relative_error"].as_f64().unwrap();
    assert!(e2 >= (l2 / l1 - 1.0).abs());
    assert_eq!(auto["lambda_per_sphere"].as_f64().unwrap(), l2);
    // Both near Stimson & Jeffery's 0.6451 (3 units per radius: within 2 %).
    for l in [l1, l2] {
        assert!((l / 0.6451 - 1.0).abs() < 0.02, "{l}");
    }
}
