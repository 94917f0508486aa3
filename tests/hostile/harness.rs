//! Runs one hostile case: a fresh directory with the case's files, the command in it with a
//! deadline, then the verdict: exit status, the words the message must name, no panic, no
//! pre-existing file changed or removed.

use std::collections::BTreeMap;
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::{Duration, Instant};

/// How long a case may run before it counts as a hang. Every case is refused or finishes in well
/// under a second on its own; the margin covers a loaded two-core machine running the suite.
const DEADLINE: Duration = Duration::from_secs(60);

/// One hostile input.
pub struct Case {
    /// What is tried.
    pub name: String,
    /// Files written into the case directory first (relative path, bytes).
    pub files: Vec<(String, Vec<u8>)>,
    /// Arguments of `comminute`; run with the case directory as working directory.
    pub args: Vec<String>,
    /// Expected exit status.
    pub code: i32,
    /// Words the error message must contain (the file, line, key or flag and the value).
    pub needles: Vec<String>,
    /// Standard output goes to this file instead of a pipe (`/dev/full`).
    pub stdout_file: Option<PathBuf>,
    /// Commands run first (each must succeed), whose outputs count as pre-existing files.
    pub pre: Vec<Vec<String>>,
    /// Files written after the `pre` commands (a file the user adds to an output folder).
    pub late: Vec<(String, Vec<u8>)>,
}

impl Case {
    /// A case that must end with exit status 2 and name every one of `needles`.
    pub fn refused(name: &str, files: Files, args: &[&str], needles: &[&str]) -> Self {
        Self {
            name: name.to_string(),
            files: files.0,
            args: args.iter().map(|s| s.to_string()).collect(),
            code: 2,
            needles: needles.iter().map(|s| s.to_string()).collect(),
            stdout_file: None,
            pre: Vec::new(),
            late: Vec::new(),
        }
    }

    /// The same case with `path` written after the `pre` commands.
    pub fn then_file(mut self, path: &str, bytes: &str) -> Self {
        self.late
            .push((path.to_string(), bytes.as_bytes().to_vec()));
        self
    }

    /// The same case after `args` ran successfully in its directory.
    pub fn after(mut self, args: &[&str]) -> Self {
        self.pre.push(args.iter().map(|s| s.to_string()).collect());
        self
    }

    /// The same case expecting exit status `code`.
    pub fn code(mut self, code: i32) -> Self {
        self.code = code;
        self
    }
}

/// The files of a case.
#[derive(Default, Clone)]
pub struct Files(pub Vec<(String, Vec<u8>)>);

impl Files {
    /// No files.
    pub fn none() -> Self {
        Self::default()
    }
    /// Adds a file.
    pub fn with(mut self, path: &str, bytes: impl AsRef<[u8]>) -> Self {
        self.0.push((path.to_string(), bytes.as_ref().to_vec()));
        self
    }
}

/// What went wrong with a case, one kind per verdict of the summary.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub enum Verdict {
    /// Exit status, message and files as expected.
    Pass,
    /// A file that was there before changed or is gone.
    DataLoss,
    /// The program panicked.
    Panic,
    /// Still running at the deadline.
    Hang,
    /// Exit 0 where an error was due, or NaN/inf in the output of a successful run.
    SilentNonsense,
    /// Another exit status than expected.
    WrongStatus,
    /// The message does not name what it must.
    VagueMessage,
}

/// The outcome of one case.
pub struct Outcome {
    /// The case's name.
    pub name: String,
    /// The verdict.
    pub verdict: Verdict,
    /// Details for a failure.
    pub detail: String,
}

fn snapshot(root: &Path) -> BTreeMap<PathBuf, Vec<u8>> {
    fn walk(root: &Path, dir: &Path, out: &mut BTreeMap<PathBuf, Vec<u8>>) {
        let Ok(entries) = std::fs::read_dir(dir) else {
            return;
        };
        for e in entries.flatten() {
            let p = e.path();
            if p.is_dir() {
                walk(root, &p, out);
            } else if let Ok(bytes) = std::fs::read(&p) {
                out.insert(p.strip_prefix(root).unwrap_or(&p).to_path_buf(), bytes);
            }
        }
    }
    let mut m = BTreeMap::new();
    walk(root, root, &mut m);
    m
}

/// True when `rel` (relative to the case directory) is an entry that comminute's marker of an
/// enclosing output directory listed before the command ran (or a marker itself): comminute may
/// replace its own outputs.
fn owned_by_comminute(before: &BTreeMap<PathBuf, Vec<u8>>, rel: &Path) -> bool {
    let comps: Vec<_> = rel.components().collect();
    if rel.file_name().is_some_and(|n| n == ".comminute-output") {
        return true;
    }
    for k in 0..comps.len().saturating_sub(1) {
        let dir: PathBuf = comps[..=k].iter().collect();
        let next = comps[k + 1].as_os_str().to_string_lossy().into_owned();
        if let Some(bytes) = before.get(&dir.join(".comminute-output")) {
            if String::from_utf8_lossy(bytes).contains(&format!("\"{next}\"")) {
                return true;
            }
        }
    }
    false
}

/// Runs `case` and judges it.
pub fn run(case: &Case) -> Outcome {
    let dir = tempfile::tempdir().expect("temporary directory");
    for (rel, bytes) in &case.files {
        let p = dir.path().join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("case directory");
        }
        std::fs::write(&p, bytes).expect("case file");
    }
    for args in &case.pre {
        let o = Command::new(env!("CARGO_BIN_EXE_comminute"))
            .args(args)
            .current_dir(dir.path())
            .stdin(Stdio::null())
            .output()
            .expect("spawn comminute");
        if !o.status.success() {
            return Outcome {
                name: case.name.clone(),
                verdict: Verdict::WrongStatus,
                detail: format!(
                    "set-up command {args:?} failed: {}",
                    String::from_utf8_lossy(&o.stderr)
                ),
            };
        }
    }
    for (rel, bytes) in &case.late {
        let p = dir.path().join(rel);
        if let Some(parent) = p.parent() {
            std::fs::create_dir_all(parent).expect("case directory");
        }
        std::fs::write(&p, bytes).expect("late case file");
    }
    let before = snapshot(dir.path());
    let mut cmd = Command::new(env!("CARGO_BIN_EXE_comminute"));
    cmd.args(&case.args)
        .current_dir(dir.path())
        .stdin(Stdio::null())
        .stderr(Stdio::piped());
    match &case.stdout_file {
        Some(f) => {
            let file = std::fs::OpenOptions::new()
                .write(true)
                .open(f)
                .expect("stdout file");
            cmd.stdout(file);
        }
        None => {
            cmd.stdout(Stdio::piped());
        }
    }
    let mut child = cmd.spawn().expect("spawn comminute");
    let t0 = Instant::now();
    let status = loop {
        if let Some(s) = child.try_wait().expect("wait") {
            break Some(s);
        }
        if t0.elapsed() > DEADLINE {
            let _ = child.kill();
            let _ = child.wait();
            break None;
        }
        std::thread::sleep(Duration::from_millis(20));
    };
    let out = child.wait_with_output().expect("output");
    let stderr = String::from_utf8_lossy(&out.stderr).into_owned();
    let stdout = String::from_utf8_lossy(&out.stdout).into_owned();
    let judge = |verdict: Verdict, detail: String| Outcome {
        name: case.name.clone(),
        verdict,
        detail,
    };
    let Some(status) = status else {
        return judge(Verdict::Hang, format!("still running after {DEADLINE:?}"));
    };
    let after = snapshot(dir.path());
    for (p, bytes) in &before {
        if after.get(p) != Some(bytes) && !owned_by_comminute(&before, p) {
            return judge(
                Verdict::DataLoss,
                format!("{} changed or removed; stderr: {stderr}", p.display()),
            );
        }
    }
    if stderr.contains("panicked") {
        return judge(Verdict::Panic, stderr);
    }
    let code = status.code().unwrap_or(-1);
    if code != case.code {
        let v = if code == 0 {
            Verdict::SilentNonsense
        } else {
            Verdict::WrongStatus
        };
        return judge(
            v,
            format!("exit {code}, expected {}; stderr: {stderr}", case.code),
        );
    }
    if code == 0 {
        let lower = stdout.to_lowercase();
        if lower.contains("nan") || lower.contains("inf,") {
            return judge(Verdict::SilentNonsense, format!("stdout: {stdout}"));
        }
    }
    let low = stderr.to_lowercase();
    for n in &case.needles {
        if !low.contains(&n.to_lowercase()) {
            return judge(
                Verdict::VagueMessage,
                format!("message does not name '{n}': {stderr}"),
            );
        }
    }
    judge(Verdict::Pass, String::new())
}

/// Runs all `cases` on a few threads, prints the counts by verdict and the failures, and fails
/// when any case did not pass.
pub fn run_all(group: &str, cases: Vec<Case>) {
    let threads = 4;
    let chunks: Vec<Vec<Case>> = {
        let mut v: Vec<Vec<Case>> = (0..threads).map(|_| Vec::new()).collect();
        for (k, c) in cases.into_iter().enumerate() {
            v[k % threads].push(c);
        }
        v
    };
    let outcomes: Vec<Outcome> = std::thread::scope(|s| {
        let hs: Vec<_> = chunks
            .iter()
            .map(|chunk| s.spawn(move || chunk.iter().map(run).collect::<Vec<_>>()))
            .collect();
        hs.into_iter()
            .flat_map(|h| h.join().expect("case thread"))
            .collect()
    });
    let mut counts: BTreeMap<String, usize> = BTreeMap::new();
    for o in &outcomes {
        *counts.entry(format!("{:?}", o.verdict)).or_default() += 1;
    }
    eprintln!("hostile/{group}: {} cases, {counts:?}", outcomes.len());
    let failed: Vec<&Outcome> = outcomes
        .iter()
        .filter(|o| o.verdict != Verdict::Pass)
        .collect();
    for o in &failed {
        eprintln!("  FAIL {} [{:?}]: {}", o.name, o.verdict, o.detail);
    }
    assert!(
        failed.is_empty(),
        "{} of {} hostile cases of {group} failed (see above)",
        failed.len(),
        outcomes.len()
    );
}
