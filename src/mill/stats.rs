//! Stress-energy statistics: logarithmic histograms (10 bins per decade from 1e-16 to 1e-1 J, as
//! the reference's postprocess.py), the onset reconstruction of a sampled contact (backward
//! integration of the isolated Hertz collision, the reference's `contact_model.onset_velocity`),
//! percentiles and the Kolmogorov-Smirnov distance on binned distributions.

use crate::dem::contact::hertz_mindlin::HertzNormal;
use crate::error::{Error, Result};
use std::path::Path;

/// Lower edge of the first stress-energy bin (J).
pub const E_MIN_J: f64 = 1e-16;
/// Bins per decade.
pub const BINS_PER_DECADE: usize = 10;
/// Number of bins (1e-16 .. 1e-1 J).
pub const N_BINS: usize = 150;

/// Edge `k` of the stress-energy bins (J), `k = 0..=N_BINS`.
pub fn edge(k: usize) -> f64 {
    10f64.powf(-16.0 + k as f64 / BINS_PER_DECADE as f64)
}

/// Upper edges of the sliding-ratio bins (surface sliding speed at the contact point over the
/// normal approach speed); the last bin is open.
pub const SLIDING_EDGES: [f64; 7] = [0.25, 0.5, 1.0, 2.0, 4.0, 8.0, f64::INFINITY];

/// Contact onsets binned jointly by normal energy (the bins of [`LogHist`]) and sliding ratio
/// ([`SLIDING_EDGES`]); onsets outside the energy bins are not kept.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct SlidingHist {
    /// Counts, energy bin major: `counts[k * SLIDING_EDGES.len() + j]`.
    pub counts: Vec<u64>,
}

impl Default for SlidingHist {
    fn default() -> Self {
        Self {
            counts: vec![0; N_BINS * SLIDING_EDGES.len()],
        }
    }
}

impl SlidingHist {
    /// Adds an onset of normal energy `e` (J) and sliding ratio `s`.
    pub fn add(&mut self, e: f64, s: f64) {
        if let Ok(k) = bin_of(e) {
            let j = SLIDING_EDGES
                .iter()
                .position(|&hi| s < hi)
                .unwrap_or(SLIDING_EDGES.len() - 1);
            self.counts[k * SLIDING_EDGES.len() + j] += 1;
        }
    }

    /// Counts of energy bin `k` over the sliding bins.
    pub fn row(&self, k: usize) -> &[u64] {
        let n = SLIDING_EDGES.len();
        &self.counts[k * n..(k + 1) * n]
    }
}

/// A log-binned histogram with under- and overflow counts.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LogHist {
    /// Counts per bin.
    pub counts: Vec<u64>,
    /// Values below the first edge (and zeros).
    pub under: u64,
    /// Values at or above the last edge.
    pub over: u64,
}

impl Default for LogHist {
    fn default() -> Self {
        Self {
            counts: vec![0; N_BINS],
            under: 0,
            over: 0,
        }
    }
}

/// The bin of energy `e` (J): `Ok(k)` inside, `Err(false)` below the first edge (and NaN),
/// `Err(true)` at or above the last.
pub fn bin_of(e: f64) -> std::result::Result<usize, bool> {
    if e.is_nan() || e < E_MIN_J {
        return Err(false);
    }
    let k = ((e.log10() + 16.0) * BINS_PER_DECADE as f64).floor() as usize;
    // Guard the floating-point edge: compare with the exact edges.
    let mut k = k.min(N_BINS);
    while k > 0 && e < edge(k) {
        k -= 1;
    }
    while k < N_BINS && e >= edge(k + 1) {
        k += 1;
    }
    if k >= N_BINS {
        Err(true)
    } else {
        Ok(k)
    }
}

impl LogHist {
    /// Adds a value (J).
    pub fn add(&mut self, e: f64) {
        match bin_of(e) {
            Ok(k) => self.counts[k] += 1,
            Err(false) => self.under += 1,
            Err(true) => self.over += 1,
        }
    }

    /// Total count.
    pub fn total(&self) -> u64 {
        self.counts.iter().sum::<u64>() + self.under + self.over
    }

    /// Cumulative fraction at the upper edge of each bin (including the underflow).
    pub fn cdf(&self) -> Vec<f64> {
        let n = self.total().max(1) as f64;
        let mut acc = self.under as f64;
        self.counts
            .iter()
            .map(|&c| {
                acc += c as f64;
                acc / n
            })
            .collect()
    }
}

impl LogHist {
    /// The histogram as `stress_energy.csv` (`e_lo_j,e_hi_j,count,rate_per_s`), rates over
    /// `counting_time_s` (s).
    pub fn rate_csv(&self, counting_time_s: f64) -> String {
        use std::fmt::Write as _;
        let mut s = String::from("e_lo_j,e_hi_j,count,rate_per_s\n");
        for (k, &c) in self.counts.iter().enumerate() {
            let _ = writeln!(
                s,
                "{:.4e},{:.4e},{c},{:.6e}",
                edge(k),
                edge(k + 1),
                c as f64 / counting_time_s
            );
        }
        s
    }
}

/// Kolmogorov-Smirnov distance between two binned distributions given by their cumulative
/// fractions at the same bin edges: `max |F1 - F2|` (resolution one bin, 0.1 decade).
pub fn ks_binned(cdf_a: &[f64], cdf_b: &[f64]) -> f64 {
    cdf_a
        .iter()
        .zip(cdf_b)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
}

/// Percentile `q` (0..100) of `v` (sorted in place), linear between ranks as numpy's default.
pub fn percentile(v: &mut [f64], q: f64) -> f64 {
    if v.is_empty() {
        return f64::NAN;
    }
    v.sort_by(f64::total_cmp);
    let pos = q / 100.0 * (v.len() - 1) as f64;
    let lo = pos.floor() as usize;
    let hi = pos.ceil() as usize;
    v[lo] + (pos - lo as f64) * (v[hi] - v[lo])
}

/// An isolated pair in normal Hertz contact, as the reference's `contact_model.py` models it
/// (LIGGGHTS `hertz`): what rebuilds a sampled contact's onset velocity.
#[derive(Debug, Clone, Copy)]
pub struct BinaryCollision {
    /// Y* (Pa).
    pub y_eff: f64,
    /// R* (m).
    pub r_eff: f64,
    /// m* (kg).
    pub m_eff: f64,
    /// beta_e (<= 0).
    pub beta: f64,
}

impl BinaryCollision {
    /// Normal force (repulsive > 0) at overlap `dn` (m) and approach rate `v` (m/s): the
    /// engine's Hertz law ([`HertzNormal`], its normal part) without the force limit.
    #[inline]
    pub fn force(&self, dn: f64, v: f64) -> f64 {
        let dn = dn.max(0.0);
        let h = HertzNormal::at(self.y_eff, self.r_eff, self.m_eff, self.beta, dn);
        h.kn * dn + h.gamma_n * v
    }

    /// Approach rate at contact onset rebuilt from a sampled state (overlap `dn`, approach rate
    /// `v`) by integrating the binary collision backwards (RK4, step `h`) until `dn = 0`; `None`
    /// when the overlap does not close within `tmax` (an enduring, multi-body contact).
    pub fn onset_velocity(&self, dn: f64, v: f64, h: f64, tmax: f64) -> Option<f64> {
        if dn <= 0.0 {
            return Some(v);
        }
        let (mut d, mut u) = (dn, v);
        let rhs = |d: f64, u: f64| (-u, self.force(d, u) / self.m_eff);
        let n = (tmax / h).ceil() as usize;
        for _ in 0..n {
            let (k1d, k1v) = rhs(d, u);
            let (k2d, k2v) = rhs(d + 0.5 * h * k1d, u + 0.5 * h * k1v);
            let (k3d, k3v) = rhs(d + 0.5 * h * k2d, u + 0.5 * h * k2v);
            let (k4d, k4v) = rhs(d + h * k3d, u + h * k3v);
            let d1 = d + h / 6.0 * (k1d + 2.0 * k2d + 2.0 * k3d + k4d);
            let u1 = u + h / 6.0 * (k1v + 2.0 * k2v + 2.0 * k3v + k4v);
            if d1 <= 0.0 {
                let f = d / (d - d1);
                return Some(u + f * (u1 - u));
            }
            d = d1;
            u = u1;
        }
        None
    }

    /// The reference's fallback for an enduring contact: the sampled approach rate plus the
    /// elastic energy stored in the overlap, `sqrt(max(v,0)^2 + 2 U / m*)`.
    pub fn elastic_estimate(&self, dn: f64, v: f64) -> f64 {
        let dn = dn.max(0.0);
        let kn = HertzNormal::at(self.y_eff, self.r_eff, self.m_eff, self.beta, dn).kn;
        let u = 0.4 * kn * dn * dn;
        (v.max(0.0).powi(2) + 2.0 * u / self.m_eff).sqrt()
    }
}

/// A reference stress-energy histogram (stress_energy_hist.csv of a LIGGGHTS case).
#[derive(Debug, Clone)]
pub struct ReferenceHist {
    /// Lower edges (J).
    pub e_lo_j: Vec<f64>,
    /// Onset counts per bin.
    pub count: Vec<f64>,
    /// Cumulative fraction at each upper edge.
    pub cumfrac: Vec<f64>,
}

/// Reads `stress_energy_hist.csv` (comment line, header, rows).
pub fn read_reference_hist(path: &Path) -> Result<ReferenceHist> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let header: Vec<&str> = lines
        .next()
        .ok_or_else(|| Error::input(format!("{}: empty", path.display())))?
        .split(',')
        .collect();
    let col = |name: &str| {
        header
            .iter()
            .position(|h| *h == name)
            .ok_or_else(|| Error::input(format!("{}: no column {name}", path.display())))
    };
    let (c_lo, c_n, c_cum) = (col("E_lo_J")?, col("count_onset")?, col("cumfrac_onset")?);
    let mut r = ReferenceHist {
        e_lo_j: Vec::new(),
        count: Vec::new(),
        cumfrac: Vec::new(),
    };
    for (k, l) in lines.enumerate() {
        let f: Vec<&str> = l.split(',').collect();
        let num = |c: usize| -> Result<f64> {
            f.get(c)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite())
                .ok_or_else(|| {
                    Error::input(format!("{}: row {}: bad number", path.display(), k + 1))
                })
        };
        r.e_lo_j.push(num(c_lo)?);
        r.count.push(num(c_n)?);
        r.cumfrac.push(num(c_cum)?);
    }
    if r.e_lo_j.len() != N_BINS {
        return Err(Error::input(format!(
            "{}: {} bins, expected {N_BINS}",
            path.display(),
            r.e_lo_j.len()
        )));
    }
    Ok(r)
}

/// A reference run's figures: a LIGGGHTS reference case (`stress_energy_hist.csv` and the
/// `summary.json` of its `postprocess.py`), a folder of `comminute mill import`, or another
/// `comminute mill` output (`stress_energy.csv` and its `summary.json`).
#[derive(Debug, Clone)]
pub struct Reference {
    /// Onset-energy histogram.
    pub hist: ReferenceHist,
    /// Bead-bead collisions per second.
    pub collisions_per_s: f64,
    /// Mean translational kinetic energy per bead (J).
    pub ke_j: f64,
    /// Mean stirrer torque (N m).
    pub torque_nm: f64,
    /// Mean onset energy (J).
    pub mean_j: f64,
    /// 99th percentile of the onset energy (J).
    pub p99_j: f64,
    /// Particle-steps per second of the run (NaN when not known).
    pub particle_steps_per_s: f64,
}

/// Reads the reference run in `folder` (either layout of [`Reference`]).
pub fn read_reference(folder: &Path) -> Result<Reference> {
    let hist_ref = folder.join("stress_energy_hist.csv");
    let hist = if hist_ref.exists() {
        read_reference_hist(&hist_ref)?
    } else {
        read_mill_hist(&folder.join("stress_energy.csv"))?
    };
    let sj = folder.join("summary.json");
    let text = std::fs::read_to_string(&sj).map_err(|e| Error::io(&sj, e))?;
    let v: serde_json::Value =
        serde_json::from_str(&text).map_err(|e| Error::input(format!("{}: {e}", sj.display())))?;
    // The first of the keys that the summary has (the reference's, then comminute's).
    let num = |keys: &[&str]| -> Result<f64> {
        keys.iter()
            .find_map(|k| v.pointer(k).and_then(|x| x.as_f64()))
            .ok_or_else(|| {
                Error::input(format!(
                    "{}: no number at {}",
                    sj.display(),
                    keys.join(" or ")
                ))
            })
    };
    Ok(Reference {
        hist,
        collisions_per_s: num(&["/collisions_per_s"])?,
        ke_j: num(&["/mean_bead_KE_trans_J", "/mean_kinetic_energy_j"])?,
        torque_nm: num(&["/Tz_stirrer_Nm/mean", "/stirrer_torque_nm"])?,
        mean_j: num(&["/E_onset/mean", "/stress_energy/mean_j"])?,
        p99_j: num(&["/E_onset/p99", "/stress_energy/p99_j"])?,
        particle_steps_per_s: num(&[
            "/performance/PTS_per_s_total_with_dumps",
            "/particle_steps_per_second",
        ])
        .unwrap_or(f64::NAN),
    })
}

/// Reads a `stress_energy.csv` of `comminute mill` or `comminute mill import`
/// (`e_lo_j,e_hi_j,count,rate_per_s`) as a reference histogram.
fn read_mill_hist(path: &Path) -> Result<ReferenceHist> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut r = ReferenceHist {
        e_lo_j: Vec::new(),
        count: Vec::new(),
        cumfrac: Vec::new(),
    };
    for (k, l) in text.lines().enumerate().skip(1) {
        let f: Vec<f64> = l.split(',').filter_map(|x| x.trim().parse().ok()).collect();
        if f.len() != 4 || f.iter().any(|x| !x.is_finite()) {
            return Err(Error::input(format!(
                "{}:{}: expected e_lo_j,e_hi_j,count,rate_per_s",
                path.display(),
                k + 1
            )));
        }
        r.e_lo_j.push(f[0]);
        r.count.push(f[2]);
    }
    if r.e_lo_j.len() != N_BINS {
        return Err(Error::input(format!(
            "{}: {} bins, expected {N_BINS}",
            path.display(),
            r.e_lo_j.len()
        )));
    }
    let total: f64 = r.count.iter().sum::<f64>().max(1.0);
    let mut acc = 0.0;
    for c in &r.count {
        acc += c;
        r.cumfrac.push(acc / total);
    }
    Ok(r)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bins_match_edges() {
        let mut h = LogHist::default();
        h.add(1e-16);
        h.add(1.2589254117941673e-16);
        h.add(9.99e-2);
        h.add(0.1);
        h.add(0.0);
        assert_eq!(h.counts[0], 1);
        assert_eq!(h.counts[1], 1);
        assert_eq!(h.counts[N_BINS - 1], 1);
        assert_eq!((h.over, h.under), (1, 1));
    }

    #[test]
    fn onset_of_an_elastic_collision_is_recovered() {
        // Undamped: the approach rate at any overlap maps back to the onset rate by energy.
        let hz = BinaryCollision {
            y_eff: 5.5e7,
            r_eff: 5e-4,
            m_eff: 1.26e-5,
            beta: 0.0,
        };
        let v0: f64 = 1.0;
        let dn: f64 = 1e-5;
        let u = 8.0 / 15.0 * hz.y_eff * hz.r_eff.sqrt() * dn.powf(2.5);
        let v = (v0 * v0 - 2.0 * u / hz.m_eff).sqrt();
        let got = hz.onset_velocity(dn, v, 2.5e-7, 1e-4).unwrap();
        // RK4 at h = 2.5e-7 s over ~1e-5 s: 1e-6 relative.
        assert!((got - v0).abs() < 1e-6, "{got}");
    }
}
