//! The AVX2 + FMA kernels against the baseline build of the same kernels.

use super::{PAR, base, constant_q, layer_e, ricker, set_box, wheel};
use crate::spec::{DampingKind, DampingSpec, Domain};
use crate::{Parallelism, ReceiverSpec, Simulation, SoilSpec, Tuning};

/// `steps` windows of one step each under a 20 Hz Ricker wheel load of
/// 10 kN peak at (0.2, -0.1) m.
fn drive(sim: &mut Simulation, steps: usize) {
    let dt = sim.dt_s();
    let load = |t: f64| wheel(0.2, -0.1, 1e4 * ricker(t, 20.0, 0.06, 0));
    for n in 0..steps {
        let t = n as f64 * dt;
        sim.advance_window(&[load(t)], &[load(t + dt)], 1).unwrap();
    }
}

/// A small full-domain box at 20 Hz (x and y within +-3 m, `depth_m` deep,
/// `pml_cells` absorbing cells), under-resolved allowed: the kernels'
/// ground, small enough to run often.
fn small_box(depth_m: f64, pml_cells: usize) -> SoilSpec {
    let mut s = base(0.25, 200.0, 100.0, 1900.0, 20.0);
    s.domain = Domain::Full;
    set_box(&mut s, 3.0, 3.0, depth_m);
    s.pml_cells = pml_cells;
    s.allow_under_resolved = true;
    s
}

#[test]
fn simd_and_baseline_kernels_agree() {
    if !crate::kernel::simd_available() {
        println!("kernels: no AVX2/FMA on this CPU, nothing to compare");
        return;
    }
    for (order, damped, memory) in [
        (4, None, None),
        (4, Some(DampingKind::Rayleigh), None),
        (4, Some(DampingKind::ConstantQ), Some("full")),
        (4, Some(DampingKind::ConstantQ), Some("coarse-grained")),
        (2, None, None),
    ] {
        let mut s = small_box(3.0, 6);
        s.order = order;
        s.layers = vec![
            layer_e(1.0, 57.0, 0.33, 1900.0),
            layer_e(2.0, 133.0, 0.33, 1900.0),
        ];
        if let Some(kind) = damped {
            s.damping = DampingSpec {
                kind,
                ..constant_q(0.03, 5.0, 40.0, memory)
            };
        }
        let rec = [ReceiverSpec {
            name: "r".into(),
            x_m: 1.3,
            y_m: 0.4,
            depth_m: 0.0,
        }];
        let run = |simd: bool| {
            let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
            sim.set_tuning(Tuning {
                simd,
                ..Tuning::default()
            });
            assert_eq!(sim.simd(), simd);
            drive(&mut sim, 400);
            sim.traces()[0].vz.clone()
        };
        let (a, b) = (run(true), run(false));
        let peak = b.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let diff = a
            .iter()
            .zip(&b)
            .fold(0.0f64, |m, (x, y)| m.max((x - y).abs()));
        println!(
            "kernels: order {order}, damping {damped:?} {memory:?}: max |avx2 - baseline| / peak = {:.2e}",
            diff / peak
        );
        assert!(peak > 0.0 && diff / peak < 1e-4);
    }
}

/// Two blocks with a CPML around both, constant Q and a surface layer, so
/// every stage runs; receivers at the surface and in the deeper block.
fn two_block_model() -> (SoilSpec, [ReceiverSpec; 2]) {
    use crate::spec::{BlockSpec, GridKind, GridSpec};
    let mut s = small_box(4.0, 8);
    s.layers = vec![
        layer_e(0.5, 500.0, 0.3, 2200.0),
        layer_e(1.5, 57.0, 0.33, 1900.0),
        layer_e(2.0, 133.0, 0.33, 1900.0),
    ];
    s.damping = constant_q(0.03, 5.0, 40.0, None);
    s.grid = GridSpec {
        kind: GridKind::Blocks,
        blocks: vec![BlockSpec {
            top_m: 2.0,
            factor: 2,
        }],
        time_stepping: Some(crate::spec::TimeStepping::Global),
    };
    let rec = [
        ReceiverSpec {
            name: "surface".into(),
            x_m: 1.3,
            y_m: 0.4,
            depth_m: 0.0,
        },
        ReceiverSpec {
            name: "deep".into(),
            x_m: 0.7,
            y_m: -0.9,
            depth_m: 2.6,
        },
    ];
    (s, rec)
}

/// The four traces of [`two_block_model`] after 300 steps.
fn two_block_traces(sim: &mut Simulation) -> [Vec<f64>; 4] {
    drive(sim, 300);
    let t = sim.traces();
    [
        t[0].vx.clone(),
        t[0].vz.clone(),
        t[1].vx.clone(),
        t[1].vz.clone(),
    ]
}

/// A rayon pool gives the same bits as one thread: every stage (the slab
/// kernels, the CPML, the free surface, the ghost rows and the block
/// interface fills) writes each value from the same inputs in the same
/// order whatever the split.
#[test]
fn rayon_equals_sequential() {
    let (s, rec) = two_block_model();
    let run = |par: Parallelism| {
        let mut sim = Simulation::build(&s, &rec, 1e-3, par).unwrap();
        two_block_traces(&mut sim)
    };
    let (seq, par) = (run(Parallelism::Sequential), run(Parallelism::Rayon(2)));
    for (a, b) in seq.iter().zip(&par) {
        assert!(a.iter().any(|x| *x != 0.0), "a trace stayed at zero");
        assert_eq!(a, b, "the rayon pool changed a trace");
    }
}

/// The cache blocking only reorders independent rows: any number of depth
/// rows per block (one, an odd count, more than the grid's depth) gives
/// the same bits as the default.
#[test]
fn the_depth_blocking_changes_no_bit() {
    let (s, rec) = two_block_model();
    let run = |rows: usize| {
        let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
        sim.set_tuning(Tuning {
            k_block_rows: std::num::NonZeroUsize::new(rows).unwrap(),
            ..Tuning::default()
        });
        assert_eq!(sim.tuning().k_block_rows.get(), rows);
        two_block_traces(&mut sim)
    };
    let reference = run(Tuning::default().k_block_rows.get());
    assert!(reference.iter().all(|t| t.iter().any(|x| *x != 0.0)));
    for rows in [1, 5, 1000] {
        assert_eq!(
            run(rows),
            reference,
            "{rows} rows per block changed a trace"
        );
    }
}

/// The tuning reaches every grid the kernels run on: each block of the
/// validation ground's automatic layout and the pavement region's own
/// block.
#[test]
fn the_tuning_reaches_every_block_and_the_pavement_region() {
    let mut s = super::blocks::validation_ground(6.0, 4.0, 12.0);
    s.grid.time_stepping = Some(crate::spec::TimeStepping::Local);
    let mut sim = Simulation::build(&s, &[], 1e-3, PAR).unwrap();
    let grids = sim.kernel_grids().len();
    assert!(
        grids >= 3,
        "{grids} grids: the ground should have blocks and a region"
    );
    assert!(sim.plan().lts.is_some(), "no pavement region of its own");
    let t = Tuning {
        k_block_rows: std::num::NonZeroUsize::new(7).unwrap(),
        simd: false,
    };
    sim.set_tuning(t);
    for (b, g) in sim.kernel_grids().into_iter().enumerate() {
        assert_eq!((g.kb, g.simd), (7, false), "grid {b}");
    }
}
