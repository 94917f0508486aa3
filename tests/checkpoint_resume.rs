//! Checkpoint and resume of long runs (DESIGN 4): a run stopped at a checkpoint and resumed ends
//! bit for bit as the uninterrupted run (outputs compared byte for byte, summary numbers but
//! the wall-clock ones exactly); bad checkpoints (truncated, of another script or scene, of
//! another kind of run, missing) are refused with exit status 2 naming the file.

mod common;

use comminute::mill::checkpoint::{run_checkpointed, MillCheckpoint};
use comminute::mill::{MillOptions, MillScene};
use serde_json::Value;
use std::path::{Path, PathBuf};
use std::process::Command;

fn reference(case: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .join("data/reference/liggghts")
        .join(case)
        .join("in.liggghts")
}

fn comminute(args: &[&str]) -> (i32, String) {
    let o = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .unwrap();
    (
        o.status.code().unwrap_or(-1),
        String::from_utf8_lossy(&o.stderr).into_owned(),
    )
}

fn liggghts(script: &Path, out: &Path, extra: &[&str]) -> (i32, String) {
    let mut a = vec![
        "liggghts",
        "run",
        script.to_str().unwrap(),
        "--out",
        out.to_str().unwrap(),
        "--threads",
        "1",
    ];
    a.extend_from_slice(extra);
    comminute(&a)
}

fn bytes(p: &Path) -> Vec<u8> {
    std::fs::read(p).unwrap_or_else(|e| panic!("{}: {e}", p.display()))
}

/// summary.json without the wall-clock figures (and the timings), which a resumed run cannot
/// reproduce.
fn summary_numbers(dir: &Path) -> Value {
    let mut v: Value = serde_json::from_slice(&bytes(&dir.join("summary.json"))).unwrap();
    let o = v.as_object_mut().unwrap();
    for k in [
        "wall_seconds",
        "particle_steps_per_second",
        "timing_s",
        "phase_seconds",
        "script",
    ] {
        o.remove(k);
    }
    if let Some(f) = o.get_mut("fluid").and_then(|f| f.as_object_mut()) {
        f.remove("timing_s");
    }
    v
}

/// LIGGGHTS case c3 (444 bonds between STL plates moving at 0.1 m/s): 80 000 steps straight,
/// against the same cut at step 72 000 by --max-steps (checkpoints also written every 1000
/// steps on the way, by an interval of 1 ns) and resumed to 80 000 in a new process. The
/// cut falls between the first break (71 058) and the next ones (74 125, 77 309, 78 912), so
/// the resumed part must carry broken and intact bonds, their histories, the wall histories
/// and the moving meshes right to reproduce them.
#[test]
fn liggghts_c3_stopped_and_resumed_is_bitwise_the_straight_run() {
    let script = reference("c3_compact_plates");
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("resumed"));
    let (code, err) = liggghts(
        &script,
        &a,
        &["--max-steps", "80000", "--checkpoint-every", "0"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(!a.join("checkpoint.bin").exists(), "checkpoints off");
    let (code, err) = liggghts(
        &script,
        &b,
        &["--max-steps", "72000", "--checkpoint-every", "1e-9"],
    );
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("checkpoint"), "progress mentions it: {err}");
    assert!(b.join("checkpoint.bin").is_file(), "kept at the cut");
    let (code, err) = liggghts(&script, &b, &["--max-steps", "80000", "--resume"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("resum"), "{err}");
    // Breaks before and after the cut (else the comparison would prove little).
    let breaks = String::from_utf8(bytes(&b.join("breaks.csv"))).unwrap();
    let steps: Vec<u64> = breaks
        .lines()
        .skip(1)
        .map(|l| l.split(',').next().unwrap().parse().unwrap())
        .collect();
    assert!(steps.iter().any(|&s| s <= 72000), "{breaks}");
    assert!(
        steps.iter().filter(|&&s| s > 72000).count() >= 2,
        "{breaks}"
    );
    for f in [
        "breaks.csv",
        "timeseries.csv",
        "fragments.csv",
        "fragments.vtp",
    ] {
        assert!(
            bytes(&a.join(f)) == bytes(&b.join(f)),
            "{f} differs between the straight and the resumed run"
        );
    }
    assert_eq!(summary_numbers(&a), summary_numbers(&b));
    // The ParaView end state labels each atom with its fragment of fragments.csv.
    let labels =
        comminute::io::vtp::read_array(&bytes(&a.join("fragments.vtp")), "fragment").unwrap();
    let csv = String::from_utf8(bytes(&a.join("fragments.csv"))).unwrap();
    for line in csv.lines().skip(1) {
        let cells: Vec<&str> = line.split(',').collect();
        let (k, size): (f64, usize) = (cells[0].parse().unwrap(), cells[1].parse().unwrap());
        assert_eq!(
            labels.iter().filter(|&&l| l == k).count(),
            size,
            "fragment {k}"
        );
        for id in cells[2].split(' ') {
            let id: usize = id.parse().unwrap();
            assert_eq!(labels[id - 1], k, "atom {id}");
        }
    }
}

fn copy_script(dir: &Path, case: &str, name: &str, extra: &str) -> PathBuf {
    let text = std::fs::read_to_string(reference(case)).unwrap();
    let p = dir.join(name);
    std::fs::write(&p, text + extra).unwrap();
    p
}

/// Refusals through the CLI: nothing to resume, a checkpoint of another script text, a
/// truncated one, one of another kind of run; each exit 2 naming the file, nothing written.
#[test]
fn bad_checkpoints_exit_2_naming_the_file() {
    let tmp = tempfile::tempdir().unwrap();
    let script = copy_script(tmp.path(), "a_two_sphere_tension", "a.in", "");
    let out = tmp.path().join("a");
    let (code, err) = liggghts(&script, &out, &["--resume"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("checkpoint.bin") && err.contains("nothing to resume"),
        "{err}"
    );
    let (code, err) = liggghts(&script, &out, &["--max-steps", "2000"]);
    assert_eq!(code, 0, "{err}");
    let ck = out.join("checkpoint.bin");
    let good = bytes(&ck);
    // Another script: the same with one more comment line.
    let other = copy_script(
        tmp.path(),
        "a_two_sphere_tension",
        "edited.in",
        "# edited\n",
    );
    let (code, err) = liggghts(&other, &out, &["--resume"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("checkpoint.bin") && err.contains("another input"),
        "{err}"
    );
    // Truncated.
    std::fs::write(&ck, &good[..good.len() / 2]).unwrap();
    let (code, err) = liggghts(&script, &out, &["--resume"]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("checkpoint.bin") && err.contains("truncated"),
        "{err}"
    );
    assert!(!err.contains("panicked"), "{err}");
    // A mill checkpoint given to a script run.
    let mill_out = tmp.path().join("mill");
    let scene = tmp.path().join("mill.toml");
    std::fs::write(&scene, common::small_mill()).unwrap();
    let (code, err) = comminute(&[
        "mill",
        scene.to_str().unwrap(),
        "--out",
        mill_out.to_str().unwrap(),
        "--max-steps",
        "200",
    ]);
    assert_eq!(code, 0, "{err}");
    assert!(
        !mill_out.join("summary.json").exists(),
        "stopped: no outputs"
    );
    std::fs::copy(mill_out.join("checkpoint.bin"), &ck).unwrap();
    let (code, err) = liggghts(&script, &out, &["--resume"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("of a 'mill' run"), "{err}");
    // The mill's own checkpoint with another tip speed, and with an edited scene.
    let mill_args = |extra: &[&str]| {
        let mut a = vec![
            "mill",
            scene.to_str().unwrap(),
            "--out",
            mill_out.to_str().unwrap(),
            "--resume",
        ];
        a.extend_from_slice(extra);
        comminute(&a)
    };
    let (code, err) = mill_args(&["--tip-speed", "5"]);
    assert_eq!(code, 2, "{err}");
    assert!(err.contains("another input"), "{err}");
    std::fs::write(&scene, common::small_mill() + "\n# edited\n").unwrap();
    let (code, err) = mill_args(&[]);
    assert_eq!(code, 2, "{err}");
    assert!(
        err.contains("mill.toml") && err.contains("another input"),
        "{err}"
    );
    assert!(!mill_out.join("summary.json").exists());
}

/// The small mill straight, against the same stopped at step 1700 (in the measurement, after
/// checkpoints every 200 steps on the way), the simulation dropped, and resumed from the
/// checkpoint file: every output file byte for byte, the summary's numbers exactly (but the
/// wall-clock ones), and the checkpoint gone after the finish.
#[test]
fn mill_stopped_and_resumed_is_bitwise_the_straight_run() {
    stopped_and_resumed_is_the_straight_run(common::small_mill());
}

/// The same with the suspension solved on a lattice and coupled with the beads: its populations,
/// moments and the beads' flow records travel in the checkpoint.
#[test]
fn wet_lattice_mill_stopped_and_resumed_is_bitwise_the_straight_run() {
    stopped_and_resumed_is_the_straight_run(
        common::small_mill()
            + "[fluid]\nmodel = \"lattice\"\nviscosity_pa_s = 0.005\ndensity_kg_m3 = 1200.0\n",
    );
}

#[test]
fn power_law_lattice_mill_stopped_and_resumed_is_bitwise_the_straight_run() {
    // The cells' strain rates start each step's root-finding: they are part of the state.
    stopped_and_resumed_is_the_straight_run(
        common::small_mill()
            + "[fluid]\nmodel = \"lattice\"\nviscosity_pa_s = 0.02\ndensity_kg_m3 = 1200.0\n\
               [fluid.power_law]\nconsistency_pa_s_n = 0.1\nflow_index = 0.5\n",
    );
}

fn stopped_and_resumed_is_the_straight_run(text: String) {
    let scene = MillScene::from_toml_str(&text, Path::new(".")).unwrap();
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("resumed"));
    let opts = MillOptions::default();
    let mc = |stop: Option<u64>, resume: bool, every_s: f64| MillCheckpoint {
        input: "small_mill.toml".into(),
        every_s,
        stop_at_step: stop,
        resume,
        say: false,
    };
    let (s, _) =
        run_checkpointed(&scene, text.as_bytes(), &a, &opts, &mc(None, false, 0.0)).unwrap();
    let s = s.expect("finished");
    assert!(s.stress_energy.count > 0 && s.steps == 2500, "{s:?}");
    let (stopped, rep) = run_checkpointed(
        &scene,
        text.as_bytes(),
        &b,
        &opts,
        &mc(Some(1700), false, 1e-9),
    )
    .unwrap();
    assert!(stopped.is_none() && rep.stopped);
    assert!(
        rep.written >= 8,
        "every 200 steps and at the stop: {}",
        rep.written
    );
    assert!(!b.join("summary.json").exists());
    let (done, rep) =
        run_checkpointed(&scene, text.as_bytes(), &b, &opts, &mc(None, true, 0.0)).unwrap();
    assert!(done.is_some());
    assert_eq!(rep.resumed_from_step, Some(1700));
    assert!(!b.join("checkpoint.bin").exists(), "removed at the finish");
    for f in [
        "stress_energy.csv",
        "stress_energy_detail.csv",
        "wall_stress_energy.csv",
        "stress_events.csv",
        "stress_events_sliding.csv",
        "timeseries.csv",
        "radial_profile.csv",
        "axial_profile.csv",
    ] {
        assert!(
            bytes(&a.join(f)) == bytes(&b.join(f)),
            "{f} differs between the straight and the resumed run"
        );
    }
    assert_eq!(summary_numbers(&a), summary_numbers(&b));
}

/// A real stop: case c1 run with a checkpoint every 1000 steps, sent SIGINT (Ctrl-C) once the
/// first checkpoint is reported; it writes a checkpoint, exits 2 saying how to resume, and the
/// resumed run to step 200 000 gives the same outputs as one run straight to there.
#[cfg(unix)]
#[test]
fn sigint_stops_with_a_checkpoint_and_the_resumed_run_matches() {
    use std::io::{BufRead, BufReader, Read};
    let script = reference("c1_fractal_plates");
    let tmp = tempfile::tempdir().unwrap();
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("stopped"));
    let (code, err) = liggghts(
        &script,
        &a,
        &["--max-steps", "200000", "--checkpoint-every", "0"],
    );
    assert_eq!(code, 0, "{err}");
    let mut child = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(["liggghts", "run", script.to_str().unwrap(), "--out"])
        .arg(&b)
        .args(["--max-steps", "200000", "--checkpoint-every", "1e-9"])
        .args(["--threads", "1"])
        .stderr(std::process::Stdio::piped())
        .spawn()
        .unwrap();
    let mut rd = BufReader::new(child.stderr.take().unwrap());
    let mut line = String::new();
    loop {
        line.clear();
        assert!(
            rd.read_line(&mut line).unwrap() > 0,
            "ended before a checkpoint"
        );
        if line.contains("checkpoint") && line.contains("written") {
            break;
        }
    }
    // SAFETY: a signal to the child we spawned.
    assert_eq!(unsafe { libc::kill(child.id() as i32, libc::SIGINT) }, 0);
    let mut rest = String::new();
    rd.read_to_string(&mut rest).unwrap();
    let status = child.wait().unwrap();
    assert_eq!(status.code(), Some(2), "{rest}");
    assert!(
        rest.contains("stopped by a signal") && rest.contains("--resume"),
        "{rest}"
    );
    assert!(
        !b.join("summary.json").exists(),
        "no outputs of a stopped run"
    );
    let (code, err) = liggghts(&script, &b, &["--max-steps", "200000", "--resume"]);
    assert_eq!(code, 0, "{err}");
    for f in ["breaks.csv", "timeseries.csv", "fragments.csv"] {
        assert!(
            bytes(&a.join(f)) == bytes(&b.join(f)),
            "{f} differs between the straight and the resumed run"
        );
    }
    assert_eq!(summary_numbers(&a), summary_numbers(&b));
}

/// data/liggghts/chain_loads.in loops over five loads (label, next, jump, if) with a run of
/// 20 000 steps in each pass: cut at step 50 000 (in the third pass) and resumed, it must take
/// the same jumps to find its place and write the same files as the straight run.
#[test]
fn looping_script_stopped_and_resumed_is_the_straight_run() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("data/liggghts");
    let tmp = tempfile::tempdir().unwrap();
    for f in ["chain_loads.in", "pair_head.in"] {
        std::fs::copy(src.join(f), tmp.path().join(f)).unwrap();
    }
    let script = tmp.path().join("chain_loads.in");
    let (a, b) = (tmp.path().join("straight"), tmp.path().join("resumed"));
    let (wa, wb) = (tmp.path().join("wa"), tmp.path().join("wb"));
    std::fs::create_dir_all(&wa).unwrap();
    std::fs::create_dir_all(&wb).unwrap();
    let wa_s = wa.to_str().unwrap().to_string();
    let wb_s = wb.to_str().unwrap().to_string();
    let (code, err) = liggghts(&script, &a, &["--workdir", &wa_s]);
    assert_eq!(code, 0, "{err}");
    let (code, err) = liggghts(
        &script,
        &b,
        &[
            "--workdir",
            &wb_s,
            "--max-steps",
            "50000",
            "--checkpoint-every",
            "1e-9",
        ],
    );
    assert_eq!(code, 0, "{err}");
    let (code, err) = liggghts(&script, &b, &["--workdir", &wb_s, "--resume"]);
    assert_eq!(code, 0, "{err}");
    assert!(err.contains("resum"), "{err}");
    let tip = String::from_utf8(bytes(&wb.join("tip.txt"))).unwrap();
    assert_eq!(tip.lines().count(), 7, "five passes and the end: {tip}");
    assert!(
        bytes(&wa.join("tip.txt")) == bytes(&wb.join("tip.txt")),
        "{tip}"
    );
    for f in ["breaks.csv", "timeseries.csv"] {
        assert!(bytes(&a.join(f)) == bytes(&b.join(f)), "{f} differs");
    }
}
