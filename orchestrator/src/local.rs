//! One-way coupling in one process: the vehicles' wheel loads, computed
//! first, drive the ground model window by window.
//!
//! This is the reference the co-simulation over shared memory must equal.

use crate::ground::Ground;
use crate::passes::PassLoads;
use crate::snapshots::SnapshotError;
use soil::{EngineError, WheelLoad};
use vehicle::SoilLoad;

/// Why a pass on the ground model stopped.
#[derive(Debug, thiserror::Error)]
pub enum LocalError {
    /// The ground model failed to advance a window.
    #[error("the ground model failed: {0}")]
    Ground(#[source] EngineError),
    /// What was done after a window (a snapshot) failed.
    #[error(transparent)]
    AfterWindow(#[from] SnapshotError),
}

/// How the tyre forces become ground loads: which part, the static ramp (s)
/// and the footprint (m across, m along the road).
#[derive(Debug, Clone, Copy)]
pub struct LoadRule {
    /// Which part of the tyre force.
    pub part: SoilLoad,
    /// Static ramp time, s.
    pub ramp_s: f64,
    /// Footprint across and along the road, m.
    pub footprint_m: (f64, f64),
}

/// The wheel loads of every vehicle at sample `i` of the pass.
pub fn wheel_loads_at(loads: &PassLoads, i: usize, rule: &LoadRule) -> Vec<WheelLoad> {
    let mut out = Vec::new();
    let footprint = rule.footprint_m;
    let t = loads.time_s[i];
    for (vi, v) in loads.vehicles.iter().enumerate() {
        for (wi, w) in v.result.wheels.iter().enumerate() {
            out.push(WheelLoad {
                wheel: soil::WheelId {
                    vehicle: vi as u32,
                    wheel: wi as u32,
                },
                x_m: w.x_m[i],
                y_m: w.y_m[i],
                force_n: rule.part.force_n(w.load_n[i], w.static_n, t, rule.ramp_s),
                footprint_x_m: footprint.0,
                footprint_y_m: footprint.1,
            });
        }
    }
    out
}

/// Runs one pass on `sim` (which the caller has reset or not), one coupling
/// window per vehicle time step, the loads interpolated linearly in time
/// inside each window; `after_window` sees the ground after every window
/// (snapshots, progress).
pub fn run_pass(
    sim: &mut Ground,
    loads: &PassLoads,
    rule: &LoadRule,
    after_window: &mut dyn FnMut(&Ground) -> Result<(), SnapshotError>,
) -> Result<(), LocalError> {
    let mut start = wheel_loads_at(loads, 0, rule);
    for i in 1..loads.time_s.len() {
        let end = wheel_loads_at(loads, i, rule);
        sim.advance_window(&start, &end)
            .map_err(LocalError::Ground)?;
        after_window(sim)?;
        start = end;
    }
    Ok(())
}
