//! The soil engine's throughput on the ranks of an MPI job, through
//! [`soil::SoilEngine`] as the soil server drives it (rank 0's orders, the
//! halos, the receivers gathered every window):
//!
//! ```text
//! cargo build --release -p roadvib-ranks --features mpi --example throughput
//! mpirun -np 2 target/release/examples/throughput SCENARIO [STEPS] [THREADS]
//! ```
//!
//! One rank steps the whole grid with THREADS threads (default 2); N > 1
//! ranks step their slabs with THREADS each (default 1). A wheel load
//! moves along the road at 10 m/s; rank 0 prints the top block's steps per
//! second and the cell updates per second (the plan's updates per top
//! step), for soil/PERFORMANCE.md; every rank prints its peak resident
//! memory.

use soil::{Parallelism, Simulation, SoilEngine, SoilSpec, WheelId, WheelLoad};

fn main() {
    let args: Vec<String> = std::env::args().collect();
    let path = args
        .get(1)
        .expect("usage: throughput SCENARIO [STEPS] [THREADS]");
    let steps: usize = args.get(2).map_or(800, |s| s.parse().expect("STEPS"));
    let job = ranks::Job::init().expect("MPI");
    let threads: usize = args.get(3).map_or(if job.size() > 1 { 1 } else { 2 }, |s| {
        s.parse().expect("THREADS")
    });
    let text = std::fs::read_to_string(path).expect("the scenario");
    let table: toml::Table = toml::from_str(&text).expect("TOML");
    let spec: SoilSpec = table["soil"].clone().try_into().expect("[soil]");
    let window_s = table["simulation"]["window_s"]
        .as_float()
        .expect("simulation.window_s");
    let parallelism = if threads > 1 {
        Parallelism::Rayon(threads)
    } else {
        Parallelism::Sequential
    };
    let mut engine: Box<dyn SoilEngine> = if job.size() == 1 {
        Box::new(Simulation::build(&spec, &[], window_s, parallelism).expect("the grid"))
    } else if job.rank() == 0 {
        Box::new(
            job.lead(&spec, &[], window_s, parallelism)
                .expect("the slabs"),
        )
    } else {
        job.follow(&spec, &[], window_s, parallelism)
            .expect("this rank's slab");
        println!("rank {}: peak resident memory {}", job.rank(), peak_rss());
        return;
    };
    let plan = engine.plan().expect("an FD grid").clone();
    let n = plan.substeps_per_window;
    let wheel = |w: usize| {
        let t = w as f64 * window_s;
        WheelLoad {
            wheel: WheelId::default(),
            x_m: 0.75,
            y_m: -2.5 + 10.0 * t,
            force_n: 2e4 * (1.0 + (60.0 * t).sin()),
            footprint_x_m: 0.3,
            footprint_y_m: 0.2,
        }
    };
    let windows = steps.div_ceil(n);
    let t0 = std::time::Instant::now();
    for w in 0..windows {
        engine
            .advance_window(&[wheel(w)], &[wheel(w + 1)])
            .expect("a window");
    }
    let t = t0.elapsed().as_secs_f64();
    let done = windows * n;
    println!(
        "{} rank(s) x {threads} thread(s): {done} steps in {t:.2} s, {:.0} steps/s, {:.1} Mcell-updates/s ({:.4e} updates per step)",
        job.size(),
        done as f64 / t,
        plan.cell_updates_per_step * done as f64 / t / 1e6,
        plan.cell_updates_per_step
    );
    println!("rank {}: peak resident memory {}", job.rank(), peak_rss());
}

/// This process's peak resident memory (Linux: VmHWM of /proc/self/status).
fn peak_rss() -> String {
    std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("VmHWM:"))
                .map(|l| l["VmHWM:".len()..].trim().to_string())
        })
        .unwrap_or_else(|| "unknown".into())
}
