//! Resolved drag: D3Q19 TRT lattice Boltzmann in a periodic box (the reference), with the
//! Rotne-Prager-Yamakawa and Kirkwood-Riseman fast paths and the periodic-box correction.
//!
//! Lattice units: spacing 1, time step 1, density 1, so the dynamic viscosity equals the
//! kinematic one, `nu = (tau - 1/2)/3`. A problem is driven by a body force `f` per fluid cell;
//! with the superficial velocity `U_s` (velocity summed over the fluid, divided by the whole box
//! volume) the apparent radius is `R_box = f V_box / (6 pi nu U_s)` (DESIGN 3.3: for a sphere
//! array `K = R_box / a`). The steady TRT solution with fixed `Lambda` does not depend on `tau`
//! (for fixed `f/nu`), so `tau` only sets the speed of convergence.

// Loops over the 19 directions and 3 axes index several lattice tables at once.
#![allow(clippy::needless_range_loop)]

pub mod collision;
pub mod exact;
pub mod geometry;
pub mod hasimoto;
pub mod images;
pub mod kr;
pub mod lattice;
mod rows;
pub mod rpy;
pub mod solver;
mod steady;
mod storage;
mod wall_link;

use crate::error::{Error, Result};
use geometry::{count_solid, voxelise, Dims, Sphere};
use nalgebra::{Matrix3, Vector3};
use serde::Serialize;
use solver::{solve, RunParams, RunResult};
use std::f64::consts::PI;
use std::path::Path;

/// Densest simple cubic array: touching spheres, `phi = pi/6`.
pub const PHI_TOUCHING: f64 = PI / 6.0;

/// Body force per fluid cell used to drive the flow (lattice units). The Stokes equilibrium
/// makes the result exactly linear in it; it only needs to stay clear of underflow.
pub const DRIVE: f64 = 1e-5;

fn check_resolution(resolution: f64) -> Result<()> {
    if !resolution.is_finite() || resolution < 2.0 {
        return Err(Error::input(format!(
            "--resolution {resolution}: need at least 2 lattice units per radius"
        )));
    }
    Ok(())
}

/// Runs one direction: returns the apparent radius `f V / (6 pi nu U_s.e)` (lattice units) and
/// the run.
pub fn drive(
    dims: Dims,
    spheres: &[Sphere],
    axis: usize,
    p: &RunParams,
) -> Result<(f64, RunResult)> {
    let mut force = [0.0; 3];
    force[axis] = DRIVE;
    let (solid, walls) = scene(dims, spheres, p);
    p.progress
        .set_prefix(format!("LBM {}", ["x", "y", "z"][axis]));
    let run = solve(dims, &solid, walls.as_deref(), force, p)?;
    let nu = lattice::viscosity(p.tau);
    let r_box = DRIVE * dims.cells() as f64 / (6.0 * PI * nu * run.u_superficial[axis]);
    Ok((r_box, run))
}

/// Wall fractions of the boundary cells (see [`geometry::wall_fractions`]).
pub type Walls = Vec<(usize, [f32; lattice::Q])>;

/// Solid mask and, for interpolated bounce-back, the wall fractions of a set of spheres.
pub fn scene(dims: Dims, spheres: &[Sphere], p: &RunParams) -> (Vec<bool>, Option<Walls>) {
    let owner = geometry::owners(dims, spheres);
    let solid: Vec<bool> = owner.iter().map(|&o| o != geometry::NONE).collect();
    let walls = (p.boundary != solver::Boundary::Halfway)
        .then(|| geometry::wall_fractions(dims, spheres, &owner));
    (solid, walls)
}

/// The periodic-image correction applied to a run ([`images`]): the Stokeslet sum of the body's
/// own momentum-exchange force distribution over its periodic images, removed from one box.
#[derive(Debug, Clone, Serialize)]
pub struct PeriodicCorrection {
    /// Which correction: `"periodic_stokeslet_sum"` (one box) or
    /// `"periodic_stokeslet_sum_two_boxes"` (the value of the larger box, the smaller one as a
    /// check).
    pub method: String,
    /// Points of the binned force distribution.
    pub points: usize,
    /// Bin side (cells).
    pub bin_cells: f64,
    /// Relative change of the mobility by the correction, `M_box / M_inf - 1` (per axis run).
    pub mobility_change: Vec<f64>,
    /// Estimated relative error of the corrected drag (hence Rh):
    /// [`images::ERROR_FACTOR`] times the second-order remainder `(6 pi mu R du_rms)^2` of
    /// [`images`], or in two boxes the larger of that and the relative difference of the two
    /// corrected values.
    pub estimated_error: f64,
    /// Wall time of the correction itself (binning and Ewald sums), s.
    pub seconds: f64,
}

/// Applies the periodic-image correction to one run driven along `axis` in a cube of `l`
/// cells with apparent radius `r_box` (lattice units); returns the unbounded radius.
pub fn correct_run(
    l: usize,
    run: &RunResult,
    axis: usize,
    r_box: f64,
) -> (f64, PeriodicCorrection) {
    let t0 = std::time::Instant::now();
    let lf = l as f64;
    let bin = images::bin_side(lf);
    let d = images::Distribution::binned(&run.wall_forces, lf, bin);
    let c = images::correction(lf, &[&d], &[axis]);
    let m_box = 1.0 / (6.0 * PI * r_box);
    let m_inf = m_box - c.c[0][0];
    let r = 1.0 / (6.0 * PI * m_inf);
    (
        r,
        PeriodicCorrection {
            method: "periodic_stokeslet_sum".into(),
            points: c.points,
            bin_cells: bin,
            mobility_change: vec![m_box / m_inf - 1.0],
            estimated_error: images::ERROR_FACTOR * (6.0 * PI * r * c.du_rms[0]).powi(2),
            seconds: t0.elapsed().as_secs_f64(),
        },
    )
}

/// Result of a periodic simple cubic sphere array.
#[derive(Debug, Clone, Serialize)]
pub struct SphereArray {
    /// Requested solid fraction.
    pub phi: f64,
    /// Solid fraction of the voxelised sphere.
    pub phi_voxels: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Sphere radius (lattice units) giving `phi` exactly in the integer box.
    pub radius: f64,
    /// `K = f L^3 / (6 pi mu a U_s)`.
    pub k: f64,
    /// The same from the momentum-exchange force, `F_me / (1 - phi_voxels) / (6 pi mu a U_s)`.
    pub k_momentum_exchange: f64,
    /// Zick & Homsy's K when `phi` is tabulated.
    pub zick_homsy: Option<f64>,
    /// `K / K_ZH - 1`.
    pub relative_error: Option<f64>,
    /// The run.
    pub run: RunResult,
}

/// Simple cubic array of spheres at solid fraction `phi` with about `resolution` lattice units
/// per radius; flow along x.
pub fn sphere_array(phi: f64, resolution: f64, p: &RunParams) -> Result<SphereArray> {
    check_resolution(resolution)?;
    if !(phi > 0.0 && phi <= PHI_TOUCHING) {
        return Err(Error::input(format!(
            "--phi {phi}: a simple cubic array needs 0 < phi <= pi/6 = 0.5236 (touching spheres)"
        )));
    }
    let ratio = (4.0 * PI / (3.0 * phi)).cbrt();
    let l = (resolution * ratio).round().max(2.0) as usize;
    let a = l as f64 / ratio;
    let c = (l as f64 - 1.0) / 2.0;
    let dims = Dims::cube(l);
    dims.check_memory()?;
    let spheres = [Sphere {
        centre: [c; 3],
        radius: a,
    }];
    let phi_voxels = count_solid(&voxelise(dims, &spheres)) as f64 / dims.cells() as f64;
    let (r_box, run) = drive(dims, &spheres, 0, p)?;
    let k = r_box / a;
    let nu = lattice::viscosity(p.tau);
    let k_me = run.force_me[0] / (1.0 - phi_voxels) / (6.0 * PI * nu * a * run.u_superficial[0]);
    let zh = hasimoto::zick_homsy(phi);
    Ok(SphereArray {
        phi,
        phi_voxels,
        box_cells: l,
        radius: a,
        k,
        k_momentum_exchange: k_me,
        zick_homsy: zh,
        relative_error: zh.map(|z| k / z - 1.0),
        run,
    })
}

/// Result of a single sphere in a periodic cube.
#[derive(Debug, Clone, Serialize)]
pub struct SingleSphere {
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Periodic `K = f L^3 / (6 pi mu a U_s)`.
    pub k_box: f64,
    /// Hasimoto's K at `a/L`.
    pub k_hasimoto: f64,
    /// Drag extrapolated to an unbounded fluid with Hasimoto's series, over Stokes'
    /// `6 pi mu a U` (1 when exact).
    pub unbounded_over_stokes: f64,
    /// The same with the periodic Stokeslet sum of the measured force distribution.
    pub corrected_over_stokes: f64,
    /// The correction.
    pub correction: PeriodicCorrection,
    /// The run.
    pub run: RunResult,
}

/// One sphere of radius `radius` (lattice units) in a periodic cube of `box_cells`.
pub fn single_sphere(radius: f64, box_cells: usize, p: &RunParams) -> Result<SingleSphere> {
    check_resolution(radius)?;
    if (box_cells as f64) < 2.0 * radius + 2.0 {
        return Err(Error::input(format!(
            "box of {box_cells} cells cannot hold a sphere of radius {radius} with fluid around it"
        )));
    }
    let c = (box_cells as f64 - 1.0) / 2.0;
    let dims = Dims::cube(box_cells);
    dims.check_memory()?;
    let (r_box, run) = drive(
        dims,
        &[Sphere {
            centre: [c; 3],
            radius,
        }],
        0,
        p,
    )?;
    let k_box = r_box / radius;
    let kh = hasimoto::k_periodic(radius / box_cells as f64);
    let (r_inf, correction) = correct_run(box_cells, &run, 0, r_box);
    Ok(SingleSphere {
        radius,
        box_cells,
        k_box,
        k_hasimoto: kh,
        unbounded_over_stokes: k_box / kh,
        corrected_over_stokes: r_inf / radius,
        correction,
        run,
    })
}

/// Direction of doublet motion relative to its line of centres.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Axis {
    /// Along the line of centres.
    Along,
    /// Perpendicular to it.
    Across,
}

/// Result of a rigid doublet of equal spheres.
#[derive(Debug, Clone, Serialize)]
pub struct Doublet {
    /// Surface gap over the radius.
    pub gap: f64,
    /// Motion along or across the axis.
    pub axis: Axis,
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Drag per sphere over `6 pi mu a U_s` in the periodic box.
    pub lambda_box: f64,
    /// The same corrected to an unbounded fluid by the periodic Stokeslet sum of the measured
    /// force distribution ([`images`]).
    pub lambda_per_sphere: f64,
    /// The same extrapolated with Hasimoto's sphere series at the doublet's own Rh (the older
    /// correction, kept for comparison; `None` beyond its range).
    pub lambda_hasimoto: Option<f64>,
    /// The correction applied.
    pub correction: PeriodicCorrection,
    /// The run.
    pub run: RunResult,
}

/// Two spheres of radius `resolution` (lattice units), surface gap `gap * a`, in a cube of side
/// `box_over_a * a`, moving along or across their line of centres.
pub fn doublet(
    gap: f64,
    axis: Axis,
    resolution: f64,
    box_over_a: f64,
    p: &RunParams,
) -> Result<Doublet> {
    check_resolution(resolution)?;
    if !gap.is_finite() || gap < 0.0 {
        return Err(Error::input(format!(
            "--gap {gap}: must be >= 0 (0 = touching)"
        )));
    }
    let a = resolution;
    let l = (box_over_a * a).round() as usize;
    if (l as f64) < (4.0 + gap) * a + 2.0 {
        return Err(Error::input(format!(
            "--box {box_over_a}: a cube of {l} cells cannot hold the doublet ({:.1} cells long)",
            (4.0 + gap) * a
        )));
    }
    let c = (l as f64 - 1.0) / 2.0;
    let h = (1.0 + gap / 2.0) * a;
    let dims = Dims::cube(l);
    dims.check_memory()?;
    let spheres = [
        Sphere {
            centre: [c - h, c, c],
            radius: a,
        },
        Sphere {
            centre: [c + h, c, c],
            radius: a,
        },
    ];
    let dir = match axis {
        Axis::Along => 0,
        Axis::Across => 1,
    };
    let (r_box, run) = drive(dims, &spheres, dir, p)?;
    let lambda_box = r_box / (2.0 * a);
    let lambda_h = hasimoto::unbounded_radius(r_box, l as f64).map(|r| r / (2.0 * a));
    let (r_inf, correction) = correct_run(l, &run, dir, r_box);
    Ok(Doublet {
        gap,
        axis,
        radius: a,
        box_cells: l,
        lambda_box,
        lambda_per_sphere: r_inf / (2.0 * a),
        lambda_hasimoto: lambda_h,
        correction,
        run,
    })
}

/// Result of a rigid cluster of equal spheres driven along one lattice axis.
#[derive(Debug, Clone, Serialize)]
pub struct Cluster {
    /// Radius (lattice units).
    pub radius: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Drive axis (0 = x).
    pub axis: usize,
    /// Drag per sphere over `6 pi mu a U_s` in the periodic box.
    pub lambda_box: f64,
    /// The same corrected by the periodic Stokeslet sum of the measured force distribution.
    pub lambda_per_sphere: f64,
    /// The same with Hasimoto's sphere series at the cluster's Rh (`None` beyond its range).
    pub lambda_hasimoto: Option<f64>,
    /// The correction applied.
    pub correction: PeriodicCorrection,
    /// The run.
    pub run: RunResult,
}

/// A rigid cluster of spheres of radius `resolution` (lattice units) with centres
/// `centres_over_a` (in radii, about the origin) in a cube of `box_over_a` radii, driven along
/// lattice axis `axis`.
pub fn cluster(
    centres_over_a: &[[f64; 3]],
    resolution: f64,
    box_over_a: f64,
    axis: usize,
    p: &RunParams,
) -> Result<Cluster> {
    check_resolution(resolution)?;
    let a = resolution;
    let l = (box_over_a * a).round() as usize;
    let c = (l as f64 - 1.0) / 2.0;
    let spheres: Vec<Sphere> = centres_over_a
        .iter()
        .map(|q| Sphere {
            centre: std::array::from_fn(|k| c + q[k] * a),
            radius: a,
        })
        .collect();
    for k in 0..3 {
        let lo = spheres
            .iter()
            .map(|s| s.centre[k])
            .fold(f64::INFINITY, f64::min);
        let hi = spheres
            .iter()
            .map(|s| s.centre[k])
            .fold(f64::NEG_INFINITY, f64::max);
        if hi - lo + 2.0 * a + 2.0 > l as f64 {
            return Err(Error::input(format!(
                "box of {box_over_a} radii ({l} cells) cannot hold the cluster ({:.1} cells long)",
                hi - lo + 2.0 * a
            )));
        }
    }
    let dims = Dims::cube(l);
    dims.check_memory()?;
    let (r_box, run) = drive(dims, &spheres, axis, p)?;
    let n = spheres.len() as f64;
    let (r_inf, correction) = correct_run(l, &run, axis, r_box);
    Ok(Cluster {
        radius: a,
        box_cells: l,
        axis,
        lambda_box: r_box / (n * a),
        lambda_per_sphere: r_inf / (n * a),
        lambda_hasimoto: hasimoto::unbounded_radius(r_box, l as f64).map(|r| r / (n * a)),
        correction,
        run,
    })
}

/// Largest relative error on Rh of RPY against LBM measured by `comminute bench drag --parts
/// methods --method-resolution 2` (kf 1.3, seed 1, N 32 ... 256; largest: Df 2.5 N 32 -2.55 %,
/// -3.29 % at 3 units per radius; N 64 ... 256 -2.15 ... +0.22 %) and the Df 1.4 chain of
/// `tests/drag_aggregate.rs` (-1.0 %), rounded up. Used by `--method auto`.
pub const RPY_RH_ERROR: f64 = 0.04;
/// Largest relative error on Rh of Kirkwood-Riseman against LBM in the same runs: it grows with
/// N for compact aggregates (Df 2.5: -13.4 %, -15.0 %, -15.2 %, -15.6 % at N 32, 64, 128, 256;
/// Df 2.1 down to -13.4 %, Df 1.8 to -11.3 % at N 128, chain -4.8 %), rounded up likewise
/// (measured for N = 32 ... 256 at Df 1.8, 2.1, 2.5; at N = 256: -11.4 %, -13.2 %, -15.6 %).
pub const KR_RH_ERROR: f64 = 0.16;

/// Relative uncertainty of an aggregate's Rh from the corrected lattice Boltzmann drag at 2
/// lattice units per primary radius and above. Measured change from 2 to 3 units per radius
/// (`comminute drag --aggregate --method lbm`): +0.5 % (Df 2.5 and 2.1, N 32) and +0.95 % (the
/// Df 1.4 chain of 8); with second-order convergence the error at 2 is 9/5 of that change,
/// 0.9 % and 1.7 %, rounded up. Used by the drag table when RPY is calibrated against the
/// lattice Boltzmann drag.
pub const LBM_RH_RESOLUTION_ERROR: f64 = 0.02;

/// Hydrodynamic radius from a translational friction tensor: `3 / (6 pi mu tr(xi^-1))`
/// (orientation-averaged mobility).
pub fn rh_from_friction(xi: &Matrix3<f64>, mu: f64) -> Option<f64> {
    let inv = xi.try_inverse()?;
    Some(3.0 / (6.0 * PI * mu * inv.trace()))
}

/// Largest ratio of the (Kirkwood-Riseman) hydrodynamic radius to the box side that
/// [`aggregate_lbm`] accepts when it sizes the box (Hasimoto's series is within 0.3 % of Zick &
/// Homsy at a/L = 0.19).
pub const RH_OVER_L_MAX: f64 = 0.15;

/// LBM drag of an aggregate.
#[derive(Debug, Clone, Serialize)]
pub struct AggregateLbm {
    /// Friction tensor in the periodic box (N s/m).
    pub friction_box: [[f64; 3]; 3],
    /// Friction tensor corrected to an unbounded fluid: the inverse of the box mobility minus
    /// the periodic Stokeslet sum of the measured force distributions ([`images`]).
    pub friction: [[f64; 3]; 3],
    /// Hydrodynamic radius in the box (m).
    pub rh_box_m: f64,
    /// Hydrodynamic radius corrected to an unbounded fluid (m), from `friction`.
    pub rh_m: f64,
    /// The older correction: Hasimoto's sphere series at the body's own Rh (m; `None` beyond
    /// the series' range).
    pub rh_hasimoto_m: Option<f64>,
    /// The correction applied (estimated error: the largest over the three runs).
    pub correction: PeriodicCorrection,
    /// Lattice spacing (m).
    pub dx_m: f64,
    /// Box side (cells).
    pub box_cells: usize,
    /// Solid cells.
    pub solid_cells: usize,
    /// The three runs (x, y, z drive).
    pub runs: Vec<RunResult>,
}

/// LBM friction tensor of an aggregate of primaries (m), `resolution` lattice units per mean
/// primary radius, cube side `box_over_extent` times the aggregate's largest extent (at least
/// 4 cells of fluid on each side and `Rh_KR / RH_OVER_L_MAX`), viscosity `mu` (Pa s).
pub fn aggregate_lbm(
    pos_m: &[Vector3<f64>],
    r_m: &[f64],
    resolution: f64,
    box_over_extent: f64,
    mu: f64,
    p: &RunParams,
) -> Result<AggregateLbm> {
    aggregate_lbm_sized(
        pos_m,
        r_m,
        resolution,
        box_over_extent,
        RH_OVER_L_MAX,
        mu,
        p,
    )
}

/// Cube side (cells) that [`aggregate_lbm_sized`] uses for a body of largest extent `extent`
/// and Kirkwood-Riseman radius `rh_kr` (both in cells): the larger of `box_over_extent` times
/// the extent, the extent plus 8 cells of fluid, and `rh_kr / rh_over_l_max`.
pub fn aggregate_box_cells(
    extent: f64,
    rh_kr: f64,
    box_over_extent: f64,
    rh_over_l_max: f64,
) -> usize {
    ((extent * box_over_extent).ceil() as usize)
        .max(extent.ceil() as usize + 8)
        .max((rh_kr / rh_over_l_max).ceil() as usize)
}

/// [`aggregate_lbm`] with the largest ratio of the Kirkwood-Riseman radius to the box side
/// `rh_over_l_max` given (0 < it <= 0.5; [`RH_OVER_L_MAX`] by default). A larger ratio gives a
/// tighter box, cheaper by about the fifth power of the side (cells times steps to the steady
/// state), and leaves more of the image interaction to the periodic Stokeslet sum, whose
/// estimated error is reported.
pub fn aggregate_lbm_sized(
    pos_m: &[Vector3<f64>],
    r_m: &[f64],
    resolution: f64,
    box_over_extent: f64,
    rh_over_l_max: f64,
    mu: f64,
    p: &RunParams,
) -> Result<AggregateLbm> {
    check_resolution(resolution)?;
    if !box_over_extent.is_finite() || box_over_extent < 1.0 {
        return Err(Error::input(format!(
            "--box {box_over_extent}: the box must be at least the aggregate's extent (>= 1)"
        )));
    }
    if !(rh_over_l_max > 0.0 && rh_over_l_max <= 0.5) {
        return Err(Error::input(format!(
            "Rh/L limit {rh_over_l_max}: must be in (0, 0.5]"
        )));
    }
    let n = pos_m.len();
    let a = r_m.iter().sum::<f64>() / n as f64;
    let dx = a / resolution;
    let mut lo = Vector3::repeat(f64::INFINITY);
    let mut hi = Vector3::repeat(f64::NEG_INFINITY);
    for (q, r) in pos_m.iter().zip(r_m) {
        lo = lo.inf(&q.add_scalar(-r));
        hi = hi.sup(&q.add_scalar(*r));
    }
    let extent = (hi - lo).max() / dx;
    // The box also keeps the Kirkwood-Riseman estimate of Rh below rh_over_l_max of its side,
    // which bounds the share of the drag left to the periodic correction.
    let rh_est = kr::hydrodynamic_radius(pos_m, r_m) / dx;
    let l = aggregate_box_cells(extent, rh_est, box_over_extent, rh_over_l_max);
    let mid = (lo + hi) / 2.0;
    let c = (l as f64 - 1.0) / 2.0;
    let spheres: Vec<Sphere> = pos_m
        .iter()
        .zip(r_m)
        .map(|(q, r)| Sphere {
            centre: std::array::from_fn(|k| c + (q[k] - mid[k]) / dx),
            radius: r / dx,
        })
        .collect();
    let dims = Dims::cube(l);
    dims.check_memory()?;
    let (solid, walls) = scene(dims, &spheres, p);
    let solid_cells = count_solid(&solid);
    if solid_cells == 0 {
        return Err(Error::input(
            "the aggregate covers no lattice cell: raise --resolution",
        ));
    }
    let nu = lattice::viscosity(p.tau);
    let mut fm = Matrix3::zeros();
    let mut um = Matrix3::zeros();
    let mut runs = Vec::new();
    for axis in 0..3 {
        let mut force = [0.0; 3];
        force[axis] = DRIVE;
        p.progress
            .set_prefix(format!("LBM axis {}/3, {l}^3", axis + 1));
        let run = solve(dims, &solid, walls.as_deref(), force, p)?;
        // Convention: total force f V_box on the body, superficial velocity.
        fm[(axis, axis)] = DRIVE * dims.cells() as f64;
        for k in 0..3 {
            um[(k, axis)] = run.u_superficial[k];
        }
        runs.push(run);
    }
    let um_inv = um
        .try_inverse()
        .ok_or_else(|| Error::Internal("singular velocity response".into()))?;
    // Lattice friction F/U has units rho nu dx; SI: times mu dx / nu.
    let xi_box = fm * um_inv * (mu * dx / nu);
    let xi_box = (xi_box + xi_box.transpose()) / 2.0;
    let rh_box =
        rh_from_friction(&xi_box, mu).ok_or_else(|| Error::Internal("singular friction".into()))?;
    let rh = hasimoto::unbounded_radius(rh_box / dx, l as f64).map(|r| r * dx);
    // Mobility at viscosity 1 (lattice units): U / (F nu) per unit force along each axis.
    let m_box = um * (nu / (DRIVE * dims.cells() as f64));
    let m_box = (m_box + m_box.transpose()) / 2.0;
    let t_corr = std::time::Instant::now();
    let lf = l as f64;
    let bin = images::bin_side(lf);
    let dists: Vec<images::Distribution> = runs
        .iter()
        .map(|r| images::Distribution::binned(&r.wall_forces, lf, bin))
        .collect();
    let refs: Vec<&images::Distribution> = dists.iter().collect();
    let c = images::correction(lf, &refs, &[0, 1, 2]);
    let cm = Matrix3::from_fn(|i, j| c.c[i][j]);
    let m_inf = m_box - cm;
    let xi_inf = m_inf
        .try_inverse()
        .ok_or_else(|| Error::Internal("singular corrected mobility".into()))?
        * (mu * dx);
    let rh_inf = rh_from_friction(&xi_inf, mu)
        .filter(|r| r.is_finite() && *r > 0.0)
        .ok_or_else(|| {
            Error::input(format!(
                "the box ({l} cells) is too small for the periodic correction (corrected mobility not positive): raise --box"
            ))
        })?;
    let est = c
        .du_rms
        .iter()
        .map(|d| images::ERROR_FACTOR * (6.0 * PI * rh_inf / dx * d).powi(2))
        .fold(0.0, f64::max);
    let correction = PeriodicCorrection {
        method: "periodic_stokeslet_sum".into(),
        points: c.points,
        bin_cells: bin,
        mobility_change: (0..3)
            .map(|k| m_box[(k, k)] / m_inf[(k, k)] - 1.0)
            .collect(),
        estimated_error: est,
        seconds: t_corr.elapsed().as_secs_f64(),
    };
    let arr = |m: &Matrix3<f64>| std::array::from_fn(|i| std::array::from_fn(|j| m[(i, j)]));
    Ok(AggregateLbm {
        friction_box: arr(&xi_box),
        friction: arr(&xi_inf),
        rh_box_m: rh_box,
        rh_m: rh_inf,
        rh_hasimoto_m: rh,
        correction,
        dx_m: dx,
        box_cells: l,
        solid_cells,
        runs,
    })
}

/// Reads primaries from a CSV with header `x,y,z,r` (metres), as written by
/// `comminute aggregate`. Every bad value is an input error naming file, line, field and value.
pub fn read_primaries(path: &Path) -> Result<(Vec<Vector3<f64>>, Vec<f64>)> {
    let text = std::fs::read_to_string(path).map_err(|e| Error::io(path, e))?;
    let mut lines = text.lines().enumerate();
    let header: Vec<String> = match lines.next() {
        Some((_, h)) => h
            .split(',')
            .map(|s| s.trim().to_ascii_lowercase())
            .collect(),
        None => return Err(Error::input(format!("{}: empty file", path.display()))),
    };
    let want = ["x", "y", "z", "r"];
    let cols: Vec<usize> = want
        .iter()
        .map(|w| {
            header.iter().position(|h| h == w).ok_or_else(|| {
                Error::input(format!(
                    "{}: line 1: no column '{w}' in header (need x,y,z,r)",
                    path.display()
                ))
            })
        })
        .collect::<Result<_>>()?;
    let mut pos = Vec::new();
    let mut rad = Vec::new();
    for (k, line) in lines {
        if line.trim().is_empty() {
            continue;
        }
        let fields: Vec<&str> = line.split(',').map(|s| s.trim()).collect();
        let mut v = [0.0; 4];
        for (q, &c) in cols.iter().enumerate() {
            let s = fields.get(c).ok_or_else(|| {
                Error::input(format!(
                    "{}: line {}: field '{}' missing",
                    path.display(),
                    k + 1,
                    want[q]
                ))
            })?;
            let x: f64 = s.parse().map_err(|_| {
                Error::input(format!(
                    "{}: line {}: field '{}' = '{s}' is not a number",
                    path.display(),
                    k + 1,
                    want[q]
                ))
            })?;
            if !x.is_finite() {
                return Err(Error::input(format!(
                    "{}: line {}: field '{}' = '{s}' is not finite",
                    path.display(),
                    k + 1,
                    want[q]
                )));
            }
            v[q] = x;
        }
        if v[3] <= 0.0 {
            return Err(Error::input(format!(
                "{}: line {}: field 'r' = {}: radius must be > 0",
                path.display(),
                k + 1,
                v[3]
            )));
        }
        pos.push(Vector3::new(v[0], v[1], v[2]));
        rad.push(v[3]);
    }
    if pos.is_empty() {
        return Err(Error::input(format!("{}: no primaries", path.display())));
    }
    Ok((pos, rad))
}
