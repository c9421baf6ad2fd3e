//! Co-simulation over iceoryx2: the soil server process, the vehicle
//! processes, and the orchestrator side that starts and sequences them.
//!
//! The processes are `roadvib` subcommands (`soil serve`, `vehicle run`);
//! the wire types and the transport are in the `protocol` crate. Children
//! run in their own process group (Ctrl-C reaches only the orchestrator,
//! which stops them in order) and watch their parent: a child whose
//! orchestrator died stops by itself.

pub mod children;
pub mod external;
pub mod orchestrate;
pub mod soil_server;
pub mod vehicle_proc;

use std::sync::OnceLock;

static PARENT: OnceLock<u32> = OnceLock::new();

/// Records the process id of the orchestrator that started this child.
pub fn set_parent(pid: u32) {
    let _ = PARENT.set(pid);
}

/// Whether the orchestrator that started this process is still its parent
/// (always true for a process started by hand, without `--parent`).
pub fn parent_alive() -> bool {
    match PARENT.get() {
        Some(&pid) => std::os::unix::process::parent_id() == pid,
        None => true,
    }
}
