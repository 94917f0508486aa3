//! The energy balance of the default mill's suspension flow alone (no beads): the power the
//! stirrer's walls give the fluid (from its torque, and as the walls' work at the velocities
//! their forces act with) against the viscous dissipation the lattice reports (`2 rho nu S:S`
//! from each cell's non-equilibrium stress, molecular and eddy, plus the wall model's layers)
//! and the change of the fluid's kinetic energy, at several viscosities. The flow spins up for
//! 0.1 s from rest and is measured over the next 0.1 s. The lattice is the one `comminute mill` builds for
//! `data/scenes/default_mill.toml` with `model = "lattice"`.
//!
//! `cargo run --release --example mill_fluid_energy -- [mu,mu,...] [C_s] [u,u,...] [WALLS]`
//! (viscosities in Pa s, default 0.001,0.005,0.05,1; default Smagorinsky constant; the stirrer's
//! tip speed in lattice units, `fluid.lattice_tip_speed`, default the scene's; `fluid.wall_model`,
//! `werner_wengle` (default) or `no_slip`). Prints CSV.

use comminute::dem::suspension::lattice::{DEFAULT_SMAGORINSKY, DEFAULT_TIP_SPEED};
use comminute::dem::suspension::WallModel;
use comminute::mill::{self, scene::FluidModel, MillOptions, MillScene};
use std::path::Path;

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
    let tips: Vec<f64> = args
        .get(2)
        .map(|a| {
            a.split(',')
                .map(|v| v.parse().expect("lattice tip speed (-)"))
                .collect()
        })
        .unwrap_or_else(|| vec![DEFAULT_TIP_SPEED]);
    let walls = match args.get(3).map(String::as_str) {
        None | Some("werner_wengle") => WallModel::WernerWengle,
        Some("no_slip") => WallModel::NoSlip,
        Some(other) => panic!("wall model {other:?}: werner_wengle or no_slip"),
    };
    let scene = MillScene::from_toml_file(Path::new("data/scenes/default_mill.toml"))
        .expect("data/scenes/default_mill.toml (run from the repository root)");
    println!(
        "viscosity_pa_s,lattice_tip_speed,substeps,tau,stirrer_torque_nm,stirrer_link_torque_nm,\
         stirrer_to_fluid_w,walls_work_w,dissipation_w,layer_dissipation_w,\
         kinetic_energy_change_w,residual,residual_walls_work"
    );
    for (mu, tip) in mus
        .iter()
        .flat_map(|&mu| tips.iter().map(move |&tip| (mu, tip)))
    {
        // The mill's own lattice (cells, step, walls), built for the scene at this viscosity.
        let mut s = scene.clone();
        let fluid = s
            .fluid
            .as_mut()
            .expect("the default mill has a [fluid] table");
        fluid.model = FluidModel::Lattice;
        fluid.viscosity_pa_s = mu;
        fluid.smagorinsky = cs;
        fluid.lattice_tip_speed = tip;
        fluid.wall_model = walls;
        // The beads are not stepped here: their lubrication's time-step check does not apply.
        fluid.lubrication = false;
        let built = mill::build(&s, &MillOptions::default()).expect("mill");
        let omega = built.omega_rad_s;
        let mut lat = built.sim.suspension.expect("lattice").lattice;
        let dt = lat.dt_s;
        let steps = (0.1 / dt).round() as usize;
        let mut ke0 = 0.0;
        for _ in 0..steps {
            ke0 = lat.step(omega).kinetic_energy_j;
        }
        let (mut input, mut diss, mut ke1, mut torque) = (0.0, 0.0, 0.0, 0.0);
        let (mut link_torque, mut walls, mut layers) = (0.0, 0.0, 0.0);
        for _ in 0..steps {
            let st = lat.step(omega);
            torque += st.torque_z_nm[1] / steps as f64;
            link_torque += st.link_torque_z_nm[1] / steps as f64;
            input += -st.torque_z_nm[1] * omega * dt;
            walls += st.walls_work_w * dt;
            diss += st.dissipation_w * dt;
            layers += st.layer_dissipation_w * dt;
            ke1 = st.kinetic_energy_j;
        }
        let t = steps as f64 * dt;
        let dke = ke1 - ke0;
        println!(
            "{mu},{tip},{},{:.6},{torque:.5},{link_torque:.5},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4},{:.4}",
            (dt / built.sim.dt).round(),
            lat.tau(),
            input / t,
            walls / t,
            diss / t,
            layers / t,
            dke / t,
            (input - diss - dke) / input,
            (walls - diss - dke) / walls
        );
    }
}
