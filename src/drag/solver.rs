//! The stream-and-collide loop: D3Q19 TRT, halfway bounce-back, momentum exchange.
//!
//! Layout and streaming, chosen for memory bandwidth:
//! - structure of arrays, `f[base + i * stride + cell]`, x fastest, so each direction streams through
//!   contiguous memory;
//! - in-place streaming with the AA pattern (Bailey et al. 2009): one array, each step reads and
//!   writes every population once (19 loads + 19 stores per cell update: 152 B in f32, 304 B in
//!   f64). An even step is purely local (read `f_i(x)`, write the post-collision value to slot
//!   `opp(i)` of the same cell); an odd step reads `f_i` from slot `opp(i)` of `x - c_i` and writes
//!   to slot `i` of `x + c_i`. Every location is read and written by the same cell in a step, so
//!   the update is race-free in any order and bitwise independent of the thread count;
//! - halfway bounce-back folds into the AA pattern: a population that would come from (go to) a
//!   solid cell is read from (written to) the cell's own opposite slot;
//! - populations are stored shifted (`f - w`), in f32 or f64 ([`Precision`]); the collision runs
//!   in the storage's own arithmetic (f32 for f32: twice the SIMD width, K within 6e-6 of f64,
//!   `comminute bench drag --parts precision`; [`Precision::Mixed`] collides f32 storage in f64);
//!   the momentum-exchange force, the wall interpolation and the velocity sums are f64, reduced
//!   per z-plane in a fixed order;
//! - directions are `stride` elements apart, padded so that the 19 streams do not alias modulo
//!   4 KiB, and the array is 64-byte aligned;
//! - interior rows go through batches of 16 (f32) or 8 (f64) cells along x: contiguous loads and
//!   stores (across the periodic edge of the row by a block plus one cell), the collision
//!   vectorised across the cells with every direction a compile-time constant; a batch that
//!   holds a wall or solid cell, and the rest of a row, go cell by cell;
//! - the box is dense, but solid cells are skipped (they cost one flag byte each);
//! - one contiguous slab of z-planes per rayon thread, so each thread streams its own part of
//!   every direction array; no allocation inside the time-step loop.
//!
//! Forcing is Guo's (see [`super::collision`]); the slow mean-flow mode of the periodic box is
//! removed by an Aitken rescaling of the field ([`MeanFlowExtrapolation`], about 1.5x fewer steps
//! on aggregates, same steady state); the steady state is declared when the relative
//! change of the momentum-exchange drag and of the superficial velocity between two checks are
//! both below the tolerance.

use super::steady::show_progress;
pub use super::steady::{convergence_bar, solve, MeanFlowExtrapolation, RunParams, RunResult};
pub use super::storage::{F32Wide, Precision, Storage};
pub use super::wall_link::Boundary;

use super::collision::{Real, Trt, TrtLanes};
use super::geometry::Dims;
use super::lattice::{C, OPP, Q};
use super::rows::{load_row, store_row};
use super::wall_link::{far_weight, interpolated};
use crate::error::{Error, Result};
use crate::par::SyncPtr;
use rayon::prelude::*;
use std::time::Instant;

const FLUID: u8 = 0;
const BOUNDARY: u8 = 1;
const SOLID: u8 = 2;

/// A D3Q19 lattice with its populations, flags and collision operator.
pub struct Lattice<T: Storage> {
    dims: Dims,
    /// Populations: direction `i` of cell `c` at `f[base + i * stride + c]`.
    f: Vec<T>,
    /// First element of direction 0 (64-byte aligned).
    base: usize,
    /// Elements between two directions: the cell count rounded up so that consecutive
    /// directions start 192 B apart modulo 4 KiB (no 4K aliasing between the 19 streams).
    stride: usize,
    kind: Vec<u8>,
    trt: Trt,
    lanes: TrtLanes<T::Real>,
    fluid_cells: usize,
    /// Per boundary cell: wall fractions for interpolated bounce-back (empty: halfway).
    q: Vec<[f32; Q]>,
    /// Per cell: index into `q` (boundary cells only).
    qindex: Vec<u32>,
    boundary: Boundary,
    /// Boundary cells (aligned with `q`).
    bcells: Vec<usize>,
    /// Per boundary cell: the populations that arrived in this step (the lagged `f*_i(x - c_i)`).
    lag: Vec<[f64; Q]>,
    /// Per z-plane sums: force (3), velocity (3).
    partials: Vec<[f64; 6]>,
    /// Boundary cells in index order (all wall treatments).
    wall_cells: Vec<usize>,
    /// Per cell: index into `wall_cells` (boundary cells only, else `u32::MAX`).
    windex: Vec<u32>,
    /// Per boundary cell: its momentum-exchange force in the last recording step and where it
    /// acts relative to the cell centre (mean wall point of its links, weighted by |force|).
    wall_force: Vec<[[f64; 3]; 2]>,
}

/// Cells ahead of the batch that [`Sweep::batch`] prefetches in every direction's stream.
const PREFETCH_CELLS: usize = 64;

/// What one sweep (one time step) over the planes needs, shared by the threads.
struct Sweep<'a, T: Storage, const L: usize> {
    d: Dims,
    /// Direction 0 of cell 0; direction `i` of cell `c` at `ptr + i * n + c`.
    ptr: SyncPtr<T>,
    /// Stride between directions (elements).
    n: usize,
    kind: &'a [u8],
    lanes: &'a TrtLanes<T::Real>,
    qtab: &'a [[f32; Q]],
    qindex: &'a [u32],
    boundary: Boundary,
    lagp: SyncPtr<[f64; Q]>,
    odd: bool,
    measure: bool,
    /// Write each boundary cell's momentum-exchange force to `wallp[windex[cell]]`.
    record: bool,
    windex: &'a [u32],
    wallp: SyncPtr<[[f64; 3]; 2]>,
}

impl<T: Storage, const L: usize> Sweep<'_, T, L> {
    /// Updates the cells of plane `z`; returns its force (3) and velocity (3) sums.
    fn plane(&self, z: usize) -> [f64; 6] {
        let d = self.d;
        let plane = d.nx * d.ny;
        let mut acc = [0.0f64; 6];
        let zo = [
            ((z + d.nz - 1) % d.nz) * plane,
            z * plane,
            ((z + 1) % d.nz) * plane,
        ];
        for y in 0..d.ny {
            let yo = [
                ((y + d.ny - 1) % d.ny) * d.nx,
                y * d.nx,
                ((y + 1) % d.ny) * d.nx,
            ];
            let row = zo[1] + yo[1];
            let mut x = 0;
            // Batches of L cells along x; a batch with no wall cell goes through the
            // vectorised path (periodic wrap in x handled by the row copies), any other batch
            // and the rest of the row cell by cell.
            while x + L <= d.nx {
                if self.kind[row + x..row + x + L].iter().all(|&k| k == FLUID) {
                    self.batch(x, &zo, &yo, &mut acc);
                } else {
                    for xx in x..x + L {
                        self.cell(xx, &zo, &yo, &mut acc);
                    }
                }
                x += L;
            }
            for xx in x..d.nx {
                self.cell(xx, &zo, &yo, &mut acc);
            }
        }
        acc
    }

    /// L fluid cells without a wall neighbour, `x .. x + L` of the row `zo[1] + yo[1]`.
    #[inline(always)]
    fn batch(&self, x: usize, zo: &[usize; 3], yo: &[usize; 3], acc: &mut [f64; 6]) {
        let (n, nx) = (self.n, self.d.nx);
        let row = zo[1] + yo[1];
        let mut fb = [[T::Real::default(); L]; Q];
        // SAFETY: every row offset + nx <= cells <= n; each direction's block is in bounds. The
        // cells own the slots they read and write (module docs): no race with other threads.
        unsafe {
            for i in 0..Q {
                let c = C[i];
                // Software prefetch PREFETCH_CELLS ahead in each of the 19 streams: more streams
                // than the hardware prefetcher follows. The slots written are among those read.
                #[cfg(target_arch = "x86_64")]
                {
                    let ahead = x + PREFETCH_CELLS;
                    if ahead < nx {
                        let src = if self.odd {
                            OPP[i] * n + zo[(1 - c[2]) as usize] + yo[(1 - c[1]) as usize]
                        } else {
                            i * n + row
                        };
                        use std::arch::x86_64::{_mm_prefetch, _MM_HINT_T0};
                        _mm_prefetch::<_MM_HINT_T0>(self.ptr.get().add(src + ahead) as *const i8);
                    }
                }
                if self.odd {
                    let src = OPP[i] * n + zo[(1 - c[2]) as usize] + yo[(1 - c[1]) as usize];
                    load_row(
                        self.ptr.get(),
                        src,
                        x as isize - c[0] as isize,
                        nx,
                        &mut fb[i],
                    );
                } else {
                    load_row(self.ptr.get(), i * n + row, x as isize, nx, &mut fb[i]);
                }
            }
        }
        let mut u = [[T::Real::default(); L]; 3];
        self.lanes.collide(&mut fb, &mut u);
        if self.measure {
            for a in 0..3 {
                for l in 0..L {
                    acc[3 + a] += u[a][l].wide();
                }
            }
        }
        // SAFETY: as above.
        unsafe {
            for i in 0..Q {
                let c = C[i];
                if self.odd {
                    let dst = i * n + zo[(1 + c[2]) as usize] + yo[(1 + c[1]) as usize];
                    store_row(self.ptr.get(), dst, x as isize + c[0] as isize, nx, &fb[i]);
                } else {
                    store_row(self.ptr.get(), OPP[i] * n + row, x as isize, nx, &fb[i]);
                }
            }
        }
    }

    /// One cell (any kind) of the row `zo[1] + yo[1]`.
    #[inline(always)]
    fn cell(&self, x: usize, zo: &[usize; 3], yo: &[usize; 3], acc: &mut [f64; 6]) {
        let d = self.d;
        let n = self.n;
        let kind = self.kind;
        let ptr = self.ptr;
        let odd = self.odd;
        let idx = zo[1] + yo[1] + x;
        let k = kind[idx];
        if k == SOLID {
            return;
        }
        let xo = [(x + d.nx - 1) % d.nx, x, (x + 1) % d.nx];
        let mut up = [0usize; Q];
        let mut down = [0usize; Q];
        for i in 0..Q {
            let c = C[i];
            up[i] = zo[(1 + c[2]) as usize] + yo[(1 + c[1]) as usize] + xo[(1 + c[0]) as usize];
            down[i] = zo[(1 - c[2]) as usize] + yo[(1 - c[1]) as usize] + xo[(1 - c[0]) as usize];
        }
        let mut f = [[T::Real::default(); 1]; Q];
        // SAFETY: all indices are < n. In an even step the cell owns its own 19 slots; in an
        // odd step it owns slot (opp(i), x - c_i) for reading and slot (i, x + c_i) for writing,
        // or its own slot (i) / (opp(i)) where that neighbour is solid (module docs). No two
        // cells touch the same location.
        unsafe {
            if !odd {
                for (i, fi) in f.iter_mut().enumerate() {
                    fi[0] = (*ptr.get().add(i * n + idx)).get();
                }
            } else if k == FLUID {
                for (i, fi) in f.iter_mut().enumerate() {
                    fi[0] = (*ptr.get().add(OPP[i] * n + down[i])).get();
                }
            } else {
                for (i, fi) in f.iter_mut().enumerate() {
                    fi[0] = if kind[down[i]] == SOLID {
                        (*ptr.get().add(i * n + idx)).get()
                    } else {
                        (*ptr.get().add(OPP[i] * n + down[i])).get()
                    };
                }
            }
        }
        let pre = f;
        let mut u = [[T::Real::default(); 1]; 3];
        self.lanes.collide(&mut f, &mut u);
        if self.measure {
            for a in 0..3 {
                acc[3 + a] += u[a][0].wide();
            }
        }
        if k == FLUID {
            // SAFETY: as above.
            unsafe {
                if odd {
                    for i in 0..Q {
                        *ptr.get().add(i * n + up[i]) = T::put(f[i][0]);
                    }
                } else {
                    for i in 0..Q {
                        *ptr.get().add(OPP[i] * n + idx) = T::put(f[i][0]);
                    }
                }
            }
            return;
        }
        // A cell next to a wall: the populations going into solid cells come back (halfway or
        // interpolated) into the cell's own opposite slot; wall arithmetic in f64.
        let pre: [f64; Q] = std::array::from_fn(|i| pre[i][0].wide());
        let f: [f64; Q] = std::array::from_fn(|i| f[i][0].wide());
        let qs = if self.qtab.is_empty() {
            None
        } else {
            let qi = self.qindex[idx] as usize;
            // SAFETY: entry qi belongs to this cell alone.
            unsafe { *self.lagp.get().add(qi) = pre };
            Some(&self.qtab[qi])
        };
        let mut out = f;
        let mut own = [0.0f64; 3];
        // Where the force acts: the wall points x + q c_i of the links, weighted by |force|.
        let mut at = [0.0f64; 3];
        let mut wsum = 0.0;
        for i in 1..Q {
            if kind[up[i]] != SOLID {
                continue;
            }
            if let Some(qs) = qs {
                out[i] = interpolated(
                    self.boundary,
                    i,
                    qs[i] as f64,
                    &f,
                    &pre,
                    kind[down[i]] != SOLID,
                );
            }
            if self.measure {
                let m = f[i] + out[i];
                own[0] += m * C[i][0] as f64;
                own[1] += m * C[i][1] as f64;
                own[2] += m * C[i][2] as f64;
                if self.record {
                    let q = qs.map_or(0.5, |qs| qs[i] as f64);
                    let w = m.abs();
                    for a in 0..3 {
                        at[a] += w * q * C[i][a] as f64;
                    }
                    wsum += w;
                }
            }
        }
        if self.measure {
            for a in 0..3 {
                acc[a] += own[a];
            }
            if self.record {
                let off = at.map(|v| if wsum > 0.0 { v / wsum } else { 0.0 });
                // SAFETY: entry windex[idx] belongs to this cell alone.
                unsafe { *self.wallp.get().add(self.windex[idx] as usize) = [own, off] };
            }
        }
        // SAFETY: as above.
        unsafe {
            for i in 0..Q {
                let to_wall = kind[up[i]] == SOLID;
                let slot = if !odd || to_wall {
                    OPP[i] * n + idx
                } else {
                    i * n + up[i]
                };
                *ptr.get().add(slot) = T::store(if to_wall { out[i] } else { f[i] });
            }
        }
    }
}

impl<T: Storage> Lattice<T> {
    /// A lattice at rest with the given solid cells, driven by `force` per fluid cell; with
    /// `walls` (from [`super::geometry::wall_fractions`]) interpolated bounce-back, else halfway.
    pub fn new(
        dims: Dims,
        solid: &[bool],
        walls: Option<&[(usize, [f32; Q])]>,
        boundary: Boundary,
        tau: f64,
        lambda: f64,
        force: [f64; 3],
    ) -> Result<Self> {
        if solid.len() != dims.cells() {
            return Err(Error::Internal("solid mask size".into()));
        }
        if dims.nx < 2 || dims.ny < 2 || dims.nz < 2 {
            return Err(Error::input(format!(
                "box {}x{}x{}: need at least 2 cells per side",
                dims.nx, dims.ny, dims.nz
            )));
        }
        let n = dims.cells();
        let mut kind = vec![FLUID; n];
        let mut fluid_cells = 0;
        for z in 0..dims.nz {
            for y in 0..dims.ny {
                for x in 0..dims.nx {
                    let idx = dims.index(x, y, z);
                    if solid[idx] {
                        kind[idx] = SOLID;
                        continue;
                    }
                    fluid_cells += 1;
                    for c in C.iter().skip(1) {
                        let w = |v: usize, d: i32, m: usize| {
                            (v as i64 + d as i64).rem_euclid(m as i64) as usize
                        };
                        let nb = dims.index(
                            w(x, c[0], dims.nx),
                            w(y, c[1], dims.ny),
                            w(z, c[2], dims.nz),
                        );
                        if solid[nb] {
                            kind[idx] = BOUNDARY;
                        }
                    }
                }
            }
        }
        if fluid_cells == 0 {
            return Err(Error::input("the box has no fluid cell (object fills it)"));
        }
        let mut q = Vec::new();
        let mut qindex = Vec::new();
        let mut bcells = Vec::new();
        if let Some(w) = walls {
            qindex = vec![u32::MAX; n];
            for (cell, qs) in w {
                if kind[*cell] == BOUNDARY {
                    qindex[*cell] = q.len() as u32;
                    q.push(*qs);
                    bcells.push(*cell);
                }
            }
            for (idx, k) in kind.iter().enumerate() {
                if *k == BOUNDARY && qindex[idx] == u32::MAX {
                    return Err(Error::Internal(
                        "boundary cell without wall fractions".into(),
                    ));
                }
            }
        }
        let mut windex = vec![u32::MAX; n];
        let mut wall_cells = Vec::new();
        for (idx, k) in kind.iter().enumerate() {
            if *k == BOUNDARY {
                windex[idx] = wall_cells.len() as u32;
                wall_cells.push(idx);
            }
        }
        let stride = (n * T::BYTES).div_ceil(4096) * 4096 / T::BYTES + 192 / T::BYTES;
        let f = vec![T::default(); Q * stride + 64 / T::BYTES];
        let base = f.as_ptr().align_offset(64).min(64 / T::BYTES);
        let trt = Trt::new(tau, lambda, force);
        Ok(Lattice {
            dims,
            f,
            base,
            stride,
            kind,
            lanes: TrtLanes::new(&trt),
            trt,
            fluid_cells,
            q,
            qindex,
            boundary,
            lag: vec![[0.0; Q]; bcells.len()],
            bcells,
            partials: vec![[0.0; 6]; dims.nz],
            wall_force: vec![[[0.0; 3]; 2]; wall_cells.len()],
            wall_cells,
            windex,
        })
    }

    /// Fluid cells.
    pub fn fluid_cells(&self) -> usize {
        self.fluid_cells
    }

    /// One time step. Even steps (`odd == false`) are local; odd steps stream through the
    /// neighbours. With `measure`, returns the force by momentum exchange and the velocity sum
    /// over the fluid cells; otherwise zeros.
    pub fn step(&mut self, odd: bool, measure: bool) -> ([f64; 3], [f64; 3]) {
        self.step_inner(odd, measure, false)
    }

    fn step_inner(&mut self, odd: bool, measure: bool, record: bool) -> ([f64; 3], [f64; 3]) {
        match T::LANES {
            16 => self.sweep::<16>(odd, measure, record),
            _ => self.sweep::<8>(odd, measure, record),
        }
        if !self.q.is_empty() {
            self.correct(odd);
        }
        if !measure {
            return ([0.0; 3], [0.0; 3]);
        }
        let mut force = [0.0; 3];
        let mut u = [0.0; 3];
        for p in &self.partials {
            for a in 0..3 {
                force[a] += p[a];
                u[a] += p[3 + a];
            }
        }
        (force, u)
    }

    /// The stream-collide sweep over all planes: one contiguous slab of z-planes per thread
    /// (each thread streams through its own part of every direction array), per-plane sums.
    fn sweep<const L: usize>(&mut self, odd: bool, measure: bool, record: bool) {
        let sweep = Sweep::<T, L> {
            d: self.dims,
            // Shared by the z-plane tasks: the AA pattern writes every location from exactly one
            // cell per step (module docs), so their writes are disjoint.
            // SAFETY: `base + Q * stride <= f.len()` by construction in `new`.
            ptr: SyncPtr(unsafe { self.f.as_mut_ptr().add(self.base) }),
            n: self.stride,
            kind: &self.kind,
            lanes: &self.lanes,
            qtab: &self.q,
            qindex: &self.qindex,
            boundary: self.boundary,
            lagp: SyncPtr(self.lag.as_mut_ptr()),
            odd,
            measure,
            record,
            windex: &self.windex,
            wallp: SyncPtr(self.wall_force.as_mut_ptr()),
        };
        let nz = self.dims.nz;
        let slab = nz.div_ceil(rayon::current_num_threads().max(1)).max(1);
        self.partials
            .par_chunks_mut(slab)
            .enumerate()
            .for_each(|(s, parts)| {
                for (k, part) in parts.iter_mut().enumerate() {
                    *part = sweep.plane(s * slab + k);
                }
            });
    }

    /// Replaces, in the wall populations just written, the lagged `f*_i(x - c_i)` by the value of
    /// this step, now in memory: slot `(opp(i), x - c_i)` after an even step, `(i, x)` after an
    /// odd one. So the interpolation is the original non-lagged scheme. Race-free: the slots read
    /// (those of links whose far end is fluid) are never among the slots written (those whose
    /// far end is solid).
    fn correct(&mut self, odd: bool) {
        let d = self.dims;
        let n = self.stride;
        // SAFETY: `base + Q * stride <= f.len()` by construction in `new`.
        let ptr = SyncPtr(unsafe { self.f.as_mut_ptr().add(self.base) });
        let kind = &self.kind;
        let boundary = self.boundary;
        let q = &self.q;
        let lag = &self.lag;
        self.bcells.par_iter().enumerate().for_each(|(b, &idx)| {
            let x = idx % d.nx;
            let y = (idx / d.nx) % d.ny;
            let z = idx / (d.nx * d.ny);
            let wrap =
                |v: usize, c: i32, m: usize| (v as i64 + c as i64).rem_euclid(m as i64) as usize;
            for i in 1..Q {
                let c = C[i];
                let up = d.index(
                    wrap(x, c[0], d.nx),
                    wrap(y, c[1], d.ny),
                    wrap(z, c[2], d.nz),
                );
                if kind[up] != SOLID {
                    continue;
                }
                let down = d.index(
                    wrap(x, -c[0], d.nx),
                    wrap(y, -c[1], d.ny),
                    wrap(z, -c[2], d.nz),
                );
                let w = far_weight(boundary, q[b][i] as f64, kind[down] != SOLID);
                if w == 0.0 {
                    continue;
                }
                // SAFETY: indices < n; see the doc comment for the absence of races.
                unsafe {
                    let now = if odd {
                        (*ptr.get().add(i * n + idx)).load()
                    } else {
                        (*ptr.get().add(OPP[i] * n + down)).load()
                    };
                    let slot = ptr.get().add(OPP[i] * n + idx);
                    *slot = T::store((*slot).load() + w * (now - lag[b][i]));
                }
            }
        });
    }

    /// Multiplies the deviation from rest of every fluid population (`f_i - w_i`, which is what
    /// is stored) and of the lagged wall values by `factor`. In creeping flow the lattice update
    /// is linear in that deviation apart from the constant body-force source, so a quasi-steady
    /// field `a u_inf(x)` becomes `u_inf(x)` with the right stresses and density. Called between
    /// an odd and an even step.
    fn scale_deviation(&mut self, factor: f64) {
        let n = self.stride;
        let f = &mut self.f[self.base..];
        for (idx, k) in self.kind.iter().enumerate() {
            if *k == SOLID {
                continue;
            }
            for i in 0..Q {
                let slot = &mut f[i * n + idx];
                *slot = T::store(slot.load() * factor);
            }
        }
        for l in self.lag.iter_mut().flatten() {
            *l *= factor;
        }
    }

    /// Runs to the steady state (or `max_steps`).
    pub fn run(&mut self, p: &RunParams) -> RunResult {
        let d = self.dims;
        let longest = d.nx.max(d.ny).max(d.nz);
        let mut check = if p.check_every == 0 {
            longest.max(16)
        } else {
            p.check_every
        };
        check += check % 2;
        let fmag = self.trt.force.iter().map(|v| v * v).sum::<f64>().sqrt();
        let dir: [f64; 3] = std::array::from_fn(|a| self.trt.force[a] / fmag);
        let proj = |v: [f64; 3]| v[0] * dir[0] + v[1] * dir[1] + v[2] * dir[2];
        let t0 = Instant::now();
        let mut steps = 0;
        let mut prev: Option<(f64, f64)> = None;
        let mut last_change = f64::INFINITY;
        let mut converged = false;
        let mut force = [0.0; 3];
        let mut usum = [0.0; 3];
        let mut mean_flow = MeanFlowExtrapolation::default();
        let mut shifts = 0;
        while steps < p.max_steps {
            for _ in 0..(check / 2 - 1) {
                self.step(false, false);
                self.step(true, false);
            }
            let (fo, us) = self.step(false, true);
            self.step(true, false);
            steps += check;
            force = fo;
            usum = us;
            let now = (proj(fo), proj(us));
            if !now.0.is_finite() || !now.1.is_finite() {
                last_change = f64::NAN;
                break;
            }
            if let Some(pr) = prev {
                let cf = ((now.0 - pr.0) / now.0).abs();
                let cu = ((now.1 - pr.1) / now.1).abs();
                last_change = cf.max(cu);
                show_progress(
                    &p.progress,
                    last_change,
                    p.tolerance,
                    steps,
                    t0,
                    self.fluid_cells,
                );
                if last_change < p.tolerance {
                    converged = true;
                    break;
                }
            }
            prev = Some(now);
            if p.accelerate {
                if let Some(factor) = mean_flow.push(now.1, p.tolerance) {
                    self.scale_deviation(factor);
                    shifts += 1;
                    // The criterion restarts: two checks after the rescaling are needed.
                    prev = None;
                }
            }
        }
        // One more (steady) step pair, recording the force of every boundary cell.
        self.step_inner(false, true, true);
        self.step(true, false);
        steps += 2;
        let wall_forces = self
            .wall_cells
            .iter()
            .zip(&self.wall_force)
            .map(|(&idx, f)| {
                let x = idx % d.nx;
                let y = (idx / d.nx) % d.ny;
                let z = idx / (d.nx * d.ny);
                let o = f[1];
                ([x as f64 + o[0], y as f64 + o[1], z as f64 + o[2]], f[0])
            })
            .collect();
        let wall = t0.elapsed().as_secs_f64();
        let cells = d.cells();
        RunResult {
            force_me: force,
            force_body: std::array::from_fn(|a| self.trt.force[a] * self.fluid_cells as f64),
            u_superficial: std::array::from_fn(|a| usum[a] / cells as f64),
            steps,
            converged,
            last_change,
            mean_flow_shifts: shifts,
            fluid_cells: self.fluid_cells,
            cells,
            wall_seconds: wall,
            mlups: (self.fluid_cells as f64 * steps as f64) / wall.max(1e-9) / 1e6,
            wall_forces,
        }
    }
}
