//! The soil server on the ranks of an MPI job (the cargo feature `mpi`):
//! how `roadvib run --soil-ranks N` launches it, and what `roadvib soil
//! serve --mpi` does on each rank. Rank 0 serves the run over iceoryx2 as
//! a one-process server does, with the engine of [`ranks::Job::lead`];
//! every other rank builds its slab and follows rank 0's orders.
//!
//! Without the feature, `--mpi` is refused and `--soil-ranks N` runs the
//! slabs as threads of one soil process.

use soil::split::SplitError;
use soil::{ReceiverSpec, SoilEngine, SoilSpec};

/// The environment variable that replaces the launcher of the soil ranks:
/// a command line with `{ranks}` where the rank count goes.
pub const LAUNCHER_VAR: &str = "ROADVIB_MPIRUN";

/// The launcher on this machine: Open MPI's `mpirun`, oversubscribing the
/// cores (2 or 3 ranks on a 2-core machine) and binding no rank to a core
/// (the vehicles and the orchestrator share them).
pub const DEFAULT_LAUNCHER: &str = "mpirun --oversubscribe --bind-to none -np {ranks}";

/// Why this process could not join an MPI job.
#[derive(Debug, thiserror::Error)]
pub enum SoilMpiError {
    /// This `roadvib` was built without the feature.
    #[error(
        "soil serve --mpi: this roadvib was built without MPI; build it with `cargo build \
         --release --features mpi` (needs Open MPI: apt install openmpi-bin libopenmpi-dev \
         libclang-dev)"
    )]
    NotBuilt,
    /// MPI could not be initialised as the ranks need it.
    #[cfg(feature = "mpi")]
    #[error("soil serve --mpi: {0}")]
    Init(#[from] ranks::JobError),
}

/// Why a rank's slab could not be built or joined.
#[derive(Debug, thiserror::Error)]
#[error("soil serve --mpi, rank {rank}: {source}")]
pub struct RankError {
    /// The rank.
    pub rank: usize,
    /// Why.
    pub source: SplitError,
}

/// The launcher's command line for `ranks` ranks: [`LAUNCHER_VAR`] if set,
/// else [`DEFAULT_LAUNCHER`].
pub fn launcher(ranks: usize) -> Vec<String> {
    let line = std::env::var(LAUNCHER_VAR).unwrap_or_else(|_| DEFAULT_LAUNCHER.to_string());
    line.split_whitespace()
        .map(|w| w.replace("{ranks}", &ranks.to_string()))
        .collect()
}

/// The environment the launcher gets: Open MPI refuses to start as root
/// unless told (CI machines and containers run as root); and a rank that
/// waits for a message yields its core, which the vehicles and the other
/// ranks share on a small machine, instead of spinning on it.
pub fn launcher_env() -> [(&'static str, &'static str); 3] {
    [
        ("OMPI_ALLOW_RUN_AS_ROOT", "1"),
        ("OMPI_ALLOW_RUN_AS_ROOT_CONFIRM", "1"),
        ("OMPI_MCA_mpi_yield_when_idle", "1"),
    ]
}

/// Whether this build has the MPI transport.
pub const BUILT: bool = cfg!(feature = "mpi");

/// This process's place in the job (MPI finalised when it is dropped,
/// which must come after the engine's).
pub struct Rank {
    #[cfg(feature = "mpi")]
    job: ranks::Job,
    #[cfg(not(feature = "mpi"))]
    never: std::convert::Infallible,
}

/// What a rank does: rank 0 serves with the engine, the others have
/// followed it to the end.
pub enum Role {
    /// Rank 0: the engine on every rank's slab.
    Lead(Box<dyn SoilEngine>),
    /// Another rank, done: rank 0 has hung up.
    Followed,
}

impl Rank {
    /// Join the MPI job this process was launched in.
    pub fn join() -> Result<Rank, SoilMpiError> {
        #[cfg(feature = "mpi")]
        {
            Ok(Rank {
                job: ranks::Job::init()?,
            })
        }
        #[cfg(not(feature = "mpi"))]
        {
            Err(SoilMpiError::NotBuilt)
        }
    }

    /// This process's rank.
    pub fn rank(&self) -> usize {
        #[cfg(feature = "mpi")]
        {
            self.job.rank()
        }
        #[cfg(not(feature = "mpi"))]
        match self.never {}
    }

    /// End the whole job now with exit code `code` (every rank stops; none
    /// waits on this one), once this rank has said why.
    pub fn abort(&self, code: i32) -> ! {
        #[cfg(feature = "mpi")]
        {
            self.job.abort(code)
        }
        #[cfg(not(feature = "mpi"))]
        {
            let _ = code;
            match self.never {}
        }
    }

    /// The job's ranks.
    pub fn size(&self) -> usize {
        #[cfg(feature = "mpi")]
        {
            self.job.size()
        }
        #[cfg(not(feature = "mpi"))]
        match self.never {}
    }

    /// Rank 0: build the engine on every rank's slab (each stepped by
    /// `threads` threads). Any other rank: build its slab and follow rank
    /// 0's orders until it hangs up.
    pub fn role(
        &self,
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        threads: usize,
    ) -> Result<Role, RankError> {
        #[cfg(feature = "mpi")]
        {
            let parallelism = if threads > 1 {
                soil::Parallelism::Rayon(threads)
            } else {
                soil::Parallelism::Sequential
            };
            let rank = self.job.rank();
            let failed = |source| RankError { rank, source };
            if rank == 0 {
                self.job
                    .lead(spec, receivers, window_s, parallelism)
                    .map(|e| Role::Lead(Box::new(e)))
                    .map_err(failed)
            } else {
                self.job
                    .follow(spec, receivers, window_s, parallelism)
                    .map(|()| Role::Followed)
                    .map_err(failed)
            }
        }
        #[cfg(not(feature = "mpi"))]
        {
            let _ = (spec, receivers, window_s, threads);
            match self.never {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_default_launcher_puts_the_rank_count_in() {
        // the variable is not set by the tests' environment
        if std::env::var(LAUNCHER_VAR).is_err() {
            assert_eq!(
                launcher(3),
                ["mpirun", "--oversubscribe", "--bind-to", "none", "-np", "3"]
            );
        }
    }

    #[test]
    fn without_the_feature_joining_a_job_is_refused_with_how_to_build_it() {
        if !BUILT {
            let e = Rank::join().err().expect("refused");
            assert!(e.to_string().contains("--features mpi"), "{e}");
        }
    }
}
