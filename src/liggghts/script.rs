//! A LIGGGHTS input script of the bonded subset used by shared/reference/liggghts/, run natively
//! on the comminute DEM engine.
//!
//! The script is read line by line as LIGGGHTS does: `#` comments and `&` continuations,
//! `${NAME}` / `$X` substitution outside quotes (equal-style values as `%.15g`), then one command
//! per line. Equal-style variables are stored as text and evaluated when used (`v_NAME` in
//! `fix addforce` is re-evaluated every step). Output-only commands are acknowledged and
//! skipped; anything else is an error naming the file and line.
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

mod checkpoint;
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
}

#[derive(Debug, serde::Serialize, serde::Deserialize)]
struct Mesh {
    triangles: Vec<Triangle>,
    velocity: V3,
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
    vars: HashMap<String, String>,
    pending: Particles,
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
    nve: Option<String>,
    bond_create: Option<BondCreate>,
    meshes: HashMap<String, Mesh>,
    pending_walls: Vec<Wall>,
    wall_meta: Vec<WallMeta>,
    mesh_moves: HashMap<String, String>,
    motion_fixes: Vec<(String, Vec<usize>, Motion)>,
    addforce: Vec<(String, Vec<usize>, [String; 3])>,
    other_fixes: Vec<String>,
    sim: Option<Simulation<LiggghtsGran>>,
    lig_step: u64,
    run_begin: u64,
    run_end: u64,
    bonds_initial: usize,
    samples: Vec<Sample>,
    warnings: Vec<String>,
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

/// Output-only commands: acknowledged and skipped.
const OUTPUT_ONLY: &[&str] = &[
    "thermo",
    "thermo_style",
    "thermo_modify",
    "dump",
    "dump_modify",
    "undump",
    "compute",
    "uncompute",
    "compute_modify",
    "write_dump",
    "communicate",
    "comm_modify",
    "atom_modify",
    "hard_particles",
    "newton",
    "processors",
    "echo",
    "log",
    "print",
];

/// Runs the script at `path`.
pub fn run_script(
    path: &Path,
    opts: RunOptions,
    progress: &indicatif::ProgressBar,
) -> Result<ScriptResult> {
    run_script_checkpointed(path, opts, None, progress)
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
        pending: Particles::default(),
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
        nve: None,
        bond_create: None,
        meshes: HashMap::new(),
        pending_walls: Vec::new(),
        wall_meta: Vec::new(),
        mesh_moves: HashMap::new(),
        motion_fixes: Vec::new(),
        addforce: Vec::new(),
        other_fixes: Vec::new(),
        sim: None,
        lig_step: 0,
        run_begin: 0,
        run_end: 0,
        bonds_initial: 0,
        samples: Vec::new(),
        warnings: Vec::new(),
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
        let lines: Vec<&str> = text.lines().collect();
        let mut k = 0;
        while k < lines.len() && !self.stopped {
            let first = k;
            let mut joined = String::new();
            loop {
                let l = lines[k].trim_end();
                k += 1;
                if let Some(stripped) = l.strip_suffix('&') {
                    joined.push_str(stripped);
                    joined.push(' ');
                    if k < lines.len() {
                        continue;
                    }
                } else {
                    joined.push_str(l);
                }
                break;
            }
            self.file = file.to_path_buf();
            self.line = first + 1;
            self.text = joined.clone();
            let line = strip_comment(&joined).to_string();
            if line.trim().is_empty() {
                continue;
            }
            self.cmd_index += 1;
            if self.replay_to.is_some() {
                self.replay(&line)?;
                continue;
            }
            let line = self.substitute(&line)?;
            let w = words(&line);
            if w.is_empty() {
                continue;
            }
            self.command(&w)?;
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

    fn value_of(&self, name: &str) -> Result<String> {
        let e = self
            .vars
            .get(name)
            .ok_or_else(|| self.err(format!("unknown variable '{name}'")))?;
        let v = evaluate(e, self).map_err(|m| self.err(format!("variable '{name}': {m}")))?;
        Ok(format_g15(v))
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

    fn members(&self, group: &str) -> Result<Vec<usize>> {
        let n = self.particles().len();
        if group == "all" {
            return Ok((0..n).collect());
        }
        let g = self
            .groups
            .get(group)
            .ok_or_else(|| self.err(format!("unknown group '{group}'")))?;
        Ok((0..n)
            .filter(|&i| g.get(i).copied().unwrap_or(false))
            .collect())
    }

    fn region(&self, name: &str) -> Result<([f64; 3], [f64; 3])> {
        self.regions
            .get(name)
            .copied()
            .ok_or_else(|| self.err(format!("unknown region '{name}'")))
    }

    fn add_atom(&mut self, ty: u32, x: V3) -> Result<()> {
        if self.sim.is_some() {
            return Err(self.err("creating atoms after the first 'run' is not supported"));
        }
        let nt = self
            .ntypes
            .ok_or_else(|| self.err("create_atoms before create_box"))?;
        if ty == 0 || ty > nt {
            return Err(self.err(format!("atom type {ty} is not in 1..{nt}")));
        }
        // LIGGGHTS defaults for a granular atom: diameter 1, density 1.
        self.pending.push(x, 0.5, 1.0);
        self.density.push(1.0);
        self.types.push(ty);
        Ok(())
    }

    fn command(&mut self, w: &[String]) -> Result<()> {
        let cmd = w[0].as_str();
        if OUTPUT_ONLY.contains(&cmd) {
            return Ok(());
        }
        match cmd {
            "variable" => self.cmd_variable(w),
            "include" => {
                let f = self.arg(w, 1, "file name")?;
                let p = self.root.join(f);
                let text = std::fs::read_to_string(&p)
                    .map_err(|e| self.err(format!("include file {}: {e}", p.display())))?;
                self.note_input(f, text.as_bytes());
                if self.include_depth > 16 {
                    return Err(self.err("includes nested too deep"));
                }
                let (file, line, txt) = (self.file.clone(), self.line, self.text.clone());
                self.include_depth += 1;
                self.exec_text(&p, &text)?;
                self.include_depth -= 1;
                (self.file, self.line, self.text) = (file, line, txt);
                Ok(())
            }
            "units" => match w.get(1).map(String::as_str) {
                Some("si") => Ok(()),
                _ => Err(self.err("only 'units si' is supported")),
            },
            "dimension" => match w.get(1).map(String::as_str) {
                Some("3") => Ok(()),
                _ => Err(self.err("only 'dimension 3' is supported")),
            },
            "atom_style" => self.cmd_atom_style(w),
            "boundary" => {
                if w.len() != 4 || w[1..].iter().any(|b| b.contains('p')) {
                    return Err(self.err("only non-periodic boundaries (f or m) are supported"));
                }
                Ok(())
            }
            "region" => self.cmd_region(w),
            "create_box" => {
                let n = self.int(self.arg(w, 1, "number of atom types")?)?;
                let r = self.region(self.arg(w, 2, "region")?)?;
                self.ntypes = Some(n as u32);
                self.box_lohi = Some(r);
                Ok(())
            }
            "lattice" => self.cmd_lattice(w),
            "create_atoms" => self.cmd_create_atoms(w),
            "set" => self.cmd_set(w),
            "group" => self.cmd_group(w),
            "neighbor" => {
                let s = self.num(self.arg(w, 1, "skin")?)?;
                if s < 0.0 {
                    return Err(self.err(format!("negative skin {s}")));
                }
                if w.get(2).map(String::as_str) != Some("bin") {
                    return Err(self.err("only 'neighbor SKIN bin' is supported"));
                }
                self.skin = Some(s);
                if let Some(sim) = &mut self.sim {
                    sim.neighbors.skin = s;
                }
                Ok(())
            }
            "neigh_modify" => Ok(()),
            "pair_style" => {
                let ok = w.len() >= 6
                    && w[1] == "gran"
                    && w[2] == "model"
                    && w[3] == "hertz"
                    && w[4] == "tangential"
                    && w[5] == "history"
                    && self.model_options_off(&w[6..]);
                if !ok {
                    return Err(self.err(
                        "only 'pair_style gran model hertz tangential history' is supported",
                    ));
                }
                self.pair_style = true;
                Ok(())
            }
            "pair_coeff" => {
                if w.len() == 3 && w[1] == "*" && w[2] == "*" {
                    Ok(())
                } else {
                    Err(self.err("only 'pair_coeff * *' is supported"))
                }
            }
            "bond_style" => match w.get(1).map(String::as_str) {
                Some("gran") if w.len() == 2 => Ok(()),
                _ => Err(self.err("only 'bond_style gran' is supported")),
            },
            "bond_coeff" => self.cmd_bond_coeff(w),
            "timestep" => {
                let dt = self.num(self.arg(w, 1, "time step")?)?;
                if dt <= 0.0 {
                    return Err(self.err(format!("time step {dt} must be positive")));
                }
                self.dt = Some(dt);
                if let Some(sim) = &mut self.sim {
                    sim.dt = dt;
                }
                Ok(())
            }
            "fix" => self.cmd_fix(w),
            "fix_modify" => {
                let id = self.arg(w, 1, "fix id")?;
                if let Some(bc) = self.bond_create.as_mut().filter(|b| b.id == id) {
                    if w.len() == 4 && w[2] == "every" && w[3] == "0" {
                        bc.active = false;
                        return Ok(());
                    }
                }
                if self.known_fix(id) && w.len() >= 4 && w[2] == "energy" {
                    return Ok(());
                }
                Err(self.err("only 'fix_modify BONDCREATE every 0' is supported"))
            }
            "unfix" => self.cmd_unfix(w),
            "velocity" => self.cmd_velocity(w),
            "run" => {
                let n = self.int(self.arg(w, 1, "number of steps")?)?;
                if w.len() > 2 {
                    return Err(self.err("only 'run N' without options is supported"));
                }
                self.run(n)
            }
            _ => Err(self.err(format!("unsupported command '{cmd}'"))),
        }
    }

    fn model_options_off(&self, rest: &[String]) -> bool {
        rest.len().is_multiple_of(2)
            && rest.chunks(2).all(|c| {
                matches!(c[0].as_str(), "rolling_friction" | "cohesion" | "surface")
                    && matches!(c[1].as_str(), "off" | "default")
            })
    }

    fn cmd_variable(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "variable name")?.to_string();
        match w.get(2).map(String::as_str) {
            Some("equal") if w.len() >= 4 => {
                self.vars.insert(name, w[3..].join(" "));
                Ok(())
            }
            _ => Err(self.err("only 'variable NAME equal EXPRESSION' is supported")),
        }
    }

    fn cmd_atom_style(&mut self, w: &[String]) -> Result<()> {
        let s: Vec<&str> = w[1..].iter().map(String::as_str).collect();
        match s.as_slice() {
            ["granular"] | ["sphere"] => Ok(()),
            ["hybrid", "granular", "bond/gran", rest @ ..] => {
                self.bonded_style = true;
                let mut k = 0;
                while k < rest.len() {
                    let v = rest
                        .get(k + 1)
                        .ok_or_else(|| self.err(format!("'{}' needs a value", rest[k])))?;
                    match rest[k] {
                        "n_bondtypes" => {
                            if self.int(v)? != 1 {
                                return Err(self.err("only one bond type is supported"));
                            }
                        }
                        "bonds_per_atom" => {
                            self.int(v)?;
                        }
                        "disableNormalContact" => {
                            self.disable_normal_contact = match *v {
                                "0" => false,
                                "1" => true,
                                _ => return Err(self.err("disableNormalContact takes 0 or 1")),
                            }
                        }
                        other => {
                            return Err(self.err(format!("unsupported atom_style keyword '{other}'")))
                        }
                    }
                    k += 2;
                }
                Ok(())
            }
            _ => Err(self.err(
                "only 'atom_style granular' or 'atom_style hybrid granular bond/gran ...' is supported",
            )),
        }
    }

    fn lattice_scale(&self, units: Option<&str>) -> Result<f64> {
        match units {
            Some("box") => Ok(1.0),
            Some("lattice") | None => self.lattice.map(|l| l.a).ok_or_else(|| {
                self.err("lattice units without a 'lattice' command (add 'units box')")
            }),
            Some(u) => Err(self.err(format!("unknown units '{u}'"))),
        }
    }

    fn units_kw(&self, rest: &[String]) -> Result<Option<String>> {
        match rest {
            [] => Ok(None),
            [k, v] if k == "units" => Ok(Some(v.clone())),
            _ => Err(self.err(format!("unsupported options '{}'", rest.join(" ")))),
        }
    }

    fn cmd_region(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "region id")?.to_string();
        if w.get(2).map(String::as_str) != Some("block") || w.len() < 9 {
            return Err(self.err("only 'region ID block xlo xhi ylo yhi zlo zhi' is supported"));
        }
        let units = self.units_kw(&w[9..])?;
        let s = self.lattice_scale(units.as_deref())?;
        let mut lo = [0.0; 3];
        let mut hi = [0.0; 3];
        for a in 0..3 {
            lo[a] = self.num(&w[3 + 2 * a])? * s;
            hi[a] = self.num(&w[4 + 2 * a])? * s;
            if hi[a] < lo[a] {
                return Err(self.err("region block with hi < lo"));
            }
        }
        self.regions.insert(name, (lo, hi));
        Ok(())
    }

    fn cmd_lattice(&mut self, w: &[String]) -> Result<()> {
        let basis: &'static [[f64; 3]] = match w.get(1).map(String::as_str) {
            Some("fcc") => &FCC,
            Some("bcc") => &BCC,
            Some("sc") => &SC,
            _ => return Err(self.err("only 'lattice fcc|bcc|sc A [origin x y z]' is supported")),
        };
        let a = self.num(self.arg(w, 2, "lattice constant")?)?;
        if a <= 0.0 {
            return Err(self.err(format!("lattice constant {a} must be positive")));
        }
        let mut origin = [0.0; 3];
        match &w[3..] {
            [] => {}
            [k, x, y, z] if k == "origin" => {
                origin = [self.num(x)?, self.num(y)?, self.num(z)?];
            }
            _ => return Err(self.err("only the 'origin' option of lattice is supported")),
        }
        self.lattice = Some(Lattice { a, origin, basis });
        Ok(())
    }

    fn cmd_create_atoms(&mut self, w: &[String]) -> Result<()> {
        let ty = self.int(self.arg(w, 1, "atom type")?)? as u32;
        match w.get(2).map(String::as_str) {
            Some("single") if w.len() >= 6 => {
                let units = self.units_kw(&w[6..])?;
                let s = self.lattice_scale(units.as_deref())?;
                let x = V3::new(self.num(&w[3])?, self.num(&w[4])?, self.num(&w[5])?) * s;
                if let Some((lo, hi)) = self.box_lohi {
                    if (0..3).any(|a| x[a] < lo[a] || x[a] >= hi[a]) {
                        return Err(self.err("create_atoms single: the point is outside the box"));
                    }
                }
                self.add_atom(ty, x)
            }
            Some("region") if w.len() == 4 => {
                let (lo, hi) = self.region(&w[3])?;
                let lat = self
                    .lattice
                    .ok_or_else(|| self.err("create_atoms region without a 'lattice'"))?;
                let (blo, bhi) = self
                    .box_lohi
                    .ok_or_else(|| self.err("create_atoms before create_box"))?;
                let range = |a: usize| {
                    (
                        (lo[a] / lat.a).floor() as i64 - 1,
                        (hi[a] / lat.a).ceil() as i64 + 1,
                    )
                };
                let (rx, ry, rz) = (range(0), range(1), range(2));
                let sites = [rx, ry, rz]
                    .iter()
                    .map(|r| (r.1 - r.0 + 1) as f64)
                    .product::<f64>()
                    * lat.basis.len() as f64;
                if sites.is_nan() || sites > MAX_ATOMS {
                    return Err(self.err(format!(
                        "create_atoms region {}: {sites:.3e} lattice sites, more atoms than the \
                         {MAX_ATOMS:e} a script may create; use a larger lattice spacing or a \
                         smaller region",
                        w[3]
                    )));
                }
                // LAMMPS order: k (z) outer, then j, i, basis.
                for k in rz.0..=rz.1 {
                    for j in ry.0..=ry.1 {
                        for i in rx.0..=rx.1 {
                            for b in lat.basis {
                                let x = V3::new(
                                    (i as f64 + b[0] + lat.origin[0]) * lat.a,
                                    (j as f64 + b[1] + lat.origin[1]) * lat.a,
                                    (k as f64 + b[2] + lat.origin[2]) * lat.a,
                                );
                                let inside = (0..3).all(|a| x[a] >= lo[a] && x[a] <= hi[a]);
                                let in_box = (0..3).all(|a| x[a] >= blo[a] && x[a] < bhi[a]);
                                if inside && in_box {
                                    self.add_atom(ty, x)?;
                                }
                            }
                        }
                    }
                }
                Ok(())
            }
            _ => Err(self.err(
                "only 'create_atoms T single x y z [units box]' and 'create_atoms T region R' are supported",
            )),
        }
    }

    fn cmd_set(&mut self, w: &[String]) -> Result<()> {
        if self.sim.is_some() {
            return Err(self.err("'set' after the first 'run' is not supported"));
        }
        let what = self.arg(w, 1, "set style")?;
        let who = self.arg(w, 2, "set target")?;
        let idx: Vec<usize> = match what {
            "group" => self.members(who)?,
            "atom" => vec![(self.int(who)? as usize).wrapping_sub(1)],
            "type" => {
                let t = self.int(who)? as u32;
                (0..self.types.len())
                    .filter(|&i| self.types[i] == t)
                    .collect()
            }
            _ => return Err(self.err("only 'set group|atom|type ...' is supported")),
        };
        let n = self.particles().len();
        if idx.iter().any(|&i| i >= n) {
            return Err(self.err(format!("no atom {who}")));
        }
        let mut k = 3;
        if w.len() < 5 || !(w.len() - 3).is_multiple_of(2) {
            return Err(self.err("set needs KEYWORD VALUE pairs"));
        }
        while k + 1 < w.len() {
            let v = self.num(&w[k + 1])?;
            match w[k].as_str() {
                "density" => {
                    if v <= 0.0 {
                        return Err(self.err(format!("invalid density {v}: must be positive")));
                    }
                    for &i in &idx {
                        self.density[i] = v;
                    }
                }
                "diameter" => {
                    if v <= 0.0 {
                        return Err(self.err(format!("invalid diameter {v}: must be positive")));
                    }
                    for &i in &idx {
                        self.particles_mut().radius[i] = 0.5 * v;
                    }
                }
                other => return Err(self.err(format!("unsupported set keyword '{other}'"))),
            }
            k += 2;
        }
        // Mass from density and radius (LIGGGHTS keeps the per-atom density).
        for &i in &idx {
            let r = self.particles().radius[i];
            let m = self.density[i] * 4.0 / 3.0 * std::f64::consts::PI * r * r * r;
            self.particles_mut().mass[i] = m;
        }
        Ok(())
    }

    fn cmd_group(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "group name")?.to_string();
        if name == "all" {
            return Err(self.err("group 'all' cannot be redefined"));
        }
        let n = self.particles().len();
        let mut m = vec![false; n];
        match w.get(2).map(String::as_str) {
            Some("id") if w.len() > 3 => {
                for a in &w[3..] {
                    let (lo, hi) = match a.split_once(':') {
                        Some((l, h)) => (self.int(l)?, self.int(h)?),
                        None => (self.int(a)?, self.int(a)?),
                    };
                    for id in lo.max(1)..=hi {
                        if let Some(x) = m.get_mut(id as usize - 1) {
                            *x = true;
                        }
                    }
                }
            }
            Some("type") if w.len() > 3 => {
                for a in &w[3..] {
                    let t = self.int(a)? as u32;
                    for (i, x) in m.iter_mut().enumerate() {
                        *x |= self.types[i] == t;
                    }
                }
            }
            Some("region") if w.len() == 4 => {
                let (lo, hi) = self.region(&w[3])?;
                let p = &self.particles().pos;
                for (i, x) in m.iter_mut().enumerate() {
                    *x = (0..3).all(|a| p[i][a] >= lo[a] && p[i][a] <= hi[a]);
                }
            }
            _ => return Err(self.err("only 'group NAME id|type|region ...' is supported")),
        }
        // Groups are static, as in LIGGGHTS: atoms made later are not members.
        let old = self.groups.remove(&name);
        if let Some(old) = old {
            for (i, x) in m.iter_mut().enumerate() {
                *x |= old.get(i).copied().unwrap_or(false);
            }
        }
        self.groups.insert(name, m);
        Ok(())
    }

    fn cmd_bond_coeff(&mut self, w: &[String]) -> Result<()> {
        if w.len() != 11 {
            return Err(self.err(
                "expected 'bond_coeff 1 ro ri Yb Gb damp_type damp_val break_type sigma tau'",
            ));
        }
        if self.int(&w[1])? != 1 {
            return Err(self.err("only bond type 1 is supported"));
        }
        let v: Vec<f64> = w[2..].iter().map(|s| self.num(s)).collect::<Result<_>>()?;
        let beta = match v[4] as i64 {
            0 => 0.0,
            1 => v[5],
            d => return Err(self.err(format!("damp_type {d}: only 0 and 1 are supported"))),
        };
        if v[6] != 1.0 {
            return Err(self.err(format!("break_type {}: only 1 (stress) is supported", w[8])));
        }
        if v[0] <= 0.0 || v[1] < 0.0 || v[1] >= v[0] || v[2] <= 0.0 || v[3] <= 0.0 {
            return Err(self.err("bond_coeff needs ro > ri >= 0, Yb > 0, Gb > 0"));
        }
        self.bond_law = Some(LiggghtsGran {
            ro: v[0],
            ri: v[1],
            youngs_pa: v[2],
            shear_pa: v[3],
            beta,
            sigma_max_pa: v[7],
            tau_max_pa: v[8],
        });
        Ok(())
    }

    fn known_fix(&self, id: &str) -> bool {
        self.nve.as_deref() == Some(id)
            || self.bond_create.as_ref().is_some_and(|b| b.id == id)
            || self.meshes.contains_key(id)
            || self.wall_meta.iter().any(|m| m.fix == id)
            || self.mesh_moves.contains_key(id)
            || self.motion_fixes.iter().any(|f| f.0 == id)
            || self.addforce.iter().any(|f| f.0 == id)
            || self.other_fixes.iter().any(|f| f == id)
    }

    fn cmd_fix(&mut self, w: &[String]) -> Result<()> {
        if w.len() < 4 {
            return Err(self.err("fix needs ID GROUP STYLE"));
        }
        let (id, group, style) = (w[1].clone(), w[2].as_str(), w[3].as_str());
        if self.known_fix(&id) {
            return Err(self.err(format!(
                "fix '{id}' redefined: unfix it first (redefinition is not supported)"
            )));
        }
        match style {
            "property/global" => self.fix_property(&id, w),
            "nve/sphere" => {
                if group != "all" || w.len() != 4 {
                    return Err(self.err("only 'fix ID all nve/sphere' is supported"));
                }
                self.nve = Some(id);
                Ok(())
            }
            "bond/create/gran" => {
                // fix ID G bond/create/gran Nevery itype jtype Rmin btype maxbonds doNorm yes
                let ok = w.len() == 12 && w[10] == "doNorm" && w[11] == "yes" && group == "all";
                if !ok {
                    return Err(self.err(
                        "only 'fix ID all bond/create/gran 1 1 1 FACTOR 1 MAXBONDS doNorm yes' is supported",
                    ));
                }
                let factor = self.num(&w[7])?;
                let max_per_atom = self.int(&w[9])? as usize;
                if self.bond_create.as_ref().is_some_and(|b| b.done) {
                    return Err(self.err("a second bond/create/gran is not supported"));
                }
                self.bond_create = Some(BondCreate {
                    id,
                    factor,
                    max_per_atom,
                    active: true,
                    done: false,
                });
                Ok(())
            }
            "mesh/surface" | "mesh/surface/stress" => self.fix_mesh(&id, w),
            "wall/gran" => self.fix_wall(&id, w),
            "move/mesh" => {
                // fix ID G move/mesh mesh M linear vx vy vz
                let ok = w.len() == 10 && w[4] == "mesh" && w[6] == "linear";
                if !ok {
                    return Err(
                        self.err("only 'fix ID G move/mesh mesh M linear vx vy vz' is supported")
                    );
                }
                let v = V3::new(self.num(&w[7])?, self.num(&w[8])?, self.num(&w[9])?);
                let mesh = w[5].clone();
                let Some(m) = self.meshes.get_mut(&mesh) else {
                    return Err(self.err(format!("unknown mesh '{mesh}'")));
                };
                if self.mesh_moves.values().any(|x| *x == mesh) {
                    return Err(self.err("a second move/mesh on one mesh is not supported"));
                }
                m.velocity = v;
                self.set_mesh_velocity(&mesh, v);
                self.mesh_moves.insert(id, mesh);
                Ok(())
            }
            "setforce" | "freeze" | "move" => {
                let members = self.members(group)?;
                let motion = match style {
                    "setforce" => {
                        let zero =
                            w.len() == 7 && w[4..7].iter().all(|s| self.num(s).ok() == Some(0.0));
                        if !zero {
                            return Err(self.err("only 'fix ID G setforce 0 0 0' is supported"));
                        }
                        Motion::PrescribedVelocity
                    }
                    "freeze" => {
                        if w.len() != 4 {
                            return Err(self.err("fix freeze takes no arguments"));
                        }
                        Motion::Frozen
                    }
                    _ => {
                        if w.len() != 8 || w[4] != "linear" {
                            return Err(
                                self.err("only 'fix ID G move linear vx vy vz' is supported")
                            );
                        }
                        let v = V3::new(self.num(&w[5])?, self.num(&w[6])?, self.num(&w[7])?);
                        let p = self.particles_mut();
                        for &i in &members {
                            p.vel[i] = v;
                            p.omega[i] = V3::zeros();
                        }
                        Motion::PrescribedVelocity
                    }
                };
                self.motion_fixes.push((id, members, motion));
                self.apply_motions();
                Ok(())
            }
            "addforce" => {
                if w.len() != 7 {
                    return Err(self.err("only 'fix ID G addforce fx fy fz' is supported"));
                }
                let members = self.members(group)?;
                let e = [w[4].clone(), w[5].clone(), w[6].clone()];
                for s in &e {
                    evaluate(s, self).map_err(|m| self.err(format!("addforce '{s}': {m}")))?;
                }
                self.addforce.push((id, members, e));
                self.apply_addforce()?;
                Ok(())
            }
            "print" | "check/timestep/gran" | "check/timestep/bond" => {
                self.other_fixes.push(id);
                Ok(())
            }
            _ => Err(self.err(format!("unsupported fix style '{style}'"))),
        }
    }

    fn fix_property(&mut self, id: &str, w: &[String]) -> Result<()> {
        let what = self.arg(w, 4, "property name")?;
        let kind = self.arg(w, 5, "peratomtype or peratomtypepair")?;
        let vals: Vec<&String> = match kind {
            "peratomtype" => w[6..].iter().collect(),
            "peratomtypepair" => w.get(7..).map(|s| s.iter().collect()).unwrap_or_default(),
            _ => return Err(self.err(format!("unsupported property/global kind '{kind}'"))),
        };
        let v: Vec<f64> = vals.iter().map(|s| self.num(s)).collect::<Result<_>>()?;
        let Some(&first) = v.first() else {
            return Err(self.err("property/global without values"));
        };
        if v.iter().any(|&x| x != first) {
            return Err(self.err(
                "different materials per atom type are not supported (all values must be equal)",
            ));
        }
        let slot = match what {
            "youngsModulus" => &mut self.youngs,
            "poissonsRatio" => &mut self.poisson,
            "coefficientRestitution" => &mut self.restitution,
            "coefficientFriction" => &mut self.friction,
            other => return Err(self.err(format!("unsupported property/global '{other}'"))),
        };
        *slot = Some(first);
        self.other_fixes.push(id.to_string());
        Ok(())
    }

    fn fix_mesh(&mut self, id: &str, w: &[String]) -> Result<()> {
        // fix ID G mesh/surface file F type T [scale s] [move dx dy dz] [curvature c]
        if w.len() < 8 || w[4] != "file" || w[6] != "type" {
            return Err(self.err("expected 'fix ID G mesh/surface file F.stl type T ...'"));
        }
        let path = self.root.join(&w[5]);
        if !path.is_file() {
            return Err(self.err(format!("STL file {} not found", path.display())));
        }
        let mut tris = read_stl(&path).map_err(|e| self.err(e))?;
        if let Ok(bytes) = std::fs::read(&path) {
            self.note_input(&w[5], &bytes);
        }
        let mut k = 8;
        while k < w.len() {
            match w[k].as_str() {
                "scale" if k + 1 < w.len() => {
                    let s = self.num(&w[k + 1])?;
                    for t in &mut tris {
                        for v in t.iter_mut() {
                            *v *= s;
                        }
                    }
                    k += 2;
                }
                "move" if k + 3 < w.len() => {
                    let d = V3::new(
                        self.num(&w[k + 1])?,
                        self.num(&w[k + 2])?,
                        self.num(&w[k + 3])?,
                    );
                    for t in &mut tris {
                        for v in t.iter_mut() {
                            *v += d;
                        }
                    }
                    k += 4;
                }
                "curvature" | "stress" | "verbose" | "heal" if k + 1 < w.len() => k += 2,
                other => return Err(self.err(format!("unsupported mesh/surface option '{other}'"))),
            }
        }
        self.meshes.insert(
            id.to_string(),
            Mesh {
                triangles: tris,
                velocity: V3::zeros(),
            },
        );
        Ok(())
    }

    fn fix_wall(&mut self, id: &str, w: &[String]) -> Result<()> {
        let ok = w.len() > 8
            && w[4] == "model"
            && w[5] == "hertz"
            && w[6] == "tangential"
            && w[7] == "history";
        if !ok {
            return Err(self
                .err("only 'fix ID G wall/gran model hertz tangential history ...' is supported"));
        }
        if w[2] != "all" {
            return Err(self.err("only walls acting on group 'all' are supported"));
        }
        let mut k = 8;
        while k + 1 < w.len() && matches!(w[k].as_str(), "rolling_friction" | "cohesion") {
            if w[k + 1] != "off" {
                return Err(self.err(format!("{} {} is not supported", w[k], w[k + 1])));
            }
            k += 2;
        }
        let n = self.particles().len();
        match w.get(k).map(String::as_str) {
            Some("mesh") => {
                if w.get(k + 1).map(String::as_str) != Some("n_meshes") {
                    return Err(self.err("expected 'mesh n_meshes N meshes M1 ...'"));
                }
                let nm = self.int(self.arg(w, k + 2, "n_meshes")?)? as usize;
                if w.get(k + 3).map(String::as_str) != Some("meshes") || w.len() < k + 4 + nm {
                    return Err(self.err("expected 'mesh n_meshes N meshes M1 ... MN'"));
                }
                let names = w[k + 4..k + 4 + nm].to_vec();
                self.trailing_wall_options(&w[k + 4 + nm..])?;
                for m in names {
                    let mesh = self
                        .meshes
                        .get(&m)
                        .ok_or_else(|| self.err(format!("unknown mesh '{m}'")))?;
                    let vel = mesh.velocity;
                    let shapes: Vec<WallShape> = regions(&mesh.triangles)
                        .into_iter()
                        .map(|r| WallShape::Mesh(Box::new(r)))
                        .collect();
                    for s in shapes {
                        self.walls_mut().push(Wall::new(s, vel, n));
                        self.wall_meta.push(WallMeta {
                            fix: id.to_string(),
                            mesh: Some(m.clone()),
                        });
                    }
                }
                Ok(())
            }
            Some("primitive") => {
                // primitive type T {x,y,z}plane C
                if w.get(k + 1).map(String::as_str) != Some("type") || w.len() < k + 5 {
                    return Err(self.err("expected 'primitive type T xplane|yplane|zplane C'"));
                }
                let axis = match w[k + 3].as_str() {
                    "xplane" => 0,
                    "yplane" => 1,
                    "zplane" => 2,
                    other => {
                        return Err(self.err(format!(
                            "primitive wall '{other}' is not supported (only x/y/zplane)"
                        )))
                    }
                };
                let c = self.num(&w[k + 4])?;
                self.trailing_wall_options(&w[k + 5..])?;
                // The side of the spheres: LIGGGHTS planes act on both sides; the normal points to
                // where the spheres' centroid is.
                let p = self.particles();
                let mean = if p.is_empty() {
                    c + 1.0
                } else {
                    p.pos.iter().map(|x| x[axis]).sum::<f64>() / p.len() as f64
                };
                let mut normal = V3::zeros();
                normal[axis] = if mean >= c { 1.0 } else { -1.0 };
                let mut point = V3::zeros();
                point[axis] = c;
                self.walls_mut().push(Wall::new(
                    WallShape::Plane { point, normal },
                    V3::zeros(),
                    n,
                ));
                self.wall_meta.push(WallMeta {
                    fix: id.to_string(),
                    mesh: None,
                });
                Ok(())
            }
            _ => Err(self.err("wall/gran needs 'mesh ...' or 'primitive ...'")),
        }
    }

    fn trailing_wall_options(&self, rest: &[String]) -> Result<()> {
        if rest.len().is_multiple_of(2)
            && rest
                .chunks(2)
                .all(|c| c[0] == "store_force" && matches!(c[1].as_str(), "yes" | "no"))
        {
            Ok(())
        } else {
            Err(self.err(format!(
                "unsupported wall/gran options '{}'",
                rest.join(" ")
            )))
        }
    }

    fn set_mesh_velocity(&mut self, mesh: &str, v: V3) {
        let idx: Vec<usize> = (0..self.wall_meta.len())
            .filter(|&k| self.wall_meta[k].mesh.as_deref() == Some(mesh))
            .collect();
        let walls = self.walls_mut();
        for k in idx {
            walls[k].velocity = v;
        }
    }

    fn apply_motions(&mut self) {
        let fixes = self.motion_fixes.clone();
        let p = self.particles_mut();
        for m in p.motion.iter_mut() {
            *m = Motion::Free;
        }
        for (_, members, motion) in fixes {
            for i in members {
                // Freeze wins over a prescribed velocity.
                if p.motion[i] != Motion::Frozen {
                    p.motion[i] = motion;
                }
            }
        }
    }

    fn apply_addforce(&mut self) -> Result<()> {
        let mut f = vec![V3::zeros(); self.particles().len()];
        for (_, members, e) in &self.addforce {
            let mut v = V3::zeros();
            for a in 0..3 {
                v[a] = evaluate(&e[a], self).map_err(|m| self.err(format!("addforce: {m}")))?;
            }
            for &i in members {
                f[i] += v;
            }
        }
        self.particles_mut().external_force = f;
        Ok(())
    }

    fn cmd_unfix(&mut self, w: &[String]) -> Result<()> {
        let id = self.arg(w, 1, "fix id")?.to_string();
        if !self.known_fix(&id) {
            return Err(self.err(format!("unknown fix '{id}'")));
        }
        if self.nve.as_deref() == Some(id.as_str()) {
            return Err(self.err("unfix of the nve/sphere integrator is not supported"));
        }
        if self.meshes.contains_key(&id) {
            if self
                .wall_meta
                .iter()
                .any(|m| m.mesh.as_deref() == Some(id.as_str()))
            {
                return Err(self.err("unfix of a mesh still used by a wall/gran is not supported"));
            }
            self.meshes.remove(&id);
        }
        if let Some(mesh) = self.mesh_moves.remove(&id) {
            if let Some(m) = self.meshes.get_mut(&mesh) {
                m.velocity = V3::zeros();
            }
            self.set_mesh_velocity(&mesh, V3::zeros());
        }
        if self.wall_meta.iter().any(|m| m.fix == id) {
            let keep: Vec<bool> = self.wall_meta.iter().map(|m| m.fix != id).collect();
            let mut k = 0;
            self.walls_mut().retain(|_| {
                k += 1;
                keep[k - 1]
            });
            self.wall_meta.retain(|m| m.fix != id);
        }
        if self.motion_fixes.iter().any(|f| f.0 == id) {
            self.motion_fixes.retain(|f| f.0 != id);
            self.apply_motions();
        }
        if self.addforce.iter().any(|f| f.0 == id) {
            self.addforce.retain(|f| f.0 != id);
            self.apply_addforce()?;
        }
        if self.bond_create.as_ref().is_some_and(|b| b.id == id) {
            if let Some(b) = self.bond_create.as_mut() {
                b.active = false;
                b.id.clear();
            }
        }
        self.other_fixes.retain(|f| *f != id);
        Ok(())
    }

    fn cmd_velocity(&mut self, w: &[String]) -> Result<()> {
        let members = self.members(self.arg(w, 1, "group")?)?;
        if w.get(2).map(String::as_str) != Some("set") || w.len() < 6 {
            return Err(self.err("only 'velocity G set vx vy vz' is supported"));
        }
        let rest = &w[6..];
        let ok = rest.len().is_multiple_of(2)
            && rest
                .chunks(2)
                .all(|c| (c[0] == "units" && c[1] == "box") || (c[0] == "sum" && c[1] == "no"));
        if !ok {
            return Err(self.err(format!("unsupported velocity options '{}'", rest.join(" "))));
        }
        let comp: Vec<Option<f64>> = w[3..6]
            .iter()
            .map(|s| {
                if s == "NULL" {
                    Ok(None)
                } else {
                    self.num(s).map(Some)
                }
            })
            .collect::<Result<_>>()?;
        let p = self.particles_mut();
        for &i in &members {
            for (a, c) in comp.iter().enumerate() {
                if let Some(v) = c {
                    p.vel[i][a] = *v;
                }
            }
        }
        Ok(())
    }

    fn build(&mut self) -> Result<()> {
        if self.sim.is_some() {
            return Ok(());
        }
        let dt = self.dt.ok_or_else(|| self.err("run before 'timestep'"))?;
        if !self.pair_style {
            return Err(self.err("run before 'pair_style gran model hertz tangential history'"));
        }
        if self.nve.is_none() {
            return Err(self.err("run without 'fix ID all nve/sphere': nothing would move"));
        }
        if self.pending.is_empty() {
            return Err(self.err("run without atoms"));
        }
        let need = |v: Option<f64>, what: &str| {
            v.ok_or_else(|| self.err(format!("run before 'fix ... property/global {what}'")))
        };
        let (e, nu) = (
            need(self.youngs, "youngsModulus")?,
            need(self.poisson, "poissonsRatio")?,
        );
        let (er, mu) = (
            need(self.restitution, "coefficientRestitution")?,
            need(self.friction, "coefficientFriction")?,
        );
        let contact = HertzMindlin::new(e, nu, er, mu);
        let law = self.bond_law.unwrap_or(LiggghtsGran {
            ro: 1.0,
            ri: 0.0,
            youngs_pa: 0.0,
            shear_pa: 0.0,
            beta: 0.0,
            sigma_max_pa: f64::INFINITY,
            tau_max_pa: f64::INFINITY,
        });
        let particles = std::mem::take(&mut self.pending);
        if let Some((i, j, _)) = crate::io::particles_csv::find_overlap(
            &particles.pos,
            &particles.radius,
            COINCIDENT_FRACTION,
        ) {
            return Err(self.err(format!(
                "atoms {} and {} coincide (centres {:e} m apart): their contact has no direction",
                i + 1,
                j + 1,
                (particles.pos[j] - particles.pos[i]).norm()
            )));
        }
        let mut sim = Simulation::new(particles, law, contact, (e, nu), dt);
        sim.neighbors.skin = self.skin.unwrap_or(0.0);
        sim.disable_bonded_contact = self.disable_normal_contact;
        // A script's outputs (forces, breaks, fragments, kinetic energy) do not need the energy
        // budget, which then costs nothing.
        sim.track_energy = false;
        sim.walls = std::mem::take(&mut self.pending_walls);
        self.sim = Some(sim);
        Ok(())
    }

    fn create_bonds(&mut self) -> Result<()> {
        let Some(bc) = self.bond_create.clone() else {
            return Ok(());
        };
        if bc.done {
            if bc.active {
                return Err(self.err(format!(
                    "fix {} bond/create/gran is still active in a later run: comminute makes bonds once; add 'fix_modify {} every 0' after the first run",
                    bc.id, bc.id
                )));
            }
            return Ok(());
        }
        if self.bond_law.is_none() || !self.bonded_style {
            return Err(self.err(
                "bond/create/gran needs 'atom_style hybrid granular bond/gran' and 'bond_coeff'",
            ));
        }
        let moving = {
            let p = self.particles();
            p.vel.iter().chain(&p.omega).any(|v| v.norm_squared() > 0.0)
        };
        if moving {
            return Err(self.err(
                "bonds are made at rest only: set velocities after the run that creates the bonds",
            ));
        }
        let sim = self.sim.as_mut().expect("built");
        let made = sim.bond_touching(bc.factor);
        self.bonds_initial = made;
        let mut count = vec![0usize; sim.particles.len()];
        for b in 0..sim.bonds.len() {
            count[sim.bonds.i[b] as usize] += 1;
            count[sim.bonds.j[b] as usize] += 1;
        }
        if let Some(c) = count.iter().copied().max().filter(|&c| c > bc.max_per_atom) {
            self.warnings.push(format!(
                "a sphere got {c} bonds, more than the {} allowed by bond/create/gran: LIGGGHTS would drop some",
                bc.max_per_atom
            ));
        }
        if let Some(b) = self.bond_create.as_mut() {
            b.done = true;
        }
        Ok(())
    }

    fn run(&mut self, n: u64) -> Result<()> {
        self.build()?;
        let steps = match self.opts.max_steps {
            Some(m) => n.min(m.saturating_sub(self.lig_step)),
            None => n,
        };
        let atoms = self.particles().len();
        crate::cost::check(
            &crate::cost::Estimate::dem(
                format!("run {n}: {steps} steps of {atoms} atoms"),
                steps as f64 * atoms as f64,
                0.0,
            ),
            &format!("{}: line {}: run {n}", self.file.display(), self.line),
            self.opts.yes,
            crate::output::Output {
                json: false,
                quiet: true,
                yes: self.opts.yes,
            },
        )?;
        let mut left = n;
        self.run_begin = self.lig_step;
        self.run_end = self.lig_step + n;
        if n > 0 && self.bond_create.as_ref().is_some_and(|b| !b.done) {
            self.create_bonds()?;
            // The creation step: nothing moves (checked at rest).
            self.lig_step += 1;
            left -= 1;
        } else if n > 0 {
            self.create_bonds()?;
        }
        if let Err(e) = self.sim.as_ref().expect("built").check_time_step() {
            return Err(self.err(format!("timestep: {e}")));
        }
        self.run_steps(left)
    }

    /// The time loop of a `run`: `left` steps (fewer if `--max-steps` cuts the script).
    fn run_steps(&mut self, left: u64) -> Result<()> {
        self.progress.inc_length(left);
        let dynamic_force = self
            .addforce
            .iter()
            .any(|(_, _, e)| e.iter().any(|s| s.parse::<f64>().is_err()));
        let clock = std::time::Instant::now();
        let mut since_tick = 0u64;
        for _ in 0..left {
            if self.opts.max_steps.is_some_and(|m| self.lig_step >= m) {
                // Cut here: a checkpoint (when asked for) continues the script from this step.
                if self.ckpt.as_ref().is_some_and(|c| c.writes()) {
                    self.write_checkpoint(clock.elapsed().as_secs_f64())?;
                }
                self.stopped = true;
                break;
            }
            if dynamic_force {
                // Evaluated at the step about to be made, as fix addforce's post_force does.
                self.lig_step += 1;
                let r = self.apply_addforce();
                self.lig_step -= 1;
                r?;
            }
            self.sim.as_mut().expect("built").step();
            self.lig_step += 1;
            if self.lig_step.is_multiple_of(self.opts.sample_every) {
                self.sample();
            }
            since_tick += 1;
            if since_tick == 1000 {
                self.check_finite()?;
                self.progress.inc(since_tick);
                since_tick = 0;
                if self.ckpt.as_ref().is_some_and(|c| c.due()) {
                    self.write_checkpoint(clock.elapsed().as_secs_f64())?;
                }
            }
        }
        self.progress.inc(since_tick);
        self.stepping_seconds += clock.elapsed().as_secs_f64();
        self.check_finite()?;
        self.check_box();
        Ok(())
    }

    /// Ends the run with an error naming the step, the atom and the quantity when a position,
    /// velocity or force stopped being finite.
    fn check_finite(&self) -> Result<()> {
        let Some(sim) = &self.sim else { return Ok(()) };
        match sim.particles.first_non_finite() {
            Some((i, what)) => Err(self.err(format!(
                "by step {}: the {what} of atom {} is not finite; the run is unstable (time step, \
                 overlapping or coincident atoms?)",
                self.lig_step,
                i + 1
            ))),
            None => Ok(()),
        }
    }

    fn check_box(&mut self) {
        let (Some((lo, hi)), Some(sim)) = (self.box_lohi, &self.sim) else {
            return;
        };
        let p = &sim.particles;
        let near = (0..p.len()).find(|&i| {
            (0..3).any(|a| {
                p.pos[i][a] - lo[a] < 0.75 * p.radius[i] || hi[a] - p.pos[i][a] < 0.75 * p.radius[i]
            })
        });
        if let Some(i) = near {
            let tag = format!("atom {} came within 0.75 R of a box face", i + 1);
            if !self.warnings.iter().any(|w| w.starts_with(&tag)) {
                self.warnings.push(format!(
                    "{tag} by step {}: LIGGGHTS would drop its bonds (or lose it); comminute does not",
                    self.lig_step
                ));
            }
        }
    }

    fn sample(&mut self) {
        let Some(sim) = &self.sim else { return };
        let mut values = Vec::new();
        let mut seen: Vec<&str> = Vec::new();
        for (k, m) in self.wall_meta.iter().enumerate() {
            let name = m.mesh.as_deref().unwrap_or(&m.fix);
            if seen.contains(&name) {
                continue;
            }
            seen.push(name);
            let same = |j: usize| {
                self.wall_meta[j]
                    .mesh
                    .as_deref()
                    .unwrap_or(&self.wall_meta[j].fix)
                    == name
            };
            let f: V3 = (0..sim.walls.len())
                .filter(|&j| same(j))
                .map(|j| sim.walls[j].force)
                .sum();
            for (a, c) in ["x", "y", "z"].iter().enumerate() {
                values.push((format!("{name}_f{c}_n"), f[a]));
            }
            let d = sim.walls[k].displacement;
            if sim.walls[k].velocity.norm_squared() > 0.0 || d.norm_squared() > 0.0 {
                for (a, c) in ["x", "y", "z"].iter().enumerate() {
                    values.push((format!("{name}_d{c}_m"), d[a]));
                }
            }
        }
        values.push(("kinetic_j".to_string(), sim.particles.kinetic_energy()));
        for (id, members, _) in &self.motion_fixes {
            let f: V3 = members.iter().map(|&i| sim.recorded_force[i]).sum();
            for (a, c) in ["x", "y", "z"].iter().enumerate() {
                values.push((format!("{id}_f{c}_n"), f[a]));
            }
        }
        // Loaded groups: the applied force and where the group's centroid is.
        for (id, members, _) in &self.addforce {
            if members.is_empty() {
                continue;
            }
            let f: V3 = members
                .iter()
                .map(|&i| sim.particles.external_force[i])
                .sum();
            let x: V3 =
                members.iter().map(|&i| sim.particles.pos[i]).sum::<V3>() / members.len() as f64;
            for (a, c) in ["x", "y", "z"].iter().enumerate() {
                values.push((format!("{id}_f{c}_n"), f[a]));
            }
            for (a, c) in ["x", "y", "z"].iter().enumerate() {
                values.push((format!("{id}_{c}_m"), x[a]));
            }
        }
        self.samples.push(Sample {
            step: self.lig_step,
            time_s: self.lig_step as f64 * sim.dt,
            broken: sim.breaks.len(),
            values,
        });
    }
}

impl Env for Interp<'_> {
    fn variable(&self, name: &str) -> Option<String> {
        self.vars.get(name).cloned()
    }

    fn keyword(&self, name: &str) -> Option<f64> {
        let dt = self.dt.unwrap_or(0.0);
        match name {
            "step" => Some(self.lig_step as f64),
            "dt" => Some(dt),
            "time" => Some(self.lig_step as f64 * dt),
            "atoms" => Some(self.particles().len() as f64),
            "ke" => Some(self.particles().kinetic_energy()),
            _ => None,
        }
    }

    fn atom_value(&self, name: &str, id: usize) -> Option<f64> {
        let p = self.particles();
        let i = id.checked_sub(1).filter(|&i| i < p.len())?;
        Some(match name {
            "x" => p.pos[i].x,
            "y" => p.pos[i].y,
            "z" => p.pos[i].z,
            "vx" => p.vel[i].x,
            "vy" => p.vel[i].y,
            "vz" => p.vel[i].z,
            "mass" => p.mass[i],
            "radius" => p.radius[i],
            _ => return None,
        })
    }

    fn group_function(&self, name: &str, args: &[String]) -> Option<f64> {
        let m = self.members(args.first()?).ok()?;
        let p = self.particles();
        match (name, args.len()) {
            ("count", 1) => Some(m.len() as f64),
            ("mass", 1) => Some(m.iter().map(|&i| p.mass[i]).sum()),
            ("bound", 2) => {
                let (a, max) = match args[1].as_str() {
                    "xmin" => (0, false),
                    "xmax" => (0, true),
                    "ymin" => (1, false),
                    "ymax" => (1, true),
                    "zmin" => (2, false),
                    "zmax" => (2, true),
                    _ => return None,
                };
                let it = m.iter().map(|&i| p.pos[i][a]);
                Some(if max {
                    it.fold(f64::NEG_INFINITY, f64::max)
                } else {
                    it.fold(f64::INFINITY, f64::min)
                })
            }
            _ => None,
        }
    }

    fn ramp_fraction(&self) -> f64 {
        if self.run_end > self.run_begin {
            (self.lig_step as f64 - self.run_begin as f64)
                / (self.run_end as f64 - self.run_begin as f64)
        } else {
            0.0
        }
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
