//! The inputs the hostile cases start from: small, valid, written by hand.

/// A chain of four touching primaries of 250 nm (`x,y,z,r` in metres).
pub const AGG: &str =
    "x,y,z,r\n0,0,0,2.5e-7\n5e-7,0,0,2.5e-7\n1e-6,0,0,2.5e-7\n1e-6,5e-7,0,2.5e-7\n";

/// A PSD start (`size_um,mass_fraction`).
pub const PSD: &str = "size_um,mass_fraction\n1,0.2\n2,0.5\n4,0.3\n";

/// A small analytic mill scene (a few thousand beads, a few hundred steps).
pub fn mill(extra_top: &str, beads: &str) -> String {
    format!(
        r#"{extra_top}
gravity_m_s2 = [0.0, 0.0, -200.0]
[time]
dt_s = 2e-6
spinup_s = 2e-4
measure_s = 2e-4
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
{beads}
[material]
youngs_pa = 1e8
poisson = 0.3
restitution = 0.5
friction = 0.3
"#
    )
}

/// The bed of [`mill`]: 1 mm beads at filling 0.3.
pub const BED: &str = "filling_ratio = 0.3\ndiameter_m = 0.001\ndensity_kg_m3 = 6000.0\nseed = 3";

/// A LIGGGHTS `bond_style gran` script: two bonded spheres of 0.5 mm pulled apart. `{atoms}`
/// holds the `create_atoms` lines, `{dt}` the time step, `{run}` the steps of the last run,
/// `{extra}` lines before it.
pub const SCRIPT: &str = r#"variable R equal 0.5e-3
variable d equal 2*${R}
atom_style hybrid granular bond/gran n_bondtypes 1 bonds_per_atom 6 disableNormalContact 1
hard_particles yes
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
region reg block -0.01 0.01 -0.01 0.01 -0.01 0.01 units box
create_box 1 reg
neighbor 0.2e-3 bin
neigh_modify delay 0
fix m1 all property/global youngsModulus peratomtype 1.0e9
fix m2 all property/global poissonsRatio peratomtype 0.25
fix m3 all property/global coefficientRestitution peratomtypepair 1 0.5
fix m4 all property/global coefficientFriction peratomtypepair 1 0.5
pair_style gran model hertz tangential history
pair_coeff * *
bond_style gran
bond_coeff 1 1.0 0.0 1.0e9 4.0e8 1 0.5 1 1.0e6 1.0e6
{atoms}
set group all density 2500 diameter ${d}
group a1 id 1
group a2 id 2
timestep {dt}
fix integr all nve/sphere
fix bondcr all bond/create/gran 1 1 1 1.001 1 6 doNorm yes
run 1
fix_modify bondcr every 0
velocity a1 set -1e-3 0.0 0.0
velocity a2 set 1e-3 0.0 0.0
fix sf1 a1 setforce 0.0 0.0 0.0
fix sf2 a2 setforce 0.0 0.0 0.0
{extra}
run {run}
"#;

/// The two atoms of [`SCRIPT`], touching.
pub const TWO_ATOMS: &str =
    "create_atoms 1 single -0.5e-3 0.0 0.0 units box\ncreate_atoms 1 single 0.5e-3 0.0 0.0 units box";

/// [`SCRIPT`] with its placeholders filled.
pub fn script(atoms: &str, dt: &str, run: &str, extra: &str) -> String {
    SCRIPT
        .replace("{atoms}", atoms)
        .replace("{dt}", dt)
        .replace("{run}", run)
        .replace("{extra}", extra)
}

/// The good script: 1000 steps of 1e-8 s.
pub fn good_script() -> String {
    script(TWO_ATOMS, "1e-8", "1000", "")
}

/// A small sweep config for `comminute tables build` (drag cases only, RPY: fast).
pub const TABLES: &str = r#"name = "hostile"
seed = 1
[material]
primary_radius_m = 1e-7
density_kg_m3 = 2500
youngs_pa = 1e8
poisson = 0.25
restitution = 0.5
friction = 0.5
kf = 1.3
[bond]
law = "parallel"
youngs_pa = 1e8
radius_factor = 0.5
strength_pa = [1e7]
[drag]
df = [1.8]
n_primaries = [16]
realisations = 1
"#;
