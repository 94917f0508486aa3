//! ParaView output: VTK XML PolyData (`.vtp`) with the arrays as raw little-endian binary in an
//! appended block, and the `.pvd` collection that indexes frames by physical time.
//!
//! Written here rather than with `vtkio` (the Rust VTK crate), whose last release (0.6.3) is
//! from 2021 and which pulls in nom 3 and liblzma for formats these files do not use: the
//! subset needed (points or triangles, point and cell arrays, one appended block) is the
//! short, fixed layout of VTK's XML file format specification.

use nalgebra::Vector3;
use std::fmt::Write;

/// The values of one data array.
#[derive(Debug, Clone, Copy)]
pub enum Values<'a> {
    /// Scalars (`Float64`, one component).
    Scalar(&'a [f64]),
    /// Vectors (`Float64`, three components).
    Vector(&'a [Vector3<f64>]),
    /// Integer labels (`Int64`, one component), e.g. an id or a fragment index.
    Label(&'a [i64]),
}

impl Values<'_> {
    fn len(&self) -> usize {
        match self {
            Values::Scalar(v) => v.len(),
            Values::Vector(v) => v.len(),
            Values::Label(v) => v.len(),
        }
    }

    fn header(&self) -> (&'static str, usize) {
        match self {
            Values::Scalar(_) => ("Float64", 1),
            Values::Vector(_) => ("Float64", 3),
            Values::Label(_) => ("Int64", 1),
        }
    }

    fn append_to(&self, out: &mut Vec<u8>) {
        let start = out.len();
        out.extend_from_slice(&0u64.to_le_bytes());
        match self {
            Values::Scalar(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
            Values::Vector(v) => v.iter().for_each(|p| {
                for x in [p.x, p.y, p.z] {
                    out.extend_from_slice(&x.to_le_bytes());
                }
            }),
            Values::Label(v) => v
                .iter()
                .for_each(|x| out.extend_from_slice(&x.to_le_bytes())),
        }
        let n = (out.len() - start - 8) as u64;
        out[start..start + 8].copy_from_slice(&n.to_le_bytes());
    }
}

/// A named array (the unit in the name, e.g. `velocity_m_s`).
#[derive(Debug, Clone, Copy)]
pub struct Array<'a> {
    /// Name shown in ParaView.
    pub name: &'a str,
    /// Its values, one per point (or per cell).
    pub values: Values<'a>,
}

/// The topology of a PolyData piece.
#[derive(Debug, Clone, Copy)]
pub enum Cells<'a> {
    /// One vertex per point (particles; draw with "Point Gaussian" scaled by a radius array).
    Vertices,
    /// Triangles by point index.
    Triangles(&'a [[u32; 3]]),
}

/// A `.vtp` file of `points` (m) with `cells`, `point_data` (one value per point) and
/// `cell_data` (one per cell). Panics if an array's length does not match (a bug).
pub fn polydata(
    points: &[Vector3<f64>],
    cells: Cells,
    point_data: &[Array],
    cell_data: &[Array],
) -> Vec<u8> {
    let np = points.len();
    let (conn, offsets): (Vec<i64>, Vec<i64>) = match cells {
        Cells::Vertices => ((0..np as i64).collect(), (1..=np as i64).collect()),
        Cells::Triangles(t) => (
            t.iter().flat_map(|c| c.map(i64::from)).collect(),
            (1..=t.len() as i64).map(|k| 3 * k).collect(),
        ),
    };
    let nc = offsets.len();
    for a in point_data {
        assert_eq!(
            a.values.len(),
            np,
            "point array {} has a wrong length",
            a.name
        );
    }
    for a in cell_data {
        assert_eq!(
            a.values.len(),
            nc,
            "cell array {} has a wrong length",
            a.name
        );
    }
    let mut blob = Vec::new();
    let mut xml = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"PolyData\" version=\"1.0\" \
         byte_order=\"LittleEndian\" header_type=\"UInt64\">\n<PolyData>\n",
    );
    let (nv, npoly) = match cells {
        Cells::Vertices => (nc, 0),
        Cells::Triangles(_) => (0, nc),
    };
    let _ = writeln!(
        xml,
        "<Piece NumberOfPoints=\"{np}\" NumberOfVerts=\"{nv}\" NumberOfLines=\"0\" \
         NumberOfStrips=\"0\" NumberOfPolys=\"{npoly}\">"
    );
    let mut array = |xml: &mut String, name: &str, v: Values| {
        let (ty, comp) = v.header();
        let _ = writeln!(
            xml,
            "<DataArray type=\"{ty}\" Name=\"{}\" NumberOfComponents=\"{comp}\" \
             format=\"appended\" offset=\"{}\"/>",
            escape(name),
            blob.len()
        );
        v.append_to(&mut blob);
    };
    for (tag, arrays) in [("PointData", point_data), ("CellData", cell_data)] {
        let _ = writeln!(xml, "<{tag}>");
        for a in arrays {
            array(&mut xml, a.name, a.values);
        }
        let _ = writeln!(xml, "</{tag}>");
    }
    xml.push_str("<Points>\n");
    array(&mut xml, "Points", Values::Vector(points));
    xml.push_str("</Points>\n");
    let topo = match cells {
        Cells::Vertices => "Verts",
        Cells::Triangles(_) => "Polys",
    };
    let _ = writeln!(xml, "<{topo}>");
    array(&mut xml, "connectivity", Values::Label(&conn));
    array(&mut xml, "offsets", Values::Label(&offsets));
    let _ = writeln!(xml, "</{topo}>");
    xml.push_str("</Piece>\n</PolyData>\n<AppendedData encoding=\"raw\">\n_");
    let mut out = xml.into_bytes();
    out.extend_from_slice(&blob);
    out.extend_from_slice(b"\n</AppendedData>\n</VTKFile>\n");
    out
}

/// A `.vtp` of particles at `pos` (m), one vertex each, with the named point arrays.
pub fn particles(pos: &[Vector3<f64>], arrays: &[(&str, Values)]) -> Vec<u8> {
    let arrays: Vec<Array> = arrays
        .iter()
        .map(|&(name, values)| Array { name, values })
        .collect();
    polydata(pos, Cells::Vertices, &arrays, &[])
}

/// One dataset of a `.pvd` collection: the file (relative to the `.pvd`), its time (s) and its
/// part (one part per body: beads, stirrer, chamber).
#[derive(Debug, Clone, PartialEq)]
pub struct PvdEntry {
    /// Physical time (s).
    pub time_s: f64,
    /// Part index.
    pub part: usize,
    /// File name relative to the collection.
    pub file: String,
}

/// The `.pvd` collection text of `entries`.
pub fn pvd(entries: &[PvdEntry]) -> String {
    let mut s = String::from(
        "<?xml version=\"1.0\"?>\n<VTKFile type=\"Collection\" version=\"0.1\" \
         byte_order=\"LittleEndian\">\n<Collection>\n",
    );
    for e in entries {
        let _ = writeln!(
            s,
            "<DataSet timestep=\"{:e}\" group=\"\" part=\"{}\" file=\"{}\"/>",
            e.time_s,
            e.part,
            escape(&e.file)
        );
    }
    s.push_str("</Collection>\n</VTKFile>\n");
    s
}

/// Reads back the array `name` of a file [`polydata`] wrote, as f64s (Int64 labels converted);
/// `None` when there is no such array or the file is not of that layout.
pub fn read_array(file: &[u8], name: &str) -> Option<Vec<f64>> {
    let block = file.windows(2).position(|w| w == b"\n_")? + 2;
    let head = std::str::from_utf8(&file[..block]).ok()?;
    let at = head.find(&format!(" Name=\"{}\"", escape(name)))?;
    let tag = &head[head[..at].rfind("<DataArray")?..];
    let tag = &tag[..tag.find("/>")?];
    let attr = |key: &str| -> Option<&str> {
        let at = tag.find(&format!("{key}=\""))? + key.len() + 2;
        Some(&tag[at..at + tag[at..].find('"')?])
    };
    let offset: usize = attr("offset")?.parse().ok()?;
    let start = block + offset;
    let n = u64::from_le_bytes(file.get(start..start + 8)?.try_into().ok()?) as usize;
    let bytes = file.get(start + 8..start + 8 + n)?;
    let words = bytes
        .chunks_exact(8)
        .map(|c| <[u8; 8]>::try_from(c).unwrap());
    Some(if attr("type")? == "Int64" {
        words.map(|w| i64::from_le_bytes(w) as f64).collect()
    } else {
        words.map(f64::from_le_bytes).collect()
    })
}

fn escape(s: &str) -> String {
    s.replace('&', "&amp;")
        .replace('<', "&lt;")
        .replace('"', "&quot;")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn arrays_round_trip_through_the_appended_block() {
        let pts = [Vector3::new(1.0, 2.0, 3.0), Vector3::new(-4.0, 5.5, 1e-9)];
        let r = [0.5, 0.25];
        let f = polydata(
            &pts,
            Cells::Vertices,
            &[Array {
                name: "radius_m",
                values: Values::Scalar(&r),
            }],
            &[],
        );
        assert_eq!(read_array(&f, "radius_m").unwrap(), r);
        assert_eq!(
            read_array(&f, "Points").unwrap(),
            [1.0, 2.0, 3.0, -4.0, 5.5, 1e-9]
        );
        assert_eq!(read_array(&f, "connectivity").unwrap(), [0.0, 1.0]);
        assert_eq!(read_array(&f, "offsets").unwrap(), [1.0, 2.0]);
        assert!(read_array(&f, "force_n").is_none());
        let text = String::from_utf8_lossy(&f);
        assert!(text.contains("NumberOfPoints=\"2\" NumberOfVerts=\"2\""));
        assert!(text.trim_end().ends_with("</VTKFile>"));
    }

    #[test]
    fn empty_piece_is_well_formed() {
        let f = polydata(&[], Cells::Vertices, &[], &[]);
        let text = String::from_utf8_lossy(&f);
        assert!(text.contains("NumberOfPoints=\"0\""));
        assert_eq!(read_array(&f, "Points").unwrap(), Vec::<f64>::new());
    }

    #[test]
    fn pvd_lists_times_and_parts() {
        let s = pvd(&[
            PvdEntry {
                time_s: 1e-3,
                part: 0,
                file: "beads_1.vtp".into(),
            },
            PvdEntry {
                time_s: 1e-3,
                part: 1,
                file: "stirrer_1.vtp".into(),
            },
        ]);
        assert!(s.contains("timestep=\"1e-3\" group=\"\" part=\"1\" file=\"stirrer_1.vtp\""));
    }
}
