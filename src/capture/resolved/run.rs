//! The resolved capture run: tracers with the aggregates' relaxation time started as in the
//! model, followed in the [`SqueezeFlow`] of the model's own bead path, counted as captured or
//! escaped, and `P_S` normalised as the model's; with the lattice's scale chosen from the case
//! and the cost estimated before the run.

use super::{sphere_gap, sphere_geometric_limit, sphere_start_volume, SqueezeFlow};
use crate::capture::particle::drag_step;
use crate::capture::{BeadPath, CaptureCase};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Velocity of a tracer when it is released (the centre gap equals `x`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum StartVelocity {
    /// The model's convention: held at its start point from the beginning of the run, its
    /// velocity relaxed toward the resolved fluid velocity there (the drag-filtered history).
    Filtered,
    /// At rest.
    Rest,
    /// The local fluid velocity.
    Fluid,
}

/// One population of tracers: a relaxation time and a start velocity.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct TracerSet {
    /// Relaxation time tau of the aggregates (s).
    pub relaxation_time_s: f64,
    /// Their velocity at release.
    pub start: StartVelocity,
}

/// Numerical settings of a resolved run.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ResolvedSettings {
    /// Bead radius R in lattice cells.
    pub radius_cells: usize,
    /// Relative normal speed of the beads at the start of the approach, `v_n`, in lattice
    /// units (each bead moves at half of it; <= 0.04, so <= 0.02 per bead).
    pub speed_lu: f64,
    /// Lateral half-width of the box over R (the lateral period of the bead pairs is four
    /// times it).
    pub half_width_over_radius: f64,
    /// Free height above the upper bead over R (the box ends at a mirror plane there).
    pub clearance_over_radius: f64,
    /// Centre gap at the start of the flow over x (> 1): the flow develops from rest while the
    /// gap closes from it to x, where the tracers are released.
    pub pre_gap_over_size: f64,
    /// Sampled radius over `sqrt(R x)`, minus 1 (as [`crate::capture::Settings::margin`]).
    pub margin: f64,
    /// Tracers per set.
    pub tracers: usize,
    /// Seed of the start positions (the same positions for every set).
    pub seed: u64,
    /// Time step of the model's bead path ([`BeadPath`]), a fraction of the gap closing time.
    pub path_time_step: f64,
}

impl Default for ResolvedSettings {
    /// R = 24 cells, `v_n` = 0.01, half-width 2 R, clearance R, flow from a centre gap of
    /// 5.5 x (at x/R = 0.18 the widest approach gap the model accepts, 0.5 d: the filtered
    /// start velocity then holds 4.5 relaxation times of history at St = 1), margin 0.25,
    /// 20000 tracers per set, seed 1, the model's default path step 0.05.
    fn default() -> Self {
        Self {
            radius_cells: 24,
            speed_lu: 0.01,
            half_width_over_radius: 2.0,
            clearance_over_radius: 1.0,
            pre_gap_over_size: 5.5,
            margin: 0.25,
            tracers: 20_000,
            seed: 1,
            path_time_step: 0.05,
        }
    }
}

/// The lattice scales of a case.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct LatticeScale {
    /// Cell size (m).
    pub dx_m: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Kinematic viscosity (lattice units).
    pub nu_lu: f64,
    /// Symmetric relaxation time (lattice units).
    pub tau: f64,
}

/// `P_S` of one tracer set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ResolvedEstimate {
    /// The set.
    pub set: TracerSet,
    /// Particle Stokes number `tau v_n / x`.
    pub stokes_number: f64,
    /// Capture probability relative to `V_act = pi R x^2 / 2`.
    pub p_s: f64,
    /// Its 95 % Wilson interval (sampling only).
    pub p_s_ci95: [f64; 2],
    /// Tracers.
    pub samples: usize,
    /// Captured tracers.
    pub captured: usize,
}

/// A resolved run: one flow, every tracer set.
#[derive(Debug, Clone, serde::Serialize)]
pub struct ResolvedRun {
    /// One estimate per tracer set, in the order given.
    pub sets: Vec<ResolvedEstimate>,
    /// Lattice scales.
    pub scale: LatticeScale,
    /// Approach Reynolds number `v_n R / nu`.
    pub reynolds: f64,
    /// Bead radius (cells).
    pub radius_cells: usize,
    /// Aggregate size x (cells).
    pub size_cells: f64,
    /// Closest centre gap of the approach (cells).
    pub closest_gap_cells: f64,
    /// Nodes of the box (one octant).
    pub cells: usize,
    /// Box (nodes along x, y, z).
    pub box_nodes: [usize; 3],
    /// Lattice steps of the whole run.
    pub steps: usize,
    /// Step of the release (centre gap x).
    pub release_step: usize,
    /// Wall-clock time of the run (s).
    pub wall_s: f64,
    /// Sampled volume over `V_act`.
    pub sample_volume_over_active: f64,
    /// The no-displacement limit with the true spheres ([`sphere_geometric_limit`]).
    pub p_s_geometric_sphere: f64,
    /// The no-displacement limit of the paraboloidal gap, `(1 - h_f/x)^2`.
    pub p_s_geometric_parabolic: f64,
    /// Largest `|rho - 1|` seen (lattice compressibility).
    pub max_density_deviation: f64,
    /// Relative change of the fluid mass over the run.
    pub mass_drift: f64,
    /// Radial flux through `r = sqrt(R x)/2` over `-pi r^2 dh0/dt` at the release.
    pub flux_ratio_at_release: f64,
    /// The same ratio over the capture phase (every 8 steps from the release to the end):
    /// mean, smallest, largest (the spread is the sound waves of the lattice fluid).
    pub flux_ratio_inner: [f64; 3],
    /// The ratio at `r = sqrt(R (x - h_f))`, the edge of the region where immobile tracers
    /// are captured in the paraboloid gap (mean, smallest, largest over the capture phase).
    pub flux_ratio_outer: [f64; 3],
    /// z force on a bead over the leading lubrication force `6 pi mu R_eff^2 v / h0` at the
    /// release.
    pub force_ratio_at_release: f64,
}

struct Tracer {
    p: [f64; 3],
    v: [f64; 3],
    alive: bool,
    captured: bool,
}

/// One lattice step of a tracer held in place: its velocity relaxes toward the fluid
/// velocity `u` by the factor `e = exp(-1/tau)`.
#[inline]
fn relax(v: &mut [f64; 3], u: [f64; 3], e: f64) {
    for (vk, uk) in v.iter_mut().zip(u) {
        *vk = uk + (*vk - uk) * e;
    }
}

/// Linear interpolation of the bead path at time `t` (s): centre gap and its rate.
fn path_at(path: &BeadPath, end: usize, t: f64) -> (f64, f64) {
    let ts = &path.t_s[..end];
    if t <= ts[0] {
        return (path.h_m[0], path.hdot_m_s[0]);
    }
    if t >= ts[end - 1] {
        return (path.h_m[end - 1], path.hdot_m_s[end - 1]);
    }
    let k = ts.partition_point(|&s| s <= t).max(1) - 1;
    let dt = ts[k + 1] - ts[k];
    let f = if dt > 0.0 { (t - ts[k]) / dt } else { 1.0 };
    (
        path.h_m[k] + f * (path.h_m[k + 1] - path.h_m[k]),
        path.hdot_m_s[k] + f * (path.hdot_m_s[k + 1] - path.hdot_m_s[k]),
    )
}

/// Resolved `P_S` of `case`'s bead pair for each tracer set: one lattice Boltzmann flow driven
/// by the model's bead path ([`BeadPath::starting_at`] from the centre gap
/// `pre_gap_over_size x`), tracers released at the centre gap `x` (see the module doc).
pub fn run(
    case: &CaptureCase,
    sets: &[TracerSet],
    settings: &ResolvedSettings,
) -> Result<ResolvedRun> {
    case.validate()?;
    let s = settings;
    if !(s.speed_lu > 0.0 && s.speed_lu <= 0.04) {
        return Err(Error::input(format!(
            "lattice speed {}: must lie in (0, 0.04] (each bead at most 0.02)",
            s.speed_lu
        )));
    }
    if s.pre_gap_over_size.is_nan()
        || s.pre_gap_over_size <= 1.0
        || s.tracers == 0
        || s.radius_cells < 4
    {
        return Err(Error::input(
            "resolved run: need pre_gap_over_size > 1, tracers > 0, radius_cells >= 4",
        ));
    }
    let t_wall = std::time::Instant::now();
    let big_r_m = 0.5 * case.bead_diameter_m;
    let x_m = case.size_m;
    let v_m = case.normal_velocity_m_s();
    let dx = big_r_m / s.radius_cells as f64;
    let dt = s.speed_lu * dx / v_m;
    let nu_si = case.viscosity_pa_s / case.fluid_density_kg_m3;
    let nu = nu_si * dt / (dx * dx);
    let tau = 3.0 * nu + 0.5;
    let scale = LatticeScale {
        dx_m: dx,
        dt_s: dt,
        nu_lu: nu,
        tau,
    };
    let path = BeadPath::starting_at(case, s.path_time_step, s.pre_gap_over_size * x_m);
    if !path.reaches_size {
        return Err(Error::input(
            "resolved run: the beads stop before the centre gap equals x (nothing to capture)",
        ));
    }
    let end = path
        .hdot_m_s
        .iter()
        .position(|&hd| hd > 0.0)
        .unwrap_or(path.t_s.len());
    // Beads that stop approach their closest gap only asymptotically: the run ends when the
    // gap is within 1e-3 x of it.
    let h_last = path.h_m[end - 1];
    let end = path.h_m[..end]
        .iter()
        .position(|&h| h - h_last <= 1e-3 * x_m)
        .map_or(end, |k| k + 1);
    let k_x = path.h_m.iter().position(|&h| h <= x_m).unwrap_or(0);
    let t_x = path.t_s[k_x];
    let t_end = path.t_s[end - 1];
    let h_f = path.h_m[end - 1];
    let n_pre = (t_x / dt).floor() as usize;
    let n_end = n_pre + ((t_end - t_x) / dt).floor() as usize;
    let time = |n: usize| t_x + (n as f64 - n_pre as f64) * dt;

    let big_r = s.radius_cells as f64;
    let x = x_m / dx;
    let (h_start, _) = path_at(&path, end, time(0));
    let nxy = (s.half_width_over_radius * big_r).ceil() as usize;
    let nz = (h_start / dx / 2.0 + big_r * (2.0 + s.clearance_over_radius)).ceil() as usize;
    let mut flow = SqueezeFlow::new([nxy, nxy, nz], big_r, h_start / dx, tau)?;
    let mass0 = flow.mass();

    // Start positions (lattice units), uniform in the volume the centres can occupy at h0 = x
    // between the true spheres, r <= r_s: r from the paraboloid density r^3 by inverse CDF,
    // accepted with the ratio of the sphere gap to the paraboloid one (largest at r_s).
    let r_s = (1.0 + s.margin) * (big_r * x).sqrt();
    let excess = |r: f64| sphere_gap(big_r, 0.0, r);
    let ratio_max = excess(r_s) / (r_s * r_s / big_r);
    let mut rng = ChaCha8Rng::seed_from_u64(s.seed);
    let mut starts = Vec::with_capacity(s.tracers);
    while starts.len() < s.tracers {
        let r = r_s * rng.gen::<f64>().powf(0.25);
        let accept = rng.gen::<f64>();
        let phi = std::f64::consts::TAU * rng.gen::<f64>();
        let zu = 2.0 * rng.gen::<f64>() - 1.0;
        if r <= 0.0 || accept * ratio_max > excess(r) / (r * r / big_r) {
            continue;
        }
        starts.push([r * phi.cos(), r * phi.sin(), zu * 0.5 * excess(r)]);
    }
    let v_samp = sphere_start_volume(big_r, r_s);
    let v_act = PI * big_r * x * x / 2.0;
    let vol_scale = v_samp / v_act;
    let taus: Vec<f64> = sets.iter().map(|t| t.relaxation_time_s / dt).collect();
    let mut tracers: Vec<Vec<Tracer>> = sets
        .iter()
        .map(|_| {
            starts
                .iter()
                .map(|&p| Tracer {
                    p,
                    v: [0.0; 3],
                    alive: true,
                    captured: false,
                })
                .collect()
        })
        .collect();

    let mut max_drho: f64 = 0.0;
    let (mut flux_ratio, mut force_ratio) = (f64::NAN, f64::NAN);
    let r_flux = 0.5 * (big_r * x).sqrt();
    let r_edge = (big_r * (x - h_f / dx)).max(0.0).sqrt();
    let mut flux_inner = (0.0, f64::INFINITY, f64::NEG_INFINITY, 0usize);
    let mut flux_outer = flux_inner;
    for n in 1..=n_end {
        let (h, hd) = path_at(&path, end, time(n));
        flow.set_spheres(h / dx, hd * dt / dx);
        flow.step();
        if n % 16 == 0 || n == n_end || n == n_pre {
            max_drho = max_drho.max(flow.max_density_deviation());
        }
        let (h0, hdot) = (flow.gap, 2.0 * flow.wall_speed);
        if n < n_pre {
            for (set, tr) in tracers.iter_mut().enumerate() {
                if sets[set].start != StartVelocity::Filtered {
                    continue;
                }
                let e = (-1.0 / taus[set]).exp();
                for t in tr.iter_mut() {
                    relax(&mut t.v, flow.velocity(t.p), e);
                }
            }
            continue;
        }
        if n == n_pre {
            flux_ratio = flow.radial_flux(r_flux, 16) / (-PI * r_flux * r_flux * hdot);
            let lub = 6.0 * PI * nu * (0.5 * big_r).powi(2) * (-hdot) / h0;
            force_ratio = flow.force_z() / lub;
            for (set, tr) in tracers.iter_mut().enumerate() {
                for t in tr.iter_mut() {
                    match sets[set].start {
                        StartVelocity::Filtered => {
                            relax(&mut t.v, flow.velocity(t.p), (-1.0 / taus[set]).exp());
                        }
                        StartVelocity::Rest => t.v = [0.0; 3],
                        StartVelocity::Fluid => t.v = flow.velocity(t.p),
                    }
                }
            }
            continue;
        }
        if (n - n_pre).is_multiple_of(8) {
            for (acc, r) in [(&mut flux_inner, r_flux), (&mut flux_outer, r_edge)] {
                let q = flow.radial_flux(r, 8) / (-PI * r * r * hdot);
                acc.0 += q;
                acc.1 = acc.1.min(q);
                acc.2 = acc.2.max(q);
                acc.3 += 1;
            }
        }
        for (set, tr) in tracers.iter_mut().enumerate() {
            let tau_p = taus[set];
            for t in tr.iter_mut().filter(|t| t.alive) {
                let u0 = flow.velocity(t.p);
                let (mut pm, mut vm) = (t.p, t.v);
                drag_step(&mut pm, &mut vm, u0, 0.5, tau_p);
                let um = flow.velocity(pm);
                drag_step(&mut t.p, &mut t.v, um, 1.0, tau_p);
                let r = (t.p[0] * t.p[0] + t.p[1] * t.p[1]).sqrt();
                let g = sphere_gap(big_r, h0, r) - x;
                if g <= 0.0 {
                    t.alive = false;
                    t.captured = true;
                    continue;
                }
                let zmax = 0.5 * g;
                if t.p[2].abs() > zmax {
                    t.p[2] = zmax.copysign(t.p[2]);
                    t.v[2] = flow.velocity(t.p)[2];
                }
            }
        }
    }
    // The last lattice step ends less than one step before the closest approach: the gap
    // there closes to h_f with the tracers where they are.
    for tr in tracers.iter_mut() {
        for t in tr.iter_mut().filter(|t| t.alive) {
            let r = (t.p[0] * t.p[0] + t.p[1] * t.p[1]).sqrt();
            if sphere_gap(big_r, h_f / dx, r) <= x {
                t.alive = false;
                t.captured = true;
            }
        }
    }
    let mut out = Vec::with_capacity(sets.len());
    for (set, tr) in sets.iter().zip(&tracers) {
        let k = tr.iter().filter(|t| t.captured).count();
        let ci = crate::capture::wilson_interval(k, tr.len());
        out.push(ResolvedEstimate {
            set: *set,
            stokes_number: set.relaxation_time_s * v_m / x_m,
            p_s: vol_scale * k as f64 / tr.len() as f64,
            p_s_ci95: [vol_scale * ci[0], vol_scale * ci[1]],
            samples: tr.len(),
            captured: k,
        });
    }
    Ok(ResolvedRun {
        sets: out,
        scale,
        reynolds: v_m * big_r_m / nu_si,
        radius_cells: s.radius_cells,
        size_cells: x,
        closest_gap_cells: h_f / dx,
        cells: flow.cells(),
        box_nodes: flow.n,
        steps: n_end,
        release_step: n_pre,
        wall_s: t_wall.elapsed().as_secs_f64(),
        sample_volume_over_active: vol_scale,
        p_s_geometric_sphere: sphere_geometric_limit(big_r, x, h_f / dx),
        p_s_geometric_parabolic: if h_f < x_m {
            (1.0 - h_f / x_m).powi(2)
        } else {
            0.0
        },
        max_density_deviation: max_drho,
        mass_drift: flow.mass() / mass0 - 1.0,
        flux_ratio_at_release: flux_ratio,
        flux_ratio_inner: [
            flux_inner.0 / flux_inner.3.max(1) as f64,
            flux_inner.1,
            flux_inner.2,
        ],
        flux_ratio_outer: [
            flux_outer.0 / flux_outer.3.max(1) as f64,
            flux_outer.1,
            flux_outer.2,
        ],
        force_ratio_at_release: force_ratio,
    })
}

/// A capture case scaled for a resolved run (SI units): 1 mm beads in water (viscosity
/// 1e-3 Pa s, density 1000 kg/m^3), aggregate size `x = x_over_r R`, normal approach at the
/// speed `v_n = Re nu / R` from the centre gap `pre_gap_over_size x`, bead density from the
/// bead Stokes number `bead_stokes = (rho_b + rho_f/2) v_n d / (9 mu)`, beads touching at
/// `min_gap_over_size x`. The aggregate (Df 2.5, kf 1.3, 100 nm primaries, `Rh/Rg` 1) gets its
/// Stokes number from [`with_stokes_number`].
pub fn scaled_case(
    x_over_r: f64,
    reynolds: f64,
    bead_stokes: f64,
    min_gap_over_size: f64,
    pre_gap_over_size: f64,
) -> CaptureCase {
    let d = 1e-3;
    let (mu, rho_f) = (1e-3, 1000.0);
    let big_r = 0.5 * d;
    let v = reynolds * mu / rho_f / big_r;
    let x = x_over_r * big_r;
    CaptureCase {
        bead_diameter_m: d,
        bead_density_kg_m3: rho_f * (9.0 * bead_stokes / (2.0 * reynolds) - 0.5),
        velocity_m_s: v,
        size_m: x,
        df: 2.5,
        viscosity_pa_s: mu,
        particle_density_kg_m3: 1000.0,
        fluid_density_kg_m3: rho_f,
        kf: 1.3,
        primary_radius_m: 1e-7,
        rh_over_rg: Some(1.0),
        min_gap_m: min_gap_over_size * x,
        approach_gap_over_diameter: pre_gap_over_size * x / d,
        ..CaptureCase::default()
    }
}

/// `case` with the particle density that gives the aggregate the Stokes number
/// `St = tau v_n / x` (tau is proportional to the density: no buoyancy or added mass).
pub fn with_stokes_number(case: &CaptureCase, stokes: f64) -> Result<CaptureCase> {
    let unit = CaptureCase {
        particle_density_kg_m3: 1.0,
        ..case.clone()
    };
    let tau1 = unit.particle()?.relaxation_time_s;
    let tau = stokes * case.size_m / case.normal_velocity_m_s();
    Ok(CaptureCase {
        particle_density_kg_m3: tau / tau1,
        ..case.clone()
    })
}
