//! The hydrodynamic route of dispersing with the drag correction of the drag module: primaries
//! shielded within their fragment by the RPY rigid-body solve (`--drag rpy`), against the
//! analytic critical extension rate of a bonded doublet, and the RPY friction of aggregates.

use aggregates::{generate, FractalParams};
use comminute::dem::bond::ParallelBond;
use comminute::dem::shielding::rpy_resistances;
use comminute::fracture::{run, BondChoice, DragModel, FractureConfig, PrimaryMaterial, Stressing};
use nalgebra::{UnitQuaternion, Vector3};
use std::f64::consts::PI;

const MU: f64 = 1e-3;
const A: f64 = 1e-6;
const SIGMA_C: f64 = 5e6;
const LAMBDA: f64 = 0.5;

fn config(rate: f64, drag: DragModel) -> FractureConfig {
    FractureConfig {
        material: PrimaryMaterial {
            density_kg_m3: 2500.0,
            youngs_pa: 1e9,
            poisson: 0.25,
            restitution: 0.5,
            friction: 0.5,
        },
        bond: BondChoice::Parallel(ParallelBond {
            radius_factor: LAMBDA,
            youngs_pa: 1e9,
            shear_pa: 4e8,
            // Critically damped bond: the drag is switched on at full slip at t = 0 (a step
            // load), and an underdamped bond would overshoot the static tension (16 % at 0.5).
            beta: 1.0,
            sigma_c_pa: SIGMA_C,
            tau_c_pa: 1e30,
        }),
        bond_factor: 1.001,
        stressing: Stressing::Flow {
            flow: comminute::dem::fluid::Flow::Extension { rate_per_s: rate },
            // 18 drag relaxation times m / (6 pi mu a) = 5.6e-7 s: the tension has settled.
            duration_s: 1e-5,
        },
        viscosity_pa_s: Some(MU),
        drag,
        dt_fraction: 0.2,
        samples: 20,
    }
}

/// A touching doublet on the extension axis: each sphere sits where the fluid moves at
/// `rate a` outward, so the bond carries `R 6 pi mu a^2 rate` (R = 1 free-draining, 8/13 for
/// the RPY-shielded pair along its axis) and breaks in tension above
/// `rate* = sigma_c pi (lambda a)^2 / (R 6 pi mu a^2)`.
#[test]
fn doublet_in_extension_breaks_at_the_analytic_critical_rate() {
    let pos = [Vector3::new(-A, 0.0, 0.0), Vector3::new(A, 0.0, 0.0)];
    let r = [A, A];
    let q = UnitQuaternion::identity();
    for (drag, along) in [
        (DragModel::FreeDraining, 1.0),
        (DragModel::RpyShielded, 8.0 / 13.0),
    ] {
        let critical = SIGMA_C * PI * (LAMBDA * A).powi(2) / (along * 6.0 * PI * MU * A * A);
        // +-5 %: the bond stretches by sigma_c L / E = 1e-8 m (0.5 % of a) before it breaks,
        // which moves the spheres into faster fluid by as much; the bond is critically damped,
        // so the step load does not overshoot.
        let below = run(&pos, &r, &q, &config(0.95 * critical, drag)).unwrap();
        let above = run(&pos, &r, &q, &config(1.05 * critical, drag)).unwrap();
        assert_eq!(below.bonds_initial, 1);
        assert_eq!(
            below.broken_sigma + below.broken_tau,
            0,
            "{drag:?}: broke at 0.95 of the critical rate {critical:.3e} 1/s"
        );
        assert_eq!(
            above.broken_sigma, 1,
            "{drag:?}: held at 1.05 of the critical rate {critical:.3e} 1/s"
        );
    }
}

/// On fractal aggregates from chain-like to compact, the per-primary resistances are positive
/// definite and add up to the RPY friction tensor of the rigid aggregate (the LBM-validated
/// Rh, README "drag": RPY within -1 ... -3 % of LBM).
#[test]
fn shielding_adds_up_to_the_rpy_friction_of_chains_and_compact_aggregates() {
    for (df, n) in [(1.4, 24), (1.8, 64), (2.5, 128)] {
        let agg = generate(&FractalParams::new(df, 1.3, n, A), 3, 0).unwrap();
        let label = vec![0usize; n];
        let t0 = std::time::Instant::now();
        let res = rpy_resistances(&agg.pos_m, &agg.r_m, &label).unwrap();
        let secs = t0.elapsed().as_secs_f64();
        let xi = comminute::drag::rpy::friction(&agg.pos_m, &agg.r_m, MU).friction;
        let sum = agg
            .r_m
            .iter()
            .zip(&res)
            .fold(nalgebra::Matrix3::zeros(), |s, (&ri, m)| {
                s + m * (6.0 * PI * MU * ri)
            });
        // The trace (orientation-averaged friction, Rh) is kept exactly: CG to 1e-10 in each
        // direction, 1e-8 on the trace.
        let trace_err = sum.trace() / xi.trace() - 1.0;
        assert!(
            trace_err.abs() < 1e-8,
            "Df {df} N {n}: trace {trace_err:.2e}"
        );
        // The dropped non-dissipative parts (shielding::dissipative_part) change the
        // anisotropy; measured 0.5 ... 1.1 % of the tensor norm here, asserted below 5 %.
        let err = (sum - xi).norm() / xi.norm();
        assert!(err < 0.05, "Df {df} N {n}: sum vs RPY friction {err:.2e}");
        let min_eig = res
            .iter()
            .map(|m| m.symmetric_eigenvalues().min())
            .fold(f64::INFINITY, f64::min);
        // Zero up to the rounding of the eigen-reconstruction.
        assert!(min_eig > -1e-12, "Df {df}: {min_eig}");
        // Shielding only lowers the drag: the aggregate's friction is below N free spheres'.
        let free: f64 = agg.r_m.iter().map(|&ri| 6.0 * PI * MU * ri).sum();
        let shielding = xi.trace() / 3.0 / free;
        assert!(shielding < 1.0, "Df {df}: {shielding}");
        eprintln!(
            "Df {df} N {n}: friction / free-draining {shielding:.3}, sum vs RPY {err:.2e}, {secs:.3} s"
        );
    }
}

/// The corrected drag in the CLI: `--drag rpy` on a sheared aggregate runs, reports, and the
/// shielded aggregate takes less energy from the flow than the free-draining one.
#[test]
fn shielded_aggregate_in_shear_takes_less_energy_from_the_flow() {
    let agg = generate(&FractalParams::new(1.8, 1.3, 24, A), 5, 0).unwrap();
    let q = UnitQuaternion::identity();
    let shear = |drag| {
        let mut c = config(1e6, drag);
        c.stressing = Stressing::Flow {
            flow: comminute::dem::fluid::Flow::SimpleShear { rate_per_s: 1e6 },
            duration_s: 5e-6,
        };
        run(&agg.pos_m, &agg.r_m, &q, &c).unwrap()
    };
    let free = shear(DragModel::FreeDraining);
    let rpy = shear(DragModel::RpyShielded);
    // The energy the flow puts in is the drag's work: shielding lowers the drag of every
    // primary (friction ratio below 1 in the test above), so the input must fall too.
    assert!(
        rpy.energy_absorbed_j < free.energy_absorbed_j,
        "rpy {:.3e} J vs free {:.3e} J",
        rpy.energy_absorbed_j,
        free.energy_absorbed_j
    );
    // Both budgets close within 1 % of the input (issue 3, item 4).
    assert!(free.energy_residual.abs() < 0.01 && rpy.energy_residual.abs() < 0.01);
}
