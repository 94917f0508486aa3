//! The files a mill run writes from its totals: the stress-energy tables, the bed profiles, the
//! comparison with a LIGGGHTS reference and the plots.

use super::stats::{self, LogHist};
use super::summary::ReferenceComparison;
use super::totals::RunTotals;
use crate::error::Result;
use crate::io::AtomicDir;
use std::fmt::Write as _;
use std::path::Path;

/// The bins of the radial and axial profiles: 2 mm over the chamber's radius and length.
#[derive(Debug, Clone)]
pub(super) struct ProfileGrid {
    /// Bin width (m).
    pub(super) dr_m: f64,
    /// Radial bin edges from the axis (m).
    pub(super) r_edges_m: Vec<f64>,
    /// Axial bin edges from the chamber's bottom (m).
    pub(super) z_edges_m: Vec<f64>,
    /// Chamber radius (m).
    pub(super) chamber_radius_m: f64,
    /// Chamber length (m).
    pub(super) chamber_length_m: f64,
    /// Volume of one bead (m3), for the solid fraction.
    pub(super) bead_volume_m3: f64,
}

impl ProfileGrid {
    /// The bins of a chamber of radius `rc` and length `lc` (m) holding beads of diameter `d`.
    pub(super) fn new(rc: f64, lc: f64, d: f64) -> Self {
        let dr = 0.002;
        let nrb = ((rc / dr).ceil() as usize).max(1);
        let nzb = ((lc / dr).ceil() as usize).max(1);
        ProfileGrid {
            dr_m: dr,
            r_edges_m: (0..=nrb).map(|k| k as f64 * dr).collect(),
            z_edges_m: (0..=nzb).map(|k| k as f64 * dr).collect(),
            chamber_radius_m: rc,
            chamber_length_m: lc,
            bead_volume_m3: std::f64::consts::PI / 6.0 * d * d * d,
        }
    }

    /// Radial bins.
    pub(super) fn radial_bins(&self) -> usize {
        self.r_edges_m.len() - 1
    }

    /// Axial bins.
    pub(super) fn axial_bins(&self) -> usize {
        self.z_edges_m.len() - 1
    }
}

/// `stress_energy.csv`, `stress_energy_detail.csv`, `wall_stress_energy.csv`,
/// `stress_energy_sliding.csv`, `stress_events.csv`, `stress_events_sliding.csv`,
/// `timeseries.csv`, `radial_profile.csv` and `axial_profile.csv` from the totals of a run counted over `counting_time` (s) at tip speed `tip` (m/s).
pub(super) fn write_tables(
    dir: &AtomicDir,
    tot: &RunTotals,
    counting_time: f64,
    grid: &ProfileGrid,
    tip: f64,
) -> Result<()> {
    let mut sed = String::from(
        "e_lo_j,e_hi_j,count_onset,rate_onset_per_s,cumfrac_onset,count_sampled,rate_sampled_per_s,cumfrac_sampled,count_tangential,rate_tangential_per_s\n",
    );
    let mut sw = String::from(
        "e_lo_j,e_hi_j,count_stirrer,rate_stirrer_per_s,count_chamber,rate_chamber_per_s\n",
    );
    let (cdf_on, cdf_s) = (tot.h_on.cdf(), tot.h_samp.cdf());
    for k in 0..stats::N_BINS {
        let (lo, hi) = (stats::edge(k), stats::edge(k + 1));
        let c = tot.h_on.counts[k];
        let _ = writeln!(
            sed,
            "{lo:.4e},{hi:.4e},{c},{:.6e},{:.6e},{},{:.6e},{:.6e},{},{:.6e}",
            c as f64 / counting_time,
            cdf_on[k],
            tot.h_samp.counts[k],
            tot.h_samp.counts[k] as f64 / counting_time,
            cdf_s[k],
            tot.h_tan.counts[k],
            tot.h_tan.counts[k] as f64 / counting_time
        );
        let _ = writeln!(
            sw,
            "{lo:.4e},{hi:.4e},{},{:.6e},{},{:.6e}",
            tot.h_wall[0].counts[k],
            tot.h_wall[0].counts[k] as f64 / counting_time,
            tot.h_wall[1].counts[k],
            tot.h_wall[1].counts[k] as f64 / counting_time
        );
    }
    dir.write(
        "stress_energy.csv",
        tot.h_on.rate_csv(counting_time).as_bytes(),
    )?;
    dir.write("stress_energy_detail.csv", sed.as_bytes())?;
    dir.write("wall_stress_energy.csv", sw.as_bytes())?;
    dir.write(
        "stress_energy_sliding.csv",
        sliding_csv(&tot.h_slide, counting_time).as_bytes(),
    )?;
    // The stress events by kind (bead-bead, bead-stirrer, bead-chamber).
    let mut h_ev: [LogHist; 3] = Default::default();
    let mut h_ev_slide: [stats::SlidingHist; 3] = Default::default();
    for e in &tot.events.events {
        h_ev[e.kind as usize].add(e.energy_j);
        h_ev_slide[e.kind as usize].add(e.energy_j, e.sliding_ratio);
    }
    let mut sev = String::from(
        "e_lo_j,e_hi_j,count_bead_bead,rate_bead_bead_per_s,count_stirrer,rate_stirrer_per_s,count_chamber,rate_chamber_per_s\n",
    );
    for k in 0..stats::N_BINS {
        let _ = write!(sev, "{:.4e},{:.4e}", stats::edge(k), stats::edge(k + 1));
        for h in &h_ev {
            let c = h.counts[k];
            let _ = write!(sev, ",{c},{:.6e}", c as f64 / counting_time);
        }
        sev.push('\n');
    }
    dir.write("stress_events.csv", sev.as_bytes())?;
    dir.write(
        "stress_events_sliding.csv",
        sliding_csv(&h_ev_slide, counting_time).as_bytes(),
    )?;
    dir.write("timeseries.csv", tot.ts.as_bytes())?;
    let pi = std::f64::consts::PI;
    let (redges, zedges) = (&grid.r_edges_m, &grid.z_edges_m);
    let (rc, lc, vb) = (
        grid.chamber_radius_m,
        grid.chamber_length_m,
        grid.bead_volume_m3,
    );
    dir.write(
        "radial_profile.csv",
        tot.prof_r
            .csv(
                "r",
                redges,
                tot.prof_samples,
                |b| pi * (redges[b + 1].powi(2) - redges[b].powi(2)) * lc,
                vb,
                tip,
            )
            .as_bytes(),
    )?;
    dir.write(
        "axial_profile.csv",
        tot.prof_z
            .csv(
                "z",
                zedges,
                tot.prof_samples,
                |_| pi * rc * rc * grid.dr_m,
                vb,
                tip,
            )
            .as_bytes(),
    )?;
    Ok(())
}

/// What the run measured that a reference is compared with.
#[derive(Debug, Clone, Copy)]
pub(super) struct Measured {
    /// Bead-bead onsets per second, every step.
    pub(super) collisions_per_s: f64,
    /// The same with the 5-step sampling emulation.
    pub(super) collisions_per_s_sampled: f64,
    /// Mean kinetic energy per bead (J).
    pub(super) kinetic_energy_per_bead_j: f64,
    /// Mean stirrer torque (N m).
    pub(super) stirrer_torque_nm: f64,
}

/// A run against its reference: the figures, and the reference's curves for the plots.
#[derive(Debug, Clone)]
pub(super) struct Compared {
    /// The figures (`summary.json`'s `reference`).
    pub(super) comparison: ReferenceComparison,
    /// The reference's fraction of collisions per energy bin (bin centre J, fraction).
    curve: Vec<(f64, f64)>,
    /// The reference's tangential velocity over the radius (m, u_theta / v_tip), if given.
    profile: Option<Vec<(f64, f64)>>,
}

/// Compares the totals `tot` and the figures `m` with the reference case in `folder` (named
/// `name` in the summary).
pub(super) fn compare(
    name: &str,
    folder: &Path,
    tot: &RunTotals,
    m: &Measured,
) -> Result<Compared> {
    let r = stats::read_reference(folder)?;
    let (rh, ref_cps, ref_ke, ref_tq) = (&r.hist, r.collisions_per_s, r.ke_j, r.torque_nm);
    let ks_on = stats::ks_binned(&tot.h_on.cdf(), &rh.cumfrac);
    let ks_s = stats::ks_binned(&tot.h_samp.cdf(), &rh.cumfrac);
    let ntot: f64 = rh.count.iter().sum();
    let curve = (0..stats::N_BINS)
        .map(|k| {
            (
                (stats::edge(k) * stats::edge(k + 1)).sqrt(),
                rh.count[k] / ntot.max(1.0),
            )
        })
        .collect();
    let profile = std::fs::read_to_string(folder.join("radial_profile.csv"))
        .ok()
        .map(|t| {
            t.lines()
                .filter(|l| !l.starts_with('#') && !l.starts_with('r'))
                .filter_map(|l| {
                    let f: Vec<f64> = l.split(',').filter_map(|x| x.parse().ok()).collect();
                    (f.len() >= 6).then(|| (0.5 * (f[0] + f[1]), f[5]))
                })
                .collect()
        });
    let comparison = ReferenceComparison {
        folder: name.to_string(),
        ks_onset: ks_on,
        ks_sampled: ks_s,
        ref_collisions_per_s: ref_cps,
        ref_mean_kinetic_energy_j: ref_ke,
        ref_stirrer_torque_nm: ref_tq,
        ref_mean_stress_energy_j: r.mean_j,
        ref_p99_stress_energy_j: r.p99_j,
        rel_collisions: m.collisions_per_s / ref_cps - 1.0,
        rel_collisions_sampled: m.collisions_per_s_sampled / ref_cps - 1.0,
        rel_kinetic_energy: m.kinetic_energy_per_bead_j / ref_ke - 1.0,
        rel_torque: m.stirrer_torque_nm / ref_tq - 1.0,
        ref_particle_steps_per_second: r.particle_steps_per_s,
    };
    Ok(Compared {
        comparison,
        curve,
        profile,
    })
}

/// `stress_energy.svg` (the bead-bead stress-energy distribution) and `velocity_profile.svg`
/// (the beads' tangential velocity over the radius), with the reference's curves if compared.
pub(super) fn write_plots(
    dir: &AtomicDir,
    tot: &RunTotals,
    grid: &ProfileGrid,
    tip: f64,
    reference: Option<&Compared>,
) -> Result<()> {
    let frac = |h: &LogHist| {
        let t = h.total().max(1) as f64;
        (0..stats::N_BINS)
            .map(|k| {
                (
                    (stats::edge(k) * stats::edge(k + 1)).sqrt(),
                    h.counts[k] as f64 / t,
                )
            })
            .collect::<Vec<_>>()
    };
    let mut curves = vec![
        ("comminute, onset every step".to_string(), frac(&tot.h_on)),
        ("comminute, 5-step sampling".to_string(), frac(&tot.h_samp)),
    ];
    if let Some(c) = reference {
        curves.push(("LIGGGHTS reference".to_string(), c.curve.clone()));
    }
    let svg = crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title: &format!("Bead-bead stress energy, tip speed {tip} m/s"),
            x_label: "onset normal energy 1/2 m* v_n^2 (J)",
            y_label: "fraction of collisions per 0.1 decade",
            x_scale: crate::plot::Scale::Log,
            y_scale: crate::plot::Scale::Log,
        },
        &curves,
    )?;
    dir.write("stress_energy.svg", svg.as_bytes())?;
    let redges = &grid.r_edges_m;
    let mut pc = vec![(
        "comminute".to_string(),
        (0..grid.radial_bins())
            .filter(|&b| tot.prof_r.n[b] > 0.0)
            .map(|b| {
                (
                    0.5 * (redges[b] + redges[b + 1]),
                    tot.prof_r.ut[b] / tot.prof_r.n[b] / tip,
                )
            })
            .collect::<Vec<_>>(),
    )];
    if let Some(c) = reference.and_then(|c| c.profile.clone()) {
        pc.push(("LIGGGHTS reference".to_string(), c));
    }
    let svg = crate::plot::line_plot_svg(
        &crate::plot::PlotSpec {
            title: "Bead tangential velocity over the radius",
            x_label: "r (m)",
            y_label: "u_theta / v_tip",
            x_scale: crate::plot::Scale::Linear,
            y_scale: crate::plot::Scale::Linear,
        },
        &pc,
    )?;
    dir.write("velocity_profile.svg", svg.as_bytes())?;
    Ok(())
}

/// `stress_energy_sliding.csv`: onsets per second of each contact kind and normal-energy bin,
/// split by the sliding ratio `U/v_n` of the surfaces at the contact point (spins included):
/// columns `contact,e_lo_j,e_hi_j`, then `rate_sliding_LO_HI_per_s` per ratio bin. Rows with no
/// onset are left out.
fn sliding_csv(h: &[stats::SlidingHist; 3], counting_time_s: f64) -> String {
    let mut s = String::from("contact,e_lo_j,e_hi_j");
    let mut lo = 0.0;
    for hi in stats::SLIDING_EDGES {
        let _ = write!(s, ",rate_sliding_{lo}_{hi}_per_s");
        lo = hi;
    }
    s.push('\n');
    for (kind, hist) in ["bead-bead", "bead-stirrer", "bead-chamber"].iter().zip(h) {
        for k in 0..stats::N_BINS {
            let row = hist.row(k);
            if row.iter().all(|&c| c == 0) {
                continue;
            }
            let _ = write!(
                s,
                "{kind},{:.4e},{:.4e}",
                stats::edge(k),
                stats::edge(k + 1)
            );
            for &c in row {
                let _ = write!(s, ",{:.6e}", c as f64 / counting_time_s);
            }
            s.push('\n');
        }
    }
    s
}
