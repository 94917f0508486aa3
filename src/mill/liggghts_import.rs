//! `comminute mill import DECK --out DIR`: the outputs of a deck written by
//! [`super::liggghts_deck`] and run in LIGGGHTS (serially or on MPI ranks) turned into the
//! files `comminute mill` writes: `stress_energy.csv`, `summary.json` and `stress_energy.svg`.
//!
//! Collisions are found in the contact snapshots as the reference's `postprocess.py` and the
//! mill's 5-step sampling emulation find them: a pair of beads in contact in a window's
//! snapshot `k >= 1` and not in snapshot `k - 1` began a collision; its onset approach rate is
//! rebuilt by integrating the isolated Hertz collision backwards from the first snapshot
//! ([`super::stats::BinaryCollision::onset_velocity`], with the pair's own reduced radius and mass),
//! or, for a contact that does not open within 1.2 snapshot intervals, estimated from the
//! elastic energy in its overlap. A pair listed twice in one snapshot (a pair across two MPI
//! ranks) counts once. Torques and kinetic energies are the means of `ave.txt` rows wholly in
//! the measurement; the speed comes from the loop times of `log.liggghts`.

use super::liggghts_deck::{DeckInfo, CONTACT_COLUMNS};
use super::stats::{self, BinaryCollision, LogHist};
use super::EnergyStats;
use crate::dem::contact::HertzMindlin;
use crate::error::{Error, Result};
use serde::Serialize;
use std::collections::HashMap;
use std::io::BufRead;
use std::path::Path;

/// What an imported LIGGGHTS mill run measured; the keys `comminute mill` gives in its
/// `summary.json` where they exist for a run seen through snapshots.
#[derive(Debug, Clone, Serialize)]
pub struct ImportedMill {
    /// Where the figures come from.
    pub source: String,
    /// The deck's description.
    pub description: String,
    /// Bead-bead collisions per second, from the snapshots (the only onsets a dump shows).
    pub collisions_per_s: f64,
    /// The same (the key of `comminute mill`'s sampling emulation).
    pub collisions_per_s_sampled: f64,
    /// Stress events per bead and second (2 x collisions / beads).
    pub stress_frequency_per_bead_per_s: f64,
    /// Bead-bead stress events per second and m3 of free volume.
    pub stress_frequency_per_m3_s: f64,
    /// Onset normal energy 1/2 m* v_n^2 of the collisions (J), rebuilt from the snapshots.
    pub stress_energy: EnergyStats,
    /// The same (the key of `comminute mill`'s sampling emulation).
    pub stress_energy_sampled: EnergyStats,
    /// Fraction of collisions whose rebuild fell back to the elastic estimate.
    pub sampled_fallback_fraction: f64,
    /// Contact entries listed twice in one snapshot and counted once.
    pub duplicate_entries: u64,
    /// Mean translational kinetic energy per bead over the measurement (J).
    pub mean_kinetic_energy_j: f64,
    /// Mean rotational kinetic energy of all beads over the measurement (J).
    pub rotational_kinetic_energy_j: f64,
    /// Mean torque z on the stirrer from the beads (N m; negative = resisting a positive
    /// rotation).
    pub stirrer_torque_nm: f64,
    /// Mean torque z on the chamber (N m).
    pub chamber_torque_nm: f64,
    /// Power drawn: -torque x omega (W).
    pub power_w: f64,
    /// Bead-steps per wall-clock second of LIGGGHTS's loops (dumps included), if its log was
    /// found.
    pub particle_steps_per_second: Option<f64>,
    /// Wall-clock seconds of LIGGGHTS's loops, if its log was found.
    pub wall_seconds: Option<f64>,
    /// MPI ranks LIGGGHTS ran on, if its log was found.
    pub mpi_ranks: Option<usize>,
    /// Beads.
    pub n_beads: usize,
    /// Tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Angular velocity (rad/s).
    pub omega_rad_s: f64,
    /// Steps.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
    /// Simulated time (s).
    pub duration_s: f64,
    /// Seconds over which onsets were counted.
    pub counting_time_s: f64,
    /// Net free volume, fluid + beads (m3).
    pub chamber_volume_m3: f64,
    /// The scene was wet and its fluid was not exported.
    pub fluid_dropped: bool,
}

/// Reads the deck in `deck` and its LIGGGHTS outputs, and writes the mill's outputs into
/// `out_dir` (replaced atomically).
pub fn import(deck: &Path, out_dir: &Path, progress: bool) -> Result<ImportedMill> {
    let info_path = deck.join("mill.json");
    let text = std::fs::read_to_string(&info_path).map_err(|e| Error::io(&info_path, e))?;
    let d: DeckInfo = serde_json::from_str(&text).map_err(|e| {
        Error::input(format!(
            "{}: {e} (not a deck of comminute mill export)",
            info_path.display()
        ))
    })?;
    let (radius, mass) = read_beads(&deck.join("beads.data"), d.n_beads)?;
    let law = HertzMindlin::new(d.youngs_pa, d.poisson, d.restitution, d.friction);
    let mut energies = Vec::new();
    let mut hist = LogHist::default();
    let (mut fallback, mut duplicates) = (0u64, 0u64);
    let pb = if progress {
        crate::output::Output {
            json: false,
            quiet: false,
            yes: false,
        }
        .progress(d.windows.len() as u64, "import")
    } else {
        indicatif::ProgressBar::hidden()
    };
    for (j, &[start, len]) in d.windows.iter().enumerate() {
        let path = deck.join(format!("contacts_w{j}.txt"));
        let w = window_onsets(&path, &d, start, len, |i, k| {
            let (ri, rj, mi, mj) = (radius[i], radius[k], mass[i], mass[k]);
            BinaryCollision {
                y_eff: law.y_eff,
                r_eff: ri * rj / (ri + rj),
                m_eff: mi * mj / (mi + mj),
                beta: law.beta,
            }
        })?;
        fallback += w.fallback;
        duplicates += w.duplicates;
        for e in w.energies {
            hist.add(e);
            energies.push(e);
        }
        pb.inc(1);
    }
    pb.finish_and_clear();
    let ave = read_ave(&deck.join("ave.txt"), &d)?;
    let log = read_log(&deck.join("log.liggghts"));
    let counting = d.counting_time_s();
    let n_coll = energies.len();
    let cps = n_coll as f64 / counting;
    let st = EnergyStats::of(&mut energies);
    let summary = ImportedMill {
        source: "LIGGGHTS, imported by comminute mill import".into(),
        description: d.description.clone(),
        collisions_per_s: cps,
        collisions_per_s_sampled: cps,
        stress_frequency_per_bead_per_s: 2.0 * cps / d.n_beads as f64,
        stress_frequency_per_m3_s: 2.0 * cps / d.free_volume_m3,
        stress_energy: st,
        stress_energy_sampled: st,
        sampled_fallback_fraction: fallback as f64 / n_coll.max(1) as f64,
        duplicate_entries: duplicates,
        mean_kinetic_energy_j: ave.ke_trans_j / d.n_beads as f64,
        rotational_kinetic_energy_j: ave.ke_rot_j,
        stirrer_torque_nm: ave.torque_nm[1],
        chamber_torque_nm: ave.torque_nm[0],
        power_w: -ave.torque_nm[1] * d.omega_rad_s,
        particle_steps_per_second: log.map(|l| l.steps as f64 * d.n_beads as f64 / l.seconds),
        wall_seconds: log.map(|l| l.seconds),
        mpi_ranks: log.map(|l| l.ranks),
        n_beads: d.n_beads,
        tip_speed_m_s: d.tip_speed_m_s,
        omega_rad_s: d.omega_rad_s,
        steps: d.n_total,
        dt_s: d.dt_s,
        duration_s: d.n_total as f64 * d.dt_s,
        counting_time_s: counting,
        chamber_volume_m3: d.free_volume_m3,
        fluid_dropped: d.fluid_dropped,
    };
    let dir = crate::io::AtomicDir::new(out_dir, &[deck])?;
    dir.write("stress_energy.csv", hist.rate_csv(counting).as_bytes())?;
    let t = hist.total().max(1) as f64;
    let curve: Vec<(f64, f64)> = (0..stats::N_BINS)
        .map(|k| {
            (
                (stats::edge(k) * stats::edge(k + 1)).sqrt(),
                hist.counts[k] as f64 / t,
            )
        })
        .collect();
    let svg = crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title: &format!(
                "Bead-bead stress energy (LIGGGHTS), tip speed {} m/s",
                d.tip_speed_m_s
            ),
            x_label: "onset normal energy 1/2 m* v_n^2 (J)",
            y_label: "fraction of collisions per 0.1 decade",
            x_scale: crate::plot::Scale::Log,
            y_scale: crate::plot::Scale::Log,
        },
        &[("LIGGGHTS, snapshots".to_string(), curve)],
    )?;
    dir.write("stress_energy.svg", svg.as_bytes())?;
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary.json: {e}")))?;
    dir.write("summary.json", json.as_bytes())?;
    dir.commit()?;
    Ok(summary)
}

/// Radius (m) and mass (kg) of atoms 1..=n of a deck's `beads.data`.
fn read_beads(path: &Path, n: usize) -> Result<(Vec<f64>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let (mut radius, mut mass) = (vec![f64::NAN; n], vec![f64::NAN; n]);
    let mut in_atoms = false;
    for (k, line) in text.lines().enumerate() {
        let l = line.trim();
        if l.is_empty() {
            continue;
        }
        if l.chars().next().is_some_and(|c| c.is_ascii_alphabetic()) {
            in_atoms = l.starts_with("Atoms");
            continue;
        }
        if !in_atoms {
            continue;
        }
        let bad = || {
            Error::input(format!(
                "{}:{}: not an atom line `id type diameter density x y z`: {l}",
                path.display(),
                k + 1
            ))
        };
        let f: Vec<&str> = l.split_whitespace().collect();
        if f.len() < 7 {
            return Err(bad());
        }
        let id: usize = f[0].parse().map_err(|_| bad())?;
        let dia: f64 = f[2].parse().map_err(|_| bad())?;
        let rho: f64 = f[3].parse().map_err(|_| bad())?;
        if id == 0 || id > n || !(dia > 0.0 && rho > 0.0) {
            return Err(bad());
        }
        let r = 0.5 * dia;
        radius[id - 1] = r;
        mass[id - 1] = rho * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
    }
    if let Some(k) = radius.iter().position(|r| r.is_nan()) {
        return Err(Error::input(format!(
            "{}: atom {} of {n} missing",
            path.display(),
            k + 1
        )));
    }
    Ok((radius, mass))
}

/// The collisions of one window.
struct WindowOnsets {
    energies: Vec<f64>,
    fallback: u64,
    duplicates: u64,
}

/// Reads window file `path` (snapshots every `d.sample_every` steps from `start` to
/// `start + len`) and rebuilds the onset energy of every collision that began in it, with
/// `model(i, j)` the normal contact of atoms `i`, `j` (zero-based).
fn window_onsets(
    path: &Path,
    d: &DeckInfo,
    start: u64,
    len: u64,
    model: impl Fn(usize, usize) -> BinaryCollision,
) -> Result<WindowOnsets> {
    let file = std::fs::File::open(path).map_err(|e| {
        Error::input(format!(
            "{}: {e} (run the deck in LIGGGHTS first: liggghts -in in.run)",
            path.display()
        ))
    })?;
    let mut lines = std::io::BufReader::new(file).lines().enumerate();
    let mut next = |what: &str| -> Result<(usize, String)> {
        match lines.next() {
            Some((k, Ok(l))) => Ok((k + 1, l)),
            Some((k, Err(e))) => Err(Error::input(format!("{}:{}: {e}", path.display(), k + 1))),
            None => Err(Error::input(format!(
                "{}: ends before {what} (an unfinished run?)",
                path.display()
            ))),
        }
    };
    let nc = d.sample_every;
    let snapshots = len / nc + 1;
    let dt = d.dt_s;
    // Per pair (lo, hi): the last snapshot that listed it.
    let mut last: HashMap<(u32, u32), u64> = HashMap::new();
    let mut out = WindowOnsets {
        energies: Vec::new(),
        fallback: 0,
        duplicates: 0,
    };
    let mut f = [0.0f64; CONTACT_COLUMNS];
    for snap in 0..snapshots {
        let (k, l) = next("a snapshot")?;
        if l.trim() != "ITEM: TIMESTEP" {
            return Err(Error::input(format!(
                "{}:{k}: expected `ITEM: TIMESTEP`, found `{l}`",
                path.display()
            )));
        }
        let (k, l) = next("a time step")?;
        let step: u64 = l
            .trim()
            .parse()
            .map_err(|_| Error::input(format!("{}:{k}: not a time step: `{l}`", path.display())))?;
        if step != start + snap * nc {
            return Err(Error::input(format!(
                "{}:{k}: snapshot {snap} is at step {step}, but the deck's mill.json puts it at \
                 step {} (the outputs of another deck?)",
                path.display(),
                start + snap * nc
            )));
        }
        let (_, _) = next("`ITEM: NUMBER OF ENTRIES`")?;
        let (k, l) = next("the number of entries")?;
        let n: usize = l.trim().parse().map_err(|_| {
            Error::input(format!(
                "{}:{k}: not a number of entries: `{l}`",
                path.display()
            ))
        })?;
        // `ITEM: BOX BOUNDS ...`, three lines of bounds, `ITEM: ENTRIES ...`.
        for _ in 0..5 {
            next("the box bounds and the entries' header")?;
        }
        for _ in 0..n {
            let (k, l) = next("an entry")?;
            let mut c = 0;
            for (slot, x) in f.iter_mut().zip(l.split_whitespace()) {
                *slot = x.parse::<f64>().unwrap_or(f64::NAN);
                c += 1;
            }
            if c != CONTACT_COLUMNS
                || l.split_whitespace().count() != CONTACT_COLUMNS
                || f.iter().any(|x| !x.is_finite())
            {
                return Err(Error::input(format!(
                    "{}:{k}: a contact entry needs {CONTACT_COLUMNS} finite numbers (pos vel id \
                     force_normal delta): `{l}`",
                    path.display()
                )));
            }
            let (a, b) = (f[12] as usize, f[13] as usize);
            if a == 0 || b == 0 || a > d.n_beads || b > d.n_beads || a == b {
                return Err(Error::input(format!(
                    "{}:{k}: atom ids {a} {b}: not two of the deck's {} beads",
                    path.display(),
                    d.n_beads
                )));
            }
            let key = (a.min(b) as u32, a.max(b) as u32);
            let prev = last.insert(key, snap);
            if prev == Some(snap) {
                out.duplicates += 1;
                continue;
            }
            if snap == 0 || prev == Some(snap - 1) {
                continue;
            }
            let dx = [f[3] - f[0], f[4] - f[1], f[5] - f[2]];
            let dist = (dx[0] * dx[0] + dx[1] * dx[1] + dx[2] * dx[2]).sqrt();
            let vn =
                ((f[6] - f[9]) * dx[0] + (f[7] - f[10]) * dx[1] + (f[8] - f[11]) * dx[2]) / dist;
            let dn = f[18];
            let hz = model(a - 1, b - 1);
            let v = match hz.onset_velocity(dn, vn, dt / 20.0, 1.2 * nc as f64 * dt) {
                Some(v) => v,
                None => {
                    out.fallback += 1;
                    hz.elastic_estimate(dn, vn)
                }
            };
            out.energies.push(0.5 * hz.m_eff * v * v);
        }
    }
    Ok(out)
}

/// Means over the measurement of `ave.txt`.
struct AveMeans {
    ke_trans_j: f64,
    ke_rot_j: f64,
    /// Chamber, stirrer (0 for a mesh the deck does not have).
    torque_nm: [f64; 2],
}

/// Means of the `ave.txt` rows whose block lies wholly in the measurement.
fn read_ave(path: &Path, d: &DeckInfo) -> Result<AveMeans> {
    let text = std::fs::read_to_string(path).map_err(|e| {
        Error::input(format!(
            "{}: {e} (run the deck in LIGGGHTS first)",
            path.display()
        ))
    })?;
    let cols = 4 + d.meshes.len();
    let mut sum = vec![0.0; cols];
    let mut rows = 0usize;
    for (k, l) in text.lines().enumerate() {
        if l.starts_with('#') || l.trim().is_empty() {
            continue;
        }
        let v: Vec<f64> = l
            .split_whitespace()
            .map(|x| x.parse::<f64>().unwrap_or(f64::NAN))
            .collect();
        if v.len() != cols || v.iter().any(|x| !x.is_finite()) {
            return Err(Error::input(format!(
                "{}:{}: expected {cols} finite numbers (step t KE_trans KE_rot and a torque per \
                 mesh): `{l}`",
                path.display(),
                k + 1
            )));
        }
        if (v[0] as u64) < d.n_spinup + d.ave_block_steps {
            continue;
        }
        for (s, x) in sum.iter_mut().zip(&v) {
            *s += x;
        }
        rows += 1;
    }
    if rows == 0 {
        return Err(Error::input(format!(
            "{}: no row in the measurement (after step {}): an unfinished run?",
            path.display(),
            d.n_spinup + d.ave_block_steps
        )));
    }
    let mean = |c: usize| sum[c] / rows as f64;
    let mut torque_nm = [0.0; 2];
    for (m, name) in d.meshes.iter().enumerate() {
        let slot = if name == "stirrer" { 1 } else { 0 };
        torque_nm[slot] = mean(4 + m);
    }
    Ok(AveMeans {
        ke_trans_j: mean(2),
        ke_rot_j: mean(3),
        torque_nm,
    })
}

/// LIGGGHTS's loop times.
#[derive(Debug, Clone, Copy)]
struct LoopTimes {
    seconds: f64,
    steps: u64,
    ranks: usize,
}

/// Sums the `Loop time of T on P procs for N steps` lines of a LIGGGHTS log; `None` without a
/// log.
fn read_log(path: &Path) -> Option<LoopTimes> {
    let text = std::fs::read_to_string(path).ok()?;
    let mut t = LoopTimes {
        seconds: 0.0,
        steps: 0,
        ranks: 0,
    };
    for l in text.lines() {
        let Some(rest) = l.strip_prefix("Loop time of ") else {
            continue;
        };
        let w: Vec<&str> = rest.split_whitespace().collect();
        // T on P procs for N steps with A atoms
        if w.len() >= 6 && w[1] == "on" && w[4] == "for" {
            t.seconds += w[0].parse::<f64>().ok()?;
            t.ranks = w[2].parse().ok()?;
            t.steps += w[5].parse::<u64>().ok()?;
        }
    }
    (t.steps > 0 && t.seconds > 0.0).then_some(t)
}
