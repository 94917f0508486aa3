//! The compression tables (strain-indexed fracture of the mill regime): interpolation at the
//! nodes and along strain, the energy inversion, and the checks on load (every error names the
//! file, the column and the value).

use reduced_models::{Axis, Column, Compression, OutOfRange, Provenance, Table};

fn prov() -> Provenance {
    Provenance::now("test", "0", None, serde_json::Value::Null, vec![1])
}

const STRAIN: [f64; 4] = [0.2, 0.4, 0.6, 0.8];
const XI: [f64; 3] = [0.25, 0.5, 1.0];

/// Two bond strengths, one Df, two N, two speeds; `P_B = clamp((eps - e0)/0.4)` with `e0` 0.3 at
/// the weaker bonds, 0.5 at the stronger; `W = w0 eps^2`; B(xi) = xi (mass uniform in xi).
fn tables() -> (Table, Table) {
    let axes = || {
        vec![
            Axis::new("bond_strength", "Pa", vec![1e7, 2e7], true),
            Axis::new("df", "1", vec![2.2], false),
            Axis::new("n_primaries", "1", vec![16.0, 256.0], true),
            Axis::new("closure_speed", "m/s", vec![0.1, 1.0], true),
            Axis::new("strain", "1", STRAIN.to_vec(), false),
        ]
    };
    let mut t = Table::new(
        "compression",
        "test",
        axes(),
        vec![
            Column::new("p_b", "1", ""),
            Column::new("work", "J", ""),
            Column::new("height", "m", ""),
            Column::new("runs", "1", ""),
        ],
        prov(),
    )
    .unwrap();
    let mut fa = axes();
    fa.push(Axis::new("xi", "1", XI.to_vec(), true));
    let mut f = Table::new(
        "compression_fragments",
        "test",
        fa,
        vec![
            Column::new("cum_mass", "1", ""),
            Column::new("parents", "1", ""),
        ],
        prov(),
    )
    .unwrap();
    for flat in 0..t.nodes() {
        let idx = t.unflat(flat);
        let e = STRAIN[idx[4]];
        // clamp((eps - e0)/0.4) at the nodes, written exactly.
        let p = if idx[0] == 0 {
            [0.0, 0.25, 0.75, 1.0]
        } else {
            [0.0, 0.0, 0.25, 0.75]
        };
        t.set(0, &idx, p[idx[4]]);
        t.set(1, &idx, 1e-13 * e * e * (1.0 + idx[2] as f64));
        t.set(2, &idx, 2e-6 * (1.0 + idx[2] as f64));
        t.set(3, &idx, 8.0);
        for (g, &x) in XI.iter().enumerate() {
            let mut j = idx.clone();
            j.push(g);
            f.set(0, &j, x);
            f.set(1, &j, 8.0);
        }
    }
    let extra = serde_json::json!({
        "primary_radius_m": 2.5e-7, "primary_density_kg_m3": 2500.0, "kf": 1.3
    });
    t.meta.extra = extra.clone();
    f.meta.extra = extra;
    (t, f)
}

#[test]
fn curves_hit_the_nodes_and_interpolate_between() {
    let (t, f) = tables();
    let c = Compression::from_tables(t, f).unwrap();
    let k = c.curves(1e7, 2.2, 16.0, 0.1, OutOfRange::Error).unwrap();
    assert!(!k.outside);
    // At the nodes exactly (weights 1 and 0).
    assert_eq!(k.p_b, vec![0.0, 0.25, 0.75, 1.0]);
    assert_eq!(k.height_m, 2e-6);
    // Linear between strain nodes and from (0, 0) to the first node; the top value above.
    assert!((k.p_b_at(0.5) - 0.5).abs() < 1e-15);
    assert_eq!(k.p_b_at(0.1), 0.0);
    assert_eq!(k.p_b_at(0.95), 1.0);
    assert!((k.work_at(0.1) - 0.5 * 4e-15).abs() < 1e-28);
    // Midway in ln(bond strength) the blend is the mean of the two nodes' curves.
    let m = c
        .curves((1e7f64 * 2e7).sqrt(), 2.2, 16.0, 0.1, OutOfRange::Error)
        .unwrap();
    // The weight comes from logarithms near ln(1e7) = 16: round-off ~16 x 2.2e-16 / ln 2 = 5e-15
    // in the weight, times the 0.5 difference of the nodes.
    assert!(
        (m.p_b[2] - 0.5 * (0.75 + 0.25)).abs() < 1e-14,
        "{:?}",
        m.p_b
    );
    // The energy inversion: W = 1e-13 eps^2 at N = 16; W(0.4) = 1.6e-14 J exactly at a node.
    assert!((k.strain_of_work(1.6e-14).unwrap() - 0.4).abs() < 1e-15);
    assert_eq!(k.strain_of_work(1.0), None);
    assert_eq!(k.strain_of_work(0.0), Some(0.0));
    // Outside an axis: refused under Error (naming the axis), clamped and flagged otherwise.
    let e = c
        .curves(4e7, 2.2, 16.0, 0.1, OutOfRange::Error)
        .unwrap_err()
        .to_string();
    assert!(
        e.contains("compression") && e.contains("bond_strength"),
        "{e}"
    );
    let cl = c.curves(4e7, 2.2, 16.0, 0.1, OutOfRange::Clamp).unwrap();
    assert!(cl.outside);
    assert_eq!(cl.p_b, vec![0.0, 0.0, 0.25, 0.75]);
}

/// Writes the tables, changes one CSV cell of `column` at the first row whose cell parses, and
/// returns the error of reading them back.
fn corrupt(table: &str, column: &str, row: usize, value: &str) -> String {
    let (t, f) = tables();
    let dir = tempfile::tempdir().unwrap();
    t.write(dir.path()).unwrap();
    f.write(dir.path()).unwrap();
    let p = dir.path().join(format!("{table}.csv"));
    let text = std::fs::read_to_string(&p).unwrap();
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    let header: Vec<&str> = lines[0].split(',').collect();
    let c = header.iter().position(|h| *h == column).unwrap();
    let mut cells: Vec<String> = lines[row + 1].split(',').map(str::to_string).collect();
    cells[c] = value.into();
    lines[row + 1] = cells.join(",");
    std::fs::write(&p, lines.join("\n") + "\n").unwrap();
    Compression::read(dir.path()).unwrap_err().to_string()
}

#[test]
fn bad_values_are_refused_with_file_field_and_value() {
    let e = corrupt("compression", "p_b", 3, "1.5");
    assert!(
        e.contains("compression.csv") && e.contains("p_b") && e.contains("1.5"),
        "{e}"
    );
    let e = corrupt("compression", "p_b", 3, "NaN");
    assert!(
        e.contains("compression.csv") && e.contains("p_b") && e.contains("NaN"),
        "{e}"
    );
    // Row 2 is strain 0.6 of the first node (P_B 0.75): 0.9 there makes it fall at 0.8 (1.0 is
    // fine) -- use row 3 = strain 0.8 set below row 2.
    let e = corrupt("compression", "p_b", 3, "0.5");
    assert!(
        e.contains("p_b") && e.contains("0.75") && e.contains("decrease"),
        "{e}"
    );
    let e = corrupt("compression", "work_j", 1, "-1e-15");
    assert!(
        e.contains("work") && e.contains("-0.000000000000001"),
        "{e}"
    );
    let e = corrupt("compression", "height_m", 0, "0");
    assert!(e.contains("height") && e.contains("0 m"), "{e}");
    let e = corrupt("compression_fragments", "cum_mass", 1, "0.1");
    assert!(
        e.contains("compression_fragments.csv") && e.contains("cum_mass") && e.contains("0.1"),
        "{e}"
    );
    let e = corrupt("compression_fragments", "cum_mass", 2, "0.9");
    assert!(
        e.contains("cum_mass") && e.contains("0.9") && e.contains("end at 1"),
        "{e}"
    );
    let e = corrupt("compression_fragments", "cum_mass", 0, "inf");
    assert!(e.contains("cum_mass") && e.contains("inf"), "{e}");
}
