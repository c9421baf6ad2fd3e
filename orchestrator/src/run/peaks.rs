//! The peak particle velocity of every receiver component of a pass, in
//! mm/s, exactly as `receivers.csv` holds it: taken from the solver's
//! traces where this process has them, read back from the file where it
//! does not (a co-simulated pass, whose traces stay in the soil server; a
//! pass kept by `--resume`).

use crate::analysis::peak_index;
use crate::io::receivers::{self, ReadReceiversError, Receivers};
use soil::Trace;
use std::path::Path;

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
                let largest = peak_index(v).map_or(0.0, |k| (v[k] * 1e3).abs());
                // The file's text of the value, read back as the file's reader does.
                let rounded = receivers::value_text(largest)
                    .parse::<f64>()
                    .unwrap_or(largest);
                peaks.push((receivers::column(&t.name, c), rounded));
            }
        }
        ReceiverPeaks(peaks)
    }

    /// The peaks of the velocity columns of the `receivers.csv` at `path`.
    pub fn read_csv(path: &Path) -> Result<ReceiverPeaks, ReadReceiversError> {
        let file = Receivers::read(path)?;
        Ok(ReceiverPeaks(
            file.columns
                .into_iter()
                .map(|(name, v)| {
                    let peak = peak_index(&v).map_or(0.0, |k| v[k].abs());
                    (name, peak)
                })
                .collect(),
        ))
    }

    /// The peak (mm/s) of component `c` (`x`, `y` or `z`) of `receiver`.
    pub fn get(&self, receiver: &str, c: &str) -> Option<f64> {
        let column = receivers::column(receiver, c);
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
        crate::io::receivers::write(&path, traces).unwrap();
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
