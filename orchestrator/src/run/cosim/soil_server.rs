//! `roadvib soil serve`: the long-running soil process of a run.
//!
//! It builds the ground model once, then serves coupling windows over the
//! run's iceoryx2 services until told to shut down, its parent dies, or it
//! is interrupted. The endpoint's session decides when a window is
//! complete (every attached vehicle has sent its next window, and after a
//! reset or an armed barrier the expected number of vehicles has
//! attached); the server advances the ground by it and every vehicle gets
//! the surface motion under its wheels in its own reply.

use crate::run::cosim::children::parent_alive;
use crate::run::cosim::soil_mpi::{Rank, RankError, Role, SoilMpiError};
use crate::run::ground::{Ground, GroundError};
use crate::run::memory::MemoryError;
use crate::run::soil_pass::{FlushError, PassGround, PassStart, WindowError};
use crate::scenario::Scenario;
use crate::scenario::input::InputError;
use protocol::transport::{
    ReplyError, RunConfig, RunConfigError, ServeError, SoilCreateError, SoilEndpoint, SoilEvent,
    SoilOptions, WindowRound,
};
use protocol::wire::{ControlReply, MAX_WHEELS, WindowReply, control_kind, run_on_mode, status};
use soil::WheelLoad;
use std::path::{Path, PathBuf};
use std::time::{Duration, Instant};

/// Why the soil server stopped.
#[derive(Debug, thiserror::Error)]
pub enum SoilServeError {
    /// The scenario could not be read.
    #[error(transparent)]
    Scenario(#[from] InputError),
    /// The scenario has no `[soil]` table.
    #[error("{}: no [soil] table to serve", file.display())]
    NoSoil {
        /// The scenario file.
        file: PathBuf,
    },
    /// The scenario's grid is larger than the machine's memory.
    #[error("{}: {source}", file.display())]
    TooLarge {
        /// The scenario file.
        file: PathBuf,
        /// The sizes.
        source: MemoryError,
    },
    /// The ground model could not be built.
    #[error(transparent)]
    Ground(GroundError),
    /// `--run` is not a run token.
    #[error("soil serve: --run {token}: {source}")]
    Token {
        /// The token given.
        token: String,
        /// Why it is refused.
        source: RunConfigError,
    },
    /// The run's services could not be created.
    #[error("soil serve: {0}")]
    Endpoint(#[source] SoilCreateError),
    /// The orchestrator that started this process is gone.
    #[error("soil serve: the orchestrator died; stopping")]
    OrchestratorDied,
    /// The server's MPI job could not be joined.
    #[error(transparent)]
    Mpi(#[from] SoilMpiError),
    /// A rank's slab could not be built.
    #[error(transparent)]
    Rank(#[from] RankError),
    /// Waiting for or receiving requests failed.
    #[error("soil serve: {0}")]
    Wait(#[source] ServeError),
    /// A reply could not be sent.
    #[error("soil serve: reply: {0}")]
    Reply(#[source] ReplyError),
}

/// Why a command or a window of the pass being served failed (the
/// vehicle or the controller is told; the server goes on).
#[derive(Debug, thiserror::Error)]
enum PassError {
    /// The ground model failed to advance, or a snapshot after a window
    /// could not be written.
    #[error(transparent)]
    Window(#[from] WindowError),
    /// The pass index is not one of the scenario's passes.
    #[error("no pass {0}")]
    NoPass(usize),
    /// The pass's receivers, surface peaks or snapshots could not be
    /// written.
    #[error(transparent)]
    Flush(#[from] FlushError),
    /// `soil_timing.json` could not be written.
    #[error(transparent)]
    Timing(crate::io::soil_timing::SoilTimingError),
}

/// The soil server's state.
struct Server {
    /// The ground and the pass being served (from the last reset or armed
    /// barrier).
    soil: PassGround,
    out: PathBuf,
    window_s: f64,
    footprint: (f64, f64),
    /// Where the soil's time of the pass went.
    timing: Timing,
    scenario: Scenario,
}

/// Where the soil server's wall time of one pass went, s.
#[derive(Debug, Clone, Copy, Default)]
struct Timing {
    /// Windows advanced with vehicle loads.
    windows: u64,
    /// Advancing windows (kernel substeps and the surface motion).
    compute_s: f64,
    /// Between the end of a window and the moment every vehicle's next
    /// request was there: IPC round trip plus the vehicles' own step.
    wait_s: f64,
    /// When the last window was finished (its replies sent).
    last_end: Option<Instant>,
}

/// Runs the soil server for `scenario` on the run `token`; flushed receivers
/// go to `out/<pass name>/receivers.csv`. With `mpi`, this process is one
/// rank of an MPI job (the job's size is the rank count, `threads` are
/// each rank's): rank 0 serves, the others step their slabs for it.
pub fn serve(
    scenario: &Path,
    token: &str,
    out: &Path,
    threads: Option<usize>,
    (ranks, mpi): (usize, bool),
) -> Result<(), SoilServeError> {
    if !mpi {
        return serve_on(scenario, token, out, threads, (ranks, None));
    }
    // joined first, and MPI finalised only after the engine is gone
    let job = Rank::join()?;
    match serve_on(scenario, token, out, threads, (ranks, Some(&job))) {
        Ok(()) => Ok(()),
        // a rank that fails alone would leave the others waiting on it for
        // ever: the whole job ends, with this rank's error and exit code
        Err(e) => {
            let said = e.to_string();
            let orphaned = matches!(e, SoilServeError::OrchestratorDied);
            let code = crate::cli::CliError::from(e).exit_code();
            eprintln!("error: {said}");
            if orphaned {
                // no one is left to stop the launcher: it is asked to
                // stop the job itself first
                crate::run::cosim::children::stop_launcher();
            }
            job.abort(i32::from(code))
        }
    }
}

/// [`serve`] on one process, or as the rank `job` of an MPI job.
fn serve_on(
    scenario: &Path,
    token: &str,
    out: &Path,
    threads: Option<usize>,
    (ranks, job): (usize, Option<&Rank>),
) -> Result<(), SoilServeError> {
    let scn = Scenario::load(scenario)?;
    let spec = scn
        .file
        .soil
        .as_ref()
        .ok_or_else(|| SoilServeError::NoSoil {
            file: scenario.to_path_buf(),
        })?;
    let window_s = scn.file.simulation.window_s;
    let threads = threads.or(scn.file.simulation.threads).unwrap_or_else(|| {
        std::thread::available_parallelism()
            .map(|n| n.get())
            .unwrap_or(1)
    });
    let too_large = |e| match e {
        // A grid beyond the machine is the scenario's fault: name its file.
        GroundError::Memory(source) => SoilServeError::TooLarge {
            file: scenario.to_path_buf(),
            source,
        },
        e => SoilServeError::Ground(e),
    };
    let sim = match job {
        Some(rank) => {
            // the ranks are on this machine: rank 0 checks them all
            if rank.rank() == 0 {
                Ground::fits_on_slabs(spec, &scn.file.receivers, window_s, rank.size())
                    .map_err(too_large)?;
            }
            match rank.role(spec, &scn.file.receivers, window_s, threads)? {
                Role::Lead(engine) => {
                    eprintln!(
                        "soil: {} MPI ranks, the FD grid in slabs along y, {threads} thread(s) \
                         each",
                        rank.size()
                    );
                    Ground::from_engine(engine)
                }
                Role::Followed => return Ok(()),
            }
        }
        None => {
            Ground::build(spec, &scn.file.receivers, window_s, threads, ranks).map_err(too_large)?
        }
    };
    let run = RunConfig::new(token).map_err(|source| SoilServeError::Token {
        token: token.to_string(),
        source,
    })?;
    // The endpoint refuses windows of another length than the scenario's
    // (each would advance the ground by window_s whatever it says).
    let options = SoilOptions {
        window_length_s: Some(window_s),
        ..SoilOptions::default()
    };
    let mut endpoint = SoilEndpoint::new(&run, options).map_err(SoilServeError::Endpoint)?;
    let footprint = (spec.footprint_x_m, spec.footprint_y_m);
    let mut server = Server {
        soil: PassGround::new(sim),
        out: out.to_path_buf(),
        window_s,
        footprint,
        timing: Timing::default(),
        scenario: scn,
    };
    let mut events = Vec::new();
    while !endpoint.shutdown_requested() {
        if !parent_alive() {
            return Err(SoilServeError::OrchestratorDied);
        }
        events.clear();
        endpoint
            .wait_events(Duration::from_millis(200), &mut events)
            .map_err(SoilServeError::Wait)?;
        for ev in events.drain(..) {
            match ev {
                SoilEvent::Window(round) => server.advance(&mut endpoint, round)?,
                SoilEvent::Control(call) => server.control(&mut endpoint, call)?,
                SoilEvent::VehicleLost(v) => eprintln!(
                    "soil: vehicle {} of pass {} died after {} windows (resources cleaned: {})",
                    v.vehicle_id, v.pass_index, v.windows_served, v.cleaned
                ),
                SoilEvent::Rejected(r) => eprintln!(
                    "soil: rejected {} from vehicle {}: {}",
                    r.what, r.vehicle_id, r.message
                ),
            }
        }
    }
    Ok(())
}

impl Server {
    fn control(
        &mut self,
        endpoint: &mut SoilEndpoint,
        call: protocol::transport::ControlCall,
    ) -> Result<(), SoilServeError> {
        let req = *call.request();
        let mut reply_status = status::OK;
        let mut message = String::new();
        let mut reply = ControlReply::default();
        // Attach, detach and the barrier are the session's (the endpoint
        // carries them out on an OK reply, and tells an attaching vehicle
        // the soil's window length); the ground's part is here.
        match req.kind {
            control_kind::RESET_TO_REST => {
                self.begin_pass(req.pass_index as usize, PassStart::AtRest)
            }
            // A pass that continues the ground as the last one left it.
            control_kind::ARM_BARRIER => {
                self.begin_pass(req.pass_index as usize, PassStart::Continue)
            }
            control_kind::RUN_ON => {
                match self.run_on(req.run_on_mode, req.until_s, req.decay_threshold_m_s) {
                    Ok(v) => reply.max_surface_speed_m_s = v,
                    Err(e) => {
                        reply_status = status::SOLVER_ERROR;
                        message = e.to_string();
                    }
                }
            }
            control_kind::FLUSH_RECEIVERS => {
                if let Err(e) = self.flush(req.pass_index as usize) {
                    reply_status = status::SOLVER_ERROR;
                    message = e.to_string();
                }
            }
            _ => {}
        }
        reply.status = reply_status;
        reply.set_message(&message);
        reply.soil_time_s = self.soil.ground().time_s();
        endpoint
            .reply_control(call, &reply)
            .map_err(SoilServeError::Reply)
    }

    /// Starts serving pass `p` from `start`: its snapshot plan and fresh
    /// timing.
    fn begin_pass(&mut self, p: usize, start: PassStart) {
        self.timing = Timing::default();
        // An index beyond the passes begins none (and has no folder).
        let dir = self.pass_dir(p).unwrap_or_default();
        self.soil.begin(&self.scenario, &dir, p, start);
    }

    /// The folder of pass `p`, `out/<pass name>`, if the scenario has it.
    fn pass_dir(&self, p: usize) -> Option<PathBuf> {
        let pass = self.scenario.file.passes.get(p)?;
        Some(self.out.join(&pass.name))
    }

    /// Advances without loads; returns the largest receiver speed (m/s) of
    /// the last window.
    fn run_on(&mut self, mode: u32, until_s: f64, threshold: f64) -> Result<f64, PassError> {
        let mut last = f64::INFINITY;
        while self.soil.ground().time_s() + 0.5 * self.window_s < until_s {
            let ground = self.soil.ground();
            let before: Vec<usize> = ground.traces().iter().map(|t| t.time_s.len()).collect();
            self.soil.advance(&[], &[])?;
            last = self
                .soil
                .ground()
                .traces()
                .iter()
                .zip(&before)
                .flat_map(|(t, &b)| {
                    (b..t.time_s.len())
                        .map(move |i| (t.vx[i].powi(2) + t.vy[i].powi(2) + t.vz[i].powi(2)).sqrt())
                })
                .fold(0.0, f64::max);
            if mode == run_on_mode::UNTIL_DECAYED && last < threshold {
                break;
            }
        }
        Ok(if last.is_finite() { last } else { 0.0 })
    }

    fn flush(&mut self, pass: usize) -> Result<(), PassError> {
        let dir = self.pass_dir(pass).ok_or(PassError::NoPass(pass))?;
        // The peaks are the orchestrator's to read back from receivers.csv.
        self.soil.flush(pass, &dir)?;
        let t = self.timing;
        let (substeps, cells) = self
            .soil
            .ground()
            .plan()
            .map_or((1, 0), |p| (p.substeps_per_window, p.cells));
        crate::io::soil_timing::SoilTiming::of(t.windows, substeps, cells, t.compute_s, t.wait_s)
            .write(&dir.join(crate::io::soil_timing::FILE))
            .map_err(PassError::Timing)
    }

    /// Advances the ground by the window of `round` (the loads of every
    /// attached vehicle) and answers each vehicle with the surface motion
    /// under its wheels, or with a solver error.
    fn advance(
        &mut self,
        endpoint: &mut SoilEndpoint,
        round: WindowRound,
    ) -> Result<(), SoilServeError> {
        let mut start = Vec::new();
        let mut end = Vec::new();
        let mut points = Vec::new();
        for r in round.requests() {
            let n = (r.n_wheels as usize).min(MAX_WHEELS);
            for w in 0..n {
                let (a, b) = (r.wheels_start[w], r.wheels_end[w]);
                let wheel = soil::WheelId {
                    vehicle: r.header.vehicle_id,
                    wheel: w as u32,
                };
                start.push(self.load(wheel, a.x_m, a.y_m, a.force_n));
                end.push(self.load(wheel, b.x_m, b.y_m, b.force_n));
                points.push((b.x_m, b.y_m));
            }
        }
        let began = Instant::now();
        if let Some(last) = self.timing.last_end {
            self.timing.wait_s += began.duration_since(last).as_secs_f64();
        }
        let result = self.soil.advance(&start, &end);
        let motion = match &result {
            Ok(()) => {
                self.timing.windows += 1;
                self.soil.ground().surface_motion(&points)
            }
            Err(e) => {
                eprintln!("soil: window {} failed: {e}", round.index());
                Vec::new()
            }
        };
        let mut k = 0;
        let replies: Vec<WindowReply> = round
            .requests()
            .map(|r| {
                let n = (r.n_wheels as usize).min(MAX_WHEELS);
                let code = if result.is_ok() {
                    status::OK
                } else {
                    status::SOLVER_ERROR
                };
                let mut reply = WindowReply::for_request(r, code);
                if result.is_ok() {
                    for w in 0..n {
                        reply.surface[w].uz_m = motion[k + w].uz_m;
                        reply.surface[w].vz_m_s = motion[k + w].vz_m_s;
                    }
                }
                k += n;
                reply
            })
            .collect();
        endpoint
            .reply_round(round, &replies)
            .map_err(SoilServeError::Reply)?;
        let end = Instant::now();
        self.timing.compute_s += end.duration_since(began).as_secs_f64();
        self.timing.last_end = Some(end);
        Ok(())
    }

    fn load(&self, wheel: soil::WheelId, x_m: f64, y_m: f64, force_n: f64) -> WheelLoad {
        WheelLoad {
            wheel,
            x_m,
            y_m,
            force_n,
            footprint_x_m: self.footprint.0,
            footprint_y_m: self.footprint.1,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::error::Error;

    #[test]
    fn a_ground_error_of_the_soil_server_keeps_its_message_and_source() {
        let inner = || GroundError::Fd(soil::BuildError::Window { window_s: -1.0 });
        let e = SoilServeError::Ground(inner());
        assert_eq!(e.to_string(), inner().to_string());
        assert_eq!(
            e.source().map(|s| s.to_string()),
            Some("window_s = -1: must be a finite number > 0".to_string())
        );
    }
}
