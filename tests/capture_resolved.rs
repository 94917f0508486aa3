//! The resolved check of the capture model (`capture::resolved`): the lattice Boltzmann squeeze
//! flow between two spheres at a frozen gap against mass conservation (the radial flux
//! `-pi r^2 dh0/dt`) and against the Reynolds lubrication force with its known corrections
//! (Jeffrey & Onishi 1984); tracers that do not move reproduce the geometric limit of `P_S`;
//! a run is deterministic.

use comminute::capture::resolved::{
    run, scaled_case, sphere_geometric_limit, with_stokes_number, ResolvedSettings, SqueezeFlow,
    StartVelocity, TracerSet,
};
use std::f64::consts::PI;

/// `X11A - X12A` of two equal spheres near contact, `xi = h0 / R` (Jeffrey & Onishi 1984):
/// the force on each sphere of a pair approaching at relative speed `V` over `6 pi mu R V/2`.
fn jeffrey_onishi_approach(xi: f64) -> f64 {
    let l = (1.0 / xi).ln();
    0.5 / xi + 0.45 * l + (0.995_419 + 0.350_153) + 0.053_571_4 * xi * l
}

/// A frozen gap with moving walls (the instantaneous squeeze flow), run to a steady state.
fn frozen(radius: f64, gap: f64, tau: f64, rate: f64, steps: usize) -> SqueezeFlow {
    let n = [
        (2.0 * radius) as usize,
        (2.0 * radius) as usize,
        (3.0 * radius + gap) as usize,
    ];
    let mut f = SqueezeFlow::new(n, radius, gap, tau).expect("box");
    f.set_spheres(gap, rate);
    for _ in 0..steps {
        f.step();
    }
    f
}

#[test]
fn frozen_squeeze_flow_conserves_the_flux_and_gives_the_lubrication_force() {
    // R = 16 cells, centre gaps 0.12 R and 0.24 R (1.9 and 3.8 cells), each sphere moving at
    // 0.002 toward the other, nu = 1/3: Re = v R / nu = 0.19, near Stokes flow.
    let (radius, tau, rate) = (16.0, 1.5, -0.004);
    let nu = (tau - 0.5) / 3.0;
    let mut forces = Vec::new();
    for xi in [0.12, 0.24] {
        let h0 = xi * radius;
        let f = frozen(radius, h0, tau, rate, 3000);
        for rr in [0.5, 1.0, 1.5] {
            let r = rr * (radius * h0).sqrt();
            let ratio = f.radial_flux(r, 16) / (-PI * r * r * rate);
            eprintln!("xi {xi}: flux at r = {rr} sqrt(R h0) over -pi r^2 dh0/dt: {ratio:.4}");
            // Mass conservation makes it 1 for an incompressible flow. The lattice flux falls
            // short near the axis, where the local gap h(r) spans few nodes, by an error of
            // second order in the nodes across it: measured (1 - ratio) h^2 from 0.4 to 0.85
            // here (9.5 % at 2.4 cells, 3.7 % at 4.8, 0.9 % at 6.2), so the bound is 1/h^2.
            let h = f.local_gap(r);
            assert!(
                (ratio - 1.0).abs() < 1.0 / (h * h),
                "flux ratio {ratio} at r {r} (local gap {h} cells)"
            );
        }
        let lub = 6.0 * PI * nu * (0.5 * radius).powi(2) * (-rate) / h0;
        let fz = f.force_z();
        eprintln!(
            "xi {xi}: force {fz:.5e} over the leading lubrication force {:.4}, Jeffrey-Onishi \
             {:.4}; max |drho| {:.4}",
            fz / lub,
            jeffrey_onishi_approach(xi) * 2.0 * xi,
            f.max_density_deviation()
        );
        forces.push((xi, fz));
    }
    // The difference of the forces at the two gaps: the O(1) part of the resistance (the
    // spheres' outer Stokes drag, raised by the periodic images of the box) cancels, the
    // lubrication part 0.5/xi + 0.45 ln(1/xi) remains.
    let unit = 6.0 * PI * nu * radius * (-rate) / 2.0;
    let want = jeffrey_onishi_approach(forces[0].0) - jeffrey_onishi_approach(forces[1].0);
    let got = (forces[0].1 - forces[1].1) / unit;
    eprintln!("force difference over 6 pi mu R V/2: {got:.4}, Jeffrey-Onishi {want:.4}");
    // Tolerance: the near-field series is truncated at O(xi ln xi) (a few % at xi = 0.24), the
    // gap of 1.9 cells at xi = 0.12 is resolved by two nodes, and Re = 0.19 adds inertia: 10 %.
    assert!(
        (got / want - 1.0).abs() < 0.10,
        "force difference {got} vs {want}"
    );
}

fn small_settings() -> ResolvedSettings {
    ResolvedSettings {
        radius_cells: 12,
        speed_lu: 0.01,
        tracers: 6000,
        ..ResolvedSettings::default()
    }
}

#[test]
fn immobile_tracers_give_the_geometric_limit() {
    let s = small_settings();
    let case = scaled_case(0.18, 1.0, 4.0, 0.4, s.pre_gap_over_size);
    // tau 1e9 s: the tracers keep their start position (the run lasts about 1e-1 s).
    let sets = [TracerSet {
        relaxation_time_s: 1e9,
        start: StartVelocity::Rest,
    }];
    let r = run(&case, &sets, &s).expect("run");
    let e = &r.sets[0];
    eprintln!(
        "immobile: P_S {:.4} [{:.4}, {:.4}], sphere limit {:.4}, paraboloid (1 - h_f/x)^2 {:.4}",
        e.p_s, e.p_s_ci95[0], e.p_s_ci95[1], r.p_s_geometric_sphere, r.p_s_geometric_parabolic
    );
    // The closest gap is the case's minimum gap, 0.4 x.
    assert!((r.closest_gap_cells / r.size_cells - 0.4).abs() < 1e-9);
    // Sampling only: the limit must lie in the 95 % interval (fails 1 time in 20 for a
    // random seed; the seed is fixed).
    assert!(
        e.p_s_ci95[0] <= r.p_s_geometric_sphere && r.p_s_geometric_sphere <= e.p_s_ci95[1],
        "P_S {} not around {}",
        e.p_s,
        r.p_s_geometric_sphere
    );
    // The sphere limit is the paraboloid one times 1 - (x - h_f)/(3R).
    let want = sphere_geometric_limit(12.0, r.size_cells, r.closest_gap_cells);
    assert!((want / r.p_s_geometric_parabolic - (1.0 - 0.6 * 0.18 / 3.0)).abs() < 1e-12);
}

#[test]
fn a_resolved_run_is_deterministic_and_fluid_following_tracers_escape() {
    let s = ResolvedSettings {
        tracers: 2000,
        ..small_settings()
    };
    let case = scaled_case(0.18, 1.0, 4.0, 0.4, s.pre_gap_over_size);
    let c = with_stokes_number(&case, 0.01).expect("case");
    let tau = c.particle().expect("aggregate").relaxation_time_s;
    let sets = [TracerSet {
        relaxation_time_s: tau,
        start: StartVelocity::Filtered,
    }];
    let a = run(&case, &sets, &s).expect("run");
    let b = run(&case, &sets, &s).expect("run");
    assert_eq!(a.sets[0].captured, b.sets[0].captured);
    assert_eq!(a.sets[0].p_s.to_bits(), b.sets[0].p_s.to_bits());
    assert_eq!(a.mass_drift.to_bits(), b.mass_drift.to_bits());
    // Tracers that follow the fluid are carried out of the gap: fewer are caught than of the
    // immobile ones (0.35), by far more than the sampling spread.
    eprintln!(
        "St 0.01: P_S {:.4} [{:.4}, {:.4}]; geometric {:.4}",
        a.sets[0].p_s, a.sets[0].p_s_ci95[0], a.sets[0].p_s_ci95[1], a.p_s_geometric_sphere
    );
    assert!(a.sets[0].p_s_ci95[1] < 0.6 * a.p_s_geometric_sphere);
}

#[test]
fn the_start_driver_reproduces_the_model_with_its_own_start() {
    use comminute::capture::resolved::model::{self, ModelStart};
    use comminute::capture::{estimate_with, Settings};
    let case = with_stokes_number(&scaled_case(0.18, 1.0, 4.0, 0.4, 5.5), 1.0).expect("case");
    let d = Settings::default();
    let n = 20_000;
    let m = estimate_with(&case, n, 7, &d).expect("model");
    let k = model::estimate(
        &case,
        ModelStart::Laguerre,
        5.5,
        d.time_step,
        d.margin,
        n,
        7,
    )
    .expect("driver");
    eprintln!(
        "model {} captured, driver {} (P_S {:.4} / {:.4})",
        m.captured, k.captured, m.p_s, k.p_s
    );
    // Same start positions (same seed and streams), path, flow, steps and capture rule: the
    // counts agree but for starts that the rounding of r moves across the capture boundary.
    assert!(m.captured.abs_diff(k.captured) <= 2);
}

#[test]
fn the_model_in_the_sphere_gap_has_the_sphere_geometric_limit() {
    use comminute::capture::resolved::model::{estimate_in, ModelGap, ModelStart};
    // St 1e6: the aggregates do not move over the approach.
    let case = with_stokes_number(&scaled_case(0.18, 1.0, 4.0, 0.4, 5.5), 1e6).expect("case");
    let x = case.size_m;
    let big_r = 0.5 * case.bead_diameter_m;
    for (gap, want) in [
        (ModelGap::Paraboloid, (1.0f64 - 0.4).powi(2)),
        (ModelGap::Sphere, sphere_geometric_limit(big_r, x, 0.4 * x)),
    ] {
        let m =
            estimate_in(&case, ModelStart::Rest, gap, 5.5, 0.05, 0.25, 20_000, 3).expect("model");
        eprintln!(
            "{gap:?}: P_S {:.4} [{:.4}, {:.4}], limit {want:.4}",
            m.p_s, m.p_s_ci95[0], m.p_s_ci95[1]
        );
        // Sampling only: the limit lies in the 95 % interval (seed fixed).
        assert!(
            m.p_s_ci95[0] <= want && want <= m.p_s_ci95[1],
            "{gap:?}: {} vs {want}",
            m.p_s
        );
    }
}
