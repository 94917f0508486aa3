//! The periodic-image correction (`comminute::drag::images`): a body's drag in a periodic box
//! brought to the unbounded fluid by the periodic Stokeslet sum of its own measured force
//! distribution, against exact and independent references. Small lattices (4 units per
//! radius); the study at 8 units per radius is `comminute bench drag --parts doublet`.

use comminute::drag::exact::{cluster_lambda_extrapolated, doublet_centres, stimson_jeffery};
use comminute::drag::solver::RunParams;
use comminute::drag::{doublet, single_sphere, Axis};
use nalgebra::Vector3;

#[test]
fn separated_doublet_along_its_axis_against_stimson_jeffery() {
    // The case: gap 5.52 radii (centre distance 7.52 a), where Hasimoto's series with
    // the doublet's Rh was -12.6 %. Radius 4, box 15 radii (1.58 doublet lengths): measured
    // corrected 0.8345 against 0.8361 (-0.19 %), Hasimoto 0.7828 (-6.4 %). 1 %: the
    // discretisation error at 4 units per radius (sphere arrays: up to 1.4 %, README); the
    // old correction fails it by far.
    let sj = stimson_jeffery(5.52);
    let d = doublet(5.52, Axis::Along, 4.0, 15.0, &RunParams::default()).unwrap();
    assert!(d.run.converged);
    let err = d.lambda_per_sphere / sj - 1.0;
    assert!(err.abs() < 0.01, "lambda {} vs {sj}", d.lambda_per_sphere);
    let old = d.lambda_hasimoto.unwrap() / sj - 1.0;
    assert!(old < -0.05, "Hasimoto's series: {old}");
    // The estimate of the remaining error is reported, finite and small here.
    let e = d.correction.estimated_error;
    assert!(e.is_finite() && e > 0.0 && e < 0.01, "estimate {e}");
}

#[test]
fn touching_doublet_along_its_axis_on_a_coarse_lattice() {
    // Hard case: touching spheres at 4 units per radius in a 10-radius box (the contact is a
    // single cell). Stimson & Jeffery 0.6451; measured corrected 0.6442 (-0.15 %, Hasimoto
    // 0.6358). 1 %: discretisation at 4 units per radius, as above.
    let sj = stimson_jeffery(0.0);
    let d = doublet(0.0, Axis::Along, 4.0, 10.0, &RunParams::default()).unwrap();
    assert!(d.run.converged);
    assert!(
        (d.lambda_per_sphere / sj - 1.0).abs() < 0.01,
        "lambda {} vs {sj}",
        d.lambda_per_sphere
    );
}

#[test]
fn doublet_across_its_axis_against_regularised_stokeslets() {
    // Gap 2 radii across the line of centres; the reference is the regularised-Stokeslet solver
    // at 150 and 600 points per sphere extrapolated in the point spacing, which reproduces
    // Stimson & Jeffery along the axis to 0.03 % (tests in `drag::exact`). Radius 4, box 9
    // radii (1.5 lengths): measured 0.8366 against 0.8389 (-0.28 %). 1 %: discretisation at 4
    // units per radius.
    let reference = cluster_lambda_extrapolated(&doublet_centres(2.0), Vector3::y(), 150).0;
    let d = doublet(2.0, Axis::Across, 4.0, 9.0, &RunParams::default()).unwrap();
    assert!(d.run.converged);
    assert!(
        (d.lambda_per_sphere / reference - 1.0).abs() < 0.01,
        "lambda {} vs {reference}",
        d.lambda_per_sphere
    );
}

#[test]
fn single_sphere_correction_is_hasimoto() {
    // For one sphere the Stokeslet sum of the measured distribution is Hasimoto's series to
    // (a/L)^3 (unit test of `images`); on the lattice both must give Stokes' drag. Radius 4 in
    // a 24^3 box (a/L = 0.17): measured 0.9972 (Hasimoto's series 0.9989). 1 %: discretisation
    // at 4 units per radius. The two corrections differ by Hasimoto's 27.4 (a/L)^6 = 6e-4 and by
    // the lattice's force distribution not being exactly the uniform traction: measured
    // 0.18 %; 0.5 % would still catch a wrong Ewald sum (the image term is 2.84 a/L = 47 %).
    let s = single_sphere(4.0, 24, &RunParams::default()).unwrap();
    assert!(s.run.converged);
    assert!(
        (s.corrected_over_stokes - 1.0).abs() < 0.01,
        "{}",
        s.corrected_over_stokes
    );
    assert!(
        (s.corrected_over_stokes / s.unbounded_over_stokes - 1.0).abs() < 0.005,
        "{} vs {}",
        s.corrected_over_stokes,
        s.unbounded_over_stokes
    );
}
