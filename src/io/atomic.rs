//! Writes that never leave a half-written file behind and never delete what the user put there.
//!
//! A file is written to a temporary sibling (`.name.tmp-<pid>`) and renamed over the target only
//! once complete. An output directory ([`AtomicDir`]) belongs to comminute once it holds the
//! marker file [`MARKER`], which lists the entries comminute wrote there:
//! - a directory that does not exist is created with the marker before any work;
//! - an empty directory is taken over (the marker is written into it);
//! - a directory with other files and no marker is refused, and so is one that equals or holds
//!   an input of the command;
//! - the new outputs are assembled in `DIR/.comminute-tmp-<pid>/` and moved in entry by entry at
//!   [`AtomicDir::commit`]; only entries that the marker lists are replaced or removed, so files
//!   the user added to an output directory stay as they are;
//! - a run that fails or is killed leaves the previous outputs whole; its temporary directory is
//!   removed (or, after a kill, by the next run into the same directory).

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::collections::BTreeSet;
use std::fs;
use std::io::Write;
use std::path::{Component, Path, PathBuf};

/// Name of the marker file that makes a directory comminute's output directory.
pub const MARKER: &str = ".comminute-output";

/// Prefix of the temporary directories inside an output directory.
const TMP_PREFIX: &str = ".comminute-tmp-";

fn tmp_sibling(path: &Path) -> PathBuf {
    let name = path
        .file_name()
        .map(|n| n.to_string_lossy().into_owned())
        .unwrap_or_else(|| "out".into());
    path.with_file_name(format!(".{name}.tmp-{}", std::process::id()))
}

/// Writes `bytes` to `path` through a temporary file and a rename.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    let tmp = tmp_sibling(path);
    let result = (|| {
        let mut f = fs::File::create(&tmp)?;
        f.write_all(bytes)?;
        f.sync_all()?;
        fs::rename(&tmp, path)
    })();
    if let Err(e) = result {
        let _ = fs::remove_file(&tmp);
        return Err(Error::io(path, e));
    }
    Ok(())
}

/// Checks, before any work, that an output file can be written at `path` (given with `flag`):
/// it is not a directory, and its parent directory exists or is created now.
pub fn prepare_file(flag: &str, path: &Path) -> Result<()> {
    if path.is_dir() {
        return Err(Error::input(format!(
            "{flag} {}: is a directory; give a file name",
            path.display()
        )));
    }
    if let Some(parent) = path.parent().filter(|p| !p.as_os_str().is_empty()) {
        if parent.exists() && !parent.is_dir() {
            return Err(Error::input(format!(
                "{flag} {}: {} is not a directory",
                path.display(),
                parent.display()
            )));
        }
        fs::create_dir_all(parent).map_err(|e| Error::io(parent, e))?;
    }
    Ok(())
}

/// Writes several files so that either all of them are replaced or none: every one goes to its
/// temporary sibling first, and the renames follow only when all were written.
pub fn write_all_atomic(files: &[(&Path, &[u8])]) -> Result<()> {
    let mut written: Vec<PathBuf> = Vec::new();
    let result = (|| {
        for (path, bytes) in files {
            let tmp = tmp_sibling(path);
            written.push(tmp.clone());
            let mut f = fs::File::create(&tmp).map_err(|e| Error::io(path, e))?;
            f.write_all(bytes).map_err(|e| Error::io(path, e))?;
            f.sync_all().map_err(|e| Error::io(path, e))?;
        }
        for (path, _) in files {
            fs::rename(tmp_sibling(path), path).map_err(|e| Error::io(path, e))?;
        }
        Ok(())
    })();
    if result.is_err() {
        for t in &written {
            let _ = fs::remove_file(t);
        }
    }
    result
}

/// True for the names comminute keeps for its own bookkeeping in an output directory (the
/// marker and temporary directories); directory listings and hashes skip them.
pub fn is_bookkeeping(name: &str) -> bool {
    name == MARKER || name.starts_with(TMP_PREFIX)
}

/// The marker's content: who wrote the directory and which entries are theirs.
#[derive(Debug, Default, Serialize, Deserialize)]
struct Marker {
    written_by: String,
    entries: BTreeSet<String>,
}

fn read_marker(dir: &Path) -> Result<Option<Marker>> {
    let p = dir.join(MARKER);
    match fs::read_to_string(&p) {
        Ok(text) => serde_json::from_str(&text).map(Some).map_err(|e| {
            Error::input(format!(
                "{}: not a comminute output marker ({e}); remove it or choose another --out",
                p.display()
            ))
        }),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(None),
        Err(e) => Err(Error::io(&p, e)),
    }
}

fn write_marker(dir: &Path, entries: &BTreeSet<String>) -> Result<()> {
    let m = Marker {
        written_by: format!("comminute {}", env!("CARGO_PKG_VERSION")),
        entries: entries.clone(),
    };
    let text = serde_json::to_string_pretty(&m)
        .map_err(|e| Error::Internal(format!("output marker: {e}")))?;
    write_atomic(&dir.join(MARKER), text.as_bytes())
}

/// The absolute, normalised form of `p` (symbolic links resolved as far as the path exists).
fn absolute(p: &Path) -> PathBuf {
    let abs = if p.is_absolute() {
        p.to_path_buf()
    } else {
        std::env::current_dir()
            .map(|d| d.join(p))
            .unwrap_or_else(|_| p.to_path_buf())
    };
    // Resolve the longest existing prefix, then append the rest lexically.
    let mut existing = abs.clone();
    let mut rest: Vec<std::ffi::OsString> = Vec::new();
    loop {
        if let Ok(c) = existing.canonicalize() {
            let mut out = c;
            for r in rest.iter().rev() {
                out.push(r);
            }
            return normalise(&out);
        }
        match (existing.file_name(), existing.parent()) {
            (Some(n), Some(parent)) => {
                rest.push(n.to_os_string());
                existing = parent.to_path_buf();
            }
            _ => return normalise(&abs),
        }
    }
}

fn normalise(p: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for c in p.components() {
        match c {
            Component::ParentDir => {
                out.pop();
            }
            Component::CurDir => {}
            other => out.push(other.as_os_str()),
        }
    }
    out
}

/// Refuses an output directory `target` that equals or contains one of `inputs` (files or
/// directories the command reads).
pub fn check_not_input(target: &Path, inputs: &[&Path]) -> Result<()> {
    let t = absolute(target);
    for input in inputs {
        let i = absolute(input);
        if i.starts_with(&t) {
            return Err(Error::input(format!(
                "--out {}: {} the input {}; write the outputs to another directory",
                target.display(),
                if i == t { "is" } else { "contains" },
                input.display()
            )));
        }
    }
    Ok(())
}

fn is_empty_dir(dir: &Path) -> Result<bool> {
    Ok(fs::read_dir(dir)
        .map_err(|e| Error::io(dir, e))?
        .next()
        .is_none())
}

/// Makes `target` comminute's output directory: creates it (with the marker) if missing, takes
/// over an empty one, accepts one that already carries the marker, and refuses anything else,
/// or a target that equals or holds one of `inputs`. Returns the entries the marker lists and
/// whether the directory was created now.
pub fn claim_dir(target: &Path, inputs: &[&Path]) -> Result<(BTreeSet<String>, bool)> {
    check_not_input(target, inputs)?;
    if target.exists() && !target.is_dir() {
        return Err(Error::input(format!(
            "--out {}: exists and is not a directory",
            target.display()
        )));
    }
    if target.is_dir() {
        if let Some(m) = read_marker(target)? {
            return Ok((m.entries, false));
        }
        if !is_empty_dir(target)? {
            return Err(Error::input(format!(
                "--out {}: the directory holds files that comminute did not write (it has no {} \
                 marker); nothing was changed. Choose a new or empty directory",
                target.display(),
                MARKER
            )));
        }
        write_marker(target, &BTreeSet::new())?;
        return Ok((BTreeSet::new(), false));
    }
    fs::create_dir_all(target).map_err(|e| Error::io(target, e))?;
    write_marker(target, &BTreeSet::new())?;
    Ok((BTreeSet::new(), true))
}

/// True when process `pid` is running (unix); elsewhere every process counts as running.
fn process_alive(pid: u32) -> bool {
    #[cfg(unix)]
    {
        let Ok(pid) = libc::pid_t::try_from(pid) else {
            return false;
        };
        // SAFETY: kill with signal 0 only checks that the process exists.
        let r = unsafe { libc::kill(pid, 0) };
        r == 0 || std::io::Error::last_os_error().raw_os_error() == Some(libc::EPERM)
    }
    #[cfg(not(unix))]
    {
        let _ = pid;
        true
    }
}

/// Removes the temporary directories that killed runs left in the output directory `dir`.
fn remove_stale_tmp(dir: &Path) {
    let Ok(entries) = fs::read_dir(dir) else {
        return;
    };
    for e in entries.flatten() {
        let name = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = name.strip_prefix(TMP_PREFIX) else {
            continue;
        };
        let stale = match pid.parse::<u32>() {
            Ok(p) => p != std::process::id() && !process_alive(p),
            Err(_) => false,
        };
        if stale {
            let _ = fs::remove_dir_all(e.path());
        }
    }
}

fn remove_entry(p: &Path) -> std::io::Result<()> {
    match fs::symlink_metadata(p) {
        Ok(m) if m.is_dir() => fs::remove_dir_all(p),
        Ok(_) => fs::remove_file(p),
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => Ok(()),
        Err(e) => Err(e),
    }
}

/// An output directory whose new contents are assembled in a temporary directory inside it and
/// moved into place by [`AtomicDir::commit`] (see the module documentation for the rules).
/// Dropped without commit, it removes the temporary directory, and the output directory itself
/// when it was created for this run and holds nothing but the marker.
#[derive(Debug)]
pub struct AtomicDir {
    target: PathBuf,
    tmp: PathBuf,
    owned: BTreeSet<String>,
    created: bool,
    committed: bool,
}

impl AtomicDir {
    /// Claims `target` as an output directory (see [`claim_dir`]) that must not equal or hold any
    /// of `inputs`, and opens a temporary directory inside it for the new outputs.
    pub fn new(target: &Path, inputs: &[&Path]) -> Result<Self> {
        let (owned, created) = claim_dir(target, inputs)?;
        remove_stale_tmp(target);
        let tmp = target.join(format!("{TMP_PREFIX}{}", std::process::id()));
        if tmp.exists() {
            fs::remove_dir_all(&tmp).map_err(|e| Error::io(&tmp, e))?;
        }
        let dir = Self {
            target: target.to_path_buf(),
            tmp,
            owned,
            created,
            committed: false,
        };
        fs::create_dir(&dir.tmp).map_err(|e| Error::io(&dir.tmp, e))?;
        Ok(dir)
    }

    /// The path where a file named `name` is written before the commit (`path("")` is the
    /// temporary directory itself).
    pub fn path(&self, name: &str) -> PathBuf {
        self.tmp.join(name)
    }

    /// Writes one file into the directory under construction.
    pub fn write(&self, name: &str, bytes: &[u8]) -> Result<()> {
        let p = self.path(name);
        fs::write(&p, bytes).map_err(|e| Error::io(&p, e))
    }

    /// Records `name` as an entry comminute writes directly into the output directory during
    /// the run (a checkpoint), so that a later commit may replace or remove it.
    pub fn adopt(&mut self, name: &str) -> Result<()> {
        if self.owned.insert(name.to_string()) {
            write_marker(&self.target, &self.owned)?;
        }
        Ok(())
    }

    /// Moves the finished outputs into place. Entries of an earlier run that this run did not
    /// write again are removed; entries the marker does not list are never touched: if a new
    /// output has the name of such a file, the commit fails and the new outputs are kept in
    /// `DIR/comminute-unsaved-<pid>/`.
    pub fn commit(mut self) -> Result<PathBuf> {
        let mut new: BTreeSet<String> = BTreeSet::new();
        for e in fs::read_dir(&self.tmp).map_err(|e| Error::io(&self.tmp, e))? {
            let e = e.map_err(|e| Error::io(&self.tmp, e))?;
            let name = e.file_name().to_string_lossy().into_owned();
            // A nested output directory's marker stays behind with the temporary directory.
            if !is_bookkeeping(&name) {
                new.insert(name);
            }
        }
        if let Some(clash) = new
            .iter()
            .find(|n| !self.owned.contains(*n) && fs::symlink_metadata(self.target.join(n)).is_ok())
        {
            let keep = self
                .target
                .join(format!("comminute-unsaved-{}", std::process::id()));
            let kept = fs::rename(&self.tmp, &keep).is_ok();
            self.committed = kept;
            return Err(Error::input(format!(
                "--out {}: {} is not comminute's and is left as it is; {}",
                self.target.display(),
                self.target.join(clash).display(),
                if kept {
                    format!("the new outputs are in {}", keep.display())
                } else {
                    "the new outputs were not saved".to_string()
                }
            )));
        }
        // Listed before the move, so an interruption leaves every entry accounted for.
        let union: BTreeSet<String> = self.owned.union(&new).cloned().collect();
        write_marker(&self.target, &union)?;
        let old = self.tmp.join(".comminute-replaced");
        for name in &new {
            let dst = self.target.join(name);
            if fs::symlink_metadata(&dst).is_ok() {
                fs::create_dir_all(&old).map_err(|e| Error::io(&old, e))?;
                fs::rename(&dst, old.join(name)).map_err(|e| Error::io(&dst, e))?;
            }
            fs::rename(self.tmp.join(name), &dst).map_err(|e| Error::io(&dst, e))?;
        }
        for name in self.owned.difference(&new) {
            let p = self.target.join(name);
            remove_entry(&p).map_err(|e| Error::io(&p, e))?;
        }
        write_marker(&self.target, &new)?;
        let _ = fs::remove_dir_all(&self.tmp);
        self.owned = new;
        self.committed = true;
        Ok(self.target.clone())
    }
}

impl Drop for AtomicDir {
    fn drop(&mut self) {
        if self.committed {
            return;
        }
        let _ = fs::remove_dir_all(&self.tmp);
        if self.created {
            let only_marker = fs::read_dir(&self.target)
                .map(|it| {
                    it.flatten()
                        .all(|e| e.file_name().to_string_lossy() == MARKER)
                })
                .unwrap_or(false);
            if only_marker {
                let _ = fs::remove_file(self.target.join(MARKER));
                let _ = fs::remove_dir(&self.target);
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn names(dir: &Path) -> Vec<String> {
        let mut v: Vec<String> = fs::read_dir(dir)
            .unwrap()
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .collect();
        v.sort();
        v
    }

    #[test]
    fn a_new_directory_gets_the_outputs_and_the_marker() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("a/b");
        let d = AtomicDir::new(&out, &[]).unwrap();
        d.write("x.csv", b"1").unwrap();
        d.commit().unwrap();
        assert_eq!(names(&out), vec![MARKER.to_string(), "x.csv".into()]);
    }

    #[test]
    fn a_foreign_non_empty_directory_is_refused_untouched() {
        let root = tempfile::tempdir().unwrap();
        fs::write(root.path().join("mine.txt"), b"keep").unwrap();
        let e = AtomicDir::new(root.path(), &[]).unwrap_err();
        assert_eq!(e.exit_code(), 2);
        assert!(e.to_string().contains("did not write"), "{e}");
        assert_eq!(names(root.path()), vec!["mine.txt".to_string()]);
    }

    #[test]
    fn a_rerun_replaces_only_its_own_entries() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("o");
        let d = AtomicDir::new(&out, &[]).unwrap();
        d.write("a.csv", b"old").unwrap();
        d.write("b.csv", b"old").unwrap();
        d.commit().unwrap();
        fs::write(out.join("notes.txt"), b"user").unwrap();
        let d = AtomicDir::new(&out, &[]).unwrap();
        d.write("a.csv", b"new").unwrap();
        d.commit().unwrap();
        assert_eq!(fs::read(out.join("a.csv")).unwrap(), b"new");
        assert!(!out.join("b.csv").exists(), "stale own output removed");
        assert_eq!(fs::read(out.join("notes.txt")).unwrap(), b"user");
    }

    #[test]
    fn a_new_output_never_overwrites_a_user_file_of_the_same_name() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("o");
        AtomicDir::new(&out, &[]).unwrap().commit().unwrap();
        fs::write(out.join("summary.json"), b"user").unwrap();
        let d = AtomicDir::new(&out, &[]).unwrap();
        d.write("summary.json", b"ours").unwrap();
        let e = d.commit().unwrap_err();
        assert!(e.to_string().contains("not comminute's"), "{e}");
        assert_eq!(fs::read(out.join("summary.json")).unwrap(), b"user");
    }

    #[test]
    fn an_output_that_holds_an_input_is_refused() {
        let root = tempfile::tempdir().unwrap();
        let input = root.path().join("case/in.liggghts");
        fs::create_dir_all(input.parent().unwrap()).unwrap();
        fs::write(&input, b"run 1").unwrap();
        let e = AtomicDir::new(&root.path().join("case/./"), &[&input]).unwrap_err();
        assert!(e.to_string().contains("contains the input"), "{e}");
        let e = AtomicDir::new(&input, &[&input]).unwrap_err();
        assert!(e.to_string().contains("is the input"), "{e}");
        assert_eq!(fs::read(&input).unwrap(), b"run 1");
    }

    #[test]
    fn a_failed_run_leaves_no_new_directory_and_the_old_outputs_whole() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("fresh");
        {
            let d = AtomicDir::new(&out, &[]).unwrap();
            d.write("half.csv", b"1").unwrap();
        }
        assert!(!out.exists());
        let d = AtomicDir::new(&out, &[]).unwrap();
        d.write("a.csv", b"old").unwrap();
        d.commit().unwrap();
        {
            let d = AtomicDir::new(&out, &[]).unwrap();
            d.write("a.csv", b"half").unwrap();
        }
        assert_eq!(names(&out), vec![MARKER.to_string(), "a.csv".into()]);
        assert_eq!(fs::read(out.join("a.csv")).unwrap(), b"old");
    }

    #[test]
    fn a_killed_run_leaves_a_temporary_directory_the_next_run_removes() {
        let root = tempfile::tempdir().unwrap();
        let out = root.path().join("o");
        AtomicDir::new(&out, &[]).unwrap().commit().unwrap();
        // No process has PID 2^31 - 2 (above the Linux limit of 2^22).
        let stale = out.join(format!("{TMP_PREFIX}{}", 2_147_483_646u32));
        fs::create_dir(&stale).unwrap();
        let d = AtomicDir::new(&out, &[]).unwrap();
        assert!(!stale.exists());
        d.commit().unwrap();
    }
}
