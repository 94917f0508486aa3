//! Hostile inputs across every subcommand: each case asserts the exit status, that the message
//! names the file, line, key or flag (and value), that nothing panicked or hung, and that no file
//! that was there before changed (`harness`). `cargo test --release --test hostile --
//! --nocapture` prints the counts by verdict.

mod fixtures;
mod harness;

use fixtures::*;
use harness::{run_all, Case, Files};

fn base() -> Files {
    Files::none()
        .with("agg.csv", AGG)
        .with("psd.csv", PSD)
        .with("mill.toml", mill("", BED))
        .with("case/in.liggghts", good_script())
        .with("tables.toml", TABLES)
        .with("user/notes.txt", "the user's own file")
}

const AGGREGATE: &[&str] = &["aggregate", "--df", "1.8", "--kf", "1.3", "-n", "10"];
const FRACTURE: &[&str] = &["fracture", "--aggregate", "agg.csv", "--runs", "1"];
const PBE: &[&str] = &[
    "pbe",
    "--rate",
    "power:k=1,a=1",
    "--breakage",
    "binary-uniform",
    "--initial",
    "exp",
    "--times",
    "0.5",
];
const EXPORT: &[&str] = &[
    "liggghts",
    "export",
    "--aggregate",
    "agg.csv",
    "--mode",
    "plates",
    "--bond-law",
    "liggghts",
];
const SWEEP: &[&str] = &["capture", "sweep", "--samples", "20", "--velocities", "0.5"];

fn with<'a>(cmd: &[&'a str], more: &[&'a str]) -> Vec<&'a str> {
    cmd.iter().chain(more).copied().collect()
}

/// Output directories: a foreign non-empty directory, the working directory, a directory that
/// holds an input, a file: refused, and nothing changes.
#[test]
fn output_directories_never_delete() {
    let mut cases = Vec::new();
    let cmds: Vec<(&str, Vec<&str>)> = vec![
        ("aggregate", AGGREGATE.to_vec()),
        ("fracture", FRACTURE.to_vec()),
        ("pbe", PBE.to_vec()),
        (
            "pbe csv",
            with(&PBE[..5], &["--initial", "csv:psd.csv", "--times", "1"]),
        ),
        ("mill", vec!["mill", "mill.toml"]),
        ("liggghts run", vec!["liggghts", "run", "case/in.liggghts"]),
        ("liggghts export", EXPORT.to_vec()),
        ("tables build", vec!["tables", "build", "tables.toml"]),
        ("run", vec!["run"]),
    ];
    for (name, cmd) in &cmds {
        cases.push(Case::refused(
            &format!("{name}: --out a directory of the user's"),
            base(),
            &with(cmd, &["--out", "user"]),
            &["--out user", "did not write"],
        ));
        cases.push(Case::refused(
            &format!("{name}: --out ."),
            base(),
            &with(cmd, &["--out", "."]),
            &["--out ."],
        ));
        cases.push(Case::refused(
            &format!("{name}: --out an existing file"),
            base(),
            &with(cmd, &["--out", "user/notes.txt"]),
            &["user/notes.txt"],
        ));
    }
    // Outputs that hold an input: the input's own directory, and the input itself.
    for (name, cmd, out, input) in [
        (
            "fracture",
            vec!["fracture", "--aggregate", "in/agg.csv", "--runs", "1"],
            "in",
            "in/agg.csv",
        ),
        (
            "liggghts export",
            vec![
                "liggghts",
                "export",
                "--aggregate",
                "in/agg.csv",
                "--mode",
                "plates",
                "--bond-law",
                "liggghts",
            ],
            "in",
            "in/agg.csv",
        ),
        (
            "liggghts run",
            vec!["liggghts", "run", "case/in.liggghts"],
            "case",
            "case/in.liggghts",
        ),
        (
            "pbe csv",
            with(&PBE[..5], &["--initial", "csv:in/psd.csv", "--times", "1"]),
            "in",
            "in/psd.csv",
        ),
        ("mill", vec!["mill", "in/mill.toml"], "in", "in/mill.toml"),
        ("fracture (file)", FRACTURE.to_vec(), "agg.csv", "agg.csv"),
    ] {
        let files = base()
            .with("in/agg.csv", AGG)
            .with("in/psd.csv", PSD)
            .with("in/mill.toml", mill("", BED));
        cases.push(Case::refused(
            &format!("{name}: --out {out} holds the input {input}"),
            files,
            &with(&cmd, &["--out", out]),
            &["--out", input],
        ));
    }
    // A rerun into comminute's own directory keeps the user's file beside the outputs.
    cases.push(
        Case::refused(
            "aggregate: rerun replaces its outputs and keeps a file the user added",
            base(),
            &with(AGGREGATE, &["--out", "user/../o", "--count", "1"]),
            &[],
        )
        .after(&with(AGGREGATE, &["--out", "o", "--count", "2"]))
        .then_file("o/notes.txt", "the user's notes beside the outputs")
        .code(0),
    );
    cases.push(
        Case::refused(
            "aggregate: a new output never overwrites a user file of the same name",
            base(),
            &with(AGGREGATE, &["--out", "o"]),
            &["not comminute's"],
        )
        .after(&with(AGGREGATE, &["--out", "o"]))
        .then_file("o/stray.csv", "x")
        .then_file(
            "o/.comminute-output",
            "{\"written_by\": \"comminute\", \"entries\": []}",
        ),
    );
    cases.push(
        Case::refused(
            "liggghts compare: --out the reference folder",
            base(),
            &["liggghts", "compare", "ref", "ours", "--out", "ref"],
            &["--out ref", "input"],
        )
        .after(&["liggghts", "run", "case/in.liggghts", "--out", "ref"])
        .after(&["liggghts", "run", "case/in.liggghts", "--out", "ours"]),
    );
    cases.push(
        Case::refused(
            "tables merge: --out one of the shards",
            base(),
            &["tables", "merge", "s1", "--out", "s1"],
            &["--out s1", "input"],
        )
        .after(&["tables", "build", "tables.toml", "--out", "s1"]),
    );
    cases.push(Case::refused(
        "capture sweep: --out into a directory",
        base(),
        &with(SWEEP, &["--out", "user"]),
        &["--out user", "directory"],
    ));
    cases.push(Case::refused(
        "capture sweep: --plot not svg, before any work",
        base().with("t.csv", "old table"),
        &with(SWEEP, &["--out", "t.csv", "--plot", "p.png"]),
        &["--plot p.png"],
    ));
    cases.push(Case::refused(
        "capture sweep: --plot into a file's path",
        base().with("t.csv", "old table"),
        &with(SWEEP, &["--out", "t.csv", "--plot", "user/notes.txt/p.svg"]),
        &["--plot", "not a directory"],
    ));
    run_all("output", cases);
}

/// Flags out of range or not numbers: exit 2 naming the flag.
#[test]
fn flags_out_of_range() {
    let mut cases = Vec::new();
    let mut flag = |name: &str, args: Vec<&str>, needles: &[&str]| {
        cases.push(Case::refused(name, base(), &args, needles));
    };
    for (f, v) in [
        ("--df", "0"),
        ("--df", "3.5"),
        ("--df", "nan"),
        ("--kf", "-1"),
        ("--kf", "inf"),
        ("-n", "0"),
        ("-n", "1"),
        ("-n", "2"),
        ("--count", "0"),
        ("--radius", "0"),
        ("--radius", "-1e-9"),
        ("--sigma-g", "0.5"),
        ("--overlap", "0.9"),
    ] {
        let mut a = vec!["aggregate", "--df", "1.8", "--kf", "1.3", "-n", "10"];
        a.extend([f, v, "--out", "o"]);
        flag(&format!("aggregate {f} {v}"), a, &[f]);
    }
    for (f, v, needle) in [
        ("--velocity", "0", "--velocity"),
        ("--velocity", "-1", "--velocity"),
        ("--velocity", "nan", "--velocity"),
        ("--velocity", "1e30", "--velocity"),
        ("--runs", "0", "--runs"),
        ("--youngs", "0", "--youngs"),
        ("--poisson", "0.6", "--poisson"),
        ("--restitution", "0", "--restitution"),
        ("--restitution", "1.5", "--restitution"),
        ("--friction=", "-1", "--friction"),
        ("--dt-fraction", "0", "--dt-fraction"),
        ("--dt-fraction", "2", "--dt-fraction"),
        ("--bead-diameter", "0", "--bead-diameter"),
        ("--bond-factor", "0.5", "--bond-factor"),
        ("--max-closure", "0", "--max-closure"),
        ("--sigma=", "-5", "--sigma"),
        ("--runs", "1000000000", "--runs"),
    ] {
        let mut a: Vec<String> = FRACTURE.iter().map(|s| s.to_string()).collect();
        if let Some(flag_eq) = f.strip_suffix('=') {
            // A negative value is given as --flag=-1 (as a separate word it reads as a flag).
            a.push(format!("{flag_eq}={v}"));
        } else {
            a.extend([f.to_string(), v.to_string()]);
        }
        a.extend(["--out".to_string(), "o".to_string()]);
        let a: Vec<&str> = a.iter().map(String::as_str).collect();
        flag(&format!("fracture {f} {v}"), a, &[needle]);
    }
    flag(
        "fracture --duration 1e300 in shear",
        with(
            FRACTURE,
            &[
                "--mode",
                "shear",
                "--viscosity",
                "1e-3",
                "--duration",
                "1e300",
                "--out",
                "o",
            ],
        ),
        &["--duration"],
    );
    flag(
        "fracture: the aggregate file is missing",
        vec!["fracture", "--aggregate", "none.csv", "--out", "o"],
        &["none.csv"],
    );
    for (f, v) in [
        ("--times", "-1"),
        ("--times", "nan"),
        ("--grid-ratio", "1"),
        ("--grid-ratio", "0.5"),
        ("--tol", "0"),
        ("--rate", "bogus"),
        ("--breakage", "bogus"),
        ("--initial", "bogus"),
        ("--initial", "csv:none.csv"),
        ("--initial", "lognormal:x50=-1,sigma=1"),
        ("--classes", "0"),
    ] {
        let mut a: Vec<&str> = PBE.to_vec();
        if let Some(k) = a.iter().position(|x| *x == f) {
            a[k + 1] = v;
        } else {
            a.extend([f, v]);
        }
        flag(&format!("pbe {f} {v}"), a, &[f]);
    }
    for (f, v) in [
        ("--resolution", "0"),
        ("--box", "1000000"),
        ("--tau", "0.5"),
        ("--viscosity=", "-1"),
    ] {
        let arg = format!("{f}{v}");
        let a = if f.ends_with('=') {
            vec!["drag", "--sphere", arg.as_str()]
        } else {
            vec!["drag", "--sphere", f, v]
        };
        flag(
            &format!("drag --sphere {f} {v}"),
            a,
            &[f.trim_end_matches('=')],
        );
    }
    flag(
        "drag --sphere-array --phi 0.9",
        vec!["drag", "--sphere-array", "--phi", "0.9"],
        &["--phi"],
    );
    for (f, v) in [
        ("--velocity", "0"),
        ("--size=-1", ""),
        ("--df", "4"),
        ("--viscosity", "0"),
        ("--samples", "0"),
        ("--bead-diameter", "nan"),
    ] {
        let a = if v.is_empty() {
            vec!["capture", f]
        } else {
            vec!["capture", f, v]
        };
        let needle = f.split('=').next().unwrap_or(f);
        flag(&format!("capture {f} {v}"), a, &[needle]);
    }
    flag(
        "capture sweep --velocities empty value",
        with(SWEEP, &["--velocities", "0,-1", "--out", "t.csv"]),
        &["velocity"],
    );
    for (args, needle) in [
        (vec!["--threads", "0", "aggregate"], "--threads"),
        (vec!["--threads", "100000", "aggregate"], "--threads"),
        (vec!["bogus"], "bogus"),
        (vec!["aggregate", "--bogus"], "--bogus"),
        (
            vec!["mill", "--tip-speed", "nan", "mill.toml"],
            "--tip-speed",
        ),
        (vec!["mill", "mill.toml", "--duration=-1"], "--duration"),
        (vec!["mill", "mill.toml", "--max-steps", "0"], "--max-steps"),
        (
            vec!["liggghts", "run", "case/in.liggghts", "--every", "0"],
            "--every",
        ),
        (
            vec!["tables", "build", "none.toml", "--out", "t"],
            "none.toml",
        ),
        (
            vec![
                "tables",
                "build",
                "tables.toml",
                "--out",
                "t",
                "--shard",
                "3/2",
            ],
            "--shard",
        ),
        (vec!["tables", "merge", "--out", "t"], "required"),
        (vec!["tables", "show", "nowhere"], "nowhere"),
        (vec!["run", "none.toml"], "none.toml"),
        (vec!["bench", "pbe", "--classes", "0"], "--classes"),
    ] {
        let mut a = args.clone();
        if a.len() == 3 && a[2] == "aggregate" {
            a.extend(["--df", "1.8", "--kf", "1.3", "-n", "10", "--out", "o"]);
        }
        flag(&args.join(" "), a, &[needle]);
    }
    run_all("flags", cases);
}

/// Input files that are malformed: CSVs, scenes, scripts, STL.
#[test]
fn malformed_files() {
    let mut cases = Vec::new();
    let fr = |csv: &str| Files::none().with("a.csv", csv);
    let fracture = ["fracture", "--aggregate", "a.csv", "--out", "o"];
    for (name, csv, needles) in [
        ("empty file", "", vec!["a.csv"]),
        ("header only", "x,y,z,r\n", vec!["a.csv", "no spheres"]),
        ("no r column", "x,y,z\n0,0,0\n", vec!["a.csv", "'r'"]),
        (
            "not a number",
            "x,y,z,r\n0,0,zero,1e-7\n",
            vec!["a.csv", "line 2", "zero"],
        ),
        (
            "NaN field",
            "x,y,z,r\n0,0,NaN,1e-7\n",
            vec!["a.csv", "line 2"],
        ),
        (
            "negative radius",
            "x,y,z,r\n0,0,0,-1e-7\n",
            vec!["a.csv", "line 2", "radius"],
        ),
        (
            "coincident primaries",
            "x,y,z,r\n0,0,0,1e-7\n0,0,0,1e-7\n2e-7,0,0,1e-7\n",
            vec!["a.csv", "lines 2 and 3", "coincide"],
        ),
        (
            "90 % overlap",
            "x,y,z,r\n0,0,0,1e-7\n2e-8,0,0,1e-7\n",
            vec!["a.csv", "lines 2 and 3", "overlap"],
        ),
        (
            "short row",
            "x,y,z,r\n0,0,0,1e-7\n1,2\n",
            vec!["a.csv", "line 3"],
        ),
        ("binary garbage", "\u{0}\u{1}\u{2}\u{ff}", vec!["a.csv"]),
    ] {
        cases.push(Case::refused(
            &format!("aggregate CSV: {name}"),
            fr(csv),
            &fracture,
            &needles,
        ));
    }
    // PSD starts of the PBE.
    let pbe_csv = |csv: &str| Files::none().with("p.csv", csv);
    let pbe = with(&PBE[..5], &["--initial", "csv:p.csv", "--times", "1"]);
    for (name, csv, needles) in [
        (
            "columns named in another order and a third, unknown one",
            "mass_fraction,size_um,sieve\n0.2,1,a\n0.5,2,b\n0.3,4,c\n",
            vec!["p.csv", "line 1", "size_um"],
        ),
        (
            "no header",
            "1,0.2\n2,0.5\n4,0.3\n",
            vec!["p.csv", "header"],
        ),
        (
            "fractions sum to 0.5",
            "size_um,mass_fraction\n1,0.2\n2,0.3\n",
            vec!["p.csv", "sum"],
        ),
        (
            "NaN fraction",
            "size_um,mass_fraction\n1,NaN\n2,1\n",
            vec!["p.csv", "line 2"],
        ),
        (
            "negative size",
            "size_um,mass_fraction\n-1,0.5\n2,0.5\n",
            vec!["p.csv", "line 2"],
        ),
        ("empty", "", vec!["p.csv"]),
        (
            "wrong unit in header",
            "size_m,mass_fraction\n1e-6,0.5\n2e-6,0.5\n",
            vec!["p.csv", "size_um"],
        ),
    ] {
        cases.push(Case::refused(
            &format!("PSD CSV: {name}"),
            pbe_csv(csv),
            &pbe,
            &needles,
        ));
    }
    cases.push(
        Case::refused(
            "PSD CSV: columns in the other order are read by their names",
            pbe_csv("mass_fraction,size_um\n0.2,1\n0.5,2\n0.3,4\n"),
            &pbe,
            &[],
        )
        .code(0),
    );
    // Mill scenes.
    let millc = |text: String| Files::none().with("m.toml", text);
    let millcmd = ["mill", "m.toml", "--out", "o"];
    for (name, text, needles) in [
        (
            "unknown key",
            mill("bogus_field = 1", BED),
            vec!["m.toml", "bogus_field"],
        ),
        (
            "negative chamber",
            mill("", BED).replace("chamber_diameter_m = 0.02", "chamber_diameter_m = -0.02"),
            vec!["m.toml", "chamber_diameter_m"],
        ),
        (
            "restitution 1.5",
            mill("", BED).replace("restitution = 0.5", "restitution = 1.5"),
            vec!["m.toml", "restitution"],
        ),
        (
            "beads file missing",
            mill("", "file = \"missing.csv\""),
            vec!["missing.csv"],
        ),
        (
            "filling above packing",
            mill("", &BED.replace("0.3", "1.2")),
            vec!["filling_ratio"],
        ),
        (
            "measure_s = 1e15",
            mill("", BED).replace("measure_s = 2e-4", "measure_s = 1e15"),
            vec!["measure_s"],
        ),
        (
            "dt_s = 1e-15",
            mill("", BED).replace("dt_s = 2e-6", "dt_s = 1e-15"),
            vec!["dt_s"],
        ),
        (
            "dt_s above critical",
            mill("", BED).replace("dt_s = 2e-6", "dt_s = 5e-5"),
            vec!["dt_s", "critical"],
        ),
        (
            "1 um beads",
            mill("", &BED.replace("diameter_m = 0.001", "diameter_m = 1e-6")),
            vec!["diameter_m"],
        ),
        (
            "1 km chamber",
            mill("", BED)
                .replace("chamber_diameter_m = 0.02", "chamber_diameter_m = 1000")
                .replace("chamber_length_m = 0.008", "chamber_length_m = 1000"),
            vec!["m.toml"],
        ),
        ("toml syntax", "[time\n".to_string(), vec!["m.toml"]),
        ("empty scene", String::new(), vec!["m.toml"]),
    ] {
        cases.push(Case::refused(
            &format!("mill scene: {name}"),
            millc(text),
            &millcmd,
            &needles,
        ));
    }
    // LIGGGHTS scripts.
    let sc = |text: String| Files::none().with("s/in.liggghts", text);
    let run = ["liggghts", "run", "s/in.liggghts", "--out", "o"];
    let far = "create_atoms 1 single -0.5e-3 0.0 0.0 units box\ncreate_atoms 1 single 0.5e-3 0.0 0.0 units box";
    for (name, text, needles) in [
        (
            "unknown command",
            script(far, "1e-8", "10", "frobnicate all"),
            vec!["in.liggghts:36", "frobnicate"],
        ),
        (
            "missing argument",
            script(far, "1e-8", "10", "velocity a1 set"),
            vec!["in.liggghts:36", "velocity"],
        ),
        (
            "undefined variable",
            script(far, "1e-8", "10", "variable q equal ${nothere}"),
            vec!["in.liggghts", "nothere"],
        ),
        (
            "group that does not exist",
            script(far, "1e-8", "10", "velocity nogroup set 0 0 0"),
            vec!["in.liggghts", "nogroup"],
        ),
        (
            "include of itself (the whole script again)",
            script(far, "1e-8", "10", "include in.liggghts"),
            vec!["in.liggghts:"],
        ),
        (
            "include missing",
            script(far, "1e-8", "10", "include nothere.in"),
            vec!["nothere.in"],
        ),
        (
            "endless jump",
            script(far, "1e-8", "10", "label loop\njump SELF loop"),
            vec!["in.liggghts:37", "endless loop"],
        ),
        (
            "coincident atoms",
            script(
                "create_atoms 1 single 0.0 0.0 0.0 units box\ncreate_atoms 1 single 0.0 0.0 0.0 units box",
                "1e-8",
                "10",
                "",
            ),
            vec!["in.liggghts", "coincid"],
        ),
        (
            "time step far above the critical one",
            script(far, "1e-3", "10", ""),
            vec!["in.liggghts", "timestep", "critical"],
        ),
        (
            "negative time step",
            script(far, "-1e-8", "10", ""),
            vec!["in.liggghts", "time step"],
        ),
        (
            "run 1e15",
            script(far, "1e-8", "1000000000000000", ""),
            vec!["in.liggghts", "run"],
        ),
        (
            "run -5",
            script(far, "1e-8", "-5", ""),
            vec!["in.liggghts", "run"],
        ),
        (
            "lattice region of 1e18 sites",
            script(
                "lattice sc 1e-9\nregion big block -1 1 -1 1 -1 1 units box\ncreate_atoms 1 region big",
                "1e-8",
                "10",
                "",
            ),
            vec!["in.liggghts", "atoms"],
        ),
        (
            "STL file missing",
            script(far, "1e-8", "10", "fix w all mesh/surface file none.stl type 1"),
            vec!["none.stl"],
        ),
        ("empty script", String::new(), vec!["in.liggghts"]),
        (
            "binary garbage",
            "\u{0}\u{ff}\u{fe}run 5".to_string(),
            vec!["in.liggghts"],
        ),
    ] {
        cases.push(Case::refused(
            &format!("LIGGGHTS script: {name}"),
            sc(text),
            &run,
            &needles,
        ));
    }
    cases.push(Case::refused(
        "LIGGGHTS script: STL garbage",
        sc(script(
            far,
            "1e-8",
            "10",
            "fix w all mesh/surface file w.stl type 1",
        ))
        .with("s/w.stl", "solid x\nfacet normal nonsense\n"),
        &run,
        &["w.stl"],
    ));
    // A copied case resumed from the original's checkpoint, with a changed included file.
    let inc = script("include atoms.in", "1e-8", "1000", "");
    cases.push(
        Case::refused(
            "LIGGGHTS --resume of a copied case whose included file changed",
            Files::none()
                .with("s/in.liggghts", &inc)
                .with("s/atoms.in", TWO_ATOMS),
            &["liggghts", "run", "c/in.liggghts", "--out", "o", "--resume"],
            &["c/atoms.in", "changed"],
        )
        .after(&[
            "liggghts",
            "run",
            "s/in.liggghts",
            "--out",
            "o",
            "--max-steps",
            "500",
        ])
        .then_file("c/in.liggghts", &inc)
        .then_file(
            "c/atoms.in",
            &TWO_ATOMS.replace("0.5e-3 0.0 0.0", "0.5e-3 1e-5 0.0"),
        ),
    );
    cases.push(Case::refused(
        "LIGGGHTS script: an include that includes itself",
        sc(script(far, "1e-8", "10", "include a.in")).with("s/a.in", "include a.in\n"),
        &run,
        &["a.in", "include"],
    ));
    cases.push(Case::refused(
        "LIGGGHTS script: the script is a directory",
        Files::none().with("d/x", ""),
        &["liggghts", "run", "d", "--out", "o"],
        &["d"],
    ));
    // The reference comparison with a truncated reference.
    cases.push(
        Case::refused(
            "liggghts compare: reference CSV complete but fewer breaks than results.json",
            base()
                .with(
                    "ref/broken_bonds_vs_time.csv",
                    "step,t_s,closure_m,atom_i,atom_j,mode,sigma_Pa,tau_Pa,n_broken_cumulative\n\
                     71058,7.1e-04,1.4e-04,62,131,nstress,5.0e+06,5.9e+05,1\n",
                )
                .with("ref/results.json", "{\"broken_total\": 278}"),
            &["liggghts", "compare", "ref", "ours"],
            &["broken_total = 278"],
        )
        .after(&["liggghts", "run", "case/in.liggghts", "--out", "ours"]),
    );
    cases.push(
        Case::refused(
            "liggghts compare: truncated reference CSV",
            base()
                .with(
                    "ref/broken_bonds_vs_time.csv",
                    "step,t_s,closure_m,atom_i,atom_j,mode,sigma_Pa,tau_Pa,n_broken_cumulative\n\
                     71058,7.1e-04,1.4e-04,62,131,nstress,5.0e+06,5.9e+05,1\n74125,7.4e-04,1.4",
                )
                .with("ref/results.json", "{\"broken_total\": 278}"),
            &["liggghts", "compare", "ref", "ours"],
            &["broken_bonds_vs_time.csv"],
        )
        .after(&["liggghts", "run", "case/in.liggghts", "--out", "ours"]),
    );
    // Tables whose values are no probabilities or whose fragment distribution is no CDF.
    let table_files = |edit: &dyn Fn(&str, String) -> String| {
        let mut f = Files::none();
        for name in ["fracture", "fragments", "capture", "drag"] {
            for ext in ["csv", "json"] {
                let file = format!("{name}.{ext}");
                let text = std::fs::read_to_string(
                    std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
                        .join("data/tables/default")
                        .join(&file),
                )
                .expect("shipped table");
                f = f.with(&format!("t/{file}"), edit(&file, text));
            }
        }
        f
    };
    for (name, file, from, to, needles) in [
        (
            "fragment CDF ending at 0.5",
            "fragments.csv",
            "1e7,1.8e0,6.4e1,1e0,1e0,3.4e1",
            "1e7,1.8e0,6.4e1,1e0,5e-1,3.4e1",
            vec!["fragments.csv", "cum_mass", "0.5"],
        ),
        (
            "NaN p_b",
            "fracture.csv",
            "1e7,1.8e0,6.4e1,2.9999999999999967e-15,2.415417097389563e-134,",
            "1e7,1.8e0,6.4e1,2.9999999999999967e-15,NaN,",
            vec!["fracture.csv", "p_b"],
        ),
        (
            "p_s of -0.5",
            "capture.csv",
            "",
            "",
            vec!["capture.csv", "p_s"],
        ),
    ] {
        let files = table_files(&|f: &str, text: String| {
            if f != file {
                return text;
            }
            if from.is_empty() {
                // The p_s column of the second row set to -0.5 (P_S counts aggregates over
                // those in the active volume: it may exceed 1, never fall below 0).
                let mut lines: Vec<String> = text.lines().map(String::from).collect();
                let header: Vec<&str> = lines[0].split(',').collect();
                let k = header.iter().position(|h| *h == "p_s").expect("p_s column");
                let mut row: Vec<String> = lines[1].split(',').map(String::from).collect();
                row[k] = "-0.5".into();
                lines[1] = row.join(",");
                return lines.join("\n") + "\n";
            }
            assert!(text.contains(from), "{f}: fixture row missing");
            text.replacen(from, to, 1)
        });
        cases.push(Case::refused(
            &format!("table: {name}"),
            files,
            &["tables", "show", "t"],
            &needles,
        ));
    }
    cases.push(Case::refused(
        "table: a decreasing fragment CDF",
        table_files(&|f: &str, text: String| {
            if f != "fragments.csv" {
                return text;
            }
            // The second xi of the first node above the third.
            let mut lines: Vec<String> = text.lines().map(String::from).collect();
            let mut row: Vec<String> = lines[2].split(',').map(String::from).collect();
            row[4] = "9e-1".into();
            lines[2] = row.join(",");
            lines.join("\n") + "\n"
        }),
        &["tables", "show", "t"],
        &["fragments.csv", "decreases"],
    ));
    // Run scenes.
    let default_scene = std::fs::read_to_string(
        std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("data/scenes/default.toml"),
    )
    .expect("default scene");
    for (name, from, to, needles) in [
        (
            "Df of 5",
            "df = 2.2",
            "df = 5",
            vec!["s.toml", "line", "material.df"],
        ),
        (
            "unknown key",
            "df = 2.2",
            "df = 2.2\nbogus = 1",
            vec!["s.toml", "bogus"],
        ),
        (
            "x50 in the wrong unit",
            "x50_um = 2.0",
            "x50_um = \"0.002 mm\"",
            vec!["s.toml", "x50_um"],
        ),
    ] {
        assert!(default_scene.contains(from), "default scene: {from}");
        cases.push(Case::refused(
            &format!("run scene: {name}"),
            Files::none().with("s.toml", default_scene.replacen(from, to, 1)),
            &["run", "s.toml", "--out", "o"],
            &needles,
        ));
    }
    // Tables configs.
    let tc = |text: String| Files::none().with("t.toml", text);
    for (name, text, needle) in [
        ("unknown key", format!("{TABLES}bogus = 1\n"), "bogus"),
        ("toml syntax", "name = \n".to_string(), "t.toml"),
        (
            "negative radius",
            TABLES.replace("primary_radius_m = 1e-7", "primary_radius_m = -1e-7"),
            "primary_radius_m",
        ),
        (
            "Df out of range",
            TABLES.replace("df = [1.8]", "df = [5.0]"),
            "df",
        ),
    ] {
        cases.push(Case::refused(
            &format!("tables config: {name}"),
            tc(text),
            &["tables", "build", "t.toml", "--out", "t"],
            &[needle],
        ));
    }
    run_all("files", cases);
}

/// Work whose size would exhaust the machine or run for ever is refused before it starts; a
/// summary that cannot be written is an error.
#[test]
fn bounds_on_cost_and_broken_outputs() {
    let mut cases = vec![
        Case::refused(
            "drag --sphere --box 1e6",
            base(),
            &["drag", "--sphere", "--box", "1000000"],
            &["--box", "memory"],
        ),
        Case::refused(
            "drag --sphere-array --resolution 2000",
            base(),
            &["drag", "--sphere-array", "--resolution", "2000"],
            &["--resolution", "memory"],
        ),
        Case::refused(
            "fracture --runs 1e9",
            base(),
            &with(FRACTURE, &["--runs", "1000000000", "--out", "o"]),
            &["--runs"],
        ),
        Case::refused(
            "capture --samples 1e12",
            base(),
            &["capture", "--samples", "1000000000000"],
            &["--samples"],
        ),
        Case::refused(
            "aggregate --count 1e9",
            base(),
            &with(AGGREGATE, &["--count", "1000000000", "--out", "o"]),
            &["--count"],
        ),
        Case::refused(
            "pbe --grid-ratio 1.0000001",
            base(),
            &with(PBE, &["--grid-ratio", "1.0000001"]),
            &["--grid-ratio"],
        ),
        Case::refused(
            "mill --duration 1e300",
            base(),
            &["mill", "mill.toml", "--duration", "1e300", "--out", "o"],
            &["--duration"],
        ),
        Case::refused(
            "liggghts run --max-steps of a long script stays bounded",
            Files::none().with(
                "s/in.liggghts",
                script(TWO_ATOMS, "1e-8", "100000000000000", ""),
            ),
            &["liggghts", "run", "s/in.liggghts", "--out", "o"],
            &["run"],
        ),
    ];
    let mut full = Case::refused(
        "--json to a full device",
        base(),
        &with(&["--json"], &with(AGGREGATE, &["--out", "o"])),
        &["stdout"],
    );
    full.stdout_file = Some("/dev/full".into());
    cases.push(full);
    run_all("cost", cases);
}
