//! The collision of one lattice cell: regularised BGK with a Smagorinsky eddy viscosity (or a
//! power-law fluid's) and Guo's forcing, written on the moments of the D3Q19 lattice. The
//! populations enter only through their density, momentum and second moment; each outgoing
//! pair of opposite directions `c`, `-c` shares an even part (equilibrium, regularised stress,
//! forcing's second-order term) and differs by the sign of its odd part (momentum, forcing's
//! first-order term), so a cell costs 12 such pairs instead of three passes over 19 directions.

use crate::dem::lanes::LaneMath;
use crate::drag::lattice::{C, Q, W};

/// Collides the streamed populations `g` of one cell in place under the lattice force density
/// `fl`: regularised BGK (the non-equilibrium part projected on its second moment) with the
/// relaxation time `tau0` raised by the Smagorinsky eddy viscosity (`cs2` = the constant squared,
/// cell size 1; the strain rate read from the non-equilibrium stress, Hou et al. 1996) and Guo's
/// forcing; with a power law and the cell's strain rate of the step before, `law`, the molecular
/// part follows the cell's strain rate too ([`relaxation_time`]). The regularised
/// non-equilibrium keeps its first-order part (the momentum `sum c g - rho u = -F/2` of Guo's
/// half-force velocity) besides the second-order one, so the force enters the momentum in full
/// at any relaxation time. Returns the cell's moments, strain rate and dissipation `2 rho nu
/// S:S` (lattice units).
///
/// With `Pi` the non-equilibrium second moment and `A = rho (1 - 3/2 u.u) - 3/2 (1 - 1/tau)
/// tr Pi - 3 (1 - 1/(2 tau)) u.F` the part every direction shares, the outgoing population of
/// direction `c` of weight `w` is `w (E_c + O_c)`, `E_c = A + 9/2 rho (c.u)^2 + 9/2 (1 - 1/tau)
/// c c : Pi + 9 (1 - 1/(2 tau)) (c.u)(c.F)`, `O_c = 3 rho c.u + 3/2 c.F`;
/// `E_-c = E_c`, `O_-c = -O_c`; the rest population is `w_0 A`.
#[inline]
pub(super) fn collide(
    g: &mut [f64; Q],
    fl: [f64; 3],
    tau0: f64,
    cs2: f64,
    law: Option<&(LatticePowerLaw, f64)>,
) -> CellMoments {
    let m = CellStress::of(g, fl);
    let tau = match law {
        None => smagorinsky_relaxation_time(tau0, 12.0 * cs2, m.a),
        Some((l, before)) => relaxation_time(tau0, cs2, m.a, l, *before),
    };
    m.relax(g, fl, tau)
}

/// The Newtonian relaxation time of [`collide`] from `a = |S| tau` (any lane pack): `tau0` without
/// eddy viscosity (`k12 = 12 C^2 = 0`), else the positive root of `tau^2 - tau0 tau - k12 a / 4`.
#[inline(always)]
pub(super) fn smagorinsky_relaxation_time<L: LaneMath>(tau0: f64, k12: f64, a: L) -> L {
    if k12 > 0.0 {
        let t = L::splat(tau0);
        L::splat(0.5) * (t + (L::splat(tau0 * tau0) + L::splat(k12) * a).sqrt())
    } else {
        L::splat(tau0)
    }
}

/// The moments of a cell's streamed populations that [`collide`] relaxes, on any pack of lanes
/// (one cell per lane; `f64` is one cell): [`CellStress::of`], then the caller's relaxation
/// time from `a`, then [`CellStress::relax`]. Every lane does the same IEEE operations in the
/// same order, so a pack gives each cell the numbers of the one-cell call to the last bit.
/// (Plain functions, no closures: a closure would not take the instruction set of the
/// `#[target_feature]` kernel that calls it.)
#[derive(Clone, Copy)]
pub(super) struct CellStress<L> {
    /// Density.
    pub(super) rho: L,
    /// Velocity with half the force (Guo).
    u: [L; 3],
    /// Non-equilibrium second moment (xx, yy, zz, xy, xz, yz).
    p: [L; 6],
    /// `Pi_S : Pi_S` ([`strain_stress_squared`]).
    pub(super) pp: L,
    /// `|S| tau = 3 sqrt(2 Pi:Pi) / (2 rho)`.
    pub(super) a: L,
    /// `1 / rho`.
    inv_rho: L,
}

impl<L: LaneMath> CellStress<L> {
    /// The moments of the streamed populations `g` under the force density `fl`.
    #[inline(always)]
    pub(super) fn of(g: &[L; Q], fl: [L; 3]) -> Self {
        // Directions (crate::drag::lattice::C): 0 rest; 1-6 +-x, +-y, +-z; 7-10 xy; 11-14 xz;
        // 15-18 yz, in pairs (c, -c) with the second pair of each plane of opposite cross sign.
        let s = L::splat;
        let mut rho = g[0];
        for &gi in &g[1..] {
            rho = rho + gi;
        }
        let (xp, xm) = (
            g[1] + g[7] + g[9] + g[11] + g[13],
            g[2] + g[8] + g[10] + g[12] + g[14],
        );
        let (yp, ym) = (
            g[3] + g[7] + g[10] + g[15] + g[17],
            g[4] + g[8] + g[9] + g[16] + g[18],
        );
        let (zp, zm) = (
            g[5] + g[11] + g[14] + g[15] + g[18],
            g[6] + g[12] + g[13] + g[16] + g[17],
        );
        let inv_rho = s(1.0) / rho;
        let half = s(0.5);
        let u = [
            (xp - xm + half * fl[0]) * inv_rho,
            (yp - ym + half * fl[1]) * inv_rho,
            (zp - zm + half * fl[2]) * inv_rho,
        ];
        // Second moments of the populations, less the equilibrium's (rho/3 I + rho u u).
        let mxx = xp + xm;
        let myy = yp + ym;
        let mzz = zp + zm;
        let mxy = g[7] + g[8] - g[9] - g[10];
        let mxz = g[11] + g[12] - g[13] - g[14];
        let myz = g[15] + g[16] - g[17] - g[18];
        let r3 = rho / s(3.0);
        let p = [
            mxx - r3 - rho * u[0] * u[0],
            myy - r3 - rho * u[1] * u[1],
            mzz - r3 - rho * u[2] * u[2],
            mxy - rho * u[0] * u[1],
            mxz - rho * u[0] * u[2],
            myz - rho * u[1] * u[2],
        ];
        let pp = strain_stress_squared(&p, fl, u);
        // |S| = a / tau with a = 3 sqrt(2 Pi:Pi) / (2 rho).
        let a = s(1.5 * std::f64::consts::SQRT_2) * pp.sqrt() * inv_rho;
        Self {
            rho,
            u,
            p,
            pp,
            a,
            inv_rho,
        }
    }

    /// Relaxes the cell at relaxation time `tau`: writes the outgoing populations into `g`.
    #[inline(always)]
    pub(super) fn relax(self, g: &mut [L; Q], fl: [L; 3], tau: L) -> CellMoments<L> {
        let s = L::splat;
        let Self {
            rho,
            u,
            p,
            pp,
            a,
            inv_rho,
        } = self;
        let half = s(0.5);
        let inv_tau = s(1.0) / tau;
        // S = -3 Pi / (2 rho tau); dissipation 2 rho nu S:S with nu = (tau - 1/2)/3.
        let ss = s(2.25) * pp * (inv_rho * inv_tau) * (inv_rho * inv_tau);
        let relax = s(1.0) - inv_tau;
        let forcing = s(1.0) - half * inv_tau;
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        let uf = u[0] * fl[0] + u[1] * fl[1] + u[2] * fl[2];
        let shared = rho * (s(1.0) - s(1.5) * usq)
            - s(1.5) * relax * (p[0] + p[1] + p[2])
            - s(3.0) * forcing * uf;
        let e = PairTerms {
            shared,
            rho,
            rr: s(4.5) * relax,
            fr: s(3.0) * forcing,
        };
        let (wa, wd) = (W[1], W[7]);
        let two = s(2.0);
        g[0] = s(W[0]) * shared;
        (g[1], g[2]) = e.pair(wa, u[0], p[0], fl[0]);
        (g[3], g[4]) = e.pair(wa, u[1], p[1], fl[1]);
        (g[5], g[6]) = e.pair(wa, u[2], p[2], fl[2]);
        let (dxx, dyy, dzz) = (p[0] + p[1], p[0] + p[2], p[1] + p[2]);
        (g[7], g[8]) = e.pair(wd, u[0] + u[1], dxx + two * p[3], fl[0] + fl[1]);
        (g[9], g[10]) = e.pair(wd, u[0] - u[1], dxx - two * p[3], fl[0] - fl[1]);
        (g[11], g[12]) = e.pair(wd, u[0] + u[2], dyy + two * p[4], fl[0] + fl[2]);
        (g[13], g[14]) = e.pair(wd, u[0] - u[2], dyy - two * p[4], fl[0] - fl[2]);
        (g[15], g[16]) = e.pair(wd, u[1] + u[2], dzz + two * p[5], fl[1] + fl[2]);
        (g[17], g[18]) = e.pair(wd, u[1] - u[2], dzz - two * p[5], fl[1] - fl[2]);
        CellMoments {
            rho,
            u,
            shear_rate: a * inv_tau,
            dissipation: two * rho * (tau - half) / s(3.0) * ss,
        }
    }
}

/// What the outgoing pairs of a relaxed cell share: the common part `A`, the density, `9/2 (1 -
/// 1/tau)` and `3 (1 - 1/(2 tau))`.
struct PairTerms<L> {
    shared: L,
    rho: L,
    rr: L,
    fr: L,
}

impl<L: LaneMath> PairTerms<L> {
    /// One outgoing pair (c, -c) of weight `w` with c.u = `cu`, c c : Pi = `cp`, c.F = `cf`.
    /// The odd part: equilibrium `3 rho c.u`, forcing `3 (1 - 1/(2 tau)) c.F` and the relaxed
    /// first-order non-equilibrium `3 (1 - 1/tau) c.(sum c g - rho u) = -3/2 (1 - 1/tau) c.F`,
    /// together `3 c.(rho u + F/2)`: the cell's momentum gains exactly `F` in a step.
    #[inline(always)]
    fn pair(&self, w: f64, cu: L, cp: L, cf: L) -> (L, L) {
        let s = L::splat;
        let even =
            self.shared + s(4.5) * self.rho * cu * cu + self.rr * cp + s(3.0) * self.fr * cu * cf;
        let odd = s(3.0) * self.rho * cu + s(1.5) * cf;
        (s(w) * (even + odd), s(w) * (even - odd))
    }
}

/// `Pi_S : Pi_S` of the non-equilibrium second moment `p` (xx, yy, zz, xy, xz, yz) with the
/// forcing's part `(F u + u F)/2` removed (Guo): what the strain rate reads.
#[inline(always)]
fn strain_stress_squared<L: LaneMath>(p: &[L; 6], fl: [L; 3], u: [L; 3]) -> L {
    let half = L::splat(0.5);
    let ps = [
        p[0] + fl[0] * u[0],
        p[1] + fl[1] * u[1],
        p[2] + fl[2] * u[2],
        p[3] + half * (fl[0] * u[1] + fl[1] * u[0]),
        p[4] + half * (fl[0] * u[2] + fl[2] * u[0]),
        p[5] + half * (fl[1] * u[2] + fl[2] * u[1]),
    ];
    ps[0] * ps[0]
        + ps[1] * ps[1]
        + ps[2] * ps[2]
        + L::splat(2.0) * (ps[3] * ps[3] + ps[4] * ps[4] + ps[5] * ps[5])
}

/// A power law in lattice units: kinematic viscosity `k gamma^(n - 1)` above the strain rate
/// `gamma_c` (per step), the low-shear relaxation time below it.
#[derive(Debug, Clone, Copy)]
pub(super) struct LatticePowerLaw {
    /// Consistency (lattice units).
    pub(super) k: f64,
    /// Flow index (-).
    pub(super) n: f64,
    /// Strain rate (per step) below which the low-shear relaxation time holds.
    pub(super) gamma_c: f64,
}

/// Relaxation time of a power-law cell (lattice units) whose non-equilibrium stress gives
/// `a = |S| tau`. The strain rate `gamma = a / tau` solves `gamma (1/2 + 3 nu(gamma) +
/// 3 C^2 gamma) = a`, whose left side rises strictly with `gamma` (the stress of a shear-thinning
/// fluid still rises with its strain rate), so the root is unique: on the plateau when the
/// low-shear root lies below `gamma_c`, otherwise on the power-law branch between that root and
/// `2 a`, by Newton's method from the cell's strain rate of the step before, `before` (which
/// changes little from step to step), kept inside the bracket (bisection when a step leaves
/// it), to a relative step of 1e-10.
#[inline]
pub(super) fn relaxation_time(
    tau0: f64,
    cs2: f64,
    a: f64,
    l: &LatticePowerLaw,
    before: f64,
) -> f64 {
    let tau_plateau = smagorinsky_relaxation_time(tau0, 12.0 * cs2, a);
    let g_plateau = a / tau_plateau;
    if g_plateau <= l.gamma_c || a <= 0.0 {
        return tau_plateau;
    }
    let (mut lo, mut hi) = (g_plateau, 2.0 * a);
    let mut g = if before > lo && before < hi {
        before
    } else {
        g_plateau
    };
    for _ in 0..100 {
        let gn = g.powf(l.n);
        let f = 0.5 * g + 3.0 * l.k * gn + 3.0 * cs2 * g * g - a;
        if f > 0.0 {
            hi = g;
        } else {
            lo = g;
        }
        let df = 0.5 + 3.0 * l.k * l.n * gn / g + 6.0 * cs2 * g;
        let mut next = g - f / df;
        if !(next > lo && next < hi) {
            next = 0.5 * (lo + hi);
        }
        let done = (next - g).abs() <= 1e-10 * g;
        g = next;
        if done {
            break;
        }
    }
    a / g
}

/// Equilibrium population `i` at density `rho` and velocity `u` (lattice units).
#[inline]
pub(super) fn feq_i(i: usize, rho: f64, u: [f64; 3]) -> f64 {
    let c = C[i];
    let cu = c[0] as f64 * u[0] + c[1] as f64 * u[1] + c[2] as f64 * u[2];
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
}

/// What a collision leaves of a cell (lattice units).
#[derive(Debug, Clone, Copy)]
pub(super) struct CellMoments<L = f64> {
    /// Density.
    pub(super) rho: L,
    /// Velocity (with half the force, Guo).
    pub(super) u: [L; 3],
    /// Strain rate `sqrt(2 S:S)` per step.
    pub(super) shear_rate: L,
    /// Viscous dissipation per cell and step.
    pub(super) dissipation: L,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Relaxation time of a Newtonian cell (lattice units) of density `rho` whose non-equilibrium
    /// stress has `Pi:Pi = pp`: `tau = tau0 + 3 C^2 |S|` with `|S| = 3 sqrt(2 pp) / (2 rho tau)`,
    /// the positive root of `tau^2 - tau0 tau - 9 sqrt(2) C^2 sqrt(pp) / (2 rho) = 0`
    /// (`cs2 = C^2`): the root from `Pi:Pi` itself, as the equations read (the collision takes
    /// it from `a`, [`smagorinsky_relaxation_time`]).
    fn newtonian_relaxation_time(tau0: f64, cs2: f64, pp: f64, rho: f64) -> f64 {
        if cs2 > 0.0 {
            let q = 18.0 * std::f64::consts::SQRT_2 * cs2 * pp.sqrt() / rho;
            0.5 * (tau0 + (tau0 * tau0 + q).sqrt())
        } else {
            tau0
        }
    }

    /// [`collide`] written over the 19 directions, as its equations read (equilibrium, projected
    /// non-equilibrium of first and second order, Guo's source term, each summed direction by
    /// direction): the reference the moment form is checked against.
    fn collide_by_directions(
        g: &mut [f64; Q],
        fl: [f64; 3],
        (tau0, cs2): (f64, f64),
        law: Option<&(LatticePowerLaw, f64)>,
    ) -> CellMoments {
        let rho: f64 = g.iter().sum();
        let mut j = [0.5 * fl[0], 0.5 * fl[1], 0.5 * fl[2]];
        for (i, gi) in g.iter().enumerate() {
            for a in 0..3 {
                j[a] += C[i][a] as f64 * gi;
            }
        }
        let u = j.map(|x| x / rho);
        let j_raw = [0, 1, 2].map(|a| j[a] - 0.5 * fl[a]);
        let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        let mut feq = [0.0; Q];
        // Non-equilibrium second moment (xx, yy, zz, xy, xz, yz).
        let mut p = [0.0; 6];
        for i in 0..Q {
            let c = [C[i][0] as f64, C[i][1] as f64, C[i][2] as f64];
            let cu = c[0] * u[0] + c[1] * u[1] + c[2] * u[2];
            feq[i] = W[i] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq);
            let ne = g[i] - feq[i];
            p[0] += c[0] * c[0] * ne;
            p[1] += c[1] * c[1] * ne;
            p[2] += c[2] * c[2] * ne;
            p[3] += c[0] * c[1] * ne;
            p[4] += c[0] * c[2] * ne;
            p[5] += c[1] * c[2] * ne;
        }
        let pp = strain_stress_squared(&p, fl, u);
        // |S| = a / tau with a = 3 sqrt(2 Pi:Pi) / (2 rho).
        let a = 1.5 * std::f64::consts::SQRT_2 * pp.sqrt() / rho;
        let tau = match law {
            None => newtonian_relaxation_time(tau0, cs2, pp, rho),
            Some((l, before)) => relaxation_time(tau0, cs2, a, l, *before),
        };
        // S = -3 Pi / (2 rho tau); dissipation 2 rho nu S:S with nu = (tau - 1/2)/3.
        let ss = 9.0 * pp / (4.0 * rho * rho * tau * tau);
        let tr = (p[0] + p[1] + p[2]) / 3.0;
        let relax = 1.0 - 1.0 / tau;
        let forcing = 1.0 - 0.5 / tau;
        for i in 0..Q {
            let c = [C[i][0] as f64, C[i][1] as f64, C[i][2] as f64];
            let qp = c[0] * c[0] * p[0]
                + c[1] * c[1] * p[1]
                + c[2] * c[2] * p[2]
                + 2.0 * (c[0] * c[1] * p[3] + c[0] * c[2] * p[4] + c[1] * c[2] * p[5])
                - tr;
            let cu = c[0] * u[0] + c[1] * u[1] + c[2] * u[2];
            let cf = c[0] * fl[0] + c[1] * fl[1] + c[2] * fl[2];
            let uf = u[0] * fl[0] + u[1] * fl[1] + u[2] * fl[2];
            let s = W[i] * (3.0 * (cf - uf) + 9.0 * cu * cf);
            // First-order part of the non-equilibrium: the momentum `sum c g - rho u`.
            let c_neq1 = c[0] * (j_raw[0] - rho * u[0])
                + c[1] * (j_raw[1] - rho * u[1])
                + c[2] * (j_raw[2] - rho * u[2]);
            g[i] = feq[i] + relax * W[i] * (4.5 * qp + 3.0 * c_neq1) + forcing * s;
        }
        CellMoments {
            rho,
            u,
            shear_rate: a / tau,
            dissipation: 2.0 * rho * (tau - 0.5) / 3.0 * ss,
        }
    }

    /// Populations near equilibrium with a random non-equilibrium part, a random force and
    /// velocity: the moment form equals the directions' form to round-off, with and without
    /// the eddy viscosity, and under a power law.
    #[test]
    fn moment_form_is_the_collision_over_directions() {
        let mut state = 12345u64;
        let mut next = || {
            state = state
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            ((state >> 11) as f64 / (1u64 << 53) as f64) - 0.5
        };
        let law = LatticePowerLaw {
            k: 0.02,
            n: 0.6,
            gamma_c: 1e-4,
        };
        // Largest difference of populations over weights and velocities, and relative one of
        // strain rate and dissipation: Newtonian cells, power-law cells.
        let (mut worst, mut worst_law) = (0.0_f64, 0.0_f64);
        for case in 0..600 {
            let rho = 1.0 + 0.05 * next();
            let u = [0.2 * next(), 0.2 * next(), 0.2 * next()];
            let mut g = [0.0; Q];
            for (i, gi) in g.iter_mut().enumerate() {
                *gi = feq_i(i, rho, u) * (1.0 + 0.1 * next());
            }
            let fl = [1e-3 * next(), 1e-3 * next(), 1e-3 * next()];
            let tau0 = 0.5 + 0.3 * (next() + 0.5);
            let cs2 = [0.0, 0.0625][case % 2];
            let with_law = (case % 3 == 0).then_some((law, 1e-3));
            let (mut a, mut b) = (g, g);
            let ma = collide(&mut a, fl, tau0, cs2, with_law.as_ref());
            let mb = collide_by_directions(&mut b, fl, (tau0, cs2), with_law.as_ref());
            let mut d = (ma.rho - mb.rho).abs();
            for i in 0..Q {
                d = d.max((a[i] - b[i]).abs() / W[i]);
            }
            for k in 0..3 {
                d = d.max((ma.u[k] - mb.u[k]).abs());
            }
            let rel = |x: f64, y: f64| (x - y).abs() / y.abs().max(1e-300);
            d = d.max(rel(ma.shear_rate, mb.shear_rate));
            d = d.max(rel(ma.dissipation, mb.dissipation));
            if with_law.is_some() {
                worst_law = worst_law.max(d);
            } else {
                worst = worst.max(d);
            }
        }
        // Quantities of order one: the two forms differ by the rounding of a few dozen
        // operations.
        assert!(worst < 1e-13, "Newtonian: largest difference {worst:e}");
        // The power law's strain rate is found by Newton's method to a relative step of 1e-10,
        // which rounding may end one iteration apart.
        assert!(
            worst_law < 1e-9,
            "power law: largest difference {worst_law:e}"
        );
    }

    /// The collision keeps mass, and momentum up to the force's impulse (Guo: `sum c g* =
    /// rho u + F/2`).
    #[test]
    fn collision_conserves_mass_and_momentum() {
        let rho = 1.02;
        let u = [0.05, -0.03, 0.08];
        let mut g = [0.0; Q];
        for (i, gi) in g.iter_mut().enumerate() {
            *gi = feq_i(i, rho, u) * (1.0 + 0.01 * ((i * 7 % 5) as f64 - 2.0));
        }
        let fl = [1e-4, -2e-4, 3e-4];
        let rho_in: f64 = g.iter().sum();
        let j_in: [f64; 3] = [0, 1, 2].map(|a| (0..Q).map(|i| C[i][a] as f64 * g[i]).sum::<f64>());
        let m = collide(&mut g, fl, 0.6, 0.0625, None);
        let rho_out: f64 = g.iter().sum();
        assert!(
            (rho_out - rho_in).abs() < 1e-15,
            "mass {rho_in} -> {rho_out}"
        );
        for a in 0..3 {
            let j_out: f64 = (0..Q).map(|i| C[i][a] as f64 * g[i]).sum();
            assert!(
                (j_out - (j_in[a] + fl[a])).abs() < 1e-15,
                "momentum {a}: {} + {} -> {j_out}",
                j_in[a],
                fl[a]
            );
            assert!((m.u[a] - (j_in[a] + 0.5 * fl[a]) / rho_in).abs() < 1e-15);
        }
    }
}
