//! One slab of a grid split along y: the y planes a process (rank) owns in
//! every part of the grid, and the exchange of the planes next to its faces
//! with the neighbouring slabs.
//!
//! Each rank's arrays hold only its own planes and, towards each
//! neighbour, the halo (`Geometry::store`; plane indices stay the whole
//! grid's, only the arrays' offsets start at the slab's first plane), and
//! it updates only its own planes; the planes within a halo's depth of a
//! face ([`depth`]) are copied from the neighbour that owns them before
//! every stage that reads a neighbouring plane (the kernels, the block
//! interfaces' ghost rows, the receivers).
//! Every stage does on its own planes exactly the arithmetic of the whole
//! grid, so a split run gives the whole grid's result bit for bit. The
//! transport is a [`Halo`]: [`Loopback`] between threads of one process;
//! an MPI transport implements the same trait.
//!
//! The two kernels overlap their exchange with the update
//! (`Slab::begin`, `Flight::end`): the planes next to the faces are
//! sent, the own planes at least the stencil's reach from every face with
//! a neighbour (`Slab::inner`) are updated while they travel, and the
//! planes next to the faces once the neighbours' have arrived. The other
//! stages' exchanges are light and waited for at once.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};

use thiserror::Error;

use super::decomp::Decomposition;
use crate::model::{Geometry, HALO};

/// Planes copied across each face of a slab in a block above a block
/// interface: the reach along y of the restriction's low-pass filters
/// (7 and 8 points: 3 fine planes beyond a coarse slab's own), and one
/// more.
pub const UPPER_DEPTH: usize = 4;

/// The halo's depth (y planes) of a part of the grid: [`UPPER_DEPTH`] in a
/// block with a block below it, whose restriction filters read it;
/// otherwise the stencil's reach, 2 planes (the 4th-order kernels; the
/// 4-point interpolation of the upper block's ghost rows reads up to 2
/// coarse planes beyond a slab's own).
pub fn depth(above_an_interface: bool) -> usize {
    if above_an_interface {
        UPPER_DEPTH
    } else {
        HALO
    }
}

/// What one exchange carries: the sender's planes next to a face, all
/// fields of one kind one after another, and which exchange it is.
#[derive(Debug)]
pub struct Message {
    /// The exchange's place in the step's order (the same on every rank).
    pub tag: u64,
    /// The planes (f32 values).
    pub values: Vec<f32>,
    /// A sum's f64 values, as bits.
    pub bits: Vec<u64>,
}

/// What each neighbour sent in one exchange: from the rank below, from the
/// rank above (None where there is no neighbour).
pub type Received = (Option<Message>, Option<Message>);

/// An exchange in flight: started by [`Halo::post`], so that the slab can
/// update the planes that need no neighbour's values meanwhile.
pub trait Transfer {
    /// Let the exchange move on (MPI moves a message only inside its
    /// calls): the slab calls it between pieces of its interior update.
    fn progress(&mut self) {}

    /// Wait until the exchange is done, and return what each neighbour
    /// sent.
    fn finish(self: Box<Self>) -> Received;
}

/// A rank's link to the ranks owning the neighbouring slabs along y.
pub trait Halo: Send + Sync {
    /// Start sending `to_low` to the rank below (lower y) and `to_high` to
    /// the rank above, if there is one, and receiving what each of them
    /// sends back.
    fn post(&self, to_low: Message, to_high: Message) -> Box<dyn Transfer + '_>;

    /// [`Self::post`] and wait for it.
    fn swap(&self, to_low: Message, to_high: Message) -> Received {
        self.post(to_low, to_high).finish()
    }

    /// The sum of `x` over every rank (every rank calls it at the same
    /// point of the step, with the same `tag`: the blow-up check).
    fn sum(&self, tag: u64, x: f64) -> f64;
}

/// Why a grid cannot be split for these ranks.
#[derive(Debug, Error, PartialEq)]
pub enum SlabError {
    /// A slab thinner than the halo in some part.
    #[error(
        "rank {rank}'s slab holds {planes} y planes of the {part}: at least {depth} are needed \
         (use fewer ranks)"
    )]
    TooThin {
        /// The rank.
        rank: usize,
        /// The part of the grid.
        part: String,
        /// Its planes there.
        planes: usize,
        /// The part's halo depth.
        depth: usize,
    },
    /// A periodic grid along y.
    #[error("a grid periodic along y cannot be split into slabs yet")]
    Periodic,
    /// A part's arrays do not hold the slab's own planes and its halo.
    #[error(
        "rank {rank}'s arrays of the {part} hold y planes {held:?}, its slab and halo need {need:?}"
    )]
    Held {
        /// The rank.
        rank: usize,
        /// The part of the grid.
        part: String,
        /// The planes [first, end) its arrays hold.
        held: (usize, usize),
        /// The planes [first, end) its slab and halo span.
        need: (usize, usize),
    },
    /// The model's parts are not those of the decomposition.
    #[error("the decomposition has {want} parts, the model {got}")]
    Parts {
        /// Parts of the decomposition.
        want: usize,
        /// Parts of the model.
        got: usize,
    },
}

/// What a rank has exchanged since it joined the split.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Tally {
    /// Exchanges (the same count on every rank: it tags each one).
    pub exchanges: u64,
    /// By part of the grid (as [`Decomposition::parts`]): the messages
    /// this rank sent and the f32 values in them.
    pub messages: Vec<u64>,
    /// See [`Self::messages`].
    pub values: Vec<u64>,
}

/// One part's share of a slab: the planes it owns and the link.
#[derive(Clone)]
pub(crate) struct Slab {
    /// Own y planes [first, end) of this part.
    pub own: (usize, usize),
    /// The halo's depth (planes).
    depth: usize,
    /// The part of the grid (as [`Decomposition::parts`]).
    part: usize,
    /// Whether there are ranks below and above.
    low: bool,
    high: bool,
    link: Arc<dyn Halo>,
    /// The rank's exchanges so far, shared by its parts.
    tally: Arc<Mutex<Tally>>,
}

impl Slab {
    /// Part `part`'s share of slab `rank` of `d`.
    pub(crate) fn new(
        d: &Decomposition,
        rank: usize,
        part: usize,
        (g, link): (&Geometry, Arc<dyn Halo>),
        tally: Arc<Mutex<Tally>>,
    ) -> Result<Self, SlabError> {
        if d.periodic && d.ranks > 1 {
            return Err(SlabError::Periodic);
        }
        let own = d.slabs[rank].nodes[part];
        let depth = d.parts[part].halo_planes;
        if d.ranks > 1 && own.1 - own.0 < depth {
            return Err(SlabError::TooThin {
                rank,
                part: d.parts[part].name.clone(),
                planes: own.1 - own.0,
                depth,
            });
        }
        let (low, high) = (rank > 0, rank + 1 < d.ranks);
        let need = (
            own.0 - depth * usize::from(low),
            own.1 + depth * usize::from(high),
        );
        let held = g.stored();
        if held.0 > need.0 || held.1 < need.1 {
            return Err(SlabError::Held {
                rank,
                part: d.parts[part].name.clone(),
                held,
                need,
            });
        }
        {
            let mut t = tally.lock().expect("a rank's tally");
            t.messages.resize(d.parts.len(), 0);
            t.values.resize(d.parts.len(), 0);
        }
        Ok(Slab {
            own,
            depth,
            part,
            low,
            high,
            link,
            tally,
        })
    }

    /// The halo's depth (planes).
    pub(crate) fn depth(&self) -> usize {
        self.depth
    }

    /// Whether plane j is this slab's own.
    pub(crate) fn owns(&self, j: usize) -> bool {
        (self.own.0..self.own.1).contains(&j)
    }

    /// The sum of `x` over every rank.
    pub(crate) fn sum(&self, x: f64) -> f64 {
        let tag = {
            let mut t = self.tally.lock().expect("a rank's tally");
            t.exchanges += 1;
            t.exchanges
        };
        self.link.sum(tag, x)
    }

    /// The rank's exchanges so far.
    pub(crate) fn tally(&self) -> Tally {
        self.tally.lock().expect("a rank's tally").clone()
    }

    /// Copy the planes within the halo's depth of each face of every field in
    /// `fields` (grid `g`) from the neighbours, sending them this slab's
    /// own planes next to the faces.
    pub(crate) fn exchange<const N: usize>(&self, g: &Geometry, fields: &mut [Vec<f32>; N]) {
        self.begin(g, fields).end(g, fields);
    }

    /// Start the exchange of [`Self::exchange`]: this slab's own planes
    /// next to its faces are copied out and sent; the halo planes are
    /// written only by [`Flight::end`].
    pub(crate) fn begin<const N: usize>(&self, g: &Geometry, fields: &[Vec<f32>; N]) -> Flight<'_> {
        let (pl, depth) = (g.plane_len(), self.depth);
        let tag = {
            let mut t = self.tally.lock().expect("a rank's tally");
            t.exchanges += 1;
            let faces = usize::from(self.low) + usize::from(self.high);
            t.messages[self.part] += faces as u64;
            t.values[self.part] += (faces * N * depth * pl) as u64;
            t.exchanges
        };
        let at = |j: usize| g.plane_start(j);
        let pack = |first: usize, on: bool| Message {
            tag,
            bits: vec![],
            values: if on {
                fields
                    .iter()
                    .flat_map(|f| f[at(first)..at(first + depth)].iter().copied())
                    .collect()
            } else {
                vec![]
            },
        };
        let to_low = pack(self.own.0, self.low);
        let to_high = pack(self.own.1 - depth, self.high);
        Flight {
            slab: self,
            tag,
            fields: N,
            transfer: self.link.post(to_low, to_high),
        }
    }

    /// The own planes whose update reads no halo plane: those at least
    /// the stencil's reach ([`HALO`] planes) from every face with a
    /// neighbour. (The deeper halo above a block interface is read only by
    /// the interface's fills.)
    pub(crate) fn inner(&self) -> std::ops::Range<usize> {
        let first = self.own.0 + HALO * usize::from(self.low);
        let end = self.own.1.saturating_sub(HALO * usize::from(self.high));
        first..end.max(first)
    }
}

/// An exchange of a slab's halo planes in flight ([`Slab::begin`]).
pub(crate) struct Flight<'a> {
    slab: &'a Slab,
    tag: u64,
    /// Fields in each message.
    fields: usize,
    transfer: Box<dyn Transfer + 'a>,
}

impl Flight<'_> {
    /// Let the exchange move on ([`Transfer::progress`]).
    pub(crate) fn progress(&mut self) {
        self.transfer.progress();
    }

    /// Wait for the exchange and copy what the neighbours sent into the
    /// halo planes of `fields` (grid `g`), the fields [`Slab::begin`] sent.
    pub(crate) fn end<const N: usize>(self, g: &Geometry, fields: &mut [Vec<f32>; N]) {
        assert_eq!(self.fields, N, "a halo ended with other fields");
        let (s, tag) = (self.slab, self.tag);
        let (pl, depth) = (g.plane_len(), s.depth);
        let at = |j: usize| g.plane_start(j);
        let (from_low, from_high) = self.transfer.finish();
        let mut unpack = |m: Option<Message>, first: usize| {
            let Some(m) = m else { return };
            assert_eq!(m.tag, tag, "halo exchanges out of order");
            let n = depth * pl;
            assert_eq!(m.values.len(), N * n, "a halo of another size");
            for (f, v) in fields.iter_mut().zip(m.values.chunks(n)) {
                f[at(first)..at(first + depth)].copy_from_slice(v);
            }
        };
        unpack(from_low, s.own.0 - depth * usize::from(s.low));
        unpack(from_high, s.own.1);
    }
}

/// The y planes a block updates: all of them, or its slab's own.
pub(crate) fn planes(s: &Option<Slab>, g: &Geometry) -> std::ops::Range<usize> {
    match s {
        Some(s) => s.own.0..s.own.1,
        None => 0..g.ny,
    }
}

/// Copy the halo planes of `fields` if the block is a slab of a split grid.
pub(crate) fn exchange<const N: usize>(s: &Option<Slab>, g: &Geometry, fields: &mut [Vec<f32>; N]) {
    if let Some(s) = s {
        s.exchange(g, fields);
    }
}

/// Start copying the halo planes of `fields` if the block is a slab of a
/// split grid ([`Slab::begin`]).
pub(crate) fn begin<'a, const N: usize>(
    s: &'a Option<Slab>,
    g: &Geometry,
    fields: &[Vec<f32>; N],
) -> Option<Flight<'a>> {
    s.as_ref().map(|s| s.begin(g, fields))
}

/// The planes a block updates before its halo has arrived: all of them,
/// or its slab's [`Slab::inner`] ones.
pub(crate) fn inner_planes(s: &Option<Slab>, g: &Geometry) -> std::ops::Range<usize> {
    match s {
        Some(s) => s.inner(),
        None => 0..g.ny,
    }
}

/// Ranks in one process, linked by channels: each rank's thread steps its
/// own model, and the exchanges meet as they would over MPI.
pub struct Loopback {
    low: Option<(Sender<Message>, Mutex<Receiver<Message>>)>,
    high: Option<(Sender<Message>, Mutex<Receiver<Message>>)>,
}

impl Loopback {
    /// The links of `n` ranks in a row, rank 0 at the low y end.
    pub fn ranks(n: usize) -> Vec<Loopback> {
        let mut links: Vec<Loopback> = (0..n)
            .map(|_| Loopback {
                low: None,
                high: None,
            })
            .collect();
        for r in 1..n {
            let (up_tx, up_rx) = channel();
            let (down_tx, down_rx) = channel();
            links[r - 1].high = Some((up_tx, Mutex::new(down_rx)));
            links[r].low = Some((down_tx, Mutex::new(up_rx)));
        }
        links
    }
}

/// One side's link: where to send, where to receive.
type Side = Option<(Sender<Message>, Mutex<Receiver<Message>>)>;

// a neighbour that has stopped (its thread failed) closes its end: the
// exchange then panics here too instead of waiting for ever, and so on
// along the row
fn send(side: &Side, m: Message) {
    if let Some((tx, _)) = side {
        tx.send(m).expect("the neighbouring rank has stopped");
    }
}

fn recv(side: &Side) -> Option<Message> {
    side.as_ref().map(|(_, rx)| {
        rx.lock()
            .expect("a link's receiver")
            .recv()
            .expect("the neighbouring rank has stopped")
    })
}

/// A [`Loopback`] exchange in flight: sent; received at the end.
struct Posted<'a>(&'a Loopback);

impl Transfer for Posted<'_> {
    fn finish(self: Box<Self>) -> Received {
        (recv(&self.0.low), recv(&self.0.high))
    }
}

impl Halo for Loopback {
    fn post(&self, to_low: Message, to_high: Message) -> Box<dyn Transfer + '_> {
        // the channels hold what is sent until it is received
        send(&self.low, to_low);
        send(&self.high, to_high);
        Box::new(Posted(self))
    }

    fn sum(&self, tag: u64, x: f64) -> f64 {
        // up the row, each rank adding its own (in rank order, so every run
        // adds alike), then the total back down
        let below = recv(&self.low).map_or(0.0, |m| {
            assert_eq!(m.tag, tag, "sums out of order");
            f64::from_bits(m.bits[0])
        });
        let partial = below + x;
        let one = |v: f64| Message {
            tag,
            values: vec![],
            bits: vec![v.to_bits()],
        };
        send(&self.high, one(partial));
        let total = recv(&self.high).map_or(partial, |m| {
            assert_eq!(m.tag, tag, "sums out of order");
            f64::from_bits(m.bits[0])
        });
        send(&self.low, one(total));
        total
    }
}
