//! The product aggregate: its size, mass and drag, and its motion in the gap flow.
//!
//! Size: `x = 2 sqrt(5/3) Rg`, the diameter of the solid sphere with the aggregate's radius of
//! gyration (`Rg` point-mass, the one of the fractal law `N = kf (Rg/a)^Df` of crate
//! `aggregates`); so `N = kf (x / (2 sqrt(5/3) a))^Df` primaries of radius `a`, mass
//! `m = N 4/3 pi a^3 rho_p`. For a compact aggregate `x` is close to its outer diameter.
//!
//! Drag: `6 pi mu Rh` with `Rh = (Rh/Rg) Rg`. The ratio comes either from the caller (a drag
//! table) or from the Rotne-Prager-Yamakawa friction ([`crate::drag::rpy`]) of aggregates
//! generated with the same Df and kf and `min(N, n_max)` primaries (RPY is O(N^2): for larger
//! N the ratio at n_max stands in, as Rh/Rg of a fractal tends to a constant with N), averaged
//! over a few realisations and cached per (Df, kf, N, seed) for the run.
//!
//! Motion: `m dv/dt = 6 pi mu Rh (u(p, t) - v)` (Stokes drag toward the local fluid velocity,
//! no added mass or buoyancy: an open aggregate carries its fluid; no gravity at these time
//! scales), relaxation time `tau = m / (6 pi mu Rh)`. The step is exponential in the drag
//! (exact for a fluid velocity held constant over the step, so stable for any `dt/tau`), with
//! the fluid velocity taken at the midpoint of the step (second order).

use crate::error::{Error, Result};
use std::collections::HashMap;
use std::f64::consts::PI;
use std::sync::{Mutex, OnceLock};

/// `x / Rg` of the size convention: `2 sqrt(5/3)`.
pub const SIZE_OVER_RG: f64 = 2.581_988_897_471_611;

/// Mass, drag and relaxation time of one product aggregate.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ParticleProps {
    /// Primaries `N = kf (Rg/a)^Df` (not rounded).
    pub n_primaries: f64,
    /// Point-mass radius of gyration (m).
    pub rg_m: f64,
    /// Hydrodynamic radius (m).
    pub rh_m: f64,
    /// `Rh / Rg` used.
    pub rh_over_rg: f64,
    /// Solid mass (kg).
    pub mass_kg: f64,
    /// Relaxation time `m / (6 pi mu Rh)` (s).
    pub relaxation_time_s: f64,
}

type Key = (u64, u64, usize, u64, usize);

fn cache() -> &'static Mutex<HashMap<Key, f64>> {
    static C: OnceLock<Mutex<HashMap<Key, f64>>> = OnceLock::new();
    C.get_or_init(|| Mutex::new(HashMap::new()))
}

/// `Rh/Rg` of aggregates with `n` primaries, fractal dimension `df`, prefactor `kf`, from RPY,
/// mean over `realisations` aggregates of ensemble `seed`; cached per arguments.
pub fn rpy_rh_over_rg(df: f64, kf: f64, n: usize, seed: u64, realisations: usize) -> Result<f64> {
    let key = (df.to_bits(), kf.to_bits(), n, seed, realisations);
    if let Some(v) = cache().lock().ok().and_then(|c| c.get(&key).copied()) {
        return Ok(v);
    }
    let a = 1e-7;
    let params = aggregates::FractalParams::new(df, kf, n, a);
    let mut sum = 0.0;
    for k in 0..realisations.max(1) {
        let agg = aggregates::generate(&params, seed, k as u64)?;
        let rg = aggregates::characterise(&agg).rg_m;
        let xi = crate::drag::rpy::friction(&agg.pos_m, &agg.r_m, 1.0).friction;
        let rh = crate::drag::rh_from_friction(&xi, 1.0)
            .ok_or_else(|| Error::Internal("singular RPY friction".into()))?;
        sum += rh / rg;
    }
    let v = sum / realisations.max(1) as f64;
    if let Ok(mut c) = cache().lock() {
        let _ = c.insert(key, v);
    }
    Ok(v)
}

/// Number of primaries (1) of an aggregate of capture size `x_m` (m), `N = kf (Rg/a)^Df` with
/// `Rg = x / (2 sqrt(5/3))`.
pub fn primaries_of_size(x_m: f64, df: f64, kf: f64, primary_radius_m: f64) -> f64 {
    kf * (x_m / SIZE_OVER_RG / primary_radius_m).powf(df)
}

/// Properties of an aggregate of size `x_m` (see the module doc for the convention).
#[allow(clippy::too_many_arguments)]
pub fn props(
    x_m: f64,
    df: f64,
    kf: f64,
    primary_radius_m: f64,
    particle_density_kg_m3: f64,
    viscosity_pa_s: f64,
    rh_over_rg: Option<f64>,
    n_max: usize,
    seed: u64,
    realisations: usize,
) -> Result<ParticleProps> {
    let rg = x_m / SIZE_OVER_RG;
    let n = primaries_of_size(x_m, df, kf, primary_radius_m);
    if n.is_nan() || n < 2.0 {
        return Err(Error::input(format!(
            "--size {x_m} m with --primary-radius {primary_radius_m} m, --df {df}, --kf {kf}: \
             N = {n:.3} primaries; an aggregate needs at least 2 (lower the primary radius)"
        )));
    }
    let ratio = match rh_over_rg {
        Some(r) => r,
        None => {
            let n_eff = (n.round() as usize).min(n_max.max(2));
            rpy_rh_over_rg(df, kf, n_eff, seed, realisations)?
        }
    };
    let rh = ratio * rg;
    let mass = n * 4.0 / 3.0 * PI * primary_radius_m.powi(3) * particle_density_kg_m3;
    Ok(ParticleProps {
        n_primaries: n,
        rg_m: rg,
        rh_m: rh,
        rh_over_rg: ratio,
        mass_kg: mass,
        relaxation_time_s: mass / (6.0 * PI * viscosity_pa_s * rh),
    })
}

/// One exponential drag step of length `dt` toward the fluid velocity `u` held constant:
/// `v' = u + (v - u) e^{-dt/tau}`, `p' = p + u dt + (v - u) tau (1 - e^{-dt/tau})`.
#[inline]
pub fn drag_step(p: &mut [f64; 3], v: &mut [f64; 3], u: [f64; 3], dt: f64, tau: f64) {
    let e = (-dt / tau).exp();
    let g = -tau * (-dt / tau).exp_m1();
    for k in 0..3 {
        let dv = v[k] - u[k];
        p[k] += u[k] * dt + dv * g;
        v[k] = u[k] + dv * e;
    }
}
