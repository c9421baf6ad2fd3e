//! roadvib's FD soil grid on the ranks of an MPI job: rsmpi over the
//! system's MPI (Open MPI), started by `mpirun -np N roadvib soil serve
//! --mpi ...` or `srun`.
//!
//! Every rank builds its slab of the grid ([`soil::split::slab`]); the
//! slabs exchange their halo planes through [`MpiHalo`] (non-blocking
//! sends and receives to both neighbours at once, on a communicator of
//! their own). Rank 0 is the soil server: its [`soil::split::SplitEngine`]
//! reaches the other ranks through [`MpiCrew`] (its orders and their
//! replies as postcard bytes, on another communicator); every other rank
//! follows its orders ([`Job::follow`]) until rank 0 hangs up.
//!
//! A rank that dies ends the job: `mpirun` stops every rank of a job one
//! of whose processes died. A rank that panics, or whose server fails
//! after MPI is up, aborts the whole job ([`Job::abort`], and a panic hook
//! that [`Job::init`] installs), so that no rank waits for ever on it.
//!
//! Everything here is behind the crate's feature `mpi` (off by default:
//! building it needs an MPI library, its `mpicc` and libclang).
#![cfg(feature = "mpi")]

mod crew;
mod halo;

pub use crew::MpiCrew;
pub use halo::MpiHalo;

use std::sync::{Arc, Once};

use mpi::environment::Universe;
use mpi::topology::{Communicator, SimpleCommunicator};
use soil::split::{Reply, SplitEngine, SplitError, follow, slab};
use soil::{Parallelism, ReceiverSpec, SoilSpec};
use thiserror::Error;

/// Why this process cannot be a rank of an MPI job.
#[derive(Debug, Error)]
pub enum JobError {
    /// MPI was initialised before (in this process).
    #[error("MPI is already initialised in this process")]
    Initialised,
    /// The MPI library does not allow calls from several threads.
    #[error(
        "the MPI library gives thread level {0:?}; the soil ranks need Multiple (a rank's \
         worker threads exchange halos)"
    )]
    Threading(mpi::Threading),
}

/// MPI, initialised: finalised when the last holder (the job and each
/// rank's lines, which an engine may keep past the job) drops it.
pub(crate) type Mpi = Arc<Universe>;

/// This process's place in an MPI job.
pub struct Job {
    world: SimpleCommunicator,
    /// Dropped after `world` (fields drop in order).
    universe: Mpi,
}

impl Job {
    /// Initialise MPI at thread level Multiple (a rank steps on a thread of
    /// its pool, whichever it is), and make a panic on any thread abort
    /// the whole job.
    pub fn init() -> Result<Job, JobError> {
        let (universe, level) = mpi::initialize_with_threading(mpi::Threading::Multiple)
            .ok_or(JobError::Initialised)?;
        if level != mpi::Threading::Multiple {
            return Err(JobError::Threading(level));
        }
        abort_on_panic();
        let world = universe.world();
        Ok(Job {
            world,
            universe: Arc::new(universe),
        })
    }

    /// End the whole job now with exit code `code`: every rank stops
    /// (after this rank's error has been said), none waits for this one.
    pub fn abort(&self, code: i32) -> ! {
        self.world.abort(code)
    }

    /// This process's rank.
    pub fn rank(&self) -> usize {
        self.world.rank() as usize
    }

    /// The ranks of the job.
    pub fn size(&self) -> usize {
        self.world.size() as usize
    }

    /// The halo link and the order line, each a communicator of its own
    /// (every rank makes them in the same order: they are collective).
    fn lines(&self) -> (MpiHalo, MpiCrew) {
        (
            MpiHalo::new(self.world.duplicate(), self.universe.clone()),
            MpiCrew::new(self.world.duplicate(), self.universe.clone()),
        )
    }

    /// Rank 0: the engine on the job's ranks, its own slab stepped with
    /// `parallelism`; it returns once every rank has built its slab.
    pub fn lead(
        &self,
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        parallelism: Parallelism,
    ) -> Result<SplitEngine, SplitError> {
        let (halo, crew) = self.lines();
        SplitEngine::with_crew(
            spec,
            receivers,
            window_s,
            Arc::new(halo),
            Box::new(crew),
            parallelism,
        )
    }

    /// Any other rank: build this rank's slab, tell rank 0, and follow its
    /// orders until it hangs up. A slab that cannot be built is reported
    /// to rank 0 (which fails its build) and returned.
    pub fn follow(
        &self,
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        parallelism: Parallelism,
    ) -> Result<(), SplitError> {
        let (halo, crew) = self.lines();
        let built = slab(
            spec,
            receivers,
            window_s,
            (self.size(), self.rank()),
            Arc::new(halo),
            parallelism,
        );
        match built {
            Ok((sim, mine)) => {
                crew.answer(&Reply::Ready(Ok(())));
                follow(sim, &mine, || crew.next(), |r| crew.answer(&r));
                Ok(())
            }
            Err(e) => {
                crew.answer(&Reply::Ready(Err(e.to_string())));
                // rank 0 hangs up once it has read every rank's answer
                while crew.next().is_some() {}
                Err(e)
            }
        }
    }
}

/// A panic on any thread of a rank aborts the job (after the panic's
/// message): a rank that unwound would leave its neighbours waiting on its
/// halo for ever.
fn abort_on_panic() {
    static HOOK: Once = Once::new();
    HOOK.call_once(|| {
        let said = std::panic::take_hook();
        std::panic::set_hook(Box::new(move |info| {
            said(info);
            SimpleCommunicator::world().abort(101);
        }));
    });
}
