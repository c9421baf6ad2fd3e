//! `roadvib validate`: runs the seed study (issue 8) and writes the
//! validation report.
//!
//! The study is a list of runs ([`plan`]) derived from the shipped
//! scenarios; each runs through `roadvib run` as a child process
//! ([`runner`]), or is reused when an earlier `validate` left a complete run
//! of the identical scenario. The report ([`report`]) is built from the
//! finished runs alone ([`data`]): no number in it is typed in, apart from
//! the paper's and physics.md's reference values it compares against.

pub mod data;
mod figures;
pub mod plan;
pub mod report;
pub mod runner;

use plan::{Grid, Plan};
use std::path::PathBuf;

/// What `roadvib validate` was asked to do.
#[derive(Debug, Clone)]
pub struct Options {
    /// Study folder (derived scenarios, runs, logs).
    pub out: PathBuf,
    /// The document to write; its figures go into `<stem>/` beside it.
    pub docs: PathBuf,
    /// Folder of the shipped scenarios.
    pub scenarios: PathBuf,
    /// The paper's Table 4 (CSV).
    pub table4: PathBuf,
    /// Full or fast plan.
    pub plan: Plan,
    /// Shipped or coarse grid.
    pub grid: Grid,
    /// Rerun studies even when a complete run of the same scenario exists.
    pub rerun: bool,
    /// Only these study ids (all when empty); the report needs all.
    pub only: Vec<String>,
}

/// Why `validate` failed.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    /// A study's scenario could not be derived (a shipped file is broken).
    #[error(transparent)]
    Plan(#[from] plan::PlanError),
    /// A study run failed.
    #[error(transparent)]
    Run(#[from] runner::RunError),
    /// A finished run could not be read.
    #[error(transparent)]
    Data(#[from] data::DataError),
    /// The report could not be written.
    #[error(transparent)]
    Report(#[from] report::ReportError),
    /// An unknown study id in `--only`.
    #[error("--only {0}: no such study (the studies: {1})")]
    UnknownStudy(String, String),
}

/// Runs the studies and writes the report; returns the files written.
pub fn validate(opts: &Options) -> Result<Vec<PathBuf>, ValidateError> {
    let exe = std::env::current_exe().map_err(|source| runner::RunError::Io {
        path: PathBuf::from("roadvib"),
        source,
    })?;
    let all = plan::studies(opts.plan);
    for id in &opts.only {
        if !all.iter().any(|s| &s.id == id) {
            let ids: Vec<&str> = all.iter().map(|s| s.id.as_str()).collect();
            return Err(ValidateError::UnknownStudy(id.clone(), ids.join(", ")));
        }
    }
    let selected: Vec<_> = all
        .iter()
        .filter(|s| opts.only.is_empty() || opts.only.contains(&s.id))
        .collect();
    // derive every scenario first: a broken shipped file fails before hours of runs
    let texts = selected
        .iter()
        .map(|s| plan::scenario_text(s, &opts.scenarios, opts.grid))
        .collect::<Result<Vec<_>, _>>()?;
    let mut finished = Vec::new();
    for (k, (study, text)) in selected.iter().zip(&texts).enumerate() {
        let files = runner::StudyFiles::of(&opts.out, &study.id);
        let earlier = if opts.rerun {
            None
        } else {
            runner::reusable(&files, text)
        };
        let reused = earlier.is_some();
        let stamp = match earlier {
            Some(stamp) => stamp,
            None => {
                eprintln!(
                    "study {}/{} {} ({}, {} engine): running, log {}",
                    k + 1,
                    selected.len(),
                    study.id,
                    study.what,
                    study.engine.as_str(),
                    files.log.display()
                );
                runner::run_study(&exe, &opts.out, study, text)?
            }
        };
        eprintln!(
            "study {}/{} {}: {} ({:.0} s, commit {})",
            k + 1,
            selected.len(),
            study.id,
            if reused { "reused" } else { "done" },
            stamp.wall_s,
            stamp.commit
        );
        finished.push((*study, stamp, reused));
    }
    if !opts.only.is_empty() {
        return Ok(Vec::new());
    }
    // read back only for the report: --only runs need no vehicle re-runs
    let results = finished
        .into_iter()
        .map(|(study, stamp, reused)| data::load(&opts.out, study, stamp, reused))
        .collect::<Result<Vec<_>, _>>()?;
    let paper = data::paper_table(&opts.table4)?;
    let inputs = report::Inputs {
        plan: opts.plan,
        grid: opts.grid,
        studies: &results,
        paper: &paper,
        dir: &opts.out,
        commit: runner::build_commit(),
        date_utc: runner::utc_now(),
    };
    Ok(report::write(&inputs, &opts.docs)?)
}
