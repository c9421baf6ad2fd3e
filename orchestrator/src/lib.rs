//! roadvib: the orchestrator library behind the `roadvib` command.
//!
//! It reads scenarios, drives the vehicle and soil libraries and writes
//! results. The physics lives in the `vehicle` and `soil` crates; this crate
//! holds the scenario format, the pass sequencing and the result files.

pub mod analysis;
pub mod cli;
pub mod cmd;
pub mod cosim;
pub mod fmu_vehicle;
pub mod ground;
pub mod input;
pub mod io;
pub mod memory;
pub mod output;
pub mod passes;
pub mod plot;
pub mod progress;
pub mod results;
pub mod resume;
pub mod run;
pub mod scenario;
pub mod snapshots;
pub mod validate;
pub mod vtk;
pub mod vtk_series;
