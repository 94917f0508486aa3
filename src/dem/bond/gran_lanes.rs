//! The LIGGGHTS `bond_style gran` law ([`super::LiggghtsGran`]) on [`LANES`] bonds at once: the
//! same operations as [`super::BondLaw::evaluate`] of that law, in the same order, on
//! [`LANES`] lanes, so every bond gets the same numbers to the last bit (IEEE add, mul, div and sqrt are
//! exact per lane; no FMA), and the same breaks. One shortcut: a block whose bonds are all
//! provably below both strengths skips the square roots of the stresses, which are then NaN
//! ([`far_from_breaking`]). The per-bond constants are stored one array per field in blocks of
//! [`LANES`] bonds ([`GranTable`]), like the history ([`super::HistoryBlock`]).
//!
//! The lanes are a [`Pack8`] of the SIMD level in use ([`crate::dem::simd::level`]).

use super::gran_params::{GranBlock, GranTable, LiggghtsGran};
use super::{BlockResponse, BlockTopology, HistoryBlock, SphereView, LANES};
use crate::dem::contact::bonded_lanes::contact_lanes;
use crate::dem::contact::lane_law::Pair;
use crate::dem::lanes::{add, cross, dot, neg, scale, sub, times, V};
use crate::dem::simd::{gather_v, load, load_v, select, store_v, to_arrays, Idx, Mask8, Pack8};

/// Projects `v` onto the plane normal to `n` and rescales it to its old magnitude (as
/// `project_plane_keep_magnitude` of the scalar law).
#[inline(always)]
fn project_plane_keep_magnitude<P: Pack8>(v: &V<P>, n: &V<P>) -> V<P> {
    let old2 = dot(v, v);
    let p = dot(v, n);
    let v = sub(v, &scale(p, n));
    let new2 = dot(&v, &v);
    let factor = new2.cmp_gt(P::ZERO).blend((old2 / new2).sqrt(), P::ONE);
    // `v * 1` is `v`: the lanes where the scalar law leaves `v` as it is.
    times(&v, factor)
}

// The bonds of a block, in lanes: lanes past the last bond repeat it (their results are dropped).
#[inline(always)]
fn lane_ends(topo: &BlockTopology<'_>) -> ([u32; LANES], [u32; LANES], [f64; LANES]) {
    let n_bonds = topo.i.len();
    let at = |k: usize| k.min(n_bonds - 1);
    (
        std::array::from_fn(|k| topo.i[at(k)]),
        std::array::from_fn(|k| topo.j[at(k)]),
        std::array::from_fn(|k| topo.l0[at(k)]),
    )
}

/// Relative margin of [`far_from_breaking`]: far larger than the rounding of the stresses
/// (a few units of 1.1e-16), so a bond it calls safe is one whose stresses, computed as the
/// one-bond law does, are below the strengths.
const BREAK_MARGIN: f64 = 1e-9;

/// Whether every active lane is provably below both strengths, tested without square roots:
/// `sigma = axial + 2 lever |Mt| <= sigma_max` is `4 lever^2 |Mt|^2 < (sigma_max - axial)^2`
/// with `sigma_max - axial > 0`, and `tau = |Ft| / A + lever |Mn|` is at most
/// `sqrt(2 (|Ft|^2 / A^2 + lever^2 |Mn|^2))`. Each bound carries [`BREAK_MARGIN`]. When it holds,
/// the one-bond law's test would not break any of these bonds either, so skipping the three
/// square roots of the stresses leaves the breaks as they are; otherwise the stresses are
/// computed exactly. NaN stresses are never safe.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn far_from_breaking<P: Pack8>(
    law: &LiggghtsGran,
    axial: P,
    ft2: P,
    mn2: P,
    mt2: P,
    inv_a: P,
    lever: P,
    active: P::M,
) -> bool {
    let sigma_room = P::splat(law.sigma_max_pa * (1.0 - BREAK_MARGIN)) - axial;
    let tau_max = P::splat(law.tau_max_pa * (1.0 - BREAK_MARGIN));
    let lever2 = lever * lever;
    let safe_sigma = sigma_room
        .cmp_gt(P::ZERO)
        .and((P::splat(4.0) * lever2 * mt2).cmp_lt(sigma_room * sigma_room));
    let safe_tau =
        (P::splat(2.0) * (ft2 * (inv_a * inv_a) + mn2 * lever2)).cmp_lt(tau_max * tau_max);
    let need = active.bits();
    safe_sigma.and(safe_tau).bits() & need == need
}

/// The bond forces of a block in lanes (lanes of broken bonds hold garbage).
struct BondLanes<P: Pack8> {
    force_i: V<P>,
    torque_i: V<P>,
    torque_j: V<P>,
    sigma: [f64; LANES],
    tau: [f64; LANES],
    elastic: P,
    dissipated: P,
}

/// The law's operations on a block whose sphere state is in `p` (`r`, `n` computed as the
/// one-bond law does).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn bond_lanes<P: Pack8, const ENERGY: bool>(
    law: &LiggghtsGran,
    c: &GranBlock,
    p: &Pair<P>,
    l0: P,
    hist: &mut HistoryBlock,
    mask: P::M,
    dt: f64,
) -> BondLanes<P> {
    let Pair {
        r,
        n,
        v_rel,
        omega_i,
        omega_j,
        r_i,
        r_j,
        ..
    } = *p;
    let (kn, kt, ktor, kben): (P, P, P, P) =
        (load(&c.kn), load(&c.kt), load(&c.ktor), load(&c.kben));
    let dt = P::splat(dt);

    let vn = scale(dot(&v_rel, &n), &n);
    let vt = sub(&v_rel, &vn);
    let vtr = sub(
        &vt,
        &cross(&add(&scale(r_i, &omega_i), &scale(r_j, &omega_j)), &n),
    );
    let w = sub(&omega_i, &omega_j);
    let wn = scale(dot(&w, &n), &n);
    let wt = sub(&w, &wn);

    let stretch = r - l0;
    let f_n = scale(neg(kn) * stretch, &n);
    // Shear force: projected, magnitude kept, then the increment `(-Kt v_tr) dt`.
    let ft = project_plane_keep_magnitude(&load_v(&hist.ft), &n);
    let ft = add(&ft, &times(&scale(neg(kt), &vtr), dt));
    // Twisting moment: onto n, magnitude kept, sign from the projection (`signum`: NaN stays
    // NaN, and a zero projection gives exact zeros).
    let mn_old = load_v::<P>(&hist.mn);
    let mn_mag = dot(&mn_old, &mn_old).sqrt();
    let proj = dot(&mn_old, &n);
    let signum = proj.cmp_gt(P::ZERO).blend(
        P::ONE,
        proj.cmp_lt(P::ZERO)
            .blend(P::splat(-1.0), P::splat(f64::NAN)),
    );
    let mn_proj = scale(mn_mag * signum, &n);
    let mn_proj = select(proj.cmp_eq(P::ZERO), &V([P::ZERO; 3]), &mn_proj);
    let mn = add(&mn_proj, &times(&scale(neg(ktor), &wn), dt));
    let mt = project_plane_keep_magnitude(&load_v(&hist.mt), &n);
    let mt = add(&mt, &times(&scale(neg(kben), &wt), dt));
    store_v(&mut hist.ft, &ft, mask);
    store_v(&mut hist.mn, &mn, mask);
    store_v(&mut hist.mt, &mt, mask);

    let f_d = sub(
        &scale(neg(load(&c.damp_n)), &vn),
        &scale(load(&c.damp_t), &vtr),
    );
    let m_d = sub(
        &scale(neg(load(&c.damp_tor)), &wn),
        &scale(load(&c.damp_ben), &wt),
    );
    let f = add(&f_n, &ft);
    let cr = cross(&n, &ft);
    let t = V([neg(cr.0[0]), neg(cr.0[1]), neg(cr.0[2])]);
    let m = add(&mn, &mt);
    let (inv_a, lever): (P, P) = (load(&c.inv_a), load(&c.lever_over_j));
    let (ft2, mn2, mt2) = (dot(&ft, &ft), dot(&mn, &mn), dot(&mt, &mt));
    let axial = (kn * stretch).abs() * inv_a;
    let (sigma, tau) = if far_from_breaking(law, axial, ft2, mn2, mt2, inv_a, lever, mask) {
        // Not needed: the stresses are read only for a bond that breaks.
        ([f64::NAN; LANES], [f64::NAN; LANES])
    } else {
        let sigma = axial + P::splat(2.0) * mt2.sqrt() * lever;
        let tau = ft2.sqrt() * inv_a + mn2.sqrt() * lever;
        (sigma.to_array(), tau.to_array())
    };
    let (elastic, dissipated) = if ENERGY {
        (
            P::splat(0.5) * kn * (stretch * stretch)
                + ft2 * load(&c.half_inv_kt)
                + mn2 * load(&c.half_inv_ktor)
                + mt2 * load(&c.half_inv_kben),
            neg(dot(&f_d, &v_rel) + dot(&m_d, &w)) * dt,
        )
    } else {
        (P::ZERO, P::ZERO)
    };
    let force_i = add(&f, &f_d);
    let torque_i = add(&add(&scale(r_i, &t), &m), &m_d);
    let torque_j = sub(&sub(&scale(r_j, &t), &m), &m_d);

    BondLanes {
        force_i,
        torque_i,
        torque_j,
        sigma,
        tau,
        elastic,
        dissipated,
    }
}

/// The lanes set in `on`, as a mask.
#[inline(always)]
fn lanes_of<P: Pack8>(on: &[bool; LANES]) -> P::M {
    let mut a = [0.0; LANES];
    for (a, &o) in a.iter_mut().zip(on) {
        *a = if o { 1.0 } else { 0.0 };
    }
    P::new(a).cmp_gt(P::ZERO)
}

/// [`super::BondLaw::evaluate_block`] of [`LiggghtsGran`]: the bonds, and the contacts of the
/// block's pairs ([`contact_lanes`]) on the same gathered sphere state.
#[inline(always)]
#[allow(clippy::too_many_arguments)]
pub(super) fn evaluate_block<P: Pack8, const ENERGY: bool>(
    law: &LiggghtsGran,
    table: &GranTable,
    b0: usize,
    topo: BlockTopology<'_>,
    s: &SphereView<'_>,
    hist: &mut HistoryBlock,
    dt: f64,
    out: &mut BlockResponse,
) {
    let any_bond = topo.active.iter().any(|&a| a);
    let contact = topo.contact.filter(|c| c.on.iter().any(|&o| o));
    if !any_bond && contact.is_none() {
        out.present = 0;
        return;
    }
    let (ia, ib, l0) = lane_ends(&topo);
    let (ia, ib) = (Idx::new(ia, s.pos.len()), Idx::new(ib, s.pos.len()));
    let mask = lanes_of::<P>(&topo.active);
    let d: V<P> = sub(&gather_v(s.pos, &ia), &gather_v(s.pos, &ib));
    let r2 = dot(&d, &d);
    let r = r2.sqrt();
    let p = Pair {
        r,
        // One division for the three components, as the scalar law.
        n: times(&d, P::ONE / r),
        v_rel: sub(&gather_v(s.vel, &ia), &gather_v(s.vel, &ib)),
        omega_i: gather_v(s.omega, &ia),
        omega_j: gather_v(s.omega, &ib),
        r_i: P::gather(s.radius, &ia),
        r_j: P::gather(s.radius, &ib),
        m_i: P::ZERO,
        m_j: P::ZERO,
    };
    let zero = V([P::ZERO; 3]);
    let bond = if any_bond {
        let c = &table.blocks[b0 / LANES];
        bond_lanes::<P, ENERGY>(law, c, &p, P::new(l0), hist, mask, dt)
    } else {
        BondLanes {
            force_i: zero,
            torque_i: zero,
            torque_j: zero,
            sigma: [f64::NAN; LANES],
            tau: [f64::NAN; LANES],
            elastic: P::ZERO,
            dissipated: P::ZERO,
        }
    };
    // Lanes without an intact bond start from zero, as the one-by-one code.
    let mut force_i = select(mask, &bond.force_i, &zero);
    let mut torque_i = select(mask, &bond.torque_i, &zero);
    let mut torque_j = select(mask, &bond.torque_j, &zero);
    let mut energies = [[0.0; LANES]; 3];
    let mut on_bits = 0u8;
    if let Some(c) = contact {
        let on = lanes_of::<P>(&c.on);
        on_bits = on.bits();
        let p = Pair {
            m_i: P::gather(s.mass, &ia),
            m_j: P::gather(s.mass, &ib),
            ..p
        };
        let cl = contact_lanes::<P, ENERGY>(c.law, c.t_over_n, &p, r2, on, &mut hist.contact, dt);
        force_i = select(on, &add(&force_i, &cl.force), &force_i);
        torque_i = select(on, &add(&torque_i, &cl.torque_i), &torque_i);
        torque_j = select(on, &add(&torque_j, &cl.torque_j), &torque_j);
        energies = [
            cl.elastic.to_array(),
            cl.dissipated.to_array(),
            cl.artifact.to_array(),
        ];
    }
    out.force_i = to_arrays(&force_i);
    out.torque_i = to_arrays(&torque_i);
    out.torque_j = to_arrays(&torque_j);
    // Lane masks as bits: the block's lanes past its bonds are neither active nor on.
    let bonded = mask.bits();
    out.present = bonded | on_bits;
    out.bonded = bonded;
    let (sigma, tau) = (P::new(bond.sigma), P::new(bond.tau));
    // NaN stresses (skipped, see `far_from_breaking`) compare false: no break, as the scalar law.
    let broke_sigma = sigma.cmp_gt(P::splat(law.sigma_max_pa)).bits() & bonded;
    out.broke_sigma = broke_sigma;
    out.broke_tau = tau.cmp_gt(P::splat(law.tau_max_pa)).bits() & bonded & !broke_sigma;
    (out.sigma, out.tau) = (bond.sigma, bond.tau);
    if ENERGY {
        out.elastic_energy = mask.blend(bond.elastic, P::ZERO).to_array();
        out.dissipated = mask.blend(bond.dissipated, P::ZERO).to_array();
        // Zero outside the evaluated contacts already (`contact_lanes`).
        [
            out.contact_elastic,
            out.contact_dissipated,
            out.contact_artifact,
        ] = energies;
    }
}
