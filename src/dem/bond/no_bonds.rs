//! The bond law of a scene whose spheres are not bonded (a granular flow, the mill's beads): a
//! bond made under it has no stiffness and never breaks, so it carries nothing.

use super::{BondEnds, BondHistory, BondLaw, BondResponse, ContactEnergies};
use nalgebra::Vector3;

/// A bond of zero stiffness and unlimited strength: the law of unbonded scenes.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct NoBonds;

impl BondLaw for NoBonds {
    type Constants = ();
    type Table = Vec<()>;

    fn constants(&self, _r_i: f64, _r_j: f64, _m_i: f64, _m_j: f64, _l0: f64) {}

    fn evaluate(&self, _c: &(), _e: &BondEnds, _h: BondHistory<'_>, _dt: f64) -> BondResponse {
        BondResponse {
            force_i: Vector3::zeros(),
            torque_i: Vector3::zeros(),
            torque_j: Vector3::zeros(),
            broke: None,
            sigma: 0.0,
            tau: 0.0,
            elastic_energy: 0.0,
            dissipated: 0.0,
            contact: ContactEnergies::default(),
        }
    }

    fn stiffness(&self, _r_i: f64, _r_j: f64, _l0: f64) -> (f64, f64) {
        (0.0, 0.0)
    }

    fn damping_ratio(&self) -> f64 {
        0.0
    }
}
