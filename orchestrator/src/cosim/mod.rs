//! Co-simulation over iceoryx2: the soil server process, the vehicle
//! processes, and the orchestrator side that starts and sequences them.
//!
//! The processes are `roadvib` subcommands (`soil serve`, `vehicle run`);
//! the wire types and the transport are in the `protocol` crate. Children
//! run in their own process group (Ctrl-C reaches only the orchestrator,
//! which stops them in order) and watch their parent: a child whose
//! orchestrator died stops by itself.

pub mod children;
pub mod external;
pub mod orchestrate;
pub mod soil_server;
pub mod vehicle_proc;

use std::path::{Path, PathBuf};
use std::sync::OnceLock;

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

static PARENT: OnceLock<u32> = OnceLock::new();

/// Records the process id of the orchestrator that started this child.
pub fn set_parent(pid: u32) {
    let _ = PARENT.set(pid);
}

/// Whether the orchestrator that started this process is still its parent
/// (always true for a process started by hand, without `--parent`).
pub fn parent_alive() -> bool {
    match PARENT.get() {
        Some(&pid) => std::os::unix::process::parent_id() == pid,
        None => true,
    }
}

/// Writes `receivers.csv`: `time_s`, then `<receiver>_v<x|y|z>_mm_s`
/// (velocities in mm/s, z up).
pub fn write_receivers_csv(path: &Path, traces: &[soil::Trace]) -> Result<(), WriteCsvError> {
    let fail = csv_fail(path);
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    let mut header = vec!["time_s".to_string()];
    for t in traces {
        for c in ["x", "y", "z"] {
            header.push(format!("{}_v{c}_mm_s", t.name));
        }
    }
    w.write_record(&header).map_err(fail)?;
    let n = traces.first().map(|t| t.time_s.len()).unwrap_or(0);
    for i in 0..n {
        let mut row = vec![format!("{:.6}", traces[0].time_s[i])];
        for t in traces {
            for v in [&t.vx, &t.vy, &t.vz] {
                row.push(receivers_csv_value(v[i] * 1e3));
            }
        }
        w.write_record(&row).map_err(fail)?;
    }
    w.flush().map_err(|e| fail(e.into()))?;
    Ok(())
}

/// The text of one velocity (mm/s) in `receivers.csv`: seven significant
/// digits, which is all a pass's summary and analyses see of it.
pub fn receivers_csv_value(v_mm_s: f64) -> String {
    format!("{v_mm_s:.6e}")
}

/// Writes `surface_peaks.csv`: one row per surface grid point of the
/// physical model, `x_m,y_m,peak_speed_mm_s,peak_vz_mm_s` (peaks since the
/// last reset).
pub fn write_surface_peaks_csv(
    path: &Path,
    peaks: &soil::SurfacePeaks,
) -> Result<(), WriteCsvError> {
    let fail = csv_fail(path);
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
