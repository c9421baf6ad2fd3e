//! The grid split into slabs along y (`fd::halo`), each slab stepped by a
//! thread of its own and linked by [`Loopback`] as MPI ranks would be:
//! every receiver's trace and the surface peaks on every slab's own planes
//! equal the whole grid's bit for bit, with the slab faces crossing the
//! absorbing layers, the pavement region, the block interfaces and the
//! wheel's path.

use std::sync::Arc;
use std::sync::atomic::{AtomicU64, Ordering};

use super::blocks::validation_ground;
use super::{layer_e, ricker};
use crate::Parallelism;
use crate::decomp::{Decomposition, decompose};
use crate::fd::Simulation;
use crate::halo::{Halo, Loopback, Message, Received, SlabError, Transfer};
use crate::load::{WheelId, WheelLoad};
use crate::spec::{BlockSpec, GridKind, ReceiverSpec, SoilSpec, TimeStepping};

/// Coupling window (s).
const WINDOW_S: f64 = 1e-3;

/// A wheel rolling along the road from y = -2.5 m at 10 m/s, its force a
/// static 20 kN plus a Ricker pulse, at the start of window `w`.
fn wheel_at(w: usize) -> WheelLoad {
    let t = w as f64 * WINDOW_S;
    WheelLoad {
        wheel: WheelId::default(),
        x_m: 0.75,
        y_m: -2.5 + 10.0 * t,
        force_n: 2e4 + 6e4 * ricker(t, 30.0, 0.03, 0),
        footprint_x_m: 0.3,
        footprint_y_m: 0.2,
    }
}

/// Receivers along the road and beside it, in every block, on and next
/// to the slab faces and inside the absorbing layers along y.
fn receivers(ys: &[f64]) -> Vec<ReceiverSpec> {
    let mut out = vec![];
    for (n, &y) in ys.iter().enumerate() {
        for &(x, d) in &[(0.0, 0.0), (1.5, 0.0), (3.5, 0.0), (1.0, 1.5), (2.0, 4.5)] {
            out.push(ReceiverSpec {
                name: format!("r{n}-x{x}-d{d}"),
                x_m: x,
                y_m: y,
                depth_m: d,
            });
        }
    }
    out
}

/// What a run leaves: every receiver's trace and the surface peaks.
struct Run {
    traces: Vec<crate::Trace>,
    peaks: Vec<f64>,
}

fn build(spec: &SoilSpec, recs: &[ReceiverSpec]) -> Simulation {
    Simulation::build(spec, recs, WINDOW_S, Parallelism::Sequential).unwrap()
}

/// Rank `rank`'s slab of `d`, its arrays holding only its own y planes
/// and its halo.
fn build_slab(
    spec: &SoilSpec,
    recs: &[ReceiverSpec],
    d: &Decomposition,
    rank: usize,
) -> Simulation {
    let stores = d.stored(rank);
    Simulation::build_stored(spec, recs, WINDOW_S, Parallelism::Sequential, &stores).unwrap()
}

/// `windows` coupling windows of the wheel on `sim`.
fn advance(sim: &mut Simulation, windows: usize) {
    let n = sim.substeps_per_window();
    for w in 0..windows {
        sim.advance_window(&[wheel_at(w)], &[wheel_at(w + 1)], n)
            .unwrap();
    }
}

fn whole(spec: &SoilSpec, recs: &[ReceiverSpec], windows: usize) -> Run {
    let mut sim = build(spec, recs);
    advance(&mut sim, windows);
    Run {
        traces: sim.traces().to_vec(),
        peaks: peaks(&sim),
    }
}

/// The surface peaks of speed and of |vz|, one after the other.
fn peaks(sim: &Simulation) -> Vec<f64> {
    let p = sim.surface_peak_velocity();
    p.peak_speed_m_s.into_iter().chain(p.peak_vz_m_s).collect()
}

/// Each of the slabs of `d` built from `spec` and `recs` in a thread of its
/// own, linked by [`Loopback`], and `f` run on it; the results in rank order.
fn on_ranks<T: Send>(
    spec: &SoilSpec,
    recs: &[ReceiverSpec],
    d: &Decomposition,
    f: impl Fn(&mut Simulation) -> T + Sync,
) -> Vec<T> {
    std::thread::scope(|sc| {
        let handles: Vec<_> = Loopback::ranks(d.ranks)
            .into_iter()
            .enumerate()
            .map(|(rank, link)| {
                let f = &f;
                sc.spawn(move || {
                    let mut sim = build_slab(spec, recs, d, rank);
                    sim.join_slabs(d, rank, Arc::new(link)).unwrap();
                    f(&mut sim)
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    })
}

/// The same run on `ranks` slabs, each in a thread; each receiver's trace
/// from the rank that records it, each surface node's peak from the rank
/// that owns its plane.
fn split(spec: &SoilSpec, recs: &[ReceiverSpec], windows: usize, ranks: usize) -> Run {
    let probe = build(spec, recs);
    let d = decompose(probe.plan(), ranks).unwrap();
    let owner: Vec<usize> = (0..recs.len())
        .map(|r| probe.receiver_rank(&d, r))
        .collect();
    drop(probe);
    let runs: Vec<Run> = on_ranks(spec, recs, &d, |sim| {
        advance(sim, windows);
        Run {
            traces: sim.traces().to_vec(),
            peaks: peaks(sim),
        }
    });
    let traces = owner
        .iter()
        .enumerate()
        .map(|(r, &k)| runs[k].traces[r].clone())
        .collect();
    let peaks = peaks_by_plane(&d, &runs, spec);
    Run { traces, peaks }
}

/// The surface peaks (rows y, columns x of the physical surface) taken
/// row by row from the rank owning the row's plane of the top block.
fn peaks_by_plane(d: &Decomposition, runs: &[Run], spec: &SoilSpec) -> Vec<f64> {
    let sim = build(spec, &[]);
    let f = sim.surface_peak_velocity();
    let (nx, ys) = (f.x_m.len(), f.y_m.len());
    let y0 = crate::decomp::YGrid::from_plan(sim.plan()).y0_m;
    let h = sim.plan().h_m;
    let mut out = vec![0.0; 2 * nx * ys];
    for (r, y) in f.y_m.iter().chain(&f.y_m).enumerate() {
        let j = ((y - y0) / h).round() as usize;
        let k = d
            .slabs
            .iter()
            .position(|s| (s.nodes[0].0..s.nodes[0].1).contains(&j))
            .unwrap();
        out[r * nx..][..nx].copy_from_slice(&runs[k].peaks[r * nx..][..nx]);
    }
    out
}

/// The whole grid and the split one, compared bit for bit.
fn assert_split_equals_whole(spec: &SoilSpec, ys: &[f64], windows: usize, ranks: &[usize]) {
    let recs = receivers(ys);
    let one = whole(spec, &recs, windows);
    let moved = one
        .traces
        .iter()
        .map(|t| t.vz.iter().fold(0.0f64, |a, v| a.max(v.abs())))
        .fold(f64::INFINITY, f64::min);
    for &n in ranks {
        let d = decompose(build(spec, &[]).plan(), n).unwrap();
        println!(
            "{n} ranks: slabs at y = {:?} m",
            d.slabs.iter().map(|s| s.y_min_m).collect::<Vec<_>>()
        );
        let many = split(spec, &recs, windows, n);
        for (a, b) in one.traces.iter().zip(&many.traces) {
            assert_eq!(a.time_s.len(), b.time_s.len(), "{}", a.name);
            for (c, (u, v)) in [(&a.vx, &b.vx), (&a.vy, &b.vy), (&a.vz, &b.vz)]
                .into_iter()
                .enumerate()
            {
                let first = u
                    .iter()
                    .zip(v)
                    .position(|(p, q)| p.to_bits() != q.to_bits());
                assert!(
                    first.is_none(),
                    "{n} ranks, receiver {} component {c}: differs from sample {first:?} on \
                     ({} against {})",
                    a.name,
                    u[first.unwrap()],
                    v[first.unwrap()]
                );
            }
        }
        let bad = one
            .peaks
            .iter()
            .zip(&many.peaks)
            .filter(|(p, q)| p.to_bits() != q.to_bits())
            .count();
        assert_eq!(bad, 0, "{n} ranks: surface peaks differ at {bad} nodes");
    }
    // the wave reached every receiver: equal zeros would prove nothing
    assert!(moved > 0.0, "a receiver saw no motion");
}

/// The validation ground's layers and pavement strip on the default grid
/// (the automatic blocks, the pavement region and the deeper blocks at
/// their own steps, coarse-grained constant Q, the CPML on every side):
/// 2 and 3 ranks against one, with receivers on both sides of every face.
#[test]
fn slabs_step_as_the_whole_grid() {
    let mut s = validation_ground(4.0, 3.0, 9.0);
    s.grid.time_stepping = Some(TimeStepping::Local);
    let p = crate::plan(&s, &[], WINDOW_S).unwrap();
    assert!(
        p.lts.is_some() && p.blocks.len() >= 2 && p.lower_substeps > 1,
        "{p:#?}"
    );
    // the y range is 6 m between absorbing layers 3 m thick: 2 ranks meet
    // at y = 0, 3 ranks at -2 and 2 m, 5 ranks at -3.5 and 4 m (inside the
    // layers), -1 and 1.5 m; the wheel crosses -2, -1 and 0 m
    let ys = [-2.9, -2.5, -2.0, -1.2, -0.3, 0.0, 0.4, 1.1, 2.0, 2.9];
    assert_split_equals_whole(&s, &ys, 260, &[2, 3, 5]);
}

/// A slab thinner than the halo in some part is refused with the part and
/// its plane count (`decomp` never plans one: this one is moved by hand).
#[test]
fn a_slab_thinner_than_the_halo_is_refused() {
    let s = validation_ground(4.0, 3.0, 9.0);
    let mut sim = build(&s, &[]);
    let mut d = decompose(sim.plan(), 2).unwrap();
    // the top block, above the interface: 4 planes
    let depth = d.parts[0].halo_planes;
    assert_eq!(depth, 4);
    let cut = d.slabs[0].nodes[0].0 + depth - 1;
    d.slabs[0].nodes[0].1 = cut;
    d.slabs[1].nodes[0].0 = cut;
    let link: Arc<dyn Halo> = Arc::new(Loopback::ranks(2).remove(0));
    let e = sim.join_slabs(&d, 0, link).unwrap_err();
    assert_eq!(
        e,
        SlabError::TooThin {
            rank: 0,
            part: d.parts[0].name.clone(),
            planes: depth - 1,
            depth
        }
    );
    assert!(e.to_string().contains("at least 4 are needed"), "{e}");
}

/// The grounds the split is checked on, one for each way a step is taken:
/// the default grid (the automatic blocks, the deeper one at its own step,
/// the pavement region at its own), the same at one step for all, a soft
/// ground whose deeper block takes the top block's step beside the
/// pavement region, without a pavement (the deeper block at its own step,
/// no region), the uniform grid with the region, and two deeper blocks of
/// factor 2 at their own step (an interface between deeper blocks).
fn grounds() -> Vec<(&'static str, SoilSpec)> {
    let default = || {
        let mut s = validation_ground(4.0, 3.0, 9.0);
        s.grid.time_stepping = Some(TimeStepping::Local);
        s
    };
    let mut global = default();
    global.grid.time_stepping = Some(TimeStepping::Global);
    let mut bare = default();
    bare.pavement = None;
    let mut uniform = default();
    uniform.grid.kind = GridKind::Uniform;
    // loam over a stiff layer from 5 m, in which the 1 m block lies
    let mut two = validation_ground(4.0, 3.0, 12.0);
    two.grid.time_stepping = Some(TimeStepping::Local);
    two.layers = vec![
        layer_e(5.0, 223.0, 0.33, 1900.0),
        layer_e(1.0, 1288.0, 0.47, 2000.0),
    ];
    two.grid.kind = GridKind::Blocks;
    two.grid.blocks = vec![
        BlockSpec {
            top_m: 2.0,
            factor: 2,
        },
        BlockSpec {
            top_m: 6.0,
            factor: 2,
        },
    ];
    two.pml_cells = 16;
    // loam alone under the pavement: the deeper block takes the top
    // block's step, the pavement region its own
    let mut soft = default();
    soft.layers = vec![layer_e(12.0, 223.0, 0.33, 1900.0)];
    let out = vec![
        ("default", default()),
        ("global", global),
        ("soft", soft),
        ("bare", bare),
        ("uniform", uniform),
        ("two deeper blocks", two),
    ];
    // (blocks, a pavement region, the deeper blocks' steps per top step)
    let want = [
        (2, true, 3),
        (2, false, 1),
        (2, true, 1),
        (2, false, 3),
        (1, true, 1),
        (3, true, 3),
    ];
    for ((name, s), w) in out.iter().zip(want) {
        let p = crate::plan(s, &[], WINDOW_S).unwrap();
        let got = (p.blocks.len(), p.lts.is_some(), p.lower_substeps);
        assert_eq!(got, w, "{name}: {p:#?}");
    }
    out
}

/// The default grid on the most ranks it allows: slabs of 3 coarse
/// columns, the halos as deep as a slab's thinnest part allows.
#[test]
fn the_thinnest_slabs_step_as_the_whole_grid() {
    let (_, s) = grounds().remove(0);
    let max = crate::decomp::max_ranks(&crate::decomp::YGrid::from_plan(
        &crate::plan(&s, &[], WINDOW_S).unwrap(),
    ));
    assert!(max >= 6, "{max}");
    let ys = [-2.9, -2.0, -1.2, 0.0, 1.1, 2.0, 2.9];
    assert_split_equals_whole(&s, &ys, 120, &[max]);
}

/// Each rank's halo messages and bytes per top step are those
/// `decomp` plans (which `roadvib check --ranks` prints), part by part,
/// on every ground of [`grounds`].
#[test]
fn the_exchanges_are_those_the_decomposition_counts() {
    for (name, s) in grounds() {
        let ranks = 3;
        let probe = build(&s, &[]);
        let d = decompose(probe.plan(), ranks).unwrap();
        drop(probe);
        let runs = on_ranks(&s, &[], &d, |sim| {
            advance(sim, 2);
            (sim.steps(), sim.halo_tally().unwrap())
        });
        for (r, (steps, t)) in runs.iter().enumerate() {
            let sl = &d.slabs[r];
            assert!(*steps > 0);
            for (k, part) in d.parts.iter().enumerate() {
                let per = |x: u64| x as f64 / *steps as f64;
                let (m, v) = (per(t.messages[k]), per(t.values[k]));
                let want_m = (sl.faces * part.messages_per_face()) as f64;
                let want_v = (sl.faces * part.values_per_face()) as f64;
                assert_eq!(
                    (m, v),
                    (want_m, want_v),
                    "{name}, rank {r}, {}: messages and values per step",
                    part.name
                );
            }
            let bytes: u64 = t.values.iter().sum::<u64>() * 4;
            assert_eq!(
                bytes as f64 / *steps as f64,
                sl.halo_bytes_per_step as f64,
                "{name}, rank {r}"
            );
        }
    }
}

/// A [`Loopback`] link that counts the exchanges and those the slab
/// worked through while they were in flight (a call of
/// [`Transfer::progress`] between post and finish).
struct Watched {
    link: Loopback,
    exchanges: AtomicU64,
    overlapped: AtomicU64,
}

/// One exchange of a [`Watched`] link in flight.
struct Watch<'a> {
    transfer: Box<dyn Transfer + 'a>,
    progress: u64,
    owner: &'a Watched,
}

impl Transfer for Watch<'_> {
    fn progress(&mut self) {
        self.progress += 1;
        self.transfer.progress();
    }

    fn finish(self: Box<Self>) -> Received {
        if self.progress > 0 {
            self.owner.overlapped.fetch_add(1, Ordering::Relaxed);
        }
        self.transfer.finish()
    }
}

impl Halo for Watched {
    fn post(&self, to_low: Message, to_high: Message) -> Box<dyn Transfer + '_> {
        self.exchanges.fetch_add(1, Ordering::Relaxed);
        Box::new(Watch {
            transfer: self.link.post(to_low, to_high),
            progress: 0,
            owner: self,
        })
    }

    fn sum(&self, tag: u64, x: f64) -> f64 {
        self.link.sum(tag, x)
    }
}

/// The velocity and stress updates of every block run while their halos
/// travel: on the validation ground in 3 slabs, the middle rank (two
/// faces) works through two exchanges of each block's substeps, and the
/// other exchanges (boundaries, interface fills, receivers) are waited
/// for at once. Each of the top block's steps has the pavement region's
/// substeps and the deeper blocks' own, whose counts the plan gives.
#[test]
fn the_updates_run_while_the_halos_travel() {
    let (_, s) = grounds().remove(0);
    let probe = build(&s, &[]);
    let d = decompose(probe.plan(), 3).unwrap();
    drop(probe);
    let counts: Vec<(u64, u64, u64, u64)> = std::thread::scope(|sc| {
        let handles: Vec<_> = Loopback::ranks(3)
            .into_iter()
            .enumerate()
            .map(|(rank, link)| {
                let (s, d) = (&s, &d);
                sc.spawn(move || {
                    let watched = Arc::new(Watched {
                        link,
                        exchanges: AtomicU64::new(0),
                        overlapped: AtomicU64::new(0),
                    });
                    let mut sim = build_slab(s, &[], d, rank);
                    sim.join_slabs(d, rank, watched.clone()).unwrap();
                    advance(&mut sim, 2);
                    let tally = sim.halo_tally().unwrap();
                    (
                        sim.steps(),
                        watched.exchanges.load(Ordering::Relaxed),
                        watched.overlapped.load(Ordering::Relaxed),
                        tally.exchanges,
                    )
                })
            })
            .collect();
        handles.into_iter().map(|h| h.join().unwrap()).collect()
    });
    let plan = crate::plan(&s, &[], WINDOW_S).unwrap();
    // substeps of each part per top step: the top block, the pavement
    // region's, each deeper block's
    let lower = (plan.blocks.len() - 1) * plan.lower_substeps;
    let per_top = (1 + plan.lts.as_ref().map_or(0, |l| l.substeps) + lower) as u64;
    assert!(
        plan.lts.is_some() && lower > 0,
        "the validation ground's grid"
    );
    for (rank, &(steps, exchanges, overlapped, tallied)) in counts.iter().enumerate() {
        assert!(steps > 0);
        assert!(
            overlapped < exchanges,
            "rank {rank}: {overlapped} of {exchanges}"
        );
        // sums are counted by the tally, not posted
        assert!(exchanges <= tallied, "rank {rank}");
        if rank == 1 {
            assert_eq!(overlapped, 2 * per_top * steps, "rank {rank}");
        }
    }
}

/// Each rank's arrays hold only its slab: on the validation ground in 3
/// slabs, a rank's 3D arrays take less than half the whole grid's, and
/// `split::memory_per_rank`, which `--soil-ranks` checks against the
/// machine, is at least what they take and at most 10 % more (it also
/// counts the material and surface arrays, a plane or less each, and the
/// pavement region over the top block's planes); the three together hold
/// the whole grid once and the halos.
#[test]
fn each_rank_holds_only_its_slab() {
    let (_, s) = grounds().remove(0);
    let whole = build(&s, &[]);
    let plan = whole.plan().clone();
    let all = whole.field_bytes() as f64;
    drop(whole);
    let d = decompose(&plan, 3).unwrap();
    let estimate = crate::split::memory_per_rank(&s, &[], WINDOW_S, 3).unwrap();
    let mut sum = 0.0;
    for (rank, &e) in estimate.iter().enumerate() {
        let held = build_slab(&s, &[], &d, rank).field_bytes() as f64;
        let e = e as f64;
        println!(
            "rank {rank}: {:.3} of the whole grid's 3D arrays, estimated {:.3}",
            held / all,
            e / all
        );
        assert!(held < 0.5 * all, "rank {rank}");
        assert!(
            held <= e && e <= 1.1 * held,
            "rank {rank}: {held} against {e}"
        );
        sum += held;
    }
    // the halos: at most 2 faces of 4 planes, and the padding, per rank
    let ny = plan.ny as f64;
    println!("together {:.3} of the whole grid's, {ny} planes", sum / all);
    assert!(
        sum > all && sum < all * (1.0 + 3.0 * 2.0 * 6.0 / ny),
        "{}",
        sum / all
    );
}

/// Every other ground of [`grounds`], split in 3 (the default one is
/// [`slabs_step_as_the_whole_grid`]).
#[test]
fn slabs_step_as_the_whole_grid_on_every_layout() {
    let ys = [-2.9, -2.0, -1.2, 0.0, 1.1, 2.0, 2.9];
    for (name, s) in grounds().into_iter().skip(1) {
        println!("{name}");
        assert_split_equals_whole(&s, &ys, 120, &[3]);
    }
}

/// Throughput of the split against threads (ignored; prints, asserts
/// nothing about time): the validation pass's ground and default grid
/// (x 26 m, y +-14 m, 15 m deep), `FDSLAB_STEPS` top steps (default 200)
/// of a wheel on the road, on one rank with 2 threads and on 2 ranks
/// (threads linked by [`Loopback`]) with one thread each, twice in turn.
/// Cell updates per second from the plan's updates per top step.
#[test]
#[ignore]
fn split_throughput_on_the_validation_ground() {
    let mut s = validation_ground(26.0, 14.0, 15.0);
    s.grid = crate::spec::GridSpec::default();
    let steps: usize = std::env::var("FDSLAB_STEPS")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(200);
    let plan = crate::plan(&s, &[], WINDOW_S).unwrap();
    let per_step = plan.cell_updates_per_step;
    let n = plan.substeps_per_window;
    let windows = steps.div_ceil(n);
    let step_all = |sim: &mut Simulation| {
        for w in 0..windows {
            sim.advance_window(&[wheel_at(w)], &[wheel_at(w + 1)], n)
                .unwrap();
        }
    };
    let threaded = || {
        let mut sim = Simulation::build(&s, &[], WINDOW_S, Parallelism::Rayon(2)).unwrap();
        let t = std::time::Instant::now();
        step_all(&mut sim);
        (sim.steps(), t.elapsed().as_secs_f64())
    };
    let split2 = || {
        let d = decompose(&plan, 2).unwrap();
        let out: Vec<(u64, f64)> = on_ranks(&s, &[], &d, |sim| {
            let t = std::time::Instant::now();
            step_all(sim);
            (sim.steps(), t.elapsed().as_secs_f64())
        });
        let wall = out.iter().map(|o| o.1).fold(0.0, f64::max);
        (out[0].0, wall)
    };
    println!(
        "{} cell updates per top step, {} steps per run",
        per_step,
        windows * n
    );
    for round in 0..2 {
        for (name, (k, t)) in [
            ("1 rank x 2 threads", threaded()),
            ("2 ranks x 1 thread", split2()),
        ] {
            println!(
                "round {round}: {name}: {k} steps in {t:.2} s, {:.1} Mcell-updates/s",
                per_step * k as f64 / t / 1e6
            );
        }
    }
}

/// The engine on 3 slabs ([`crate::split::SplitEngine`], rank 0 gathering)
/// against the whole grid through [`crate::SoilEngine`], as the
/// co-simulation drives it: the surface motion under wheels on and beside
/// the slab faces after every window (two-way coupling), every receiver's
/// trace, the surface peaks, and a second pass after a reset.
#[test]
fn the_split_engine_gives_the_whole_grids_outputs() {
    use crate::SoilEngine;
    use crate::split::SplitEngine;
    let (_, s) = grounds().remove(0);
    let recs = receivers(&[-2.9, -2.0, -1.2, 0.0, 2.0, 2.9]);
    let mut one = build(&s, &recs);
    let mut many = SplitEngine::build(&s, &recs, WINDOW_S, 3).unwrap();
    let faces: Vec<f64> = many
        .decomposition()
        .slabs
        .iter()
        .map(|sl| sl.y_min_m)
        .collect();
    println!("slabs from y = {faces:?} m");
    // points at, just before and just after each face, and a wheel's path
    let mut points = vec![];
    for &y in &faces[1..] {
        for dy in [-0.3, -0.1, 0.0, 0.1, 0.3] {
            points.push((0.75, y + dy));
        }
    }
    for pass in 0..2 {
        for w in 0..100 {
            let (a, b) = ([wheel_at(w)], [wheel_at(w + 1)]);
            SoilEngine::advance_window(&mut one, &a, &b).unwrap();
            many.advance_window(&a, &b).unwrap();
            let mut at = points.clone();
            at.push((b[0].x_m, b[0].y_m));
            assert_eq!(
                SoilEngine::surface_motion(&one, &at),
                many.surface_motion(&at),
                "pass {pass}, window {w}"
            );
        }
        for (a, b) in SoilEngine::traces(&one).iter().zip(many.traces()) {
            assert_eq!(a.name, b.name);
            assert!(
                a.time_s == b.time_s && a.vx == b.vx && a.vy == b.vy && a.vz == b.vz,
                "pass {pass}: {}",
                a.name
            );
            assert!(!a.vz.is_empty());
        }
        let (p, q) = (
            SoilEngine::surface_peaks(&one).unwrap(),
            many.surface_peaks().unwrap(),
        );
        assert!(
            p.peak_speed_m_s == q.peak_speed_m_s && p.peak_vz_m_s == q.peak_vz_m_s,
            "pass {pass}: surface peaks"
        );
        SoilEngine::reset(&mut one);
        many.reset();
        assert_eq!(many.time_s(), 0.0);
        assert!(many.traces().iter().all(|t| t.vz.is_empty()));
    }
}

/// Each rank is sent only the loads that reach its planes, and still
/// steps as the whole grid does: a fast wheel (30 m/s) crossing from rank
/// 0 into rank 1 and a slow one (10 m/s, 0.75 m further out) on rank 2 alone
/// (each at first 2 m from the other slabs, 1 m past their halos).
/// Rank 2 blends its wheel's sources at the knots the fast wheel's travel
/// sets (it is sent the window's largest travel), as the whole grid does.
#[test]
fn each_rank_is_sent_only_the_loads_that_reach_it() {
    use crate::SoilEngine;
    use crate::split::SplitEngine;
    let (_, s) = grounds().remove(0);
    let recs = receivers(&[-2.0, 0.0, 2.0]);
    let mut one = build(&s, &recs);
    let mut many = SplitEngine::build(&s, &recs, WINDOW_S, 3).unwrap();
    let faces: Vec<f64> = (many.decomposition().slabs.iter())
        .map(|sl| sl.y_min_m)
        .collect();
    println!("slabs from y = {faces:?} m");
    let wheels = |w: usize| {
        let t = w as f64 * WINDOW_S;
        let fast = WheelLoad {
            y_m: -4.0 + 30.0 * t,
            ..wheel_at(w)
        };
        let slow = WheelLoad {
            wheel: WheelId {
                vehicle: 1,
                wheel: 0,
            },
            x_m: 1.5,
            y_m: 4.0 - 10.0 * t,
            ..wheel_at(w)
        };
        [fast, slow]
    };
    let (a, b) = (wheels(0), wheels(1));
    let sent = |k: usize| many.reaching(k, &a, &b).0.len();
    assert_eq!((sent(0), sent(1), sent(2)), (1, 0, 1), "window 0");
    assert_eq!(many.reaching(2, &a, &b).0[0].wheel.vehicle, 1);
    let n = one.substeps_per_window();
    let knots = |t: f64| one.window_sources(&a[1..], &b[1..], n, t).knots();
    let (alone, all) = (
        knots(crate::max_travel_m(&a[1..], &b[1..])),
        knots(crate::max_travel_m(&a, &b)),
    );
    println!(
        "{n} substeps a window; the slow wheel's knots: {alone} alone, {all} with the fast one"
    );
    assert!(alone < all, "the slow wheel alone would set fewer knots");
    let mut crossed = false;
    for w in 0..100 {
        let (a, b) = (wheels(w), wheels(w + 1));
        crossed |= many.reaching(1, &a, &b).0.len() == 1;
        SoilEngine::advance_window(&mut one, &a, &b).unwrap();
        many.advance_window(&a, &b).unwrap();
        let at: Vec<(f64, f64)> = b.iter().map(|l| (l.x_m, l.y_m)).collect();
        assert_eq!(
            SoilEngine::surface_motion(&one, &at),
            many.surface_motion(&at),
            "window {w}"
        );
    }
    assert!(crossed, "the fast wheel reached rank 1");
    for (a, b) in SoilEngine::traces(&one).iter().zip(many.traces()) {
        assert!(
            a.time_s == b.time_s && a.vx == b.vx && a.vy == b.vy && a.vz == b.vz,
            "{}",
            a.name
        );
    }
}

/// A blow-up on one rank stops every rank at the same step (each check
/// sums the norm over all ranks), without a hang; rank 0 reports it as the
/// whole grid does here (the first non-finite value in the slabs' order),
/// and the ranks answer again after a reset.
#[test]
fn a_blow_up_on_one_rank_stops_them_all_and_says_where() {
    use crate::SoilEngine;
    use crate::split::SplitEngine;
    let (_, mut s) = grounds().remove(0);
    s.blowup_check_steps = 1;
    let mut many = SplitEngine::build(&s, &[], WINDOW_S, 3).unwrap();
    let bad = WheelLoad {
        y_m: many.decomposition().slabs[2].y_min_m + 1.0,
        force_n: f64::NAN,
        ..wheel_at(0)
    };
    let mut one = build(&s, &[]);
    let n = one.substeps_per_window();
    let want = one.advance_window(&[bad], &[bad], n).unwrap_err();
    let e = many.advance_window(&[bad], &[bad]).unwrap_err();
    let crate::EngineError::BlowUp(b) = e else {
        panic!("{e}")
    };
    println!("split: {b}\nwhole: {want}");
    assert_eq!(
        (b.step, b.field, b.x_m, b.y_m, b.depth_m),
        (want.step, want.field, want.x_m, want.y_m, want.depth_m)
    );
    assert!(b.value.is_nan());
    many.reset();
    many.advance_window(&[wheel_at(0)], &[wheel_at(1)]).unwrap();
    assert!(many.time_s() > 0.0);
}
