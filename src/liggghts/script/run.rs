//! Runs: the engine built from the script's state, `run N`, the checks between steps and the
//! samples of the time series.

use super::*;

impl Interp<'_> {
    pub(super) fn build(&mut self) -> Result<()> {
        if self.sim.is_some() {
            return Ok(());
        }
        let dt = self.dt.ok_or_else(|| self.err("run before 'timestep'"))?;
        if !self.pair_style {
            return Err(self.err("run before 'pair_style gran model hertz tangential history'"));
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
        let mut contact = HertzMindlin::new(e, nu, er, mu);
        // LIGGGHTS keeps an ended contact's tangential history (see the field).
        contact.keep_ended_history = true;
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
        // Bonds of a data file: unloaded at the distance they start at (as LIGGGHTS).
        let read: Vec<(usize, usize, f64)> = std::mem::take(&mut self.data_bonds)
            .into_iter()
            .map(|(i, j)| (i, j, (sim.particles.pos[i] - sim.particles.pos[j]).norm()))
            .collect();
        if !read.is_empty() {
            sim.add_bonds(&read);
            self.bonds_initial += read.len();
        }
        self.sim = Some(sim);
        Ok(())
    }

    pub(super) fn run(&mut self, n: u64) -> Result<()> {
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
        // The run that makes the bonds at rest moves nothing on purpose.
        let bonding = self.bond_create.as_ref().is_some_and(|b| !b.done);
        if self.integrators.is_empty() && self.moves.is_empty() && !bonding {
            let w =
                "no fix integrates the atoms (nve/sphere or move): they do not move".to_string();
            if !self.warnings.contains(&w) {
                self.warnings.push(w);
            }
        }
        // Setup: forces at the current state, post-force fixes, the setup output.
        self.setup_forces()?;
        self.output_setup()?;
        if n > 0 && self.bond_create.as_ref().is_some_and(|b| !b.done) {
            self.create_bonds()?;
            // The creation step: nothing moves (checked at rest).
            self.lig_step += 1;
            left -= 1;
            self.output_step()?;
        } else if n > 0 {
            self.create_bonds()?;
        }
        if let Err(e) = self.sim.as_ref().expect("built").check_time_step() {
            return Err(self.err(format!("timestep: {e}")));
        }
        self.run_steps(left)
    }

    /// The time loop of a `run`: `left` steps (fewer if `--max-steps` cuts the script).
    pub(super) fn run_steps(&mut self, left: u64) -> Result<()> {
        self.progress.inc_length(left);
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
            self.step_once()?;
            self.output_step()?;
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
        let secs = clock.elapsed().as_secs_f64();
        self.stepping_seconds += secs;
        self.output_run_end(self.run_end - self.run_begin, secs)?;
        self.check_finite()?;
        self.check_box();
        Ok(())
    }

    /// Ends the run with an error naming the step, the atom and the quantity when a position,
    /// velocity or force stopped being finite.
    pub(super) fn check_finite(&self) -> Result<()> {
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

    pub(super) fn check_box(&mut self) {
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

    pub(super) fn sample(&mut self) {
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
        // Fixed and loaded groups: the force on them before the fix (setforce, freeze), or the
        // force applied and where the group's centroid is (addforce).
        for fx in &self.force_fixes {
            match fx.kind {
                motion::ForceKind::SetForce(_) | motion::ForceKind::Freeze => {
                    for (a, c) in ["x", "y", "z"].iter().enumerate() {
                        values.push((format!("{}_f{c}_n", fx.id), fx.original[a]));
                    }
                }
                motion::ForceKind::AddForce(_) if !fx.members.is_empty() => {
                    let n = fx.members.len() as f64;
                    for (a, c) in ["x", "y", "z"].iter().enumerate() {
                        values.push((format!("{}_f{c}_n", fx.id), n * fx.applied[a]));
                    }
                    let x: V3 = fx.members.iter().map(|&i| sim.particles.pos[i]).sum::<V3>() / n;
                    for (a, c) in ["x", "y", "z"].iter().enumerate() {
                        values.push((format!("{}_{c}_m", fx.id), x[a]));
                    }
                }
                _ => {}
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

/// The commands of this family, by name: `None` for a command it does not have.
pub(super) fn command(it: &mut Interp<'_>, cmd: &str, w: &[String]) -> Option<Result<()>> {
    let run: fn(&mut Interp<'_>, &[String]) -> Result<()> = match cmd {
        "run" => cmd_run,
        _ => return None,
    };
    Some(run(it, w))
}

/// `run N [upto] [every M CMD...]`: with `every`, N steps as runs of M steps, the commands
/// (`NULL`: none) run as script lines after each (a checkpoint is not written inside them).
fn cmd_run(it: &mut Interp<'_>, w: &[String]) -> Result<()> {
    let n = it.int(it.arg(w, 1, "number of steps")?)?;
    let mut k = 2;
    let n = if w.get(2).map(String::as_str) == Some("upto") {
        k = 3;
        n.checked_sub(it.lig_step).ok_or_else(|| {
            it.err(format!(
                "run {n} upto: the script is already at step {}",
                it.lig_step
            ))
        })?
    } else {
        n
    };
    match w.get(k..).unwrap_or_default() {
        [] => it.run(n),
        [e, m, cmds @ ..] if e == "every" && !cmds.is_empty() => {
            let m = it.int(m)?;
            if m == 0 || !n.is_multiple_of(m) {
                return Err(it.err(format!(
                    "run {n} every {m}: M must be positive and divide N"
                )));
            }
            let cmds: Vec<String> = cmds.iter().filter(|c| *c != "NULL").cloned().collect();
            it.flow.if_depth += 1;
            let r = (|| {
                for _ in 0..n / m {
                    it.run(m)?;
                    if it.stopped {
                        break;
                    }
                    it.run_lines(&cmds)?;
                }
                Ok(())
            })();
            it.flow.if_depth -= 1;
            r
        }
        _ => Err(it.err(
            "only 'run N [upto] [every M \"CMD\" ...]' is supported (no pre, post, start, stop)",
        )),
    }
}
