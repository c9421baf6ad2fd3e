//! The errors of the command layer ([`crate::cmd`]) and the exit codes they
//! decide; the argument parsing of `roadvib` is the `roadvib-cli` crate's.
//!
//! Exit codes: 0 success, 1 a computation failed, 2 bad input (a file, a
//! key, a value or an argument); usage errors from the argument parser also
//! exit with 2.

/// Why a command failed, which decides the exit code.
#[derive(Debug, thiserror::Error)]
pub enum CliError {
    /// Bad input: exit code 2.
    #[error(transparent)]
    Input(#[from] crate::scenario::input::InputError),
    /// The output folder could not be prepared or written.
    #[error(transparent)]
    Output(#[from] crate::io::output_dir::OutputError),
    /// A grid larger than the memory available: exit code 2.
    #[error(transparent)]
    Memory(#[from] crate::run::memory::MemoryError),
    /// A bad command-line argument value: exit code 2.
    #[error("{0}")]
    Usage(String),
    /// A computation failed: exit code 1.
    #[error("{0}")]
    Failed(String),
    /// An interrupted run cannot be resumed: exit code 2 when its inputs
    /// changed, 1 when its folder cannot be read.
    #[error(transparent)]
    Resume(#[from] crate::run::resume::ResumeError),
    /// Stopped by Ctrl-C or SIGTERM: exit code 130.
    #[error("interrupted")]
    Interrupted,
}

impl CliError {
    /// The process exit code for this error.
    pub fn exit_code(&self) -> u8 {
        match self {
            CliError::Input(_) | CliError::Usage(_) | CliError::Memory(_) => 2,
            CliError::Output(crate::io::output_dir::OutputError::Exists(_)) => 2,
            CliError::Resume(crate::run::resume::ResumeError::Changed { .. }) => 2,
            CliError::Output(_) | CliError::Failed(_) | CliError::Resume(_) => 1,
            CliError::Interrupted => 130,
        }
    }
}
