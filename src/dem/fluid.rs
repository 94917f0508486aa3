//! A fluid around the spheres without CFD: free-draining Stokes drag `6 pi mu r (u - v)` and
//! rotational drag `8 pi mu r^3 (Omega - omega)` toward a prescribed linear flow (at rest, simple
//! shear, uniaxial extension). Hydrodynamic interaction between the spheres is neglected
//! (free-draining) unless per-sphere resistances from [`super::shielding`] are given.

use nalgebra::{Matrix3, Vector3};
use serde::Serialize;

/// A prescribed linear flow.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, serde::Deserialize)]
pub enum Flow {
    /// Fluid at rest.
    Rest,
    /// Simple shear `u = (G y, 0, 0)` with shear rate G (1/s).
    SimpleShear {
        /// Shear rate G (1/s).
        rate_per_s: f64,
    },
    /// Uniaxial extension `u = e (x, -y/2, -z/2)` with rate e (1/s).
    Extension {
        /// Extension rate (1/s).
        rate_per_s: f64,
    },
}

impl Flow {
    /// Fluid velocity at `x` (m/s).
    #[inline]
    pub fn velocity(&self, x: &Vector3<f64>) -> Vector3<f64> {
        match *self {
            Flow::Rest => Vector3::zeros(),
            Flow::SimpleShear { rate_per_s } => Vector3::new(rate_per_s * x.y, 0.0, 0.0),
            Flow::Extension { rate_per_s } => {
                rate_per_s * Vector3::new(x.x, -0.5 * x.y, -0.5 * x.z)
            }
        }
    }

    /// Angular velocity of the fluid, half its vorticity (rad/s).
    pub fn angular_velocity(&self) -> Vector3<f64> {
        match *self {
            Flow::SimpleShear { rate_per_s } => Vector3::new(0.0, 0.0, -0.5 * rate_per_s),
            _ => Vector3::zeros(),
        }
    }
}

/// Viscosity and flow of the fluid around the spheres.
#[derive(Debug, Clone, PartialEq, Serialize, serde::Deserialize)]
pub struct Fluid {
    /// Dynamic viscosity (Pa s).
    pub viscosity_pa_s: f64,
    /// The flow.
    pub flow: Flow,
    /// Translational resistance of each sphere in units of `6 pi mu r` (dimensionless,
    /// symmetric positive definite; [`super::shielding::rpy_resistances`]); empty = free-draining
    /// (identity for every sphere).
    #[serde(skip)]
    pub resistance: Vec<Matrix3<f64>>,
}

impl Fluid {
    /// Free-draining drag in `flow` at viscosity `viscosity_pa_s` (Pa s).
    pub fn free_draining(viscosity_pa_s: f64, flow: Flow) -> Self {
        Fluid {
            viscosity_pa_s,
            flow,
            resistance: Vec::new(),
        }
    }

    /// Drag force (N) and torque (N m) on sphere `k` of radius `r` at `x` moving at `v`,
    /// `omega`.
    #[inline]
    pub fn drag(
        &self,
        k: usize,
        x: &Vector3<f64>,
        r: f64,
        v: &Vector3<f64>,
        omega: &Vector3<f64>,
    ) -> (Vector3<f64>, Vector3<f64>) {
        let pi = std::f64::consts::PI;
        let ct = 6.0 * pi * self.viscosity_pa_s * r;
        let cr = 8.0 * pi * self.viscosity_pa_s * r * r * r;
        let slip = self.flow.velocity(x) - v;
        let f = match self.resistance.get(k) {
            Some(res) => ct * (res * slip),
            None => ct * slip,
        };
        (f, cr * (self.flow.angular_velocity() - omega))
    }

    /// Largest translational resistance over the spheres, in units of `6 pi mu r` (1 when
    /// free-draining): the critical step's drag bound scales with its inverse.
    pub fn largest_resistance(&self) -> f64 {
        super::shielding::largest_eigenvalue(&self.resistance)
    }
}
