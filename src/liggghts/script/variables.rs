//! Variables: `variable NAME STYLE ...` (equal, atom, string, index, loop, world, universe,
//! uloop, format, getenv, delete) and `next`, with LAMMPS's rules: an index, loop, world,
//! universe or uloop variable that exists already is left as it is (so a loop body may
//! define it again), equal, atom, string and format ones are replaced, a variable never
//! changes style. `next` moves index and loop variables to their next value; when one of them
//! has none left, all those named are deleted and the next `jump` is skipped.

use super::*;

/// A script variable.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) enum Var {
    /// `equal EXPR`: the formula, evaluated where it is used.
    Equal(String),
    /// `atom EXPR`: a per-atom formula (atom vectors such as `vx` or `mass` by name).
    Atom(String),
    /// `string`, `index`, `loop`, `world`, `universe`, `uloop`, `getenv`: a list of strings
    /// and the current one.
    Text {
        /// The style word, as the script gives it.
        style: String,
        /// The values in order.
        values: Vec<String>,
        /// Index of the current value.
        at: usize,
    },
    /// `format VAR FMT`: equal-style variable VAR printed with the C format FMT.
    Format {
        /// The equal-style variable formatted.
        var: String,
        /// A C conversion such as `%.3g`.
        fmt: String,
    },
}

impl Var {
    fn style(&self) -> &str {
        match self {
            Var::Equal(_) => "equal",
            Var::Atom(_) => "atom",
            Var::Text { style, .. } => style,
            Var::Format { .. } => "format",
        }
    }

    /// Styles that a second definition leaves untouched.
    fn kept_on_redefinition(style: &str) -> bool {
        matches!(style, "index" | "loop" | "world" | "universe" | "uloop")
    }
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "variable" => |it, w| it.cmd_variable(w),
        "next" => |it, w| it.cmd_next(w),
        _ => return None,
    };
    Some(run(it, w))
}

impl Interp<'_> {
    /// `variable NAME STYLE ARGS...`.
    pub(super) fn cmd_variable(&mut self, w: &[String]) -> Result<()> {
        let name = self.arg(w, 1, "variable name")?.to_string();
        if !name.chars().all(|c| c.is_ascii_alphanumeric() || c == '_') {
            return Err(self.err(format!(
                "variable name '{name}': only letters, digits and '_'"
            )));
        }
        let style = self.arg(w, 2, "variable style")?.to_string();
        if style == "delete" {
            self.vars.remove(&name);
            return Ok(());
        }
        let args = &w[3..];
        if let Some(old) = self.vars.get(&name) {
            if Var::kept_on_redefinition(&style) && old.style() == style {
                return Ok(());
            }
            if old.style() != style {
                return Err(self.err(format!(
                    "variable '{name}' is {} style; it cannot be redefined as {style} \
                     ('variable {name} delete' first)",
                    old.style()
                )));
            }
        }
        let need = |n: usize, what: &str| -> Result<()> {
            if args.len() < n {
                Err(self.err(format!("variable {style} needs {what}")))
            } else {
                Ok(())
            }
        };
        let text = |values: Vec<String>| Var::Text {
            style: style.clone(),
            values,
            at: 0,
        };
        let var = match style.as_str() {
            "equal" | "atom" => {
                need(1, "a formula")?;
                let f = args.join(" ");
                if style == "equal" {
                    Var::Equal(f)
                } else {
                    Var::Atom(f)
                }
            }
            "string" => {
                if args.len() != 1 {
                    return Err(
                        self.err("variable string takes one string (quote it when it has spaces)")
                    );
                }
                text(args.to_vec())
            }
            "index" | "universe" => {
                need(1, "at least one value")?;
                text(args.to_vec())
            }
            "world" => {
                if args.len() != 1 {
                    return Err(self.err(
                        "variable world takes one value per partition; this run has one partition",
                    ));
                }
                text(args.to_vec())
            }
            "loop" | "uloop" => {
                need(1, "N or N1 N2")?;
                let pad = args.last().map(String::as_str) == Some("pad");
                let nums = &args[..args.len() - usize::from(pad)];
                let (lo, hi) = match nums {
                    [n] => (1, self.int(n)?),
                    [a, b] if style == "loop" => (self.int(a)?, self.int(b)?),
                    _ => return Err(self.err(format!("variable {style}: N or N1 N2 [pad]"))),
                };
                if hi < lo || (nums.len() == 1 && hi == 0) {
                    return Err(self.err(format!("variable {style}: empty range {lo} to {hi}")));
                }
                if hi - lo > 10_000_000 {
                    return Err(self.err(format!(
                        "variable {style}: {} values is more than 1e7",
                        hi - lo + 1
                    )));
                }
                let width = hi.to_string().len();
                text(
                    (lo..=hi)
                        .map(|v| {
                            if pad {
                                format!("{v:0width$}")
                            } else {
                                v.to_string()
                            }
                        })
                        .collect(),
                )
            }
            "getenv" => {
                if args.len() != 1 {
                    return Err(self.err("variable getenv takes one environment variable name"));
                }
                text(vec![std::env::var(&args[0]).unwrap_or_default()])
            }
            "format" => {
                if args.len() != 2 {
                    return Err(self.err("variable format takes VAR FORMAT"));
                }
                match self.vars.get(&args[0]) {
                    Some(Var::Equal(_)) => {}
                    _ => {
                        return Err(self.err(format!(
                            "variable format: '{}' is not an equal-style variable",
                            args[0]
                        )))
                    }
                }
                if !args[1].starts_with('%') {
                    return Err(self.err(format!(
                        "variable format: '{}' is not a C format such as %.3g",
                        args[1]
                    )));
                }
                Var::Format {
                    var: args[0].clone(),
                    fmt: args[1].clone(),
                }
            }
            other => {
                return Err(self.err(format!(
                    "variable style '{other}' is not supported (equal, atom, string, index, \
                     loop, world, universe, uloop, format, getenv, delete)"
                )))
            }
        };
        self.vars.insert(name, var);
        Ok(())
    }

    /// `next NAME...`.
    fn cmd_next(&mut self, w: &[String]) -> Result<()> {
        if w.len() < 2 {
            return Err(self.err("next needs variable names"));
        }
        let mut style = None;
        for name in &w[1..] {
            let s = match self.vars.get(name) {
                Some(Var::Text { style, .. }) if style != "string" && style != "getenv" => {
                    style.clone()
                }
                Some(v) => {
                    return Err(self.err(format!(
                        "next: variable '{name}' is {} style (index, loop, world, universe or \
                         uloop)",
                        v.style()
                    )))
                }
                None => return Err(self.err(format!("next: unknown variable '{name}'"))),
            };
            if style.as_ref().is_some_and(|x| *x != s) {
                return Err(self.err("next: all variables must be of one style"));
            }
            style = Some(s);
        }
        let mut exhausted = false;
        for name in &w[1..] {
            if let Some(Var::Text { values, at, .. }) = self.vars.get_mut(name) {
                *at += 1;
                exhausted |= *at >= values.len();
            }
        }
        if exhausted {
            for name in &w[1..] {
                self.vars.remove(name);
            }
            self.flow.skip_next_jump = true;
        }
        Ok(())
    }

    /// The text `${NAME}` puts into a line.
    pub(super) fn value_of(&self, name: &str) -> Result<String> {
        match self.vars.get(name) {
            None => Err(self.err(format!("unknown variable '{name}'"))),
            Some(Var::Text { values, at, .. }) => Ok(values[*at].clone()),
            Some(Var::Atom(_)) => Err(self.err(format!(
                "atom-style variable '{name}' has one value per atom; it cannot be put into a \
                 line"
            ))),
            Some(Var::Equal(e)) => {
                let v =
                    evaluate(e, self).map_err(|m| self.err(format!("variable '{name}': {m}")))?;
                Ok(format_g15(v))
            }
            Some(Var::Format { var, fmt }) => {
                let v = self.value_of(var)?;
                let v: f64 = v.parse().unwrap_or(f64::NAN);
                Ok(output::c_format(fmt, v))
            }
        }
    }

    /// The formula `v_NAME` stands for in an expression.
    pub(super) fn formula_of(&self, name: &str) -> Option<String> {
        match self.vars.get(name)? {
            Var::Equal(e) | Var::Atom(e) => Some(e.clone()),
            Var::Text { values, at, .. } => Some(values[*at].clone()),
            Var::Format { .. } => self.value_of(name).ok(),
        }
    }

    /// True when `name` is an atom-style variable.
    pub(super) fn is_atom_var(&self, name: &str) -> bool {
        matches!(self.vars.get(name), Some(Var::Atom(_)))
    }

    /// The values of atom-style variable `name` for the atoms `members` (indices).
    pub(super) fn atom_var_values(
        &self,
        name: &str,
        members: &[usize],
    ) -> std::result::Result<Vec<f64>, String> {
        let Some(Var::Atom(f)) = self.vars.get(name) else {
            return Err(format!("'v_{name}' is not an atom-style variable"));
        };
        members
            .iter()
            .map(|&i| {
                evaluate(f, &AtomEnv { it: self, atom: i })
                    .map_err(|m| format!("atom variable '{name}': {m}"))
            })
            .collect()
    }
}

/// The environment of an atom-style formula for one atom: atom vectors (`x`, `vx`, `mass`,
/// ...) by name are that atom's values; everything else is the script's.
struct AtomEnv<'a, 'p> {
    it: &'a Interp<'p>,
    atom: usize,
}

impl Env for AtomEnv<'_, '_> {
    fn variable(&self, name: &str) -> Option<String> {
        self.it.formula_of(name)
    }
    fn keyword(&self, name: &str) -> Option<f64> {
        let p = self.it.particles();
        output::atom_field(p, &self.it.types, &self.it.density, name, self.atom)
            .or_else(|| self.it.keyword(name))
    }
    fn atom_value(&self, name: &str, id: usize) -> Option<f64> {
        self.it.atom_value(name, id)
    }
    fn group_function(&self, name: &str, args: &[String]) -> Option<f64> {
        self.it.group_function(name, args)
    }
    fn ramp_fraction(&self) -> f64 {
        self.it.ramp_fraction()
    }
    fn fix_value(&self, id: &str, k: Option<usize>) -> std::result::Result<f64, String> {
        Env::fix_value(self.it, id, k)
    }
    fn compute_value(&self, id: &str, k: Option<usize>) -> std::result::Result<f64, String> {
        Env::compute_value(self.it, id, k)
    }
}
