//! `roadvib bench soil`: throughput of the soil kernel.

use crate::cli::CliError;

/// Arguments of `roadvib bench soil`.
#[derive(Debug, clap::Args)]
pub struct SoilBenchArgs {
    /// Grid points in x, y and z (total, absorbing layers included), or one
    /// number N for an N x N x N/2 grid.
    #[arg(long, num_args = 1..=3, default_values_t = [200, 200, 100])]
    pub cells: Vec<usize>,
    /// Time steps to time.
    #[arg(long, default_value_t = 100)]
    pub steps: usize,
    /// Worker threads.
    #[arg(long, default_value_t = 2)]
    pub threads: usize,
    /// Spatial order of the scheme.
    #[arg(long, default_value_t = 4)]
    pub order: u32,
    /// Depth rows per cache block of the two big stages (speed only).
    #[arg(long, default_value_t = soil::Tuning::default().k_block_rows)]
    pub k_block_rows: std::num::NonZeroUsize,
    /// Run the baseline kernels even where the CPU has AVX2 and FMA.
    #[arg(long)]
    pub no_simd: bool,
    /// Print one JSON object.
    #[arg(long)]
    pub json: bool,
}

/// Runs the soil benchmark and prints Mcell-updates per second.
pub fn soil(args: &SoilBenchArgs) -> Result<(), CliError> {
    let (nx, ny, nz) = match args.cells.as_slice() {
        [n] => (*n, *n, (*n / 2).max(1)),
        [a, b] => (*a, *b, (*b / 2).max(1)),
        [a, b, c] => (*a, *b, *c),
        _ => (200, 200, 100),
    };
    if args.order != 2 && args.order != 4 {
        return Err(CliError::Usage(format!(
            "bench soil: --order {} is not 2 or 4",
            args.order
        )));
    }
    if nx < 8 || ny < 8 || nz < 8 || args.steps == 0 || args.threads == 0 {
        return Err(CliError::Usage(
            "bench soil: each grid dimension must be at least 8, steps and threads at least 1"
                .into(),
        ));
    }
    let cfg = soil::bench::BenchConfig {
        nx,
        ny,
        nz,
        steps: args.steps,
        threads: args.threads,
        order: args.order,
        tuning: soil::Tuning {
            k_block_rows: args.k_block_rows,
            simd: !args.no_simd,
        },
    };
    let grid = match args.cells.as_slice() {
        [n] => format!(
            "bench soil: --cells {n} (one number N means an N x N x N/2 grid, not a total): the {nx} x {ny} x {nz} grid"
        ),
        _ => format!("bench soil: the {nx} x {ny} x {nz} grid"),
    };
    // Nine f32 wave fields per node at least, where the exact count
    // overflows.
    let nodes = nx as f64 * ny as f64 * nz as f64;
    let needed = soil::bench::memory_bytes(&cfg).map_or(36.0 * nodes, |b| b as f64);
    crate::run::memory::ensure_fits(
        &format!("{grid} ({nodes:.3e} nodes)"),
        needed,
        "; give --cells NX NY NZ (200 200 100 is 4e6 nodes, 0.3 GB)",
    )?;
    let report = soil::bench::run(&cfg);
    if args.json {
        println!(
            "{}",
            serde_json::to_string(&report).map_err(|e| CliError::Failed(e.to_string()))?
        );
    } else {
        println!("{report}");
    }
    Ok(())
}
