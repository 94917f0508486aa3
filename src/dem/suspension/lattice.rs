//! The suspension's flow on a D3Q19 lattice Boltzmann grid: regularised BGK collision with a
//! Smagorinsky eddy viscosity (large-eddy simulation of the disc stirrer's turbulent flow), Guo
//! forcing for the beads' reaction, and walls of any [`FlowShape`] where they are, not on the
//! staircase of cells: a cell is solid when its centre is, and each link from a fluid cell into
//! a solid one carries the wall's fraction `q` along it, found by bisection of the shape. The walls
//! at rest, and the moving ones of a resolved flow (molecular relaxation time from
//! [`INTERPOLATED_MOVING_TAU`]), by interpolated bounce-back (Bouzidi, Firdaouss & Lallemand 2001)
//! with Ladd's moving-wall term; the moving walls of an under-resolved flow (relaxation time near
//! 1/2, the eddy viscosity doing the work) by non-equilibrium extrapolation (Guo, Zheng & Shi
//! 2002), where the interpolated scheme feeds energy into the flow. The stirrer's walls move
//! tangentially (an axisymmetric stirrer turning about z: no cell is ever covered or
//! uncovered). Force and torque on each wall by momentum exchange. Lattice units inside (spacing,
//! step and reference density 1); every public quantity is in SI units.
//!
//! The populations are stored direction by direction (19 arrays of one value per cell),
//! post-collision; one step ([`super::stream`]) pulls each cell's 19 incoming populations,
//! completes those that come from a wall, and collides. Cells are processed in chunks on the
//! rayon pool; the sums of a step (torques, dissipation) are added in chunk order, so the numbers
//! do not depend on the thread count.

use super::collision::LatticePowerLaw;
use super::shape::{FlowShape, Wall};
use super::stream::{step_chunk, ChunkFields, StepInputs};
use super::wall_model::{Patch, WallModel};
use crate::dem::rheology::PowerLaw;
use crate::drag::lattice::{C, Q, W};
use crate::error::{Error, Result};
use crate::par::SyncPtr;
use nalgebra::Vector3;
use rayon::prelude::*;

type V3 = Vector3<f64>;

/// Molecular relaxation time from which the moving walls are interpolated bounce-back walls too
/// (below it, non-equilibrium extrapolation): at relaxation times near 1/2 the interpolation on a
/// moving wall feeds energy into the flow (the default mill's suspension alone reached 1.5x the
/// tip speed and rising), the extrapolation stays below the tip.
pub const INTERPOLATED_MOVING_TAU: f64 = 0.55;

/// Smagorinsky constant of a mill's suspension flow (-): of 0.1, 0.17 and 0.25 the one whose
/// enclosed-disc torque at Re 3e4 is closest to Daily & Nece's (23x, 27x and 145x too high:
/// the weaker eddy viscosity lets grid-scale noise carry momentum to the walls).
pub const DEFAULT_SMAGORINSKY: f64 = 0.25;

/// Default stirrer tip speed in lattice units (cells per lattice step, -): Mach number 0.14.
pub const DEFAULT_TIP_SPEED: f64 = 0.08;

/// Marks a neighbour that is not a fluid cell.
pub(super) const SOLID: u32 = u32::MAX;

/// Cells per rayon task.
const CHUNK: usize = 256;

/// A wall link of a fluid cell: the population of direction `i` streams into the cell from a wall.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub(super) struct Link {
    /// Direction of the incoming population.
    pub(super) i: u8,
    /// The wall it comes from.
    pub(super) wall: Wall,
    /// Distance from the cell centre to the wall along `-c_i`, in units of `|c_i|` (0, 1].
    pub(super) q: f64,
    /// The fluid cell at `x + c_i` (`SOLID` if none).
    pub(super) far: u32,
    /// The wall point relative to the z axis (lattice units).
    pub(super) rx: f64,
    /// The wall point relative to the z axis (lattice units).
    pub(super) ry: f64,
}

/// The sums of one lattice step (SI units).
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct StepSums {
    /// Force of the fluid on the chamber and on the stirrer (N).
    pub force_n: [[f64; 3]; 2],
    /// Torque about z of the fluid on the chamber and on the stirrer (N m).
    pub torque_z_nm: [f64; 2],
    /// The part of `torque_z_nm` that the wall links carry (N m): all of it with no-slip walls;
    /// with the wall model the rest is the modelled wall stress.
    #[serde(default)]
    pub link_torque_z_nm: [f64; 2],
    /// Power of the walls' forces on the fluid at the velocities they act with (W): the wall
    /// model's stress at the wall's velocity, each link's momentum at the velocity it reflects
    /// with (the wall's with no slip; with the wall model the fluid's own tangential velocity,
    /// so a link's torque does work on the stirrer that the fluid does not receive).
    #[serde(default)]
    pub walls_work_w: f64,
    /// The part of `dissipation_w` in the wall model's unresolved layers, `tau_w A |u_t|` (W).
    #[serde(default)]
    pub layer_dissipation_w: f64,
    /// Viscous dissipation, molecular and eddy (W).
    pub dissipation_w: f64,
    /// Power of the body force density on the fluid, `sum F . u dV` (W).
    pub body_force_power_w: f64,
    /// Kinetic energy of the fluid (J).
    pub kinetic_energy_j: f64,
    /// Largest fluid speed (m/s).
    pub max_speed_m_s: f64,
}

impl StepSums {
    fn add(mut self, o: &StepSums) -> StepSums {
        for w in 0..2 {
            for a in 0..3 {
                self.force_n[w][a] += o.force_n[w][a];
            }
            self.torque_z_nm[w] += o.torque_z_nm[w];
            self.link_torque_z_nm[w] += o.link_torque_z_nm[w];
        }
        self.walls_work_w += o.walls_work_w;
        self.layer_dissipation_w += o.layer_dissipation_w;
        self.dissipation_w += o.dissipation_w;
        self.body_force_power_w += o.body_force_power_w;
        self.kinetic_energy_j += o.kinetic_energy_j;
        self.max_speed_m_s = self.max_speed_m_s.max(o.max_speed_m_s);
        self
    }
}

/// The lattice: geometry, populations and the cell fields the coupling reads and writes.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FlowLattice {
    /// Cells along x, y, z.
    pub n: [usize; 3],
    /// Cell size (m).
    pub dx_m: f64,
    /// Time step (s).
    pub dt_s: f64,
    /// Centre of cell (0, 0, 0) (m).
    pub origin_m: V3,
    /// Fluid density (kg/m3).
    pub density_kg_m3: f64,
    /// Kinematic viscosity (m2/s).
    pub viscosity_m2_s: f64,
    /// Smagorinsky constant (-), 0 = no eddy viscosity.
    pub smagorinsky: f64,
    /// Shear-thinning power law above the low-shear viscosity `viscosity_m2_s` (`None`:
    /// Newtonian); set with [`Self::set_power_law`].
    #[serde(default)]
    power_law: Option<PowerLaw>,
    tau0: f64,
    is_fluid: Vec<bool>,
    src: Vec<u32>,
    link_start: Vec<u32>,
    links: Vec<Link>,
    /// Post-collision populations, direction by direction: `f[i * cells + k]`.
    f: Vec<f64>,
    #[serde(skip)]
    f_next: Vec<f64>,
    /// Density and velocity of each cell after the last step (lattice units).
    #[serde(default)]
    moments: Vec<[f64; 4]>,
    #[serde(skip)]
    moments_next: Vec<[f64; 4]>,
    /// The sums of each chunk of cells in a step (scratch).
    #[serde(skip)]
    parts: Vec<StepSums>,
    /// Force density on the fluid per cell (N/m3), set by the coupling before a step.
    pub force_n_m3: Vec<[f64; 3]>,
    /// Fluid velocity per cell after the last step (m/s; zero in solid cells).
    pub velocity_m_s: Vec<[f64; 3]>,
    /// Pressure deviation per cell after the last step (Pa; zero in solid cells).
    pub pressure_pa: Vec<f64>,
    /// Strain rate `sqrt(2 S:S)` per cell after the last step (1/s), kept for a power-law
    /// suspension only (zero in solid cells, and everywhere when Newtonian).
    #[serde(default)]
    pub shear_rate_1_s: Vec<f64>,
    /// How the walls act on the flow (no slip unless set with [`Self::set_wall_model`]).
    #[serde(default)]
    wall_model: WallModel,
    /// The wall patches of each cell, `patches[patch_start[k]..patch_start[k + 1]]`: derived
    /// from the links, made again after a checkpoint is read.
    #[serde(skip)]
    patch_start: Vec<u32>,
    #[serde(skip)]
    patches: Vec<Patch>,
    /// Per cell, true when a bulk cell (fluid, no link, every upstream neighbour at its plain
    /// offset): derived from the links, made when first needed.
    #[serde(skip)]
    bulk: Vec<bool>,
    /// Steps taken.
    pub steps: u64,
}

/// The wall patches of each cell (one per wall body its links reach), from its links.
fn patches_of(link_start: &[u32], links: &[Link]) -> (Vec<u32>, Vec<Patch>) {
    let mut start = Vec::with_capacity(link_start.len());
    let mut patches = Vec::new();
    for k in 0..link_start.len().saturating_sub(1) {
        start.push(patches.len() as u32);
        let ls = &links[link_start[k] as usize..link_start[k + 1] as usize];
        for wall in [Wall::Chamber, Wall::Stirrer] {
            let mine: Vec<(usize, f64, f64, f64)> = ls
                .iter()
                .filter(|l| l.wall == wall)
                .map(|l| (l.i as usize, l.q, l.rx, l.ry))
                .collect();
            if !mine.is_empty() {
                patches.push(Patch::of_links(wall, &mine));
            }
        }
    }
    start.push(patches.len() as u32);
    (start, patches)
}

impl FlowLattice {
    /// A lattice of cells of size `dx_m` filling the box `[lo, hi]` (m), periodic along the axes
    /// marked in `periodic`, with the walls of `shape` (a cell is fluid when its centre is), a
    /// fluid of density `density_kg_m3` and kinematic viscosity `viscosity_m2_s`, time step
    /// `dt_s` and Smagorinsky constant `smagorinsky`. Errors name the quantity that is out of the
    /// lattice's range (relaxation time, size).
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        shape: &dyn FlowShape,
        lo: V3,
        hi: V3,
        periodic: [bool; 3],
        dx_m: f64,
        dt_s: f64,
        density_kg_m3: f64,
        viscosity_m2_s: f64,
        smagorinsky: f64,
    ) -> Result<Self> {
        if !(dx_m > 0.0 && dt_s > 0.0 && density_kg_m3 > 0.0 && viscosity_m2_s > 0.0) {
            return Err(Error::input(format!(
                "fluid lattice: cell {dx_m} m, step {dt_s} s, density {density_kg_m3} kg/m3, \
                 viscosity {viscosity_m2_s} m2/s must all be positive"
            )));
        }
        let ext = hi - lo;
        let n = [0, 1, 2].map(|a| ((ext[a] / dx_m).round() as usize).max(1));
        let cells = n[0] * n[1] * n[2];
        if cells > 50_000_000 {
            return Err(Error::input(format!(
                "fluid lattice: {}x{}x{} = {cells} cells of {dx_m} m is too many; use larger cells",
                n[0], n[1], n[2]
            )));
        }
        let tau0 = 0.5 + 3.0 * viscosity_m2_s * dt_s / (dx_m * dx_m);
        let origin = lo + V3::repeat(0.5 * dx_m);
        let centre = |k: usize| {
            let (x, y, z) = (k % n[0], (k / n[0]) % n[1], k / (n[0] * n[1]));
            origin + dx_m * V3::new(x as f64, y as f64, z as f64)
        };
        let inside_box = |x: &V3| (0..3).all(|a| periodic[a] || (x[a] >= lo[a] && x[a] <= hi[a]));
        let solid = |x: &V3| !inside_box(x) || shape.wall_at(x).is_some();
        let is_fluid: Vec<bool> = (0..cells)
            .into_par_iter()
            .map(|k| !solid(&centre(k)))
            .collect();
        let neighbour = |k: usize, c: [i32; 3]| -> Option<usize> {
            let mut ijk = [k % n[0], (k / n[0]) % n[1], k / (n[0] * n[1])];
            for a in 0..3 {
                let v = ijk[a] as i64 + c[a] as i64;
                let m = n[a] as i64;
                let v = if periodic[a] {
                    v.rem_euclid(m)
                } else if v < 0 || v >= m {
                    return None;
                } else {
                    v
                };
                ijk[a] = v as usize;
            }
            Some(ijk[0] + n[0] * (ijk[1] + n[1] * ijk[2]))
        };
        let mut src = vec![SOLID; cells * Q];
        let mut link_start = Vec::with_capacity(cells + 1);
        let mut links = Vec::new();
        for k in 0..cells {
            link_start.push(links.len() as u32);
            if !is_fluid[k] {
                continue;
            }
            let x = centre(k);
            for i in 0..Q {
                let back = [-C[i][0], -C[i][1], -C[i][2]];
                match neighbour(k, back).filter(|&s| is_fluid[s]) {
                    Some(s) => src[k * Q + i] = s as u32,
                    None if i == 0 => {}
                    None => {
                        let d = -V3::new(C[i][0] as f64, C[i][1] as f64, C[i][2] as f64) * dx_m;
                        let wall = shape.wall_at(&(x + d)).unwrap_or(Wall::Chamber);
                        let q = {
                            let (mut a, mut b) = (0.0_f64, 1.0_f64);
                            for _ in 0..48 {
                                let m = 0.5 * (a + b);
                                if solid(&(x + m * d)) {
                                    b = m;
                                } else {
                                    a = m;
                                }
                            }
                            b.max(1e-6)
                        };
                        let xw = x + q * d;
                        let far = neighbour(k, C[i])
                            .filter(|&s| is_fluid[s])
                            .map_or(SOLID, |s| s as u32);
                        links.push(Link {
                            i: i as u8,
                            wall,
                            q,
                            far,
                            rx: xw.x / dx_m,
                            ry: xw.y / dx_m,
                        });
                    }
                }
            }
        }
        link_start.push(links.len() as u32);
        let (patch_start, patches) = patches_of(&link_start, &links);
        let mut f = vec![0.0; cells * Q];
        for k in (0..cells).filter(|&k| is_fluid[k]) {
            for (i, w) in W.iter().enumerate() {
                f[i * cells + k] = *w;
            }
        }
        Ok(Self {
            n,
            dx_m,
            dt_s,
            origin_m: origin,
            density_kg_m3,
            viscosity_m2_s,
            smagorinsky,
            power_law: None,
            tau0,
            is_fluid,
            src,
            link_start,
            links,
            f_next: f.clone(),
            moments: vec![[1.0, 0.0, 0.0, 0.0]; cells],
            moments_next: Vec::new(),
            parts: Vec::new(),
            f,
            force_n_m3: vec![[0.0; 3]; cells],
            velocity_m_s: vec![[0.0; 3]; cells],
            pressure_pa: vec![0.0; cells],
            shear_rate_1_s: vec![0.0; cells],
            wall_model: WallModel::NoSlip,
            patch_start,
            patches,
            bulk: Vec::new(),
            steps: 0,
        })
    }

    /// Sets how the walls act on the flow ([`WallModel`]).
    pub fn set_wall_model(&mut self, model: WallModel) {
        self.wall_model = model;
    }

    /// How the walls act on the flow.
    pub fn wall_model(&self) -> WallModel {
        self.wall_model
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.is_fluid.len()
    }

    /// Number of fluid cells.
    pub fn fluid_cells(&self) -> usize {
        self.is_fluid.iter().filter(|&&b| b).count()
    }

    /// True when cell `k` is fluid.
    #[inline]
    pub fn is_fluid(&self, k: usize) -> bool {
        self.is_fluid[k]
    }

    /// Calls `f` with every fluid cell among the 27 around cell `k` (itself included).
    pub fn for_fluid_around(&self, k: usize, mut f: impl FnMut(usize)) {
        let n = self.n;
        let ijk = [k % n[0], (k / n[0]) % n[1], k / (n[0] * n[1])];
        for dz in -1i64..=1 {
            for dy in -1i64..=1 {
                for dx in -1i64..=1 {
                    let c = [ijk[0] as i64 + dx, ijk[1] as i64 + dy, ijk[2] as i64 + dz];
                    if (0..3).any(|a| c[a] < 0 || c[a] >= n[a] as i64) {
                        continue;
                    }
                    let m = c[0] as usize + n[0] * (c[1] as usize + n[1] * c[2] as usize);
                    if self.is_fluid[m] {
                        f(m);
                    }
                }
            }
        }
    }

    /// Molecular relaxation time (lattice units, > 1/2), at the low-shear viscosity.
    pub fn tau(&self) -> f64 {
        self.tau0
    }

    /// Makes the fluid a shear-thinning power law `min(mu0, K gamma^(n - 1))` above its
    /// low-shear viscosity `mu0 = density viscosity_m2_s` (`None`: Newtonian). Each cell relaxes
    /// at the viscosity of its own strain rate, found with the eddy viscosity's from the cell's
    /// non-equilibrium stress. Errors name the law's field (`fluid.power_law`).
    pub fn set_power_law(&mut self, power_law: Option<PowerLaw>) -> Result<()> {
        if let Some(p) = &power_law {
            p.check("fluid.power_law")?;
        }
        self.power_law = power_law;
        Ok(())
    }

    /// The power law of the fluid, if any.
    pub fn power_law(&self) -> Option<PowerLaw> {
        self.power_law
    }

    /// The power law in lattice units: `nu = k gamma^(n - 1)` for strain rates above `gamma_c`
    /// (per step), below which the fluid relaxes at `tau0`.
    fn lattice_power_law(&self) -> Option<LatticePowerLaw> {
        let p = self.power_law?;
        let (dx, dt, rho) = (self.dx_m, self.dt_s, self.density_kg_m3);
        let n = p.flow_index;
        Some(LatticePowerLaw {
            k: p.consistency_pa_s_n / rho * dt.powf(2.0 - n) / (dx * dx),
            n,
            gamma_c: p.crossover_shear_rate_1_s(rho * self.viscosity_m2_s) * dt,
        })
    }

    /// Centre of cell `k` (m).
    pub fn centre(&self, k: usize) -> V3 {
        let n = self.n;
        let (x, y, z) = (k % n[0], (k / n[0]) % n[1], k / (n[0] * n[1]));
        self.origin_m + self.dx_m * V3::new(x as f64, y as f64, z as f64)
    }

    /// Per direction, the offset `k - src` of a bulk cell's upstream neighbour (as
    /// [`StepInputs::offset`]).
    fn offsets(&self) -> [usize; Q] {
        let n = self.n;
        std::array::from_fn(|i| {
            let c = C[i].map(|x| x as isize);
            (c[0] + n[0] as isize * (c[1] + n[1] as isize * c[2])) as usize
        })
    }

    /// The bulk cells: fluid, without links, each upstream neighbour at its plain offset.
    fn bulk_cells(&self) -> Vec<bool> {
        let off = self.offsets();
        (0..self.cells())
            .map(|k| {
                self.is_fluid[k]
                    && self.link_start[k] == self.link_start[k + 1]
                    && (1..Q).all(|i| self.src[k * Q + i] as usize == k.wrapping_sub(off[i]))
            })
            .collect()
    }

    /// Advances one step with the stirrer turning at `omega_rad_s` about +z; returns the step's
    /// wall forces, torques, dissipation and kinetic energy.
    pub fn step(&mut self, omega_rad_s: f64) -> StepSums {
        let cells = self.cells();
        if self.f_next.len() != self.f.len() {
            self.f_next = vec![0.0; self.f.len()];
        }
        if self.patch_start.len() != self.link_start.len() {
            (self.patch_start, self.patches) = patches_of(&self.link_start, &self.links);
        }
        if self.bulk.len() != cells {
            self.bulk = self.bulk_cells();
        }
        let modelled = self.wall_model == WallModel::WernerWengle;
        let nu_lat = (self.tau0 - 0.5) / 3.0;
        if modelled && self.patches.first().is_some_and(|p| p.law_nu != nu_lat) {
            self.patches
                .iter_mut()
                .for_each(|p| p.set_viscosity(nu_lat));
        }
        if self.shear_rate_1_s.len() != cells {
            self.shear_rate_1_s = vec![0.0; cells];
        }
        if self.moments.len() != cells {
            self.moments = vec![[1.0, 0.0, 0.0, 0.0]; cells];
        }
        let dx = self.dx_m;
        let dt = self.dt_s;
        let rho = self.density_kg_m3;
        let u_unit = dx / dt;
        let law = self.lattice_power_law();
        let inp = StepInputs {
            f: &self.f,
            cells,
            src: &self.src,
            link_start: &self.link_start,
            links: &self.links,
            is_fluid: &self.is_fluid,
            bulk: &self.bulk,
            offset: self.offsets(),
            force_n_m3: &self.force_n_m3,
            force_scale: dt * dt / (rho * dx),
            moments: &self.moments,
            patch_start: &self.patch_start,
            patches: &self.patches,
            modelled,
            extrapolate: self.tau0 < INTERPOLATED_MOVING_TAU,
            omega: omega_rad_s * dt,
            tau0: self.tau0,
            cs2: self.smagorinsky * self.smagorinsky,
            k12: 12.0 * (self.smagorinsky * self.smagorinsky),
            law,
            dt_s: dt,
            u_unit,
            // c_s^2 = 1/3
            p_unit: rho * u_unit * u_unit / 3.0,
            f_next: SyncPtr(self.f_next.as_mut_ptr()),
        };
        let mut next = std::mem::take(&mut self.moments_next);
        next.resize(cells, [1.0, 0.0, 0.0, 0.0]);
        let mut parts = std::mem::take(&mut self.parts);
        let f_unit = rho * dx.powi(4) / (dt * dt);
        let power_unit = rho * dx.powi(5) / dt.powi(3);
        self.velocity_m_s
            .par_chunks_mut(CHUNK)
            .zip(self.pressure_pa.par_chunks_mut(CHUNK))
            .zip(next.par_chunks_mut(CHUNK))
            .zip(self.shear_rate_1_s.par_chunks_mut(CHUNK))
            .enumerate()
            .map(|(c, (((vel, pres), mom), shear))| {
                let fields = ChunkFields {
                    vel,
                    pres,
                    mom,
                    shear: law.is_some().then_some(shear),
                };
                let (mut s, umax2) = step_chunk(&inp, c, CHUNK, fields);
                for w in 0..2 {
                    for a in 0..3 {
                        s.force_n[w][a] *= f_unit;
                    }
                    s.torque_z_nm[w] *= f_unit * dx;
                    s.link_torque_z_nm[w] *= f_unit * dx;
                }
                s.walls_work_w *= power_unit;
                s.layer_dissipation_w *= power_unit;
                s.dissipation_w *= power_unit;
                s.body_force_power_w *= power_unit;
                s.kinetic_energy_j *= rho * dx.powi(5) / (dt * dt);
                s.max_speed_m_s = umax2.sqrt() * u_unit;
                s
            })
            .collect_into_vec(&mut parts);
        std::mem::swap(&mut self.f, &mut self.f_next);
        self.moments_next = std::mem::replace(&mut self.moments, next);
        self.steps += 1;
        let sums = parts.iter().fold(StepSums::default(), |a, b| a.add(b));
        self.parts = parts;
        sums
    }
}
