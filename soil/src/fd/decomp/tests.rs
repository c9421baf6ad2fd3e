use super::*;
use crate::spec::GridSpec;

/// Two blocks by hand: the top one 5 x 17 x 3 nodes at h = 0.5 m from
/// y = -1 m, the deeper one 3 x 9 x 4 at 1 m with 3 steps per top step.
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
        halo_planes: 0,
        velocity_exchanges: 0,
        stress_exchanges: 0,
    };
    let (ny0, ny1) = if periodic { (16, 8) } else { (17, 9) };
    let mut g = YGrid {
        parts: vec![
            part("block 0", 0.5, 5, ny0, 3, 1, 1),
            part("block 1", 1.0, 3, ny1, 4, 2, 3),
        ],
        y0_m: -1.0,
        h_m: 0.5,
        periodic,
    };
    g.count_exchanges();
    g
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
    let g = two_blocks(false);
    // the deeper block at 3 steps of its own, factor 2: the top block's
    // stresses before its velocity update, its restriction and the 3 + 1
    // fills of block 1's stress ghost rows (6); its velocities before its
    // restriction, its stress update, the receivers and the 2 + 1 velocity
    // fills (6); block 1: 3 updates of each kind, 3 + 1 stress fills (7),
    // 2 + 1 velocity fills and its receivers at mid-step (7)
    let ex: Vec<(usize, usize)> = g
        .parts
        .iter()
        .map(|p| (p.velocity_exchanges, p.stress_exchanges))
        .collect();
    assert_eq!(ex, vec![(6, 6), (7, 7)]);
    // the top block's halo reaches the restriction filters' 4 planes, the
    // coarsest block's the stencil's 2
    let depths: Vec<usize> = g.parts.iter().map(|p| p.halo_planes).collect();
    assert_eq!(depths, vec![4, 2]);
    let d = decompose_grid(&g, 2).unwrap();
    // 9 coarse columns, 3 per slab
    assert_eq!(d.max_ranks, 3);
    // columns of 2 top nodes and 1 deep node: 15 * 2 + 12 * 3 = 66 updates
    // each, the last (node 16 alone) 15 + 36 = 51; the half of 579 lies
    // nearest the edge after four columns
    let (a, b) = (&d.slabs[0], &d.slabs[1]);
    assert_eq!(a.nodes, vec![(0, 8), (0, 4)]);
    assert_eq!(b.nodes, vec![(8, 17), (4, 9)]);
    assert_eq!(a.cells, vec![120, 48]);
    assert_eq!(a.cell_updates_per_step, 120.0 + 144.0);
    assert_eq!(b.cell_updates_per_step, 135.0 + 180.0);
    assert_eq!(d.cell_updates_per_step, 579.0);
    assert_eq!((a.y_min_m, a.y_max_m), (-1.0, 3.0));
    assert_eq!((b.y_min_m, b.y_max_m), (3.0, 7.0));
    // one face each, whole padded planes: the top block's 4 planes of 9 x
    // 7 values, 6 exchanges of 3 fields and 6 of 6; block 1's 2 planes of
    // 7 x 8 values, 7 of 3 and 7 of 6
    let top = (6 * 3 + 6 * 6) * 4 * 9 * 7;
    let deep = (7 * 3 + 7 * 6) * 2 * 7 * 8;
    for s in [a, b] {
        assert_eq!(s.faces, 1);
        assert_eq!(s.halo_bytes_per_step, (top + deep) * 4);
        assert_eq!(s.halo_bytes_per_step, 82_656);
        assert_eq!(s.messages_per_step, 26);
    }
}

#[test]
fn a_periodic_grid_has_two_faces_on_every_rank() {
    let d = decompose_grid(&two_blocks(true), 2).unwrap();
    assert_eq!(d.slabs[0].nodes, vec![(0, 8), (0, 4)]);
    assert_eq!(d.slabs[1].nodes, vec![(8, 16), (4, 8)]);
    assert!(d.slabs.iter().all(|s| s.faces == 2));
    assert_eq!(d.slabs[1].y_max_m, 7.0);
    assert_eq!(
        decompose_grid(&two_blocks(true), 1).unwrap().slabs[0].faces,
        0
    );
}

#[test]
fn zero_or_too_many_ranks_are_refused_with_the_largest_allowed() {
    let g = two_blocks(false);
    assert_eq!(
        decompose_grid(&g, 4).unwrap_err(),
        DecompError::TooManyRanks {
            ranks: 4,
            max: 3,
            halo: MIN_COLUMNS,
            columns: 9
        }
    );
    assert_eq!(
        decompose_grid(&g, 0).unwrap_err(),
        DecompError::NoRanks { max: 3 }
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
                    b - a >= part.halo_planes,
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
    for n in [1, 2, 4, 8, 16] {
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
    // 26 messages of 1 ms, 82,656 bytes at 1 MB/s; 264 updates at 1000/s
    let r = &e.per_rank[0];
    assert!(
        (r.communication_s - (26e-3 + 82_656e-6)).abs() < 1e-12,
        "{r:?}"
    );
    assert!((r.compute_s - 0.264).abs() < 1e-12);
    assert!(matches!(
        estimate(&d, &Network::TYPICAL, 0.0),
        Err(CostError::Invalid { .. })
    ));
}
