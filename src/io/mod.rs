//! File input and output: atomic writes, CSV helpers, VTK export.

pub mod atomic;
pub mod checkpoint;
pub mod particles_csv;
pub mod vtk;
pub mod vtp;

pub use atomic::{write_atomic, AtomicDir};

/// Reads and parses the JSON file at `path`; errors name the file.
pub fn read_json(path: &std::path::Path) -> crate::error::Result<serde_json::Value> {
    let text = std::fs::read_to_string(path).map_err(|e| crate::error::Error::io(path, e))?;
    serde_json::from_str(&text)
        .map_err(|e| crate::error::Error::input(format!("{}: {e}", path.display())))
}
