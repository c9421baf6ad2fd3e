//! Wheel loads on the top block's vz nodes, discretised once per coupling
//! window.
//!
//! A window's loads go linearly (force, position, footprint) from the
//! window's start to its end. They are discretised ([`crate::load`]) at
//! knots evenly spaced in the window, as few as keep every wheel's travel
//! between two knots within [`KNOT_TRAVEL`] of the grid spacing: the two
//! ends only while every wheel travels less than h / 32 in a window (with
//! 0.5 ms windows over a 0.25 m grid, up to 56 km/h). A substep's sources between two knots are the blend of the
//! knots' sources, linear in time. That conserves the force exactly (each
//! knot's weights sum to its force) and keeps the load's centroid within
//! one knot travel of the load. It is the interpolated load's own
//! discretisation wherever the weights are linear in time: a constant
//! force moving along one grid axis, no footprint edge crossing a node
//! between the knots (the footprint-averaged hats are linear in position
//! there). Otherwise it differs by second-order terms: the force change
//! times the travel, the product of the two axes' travels, or, where a
//! point load crosses a node, at most d / (2 h) of the force for a knot
//! travel d (the linear interpolation error of the hat's slope change
//! 2 / h): 1.6 %, over one knot interval; footprints smooth the kink.

use super::Simulation;
use crate::load::{PointSource, WheelLoad, weights_1d};

/// The largest travel of a wheel between two knots, as a fraction of the
/// top block's spacing h.
pub(crate) const KNOT_TRAVEL: f64 = 1.0 / 32.0;

/// A window's point sources at its knots (`knots[m]` at the fraction m / K
/// of the window, K = `knots.len() - 1` >= 1).
#[derive(Debug, Clone)]
pub(crate) struct WindowSources {
    knots: Vec<Vec<PointSource>>,
}

impl WindowSources {
    /// The sources at substep boundary `s` of `n` in the window (s = 0 its
    /// start, s = n its end).
    pub(crate) fn at(&self, s: usize, n: usize) -> Vec<PointSource> {
        debug_assert!(n > 0 && s <= n, "substep boundary {s} of {n}");
        let k = self.knots.len() - 1;
        // integer arithmetic: a substep boundary on a knot takes the knot's
        // sources exactly
        let (m, rem) = ((s * k) / n, (s * k) % n);
        if rem == 0 {
            return self.knots[m].clone();
        }
        let w = rem as f64 / n as f64;
        let scaled = |p: &PointSource, f: f64| PointSource {
            weight: p.weight * f,
            ..*p
        };
        self.knots[m]
            .iter()
            .map(|p| scaled(p, 1.0 - w))
            .chain(self.knots[m + 1].iter().map(|p| scaled(p, w)))
            .collect()
    }

    /// Knots in the window, its ends included.
    #[cfg(test)]
    pub(crate) fn knots(&self) -> usize {
        self.knots.len()
    }
}

/// The largest distance a wheel moves from `start` to `end` (index by
/// index the same wheels), in m.
pub fn max_travel_m(start: &[WheelLoad], end: &[WheelLoad]) -> f64 {
    start
        .iter()
        .zip(end)
        .map(|(a, b)| (b.x_m - a.x_m).hypot(b.y_m - a.y_m))
        .fold(0.0f64, f64::max)
}

impl Simulation {
    /// Discretise wheel loads into point sources on the top vz row
    /// (weight = force share in N).
    pub fn discretise(&self, loads: &[WheelLoad]) -> Vec<PointSource> {
        let g = &self.geo;
        let mut out = vec![];
        for l in loads {
            let wx = weights_1d(l.x_m, l.footprint_x_m, g.x0, 0.5, g.h);
            let wy = weights_1d(l.y_m, l.footprint_y_m, g.y0, 0.0, g.h);
            for &(i, a) in &wx {
                let Some(i) = self.wrap(i, g.nx, g.periodic_x) else {
                    continue;
                };
                for &(j, b) in &wy {
                    // a slab's arrays hold its own planes and its halo;
                    // a load's nodes beyond them are its neighbours'
                    let Some(j) = self.wrap(j, g.ny, g.periodic_y).filter(|&j| g.stores(j)) else {
                        continue;
                    };
                    out.push(PointSource {
                        index: g.idx(i as isize, j as isize, 0),
                        i,
                        weight: a * b * l.force_n,
                    });
                }
            }
        }
        out
    }

    /// The sources of a window of `n_substeps` steps whose loads go from
    /// `start` to `end` (index by index the same wheels), its knots set by
    /// `travel_m`, the largest travel of a wheel in the window (m): that
    /// of all the window's wheels, also where only some of them are given
    /// (a slab takes those that reach it), so that every slab blends at
    /// the same knots as the whole grid.
    pub(crate) fn window_sources(
        &self,
        start: &[WheelLoad],
        end: &[WheelLoad],
        n_substeps: usize,
        travel_m: f64,
    ) -> WindowSources {
        // more knots than substeps would never be used
        let k =
            ((travel_m / (KNOT_TRAVEL * self.geo.h)).ceil() as usize).clamp(1, n_substeps.max(1));
        let knots = (0..=k)
            .map(|m| {
                let f = m as f64 / k as f64;
                let loads: Vec<WheelLoad> =
                    start.iter().zip(end).map(|(a, b)| a.lerp(b, f)).collect();
                self.discretise(&loads)
            })
            .collect();
        WindowSources { knots }
    }
}
