//! The in-process backend (`roadvib run --in-process`): one-way coupling
//! in this process. The vehicles' wheel loads, computed first, drive the
//! ground model window by window; the reference the co-simulation must
//! equal.

use crate::io::axle_loads::{self, WriteAxleLoadsError};
use crate::run::RunError;
use crate::run::ground::{Ground, GroundError};
use crate::run::passes::{PassLoads, SimulatePassError};
use crate::run::sequence::{Backend, PassContext};
use crate::run::snapshots::SnapshotError;
use crate::run::soil_pass::{FlushError, PassGround, WindowError};
use crate::run::summary::PassOutcome;
use crate::scenario::Scenario;
use soil::{EngineError, WheelLoad};
use vehicle::SoilLoad;

/// Why a pass computed in this process stopped (the run with it).
#[derive(Debug, thiserror::Error)]
pub enum InProcessError {
    /// The ground model could not be built.
    #[error(transparent)]
    Build(#[from] GroundError),
    /// The vehicles of the pass could not be simulated.
    #[error(transparent)]
    Vehicles(#[from] SimulatePassError),
    /// The ground model failed to advance a window.
    #[error("pass {pass:?}: the ground model failed: {source}")]
    Ground {
        /// The pass.
        pass: String,
        /// The engine's reason.
        source: EngineError,
    },
    /// A snapshot due after a window could not be written.
    #[error("pass {pass:?}: {source}")]
    Snapshot {
        /// The pass.
        pass: String,
        /// Why.
        source: SnapshotError,
    },
    /// `axle_loads.csv` could not be written.
    #[error(transparent)]
    AxleLoads(#[from] WriteAxleLoadsError),
    /// The pass's receivers, surface peaks or snapshots could not be written.
    #[error(transparent)]
    Flush(#[from] FlushError),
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

/// The passes of a run computed in this process, on one ground model.
pub struct InProcess<'a> {
    scn: &'a Scenario,
    soil: PassGround,
    rule: LoadRule,
}

impl<'a> InProcess<'a> {
    /// Builds the ground model of `scn` (`threads` worker threads, or
    /// `ranks` slabs of one thread each).
    pub fn new(scn: &'a Scenario, threads: usize, ranks: usize) -> Result<Self, InProcessError> {
        let spec = scn.file.soil.as_ref().expect("checked by the caller");
        let window = scn.file.simulation.window_s;
        let ground = Ground::build(spec, &scn.file.receivers, window, threads, ranks)?;
        Ok(InProcess {
            scn,
            soil: PassGround::new(ground),
            rule: LoadRule {
                part: scn.file.simulation.soil_load,
                ramp_s: scn.file.simulation.static_ramp_s,
                footprint_m: (spec.footprint_x_m, spec.footprint_y_m),
            },
        })
    }

    /// Computes one pass; its files go to `ctx.dir`.
    fn pass(&mut self, ctx: &PassContext) -> Result<PassOutcome, InProcessError> {
        let (scn, pass) = (self.scn, ctx.pass);
        let loads = crate::run::passes::simulate_pass(scn, pass)?;
        self.soil.begin(scn, ctx.dir, ctx.index, ctx.start);
        let (dt, cells) = self
            .soil
            .ground()
            .plan()
            .map_or((scn.file.simulation.window_s, 0), |p| (p.dt_s, p.cells));
        let mut progress = ctx.progress(dt, cells);
        // One coupling window per vehicle time step, the loads
        // interpolated linearly in time inside each window.
        let mut start = wheel_loads_at(&loads, 0, &self.rule);
        for i in 1..loads.time_s.len() {
            let end = wheel_loads_at(&loads, i, &self.rule);
            self.soil.advance(&start, &end).map_err(|e| match e {
                WindowError::Engine(source) => InProcessError::Ground {
                    pass: pass.name.clone(),
                    source,
                },
                WindowError::Snapshot(source) => InProcessError::Snapshot {
                    pass: pass.name.clone(),
                    source,
                },
            })?;
            progress.update(self.soil.pass_time_s());
            start = end;
        }
        progress.finish();
        loads.axle_loads().write(&ctx.dir.join(axle_loads::FILE))?;
        Ok(PassOutcome::Done(self.soil.flush(ctx.index, ctx.dir)?))
    }
}

impl Backend for InProcess<'_> {
    fn mode(&self) -> &'static str {
        "in-process"
    }

    fn run_pass(&mut self, ctx: &PassContext) -> Result<PassOutcome, RunError> {
        Ok(self.pass(ctx)?)
    }
}
