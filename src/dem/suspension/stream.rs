//! One lattice step over a chunk of cells: each fluid cell pulls its 19 incoming populations,
//! completes those that come from a wall (bounce-back, the wall model's patches), and collides.
//!
//! The populations are stored direction by direction (`f[i * cells + k]`), so the incoming
//! population `i` of four consecutive cells is four consecutive values. Bulk cells (fluid, no
//! wall link, every upstream neighbour at the lattice's plain offset) are taken four at a time
//! on the lanes of the CPU's pack ([`simd::run4`]); the others, and every cell of a power-law
//! fluid, one at a time. Both paths do the same IEEE operations in the same order
//! ([`CellStress`]), so a cell's numbers do not depend on which path took it, nor on the
//! instruction set.

use super::collision::{
    collide, feq_i, smagorinsky_relaxation_time, CellMoments, CellStress, LatticePowerLaw,
};
use super::lattice::{Link, StepSums, SOLID};
use super::shape::Wall;
use super::wall_model::Patch;
use crate::dem::simd::{self, Kernel4, Pack4};
use crate::drag::lattice::{C, OPP, Q, W};
use crate::par::SyncPtr;

/// What every chunk of a step reads (lattice units unless named).
pub(super) struct StepInputs<'a> {
    /// Post-collision populations of the last step, direction by direction.
    pub f: &'a [f64],
    /// Number of cells.
    pub cells: usize,
    /// Per cell and direction, the fluid cell the population comes from (`SOLID` if a wall).
    pub src: &'a [u32],
    /// Per cell, the first of its links in `links` (one more entry than cells).
    pub link_start: &'a [u32],
    /// The wall links.
    pub links: &'a [Link],
    /// Per cell, true when fluid.
    pub is_fluid: &'a [bool],
    /// Per cell, true when a bulk cell (see the module's doc).
    pub bulk: &'a [bool],
    /// Per direction, the offset `k - src` of a bulk cell's upstream neighbour (two's
    /// complement: subtracted with wrapping).
    pub offset: [usize; Q],
    /// Force density per cell (N/m3).
    pub force_n_m3: &'a [[f64; 3]],
    /// N/m3 to lattice units.
    pub force_scale: f64,
    /// Density and velocity of each cell after the last step.
    pub moments: &'a [[f64; 4]],
    /// Per cell, the first of its wall patches in `patches`.
    pub patch_start: &'a [u32],
    /// The wall model's patches.
    pub patches: &'a [Patch],
    /// True with the wall model (patches), false for no-slip walls.
    pub modelled: bool,
    /// Moving walls by non-equilibrium extrapolation (relaxation time near 1/2).
    pub extrapolate: bool,
    /// The stirrer's angular speed (radians per step).
    pub omega: f64,
    /// Molecular relaxation time.
    pub tau0: f64,
    /// Smagorinsky constant squared.
    pub cs2: f64,
    /// Twelve times it ([`smagorinsky_relaxation_time`]).
    pub k12: f64,
    /// The power law, if any.
    pub law: Option<LatticePowerLaw>,
    /// The lattice step (s), to convert the strain rate.
    pub dt_s: f64,
    /// Lattice velocity to m/s.
    pub u_unit: f64,
    /// Density deviation to Pa.
    pub p_unit: f64,
    /// The next populations, direction by direction; chunk `c` writes its own cells only.
    pub f_next: SyncPtr<f64>,
}

/// The cell fields one chunk writes (its own cells).
pub(super) struct ChunkFields<'b> {
    /// Velocity (m/s).
    pub vel: &'b mut [[f64; 3]],
    /// Pressure deviation (Pa).
    pub pres: &'b mut [f64],
    /// Density and velocity (lattice units).
    pub mom: &'b mut [[f64; 4]],
    /// Strain rate (1/s): read (the step before) and written, with a power law only.
    pub shear: Option<&'b mut [f64]>,
}

/// The running sums of a chunk, in lattice units, added cell by cell in cell order.
#[derive(Default)]
struct Sums {
    force: [[f64; 3]; 2],
    torque: [f64; 2],
    patch_torque: [f64; 2],
    walls_work: f64,
    layer_diss: f64,
    diss: f64,
    fu: f64,
    ke: f64,
    umax2: f64,
}

impl Sums {
    /// Adds a collided cell's density, velocity, dissipation and body force.
    #[inline(always)]
    fn cell(&mut self, rho: f64, u: [f64; 3], dissipation: f64, fl_body: [f64; 3]) {
        let u2 = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
        self.diss += dissipation;
        self.fu += fl_body[0] * u[0] + fl_body[1] * u[1] + fl_body[2] * u[2];
        self.ke += 0.5 * rho * u2;
        self.umax2 = self.umax2.max(u2);
    }
}

/// Steps chunk `c` (cells `c * chunk ..`, as many as `fields` holds); returns its sums in lattice
/// units (forces, torques, dissipation, body-force power, kinetic energy; the largest speed
/// squared in `max_speed_m_s`), to be scaled by the caller.
pub(super) fn step_chunk(
    inp: &StepInputs,
    c: usize,
    chunk: usize,
    fields: ChunkFields,
) -> (StepSums, f64) {
    let mut k = ChunkKernel {
        inp,
        first: c * chunk,
        fields,
        sums: Sums::default(),
    };
    simd::run4(&mut k);
    let s = k.sums;
    (
        StepSums {
            force_n: s.force,
            torque_z_nm: s.torque,
            link_torque_z_nm: [0, 1].map(|w| s.torque[w] - s.patch_torque[w]),
            walls_work_w: s.walls_work,
            layer_dissipation_w: s.layer_diss,
            dissipation_w: s.diss,
            body_force_power_w: s.fu,
            kinetic_energy_j: s.ke,
            max_speed_m_s: 0.0,
        },
        s.umax2,
    )
}

struct ChunkKernel<'a, 'b> {
    inp: &'a StepInputs<'a>,
    first: usize,
    fields: ChunkFields<'b>,
    sums: Sums,
}

impl Kernel4 for &mut ChunkKernel<'_, '_> {
    #[inline(always)]
    fn run<P: Pack4>(self) {
        let inp = self.inp;
        let n = self.fields.vel.len();
        let lanes = inp.law.is_none();
        let mut pending = Pending::default();
        let mut j = 0;
        while j < n {
            let k = self.first + j;
            if lanes && j + 4 <= n && inp.bulk[k..k + 4].iter().all(|&b| b) {
                self.bulk4::<P>(j);
                j += 4;
                continue;
            }
            if let Some((g, fl, fl_body)) = self.stream_cell(j) {
                if lanes {
                    pending.push(j, &g, fl, fl_body);
                    if pending.count == 4 {
                        self.collide_pending::<P>(&mut pending);
                    }
                } else {
                    self.collide_one(j, g, fl, fl_body);
                }
            }
            j += 1;
        }
        if pending.count > 0 {
            self.collide_pending::<P>(&mut pending);
        }
    }
}

/// Up to four streamed cells waiting to be collided on the lanes of a pack.
#[derive(Default)]
struct Pending {
    /// Cells taken (lanes `0..count`).
    count: usize,
    /// The cells (in the chunk).
    j: [usize; 4],
    /// Streamed populations, `g[i][lane]`.
    g: [[f64; 4]; Q],
    /// Force density with the wall model's force, `fl[a][lane]`.
    fl: [[f64; 4]; 3],
    /// The beads' force density alone.
    fl_body: [[f64; 3]; 4],
}

impl Pending {
    /// Takes cell `j` in the next lane.
    #[inline(always)]
    fn push(&mut self, j: usize, g: &[f64; Q], fl: [f64; 3], fl_body: [f64; 3]) {
        let l = self.count;
        self.j[l] = j;
        for (gi, v) in self.g.iter_mut().zip(g) {
            gi[l] = *v;
        }
        for (fa, v) in self.fl.iter_mut().zip(fl) {
            fa[l] = v;
        }
        self.fl_body[l] = fl_body;
        self.count += 1;
    }
}

/// A collided pack's density, velocity and dissipation, lane by lane.
#[inline(always)]
fn lanes_of<P: Pack4>(cell: &CellMoments<P>) -> ([f64; 4], [[f64; 3]; 4], [f64; 4]) {
    let u = [
        cell.u[0].to_array(),
        cell.u[1].to_array(),
        cell.u[2].to_array(),
    ];
    (
        cell.rho.to_array(),
        std::array::from_fn(|l| [u[0][l], u[1][l], u[2][l]]),
        cell.dissipation.to_array(),
    )
}

/// The four values of `f` from `from` as a pack.
#[inline(always)]
fn load4<P: Pack4>(f: &[f64], from: usize) -> P {
    let s = &f[from..from + 4];
    P::new([s[0], s[1], s[2], s[3]])
}

impl ChunkKernel<'_, '_> {
    /// The four bulk cells from `j` (in the chunk) on the lanes of `P`.
    #[inline(always)]
    fn bulk4<P: Pack4>(&mut self, j: usize) {
        let inp = self.inp;
        let (cells, k) = (inp.cells, self.first + j);
        let mut g = [P::ZERO; Q];
        g[0] = load4(inp.f, k);
        for (i, gi) in g.iter_mut().enumerate().skip(1) {
            *gi = load4(inp.f, (i * cells + k).wrapping_sub(inp.offset[i]));
        }
        let fl_body: [[f64; 3]; 4] =
            std::array::from_fn(|l| inp.force_n_m3[k + l].map(|x| x * inp.force_scale));
        // `+ 0.0`: the one-cell path adds the (zero) wall force too.
        let mut fl = [P::ZERO; 3];
        for (a, fa) in fl.iter_mut().enumerate() {
            *fa = P::new(fl_body.map(|f| f[a] + 0.0));
        }
        let m = CellStress::of(&g, fl);
        let tau = smagorinsky_relaxation_time(inp.tau0, inp.k12, m.a);
        let cell = m.relax(&mut g, fl, tau);
        let out = inp.f_next.get();
        for (i, gi) in g.iter().enumerate() {
            let v = gi.to_array();
            // SAFETY: cells `k..k + 4` are this chunk's; no other task writes them, and
            // `i * cells + k + 3` lies inside `f_next` (of `Q * cells` values).
            unsafe { std::ptr::copy_nonoverlapping(v.as_ptr(), out.add(i * cells + k), 4) };
        }
        let (rho, u, diss) = lanes_of(&cell);
        for l in 0..4 {
            self.record(j + l, rho[l], u[l], diss[l], fl_body[l]);
        }
    }

    /// Streams cell `j` of the chunk: its incoming populations with those from the walls
    /// completed (adding the walls' forces, torques and the wall model's dissipation to the
    /// sums), the force density with the wall model's force, and the beads' alone. A solid cell
    /// gets its fields zeroed and `None`.
    #[inline(always)]
    fn stream_cell(&mut self, j: usize) -> Option<([f64; Q], [f64; 3], [f64; 3])> {
        let inp = self.inp;
        let (cells, k) = (inp.cells, self.first + j);
        let f = inp.f;
        if !inp.is_fluid[k] {
            self.fields.vel[j] = [0.0; 3];
            self.fields.pres[j] = 0.0;
            if let Some(sr) = self.fields.shear.as_deref_mut() {
                sr[j] = 0.0;
            }
            return None;
        }
        let mut g = [0.0; Q];
        for (i, gi) in g.iter_mut().enumerate() {
            let s = inp.src[k * Q + i];
            if s != SOLID {
                *gi = f[i * cells + s as usize];
            }
        }
        g[0] = f[k];
        let omega = inp.omega;
        let s = &mut self.sums;
        // A modelled wall: per patch, the velocity its links give the fluid (the fluid's own
        // tangential velocity) and the wall stress as a force on the cell, whose reaction acts on
        // the wall body.
        let mut slip = [(Wall::Chamber, [0.0; 3]); 2];
        let mut wall_force = [0.0; 3];
        if inp.modelled {
            let mf = inp.moments[k];
            let ps = inp.patch_start;
            let cell_patches = &inp.patches[ps[k] as usize..ps[k + 1] as usize];
            for (p, sl) in cell_patches.iter().zip(slip.iter_mut()) {
                let uw = match p.wall {
                    Wall::Chamber => [0.0; 3],
                    Wall::Stirrer => [-omega * p.ry, omega * p.rx, 0.0],
                };
                let (ut, fw, d) = p.wall_stress(mf[0], [mf[1], mf[2], mf[3]], uw);
                *sl = (p.wall, ut);
                s.diss += d;
                s.layer_diss += d;
                s.walls_work += fw[0] * uw[0] + fw[1] * uw[1];
                let w = (p.wall == Wall::Stirrer) as usize;
                for a in 0..3 {
                    wall_force[a] += fw[a];
                    s.force[w][a] -= fw[a];
                }
                s.torque[w] -= p.rx * fw[1] - p.ry * fw[0];
                s.patch_torque[w] -= p.rx * fw[1] - p.ry * fw[0];
            }
        }
        let ls = inp.link_start;
        for l in &inp.links[ls[k] as usize..ls[k + 1] as usize] {
            let i = l.i as usize;
            let ib = OPP[i];
            let cu = if inp.modelled {
                let ut = if slip[0].0 == l.wall {
                    slip[0].1
                } else {
                    slip[1].1
                };
                C[i][0] as f64 * ut[0] + C[i][1] as f64 * ut[1] + C[i][2] as f64 * ut[2]
            } else {
                match l.wall {
                    Wall::Chamber => 0.0,
                    Wall::Stirrer => omega * (-l.ry * C[i][0] as f64 + l.rx * C[i][1] as f64),
                }
            };
            let mv = 6.0 * W[i] * cu;
            let a = f[ib * cells + k];
            let q = l.q;
            // Guo-Zheng-Shi: the ghost node's equilibrium at the velocity extrapolated from the
            // wall and the fluid, and the fluid's non-equilibrium part.
            let v = if inp.modelled {
                a + mv
            } else if inp.extrapolate && l.wall == Wall::Stirrer {
                let uw = [-omega * l.ry, omega * l.rx, 0.0];
                let mf = inp.moments[k];
                let uf = [mf[1], mf[2], mf[3]];
                let neq_f = f[i * cells + k] - feq_i(i, mf[0], uf);
                let (ub, neq) = if q >= 0.75 || l.far == SOLID {
                    let qq = q.max(0.5);
                    ([0, 1, 2].map(|d| (uw[d] + (qq - 1.0) * uf[d]) / qq), neq_f)
                } else {
                    let far = l.far as usize;
                    let mff = inp.moments[far];
                    let uff = [mff[1], mff[2], mff[3]];
                    let neq_ff = f[i * cells + far] - feq_i(i, mff[0], uff);
                    let ub = [0, 1, 2].map(|d| {
                        (uw[d] + (q - 1.0) * uf[d])
                            + (1.0 - q) * (2.0 * uw[d] + (q - 1.0) * uff[d]) / (1.0 + q)
                    });
                    (ub, q * neq_f + (1.0 - q) * neq_ff)
                };
                feq_i(i, mf[0], ub) + neq
            } else if q == 0.5 || (q < 0.5 && l.far == SOLID) {
                a + mv
            } else if q < 0.5 {
                2.0 * q * a + (1.0 - 2.0 * q) * f[ib * cells + l.far as usize] + mv
            } else {
                (a + (2.0 * q - 1.0) * f[i * cells + k] + mv) / (2.0 * q)
            };
            g[i] = v;
            let w = (l.wall == Wall::Stirrer) as usize;
            let mx = a + v;
            let fx = -(C[i][0] as f64) * mx;
            let fy = -(C[i][1] as f64) * mx;
            s.force[w][0] += fx;
            s.force[w][1] += fy;
            s.force[w][2] -= C[i][2] as f64 * mx;
            s.torque[w] += l.rx * fy - l.ry * fx;
            // The link gives the fluid the momentum `c_i mx` at the velocity it reflects with.
            s.walls_work += cu * mx;
        }
        let fl_body = inp.force_n_m3[k].map(|x| x * inp.force_scale);
        let fl = [0, 1, 2].map(|a| fl_body[a] + wall_force[a]);
        Some((g, fl, fl_body))
    }

    /// Collides the streamed cell `j` alone (a power-law fluid's: it relaxes at its strain rate
    /// of the step before).
    #[inline(always)]
    fn collide_one(&mut self, j: usize, mut g: [f64; Q], fl: [f64; 3], fl_body: [f64; 3]) {
        let inp = self.inp;
        let cell = match self.fields.shear.as_deref_mut() {
            None => collide(&mut g, fl, inp.tau0, inp.cs2, None),
            Some(sr) => {
                let law = inp.law.map(|l| (l, sr[j] * inp.dt_s));
                let cell = collide(&mut g, fl, inp.tau0, inp.cs2, law.as_ref());
                sr[j] = cell.shear_rate / inp.dt_s;
                cell
            }
        };
        self.finish(j, &g, cell.rho, cell.u, cell.dissipation, fl_body);
    }

    /// Collides the pending cells on the lanes of `P` (the unused lanes repeat lane 0) and
    /// empties `pending`.
    #[inline(always)]
    fn collide_pending<P: Pack4>(&mut self, pending: &mut Pending) {
        let inp = self.inp;
        let used = pending.count;
        for l in used..4 {
            for gi in pending.g.iter_mut() {
                gi[l] = gi[0];
            }
            for fa in pending.fl.iter_mut() {
                fa[l] = fa[0];
            }
        }
        let mut g = [P::ZERO; Q];
        for (gi, v) in g.iter_mut().zip(&pending.g) {
            *gi = P::new(*v);
        }
        let fl = [
            P::new(pending.fl[0]),
            P::new(pending.fl[1]),
            P::new(pending.fl[2]),
        ];
        let m = CellStress::of(&g, fl);
        let tau = smagorinsky_relaxation_time(inp.tau0, inp.k12, m.a);
        let cell = m.relax(&mut g, fl, tau);
        let mut out = [[0.0; 4]; Q];
        for (o, gi) in out.iter_mut().zip(&g) {
            *o = gi.to_array();
        }
        let (rho, u, diss) = lanes_of(&cell);
        for l in 0..used {
            let gl: [f64; Q] = std::array::from_fn(|i| out[i][l]);
            self.finish(pending.j[l], &gl, rho[l], u[l], diss[l], pending.fl_body[l]);
        }
        pending.count = 0;
    }

    /// Writes the collided cell `j`'s populations `g` and fields, and adds it to the sums.
    #[inline(always)]
    fn finish(
        &mut self,
        j: usize,
        g: &[f64; Q],
        rho: f64,
        u: [f64; 3],
        dissipation: f64,
        fl_body: [f64; 3],
    ) {
        let inp = self.inp;
        let (cells, k) = (inp.cells, self.first + j);
        let out = inp.f_next.get();
        for (i, &gi) in g.iter().enumerate() {
            // SAFETY: cell `k` is this chunk's; no other task writes it, and `i * cells + k`
            // lies inside `f_next` (of `Q * cells` values).
            unsafe { out.add(i * cells + k).write(gi) };
        }
        self.record(j, rho, u, dissipation, fl_body);
    }

    /// Adds the collided cell `j` to the sums and writes its fields.
    #[inline(always)]
    fn record(&mut self, j: usize, rho: f64, u: [f64; 3], dissipation: f64, fl_body: [f64; 3]) {
        let inp = self.inp;
        self.sums.cell(rho, u, dissipation, fl_body);
        self.fields.vel[j] = u.map(|x| x * inp.u_unit);
        self.fields.mom[j] = [rho, u[0], u[1], u[2]];
        self.fields.pres[j] = (rho - 1.0) * inp.p_unit;
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::dem::simd::Kernel4;

    /// Four cells of populations near equilibrium with a force, as `g[i][lane]`.
    fn cells() -> ([[f64; 4]; Q], [[f64; 4]; 3]) {
        let mut x = 0.123_f64;
        let mut next = || {
            x = (x * 9301.0 + 0.49297).fract();
            x - 0.5
        };
        let mut g = [[0.0; 4]; Q];
        for (i, gi) in g.iter_mut().enumerate() {
            for v in gi.iter_mut() {
                *v = W[i] * (1.0 + 0.2 * next());
            }
        }
        let mut fl = [[0.0; 4]; 3];
        for fa in &mut fl {
            for v in fa.iter_mut() {
                *v = 1e-4 * next();
            }
        }
        (g, fl)
    }

    /// Populations `[i][lane]` and density, x velocity, dissipation, strain rate `[..][lane]`.
    type Collided = ([[f64; 4]; Q], [[f64; 4]; 4]);

    struct Lanes {
        tau0: f64,
        cs2: f64,
        out: Option<Collided>,
    }

    impl Kernel4 for &mut Lanes {
        fn run<P: Pack4>(self) {
            let (g0, fl0) = cells();
            let mut g = [P::ZERO; Q];
            for (gi, v) in g.iter_mut().zip(&g0) {
                *gi = P::new(*v);
            }
            let fl = [P::new(fl0[0]), P::new(fl0[1]), P::new(fl0[2])];
            let m = CellStress::of(&g, fl);
            let tau = smagorinsky_relaxation_time(self.tau0, 12.0 * self.cs2, m.a);
            let c = m.relax(&mut g, fl, tau);
            let mut out = [[0.0; 4]; Q];
            for (o, gi) in out.iter_mut().zip(&g) {
                *o = gi.to_array();
            }
            let moments = [
                c.rho.to_array(),
                c.u[0].to_array(),
                c.dissipation.to_array(),
                c.shear_rate.to_array(),
            ];
            self.out = Some((out, moments));
        }
    }

    /// The collision of four cells on the lanes of a pack (the build's baseline pack, and the
    /// pack of the level this CPU runs) gives each cell the one-cell collision's populations,
    /// density, velocity, dissipation and strain rate to the last bit, with and without eddy
    /// viscosity (the bulk path and the wall cells' pending lanes rest on it).
    #[test]
    fn four_lanes_collide_as_four_single_cells() {
        for (tau0, cs2) in [(0.5001, 0.0625), (0.8, 0.0)] {
            let (g0, fl0) = cells();
            for on_level in [false, true] {
                let mut k = Lanes {
                    tau0,
                    cs2,
                    out: None,
                };
                if on_level {
                    simd::run4(&mut k);
                } else {
                    (&mut k).run::<wide::f64x4>();
                }
                let (out, moments) = k.out.unwrap();
                let name = if on_level {
                    simd::level().name()
                } else {
                    "wide"
                };
                for l in 0..4 {
                    let mut g: [f64; Q] = std::array::from_fn(|i| g0[i][l]);
                    let fl = [fl0[0][l], fl0[1][l], fl0[2][l]];
                    let c = collide(&mut g, fl, tau0, cs2, None);
                    for i in 0..Q {
                        assert_eq!(out[i][l].to_bits(), g[i].to_bits(), "{name} lane {l} i {i}");
                    }
                    let one = [c.rho, c.u[0], c.dissipation, c.shear_rate];
                    for (a, b) in moments.iter().zip(one) {
                        assert_eq!(a[l].to_bits(), b.to_bits(), "{name} lane {l}");
                    }
                }
            }
        }
    }
}
