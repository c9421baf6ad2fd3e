//! Result folders that are never half-written.
//!
//! A command writes into a temporary folder beside the target and renames it
//! into place only when everything is written. A command that fails leaves
//! the temporary folder renamed to `<target>.incomplete` with a file
//! `INCOMPLETE` saying why, never a folder that looks complete. The working
//! folder holds `INCOMPLETE` from its start, so a folder whose process was
//! killed outright (`.<name>.partial-<pid>`) does not look complete either.

use std::path::{Path, PathBuf};

/// Failure to prepare or finish a result folder.
#[derive(Debug, thiserror::Error)]
pub enum OutputError {
    /// The target exists and `--force` was not given.
    #[error("{}: output folder exists; pass --force to replace it", .0.display())]
    Exists(PathBuf),
    /// A file system operation failed.
    #[error("{}: {source}", path.display())]
    Io {
        /// The path involved.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

fn io_err(path: &Path) -> impl FnOnce(std::io::Error) -> OutputError + '_ {
    move |source| OutputError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// A result folder being written.
#[derive(Debug)]
pub struct OutputDir {
    target: PathBuf,
    work: PathBuf,
    finished: bool,
}

impl OutputDir {
    /// Starts writing the result folder `target`.
    pub fn create(target: &Path, force: bool) -> Result<OutputDir, OutputError> {
        if target.exists() && !force {
            return Err(OutputError::Exists(target.to_path_buf()));
        }
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        std::fs::create_dir_all(&parent).map_err(io_err(&parent))?;
        let work = Self::work_path(target);
        if work.exists() {
            std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
        }
        std::fs::create_dir_all(&work).map_err(io_err(&work))?;
        Self::begin(target, work)
    }

    /// Continues writing the result folder `target` in `attempt`, the
    /// folder an interrupted earlier command left (see `crate::run::resume`):
    /// it is renamed to this process's working folder, so what it holds
    /// stays until the caller removes what it writes again.
    pub fn adopt(target: &Path, attempt: &Path, force: bool) -> Result<OutputDir, OutputError> {
        if target.exists() && !force {
            return Err(OutputError::Exists(target.to_path_buf()));
        }
        let work = Self::work_path(target);
        if work.exists() {
            std::fs::remove_dir_all(&work).map_err(io_err(&work))?;
        }
        std::fs::rename(attempt, &work).map_err(io_err(attempt))?;
        Self::begin(target, work)
    }

    /// The result folder `target` written in `work`, marked unfinished.
    fn begin(target: &Path, work: PathBuf) -> Result<OutputDir, OutputError> {
        let dir = OutputDir {
            target: target.to_path_buf(),
            work,
            finished: false,
        };
        dir.mark_unfinished()?;
        Ok(dir)
    }

    /// The working folder of this process for `target`: hidden, beside it.
    fn work_path(target: &Path) -> PathBuf {
        let parent = match target.parent() {
            Some(p) if !p.as_os_str().is_empty() => p.to_path_buf(),
            _ => PathBuf::from("."),
        };
        let stem = target
            .file_name()
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "out".into());
        parent.join(format!(".{stem}.partial-{}", std::process::id()))
    }

    /// Writes `INCOMPLETE` into the working folder at once, so that a
    /// folder left by a process killed outright (no chance to say why)
    /// does not look complete; [`Self::finish`] removes it.
    fn mark_unfinished(&self) -> Result<(), OutputError> {
        let p = self.work.join("INCOMPLETE");
        std::fs::write(
            &p,
            format!(
                "this run has not finished: process {} is writing it, or was stopped before it finished\n",
                std::process::id()
            ),
        )
        .map_err(io_err(&p))
    }

    /// The folder to write into now.
    pub fn path(&self) -> &Path {
        &self.work
    }

    /// The folder the results will have when finished.
    pub fn target(&self) -> &Path {
        &self.target
    }

    /// Creates (if needed) and returns a subfolder of the working folder.
    pub fn subdir(&self, name: &str) -> Result<PathBuf, OutputError> {
        let p = self.work.join(name);
        std::fs::create_dir_all(&p).map_err(io_err(&p))?;
        Ok(p)
    }

    /// Renames the finished folder into place (replacing an old one).
    pub fn finish(mut self) -> Result<PathBuf, OutputError> {
        let marker = self.work.join("INCOMPLETE");
        if marker.exists() {
            std::fs::remove_file(&marker).map_err(io_err(&marker))?;
        }
        if self.target.exists() {
            std::fs::remove_dir_all(&self.target).map_err(io_err(&self.target))?;
        }
        std::fs::rename(&self.work, &self.target).map_err(io_err(&self.target))?;
        self.finished = true;
        Ok(self.target.clone())
    }

    /// Marks the folder incomplete with the reason and moves it to
    /// `<target>.incomplete`.
    pub fn abandon(mut self, reason: &str) -> PathBuf {
        self.finished = true;
        self.mark_incomplete(reason)
    }

    fn mark_incomplete(&self, reason: &str) -> PathBuf {
        let _ = std::fs::write(
            self.work.join("INCOMPLETE"),
            format!("this run did not finish: {reason}\n"),
        );
        let mut name = self.target.as_os_str().to_owned();
        name.push(".incomplete");
        let dest = PathBuf::from(name);
        let _ = std::fs::remove_dir_all(&dest);
        if std::fs::rename(&self.work, &dest).is_ok() {
            dest
        } else {
            self.work.clone()
        }
    }
}

impl Drop for OutputDir {
    fn drop(&mut self) {
        if !self.finished {
            self.mark_incomplete("the command stopped before it finished");
        }
    }
}
