//! Script control: `include`, `label`, `jump`, `if`, `quit`.
//!
//! `jump FILE [LABEL]` goes on reading FILE (`SELF`: the file being read) at the line after
//! `label LABEL`, or from its start; a `jump` after a `next` that ran out of values is skipped,
//! which ends a loop. A loop that cannot end is an error instead of a hang: a jump that comes
//! back to the same label with the same step, variables and atoms as at an earlier pass, or
//! more than [`MAX_JUMPS_WITHOUT_STEP`] jumps without a time step.
//!
//! `if "COND" then "CMD" ... [elif "COND" "CMD" ...] ... [else "CMD" ...]` evaluates COND
//! (variables substituted, the operators of an equal-style formula; two words that are not
//! numbers compare as strings with `==` and `!=`) and runs the commands of the first true
//! branch as script lines.

use super::*;
use std::collections::HashSet;
use std::hash::{Hash, Hasher};

/// Most jumps taken between two time steps before a loop is said to be endless.
pub(super) const MAX_JUMPS_WITHOUT_STEP: u64 = 1_000_000;

/// Where a `jump` goes.
#[derive(Debug, Clone, PartialEq, serde::Serialize, serde::Deserialize)]
pub(super) struct Jump {
    /// The file, as the script names it; `None`: the file being read (`SELF`).
    pub file: Option<String>,
    /// The label, `None`: the start of the file.
    pub label: Option<String>,
}

/// The control-flow state of a script run.
#[derive(Debug, Default, serde::Serialize, serde::Deserialize)]
pub(super) struct Flow {
    /// A `next` ran out of values: the next `jump` is skipped.
    pub skip_next_jump: bool,
    /// A jump the line just run asks for.
    #[serde(skip)]
    pub pending: Option<Jump>,
    /// `quit` was run.
    pub quit: bool,
    /// Depth of `if` commands being run (a checkpoint is not written inside one).
    #[serde(skip)]
    pub if_depth: usize,
    /// The jumps taken: (command index of the `jump` or `if` line, where to). A resumed run
    /// takes them again to find the command of its checkpoint.
    pub trail: Vec<(u64, Jump)>,
    /// Step of the last jump, jumps since that step changed, and the states seen at them.
    #[serde(skip)]
    loop_step: Option<u64>,
    #[serde(skip)]
    jumps_at_step: u64,
    #[serde(skip)]
    seen: HashSet<u64>,
}

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "include" => cmd_include,
        "label" => |it, w| it.arg(w, 1, "label name").map(|_| ()),
        "jump" => cmd_jump,
        "if" => cmd_if,
        "quit" => cmd_quit,
        _ => return None,
    };
    Some(run(it, w))
}

/// `include`.
fn cmd_include(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let f = it.arg(w, 1, "file name")?;
    let p = it.root.join(f);
    if it.flow.if_depth > 0 {
        return Err(it.err("include inside an 'if' (LIGGGHTS refuses it too)"));
    }
    if it.include_depth >= 16 {
        return Err(it.err(format!(
            "include of {}: includes nested more than 16 deep (does the file include itself?)",
            p.display()
        )));
    }
    let text = std::fs::read_to_string(&p)
        .map_err(|e| it.err(format!("include file {}: {e}", p.display())))?;
    it.note_input(f, text.as_bytes());
    let (file, line, txt) = (it.file.clone(), it.line, it.text.clone());
    it.include_depth += 1;
    let r = it.exec_text(&p, &text);
    it.include_depth -= 1;
    r?;
    (it.file, it.line, it.text) = (file, line, txt);
    Ok(())
}

/// `jump FILE [LABEL]`.
fn cmd_jump(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let f = it.arg(w, 1, "file name (or SELF)")?;
    if w.len() > 3 {
        return Err(it.err("jump takes FILE [LABEL]"));
    }
    if it.flow.skip_next_jump {
        it.flow.skip_next_jump = false;
        return Ok(());
    }
    let jump = Jump {
        file: (f != "SELF").then(|| f.to_string()),
        label: w.get(2).cloned(),
    };
    it.take_jump(jump)
}

/// `if COND then CMD... [elif COND CMD...]... [else CMD...]`.
fn cmd_if(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    if w.len() < 4 || w[2] != "then" {
        return Err(it.err(
            "if takes \"COND\" then \"CMD\" ... [elif \"COND\" \"CMD\" ...] [else \"CMD\" ...]",
        ));
    }
    // Branches: (condition or None for else, commands).
    let mut branches: Vec<(Option<&str>, Vec<&str>)> = vec![(Some(w[1].as_str()), Vec::new())];
    let mut k = 3;
    while k < w.len() {
        match w[k].as_str() {
            "elif" => {
                let c = it.arg(w, k + 1, "elif condition")?;
                branches.push((Some(c), Vec::new()));
                k += 2;
            }
            "else" => {
                branches.push((None, Vec::new()));
                k += 1;
            }
            c => {
                branches.last_mut().expect("one at least").1.push(c);
                k += 1;
            }
        }
    }
    if branches.iter().any(|b| b.1.is_empty()) {
        return Err(it.err("if: a branch without commands"));
    }
    if branches.iter().skip(1).rev().skip(1).any(|b| b.0.is_none()) {
        return Err(it.err("if: 'else' must be the last branch"));
    }
    let chosen = {
        let mut chosen = None;
        for (cond, cmds) in &branches {
            let yes = match cond {
                None => true,
                Some(c) => it.condition(c)?,
            };
            if yes {
                chosen = Some(cmds.iter().map(|s| s.to_string()).collect::<Vec<_>>());
                break;
            }
        }
        chosen
    };
    let Some(cmds) = chosen else { return Ok(()) };
    it.flow.if_depth += 1;
    let r = it.run_lines(&cmds);
    it.flow.if_depth -= 1;
    r
}

/// `quit [STATUS]`.
fn cmd_quit(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let status = match w.get(1) {
        Some(s) => it.int(s)?,
        None => 0,
    };
    if status != 0 {
        return Err(it.err(format!("the script quits with status {status}")));
    }
    it.flow.quit = true;
    Ok(())
}

impl Interp<'_> {
    /// Runs `cmds` as script lines (each substituted, then one command).
    pub(super) fn run_lines(&mut self, cmds: &[String]) -> Result<()> {
        for c in cmds {
            let line = self.substitute(strip_comment(c))?;
            let words = words(&line);
            if !words.is_empty() {
                self.command(&words)?;
            }
        }
        Ok(())
    }

    /// Records and asks for `jump`, after checking that the loop it makes can end.
    fn take_jump(&mut self, jump: Jump) -> Result<()> {
        if self.flow.loop_step != Some(self.lig_step) {
            self.flow.loop_step = Some(self.lig_step);
            self.flow.jumps_at_step = 0;
            self.flow.seen.clear();
        }
        self.flow.jumps_at_step += 1;
        if self.flow.jumps_at_step > MAX_JUMPS_WITHOUT_STEP {
            return Err(self.err(format!(
                "more than {MAX_JUMPS_WITHOUT_STEP} jumps without a time step: an endless loop?"
            )));
        }
        if !self.flow.seen.insert(self.loop_state(&jump)) {
            return Err(self.err(format!(
                "endless loop: this jump comes back to {} with the step ({}), the variables and \
                 the atoms as they were at an earlier pass, so it would repeat for ever",
                match &jump.label {
                    Some(l) => format!("label '{l}'"),
                    None => "the start of the file".into(),
                },
                self.lig_step
            )));
        }
        self.flow.trail.push((self.cmd_index, jump.clone()));
        self.flow.pending = Some(jump);
        Ok(())
    }

    /// A hash of what a pass of a loop can depend on.
    fn loop_state(&self, jump: &Jump) -> u64 {
        let mut h = std::collections::hash_map::DefaultHasher::new();
        jump.file.hash(&mut h);
        jump.label.hash(&mut h);
        self.file.hash(&mut h);
        self.line.hash(&mut h);
        self.lig_step.hash(&mut h);
        self.particles().len().hash(&mut h);
        let mut vars: Vec<_> = self.vars.iter().collect();
        vars.sort_by(|a, b| a.0.cmp(b.0));
        format!("{vars:?}").hash(&mut h);
        let mut groups: Vec<_> = self.groups.iter().collect();
        groups.sort_by(|a, b| a.0.cmp(b.0));
        format!("{groups:?}").hash(&mut h);
        h.finish()
    }

    /// The truth of an `if` condition.
    fn condition(&self, cond: &str) -> Result<bool> {
        let c = self.substitute(cond)?;
        match evaluate(&c, self) {
            Ok(v) => Ok(v != 0.0),
            Err(m) => {
                let w: Vec<&str> = c.split_whitespace().collect();
                match w.as_slice() {
                    [a, "==", b] => Ok(a == b),
                    [a, "!=", b] => Ok(a != b),
                    _ => Err(self.err(format!("if condition '{c}': {m}"))),
                }
            }
        }
    }

    /// The lines of `text` from the one after `label LABEL` (from the start without a label),
    /// as an index into `lines`.
    pub(super) fn label_line(&self, lines: &[String], file: &Path, jump: &Jump) -> Result<usize> {
        let Some(label) = &jump.label else {
            return Ok(0);
        };
        let mut k = 0;
        while k < lines.len() {
            let joined = joined_line(lines, &mut k);
            let w = words(strip_comment(&joined));
            if w.len() >= 2 && w[0] == "label" && w[1] == *label {
                return Ok(k);
            }
        }
        Err(self.err(format!("jump: no 'label {label}' in {}", file.display())))
    }
}
