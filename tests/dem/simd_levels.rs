//! The contact and bond kernels give the same numbers, to the last bit, on every SIMD level the
//! CPU has (`comminute::dem::simd`: AVX-512, AVX2, the build's baseline): a bonded block whose
//! bonds break and whose fragments collide (bond, bonded-contact and sphere-pair kernels), a
//! wet analytic mill (the mill's pair kernel), and the default mill with its lattice flow (the
//! lattice's collision on the lanes of each level). Each case runs once per level on this machine;
//! the levels above what the CPU has are skipped and named.

use crate::common;

use comminute::bench::dem::fcc_impact_scene;
use comminute::dem::simd::{self, Level};
use comminute::mill::{self, MillOptions, MillScene};
use nalgebra::Vector3;
use std::path::Path;
use std::sync::Mutex;

/// The level is global: the cases of this file take turns.
static LEVEL_LOCK: Mutex<()> = Mutex::new(());

fn levels() -> Vec<Level> {
    let best = simd::detected();
    let all = [Level::Baseline, Level::Avx2, Level::Avx512];
    for l in all.iter().filter(|&&l| l > best) {
        eprintln!("level {} skipped: this CPU lacks it", l.name());
    }
    all.into_iter().filter(|&l| l <= best).collect()
}

type Bonded = (Vec<Vector3<f64>>, Vec<(u64, u32, u32)>, [f64; 4]);

/// 500 spheres, 2430 weak bonds (0.1 MPa) hitting a plane at 10 m/s for 800 steps.
fn breaking_block() -> Bonded {
    let mut sim = fcc_impact_scene(5);
    for v in &mut sim.particles.vel {
        *v = Vector3::new(0.0, 0.0, -10.0);
    }
    sim.bond_law.sigma_max_pa = 1e5;
    sim.bond_law.tau_max_pa = 1e5;
    sim.run(800);
    let e = sim.energy;
    (
        sim.particles.pos.clone(),
        sim.breaks.iter().map(|b| (b.step, b.i, b.j)).collect(),
        [
            e.contact_dissipated_j,
            e.bond_dissipated_j,
            sim.contact_energy,
            sim.bond_energy,
        ],
    )
}

#[test]
fn bonded_block_is_bitwise_the_same_on_every_level() {
    let _g = LEVEL_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let runs: Vec<(Level, Bonded)> = levels()
        .into_iter()
        .map(|l| (simd::set_level(l), breaking_block()))
        .collect();
    simd::set_level(Level::Avx512);
    let (l0, first) = &runs[0];
    assert!(first.1.len() > 10, "bonds break: {}", first.1.len());
    assert!(
        first.2[0] > 0.0,
        "sphere contacts dissipate: the pair kernels ran"
    );
    for (l, r) in &runs[1..] {
        assert_eq!(r.1, first.1, "breaks differ: {} vs {}", l.name(), l0.name());
        assert_eq!(
            r.0,
            first.0,
            "positions differ: {} vs {}",
            l.name(),
            l0.name()
        );
        assert_eq!(
            r.2,
            first.2,
            "energies differ: {} vs {}",
            l.name(),
            l0.name()
        );
    }
}

/// A wet analytic disc mill of 1 mm beads (lubrication and wet restitution on), 1500 steps.
fn wet_mill() -> (Vec<Vector3<f64>>, f64, usize) {
    // The mill of `tests/checkpoint_resume.rs`, wet.
    let text = common::small_mill()
        + "[fluid]\nviscosity_pa_s = 0.01\ndensity_kg_m3 = 1000.0\nswirl_fraction = 0.5\n";
    let scene = MillScene::from_toml_str(&text, Path::new(".")).unwrap();
    let mut built = mill::build(&scene, &MillOptions::default()).unwrap();
    built.sim.run(1500);
    let touching = built.sim.touching_pairs().len();
    (
        built.sim.particles.pos.clone(),
        mill::sim::bodies(&built.sim).torque_z[1],
        touching,
    )
}

#[test]
fn wet_mill_is_bitwise_the_same_on_every_level() {
    let _g = LEVEL_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let runs: Vec<(Level, _)> = levels()
        .into_iter()
        .map(|l| (simd::set_level(l), wet_mill()))
        .collect();
    simd::set_level(Level::Avx512);
    let (l0, first) = &runs[0];
    assert!(first.2 > 100, "beads touch: {} pairs", first.2);
    for (l, r) in &runs[1..] {
        assert_eq!(
            r.0,
            first.0,
            "positions differ: {} vs {}",
            l.name(),
            l0.name()
        );
        assert_eq!(
            r.1,
            first.1,
            "stirrer torque differs: {} vs {}",
            l.name(),
            l0.name()
        );
    }
}

/// The default mill with the lattice flow (wall model, Smagorinsky), 300 bead steps (60 lattice
/// steps): bead positions, the fluid's velocity field and its torque on the stirrer.
fn lattice_mill() -> (Vec<Vector3<f64>>, Vec<[f64; 3]>, [f64; 2]) {
    let text = include_str!("../../data/scenes/default_mill.toml")
        .replace("[fluid]\n", "[fluid]\nmodel = \"lattice\"\n");
    let scene =
        MillScene::from_toml_str(&text, Path::new("data/scenes/default_mill.toml")).unwrap();
    let mut sim = mill::build(&scene, &MillOptions::default()).unwrap().sim;
    sim.run(300);
    let fl = sim.suspension.as_ref().unwrap();
    (
        sim.particles.pos.clone(),
        fl.lattice.velocity_m_s.clone(),
        fl.last.torque_z_nm,
    )
}

#[test]
fn lattice_mill_is_bitwise_the_same_on_every_level() {
    let _g = LEVEL_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    let runs: Vec<(Level, _)> = levels()
        .into_iter()
        .map(|l| (simd::set_level(l), lattice_mill()))
        .collect();
    simd::set_level(Level::Avx512);
    let (l0, first) = &runs[0];
    assert!(
        first.1.iter().any(|u| u[0] != 0.0),
        "the fluid moves: the lattice stepped"
    );
    for (l, r) in &runs[1..] {
        let (a, b) = (l.name(), l0.name());
        assert_eq!(r.0, first.0, "positions differ: {a} vs {b}");
        assert_eq!(r.1, first.1, "fluid velocities differ: {a} vs {b}");
        assert_eq!(r.2, first.2, "fluid torques differ: {a} vs {b}");
    }
}

#[test]
fn the_environment_can_lower_the_level_but_not_raise_it() {
    assert_eq!(Level::parse("avx2"), Some(Level::Avx2));
    assert_eq!(Level::parse("sse9"), None);
    let _g = LEVEL_LOCK.lock().unwrap_or_else(|e| e.into_inner());
    assert_eq!(simd::set_level(Level::Baseline), Level::Baseline);
    assert_eq!(simd::level(), Level::Baseline);
    assert_eq!(simd::set_level(Level::Avx512), simd::detected());
}
