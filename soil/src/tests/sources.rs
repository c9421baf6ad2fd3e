//! The window's loads discretised at knots and blended in time, against
//! the discretisation of the interpolated load at every substep.

use std::collections::BTreeMap;

use super::{PAR, base, set_box};
use crate::fd::sources::KNOT_TRAVEL;
use crate::spec::Domain;
use crate::{PointSource, Simulation, WheelLoad};

fn model() -> Simulation {
    let mut s = base(0.25, 200.0, 100.0, 1900.0, 20.0);
    s.domain = Domain::Full;
    set_box(&mut s, 3.0, 3.0, 2.0);
    s.pml_cells = 4;
    s.allow_under_resolved = true;
    Simulation::build(&s, &[], 1e-3, PAR).unwrap()
}

/// Node index -> weight (N), equal indices summed.
fn by_node(src: &[PointSource]) -> BTreeMap<usize, f64> {
    let mut m = BTreeMap::new();
    for p in src {
        *m.entry(p.index).or_insert(0.0) += p.weight;
    }
    m
}

/// The largest difference (N) between two source lists, node by node.
fn max_diff(a: &[PointSource], b: &[PointSource]) -> f64 {
    let (a, b) = (by_node(a), by_node(b));
    a.keys()
        .chain(b.keys())
        .map(|k| (a.get(k).unwrap_or(&0.0) - b.get(k).unwrap_or(&0.0)).abs())
        .fold(0.0, f64::max)
}

/// A point load of `force_n` at (x, y) (m).
fn point(x_m: f64, y_m: f64, force_n: f64) -> WheelLoad {
    WheelLoad {
        wheel: crate::WheelId::default(),
        x_m,
        y_m,
        force_n,
        footprint_x_m: 0.0,
        footprint_y_m: 0.0,
    }
}

/// The discretisation of the load interpolated to substep boundary s of n.
fn direct(sim: &Simulation, a: &WheelLoad, b: &WheelLoad, s: usize, n: usize) -> Vec<PointSource> {
    sim.discretise(&[a.lerp(b, s as f64 / n as f64)])
}

/// Inside one cell the hat weights are linear in position: the two ends'
/// blend is the moving load's own discretisation at every substep.
#[test]
fn within_a_cell_the_blend_is_the_moving_load() {
    let sim = model();
    let h = sim.geo.h;
    // x between two vz columns (offset half a cell), y between two rows,
    // moving along the road (along both axes the bilinear weights are
    // quadratic in time: a blend differs by the product of the travels)
    let (x0, y0) = (sim.geo.x_of(20.6), sim.geo.y_of(12.3));
    let (a, b) = (point(x0, y0, 1e4), point(x0, y0 + 0.02 * h, 1e4));
    let n = 8;
    let w = sim.window_sources(&[a], &[b], n, crate::max_travel_m(&[a], &[b]));
    assert_eq!(w.knots(), 2, "a travel of 0.02 h needs the two ends only");
    for s in 0..=n {
        let d = max_diff(&w.at(s, n), &direct(&sim, &a, &b, s, n));
        assert!(d < 1e-9, "substep {s}: {d} N from the moving load");
    }
}

/// Blending conserves the force exactly while it changes, and the load
/// centroid (the hats reproduce linear functions) stays within one knot
/// travel of the moving load.
#[test]
fn the_blend_conserves_the_force_and_follows_the_load() {
    let sim = model();
    let h = sim.geo.h;
    let (a, b) = (
        point(sim.geo.x_of(20.9), sim.geo.y_of(12.6), 1e4),
        point(sim.geo.x_of(21.3), sim.geo.y_of(13.1), 2.5e4),
    );
    let n = 64;
    let w = sim.window_sources(&[a], &[b], n, crate::max_travel_m(&[a], &[b]));
    let travel = (b.x_m - a.x_m).hypot(b.y_m - a.y_m);
    let segments = w.knots() - 1;
    assert!(segments > 1 && segments < n, "{segments} knot intervals");
    let d = travel / segments as f64;
    for s in 0..=n {
        let src = w.at(s, n);
        let load = a.lerp(&b, s as f64 / n as f64);
        let force: f64 = src.iter().map(|p| p.weight).sum();
        assert!(
            (force - load.force_n).abs() < 1e-9 * load.force_n,
            "substep {s}: {force} N, want {}",
            load.force_n
        );
        // a vz node sits half a cell along x from its column's origin
        let x_of = |p: &PointSource| sim.geo.x_of(p.i as f64 + 0.5);
        let y_of = |p: &PointSource| {
            let j = (0..sim.geo.ny)
                .find(|&j| sim.geo.idx(p.i as isize, j as isize, 0) == p.index)
                .expect("a top-row node");
            sim.geo.y_of(j as f64)
        };
        let cx: f64 = src.iter().map(|p| p.weight * x_of(p)).sum::<f64>() / force;
        let cy: f64 = src.iter().map(|p| p.weight * y_of(p)).sum::<f64>() / force;
        let off = (cx - load.x_m).hypot(cy - load.y_m);
        assert!(
            off <= d * (1.0 + 1e-9),
            "substep {s}: centroid {off} m off, knots {d} m apart"
        );
        if (s * segments).is_multiple_of(n) {
            assert!(
                off < 1e-9 * h,
                "substep {s} on a knot: centroid {off} m off"
            );
        }
    }
}

/// A point load crossing a node: its weight there has a kink, and the
/// blend between two knots a travel d apart misses it by at most d / (2 h)
/// of the force (the linear interpolation error of a slope change of
/// 2 / h). The bound is reached in order of magnitude, so the knots matter.
#[test]
fn across_a_node_the_blend_is_within_the_interpolation_bound() {
    let sim = model();
    let h = sim.geo.h;
    // along x only, y on a row of nodes: the 1D hat of the column at
    // x_of(21.5), which falls between two knots
    let y = sim.geo.y_of(12.0);
    let (a, b) = (
        point(sim.geo.x_of(21.21), y, 1e4),
        point(sim.geo.x_of(21.81), y, 1e4),
    );
    let n = 120;
    let w = sim.window_sources(&[a], &[b], n, crate::max_travel_m(&[a], &[b]));
    let segments = w.knots() - 1;
    let travel = b.x_m - a.x_m;
    assert_eq!(segments, (travel / (KNOT_TRAVEL * h)).ceil() as usize);
    let d = travel / segments as f64;
    let worst = (0..=n)
        .map(|s| max_diff(&w.at(s, n), &direct(&sim, &a, &b, s, n)))
        .fold(0.0, f64::max);
    let bound = 1e4 * d / (2.0 * h);
    println!("sources: across a node, {worst:.3} N against the bound {bound:.3} N");
    assert!(worst <= bound * (1.0 + 1e-9), "{worst} N beyond {bound} N");
    assert!(
        worst > 0.25 * bound,
        "{worst} N: the kink was not crossed between knots"
    );
}

/// With as many knots as substeps every substep is discretised exactly.
#[test]
fn a_fast_load_gets_a_knot_per_substep() {
    let sim = model();
    let h = sim.geo.h;
    let (a, b) = (
        point(sim.geo.x_of(20.6), sim.geo.y_of(10.3), 1e4),
        point(sim.geo.x_of(20.6), sim.geo.y_of(10.3) + 3.0 * h, 1.2e4),
    );
    let n = 16;
    let w = sim.window_sources(&[a], &[b], n, crate::max_travel_m(&[a], &[b]));
    assert_eq!(w.knots(), n + 1);
    for s in 0..=n {
        assert_eq!(w.at(s, n), direct(&sim, &a, &b, s, n), "substep {s}");
    }
}
