//! Transport of the wire types over iceoryx2 0.10 shared memory.
//!
//! * [`RunConfig`]: one run's iceoryx2 configuration (own prefix and root
//!   directory, never the global config files) and service names.
//! * [`SoilEndpoint`]: the single server (the soil process); its rules
//!   are the pure [`Session`].
//! * [`VehicleEndpoint`]: one client per vehicle process.
//! * [`ControllerEndpoint`]: the orchestrator's client, soil-wide
//!   commands only.
//! * [`cleanup_run`]: removes what a crashed run left in `/dev/shm` and
//!   under its root directory.
//!
//! The endpoints use `ipc::Service`: their ports must stay in the thread
//! that created them (the endpoints are neither `Send` nor `Sync`); create
//! an endpoint inside the thread that uses it.
//!
//! Waiting is always blocking (an iceoryx2 event listener with a timeout),
//! never busy polling: a vehicle notifies `soil_wake` after each request,
//! the soil notifies the vehicle's own `vehicle/<id>/wake` after each reply.

mod client;
mod controller;
pub mod soil;
mod vehicle;

pub use client::{ConnectError, ExchangeError, VehicleOptions};
pub use controller::ControllerEndpoint;
pub use soil::{
    ControlCall, LostVehicle, ReceiveError, Refusal, Rejection, ReplyError, ScanError, ServeError,
    Session, SessionConfig, SoilCreateError, SoilEndpoint, SoilEvent, SoilOptions,
    WINDOW_LENGTH_TOLERANCE, WindowCall, WindowRound,
};
pub use vehicle::{AttachError, VehicleEndpoint};

use std::path::{Path as StdPath, PathBuf};
use std::sync::atomic::{AtomicU64, Ordering};
use std::time::{SystemTime, UNIX_EPOCH};

use iceoryx2::config::Config;
use iceoryx2::node::NodeView;
use iceoryx2::prelude::*;

/// Service type used by both endpoints (inter-process, single-threaded ports).
pub(crate) type Svc = ipc::Service;

/// Most vehicles (clients) one soil server accepts at once, the controller
/// included.
pub const MAX_VEHICLES: usize = 32;

/// Longest run token accepted by [`RunConfig::new`].
pub const MAX_TOKEN_LEN: usize = 40;

/// Base directory under which each run gets its own iceoryx2 root directory
/// (`<base>/<token>/`).
pub const DEFAULT_BASE_DIR: &str = "/tmp/iceoryx2/roadvib";

/// Directory that holds POSIX shared memory objects on Linux.
pub const SHM_DIR: &str = "/dev/shm";

/// Errors of [`RunConfig::new`] and [`RunConfig::with_base_dir`].
#[derive(Debug, thiserror::Error)]
pub enum RunConfigError {
    /// The token is empty, too long, or has a character other than ASCII
    /// letters, digits and `-`.
    #[error("invalid run token {token:?}: use 1..={MAX_TOKEN_LEN} ASCII letters, digits or '-'")]
    InvalidToken {
        /// The token given.
        token: String,
    },
    /// The base directory is not an absolute UTF-8 path iceoryx2 accepts.
    #[error("invalid base directory {dir:?}: {reason}")]
    InvalidBaseDir {
        /// The directory given.
        dir: PathBuf,
        /// Why it was refused.
        reason: String,
    },
}

/// The iceoryx2 configuration and service names of one run.
///
/// Both the soil and every vehicle of a run build the same `RunConfig` from
/// the same token (the orchestrator makes one with [`RunConfig::unique`] and
/// hands [`RunConfig::token`] to its children). Two runs with different
/// tokens share no file, shared memory object or service.
#[derive(Debug, Clone)]
pub struct RunConfig {
    token: String,
    run_id: u64,
    prefix: String,
    root_dir: PathBuf,
    config: Config,
}

impl RunConfig {
    /// The configuration of run `token` under [`DEFAULT_BASE_DIR`].
    pub fn new(token: &str) -> Result<Self, RunConfigError> {
        Self::with_base_dir(token, StdPath::new(DEFAULT_BASE_DIR))
    }

    /// A fresh run with a token unique on this machine
    /// (`<pid>-<nanoseconds>-<counter>`, hexadecimal).
    pub fn unique() -> Self {
        Self::new(&unique_token()).expect("generated tokens are valid")
    }

    /// The configuration of run `token` with its root directory
    /// `base_dir/<token>/`.
    pub fn with_base_dir(token: &str, base_dir: &StdPath) -> Result<Self, RunConfigError> {
        if token.is_empty()
            || token.len() > MAX_TOKEN_LEN
            || !token
                .bytes()
                .all(|b| b.is_ascii_alphanumeric() || b == b'-')
        {
            return Err(RunConfigError::InvalidToken {
                token: token.to_owned(),
            });
        }
        let bad_dir = |reason: &str| RunConfigError::InvalidBaseDir {
            dir: base_dir.to_owned(),
            reason: reason.to_owned(),
        };
        if !base_dir.is_absolute() {
            return Err(bad_dir("not absolute"));
        }
        let root_dir = base_dir.join(token);
        let mut root_str = root_dir
            .to_str()
            .ok_or_else(|| bad_dir("not UTF-8"))?
            .to_owned();
        if !root_str.ends_with('/') {
            root_str.push('/');
        }
        let prefix = format!("rv_{token}_");

        // Config::default(), never Config::global_config(): the latter reads
        // config files from the working directory, the user's home and /etc.
        let mut config = Config::default();
        config.global.prefix = FileName::new(prefix.as_bytes())
            .map_err(|e| bad_dir(&format!("prefix {prefix:?} refused: {e:?}")))?;
        let root = iceoryx2::prelude::Path::new(root_str.as_bytes())
            .map_err(|e| bad_dir(&format!("refused by iceoryx2: {e:?}")))?;
        config.global.set_root_path(&root);

        Ok(Self {
            run_id: fnv1a64(token.as_bytes()),
            token: token.to_owned(),
            prefix,
            root_dir,
            config,
        })
    }

    /// The run token.
    pub fn token(&self) -> &str {
        &self.token
    }

    /// The run id carried in every message: FNV-1a 64 of the token's bytes.
    pub fn run_id(&self) -> u64 {
        self.run_id
    }

    /// Prefix of every iceoryx2 file and shared memory object of the run
    /// (`rv_<token>_`).
    pub fn prefix(&self) -> &str {
        &self.prefix
    }

    /// The run's iceoryx2 root directory (`<base>/<token>`).
    pub fn root_dir(&self) -> &StdPath {
        &self.root_dir
    }

    /// The iceoryx2 configuration of the run.
    pub fn iceoryx2_config(&self) -> &Config {
        &self.config
    }

    /// Request-response service of the windows: `roadvib/<token>/window`.
    pub fn window_service_name(&self) -> String {
        format!("roadvib/{}/window", self.token)
    }

    /// Request-response service of the commands: `roadvib/<token>/control`.
    pub fn control_service_name(&self) -> String {
        format!("roadvib/{}/control", self.token)
    }

    /// Event service that wakes the soil: `roadvib/<token>/soil_wake`.
    pub fn soil_wake_service_name(&self) -> String {
        format!("roadvib/{}/soil_wake", self.token)
    }

    /// Event service that wakes vehicle `vehicle_id`:
    /// `roadvib/<token>/vehicle/<vehicle_id>/wake`.
    pub fn vehicle_wake_service_name(&self, vehicle_id: u32) -> String {
        format!("roadvib/{}/vehicle/{vehicle_id}/wake", self.token)
    }

    /// iceoryx2 node name of the soil server.
    pub fn soil_node_name(&self) -> String {
        "roadvib-soil".to_owned()
    }

    /// iceoryx2 node name of vehicle `vehicle_id`.
    pub fn vehicle_node_name(&self, vehicle_id: u32) -> String {
        format!("roadvib-vehicle-{vehicle_id}")
    }
}

fn unique_token() -> String {
    static COUNTER: AtomicU64 = AtomicU64::new(0);
    let nanos = SystemTime::now()
        .duration_since(UNIX_EPOCH)
        .map(|d| d.as_nanos() as u64)
        .unwrap_or(0);
    let n = COUNTER.fetch_add(1, Ordering::Relaxed);
    format!(
        "{:x}-{:x}-{n:x}",
        std::process::id(),
        nanos & 0xffff_ffff_ffff
    )
}

/// FNV-1a, 64 bit.
pub(crate) fn fnv1a64(bytes: &[u8]) -> u64 {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    h
}

/// Errors of building a run's node or naming and opening one of its
/// services; `detail` is iceoryx2's error.
#[derive(Debug, Clone, thiserror::Error)]
pub enum SetupError {
    /// iceoryx2 refuses the service name.
    #[error("invalid service name {name:?}: {detail}")]
    ServiceName {
        /// The name.
        name: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// iceoryx2 refuses the node name.
    #[error("invalid node name {name:?}: {detail}")]
    NodeName {
        /// The name.
        name: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// The node could not be created.
    #[error("creating iceoryx2 node {name:?} failed: {detail}")]
    Node {
        /// The node name.
        name: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// A wake event service could not be opened or created.
    #[error("opening event service {name:?} failed: {detail}")]
    WakeService {
        /// The service name.
        name: String,
        /// iceoryx2's error.
        detail: String,
    },
}

/// A service of the run, or a port of it, that iceoryx2 could not open or
/// create: what the `Service` and `Port` variants of [`SoilCreateError`]
/// and [`ConnectError`] carry.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ServiceFailure {
    /// Service name.
    pub service: String,
    /// iceoryx2's error.
    pub detail: String,
}

impl ServiceFailure {
    /// The failure of `service` with iceoryx2's `error` in its `Debug` form.
    pub(crate) fn new(service: &str, error: impl std::fmt::Debug) -> Self {
        Self {
            service: service.to_owned(),
            detail: format!("{error:?}"),
        }
    }
}

pub(crate) fn service_name(name: &str) -> Result<ServiceName, SetupError> {
    ServiceName::new(name).map_err(|e| SetupError::ServiceName {
        name: name.to_owned(),
        detail: format!("{e:?}"),
    })
}

fn node_name(name: &str) -> Result<NodeName, SetupError> {
    NodeName::new(name).map_err(|e| SetupError::NodeName {
        name: name.to_owned(),
        detail: format!("{e:?}"),
    })
}

/// Builds a node of the run. Signal handling is disabled: the host process
/// keeps its own SIGINT/SIGTERM behaviour.
pub(crate) fn create_node(run: &RunConfig, name: &str) -> Result<Node<Svc>, SetupError> {
    NodeBuilder::new()
        .name(&node_name(name)?)
        .config(run.iceoryx2_config())
        .signal_handling_mode(SignalHandlingMode::Disabled)
        .create::<Svc>()
        .map_err(|e| SetupError::Node {
            name: name.to_owned(),
            detail: format!("{e:?}"),
        })
}

/// Opens or creates a wake event service with the settings both sides use.
pub(crate) fn open_wake_service(
    node: &Node<Svc>,
    name: &str,
) -> Result<iceoryx2::service::port_factory::event::PortFactory<Svc>, SetupError> {
    node.service_builder(&service_name(name)?)
        .event()
        .max_listeners(2)
        .max_notifiers(MAX_VEHICLES + 2)
        .max_nodes(MAX_VEHICLES + 4)
        .open_or_create()
        .map_err(|e| SetupError::WakeService {
            name: name.to_owned(),
            detail: format!("{e:?}"),
        })
}

/// What [`cleanup_run`] removed.
#[derive(Debug, Clone, Default, PartialEq, Eq)]
pub struct CleanupReport {
    /// Dead nodes whose stale resources iceoryx2 removed.
    pub dead_nodes_cleaned: usize,
    /// Files removed from [`SHM_DIR`].
    pub shm_files_removed: usize,
    /// Whether the run's root directory existed and was removed.
    pub root_dir_removed: bool,
}

/// Errors of [`cleanup_run`].
#[derive(Debug, thiserror::Error)]
pub enum CleanupError {
    /// A process of the run is still alive; nothing was deleted by hand.
    #[error("run {token} still has {alive} live iceoryx2 node(s); refusing to delete its files")]
    StillAlive {
        /// The run token.
        token: String,
        /// Number of live nodes.
        alive: usize,
    },
    /// Listing the run's nodes failed.
    #[error("listing the nodes of run {token} failed: {detail}")]
    NodeList {
        /// The run token.
        token: String,
        /// iceoryx2's error.
        detail: String,
    },
    /// Deleting a file or directory failed.
    #[error("removing {path:?} failed: {source}")]
    Io {
        /// The path.
        path: PathBuf,
        /// The error.
        source: std::io::Error,
    },
}

/// Removes what a run left after a crash: first iceoryx2's own cleanup of
/// every dead node of the run, then every `/dev/shm/<prefix>*` object and the
/// run's root directory. Refuses ([`CleanupError::StillAlive`]) while a node
/// of the run is alive. Safe to call on a run that left nothing.
pub fn cleanup_run(run: &RunConfig) -> Result<CleanupReport, CleanupError> {
    cleanup_run_in(run, StdPath::new(SHM_DIR))
}

pub(crate) fn cleanup_run_in(
    run: &RunConfig,
    shm_dir: &StdPath,
) -> Result<CleanupReport, CleanupError> {
    let mut report = CleanupReport::default();
    let mut alive = 0usize;
    if run.root_dir().exists() {
        let mut dead = Vec::new();
        Node::<Svc>::list(run.iceoryx2_config(), |state| {
            match state {
                NodeState::Alive(_) => alive += 1,
                NodeState::Dead(view) => dead.push(view),
                NodeState::Inaccessible(_) | NodeState::Undefined(_) => {}
            }
            CallbackProgression::Continue
        })
        .map_err(|e| CleanupError::NodeList {
            token: run.token().to_owned(),
            detail: format!("{e:?}"),
        })?;
        for view in dead {
            // Without its details iceoryx2 would clean with
            // Config::global_config(); the files go below anyway.
            if view.details().is_some() && view.try_remove_stale_resources().is_ok() {
                report.dead_nodes_cleaned += 1;
            }
        }
    }
    if alive > 0 {
        return Err(CleanupError::StillAlive {
            token: run.token().to_owned(),
            alive,
        });
    }
    if let Ok(entries) = std::fs::read_dir(shm_dir) {
        for entry in entries.flatten() {
            let name = entry.file_name();
            if name.to_string_lossy().starts_with(run.prefix()) {
                let path = entry.path();
                match std::fs::remove_file(&path) {
                    Ok(()) => report.shm_files_removed += 1,
                    Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
                    Err(source) => return Err(CleanupError::Io { path, source }),
                }
            }
        }
    }
    match std::fs::remove_dir_all(run.root_dir()) {
        Ok(()) => report.root_dir_removed = true,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {}
        Err(source) => {
            return Err(CleanupError::Io {
                path: run.root_dir().to_owned(),
                source,
            });
        }
    }
    Ok(report)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn run_config_names_and_prefix() {
        let run = RunConfig::new("abc-1").unwrap();
        assert_eq!(run.prefix(), "rv_abc-1_");
        assert_eq!(run.window_service_name(), "roadvib/abc-1/window");
        assert_eq!(run.control_service_name(), "roadvib/abc-1/control");
        assert_eq!(
            run.vehicle_wake_service_name(3),
            "roadvib/abc-1/vehicle/3/wake"
        );
        assert_eq!(run.root_dir(), StdPath::new("/tmp/iceoryx2/roadvib/abc-1"));
        assert_eq!(run.run_id(), RunConfig::new("abc-1").unwrap().run_id());
        assert_ne!(run.run_id(), RunConfig::new("abc-2").unwrap().run_id());
        assert_eq!(
            run.iceoryx2_config().global.prefix.as_bytes(),
            b"rv_abc-1_".as_slice()
        );
        assert_eq!(
            run.iceoryx2_config().global.root_path().as_bytes(),
            b"/tmp/iceoryx2/roadvib/abc-1/".as_slice()
        );
    }

    #[test]
    fn run_config_rejects_bad_tokens() {
        for bad in ["", "a_b", "a/b", "a b", &"x".repeat(MAX_TOKEN_LEN + 1)] {
            assert!(
                matches!(
                    RunConfig::new(bad),
                    Err(RunConfigError::InvalidToken { .. })
                ),
                "{bad:?}"
            );
        }
        assert!(RunConfig::with_base_dir("a", StdPath::new("relative")).is_err());
    }

    #[test]
    fn unique_tokens_differ() {
        let a = RunConfig::unique();
        let b = RunConfig::unique();
        assert_ne!(a.token(), b.token());
        assert_ne!(a.prefix(), b.prefix());
    }

    #[test]
    fn service_failures_read_as_the_variants_say() {
        let failure = || ServiceFailure::new("roadvib/abc-1/window", "AlreadyExists");
        let texts = [
            SoilCreateError::Service(failure()).to_string(),
            SoilCreateError::Port(failure()).to_string(),
            ConnectError::Service(failure()).to_string(),
            ConnectError::Port(failure()).to_string(),
        ];
        assert_eq!(
            texts,
            [
                "creating service roadvib/abc-1/window failed: \"AlreadyExists\"",
                "creating a port of roadvib/abc-1/window failed: \"AlreadyExists\"",
                "opening service roadvib/abc-1/window failed: \"AlreadyExists\"",
                "creating a port of roadvib/abc-1/window failed: \"AlreadyExists\"",
            ]
        );
    }

    #[test]
    fn fnv_reference_values() {
        assert_eq!(fnv1a64(b""), 0xcbf2_9ce4_8422_2325);
        assert_eq!(fnv1a64(b"a"), 0xaf63_dc4c_8601_ec8c);
    }
}
