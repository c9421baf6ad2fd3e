//! Snapshots of the ground's velocity while the wheels cross the obstacles:
//! when they are taken (from `[output]`), capturing them as the soil
//! advances, and their files.
//!
//! Files of a pass folder: `surface_snapshots.csv` (columns `snapshot`,
//! `time_s`, `x_m`, `y_m`, `vz_mm_s`; time from the start of the pass, vz
//! positive up) and, with `[output] vtk`, `vtk/surface_vz_NNN.vtk`,
//! `vtk/surface_peaks.vtk`, `vtk/volume_v_NNN.vtk` (with `vtk_volume`),
//! `vtk/times.csv`, the XML copies of the surface snapshots
//! `vtk/surface_vz_NNN.vti` and the time collections ParaView reads
//! (`vtk/surface_vz.pvd` of the `.vti` files, `vtk/surface_vz.vtk.series`
//! and `vtk/volume_v.vtk.series` of the legacy files; see
//! `crate::io::vtk_series`).

use crate::io::vtk_series::{SeriesMember, write_pvd, write_series};
use crate::scenario::{PassSpec, Scenario};
use soil::{SoilEngine, SurfaceField};
use std::path::{Path, PathBuf};

/// A snapshot file that could not be written.
#[derive(Debug, thiserror::Error)]
pub enum SnapshotError {
    /// `surface_snapshots.csv`: the file system or the CSV writer failed.
    #[error("{}: {source}", path.display())]
    Csv {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: csv::Error,
    },
    /// A VTK file, its folder or `vtk/times.csv`.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

fn io_fail(path: &Path, source: std::io::Error) -> SnapshotError {
    SnapshotError::Io {
        path: path.to_path_buf(),
        source,
    }
}

/// Time after the waves of the last rear axle leaving the last obstacle
/// have reached the farthest receiver that default snapshots still cover,
/// s: the wave train behind that front is still on the map then.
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
    ///
    /// Default times (`snapshots = n`) are spread evenly over the part of
    /// the pass where the ground at the receivers moves (see
    /// [`moving_span_s`]): one snapshot at its middle, two or more from its
    /// start to its end.
    pub fn for_pass(scn: &Scenario, pass: &PassSpec) -> SnapshotPlan {
        let o = &scn.file.output;
        let duration = crate::run::passes::duration_of(scn, pass);
        let times: Vec<f64> = match &o.snapshot_times_s {
            Some(t) => t.clone(),
            None => {
                let n = o.snapshots;
                let (t0, t1) = moving_span_s(scn, pass);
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

/// The part of `pass` (s from its start) in which the ground at the
/// receivers moves, which the default snapshots cover.
///
/// It starts when the first wave from the first wheel to reach an obstacle
/// arrives at the nearest receiver: the time that wheel reaches the
/// obstacle's start plus the distance (m) to that receiver over the shear
/// speed of the top subgrade layer (m/s). Before that the dynamic wheel
/// loads are zero on the flat approach, so a map there is blank. It ends
/// [`AFTER_CROSSING_S`] after the wave from the last rear axle leaving the
/// last obstacle has reached the farthest receiver, or at the end of the
/// pass if that comes first: the tail of a pass (the vehicle settling for
/// `settle_s` beyond the obstacle) shows a ground nearly at rest. The shear
/// speed bounds the Rayleigh speed from above (c_R is about 0.9 c_s), so
/// the span opens at the earliest arrival of the surface waves. Without
/// obstacles, receivers or a subgrade with a shear speed, the whole pass.
pub fn moving_span_s(scn: &Scenario, pass: &PassSpec) -> (f64, f64) {
    let duration = crate::run::passes::duration_of(scn, pass);
    let whole = (0.0, duration);
    if scn.road_of(pass).obstacles().is_empty() {
        return whole;
    }
    let (start_m, end_m) = crate::run::passes::obstacle_span(scn, pass);
    let vs = scn
        .file
        .soil
        .as_ref()
        .and_then(|s| s.subgrade().ok())
        .and_then(|m| m.first().map(|l| l.vs))
        .filter(|v| v.is_finite() && *v > 0.0);
    let half = scn
        .file
        .soil
        .as_ref()
        .is_some_and(|s| s.domain == soil::Domain::Half);
    let mut t0 = f64::INFINITY;
    let mut t1 = f64::NEG_INFINITY;
    for pv in &pass.vehicles {
        let (t_in, t_out) = crate::run::passes::obstacle_crossing_s(scn, pass, pv);
        // Distances (m) from the wheel tracks at the obstacle's start and
        // end to the nearest and farthest receiver; the mirror image of a
        // wheel across the symmetry plane of a half domain is a load too.
        let (mut near, mut far) = (f64::INFINITY, 0.0_f64);
        for w in scn.wheels(pv) {
            let xw = pv.lane_offset_m + w.x_offset_m;
            let xw = if half { xw.abs() } else { xw };
            for r in &scn.file.receivers {
                let d = |y: f64| {
                    ((r.x_m - xw).powi(2) + (r.y_m - y).powi(2) + r.depth_m.powi(2)).sqrt()
                };
                near = near.min(d(start_m));
                far = far.max(d(end_m));
            }
        }
        let (delay_in, delay_out) = match vs {
            Some(vs) if near.is_finite() => (near / vs, far / vs),
            _ => (0.0, 0.0),
        };
        t0 = t0.min(t_in + delay_in);
        t1 = t1.max(t_out + delay_out + AFTER_CROSSING_S);
    }
    let t0 = t0.max(0.0);
    let t1 = t1.min(duration);
    if t0.is_finite() && t1.is_finite() && t1 > t0 {
        (t0, t1)
    } else {
        whole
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
    pub fn after_window(&mut self, sim: &dyn SoilEngine, pdir: &Path) -> Result<(), SnapshotError> {
        let Some(dt_s) = sim.plan().map(|p| p.dt_s) else {
            return Ok(());
        };
        let t = sim.time_s() - self.start_s;
        while let Some(&due) = self.plan.times_s.get(self.surface.len()) {
            // Half a substep of slack: the window ends land on multiples of
            // dt that rounding puts just below a requested time.
            if t + 0.5 * dt_s < due {
                break;
            }
            let Some(mut field) = sim.surface_vz() else {
                return Ok(());
            };
            field.time_s = t;
            let k = self.surface.len();
            self.surface.push(field);
            // on slabs the ground has no whole grid to write: `roadvib run`
            // refuses volume files with --soil-ranks before it starts
            if let (true, Some(sim)) = (self.plan.vtk_volume, sim.fd()) {
                let dir = pdir.join("vtk");
                let path = dir.join(format!("volume_v_{k:03}.vtk"));
                std::fs::create_dir_all(&dir)
                    .and_then(|_| {
                        crate::io::vtk::write_volume_velocity(
                            &path,
                            &format!("roadvib ground velocity at t = {t:.4} s"),
                            &sim.volume_velocity(),
                        )
                    })
                    .map_err(|e| io_fail(&path, e))?;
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
    pub fn write(&self, pdir: &Path, peaks: &soil::SurfacePeaks) -> Result<(), SnapshotError> {
        let path = pdir.join("surface_snapshots.csv");
        write_snapshots_csv(&path, &self.surface)?;
        if !self.plan.vtk {
            return Ok(());
        }
        let dir = pdir.join("vtk");
        let fail = io_fail;
        std::fs::create_dir_all(&dir).map_err(|e| fail(&dir, e))?;
        let mut times = String::from("snapshot,time_s,surface_file,volume_file\n");
        let (mut legacy, mut xml, mut volumes) = (Vec::new(), Vec::new(), Vec::new());
        let member = |time_s: f64, file: &str| SeriesMember {
            time_s,
            file: file.to_string(),
        };
        for (k, f) in self.surface.iter().enumerate() {
            let name = format!("surface_vz_{k:03}.vtk");
            let p = dir.join(&name);
            let mm: Vec<f64> = f.vz_m_s.iter().map(|v| v * 1e3).collect();
            crate::io::vtk::write_surface_scalar(
                &p,
                &format!("roadvib surface vz (mm/s, up) at t = {:.4} s", f.time_s),
                &f.x_m,
                &f.y_m,
                "vz_mm_s",
                &mm,
            )
            .map_err(|e| fail(&p, e))?;
            let xml_name = format!("surface_vz_{k:03}.vti");
            let p = dir.join(&xml_name);
            crate::io::vtk::write_surface_scalar_xml(&p, &f.x_m, &f.y_m, "vz_mm_s", &mm, f.time_s)
                .map_err(|e| fail(&p, e))?;
            legacy.push(member(f.time_s, &name));
            xml.push(member(f.time_s, &xml_name));
            let volume = if k < self.volume_files {
                let v = format!("volume_v_{k:03}.vtk");
                volumes.push(member(f.time_s, &v));
                v
            } else {
                String::new()
            };
            times.push_str(&format!("{k},{:.6},{name},{volume}\n", f.time_s));
        }
        let collections = [
            ("surface_vz.pvd", &xml, true),
            ("surface_vz.vtk.series", &legacy, false),
            ("volume_v.vtk.series", &volumes, false),
        ];
        for (file, members, pvd) in collections {
            if members.is_empty() {
                continue;
            }
            let p = dir.join(file);
            if pvd {
                write_pvd(&p, members)
            } else {
                write_series(&p, members)
            }
            .map_err(|e| fail(&p, e))?;
        }
        let p = dir.join("surface_peaks.vtk");
        let mm: Vec<f64> = peaks.peak_speed_m_s.iter().map(|v| v * 1e3).collect();
        crate::io::vtk::write_surface_scalar(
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
pub fn write_snapshots_csv(path: &Path, snaps: &[SurfaceField]) -> Result<(), SnapshotError> {
    let fail = |source: csv::Error| SnapshotError::Csv {
        path: path.to_path_buf(),
        source,
    };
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
    w.flush().map_err(|e| fail(e.into()))
}
