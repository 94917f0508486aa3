//! The cases of a sweep, their seeds and how one is run.
//!
//! Cases are numbered in a fixed order (fracture: strength, Df, N, SE, realisation; then drag:
//! Df, N, realisation; then capture), and every random stream of a case derives from the sweep
//! seed and the case's coordinates by a SplitMix64 hash, so a case gives the same record whatever
//! the shard, thread count or order. The fracture cases of one (Df, N, realisation) stress the
//! same aggregate in the same orientation at every stress energy and bond strength (common random
//! numbers: the P_B curve of a node is not blurred by aggregate-to-aggregate noise between
//! energies).

use super::config::Resolved;
use crate::dem::bond::{LiggghtsGran, ParallelBond};
use crate::error::{Error, Result};
use crate::fracture::{BondChoice, FractureConfig, PrimaryMaterial, Stressing};
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

/// One case of a sweep, by its indices on the study's axes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CaseSpec {
    /// A bead stressing run.
    Fracture {
        /// Bond strength index.
        strength: usize,
        /// Df index.
        df: usize,
        /// N index.
        n: usize,
        /// Stress energy index.
        se: usize,
        /// Realisation.
        realisation: usize,
    },
    /// Rh/Rg of one aggregate.
    Drag {
        /// Df index.
        df: usize,
        /// N index.
        n: usize,
        /// Realisation.
        realisation: usize,
    },
    /// A plate compression at a prescribed closing speed, recorded at every strain node.
    Compression {
        /// Bond strength index.
        strength: usize,
        /// Df index.
        df: usize,
        /// N index.
        n: usize,
        /// Closure speed index.
        speed: usize,
        /// Realisation.
        realisation: usize,
    },
    /// One capture node (Monte Carlo over positions).
    Capture {
        /// Velocity index.
        v: usize,
        /// Bead diameter index.
        d: usize,
        /// Size index.
        size: usize,
        /// Df index.
        df: usize,
        /// Viscosity index.
        mu: usize,
        /// Sliding-ratio index.
        slide: usize,
    },
}

impl CaseSpec {
    /// The kind as a word (file names).
    pub fn kind(&self) -> &'static str {
        match self {
            CaseSpec::Fracture { .. } => "fracture",
            CaseSpec::Drag { .. } => "drag",
            CaseSpec::Capture { .. } => "capture",
            CaseSpec::Compression { .. } => "compression",
        }
    }
}

/// All cases of a sweep in their fixed order (case k is element k).
pub fn enumerate(res: &Resolved) -> Vec<CaseSpec> {
    let mut v = Vec::new();
    if let (Some((df, n, se)), Some(f)) = (&res.fracture, &res.config.fracture) {
        for strength in 0..res.strength_pa.len() {
            for i_df in 0..df.len() {
                for i_n in 0..n.len() {
                    for i_se in 0..se.len() {
                        for realisation in 0..f.realisations {
                            v.push(CaseSpec::Fracture {
                                strength,
                                df: i_df,
                                n: i_n,
                                se: i_se,
                                realisation,
                            });
                        }
                    }
                }
            }
        }
    }
    if let (Some((df, n)), Some(d)) = (&res.drag, &res.config.drag) {
        for i_df in 0..df.len() {
            for i_n in 0..n.len() {
                for realisation in 0..d.realisations {
                    v.push(CaseSpec::Drag {
                        df: i_df,
                        n: i_n,
                        realisation,
                    });
                }
            }
        }
    }
    if let Some(c) = &res.capture {
        for v_i in 0..c[0].len() {
            for d in 0..c[1].len() {
                for size in 0..c[2].len() {
                    for df in 0..c[3].len() {
                        for mu in 0..c[4].len() {
                            for slide in 0..c[5].len() {
                                v.push(CaseSpec::Capture {
                                    v: v_i,
                                    d,
                                    size,
                                    df,
                                    mu,
                                    slide,
                                });
                            }
                        }
                    }
                }
            }
        }
    }
    // Last, so that adding a compression study to a sweep keeps the other cases' numbers.
    if let (Some(ax), Some(c)) = (&res.compression, &res.config.compression) {
        for strength in 0..ax[0].len() {
            for df in 0..ax[1].len() {
                for n in 0..ax[2].len() {
                    for speed in 0..ax[3].len() {
                        for realisation in 0..c.realisations {
                            v.push(CaseSpec::Compression {
                                strength,
                                df,
                                n,
                                speed,
                                realisation,
                            });
                        }
                    }
                }
            }
        }
    }
    v
}

/// SplitMix64 of a sequence of words: a stable, platform-independent hash for seeds (the
/// standard library's hasher is not guaranteed stable across Rust versions).
pub fn seed_hash(words: &[u64]) -> u64 {
    let mut h: u64 = 0x9E37_79B9_7F4A_7C15;
    for &w in words {
        h ^= w;
        h = h.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = h;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        h = z ^ (z >> 31);
    }
    h
}

const TAG_AGGREGATE: u64 = 1;
const TAG_ORIENTATION: u64 = 2;
const TAG_DRAG: u64 = 3;
const TAG_CAPTURE: u64 = 4;

/// The record of a fracture case (no timings: a record depends only on its case).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct FractureRecord {
    /// Bond tensile strength (Pa).
    pub strength_pa: f64,
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Stress energy given (J).
    pub stress_energy_j: f64,
    /// Realisation.
    pub realisation: usize,
    /// Relative bead velocity that gives it (m/s).
    pub velocity_m_s: f64,
    /// Bonds at the start.
    pub bonds_initial: usize,
    /// Bonds broken in tension/bending.
    pub broken_sigma: usize,
    /// Bonds broken in shear/torsion.
    pub broken_tau: usize,
    /// Fragment sizes in primaries, largest first.
    pub fragment_primaries: Vec<usize>,
    /// Fragment masses (kg), largest first.
    pub fragment_masses_kg: Vec<f64>,
    /// Largest fragment over the aggregate mass.
    pub largest_fragment_fraction: f64,
    /// Verdict with the default definition (largest fragment < 0.9 of the mass).
    pub broken: bool,
    /// Energy taken from the beads (J).
    pub energy_absorbed_j: f64,
    /// Relative residual of the energy budget.
    pub energy_residual: f64,
    /// Time steps.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
}

/// The record of a drag case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct DragRecord {
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Realisation.
    pub realisation: usize,
    /// Hydrodynamic radius (RPY, orientation-averaged mobility) (m).
    pub rh_m: f64,
    /// Point-mass radius of gyration (m).
    pub rg_m: f64,
    /// Their ratio.
    pub rh_over_rg: f64,
    /// CG iterations of the RPY solve.
    pub iterations: usize,
    /// Hydrodynamic radius from the lattice Boltzmann drag corrected to an unbounded fluid by
    /// the periodic Stokeslet sum (m), when the study asks for it at this realisation.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rh_lbm_m: Option<f64>,
    /// Estimated relative error of that correction.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub lbm_estimated_error: Option<f64>,
}

/// The record of a capture case.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CaptureRecord {
    /// Relative bead velocity (m/s).
    pub velocity_m_s: f64,
    /// Bead diameter (m).
    pub bead_diameter_m: f64,
    /// Aggregate size `2 sqrt(5/3) Rg` (m), the capture stage's convention.
    pub size_m: f64,
    /// Fractal dimension.
    pub df: f64,
    /// Viscosity (Pa s).
    pub viscosity_pa_s: f64,
    /// Sliding ratio of the surfaces over the normal speed.
    #[serde(default)]
    pub sliding_ratio: f64,
    /// Capture probability.
    pub p_s: f64,
    /// Its 95 % interval.
    pub p_s_ci95: [f64; 2],
    /// Bead Stokes number.
    pub stokes_number: f64,
    /// Mean share of the contact energy that reaches the aggregate.
    pub energy_share_mean: f64,
    /// Samples.
    pub samples: usize,
}

/// The record of a compression case: the aggregate's state at each strain node.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct CompressionRecord {
    /// Bond tensile strength (Pa).
    pub strength_pa: f64,
    /// Fractal dimension.
    pub df: f64,
    /// Primaries.
    pub n_primaries: f64,
    /// Closing speed of the plates (m/s).
    pub closure_speed_m_s: f64,
    /// Realisation.
    pub realisation: usize,
    /// Height of the turned aggregate along the compression axis (m).
    pub height_m: f64,
    /// Bonds at the start.
    pub bonds_initial: usize,
    /// Largest strain the plates reached (1).
    pub strain_reached: f64,
    /// Strain nodes (1).
    pub strain: Vec<f64>,
    /// Work done by the plates up to each strain (J).
    pub work_j: Vec<f64>,
    /// Bonds broken up to each strain.
    pub broken_bonds: Vec<usize>,
    /// Largest fragment over the aggregate mass at each strain (1).
    pub largest_fragment_fraction: Vec<f64>,
    /// Fragment sizes in primaries (largest first) at each strain.
    pub fragment_primaries: Vec<Vec<usize>>,
    /// Fragment mass fractions (largest first) at each strain (1).
    pub fragment_mass_fractions: Vec<Vec<f64>>,
    /// Relative residual of the energy budget at the end.
    pub energy_residual: f64,
    /// Time steps.
    pub steps: u64,
    /// Time step (s).
    pub dt_s: f64,
}

/// A finished case, as stored in `DIR/cases/`.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
pub enum CaseRecord {
    /// Fracture.
    Fracture(FractureRecord),
    /// Drag.
    Drag(DragRecord),
    /// Capture.
    Capture(CaptureRecord),
    /// Compression.
    Compression(CompressionRecord),
}

fn bond_choice(res: &Resolved, strength_pa: f64) -> BondChoice {
    let b = &res.config.bond;
    let shear = b.shear_pa.unwrap_or(0.4 * b.youngs_pa);
    let tau = b.shear_over_tensile * strength_pa;
    if b.law == "liggghts" {
        BondChoice::Liggghts(LiggghtsGran {
            ro: b.radius_factor,
            ri: 0.0,
            youngs_pa: b.youngs_pa,
            shear_pa: shear,
            beta: b.damping,
            sigma_max_pa: strength_pa,
            tau_max_pa: tau,
        })
    } else {
        BondChoice::Parallel(ParallelBond {
            radius_factor: b.radius_factor,
            youngs_pa: b.youngs_pa,
            shear_pa: shear,
            beta: b.damping,
            sigma_c_pa: strength_pa,
            tau_c_pa: tau,
        })
    }
}

/// The aggregate of fracture realisation `r` at (Df, N): the same for every SE and strength.
pub fn fracture_aggregate(
    res: &Resolved,
    df: f64,
    n: usize,
    realisation: usize,
) -> Result<aggregates::Aggregate> {
    let m = &res.config.material;
    let mut params = aggregates::FractalParams::new(df, m.kf, n, m.primary_radius_m);
    params.sigma_g = m.sigma_g;
    let seed = seed_hash(&[res.config.seed, TAG_AGGREGATE, df.to_bits(), n as u64]);
    Ok(aggregates::generate(&params, seed, realisation as u64)?)
}

/// Runs case `spec` of the resolved sweep.
pub fn run_case(res: &Resolved, spec: &CaseSpec) -> Result<CaseRecord> {
    match *spec {
        CaseSpec::Fracture {
            strength,
            df,
            n,
            se,
            realisation,
        } => {
            let (dfs, ns, ses) = res
                .fracture
                .as_ref()
                .ok_or_else(|| Error::Internal("fracture case without a study".into()))?;
            let f = res
                .config
                .fracture
                .as_ref()
                .ok_or_else(|| Error::Internal("fracture case without a study".into()))?;
            let (df_v, n_v, se_v) = (dfs[df], ns[n], ses[se]);
            let strength_pa = res.strength_pa[strength];
            let agg = fracture_aggregate(res, df_v, n_v as usize, realisation)?;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed_hash(&[
                res.config.seed,
                TAG_ORIENTATION,
                df_v.to_bits(),
                n_v as u64,
                realisation as u64,
            ]));
            let orientation = crate::fracture::random_rotation(&mut rng);
            let bead_mass =
                f.bead_density_kg_m3 * std::f64::consts::PI / 6.0 * f.bead_diameter_m.powi(3);
            // SE = 1/2 (m/2) v^2 for two equal beads.
            let velocity = (4.0 * se_v / bead_mass).sqrt();
            let m = &res.config.material;
            let cfg = FractureConfig {
                material: PrimaryMaterial {
                    density_kg_m3: m.density_kg_m3,
                    youngs_pa: m.youngs_pa,
                    poisson: m.poisson,
                    restitution: m.restitution,
                    friction: m.friction,
                },
                bond: bond_choice(res, strength_pa),
                bond_factor: res.config.bond.bond_factor,
                stressing: Stressing::Beads {
                    diameter_m: f.bead_diameter_m,
                    density_kg_m3: f.bead_density_kg_m3,
                    velocity_m_s: velocity,
                },
                viscosity_pa_s: f.viscosity_pa_s,
                drag: Default::default(),
                dt_fraction: f.dt_fraction,
                samples: 0,
            };
            let run = crate::fracture::run(&agg.pos_m, &agg.r_m, &orientation, &cfg)?;
            Ok(CaseRecord::Fracture(FractureRecord {
                strength_pa,
                df: df_v,
                n_primaries: n_v,
                stress_energy_j: se_v,
                realisation,
                velocity_m_s: velocity,
                bonds_initial: run.bonds_initial,
                broken_sigma: run.broken_sigma,
                broken_tau: run.broken_tau,
                fragment_primaries: run.fragment_sizes,
                fragment_masses_kg: run.fragment_masses_kg,
                largest_fragment_fraction: run.largest_fragment_fraction,
                broken: run.broken,
                energy_absorbed_j: run.energy_absorbed_j,
                energy_residual: run.energy_residual,
                steps: run.steps,
                dt_s: run.dt_s,
            }))
        }
        CaseSpec::Drag { df, n, realisation } => {
            let (dfs, ns) = res
                .drag
                .as_ref()
                .ok_or_else(|| Error::Internal("drag case without a study".into()))?;
            let (df_v, n_v) = (dfs[df], ns[n]);
            let m = &res.config.material;
            let mut params =
                aggregates::FractalParams::new(df_v, m.kf, n_v as usize, m.primary_radius_m);
            params.sigma_g = m.sigma_g;
            let seed = seed_hash(&[res.config.seed, TAG_DRAG, df_v.to_bits(), n_v as u64]);
            let agg = aggregates::generate(&params, seed, realisation as u64)?;
            // Rh does not depend on the viscosity (Stokes flow): any value gives the same ratio.
            let mu = 1e-3;
            let rpy = crate::drag::rpy::friction(&agg.pos_m, &agg.r_m, mu);
            let rh = crate::drag::rh_from_friction(&rpy.friction, mu)
                .ok_or_else(|| Error::Internal("RPY friction tensor is singular".into()))?;
            let ch = aggregates::characterise(&agg);
            let d = res
                .config
                .drag
                .as_ref()
                .ok_or_else(|| Error::Internal("drag case without a study".into()))?;
            let lbm = match d.lbm_resolution {
                Some(resolution) if realisation < d.lbm_count() => {
                    let l = crate::drag::aggregate_lbm(
                        &agg.pos_m,
                        &agg.r_m,
                        resolution,
                        1.0,
                        mu,
                        &crate::drag::solver::RunParams::default(),
                    )?;
                    Some((l.rh_m, l.correction.estimated_error))
                }
                _ => None,
            };
            Ok(CaseRecord::Drag(DragRecord {
                df: df_v,
                n_primaries: n_v,
                realisation,
                rh_m: rh,
                rg_m: ch.rg_m,
                rh_over_rg: rh / ch.rg_m,
                iterations: rpy.iterations,
                rh_lbm_m: lbm.map(|x| x.0),
                lbm_estimated_error: lbm.map(|x| x.1),
            }))
        }
        CaseSpec::Compression {
            strength,
            df,
            n,
            speed,
            realisation,
        } => {
            let ax = res
                .compression
                .as_ref()
                .ok_or_else(|| Error::Internal("compression case without a study".into()))?;
            let c = res
                .config
                .compression
                .as_ref()
                .ok_or_else(|| Error::Internal("compression case without a study".into()))?;
            let (strength_pa, df_v, n_v, speed_v) =
                (ax[0][strength], ax[1][df], ax[2][n], ax[3][speed]);
            let agg = fracture_aggregate(res, df_v, n_v as usize, realisation)?;
            let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed_hash(&[
                res.config.seed,
                TAG_ORIENTATION,
                df_v.to_bits(),
                n_v as u64,
                realisation as u64,
            ]));
            let orientation = crate::fracture::random_rotation(&mut rng);
            let m = &res.config.material;
            let cfg = FractureConfig {
                material: PrimaryMaterial {
                    density_kg_m3: m.density_kg_m3,
                    youngs_pa: m.youngs_pa,
                    poisson: m.poisson,
                    restitution: m.restitution,
                    friction: m.friction,
                },
                bond: bond_choice(res, strength_pa),
                bond_factor: res.config.bond.bond_factor,
                stressing: Stressing::Prescribed {
                    diameter_m: f64::INFINITY,
                    speed_m_s: speed_v,
                    max_closure: 0.5,
                },
                viscosity_pa_s: c.viscosity_pa_s,
                drag: Default::default(),
                dt_fraction: c.dt_fraction,
                samples: 0,
            };
            let run = crate::fracture::compress(
                &agg.pos_m,
                &agg.r_m,
                &orientation,
                &cfg,
                speed_v,
                &ax[4],
            )?;
            let s = &run.snapshots;
            Ok(CaseRecord::Compression(CompressionRecord {
                strength_pa,
                df: df_v,
                n_primaries: n_v,
                closure_speed_m_s: speed_v,
                realisation,
                height_m: run.height_m,
                bonds_initial: run.bonds_initial,
                strain_reached: run.strain_reached,
                strain: s.iter().map(|q| q.strain).collect(),
                work_j: s.iter().map(|q| q.work_j).collect(),
                broken_bonds: s.iter().map(|q| q.broken_bonds).collect(),
                largest_fragment_fraction: s.iter().map(|q| q.largest_fragment_fraction).collect(),
                fragment_primaries: s.iter().map(|q| q.fragment_primaries.clone()).collect(),
                fragment_mass_fractions: s
                    .iter()
                    .map(|q| q.fragment_mass_fractions.clone())
                    .collect(),
                energy_residual: run.energy_residual,
                steps: run.steps,
                dt_s: run.dt_s,
            }))
        }
        CaseSpec::Capture {
            v,
            d,
            size,
            df,
            mu,
            slide,
        } => {
            let ax = res
                .capture
                .as_ref()
                .ok_or_else(|| Error::Internal("capture case without a study".into()))?;
            let c = res
                .config
                .capture
                .as_ref()
                .ok_or_else(|| Error::Internal("capture case without a study".into()))?;
            let m = &res.config.material;
            let s = ax[5][slide];
            let stretch = (1.0 + s * s).sqrt();
            let mut case = crate::capture::CaptureCase {
                bead_diameter_m: ax[1][d],
                bead_density_kg_m3: c.bead_density_kg_m3,
                velocity_m_s: ax[0][v],
                size_m: ax[2][size],
                df: ax[3][df],
                viscosity_pa_s: ax[4][mu],
                particle_density_kg_m3: m.density_kg_m3,
                fluid_density_kg_m3: c.fluid_density_kg_m3,
                kf: m.kf,
                primary_radius_m: m.primary_radius_m,
                ..Default::default()
            };
            // The normal speed at the start of the approach: the node's own, or the one that
            // the lubrication approach brings to the node's when the beads touch; at sliding
            // ratio s the relative speed is sqrt(1 + s^2) times it, at eccentricity
            // s / sqrt(1 + s^2).
            let v_start = match c.velocity_at {
                super::config::VelocityAt::Approach => ax[0][v],
                super::config::VelocityAt::Contact => case.approach_speed_for_contact(ax[0][v]),
            };
            case.velocity_m_s = v_start * stretch;
            case.eccentricity = s / stretch;
            let mut key = vec![
                res.config.seed,
                TAG_CAPTURE,
                v as u64,
                d as u64,
                size as u64,
                df as u64,
                mu as u64,
            ];
            if c.sliding_ratio.is_some() {
                key.push(slide as u64);
            }
            let seed = seed_hash(&key);
            let sampling = match c.precision {
                None => crate::capture::Sampling::Fixed(c.samples),
                Some(p) => crate::capture::Sampling::Precision(crate::capture::Precision {
                    relative_half_width: p,
                    max_samples: c.samples,
                    ..Default::default()
                }),
            };
            let e = crate::capture::estimate_by(
                &case,
                &sampling,
                seed,
                &crate::capture::Settings::default(),
            )?;
            Ok(CaseRecord::Capture(CaptureRecord {
                velocity_m_s: ax[0][v],
                sliding_ratio: s,
                bead_diameter_m: case.bead_diameter_m,
                size_m: case.size_m,
                df: case.df,
                viscosity_pa_s: case.viscosity_pa_s,
                p_s: e.p_s,
                p_s_ci95: e.p_s_ci95,
                stokes_number: e.stokes_number,
                energy_share_mean: e.energy_share_mean,
                samples: e.samples,
            }))
        }
    }
}
