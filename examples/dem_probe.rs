//! Cost of the DEM force phases per item: the FCC block of `comminute bench dem-fcc --cells 8`
//! (2048 spheres, 10 800 bonds) after 300 steps, then 3000 force evaluations on that frozen
//! state, best of three; prints ns per bond (with the contact of its pair, evaluated with it)
//! and per listed pair without a bond. Less noisy than the whole benchmark for comparing
//! kernels (`cargo run --release --example dem_probe`).
fn main() {
    let mut sim = comminute::bench::dem::fcc_impact_scene(8);
    sim.track_energy = false;
    for _ in 0..300 {
        sim.step();
    }
    let p = &sim.particles;
    let touch = |i: u32, j: u32| {
        let (i, j) = (i as usize, j as usize);
        (p.pos[i] - p.pos[j]).norm_squared() < (p.radius[i] + p.radius[j]).powi(2)
    };
    let bonded_in_contact = (0..sim.bonds.len())
        .filter(|&b| touch(sim.bonds.i[b], sim.bonds.j[b]))
        .count();
    println!(
        "bonded pairs in contact: {bonded_in_contact} of {}",
        sim.bonds.len()
    );
    let listed = sim.neighbors.pairs.len();
    let reps = 3000;
    let best = (0..3)
        .map(|_| {
            sim.timing = Default::default();
            for _ in 0..reps {
                sim.compute_forces();
            }
            (sim.timing.pair_s, sim.timing.bond_s)
        })
        .fold((f64::INFINITY, f64::INFINITY), |a, b| {
            (a.0.min(b.0), a.1.min(b.1))
        });
    let per = |s: f64, n: usize| match n {
        0 => "-".to_string(),
        n => format!("{:.2}", s / reps as f64 / n as f64 * 1e9),
    };
    println!(
        "bonds {}: {} ns/bond (with its contact); listed pairs without a bond {}: {} ns/pair",
        sim.bonds.len(),
        per(best.1, sim.bonds.len()),
        listed,
        per(best.0, listed)
    );
}
