//! The orchestrator's processes of a co-simulated run: the soil server and
//! the controller's connection to it ([`CosimSession`]), the vehicles of a pass
//! (started at the same time, waited for while the soil and Ctrl-C are
//! watched), their axle-load files joined, and what dead runs left behind.
//! The passes are sequenced by `crate::run` (its co-simulation backend).

use crate::io::axle_loads::JoinAxleLoadsError;
use crate::run::cosim::children::{ChildGuard, describe, log_tail};
use crate::run::cosim::external::{self, ExternalError};
use crate::run::cosim::soil_mpi;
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
    /// The soil server process (or its MPI launcher) could not be
    /// started.
    #[error("cannot start the {what}: {source}")]
    SpawnSoil {
        /// What was started ("soil server", or its launcher's command).
        what: String,
        /// Why it could not be.
        source: std::io::Error,
    },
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
    /// The vehicles' axle loads could not be joined.
    #[error(transparent)]
    AxleLoads(#[from] JoinAxleLoadsError),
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

/// The run's soil server and the controller's connection to it: the
/// processes that live for the whole co-simulated run.
pub struct CosimSession {
    /// The controller's endpoint (commands to the soil server).
    pub ctl: ControllerEndpoint,
    soil: ChildGuard,
    soil_log: PathBuf,
    /// Process id of the soil server (0 if unknown).
    pub soil_pid: u32,
}

impl CosimSession {
    /// Starts the soil server of `run` (its log `out/soil.log`, `threads`
    /// worker threads) and connects as the controller once it has built
    /// its model.
    pub fn start(
        scenario_path: &Path,
        out: &Path,
        (threads, ranks): (usize, usize),
        run: &RunConfig,
    ) -> Result<CosimSession, CosimError> {
        let soil_log = out.join("soil.log");
        let mut soil = spawn_soil(scenario_path, run.token(), out, (threads, ranks), &soil_log)?;
        let soil_pid = soil.pid().unwrap_or(0);
        let options = VehicleOptions {
            connect_timeout: Duration::from_millis(500),
            reply_timeout: Duration::from_secs(3600),
            ..VehicleOptions::default()
        };
        let ctl = loop {
            interrupted()?;
            if let Some(e) = soil_died(&mut soil, &soil_log) {
                return Err(e);
            }
            if let Ok(c) = ControllerEndpoint::connect(run, options.clone()) {
                break c;
            }
        };
        Ok(CosimSession {
            ctl,
            soil,
            soil_log,
            soil_pid,
        })
    }

    /// Waits until every vehicle of a pass has exited (see
    /// [`wait_vehicles`]), watching the soil server.
    pub fn wait_vehicles(
        &mut self,
        vehicles: &mut [(ChildGuard, PathBuf)],
        progress: Option<&mut crate::run::progress::Progress>,
    ) -> Result<Option<String>, CosimError> {
        let CosimSession {
            ctl,
            soil,
            soil_log,
            ..
        } = self;
        wait_vehicles(vehicles, ctl, progress, &mut || soil_died(soil, soil_log))
    }

    /// Tells the soil server to stop and gives it a few seconds to exit.
    pub fn shutdown(self) -> Result<(), CosimError> {
        let CosimSession {
            mut ctl, mut soil, ..
        } = self;
        command("shutdown", ctl.shutdown_soil())?;
        drop(ctl);
        let deadline = Instant::now() + Duration::from_secs(10);
        while soil.try_wait().is_none() && Instant::now() < deadline {
            std::thread::sleep(Duration::from_millis(20));
        }
        Ok(())
    }
}

/// The error of the soil server `soil` (its log `soil_log`) if it has exited.
fn soil_died(soil: &mut ChildGuard, soil_log: &Path) -> Option<CosimError> {
    soil.try_wait().map(|s| CosimError::SoilStopped {
        status: describe(&s),
        log_tail: log_tail(soil_log, 12),
    })
}

/// Starts the run's soil server (`roadvib soil serve`) with its log in
/// `soil_log`: one process, or (`ranks` > 1 in a build with MPI) the ranks
/// of an MPI job under the launcher, `threads` shared among them.
fn spawn_soil(
    scenario: &Path,
    token: &str,
    out: &Path,
    (threads, ranks): (usize, usize),
    soil_log: &Path,
) -> Result<ChildGuard, CosimError> {
    let mut args: Vec<String> = vec![
        "soil".into(),
        "serve".into(),
        "--scenario".into(),
        scenario.to_string_lossy().into_owned(),
        "--run".into(),
        token.to_owned(),
        "--out".into(),
        out.to_string_lossy().into_owned(),
    ];
    let what;
    let started = if ranks > 1 && soil_mpi::BUILT {
        args.extend([
            "--threads".into(),
            (threads / ranks).max(1).to_string(),
            "--mpi".into(),
        ]);
        let launcher = soil_mpi::launcher(ranks);
        what = format!("soil server's ranks (`{}`)", launcher.join(" "));
        ChildGuard::spawn_launched(&what, &launcher, &soil_mpi::launcher_env(), &args, soil_log)
    } else {
        args.extend([
            "--threads".into(),
            threads.to_string(),
            "--ranks".into(),
            ranks.to_string(),
        ]);
        what = "soil server".to_string();
        ChildGuard::spawn(&what, &args, soil_log)
    };
    started.map_err(|source| CosimError::SpawnSoil { what, source })
}

/// Starts vehicle `v` of pass `p` (the built-in `roadvib vehicle run`, or
/// the pass's external command) with its log in `pdir`.
pub fn spawn_vehicle(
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
    mut progress: Option<&mut crate::run::progress::Progress>,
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
pub fn command(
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
pub fn merge_axle_loads(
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
