//! The contacts of a mill run as the stressing rates read them: for each kind of logged contact
//! (bead-bead, bead-chamber, bead-stirrer) its geometry, the histogram of its stress events'
//! energies (`stress_events.csv`; a run without events: of its collisions' normal onset
//! energies, `stress_energy.csv`, `wall_stress_energy.csv`) and, per energy bin, the shares of
//! their surface sliding ratios (`stress_events_sliding.csv`, `stress_energy_sliding.csv`).

use super::stressing::ContactGeometry;
use crate::error::{Error, Result};
use std::path::Path;

/// One kind of logged mill contact: its geometry and its onset-energy histogram.
#[derive(Debug, Clone)]
pub struct ContactClass {
    /// `bead-bead`, `bead-chamber` or `bead-stirrer`.
    pub kind: &'static str,
    /// Radius, mass and modulus of the contact.
    pub geometry: ContactGeometry,
    /// `(SE_j, stresses per second in the whole mill)` of the non-empty bins; SE the geometric
    /// bin centre of the normal onset energy `1/2 m* v_n^2` (J; of an event, its largest).
    pub bins: Vec<(f64, f64)>,
    /// Per bin of `bins` (empty: not logged, taken head-on): `(sliding ratio, share of the
    /// bin's contacts)`, the ratio the centre of its bin of surface sliding speed over normal
    /// speed (`stress_energy_sliding.csv`).
    pub sliding: Vec<Vec<(f64, f64)>>,
}

/// One row of `stress_energy_sliding.csv`: contact kind, lower energy edge (J), and
/// `(sliding ratio, onsets per second)` of each sliding bin.
type SlidingRow = (String, f64, Vec<(f64, f64)>);

/// Reads `stress_energy_sliding.csv` of a mill run: per contact kind, `(e_lo_j, [(ratio,
/// rate)])` rows. The ratio of a bin `[lo, hi)` from its column name is `(lo + hi)/2`, and
/// `sqrt(2) lo` for the open last bin.
fn read_sliding(path: &Path) -> Result<Vec<SlidingRow>> {
    let bad = |m: String| Error::input(format!("{}: {m}", path.display()));
    let mut r = csv::Reader::from_path(path).map_err(|e| bad(e.to_string()))?;
    let header = r.headers().map_err(|e| bad(e.to_string()))?.clone();
    let kind = csv_column(path, &header, "contact")?;
    let lo = csv_column(path, &header, "e_lo_j")?;
    let mut cols = Vec::new();
    for (c, h) in header.iter().enumerate() {
        let Some(mid) = h
            .strip_prefix("rate_sliding_")
            .and_then(|x| x.strip_suffix("_per_s"))
        else {
            continue;
        };
        let (a, b) = mid
            .split_once('_')
            .ok_or_else(|| bad(format!("column '{h}': expected rate_sliding_LO_HI_per_s")))?;
        let (a, b): (f64, f64) = match (a.parse(), b.parse()) {
            (Ok(a), Ok(b)) if a >= 0.0 && b > a => (a, b),
            _ => return Err(bad(format!("column '{h}': bad bin edges"))),
        };
        let ratio = if b.is_finite() {
            0.5 * (a + b)
        } else {
            std::f64::consts::SQRT_2 * a
        };
        cols.push((c, ratio));
    }
    let mut out = Vec::new();
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| bad(e.to_string()))?;
        let num = |c: usize| -> Result<f64> {
            rec.get(c)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| {
                    bad(format!(
                        "row {}: column '{}' = {:?}: not a finite number >= 0",
                        line + 2,
                        &header[c],
                        rec.get(c).unwrap_or("")
                    ))
                })
        };
        let row = cols
            .iter()
            .map(|&(c, ratio)| Ok((ratio, num(c)?)))
            .collect::<Result<Vec<_>>>()?;
        out.push((rec.get(kind).unwrap_or("").to_string(), num(lo)?, row));
    }
    Ok(out)
}

/// The sliding shares of each bin of `bins` (bin centre `sqrt(lo hi)`) from the rows of
/// `kind`; a bin with no row gets none.
fn sliding_shares(rows: &[SlidingRow], kind: &str, bins: &[(f64, f64)]) -> Vec<Vec<(f64, f64)>> {
    bins.iter()
        .map(|&(e, _)| {
            rows.iter()
                .filter(|(k, _, _)| k == kind)
                .find(|(_, lo, _)| {
                    // The bins are a tenth of a decade: the centre lies within 0.06 decades
                    // of its lower edge.
                    *lo > 0.0 && (e / lo).log10() > 0.0 && (e / lo).log10() < 0.1
                })
                .map(|(_, _, row)| {
                    let total: f64 = row.iter().map(|r| r.1).sum();
                    if total > 0.0 {
                        row.iter()
                            .filter(|r| r.1 > 0.0)
                            .map(|&(s, f)| (s, f / total))
                            .collect()
                    } else {
                        Vec::new()
                    }
                })
                .unwrap_or_default()
        })
        .collect()
}

/// The mill run as the rates need it: every contact kind and the suspension volume.
#[derive(Debug, Clone)]
pub struct MillContacts {
    /// Bead-bead, bead-chamber, bead-stirrer.
    pub classes: Vec<ContactClass>,
    /// Volume of the suspension: the free chamber volume less the beads' (m^3).
    pub suspension_volume_m3: f64,
    /// Bead diameter (m).
    pub bead_diameter_m: f64,
    /// What the rates of `classes` count.
    pub counted: Counted,
}

/// What a mill run's contact rates count.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Counted {
    /// Stress events (`stress_events.csv`): a pair's contacts once until it leaves the film.
    StressEvents,
    /// Every contact (`stress_energy.csv`, `wall_stress_energy.csv`): a run without events.
    Collisions,
}

impl Counted {
    /// Its name in the outputs.
    pub fn name(self) -> &'static str {
        match self {
            Counted::StressEvents => "stress events",
            Counted::Collisions => "collisions",
        }
    }
}

fn csv_column(path: &Path, header: &csv::StringRecord, name: &str) -> Result<usize> {
    header
        .iter()
        .position(|h| h == name)
        .ok_or_else(|| Error::input(format!("{}: missing column '{name}'", path.display())))
}

fn read_bins(path: &Path, pairs: &[(&str, &str)]) -> Result<Vec<Vec<(f64, f64)>>> {
    let mut r = csv::Reader::from_path(path)
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
    let header = r
        .headers()
        .map_err(|e| Error::input(format!("{}: {e}", path.display())))?
        .clone();
    let (lo, hi) = (
        csv_column(path, &header, "e_lo_j")?,
        csv_column(path, &header, "e_hi_j")?,
    );
    let cols: Vec<(usize, usize)> = pairs
        .iter()
        .map(|(c, rt)| {
            Ok((
                csv_column(path, &header, c)?,
                csv_column(path, &header, rt)?,
            ))
        })
        .collect::<Result<_>>()?;
    let mut out = vec![Vec::new(); pairs.len()];
    for (line, rec) in r.records().enumerate() {
        let rec = rec.map_err(|e| Error::input(format!("{}: {e}", path.display())))?;
        let num = |c: usize, name: &str| -> Result<f64> {
            rec.get(c)
                .and_then(|s| s.trim().parse::<f64>().ok())
                .filter(|v| v.is_finite() && *v >= 0.0)
                .ok_or_else(|| {
                    Error::input(format!(
                        "{}: row {}: column '{name}' = {:?}: not a finite number >= 0",
                        path.display(),
                        line + 2,
                        rec.get(c).unwrap_or("")
                    ))
                })
        };
        let (a, b) = (num(lo, "e_lo_j")?, num(hi, "e_hi_j")?);
        let e = if a > 0.0 { (a * b).sqrt() } else { 0.5 * b };
        for (k, &(c, rt)) in cols.iter().enumerate() {
            let (count, rate) = (num(c, pairs[k].0)?, num(rt, pairs[k].1)?);
            if count > 0.0 && rate > 0.0 && e > 0.0 {
                out[k].push((e, rate));
            }
        }
    }
    Ok(out)
}

impl MillContacts {
    /// Reads the contact histograms (see the module) and `summary.json` of a mill run;
    /// the contact moduli are the real ones: beads `media_youngs_pa`, `media_poisson`, chamber
    /// and stirrer the same material.
    pub fn read(mill_dir: &Path, media_youngs_pa: f64, media_poisson: f64) -> Result<Self> {
        let p = mill_dir.join("summary.json");
        let v = crate::io::read_json(&p)?;
        let get = |k: &str| {
            v[k].as_f64()
                .filter(|x| x.is_finite() && *x > 0.0)
                .ok_or_else(|| {
                    Error::input(format!("{}: field '{k}': no positive number", p.display()))
                })
        };
        let (vfree, n, d, rho) = (
            get("chamber_volume_m3")?,
            get("n_beads")?,
            get("bead_diameter_m")?,
            get("bead_density_kg_m3")?,
        );
        let v_susp = vfree - n * std::f64::consts::PI / 6.0 * d.powi(3);
        if v_susp.is_nan() || v_susp <= 0.0 {
            return Err(Error::input(format!(
                "{}: no suspension volume ({vfree} m3 less {n} beads of {d} m)",
                p.display()
            )));
        }
        // The stress events where the run counted them; the collisions of a run that did not
        // (an imported LIGGGHTS run).
        let events = mill_dir.join("stress_events.csv");
        let (counted, bins, sliding_file) = if events.exists() {
            let cols = [
                ("count_bead_bead", "rate_bead_bead_per_s"),
                ("count_chamber", "rate_chamber_per_s"),
                ("count_stirrer", "rate_stirrer_per_s"),
            ];
            let bins = read_bins(&events, &cols)?;
            (Counted::StressEvents, bins, "stress_events_sliding.csv")
        } else {
            let mut bins = read_bins(
                &mill_dir.join("stress_energy.csv"),
                &[("count", "rate_per_s")],
            )?;
            bins.extend(read_bins(
                &mill_dir.join("wall_stress_energy.csv"),
                &[
                    ("count_chamber", "rate_chamber_per_s"),
                    ("count_stirrer", "rate_stirrer_per_s"),
                ],
            )?);
            (Counted::Collisions, bins, "stress_energy_sliding.csv")
        };
        let [bb, chamber, stirrer]: [Vec<(f64, f64)>; 3] = bins
            .try_into()
            .map_err(|_| Error::Internal("three contact columns".into()))?;
        let bw = ContactGeometry::bead_wall(
            d,
            rho,
            media_youngs_pa,
            media_poisson,
            media_youngs_pa,
            media_poisson,
        );
        let sp = mill_dir.join(sliding_file);
        let rows = if sp.exists() {
            read_sliding(&sp)?
        } else {
            Vec::new()
        };
        Ok(Self {
            classes: vec![
                ContactClass {
                    kind: "bead-bead",
                    geometry: ContactGeometry::bead_bead(d, rho, media_youngs_pa, media_poisson),
                    sliding: sliding_shares(&rows, "bead-bead", &bb),
                    bins: bb,
                },
                ContactClass {
                    kind: "bead-chamber",
                    geometry: bw,
                    sliding: sliding_shares(&rows, "bead-chamber", &chamber),
                    bins: chamber,
                },
                ContactClass {
                    kind: "bead-stirrer",
                    geometry: bw,
                    sliding: sliding_shares(&rows, "bead-stirrer", &stirrer),
                    bins: stirrer,
                },
            ],
            suspension_volume_m3: v_susp,
            bead_diameter_m: d,
            counted,
        })
    }
}
