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
        }
    }

    /// Moves the wall by `velocity dt`.
    pub fn advance(&mut self, dt: f64) {
        let dx = self.velocity * dt;
        self.displacement += dx;
        match &mut self.shape {
            WallShape::Plane { point, .. } => *point += dx,
            WallShape::Sphere { centre, .. } => *centre += dx,
            WallShape::Mesh(m) => m.translate(&dx),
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
