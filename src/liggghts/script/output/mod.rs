//! Output: `thermo`, `thermo_style custom`, `thermo_modify`, `fix print`, `dump custom`,
//! `dump local`, `dump_modify`, `undump`, `write_dump`, `compute`, `print`, `log`, in
//! LIGGGHTS's text formats, at the steps LIGGGHTS writes them.
//!
//! Files are written where the script names them, relative to the run's working directory
//! ([`ScriptFiles::workdir`]). The thermo lines and `print` go to the log file (`log.liggghts`
//! unless the script has a `log` command) and to the screen when [`RunOptions::screen`] is
//! set. An output this interpreter cannot write (a dump style, a keyword or a compute it does
//! not have) is said once, by its command's line, in the run's warnings; the run goes on.
//!
//! When they are written: the thermo header and line at the setup of every `run`, then every
//! N steps (multiples of N) and at the last step of the run; `fix print` at the end of every
//! step that is a multiple of its N; a dump at the setup of a `run` when the step is a
//! multiple of its N (and it was not written at that step yet), then at every multiple of N.

mod compute;
mod dump;

use super::*;
pub(super) use crate::liggghts::printf::c_format;
pub(super) use compute::atom_field;
use compute::int_field;
use std::fmt::Write as _;
use std::io::Write as _;

/// An output file: truncated when first written, appended to afterwards (and after a
/// checkpoint's resume).
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct OutFile {
    /// The name the script gives (relative to the working directory).
    pub name: String,
    /// Written to at least once.
    pub opened: bool,
    #[serde(skip)]
    fh: Option<std::io::BufWriter<std::fs::File>>,
}

impl OutFile {
    pub(super) fn new(name: &str) -> Self {
        OutFile {
            name: name.to_string(),
            ..Default::default()
        }
    }

    /// Appends `text` (opening the file first: truncating it on its first write).
    pub(super) fn write(&mut self, dir: &Path, previous: Option<&Path>, text: &str) -> Result<()> {
        let path = dir.join(&self.name);
        if self.fh.is_none() {
            if self.opened {
                // Resumed: the file written before the checkpoint is continued.
                if let Some(prev) = previous {
                    let old = prev.join(&self.name);
                    if !path.exists() && old.is_file() {
                        std::fs::copy(&old, &path).map_err(|e| Error::io(&path, e))?;
                    }
                }
            }
            let f = std::fs::OpenOptions::new()
                .create(true)
                .write(true)
                .append(self.opened)
                .truncate(!self.opened)
                .open(&path)
                .map_err(|e| Error::io(&path, e))?;
            self.fh = Some(std::io::BufWriter::new(f));
            self.opened = true;
        }
        let fh = self.fh.as_mut().expect("opened");
        fh.write_all(text.as_bytes())
            .map_err(|e| Error::io(&path, e))
    }

    pub(super) fn flush(&mut self, dir: &Path) -> Result<()> {
        if let Some(fh) = &mut self.fh {
            fh.flush()
                .map_err(|e| Error::io(&dir.join(&self.name), e))?;
        }
        Ok(())
    }
}

/// A `fix ID G print N "text" [file F | append F] [screen yes|no] [title T]`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct Print {
    id: String,
    every: u64,
    text: String,
    file: Option<OutFile>,
    screen: bool,
    /// False once it could not be evaluated (said once).
    live: bool,
    /// The line of the `fix` command (for the notice).
    at: String,
}

/// What a dump writes.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
enum DumpStyle {
    /// `dump custom`: one line per atom.
    Custom,
    /// `dump local`: one line per bond of a `compute property/local`.
    Local,
    /// `dump mesh/stl`: the meshes as an ASCII STL file (`fields` name the meshes; none: all).
    MeshStl,
}

/// A `dump ID G custom|local N FILE fields...`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct Dump {
    id: String,
    group: String,
    style: DumpStyle,
    every: u64,
    /// The file name as given (a `*` is replaced by the step: one file per snapshot).
    file: String,
    fields: Vec<String>,
    /// `dump_modify format`: one C format per column.
    format: Option<Vec<String>>,
    /// The single file (when the name has no `*`).
    out: Option<OutFile>,
    last: Option<u64>,
    first: bool,
}

/// A compute this interpreter evaluates.
#[derive(Debug, Clone, serde::Serialize, serde::Deserialize)]
enum Compute {
    /// `compute ID G property/local` of bond fields (batom1, batom2, btype, beqdist,
    /// bbondbroken, batom1x..batom2z, bforceX..Z, btorqueX..Z).
    BondLocal(Vec<String>),
    /// `compute ID G pair/gran/local KEYWORDS`: one row per sphere-sphere contact, its columns
    /// in LIGGGHTS's order (pos: 6, vel: 6, id: 3, force, force_normal, force_tangential: 3
    /// each, contactArea, delta: 1, contactPoint: 3), each column named by its quantity.
    PairGranLocal(Vec<String>),
    /// `compute ID G reduce MODE input...` (sum, min, max, ave) of per-atom values or of
    /// columns of a property/local compute.
    Reduce {
        group: String,
        mode: String,
        inputs: Vec<String>,
    },
    /// `compute ID G property/atom fields...`: per-atom values (for `compute reduce`).
    PropertyAtom(String, Vec<String>),
    /// `compute ID G ke`: translational kinetic energy (J).
    Ke(String),
    /// `compute ID G erotate/sphere`: rotational kinetic energy (J).
    Erotate(String),
    /// `compute ID G com`: centre of mass (m).
    Com(String),
    /// A compute style (or field) not evaluated here, with the reason.
    Unsupported(String),
}

/// The output state of a script.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Outputs {
    thermo_every: u64,
    thermo_keys: Option<Vec<String>>,
    /// Thermo is not written (an unsupported keyword; said once).
    thermo_off: bool,
    last_thermo: Option<u64>,
    log: Option<OutFile>,
    prints: Vec<Print>,
    dumps: Vec<Dump>,
    computes: HashMap<String, Compute>,
    /// The fixes ave/time, in the order they were made.
    pub(super) ave_times: Vec<super::ave_time::AveTime>,
    /// Notices already given (one per output command that is not written).
    said: Vec<String>,
    /// Wall-clock start of the current run (s since the first run), for `cpu`.
    #[serde(skip)]
    run_clock: Option<std::time::Instant>,
}

/// Why a file is not written when the run has no working directory.
pub(super) const NO_DIR: &str = "no working directory was given for the script's files";

/// The thermo header word of a keyword, as LIGGGHTS prints it.
fn thermo_header(key: &str) -> &str {
    match key {
        "step" => "Step",
        "atoms" => "Atoms",
        "ke" => "KinEng",
        "cpu" => "CPU",
        "time" => "Time",
        "dt" => "Dt",
        "elapsed" => "Elapsed",
        "elaplong" => "Elaplong",
        other => other,
    }
}

/// Thermo keywords with integer values (`%8ld`).
fn thermo_int(key: &str) -> bool {
    matches!(key, "step" | "atoms" | "numbonds" | "elapsed" | "elaplong")
}

impl Interp<'_> {
    /// Says once (per `tag`) that an output is not written, naming the current line.
    pub(super) fn not_written(&mut self, tag: &str, why: &str) {
        if self.out.said.iter().any(|s| s == tag) {
            return;
        }
        self.out.said.push(tag.to_string());
        let msg = format!(
            "{}:{}: '{}': not written ({why})",
            self.file.display(),
            self.line,
            self.text.trim()
        );
        self.not_written.push(msg);
    }

    /// True when compute `id` exists.
    pub(super) fn has_compute(&self, id: &str) -> bool {
        self.out.computes.contains_key(id)
    }

    /// `thermo N`, `thermo_style custom ...`, `thermo_modify ...`.
    pub(super) fn cmd_thermo(&mut self, w: &[String]) -> Result<()> {
        match w[0].as_str() {
            "thermo" => {
                self.out.thermo_every = self.int(self.arg(w, 1, "thermo interval")?)?;
            }
            "thermo_style" => match w.get(1).map(String::as_str) {
                Some("custom") if w.len() > 2 => {
                    let keys = w[2..].to_vec();
                    let known = |k: &str| {
                        matches!(
                            k,
                            "step"
                                | "atoms"
                                | "ke"
                                | "cpu"
                                | "time"
                                | "dt"
                                | "numbonds"
                                | "elapsed"
                                | "elaplong"
                        ) || k.starts_with("v_")
                            || k.starts_with("f_")
                            || k.starts_with("c_")
                    };
                    if let Some(k) = keys.iter().find(|k| !known(k)) {
                        let k = k.clone();
                        self.out.thermo_off = true;
                        self.not_written(
                            "thermo",
                            &format!("thermo keyword '{k}' is not supported"),
                        );
                    } else {
                        self.out.thermo_off = false;
                    }
                    self.out.thermo_keys = Some(keys);
                }
                Some("one") => self.out.thermo_keys = None,
                _ => {
                    self.out.thermo_off = true;
                    self.not_written("thermo", "only thermo_style custom and one are written");
                }
            },
            _ => {
                // thermo_modify: lost ignore, norm no, flush yes are what is written anyway.
                let rest = &w[1..];
                let ok = rest.len().is_multiple_of(2)
                    && rest.chunks(2).all(|c| {
                        matches!(
                            (c[0].as_str(), c[1].as_str()),
                            ("lost", "ignore" | "warn" | "error")
                                | ("norm", "no")
                                | ("flush", "yes" | "no")
                                | ("lost/bond", _)
                        )
                    });
                if !ok {
                    self.not_written(
                        "thermo_modify",
                        "only thermo_modify lost, norm no and flush are taken",
                    );
                }
            }
        }
        Ok(())
    }

    /// `fix ID G print N "text" [file F | append F] [screen yes|no] [title T]`.
    pub(super) fn fix_print(&mut self, id: &str, w: &[String]) -> Result<()> {
        let every = self.int(self.arg(w, 4, "print interval")?)?;
        if every == 0 {
            return Err(self.err("fix print interval 0"));
        }
        let text = self.arg(w, 5, "print text")?.to_string();
        let (mut file, mut screen, mut title, mut append) = (None, true, None, false);
        let mut k = 6;
        while k < w.len() {
            let v = self
                .arg(w, k + 1, &format!("value of '{}'", w[k]))?
                .to_string();
            match w[k].as_str() {
                "file" => file = Some(v),
                "append" => {
                    file = Some(v);
                    append = true;
                }
                "screen" => {
                    screen = match v.as_str() {
                        "yes" => true,
                        "no" => false,
                        _ => return Err(self.err(format!("screen '{v}': yes or no"))),
                    }
                }
                "title" => title = Some(v),
                other => return Err(self.err(format!("unknown fix print keyword '{other}'"))),
            }
            k += 2;
        }
        let mut out = file.as_deref().map(OutFile::new);
        if let Some(f) = &mut out {
            f.opened = append;
            let head = match title.as_deref() {
                Some("none") => None,
                Some(t) => Some(format!("{t}\n")),
                None => Some(format!("# Fix print output for fix {id}\n")),
            };
            if let Some(h) = head {
                if self.replay_to.is_none() {
                    if let Some(dir) = &self.files.workdir {
                        f.write(dir, None, &h)?;
                    }
                }
            }
        }
        self.out.prints.push(Print {
            id: id.to_string(),
            every,
            text,
            file: out,
            screen,
            live: true,
            at: format!("{}:{}", self.file.display(), self.line),
        });
        self.other_fixes.push(id.to_string());
        Ok(())
    }

    /// True when fix `id` is a fix print.
    pub(super) fn out_has_print(&self, id: &str) -> bool {
        self.out.prints.iter().any(|p| p.id == id)
    }

    /// Drops the output of fix `id` (unfix of a fix print).
    pub(super) fn unfix_output(&mut self, id: &str) -> Result<()> {
        let Some(dir) = self.files.workdir.clone() else {
            return Ok(());
        };
        if let Some(k) = self.out.prints.iter().position(|p| p.id == id) {
            let mut p = self.out.prints.remove(k);
            if let Some(f) = &mut p.file {
                f.flush(&dir)?;
            }
        }
        Ok(())
    }

    /// `print "TEXT" [keyword value ...]` and `log FILE [append]`.
    pub(super) fn cmd_print_log(&mut self, w: &[String]) -> Result<()> {
        match w[0].as_str() {
            "print" => {
                // print "TEXT" [file F | append F] [screen yes|no] [universe yes|no]
                // The quoted text is substituted here, as LIGGGHTS does.
                let text = self.substitute(self.arg(w, 1, "text")?)?;
                let (mut file, mut append, mut screen, mut newline) = (None, false, true, true);
                let mut k = 2;
                while k < w.len() {
                    if !matches!(w[k].as_str(), "file" | "append" | "screen" | "newline") {
                        return Err(self.err(format!(
                            "print: '{}' is not a keyword (file, append, screen, newline); put \
                             the text in quotes",
                            w[k]
                        )));
                    }
                    let v = self
                        .arg(w, k + 1, &format!("value of '{}'", w[k]))?
                        .to_string();
                    match (w[k].as_str(), v.as_str()) {
                        ("file", _) => file = Some(v),
                        ("append", _) => {
                            file = Some(v);
                            append = true;
                        }
                        ("screen" | "newline", "yes" | "no") => {
                            if w[k] == "screen" {
                                screen = v == "yes";
                            } else {
                                newline = v == "yes";
                            }
                        }
                        (key, _) => {
                            return Err(self.err(format!(
                                "print: '{key} {v}' is not a keyword (file, append, screen, \
                                 newline); put the text in quotes"
                            )))
                        }
                    }
                    k += 2;
                }
                let line = if newline { format!("{text}\n") } else { text };
                if let Some(name) = file {
                    match self.files.workdir.clone() {
                        Some(dir) if self.replay_to.is_none() => {
                            let mut f = OutFile::new(&name);
                            f.opened = append;
                            f.write(&dir, None, &line)?;
                            f.flush(&dir)?;
                        }
                        Some(_) => {}
                        None => self.not_written(&format!("print {name}"), NO_DIR),
                    }
                }
                if screen {
                    self.screen_log(&line)?;
                }
                Ok(())
            }
            "log" => {
                let name = self.arg(w, 1, "log file")?.to_string();
                if let Some(f) = &mut self.out.log {
                    if let Some(dir) = &self.files.workdir {
                        f.flush(dir)?;
                    }
                }
                if name == "none" {
                    self.out.log = Some(OutFile::new(""));
                    return Ok(());
                }
                let mut f = OutFile::new(&name);
                f.opened = w.get(2).map(String::as_str) == Some("append");
                self.out.log = Some(f);
                Ok(())
            }
            _ => Ok(()),
        }
    }

    /// Writes `text` to the screen (when asked for) and the log file.
    fn screen_log(&mut self, text: &str) -> Result<()> {
        if self.files.screen {
            print!("{text}");
        }
        if self.replay_to.is_some() {
            return Ok(());
        }
        let log = self
            .out
            .log
            .get_or_insert_with(|| OutFile::new("log.liggghts"));
        if log.name.is_empty() {
            return Ok(());
        }
        let Some(dir) = self.files.workdir.clone() else {
            self.not_written("log", NO_DIR);
            return Ok(());
        };
        log.write(&dir, self.files.previous_outputs.as_deref(), text)
    }

    /// The thermo line (or header) at the current step.
    fn thermo_line(&mut self, header: bool) -> Result<()> {
        if self.out.thermo_off {
            return Ok(());
        }
        let keys = self
            .out
            .thermo_keys
            .clone()
            .unwrap_or_else(|| vec!["step".into(), "atoms".into(), "ke".into()]);
        if self.out.thermo_keys.is_none() {
            self.not_written(
                "thermo_style one",
                "thermo_style one: temp epair emol etotal press are not computed; the thermo \
                 lines have step atoms ke",
            );
        }
        let mut line = String::new();
        for k in &keys {
            if header {
                let h = thermo_header(k);
                if thermo_int(k) {
                    let _ = write!(line, "{h:>8} ");
                } else {
                    let _ = write!(line, "{h:>14} ");
                }
                continue;
            }
            let v = match k.as_str() {
                "numbonds" => self
                    .sim
                    .as_ref()
                    .map(|s| s.bonds.intact.iter().filter(|&&b| b).count() as f64)
                    .unwrap_or(0.0),
                "cpu" => self
                    .out
                    .run_clock
                    .map(|c| c.elapsed().as_secs_f64())
                    .unwrap_or(0.0),
                "elapsed" => (self.lig_step - self.run_begin) as f64,
                "elaplong" => self.lig_step as f64,
                _ => match evaluate(k, self) {
                    Ok(v) => v,
                    Err(m) => {
                        self.out.thermo_off = true;
                        self.not_written("thermo", &format!("thermo keyword '{k}': {m}"));
                        return Ok(());
                    }
                },
            };
            if thermo_int(k) {
                let _ = write!(line, "{} ", c_format("%8d", v));
            } else {
                let _ = write!(line, "{} ", c_format("%14.8g", v));
            }
        }
        // LIGGGHTS ends the line with a space too.
        line.push('\n');
        self.screen_log(&line)
    }

    /// Output at the setup of a `run`: the thermo header and line, the dumps due.
    pub(super) fn output_setup(&mut self) -> Result<()> {
        self.out.run_clock = Some(std::time::Instant::now());
        self.ave_times_due()?;
        self.dumps_due(true)?;
        self.thermo_line(true)?;
        self.thermo_line(false)?;
        self.out.last_thermo = Some(self.lig_step);
        Ok(())
    }

    /// Output at the end of a step: fix print, dumps, thermo.
    pub(super) fn output_step(&mut self) -> Result<()> {
        let step = self.lig_step;
        self.check_timesteps_due()?;
        self.ave_times_due()?;
        if !self.out.prints.is_empty() {
            let mut prints = std::mem::take(&mut self.out.prints);
            let r = self.prints_due(&mut prints, step);
            self.out.prints = prints;
            r?;
        }
        if !self.out.dumps.is_empty() {
            self.dumps_due(false)?;
        }
        let every = self.out.thermo_every;
        let due = (every > 0 && step.is_multiple_of(every)) || step == self.run_end;
        if due && self.out.last_thermo != Some(step) {
            self.thermo_line(false)?;
            self.out.last_thermo = Some(step);
        }
        Ok(())
    }

    fn prints_due(&mut self, prints: &mut [Print], step: u64) -> Result<()> {
        for pr in prints.iter_mut() {
            if !pr.live || !step.is_multiple_of(pr.every) {
                continue;
            }
            let text = match self.substitute(&pr.text) {
                Ok(t) => t,
                Err(e) => {
                    let m = e.to_string();
                    if m.contains("not supported") || m.contains("cannot be evaluated") {
                        pr.live = false;
                        let tag = format!("fix print {}", pr.id);
                        if !self.out.said.contains(&tag) {
                            self.out.said.push(tag);
                            let why = m.rsplit_once(": ").map(|x| x.1).unwrap_or(&m).to_string();
                            let why = m.split_once(": ").map(|x| x.1.to_string()).unwrap_or(why);
                            self.not_written.push(format!(
                                "{}: fix {} print: not written from step {step} on ({why})",
                                pr.at, pr.id
                            ));
                        }
                        continue;
                    }
                    return Err(e);
                }
            };
            if pr.screen {
                self.screen_log(&format!("{text}\n"))?;
            }
            if let Some(f) = &mut pr.file {
                let Some(dir) = self.files.workdir.clone() else {
                    let tag = format!("fix print {}", pr.id);
                    self.not_written(&tag, NO_DIR);
                    continue;
                };
                f.write(
                    &dir,
                    self.files.previous_outputs.as_deref(),
                    &format!("{text}\n"),
                )?;
            }
        }
        Ok(())
    }

    fn dumps_due(&mut self, setup: bool) -> Result<()> {
        let step = self.lig_step;
        let mut dumps = std::mem::take(&mut self.out.dumps);
        let mut r = Ok(());
        for d in dumps.iter_mut() {
            let due = (d.every > 0 && step.is_multiple_of(d.every) && d.last != Some(step))
                || (setup && d.last.is_none() && d.first);
            if due {
                r = self.write_dump(d);
                if r.is_err() {
                    break;
                }
            }
        }
        self.out.dumps = dumps;
        r
    }

    /// The `Loop time` line at the end of a run, and the files flushed.
    pub(super) fn output_run_end(&mut self, steps: u64, seconds: f64) -> Result<()> {
        let atoms = self.particles().len();
        self.screen_log(&format!(
            "Loop time of {} on 1 procs for {steps} steps with {atoms} atoms\n\n",
            c_format("%g", seconds)
        ))?;
        self.flush_outputs()
    }

    /// Flushes every open output file.
    pub(super) fn flush_outputs(&mut self) -> Result<()> {
        let Some(dir) = self.files.workdir.clone() else {
            return Ok(());
        };
        if let Some(f) = &mut self.out.log {
            f.flush(&dir)?;
        }
        for p in &mut self.out.prints {
            if let Some(f) = &mut p.file {
                f.flush(&dir)?;
            }
        }
        for d in &mut self.out.dumps {
            if let Some(f) = &mut d.out {
                f.flush(&dir)?;
            }
        }
        self.flush_ave_times(&dir)
    }
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "thermo" | "thermo_style" | "thermo_modify" => |it, w| it.cmd_thermo(w),
        "dump" | "dump_modify" | "undump" | "write_dump" => |it, w| it.cmd_dump(w),
        "compute" => |it, w| it.cmd_compute(w),
        "uncompute" => |it, w| {
            let id = it.arg(w, 1, "compute id")?.to_string();
            if it.out.computes.remove(&id).is_none() {
                return Err(it.err(format!("unknown compute '{id}'")));
            }
            Ok(())
        },
        "compute_modify" => |_, _| Ok(()),
        "print" | "log" => |it, w| it.cmd_print_log(w),
        // Settings of parallel runs and of echoing, which change no result and no file.
        "echo" | "communicate" | "comm_modify" | "atom_modify" | "hard_particles" | "newton"
        | "processors" => |_, _| Ok(()),
        _ => return None,
    };
    Some(run(it, w))
}
