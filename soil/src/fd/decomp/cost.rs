//! The time per top step of a [`Decomposition`] on a network: each rank's
//! compute from its cell updates and a throughput, its halo exchanges from
//! their bytes, a bandwidth and a latency, with and without overlap.
//!
//! # Model
//!
//! One rank per core, at `mcells_per_s` cell updates per second each. A
//! part's exchanges per top step are those of
//! [`super::YGrid::count_exchanges`] (of its velocities or its stresses);
//! in each a rank sends to both neighbours at once, so one
//! exchange costs one latency plus both faces' bytes over the bandwidth
//! (the neighbours' messages share the rank's link). Without overlap a
//! rank's step is its compute plus its exchanges. With overlap it first
//! updates the planes next to its faces (the boundary), posts the
//! exchanges, and updates its interior while they travel: the step is the
//! boundary's compute plus the longer of the interior's and the
//! exchanges'. This hides the exchanges behind the interior over the
//! whole step, which is optimistic where one stage's message outlasts that
//! stage's interior. The slowest rank sets the step; the strong-scaling
//! efficiency is the one-rank step over N times that.

use serde::Serialize;
use thiserror::Error;

use super::{BYTES_PER_VALUE, Decomposition};

/// A network between the ranks.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct Network {
    /// Bandwidth of one rank's link (bytes/s).
    pub bandwidth_bytes_per_s: f64,
    /// Latency of one message (s).
    pub latency_s: f64,
}

impl Network {
    /// A typical cluster network (InfiniBand or 100 GbE): 10 GB/s and 2 us.
    pub const TYPICAL: Network = Network {
        bandwidth_bytes_per_s: 10e9,
        latency_s: 2e-6,
    };
}

/// Why an estimate cannot be made.
#[derive(Debug, Error, PartialEq)]
pub enum CostError {
    /// A throughput or bandwidth that is not a number > 0, or a latency
    /// that is not a number >= 0.
    #[error("{what} = {value}: must be a finite number {bound}")]
    Invalid {
        /// The parameter.
        what: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        bound: &'static str,
    },
}

/// One rank's time per top step (s).
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct RankTime {
    /// Rank.
    pub rank: usize,
    /// Its cell updates (s).
    pub compute_s: f64,
    /// Its halo exchanges (s).
    pub communication_s: f64,
    /// The part of `compute_s` next to its faces, which waits for the
    /// neighbours' halos (s).
    pub boundary_s: f64,
    /// Compute then exchanges (s).
    pub step_s_without_overlap: f64,
    /// Exchanges overlapped with the interior update (s).
    pub step_s_with_overlap: f64,
}

/// The time per top step of a decomposition.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Estimate {
    /// The network assumed.
    pub network: Network,
    /// Cell updates per second of one rank, in millions.
    pub mcells_per_s_per_rank: f64,
    /// The whole grid on one rank (s).
    pub serial_step_s: f64,
    /// Each rank's times.
    pub per_rank: Vec<RankTime>,
    /// The slowest rank's step without overlap (s).
    pub step_s_without_overlap: f64,
    /// The slowest rank's step with overlap (s).
    pub step_s_with_overlap: f64,
    /// Exchanges over the step of the slowest rank without overlap.
    pub communication_share: f64,
    /// The part of the step with overlap that the exchanges leave exposed.
    pub exposed_communication_share: f64,
    /// `serial_step_s` / (N `step_s_without_overlap`).
    pub efficiency_without_overlap: f64,
    /// `serial_step_s` / (N `step_s_with_overlap`).
    pub efficiency_with_overlap: f64,
}

/// The time per top step of `d` on `net` at `mcells_per_s` million cell
/// updates per second per rank.
pub fn estimate(
    d: &Decomposition,
    net: &Network,
    mcells_per_s: f64,
) -> Result<Estimate, CostError> {
    let invalid = |what, value, bound| CostError::Invalid { what, value, bound };
    if !(mcells_per_s.is_finite() && mcells_per_s > 0.0) {
        return Err(invalid(
            "throughput (Mcell/s per rank)",
            mcells_per_s,
            "> 0",
        ));
    }
    let (b, l) = (net.bandwidth_bytes_per_s, net.latency_s);
    if !(b.is_finite() && b > 0.0) {
        return Err(invalid("bandwidth (bytes/s)", b, "> 0"));
    }
    if !(l.is_finite() && l >= 0.0) {
        return Err(invalid("latency (s)", l, ">= 0"));
    }
    let rate = mcells_per_s * 1e6;
    let per_rank: Vec<RankTime> = d
        .slabs
        .iter()
        .map(|s| {
            let compute = s.cell_updates_per_step / rate;
            let boundary = s.boundary_updates_per_step / rate;
            let communication: f64 = if s.faces == 0 {
                0.0
            } else {
                d.parts
                    .iter()
                    .map(|p| {
                        let bytes = s.faces * p.values_per_face() * BYTES_PER_VALUE;
                        p.messages_per_face() as f64 * l + bytes as f64 / b
                    })
                    .sum()
            };
            RankTime {
                rank: s.rank,
                compute_s: compute,
                communication_s: communication,
                boundary_s: boundary,
                step_s_without_overlap: compute + communication,
                step_s_with_overlap: boundary + (compute - boundary).max(communication),
            }
        })
        .collect();
    let slowest = |f: fn(&RankTime) -> f64| {
        per_rank
            .iter()
            .max_by(|a, b| f(a).total_cmp(&f(b)))
            .expect("at least one rank")
    };
    // the exchanges' time beyond the interior update they overlap
    let exposed = |r: &RankTime| {
        let interior = r.compute_s - r.boundary_s;
        (r.communication_s - interior).max(0.0)
    };
    let plain = slowest(|r| r.step_s_without_overlap);
    let overlapped = slowest(|r| r.step_s_with_overlap);
    let serial = d.cell_updates_per_step / rate;
    let n = d.ranks as f64;
    Ok(Estimate {
        network: *net,
        mcells_per_s_per_rank: mcells_per_s,
        serial_step_s: serial,
        step_s_without_overlap: plain.step_s_without_overlap,
        step_s_with_overlap: overlapped.step_s_with_overlap,
        communication_share: plain.communication_s / plain.step_s_without_overlap,
        exposed_communication_share: exposed(overlapped) / overlapped.step_s_with_overlap,
        efficiency_without_overlap: serial / (n * plain.step_s_without_overlap),
        efficiency_with_overlap: serial / (n * overlapped.step_s_with_overlap),
        per_rank,
    })
}
