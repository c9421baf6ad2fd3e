//! `roadvib run <scenario.toml> [--out DIR]`: the vehicles of each pass over
//! the road, their wheel loads into the ground model, the ground velocities
//! at the receivers.
//!
//! By default the run is a co-simulation: a soil server process that lives
//! for the whole run and one process per vehicle, exchanging coupling
//! windows over iceoryx2 shared memory (`crate::run::cosim`). With
//! `--in-process` the same passes are computed in this process, vehicles
//! first, then the ground (one-way coupling only): the reference the
//! co-simulation must reproduce. This module checks the scenario and the
//! options, prints the dry run and the outcome; the run itself is
//! `crate::run`.

mod dry_run;

use crate::cli::CliError;
use crate::run::RunBackend;
use crate::scenario::input::InputError;
use crate::scenario::{Coupling, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// The switches of `roadvib run`.
#[derive(Debug, Clone, Copy, Default)]
pub struct RunOptions {
    /// Replace an existing output folder.
    pub force: bool,
    /// Compute in this process instead of the co-simulation.
    pub in_process: bool,
    /// Print what would run and exit.
    pub dry_run: bool,
    /// Keep the finished passes of an interrupted run into the same folder.
    pub resume: bool,
    /// Slabs of the FD grid along y (1: not split).
    pub soil_ranks: usize,
}

/// Refuses a `--soil-ranks` that the scenario's ground cannot take, before
/// anything starts: 0, a ground other than the FD grid, volume files (each
/// slab holds only its own planes), or more slabs than the grid allows.
fn check_soil_ranks(scn: &Scenario, ranks: usize) -> Result<(), CliError> {
    let bad = |why: String| Err(CliError::Usage(format!("--soil-ranks {ranks}: {why}")));
    if ranks == 0 {
        return bad("at least 1 is needed".into());
    }
    if ranks == 1 {
        return Ok(());
    }
    let spec = scn.file.soil.as_ref().expect("checked by the caller");
    if spec.engine != soil::Engine::Fd {
        return bad(
            "only the FD engine splits into slabs (the layered engine runs its frequencies in \
             parallel on one process); use --soil-ranks 1"
                .into(),
        );
    }
    if scn.file.output.vtk_volume {
        return bad(
            "[output] vtk_volume needs the whole grid on one process; use --soil-ranks 1 or \
             vtk_volume = false"
                .into(),
        );
    }
    match soil::split::check(
        spec,
        &scn.file.receivers,
        scn.file.simulation.window_s,
        ranks,
    ) {
        Ok(_) => Ok(()),
        Err(e) => bad(e.to_string()),
    }
}

/// Checks the scenario and runs every pass of it (`crate::run`), writing
/// `DIR/<pass>/receivers.csv`, `DIR/<pass>/axle_loads.csv` and
/// `DIR/summary.json`; a failed pass fails the command.
pub fn run(scenario: &Path, out: Option<PathBuf>, opts: RunOptions) -> Result<(), CliError> {
    let RunOptions {
        force,
        in_process,
        dry_run,
        resume,
        soil_ranks,
    } = opts;
    // The run's wall time counts reading and checking the scenario too.
    let started = Instant::now();
    let scn = Scenario::load(scenario)?;
    if scn.file.soil.is_none() {
        return Err(InputError::invalid(
            scenario,
            "no `[soil]` table: `roadvib run` needs a ground model (use `roadvib axle-loads` for the vehicles alone)",
        )
        .into());
    }
    if scn.file.receivers.is_empty() {
        return Err(InputError::invalid(
            scenario,
            "no `[[receiver]]`: `roadvib run` needs at least one receiver",
        )
        .into());
    }
    let report = crate::cmd::check::check(&scn, false);
    for w in &report.warnings {
        eprintln!("warning: {w}");
    }
    if let Some(first) = report.errors.first() {
        return Err(InputError::invalid(
            scenario,
            format!(
                "{first} ({} error(s) in all; see roadvib check)",
                report.errors.len()
            ),
        )
        .into());
    }
    if in_process
        && let Some(p) = scn
            .file
            .passes
            .iter()
            .find(|p| p.vehicles.iter().any(|v| v.command.is_some()))
    {
        return Err(CliError::Usage(format!(
            "pass {:?} has an external vehicle (`command`), which needs the co-simulation (run without --in-process)",
            p.name
        )));
    }
    if in_process
        && let Some(p) = scn
            .file
            .passes
            .iter()
            .find(|p| p.coupling == Coupling::TwoWay)
    {
        return Err(CliError::Usage(format!(
            "pass {:?} asks for two-way coupling, which needs the co-simulation (run without --in-process)",
            p.name
        )));
    }
    check_soil_ranks(&scn, soil_ranks)?;
    let target = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
    if dry_run {
        dry_run::print(&scn, scenario, &target, (force, in_process, soil_ranks));
        return Ok(());
    }
    let threads = scn.file.simulation.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let finished = crate::run::execute(&crate::run::Request {
        scn: &scn,
        scenario,
        target: &target,
        force,
        resume,
        mode: if in_process {
            RunBackend::InProcess
        } else {
            RunBackend::Cosim
        },
        threads,
        soil_ranks,
        started,
    })?;
    let path = finished.path;
    println!("wrote {}", path.display());
    if finished.failed > 0 {
        return Err(CliError::Failed(format!(
            "{} pass(es) failed; see {}",
            finished.failed,
            path.join("summary.json").display()
        )));
    }
    Ok(())
}
