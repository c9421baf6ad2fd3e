//! The peak particle velocity of every receiver component of a pass, in
//! mm/s, exactly as `receivers.csv` holds it: taken from the solver's
//! traces where this process has them, read back from the file where it
//! does not (a co-simulated pass, whose traces stay in the soil server; a
//! pass kept by `--resume`).

use crate::cosim::receivers_csv_value;
use soil::Trace;
use std::path::{Path, PathBuf};

/// Why the peaks could not be read back from a `receivers.csv`.
#[derive(Debug, thiserror::Error)]
pub enum ReadPeaksError {
    /// The file could not be read or is not CSV.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The reader's reason.
        source: csv::Error,
    },
    /// A cell is not a number.
    #[error("{}: {source}", path.display())]
    Number {
        /// The file.
        path: PathBuf,
        /// The parser's reason.
        source: std::num::ParseFloatError,
    },
}

/// The peak |velocity| (mm/s) of each column of a pass's `receivers.csv`
/// (`<receiver>_v<x|y|z>_mm_s`), in the file's column order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct ReceiverPeaks(Vec<(String, f64)>);

impl ReceiverPeaks {
    /// The peaks of `traces` as `receivers.csv` writes them: the largest
    /// |v| of each component, rounded as the file rounds every sample.
    ///
    /// Rounding to the file's digits is monotone and symmetric about zero,
    /// so the rounded largest sample is the largest rounded sample: the
    /// value read back from the file, without writing every sample out.
    pub fn of_traces(traces: &[Trace]) -> ReceiverPeaks {
        let mut peaks = Vec::with_capacity(3 * traces.len());
        for t in traces {
            for (c, v) in [("x", &t.vx), ("y", &t.vy), ("z", &t.vz)] {
                let largest = v.iter().map(|x| (x * 1e3).abs()).fold(0.0_f64, f64::max);
                // The file's text of the value, read back as the file's reader does.
                let rounded = receivers_csv_value(largest)
                    .parse::<f64>()
                    .unwrap_or(largest);
                peaks.push((format!("{}_v{c}_mm_s", t.name), rounded));
            }
        }
        ReceiverPeaks(peaks)
    }

    /// The peaks of the velocity columns of the `receivers.csv` at `path`.
    pub fn read_csv(path: &Path) -> Result<ReceiverPeaks, ReadPeaksError> {
        let csv_fail = |source| ReadPeaksError::Csv {
            path: path.to_path_buf(),
            source,
        };
        let mut r = csv::Reader::from_path(path).map_err(csv_fail)?;
        let header: Vec<String> = r
            .headers()
            .map_err(csv_fail)?
            .iter()
            .map(str::to_string)
            .collect();
        let mut peaks = vec![0.0_f64; header.len()];
        for rec in r.records() {
            let rec = rec.map_err(csv_fail)?;
            for (c, x) in rec.iter().enumerate().skip(1) {
                let v: f64 = x.parse().map_err(|source| ReadPeaksError::Number {
                    path: path.to_path_buf(),
                    source,
                })?;
                peaks[c] = peaks[c].max(v.abs());
            }
        }
        Ok(ReceiverPeaks(
            header.into_iter().zip(peaks).skip(1).collect(),
        ))
    }

    /// The peak (mm/s) of component `c` (`x`, `y` or `z`) of `receiver`.
    pub fn get(&self, receiver: &str, c: &str) -> Option<f64> {
        let column = format!("{receiver}_v{c}_mm_s");
        self.0.iter().find(|(n, _)| *n == column).map(|x| x.1)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(name: &str, n: usize, seed: f64) -> Trace {
        // Values over many decades and both signs, some on rounding edges.
        let wave = |k: f64| {
            (0..n)
                .map(|i| {
                    let x = i as f64 + k;
                    (x * 0.37 + seed).sin() * 10f64.powi((i % 9) as i32 - 8) * (1.0 + x * 1e-7)
                })
                .collect::<Vec<_>>()
        };
        Trace {
            name: name.into(),
            time_s: (0..n).map(|i| i as f64 * 5e-4).collect(),
            vx: wave(0.0),
            vy: wave(1.0),
            vz: wave(2.0),
            x_m: 0.0,
            y_m: 0.0,
            depth_m: 0.0,
        }
    }

    /// The peaks of `traces` from the traces and from their file agree to the bit.
    fn agree(traces: &[Trace], tag: &str) {
        let dir = std::env::temp_dir().join(format!("roadvib-peaks-{tag}-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("receivers.csv");
        crate::cosim::write_receivers_csv(&path, traces).unwrap();
        let read = ReceiverPeaks::read_csv(&path).unwrap();
        std::fs::remove_dir_all(&dir).unwrap();
        let of = ReceiverPeaks::of_traces(traces);
        assert_eq!(of.0.len(), 3 * traces.len());
        assert_eq!(of.0.len(), read.0.len());
        for ((n1, v1), (n2, v2)) in of.0.iter().zip(&read.0) {
            assert_eq!(n1, n2);
            assert_eq!(v1.to_bits(), v2.to_bits(), "{n1}: {v1} against {v2}");
        }
    }

    #[test]
    fn the_peaks_of_the_traces_are_those_read_back_from_their_csv() {
        agree(&[trace("a", 3000, 0.1), trace("b", 3000, 2.0)], "long");
        agree(&[trace("a", 1, 0.3)], "one");
        agree(&[trace("a", 0, 0.0), trace("b", 0, 1.0)], "empty");
    }

    #[test]
    fn a_component_is_found_by_receiver_and_axis() {
        let p = ReceiverPeaks(vec![("x4_vz_mm_s".into(), 1.5)]);
        assert_eq!(p.get("x4", "z"), Some(1.5));
        assert_eq!(p.get("x4", "x"), None);
    }
}
