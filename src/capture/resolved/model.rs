//! The lubrication model with the start velocity of the resolved run: a small Monte Carlo
//! driver on the model's own pieces ([`crate::capture::squeeze::GapFlow`],
//! [`crate::capture::particle::drag_step`], [`crate::capture::BeadPath`]), so that the resolved
//! and the model `P_S` can be compared with the same start convention and only the flow differs.
//!
//! [`super::super::estimate_with`] starts each aggregate with the drag-filtered fluid history
//! of a gap that closed at the speed it has at `x` for ever before (6-point Gauss-Laguerre over
//! gaps up to `x + 16 v tau`, where lubrication theory no longer holds for St >> 1). A resolved
//! flow starts from rest at a finite gap, so its filter covers only the pre-run. This driver
//! offers both, and rest and the local fluid velocity:
//!
//! - [`ModelStart::Laguerre`]: the model's convention (reproduces `estimate_with` up to
//!   sampling: same path, flow, steps and capture rule);
//! - [`ModelStart::PreRun`]: held at its start point while the beads follow the bead path from
//!   the centre gap `pre_gap_over_size x` down to `x`, the velocity relaxing from rest toward
//!   the lubrication velocity there (the resolved run's convention);
//! - [`ModelStart::Rest`], [`ModelStart::Fluid`].
//!
//! The rest is the model's: start uniform in the paraboloid volume `|z| <= r^2/(2R)` within
//! `r_s`, midpoint drag steps along the path samples, centre kept in `|z| <= (h - x)/2`,
//! captured when `h0 + r^2/R <= x` while the beads approach. Head-on approach without spin only.
//! [`estimate_in`] with [`ModelGap::Sphere`] puts the same lubrication flow, start volume and
//! capture rule in the true sphere gap, to measure what the paraboloid costs.

use super::super::monte_carlo::LAGUERRE;
use super::super::particle::drag_step;
use super::super::squeeze::GapFlow;
use super::super::{wilson_interval, BeadPath, CaptureCase};
use crate::error::{Error, Result};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;

/// Start velocity of the model's aggregates.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelStart {
    /// The model's drag-filtered history of a gap closing for ever at the speed at `x`.
    Laguerre,
    /// The drag-filtered history over the bead path from `pre_gap_over_size x`, from rest.
    PreRun,
    /// At rest.
    Rest,
    /// The local fluid velocity.
    Fluid,
}

/// `P_S` (relative to `V_act`) and its 95 % Wilson interval.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct ModelEstimate {
    /// Capture probability.
    pub p_s: f64,
    /// Its 95 % interval.
    pub p_s_ci95: [f64; 2],
    /// Samples.
    pub samples: usize,
    /// Captured samples.
    pub captured: usize,
}

/// Shape of the gap the lubrication flow, the start volume and the capture rule use.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum ModelGap {
    /// The model's paraboloid, `h = h0 + r^2/R`.
    Paraboloid,
    /// The true spheres, `h = h0 + 2 (R - sqrt(R^2 - r^2))`: the same lubrication flow
    /// (parabolic profile, continuity with `dh/dr` of this gap), start volume and capture rule
    /// as the resolved run's.
    Sphere,
}

/// The lubrication velocity in a gap `h(r)` whose walls translate at `+-hdot/2`: the model's
/// [`GapFlow::velocity`] with `dh/dr` of that gap (`r dh/dr` given as `r_hr`).
fn lubrication_velocity(p: [f64; 3], h: f64, r_hr: f64, hdot: f64) -> [f64; 3] {
    let zeta = (2.0 * p[2] / h).clamp(-1.0, 1.0);
    let f = 1.5 * (1.0 - zeta * zeta);
    let big_f = 1.5 * (zeta - zeta * zeta * zeta / 3.0);
    let ur_over_r = -hdot / (2.0 * h) * f;
    [
        ur_over_r * p[0],
        ur_over_r * p[1],
        0.5 * hdot * big_f - r_hr * hdot / (4.0 * h) * zeta * f,
    ]
}

/// The model's `P_S` of a head-on `case` with the start velocity `start`; the bead path is
/// [`BeadPath::starting_at`] from the centre gap `pre_gap_over_size x` with step `time_step`
/// (the path of the resolved run), `margin` as [`super::super::Settings::margin`].
pub fn estimate(
    case: &CaptureCase,
    start: ModelStart,
    pre_gap_over_size: f64,
    time_step: f64,
    margin: f64,
    samples: usize,
    seed: u64,
) -> Result<ModelEstimate> {
    estimate_in(
        case,
        start,
        ModelGap::Paraboloid,
        pre_gap_over_size,
        time_step,
        margin,
        samples,
        seed,
    )
}

/// [`estimate`] in the gap `gap`: with [`ModelGap::Sphere`] the start positions are uniform
/// between the true spheres (rejection from the paraboloid density, as the resolved run's),
/// normalised by that volume.
#[allow(clippy::too_many_arguments)]
pub fn estimate_in(
    case: &CaptureCase,
    start: ModelStart,
    gap: ModelGap,
    pre_gap_over_size: f64,
    time_step: f64,
    margin: f64,
    samples: usize,
    seed: u64,
) -> Result<ModelEstimate> {
    case.validate()?;
    if case.eccentricity != 0.0 || case.bead_spin_rad_s != 0.0 || samples == 0 {
        return Err(Error::input(
            "model start driver: head-on approach without spin, samples > 0",
        ));
    }
    let x = case.size_m;
    let big_r = 0.5 * case.bead_diameter_m;
    let tau = case.particle()?.relaxation_time_s;
    let path = BeadPath::starting_at(case, time_step, pre_gap_over_size * x);
    if !path.reaches_size {
        return Ok(ModelEstimate {
            p_s: 0.0,
            p_s_ci95: [0.0, 0.0],
            samples,
            captured: 0,
        });
    }
    let k_x = path.h_m.iter().position(|&h| h <= x).unwrap_or(0);
    let end = path
        .hdot_m_s
        .iter()
        .position(|&hd| hd > 0.0)
        .unwrap_or(path.t_s.len());
    let paraboloid = GapFlow {
        bead_radius_m: big_r,
        sliding_m_s: 0.0,
        spin_y_rad_s: 0.0,
        spin_z_rad_s: 0.0,
    };
    // Local gap at radius r and the fluid velocity of the chosen gap shape.
    let gap_at = |r: f64, h0: f64| match gap {
        ModelGap::Paraboloid => paraboloid.gap_m(r, h0),
        ModelGap::Sphere => super::sphere_gap(big_r, h0, r),
    };
    let flow_velocity = |p: [f64; 3], h0: f64, hdot: f64| match gap {
        ModelGap::Paraboloid => paraboloid.velocity(p, h0, hdot),
        ModelGap::Sphere => {
            let r2 = p[0] * p[0] + p[1] * p[1];
            let h = super::sphere_gap(big_r, h0, r2.sqrt());
            let r_hr = 2.0 * r2 / (big_r * big_r - r2).max(0.0).sqrt();
            lubrication_velocity(p, h, r_hr, hdot)
        }
    };
    let r_s = (1.0 + margin) * (big_r * x).sqrt();
    let v_act = PI / 4.0 * case.bead_diameter_m * x * x;
    let scale = match gap {
        ModelGap::Paraboloid => (PI * r_s.powi(4) / (2.0 * big_r)) / v_act,
        ModelGap::Sphere => super::sphere_start_volume(big_r, r_s) / v_act,
    };
    let excess = |r: f64| super::sphere_gap(big_r, 0.0, r);
    let ratio_max = excess(r_s) / (r_s * r_s / big_r);
    let vx = path.speed_at_size_m_s;
    let mut k = 0usize;
    for i in 0..samples {
        let mut rng = ChaCha8Rng::seed_from_u64(seed);
        rng.set_stream(i as u64);
        let mut p = loop {
            let r = r_s * rng.gen::<f64>().powf(0.25);
            let phi = std::f64::consts::TAU * rng.gen::<f64>();
            let zu = 2.0 * rng.gen::<f64>() - 1.0;
            match gap {
                ModelGap::Paraboloid => {
                    break [r * phi.cos(), r * phi.sin(), zu * 0.5 * r * r / big_r];
                }
                ModelGap::Sphere => {
                    let accept = rng.gen::<f64>();
                    if r > 0.0 && accept * ratio_max <= excess(r) / (r * r / big_r) {
                        break [r * phi.cos(), r * phi.sin(), zu * 0.5 * excess(r)];
                    }
                }
            }
        };
        let mut v = [0.0; 3];
        match start {
            ModelStart::Laguerre => {
                for (s, w) in LAGUERRE {
                    let u = flow_velocity(p, x + vx * tau * s, -vx);
                    for a in 0..3 {
                        v[a] += w * u[a];
                    }
                }
            }
            ModelStart::PreRun => {
                for j in 0..k_x {
                    let dt = path.t_s[j + 1] - path.t_s[j];
                    if dt <= 0.0 {
                        continue;
                    }
                    let hm = 0.5 * (path.h_m[j] + path.h_m[j + 1]);
                    let hdm = 0.5 * (path.hdot_m_s[j] + path.hdot_m_s[j + 1]);
                    let u = flow_velocity(p, hm, hdm);
                    let e = (-dt / tau).exp();
                    for a in 0..3 {
                        v[a] = u[a] + (v[a] - u[a]) * e;
                    }
                }
            }
            ModelStart::Rest => {}
            ModelStart::Fluid => v = flow_velocity(p, path.h_m[k_x], path.hdot_m_s[k_x]),
        }
        let gap_minus_x =
            |p: &[f64; 3], h0: f64| gap_at((p[0] * p[0] + p[1] * p[1]).sqrt(), h0) - x;
        for j in k_x..end.saturating_sub(1) {
            let dt = path.t_s[j + 1] - path.t_s[j];
            if dt <= 0.0 {
                continue;
            }
            let (h_a, h_b) = (path.h_m[j], path.h_m[j + 1]);
            let (hd_a, hd_b) = (path.hdot_m_s[j], path.hdot_m_s[j + 1]);
            let u0 = flow_velocity(p, h_a, hd_a);
            let (mut pm, mut vm) = (p, v);
            drag_step(&mut pm, &mut vm, u0, 0.5 * dt, tau);
            let um = flow_velocity(pm, 0.5 * (h_a + h_b), 0.5 * (hd_a + hd_b));
            drag_step(&mut p, &mut v, um, dt, tau);
            let g = gap_minus_x(&p, h_b);
            if g <= 0.0 {
                k += 1;
                break;
            }
            let zmax = 0.5 * g;
            if p[2].abs() > zmax {
                p[2] = zmax.copysign(p[2]);
                v[2] = flow_velocity(p, h_b, hd_b)[2];
            }
        }
    }
    let ci = wilson_interval(k, samples);
    Ok(ModelEstimate {
        p_s: scale * k as f64 / samples as f64,
        p_s_ci95: [scale * ci[0], scale * ci[1]],
        samples,
        captured: k,
    })
}
