//! Sphere-sphere Hertz-Mindlin contacts four pairs at a time: the operations of the engine's
//! one-pair code (the pair geometry, then [`HertzMindlin::force_with_ratio`]) in the same order
//! on `f64x4` lanes ([`crate::dem::lanes`]), the branches (contact or not, Coulomb cut or not)
//! as lane selections, so every pair gets the same numbers to the last bit.

use super::{ContactHistory, HertzMindlin};
use crate::dem::lanes::{add, cross, dot, neg, scale, sub, times, V};
use nalgebra::Vector3;
use wide::{f64x4 as F, CmpEq, CmpGt, CmpLt};

/// Pairs evaluated at once.
pub const PAIR_LANES: usize = 4;

/// What one sphere-sphere pair contributes in a step.
#[derive(Debug, Clone, Copy, Default)]
pub struct PairOut {
    /// Force on i (N).
    pub force: Vector3<f64>,
    /// Half the overlap (m): the lever arms are `r - delta/2`.
    pub half_delta: f64,
    /// `n x Ft` (N): torques are `-(r_i - delta/2)` and `-(r_j - delta/2)` times it.
    pub n_cross_ft: Vector3<f64>,
    /// Elastic energy of the contact (J).
    pub elastic: f64,
    /// Energy dissipated in the step (J).
    pub dissipated: f64,
    /// History artifact of the step (J), see [`super::hertz_mindlin::ContactForce`].
    pub artifact: f64,
    /// False when the spheres do not touch (then only `artifact` is set).
    pub touching: bool,
}

/// The sphere state a contact reads (m, m/s, rad/s, m, kg).
#[derive(Debug, Clone, Copy)]
pub struct PairSpheres<'a> {
    /// Centre positions (m).
    pub pos: &'a [Vector3<f64>],
    /// Velocities (m/s).
    pub vel: &'a [Vector3<f64>],
    /// Angular velocities (rad/s).
    pub omega: &'a [Vector3<f64>],
    /// Radii (m).
    pub radius: &'a [f64],
    /// Masses (kg).
    pub mass: &'a [f64],
}

/// What a contact reads of one pair.
#[derive(Clone, Copy)]
struct Ends {
    d: [f64; 3],
    v: [f64; 3],
    oi: [f64; 3],
    oj: [f64; 3],
    ri: f64,
    rj: f64,
    mi: f64,
    mj: f64,
    shear: [f64; 3],
    kt: f64,
}

#[inline(always)]
fn gather(s: &PairSpheres<'_>, (i, j): (u32, u32), h: &ContactHistory) -> Ends {
    let (a, b) = (i as usize, j as usize);
    let (pa, pb, va, vb) = (&s.pos[a], &s.pos[b], &s.vel[a], &s.vel[b]);
    Ends {
        d: [pa.x - pb.x, pa.y - pb.y, pa.z - pb.z],
        v: [va.x - vb.x, va.y - vb.y, va.z - vb.z],
        oi: s.omega[a].into(),
        oj: s.omega[b].into(),
        ri: s.radius[a],
        rj: s.radius[b],
        mi: s.mass[a],
        mj: s.mass[b],
        shear: h.shear.into(),
        kt: h.kt,
    }
}

/// Pairs per call of [`pair_group`] at most.
pub const PAIR_GROUP: usize = 256;

/// Evaluates `pairs` (at most [`PAIR_GROUP`]) with their histories `hist` (updated; reset where
/// the spheres no longer touch) for a step of `dt` seconds; `t_over_n` is
/// [`HertzMindlin::damping_ratio_t_over_n`]. `out[k]` (as many as pairs) is pair k's
/// contribution. The pairs in contact are evaluated [`PAIR_LANES`] at a time. Without
/// `ENERGY` the energies of the touching pairs (`elastic`, `dissipated`, `artifact`) are not
/// computed (zero); forces, torques and histories are the same either way.
#[inline(always)]
pub fn pair_group<const ENERGY: bool>(
    contact: &HertzMindlin,
    t_over_n: f64,
    s: &PairSpheres<'_>,
    pairs: &[(u32, u32)],
    hist: &mut [ContactHistory],
    dt: f64,
    out: &mut [PairOut],
) {
    assert!(pairs.len() <= PAIR_GROUP && hist.len() == pairs.len() && out.len() == pairs.len());
    let mut touching = [0u16; PAIR_GROUP];
    let mut count = 0;
    for (k, &(i, j)) in pairs.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        let d = s.pos[i] - s.pos[j];
        let rs = s.radius[i] + s.radius[j];
        // The one-pair code's test (NaN counts as touching).
        if d.norm_squared() >= rs * rs {
            out[k] = ended(&mut hist[k]);
        } else {
            touching[count] = k as u16;
            count += 1;
        }
    }
    for idx in touching[..count].chunks(PAIR_LANES) {
        touching_block::<ENERGY>(contact, t_over_n, s, pairs, hist, idx, dt, out);
    }
}

/// Evaluates the pairs `idx` (1 to [`PAIR_LANES`] indices into `pairs`, all in contact).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn touching_block<const ENERGY: bool>(
    contact: &HertzMindlin,
    t_over_n: f64,
    s: &PairSpheres<'_>,
    pairs: &[(u32, u32)],
    hist: &mut [ContactHistory],
    idx: &[u16],
    dt: f64,
    out: &mut [PairOut],
) {
    let count = idx.len();
    // Lanes past the last pair repeat it (their results are dropped).
    let at = |k: usize| idx[k.min(count - 1)] as usize;
    let (k0, k1, k2, k3) = (at(0), at(1), at(2), at(3));
    let e = [
        gather(s, pairs[k0], &hist[k0]),
        gather(s, pairs[k1], &hist[k1]),
        gather(s, pairs[k2], &hist[k2]),
        gather(s, pairs[k3], &hist[k3]),
    ];
    let lanes = |f: &dyn Fn(&Ends) -> f64| F::new([f(&e[0]), f(&e[1]), f(&e[2]), f(&e[3])]);
    let lanes_v = |f: &dyn Fn(&Ends) -> &[f64; 3]| {
        V([
            F::new([f(&e[0])[0], f(&e[1])[0], f(&e[2])[0], f(&e[3])[0]]),
            F::new([f(&e[0])[1], f(&e[1])[1], f(&e[2])[1], f(&e[3])[1]]),
            F::new([f(&e[0])[2], f(&e[1])[2], f(&e[2])[2], f(&e[3])[2]]),
        ])
    };
    let d = lanes_v(&|e| &e.d);
    let (ri, rj) = (lanes(&|e| e.ri), lanes(&|e| e.rj));
    let r2 = dot(&d, &d);
    let rs = ri + rj;
    let v_rel = lanes_v(&|e| &e.v);
    let (omega_i, omega_j) = (lanes_v(&|e| &e.oi), lanes_v(&|e| &e.oj));
    let (mi, mj) = (lanes(&|e| e.mi), lanes(&|e| e.mj));
    let shear0 = lanes_v(&|e| &e.shear);
    let hist_kt = lanes(&|e| e.kt);

    // The pair geometry.
    let r = r2.sqrt();
    let n = times(&d, F::ONE / r);
    let delta = rs - r;
    let r_eff = ri * rj / rs;
    let m_eff = mi * mj / (mi + mj);
    let half_delta = F::splat(0.5) * (rs - r);
    let w_lever = add(
        &scale(ri - half_delta, &omega_i),
        &scale(rj - half_delta, &omega_j),
    );

    // `force_with_ratio`.
    let sqrt_rd = (r_eff * delta).sqrt();
    let kn = F::splat(4.0 / 3.0 * contact.y_eff) * sqrt_rd;
    let kt = F::splat(8.0 * contact.g_eff) * sqrt_rd;
    let sn = F::splat(2.0 * contact.y_eff) * sqrt_rd;
    let c = F::splat(-2.0 * (5.0f64 / 6.0).sqrt() * contact.beta);
    let gamma_n = c * (sn * m_eff).sqrt();
    let gamma_t = gamma_n * F::splat(t_over_n);
    let vn = dot(&v_rel, &n);
    let mut fn_mag = kn * delta - gamma_n * vn;
    if contact.limit_force {
        fn_mag = fn_mag.cmp_lt(F::ZERO).blend(F::ZERO, fn_mag);
    }
    let vt = sub(&v_rel, &scale(vn, &n));
    let vtr = sub(&vt, &cross(&w_lever, &n));
    let dt = F::splat(dt);
    let half = F::splat(0.5);
    let mut artifact = if ENERGY {
        half * dot(&shear0, &shear0) * (hist_kt - kt)
    } else {
        F::ZERO
    };
    let ds = times(&vtr, dt);
    let shear = add(&shear0, &ds);
    let before = if ENERGY { dot(&shear, &shear) } else { F::ZERO };
    let shear = sub(&shear, &scale(dot(&shear, &n), &n));
    let shrsq = dot(&shear, &shear);
    if ENERGY {
        artifact += half * kt * (before - shrsq);
    }
    let ft = scale(neg(kt), &shear);
    let ft_friction = F::splat(contact.friction) * fn_mag.abs();
    let mut dissipated = if ENERGY {
        gamma_n * vn * vn * dt
    } else {
        F::ZERO
    };
    // Coulomb cut.
    let cut = (kt * kt * shrsq).cmp_gt(ft_friction * ft_friction);
    // No cut: tangential damping.
    let ft_free = sub(&ft, &scale(gamma_t, &vtr));
    let dis_free = if ENERGY {
        dissipated + gamma_t * dot(&vtr, &vtr) * dt
    } else {
        F::ZERO
    };
    let (ft, shear) = if cut.move_mask() == 0 {
        dissipated = dis_free;
        (ft_free, shear)
    } else {
        let no_shear = shrsq.cmp_eq(F::ZERO);
        let ft_cut = times(&ft, ft_friction / (kt * shrsq.sqrt()));
        let ft_cut = V(std::array::from_fn(|c| {
            no_shear.blend(F::ZERO, ft_cut.0[c])
        }));
        let shear_cut = V(std::array::from_fn(|c| {
            no_shear.blend(shear.0[c], neg(ft_cut.0[c]) / kt)
        }));
        if ENERGY {
            let uncut_minus_cut = sub(&shear, &shear_cut);
            let dis_cut = dissipated
                + (half * kt * (shrsq - dot(&shear_cut, &shear_cut))
                    - half * kt * dot(&ds, &uncut_minus_cut));
            dissipated = cut.blend(dis_cut, dis_free);
        }
        (
            V(std::array::from_fn(|c| {
                cut.blend(ft_cut.0[c], ft_free.0[c])
            })),
            V(std::array::from_fn(|c| {
                cut.blend(shear_cut.0[c], shear.0[c])
            })),
        )
    };
    let force = add(&scale(fn_mag, &n), &ft);
    let n_cross_ft = cross(&n, &ft);
    let elastic = if ENERGY {
        F::splat(0.4) * kn * delta * delta + half * kt * dot(&shear, &shear)
    } else {
        F::ZERO
    };

    let arr = |x: &V| [x.0[0].to_array(), x.0[1].to_array(), x.0[2].to_array()];
    let (force, n_cross_ft, shear) = (arr(&force), arr(&n_cross_ft), arr(&shear));
    let (half_delta, kt) = (half_delta.to_array(), kt.to_array());
    let (elastic, dissipated, artifact) = (
        elastic.to_array(),
        dissipated.to_array(),
        artifact.to_array(),
    );
    for (k, &p) in idx.iter().enumerate() {
        let p = p as usize;
        let v3 = |a: &[[f64; PAIR_LANES]; 3]| Vector3::new(a[0][k], a[1][k], a[2][k]);
        hist[p] = ContactHistory {
            shear: v3(&shear),
            kt: kt[k],
        };
        out[p] = PairOut {
            force: v3(&force),
            half_delta: half_delta[k],
            n_cross_ft: v3(&n_cross_ft),
            elastic: elastic[k],
            dissipated: dissipated[k],
            artifact: artifact[k],
            touching: true,
        };
    }
}

/// A pair whose spheres do not touch: whatever the tangential spring still held is lost.
#[inline(always)]
fn ended(h: &mut ContactHistory) -> PairOut {
    let out = PairOut {
        artifact: if h.is_active() { h.energy() } else { 0.0 },
        ..PairOut::default()
    };
    *h = ContactHistory::default();
    out
}
