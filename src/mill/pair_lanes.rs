//! The mill's bead-bead contacts four at a time: the pair geometry and the [`LeanHertz`] force
//! of [`pair_force`] (the one-pair code, kept as the reference) in the same order on `f64x4`
//! lanes ([`crate::dem::lanes`]), with the branches (Coulomb cut or not, zero displacement,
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
use crate::dem::lanes::{add, cross, dot, neg, scale, sub, times, V};
use nalgebra::Vector3;
use wide::{f64x4 as F, CmpEq, CmpGt, CmpLt};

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
fn over(v: &V, s: F) -> V {
    V([v.0[0] / s, v.0[1] / s, v.0[2] / s])
}

/// Lane `l` of a 3-vector of lanes.
#[inline(always)]
fn lane(a: &[[f64; LANES]; 3], l: usize) -> V3 {
    V3::new(a[0][l], a[1][l], a[2][l])
}

/// [`pair_force`] of 1 to [`LANES`] touching pairs at once: `pairs[l]` with state `states[l]`
/// (as many; updated in place) into `out[l]` (lanes past `pairs.len()` are not written).
#[inline]
pub fn pair_block(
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
    let v3 = |a: &[[f64; LANES]; 3]| V(a.map(F::from));
    let (d, v_rel, oi, oj) = (v3(&d), v3(&v_rel), v3(&oi), v3(&oj));
    let (ri, rj) = (F::from(ri), F::from(rj));
    let rs = ri + rj;
    let r = dot(&d, &d).sqrt();
    let n = over(&d, r);
    let delta = rs - r;
    let (r_eff, m_eff) = match c.uniform {
        Some((re, me)) => (F::splat(re), F::splat(me)),
        None => {
            let (mi, mj) = (F::from(mi), F::from(mj));
            (ri * rj / rs, mi * mj / (mi + mj))
        }
    };
    let half = F::splat(0.5);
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
    let (beta, shear0) = (F::from(beta), v3(&shear0));

    // `LeanHertz::force`.
    let lean = &c.lean;
    let sqrt_rd = (r_eff * delta).sqrt();
    let kn = F::splat(lean.k_n) * sqrt_rd;
    let kt = F::splat(lean.k_t) * sqrt_rd;
    let sn = F::splat(lean.s_n) * sqrt_rd;
    let gamma_n = F::splat(lean.c) * beta * (sn * m_eff).sqrt();
    let gamma_t = gamma_n * F::splat(lean.t_over_n);
    let mut fn_mag = kn * delta - gamma_n * vn;
    if lean.limit_force {
        fn_mag = fn_mag.cmp_lt(F::ZERO).blend(F::ZERO, fn_mag);
    }
    let vt = sub(&v_rel, &scale(vn, &n));
    let vtr = sub(&vt, &cross(&w_lever, &n));
    let shear = add(&shear0, &times(&vtr, F::splat(c.dt)));
    let shear = sub(&shear, &scale(dot(&shear, &n), &n));
    let ft = scale(neg(kt), &shear);
    let ft_friction = F::splat(lean.friction) * fn_mag.abs();
    let shrsq = dot(&shear, &shear);
    let cut = (kt * kt * shrsq).cmp_gt(ft_friction * ft_friction);
    let ft_free = sub(&ft, &scale(gamma_t, &vtr));
    let (ft, shear) = if cut.move_mask() == 0 {
        (ft_free, shear)
    } else {
        let no_shear = shrsq.cmp_eq(F::ZERO);
        let ft_cut = times(&ft, ft_friction / (kt * shrsq.sqrt()));
        let ft_cut = V(std::array::from_fn(|a| {
            no_shear.blend(F::ZERO, ft_cut.0[a])
        }));
        let shear_cut = V(std::array::from_fn(|a| {
            no_shear.blend(shear.0[a], neg(ft_cut.0[a]) / kt)
        }));
        (
            V(std::array::from_fn(|a| {
                cut.blend(ft_cut.0[a], ft_free.0[a])
            })),
            V(std::array::from_fn(|a| {
                cut.blend(shear_cut.0[a], shear.0[a])
            })),
        )
    };
    let force = add(&scale(fn_mag, &n), &ft);
    let n_cross_ft = cross(&n, &ft);
    let elastic = F::splat(0.4) * kn * delta * delta + half * kt * dot(&shear, &shear);

    let arr = |x: &V| x.0.map(|c| c.to_array());
    let (force, n_cross_ft, shear) = (arr(&force), arr(&n_cross_ft), arr(&shear));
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
