//! Capture (stressing) probability between two approaching grinding beads: the meso scale.
//!
//! Two equal beads approach along their line of centres in a Newtonian fluid, slowed by the
//! lubrication force ([`lubrication`]) down to a minimum gap, where they rebound with the wet
//! restitution ([`restitution`]) or, below the critical Stokes number, stay. The squeeze flow in
//! the gap ([`squeeze`]) carries product aggregates ([`particle`]) outward; an aggregate is
//! captured (stressed) when the local gap at its position closes to its size `x`. Monte Carlo
//! over start positions ([`monte_carlo`]) gives `P_S` with its 95 % Wilson interval; [`table`]
//! sweeps cases into a capture table.
//!
//! Normalisation, so that the PBE rate `S = f V_act P_S P_B` counts stressed aggregates: the
//! aggregates (number concentration `c`) start when the centre gap equals `x`, at rest in the
//! gap's fluid history (see [`monte_carlo`]), uniformly in the volume their centres can occupy
//! (`|z| <= (h(r) - x)/2`) within radius `r_s = (1 + margin) sqrt(R x)` (plus the distance
//! sliding surfaces can carry them, see [`monte_carlo`]). That volume is `V_s = pi r_s^4/(2R)`,
//! `(1 + margin)^4 V_act` without sliding, `V_act = (pi/4) d x^2`, so
//! `P_S = (V_s / V_act) n_captured / n`: the number stressed per collision over `c V_act`. Without fluid displacement (inertial
//! aggregates) exactly the aggregates inside `r^2 < R (x - h_f)` are caught, `h_f` the closest
//! gap: `P_S = (1 - h_f/x)^2`, 1 for beads that touch; beads that stop at `h_f >= x` catch
//! nothing.

pub mod lubrication;
pub mod monte_carlo;
pub mod particle;
pub mod resolved;
pub use crate::dem::contact::wet as restitution;
pub mod squeeze;
pub mod stratified;
pub mod table;

pub use monte_carlo::{
    estimate, estimate_by, estimate_to_precision, estimate_with, wilson_interval, BeadPath,
    Sampling, Settings,
};
pub use stratified::Precision;
pub use table::{sweep, Sweep, TableRow};

use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};

/// Axis of the beads' spin.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default, clap::ValueEnum)]
#[serde(rename_all = "kebab-case")]
pub enum SpinAxis {
    /// Both beads spin in the same sense about an axis normal to the line of centres (as beads
    /// in a shear flow spin with its vorticity): their surfaces slide past each other in the
    /// gap at `2 omega R`, a Couette shear across the gap.
    #[default]
    Tangential,
    /// Both beads spin in the same sense about the line of centres: the gap fluid turns with
    /// them in rigid rotation (a swirl); inertial aggregates drift outward.
    Normal,
}

/// One capture case: two equal beads, the fluid, the aggregate (SI units).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(default)]
pub struct CaptureCase {
    /// Bead diameter d_GM (m).
    pub bead_diameter_m: f64,
    /// Bead density (kg/m^3).
    pub bead_density_kg_m3: f64,
    /// Relative speed of the beads at the start of the approach (m/s); its component along the
    /// line of centres is `v sqrt(1 - eccentricity^2)`.
    pub velocity_m_s: f64,
    /// Aggregate size x (m): `2 sqrt(5/3) Rg` (see [`particle`]).
    pub size_m: f64,
    /// Fractal dimension of the aggregate.
    pub df: f64,
    /// Fluid dynamic viscosity (Pa s).
    pub viscosity_pa_s: f64,
    /// Density of the primaries' material (kg/m^3).
    pub particle_density_kg_m3: f64,
    /// Fluid density (kg/m^3).
    pub fluid_density_kg_m3: f64,
    /// Offset of the line of centres from the relative velocity over the bead diameter
    /// (0 = head-on, < 1): normal speed `v sqrt(1 - e^2)`, sliding speed `v e` at the start of
    /// the approach; the sliding keeps its ratio to the normal speed along the approach.
    pub eccentricity: f64,
    /// Spin of each bead (rad/s) at the start of the approach, both in the same sense about
    /// [`CaptureCase::spin_axis`]; it keeps its ratio to the normal speed along the approach.
    pub bead_spin_rad_s: f64,
    /// Axis of the spin.
    pub spin_axis: SpinAxis,
    /// Fractal prefactor kf.
    pub kf: f64,
    /// Primary radius a (m).
    pub primary_radius_m: f64,
    /// `Rh/Rg` of the aggregate from a drag table; `None` computes it by RPY.
    pub rh_over_rg: Option<f64>,
    /// Closest gap of the beads (m): surface roughness, where the lubrication force is cut off
    /// and the beads touch.
    pub min_gap_m: f64,
    /// Gap at which the approach at `velocity_m_s` starts (m), over the bead diameter.
    pub approach_gap_over_diameter: f64,
    /// Dry coefficient of restitution of the bead material.
    pub dry_restitution: f64,
    /// Bead Stokes number below which the beads do not rebound.
    pub critical_stokes: f64,
}

impl Default for CaptureCase {
    /// A wet fine-grinding case: 1 mm zirconia beads (6000 kg/m^3) approaching at 0.5 m/s in
    /// water, a 5 um aggregate of Df 2.5 (kf 1.3) of 100 nm primaries of density 2500 kg/m^3.
    fn default() -> Self {
        Self {
            bead_diameter_m: 1e-3,
            bead_density_kg_m3: 6000.0,
            velocity_m_s: 0.5,
            size_m: 5e-6,
            df: 2.5,
            viscosity_pa_s: 1e-3,
            particle_density_kg_m3: 2500.0,
            fluid_density_kg_m3: 1000.0,
            eccentricity: 0.0,
            bead_spin_rad_s: 0.0,
            spin_axis: SpinAxis::Tangential,
            kf: 1.3,
            primary_radius_m: 1e-7,
            rh_over_rg: None,
            min_gap_m: 1e-8,
            approach_gap_over_diameter: 0.05,
            dry_restitution: 0.9,
            critical_stokes: restitution::CRITICAL_STOKES,
        }
    }
}

fn check(name: &str, v: f64, ok: bool, what: &str) -> Result<()> {
    if v.is_finite() && ok {
        Ok(())
    } else {
        Err(Error::input(format!("{name} {v}: {what}")))
    }
}

impl CaptureCase {
    /// Checks every field; the error names the command-line flag and the value.
    pub fn validate(&self) -> Result<()> {
        let d = self.bead_diameter_m;
        check("--bead-diameter", d, d > 0.0, "must be > 0 (m)")?;
        check(
            "--bead-density",
            self.bead_density_kg_m3,
            self.bead_density_kg_m3 > 0.0,
            "must be > 0 (kg/m^3)",
        )?;
        check(
            "--velocity",
            self.velocity_m_s,
            self.velocity_m_s > 0.0,
            "must be > 0 (m/s)",
        )?;
        check("--size", self.size_m, self.size_m > 0.0, "must be > 0 (m)")?;
        if self.size_m >= MAX_SIZE_OVER_BEAD * d {
            return Err(Error::input(format!(
                "--size {} m: must be below {MAX_SIZE_OVER_BEAD} x --bead-diameter ({} m): the \
                 lubrication-gap model needs aggregates much smaller than the beads",
                self.size_m, d
            )));
        }
        check(
            "--df",
            self.df,
            self.df > 1.0 && self.df <= 3.0,
            "the fractal dimension must lie in (1, 3]",
        )?;
        check(
            "--viscosity",
            self.viscosity_pa_s,
            self.viscosity_pa_s > 0.0,
            "must be > 0 (Pa s)",
        )?;
        check(
            "--particle-density",
            self.particle_density_kg_m3,
            self.particle_density_kg_m3 > 0.0,
            "must be > 0 (kg/m^3)",
        )?;
        check(
            "--fluid-density",
            self.fluid_density_kg_m3,
            self.fluid_density_kg_m3 >= 0.0,
            "must be >= 0 (kg/m^3)",
        )?;
        check(
            "--eccentricity",
            self.eccentricity,
            (0.0..1.0).contains(&self.eccentricity),
            "must lie in [0, 1) (offset of the line of centres over the bead diameter)",
        )?;
        check(
            "--spin",
            self.bead_spin_rad_s,
            true,
            "must be finite (rad/s)",
        )?;
        check("--kf", self.kf, self.kf > 0.0, "must be > 0")?;
        check(
            "--primary-radius",
            self.primary_radius_m,
            self.primary_radius_m > 0.0,
            "must be > 0 (m)",
        )?;
        if let Some(r) = self.rh_over_rg {
            check("--rh-over-rg", r, r > 0.0, "must be > 0")?;
        }
        check(
            "--min-gap",
            self.min_gap_m,
            self.min_gap_m > 0.0 && self.min_gap_m < self.size_m,
            "must be > 0 and below --size (m)",
        )?;
        check(
            "--approach-gap",
            self.approach_gap_over_diameter,
            self.approach_gap_over_diameter > 0.0 && self.approach_gap_over_diameter <= 0.5,
            "must lie in (0, 0.5] (gap over bead diameter)",
        )?;
        check(
            "--dry-restitution",
            self.dry_restitution,
            (0.0..=1.0).contains(&self.dry_restitution),
            "must lie in [0, 1]",
        )?;
        check(
            "--critical-stokes",
            self.critical_stokes,
            self.critical_stokes >= 0.0,
            "must be >= 0",
        )?;
        Ok(())
    }

    /// The normal speed at the start of the approach (m/s) that the lubrication approach,
    /// `v(h) = v0 - k ln(h0/h)`, brings to `contact_m_s` when the beads touch at the minimum gap:
    /// `v0 = v + k ln(h0/h_min)`, `h0` the approach gap (uses this case's bead diameter,
    /// densities, viscosity, approach gap and minimum gap).
    pub fn approach_speed_for_contact(&self, contact_m_s: f64) -> f64 {
        let lub = lubrication::LubricatedApproach::equal_beads(
            self.bead_diameter_m,
            self.bead_density_kg_m3,
            self.fluid_density_kg_m3,
            self.viscosity_pa_s,
        );
        let h0 = self.approach_gap_over_diameter * self.bead_diameter_m;
        contact_m_s + lub.k_m_s() * (h0 / self.min_gap_m).ln()
    }

    /// Relative speed along the line of centres (m/s): `v sqrt(1 - e^2)`.
    pub fn normal_velocity_m_s(&self) -> f64 {
        self.velocity_m_s * (1.0 - self.eccentricity * self.eccentricity).sqrt()
    }

    /// Bead Stokes number of the normal approach, `(rho_b + rho_f/2) v_n d / (9 mu)`.
    pub fn bead_stokes_number(&self) -> f64 {
        restitution::bead_stokes(
            self.bead_density_kg_m3,
            self.fluid_density_kg_m3,
            self.normal_velocity_m_s(),
            self.bead_diameter_m,
            self.viscosity_pa_s,
        )
    }

    /// The aggregate's size, mass and drag ([`particle::props`], RPY with at most 256
    /// primaries, 2 realisations, ensemble seed 1).
    pub fn particle(&self) -> Result<particle::ParticleProps> {
        particle::props(
            self.size_m,
            self.df,
            self.kf,
            self.primary_radius_m,
            self.particle_density_kg_m3,
            self.viscosity_pa_s,
            self.rh_over_rg,
            RPY_MAX_PRIMARIES,
            1,
            2,
        )
    }

    /// The particle Stokes number `St = tau v_n / x`, `tau = m / (6 pi mu Rh)` the aggregate's
    /// relaxation time and `x / v_n` the time the gap needs to close by the aggregate size; for
    /// a solid sphere of diameter x it is the classic `rho_p x v / (18 mu)`. NaN when the
    /// aggregate cannot be built (call [`CaptureCase::validate`] first).
    pub fn stokes_number(&self) -> f64 {
        match self.particle() {
            Ok(p) => p.relaxation_time_s * self.normal_velocity_m_s() / self.size_m,
            Err(_) => f64::NAN,
        }
    }
}

/// Largest aggregate size over bead diameter (1) the lubrication-gap model takes: the bead
/// surfaces must be nearly flat over the aggregate.
pub const MAX_SIZE_OVER_BEAD: f64 = 0.1;

/// Most primaries of the aggregates whose RPY drag gives `Rh/Rg` (more would cost O(N^2)).
pub const RPY_MAX_PRIMARIES: usize = 256;

/// Result of a Monte Carlo capture estimate.
#[derive(Debug, Clone, Serialize)]
pub struct CaptureEstimate {
    /// Capture probability relative to the active volume `(pi/4) d x^2`.
    pub p_s: f64,
    /// Its 95 % Wilson score interval.
    pub p_s_ci95: [f64; 2],
    /// Particle Stokes number ([`CaptureCase::stokes_number`]).
    pub stokes_number: f64,
    /// Mean over captured aggregates of the bead normal kinetic energy left when the gap at the
    /// aggregate closes to its size, over the kinetic energy of the relative speed at the start
    /// (`v_n(t_c)^2 / v^2`); 0 if none is captured.
    pub energy_share_mean: f64,
    /// Monte Carlo samples.
    pub samples: usize,
    /// Captured samples.
    pub captured: usize,
    /// Bead Stokes number of the normal approach.
    pub bead_stokes_number: f64,
    /// Wet restitution applied at contact (0 = no rebound).
    pub wet_restitution: f64,
    /// True if the centre gap closed to the aggregate size.
    pub reaches_size: bool,
    /// True if the beads reached the minimum gap (touched).
    pub contact: bool,
    /// Closest centre gap of the approach (m).
    pub closest_gap_m: f64,
    /// Normal speed when the centre gap equals x (m/s).
    pub speed_at_size_m_s: f64,
    /// Normal speed at contact (m/s; 0 if the beads stopped).
    pub impact_speed_m_s: f64,
    /// The no-displacement limit `(1 - h_f/x)^2` (0 if the beads stop before x).
    pub p_s_geometric: f64,
    /// Sampled volume over the active volume (`(1 + margin)^4` for the start at `h0 = x`
    /// without sliding).
    pub sample_volume_over_active: f64,
    /// Fraction of the captured samples that started in the outer 10 % of the sampled radius
    /// (a margin too small to hold every capturable start shows here).
    pub captured_near_margin: f64,
    /// Mean over the samples of the smallest `(h_local - x)/x` along the path (0 for the
    /// captured): a smooth functional of the trajectories, for the time-step convergence.
    pub closest_approach_mean: f64,
    /// The aggregate.
    pub particle: particle::ParticleProps,
    /// Time steps of the particle phase.
    pub steps: usize,
    /// Strata of the sampling (1: plain Monte Carlo).
    pub strata: usize,
    /// Whether the precision asked for was reached (`None`: a fixed sample count).
    pub precision_met: Option<bool>,
}
