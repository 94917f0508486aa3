//! The comparison of one script run in comminute and in LIGGGHTS (`comminute liggghts
//! side-by-side`): the text files both wrote (`fix print` tables, `dump custom`/`local`
//! snapshots), the breaks LIGGGHTS reports on its screen, the loop times.
//!
//! Values are compared row by row (the rows of a `fix print` file in order; the lines of each
//! dump snapshot in order, by atom id when the first column is `id`). The relative difference of two values a, b is |a - b| / max(|a|,
//! |b|), counted only where max(|a|, |b|) is above 1e-6 of the column's largest magnitude (a
//! value at round-off level of its column, such as a force component that is zero in exact
//! arithmetic, has no meaningful relative difference). Rows are compared up to the step
//! before the first break (the first column is the step when it holds integers; dump
//! snapshots carry their step).

use crate::error::{Error, Result};
use std::path::Path;

/// A break LIGGGHTS reports on its screen (a `bond_gran.cpp` built with
/// `LIGGGHTS_BOND_DEBUG`): "Broken bond between spheres I and J at step S".
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct ReportedBreak {
    /// LIGGGHTS step.
    pub step: u64,
    /// Atom ids (from 1), the smaller first.
    pub atoms: (u64, u64),
    /// "nstress", "tstress" or "" when not said.
    pub criterion: String,
}

/// The breaks on a LIGGGHTS screen, each pair once (its first report), in step order.
pub fn reported_breaks(screen: &str) -> Vec<ReportedBreak> {
    let mut out: Vec<ReportedBreak> = Vec::new();
    let lines: Vec<&str> = screen.lines().collect();
    for (k, l) in lines.iter().enumerate() {
        let Some(rest) = l.trim().strip_prefix("Broken bond between spheres ") else {
            continue;
        };
        let w: Vec<&str> = rest.split_whitespace().collect();
        // I and J at step S
        let (Some(i), Some(j), Some(s)) = (
            w.first().and_then(|x| x.parse::<u64>().ok()),
            w.get(2).and_then(|x| x.parse::<u64>().ok()),
            w.get(5).and_then(|x| x.parse::<u64>().ok()),
        ) else {
            continue;
        };
        let atoms = (i.min(j), i.max(j));
        if out.iter().any(|b| b.atoms == atoms) {
            continue;
        }
        let mut criterion = String::new();
        for l2 in lines.iter().skip(k + 1).take(4) {
            let t = l2.trim();
            if let Some(c) = t.strip_prefix("it was ") {
                if !criterion.is_empty() {
                    criterion.push('+');
                }
                criterion.push_str(c.trim());
            }
        }
        out.push(ReportedBreak {
            step: s,
            atoms,
            criterion,
        });
    }
    out.sort_by_key(|b| b.step);
    out
}

/// The seconds and steps of each "Loop time of T on P procs for N steps" line.
pub fn loop_times(screen: &str) -> Vec<(f64, u64)> {
    screen
        .lines()
        .filter_map(|l| {
            let rest = l.trim().strip_prefix("Loop time of ")?;
            let w: Vec<&str> = rest.split_whitespace().collect();
            let t = w.first()?.parse::<f64>().ok()?;
            let k = w.iter().position(|x| *x == "for")?;
            let n = w.get(k + 1)?.parse::<u64>().ok()?;
            Some((t, n))
        })
        .collect()
}

/// A text output read back: columns and rows, each row with its step when known.
#[derive(Debug, Clone, Default)]
pub struct Table {
    /// Column names (from the title or the ITEM line; `c1`, `c2`, ... when there is none).
    pub columns: Vec<String>,
    /// (step, values) per row.
    pub rows: Vec<(Option<u64>, Vec<f64>)>,
    /// Lines among the rows that are not numbers (a `print` of words), in order.
    pub text_lines: Vec<String>,
}

/// Reads a `fix print` file (a title line, then numeric rows) or a dump (ITEM blocks).
pub fn read_table(path: &Path) -> Option<Table> {
    let text = std::fs::read_to_string(path).ok()?;
    if text.starts_with("ITEM: TIMESTEP") {
        return read_dump(&text);
    }
    let mut t = Table::default();
    for l in text.lines() {
        let vals: Option<Vec<f64>> = l.split_whitespace().map(|x| x.parse().ok()).collect();
        match vals {
            Some(v) if !v.is_empty() => {
                let step = v
                    .first()
                    .filter(|x| x.fract() == 0.0 && **x >= 0.0)
                    .map(|x| *x as u64);
                t.rows.push((step, v));
            }
            Some(_) => {}
            // Title lines before the rows: the last names the columns.
            None if t.rows.is_empty() && t.text_lines.is_empty() => {
                t.columns = l
                    .trim_start_matches('#')
                    .split_whitespace()
                    .map(str::to_string)
                    .collect()
            }
            None => t.text_lines.push(l.trim_end().to_string()),
        }
    }
    if t.rows.is_empty() {
        return None;
    }
    // The first column is a step only if every row has an integer there.
    if t.rows.iter().any(|r| r.0.is_none()) {
        for r in &mut t.rows {
            r.0 = None;
        }
    }
    let n = t.rows[0].1.len();
    if t.columns.len() != n {
        t.columns = (1..=n).map(|k| format!("c{k}")).collect();
    }
    Some(t)
}

fn read_dump(text: &str) -> Option<Table> {
    let mut t = Table::default();
    let mut lines = text.lines().peekable();
    while let Some(l) = lines.next() {
        if l != "ITEM: TIMESTEP" {
            continue;
        }
        let step: u64 = lines.next()?.trim().parse().ok()?;
        let _ = lines.next()?; // NUMBER OF ...
        let n: usize = lines.next()?.trim().parse().ok()?;
        let _ = lines.next()?; // BOX BOUNDS
        for _ in 0..3 {
            lines.next()?;
        }
        let head = lines.next()?;
        let cols: Vec<String> = head
            .split_whitespace()
            .skip(2)
            .map(str::to_string)
            .collect();
        // Atoms in id order: LIGGGHTS writes them in its storage order unless the script
        // sorts the dump.
        let by_id = cols.first().is_some_and(|c| c == "id");
        t.columns = cols;
        let mut snap = Vec::with_capacity(n);
        for _ in 0..n {
            let v: Vec<f64> = lines
                .next()?
                .split_whitespace()
                .map(|x| x.parse().ok())
                .collect::<Option<_>>()?;
            snap.push((Some(step), v));
        }
        if by_id {
            snap.sort_by(|a, b| a.1[0].total_cmp(&b.1[0]));
        }
        t.rows.extend(snap);
    }
    Some(t)
}

/// The comparison of one file both programs wrote.
#[derive(Debug, Clone, serde::Serialize)]
pub struct FileComparison {
    /// File name (relative to the working directories).
    pub file: String,
    /// Rows in the LIGGGHTS file and in comminute's.
    pub rows: [usize; 2],
    /// Rows compared (same position, before the first break).
    pub rows_compared: usize,
    /// Largest relative difference over the compared rows, per column.
    pub max_rel: Vec<(String, f64)>,
    /// Per column: the first step at which the value falls to exactly 0 after being nonzero
    /// and stays 0 to the end (a broken bond's force), in LIGGGHTS and in comminute.
    pub drop_to_zero_step: Vec<(String, Option<u64>, Option<u64>)>,
    /// Lines of words (not numbers) in each file, and how many of them differ.
    pub text_lines: [usize; 2],
    /// Lines of words that differ (in order; the longer file's extra lines counted).
    pub text_lines_differing: usize,
}

/// The first step at which column `c` falls to exactly 0 and stays there.
fn drop_step(t: &Table, c: usize) -> Option<u64> {
    let mut at = None;
    let mut prev = 0.0;
    for (k, (s, v)) in t.rows.iter().enumerate() {
        let x = *v.get(c)?;
        if x == 0.0 && prev != 0.0 && at.is_none() {
            at = s.or(Some(k as u64));
        } else if x != 0.0 {
            at = None;
        }
        prev = x;
    }
    at
}

/// Compares the table `a` (LIGGGHTS) with `b` (comminute) up to (not including) step
/// `before`.
pub fn compare_tables(file: &str, a: &Table, b: &Table, before: Option<u64>) -> FileComparison {
    let ncol = a.columns.len().min(b.columns.len());
    let keep = |r: &(Option<u64>, Vec<f64>)| match (r.0, before) {
        (Some(s), Some(f)) => s < f,
        _ => true,
    };
    let pairs: Vec<(&Vec<f64>, &Vec<f64>)> = a
        .rows
        .iter()
        .zip(&b.rows)
        .filter(|(x, y)| keep(x) && keep(y) && x.0 == y.0)
        .map(|(x, y)| (&x.1, &y.1))
        .collect();
    let mut max_rel = Vec::new();
    let mut drops = Vec::new();
    for c in 0..ncol {
        let scale = pairs
            .iter()
            .flat_map(|(x, y)| [x.get(c), y.get(c)])
            .flatten()
            .fold(0.0f64, |m, v| m.max(v.abs()));
        let mut worst = 0.0f64;
        for (x, y) in &pairs {
            let (Some(&u), Some(&v)) = (x.get(c), y.get(c)) else {
                continue;
            };
            let m = u.abs().max(v.abs());
            if m > 1e-6 * scale && m > 0.0 {
                worst = worst.max((u - v).abs() / m);
            }
        }
        max_rel.push((a.columns[c].clone(), worst));
        drops.push((a.columns[c].clone(), drop_step(a, c), drop_step(b, c)));
    }
    FileComparison {
        file: file.to_string(),
        rows: [a.rows.len(), b.rows.len()],
        rows_compared: pairs.len(),
        max_rel,
        drop_to_zero_step: drops,
        text_lines: [a.text_lines.len(), b.text_lines.len()],
        text_lines_differing: a
            .text_lines
            .iter()
            .zip(&b.text_lines)
            .filter(|(x, y)| x != y)
            .count()
            + a.text_lines.len().abs_diff(b.text_lines.len()),
    }
}

/// Copies the regular files of `from` (not its subfolders) into `to`; returns their names.
pub fn copy_inputs(from: &Path, to: &Path) -> Result<Vec<String>> {
    let mut names = Vec::new();
    for e in std::fs::read_dir(from).map_err(|e| Error::io(from, e))? {
        let e = e.map_err(|e| Error::io(from, e))?;
        let p = e.path();
        if p.is_file() {
            let name = e.file_name().to_string_lossy().into_owned();
            std::fs::copy(&p, to.join(&name)).map_err(|e| Error::io(&p, e))?;
            names.push(name);
        }
    }
    Ok(names)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn screens_and_tables() {
        let s = "INFO: Setting bond length\n\nBroken bond between spheres 2 and 1 at step 55001\n   it was nstress\n   sigma_break == 1e6\nLoop time of 0.5 on 1 procs for 60000 steps with 2 atoms, finish\n";
        let b = reported_breaks(s);
        assert_eq!(b.len(), 1);
        assert_eq!(b[0].step, 55001);
        assert_eq!(b[0].atoms, (1, 2));
        assert_eq!(b[0].criterion, "nstress");
        assert_eq!(loop_times(s), vec![(0.5, 60000)]);
        let a = Table {
            columns: vec!["step".into(), "f".into()],
            rows: vec![
                (Some(1), vec![1.0, 2.0]),
                (Some(2), vec![2.0, 4.0]),
                (Some(3), vec![3.0, 0.0]),
            ],
            text_lines: vec!["broken".into()],
        };
        let mut b = a.clone();
        b.rows[1].1[1] = 4.0 * (1.0 + 1e-7);
        b.text_lines.push("extra".into());
        let c = compare_tables("f.txt", &a, &b, Some(3));
        assert_eq!(c.rows_compared, 2);
        assert!((c.max_rel[1].1 - 1e-7).abs() < 1e-12);
        assert_eq!(c.drop_to_zero_step[1], ("f".into(), Some(3), Some(3)));
        assert_eq!((c.text_lines, c.text_lines_differing), ([1, 2], 1));
    }

    #[test]
    fn tables_with_titles_words_and_unsorted_dumps() {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("t.txt");
        std::fs::write(&p, "# Time-averaged data for fix a\n# TimeStep v_x v_y\n10 1 2\nbroken in pass 3\n20 3 4\n").unwrap();
        let t = read_table(&p).unwrap();
        assert_eq!(t.columns, vec!["TimeStep", "v_x", "v_y"]);
        assert_eq!(t.rows.len(), 2);
        assert_eq!(t.text_lines, vec!["broken in pass 3"]);
        let d = dir.path().join("d.dump");
        std::fs::write(&d, "ITEM: TIMESTEP\n5\nITEM: NUMBER OF ATOMS\n2\nITEM: BOX BOUNDS ff ff ff\n0 1\n0 1\n0 1\nITEM: ATOMS id x \n2 0.5 \n1 0.25 \n").unwrap();
        let t = read_table(&d).unwrap();
        assert_eq!(
            t.rows,
            vec![(Some(5), vec![1.0, 0.25]), (Some(5), vec![2.0, 0.5])]
        );
    }
}
