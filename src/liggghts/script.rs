//! A LIGGGHTS input script of the bonded subset used by shared/reference/liggghts/, run natively
//! on the comminute DEM engine.
//!
//! The script is read line by line as LIGGGHTS does: `#` comments and `&` continuations,
//! `${NAME}` / `$X` substitution outside quotes (equal-style values as `%.15g`), then one command
//! per line. Equal-style variables are stored as text and evaluated when used (`v_NAME` in
//! `fix addforce` is re-evaluated every step). Output-only commands are acknowledged and
//! skipped; anything else is an error naming the file and line. The commands live in one file
//! per family (`script/setup.rs`, `atoms.rs`, `bonds.rs`, `fixes.rs`, `run.rs`, `control.rs`),
//! each with the names it takes in its `command`; `FAMILIES` lists them.
//!
//! Step numbering: the `run` during which `fix bond/create/gran` makes the bonds (at rest) is one
//! LIGGGHTS step in which nothing moves; comminute makes the bonds without stepping, so
//! LIGGGHTS step = engine step + 1 after it. Every step and time reported is LIGGGHTS's.
//! Files (`include`, STL) are found relative to the directory of the top-level script, the
//! working directory LIGGGHTS runs the reference cases in.

use super::expr::{evaluate, format_g15, Env};
use crate::dem::bond::LiggghtsGran;
use crate::dem::contact::HertzMindlin;
use crate::dem::mesh::{read_stl, regions, Triangle};
use crate::dem::{Motion, Particles, Simulation, Wall, WallShape};
use crate::error::{Error, Result};
use nalgebra::Vector3;
use std::collections::HashMap;
use std::path::{Path, PathBuf};

mod atom_ops;
mod atoms;
mod ave_time;
mod bonds;
mod check_timestep;
mod checkpoint;
mod control;
mod data_file;
mod env;
mod fixes;
mod motion;
mod output;
mod run;
mod setup;
mod variables;
pub use checkpoint::{run_script_checkpointed, CheckpointOptions, CheckpointReport};

type V3 = Vector3<f64>;

/// How a script is run.
#[derive(Debug, Clone, Default)]
pub struct RunOptions {
    /// Stop after this many LIGGGHTS steps in all (the script is cut there).
    pub max_steps: Option<u64>,
    /// Sample the time series every this many steps.
    pub sample_every: u64,
    /// Go on with a `run` whose cost estimate is long (`--yes`, see [`crate::cost`]).
    pub yes: bool,
}

/// Where the script's own output (thermo, `fix print`, dumps, `print`) goes.
#[derive(Debug, Clone, Default)]
pub struct ScriptFiles {
    /// The directory the script's output files are written in, as LIGGGHTS writes them in
    /// its working directory; `None`: they are not written (each output command says so once
    /// in the warnings).
    pub workdir: Option<PathBuf>,
    /// Print the thermo lines (and `print`) on stdout, as LIGGGHTS prints them on its screen.
    pub screen: bool,
    /// Resuming: the folder holding the output files written before the checkpoint.
    pub previous_outputs: Option<PathBuf>,
}

/// One row of the time series: LIGGGHTS step, time, broken bonds so far, named values.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
pub struct Sample {
    /// LIGGGHTS step.
    pub step: u64,
    /// Time (s) = step dt.
    pub time_s: f64,
    /// Bonds broken so far.
    pub broken: usize,
    /// (column name, value).
    pub values: Vec<(String, f64)>,
}

/// What a script run leaves behind.
#[derive(Debug)]
pub struct ScriptResult {
    /// The scene at the end.
    pub sim: Simulation<LiggghtsGran>,
    /// LIGGGHTS step number minus engine step number (the bond creation step).
    pub step_offset: u64,
    /// LIGGGHTS steps run in all.
    pub steps: u64,
    /// Bonds made by `fix bond/create/gran`.
    pub bonds_initial: usize,
    /// The time series.
    pub samples: Vec<Sample>,
    /// True when `--max-steps` cut the script.
    pub truncated: bool,
    /// Things LIGGGHTS would do differently or that deserve a look.
    pub warnings: Vec<String>,
    /// The script's output commands whose output is not written (file:line: command: why),
    /// one line per command.
    pub not_written: Vec<String>,
    /// Wall-clock seconds spent stepping.
    pub stepping_seconds: f64,
    /// Checkpoints written and read, when checkpointing was asked for.
    pub checkpoint: Option<CheckpointReport>,
}

#[derive(Debug, Clone, Copy, serde::Serialize, serde::Deserialize)]
struct Lattice {
    a: f64,
    origin: [f64; 3],
    #[serde(with = "checkpoint::basis")]
    basis: &'static [[f64; 3]],
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct BondCreate {
    id: String,
    factor: f64,
    max_per_atom: usize,
    active: bool,
    done: bool,
}

#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
struct WallMeta {
    fix: String,
    mesh: Option<String>,
    /// The mesh's `fix move/mesh` comes before this wall's fix: its setup zeroes the mesh's
    /// velocity before the wall's setup computes the wall's forces, at every run.
    #[serde(default)]
    move_first: bool,
}

#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Mesh {
    triangles: Vec<Triangle>,
    velocity: V3,
    /// `fix move/mesh rotate`: a point of the axis (m), the unit axis and the angular
    /// velocity (rad/s).
    #[serde(default)]
    spin: Option<(V3, V3, f64)>,
    /// `reference_point` of `fix mesh/surface/stress` (m): the torque `f_ID[4..6]` is about it.
    #[serde(default)]
    reference_point: V3,
}

/// The interpreter's state; serialized whole (but for what the command line gives) in the
/// checkpoints of [`checkpoint`].
#[derive(serde::Serialize, serde::Deserialize)]
struct Interp<'p> {
    #[serde(skip)]
    root: PathBuf,
    #[serde(skip)]
    opts: RunOptions,
    #[serde(skip, default = "checkpoint::hidden_bar")]
    progress: &'p indicatif::ProgressBar,
    file: PathBuf,
    line: usize,
    text: String,
    vars: HashMap<String, variables::Var>,
    /// Loops and branches (`jump`, `next`, `if`, `quit`).
    flow: control::Flow,
    pending: Particles,
    /// Bonds read by `read_data` (atom indices), made at the first run.
    data_bonds: Vec<(usize, usize)>,
    density: Vec<f64>,
    types: Vec<u32>,
    ntypes: Option<u32>,
    box_lohi: Option<([f64; 3], [f64; 3])>,
    regions: HashMap<String, ([f64; 3], [f64; 3])>,
    lattice: Option<Lattice>,
    groups: HashMap<String, Vec<bool>>,
    youngs: Option<f64>,
    poisson: Option<f64>,
    restitution: Option<f64>,
    friction: Option<f64>,
    pair_style: bool,
    bond_law: Option<LiggghtsGran>,
    bonded_style: bool,
    disable_normal_contact: bool,
    skin: Option<f64>,
    dt: Option<f64>,
    integrators: Vec<motion::Integrator>,
    bond_create: Option<BondCreate>,
    meshes: HashMap<String, Mesh>,
    /// Mesh ids in the order they were made (LIGGGHTS's order of its mesh fixes).
    mesh_order: Vec<String>,
    pending_walls: Vec<Wall>,
    wall_meta: Vec<WallMeta>,
    mesh_moves: HashMap<String, String>,
    /// Meshes whose `fix move/mesh` has not yet moved them a step: LIGGGHTS's walls see them at
    /// rest in a run's setup (the mesh's velocity property is made by the move's first step).
    #[serde(default)]
    meshes_unmoved: std::collections::BTreeSet<String>,
    /// The neighbour build count and each wall's (displacement, angle turned) at the last build.
    #[serde(default)]
    mesh_at_build: (u64, Vec<(V3, f64)>),
    /// A moving mesh moved past half the skin: the neighbour lists are built at the next step.
    #[serde(default)]
    mesh_rebuild_due: bool,
    /// The fixes check/timestep/gran.
    #[serde(default)]
    check_ts: Vec<check_timestep::CheckTimestep>,
    force_fixes: Vec<motion::ForceFix>,
    moves: Vec<motion::MoveFix>,
    /// Thermo, fix print, dumps and computes.
    out: output::Outputs,
    /// Where the script's own output goes.
    #[serde(skip)]
    files: ScriptFiles,
    other_fixes: Vec<String>,
    sim: Option<Simulation<LiggghtsGran>>,
    lig_step: u64,
    run_begin: u64,
    run_end: u64,
    bonds_initial: usize,
    samples: Vec<Sample>,
    warnings: Vec<String>,
    /// Output commands whose output is not written, one line each.
    not_written: Vec<String>,
    stopped: bool,
    stepping_seconds: f64,
    include_depth: usize,
    /// Commands (non-blank lines) executed so far, includes counted: the script position of a
    /// checkpoint.
    cmd_index: u64,
    /// Included and STL files read so far (names relative to the script's directory, as the
    /// script gives them) with their sha256, checked on resume against the files beside the
    /// script being resumed.
    inputs: Vec<(String, String)>,
    /// Resuming: the command (index) the checkpoint was written in; earlier ones are skipped.
    #[serde(skip)]
    replay_to: Option<u64>,
    /// Checkpoint writing, when asked for.
    #[serde(skip)]
    ckpt: Option<checkpoint::Ckpt>,
}

/// Two atoms whose centres are closer than this fraction of their radii's sum coincide.
const COINCIDENT_FRACTION: f64 = 1.0 - 1e-9;

/// Most atoms a script may create (a lattice fill is counted before it is made).
const MAX_ATOMS: f64 = 5e7;

const FCC: [[f64; 3]; 4] = [
    [0.0, 0.0, 0.0],
    [0.5, 0.5, 0.0],
    [0.5, 0.0, 0.5],
    [0.0, 0.5, 0.5],
];
const BCC: [[f64; 3]; 2] = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.5]];
const SC: [[f64; 3]; 1] = [[0.0, 0.0, 0.0]];

/// A family of commands (one file each): runs `cmd` if the family has it.
type Family = fn(&mut Interp<'_>, &str, &[String]) -> Option<Result<()>>;

/// The command families, asked in turn for each command.
const FAMILIES: &[Family] = &[
    control::command,
    variables::command,
    data_file::command,
    setup::command,
    atoms::command,
    bonds::command,
    fixes::command,
    output::command,
    run::command,
];

/// Runs the script at `path`.
pub fn run_script(
    path: &Path,
    opts: RunOptions,
    progress: &indicatif::ProgressBar,
) -> Result<ScriptResult> {
    run_script_checkpointed(path, opts, ScriptFiles::default(), None, progress)
}

/// A fresh interpreter for the script at `path`.
fn fresh_interp<'p>(
    path: &Path,
    opts: RunOptions,
    progress: &'p indicatif::ProgressBar,
) -> Interp<'p> {
    let root = path
        .parent()
        .map(Path::to_path_buf)
        .unwrap_or_else(|| PathBuf::from("."));
    Interp {
        root,
        opts,
        progress,
        file: path.to_path_buf(),
        line: 0,
        text: String::new(),
        vars: HashMap::new(),
        flow: control::Flow::default(),
        pending: Particles::default(),
        data_bonds: Vec::new(),
        density: Vec::new(),
        types: Vec::new(),
        ntypes: None,
        box_lohi: None,
        regions: HashMap::new(),
        lattice: None,
        groups: HashMap::new(),
        youngs: None,
        poisson: None,
        restitution: None,
        friction: None,
        pair_style: false,
        bond_law: None,
        bonded_style: false,
        disable_normal_contact: false,
        skin: None,
        dt: None,
        integrators: Vec::new(),
        bond_create: None,
        meshes: HashMap::new(),
        mesh_order: Vec::new(),
        pending_walls: Vec::new(),
        wall_meta: Vec::new(),
        mesh_moves: HashMap::new(),
        meshes_unmoved: Default::default(),
        mesh_at_build: (0, Vec::new()),
        mesh_rebuild_due: false,
        check_ts: Vec::new(),
        force_fixes: Vec::new(),
        moves: Vec::new(),
        out: output::Outputs::default(),
        files: ScriptFiles::default(),
        other_fixes: Vec::new(),
        sim: None,
        lig_step: 0,
        run_begin: 0,
        run_end: 0,
        bonds_initial: 0,
        samples: Vec::new(),
        warnings: Vec::new(),
        not_written: Vec::new(),
        stopped: false,
        stepping_seconds: 0.0,
        include_depth: 0,
        cmd_index: 0,
        inputs: Vec::new(),
        replay_to: None,
        ckpt: None,
    }
}

/// Runs the script `text` (read from `path`) on `it` and gathers the result.
fn finish_script(mut it: Interp<'_>, path: &Path, text: &str) -> Result<ScriptResult> {
    it.exec_text(path, text)?;
    if it.sim.is_none() {
        return Err(Error::input(format!(
            "{}: the script has no 'run' command",
            path.display()
        )));
    }
    if it.samples.last().map(|s| s.step) != Some(it.lig_step) {
        it.sample();
    }
    let sim = it.sim.take().expect("built at the first run");
    let step_offset = it.lig_step - sim.step;
    Ok(ScriptResult {
        step_offset,
        steps: it.lig_step,
        bonds_initial: it.bonds_initial,
        samples: it.samples,
        truncated: it.stopped,
        warnings: it.warnings,
        not_written: it.not_written,
        stepping_seconds: it.stepping_seconds,
        checkpoint: it.ckpt.map(|c| c.report),
        sim,
    })
}

/// Splits a line into words: whitespace-separated, quotes group words and are removed.
fn words(line: &str) -> Vec<String> {
    let mut out = Vec::new();
    let mut cur = String::new();
    let mut quote: Option<char> = None;
    let mut has = false;
    for c in line.chars() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => cur.push(c),
            None if c == '"' || c == '\'' => {
                quote = Some(c);
                has = true;
            }
            None if c.is_whitespace() => {
                if has || !cur.is_empty() {
                    out.push(std::mem::take(&mut cur));
                    has = false;
                }
            }
            None => cur.push(c),
        }
    }
    if has || !cur.is_empty() {
        out.push(cur);
    }
    out
}

/// The script line starting at `lines[*k]` with its `&` continuations joined; `*k` moves past
/// them.
fn joined_line(lines: &[String], k: &mut usize) -> String {
    let mut joined = String::new();
    loop {
        let l = lines[*k].trim_end();
        *k += 1;
        if let Some(stripped) = l.strip_suffix('&') {
            joined.push_str(stripped);
            joined.push(' ');
            if *k < lines.len() {
                continue;
            }
        } else {
            joined.push_str(l);
        }
        return joined;
    }
}

/// Strips a `#` comment outside quotes.
fn strip_comment(line: &str) -> &str {
    let mut quote: Option<char> = None;
    for (k, c) in line.char_indices() {
        match quote {
            Some(q) if c == q => quote = None,
            Some(_) => {}
            None if c == '"' || c == '\'' => quote = Some(c),
            None if c == '#' => return &line[..k],
            None => {}
        }
    }
    line
}

impl Interp<'_> {
    fn err(&self, msg: impl std::fmt::Display) -> Error {
        Error::input(format!(
            "{}:{}: {msg} (in '{}')",
            self.file.display(),
            self.line,
            self.text.trim()
        ))
    }

    fn exec_text(&mut self, file: &Path, text: &str) -> Result<()> {
        let mut file = file.to_path_buf();
        let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
        let mut k = 0;
        while k < lines.len() && !self.stopped && !self.flow.quit {
            let first = k;
            let joined = joined_line(&lines, &mut k);
            self.file = file.clone();
            self.line = first + 1;
            self.text = joined.clone();
            let line = strip_comment(&joined).to_string();
            if line.trim().is_empty() {
                continue;
            }
            self.cmd_index += 1;
            if self.replay_to.is_some() {
                self.replay(&line)?;
            } else {
                let line = self.substitute(&line)?;
                let w = words(&line);
                if w.is_empty() {
                    continue;
                }
                self.command(&w)?;
            }
            if let Some(j) = self.flow.pending.take() {
                if let Some(f) = &j.file {
                    let p = self.root.join(f);
                    let t = std::fs::read_to_string(&p)
                        .map_err(|e| self.err(format!("jump to {}: {e}", p.display())))?;
                    self.note_input(f, t.as_bytes());
                    lines = t.lines().map(str::to_string).collect();
                    file = p;
                }
                k = self.label_line(&lines, &file, &j)?;
            }
        }
        Ok(())
    }

    /// `${NAME}` and `$X` outside quotes.
    fn substitute(&self, line: &str) -> Result<String> {
        let mut out = String::new();
        let mut quote: Option<char> = None;
        let mut it = line.char_indices().peekable();
        while let Some((k, c)) = it.next() {
            match quote {
                Some(q) if c == q => quote = None,
                Some(_) => {}
                None if c == '"' || c == '\'' => quote = Some(c),
                None if c == '$' => {
                    let name = if line[k + 1..].starts_with('{') {
                        let end = line[k + 2..]
                            .find('}')
                            .ok_or_else(|| self.err("'${' without '}'"))?;
                        let name = line[k + 2..k + 2 + end].to_string();
                        for _ in 0..end + 2 {
                            it.next();
                        }
                        name
                    } else {
                        match it.next() {
                            Some((_, ch)) => ch.to_string(),
                            None => return Err(self.err("'$' at the end of the line")),
                        }
                    };
                    let v = self.value_of(&name)?;
                    out.push_str(&v);
                    continue;
                }
                None => {}
            }
            out.push(c);
        }
        Ok(out)
    }

    fn num(&self, s: &str) -> Result<f64> {
        match s.parse::<f64>() {
            Ok(v) if v.is_finite() => Ok(v),
            _ => evaluate(s, self)
                .ok()
                .filter(|v| v.is_finite() && !s.is_empty())
                .ok_or_else(|| self.err(format!("'{s}' is not a number"))),
        }
    }

    fn int(&self, s: &str) -> Result<u64> {
        let v = self.num(s)?;
        if v >= 0.0 && v == v.trunc() && v < 1e18 {
            Ok(v as u64)
        } else {
            Err(self.err(format!("'{s}' is not a non-negative integer")))
        }
    }

    fn arg<'a>(&self, w: &'a [String], k: usize, what: &str) -> Result<&'a str> {
        w.get(k)
            .map(String::as_str)
            .ok_or_else(|| self.err(format!("missing {what}")))
    }

    fn particles(&self) -> &Particles {
        match &self.sim {
            Some(s) => &s.particles,
            None => &self.pending,
        }
    }

    fn particles_mut(&mut self) -> &mut Particles {
        match &mut self.sim {
            Some(s) => &mut s.particles,
            None => &mut self.pending,
        }
    }

    fn walls_mut(&mut self) -> &mut Vec<Wall> {
        match &mut self.sim {
            Some(s) => &mut s.walls,
            None => &mut self.pending_walls,
        }
    }

    fn command(&mut self, w: &[String]) -> Result<()> {
        let cmd = w[0].as_str();
        for family in FAMILIES {
            if let Some(r) = family(self, cmd, w) {
                return r;
            }
        }
        Err(self.err(format!("unsupported command '{cmd}'")))
    }

    fn model_options_off(&self, rest: &[String]) -> bool {
        rest.len().is_multiple_of(2)
            && rest.chunks(2).all(|c| {
                matches!(c[0].as_str(), "rolling_friction" | "cohesion" | "surface")
                    && matches!(c[1].as_str(), "off" | "default")
            })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn words_and_comments() {
        assert_eq!(
            words(strip_comment(
                "fix out all print 10 \"${t} # x\" file f # c"
            )),
            vec!["fix", "out", "all", "print", "10", "${t} # x", "file", "f"]
        );
    }
}
