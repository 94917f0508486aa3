//! Scenes shared by the integration tests.

/// A small analytic mill (about 1700 beads of 1 mm on a disc turning at 4 m/s, 2500 steps).
pub fn small_mill() -> String {
    r#"
gravity_m_s2 = [0.0, 0.0, -200.0]
[time]
dt_s = 2e-6
spinup_s = 2.5e-3
measure_s = 2.5e-3
[stirrer]
tip_speed_m_s = 4.0
[geometry.analytic]
chamber_diameter_m = 0.02
chamber_length_m = 0.008
shaft_diameter_m = 0.005
disc_diameter_m = 0.014
disc_thickness_m = 0.002
disc_z_m = [0.004]
n_theta = 32
[beads]
filling_ratio = 0.6
diameter_m = 0.001
density_kg_m3 = 6000.0
seed = 3
[material]
youngs_pa = 1e8
poisson = 0.3
restitution = 0.5
friction = 0.3
"#
    .to_string()
}
