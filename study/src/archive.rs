//! The archive: compact copies of the finished shipped-grid studies, kept
//! beside the document they feed (`docs/validation/runs/` by default) and
//! committed with it, so that the hours of FD runs survive the machine that
//! made them and a clean clone regenerates the document in seconds.
//!
//! `ARCHIVE/<id>/` holds what the report reads back and no more: the stamp
//! (`stamp.json`, with the scenario text and the commit that ran it),
//! `summary.json`, and each pass's `axle_loads.csv`. A copy is restored into
//! the study folder only when its scenario text is the one the plan derives
//! now and git finds no change of the code that makes runs since its commit
//! ([`super::fresh`]).

use super::runner::{Stamp, StudyFiles};
use roadvib::results::summary::{self, RunSummary, SummaryError};
use std::path::{Path, PathBuf};

/// Why the archive could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum StudyArchiveError {
    /// A file could not be copied, read or written.
    #[error("archive: {}: {source}", path.display())]
    Io {
        /// The path.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The run's `summary.json` is not what `roadvib run` writes.
    #[error("archive: {0}")]
    Summary(#[from] SummaryError),
}

fn io(path: &Path) -> impl FnOnce(std::io::Error) -> StudyArchiveError + '_ {
    move |source| StudyArchiveError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// The archived copy of study `id`.
fn entry(archive: &Path, id: &str) -> PathBuf {
    archive.join(id)
}

/// The stamp of the archived copy of `id`, if there is one.
pub fn stamp(archive: &Path, id: &str) -> Option<Stamp> {
    let text = std::fs::read_to_string(entry(archive, id).join("stamp.json")).ok()?;
    serde_json::from_str(&text).ok()
}

/// The names of the passes of the finished run in `dir`.
fn pass_names(dir: &Path) -> Result<Vec<String>, StudyArchiveError> {
    let summary = RunSummary::read(dir).map_err(|e| match e {
        SummaryError::File { path, source } => StudyArchiveError::Io { path, source },
        e => e.into(),
    })?;
    Ok(summary.passes.into_iter().map(|p| p.name).collect())
}

/// Copies the files the report reads from run folder `from` to `to`.
fn copy_run(from: &Path, to: &Path) -> Result<(), StudyArchiveError> {
    let names = pass_names(from)?;
    let summary = from.join(summary::FILE);
    std::fs::create_dir_all(to).map_err(io(to))?;
    std::fs::copy(&summary, to.join("summary.json")).map_err(io(&summary))?;
    for name in names {
        let src = from.join(&name).join("axle_loads.csv");
        let dir = to.join(&name);
        std::fs::create_dir_all(&dir).map_err(io(&dir))?;
        std::fs::copy(&src, dir.join("axle_loads.csv")).map_err(io(&src))?;
    }
    Ok(())
}

/// Writes `value` as pretty JSON to `path`.
fn write_json(path: &Path, value: &Stamp) -> Result<(), StudyArchiveError> {
    let json = serde_json::to_string_pretty(value).expect("a stamp serialises");
    std::fs::write(path, json).map_err(io(path))
}

/// Keeps a copy of the finished study in `files` (stamp `stamp`) in the
/// archive, replacing an older copy. Written under a temporary name and
/// renamed, so that an interrupted copy never looks complete.
pub fn store(archive: &Path, files: &StudyFiles, stamp: &Stamp) -> Result<(), StudyArchiveError> {
    let dest = entry(archive, &stamp.id);
    let tmp = archive.join(format!(".{}.partial", stamp.id));
    let _ = std::fs::remove_dir_all(&tmp);
    copy_run(&files.run_dir, &tmp)?;
    write_json(&tmp.join("stamp.json"), stamp)?;
    if dest.exists() {
        std::fs::remove_dir_all(&dest).map_err(io(&dest))?;
    }
    std::fs::rename(&tmp, &dest).map_err(io(&dest))
}

/// Restores the archived copy of `stamp.id` into the study folder `files`
/// with the derived scenario `text` (this machine's file paths), and writes
/// the study folder's stamp.
pub fn restore(
    archive: &Path,
    files: &StudyFiles,
    stamp: &Stamp,
    text: &str,
) -> Result<(), StudyArchiveError> {
    let src = entry(archive, &stamp.id);
    for d in [files.scenario.parent(), files.run_dir.parent()]
        .into_iter()
        .flatten()
    {
        std::fs::create_dir_all(d).map_err(io(d))?;
    }
    // a stale stamp must not vouch for a half-restored folder
    let _ = std::fs::remove_file(&files.stamp);
    if files.run_dir.exists() {
        std::fs::remove_dir_all(&files.run_dir).map_err(io(&files.run_dir))?;
    }
    copy_run(&src, &files.run_dir)?;
    std::fs::write(&files.scenario, text).map_err(io(&files.scenario))?;
    write_json(&files.stamp, stamp)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn stamp(id: &str) -> Stamp {
        Stamp {
            id: id.into(),
            scenario_toml: "name = \"x\"\n".into(),
            scenarios_dir: "/somewhere/scenarios".into(),
            commit: "0123456789ab".into(),
            version: "0.1.0".into(),
            wall_s: 12.0,
            finished_utc: "2026-12-16T00:00:00Z".into(),
        }
    }

    #[test]
    fn store_then_restore_gives_back_what_the_report_reads() {
        let root = std::env::temp_dir().join(format!("roadvib-archive-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&root);
        let files = StudyFiles::of(&root.join("out"), "s");
        std::fs::create_dir_all(files.run_dir.join("p1")).unwrap();
        // a real summary: the archived validation pass's
        let archived =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/validation/runs/validation");
        let mut summary = RunSummary::read(&archived).unwrap();
        summary.passes.truncate(1);
        summary.passes[0].name = "p1".into();
        summary.write(&files.run_dir).unwrap();
        std::fs::write(files.run_dir.join("p1/axle_loads.csv"), "time_s,a_n\n0,1\n").unwrap();
        // bulk the archive leaves out
        std::fs::write(files.run_dir.join("p1/receivers.csv"), "big").unwrap();
        let archive = root.join("archive");
        store(&archive, &files, &stamp("s")).unwrap();
        assert!(!archive.join("s/p1/receivers.csv").exists());
        assert!(!archive.join(".s.partial").exists());
        let got = super::stamp(&archive, "s").unwrap();
        assert_eq!(got.commit, "0123456789ab");

        let back = StudyFiles::of(&root.join("clone"), "s");
        restore(&archive, &back, &got, "name = \"here\"\n").unwrap();
        assert_eq!(
            std::fs::read_to_string(back.run_dir.join("p1/axle_loads.csv")).unwrap(),
            "time_s,a_n\n0,1\n"
        );
        assert_eq!(
            std::fs::read_to_string(&back.scenario).unwrap(),
            "name = \"here\"\n"
        );
        assert!(back.stamp.is_file());
        // a run folder without its summary is not archived
        let bad = StudyFiles::of(&root.join("bad"), "b");
        std::fs::create_dir_all(&bad.run_dir).unwrap();
        assert!(matches!(
            store(&archive, &bad, &stamp("b")),
            Err(StudyArchiveError::Io { .. })
        ));
        assert!(!archive.join("b").exists());
        let _ = std::fs::remove_dir_all(&root);
    }
}
