//! `cargo run --release -p roadvib-soil --example split_cost -- SCENARIO.toml [MCELL_PER_S] [RANKS...]`
//!
//! The split of a scenario's FD grid into slabs along y on each rank count
//! (default 1, 8, 64 and the most allowed), as Markdown table rows: the
//! slowest rank's updates per top step, the inner rank's halo bytes and
//! messages, and the model's times (`soil::decomp::estimate`) on
//! `Network::TYPICAL` at MCELL_PER_S million cell updates per second per
//! rank (default 95). The tables of soil/PERFORMANCE.md come from it.

use soil::decomp::{self, Network, YGrid};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args.get(1).expect("a scenario file");
    let text = std::fs::read_to_string(path).expect("scenario file");
    let v: toml::Value = toml::from_str(&text).expect("TOML");
    let spec: soil::SoilSpec = v
        .get("soil")
        .expect("a [soil] table")
        .clone()
        .try_into()
        .expect("a valid [soil] table");
    let rate: f64 = args
        .get(2)
        .map_or(95.0, |a| a.parse().expect("MCELL_PER_S"));
    let plan = soil::plan(&spec, &[], 5e-4).expect("a plan");
    let max = decomp::max_ranks(&YGrid::from_plan(&plan));
    let mut ranks: Vec<usize> = args[3.min(args.len())..]
        .iter()
        .map(|a| a.parse().expect("a rank count"))
        .collect();
    if ranks.is_empty() {
        ranks = vec![1, 8, 64, max];
    }
    println!(
        "{} cells, {:.4e} cell updates per top step; at most {max} ranks",
        plan.cells, plan.cell_updates_per_step
    );
    for n in ranks {
        let Ok(d) = decomp::decompose(&plan, n) else {
            println!("| {n} | refused: more than the {max} slabs allowed | | | | | | | |");
            continue;
        };
        let e = decomp::estimate(&d, &Network::TYPICAL, rate).expect("an estimate");
        let slowest = d
            .slabs
            .iter()
            .map(|s| s.cell_updates_per_step)
            .fold(0.0, f64::max);
        let inner = d.slabs.iter().max_by_key(|s| s.faces).expect("a slab");
        let t = e
            .per_rank
            .iter()
            .max_by(|a, b| {
                a.step_s_without_overlap
                    .total_cmp(&b.step_s_without_overlap)
            })
            .expect("a rank");
        println!(
            "| {n} | {slowest:.2e} | {:.2} MB | {} | {:.3} ms | {:.3} ms | {:.1} % | {:.0} % | {:.0} % |",
            inner.halo_bytes_per_step as f64 / 1e6,
            inner.messages_per_step,
            t.compute_s * 1e3,
            t.communication_s * 1e3,
            100.0 * e.communication_share,
            100.0 * e.efficiency_without_overlap,
            100.0 * e.efficiency_with_overlap,
        );
    }
}
