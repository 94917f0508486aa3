//! Lattice Boltzmann drag against reference results (DESIGN 3.3). Small lattices: the
//! tolerances come from the measured convergence (README "Resolved drag"; the 1 % at radius 8
//! and the full study are in `comminute bench drag`).

use comminute::drag::solver::{Boundary, Precision, RunParams};
use comminute::drag::{single_sphere, sphere_array};

fn params() -> RunParams {
    RunParams::default()
}

#[test]
fn sphere_arrays_match_zick_homsy_at_radius_6() {
    // Measured at radius ~6 with CLI walls: +0.14, +0.27, -0.70, +1.03 % (radius 8: within
    // 0.52 %); 1.5 % leaves room for rounding differences, not for a wrong solver (halfway
    // bounce-back at the same resolution is off by up to 7.7 %).
    for (phi, k_zh) in [
        (0.027, 2.008),
        (0.064, 2.810),
        (0.125, 4.292),
        (0.216, 7.442),
    ] {
        let s = sphere_array(phi, 6.0, &params()).unwrap();
        assert!(s.run.converged, "phi {phi} not steady");
        let err = s.k / k_zh - 1.0;
        assert!(
            err.abs() < 0.015,
            "phi {phi}: K = {} vs {k_zh} ({:+.2} %)",
            s.k,
            100.0 * err
        );
        // Force balance: momentum exchange equals the body force on the fluid at steady state
        // (1e-4: the steady-state tolerance 1e-6 per check times the relaxation time in checks).
        let kme = s.k_momentum_exchange * (1.0 - s.phi_voxels) / (1.0 - s.phi);
        assert!(
            (s.run.force_me[0] / s.run.force_body[0] - 1.0).abs() < 1e-4,
            "phi {phi}: momentum exchange {} vs body force {} (K_me {kme})",
            s.run.force_me[0],
            s.run.force_body[0]
        );
    }
}

#[test]
fn single_sphere_with_hasimoto_recovers_stokes() {
    // Radius 6 in a 30^3 box (a/L = 0.2, where the Hasimoto series is within 0.3 % of Zick &
    // Homsy): measured 0.9983. 1 % is the figure.
    let s = single_sphere(6.0, 30, &params()).unwrap();
    assert!(s.run.converged);
    assert!(
        (s.unbounded_over_stokes - 1.0).abs() < 0.01,
        "F / (6 pi mu a U) = {}",
        s.unbounded_over_stokes
    );
}

#[test]
fn steady_drag_does_not_depend_on_tau_even_near_one_half() {
    // TRT with Lambda = 3/16 and CLI walls: the steady state is independent of the viscosity;
    // tau = 0.55 (nu = 0.017) against the default tau = 10. Measured difference 4e-5 (steady-state
    // tolerance); 1e-3 is far below the 3 % a viscosity-dependent wall gives here (BFL).
    let p = |tau| RunParams { tau, ..params() };
    let a = sphere_array(0.125, 4.0, &p(0.55)).unwrap();
    let b = sphere_array(0.125, 4.0, &p(10.0)).unwrap();
    assert!(a.run.converged && b.run.converged);
    assert!((a.k / b.k - 1.0).abs() < 1e-3, "{} vs {}", a.k, b.k);
}

#[test]
fn f32_storage_matches_f64() {
    // Shifted populations in f32 keep 7 digits of the deviations; with the collision in f32
    // arithmetic too, measured agreement 6e-8 here (up to 6e-6 at radius 8, `comminute bench
    // drag --parts precision`); 1e-4 is well below the discretisation error (1 %).
    let p = |precision| RunParams {
        precision,
        ..params()
    };
    let a = sphere_array(0.216, 4.0, &p(Precision::F32)).unwrap();
    let b = sphere_array(0.216, 4.0, &p(Precision::F64)).unwrap();
    assert!(a.run.converged && b.run.converged);
    assert!((a.k / b.k - 1.0).abs() < 1e-4, "{} vs {}", a.k, b.k);
    // f32 storage with f64 arithmetic: measured 1e-8.
    let m = sphere_array(0.216, 4.0, &p(Precision::Mixed)).unwrap();
    assert!((m.k / b.k - 1.0).abs() < 1e-6, "{} vs {}", m.k, b.k);
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let one = rayon::ThreadPoolBuilder::new()
        .num_threads(1)
        .build()
        .unwrap();
    let two = rayon::ThreadPoolBuilder::new()
        .num_threads(2)
        .build()
        .unwrap();
    let a = one.install(|| sphere_array(0.125, 4.0, &params()).unwrap());
    let b = two.install(|| sphere_array(0.125, 4.0, &params()).unwrap());
    // Race-free in-place update and fixed-order sums: bitwise equal.
    assert_eq!(a.k.to_bits(), b.k.to_bits());
    assert_eq!(a.run.steps, b.run.steps);
}

#[test]
fn halfway_bounce_back_is_worse_than_cli() {
    // The staircase of halfway bounce-back at radius 6, phi 0.216: measured +7.7 % against
    // +1.0 % with CLI walls; CLI must be the closer of the two to Zick & Homsy.
    let hb = RunParams {
        boundary: Boundary::Halfway,
        ..params()
    };
    let h = sphere_array(0.216, 6.0, &hb).unwrap();
    let c = sphere_array(0.216, 6.0, &params()).unwrap();
    assert!(
        (c.k / 7.442 - 1.0).abs() < (h.k / 7.442 - 1.0).abs(),
        "CLI {} halfway {}",
        c.k,
        h.k
    );
}

#[test]
fn hard_cases_near_touching_and_two_cells_per_radius() {
    // Spheres nearly touching: phi = 0.52 leaves a gap of 0.02 cells at radius 4 and 0.03 at
    // radius 6, far below one cell (the interpolated walls fall back to halfway bounce-back on
    // links crossing the gap). Measured K = 41.10 and 41.84 (1.8 % apart); 3 % checks that the
    // solver stays stable and resolution-consistent there.
    let a = sphere_array(0.52, 4.0, &params()).unwrap();
    let b = sphere_array(0.52, 6.0, &params()).unwrap();
    assert!(a.run.converged && b.run.converged);
    assert!((a.k / b.k - 1.0).abs() < 0.03, "{} vs {}", a.k, b.k);
    // A primary of 2 lattice units (radius 1.86 in a 6^3 box): measured +1.3 % against Zick &
    // Homsy at phi 0.125; 5 % is what the convergence study allows at this resolution.
    let c = sphere_array(0.125, 2.0, &params()).unwrap();
    assert!(c.run.converged);
    assert!((c.k / 4.292 - 1.0).abs() < 0.05, "K = {}", c.k);
}

#[test]
fn poiseuille_channel_is_exact_with_the_magic_parameter() {
    // Plane channel, one solid layer at z = 0 (periodic), fluid z = 1..H. TRT with Lambda = 3/16
    // and halfway bounce-back reproduce the parabola u(z) = f/(2 nu) (z - 1/2)(H + 1/2 - z)
    // exactly at the nodes, for any tau (Ginzburg et al. 2008), so the superficial velocity
    // matches the discrete sum to the steady-state tolerance (1e-6 per check): 1e-5.
    use comminute::drag::geometry::Dims;
    use comminute::drag::lattice::viscosity;
    use comminute::drag::solver::solve;
    let h = 8usize;
    let dims = Dims {
        nx: 4,
        ny: 4,
        nz: h + 1,
    };
    let mut solid = vec![false; dims.cells()];
    for y in 0..4 {
        for x in 0..4 {
            solid[dims.index(x, y, 0)] = true;
        }
    }
    let f = 1e-5;
    for tau in [0.8, 10.0] {
        let p = RunParams {
            tau,
            boundary: Boundary::Halfway,
            ..params()
        };
        let run = solve(dims, &solid, None, [f, 0.0, 0.0], &p).unwrap();
        assert!(run.converged);
        let nu = viscosity(tau);
        let sum: f64 = (1..=h)
            .map(|z| f / (2.0 * nu) * (z as f64 - 0.5) * (h as f64 + 0.5 - z as f64))
            .sum();
        let want = sum / (h + 1) as f64;
        let got = run.u_superficial[0];
        assert!(
            (got / want - 1.0).abs() < 1e-5,
            "tau {tau}: {got} vs {want}"
        );
    }
}

#[test]
fn drive_along_x_y_z_agree_through_the_vectorised_rows() {
    // A sphere centred in a 16^3 cube is symmetric under permutations of the axes, and so is
    // D3Q19: the drag must not depend on the drive axis. x is the direction the kernel
    // vectorises along (batches of 16 cells in f32, 8 in f64, copied across the periodic edge
    // of each row), y and z are not, so an error in the batched streaming breaks the symmetry.
    // Measured agreement 5e-9 (f32) and 2e-16 (f64): the axes differ only in the rounding
    // order; 1e-5 is far below any streaming error (which moves K by percents). K must also be
    // Zick & Homsy's: measured -1.7 % at this radius (4.97), between the -3.6 % at radius 4 and
    // the -0.7 % at radius 6 of the convergence study (README); bound 2.5 %.
    use comminute::drag::drive;
    use comminute::drag::geometry::{Dims, Sphere};
    let l = 16;
    let dims = Dims::cube(l);
    let phi = 0.125;
    let a = l as f64 / (4.0 * std::f64::consts::PI / (3.0 * phi)).cbrt();
    let c = (l as f64 - 1.0) / 2.0;
    let spheres = [Sphere {
        centre: [c; 3],
        radius: a,
    }];
    for precision in [Precision::F32, Precision::F64] {
        let p = RunParams {
            precision,
            ..params()
        };
        let k: Vec<f64> = (0..3)
            .map(|axis| {
                let (r_box, run) = drive(dims, &spheres, axis, &p).unwrap();
                assert!(run.converged, "{precision:?} axis {axis}");
                r_box / a
            })
            .collect();
        for axis in 1..3 {
            assert!(
                (k[axis] / k[0] - 1.0).abs() < 1e-5,
                "{precision:?}: K along axis {axis} {} vs x {}",
                k[axis],
                k[0]
            );
        }
        assert!(
            (k[0] / 4.292 - 1.0).abs() < 0.025,
            "{precision:?}: K = {}",
            k[0]
        );
    }
}
