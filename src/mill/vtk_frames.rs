//! ParaView frames of a mill run (`--vtk-every N`): every N steps `vtk/beads_STEP.vtp` (id,
//! radius, velocity, angular velocity, force and the stress energy of the contacts each bead
//! began since the frame before), `vtk/stirrer_STEP.vtp` (the stirrer mesh at its angle), once
//! `vtk/chamber.vtp`, and `vtk/mill.pvd`, the time index in physical time that ParaView opens.

use super::sim::{ContactKind, MillSim};
use crate::dem::contact_log::NO_BEAD;
use crate::error::{Error, Result};
use crate::io::vtp::{self, Cells, PvdEntry, Values};
use crate::io::AtomicDir;
use nalgebra::{Rotation3, Vector3};

/// Folder of the frames inside the output directory.
pub const VTK_DIR: &str = "vtk";
/// The time index ParaView opens.
pub const PVD_FILE: &str = "mill.pvd";

/// The frames of one run: their spacing and the stress energy gathered since the last one.
#[derive(Debug)]
pub struct VtkFrames {
    every: u64,
    /// Normal stress energy `m_eff v_n^2 / 2` of the contacts begun since the last frame, by
    /// bead id (J).
    stress_j: Vec<f64>,
    /// Scratch: the same in slot order.
    stress_slot_j: Vec<f64>,
    labels: Vec<i64>,
    chamber_written: bool,
}

impl VtkFrames {
    /// Frames every `every` steps (0: none) of a bed of `n` beads.
    pub fn new(every: u64, n: usize) -> Self {
        let n = if every > 0 { n } else { 0 };
        Self {
            every,
            stress_j: vec![0.0; n],
            stress_slot_j: vec![0.0; n],
            labels: vec![0; n],
            chamber_written: false,
        }
    }

    /// True when frames are written (the contact log must then be on every step).
    pub fn enabled(&self) -> bool {
        self.every > 0
    }

    /// Adds this step's contact onsets to the beads' stress energies.
    pub fn record_onsets(&mut self, sim: &MillSim) {
        if !self.enabled() {
            return;
        }
        for o in &sim.log.onsets {
            let e = 0.5 * o.m_eff * o.vn * o.vn;
            for &slot in &o.beads {
                if slot != NO_BEAD {
                    self.stress_j[sim.ids[slot as usize] as usize] += e;
                }
            }
        }
    }

    /// Writes the frame of step `step` when it is due.
    pub fn write_if_due(&mut self, sim: &MillSim, step: u64, dir: &AtomicDir) -> Result<()> {
        if !self.enabled() || !step.is_multiple_of(self.every) {
            return Ok(());
        }
        let folder = dir.path(VTK_DIR);
        std::fs::create_dir_all(&folder).map_err(|e| Error::io(&folder, e))?;
        let p = &sim.particles;
        for (slot, &id) in sim.ids.iter().enumerate() {
            self.stress_slot_j[slot] = self.stress_j[id as usize];
            self.labels[slot] = i64::from(id);
        }
        let beads = vtp::particles(
            &p.pos,
            &[
                ("id", Values::Label(&self.labels)),
                ("radius_m", Values::Scalar(&p.radius)),
                ("velocity_m_s", Values::Vector(&p.vel)),
                ("angular_velocity_rad_s", Values::Vector(&p.omega)),
                ("force_n", Values::Vector(&p.force)),
                (
                    "stress_energy_since_last_frame_j",
                    Values::Scalar(&self.stress_slot_j),
                ),
            ],
        );
        dir.write(&format!("{VTK_DIR}/beads_{step:08}.vtp"), &beads)?;
        self.stress_j.iter_mut().for_each(|e| *e = 0.0);
        for body in &super::sim::bodies(sim).bodies {
            let moving = body.omega_z != 0.0 || body.angle != 0.0;
            let name = match body.kind {
                ContactKind::Stirrer => format!("stirrer_{step:08}.vtp"),
                _ if moving => format!("chamber_{step:08}.vtp"),
                _ if self.chamber_written => continue,
                _ => "chamber.vtp".to_string(),
            };
            dir.write(&format!("{VTK_DIR}/{name}"), &body_mesh(body))?;
            self.chamber_written |= body.kind != ContactKind::Stirrer && !moving;
        }
        Ok(())
    }

    /// Writes `vtk/mill.pvd` over the frames now in the folder (the time of a frame is its step
    /// times `dt_s`; the static chamber is listed at every time).
    pub fn write_index(&self, dir: &AtomicDir, dt_s: f64) -> Result<()> {
        if !self.enabled() {
            return Ok(());
        }
        let folder = dir.path(VTK_DIR);
        let mut steps: Vec<u64> = std::fs::read_dir(&folder)
            .map_err(|e| Error::io(&folder, e))?
            .filter_map(|e| e.ok())
            .filter_map(|e| {
                let name = e.file_name().into_string().ok()?;
                name.strip_prefix("beads_")?
                    .strip_suffix(".vtp")?
                    .parse()
                    .ok()
            })
            .collect();
        steps.sort_unstable();
        let mut entries = Vec::new();
        for s in steps {
            let time_s = s as f64 * dt_s;
            let mut part = 0;
            for file in [
                format!("beads_{s:08}.vtp"),
                format!("stirrer_{s:08}.vtp"),
                format!("chamber_{s:08}.vtp"),
                "chamber.vtp".to_string(),
            ] {
                if folder.join(&file).is_file() {
                    entries.push(PvdEntry { time_s, part, file });
                    part += 1;
                }
            }
        }
        dir.write(
            &format!("{VTK_DIR}/{PVD_FILE}"),
            vtp::pvd(&entries).as_bytes(),
        )
    }
}

/// The `.vtp` of a mesh body at its present angle (each triangle's corners as its own points).
fn body_mesh(body: &super::super::dem::mesh_walls::Body) -> Vec<u8> {
    let rot = Rotation3::from_axis_angle(&Vector3::z_axis(), body.angle);
    let mut pts = Vec::with_capacity(3 * body.grid.n_triangles);
    for r in &body.grid.regions {
        for t in &r.triangles {
            pts.extend(t.iter().map(|v| rot * v));
        }
    }
    let tris: Vec<[u32; 3]> = (0..pts.len() as u32 / 3)
        .map(|k| [3 * k, 3 * k + 1, 3 * k + 2])
        .collect();
    vtp::polydata(&pts, Cells::Triangles(&tris), &[], &[])
}
