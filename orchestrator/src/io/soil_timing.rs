//! `soil_timing.json`, the soil server's account of one co-simulated pass:
//! the time it spent advancing windows against the time it waited for the
//! vehicles (the coupling's cost). The summary of the pass carries a copy.

use serde::{Deserialize, Serialize};
use std::path::{Path, PathBuf};

/// The file's name in a pass folder.
pub const FILE: &str = "soil_timing.json";

/// Where the soil server's wall time of one pass went. The fields are the
/// file's keys, in the file's (alphabetical) order.
#[derive(Debug, Clone, Copy, PartialEq, Default, Serialize, Deserialize)]
pub struct SoilTiming {
    /// Grid cells (0 for the layered engine).
    pub cells: usize,
    /// Advancing one window, ms.
    pub compute_per_window_ms: f64,
    /// Waiting's share of the soil's time, wait / (compute + wait).
    pub coupling_share: f64,
    /// Cell updates per second of compute, millions.
    pub mcell_per_s: f64,
    /// Advancing windows (kernel substeps and the surface motion), s.
    pub soil_compute_s: f64,
    /// Between the end of a window and the moment every vehicle's next
    /// request was there (IPC round trip plus the vehicles' own step), s.
    pub soil_wait_s: f64,
    /// Soil substeps per coupling window.
    pub substeps_per_window: usize,
    /// Waiting per window, µs.
    pub wait_per_window_us: f64,
    /// Windows advanced with vehicle loads.
    pub windows: u64,
}

impl SoilTiming {
    /// The account of `windows` windows of `substeps_per_window` substeps
    /// over `cells` cells that took `compute_s` to advance and `wait_s` of
    /// waiting, s.
    pub fn of(
        windows: u64,
        substeps_per_window: usize,
        cells: usize,
        compute_s: f64,
        wait_s: f64,
    ) -> Self {
        let per_window = |s: f64| {
            if windows > 0 { s / windows as f64 } else { 0.0 }
        };
        SoilTiming {
            cells,
            compute_per_window_ms: 1e3 * per_window(compute_s),
            coupling_share: if compute_s + wait_s > 0.0 {
                wait_s / (compute_s + wait_s)
            } else {
                0.0
            },
            mcell_per_s: if compute_s > 0.0 {
                (windows * substeps_per_window as u64) as f64 * cells as f64 / compute_s / 1e6
            } else {
                0.0
            },
            soil_compute_s: compute_s,
            soil_wait_s: wait_s,
            substeps_per_window,
            wait_per_window_us: 1e6 * per_window(wait_s),
            windows,
        }
    }

    /// Writes the file at `path`.
    pub fn write(&self, path: &Path) -> Result<(), SoilTimingError> {
        let text = serde_json::to_string_pretty(self).expect("numbers and no maps serialise");
        std::fs::write(path, text + "\n").map_err(|source| SoilTimingError {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Reads the file at `path`: None if it is missing or not an account.
    pub fn read(path: &Path) -> Option<SoilTiming> {
        let text = std::fs::read_to_string(path).ok()?;
        serde_json::from_str(&text).ok()
    }
}

/// `soil_timing.json` could not be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct SoilTimingError {
    /// The file.
    pub path: PathBuf,
    /// The file system's reason.
    pub source: std::io::Error,
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The account's shares and rates from its times, and the file's keys
    /// in order; it reads back as written.
    #[test]
    fn the_account_derives_its_rates_and_reads_back() {
        let t = SoilTiming::of(100, 13, 1000, 2.0, 0.5);
        assert_eq!(t.compute_per_window_ms, 20.0);
        assert_eq!(t.wait_per_window_us, 5000.0);
        assert_eq!(t.coupling_share, 0.2);
        assert_eq!(t.mcell_per_s, 100.0 * 13.0 * 1000.0 / 2.0 / 1e6);
        assert_eq!(
            SoilTiming::of(0, 13, 1000, 0.0, 0.0),
            SoilTiming {
                cells: 1000,
                substeps_per_window: 13,
                ..SoilTiming::default()
            }
        );
        let dir = std::env::temp_dir().join(format!("roadvib-timing-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join(FILE);
        t.write(&path).unwrap();
        let text = std::fs::read_to_string(&path).unwrap();
        let keys: Vec<&str> = text
            .lines()
            .filter_map(|l| l.trim().strip_prefix('"')?.split('"').next())
            .collect();
        let mut sorted = keys.clone();
        sorted.sort();
        assert_eq!(keys, sorted);
        assert_eq!(keys.len(), 9);
        assert_eq!(SoilTiming::read(&path), Some(t));
        std::fs::write(&path, "{}").unwrap();
        assert_eq!(SoilTiming::read(&path), None);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
