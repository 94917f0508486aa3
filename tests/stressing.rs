//! The stressing model (DESIGN 3.5a, docs/stressing_model.md) and the strain-indexed rates
//! (DESIGN 3.6): both limits of what a captured aggregate receives against closed-form
//! integrals, the rate's bookkeeping, and the breakage functions' mass balance and grinding
//! limit (one primary) through the PBE.

use comminute::pbe::from_tables::{
    capture_size_m, stressing_rates, ClassBreakage, Conditions, ContactClass, Counted, MillContacts,
};
use comminute::pbe::stressing::{hertz_gap, receive, ContactGeometry, OFFSET_POINTS};
use comminute::pbe::{self, Grid, Scheme, Settings};
use reduced_models::{
    Axis, CaptureProbability, Column, Compression, NodeCurves, OutOfRange, Provenance, Table,
};

/// Curves with `P_B(eps) = eps` and `W(eps) = w0 eps` on nodes 0.1 ... 1.0 (exactly linear, so
/// the interpolation adds nothing) and height `h`.
fn linear_curves(w0: f64, h: f64) -> NodeCurves {
    let strain: Vec<f64> = (1..=10).map(|k| k as f64 / 10.0).collect();
    NodeCurves {
        p_b: strain.clone(),
        work_j: strain.iter().map(|e| w0 * e).collect(),
        height_m: h,
        cum: vec![vec![1.0]; strain.len()],
        strain,
        settled_top: 0.0,
        outside: false,
    }
}

/// A contact with rigid beads (E* so large that the Hertz overlap is nil).
fn rigid(r_eff: f64) -> ContactGeometry {
    ContactGeometry {
        r_eff_m: r_eff,
        m_eff_kg: 1e-5,
        e_star_pa: 1e300,
        capture_diameter_m: 4.0 * r_eff,
    }
}

// Midpoint rule in u on OFFSET_POINTS cells: for the quadratic/cubic integrands below the error
// is at most max|f''|/24 h^2 <= 6/24/256^2 = 4e-6 (a kink where the energy limit starts adds
// at most h^2 as well); 2e-5 leaves a factor of 5.
const QUAD_TOL: f64 = 2e-5;

#[test]
fn displacement_controlled_limit_matches_the_closed_form() {
    // Heavy beads: the energy 1 J dwarfs the work (1e-12 J at full strain). With H = x and rigid
    // beads, eps(u) = 1 - u, u uniform in the active volume with density 2u:
    // <P_B> = int_0^1 2u (1 - u) du = 1/3, and the mean strain the same.
    assert_eq!(OFFSET_POINTS, 256);
    let x = 3e-6;
    let c = linear_curves(1e-12, x);
    let r = receive(&rigid(7.5e-4), 1.0, x, &c);
    assert!((r.p_b - 1.0 / 3.0).abs() < QUAD_TOL, "{}", r.p_b);
    assert!((r.mean_strain - 1.0 / 3.0).abs() < QUAD_TOL);
    assert_eq!(r.energy_limited_share, 0.0);
    // The node split of P_B sums to P_B.
    let s: f64 = r.strain_node_weights.iter().sum();
    assert!((s / r.p_b - 1.0).abs() < 1e-12);
    // A taller aggregate (H = 2x) is strained more at the same gap: eps = 1 - u/2,
    // <P_B> = int 2u (1 - u/2) du = 2/3.
    let r2 = receive(&rigid(7.5e-4), 1.0, x, &linear_curves(1e-12, 2.0 * x));
    assert!((r2.p_b - 2.0 / 3.0).abs() < QUAD_TOL, "{}", r2.p_b);
}

/// Strains beyond the top strain node: outside the table only for the runs that had not
/// stopped at their monolayer (`settled_top`), whose state there was not measured.
#[test]
fn strains_beyond_the_top_node_are_outside_only_for_unsettled_runs() {
    // Nodes 0.1 ... 0.9 with P_B = eps/2 (0.45 at the top, below 1), H = 1.25 x, rigid heavy
    // beads: eps(u) = 1 - u/1.25 exceeds the top for u < 0.125 (a cell edge of the offset
    // quadrature, 32/256), where P_B is the top's 0.45, so the part from beyond the top is
    // int_0^0.125 2u 0.45 du = 0.45/64 times the unsettled share.
    let x = 3e-6;
    let strain: Vec<f64> = (1..=9).map(|k| k as f64 / 10.0).collect();
    for settled in [0.0, 0.5, 1.0] {
        let c = NodeCurves {
            p_b: strain.iter().map(|e| 0.5 * e).collect(),
            work_j: strain.iter().map(|e| 1e-12 * e).collect(),
            height_m: 1.25 * x,
            cum: vec![vec![1.0]; strain.len()],
            strain: strain.clone(),
            settled_top: settled,
            outside: false,
        };
        let r = receive(&rigid(7.5e-4), 1.0, x, &c);
        let want = 0.45 / 64.0 * (1.0 - settled);
        // The midpoint rule is exact for the linear integrand 2u 0.45 on whole cells: rounding.
        assert!(
            (r.p_b_outside - want).abs() < 1e-12,
            "settled {settled}: {} vs {want}",
            r.p_b_outside
        );
    }
}

#[test]
fn energy_limited_limit_and_the_cross_over_match_the_closed_form() {
    // Light beads: energy SE = w0 e_E stops the compression at e_E where the gap would allow
    // more (u < 1 - e_E): <P_B> = e_E (1 - e_E)^2 + int_{1-e_E}^1 2u (1-u) du.
    let (x, w0) = (3e-6, 1e-12);
    let c = linear_curves(w0, x);
    let exact = |e: f64| {
        let a = 1.0 - e;
        e * a * a + (1.0 / 3.0 - (a * a - 2.0 * a * a * a / 3.0))
    };
    let mut last = 0.0;
    for e in [0.02, 0.1, 0.2, 0.5, 0.8, 0.99] {
        let r = receive(&rigid(7.5e-4), w0 * e, x, &c);
        assert!(
            (r.p_b - exact(e)).abs() < QUAD_TOL,
            "e_E {e}: {} vs {}",
            r.p_b,
            exact(e)
        );
        // Energy-limited share: the offsets u < 1 - e_E, mass int_0^{1-e} 2u du = (1-e)^2; the
        // indicator is a step, so the midpoint rule is off by at most one cell's weight 2/256.
        assert!((r.energy_limited_share - (1.0 - e).powi(2)).abs() <= 2.0 / 256.0);
        assert!(r.p_b > last);
        last = r.p_b;
    }
    // Above the work at full strain the energy no longer matters: the displacement limit.
    let r = receive(&rigid(7.5e-4), 2.0 * w0, x, &c);
    assert!((r.p_b - 1.0 / 3.0).abs() < QUAD_TOL);
}

#[test]
fn hertz_flattening_lies_between_the_undeformed_and_the_interpenetration_gap() {
    // Real zirconia beads of 3 mm at a normal energy of 3.5e-7 J (the default mill's median):
    // the Hertz gap is bounded below by r^2/(2R) - delta (rigid interpenetration; the surfaces'
    // displacements outside the contact are >= 0) and above by r^2/(2R), so the strains and
    // <P_B> lie between the rigid value 1/3 and the interpenetration one.
    let g = ContactGeometry::bead_bead(3e-3, 6000.0, 2e11, 0.3);
    let se = 3.5e-7;
    let delta = g.max_overlap_m(se);
    let x = 3e-6;
    for k in 1..200 {
        let r = k as f64 * 1e-6;
        let h = g.gap_m(r, delta);
        let rigid_gap = r * r / (2.0 * g.r_eff_m);
        assert!(
            h <= rigid_gap && h >= (rigid_gap - delta).max(0.0),
            "r {r}: {h}"
        );
    }
    let c = linear_curves(1e-12, x);
    let p = receive(&g, se, x, &c).p_b;
    // Interpenetration: eps = min(1, 1 - u + d), d = delta/x; <P_B> = int 2u min(1, 1-u+d) du
    // = d^2 + int_d^1 2u (1 - u + d) du.
    let d = delta / x;
    let upper = d * d + ((1.0 + d) * (1.0 - d * d) - 2.0 / 3.0 * (1.0 - d * d * d));
    assert!(
        p > 1.0 / 3.0 + 0.1 * d && p < upper + QUAD_TOL,
        "{p} in (1/3, {upper}), d {d}"
    );
    // The gap function itself: zero inside the contact radius.
    let a = (g.r_eff_m * delta).sqrt();
    assert_eq!(hertz_gap(0.5 * a, delta, g.r_eff_m), 0.0);
}

fn prov() -> Provenance {
    Provenance::now("test", "0", None, serde_json::Value::Null, vec![1])
}

/// Compression tables: P_B = clamp((eps - e0)/0.4), e0 = 0.3 at 1e7 Pa, 0.5 at 2e7 Pa; work
/// 1e-13 eps^2 J; height 2 sqrt(5/3) Rg of N primaries; fragments: a share `fine` of the mass at
/// xi <= 2^-10 (below one primary for every parent here) and the rest uniform in xi.
fn compression(fine: f64) -> Compression {
    let strain = vec![0.1, 0.2, 0.4, 0.6, 0.8, 0.9];
    let ns = vec![2.0, 16.0, 128.0, 1024.0];
    let axes = || {
        vec![
            Axis::new("bond_strength", "Pa", vec![1e7, 2e7], true),
            Axis::new("df", "1", vec![2.2], false),
            Axis::new("n_primaries", "1", ns.clone(), true),
            Axis::new("closure_speed", "m/s", vec![1e-3, 10.0], true),
            Axis::new("strain", "1", strain.clone(), false),
        ]
    };
    let mut t = Table::new(
        "compression",
        "test",
        axes(),
        vec![
            Column::new("p_b", "1", ""),
            Column::new("work", "J", ""),
            Column::new("height", "m", ""),
            Column::new("runs", "1", ""),
        ],
        prov(),
    )
    .unwrap();
    let xi: Vec<f64> = (0..=10).rev().map(|k| 0.5f64.powi(k)).collect();
    let mut fa = axes();
    fa.push(Axis::new("xi", "1", xi.clone(), true));
    let mut f = Table::new(
        "compression_fragments",
        "test",
        fa,
        vec![
            Column::new("cum_mass", "1", ""),
            Column::new("parents", "1", ""),
        ],
        prov(),
    )
    .unwrap();
    for flat in 0..t.nodes() {
        let idx = t.unflat(flat);
        let e = strain[idx[4]];
        let e0 = if idx[0] == 0 { 0.3 } else { 0.5 };
        t.set(0, &idx, ((e - e0) / 0.4).clamp(0.0, 1.0));
        t.set(1, &idx, 1e-13 * e * e);
        t.set(2, &idx, capture_size_m(ns[idx[2]], 2.5e-7, 2.2, 1.3));
        t.set(3, &idx, 8.0);
        for (g, &x) in xi.iter().enumerate() {
            let mut j = idx.clone();
            j.push(g);
            let b = if g + 1 == xi.len() {
                1.0
            } else {
                fine + (1.0 - fine) * x
            };
            f.set(0, &j, b);
            f.set(1, &j, 8.0);
        }
    }
    let extra = serde_json::json!({
        "primary_radius_m": 2.5e-7, "primary_density_kg_m3": 2500.0, "kf": 1.3
    });
    t.meta.extra = extra.clone();
    f.meta.extra = extra;
    Compression::from_tables(t, f).unwrap()
}

/// A capture table with P_S = 0.1 + 0.05 ln(v / 1e-3 m/s) / ln(1e4) (0.1 ... 0.15).
fn capture() -> CaptureProbability {
    let v = vec![1e-3, 10.0];
    let mut t = Table::new(
        "capture",
        "test",
        vec![
            Axis::new("velocity", "m/s", v.clone(), true),
            Axis::new("bead_diameter", "m", vec![1e-4, 1e-2], true),
            Axis::new("size", "m", vec![1e-7, 1e-4], true),
            Axis::new("df", "1", vec![2.2], false),
            Axis::new("viscosity", "Pa s", vec![1e-3, 1e-2], true),
        ],
        vec![
            Column::new("p_s", "1", ""),
            Column::new("p_s_lo", "1", ""),
            Column::new("p_s_hi", "1", ""),
            Column::new("stokes_number", "1", ""),
        ],
        prov(),
    )
    .unwrap();
    for flat in 0..t.nodes() {
        let idx = t.unflat(flat);
        let p = 0.1 + 0.05 * idx[0] as f64;
        for c in 0..4 {
            t.set(c, &idx, p);
        }
    }
    CaptureProbability { table: t }
}

fn mill(v_susp: f64) -> MillContacts {
    let d = 1e-3;
    let bb = ContactGeometry::bead_bead(d, 6000.0, 2e11, 0.3);
    let bw = ContactGeometry::bead_wall(d, 6000.0, 2e11, 0.3, 2e11, 0.3);
    let bins = |scale: f64| -> Vec<(f64, f64)> {
        (0..12)
            .map(|k| (1e-10 * 10f64.powf(0.4 * k as f64), scale * (1.0 + k as f64)))
            .collect()
    };
    MillContacts {
        classes: vec![
            ContactClass {
                sliding: Vec::new(),
                kind: "bead-bead",
                geometry: bb,
                bins: bins(1e4),
            },
            ContactClass {
                sliding: Vec::new(),
                kind: "bead-chamber",
                geometry: bw,
                bins: bins(3e3),
            },
            ContactClass {
                sliding: Vec::new(),
                kind: "bead-stirrer",
                geometry: bw,
                bins: bins(1e3),
            },
        ],
        suspension_volume_m3: v_susp,
        bead_diameter_m: d,
        counted: Counted::StressEvents,
    }
}

fn conditions(bond: f64) -> Conditions {
    Conditions {
        df: 2.2,
        bond_strength_pa: bond,
        viscosity_pa_s: 5e-3,
        power_law: None,
        young_product_pa: 1e8,
        young_media_pa: 2e11,
        policy: OutOfRange::Clamp,
    }
}

/// The grid from one primary to 512 primaries, the smallest pivot exactly one primary.
fn grid() -> Grid {
    let v_p = 4.0 / 3.0 * std::f64::consts::PI * 2.5e-7f64.powi(3);
    Grid::geometric(v_p, 512.0 * v_p, 2f64.powf(0.25)).unwrap()
}

#[test]
fn the_rate_is_the_sum_of_its_contacts_per_suspension_volume() {
    let (comp, cap, g) = (compression(0.0), capture(), grid());
    let v_susp = 2.5e-5;
    let sr = stressing_rates(&comp, &cap, &mill(v_susp), &conditions(1e7), &g).unwrap();
    let m = mill(v_susp);
    let c = conditions(1e7);
    let mut checked = 0;
    for (i, &x) in g.pivots().iter().enumerate() {
        // Recomputed here from the parts: sum over contacts c and bins k of
        // f_ck V_act,c P_S P_B,ck, each part from its own function.
        let n = comp.n_of_volume(x);
        let size = capture_size_m(n, 2.5e-7, 2.2, 1.3);
        let mut sum = 0.0;
        for cc in &m.classes {
            for &(se, f) in &cc.bins {
                let v = cc.geometry.velocity_m_s(se);
                let curves = comp.curves(1e7, 2.2, n, v, OutOfRange::Clamp).unwrap();
                let p_s = cap
                    .p_s(
                        v,
                        cc.geometry.capture_diameter_m,
                        size,
                        2.2,
                        5e-3,
                        OutOfRange::Clamp,
                    )
                    .unwrap();
                let p_b = receive(&cc.geometry, se, size, &curves).p_b;
                sum += f * cc.geometry.active_volume_m3(size) * p_s * p_b;
            }
        }
        let s = sr.rate_per_s[i];
        if n < 2.0 - 1e-9 {
            // One primary: the grinding limit.
            assert_eq!(s, 0.0);
            continue;
        }
        assert!(sum > 0.0);
        // Same terms, summed in another order: round-off only.
        assert!(
            (s * v_susp / sum - 1.0).abs() < 1e-12,
            "class {i}: {}",
            s * v_susp / sum
        );
        checked += 1;
    }
    assert!(checked > 30);
    // Per suspension volume: twice the suspension, half the rate, to round-off.
    let sr2 = stressing_rates(&comp, &cap, &mill(2.0 * v_susp), &c, &g).unwrap();
    for (a, b) in sr.rate_per_s.iter().zip(&sr2.rate_per_s) {
        assert!((a - 2.0 * b).abs() <= 1e-14 * a);
    }
    // Every contact kind contributes, with its own active volume (a wall: twice bead-bead's).
    for k in 0..3 {
        assert!(sr
            .terms
            .iter()
            .any(|t| t.contact == k && t.rate_per_s > 0.0));
    }
    let t_bb = sr.terms.iter().find(|t| t.contact == 0).unwrap();
    let t_bw = sr
        .terms
        .iter()
        .find(|t| t.contact == 1 && t.class == t_bb.class)
        .unwrap();
    assert!((t_bw.active_volume_m3 / t_bb.active_volume_m3 - 2.0).abs() < 1e-14);
    // Everything inside the synthetic tables: nothing outside.
    assert!(sr.outside_per_s.iter().all(|&o| o == 0.0));
    // The material matters: stronger bonds (break from strain 0.5 instead of 0.3) break less.
    let strong = stressing_rates(&comp, &cap, &m, &conditions(2e7), &g).unwrap();
    let i = g.len() - 1;
    assert!(strong.rate_per_s[i] < 0.8 * sr.rate_per_s[i]);
}

#[test]
fn a_bond_strength_beyond_the_table_is_counted_outside() {
    let (comp, cap, g) = (compression(0.0), capture(), grid());
    let sr = stressing_rates(&comp, &cap, &mill(1e-5), &conditions(4e7), &g).unwrap();
    for (s, o) in sr.rate_per_s.iter().zip(&sr.outside_per_s) {
        assert_eq!(s, o);
    }
}

#[test]
fn fragments_stop_at_one_primary_and_mass_is_conserved() {
    // 30 % of each event's mass at xi <= 2^-10, below one primary for every parent of <= 512
    // primaries: the breakage function puts it on the one-primary pivot instead.
    let (comp, cap, g) = (compression(0.3), capture(), grid());
    let sr = stressing_rates(&comp, &cap, &mill(1e-6), &conditions(1e7), &g).unwrap();
    let b: &ClassBreakage = &sr.breakage;
    let x = g.pivots();
    for scheme in [Scheme::FixedPivot, Scheme::CellAverage] {
        let m = scheme
            .matrix(
                &g,
                &|x: f64| {
                    let i = g.pivots().partition_point(|&p| p < x * (1.0 - 1e-12));
                    sr.rate_per_s[i.min(g.len() - 1)]
                },
                b,
            )
            .unwrap();
        for k in 1..g.len() {
            let s = m.rates()[k];
            let net: f64 = (0..=k).map(|i| x[i] * m.get(i, k)).sum();
            assert!(net.abs() <= 1e-12 * s * x[k], "{scheme:?} class {k}: {net}");
        }
    }
    // One hour of grinding from 512-primary parents, fast enough that most mass reaches the
    // limit.
    let mut n0 = vec![0.0; g.len()];
    n0[g.len() - 1] = 1.0;
    let rate = |y: f64| {
        let i = g.pivots().partition_point(|&p| p < y * (1.0 - 1e-12));
        sr.rate_per_s[i.min(g.len() - 1)]
    };
    let run = pbe::simulate(
        &g,
        &rate,
        b,
        Scheme::FixedPivot,
        &n0,
        &[600.0, 3600.0],
        Settings::default(),
    )
    .unwrap();
    let m0 = g.moments01(&n0).1;
    for n in &run.states {
        let m = g.moments01(n).1;
        // Lower-triangular implicit solves with columns conserving mass to 1e-12: the total
        // mass is kept to round-off of the sums.
        assert!((m / m0 - 1.0).abs() < 1e-12, "{}", m / m0 - 1.0);
        assert!(n.iter().all(|v| *v >= 0.0));
    }
    // Nothing below one primary (the smallest pivot is the primary: exactly zero), and the
    // one-primary class holds the fine share of every event that happened.
    let last = run.states.last().unwrap();
    let at_primary = x[0] * last[0] / m0;
    assert!(at_primary > 0.3 * (1.0 - last[g.len() - 1] * x[g.len() - 1] / m0) - 1e-9);
    let v_p = sr.primary_volume_m3;
    assert!((x[0] / v_p - 1.0).abs() < 1e-12);
    let below: f64 = (0..g.len())
        .filter(|&i| x[i] < v_p * (1.0 - 1e-9))
        .map(|i| x[i] * last[i])
        .sum();
    assert!(below / m0 < 1e-6);
}

/// The energy-limited branch against the project's own light-bead reference runs: the shipped
/// `[fracture]` study stresses the same aggregates between two free 10 um beads at given
/// stress energies (reduced mass 75-300 times the aggregate's: energy-limited). The stressing
/// model built from the plate compressions alone predicts, for an aggregate on the axis, the
/// strain `W^-1(SE)` and so `P_B(SE)`; its 50 % energy must match the bead runs' fitted E50.
#[test]
fn energy_limited_branch_predicts_the_light_bead_runs() {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/tables/default");
    let comp = Compression::read(&dir).unwrap();
    let beads = reduced_models::FractureProbability::read(&dir).unwrap();
    let m_bead = 6000.0 * std::f64::consts::PI / 6.0 * 1e-15; // 10 um, 6000 kg/m^3
    for n in [64.0, 256.0] {
        let p = |ln_se: f64| {
            let se = ln_se.exp();
            // SE = 1/2 (m/2) v^2 for the two equal beads.
            let v = (4.0 * se / m_bead).sqrt();
            let c = comp.curves(1e7, 2.2, n, v, OutOfRange::Clamp).unwrap();
            let eps = c.strain_of_work(se).unwrap_or(1.0);
            c.p_b_at(eps)
        };
        let (mut a, mut b) = ((1e-16f64).ln(), (1e-10f64).ln());
        assert!(p(a) < 0.5 && p(b) >= 0.5);
        for _ in 0..100 {
            let m = 0.5 * (a + b);
            if p(m) < 0.5 {
                a = m;
            } else {
                b = m;
            }
        }
        let predicted = (0.5 * (a + b)).exp();
        let observed = beads
            .e50_j(n, 2.2, 1e7, OutOfRange::Error)
            .unwrap()
            .unwrap();
        // Plates against 10 um spheres of the aggregate's size, on-axis only, 6 and 8 runs per
        // node (P_B steps of 1/6 and 1/8 between energy nodes a factor 2.7 apart): the same E50
        // within a factor 3 (measured 1.03 at N = 64, 1.89 at N = 256).
        let ratio = predicted / observed;
        assert!(
            ratio > 1.0 / 3.0 && ratio < 3.0,
            "N {n}: predicted {predicted:e} J, bead runs {observed:e} J"
        );
    }
}

/// The capture table above with a sliding axis [0, 4]: P_S rises by 0.04 from no sliding to a
/// sliding ratio of 4, linearly.
fn capture_sliding() -> CaptureProbability {
    let head_on = capture().table;
    let mut axes = head_on.meta.axes.clone();
    axes.push(Axis::new("sliding_ratio", "1", vec![0.0, 4.0], false));
    let mut t = Table::new(
        "capture",
        "test",
        axes,
        head_on.meta.columns.clone(),
        prov(),
    )
    .unwrap();
    for flat in 0..t.nodes() {
        let idx = t.unflat(flat);
        let p = 0.1 + 0.05 * idx[0] as f64 + 0.04 * idx[5] as f64;
        for c in 0..4 {
            t.set(c, &idx, p);
        }
    }
    CaptureProbability { table: t }
}

#[test]
fn sliding_contacts_take_their_capture_probability_and_their_share_is_counted() {
    let (comp, g) = (compression(0.0), grid());
    let v_susp = 2.5e-5;
    let shares = vec![(0.5, 0.3), (2.0, 0.5), (3.0, 0.2)];
    let mut m = mill(v_susp);
    for cc in &mut m.classes {
        cc.sliding = vec![shares.clone(); cc.bins.len()];
    }
    let c = conditions(1e7);
    let (head, slide) = (capture(), capture_sliding());
    assert!(!head.has_sliding() && slide.has_sliding());
    let sr = stressing_rates(&comp, &slide, &m, &c, &g).unwrap();
    let i = g.len() - 1;
    let x = g.pivots()[i];
    let n = comp.n_of_volume(x);
    let size = capture_size_m(n, 2.5e-7, 2.2, 1.3);
    let (mut sum, mut oblique) = (0.0, 0.0);
    for cc in &m.classes {
        for &(se, f) in &cc.bins {
            let v = cc.geometry.velocity_m_s(se);
            let curves = comp.curves(1e7, 2.2, n, v, OutOfRange::Clamp).unwrap();
            let p_b = receive(&cc.geometry, se, size, &curves).p_b;
            let base = f * cc.geometry.active_volume_m3(size) * p_b;
            for &(s, share) in &shares {
                let p_s = slide
                    .p_s_sliding(
                        v,
                        cc.geometry.capture_diameter_m,
                        size,
                        2.2,
                        5e-3,
                        s,
                        OutOfRange::Clamp,
                    )
                    .unwrap();
                // Linear on the sliding axis: 0.01 per unit of the ratio above head-on.
                let p0 = head
                    .p_s(
                        v,
                        cc.geometry.capture_diameter_m,
                        size,
                        2.2,
                        5e-3,
                        OutOfRange::Clamp,
                    )
                    .unwrap();
                assert!((p_s - p0 - 0.01 * s).abs() < 1e-14);
                sum += base * share * p_s;
                if s > 1.0 {
                    oblique += base * share * p_s;
                }
            }
        }
    }
    assert!((sr.rate_per_s[i] * v_susp / sum - 1.0).abs() < 1e-12);
    assert!((sr.oblique_per_s[i] * v_susp / oblique - 1.0).abs() < 1e-12);
    assert!(sr.outside_per_s.iter().all(|&o| o == 0.0));
    // A head-on table takes every ratio head-on: the rate of the split equals the rate without
    // it, and the oblique share is the share of the contacts above 1 (0.7).
    let plain = stressing_rates(&comp, &head, &mill(v_susp), &c, &g).unwrap();
    let split = stressing_rates(&comp, &head, &m, &c, &g).unwrap();
    assert!((split.rate_per_s[i] / plain.rate_per_s[i] - 1.0).abs() < 1e-12);
    assert!((split.oblique_per_s[i] / split.rate_per_s[i] - 0.7).abs() < 1e-12);
    assert!(plain.oblique_per_s.iter().all(|&o| o == 0.0));
    // A sliding ratio beyond the axis is outside the tables (then clamped to the edge).
    for cc in &mut m.classes {
        cc.sliding = vec![vec![(0.5, 0.5), (6.0, 0.5)]; cc.bins.len()];
    }
    let beyond = stressing_rates(&comp, &slide, &m, &c, &g).unwrap();
    assert!((beyond.outside_per_s[i] / beyond.rate_per_s[i] - 1.0).abs() < 1e-12);
}

/// The initial breakage rate per unit of the mill's contact power, `S / P`, of a product's feed
/// class in a mill whose bead-bead contacts (1 mm zirconia beads) have a log-normal normal
/// energy of median `median_j` and log-spread 2.0 (the default mill's p10-p90 span, 1.9e-8 to
/// 3.2e-6 J, is `e^(+-1.28 * 2.0)` about its median), with a material's tables.
fn rate_per_power(comp: &Compression, cap: &CaptureProbability, n_feed: f64, median_j: f64) -> f64 {
    let bond = comp.axis(0).points[comp.axis(0).points.len() / 2];
    let s = 2.0f64;
    let bins: Vec<(f64, f64)> = (0..81)
        .map(|k| {
            let z = -4.0 + 0.1 * k as f64;
            (median_j * (s * z).exp(), (-0.5 * z * z).exp())
        })
        .collect();
    // Normalised to one watt of contact power: sum f SE = 1 W.
    let p: f64 = bins.iter().map(|(e, f)| e * f).sum();
    let bins = bins.into_iter().map(|(e, f)| (e, f / p)).collect();
    let mill = MillContacts {
        classes: vec![ContactClass {
            sliding: Vec::new(),
            kind: "bead-bead",
            geometry: ContactGeometry::bead_bead(1e-3, 6000.0, 2e11, 0.3),
            bins,
        }],
        suspension_volume_m3: 1e-5,
        bead_diameter_m: 1e-3,
        counted: Counted::StressEvents,
    };
    let v_p = 4.0 / 3.0 * std::f64::consts::PI * comp.primary_radius_m.powi(3);
    let g = Grid::geometric(v_p, 256.0 * v_p, 2f64.powf(0.25)).unwrap();
    let sr = stressing_rates(comp, cap, &mill, &conditions(bond), &g).unwrap();
    let i = g
        .pivots()
        .iter()
        .position(|&x| x >= n_feed * v_p * (1.0 - 1e-9))
        .unwrap();
    sr.rate_per_s[i]
}

/// Kwade's stress-energy optimum from the model's two scales: at a fixed power the contacts
/// are fewer the more energy each brings, so the rate per watt falls with the stress energy
/// once every contact breaks what it catches (over-stressing), and rises with it while the
/// contacts are too weak to crush the aggregate to its breaking strain (energy-limited). The
/// strong product (data/tables/strong, its 10-primary feed: the weakest runs break from about
/// 1e-9 J, half of them by 3e-8 J) has its optimum inside the energies of a lab mill's
/// contacts; the default product (1e-14 ... 1e-13 J) is over-stressed by all of them.
#[test]
fn a_product_inside_the_mills_stress_energies_has_a_stress_energy_optimum() {
    let medians: Vec<f64> = (0..15)
        .map(|k| 1e-12 * 10f64.powf(0.5 * k as f64))
        .collect();
    for (material, n) in [("data/tables/strong", 10.0), ("data/tables/default", 64.0)] {
        let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join(material);
        let comp = Compression::read(&dir).unwrap();
        let cap = CaptureProbability::read(&dir).unwrap();
        let s: Vec<f64> = medians
            .iter()
            .map(|&m| rate_per_power(&comp, &cap, n, m))
            .collect();
        let table: Vec<String> = medians
            .iter()
            .zip(&s)
            .map(|(m, v)| format!("{m:.2e} J: {v:.3e}"))
            .collect();
        let k = (0..s.len()).max_by(|&a, &b| s[a].total_cmp(&s[b])).unwrap();
        if material.ends_with("strong") {
            // An interior maximum, well above both ends of the seven decades (measured: at a
            // median of 3.2e-11 J, 4.8 times the rate per watt at 1e-12 J and 1.9e3 times that
            // at 1e-5 J). The left side is the energy-limited branch (contacts that cannot crush the
            // aggregate to its breaking strain) with P_S falling at the slower approaches; the
            // default product sees the same capture and no optimum.
            assert!(k > 0 && k + 1 < s.len(), "no interior optimum: {table:?}");
            assert!(
                s[k] > 2.0 * s[0] && s[k] > 2.0 * s[s.len() - 1],
                "a flat optimum: {table:?}"
            );
        } else {
            // Over-stressed at every median from 1e-12 J up: S/P falls at every step.
            assert!(
                s.windows(2).all(|w| w[1] < w[0]),
                "the default product is not over-stressed throughout: {table:?}"
            );
        }
    }
}
