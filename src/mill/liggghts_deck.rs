//! `comminute mill export SCENE --out DIR`: a mill scene written as a LIGGGHTS deck that the
//! packaged LIGGGHTS-PUBLIC 3.8 runs serially or under `mpirun -np N`, so that a mill larger
//! than one machine can be run there and read back with [`super::liggghts_import`].
//!
//! The deck (`in.run`, `beads.data`, `chamber.stl`, `stirrer.stl`, `mill.json`) is the scene's
//! dry mill as `comminute mill` builds it: the same beads at t = 0 (a generated bed included),
//! the same meshes (an STL scene's files copied byte for byte, an analytic mill written as the
//! triangles comminute meshes), `pair_style gran model hertz tangential history` with the
//! scene's material, gravity, the stirrer turning about +z from t = 0 (`fix move/mesh
//! rotate`), and the scene's counting windows as `dump local` of `compute pair/gran/local`
//! every `logging.sample_every` steps (the contacts the 5-step sampling emulation sees).
//! Torques and kinetic energies go to `ave.txt` (`fix ave/time`). LIGGGHTS writes its outputs
//! next to `in.run`.
//!
//! LIGGGHTS has no suspension: a wet scene is refused unless the export is asked to drop the
//! fluid (`--dry`), which it then says.

use super::{build, schedule, MillOptions, MillScene, Schedule};
use crate::dem::mesh::Triangle;
use crate::error::{Error, Result};
use serde::{Deserialize, Serialize};
use std::fmt::Write as _;
use std::path::Path;

type V3 = nalgebra::Vector3<f64>;

/// Columns of the contact dumps: `compute pair/gran/local pos vel id force_normal delta`.
pub const CONTACT_COLUMNS: usize = 19;

/// What an exported deck is, as written to `mill.json` and read back by the import (SI units).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct DeckInfo {
    /// The scene's description.
    pub description: String,
    /// Beads (atoms 1..=n_beads in `beads.data`, in comminute's order).
    pub n_beads: usize,
    /// Time step (s).
    pub dt_s: f64,
    /// Spin-up steps.
    pub n_spinup: u64,
    /// Measurement steps.
    pub n_measure: u64,
    /// All steps.
    pub n_total: u64,
    /// Steps between contact snapshots.
    pub sample_every: u64,
    /// Counting windows: `[first snapshot step, steps]`; window `j` is dumped to
    /// `contacts_w<j>.txt`.
    pub windows: Vec<[u64; 2]>,
    /// Steps per row of `ave.txt` (averages of every `ave_every` steps over the row's block).
    pub ave_block_steps: u64,
    /// Steps between the samples averaged in a row of `ave.txt`.
    pub ave_every: u64,
    /// Meshes in `ave.txt` order (`chamber`, `stirrer`), whose torque z is written there.
    pub meshes: Vec<String>,
    /// Stirrer tip speed (m/s).
    pub tip_speed_m_s: f64,
    /// Stirrer angular velocity about +z (rad/s).
    pub omega_rad_s: f64,
    /// Young's modulus (Pa).
    pub youngs_pa: f64,
    /// Poisson ratio.
    pub poisson: f64,
    /// Restitution coefficient.
    pub restitution: f64,
    /// Friction coefficient.
    pub friction: f64,
    /// Gravity (m/s2).
    pub gravity_m_s2: [f64; 3],
    /// Neighbour skin (m).
    pub skin_m: f64,
    /// Free volume of the chamber, fluid + beads (m3).
    pub free_volume_m3: f64,
    /// The scene was wet and its fluid was dropped.
    pub fluid_dropped: bool,
}

impl DeckInfo {
    /// Seconds over which collisions are counted: the windows' steps times dt.
    pub fn counting_time_s(&self) -> f64 {
        self.windows.iter().map(|w| w[1]).sum::<u64>() as f64 * self.dt_s
    }
}

/// Writes the deck of `scene` into `out_dir` (replaced atomically); `dry` drops a wet scene's
/// fluid instead of refusing it.
pub fn export(
    scene: &MillScene,
    scene_path: &Path,
    opts: &MillOptions,
    out_dir: &Path,
    dry: bool,
) -> Result<DeckInfo> {
    if scene.fluid.is_some() && !dry {
        return Err(Error::input(
            "fluid: LIGGGHTS has no suspension, so a wet scene cannot be exported as it is; \
             --dry exports its dry mill (beads, meshes, contacts and gravity without the fluid)",
        ));
    }
    let l = &scene.logging;
    if l.sample_every == 0 {
        return Err(Error::input(
            "logging.sample_every = 0: LIGGGHTS gives the contacts only as snapshots; set the \
             steps between snapshots (5 as the reference)",
        ));
    }
    let mut dry_scene = scene.clone();
    dry_scene.fluid = None;
    let built = build(&dry_scene, opts)?;
    let sim = &built.sim;
    let dt = sim.dt;
    let Schedule {
        n_spin,
        n_meas,
        n_total,
        windows,
    } = schedule(scene, dt, opts)?;
    let nc = l.sample_every as u64;
    let block = (l.timeseries_every_steps.max(1) as u64).max(nc);
    let block = block - block % nc;
    let g = &scene.geometry;
    // Meshes: an STL scene's files as they are, an analytic mill as comminute meshes it.
    let mut meshes: Vec<(String, Vec<u8>, Vec<Triangle>)> = Vec::new();
    if let Some(a) = &g.analytic {
        for (name, tris) in [("chamber", a.chamber()), ("stirrer", a.stirrer())] {
            meshes.push((name.into(), crate::dem::mesh::ascii_stl(name, &tris), tris));
        }
    } else {
        for (name, field, p) in [
            ("chamber", "geometry.chamber_stl", &g.chamber_stl),
            ("stirrer", "geometry.stirrer_stl", &g.stirrer_stl),
        ] {
            if let Some(p) = p {
                let path = scene.resolve(p);
                let bytes = std::fs::read(&path)
                    .map_err(|e| Error::input(format!("{field}: {}: {e}", path.display())))?;
                let tris = crate::dem::mesh::read_stl(&path)
                    .map_err(|e| Error::input(format!("{field}: {e}")))?;
                meshes.push((name.into(), bytes, tris));
            }
        }
    }
    let m = &scene.material;
    let info = DeckInfo {
        description: scene.description.clone(),
        n_beads: sim.particles.len(),
        dt_s: dt,
        n_spinup: n_spin,
        n_measure: n_meas,
        n_total,
        sample_every: nc,
        windows: windows.iter().map(|w| [w.start, w.len]).collect(),
        ave_block_steps: block,
        ave_every: nc,
        meshes: meshes.iter().map(|(n, _, _)| n.clone()).collect(),
        tip_speed_m_s: built.tip_speed_m_s,
        omega_rad_s: built.omega_rad_s,
        youngs_pa: m.youngs_pa,
        poisson: m.poisson,
        restitution: m.restitution,
        friction: m.friction,
        gravity_m_s2: scene.gravity_m_s2,
        skin_m: scene.skin_m,
        free_volume_m3: built.free_volume_m3,
        fluid_dropped: scene.fluid.is_some(),
    };
    let dir = crate::io::AtomicDir::new(out_dir, &[scene_path])?;
    // The box: the meshes and the beads, widened by a bead diameter.
    let pad = 2.0 * sim.particles.radius.iter().copied().fold(0.0, f64::max);
    let points = meshes
        .iter()
        .flat_map(|(_, _, t)| t.iter().flatten())
        .chain(&sim.particles.pos);
    let (lo, hi) = points.fold(
        (V3::repeat(f64::INFINITY), V3::repeat(f64::NEG_INFINITY)),
        |(lo, hi), x| (lo.inf(x), hi.sup(x)),
    );
    let bounds = (lo.add_scalar(-pad), hi.add_scalar(pad));
    dir.write("beads.data", data_file(sim, &bounds).as_bytes())?;
    for (name, bytes, _) in &meshes {
        dir.write(&format!("{name}.stl"), bytes)?;
    }
    dir.write("in.run", input_script(&info).as_bytes())?;
    let json = serde_json::to_string_pretty(&info)
        .map_err(|e| Error::Internal(format!("mill.json: {e}")))?;
    dir.write("mill.json", json.as_bytes())?;
    dir.commit()?;
    Ok(info)
}

/// `beads.data`: the beads at t = 0 as `read_data` reads them for `atom_style granular`
/// (`id type diameter density x y z`, then `Velocities`: `id vx vy vz omegax omegay omegaz`),
/// in the box `bounds` (lower and upper corner, m).
fn data_file(sim: &super::MillSim, bounds: &(V3, V3)) -> String {
    let p = &sim.particles;
    let (lo, hi) = bounds;
    let mut s = format!(
        "LIGGGHTS data file written by comminute mill export\n\n{} atoms\n1 atom types\n\n",
        p.len()
    );
    for (k, ax) in ["x", "y", "z"].iter().enumerate() {
        let _ = writeln!(s, "{:.17e} {:.17e} {ax}lo {ax}hi", lo[k], hi[k]);
    }
    s.push_str("\nAtoms\n\n");
    for k in 0..p.len() {
        let r = p.radius[k];
        let rho = p.mass[k] / (4.0 / 3.0 * std::f64::consts::PI * r * r * r);
        let x = p.pos[k];
        let _ = writeln!(
            s,
            "{} 1 {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            k + 1,
            2.0 * r,
            rho,
            x.x,
            x.y,
            x.z
        );
    }
    s.push_str("\nVelocities\n\n");
    for k in 0..p.len() {
        let (v, w) = (p.vel[k], p.omega[k]);
        let _ = writeln!(
            s,
            "{} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e} {:.17e}",
            k + 1,
            v.x,
            v.y,
            v.z,
            w.x,
            w.y,
            w.z
        );
    }
    s
}

/// The deck's `in.run`.
fn input_script(d: &DeckInfo) -> String {
    let mut s = String::new();
    let w = |s: &mut String, line: String| {
        s.push_str(&line);
        s.push('\n');
    };
    w(
        &mut s,
        format!(
            "# {}\n# written by comminute mill export: {} beads, tip speed {} m/s (omega {} \
             rad/s), dt {} s,\n# {} spin-up + {} measured steps, contacts every {} steps in {} \
             window(s)\n# Run: liggghts -in in.run, or mpirun -np N liggghts -in in.run; then \
             comminute mill import .",
            d.description.replace('\n', " "),
            d.n_beads,
            d.tip_speed_m_s,
            d.omega_rad_s,
            d.dt_s,
            d.n_spinup,
            d.n_measure,
            d.sample_every,
            d.windows.len()
        ),
    );
    if d.fluid_dropped {
        w(
            &mut s,
            "# The scene's fluid is not exported: this is its dry mill.".into(),
        );
    }
    for l in [
        "atom_style   granular",
        "atom_modify  map array",
        "boundary     f f f",
        "newton       off",
        "communicate  single vel yes",
        "units        si",
        "read_data    beads.data",
    ] {
        w(&mut s, l.into());
    }
    w(&mut s, format!("neighbor     {:e} bin", d.skin_m));
    w(&mut s, "neigh_modify delay 0".into());
    w(&mut s, String::new());
    w(
        &mut s,
        format!(
            "fix m1 all property/global youngsModulus peratomtype {:e}",
            d.youngs_pa
        ),
    );
    w(
        &mut s,
        format!(
            "fix m2 all property/global poissonsRatio peratomtype {}",
            d.poisson
        ),
    );
    w(
        &mut s,
        format!(
            "fix m3 all property/global coefficientRestitution peratomtypepair 1 {}",
            d.restitution
        ),
    );
    w(
        &mut s,
        format!(
            "fix m4 all property/global coefficientFriction peratomtypepair 1 {}",
            d.friction
        ),
    );
    w(
        &mut s,
        "pair_style gran model hertz tangential history".into(),
    );
    w(&mut s, "pair_coeff * *".into());
    w(&mut s, format!("timestep {:e}", d.dt_s));
    let g = d.gravity_m_s2;
    let gn = (g[0] * g[0] + g[1] * g[1] + g[2] * g[2]).sqrt();
    if gn > 0.0 {
        w(
            &mut s,
            format!(
                "fix gravi all gravity {gn} vector {} {} {}",
                g[0] / gn,
                g[1] / gn,
                g[2] / gn
            ),
        );
    }
    w(&mut s, String::new());
    for m in &d.meshes {
        w(
            &mut s,
            format!("fix {m} all mesh/surface/stress file {m}.stl type 1 reference_point 0 0 0"),
        );
    }
    if !d.meshes.is_empty() {
        w(
            &mut s,
            format!(
                "fix walls all wall/gran model hertz tangential history mesh n_meshes {} meshes {}",
                d.meshes.len(),
                d.meshes.join(" ")
            ),
        );
    }
    w(&mut s, "fix integr all nve/sphere".into());
    if d.meshes.iter().any(|m| m == "stirrer") && d.omega_rad_s != 0.0 {
        let period = std::f64::consts::TAU / d.omega_rad_s.abs();
        let axis = if d.omega_rad_s > 0.0 { 1 } else { -1 };
        w(
            &mut s,
            format!(
                "fix rot all move/mesh mesh stirrer rotate origin 0 0 0 axis 0 0 {axis} period \
                 {period:.17e}"
            ),
        );
    }
    w(&mut s, String::new());
    w(&mut s, "compute tke all ke".into());
    w(&mut s, "compute rke all erotate/sphere".into());
    w(
        &mut s,
        "compute cpl all pair/gran/local pos vel id force_normal delta".into(),
    );
    w(&mut s, "variable t equal step*dt".into());
    let torques: Vec<String> = d.meshes.iter().map(|m| format!("f_{m}[6]")).collect();
    w(
        &mut s,
        format!(
            "fix avt all ave/time {} {} {} v_t c_tke c_rke {} file ave.txt",
            d.ave_every,
            d.ave_block_steps / d.ave_every,
            d.ave_block_steps,
            torques.join(" ")
        ),
    );
    w(
        &mut s,
        format!(
            "thermo_style custom step v_t atoms c_tke c_rke {} cpu",
            torques.join(" ")
        ),
    );
    w(&mut s, "thermo 1000".into());
    w(&mut s, "thermo_modify flush yes lost error norm no".into());
    w(&mut s, String::new());
    let cols: Vec<String> = (1..=CONTACT_COLUMNS)
        .map(|k| format!("c_cpl[{k}]"))
        .collect();
    let fmt = {
        let mut f = vec!["%.10g"; 12];
        f.extend(["%.0f"; 3]);
        f.extend(["%.10g"; 4]);
        f.join(" ")
    };
    let mut at = 0u64;
    for (j, win) in d.windows.iter().enumerate() {
        let [start, len] = *win;
        if start > at {
            w(&mut s, format!("run {}", start - at));
        }
        w(
            &mut s,
            format!(
                "dump dl{j} all local {} contacts_w{j}.txt {}",
                d.sample_every,
                cols.join(" ")
            ),
        );
        w(&mut s, format!("dump_modify dl{j} format \"{fmt}\""));
        w(&mut s, format!("run {len}"));
        w(&mut s, format!("undump dl{j}"));
        at = start + len;
    }
    if d.n_total > at {
        w(&mut s, format!("run {}", d.n_total - at));
    }
    s
}
