//! What rank 0 of a split grid asks of the other ranks, what they answer,
//! and the line that carries both ([`Crew`]): the orders are plain data
//! (serde), so a crew of threads passes them as they are and a crew of
//! processes encodes them.

use serde::{Deserialize, Serialize};

use crate::output::{FootprintMotion, SurfaceField, SurfacePeaks, Trace};
use crate::{BlowUp, Simulation, WheelLoad};

/// What rank 0 asks of another rank.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Order {
    /// Back to rest at t = 0, every receiver emptied.
    Reset,
    /// Advance one coupling window under the loads at its start and end
    /// that reach the rank's planes (index by index the same wheels), the
    /// window's knots set by `travel_m`, the largest travel of all its
    /// wheels (m).
    Advance {
        /// The loads at the window's start.
        start: Vec<WheelLoad>,
        /// The same wheels' loads at its end.
        end: Vec<WheelLoad>,
        /// The largest travel of any wheel in the window (m).
        travel_m: f64,
    },
    /// The surface motion under these footprint centres (x, y in m), each
    /// owned by the rank asked.
    Motion(Vec<(f64, f64)>),
    /// The surface peaks since their reset.
    Peaks,
    /// The vertical surface velocity now.
    SurfaceVz,
    /// Restart the surface peaks.
    ResetPeaks,
}

/// What a rank answers.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub enum Reply {
    /// The slab is built and has joined the split, or why not.
    Ready(Result<(), String>),
    /// The window is done: the new samples of the receivers this rank
    /// records (receiver index, samples), or the blow-up every rank found.
    Advanced(Result<Vec<(usize, Trace)>, BlowUp>),
    /// The motion under each footprint asked for, in order.
    Motion(Vec<FootprintMotion>),
    /// This rank's surface peaks (its own rows are the whole grid's).
    Peaks(SurfacePeaks),
    /// This rank's surface velocity (its own rows are the whole grid's).
    SurfaceVz(SurfaceField),
    /// Done (a reset).
    Done,
}

/// Rank 0's line to the other ranks of a split grid: threads of this
/// process ([`super::Threads`]) or the processes of an MPI job.
pub trait Crew: Send + Sync {
    /// The ranks, rank 0 included.
    fn ranks(&self) -> usize;

    /// Send `order` to rank `rank` (1 ..= ranks - 1); false if the rank is
    /// gone.
    fn send(&self, rank: usize, order: &Order) -> bool;

    /// Rank `rank`'s next reply; None if the rank is gone.
    fn recv(&self, rank: usize) -> Option<Reply>;

    /// Tell every rank to stop (threads: and wait until each has; rank 0's
    /// slab is dropped before, so that no rank waits on its links).
    fn hang_up(&mut self);

    /// What a lost rank means here ("its thread stopped").
    fn lost(&self) -> &'static str;
}

/// The new samples of the receivers `mine` since `sent`.
pub(crate) fn new_samples(
    sim: &Simulation,
    mine: &[usize],
    sent: &mut [usize],
) -> Vec<(usize, Trace)> {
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

/// A rank's slab answering rank 0: each order from `next` (None once rank
/// 0 has hung up) is carried out and answered through `answer` (false
/// once rank 0 is gone). `mine` are the receivers this rank records.
pub fn follow(
    mut sim: Simulation,
    mine: &[usize],
    mut next: impl FnMut() -> Option<Order>,
    mut answer: impl FnMut(Reply) -> bool,
) {
    let mut sent = vec![0; sim.traces().len()];
    while let Some(o) = next() {
        let r = match o {
            Order::Reset => {
                sim.reset();
                sent.fill(0);
                Reply::Done
            }
            Order::Advance {
                start,
                end,
                travel_m,
            } => {
                let n = sim.substeps_per_window();
                Reply::Advanced(
                    sim.advance_window_of(&start, &end, n, travel_m)
                        .map(|()| new_samples(&sim, mine, &mut sent)),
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
        if !answer(r) {
            break;
        }
    }
}
