//! The engine's one-pair contact code (the pair geometry with lever arms `r - delta/2`, then
//! [`HertzMindlin::force_with_ratio`]) on a pack of lanes ([`LaneMath`]): the same operations in
//! the same order, branches as lane selections, so every lane gets the one-pair numbers to the
//! last bit. One body for both batched kernels: four unbonded pairs at a time
//! ([`super::touching`]) and the contacts of eight bonded pairs with their bonds
//! ([`super::bonded_lanes`]).

use super::HertzMindlin;
use crate::dem::lanes::{add, cross, dot, each3, neg, scale, select_v, sub, times, LaneMath, V};

/// One pack of sphere pairs as the contact (and the bond kernel) reads them.
#[derive(Clone, Copy)]
pub struct Pair<L> {
    /// Centre distance `|x_i - x_j|` (m).
    pub r: L,
    /// Unit normal `(x_i - x_j) / r`.
    pub n: V<L>,
    /// Radius of i (m).
    pub r_i: L,
    /// Radius of j (m).
    pub r_j: L,
    /// Mass of i (kg).
    pub m_i: L,
    /// Mass of j (kg).
    pub m_j: L,
    /// Velocity of i minus velocity of j (m/s).
    pub v_rel: V<L>,
    /// Angular velocity of i (rad/s).
    pub omega_i: V<L>,
    /// Angular velocity of j (rad/s).
    pub omega_j: V<L>,
}

/// What the contact of a pack of pairs in contact gives.
#[derive(Clone, Copy)]
pub struct PairContact<L> {
    /// Force on i (N).
    pub force: V<L>,
    /// `n x Ft` (N): the torques are `-(r_i - delta/2)` and `-(r_j - delta/2)` times it.
    pub n_cross_ft: V<L>,
    /// Half the overlap (m).
    pub half_delta: L,
    /// Tangential displacement after the step (m).
    pub shear: V<L>,
    /// Tangential stiffness after the step (N/m).
    pub kt: L,
    /// Elastic energy of the contact (J).
    pub elastic: L,
    /// Energy dissipated in the step (J); zero without `ENERGY`.
    pub dissipated: L,
    /// History artifact of the step (J), see [`super::hertz_mindlin::ContactForce`]; zero
    /// without `ENERGY`.
    pub artifact: L,
}

/// Per-lane damping and sizes of a pack of contacts, where they are not the law's own.
#[derive(Clone, Copy)]
pub struct LaneParams<L> {
    /// `beta_e` of each contact (-): [`HertzMindlin::beta`] splat, or each contact's own (a
    /// restitution set at its onset).
    pub beta: L,
    /// Every sphere alike: the effective radius (m) and mass (kg) `r r / (r + r)`,
    /// `m m / (m + m)` computed once (the same numbers as per pair); `None` computes them per
    /// pair.
    pub uniform: Option<(f64, f64)>,
}

impl<L: LaneMath> LaneParams<L> {
    /// The law's own `beta` for every lane, sizes per pair.
    #[inline(always)]
    pub fn of_law(contact: &HertzMindlin) -> Self {
        Self {
            beta: L::splat(contact.beta),
            uniform: None,
        }
    }
}

/// The contact of pairs `p` in contact, with stored tangential displacement `shear0` (m) and
/// the stiffness `kt0` (N/m) it was stored with, for a step of `dt` seconds; `t_over_n` is
/// [`HertzMindlin::damping_ratio_t_over_n`], `lp` the damping and sizes per lane. Lanes outside
/// `valid` may hold anything (their results are dropped; they only decide nothing). Without
/// `ENERGY` the dissipated energy and the history artifact are not computed; forces, elastic
/// energies and histories are the same either way.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub fn hertz_mindlin<L: LaneMath, const ENERGY: bool>(
    contact: &HertzMindlin,
    t_over_n: f64,
    p: &Pair<L>,
    shear0: &V<L>,
    kt0: L,
    lp: LaneParams<L>,
    dt: f64,
    valid: L::Mask,
) -> PairContact<L> {
    let zero = L::splat(0.0);
    // The pair geometry.
    let rs = p.r_i + p.r_j;
    let (r, n) = (p.r, p.n);
    let delta = rs - r;
    let (r_eff, m_eff) = match lp.uniform {
        Some((re, me)) => (L::splat(re), L::splat(me)),
        None => (p.r_i * p.r_j / rs, p.m_i * p.m_j / (p.m_i + p.m_j)),
    };
    let half = L::splat(0.5);
    let half_delta = half * (rs - r);
    let w_lever = add(
        &scale(p.r_i - half_delta, &p.omega_i),
        &scale(p.r_j - half_delta, &p.omega_j),
    );

    // `force_with_ratio`.
    let sqrt_rd = (r_eff * delta).sqrt();
    let kn = L::splat(4.0 / 3.0 * contact.y_eff) * sqrt_rd;
    let kt = L::splat(8.0 * contact.g_eff) * sqrt_rd;
    let sn = L::splat(2.0 * contact.y_eff) * sqrt_rd;
    let c = L::splat(-2.0 * (5.0f64 / 6.0).sqrt()) * lp.beta;
    let gamma_n = c * (sn * m_eff).sqrt();
    let gamma_t = gamma_n * L::splat(t_over_n);
    let vn = dot(&p.v_rel, &n);
    let mut fn_mag = kn * delta - gamma_n * vn;
    if contact.limit_force {
        fn_mag = L::select(fn_mag.lt(zero), zero, fn_mag);
    }
    let vt = sub(&p.v_rel, &scale(vn, &n));
    let vtr = sub(&vt, &cross(&w_lever, &n));
    let dt = L::splat(dt);
    let mut artifact = if ENERGY {
        half * dot(shear0, shear0) * (kt0 - kt)
    } else {
        zero
    };
    // A run setup (`history_frozen`) reads the stored displacement as it is.
    let frozen = contact.history_frozen;
    let ds = times(&vtr, if frozen { zero } else { dt });
    let shear = add(shear0, &ds);
    let before = if ENERGY { dot(&shear, &shear) } else { zero };
    let shear = if frozen {
        shear
    } else {
        sub(&shear, &scale(dot(&shear, &n), &n))
    };
    let shrsq = dot(&shear, &shear);
    if ENERGY {
        artifact = artifact + half * kt * (before - shrsq);
    }
    let ft = scale(neg(kt), &shear);
    let ft_friction = L::splat(contact.friction) * fn_mag.abs();
    let dissipated = if ENERGY { gamma_n * vn * vn * dt } else { zero };
    // Coulomb cut.
    let cut = (kt * kt * shrsq).gt(ft_friction * ft_friction);
    // No cut: tangential damping.
    let ft_free = sub(&ft, &scale(gamma_t, &vtr));
    let dis_free = if ENERGY {
        dissipated + gamma_t * dot(&vtr, &vtr) * dt
    } else {
        zero
    };
    let (ft, shear, dissipated) = if !L::any(L::both(cut, valid)) {
        (ft_free, shear, dis_free)
    } else {
        let no_shear = shrsq.eq(zero);
        let ft_cut = times(&ft, ft_friction / (kt * shrsq.sqrt()));
        let ft_cut = select_v(no_shear, &V([zero; 3]), &ft_cut);
        let shear_cut = each3!(c => L::select(no_shear, shear.0[c], neg(ft_cut.0[c]) / kt));
        let dissipated = if ENERGY {
            let uncut_minus_cut = sub(&shear, &shear_cut);
            let dis_cut = dissipated
                + (half * kt * (shrsq - dot(&shear_cut, &shear_cut))
                    - half * kt * dot(&ds, &uncut_minus_cut));
            L::select(cut, dis_cut, dis_free)
        } else {
            dissipated
        };
        (
            select_v(cut, &ft_cut, &ft_free),
            select_v(cut, &shear_cut, &shear),
            dissipated,
        )
    };
    let elastic = L::splat(0.4) * kn * delta * delta + half * kt * dot(&shear, &shear);
    // A run setup leaves the stored displacement and stiffness as they were.
    let (shear, kt) = if frozen { (*shear0, kt0) } else { (shear, kt) };
    PairContact {
        force: add(&scale(fn_mag, &n), &ft),
        n_cross_ft: cross(&n, &ft),
        half_delta,
        shear,
        kt,
        elastic,
        dissipated,
        artifact,
    }
}
