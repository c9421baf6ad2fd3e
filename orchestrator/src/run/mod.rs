//! One run of a scenario's passes, whichever backend computes them: the
//! output folder (fresh or resumed), the passes in order
//! ([`sequence`]), `summary.json` and the reports, or the folder marked
//! incomplete when the run stops.
//!
//! The life cycle of a pass is one: [`sequence`] orders the passes and
//! marks and summarises each; [`soil_pass`] is the ground's half (reset or
//! continue, windows, snapshots, flush, peaks), run in this process by
//! [`in_process`] or in the soil server of a co-simulation, which
//! [`cosim`] drives. Beside them: [`ground`], the ground model over either
//! soil engine; [`passes`], the vehicles' passes computed in this process;
//! [`snapshots`], the field snapshots and VTK files of `[output]`; and
//! [`resume`], which passes of an interrupted run are finished.

pub mod cosim;
pub mod ground;
pub mod in_process;
pub mod memory;
pub mod open;
pub mod passes;
pub mod peaks;
pub mod progress;
pub mod resume;
pub mod sequence;
pub mod snapshots;
pub mod soil_pass;
pub mod summary;

use crate::io::output_dir::OutputError;
use crate::results::ResultsError;
use crate::results::summary::{IncompleteRun, PassSummary, SummaryError};
use crate::run::cosim::orchestrate::CosimError;
use crate::run::resume::ResumeError;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};
use std::time::Instant;

/// Why a run stopped.
#[derive(Debug, thiserror::Error)]
pub enum RunError {
    /// The output folder could not be opened.
    #[error(transparent)]
    Open(#[from] open::OpenError),
    /// A pass computed in this process failed.
    #[error(transparent)]
    InProcess(#[from] in_process::InProcessError),
    /// The co-simulation failed.
    #[error(transparent)]
    Cosim(#[from] CosimError),
    /// A pass folder could not be created.
    #[error("{}: {source}", path.display())]
    PassDir {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The peaks of a pass could not be read back from its receivers.
    #[error(transparent)]
    Peaks(#[from] crate::io::receivers::ReadReceiversError),
    /// The completion marker of a pass could not be written.
    #[error(transparent)]
    Marker(#[from] ResumeError),
    /// The soil plan could not be put into the summary.
    #[error("soil plan: {0}")]
    Plan(#[source] serde_json::Error),
    /// `summary.json` could not be written.
    #[error(transparent)]
    Summary(#[from] SummaryError),
    /// The reports and plots could not be written.
    #[error(transparent)]
    Results(#[from] ResultsError),
    /// The finished folder could not be put in place.
    #[error(transparent)]
    Finish(#[from] OutputError),
}

/// Which backend computes the passes.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum RunBackend {
    /// The co-simulation: a soil server and vehicle processes.
    Cosim,
    /// This process, vehicles first, then the ground (one-way coupling).
    InProcess,
}

/// A run to make.
#[derive(Debug, Clone, Copy)]
pub struct Request<'a> {
    /// The scenario, checked (it has a `[soil]` table and receivers).
    pub scn: &'a Scenario,
    /// The scenario file as given on the command line.
    pub scenario: &'a Path,
    /// The output folder.
    pub target: &'a Path,
    /// Replace an existing output folder.
    pub force: bool,
    /// Keep the finished passes of an interrupted run into `target`.
    pub resume: bool,
    /// The backend.
    pub mode: RunBackend,
    /// Worker threads of the ground model.
    pub threads: usize,
    /// Slabs of the FD grid along y, one thread each (1: not split).
    pub soil_ranks: usize,
    /// When the command started (before the scenario was read and
    /// checked): the start of the run's total wall time.
    pub started: Instant,
}

/// A run that went to its end.
#[derive(Debug, Clone)]
pub struct Finished {
    /// Its output folder.
    pub path: PathBuf,
    /// Passes that failed.
    pub failed: usize,
}

/// Makes the run `req`: every pass into `<target>/<pass>/`, then
/// `summary.json` and the reports. A run that stops leaves its folder
/// marked incomplete.
pub fn execute(req: &Request) -> Result<Finished, RunError> {
    let scn = req.scn;
    let spec = scn.file.soil.as_ref().expect("checked by the caller");
    let inputs = crate::run::resume::inputs_sha256(scn);
    let (dir, kept) = open::open_output(scn, req.target, req.force, req.resume, &inputs)?;
    let mut plan = serde_json::to_value(&scn.soil_plan).map_err(RunError::Plan)?;
    // the time stepping is derived from the plan's parts, not one of its
    // fields: summary.json keeps it beside them
    if let Some(p) = &scn.soil_plan {
        plan["time_stepping"] = serde_json::json!(p.time_stepping());
    }
    eprintln!("{}", crate::run::ground::describe(spec, &plan));
    let (passes, mode) = match compute(req, dir.path(), &kept, &inputs) {
        Ok(v) => v,
        Err(e) => {
            let reason = e.to_string();
            let _ = IncompleteRun::new(&scn.name, &reason).write(dir.path());
            // Best effort: the report of an unfinished run says so.
            let _ = crate::results::write_all(dir.path());
            let at = dir.abandon(&reason);
            eprintln!(
                "the unfinished results are in {} (marked incomplete)",
                at.display()
            );
            return Err(e);
        }
    };
    let facts = summary::RunFacts {
        request: req,
        mode,
        kept: kept.len(),
        inputs,
        plan,
        wall_s: req.started.elapsed().as_secs_f64(),
    };
    let summary = summary::run_summary(facts, passes);
    summary.write(dir.path())?;
    crate::results::write_all(dir.path())?;
    Ok(Finished {
        path: dir.finish()?,
        failed: summary.failed_passes,
    })
}

/// The passes of `req` into `out` on its backend, and the backend's mode.
fn compute(
    req: &Request,
    out: &Path,
    kept: &[f64],
    inputs: &str,
) -> Result<(Vec<PassSummary>, &'static str), RunError> {
    use sequence::{Backend, run_passes};
    let scn = req.scn;
    match req.mode {
        RunBackend::InProcess => {
            let mut backend = in_process::InProcess::new(scn, req.threads, req.soil_ranks)?;
            let passes = run_passes(scn, out, kept, inputs, &mut backend)?;
            Ok((passes, backend.mode()))
        }
        RunBackend::Cosim => {
            let mut backend =
                cosim::Cosim::start(scn, req.scenario, out, (req.threads, req.soil_ranks))?;
            let passes = run_passes(scn, out, kept, inputs, &mut backend)?;
            let mode = backend.mode();
            backend.finish()?;
            Ok((passes, mode))
        }
    }
}
