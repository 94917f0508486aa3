//! A wall model for the suspension's lattice: the wall shear stress of a turbulent boundary layer
//! that the cells do not resolve, given to the flow as a force on the cells next to the wall.
//!
//! A mill's cells are millimetres wide; the first cell centre lies at a wall distance `y+ = u_tau
//! y / nu` of tens to hundreds, in the logarithmic layer, where a no-slip wall does not give the
//! wall's stress (the enclosed disc turned 23x Daily & Nece's torque at Re 3e4 with no slip).
//!
//! With [`WallModel::WernerWengle`] each wall-adjacent cell has one patch per wall body it
//! touches, with the normal, the wall distance and the wall area of its links. Per step the patch
//! takes the wall stress `tau_w` of the Werner & Wengle (1991) power law `u+ = 8.3 y+^(1/7)`
//! (linear, `u+ = y+`, below `y+ = 11.8`) from the cell's velocity relative to the wall, tangent
//! to the patch, and its distance to the wall. The stress acts on the cell as the force `-tau_w A
//! t` (`A` the patch's area, `t` the direction of the slip), through the collision's Guo forcing,
//! so it enters the momentum in full; its reaction acts on the wall body. The patch's links are
//! half-way bounce-back links of a wall moving with the fluid's own tangential velocity and not
//! along the normal: they keep the fluid out of the wall, the wall's velocity reaches the fluid
//! only through `tau_w`, and a turning staircase of cells pushes no fluid along the links. They
//! still exchange tangential momentum with the wall (the reflected populations carry the cell's
//! own shear stress), at the fluid's velocity, not the wall's: their torque's power on the
//! stirrer is not work done on the fluid (`StepSums::link_torque_z_nm`, `walls_work_w`). The
//! power `tau_w A |u_t|` goes into the dissipation: it is what the unresolved layer turns into
//! heat.

use super::shape::Wall;
use crate::drag::lattice::{C, W};

/// How the lattice's walls act on the flow.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, serde::Serialize, serde::Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum WallModel {
    /// No slip: interpolated bounce-back or non-equilibrium extrapolation (a resolved layer).
    #[default]
    NoSlip,
    /// The Werner & Wengle (1991) wall stress as a force on the wall's cells (an unresolved
    /// layer, laminar or turbulent).
    WernerWengle,
}

/// Werner & Wengle's constants: `u+ = A y+^B` above `y+ = A^(1 / (1 - B))`.
const WW_A: f64 = 8.3;
const WW_B: f64 = 1.0 / 7.0;
const _: () = assert!(2.0 / (1.0 + WW_B) == 1.75, "the stress's exponent is 7/4");

/// The wall shear stress over density (m2/s2, or lattice units) of Werner & Wengle's law for a
/// tangential speed `u` at the centre of a first cell of height `2 y` (distance `y` from the
/// wall) and kinematic viscosity `nu`, in any consistent units: their closed form of the power
/// law integrated over the cell's height, `2 nu u / (2 y)` in the viscous sublayer.
pub fn werner_wengle_stress(u: f64, y: f64, nu: f64) -> f64 {
    WernerWengle::new(y, nu).stress(u)
}

/// Werner & Wengle's law for one wall distance and viscosity, its powers of `nu / (2 y)` taken
/// once: [`Self::stress`] is [`werner_wengle_stress`] with one power a call.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct WernerWengle {
    /// Speed below which the cell lies in the viscous sublayer.
    switch: f64,
    /// The sublayer's stress per unit speed, `2 nu / (2 y)`.
    linear: f64,
    /// The power law's constant term.
    a: f64,
    /// The power law's coefficient of the speed.
    b: f64,
}

impl WernerWengle {
    /// The law at wall distance `y` and kinematic viscosity `nu` (consistent units).
    pub fn new(y: f64, nu: f64) -> Self {
        let nu_h = nu / (2.0 * y);
        Self {
            switch: 0.5 * nu_h * WW_A.powf(2.0 / (1.0 - WW_B)),
            linear: 2.0 * nu_h,
            a: 0.5 * (1.0 - WW_B) * WW_A.powf((1.0 + WW_B) / (1.0 - WW_B)) * nu_h.powf(1.0 + WW_B),
            b: (1.0 + WW_B) / WW_A * nu_h.powf(WW_B),
        }
    }

    /// The wall stress over density for the tangential speed `u`.
    pub fn stress(&self, u: f64) -> f64 {
        if u <= self.switch {
            self.linear * u
        } else {
            // x^(2 / (1 + B)) = x^(7/4) = x sqrt(x) sqrt(sqrt(x)), within 2 ulp of `powf` and
            // without its cost (the wall cells' largest term).
            let x = self.a + self.b * u;
            let r = x.sqrt();
            x * r * r.sqrt()
        }
    }
}

/// The part of a wall-adjacent cell's boundary that belongs to one wall body (lattice units).
#[derive(Debug, Clone, Copy, PartialEq)]
pub(super) struct Patch {
    /// The wall body.
    pub wall: Wall,
    /// Unit normal from the wall into the fluid.
    pub normal: [f64; 3],
    /// Distance from the cell centre to the wall along the normal (cells).
    pub y: f64,
    /// Wall area of the cell (cells^2): `6 sum_links w_i (c_i . n)`, 1 for a wall along a lattice
    /// plane.
    pub area: f64,
    /// The mean wall point of the links relative to the z axis (cells), where the stirrer's
    /// velocity is taken.
    pub rx: f64,
    /// See `rx`.
    pub ry: f64,
    /// The wall law at this wall distance, for the viscosity `law_nu`.
    pub law: WernerWengle,
    /// The viscosity `law` was made for (lattice units; NaN: not yet).
    pub law_nu: f64,
}

impl Patch {
    /// The patch of the links `(i, q, rx, ry)` of one wall body of a cell (direction `i` streams
    /// into the cell from the wall, at the fraction `q` of the link; wall point `rx, ry`).
    pub fn of_links(wall: Wall, links: &[(usize, f64, f64, f64)]) -> Self {
        let mut n = [0.0; 3];
        for &(i, ..) in links {
            for (a, na) in n.iter_mut().enumerate() {
                *na += W[i] * C[i][a] as f64;
            }
        }
        let len = (n[0] * n[0] + n[1] * n[1] + n[2] * n[2]).sqrt();
        let normal = if len > 0.0 {
            n.map(|x| x / len)
        } else {
            [0.0, 0.0, 1.0]
        };
        let (mut area, mut wy, mut ws, mut rx, mut ry) = (0.0, 0.0, 0.0, 0.0, 0.0);
        for &(i, q, lx, ly) in links {
            let c = C[i].map(|x| x as f64);
            let cn = c[0] * normal[0] + c[1] * normal[1] + c[2] * normal[2];
            area += 6.0 * W[i] * cn.max(0.0);
            wy += W[i] * q * cn.max(0.0);
            ws += W[i];
            rx += W[i] * lx;
            ry += W[i] * ly;
        }
        Self {
            wall,
            normal,
            y: (wy / ws).max(0.05),
            area,
            rx: rx / ws,
            ry: ry / ws,
            law: WernerWengle::new(1.0, 0.0),
            law_nu: f64::NAN,
        }
    }

    /// Makes the patch's wall law for the kinematic viscosity `nu` (lattice units).
    pub fn set_viscosity(&mut self, nu: f64) {
        self.law = WernerWengle::new(self.y, nu);
        self.law_nu = nu;
    }

    /// For a cell of density `rho` and velocity `u` next to a wall moving at `u_wall` (lattice
    /// units; the viscosity is the one of [`Self::set_viscosity`]): the fluid's tangential
    /// velocity (the velocity the links reflect with), the wall stress's
    /// force on the cell, and the power the unresolved layer dissipates.
    pub fn wall_stress(
        &self,
        rho: f64,
        u: [f64; 3],
        u_wall: [f64; 3],
    ) -> ([f64; 3], [f64; 3], f64) {
        let n = self.normal;
        let un = u[0] * n[0] + u[1] * n[1] + u[2] * n[2];
        let ut = [0, 1, 2].map(|a| u[a] - un * n[a]);
        let r = [0, 1, 2].map(|a| u[a] - u_wall[a]);
        let rn = r[0] * n[0] + r[1] * n[1] + r[2] * n[2];
        let rt = [0, 1, 2].map(|a| r[a] - rn * n[a]);
        let s = (rt[0] * rt[0] + rt[1] * rt[1] + rt[2] * rt[2]).sqrt();
        if s <= 1e-14 {
            return (ut, [0.0; 3], 0.0);
        }
        let stress = rho * self.law.stress(s) * self.area;
        let per_slip = -stress / s;
        (ut, rt.map(|x| per_slip * x), stress * s)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn werner_wengle_stress_is_the_power_law_of_its_cell() {
        // Viscous sublayer: tau_w / rho = nu u / y exactly.
        let (nu, y) = (1e-6, 1e-3);
        let u = 1e-3;
        assert!((werner_wengle_stress(u, y, nu) - nu * u / y).abs() < 1e-18);
        // Log layer: the stress gives back `u` as the mean of `u+ = A y+^B` over the cell's
        // height `2 y` (with the linear law below y+ = A^(1/(1-B)) = 11.81).
        for u in [0.1, 1.0, 5.0] {
            let tw = werner_wengle_stress(u, y, nu);
            let ut = tw.sqrt();
            let h = 2.0 * y;
            let ym = nu / ut * WW_A.powf(1.0 / (1.0 - WW_B));
            let n = 200_000;
            let mut mean = 0.0;
            for k in 0..n {
                let z = (k as f64 + 0.5) / n as f64 * h;
                let yp = z * ut / nu;
                let up = if z < ym { yp } else { WW_A * yp.powf(WW_B) };
                mean += up * ut / n as f64;
            }
            // 1e-5: the midpoint rule over 2e5 intervals, with the kink at y+ = 11.8.
            assert!((mean / u - 1.0).abs() < 1e-5, "u {u}: mean {mean}");
        }
        // Continuous at the switch (to the 1e-9 step taken across it).
        let us = 0.5 * nu / (2.0 * y) * WW_A.powf(2.0 / (1.0 - WW_B));
        let (lo, hi) = (
            werner_wengle_stress(us * (1.0 - 1e-9), y, nu),
            werner_wengle_stress(us * (1.0 + 1e-9), y, nu),
        );
        assert!((hi / lo - 1.0).abs() < 1e-6, "{lo} {hi}");
    }

    #[test]
    fn a_planar_patch_pulls_its_cell_back_with_the_wall_stress() {
        // A wall below the cell along a lattice plane (normal +z), half-way: the five links
        // with c_z = +1, the wall point at (3, 4) cells from the axis.
        let links: Vec<(usize, f64, f64, f64)> = (0..19)
            .filter(|&i| C[i][2] == 1)
            .map(|i| (i, 0.5, 3.0, 4.0))
            .collect();
        let mut p = Patch::of_links(Wall::Stirrer, &links);
        assert_eq!(p.normal, [0.0, 0.0, 1.0]);
        assert!((p.y - 0.5).abs() < 1e-15);
        assert!((p.area - 1.0).abs() < 1e-15);
        // The weighted mean of equal points, to round-off.
        assert!((p.rx - 3.0).abs() < 1e-14 && (p.ry - 4.0).abs() < 1e-14);
        // The cell moves at (0.03, 0.01, 0.002), the wall at (0.01, 0, 0): the links see the
        // fluid's tangential velocity; the force is -tau_w A along the tangential slip.
        let (rho, u, uw, nu) = (1.02, [0.03, 0.01, 0.002], [0.01, 0.0, 0.0], 1e-5);
        p.set_viscosity(nu);
        let (ut, force, diss) = p.wall_stress(rho, u, uw);
        assert_eq!(ut, [0.03, 0.01, 0.0]);
        let slip: [f64; 2] = [0.02, 0.01];
        let s = (slip[0] * slip[0] + slip[1] * slip[1]).sqrt();
        let tw = rho * werner_wengle_stress(s, 0.5, nu);
        for a in 0..2 {
            assert!(
                (force[a] + tw * slip[a] / s).abs() < 1e-18,
                "{force:?} {tw}"
            );
        }
        assert_eq!(force[2], 0.0);
        assert!((diss - tw * s).abs() < 1e-18);
        // No slip, no stress.
        let (_, force, diss) = p.wall_stress(rho, [0.01, 0.0, 0.003], uw);
        assert_eq!((force, diss), ([0.0; 3], 0.0));
    }
}
