//! The energy balance of the default mill's suspension flow alone (no beads): the power the
//! stirrer's walls give the fluid against the viscous dissipation the lattice reports (`2 rho
//! nu S:S` from each cell's non-equilibrium stress, molecular and eddy) and the change of the
//! fluid's kinetic energy, at several viscosities. The flow spins up for 0.1 s from rest and is
//! measured over the next 0.1 s.
//!
//! `cargo run --release --example mill_fluid_energy -- [mu,mu,...] [C_s]` (viscosities in Pa s,
//! default 0.001,0.005,0.05,1; default Smagorinsky constant). Prints CSV.

use comminute::dem::suspension::{lattice::DEFAULT_SMAGORINSKY, DiscMill, FlowLattice};
use nalgebra::Vector3;

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let mus: Vec<f64> = args
        .first()
        .map(|a| {
            a.split(',')
                .map(|v| v.parse().expect("viscosity (Pa s)"))
                .collect()
        })
        .unwrap_or_else(|| vec![0.001, 0.005, 0.05, 1.0]);
    let cs: f64 = args
        .get(1)
        .map(|v| v.parse().expect("Smagorinsky constant"))
        .unwrap_or(DEFAULT_SMAGORINSKY);
    // The default mill (data/scenes/default_mill.toml): D 50 mm x 30 mm, shaft 12 mm, one disc
    // of 40 x 4 mm, 6 m/s at the tip; its lattice: 2 mm cells, 25 us steps, 1200 kg/m3.
    let shape = DiscMill {
        chamber_radius_m: 0.025,
        length_m: 0.03,
        shaft_radius_m: 0.006,
        disc_radius_m: 0.02,
        disc_half_thickness_m: 0.002,
        disc_z_m: vec![0.015],
    };
    let omega = 6.0 / 0.02;
    let (rho, dx, dt) = (1200.0, 2e-3, 2.5e-5);
    let steps = (0.1 / dt) as usize;
    println!(
        "viscosity_pa_s,tau,stirrer_to_fluid_w,dissipation_w,kinetic_energy_change_w,residual"
    );
    for mu in mus {
        let mut lat = FlowLattice::new(
            &shape,
            Vector3::new(-0.026, -0.026, 0.0),
            Vector3::new(0.026, 0.026, 0.03),
            [false; 3],
            dx,
            dt,
            rho,
            mu / rho,
            cs,
        )
        .expect("lattice");
        let mut ke0 = 0.0;
        for _ in 0..steps {
            ke0 = lat.step(omega).kinetic_energy_j;
        }
        let (mut input, mut diss, mut ke1) = (0.0, 0.0, 0.0);
        for _ in 0..steps {
            let s = lat.step(omega);
            input += -s.torque_z_nm[1] * omega * dt;
            diss += s.dissipation_w * dt;
            ke1 = s.kinetic_energy_j;
        }
        let t = steps as f64 * dt;
        println!(
            "{mu},{:.6},{:.4},{:.4},{:.4},{:.4}",
            lat.tau(),
            input / t,
            diss / t,
            (ke1 - ke0) / t,
            (input - diss - (ke1 - ke0)) / input
        );
    }
}
