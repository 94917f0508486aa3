//! Triangle-mesh walls (LIGGGHTS `fix mesh/surface` + `fix wall/gran ... mesh`): an STL reader
//! (ASCII and binary) and the sphere-triangle contact by closest point.
//!
//! A mesh is split into *regions*: connected sets of coplanar triangles. Each region becomes one
//! [`crate::dem::Wall`], so a sphere gets one contact per touched region, the way LIGGGHTS gets
//! one contact per touched flat face (its coplanar neighbour triangles deduplicate the contact on
//! their shared edge). A flat plate of two triangles is one region, and a sphere above its inside
//! gets exactly the plane contact: the same normal and the same overlap, bit for bit, as
//! [`crate::dem::WallShape::Plane`]. A contact on an edge or a corner shared with another region
//! is counted once: by the region with the lowest index, and not at all if the sphere already
//! touches the inside of one of the other regions' triangles there.
//!
//! The closest point on a triangle is written by hand (Ericson, *Real-Time Collision Detection*,
//! 5.1.5) rather than taken from parry3d-f64: it is thirty lines, keeps the face/edge/vertex
//! classification the deduplication needs, and avoids a second geometry crate (and a second
//! nalgebra version) in the build. Triangles are culled by a bounding box per region and per
//! triangle; there is no BVH, which is fine for plates and small meshes, not for mill meshes
//! of thousands of triangles (a BVH can go inside [`MeshRegion::closest`] without changing
//! anything else). Each region is a full [`crate::dem::Wall`] with a contact history slot per
//! sphere and the engine visits every sphere for every wall each step, so a curved mesh (many
//! regions) against many spheres is costly: the mill meshes need a broad phase and sparse
//! contact histories in the engine's wall loop before they can run this way.

use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::path::Path;

type V3 = Vector3<f64>;

/// One triangle (three vertices, m).
pub type Triangle = [V3; 3];

/// Which feature of a triangle holds the closest point.
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize, serde::Deserialize)]
pub enum Feature {
    /// Inside the face.
    Face,
    /// On edge k (between vertices k and (k+1) % 3).
    Edge(u8),
    /// At vertex k.
    Vertex(u8),
}

/// Closest point of triangle `t` to `p` and the feature it lies on (Ericson 5.1.5).
pub fn closest_point_on_triangle(p: &V3, t: &Triangle) -> (V3, Feature) {
    let (a, b, c) = (t[0], t[1], t[2]);
    let ab = b - a;
    let ac = c - a;
    let ap = p - a;
    let d1 = ab.dot(&ap);
    let d2 = ac.dot(&ap);
    if d1 <= 0.0 && d2 <= 0.0 {
        return (a, Feature::Vertex(0));
    }
    let bp = p - b;
    let d3 = ab.dot(&bp);
    let d4 = ac.dot(&bp);
    if d3 >= 0.0 && d4 <= d3 {
        return (b, Feature::Vertex(1));
    }
    let vc = d1 * d4 - d3 * d2;
    if vc <= 0.0 && d1 >= 0.0 && d3 <= 0.0 {
        let v = d1 / (d1 - d3);
        return (a + v * ab, Feature::Edge(0));
    }
    let cp = p - c;
    let d5 = ab.dot(&cp);
    let d6 = ac.dot(&cp);
    if d6 >= 0.0 && d5 <= d6 {
        return (c, Feature::Vertex(2));
    }
    let vb = d5 * d2 - d1 * d6;
    if vb <= 0.0 && d2 >= 0.0 && d6 <= 0.0 {
        let w = d2 / (d2 - d6);
        return (a + w * ac, Feature::Edge(2));
    }
    let va = d3 * d6 - d5 * d4;
    if va <= 0.0 && (d4 - d3) >= 0.0 && (d5 - d6) >= 0.0 {
        let w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        return (b + w * (c - b), Feature::Edge(1));
    }
    let denom = 1.0 / (va + vb + vc);
    let v = vb * denom;
    let w = vc * denom;
    (a + ab * v + ac * w, Feature::Face)
}

/// Reads an STL file, ASCII or binary. Errors name the file (and the line for ASCII).
pub fn read_stl(path: &Path) -> Result<Vec<Triangle>> {
    check(path, parse_stl(path)?)
}

/// Reads an STL file like [`read_stl`] but drops degenerate (zero-area, e.g. repeated-vertex)
/// triangles instead of refusing the file: they cannot be touched by a sphere in any way that
/// their neighbours do not already cover. Returns the triangles kept and the number dropped;
/// errors if none is left.
pub fn read_stl_dropping_degenerate(path: &Path) -> Result<(Vec<Triangle>, usize)> {
    let all = parse_stl(path)?;
    let n = all.len();
    let kept: Vec<Triangle> = all
        .into_iter()
        .filter(|t| (t[1] - t[0]).cross(&(t[2] - t[0])).norm() > 0.0)
        .collect();
    let dropped = n - kept.len();
    Ok((check(path, kept)?, dropped))
}

/// An ASCII STL of `tris` named `name`, vertices to full precision, normals from the vertex
/// order.
pub fn ascii_stl(name: &str, tris: &[Triangle]) -> Vec<u8> {
    use std::fmt::Write as _;
    let mut s = format!("solid {name}\n");
    for t in tris {
        let n = (t[1] - t[0]).cross(&(t[2] - t[0]));
        let n = if n.norm() > 0.0 { n.normalize() } else { n };
        let _ = writeln!(
            s,
            " facet normal {:.17e} {:.17e} {:.17e}\n  outer loop",
            n.x, n.y, n.z
        );
        for v in t {
            let _ = writeln!(s, "   vertex {:.17e} {:.17e} {:.17e}", v.x, v.y, v.z);
        }
        s.push_str("  endloop\n endfacet\n");
    }
    let _ = writeln!(s, "endsolid {name}");
    s.into_bytes()
}

fn parse_stl(path: &Path) -> Result<Vec<Triangle>> {
    let bytes = std::fs::read(path).map_err(|e| Error::io(path, e))?;
    if bytes.len() >= 84 {
        let n = u32::from_le_bytes([bytes[80], bytes[81], bytes[82], bytes[83]]) as usize;
        if bytes.len() == 84 + 50 * n {
            let f = |o: usize| {
                f32::from_le_bytes([bytes[o], bytes[o + 1], bytes[o + 2], bytes[o + 3]]) as f64
            };
            let tris = (0..n)
                .map(|k| {
                    let o = 84 + 50 * k + 12;
                    let v = |m: usize| V3::new(f(o + 12 * m), f(o + 12 * m + 4), f(o + 12 * m + 8));
                    [v(0), v(1), v(2)]
                })
                .collect();
            return Ok(tris);
        }
    }
    let text = String::from_utf8(bytes).map_err(|_| {
        Error::input(format!(
            "{}: neither a binary STL (size does not match the triangle count) nor ASCII text",
            path.display()
        ))
    })?;
    let mut tris = Vec::new();
    let mut cur: Vec<V3> = Vec::new();
    for (k, line) in text.lines().enumerate() {
        let w: Vec<&str> = line.split_whitespace().collect();
        match w.first().copied() {
            Some("vertex") => {
                let xyz: Vec<f64> = w[1..].iter().filter_map(|s| s.parse().ok()).collect();
                if xyz.len() != 3 || w.len() != 4 || xyz.iter().any(|x| !x.is_finite()) {
                    return Err(Error::input(format!(
                        "{}: line {}: bad vertex '{}'",
                        path.display(),
                        k + 1,
                        line.trim()
                    )));
                }
                cur.push(V3::new(xyz[0], xyz[1], xyz[2]));
            }
            Some("endloop") => {
                if cur.len() != 3 {
                    return Err(Error::input(format!(
                        "{}: line {}: a facet with {} vertices (need 3)",
                        path.display(),
                        k + 1,
                        cur.len()
                    )));
                }
                tris.push([cur[0], cur[1], cur[2]]);
                cur.clear();
            }
            _ => {}
        }
    }
    Ok(tris)
}

fn check(path: &Path, tris: Vec<Triangle>) -> Result<Vec<Triangle>> {
    if tris.is_empty() {
        return Err(Error::input(format!(
            "{}: no triangles in the STL file",
            path.display()
        )));
    }
    for (k, t) in tris.iter().enumerate() {
        if (t[1] - t[0]).cross(&(t[2] - t[0])).norm() == 0.0 {
            return Err(Error::input(format!(
                "{}: triangle {} is degenerate (zero area)",
                path.display(),
                k + 1
            )));
        }
    }
    Ok(tris)
}

/// A boundary feature of a region shared with other regions (an edge or a vertex).
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
struct SharedFeature {
    /// Triangle index in the region and its feature.
    tri: usize,
    feature: Feature,
    /// This region counts contacts on the feature (lowest region index among those sharing it).
    owned: bool,
    /// Triangles of the other regions sharing the feature.
    others: Vec<Triangle>,
}

/// A connected set of coplanar triangles: one wall, one contact per sphere.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct MeshRegion {
    /// The triangles (m), moved with the wall.
    pub triangles: Vec<Triangle>,
    /// Unit normal of each triangle (right-handed from the vertex order).
    normals: Vec<V3>,
    shared: Vec<SharedFeature>,
    /// Per triangle: which edges and vertices lie on the region's boundary (a closest point on
    /// an inner edge or vertex is a face contact of the flat region).
    boundary_edge: Vec<[bool; 3]>,
    boundary_vertex: Vec<[bool; 3]>,
    /// Bounding box (min, max) of the triangles (m).
    lo: V3,
    hi: V3,
}

impl MeshRegion {
    /// Moves every vertex by `dx`.
    pub fn translate(&mut self, dx: &V3) {
        for t in &mut self.triangles {
            for v in t.iter_mut() {
                *v += dx;
            }
        }
        for s in &mut self.shared {
            for t in &mut s.others {
                for v in t.iter_mut() {
                    *v += dx;
                }
            }
        }
        self.lo += dx;
        self.hi += dx;
    }

    /// Turns every vertex by `rot` about the point `origin` (m); normals and bounds follow.
    pub fn rotate(&mut self, rot: &nalgebra::Rotation3<f64>, origin: &V3) {
        let turn = |v: &mut V3| *v = origin + rot * (*v - origin);
        for t in &mut self.triangles {
            t.iter_mut().for_each(turn);
        }
        for s in &mut self.shared {
            for t in &mut s.others {
                t.iter_mut().for_each(turn);
            }
        }
        for n in &mut self.normals {
            *n = rot * *n;
        }
        let all = self.triangles.iter().flat_map(|t| t.iter());
        self.lo = all.clone().fold(V3::repeat(f64::INFINITY), |a, v| a.inf(v));
        self.hi = all.fold(V3::repeat(f64::NEG_INFINITY), |a, v| a.sup(v));
    }

    /// Bounding box (min, max) of the triangles (m).
    pub fn bounds(&self) -> (V3, V3) {
        (self.lo, self.hi)
    }

    /// The contact of a sphere at `x` of radius `r`: unit normal toward the sphere and overlap.
    pub fn touch(&self, x: &V3, r: f64) -> Option<(V3, f64)> {
        if (0..3).any(|k| x[k] < self.lo[k] - r || x[k] > self.hi[k] + r) {
            return None;
        }
        self.touch_among(x, r, 0..self.triangles.len())
    }

    /// Number of triangles of the region.
    pub fn len(&self) -> usize {
        self.triangles.len()
    }

    /// True for a region without triangles.
    pub fn is_empty(&self) -> bool {
        self.triangles.is_empty()
    }

    /// As [`MeshRegion::touch`], looking only at the triangles `candidates` (local indices) that a
    /// broad phase found near `x`; the candidates must include every triangle within `r` of `x`.
    #[inline]
    pub fn touch_among(
        &self,
        x: &V3,
        r: f64,
        candidates: impl Iterator<Item = usize>,
    ) -> Option<(V3, f64)> {
        let mut best: Option<(f64, usize, V3, Feature)> = None;
        for k in candidates {
            let t = &self.triangles[k];
            if (0..3).any(|a| {
                x[a] + r < t[0][a].min(t[1][a]).min(t[2][a])
                    || x[a] - r > t[0][a].max(t[1][a]).max(t[2][a])
            }) {
                continue;
            }
            let (cp, f) = closest_point_on_triangle(x, t);
            let d2 = (x - cp).norm_squared();
            if d2 < r * r && best.is_none_or(|b| d2 < b.0) {
                best = Some((d2, k, cp, f));
            }
        }
        let (d2, k, cp, f) = best?;
        let inner = match f {
            Feature::Face => true,
            Feature::Edge(e) => !self.boundary_edge[k][e as usize],
            Feature::Vertex(v) => !self.boundary_vertex[k][v as usize],
        };
        if inner {
            // Exactly the plane contact.
            let n = self.normals[k];
            let s = (x - self.triangles[k][0]).dot(&n);
            let (n, dist) = if s >= 0.0 { (n, s) } else { (-n, -s) };
            return (r - dist > 0.0).then_some((n, r - dist));
        }
        let shared_point = |s: &SharedFeature| match (s.feature, f) {
            (Feature::Edge(a), Feature::Edge(b)) => s.tri == k && a == b,
            // A vertex is recorded once per triangle holding it: compare positions.
            (Feature::Vertex(a), Feature::Vertex(_)) => self.triangles[s.tri][a as usize] == cp,
            _ => false,
        };
        if let Some(s) = self.shared.iter().find(|s| shared_point(s)) {
            if !s.owned {
                return None;
            }
            for t in &s.others {
                let (q, g) = closest_point_on_triangle(x, t);
                if g == Feature::Face && (x - q).norm_squared() < r * r {
                    return None;
                }
            }
        }
        let dist = d2.sqrt();
        if dist == 0.0 {
            return None;
        }
        Some(((x - cp) / dist, r - dist))
    }
}

fn tri_normal(t: &Triangle) -> V3 {
    (t[1] - t[0]).cross(&(t[2] - t[0])).normalize()
}

/// Splits triangles into regions of connected coplanar triangles (normals parallel within
/// 1e-9 and vertices on the plane within 1e-9 of the region's size), with the shared edges
/// and vertices between regions marked for deduplication.
pub fn regions(tris: &[Triangle]) -> Vec<MeshRegion> {
    use std::collections::{HashMap, HashSet};
    let n = tris.len();
    let normals: Vec<V3> = tris.iter().map(tri_normal).collect();
    let key = |v: &V3| [v.x.to_bits(), v.y.to_bits(), v.z.to_bits()];
    // Vertex (exact bits) -> triangles holding it: neighbour queries without an O(n^2) scan.
    let mut at_vertex: HashMap<[u64; 3], Vec<usize>> = HashMap::new();
    for (i, t) in tris.iter().enumerate() {
        for v in t {
            let e = at_vertex.entry(key(v)).or_default();
            if e.last() != Some(&i) {
                e.push(i);
            }
        }
    }
    // Triangles holding both a and b (sorted, ascending).
    let with_edge = |a: &V3, b: &V3| -> Vec<usize> {
        let (la, lb) = (&at_vertex[&key(a)], &at_vertex[&key(b)]);
        la.iter().copied().filter(|j| lb.contains(j)).collect()
    };
    let scale = tris
        .iter()
        .flat_map(|t| t.iter())
        .map(|v| v.amax())
        .fold(0.0, f64::max)
        .max(f64::MIN_POSITIVE);
    let coplanar = |i: usize, j: usize| {
        normals[i].cross(&normals[j]).norm() < 1e-9
            && tris[j]
                .iter()
                .all(|v| (v - tris[i][0]).dot(&normals[i]).abs() < 1e-9 * scale)
    };
    let mut region = vec![usize::MAX; n];
    let mut count = 0;
    for s in 0..n {
        if region[s] != usize::MAX {
            continue;
        }
        region[s] = count;
        let mut stack = vec![s];
        while let Some(i) = stack.pop() {
            for e in 0..3 {
                for j in with_edge(&tris[i][e], &tris[i][(e + 1) % 3]) {
                    if region[j] == usize::MAX && coplanar(i, j) {
                        region[j] = count;
                        stack.push(j);
                    }
                }
            }
        }
        count += 1;
    }
    let mut members: Vec<Vec<usize>> = vec![Vec::new(); count];
    for (i, &g) in region.iter().enumerate() {
        members[g].push(i);
    }
    members
        .into_iter()
        .enumerate()
        .map(|(g, idx)| {
            let triangles: Vec<Triangle> = idx.iter().map(|&i| tris[i]).collect();
            let mut shared = Vec::new();
            for (local, &i) in idx.iter().enumerate() {
                for e in 0..3u8 {
                    let (a, b) = (tris[i][e as usize], tris[i][(e as usize + 1) % 3]);
                    let others: Vec<usize> = with_edge(&a, &b)
                        .into_iter()
                        .filter(|&j| region[j] != g)
                        .collect();
                    if !others.is_empty() {
                        shared.push(SharedFeature {
                            tri: local,
                            feature: Feature::Edge(e),
                            owned: others.iter().all(|&j| region[j] > g),
                            others: others.iter().map(|&j| tris[j]).collect(),
                        });
                    }
                }
                for v in 0..3u8 {
                    let p = tris[i][v as usize];
                    let others: Vec<usize> = at_vertex[&key(&p)]
                        .iter()
                        .copied()
                        .filter(|&j| region[j] != g)
                        .collect();
                    if !others.is_empty() {
                        shared.push(SharedFeature {
                            tri: local,
                            feature: Feature::Vertex(v),
                            owned: others.iter().all(|&j| region[j] > g),
                            others: others.iter().map(|&j| tris[j]).collect(),
                        });
                    }
                }
            }
            let in_region = |a: &V3, b: &V3, me: usize| {
                with_edge(a, b)
                    .into_iter()
                    .any(|j| j != me && region[j] == g)
            };
            let boundary_edge: Vec<[bool; 3]> = idx
                .iter()
                .map(|&i| {
                    let t = &tris[i];
                    [0, 1, 2].map(|e| !in_region(&t[e], &t[(e + 1) % 3], i))
                })
                .collect();
            // A vertex is on the boundary when some boundary edge of the region ends there.
            let mut ends: HashSet<[u64; 3]> = HashSet::new();
            for (&i, be) in idx.iter().zip(&boundary_edge) {
                for e in 0..3 {
                    if be[e] {
                        ends.insert(key(&tris[i][e]));
                        ends.insert(key(&tris[i][(e + 1) % 3]));
                    }
                }
            }
            let boundary_vertex: Vec<[bool; 3]> = idx
                .iter()
                .map(|&i| [0, 1, 2].map(|v| ends.contains(&key(&tris[i][v]))))
                .collect();
            let mut lo = V3::repeat(f64::INFINITY);
            let mut hi = V3::repeat(f64::NEG_INFINITY);
            for t in &triangles {
                for v in t {
                    lo = lo.inf(v);
                    hi = hi.sup(v);
                }
            }
            MeshRegion {
                normals: idx.iter().map(|&i| normals[i]).collect(),
                triangles,
                shared,
                boundary_edge,
                boundary_vertex,
                lo,
                hi,
            }
        })
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn plate(z: f64) -> Vec<Triangle> {
        let v = |x: f64, y: f64| V3::new(x, y, z);
        vec![
            [v(-1.0, -1.0), v(1.0, -1.0), v(1.0, 1.0)],
            [v(-1.0, -1.0), v(1.0, 1.0), v(-1.0, 1.0)],
        ]
    }

    #[test]
    fn flat_plate_is_one_region_and_a_plane() {
        let r = regions(&plate(0.25));
        assert_eq!(r.len(), 1);
        // Over the diagonal and inside one triangle: exactly the plane contact.
        for x in [V3::new(0.3, 0.3, 0.4), V3::new(-0.5, 0.2, 0.35)] {
            let (n, d) = r[0].touch(&x, 0.2).unwrap();
            assert_eq!(n, V3::z());
            assert_eq!(d, 0.2 - (x.z - 0.25));
        }
        // Beyond the rim: edge contact with a slanted normal; far away: none.
        let (n, _) = r[0].touch(&V3::new(1.1, 0.0, 0.3), 0.2).unwrap();
        assert!(n.x > 0.0 && n.z > 0.0);
        assert!(r[0].touch(&V3::new(0.0, 0.0, 0.6), 0.2).is_none());
    }

    #[test]
    fn convex_edge_counted_once_concave_corner_twice() {
        // Two faces of a box meeting at the edge x = 1, z = 0 (a convex edge).
        let v = V3::new;
        let top = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(1.0, 1.0, 0.0)];
        let side = [v(1.0, 0.0, 0.0), v(1.0, 0.0, -1.0), v(1.0, 1.0, 0.0)];
        let r = regions(&[top, side]);
        assert_eq!(r.len(), 2);
        let x = v(1.05, 0.5, 0.05);
        let n: usize = r.iter().filter(|g| g.touch(&x, 0.1).is_some()).count();
        assert_eq!(n, 1);
        // A concave corner (floor and wall): one contact with each.
        let floor = [v(0.0, 0.0, 0.0), v(1.0, 0.0, 0.0), v(0.0, 1.0, 0.0)];
        let wall = [v(0.0, 0.0, 0.0), v(0.0, 1.0, 0.0), v(0.0, 0.0, 1.0)];
        let r = regions(&[floor, wall]);
        let x = v(0.05, 0.2, 0.05);
        assert_eq!(r.iter().filter(|g| g.touch(&x, 0.1).is_some()).count(), 2);
    }

    #[test]
    fn binary_and_ascii_stl_agree() {
        let dir = tempfile::tempdir().unwrap();
        let tris = plate(0.5);
        let mut bin = vec![0u8; 80];
        bin.extend_from_slice(&(tris.len() as u32).to_le_bytes());
        let mut ascii = String::from("solid p\n");
        for t in &tris {
            bin.extend_from_slice(&[0u8; 12]);
            ascii.push_str(" facet normal 0 0 1\n  outer loop\n");
            for v in t {
                for k in 0..3 {
                    bin.extend_from_slice(&(v[k] as f32).to_le_bytes());
                }
                ascii.push_str(&format!("   vertex {} {} {}\n", v.x, v.y, v.z));
            }
            bin.extend_from_slice(&[0u8; 2]);
            ascii.push_str("  endloop\n endfacet\n");
        }
        ascii.push_str("endsolid p\n");
        let (pb, pa) = (dir.path().join("b.stl"), dir.path().join("a.stl"));
        std::fs::write(&pb, bin).unwrap();
        std::fs::write(&pa, ascii).unwrap();
        assert_eq!(read_stl(&pb).unwrap(), tris);
        assert_eq!(read_stl(&pa).unwrap(), tris);
        assert!(read_stl(&dir.path().join("missing.stl")).is_err());
    }
}
