//! The output folder of a run: a fresh one, or with `--resume` the folder
//! of an interrupted run with the passes it finished.

use crate::io::output_dir::{OutputDir, OutputError};
use crate::run::resume::ResumeError;
use crate::scenario::Scenario;
use std::path::Path;

/// Why the output folder of a run could not be opened.
#[derive(Debug, thiserror::Error)]
pub enum OpenError {
    /// The folder could not be created or adopted.
    #[error(transparent)]
    Output(#[from] OutputError),
    /// The interrupted run cannot be resumed.
    #[error(transparent)]
    Resume(#[from] ResumeError),
}

/// The output folder of a run into `target` and the wall times (s) of the
/// passes kept from an interrupted run (`resume`; the first `kept.len()`
/// passes, computed from the same `inputs` hash).
pub fn open_output(
    scn: &Scenario,
    target: &Path,
    force: bool,
    resume: bool,
    inputs: &str,
) -> Result<(OutputDir, Vec<f64>), OpenError> {
    if !resume {
        return Ok((OutputDir::create(target, force)?, Vec::new()));
    }
    let Some(attempt) = crate::run::resume::find_attempt(target) else {
        eprintln!(
            "note: --resume: no interrupted run into {} to resume; running every pass",
            target.display()
        );
        return Ok((OutputDir::create(target, force)?, Vec::new()));
    };
    // Judge the attempt where it lies: a refusal leaves it untouched.
    let kept = crate::run::resume::kept_passes(scn, &attempt, inputs)?;
    let dir = OutputDir::adopt(target, &attempt, force)?;
    crate::run::resume::prune(dir.path(), scn, kept.first())?;
    let names: Vec<&str> = scn.file.passes[..kept.first()]
        .iter()
        .map(|p| p.name.as_str())
        .collect();
    eprintln!(
        "resuming the interrupted run in {}: {} of {} passes finished and kept ({}), running the rest",
        attempt.display(),
        kept.first(),
        scn.file.passes.len(),
        if names.is_empty() {
            "none".to_string()
        } else {
            names.join(", ")
        }
    );
    Ok((dir, kept.wall_s))
}
