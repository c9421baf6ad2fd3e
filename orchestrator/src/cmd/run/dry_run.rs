//! `roadvib run --dry-run`: what a run would start and write, and its cost
//! from `check` (one short kernel calibration); nothing runs, nothing is
//! written.

use crate::cmd::check::SoilDerived;
use crate::run::cosim::soil_mpi;
use crate::scenario::Scenario;
use std::path::Path;

/// Prints the dry run of `scn` into `target`: the processes, the passes,
/// the files and the cost.
pub(super) fn print(
    scn: &Scenario,
    scenario: &Path,
    target: &Path,
    (force, in_process, soil_ranks): (bool, bool, usize),
) {
    println!(
        "dry run of {} ({}): nothing is computed or written",
        scn.name,
        scenario.display()
    );
    processes(scn, in_process, soil_ranks);
    passes(scn);
    files(scn, target, force, in_process);
    cost(scn);
}

/// The processes a run starts, with the ground model's threads.
fn processes(scn: &Scenario, in_process: bool, soil_ranks: usize) {
    let threads = scn.file.simulation.threads.unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let slabs = format!("{soil_ranks} slabs of the FD grid along y");
    let soil = if soil_ranks > 1 && !in_process && soil_mpi::BUILT {
        format!(
            "the soil server as {soil_ranks} MPI ranks under `{}` ({slabs}, {} thread(s) each)",
            soil_mpi::launcher(soil_ranks).join(" "),
            (threads / soil_ranks).max(1)
        )
    } else if soil_ranks > 1 {
        format!("one `roadvib soil serve` for the whole run ({slabs}, one thread each)")
    } else {
        format!("one `roadvib soil serve` for the whole run ({threads} thread(s))")
    };
    if in_process {
        let ground = if soil_ranks > 1 {
            format!("{slabs}, one thread each")
        } else {
            format!("{threads} thread(s)")
        };
        println!("processes: this one (--in-process: vehicles first, then the ground, {ground})");
    } else {
        println!(
            "processes: {soil}, and per pass one `roadvib vehicle run` per vehicle (or its `command`)"
        );
    }
}

/// Each pass: its simulated time and its vehicles at their speeds.
fn passes(scn: &Scenario) {
    for pass in &scn.file.passes {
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
}

/// The files the run writes: the run's own, then each pass's.
fn files(scn: &Scenario, target: &Path, force: bool, in_process: bool) {
    let f = &scn.file;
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
    println!(
        "files in {}{}:",
        target.display(),
        match (target.exists(), force) {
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
}

/// The ground model's cost, from `check`.
fn cost(scn: &Scenario) {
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
            crate::run::memory::fmt_bytes(s.memory_bytes as f64),
            serde_json::to_string(&s.total_steps).unwrap_or_default(),
            s.cost.map_or(f64::NAN, |c| c.estimated_soil_wall_s),
            s.cost.map_or(f64::NAN, |c| c.calibration_mcells_per_s)
        ),
        Some(SoilDerived::LayeredFailed { .. }) | None => {}
    }
}
