//! A resolved check of the capture model: the squeeze flow between two approaching beads from a
//! D3Q19 lattice Boltzmann simulation, and point aggregates tracked in it.
//!
//! The lubrication model ([`super::squeeze::GapFlow`]) replaces the gap flow by Reynolds
//! theory: a parabolic radial profile in a paraboloidal gap `h = h0 + r^2/R`. Here the same bead
//! motion (the model's own centre-gap history [`super::BeadPath`], each bead moving at
//! `-hdot/2`) drives a resolved flow, and tracers with the aggregates' relaxation time are
//! followed in it, so that the two `P_S` differ only by the flow.
//!
//! Flow: D3Q19, two-relaxation-time collision with the full (quadratic) equilibrium, so the
//! fluid inertia of the approach Reynolds number `Re = v_n R / nu` is in; the magic parameter
//! `(tau+ - 1/2)(tau- - 1/2) = 3/16` puts the walls where they are whatever the viscosity
//! (Ginzburg et al. 2008), which matters because the cases span tau from 0.58 to 1.64. The bead
//! surfaces are the exact spheres: each link from a fluid node into a sphere carries the wall's
//! fraction `q` along it, and the incoming population comes from the linear interpolated
//! bounce-back of Bouzidi, Firdaouss & Lallemand (2001) with Ladd's moving-wall term
//! `6 w_i c_i.u_w` (halfway bounce-back when the second fluid node is missing, in the narrowest
//! gap). Nodes a sphere uncovers are refilled with the equilibrium at the wall velocity and the
//! mean density of their fluid neighbours; nodes it covers are dropped. The geometry is
//! recomputed every step from the prescribed sphere positions.
//!
//! Domain: the flow is symmetric about the midplane `z = 0` and about the planes `x = 0`,
//! `y = 0` through the line of centres, so one octant is simulated, with specular reflection on
//! all six faces (halfway between nodes): the three inner faces are the symmetry planes, the
//! three outer ones make the box a periodic array of bead pairs mirrored at the faces (lateral
//! period `4 L`, `L` the half-width). The upper bead's centre is at `(0, 0, R + h0/2)`.
//!
//! Tracers: points with Stokes drag toward the trilinearly interpolated fluid velocity (nodes
//! inside a bead carry its velocity), moved by [`super::particle::drag_step`] (midpoint in space
//! per lattice step). They start as in the model ([`super::monte_carlo`]): uniformly in the volume
//! their centres can occupy when the centre gap equals `x` within `r_s = (1 + margin) sqrt(R x)`,
//! here with the true sphere surfaces, `|z| <= (h(r) - x)/2`, `h(r) = h0 + 2 (R - sqrt(R^2 -
//! r^2))`; captured when `h(r) <= x` at their radial position while the beads approach; kept inside
//! `|z| <= (h - x)/2` as in the model. Start velocity ([`StartVelocity`]): by default the model's
//! convention, the drag-filtered fluid history at the start point, obtained by holding each tracer
//! at its start point from the beginning of the run (fluid at rest) and relaxing its velocity
//! toward the local resolved fluid velocity until the centre gap is `x`. `P_S` is normalised as in
//! the model: `P_S = (V_s / V_act) n_captured / n`, `V_s` the sampled volume (with the sphere
//! surfaces), `V_act = pi R x^2 / 2`.
//!
//! Reused: the lattice constants of [`crate::drag::lattice`] (velocities, weights, opposite
//! directions). New here: the collision ([`crate::drag::collision`] is TRT with the linear
//! Stokes equilibrium, which would drop the inertia that Re ~ 10 needs; the suspension solver's
//! regularised BGK is private to its static-geometry grid) and everything about moving bodies:
//! the grids of [`crate::drag`] and [`crate::dem::suspension`] fix their solid cells and wall
//! links when they are built, while here both change every step, with cells covered and
//! uncovered, and the symmetry faces need mirrored streaming that neither has.
//!
//! Units: lattice units (spacing, step, reference density 1) inside [`SqueezeFlow`]; SI units at
//! the API edge of [`run`]. The solver is single-threaded (deterministic bit for bit).

/// The lubrication model with the resolved run's start velocity and gap shape.
pub mod model;
mod run;

pub use run::{
    run, scaled_case, with_stokes_number, LatticeScale, ResolvedEstimate, ResolvedRun,
    ResolvedSettings, StartVelocity, TracerSet,
};

use crate::drag::lattice::{C, OPP, Q, W};
use crate::error::{Error, Result};
use std::f64::consts::PI;

/// The TRT magic parameter of the collision (walls independent of the viscosity).
pub const MAGIC_LAMBDA: f64 = 3.0 / 16.0;

/// Direction index with component `a` of the velocity negated: `C[FLIP[a][i]][a] == -C[i][a]`.
const fn flip_table() -> [[usize; Q]; 3] {
    let mut t = [[0usize; Q]; 3];
    let mut a = 0;
    while a < 3 {
        let mut i = 0;
        while i < Q {
            let mut want = C[i];
            want[a] = -want[a];
            let mut j = 0;
            while j < Q {
                if C[j][0] == want[0] && C[j][1] == want[1] && C[j][2] == want[2] {
                    t[a][i] = j;
                }
                j += 1;
            }
            i += 1;
        }
        a += 1;
    }
    t
}
const FLIP: [[usize; Q]; 3] = flip_table();

/// A wall link: the population of direction `i` streams into fluid node `node` from a sphere.
#[derive(Debug, Clone, Copy)]
struct Link {
    node: u32,
    i: u8,
    /// Wall distance from the node along `-c_i` over `|c_i|`, in (0, 1].
    q: f64,
    /// Node `x + c_i` (mirrored into the box) and the direction index there of `-c_i`;
    /// `u32::MAX` when that node is solid.
    far: u32,
    far_dir: u8,
    /// `c_i . u_wall` (lattice units).
    cu: f64,
    /// The link goes into the upper sphere (the one in the box), not its mirror image.
    upper: bool,
}

/// The resolved flow between two equal spheres approaching along `z`, on one octant of the
/// box (lattice units throughout: spacing, time step and reference density 1).
#[derive(Debug, Clone)]
pub struct SqueezeFlow {
    /// Nodes along x, y (lateral half-width `L`) and z.
    pub n: [usize; 3],
    /// Sphere radius (lattice units).
    pub radius: f64,
    /// Centre gap `h0` (lattice units) of the current geometry.
    pub gap: f64,
    /// Velocity of the upper sphere along z (lattice units per step; `hdot/2`).
    pub wall_speed: f64,
    omega_plus: f64,
    omega_minus: f64,
    f: Vec<f64>,
    g: Vec<f64>,
    solid: Vec<bool>,
    rho: Vec<f64>,
    u: Vec<[f64; 3]>,
    links: Vec<Link>,
    force_z: f64,
    uncovered: usize,
}

impl SqueezeFlow {
    /// A box of `n` nodes (x, y: lateral half-width; z: from the midplane up), spheres of
    /// `radius` at centre gap `gap`, fluid at rest at density 1, relaxation time `tau`
    /// (viscosity `(tau - 1/2)/3`). Errors if the box does not hold the sphere with a free
    /// layer of two nodes, or `tau <= 1/2`.
    pub fn new(n: [usize; 3], radius: f64, gap: f64, tau: f64) -> Result<Self> {
        if !(tau > 0.5 && tau.is_finite()) {
            return Err(Error::input(format!(
                "relaxation time {tau}: must exceed 1/2"
            )));
        }
        let lateral = n[0].min(n[1]) as f64;
        if !(radius >= 2.0 && lateral >= radius + 2.0 && n[2] as f64 >= 2.0 * radius + gap + 2.0) {
            return Err(Error::input(format!(
                "box {n:?} nodes for a sphere of radius {radius} at gap {gap}: too small"
            )));
        }
        let cells = n[0] * n[1] * n[2];
        let mut feq = [0.0; Q];
        for (i, e) in feq.iter_mut().enumerate() {
            *e = W[i];
        }
        let mut s = SqueezeFlow {
            n,
            radius,
            gap,
            wall_speed: 0.0,
            omega_plus: 1.0 / tau,
            omega_minus: 1.0 / (0.5 + MAGIC_LAMBDA / (tau - 0.5)),
            f: feq.iter().copied().cycle().take(cells * Q).collect(),
            g: vec![0.0; cells * Q],
            solid: vec![false; cells],
            rho: vec![1.0; cells],
            u: vec![[0.0; 3]; cells],
            links: Vec::new(),
            force_z: 0.0,
            uncovered: 0,
        };
        for k in 0..n[2] {
            for j in 0..n[1] {
                for i in 0..n[0] {
                    let id = s.index(i, j, k);
                    s.solid[id] = s.inside_upper(s.pos(i, j, k));
                }
            }
        }
        s.set_spheres(gap, 0.0);
        Ok(s)
    }

    /// Number of nodes of the box (one octant).
    pub fn cells(&self) -> usize {
        self.n[0] * self.n[1] * self.n[2]
    }

    /// Fluid nodes of the box.
    pub fn fluid_cells(&self) -> usize {
        self.solid.iter().filter(|s| !**s).count()
    }

    /// Total fluid mass of the box (lattice units).
    pub fn mass(&self) -> f64 {
        (0..self.cells())
            .filter(|&k| !self.solid[k])
            .map(|k| self.rho[k])
            .sum()
    }

    /// Largest `|rho - 1|` over the fluid nodes (the compressibility of the run).
    pub fn max_density_deviation(&self) -> f64 {
        (0..self.cells())
            .filter(|&k| !self.solid[k])
            .map(|k| (self.rho[k] - 1.0).abs())
            .fold(0.0, f64::max)
    }

    /// Nodes uncovered (and refilled) since the start.
    pub fn uncovered_nodes(&self) -> usize {
        self.uncovered
    }

    /// z force of the fluid on the whole upper sphere in the last step (lattice units), by
    /// momentum exchange on its wall links (four times the quarter sphere in the box).
    pub fn force_z(&self) -> f64 {
        4.0 * self.force_z
    }

    /// Centre of the upper sphere (z, lattice units).
    pub fn sphere_centre_z(&self) -> f64 {
        self.radius + 0.5 * self.gap
    }

    #[inline]
    fn index(&self, i: usize, j: usize, k: usize) -> usize {
        (k * self.n[1] + j) * self.n[0] + i
    }

    #[inline]
    fn pos(&self, i: usize, j: usize, k: usize) -> [f64; 3] {
        [i as f64 + 0.5, j as f64 + 0.5, k as f64 + 0.5]
    }

    #[inline]
    fn inside_upper(&self, p: [f64; 3]) -> bool {
        let dz = p[2] - self.sphere_centre_z();
        p[0] * p[0] + p[1] * p[1] + dz * dz < self.radius * self.radius
    }

    /// Mirror of a node index (may be one outside) into the box, and whether it flipped.
    #[inline]
    fn mirror(v: i64, n: usize) -> (usize, bool) {
        if v < 0 {
            ((-1 - v) as usize, true)
        } else if v >= n as i64 {
            ((2 * n as i64 - 1 - v) as usize, true)
        } else {
            (v as usize, false)
        }
    }

    /// Node and direction of a population at node `(i, j, k)` (possibly one outside the box)
    /// moving along `d`, mirrored into the box.
    #[inline]
    fn mirrored(&self, ijk: [i64; 3], d: usize) -> (usize, usize) {
        let mut dd = d;
        let mut m = [0usize; 3];
        for a in 0..3 {
            let (v, fl) = Self::mirror(ijk[a], self.n[a]);
            m[a] = v;
            if fl {
                dd = FLIP[a][dd];
            }
        }
        (self.index(m[0], m[1], m[2]), dd)
    }

    /// Moves the spheres to centre gap `gap` with `gap_rate = dh0/dt` (lattice units; each
    /// sphere moves at `gap_rate/2` toward the other when negative): updates the solid nodes,
    /// refills the uncovered ones and rebuilds the wall links. `gap_rate` sets the wall
    /// velocity; the geometry may stay where it is (a frozen gap with moving walls: the
    /// instantaneous squeeze flow).
    pub fn set_spheres(&mut self, gap: f64, gap_rate: f64) {
        self.gap = gap;
        self.wall_speed = 0.5 * gap_rate;
        let zc = self.sphere_centre_z();
        let r = self.radius;
        let ib = ((r + 3.0).ceil() as usize).min(self.n[0]);
        let jb = ((r + 3.0).ceil() as usize).min(self.n[1]);
        let k0 = (zc - r - 3.0).floor().max(0.0) as usize;
        let k1 = ((zc + r + 3.0).ceil() as usize).min(self.n[2]);
        // Solid flags and refill.
        let mut fresh = Vec::new();
        for k in k0..k1 {
            for j in 0..jb {
                for i in 0..ib {
                    let id = self.index(i, j, k);
                    let now = self.inside_upper(self.pos(i, j, k));
                    if self.solid[id] && !now {
                        fresh.push((i, j, k));
                    }
                    self.solid[id] = now;
                }
            }
        }
        let uw = [0.0, 0.0, self.wall_speed];
        for &(i, j, k) in &fresh {
            let (mut sum, mut cnt) = (0.0, 0usize);
            for c in C.iter().skip(1) {
                let (nb, _) = self.mirrored(
                    [
                        i as i64 + c[0] as i64,
                        j as i64 + c[1] as i64,
                        k as i64 + c[2] as i64,
                    ],
                    0,
                );
                let is_fresh = fresh.iter().any(|&(a, b, cc)| self.index(a, b, cc) == nb);
                if !self.solid[nb] && !is_fresh {
                    sum += self.rho[nb];
                    cnt += 1;
                }
            }
            let rho = if cnt > 0 { sum / cnt as f64 } else { 1.0 };
            let id = self.index(i, j, k);
            self.rho[id] = rho;
            self.u[id] = uw;
            for d in 0..Q {
                self.f[id * Q + d] = feq(d, rho, uw);
            }
        }
        self.uncovered += fresh.len();
        // Velocity of the solid nodes (for the tracers' interpolation).
        for k in k0..k1 {
            for j in 0..jb {
                for i in 0..ib {
                    let id = self.index(i, j, k);
                    if self.solid[id] {
                        self.u[id] = uw;
                    }
                }
            }
        }
        // Wall links, in node order.
        self.links.clear();
        let reach = (r + 2.0) * (r + 2.0);
        for k in k0..k1 {
            for j in 0..jb {
                for i in 0..ib {
                    let id = self.index(i, j, k);
                    if self.solid[id] {
                        continue;
                    }
                    let p = self.pos(i, j, k);
                    let dz_up = p[2] - zc;
                    let dz_lo = p[2] + zc;
                    let rr = p[0] * p[0] + p[1] * p[1];
                    if rr + dz_up * dz_up > reach && rr + dz_lo * dz_lo > reach {
                        continue;
                    }
                    for d in 1..Q {
                        let c = C[d];
                        let src = [
                            i as i64 - c[0] as i64,
                            j as i64 - c[1] as i64,
                            k as i64 - c[2] as i64,
                        ];
                        let (sn, _) = self.mirrored(src, d);
                        if !self.solid[sn] {
                            continue;
                        }
                        // The sphere the source lies in: the upper one or its mirror below.
                        let upper = src[2] >= 0;
                        let cz = if upper { zc } else { -zc };
                        let cf = [c[0] as f64, c[1] as f64, c[2] as f64];
                        let rel = [p[0], p[1], p[2] - cz];
                        // |rel - t c|^2 = R^2, smallest t in (0, 1].
                        let a = cf[0] * cf[0] + cf[1] * cf[1] + cf[2] * cf[2];
                        let b = -2.0 * (rel[0] * cf[0] + rel[1] * cf[1] + rel[2] * cf[2]);
                        let cc = rel[0] * rel[0] + rel[1] * rel[1] + rel[2] * rel[2] - r * r;
                        let disc = (b * b - 4.0 * a * cc).max(0.0);
                        let q = ((-b - disc.sqrt()) / (2.0 * a)).clamp(1e-6, 1.0);
                        let far_ijk = [
                            i as i64 + c[0] as i64,
                            j as i64 + c[1] as i64,
                            k as i64 + c[2] as i64,
                        ];
                        let (fnode, fdir) = self.mirrored(far_ijk, OPP[d]);
                        let far_ok = !self.solid[fnode];
                        let w = if upper {
                            self.wall_speed
                        } else {
                            -self.wall_speed
                        };
                        self.links.push(Link {
                            node: id as u32,
                            i: d as u8,
                            q,
                            far: if far_ok { fnode as u32 } else { u32::MAX },
                            far_dir: fdir as u8,
                            cu: cf[2] * w,
                            upper,
                        });
                    }
                }
            }
        }
    }

    /// One lattice step: pull streaming (mirrored at the faces), the wall links, TRT collision.
    pub fn step(&mut self) {
        let [nx, ny, nz] = self.n;
        let (op, om) = (self.omega_plus, self.omega_minus);
        let mut cursor = 0usize;
        let mut force = 0.0;
        let sx = 1usize;
        let sy = nx;
        let sz = nx * ny;
        let off: [isize; Q] = std::array::from_fn(|d| {
            C[d][0] as isize * sx as isize
                + C[d][1] as isize * sy as isize
                + C[d][2] as isize * sz as isize
        });
        let mut gi = [0.0f64; Q];
        for k in 0..nz {
            for j in 0..ny {
                for i in 0..nx {
                    let id = (k * ny + j) * nx + i;
                    if self.solid[id] {
                        continue;
                    }
                    let interior =
                        i > 0 && j > 0 && k > 0 && i + 1 < nx && j + 1 < ny && k + 1 < nz;
                    if interior {
                        for d in 0..Q {
                            let src = (id as isize - off[d]) as usize;
                            gi[d] = self.f[src * Q + d];
                        }
                    } else {
                        for d in 0..Q {
                            let c = C[d];
                            let (sn, sd) = self.mirrored(
                                [
                                    i as i64 - c[0] as i64,
                                    j as i64 - c[1] as i64,
                                    k as i64 - c[2] as i64,
                                ],
                                d,
                            );
                            gi[d] = self.f[sn * Q + sd];
                        }
                    }
                    while cursor < self.links.len() && self.links[cursor].node as usize == id {
                        let l = self.links[cursor];
                        cursor += 1;
                        let d = l.i as usize;
                        let ib = OPP[d];
                        let mv = 6.0 * W[d] * l.cu;
                        let a = self.f[id * Q + ib];
                        let q = l.q;
                        let v = if q < 0.5 && l.far != u32::MAX {
                            2.0 * q * a
                                + (1.0 - 2.0 * q) * self.f[l.far as usize * Q + l.far_dir as usize]
                                + mv
                        } else if q < 0.5 {
                            a + mv
                        } else {
                            (a + (2.0 * q - 1.0) * self.f[id * Q + d] + mv) / (2.0 * q)
                        };
                        gi[d] = v;
                        if l.upper {
                            // Momentum given to the wall: (a + v) along c_ib = -c_d.
                            force -= (a + v) * C[d][2] as f64;
                        }
                    }
                    // Moments and TRT collision (quadratic equilibrium).
                    let rho: f64 = gi.iter().sum();
                    let mut jm = [0.0; 3];
                    let mut d = 1;
                    while d < Q {
                        let df = gi[d] - gi[d + 1];
                        jm[0] += C[d][0] as f64 * df;
                        jm[1] += C[d][1] as f64 * df;
                        jm[2] += C[d][2] as f64 * df;
                        d += 2;
                    }
                    let u = [jm[0] / rho, jm[1] / rho, jm[2] / rho];
                    let usq = 1.5 * (u[0] * u[0] + u[1] * u[1] + u[2] * u[2]);
                    let base = id * Q;
                    self.g[base] = gi[0] - op * (gi[0] - W[0] * rho * (1.0 - usq));
                    let mut d = 1;
                    while d < Q {
                        let cu =
                            C[d][0] as f64 * u[0] + C[d][1] as f64 * u[1] + C[d][2] as f64 * u[2];
                        let eqp = W[d] * rho * (1.0 + 4.5 * cu * cu - usq);
                        let eqm = W[d] * rho * 3.0 * cu;
                        let fp = 0.5 * (gi[d] + gi[d + 1]);
                        let fm = 0.5 * (gi[d] - gi[d + 1]);
                        let dp = op * (fp - eqp);
                        let dm = om * (fm - eqm);
                        self.g[base + d] = gi[d] - dp - dm;
                        self.g[base + d + 1] = gi[d + 1] - dp + dm;
                        d += 2;
                    }
                    self.rho[id] = rho;
                    self.u[id] = u;
                }
            }
        }
        std::mem::swap(&mut self.f, &mut self.g);
        self.force_z = force;
    }

    /// Fluid velocity at node `(i, j, k)` (possibly one outside the box, mirrored).
    #[inline]
    fn node_velocity(&self, ijk: [i64; 3]) -> [f64; 3] {
        let mut m = [0usize; 3];
        let mut sign = [1.0; 3];
        for a in 0..3 {
            let (v, fl) = Self::mirror(ijk[a], self.n[a]);
            m[a] = v;
            if fl {
                sign[a] = -1.0;
            }
        }
        let u = self.u[self.index(m[0], m[1], m[2])];
        [u[0] * sign[0], u[1] * sign[1], u[2] * sign[2]]
    }

    /// Fluid velocity (lattice units) at a point `p` of the whole space (origin at the
    /// midpoint of the line of centres, z along it): trilinear interpolation of the node
    /// velocities, nodes inside a sphere carrying its velocity; mirrored into the octant.
    pub fn velocity(&self, p: [f64; 3]) -> [f64; 3] {
        let mut sign = [1.0; 3];
        let mut q = [0.0; 3];
        for a in 0..3 {
            if p[a] < 0.0 {
                sign[a] = -1.0;
            }
            // Stay inside the box (and one node beyond, by the mirror).
            q[a] = p[a].abs().min(self.n[a] as f64 - 1e-9);
        }
        let mut base = [0i64; 3];
        let mut t = [0.0; 3];
        for a in 0..3 {
            let fx = q[a] - 0.5;
            let b = fx.floor();
            base[a] = b as i64;
            t[a] = fx - b;
        }
        let mut u = [0.0; 3];
        for dk in 0..2 {
            for dj in 0..2 {
                for di in 0..2 {
                    let w = (if di == 1 { t[0] } else { 1.0 - t[0] })
                        * (if dj == 1 { t[1] } else { 1.0 - t[1] })
                        * (if dk == 1 { t[2] } else { 1.0 - t[2] });
                    if w == 0.0 {
                        continue;
                    }
                    let v = self.node_velocity([base[0] + di, base[1] + dj, base[2] + dk]);
                    for a in 0..3 {
                        u[a] += w * v[a];
                    }
                }
            }
        }
        [u[0] * sign[0], u[1] * sign[1], u[2] * sign[2]]
    }

    /// Local gap (lattice units) between the true sphere surfaces at radial distance `r` from
    /// the line of centres: `h0 + 2 (R - sqrt(R^2 - r^2))` (infinite beyond `R`).
    pub fn local_gap(&self, r: f64) -> f64 {
        sphere_gap(self.radius, self.gap, r)
    }

    /// Volume flux (lattice units) out through the cylinder of radius `r` across the gap (the
    /// flux of the lubrication theory, and of mass conservation, is `-pi r^2 dh0/dt`): for
    /// `nphi` angles in the quadrant, the flux density `int u_r dz` between the sphere surfaces
    /// of the four node columns around the point, each integrated by the trapezoidal rule over
    /// its fluid nodes with `u_r = 0` on the surface (the spheres translate along z), then
    /// interpolated bilinearly.
    pub fn radial_flux(&self, r: f64, nphi: usize) -> f64 {
        let mut sum = 0.0;
        for a in 0..nphi {
            let phi = 0.5 * PI * (a as f64 + 0.5) / nphi as f64;
            let e = [phi.cos(), phi.sin()];
            let p = [r * e[0], r * e[1]];
            let mut base = [0i64; 2];
            let mut t = [0.0; 2];
            for d in 0..2 {
                let fx = p[d] - 0.5;
                base[d] = fx.floor() as i64;
                t[d] = fx - fx.floor();
            }
            let mut q = 0.0;
            for dj in 0..2 {
                for di in 0..2 {
                    let w = (if di == 1 { t[0] } else { 1.0 - t[0] })
                        * (if dj == 1 { t[1] } else { 1.0 - t[1] });
                    let (ci, cj) = (base[0] + di, base[1] + dj);
                    let (xc, yc) = (ci as f64 + 0.5, cj as f64 + 0.5);
                    let zw = 0.5 * self.local_gap((xc * xc + yc * yc).sqrt());
                    let ur = |k: i64| {
                        let u = self.node_velocity([ci, cj, k]);
                        u[0] * e[0] + u[1] * e[1]
                    };
                    // Half column 0 <= z <= zw: the nodes below the surface, their mirror
                    // image at -z0 and the surface (u_r = 0); piecewise quadratic through
                    // three neighbouring points.
                    let mut pts = vec![(-0.5, ur(0))];
                    let mut kk = 0i64;
                    while (kk as f64 + 0.5) < zw {
                        pts.push((kk as f64 + 0.5, ur(kk)));
                        kk += 1;
                    }
                    pts.push((zw, 0.0));
                    let mut col = 0.0;
                    // [0, z0] with the first three points; [p_j, p_j+1] with p_j-1, p_j, p_j+1.
                    if pts.len() >= 3 {
                        col += quadratic_integral(&pts[0..3], 0.0, pts[1].0);
                        for jj in 1..pts.len() - 1 {
                            col +=
                                quadratic_integral(&pts[jj - 1..jj + 2], pts[jj].0, pts[jj + 1].0);
                        }
                    }
                    q += w * 2.0 * col;
                }
            }
            sum += q;
        }
        2.0 * PI * r * sum / nphi as f64
    }
}

/// Integral over `[a, b]` of the quadratic through three points `(z, u)` (two-point Gauss,
/// exact for a quadratic).
fn quadratic_integral(p: &[(f64, f64)], a: f64, b: f64) -> f64 {
    let lag = |z: f64| {
        let mut s = 0.0;
        for i in 0..3 {
            let mut l = p[i].1;
            for j in 0..3 {
                if i != j {
                    l *= (z - p[j].0) / (p[i].0 - p[j].0);
                }
            }
            s += l;
        }
        s
    };
    let (m, h) = (0.5 * (a + b), 0.5 * (b - a) / 3f64.sqrt());
    (b - a) * 0.5 * (lag(m - h) + lag(m + h))
}

/// Local gap between two spheres of radius `big_r` at centre gap `h0`, at radial distance `r`
/// from their line of centres (any consistent length unit); infinite for `r >= big_r`.
pub fn sphere_gap(big_r: f64, h0: f64, r: f64) -> f64 {
    if r >= big_r {
        f64::INFINITY
    } else {
        h0 + 2.0 * (big_r - (big_r * big_r - r * r).sqrt())
    }
}

/// Volume the aggregate centres can occupy when the centre gap equals `x`, within radius
/// `r_s`, between true spheres of radius `big_r`: `int_0^r_s 2 (R - sqrt(R^2 - r^2)) 2 pi r dr`
/// (any consistent length unit). Its paraboloid approximation is `pi r_s^4 / (2R)`.
pub fn sphere_start_volume(big_r: f64, r_s: f64) -> f64 {
    let s = (big_r * big_r - r_s * r_s).max(0.0).sqrt();
    4.0 * PI * (big_r.powi(3) / 6.0 - big_r * s * s / 2.0 + s.powi(3) / 3.0)
}

/// The no-displacement limit of `P_S` (tracers that do not move) with the true sphere surfaces:
/// `(1 - h_f/x)^2 (1 - (x - h_f)/(3R))`, against `(1 - h_f/x)^2` of the paraboloidal gap.
pub fn sphere_geometric_limit(big_r: f64, x: f64, h_f: f64) -> f64 {
    if h_f >= x {
        return 0.0;
    }
    (1.0 - h_f / x).powi(2) * (1.0 - (x - h_f) / (3.0 * big_r))
}

#[inline]
fn feq(d: usize, rho: f64, u: [f64; 3]) -> f64 {
    let c = C[d];
    let cu = c[0] as f64 * u[0] + c[1] as f64 * u[1] + c[2] as f64 * u[2];
    let usq = u[0] * u[0] + u[1] * u[1] + u[2] * u[2];
    W[d] * rho * (1.0 + 3.0 * cu + 4.5 * cu * cu - 1.5 * usq)
}
