//! `cargo run --release -p roadvib-soil --example bench -- NX NY NZ STEPS THREADS ORDER [DAMPING]`
//!
//! DAMPING: `none` (default), `q-full` (constant Q, 3 mechanisms) or
//! `q-coarse` (coarse-grained constant Q), ratio 0.03 over 1-5 Hz (the
//! bench grid's h = 1 m resolves 10 Hz).

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let a: Vec<usize> = args
        .iter()
        .take(6)
        .map(|s| s.parse().expect("integer argument"))
        .collect();
    let q = |memory: &str| soil::DampingSpec {
        kind: soil::DampingKind::ConstantQ,
        ratio: Some(0.03),
        f1_hz: Some(1.0),
        f2_hz: Some(5.0),
        mechanisms: None,
        memory: Some(memory.into()),
    };
    let damping = match args.get(6).map(String::as_str) {
        None | Some("none") => soil::DampingSpec::default(),
        Some("q-full") => q("full"),
        Some("q-coarse") => q("coarse-grained"),
        Some(o) => panic!("DAMPING = {o}: must be none, q-full or q-coarse"),
    };
    let g = |i: usize, d: usize| a.get(i).copied().unwrap_or(d);
    let cfg = soil::bench::BenchConfig {
        nx: g(0, 200),
        ny: g(1, 200),
        nz: g(2, 100),
        steps: g(3, 100),
        threads: g(4, 2),
        order: g(5, 4) as u32,
        tuning: soil::Tuning::default(),
    };
    let r = soil::bench::run_with_damping(&cfg, damping);
    println!(
        "{r}; {:.1} B per cell",
        r.memory_bytes as f64 / r.cells as f64
    );
}
