//! Sphere-sphere Hertz-Mindlin contacts four pairs at a time: the engine's one-pair code on
//! `f64x4` lanes ([`super::lane_law`]), for the touching pairs, so every pair gets the same
//! numbers to the last bit. The lanes are a [`Pack4`] of the SIMD level in use
//! ([`crate::dem::simd::level`]).

use super::lane_law::{hertz_mindlin, Pair};
use super::{ContactHistory, HertzMindlin};
use crate::dem::lanes::{dot, times};
use crate::dem::simd::{self, load_v4, to_arrays4, Pack4};
use nalgebra::Vector3;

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
pub fn pair_group<const ENERGY: bool>(
    contact: &HertzMindlin,
    t_over_n: f64,
    s: &PairSpheres<'_>,
    pairs: &[(u32, u32)],
    hist: &mut [ContactHistory],
    dt: f64,
    out: &mut [PairOut],
) {
    struct Group<'a, 's, const ENERGY: bool> {
        contact: &'a HertzMindlin,
        t_over_n: f64,
        s: &'a PairSpheres<'s>,
        pairs: &'a [(u32, u32)],
        hist: &'a mut [ContactHistory],
        dt: f64,
        out: &'a mut [PairOut],
    }
    impl<const ENERGY: bool> simd::Kernel4 for Group<'_, '_, ENERGY> {
        #[inline(always)]
        fn run<P: Pack4>(self) {
            let g = self;
            pair_group_on::<P, ENERGY>(g.contact, g.t_over_n, g.s, g.pairs, g.hist, g.dt, g.out)
        }
    }
    simd::run4(Group::<ENERGY> {
        contact,
        t_over_n,
        s,
        pairs,
        hist,
        dt,
        out,
    })
}

/// [`pair_group`] on the pack `P`.
#[inline(always)]
fn pair_group_on<P: Pack4, const ENERGY: bool>(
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
        touching_block::<P, ENERGY>(contact, t_over_n, s, pairs, hist, idx, dt, out);
    }
}

/// Evaluates the pairs `idx` (1 to [`PAIR_LANES`] indices into `pairs`, all in contact).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn touching_block<P: Pack4, const ENERGY: bool>(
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
    // The lanes as arrays (plain f64 closures); the packs are loaded outside them.
    let lanes = |f: &dyn Fn(&Ends) -> f64| [f(&e[0]), f(&e[1]), f(&e[2]), f(&e[3])];
    let lanes_v = |f: &dyn Fn(&Ends) -> &[f64; 3]| {
        [
            [f(&e[0])[0], f(&e[1])[0], f(&e[2])[0], f(&e[3])[0]],
            [f(&e[0])[1], f(&e[1])[1], f(&e[2])[1], f(&e[3])[1]],
            [f(&e[0])[2], f(&e[1])[2], f(&e[2])[2], f(&e[3])[2]],
        ]
    };
    let d = load_v4::<P>(&lanes_v(&|e| &e.d));
    let r = dot(&d, &d).sqrt();
    let p = Pair {
        r,
        n: times(&d, P::ONE / r),
        r_i: P::new(lanes(&|e| e.ri)),
        r_j: P::new(lanes(&|e| e.rj)),
        m_i: P::new(lanes(&|e| e.mi)),
        m_j: P::new(lanes(&|e| e.mj)),
        v_rel: load_v4(&lanes_v(&|e| &e.v)),
        omega_i: load_v4(&lanes_v(&|e| &e.oi)),
        omega_j: load_v4(&lanes_v(&|e| &e.oj)),
    };
    // Every lane holds a pair in contact (the last one repeated past `count`).
    let all = P::ZERO.eq(P::ZERO);
    let (shear0, kt0) = (load_v4(&lanes_v(&|e| &e.shear)), P::new(lanes(&|e| e.kt)));
    let c = hertz_mindlin::<P, ENERGY>(contact, t_over_n, &p, &shear0, kt0, dt, all);

    let (force, n_cross_ft, shear) = (
        to_arrays4(&c.force),
        to_arrays4(&c.n_cross_ft),
        to_arrays4(&c.shear),
    );
    let (half_delta, kt) = (c.half_delta.to_array(), c.kt.to_array());
    let (elastic, dissipated, artifact) = (
        c.elastic.to_array(),
        c.dissipated.to_array(),
        c.artifact.to_array(),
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
