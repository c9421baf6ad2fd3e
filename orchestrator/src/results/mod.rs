//! Results of a finished run, rebuilt from its files alone.
//!
//! [`write_all`] reads only what `roadvib run` wrote into a result folder
//! (`summary.json` and, per pass, `receivers.csv`, `axle_loads.csv` and
//! `surface_peaks.csv`) and writes, per pass with status `ok`:
//! `ppv.csv`, `attenuation.json`, `spectra.csv`, `third_octaves.csv`,
//! `assessment.json` and the plots `axle_loads.png`, `axle_load_spectrum.png`,
//! `velocities.png`, `third_octaves.png`, `surface_peaks.png`; and per run
//! `ppv_vs_distance.png` and `report.md`. The output depends only on the
//! input files, so `roadvib report DIR` reproduces it byte for byte.
//!
//! [`compare`] puts the PPVs of two or more runs side by side.

mod compare;
pub mod config;
mod markdown;
mod pass;
pub mod summary;

pub use compare::{Comparison, compare};
pub use summary::{RunSummary, Summary, SummaryError};

use std::path::{Path, PathBuf};

/// Why the results of a run could not be built (a missing or malformed input
/// file, an unwritable output file).
#[derive(Debug, thiserror::Error)]
pub enum ResultsError {
    /// `summary.json` could not be read or is malformed.
    #[error(transparent)]
    Summary(#[from] SummaryError),
    /// The configuration or the soil plan in `summary.json` does not
    /// read.
    #[error("{}: {source}", path.display())]
    Record {
        /// The run's `summary.json`.
        path: PathBuf,
        /// Which record and why.
        source: config::RecordError,
    },
    /// An `axle_loads.csv` could not be read.
    #[error(transparent)]
    AxleLoads(crate::io::axle_loads::ReadAxleLoadsError),
    /// A `receivers.csv` could not be read.
    #[error(transparent)]
    Receivers(crate::io::receivers::ReadReceiversError),
    /// A CSV file could not be read.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The file system's or the CSV reader's reason.
        source: csv::Error,
    },
    /// A cell of a numeric table is not a number.
    #[error("{}: row {row}, column {column}: {source}", path.display())]
    Number {
        /// The file.
        path: PathBuf,
        /// Row of the file (1 = the header).
        row: usize,
        /// Column, 1-based.
        column: usize,
        /// The parser's reason.
        source: std::num::ParseFloatError,
    },
    /// A table lacks what the results need.
    #[error("{}: {problem}", path.display())]
    Table {
        /// The file.
        path: PathBuf,
        /// What is missing or wrong.
        problem: TableProblem,
    },
    /// A column's peak or spectrum could not be computed.
    #[error("{}: {what}: {source}", path.display())]
    Analysis {
        /// The file.
        path: PathBuf,
        /// The receiver, component or column.
        what: String,
        /// Why.
        source: AnalysisError,
    },
    /// A result file or folder could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// A JSON result could not be serialised.
    #[error("{0}")]
    Json(#[from] serde_json::Error),
    /// `compare` was given fewer than two runs.
    #[error("compare needs at least 2 run folders")]
    TooFewRuns,
}

/// What a numeric table lacks.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum TableProblem {
    /// A column the results need.
    #[error("no column {0}")]
    NoColumn(String),
    /// Fewer than two rows: no time step.
    #[error("fewer than 2 rows")]
    TooFewRows,
    /// The time column does not increase evenly.
    #[error("bad time step {0}")]
    BadTimeStep(f64),
}

/// Why a column's peak or spectrum could not be computed.
#[derive(Debug, thiserror::Error)]
pub enum AnalysisError {
    /// The peak.
    #[error(transparent)]
    Peak(#[from] crate::analysis::peak::PeakError),
    /// The third-octave levels.
    #[error(transparent)]
    Octave(#[from] crate::analysis::octave::OctaveError),
}

impl ResultsError {
    /// The `summary.json` of run folder `dir` records `source`'s problem.
    pub(crate) fn record(dir: &Path, source: config::RecordError) -> Self {
        Self::Record {
            path: dir.join(summary::FILE),
            source,
        }
    }

    /// `path` lacks what the results need.
    pub(crate) fn table(path: &Path, problem: TableProblem) -> Self {
        Self::Table {
            path: path.to_path_buf(),
            problem,
        }
    }

    /// The analysis `what` of a column of `path` failed.
    pub(crate) fn analysis(path: &Path, what: String, source: impl Into<AnalysisError>) -> Self {
        Self::Analysis {
            path: path.to_path_buf(),
            what,
            source: source.into(),
        }
    }
}

fn csv_fail(path: &Path) -> impl Fn(csv::Error) -> ResultsError + Copy + '_ {
    move |source| ResultsError::Csv {
        path: path.to_path_buf(),
        source,
    }
}

/// A numeric CSV table, column-major; lines starting with `#` are skipped.
#[derive(Debug, Clone)]
pub struct Table {
    /// The column names, trimmed.
    pub header: Vec<String>,
    /// The columns, one vector per name of [`Table::header`].
    pub cols: Vec<Vec<f64>>,
}

impl Table {
    /// Reads the table at `path`.
    pub fn read(path: &Path) -> Result<Self, ResultsError> {
        let mut r = csv::ReaderBuilder::new()
            .comment(Some(b'#'))
            .from_path(path)
            .map_err(csv_fail(path))?;
        let header: Vec<String> = r
            .headers()
            .map_err(csv_fail(path))?
            .iter()
            .map(|s| s.trim().to_string())
            .collect();
        let mut cols = vec![Vec::new(); header.len()];
        for (line, rec) in r.records().enumerate() {
            let rec = rec.map_err(csv_fail(path))?;
            for (c, field) in rec.iter().enumerate().take(header.len()) {
                let v = field
                    .trim()
                    .parse::<f64>()
                    .map_err(|source| ResultsError::Number {
                        path: path.to_path_buf(),
                        row: line + 2,
                        column: c + 1,
                        source,
                    })?;
                cols[c].push(v);
            }
        }
        Ok(Self { header, cols })
    }

    /// The column named `name`, if there is one.
    pub fn col(&self, name: &str) -> Option<&[f64]> {
        self.header
            .iter()
            .position(|h| h == name)
            .map(|i| self.cols[i].as_slice())
    }

    /// The number of rows (of the first column).
    pub fn rows(&self) -> usize {
        self.cols.first().map_or(0, Vec::len)
    }
}

/// Mean sample interval (s) of the times `t` (s) of the file `path`.
pub(crate) fn time_step(path: &Path, t: &[f64]) -> Result<f64, ResultsError> {
    if t.len() < 2 {
        return Err(ResultsError::table(path, TableProblem::TooFewRows));
    }
    let dt = (t[t.len() - 1] - t[0]) / (t.len() - 1) as f64;
    if !(dt.is_finite() && dt > 0.0) {
        return Err(ResultsError::table(path, TableProblem::BadTimeStep(dt)));
    }
    Ok(dt)
}

/// Writes `text` to `path` and records it in `written`.
pub(crate) fn write_text(
    path: PathBuf,
    text: &str,
    written: &mut Vec<PathBuf>,
) -> Result<(), ResultsError> {
    std::fs::write(&path, text).map_err(|source| ResultsError::Write {
        path: path.clone(),
        source,
    })?;
    written.push(path);
    Ok(())
}

/// Builds every result file of the finished run in `dir` from its files
/// (see the module documentation) and returns the paths written. A plot
/// that cannot be drawn is reported in `report.md` and skipped, not an
/// error; a missing or malformed input file is an error.
pub fn write_all(dir: &Path) -> Result<Vec<PathBuf>, ResultsError> {
    let summary = Summary::read(dir)?;
    let mut written = Vec::new();
    let mut passes = Vec::new();
    // the recorded scenario, read once for every pass and the report (a
    // run that stopped has no passes to build)
    let config = match &summary {
        Summary::Complete(s) => {
            config::ConfigRecord::of(s)
                .map_err(|e| ResultsError::record(dir, e))?
                .scenario
        }
        Summary::Incomplete(_) => config::ScenarioRecord::default(),
    };
    if let Summary::Complete(s) = &summary {
        for p in s.ok_passes() {
            passes.push(pass::process(dir, &config, p, &mut written)?);
        }
    }
    let plot_note = pass::ppv_vs_distance_plot(dir, summary.scenario(), &passes, &mut written);
    markdown::write(
        dir,
        &summary,
        &config,
        &passes,
        plot_note.as_deref(),
        &mut written,
    )?;
    Ok(written)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn table_file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("roadvib-results-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    #[test]
    fn a_cell_that_is_no_number_names_the_file_the_row_and_the_column() {
        let path = table_file("bad_cell.csv", "time_s,a\n0,1\n0.1,x\n");
        let e = Table::read(&path).unwrap_err();
        assert!(
            matches!(
                &e,
                ResultsError::Number {
                    row: 3,
                    column: 2,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!("{}: row 3, column 2: invalid float literal", path.display())
        );
    }

    #[test]
    fn a_table_without_a_time_step_says_so() {
        let path = table_file("one_row.csv", "time_s,a\n0,1\n");
        let e = time_step(&path, &Table::read(&path).unwrap().cols[0]).unwrap_err();
        assert!(
            matches!(
                &e,
                ResultsError::Table {
                    problem: TableProblem::TooFewRows,
                    ..
                }
            ),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!("{}: fewer than 2 rows", path.display())
        );
    }
}
