//! Capture probability between two approaching beads: the lubrication approach against the
//! analytic Reynolds solution, the wet restitution, volume conservation of the squeeze flow,
//! the limits of P_S (inertial, fluid-following, beads that stop), the trends and the collapse
//! on the particle Stokes number, determinism, and the CLI (output, bad input -> exit 2).

use comminute::capture::lubrication::{Approach, ApproachEnd, LubricatedApproach};
use comminute::capture::restitution::{bead_stokes, wet_restitution};
use comminute::capture::squeeze::GapFlow;
use comminute::capture::{estimate, BeadPath, CaptureCase, SpinAxis};
use std::f64::consts::PI;
use std::process::{Command, Output};

fn comminute(args: &[&str]) -> Output {
    Command::new(env!("CARGO_BIN_EXE_comminute"))
        .args(args)
        .output()
        .expect("run comminute")
}

/// A case with a given Rh/Rg (no RPY: the tests of the capture model stay fast).
fn case() -> CaptureCase {
    CaptureCase {
        rh_over_rg: Some(1.2),
        ..CaptureCase::default()
    }
}

#[test]
fn lubrication_approach_matches_the_reynolds_solution() {
    // 1 mm glass beads in a viscous oil: St = 3.1, so the beads lose most of their speed
    // (v0/k = 2 St = 6.2 e-folds of the gap) and stop before the minimum gap.
    let (d, rho_b, rho_f, mu, v0, h0) = (1e-3, 2500.0, 900.0, 0.05, 0.5, 50e-6);
    let lub = LubricatedApproach::equal_beads(d, rho_b, rho_f, mu);
    let st = bead_stokes(rho_b, rho_f, v0, d, mu);
    // The deceleration constant of two equal beads: v0/k = 2 St (module doc).
    assert!((v0 / lub.k_m_s() / (2.0 * st) - 1.0).abs() < 1e-12);
    let mut a = Approach::default();
    let end = lub.integrate(h0, v0, 1e-9, &[], 0.05, &mut a);
    assert_eq!(end, ApproachEnd::Stopped);
    let mut worst: f64 = 0.0;
    for (h, v) in a.h_m.iter().zip(&a.v_m_s) {
        let exact = lub.analytic_speed(v0, h0, *h);
        if exact > 0.01 * v0 {
            worst = worst.max((v / exact - 1.0).abs());
        }
    }
    // The bound: the integrated approach reproduces the analytic deceleration
    // v(h) = v0 - k ln(h0/h) within 1 % (RK4 at 5 % of the gap time per step: measured 3.8e-7,
    // everywhere the speed is still above 1 % of v0).
    eprintln!("lubrication: largest relative error of v(h) {worst:e}");
    assert!(worst < 0.01, "largest relative error {worst:e}");
    // Where they stop: h0 exp(-v0/k) (the time integration only approaches it).
    let stop = lub.stop_gap_m(v0, h0);
    let last = *a.h_m.last().unwrap();
    eprintln!("lubrication: stop gap {last:e} m vs analytic {stop:e} m");
    assert!(
        (last / stop - 1.0).abs() < 0.01,
        "stop {last:e} vs {stop:e}"
    );
    // The force itself is the sphere-sphere Reynolds force 6 pi mu R_eff^2 v / h.
    let f = lub.force_n(1e-6, 0.2);
    assert!((f / (6.0 * PI * mu * (d / 4.0).powi(2) * 0.2 / 1e-6) - 1.0).abs() < 1e-14);
}

#[test]
fn wet_restitution_follows_exp_minus_35_over_st_and_no_rebound_below_10() {
    for st in [0.5, 5.0, 9.99] {
        assert_eq!(wet_restitution(0.9, st, 10.0), 0.0, "St {st}");
    }
    // Through the bead path: the beads touch and leave at e_wet v_n.
    for v in [0.1, 0.5, 2.0, 10.0] {
        let c = CaptureCase {
            velocity_m_s: v,
            ..case()
        };
        let st = c.bead_stokes_number();
        let p = BeadPath::new(&c, 0.05);
        assert!(p.contact);
        let e = p.restitution;
        if st < 10.0 {
            assert_eq!(e, 0.0);
            assert!(p.hdot_m_s.iter().all(|&hd| hd <= 0.0), "no rebound");
        } else {
            // e/e_dry = exp(-35/St) (Legendre et al. 2006 fit of Joseph et al. 2001): the
            // same formula, so only rounding.
            assert!((e / c.dry_restitution / (-35.0 / st).exp() - 1.0).abs() < 1e-12);
            let out = *p.hdot_m_s.last().unwrap();
            assert!((out / (e * c.normal_velocity_m_s()) - 1.0).abs() < 1e-12);
        }
    }
    // A case below St 10 (viscous slurry) through the path: contact, no rebound.
    let c = CaptureCase {
        velocity_m_s: 0.5,
        viscosity_pa_s: 0.04,
        min_gap_m: 1e-6,
        ..case()
    };
    assert!(c.bead_stokes_number() < 10.0);
    let p = BeadPath::new(&c, 0.05);
    assert!(p.contact && p.restitution == 0.0);
    assert!(p.hdot_m_s.iter().all(|&hd| hd <= 0.0));
}

fn flows() -> Vec<GapFlow> {
    let big_r = 5e-4;
    vec![
        GapFlow {
            bead_radius_m: big_r,
            sliding_m_s: 0.0,
            spin_y_rad_s: 0.0,
            spin_z_rad_s: 0.0,
        },
        GapFlow {
            bead_radius_m: big_r,
            sliding_m_s: 0.3 - 2.0 * 400.0 * big_r,
            spin_y_rad_s: 400.0,
            spin_z_rad_s: 0.0,
        },
        GapFlow {
            bead_radius_m: big_r,
            sliding_m_s: 0.2,
            spin_y_rad_s: 0.0,
            spin_z_rad_s: 900.0,
        },
    ]
}

#[test]
fn squeeze_flow_conserves_volume() {
    let (h0, hdot) = (2e-6, -0.4);
    for flow in flows() {
        for r in [1e-7, 3e-6, 2e-5, 6e-5] {
            // Flux out through the cylinder of radius r (Gauss quadrature of the implemented
            // u_r over the gap) against the volume swept inside it, computed independently by
            // differencing the quadrature of the gap volume in h0. The bound is 0.1 %;
            // both sides are quadratures of polynomials (exact), measured 4e-12 (rounding of
            // the central difference).
            let q = flow.radial_flux_m3_s(r, h0, hdot, 8);
            let dh = 1e-4 * h0;
            let dv = (flow.gap_volume_m3(r, h0 + dh, 8) - flow.gap_volume_m3(r, h0 - dh, 8))
                / (2.0 * dh)
                * hdot;
            eprintln!(
                "squeeze: r {r:e} relative flux imbalance {:e}",
                (q + dv).abs() / dv.abs()
            );
            assert!(
                (q + dv).abs() < 1e-3 * dv.abs(),
                "r {r}: flux {q:e}, swept {dv:e}"
            );
        }
        // Divergence-free everywhere in the gap (central differences, relative to the scale
        // |dh0/dt|/h of the velocity gradients; measured 2e-8, the truncation and rounding
        // error of the differences at 1e-4 of the local scales).
        for &(x, y, zf) in &[
            (3e-6_f64, 1e-6_f64, 0.3),
            (-2e-5, 7e-6, -0.45),
            (4e-5, -3e-5, 0.0),
        ] {
            let h = flow.gap_m((x * x + y * y).sqrt(), h0);
            let p = [x, y, zf * h];
            let (ex, ez) = (1e-4 * (x * x + y * y).sqrt(), 1e-4 * h);
            let d = |k: usize, e: f64| {
                let (mut a, mut b) = (p, p);
                a[k] += e;
                b[k] -= e;
                (flow.velocity(a, h0, hdot)[k] - flow.velocity(b, h0, hdot)[k]) / (2.0 * e)
            };
            let div = d(0, ex) + d(1, ex) + d(2, ez);
            let scale = hdot.abs() / h + flow.sliding_m_s.abs() / h;
            eprintln!("squeeze: divergence / scale {:e}", div.abs() / scale);
            assert!(div.abs() < 1e-5 * scale, "div {div:e} at {p:?}");
        }
        // No penetration: at the walls the axial velocity is the wall's, +-dh0/dt / 2 plus
        // the normal speed of a spinning surface (-omega x).
        let (x, y) = (1.5e-5, 0.0);
        let h = flow.gap_m(x, h0);
        let top = flow.velocity([x, y, 0.5 * h], h0, hdot)[2];
        let bot = flow.velocity([x, y, -0.5 * h], h0, hdot)[2];
        let wall = -flow.spin_y_rad_s * x;
        assert!((top - (0.5 * hdot + wall)).abs() < 1e-12 * hdot.abs());
        assert!((bot - (-0.5 * hdot + wall)).abs() < 1e-12 * hdot.abs());
    }
}

#[test]
fn limits_inertial_fluid_following_and_beads_that_stop() {
    // Inertial aggregates (St ~ 2e4): no fluid displacement, every aggregate inside
    // r^2 < R (x - h_f) is caught: P_S = (1 - h_f/x)^2 = 0.996; the Wilson interval of 4000
    // samples must hold it.
    let heavy = CaptureCase {
        particle_density_kg_m3: 1e9,
        ..case()
    };
    let e = estimate(&heavy, 4000, 7).unwrap();
    assert!(e.stokes_number > 1e4);
    assert!(
        e.p_s_ci95[0] <= e.p_s_geometric && e.p_s_geometric <= e.p_s_ci95[1],
        "{} {:?} vs {}",
        e.p_s,
        e.p_s_ci95,
        e.p_s_geometric
    );
    assert!((e.p_s_geometric - (1.0 - 1e-8 / 5e-6_f64).powi(2)).abs() < 1e-12);
    // Fluid-following aggregates (St ~ 2e-6): an aggregate as large as the gap rides the
    // centre of the parabolic profile, 3/2 of the mean squeeze velocity. With s = r^2/R,
    // ds/dh0 = -3/2 s/(h0 + s) integrates to u (u + 5/2)^(3/2) h0^(5/2) = const (u = s/h0);
    // the local gap h0 + s reaches x only for starts u0 (u0 + 5/2)^(3/2) <= max_u
    // u (u + 5/2)^(3/2)/(1 + u)^(5/2) = sqrt(3/2) (at u = 2), i.e. u0 < 0.26621 and
    // P_S = u0^2 = 0.07087 of V_act. The Monte Carlo interval must hold it.
    let light = CaptureCase {
        particle_density_kg_m3: 0.1,
        ..case()
    };
    let e = estimate(&light, 4000, 7).unwrap();
    let g = |u: f64| u * (u + 2.5f64).powf(1.5);
    let (mut lo, mut hi) = (0.0, 2.0);
    for _ in 0..200 {
        let m = 0.5 * (lo + hi);
        if g(m) > 1.5f64.sqrt() {
            hi = m;
        } else {
            lo = m;
        }
    }
    let p_tracer = lo * lo;
    assert!((p_tracer - 0.07087).abs() < 1e-4);
    assert!(e.stokes_number < 1e-5);
    assert!(
        e.p_s_ci95[0] <= p_tracer && p_tracer <= e.p_s_ci95[1],
        "{} {:?} vs {p_tracer}",
        e.p_s,
        e.p_s_ci95
    );
    // Beads that stop before the gap reaches x: a viscous slurry (St 0.9, v0/k = 1.8
    // e-folds from the 50 um approach gap, so they stop at 8 um > x = 5 um): nothing.
    let stuck = CaptureCase {
        viscosity_pa_s: 0.4,
        particle_density_kg_m3: 1e9,
        ..case()
    };
    let e = estimate(&stuck, 500, 7).unwrap();
    assert!(!e.reaches_size && !e.contact);
    assert!(e.closest_gap_m > 5e-6);
    assert_eq!((e.p_s, e.p_s_ci95, e.captured), (0.0, [0.0, 0.0], 0));
}

fn p_s(c: &CaptureCase) -> comminute::capture::CaptureEstimate {
    estimate(c, 3000, 11).unwrap()
}

#[test]
fn trends_and_collapse_on_the_particle_stokes_number() {
    let base = CaptureCase {
        particle_density_kg_m3: 1e4,
        velocity_m_s: 1.0,
        ..case()
    };
    // Rises with the relative velocity, the aggregate size and density, falls with viscosity
    // (common random numbers: the same seed, so the differences are the physics). Each step
    // must be larger than the sum of the two half-widths of the intervals.
    let grow = |a: &comminute::capture::CaptureEstimate,
                b: &comminute::capture::CaptureEstimate| {
        let half = |e: &comminute::capture::CaptureEstimate| 0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0]);
        assert!(b.p_s - a.p_s > half(a) + half(b), "{} -> {}", a.p_s, b.p_s);
    };
    let e0 = p_s(&base);
    grow(
        &e0,
        &p_s(&CaptureCase {
            velocity_m_s: 5.0,
            ..base.clone()
        }),
    );
    grow(
        &e0,
        &p_s(&CaptureCase {
            size_m: 2e-5,
            ..base.clone()
        }),
    );
    grow(
        &e0,
        &p_s(&CaptureCase {
            particle_density_kg_m3: 5e4,
            ..base.clone()
        }),
    );
    grow(
        &p_s(&CaptureCase {
            viscosity_pa_s: 5e-3,
            ..base.clone()
        }),
        &e0,
    );
    // Collapse: four cases with the same particle Stokes number (St = tau v / x = 1.04)
    // reached by velocity, density, viscosity and size give the same P_S within the noise:
    // with x << d and beads that lose little speed the normalised problem depends on St
    // alone. Bound: the larger of the two half-widths, twice.
    let cases = [
        CaptureCase {
            velocity_m_s: 2.5,
            ..base.clone()
        },
        CaptureCase {
            particle_density_kg_m3: 2.5e4,
            ..base.clone()
        },
        CaptureCase {
            viscosity_pa_s: 4e-4,
            ..base.clone()
        },
        // St = m v / (6 pi mu Rh x) ~ rho x^(Df - 2): x 2.5x larger -> St 2.5^0.5 x, so
        // density 2.5^0.5 x.
        CaptureCase {
            size_m: 1.25e-5,
            particle_density_kg_m3: 1e4 * 2.5f64.sqrt(),
            ..base.clone()
        },
    ];
    let ests: Vec<_> = cases.iter().map(p_s).collect();
    let st0 = ests[0].stokes_number;
    for e in &ests {
        assert!(
            (e.stokes_number / st0 - 1.0).abs() < 1e-9,
            "{} vs {st0}",
            e.stokes_number
        );
        let half = 0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0]);
        assert!(
            (e.p_s - ests[0].p_s).abs() < 2.0 * half,
            "{} vs {}",
            e.p_s,
            ests[0].p_s
        );
    }
}

#[test]
fn energy_share_eccentric_spin_and_determinism() {
    // Moderate bead Stokes number: the beads lose speed on the way; every captured aggregate
    // gets the kinetic energy left when its gap closes, between that at the centre gap x and
    // that at contact.
    let c = CaptureCase {
        viscosity_pa_s: 0.01,
        particle_density_kg_m3: 1e5,
        ..case()
    };
    let e = estimate(&c, 2000, 3).unwrap();
    let hi = (e.speed_at_size_m_s / c.velocity_m_s).powi(2);
    let lo = (e.impact_speed_m_s / c.velocity_m_s).powi(2);
    assert!(e.captured > 0 && lo < hi);
    assert!(e.energy_share_mean <= hi && e.energy_share_mean >= lo);
    // Eccentric approach: only the normal component stresses, share <= 1 - e^2.
    let ecc = CaptureCase {
        eccentricity: 0.6,
        ..c.clone()
    };
    let e2 = estimate(&ecc, 2000, 3).unwrap();
    assert!(e2.energy_share_mean <= 1.0 - 0.36 + 1e-12);
    // Spin about the line of centres throws inertial aggregates out (centrifugal drift):
    // at omega R = 50 m/s P_S drops well below the spin-free value.
    let water = CaptureCase {
        viscosity_pa_s: 1e-3,
        ..c.clone()
    };
    let e = estimate(&water, 2000, 3).unwrap();
    let spin = CaptureCase {
        bead_spin_rad_s: 1e5,
        spin_axis: SpinAxis::Normal,
        ..water.clone()
    };
    let e3 = estimate(&spin, 2000, 3).unwrap();
    assert!(e3.p_s_ci95[1] < e.p_s_ci95[0], "{} vs {}", e3.p_s, e.p_s);
    // Spin about y: the sliding surfaces carry aggregates into the gap from further out; the
    // sampled disc grows with the sliding distance, so P_S does not depend on the margin
    // (omega R = 5 m/s, ten times the approach speed: the two estimates overlap, and no
    // capture starts at the edge of the disc).
    let slide = |margin: f64| {
        let s = CaptureCase {
            bead_spin_rad_s: 1e4,
            ..water.clone()
        };
        comminute::capture::estimate_with(
            &s,
            3000,
            3,
            &comminute::capture::Settings {
                margin,
                ..Default::default()
            },
        )
        .unwrap()
    };
    let (s1, s2) = (slide(0.25), slide(1.0));
    let h = |e: &comminute::capture::CaptureEstimate| 0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0]);
    assert!(
        (s1.p_s - s2.p_s).abs() < h(&s1) + h(&s2),
        "{} vs {}",
        s1.p_s,
        s2.p_s
    );
    assert!(s1.captured_near_margin == 0.0 && s2.captured_near_margin == 0.0);
    // Deterministic for a seed whatever the thread count.
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| estimate(&ecc, 1000, 5).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.p_s.to_bits(), b.p_s.to_bits());
    assert_eq!(a.energy_share_mean.to_bits(), b.energy_share_mean.to_bits());
}

#[test]
fn rpy_drag_of_the_default_aggregate() {
    // Rh/Rg of Df 2.5 aggregates from RPY (256 primaries): between an open cluster and the
    // solid sphere's sqrt(5/3) = 1.29 (with point-mass Rg the primaries' own size pushes it a
    // little above for compact clusters; measured 1.20).
    let p = CaptureCase::default().particle().unwrap();
    assert!(
        p.rh_over_rg > 0.9 && p.rh_over_rg < 1.35,
        "{}",
        p.rh_over_rg
    );
    // Mass from the primaries: N 4/3 pi a^3 rho_p with N = kf (Rg/a)^Df.
    let c = CaptureCase::default();
    let n = c.kf * (c.size_m / (2.0 * (5.0f64 / 3.0).sqrt()) / c.primary_radius_m).powf(c.df);
    let m = n * 4.0 / 3.0 * PI * c.primary_radius_m.powi(3) * c.particle_density_kg_m3;
    assert!((p.mass_kg / m - 1.0).abs() < 1e-12);
}

#[test]
fn cli_prints_p_s_and_rejects_bad_input() {
    let o = comminute(&[
        "capture",
        "--bead-diameter",
        "1e-3",
        "--velocity",
        "1",
        "--size",
        "5e-6",
        "--df",
        "2.5",
        "--viscosity",
        "1e-3",
        "--rh-over-rg",
        "1.2",
        "--samples",
        "500",
        "--seed",
        "3",
        "--json",
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let j: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let p = j["p_s"].as_f64().unwrap();
    let ci = j["p_s_ci95"].as_array().unwrap();
    assert!(ci[0].as_f64().unwrap() <= p && p <= ci[1].as_f64().unwrap());
    assert!(j["stokes_number"].as_f64().unwrap() > 0.0);
    for (args, needle) in [
        (vec!["--viscosity=-1e-3"], "--viscosity -0.001"),
        (vec!["--size", "2e-3"], "--size 0.002"),
        (vec!["--eccentricity", "1"], "--eccentricity 1"),
        (vec!["--df", "0.5"], "--df 0.5"),
        (vec!["--velocity", "NaN"], "--velocity NaN"),
        (vec!["--min-gap", "1e-5"], "--min-gap"),
        (vec!["--samples", "0"], "--samples 0"),
        (vec!["--bead-diameter=-1"], "--bead-diameter -1"),
        (vec!["--primary-radius", "3e-6"], "at least 2"),
        (vec!["--precision", "0"], "--precision 0"),
        (vec!["--precision", "NaN"], "--precision NaN"),
        (
            vec!["--precision", "0.05", "--max-samples", "100"],
            "--max-samples 100",
        ),
    ] {
        let mut a = vec!["capture", "--rh-over-rg", "1.2"];
        a.extend(&args);
        let o = comminute(&a);
        let err = String::from_utf8_lossy(&o.stderr);
        assert_eq!(o.status.code(), Some(2), "{args:?}: {err}");
        assert!(err.contains(needle), "{args:?}: '{needle}' not in {err}");
        assert!(!err.contains("panicked"));
    }
}

#[test]
fn cli_sweep_writes_a_capture_table_and_plot() {
    let dir = std::env::temp_dir().join(format!("comminute-capture-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let csv = dir.join("table.csv");
    let svg = dir.join("ps.svg");
    let o = comminute(&[
        "capture",
        "sweep",
        "--velocities",
        "0.5,2",
        "--sizes",
        "3e-6,1e-5",
        "--rh-over-rg",
        "1.2",
        "--samples",
        "300",
        "--out",
        csv.to_str().unwrap(),
        "--plot",
        svg.to_str().unwrap(),
        "--quiet",
    ]);
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let text = std::fs::read_to_string(&csv).unwrap();
    let lines: Vec<&str> = text.lines().collect();
    assert_eq!(lines.len(), 5, "{text}");
    assert!(lines[0].contains("p_s,p_s_ci95_lo,p_s_ci95_hi,stokes_number"));
    assert!(std::fs::read_to_string(&svg).unwrap().contains("<polyline"));
    let meta: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("table.meta.json")).unwrap())
            .unwrap();
    assert_eq!(meta["samples"], 300);
    assert_eq!(meta["cases"], 4);
    // Bad input in one case of the sweep: exit 2 and no table written.
    let bad = dir.join("bad.csv");
    let o = comminute(&[
        "capture",
        "sweep",
        "--velocities=0.5,-2",
        "--rh-over-rg",
        "1.2",
        "--out",
        bad.to_str().unwrap(),
        "--quiet",
    ]);
    assert_eq!(o.status.code(), Some(2));
    assert!(String::from_utf8_lossy(&o.stderr).contains("--velocity -2"));
    assert!(!bad.exists());
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn wilson_interval_matches_newcombe_1998() {
    // Newcombe (1998), Stat. Med. 17, 857, Table II, method 3 (score interval without
    // continuity correction), printed to 4 decimals: the bound is their rounding.
    for (k, n, lo, hi) in [
        (81, 263, 0.2553, 0.3662),
        (15, 148, 0.0624, 0.1605),
        (0, 20, 0.0, 0.1611),
        (1, 29, 0.0061, 0.1718),
    ] {
        let [a, b] = comminute::capture::wilson_interval(k, n);
        assert!(
            (a - lo).abs() < 5e-5 && (b - hi).abs() < 5e-5,
            "{k}/{n}: {a} {b}"
        );
    }
}

#[test]
fn sampling_to_a_precision_holds_the_analytic_limits_and_is_cheaper_than_plain_sampling() {
    use comminute::capture::{estimate_to_precision, Precision, Settings};
    let settings = Settings::default();
    let pr = |rel: f64| Precision {
        relative_half_width: rel,
        ..Precision::default()
    };
    // Fluid-following aggregates: the exact P_S = 0.07087 of the test above (u0 = 0.26621).
    let light = CaptureCase {
        particle_density_kg_m3: 0.1,
        ..case()
    };
    let e = estimate_to_precision(&light, &pr(0.02), 3, &settings).unwrap();
    let half = 0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0]);
    assert_eq!(e.precision_met, Some(true));
    assert!(half <= 0.02 * e.p_s * (1.0 + 1e-12), "{half} vs {}", e.p_s);
    assert!(
        e.p_s_ci95[0] <= 0.07087 && 0.07087 <= e.p_s_ci95[1],
        "{} {:?}",
        e.p_s,
        e.p_s_ci95
    );
    // Plain sampling needs (1.96/0.02)^2 (1 - p)/p samples, p = P_S/2.441 the captured share
    // of the sampled volume: 3.2e5. The strata reach it with a fraction of that.
    let plain = (1.96f64 / 0.02).powi(2) * (1.0 - e.p_s / 2.441) / (e.p_s / 2.441);
    assert!(
        (e.samples as f64) < 0.35 * plain,
        "{} samples vs {plain:.0} plain",
        e.samples
    );
    // Inertial aggregates: P_S = (1 - h_f/x)^2.
    let heavy = CaptureCase {
        particle_density_kg_m3: 1e9,
        ..case()
    };
    let e = estimate_to_precision(&heavy, &pr(0.01), 3, &settings).unwrap();
    assert!(
        e.p_s_ci95[0] <= e.p_s_geometric && e.p_s_geometric <= e.p_s_ci95[1],
        "{} {:?} vs {}",
        e.p_s,
        e.p_s_ci95,
        e.p_s_geometric
    );
    // Beads that stop before x: exactly nothing, no sample spent.
    let stuck = CaptureCase {
        viscosity_pa_s: 0.4,
        ..heavy
    };
    let e = estimate_to_precision(&stuck, &pr(0.05), 3, &settings).unwrap();
    assert_eq!((e.p_s, e.samples, e.precision_met), (0.0, 0, Some(true)));
    // The default case (St 0.05) against 60 000 plain samples: the two estimates agree within
    // their combined half-widths, and the same on one and two threads, bit for bit.
    let c = case();
    let run = |threads: usize| {
        rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap()
            .install(|| estimate_to_precision(&c, &pr(0.05), 9, &settings).unwrap())
    };
    let (a, b) = (run(1), run(2));
    assert_eq!(a.p_s.to_bits(), b.p_s.to_bits());
    assert_eq!(a.samples, b.samples);
    let p = estimate(&c, 60_000, 4).unwrap();
    let h = |e: &comminute::capture::CaptureEstimate| 0.5 * (e.p_s_ci95[1] - e.p_s_ci95[0]);
    assert!(
        (a.p_s - p.p_s).abs() <= h(&a) + h(&p),
        "{} vs {} (plain)",
        a.p_s,
        p.p_s
    );
}

#[test]
fn the_approach_speed_for_a_contact_speed_lands_the_beads_at_it() {
    // A slow approach in a viscous slurry: started at 5 mm/s the beads stop short of x (the
    // stuck case above); started at the speed the lubrication law gives, they touch at it.
    let c = CaptureCase {
        viscosity_pa_s: 0.05,
        velocity_m_s: 5e-3,
        ..case()
    };
    assert!(!BeadPath::new(&c, 0.05).contact);
    let v0 = c.approach_speed_for_contact(5e-3);
    let lub = LubricatedApproach::equal_beads(
        c.bead_diameter_m,
        c.bead_density_kg_m3,
        c.fluid_density_kg_m3,
        c.viscosity_pa_s,
    );
    // Exact: v(h_min) = v0 - k ln(h0/h_min).
    let h0 = c.approach_gap_over_diameter * c.bead_diameter_m;
    assert!((lub.analytic_speed(v0, h0, c.min_gap_m) / 5e-3 - 1.0).abs() < 1e-12);
    let touched = CaptureCase {
        velocity_m_s: v0,
        ..c.clone()
    };
    let p = BeadPath::new(&touched, 0.05);
    assert!(p.contact && p.reaches_size);
    // The RK4 approach lands on the analytic speed (its error at this step: below 1e-6).
    assert!(
        (p.impact_speed_m_s / 5e-3 - 1.0).abs() < 1e-6,
        "{}",
        p.impact_speed_m_s
    );
}
