//! Two-way coupling of the beads with the lattice flow (unresolved: cells comparable to a bead).
//! Each step every bead feels, at its centre, the flow interpolated trilinearly from the fluid
//! cells around it: Di Felice (1994) drag with the local solid fraction, the force `-V grad p` of
//! the flow's pressure gradient, buoyancy `-rho_f V g` (the lattice carries no hydrostatic
//! pressure) and rotational Stokes drag. The reaction of drag and pressure-gradient force goes back
//! to the same cells with the same weights (momentum is conserved to round-off), averaged over the
//! bead steps of one lattice step. The solid fraction is the beads' volume spread trilinearly on
//! the cells and averaged over the 27 cells around each (a kernel about two beads wide).

use super::lattice::{FlowLattice, StepSums};
use super::shape::FlowShape;
use crate::dem::particles::Particles;
use crate::dem::rheology::{PowerLaw, Viscosity};
use crate::error::Result;
use nalgebra::Vector3;
use rayon::prelude::*;
use std::f64::consts::PI;

type V3 = Vector3<f64>;

/// Beads per rayon task.
const CHUNK: usize = 256;

/// Largest solid fraction the drag law sees (-): about random close packing.
pub const MAX_SOLID_FRACTION: f64 = 0.64;

/// `to = (from + from shifted back by one stride) + from shifted ahead by one stride`, within
/// each block of `block` values (a row or a plane: the shifts stop at its faces), in one sweep.
fn box_pass(block: usize, stride: usize, from: &[f64], to: &mut [f64]) {
    for (f, t) in from.chunks(block).zip(to.chunks_mut(block)) {
        let len = f.len();
        let edge = |i: usize| {
            let mut v = f[i];
            if i >= stride {
                v += f[i - stride];
            }
            if i + stride < len {
                v += f[i + stride];
            }
            v
        };
        if len <= 2 * stride {
            for (i, ti) in t.iter_mut().enumerate() {
                *ti = edge(i);
            }
            continue;
        }
        for i in (0..stride).chain(len - stride..len) {
            t[i] = edge(i);
        }
        let mid = len - 2 * stride;
        for (((ti, &c), &b), &a) in t[stride..len - stride]
            .iter_mut()
            .zip(&f[stride..len - stride])
            .zip(&f[..mid])
            .zip(&f[2 * stride..])
        {
            *ti = (c + b) + a;
        }
    }
}

/// Sums of `m`-component values over the 27 cells around each cell (itself included, clipped
/// at the lattice's faces): three passes of three cells, along x, y and z, each adding whole
/// rows or planes shifted by one cell, every value as `(v + v_before) + v_after`. `src` and `dst`
/// hold `m` values per cell; `tmp` is scratch of the same length. The x and y passes run plane
/// by plane, the z pass output plane by output plane, on the rayon pool.
fn box_sum(n: [usize; 3], m: usize, src: &[f64], dst: &mut [f64], tmp: &mut [f64]) {
    let row = m * n[0];
    let plane = row * n[1];
    src.par_chunks(plane)
        .zip(dst.par_chunks_mut(plane))
        .zip(tmp.par_chunks_mut(plane))
        .for_each(|((s, d), t)| {
            box_pass(row, m, s, d);
            box_pass(plane, row, d, t);
        });
    let t = &*tmp;
    let planes = n[2];
    dst.par_chunks_mut(plane).enumerate().for_each(|(z, d)| {
        let here = &t[z * plane..(z + 1) * plane];
        let below = (z > 0).then(|| &t[(z - 1) * plane..z * plane]);
        let above = (z + 1 < planes).then(|| &t[(z + 1) * plane..(z + 2) * plane]);
        match (below, above) {
            (Some(b), Some(a)) => {
                for (((di, &c), &bi), &ai) in d.iter_mut().zip(here).zip(b).zip(a) {
                    *di = (c + bi) + ai;
                }
            }
            (Some(o), None) | (None, Some(o)) => {
                for ((di, &c), &oi) in d.iter_mut().zip(here).zip(o) {
                    *di = c + oi;
                }
            }
            (None, None) => d.copy_from_slice(here),
        }
    });
}

/// The number of fluid cells among the 27 around each cell of `lat` (itself included).
fn fluid_counts(lat: &FlowLattice) -> Vec<f64> {
    let mask: Vec<f64> = (0..lat.cells())
        .map(|k| lat.is_fluid(k) as u8 as f64)
        .collect();
    let mut counts = vec![0.0; mask.len()];
    let mut tmp = vec![0.0; mask.len()];
    box_sum(lat.n, 1, &mask, &mut counts, &mut tmp);
    counts
}

/// Di Felice's drag force on a sphere of diameter `d` (m) in a fluid of density `rho` (kg/m3)
/// and viscosity `mu` (Pa s) at voidage `eps` (-) with relative velocity `du = u_fluid - v` (m/s):
/// `1/2 C_D rho pi d^2/4 |du| du eps^(2 - chi)`, `C_D = (0.63 + 4.8/sqrt(Re))^2`, `Re = rho eps |du|
/// d / mu`, `chi = 3.7 - 0.65 exp(-(1.5 - log10 Re)^2 / 2)` (N). Linear in `du` below Re 1e-8
/// (the Stokes-like limit of the same formula).
pub fn di_felice(d: f64, rho: f64, mu: f64, eps: f64, du: &V3) -> V3 {
    di_felice_coefficient(d, rho, mu, eps, du.norm()) * du
}

/// The coefficient `beta` (N s/m) of Di Felice's drag `beta du` ([`di_felice`]) at the slip
/// speed `speed` (m/s).
pub fn di_felice_coefficient(d: f64, rho: f64, mu: f64, eps: f64, speed: f64) -> f64 {
    let re = (rho * eps * speed * d / mu).max(1e-8);
    // C_D Re = (0.63 sqrt(Re) + 4.8)^2: finite in the creeping-flow limit.
    let cd_re = (0.63 * re.sqrt() + 4.8).powi(2);
    let chi = 3.7 - 0.65 * (-(1.5 - re.log10()).powi(2) / 2.0).exp();
    // 1/2 C_D rho A |du| du = 1/2 (C_D Re) mu A du / (eps d).
    0.5 * cd_re * mu * (PI * d * d / 4.0) / (eps * d) * eps.powf(2.0 - chi)
}

/// The flow at one bead as of the last lattice step, and what the bead gave back since.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct BeadExchange {
    /// First corner cell of the trilinear stencil.
    base: [usize; 3],
    /// The stencil's 8 corner cells (lattice indices; corner `c` has bits x, y, z).
    cells: [u32; 8],
    /// Weights of the 8 corners (0 for solid cells; all 0 outside the fluid).
    weights: [f64; 8],
    /// Fluid velocity at the bead (m/s).
    u: V3,
    /// Voidage at the bead (-).
    eps: f64,
    /// Pressure-gradient force `-V grad p` on the bead (N).
    f_pressure: V3,
    /// Drag coefficient `beta` (N s/m) of the translational drag `beta (u - v)`: Di Felice's at
    /// the slip of the lattice step.
    #[serde(default)]
    beta_n_s_m: f64,
    /// Coefficient (N m s) of the rotational drag `-c omega`: `8 pi mu r^3` at the spin of the
    /// lattice step.
    #[serde(default)]
    spin_drag_n_m_s: f64,
    /// Sum over the bead steps since the last lattice step of the bead's force on the fluid (N).
    reaction: V3,
    /// Sum of the exchange's dissipation `(F_drag + F_p) . (u - v)` (W).
    dissipation_w: f64,
    /// Sum of the power the bead gives the fluid, `-(F_drag + F_p) . u` (W).
    to_fluid_w: f64,
}

/// The lattice flow of a wet mill with its coupling to the beads.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct LatticeSuspension {
    /// The flow.
    pub lattice: FlowLattice,
    /// Dynamic viscosity (Pa s): of a Newtonian suspension, or the low-shear plateau of a
    /// power-law one ([`Self::set_power_law`]).
    pub viscosity_pa_s: f64,
    /// Bead steps per lattice step.
    pub substeps: u32,
    /// Bead steps since the last lattice step.
    count: u32,
    /// Solid fraction per cell (-).
    pub solid_fraction: Vec<f64>,
    /// The beads' reaction (three values) and volume (the fourth) on the cells before they are
    /// spread (scratch).
    #[serde(skip)]
    deposit: Vec<[f64; 4]>,
    /// Their sums over the 27 cells around each cell (scratch).
    #[serde(skip)]
    spread: Vec<[f64; 4]>,
    /// Per cell: one over the fluid cells among the 27 around it (made when first needed).
    #[serde(skip)]
    inv_fluid_around: Vec<f64>,
    /// Scratch of the box sums, four values per cell.
    #[serde(skip)]
    box_tmp: Vec<f64>,
    exchange: Vec<BeadExchange>,
    /// The sums of the last lattice step.
    pub last: StepSums,
    /// Energy dissipated by the bead-fluid exchange since the start (J).
    pub exchange_dissipated_j: f64,
    /// Energy dissipated in the flow (molecular and eddy viscosity) since the start (J).
    pub viscous_dissipated_j: f64,
    /// Work of the fluid on the stirrer's walls since the start (J; negative when the stirrer
    /// drives the fluid).
    pub stirrer_work_j: f64,
    /// Work of the walls' forces on the fluid since the start, at the velocities they act with
    /// (J; [`StepSums::walls_work_w`]).
    #[serde(default)]
    pub walls_work_j: f64,
    /// Work of the beads on the fluid since the start, at the beads' positions (J).
    pub beads_to_fluid_j: f64,
    /// Work of the beads' reaction on the fluid since the start, at the cells (J).
    pub body_force_work_j: f64,
    /// Seconds spent: bead forces, lattice steps, spreading the beads' reaction and volume on
    /// the cells and reading the flow.
    #[serde(default)]
    pub timing_s: [f64; 3],
}

impl LatticeSuspension {
    /// The flow in `shape` on cells of `dx_m` in the box `[lo, hi]` (m), stepped every `substeps`
    /// bead steps of `dt_bead_s`, for a fluid of density `density_kg_m3` and viscosity
    /// `viscosity_pa_s`, with Smagorinsky constant `smagorinsky`.
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        shape: &dyn FlowShape,
        lo: V3,
        hi: V3,
        dx_m: f64,
        dt_bead_s: f64,
        substeps: u32,
        density_kg_m3: f64,
        viscosity_pa_s: f64,
        smagorinsky: f64,
    ) -> Result<Self> {
        let substeps = substeps.max(1);
        let lattice = FlowLattice::new(
            shape,
            lo,
            hi,
            [false; 3],
            dx_m,
            dt_bead_s * substeps as f64,
            density_kg_m3,
            viscosity_pa_s / density_kg_m3,
            smagorinsky,
        )?;
        let n = lattice.cells();
        Ok(Self {
            lattice,
            viscosity_pa_s,
            substeps,
            count: 0,
            solid_fraction: vec![0.0; n],
            deposit: Vec::new(),
            spread: Vec::new(),
            inv_fluid_around: Vec::new(),
            box_tmp: Vec::new(),
            exchange: Vec::new(),
            last: StepSums::default(),
            exchange_dissipated_j: 0.0,
            viscous_dissipated_j: 0.0,
            stirrer_work_j: 0.0,
            walls_work_j: 0.0,
            beads_to_fluid_j: 0.0,
            body_force_work_j: 0.0,
            timing_s: [0.0; 3],
        })
    }

    /// First corner cell, the 8 corner cells and their trilinear weights (fluid corners only,
    /// renormalised) of a point `x` (m); `None` if no corner is fluid.
    fn stencil(&self, x: &V3) -> Option<([usize; 3], [u32; 8], [f64; 8])> {
        let l = &self.lattice;
        let s = (x - l.origin_m) / l.dx_m;
        let mut base = [0usize; 3];
        // Per axis: the weights of the lower and upper corner, and the index step to the upper.
        let mut wa = [[1.0, 0.0]; 3];
        let mut step = [0usize; 3];
        let stride = [1, l.n[0], l.n[0] * l.n[1]];
        for a in 0..3 {
            let m = l.n[a] as f64 - 1.0;
            let v = s[a].clamp(0.0, m.max(0.0));
            let b = (v.floor() as usize).min(l.n[a].saturating_sub(2));
            base[a] = b;
            let frac = if l.n[a] > 1 { v - b as f64 } else { 0.0 };
            wa[a] = [1.0 - frac, frac];
            step[a] = if b + 1 < l.n[a] { stride[a] } else { 0 };
        }
        let k0 = base[0] + l.n[0] * (base[1] + l.n[1] * base[2]);
        let mut w = [0.0; 8];
        let mut cells = [0u32; 8];
        let mut total = 0.0;
        for (c, (wc, cell)) in w.iter_mut().zip(&mut cells).enumerate() {
            let o = [c & 1, (c >> 1) & 1, (c >> 2) & 1];
            let k = k0 + o[0] * step[0] + o[1] * step[1] + o[2] * step[2];
            *cell = k as u32;
            if l.is_fluid(k) {
                *wc = wa[0][o[0]] * wa[1][o[1]] * wa[2][o[2]];
                total += *wc;
            }
        }
        if total <= 0.0 {
            return None;
        }
        for wc in &mut w {
            *wc /= total;
        }
        Some((base, cells, w))
    }

    /// Reads the flow at every bead of `p` (the interpolation's stencil, fluid velocity,
    /// voidage, pressure-gradient force, and the drag coefficients at the bead's slip and spin),
    /// kept until the next lattice step: a bead moves a small part of a cell between two (the
    /// lattice's tip speed is below 0.1 cell per step).
    pub fn read_flow(&mut self, p: &Particles) {
        self.locate(p);
        self.read_located(p);
    }

    /// Finds every bead's interpolation stencil (corner cell and fluid weights; all weights zero
    /// outside the fluid).
    fn locate(&mut self, p: &Particles) {
        let mut exchange = std::mem::take(&mut self.exchange);
        exchange.resize(p.len(), BeadExchange::default());
        let this = &*self;
        exchange
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, ex)| {
                for (j, e) in ex.iter_mut().enumerate() {
                    (e.base, e.cells, e.weights) = this
                        .stencil(&p.pos[c * CHUNK + j])
                        .unwrap_or(([0; 3], [0; 8], [0.0; 8]));
                }
            });
        self.exchange = exchange;
    }

    /// [`Self::read_flow`] at the stencils [`Self::locate`] found.
    fn read_located(&mut self, p: &Particles) {
        let mut exchange = std::mem::take(&mut self.exchange);
        let this = &*self;
        let dx = this.lattice.dx_m;
        let power_law = this.lattice.power_law().is_some();
        let rho_f = this.lattice.density_kg_m3;
        let visc = Viscosity {
            low_shear_pa_s: this.viscosity_pa_s,
            power_law: this.lattice.power_law(),
        };
        exchange
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, ex)| {
                for (j, e) in ex.iter_mut().enumerate() {
                    let k = c * CHUNK + j;
                    let keep = (e.reaction, e.dissipation_w, e.to_fluid_w);
                    let (base, cells, w) = (e.base, e.cells, e.weights);
                    *e = BeadExchange {
                        eps: 1.0,
                        base,
                        cells,
                        weights: w,
                        ..Default::default()
                    };
                    (e.reaction, e.dissipation_w, e.to_fluid_w) = keep;
                    let r = p.radius[k];
                    let spin = p.omega[k].norm();
                    e.spin_drag_n_m_s = 8.0 * PI * visc.at(spin) * r * r * r;
                    if w.iter().all(|&wc| wc == 0.0) {
                        continue;
                    }
                    let mut u = V3::zeros();
                    let mut phi = 0.0;
                    let mut pc = [0.0; 8];
                    let mut p_mean = 0.0;
                    let mut shear = 0.0;
                    for (cn, &wc) in w.iter().enumerate() {
                        let cell = cells[cn] as usize;
                        let uc = this.lattice.velocity_m_s[cell];
                        u += wc * V3::new(uc[0], uc[1], uc[2]);
                        phi += wc * this.solid_fraction[cell];
                        pc[cn] = this.lattice.pressure_pa[cell];
                        p_mean += wc * pc[cn];
                        if power_law {
                            shear += wc * this.lattice.shear_rate_1_s[cell];
                        }
                    }
                    if power_law {
                        e.spin_drag_n_m_s = 8.0 * PI * visc.at(spin.max(shear)) * r * r * r;
                    }
                    // Solid corners take the mean of the fluid ones: no gradient across a wall.
                    for (cn, &wc) in w.iter().enumerate() {
                        if wc == 0.0 {
                            pc[cn] = p_mean;
                        }
                    }
                    let s = (p.pos[k] - this.lattice.origin_m) / dx;
                    let fr = [0, 1, 2].map(|a| (s[a] - base[a] as f64).clamp(0.0, 1.0));
                    let mut grad = V3::zeros();
                    for (cn, &pv) in pc.iter().enumerate() {
                        let o = [cn & 1, (cn >> 1) & 1, (cn >> 2) & 1];
                        for a in 0..3 {
                            let mut d = if o[a] == 1 { 1.0 } else { -1.0 };
                            for b in 0..3 {
                                if b != a {
                                    d *= if o[b] == 1 { fr[b] } else { 1.0 - fr[b] };
                                }
                            }
                            grad[a] += d * pv / dx;
                        }
                    }
                    let r = p.radius[k];
                    let vol = 4.0 / 3.0 * PI * r.powi(3);
                    e.u = u;
                    e.eps = 1.0 - phi.min(MAX_SOLID_FRACTION);
                    e.f_pressure = -vol * grad;
                    let du = (u - p.vel[k]).norm();
                    let mu = visc.at((du / (2.0 * r)).max(shear));
                    e.beta_n_s_m = di_felice_coefficient(2.0 * r, rho_f, mu, e.eps, du);
                }
            });
        self.exchange = exchange;
    }

    /// Makes the suspension shear-thinning (`None`: Newtonian): the lattice's cells relax at
    /// their own strain rate's viscosity, and each bead's drag takes the apparent viscosity at
    /// its slip speed over its diameter, or at the flow's strain rate around it when that is
    /// larger (its spin: at its spin rate or the flow's). Errors name `fluid.power_law`.
    pub fn set_power_law(&mut self, power_law: Option<PowerLaw>) -> Result<()> {
        self.lattice.set_power_law(power_law)
    }

    /// Sets the force and torque of every bead of `p` to gravity `g` (m/s2), buoyancy and the
    /// flow's forces (drag toward the flow read by [`Self::read_flow`], pressure gradient,
    /// rotational drag), and adds the reaction to the bead's sums. Per bead on the rayon pool.
    /// With `external` each bead's external force is added. The drag coefficients are those of
    /// the lattice step (Di Felice's at that step's slip, [`Self::read_flow`]); the force follows
    /// the bead's velocity every bead step.
    pub fn bead_forces(&mut self, p: &mut Particles, g: &V3, external: bool) {
        if self.exchange.len() != p.len() {
            self.read_flow(p);
        }
        let t0 = std::time::Instant::now();
        let rho_f = self.lattice.density_kg_m3;
        let Particles {
            vel,
            omega,
            force,
            torque,
            radius,
            mass,
            external_force: ext,
            ..
        } = p;
        let (vel, omega, radius, mass, ext) = (&*vel, &*omega, &*radius, &*mass, &*ext);
        self.exchange
            .par_chunks_mut(CHUNK)
            .zip(force.par_chunks_mut(CHUNK))
            .zip(torque.par_chunks_mut(CHUNK))
            .enumerate()
            .for_each(|(c, ((ex, fs), ts))| {
                for (j, e) in ex.iter_mut().enumerate() {
                    let k = c * CHUNK + j;
                    let r = radius[k];
                    let vol = 4.0 / 3.0 * PI * r * r * r;
                    let mut f = (mass[k] - rho_f * vol) * g;
                    ts[j] = -e.spin_drag_n_m_s * omega[k];
                    if e.beta_n_s_m != 0.0 {
                        let du = e.u - vel[k];
                        let fx = e.beta_n_s_m * du + e.f_pressure;
                        f += fx;
                        e.reaction -= fx;
                        e.dissipation_w += fx.dot(&du);
                        e.to_fluid_w -= fx.dot(&e.u);
                    }
                    fs[j] = if external { f + ext[k] } else { f };
                }
            });
        self.timing_s[0] += t0.elapsed().as_secs_f64();
    }

    /// Reorders the beads' flow records as the beads: slot `new` takes what `perm[new]` held.
    pub fn reorder(&mut self, perm: &[u32]) {
        crate::dem::particles::permute(&mut self.exchange, perm);
    }

    /// Counts one bead step; every `substeps` of them, steps the flow with the beads' averaged
    /// reaction and solid fraction at `p` and the stirrer at `omega_rad_s`. Returns true when the
    /// flow stepped.
    pub fn advance(&mut self, p: &Particles, omega_rad_s: f64) -> bool {
        self.count += 1;
        if self.count < self.substeps {
            return false;
        }
        self.count = 0;
        let t0 = std::time::Instant::now();
        let dx3 = self.lattice.dx_m.powi(3);
        let n_sub = self.substeps as f64;
        let inv = 1.0 / (n_sub * dx3);
        let dt_bead = self.lattice.dt_s / n_sub;
        let mut dep = std::mem::take(&mut self.deposit);
        dep.clear();
        dep.resize(self.lattice.cells(), [0.0; 4]);
        let (mut diss, mut to_fluid) = (0.0, 0.0);
        for e in &mut self.exchange {
            diss += e.dissipation_w;
            to_fluid += e.to_fluid_w;
            for (cn, &wc) in e.weights.iter().enumerate() {
                if wc != 0.0 {
                    let cell = e.cells[cn] as usize;
                    for (d, r) in dep[cell].iter_mut().zip(e.reaction.iter()) {
                        *d += wc * r * inv;
                    }
                }
            }
            e.reaction = V3::zeros();
            e.dissipation_w = 0.0;
            e.to_fluid_w = 0.0;
        }
        self.exchange_dissipated_j += diss * dt_bead;
        self.beads_to_fluid_j += to_fluid * dt_bead;
        // The beads do not move in a lattice step: their new stencils and solid fraction are
        // found now, spread with the reaction in one box sum.
        self.locate(p);
        self.spread(p, dep, true);
        let t1 = std::time::Instant::now();
        self.last = self.lattice.step(omega_rad_s);
        let t2 = std::time::Instant::now();
        self.timing_s[1] += (t2 - t1).as_secs_f64();
        let dt = self.lattice.dt_s;
        self.body_force_work_j += self.last.body_force_power_w * dt;
        self.viscous_dissipated_j += self.last.dissipation_w * dt;
        self.stirrer_work_j += self.last.torque_z_nm[1] * omega_rad_s * dt;
        self.walls_work_j += self.last.walls_work_w * dt;
        self.read_located(p);
        self.timing_s[2] += (t1 - t0).as_secs_f64() + t2.elapsed().as_secs_f64();
        true
    }

    /// Spreads what `dep` holds per cell, the beads' reaction (three values, with `with_reaction`)
    /// and the volume of the beads of `p` (the fourth, added here at the stencils of the last
    /// [`Self::locate`]), evenly over the fluid cells of the 27 around each: the reaction as the
    /// box sum of deposit / count into the flow's force density, the volume as the box sum /
    /// count into the solid fraction; both zero in solid cells. Keeps `dep` as scratch.
    fn spread(&mut self, p: &Particles, mut dep: Vec<[f64; 4]>, with_reaction: bool) {
        let cells = self.lattice.cells();
        if self.inv_fluid_around.len() != cells {
            self.inv_fluid_around = fluid_counts(&self.lattice)
                .iter()
                .map(|&c| if c > 0.0 { 1.0 / c } else { 0.0 })
                .collect();
        }
        self.box_tmp.resize(4 * cells, 0.0);
        self.spread.resize(cells, [0.0; 4]);
        dep.resize(cells, [0.0; 4]);
        let dx3 = self.lattice.dx_m.powi(3);
        for (e, &r) in self.exchange.iter().zip(&p.radius) {
            let v = 4.0 / 3.0 * PI * r.powi(3) / dx3;
            for (cn, &wc) in e.weights.iter().enumerate() {
                if wc != 0.0 {
                    let cell = e.cells[cn] as usize;
                    dep[cell][3] += wc * v;
                }
            }
        }
        // The deposits lie in fluid cells only.
        for (d, &ic) in dep.iter_mut().zip(&self.inv_fluid_around) {
            d[..3].iter_mut().for_each(|v| *v *= ic);
        }
        box_sum(
            self.lattice.n,
            4,
            dep.as_flattened(),
            self.spread.as_flattened_mut(),
            &mut self.box_tmp,
        );
        // One sweep over the cells: the solid fraction, and the force density when asked.
        let lat = &mut self.lattice;
        let mut force = std::mem::take(&mut lat.force_n_m3);
        for (k, (sp, sf)) in self.spread.iter().zip(&mut self.solid_fraction).enumerate() {
            let fluid = lat.is_fluid(k);
            *sf = if fluid {
                sp[3] * self.inv_fluid_around[k]
            } else {
                0.0
            };
            if with_reaction {
                force[k] = if fluid {
                    [sp[0], sp[1], sp[2]]
                } else {
                    [0.0; 3]
                };
            }
        }
        lat.force_n_m3 = force;
        self.deposit = dep;
    }

    /// Spreads the beads' volume on the cells and averages it over the fluid cells of the 27
    /// around each.
    pub fn update_solid_fraction(&mut self, p: &Particles) {
        self.locate(p);
        let mut dep = std::mem::take(&mut self.deposit);
        dep.clear();
        self.spread(p, dep, false);
    }

    /// The energy tallies since the start (J): viscous dissipation, exchange dissipation, work of
    /// the fluid on the stirrer, the fluid's kinetic energy now, work of the beads on the fluid at the beads and at the
    /// cells.
    pub fn tallies_j(&self) -> [f64; 6] {
        [
            self.viscous_dissipated_j,
            self.exchange_dissipated_j,
            self.stirrer_work_j,
            self.last.kinetic_energy_j,
            self.beads_to_fluid_j,
            self.body_force_work_j,
        ]
    }

    /// Kinetic energy of the fluid (J), as of the last lattice step.
    pub fn kinetic_energy(&self) -> f64 {
        self.last.kinetic_energy_j
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The box sums of the solid fraction's average and the reaction's spread equal the sums
    /// over the fluid cells of the 27 around each cell, on the default mill's lattice (cells
    /// against walls, the shaft and the disc, and the lattice's faces).
    #[test]
    fn box_sums_are_the_sums_over_the_27_cells_around() {
        let scene = crate::mill::MillScene::from_toml_file(std::path::Path::new(
            "data/scenes/default_mill.toml",
        ))
        .unwrap();
        let shape = scene.geometry.analytic.unwrap().flow_shape();
        let lat = FlowLattice::new(
            &shape,
            V3::new(-0.026, -0.026, 0.0),
            V3::new(0.026, 0.026, 0.03),
            [false; 3],
            2e-3,
            2.5e-5,
            1200.0,
            5e-6,
            0.25,
        )
        .unwrap();
        let cells = lat.cells();
        let value = |k: usize| {
            if lat.is_fluid(k) {
                ((k * 7919) % 1000) as f64 / 999.0
            } else {
                0.0
            }
        };
        let src: Vec<f64> = (0..cells).map(value).collect();
        let counts = fluid_counts(&lat);
        let mut sums = vec![0.0; cells];
        let mut tmp = vec![0.0; cells];
        box_sum(lat.n, 1, &src, &mut sums, &mut tmp);
        let mut worst = 0.0_f64;
        for k in 0..cells {
            let (mut sum, mut count) = (0.0, 0.0);
            lat.for_fluid_around(k, |m| {
                sum += src[m];
                count += 1.0;
            });
            assert_eq!(counts[k], count, "cell {k}");
            worst = worst.max((sums[k] - sum).abs());
        }
        // 27 values below one summed in another order.
        assert!(worst < 1e-13, "largest difference {worst:e}");
    }
}
