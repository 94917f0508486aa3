//! The Hertz-Mindlin contact of bonded pairs on the bond kernel's eight lanes
//! ([`crate::dem::lanes8::F`]): the bond kernel (`bond::gran_lanes`) has already gathered both
//! spheres and computed the centre distance and the normal, so the contact of the same pair
//! costs only its own arithmetic ([`super::lane_law`], the engine's one-pair code on lanes), so
//! every pair gets the numbers of the one-pair code to the last bit.

use super::lane_law::{hertz_mindlin, Pair};
use super::HertzMindlin;
use crate::dem::lanes::{dot, neg, scale, V};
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
    p: &Pair<F>,
    r2: F,
    on: M,
    hist: &mut ContactBlock,
    dt: f64,
) -> ContactLanes {
    let rs = p.r_i + p.r_j;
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

    let c = hertz_mindlin::<F, true>(contact, t_over_n, p, &shear0, hist_kt, dt, touching);
    let (shear, half_delta, n_cross_ft) = (c.shear, c.half_delta, c.n_cross_ft);
    store_v(&mut hist.shear, &select(touching, &shear, &zero_v), on);
    hist.kt = touching
        .blend(c.kt, ended.blend(F::ZERO, hist_kt))
        .to_array();
    // The torques as the engine adds them: `t -= (r - delta/2) (n x Ft)`, from zero.
    let torque = |r_k: F| {
        let s = scale(r_k - half_delta, &n_cross_ft);
        V([neg(s.0[0]), neg(s.0[1]), neg(s.0[2])])
    };
    ContactLanes {
        force: select(touching, &c.force, &zero_v),
        torque_i: select(touching, &torque(p.r_i), &zero_v),
        torque_j: select(touching, &torque(p.r_j), &zero_v),
        elastic: touching.blend(c.elastic, F::ZERO),
        dissipated: touching.blend(c.dissipated, F::ZERO),
        artifact: touching.blend(c.artifact, ended.blend(lost, F::ZERO)),
        touching,
    }
}
