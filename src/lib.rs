//! comminute: multiscale simulation of wet fine grinding and dispersing in stirred media mills.
//!
//! The engine behind the `comminute` binary. Stages talk only through tables (crate
//! `reduced_models`); fractal aggregates come from crate `aggregates`.
#![warn(missing_docs)]

pub mod bench;
pub mod capture;
pub mod cli;
pub mod cost;
pub mod dem;
pub mod drag;
pub mod error;
pub mod fracture;
pub mod io;
pub mod liggghts;
pub mod mill;
pub mod output;
mod par;
pub mod pbe;
pub mod pipeline;
pub mod plot;
pub mod tables;

pub use error::{Error, Result};
