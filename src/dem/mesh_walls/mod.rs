//! Sparse wall contacts of spheres with rigid mesh bodies: a static one (a mill's chamber) and
//! one turning about +z through the origin (the stirrer, queried in its body frame, the wall
//! point moving at `omega x r`). Each sphere holds a few contact slots instead of one history
//! per sphere and wall, and per body a list of candidate triangles (those within its radius
//! plus a wall skin, from a uniform-grid broad phase over the triangles, [`MeshGrid`]) that it
//! renews only when it has moved a skin; a sphere without candidates skips the body. Per sphere
//! in parallel, the torques on the bodies and the contact log summed in sphere order: the same
//! numbers on any thread count.

mod flat;
mod phase;

pub use flat::FlatMesh;

use super::contact::ContactState;
use super::contact_log::{ContactKind, ContactLog, Ended, Onset, NO_BEAD};
use super::mesh_grid::MeshGrid;
use super::particles::permute;
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// Wall contacts a sphere can hold at once (regions of all meshes); more are ignored and
/// counted.
pub const MAX_WALL_CONTACTS: usize = 6;

/// Triangles a bead's wall candidate list holds per body; a bead near more is queried through
/// the grid cell every step instead.
const WALL_CANDIDATES: usize = 10;

/// A bead's wall contact keys and candidate triangles, read only for beads near a wall; one
/// cache line for the keys and the chamber's candidates, a second for the stirrer's.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
#[repr(C, align(64))]
struct WallLists {
    /// Per held contact (slot): `body << 24 | region`, `u32::MAX` when empty.
    keys: [u32; MAX_WALL_CONTACTS],
    /// Per body: candidate triangles (flat indices of [`FlatMesh`], increasing): every triangle
    /// within the bead radius plus the wall skin of where the bead was when the list was made
    /// (body frame).
    cand: [[u32; WALL_CANDIDATES]; 2],
}

impl Default for WallLists {
    fn default() -> Self {
        Self {
            keys: [u32::MAX; MAX_WALL_CONTACTS],
            cand: [[0; WALL_CANDIDATES]; 2],
        }
    }
}

/// What the wall phase reads of every bead every step, kept small (the per-bead contact slots
/// and candidate lists are read only for beads near a wall).
#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct WallMeta {
    /// Per body: how far (m, body frame) the bead can still move before its candidate list must
    /// be made again; <= 0 means now. See [`MeshWalls::skin_m`].
    clear: [f64; 2],
    /// Per body: candidates in use; `u8::MAX` = too many, query the grid cell.
    n_cand: [u8; 2],
    /// Per body: `clear` is from the body's profile about its axis, so its turning does not
    /// use it up (see [`FlatMesh::axial_clearance`]).
    axial: [bool; 2],
    /// Wall contacts held (slots in use).
    held: u8,
    /// This step: 0 = skipped every mesh, 1 = looked without contact or event, 2 = its
    /// `wall_out` entry holds this step's torques and events.
    busy: u8,
}

/// A rigid mesh body: static (the chamber) or rotating about +z through the origin (the
/// stirrer).
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Body {
    /// Mesh and broad phase in the body frame.
    pub grid: MeshGrid,
    /// Angular velocity about +z (rad/s).
    pub omega_z: f64,
    /// Angle turned since the start (rad).
    pub angle: f64,
    /// Contact kind for the logs.
    pub kind: ContactKind,
}

#[derive(Debug, Clone, Copy, Default, serde::Serialize, serde::Deserialize)]
struct BeadWallOut {
    /// Torque z on each body, from this bead (N m).
    tz: [f64; 2],
    n_onsets: u8,
    onsets: [(u8, f64, f64, f64); MAX_WALL_CONTACTS],
    n_ended: u8,
    ended: [(u8, f64, u64, f64); MAX_WALL_CONTACTS],
    dropped: u8,
}

/// The mesh bodies of a scene with every sphere's wall contacts and candidate lists.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MeshWalls {
    /// Mesh bodies: index 0 the chamber, 1 the stirrer (either may be absent).
    pub bodies: Vec<Body>,
    /// Per sphere: the states of its wall contacts (slots, keys in `lists`).
    states: Vec<[ContactState; MAX_WALL_CONTACTS]>,
    /// Per sphere: this step's torques and events (scratch).
    out: Vec<BeadWallOut>,
    /// Per sphere: clearances, candidate counts, contacts held.
    meta: Vec<WallMeta>,
    /// Per sphere: wall contact keys and candidate triangles.
    lists: Vec<WallLists>,
    /// Per body: its triangles in one array, for the per-sphere queries, with a candidate grid
    /// reaching `r_max + skin_m`.
    flat: Vec<FlatMesh>,
    /// Wall skin (m): each sphere keeps, per body, the triangles within its radius plus this of
    /// where it was (body frame) and looks only at them until it has moved this far relative to
    /// the body; a sphere without any skips the body. A sphere farther than the skin from a
    /// turning body's profile about its axis skips it until it has moved that far (the turning
    /// does not count). Skipped triangles could not touch: the results do not change. Zero
    /// turns both off (every sphere queries every mesh every step).
    pub skin_m: f64,
    /// Torque z on each body this step (N m).
    pub torque_z: [f64; 2],
    /// Sphere-steps that looked at a mesh (the others were skipped on their clearance).
    pub visits: u64,
    /// Wall contacts beyond [`MAX_WALL_CONTACTS`] that were ignored (should stay 0).
    pub dropped: u64,
    /// Per block of beads of the parallel phase: its sums (scratch).
    #[serde(skip)]
    block_sums: Vec<BlockSums>,
}

impl MeshWalls {
    /// The bodies (at most two: chamber, stirrer) for `n` spheres of radius up to `r_max` (m),
    /// with a wall skin of half that radius.
    pub fn new(bodies: Vec<Body>, n: usize, r_max: f64) -> Self {
        assert!(
            bodies.len() <= 2,
            "MeshWalls: at most two mesh bodies (chamber, stirrer)"
        );
        let skin_m = 0.5 * r_max;
        // The flat tables from the mesh again with a reach of `r_max + skin_m` (same regions and
        // triangles), for the candidate gathers.
        let flat = bodies
            .iter()
            .map(|b| FlatMesh::new(&b.grid.with_reach((r_max + skin_m).max(b.grid.reach_m))))
            .collect();
        Self {
            bodies,
            states: vec![[ContactState::default(); MAX_WALL_CONTACTS]; n],
            out: vec![BeadWallOut::default(); n],
            meta: vec![WallMeta::default(); n],
            lists: vec![WallLists::default(); n],
            flat,
            skin_m,
            torque_z: [0.0; 2],
            visits: 0,
            dropped: 0,
            block_sums: Vec::new(),
        }
    }

    /// Angular velocity (rad/s about +z) of the first turning body (the stirrer), zero without.
    pub fn stirrer_omega(&self) -> f64 {
        self.bodies
            .iter()
            .find(|b| b.kind == ContactKind::Stirrer)
            .map_or(0.0, |b| b.omega_z)
    }

    /// Turns every body by its angular velocity over `dt` (s).
    pub fn turn(&mut self, dt: f64) {
        for b in &mut self.bodies {
            b.angle = (b.angle + b.omega_z * dt).rem_euclid(std::f64::consts::TAU);
        }
    }

    /// True when the sphere in slot `k`, at `x` (m) with radius `r` (m), having moved at
    /// velocity `v` (m/s) over the step `dt` (s) since the last wall phase, lies within the gap
    /// `q` (m, at most the wall skin) of body `b`. The sphere's candidate list answers while it
    /// still holds every triangle within `r + q`, its clearance when that keeps it farther;
    /// otherwise the body's grid does.
    #[allow(clippy::too_many_arguments)]
    pub fn within(&self, k: usize, b: usize, x: &V3, v: &V3, r: f64, q: f64, dt: f64) -> bool {
        let body = &self.bodies[b];
        let meta = &self.meta[k];
        let keys = &self.lists[k].keys[..meta.held as usize];
        if keys.iter().any(|&w| (w >> 24) as usize == b) {
            // Touching the body now.
            return true;
        }
        let rho = (x.x * x.x + x.y * x.y).sqrt();
        // How far the sphere may have come, relative to the body, since its clearance was set.
        let moved = dt * (v.norm() + body.omega_z.abs() * rho) + 1e-12;
        let spare = meta.clear[b] - moved - q;
        let nc = meta.n_cand[b];
        if nc == 0 && spare > 0.0 {
            return false;
        }
        let (s, c) = body.angle.sin_cos();
        let xb = V3::new(c * x.x + s * x.y, -s * x.x + c * x.y, x.z);
        if nc != u8::MAX && nc > 0 && spare > 0.0 {
            return self.flat[b].any_within(&xb, r + q, &self.lists[k].cand[b][..nc as usize]);
        }
        let mut found = [0u32; WALL_CANDIDATES];
        self.flat[b].gather(&xb, r + q, &mut found) != Some(0)
    }

    /// Reorders the per-sphere states: slot `new` takes what slot `perm[new]` held.
    pub fn reorder(&mut self, perm: &[u32]) {
        permute(&mut self.states, perm);
        permute(&mut self.meta, perm);
        permute(&mut self.lists, perm);
    }
}

/// The wall phase's sums over one block of beads (in bead order, from zero), so that the
/// phase's totals are the blocks' sums added in block order on any thread count.
#[derive(Debug, Clone, Copy, Default)]
struct BlockSums {
    torque_z: [f64; 2],
    visits: u64,
    dropped: u64,
    /// A bead of the block has an onset or an end to log.
    logged: bool,
}

impl BlockSums {
    /// Adds the wall output of a bead (`busy` as [`WallMeta::busy`]).
    #[inline]
    fn add(&mut self, busy: u8, o: &BeadWallOut) {
        self.visits += (busy > 0) as u64;
        if busy < 2 {
            return;
        }
        self.torque_z[0] += o.tz[0];
        self.torque_z[1] += o.tz[1];
        self.dropped += o.dropped as u64;
        self.logged |= o.n_onsets > 0 || o.n_ended > 0;
    }
}

/// The wall phase's totals, the blocks' sums added in block order, and its log.
struct WallSums<'a> {
    torque_z: [f64; 2],
    visits: u64,
    dropped: u64,
    log: Option<&'a mut ContactLog>,
}

impl WallSums<'_> {
    /// Adds the sums of the next block.
    #[inline]
    fn take(&mut self, b: &BlockSums) {
        self.torque_z[0] += b.torque_z[0];
        self.torque_z[1] += b.torque_z[1];
        self.visits += b.visits;
        self.dropped += b.dropped;
    }

    /// Logs the onsets and ends of the bead in slot `bead` (`busy` as [`WallMeta::busy`];
    /// `mass_kg` its mass).
    #[inline]
    fn log_bead(&mut self, bead: usize, busy: u8, o: &BeadWallOut, mass_kg: f64) {
        if busy < 2 {
            return;
        }
        if let Some(log) = self.log.as_deref_mut() {
            for &(kind, vn, vt, vs) in &o.onsets[..o.n_onsets as usize] {
                log.onsets.push(Onset {
                    kind: ContactKind::of_code(kind),
                    vn,
                    vt,
                    vs,
                    m_eff: mass_kg,
                    beads: [bead as u32, NO_BEAD],
                });
            }
            for &(kind, md, st, vn) in &o.ended[..o.n_ended as usize] {
                log.ended.push(Ended {
                    kind: ContactKind::of_code(kind),
                    max_delta: md,
                    steps: st,
                    onset_vn: vn,
                });
            }
        }
    }
}

/// Farthest clearance (m) taken from a turning body's axial profile.
const AXIAL_CAP_M: f64 = 0.005;

/// Items ahead of the current one whose scattered data (contact states, wall lists) the loops
/// ask the cache for.
const PREFETCH_AHEAD: usize = 8;
