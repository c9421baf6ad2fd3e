//! The grid along y, part by part: what the slab split and the halo count
//! need from a [`Plan`].
//!
//! Every block spans the whole y range and shares the node lines of the
//! blocks above it ([`crate::fd::layout`]): node j of a block with R_b top
//! nodes per node lies on top node R_b j. The nodes of the coarsest part
//! (R top nodes per node) are the nodes every part has, so the grid is cut
//! into coarse columns: column c holds the top nodes [c R, (c + 1) R) and
//! node range [c R / R_b, (c + 1) R / R_b) of every block, clipped to the
//! grid (the last column of a non-periodic grid is the single last node).

use serde::Serialize;

use super::{STRESS_FIELDS, VELOCITY_FIELDS};
use crate::Plan;
use crate::halo::depth;
use crate::model::HALO;

/// One part of the grid that advances at its own step: a grid block, or
/// the pavement region inside the top block under local time stepping.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Part {
    /// `"block 0"` (the top one), `"block 1"`, ..., or `"pavement region"`.
    pub name: String,
    /// Grid spacing (m).
    pub h_m: f64,
    /// Nodes along x (absorbing layers included).
    pub nx: usize,
    /// Nodes along y (absorbing layers included).
    pub ny: usize,
    /// Nodes in depth (absorbing layers included).
    pub nz: usize,
    /// Top-block nodes per node of this part along y (1 for the top block
    /// and the pavement region).
    pub ratio: usize,
    /// Steps of this part per step of the top block.
    pub substeps: usize,
    /// A grid block; false for the pavement region, whose cells are the
    /// top block's too (stepped again at their own step).
    pub is_block: bool,
    /// The halo's depth (y planes, [`crate::halo::depth`]).
    pub halo_planes: usize,
    /// Exchanges of the 3 velocities with each neighbouring slab per top
    /// step ([`YGrid::count_exchanges`]).
    pub velocity_exchanges: usize,
    /// Exchanges of the 6 stresses per top step.
    pub stress_exchanges: usize,
}

impl Part {
    /// f32 values of one padded y plane (the stencil's halo rows and
    /// columns included: an exchange sends whole planes).
    pub fn plane_values(&self) -> usize {
        (self.nx + 2 * HALO) * (self.nz + 2 * HALO)
    }

    /// f32 values sent across one face per top step.
    pub fn values_per_face(&self) -> usize {
        let fields =
            VELOCITY_FIELDS * self.velocity_exchanges + STRESS_FIELDS * self.stress_exchanges;
        fields * self.halo_planes * self.plane_values()
    }

    /// Messages sent across one face per top step.
    pub fn messages_per_face(&self) -> usize {
        self.velocity_exchanges + self.stress_exchanges
    }
}

/// The grid along y: its parts and where its nodes lie.
#[derive(Debug, Clone, PartialEq)]
pub struct YGrid {
    /// The parts, the top block first.
    pub parts: Vec<Part>,
    /// y of node 0 of every part (m; inside the low absorbing layer).
    pub y0_m: f64,
    /// The top block's spacing (m).
    pub h_m: f64,
    /// The grid wraps around along y.
    pub periodic: bool,
}

impl YGrid {
    /// The parts of `plan`: its blocks top down, the deeper ones at
    /// [`Plan::lower_substeps`] steps per top step, and the pavement region
    /// of [`Plan::lts`] at its substeps.
    pub fn from_plan(plan: &Plan) -> Self {
        let h = plan.h_m;
        let mut parts: Vec<Part> = plan
            .blocks
            .iter()
            .enumerate()
            .map(|(b, r)| Part {
                name: format!("block {b}"),
                h_m: r.h_m,
                nx: r.nodes[0],
                ny: r.nodes[1],
                nz: r.nodes[2],
                ratio: (r.h_m / h).round().max(1.0) as usize,
                substeps: if b == 0 { 1 } else { plan.lower_substeps },
                is_block: true,
                halo_planes: HALO,
                velocity_exchanges: 0,
                stress_exchanges: 0,
            })
            .collect();
        if let Some(l) = &plan.lts {
            parts.insert(
                1,
                Part {
                    name: "pavement region".into(),
                    h_m: h,
                    nx: l.columns.1 - l.columns.0,
                    ny: plan.ny,
                    nz: l.rows,
                    ratio: 1,
                    substeps: l.substeps,
                    is_block: false,
                    halo_planes: HALO,
                    velocity_exchanges: 0,
                    stress_exchanges: 0,
                },
            );
        }
        let mut g = YGrid {
            parts,
            y0_m: plan.y_range_m.0 - plan.pml_cells[2] as f64 * h,
            h_m: h,
            periodic: plan.periodic_y,
        };
        g.count_exchanges();
        g
    }

    /// Set each part's halo depth ([`depth`]) and its exchanges per top
    /// step: those the time step of
    /// [`crate::fd`] makes on a slab ([`crate::halo`]), one before every
    /// stage that reads a neighbouring y plane of a field another stage
    /// has changed:
    ///
    /// - every part: its stresses before each velocity update and its
    ///   velocities before each stress update;
    /// - each block interface filled in one piece (the blocks at one
    ///   step, or between two deeper blocks at their own): the upper
    ///   block's field before the lower block's ghost rows, the lower
    ///   block's before the upper's, and with factor 2 the upper's again
    ///   before the filtered row; filled twice per step with the pavement
    ///   region and one step for all blocks;
    /// - the top block's velocities before the receivers are read, and the
    ///   deeper blocks' too at one step (at their own step: before their
    ///   receivers' velocity at mid-step is taken);
    /// - the deeper blocks at q steps of their own: the top block's field
    ///   before each of its two restrictions per step; block 1's before
    ///   each of its ghost-row fills at its own times (q stress fills and
    ///   one at the step's end, q - 1 velocity fills and one at mid-step),
    ///   and with factor 2 the top block's before each of them.
    pub fn count_exchanges(&mut self) {
        let blocks: Vec<usize> = (0..self.parts.len())
            .filter(|&p| self.parts[p].is_block)
            .collect();
        let region = self.parts.iter().any(|p| !p.is_block);
        let q = blocks.get(1).map_or(1, |&b| self.parts[b].substeps);
        let own_steps = q > 1;
        let factor2 = |i: usize| {
            let (a, b) = (&self.parts[blocks[i]], &self.parts[blocks[i + 1]]);
            usize::from((b.h_m / a.h_m - 2.0).abs() < 1e-9)
        };
        let fills = if region && !own_steps { 2 } else { 1 };
        let mut counts = vec![];
        for i in 0..blocks.len() {
            // exchanges for the interfaces filled in one piece: as the
            // lower block of the one above, as the upper of the one below
            let below = if i + 1 < blocks.len() {
                1 + factor2(i)
            } else {
                0
            };
            let (s, v) = if !own_steps {
                let iface = fills * (usize::from(i > 0) + below);
                (1 + iface, 2 + iface)
            } else if i == 0 {
                let f = if blocks.len() > 1 { factor2(0) } else { 0 };
                (2 + f * (q + 1), 3 + f * q)
            } else {
                let iface = q * (usize::from(i > 1) + below);
                let couple = if i == 1 { (q + 1, q) } else { (0, 0) };
                (q + iface + couple.0, q + 1 + iface + couple.1)
            };
            counts.push((blocks[i], s, v));
        }
        for (i, (p, s, v)) in counts.into_iter().enumerate() {
            self.parts[p].stress_exchanges = s;
            self.parts[p].velocity_exchanges = v;
            self.parts[p].halo_planes = depth(i + 1 < blocks.len());
        }
        for p in self.parts.iter_mut().filter(|p| !p.is_block) {
            p.stress_exchanges = p.substeps;
            p.velocity_exchanges = p.substeps;
            p.halo_planes = depth(false);
        }
    }

    /// Top-block nodes per node of the coarsest part.
    pub fn coarse_ratio(&self) -> usize {
        self.parts.iter().map(|p| p.ratio).max().unwrap_or(1)
    }

    /// Top-block nodes along y.
    pub fn top_nodes(&self) -> usize {
        self.parts.first().map_or(0, |p| p.ny)
    }

    /// Coarse columns: the nodes of the coarsest part along y.
    pub fn columns(&self) -> usize {
        let r = self.coarse_ratio();
        let n = self.top_nodes();
        if self.periodic {
            n / r
        } else {
            (n.saturating_sub(1)) / r + 1
        }
    }

    /// The nodes [first, end) of part `p` in the coarse columns [c0, c1).
    pub fn nodes_of(&self, p: usize, c0: usize, c1: usize) -> (usize, usize) {
        let part = &self.parts[p];
        let per = self.coarse_ratio() / part.ratio;
        ((c0 * per).min(part.ny), (c1 * per).min(part.ny))
    }

    /// Cell updates per top step of the coarse columns [c0, c1): every
    /// part's cells there times its substeps.
    pub fn updates_of(&self, c0: usize, c1: usize) -> f64 {
        (0..self.parts.len())
            .map(|p| {
                let part = &self.parts[p];
                let (a, b) = self.nodes_of(p, c0, c1);
                ((b - a) * part.nx * part.nz * part.substeps) as f64
            })
            .sum()
    }

    /// y of top-block node `j` (m).
    pub fn y_of(&self, j: usize) -> f64 {
        self.y0_m + j as f64 * self.h_m
    }
}
