//! `cargo run --release -p roadvib-soil --example grid_cost -- SCENARIO.toml [STEPS] [THREADS] [ONLY]`
//!
//! Times STEPS steps (default 200) of a scenario's `[soil]` ground on the
//! uniform grid and on the grid its `[soil.grid]` gives (the default grid
//! when it gives the uniform one), alternating, and prints the wall time per step of each:
//! how much of the cell-count saving of grid blocks reaches the clock.
//! ONLY = `uniform` or `blocks` times that one alone (for a profiler).

use std::time::Instant;

fn soil_spec(path: &str) -> soil::SoilSpec {
    let text = std::fs::read_to_string(path).expect("scenario file");
    let v: toml::Value = toml::from_str(&text).expect("TOML");
    v.get("soil")
        .expect("a [soil] table")
        .clone()
        .try_into()
        .expect("a valid [soil] table")
}

fn per_step(spec: &soil::SoilSpec, steps: usize, threads: usize) -> (f64, usize) {
    let mut sim = soil::Simulation::build(spec, &[], 5e-4, soil::Parallelism::Rayon(threads))
        .expect("ground model");
    let load = soil::WheelLoad {
        wheel: soil::WheelId::default(),
        x_m: 1.0,
        y_m: 0.0,
        force_n: 1e4,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
    };
    let src = sim.discretise(&[load]);
    sim.step_with(&src).expect("stable");
    let t = Instant::now();
    for _ in 0..steps {
        sim.step_with(&src).expect("stable");
    }
    (t.elapsed().as_secs_f64() / steps as f64, sim.plan().cells)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let path = args.first().expect("SCENARIO.toml");
    let steps = args.get(1).map_or(200, |s| s.parse().expect("STEPS"));
    let threads = args.get(2).map_or(2, |s| s.parse().expect("THREADS"));
    let mut blocks = soil_spec(path);
    if blocks.grid.is_uniform() {
        blocks.grid = soil::GridSpec::default();
    }
    let mut uniform = blocks.clone();
    uniform.grid = soil::GridSpec::uniform();
    if let Some(only) = args.get(3) {
        let spec = if only == "uniform" { &uniform } else { &blocks };
        let (t, c) = per_step(spec, steps, threads);
        println!("{only}: {c} cells, {:.2} ms/step", 1e3 * t);
        return;
    }
    for rep in 0..3 {
        let (tu, cu) = per_step(&uniform, steps, threads);
        let (tb, cb) = per_step(&blocks, steps, threads);
        println!(
            "rep {rep}: uniform {cu} cells {:.2} ms/step ({:.1} Mcell/s); blocks {cb} cells {:.2} ms/step ({:.1} Mcell/s); wall ratio {:.2}",
            1e3 * tu,
            cu as f64 / tu / 1e6,
            1e3 * tb,
            cb as f64 / tb / 1e6,
            tu / tb
        );
    }
}
