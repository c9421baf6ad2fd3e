//! Snapshots of the ground's velocity while the wheels cross the obstacles:
//! when they are taken (from `[output]`), capturing them as the soil
//! advances, and their files.
//!
//! Files of a pass folder: `surface_snapshots.csv` (columns `snapshot`,
//! `time_s`, `x_m`, `y_m`, `vz_mm_s`; time from the start of the pass, vz
//! positive up) and, with `[output] vtk`, `vtk/surface_vz_NNN.vtk`,
//! `vtk/surface_peaks.vtk`, `vtk/volume_v_NNN.vtk` (with `vtk_volume`) and
//! `vtk/times.csv`.

use crate::cli::CliError;
use crate::scenario::{PassSpec, Scenario};
use soil::{Simulation, SurfaceField};
use std::path::Path;

/// Time after the last rear axle leaves the last obstacle that default
/// snapshots still cover, s: the waves it sent are then still near the road.
const AFTER_CROSSING_S: f64 = 0.2;

/// When and what to capture during one pass.
#[derive(Debug, Clone, PartialEq)]
pub struct SnapshotPlan {
    /// Snapshot times from the start of the pass (s), increasing.
    pub times_s: Vec<f64>,
    /// Write VTK files of the surface snapshots and peaks.
    pub vtk: bool,
    /// Write VTK files of the volume at each snapshot.
    pub vtk_volume: bool,
}

impl SnapshotPlan {
    /// The plan of `pass` from the scenario's `[output]` table; snapshot
    /// times beyond the pass duration are dropped.
    pub fn for_pass(scn: &Scenario, pass: &PassSpec) -> SnapshotPlan {
        let o = &scn.file.output;
        let duration = crate::passes::duration_of(scn, pass);
        let times: Vec<f64> = match &o.snapshot_times_s {
            Some(t) => t.clone(),
            None => {
                let n = o.snapshots;
                let (mut t0, mut t1) = pass
                    .vehicles
                    .iter()
                    .map(|pv| crate::passes::obstacle_crossing_s(scn, pv))
                    .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), (s, e)| {
                        (a.min(s), b.max(e))
                    });
                if scn.road.obstacles().is_empty() || !(t0.is_finite() && t1 > t0) {
                    (t0, t1) = (0.0, duration);
                } else {
                    t1 = (t1 + AFTER_CROSSING_S).min(duration);
                }
                let t0 = t0.max(0.0);
                match n {
                    0 => Vec::new(),
                    1 => vec![0.5 * (t0 + t1)],
                    _ => (0..n)
                        .map(|k| t0 + (t1 - t0) * k as f64 / (n - 1) as f64)
                        .collect(),
                }
            }
        };
        SnapshotPlan {
            times_s: times
                .into_iter()
                .filter(|&t| t <= duration + 1e-9)
                .collect(),
            vtk: o.vtk,
            vtk_volume: o.vtk_volume,
        }
    }
}

/// Captures the snapshots of one pass as the soil advances.
#[derive(Debug)]
pub struct Recorder {
    plan: SnapshotPlan,
    /// Soil time at the start of the pass (s): non-zero for a pass that
    /// continues the previous one without a reset.
    start_s: f64,
    surface: Vec<SurfaceField>,
    volume_files: usize,
}

impl Recorder {
    /// A recorder for a pass starting at soil time `start_s`.
    pub fn new(plan: SnapshotPlan, start_s: f64) -> Recorder {
        Recorder {
            plan,
            start_s,
            surface: Vec::new(),
            volume_files: 0,
        }
    }

    /// Called after every coupling window: takes each snapshot whose time
    /// has been reached (at the first window end at or after it, so at most
    /// one window late). Volume files are written at once into `pdir/vtk`
    /// (a volume is too large to keep).
    pub fn after_window(&mut self, sim: &Simulation, pdir: &Path) -> Result<(), CliError> {
        let t = sim.time_s() - self.start_s;
        while let Some(&due) = self.plan.times_s.get(self.surface.len()) {
            // Half a substep of slack: the window ends land on multiples of
            // dt that rounding puts just below a requested time.
            if t + 0.5 * sim.dt_s() < due {
                break;
            }
            let mut field = sim.surface_vz();
            field.time_s = t;
            let k = self.surface.len();
            self.surface.push(field);
            if self.plan.vtk_volume {
                let dir = pdir.join("vtk");
                let path = dir.join(format!("volume_v_{k:03}.vtk"));
                std::fs::create_dir_all(&dir)
                    .and_then(|_| {
                        crate::vtk::write_volume_velocity(
                            &path,
                            &format!("roadvib ground velocity at t = {t:.4} s"),
                            &sim.volume_velocity(),
                        )
                    })
                    .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))?;
                self.volume_files += 1;
            }
        }
        Ok(())
    }

    /// Soil time at the start of the pass (s).
    pub fn start_s(&self) -> f64 {
        self.start_s
    }

    /// The snapshots taken so far.
    pub fn snapshots(&self) -> &[SurfaceField] {
        &self.surface
    }

    /// Writes `surface_snapshots.csv` and, if asked, the surface VTK files
    /// (the snapshots, `peaks` and `vtk/times.csv`) into `pdir`.
    pub fn write(&self, pdir: &Path, peaks: &soil::SurfacePeaks) -> Result<(), CliError> {
        let path = pdir.join("surface_snapshots.csv");
        write_snapshots_csv(&path, &self.surface)?;
        if !self.plan.vtk {
            return Ok(());
        }
        let dir = pdir.join("vtk");
        let fail = |p: &Path, e: std::io::Error| CliError::Failed(format!("{}: {e}", p.display()));
        std::fs::create_dir_all(&dir).map_err(|e| fail(&dir, e))?;
        let mut times = String::from("snapshot,time_s,surface_file,volume_file\n");
        for (k, f) in self.surface.iter().enumerate() {
            let name = format!("surface_vz_{k:03}.vtk");
            let p = dir.join(&name);
            let mm: Vec<f64> = f.vz_m_s.iter().map(|v| v * 1e3).collect();
            crate::vtk::write_surface_scalar(
                &p,
                &format!("roadvib surface vz (mm/s, up) at t = {:.4} s", f.time_s),
                &f.x_m,
                &f.y_m,
                "vz_mm_s",
                &mm,
            )
            .map_err(|e| fail(&p, e))?;
            let volume = if k < self.volume_files {
                format!("volume_v_{k:03}.vtk")
            } else {
                String::new()
            };
            times.push_str(&format!("{k},{:.6},{name},{volume}\n", f.time_s));
        }
        let p = dir.join("surface_peaks.vtk");
        let mm: Vec<f64> = peaks.peak_speed_m_s.iter().map(|v| v * 1e3).collect();
        crate::vtk::write_surface_scalar(
            &p,
            "roadvib peak surface speed |v| (mm/s) over the pass",
            &peaks.x_m,
            &peaks.y_m,
            "peak_speed_mm_s",
            &mm,
        )
        .map_err(|e| fail(&p, e))?;
        let p = dir.join("times.csv");
        std::fs::write(&p, times).map_err(|e| fail(&p, e))
    }
}

/// Writes `surface_snapshots.csv` (see the module documentation); a file
/// with the header only when no snapshot was taken.
pub fn write_snapshots_csv(path: &Path, snaps: &[SurfaceField]) -> Result<(), CliError> {
    let fail = |e: csv::Error| CliError::Failed(format!("{}: {e}", path.display()));
    let mut w = csv::Writer::from_path(path).map_err(fail)?;
    w.write_record(["snapshot", "time_s", "x_m", "y_m", "vz_mm_s"])
        .map_err(fail)?;
    for (k, f) in snaps.iter().enumerate() {
        let nx = f.x_m.len();
        for (j, y) in f.y_m.iter().enumerate() {
            for (i, x) in f.x_m.iter().enumerate() {
                w.write_record([
                    k.to_string(),
                    format!("{:.6}", f.time_s),
                    format!("{x:.4}"),
                    format!("{y:.4}"),
                    format!("{:.6e}", f.vz_m_s[j * nx + i] * 1e3),
                ])
                .map_err(fail)?;
            }
        }
    }
    w.flush()
        .map_err(|e| CliError::Failed(format!("{}: {e}", path.display())))
}
