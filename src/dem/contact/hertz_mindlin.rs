//! Hertz-Mindlin contact with tangential history, as LIGGGHTS `pair_style gran model hertz
//! tangential history` computes it (formulas in shared/reference/liggghts/BOND_GRAN.md), so a
//! comparison with LIGGGHTS is one to one:
//!
//! `kn = 4/3 Y* sqrt(R* delta)`, `kt = 8 G* sqrt(R* delta)`, damping
//! `gamma = -2 sqrt(5/6) beta_e sqrt(S m*)` with `S = 2 Y* sqrt(R* delta)` (normal) or
//! `8 G* sqrt(R* delta)` (tangential), `beta_e = ln e / sqrt(ln^2 e + pi^2)`; the tangential
//! spring acts on the accumulated tangential displacement (projected onto the tangent plane every
//! step) and is capped at `mu |Fn|` (Coulomb), where the damping is dropped.

use nalgebra::Vector3;

/// Material and model constants of a Hertz-Mindlin contact between two like materials.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct HertzMindlin {
    /// Effective Young's modulus Y* (Pa).
    pub y_eff: f64,
    /// Effective shear modulus G* (Pa).
    pub g_eff: f64,
    /// beta_e from the restitution coefficient (<= 0).
    pub beta: f64,
    /// Coulomb friction coefficient.
    pub friction: f64,
    /// Clamp a negative (attractive) normal force to zero (LIGGGHTS `limitForce on`; off by
    /// default there, and here).
    pub limit_force: bool,
    /// The forces of a LIGGGHTS run setup: the stored tangential displacement is read as it
    /// is (not advanced by the step, not turned onto the tangent plane, not cut by Coulomb)
    /// and left unchanged, as LIGGGHTS's pair and wall styles do while `update->setupflag`.
    #[serde(default)]
    pub history_frozen: bool,
    /// A sphere-sphere contact that ends keeps its tangential displacement while the pair
    /// stays in the neighbour list, and a new contact of the pair starts from it: LIGGGHTS
    /// 3.8's behaviour with the default `contact_distance_factor` 1 (its pair style resets a
    /// history only for pairs closer than that factor times the radii sum without touching,
    /// which then never happens). Off: a new contact starts from zero.
    #[serde(default)]
    pub keep_ended_history: bool,
}

/// Relative kinematics of a contact: unit normal from j to i, overlap, radii and velocities.
#[derive(Debug, Clone, Copy)]
pub struct PairGeometry {
    /// Unit normal pointing from j to i.
    pub n: Vector3<f64>,
    /// Overlap delta (m), > 0 in contact.
    pub delta: f64,
    /// Effective radius R* (m).
    pub r_eff: f64,
    /// Effective mass m* (kg).
    pub m_eff: f64,
    /// Relative velocity v_i - v_j (m/s).
    pub v_rel: Vector3<f64>,
    /// `r_i omega_i + r_j omega_j` (m/s), the lever-arm weighted angular velocities.
    pub w_lever: Vector3<f64>,
}

/// History of one contact: the accumulated tangential displacement and the tangential
/// stiffness it was last stored with.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct ContactHistory {
    /// Tangential displacement (m).
    pub shear: Vector3<f64>,
    /// Tangential stiffness at the last update (N/m).
    pub kt: f64,
}

impl ContactHistory {
    /// Energy stored in the tangential spring (J).
    #[inline]
    pub fn energy(&self) -> f64 {
        0.5 * self.kt * self.shear.norm_squared()
    }

    /// True for a contact with history.
    #[inline]
    pub fn is_active(&self) -> bool {
        self.kt > 0.0 || self.shear.norm_squared() > 0.0
    }
}

/// Force on particle i (N) from one contact, and the tangential force alone (for torques).
#[derive(Debug, Clone, Copy)]
pub struct ContactForce {
    /// Total force on i (normal + tangential).
    pub force: Vector3<f64>,
    /// Tangential part on i.
    pub tangential: Vector3<f64>,
    /// Signed normal force magnitude (N).
    pub normal: f64,
    /// Elastic energy in the springs: normal `2/5 kn delta^2` plus tangential `kt |s|^2 / 2` (J).
    pub elastic_energy: f64,
    /// Energy dissipated in this step (J): viscous damping `gamma v^2 dt` and the spring energy
    /// lost when the Coulomb limit cuts the tangential displacement.
    pub dissipated: f64,
    /// Energy the incremental tangential spring lost (J, negative = gained) in this step without
    /// work by the spheres: to the projection of its displacement onto the rotated tangent plane
    /// and to its stiffness `kt ~ sqrt(delta)` changing with the overlap. A known
    /// non-conservative feature of the history model, kept apart in the energy budget.
    pub history_artifact: f64,
}

/// The normal part of a Hertz contact at overlap `delta` (m): `sqrt(R* delta)` (m), the
/// stiffness `kn = 4/3 Y* sqrt(R* delta)` (N/m) and the damping
/// `gamma_n = -2 sqrt(5/6) beta sqrt(2 Y* sqrt(R* delta) m*)` (kg/s; `beta <= 0`).
#[derive(Debug, Clone, Copy)]
pub struct HertzNormal {
    /// `sqrt(R* delta)` (m).
    pub sqrt_rd: f64,
    /// Normal stiffness (N/m).
    pub kn: f64,
    /// Normal damping coefficient (kg/s).
    pub gamma_n: f64,
}

impl HertzNormal {
    /// The coefficients for Y* (Pa), R* (m), m* (kg), beta and the overlap `delta` (m).
    #[inline(always)]
    pub fn at(y_eff: f64, r_eff: f64, m_eff: f64, beta: f64, delta: f64) -> Self {
        let sqrt_rd = (r_eff * delta).sqrt();
        let sn = 2.0 * y_eff * sqrt_rd;
        HertzNormal {
            sqrt_rd,
            kn: 4.0 / 3.0 * y_eff * sqrt_rd,
            gamma_n: -2.0 * (5.0f64 / 6.0).sqrt() * beta * (sn * m_eff).sqrt(),
        }
    }
}

/// `beta_e = ln e / sqrt(ln^2 e + pi^2)` of a restitution coefficient `e` (LIGGGHTS; 0 for
/// `e >= 1`, and `e` below 1e-12 taken as 1e-12).
#[inline]
pub fn beta_of_restitution(e: f64) -> f64 {
    if e >= 1.0 {
        return 0.0;
    }
    let le = e.max(1e-12).ln();
    le / (le * le + std::f64::consts::PI.powi(2)).sqrt()
}

impl HertzMindlin {
    /// Like materials: Young's modulus (Pa), Poisson ratio, restitution, friction.
    pub fn new(youngs_pa: f64, poisson: f64, restitution: f64, friction: f64) -> Self {
        let y_eff = youngs_pa / (2.0 * (1.0 - poisson * poisson));
        let g_eff = youngs_pa / (4.0 * (2.0 - poisson) * (1.0 + poisson));
        Self {
            y_eff,
            g_eff,
            beta: beta_of_restitution(restitution),
            friction,
            limit_force: false,
            history_frozen: false,
            keep_ended_history: false,
        }
    }

    /// A sphere-wall contact of the same material: the wall is rigid of the same modulus, as in
    /// LIGGGHTS `fix wall/gran` with one material (Y* and G* as for two like spheres).
    pub fn wall(&self) -> Self {
        *self
    }

    /// Rayleigh time of a sphere of radius `r_m` and density `rho` (s): the usual DEM time-step
    /// scale for Hertz contacts, `pi r sqrt(rho/G) / (0.1631 nu + 0.8766)`.
    pub fn rayleigh_time(youngs_pa: f64, poisson: f64, r_m: f64, rho: f64) -> f64 {
        let g = youngs_pa / (2.0 * (1.0 + poisson));
        std::f64::consts::PI * r_m * (rho / g).sqrt() / (0.1631 * poisson + 0.8766)
    }

    /// `sqrt(4 G*/Y*)`, the ratio of the tangential to the normal damping coefficient: a
    /// constant of the material, for [`HertzMindlin::force_with_ratio`].
    #[inline]
    pub fn damping_ratio_t_over_n(&self) -> f64 {
        (4.0 * self.g_eff / self.y_eff).sqrt()
    }

    /// Computes the contact force on i and updates the contact's history.
    #[inline]
    pub fn force(&self, g: &PairGeometry, hist: &mut ContactHistory, dt: f64) -> ContactForce {
        self.force_with_ratio(g, hist, dt, self.damping_ratio_t_over_n())
    }

    /// [`HertzMindlin::force`] with `t_over_n` = [`HertzMindlin::damping_ratio_t_over_n`]
    /// computed once by the caller for many contacts (the same numbers, one square root and one
    /// division less per contact).
    #[inline(always)]
    pub fn force_with_ratio(
        &self,
        g: &PairGeometry,
        hist: &mut ContactHistory,
        dt: f64,
        t_over_n: f64,
    ) -> ContactForce {
        self.force_with_beta(self.beta, g, hist, dt, t_over_n)
    }

    /// [`HertzMindlin::force_with_ratio`] with the damping `beta` of this one contact in place
    /// of the law's (a per-contact restitution, as the mill's wet restitution sets at onset).
    /// What the caller does not read (energies) is dropped by the inlining.
    #[inline(always)]
    pub fn force_with_beta(
        &self,
        beta: f64,
        g: &PairGeometry,
        hist: &mut ContactHistory,
        dt: f64,
        t_over_n: f64,
    ) -> ContactForce {
        let shear = &mut hist.shear;
        let normal = HertzNormal::at(self.y_eff, g.r_eff, g.m_eff, beta, g.delta);
        let (sqrt_rd, kn, gamma_n) = (normal.sqrt_rd, normal.kn, normal.gamma_n);
        let kt = 8.0 * self.g_eff * sqrt_rd;
        // St = 8 G* sqrt(R* delta) = Sn 4 G*/Y*: one square root less per contact.
        let gamma_t = gamma_n * t_over_n;
        let vn = g.v_rel.dot(&g.n);
        let mut fn_mag = kn * g.delta - gamma_n * vn;
        if self.limit_force && fn_mag < 0.0 {
            fn_mag = 0.0;
        }
        // Tangential velocity of the contact points: v_t - (r_i w_i + r_j w_j) x n.
        let vt = g.v_rel - vn * g.n;
        let vtr = vt - g.w_lever.cross(&g.n);
        // Stiffness change at the old displacement, then the step's increment, then the
        // projection onto the tangent plane (LIGGGHTS's order).
        if self.history_frozen {
            return self.setup_force(g, hist, kn, kt, fn_mag, gamma_t, vtr);
        }
        let mut history_artifact = 0.5 * shear.norm_squared() * (hist.kt - kt);
        let ds = vtr * dt;
        *shear += ds;
        let before = shear.norm_squared();
        *shear -= shear.dot(&g.n) * g.n;
        history_artifact += 0.5 * kt * (before - shear.norm_squared());
        hist.kt = kt;
        let mut ft = -kt * *shear;
        let ft_friction = self.friction * fn_mag.abs();
        let shrsq = shear.norm_squared();
        let mut dissipated = gamma_n * vn * vn * dt;
        if kt * kt * shrsq > ft_friction * ft_friction {
            let uncut = *shear;
            if shrsq != 0.0 {
                ft *= ft_friction / (kt * shrsq.sqrt());
                *shear = -ft / kt;
            } else {
                ft = Vector3::zeros();
            }
            // Friction: the spring energy the cut removes, less what the spheres did not put in
            // because the force they felt over the step (the mean of the last and this step's,
            // as velocity Verlet applies them) was the cut one.
            dissipated +=
                0.5 * kt * (shrsq - shear.norm_squared()) - 0.5 * kt * ds.dot(&(uncut - *shear));
        } else {
            ft -= gamma_t * vtr;
            dissipated += gamma_t * vtr.norm_squared() * dt;
        }
        ContactForce {
            force: fn_mag * g.n + ft,
            tangential: ft,
            normal: fn_mag,
            elastic_energy: 0.4 * kn * g.delta * g.delta + 0.5 * kt * hist.shear.norm_squared(),
            dissipated,
            history_artifact,
        }
    }

    /// The force of a run setup ([`HertzMindlin::history_frozen`]): from the stored
    /// displacement as it is, Coulomb's cut applied to the force only.
    #[allow(clippy::too_many_arguments)]
    #[cold]
    fn setup_force(
        &self,
        g: &PairGeometry,
        hist: &ContactHistory,
        kn: f64,
        kt: f64,
        fn_mag: f64,
        gamma_t: f64,
        vtr: Vector3<f64>,
    ) -> ContactForce {
        let mut ft = -kt * hist.shear;
        let ft_friction = self.friction * fn_mag.abs();
        let shrsq = hist.shear.norm_squared();
        if kt * kt * shrsq > ft_friction * ft_friction {
            ft = if shrsq != 0.0 {
                ft * (ft_friction / (kt * shrsq.sqrt()))
            } else {
                Vector3::zeros()
            };
        } else {
            ft -= gamma_t * vtr;
        }
        ContactForce {
            force: fn_mag * g.n + ft,
            tangential: ft,
            normal: fn_mag,
            elastic_energy: 0.4 * kn * g.delta * g.delta + 0.5 * kt * shrsq,
            dissipated: 0.0,
            history_artifact: 0.0,
        }
    }
}
