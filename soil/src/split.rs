//! The FD engine on N slabs along y, each stepped by a thread of this
//! process and linked to its neighbours by [`Loopback`], behind
//! [`SoilEngine`]: rank 0 (the caller's thread) takes each window's loads,
//! hands them to every rank, steps its own slab, and gathers the receivers
//! each rank records, the surface motion under the footprints each rank
//! owns, and the surface peaks. Every output is the whole grid's bit for
//! bit ([`crate::halo`]). The same orders over MPI are the engine of a
//! soil server on many processes.
//!
//! A rank that stops (its thread panicked) closes its links: its
//! neighbours' next exchange fails in turn, and rank 0 reports the lost
//! rank at the next order and refuses every order after it.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use thiserror::Error;

use crate::decomp::{DecompError, Decomposition, YGrid, decompose};
use crate::engine::{EngineError, SoilEngine};
use crate::halo::{Loopback, SlabError};
use crate::output::{FootprintMotion, SurfaceField, SurfacePeaks, Trace};
use crate::spec::{Engine, ReceiverSpec, SoilSpec};
use crate::{BlowUp, BuildError, Parallelism, Simulation, WheelLoad};

/// Why the split engine could not be built.
#[derive(Debug, Error)]
pub enum SplitError {
    /// The model could not be planned or built.
    #[error(transparent)]
    Build(#[from] BuildError),
    /// The grid cannot be split into these ranks.
    #[error(transparent)]
    Decomp(#[from] DecompError),
    /// A slab cannot join the split.
    #[error(transparent)]
    Slab(#[from] SlabError),
    /// A wheel's footprint reaches past the halo of the slab that owns
    /// its centre.
    #[error(
        "soil.footprint_y_m = {footprint_m} m reaches {reach} y planes from a wheel's centre; a \
         slab's halo holds {depth} (use a shorter footprint or one rank)"
    )]
    Footprint {
        /// The footprint along y (m).
        footprint_m: f64,
        /// Planes it reaches.
        reach: usize,
        /// The top block's halo depth (planes).
        depth: usize,
    },
    /// A rank's thread could not be started, or stopped before it was
    /// ready.
    #[error("soil rank {rank} could not be started or stopped while it was being built")]
    Lost {
        /// The rank.
        rank: usize,
    },
}

/// What rank 0 asks of the other ranks.
enum Order {
    Reset,
    Advance(Vec<WheelLoad>, Vec<WheelLoad>),
    Motion(Vec<(f64, f64)>),
    Peaks,
    SurfaceVz,
    ResetPeaks,
}

/// What a rank answers.
enum Reply {
    Ready(Result<(), SplitError>),
    Advanced(Result<Vec<(usize, Trace)>, BlowUp>),
    Motion(Vec<FootprintMotion>),
    Peaks(SurfacePeaks),
    SurfaceVz(SurfaceField),
    Done,
}

/// Rank 0's end of another rank.
struct Hand {
    orders: Option<Sender<Order>>,
    replies: Mutex<Receiver<Reply>>,
    thread: Option<JoinHandle<()>>,
}

/// The FD engine on slabs: rank 0's slab and the others' threads.
pub struct SplitEngine {
    /// Rank 0's slab (None only while dropping: it goes first, closing
    /// its links, so that no rank waits on it while being joined).
    lead: Option<Simulation>,
    hands: Vec<Hand>,
    /// The first rank found stopped; every order after it is refused.
    lost: Mutex<Option<usize>>,
    d: Decomposition,
    /// Rank recording each receiver.
    owner: Vec<usize>,
    /// Samples of each of rank 0's receivers already in `traces`.
    sent: Vec<usize>,
    traces: Vec<Trace>,
    /// y of the top block's node 0 and its spacing (m).
    y0_m: f64,
    h_m: f64,
}

/// The new samples of the receivers `mine` since `sent`.
fn new_samples(sim: &Simulation, mine: &[usize], sent: &mut [usize]) -> Vec<(usize, Trace)> {
    mine.iter()
        .map(|&r| {
            let t = &sim.traces()[r];
            let from = sent[r];
            sent[r] = t.time_s.len();
            let tail = Trace {
                name: t.name.clone(),
                x_m: t.x_m,
                y_m: t.y_m,
                depth_m: t.depth_m,
                time_s: t.time_s[from..].to_vec(),
                vx: t.vx[from..].to_vec(),
                vy: t.vy[from..].to_vec(),
                vz: t.vz[from..].to_vec(),
            };
            (r, tail)
        })
        .collect()
}

/// A rank's loop: its slab answers rank 0's orders until rank 0 hangs up.
fn serve(mut sim: Simulation, mine: Vec<usize>, orders: Receiver<Order>, replies: Sender<Reply>) {
    let mut sent = vec![0; sim.traces().len()];
    while let Ok(o) = orders.recv() {
        let r = match o {
            Order::Reset => {
                sim.reset();
                sent.fill(0);
                Reply::Done
            }
            Order::Advance(a, b) => {
                let n = sim.substeps_per_window();
                Reply::Advanced(
                    sim.advance_window(&a, &b, n)
                        .map(|()| new_samples(&sim, &mine, &mut sent)),
                )
            }
            Order::Motion(p) => Reply::Motion(sim.surface_motion(&p)),
            Order::Peaks => Reply::Peaks(sim.surface_peak_velocity()),
            Order::SurfaceVz => Reply::SurfaceVz(sim.surface_vz()),
            Order::ResetPeaks => {
                sim.reset_peaks();
                Reply::Done
            }
        };
        if replies.send(r).is_err() {
            break;
        }
    }
}

/// The split of `spec`'s FD grid into `ranks` slabs, checked without
/// building anything: the slabs exist, and the wheels' footprints fit the
/// halos.
pub fn check(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    ranks: usize,
) -> Result<Decomposition, SplitError> {
    let plan = crate::plan(spec, receivers, window_s)?;
    let d = decompose(&plan, ranks)?;
    if d.periodic && ranks > 1 {
        return Err(SplitError::Slab(SlabError::Periodic));
    }
    let depth = d.parts[0].halo_planes;
    // the footprint's nodes with a weight lie within half + 1 nodes of the
    // wheel, the owner's plane within half a node of it
    let half = 0.5 * spec.footprint_y_m / plan.h_m;
    let reach = (half + 1.5).floor() as usize;
    if ranks > 1 && reach > depth {
        return Err(SplitError::Footprint {
            footprint_m: spec.footprint_y_m,
            reach,
            depth,
        });
    }
    Ok(d)
}

impl SplitEngine {
    /// The FD model of `spec` on `ranks` slabs along y, each stepped by
    /// one thread (rank 0 by the caller's).
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        ranks: usize,
    ) -> Result<Self, SplitError> {
        let d = check(spec, receivers, window_s, ranks)?;
        let plan = crate::plan(spec, receivers, window_s)?;
        let mut links = Loopback::ranks(ranks).into_iter();
        let lead_link = links.next().expect("rank 0");
        let build = |link: Loopback, rank: usize| -> Result<Simulation, SplitError> {
            let mut sim = Simulation::build(spec, receivers, window_s, Parallelism::Sequential)?;
            sim.join_slabs(&d, rank, Arc::new(link))?;
            Ok(sim)
        };
        let lead = build(lead_link, 0)?;
        let owner: Vec<usize> = (0..receivers.len())
            .map(|r| lead.receiver_rank(&d, r))
            .collect();
        let mut hands = vec![];
        for (k, link) in links.enumerate() {
            let rank = k + 1;
            let (otx, orx) = channel();
            let (rtx, rrx) = channel();
            let (spec, receivers) = (spec.clone(), receivers.to_vec());
            let (d, mine) = (
                d.clone(),
                (0..owner.len()).filter(|&r| owner[r] == rank).collect(),
            );
            let thread = std::thread::Builder::new()
                .name(format!("soil rank {rank}"))
                .spawn(move || {
                    let built =
                        Simulation::build(&spec, &receivers, window_s, Parallelism::Sequential)
                            .map_err(SplitError::from)
                            .and_then(|mut s| {
                                s.join_slabs(&d, rank, Arc::new(link))?;
                                Ok(s)
                            });
                    match built {
                        Ok(sim) => {
                            if rtx.send(Reply::Ready(Ok(()))).is_ok() {
                                serve(sim, mine, orx, rtx);
                            }
                        }
                        Err(e) => {
                            let _ = rtx.send(Reply::Ready(Err(e)));
                        }
                    }
                })
                .map_err(|_| SplitError::Lost { rank })?;
            hands.push(Hand {
                orders: Some(otx),
                replies: Mutex::new(rrx),
                thread: Some(thread),
            });
        }
        for (k, h) in hands.iter().enumerate() {
            match h.replies.lock().expect("a rank's replies").recv() {
                Ok(Reply::Ready(r)) => r?,
                _ => return Err(SplitError::Lost { rank: k + 1 }),
            }
        }
        let traces = lead.traces().to_vec();
        let g = YGrid::from_plan(&plan);
        Ok(SplitEngine {
            sent: vec![0; traces.len()],
            lead: Some(lead),
            hands,
            lost: Mutex::new(None),
            d,
            owner,
            traces,
            y0_m: g.y0_m,
            h_m: g.h_m,
        })
    }

    /// The decomposition the ranks step.
    pub fn decomposition(&self) -> &Decomposition {
        &self.d
    }

    /// Rank 0's slab.
    fn lead(&self) -> &Simulation {
        self.lead.as_ref().expect("rank 0 until dropped")
    }

    fn lead_mut(&mut self) -> &mut Simulation {
        self.lead.as_mut().expect("rank 0 until dropped")
    }

    /// The error of a lost rank, once one is.
    fn refused(&self) -> Result<(), EngineError> {
        match *self.lost.lock().expect("the lost rank") {
            Some(rank) => Err(lost(rank)),
            None => Ok(()),
        }
    }

    /// Send `o(k)` to every other rank k and wait for each one's reply.
    fn ask(&self, o: impl Fn(usize) -> Order) -> Result<Vec<Reply>, EngineError> {
        self.refused()?;
        self.send_all(o);
        self.replies()
    }

    /// Send `o(k)` to every other rank k (a lost rank is noted).
    fn send_all(&self, o: impl Fn(usize) -> Order) {
        for (k, h) in self.hands.iter().enumerate() {
            let tx = h.orders.as_ref().expect("an open line");
            if tx.send(o(k + 1)).is_err() {
                self.lose(k + 1);
            }
        }
    }

    fn lose(&self, rank: usize) {
        self.lost.lock().expect("the lost rank").get_or_insert(rank);
    }

    /// Every rank's reply (each read, so that none is left for the next
    /// order); a lost rank fails it.
    fn replies(&self) -> Result<Vec<Reply>, EngineError> {
        let all: Vec<Option<Reply>> = self
            .hands
            .iter()
            .enumerate()
            .map(|(k, h)| {
                let r = h.replies.lock().expect("a rank's replies").recv().ok();
                if r.is_none() {
                    self.lose(k + 1);
                }
                r
            })
            .collect();
        self.refused()?;
        Ok(all.into_iter().flatten().collect())
    }

    /// The rank owning the top block's y plane nearest `y_m`.
    fn rank_of_y(&self, y_m: f64) -> usize {
        let j = ((y_m - self.y0_m) / self.h_m).round().max(0.0) as usize;
        self.d
            .slabs
            .iter()
            .position(|s| j < s.nodes[0].1)
            .unwrap_or(self.d.slabs.len() - 1)
    }

    fn append(&mut self, tails: Vec<(usize, Trace)>) {
        for (r, t) in tails {
            let d = &mut self.traces[r];
            d.time_s.extend(t.time_s);
            d.vx.extend(t.vx);
            d.vy.extend(t.vy);
            d.vz.extend(t.vz);
        }
    }
}

/// The blow-up to report, from each rank's (every rank fails the same
/// check: it sums the norm over all of them): the first non-finite value in
/// the slabs' order (the whole grid scans its planes from the low y end),
/// else the largest.
fn worst(blown: Vec<BlowUp>) -> Option<BlowUp> {
    blown
        .iter()
        .find(|b| !b.value.is_finite())
        .or_else(|| blown.iter().max_by(|a, b| a.value.total_cmp(&b.value)))
        .cloned()
}

fn lost(rank: usize) -> EngineError {
    EngineError::Rank {
        rank,
        what: "its thread stopped".into(),
    }
}

impl Drop for SplitEngine {
    fn drop(&mut self) {
        // rank 0's links close first: a rank still waiting on it wakes
        self.lead.take();
        for h in &mut self.hands {
            // hanging up ends the rank's loop
            h.orders.take();
        }
        for h in &mut self.hands {
            if let Some(t) = h.thread.take() {
                let _ = t.join();
            }
        }
    }
}

impl SoilEngine for SplitEngine {
    fn kind(&self) -> Engine {
        Engine::Fd
    }

    fn reset(&mut self) {
        // a lost rank is refused at the next order
        let _ = self.ask(|_| Order::Reset);
        self.lead_mut().reset();
        self.sent.fill(0);
        for t in &mut self.traces {
            t.time_s.clear();
            t.vx.clear();
            t.vy.clear();
            t.vz.clear();
        }
    }

    fn time_s(&self) -> f64 {
        self.lead().time_s()
    }

    fn substeps_per_window(&self) -> usize {
        self.lead().substeps_per_window()
    }

    fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> Result<(), EngineError> {
        self.refused()?;
        self.send_all(|_| Order::Advance(start.to_vec(), end.to_vec()));
        let n = self.lead().substeps_per_window();
        let mine = self.lead_mut().advance_window(start, end, n);
        let replies = self.replies()?;
        let mut blown: Vec<BlowUp> = mine.err().into_iter().collect();
        let mut tails = vec![];
        for r in replies {
            match r {
                Reply::Advanced(Ok(t)) => tails.push(t),
                Reply::Advanced(Err(b)) => blown.push(b),
                _ => unreachable!("a rank answers an advance with its samples"),
            }
        }
        if let Some(b) = worst(blown) {
            return Err(EngineError::BlowUp(b));
        }
        let own: Vec<usize> = (0..self.owner.len())
            .filter(|&r| self.owner[r] == 0)
            .collect();
        let lead = self.lead.as_ref().expect("rank 0 until dropped");
        let lead_tails = new_samples(lead, &own, &mut self.sent);
        self.append(lead_tails);
        for t in tails {
            self.append(t);
        }
        Ok(())
    }

    fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        let owner: Vec<usize> = points.iter().map(|p| self.rank_of_y(p.1)).collect();
        let of = |k: usize| -> Vec<(f64, f64)> {
            points
                .iter()
                .zip(&owner)
                .filter(|(_, o)| **o == k)
                .map(|(p, _)| *p)
                .collect()
        };
        let mut answers: Vec<std::vec::IntoIter<FootprintMotion>> =
            vec![self.lead().surface_motion(&of(0)).into_iter()];
        match self.ask(|k| Order::Motion(of(k))) {
            Ok(rs) => answers.extend(rs.into_iter().map(|r| match r {
                Reply::Motion(m) => m.into_iter(),
                _ => unreachable!("a rank answers with the motion"),
            })),
            // a lost rank fails the next window and every order after it
            Err(_) => {
                let rest = FootprintMotion {
                    uz_m: 0.0,
                    vz_m_s: 0.0,
                };
                return vec![rest; points.len()];
            }
        }
        owner
            .iter()
            .map(|&k| answers[k].next().expect("one answer per point"))
            .collect()
    }

    fn traces(&self) -> &[Trace] {
        &self.traces
    }

    fn finish_traces(&mut self) -> Result<&[Trace], EngineError> {
        // no pass's files from a split that lost a rank
        self.refused()?;
        Ok(&self.traces)
    }

    fn surface_peaks(&self) -> Option<SurfacePeaks> {
        let mut all = vec![self.lead().surface_peak_velocity()];
        all.extend(
            self.ask(|_| Order::Peaks)
                .ok()?
                .into_iter()
                .map(|r| match r {
                    Reply::Peaks(p) => p,
                    _ => unreachable!("a rank answers with its peaks"),
                }),
        );
        let mut out = all[0].clone();
        let nx = out.x_m.len();
        for (row, &y) in all[0].y_m.iter().enumerate() {
            let k = self.rank_of_y(y);
            let (a, b) = (row * nx, (row + 1) * nx);
            out.peak_speed_m_s[a..b].copy_from_slice(&all[k].peak_speed_m_s[a..b]);
            out.peak_vz_m_s[a..b].copy_from_slice(&all[k].peak_vz_m_s[a..b]);
        }
        Some(out)
    }

    fn reset_peaks(&mut self) {
        let _ = self.ask(|_| Order::ResetPeaks);
        self.lead_mut().reset_peaks();
    }

    fn plan(&self) -> Option<&crate::Plan> {
        Some(self.lead().plan())
    }

    fn surface_vz(&self) -> Option<SurfaceField> {
        let mut all = vec![self.lead().surface_vz()];
        all.extend(
            self.ask(|_| Order::SurfaceVz)
                .ok()?
                .into_iter()
                .map(|r| match r {
                    Reply::SurfaceVz(f) => f,
                    _ => unreachable!("a rank answers with its surface"),
                }),
        );
        let mut out = all[0].clone();
        let nx = out.x_m.len();
        for (row, &y) in all[0].y_m.iter().enumerate() {
            let k = self.rank_of_y(y);
            let (a, b) = (row * nx, (row + 1) * nx);
            out.vz_m_s[a..b].copy_from_slice(&all[k].vz_m_s[a..b]);
        }
        Some(out)
    }
}
