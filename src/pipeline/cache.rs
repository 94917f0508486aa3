//! The stage cache of `comminute run`: each stage's outputs live in their own directory of the
//! run directory with a `stage.json` holding the stage's key, a SHA-256 over its inputs (the
//! serialized stage config, the hashes of input files and of the upstream stages' outputs, the
//! toolkit version) and the hash of the outputs it wrote.
//!
//! A stage is reused when its `stage.json` has the same key and its files still hash to the
//! recorded output hash (a file edited or deleted by hand makes it rerun). A stage is computed
//! into a temporary directory and renamed into place with its `stage.json` (`crate::io::AtomicDir`),
//! so an interrupted run leaves the finished stages whole and the interrupted one absent: the next
//! run resumes at the stage it was in.

use crate::error::{Error, Result};
use crate::io::AtomicDir;
use serde::{Deserialize, Serialize};
use sha2::{Digest, Sha256};
use std::fs;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The name of a stage's record file inside its directory.
pub const STAGE_FILE: &str = "stage.json";

/// Builds a cache key from labelled parts (the labels keep `("a", "bc")` apart from `("ab", "c")`).
#[derive(Debug, Clone, Default)]
pub struct KeyBuilder {
    h: Sha256,
}

impl KeyBuilder {
    /// A key for stage `name` (the toolkit version is always part of it: new code, new results).
    pub fn new(name: &str) -> Self {
        let mut k = Self { h: Sha256::new() };
        k.part("stage", name.as_bytes());
        k.part("version", env!("CARGO_PKG_VERSION").as_bytes());
        k
    }

    /// Adds a labelled byte string.
    pub fn part(&mut self, label: &str, bytes: &[u8]) -> &mut Self {
        for b in [label.as_bytes(), bytes] {
            self.h.update((b.len() as u64).to_le_bytes());
            self.h.update(b);
        }
        self
    }

    /// Adds a value by its JSON serialization (struct fields keep their declared order).
    pub fn json<T: Serialize>(&mut self, label: &str, value: &T) -> Result<&mut Self> {
        let s = serde_json::to_string(value)
            .map_err(|e| Error::Internal(format!("cache key {label}: {e}")))?;
        Ok(self.part(label, s.as_bytes()))
    }

    /// Adds the content hash of a file (not its path or time stamps).
    pub fn file(&mut self, label: &str, path: &Path) -> Result<&mut Self> {
        let h = hash_file(path)?;
        Ok(self.part(label, h.as_bytes()))
    }

    /// The key as hex.
    pub fn finish(&self) -> String {
        hex(&self.h.clone().finalize())
    }
}

fn hex(bytes: &[u8]) -> String {
    bytes.iter().map(|b| format!("{b:02x}")).collect()
}

/// SHA-256 of a file's content, hex.
pub fn hash_file(path: &Path) -> Result<String> {
    let bytes = fs::read(path).map_err(|e| Error::io(path, e))?;
    Ok(hex(&Sha256::digest(&bytes)))
}

/// The files of a directory tree, relative paths sorted, without the stage record and the output
/// directories' bookkeeping (`crate::io::atomic::is_bookkeeping`).
pub fn list_files(dir: &Path) -> Result<Vec<PathBuf>> {
    fn walk(root: &Path, dir: &Path, out: &mut Vec<PathBuf>) -> Result<()> {
        for entry in fs::read_dir(dir).map_err(|e| Error::io(dir, e))? {
            let entry = entry.map_err(|e| Error::io(dir, e))?;
            let p = entry.path();
            if crate::io::atomic::is_bookkeeping(&entry.file_name().to_string_lossy()) {
                continue;
            }
            if p.is_dir() {
                walk(root, &p, out)?;
            } else {
                let rel = p.strip_prefix(root).unwrap_or(&p).to_path_buf();
                if rel != Path::new(STAGE_FILE) {
                    out.push(rel);
                }
            }
        }
        Ok(())
    }
    let mut out = Vec::new();
    walk(dir, dir, &mut out)?;
    out.sort();
    Ok(out)
}

/// SHA-256 over the relative names and contents of all files of a directory (but `stage.json`).
pub fn hash_dir(dir: &Path) -> Result<String> {
    let mut k = Sha256::new();
    for rel in list_files(dir)? {
        let name = rel.to_string_lossy();
        let h = hash_file(&dir.join(&rel))?;
        for b in [name.as_bytes(), h.as_bytes()] {
            k.update((b.len() as u64).to_le_bytes());
            k.update(b);
        }
    }
    Ok(hex(&k.finalize()))
}

/// What a finished stage recorded.
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
pub struct StageRecord {
    /// Stage name.
    pub stage: String,
    /// The key of its inputs.
    pub key: String,
    /// Hash of the outputs it wrote ([`hash_dir`]).
    pub output_hash: String,
    /// Wall time of the computation (s).
    pub seconds: f64,
}

/// Reads a stage record if the stage in `dir` is complete, has `key` and its outputs are intact.
pub fn valid_record(dir: &Path, key: &str) -> Option<StageRecord> {
    let text = fs::read_to_string(dir.join(STAGE_FILE)).ok()?;
    let rec: StageRecord = serde_json::from_str(&text).ok()?;
    if rec.key != key {
        return None;
    }
    match hash_dir(dir) {
        Ok(h) if h == rec.output_hash => Some(rec),
        _ => None,
    }
}

/// Outcome of [`run_stage`].
#[derive(Debug, Clone)]
pub struct StageOutcome {
    /// The stage's record (computed now or earlier).
    pub record: StageRecord,
    /// True if the outputs were reused.
    pub cached: bool,
    /// The stage's directory.
    pub dir: PathBuf,
    /// Wall time of this run of the stage, including the cache check (s).
    pub seconds_now: f64,
}

/// Runs stage `name` into `dir` unless a valid record with `key` is there (and not `force`).
/// `compute` gets the temporary directory to write into; the directory and its `stage.json` are
/// renamed into place only when it succeeds.
pub fn run_stage(
    dir: &Path,
    name: &str,
    key: &str,
    force: bool,
    compute: impl FnOnce(&Path) -> Result<()>,
) -> Result<StageOutcome> {
    let t0 = Instant::now();
    if !force {
        if let Some(record) = valid_record(dir, key) {
            return Ok(StageOutcome {
                record,
                cached: true,
                dir: dir.to_path_buf(),
                seconds_now: t0.elapsed().as_secs_f64(),
            });
        }
    }
    let tmp = AtomicDir::new(dir, &[])?;
    let work = tmp.path("");
    compute(&work)?;
    let seconds = t0.elapsed().as_secs_f64();
    let record = StageRecord {
        stage: name.to_string(),
        key: key.to_string(),
        output_hash: hash_dir(&work)?,
        seconds,
    };
    let json = serde_json::to_string_pretty(&record)
        .map_err(|e| Error::Internal(format!("stage record: {e}")))?;
    tmp.write(STAGE_FILE, json.as_bytes())?;
    tmp.commit()?;
    Ok(StageOutcome {
        record,
        cached: false,
        dir: dir.to_path_buf(),
        seconds_now: t0.elapsed().as_secs_f64(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn key_parts_are_delimited() {
        let a = KeyBuilder::new("s").part("a", b"bc").finish();
        let b = KeyBuilder::new("s").part("ab", b"c").finish();
        assert_ne!(a, b);
        assert_eq!(a, KeyBuilder::new("s").part("a", b"bc").finish());
    }

    #[test]
    fn stage_is_reused_then_rerun_when_key_or_output_changes() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("st");
        let mut calls = 0;
        let mut go = |key: &str, force: bool| {
            run_stage(&dir, "st", key, force, |w| {
                calls += 1;
                fs::write(w.join("out.csv"), "a,b\n1,2\n").map_err(|e| Error::io(w, e))
            })
            .unwrap()
        };
        assert!(!go("k1", false).cached);
        assert!(go("k1", false).cached);
        assert!(!go("k2", false).cached);
        assert!(!go("k2", true).cached);
        assert_eq!(calls, 3);
        // A hand-edited output invalidates the stage.
        fs::write(dir.join("out.csv"), "tampered").unwrap();
        assert!(valid_record(&dir, "k2").is_none());
    }

    #[test]
    fn failed_stage_leaves_nothing() {
        let root = tempfile::tempdir().unwrap();
        let dir = root.path().join("st");
        let r = run_stage(&dir, "st", "k", false, |w| {
            fs::write(w.join("half.csv"), "1").unwrap();
            Err(Error::input("boom"))
        });
        assert!(r.is_err());
        assert!(!dir.exists());
        assert_eq!(fs::read_dir(root.path()).unwrap().count(), 0);
    }
}
