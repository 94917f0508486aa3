//! A rigid triangle mesh with a broad phase, for meshes of thousands of triangles against tens of
//! thousands of spheres (the mill's chamber and stirrer).
//!
//! The mesh is split into coplanar regions ([`crate::dem::mesh::regions`], one contact per sphere
//! and region as LIGGGHTS gets one per flat face), and every triangle is binned into a static
//! uniform grid of cells, inflated by the largest sphere radius it will be asked about. A query
//! reads the one cell holding the sphere centre and runs the closest-point test only on the
//! triangles listed there.
//!
//! Why a uniform grid and not parry3d-f64's `TriMesh`/`Qbvh`: the spheres are all of one size
//! and fill the chamber densely, so one cell read per sphere beats a tree descent; the grid is
//! built once (the mesh is static in its own frame: a rotating stirrer is queried in its body
//! frame); the cell lists keep the region of each triangle, which the LIGGGHTS-style one contact
//! per flat face needs (parry's trimesh queries return the nearest triangle, not one contact per
//! face); and it keeps a second geometry crate out of the build. About sixty lines.

use super::mesh::{regions, MeshRegion, Triangle};
use crate::error::{Error, Result};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// A triangle mesh in its own (body) frame with a uniform-grid broad phase.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct MeshGrid {
    /// Coplanar regions of the mesh.
    pub regions: Vec<MeshRegion>,
    /// Grid origin (m).
    lo: V3,
    /// Cell edge (m) and its inverse (1/m).
    cell_m: f64,
    inv_cell: f64,
    /// Cells per axis.
    dims: [usize; 3],
    /// Start of each cell's entries in `entries` (CSR, one more than the cell count).
    start: Vec<u32>,
    /// (region, triangle within the region), sorted by region within a cell.
    entries: Vec<(u32, u32)>,
    /// Largest sphere radius the grid answers for (m).
    pub reach_m: f64,
    /// Number of triangles.
    pub n_triangles: usize,
}

/// One contact of a sphere with a mesh: the region, the unit normal toward the sphere and the
/// overlap (m), in the mesh frame.
#[derive(Debug, Clone, Copy)]
pub struct MeshContact {
    /// Region index.
    pub region: u32,
    /// Unit normal from the mesh toward the sphere centre.
    pub normal: V3,
    /// Overlap (m), > 0.
    pub delta_m: f64,
}

impl MeshGrid {
    /// Builds regions and the grid for spheres of radius up to `reach_m` (m), with cells of about
    /// `cell_m` (m; a sphere diameter is a good choice).
    pub fn new(tris: &[Triangle], reach_m: f64, cell_m: f64) -> Result<Self> {
        if tris.is_empty() {
            return Err(Error::input("mesh without triangles"));
        }
        if !(reach_m > 0.0 && cell_m > 0.0 && reach_m.is_finite() && cell_m.is_finite()) {
            return Err(Error::input(format!(
                "mesh grid: reach {reach_m} m and cell {cell_m} m must be positive"
            )));
        }
        Ok(Self::from_regions(
            regions(tris),
            tris.len(),
            reach_m,
            cell_m,
        ))
    }

    /// The same mesh (same regions, same indices) with a grid for spheres up to `reach_m` (m).
    pub fn with_reach(&self, reach_m: f64) -> Self {
        Self::from_regions(self.regions.clone(), self.n_triangles, reach_m, self.cell_m)
    }

    fn from_regions(
        regions: Vec<MeshRegion>,
        n_triangles: usize,
        reach_m: f64,
        cell_m: f64,
    ) -> Self {
        let mut lo = V3::repeat(f64::INFINITY);
        let mut hi = V3::repeat(f64::NEG_INFINITY);
        for t in regions.iter().flat_map(|g| g.triangles.iter()) {
            for v in t {
                lo = lo.inf(v);
                hi = hi.sup(v);
            }
        }
        lo -= V3::repeat(reach_m + cell_m);
        hi += V3::repeat(reach_m + cell_m);
        let mut cell = cell_m;
        // Keep the grid below ~4e6 cells whatever the mesh size.
        while ((hi - lo) / cell).iter().map(|e| e.ceil()).product::<f64>() > 4.0e6 {
            cell *= 1.5;
        }
        let dims = [0, 1, 2].map(|a| (((hi[a] - lo[a]) / cell).ceil() as usize).max(1));
        let n_cells = dims[0] * dims[1] * dims[2];
        let mut per_cell: Vec<Vec<(u32, u32)>> = vec![Vec::new(); n_cells];
        for (g, reg) in regions.iter().enumerate() {
            for (k, t) in reg.triangles.iter().enumerate() {
                let mut a = t[0].inf(&t[1]).inf(&t[2]);
                let mut b = t[0].sup(&t[1]).sup(&t[2]);
                a -= V3::repeat(reach_m);
                b += V3::repeat(reach_m);
                let ia = [0, 1, 2].map(|d| ((a[d] - lo[d]) / cell).floor().max(0.0) as usize);
                let ib =
                    [0, 1, 2].map(|d| (((b[d] - lo[d]) / cell).floor() as usize).min(dims[d] - 1));
                for z in ia[2]..=ib[2] {
                    for y in ia[1]..=ib[1] {
                        for x in ia[0]..=ib[0] {
                            // Drop cells the triangle cannot reach (a slanted triangle's box is
                            // mostly empty): distance from the cell centre to the triangle.
                            let c =
                                lo + V3::new(x as f64 + 0.5, y as f64 + 0.5, z as f64 + 0.5) * cell;
                            let (q, _) = super::mesh::closest_point_on_triangle(&c, t);
                            let half_diag = 0.5 * 3f64.sqrt() * cell;
                            if (c - q).norm() > reach_m + half_diag {
                                continue;
                            }
                            per_cell[(z * dims[1] + y) * dims[0] + x].push((g as u32, k as u32));
                        }
                    }
                }
            }
        }
        let mut start = Vec::with_capacity(n_cells + 1);
        let mut entries = Vec::new();
        for mut list in per_cell {
            start.push(entries.len() as u32);
            list.sort_unstable();
            entries.extend(list);
        }
        start.push(entries.len() as u32);
        Self {
            regions,
            lo,
            cell_m: cell,
            inv_cell: 1.0 / cell,
            dims,
            start,
            entries,
            reach_m,
            n_triangles,
        }
    }

    /// The entries (region, triangle) of the cell holding `x`; empty outside the grid.
    #[inline]
    fn cell_list(&self, x: &V3) -> &[(u32, u32)] {
        let mut idx = [0usize; 3];
        for a in 0..3 {
            let f = ((x[a] - self.lo[a]) * self.inv_cell).floor();
            if !(f >= 0.0 && f < self.dims[a] as f64) {
                return &[];
            }
            idx[a] = f as usize;
        }
        let c = (idx[2] * self.dims[1] + idx[1]) * self.dims[0] + idx[0];
        &self.entries[self.start[c] as usize..self.start[c + 1] as usize]
    }

    /// Every triangle within `q <= reach_m` (m) of `x` (plus 1e-9 m for round-off), as (region,
    /// triangle) in increasing order, written to `out`; `None` when there are more than
    /// `out.len()`. A sphere of radius `r` that has moved less than `q - r` from `x` touches no
    /// other triangle, so [`MeshGrid::touch_entries`] over these gives what
    /// [`MeshGrid::touch`] gives (the mill's per-bead wall candidate list).
    #[inline]
    pub fn gather(&self, x: &V3, q: f64, out: &mut [(u32, u32)]) -> Option<usize> {
        debug_assert!(q <= self.reach_m);
        let q2 = (q + 1e-9) * (q + 1e-9);
        let mut n = 0;
        for &(g, t) in self.cell_list(x) {
            let tri = &self.regions[g as usize].triangles[t as usize];
            if (0..3).any(|a| {
                x[a] + q < tri[0][a].min(tri[1][a]).min(tri[2][a])
                    || x[a] - q > tri[0][a].max(tri[1][a]).max(tri[2][a])
            }) {
                continue;
            }
            let (c, _) = super::mesh::closest_point_on_triangle(x, tri);
            if (x - c).norm_squared() < q2 {
                if n == out.len() {
                    return None;
                }
                out[n] = (g, t);
                n += 1;
            }
        }
        Some(n)
    }

    /// As [`MeshGrid::touch`], looking only at `entries` ((region, triangle), increasing), which
    /// must hold every triangle within `r` of `x`.
    #[inline]
    pub fn touch_entries(
        &self,
        x: &V3,
        r: f64,
        list: &[(u32, u32)],
        out: &mut [MeshContact],
    ) -> usize {
        let mut n = 0;
        let mut k = 0;
        while k < list.len() && n < out.len() {
            let g = list[k].0;
            let mut e = k;
            while e < list.len() && list[e].0 == g {
                e += 1;
            }
            let reg = &self.regions[g as usize];
            if let Some((normal, delta_m)) =
                reg.touch_among(x, r, list[k..e].iter().map(|&(_, t)| t as usize))
            {
                out[n] = MeshContact {
                    region: g,
                    normal,
                    delta_m,
                };
                n += 1;
            }
            k = e;
        }
        n
    }

    /// Every contact of a sphere at `x` (mesh frame) of radius `r <= reach_m`, written to `out`
    /// (at most `out.len()`; the count is returned). Regions come in increasing order.
    #[inline]
    pub fn touch(&self, x: &V3, r: f64, out: &mut [MeshContact]) -> usize {
        self.touch_entries(x, r, self.cell_list(x), out)
    }

    /// Cell edge (m).
    pub fn cell_m(&self) -> f64 {
        self.cell_m
    }

    /// Entries (triangle references) per non-empty cell, on average: the broad phase's cost.
    pub fn mean_entries_per_used_cell(&self) -> f64 {
        let used = self.start.windows(2).filter(|w| w[1] > w[0]).count();
        if used == 0 {
            0.0
        } else {
            self.entries.len() as f64 / used as f64
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn grid_matches_brute_force_on_a_box() {
        // A closed unit box, normals inward, against random points.
        let v = V3::new;
        let q = |a: V3, b: V3, c: V3, d: V3| vec![[a, b, c], [a, c, d]];
        let mut t = Vec::new();
        t.extend(q(
            v(0., 0., 0.),
            v(1., 0., 0.),
            v(1., 1., 0.),
            v(0., 1., 0.),
        ));
        t.extend(q(
            v(0., 0., 1.),
            v(0., 1., 1.),
            v(1., 1., 1.),
            v(1., 0., 1.),
        ));
        t.extend(q(
            v(0., 0., 0.),
            v(0., 0., 1.),
            v(1., 0., 1.),
            v(1., 0., 0.),
        ));
        t.extend(q(
            v(0., 1., 0.),
            v(1., 1., 0.),
            v(1., 1., 1.),
            v(0., 1., 1.),
        ));
        t.extend(q(
            v(0., 0., 0.),
            v(0., 1., 0.),
            v(0., 1., 1.),
            v(0., 0., 1.),
        ));
        t.extend(q(
            v(1., 0., 0.),
            v(1., 0., 1.),
            v(1., 1., 1.),
            v(1., 1., 0.),
        ));
        let g = MeshGrid::new(&t, 0.1, 0.07).unwrap();
        let wide = g.with_reach(0.15);
        let mut out = [MeshContact {
            region: 0,
            normal: V3::zeros(),
            delta_m: 0.0,
        }; 8];
        let mut s = 12345u64;
        let mut rnd = || {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64
        };
        for _ in 0..2000 {
            let x = v(rnd() * 1.3 - 0.15, rnd() * 1.3 - 0.15, rnd() * 1.3 - 0.15);
            let r = 0.02 + 0.08 * rnd();
            let brute: Vec<(usize, V3, f64)> = g
                .regions
                .iter()
                .enumerate()
                .filter_map(|(k, reg)| reg.touch(&x, r).map(|(nn, d)| (k, nn, d)))
                .collect();
            // The candidate list of a wider grid, then a query from a point moved less than the
            // skin: the same contacts as the grid's own query there.
            let mut cand = [(0u32, 0u32); 16];
            let m = wide.gather(&x, r + 0.05, &mut cand).unwrap();
            let y = x + 0.049 * v(rnd() - 0.5, rnd() - 0.5, rnd() - 0.5).normalize();
            let mut a = out;
            let na = g.touch(&y, r, &mut a);
            let nb = g.touch_entries(&y, r, &cand[..m], &mut out);
            assert_eq!(na, nb, "moved to {y:?}");
            for (c, b) in a[..na].iter().zip(&out[..nb]) {
                assert_eq!(
                    (c.region, c.normal, c.delta_m),
                    (b.region, b.normal, b.delta_m)
                );
            }
            let n = g.touch(&x, r, &mut out);
            assert_eq!(n, brute.len(), "at {x:?}");
            for (c, b) in out[..n].iter().zip(&brute) {
                assert_eq!(c.region as usize, b.0);
                assert_eq!(c.normal, b.1);
                assert_eq!(c.delta_m, b.2);
            }
        }
    }
}
