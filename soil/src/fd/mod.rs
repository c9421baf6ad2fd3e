//! The finite-difference engine: 3D staggered-grid velocity-stress finite
//! differences (4th order in space, 2nd in time) on grid blocks stacked in
//! depth.
//!
//! - [`layout`]: the blocks (the top one at the scenario's `h_m` under the
//!   free surface, deeper ones coarser by an integer factor);
//! - [`block`]: one block's coefficients, wave fields and damping constants;
//! - [`interface`]: the ghost rows coupling two blocks;
//! - [`cpml`]: the absorbing layers;
//! - [`boundary`]: dashpot and rigid faces, free-surface and symmetry ghosts;
//! - [`sources`]: the wheel loads on the grid, discretised once per window;
//! - [`record`]: receivers, surface motion, peaks and snapshots;
//! - [`step`]: one time step as an ordered list of stages over every block
//!   (the energy check of [`energy`] runs the same stages);
//! - [`exec`]: the thread pool and the per-plane work items;
//! - [`simulation`]: the model that owns the blocks, its receivers and clock;
//! - [`decomp`]: the split of every block into slabs along y for N
//!   processes and its communication cost;
//! - [`halo`]: one rank's slab and the exchange of the planes next to its
//!   faces (the engine on slabs is [`crate::split`]).
//!
//! All blocks share one time step, unless local time stepping gives the
//! pavement region of the top block substeps of its own inside it
//! ([`local`]) and the deeper blocks theirs ([`multirate`]).

#![allow(
    clippy::needless_range_loop,
    clippy::too_many_arguments,
    clippy::type_complexity,
    clippy::manual_memcpy
)]

pub(crate) mod block;
pub(crate) mod boundary;
pub(crate) mod cpml;
pub mod decomp;
#[cfg(test)]
pub(crate) mod energy;
pub(crate) mod exec;
pub mod halo;
pub(crate) mod interface;
pub(crate) mod layout;
pub(crate) mod local;
pub(crate) mod multirate;
pub(crate) mod record;
pub(crate) mod simulation;
pub(crate) mod sources;
pub(crate) mod step;

pub use simulation::Simulation;
pub use sources::max_travel_m;
pub use step::BlowUp;
