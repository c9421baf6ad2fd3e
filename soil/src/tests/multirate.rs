//! Local time stepping of the deeper grid blocks (`fd::multirate`): on a
//! ground whose stiff layer lies in the coarse block, the blocks below take
//! three steps per step of the top block. Against the same grid at one
//! step for all blocks (the second method), long-run stability after the
//! source with the CPML and constant Q, and the plan.

use super::blocks::{assert_decays, assert_never_grows, stability_of, validation_ground};
use super::layer_e;
use super::lts::{differences, receivers_at, traces_with};
use crate::spec::{BlockSpec, GridKind, SoilSpec, TimeStepping};

/// The validation ground's pavement and loam 3 (vp 417 m/s) to 5 m over
/// layer 5 (vp 1967 m/s, Poisson's ratio 0.47), a factor-2 block from 2 m:
/// the stiff layer, 6 coarse cells below the interface, sets the coarse
/// block's step at 0.4 times the top block's own.
fn stiff_below(x_extent: f64, y_half: f64, depth: f64, stepping: TimeStepping) -> SoilSpec {
    let mut s = validation_ground(x_extent, y_half, depth);
    s.layers = vec![
        layer_e(5.0, 223.0, 0.33, 1900.0),
        layer_e(1.0, 1288.0, 0.47, 2000.0),
    ];
    s.grid.kind = GridKind::Blocks;
    s.grid.blocks = vec![BlockSpec {
        top_m: 2.0,
        factor: 2,
    }];
    s.grid.time_stepping = Some(stepping);
    s
}

/// What `roadvib check` reports: the top block at the loam's step, the
/// coarse block at a third of it, and the cell updates of both.
#[test]
fn the_plan_gives_the_deeper_blocks_their_own_step() {
    let s = stiff_below(6.0, 5.0, 9.0, TimeStepping::Local);
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    assert_eq!(p.lower_substeps, 3, "{p:#?}");
    assert_eq!(p.blocks.len(), 2);
    let (top, low) = (&p.blocks[0], &p.blocks[1]);
    assert!((top.dt_s - p.dt_s).abs() < 1e-15);
    assert!((low.dt_s * 3.0 - p.dt_s).abs() < 1e-15);
    assert!(top.dt_s <= top.dt_max_s && low.dt_s <= low.dt_max_s);
    // the coarse block alone could not take the top block's step
    assert!(low.dt_max_s < p.dt_s);
    let r = p.lts.as_ref().expect("a pavement region");
    let want = (top.cells + 3 * low.cells + r.cells * r.substeps) as f64;
    assert!((p.cell_updates_per_step - want).abs() < 0.5);
    // and it is cheaper than one step for all
    let g = stiff_below(6.0, 5.0, 9.0, TimeStepping::Global);
    let pg = crate::plan(&g, &[], 1e-3).unwrap();
    let per_s = |p: &crate::Plan| p.cell_updates_per_step / p.dt_s;
    assert!(per_s(&p) < 0.7 * per_s(&pg), "{} {}", per_s(&p), per_s(&pg));
}

/// The traces with the deeper blocks at their own step (and the pavement at
/// its own) against one step for all blocks (set by the stiff layer), at
/// receivers on the road, beside it, in the coarse block and under the
/// stiff layer's top: within 0.5 % in the peak and 1 % RMS
/// ([`differences`], the bounds of the pavement's local stepping).
#[test]
fn the_deeper_blocks_own_step_gives_the_global_steps_answer() {
    let recs = receivers_at(&[
        ("road", 0.0, 0.0),
        ("x5", 5.0, 0.0),
        ("x1-d3", 1.0, 3.0),
        ("x3-d6", 3.0, 6.0),
    ]);
    let t_end = 0.2;
    let (glob, dt_g, _) = traces_with(
        &stiff_below(6.0, 5.0, 8.0, TimeStepping::Global),
        &recs,
        t_end,
    );
    let (loc, dt_l, p) = traces_with(
        &stiff_below(6.0, 5.0, 8.0, TimeStepping::Local),
        &recs,
        t_end,
    );
    println!("global dt {dt_g:.3e} s; local: top {dt_l:.3e} s, the pavement {p} substeps");
    assert!(dt_l > 2.0 * dt_g);
    let bad = differences(&glob, &loc);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Without a pavement (no region of its own in the top block) the deeper
/// blocks still take their own step: three per step of the top block, and
/// the traces of one step for all within the same bounds.
#[test]
fn without_a_pavement_the_deeper_blocks_take_their_own_step() {
    let bare = |stepping| {
        let mut s = stiff_below(6.0, 5.0, 8.0, stepping);
        s.pavement = None;
        s
    };
    let p = crate::plan(&bare(TimeStepping::Local), &[], 1e-3).unwrap();
    assert!(p.lts.is_none(), "{p:#?}");
    assert_eq!(p.lower_substeps, 3, "{p:#?}");
    let (top, low) = (&p.blocks[0], &p.blocks[1]);
    assert!((low.dt_s * 3.0 - top.dt_s).abs() < 1e-15);
    assert!(low.dt_max_s < top.dt_s && top.dt_s <= top.dt_max_s);
    let want = (top.cells + 3 * low.cells) as f64;
    assert!((p.cell_updates_per_step - want).abs() < 0.5);
    let recs = receivers_at(&[("road", 0.0, 0.0), ("x5", 5.0, 0.0), ("x3-d6", 3.0, 6.0)]);
    let (glob, dt_g, _) = traces_with(&bare(TimeStepping::Global), &recs, 0.2);
    let (loc, dt_l, _) = traces_with(&bare(TimeStepping::Local), &recs, 0.2);
    assert!(dt_l > 2.0 * dt_g, "{dt_l} {dt_g}");
    let bad = differences(&glob, &loc);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// After a Ricker load on the road, the energy never grows with the deeper
/// blocks at their own step, the pavement at its own, constant Q and the
/// CPML through the pavement, the interface and every corner: 10,000 steps
/// of the top block (30,000 of the coarse block, 2.5 s) in a box of x 4 m,
/// y +-3 m.
#[test]
fn the_deeper_blocks_own_step_is_stable() {
    let s = stiff_below(4.0, 3.0, 9.0, TimeStepping::Local);
    assert_never_grows(&stability_of(&s, 10_000, 250));
}

/// The validation ground on its automatic layout (the coarse block from
/// 2.0 m, one coarse cell above layer 4) with the deeper blocks at a third
/// of the top block's step and the pavement region at its own: 12,000
/// steps of the top block (3 s) after the source. Before the restriction
/// was filtered along x and y too ([`crate::fd::interface`]) this case
/// grew sevenfold every 500 steps from 3,000 steps on, and the validation
/// pass blew up at the interface at 1.41 s; now it decays to a floor of
/// 6e-11 of the start (asserted below 1e-9).
#[test]
fn the_auto_layout_with_its_own_steps_is_stable() {
    let mut s = super::blocks::validation_ground(6.0, 5.0, 12.0);
    s.grid.time_stepping = Some(TimeStepping::Local);
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    assert_eq!(p.blocks.len(), 2, "{p:#?}");
    assert!((p.blocks[1].top_m - 2.0).abs() < 1e-9, "{:?}", p.blocks[1]);
    assert_eq!(p.lower_substeps, 3);
    let e = stability_of(&s, 12_000, 500);
    assert_decays(&e);
}

/// The validation ground without its pavement on the automatic layout:
/// no pavement region, only the deeper blocks at their own step (three per
/// step of the top block) under constant Q and the CPML through the
/// interface and every corner: 12,000 steps of the top block (3 s) after
/// the source, never growing, down to below 1e-9 of the start (measured:
/// 3.3e-11).
#[test]
fn without_a_pavement_the_auto_layout_with_its_own_steps_is_stable() {
    let s = bare_validation_ground();
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    assert!(p.lts.is_none(), "{p:#?}");
    assert_eq!(p.blocks.len(), 2, "{p:#?}");
    assert_eq!(p.lower_substeps, 3, "{p:#?}");
    let e = stability_of(&s, 12_000, 500);
    assert_decays(&e);
}

/// The long run of [`without_a_pavement_the_auto_layout_with_its_own_steps_is_stable`]:
/// 40,000 steps of the top block (10 s of ground motion).
#[test]
#[ignore = "about 5 minutes on 2 cores"]
fn without_a_pavement_the_auto_layout_with_its_own_steps_is_stable_long() {
    let e = stability_of(&bare_validation_ground(), 40_000, 2_000);
    assert_decays(&e);
}

/// The validation ground of [`validation_ground`] in a box of x 6 m, y
/// +-5 m, 12 m deep, without its pavement, each block at its own step.
fn bare_validation_ground() -> SoilSpec {
    let mut s = validation_ground(6.0, 5.0, 12.0);
    s.pavement = None;
    s.grid.time_stepping = Some(TimeStepping::Local);
    s
}

/// Plane waves across an interface of both kinds, a spatial factor and a
/// time-step ratio: the coarse block at a third of the top block's step
/// (forced: on this homogeneous ground it could take the top block's), with
/// the bounds of the single-step interface: P and S at normal incidence,
/// factor 2 and 3, echo below 1 % of the incident peak and the transmitted
/// peak within 1 % of the closed form; P at 30, 45 and 60 degrees and SV at
/// 40, 50 and 60 degrees, echo below 1 % and the transmitted peaks within
/// 1 % of the closed form and of the uniform grid's.
#[test]
fn plane_waves_cross_a_time_step_ratio() {
    crate::model::FORCED_LOWER_SUBSTEPS.set(3);
    let mut s = super::blocks::column(0.25, 40.0);
    s.grid = super::blocks::blocks(&[(10.0, 2)]);
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    assert_eq!(p.lower_substeps, 3);
    assert!((p.blocks[1].dt_s * 3.0 - p.blocks[0].dt_s).abs() < 1e-15);
    super::blocks::plane_wave_bounds();
    let mut failed = super::blocks::oblique_failures(false, &[30.0, 45.0, 60.0]);
    failed.extend(super::blocks::oblique_failures(true, &[40.0, 50.0, 60.0]));
    crate::model::FORCED_LOWER_SUBSTEPS.set(0);
    assert!(failed.is_empty(), "{failed:#?}");
}

/// The long run of [`the_auto_layout_with_its_own_steps_is_stable`]: 40,000
/// steps of the top block (10 s of ground motion; 120,000 of the coarse
/// block, 280,000 of the pavement region). Measured: 1.1e-1 -> 6.4e-12 J
/// after the source, never growing.
#[test]
#[ignore = "about 5 minutes on 2 cores"]
fn the_auto_layout_with_its_own_steps_is_stable_long() {
    let mut s = super::blocks::validation_ground(6.0, 5.0, 12.0);
    s.grid.time_stepping = Some(TimeStepping::Local);
    let e = stability_of(&s, 40_000, 2_000);
    assert_decays(&e);
}
