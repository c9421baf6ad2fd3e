//! The FD engine on N slabs along y behind [`SoilEngine`]: rank 0 takes
//! each window's loads, hands each rank those that reach its slab (and
//! the window's largest travel, which sets the knots of every slab's load
//! interpolation), steps its own slab, and gathers the receivers each rank
//! records, the surface motion under the footprints each rank owns, the
//! surface peaks and the snapshots. Every output is the whole grid's bit
//! for bit ([`crate::halo`]).
//!
//! The other ranks are reached through a [`Crew`]: threads of this process
//! linked by [`crate::halo::Loopback`] ([`Threads`], [`SplitEngine::build`]),
//! or the processes of an MPI job, whose transport lives outside this crate
//! ([`SplitEngine::with_crew`] and, on every other rank, [`slab`] and
//! [`follow`]).
//!
//! A rank thread that stops closes its links: its neighbours' next
//! exchange fails in turn, and rank 0 reports the lost rank at the next
//! order and refuses every order after it. (An MPI job ends as a whole
//! instead: its transport aborts it.)

mod orders;
mod threads;

pub use orders::{Crew, Order, Reply, follow};
pub use threads::Threads;

use std::sync::{Arc, Mutex};

use thiserror::Error;

use crate::decomp::{DecompError, Decomposition, YGrid, decompose};
use crate::engine::{EngineError, SoilEngine};
use crate::halo::{Halo, Loopback, SlabError};
use crate::load::node_span;
use crate::output::{FootprintMotion, SurfaceField, SurfacePeaks, Trace};
use crate::spec::{Engine, ReceiverSpec, SoilSpec};
use crate::{BlowUp, BuildError, Parallelism, Plan, Simulation, WheelLoad, max_travel_m};
use orders::new_samples;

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
    /// A rank could not be started, or stopped before it was ready.
    #[error("soil rank {rank} could not be started or stopped while it was being built")]
    Lost {
        /// The rank.
        rank: usize,
    },
    /// A rank could not build its slab.
    #[error("soil rank {rank}: {message}")]
    Rank {
        /// The rank.
        rank: usize,
        /// Its error.
        message: String,
    },
    /// The crew's rank count is not the one the split was asked for.
    #[error("the split asks for {want} ranks, the crew has {got}")]
    Crew {
        /// Ranks of the split.
        want: usize,
        /// Ranks of the crew.
        got: usize,
    },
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
    checked(spec, receivers, window_s, ranks).map(|(d, _)| d)
}

/// The bytes each rank's arrays take (rank order) when `spec`'s grid is
/// split into `ranks` slabs: the memory of each rank's slab, its arrays
/// holding its own y planes and its halo ([`Plan::memory_bytes`] of its
/// part of the grid).
pub fn memory_per_rank(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    ranks: usize,
) -> Result<Vec<usize>, SplitError> {
    let (d, _) = checked(spec, receivers, window_s, ranks)?;
    (0..ranks)
        .map(|r| {
            let p = crate::plan_stored(spec, receivers, window_s, &d.stored(r))?;
            Ok(p.memory_bytes)
        })
        .collect()
}

/// [`check`], and the grid's plan.
fn checked(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    ranks: usize,
) -> Result<(Decomposition, Plan), SplitError> {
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
    Ok((d, plan))
}

/// Rank `rank`'s slab of `spec`'s grid split into `ranks` (given as
/// `(ranks, rank)`), linked to its neighbours by `link` and stepped with
/// `parallelism`, and the receivers it records (indices into
/// `receivers`).
pub fn slab(
    spec: &SoilSpec,
    receivers: &[ReceiverSpec],
    window_s: f64,
    (ranks, rank): (usize, usize),
    link: Arc<dyn Halo>,
    parallelism: Parallelism,
) -> Result<(Simulation, Vec<usize>), SplitError> {
    let (d, _) = checked(spec, receivers, window_s, ranks)?;
    let mut sim =
        Simulation::build_stored(spec, receivers, window_s, parallelism, &d.stored(rank))?;
    sim.join_slabs(&d, rank, link)?;
    let mine = (0..receivers.len())
        .filter(|&r| sim.receiver_rank(&d, r) == rank)
        .collect();
    Ok((sim, mine))
}

/// The FD engine on slabs: rank 0's slab and its crew.
pub struct SplitEngine {
    /// Rank 0's slab (None only while dropping: it goes first, closing
    /// its links, so that no rank waits on it while being hung up).
    lead: Option<Simulation>,
    crew: Box<dyn Crew>,
    /// The first rank found stopped; every order after it is refused.
    lost: Mutex<Option<usize>>,
    d: Decomposition,
    /// Rank recording each receiver.
    owner: Vec<usize>,
    /// Samples of each of rank 0's receivers already in `traces`.
    sent: Vec<usize>,
    traces: Vec<Trace>,
    /// The whole grid's plan (rank 0's slab's own gives its memory only).
    plan: Plan,
    /// y of the top block's node 0 and its spacing (m).
    y0_m: f64,
    h_m: f64,
    /// The top block's y planes [first, end) each rank's arrays hold.
    planes: Vec<(usize, usize)>,
}

impl SplitEngine {
    /// The FD model of `spec` on `ranks` slabs along y, each stepped by
    /// one thread of this process (rank 0 by the caller's).
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        ranks: usize,
    ) -> Result<Self, SplitError> {
        // refused before any thread starts
        checked(spec, receivers, window_s, ranks)?;
        let mut links = Loopback::ranks(ranks).into_iter();
        let lead_link = links.next().expect("rank 0");
        let crew = Threads::spawn(spec, receivers, window_s, links.collect())?;
        Self::with_crew(
            spec,
            receivers,
            window_s,
            Arc::new(lead_link),
            Box::new(crew),
            Parallelism::Sequential,
        )
    }

    /// Rank 0 of `spec`'s grid split into `crew.ranks()` slabs: its own
    /// slab, linked by `link` and stepped with `parallelism`, and the other
    /// ranks behind `crew`, each of which builds its own ([`slab`]),
    /// answers [`Reply::Ready`] and then [`follow`]s.
    pub fn with_crew(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        link: Arc<dyn Halo>,
        crew: Box<dyn Crew>,
        parallelism: Parallelism,
    ) -> Result<Self, SplitError> {
        let ranks = crew.ranks();
        let own = (|| {
            let (d, plan) = checked(spec, receivers, window_s, ranks)?;
            if d.ranks != ranks {
                return Err(SplitError::Crew {
                    want: d.ranks,
                    got: ranks,
                });
            }
            let mut lead =
                Simulation::build_stored(spec, receivers, window_s, parallelism, &d.stored(0))?;
            lead.join_slabs(&d, 0, link)?;
            Ok((d, plan, lead))
        })();
        // every rank's answer is read, even when rank 0 has failed, so that
        // none is left unread at the hang-up
        let ready: Vec<Option<Reply>> = (1..ranks).map(|k| crew.recv(k)).collect();
        let (d, plan, lead) = own?;
        for (k, r) in ready.into_iter().enumerate() {
            match r {
                Some(Reply::Ready(Ok(()))) => {}
                Some(Reply::Ready(Err(message))) => {
                    return Err(SplitError::Rank {
                        rank: k + 1,
                        message,
                    });
                }
                _ => return Err(SplitError::Lost { rank: k + 1 }),
            }
        }
        let owner: Vec<usize> = (0..receivers.len())
            .map(|r| lead.receiver_rank(&d, r))
            .collect();
        let traces = lead.traces().to_vec();
        let g = YGrid::from_plan(&plan);
        let planes = (0..ranks)
            .map(|k| d.stored(k)[0].unwrap_or((0, d.parts[0].ny)))
            .collect();
        Ok(SplitEngine {
            sent: vec![0; traces.len()],
            lead: Some(lead),
            crew,
            lost: Mutex::new(None),
            d,
            owner,
            traces,
            plan,
            y0_m: g.y0_m,
            h_m: g.h_m,
            planes,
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
            Some(rank) => Err(EngineError::Rank {
                rank,
                what: self.crew.lost().into(),
            }),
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
        for k in 1..self.crew.ranks() {
            if !self.crew.send(k, &o(k)) {
                self.lose(k);
            }
        }
    }

    fn lose(&self, rank: usize) {
        self.lost.lock().expect("the lost rank").get_or_insert(rank);
    }

    /// Every rank's reply (each read, so that none is left for the next
    /// order); a lost rank fails it.
    fn replies(&self) -> Result<Vec<Reply>, EngineError> {
        let all: Vec<Option<Reply>> = (1..self.crew.ranks())
            .map(|k| {
                let r = self.crew.recv(k);
                if r.is_none() {
                    self.lose(k);
                }
                r
            })
            .collect();
        self.refused()?;
        Ok(all.into_iter().flatten().collect())
    }

    /// The loads of a window (`start`, `end`: index by index the same
    /// wheels) whose nodes may lie on a y plane that rank `rank`'s arrays
    /// hold, at some time in the window: those its slab's sources take.
    /// The rest would each give it no source at all.
    pub(crate) fn reaching(
        &self,
        rank: usize,
        start: &[WheelLoad],
        end: &[WheelLoad],
    ) -> (Vec<WheelLoad>, Vec<WheelLoad>) {
        let (first, last) = self.planes[rank];
        start
            .iter()
            .zip(end)
            .filter(|(a, b)| {
                // a wheel's path runs from a to b: the nodes weights_1d
                // considers at its two ends, and those between, one node
                // more each way against rounding
                let w = a.footprint_y_m.max(b.footprint_y_m);
                let span = |l: &WheelLoad| node_span(l.y_m, w, self.y0_m, 0.0, self.h_m);
                let ((lo_a, hi_a), (lo_b, hi_b)) = (span(a), span(b));
                let (lo, hi) = (lo_a.min(lo_b) - 1, hi_a.max(hi_b) + 1);
                hi >= first as i64 && lo < last as i64
            })
            .map(|(a, b)| (*a, *b))
            .unzip()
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

    /// Every surface row (at `y_m`, `nx` values each, row-major) of `out`
    /// from the rank owning it: `field(&all[k])` are rank k's values.
    fn gather_rows<T>(
        &self,
        all: &[T],
        y_m: &[f64],
        nx: usize,
        out: &mut [f64],
        field: impl Fn(&T) -> &[f64],
    ) {
        for (row, &y) in y_m.iter().enumerate() {
            let k = self.rank_of_y(y);
            let (a, b) = (row * nx, (row + 1) * nx);
            out[a..b].copy_from_slice(&field(&all[k])[a..b]);
        }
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

impl Drop for SplitEngine {
    fn drop(&mut self) {
        // rank 0's links close first: a rank still waiting on it wakes
        self.lead.take();
        self.crew.hang_up();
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
        let travel_m = max_travel_m(start, end);
        self.send_all(|k| {
            let (start, end) = self.reaching(k, start, end);
            Order::Advance {
                start,
                end,
                travel_m,
            }
        });
        let n = self.lead().substeps_per_window();
        let mine = self.lead_mut().advance_window_of(start, end, n, travel_m);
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
        let (nx, y) = (out.x_m.len(), &all[0].y_m);
        self.gather_rows(&all, y, nx, &mut out.peak_speed_m_s, |p| &p.peak_speed_m_s);
        self.gather_rows(&all, y, nx, &mut out.peak_vz_m_s, |p| &p.peak_vz_m_s);
        Some(out)
    }

    fn reset_peaks(&mut self) {
        let _ = self.ask(|_| Order::ResetPeaks);
        self.lead_mut().reset_peaks();
    }

    fn plan(&self) -> Option<&crate::Plan> {
        Some(&self.plan)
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
        let (nx, y) = (out.x_m.len(), &all[0].y_m);
        self.gather_rows(&all, y, nx, &mut out.vz_m_s, |f| &f.vz_m_s);
        Some(out)
    }
}
