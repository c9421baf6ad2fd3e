//! The ranks of a split grid as threads of this process: each builds its
//! slab, linked to its neighbours by a [`Loopback`], and follows rank 0's
//! orders through channels.

use std::sync::mpsc::{Receiver, Sender, channel};
use std::sync::{Arc, Mutex};
use std::thread::JoinHandle;

use super::orders::{Crew, Order, Reply, follow};
use super::{SplitError, slab};
use crate::halo::Loopback;
use crate::spec::{ReceiverSpec, SoilSpec};
use crate::{Parallelism, Simulation};

/// Rank 0's end of another rank's thread.
struct Hand {
    orders: Option<Sender<Order>>,
    replies: Mutex<Receiver<Reply>>,
    thread: Option<JoinHandle<()>>,
}

/// Ranks 1 .. N of a split grid, one thread each.
pub struct Threads {
    hands: Vec<Hand>,
}

impl Threads {
    /// Start ranks 1 ..= links.len() of `spec`'s grid on `ranks` slabs,
    /// the k-th linked by `links[k - 1]`. Each thread builds its slab and
    /// answers [`Reply::Ready`] first.
    pub fn spawn(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        links: Vec<Loopback>,
    ) -> Result<Self, SplitError> {
        let ranks = links.len() + 1;
        let mut hands = vec![];
        for (k, link) in links.into_iter().enumerate() {
            let rank = k + 1;
            let (otx, orx) = channel::<Order>();
            let (rtx, rrx) = channel();
            let (spec, receivers) = (spec.clone(), receivers.to_vec());
            let thread = std::thread::Builder::new()
                .name(format!("soil rank {rank}"))
                .spawn(move || {
                    let built = slab(
                        &spec,
                        &receivers,
                        window_s,
                        (ranks, rank),
                        Arc::new(link),
                        Parallelism::Sequential,
                    );
                    match built {
                        Ok((sim, mine)) => {
                            if rtx.send(Reply::Ready(Ok(()))).is_ok() {
                                run(sim, &mine, orx, rtx);
                            }
                        }
                        Err(e) => {
                            let _ = rtx.send(Reply::Ready(Err(e.to_string())));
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
        Ok(Threads { hands })
    }
}

/// A rank's thread: its slab follows the orders until rank 0 hangs up.
fn run(sim: Simulation, mine: &[usize], orders: Receiver<Order>, replies: Sender<Reply>) {
    follow(
        sim,
        mine,
        || orders.recv().ok(),
        |r| replies.send(r).is_ok(),
    );
}

impl Crew for Threads {
    fn ranks(&self) -> usize {
        self.hands.len() + 1
    }

    fn send(&self, rank: usize, order: &Order) -> bool {
        let tx = self.hands[rank - 1].orders.as_ref();
        tx.is_some_and(|tx| tx.send(order.clone()).is_ok())
    }

    fn recv(&self, rank: usize) -> Option<Reply> {
        let h = &self.hands[rank - 1];
        h.replies.lock().expect("a rank's replies").recv().ok()
    }

    fn hang_up(&mut self) {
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

    fn lost(&self) -> &'static str {
        "its thread stopped"
    }
}

impl Drop for Threads {
    fn drop(&mut self) {
        self.hang_up();
    }
}
