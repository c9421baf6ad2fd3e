//! What a caller needs of a soil engine, whichever it is: the FD grid
//! ([`crate::Simulation`]) or the thin-layer engine
//! ([`crate::layered::LayeredEngine`]). The co-simulation and the
//! in-process run drive either through [`SoilEngine`], with no switch on
//! the engine.

use thiserror::Error;

use crate::layered::{LayeredEngine, LayeredError};
use crate::output::{FootprintMotion, SurfaceField, SurfacePeaks, Trace};
use crate::spec::Engine;
use crate::{BlowUp, Simulation, WheelLoad};

/// A failure while advancing or reading out a soil engine.
#[derive(Debug, Clone, Error)]
pub enum EngineError {
    /// The FD time stepping blew up.
    #[error(transparent)]
    BlowUp(#[from] BlowUp),
    /// The layered engine refused the loads or its eigen-solver failed.
    #[error("layered engine: {0}")]
    Layered(#[from] LayeredError),
    /// A rank of the FD grid split into slabs stopped answering.
    #[error("soil rank {rank}: {what}")]
    Rank {
        /// The rank.
        rank: usize,
        /// What happened.
        what: String,
    },
}

/// A soil engine as the vehicles see it: wheel loads in, window by window;
/// ground motion out (physics.md axes, z up; SI units).
pub trait SoilEngine: Send {
    /// Which engine this is.
    fn kind(&self) -> Engine;

    /// Back to rest: fields, loads and traces forgotten, time 0.
    fn reset(&mut self);

    /// Soil time since the reset (s).
    fn time_s(&self) -> f64;

    /// Soil time steps per coupling window (1 for the layered engine, which
    /// takes one load sample per window).
    fn substeps_per_window(&self) -> usize;

    /// Advances one coupling window. `start` and `end` are the wheel loads
    /// at the window's start and end, index by index the same wheels (their
    /// [`crate::WheelId`] says which); in between force and position are
    /// interpolated linearly.
    fn advance_window(&mut self, start: &[WheelLoad], end: &[WheelLoad])
    -> Result<(), EngineError>;

    /// Vertical surface displacement (m) and velocity (m/s), z up, averaged
    /// over the wheel footprint at each point (x, y) (m). The layered engine
    /// gives zero: it couples one way only.
    fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion>;

    /// The receiver traces as recorded so far: the FD engine's up to now,
    /// the layered engine's as of its last [`Self::finish_traces`] (empty
    /// after a reset).
    fn traces(&self) -> &[Trace];

    /// The receiver traces since the reset, complete up to now. The layered
    /// engine computes them here from every load since the reset (its
    /// expensive step); the FD engine has recorded them as it went.
    fn finish_traces(&mut self) -> Result<&[Trace], EngineError>;

    /// Peak surface velocities since the reset or the last
    /// [`Self::reset_peaks`] (the FD engine only).
    fn surface_peaks(&self) -> Option<SurfacePeaks>;

    /// Forgets the surface peaks (the FD engine only).
    fn reset_peaks(&mut self);

    /// The FD model behind the engine, if it is one on one process
    /// (snapshots and volume fields read its grid).
    fn fd(&self) -> Option<&Simulation> {
        None
    }

    /// The FD grid's plan, if the engine is the FD one (on one process or
    /// on slabs).
    fn plan(&self) -> Option<&crate::Plan> {
        self.fd().map(Simulation::plan)
    }

    /// The vertical surface velocity now on the surface grid (the FD
    /// engine only; see [`Simulation::surface_vz`]).
    fn surface_vz(&self) -> Option<SurfaceField> {
        self.fd().map(Simulation::surface_vz)
    }
}

impl SoilEngine for Simulation {
    fn kind(&self) -> Engine {
        Engine::Fd
    }
    fn reset(&mut self) {
        Simulation::reset(self)
    }
    fn time_s(&self) -> f64 {
        Simulation::time_s(self)
    }
    fn substeps_per_window(&self) -> usize {
        Simulation::substeps_per_window(self)
    }
    fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> Result<(), EngineError> {
        let n = Simulation::substeps_per_window(self);
        Ok(Simulation::advance_window(self, start, end, n)?)
    }
    fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        Simulation::surface_motion(self, points)
    }
    fn traces(&self) -> &[Trace] {
        Simulation::traces(self)
    }
    fn finish_traces(&mut self) -> Result<&[Trace], EngineError> {
        Ok(Simulation::traces(self))
    }
    fn surface_peaks(&self) -> Option<SurfacePeaks> {
        Some(self.surface_peak_velocity())
    }
    fn reset_peaks(&mut self) {
        Simulation::reset_peaks(self)
    }
    fn fd(&self) -> Option<&Simulation> {
        Some(self)
    }
}

impl SoilEngine for LayeredEngine {
    fn kind(&self) -> Engine {
        Engine::Layered
    }
    fn reset(&mut self) {
        LayeredEngine::reset(self)
    }
    fn time_s(&self) -> f64 {
        LayeredEngine::time_s(self)
    }
    fn substeps_per_window(&self) -> usize {
        1
    }
    fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> Result<(), EngineError> {
        Ok(LayeredEngine::advance_window(self, start, end)?)
    }
    fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        LayeredEngine::surface_motion(self, points)
    }
    fn traces(&self) -> &[Trace] {
        LayeredEngine::traces(self)
    }
    fn finish_traces(&mut self) -> Result<&[Trace], EngineError> {
        Ok(self.compute_traces()?)
    }
    fn surface_peaks(&self) -> Option<SurfacePeaks> {
        None
    }
    fn reset_peaks(&mut self) {}
}
