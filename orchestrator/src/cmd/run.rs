//! `roadvib run <scenario.toml> [--out DIR]`: the vehicles of each pass over
//! the road, their wheel loads into the ground model, the ground velocities
//! at the receivers.
//!
//! By default the run is a co-simulation: a soil server process that lives
//! for the whole run and one process per vehicle, exchanging coupling
//! windows over iceoryx2 shared memory (`crate::cosim`). With
//! `--in-process` the same passes are computed in this process, vehicles
//! first, then the ground (one-way coupling only): the reference the
//! co-simulation must reproduce. This module checks the scenario and the
//! options, prints the dry run and the outcome; the run itself is
//! `crate::run`.

use crate::cli::CliError;
use crate::cmd::check::SoilDerived;
use crate::run::RunBackend;
use crate::scenario::input::InputError;
use crate::scenario::{Coupling, Scenario};
use std::path::{Path, PathBuf};
use std::time::Instant;

/// `--dry-run`: what a run of `scn` into `target` would start and write,
/// and its cost from `check` (one short kernel calibration); nothing runs,
/// nothing is written.
fn print_dry_run(scn: &Scenario, scenario: &Path, target: &Path, force: bool, in_process: bool) {
    let f = &scn.file;
    let threads = f.simulation.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    println!(
        "dry run of {} ({}): nothing is computed or written",
        scn.name,
        scenario.display()
    );
    if in_process {
        println!(
            "processes: this one (--in-process: vehicles first, then the ground, {threads} thread(s))"
        );
    } else {
        println!(
            "processes: one `roadvib soil serve` for the whole run ({threads} thread(s)), and per pass one `roadvib vehicle run` per vehicle (or its `command`)"
        );
    }
    let fd = f
        .soil
        .as_ref()
        .is_some_and(|s| s.engine == soil::Engine::Fd);
    let snapshots = fd
        && (f.output.snapshots > 0
            || f.output
                .snapshot_times_s
                .as_ref()
                .is_some_and(|t| !t.is_empty()));
    for pass in &f.passes {
        let vehicles: Vec<String> = pass
            .vehicles
            .iter()
            .map(|pv| format!("{} at {} km/h", scn.vehicle_name(pv), pv.speed_kmh))
            .collect();
        println!(
            "  pass {}: {:.2} s simulated, {}",
            pass.name,
            crate::run::passes::duration_of(scn, pass),
            vehicles.join(", ")
        );
    }
    let exists = target.exists();
    println!(
        "files in {}{}:",
        target.display(),
        match (exists, force) {
            (false, _) => "",
            (true, true) => " (exists: --force would replace it)",
            (true, false) => " (exists: the run would refuse it without --force)",
        }
    );
    println!(
        "  summary.json, report.md, ppv_vs_distance.png{}",
        if in_process { "" } else { ", soil.log" }
    );
    for pass in &f.passes {
        let mut files = vec![
            "receivers.csv",
            "axle_loads.csv",
            "ppv.csv",
            "attenuation.json",
            "spectra.csv",
            "third_octaves.csv",
            "assessment.json",
        ];
        if fd {
            files.push("surface_peaks.csv");
        }
        if snapshots {
            files.push("surface_snapshots.csv");
        }
        if !in_process {
            files.push("soil_timing.json");
        }
        let mut line = files.join(", ");
        if !in_process {
            for pv in &pass.vehicles {
                line.push_str(&format!(", vehicle.{}.log", scn.vehicle_name(pv)));
            }
        }
        if f.output.vtk && fd {
            line.push_str(", vtk/");
        }
        println!("  {}/: {line}, plots (*.png)", pass.name);
    }
    let report = crate::cmd::check::check(scn, true);
    match &report.derived.soil {
        Some(SoilDerived::Layered(s)) => println!(
            "cost: layered engine, about {} frequencies per pass, estimated ground wall time {:.1} s per pass",
            s.frequencies,
            s.cost.estimated_soil_wall_s.unwrap_or(f64::NAN)
        ),
        Some(SoilDerived::Fd(s)) => println!(
            "cost: {} cells, {} of memory, {} steps in all, estimated ground wall time {:.0} s (kernel calibrated at {:.1} Mcell/s here)",
            s.cells,
            crate::memory::fmt_bytes(s.memory_bytes as f64),
            serde_json::to_string(&s.total_steps).unwrap_or_default(),
            s.cost.map_or(f64::NAN, |c| c.estimated_soil_wall_s),
            s.cost.map_or(f64::NAN, |c| c.calibration_mcells_per_s)
        ),
        Some(SoilDerived::LayeredFailed { .. }) | None => {}
    }
}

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
    let target = out.unwrap_or_else(|| PathBuf::from("out").join(&scn.name));
    if dry_run {
        print_dry_run(&scn, scenario, &target, force, in_process);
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
