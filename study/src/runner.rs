//! Runs the studies: each derived scenario through `roadvib run` as a child
//! process (the same co-simulation a user runs), or reuses a finished run of
//! the identical scenario.
//!
//! `DIR/scenarios/<id>.toml` is the derived scenario, `DIR/runs/<id>/` the
//! result folder of `roadvib run`, `DIR/logs/<id>.log` its output, and
//! `DIR/runs/<id>.stamp.json` the record that the folder is the complete
//! result of exactly that scenario text (with the commit that ran it). A run
//! is reused only when its stamp holds the same scenario text, so the hours
//! of an FD study survive an interrupted `validate` but never a changed input.

use super::plan::Study;
use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};
use std::process::{Command, Stdio};
use std::time::Instant;

/// The record of a finished study run.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Stamp {
    /// Study id.
    pub id: String,
    /// The derived scenario exactly as run.
    pub scenario_toml: String,
    /// The absolute scenarios folder its `file` paths were made absolute
    /// against (empty in stamps of older `roadvib`s), so that the same study
    /// derived in another checkout is recognised.
    #[serde(default)]
    pub scenarios_dir: String,
    /// Commit the `roadvib` that ran it was built from (its `summary.json`
    /// `git_commit`, 12 digits; `-dirty` for a modified tree, `unknown`
    /// outside a repository).
    pub commit: String,
    /// `roadvib` version that ran it.
    pub version: String,
    /// Wall time of the run, s.
    pub wall_s: f64,
    /// When it finished (UTC, ISO 8601).
    pub finished_utc: String,
}

/// Why a study could not be run.
#[derive(Debug, thiserror::Error)]
pub enum StudyRunError {
    /// A file of the study folder could not be written or read.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// Stopped by Ctrl-C or SIGTERM; the study's run was killed.
    #[error("study {id}: stopped (Ctrl-C or SIGTERM); its run was killed")]
    Interrupted {
        /// Study id.
        id: String,
    },
    /// `roadvib run` failed.
    #[error("study {id}: `roadvib run` exited with {status}; see {}", log.display())]
    Failed {
        /// Study id.
        id: String,
        /// Exit status.
        status: String,
        /// Its log.
        log: PathBuf,
    },
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyRunError + '_ {
    move |source| StudyRunError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Where one study's files are.
#[derive(Debug, Clone)]
pub struct StudyFiles {
    /// The derived scenario.
    pub scenario: PathBuf,
    /// The run's result folder.
    pub run_dir: PathBuf,
    /// The run's log.
    pub log: PathBuf,
    /// The stamp.
    pub stamp: PathBuf,
}

impl StudyFiles {
    /// The files of study `id` under `dir`.
    pub fn of(dir: &Path, id: &str) -> Self {
        Self {
            scenario: dir.join("scenarios").join(format!("{id}.toml")),
            run_dir: dir.join("runs").join(id),
            log: dir.join("logs").join(format!("{id}.log")),
            stamp: dir.join("runs").join(format!("{id}.stamp.json")),
        }
    }
}

/// Where a study's results came from.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Source {
    /// This `validate` ran it.
    Ran,
    /// An earlier `validate` left it in the study folder.
    Reused,
    /// Restored from the archive ([`super::archive`]).
    Archive,
}

impl Source {
    /// For the runs table's `reused` column.
    pub fn as_str(self) -> &'static str {
        match self {
            Source::Ran => "no",
            Source::Reused => "yes",
            Source::Archive => "yes (archive)",
        }
    }
}

/// `text` with the absolute scenarios folder `base` written as
/// `<scenarios>`.
fn portable(text: &str, base: &str) -> String {
    text.replace(base, "<scenarios>")
}

impl Stamp {
    /// Whether this stamp's run is of the scenario `text`, derived against
    /// the absolute scenarios folder `base` (in this or another checkout).
    pub fn is_of(&self, text: &str, base: &str) -> bool {
        if self.scenarios_dir.is_empty() {
            // an older stamp: only this checkout's own text is known to match
            return self.scenario_toml == text;
        }
        portable(&self.scenario_toml, &self.scenarios_dir) == portable(text, base)
    }
}

/// The stamp of a complete run of `text` (derived against `base`) in the
/// study folder, if there is one.
pub fn reusable(files: &StudyFiles, text: &str, base: &str) -> Option<Stamp> {
    let stamp: Stamp = serde_json::from_str(&std::fs::read_to_string(&files.stamp).ok()?).ok()?;
    (stamp.is_of(text, base) && files.run_dir.join("summary.json").is_file()).then_some(stamp)
}

/// Runs `study` (scenario `text`, derived against the absolute scenarios
/// folder `base`) and returns its stamp.
pub fn run_study(
    exe: &Path,
    dir: &Path,
    study: &Study,
    text: &str,
    base: &str,
) -> Result<Stamp, StudyRunError> {
    let files = StudyFiles::of(dir, &study.id);
    for d in [
        files.scenario.parent(),
        files.run_dir.parent(),
        files.log.parent(),
    ]
    .into_iter()
    .flatten()
    {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    // A stale stamp must not vouch for the folder this run replaces.
    let _ = std::fs::remove_file(&files.stamp);
    std::fs::write(&files.scenario, text).map_err(io(&files.scenario))?;
    let log = std::fs::File::create(&files.log).map_err(io(&files.log))?;
    let log2 = log.try_clone().map_err(io(&files.log))?;
    let t = Instant::now();
    let mut child = Command::new(exe)
        .arg("run")
        .arg(&files.scenario)
        .arg("--out")
        .arg(&files.run_dir)
        .arg("--force")
        .stdin(Stdio::null())
        .stdout(log)
        .stderr(log2)
        .spawn()
        .map_err(io(exe))?;
    // Stopping validate (Ctrl-C, SIGTERM) stops the run it is waiting for:
    // a plain wait would leave the run (and its soil and vehicle processes)
    // computing for an hour with nobody to read it. The run's own children
    // watch it and exit when it is killed.
    let stop = roadvib::run::cosim::orchestrate::interrupt_flag();
    let status = loop {
        if let Some(s) = child.try_wait().map_err(io(exe))? {
            break s;
        }
        if stop.load(std::sync::atomic::Ordering::SeqCst) {
            let _ = child.kill();
            let _ = child.wait();
            return Err(StudyRunError::Interrupted {
                id: study.id.clone(),
            });
        }
        std::thread::sleep(std::time::Duration::from_millis(100));
    };
    if !status.success() {
        return Err(StudyRunError::Failed {
            id: study.id.clone(),
            status: status.to_string(),
            log: files.log,
        });
    }
    let stamp = Stamp {
        id: study.id.clone(),
        scenario_toml: text.into(),
        scenarios_dir: base.into(),
        commit: run_commit(&files.run_dir),
        version: env!("CARGO_PKG_VERSION").into(),
        wall_s: t.elapsed().as_secs_f64(),
        finished_utc: utc_now(),
    };
    let json = serde_json::to_string_pretty(&stamp).expect("a stamp serialises");
    std::fs::write(&files.stamp, json).map_err(io(&files.stamp))?;
    Ok(stamp)
}

/// The commit this `roadvib` was built from (12 digits, `-dirty` for a
/// modified tree; recorded by `orchestrator/build.rs`).
pub fn build_commit() -> String {
    short(roadvib::GIT_COMMIT)
}

/// `git_commit` of the run in `run_dir` (the binary that ran it).
fn run_commit(run_dir: &Path) -> String {
    roadvib::results::RunSummary::read(run_dir)
        .map_or_else(|_| "unknown".into(), |s| short(&s.git_commit))
}

/// A full hash shortened to 12 digits, keeping a `-dirty` suffix.
fn short(commit: &str) -> String {
    let (hash, rest) = commit.split_at(commit.find('-').unwrap_or(commit.len()));
    format!("{}{rest}", &hash[..hash.len().min(12)])
}

/// The current UTC time as `YYYY-MM-DDTHH:MM:SSZ`.
pub fn utc_now() -> String {
    let secs = std::time::SystemTime::now()
        .duration_since(std::time::UNIX_EPOCH)
        .map_or(0, |d| d.as_secs());
    utc_from_unix(secs)
}

/// `secs` since the Unix epoch as `YYYY-MM-DDTHH:MM:SSZ` (proleptic
/// Gregorian calendar; H. Hinnant's days-to-civil algorithm).
pub fn utc_from_unix(secs: u64) -> String {
    let days = (secs / 86_400) as i64;
    let rem = secs % 86_400;
    let z = days + 719_468;
    let era = z.div_euclid(146_097);
    let doe = z - era * 146_097;
    let yoe = (doe - doe / 1460 + doe / 36_524 - doe / 146_096) / 365;
    let doy = doe - (365 * yoe + yoe / 4 - yoe / 100);
    let mp = (5 * doy + 2) / 153;
    let d = doy - (153 * mp + 2) / 5 + 1;
    let m = if mp < 10 { mp + 3 } else { mp - 9 };
    let y = yoe + era * 400 + i64::from(m <= 2);
    format!(
        "{y:04}-{m:02}-{d:02}T{:02}:{:02}:{:02}Z",
        rem / 3600,
        rem % 3600 / 60,
        rem % 60
    )
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_study_is_recognised_in_another_checkout_only_with_the_same_text() {
        let stamp = Stamp {
            id: "s".into(),
            scenario_toml: "file = \"/a/main/scenarios/vehicles/v.toml\"\nh_m = 0.25\n".into(),
            scenarios_dir: "/a/main/scenarios".into(),
            commit: "0123456789ab".into(),
            version: "0.1.0".into(),
            wall_s: 1.0,
            finished_utc: "2026-12-16T00:00:00Z".into(),
        };
        let here = "file = \"/tmp/clone/scenarios/vehicles/v.toml\"\nh_m = 0.25\n";
        assert!(stamp.is_of(here, "/tmp/clone/scenarios"));
        assert!(!stamp.is_of(&here.replace("0.25", "0.2"), "/tmp/clone/scenarios"));
        assert!(!stamp.is_of(here, "/tmp/other/scenarios"));
        // an old stamp without the folder compares the text as it is
        let old = Stamp {
            scenarios_dir: String::new(),
            ..stamp.clone()
        };
        assert!(old.is_of(&stamp.scenario_toml, "/a/main/scenarios"));
        assert!(!old.is_of(here, "/tmp/clone/scenarios"));
    }

    #[test]
    fn commits_are_shortened_keeping_the_dirty_mark() {
        assert_eq!(
            short("90fd60f81f55db111fff6d3861aac6f130ee9d01"),
            "90fd60f81f55"
        );
        assert_eq!(
            short("90fd60f81f55db111fff6d3861aac6f130ee9d01-dirty"),
            "90fd60f81f55-dirty"
        );
        assert_eq!(short("unknown"), "unknown");
    }

    #[test]
    fn civil_dates_of_known_instants() {
        assert_eq!(utc_from_unix(0), "1970-01-01T00:00:00Z");
        // 2000-02-29 (a leap day of a century leap year), 12:34:56
        assert_eq!(utc_from_unix(951_827_696), "2000-02-29T12:34:56Z");
        // 2026-12-14T00:00:00Z = 20801 days
        assert_eq!(utc_from_unix(20_801 * 86_400), "2026-12-14T00:00:00Z");
    }
}
