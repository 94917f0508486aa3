//! The contact log, an observer of the time step: each contact that began (with its approach)
//! and each that ended (with its largest overlap and duration), for the stress statistics of a
//! mill. Filled only in the steps that ask for it.

/// Which kind of contact an event is.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum ContactKind {
    /// Sphere-sphere (bead-bead).
    Bead = 0,
    /// Sphere and a turning mesh body (the stirrer).
    Stirrer = 1,
    /// Sphere and a static mesh body (the chamber wall).
    Chamber = 2,
}

impl ContactKind {
    /// The kind of code `k` (`kind as u8`).
    pub fn of_code(k: u8) -> Self {
        match k {
            0 => ContactKind::Bead,
            1 => ContactKind::Stirrer,
            _ => ContactKind::Chamber,
        }
    }
}

/// An onset: a contact that began this step, with its relative velocities (m/s).
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Onset {
    /// Kind.
    pub kind: ContactKind,
    /// Normal approach speed (m/s, > 0 approaching).
    pub vn: f64,
    /// Tangential relative speed of the centres (m/s).
    pub vt: f64,
    /// Sliding speed of the two surfaces at the contact point (m/s): the tangential part of
    /// the relative velocity of the surface points, spins included.
    #[serde(default)]
    pub vs: f64,
    /// Effective mass (kg).
    pub m_eff: f64,
    /// The beads' slots (the second is [`NO_BEAD`] for a wall contact).
    pub beads: [u32; 2],
}

/// The second bead of a wall contact's [`Onset::beads`].
pub const NO_BEAD: u32 = u32::MAX;

/// A contact that ended this step.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
pub struct Ended {
    /// Kind.
    pub kind: ContactKind,
    /// Its largest overlap (m).
    pub max_delta: f64,
    /// Duration (steps).
    pub steps: u64,
    /// Normal approach speed at onset (m/s).
    pub onset_vn: f64,
}

/// The onsets and ends of one step.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub struct ContactLog {
    /// Contacts that began.
    pub onsets: Vec<Onset>,
    /// Contacts that ended.
    pub ended: Vec<Ended>,
}

impl ContactLog {
    /// Empties both lists (their capacity stays).
    pub fn clear(&mut self) {
        self.onsets.clear();
        self.ended.clear();
    }
}
