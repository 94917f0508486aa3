//! The lattice's population storage: f32, f64, or f32 stored and collided in f64, each with the
//! arithmetic type of its collision.

use super::collision::Real;
use serde::Serialize;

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
