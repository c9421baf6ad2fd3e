//! 3D layered-ground finite-difference solver for roadvib.
//!
//! Staggered-grid velocity-stress scheme (Virieux 1986, Graves 1996,
//! Levander 1988): nine fields (vx, vy, vz, sxx, syy, szz, sxy, sxz, syz) in
//! `f32`, 4th order (9/8, -1/24) or 2nd order in space, leapfrog in time.
//!
//! * Staggering and material storage: see [`model`]. Cells cut by material
//!   interfaces take Backus' layered average, an orthorhombic stiffness
//!   ([`medium`]), so the normal stresses use the six coefficients C11..C33.
//! * Free surface: the plane of the normal stresses at depth index k = 0,
//!   imposed by stress imaging: szz = 0 on the plane, szz, sxz, syz mirrored
//!   antisymmetrically above it, vx, vy (and vz across the surface)
//!   mirrored symmetrically. sxx, syy on the surface use the plane-stress
//!   moduli (szz = 0 eliminates dvz/dz). With surface nodes of half weight
//!   the scheme is exactly energy conserving (see the energy test).
//! * Wheel loads: vertical forces on the top row of vz nodes (depth h/2),
//!   i.e. on the top cell, distributed by [`load`].
//! * Absorbing: CPML (memory variables only inside the layer) or
//!   Lysmer-Kuhlemeyer dashpots; symmetry plane and free surface never absorb.
//! * Rayleigh damping: the mass-proportional part enters the velocity update
//!   as -alpha v (semi-implicit, centred); the stiffness-proportional part as
//!   a strain-rate stress beta C de/dt, i.e. sigma^{n+1} = sigma^n + D +
//!   (beta/dt)(D - D_prev) with D the elastic stress increment of the step.
//!   The stable step is reduced to dt0 (sqrt(1 + q^2) - q), q = beta/dt0
//!   ([`model::damping_dt_factor`]). The beta term is not applied to the
//!   CPML correction terms.
//! * Constant-Q damping (`kind = "constant-q"`), the full model
//!   (`memory = "full"`): a generalised Maxwell body
//!   of L standard linear solids (default 3) with relaxation frequencies
//!   w_l log-spaced over [0.8 f1, f2 / 0.8] and weights Y_l fitted by least
//!   squares to 1/Q = 2 ratio over f1..f2 ([`model::constant_q_fit`]).
//!   Memory variables r_l per stress component (6 L f32 fields):
//!   d sigma/dt = C_U de/dt + sum_l r_l, d r_l/dt = -w_l (r_l + Y_l C_U de/dt),
//!   trapezoidal in time (second order, unconditionally stable for the
//!   relaxation part). The stable step shrinks only by sqrt(M / M_U) (the
//!   unrelaxed modulus M_U is ~5-10% above the band-centre one), against the
//!   ~9x of Rayleigh's beta term on the validation ground. Like the beta term,
//!   it is not applied to the CPML corrections.
//! * Coarse-grained constant Q (the default, `memory = "coarse-grained"`,
//!   Day & Bradley 2001): one standard linear solid per cell, the 4 mechanisms of an L = 4
//!   fit spread over each 2x2x2 cube by index parity (two cells each,
//!   weights 4 Y_l) and fitted to the cube's harmonic-average modulus
//!   (Graves & Day 2003); 6 memory fields instead of 6 L ([`coarse`]).
//!
//! Axes: the grid works with depth positive down internally; everything
//! public is in the physics.md axes (x from the road centre line, y along
//! the road, z UP). The single conversion is [`output::grid_to_z_up`].

pub mod bench;
pub mod coarse;
pub mod engine;
mod fd;
mod kernel;
pub mod layered;
pub mod load;
pub mod medium;
pub mod model;
pub mod output;
pub mod spec;
pub mod split;

#[cfg(test)]
mod tests;

pub use engine::{EngineError, SoilEngine};
pub use fd::{BlowUp, Simulation, max_travel_m};
pub use fd::{decomp, halo};
pub use kernel::{Tuning, simd_available};
pub use load::{PointSource, WheelId, WheelLoad};
pub use model::{BlockReport, LayerReport, Plan};
pub use output::{FootprintMotion, SurfaceField, SurfacePeaks, Trace, VolumeField};
pub use spec::{
    Absorbing, BlockSpec, Bottom, DampingKind, DampingSpec, Domain, Engine, GridKind, GridSpec,
    Lateral, LayerSpec, Material, PavementSpec, QMemory, ReceiverSpec, SoilSpec, SpecError,
    TimeStepping,
};

use thiserror::Error;

/// Parallelism of the large kernels (as in faer).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Parallelism {
    /// One thread.
    Sequential,
    /// A rayon pool with this many threads (0 = rayon's default).
    Rayon(usize),
}

/// Errors from [`plan`] and [`Simulation::build`].
#[derive(Debug, Error)]
pub enum BuildError {
    /// An invalid key.
    #[error(transparent)]
    Spec(#[from] SpecError),
    /// The grid is too coarse for f_max.
    #[error(
        "soil.h_m = {h}: layer '{layer}' has {ppw:.2} points per shear wavelength at soil.f_max_hz, \
         below the {required} required at order {order}; use h_m <= {h_needed:.4} m \
         (or set soil.allow_under_resolved = true)"
    )]
    UnderResolved {
        /// Limiting layer.
        layer: String,
        /// Points per wavelength it has.
        ppw: f64,
        /// Required minimum.
        required: f64,
        /// Scheme order.
        order: u32,
        /// Largest acceptable h (m).
        h_needed: f64,
        /// The h given (m).
        h: f64,
    },
    /// Bad coupling window.
    #[error("window_s = {window_s}: must be a finite number > 0")]
    Window {
        /// The window given (s).
        window_s: f64,
    },
    /// Thread pool creation failed.
    #[error("thread pool: {0}")]
    Pool(String),
    /// More grid nodes than [`MAX_GRID_NODES`]: refused before the node
    /// counts are multiplied (where they would overflow).
    #[error(
        "soil.h_m = {h_m} over the extents soil.x_extent_m, soil.y_min_m..soil.y_max_m and soil.depth_m makes about {nodes:.2e} grid nodes, more than the {max:.2e} (2^40) a grid may have; use a larger h_m or a smaller domain"
    )]
    GridTooLarge {
        /// The grid spacing given (m).
        h_m: f64,
        /// The node count, estimated in floating point.
        nodes: f64,
        /// The limit.
        max: f64,
    },
}

/// The most grid nodes a model may have: 2^40, about 80 TB at the 79 bytes
/// per cell of the lightest model, beyond any machine, and far enough below
/// `usize::MAX` that the byte counts of such a grid cannot overflow.
pub const MAX_GRID_NODES: f64 = 1_099_511_627_776.0;

/// The node count of `spec`'s grid in floating point (an upper bound of
/// [`model::Geometry`]'s: both sides of x and the absorbing layers on every
/// face), computed without the integer products that could overflow.
fn grid_nodes_estimate(spec: &SoilSpec) -> f64 {
    let h = spec.h_m;
    let pml = spec.pml_cells as f64;
    let nx = 2.0 * (spec.x_extent_m / h).ceil() + 1.0 + 2.0 * pml;
    let ny = ((spec.y_max_m - spec.y_min_m) / h).ceil() + 1.0 + 2.0 * pml;
    let nz = (spec.depth_m / h).ceil() + 1.0 + pml;
    nx * ny * nz
}

/// Cheap planning of a model: grid sizes, memory, time step, resolution.
pub fn plan(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
) -> Result<Plan, BuildError> {
    spec.validate()?;
    spec::validate_receivers(spec, receivers)?;
    let nodes = grid_nodes_estimate(spec);
    // NaN (an extent over h that is not a number) is refused as well.
    if nodes.is_nan() || nodes > MAX_GRID_NODES {
        return Err(BuildError::GridTooLarge {
            h_m: spec.h_m,
            nodes,
            max: MAX_GRID_NODES,
        });
    }
    let ground = model::GroundProfile::from_spec(spec)?;
    let blocks = fd::layout::block_specs(spec, &ground)?;
    let geos = fd::layout::geometries(spec, &blocks);
    Ok(model::stack_plan(spec, &geos, &ground, window_s)?.0)
}

/// [`plan`] of a slab whose arrays hold only the y planes `stores` gives
/// for each part (as [`Simulation::build_stored`]): its memory
/// ([`Plan::memory_bytes`]) is the slab's; every other number is the whole
/// grid's.
pub(crate) fn plan_stored(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    stores: &[Option<(usize, usize)>],
) -> Result<Plan, BuildError> {
    let whole = plan(spec, receivers, window_s)?;
    let ground = model::GroundProfile::from_spec(spec)?;
    let blocks = fd::layout::block_specs(spec, &ground)?;
    let mut geos = fd::layout::geometries(spec, &blocks);
    model::assign_stores(&mut geos, stores, whole.lts.is_some());
    Ok(model::stack_plan(spec, &geos, &ground, window_s)?.0)
}
