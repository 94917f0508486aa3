//! Bead-bead lubrication: the approach of two equal beads slowed by the sphere-sphere Reynolds
//! force `F = 6 pi mu R_eff^2 v / h` (leading term for `h << R_eff`; Cox 1974, Jeffrey 1982),
//! `R_eff = R_1 R_2 / (R_1 + R_2) = d/4` for equal beads, cut off at a minimum gap (the surface
//! roughness, where the beads touch).
//!
//! The relative motion obeys `m_eff dv/dt = -6 pi mu R_eff^2 v / h`, `dh/dt = -v`, with
//! `m_eff = m_b / 2` the reduced mass of two beads, each carrying its added mass
//! (`m_b = pi/6 d^3 (rho_b + rho_f / 2)`, the same inertia as the bead Stokes number of
//! [`super::restitution`]). Its exact solution is `v(h) = v0 - k ln(h0/h)`,
//! `k = 6 pi mu R_eff^2 / m_eff`: the beads stop at `h0 exp(-v0/k)` unless the minimum gap comes
//! first. For equal beads `v0/k = 2 St` with `St = (rho_b + rho_f/2) v0 d / (9 mu)`.

use std::f64::consts::PI;

/// The lubricated approach of two equal beads in a Newtonian fluid, solved exactly (the DEM's
/// force law is [`crate::dem::lubrication::Lubrication`]).
#[derive(Debug, Clone, Copy)]
pub struct LubricatedApproach {
    /// Dynamic viscosity (Pa s).
    pub viscosity_pa_s: f64,
    /// Effective radius `R_eff = d/4` (m).
    pub r_eff_m: f64,
    /// Reduced mass of the bead pair with added mass (kg).
    pub m_eff_kg: f64,
}

impl LubricatedApproach {
    /// Two equal beads of diameter `d` and density `rho_b` in a fluid of density `rho_f`.
    pub fn equal_beads(d_m: f64, rho_b: f64, rho_f: f64, mu_pa_s: f64) -> Self {
        let m_b = PI / 6.0 * d_m.powi(3) * (rho_b + 0.5 * rho_f);
        Self {
            viscosity_pa_s: mu_pa_s,
            r_eff_m: d_m / 4.0,
            m_eff_kg: m_b / 2.0,
        }
    }

    /// The lubrication force (N) at gap `h_m` and approach speed `v_m_s`.
    pub fn force_n(&self, h_m: f64, v_m_s: f64) -> f64 {
        6.0 * PI * self.viscosity_pa_s * self.r_eff_m.powi(2) * v_m_s / h_m
    }

    /// The deceleration constant `k = 6 pi mu R_eff^2 / m_eff` (m/s): speed lost per e-fold of
    /// the gap.
    pub fn k_m_s(&self) -> f64 {
        6.0 * PI * self.viscosity_pa_s * self.r_eff_m.powi(2) / self.m_eff_kg
    }

    /// The analytic approach speed (m/s) at gap `h` from speed `v0` at gap `h0`; negative
    /// values mean the beads stopped before `h`.
    pub fn analytic_speed(&self, v0_m_s: f64, h0_m: f64, h_m: f64) -> f64 {
        v0_m_s - self.k_m_s() * (h0_m / h_m).ln()
    }

    /// The gap (m) where beads starting at `v0`, `h0` stop (without a minimum gap).
    pub fn stop_gap_m(&self, v0_m_s: f64, h0_m: f64) -> f64 {
        h0_m * (-v0_m_s / self.k_m_s()).exp()
    }
}

/// How an approach ended.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub enum ApproachEnd {
    /// The gap reached the target gap (the minimum gap: the beads touch).
    Contact,
    /// The beads stopped (speed below 1e-6 of the start speed) before the target gap.
    Stopped,
}

/// A time-resolved approach: samples of time, gap and approach speed (`v = -dh/dt > 0`).
#[derive(Debug, Clone, Default)]
pub struct Approach {
    /// Times (s) from the start.
    pub t_s: Vec<f64>,
    /// Gaps (m), decreasing.
    pub h_m: Vec<f64>,
    /// Approach speeds (m/s).
    pub v_m_s: Vec<f64>,
}

/// Speed below which (relative to the start speed) the beads count as stopped.
pub const STOPPED: f64 = 1e-6;

impl LubricatedApproach {
    fn rhs(&self, h: f64, v: f64) -> (f64, f64) {
        (-v, -self.k_m_s() * v / h)
    }

    fn rk4(&self, h: f64, v: f64, dt: f64) -> (f64, f64) {
        let (a1, b1) = self.rhs(h, v);
        let (a2, b2) = self.rhs(h + 0.5 * dt * a1, v + 0.5 * dt * b1);
        let (a3, b3) = self.rhs(h + 0.5 * dt * a2, v + 0.5 * dt * b2);
        let (a4, b4) = self.rhs(h + dt * a3, v + dt * b3);
        (
            h + dt / 6.0 * (a1 + 2.0 * a2 + 2.0 * a3 + a4),
            v + dt / 6.0 * (b1 + 2.0 * b2 + 2.0 * b3 + b4),
        )
    }

    /// Integrates the approach in time (classical RK4) from gap `h0` at speed `v0` down to gap
    /// `h_end`, landing exactly on every gap of `stops` (descending, between `h_end` and `h0`)
    /// and on `h_end`. The step is `dt = step * h / (v + k)`: a fraction `step` of the closing
    /// time and of the viscous relaxation time of the gap, whichever is shorter (the ODE is
    /// stiff near the stop, where `k/h` exceeds `v/h`). Appends the samples to `out` and returns
    /// how the approach ended.
    pub fn integrate(
        &self,
        h0_m: f64,
        v0_m_s: f64,
        h_end_m: f64,
        stops: &[f64],
        step: f64,
        out: &mut Approach,
    ) -> ApproachEnd {
        let k = self.k_m_s();
        let (mut t, mut h, mut v) = (0.0, h0_m, v0_m_s);
        out.t_s.push(t);
        out.h_m.push(h);
        out.v_m_s.push(v);
        let mut targets = stops
            .iter()
            .copied()
            .filter(|&s| s < h0_m && s > h_end_m)
            .chain(std::iter::once(h_end_m))
            .peekable();
        let mut steps = 0usize;
        while let Some(&target) = targets.peek() {
            if v <= STOPPED * v0_m_s || steps > 10_000_000 {
                return ApproachEnd::Stopped;
            }
            steps += 1;
            let dt = step * h / (v + k);
            let (h1, v1) = self.rk4(h, v, dt);
            if h1 > target {
                t += dt;
                h = h1;
                v = v1;
            } else {
                // Land on the target: secant iterations on the step length (h(dt) is smooth
                // and monotone here).
                let (mut lo, mut hi) = (0.0, dt);
                let (mut h_lo, mut h_hi) = (h, h1);
                let mut best = (dt, h1, v1);
                for _ in 0..50 {
                    let s = lo + (hi - lo) * (h_lo - target) / (h_lo - h_hi);
                    let (hs, vs) = self.rk4(h, v, s);
                    best = (s, hs, vs);
                    if (hs - target).abs() <= 1e-13 * target {
                        break;
                    }
                    if hs > target {
                        lo = s;
                        h_lo = hs;
                    } else {
                        hi = s;
                        h_hi = hs;
                    }
                }
                t += best.0;
                h = target;
                v = best.2;
                let _ = targets.next();
            }
            out.t_s.push(t);
            out.h_m.push(h);
            out.v_m_s.push(v);
        }
        ApproachEnd::Contact
    }
}
