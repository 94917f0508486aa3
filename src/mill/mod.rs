//! Macro DEM of a disc-stirred media mill (DESIGN 3.5): beads in a chamber with a rotating
//! stirrer (STL meshes or an analytic mill), Hertz-Mindlin contacts as LIGGGHTS computes them,
//! gravity, optional wet operation (drag toward a modelled flow, buoyancy, Stokes-number
//! restitution), and a contact-onset logger giving the stress-energy distribution.
//!
//! [`run`] writes into an output folder (atomically): `stress_energy.csv` (bead-bead onsets,
//! `e_lo_j,e_hi_j,count,rate_per_s`), `stress_energy_detail.csv` (also the 5-step sampling
//! emulation and the tangential part), `wall_stress_energy.csv`, `stress_events.csv` (the
//! stress events of every contact kind, [`stress_events`]), `summary.json`,
//! `timeseries.csv`, `radial_profile.csv`, `axial_profile.csv`, `stress_energy.svg`,
//! `velocity_profile.svg` and, on request, ParaView frames in `vtk/` ([`vtk_frames`]).

mod build;
pub mod checkpoint;
pub mod geometry;
pub mod liggghts_deck;
pub mod liggghts_import;
mod outputs;
pub use crate::dem::lubrication;
pub mod scene;
pub mod sim;
pub mod stats;
pub mod stress_events;
mod summary;
mod totals;
pub mod vtk_frames;
pub use crate::dem::wet;

pub use build::{build, hertz_time, BuiltMill};
pub use scene::MillScene;
pub use sim::{ContactKind, MillSim};
pub use summary::{EnergyStats, FluidSummary, MillSummary, ReferenceComparison};
pub use wet::WetModel;

use crate::dem::contact::HertzMindlin;
use crate::dem::mesh::Triangle;
use crate::dem::mesh_grid::MeshGrid;
use crate::dem::particles::Particles;
use crate::error::{Error, Result};
use lubrication::Lubrication;
use nalgebra::Vector3;
use sim::Body;
use stats::BinaryCollision;
use std::fmt::Write as _;
use std::path::Path;
use totals::RunTotals;

type V3 = Vector3<f64>;

/// Run-time options that override or extend the scene.
#[derive(Debug, Clone, Default)]
pub struct MillOptions {
    /// Tip speed (m/s) instead of the scene's.
    pub tip_speed_m_s: Option<f64>,
    /// Total duration (s) instead of the scene's spin-up + measurement: the measurement keeps
    /// its share of the scene's total, the windows scale with it.
    pub duration_s: Option<f64>,
    /// Show a progress bar with ETA on stderr.
    pub progress: bool,
    /// Steps between VTK snapshots (overrides the scene; 0 = none).
    pub vtk_every_steps: Option<usize>,
    /// Go on when the cost estimate is long (`--yes`, see [`crate::cost`]).
    pub yes: bool,
    /// Reference folder to compare with instead of the scene's `reference` (a path from the
    /// working directory).
    pub reference: Option<std::path::PathBuf>,
}

/// One counting window: steps `(start, start + len]`, snapshots every `every` steps from
/// `start`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Window {
    /// Step at which the window opens (its first snapshot).
    pub start: u64,
    /// Steps in the window.
    pub len: u64,
}

/// The steps of a run: spin-up, measurement, and the counting windows in the measurement.
#[derive(Debug, Clone)]
pub(crate) struct Schedule {
    /// Spin-up steps (a multiple of the snapshot interval when the sampling emulation is on).
    pub n_spin: u64,
    /// Measurement steps.
    pub n_meas: u64,
    /// All steps.
    pub n_total: u64,
    /// Counting windows.
    pub windows: Vec<Window>,
}

/// The step schedule of `scene` at time step `dt` (s), with `--duration` applied.
pub(crate) fn schedule(scene: &MillScene, dt: f64, opts: &MillOptions) -> Result<Schedule> {
    let (mut t_spin, mut t_meas) = (scene.time.spinup_s, scene.time.measure_s);
    if let Some(d) = opts.duration_s {
        if !(d > 0.0 && d.is_finite()) {
            return Err(Error::input(format!("--duration {d}: must be positive")));
        }
        let f = d / (t_spin + t_meas);
        t_spin *= f;
        t_meas *= f;
    }
    let l = &scene.logging;
    let nc = l.sample_every.max(1) as u64;
    let (spin_label, meas_label) = if opts.duration_s.is_some() {
        ("--duration", "--duration")
    } else {
        ("time.spinup_s / time.dt_s", "time.measure_s / time.dt_s")
    };
    let mut n_spin = crate::cost::steps((t_spin / dt).round(), spin_label)?;
    if l.sample_every > 0 {
        n_spin -= n_spin % nc;
    }
    let n_meas = crate::cost::steps((t_meas / dt).round(), meas_label)?.max(1);
    Ok(Schedule {
        n_spin,
        n_meas,
        n_total: n_spin + n_meas,
        windows: windows(n_spin, n_meas, l),
    })
}

/// The counting windows: one centred in each of `l.windows` equal segments of the
/// measurement, starting on a snapshot step, or the whole measurement when `l.windows` is 0.
fn windows(n_spin: u64, n_meas: u64, l: &scene::LoggingSpec) -> Vec<Window> {
    if l.windows == 0 {
        return vec![Window {
            start: n_spin,
            len: n_meas,
        }];
    }
    let k = l.windows as u64;
    let nc = l.sample_every.max(1) as u64;
    let w = nc * (l.window_snapshots as u64 - 1);
    let seg = n_meas / k;
    let w = w.min(seg);
    (0..k)
        .map(|j| {
            let mut s = seg * j + (seg - w) / 2;
            s -= s % nc;
            Window {
                start: n_spin + s,
                len: w,
            }
        })
        .collect()
}

/// Velocity sums per bin of a radial or axial profile (counts, m/s, m^2/s^2).
#[derive(Debug, Clone, Default, serde::Serialize, serde::Deserialize)]
struct Profile {
    n: Vec<f64>,
    ut: Vec<f64>,
    ut2: Vec<f64>,
    ur: Vec<f64>,
    uz: Vec<f64>,
    v2: Vec<f64>,
}

impl Profile {
    fn new(bins: usize) -> Self {
        Self {
            n: vec![0.0; bins],
            ut: vec![0.0; bins],
            ut2: vec![0.0; bins],
            ur: vec![0.0; bins],
            uz: vec![0.0; bins],
            v2: vec![0.0; bins],
        }
    }
    fn add(&mut self, b: usize, ut: f64, ur: f64, uz: f64, v2: f64) {
        self.n[b] += 1.0;
        self.ut[b] += ut;
        self.ut2[b] += ut * ut;
        self.ur[b] += ur;
        self.uz[b] += uz;
        self.v2[b] += v2;
    }
    fn csv(
        &self,
        name: &str,
        edges: &[f64],
        samples: usize,
        vol: impl Fn(usize) -> f64,
        vb: f64,
        tip: f64,
    ) -> String {
        let mut s = format!(
            "{name}_lo_m,{name}_hi_m,mean_beads_in_bin,solid_fraction,u_theta_mean_m_s,\
             u_theta_over_vtip,u_theta_rms_fluct_m_s,u_r_mean_m_s,u_z_mean_m_s,v2_mean_m2_s2\n"
        );
        for b in 0..self.n.len() {
            let n = self.n[b];
            let nb = n / samples.max(1) as f64;
            if n > 0.0 {
                let mu = self.ut[b] / n;
                let fl = (self.ut2[b] / n - mu * mu).max(0.0).sqrt();
                let _ = writeln!(
                    s,
                    "{:.4},{:.4},{:.2},{:.4},{:.5e},{:.5e},{:.5e},{:.5e},{:.5e},{:.5e}",
                    edges[b],
                    edges[b + 1],
                    nb,
                    nb * vb / vol(b),
                    mu,
                    if tip != 0.0 { mu / tip } else { 0.0 },
                    fl,
                    self.ur[b] / n,
                    self.uz[b] / n,
                    self.v2[b] / n
                );
            } else {
                let _ = writeln!(s, "{:.4},{:.4},0,0,0,0,0,0,0,0", edges[b], edges[b + 1]);
            }
        }
        s
    }
}

/// Largest bed a mill scene may have (beads).
pub const MAX_BEADS: f64 = 5e7;
/// Memory a bead takes in the engine, with its neighbour list and contact history (bytes).
const BYTES_PER_BEAD: f64 = 2e3;

/// Refuses a bed of `count` beads of diameter `d` (m) in the free volume `vfree` (m^3) that is
/// larger than [`MAX_BEADS`] or than this machine's memory holds.
fn bead_count_fits(count: f64, d: f64, vfree: f64) -> Result<()> {
    let mem = crate::cost::machine_memory_bytes().unwrap_or(f64::INFINITY);
    if count.is_nan() || count > MAX_BEADS || count * BYTES_PER_BEAD > mem {
        return Err(Error::input(format!(
            "beads.diameter_m = {d:e} in a free volume of {vfree:.3e} m^3 gives {count:.3e} beads \
             ({} of memory); at most {MAX_BEADS:e} beads and this machine's {} are possible: \
             use larger beads or a smaller chamber",
            crate::cost::human_bytes(count * BYTES_PER_BEAD),
            crate::cost::human_bytes(mem)
        )));
    }
    Ok(())
}

/// Runs a mill scene and writes its outputs into `out_dir` (replaced atomically).
pub fn run(scene: &MillScene, out_dir: &Path, opts: &MillOptions) -> Result<MillSummary> {
    let built = build(scene, opts)?;
    let dir = crate::io::AtomicDir::new(out_dir, &[])?;
    let summary = run_built(scene, built, &dir, opts, None)?
        .ok_or_else(|| Error::Internal("mill: stopped without a checkpoint".into()))?;
    dir.commit()?;
    Ok(summary)
}

/// The time loop and the outputs; `None` when `ck` stopped the run at a checkpoint.
fn run_built(
    scene: &MillScene,
    built: BuiltMill,
    dir: &crate::io::AtomicDir,
    opts: &MillOptions,
    mut ck: Option<&mut checkpoint::Ctl>,
) -> Result<Option<MillSummary>> {
    let BuiltMill {
        mut sim,
        tip_speed_m_s: tip,
        omega_rad_s: omega,
        chamber_radius_m: rc,
        chamber_length_m: lc,
        free_volume_m3: vfree,
        n_triangles,
        degenerate_dropped,
        rayleigh_time_s,
        hertz_time_tenth_s,
    } = built;
    let dt = sim.dt;
    let l = &scene.logging;
    let nc = l.sample_every.max(1) as u64;
    let Schedule {
        n_spin,
        n_meas,
        n_total,
        windows: wins,
    } = schedule(scene, dt, opts)?;
    crate::cost::check(
        &crate::cost::Estimate::dem(
            format!("{n_total} steps of {} beads", sim.particles.len()),
            n_total as f64 * sim.particles.len() as f64,
            sim.particles.len() as f64 * BYTES_PER_BEAD,
        ),
        "time.spinup_s, time.measure_s, time.dt_s (or --duration)",
        opts.yes,
        crate::output::Output {
            json: false,
            quiet: !opts.progress,
            yes: opts.yes,
        },
    )?;
    let counting_steps: u64 = wins.iter().map(|w| w.len).sum();
    let counting_time = counting_steps as f64 * dt;
    let vtk_every = opts.vtk_every_steps.unwrap_or(l.vtk_every_steps) as u64;
    let mut frames = vtk_frames::VtkFrames::new(vtk_every, sim.particles.len());
    // Reconstruction model of the sampling emulation (bead-bead, like beads: the first bead's).
    let (r0, m0) = (sim.particles.radius[0], sim.particles.mass[0]);
    let hz = BinaryCollision {
        y_eff: sim.contact.y_eff,
        r_eff: 0.5 * r0,
        m_eff: 0.5 * m0,
        beta: sim.contact.beta,
    };
    let n = sim.particles.len();
    let grid = outputs::ProfileGrid::new(rc, lc, 2.0 * sim.particles.radius[0]);
    let (dr, nrb, nzb) = (grid.dr_m, grid.radial_bins(), grid.axial_bins());
    let mut tot = RunTotals::new(nrb, nzb);
    tot.events = stress_events::StressEvents::new(
        scene
            .fluid
            .as_ref()
            .map_or(crate::dem::lubrication::Lubrication::DEFAULT_RANGE, |f| {
                f.lubrication_range_over_radius
            }),
    );
    // The wall body of each contact kind, for the stress events.
    let body_of = |k: ContactKind| sim::bodies(&sim).bodies.iter().position(|b| b.kind == k);
    let wall_body = [
        None,
        body_of(ContactKind::Stirrer),
        body_of(ContactKind::Chamber),
    ];
    let pb = if opts.progress {
        crate::output::Output {
            json: false,
            quiet: false,
            yes: false,
        }
        .progress(n_total, "mill")
    } else {
        indicatif::ProgressBar::hidden()
    };
    // Resuming: the state and accumulators of the checkpoint, and its step.
    let (mut first, mut wall_before) = (1, 0.0);
    if let Some(st) = ck.as_deref_mut().and_then(checkpoint::Ctl::take_resumed) {
        let checkpoint::State {
            step,
            wall_s,
            sim: resumed_sim,
            totals,
        } = *st;
        (sim, tot, wall_before) = (resumed_sim, totals, wall_s);
        first = step + 1;
        pb.set_position(step);
    }
    let clock = std::time::Instant::now();
    for s in first..=n_total {
        let win = wins.iter().find(|w| s > w.start && s <= w.start + w.len);
        sim.log_contacts = win.is_some() || frames.enabled();
        sim.step();
        frames.record_onsets(&sim);
        if let Some(w) = win {
            if s == w.start + 1 {
                // Between windows the gaps are not followed: a window starts with an empty film.
                tot.events.clear_film();
            }
            for o in &sim.log.onsets {
                let en = 0.5 * o.m_eff * o.vn * o.vn;
                let sliding = o.vs / o.vn;
                tot.h_slide[o.kind as usize].add(en, sliding);
                let id = sim.ids[o.beads[0] as usize];
                match o.kind {
                    ContactKind::Bead => {
                        tot.events
                            .onset(id, sim.ids[o.beads[1] as usize], en, sliding);
                        let et = 0.5 * o.m_eff * o.vt * o.vt;
                        tot.e_on.push(en);
                        tot.e_tan.push(et);
                        tot.h_on.add(en);
                        tot.h_tan.add(et);
                    }
                    k => {
                        if let Some(body) = wall_body[k as usize] {
                            tot.events.onset_wall(id, body, k, en, sliding);
                        }
                        let b = if k == ContactKind::Stirrer { 0 } else { 1 };
                        tot.e_wall[b].push(en);
                        tot.h_wall[b].add(en);
                    }
                }
            }
            for e in &sim.log.ended {
                if e.kind == ContactKind::Bead {
                    tot.ended_n += 1;
                    tot.ended_delta += e.max_delta;
                    tot.ended_steps += e.steps;
                }
            }
        }
        if win.is_some() {
            let p = &sim.particles;
            let walls = Some(sim::bodies(&sim));
            tot.events
                .release(&sim.ids, &p.pos, &p.vel, &p.radius, walls, sim.dt);
        }
        // 5-step sampling emulation: snapshots at start + k nc, k = 0..
        if l.sample_every > 0 {
            if let Some(w) = wins.iter().find(|w| s >= w.start && s <= w.start + w.len) {
                if (s - w.start) % nc == 0 {
                    let first = s == w.start;
                    if first {
                        tot.snap_id += 2;
                    } else {
                        tot.snap_id += 1;
                    }
                    let nt = sim.touching_pairs().len();
                    for t in 0..nt {
                        let k = sim.touching_pairs()[t] as usize;
                        let prev = sim.swap_pair_mark(k, tot.snap_id);
                        if first || prev == tot.snap_id - 1 {
                            continue;
                        }
                        let (i, j) = sim.neighbors.pairs[k];
                        let p = &sim.particles;
                        let (i, j) = (i as usize, j as usize);
                        let d = p.pos[j] - p.pos[i];
                        let dist = d.norm();
                        let nv = d / dist;
                        let vn = (p.vel[i] - p.vel[j]).dot(&nv);
                        let dn = p.radius[i] + p.radius[j] - dist;
                        let v = match hz.onset_velocity(dn, vn, dt / 20.0, 1.2 * nc as f64 * dt) {
                            Some(v) => v,
                            None => {
                                tot.fallback += 1;
                                hz.elastic_estimate(dn, vn)
                            }
                        };
                        let e = 0.5 * hz.m_eff * v * v;
                        tot.e_samp.push(e);
                        tot.h_samp.add(e);
                    }
                }
            }
        }
        // Time series.
        let torque = sim.body_torque_z();
        tot.acc_tq += torque[1];
        tot.acc_tc += torque[0];
        tot.acc_n += 1;
        let in_meas = s > n_spin;
        let half = if s > n_spin + n_meas / 2 { 1 } else { 0 };
        if in_meas {
            tot.m_tq[half] += torque[1];
            tot.m_n[half] += 1;
            tot.m_tc += torque[0];
            if let Some(fl) = &sim.suspension {
                tot.m_fluid_tq[0] += fl.last.torque_z_nm[0];
                tot.m_fluid_tq[1] += fl.last.torque_z_nm[1];
                tot.m_fluid_link_tq += fl.last.link_torque_z_nm[1];
                if tot.fluid_at_start.is_none() {
                    tot.fluid_at_start = Some(fl.tallies_j());
                    tot.fluid_walls_work_at_start = Some(fl.walls_work_j);
                }
            }
        }
        if s % 5 == 0 {
            let (kt, kr) = sim.particles.kinetic_energy_parts();
            tot.acc_ke += kt;
            tot.acc_kr += kr;
            tot.acc_kn += 1;
            if in_meas {
                tot.m_ke[half] += kt;
                tot.m_kr += kr;
                tot.m_kn[half] += 1;
            }
            tot.vmax_seen = tot.vmax_seen.max(sim.particles.max_speed());
            if !(kt.is_finite()) {
                return Err(Error::Internal(format!(
                    "mill: kinetic energy not finite at step {s}: unstable"
                )));
            }
        }
        if s % l.timeseries_every_steps as u64 == 0 || s == n_total {
            let tq = tot.acc_tq / tot.acc_n.max(1) as f64;
            let tc = tot.acc_tc / tot.acc_n.max(1) as f64;
            let (ke, kr) = if tot.acc_kn > 0 {
                (
                    tot.acc_ke / tot.acc_kn as f64,
                    tot.acc_kr / tot.acc_kn as f64,
                )
            } else {
                sim.particles.kinetic_energy_parts()
            };
            let _ = writeln!(
                tot.ts,
                "{s},{:.7e},{ke:.6e},{kr:.6e},{tq:.6e},{tc:.6e},{:.6e},{:.4e}",
                s as f64 * dt,
                -tq * omega,
                sim.particles.max_speed()
            );
            (
                tot.acc_tq, tot.acc_tc, tot.acc_n, tot.acc_ke, tot.acc_kr, tot.acc_kn,
            ) = (0.0, 0.0, 0, 0.0, 0.0, 0);
        }
        if in_meas && (s - n_spin).is_multiple_of(l.profile_every_steps as u64) {
            tot.prof_samples += 1;
            let p = &sim.particles;
            for k in 0..n {
                let x = p.pos[k];
                let v = p.vel[k];
                let r = (x.x * x.x + x.y * x.y).sqrt();
                if r == 0.0 {
                    continue;
                }
                let ut = (-x.y * v.x + x.x * v.y) / r;
                let ur = (x.x * v.x + x.y * v.y) / r;
                let (br, bz) = ((r / dr) as usize, (x.z / dr).floor());
                if br < nrb {
                    tot.prof_r.add(br, ut, ur, v.z, v.norm_squared());
                }
                if bz >= 0.0 && (bz as usize) < nzb {
                    tot.prof_z.add(bz as usize, ut, ur, v.z, v.norm_squared());
                }
            }
        }
        frames.write_if_due(&sim, s, dir)?;
        if s % 200 == 0 {
            pb.set_position(s);
        }
        if let Some(c) = ck.as_deref_mut().filter(|c| c.due(s)) {
            let st = checkpoint::StateRef {
                step: s,
                wall_s: wall_before + clock.elapsed().as_secs_f64(),
                sim: &sim,
                totals: &tot,
            };
            if c.write(&st, n_total, &pb)? {
                pb.finish_and_clear();
                return Ok(None);
            }
        }
    }
    pb.finish_and_clear();
    let wall = wall_before + clock.elapsed().as_secs_f64();
    let p = &sim.particles;
    let d0 = 2.0 * p.radius[0];
    let rho0 = p.mass[0] / (std::f64::consts::PI / 6.0 * d0 * d0 * d0);
    let mean2 = |a: [f64; 2], c: [u64; 2]| [a[0] / c[0].max(1) as f64, a[1] / c[1].max(1) as f64];
    let ke_h = mean2(tot.m_ke, tot.m_kn);
    let tq_h = mean2(tot.m_tq, tot.m_n);
    let ke_mean = (tot.m_ke[0] + tot.m_ke[1]) / (tot.m_kn[0] + tot.m_kn[1]).max(1) as f64;
    let tq_mean = (tot.m_tq[0] + tot.m_tq[1]) / (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
    let tc_mean = tot.m_tc / (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
    let cps = tot.e_on.len() as f64 / counting_time;
    let cps_s = tot.e_samp.len() as f64 / counting_time;
    let events_per_s = tot.events.count(ContactKind::Bead) as f64 / counting_time;
    let wall_events_per_s = [ContactKind::Stirrer, ContactKind::Chamber]
        .map(|k| tot.events.count(k) as f64 / counting_time);
    let bead_events = || {
        tot.events
            .events
            .iter()
            .filter(|e| e.kind == ContactKind::Bead as u8)
    };
    let contacts_per_event =
        bead_events().map(|e| e.contacts as f64).sum::<f64>() / bead_events().count().max(1) as f64;
    let st_events = EnergyStats::of(&mut bead_events().map(|e| e.energy_j).collect::<Vec<_>>());
    let st_on = EnergyStats::of(&mut tot.e_on);
    let st_samp = EnergyStats::of(&mut tot.e_samp);
    let st_tan = EnergyStats::of(&mut tot.e_tan);
    let st_w = [
        EnergyStats::of(&mut tot.e_wall[0]),
        EnergyStats::of(&mut tot.e_wall[1]),
    ];
    outputs::write_tables(dir, &tot, counting_time, &grid, tip)?;
    frames.write_index(dir, dt)?;
    // Reference comparison.
    let reference_folder = match (&opts.reference, &scene.reference) {
        (Some(p), _) => Some((p.display().to_string(), p.clone())),
        (None, Some(rf)) => Some((rf.clone(), scene.resolve(rf))),
        (None, None) => None,
    };
    let measured = outputs::Measured {
        collisions_per_s: cps,
        collisions_per_s_sampled: cps_s,
        kinetic_energy_per_bead_j: ke_mean / n as f64,
        stirrer_torque_nm: tq_mean,
    };
    let compared = match &reference_folder {
        Some((rf, folder)) => Some(outputs::compare(rf, folder, &tot, &measured)?),
        None => None,
    };
    outputs::write_plots(dir, &tot, &grid, tip, compared.as_ref())?;
    let reference = compared.map(|c| c.comparison);
    let fluid_model = match (&scene.fluid, &sim.suspension) {
        (None, _) => "none".to_string(),
        (Some(_), Some(_)) => scene::FluidModel::Lattice.name().to_string(),
        (Some(_), None) => scene::FluidModel::Swirl.name().to_string(),
    };
    let fluid = sim.suspension.as_ref().map(|fl| {
        let m = (tot.m_n[0] + tot.m_n[1]).max(1) as f64;
        let now = fl.tallies_j();
        let start = tot.fluid_at_start.unwrap_or(now);
        let t = (n_meas as f64 * dt).max(f64::MIN_POSITIVE);
        let walls_work = fl.walls_work_j - tot.fluid_walls_work_at_start.unwrap_or(fl.walls_work_j);
        // The fluid's energy balance with the walls' input `walls` (J) and the beads' reaction:
        // (input - viscous dissipation - change of kinetic energy) / input.
        let balance = |walls: f64| {
            let input = walls + (now[5] - start[5]);
            (input - (now[0] - start[0]) - (now[3] - start[3])) / input
        };
        let l = &fl.lattice;
        FluidSummary {
            cells: l.n,
            fluid_cells: l.fluid_cells(),
            cell_size_m: l.dx_m,
            lattice_dt_s: l.dt_s,
            substeps: fl.substeps,
            tau: l.tau(),
            smagorinsky: l.smagorinsky,
            wall_model: l.wall_model(),
            stirrer_fluid_torque_nm: tot.m_fluid_tq[1] / m,
            chamber_fluid_torque_nm: tot.m_fluid_tq[0] / m,
            stirrer_to_fluid_w: -(now[2] - start[2]) / t,
            viscous_dissipation_w: (now[0] - start[0]) / t,
            exchange_dissipation_w: (now[1] - start[1]) / t,
            beads_to_fluid_w: (now[4] - start[4]) / t,
            body_force_power_w: (now[5] - start[5]) / t,
            fluid_kinetic_energy_change_w: (now[3] - start[3]) / t,
            fluid_energy_residual: balance(-(now[2] - start[2])),
            stirrer_link_torque_nm: tot.m_fluid_link_tq / m,
            walls_work_w: walls_work / t,
            fluid_energy_residual_walls_work: balance(walls_work),
            kinetic_energy_j: now[3],
            max_speed_m_s: fl.last.max_speed_m_s,
            timing_s: fl.timing_s,
        }
    });
    let summary = MillSummary {
        collisions_per_s: cps,
        collisions_per_s_sampled: cps_s,
        stress_events_per_s: events_per_s,
        stress_event_range_over_radius: tot.events.range_over_radius,
        stress_event_energy: st_events,
        contacts_per_stress_event: contacts_per_event,
        wall_stress_events_per_s: wall_events_per_s,
        profile_snapshots: tot.prof_samples,
        stress_frequency_per_bead_per_s: 2.0 * cps / n as f64,
        stress_frequency_per_m3_s: 2.0 * cps / vfree,
        mean_kinetic_energy_j: ke_mean / n as f64,
        kinetic_energy_halves_j: ke_h,
        rotational_kinetic_energy_j: tot.m_kr / (tot.m_kn[0] + tot.m_kn[1]).max(1) as f64,
        stirrer_torque_nm: tq_mean,
        stirrer_torque_halves_nm: tq_h,
        chamber_torque_nm: tc_mean,
        power_w: -tq_mean * omega,
        particle_steps_per_second: n as f64 * n_total as f64 / wall,
        wall_seconds: wall,
        threads: rayon::current_num_threads(),
        chamber_volume_m3: vfree,
        bead_diameter_m: d0,
        bead_density_kg_m3: rho0,
        tip_speed_m_s: tip,
        omega_rad_s: omega,
        duration_s: n_total as f64 * dt,
        spinup_s: n_spin as f64 * dt,
        steps: n_total,
        dt_s: dt,
        rayleigh_time_s,
        hertz_time_tenth_s,
        n_beads: n,
        n_triangles,
        degenerate_triangles_dropped: degenerate_dropped,
        counting_time_s: counting_time,
        stress_energy: st_on,
        stress_energy_sampled: st_samp,
        sampled_fallback_fraction: tot.fallback as f64 / st_samp.count.max(1) as f64,
        stress_energy_tangential: st_tan,
        stirrer_stress_energy: st_w[0],
        chamber_stress_energy: st_w[1],
        wall_collisions_per_s: [
            st_w[0].count as f64 / counting_time,
            st_w[1].count as f64 / counting_time,
        ],
        mean_max_overlap_m: tot.ended_delta / tot.ended_n.max(1) as f64,
        mean_contact_duration_s: tot.ended_steps as f64 * dt / tot.ended_n.max(1) as f64,
        se_gm_j: d0.powi(3) * rho0 * tip * tip,
        max_bead_speed_m_s: tot.vmax_seen,
        dropped_wall_contacts: sim::bodies(&sim).dropped,
        wet: sim::wet(&sim).is_some(),
        fluid_model,
        fluid_viscosity: scene.fluid.as_ref().map(scene::FluidSpec::viscosity),
        fluid,
        timing_s: sim::phase_seconds(&sim.timing),
        reference,
    };
    for (what, v) in [
        ("mean kinetic energy", summary.mean_kinetic_energy_j),
        ("stirrer torque", summary.stirrer_torque_nm),
        ("chamber torque", summary.chamber_torque_nm),
        ("largest bead speed", summary.max_bead_speed_m_s),
    ] {
        if !v.is_finite() {
            return Err(Error::input(format!(
                "the {what} is not finite after {} steps: the run is unstable (lower time.dt_s)",
                summary.steps
            )));
        }
    }
    let js = serde_json::to_string_pretty(&summary)
        .map_err(|e| Error::Internal(format!("summary: {e}")))?;
    dir.write("summary.json", js.as_bytes())?;
    Ok(Some(summary))
}
