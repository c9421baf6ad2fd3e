//! `roadvib check SCENARIO --ranks N`: the split of the FD grid into N
//! slabs along y ([`soil::decomp`]) and its estimated cost on a typical
//! cluster network, as the `soil.decomposition` keys of `check --json`
//! and as text. Planning only: nothing runs on N ranks.

use serde_json::{Value, json};
use soil::decomp::{self, DecompError, Network};

/// Why the decomposition of `--ranks` cannot be given.
#[derive(Debug, thiserror::Error)]
pub enum DecompositionError {
    /// The scenario has no FD ground model to split.
    #[error(
        "--ranks {ranks}: the scenario has no finite-difference ground model ([soil] with engine = \"fd\") to split"
    )]
    NoGrid {
        /// The ranks asked for.
        ranks: usize,
    },
    /// The grid cannot be split into that many slabs.
    #[error("--ranks {ranks}: {source}")]
    Split {
        /// The ranks asked for.
        ranks: usize,
        /// Why.
        source: DecompError,
    },
    /// The cost model refused its inputs (a failed calibration).
    #[error("--ranks {ranks}: {source}")]
    Cost {
        /// The ranks asked for.
        ranks: usize,
        /// Why.
        source: decomp::CostError,
    },
}

/// One rank's throughput (million cell updates per second): a short
/// single-thread kernel benchmark at the scheme's `order`, as `check`'s
/// own estimate but on one core.
pub fn calibrate_per_core(order: u32) -> f64 {
    soil::bench::run(&soil::bench::BenchConfig {
        nx: 40,
        ny: 40,
        nz: 30,
        steps: 20,
        threads: 1,
        order,
        tuning: soil::Tuning::default(),
    })
    .mcells_per_s
}

/// The `soil.decomposition` value of `plan` on `ranks` ranks on
/// [`Network::TYPICAL`], each rank at `per_core(order)` million cell
/// updates per second (asked only once the split is known to exist, so a
/// bad rank count fails before any benchmark), and the bytes each rank's
/// arrays take, `memory(ranks)` ([`soil::split::memory_per_rank`]; empty
/// if unknown).
pub fn derive(
    plan: Option<&soil::Plan>,
    ranks: usize,
    per_core: impl FnOnce(u32) -> f64,
    memory: impl FnOnce(usize) -> Vec<usize>,
) -> Result<Value, DecompositionError> {
    let plan = plan.ok_or(DecompositionError::NoGrid { ranks })?;
    let d = decomp::decompose(plan, ranks)
        .map_err(|source| DecompositionError::Split { ranks, source })?;
    let memory = memory(ranks);
    let mcells_per_s = per_core(plan.order);
    let net = Network::TYPICAL;
    let e = decomp::estimate(&d, &net, mcells_per_s)
        .map_err(|source| DecompositionError::Cost { ranks, source })?;
    let per_rank: Vec<Value> = d
        .slabs
        .iter()
        .zip(&e.per_rank)
        .map(|(s, t)| {
            let cells: usize = s
                .cells
                .iter()
                .zip(&d.parts)
                .filter(|(_, p)| p.is_block)
                .map(|(c, _)| c)
                .sum();
            json!({
                "rank": s.rank, "y_min_m": s.y_min_m, "y_max_m": s.y_max_m,
                "memory_bytes": memory.get(s.rank),
                "cells": cells, "cells_per_part": s.cells,
                "cell_updates_per_step": s.cell_updates_per_step,
                "halo_bytes_per_step": s.halo_bytes_per_step,
                "messages_per_step": s.messages_per_step,
                "compute_s_per_step": t.compute_s, "communication_s_per_step": t.communication_s,
            })
        })
        .collect();
    let parts: Vec<Value> = d
        .parts
        .iter()
        .map(|p| {
            json!({"name": p.name, "h_m": p.h_m, "nodes": [p.nx, p.ny, p.nz],
                   "substeps_per_step": p.substeps, "halo_planes": p.halo_planes,
                   "velocity_exchanges_per_step": p.velocity_exchanges,
                   "stress_exchanges_per_step": p.stress_exchanges})
        })
        .collect();
    Ok(json!({
        "ranks": d.ranks, "max_ranks": d.max_ranks, "axis": "y", "periodic": d.periodic,
        "parts": parts, "per_rank": per_rank,
        "cell_updates_per_step": d.cell_updates_per_step,
        "network": {"bandwidth_bytes_per_s": net.bandwidth_bytes_per_s, "latency_s": net.latency_s},
        "mcells_per_s_per_rank": e.mcells_per_s_per_rank,
        "serial_step_s": e.serial_step_s,
        "step_s_without_overlap": e.step_s_without_overlap,
        "step_s_with_overlap": e.step_s_with_overlap,
        "communication_share": e.communication_share,
        "exposed_communication_share": e.exposed_communication_share,
        "efficiency_without_overlap": e.efficiency_without_overlap,
        "efficiency_with_overlap": e.efficiency_with_overlap,
    }))
}

/// The text of a `soil.decomposition` value.
pub fn print(d: &Value) {
    let f = |v: &Value| v.as_f64().unwrap_or(f64::NAN);
    let n = |v: &Value| v.as_u64().unwrap_or(0);
    println!(
        "  decomposition (check only, nothing runs on {0} ranks): {0} slabs along y (1 to {1} allowed)",
        d["ranks"], d["max_ranks"]
    );
    println!(
        "    {:>4} {:>9} {:>9} {:>12} {:>14} {:>16} {:>10}",
        "rank", "y from m", "y to m", "cells", "updates/step", "halo bytes/step", "memory MB"
    );
    for r in d["per_rank"].as_array().into_iter().flatten() {
        let mb = match r["memory_bytes"].as_f64() {
            Some(b) => format!("{:.1}", b / 1e6),
            None => "?".into(),
        };
        println!(
            "    {:>4} {:>9.2} {:>9.2} {:>12} {:>14.4e} {:>16} {:>10}",
            n(&r["rank"]),
            f(&r["y_min_m"]),
            f(&r["y_max_m"]),
            n(&r["cells"]),
            f(&r["cell_updates_per_step"]),
            n(&r["halo_bytes_per_step"]),
            mb
        );
    }
    println!(
        "  estimated on a {:.0} GB/s, {:.0} us network at {:.1} Mcell/s per rank (one core, calibrated here): \
         {:.3e} s per step without overlap ({:.1} % communication, efficiency {:.1} %), \
         {:.3e} s with overlap ({:.1} % exposed, efficiency {:.1} %), against {:.3e} s on one rank",
        f(&d["network"]["bandwidth_bytes_per_s"]) / 1e9,
        f(&d["network"]["latency_s"]) * 1e6,
        f(&d["mcells_per_s_per_rank"]),
        f(&d["step_s_without_overlap"]),
        100.0 * f(&d["communication_share"]),
        100.0 * f(&d["efficiency_without_overlap"]),
        f(&d["step_s_with_overlap"]),
        100.0 * f(&d["exposed_communication_share"]),
        100.0 * f(&d["efficiency_with_overlap"]),
        f(&d["serial_step_s"]),
    );
}
