//! Mill geometry without STL files: a closed cylindrical chamber (axis z, z in [0, L]) and a
//! stirrer of a shaft with solid discs, meshed the way the reference's `gen_mesh.py` does it
//! (inscribed polygons of `n_theta` segments, end caps as a centre fan plus rings), and a bead
//! bed placed on an FCC lattice in the free volume from a filling ratio.

use crate::dem::mesh::Triangle;
use crate::error::{Error, Result};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use serde::{Deserialize, Serialize};

type V3 = Vector3<f64>;

/// An analytic disc mill (m).
#[derive(Debug, Clone, Serialize, Deserialize, PartialEq)]
#[serde(deny_unknown_fields)]
pub struct AnalyticGeometry {
    /// Chamber inner diameter (m).
    pub chamber_diameter_m: f64,
    /// Chamber length along z (m).
    pub chamber_length_m: f64,
    /// Shaft diameter (m).
    pub shaft_diameter_m: f64,
    /// Disc diameter (m).
    pub disc_diameter_m: f64,
    /// Disc thickness (m).
    pub disc_thickness_m: f64,
    /// Disc centres along z (m).
    pub disc_z_m: Vec<f64>,
    /// Segments of every circle.
    #[serde(default = "default_n_theta")]
    pub n_theta: usize,
}

fn default_n_theta() -> usize {
    64
}

fn circle(r: f64, k: usize, n: usize, z: f64) -> V3 {
    let t = std::f64::consts::TAU * k as f64 / n as f64;
    V3::new(r * t.cos(), r * t.sin(), z)
}

fn quad(out: &mut Vec<Triangle>, a: V3, b: V3, c: V3, d: V3) {
    out.push([a, b, c]);
    out.push([a, c, d]);
}

fn side(out: &mut Vec<Triangle>, r: f64, z0: f64, z1: f64, n: usize, rows: usize) {
    for j in 0..rows {
        let za = z0 + (z1 - z0) * j as f64 / rows as f64;
        let zb = z0 + (z1 - z0) * (j + 1) as f64 / rows as f64;
        for k in 0..n {
            quad(
                out,
                circle(r, k, n, za),
                circle(r, k + 1, n, za),
                circle(r, k + 1, n, zb),
                circle(r, k, n, zb),
            );
        }
    }
}

fn annulus(out: &mut Vec<Triangle>, radii: &[f64], z: f64, n: usize) {
    for w in radii.windows(2) {
        for k in 0..n {
            if w[0] == 0.0 {
                out.push([
                    V3::new(0.0, 0.0, z),
                    circle(w[1], k, n, z),
                    circle(w[1], k + 1, n, z),
                ]);
            } else {
                quad(
                    out,
                    circle(w[0], k, n, z),
                    circle(w[1], k, n, z),
                    circle(w[1], k + 1, n, z),
                    circle(w[0], k + 1, n, z),
                );
            }
        }
    }
}

impl AnalyticGeometry {
    /// The mill's walls as the suspension lattice sees them: the chamber at rest, shaft and discs
    /// turning with the stirrer.
    pub fn flow_shape(&self) -> crate::dem::suspension::DiscMill {
        crate::dem::suspension::DiscMill {
            chamber_radius_m: 0.5 * self.chamber_diameter_m,
            length_m: self.chamber_length_m,
            shaft_radius_m: 0.5 * self.shaft_diameter_m,
            disc_radius_m: 0.5 * self.disc_diameter_m,
            disc_half_thickness_m: 0.5 * self.disc_thickness_m,
            disc_z_m: self.disc_z_m.clone(),
        }
    }

    /// Checks the dimensions; errors name the field.
    pub fn validate(&self) -> Result<()> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(Error::input(format!(
                    "geometry.analytic.{name} = {v}: must be positive"
                )))
            }
        };
        pos("chamber_diameter_m", self.chamber_diameter_m)?;
        pos("chamber_length_m", self.chamber_length_m)?;
        pos("shaft_diameter_m", self.shaft_diameter_m)?;
        pos("disc_diameter_m", self.disc_diameter_m)?;
        pos("disc_thickness_m", self.disc_thickness_m)?;
        if self.disc_diameter_m >= self.chamber_diameter_m
            || self.shaft_diameter_m >= self.disc_diameter_m
        {
            return Err(Error::input(format!(
                "geometry.analytic: need shaft ({}) < disc ({}) < chamber ({}) diameter",
                self.shaft_diameter_m, self.disc_diameter_m, self.chamber_diameter_m
            )));
        }
        for &z in &self.disc_z_m {
            let h = 0.5 * self.disc_thickness_m;
            if !(z - h > 0.0 && z + h < self.chamber_length_m) {
                return Err(Error::input(format!(
                    "geometry.analytic.disc_z_m: a disc at z = {z} m does not fit in [0, {}] m",
                    self.chamber_length_m
                )));
            }
        }
        if self.n_theta < 8 {
            return Err(Error::input(format!(
                "geometry.analytic.n_theta = {}: need at least 8",
                self.n_theta
            )));
        }
        Ok(())
    }

    /// Chamber triangles: side wall (rows of about 10 mm) and both end caps.
    pub fn chamber(&self) -> Vec<Triangle> {
        let (r, l, n) = (
            0.5 * self.chamber_diameter_m,
            self.chamber_length_m,
            self.n_theta,
        );
        let mut t = Vec::new();
        side(&mut t, r, 0.0, l, n, ((l / 0.01).round() as usize).max(1));
        let radii: Vec<f64> = (0..=4).map(|i| r * i as f64 / 4.0).collect();
        annulus(&mut t, &radii, 0.0, n);
        annulus(&mut t, &radii, l, n);
        t
    }

    /// Stirrer triangles in the body frame: shaft segments between the discs and walls, disc
    /// faces and rims.
    pub fn stirrer(&self) -> Vec<Triangle> {
        let (rs, rd, td, n) = (
            0.5 * self.shaft_diameter_m,
            0.5 * self.disc_diameter_m,
            self.disc_thickness_m,
            self.n_theta,
        );
        let mut zs = self.disc_z_m.clone();
        zs.sort_by(f64::total_cmp);
        let mut edges = vec![0.0];
        for &z in &zs {
            edges.push(z - 0.5 * td);
            edges.push(z + 0.5 * td);
        }
        edges.push(self.chamber_length_m);
        let mut t = Vec::new();
        for w in edges.chunks(2) {
            if w[1] - w[0] > 1e-12 {
                side(
                    &mut t,
                    rs,
                    w[0],
                    w[1],
                    n,
                    (((w[1] - w[0]) / 0.01).round() as usize).max(1),
                );
            }
        }
        for &z in &zs {
            let radii = [rs, 0.5 * (rs + rd), rd];
            annulus(&mut t, &radii, z - 0.5 * td, n);
            annulus(&mut t, &radii, z + 0.5 * td, n);
            side(&mut t, rd, z - 0.5 * td, z + 0.5 * td, n, 1);
        }
        t
    }

    /// Net free volume (chamber less shaft and discs) of the exact cylinders (m3).
    pub fn free_volume_m3(&self) -> f64 {
        let pi = std::f64::consts::PI;
        let (r, rs, rd) = (
            0.5 * self.chamber_diameter_m,
            0.5 * self.shaft_diameter_m,
            0.5 * self.disc_diameter_m,
        );
        pi * r * r * self.chamber_length_m
            - pi * rs * rs * self.chamber_length_m
            - self.disc_z_m.len() as f64 * pi * (rd * rd - rs * rs) * self.disc_thickness_m
    }

    /// True when a sphere of radius `rb` at `x` lies in the free volume (clear of every wall
    /// by `gap`, m).
    pub fn is_free(&self, x: &V3, rb: f64, gap: f64) -> bool {
        let c = rb + gap;
        let r = (x.x * x.x + x.y * x.y).sqrt();
        // Polygon walls lie inside the nominal circle by up to r (1 - cos(pi/n)).
        let poly = 1.0 - (std::f64::consts::PI / self.n_theta as f64).cos();
        let rc = 0.5 * self.chamber_diameter_m * (1.0 - poly);
        if r > rc - c || x.z < c || x.z > self.chamber_length_m - c {
            return false;
        }
        if r < 0.5 * self.shaft_diameter_m + c {
            return false;
        }
        let rd = 0.5 * self.disc_diameter_m;
        for &z in &self.disc_z_m {
            if (x.z - z).abs() < 0.5 * self.disc_thickness_m + c && r < rd + c {
                return false;
            }
        }
        true
    }

    /// A bead bed of `count` beads of radius `rb` (m) on an FCC lattice (0.5 % clearance between
    /// neighbours, a small seeded jitter), filled from the lowest sites along `gravity` up.
    /// Errors when the free volume cannot hold them: a filling ratio above the packing limit.
    pub fn bead_bed(&self, count: usize, rb: f64, gravity: &V3, seed: u64) -> Result<Vec<V3>> {
        let a = 2.0 * rb * 1.005 * std::f64::consts::SQRT_2; // FCC cube edge
        let r = 0.5 * self.chamber_diameter_m;
        let l = self.chamber_length_m;
        let cells = |ext: f64| (ext / a).ceil() as i64 + 1;
        let (nx, nz) = (cells(2.0 * r), cells(l));
        // Lattice origin one clearance inside the chamber's lower corner: the lowest layers sit
        // just clear of the end cap and the wall, so the bed settles within a few ms.
        let c = 1.02 * rb + 1e-9;
        let origin = V3::new(-r + c, -r + c, c);
        let basis = [
            V3::new(0.0, 0.0, 0.0),
            V3::new(0.5, 0.5, 0.0),
            V3::new(0.5, 0.0, 0.5),
            V3::new(0.0, 0.5, 0.5),
        ];
        let mut sites = Vec::new();
        for iz in 0..=nz {
            for iy in 0..=nx {
                for ix in 0..=nx {
                    for b in &basis {
                        let x =
                            origin + V3::new(ix as f64 + b.x, iy as f64 + b.y, iz as f64 + b.z) * a;
                        if self.is_free(&x, rb, 0.02 * rb) {
                            sites.push(x);
                        }
                    }
                }
            }
        }
        if sites.len() < count {
            return Err(Error::input(format!(
                "beads: {count} beads of diameter {} m do not fit in the free volume (at most {} \
                 on a lattice): the filling ratio is above the packing limit",
                2.0 * rb,
                sites.len()
            )));
        }
        let down = if gravity.norm() > 0.0 {
            gravity.normalize()
        } else {
            -V3::y()
        };
        // Lowest first; ties broken by position so the order is fixed.
        sites.sort_by(|p, q| {
            q.dot(&down)
                .total_cmp(&p.dot(&down))
                .then(p.x.total_cmp(&q.x))
                .then(p.y.total_cmp(&q.y))
                .then(p.z.total_cmp(&q.z))
        });
        sites.truncate(count);
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for s in &mut sites {
            // Jitter below the 0.5 % clearance (+ 2 % wall gap): no initial overlaps.
            let j = 0.002 * rb;
            *s += V3::new(
                rng.gen_range(-j..j),
                rng.gen_range(-j..j),
                rng.gen_range(-j..j),
            );
        }
        Ok(sites)
    }
}
