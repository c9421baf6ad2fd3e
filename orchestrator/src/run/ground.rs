//! The soil engine of a run, whichever `[soil] engine` chose: the
//! finite-difference grid or the thin-layer engine, behind the few methods
//! the soil server and the in-process runner need.
//!
//! Outputs per pass: `receivers.csv` from both engines; `surface_peaks.csv`
//! from the FD engine only (the layered engine computes the receivers
//! alone).

use crate::io::WriteCsvError;
use crate::run::memory::MemoryError;
use serde_json::{Value, json};
use soil::layered::LayeredEngine;
use soil::{
    Engine, EngineError, FootprintMotion, ReceiverSpec, Simulation, SoilEngine, SoilSpec, Trace,
    WheelLoad,
};
use std::path::Path;

/// Why the ground model could not be built or its pass files written.
#[derive(Debug, thiserror::Error)]
pub enum GroundError {
    /// The FD grid could not be planned or built from the `[soil]` table.
    #[error("soil: {0}")]
    Fd(#[source] soil::BuildError),
    /// The FD grid needs more memory than the machine has.
    #[error(transparent)]
    Memory(#[from] MemoryError),
    /// The layered engine could not be built from the `[soil]` table.
    #[error("soil (layered engine): {0}")]
    Layered(#[source] soil::SpecError),
    /// The FD grid cannot be split into the slabs asked for.
    #[error("soil (--soil-ranks): {0}")]
    Split(#[source] soil::split::SplitError),
    /// Slabs of a ground model other than the FD grid.
    #[error(
        "--soil-ranks {ranks}: only the FD engine splits into slabs (the layered engine runs its \
         frequencies in parallel on one process); use --soil-ranks 1"
    )]
    RanksNeedFd {
        /// The ranks asked for.
        ranks: usize,
    },
    /// The receiver traces could not be finished (the layered engine
    /// computes them at the end of the pass).
    #[error("soil: {0}")]
    Traces(#[source] EngineError),
    /// `receivers.csv` or `surface_peaks.csv` could not be written.
    #[error(transparent)]
    Write(#[from] WriteCsvError),
}

/// The ground model of a run: one of the soil engines, driven through
/// [`SoilEngine`].
pub struct Ground(Box<dyn SoilEngine>);

impl Ground {
    /// Builds the engine `spec.engine` asks for; `threads` worker threads,
    /// or (FD, `ranks` > 1) the grid split into `ranks` slabs along y, one
    /// thread each ([`soil::split`]).
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        threads: usize,
        ranks: usize,
    ) -> Result<Self, GroundError> {
        if ranks > 1 {
            Self::fits_on_slabs(spec, receivers, window_s, ranks)?;
            return soil::split::SplitEngine::build(spec, receivers, window_s, ranks)
                .map(|e| Ground(Box::new(e)))
                .map_err(GroundError::Split);
        }
        match spec.engine {
            Engine::Fd => {
                // The plan is cheap and allocates nothing: its memory
                // estimate is checked against the machine before the grid
                // exists.
                let plan = soil::plan(spec, receivers, window_s).map_err(GroundError::Fd)?;
                crate::run::memory::ensure_fits(
                    &format!("the soil grid ({})", crate::run::memory::grid_text(&plan)),
                    plan.memory_bytes as f64,
                    "; use a larger soil.h_m or a smaller domain",
                )?;
                Simulation::build(spec, receivers, window_s, soil::Parallelism::Rayon(threads))
                    .map(|s| Ground(Box::new(s)))
                    .map_err(GroundError::Fd)
            }
            Engine::Layered => LayeredEngine::build(spec, receivers, window_s, threads)
                .map(|e| Ground(Box::new(e)))
                .map_err(GroundError::Layered),
        }
    }

    /// The engine `engine` (the split grid of an MPI job's rank 0).
    pub fn from_engine(engine: Box<dyn SoilEngine>) -> Self {
        Ground(engine)
    }

    /// Refuses `ranks` slabs of `spec`'s grid on this machine if the
    /// ground is not the FD grid, or if their arrays do not fit its memory
    /// (each slab holds its own y planes and its halo).
    pub fn fits_on_slabs(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        ranks: usize,
    ) -> Result<(), GroundError> {
        if spec.engine != Engine::Fd {
            return Err(GroundError::RanksNeedFd { ranks });
        }
        let plan = soil::plan(spec, receivers, window_s).map_err(GroundError::Fd)?;
        // each rank holds its own planes and its halo; on this machine all
        let per_rank = soil::split::memory_per_rank(spec, receivers, window_s, ranks)
            .map_err(GroundError::Split)?;
        crate::run::memory::ensure_fits(
            &format!(
                "the soil grid on {ranks} slabs ({}, each slab with its own y planes and its halo)",
                crate::run::memory::grid_text(&plan)
            ),
            per_rank.iter().sum::<usize>() as f64,
            "; use fewer --soil-ranks, a larger soil.h_m or a smaller domain",
        )?;
        Ok(())
    }

    /// The finite-difference model, if this is it on one process (its
    /// fields feed the snapshots and VTK files).
    pub fn fd(&self) -> Option<&Simulation> {
        self.0.fd()
    }

    /// The engine itself (the snapshots read it).
    pub fn soil_engine(&self) -> &dyn SoilEngine {
        self.0.as_ref()
    }

    /// Peak surface velocities since the reset (the FD engine only).
    pub fn surface_peaks(&self) -> Option<soil::SurfacePeaks> {
        self.0.surface_peaks()
    }

    /// The FD grid's plan (on one process or split), if this is it.
    pub fn plan(&self) -> Option<&soil::Plan> {
        self.0.plan()
    }

    /// `fd` or `layered`.
    pub fn engine(&self) -> Engine {
        self.0.kind()
    }

    /// Soil steps per coupling window (1 for the layered engine: one load
    /// sample per window).
    pub fn substeps_per_window(&self) -> usize {
        self.0.substeps_per_window()
    }

    /// Soil time (s).
    pub fn time_s(&self) -> f64 {
        self.0.time_s()
    }

    /// Back to rest.
    pub fn reset(&mut self) {
        self.0.reset()
    }

    /// One coupling window, loads interpolated from `start` to `end` over
    /// the engine's substeps (the layered engine records the loads).
    pub fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> Result<(), EngineError> {
        self.0.advance_window(start, end)
    }

    /// The receiver traces so far (the layered engine: those of the last
    /// [`Self::write_pass_outputs`]).
    pub fn traces(&self) -> &[Trace] {
        self.0.traces()
    }

    /// Surface motion under the points (zero from the layered engine).
    pub fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        self.0.surface_motion(points)
    }

    /// Writes `dir/receivers.csv`, then `dir/surface_peaks.csv` from the FD
    /// engine, and returns the traces written; the layered engine computes
    /// its traces here.
    pub fn write_pass_outputs(&mut self, dir: &Path) -> Result<&[Trace], GroundError> {
        // The peaks are taken first: the traces borrow the engine.
        let peaks = self.0.surface_peaks();
        let traces = self.0.finish_traces().map_err(GroundError::Traces)?;
        crate::io::receivers::write(&dir.join(crate::io::receivers::FILE), traces)?;
        if let Some(p) = peaks {
            crate::io::surface_peaks::write(&dir.join(crate::io::surface_peaks::FILE), &p)?;
        }
        Ok(traces)
    }
}

/// What `summary.json` says about the layered engine (null for FD).
pub fn summary(spec: &SoilSpec) -> Value {
    match spec.engine {
        Engine::Fd => Value::Null,
        Engine::Layered => json!({
            "method": "thin-layer Green's functions (horizontally layered ground on a half-space)",
            "pavement": if spec.pavement.is_some() {
                "the pavement layers are spread across the whole surface (a layered model cannot hold a strip of finite width)"
            } else {
                "none"
            },
            "pavement_spread_over_whole_surface": spec.pavement.is_some(),
            "damping_ratio_constant_q": soil::layered::damping_ratio(spec),
            "outputs": "receivers.csv only (no surface_peaks.csv)",
        }),
    }
}

/// One line about the soil model for the run's log, and a warning line
/// when the pavement region goes without its own time step and for each
/// block interface in a layout seen to be unstable.
pub fn describe(spec: &SoilSpec, plan: &Value) -> String {
    match spec.engine {
        Engine::Fd => {
            let mut d = format!(
                "soil model: {} cells, h = {} m, dt = {} s, {} substeps per window",
                plan["cells"], spec.h_m, plan["dt_s"], plan["substeps_per_window"]
            );
            let blocks = plan["block_warnings"].as_array().into_iter().flatten();
            for w in plan["region_not_carried"]
                .as_str()
                .into_iter()
                .chain(blocks.filter_map(|w| w.as_str()))
            {
                d.push_str("\nwarning: ");
                d.push_str(w);
            }
            d
        }
        Engine::Layered => format!(
            "soil model: layered engine, {} layers (the last a half-space){}, f_max = {} Hz",
            spec.layers.len() + spec.pavement.as_ref().map_or(0, |p| p.layers.len()),
            if spec.pavement.is_some() {
                ", the pavement spread over the whole surface"
            } else {
                ""
            },
            spec.f_max_hz
        ),
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The FD ground of `scenarios/quick.toml`.
    fn quick_soil() -> SoilSpec {
        let path = concat!(env!("CARGO_MANIFEST_DIR"), "/../scenarios/quick.toml");
        let text = std::fs::read_to_string(path).expect("quick.toml");
        let t: toml::Table = toml::from_str(&text).expect("toml");
        t["soil"].clone().try_into().expect("[soil]")
    }

    /// The run's log line carries the reason the pavement region goes
    /// without its own step, once, and nothing when it does not.
    #[test]
    fn the_log_says_when_the_pavement_region_goes_without_its_own_step() {
        let spec = quick_soil();
        let mut plan = serde_json::to_value(soil::plan(&spec, &[], 0.0005).unwrap()).unwrap();
        assert!(plan["region_not_carried"].is_null());
        assert!(!describe(&spec, &plan).contains("warning"));
        plan["region_not_carried"] = json!("the reason");
        let d = describe(&spec, &plan);
        assert_eq!(d.matches("warning: the reason").count(), 1, "{d}");
        assert!(d.starts_with("soil model: "), "{d}");
    }

    /// The run's log carries a warning line for each block interface the
    /// plan warns about, and none for quick.toml's automatic blocks.
    #[test]
    fn the_log_warns_of_each_hazardous_block_interface() {
        let mut spec = quick_soil();
        let plan = serde_json::to_value(soil::plan(&spec, &[], 0.0005).unwrap()).unwrap();
        assert_eq!(plan["block_warnings"], json!([]));
        spec.grid.kind = soil::GridKind::Blocks;
        spec.grid.blocks = vec![soil::BlockSpec {
            top_m: 3.0,
            factor: 2,
        }];
        let plan = serde_json::to_value(soil::plan(&spec, &[], 0.0005).unwrap()).unwrap();
        let d = describe(&spec, &plan);
        assert_eq!(
            d.matches("\nwarning: soil.grid.block[0].top_m = 3 m")
                .count(),
            1,
            "{d}"
        );
    }
}
