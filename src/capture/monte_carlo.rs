//! Monte Carlo over start positions: `P_S` with its 95 % Wilson interval.
//!
//! 1. The bead approach is integrated once per case ([`BeadPath`]): from the approach gap at
//!    the case's normal speed down to the minimum gap (or until the beads stop), landing on the
//!    centre gap `x`, where the aggregates start; after contact the beads separate at
//!    `e_wet v_n` (Legendre's coefficient already holds the lubrication losses of the way out)
//!    until the centre gap is `x` again. Captures count only while the beads approach: an
//!    aggregate drawn by the inflow of an opening gap into a narrower region touches both
//!    surfaces but is not compressed (measured: it changes P_S of the default case by less
//!    than one sample in 2000).
//! 2. Each sample (its own ChaCha8 stream `seed`/`index`, so results do not depend on the
//!    thread count) draws a start uniformly in the volume the aggregate centre can occupy when
//!    the centre gap is `x` (`r = r_s U^{1/4}` for the parabolic gap, `z` uniform in
//!    `|z| <= r^2/(2R)`), `r_s = (1 + margin) sqrt(R x)`.
//! 3. Start velocity: the aggregate is taken at rest at its start position while the gap closed
//!    before at the speed it has at `x`; its velocity is then the drag-filtered history of the
//!    fluid velocity there, `v0 = int_0^inf u(p0, x + v_x tau s) e^{-s} ds` (6-point
//!    Gauss-Laguerre): the local fluid velocity for `tau -> 0`, rest for `tau -> inf`.
//! 4. Steps follow the bead path (a fraction `time_step` of the gap closing time); after each
//!    step the aggregate centre is kept inside the gap (`|z| <= (h - x)/2`); it is captured when
//!    the local gap at its position drops to `x` (capture time by linear interpolation of the
//!    gap, for the energy share).

use super::lubrication::{ApproachEnd, LubricatedApproach};
use super::particle::{drag_step, ParticleProps};
use super::restitution::wet_restitution;
use super::squeeze::GapFlow;
use super::{CaptureCase, CaptureEstimate, SpinAxis};
use crate::error::Result;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use rayon::prelude::*;

/// Numerical settings of an estimate.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub struct Settings {
    /// Step as a fraction of the gap closing time `h/v` (and of the bead relaxation time).
    pub time_step: f64,
    /// Sampled radius over `sqrt(R x)`, minus 1.
    pub margin: f64,
    /// Centre gap at the start of the aggregates' motion over x (>= 1). 1 is the convention of
    /// `V_act`; larger values start earlier (the aggregates then fill a taller volume, and
    /// `P_S` of inertial aggregates exceeds 1: the beads sweep them up), to test how much the
    /// uniform start at `h0 = x` matters for aggregates that follow the fluid.
    pub start_gap_over_size: f64,
}

impl Default for Settings {
    /// `time_step` 0.05 (in `comminute bench capture` P_S at St 0.2, 2 and 20 is the same as
    /// with a 16x finer step; the smooth mean closest approach is within 3e-5), margin 0.25,
    /// start at the centre gap x.
    fn default() -> Self {
        Self {
            time_step: 0.05,
            margin: 0.25,
            start_gap_over_size: 1.0,
        }
    }
}

/// The centre gap over time from the moment it equals the aggregate size.
#[derive(Debug, Clone, Default)]
pub struct BeadPath {
    /// Times (s).
    pub t_s: Vec<f64>,
    /// Centre gaps (m).
    pub h_m: Vec<f64>,
    /// `dh0/dt` (m/s; negative while approaching).
    pub hdot_m_s: Vec<f64>,
    /// Normal speed when the gap equals x (m/s).
    pub speed_at_size_m_s: f64,
    /// Normal speed at the first sample (m/s).
    pub speed_at_start_m_s: f64,
    /// Closest centre gap (m).
    pub closest_gap_m: f64,
    /// Beads touched.
    pub contact: bool,
    /// Normal speed at contact (m/s).
    pub impact_speed_m_s: f64,
    /// Restitution applied.
    pub restitution: f64,
    /// The centre gap closed to x.
    pub reaches_size: bool,
}

impl BeadPath {
    /// The path of a case with the time step given.
    pub fn new(case: &CaptureCase, time_step: f64) -> Self {
        Self::starting_at(case, time_step, case.size_m)
    }

    /// The path from the moment the centre gap equals `start_m` (>= x; the aggregates' start).
    pub fn starting_at(case: &CaptureCase, time_step: f64, start_m: f64) -> Self {
        let lub = LubricatedApproach::equal_beads(
            case.bead_diameter_m,
            case.bead_density_kg_m3,
            case.fluid_density_kg_m3,
            case.viscosity_pa_s,
        );
        let x = case.size_m;
        let h_start = (case.approach_gap_over_diameter * case.bead_diameter_m).max(start_m);
        let v0 = case.normal_velocity_m_s();
        let mut a = super::lubrication::Approach::default();
        let end = lub.integrate(
            h_start,
            v0,
            case.min_gap_m,
            &[start_m, x],
            time_step,
            &mut a,
        );
        let mut p = BeadPath {
            closest_gap_m: *a.h_m.last().unwrap_or(&h_start),
            contact: end == ApproachEnd::Contact,
            ..Default::default()
        };
        let Some(kx) = a.h_m.iter().position(|&h| h <= x) else {
            return p;
        };
        p.reaches_size = true;
        p.speed_at_size_m_s = a.v_m_s[kx];
        let k0 = a.h_m.iter().position(|&h| h <= start_m).unwrap_or(kx);
        p.speed_at_start_m_s = a.v_m_s[k0];
        let t0 = a.t_s[k0];
        for k in k0..a.h_m.len() {
            p.t_s.push(a.t_s[k] - t0);
            p.h_m.push(a.h_m[k]);
            p.hdot_m_s.push(-a.v_m_s[k]);
        }
        if p.contact {
            p.impact_speed_m_s = *a.v_m_s.last().unwrap_or(&0.0);
            p.restitution = wet_restitution(
                case.dry_restitution,
                case.bead_stokes_number(),
                case.critical_stokes,
            );
            let v_out = p.restitution * v0;
            if v_out > 0.0 {
                // Reopen geometrically to x at v_out; a second sample at the contact time
                // carries the reversed speed (the zero-length step between them is skipped).
                let (mut t, mut h) = (*p.t_s.last().unwrap_or(&0.0), case.min_gap_m);
                p.t_s.push(t);
                p.h_m.push(h);
                p.hdot_m_s.push(v_out);
                while h < x {
                    let h1 = (h * (1.0 + time_step)).min(x);
                    t += (h1 - h) / v_out;
                    h = h1;
                    p.t_s.push(t);
                    p.h_m.push(h);
                    p.hdot_m_s.push(v_out);
                }
            }
        }
        p
    }
}

/// 95 % Wilson score interval of a binomial proportion `k/n` (closed form; z = 1.959964).
pub fn wilson_interval(k: usize, n: usize) -> [f64; 2] {
    if n == 0 {
        return [0.0, 1.0];
    }
    let z = 1.959_963_984_540_054_f64;
    let (nf, p) = (n as f64, k as f64 / n as f64);
    let z2 = z * z;
    let centre = (p + z2 / (2.0 * nf)) / (1.0 + z2 / nf);
    let half = z / (1.0 + z2 / nf) * (p * (1.0 - p) / nf + z2 / (4.0 * nf * nf)).sqrt();
    [(centre - half).max(0.0), (centre + half).min(1.0)]
}

/// Gauss-Laguerre nodes and weights (6 points).
pub(crate) const LAGUERRE: [(f64, f64); 6] = [
    (0.222_846_604_179_260_7, 0.458_964_673_949_963_6),
    (1.188_932_101_672_623, 0.417_000_830_772_120_9),
    (2.992_736_326_059_314, 0.113_373_382_074_044_9),
    (5.775_143_569_104_511, 0.010_399_197_453_149_08),
    (9.837_467_418_382_59, 0.000_261_017_202_814_932_8),
    (15.982_873_980_601_7, 8.985_479_064_296_212e-7),
];

struct Ctx<'a> {
    path: &'a BeadPath,
    /// The gap flow at the normal speed `v_n0` of the start of the approach; its tangential
    /// motions scale with the normal speed ([`Ctx::flow_at`]).
    flow: GapFlow,
    v_n0: f64,
    x: f64,
    tau: f64,
    r_s: f64,
    v_ref: f64,
}

#[derive(Debug, Clone, Copy)]
struct Outcome {
    captured: bool,
    /// Smallest local gap minus x over x along the path (0 when captured).
    closest: f64,
    energy_share: f64,
    near_margin: bool,
}

impl Ctx<'_> {
    /// The gap flow when the gap changes at `hdot` (m/s): sliding and spins in proportion to
    /// the normal speed `-hdot`.
    fn flow_at(&self, hdot: f64) -> GapFlow {
        let f = (-hdot / self.v_n0).max(0.0);
        GapFlow {
            sliding_m_s: self.flow.sliding_m_s * f,
            spin_y_rad_s: self.flow.spin_y_rad_s * f,
            spin_z_rad_s: self.flow.spin_z_rad_s * f,
            ..self.flow
        }
    }
}

fn simulate(c: &Ctx, mut p: [f64; 3]) -> Outcome {
    let path = c.path;
    let r0 = (p[0] * p[0] + p[1] * p[1]).sqrt();
    let near_margin = r0 > 0.9 * c.r_s;
    // Start velocity: drag-filtered fluid history at the start point.
    let vx = path.speed_at_start_m_s;
    let h_start = path.h_m[0];
    let mut v = [0.0; 3];
    for (s, w) in LAGUERRE {
        let u = c.flow_at(-vx).velocity(p, h_start + vx * c.tau * s, -vx);
        for k in 0..3 {
            v[k] += w * u[k];
        }
    }
    let gap_minus_x =
        |p: &[f64; 3], h0: f64| c.flow.gap_m((p[0] * p[0] + p[1] * p[1]).sqrt(), h0) - c.x;
    let mut g_old = gap_minus_x(&p, path.h_m[0]);
    let mut g_min = g_old;
    let n = path.t_s.len();
    for k in 0..n.saturating_sub(1) {
        let dt = path.t_s[k + 1] - path.t_s[k];
        if dt <= 0.0 {
            continue;
        }
        let (h_a, h_b) = (path.h_m[k], path.h_m[k + 1]);
        let (hd_a, hd_b) = (path.hdot_m_s[k], path.hdot_m_s[k + 1]);
        if hd_b > 0.0 {
            // The beads separate: nothing more is stressed.
            break;
        }
        // Midpoint rule: half step with the fluid at the start, full step with the fluid at
        // the predicted midpoint and the bead state at mid-step.
        let u0 = c.flow_at(hd_a).velocity(p, h_a, hd_a);
        let (mut pm, mut vm) = (p, v);
        drag_step(&mut pm, &mut vm, u0, 0.5 * dt, c.tau);
        let hd_m = 0.5 * (hd_a + hd_b);
        let um = c.flow_at(hd_m).velocity(pm, 0.5 * (h_a + h_b), hd_m);
        drag_step(&mut p, &mut v, um, dt, c.tau);
        let g = gap_minus_x(&p, h_b);
        if g <= 0.0 {
            let f = if g_old > g { g_old / (g_old - g) } else { 1.0 };
            let speed = -(hd_a + f * (hd_b - hd_a));
            let speed = speed.max(0.0);
            return Outcome {
                captured: true,
                closest: 0.0,
                energy_share: (speed / c.v_ref).powi(2),
                near_margin,
            };
        }
        // Keep the centre inside the gap: |z| <= (h - x)/2.
        let zmax = 0.5 * g;
        if p[2].abs() > zmax {
            p[2] = zmax.copysign(p[2]);
            v[2] = c.flow_at(hd_b).velocity(p, h_b, hd_b)[2];
        }
        g_old = g;
        g_min = g_min.min(g);
    }
    Outcome {
        captured: false,
        closest: g_min / c.x,
        energy_share: 0.0,
        near_margin,
    }
}

/// The map from three uniforms in [0, 1) to a start position: `u[0]` sets the radius (its
/// cumulative volume fraction), `u[1]` the azimuth, `u[2]` the height within the gap.
struct Draw {
    delta: f64,
    r_s: f64,
    big_r: f64,
}

impl Draw {
    fn start(&self, u: [f64; 3]) -> [f64; 3] {
        let (delta, r_s, big_r) = (self.delta, self.r_s, self.big_r);
        // Inverse CDF of the radial density r (delta + r^2/R): F in q = r^2 is
        // delta q + q^2/(2R), a quadratic (for delta = 0, r = r_s U^(1/4)).
        let f = u[0] * (delta * r_s * r_s + r_s.powi(4) / (2.0 * big_r));
        let q = 2.0 * f / (delta + (delta * delta + 2.0 * f / big_r).sqrt());
        let r = q.sqrt();
        let phi = std::f64::consts::TAU * u[1];
        let z = (2.0 * u[2] - 1.0) * 0.5 * (delta + r * r / big_r);
        [r * phi.cos(), r * phi.sin(), z]
    }
}

/// Monte Carlo estimate of the capture probability of `case` with `samples` start positions
/// from `seed` and default [`Settings`]; deterministic for a seed whatever the thread count.
pub fn estimate(case: &CaptureCase, samples: usize, seed: u64) -> Result<CaptureEstimate> {
    estimate_with(case, samples, seed, &Settings::default())
}

/// [`estimate`] with explicit numerical settings.
pub fn estimate_with(
    case: &CaptureCase,
    samples: usize,
    seed: u64,
    settings: &Settings,
) -> Result<CaptureEstimate> {
    run(case, samples, None, seed, settings)
}

/// The capture probability of `case` sampled until the half-width of its 95 % interval is at
/// most `precision.relative_half_width` of `P_S` (or `precision.max_samples` are spent):
/// stratified sampling over the start radius, each round adding the samples of least total that
/// reach it ([`super::stratified`]). Deterministic for a seed whatever the thread count.
pub fn estimate_to_precision(
    case: &CaptureCase,
    precision: &super::stratified::Precision,
    seed: u64,
    settings: &Settings,
) -> Result<CaptureEstimate> {
    precision.validate()?;
    run(case, 1, Some(precision), seed, settings)
}

/// How many samples a capture estimate takes.
#[derive(Debug, Clone, Copy, serde::Serialize)]
pub enum Sampling {
    /// A fixed count of plain Monte Carlo samples.
    Fixed(usize),
    /// Stratified until a relative precision ([`super::stratified`]).
    Precision(super::stratified::Precision),
}

impl Sampling {
    /// The most samples one case can take.
    pub fn max_samples(&self) -> usize {
        match self {
            Sampling::Fixed(n) => *n,
            Sampling::Precision(p) => p.max_samples,
        }
    }
}

/// [`estimate_with`] or [`estimate_to_precision`], as `sampling` says.
pub fn estimate_by(
    case: &CaptureCase,
    sampling: &Sampling,
    seed: u64,
    settings: &Settings,
) -> Result<CaptureEstimate> {
    match sampling {
        Sampling::Fixed(n) => estimate_with(case, *n, seed, settings),
        Sampling::Precision(p) => estimate_to_precision(case, p, seed, settings),
    }
}

fn run(
    case: &CaptureCase,
    samples: usize,
    precision: Option<&super::stratified::Precision>,
    seed: u64,
    settings: &Settings,
) -> Result<CaptureEstimate> {
    case.validate()?;
    if samples == 0 {
        return Err(crate::Error::input("--samples 0: need at least one sample"));
    }
    if !(settings.time_step > 0.0 && settings.time_step <= 0.5) {
        return Err(crate::Error::input(format!(
            "--time-step {}: must lie in (0, 0.5]",
            settings.time_step
        )));
    }
    if !(settings.start_gap_over_size >= 1.0 && settings.start_gap_over_size <= 100.0) {
        return Err(crate::Error::input(format!(
            "--start-gap {}: must lie in [1, 100] (centre gap over the aggregate size)",
            settings.start_gap_over_size
        )));
    }
    if !(settings.margin >= 0.0 && settings.margin <= 2.0) {
        return Err(crate::Error::input(format!(
            "--margin {}: must lie in [0, 2]",
            settings.margin
        )));
    }
    let props: ParticleProps = case.particle()?;
    let st = props.relaxation_time_s * case.normal_velocity_m_s() / case.size_m;
    let h_s = settings.start_gap_over_size * case.size_m;
    let path = BeadPath::starting_at(case, settings.time_step, h_s);
    let big_r = 0.5 * case.bead_diameter_m;
    let x = case.size_m;
    // The tangential motions (sliding of an eccentric approach, both spins) keep their ratio to
    // the normal approach speed along the path: where lubrication slows the approach, it slows
    // the sliding with it, and the ratio is what the mill logs at contact. Sliding surfaces
    // carry aggregates along x at less than half the sliding speed (|u_x| = |U z|/h,
    // |z| < h/2) while the beads approach: the sampled disc grows by half the sliding distance,
    // `s (h_s - h_end)/2` (s the sliding over the normal speed), so that every start that can
    // be captured is sampled.
    let (spin_y, spin_z) = match case.spin_axis {
        SpinAxis::Tangential => (case.bead_spin_rad_s, 0.0),
        SpinAxis::Normal => (0.0, case.bead_spin_rad_s),
    };
    let v_n0 = case.normal_velocity_m_s();
    let sliding = case.eccentricity * case.velocity_m_s - 2.0 * spin_y * big_r;
    let approach_end = path
        .hdot_m_s
        .iter()
        .position(|&hd| hd > 0.0)
        .unwrap_or(path.t_s.len());
    let closed = path.h_m.first().copied().unwrap_or(h_s)
        - path.h_m[..approach_end].last().copied().unwrap_or(h_s);
    let r_s = (1.0 + settings.margin) * (big_r * x).sqrt() + 0.5 * (sliding / v_n0).abs() * closed;
    // Volume the centres can occupy at the start, |z| <= (h - x)/2 within r_s, over V_act.
    let delta = h_s - x;
    let v_samp = std::f64::consts::PI * (delta * r_s * r_s + r_s.powi(4) / (2.0 * big_r));
    let v_act = std::f64::consts::PI / 4.0 * case.bead_diameter_m * x * x;
    let scale = v_samp / v_act;
    let closest = path.closest_gap_m;
    let p_geo = if path.reaches_size {
        (1.0 - closest / x).powi(2)
    } else {
        0.0
    };
    let mut est = CaptureEstimate {
        p_s: 0.0,
        p_s_ci95: [0.0, 0.0],
        stokes_number: st,
        energy_share_mean: 0.0,
        samples,
        captured: 0,
        bead_stokes_number: case.bead_stokes_number(),
        wet_restitution: path.restitution,
        reaches_size: path.reaches_size,
        contact: path.contact,
        closest_gap_m: closest,
        speed_at_size_m_s: path.speed_at_size_m_s,
        impact_speed_m_s: path.impact_speed_m_s,
        p_s_geometric: p_geo,
        sample_volume_over_active: scale,
        captured_near_margin: 0.0,
        closest_approach_mean: 0.0,
        particle: props,
        steps: path.t_s.len().saturating_sub(1),
        strata: 1,
        precision_met: None,
    };
    if !path.reaches_size {
        // Exact: no gap ever closes to x, nothing is captured.
        if precision.is_some() {
            est.samples = 0;
            est.precision_met = Some(true);
        }
        return Ok(est);
    }
    let flow = GapFlow {
        bead_radius_m: big_r,
        sliding_m_s: sliding,
        spin_y_rad_s: spin_y,
        spin_z_rad_s: spin_z,
    };
    let ctx = Ctx {
        path: &path,
        flow,
        v_n0,
        x,
        tau: props.relaxation_time_s,
        r_s,
        v_ref: case.velocity_m_s,
    };
    let draw = Draw { delta, r_s, big_r };
    match precision {
        None => {
            let outcomes: Vec<Outcome> = (0..samples)
                .into_par_iter()
                .map(|i| {
                    let mut rng = ChaCha8Rng::seed_from_u64(seed);
                    rng.set_stream(i as u64);
                    let u = [rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>()];
                    simulate(&ctx, draw.start(u))
                })
                .collect();
            let (mut k, mut share, mut near) = (0usize, 0.0, 0usize);
            est.closest_approach_mean =
                outcomes.iter().map(|o| o.closest).sum::<f64>() / samples as f64;
            for o in &outcomes {
                if o.captured {
                    k += 1;
                    share += o.energy_share;
                    near += usize::from(o.near_margin);
                }
            }
            let ci = wilson_interval(k, samples);
            est.captured = k;
            est.p_s = scale * k as f64 / samples as f64;
            est.p_s_ci95 = [scale * ci[0], scale * ci[1]];
            if k > 0 {
                est.energy_share_mean = share / k as f64;
                est.captured_near_margin = near as f64 / k as f64;
            }
        }
        Some(pr) => {
            let s = super::stratified::run(pr, |stream| {
                let mut rng = ChaCha8Rng::seed_from_u64(seed);
                rng.set_stream(stream.index);
                let u = stream.uniforms([rng.gen::<f64>(), rng.gen::<f64>(), rng.gen::<f64>()]);
                let o = simulate(&ctx, draw.start(u));
                super::stratified::Sample {
                    captured: o.captured,
                    energy_share: o.energy_share,
                    near_margin: o.near_margin,
                    closest: o.closest,
                }
            });
            est.samples = s.samples;
            est.captured = s.captured;
            est.p_s = scale * s.mean;
            est.p_s_ci95 = [scale * s.ci95[0], scale * s.ci95[1]];
            est.energy_share_mean = s.energy_share_mean;
            est.captured_near_margin = s.near_margin_share;
            est.closest_approach_mean = s.closest_mean;
            est.strata = s.strata;
            est.precision_met = Some(s.met);
        }
    }
    Ok(est)
}
