//! File input and output: atomic writes, CSV helpers, VTK export.

pub mod atomic;
pub mod checkpoint;
pub mod particles_csv;
pub mod vtk;
pub mod vtp;

pub use atomic::{write_atomic, AtomicDir};
