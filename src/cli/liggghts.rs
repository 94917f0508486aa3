//! `comminute liggghts run IN_SCRIPT --out DIR`: a LIGGGHTS input script of the bonded subset
//! run natively (see [`crate::liggghts::script`]).

use crate::dem::bond::BreakCriterion;
use crate::dem::fragments::fragments;
use crate::error::{Error, Result};
use crate::io::AtomicDir;
use crate::liggghts::script::{
    run_script_checkpointed, CheckpointOptions, RunOptions, ScriptFiles,
};
use crate::output::Output;
use clap::{Args, Subcommand};
use serde::Serialize;
use std::fmt::Write;
use std::path::PathBuf;

/// Arguments of `comminute liggghts`.
#[derive(Debug, Args)]
pub struct LiggghtsArgs {
    /// What to do.
    #[command(subcommand)]
    pub action: Action,
}

/// The LIGGGHTS bridge actions.
#[derive(Debug, Subcommand)]
pub enum Action {
    /// Run a LIGGGHTS input script natively: time series, breaks, fragments, summary.
    Run(RunArgs),
    /// Compare a LIGGGHTS reference folder (broken_bonds_vs_time.csv, force_vs_displacement.csv,
    /// results.json) with a `comminute liggghts run` folder of the same script.
    Compare(CompareArgs),
    /// Write a `comminute fracture --mode plates --bond-law liggghts` scene (one orientation) as
    /// a LIGGGHTS input with its atoms and STL files, to run the same case in LIGGGHTS.
    Export(Box<ExportArgs>),
    /// Run a script in comminute and in the bonded LIGGGHTS (each in its own copy of the
    /// working directory) and print the comparison: files both wrote, breaks, loop times.
    SideBySide(SideBySideArgs),
}

/// Arguments of `comminute liggghts side-by-side`.
#[derive(Debug, Args)]
pub struct SideBySideArgs {
    /// The LIGGGHTS input script (the files of its folder are copied for the LIGGGHTS run).
    pub script: PathBuf,
    /// The bonded LIGGGHTS executable (LIGGGHTS_Flexible_Fibers, see
    /// data/reference/liggghts/BUILD.md); default: the environment variable
    /// COMMINUTE_LIGGGHTS.
    #[arg(long, value_name = "BIN")]
    pub liggghts: Option<PathBuf>,
    /// Output directory: liggghts/ and comminute/ (each program's working directory) and
    /// comparison.json.
    #[arg(long)]
    pub out: PathBuf,
}

/// Arguments of `comminute liggghts export`: the `comminute fracture` flags of the scene, the
/// run whose orientation is exported, and the output sampling of the script.
#[derive(Debug, Args)]
pub struct ExportArgs {
    /// The scene, as for `comminute fracture` (`--out` is the export folder; `--runs` unused).
    #[command(flatten)]
    pub scene: crate::cli::fracture::FractureArgs,
    /// Which run's orientation to export (run k of `comminute fracture --seed S`).
    #[arg(long, default_value_t = 0)]
    pub run: usize,
    /// Dump the bond list every this many steps (order and time of the breaks); 0 = only the
    /// initial and final lists.
    #[arg(long, default_value_t = 1000)]
    pub bond_dump_every: u64,
    /// Plate-force sampling interval of the script (steps).
    #[arg(long, default_value_t = 100)]
    pub print_every: u64,
}

/// Arguments of `comminute liggghts compare`.
#[derive(Debug, Args)]
pub struct CompareArgs {
    /// The LIGGGHTS run's folder (as in shared/reference/liggghts/<case>/).
    pub reference: PathBuf,
    /// Our run's folder (from `comminute liggghts run`).
    pub ours: PathBuf,
    /// Also write comparison.json and force_closure.svg (both curves) here.
    #[arg(long)]
    pub out: Option<PathBuf>,
}

/// Arguments of `comminute liggghts run`.
#[derive(Debug, Args)]
pub struct RunArgs {
    /// The LIGGGHTS input script (include and STL files are found next to it).
    pub script: PathBuf,
    /// Output directory (written only when the run succeeds).
    #[arg(long)]
    pub out: PathBuf,
    /// Stop after this many LIGGGHTS steps in all.
    #[arg(long)]
    pub max_steps: Option<u64>,
    /// Time-series sampling interval (steps).
    #[arg(long, default_value_t = 100)]
    pub every: u64,
    /// Write the complete state to DIR/checkpoint.bin every this many wall-clock seconds, and
    /// where --max-steps cuts the script (0 = no checkpoints). Removed when the script ends.
    #[arg(long, default_value_t = 300.0, value_name = "SECONDS")]
    pub checkpoint_every: f64,
    /// Continue from DIR/checkpoint.bin (same script, same program); ends bit for bit as an
    /// uninterrupted run would.
    #[arg(long)]
    pub resume: bool,
    /// Write the script's own output files (fix print, dump, log.liggghts) relative to this
    /// directory, as LIGGGHTS writes them relative to its working directory (`--workdir .`).
    /// Default: the output directory --out, with the run's other results.
    #[arg(long, value_name = "DIR")]
    pub workdir: Option<PathBuf>,
    /// Print the thermo lines and `print` output on stdout, as LIGGGHTS prints them on its
    /// screen (not with -q or --json).
    #[arg(long)]
    pub screen: bool,
}

#[derive(Debug, Serialize)]
struct Summary {
    command: &'static str,
    script: String,
    atoms: usize,
    bonds_initial: usize,
    bonds_broken: usize,
    broken_sigma: usize,
    broken_tau: usize,
    first_break_step: Option<u64>,
    fragments: usize,
    fragment_sizes: Vec<usize>,
    steps: u64,
    /// Builds of the neighbour list (LIGGGHTS's "Neighbor list builds", with the setup ones).
    neighbor_builds: u64,
    truncated: bool,
    wall_seconds: f64,
    particle_steps_per_second: f64,
    /// Wall-clock seconds of each part of the steps (neighbour, pair, wall, bond, integrate).
    phase_seconds: crate::dem::engine::Timing,
    warnings: Vec<String>,
    /// The script's output commands whose output is not written, one line each.
    not_written: Vec<String>,
}

/// Runs `comminute liggghts ...`.
pub fn run(args: LiggghtsArgs, out: Output) -> Result<()> {
    match args.action {
        Action::Run(a) => run_one(a, out),
        Action::Compare(a) => compare_one(a, out),
        Action::Export(a) => export_one(*a, out),
        Action::SideBySide(a) => side_by_side(a, out),
    }
}

fn side_by_side(a: SideBySideArgs, out: Output) -> Result<()> {
    use crate::liggghts::side_by_side as sbs;
    let bin = match a
        .liggghts
        .clone()
        .or_else(|| std::env::var_os("COMMINUTE_LIGGGHTS").map(PathBuf::from))
    {
        Some(b) => b,
        None => {
            return Err(Error::input(
                "no LIGGGHTS executable: give --liggghts BIN or set COMMINUTE_LIGGGHTS (the \
                 bonded fork, built as data/reference/liggghts/BUILD.md says)",
            ))
        }
    };
    if !bin.is_file() {
        return Err(Error::input(format!(
            "--liggghts {}: no such file (give the bonded LIGGGHTS executable)",
            bin.display()
        )));
    }
    if !a.script.is_file() {
        return Err(Error::input(format!(
            "{}: no such script",
            a.script.display()
        )));
    }
    let src = a
        .script
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .map(PathBuf::from)
        .unwrap_or_else(|| PathBuf::from("."));
    let name = a
        .script
        .file_name()
        .ok_or_else(|| Error::input(format!("{}: not a file name", a.script.display())))?
        .to_owned();
    let dir = AtomicDir::new(&a.out, &[&a.script, &src])?;
    let ldir = dir.path("liggghts");
    let cdir = dir.path("comminute");
    for d in [&ldir, &cdir] {
        std::fs::create_dir_all(d).map_err(|e| Error::io(d, e))?;
    }
    let inputs = sbs::copy_inputs(&src, &ldir)?;
    let copied_at = std::time::SystemTime::now();
    // LIGGGHTS first, in its copy of the folder.
    out.say(format!(
        "running {} -in {} ...",
        bin.display(),
        name.to_string_lossy()
    ));
    let screen_path = ldir.join("screen.txt");
    let screen = std::fs::File::create(&screen_path).map_err(|e| Error::io(&screen_path, e))?;
    let t0 = std::time::Instant::now();
    let status = std::process::Command::new(&bin)
        .arg("-in")
        .arg(&name)
        .current_dir(&ldir)
        .stdout(screen.try_clone().map_err(|e| Error::io(&screen_path, e))?)
        .stderr(screen)
        .status()
        .map_err(|e| Error::input(format!("--liggghts {}: cannot run it: {e}", bin.display())))?;
    let l_wall = t0.elapsed().as_secs_f64();
    let l_screen = std::fs::read_to_string(&screen_path).unwrap_or_default();
    if !status.success() {
        let tail: Vec<&str> = l_screen.lines().rev().take(5).collect();
        return Err(Error::input(format!(
            "LIGGGHTS ended with {status} on {}: {}",
            a.script.display(),
            tail.into_iter().rev().collect::<Vec<_>>().join(" | ")
        )));
    }
    // comminute, writing the script's files into its own folder.
    let pb = out.progress(0, "liggghts");
    let t1 = std::time::Instant::now();
    let res = run_script_checkpointed(
        &a.script,
        RunOptions {
            max_steps: None,
            sample_every: 100,
            yes: out.yes,
        },
        ScriptFiles {
            workdir: Some(cdir.clone()),
            screen: false,
            previous_outputs: None,
        },
        None,
        &pb,
    );
    pb.finish_and_clear();
    let res = res?;
    let c_wall = t1.elapsed().as_secs_f64();
    let sim = &res.sim;
    let ours: Vec<sbs::ReportedBreak> = sim
        .breaks
        .iter()
        .map(|b| sbs::ReportedBreak {
            step: b.step + res.step_offset,
            atoms: ((b.i.min(b.j) + 1) as u64, (b.i.max(b.j) + 1) as u64),
            criterion: match b.criterion {
                BreakCriterion::Sigma => "nstress".into(),
                BreakCriterion::Tau => "tstress".into(),
            },
        })
        .collect();
    let theirs = sbs::reported_breaks(&l_screen);
    let l_loop: f64 = sbs::loop_times(&l_screen).iter().map(|x| x.0).sum();
    let c_loop = res.stepping_seconds;
    // Files both wrote (LIGGGHTS's: new or rewritten since the copy).
    let first_break = ours.first().map(|b| b.step);
    let mut files = Vec::new();
    let mut names: Vec<String> = std::fs::read_dir(&cdir)
        .map_err(|e| Error::io(&cdir, e))?
        .filter_map(|e| e.ok())
        .map(|e| e.file_name().to_string_lossy().into_owned())
        .collect();
    names.sort();
    for f in &names {
        let lp = ldir.join(f);
        let fresh = lp
            .metadata()
            .and_then(|m| m.modified())
            .is_ok_and(|t| t >= copied_at || !inputs.contains(f));
        // Log files (LIGGGHTS's starts with its banner) are not tables of results.
        let is_log = f == "log.liggghts"
            || std::fs::read_to_string(&lp).is_ok_and(|t| t.starts_with("LIGGGHTS ("));
        if !fresh || is_log {
            continue;
        }
        if let (Some(x), Some(y)) = (sbs::read_table(&lp), sbs::read_table(&cdir.join(f))) {
            files.push(sbs::compare_tables(f, &x, &y, first_break));
        }
    }
    let same_breaks = !theirs.is_empty()
        && theirs.len() == ours.len()
        && theirs
            .iter()
            .zip(&ours)
            .all(|(x, y)| x.step == y.step && x.atoms == y.atoms);
    let mut t = String::new();
    let opt = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_else(|| "-".into());
    let _ = writeln!(t, "{:<40} {:>14} {:>14}", "", "LIGGGHTS", "comminute");
    let _ = writeln!(
        t,
        "{:<40} {:>14} {:>14}",
        "first break (step)",
        if theirs.is_empty() {
            "(not reported)".to_string()
        } else {
            opt(theirs.first().map(|b| b.step))
        },
        opt(first_break)
    );
    let _ = writeln!(
        t,
        "{:<40} {:>14} {:>14}",
        "bonds broken",
        if theirs.is_empty() {
            "(not reported)".to_string()
        } else {
            theirs.len().to_string()
        },
        ours.len()
    );
    let _ = writeln!(
        t,
        "{:<40} {:>14.4} {:>14.4}",
        "loop time (s)", l_loop, c_loop
    );
    let _ = writeln!(
        t,
        "{:<40} {:>14.4} {:>14.4}",
        "wall time (s)", l_wall, c_wall
    );
    if c_loop > 0.0 {
        let _ = writeln!(
            t,
            "speed ratio (LIGGGHTS loop / comminute loop): {:.2}",
            l_loop / c_loop
        );
    }
    if !theirs.is_empty() {
        let _ = writeln!(t, "same breaks (step and atoms, in order): {same_breaks}");
    }
    for f in &files {
        let worst = f.max_rel.iter().map(|c| c.1).fold(0.0f64, f64::max);
        let _ = writeln!(
            t,
            "{}: {} of {}/{} rows compared{}: max relative difference {:.3e}",
            f.file,
            f.rows_compared,
            f.rows[0],
            f.rows[1],
            first_break
                .map(|s| format!(" (before step {s})"))
                .unwrap_or_default(),
            worst
        );
        if f.text_lines != [0, 0] {
            let _ = writeln!(
                t,
                "  lines of words: {}/{}, {} differ",
                f.text_lines[0], f.text_lines[1], f.text_lines_differing
            );
        }
        for (c, x, y) in &f.drop_to_zero_step {
            if x.is_some() || y.is_some() {
                let _ = writeln!(
                    t,
                    "  {c} falls to 0 at step: LIGGGHTS {} comminute {}",
                    opt(*x),
                    opt(*y)
                );
            }
        }
    }
    for w in &res.not_written {
        let _ = writeln!(t, "note: {w}");
    }
    out.say(t.trim_end());
    #[derive(Serialize)]
    struct SideBySide<'a> {
        command: &'static str,
        script: String,
        liggghts: String,
        breaks_liggghts: &'a [sbs::ReportedBreak],
        breaks_comminute: &'a [sbs::ReportedBreak],
        same_breaks: bool,
        loop_seconds: [f64; 2],
        wall_seconds: [f64; 2],
        speed_ratio: Option<f64>,
        files: &'a [sbs::FileComparison],
        not_written: &'a [String],
        warnings: &'a [String],
    }
    let s = SideBySide {
        command: "liggghts side-by-side",
        script: a.script.display().to_string(),
        liggghts: bin.display().to_string(),
        breaks_liggghts: &theirs,
        breaks_comminute: &ours,
        same_breaks,
        loop_seconds: [l_loop, c_loop],
        wall_seconds: [l_wall, c_wall],
        speed_ratio: (c_loop > 0.0).then(|| l_loop / c_loop),
        files: &files,
        not_written: &res.not_written,
        warnings: &res.warnings,
    };
    let json = serde_json::to_string_pretty(&s).map_err(|e| Error::Internal(e.to_string()))?;
    dir.write("comparison.json", json.as_bytes())?;
    dir.commit()?;
    out.summary(&s)
}

fn export_one(a: ExportArgs, out: Output) -> Result<()> {
    let cfg = crate::cli::fracture::config(&a.scene)?;
    if a.scene.mode != crate::cli::fracture::Mode::Plates {
        return Err(Error::input(format!(
            "--mode {:?}: only --mode plates can be exported (LIGGGHTS has no moving sphere \
             wall for the beads)",
            a.scene.mode
        )));
    }
    let crate::fracture::BondChoice::Liggghts(law) = cfg.bond else {
        return Err(Error::input(
            "--bond-law parallel: LIGGGHTS bond_style gran has only its own bond law; export \
             with --bond-law liggghts",
        ));
    };
    if let Some(mu) = a.scene.viscosity {
        return Err(Error::input(format!(
            "--viscosity {mu}: the exported script is dry (the LIGGGHTS bonded cases have no              Stokes drag on the primaries); export without --viscosity"
        )));
    }
    let (pos, r) = crate::io::particles_csv::read_spheres(&a.scene.aggregate)?;
    let q = crate::cli::fracture::orientation(a.scene.seed, a.run);
    let ex = crate::liggghts::export::export_plates(
        &pos,
        &r,
        &q,
        &cfg,
        law,
        crate::liggghts::export::ExportOptions {
            bond_dump_every: a.bond_dump_every,
            print_every: a.print_every,
        },
    )?;
    let dir = AtomicDir::new(&a.scene.out, &[&a.scene.aggregate])?;
    for (name, text) in &ex.files {
        dir.write(name, text.as_bytes())?;
    }
    let path = dir.commit()?;
    out.say(format!(
        "LIGGGHTS case of {} primaries ({} bonds, {} steps of {:.3e} s) written to {}; run it \
         there with `liggghts -in in.liggghts`, then `comminute liggghts compare {} OUR_RUN`",
        ex.params.atoms,
        ex.params.bonds_initial,
        ex.params.nsteps + 1,
        ex.params.dt,
        path.display(),
        path.display()
    ));
    out.summary(&ex.params)
}

fn compare_one(a: CompareArgs, out: Output) -> Result<()> {
    if let Some(dir) = &a.out {
        crate::io::atomic::check_not_input(dir, &[&a.reference, &a.ours])?;
    }
    let c = crate::liggghts::compare::compare(&a.reference, &a.ours)?;
    let opt = |v: Option<u64>| v.map(|x| x.to_string()).unwrap_or_else(|| "-".into());
    let rows = [
        ("", "LIGGGHTS".to_string(), "comminute".to_string()),
        (
            "first break (step)",
            opt(c.first_break_step[0]),
            opt(c.first_break_step[1]),
        ),
        (
            "bonds broken",
            c.bonds_broken[0].to_string(),
            c.bonds_broken[1].to_string(),
        ),
        ("fragments", opt(c.fragments[0]), opt(c.fragments[1])),
        (
            "peak top-plate force (N)",
            format!("{:.4}", c.peak_force_n[0]),
            format!("{:.4}", c.peak_force_n[1]),
        ),
    ];
    let mut t = String::new();
    for (name, reference, ours) in rows {
        let _ = writeln!(t, "{name:<34} {reference:>14} {ours:>14}");
    }
    let _ = writeln!(
        t,
        "same leading breaks (bonds, order): {}",
        c.same_leading_breaks
    );
    if c.ours_truncated {
        let _ = writeln!(
            t,
            "(our run stopped early with --max-steps: totals are not comparable)"
        );
    }
    if let Some(x) = c.first_break_closure_rel {
        let _ = writeln!(t, "closure at the first break: {:+.3} %", 100.0 * x);
    }
    if let Some(x) = c.force_before_break_rel {
        let _ = writeln!(
            t,
            "force before the first break: max difference {:.3} % of the peak there",
            100.0 * x
        );
    }
    out.say(t);
    if let Some(dir) = &a.out {
        let d = AtomicDir::new(dir, &[&a.reference, &a.ours])?;
        let json = serde_json::to_string_pretty(&c).map_err(|e| Error::Internal(e.to_string()))?;
        d.write("comparison.json", json.as_bytes())?;
        let curves = vec![
            (
                "LIGGGHTS".to_string(),
                c.force_curves.iter().map(|p| (p.0, p.1)).collect(),
            ),
            (
                "comminute".to_string(),
                c.force_curves
                    .iter()
                    .filter_map(|p| Some((p.0, p.2?)))
                    .collect(),
            ),
        ];
        let spec = crate::plot::PlotSpec {
            title: "Top-plate force against closure",
            x_label: "closure (m)",
            y_label: "force (N)",
            x_scale: crate::plot::Scale::Linear,
            y_scale: crate::plot::Scale::Linear,
        };
        d.write(
            "force_closure.svg",
            crate::plot::line_plot_svg(&spec, &curves)?.as_bytes(),
        )?;
        d.commit()?;
    }
    out.summary(&c)
}

fn run_one(a: RunArgs, out: Output) -> Result<()> {
    if a.every == 0 {
        return Err(Error::input("--every 0: need at least one step"));
    }
    let t0 = std::time::Instant::now();
    // Claimed before the run: the checkpoint is written into it as the script goes.
    let mut dir = AtomicDir::new(&a.out, &[&a.script])?;
    dir.adopt(crate::io::checkpoint::FILE_NAME)?;
    let pb = out.progress(0, "liggghts");
    if a.checkpoint_every > 0.0 {
        crate::io::checkpoint::catch_stop_signals();
    }
    let ckpt = CheckpointOptions {
        path: a.out.join(crate::io::checkpoint::FILE_NAME),
        every_s: a.checkpoint_every,
        resume: a.resume,
        say: !out.quiet,
    };
    let res = run_script_checkpointed(
        &a.script,
        RunOptions {
            max_steps: a.max_steps,
            sample_every: a.every,
            yes: out.yes,
        },
        ScriptFiles {
            workdir: Some(a.workdir.clone().unwrap_or_else(|| dir.path(""))),
            screen: a.screen && !out.quiet && !out.json,
            previous_outputs: a.resume.then(|| a.out.clone()),
        },
        Some(&ckpt),
        &pb,
    );
    pb.finish_and_clear();
    let res = res?;
    let sim = &res.sim;
    let n = sim.particles.len();
    let dt = sim.dt;
    // Time series: the union of the columns, in order of first appearance.
    let mut cols: Vec<String> = Vec::new();
    for s in &res.samples {
        for (name, _) in &s.values {
            if !cols.contains(name) {
                cols.push(name.clone());
            }
        }
    }
    let mut ts = String::from("step,t_s,broken_bonds");
    for c in &cols {
        let _ = write!(ts, ",{c}");
    }
    ts.push('\n');
    for s in &res.samples {
        let _ = write!(ts, "{},{:e},{}", s.step, s.time_s, s.broken);
        for c in &cols {
            match s.values.iter().find(|v| &v.0 == c) {
                Some((_, v)) => {
                    let _ = write!(ts, ",{v:e}");
                }
                None => ts.push(','),
            }
        }
        ts.push('\n');
    }
    let mut br = String::from("step,time_s,atom_i,atom_j,criterion,sigma_pa,tau_pa\n");
    for b in &sim.breaks {
        let step = b.step + res.step_offset;
        let _ = writeln!(
            br,
            "{step},{:e},{},{},{},{:e},{:e}",
            step as f64 * dt,
            b.i + 1,
            b.j + 1,
            match b.criterion {
                BreakCriterion::Sigma => "sigma",
                BreakCriterion::Tau => "tau",
            },
            b.sigma_pa,
            b.tau_pa
        );
    }
    let (sizes, roots) = fragments(n, &sim.bonds);
    let mut groups: std::collections::BTreeMap<usize, Vec<usize>> = Default::default();
    for (i, &r) in roots.iter().enumerate() {
        groups.entry(r).or_default().push(i + 1);
    }
    let mut frags: Vec<Vec<usize>> = groups.into_values().collect();
    frags.sort_by(|x, y| y.len().cmp(&x.len()).then(x[0].cmp(&y[0])));
    let mut fr = String::from("fragment,size,ids\n");
    let mut fragment_of = vec![0i64; n];
    for (k, f) in frags.iter().enumerate() {
        let ids: Vec<String> = f.iter().map(|i| i.to_string()).collect();
        let _ = writeln!(fr, "{k},{},{}", f.len(), ids.join(" "));
        for &id in f {
            fragment_of[id - 1] = k as i64;
        }
    }
    // The end state for ParaView: atoms labelled by fragment (0 = the largest, as in
    // fragments.csv), with their ids (1-based, as LIGGGHTS numbers them).
    let atom_ids: Vec<i64> = (1..=n as i64).collect();
    let vtp = {
        use crate::io::vtp::{particles, Values};
        let p = &sim.particles;
        particles(
            &p.pos[..n],
            &[
                ("fragment", Values::Label(&fragment_of)),
                ("id", Values::Label(&atom_ids)),
                ("radius_m", Values::Scalar(&p.radius[..n])),
                ("velocity_m_s", Values::Vector(&p.vel[..n])),
            ],
        )
    };
    let sigma = sim
        .breaks
        .iter()
        .filter(|b| b.criterion == BreakCriterion::Sigma)
        .count();
    let summary = Summary {
        command: "liggghts run",
        script: a.script.display().to_string(),
        atoms: n,
        bonds_initial: res.bonds_initial,
        bonds_broken: sim.breaks.len(),
        broken_sigma: sigma,
        broken_tau: sim.breaks.len() - sigma,
        first_break_step: sim.breaks.first().map(|b| b.step + res.step_offset),
        fragments: sizes.len(),
        fragment_sizes: sizes,
        steps: res.steps,
        neighbor_builds: sim.neighbors.builds,
        truncated: res.truncated,
        wall_seconds: t0.elapsed().as_secs_f64(),
        particle_steps_per_second: if res.stepping_seconds > 0.0 {
            n as f64 * sim.step as f64 / res.stepping_seconds
        } else {
            0.0
        },
        phase_seconds: sim.timing,
        warnings: res.warnings.clone(),
        not_written: res.not_written.clone(),
    };
    let json = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    dir.write("timeseries.csv", ts.as_bytes())?;
    dir.write("breaks.csv", br.as_bytes())?;
    dir.write("fragments.csv", fr.as_bytes())?;
    dir.write("fragments.vtp", &vtp)?;
    dir.write("summary.json", json.as_bytes())?;
    // The checkpoint of a cut script stays in the output folder for --resume; a finished
    // script's is removed by the commit (it is not among the new outputs).
    let kept = res.truncated && ckpt.path.is_file() && {
        let to = dir.path(crate::io::checkpoint::FILE_NAME);
        std::fs::rename(&ckpt.path, &to).map_err(|e| Error::io(&to, e))?;
        true
    };
    let path = dir.commit()?;
    for w in &res.warnings {
        out.say(format!("warning: {w}"));
    }
    for w in &res.not_written {
        out.say(format!("note: {w}"));
    }
    out.say(format!(
        "{} steps{}: {} of {} bonds broken, {} fragments, {:.3e} particle-steps/s; written to {}",
        res.steps,
        if res.truncated {
            " (cut by --max-steps)"
        } else {
            ""
        },
        summary.bonds_broken,
        summary.bonds_initial,
        summary.fragments,
        summary.particle_steps_per_second,
        path.display()
    ));
    if let Some(c) = &res.checkpoint {
        let mut s = String::new();
        if let Some(r) = c.resumed_from_step {
            let _ = write!(s, "resumed from LIGGGHTS step {r}; ");
        }
        match &c.last {
            Some((step, w)) => {
                let _ = write!(
                    s,
                    "{} checkpoint(s) written, the last at step {step} ({:.3} MB in {:.3} s)",
                    c.written,
                    w.bytes as f64 / 1e6,
                    w.seconds
                );
            }
            None => s.push_str("no checkpoint written"),
        }
        if kept {
            let _ = write!(
                s,
                "; {} kept: continue with --resume",
                path.join(crate::io::checkpoint::FILE_NAME).display()
            );
        } else if c.written > 0 {
            s.push_str("; removed at the end of the script");
        }
        out.say(s);
    }
    out.summary(&summary)
}
