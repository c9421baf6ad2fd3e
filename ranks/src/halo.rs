//! The halo exchange between the slabs of neighbouring ranks over MPI.

use mpi::point_to_point::{Destination, Source, Status};
use mpi::request::{Request, StaticScope};
use mpi::topology::{Communicator, SimpleCommunicator};
use mpi::traits::{CommunicatorCollectives, Equivalence};
use soil::halo::{Halo, Message, Received, Transfer};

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

/// A buffer lent to MPI for a request of the static scope: allocated
/// here, and freed (or taken back) only once the request is done. It is
/// held as a raw pointer so that nothing assumes it unaliased while MPI
/// reads or fills it.
struct Lent(*mut [f32]);

impl Lent {
    /// `values` lent: the buffer, and the slice MPI is given.
    fn new(values: Vec<f32>) -> (Self, &'static mut [f32]) {
        let p = Box::into_raw(values.into_boxed_slice());
        // SAFETY: the allocation lives until `take` or drop, which come
        // only after the request made with the slice is done (InFlight
        // waits for its requests first); nothing else touches it meanwhile
        (Lent(p), unsafe { &mut *p })
    }

    /// The values, once the request is done.
    fn take(self) -> Vec<f32> {
        let p = self.0;
        std::mem::forget(self);
        // SAFETY: made by Box::into_raw in `new` and not freed (forgotten
        // above); its request is done (the caller has waited for it)
        unsafe { Box::from_raw(p) }.into_vec()
    }
}

impl Drop for Lent {
    fn drop(&mut self) {
        // SAFETY: as in `take`: InFlight drops its buffers after waiting
        drop(unsafe { Box::from_raw(self.0) });
    }
}

/// One side's receive in flight: the request, the buffer it fills, and
/// what arrived (tag and count of values) once it is done.
struct Incoming {
    request: Option<Request<'static, [f32]>>,
    arrived: Option<(i32, usize)>,
    buffer: Lent,
    want: u64,
}

/// One side's send in flight: the request and the values it reads.
struct Outgoing {
    request: Option<Request<'static, [f32]>>,
    _values: Lent,
}

/// [`MpiHalo`]'s exchange in flight: every request is waited for before
/// its buffer is freed ([`Drop`]), also when the exchange is dropped
/// unfinished.
struct InFlight {
    incoming: [Option<Incoming>; 2],
    outgoing: [Option<Outgoing>; 2],
}

fn arrived(s: Status) -> (i32, usize) {
    (s.tag(), s.count(f32::equivalent_datatype()) as usize)
}

impl Transfer for InFlight {
    fn progress(&mut self) {
        for side in self.incoming.iter_mut().flatten() {
            if let Some(r) = side.request.take() {
                match r.test() {
                    Ok(s) => side.arrived = Some(arrived(s)),
                    Err(r) => side.request = Some(r),
                }
            }
        }
        for side in self.outgoing.iter_mut().flatten() {
            if let Some(r) = side.request.take()
                && let Err(r) = r.test()
            {
                side.request = Some(r);
            }
        }
    }

    fn finish(mut self: Box<Self>) -> Received {
        self.wait();
        // a message of another exchange or size is passed on as such: the
        // slab's unpacking refuses it
        let [low, high] = std::mem::take(&mut self.incoming).map(|side| {
            side.map(|i| {
                let (t, n) = i.arrived.expect("a finished receive");
                let mut values = i.buffer.take();
                values.truncate(n);
                Message {
                    tag: if t == mpi_tag(i.want) {
                        i.want
                    } else {
                        u64::MAX
                    },
                    values,
                    bits: vec![],
                }
            })
        });
        (low, high)
    }
}

impl InFlight {
    /// Wait for every request still in flight.
    fn wait(&mut self) {
        for side in self.incoming.iter_mut().flatten() {
            if let Some(r) = side.request.take() {
                side.arrived = Some(arrived(r.wait()));
            }
        }
        for side in self.outgoing.iter_mut().flatten() {
            if let Some(r) = side.request.take() {
                r.wait();
            }
        }
    }
}

impl Drop for InFlight {
    // an exchange dropped unfinished (a panic unwinding) still waits, so
    // that MPI never touches a freed buffer
    fn drop(&mut self) {
        self.wait();
    }
}

impl Halo for MpiHalo {
    fn post(&self, to_low: Message, to_high: Message) -> Box<dyn Transfer + '_> {
        let low = (self.rank > 0).then(|| self.comm.process_at_rank(self.rank - 1));
        let high = (self.rank + 1 < self.size).then(|| self.comm.process_at_rank(self.rank + 1));
        let mut flight = Box::new(InFlight {
            incoming: [None, None],
            outgoing: [None, None],
        });
        // the receives are posted first, so that no message waits for its
        // buffer; any tag, so that a message of another exchange is
        // received and told (a message is never overtaken by a later one
        // from the same rank). A neighbour sends as many values as it is
        // sent: the same planes of the same fields of the same part.
        for (q, (p, m)) in [(&low, &to_low), (&high, &to_high)].into_iter().enumerate() {
            let Some(p) = p else { continue };
            let (buffer, into) = Lent::new(vec![0.0f32; m.values.len()]);
            let request = Some(p.immediate_receive_into(StaticScope, into));
            flight.incoming[q] = Some(Incoming {
                request,
                arrived: None,
                buffer,
                want: m.tag,
            });
        }
        for (q, (p, m)) in [(&low, to_low), (&high, to_high)].into_iter().enumerate() {
            let Some(p) = p else { continue };
            let tag = mpi_tag(m.tag);
            let (values, from) = Lent::new(m.values);
            let request = Some(p.immediate_send_with_tag(StaticScope, &*from, tag));
            flight.outgoing[q] = Some(Outgoing {
                request,
                _values: values,
            });
        }
        flight
    }

    fn sum(&self, _tag: u64, x: f64) -> f64 {
        let mut all = vec![0.0f64; self.size as usize];
        self.comm.all_gather_into(&x, &mut all[..]);
        // added in rank order from 0.0 on every rank, as the threads'
        // link adds along the row: every rank decides alike
        all.iter().fold(0.0, |a, b| a + b)
    }
}
