//! The Hertz-Mindlin contact of bonded pairs on the bond kernel's eight lanes
//! ([`crate::dem::lanes8::F`]): the bond kernel (`bond::gran_lanes`) has already gathered both
//! spheres and computed the centre distance and the normal, so the contact of the same pair
//! costs only its own arithmetic. The operations are those of the engine's one-pair code (the
//! pair geometry, then [`HertzMindlin::force_with_ratio`]) in the same order, so every pair
//! gets the numbers of [`super::hertz_lanes`] and of the one-pair code to the last bit.

use super::HertzMindlin;
use crate::dem::lanes::{add, cross, dot, neg, scale, sub, times, V};
use crate::dem::lanes8::{load, load_v, select, store_v, F, M, WIDTH};

/// The contact histories of a block of bonded pairs, one array per component (lane `k` is the
/// block's bond `k`).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
#[repr(C, align(64))]
pub struct ContactBlock {
    /// Tangential displacement (m).
    pub shear: [[f64; WIDTH]; 3],
    /// Tangential stiffness at the last update (N/m).
    pub kt: [f64; WIDTH],
}

/// What a block of bonded pairs shares with its contacts, already in lanes.
#[derive(Clone, Copy)]
pub struct PairLanes {
    /// Position of i minus position of j (m).
    pub d: V<F>,
    /// `|d|` (m).
    pub r: F,
    /// `d / |d|`.
    pub n: V<F>,
    /// Velocity of i minus velocity of j (m/s).
    pub v_rel: V<F>,
    /// Angular velocities of i and j (rad/s).
    pub omega_i: V<F>,
    /// Angular velocity of j (rad/s).
    pub omega_j: V<F>,
    /// Radii of i and j (m).
    pub r_i: F,
    /// Radius of j (m).
    pub r_j: F,
    /// Masses of i and j (kg).
    pub m_i: F,
    /// Mass of j (kg).
    pub m_j: F,
}

/// The contact forces of a block, in lanes (zero where the spheres do not touch).
#[derive(Clone, Copy)]
pub struct ContactLanes {
    /// Force on i (N).
    pub force: V<F>,
    /// Torque on i (N m): `-(r_i - delta/2) n x Ft`.
    pub torque_i: V<F>,
    /// Torque on j (N m): `-(r_j - delta/2) n x Ft`.
    pub torque_j: V<F>,
    /// Elastic energy of the contact (J).
    pub elastic: F,
    /// Energy dissipated in the step (J).
    pub dissipated: F,
    /// History artifact of the step (J), see [`super::hertz_mindlin::ContactForce`]; for a
    /// contact that ended, what its tangential spring still held.
    pub artifact: F,
    /// Lanes whose spheres touch.
    pub touching: M,
}

/// Evaluates the contacts of the lanes in `on` for a step of `dt` seconds, updates their
/// histories `hist` (reset where the spheres no longer touch) and returns the forces; lanes not
/// in `on` get zeros and keep their history. `t_over_n` is
/// [`HertzMindlin::damping_ratio_t_over_n`].
#[inline(always)]
pub fn contact_lanes(
    contact: &HertzMindlin,
    t_over_n: f64,
    p: &PairLanes,
    on: M,
    hist: &mut ContactBlock,
    dt: f64,
) -> ContactLanes {
    let rs = p.r_i + p.r_j;
    let r2 = dot(&p.d, &p.d);
    // The one-pair code's test `r2 >= rs^2` for apart (NaN counts as touching).
    let touching = r2.cmp_nge(rs * rs).and(on);
    let ended = on.and(touching.not());
    let shear0 = load_v(&hist.shear);
    let hist_kt = load(&hist.kt);
    let zero_v = V([F::ZERO; 3]);
    let half = F::splat(0.5);
    // A contact that ended loses whatever its tangential spring held (`is_active`, `energy`).
    let s2 = dot(&shear0, &shear0);
    let active = hist_kt.cmp_gt(F::ZERO).or(s2.cmp_gt(F::ZERO));
    let lost = active.blend(half * hist_kt * s2, F::ZERO);
    if touching.bits() == 0 {
        store_v(&mut hist.shear, &zero_v, ended);
        hist.kt = ended.blend(F::ZERO, hist_kt).to_array();
        return ContactLanes {
            force: zero_v,
            torque_i: zero_v,
            torque_j: zero_v,
            elastic: F::ZERO,
            dissipated: F::ZERO,
            artifact: ended.blend(lost, F::ZERO),
            touching,
        };
    }

    // The pair geometry.
    let (r, n) = (p.r, p.n);
    let delta = rs - r;
    let r_eff = p.r_i * p.r_j / rs;
    let m_eff = p.m_i * p.m_j / (p.m_i + p.m_j);
    let half_delta = half * (rs - r);
    let w_lever = add(
        &scale(p.r_i - half_delta, &p.omega_i),
        &scale(p.r_j - half_delta, &p.omega_j),
    );

    // `force_with_ratio`.
    let sqrt_rd = (r_eff * delta).sqrt();
    let kn = F::splat(4.0 / 3.0 * contact.y_eff) * sqrt_rd;
    let kt = F::splat(8.0 * contact.g_eff) * sqrt_rd;
    let sn = F::splat(2.0 * contact.y_eff) * sqrt_rd;
    let c = F::splat(-2.0 * (5.0f64 / 6.0).sqrt() * contact.beta);
    let gamma_n = c * (sn * m_eff).sqrt();
    let gamma_t = gamma_n * F::splat(t_over_n);
    let vn = dot(&p.v_rel, &n);
    let mut fn_mag = kn * delta - gamma_n * vn;
    if contact.limit_force {
        fn_mag = fn_mag.cmp_lt(F::ZERO).blend(F::ZERO, fn_mag);
    }
    let vt = sub(&p.v_rel, &scale(vn, &n));
    let vtr = sub(&vt, &cross(&w_lever, &n));
    let dt = F::splat(dt);
    let mut artifact = half * dot(&shear0, &shear0) * (hist_kt - kt);
    let ds = times(&vtr, dt);
    let shear = add(&shear0, &ds);
    let before = dot(&shear, &shear);
    let shear = sub(&shear, &scale(dot(&shear, &n), &n));
    let shrsq = dot(&shear, &shear);
    artifact = artifact + half * kt * (before - shrsq);
    let ft = scale(neg(kt), &shear);
    let ft_friction = F::splat(contact.friction) * fn_mag.abs();
    let dissipated = gamma_n * vn * vn * dt;
    // Coulomb cut.
    let cut = (kt * kt * shrsq).cmp_gt(ft_friction * ft_friction);
    // No cut: tangential damping.
    let ft_free = sub(&ft, &scale(gamma_t, &vtr));
    let dis_free = dissipated + gamma_t * dot(&vtr, &vtr) * dt;
    let (ft, shear, dissipated) = if cut.and(touching).bits() == 0 {
        (ft_free, shear, dis_free)
    } else {
        let no_shear = shrsq.cmp_eq(F::ZERO);
        let ft_cut = times(&ft, ft_friction / (kt * shrsq.sqrt()));
        let ft_cut = select(no_shear, &zero_v, &ft_cut);
        let shear_cut = V(std::array::from_fn(|c| {
            no_shear.blend(shear.0[c], neg(ft_cut.0[c]) / kt)
        }));
        let uncut_minus_cut = sub(&shear, &shear_cut);
        let dis_cut = dissipated
            + (half * kt * (shrsq - dot(&shear_cut, &shear_cut))
                - half * kt * dot(&ds, &uncut_minus_cut));
        (
            select(cut, &ft_cut, &ft_free),
            select(cut, &shear_cut, &shear),
            cut.blend(dis_cut, dis_free),
        )
    };
    let force = add(&scale(fn_mag, &n), &ft);
    let n_cross_ft = cross(&n, &ft);
    let elastic = F::splat(0.4) * kn * delta * delta + half * kt * dot(&shear, &shear);
    store_v(&mut hist.shear, &select(touching, &shear, &zero_v), on);
    hist.kt = touching.blend(kt, ended.blend(F::ZERO, hist_kt)).to_array();
    // The torques as the engine adds them: `t -= (r - delta/2) (n x Ft)`, from zero.
    let torque = |r_k: F| {
        let s = scale(r_k - half_delta, &n_cross_ft);
        V([neg(s.0[0]), neg(s.0[1]), neg(s.0[2])])
    };
    ContactLanes {
        force: select(touching, &force, &zero_v),
        torque_i: select(touching, &torque(p.r_i), &zero_v),
        torque_j: select(touching, &torque(p.r_j), &zero_v),
        elastic: touching.blend(elastic, F::ZERO),
        dissipated: touching.blend(dissipated, F::ZERO),
        artifact: touching.blend(artifact, ended.blend(lost, F::ZERO)),
        touching,
    }
}
