//! Cost of the DEM force phases per item: the FCC block of `comminute bench dem-fcc --cells 8`
//! (2048 spheres, 10 800 bonds) after 300 steps, then 3000 force evaluations on that frozen
//! state, best of three; prints ns per listed pair and per bond. Less noisy than the whole
//! benchmark for comparing kernels (`cargo run --release --example dem_probe`).
fn main() {
    let mut sim = comminute::bench::dem::fcc_impact_scene(8);
    sim.track_energy = false;
    for _ in 0..300 {
        sim.step();
    }
    let touching = sim.neighbors.pairs.len();
    let p = &sim.particles;
    let in_contact = sim
        .neighbors
        .pairs
        .iter()
        .filter(|&&(i, j)| {
            let (i, j) = (i as usize, j as usize);
            (p.pos[i] - p.pos[j]).norm_squared() < (p.radius[i] + p.radius[j]).powi(2)
        })
        .count();
    println!("pairs in contact: {in_contact}");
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
    let (np, nb) = (touching as f64, sim.bonds.len() as f64);
    println!(
        "pairs {} bonds {}: pair {:.2} ns/pair, bond {:.2} ns/bond",
        touching,
        sim.bonds.len(),
        best.0 / reps as f64 / np * 1e9,
        best.1 / reps as f64 / nb * 1e9
    );
}
