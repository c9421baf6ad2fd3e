//! roadvib: the orchestrator library behind the `roadvib` command.
//!
//! It reads scenarios, drives the vehicle and soil libraries and writes
//! results. The physics lives in the `vehicle` and `soil` crates; this crate
//! holds the scenario format, the pass sequencing and the result files. The
//! signal analysis and the plots of the result files are the `roadvib-post`
//! crate's (re-exported here as [`analysis`] and [`plot`]), the seed study
//! (`roadvib validate`) is the `roadvib-study` crate's and the command line
//! the `roadvib-cli` crate's.

pub mod cli;
pub mod cmd;
pub mod fmu_vehicle;
pub mod io;
pub mod results;
pub mod run;
pub mod scenario;

pub use roadvib_post::{analysis, plot};

/// The git commit this library was built from (`-dirty` for a modified
/// tree, "unknown" outside a git checkout; recorded by `build.rs`).
pub const GIT_COMMIT: &str = env!("ROADVIB_GIT_COMMIT");
