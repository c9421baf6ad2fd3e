//! The halo exchange between the slabs of neighbouring ranks over MPI.

use mpi::point_to_point::{Destination, Source};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::{CommunicatorCollectives, Equivalence};
use soil::halo::{Halo, Message};

use crate::Mpi;

/// The MPI tags of the halo messages cycle through 1 ..= TAGS (MPI
/// guarantees tags up to 32767): each message's tag names its exchange,
/// so a rank out of step with its neighbour is caught.
const TAGS: u64 = 32767;

/// The MPI tag of exchange `tag`.
fn mpi_tag(tag: u64) -> i32 {
    (tag % TAGS + 1) as i32
}

/// A rank's link to the ranks of the slabs below and above it, on a
/// communicator used for nothing else.
pub struct MpiHalo {
    comm: SimpleCommunicator,
    rank: i32,
    size: i32,
    /// MPI until this link is dropped (after `comm`).
    _mpi: Mpi,
}

// SAFETY: the link is made only by `Job::lines`, after `Job::init` has
// initialised MPI at thread level Multiple (it refuses any other), under
// which any thread may call MPI on a communicator at any time; the handle
// itself is only read.
unsafe impl Send for MpiHalo {}
// SAFETY: as for Send: concurrent calls are allowed at level Multiple.
unsafe impl Sync for MpiHalo {}

impl MpiHalo {
    /// The link on `comm` (this process's rank and the ranks of it).
    pub(crate) fn new(comm: SimpleCommunicator, mpi: Mpi) -> Self {
        let (rank, size) = (comm.rank(), comm.size());
        MpiHalo {
            comm,
            rank,
            size,
            _mpi: mpi,
        }
    }
}

impl Halo for MpiHalo {
    fn swap(&self, to_low: Message, to_high: Message) -> (Option<Message>, Option<Message>) {
        let low = (self.rank > 0).then(|| self.comm.process_at_rank(self.rank - 1));
        let high = (self.rank + 1 < self.size).then(|| self.comm.process_at_rank(self.rank + 1));
        // a neighbour sends as many values as it is sent: the same planes
        // of the same fields of the same part
        let buffer = |on: bool, m: &Message| vec![0.0f32; if on { m.values.len() } else { 0 }];
        let mut from_low = buffer(low.is_some(), &to_low);
        let mut from_high = buffer(high.is_some(), &to_high);
        let want = (mpi_tag(to_low.tag), mpi_tag(to_high.tag));
        // what arrived from each side: its tag and its count of values
        let (mut got_low, mut got_high) = ((want.0, 0), (want.1, 0));
        mpi::request::scope(|scope| {
            // the receives are posted first, so that no message waits for
            // its buffer; any tag, so that a message of another exchange is
            // received and told (a message is never overtaken by a later
            // one from the same rank)
            let r_low = low
                .as_ref()
                .map(|p| p.immediate_receive_into(scope, &mut from_low[..]));
            let r_high = high
                .as_ref()
                .map(|p| p.immediate_receive_into(scope, &mut from_high[..]));
            let s_low = low
                .as_ref()
                .map(|p| p.immediate_send_with_tag(scope, &to_low.values[..], want.0));
            let s_high = high
                .as_ref()
                .map(|p| p.immediate_send_with_tag(scope, &to_high.values[..], want.1));
            let arrived = |s: mpi::point_to_point::Status| {
                (s.tag(), s.count(f32::equivalent_datatype()) as usize)
            };
            if let Some(r) = r_low {
                got_low = arrived(r.wait());
            }
            if let Some(r) = r_high {
                got_high = arrived(r.wait());
            }
            for s in [s_low, s_high].into_iter().flatten() {
                s.wait();
            }
        });
        // a message of another exchange or size is passed on as such: the
        // slab's unpacking refuses it
        let got = |on: bool, mut values: Vec<f32>, tag: u64, (t, n): (i32, usize)| {
            values.truncate(n);
            on.then_some(Message {
                tag: if t == mpi_tag(tag) { tag } else { u64::MAX },
                values,
                bits: vec![],
            })
        };
        (
            got(low.is_some(), from_low, to_low.tag, got_low),
            got(high.is_some(), from_high, to_high.tag, got_high),
        )
    }

    fn sum(&self, _tag: u64, x: f64) -> f64 {
        let mut all = vec![0.0f64; self.size as usize];
        self.comm.all_gather_into(&x, &mut all[..]);
        // added in rank order from 0.0 on every rank, as the threads'
        // link adds along the row: every rank decides alike
        all.iter().fold(0.0, |a, b| a + b)
    }
}
