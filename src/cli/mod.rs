//! The command-line surface: one subcommand per stage, each in its own file.

mod aggregate;
mod bench;
mod capture;
mod drag;
mod fracture;
mod liggghts;
mod mill;
mod pbe;
mod run;
mod tables;

use crate::output::Output;
use clap::{Parser, Subcommand};
use std::process::ExitCode;

/// comminute: multiscale simulation of wet fine grinding in stirred media mills.
#[derive(Debug, Parser)]
#[command(name = "comminute", version, about, long_about = None)]
pub struct Cli {
    /// Print a machine-readable JSON summary of the run on stdout.
    #[arg(long, global = true)]
    pub json: bool,
    /// No human messages or progress bars on stderr.
    #[arg(long, short, global = true)]
    pub quiet: bool,
    /// Worker threads (default: all cores). Results do not depend on it.
    #[arg(long, global = true)]
    pub threads: Option<usize>,
    /// Go on with work whose cost estimate is long (more than an hour); without it such work
    /// is refused before it starts.
    #[arg(long, global = true)]
    pub yes: bool,
    /// The stage to run.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Generate and characterise an ensemble of fractal aggregates (FracVAL-style tunable
    /// particle-cluster + cluster-cluster aggregation).
    Aggregate(aggregate::AggregateArgs),
    /// Stress a bonded aggregate between two grinding beads (or plates) in random orientations:
    /// breaks, fragments, energy budget (DEM with the Potyondy-Cundall parallel bond, or the
    /// LIGGGHTS `bond_style gran` bond with `--bond-law liggghts`).
    Fracture(Box<fracture::FractureArgs>),
    /// The LIGGGHTS bridge: run a LIGGGHTS input script (bonded subset) natively.
    Liggghts(liggghts::LiggghtsArgs),
    /// Macro DEM of a disc-stirred media mill: stress-energy distribution, torque, profiles.
    Mill(mill::MillArgs),
    /// Population balance of breakage (fixed pivot or cell average, analytic kernels).
    Pbe(pbe::PbeArgs),
    /// Speed-vs-error benchmarks (print a table on stderr and JSON with --json).
    Bench(bench::BenchArgs),
    /// Resolved drag (lattice Boltzmann, RPY, Kirkwood-Riseman): sphere arrays, doublets,
    /// aggregates.
    Drag(drag::DragArgs),
    /// The whole chain for a scene (tables -> mill -> rates -> PBE -> report.html), cached per
    /// stage; with no scene, the embedded default.
    Run(run::RunArgs),
    /// Capture (stressing) probability of an aggregate between two approaching grinding beads
    /// (lubrication flow, Monte Carlo), one case or a sweep into a capture table.
    Capture(Box<capture::CaptureArgs>),
    /// Material property tables: sweep fracture, drag and capture cases (parallel, resumable,
    /// sharded), fit and tabulate; merge shards; show a table directory.
    Tables(tables::TablesArgs),
}

/// Runs the CLI and maps errors to exit codes (2 for bad input, 1 for internal errors).
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match run_parsed(cli) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

/// Runs one command given as its words (`["run", "--out", "out/run"]`, without the program
/// name) in this process, as the `comminute` binary would: the embedding entry point of the
/// Python package. `--help` and `--version` print and return `Ok`; a word clap refuses is an
/// [`crate::Error::Input`] carrying clap's message.
pub fn run_words<I, T>(words: I) -> crate::Result<()>
where
    I: IntoIterator<Item = T>,
    T: Into<std::ffi::OsString> + Clone,
{
    let argv = std::iter::once(std::ffi::OsString::from("comminute"))
        .chain(words.into_iter().map(Into::into));
    match Cli::try_parse_from(argv) {
        Ok(cli) => run_parsed(cli),
        Err(e) if !e.use_stderr() => {
            print!("{e}");
            Ok(())
        }
        Err(e) => Err(crate::Error::input(e.render().to_string().trim_end())),
    }
}

fn run_parsed(cli: Cli) -> crate::Result<()> {
    let out = Output {
        json: cli.json,
        quiet: cli.quiet,
        yes: cli.yes,
    };
    let Some(t) = cli.threads else {
        return dispatch(cli.command, out);
    };
    if t == 0 {
        return Err(crate::Error::input("--threads 0: need at least one thread"));
    }
    let cores = std::thread::available_parallelism().map_or(1, |n| n.get());
    let max = (8 * cores).max(64);
    if t > max {
        return Err(crate::Error::input(format!(
            "--threads {t}: at most {max} (8 per core of the {cores} here, or 64); \
             results do not depend on the thread count"
        )));
    }
    // A pool of this command's own (not the global one), so that one process can run several
    // commands with different thread counts.
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(t)
        .build()
        .map_err(|e| crate::Error::Internal(format!("thread pool: {e}")))?;
    pool.install(|| dispatch(cli.command, out))
}

fn dispatch(command: Command, out: Output) -> crate::Result<()> {
    match command {
        Command::Aggregate(args) => aggregate::run(args, out),
        Command::Fracture(args) => fracture::run(*args, out),
        Command::Liggghts(args) => liggghts::run(args, out),
        Command::Mill(args) => mill::run(args, out),
        Command::Pbe(args) => pbe::run(args, out),
        Command::Bench(args) => bench::run(args, out),
        Command::Drag(args) => drag::run(args, out),
        Command::Run(args) => run::run(args, out),
        Command::Capture(args) => capture::run(*args, out),
        Command::Tables(args) => tables::run(args, out),
    }
}
