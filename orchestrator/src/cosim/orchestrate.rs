//! The orchestrator's side of a co-simulated run: start the soil server,
//! run the passes (their vehicles as processes, at the same time), collect
//! the files, stop everything and release the shared memory.

use crate::cosim::children::{ChildGuard, describe, log_tail};
use crate::cosim::external::{self, ExternalError};
use crate::io::axle_loads::JoinAxleLoadsError;
use crate::resume::ResumeError;
use crate::scenario::Scenario;
use protocol::transport::{
    ControllerEndpoint, ExchangeError, RunConfig, VehicleOptions, cleanup_run,
};
use protocol::wire::ControlReply;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

/// Why a co-simulated run stopped.
#[derive(Debug, thiserror::Error)]
pub enum CosimError {
    /// Stopped by Ctrl-C or SIGTERM.
    #[error("interrupted")]
    Interrupted,
    /// The soil server process exited during the run.
    #[error("the soil server stopped ({status}):\n{log_tail}")]
    SoilStopped {
        /// How it exited.
        status: String,
        /// The end of its log.
        log_tail: String,
    },
    /// The soil server process could not be started.
    #[error("cannot start the soil server: {0}")]
    SpawnSoil(#[source] std::io::Error),
    /// A vehicle process could not be started.
    #[error("cannot start vehicle {vehicle}: {source}")]
    SpawnVehicle {
        /// The vehicle.
        vehicle: String,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// An external vehicle could not be prepared.
    #[error(transparent)]
    External(#[from] ExternalError),
    /// A command to the soil server failed or was refused.
    #[error("soil server, command {command}: {source}")]
    Command {
        /// The command.
        command: &'static str,
        /// The exchange's reason.
        source: ExchangeError,
    },
    /// A pass folder could not be created.
    #[error("{}: {source}", path.display())]
    PassDir {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The vehicles' axle loads could not be joined.
    #[error(transparent)]
    AxleLoads(#[from] JoinAxleLoadsError),
    /// The completion marker of a pass could not be written.
    #[error(transparent)]
    Marker(#[from] ResumeError),
}

/// What became of one pass.
#[derive(Debug, Clone)]
pub struct PassOutcome {
    /// Pass name.
    pub name: String,
    /// `None` when the pass ran to its end; the reason it failed otherwise.
    pub error: Option<String>,
    /// Wall time of the pass, s.
    pub wall_s: f64,
}

/// Facts about the whole co-simulated run.
#[derive(Debug, Clone)]
pub struct RunOutcome {
    /// Per pass, in order.
    pub passes: Vec<PassOutcome>,
    /// Process id of the soil server (the same for every pass).
    pub soil_pid: u32,
    /// The run's iceoryx2 token.
    pub token: String,
}

/// Set by Ctrl-C / SIGTERM; checked by the waiting loops.
pub fn interrupt_flag() -> Arc<AtomicBool> {
    static FLAG: std::sync::OnceLock<Arc<AtomicBool>> = std::sync::OnceLock::new();
    FLAG.get_or_init(|| {
        let flag = Arc::new(AtomicBool::new(false));
        let f = flag.clone();
        // If a handler cannot be installed (already set by an embedding
        // program), Ctrl-C keeps its default behaviour.
        let _ = ctrlc::set_handler(move || f.store(true, Ordering::SeqCst));
        flag
    })
    .clone()
}

fn interrupted() -> Result<(), CosimError> {
    if interrupt_flag().load(Ordering::SeqCst) {
        Err(CosimError::Interrupted)
    } else {
        Ok(())
    }
}

/// Runs every pass of `scn` as a co-simulation, writing the pass folders
/// into `out`, except the first `kept.len()` passes, kept from an
/// interrupted run (their wall times in s); `inputs` is the inputs hash
/// each finished pass's completion marker records (`crate::resume`).
pub fn run(
    scn: &Scenario,
    scenario_path: &Path,
    out: &Path,
    threads: usize,
    kept: &[f64],
    inputs: &str,
) -> Result<RunOutcome, CosimError> {
    interrupt_flag();
    clean_stale_runs();
    let run = RunConfig::unique();
    let result = run_inner(scn, scenario_path, out, threads, &run, (kept, inputs));
    // The children are gone (their guards dropped); release what a crashed
    // child may have left in shared memory and in the run's folder.
    let _ = cleanup_run(&run);
    result
}

fn run_inner(
    scn: &Scenario,
    scenario_path: &Path,
    out: &Path,
    threads: usize,
    run: &RunConfig,
    (kept, inputs): (&[f64], &str),
) -> Result<RunOutcome, CosimError> {
    let token = run.token().to_string();
    let soil_log = out.join("soil.log");
    let mut soil = spawn_soil(scenario_path, &token, out, threads, &soil_log)?;
    let soil_pid = soil.pid().unwrap_or(0);
    let soil_died = |soil: &mut ChildGuard| -> Option<CosimError> {
        soil.try_wait().map(|s| CosimError::SoilStopped {
            status: describe(&s),
            log_tail: log_tail(&soil_log, 12),
        })
    };

    // Connect as the controller once the soil has built its model.
    let options = VehicleOptions {
        connect_timeout: Duration::from_millis(500),
        reply_timeout: Duration::from_secs(3600),
        ..VehicleOptions::default()
    };
    let mut ctl = loop {
        interrupted()?;
        if let Some(e) = soil_died(&mut soil) {
            return Err(e);
        }
        if let Ok(c) = ControllerEndpoint::connect(run, options.clone()) {
            break c;
        }
    };
    let mut passes = Vec::new();
    let durations: Vec<f64> = scn
        .file
        .passes
        .iter()
        .map(|pass| crate::passes::duration_of(scn, pass))
        .collect();
    for (p, pass) in scn.file.passes.iter().enumerate() {
        if let Some(&wall_s) = kept.get(p) {
            passes.push(PassOutcome {
                name: pass.name.clone(),
                error: None,
                wall_s,
            });
            continue;
        }
        let t0 = Instant::now();
        // The pass's first window waits until all its vehicles attached.
        let n = pass.vehicles.len() as u32;
        if pass.continue_previous && p > 0 {
            command("arm-barrier", ctl.arm_barrier(p as u32, n))?;
        } else {
            command("reset-to-rest", ctl.reset_to_rest(p as u32, n))?;
        }
        let pdir = out.join(&pass.name);
        std::fs::create_dir_all(&pdir).map_err(|source| CosimError::PassDir {
            path: pdir.clone(),
            source,
        })?;
        let facts = external::RunFacts {
            token: &token,
            out,
            scenario: scenario_path,
            soil_node_id: ctl.soil_node_id(),
            soil_pid,
        };
        let mut vehicles = (0..pass.vehicles.len())
            .map(|v| spawn_vehicle(scn, &facts, p, v, &pdir))
            .collect::<Result<Vec<_>, _>>()?;
        // Wait for the pass's vehicles, watching the soil and Ctrl-C.
        let mut progress = scn.soil_plan.as_ref().map(|plan| {
            crate::progress::Progress::in_run(
                &pass.name,
                crate::passes::duration_of(scn, pass),
                plan.dt_s,
                plan.cells,
                crate::progress::RunShare::of(p, &durations),
            )
        });
        let error = wait_vehicles(&mut vehicles, &mut ctl, progress.as_mut(), &mut || {
            soil_died(&mut soil)
        })?;
        if error.is_none() {
            command("flush-receivers", ctl.flush_receivers(p as u32))?;
            merge_axle_loads(scn, pass, &pdir)?;
            // Last: the marker that lets `--resume` keep this pass.
            crate::resume::write_marker(&pdir, p, &pass.name, inputs, t0.elapsed().as_secs_f64())?;
        }
        if let Some(e) = &error {
            crate::progress::log_line(&format!("pass {}: FAILED: {e}", pass.name));
        }
        passes.push(PassOutcome {
            name: pass.name.clone(),
            error,
            wall_s: t0.elapsed().as_secs_f64(),
        });
    }
    command("shutdown", ctl.shutdown_soil())?;
    drop(ctl);
    let deadline = Instant::now() + Duration::from_secs(10);
    while soil.try_wait().is_none() && Instant::now() < deadline {
        std::thread::sleep(Duration::from_millis(20));
    }
    Ok(RunOutcome {
        passes,
        soil_pid,
        token,
    })
}

/// Starts the run's soil server (`roadvib soil serve`) with its log in
/// `soil_log`.
fn spawn_soil(
    scenario: &Path,
    token: &str,
    out: &Path,
    threads: usize,
    soil_log: &Path,
) -> Result<ChildGuard, CosimError> {
    ChildGuard::spawn(
        "soil server",
        &[
            "soil".into(),
            "serve".into(),
            "--scenario".into(),
            scenario.to_string_lossy().into_owned(),
            "--run".into(),
            token.to_owned(),
            "--out".into(),
            out.to_string_lossy().into_owned(),
            "--threads".into(),
            threads.to_string(),
        ],
        soil_log,
    )
    .map_err(CosimError::SpawnSoil)
}

/// Starts vehicle `v` of pass `p` (the built-in `roadvib vehicle run`, or
/// the pass's external command) with its log in `pdir`.
fn spawn_vehicle(
    scn: &Scenario,
    facts: &external::RunFacts,
    p: usize,
    v: usize,
    pdir: &Path,
) -> Result<(ChildGuard, PathBuf), CosimError> {
    let pass = &scn.file.passes[p];
    let pv = &pass.vehicles[v];
    let name = scn.vehicle_name(pv);
    let id = (p * 64 + v + 1) as u32;
    let log = pdir.join(format!("vehicle.{name}.log"));
    let what = format!("vehicle {name} of pass {}", pass.name);
    let child = match &pv.command {
        None => ChildGuard::spawn(
            &what,
            &[
                "vehicle".into(),
                "run".into(),
                "--scenario".into(),
                facts.scenario.to_string_lossy().into_owned(),
                "--run".into(),
                facts.token.to_owned(),
                "--pass".into(),
                p.to_string(),
                "--vehicle".into(),
                v.to_string(),
                "--id".into(),
                id.to_string(),
                "--out".into(),
                facts.out.to_string_lossy().into_owned(),
            ],
            &log,
        ),
        Some(argv) => {
            let values = external::placeholders(scn, p, v, id, facts);
            let argv: Vec<String> = argv
                .iter()
                .map(|a| {
                    values.iter().fold(a.clone(), |acc, (k, val)| {
                        acc.replace(&format!("{{{k}}}"), val)
                    })
                })
                .collect();
            let ext = external::prepare(scn, p, v, id, facts)?;
            ChildGuard::spawn_external(&what, &argv, &ext.env, &log)
        }
    }
    .map_err(|source| CosimError::SpawnVehicle {
        vehicle: name,
        source,
    })?;
    Ok((child, log))
}

/// Waits until every vehicle of a pass has exited, showing `progress`
/// from the soil's time, failing at once when Ctrl-C was pressed or
/// `soil_died` says the soil is gone. Returns the first vehicle's failure.
fn wait_vehicles(
    vehicles: &mut [(ChildGuard, PathBuf)],
    ctl: &mut ControllerEndpoint,
    mut progress: Option<&mut crate::progress::Progress>,
    soil_died: &mut dyn FnMut() -> Option<CosimError>,
) -> Result<Option<String>, CosimError> {
    let mut error = None;
    let mut running = vehicles.len();
    let pass_start_s = ctl_time(ctl)?;
    let mut last_ping = Instant::now();
    while running > 0 {
        interrupted()?;
        if let Some(e) = soil_died() {
            return Err(e);
        }
        // The soil answers a ping between two windows, so asking costs
        // it nothing measurable; ask only when the display wants it.
        if let Some(p) = progress.as_deref_mut()
            && last_ping.elapsed() >= PROGRESS_PING
            && p.wants_update(PROGRESS_PING)
        {
            last_ping = Instant::now();
            p.update(ctl_time(ctl)? - pass_start_s);
        }
        for (child, log) in vehicles.iter_mut() {
            if let Some(s) = child.try_wait() {
                running -= 1;
                if !s.success() && error.is_none() {
                    error = Some(format!(
                        "{} failed ({}): {}",
                        child.what,
                        describe(&s),
                        log_tail(log, 4)
                    ));
                }
            }
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    if let Some(p) = progress {
        p.update(ctl_time(ctl)? - pass_start_s);
        p.finish();
    }
    Ok(error)
}

/// How often the orchestrator asks the soil for its time to show progress.
const PROGRESS_PING: Duration = Duration::from_millis(500);

/// The reply to the controller's command `what`; a failed exchange or a
/// refusal is an error.
fn command(
    what: &'static str,
    reply: Result<ControlReply, ExchangeError>,
) -> Result<ControlReply, CosimError> {
    reply.map_err(|source| CosimError::Command {
        command: what,
        source,
    })
}

/// The soil's simulated time since its last reset (s), from a ping.
fn ctl_time(ctl: &mut ControllerEndpoint) -> Result<f64, CosimError> {
    Ok(command("ping", ctl.ping())?.soil_time_s)
}

/// Removes what earlier runs left behind when their orchestrator died
/// without cleaning up (a `kill -9`): a run token starts with its
/// orchestrator's process id in hex, and a run whose orchestrator is gone
/// is stale. `cleanup_run` itself refuses while any node of the run lives.
pub fn clean_stale_runs() {
    let Ok(entries) = std::fs::read_dir(protocol::transport::DEFAULT_BASE_DIR) else {
        return;
    };
    for e in entries.flatten() {
        let token = e.file_name().to_string_lossy().into_owned();
        let Some(pid) = token
            .split('-')
            .next()
            .and_then(|h| u32::from_str_radix(h, 16).ok())
        else {
            continue;
        };
        if pid == std::process::id() || Path::new(&format!("/proc/{pid}")).exists() {
            continue;
        }
        if let Ok(run) = RunConfig::new(&token)
            && let Err(e) = cleanup_run(&run)
        {
            eprintln!("note: cannot clean the stale run {token}: {e}");
        }
    }
}

/// Joins the vehicles' `axle_loads.<name>.csv` into the pass's
/// `axle_loads.csv` (the same columns as `roadvib axle-loads`); writes none
/// when no vehicle of the pass wrote its part (an external vehicle need
/// not).
fn merge_axle_loads(
    scn: &Scenario,
    pass: &crate::scenario::PassSpec,
    pdir: &Path,
) -> Result<(), JoinAxleLoadsError> {
    let vehicles: Vec<(String, bool)> = pass
        .vehicles
        .iter()
        .map(|pv| (scn.vehicle_name(pv), pv.command.is_some()))
        .collect();
    crate::io::axle_loads::join_vehicle_parts(pdir, &vehicles).map(|_| ())
}
