//! Sphere-sphere contacts of the pairs that touch, four at a time: the pair geometry of
//! [`pair_force`] (the one-pair code, kept as the reference) on four lanes (a [`Pack4`] of the
//! SIMD level in use, [`crate::dem::simd::level`]) and the contact law on lanes
//! ([`super::lane_law::hertz_mindlin`]), so every pair gets the one-pair numbers to the last bit
//! (IEEE add, mul, div, sqrt per lane; no FMA). Each contact keeps a [`ContactState`]; the
//! onset bookkeeping (the contact's own damping where an [`OnsetBeta`] sets it, onset speed)
//! stays scalar per lane: onsets are a few per cent of the contacts.

use super::lane_law::{hertz_mindlin, LaneParams, Pair};
use super::state::ContactState;
use super::{HertzMindlin, PairGeometry};
use crate::dem::lanes::{dot, times};
use crate::dem::simd::{self, load_v4, prefetch, to_arrays4, Pack4};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Pairs evaluated at once by [`pair_block`].
pub const LANES: usize = 4;

/// What one touching pair contributes in a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairForce {
    /// Force on the first sphere (N; the second gets its opposite).
    pub force: V3,
    /// `n x Ft` (N): the torques are `-(r_i - delta/2)` and `-(r_j - delta/2)` times it.
    pub n_cross_ft: V3,
    /// Elastic energy in the contact (J).
    pub elastic: f64,
    /// Energy dissipated in the step (J); zero unless the energy budget is kept.
    pub dissipated: f64,
    /// History artifact of the step (J, see [`super::hertz_mindlin::ContactForce`]); zero
    /// unless the energy budget is kept.
    pub artifact: f64,
    /// Half the overlap (m).
    pub half_delta: f64,
    /// The contact began at this evaluation.
    pub onset: bool,
}

impl PairForce {
    /// What is taken from the torque of a sphere of radius `r` (m) in this contact: its lever
    /// `r - delta/2` times `n x Ft` (N m).
    #[inline(always)]
    pub fn lever_torque(&self, r: f64) -> V3 {
        (r - self.half_delta) * self.n_cross_ft
    }
}

/// The sphere state a contact reads (m, m/s, rad/s, m, kg).
#[derive(Debug, Clone, Copy)]
pub struct PairSpheres<'a> {
    /// Centres (m).
    pub pos: &'a [V3],
    /// Velocities (m/s).
    pub vel: &'a [V3],
    /// Angular velocities (rad/s).
    pub omega: &'a [V3],
    /// Radii (m).
    pub radius: &'a [f64],
    /// Masses (kg).
    pub mass: &'a [f64],
}

/// The damping of a contact set at its onset from the approach (a wet restitution), in place of
/// the contact law's own `beta`.
pub trait OnsetBeta: Sync {
    /// `beta_e` (-) of a contact that begins with normal approach speed `vn_m_s` (m/s, > 0
    /// approaching), of a sphere of radius `radius_m` (m) and mass `mass_kg` (kg).
    fn beta(&self, radius_m: f64, mass_kg: f64, vn_m_s: f64) -> f64;
}

/// What is the same for every sphere-sphere contact of a step.
#[derive(Clone, Copy)]
pub struct PairStep<'a> {
    /// The contact law.
    pub contact: HertzMindlin,
    /// [`HertzMindlin::damping_ratio_t_over_n`] of `contact`.
    pub t_over_n: f64,
    /// Sets each contact's damping at its onset; `None`: the law's `beta` for every contact.
    pub onset: Option<&'a dyn OnsetBeta>,
    /// Step number (the onset step of new contacts).
    pub step: u64,
    /// Time step (s).
    pub dt: f64,
    /// One sphere size and mass: the pairs' effective radius (m) and mass (kg), computed once.
    pub uniform: Option<(f64, f64)>,
}

impl PairStep<'_> {
    /// `uniform` for spheres of radii `radius` (m) and masses `mass` (kg): `Some` when all are
    /// alike, with `r r / (r + r)` and `m m / (m + m)` (the per-pair expressions).
    pub fn uniform_of(radius: &[f64], mass: &[f64]) -> Option<(f64, f64)> {
        match (radius.first().copied(), mass.first().copied()) {
            (Some(r0), Some(m0))
                if radius.iter().all(|&r| r == r0) && mass.iter().all(|&m| m == m0) =>
            {
                Some((r0 * r0 / (r0 + r0), m0 * m0 / (m0 + m0)))
            }
            _ => None,
        }
    }

    /// Starts a contact of sphere `i` with normal approach speed `vn` (m/s): its `beta`, onset
    /// speed and step.
    #[inline]
    fn begin(&self, b: &PairSpheres<'_>, i: usize, vn: f64, s: &mut ContactState) {
        s.beta = match self.onset {
            Some(o) => o.beta(b.radius[i], b.mass[i], vn),
            None => self.contact.beta,
        };
        s.onset_vn = vn;
        s.onset_step = self.step;
        s.max_delta = 0.0;
    }

    /// The `beta` a contact in state `s` is evaluated with.
    #[inline(always)]
    fn beta_of(&self, s: &ContactState) -> f64 {
        if self.onset.is_some() {
            s.beta
        } else {
            self.contact.beta
        }
    }
}

/// The contact of touching spheres `(i, j)` with state `s` (updated): the one-pair code.
/// Without `ENERGY` the dissipated energy and the history artifact are zero.
#[inline]
pub fn pair_force<const ENERGY: bool>(
    c: &PairStep<'_>,
    b: &PairSpheres<'_>,
    (i, j): (u32, u32),
    s: &mut ContactState,
) -> PairForce {
    let (i, j) = (i as usize, j as usize);
    let (pos, vel, omg, radius, mass) = (b.pos, b.vel, b.omega, b.radius, b.mass);
    let d = pos[i] - pos[j];
    let rs = radius[i] + radius[j];
    let r = d.norm();
    // One division for the three components, as LIGGGHTS.
    let nrm = d * (1.0 / r);
    let (r_eff, m_eff) = c.uniform.unwrap_or_else(|| {
        (
            radius[i] * radius[j] / rs,
            mass[i] * mass[j] / (mass[i] + mass[j]),
        )
    });
    let g = PairGeometry {
        n: nrm,
        delta: rs - r,
        r_eff,
        m_eff,
        v_rel: vel[i] - vel[j],
        // LIGGGHTS 3.x levers: the contact point is mid-overlap, `r - delta/2`.
        w_lever: (radius[i] - 0.5 * (rs - r)) * omg[i] + (radius[j] - 0.5 * (rs - r)) * omg[j],
    };
    let onset = s.awaits_onset();
    if onset {
        c.begin(b, i, -g.v_rel.dot(&nrm), s);
    }
    s.max_delta = s.max_delta.max(g.delta);
    let beta = c.beta_of(s);
    let f = c
        .contact
        .force_with_beta(beta, &g, &mut s.hist, c.dt, c.t_over_n);
    PairForce {
        force: f.force,
        n_cross_ft: nrm.cross(&f.tangential),
        elastic: f.elastic_energy,
        dissipated: if ENERGY { f.dissipated } else { 0.0 },
        artifact: if ENERGY { f.history_artifact } else { 0.0 },
        half_delta: 0.5 * g.delta,
        onset,
    }
}

/// Lane `l` of a 3-vector of lanes.
#[inline(always)]
fn lane(a: &[[f64; LANES]; 3], l: usize) -> V3 {
    V3::new(a[0][l], a[1][l], a[2][l])
}

/// [`pair_force`] of 1 to [`LANES`] touching pairs at once: `pairs[l]` with state `states[l]`
/// (as many; updated in place) into `out[l]` (lanes past `pairs.len()` are not written), on the
/// SIMD level in use.
pub fn pair_block<const ENERGY: bool>(
    c: &PairStep<'_>,
    b: &PairSpheres<'_>,
    pairs: &[(u32, u32)],
    states: &mut [&mut ContactState],
    out: &mut [PairForce; LANES],
) {
    struct Block<'s, 'a, 'b, 'c, 'o, const ENERGY: bool> {
        c: &'s PairStep<'o>,
        b: &'s PairSpheres<'a>,
        pairs: &'s [(u32, u32)],
        states: &'s mut [&'b mut ContactState],
        out: &'c mut [PairForce; LANES],
    }
    impl<const ENERGY: bool> simd::Kernel4 for Block<'_, '_, '_, '_, '_, ENERGY> {
        #[inline(always)]
        fn run<P: Pack4>(self) {
            pair_block_on::<P, ENERGY>(self.c, self.b, self.pairs, self.states, self.out)
        }
    }
    simd::run4(Block::<ENERGY> {
        c,
        b,
        pairs,
        states,
        out,
    })
}

/// The touching pairs of a step with their contact states, evaluated [`LANES`] at a time by
/// [`TouchingPairs::eval_range`].
pub struct TouchingPairs<'a> {
    step: &'a PairStep<'a>,
    spheres: PairSpheres<'a>,
    pairs: &'a [(u32, u32)],
    touching: &'a [u32],
    states: *mut ContactState,
}

// SAFETY: the states are reached only through `eval_range`, whose callers keep the ranges they
// evaluate at the same time apart (distinct pairs, so distinct states).
unsafe impl Sync for TouchingPairs<'_> {}

/// Pair blocks ahead whose states are prefetched.
const PREFETCH_AHEAD: usize = 8;

impl<'a> TouchingPairs<'a> {
    /// The pairs `pairs[touching[t]]` with states `states[touching[t]]`.
    ///
    /// # Safety
    /// `touching` holds distinct indices (no pair twice).
    ///
    /// # Panics
    /// When an index of `touching` is out of `pairs` or `states`.
    pub unsafe fn new(
        step: &'a PairStep<'a>,
        spheres: PairSpheres<'a>,
        pairs: &'a [(u32, u32)],
        touching: &'a [u32],
        states: &'a mut [ContactState],
    ) -> Self {
        let n = pairs.len().min(states.len());
        assert!(touching.iter().all(|&k| (k as usize) < n));
        Self {
            step,
            spheres,
            pairs,
            touching,
            states: states.as_mut_ptr(),
        }
    }

    /// Number of touching pairs.
    pub fn len(&self) -> usize {
        self.touching.len()
    }

    /// True without touching pairs.
    pub fn is_empty(&self) -> bool {
        self.touching.is_empty()
    }

    /// Evaluates the touching pairs `t0..t0 + out.len()` into `out`, [`LANES`] at a time from
    /// `t0`, on the SIMD level in use.
    ///
    /// # Safety
    /// Ranges evaluated at the same time (other threads) do not overlap, and no
    /// [`TouchingPairs::onset_vn`] of the range is read meanwhile.
    ///
    /// # Panics
    /// When the range is past the touching pairs.
    pub unsafe fn eval_range<const ENERGY: bool>(&self, t0: usize, out: &mut [PairForce]) {
        assert!(t0 + out.len() <= self.touching.len());
        struct Range<'s, 'a, 'o, const ENERGY: bool> {
            pairs: &'s TouchingPairs<'a>,
            t0: usize,
            out: &'o mut [PairForce],
        }
        impl<const ENERGY: bool> simd::Kernel4 for Range<'_, '_, '_, ENERGY> {
            #[inline(always)]
            fn run<P: Pack4>(self) {
                self.pairs.eval_range_on::<P, ENERGY>(self.t0, self.out)
            }
        }
        simd::run4(Range::<ENERGY> {
            pairs: self,
            t0,
            out,
        })
    }

    /// The normal approach speed at onset (m/s) of touching pair `t`'s contact.
    pub fn onset_vn(&self, t: usize) -> f64 {
        // SAFETY: in bounds (`new`); no evaluation writes the state meanwhile (`eval_range`).
        unsafe { (*self.states.add(self.touching[t] as usize)).onset_vn }
    }

    #[inline(always)]
    fn eval_range_on<P: Pack4, const ENERGY: bool>(&self, t0: usize, out: &mut [PairForce]) {
        let (pairs, touching, states) = (self.pairs, self.touching, self.states);
        let mut o = [PairForce::default(); LANES];
        for (b, os) in out.chunks_mut(LANES).enumerate() {
            let t = t0 + b * LANES;
            for &k in touching.iter().skip(t + PREFETCH_AHEAD).take(LANES) {
                prefetch(states.wrapping_add(k as usize));
            }
            let m = os.len();
            let mut ij = [(0u32, 0u32); LANES];
            for (l, p) in ij.iter_mut().enumerate().take(m) {
                *p = pairs[touching[t + l] as usize];
            }
            // SAFETY: the indices are distinct and in bounds (`new`) and no other thread
            // evaluates this range (`eval_range`): the references do not alias.
            let at = |l: usize| unsafe { &mut *states.add(touching[t + l] as usize) };
            let (c, sv) = (self.step, &self.spheres);
            let run = pair_block_on::<P, ENERGY>;
            match m {
                4 => run(c, sv, &ij, &mut [at(0), at(1), at(2), at(3)], &mut o),
                3 => run(c, sv, &ij[..3], &mut [at(0), at(1), at(2)], &mut o),
                2 => run(c, sv, &ij[..2], &mut [at(0), at(1)], &mut o),
                _ => run(c, sv, &ij[..1], &mut [at(0)], &mut o),
            }
            os.copy_from_slice(&o[..m]);
        }
    }
}

/// [`pair_block`] on the pack `P`.
#[inline(always)]
fn pair_block_on<P: Pack4, const ENERGY: bool>(
    c: &PairStep<'_>,
    b: &PairSpheres<'_>,
    pairs: &[(u32, u32)],
    states: &mut [&mut ContactState],
    out: &mut [PairForce; LANES],
) {
    let count = pairs.len();
    assert!((1..=LANES).contains(&count) && states.len() == count);
    // Lanes past the last pair repeat it (their results are dropped).
    let at = |l: usize| pairs[l.min(count - 1)];
    let ij = [at(0), at(1), at(2), at(3)].map(|(i, j)| (i as usize, j as usize));
    let (pos, vel, omg, radius, mass) = (b.pos, b.vel, b.omega, b.radius, b.mass);
    // Gathered lane by lane: `[component][lane]`.
    let (mut d, mut v_rel, mut oi, mut oj) = (
        [[0.0; LANES]; 3],
        [[0.0; LANES]; 3],
        [[0.0; LANES]; 3],
        [[0.0; LANES]; 3],
    );
    let (mut ri, mut rj, mut mi, mut mj) = ([0.0; LANES], [0.0; LANES], [0.0; LANES], [0.0; LANES]);
    for (l, &(i, j)) in ij.iter().enumerate() {
        let (dd, vv) = (pos[i] - pos[j], vel[i] - vel[j]);
        for a in 0..3 {
            d[a][l] = dd[a];
            v_rel[a][l] = vv[a];
            oi[a][l] = omg[i][a];
            oj[a][l] = omg[j][a];
        }
        (ri[l], rj[l], mi[l], mj[l]) = (radius[i], radius[j], mass[i], mass[j]);
    }
    let v3 = load_v4::<P>;
    let (d, v_rel, oi, oj) = (v3(&d), v3(&v_rel), v3(&oi), v3(&oj));
    let r = dot(&d, &d).sqrt();
    // One division for the three components, as the one-pair code.
    let n = times(&d, P::ONE / r);
    let vn = dot(&v_rel, &n);

    // Onsets (scalar), then the state's lanes.
    let mut onset = [false; LANES];
    let vn_a = vn.to_array();
    for (l, s) in states.iter_mut().enumerate() {
        if s.awaits_onset() {
            onset[l] = true;
            c.begin(b, ij[l].0, -vn_a[l], s);
        }
    }
    let (mut beta, mut shear0, mut kt0) = ([0.0; LANES], [[0.0; LANES]; 3], [0.0; LANES]);
    for l in 0..LANES {
        let s = &*states[l.min(count - 1)];
        beta[l] = c.beta_of(s);
        if ENERGY {
            kt0[l] = s.hist.kt;
        }
        for (c, &x) in shear0.iter_mut().zip(s.hist.shear.iter()) {
            c[l] = x;
        }
    }
    let (beta, shear0, kt0) = (P::new(beta), v3(&shear0), P::new(kt0));

    let pair = Pair {
        r,
        n,
        r_i: P::new(ri),
        r_j: P::new(rj),
        m_i: P::new(mi),
        m_j: P::new(mj),
        v_rel,
        omega_i: oi,
        omega_j: oj,
    };
    let lp = LaneParams {
        beta,
        uniform: c.uniform,
    };
    // Every lane holds a touching pair (the last one repeated past `count`).
    let all = P::ZERO.eq(P::ZERO);
    let cl = hertz_mindlin::<P, ENERGY>(&c.contact, c.t_over_n, &pair, &shear0, kt0, lp, c.dt, all);

    let (force, n_cross_ft, shear) = (
        to_arrays4(&cl.force),
        to_arrays4(&cl.n_cross_ft),
        to_arrays4(&cl.shear),
    );
    let (half_delta, kt, elastic) = (
        cl.half_delta.to_array(),
        cl.kt.to_array(),
        cl.elastic.to_array(),
    );
    let (dissipated, artifact) = if ENERGY {
        (cl.dissipated.to_array(), cl.artifact.to_array())
    } else {
        ([0.0; LANES], [0.0; LANES])
    };
    for (l, (s, o)) in states
        .iter_mut()
        .zip(out.iter_mut())
        .enumerate()
        .take(count)
    {
        s.max_delta = s.max_delta.max(2.0 * half_delta[l]);
        s.hist.shear = lane(&shear, l);
        s.hist.kt = kt[l];
        *o = PairForce {
            force: lane(&force, l),
            n_cross_ft: lane(&n_cross_ft, l),
            elastic: elastic[l],
            dissipated: dissipated[l],
            artifact: artifact[l],
            half_delta: half_delta[l],
            onset: onset[l],
        };
    }
}
