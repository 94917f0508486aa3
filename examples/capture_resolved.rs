//! Resolved check of the capture model: `P_S` from tracers in a lattice Boltzmann squeeze flow
//! (`comminute::capture::resolved`) against the lubrication model (`capture::estimate_with`)
//! for the same bead path, x/R and particle Stokes number.
//!
//! ```text
//! cargo run --release --example capture_resolved -- [--radius 24] [--re 0.1,1,10]
//!     [--stokes 0.01,1,10] [--x-over-r 0.18] [--tracers 20000] [--samples 200000]
//!     [--half-width 2] [--clearance 1] [--pre-gap 2] [--starts] [--out DIR]
//! ```
//!
//! One flow per Reynolds number carries every Stokes number's tracers; the flow starts from rest
//! at the centre gap `--pre-gap` times x (the bead path of both sides starts there). `--starts` adds, for
//! each Stokes number, tracers released at rest and at the fluid velocity (the default start is
//! the model's drag-filtered fluid history). Beside the model as it is (`estimate_with`), the
//! table has the model with the resolved run's start (`resolved::model::estimate`) and the same
//! in the true sphere gap (`resolved::model::estimate_in` with `ModelGap::Sphere`). With `--out` the table is written as
//! `DIR/capture_resolved_R<radius>.csv` and a plot of both `P_S` over St as
//! `DIR/capture_resolved_R<radius>.svg`. The run is single-threaded (the model's Monte Carlo
//! too, when `RAYON_NUM_THREADS=1`).

use comminute::capture::resolved::model::{self, ModelGap, ModelStart};
use comminute::capture::resolved::{
    run, scaled_case, with_stokes_number, ResolvedSettings, StartVelocity, TracerSet,
};
use comminute::capture::{estimate_with, Settings};
use comminute::plot::{lines_and_points_svg, PlotSpec, Scale};
use std::fmt::Write as _;

/// Bead Stokes number of every case: the beads lose about a fifth of their speed over the run.
const BEAD_STOKES: f64 = 4.0;
/// Closest gap over x: the beads touch there (the inertial limit is `(1 - 0.4)^2 = 0.36`).
const MIN_GAP_OVER_SIZE: f64 = 0.4;

fn list(v: &str) -> Vec<f64> {
    v.split(',')
        .map(|s| s.trim().parse().expect("a number"))
        .collect()
}

fn main() {
    let mut radius = 24usize;
    let mut res = vec![0.1, 1.0, 10.0];
    let mut sts = vec![0.01, 1.0, 10.0];
    let mut x_over_r = 0.18;
    let mut tracers = 20_000usize;
    let mut samples = 200_000usize;
    let mut half_width = 2.0;
    let mut clearance = 1.0;
    let mut starts = false;
    let mut pre_gap = ResolvedSettings::default().pre_gap_over_size;
    let mut out: Option<String> = None;
    let mut args = std::env::args().skip(1);
    while let Some(a) = args.next() {
        let mut val = || args.next().expect("a value after the flag");
        match a.as_str() {
            "--radius" => radius = val().parse().expect("cells"),
            "--re" => res = list(&val()),
            "--stokes" => sts = list(&val()),
            "--x-over-r" => x_over_r = val().parse().expect("a number"),
            "--tracers" => tracers = val().parse().expect("a count"),
            "--samples" => samples = val().parse().expect("a count"),
            "--half-width" => half_width = val().parse().expect("a number"),
            "--clearance" => clearance = val().parse().expect("a number"),
            "--starts" => starts = true,
            "--pre-gap" => pre_gap = val().parse().expect("a number"),
            "--out" => out = Some(val()),
            other => panic!("unknown flag {other}"),
        }
    }
    let mut csv = String::from(
        "re,stokes,start,radius_cells,x_cells,h_f_cells,tau_lattice,speed_lu,p_s_resolved,\
         ci_lo,ci_hi,p_s_model,model_ci_lo,model_ci_hi,rel_diff,p_s_model_same_start,\
         same_start_ci_lo,same_start_ci_hi,rel_diff_same_start,p_s_model_sphere_gap,\
         sphere_gap_ci_lo,sphere_gap_ci_hi,rel_diff_sphere_gap,p_geo_sphere,p_geo_parabolic,\
         cells,steps,wall_s,max_drho,mass_drift,flux_ratio,force_ratio\n",
    );
    println!(
        "{:>5} {:>6} {:>8} {:>3} {:>5} {:>5} {:>6} {:>24} {:>24} {:>7} {:>24} {:>7} {:>24} {:>7} {:>6} {:>6} {:>6} {:>7} {:>6}",
        "Re", "St", "start", "R", "x", "h_f", "tau", "P_S resolved [95%]", "P_S model [95%]",
        "diff", "model, same start", "diff", "same start, sphere gap", "diff", "geoS", "geoP", "steps", "wall_s", "drho"
    );
    let mut curves = Vec::new();
    let mut points = Vec::new();
    for &re in &res {
        // Lattice speed: the lubrication pressure 3 mu v R / (2 h^2) makes the density deviation
        // 4.5 v^2 (R/h)^2 / Re; this keeps it near 0.02 at the closest gap for every Re.
        let speed = (0.005 * re.sqrt()).min(0.02);
        let settings = ResolvedSettings {
            radius_cells: radius,
            speed_lu: speed,
            half_width_over_radius: half_width,
            clearance_over_radius: clearance,
            pre_gap_over_size: pre_gap,
            tracers,
            ..ResolvedSettings::default()
        };
        let base = scaled_case(
            x_over_r,
            re,
            BEAD_STOKES,
            MIN_GAP_OVER_SIZE,
            settings.pre_gap_over_size,
        );
        let mut cases = Vec::new();
        let mut sets = Vec::new();
        for &st in &sts {
            let c = with_stokes_number(&base, st).expect("case");
            let tau = c.particle().expect("aggregate").relaxation_time_s;
            let variants: &[StartVelocity] = if starts {
                &[
                    StartVelocity::Filtered,
                    StartVelocity::Rest,
                    StartVelocity::Fluid,
                ]
            } else {
                &[StartVelocity::Filtered]
            };
            for &sv in variants {
                sets.push(TracerSet {
                    relaxation_time_s: tau,
                    start: sv,
                });
                cases.push(c.clone());
            }
        }
        let r = run(&base, &sets, &settings).expect("resolved run");
        let mut res_curve = Vec::new();
        let mut mod_curve = Vec::new();
        let mut same_curve = Vec::new();
        let mut sphere_curve = Vec::new();
        for (e, c) in r.sets.iter().zip(&cases) {
            let m = estimate_with(c, samples, 7, &Settings::default()).expect("model");
            let diff = e.p_s / m.p_s - 1.0;
            let same = match e.set.start {
                StartVelocity::Filtered => ModelStart::PreRun,
                StartVelocity::Rest => ModelStart::Rest,
                StartVelocity::Fluid => ModelStart::Fluid,
            };
            let d = Settings::default();
            let m2 = model::estimate(
                c,
                same,
                settings.pre_gap_over_size,
                d.time_step,
                d.margin,
                samples,
                7,
            )
            .expect("model, same start");
            let diff2 = e.p_s / m2.p_s - 1.0;
            let m3 = model::estimate_in(
                c,
                same,
                ModelGap::Sphere,
                settings.pre_gap_over_size,
                d.time_step,
                d.margin,
                samples,
                7,
            )
            .expect("model, same start, sphere gap");
            let diff3 = e.p_s / m3.p_s - 1.0;
            let start = format!("{:?}", e.set.start).to_lowercase();
            println!(
                "{:>5} {:>6.3} {:>8} {:>3} {:>5.2} {:>5.2} {:>6.3} {:>7.4} [{:.4},{:.4}] {:>7.4} [{:.4},{:.4}] {:>+7.3} {:>7.4} [{:.4},{:.4}] {:>+7.3} {:>7.4} [{:.4},{:.4}] {:>+7.3} {:>6.4} {:>6.4} {:>6} {:>7.1} {:>6.4}",
                re,
                e.stokes_number,
                start,
                r.radius_cells,
                r.size_cells,
                r.closest_gap_cells,
                r.scale.tau,
                e.p_s,
                e.p_s_ci95[0],
                e.p_s_ci95[1],
                m.p_s,
                m.p_s_ci95[0],
                m.p_s_ci95[1],
                diff,
                m2.p_s,
                m2.p_s_ci95[0],
                m2.p_s_ci95[1],
                diff2,
                m3.p_s,
                m3.p_s_ci95[0],
                m3.p_s_ci95[1],
                diff3,
                r.p_s_geometric_sphere,
                r.p_s_geometric_parabolic,
                r.steps,
                r.wall_s,
                r.max_density_deviation
            );
            let _ = writeln!(
                csv,
                "{re},{:.4},{start},{},{:.4},{:.4},{:.5},{speed},{:.5},{:.5},{:.5},{:.5},{:.5},{:.5},{:.4},{:.5},{:.5},{:.5},{:.4},{:.5},{:.5},{:.5},{:.4},{:.5},{:.5},{},{},{:.1},{:.5},{:.3e},{:.4},{:.4}",
                e.stokes_number,
                r.radius_cells,
                r.size_cells,
                r.closest_gap_cells,
                r.scale.tau,
                e.p_s,
                e.p_s_ci95[0],
                e.p_s_ci95[1],
                m.p_s,
                m.p_s_ci95[0],
                m.p_s_ci95[1],
                diff,
                m2.p_s,
                m2.p_s_ci95[0],
                m2.p_s_ci95[1],
                diff2,
                m3.p_s,
                m3.p_s_ci95[0],
                m3.p_s_ci95[1],
                diff3,
                r.p_s_geometric_sphere,
                r.p_s_geometric_parabolic,
                r.cells,
                r.steps,
                r.wall_s,
                r.max_density_deviation,
                r.mass_drift,
                r.flux_ratio_at_release,
                r.force_ratio_at_release
            );
            if e.set.start == StartVelocity::Filtered {
                res_curve.push((e.stokes_number, e.p_s));
                mod_curve.push((e.stokes_number, m.p_s));
                same_curve.push((e.stokes_number, m2.p_s));
                sphere_curve.push((e.stokes_number, m3.p_s));
            }
        }
        println!(
            "  Re {re}: box {:?} ({} nodes), {} steps (release at {}), {:.1} s; mass drift {:.2e}; \
             at release flux/(-pi r^2 hdot) = {:.4}, force/lubrication = {:.4}",
            r.box_nodes,
            r.cells,
            r.steps,
            r.release_step,
            r.wall_s,
            r.mass_drift,
            r.flux_ratio_at_release,
            r.force_ratio_at_release
        );
        println!(
            "  Re {re}: flux/(-pi r^2 hdot) over the capture phase (mean [min, max]): \
             r = sqrt(R x)/2 {:.4} [{:.4}, {:.4}], r = sqrt(R (x - h_f)) {:.4} [{:.4}, {:.4}]",
            r.flux_ratio_inner[0],
            r.flux_ratio_inner[1],
            r.flux_ratio_inner[2],
            r.flux_ratio_outer[0],
            r.flux_ratio_outer[1],
            r.flux_ratio_outer[2]
        );
        // The model depends on Re only through the bead path, the same in units of x and
        // x / v_n for every Re here (fixed bead Stokes number): one curve each.
        if curves.is_empty() {
            curves.push(("model (every Re)".to_string(), mod_curve));
            curves.push(("model, pre-run start (every Re)".to_string(), same_curve));
            curves.push((
                "model, pre-run start, sphere gap (every Re)".to_string(),
                sphere_curve,
            ));
        }
        points.push((format!("resolved, Re {re}"), res_curve));
    }
    if let Some(dir) = out {
        std::fs::create_dir_all(&dir).expect("output directory");
        let stem = format!("{dir}/capture_resolved_R{radius}_pre{pre_gap}");
        std::fs::write(format!("{stem}.csv"), &csv).expect("write csv");
        let spec = PlotSpec {
            title: "P_S: lubrication model (lines) and resolved LBM (points)",
            x_label: "particle Stokes number St_p = tau v_n / x",
            y_label: "P_S",
            x_scale: Scale::Log,
            y_scale: Scale::Linear,
        };
        let svg = lines_and_points_svg(&spec, &curves, &points).expect("plot");
        std::fs::write(format!("{stem}.svg"), svg).expect("write svg");
        println!("wrote {stem}.csv and {stem}.svg");
    }
}
