//! roadvib-post: what a run derives from its result files once they are
//! written, apart from the tables themselves: the signal analysis
//! ([`analysis`]) and the PNG plots ([`plot`]). It knows nothing of
//! scenarios or runs (the `roadvib` library re-exports both modules and
//! builds its result files with them).

pub mod analysis;
pub mod plot;
