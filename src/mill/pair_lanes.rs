//! The mill's bead-bead contacts four at a time: the pair geometry and the [`LeanHertz`] force
//! of [`pair_force`] (the one-pair code, kept as the reference) in the same order on four
//! lanes (a [`Pack4`] of the SIMD level in use, [`crate::dem::simd::level`]), with the branches (Coulomb cut or not, zero displacement,
//! force limit) as lane selections, so every pair gets the same numbers to the last bit (IEEE
//! add, mul, div, sqrt per lane; no FMA). The onset bookkeeping (wet restitution, onset speed)
//! stays scalar per lane: onsets are a few per cent of the contacts.
//!
//! Why not the engine's `dem::contact::hertz_lanes`: the mill's contact state carries the onset
//! data and a per-contact `beta` (wet restitution), its normal is `d / |d|` (a division, where
//! the engine multiplies by the reciprocal) and it needs none of the energy budget.

use super::contact::ContactState;
use super::contact::LeanHertz;
use super::wet::WetModel;
use crate::dem::contact::PairGeometry;
use crate::dem::lanes::{add, cross, dot, each3, neg, scale, sub, times, V};
use crate::dem::simd::{self, load_v4, prefetch, to_arrays4, Pack4};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Pairs evaluated at once by [`pair_block`].
pub const LANES: usize = 4;

/// What one touching bead-bead pair contributes in a step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PairForce {
    /// Force on the first bead (N; the second gets its opposite).
    pub force: V3,
    /// `n x Ft` (N): the torques are `-(r_i - delta/2)` and `-(r_j - delta/2)` times it.
    pub n_cross_ft: V3,
    /// Elastic energy in the contact (J).
    pub elastic: f64,
    /// Half the overlap (m).
    pub half_delta: f64,
    /// The contact began at this evaluation.
    pub onset: bool,
}

/// The bead state a contact reads (m, m/s, rad/s, m, kg).
#[derive(Debug, Clone, Copy)]
pub struct BeadView<'a> {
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

/// What is the same for every bead-bead contact of a step.
#[derive(Debug, Clone, Copy)]
pub struct PairStep {
    /// The contact law's constants.
    pub lean: LeanHertz,
    /// `beta_e` of the dry restitution (-).
    pub dry_beta: f64,
    /// Dry restitution (-).
    pub e_dry: f64,
    /// Wet model (its restitution sets `beta` at onset), `None` = dry.
    pub wet: Option<WetModel>,
    /// Step number (the onset step of new contacts).
    pub step: u64,
    /// Time step (s).
    pub dt: f64,
    /// One bead size and mass: the pairs' effective radius (m) and mass (kg), computed once.
    pub uniform: Option<(f64, f64)>,
}

impl PairStep {
    /// `uniform` for beads of radii `radius` (m) and masses `mass` (kg): `Some` when all beads
    /// are alike, with `r r / (r + r)` and `m m / (m + m)` (the per-pair expressions).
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

    /// Starts a contact of beads `i` (its size and density) with normal approach speed `vn`
    /// (m/s): its `beta`, onset speed and step.
    #[inline]
    fn begin(&self, b: &BeadView<'_>, i: usize, vn: f64, s: &mut ContactState) {
        let rho = b.mass[i] / (4.0 / 3.0 * std::f64::consts::PI * b.radius[i].powi(3));
        s.beta = super::wet::onset_beta(
            &self.wet,
            self.dry_beta,
            self.e_dry,
            rho,
            2.0 * b.radius[i],
            vn,
        );
        s.onset_vn = vn;
        s.onset_step = self.step;
        s.max_delta = 0.0;
    }
}

/// The contact of touching beads `(i, j)` with state `s` (updated): the one-pair code.
#[inline]
pub fn pair_force(
    c: &PairStep,
    b: &BeadView<'_>,
    (i, j): (u32, u32),
    s: &mut ContactState,
) -> PairForce {
    let (i, j) = (i as usize, j as usize);
    let (pos, vel, omg, radius, mass) = (b.pos, b.vel, b.omega, b.radius, b.mass);
    let d = pos[i] - pos[j];
    let rs = radius[i] + radius[j];
    let r = d.norm();
    let nrm = d / r;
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
    let onset = !s.hist.is_active();
    if onset {
        c.begin(b, i, -g.v_rel.dot(&nrm), s);
    }
    s.max_delta = s.max_delta.max(g.delta);
    let f = c.lean.force(s.beta, &g, &mut s.hist, c.dt);
    PairForce {
        force: f.force,
        n_cross_ft: nrm.cross(&f.tangential),
        elastic: f.elastic_energy,
        half_delta: 0.5 * g.delta,
        onset,
    }
}

/// `v / s` per component (nalgebra's `v / s`: three divisions; the engine multiplies by the
/// reciprocal instead).
#[inline(always)]
fn over<P: Pack4>(v: &V<P>, s: P) -> V<P> {
    V([v.0[0] / s, v.0[1] / s, v.0[2] / s])
}

/// Lane `l` of a 3-vector of lanes.
#[inline(always)]
fn lane(a: &[[f64; LANES]; 3], l: usize) -> V3 {
    V3::new(a[0][l], a[1][l], a[2][l])
}

/// [`pair_force`] of 1 to [`LANES`] touching pairs at once: `pairs[l]` with state `states[l]`
/// (as many; updated in place) into `out[l]` (lanes past `pairs.len()` are not written), on the
/// SIMD level in use.
pub fn pair_block(
    c: &PairStep,
    b: &BeadView<'_>,
    pairs: &[(u32, u32)],
    states: &mut [&mut ContactState],
    out: &mut [PairForce; LANES],
) {
    struct Block<'s, 'a, 'b, 'c> {
        c: &'s PairStep,
        b: &'s BeadView<'a>,
        pairs: &'s [(u32, u32)],
        states: &'s mut [&'b mut ContactState],
        out: &'c mut [PairForce; LANES],
    }
    impl simd::Kernel4 for Block<'_, '_, '_, '_> {
        #[inline(always)]
        fn run<P: Pack4>(self) {
            pair_block_on::<P>(self.c, self.b, self.pairs, self.states, self.out)
        }
    }
    simd::run4(Block {
        c,
        b,
        pairs,
        states,
        out,
    })
}

/// The touching bead-bead pairs of a step with their contact states, evaluated [`LANES`] at a
/// time by [`TouchingPairs::eval_range`].
pub struct TouchingPairs<'a> {
    step: &'a PairStep,
    beads: BeadView<'a>,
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
        step: &'a PairStep,
        beads: BeadView<'a>,
        pairs: &'a [(u32, u32)],
        touching: &'a [u32],
        states: &'a mut [ContactState],
    ) -> Self {
        let n = pairs.len().min(states.len());
        assert!(touching.iter().all(|&k| (k as usize) < n));
        Self {
            step,
            beads,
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
    pub unsafe fn eval_range(&self, t0: usize, out: &mut [PairForce]) {
        assert!(t0 + out.len() <= self.touching.len());
        struct Range<'s, 'a, 'o> {
            pairs: &'s TouchingPairs<'a>,
            t0: usize,
            out: &'o mut [PairForce],
        }
        impl simd::Kernel4 for Range<'_, '_, '_> {
            #[inline(always)]
            fn run<P: Pack4>(self) {
                self.pairs.eval_range_on::<P>(self.t0, self.out)
            }
        }
        simd::run4(Range {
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
    fn eval_range_on<P: Pack4>(&self, t0: usize, out: &mut [PairForce]) {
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
            let (c, bv) = (self.step, &self.beads);
            match m {
                4 => pair_block_on::<P>(c, bv, &ij, &mut [at(0), at(1), at(2), at(3)], &mut o),
                3 => pair_block_on::<P>(c, bv, &ij[..3], &mut [at(0), at(1), at(2)], &mut o),
                2 => pair_block_on::<P>(c, bv, &ij[..2], &mut [at(0), at(1)], &mut o),
                _ => pair_block_on::<P>(c, bv, &ij[..1], &mut [at(0)], &mut o),
            }
            os.copy_from_slice(&o[..m]);
        }
    }
}

/// [`pair_block`] on the pack `P`.
#[inline(always)]
fn pair_block_on<P: Pack4>(
    c: &PairStep,
    b: &BeadView<'_>,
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
    let (ri, rj) = (P::new(ri), P::new(rj));
    let rs = ri + rj;
    let r = dot(&d, &d).sqrt();
    let n = over(&d, r);
    let delta = rs - r;
    let (r_eff, m_eff) = match c.uniform {
        Some((re, me)) => (P::splat(re), P::splat(me)),
        None => {
            let (mi, mj) = (P::new(mi), P::new(mj));
            (ri * rj / rs, mi * mj / (mi + mj))
        }
    };
    let half = P::splat(0.5);
    let lever = half * (rs - r);
    let w_lever = add(&scale(ri - lever, &oi), &scale(rj - lever, &oj));
    let vn = dot(&v_rel, &n);

    // Onsets (scalar), then the state's lanes.
    let mut onset = [false; LANES];
    let vn_a = vn.to_array();
    for (l, s) in states.iter_mut().enumerate() {
        if !s.hist.is_active() {
            onset[l] = true;
            c.begin(b, ij[l].0, -vn_a[l], s);
        }
    }
    let (mut beta, mut shear0) = ([0.0; LANES], [[0.0; LANES]; 3]);
    for l in 0..LANES {
        let s = &*states[l.min(count - 1)];
        beta[l] = s.beta;
        for (c, &x) in shear0.iter_mut().zip(s.hist.shear.iter()) {
            c[l] = x;
        }
    }
    let (beta, shear0) = (P::new(beta), v3(&shear0));

    // `LeanHertz::force`.
    let lean = &c.lean;
    let sqrt_rd = (r_eff * delta).sqrt();
    let kn = P::splat(lean.k_n) * sqrt_rd;
    let kt = P::splat(lean.k_t) * sqrt_rd;
    let sn = P::splat(lean.s_n) * sqrt_rd;
    let gamma_n = P::splat(lean.c) * beta * (sn * m_eff).sqrt();
    let gamma_t = gamma_n * P::splat(lean.t_over_n);
    let mut fn_mag = kn * delta - gamma_n * vn;
    if lean.limit_force {
        fn_mag = P::select(fn_mag.lt(P::ZERO), P::ZERO, fn_mag);
    }
    let vt = sub(&v_rel, &scale(vn, &n));
    let vtr = sub(&vt, &cross(&w_lever, &n));
    let shear = add(&shear0, &times(&vtr, P::splat(c.dt)));
    let shear = sub(&shear, &scale(dot(&shear, &n), &n));
    let ft = scale(neg(kt), &shear);
    let ft_friction = P::splat(lean.friction) * fn_mag.abs();
    let shrsq = dot(&shear, &shear);
    let cut = (kt * kt * shrsq).gt(ft_friction * ft_friction);
    let ft_free = sub(&ft, &scale(gamma_t, &vtr));
    let (ft, shear) = if !P::any(cut) {
        (ft_free, shear)
    } else {
        let no_shear = shrsq.eq(P::ZERO);
        let ft_cut = times(&ft, ft_friction / (kt * shrsq.sqrt()));
        let ft_cut = each3!(a => P::select(no_shear, P::ZERO, ft_cut.0[a]));
        let shear_cut = each3!(a => P::select(no_shear, shear.0[a], neg(ft_cut.0[a]) / kt));
        (
            each3!(a => P::select(cut, ft_cut.0[a], ft_free.0[a])),
            each3!(a => P::select(cut, shear_cut.0[a], shear.0[a])),
        )
    };
    let force = add(&scale(fn_mag, &n), &ft);
    let n_cross_ft = cross(&n, &ft);
    let elastic = P::splat(0.4) * kn * delta * delta + half * kt * dot(&shear, &shear);

    let (force, n_cross_ft, shear) = (
        to_arrays4(&force),
        to_arrays4(&n_cross_ft),
        to_arrays4(&shear),
    );
    let (delta, kt, elastic) = (delta.to_array(), kt.to_array(), elastic.to_array());
    for (l, (s, o)) in states
        .iter_mut()
        .zip(out.iter_mut())
        .enumerate()
        .take(count)
    {
        s.max_delta = s.max_delta.max(delta[l]);
        s.hist.shear = lane(&shear, l);
        s.hist.kt = kt[l];
        *o = PairForce {
            force: lane(&force, l),
            n_cross_ft: lane(&n_cross_ft, l),
            elastic: elastic[l],
            half_delta: 0.5 * delta[l],
            onset: onset[l],
        };
    }
}
