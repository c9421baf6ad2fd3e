//! The command-line system tests in one test binary: each module was its
//! own binary until 2026-12-16, and each binary links the whole `roadvib`
//! library (soil, faer, iceoryx2, plotters), so one binary instead of eight
//! saves seven links in CI. The co-simulation, `quick.toml` and the
//! validation tests keep their own binaries (`cosim`, `validate`;
//! `coarse_case.rs` and `quick.rs` are modules of `validate`): they run real
//! processes and long FD runs, and are named on their own in docs/testing.md.

mod bad_inputs;
mod check;
mod decomposition;
mod dispersion;
mod fuzz_inputs;
mod fuzz_scenarios;
mod layered_engine;
mod layout;
mod memory;
mod report;
mod snapshots;
mod vehicle_cli;
