//! Contact laws between spheres and between a sphere and a wall.

pub mod bonded_lanes;
pub mod hertz_lanes;
pub mod hertz_mindlin;
pub mod lane_law;

pub use hertz_mindlin::{beta_of_restitution, ContactHistory, HertzMindlin, PairGeometry};
