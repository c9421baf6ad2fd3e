//! Domain decomposition of the FD grid for N processes (ranks): where the
//! slabs lie and what they exchange (the exchange itself is
//! [`crate::halo`]).
//!
//! The grid is cut into N slabs along y, the road direction, where the
//! domain is longest. Every slab boundary lies on a y node of the coarsest
//! block, which every block shares ([`grid`]), so each rank holds a slab
//! of every block (and of the pavement region). The slabs balance the cost
//! per step of the top block: each part's cells times its steps per top
//! step ([`split`]), not the plain cell count. Each slab is at least
//! [`MIN_COLUMNS`] coarse columns wide, so it holds at least a halo's depth
//! of planes in every part ([`crate::halo::depth`]) and a halo never
//! reaches past the neighbouring slab. [`cost`] turns the slabs into a time per step on a
//! network.

pub mod cost;
pub mod grid;
mod split;

use serde::Serialize;
use thiserror::Error;

use crate::Plan;
use crate::model::HALO;

pub use cost::{CostError, Estimate, Network, RankTime, estimate};
pub use grid::{Part, YGrid};

/// Wave fields exchanged after the velocity stage (vx, vy, vz).
pub const VELOCITY_FIELDS: usize = 3;
/// Wave fields exchanged after the stress stage (the six stresses).
pub const STRESS_FIELDS: usize = 6;
/// Bytes of one field value (f32).
pub const BYTES_PER_VALUE: usize = 4;

/// Why a grid cannot be split into the ranks asked for.
#[derive(Debug, Error, PartialEq)]
pub enum DecompError {
    /// Zero ranks.
    #[error("0 ranks: at least 1 is needed (1 to {max} for this grid)")]
    NoRanks {
        /// The most ranks the grid allows.
        max: usize,
    },
    /// More ranks than slabs at least a halo deep.
    #[error(
        "{ranks} ranks: this grid allows 1 to {max}, each slab at least {halo} nodes of the \
         coarsest block deep along y (it has {columns})"
    )]
    TooManyRanks {
        /// The ranks asked for.
        ranks: usize,
        /// The most ranks the grid allows.
        max: usize,
        /// The slabs' smallest depth (nodes of the coarsest block,
        /// [`MIN_COLUMNS`]).
        halo: usize,
        /// Nodes of the coarsest block along y.
        columns: usize,
    },
}

/// One rank's slab.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Slab {
    /// Rank, from the low y end.
    pub rank: usize,
    /// y of the slab's first node (m).
    pub y_min_m: f64,
    /// y of the next slab's first node, the boundary (m); the last slab:
    /// its last node (or, periodic, node 0 again at the far end). The slab
    /// owns the nodes with `y_min_m <= y < y_max_m`, the last one also
    /// `y_max_m`.
    pub y_max_m: f64,
    /// The y nodes [first, end) of each part (as [`Decomposition::parts`]).
    pub nodes: Vec<(usize, usize)>,
    /// Cells of each part in the slab.
    pub cells: Vec<usize>,
    /// Cell updates per top step: each part's cells times its substeps.
    pub cell_updates_per_step: f64,
    /// Neighbouring slabs it exchanges halos with (0, 1 or 2).
    pub faces: usize,
    /// Halo bytes the rank sends per top step (it receives as many from
    /// its neighbours): see [`Decomposition`].
    pub halo_bytes_per_step: usize,
    /// Messages it sends per top step: one per face per exchange.
    pub messages_per_step: usize,
    /// Cell updates per top step within [`HALO`] nodes of a face, which
    /// need the neighbour's halo before they can be done.
    pub boundary_updates_per_step: f64,
}

/// The slabs of N ranks.
///
/// Halo bytes, per top step and rank: for each part (each block and the
/// pavement region), the exchanges of [`YGrid::count_exchanges`] (of the
/// 3 velocities or the 6 stresses), each sending the part's halo depth of
/// whole padded
/// planes of f32 values across each face, as [`crate::halo`] does. Not
/// exchanged: the CPML memory variables and the damping's memory fields,
/// which are updated point by point from the wave fields' derivatives and
/// so never cross a slab boundary; and the loads and receivers: rank 0
/// sends each rank the window's loads that reach its planes, and gathers
/// the samples of the receivers it records.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Decomposition {
    /// Ranks (slabs).
    pub ranks: usize,
    /// The most ranks the grid allows.
    pub max_ranks: usize,
    /// The grid wraps around along y (the end slabs are neighbours).
    pub periodic: bool,
    /// The parts every slab holds a piece of, the top block first.
    pub parts: Vec<Part>,
    /// The slabs, from the low y end.
    pub slabs: Vec<Slab>,
    /// Cell updates per top step of the whole grid.
    pub cell_updates_per_step: f64,
}

impl Decomposition {
    /// The y planes [first, end) of each part (as [`Self::parts`]) that
    /// rank `rank`'s arrays hold: its own nodes and, towards each
    /// neighbour, the part's halo. None for one rank: the whole grid.
    pub fn stored(&self, rank: usize) -> Vec<Option<(usize, usize)>> {
        let s = &self.slabs[rank];
        let (low, high) = (rank > 0, rank + 1 < self.ranks);
        s.nodes
            .iter()
            .zip(&self.parts)
            .map(|(&(a, b), p)| {
                let depth = p.halo_planes;
                (self.ranks > 1).then(|| {
                    (
                        a - depth * usize::from(low),
                        (b + depth * usize::from(high)).min(p.ny),
                    )
                })
            })
            .collect()
    }
}

/// The slabs of `ranks` ranks over the grid of `plan`.
pub fn decompose(plan: &Plan, ranks: usize) -> Result<Decomposition, DecompError> {
    decompose_grid(&YGrid::from_plan(plan), ranks)
}

/// Coarse columns of the thinnest slab: 2 would hold 2 planes of the
/// coarsest block (its halo's depth) and 4 of a block above an interface,
/// but the last column of a non-periodic grid holds a single node, so a
/// last slab of 2 columns would hold only 3 planes of a block half as
/// coarse as the coarsest.
pub const MIN_COLUMNS: usize = 3;

/// The most ranks `grid` allows: slabs of [`MIN_COLUMNS`] coarse columns.
pub fn max_ranks(grid: &YGrid) -> usize {
    (grid.columns() / MIN_COLUMNS).max(1)
}

/// The slabs of `ranks` ranks over `grid`.
pub fn decompose_grid(grid: &YGrid, ranks: usize) -> Result<Decomposition, DecompError> {
    let columns = grid.columns();
    let max = max_ranks(grid);
    if ranks == 0 {
        return Err(DecompError::NoRanks { max });
    }
    if ranks > max {
        return Err(DecompError::TooManyRanks {
            ranks,
            max,
            halo: MIN_COLUMNS,
            columns,
        });
    }
    let weights: Vec<f64> = (0..columns).map(|c| grid.updates_of(c, c + 1)).collect();
    let min_width = if ranks == 1 { columns } else { MIN_COLUMNS };
    let bounds = split::balanced(&weights, ranks, min_width);
    let slabs = bounds
        .windows(2)
        .enumerate()
        .map(|(rank, b)| slab(grid, ranks, rank, b[0], b[1]))
        .collect();
    Ok(Decomposition {
        ranks,
        max_ranks: max,
        periodic: grid.periodic,
        parts: grid.parts.clone(),
        slabs,
        cell_updates_per_step: grid.updates_of(0, columns),
    })
}

/// The slab of `rank` over the coarse columns [c0, c1).
fn slab(grid: &YGrid, ranks: usize, rank: usize, c0: usize, c1: usize) -> Slab {
    let faces = match (ranks, grid.periodic) {
        (1, _) => 0,
        (_, true) => 2,
        _ => usize::from(rank > 0) + usize::from(rank + 1 < ranks),
    };
    let nodes: Vec<(usize, usize)> = (0..grid.parts.len())
        .map(|p| grid.nodes_of(p, c0, c1))
        .collect();
    let mut cells = vec![];
    let (mut updates, mut boundary, mut bytes, mut messages) = (0.0, 0.0, 0, 0);
    for (part, &(a, b)) in grid.parts.iter().zip(&nodes) {
        let plane = part.nx * part.nz;
        cells.push((b - a) * plane);
        updates += ((b - a) * plane * part.substeps) as f64;
        boundary += ((faces * HALO).min(b - a) * plane * part.substeps) as f64;
        bytes += faces * part.values_per_face() * BYTES_PER_VALUE;
        messages += faces * part.messages_per_face();
    }
    let top = nodes[0];
    let y_max_m = if rank + 1 < ranks || grid.periodic {
        grid.y_of(top.1)
    } else {
        grid.y_of(top.1 - 1)
    };
    Slab {
        rank,
        y_min_m: grid.y_of(top.0),
        y_max_m,
        nodes,
        cells,
        cell_updates_per_step: updates,
        faces,
        halo_bytes_per_step: bytes,
        messages_per_step: messages,
        boundary_updates_per_step: boundary,
    }
}

#[cfg(test)]
mod tests;
