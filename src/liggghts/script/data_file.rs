//! Data files: `read_data FILE` and `write_data FILE` in LIGGGHTS's text format (the
//! restarts that need no binary file), and `write_restart`, whose binary format is LIGGGHTS's
//! own and is not written (said once).
//!
//! Atoms lines: `id type diameter density x y z [ix iy iz]` for `atom_style granular`, `id
//! type x y z diameter density molecule [ix iy iz]` for `hybrid granular bond/gran` (which
//! LIGGGHTS's `write_data` writes without the molecule); `Velocities`: `id
//! vx vy vz omegax omegay omegaz`; `Bonds`: `id type atom1 atom2`. As in LIGGGHTS, a bond read
//! from a file starts unloaded: its rest length is the distance at the first force
//! computation and its history is zero (LIGGGHTS does not write bond histories). Like
//! LIGGGHTS, `read_data` refuses the `Masses` line `1 0` that `write_data` writes for the hybrid
//! style, and an empty `Bond Coeffs` section (both are deleted before a file is read back). The hybrid
//! style's velocities are written with `%g`, as LIGGGHTS writes them.

use super::*;
use std::fmt::Write as _;

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "read_data" => |it, w| it.cmd_read_data(w),
        "write_data" => |it, w| it.cmd_write_data(w),
        "write_restart" => |it, w| {
            let f = it.arg(w, 1, "file name")?.to_string();
            it.not_written(
                &format!("write_restart {f}"),
                "LIGGGHTS's binary restart format; write_data writes a restart that read_data \
                 reads in both programs",
            );
            Ok(())
        },
        _ => return None,
    };
    Some(run(it, w))
}

/// What a data file holds, read before anything is changed.
#[derive(Default)]
struct DataFile {
    atoms: usize,
    atom_types: u32,
    bonds: usize,
    lo: [f64; 3],
    hi: [f64; 3],
    /// Per atom (by id - 1): type, diameter, density, position.
    rows: Vec<Option<(u32, f64, f64, V3)>>,
    vel: Vec<Option<(V3, V3)>>,
    bond_pairs: Vec<(usize, usize)>,
}

impl Interp<'_> {
    fn cmd_read_data(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "file name")?.to_string();
        if w.len() > 2 {
            return Err(self.err(format!(
                "read_data keyword '{}' is not supported (only read_data FILE)",
                w[2]
            )));
        }
        if self.box_lohi.is_some() || self.sim.is_some() {
            return Err(self.err("read_data after the box is defined (create_box or read_data)"));
        }
        let path = self.root.join(&name);
        let text = std::fs::read_to_string(&path)
            .map_err(|e| self.err(format!("read_data {}: {e}", path.display())))?;
        self.note_input(&name, text.as_bytes());
        let d = self
            .parse_data(&text)
            .map_err(|(line, m)| self.err(format!("{}:{line}: {m}", path.display())))?;
        self.ntypes = Some(d.atom_types);
        self.box_lohi = Some((d.lo, d.hi));
        for (k, r) in d.rows.iter().enumerate() {
            let (ty, diam, rho, x) = r.expect("checked: every id once");
            self.pending.push(x, 0.5 * diam, rho);
            if let Some((v, om)) = d.vel[k] {
                let i = self.pending.len() - 1;
                self.pending.vel[i] = v;
                self.pending.omega[i] = om;
            }
            self.density.push(rho);
            self.types.push(ty);
        }
        self.data_bonds = d.bond_pairs;
        Ok(())
    }

    /// Reads a data file; errors are (line, message).
    fn parse_data(&self, text: &str) -> std::result::Result<DataFile, (usize, String)> {
        let mut d = DataFile::default();
        let mut box_seen = [false; 3];
        let lines: Vec<&str> = text.lines().collect();
        let mut k = 1; // the first line is the title
        let num = |s: &str, line: usize, what: &str| -> std::result::Result<f64, (usize, String)> {
            s.parse::<f64>()
                .ok()
                .filter(|v| v.is_finite())
                .ok_or_else(|| (line, format!("{what} '{s}' is not a number")))
        };
        let count =
            |s: &str, line: usize, what: &str| -> std::result::Result<usize, (usize, String)> {
                s.parse::<usize>()
                    .map_err(|_| (line, format!("{what} '{s}' is not a count")))
            };
        // Header.
        while k < lines.len() {
            let l = strip_comment(lines[k]).trim();
            let w: Vec<&str> = l.split_whitespace().collect();
            let line = k + 1;
            if w.is_empty() {
                k += 1;
                continue;
            }
            match w.as_slice() {
                [n, "atoms"] => d.atoms = count(n, line, "atoms")?,
                [n, "atom", "types"] => d.atom_types = count(n, line, "atom types")? as u32,
                [n, "bonds"] => d.bonds = count(n, line, "bonds")?,
                [_, "bond", "types"] | [_, "extra", "bond", "per", "atom"] => {}
                [lo, hi, a @ ("xlo" | "ylo" | "zlo"), _] => {
                    let ax = match *a {
                        "xlo" => 0,
                        "ylo" => 1,
                        _ => 2,
                    };
                    d.lo[ax] = num(lo, line, "box bound")?;
                    d.hi[ax] = num(hi, line, "box bound")?;
                    if d.hi[ax] <= d.lo[ax] {
                        return Err((line, format!("box {a}: {lo} is not below {hi}")));
                    }
                    box_seen[ax] = true;
                }
                _ => break,
            }
            k += 1;
        }
        if let Some(a) = (0..3).find(|&a| !box_seen[a]) {
            return Err((
                k,
                format!(
                    "the header has no {}lo {}hi line",
                    "xyz".as_bytes()[a] as char,
                    "xyz".as_bytes()[a] as char
                ),
            ));
        }
        if d.atoms == 0 {
            return Err((k, "the header gives no atoms ('N atoms')".into()));
        }
        if d.atom_types == 0 {
            return Err((k, "the header gives no atom types ('N atom types')".into()));
        }
        if d.bonds > 0 && !self.bonded_style {
            return Err((
                k,
                "bonds in a data file need atom_style hybrid granular bond/gran".into(),
            ));
        }
        d.rows = vec![None; d.atoms];
        d.vel = vec![None; d.atoms];
        let id_of = |s: &str,
                     line: usize,
                     n: usize|
         -> std::result::Result<usize, (usize, String)> {
            match s.parse::<usize>() {
                Ok(id) if id >= 1 && id <= n => Ok(id - 1),
                _ => Err((
                    line,
                    format!("atom id '{s}' is not in 1..{n} (ids must number the atoms from 1)"),
                )),
            }
        };
        // Sections.
        while k < lines.len() {
            let head = strip_comment(lines[k]).trim().to_string();
            k += 1;
            if head.is_empty() {
                continue;
            }
            let section_line = k;
            let expect =
                match head.as_str() {
                    "Atoms" => d.atoms,
                    "Velocities" => d.atoms,
                    "Bonds" => d.bonds,
                    "Masses" | "Pair Coeffs" => d.atom_types as usize,
                    "Bond Coeffs" => return Err((
                        section_line,
                        "a Bond Coeffs section is not read (LIGGGHTS cannot read the empty one \
                         write_data writes either): delete it and give bond_coeff after read_data"
                            .into(),
                    )),
                    other => {
                        return Err((
                            section_line,
                            format!(
                            "section '{other}' is not supported (Atoms, Velocities, Bonds, Masses)"
                        ),
                        ))
                    }
                };
            // Blank lines, then `expect` lines.
            while k < lines.len() && lines[k].trim().is_empty() {
                k += 1;
            }
            let mut got = 0;
            while k < lines.len()
                && (got < expect || (head == "Bond Coeffs" && !lines[k].trim().is_empty()))
            {
                let line = k + 1;
                let w: Vec<&str> = strip_comment(lines[k]).split_whitespace().collect();
                k += 1;
                if w.is_empty() {
                    return Err((
                        line,
                        format!("{head}: {got} of {expect} lines before a blank line"),
                    ));
                }
                got += 1;
                match head.as_str() {
                    "Atoms" => {
                        // hybrid granular bond/gran: the molecule column of bond/gran follows.
                        let n = if self.bonded_style { 8 } else { 7 };
                        if w.len() != n && w.len() != n + 3 {
                            return Err((
                                line,
                                format!(
                                    "Atoms: {} columns; '{}' takes {n} (or {} with image flags){}",
                                    w.len(),
                                    if self.bonded_style {
                                        "id type x y z diameter density molecule"
                                    } else {
                                        "id type diameter density x y z"
                                    },
                                    n + 3,
                                    if self.bonded_style {
                                        " (LIGGGHTS's write_data leaves the molecule out: add it)"
                                    } else {
                                        ""
                                    }
                                ),
                            ));
                        }
                        let i = id_of(w[0], line, d.atoms)?;
                        if d.rows[i].is_some() {
                            return Err((line, format!("atom id {} twice", w[0])));
                        }
                        let ty = count(w[1], line, "atom type")? as u32;
                        if ty == 0 || ty > d.atom_types {
                            return Err((
                                line,
                                format!("atom type {ty} is not in 1..{}", d.atom_types),
                            ));
                        }
                        let (dc, xc) = if self.bonded_style { (5, 2) } else { (2, 4) };
                        let diam = num(w[dc], line, "diameter")?;
                        let rho = num(w[dc + 1], line, "density")?;
                        if diam <= 0.0 || rho <= 0.0 {
                            return Err((
                                line,
                                format!("diameter {diam} and density {rho} must be positive"),
                            ));
                        }
                        let x = V3::new(
                            num(w[xc], line, "x")?,
                            num(w[xc + 1], line, "y")?,
                            num(w[xc + 2], line, "z")?,
                        );
                        if w.len() == n + 3 && w[n..].iter().any(|s| *s != "0") {
                            return Err((
                                line,
                                "image flags other than 0 (periodic boxes are not supported)"
                                    .into(),
                            ));
                        }
                        d.rows[i] = Some((ty, diam, rho, x));
                    }
                    "Velocities" => {
                        if w.len() != 7 {
                            return Err((line, format!("Velocities: {} columns; id vx vy vz omegax omegay omegaz takes 7", w.len())));
                        }
                        let i = id_of(w[0], line, d.atoms)?;
                        let v: Vec<f64> = (1..7)
                            .map(|c| num(w[c], line, "velocity"))
                            .collect::<std::result::Result<_, _>>()?;
                        d.vel[i] = Some((V3::new(v[0], v[1], v[2]), V3::new(v[3], v[4], v[5])));
                    }
                    "Masses" => {
                        let m = w.get(1).map(|x| num(x, line, "mass")).transpose()?;
                        if w.len() != 2 || m.is_none_or(|m| m <= 0.0) {
                            return Err((
                                line,
                                "Masses: 'type mass' with a positive mass (LIGGGHTS refuses the \
                                 '1 0' that write_data writes for granular atoms; delete the \
                                 Masses section: their mass comes from diameter and density)"
                                    .into(),
                            ));
                        }
                    }
                    "Bonds" => {
                        if w.len() != 4 {
                            return Err((
                                line,
                                format!("Bonds: {} columns; id type atom1 atom2 takes 4", w.len()),
                            ));
                        }
                        let (a, b) = (id_of(w[2], line, d.atoms)?, id_of(w[3], line, d.atoms)?);
                        if a == b {
                            return Err((line, format!("bond of atom {} with itself", w[2])));
                        }
                        d.bond_pairs.push((a.min(b), a.max(b)));
                    }
                    _ => {}
                }
            }
            if got < expect {
                return Err((k, format!("{head}: {got} of {expect} lines")));
            }
        }
        if let Some(i) = d.rows.iter().position(Option::is_none) {
            return Err((lines.len(), format!("atom id {} has no Atoms line", i + 1)));
        }
        Ok(d)
    }

    /// `write_data FILE`.
    fn cmd_write_data(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "file name")?.to_string();
        if w.len() > 2 {
            return Err(self.err(format!("write_data keyword '{}' is not supported", w[2])));
        }
        if self.replay_to.is_some() {
            return Ok(());
        }
        let Some(dir) = self.files.workdir.clone() else {
            self.not_written(&format!("write_data {name}"), output::NO_DIR);
            return Ok(());
        };
        let (lo, hi) = self
            .box_lohi
            .ok_or_else(|| self.err("write_data before the box is defined"))?;
        let p = self.particles();
        let bonds: Vec<(u32, u32)> = match &self.sim {
            Some(s) => (0..s.bonds.len())
                .filter(|&b| s.bonds.intact[b])
                .map(|b| (s.bonds.i[b], s.bonds.j[b]))
                .collect(),
            None => self
                .data_bonds
                .iter()
                .map(|&(a, b)| (a as u32, b as u32))
                .collect(),
        };
        let mut t = String::new();
        let _ = writeln!(
            t,
            "LAMMPS data file via write_data, version comminute {}, timestep = {}\n",
            env!("CARGO_PKG_VERSION"),
            self.lig_step
        );
        let _ = writeln!(t, "{} atoms", p.len());
        let _ = writeln!(t, "{} atom types", self.ntypes.unwrap_or(1));
        if self.bonded_style {
            let _ = writeln!(t, "{} bonds\n1 bond types", bonds.len());
        }
        t.push('\n');
        for (a, ax) in ["x", "y", "z"].iter().enumerate() {
            let _ = writeln!(t, "{} {} {ax}lo {ax}hi", fmt16(lo[a]), fmt16(hi[a]));
        }
        if self.bonded_style {
            t.push_str("\nMasses\n\n1 0\n\nBond Coeffs\n\n");
        }
        t.push_str("\nAtoms\n\n");
        for i in 0..p.len() {
            let (ty, d, rho) = (self.types[i], 2.0 * p.radius[i], self.density[i]);
            let x = p.pos[i];
            if self.bonded_style {
                let _ = writeln!(
                    t,
                    "{} {ty} {} {} {} {} {} 0 0 0",
                    i + 1,
                    fmt16(x.x),
                    fmt16(x.y),
                    fmt16(x.z),
                    fmt16(d),
                    fmt16(rho)
                );
            } else {
                let _ = writeln!(
                    t,
                    "{} {ty} {} {} {} {} {} 0 0 0",
                    i + 1,
                    fmt16(d),
                    fmt16(rho),
                    fmt16(x.x),
                    fmt16(x.y),
                    fmt16(x.z)
                );
            }
        }
        t.push_str("\nVelocities\n\n");
        for i in 0..p.len() {
            let (v, o) = (p.vel[i], p.omega[i]);
            // LIGGGHTS's hybrid style writes the velocity with %g (the spin with %.16e).
            let fv = |x: f64| {
                if self.bonded_style {
                    output::c_format("%g", x)
                } else {
                    fmt16(x)
                }
            };
            let _ = writeln!(
                t,
                "{} {} {} {} {} {} {}",
                i + 1,
                fv(v.x),
                fv(v.y),
                fv(v.z),
                fmt16(o.x),
                fmt16(o.y),
                fmt16(o.z)
            );
        }
        if self.bonded_style && !bonds.is_empty() {
            t.push_str("\nBonds\n\n");
            for (k, (a, b)) in bonds.iter().enumerate() {
                let _ = writeln!(t, "{} 1 {} {}", k + 1, a + 1, b + 1);
            }
        }
        let path = dir.join(&name);
        crate::io::write_atomic(&path, t.as_bytes())
    }
}

/// `%.16e` as C writes it (two exponent digits at least).
fn fmt16(v: f64) -> String {
    output::c_format("%.16e", v)
}
