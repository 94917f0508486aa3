//! `fix ID G ave/time Nevery Nrepeat Nfreq value... [keyword value ...]`: time averages of
//! global values (`c_ID`, `c_ID[i]`, `f_ID`, `f_ID[i]`, `v_NAME`), in scalar mode, with
//! LIGGGHTS's schedule and file format.
//!
//! The values are sampled on the Nrepeat steps Nevery apart that end on each multiple of
//! Nfreq (from `start`, at the setup of a run too when it falls on one); their mean is
//! combined as `ave one` (that mean), `running` (the mean of all means so far) or `window M`
//! (of the last M). The file has the lines `# Time-averaged data for fix ID`, `# TimeStep
//! value...`, then `STEP v1 v2 ...` with `%g` values; `f_ID[i]` reads the averages.

use super::output::{c_format, OutFile};
use super::*;

/// How the means of successive Nfreq steps are combined.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize, serde::Deserialize)]
enum Ave {
    One,
    Running,
    Window(usize),
}

/// One `fix ave/time`.
#[derive(Debug, serde::Serialize, serde::Deserialize)]
pub(super) struct AveTime {
    id: String,
    every: u64,
    repeat: u64,
    freq: u64,
    start: u64,
    values: Vec<String>,
    ave: Ave,
    file: Option<OutFile>,
    /// The next step that samples.
    next: u64,
    /// Samples taken towards the current mean.
    taken: u64,
    /// Sums of the current samples.
    sum: Vec<f64>,
    /// Combined means (divided by `norm` when read).
    total: Vec<f64>,
    norm: f64,
    /// `ave window`: the last means, a ring.
    window: Vec<Vec<f64>>,
    slot: usize,
    full: bool,
    /// False once a value could not be evaluated (said once).
    live: bool,
    /// The line of the `fix` command (for the notice).
    at: String,
}

/// LIGGGHTS's next sampling step from `step` (`FixAveTime::nextvalid`).
fn next_valid(step: u64, start: u64, every: u64, repeat: u64, freq: u64) -> u64 {
    let mut n = (step / freq) * freq + freq;
    while n < start {
        n += freq;
    }
    if n - freq == step && repeat == 1 {
        n = step;
    } else {
        n -= (repeat - 1) * every;
    }
    if n < step {
        n += freq;
    }
    n
}

impl Interp<'_> {
    /// `fix ID G ave/time ...`.
    pub(super) fn fix_ave_time(&mut self, id: &str, w: &[String]) -> Result<()> {
        let every = self.int(self.arg(w, 4, "Nevery")?)?;
        let repeat = self.int(self.arg(w, 5, "Nrepeat")?)?;
        let freq = self.int(self.arg(w, 6, "Nfreq")?)?;
        if every == 0 || repeat == 0 || freq == 0 {
            return Err(self.err("fix ave/time: Nevery, Nrepeat and Nfreq must be positive"));
        }
        if !freq.is_multiple_of(every) || (repeat - 1) * every >= freq {
            return Err(self.err(format!(
                "fix ave/time: Nfreq ({freq}) must be a multiple of Nevery ({every}) and \
                 larger than (Nrepeat - 1) Nevery ({})",
                (repeat - 1) * every
            )));
        }
        let mut k = 7;
        let mut values = Vec::new();
        while k < w.len() && ["c_", "f_", "v_"].iter().any(|p| w[k].starts_with(p)) {
            values.push(w[k].clone());
            k += 1;
        }
        if values.is_empty() {
            return Err(self.err("fix ave/time: no values (c_ID, f_ID, v_NAME)"));
        }
        for v in &values {
            let name = v[2..].split('[').next().unwrap_or_default();
            let known = match &v[..2] {
                "c_" => self.has_compute(name),
                "f_" => self.known_fix(name),
                _ => self.vars.contains_key(name),
            };
            if !known {
                return Err(self.err(format!("fix ave/time: '{v}' names nothing defined")));
            }
        }
        let (mut ave, mut start, mut file, mut overwrite) = (Ave::One, 0, None, false);
        let mut titles: [Option<String>; 2] = [None, None];
        while k < w.len() {
            let key = w[k].as_str();
            let val = self
                .arg(w, k + 1, &format!("value of '{key}'"))?
                .to_string();
            k += 2;
            match key {
                "mode" if val == "scalar" => {}
                "mode" => {
                    return Err(self.err(format!(
                        "fix ave/time mode '{val}': only mode scalar is supported"
                    )))
                }
                "ave" => {
                    ave = match val.as_str() {
                        "one" => Ave::One,
                        "running" => Ave::Running,
                        "window" => {
                            let m = self.int(self.arg(w, k, "window length")?)?;
                            k += 1;
                            if m == 0 {
                                return Err(self.err("fix ave/time: ave window 0"));
                            }
                            Ave::Window(m as usize)
                        }
                        _ => return Err(self.err(format!("fix ave/time: ave '{val}'"))),
                    }
                }
                "start" => start = self.int(&val)?,
                "file" => file = Some(val),
                "overwrite" => {
                    overwrite = true;
                    k -= 1;
                }
                "title1" => titles[0] = Some(val),
                "title2" => titles[1] = Some(val),
                "title3" => {}
                other => {
                    return Err(self.err(format!(
                        "fix ave/time keyword '{other}' is not supported (mode scalar, ave, \
                         start, file, title1, title2)"
                    )))
                }
            }
        }
        if overwrite {
            return Err(self.err("fix ave/time overwrite is not supported"));
        }
        let mut out = file.as_deref().map(OutFile::new);
        if let (Some(f), None, Some(dir)) = (&mut out, self.replay_to, &self.files.workdir) {
            let head = format!(
                "{}\n{}\n",
                titles[0]
                    .clone()
                    .unwrap_or_else(|| format!("# Time-averaged data for fix {id}")),
                titles[1]
                    .clone()
                    .unwrap_or_else(|| format!("# TimeStep {}", values.join(" ")))
            );
            f.write(dir, None, &head)?;
        } else if out.is_some() && self.files.workdir.is_none() {
            self.not_written(&format!("fix ave/time {id}"), output::NO_DIR);
        }
        let n = values.len();
        self.out.ave_times.push(AveTime {
            id: id.to_string(),
            every,
            repeat,
            freq,
            start,
            values,
            ave,
            file: out,
            next: next_valid(self.lig_step, start, every, repeat, freq),
            taken: 0,
            sum: vec![0.0; n],
            total: vec![0.0; n],
            norm: 0.0,
            window: Vec::new(),
            slot: 0,
            full: false,
            live: true,
            at: format!("{}:{}", self.file.display(), self.line),
        });
        self.other_fixes.push(id.to_string());
        Ok(())
    }

    /// The value `f_ID` / `f_ID[k]` of a fix ave/time, if `id` is one. As in LIGGGHTS, it
    /// can be read only on a multiple of Nfreq.
    pub(super) fn ave_time_value(
        &self,
        id: &str,
        k: Option<usize>,
    ) -> Option<std::result::Result<f64, String>> {
        let a = self.out.ave_times.iter().find(|a| a.id == id)?;
        let i = match (k, a.values.len()) {
            (None, 1) => 0,
            (Some(k), n) if k >= 1 && k <= n => k - 1,
            (_, n) => {
                return Some(Err(format!(
                    "fix ave/time '{id}' has {n} values; f_{id}{} names none",
                    k.map(|k| format!("[{k}]")).unwrap_or_default()
                )))
            }
        };
        if !self.lig_step.is_multiple_of(a.freq) {
            return Some(Err(format!(
                "fix ave/time '{id}' is read at step {}, which is not a multiple of its Nfreq \
                 {} (LIGGGHTS refuses it too: \"Fix in variable not computed at compatible \
                 time\")",
                self.lig_step, a.freq
            )));
        }
        Some(Ok(if a.norm > 0.0 {
            a.total[i] / a.norm
        } else {
            0.0
        }))
    }

    /// Drops fix ave/time `id` (unfix), its file flushed.
    pub(super) fn unfix_ave_time(&mut self, id: &str) -> Result<()> {
        if let Some(k) = self.out.ave_times.iter().position(|a| a.id == id) {
            let mut a = self.out.ave_times.remove(k);
            if let (Some(f), Some(dir)) = (&mut a.file, &self.files.workdir) {
                f.flush(dir)?;
            }
        }
        Ok(())
    }

    /// Samples and writes the fixes ave/time due at the current step.
    pub(super) fn ave_times_due(&mut self) -> Result<()> {
        if self.out.ave_times.is_empty() {
            return Ok(());
        }
        let step = self.lig_step;
        let mut aves = std::mem::take(&mut self.out.ave_times);
        let r = aves
            .iter_mut()
            .filter(|a| a.live && a.next == step)
            .try_for_each(|a| self.ave_time_sample(a, step));
        self.out.ave_times = aves;
        r
    }

    fn ave_time_sample(&mut self, a: &mut AveTime, step: u64) -> Result<()> {
        if a.taken == 0 {
            a.sum.iter_mut().for_each(|s| *s = 0.0);
        }
        for (s, v) in a.sum.iter_mut().zip(&a.values) {
            match evaluate(v, &*self) {
                Ok(x) => *s += x,
                Err(m) if m.contains("not supported") || m.contains("cannot be evaluated") => {
                    a.live = false;
                    self.not_written.push(format!(
                        "{}: fix {} ave/time: not written from step {step} on ({m})",
                        a.at, a.id
                    ));
                    return Ok(());
                }
                Err(m) => return Err(self.err(format!("fix {} ave/time: {m}", a.id))),
            }
        }
        a.taken += 1;
        if a.taken < a.repeat {
            a.next += a.every;
            return Ok(());
        }
        a.taken = 0;
        a.next = step + a.freq - (a.repeat - 1) * a.every;
        let mean: Vec<f64> = a.sum.iter().map(|s| s / a.repeat as f64).collect();
        match a.ave {
            Ave::One => {
                a.total.clone_from(&mean);
                a.norm = 1.0;
            }
            Ave::Running => {
                a.total.iter_mut().zip(&mean).for_each(|(t, m)| *t += m);
                a.norm += 1.0;
            }
            Ave::Window(m) => {
                if a.window.len() < m {
                    a.window.resize(m, vec![0.0; mean.len()]);
                }
                for (i, t) in a.total.iter_mut().enumerate() {
                    *t += mean[i];
                    if a.full {
                        *t -= a.window[a.slot][i];
                    }
                }
                a.window[a.slot].clone_from(&mean);
                a.slot += 1;
                if a.slot == m {
                    a.slot = 0;
                    a.full = true;
                }
                a.norm = if a.full { m as f64 } else { a.slot as f64 };
            }
        }
        if let Some(f) = &mut a.file {
            let Some(dir) = self.files.workdir.clone() else {
                return Ok(());
            };
            let mut line = step.to_string();
            for t in &a.total {
                line.push(' ');
                line.push_str(&c_format("%g", t / a.norm));
            }
            line.push('\n');
            f.write(&dir, self.files.previous_outputs.as_deref(), &line)?;
        }
        Ok(())
    }

    /// Flushes the files of the fixes ave/time.
    pub(super) fn flush_ave_times(&mut self, dir: &Path) -> Result<()> {
        for a in &mut self.out.ave_times {
            if let Some(f) = &mut a.file {
                f.flush(dir)?;
            }
        }
        Ok(())
    }
}
