//! roadvib-cli: the command line of `roadvib`, argument parsing and the
//! dispatch to the subcommands (the `roadvib` library's [`roadvib::cmd`] and
//! the seed study's `roadvib_study::cmd`); the errors and their exit codes
//! are [`roadvib::cli::CliError`]'s.
//!
//! Exit codes: 0 success, 1 a computation failed, 2 bad input (a file, a
//! key, a value or an argument); usage errors from the argument parser also
//! exit with 2.

use clap::{Parser, Subcommand};
use roadvib::cli::CliError;
use roadvib::cmd;
use std::path::PathBuf;
use std::process::ExitCode;

/// Ground vibration from road vehicles crossing speed humps, plateaus and rough roads.
#[derive(Debug, Parser)]
#[command(name = "roadvib", version, about)]
pub struct Cli {
    /// What to do.
    #[command(subcommand)]
    pub command: Command,
}

/// The subcommands of `roadvib`.
#[derive(Debug, Subcommand)]
pub enum Command {
    /// Eigenfrequencies, mode shapes and damped poles of a vehicle model.
    Modes {
        /// Vehicle file (TOML).
        vehicle: PathBuf,
        /// Print one JSON object instead of a table.
        #[arg(long)]
        json: bool,
    },
    /// Validate a scenario and print its derived numbers and cost, without running it.
    Check {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Print one JSON object.
        #[arg(long)]
        json: bool,
        /// Also print how the FD grid would be split into N slabs along y
        /// for N processes (cells, cell updates and halo bytes per step of
        /// each) and the estimated communication share on a 10 GB/s, 2 us
        /// network. Check only: nothing runs on N ranks.
        #[arg(long, value_name = "N")]
        ranks: Option<usize>,
    },
    /// Rayleigh-mode dispersion curves (phase velocity against frequency,
    /// 1-80 Hz) of the scenario's ground, with a PNG plot.
    ///
    /// Beside the road: the `[[soil.layer]]` subgrade; with --under-road the
    /// pavement layers over it. Each mode is listed only at the frequencies
    /// where it exists (higher modes start at their cut-off frequency).
    Dispersion {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// The ground under the road: `[soil.pavement]` layers over the subgrade.
        #[arg(long)]
        under_road: bool,
        /// Print one JSON object `{"modes": [{"mode", "freq_hz", "phase_velocity_m_s"}, ...]}`
        /// (mode 0 the fundamental) instead of a table.
        #[arg(long)]
        json: bool,
        /// The PNG plot to write (default: dispersion.png, or
        /// dispersion-under-road.png with --under-road, in the current
        /// folder; with --json, no plot unless --out is given).
        #[arg(long, value_name = "FILE.png")]
        out: Option<PathBuf>,
    },
    /// Axle loads of every vehicle of every pass over the road alone (no soil).
    AxleLoads {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>-axle-loads).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing output folder.
        #[arg(long)]
        force: bool,
    },
    /// Run a scenario: vehicles over the road, wheel loads into the ground model.
    Run {
        /// Scenario file (TOML).
        scenario: PathBuf,
        /// Output folder (default: out/<scenario name>).
        #[arg(long)]
        out: Option<PathBuf>,
        /// Replace an existing output folder.
        #[arg(long)]
        force: bool,
        /// Compute in this one process (vehicles first, then the ground),
        /// without the co-simulation processes; one-way coupling only.
        #[arg(long)]
        in_process: bool,
        /// Print what would run (the processes, the files, the cost from
        /// `check`) and exit without running or writing anything.
        #[arg(long)]
        dry_run: bool,
        /// Continue an interrupted run into the same output folder: keep
        /// its finished passes, run the others (refused if the scenario or
        /// a vehicle file changed).
        #[arg(long)]
        resume: bool,
        /// Split the FD grid into N slabs along y, with the halos exchanged
        /// between them (the same receivers, peaks and snapshots bit for
        /// bit; `roadvib check --ranks N` gives the split). In a build with
        /// `--features mpi` the soil server runs as N MPI ranks under
        /// `mpirun -np N` (ROADVIB_MPIRUN replaces the launcher; --threads
        /// are shared among them); otherwise, and with --in-process, the
        /// slabs are threads of one process.
        #[arg(long, value_name = "N", default_value_t = 1)]
        soil_ranks: usize,
    },
    /// Rebuild the result files (tables, plots, report.md) of a finished run from its files.
    Report {
        /// Result folder of `roadvib run`.
        dir: PathBuf,
    },
    /// Put the PPVs of two or more runs side by side (ratios to the first).
    Compare {
        /// Result folders of `roadvib run` (2 or more; the first is the reference).
        #[arg(required = true, num_args = 2..)]
        dirs: Vec<PathBuf>,
        /// Output folder for compare.csv, compare.md and compare_ppv.png
        /// (without it the table is only printed).
        #[arg(long)]
        out: Option<PathBuf>,
    },
    /// Reproduce the seed study (validation pass, speed sweep, speed
    /// reducers, suspensions, contact variants, two-way coupling, the
    /// layered engine, grid convergence) and write the validation report.
    ///
    /// Each study runs through `roadvib run`; a study whose scenario is
    /// unchanged since an earlier `validate` with the same --out is reused,
    /// so an interrupted validate resumes where it stopped. The full plan
    /// takes hours on 2 cores (see README), --fast about 45 minutes.
    Validate(roadvib_study::cmd::ValidateArgs),
    /// The soil server process of a run (started by `roadvib run`).
    Soil {
        /// What the soil process does.
        #[command(subcommand)]
        what: SoilCommand,
    },
    /// A vehicle process of a run (started by `roadvib run`).
    Vehicle {
        /// What the vehicle process does.
        #[command(subcommand)]
        what: VehicleCommand,
    },
    /// Benchmarks.
    Bench {
        /// Which benchmark.
        #[command(subcommand)]
        what: BenchCommand,
    },
}

/// `roadvib soil ...`.
#[derive(Debug, Subcommand)]
pub enum SoilCommand {
    /// Serve coupling windows of a run until shut down.
    Serve {
        /// Scenario file whose `[soil]` and receivers to build.
        #[arg(long)]
        scenario: PathBuf,
        /// The run's token (iceoryx2 prefix and service names).
        #[arg(long)]
        run: String,
        /// Folder for flushed receivers (`<out>/<pass>/receivers.csv`).
        #[arg(long)]
        out: PathBuf,
        /// Worker threads of the kernel.
        #[arg(long)]
        threads: Option<usize>,
        /// Slabs of the FD grid along y, one thread each (1: not split).
        #[arg(long, default_value_t = 1, conflicts_with = "mpi")]
        ranks: usize,
        /// Run as one rank of an MPI job (`mpirun -np N roadvib soil serve
        /// --mpi ...`): the grid is split into the job's N slabs, rank 0
        /// serves the run and the others step their slabs for it; --threads
        /// are each rank's. Needs a roadvib built with `--features mpi`.
        #[arg(long)]
        mpi: bool,
        /// Process id of the orchestrator; the server stops if it dies.
        #[arg(long)]
        parent: Option<u32>,
    },
}

/// `roadvib vehicle ...`.
#[derive(Debug, Subcommand)]
pub enum VehicleCommand {
    /// Drive one vehicle of one pass against the run's soil server.
    Run {
        /// Scenario file.
        #[arg(long)]
        scenario: PathBuf,
        /// The run's token.
        #[arg(long)]
        run: String,
        /// Pass index (0-based, scenario order).
        #[arg(long)]
        pass: usize,
        /// Vehicle index within the pass (0-based).
        #[arg(long)]
        vehicle: usize,
        /// Vehicle id on the wire (unique in the run).
        #[arg(long)]
        id: u32,
        /// Folder for the vehicle's axle loads (`<out>/<pass>/`).
        #[arg(long)]
        out: PathBuf,
        /// Process id of the orchestrator; the vehicle stops if it dies.
        #[arg(long)]
        parent: Option<u32>,
    },
}

/// The benchmarks of `roadvib bench`.
#[derive(Debug, Subcommand)]
pub enum BenchCommand {
    /// Throughput of the soil kernel in Mcell-updates per second.
    Soil(cmd::bench::SoilBenchArgs),
}

/// Entry point of the `roadvib` binary.
pub fn main() -> ExitCode {
    let cli = Cli::parse();
    match dispatch(cli.command) {
        Ok(()) => ExitCode::SUCCESS,
        Err(e) => {
            eprintln!("error: {e}");
            ExitCode::from(e.exit_code())
        }
    }
}

fn dispatch(command: Command) -> Result<(), CliError> {
    match command {
        Command::Modes { vehicle, json } => cmd::modes::run(&vehicle, json),
        Command::Check {
            scenario,
            json,
            ranks,
        } => cmd::check::run(&scenario, json, ranks),
        Command::Dispersion {
            scenario,
            under_road,
            json,
            out,
        } => cmd::dispersion::run(&scenario, under_road, json, out),
        Command::AxleLoads {
            scenario,
            out,
            force,
        } => cmd::axle_loads::run(&scenario, out, force),
        Command::Run {
            scenario,
            out,
            force,
            in_process,
            dry_run,
            resume,
            soil_ranks,
        } => cmd::run::run(
            &scenario,
            out,
            cmd::run::RunOptions {
                force,
                in_process,
                dry_run,
                resume,
                soil_ranks,
            },
        ),
        Command::Report { dir } => cmd::report::run(&dir),
        Command::Compare { dirs, out } => cmd::compare::run(&dirs, out.as_deref()),
        Command::Validate(args) => roadvib_study::cmd::run(&args),
        Command::Soil {
            what:
                SoilCommand::Serve {
                    scenario,
                    run,
                    out,
                    threads,
                    ranks,
                    mpi,
                    parent,
                },
        } => {
            // under a launcher, the orchestrator is the launcher's parent
            match parent {
                Some(p) if mpi => roadvib::run::cosim::children::set_launched_by(p),
                Some(p) => roadvib::run::cosim::children::set_parent(p),
                None => {}
            }
            Ok(roadvib::run::cosim::soil_server::serve(
                &scenario,
                &run,
                &out,
                threads,
                (ranks, mpi),
            )?)
        }
        Command::Vehicle {
            what:
                VehicleCommand::Run {
                    scenario,
                    run,
                    pass,
                    vehicle,
                    id,
                    out,
                    parent,
                },
        } => {
            // An external-vehicle launch passes the parent in the environment.
            let env_parent = std::env::var("ROADVIB_PARENT_PID")
                .ok()
                .and_then(|s| s.parse().ok());
            if let Some(p) = parent.or(env_parent) {
                roadvib::run::cosim::children::set_parent(p);
            }
            Ok(roadvib::run::cosim::vehicle_proc::run(
                &scenario, &run, pass, vehicle, id, &out,
            )?)
        }
        Command::Bench {
            what: BenchCommand::Soil(args),
        } => cmd::bench::soil(&args),
    }
}
