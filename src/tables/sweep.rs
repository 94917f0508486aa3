//! Running, resuming, sharding and merging sweeps, and assembling the tables from the case
//! records.
//!
//! A sweep directory holds `sweep.json` (the config text and the number of cases), one file per
//! finished case in `cases/` (written atomically when the case ends, so a killed sweep keeps all
//! finished cases and a resumed one runs only the rest) and, once every case is there, the tables.
//! A case record depends only on the config and the case number, so a resumed, a sharded-and-
//! merged and an uninterrupted sweep give the same files byte for byte (the tables' provenance
//! date aside).

pub use super::assemble::assemble;
use super::cases::{enumerate, run_case, CaseRecord, CaseSpec};
use super::config::Resolved;
use crate::error::{Error, Result};
use crate::io::write_atomic;
use crate::output::Output;
use rayon::prelude::*;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// Format tag of `sweep.json`.
pub const SWEEP_FORMAT: &str = "comminute-sweep/1";

/// The mass ratios at which the fragment table gives the cumulative mass `B(xi)`: 2^-10 ... 1.
pub fn xi_grid() -> Vec<f64> {
    (0..=10).rev().map(|k| 0.5f64.powi(k)).collect()
}

/// `sweep.json`: what identifies a sweep.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SweepFile {
    /// [`SWEEP_FORMAT`].
    pub format: String,
    /// The config text, verbatim.
    pub config: String,
    /// Cases in the whole sweep.
    pub cases_total: usize,
}

/// What a build or merge did.
#[derive(Debug, Clone, Serialize)]
pub struct SweepReport {
    /// Cases in the whole sweep.
    pub cases_total: usize,
    /// Cases of this shard.
    pub cases_in_shard: usize,
    /// Cases found finished when the command started.
    pub cases_already_done: usize,
    /// Cases run by this command.
    pub cases_run: usize,
    /// Cases present now in the directory.
    pub cases_present: usize,
    /// Tables written (when every case is present).
    pub tables: Vec<String>,
    /// Wall time (s).
    pub wall_seconds: f64,
}

pub(super) fn case_path(dir: &Path, k: usize, spec: &CaseSpec) -> PathBuf {
    dir.join("cases")
        .join(format!("{k:06}_{}.json", spec.kind()))
}

/// Parses `k/n` (1 <= k <= n).
pub fn parse_shard(s: &str) -> Result<(usize, usize)> {
    let bad = || Error::input(format!("--shard {s}: expected k/n with 1 <= k <= n"));
    let (a, b) = s.split_once('/').ok_or_else(bad)?;
    let k: usize = a.trim().parse().map_err(|_| bad())?;
    let n: usize = b.trim().parse().map_err(|_| bad())?;
    if n == 0 || k == 0 || k > n {
        return Err(bad());
    }
    Ok((k, n))
}

/// Creates the sweep directory or checks that an existing one belongs to the same config.
fn open_dir(dir: &Path, inputs: &[&Path], res: &Resolved, total: usize) -> Result<()> {
    crate::io::atomic::claim_dir(dir, inputs)?;
    std::fs::create_dir_all(dir.join("cases")).map_err(|e| Error::io(dir, e))?;
    let path = dir.join("sweep.json");
    let want = SweepFile {
        format: SWEEP_FORMAT.into(),
        config: res.text.clone(),
        cases_total: total,
    };
    if path.exists() {
        let have = read_sweep_file(dir)?;
        if have != want {
            let Some(ext) = extends(&have, res)? else {
                return Err(Error::input(format!(
                    "{}: this directory holds a sweep of another config; use a new --out or \
                     the same config",
                    path.display()
                )));
            };
            // An extended sweep: a replaced capture study's cases go (they are rerun), the
            // finished compression cases take their numbers in the new sweep, then the
            // directory belongs to the new config.
            if ext.capture_replaced {
                remove_capture_cases(dir)?;
            }
            renumber_compression(dir, res)?;
            write_sweep_file(&path, &want)?;
        }
    } else {
        write_sweep_file(&path, &want)?;
    }
    write_atomic(&dir.join("config.toml"), res.text.as_bytes())
}

fn write_sweep_file(path: &Path, s: &SweepFile) -> Result<()> {
    let text =
        serde_json::to_string_pretty(s).map_err(|e| Error::Internal(format!("sweep.json: {e}")))?;
    write_atomic(path, text.as_bytes())
}

/// How a new config extends the sweep of a directory.
struct Extension {
    /// The capture study changed: its old cases are removed and all its cases run.
    capture_replaced: bool,
}

/// `Some` when `res` only adds to the sweep in `have`: studies absent there, nodes on the
/// compression study's bond strength, Df, N and closure speed axes (every old node kept, the
/// study otherwise unchanged), or a changed capture study (rerun whole), with every other study
/// unchanged. The old fracture and drag cases are then the first cases of the new sweep with the
/// same numbers, and every old compression case is a case of the new sweep
/// ([`renumber_compression`] gives it its new number): the finished cases stay valid and only
/// the added ones run.
fn extends(have: &SweepFile, res: &Resolved) -> Result<Option<Extension>> {
    let Ok(old) = Resolved::parse(&have.config, "sweep.json") else {
        return Ok(None);
    };
    let mut trimmed = res.config.clone();
    if old.config.fracture.is_none() {
        trimmed.fracture = None;
    }
    if old.config.drag.is_none() {
        trimmed.drag = None;
    }
    if old.config.capture.is_none() {
        trimmed.capture = None;
    }
    let capture_replaced = old.config.capture.is_some() && trimmed.capture != old.config.capture;
    if capture_replaced {
        trimmed.capture = old.config.capture.clone();
    }
    if old.config.compression.is_none() {
        trimmed.compression = None;
    }
    let mut compression_nodes_added = false;
    if let (Some(o), Some(n), Some(oa), Some(na)) = (
        &old.config.compression,
        &trimmed.compression,
        &old.compression,
        &res.compression,
    ) {
        let rest_same = super::config::CompressionSweep {
            strength_pa: o.strength_pa.clone(),
            df: o.df.clone(),
            n_primaries: o.n_primaries.clone(),
            closure_speed_m_s: o.closure_speed_m_s.clone(),
            ..n.clone()
        } == *o;
        let superset = (0..4).all(|k| oa[k].iter().all(|v| na[k].contains(v)));
        if o != n && rest_same && superset {
            trimmed.compression = Some(o.clone());
            compression_nodes_added = true;
        }
    }
    if trimmed != old.config {
        return Ok(None);
    }
    let (before, after) = (enumerate(&old), enumerate(res));
    if before.len() != have.cases_total {
        return Ok(None);
    }
    let kept = if capture_replaced {
        before
            .iter()
            .take_while(|c| !matches!(c, CaseSpec::Capture { .. }))
            .count()
    } else if compression_nodes_added || old.compression.is_some() {
        before
            .iter()
            .take_while(|c| !matches!(c, CaseSpec::Compression { .. }))
            .count()
    } else {
        before.len()
    };
    Ok(after
        .starts_with(&before[..kept])
        .then_some(Extension { capture_replaced }))
}

/// Removes the finished capture cases of `dir` (`cases/*_capture.json`); returns how many.
fn remove_capture_cases(dir: &Path) -> Result<usize> {
    let cases_dir = dir.join("cases");
    let entries = std::fs::read_dir(&cases_dir).map_err(|e| Error::io(&cases_dir, e))?;
    let mut n = 0;
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(&cases_dir, e))?;
        if entry
            .file_name()
            .to_string_lossy()
            .ends_with("_capture.json")
        {
            let p = entry.path();
            std::fs::remove_file(&p).map_err(|e| Error::io(&p, e))?;
            n += 1;
        }
    }
    Ok(n)
}

/// Index of `v` on `axis` (the node within 1e-12 relative of it), if any.
fn node_of(axis: &[f64], v: f64) -> Option<usize> {
    axis.iter()
        .position(|&a| (a - v).abs() <= 1e-12 * a.abs().max(v.abs()))
}

/// Gives every finished compression case in `dir` the number of its node (bond strength, Df,
/// N, closure speed, realisation, read from its record) in the sweep `res`: after nodes were
/// added to the compression axes or a study before it, the cases keep their records and only
/// their numbers change. A case whose node is not in `res` is an error. Idempotent, so a rename
/// interrupted half-way completes when the build is started again; returns the cases moved.
fn renumber_compression(dir: &Path, res: &Resolved) -> Result<usize> {
    let Some(ax) = &res.compression else {
        return Ok(0);
    };
    let cases = enumerate(res);
    let cases_dir = dir.join("cases");
    let entries = std::fs::read_dir(&cases_dir).map_err(|e| Error::io(&cases_dir, e))?;
    let mut moves = Vec::new();
    for entry in entries {
        let entry = entry.map_err(|e| Error::io(&cases_dir, e))?;
        let name = entry.file_name().to_string_lossy().into_owned();
        let Some(num) = name.strip_suffix("_compression.json") else {
            continue;
        };
        let Ok(k) = num.parse::<usize>() else {
            continue;
        };
        let p = entry.path();
        let text = std::fs::read_to_string(&p).map_err(|e| Error::io(&p, e))?;
        let rec: CaseRecord = serde_json::from_str(&text)
            .map_err(|e| Error::input(format!("{}: {e}", p.display())))?;
        let CaseRecord::Compression(r) = rec else {
            return Err(Error::input(format!(
                "{}: not a compression record",
                p.display()
            )));
        };
        let node = (
            node_of(&ax[0], r.strength_pa),
            node_of(&ax[1], r.df),
            node_of(&ax[2], r.n_primaries),
            node_of(&ax[3], r.closure_speed_m_s),
        );
        let target = cases.iter().position(|c| {
            matches!(c, CaseSpec::Compression { strength, df, n, speed, realisation }
                if (Some(*strength), Some(*df), Some(*n), Some(*speed))
                    == node && *realisation == r.realisation)
        });
        let Some(t) = target else {
            return Err(Error::input(format!(
                "{}: its node (bond strength {} Pa, Df {}, N {}, closure speed {} m/s, \
                 realisation {}) is not in the sweep",
                p.display(),
                r.strength_pa,
                r.df,
                r.n_primaries,
                r.closure_speed_m_s,
                r.realisation
            )));
        };
        if t != k {
            moves.push((k, t));
        }
    }
    // Cases moving up go from the highest down, cases moving down (a smaller capture study
    // before them) from the lowest up, so that no target is taken by a case not yet moved.
    moves.sort_unstable_by_key(|&(k, t)| if t > k { (0, usize::MAX - k) } else { (1, k) });
    for &(k, t) in &moves {
        let from = case_path(dir, k, &cases[t]);
        let to = case_path(dir, t, &cases[t]);
        if to.exists() {
            return Err(Error::input(format!(
                "{}: taken while renumbering {} to it",
                to.display(),
                from.display()
            )));
        }
        std::fs::rename(&from, &to).map_err(|e| Error::io(&from, e))?;
    }
    Ok(moves.len())
}

fn read_sweep_file(dir: &Path) -> Result<SweepFile> {
    let path = dir.join("sweep.json");
    let text = std::fs::read_to_string(&path).map_err(|e| Error::io(&path, e))?;
    let s: SweepFile = serde_json::from_str(&text)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    if s.format != SWEEP_FORMAT {
        return Err(Error::input(format!(
            "{}: format '{}', expected '{SWEEP_FORMAT}'",
            path.display(),
            s.format
        )));
    }
    Ok(s)
}

fn record_bytes(rec: &CaseRecord) -> Result<Vec<u8>> {
    serde_json::to_vec_pretty(rec).map_err(|e| Error::Internal(format!("case record: {e}")))
}

/// Runs the cases of `shard` (all when `None`) that are not yet in `dir`, at most `max_cases`
/// of them, in parallel; then, if every case of the sweep is present, writes the tables.
pub fn build(
    res: &Resolved,
    dir: &Path,
    shard: Option<(usize, usize)>,
    max_cases: Option<usize>,
    git_revision: Option<String>,
    out: Output,
) -> Result<SweepReport> {
    let t0 = std::time::Instant::now();
    let cases = enumerate(res);
    open_dir(dir, &[], res, cases.len())?;
    let (k, n) = shard.unwrap_or((1, 1));
    let mine: Vec<usize> = (0..cases.len()).filter(|i| i % n == k - 1).collect();
    let mut pending: Vec<usize> = mine
        .iter()
        .copied()
        .filter(|&i| !case_path(dir, i, &cases[i]).exists())
        .collect();
    let already = mine.len() - pending.len();
    if let Some(m) = max_cases {
        pending.truncate(m);
    }
    out.say(format!(
        "{} cases in the sweep, {} in this shard, {} already done, running {}",
        cases.len(),
        mine.len(),
        already,
        pending.len()
    ));
    let pb = out.progress(pending.len() as u64, "cases");
    pending.par_iter().try_for_each(|&i| -> Result<()> {
        let rec = run_case(res, &cases[i])?;
        write_atomic(&case_path(dir, i, &cases[i]), &record_bytes(&rec)?)?;
        pb.inc(1);
        Ok(())
    })?;
    pb.finish_and_clear();
    let present = (0..cases.len())
        .filter(|&i| case_path(dir, i, &cases[i]).exists())
        .count();
    let tables = if present == cases.len() {
        assemble(res, dir, git_revision)?
    } else {
        Vec::new()
    };
    Ok(SweepReport {
        cases_total: cases.len(),
        cases_in_shard: mine.len(),
        cases_already_done: already,
        cases_run: pending.len(),
        cases_present: present,
        tables,
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}

/// Joins the case files of shard directories into `out_dir` (same config required; a case found
/// in several must be identical) and writes the tables when every case is present.
pub fn merge(
    dirs: &[PathBuf],
    out_dir: &Path,
    git_revision: Option<String>,
) -> Result<SweepReport> {
    let t0 = std::time::Instant::now();
    let first = dirs
        .first()
        .ok_or_else(|| Error::input("tables merge: give at least one shard directory"))?;
    let sweep = read_sweep_file(first)?;
    for d in &dirs[1..] {
        if read_sweep_file(d)? != sweep {
            return Err(Error::input(format!(
                "{}: a shard of another config than {}",
                d.join("sweep.json").display(),
                first.display()
            )));
        }
    }
    let res = Resolved::parse(
        &sweep.config,
        &first.join("sweep.json").display().to_string(),
    )?;
    let cases = enumerate(&res);
    let shard_dirs: Vec<&Path> = dirs.iter().map(PathBuf::as_path).collect();
    open_dir(out_dir, &shard_dirs, &res, cases.len())?;
    let already = (0..cases.len())
        .filter(|&i| case_path(out_dir, i, &cases[i]).exists())
        .count();
    let mut copied = 0;
    for (i, spec) in cases.iter().enumerate() {
        let target = case_path(out_dir, i, spec);
        for d in dirs {
            let src = case_path(d, i, spec);
            if !src.exists() || src == target {
                continue;
            }
            let bytes = std::fs::read(&src).map_err(|e| Error::io(&src, e))?;
            if target.exists() {
                let have = std::fs::read(&target).map_err(|e| Error::io(&target, e))?;
                if have != bytes {
                    return Err(Error::input(format!(
                        "{} differs from {}: the shards disagree on case {i}",
                        src.display(),
                        target.display()
                    )));
                }
            } else {
                write_atomic(&target, &bytes)?;
                copied += 1;
            }
        }
    }
    let present = (0..cases.len())
        .filter(|&i| case_path(out_dir, i, &cases[i]).exists())
        .count();
    let tables = if present == cases.len() {
        assemble(&res, out_dir, git_revision)?
    } else {
        Vec::new()
    };
    Ok(SweepReport {
        cases_total: cases.len(),
        cases_in_shard: cases.len(),
        cases_already_done: already,
        cases_run: copied,
        cases_present: present,
        tables,
        wall_seconds: t0.elapsed().as_secs_f64(),
    })
}
