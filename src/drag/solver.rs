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

use super::collision::{Real, Trt, TrtLanes, MAGIC_LAMBDA};
use super::geometry::Dims;
use super::lattice::{C, OPP, Q};
use crate::error::{Error, Result};
use crate::par::SyncPtr;
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

const FLUID: u8 = 0;
const BOUNDARY: u8 = 1;
const SOLID: u8 = 2;

/// Storage type of the populations, with the arithmetic type of its collision.
pub trait Storage: Copy + Send + Sync + Default + 'static {
    /// Bytes per population.
    const BYTES: usize;
    /// Cells per vectorised batch along x (two 256-bit vectors of `Real`).
    const LANES: usize;
    /// Arithmetic type of the collision.
    type Real: Real;
    /// Widens to f64 (wall interpolation, sums).
    fn load(self) -> f64;
    /// Narrows from f64.
    fn store(v: f64) -> Self;
    /// Converts to the collision arithmetic type.
    fn get(self) -> Self::Real;
    /// Converts from the collision arithmetic type.
    fn put(v: Self::Real) -> Self;
}

impl Storage for f32 {
    const BYTES: usize = 4;
    const LANES: usize = 16;
    type Real = f32;
    #[inline(always)]
    fn load(self) -> f64 {
        self as f64
    }
    #[inline(always)]
    fn store(v: f64) -> Self {
        v as f32
    }
    #[inline(always)]
    fn get(self) -> f32 {
        self
    }
    #[inline(always)]
    fn put(v: f32) -> Self {
        v
    }
}

impl Storage for f64 {
    const BYTES: usize = 8;
    const LANES: usize = 8;
    type Real = f64;
    #[inline(always)]
    fn load(self) -> f64 {
        self
    }
    #[inline(always)]
    fn store(v: f64) -> Self {
        v
    }
    #[inline(always)]
    fn get(self) -> f64 {
        self
    }
    #[inline(always)]
    fn put(v: f64) -> Self {
        v
    }
}

/// An f32 population collided in f64 arithmetic ([`Precision::Mixed`]).
#[derive(Debug, Clone, Copy, Default, PartialEq)]
#[repr(transparent)]
pub struct F32Wide(pub f32);

impl Storage for F32Wide {
    const BYTES: usize = 4;
    const LANES: usize = 8;
    type Real = f64;
    #[inline(always)]
    fn load(self) -> f64 {
        self.0 as f64
    }
    #[inline(always)]
    fn store(v: f64) -> Self {
        F32Wide(v as f32)
    }
    #[inline(always)]
    fn get(self) -> f64 {
        self.0 as f64
    }
    #[inline(always)]
    fn put(v: f64) -> Self {
        F32Wide(v as f32)
    }
}

/// Storage precision of the lattice populations (and arithmetic of the collision).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Precision {
    /// 4 bytes per population (152 B per cell update), collision in f32 arithmetic.
    F32,
    /// 8 bytes per population (304 B per cell update), collision in f64.
    F64,
    /// 4 bytes per population, collision in f64 arithmetic (slower; kept to measure what the
    /// f32 arithmetic costs in accuracy).
    Mixed,
}

impl Precision {
    /// Bytes moved per cell update with in-place streaming (19 loads and 19 stores).
    pub fn bytes_per_update(self) -> usize {
        match self {
            Precision::F32 | Precision::Mixed => 152,
            Precision::F64 => 304,
        }
    }
}

/// Settings of a steady-state run.
#[derive(Debug, Clone)]
pub struct RunParams {
    /// Symmetric relaxation time tau+ (> 1/2); viscosity (tau - 1/2)/3.
    pub tau: f64,
    /// TRT magic parameter (3/16 by default).
    pub lambda: f64,
    /// Relative change of drag and velocity per check below which the run is steady.
    pub tolerance: f64,
    /// Time steps between checks (even; 0 = automatic, about the box length).
    pub check_every: usize,
    /// Upper bound on time steps.
    pub max_steps: usize,
    /// Storage precision.
    pub precision: Precision,
    /// Wall treatment.
    pub boundary: Boundary,
    /// Mean-flow acceleration: when the velocity sum decays geometrically between checks (the
    /// slow momentum mode of a body-force-driven periodic box), move the whole fluid to the
    /// extrapolated steady mean velocity (see [`MeanFlowExtrapolation`]). The steady state and
    /// the criterion are unchanged; only the transient is shortened.
    pub accelerate: bool,
    /// Where to show the convergence of long runs (hidden by default): the bar goes from the
    /// first check's relative change to `tolerance` on a log scale; its prefix is left to the
    /// caller (e.g. the axis of an aggregate's run).
    pub progress: indicatif::ProgressBar,
}

impl Default for RunParams {
    fn default() -> Self {
        RunParams {
            tau: 10.0,
            lambda: MAGIC_LAMBDA,
            tolerance: 1e-6,
            check_every: 0,
            max_steps: 2_000_000,
            precision: Precision::F32,
            boundary: Boundary::Cli,
            accelerate: true,
            progress: indicatif::ProgressBar::hidden(),
        }
    }
}

impl RunParams {
    /// Checks the settings; bad values are input errors.
    pub fn validate(&self) -> Result<()> {
        if self.tau.partial_cmp(&0.5) != Some(std::cmp::Ordering::Greater) || !self.tau.is_finite()
        {
            return Err(Error::input(format!(
                "--tau {}: must be > 0.5 (tau = 0.5 is zero viscosity)",
                self.tau
            )));
        }
        if self.lambda.is_nan() || self.lambda <= 0.0 || !self.lambda.is_finite() {
            return Err(Error::input(format!(
                "--lambda {}: must be > 0",
                self.lambda
            )));
        }
        if self.tolerance.is_nan() || self.tolerance <= 0.0 || self.tolerance >= 1.0 {
            return Err(Error::input(format!(
                "--steady-tol {}: must be in (0, 1)",
                self.tolerance
            )));
        }
        Ok(())
    }
}

/// Result of a steady-state run (lattice units).
#[derive(Debug, Clone, Serialize)]
pub struct RunResult {
    /// Force on all solid cells by momentum exchange.
    pub force_me: [f64; 3],
    /// Body force per fluid cell times the number of fluid cells (the force balance).
    pub force_body: [f64; 3],
    /// Superficial velocity: sum of fluid velocities over all cells of the box.
    pub u_superficial: [f64; 3],
    /// Time steps run.
    pub steps: usize,
    /// Whether the steady-state criterion was met before `max_steps`.
    pub converged: bool,
    /// Last relative change per check.
    pub last_change: f64,
    /// Times the mean flow was moved to its extrapolated steady value
    /// ([`RunParams::accelerate`]).
    pub mean_flow_shifts: usize,
    /// Fluid cells.
    pub fluid_cells: usize,
    /// All cells.
    pub cells: usize,
    /// Wall time of the time loop (s).
    pub wall_seconds: f64,
    /// Million fluid-cell updates per second.
    pub mlups: f64,
    /// Momentum-exchange force on the walls from each boundary (fluid) cell at the steady state:
    /// (where it acts: the mean wall point `x + q c_i` of the cell's links weighted by the
    /// magnitude of their force, force), lattice units, in the order of the cells; the force distribution
    /// that the periodic-image correction (`super::images`) sums over. Not serialised.
    #[serde(skip)]
    pub wall_forces: Vec<([f64; 3], [f64; 3])>,
}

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

/// Wall treatment of the solid cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, clap::ValueEnum)]
#[serde(rename_all = "lowercase")]
pub enum Boundary {
    /// Halfway bounce-back: wall midway between a fluid and a solid cell centre (staircase).
    Halfway,
    /// Linear interpolated bounce-back of Bouzidi, Firdaouss & Lallemand (2001).
    Bfl,
    /// Central linear interpolation of Ginzburg, Verhaeghe & d'Humieres (2008).
    Cli,
}

/// Weight of `f*_i(x - c_i)` in [`interpolated`] (0 where it is not used).
#[inline(always)]
fn far_weight(b: Boundary, q: f64, pre_ok: bool) -> f64 {
    match b {
        Boundary::Bfl if q < 0.5 && pre_ok => 1.0 - 2.0 * q,
        Boundary::Cli if pre_ok => (1.0 - 2.0 * q) / (1.0 + 2.0 * q),
        _ => 0.0,
    }
}

/// Interpolated bounce-back for a wall at fraction `q` of the link `x -> x + c_i`, in a local
/// form: `pre[i]`, the population that arrived from `x - c_i`, stands for `f*_i(x - c_i)` (equal
/// at steady state), so everything is read at the cell itself and the scheme fits the in-place
/// AA pattern. Where `x - c_i` is solid too (a gap of one cell) the link uses the two-population
/// branch (BFL, q >= 1/2) or halfway bounce-back.
/// - BFL: `q < 1/2`: `2q f*_i(x) + (1 - 2q) f*_i(x - c_i)`;
///   `q >= 1/2`: `(f*_i(x) + (2q - 1) f*_opp(i)(x)) / (2q)`.
/// - CLI: `f*_i(x) + k (f*_i(x - c_i) - f*_opp(i)(x))`, `k = (1 - 2q)/(1 + 2q)`.
#[inline(always)]
fn interpolated(
    b: Boundary,
    i: usize,
    q: f64,
    post: &[f64; Q],
    pre: &[f64; Q],
    pre_ok: bool,
) -> f64 {
    match b {
        Boundary::Halfway => post[i],
        Boundary::Bfl => {
            if q >= 0.5 {
                (post[i] + (2.0 * q - 1.0) * post[OPP[i]]) / (2.0 * q)
            } else if pre_ok {
                2.0 * q * post[i] + (1.0 - 2.0 * q) * pre[i]
            } else {
                post[i]
            }
        }
        Boundary::Cli => {
            if pre_ok {
                let k = (1.0 - 2.0 * q) / (1.0 + 2.0 * q);
                post[i] + k * (pre[i] - post[OPP[i]])
            } else {
                post[i]
            }
        }
    }
}

/// `x` wrapped into `0..nx` for `-nx <= x < 2 nx`.
#[inline(always)]
fn wrap(x: isize, nx: usize) -> usize {
    let n = nx as isize;
    (if x < 0 {
        x + n
    } else if x >= n {
        x - n
    } else {
        x
    }) as usize
}

/// Reads `L` consecutive cells of a row, starting at `x0` (periodic in x, `L <= nx`), from
/// `src + row`, converted to the collision arithmetic type.
///
/// # Safety
/// `row .. row + nx` must be in bounds of `src`.
#[inline(always)]
unsafe fn load_row<T: Storage, const L: usize>(
    src: *const T,
    row: usize,
    x0: isize,
    nx: usize,
    dst: &mut [T::Real; L],
) {
    if x0 >= 0 && x0 as usize + L <= nx {
        // The common case: a fixed-length contiguous load (vector moves).
        let s = std::slice::from_raw_parts(src.add(row + x0 as usize), L);
        for l in 0..L {
            dst[l] = s[l].get();
        }
    } else if x0 == -1 {
        // The first batch of a row reaching back over the periodic edge: one cell from the end
        // of the row, then a contiguous block.
        dst[0] = (*src.add(row + nx - 1)).get();
        let s = std::slice::from_raw_parts(src.add(row), L - 1);
        for l in 1..L {
            dst[l] = s[l - 1].get();
        }
    } else if x0 as usize + L == nx + 1 {
        // The last batch reaching over the end: a contiguous block, then the row's first cell.
        let s = std::slice::from_raw_parts(src.add(row + x0 as usize), L - 1);
        for l in 0..L - 1 {
            dst[l] = s[l].get();
        }
        dst[L - 1] = (*src.add(row)).get();
    } else {
        // Rows shorter than two batches: wrap by one period (|x0| <= nx), no division.
        for (l, v) in dst.iter_mut().enumerate() {
            *v = (*src.add(row + wrap(x0 + l as isize, nx))).get();
        }
    }
}

/// Writes `L` cells to a row starting at `x0` (periodic in x, `L <= nx`): the inverse of
/// [`load_row`].
///
/// # Safety
/// `row .. row + nx` must be in bounds of `dst`.
#[inline(always)]
unsafe fn store_row<T: Storage, const L: usize>(
    dst: *mut T,
    row: usize,
    x0: isize,
    nx: usize,
    src: &[T::Real; L],
) {
    if x0 >= 0 && x0 as usize + L <= nx {
        let d = std::slice::from_raw_parts_mut(dst.add(row + x0 as usize), L);
        for l in 0..L {
            d[l] = T::put(src[l]);
        }
    } else if x0 == -1 {
        *dst.add(row + nx - 1) = T::put(src[0]);
        let d = std::slice::from_raw_parts_mut(dst.add(row), L - 1);
        for l in 1..L {
            d[l - 1] = T::put(src[l]);
        }
    } else if x0 as usize + L == nx + 1 {
        let d = std::slice::from_raw_parts_mut(dst.add(row + x0 as usize), L - 1);
        for l in 0..L - 1 {
            d[l] = T::put(src[l]);
        }
        *dst.add(row) = T::put(src[L - 1]);
    } else {
        for (l, v) in src.iter().enumerate() {
            *dst.add(row + wrap(x0 + l as isize, nx)) = T::put(*v);
        }
    }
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

/// Positions of the convergence bar ([`RunParams::progress`]).
const PROGRESS_LEN: u64 = 1000;

/// Shows a check on the convergence bar: `log(change) / log(tolerance)` of the way, the change
/// against its target, steps and speed.
fn show_progress(
    pb: &indicatif::ProgressBar,
    change: f64,
    tolerance: f64,
    steps: usize,
    t0: Instant,
    fluid_cells: usize,
) {
    if pb.is_hidden() {
        return;
    }
    let done = if change.is_finite() && change > 0.0 {
        (change.ln() / tolerance.ln()).clamp(0.0, 1.0)
    } else {
        0.0
    };
    pb.set_length(PROGRESS_LEN);
    pb.set_position((done * PROGRESS_LEN as f64) as u64);
    let mlups = fluid_cells as f64 * steps as f64 / t0.elapsed().as_secs_f64().max(1e-9) / 1e6;
    pb.set_message(format!(
        "change {change:.1e} -> {tolerance:.0e}, {steps} steps, {mlups:.0} MLUPS"
    ));
}

/// A convergence bar for [`RunParams::progress`] on stderr (hidden when `quiet` or when stderr
/// is not a terminal).
pub fn convergence_bar(quiet: bool) -> indicatif::ProgressBar {
    if quiet {
        return indicatif::ProgressBar::hidden();
    }
    let pb = indicatif::ProgressBar::new(PROGRESS_LEN);
    pb.set_style(
        indicatif::ProgressStyle::with_template("{prefix:>14} [{bar:30}] {msg} ({elapsed})")
            .unwrap_or_else(|_| indicatif::ProgressStyle::default_bar())
            .progress_chars("=> "),
    );
    pb
}

/// Runs a steady-state problem: box `dims`, solid mask, body force per fluid cell (lattice
/// units), with the precision given in `p`.
pub fn solve(
    dims: Dims,
    solid: &[bool],
    walls: Option<&[(usize, [f32; Q])]>,
    force: [f64; 3],
    p: &RunParams,
) -> Result<RunResult> {
    p.validate()?;
    Ok(match p.precision {
        Precision::F32 => {
            Lattice::<f32>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
        Precision::F64 => {
            Lattice::<f64>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
        Precision::Mixed => {
            Lattice::<F32Wide>::new(dims, solid, walls, p.boundary, p.tau, p.lambda, force)?.run(p)
        }
    })
}

/// Extrapolation of the slow mode of a body-force-driven periodic box.
///
/// The fluid's total momentum obeys `dP/dt = F_body - F_drag` exactly; once the flow around the
/// object is quasi-steady, the whole field is nearly proportional to the steady one and
/// `F_drag` to the mean velocity, so the mean velocity relaxes to its steady value as one
/// exponential whose time scale (the fluid mass over the friction, `L^3 / (6 pi nu Rh)`) is far
/// longer than the diffusion time of the box, `L^2 / (4 pi^2 nu)`, when `Rh` is a sizeable
/// fraction of `L`. With the velocity sums `U1, U2, U3` (along the force) of three successive
/// checks, `r = (U3 - U2)/(U2 - U1)` is that mode's decay per check; when two successive
/// ratios agree (the faster modes have died out), Aitken's extrapolation
/// `U_inf = U3 + (U3 - U2) r / (1 - r)` gives the steady sum, and the field is scaled by
/// `U_inf / U3` in one step. The criterion then restarts, so the result is the same steady
/// state; only the transient is shorter.
#[derive(Debug, Default)]
pub struct MeanFlowExtrapolation {
    history: Vec<f64>,
    ratio: Option<f64>,
}

impl MeanFlowExtrapolation {
    /// Agreement of two successive decay ratios required before extrapolating (relative).
    const RATIO_AGREEMENT: f64 = 0.01;

    /// Records the velocity sum along the force of a check; returns the factor to scale the
    /// field by when the extrapolation is ready (and then forgets the history).
    pub fn push(&mut self, usum: f64, tolerance: f64) -> Option<f64> {
        self.history.push(usum);
        if self.history.len() > 3 {
            self.history.remove(0);
        }
        if self.history.len() < 3 {
            return None;
        }
        let [u1, u2, u3] = [self.history[0], self.history[1], self.history[2]];
        let d1 = u2 - u1;
        if d1.abs() <= 1e-12 * u3.abs() || u3 == 0.0 {
            return None;
        }
        let r = (u3 - u2) / d1;
        let prev = self.ratio.replace(r)?;
        let steady = r > 0.0 && r < 0.98 && (r - prev).abs() <= Self::RATIO_AGREEMENT * r;
        if !steady {
            return None;
        }
        let factor = 1.0 + (u3 - u2) * r / (1.0 - r) / u3;
        // Not worth it when the remaining change is near the criterion already.
        if (factor - 1.0).abs() <= 10.0 * tolerance {
            return None;
        }
        self.history.clear();
        self.ratio = None;
        Some(factor)
    }
}
