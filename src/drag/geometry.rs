//! Voxelisation of spheres on a periodic lattice.
//!
//! Cell `(x, y, z)` has its centre at the integer point `(x, y, z)` (lattice units) and index
//! `x + nx (y + ny z)`. A cell is solid when its centre lies inside a sphere (periodic minimum
//! image), so with halfway bounce-back the wall sits half a cell outside the last solid centre.

/// Memory of one lattice cell at the least (bytes): 19 f32 populations, the owner and kind masks.
const BYTES_PER_CELL_MIN: f64 = 19.0 * 4.0 + 5.0;

/// A periodic box of `nx * ny * nz` cells.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Dims {
    /// Cells along x.
    pub nx: usize,
    /// Cells along y.
    pub ny: usize,
    /// Cells along z.
    pub nz: usize,
}

impl Dims {
    /// A cube of `n` cells per side.
    pub fn cube(n: usize) -> Self {
        Dims {
            nx: n,
            ny: n,
            nz: n,
        }
    }

    /// Number of cells.
    pub fn cells(&self) -> usize {
        self.nx * self.ny * self.nz
    }

    /// Refuses a lattice whose populations (19 f32 per cell, the least any precision stores) and
    /// cell masks would not fit in this machine's memory, before anything is allocated.
    pub fn check_memory(&self) -> crate::Result<()> {
        let cells = self.nx as f64 * self.ny as f64 * self.nz as f64;
        let bytes = cells * BYTES_PER_CELL_MIN;
        let mem = crate::cost::machine_memory_bytes().unwrap_or(f64::INFINITY);
        if cells >= 1e6 && bytes > mem {
            return Err(crate::Error::input(format!(
                "--box / --resolution: a lattice of {}x{}x{} = {cells:.3e} cells needs at least {} \
                 of memory, more than this machine has ({}); use a smaller box or resolution",
                self.nx,
                self.ny,
                self.nz,
                crate::cost::human_bytes(bytes),
                crate::cost::human_bytes(mem)
            )));
        }
        Ok(())
    }

    /// Linear index of cell `(x, y, z)`.
    #[inline(always)]
    pub fn index(&self, x: usize, y: usize, z: usize) -> usize {
        x + self.nx * (y + self.ny * z)
    }
}

/// A sphere in lattice units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sphere {
    /// Centre (lattice units; cell centres are at integers).
    pub centre: [f64; 3],
    /// Radius (lattice units).
    pub radius: f64,
}

/// Marks as solid every cell whose centre lies inside one of `spheres` (periodic images
/// included). Cost: the bounding boxes of the spheres, not the whole box.
pub fn voxelise(dims: Dims, spheres: &[Sphere]) -> Vec<bool> {
    owners(dims, spheres).iter().map(|&o| o != NONE).collect()
}

/// Owner value of a fluid cell in [`owners`].
pub const NONE: u32 = u32::MAX;

/// For every cell, the index of the first sphere containing its centre, or [`NONE`].
pub fn owners(dims: Dims, spheres: &[Sphere]) -> Vec<u32> {
    let mut owner = vec![NONE; dims.cells()];
    let n = [dims.nx as i64, dims.ny as i64, dims.nz as i64];
    for (k, s) in spheres.iter().enumerate() {
        let r2 = s.radius * s.radius;
        let lo: [i64; 3] = std::array::from_fn(|a| (s.centre[a] - s.radius).ceil() as i64);
        let hi: [i64; 3] = std::array::from_fn(|a| (s.centre[a] + s.radius).floor() as i64);
        for z in lo[2]..=hi[2] {
            let dz = z as f64 - s.centre[2];
            for y in lo[1]..=hi[1] {
                let dy = y as f64 - s.centre[1];
                for x in lo[0]..=hi[0] {
                    let dx = x as f64 - s.centre[0];
                    if dx * dx + dy * dy + dz * dz <= r2 {
                        let w = |v: i64, m: i64| v.rem_euclid(m) as usize;
                        let idx = dims.index(w(x, n[0]), w(y, n[1]), w(z, n[2]));
                        if owner[idx] == NONE {
                            owner[idx] = k as u32;
                        }
                    }
                }
            }
        }
    }
    owner
}

/// Wall distances for interpolated bounce-back: for every fluid cell with a solid neighbour,
/// `(cell, q)` where `q[i]` in (0, 1] is the fraction of the link `x -> x + c_i` at which it
/// meets the surface of the sphere owning `x + c_i` (0 where `x + c_i` is fluid). The periodic
/// image of the sphere nearest to `x` is used.
pub fn wall_fractions(
    dims: Dims,
    spheres: &[Sphere],
    owner: &[u32],
) -> Vec<(usize, [f32; super::lattice::Q])> {
    use super::lattice::{C, Q};
    let mut out = Vec::new();
    let n = [dims.nx, dims.ny, dims.nz];
    for z in 0..dims.nz {
        for y in 0..dims.ny {
            for x in 0..dims.nx {
                let idx = dims.index(x, y, z);
                if owner[idx] != NONE {
                    continue;
                }
                let p = [x, y, z];
                let mut q = [0.0f32; Q];
                let mut any = false;
                for i in 1..Q {
                    let nb: [usize; 3] = std::array::from_fn(|a| {
                        (p[a] as i64 + C[i][a] as i64).rem_euclid(n[a] as i64) as usize
                    });
                    let o = owner[dims.index(nb[0], nb[1], nb[2])];
                    if o == NONE {
                        continue;
                    }
                    let s = &spheres[o as usize];
                    // x relative to the nearest periodic image of the centre.
                    let d: [f64; 3] = std::array::from_fn(|a| {
                        let l = n[a] as f64;
                        let v = p[a] as f64 - s.centre[a];
                        v - l * (v / l).round()
                    });
                    let c: [f64; 3] = std::array::from_fn(|a| C[i][a] as f64);
                    // |d + t c|^2 = r^2, smallest root in (0, 1].
                    let aa = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
                    let bb = 2.0 * (d[0] * c[0] + d[1] * c[1] + d[2] * c[2]);
                    let cc = d[0] * d[0] + d[1] * d[1] + d[2] * d[2] - s.radius * s.radius;
                    let disc = (bb * bb - 4.0 * aa * cc).max(0.0);
                    let t = (-bb - disc.sqrt()) / (2.0 * aa);
                    q[i] = t.clamp(1e-3, 1.0) as f32;
                    any = true;
                }
                if any {
                    out.push((idx, q));
                }
            }
        }
    }
    out
}

/// Number of solid cells.
pub fn count_solid(solid: &[bool]) -> usize {
    solid.iter().filter(|&&s| s).count()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn sphere_volume_converges() {
        // A voxelised sphere of radius 10 has the sphere's volume to within the lattice-point
        // count error of a ball (about r^1.5 ~ 30 cells, 0.7 % of 4189): 1 %.
        let d = Dims::cube(32);
        let s = Sphere {
            centre: [15.3, 16.1, 15.7],
            radius: 10.0,
        };
        let v = count_solid(&voxelise(d, &[s])) as f64;
        let exact = 4.0 / 3.0 * std::f64::consts::PI * 1000.0;
        assert!((v / exact - 1.0).abs() < 0.01, "{v} vs {exact}");
    }

    #[test]
    fn wall_fractions_on_an_axis() {
        // Sphere of radius 2.3 at the origin: the cell (3, 0, 0) sees the solid cell (2, 0, 0)
        // along -x; the surface is at x = 2.3, i.e. at q = 0.7 of the link (f32 rounding).
        let d = Dims::cube(16);
        let s = [Sphere {
            centre: [0.0, 0.0, 0.0],
            radius: 2.3,
        }];
        let owner = owners(d, &s);
        let w = wall_fractions(d, &s, &owner);
        let (_, q) = w.iter().find(|(c, _)| *c == d.index(3, 0, 0)).unwrap();
        assert!((q[2] as f64 - 0.7).abs() < 1e-6, "q = {}", q[2]);
        assert_eq!(q[1], 0.0);
    }

    #[test]
    fn periodic_images_wrap() {
        // A sphere centred on a corner is split over the eight corners: same count as centred.
        let d = Dims::cube(16);
        let a = count_solid(&voxelise(
            d,
            &[Sphere {
                centre: [0.0, 0.0, 0.0],
                radius: 3.0,
            }],
        ));
        let b = count_solid(&voxelise(
            d,
            &[Sphere {
                centre: [8.0, 8.0, 8.0],
                radius: 3.0,
            }],
        ));
        assert_eq!(a, b);
        assert!(a > 0);
    }
}
