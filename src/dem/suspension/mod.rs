//! The suspension of a wet mill solved on a lattice and coupled both ways with the beads: the
//! flow ([`lattice`]) inside the walls of a [`shape`] (an analytic one, or mesh bodies of
//! revolution, [`revolved`]), driven by the stirrer's moving walls and by
//! the beads' reaction, and the beads' drag, pressure-gradient force and buoyancy from it
//! ([`coupling`]).

mod collision;
pub mod coupling;
pub mod enclosed_disc;
pub mod lattice;
pub mod revolved;
pub mod shape;
mod stream;
pub mod wall_model;

pub use coupling::{di_felice, LatticeSuspension};
pub use lattice::{FlowLattice, StepSums};
pub use revolved::{Profile, RevolvedMill};
pub use shape::{Annulus, DiscMill, FlowShape, Wall};
pub use wall_model::WallModel;
