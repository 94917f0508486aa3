//! Walls the spheres collide with: planes, triangle-mesh regions and kinematic spheres (grinding beads), moving with a
//! prescribed velocity. Each keeps the tangential history of its contacts and the force the
//! spheres exert on it.

use nalgebra::Vector3;

/// Shape of a wall.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub enum WallShape {
    /// Infinite plane through `point` with unit `normal` pointing to the side of the spheres.
    Plane {
        /// A point of the plane (m).
        point: Vector3<f64>,
        /// Unit normal toward the spheres.
        normal: Vector3<f64>,
    },
    /// Rigid sphere (a grinding bead) of `radius` (m) centred at `centre` (m).
    Sphere {
        /// Centre (m).
        centre: Vector3<f64>,
        /// Radius (m).
        radius: f64,
    },
    /// One region (connected coplanar triangles) of a triangle mesh: one contact per sphere
    /// (see [`crate::dem::mesh`]).
    Mesh(Box<crate::dem::mesh::MeshRegion>),
}

/// A moving wall with its contact history and the force on it.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Wall {
    /// Shape and position.
    pub shape: WallShape,
    /// Velocity (m/s).
    pub velocity: Vector3<f64>,
    /// History of the contact with each sphere.
    pub history: Vec<crate::dem::contact::ContactHistory>,
    /// Force the spheres exert on the wall this step (N).
    pub force: Vector3<f64>,
    /// Displacement since the start (m).
    pub displacement: Vector3<f64>,
    /// Mass (kg) of a wall that is free to slow down under the force of the spheres (a grinding
    /// bead in dynamic stressing); `None` for a wall that keeps its prescribed velocity.
    pub mass_kg: Option<f64>,
    /// A rigid rotation of the wall (mesh walls turned by LIGGGHTS `fix move/mesh rotate`).
    #[serde(default)]
    pub spin: Option<WallSpin>,
    /// Moment of the spheres' forces on the wall this step about the coordinate origin (N m):
    /// the sum of contact point cross force.
    #[serde(default)]
    pub moment: Vector3<f64>,
    /// The spheres that may touch the wall (see [`NearSpheres`]); made again when needed.
    #[serde(skip)]
    pub near: NearSpheres,
}

/// A wall turning at a constant rate about a fixed axis.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct WallSpin {
    /// A point of the axis (m).
    pub origin: Vector3<f64>,
    /// Unit vector of the axis.
    pub axis: Vector3<f64>,
    /// Angular velocity about the axis (rad/s, right-handed).
    pub omega_rad_s: f64,
    /// Largest distance of the wall's points from the axis (m): how far a turn moves them.
    pub reach_m: f64,
    /// Angle turned so far (rad).
    pub turned_rad: f64,
}

impl WallSpin {
    /// The velocity (m/s) of the wall's point `x` due to the turn.
    #[inline]
    pub fn velocity_at(&self, x: &Vector3<f64>) -> Vector3<f64> {
        (self.omega_rad_s * self.axis).cross(&(x - self.origin))
    }
}

/// The spheres that may touch a wall until the neighbour list is rebuilt, or the wall moved by
/// more than its allowance: the others are skipped by the contact loop. A sphere is left out
/// when its surface was more than `margin` from the wall (a lower bound of the gap: the
/// distance to a mesh's bounding box) at its position of the last neighbour build, and its
/// contact history is empty. The neighbour list is rebuilt before any sphere moves by
/// `skin / 2` from that position, and the list is made again before the wall moves by
/// `margin - 0.6 skin` (`margin` = `skin`), so a sphere left out cannot touch: the contact loop over the list
/// gives the numbers of a loop over every sphere.
#[derive(Debug, Clone, Default)]
pub struct NearSpheres {
    /// The spheres, in increasing order.
    pub spheres: Vec<u32>,
    /// The wall's shape when the list was made (`None`: no list yet).
    anchor: Option<WallShapeAnchor>,
    /// How far (m) the wall may move before the list is made again.
    allowance: f64,
}

/// What the gap bound of [`NearSpheres`] depends on, for each shape.
#[derive(Debug, Clone, Copy, PartialEq)]
enum WallShapeAnchor {
    Plane {
        point: Vector3<f64>,
        normal: Vector3<f64>,
    },
    Sphere {
        centre: Vector3<f64>,
        radius: f64,
    },
    Mesh {
        lo: Vector3<f64>,
        hi: Vector3<f64>,
        /// Angle the wall had turned (rad).
        turned: f64,
    },
}

impl Wall {
    /// A wall of `shape` moving at `velocity`, for `n` spheres.
    pub fn new(shape: WallShape, velocity: Vector3<f64>, n: usize) -> Self {
        Self {
            shape,
            velocity,
            history: vec![Default::default(); n],
            force: Vector3::zeros(),
            displacement: Vector3::zeros(),
            mass_kg: None,
            spin: None,
            moment: Vector3::zeros(),
            near: NearSpheres::default(),
        }
    }

    /// Sets the wall turning about the axis through `origin` along `axis` at `omega_rad_s`.
    pub fn set_spin(&mut self, origin: Vector3<f64>, axis: Vector3<f64>, omega_rad_s: f64) {
        let axis = axis.normalize();
        let reach = |x: &Vector3<f64>| {
            let r = x - origin;
            (r - r.dot(&axis) * axis).norm()
        };
        let reach_m = match &self.shape {
            WallShape::Plane { .. } => f64::INFINITY,
            WallShape::Sphere { centre, radius } => reach(centre) + radius,
            WallShape::Mesh(m) => m
                .triangles
                .iter()
                .flat_map(|t| t.iter())
                .map(reach)
                .fold(0.0, f64::max),
        };
        self.spin = Some(WallSpin {
            origin,
            axis,
            omega_rad_s,
            reach_m,
            turned_rad: 0.0,
        });
    }

    /// The velocity (m/s) of the wall's point `x`.
    #[inline]
    pub fn velocity_at(&self, x: &Vector3<f64>) -> Vector3<f64> {
        match &self.spin {
            Some(s) => self.velocity + s.velocity_at(x),
            None => self.velocity,
        }
    }

    fn anchor(&self) -> WallShapeAnchor {
        match &self.shape {
            &WallShape::Plane { point, normal } => WallShapeAnchor::Plane { point, normal },
            &WallShape::Sphere { centre, radius } => WallShapeAnchor::Sphere { centre, radius },
            WallShape::Mesh(m) => {
                let (lo, hi) = m.bounds();
                let turned = self.spin.map_or(0.0, |s| s.turned_rad);
                WallShapeAnchor::Mesh { lo, hi, turned }
            }
        }
    }

    /// A lower bound of the gap (m) between the wall and a sphere at `x` of radius `r`
    /// (negative when they may touch).
    fn gap_bound(&self, x: &Vector3<f64>, r: f64) -> f64 {
        match &self.shape {
            &WallShape::Plane { point, normal } => (x - point).dot(&normal) - r,
            &WallShape::Sphere { centre, radius } => (x - centre).norm() - radius - r,
            WallShape::Mesh(m) => {
                let (lo, hi) = m.bounds();
                let out = Vector3::from_fn(|k, _| (lo[k] - x[k]).max(x[k] - hi[k]).max(0.0));
                out.norm() - r
            }
        }
    }

    /// How far (m) the wall's surface moved at most since the list was made (infinite when the
    /// shape changed otherwise than by a translation, or there is no list).
    fn moved_since_list(&self) -> f64 {
        match (self.near.anchor, self.anchor()) {
            (
                Some(WallShapeAnchor::Plane { point, normal }),
                WallShapeAnchor::Plane {
                    point: p,
                    normal: n,
                },
            ) if n == normal => (p - point).dot(&normal).abs(),
            (
                Some(WallShapeAnchor::Sphere { centre, radius }),
                WallShapeAnchor::Sphere {
                    centre: c,
                    radius: r,
                },
            ) if r == radius => (c - centre).norm(),
            (
                Some(WallShapeAnchor::Mesh { lo, hi, turned }),
                WallShapeAnchor::Mesh {
                    lo: l,
                    hi: h,
                    turned: t,
                },
            ) => match self.spin {
                // A turn moves no point further than its angle times the reach; a turning wall
                // does not also translate (its velocity is zero).
                Some(s) if self.velocity == Vector3::zeros() => (t - turned).abs() * s.reach_m,
                Some(_) => f64::INFINITY,
                None => {
                    // Every point of the box moved by at most this (each bound by at most the max).
                    let m = (l - lo).abs().max().max((h - hi).abs().max());
                    3f64.sqrt() * m
                }
            },
            _ => f64::INFINITY,
        }
    }

    /// Makes [`Wall::near`] again when the neighbour list was just rebuilt (`rebuilt`), the
    /// sphere count changed, or the wall moved past its allowance. `built_at` are the sphere
    /// positions of the last neighbour build (m), `skin` its skin (m): a sphere moves less than
    /// `skin / 2` from there before the next build.
    pub fn refresh_near(
        &mut self,
        rebuilt: bool,
        built_at: &[Vector3<f64>],
        radius: &[f64],
        skin: f64,
    ) {
        let valid = !rebuilt
            && self.near.anchor.is_some()
            && self.history.len() == radius.len()
            && built_at.len() == radius.len()
            && self.moved_since_list() < self.near.allowance;
        if valid {
            return;
        }
        // Spheres within `skin` at their build positions; the wall may then move `0.4 skin`
        // (the last tenth of the skin is slack for the rounding of the bounds).
        let margin = skin;
        let mut spheres = std::mem::take(&mut self.near.spheres);
        spheres.clear();
        for (k, r) in radius.iter().enumerate() {
            let near = built_at.get(k).is_none_or(|x| {
                // NaN counts as near.
                let far = self.gap_bound(x, *r) > margin;
                !far
            });
            if near || self.history.get(k).is_none_or(|h| h.is_active()) {
                spheres.push(k as u32);
            }
        }
        self.near = NearSpheres {
            spheres,
            anchor: Some(self.anchor()),
            allowance: margin - 0.6 * skin,
        };
    }

    /// Moves the wall by `velocity dt`, and turns it by `omega dt` when it spins.
    pub fn advance(&mut self, dt: f64) {
        let dx = self.velocity * dt;
        self.displacement += dx;
        match &mut self.shape {
            WallShape::Plane { point, .. } => *point += dx,
            WallShape::Sphere { centre, .. } => *centre += dx,
            WallShape::Mesh(m) => m.translate(&dx),
        }
        if let Some(s) = &mut self.spin {
            s.origin += dx;
            let phi = s.omega_rad_s * dt;
            s.turned_rad += phi;
            let rot =
                nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_unchecked(s.axis), phi);
            match &mut self.shape {
                WallShape::Plane { point, normal } => {
                    *point = s.origin + rot * (*point - s.origin);
                    *normal = rot * *normal;
                }
                WallShape::Sphere { centre, .. } => *centre = s.origin + rot * (*centre - s.origin),
                WallShape::Mesh(m) => m.rotate(&rot, &s.origin),
            }
        }
    }

    /// Unit normal from the wall to a sphere at `x` of radius `r`, the overlap (m), and the
    /// wall's effective radius for Hertz (infinite for a plane), if they touch.
    #[inline]
    pub fn touch(&self, x: &Vector3<f64>, r: f64) -> Option<(Vector3<f64>, f64, f64)> {
        match &self.shape {
            &WallShape::Plane { point, normal } => {
                let dist = (x - point).dot(&normal);
                let delta = r - dist;
                (delta > 0.0).then_some((normal, delta, f64::INFINITY))
            }
            &WallShape::Sphere { centre, radius } => {
                let d = x - centre;
                let dist = d.norm();
                let delta = r + radius - dist;
                (delta > 0.0 && dist > 0.0).then(|| (d / dist, delta, radius))
            }
            WallShape::Mesh(m) => m.touch(x, r).map(|(n, d)| (n, d, f64::INFINITY)),
        }
    }
}
