//! Every shell example of README.md runs as written: each `comminute ...` line is run with the
//! built binary in an empty folder whose `data` points at the repository's, and must succeed.
//! The lines of one code block run in order; the blocks run two at a time (a block's commands
//! may need the one before, no block needs another block).
//! The few other lines are named here with where they run; a new kind of line fails this test
//! until it is. The README's Python example runs in python/tests/test_readme.py.

use std::path::Path;
use std::process::Command;
use std::sync::atomic::{AtomicUsize, Ordering};

/// README lines that are not `comminute` commands, and what runs them.
const RUN_ELSEWHERE: &[(&str, &str)] = &[
    (
        "scripts/quickstart.sh",
        "the fresh-clone check; its run is `comminute run`, as below",
    ),
    ("pip install .", "scripts/test-python.sh, in CI"),
    ("cargo test --release --workspace", "CI (.ci/run)"),
    ("scripts/test-python.sh", "CI (.ci/run)"),
    (
        "(cd out/deck_v6 && mpirun -np 2 liggghts -in in.run)",
        "the packaged LIGGGHTS, not on the CI machine (docs/liggghts-side-by-side.md)",
    ),
    (
        "comminute mill import out/deck_v6 --out out/liggghts_v6",
        "needs the LIGGGHTS run above; the import is tested in tests/mill/liggghts.rs",
    ),
];

/// The README's shell code blocks, each as its non-empty lines.
fn shell_blocks(readme: &str) -> Vec<Vec<String>> {
    let mut blocks = Vec::new();
    let mut inside = false;
    for l in readme.lines() {
        if l.starts_with("```") {
            inside = !inside && l.trim() == "```sh";
            if inside {
                blocks.push(Vec::new());
            }
            continue;
        }
        if inside && !l.trim().is_empty() {
            blocks.last_mut().unwrap().push(l.trim().to_string());
        }
    }
    blocks
}

/// Runs one README line in `work` (or names where it runs instead); true when it ran here.
fn run_line(work: &Path, line: &str) -> bool {
    if let Some(&(_, where_)) = RUN_ELSEWHERE.iter().find(|(l, _)| *l == line) {
        eprintln!("elsewhere ({where_}): {line}");
        return false;
    }
    let words: Vec<&str> = line.split_whitespace().collect();
    assert_eq!(
        words[0], "comminute",
        "README line neither a comminute command nor listed in RUN_ELSEWHERE: {line}"
    );
    let t = std::time::Instant::now();
    let out = Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(&words[1..])
        .arg("--quiet")
        .current_dir(work)
        .output()
        .unwrap();
    assert!(
        out.status.success(),
        "README example failed: {line}\n{}",
        String::from_utf8_lossy(&out.stderr)
    );
    if let Some(k) = words.iter().position(|w| *w == "--out") {
        let dir = work.join(words[k + 1]);
        assert!(dir.exists(), "{line}: no {}", dir.display());
    }
    eprintln!("{:.1} s: {line}", t.elapsed().as_secs_f64());
    true
}

#[test]
fn every_readme_shell_example_runs() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let readme = std::fs::read_to_string(root.join("README.md")).unwrap();
    let blocks = shell_blocks(&readme);
    assert!(
        blocks.iter().map(Vec::len).sum::<usize>() >= 10,
        "README shell examples not found"
    );
    let work = tempfile::tempdir().unwrap();
    std::os::unix::fs::symlink(root.join("data"), work.path().join("data")).unwrap();
    let next = AtomicUsize::new(0);
    let ran = AtomicUsize::new(0);
    std::thread::scope(|s| {
        for _ in 0..2 {
            s.spawn(|| {
                while let Some(block) = blocks.get(next.fetch_add(1, Ordering::Relaxed)) {
                    for line in block {
                        if run_line(work.path(), line) {
                            ran.fetch_add(1, Ordering::Relaxed);
                        }
                    }
                }
            });
        }
    });
    let ran = ran.into_inner();
    assert!(ran >= 9, "only {ran} examples ran");
    // What the examples promise: ParaView frames from the mill and the fracture runs.
    assert!(work.path().join("out/mill/vtk/mill.pvd").is_file());
    assert!(work.path().join("out/fracture/run_0000_end.vtp").is_file());
    assert!(work
        .path()
        .join("out/tables_small_plots/pb_vs_se.svg")
        .is_file());
}
