//! The ground's half of a pass's life cycle, the same in this process
//! (`--in-process`) and in the soil server of a co-simulation: start the
//! pass at rest or where the last one left the ground, advance it window
//! by window (taking the snapshots that fall due), and flush the pass's
//! files (receivers, surface peaks, snapshots) with the receivers' peaks.

use crate::run::ground::{Ground, GroundError};
use crate::run::peaks::ReceiverPeaks;
use crate::run::snapshots::{Recorder, SnapshotError, SnapshotPlan};
use crate::scenario::Scenario;
use soil::{EngineError, WheelLoad};
use std::path::{Path, PathBuf};

/// How a pass finds the ground.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum PassStart {
    /// Reset to rest first.
    AtRest,
    /// As the previous pass left it (`continue_previous`).
    Continue,
}

impl PassStart {
    /// How pass `p` of `scn` starts: a pass continues the ground only if
    /// it asks to and there is a previous pass (the first finds a model
    /// at rest either way).
    pub fn of(scn: &Scenario, p: usize) -> PassStart {
        if p > 0 && scn.file.passes[p].continue_previous {
            PassStart::Continue
        } else {
            PassStart::AtRest
        }
    }
}

/// Why a window of a pass failed.
#[derive(Debug, thiserror::Error)]
pub enum WindowError {
    /// The ground model failed to advance.
    #[error(transparent)]
    Engine(#[from] EngineError),
    /// A snapshot due after the window could not be written.
    #[error(transparent)]
    Snapshot(#[from] SnapshotError),
}

/// Why the files of a pass could not be written.
#[derive(Debug, thiserror::Error)]
pub enum FlushError {
    /// The pass folder could not be created.
    #[error("{}: {source}", path.display())]
    Dir {
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// `receivers.csv` or `surface_peaks.csv` could not be written.
    #[error(transparent)]
    Outputs(#[from] GroundError),
    /// The snapshot files could not be written.
    #[error(transparent)]
    Snapshots(#[from] SnapshotError),
}

/// The pass being computed: its index, its folder and its snapshots.
struct Current {
    index: usize,
    dir: PathBuf,
    recorder: Recorder,
}

/// The ground model of a run and the pass it is computing.
pub struct PassGround {
    ground: Ground,
    current: Option<Current>,
}

impl PassGround {
    /// The ground model `ground`, no pass begun.
    pub fn new(ground: Ground) -> PassGround {
        PassGround {
            ground,
            current: None,
        }
    }

    /// The ground model.
    pub fn ground(&self) -> &Ground {
        &self.ground
    }

    /// Begins pass `p` of `scn`, whose files go to its folder `dir`:
    /// resets the ground if `start` says so and plans its snapshots. An
    /// index beyond the scenario's passes begins none (no snapshots; `dir`
    /// is not used).
    pub fn begin(&mut self, scn: &Scenario, dir: &Path, p: usize, start: PassStart) {
        if start == PassStart::AtRest {
            self.ground.reset();
        }
        let start_s = self.ground.time_s();
        self.current = scn.file.passes.get(p).map(|pass| Current {
            index: p,
            dir: dir.to_path_buf(),
            recorder: Recorder::new(SnapshotPlan::for_pass(scn, pass), start_s),
        });
    }

    /// Soil time since the start of the pass, s (the soil time before
    /// any pass has begun).
    pub fn pass_time_s(&self) -> f64 {
        self.ground.time_s() - self.current.as_ref().map_or(0.0, |c| c.recorder.start_s())
    }

    /// One coupling window, the loads interpolated from `start` to `end`,
    /// then the snapshots due (of the FD grid: the layered engine has no
    /// field).
    pub fn advance(&mut self, start: &[WheelLoad], end: &[WheelLoad]) -> Result<(), WindowError> {
        self.ground.advance_window(start, end)?;
        if let Some(c) = self.current.as_mut() {
            c.recorder.after_window(self.ground.soil_engine(), &c.dir)?;
        }
        Ok(())
    }

    /// Writes the files of pass `p` into `dir` (`receivers.csv`, the FD
    /// engine's `surface_peaks.csv`, and the snapshots if `p` is the pass
    /// begun) and returns the receivers' peaks.
    pub fn flush(&mut self, p: usize, dir: &Path) -> Result<ReceiverPeaks, FlushError> {
        std::fs::create_dir_all(dir).map_err(|source| FlushError::Dir {
            path: dir.to_path_buf(),
            source,
        })?;
        let peaks = ReceiverPeaks::of_traces(self.ground.write_pass_outputs(dir)?);
        if let (Some(c), Some(peaks)) = (&self.current, self.ground.surface_peaks())
            && c.index == p
        {
            c.recorder.write(dir, &peaks)?;
        }
        Ok(peaks)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_pass_starts_at_rest_or_where_the_last_left_the_ground_and_flushes_its_peaks() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/quick.toml");
        let scn = Scenario::load(&path).unwrap();
        let spec = scn.file.soil.as_ref().unwrap();
        let window = scn.file.simulation.window_s;
        let ground = Ground::build(spec, &scn.file.receivers, window, 1, 1).unwrap();
        let mut soil = PassGround::new(ground);
        let out = std::env::temp_dir().join(format!("roadvib-soil-pass-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&out);
        // A wheel standing beside the receiver x4 (4 m, 0.95 m).
        let load = WheelLoad {
            wheel: soil::WheelId {
                vehicle: 0,
                wheel: 0,
            },
            x_m: 3.5,
            y_m: 0.95,
            force_n: 1e4,
            footprint_x_m: spec.footprint_x_m,
            footprint_y_m: spec.footprint_y_m,
        };
        let dir = out.join("truck-30kmh");
        soil.begin(&scn, &dir, 0, PassStart::AtRest);
        for _ in 0..40 {
            soil.advance(&[load], &[load]).unwrap();
        }
        assert!((soil.pass_time_s() - 40.0 * window).abs() < 1e-9);
        let peaks = soil.flush(0, &dir).unwrap();
        assert_eq!(
            peaks,
            ReceiverPeaks::read_csv(&dir.join("receivers.csv")).unwrap()
        );
        assert!(peaks.get("x4", "z").unwrap() > 0.0, "{peaks:?}");
        assert!(dir.join("surface_peaks.csv").is_file());
        assert!(dir.join("surface_snapshots.csv").is_file());

        // A continued pass starts where the last one left the ground.
        let before = soil.ground().time_s();
        soil.begin(&scn, &out.join("car-30kmh"), 1, PassStart::Continue);
        assert_eq!((soil.ground().time_s(), soil.pass_time_s()), (before, 0.0));
        soil.advance(&[], &[]).unwrap();
        // A flush for another pass than the one begun has no snapshots.
        let other = out.join("other");
        soil.flush(0, &other).unwrap();
        assert!(other.join("receivers.csv").is_file());
        assert!(!other.join("surface_snapshots.csv").exists());

        soil.begin(&scn, &out.join("car-30kmh"), 1, PassStart::AtRest);
        assert_eq!(soil.ground().time_s(), 0.0);
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn only_a_later_pass_that_asks_continues_the_ground() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/quick.toml");
        let mut scn = Scenario::load(&path).unwrap();
        for p in &mut scn.file.passes {
            p.continue_previous = true;
        }
        assert_eq!(PassStart::of(&scn, 0), PassStart::AtRest);
        assert_eq!(PassStart::of(&scn, 1), PassStart::Continue);
        scn.file.passes[1].continue_previous = false;
        assert_eq!(PassStart::of(&scn, 1), PassStart::AtRest);
    }
}
