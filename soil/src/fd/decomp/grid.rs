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

use crate::Plan;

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
                },
            );
        }
        YGrid {
            parts,
            y0_m: plan.y_range_m.0 - plan.pml_cells[2] as f64 * h,
            h_m: h,
            periodic: plan.periodic_y,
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
