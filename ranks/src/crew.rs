//! Rank 0's orders to the other ranks of an MPI job and their replies, as
//! postcard bytes on a communicator used for nothing else.

use mpi::point_to_point::{Destination, Source};
use mpi::topology::{Communicator, SimpleCommunicator};
use soil::split::{Crew, Order, Reply};

use crate::Mpi;

/// The tag of rank 0's orders.
const ORDER: i32 = 1;
/// The tag of the ranks' replies.
const REPLY: i32 = 2;

/// The order line of one rank of the job: rank 0's to every other rank,
/// or another rank's to rank 0.
pub struct MpiCrew {
    comm: SimpleCommunicator,
    size: usize,
    hung_up: bool,
    /// MPI until this line is dropped (after `comm`).
    _mpi: Mpi,
}

// SAFETY: the line is made only by `Job::lines`, after `Job::init` has
// initialised MPI at thread level Multiple (it refuses any other), under
// which any thread may call MPI on a communicator; the handle is only read.
unsafe impl Send for MpiCrew {}
// SAFETY: as for Send.
unsafe impl Sync for MpiCrew {}

impl MpiCrew {
    /// The line on `comm`.
    pub(crate) fn new(comm: SimpleCommunicator, mpi: Mpi) -> Self {
        let size = comm.size() as usize;
        MpiCrew {
            comm,
            size,
            hung_up: false,
            _mpi: mpi,
        }
    }

    /// Another rank: rank 0's next order, None once it has hung up.
    pub fn next(&self) -> Option<Order> {
        let (bytes, _) = self
            .comm
            .process_at_rank(0)
            .receive_vec_with_tag::<u8>(ORDER);
        // None is the hang-up; bytes that are no order are one too (a
        // broken line), and end this rank's loop
        postcard::from_bytes::<Option<Order>>(&bytes).ok().flatten()
    }

    /// Another rank: send `reply` to rank 0 (always true: a lost rank 0
    /// ends the job).
    pub fn answer(&self, reply: &Reply) -> bool {
        let bytes = postcard::to_stdvec(reply).expect("a reply encodes");
        self.comm
            .process_at_rank(0)
            .send_with_tag(&bytes[..], REPLY);
        true
    }

    fn order(&self, rank: usize, order: Option<&Order>) {
        let bytes = postcard::to_stdvec(&order).expect("an order encodes");
        self.comm
            .process_at_rank(rank as i32)
            .send_with_tag(&bytes[..], ORDER);
    }
}

impl Crew for MpiCrew {
    fn ranks(&self) -> usize {
        self.size
    }

    fn send(&self, rank: usize, order: &Order) -> bool {
        self.order(rank, Some(order));
        true
    }

    fn recv(&self, rank: usize) -> Option<Reply> {
        let (bytes, _) = self
            .comm
            .process_at_rank(rank as i32)
            .receive_vec_with_tag::<u8>(REPLY);
        postcard::from_bytes(&bytes).ok()
    }

    fn hang_up(&mut self) {
        // no wait: each rank leaves its loop at the hang-up, and MPI's
        // finalisation waits for all
        if !self.hung_up {
            self.hung_up = true;
            for k in 1..self.size {
                self.order(k, None);
            }
        }
    }

    fn lost(&self) -> &'static str {
        "its process sent a reply that could not be read"
    }
}

impl Drop for MpiCrew {
    fn drop(&mut self) {
        // on rank 0 only: the other ranks' lines never hang up
        if self.comm.rank() == 0 {
            self.hang_up();
        }
    }
}
