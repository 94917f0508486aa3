//! `comminute liggghts compare`: a LIGGGHTS reference run (the files of
//! shared/reference/liggghts/<case>/) side by side with a `comminute liggghts run` of the same
//! script: first breaks, the order of the breaks, totals, fragments, and the plate force against
//! closure up to the first break, with the differences measured.

use crate::error::{Error, Result};
use serde::Serialize;
use std::path::Path;

/// One bond break: LIGGGHTS step and the one-based atom ids (unordered).
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Break {
    /// LIGGGHTS step number.
    pub step: u64,
    /// Smaller atom id.
    pub i: u64,
    /// Larger atom id.
    pub j: u64,
}

/// The comparison.
#[derive(Debug, Clone, Serialize)]
pub struct Comparison {
    /// First break step in the reference and in ours.
    pub first_break_step: [Option<u64>; 2],
    /// Relative difference of the closure at the first break (ours / reference - 1).
    pub first_break_closure_rel: Option<f64>,
    /// How many of the first breaks are the same bonds in the same order.
    pub same_leading_breaks: usize,
    /// Bonds broken: reference, ours.
    pub bonds_broken: [usize; 2],
    /// True when our run stopped early (`--max-steps`): totals are then not comparable.
    pub ours_truncated: bool,
    /// Fragments: reference, ours.
    pub fragments: [Option<u64>; 2],
    /// Peak force on the top plate (N): reference, ours.
    pub peak_force_n: [f64; 2],
    /// Largest |F_ours - F_ref| at the reference's closures before the first break, over the
    /// largest reference force there.
    pub force_before_break_rel: Option<f64>,
    /// (closure m, F_ref N, F_ours N) at the reference's samples, for plots.
    #[serde(skip)]
    pub force_curves: Vec<(f64, f64, Option<f64>)>,
}

fn read(path: &Path) -> Result<String> {
    std::fs::read_to_string(path).map_err(|e| Error::io(path, e))
}

fn parse_err(path: &Path, line: usize, what: &str) -> Error {
    Error::input(format!("{}: line {line}: {what}", path.display()))
}

/// Rows of a CSV file with a header, as numbers in the named columns.
fn columns(path: &Path, names: &[&str]) -> Result<Vec<Vec<f64>>> {
    let text = read(path)?;
    let mut lines = text.lines();
    let header: Vec<&str> = lines
        .next()
        .unwrap_or("")
        .split(',')
        .map(str::trim)
        .collect();
    let idx: Vec<usize> = names
        .iter()
        .map(|n| {
            header
                .iter()
                .position(|h| h == n)
                .ok_or_else(|| Error::input(format!("{}: no column '{n}'", path.display())))
        })
        .collect::<Result<_>>()?;
    lines
        .enumerate()
        .filter(|(_, l)| !l.trim().is_empty())
        .map(|(k, l)| {
            let c: Vec<&str> = l.split(',').collect();
            if c.len() != header.len() {
                return Err(parse_err(
                    path,
                    k + 2,
                    &format!(
                        "{} fields where the header has {}: the file is truncated or malformed",
                        c.len(),
                        header.len()
                    ),
                ));
            }
            idx.iter()
                .zip(names)
                .map(|(&i, n)| {
                    let v = c.get(i).copied().unwrap_or("");
                    v.trim()
                        .parse::<f64>()
                        .ok()
                        .filter(|x| x.is_finite())
                        .ok_or_else(|| {
                            parse_err(
                                path,
                                k + 2,
                                &format!("field '{n}': '{v}' is not a finite number"),
                            )
                        })
                })
                .collect()
        })
        .collect()
}

/// Breaks of a reference `broken_bonds_vs_time.csv` or our `breaks.csv`.
fn breaks(path: &Path, i_col: &str, j_col: &str) -> Result<Vec<Break>> {
    Ok(columns(path, &["step", i_col, j_col])?
        .into_iter()
        .map(|r| {
            let (a, b) = (r[1] as u64, r[2] as u64);
            Break {
                step: r[0] as u64,
                i: a.min(b),
                j: a.max(b),
            }
        })
        .collect())
}

/// What a LIGGGHTS run left: its breaks, the top-plate force against closure, fragments.
#[derive(Debug, Clone, Default)]
pub struct LiggghtsRun {
    /// Breaks in order (steps as the run resolved them).
    pub breaks: Vec<Break>,
    /// Closure at the first break (m).
    pub first_break_closure_m: Option<f64>,
    /// (closure m, compressive force on the top plate N).
    pub force: Vec<(f64, f64)>,
    /// Fragments at the end.
    pub fragments: Option<u64>,
}

/// Reads a LIGGGHTS folder in either form: a reference case of shared/reference/liggghts/
/// (`broken_bonds_vs_time.csv`, `force_vs_displacement.csv`, `results.json`), or the raw output
/// of a script from `comminute liggghts export` (`wall_force.txt`, `bonds_initial.txt`,
/// `bonds_t_*.txt`, `bonds_final.txt`, `params.json`).
pub fn read_liggghts(dir: &Path) -> Result<LiggghtsRun> {
    if dir.join("broken_bonds_vs_time.csv").exists() {
        let file = dir.join("broken_bonds_vs_time.csv");
        let breaks = breaks(&file, "atom_i", "atom_j")?;
        let results: serde_json::Value = serde_json::from_str(&read(&dir.join("results.json"))?)
            .map_err(|e| Error::input(format!("{}: {e}", dir.join("results.json").display())))?;
        if let Some(total) = results["broken_total"].as_u64() {
            if total != breaks.len() as u64 {
                return Err(Error::input(format!(
                    "{}: {} breaks listed, but {} says broken_total = {total}: the file is \
                     truncated or from another run",
                    file.display(),
                    breaks.len(),
                    dir.join("results.json").display()
                )));
            }
        }
        let first = columns(&file, &["closure_m"])?.first().map(|r| r[0]);
        let force = columns(
            &dir.join("force_vs_displacement.csv"),
            &["closure_m", "F_top_compressive_N"],
        )?
        .into_iter()
        .map(|r| (r[0], r[1]))
        .collect();
        return Ok(LiggghtsRun {
            breaks,
            first_break_closure_m: first,
            force,
            fragments: results["fragments_final"].as_u64(),
        });
    }
    if dir.join("wall_force.txt").exists() {
        return read_raw(dir);
    }
    Err(Error::input(format!(
        "{}: neither a LIGGGHTS reference case (broken_bonds_vs_time.csv) nor the output of an \
         exported script (wall_force.txt)",
        dir.display()
    )))
}

/// The (i, j) pairs of a LIGGGHTS local dump of `c_bl[1] c_bl[2] c_bl[3]` (ids one-based), and
/// its time step.
fn bond_dump(path: &Path) -> Result<(u64, Vec<(u64, u64)>)> {
    let text = read(path)?;
    let mut lines = text.lines().enumerate();
    let mut step = None;
    let mut pairs = Vec::new();
    while let Some((k, l)) = lines.next() {
        if l.starts_with("ITEM: TIMESTEP") {
            let (k2, v) = lines.next().unwrap_or((k, ""));
            step = Some(v.trim().parse::<u64>().map_err(|_| {
                parse_err(
                    path,
                    k2 + 1,
                    &format!("time step '{}' is not a number", v.trim()),
                )
            })?);
        } else if l.starts_with("ITEM: ENTRIES") {
            for (k2, e) in lines.by_ref() {
                let c: Vec<&str> = e.split_whitespace().collect();
                if c.is_empty() {
                    continue;
                }
                let id = |s: Option<&&str>| s.and_then(|v| v.parse::<f64>().ok());
                match (id(c.first()), id(c.get(1))) {
                    (Some(a), Some(b)) if a >= 1.0 && b >= 1.0 => {
                        let (a, b) = (a as u64, b as u64);
                        pairs.push((a.min(b), a.max(b)));
                    }
                    _ => {
                        return Err(parse_err(
                            path,
                            k2 + 1,
                            &format!("expected 'atom_i atom_j L0', got '{e}'"),
                        ))
                    }
                }
            }
        }
    }
    let step = step.ok_or_else(|| parse_err(path, 1, "no 'ITEM: TIMESTEP'"))?;
    Ok((step, pairs))
}

fn read_raw(dir: &Path) -> Result<LiggghtsRun> {
    let params_path = dir.join("params.json");
    let params: serde_json::Value = serde_json::from_str(&read(&params_path)?)
        .map_err(|e| Error::input(format!("{}: {e}", params_path.display())))?;
    let num = |k: &str| {
        params[k].as_f64().ok_or_else(|| {
            Error::input(format!(
                "{}: field '{k}' missing or not a number",
                params_path.display()
            ))
        })
    };
    let (dt, atoms) = (num("dt")?, num("atoms")? as usize);
    // wall_force.txt: the `fix print` of the script, "t z_bot z_top Fz_bot Fz_top KE".
    let wf = dir.join("wall_force.txt");
    let mut force = Vec::new();
    let mut t_closure = Vec::new();
    let mut z0 = None;
    for (k, l) in read(&wf)?.lines().enumerate() {
        let l = l.trim();
        if l.is_empty() || l.starts_with('#') || l.starts_with('t') {
            continue;
        }
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|x| x.parse::<f64>())
            .collect::<std::result::Result<_, _>>()
            .ok()
            .filter(|v: &Vec<f64>| v.len() >= 5 && v.iter().all(|x| x.is_finite()))
            .ok_or_else(|| {
                parse_err(
                    &wf,
                    k + 1,
                    &format!("expected 't zb zt Fbz Ftz KE', got '{l}'"),
                )
            })?;
        let (zb0, zt0) = *z0.get_or_insert((num("z_bot0")?, num("z_top0")?));
        let closure = (v[1] - zb0) - (v[2] - zt0);
        force.push((closure, v[4]));
        t_closure.push((v[0], closure));
    }
    // Breaks: bonds that vanish between consecutive dumps, at the dump's step (the resolution
    // is the dump interval; LIGGGHTS drops a broken bond from the lists at the next
    // re-neighbouring, which the script forces only before the final dump).
    let (_, initial) = bond_dump(&dir.join("bonds_initial.txt"))?;
    let mut dumps: Vec<(u64, Vec<(u64, u64)>)> = Vec::new();
    let entries = std::fs::read_dir(dir).map_err(|e| Error::io(dir, e))?;
    for e in entries {
        let e = e.map_err(|e| Error::io(dir, e))?;
        let name = e.file_name().to_string_lossy().to_string();
        if name.starts_with("bonds_t_") && name.ends_with(".txt") {
            dumps.push(bond_dump(&e.path())?);
        }
    }
    dumps.sort_by_key(|d| d.0);
    let final_path = dir.join("bonds_final.txt");
    if final_path.exists() {
        dumps.push(bond_dump(&final_path)?);
    }
    let mut alive: std::collections::BTreeSet<(u64, u64)> = initial.iter().copied().collect();
    let mut breaks = Vec::new();
    for (step, pairs) in &dumps {
        let now: std::collections::BTreeSet<(u64, u64)> = pairs.iter().copied().collect();
        for &(i, j) in alive.difference(&now) {
            breaks.push(Break { step: *step, i, j });
        }
        alive = now;
    }
    let closure_at = |t: f64| {
        let k = t_closure.partition_point(|p| p.0 < t);
        match (k.checked_sub(1).map(|i| t_closure[i]), t_closure.get(k)) {
            (Some(a), Some(b)) if b.0 > a.0 => Some(a.1 + (b.1 - a.1) * (t - a.0) / (b.0 - a.0)),
            (_, Some(b)) => Some(b.1),
            (Some(a), None) => Some(a.1),
            _ => None,
        }
    };
    let first = breaks.first().and_then(|b| closure_at(b.step as f64 * dt));
    // Fragments: connected components of the surviving bonds.
    let fragments = final_path.exists().then(|| {
        let mut parent: Vec<usize> = (0..atoms).collect();
        fn root(p: &mut [usize], mut i: usize) -> usize {
            while p[i] != i {
                p[i] = p[p[i]];
                i = p[i];
            }
            i
        }
        for &(i, j) in &alive {
            let (a, b) = (i as usize - 1, j as usize - 1);
            if a < atoms && b < atoms {
                let (ra, rb) = (root(&mut parent, a), root(&mut parent, b));
                parent[ra] = rb;
            }
        }
        (0..atoms).filter(|&i| root(&mut parent, i) == i).count() as u64
    });
    Ok(LiggghtsRun {
        breaks,
        first_break_closure_m: first,
        force,
        fragments,
    })
}

/// Compares the LIGGGHTS folder `reference` (either form of [`read_liggghts`]) with our run
/// folder `ours` (from `comminute liggghts run`).
pub fn compare(reference: &Path, ours: &Path) -> Result<Comparison> {
    let lig = read_liggghts(reference)?;
    let ref_breaks = lig.breaks;
    let our_breaks = breaks(&ours.join("breaks.csv"), "atom_i", "atom_j")?;
    let ref_force = lig.force;
    let our_ts = columns(
        &ours.join("timeseries.csv"),
        &["step", "bot_dz_m", "top_dz_m", "top_fz_n"],
    )?;
    let summary: serde_json::Value = serde_json::from_str(&read(&ours.join("summary.json"))?)
        .map_err(|e| Error::input(format!("{}: {e}", ours.join("summary.json").display())))?;
    // Our closure and force on the top plate, by closure.
    let ours_fc: Vec<(f64, f64)> = our_ts.iter().map(|r| (r[1] - r[2], r[3])).collect();
    let interp = |x: f64| -> Option<f64> {
        let k = ours_fc.partition_point(|p| p.0 < x);
        if k == 0 || k >= ours_fc.len() {
            return None;
        }
        let (a, b) = (ours_fc[k - 1], ours_fc[k]);
        (b.0 > a.0).then(|| a.1 + (b.1 - a.1) * (x - a.0) / (b.0 - a.0))
    };
    let ref_first_closure = lig.first_break_closure_m;
    // Closure is linear in the step between samples: interpolate.
    let closure_at = |step: u64| {
        let k = our_ts.partition_point(|r| (r[0] as u64) < step);
        let at = |r: &Vec<f64>| r[1] - r[2];
        match (k.checked_sub(1).and_then(|i| our_ts.get(i)), our_ts.get(k)) {
            (Some(a), Some(b)) if b[0] > a[0] => {
                Some(at(a) + (at(b) - at(a)) * (step as f64 - a[0]) / (b[0] - a[0]))
            }
            (_, Some(b)) => Some(at(b)),
            _ => None,
        }
    };
    let our_first_closure = our_breaks.first().and_then(|b| closure_at(b.step));
    let force_curves: Vec<(f64, f64, Option<f64>)> =
        ref_force.iter().map(|r| (r.0, r.1, interp(r.0))).collect();
    let before: Vec<&(f64, f64, Option<f64>)> = force_curves
        .iter()
        .filter(|c| ref_first_closure.is_none_or(|x| c.0 < x))
        .collect();
    let f_max = before.iter().map(|c| c.1.abs()).fold(0.0, f64::max);
    let worst = before
        .iter()
        .filter_map(|c| Some((c.2? - c.1).abs()))
        .reduce(f64::max);
    let same = ref_breaks
        .iter()
        .zip(&our_breaks)
        .take_while(|(a, b)| a.i == b.i && a.j == b.j)
        .count();
    Ok(Comparison {
        first_break_step: [
            ref_breaks.first().map(|b| b.step),
            our_breaks.first().map(|b| b.step),
        ],
        first_break_closure_rel: match (ref_first_closure, our_first_closure) {
            (Some(r), Some(o)) if r > 0.0 => Some(o / r - 1.0),
            _ => None,
        },
        same_leading_breaks: same,
        bonds_broken: [ref_breaks.len(), our_breaks.len()],
        ours_truncated: summary["truncated"].as_bool().unwrap_or(false),
        fragments: [lig.fragments, summary["fragments"].as_u64()],
        peak_force_n: [
            ref_force.iter().map(|r| r.1).fold(0.0, f64::max),
            ours_fc.iter().map(|r| r.1).fold(0.0, f64::max),
        ],
        force_before_break_rel: worst.filter(|_| f_max > 0.0).map(|w| w / f_max),
        force_curves,
    })
}
