//! The lattice Boltzmann drag solver's throughput: million cell updates per second of a box
//! with one sphere, beside a STREAM-like triad measured with the same threads, and the fraction
//! of the memory-bandwidth roofline that this is.

use crate::drag;
use crate::drag::geometry::{Dims, Sphere};
use crate::drag::solver::{F32Wide, Lattice, Precision, RunParams, Storage};
use crate::error::{Error, Result};
use rayon::prelude::*;
use serde::Serialize;
use std::time::Instant;

/// Throughput measurement.
#[derive(Debug, Clone, Serialize)]
pub struct ThroughputRow {
    /// Box side (cells).
    pub box_cells: usize,
    /// Storage precision.
    pub precision: Precision,
    /// Threads.
    pub threads: usize,
    /// Million fluid-cell updates per second.
    pub mlups: f64,
    /// MLUPS per thread.
    pub mlups_per_thread: f64,
    /// Bytes per cell update in the roofline model (in place).
    pub bytes_per_update: usize,
    /// Triad bandwidth with the same threads (GB/s).
    pub triad_gb_s: f64,
    /// Roofline MLUPS: bandwidth over bytes per update.
    pub roofline_mlups: f64,
    /// mlups / roofline_mlups.
    pub fraction_of_roofline: f64,
}

/// STREAM-like triad `a = b + s c` over `n` f64 on the current rayon pool; best of `reps`, in
/// GB/s counting 24 B per element (STREAM convention: no write-allocate traffic).
pub fn triad(n: usize, reps: usize) -> f64 {
    let mut a = vec![0.0f64; n];
    let b = vec![1.0f64; n];
    let c = vec![2.0f64; n];
    let chunk = 1 << 16;
    let mut best = f64::INFINITY;
    for r in 0..reps {
        let s = 1.0 + r as f64 * 1e-3;
        let t = Instant::now();
        a.par_chunks_mut(chunk)
            .zip(b.par_chunks(chunk).zip(c.par_chunks(chunk)))
            .for_each(|(a, (b, c))| {
                for i in 0..a.len() {
                    a[i] = b[i] + s * c[i];
                }
            });
        best = best.min(t.elapsed().as_secs_f64());
    }
    std::hint::black_box(&a);
    24.0 * n as f64 / best / 1e9
}

/// MLUPS of a box of side `l` with a sphere of radius l/8 in storage `T`, `steps` steps.
fn throughput_t<T: Storage>(l: usize, steps: usize) -> Result<f64> {
    let dims = Dims::cube(l);
    let c = (l as f64 - 1.0) / 2.0;
    let spheres = [Sphere {
        centre: [c; 3],
        radius: l as f64 / 8.0,
    }];
    let p = RunParams::default();
    let (solid, walls) = drag::scene(dims, &spheres, &p);
    let mut lat = Lattice::<T>::new(
        dims,
        &solid,
        walls.as_deref(),
        p.boundary,
        p.tau,
        p.lambda,
        [1e-5, 0.0, 0.0],
    )?;
    lat.step(false, false);
    lat.step(true, false);
    let t = Instant::now();
    for _ in 0..steps / 2 {
        lat.step(false, false);
        lat.step(true, false);
    }
    let dt = t.elapsed().as_secs_f64();
    Ok(lat.fluid_cells() as f64 * (steps / 2 * 2) as f64 / dt / 1e6)
}

/// MLUPS of a box of side `l` with a sphere of radius l/8 (CLI walls), `steps` steps, on the
/// current rayon pool.
pub fn throughput(l: usize, precision: Precision, steps: usize) -> Result<f64> {
    match precision {
        Precision::F32 => throughput_t::<f32>(l, steps),
        Precision::F64 => throughput_t::<f64>(l, steps),
        Precision::Mixed => throughput_t::<F32Wide>(l, steps),
    }
}

/// Throughput rows for each box and precision, on one thread and on `threads` threads, each
/// beside the triad bandwidth measured with the same thread count.
pub fn throughputs(
    boxes: &[usize],
    precisions: &[Precision],
    steps: usize,
    threads: usize,
) -> Result<Vec<ThroughputRow>> {
    let mut rows = Vec::new();
    let mut counts = vec![1];
    if threads > 1 {
        counts.push(threads);
    }
    for &t in &counts {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(t)
            .build()
            .map_err(|e| Error::Internal(format!("thread pool: {e}")))?;
        let bw = pool.install(|| triad(1 << 25, 5));
        for &l in boxes {
            for &prec in precisions {
                let m = pool.install(|| throughput(l, prec, steps))?;
                let bytes = prec.bytes_per_update();
                let roof = bw * 1e9 / bytes as f64 / 1e6;
                rows.push(ThroughputRow {
                    box_cells: l,
                    precision: prec,
                    threads: t,
                    mlups: m,
                    mlups_per_thread: m / t as f64,
                    bytes_per_update: bytes,
                    triad_gb_s: bw,
                    roofline_mlups: roof,
                    fraction_of_roofline: m / roof,
                });
            }
        }
    }
    Ok(rows)
}
