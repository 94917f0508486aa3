//! A flat copy of a [`MeshGrid`]'s triangles for the per-sphere wall query of
//! [`super::MeshWalls`]: every triangle with its bounding box and unit normal in one contiguous
//! array, so that a sphere's candidate triangles are read without chasing each region's vectors
//! (the wall phase is bound by those cache misses otherwise).
//!
//! [`FlatMesh::touch_entries`] gives what [`MeshGrid::touch_entries`] gives, bit for bit: the same
//! bounding-box cull, the same closest point ([`closest_point_on_triangle`]) and the same choice
//! of the closest triangle per region; when that triangle's closest feature is its face, the
//! contact is the plane contact, computed here from the same normal (the formula of
//! `dem::mesh`); on an edge or a vertex (region boundaries, shared features) it asks the region
//! itself ([`crate::dem::mesh::MeshRegion::touch_among`]) over the same candidates.

use crate::dem::mesh::{closest_point_on_triangle, Feature, Triangle};
use crate::dem::mesh_grid::{MeshContact, MeshGrid};
use nalgebra::Vector3;

type V3 = Vector3<f64>;

/// One triangle with what the query reads of it.
#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct FlatTri {
    /// Vertices (m, body frame).
    tri: Triangle,
    /// Bounding box, lower and upper corner (m).
    lo: [f64; 3],
    hi: [f64; 3],
    /// Unit normal, right-handed from the vertex order (as `dem::mesh`).
    normal: V3,
    /// Region of the grid, and the triangle's index within it.
    region: u32,
    local: u32,
}

/// The triangles of a [`MeshGrid`] in one array, indexed by region start + triangle, and the
/// mesh's profile about the z axis.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct FlatMesh {
    /// Index of each region's first triangle in `tris`.
    start: Vec<u32>,
    tris: Vec<FlatTri>,
    /// Profile about the z axis: the lowest bin's lower edge and the bin height (m).
    prof_z0: f64,
    prof_dz: f64,
    /// Per z bin: the largest distance from the z axis of any triangle reaching into the bin
    /// (m; negative for none).
    prof_r: Vec<f64>,
    /// Candidate grid of [`FlatMesh::gather`]: lower corner (m), inverse cell size (1/m), cells
    /// per axis, each cell's first entry, the entries (flat indices, increasing per cell) and
    /// the reach (m) the cells hold every triangle within.
    g_lo: [f64; 3],
    g_inv: f64,
    g_dims: [usize; 3],
    g_start: Vec<u32>,
    g_entries: Vec<u32>,
    g_reach: f64,
}

impl FlatMesh {
    /// The flat copy of `grid`'s regions.
    pub fn new(grid: &MeshGrid) -> Self {
        let mut start = Vec::with_capacity(grid.regions.len());
        let mut tris = Vec::with_capacity(grid.n_triangles);
        for (g, reg) in grid.regions.iter().enumerate() {
            start.push(tris.len() as u32);
            for (k, t) in reg.triangles.iter().enumerate() {
                let lo = [0, 1, 2].map(|a| t[0][a].min(t[1][a]).min(t[2][a]));
                let hi = [0, 1, 2].map(|a| t[0][a].max(t[1][a]).max(t[2][a]));
                tris.push(FlatTri {
                    tri: *t,
                    lo,
                    hi,
                    normal: (t[1] - t[0]).cross(&(t[2] - t[0])).normalize(),
                    region: g as u32,
                    local: k as u32,
                });
            }
        }
        // Bins of half a grid cell along z; a triangle's largest distance from the axis is at
        // a vertex (the distance is convex).
        let (mut z0, mut z1) = (f64::INFINITY, f64::NEG_INFINITY);
        for t in &tris {
            z0 = z0.min(t.lo[2]);
            z1 = z1.max(t.hi[2]);
        }
        let dz = 0.5 * grid.cell_m();
        let bins = (((z1 - z0) / dz).floor() as usize + 1).min(1 << 20);
        let mut prof_r = vec![-1.0f64; bins];
        for t in &tris {
            let rv = t.tri.iter().map(|v| v.x.hypot(v.y)).fold(0.0, f64::max);
            let b0 = (((t.lo[2] - z0) / dz).floor() as usize).min(bins - 1);
            let b1 = (((t.hi[2] - z0) / dz).floor() as usize).min(bins - 1);
            for r in &mut prof_r[b0..=b1] {
                *r = r.max(rv);
            }
        }
        let (g_lo, g_inv, g_dims, g_start, g_entries) =
            gather_grid(&tris, grid.reach_m, grid.cell_m());
        Self {
            start,
            tris,
            prof_z0: z0,
            prof_dz: dz,
            prof_r,
            g_lo,
            g_inv,
            g_dims,
            g_start,
            g_entries,
            g_reach: grid.reach_m,
        }
    }

    /// As [`MeshGrid::gather`] of the grid this was made from (the same reach): every triangle
    /// within `q <= reach_m` (m) of `x` (plus 1e-9 m for round-off), as flat indices in
    /// increasing order, written to `out`; `None` when there are more than `out.len()`. The same
    /// tests in the same order (bounding box, closest point), from this table's contiguous
    /// triangles and boxes, with a plane cull before the closest point; the same set.
    pub fn gather(&self, x: &V3, q: f64, out: &mut [u32]) -> Option<usize> {
        debug_assert!(q <= self.g_reach);
        let q2 = (q + 1e-9) * (q + 1e-9);
        let mut c = 0;
        for a in (0..3).rev() {
            let f = ((x[a] - self.g_lo[a]) * self.g_inv).floor();
            if !(f >= 0.0 && f < self.g_dims[a] as f64) {
                return Some(0);
            }
            c = c * self.g_dims[a] + f as usize;
        }
        let list = &self.g_entries[self.g_start[c] as usize..self.g_start[c + 1] as usize];
        let mut n = 0;
        for &t in list {
            let ft = &self.tris[t as usize];
            if (0..3).any(|a| x[a] + q < ft.lo[a] || x[a] - q > ft.hi[a]) {
                continue;
            }
            // Farther from the plane than `q + 1e-9` (with a relative 1e-9 above the round-off):
            // farther from the triangle.
            if (x - ft.tri[0]).dot(&ft.normal).abs() > (q + 1e-9) * (1.0 + 1e-9) {
                continue;
            }
            let (cp, _) = closest_point_on_triangle(x, &ft.tri);
            if (x - cp).norm_squared() < q2 {
                if n == out.len() {
                    return None;
                }
                out[n] = t;
                n += 1;
            }
        }
        Some(n)
    }

    /// True when a triangle of `list` (flat indices) lies within `q` (m) of `x` (body frame).
    pub fn any_within(&self, x: &V3, q: f64, list: &[u32]) -> bool {
        list.iter().any(|&t| {
            let (cp, _) = closest_point_on_triangle(x, &self.tris[t as usize].tri);
            (x - cp).norm_squared() < q * q
        })
    }

    /// A lower bound (m) of the distance from a point at distance `rho` from the z axis and at
    /// height `z` (m, body frame) to every triangle, from the mesh's profile about the axis, up
    /// to `cap` (m; returned when the mesh is farther). It does not change when the mesh turns
    /// about the z axis.
    pub fn axial_clearance(&self, rho: f64, z: f64, cap: f64) -> f64 {
        let (z0, dz) = (self.prof_z0, self.prof_dz);
        let nb = self.prof_r.len();
        let lo = ((z - cap - z0) / dz).floor().max(0.0);
        let hi = ((z + cap - z0) / dz).floor();
        if !(hi >= 0.0 && lo < nb as f64) {
            return cap;
        }
        let (lo, hi) = (lo as usize, (hi as usize).min(nb - 1));
        let mut d2 = cap * cap;
        for (b, &rb) in self.prof_r.iter().enumerate().take(hi + 1).skip(lo) {
            if rb < 0.0 {
                continue;
            }
            let zb = z0 + b as f64 * dz;
            let ez = (zb - z).max(z - (zb + dz)).max(0.0);
            let er = (rho - rb).max(0.0);
            d2 = d2.min(er * er + ez * ez);
        }
        d2.sqrt()
    }

    /// The flat index of triangle `t` of region `g`.
    #[inline]
    pub fn index(&self, g: u32, t: u32) -> u32 {
        self.start[g as usize] + t
    }

    /// As [`MeshGrid::touch_entries`] of `grid` (the mesh this was made from): the contacts of a
    /// sphere at `x` of radius `r` (m, body frame) among `list` (flat indices, see
    /// [`FlatMesh::index`], increasing, holding every triangle within `r` of `x`), written to `out`; returns their count.
    #[inline]
    pub fn touch_entries(
        &self,
        grid: &MeshGrid,
        x: &V3,
        r: f64,
        list: &[u32],
        out: &mut [MeshContact],
    ) -> usize {
        let mut n = 0;
        let mut k = 0;
        while k < list.len() && n < out.len() {
            let g = self.tris[list[k] as usize].region;
            let mut e = k;
            // The region's closest triangle among the candidates (first on ties), as
            // `MeshRegion::touch_among`.
            let mut best: Option<(f64, usize, Feature)> = None;
            while e < list.len() {
                let ft = &self.tris[list[e] as usize];
                if ft.region != g {
                    break;
                }
                e += 1;
                if (0..3).any(|a| x[a] + r < ft.lo[a] || x[a] - r > ft.hi[a]) {
                    continue;
                }
                // Farther from the triangle's plane than the radius: farther from the triangle
                // too (the margin, 1e-9 of the radius, is far above the round-off of either
                // distance, so a triangle culled here is one the closest point would reject).
                if (x - ft.tri[0]).dot(&ft.normal).abs() > r * (1.0 + 1e-9) {
                    continue;
                }
                let (cp, f) = closest_point_on_triangle(x, &ft.tri);
                let d2 = (x - cp).norm_squared();
                if d2 < r * r && best.is_none_or(|b| d2 < b.0) {
                    best = Some((d2, list[e - 1] as usize, f));
                }
            }
            let hit = match best {
                None => None,
                Some((_, t, Feature::Face)) => {
                    // Exactly the plane contact.
                    let ft = &self.tris[t];
                    let nr = ft.normal;
                    let s = (x - ft.tri[0]).dot(&nr);
                    let (nr, dist) = if s >= 0.0 { (nr, s) } else { (-nr, -s) };
                    (r - dist > 0.0).then_some((nr, r - dist))
                }
                Some(_) => grid.regions[g as usize].touch_among(
                    x,
                    r,
                    list[k..e]
                        .iter()
                        .map(|&t| self.tris[t as usize].local as usize),
                ),
            };
            if let Some((normal, delta_m)) = hit {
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
}

/// The cells of [`FlatMesh::gather`] (the rule of [`MeshGrid`]'s own cells): over the
/// triangles' box grown by `reach + cell`, cells of `cell` (m; grown by half until there are at
/// most ~4e6), each listing the triangles within `reach` plus its half diagonal of its centre.
#[allow(clippy::type_complexity)]
fn gather_grid(
    tris: &[FlatTri],
    reach: f64,
    cell_m: f64,
) -> ([f64; 3], f64, [usize; 3], Vec<u32>, Vec<u32>) {
    let (mut lo, mut hi) = ([f64::INFINITY; 3], [f64::NEG_INFINITY; 3]);
    for t in tris {
        for a in 0..3 {
            lo[a] = lo[a].min(t.lo[a]);
            hi[a] = hi[a].max(t.hi[a]);
        }
    }
    if tris.is_empty() {
        return ([0.0; 3], 1.0, [1; 3], vec![0, 0], Vec::new());
    }
    for a in 0..3 {
        lo[a] -= reach + cell_m;
        hi[a] += reach + cell_m;
    }
    let mut cell = cell_m;
    while (0..3)
        .map(|a| ((hi[a] - lo[a]) / cell).ceil())
        .product::<f64>()
        > 4.0e6
    {
        cell *= 1.5;
    }
    let dims = [0, 1, 2].map(|a| (((hi[a] - lo[a]) / cell).ceil() as usize).max(1));
    let n_cells = dims[0] * dims[1] * dims[2];
    let mut count = vec![0u32; n_cells + 1];
    let half_diag = 0.5 * 3f64.sqrt() * cell;
    // Two passes (count, then fill) over each triangle's cells, in triangle order, so that every
    // cell's list is increasing.
    let cells_of = |t: &FlatTri, f: &mut dyn FnMut(usize)| {
        // One cell more on each side: a bead's cell is found by a product with `1 / cell`.
        let ia =
            [0, 1, 2].map(|d| ((t.lo[d] - reach - lo[d]) / cell).floor().max(1.0) as usize - 1);
        let ib = [0, 1, 2]
            .map(|d| ((((t.hi[d] + reach - lo[d]) / cell).floor() as usize) + 1).min(dims[d] - 1));
        for z in ia[2]..=ib[2] {
            for y in ia[1]..=ib[1] {
                for x in ia[0]..=ib[0] {
                    let c = V3::new(
                        lo[0] + (x as f64 + 0.5) * cell,
                        lo[1] + (y as f64 + 0.5) * cell,
                        lo[2] + (z as f64 + 0.5) * cell,
                    );
                    let (q, _) = closest_point_on_triangle(&c, &t.tri);
                    if (c - q).norm() <= reach + half_diag + 1e-9 {
                        f((z * dims[1] + y) * dims[0] + x);
                    }
                }
            }
        }
    };
    for t in tris {
        cells_of(t, &mut |c| count[c + 1] += 1);
    }
    for c in 0..n_cells {
        count[c + 1] += count[c];
    }
    let mut fill = count.clone();
    let mut entries = vec![0u32; count[n_cells] as usize];
    for (k, t) in tris.iter().enumerate() {
        cells_of(t, &mut |c| {
            entries[fill[c] as usize] = k as u32;
            fill[c] += 1;
        });
    }
    (lo, 1.0 / cell, dims, count, entries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::mill::geometry::AnalyticGeometry;

    #[test]
    fn flat_mesh_query_is_the_grid_query_bit_for_bit() {
        // The analytic stirrer (shaft, discs: faces, rims, edges, shared features) against
        // random spheres near it: the same contacts, normals and overlaps as the grid's own
        // query over the same candidate lists.
        let geo = AnalyticGeometry {
            chamber_diameter_m: 0.08,
            chamber_length_m: 0.04,
            shaft_diameter_m: 0.02,
            disc_diameter_m: 0.064,
            disc_thickness_m: 0.005,
            disc_z_m: vec![0.0125, 0.0275],
            n_theta: 32,
        };
        let r = 0.001;
        for tris in [geo.stirrer(), geo.chamber()] {
            let grid = MeshGrid::new(&tris, r, r).unwrap();
            let wide = grid.with_reach(1.5 * r);
            let wide_flat = FlatMesh::new(&wide);
            let flat = FlatMesh::new(&grid);
            let zero = MeshContact {
                region: 0,
                normal: V3::zeros(),
                delta_m: 0.0,
            };
            let mut s = 7u64;
            let mut rnd = || {
                s = s
                    .wrapping_mul(6364136223846793005)
                    .wrapping_add(1442695040888963407);
                (s >> 11) as f64 / (1u64 << 53) as f64
            };
            let mut hits = 0;
            let mut gathered = 0;
            for _ in 0..20000 {
                let x = V3::new(
                    0.084 * rnd() - 0.042,
                    0.084 * rnd() - 0.042,
                    0.042 * rnd() - 0.001,
                );
                let mut cand = [(0u32, 0u32); 64];
                let mut fc = [0u32; 64];
                let got = wide_flat.gather(&x, 1.5 * r, &mut fc);
                let Some(m) = wide.gather(&x, 1.5 * r, &mut cand) else {
                    assert_eq!(got, None);
                    continue;
                };
                // The flat gather finds the same triangles (flat indices, same order).
                assert_eq!(got, Some(m), "at {x:?}");
                for (&(g, t), &f) in cand[..m].iter().zip(&fc[..m]) {
                    assert_eq!(flat.index(g, t), f);
                }
                gathered += m;
                let (mut a, mut b) = ([zero; 6], [zero; 6]);
                let na = grid.touch_entries(&x, r, &cand[..m], &mut a);
                let idx: Vec<u32> = cand[..m].iter().map(|&(g, t)| flat.index(g, t)).collect();
                let nb = flat.touch_entries(&grid, &x, r, &idx, &mut b);
                assert_eq!(na, nb, "at {x:?}");
                for (c, d) in a[..na].iter().zip(&b[..nb]) {
                    assert_eq!(
                        (c.region, c.normal, c.delta_m),
                        (d.region, d.normal, d.delta_m)
                    );
                }
                hits += na;
            }
            // The spheres hit faces, edges and corners often enough to test every branch.
            assert!(hits > 1000, "{hits} contacts");
            assert!(gathered > hits, "{gathered} gathered");
            // The axial clearance is a lower bound of the distance to every triangle, however
            // the mesh is turned about z (checked against the closest points of all triangles).
            for _ in 0..300 {
                let x = V3::new(
                    0.09 * rnd() - 0.045,
                    0.09 * rnd() - 0.045,
                    0.05 * rnd() - 0.005,
                );
                let rho = x.x.hypot(x.y);
                let c = flat.axial_clearance(rho, x.z, 0.01);
                for turn in [0.0, 0.3, 2.0] {
                    let (cs, sn) = (f64::cos(turn), f64::sin(turn));
                    let xb = V3::new(cs * x.x + sn * x.y, -sn * x.x + cs * x.y, x.z);
                    let d = tris
                        .iter()
                        .map(|t| (xb - closest_point_on_triangle(&xb, t).0).norm())
                        .fold(f64::INFINITY, f64::min);
                    // 1e-12 m: round-off of the rotation and the hypot.
                    assert!(c <= d + 1e-12, "clearance {c} > distance {d} at {x:?}");
                }
            }
        }
    }
}
