//! Property-based fuzzing of the parsers (proptest): valid inputs mutated by random edits (bytes
//! flipped, cut or repeated; numbers replaced by NaN, infinities, zero, huge or negative values;
//! delimiters inserted) must be read or refused with an error, never panic. The case count is
//! fixed so the run is bounded (`PROPTEST_CASES` raises it for a longer hunt).

// The hostile suite's valid inputs (an aggregate, a PSD, a bonded LIGGGHTS script) are the
// seeds of the mutations.
#[allow(dead_code)]
#[path = "hostile/fixtures.rs"]
mod fixtures;

use comminute::io::particles_csv::read_spheres;
use comminute::liggghts::script::{run_script, RunOptions};
use comminute::pbe::psd::read_csv;
use proptest::prelude::*;
use std::path::Path;

/// Tokens that break parsers: special floats, extreme magnitudes, delimiters, control bytes.
const TOKENS: &[&str] = &[
    "nan",
    "NaN",
    "inf",
    "-inf",
    "-1",
    "0",
    "1e308",
    "-1e308",
    "1e-320",
    "99999999999999999999",
    "\"",
    "[",
    "]",
    "{",
    "}",
    "=",
    ",",
    "\n",
    "#",
    "",
    "\u{0}",
    "\u{ff}",
    " ",
    "\r\n",
    "solid",
    "run",
    "${x}",
    "1/0",
];

/// One edit of a byte string.
#[derive(Debug, Clone)]
enum Edit {
    /// Replace the bytes in `[at, at + len)` by a token.
    Replace { at: usize, len: usize, token: usize },
    /// Cut the input at `at`.
    Truncate { at: usize },
    /// Repeat the bytes `[at, at + len)` once more.
    Repeat { at: usize, len: usize },
    /// Set byte `at` to `byte`.
    Byte { at: usize, byte: u8 },
    /// Drop the bytes `[at, at + len)`.
    Delete { at: usize, len: usize },
}

fn edit() -> impl Strategy<Value = Edit> {
    prop_oneof![
        4 => (any::<usize>(), 0usize..12, 0..TOKENS.len())
            .prop_map(|(at, len, token)| Edit::Replace { at, len, token }),
        1 => any::<usize>().prop_map(|at| Edit::Truncate { at }),
        1 => (any::<usize>(), 1usize..80).prop_map(|(at, len)| Edit::Repeat { at, len }),
        2 => (any::<usize>(), any::<u8>()).prop_map(|(at, byte)| Edit::Byte { at, byte }),
        2 => (any::<usize>(), 1usize..40).prop_map(|(at, len)| Edit::Delete { at, len }),
    ]
}

fn apply(base: &[u8], edits: &[Edit]) -> Vec<u8> {
    let mut b = base.to_vec();
    for e in edits {
        let n = b.len().max(1);
        match *e {
            Edit::Replace { at, len, token } => {
                let at = at % n;
                let end = (at + len).min(b.len());
                let at = at.min(end);
                b.splice(at..end, TOKENS[token].bytes());
            }
            Edit::Truncate { at } => b.truncate(at % n),
            Edit::Repeat { at, len } => {
                let at = (at % n).min(b.len());
                let end = (at + len).min(b.len());
                let rep: Vec<u8> = b[at..end].to_vec();
                b.splice(end..end, rep);
            }
            Edit::Byte { at, byte } => {
                if !b.is_empty() {
                    let k = at % b.len();
                    b[k] = byte;
                }
            }
            Edit::Delete { at, len } => {
                let at = (at % n).min(b.len());
                let end = (at + len).min(b.len());
                b.drain(at..end);
            }
        }
    }
    b
}

fn edits() -> impl Strategy<Value = Vec<Edit>> {
    proptest::collection::vec(edit(), 1..6)
}

fn repo(rel: &str) -> std::path::PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
}

fn text(rel: &str) -> Vec<u8> {
    std::fs::read(repo(rel)).expect("repository file")
}

fn config(cases: u32) -> ProptestConfig {
    ProptestConfig {
        cases: std::env::var("PROPTEST_CASES")
            .ok()
            .and_then(|s| s.parse().ok())
            .unwrap_or(cases),
        failure_persistence: None,
        ..ProptestConfig::default()
    }
}

proptest! {
    #![proptest_config(config(300))]

    #[test]
    fn run_scene_parser_never_panics(e in edits()) {
        let t = apply(&text("data/scenes/default.toml"), &e);
        let s = String::from_utf8_lossy(&t);
        let _ = comminute::pipeline::Scene::from_toml_str(&s, "fuzz.toml", &repo("data/scenes"));
    }

    #[test]
    fn mill_scene_parser_never_panics(e in edits()) {
        let t = apply(&text("data/scenes/default_mill.toml"), &e);
        let s = String::from_utf8_lossy(&t);
        let _ = comminute::mill::MillScene::from_toml_str(&s, &repo("data/scenes/default_mill.toml"));
    }

    #[test]
    fn tables_config_parser_never_panics(e in edits()) {
        let t = apply(&text("data/tables/default.toml"), &e);
        let s = String::from_utf8_lossy(&t);
        let _ = comminute::tables::Resolved::parse(&s, "fuzz.toml");
    }

    #[test]
    fn table_reader_never_panics(e in edits(), json in any::<bool>(), name in 0usize..4) {
        let names = ["fracture", "fragments", "capture", "drag"];
        let dir = tempfile::tempdir().unwrap();
        for n in names {
            for ext in ["csv", "json"] {
                let f = format!("{n}.{ext}");
                let base = text(&format!("data/tables/default/{f}"));
                let mutate = n == names[name] && (ext == "json") == json;
                let bytes = if mutate { apply(&base, &e) } else { base };
                std::fs::write(dir.path().join(&f), bytes).unwrap();
            }
        }
        use reduced_models::functions::*;
        let _ = FractureProbability::read(dir.path());
        let _ = FragmentDistribution::read(dir.path());
        let _ = CaptureProbability::read(dir.path());
        let _ = reduced_models::Table::read_files(
            &dir.path().join(format!("{}.csv", names[name])),
            &dir.path().join(format!("{}.json", names[name])),
        );
    }

    #[test]
    fn sphere_and_psd_csv_readers_never_panic(e in edits()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("a.csv");
        std::fs::write(&p, apply(fixtures::AGG.as_bytes(), &e)).unwrap();
        let _ = read_spheres(&p);
        std::fs::write(&p, apply(fixtures::PSD.as_bytes(), &e)).unwrap();
        let _ = read_csv(&p);
    }

    #[test]
    fn stl_reader_never_panics(e in edits(), binary in any::<bool>()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("m.stl");
        std::fs::write(&p, apply(&stl(binary), &e)).unwrap();
        let _ = comminute::dem::mesh::read_stl(&p);
    }
}

proptest! {
    #![proptest_config(config(48))]

    #[test]
    fn liggghts_script_never_panics(e in edits()) {
        let dir = tempfile::tempdir().unwrap();
        let p = dir.path().join("in.liggghts");
        std::fs::write(&p, apply(fixtures::good_script().as_bytes(), &e)).unwrap();
        let opts = RunOptions { max_steps: Some(40), sample_every: 10, yes: false };
        let _ = run_script(&p, opts, &indicatif::ProgressBar::hidden());
    }
}

/// A unit cube as an STL, ASCII or binary.
fn stl(binary: bool) -> Vec<u8> {
    let v = [
        [0.0f32, 0.0, 0.0],
        [1.0, 0.0, 0.0],
        [1.0, 1.0, 0.0],
        [0.0, 1.0, 0.0],
        [0.0, 0.0, 1.0],
        [1.0, 0.0, 1.0],
        [1.0, 1.0, 1.0],
        [0.0, 1.0, 1.0],
    ];
    let tris = [
        [0, 2, 1],
        [0, 3, 2],
        [4, 5, 6],
        [4, 6, 7],
        [0, 1, 5],
        [0, 5, 4],
        [1, 2, 6],
        [1, 6, 5],
        [2, 3, 7],
        [2, 7, 6],
        [3, 0, 4],
        [3, 4, 7],
    ];
    if binary {
        let mut b = vec![0u8; 80];
        b.extend((tris.len() as u32).to_le_bytes());
        for t in tris {
            b.extend([0u8; 12]);
            for k in t {
                for c in v[k] {
                    b.extend(c.to_le_bytes());
                }
            }
            b.extend([0u8; 2]);
        }
        b
    } else {
        let mut s = String::from("solid cube\n");
        for t in tris {
            s.push_str(" facet normal 0 0 0\n  outer loop\n");
            for k in t {
                s.push_str(&format!("   vertex {} {} {}\n", v[k][0], v[k][1], v[k][2]));
            }
            s.push_str("  endloop\n endfacet\n");
        }
        s.push_str("endsolid cube\n");
        s.into_bytes()
    }
}
