//! The thin-layer (layered) engine's integration tests, one module per
//! subject, in one test binary (one link of the crate and faer instead of
//! four).

mod dispersion;
mod engine;
mod halfspace;
mod moving;
