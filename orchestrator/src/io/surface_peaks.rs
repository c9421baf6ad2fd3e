//! `surface_peaks.csv`, the largest ground speed over the surface of a
//! pass: one row per surface grid point of the physical model,
//! `x_m,y_m,peak_speed_mm_s,peak_vz_mm_s` (peaks since the last reset).

use super::WriteCsvError;
use std::path::Path;

/// The file's name in a pass folder.
pub const FILE: &str = "surface_peaks.csv";

/// Writes the file at `path` from the solver's `peaks` (m/s).
pub fn write(path: &Path, peaks: &soil::SurfacePeaks) -> Result<(), WriteCsvError> {
    let fail = super::csv_fail(path);
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    w.write_record(["x_m", "y_m", "peak_speed_mm_s", "peak_vz_mm_s"])
        .map_err(fail)?;
    let nx = peaks.x_m.len();
    for (j, y) in peaks.y_m.iter().enumerate() {
        for (i, x) in peaks.x_m.iter().enumerate() {
            let k = j * nx + i;
            w.write_record([
                format!("{x:.4}"),
                format!("{y:.4}"),
                format!("{:.6e}", peaks.peak_speed_m_s[k] * 1e3),
                format!("{:.6e}", peaks.peak_vz_m_s[k] * 1e3),
            ])
            .map_err(fail)?;
        }
    }
    w.flush().map_err(|e| fail(e.into()))?;
    Ok(())
}
