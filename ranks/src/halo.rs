//! The halo exchange between the slabs of neighbouring ranks over MPI.

use mpi::point_to_point::{Destination, Source};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::CommunicatorCollectives;
use soil::halo::{Halo, Message};

/// The MPI tag of every halo message: the exchanges between two ranks
/// meet in the order they are made (MPI does not overtake messages of one
/// tag on one communicator), which is the same on every rank.
const TAG: i32 = 7;

/// A rank's link to the ranks of the slabs below and above it, on a
/// communicator used for nothing else.
pub struct MpiHalo {
    comm: SimpleCommunicator,
    rank: i32,
    size: i32,
}

// SAFETY: MPI is initialised at thread level Multiple (`Job::init` refuses
// any other), under which any thread may call MPI on a communicator; the
// handle itself is only read.
unsafe impl Send for MpiHalo {}
// SAFETY: as for Send: concurrent calls are allowed at level Multiple.
unsafe impl Sync for MpiHalo {}

impl MpiHalo {
    /// The link on `comm` (this process's rank and the ranks of it).
    pub fn new(comm: SimpleCommunicator) -> Self {
        let (rank, size) = (comm.rank(), comm.size());
        MpiHalo { comm, rank, size }
    }
}

impl Halo for MpiHalo {
    fn swap(&self, to_low: Message, to_high: Message) -> (Option<Message>, Option<Message>) {
        let low = (self.rank > 0).then(|| self.comm.process_at_rank(self.rank - 1));
        let high = (self.rank + 1 < self.size).then(|| self.comm.process_at_rank(self.rank + 1));
        // a neighbour sends as many values as it is sent: the same planes
        // of the same fields of the same part
        let mut from_low = vec![
            0.0f32;
            if low.is_some() {
                to_low.values.len()
            } else {
                0
            }
        ];
        let mut from_high = vec![
            0.0f32;
            if high.is_some() {
                to_high.values.len()
            } else {
                0
            }
        ];
        mpi::request::scope(|scope| {
            let mut pending = Vec::with_capacity(4);
            // the receives are posted first, so that no message waits for
            // its buffer
            if let Some(p) = &low {
                pending.push(p.immediate_receive_into_with_tag(scope, &mut from_low[..], TAG));
            }
            if let Some(p) = &high {
                pending.push(p.immediate_receive_into_with_tag(scope, &mut from_high[..], TAG));
            }
            if let Some(p) = &low {
                pending.push(p.immediate_send_with_tag(scope, &to_low.values[..], TAG));
            }
            if let Some(p) = &high {
                pending.push(p.immediate_send_with_tag(scope, &to_high.values[..], TAG));
            }
            for r in pending {
                r.wait();
            }
        });
        let got = |on: bool, values: Vec<f32>, tag: u64| {
            on.then_some(Message {
                tag,
                values,
                bits: vec![],
            })
        };
        (
            got(low.is_some(), from_low, to_low.tag),
            got(high.is_some(), from_high, to_high.tag),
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
