//! `receivers.csv`, the ground velocity at every receiver of a pass:
//! `time_s`, then `<receiver>_v<x|y|z>_mm_s` for each receiver (mm/s,
//! z up), seven significant digits.

use super::WriteCsvError;
use std::path::{Path, PathBuf};

/// The file's name in a pass folder.
pub const FILE: &str = "receivers.csv";

/// The header of receiver `name`'s component `c` (`x`, `y` or `z`).
pub fn column(name: &str, c: &str) -> String {
    format!("{name}_v{c}_mm_s")
}

/// The text of one velocity (mm/s) in the file: seven significant
/// digits, which is all a pass's summary and analyses see of it.
pub fn value_text(v_mm_s: f64) -> String {
    format!("{v_mm_s:.6e}")
}

/// Writes the file at `path` from the solver's `traces` (m/s).
pub fn write(path: &Path, traces: &[soil::Trace]) -> Result<(), WriteCsvError> {
    let fail = super::csv_fail(path);
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    let mut header = vec!["time_s".to_string()];
    for t in traces {
        for c in ["x", "y", "z"] {
            header.push(column(&t.name, c));
        }
    }
    w.write_record(&header).map_err(fail)?;
    let n = traces.first().map(|t| t.time_s.len()).unwrap_or(0);
    for i in 0..n {
        let mut row = vec![format!("{:.6}", traces[0].time_s[i])];
        for t in traces {
            for v in [&t.vx, &t.vy, &t.vz] {
                row.push(value_text(v[i] * 1e3));
            }
        }
        w.write_record(&row).map_err(fail)?;
    }
    w.flush().map_err(|e| fail(e.into()))?;
    Ok(())
}

/// Why a `receivers.csv` could not be read.
#[derive(Debug, thiserror::Error)]
pub enum ReadReceiversError {
    /// The file could not be read or is not CSV.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The reader's reason.
        source: csv::Error,
    },
    /// The first column is not `time_s`.
    #[error("{}: the first column is {found:?}, expected \"time_s\"", path.display())]
    NoTime {
        /// The file.
        path: PathBuf,
        /// The first column's header.
        found: String,
    },
    /// A cell is not a number.
    #[error("{}: line {line}, column {column}: {text:?} is not a number", path.display())]
    Number {
        /// The file.
        path: PathBuf,
        /// Line of the file (1 = the header).
        line: usize,
        /// The column's header.
        column: String,
        /// The cell.
        text: String,
    },
}

/// The contents of a `receivers.csv`: the times and every velocity
/// column, in the file's order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Receivers {
    /// Sample times, s.
    pub time_s: Vec<f64>,
    /// (header, velocity in mm/s at each time) of every other column.
    pub columns: Vec<(String, Vec<f64>)>,
}

impl Receivers {
    /// Reads the file at `path`.
    pub fn read(path: &Path) -> Result<Receivers, ReadReceiversError> {
        let fail = |source| ReadReceiversError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let (mut r, header) = super::open_csv(path).map_err(fail)?;
        match header.first() {
            Some(h) if h == "time_s" => {}
            other => {
                return Err(ReadReceiversError::NoTime {
                    path: path.to_path_buf(),
                    found: other.cloned().unwrap_or_default(),
                });
            }
        }
        let mut time_s = Vec::new();
        let mut values = vec![Vec::new(); header.len() - 1];
        for (k, rec) in r.records().enumerate() {
            let rec = rec.map_err(fail)?;
            for (c, text) in rec.iter().enumerate().take(header.len()) {
                let v: f64 = text.parse().map_err(|_| ReadReceiversError::Number {
                    path: path.to_path_buf(),
                    line: k + 2,
                    column: header[c].clone(),
                    text: text.to_string(),
                })?;
                match c {
                    0 => time_s.push(v),
                    _ => values[c - 1].push(v),
                }
            }
        }
        Ok(Receivers {
            time_s,
            columns: header.into_iter().skip(1).zip(values).collect(),
        })
    }

    /// Receiver `name`'s component `c` (`x`, `y` or `z`), mm/s, if present.
    pub fn component(&self, name: &str, c: &str) -> Option<&[f64]> {
        let h = column(name, c);
        self.columns
            .iter()
            .find(|(n, _)| *n == h)
            .map(|(_, v)| v.as_slice())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn file(name: &str, text: &str) -> PathBuf {
        let dir = std::env::temp_dir().join(format!("roadvib-receivers-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(name);
        std::fs::write(&path, text).unwrap();
        path
    }

    /// What the writer writes reads back (to its seven digits); `#` lines
    /// and blanks around cells are allowed; a file without `time_s` first
    /// or with a cell that is no number is refused, naming the place.
    #[test]
    fn the_file_reads_back_as_written_and_bad_files_are_refused() {
        let trace = soil::Trace {
            name: "r1".into(),
            time_s: vec![0.0, 0.001],
            vx: vec![1e-6, -2e-6],
            vy: vec![0.0, 3.3e-7],
            vz: vec![-1.234_567_89e-3, 5e-9],
            x_m: 8.0,
            y_m: 0.0,
            depth_m: 0.0,
        };
        let path = file("written.csv", "");
        write(&path, std::slice::from_ref(&trace)).unwrap();
        let back = Receivers::read(&path).unwrap();
        assert_eq!(back.time_s, [0.0, 0.001]);
        assert_eq!(back.component("r1", "z").unwrap(), [-1.234568, 5e-6]);
        assert_eq!(back.component("r1", "x").unwrap(), [1e-3, -2e-3]);
        assert!(back.component("r2", "z").is_none());

        let edited = file(
            "edited.csv",
            "# a note\ntime_s, r1_vz_mm_s\n0, 1.5\n 0.1 ,-2\n",
        );
        let e = Receivers::read(&edited).unwrap();
        assert_eq!(e.component("r1", "z").unwrap(), [1.5, -2.0]);

        let no_time = file("no_time.csv", "t,r1_vz_mm_s\n0,1\n");
        let err = Receivers::read(&no_time).unwrap_err().to_string();
        assert!(err.contains("expected \"time_s\""), "{err}");
        let bad = file("bad.csv", "time_s,r1_vz_mm_s\n0,1\n0.1,x\n");
        let err = Receivers::read(&bad).unwrap_err().to_string();
        assert!(err.contains("line 3, column r1_vz_mm_s: \"x\""), "{err}");
    }
}
