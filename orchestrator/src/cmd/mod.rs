//! One module per subcommand (but `validate`, the `roadvib-study` crate's).

pub mod axle_loads;
pub mod bench;
pub mod check;
pub mod compare;
pub mod decomposition;
pub mod dispersion;
mod exit;
pub mod modes;
pub mod report;
pub mod run;
