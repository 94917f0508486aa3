//! Two-relaxation-time (TRT) collision for creeping flow, with Guo forcing.
//!
//! Populations are stored shifted, `f'_i = f_i - w_i` (rest density 1 removed), which keeps f32
//! storage accurate. The equilibrium is the Stokes (linear) one,
//! `feq'_i = w_i (drho + 3 c_i.u)`, so a steady result is exactly linear in the body force: the
//! solver models creeping flow (Re = 0) and no Mach or Reynolds number enters the drag.
//! The symmetric part relaxes with `omega+ = 1/tau+` (viscosity `nu = (tau+ - 1/2)/3`), the
//! antisymmetric part with `omega- = 1/tau-`, where `(tau+ - 1/2)(tau- - 1/2) = Lambda`;
//! `Lambda = 3/16` puts the halfway bounce-back wall exactly midway for Poiseuille flow and makes
//! the steady solution independent of the viscosity (Ginzburg et al. 2008).
//! Guo forcing in the Stokes limit: velocity `u = j + F/2`, source
//! `(1 - omega-/2) 3 w_i c_i.F`, which is antisymmetric and therefore relaxes with `omega-`.

use super::lattice::{C, Q, W};

/// The magic parameter 3/16.
pub const MAGIC_LAMBDA: f64 = 3.0 / 16.0;

/// TRT relaxation rates and the forcing prefactors for a body force per fluid cell.
#[derive(Debug, Clone, Copy)]
pub struct Trt {
    /// Symmetric relaxation rate `1/tau+`.
    pub omega_plus: f64,
    /// Antisymmetric relaxation rate `1/tau-`.
    pub omega_minus: f64,
    /// Body force per fluid cell (lattice units).
    pub force: [f64; 3],
    /// `(1 - omega-/2) 3 w_i c_i.F` for each direction.
    pub source: [f64; Q],
}

impl Trt {
    /// TRT with `tau+ = tau` and the given magic parameter, driven by `force`.
    /// `tau` must exceed 1/2 (checked by the caller).
    pub fn new(tau: f64, lambda: f64, force: [f64; 3]) -> Self {
        let tau_minus = 0.5 + lambda / (tau - 0.5);
        let omega_minus = 1.0 / tau_minus;
        let mut source = [0.0; Q];
        for (i, s) in source.iter_mut().enumerate() {
            let cf =
                C[i][0] as f64 * force[0] + C[i][1] as f64 * force[1] + C[i][2] as f64 * force[2];
            *s = (1.0 - 0.5 * omega_minus) * 3.0 * W[i] * cf;
        }
        Trt {
            omega_plus: 1.0 / tau,
            omega_minus,
            force,
            source,
        }
    }

    /// Collides the populations `f` of one cell in place (post-collision values on return).
    /// Returns the density deviation and the velocity `u = j + F/2` before collision.
    #[inline(always)]
    pub fn collide(&self, f: &mut [f64; Q]) -> (f64, [f64; 3]) {
        let mut rho = 0.0;
        let mut j = [0.0; 3];
        for fi in f.iter() {
            rho += fi;
        }
        // j from the opposite pairs (i, i+1): c_{i+1} = -c_i.
        let mut i = 1;
        while i < Q {
            let d = f[i] - f[i + 1];
            j[0] += C[i][0] as f64 * d;
            j[1] += C[i][1] as f64 * d;
            j[2] += C[i][2] as f64 * d;
            i += 2;
        }
        let u = [
            j[0] + 0.5 * self.force[0],
            j[1] + 0.5 * self.force[1],
            j[2] + 0.5 * self.force[2],
        ];
        let op = self.omega_plus;
        let om = self.omega_minus;
        f[0] -= op * (f[0] - W[0] * rho);
        let mut i = 1;
        while i < Q {
            let cu = C[i][0] as f64 * u[0] + C[i][1] as f64 * u[1] + C[i][2] as f64 * u[2];
            let eqp = W[i] * rho;
            let eqm = 3.0 * W[i] * cu;
            let fp = 0.5 * (f[i] + f[i + 1]);
            let fm = 0.5 * (f[i] - f[i + 1]);
            let dp = op * (fp - eqp);
            let dm = om * (fm - eqm) - self.source[i];
            f[i] -= dp + dm;
            f[i + 1] -= dp - dm;
            i += 2;
        }
        (rho, u)
    }
}

/// Floating-point type of the collision arithmetic: f64, or f32 for f32 storage (the fast
/// path; its accuracy cost is measured by `comminute bench drag --parts precision`).
/// Hand-written (six operations) rather than a numeric-traits dependency.
pub trait Real:
    Copy
    + Default
    + Send
    + Sync
    + 'static
    + std::ops::Add<Output = Self>
    + std::ops::Sub<Output = Self>
    + std::ops::Mul<Output = Self>
    + std::ops::AddAssign
    + std::ops::SubAssign
{
    /// Rounds an f64 to this type.
    fn of(v: f64) -> Self;
    /// Widens to f64.
    fn wide(self) -> f64;
}

impl Real for f32 {
    #[inline(always)]
    fn of(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self as f64
    }
}

impl Real for f64 {
    #[inline(always)]
    fn of(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn wide(self) -> f64 {
        self
    }
}

/// The TRT constants of a [`Trt`] rounded to the arithmetic type `R`, and the collision of a
/// batch of cells laid out so that the compiler vectorises across them.
#[derive(Debug, Clone, Copy)]
pub struct TrtLanes<R> {
    op: R,
    om: R,
    half: R,
    half_force: [R; 3],
    w: [R; Q],
    w3: [R; Q],
    source: [R; Q],
}

impl<R: Real> TrtLanes<R> {
    /// The constants of `t` in the arithmetic type `R`.
    pub fn new(t: &Trt) -> Self {
        TrtLanes {
            op: R::of(t.omega_plus),
            om: R::of(t.omega_minus),
            half: R::of(0.5),
            half_force: std::array::from_fn(|a| R::of(0.5 * t.force[a])),
            w: std::array::from_fn(|i| R::of(W[i])),
            w3: std::array::from_fn(|i| R::of(3.0 * W[i])),
            source: std::array::from_fn(|i| R::of(t.source[i])),
        }
    }

    /// Collides `L` cells at once, in place (the same operations in the same order as
    /// [`Trt::collide`], so in f64 it is bitwise equal to it); writes the velocities
    /// `u = j + F/2` before collision to `u`.
    #[inline(always)]
    pub fn collide<const L: usize>(&self, f: &mut [[R; L]; Q], u: &mut [[R; L]; 3]) {
        let mut rho = [R::default(); L];
        let mut j = [[R::default(); L]; 3];
        for fi in f.iter() {
            for l in 0..L {
                rho[l] += fi[l];
            }
        }
        // The opposite pairs one by one with the direction as a constant, so that the loops are
        // unrolled and the c components (-1, 0, 1) are resolved at compile time.
        self.moment_pair::<L, 1>(f, &mut j);
        self.moment_pair::<L, 3>(f, &mut j);
        self.moment_pair::<L, 5>(f, &mut j);
        self.moment_pair::<L, 7>(f, &mut j);
        self.moment_pair::<L, 9>(f, &mut j);
        self.moment_pair::<L, 11>(f, &mut j);
        self.moment_pair::<L, 13>(f, &mut j);
        self.moment_pair::<L, 15>(f, &mut j);
        self.moment_pair::<L, 17>(f, &mut j);
        for a in 0..3 {
            for l in 0..L {
                u[a][l] = j[a][l] + self.half_force[a];
            }
        }
        let op = self.op;
        for l in 0..L {
            f[0][l] -= op * (f[0][l] - self.w[0] * rho[l]);
        }
        self.relax_pair::<L, 1>(f, u, &rho);
        self.relax_pair::<L, 3>(f, u, &rho);
        self.relax_pair::<L, 5>(f, u, &rho);
        self.relax_pair::<L, 7>(f, u, &rho);
        self.relax_pair::<L, 9>(f, u, &rho);
        self.relax_pair::<L, 11>(f, u, &rho);
        self.relax_pair::<L, 13>(f, u, &rho);
        self.relax_pair::<L, 15>(f, u, &rho);
        self.relax_pair::<L, 17>(f, u, &rho);
    }

    /// Adds `c_i (f_i - f_{i+1})` of the pair `(I, I + 1)` to the momentum `j`.
    #[inline(always)]
    fn moment_pair<const L: usize, const I: usize>(&self, f: &[[R; L]; Q], j: &mut [[R; L]; 3]) {
        for l in 0..L {
            let d = f[I][l] - f[I + 1][l];
            // c components are -1, 0, 1: add, skip or subtract (exact, as the product).
            for a in 0..3 {
                match C[I][a] {
                    1 => j[a][l] += d,
                    -1 => j[a][l] -= d,
                    _ => {}
                }
            }
        }
    }

    /// Relaxes the pair `(I, I + 1)`: symmetric part with `omega+`, antisymmetric part with
    /// `omega-` plus the Guo source.
    #[inline(always)]
    fn relax_pair<const L: usize, const I: usize>(
        &self,
        f: &mut [[R; L]; Q],
        u: &[[R; L]; 3],
        rho: &[R; L],
    ) {
        let (op, om, half) = (self.op, self.om, self.half);
        let (s, w, w3) = (self.source[I], self.w[I], self.w3[I]);
        for l in 0..L {
            let mut cu = R::default();
            for a in 0..3 {
                match C[I][a] {
                    1 => cu += u[a][l],
                    -1 => cu -= u[a][l],
                    _ => {}
                }
            }
            let eqp = w * rho[l];
            let eqm = w3 * cu;
            let fp = half * (f[I][l] + f[I + 1][l]);
            let fm = half * (f[I][l] - f[I + 1][l]);
            let dp = op * (fp - eqp);
            let dm = om * (fm - eqm) - s;
            f[I][l] -= dp + dm;
            f[I + 1][l] -= dp - dm;
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn conserves_mass_and_adds_the_force() {
        let force = [1e-4, -2e-5, 3e-5];
        let trt = Trt::new(0.8, MAGIC_LAMBDA, force);
        let mut f = [0.0; Q];
        for (i, v) in f.iter_mut().enumerate() {
            *v = 1e-3 * ((i * 7 % 5) as f64 - 2.0) * W[i];
        }
        let before = f;
        let (rho, u) = trt.collide(&mut f);
        let rho_after: f64 = f.iter().sum();
        // Mass is conserved exactly by the algebra: 1e-16 is rounding of 19 terms of ~1e-4.
        assert!((rho_after - rho).abs() < 1e-16);
        let rho_before: f64 = before.iter().sum();
        assert!((rho_before - rho).abs() < 1e-18);
        // Guo: momentum after collision is j + F, i.e. u + F/2 (rounding only).
        for a in 0..3 {
            let j_after: f64 = (0..Q).map(|i| C[i][a] as f64 * f[i]).sum();
            assert!(
                (j_after - (u[a] + 0.5 * force[a])).abs() < 1e-16,
                "component {a}: {j_after} vs {}",
                u[a] + 0.5 * force[a]
            );
        }
    }

    #[test]
    fn lanes_match_the_scalar_collision() {
        let trt = Trt::new(0.9, MAGIC_LAMBDA, [1e-5, 2e-5, -1e-5]);
        const L: usize = 8;
        let lanes = TrtLanes::<f64>::new(&trt);
        let mut fl = [[0.0; L]; Q];
        let mut fs = [[0.0; Q]; L];
        for l in 0..L {
            for i in 0..Q {
                let v = 1e-4 * (((i * 13 + l * 7) % 11) as f64 - 5.0) * W[i];
                fl[i][l] = v;
                fs[l][i] = v;
            }
        }
        let mut u = [[0.0; L]; 3];
        lanes.collide(&mut fl, &mut u);
        for l in 0..L {
            let (_, us) = trt.collide(&mut fs[l]);
            for a in 0..3 {
                assert_eq!(u[a][l].to_bits(), us[a].to_bits(), "lane {l} u{a}");
            }
            for i in 0..Q {
                // Same operations in the same order: bitwise equal.
                assert_eq!(fl[i][l].to_bits(), fs[l][i].to_bits(), "lane {l} dir {i}");
            }
        }
    }

    #[test]
    fn equilibrium_is_a_fixed_point_without_force() {
        let trt = Trt::new(0.6, MAGIC_LAMBDA, [0.0; 3]);
        let (rho, u) = (1e-3, [1e-3, 2e-3, -5e-4]);
        let mut f = [0.0; Q];
        for i in 0..Q {
            let cu = C[i][0] as f64 * u[0] + C[i][1] as f64 * u[1] + C[i][2] as f64 * u[2];
            f[i] = W[i] * (rho + 3.0 * cu);
        }
        let eq = f;
        trt.collide(&mut f);
        for i in 0..Q {
            // A fixed point up to rounding of values ~1e-4.
            assert!((f[i] - eq[i]).abs() < 1e-18, "direction {i}");
        }
    }
}
