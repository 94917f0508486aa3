//! The state of one mill contact (bead-bead or bead-wall) for its lifetime: the tangential
//! history of the engine's [`crate::dem::contact::HertzMindlin`] law with the contact's own
//! damping and its onset data.

use crate::dem::contact::ContactHistory;

/// State of one contact (bead-bead or bead-wall) kept for its lifetime; one cache line.
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
#[repr(align(64))]
pub struct ContactState {
    /// Tangential history.
    pub hist: ContactHistory,
    /// `beta_e` of this contact (wet restitution set at onset).
    pub beta: f64,
    /// Normal approach speed at onset (m/s).
    pub onset_vn: f64,
    /// Largest overlap so far (m).
    pub max_delta: f64,
    /// Step of onset ([`ContactState::ENDED`] once the contact has ended and only its
    /// tangential history is kept).
    pub onset_step: u64,
}

impl ContactState {
    /// `onset_step` of a contact that has ended but keeps its tangential history (a law with
    /// `keep_ended_history`): the next touch is a new contact's onset.
    pub const ENDED: u64 = u64::MAX;

    /// The state an ended contact leaves: only its tangential history, marked as ended.
    pub fn ended_keeping(hist: crate::dem::contact::ContactHistory) -> Self {
        Self {
            hist,
            onset_step: Self::ENDED,
            ..Self::default()
        }
    }

    /// True when the next touch starts a contact: no history, or only an ended contact's.
    #[inline(always)]
    pub fn awaits_onset(&self) -> bool {
        !self.hist.is_active() || self.onset_step == Self::ENDED
    }
}
