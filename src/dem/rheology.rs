//! The suspension's viscosity as a function of its shear rate: Newtonian, or a shear-thinning
//! power law with a Newtonian plateau at low shear,
//!
//! `mu(gamma) = min(mu0, K gamma^(n - 1))`, `0 < n <= 1`,
//!
//! with `mu0` the low-shear viscosity (Pa s), `K` the consistency (Pa s^n) and `n` the flow
//! index. Above the crossover shear rate `(mu0 / K)^(1 / (n - 1))` the suspension follows the
//! power law. Each model of the suspension reads the viscosity at its own shear rate: the lattice
//! flow at each cell's strain rate, a bead's drag at its slip speed over its diameter (and at
//! least the flow's own strain rate), a pair's lubrication at the approach speed over the gap, a
//! collision's Stokes number at the impact speed over the bead diameter.
//!
//! Only shear thinning (`n <= 1`) is taken: the apparent viscosity never exceeds `mu0`, so the
//! explicit steps' stability bounds, all checked at `mu0`, hold at every shear rate. A
//! shear-thickening law would need a viscosity cap and those bounds at the cap.

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// A shear-thinning power law: apparent viscosity `K gamma^(n - 1)`, capped by the low-shear
/// viscosity it is given.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PowerLaw {
    /// Consistency `K` (Pa s^n).
    pub consistency_pa_s_n: f64,
    /// Flow index `n` (-), in (0, 1].
    pub flow_index: f64,
}

impl PowerLaw {
    /// Checks `K > 0` and `0 < n <= 1`; errors name `field` (the scene's key of this law).
    pub fn check(&self, field: &str) -> Result<()> {
        let (k, n) = (self.consistency_pa_s_n, self.flow_index);
        if !(k > 0.0 && k.is_finite()) {
            return Err(Error::input(format!(
                "{field}.consistency_pa_s_n = {k}: must be positive"
            )));
        }
        if !(n > 0.0 && n <= 1.0) {
            return Err(Error::input(format!(
                "{field}.flow_index = {n}: must be in (0, 1] (shear thinning; a shear-thickening \
                 suspension is not modelled)"
            )));
        }
        Ok(())
    }

    /// Apparent viscosity (Pa s) at shear rate `shear_rate_1_s` (1/s) under the low-shear
    /// viscosity `mu0_pa_s` (Pa s): `min(mu0, K gamma^(n - 1))`.
    #[inline]
    pub fn viscosity_pa_s(&self, mu0_pa_s: f64, shear_rate_1_s: f64) -> f64 {
        if shear_rate_1_s <= 0.0 {
            return mu0_pa_s;
        }
        let mu = self.consistency_pa_s_n * shear_rate_1_s.powf(self.flow_index - 1.0);
        mu.min(mu0_pa_s)
    }

    /// Shear rate (1/s) above which the power law holds under the low-shear viscosity
    /// `mu0_pa_s`: `(mu0 / K)^(1 / (n - 1))`; 0 for `n = 1` with `K < mu0`, infinite for `n = 1`
    /// with `K >= mu0`.
    pub fn crossover_shear_rate_1_s(&self, mu0_pa_s: f64) -> f64 {
        let (k, n) = (self.consistency_pa_s_n, self.flow_index);
        if n >= 1.0 {
            return if k < mu0_pa_s { 0.0 } else { f64::INFINITY };
        }
        (mu0_pa_s / k).powf(1.0 / (n - 1.0))
    }
}

/// The suspension's viscosity: its low-shear value and, for a shear-thinning suspension, the
/// power law above it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Viscosity {
    /// Viscosity of a Newtonian suspension, or the low-shear plateau of a power-law one (Pa s).
    pub low_shear_pa_s: f64,
    /// The power law (`None`: Newtonian).
    #[serde(default)]
    pub power_law: Option<PowerLaw>,
}

impl Viscosity {
    /// Apparent viscosity (Pa s) at shear rate `shear_rate_1_s` (1/s).
    #[inline]
    pub fn at(&self, shear_rate_1_s: f64) -> f64 {
        match &self.power_law {
            None => self.low_shear_pa_s,
            Some(p) => p.viscosity_pa_s(self.low_shear_pa_s, shear_rate_1_s),
        }
    }
}
