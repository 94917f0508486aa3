//! `comminute tables`: build material property tables from a sweep config, merge shards, show a
//! table directory.

use crate::error::Result;
use crate::output::Output;
use crate::tables::{self, Resolved};
use clap::{Args, Subcommand};
use std::fmt::Write as _;
use std::path::PathBuf;

/// Arguments of `comminute tables`.
#[derive(Debug, Args)]
pub struct TablesArgs {
    /// What to do.
    #[command(subcommand)]
    pub command: TablesCommand,
}

/// The `tables` subcommands.
#[derive(Debug, Subcommand)]
pub enum TablesCommand {
    /// Run the sweep of a TOML config (fracture, drag, capture, compression cases) into DIR;
    /// resumes a sweep that was interrupted, extends a finished one whose config adds studies or
    /// compression nodes (only the new cases run); writes the tables once every case is done.
    Build {
        /// The sweep config (TOML), e.g. data/tables/default.toml.
        config: PathBuf,
        /// Output directory (created; finished cases are kept there).
        #[arg(long)]
        out: PathBuf,
        /// Run only shard k of n (1 <= k <= n; cases are dealt round-robin), e.g. from a SLURM
        /// array job; join the shards with `tables merge`.
        #[arg(long)]
        shard: Option<String>,
        /// Run at most this many new cases, then stop (a budgeted, resumable run).
        #[arg(long)]
        max_cases: Option<usize>,
    },
    /// Join shard directories of one config into DIR and write the tables.
    Merge {
        /// Shard directories.
        #[arg(required = true)]
        dirs: Vec<PathBuf>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Print a summary of the tables in DIR (only read); with --out, write its plots there.
    Show {
        /// A table directory (only read).
        dir: PathBuf,
        /// Folder for the plots (`pb_vs_se.svg`, `rh_rg_vs_df.svg`, `ps_vs_stokes.svg`);
        /// without it, only the summary is printed.
        #[arg(long)]
        out: Option<PathBuf>,
    },
}

/// Runs `comminute tables`.
pub fn run(a: TablesArgs, out: Output) -> Result<()> {
    match a.command {
        TablesCommand::Build {
            config,
            out: dir,
            shard,
            max_cases,
        } => {
            let res = Resolved::read(&config)?;
            let shard = shard
                .as_deref()
                .map(tables::sweep::parse_shard)
                .transpose()?;
            let rep = tables::build(&res, &dir, shard, max_cases, tables::git_revision(), out)?;
            report(&rep, &dir, out)
        }
        TablesCommand::Merge { dirs, out: dir } => {
            let rep = tables::merge(&dirs, &dir, tables::git_revision())?;
            report(&rep, &dir, out)
        }
        TablesCommand::Show { dir, out: plots } => {
            let s = tables::show::show(&dir, plots.as_deref())?;
            let mut text = String::new();
            if !s.fracture.is_empty() {
                let _ = writeln!(
                    text,
                    "fracture: {:>10} {:>5} {:>6} {:>14} {:>11} {:>25} {:>6} {:>8}",
                    "sigma_Pa", "Df", "N", "form", "E50_J", "E50 95% CI", "broken", "frag_p"
                );
                for n in &s.fracture {
                    let _ = writeln!(
                        text,
                        "          {:>10.3e} {:>5} {:>6} {:>14} {:>11} {:>25} {:>6} {:>8}",
                        n.bond_strength_pa,
                        n.df,
                        n.n_primaries,
                        n.form,
                        n.e50_j.map(|e| format!("{e:.3e}")).unwrap_or("-".into()),
                        n.e50_ci95_j
                            .map(|c| format!("[{:.3e}, {:.3e}]", c[0], c[1]))
                            .unwrap_or("-".into()),
                        format!("{}/{}", n.broken, n.runs),
                        n.fragment_exponent
                            .map(|p| format!("{p:.3}"))
                            .unwrap_or("-".into()),
                    );
                }
            }
            if !s.drag.is_empty() {
                let _ = writeln!(
                    text,
                    "drag: {:>5} {:>6} {:>10} {:>8}",
                    "Df", "N", "Rh/Rg", "sd"
                );
                for d in &s.drag {
                    let _ = writeln!(
                        text,
                        "      {:>5} {:>6} {:>10.4} {:>8.4}",
                        d.df, d.n_primaries, d.rh_over_rg, d.sd
                    );
                }
            }
            if let Some((n, lo, hi)) = s.capture {
                let _ = writeln!(text, "capture: {n} nodes, P_S in [{lo:.3}, {hi:.3}]");
            }
            if !s.compression.is_empty() {
                let _ = writeln!(
                    text,
                    "compression: {:>10} {:>5} {:>6} {:>9} {:>9} {:>11} {:>8} {:>8}",
                    "sigma_Pa", "Df", "N", "v_m/s", "strain50", "work50_J", "P_B_top", "settled"
                );
                for c in &s.compression {
                    let _ = writeln!(
                        text,
                        "             {:>10.3e} {:>5} {:>6} {:>9.3e} {:>9} {:>11} {:>8.3} {:>8.3}",
                        c.bond_strength_pa,
                        c.df,
                        c.n_primaries,
                        c.closure_speed_m_s,
                        c.strain_50.map(|e| format!("{e:.3}")).unwrap_or("-".into()),
                        c.work_50_j
                            .map(|w| format!("{w:.3e}"))
                            .unwrap_or("-".into()),
                        c.p_b_top,
                        c.settled_top
                    );
                }
            }
            let _ = write!(text, "plots: {}", s.plots.join(", "));
            out.say(text);
            out.summary(&s)
        }
    }
}

fn report(rep: &tables::SweepReport, dir: &std::path::Path, out: Output) -> Result<()> {
    if rep.tables.is_empty() {
        out.say(format!(
            "{} of {} cases present in {} ({} run now, {:.1} s); the tables are written once \
             every case is there (resume, or merge the shards)",
            rep.cases_present,
            rep.cases_total,
            dir.display(),
            rep.cases_run,
            rep.wall_seconds
        ));
    } else {
        out.say(format!(
            "all {} cases done ({} run now, {:.1} s); tables {} written to {}",
            rep.cases_total,
            rep.cases_run,
            rep.wall_seconds,
            rep.tables.join(", "),
            dir.display()
        ));
    }
    out.summary(rep)
}
