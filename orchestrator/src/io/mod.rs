//! The result files of a run, one module per file format: its writer, its
//! reader where roadvib reads the file back, and the typed contents between
//! them.
//!
//! - [`axle_loads`]: `axle_loads.csv`, the axle loads of a pass.
//! - [`receivers`]: `receivers.csv`, the ground velocity at the receivers.
//! - [`surface_peaks`]: `surface_peaks.csv`, the peak ground speed over
//!   the surface.
//! - [`soil_timing`]: `soil_timing.json`, where the soil server's time of a
//!   co-simulated pass went.
//! - [`vtk`], [`vtk_series`]: the ParaView files of `[output]` (surface and
//!   volume snapshots and their time series).
//! - [`output_dir`]: the result folder itself, renamed into place only
//!   when every file of it is written.

pub mod axle_loads;
pub mod output_dir;
pub mod receivers;
pub mod soil_timing;
pub mod surface_peaks;
pub mod vtk;
pub mod vtk_series;

use std::path::{Path, PathBuf};

/// A table of a pass (`receivers.csv`, `surface_peaks.csv`) that could not
/// be written.
#[derive(Debug, thiserror::Error)]
#[error("{}: {source}", path.display())]
pub struct WriteCsvError {
    /// The file.
    pub path: PathBuf,
    /// The file system's or the CSV writer's reason.
    pub source: csv::Error,
}

/// The error of writing `path` from a CSV writer's error.
fn csv_fail(path: &Path) -> impl Fn(csv::Error) -> WriteCsvError + Copy + '_ {
    move |source| WriteCsvError {
        path: path.to_path_buf(),
        source,
    }
}

/// The CSV file at `path` opened for its records, and its header.
fn open_csv(path: &Path) -> Result<(csv::Reader<std::fs::File>, Vec<String>), csv::Error> {
    // `#` lines and blanks around cells are allowed, as in a table edited
    // by hand
    let mut r = csv::ReaderBuilder::new()
        .comment(Some(b'#'))
        .trim(csv::Trim::All)
        .from_path(path)?;
    let header = r.headers()?.iter().map(str::to_string).collect();
    Ok((r, header))
}
