//! Local time stepping of the pavement region: against the same grid at
//! the global step (the second method: the pavement at its own step must
//! give the answer the whole ground gives at that step), long-run
//! stability after the source with the CPML and constant Q, the plan, and
//! the bad layout.

use super::{PAR, ricker};
use crate::spec::TimeStepping;
use crate::{ReceiverSpec, Simulation, WheelLoad};

use super::blocks::{assert_never_grows, stability_of, validation_ground};

fn local(mut s: crate::spec::SoilSpec) -> crate::spec::SoilSpec {
    s.grid.time_stepping = Some(TimeStepping::Local);
    s
}

fn recs() -> Vec<ReceiverSpec> {
    receivers_at(&[
        ("road", 0.0, 0.0),
        ("edge", 3.0, 0.0),
        ("x5", 5.0, 0.0),
        ("x5-d3", 5.0, 3.0),
        ("deep", 1.0, 2.0),
    ])
}

/// Receivers on the line y = 0: (name, x (m), depth (m)).
pub(super) fn receivers_at(list: &[(&str, f64, f64)]) -> Vec<ReceiverSpec> {
    list.iter()
        .map(|&(n, x, d)| ReceiverSpec {
            name: n.into(),
            x_m: x,
            y_m: 0.0,
            depth_m: d,
        })
        .collect()
}

/// Receiver traces of a Ricker load on the road at x = 0.5 m.
fn traces(spec: &crate::spec::SoilSpec, t_end: f64) -> (Vec<crate::Trace>, f64, usize) {
    traces_with(spec, &recs(), t_end)
}

/// [`traces`] at the receivers `recs`: the traces, the step (s) and the
/// pavement region's substeps.
pub(super) fn traces_with(
    spec: &crate::spec::SoilSpec,
    recs: &[ReceiverSpec],
    t_end: f64,
) -> (Vec<crate::Trace>, f64, usize) {
    let mut sim = Simulation::build(spec, recs, 1e-3, PAR).unwrap();
    let load = WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.5,
        y_m: 0.0,
        force_n: 0.0,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
    };
    let (f0, t0) = (25.0, 0.05);
    let dt = sim.dt_s();
    let n = (t_end / dt).round() as usize;
    let src_at = |sim: &Simulation, s: usize| {
        let l = WheelLoad {
            force_n: 1e5 * ricker(s as f64 * dt, f0, t0, 0),
            ..load
        };
        sim.discretise(&[l])
    };
    for s in 0..n {
        let (now, next) = (src_at(&sim, s), src_at(&sim, s + 1));
        sim.step_between(&now, &next).unwrap();
    }
    let p = sim.plan().lts.as_ref().map_or(1, |l| l.substeps);
    (sim.traces().to_vec(), dt, p)
}

/// Velocity at time t by linear interpolation of a trace.
fn at(tr: &crate::Trace, v: &[f64], t: f64) -> f64 {
    let dt = tr.time_s[1] - tr.time_s[0];
    let f = (t - tr.time_s[0]) / dt;
    let i = (f.floor().max(0.0) as usize).min(v.len() - 2);
    let a = f - i as f64;
    v[i] * (1.0 - a) + v[i + 1] * a
}

/// The validation ground's pavement (asphalt, vp 2541 m/s) at its own step
/// inside steps three times longer: the receivers on the road, at its edge,
/// beside it and below it see what the global step gives. Both are second
/// order in time; the bounds (0.5 % in the peak, 1 % RMS) allow the rest's
/// 2.5 times longer step its own second-order difference, about 6 times
/// the 0.005-0.1 % by which the global scheme moves between 4e-5 and 2e-5 s
/// here. The receivers are sampled at different times and compared at the
/// local run's samples by linear interpolation of the global trace.
#[test]
fn local_steps_give_the_global_steps_answer() {
    let g = validation_ground(6.0, 5.0, 8.0);
    let t_end = 0.2;
    let (glob, dt_g, _) = traces(&g, t_end);
    let l = local(g.clone());
    let (loc, dt_l, p) = traces(&l, t_end);
    println!("global dt {dt_g:.3e} s, local dt {dt_l:.3e} s with {p} substeps in the pavement");
    assert!(p >= 3, "the pavement needs its own step here");
    let bad = differences(&glob, &loc);
    assert!(bad.is_empty(), "{bad:#?}");
}

/// Where the traces `loc` differ from `glob` (the same receivers) by 0.5 %
/// or more in the peak, or 1 % or more in the RMS, of vz and (off the
/// symmetry plane) vx; `loc` is compared at its samples with `glob`
/// interpolated linearly.
pub(super) fn differences(glob: &[crate::Trace], loc: &[crate::Trace]) -> Vec<String> {
    let mut bad = vec![];
    for (a, b) in glob.iter().zip(loc) {
        let mut worst = 0.0f64;
        // vx vanishes on the symmetry plane x = 0
        let comps = if a.x_m > 0.0 { 2 } else { 1 };
        for (va, vb) in [(&a.vz, &b.vz), (&a.vx, &b.vx)].into_iter().take(comps) {
            let peak = va.iter().fold(0.0f64, |m, x| m.max(x.abs()));
            let (mut num, mut den) = (0.0, 0.0);
            for (i, &t) in b.time_s.iter().enumerate() {
                if t > a.time_s[a.time_s.len() - 1] {
                    break;
                }
                let r = at(a, va, t);
                num += (vb[i] - r).powi(2);
                den += r * r;
            }
            let rel = (num / den).sqrt();
            let pk = vb.iter().fold(0.0f64, |m, x| m.max(x.abs())) / peak - 1.0;
            println!(
                "{}: peak local / global - 1 = {pk:+.5}, relative rms difference {rel:.5}",
                a.name
            );
            worst = worst.max(rel);
            if pk.abs() >= 0.005 {
                bad.push(format!("{}: peak differs by {pk}", a.name));
            }
        }
        if worst >= 0.01 {
            bad.push(format!("{}: rms difference {worst}", a.name));
        }
    }
    bad
}

/// After a Ricker load on the road, the energy of the validation ground
/// with the automatic blocks, the pavement at its own step (3 substeps),
/// constant Q and the CPML through the pavement, the block interface and
/// every corner never grows: 10,000 steps of the rest (30,000 of the
/// pavement, 1 s of ground motion) in a box of x 4 m, y +-3 m.
#[test]
fn local_steps_stable_on_the_validation_ground() {
    let spec = local(validation_ground(4.0, 3.0, 9.0));
    assert_never_grows(&stability_of(&spec, 10_000, 250));
}

/// The long run: 70,000 steps of the rest, 210,000 of the pavement (7 s of
/// ground motion), in the same box.
#[test]
#[ignore = "about 7 minutes on 2 cores"]
fn local_steps_stable_on_the_validation_ground_long() {
    let spec = local(validation_ground(4.0, 3.0, 9.0));
    assert_never_grows(&stability_of(&spec, 70_000, 2_000));
}

/// What `roadvib check` reports: the region, its substeps and the cell
/// updates per step, on the validation ground with the automatic blocks.
#[test]
fn the_plan_reports_the_region_and_its_cost() {
    let spec = local(validation_ground(6.0, 5.0, 9.0));
    let p = crate::plan(&spec, &[], 1e-3).unwrap();
    let r = p.lts.as_ref().expect("a pavement region");
    assert!(
        r.substeps >= 3 && r.substeps % 2 == 1,
        "{} substeps",
        r.substeps
    );
    assert!((r.dt_s * r.substeps as f64 - p.dt_s).abs() < 1e-15);
    assert!(
        r.dt_s <= r.dt_max_s,
        "the region's step is stable for the asphalt"
    );
    // the region reaches past the pavement's half width (3.1 m) and depth
    // (0.6 m) by its margin, and not into the absorbing layers
    assert!(
        r.x_range_m.1 > 3.1 && r.x_range_m.1 < 6.0,
        "{:?}",
        r.x_range_m
    );
    assert!(r.depth_m > 0.6 && r.depth_m < 3.5, "{}", r.depth_m);
    // the region: its columns and rows over every y plane of the top
    // block, a small part of the ground
    assert_eq!(r.cells, (r.columns.1 - r.columns.0) * r.rows * p.ny);
    assert!(r.cells * 4 < p.cells, "{} of {} cells", r.cells, p.cells);
    assert!(p.cell_updates_per_step > p.cells as f64);
    // the whole ground now steps at the subgrade's pace, several times the
    // asphalt's
    let global = crate::plan(&validation_ground(6.0, 5.0, 9.0), &[], 1e-3).unwrap();
    assert!(
        p.dt_s > 2.0 * global.dt_s,
        "{} against {}",
        p.dt_s,
        global.dt_s
    );
}

/// Local stepping with dashpot boundaries, or with Rayleigh damping, is a
/// clear error naming the key.
#[test]
fn local_steps_refuse_what_they_cannot_carry() {
    let mut dash = local(validation_ground(6.0, 5.0, 9.0));
    dash.absorbing = crate::spec::Absorbing::Dashpot;
    let e = crate::plan(&dash, &[], 1e-3).unwrap_err().to_string();
    assert!(
        e.contains("soil.grid.time_stepping") && e.contains("pml"),
        "{e}"
    );
    let mut ray = local(validation_ground(6.0, 5.0, 9.0));
    ray.damping = crate::spec::DampingSpec {
        kind: crate::spec::DampingKind::Rayleigh,
        ratio: Some(0.03),
        f1_hz: Some(5.0),
        f2_hz: Some(30.0),
        mechanisms: None,
        memory: None,
    };
    let e = crate::plan(&ray, &[], 1e-3).unwrap_err().to_string();
    assert!(
        e.contains("soil.grid.time_stepping") && e.contains("constant-q"),
        "{e}"
    );
}

/// A ground whose deeper block needs a shorter step than the top block even
/// with the pavement setting the top block's: a soft base course (vp 1000
/// m/s, 0.5 m deep, 3 m wide) on 400 m/s soil, bedrock (vp 4000 m/s) below
/// 3 m, a rigid bottom at 6 m, the block interface at 1.5 m, and
/// `time_stepping` not given. Beside the pavement `x_extent_m` of the
/// ground: at 2 m the pavement region and its halo reach into the lateral
/// absorbing layers.
fn bedrock_ground(x_extent_m: f64) -> crate::spec::SoilSpec {
    use super::layer_v;
    let mut s = super::base(0.25, 400.0, 200.0, 2000.0, 40.0);
    super::set_box(&mut s, x_extent_m, 5.0, 6.0);
    s.bottom = crate::spec::Bottom::Rigid;
    s.layers = vec![
        layer_v(3.0, 400.0, 200.0, 2000.0),
        layer_v(3.0, 4000.0, 2000.0, 2500.0),
    ];
    s.pavement = Some(crate::spec::PavementSpec {
        width_m: 3.0,
        layers: vec![layer_v(0.5, 1000.0, 500.0, 2000.0)],
    });
    s.grid = super::blocks::blocks(&[(1.5, 2)]);
    s.grid.time_stepping = None;
    s
}

/// With the default time stepping, a pavement region the top block cannot
/// carry goes without its own step while the deeper blocks keep theirs
/// (three steps per step of the top block here), and the plan says why,
/// naming what would carry it; `time_stepping = "local"` asked for is then
/// the error it names. Where the ground is wide enough the region has its
/// own step and there is nothing to say.
#[test]
fn the_default_keeps_the_blocks_own_steps_where_the_region_does_not_fit() {
    let s = bedrock_ground(2.0);
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    println!(
        "top block at the pavement's step {:.3e} s, the deeper block {} steps per step; {:?}",
        p.dt_s, p.lower_substeps, p.region_not_carried
    );
    assert!(p.lts.is_none(), "{:?}", p.lts);
    assert_eq!(p.lower_substeps, 3, "the deeper block's own step");
    assert!(p.blocks[0].dt_s <= p.blocks[0].dt_max_s);
    let why = p.region_not_carried.as_deref().expect("the reason");
    assert!(
        why.contains("soil.x_extent_m") && why.contains("absorbing layers"),
        "{why}"
    );
    // the model builds so, and steps
    let mut sim = Simulation::build(&s, &[], 1e-3, PAR).unwrap();
    assert!(sim.plan().lts.is_none() && sim.plan().lower_substeps == 3);
    sim.step_with(&[]).unwrap();
    let mut asked = s.clone();
    asked.grid.time_stepping = Some(TimeStepping::Local);
    let e = crate::plan(&asked, &[], 1e-3).unwrap_err().to_string();
    assert!(e.contains("soil.x_extent_m"), "{e}");
    let wide = crate::plan(&bedrock_ground(4.0), &[], 1e-3).unwrap();
    assert!(wide.lts.is_some() && wide.region_not_carried.is_none());
    assert!(wide.lts.as_ref().unwrap().substeps >= 3 && wide.dt_s > p.dt_s);
}

/// The same on the validation ground 3.5 m wide, whose pavement region
/// reaches into the lateral absorbing layers: the top block steps at the
/// asphalt's step.
#[test]
fn the_default_says_when_the_region_reaches_the_absorbing_layers() {
    let mut s = validation_ground(3.5, 3.0, 9.0);
    s.grid.time_stepping = None;
    let p = crate::plan(&s, &[], 1e-3).unwrap();
    assert!(p.lts.is_none());
    assert_eq!(p.blocks[0].dt_limiting_layer, "pavement 1");
    let why = p.region_not_carried.as_deref().expect("the reason");
    assert!(why.contains("soil.x_extent_m"), "{why}");
    let e = crate::plan(&local(s), &[], 1e-3).unwrap_err().to_string();
    assert!(e.contains("soil.x_extent_m"), "{e}");
}

/// The plan's time stepping is what its parts do, not what was asked for:
/// local exactly when the pavement region has its own substeps or the
/// deeper blocks step more than once per step of the top block.
#[test]
fn the_time_stepping_is_what_the_parts_do() {
    use crate::spec::GridKind;
    let plan = |s: &crate::spec::SoilSpec| crate::plan(s, &[], 1e-3).unwrap();
    // one block and no pavement, local asked for: every cell at one step
    let mut one = local(validation_ground(6.0, 5.0, 9.0));
    one.pavement = None;
    one.grid.kind = GridKind::Uniform;
    let p = plan(&one);
    assert!(p.blocks.len() == 1 && p.lts.is_none() && p.lower_substeps == 1);
    assert_eq!(p.time_stepping(), TimeStepping::Global);
    // two blocks and no pavement on homogeneous ground, local asked for:
    // the coarse block could step longer, so both take the top one's
    let mut two = local(super::base(0.25, 400.0, 200.0, 2000.0, 30.0));
    two.grid = super::blocks::blocks(&[(5.0, 2)]);
    two.grid.time_stepping = Some(TimeStepping::Local);
    let p = plan(&two);
    assert!(p.blocks.len() == 2 && p.lts.is_none() && p.lower_substeps == 1);
    assert_eq!(p.time_stepping(), TimeStepping::Global);
    // the pavement region alone at its own step, on one block
    let mut region = local(validation_ground(6.0, 5.0, 9.0));
    region.grid.kind = GridKind::Uniform;
    let p = plan(&region);
    assert!(p.blocks.len() == 1 && p.lts.is_some());
    assert_eq!(p.time_stepping(), TimeStepping::Local);
    // the deeper blocks alone at their own step
    let mut deeper = local(validation_ground(6.0, 5.0, 12.0));
    deeper.pavement = None;
    let p = plan(&deeper);
    assert!(p.lts.is_none() && p.lower_substeps > 1);
    assert_eq!(p.time_stepping(), TimeStepping::Local);
}

/// Traces at `recs` (component c: 0 vx, 2 vz) of a plane pulse started as
/// the velocity profile exp(-((d - 5 m) / w)^2) in the laterally periodic
/// column `spec`, until `t_end` (s), with the pavement region's substeps
/// forced to `substeps` (0: none forced), and the plan.
fn column_pulse(
    spec: &crate::spec::SoilSpec,
    substeps: usize,
    c: usize,
    w: f64,
    recs: &[ReceiverSpec],
    t_end: f64,
) -> (Vec<Vec<f64>>, crate::Plan) {
    crate::fd::local::FORCED_REGION_SUBSTEPS.set(substeps);
    let built = Simulation::build(spec, recs, 1e-3, PAR);
    crate::fd::local::FORCED_REGION_SUBSTEPS.set(0);
    let mut sim = built.unwrap();
    sim.set_v_profile(c, |d| (-((d - 5.0) / w).powi(2)).exp());
    let n = (t_end / sim.dt_s()).ceil() as usize;
    for _ in 0..n {
        sim.step_with(&[]).unwrap();
    }
    let traces = sim
        .traces()
        .iter()
        .map(|t| if c == 0 { t.vx.clone() } else { t.vz.clone() })
        .collect();
    (traces, sim.plan().clone())
}

/// The pavement region's time-step interface alone: a laterally periodic
/// homogeneous column (vp 400, vs 200 m/s, h = 0.25 m) whose pavement is
/// the ground itself, 0.5 m deep and as wide as the column, so that the
/// region (forced to three substeps per step: on this ground one step would
/// do) spans every column and its bottom at 1 m is a horizontal interface
/// of the time step only. A P (vz) and an S (vx) pulse started at 5 m
/// depth: the upgoing half crosses the region's bottom, reflects at the
/// free surface (velocity reflection coefficient +1 at normal incidence)
/// and comes back down through it. At a receiver 3 m deep (on a node of
/// the component) the closed form is the upgoing half-pulse (peak 0.5 of
/// the initial one) and then the surface-reflected one (0.5); both peaks
/// within 1 % of it, and the whole trace within 1 % of the incident peak of
/// the same column at one step (the region's echo and its transmission
/// error together).
#[test]
fn plane_waves_cross_the_pavement_regions_time_step_interface() {
    let h = 0.25;
    let mut spec = super::blocks::column(h, 40.0);
    let width = 2.0 * spec.x_extent_m;
    spec.pavement = Some(crate::spec::PavementSpec {
        width_m: width,
        layers: vec![super::layer_v(0.5, 400.0, 200.0, 2000.0)],
    });
    let w = 3.0 * h;
    let mut failed = vec![];
    for (c, name, speed, depth) in [(2, "P", 400.0, 3.125), (0, "S", 200.0, 3.0)] {
        let recs = receivers_at(&[("below", 0.0, depth)]);
        // the reflected half has passed the receiver by 2.5 widths
        let t_end = (5.0 + depth + 2.5 * w) / speed;
        let (one, p1) = column_pulse(&spec, 0, c, w, &recs, t_end);
        assert!(p1.lts.is_none(), "one step: {:?}", p1.lts);
        let (own, p3) = column_pulse(&spec, 3, c, w, &recs, t_end);
        let r = p3.lts.as_ref().expect("the region at its own step");
        assert_eq!(r.substeps, 3);
        assert_eq!(r.columns, (0, p3.nx), "the region spans the column");
        assert!(r.depth_m < depth - 1.0, "the receiver below the region");
        assert_eq!(p1.dt_s, p3.dt_s, "the same step outside the region");
        let dt = p3.dt_s;
        let times: Vec<f64> = (0..own[0].len()).map(|n| (n as f64 + 0.5) * dt).collect();
        // the two arrivals, at (5 - d) / c and (5 + d) / c, split at 5 / c
        let split = times.partition_point(|&t| t < 5.0 / speed);
        // the peak's time (s) and value
        let peak_at = |v: &[f64], lo: usize, hi: usize| {
            let i = (lo..hi)
                .max_by(|&a, &b| v[a].abs().total_cmp(&v[b].abs()))
                .expect("samples");
            let abs: Vec<f64> = v.iter().map(|x| x.abs()).collect();
            super::parabolic(&times, &abs, i)
        };
        let peak = |v: &[f64], lo: usize, hi: usize| peak_at(v, lo, hi).1;
        let n = own[0].len();
        let up = peak(&own[0], 0, split) / 0.5 - 1.0;
        let back = peak(&own[0], split, n) / 0.5 - 1.0;
        let (up1, back1) = (
            peak(&one[0], 0, split) / 0.5 - 1.0,
            peak(&one[0], split, n) / 0.5 - 1.0,
        );
        let diff_in = |lo: usize, hi: usize| {
            (lo..hi)
                .map(|i| (own[0][i] - one[0][i]).abs())
                .fold(0.0, f64::max)
                / 0.5
        };
        // the echo off the region's bottom (from 1 m) reaches the receiver
        // between the two arrivals, after the direct pulse has passed
        let echo_from =
            times.partition_point(|&t| t < (4.0 + depth - 1.0) / speed - 1.5 * w / speed);
        let echo_to = times.partition_point(|&t| t < (5.0 + depth) / speed - 2.0 * w / speed);
        println!(
            "{name}: difference from one step: direct {:.5}, between the arrivals {:.5}, reflected {:.5}",
            diff_in(0, echo_from.min(split).max(1)),
            diff_in(echo_from, echo_to),
            diff_in(echo_to, n)
        );
        let diff = diff_in(0, n);
        // the time between the two peaks against the closed form's 2 d / c
        let lag = |v: &[f64]| peak_at(v, split, n).0 - peak_at(v, 0, split).0 - 2.0 * depth / speed;
        println!(
            "{name}: time between the peaks - 2 d / c: {:+.2e} s, at one step {:+.2e} s (a step: {dt:.2e} s)",
            lag(&own[0]),
            lag(&one[0])
        );
        println!(
            "{name}: upgoing peak / closed form - 1 = {up:+.5} (one step {up1:+.5}), reflected \
             {back:+.5} (one step {back1:+.5}); largest difference from one step {diff:.5} of \
             the incident peak"
        );
        for (what, e) in [("upgoing peak", up), ("reflected peak", back)] {
            if e.abs() >= 0.01 {
                failed.push(format!("{name}: {what} off the closed form by {e:+.5}"));
            }
        }
        if diff >= 0.01 {
            failed.push(format!("{name}: differs from one step by {diff:.5}"));
        }
    }
    assert!(failed.is_empty(), "{failed:#?}");
}
