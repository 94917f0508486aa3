//! Particle data of the DEM engine: plain structure of arrays, SI units.

use nalgebra::Vector3;

/// How the integrator treats a particle.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Motion {
    /// Integrated from its forces and torques.
    Free,
    /// Held at rest: force, torque and velocities zeroed every step (LIGGGHTS `fix freeze`).
    Frozen,
    /// Moves with its current velocity: forces zeroed after they are recorded (LIGGGHTS
    /// `velocity set` + `fix setforce 0 0 0`).
    PrescribedVelocity,
}

/// Spheres: positions (m), velocities (m/s), angular velocities (rad/s), forces (N), torques
/// (N m), radii (m), masses (kg).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
pub struct Particles {
    /// Centre positions (m).
    pub pos: Vec<Vector3<f64>>,
    /// Velocities (m/s).
    pub vel: Vec<Vector3<f64>>,
    /// Angular velocities (rad/s).
    pub omega: Vec<Vector3<f64>>,
    /// Force accumulators (N).
    pub force: Vec<Vector3<f64>>,
    /// Torque accumulators (N m).
    pub torque: Vec<Vector3<f64>>,
    /// External force added every step (N), e.g. a tip load (LIGGGHTS `fix addforce`).
    pub external_force: Vec<Vector3<f64>>,
    /// Radii (m).
    pub radius: Vec<f64>,
    /// Masses (kg).
    pub mass: Vec<f64>,
    /// How each particle moves.
    pub motion: Vec<Motion>,
}

impl Particles {
    /// Number of particles.
    pub fn len(&self) -> usize {
        self.pos.len()
    }

    /// True when there is no particle.
    pub fn is_empty(&self) -> bool {
        self.pos.is_empty()
    }

    /// Adds a sphere at rest of radius `radius_m` and density `density_kg_m3`; returns its index.
    pub fn push(&mut self, pos: Vector3<f64>, radius_m: f64, density_kg_m3: f64) -> usize {
        let m = density_kg_m3 * 4.0 / 3.0 * std::f64::consts::PI * radius_m.powi(3);
        self.pos.push(pos);
        self.vel.push(Vector3::zeros());
        self.omega.push(Vector3::zeros());
        self.force.push(Vector3::zeros());
        self.torque.push(Vector3::zeros());
        self.external_force.push(Vector3::zeros());
        self.radius.push(radius_m);
        self.mass.push(m);
        self.motion.push(Motion::Free);
        self.len() - 1
    }

    /// Moment of inertia of sphere `i` (kg m^2): 2/5 m r^2.
    pub fn inertia(&self, i: usize) -> f64 {
        0.4 * self.mass[i] * self.radius[i] * self.radius[i]
    }

    /// The first sphere whose position, velocity, angular velocity or force is not finite, with
    /// the name of that quantity; `None` when all are finite.
    pub fn first_non_finite(&self) -> Option<(usize, &'static str)> {
        let bad = |v: &Vector3<f64>| !(v.x.is_finite() && v.y.is_finite() && v.z.is_finite());
        (0..self.pos.len()).find_map(|i| {
            [
                (&self.pos[i], "position"),
                (&self.vel[i], "velocity"),
                (&self.omega[i], "angular velocity"),
                (&self.force[i], "force"),
            ]
            .into_iter()
            .find_map(|(v, name)| bad(v).then_some((i, name)))
        })
    }

    /// Translational plus rotational kinetic energy (J).
    pub fn kinetic_energy(&self) -> f64 {
        (0..self.len())
            .map(|i| {
                0.5 * self.mass[i] * self.vel[i].norm_squared()
                    + 0.5 * self.inertia(i) * self.omega[i].norm_squared()
            })
            .sum()
    }

    /// Translational and rotational kinetic energy (J), each summed in sphere order.
    pub fn kinetic_energy_parts(&self) -> (f64, f64) {
        let (mut t, mut r) = (0.0, 0.0);
        for i in 0..self.len() {
            t += 0.5 * self.mass[i] * self.vel[i].norm_squared();
            r += 0.5 * self.inertia(i) * self.omega[i].norm_squared();
        }
        (t, r)
    }

    /// Reorders the spheres: slot `new` takes what slot `perm[new]` held.
    pub fn reorder(&mut self, perm: &[u32]) {
        permute(&mut self.pos, perm);
        permute(&mut self.vel, perm);
        permute(&mut self.omega, perm);
        permute(&mut self.force, perm);
        permute(&mut self.torque, perm);
        permute(&mut self.external_force, perm);
        permute(&mut self.radius, perm);
        permute(&mut self.mass, perm);
        permute(&mut self.motion, perm);
    }

    /// Largest sphere speed (m/s).
    pub fn max_speed(&self) -> f64 {
        self.vel.iter().map(|v| v.norm()).fold(0.0, f64::max)
    }
}

/// Reorders a per-sphere list: slot `new` takes what slot `perm[new]` held. A list of another
/// length (not kept per sphere) is left as it is.
pub fn permute<T: Copy>(v: &mut Vec<T>, perm: &[u32]) {
    if v.len() == perm.len() {
        let old = std::mem::take(v);
        v.extend(perm.iter().map(|&o| old[o as usize]));
    }
}
