//! The co-simulation backend (the default of `roadvib run`): a soil
//! server process for the whole run and, per pass, one process per
//! vehicle, exchanging coupling windows over iceoryx2 shared memory. The
//! orchestrator commands the soil server (reset or continue, flush) and
//! waits for the vehicles; the ground's part of each command is
//! [`crate::run::soil_pass`], run by the server.
//!
//! The processes are `roadvib` subcommands (`soil serve`:
//! [`soil_server`]; `vehicle run`: [`vehicle_proc`]; an outside vehicle's
//! command: [`external`]); the wire types and the transport are in the
//! `protocol` crate; [`orchestrate`] starts and sequences them. Children
//! run in their own process group (Ctrl-C reaches only the orchestrator,
//! which stops them in order) and watch their parent ([`children`]): a
//! child whose orchestrator died stops by itself.

pub mod children;
pub mod external;
pub mod orchestrate;
pub mod soil_mpi;
pub mod soil_server;
pub mod vehicle_proc;

use crate::io::soil_timing::SoilTiming;
use crate::results::summary::PassSummary;
use crate::run::RunError;

use crate::run::peaks::ReceiverPeaks;
use crate::run::sequence::{Backend, PassContext};
use crate::run::soil_pass::PassStart;
use crate::run::summary::PassOutcome;
use crate::scenario::Scenario;
use orchestrate::{CosimError, CosimSession, command};
use protocol::transport::{RunConfig, cleanup_run};
use std::path::Path;

/// The processes of a co-simulated run, stopped and their shared memory
/// released when dropped.
pub struct Cosim<'a> {
    scn: &'a Scenario,
    scenario_path: &'a Path,
    out: &'a Path,
    run: RunConfig,
    /// `None` once shut down.
    session: Option<CosimSession>,
    soil_pid: u32,
}

impl<'a> Cosim<'a> {
    /// Starts the soil server of `scn` (read from `scenario_path`, its
    /// `threads` worker threads) for passes written into `out`.
    pub fn start(
        scn: &'a Scenario,
        scenario_path: &'a Path,
        out: &'a Path,
        threads: (usize, usize),
    ) -> Result<Self, CosimError> {
        orchestrate::interrupt_flag();
        orchestrate::clean_stale_runs();
        let mut cosim = Cosim {
            scn,
            scenario_path,
            out,
            run: RunConfig::unique(),
            session: None,
            soil_pid: 0,
        };
        let session = CosimSession::start(scenario_path, out, threads, &cosim.run)?;
        cosim.soil_pid = session.soil_pid;
        cosim.session = Some(session);
        Ok(cosim)
    }

    /// Stops the soil server at the end of the run.
    pub fn finish(mut self) -> Result<(), CosimError> {
        match self.session.take() {
            Some(s) => s.shutdown(),
            None => Ok(()),
        }
    }

    /// Computes one pass: its vehicles as processes against the soil
    /// server. Returns the first vehicle's failure.
    fn pass(&mut self, ctx: &PassContext) -> Result<Option<String>, CosimError> {
        let (scn, p, pass) = (self.scn, ctx.index, ctx.pass);
        let s = self.session.as_mut().expect("running until finished");
        // The pass's first window waits until all its vehicles attached.
        let n = pass.vehicles.len() as u32;
        match ctx.start {
            PassStart::Continue => command("arm-barrier", s.ctl.arm_barrier(p as u32, n))?,
            PassStart::AtRest => command("reset-to-rest", s.ctl.reset_to_rest(p as u32, n))?,
        };
        let facts = external::RunFacts {
            token: self.run.token(),
            out: self.out,
            scenario: self.scenario_path,
            soil: external::SoilServer {
                node_id: s.ctl.soil_node_id(),
                pid: self.soil_pid,
            },
        };
        let mut vehicles = (0..pass.vehicles.len())
            .map(|v| orchestrate::spawn_vehicle(scn, &facts, p, v, ctx.dir))
            .collect::<Result<Vec<_>, _>>()?;
        // Wait for the pass's vehicles, watching the soil and Ctrl-C.
        let mut progress = scn
            .soil_plan
            .as_ref()
            .map(|plan| ctx.progress(plan.dt_s, plan.cells));
        let failure = s.wait_vehicles(&mut vehicles, progress.as_mut())?;
        if failure.is_none() {
            command("flush-receivers", s.ctl.flush_receivers(p as u32))?;
            orchestrate::merge_axle_loads(scn, pass, ctx.dir)?;
        }
        Ok(failure)
    }
}

impl Drop for Cosim<'_> {
    fn drop(&mut self) {
        // The children first (their guards kill them), then what a crashed
        // child may have left in shared memory and in the run's folder.
        drop(self.session.take());
        let _ = cleanup_run(&self.run);
    }
}

impl Backend for Cosim<'_> {
    fn mode(&self) -> &'static str {
        "co-simulation"
    }

    fn run_pass(&mut self, ctx: &PassContext) -> Result<PassOutcome, RunError> {
        Ok(match self.pass(ctx)? {
            Some(failure) => PassOutcome::Failed(failure),
            // The traces are the soil server's: its receivers.csv is all
            // this process sees of them.
            None => PassOutcome::Done(ReceiverPeaks::read_csv(
                &ctx.dir.join(crate::io::receivers::FILE),
            )?),
        })
    }

    fn annotate(&self, summary: &mut PassSummary, dir: &Path) {
        summary.soil_pid = Some(self.soil_pid);
        // The soil server's account of the pass: kernel time against the
        // time it waited for the vehicles' next windows (the coupling cost).
        summary.timing = SoilTiming::read(&dir.join(crate::io::soil_timing::FILE));
    }
}
