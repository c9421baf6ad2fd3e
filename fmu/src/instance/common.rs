//! What the FMI 2.0 and FMI 3.0 backends do alike: judging a returned
//! status, the log line, loading the functions both versions declare with
//! the same C signature, the way out of an instance, and setting
//! (value reference, value) pairs through the two arrays the C calls take.

use super::{CallError, LoadError, Setup, c_string};
use crate::description::FmiVersion;
use crate::ffi::{self, FreeInstance, InstanceCall, Status};
use std::ffi::CString;
use std::ffi::c_void;

/// What a call into the FMU gives: nothing, or the error naming the status.
pub(super) type Called = Result<(), CallError>;

/// `Ok` when FMI `version`'s `function`, called at FMU time `time_s` (s),
/// returned OK or Warning; otherwise the error naming the status.
pub(super) fn check(
    version: FmiVersion,
    function: &'static str,
    status: Status,
    time_s: f64,
) -> Called {
    match status {
        ffi::OK | ffi::WARNING => Ok(()),
        s => Err(CallError {
            function,
            status: ffi::status_name(version, s),
            time_s,
        }),
    }
}

/// Prints one log message of the FMU instance named `instance` to stderr,
/// with the status named as FMI `version` spells it.
pub(super) fn log_line(
    version: FmiVersion,
    instance: &str,
    status: Status,
    category: &str,
    message: &str,
) {
    eprintln!(
        "fmu {instance} [{}] {category}: {message}",
        ffi::status_name(version, status)
    );
}

/// The functions whose C signature is the same in FMI 2.0 and FMI 3.0.
pub(super) struct Lifecycle {
    /// `fmiXExitInitializationMode`.
    pub exit_init: InstanceCall,
    /// `fmiXTerminate`.
    pub terminate: InstanceCall,
    /// `fmiXFreeInstance`.
    pub free_instance: FreeInstance,
}

impl Lifecycle {
    /// Loads the functions of FMI `version`, in the order
    /// ExitInitializationMode, FreeInstance, Terminate (the first missing
    /// one is the error).
    pub(super) fn load(setup: &Setup, version: FmiVersion) -> Result<Lifecycle, LoadError> {
        let [exit_init, free_instance, terminate] = match version {
            FmiVersion::V2 => [
                "fmi2ExitInitializationMode",
                "fmi2FreeInstance",
                "fmi2Terminate",
            ],
            FmiVersion::V3 => [
                "fmi3ExitInitializationMode",
                "fmi3FreeInstance",
                "fmi3Terminate",
            ],
        };
        // SAFETY (all `symbol` calls): the types are the signatures both
        // standards give these functions.
        let exit_init = unsafe { setup.symbol(exit_init) }?;
        let free_instance = unsafe { setup.symbol(free_instance) }?;
        let terminate = unsafe { setup.symbol(terminate) }?;
        Ok(Lifecycle {
            exit_init,
            terminate,
            free_instance,
        })
    }

    /// The way out of a live instance: terminate (its status does not
    /// matter any more), then free.
    ///
    /// # Safety
    /// `instance` is a live instance of the library these functions come
    /// from, and is not used afterwards.
    pub(super) unsafe fn terminate_and_free(&self, instance: *mut c_void) {
        // SAFETY: see the function's contract.
        unsafe {
            (self.terminate)(instance);
            (self.free_instance)(instance);
        }
    }
}

/// Sets (value reference, value) pairs with `set`, an FMI setter handed
/// the value references and the values as two arrays in the same order, and
/// checks its status as FMI `version`'s `what` at FMU time `time_s` (s).
/// No pairs, no call.
pub(super) fn set_values(
    version: FmiVersion,
    what: &'static str,
    values: &[(u32, f64)],
    time_s: f64,
    set: impl FnOnce(&[u32], &[f64]) -> Status,
) -> Called {
    if values.is_empty() {
        return Ok(());
    }
    let (vr, x): (Vec<u32>, Vec<f64>) = values.iter().copied().unzip();
    check(version, what, set(&vr, &x), time_s)
}

/// The C strings an instantiation call is handed, alive for the call: the
/// instance name, the FMU's token (the attribute `guid` in FMI 2.0,
/// `instantiationToken` in FMI 3.0: the description's `guid` field either
/// way) and where its resources are (a `file:` URI in FMI 2.0, a path in
/// FMI 3.0).
pub(super) struct InstanceStrings {
    /// The instance name (the vehicle's).
    pub name: CString,
    /// The description's token.
    pub token: CString,
    /// The resources folder, as the version spells it.
    pub resources: CString,
}

impl InstanceStrings {
    /// The strings of `setup`'s instance with the resources at `resources`.
    pub(super) fn new(setup: &Setup, resources: &str) -> InstanceStrings {
        InstanceStrings {
            name: c_string(setup.name),
            token: c_string(&setup.description().guid),
            resources: c_string(resources),
        }
    }
}
