//! roadvib-study: the seed study behind `roadvib validate`, which runs it
//! and writes the validation report.
//!
//! The study is a list of runs ([`plan`]) derived from the shipped
//! scenarios; each runs through `roadvib run` as a child process
//! ([`runner`]), or is reused when an earlier `validate` left a complete run
//! of the identical scenario. The report ([`report`]) is built from the
//! finished runs alone ([`data`]): no number in it is typed in, apart from
//! the paper's and physics.md's reference values it compares against.

pub mod archive;
pub mod cmd;
pub mod data;
mod figures;
pub mod fresh;
pub mod plan;
pub mod report;
pub mod runner;

use plan::{StudyGrid, StudyPlan};
use runner::{Source, Stamp, StudyFiles};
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
    pub plan: StudyPlan,
    /// Shipped or coarse grid.
    pub grid: StudyGrid,
    /// Rerun studies even when a complete run of the same scenario exists.
    pub rerun: bool,
    /// The archive of finished shipped-grid studies ([`archive`]), or none.
    pub archive: Option<PathBuf>,
    /// Only these study ids (all when empty); the report needs all.
    pub only: Vec<String>,
    /// Studies run at once (at least 1), each its own `roadvib run`.
    pub jobs: usize,
}

/// Why `validate` failed.
#[derive(Debug, thiserror::Error)]
pub enum ValidateError {
    /// A study's scenario could not be derived (a shipped file is broken).
    #[error(transparent)]
    Plan(#[from] plan::PlanError),
    /// A study run failed.
    #[error(transparent)]
    Run(#[from] runner::StudyRunError),
    /// A finished run could not be read.
    #[error(transparent)]
    Data(#[from] data::DataError),
    /// The archive could not be read or written.
    #[error(transparent)]
    Archive(#[from] archive::StudyArchiveError),
    /// The report could not be written.
    #[error(transparent)]
    Report(#[from] report::ReportError),
    /// An unknown study id in `--only`.
    #[error("--only {0}: no such study (the studies: {1})")]
    UnknownStudy(String, String),
}

/// Runs the studies and writes the report; returns the files written.
pub fn validate(opts: &Options) -> Result<Vec<PathBuf>, ValidateError> {
    let exe = std::env::current_exe().map_err(|source| runner::StudyRunError::Io {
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
    let batch = Batch::new(opts, &all)?;
    let (mut done, pending) = batch.standing()?;
    batch.run(&exe, batch.longest_first(pending), &mut done)?;
    let finished: Vec<_> = batch
        .selected
        .iter()
        .zip(done)
        .map(|(study, d)| {
            let (stamp, source) = d.expect("every study stands, was restored or ran");
            (*study, stamp, source)
        })
        .collect();
    if !opts.only.is_empty() {
        return Ok(Vec::new());
    }
    // read back only for the report: --only runs need no vehicle re-runs
    let results = finished
        .into_iter()
        .map(|(study, stamp, source)| data::load(&opts.out, study, stamp, source))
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

/// Each selected study's finished run and where it came from (None: not yet).
type Finished = Vec<Option<(Stamp, Source)>>;

/// The studies one `validate` runs, with their derived scenarios.
struct Batch<'a> {
    opts: &'a Options,
    /// The studies `--only` selects, in plan order.
    selected: Vec<&'a plan::Study>,
    /// Each selected study's derived scenario text.
    texts: Vec<String>,
    /// What the derived scenarios' relative paths lean on (see
    /// [`plan::scenarios_base`]).
    base: String,
    /// The archive, for shipped-grid studies only.
    archive: Option<&'a std::path::Path>,
}

impl<'a> Batch<'a> {
    /// The selected studies of `all`, every scenario derived first: a broken
    /// shipped file fails before hours of runs.
    fn new(opts: &'a Options, all: &'a [plan::Study]) -> Result<Self, ValidateError> {
        let selected: Vec<_> = all
            .iter()
            .filter(|s| opts.only.is_empty() || opts.only.contains(&s.id))
            .collect();
        let texts = selected
            .iter()
            .map(|s| plan::scenario_text(s, &opts.scenarios, opts.grid))
            .collect::<Result<Vec<_>, _>>()?;
        let base =
            plan::scenarios_base(&opts.scenarios).map_err(|source| runner::StudyRunError::Io {
                path: opts.scenarios.clone(),
                source,
            })?;
        // the archive holds results, not smoke tests
        let archive = opts
            .archive
            .as_deref()
            .filter(|_| opts.grid == StudyGrid::Shipped);
        Ok(Batch {
            opts,
            selected,
            texts,
            base,
            archive,
        })
    }

    /// How study `k` is named in what `validate` prints.
    fn tag(&self, k: usize) -> String {
        format!(
            "study {}/{} {}",
            k + 1,
            self.selected.len(),
            self.selected[k].id
        )
    }

    /// The studies that stand as they are, reused from the study folder or
    /// restored from the archive, and the indices of the others, which run.
    fn standing(&self) -> Result<(Finished, Vec<usize>), ValidateError> {
        let build = runner::build_commit();
        let mut done: Finished = vec![None; self.selected.len()];
        let mut pending = Vec::new();
        for (k, (study, text)) in self.selected.iter().zip(&self.texts).enumerate() {
            let files = runner::StudyFiles::of(&self.opts.out, &study.id);
            let mut found = None;
            if !self.opts.rerun {
                let here = runner::reusable(&files, text, &self.base).map(|s| (s, Source::Reused));
                // a run judged out of date here is not judged (and said)
                // again when the archive holds the same commit's
                let judged = here.as_ref().map(|f| f.0.commit.clone());
                let kept = || {
                    self.archive
                        .and_then(|a| archive::stamp(a, &study.id))
                        .filter(|s| s.is_of(text, &self.base) && Some(&s.commit) != judged.as_ref())
                        .map(|s| (s, Source::Archive))
                };
                let stands = |f: &(Stamp, Source)| still_stands(&self.tag(k), &f.0, &build);
                found = here.filter(stands).or_else(|| kept().filter(stands));
            }
            match found {
                Some((stamp, source)) => {
                    if source == Source::Archive
                        && let Some(a) = self.archive
                    {
                        archive::restore(a, &files, &stamp, text)?;
                    }
                    finish(
                        &self.tag(k),
                        self.archive,
                        &files,
                        &stamp,
                        source,
                        text,
                        &self.base,
                    );
                    done[k] = Some((stamp, source));
                }
                None => pending.push(k),
            }
        }
        Ok((done, pending))
    }

    /// `pending` in the order to start them: with several at once the
    /// longest first (by their last wall time, unknown ones first), so that
    /// no long one is left for the end.
    fn longest_first(&self, pending: Vec<usize>) -> Vec<usize> {
        if self.opts.jobs <= 1 {
            return pending;
        }
        // each stamp read once, not at every comparison
        let mut last: Vec<(f64, usize)> = pending
            .iter()
            .map(|&k| {
                let wall = self
                    .archive
                    .and_then(|a| archive::stamp(a, &self.selected[k].id))
                    .map_or(f64::INFINITY, |s| s.wall_s);
                (wall, k)
            })
            .collect();
        last.sort_by(|a, b| b.0.total_cmp(&a.0));
        last.into_iter().map(|(_, k)| k).collect()
    }

    /// Runs the `pending` studies, up to `--jobs` at once, each through
    /// `exe run`, and records each in `done`. After a failure no study
    /// starts; the running ones finish (and are archived).
    fn run(
        &self,
        exe: &std::path::Path,
        pending: Vec<usize>,
        done: &mut Finished,
    ) -> Result<(), runner::StudyRunError> {
        let queue = std::sync::Mutex::new(std::collections::VecDeque::from(pending));
        let failed = std::sync::Mutex::new(None::<runner::StudyRunError>);
        let done = std::sync::Mutex::new(done);
        std::thread::scope(|scope| {
            for _ in 0..self.opts.jobs.max(1) {
                scope.spawn(|| {
                    while failed.lock().expect("no worker panics").is_none() {
                        let Some(k) = queue.lock().expect("no worker panics").pop_front() else {
                            return;
                        };
                        match self.run_one(exe, k) {
                            Ok(stamp) => {
                                done.lock().expect("no worker panics")[k] =
                                    Some((stamp, Source::Ran));
                            }
                            Err(e) => {
                                // the other running studies finish: they
                                // are archived and reused by the next
                                // validate (the error itself is the
                                // command's to report)
                                if self.opts.jobs > 1 {
                                    eprintln!(
                                        "{}: failed; the running studies finish first",
                                        self.tag(k)
                                    );
                                }
                                failed.lock().expect("no worker panics").get_or_insert(e);
                                return;
                            }
                        }
                    }
                });
            }
        });
        match failed.into_inner().expect("no worker panics") {
            Some(e) => Err(e),
            None => Ok(()),
        }
    }

    /// Runs study `k` and archives it.
    fn run_one(&self, exe: &std::path::Path, k: usize) -> Result<Stamp, runner::StudyRunError> {
        let (study, text) = (self.selected[k], &self.texts[k]);
        let files = runner::StudyFiles::of(&self.opts.out, &study.id);
        eprintln!(
            "{} ({}, {} engine): running, log {}",
            self.tag(k),
            study.what,
            study.engine.as_str(),
            files.log.display()
        );
        let stamp = runner::run_study(exe, &self.opts.out, study, text, &self.base)?;
        finish(
            &self.tag(k),
            self.archive,
            &files,
            &stamp,
            Source::Ran,
            text,
            &self.base,
        );
        Ok(stamp)
    }
}

/// Whether the run of `stamp` still stands for this build's code (see
/// [`fresh`]); says why not, or why git cannot tell.
fn still_stands(tag: &str, stamp: &Stamp, build: &str) -> bool {
    match fresh::freshness(&stamp.commit, build) {
        fresh::Freshness::Fresh => true,
        fresh::Freshness::Unknown(why) => {
            eprintln!(
                "{tag}: warning: reusing the run of commit {} although git cannot tell whether \
                 the code that makes runs changed since ({why}); --rerun runs it again",
                stamp.commit
            );
            true
        }
        fresh::Freshness::Changed(files) => {
            let shown: Vec<&str> = files.iter().take(5).map(String::as_str).collect();
            eprintln!(
                "{tag}: the run of commit {} is out of date: {}{} changed since; running it again",
                stamp.commit,
                shown.join(", "),
                if files.len() > shown.len() {
                    format!(" and {} more", files.len() - shown.len())
                } else {
                    String::new()
                }
            );
            false
        }
    }
}

/// A study that stands: archived (a failed copy costs only the archive
/// entry, not the report, since the run is safe in the study folder), and
/// said so.
fn finish(
    tag: &str,
    archive: Option<&std::path::Path>,
    files: &StudyFiles,
    stamp: &Stamp,
    source: Source,
    text: &str,
    base: &str,
) {
    if let Some(a) = archive
        && let Err(e) = keep(a, files, stamp, text, base)
    {
        eprintln!("{tag}: warning: not archived: {e}");
    }
    eprintln!(
        "{tag}: {} ({:.0} s, commit {})",
        match source {
            Source::Ran => "done",
            Source::Reused => "reused",
            Source::Archive => "restored from the archive",
        },
        stamp.wall_s,
        stamp.commit
    );
}

/// Puts the finished study into the archive unless the archive already
/// holds this very run.
fn keep(
    archive: &std::path::Path,
    files: &StudyFiles,
    stamp: &Stamp,
    text: &str,
    base: &str,
) -> Result<(), archive::StudyArchiveError> {
    let same = archive::stamp(archive, &stamp.id).is_some_and(|a| {
        a.is_of(text, base) && a.commit == stamp.commit && a.finished_utc == stamp.finished_utc
    });
    if same {
        return Ok(());
    }
    // a stamp of an older roadvib lacks the folder its text was derived
    // against; it matched this text, so it is this checkout's
    let mut stamp = stamp.clone();
    if stamp.scenarios_dir.is_empty() {
        stamp.scenarios_dir = base.to_string();
    }
    archive::store(archive, files, &stamp)
}
