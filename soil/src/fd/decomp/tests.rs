use super::*;
use crate::spec::GridSpec;

/// Two blocks by hand: the top one 5 x 9 x 3 nodes at h = 0.5 m from
/// y = -1 m, the deeper one 3 x 5 x 4 at 1 m with 3 steps per top step.
fn two_blocks(periodic: bool) -> YGrid {
    let part = |name: &str, h_m, nx, ny, nz, ratio, substeps| Part {
        name: name.into(),
        h_m,
        nx,
        ny,
        nz,
        ratio,
        substeps,
        is_block: true,
    };
    let (ny0, ny1) = if periodic { (8, 4) } else { (9, 5) };
    YGrid {
        parts: vec![
            part("block 0", 0.5, 5, ny0, 3, 1, 1),
            part("block 1", 1.0, 3, ny1, 4, 2, 3),
        ],
        y0_m: -1.0,
        h_m: 0.5,
        periodic,
    }
}

/// The validation ground (lombaert2003-plateau.toml's) on the default
/// grid: two blocks, the deeper one at its own step, and the pavement
/// region at its own.
fn validation_plan() -> Plan {
    let mut spec = crate::tests::blocks::validation_ground(26.0, 14.0, 15.0);
    spec.grid = GridSpec::default();
    crate::plan(&spec, &[], 5e-4).expect("plan")
}

#[test]
fn halo_bytes_and_slabs_of_a_small_case_by_hand() {
    let d = decompose_grid(&two_blocks(false), 2).unwrap();
    assert_eq!(d.max_ranks, 2);
    // columns of 2 top nodes and 1 deep node: 15 * 2 + 12 * 3 = 66 updates
    // each, the last (node 8 alone) 15 + 36 = 51; the half of 315 lies
    // nearest the edge after two columns
    let (a, b) = (&d.slabs[0], &d.slabs[1]);
    assert_eq!(a.nodes, vec![(0, 4), (0, 2)]);
    assert_eq!(b.nodes, vec![(4, 9), (2, 5)]);
    assert_eq!(a.cells, vec![60, 24]);
    assert_eq!(a.cell_updates_per_step, 60.0 + 72.0);
    assert_eq!(b.cell_updates_per_step, 75.0 + 108.0);
    assert_eq!(d.cell_updates_per_step, 315.0);
    assert_eq!((a.y_min_m, a.y_max_m), (-1.0, 1.0));
    assert_eq!((b.y_min_m, b.y_max_m), (1.0, 3.0));
    // one face each: 2 planes x 9 fields x 4 bytes of 5 x 3 nodes once,
    // and of 3 x 4 nodes three times; two messages per substep
    let top = 2 * 15 * 9 * 4;
    let deep = 3 * 2 * 12 * 9 * 4;
    for s in [a, b] {
        assert_eq!(s.faces, 1);
        assert_eq!(s.halo_bytes_per_step, top + deep);
        assert_eq!(s.halo_bytes_per_step, 3672);
        assert_eq!(s.messages_per_step, 8);
    }
}

#[test]
fn a_periodic_grid_has_two_faces_on_every_rank() {
    let d = decompose_grid(&two_blocks(true), 2).unwrap();
    assert_eq!(d.slabs[0].nodes, vec![(0, 4), (0, 2)]);
    assert_eq!(d.slabs[1].nodes, vec![(4, 8), (2, 4)]);
    assert!(d.slabs.iter().all(|s| s.faces == 2));
    assert_eq!(d.slabs[1].y_max_m, 3.0);
    assert_eq!(
        decompose_grid(&two_blocks(true), 1).unwrap().slabs[0].faces,
        0
    );
}

#[test]
fn zero_or_too_many_ranks_are_refused_with_the_largest_allowed() {
    let g = two_blocks(false);
    assert_eq!(
        decompose_grid(&g, 3).unwrap_err(),
        DecompError::TooManyRanks {
            ranks: 3,
            max: 2,
            halo: HALO,
            columns: 5
        }
    );
    assert_eq!(
        decompose_grid(&g, 0).unwrap_err(),
        DecompError::NoRanks { max: 2 }
    );
    let p = validation_plan();
    let max = max_ranks(&YGrid::from_plan(&p));
    assert!(decompose(&p, max).is_ok());
    let e = decompose(&p, max + 1).unwrap_err().to_string();
    assert!(e.contains(&format!("1 to {max}")), "{e}");
}

#[test]
fn the_slabs_cover_every_node_of_every_part_once_on_coarse_nodes() {
    let p = validation_plan();
    let g = YGrid::from_plan(&p);
    assert_eq!(g.parts.len(), 3, "{:?}", g.parts);
    assert_eq!(g.parts[1].name, "pavement region");
    let r = g.coarse_ratio();
    assert_eq!(r, 2);
    for n in [1, 2, 3, 5, 8, max_ranks(&g)] {
        let d = decompose(&p, n).unwrap();
        assert_eq!(d.slabs.len(), n);
        for (k, part) in g.parts.iter().enumerate() {
            let mut next = 0;
            for s in &d.slabs {
                let (a, b) = s.nodes[k];
                assert_eq!(a, next, "{n} ranks, {}: a gap or an overlap", part.name);
                assert!(
                    b - a >= HALO,
                    "{n} ranks, {}: thinner than a halo",
                    part.name
                );
                next = b;
            }
            assert_eq!(next, part.ny, "{n} ranks, {}", part.name);
        }
        for s in &d.slabs[1..] {
            assert_eq!(s.nodes[0].0 % r, 0, "a boundary off the coarse nodes");
        }
        let sum: f64 = d.slabs.iter().map(|s| s.cell_updates_per_step).sum();
        assert_eq!(sum, p.cell_updates_per_step);
        assert_eq!(d.cell_updates_per_step, p.cell_updates_per_step);
    }
}

#[test]
fn the_slabs_balance_the_updates_within_one_coarse_column() {
    let p = validation_plan();
    let g = YGrid::from_plan(&p);
    let heaviest = (0..g.columns())
        .map(|c| g.updates_of(c, c + 1))
        .fold(0.0, f64::max);
    for n in [2, 3, 4, 7, 10, 16] {
        let d = decompose(&p, n).unwrap();
        let mean = d.cell_updates_per_step / n as f64;
        for s in &d.slabs {
            assert!(
                (s.cell_updates_per_step - mean).abs() <= heaviest,
                "{n} ranks: rank {} has {} updates, mean {mean}, a column {heaviest}",
                s.rank,
                s.cell_updates_per_step
            );
        }
    }
}

#[test]
fn one_rank_exchanges_nothing_and_scales_perfectly() {
    let d = decompose(&validation_plan(), 1).unwrap();
    let s = &d.slabs[0];
    assert_eq!(
        (s.faces, s.halo_bytes_per_step, s.messages_per_step),
        (0, 0, 0)
    );
    assert_eq!(s.boundary_updates_per_step, 0.0);
    let e = estimate(&d, &Network::TYPICAL, 90.0).unwrap();
    assert_eq!(e.communication_share, 0.0);
    assert_eq!(e.efficiency_without_overlap, 1.0);
    assert_eq!(e.efficiency_with_overlap, 1.0);
}

#[test]
fn the_efficiency_falls_as_the_ranks_grow() {
    let p = validation_plan();
    let mut last = (f64::INFINITY, f64::INFINITY, 0.0);
    for n in [1, 2, 4, 8, 16, 32] {
        let e = estimate(&decompose(&p, n).unwrap(), &Network::TYPICAL, 90.0).unwrap();
        assert!(
            e.efficiency_without_overlap < last.0 || n == 1,
            "{n}: {e:?}"
        );
        assert!(e.efficiency_with_overlap <= last.1 + 1e-12, "{n}: {e:?}");
        assert!(e.efficiency_with_overlap >= e.efficiency_without_overlap);
        assert!(e.communication_share >= last.2, "{n}: {e:?}");
        last = (
            e.efficiency_without_overlap,
            e.efficiency_with_overlap,
            e.communication_share,
        );
    }
}

#[test]
fn an_exchange_costs_a_latency_and_its_bytes_over_the_bandwidth() {
    let d = decompose_grid(&two_blocks(false), 2).unwrap();
    let net = Network {
        bandwidth_bytes_per_s: 1e6,
        latency_s: 1e-3,
    };
    let e = estimate(&d, &net, 1e-3).unwrap();
    // 8 messages of 1 ms, 3672 bytes at 1 MB/s; 132 updates at 1000/s
    let r = &e.per_rank[0];
    assert!(
        (r.communication_s - (8e-3 + 3672e-6)).abs() < 1e-12,
        "{r:?}"
    );
    assert!((r.compute_s - 0.132).abs() < 1e-12);
    assert!(matches!(
        estimate(&d, &Network::TYPICAL, 0.0),
        Err(CostError::Invalid { .. })
    ));
}
