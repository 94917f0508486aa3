//! The DEM engine: bonded aggregates between grinding beads, and the beads of a mill.
//!
//! Data (particles, bonds, walls) are plain structures of arrays; laws live one per file under
//! [`contact`] and [`bond`]. The parts every scene shares are here once: the integrator
//! ([`integrate`]), the neighbour list ([`neighbor`]), the sphere-sphere phase ([`pairs`]), the
//! contact log, the wall sets ([`wall`], [`mesh_walls`]) and the suspension ([`wet`],
//! [`lubrication`], and its flow solved on a lattice, [`suspension`]). One driver orders them
//! into a time step, [`engine::Simulation::step`]: a scene takes the parts it has (bonds and
//! their energy budget for an aggregate; mesh bodies, a medium, the contact log and the spatial
//! sort for the mill's beads, `crate::mill::MillSim`).

pub mod bond;
pub mod contact;
pub mod contact_log;
pub mod engine;
pub mod fluid;
pub mod fragments;
pub mod integrate;
pub(crate) mod lanes;
pub mod lattice;
pub mod lubrication;
pub mod mesh;
pub mod mesh_grid;
pub mod mesh_walls;
pub mod neighbor;
pub mod pairs;
pub mod particles;
pub mod rheology;
pub mod shielding;
pub mod simd;
pub mod suspension;
pub mod wall;
pub mod wet;

pub use engine::{BreakEvent, CriticalStep, EnergyBudget, Simulation, Timing};
pub use particles::{Motion, Particles};
pub use wall::{Wall, WallShape};
