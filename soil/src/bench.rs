//! Throughput benchmark of the stepping (never a timed test).

use std::fmt;
use std::time::Instant;

use serde::Serialize;

use crate::model::Geometry;
use crate::spec::{LayerSpec, SoilSpec};
use crate::{Parallelism, Simulation};

/// Benchmark configuration: total grid nodes (PML included).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
pub struct BenchConfig {
    /// Nodes along x (including 10 PML cells on each side).
    pub nx: usize,
    /// Nodes along y (including 10 PML cells on each side).
    pub ny: usize,
    /// Nodes along depth (including 10 PML cells at the bottom).
    pub nz: usize,
    /// Time steps to time.
    pub steps: usize,
    /// Threads (1 = sequential).
    pub threads: usize,
    /// Spatial order (2 or 4).
    pub order: u32,
    /// The kernels' tuning.
    pub tuning: crate::Tuning,
}

/// Benchmark result.
#[derive(Debug, Clone, Serialize)]
pub struct BenchReport {
    /// Million cell updates per second (grid points x steps / stepping wall time).
    pub mcells_per_s: f64,
    /// Wall time of the stepping only (s).
    pub wall_s: f64,
    /// CPU time (user + system, all threads) of the stepping (s), where the
    /// OS reports it (Linux `/proc/self/stat`, 10 ms ticks); with other
    /// processes on the cores, `cells * steps / cpu_s` is the throughput per
    /// busy core-second.
    pub cpu_s: Option<f64>,
    /// Whether the AVX2 + FMA kernels ran.
    pub simd: bool,
    /// Depth rows per cache block.
    pub k_block_rows: usize,
    /// Grid points.
    pub cells: usize,
    /// Steps.
    pub steps: usize,
    /// Threads.
    pub threads: usize,
    /// Order.
    pub order: u32,
    /// Grid dims.
    pub dims: [usize; 3],
    /// Memory estimate (bytes).
    pub memory_bytes: usize,
}

impl fmt::Display for BenchReport {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        write!(
            f,
            "soil bench {}x{}x{} order {} threads {}{} k-block {}: {} steps in {:.3} s = {:.1} Mcell/s ({:.0} MB)",
            self.dims[0],
            self.dims[1],
            self.dims[2],
            self.order,
            self.threads,
            if self.simd { " avx2" } else { "" },
            self.k_block_rows,
            self.steps,
            self.wall_s,
            self.mcells_per_s,
            self.memory_bytes as f64 / 1e6
        )?;
        if let Some(c) = self.cpu_s {
            write!(
                f,
                "; cpu {:.3} s = {:.1} Mcell per cpu-s",
                c,
                (self.cells * self.steps) as f64 / c / 1e6
            )?;
        }
        Ok(())
    }
}

/// A layer `t` m thick of P and S speeds `vp`, `vs` (m/s) and density
/// `rho` (kg/m^3); the crate's tests build their layers with it too.
pub(crate) fn layer(t: f64, vp: f64, vs: f64, rho: f64) -> LayerSpec {
    LayerSpec {
        thickness_m: t,
        vp_m_s: Some(vp),
        vs_m_s: Some(vs),
        density_kg_m3: rho,
        ..Default::default()
    }
}

/// Absorbing cells of the benchmark grid on each of its five faces.
const PML: usize = 10;

/// The grid the benchmark builds for `cfg`: at least room for the PML.
fn dims(cfg: &BenchConfig) -> (usize, usize, usize) {
    (
        cfg.nx.max(2 * PML + 4),
        cfg.ny.max(2 * PML + 4),
        cfg.nz.max(PML + 4),
    )
}

/// Bytes the benchmark's model will need (the plan's estimate), computed
/// without allocating; `None` when the grid is so large that its node or
/// byte count overflows `usize`.
pub fn memory_bytes(cfg: &BenchConfig) -> Option<usize> {
    let (nx, ny, nz) = dims(cfg);
    // Geometry::memory_bytes multiplies without checks; its terms sum to
    // less than 128 bytes per padded node, so bound that first.
    let padded = |n: usize| n.checked_add(4);
    let _padded_nodes_times_128 = padded(nx)?
        .checked_mul(padded(ny)?)?
        .checked_mul(padded(nz)?)?
        .checked_mul(128)?;
    let mut geo = Geometry::from_spec(&spec(cfg, nx, ny, nz));
    geo.nx = nx;
    geo.ny = ny;
    geo.nz = nz;
    Some(geo.memory_bytes(0))
}

/// Run the benchmark: a 3-layer grid, h = 1 m, PML (10 cells) on five faces,
/// free surface on top, a point load at the centre.
pub fn run(cfg: &BenchConfig) -> BenchReport {
    run_with_damping(cfg, Default::default())
}

/// [`run`] with material damping (e.g. constant Q, full or coarse-grained
/// memory variables).
pub fn run_with_damping(cfg: &BenchConfig, damping: crate::DampingSpec) -> BenchReport {
    let pml = PML;
    let (nx, ny, nz) = dims(cfg);
    let mut spec = spec(cfg, nx, ny, nz);
    spec.damping = damping;
    let mut geo = Geometry::from_spec(&spec);
    geo.nx = nx;
    geo.ny = ny;
    geo.nz = nz;
    geo.x0 = -((nx / 2) as f64);
    let par = if cfg.threads <= 1 {
        Parallelism::Sequential
    } else {
        Parallelism::Rayon(cfg.threads)
    };
    let mut sim = Simulation::from_geometry(&spec, geo, &[], 0.01, par).expect("bench model");
    sim.set_tuning(cfg.tuning);
    let load = crate::WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.0,
        y_m: (ny / 2) as f64 - pml as f64,
        force_n: 1e4,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
    };
    let src = sim.discretise(&[load]);
    // warm-up
    sim.step_with(&src).expect("bench step");
    let c0 = cpu_time_s();
    let t = Instant::now();
    for _ in 0..cfg.steps {
        sim.step_with(&src).expect("bench step");
    }
    let wall = t.elapsed().as_secs_f64();
    let cpu = c0.zip(cpu_time_s()).map(|(a, b)| b - a);
    let cells = nx * ny * nz;
    BenchReport {
        mcells_per_s: (cells as f64) * cfg.steps as f64 / wall / 1e6,
        wall_s: wall,
        cpu_s: cpu,
        simd: sim.simd(),
        k_block_rows: cfg.tuning.k_block_rows.get(),
        cells,
        steps: cfg.steps,
        threads: cfg.threads,
        order: cfg.order,
        dims: [nx, ny, nz],
        memory_bytes: sim.plan().memory_bytes,
    }
}

/// The benchmark's ground: three layers, h = 1 m, PML on five faces.
fn spec(cfg: &BenchConfig, nx: usize, ny: usize, nz: usize) -> SoilSpec {
    let pml = PML;
    SoilSpec {
        engine: crate::Engine::Fd,
        h_m: 1.0,
        order: cfg.order,
        domain: crate::Domain::Full,
        x_extent_m: ((nx - 1 - 2 * pml) / 2) as f64,
        y_min_m: 0.0,
        y_max_m: (ny - 1 - 2 * pml) as f64,
        depth_m: (nz - 1 - pml) as f64,
        f_max_hz: 10.0,
        cfl_safety: 0.9,
        bottom: crate::Bottom::Absorbing,
        absorbing: crate::Absorbing::Pml,
        lateral: crate::Lateral::Absorbing,
        periodic_x: false,
        periodic_y: false,
        pml_cells: pml,
        pml_reflection: 1e-3,
        pml_f0_hz: None,
        pml_multiaxial_ratio: 0.1,
        damping: Default::default(),
        // the kernel's throughput is measured on one uniform box
        grid: crate::spec::GridSpec::uniform(),
        layers: vec![
            layer(5.0, 400.0, 200.0, 1900.0),
            layer(20.0, 800.0, 400.0, 2000.0),
            layer(10.0, 1600.0, 800.0, 2100.0),
        ],
        pavement: None,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
        output_interval_s: 1.0,
        allow_under_resolved: true,
        blowup_check_steps: 1000,
        blowup_velocity_m_s: 1e30,
    }
}

/// Process CPU time (user + system) in seconds, from `/proc/self/stat`.
fn cpu_time_s() -> Option<f64> {
    let st = std::fs::read_to_string("/proc/self/stat").ok()?;
    // fields after the parenthesised command name; utime, stime are 14, 15
    let rest = &st[st.rfind(')')? + 2..];
    let f: Vec<&str> = rest.split_whitespace().collect();
    let ut: f64 = f.get(11)?.parse().ok()?;
    let stm: f64 = f.get(12)?.parse().ok()?;
    Some((ut + stm) / 100.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The estimate made without allocating is the one the built model
    /// reports, and a grid whose byte count overflows gives `None`.
    #[test]
    fn bench_memory_estimate_matches_the_built_model() {
        let cfg = BenchConfig {
            nx: 30,
            ny: 28,
            nz: 20,
            steps: 1,
            threads: 1,
            order: 4,
            tuning: crate::Tuning::default(),
        };
        let r = run(&cfg);
        assert_eq!(memory_bytes(&cfg), Some(r.memory_bytes));
        let huge = BenchConfig {
            nx: 4_000_000,
            ny: 4_000_000,
            nz: 2_000_000,
            ..cfg
        };
        assert_eq!(memory_bytes(&huge), None);
        let wide = BenchConfig {
            nx: usize::MAX,
            ..cfg
        };
        assert_eq!(memory_bytes(&wide), None);
    }
}
