//! `comminute run` from the outside: scene errors (exit 2 naming key and line), the stage cache
//! (a second run recomputes nothing; a change reruns only what depends on it; --force), resume
//! after an interruption, missing tables, and the report rendered in headless Chromium.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};
use std::time::Instant;

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("run comminute")
}

fn scratch(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("comminute-run-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

fn json(o: &Output) -> serde_json::Value {
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    serde_json::from_slice(&o.stdout).expect("one JSON document on stdout")
}

/// A scene with an analytic kernel (no tables, no mill): S = k x (x the particle volume in m^3;
/// k = 2.5e12 gives S = 0.01 1/s at d = 20 um) and binary uniform breakage.
const ANALYTIC: &str = r#"title = "analytic kernel"
[product]
x50_um = 20.0
sigma_ln = 0.5
solids_mass_fraction = 0.2
density_kg_m3 = 2500.0

[grinding]
time_s = 600.0
output_times_s = [10, 60, 300, 600]

[pbe]
grid_ratio = 1.19

[rates]
analytic_rate = "power:k=2.5e12,a=1"
analytic_breakage = "binary-uniform"
"#;

fn write_scene(dir: &Path, name: &str, text: &str) -> String {
    let p = dir.join(name);
    std::fs::write(&p, text).unwrap();
    p.to_string_lossy().into_owned()
}

fn stage<'a>(v: &'a serde_json::Value, name: &str) -> &'a serde_json::Value {
    v["stages"]
        .as_array()
        .unwrap()
        .iter()
        .find(|s| s["name"] == name)
        .unwrap_or_else(|| panic!("no stage {name} in {v}"))
}

fn cached(v: &serde_json::Value, name: &str) -> bool {
    stage(v, name)["cached"].as_bool().unwrap()
}

#[test]
fn bad_scenes_exit_2_naming_key_and_line() {
    let dir = scratch("bad");
    // (what is wrong, scene text, words the message must hold)
    let cases: Vec<(&str, String, Vec<&str>)> = vec![
        (
            "missing field",
            ANALYTIC.replace("time_s = 600.0\n", ""),
            vec!["missing field `time_s`", "line 8"],
        ),
        (
            "wrong unit",
            ANALYTIC.replace("time_s = 600.0", "time_s = \"10 min\""),
            vec![
                "wrong unit 'min'",
                "takes s",
                "line 9",
                "time_s = \"10 min\"",
            ],
        ),
        (
            "wrong unit in a size",
            ANALYTIC.replace("x50_um = 20.0", "x50_um = \"0.02 mm\""),
            vec!["wrong unit 'mm'", "takes um", "line 3", "x50_um"],
        ),
        (
            "unknown key",
            ANALYTIC.replace("sigma_ln = 0.5", "sigma_ln = 0.5\nsigma_lnn = 0.5"),
            vec!["unknown field `sigma_lnn`", "line 5"],
        ),
        (
            "out of range",
            ANALYTIC.replace("solids_mass_fraction = 0.2", "solids_mass_fraction = 1.5"),
            vec!["product.solids_mass_fraction = 1.5", "line 5"],
        ),
        (
            "output times beyond the grinding time",
            ANALYTIC.replace("[10, 60, 300, 600]", "[10, 60, 900]"),
            vec!["grinding.output_times_s", "line 10"],
        ),
        (
            "bad kernel",
            ANALYTIC.replace("power:k=2.5e12,a=1", "power:k=-1,a=1"),
            vec!["rates.analytic_rate", "line 16"],
        ),
    ];
    for (what, text, needles) in cases {
        let scene = write_scene(&dir, "bad.toml", &text);
        let out = dir.join("out");
        let o = comminute(&["run", &scene, "--out", out.to_str().unwrap()]);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{what}: {err}");
        assert!(err.contains("bad.toml"), "{what}: file not named: {err}");
        for n in needles {
            assert!(err.contains(n), "{what}: '{n}' not in: {err}");
        }
        assert!(!err.contains("panicked"), "{err}");
        assert!(!out.exists(), "{what}: output left behind");
    }
    // A missing scene file.
    let o = comminute(&["run", "no/such/scene.toml", "--out", "unused"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("no/such/scene.toml"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn cache_reuses_unchanged_stages_and_reruns_what_changed() {
    let dir = scratch("cache");
    let scene = write_scene(&dir, "a.toml", ANALYTIC);
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let first = json(&comminute(&["run", &scene, "--out", out_s, "--json"]));
    for s in ["rates", "pbe", "report"] {
        assert!(!cached(&first, s), "{s} cached on the first run");
    }
    let report = PathBuf::from(first["report"].as_str().unwrap());
    assert!(report.is_file());
    for f in [
        "summary.json",
        "x50.csv",
        "psd.csv",
        "rates.csv",
        "stage_times.csv",
    ] {
        assert!(out.join(f).is_file(), "{f} missing");
    }
    // x50 falls with time under a positive rate.
    let x50: Vec<f64> = first["x50_um"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["x50_um"].as_f64().unwrap())
        .collect();
    assert_eq!(x50.len(), 5);
    assert!(x50.windows(2).all(|w| w[1] < w[0]), "{x50:?}");
    // Initial x50 of the lognormal start: the PBE grid (ratio 1.19 in volume, 6 % in d) holds it
    // within 2 %.
    assert!((x50[0] / 20.0 - 1.0).abs() < 0.02, "{}", x50[0]);
    let html_before = std::fs::read(&report).unwrap();

    // Second run: nothing recomputed, under 2 s (the issue's target).
    let t0 = Instant::now();
    let second = json(&comminute(&["run", &scene, "--out", out_s, "--json"]));
    let wall = t0.elapsed().as_secs_f64();
    for s in ["rates", "pbe", "report"] {
        assert!(cached(&second, s), "{s} recomputed on an unchanged scene");
    }
    assert!(wall < 2.0, "cached run took {wall} s");
    assert_eq!(std::fs::read(&report).unwrap(), html_before);

    // A new output time changes the PBE and the report, not the rates.
    let changed = ANALYTIC.replace("[10, 60, 300, 600]", "[10, 60, 120, 300, 600]");
    let scene2 = write_scene(&dir, "a.toml", &changed);
    let third = json(&comminute(&["run", &scene2, "--out", out_s, "--json"]));
    assert!(cached(&third, "rates"));
    assert!(!cached(&third, "pbe") && !cached(&third, "report"));
    assert_eq!(third["x50_um"].as_array().unwrap().len(), 6);

    // A new rate constant reruns rates and everything after them.
    let faster = changed.replace("k=2.5e12", "k=5e12");
    let scene3 = write_scene(&dir, "a.toml", &faster);
    let fourth = json(&comminute(&["run", &scene3, "--out", out_s, "--json"]));
    assert!(!cached(&fourth, "rates") && !cached(&fourth, "pbe"));
    // S = k x with binary breakage: doubling k is the same PSD at half the time (time scale
    // 1/k), so x50 at 300 s with 2k equals x50 at 600 s with k to the integrator tolerance
    // (1e-4 local, relative).
    let x = |v: &serde_json::Value, t: f64| {
        v["x50_um"]
            .as_array()
            .unwrap()
            .iter()
            .find(|r| r["t_s"].as_f64() == Some(t))
            .unwrap()["x50_um"]
            .as_f64()
            .unwrap()
    };
    let (a, b) = (x(&fourth, 300.0), x(&third, 600.0));
    assert!((a / b - 1.0).abs() < 1e-3, "{a} vs {b}");

    // --force recomputes everything.
    let forced = json(&comminute(&[
        "run", &scene3, "--out", out_s, "--force", "--json",
    ]));
    for s in ["rates", "pbe", "report"] {
        assert!(!cached(&forced, s), "{s} cached under --force");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn interrupted_run_resumes_at_its_stage() {
    let dir = scratch("resume");
    let scene = write_scene(&dir, "a.toml", ANALYTIC);
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    json(&comminute(&["run", &scene, "--out", out_s, "--json"]));
    // What a run killed in the PBE stage leaves: the finished stages, a pbe directory with only
    // its marker (outputs are moved in only when complete) and the temporary directory of the
    // killed process inside it (no process has PID 2^31 - 2, above Linux's limit of 2^22).
    let stages = out.join("stages");
    let pbe = stages.join("pbe");
    std::fs::remove_dir_all(&pbe).unwrap();
    std::fs::create_dir_all(&pbe).unwrap();
    std::fs::write(
        pbe.join(".comminute-output"),
        "{\"written_by\": \"comminute\", \"entries\": []}",
    )
    .unwrap();
    let stale = pbe.join(".comminute-tmp-2147483646");
    std::fs::create_dir_all(&stale).unwrap();
    std::fs::write(stale.join("psd.csv"), "t_s,cla").unwrap();
    let resumed = json(&comminute(&["run", &scene, "--out", out_s, "--json"]));
    assert!(cached(&resumed, "rates"), "a finished stage was recomputed");
    assert!(!cached(&resumed, "pbe"));
    assert!(!stale.exists(), "stale temporary directory left");
    // A hand-edited stage output is not trusted.
    std::fs::write(stages.join("rates").join("rates.csv"), "tampered").unwrap();
    let again = json(&comminute(&["run", &scene, "--out", out_s, "--json"]));
    assert!(!cached(&again, "rates"));
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn missing_tables_name_the_build_command() {
    let dir = scratch("tables");
    let text = format!(
        "[material]\ntables = \"no_tables_here\"\ntables_config = \"mat.toml\"\n\
         young_modulus_pa = 5e9\n[mill]\nfile = \"mill.toml\"\n{}",
        ANALYTIC
            .split("[rates]")
            .next()
            .unwrap()
            .replace("title = \"analytic kernel\"\n", "")
    );
    let scene = write_scene(&dir, "t.toml", &text);
    let out = dir.join("out");
    let o = comminute(&["run", &scene, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in [
        "no_tables_here",
        "comminute tables build",
        "mat.toml",
        "--build-tables",
    ] {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    // A directory that holds no usable tables: the loader's message (which file) and the same
    // advice.
    std::fs::create_dir_all(dir.join("no_tables_here")).unwrap();
    std::fs::write(dir.join("no_tables_here/fracture.csv"), "junk\n").unwrap();
    let o = comminute(&["run", &scene, "--out", out.to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in ["unusable", "fracture", "comminute tables build"] {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    assert!(!out.join("stages/tables").exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn report_renders_every_plot_in_headless_chromium() {
    let dir = scratch("chromium");
    let scene = write_scene(&dir, "a.toml", ANALYTIC);
    let out = dir.join("out");
    let v = json(&comminute(&[
        "run",
        &scene,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let report = v["report"].as_str().unwrap();
    let html = std::fs::read_to_string(report).unwrap();
    // Self-contained: no external resources.
    assert!(!html.contains("src=\"http") && !html.contains("href=\"http"));
    let script = Path::new(env!("CARGO_MANIFEST_DIR")).join("scripts/check_report.sh");
    let o = Command::new("bash")
        .arg(&script)
        .arg(report)
        .output()
        .unwrap();
    let msg = format!(
        "{}{}",
        String::from_utf8_lossy(&o.stdout),
        String::from_utf8_lossy(&o.stderr)
    );
    if o.status.code() == Some(77) {
        // No chromium on this machine: the static checks above ran, the rendering did not.
        eprintln!("SKIPPED rendering check (chromium not installed): {msg}");
        return;
    }
    assert!(o.status.success(), "{msg}");
    for id in ["rates", "q3", "Q3", "x50-time"] {
        assert!(msg.contains(&format!("plot {id}:")), "{msg}");
    }
    // The check fails on a report that lacks a plot it requires.
    let o = Command::new("bash")
        .arg(&script)
        .arg(report)
        .arg("no-such-plot")
        .output()
        .unwrap();
    assert_eq!(o.status.code(), Some(1));
    let _ = std::fs::remove_dir_all(&dir);
}

/// A tiny wet mill inline (about 150 beads of 3 mm at 7 % filling, 2 000 steps): the mill stage
/// for real, small enough for a test; analytic rates so no tables are needed.
fn tiny_mill_scene(tip_line: &str, measure_s: f64) -> String {
    format!(
        r#"title = "tiny mill"
[mill]
{tip_line}
[mill.scene]
description = "tiny test mill"
gravity_m_s2 = [0.0, -9.81, 0.0]
skin_m = 0.001
[mill.scene.time]
dt_s = 5e-6
spinup_s = 0.005
measure_s = {measure_s}
[mill.scene.stirrer]
tip_speed_m_s = 6.0
[mill.scene.geometry.analytic]
chamber_diameter_m = 0.05
chamber_length_m = 0.03
shaft_diameter_m = 0.012
disc_diameter_m = 0.04
disc_thickness_m = 0.004
disc_z_m = [0.015]
[mill.scene.beads]
filling_ratio = 0.07
diameter_m = 0.003
density_kg_m3 = 6000.0
seed = 1
[mill.scene.material]
youngs_pa = 1e8
poisson = 0.3
restitution = 0.9
friction = 0.3
[mill.scene.fluid]
viscosity_pa_s = 0.005
density_kg_m3 = 1200.0
{}"#,
        ANALYTIC.replace("title = \"analytic kernel\"\n", "")
    )
}

#[test]
fn tip_speed_change_reruns_the_mill_not_the_analytic_rates() {
    let dir = scratch("mill");
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let scene = write_scene(&dir, "m.toml", &tiny_mill_scene("", 0.005));
    let first = json(&comminute(&[
        "run", &scene, "--out", out_s, "--json", "--quiet",
    ]));
    assert!(!cached(&first, "mill"));
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["plots"]
        .as_array()
        .unwrap()
        .iter()
        .any(|p| p == "se"));
    let energy = |v: &serde_json::Value| {
        v["x50_um"].as_array().unwrap().last().unwrap()["specific_energy_kj_kg"]
            .as_f64()
            .unwrap()
    };
    let e6 = energy(&first);
    assert!(e6 > 0.0);
    let second = json(&comminute(&[
        "run", &scene, "--out", out_s, "--json", "--quiet",
    ]));
    for s in ["mill", "rates", "pbe", "report"] {
        assert!(cached(&second, s), "{s} recomputed");
    }
    // The override of the tip speed: a new mill (and report), the same analytic rates and PSD.
    let scene4 = write_scene(
        &dir,
        "m.toml",
        &tiny_mill_scene("tip_speed_m_s = 4.0", 0.005),
    );
    let third = json(&comminute(&[
        "run", &scene4, "--out", out_s, "--json", "--quiet",
    ]));
    assert!(!cached(&third, "mill") && !cached(&third, "report"));
    assert!(cached(&third, "rates") && cached(&third, "pbe"));
    // Stirrer power falls with the tip speed (fewer, softer contacts at lower angular speed), so
    // does the specific energy at the same grinding time.
    let e4 = energy(&third);
    assert!(
        e4 < e6,
        "specific energy at 4 m/s {e4} not below 6 m/s {e6}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn inline_mill_scene_errors_name_the_line_of_the_run_scene() {
    let dir = scratch("inline");
    let text = tiny_mill_scene("", 0.005).replace("friction = 0.3", "friction = 0.3\nfrictoin = 1");
    let line = text
        .lines()
        .position(|l| l.starts_with("frictoin"))
        .unwrap()
        + 1;
    let scene = write_scene(&dir, "m.toml", &text);
    let o = comminute(&["run", &scene, "--out", dir.join("out").to_str().unwrap()]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(2), "{err}");
    for n in ["m.toml", "frictoin", &format!("line {line}")] {
        assert!(err.contains(n), "'{n}' not in: {err}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn run_killed_in_the_mill_resumes_there() {
    let dir = scratch("kill");
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    // Long enough (0.1 s, 20 000 steps) that the kill lands inside the mill stage.
    let scene = write_scene(&dir, "m.toml", &tiny_mill_scene("", 0.095));
    let mut child = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(["run", &scene, "--out", out_s, "--quiet"])
        .spawn()
        .unwrap();
    let stages = out.join("stages");
    let t0 = Instant::now();
    // The mill stage's outputs are assembled in stages/mill/.comminute-tmp-PID/.
    let in_mill = || {
        std::fs::read_dir(stages.join("mill"))
            .map(|d| {
                d.flatten().any(|e| {
                    e.file_name()
                        .to_string_lossy()
                        .starts_with(".comminute-tmp-")
                })
            })
            .unwrap_or(false)
    };
    while !in_mill() && t0.elapsed().as_secs() < 60 {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    child.kill().unwrap();
    let status = child.wait().unwrap();
    assert!(!status.success(), "the run finished before the kill");
    // Nothing of the killed stage but its marker and the temporary directory.
    let left: Vec<String> = std::fs::read_dir(stages.join("mill"))
        .unwrap()
        .flatten()
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n != ".comminute-output" && !n.starts_with(".comminute-tmp-"))
        .collect();
    assert!(
        left.is_empty(),
        "a killed mill stage left outputs: {left:?}"
    );
    // The rerun computes the mill, leaves no temporary directories and ends with a report.
    let v = json(&comminute(&[
        "run", &scene, "--out", out_s, "--json", "--quiet",
    ]));
    assert!(!cached(&v, "mill"));
    assert!(out.join("report.html").is_file());
    let leftovers: Vec<String> = std::fs::read_dir(&stages)
        .unwrap()
        .flatten()
        .flat_map(|stage| {
            std::fs::read_dir(stage.path())
                .into_iter()
                .flatten()
                .flatten()
        })
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .filter(|n| n.contains("tmp-"))
        .collect();
    assert!(leftovers.is_empty(), "{leftovers:?}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// The table-driven chain on the shipped default tables and the tiny mill: a tip-speed change
/// reruns the mill, the rates and the PBE, and keeps the tables stage (issue 9, item 3).
#[test]
fn tip_speed_change_with_tables_reruns_mill_rates_pbe_not_tables() {
    let dir = scratch("tables-tip");
    let out = dir.join("out");
    let out_s = out.to_str().unwrap();
    let tables = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("data/tables/default");
    let with_tables = |tip: &str| {
        let analytic_rates = "[rates]\nanalytic_rate = \"power:k=2.5e12,a=1\"\nanalytic_breakage = \"binary-uniform\"\n";
        let text = tiny_mill_scene(tip, 0.005);
        assert!(text.contains(analytic_rates));
        format!(
            "{}\n[material]\ntables = {:?}\nyoung_modulus_pa = 1e8\nmedia_young_modulus_pa = 2e11\ndf = 2.2\nbond_strength_pa = 1e7\noutside_tables = \"clamp\"\n",
            text.replace(analytic_rates, "")
                .replace("x50_um = 20.0", "x50_um = 3.0")
                .replace("sigma_ln = 0.5", "sigma_ln = 0.15"),
            tables.to_str().unwrap()
        )
    };
    let scene = write_scene(&dir, "t.toml", &with_tables(""));
    let first = json(&comminute(&[
        "run", &scene, "--out", out_s, "--json", "--quiet",
    ]));
    for s in ["tables", "mill", "rates", "pbe"] {
        assert!(!cached(&first, s), "{s} computed on the first run");
    }
    let x50 = |v: &serde_json::Value| {
        v["x50_um"].as_array().unwrap().last().unwrap()["x50_um"]
            .as_f64()
            .unwrap()
    };
    // The product fines under the table-driven rates (a little: 7 % filling, 600 s).
    let x50_start = first["x50_um"].as_array().unwrap()[0]["x50_um"]
        .as_f64()
        .unwrap();
    assert!(
        x50(&first) < x50_start,
        "x50 {} at the end, {x50_start} at the start",
        x50(&first)
    );
    let scene4 = write_scene(&dir, "t.toml", &with_tables("tip_speed_m_s = 4.0"));
    let second = json(&comminute(&[
        "run", &scene4, "--out", out_s, "--json", "--quiet",
    ]));
    assert!(
        cached(&second, "tables"),
        "the tables do not depend on the mill"
    );
    for s in ["mill", "rates", "pbe", "report"] {
        assert!(!cached(&second, s), "{s} reused after a tip-speed change");
    }
    // The capture table's fluid density (1200 kg/m3) is the mill's: no warning; a suspension
    // of another density is warned about, naming both.
    let warned = |v: &serde_json::Value| {
        v["warnings"]
            .as_array()
            .unwrap()
            .iter()
            .any(|w| w.as_str().unwrap().contains("fluid density"))
    };
    assert!(!warned(&second), "{:?}", second["warnings"]);
    let water = with_tables("").replace("density_kg_m3 = 1200.0", "density_kg_m3 = 1000.0");
    let scene_w = write_scene(&dir, "t.toml", &water);
    let third = json(&comminute(&[
        "run", &scene_w, "--out", out_s, "--json", "--quiet",
    ]));
    assert!(warned(&third), "{:?}", third["warnings"]);
    assert!(third["warnings"].as_array().unwrap().iter().any(|w| w
        .as_str()
        .unwrap()
        .contains("1200 kg/m3")
        && w.as_str().unwrap().contains("1000 kg/m3")));
    let _ = std::fs::remove_dir_all(&dir);
}

/// Numbers in `text` with more than four significant digits (a float printed raw).
fn long_numbers(text: &str) -> Vec<String> {
    let mut out = Vec::new();
    for tok in text.split(|c: char| !(c.is_ascii_digit() || c == '.' || c == 'e' || c == '-')) {
        let mantissa = tok.split('e').next().unwrap_or("");
        let digits: String = mantissa.chars().filter(|c| c.is_ascii_digit()).collect();
        let significant = digits.trim_start_matches('0');
        let significant = if mantissa.contains('.') {
            significant
        } else {
            significant.trim_end_matches('0')
        };
        if significant.len() > 4 && tok.parse::<f64>().is_ok() {
            out.push(tok.to_string());
        }
    }
    out
}

/// What is wrong with one plot's SVG: an axis without numeric tick labels, or a legend entry
/// printing more than four significant digits.
fn plot_faults(id: &str, svg: &str) -> Vec<String> {
    let mut x_ticks = 0;
    let mut y_ticks = 0;
    let mut faults = Vec::new();
    let mut rest = svg;
    while let Some(a) = rest.find("<text") {
        let tag_end = a + rest[a..].find('>').unwrap();
        let close = tag_end + rest[tag_end..].find("</text>").unwrap();
        let (attrs, body) = (&rest[a..tag_end], rest[tag_end + 1..close].trim());
        let numeric = body.parse::<f64>().is_ok();
        if attrs.contains("text-anchor=\"end\"") && numeric {
            y_ticks += 1;
        } else if attrs.contains("text-anchor=\"middle\"") && numeric {
            x_ticks += 1;
        } else if attrs.contains("text-anchor=\"start\"") {
            for n in long_numbers(body) {
                faults.push(format!("{id}: legend '{body}' prints {n}"));
            }
        }
        rest = &rest[close..];
    }
    if x_ticks < 2 {
        faults.push(format!("{id}: {x_ticks} x tick labels"));
    }
    if y_ticks < 2 {
        faults.push(format!("{id}: {y_ticks} y tick labels"));
    }
    faults
}

#[test]
fn report_plots_have_ticks_on_every_axis_and_short_legends() {
    // The checks catch what they look for: a bare axis, a raw float in a legend.
    let bad = "<svg><text text-anchor=\"middle\">1</text><text text-anchor=\"middle\">2</text>\
               <text text-anchor=\"start\">size = 0.0000007999999999999998</text></svg>";
    let f = plot_faults("bad", bad);
    assert!(f.iter().any(|m| m.contains("0 y tick labels")), "{f:?}");
    assert!(f.iter().any(|m| m.contains("prints")), "{f:?}");
    assert!(long_numbers("t = 3600 s, 1.886 um, 1e-13 J, N = 256").is_empty());
    // The default scene's report: every plot (mill, tables, rates, stressing, PSD, x50).
    let dir = scratch("ticks");
    let out = dir.join("out");
    let v = json(&comminute(&[
        "run",
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let html = std::fs::read_to_string(v["report"].as_str().unwrap()).unwrap();
    let mut faults = Vec::new();
    let mut plots = 0;
    for part in html.split("<figure class=\"plot\" id=\"").skip(1) {
        let id = &part[..part.find('"').unwrap()];
        let svg = &part[..part.find("</figure>").unwrap()];
        faults.extend(plot_faults(id, svg));
        plots += 1;
    }
    assert!(plots >= 10, "{plots} plots");
    assert!(faults.is_empty(), "{faults:#?}");
    // The summary an engineer reads comes first, before the warnings and the plots.
    let (summary, plots_at) = (html.find("<h2>Summary</h2>"), html.find("<h2>Plots</h2>"));
    assert!(summary.is_some() && summary < html.find("<h2>Warnings</h2>") && summary < plots_at);
    for row in [
        "stirrer power (W)",
        "specific energy at the end (kJ/kg)",
        "x50 (um)",
    ] {
        assert!(html.contains(row), "summary lacks {row}");
    }
    let _ = std::fs::remove_dir_all(&dir);
}

/// The strong product's scene (data/scenes/strong.toml): its tables hold only the studies the
/// stressing model reads (capture, compression), and the run takes them, grinds, stays inside
/// them and plots the compression table.
#[test]
fn a_scene_on_compression_and_capture_tables_alone_runs() {
    let dir = scratch("strong");
    let out = dir.join("out");
    let scene = concat!(env!("CARGO_MANIFEST_DIR"), "/data/scenes/strong.toml");
    let v = json(&comminute(&[
        "run",
        scene,
        "--out",
        out.to_str().unwrap(),
        "--json",
    ]));
    let x50: Vec<f64> = v["x50_um"]
        .as_array()
        .unwrap()
        .iter()
        .map(|r| r["x50_um"].as_f64().unwrap())
        .collect();
    // It grinds at every output time: the stress events of its 3 mm beads at 6 m/s take x50
    // from 12.93 to 11.29 um (-12.6 %); a tenth is a clear reduction against the seed noise of
    // the mill (below 0.1 % of x50 for the default product).
    assert!(x50.windows(2).all(|w| w[1] <= w[0]), "x50 {x50:?}");
    assert!(x50[x50.len() - 1] < 0.9 * x50[0], "x50 {x50:?}");
    let outside = v["rate_share_outside_tables"].as_f64().unwrap();
    assert!(outside < 0.05, "{outside}");
    let html = std::fs::read_to_string(v["report"].as_str().unwrap()).unwrap();
    assert!(html.contains("id=\"plot-table-compression\""));
    assert!(!html.contains("id=\"plot-table-fracture\""));
    let mut faults = Vec::new();
    for part in html.split("<figure class=\"plot\" id=\"").skip(1) {
        let id = &part[..part.find('"').unwrap()];
        faults.extend(plot_faults(id, &part[..part.find("</figure>").unwrap()]));
    }
    assert!(faults.is_empty(), "{faults:#?}");
    let _ = std::fs::remove_dir_all(&dir);
}
