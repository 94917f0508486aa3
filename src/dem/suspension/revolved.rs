//! Mesh walls of the suspension's lattice: a chamber and a stirrer given as triangle meshes
//! (STL), each a body of revolution about the z axis, read as its profile `R(z)`, the largest
//! distance from the axis of the mesh's section at height z. The lattice holds its walls
//! still, which a turning stirrer allows only when it is a body of revolution; a mesh whose
//! faces are not on its profile (pins, holes, baffles, internal faces) is refused.

use super::shape::{FlowShape, Wall};
use crate::dem::mesh::Triangle;
use crate::error::{Error, Result};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// The cosine of half the angle of an 8-sided polygon: a face of a body of revolution meshed
/// with at least 8 segments has its centroid at least this fraction of the profile's radius
/// from the axis.
const FACETING: f64 = 0.923_879_532_511_286_7;

/// The profile `R(z)` of a mesh (m): the radius at each height where a vertex lies, and just
/// above and below it, linear in between.
#[derive(Debug, Clone, PartialEq)]
pub struct Profile {
    /// Heights of the vertices, increasing (m).
    z: Vec<f64>,
    /// `R` at each height (m).
    at: Vec<f64>,
    /// `R` just above each height and just below the next (m), one fewer than `z`.
    above: Vec<f64>,
    below: Vec<f64>,
}

/// The largest distance from the z axis of the section of `tris` at height `z` (m; 0 where
/// the plane misses the mesh). Along a segment the distance from the axis is convex, so the
/// section's largest lies at an end of a segment: where an edge crosses the plane, or a vertex
/// in it.
fn section_radius(tris: &[Triangle], z: f64) -> f64 {
    let r = |p: &V3| (p.x * p.x + p.y * p.y).sqrt();
    let mut best = 0.0f64;
    for t in tris {
        for e in 0..3 {
            let (a, b) = (&t[e], &t[(e + 1) % 3]);
            if a.z == z {
                best = best.max(r(a));
            }
            if (a.z - z) * (b.z - z) < 0.0 {
                let s = (z - a.z) / (b.z - a.z);
                best = best.max(r(&(a + s * (b - a))));
            }
        }
    }
    best
}

impl Profile {
    /// The profile of `tris` (m). Errors, naming `field`, when the mesh is empty or is not a
    /// body of revolution about the z axis: a face not perpendicular to the axis whose centroid
    /// lies inside the profile (by more than the faceting of an 8-sided polygon).
    pub fn of_mesh(tris: &[Triangle], field: &str) -> Result<Self> {
        let mut z: Vec<f64> = tris.iter().flatten().map(|p| p.z).collect();
        z.sort_by(f64::total_cmp);
        z.dedup();
        if z.len() < 2 || z.iter().any(|v| !v.is_finite()) {
            return Err(Error::input(format!(
                "{field}: the mesh has no height along z (or a coordinate that is not finite)"
            )));
        }
        let at = z.iter().map(|&h| section_radius(tris, h)).collect();
        let (mut above, mut below) = (Vec::new(), Vec::new());
        for w in z.windows(2) {
            let d = 1e-9 * (w[1] - w[0]);
            above.push(section_radius(tris, w[0] + d));
            below.push(section_radius(tris, w[1] - d));
        }
        let p = Self {
            z,
            at,
            above,
            below,
        };
        for t in tris {
            let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
            let norm = n.norm();
            if norm == 0.0 || n.z.abs() >= (1.0 - 1e-9) * norm {
                continue;
            }
            let c = (t[0] + t[1] + t[2]) / 3.0;
            let (rc, rp) = ((c.x * c.x + c.y * c.y).sqrt(), p.radius_at(c.z));
            if rc < FACETING * rp - 1e-12 {
                return Err(Error::input(format!(
                    "{field}: not a body of revolution about the z axis: a face at \
                     ({:.4e}, {:.4e}, {:.4e}) m lies {:.4e} m from the axis, inside the mesh's \
                     profile ({:.4e} m at that height); the lattice flow holds its walls still \
                     and takes a stirrer that looks the same at every angle (fluid.model = \
                     \"swirl\" takes any mesh)",
                    c.x, c.y, c.z, rc, rp
                )));
            }
        }
        Ok(p)
    }

    /// The lowest and highest height of the mesh (m).
    pub fn z_range(&self) -> (f64, f64) {
        (self.z[0], self.z[self.z.len() - 1])
    }

    /// The largest `R` (m): the profile is linear between its heights, so its largest value is
    /// one of those held at or beside them.
    pub fn max_radius(&self) -> f64 {
        (self.at.iter().chain(&self.above).chain(&self.below)).fold(0.0, |a, &b| a.max(b))
    }

    /// `R(z)` (m; 0 outside the mesh's heights).
    pub fn radius_at(&self, z: f64) -> f64 {
        let (lo, hi) = self.z_range();
        if !(z >= lo && z <= hi) {
            return 0.0;
        }
        match self.z.binary_search_by(|v| v.total_cmp(&z)) {
            Ok(i) => self.at[i],
            Err(i) => {
                let k = i - 1;
                let s = (z - self.z[k]) / (self.z[k + 1] - self.z[k]);
                self.above[k] + s * (self.below[k] - self.above[k])
            }
        }
    }
}

/// A mill of mesh walls for the lattice: the fluid lies inside the chamber's profile, between
/// its lowest and highest height, and outside the stirrer's.
#[derive(Debug, Clone, PartialEq)]
pub struct RevolvedMill {
    /// The chamber's profile.
    pub chamber: Profile,
    /// The stirrer's profile (solid from the axis out to it), if there is a stirrer.
    pub stirrer: Option<Profile>,
}

impl FlowShape for RevolvedMill {
    fn wall_at(&self, x: &V3) -> Option<Wall> {
        let r = (x.x * x.x + x.y * x.y).sqrt();
        let (lo, hi) = self.chamber.z_range();
        if x.z <= lo || x.z >= hi || r >= self.chamber.radius_at(x.z) {
            return Some(Wall::Chamber);
        }
        let on_stirrer = self.stirrer.as_ref().is_some_and(|s| {
            let (lo, hi) = s.z_range();
            x.z >= lo && x.z <= hi && r <= s.radius_at(x.z)
        });
        on_stirrer.then_some(Wall::Stirrer)
    }
}
