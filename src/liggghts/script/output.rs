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

use super::*;
pub(super) use crate::liggghts::printf::c_format;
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

/// Per-atom values a dump, `compute reduce` or `x[i]` can read.
pub(super) fn atom_field(
    p: &Particles,
    types: &[u32],
    density: &[f64],
    name: &str,
    i: usize,
) -> Option<f64> {
    Some(match name {
        "id" => (i + 1) as f64,
        "type" => types.get(i).copied().unwrap_or(1) as f64,
        "x" | "xu" => p.pos[i].x,
        "y" | "yu" => p.pos[i].y,
        "z" | "zu" => p.pos[i].z,
        "vx" => p.vel[i].x,
        "vy" => p.vel[i].y,
        "vz" => p.vel[i].z,
        "fx" => p.force[i].x,
        "fy" => p.force[i].y,
        "fz" => p.force[i].z,
        "omegax" => p.omega[i].x,
        "omegay" => p.omega[i].y,
        "omegaz" => p.omega[i].z,
        "tqx" => p.torque[i].x,
        "tqy" => p.torque[i].y,
        "tqz" => p.torque[i].z,
        "radius" => p.radius[i],
        "diameter" => 2.0 * p.radius[i],
        "mass" => p.mass[i],
        "density" => density.get(i).copied().unwrap_or(1.0),
        _ => return None,
    })
}

/// Integer-valued columns of a dump custom (`%d`).
fn int_field(name: &str) -> bool {
    matches!(name, "id" | "type")
}

/// The columns of `compute pair/gran/local KEYWORDS`, in LIGGGHTS's order whatever the order
/// of the keywords; a keyword this interpreter does not evaluate makes it unsupported.
fn pair_gran_local_columns(keys: &[String]) -> Compute {
    let groups: [(&str, &[&str]); 8] = [
        ("pos", &["x0", "x1", "x2", "x_j0", "x_j1", "x_j2"]),
        ("vel", &["v0", "v1", "v2", "v_j0", "v_j1", "v_j2"]),
        ("id", &["id0", "id_j0", "periodic0"]),
        ("force", &["f0", "f1", "f2"]),
        ("force_normal", &["fn0", "fn1", "fn2"]),
        ("force_tangential", &["ft0", "ft1", "ft2"]),
        ("contactArea", &["area0"]),
        ("delta", &["delta0"]),
    ];
    if keys.is_empty() {
        return Compute::Unsupported("pair/gran/local without keywords".into());
    }
    if let Some(k) = keys
        .iter()
        .find(|k| !groups.iter().any(|g| g.0 == k.as_str()) && *k != "contactPoint")
    {
        return Compute::Unsupported(format!(
            "pair/gran/local keyword '{k}' (pos, vel, id, force, force_normal, \
             force_tangential, contactArea, delta, contactPoint are evaluated)"
        ));
    }
    let mut cols: Vec<String> = Vec::new();
    for (key, names) in groups {
        if keys.iter().any(|k| k == key) {
            cols.extend(names.iter().map(|s| s.to_string()));
        }
    }
    if keys.iter().any(|k| k == "contactPoint") {
        cols.extend(["cp0", "cp1", "cp2"].map(String::from));
    }
    Compute::PairGranLocal(cols)
}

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

    /// The value of a `c_ID` or `c_ID[k]` reference (k from 1).
    pub(super) fn compute_value(
        &self,
        id: &str,
        k: Option<usize>,
    ) -> std::result::Result<f64, String> {
        let c = self
            .out
            .computes
            .get(id)
            .ok_or_else(|| format!("unknown compute '{id}'"))?;
        let p = self.particles();
        match (c, k) {
            (Compute::Ke(g), None) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                Ok(m.iter()
                    .map(|&i| 0.5 * p.mass[i] * p.vel[i].norm_squared())
                    .sum())
            }
            (Compute::Erotate(g), None) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                Ok(m.iter()
                    .map(|&i| {
                        0.2 * p.mass[i] * p.radius[i] * p.radius[i] * p.omega[i].norm_squared()
                    })
                    .sum())
            }
            (Compute::Com(g), Some(k @ 1..=3)) => {
                let m = self.members(g).map_err(|e| e.to_string())?;
                let mass: f64 = m.iter().map(|&i| p.mass[i]).sum();
                if mass == 0.0 {
                    return Ok(0.0);
                }
                Ok(m.iter().map(|&i| p.mass[i] * p.pos[i][k - 1]).sum::<f64>() / mass)
            }
            (
                Compute::Reduce {
                    group,
                    mode,
                    inputs,
                },
                k,
            ) => {
                let idx = match (k, inputs.len()) {
                    (None, 1) => 0,
                    (Some(k), n) if k >= 1 && k <= n => k - 1,
                    _ => return Err(format!("c_{id}: reduce has {} values", inputs.len())),
                };
                let vals = self.reduce_inputs(group, &inputs[idx])?;
                // An empty set: LAMMPS's start values (0, and +-1e20 for min and max).
                Ok(match mode.as_str() {
                    "sum" => vals.iter().fold(0.0, |a, v| a + v),
                    "min" => vals.iter().copied().fold(1e20, f64::min),
                    "max" => vals.iter().copied().fold(-1e20, f64::max),
                    _ => {
                        if vals.is_empty() {
                            0.0
                        } else {
                            vals.iter().sum::<f64>() / vals.len() as f64
                        }
                    }
                })
            }
            (Compute::Unsupported(why), _) => {
                Err(format!("compute '{id}' is not supported: {why}"))
            }
            _ => Err(format!(
                "c_{id}{}: no such value",
                k.map(|k| format!("[{k}]")).unwrap_or_default()
            )),
        }
    }

    /// The values one input of `compute reduce` reads.
    fn reduce_inputs(&self, group: &str, input: &str) -> std::result::Result<Vec<f64>, String> {
        if let Some(rest) = input.strip_prefix("c_") {
            let (cid, col) = match rest.split_once('[') {
                Some((c, k)) => (c, k.trim_end_matches(']').parse::<usize>().ok()),
                None => (rest, None),
            };
            return match self.out.computes.get(cid) {
                Some(Compute::BondLocal(fields) | Compute::PairGranLocal(fields)) => {
                    let c = match col {
                        Some(k) if k >= 1 && k <= fields.len() => k - 1,
                        None if fields.len() == 1 => 0,
                        _ => return Err(format!("'{input}': no such column")),
                    };
                    let rows = self.local_rows(cid).unwrap_or_default();
                    Ok(rows.into_iter().map(|r| r[c]).collect())
                }
                Some(Compute::PropertyAtom(g, fields)) => {
                    let f = match col {
                        Some(k) if k >= 1 && k <= fields.len() => &fields[k - 1],
                        None if fields.len() == 1 => &fields[0],
                        _ => return Err(format!("'{input}': no such column")),
                    };
                    let (mg, mr) = (
                        self.members(g).map_err(|e| e.to_string())?,
                        self.members(group).map_err(|e| e.to_string())?,
                    );
                    let p = self.particles();
                    Ok(mr
                        .iter()
                        .filter(|i| mg.contains(i))
                        .filter_map(|&i| atom_field(p, &self.types, &self.density, f, i))
                        .collect())
                }
                Some(Compute::Unsupported(why)) => {
                    Err(format!("compute '{cid}' is not supported: {why}"))
                }
                _ => Err(format!(
                    "'{input}': compute reduce reads per-atom or local computes"
                )),
            };
        }
        let m = self.members(group).map_err(|e| e.to_string())?;
        if let Some(name) = input.strip_prefix("v_") {
            return self.atom_var_values(name, &m);
        }
        let p = self.particles();
        m.iter()
            .map(|&i| {
                atom_field(p, &self.types, &self.density, input, i)
                    .ok_or_else(|| format!("compute reduce input '{input}' is not supported"))
            })
            .collect()
    }

    /// The rows of local compute `cid` (bond or contact rows), `None` if it is not one.
    fn local_rows(&self, cid: &str) -> Option<Vec<Vec<f64>>> {
        match self.out.computes.get(cid)? {
            Compute::BondLocal(f) => Some(self.bond_rows(f)),
            Compute::PairGranLocal(f) => Some(self.contact_rows(f)),
            _ => None,
        }
    }

    /// One row per sphere-sphere contact now, of the columns `cols` of a pair/gran/local.
    fn contact_rows(&self, cols: &[String]) -> Vec<Vec<f64>> {
        let Some(sim) = &self.sim else {
            return Vec::new();
        };
        let p = &sim.particles;
        sim.contacts_now()
            .iter()
            .map(|c| {
                let (i, j) = (c.i, c.j);
                let f = c.force_normal_n + c.force_tangential_n;
                let (ri, rj) = (p.radius[i], p.radius[j]);
                let r = (p.pos[i] - p.pos[j]).norm();
                let cp = (p.pos[i] * rj + p.pos[j] * ri) / (ri + rj);
                cols.iter()
                    .map(|col| {
                        let (name, k) = col.split_at(col.len() - 1);
                        let k = k.parse::<usize>().unwrap_or(0);
                        match name {
                            "x" => p.pos[i][k],
                            "x_j" => p.pos[j][k],
                            "v" => p.vel[i][k],
                            "v_j" => p.vel[j][k],
                            "id" => (i + 1) as f64,
                            "id_j" => (j + 1) as f64,
                            "periodic" => 0.0,
                            "f" => f[k],
                            "fn" => c.force_normal_n[k],
                            "ft" => c.force_tangential_n[k],
                            "area" => {
                                let q =
                                    (r - ri - rj) * (r + ri - rj) * (r - ri + rj) * (r + ri + rj);
                                -std::f64::consts::PI / 4.0 * q / (r * r)
                            }
                            "delta" => c.delta_m,
                            _ => cp[k],
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// The rows of the bond fields `fields`, one per bond LIGGGHTS still lists (intact, or
    /// broken: `bbondbroken` is 1 for those). As in LIGGGHTS, a field list without batom1,
    /// batom2 or btype lists no bond.
    fn bond_rows(&self, fields: &[String]) -> Vec<Vec<f64>> {
        let Some(sim) = &self.sim else {
            return Vec::new();
        };
        if !fields
            .iter()
            .any(|f| matches!(f.as_str(), "batom1" | "batom2" | "btype"))
        {
            return Vec::new();
        }
        let b = &sim.bonds;
        let p = &sim.particles;
        let loads = fields
            .iter()
            .any(|f| f.starts_with("bforce") || f.starts_with("btorque"));
        (0..b.len())
            .map(|k| {
                let (i, j) = (b.i[k] as usize, b.j[k] as usize);
                let (force, moment) = match (&self.bond_law, loads && b.intact[k]) {
                    (Some(law), true) => law.elastic_load(
                        p.pos[i] - p.pos[j],
                        p.radius[i],
                        p.radius[j],
                        b.l0[k],
                        &b.state(k),
                    ),
                    _ => (V3::zeros(), V3::zeros()),
                };
                fields
                    .iter()
                    .map(|f| match f.as_str() {
                        "batom1" => (b.i[k] + 1) as f64,
                        "batom2" => (b.j[k] + 1) as f64,
                        "btype" => 1.0,
                        "beqdist" => b.l0[k],
                        "batom1x" => p.pos[i].x,
                        "batom1y" => p.pos[i].y,
                        "batom1z" => p.pos[i].z,
                        "batom2x" => p.pos[j].x,
                        "batom2y" => p.pos[j].y,
                        "batom2z" => p.pos[j].z,
                        "bforceX" => force.x,
                        "bforceY" => force.y,
                        "bforceZ" => force.z,
                        "btorqueX" => moment.x,
                        "btorqueY" => moment.y,
                        "btorqueZ" => moment.z,
                        _ => {
                            if b.intact[k] {
                                0.0
                            } else {
                                1.0
                            }
                        }
                    })
                    .collect()
            })
            .collect()
    }

    /// `compute`.
    pub(super) fn cmd_compute(&mut self, w: &[String]) -> Result<()> {
        if w.len() < 4 {
            return Err(self.err("compute needs ID GROUP STYLE"));
        }
        let (id, group, style) = (w[1].clone(), w[2].clone(), w[3].as_str());
        if group != "all" {
            self.members(&group)?;
        }
        let c = match style {
            "property/local" => {
                let fields: Vec<String> = w[4..].to_vec();
                if fields.is_empty() {
                    return Err(self.err("compute property/local needs fields"));
                }
                let known = [
                    "batom1",
                    "batom2",
                    "btype",
                    "beqdist",
                    "bbondbroken",
                    "batom1x",
                    "batom1y",
                    "batom1z",
                    "batom2x",
                    "batom2y",
                    "batom2z",
                    "bforceX",
                    "bforceY",
                    "bforceZ",
                    "btorqueX",
                    "btorqueY",
                    "btorqueZ",
                ];
                match fields.iter().find(|f| !known.contains(&f.as_str())) {
                    None => Compute::BondLocal(fields),
                    Some(f) => Compute::Unsupported(format!(
                        "property/local field '{f}' (only {})",
                        known.join(", ")
                    )),
                }
            }
            "pair/gran/local" => {
                if self.sim.is_some() {
                    return Err(self.err(
                        "compute pair/gran/local must be defined before the first run (LIGGGHTS \
                         refuses it after)",
                    ));
                }
                pair_gran_local_columns(&w[4..])
            }
            "reduce" => {
                let mode = self.arg(w, 4, "reduce mode")?.to_string();
                if !matches!(mode.as_str(), "sum" | "min" | "max" | "ave") {
                    return Err(self.err(format!("unknown reduce mode '{mode}'")));
                }
                if w.len() < 6 {
                    return Err(self.err("compute reduce needs inputs"));
                }
                Compute::Reduce {
                    group,
                    mode,
                    inputs: w[5..].to_vec(),
                }
            }
            "property/atom" => {
                let fields: Vec<String> = w[4..].to_vec();
                let mut q = Particles::default();
                q.push(V3::zeros(), 1.0, 1.0);
                match fields
                    .iter()
                    .find(|f| atom_field(&q, &[1], &[1.0], f, 0).is_none())
                {
                    _ if fields.is_empty() => {
                        return Err(self.err("compute property/atom needs fields"))
                    }
                    None => Compute::PropertyAtom(group, fields),
                    Some(f) => Compute::Unsupported(format!("property/atom field '{f}'")),
                }
            }
            "ke" => Compute::Ke(group),
            "erotate/sphere" => Compute::Erotate(group),
            "com" => Compute::Com(group),
            other => Compute::Unsupported(format!("style '{other}'")),
        };
        self.out.computes.insert(id, c);
        Ok(())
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

    /// `dump`, `dump_modify`, `undump`, `write_dump`.
    pub(super) fn cmd_dump(&mut self, w: &[String]) -> Result<()> {
        match w[0].as_str() {
            "dump" => {
                if w.len() < 6 {
                    return Err(self.err("dump needs ID GROUP STYLE N FILE ..."));
                }
                let id = w[1].clone();
                if self.out.dumps.iter().any(|d| d.id == id) {
                    return Err(self.err(format!("dump '{id}' already exists: undump it first")));
                }
                self.members(&w[2])?;
                let style = match w[3].as_str() {
                    "custom" => DumpStyle::Custom,
                    "local" => DumpStyle::Local,
                    "mesh/stl" => DumpStyle::MeshStl,
                    other => {
                        self.not_written(
                            &format!("dump {id}"),
                            &format!(
                                "dump style '{other}': only custom, local and mesh/stl are written"
                            ),
                        );
                        return Ok(());
                    }
                };
                let every = self.int(&w[4])?;
                let fields = w[6..].to_vec();
                if style == DumpStyle::MeshStl {
                    if !w[5].contains('*') {
                        return Err(self.err(
                            "dump mesh/stl writes one file per step: its file name needs a '*'",
                        ));
                    }
                    if let Some(m) = fields.iter().find(|m| !self.meshes.contains_key(*m)) {
                        return Err(self.err(format!(
                            "dump mesh/stl: '{m}' is not a mesh (fix mesh/surface)"
                        )));
                    }
                } else if fields.is_empty() {
                    return Err(self.err("dump without fields"));
                }
                if let Some(why) = self.dump_unsupported(style, &fields) {
                    self.not_written(&format!("dump {id}"), &why);
                    return Ok(());
                }
                let file = w[5].clone();
                let out = (!file.contains('*')).then(|| OutFile::new(&file));
                self.out.dumps.push(Dump {
                    id,
                    group: w[2].clone(),
                    style,
                    every,
                    file,
                    fields,
                    format: None,
                    out,
                    last: None,
                    first: false,
                });
                Ok(())
            }
            "dump_modify" => {
                let id = self.arg(w, 1, "dump id")?.to_string();
                let Some(k) = self.out.dumps.iter().position(|d| d.id == id) else {
                    if self.out.said.contains(&format!("dump {id}")) {
                        return Ok(());
                    }
                    return Err(self.err(format!("unknown dump '{id}'")));
                };
                let mut j = 2;
                while j < w.len() {
                    let v = self
                        .arg(w, j + 1, &format!("value of '{}'", w[j]))?
                        .to_string();
                    match w[j].as_str() {
                        "format" => {
                            let f: Vec<String> = v.split_whitespace().map(str::to_string).collect();
                            if f.len() != self.out.dumps[k].fields.len() {
                                return Err(self.err(format!(
                                    "dump_modify format has {} conversions for {} columns",
                                    f.len(),
                                    self.out.dumps[k].fields.len()
                                )));
                            }
                            self.out.dumps[k].format = Some(f);
                        }
                        // Atoms are written in id order anyway.
                        "sort" if v == "id" || v == "off" => {}
                        "first" => self.out.dumps[k].first = v == "yes",
                        "flush" => {}
                        other => self.not_written(
                            &format!("dump_modify {id} {other}"),
                            &format!("dump_modify '{other}' is not taken; the dump is written without it"),
                        ),
                    }
                    j += 2;
                }
                Ok(())
            }
            "undump" => {
                let id = self.arg(w, 1, "dump id")?.to_string();
                match self.out.dumps.iter().position(|d| d.id == id) {
                    Some(k) => {
                        let mut d = self.out.dumps.remove(k);
                        if let Some(f) = &mut d.out {
                            if let Some(dir) = &self.files.workdir {
                                f.flush(dir)?;
                            }
                        }
                        Ok(())
                    }
                    None if self.out.said.contains(&format!("dump {id}")) => Ok(()),
                    None => Err(self.err(format!("unknown dump '{id}'"))),
                }
            }
            _ => {
                // write_dump G custom FILE fields... [modify ...]
                if w.len() < 5 {
                    return Err(self.err("write_dump needs GROUP STYLE FILE fields"));
                }
                self.members(&w[1])?;
                let end = w.iter().position(|s| s == "modify").unwrap_or(w.len());
                let fields = w[4..end].to_vec();
                let style = match w[2].as_str() {
                    "custom" => DumpStyle::Custom,
                    "local" => DumpStyle::Local,
                    other => {
                        self.not_written(
                            &format!("write_dump {}", self.line),
                            &format!("dump style '{other}': only custom and local are written"),
                        );
                        return Ok(());
                    }
                };
                if let Some(why) = self.dump_unsupported(style, &fields) {
                    self.not_written(&format!("write_dump {}", self.line), &why);
                    return Ok(());
                }
                let mut format = None;
                let mut j = end + 1;
                while j < w.len() {
                    match w[j].as_str() {
                        "sort" => j += 2,
                        "format" => {
                            let f: Vec<String> = self
                                .arg(w, j + 1, "format")?
                                .split_whitespace()
                                .map(str::to_string)
                                .collect();
                            format = Some(f);
                            j += 2;
                        }
                        other => {
                            return Err(
                                self.err(format!("write_dump modify '{other}' is not supported"))
                            )
                        }
                    }
                }
                let mut d = Dump {
                    id: String::new(),
                    group: w[1].clone(),
                    style,
                    every: 0,
                    file: w[3].clone(),
                    fields,
                    format,
                    out: None,
                    last: None,
                    first: false,
                };
                if self.replay_to.is_none() {
                    self.write_dump(&mut d)?;
                }
                Ok(())
            }
        }
    }

    /// Why a dump's fields cannot be written, if they cannot.
    fn dump_unsupported(&self, style: DumpStyle, fields: &[String]) -> Option<String> {
        match style {
            DumpStyle::MeshStl => None,
            DumpStyle::Custom => {
                let p = Particles::default();
                let mut q = p.clone();
                q.push(V3::zeros(), 1.0, 1.0);
                fields
                    .iter()
                    .find(|f| {
                        atom_field(&q, &[1], &[1.0], f, 0).is_none()
                            && !f.strip_prefix("v_").is_some_and(|v| self.is_atom_var(v))
                    })
                    .map(|f| format!("dump custom field '{f}' is not supported"))
            }
            DumpStyle::Local => {
                let mut cid = None;
                for f in fields {
                    let Some(rest) = f.strip_prefix("c_") else {
                        return Some(format!(
                            "dump local field '{f}': only c_ID[k] of a property/local compute"
                        ));
                    };
                    let c = rest.split('[').next().unwrap_or(rest);
                    if cid.is_some_and(|x| x != c) {
                        return Some("dump local of two computes".into());
                    }
                    cid = Some(c);
                    match self.out.computes.get(c) {
                        Some(Compute::BondLocal(_) | Compute::PairGranLocal(_)) => {}
                        Some(Compute::Unsupported(why)) => {
                            return Some(format!("compute '{c}' is not supported: {why}"))
                        }
                        _ => return Some(format!("'{f}' is not a property/local compute")),
                    }
                }
                None
            }
        }
    }

    /// The ASCII STL of the meshes `names` (all when empty) where they are now, as LIGGGHTS's
    /// `dump mesh/stl` writes it.
    fn mesh_stl(&self, names: &[String]) -> String {
        let mut t = String::from("solid LIGGGHTS_STL_EXPORT\n");
        let g = |v: f64| c_format("%g", v);
        for m in &self.mesh_order {
            if !names.is_empty() && !names.contains(m) {
                continue;
            }
            let Some(mesh) = self.meshes.get(m) else {
                continue;
            };
            // A mesh moves rigidly: every wall of it has its displacement and its turn.
            let wall = self.sim.as_ref().and_then(|s| {
                let k = self
                    .wall_meta
                    .iter()
                    .position(|w| w.mesh.as_deref() == Some(m.as_str()))?;
                s.walls.get(k)
            });
            let shift = wall.map_or_else(V3::zeros, |w| w.displacement);
            let turn = wall.and_then(|w| w.spin).map(|s| {
                let axis = nalgebra::Unit::new_normalize(s.axis);
                (
                    s.origin,
                    nalgebra::Rotation3::from_axis_angle(&axis, s.turned_rad),
                )
            });
            for tri in &mesh.triangles {
                let v: Vec<V3> = tri
                    .iter()
                    .map(|x| match &turn {
                        Some((o, r)) => o + r * (x - o),
                        None => x + shift,
                    })
                    .collect();
                let n = (v[1] - v[0]).cross(&(v[2] - v[0]));
                let n = if n.norm() > 0.0 { n / n.norm() } else { n };
                let _ = writeln!(t, "  facet normal {} {} {}", g(n.x), g(n.y), g(n.z));
                t.push_str("    outer loop\n");
                for x in &v {
                    let _ = writeln!(t, "      vertex {} {} {}", g(x.x), g(x.y), g(x.z));
                }
                t.push_str("    endloop\n  endfacet\n");
            }
        }
        t.push_str("endsolid LIGGGHTS_STL_EXPORT\n");
        t
    }

    /// Writes one snapshot of dump `d` at the current step.
    fn write_dump(&mut self, d: &mut Dump) -> Result<()> {
        let step = self.lig_step;
        if d.style == DumpStyle::MeshStl {
            let Some(dir) = self.files.workdir.clone() else {
                self.not_written(&format!("dump {}", d.file), NO_DIR);
                return Ok(());
            };
            let path = dir.join(d.file.replace('*', &step.to_string()));
            std::fs::write(&path, self.mesh_stl(&d.fields)).map_err(|e| Error::io(&path, e))?;
            d.last = Some(step);
            return Ok(());
        }
        let (lo, hi) = self.box_lohi.unwrap_or(([0.0; 3], [0.0; 3]));
        let mut t = String::new();
        let _ = writeln!(t, "ITEM: TIMESTEP\n{step}");
        let rows: Vec<Vec<f64>>;
        let ints: Vec<bool>;
        match d.style {
            DumpStyle::Custom => {
                let m = self.members(&d.group)?;
                let p = self.particles();
                // Atom-style variables, one column each.
                let mut var_cols = Vec::new();
                for f in &d.fields {
                    if let Some(v) = f.strip_prefix("v_") {
                        let vals = self.atom_var_values(v, &m).map_err(|e| self.err(e))?;
                        var_cols.push(vals);
                    }
                }
                rows = m
                    .iter()
                    .enumerate()
                    .map(|(r, &i)| {
                        let mut vc = var_cols.iter();
                        d.fields
                            .iter()
                            .map(|f| match atom_field(p, &self.types, &self.density, f, i) {
                                Some(v) => v,
                                None => vc.next().map_or(0.0, |c| c[r]),
                            })
                            .collect()
                    })
                    .collect();
                ints = d.fields.iter().map(|f| int_field(f)).collect();
                let _ = writeln!(t, "ITEM: NUMBER OF ATOMS\n{}", rows.len());
            }
            DumpStyle::Local | DumpStyle::MeshStl => {
                let cid = d.fields[0][2..]
                    .split('[')
                    .next()
                    .unwrap_or_default()
                    .to_string();
                let cf = match self.out.computes.get(&cid) {
                    Some(Compute::BondLocal(cf) | Compute::PairGranLocal(cf)) => cf.clone(),
                    _ => return Err(self.err(format!("dump {}: compute '{cid}' is gone", d.id))),
                };
                let cols: Vec<String> = d
                    .fields
                    .iter()
                    .map(|f| {
                        let k = f
                            .split_once('[')
                            .and_then(|(_, k)| k.trim_end_matches(']').parse::<usize>().ok())
                            .unwrap_or(1);
                        cf.get(k.wrapping_sub(1)).cloned().unwrap_or_default()
                    })
                    .collect();
                let picks: Vec<usize> = d
                    .fields
                    .iter()
                    .map(|f| {
                        f.split_once('[')
                            .and_then(|(_, k)| k.trim_end_matches(']').parse::<usize>().ok())
                            .unwrap_or(1)
                            .saturating_sub(1)
                            .min(cf.len().saturating_sub(1))
                    })
                    .collect();
                rows = self
                    .local_rows(&cid)
                    .unwrap_or_default()
                    .into_iter()
                    .map(|r| picks.iter().map(|&k| r[k]).collect())
                    .collect();
                ints = vec![false; cols.len()];
                let _ = writeln!(t, "ITEM: NUMBER OF ENTRIES\n{}", rows.len());
            }
        }
        let _ = writeln!(t, "ITEM: BOX BOUNDS ff ff ff");
        for a in 0..3 {
            let _ = writeln!(t, "{} {}", c_format("%g", lo[a]), c_format("%g", hi[a]));
        }
        let head = if d.style == DumpStyle::Custom {
            "ATOMS"
        } else {
            "ENTRIES"
        };
        // LIGGGHTS ends the column list with a space.
        let _ = writeln!(t, "ITEM: {head} {} ", d.fields.join(" "));
        for r in &rows {
            for (c, v) in r.iter().enumerate() {
                let spec = match &d.format {
                    Some(f) => f[c].as_str(),
                    None if ints[c] => "%d",
                    None => "%g",
                };
                t.push_str(&c_format(spec, *v));
                t.push(' ');
            }
            t.push('\n');
        }
        let Some(dir) = self.files.workdir.clone() else {
            let tag = format!("dump {}", d.file);
            self.not_written(&tag, NO_DIR);
            return Ok(());
        };
        let prev = self.files.previous_outputs.clone();
        match &mut d.out {
            Some(f) => f.write(&dir, prev.as_deref(), &t)?,
            None => {
                let name = d.file.replace('*', &step.to_string());
                let path = dir.join(&name);
                std::fs::write(&path, t).map_err(|e| Error::io(&path, e))?;
            }
        }
        d.last = Some(step);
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
