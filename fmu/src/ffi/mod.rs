//! The FMI C declarations roadvib calls, one module per version of the
//! standard: the two APIs differ in most of them (FMI 3.0 renamed every
//! function, made `fmi3Boolean` a C `bool` and dropped the callback struct).
//! What they share is declared here once: the status enum and the
//! functions whose C signature is the same in both.

pub mod fmi2;
pub mod fmi3;

use crate::description::FmiVersion;
use std::ffi::{c_int, c_void};

/// `fmi2Status` / `fmi3Status` (a C enum, passed as an `int`): both
/// standards give OK to Fatal the same values.
pub type Status = c_int;
/// `fmi2OK` / `fmi3OK`.
pub const OK: Status = 0;
/// `fmi2Warning` / `fmi3Warning`.
pub const WARNING: Status = 1;
/// `fmi2Discard` / `fmi3Discard`.
pub const DISCARD: Status = 2;
/// `fmi2Error` / `fmi3Error`.
pub const ERROR: Status = 3;
/// `fmi2Fatal` / `fmi3Fatal`.
pub const FATAL: Status = 4;

/// `fmi2ExitInitializationMode`/`fmi3ExitInitializationMode`,
/// `fmi2Terminate`/`fmi3Terminate`: the instance pointer (`fmi2Component`,
/// `fmi3Instance`, both `void*`) in, a status out.
pub type InstanceCall = unsafe extern "C" fn(*mut c_void) -> Status;
/// `fmi2FreeInstance`/`fmi3FreeInstance`.
pub type FreeInstance = unsafe extern "C" fn(*mut c_void);

/// The name of a status value as FMI `version` spells it (`fmi2OK`,
/// `fmi3Error`, ...); `fmi2Pending` exists in FMI 2.0 only.
pub fn status_name(version: FmiVersion, s: Status) -> String {
    let prefix = match version {
        FmiVersion::V2 => "fmi2",
        FmiVersion::V3 => "fmi3",
    };
    let name = match (s, version) {
        (OK, _) => "OK",
        (WARNING, _) => "Warning",
        (DISCARD, _) => "Discard",
        (ERROR, _) => "Error",
        (FATAL, _) => "Fatal",
        (fmi2::PENDING, FmiVersion::V2) => "Pending",
        (other, _) => return format!("status {other} (not an {prefix}Status)"),
    };
    format!("{prefix}{name}")
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn status_names_are_those_of_each_standard() {
        let v2: Vec<String> = (0..7).map(|s| status_name(FmiVersion::V2, s)).collect();
        let v3: Vec<String> = (0..6).map(|s| status_name(FmiVersion::V3, s)).collect();
        assert_eq!(
            v2,
            [
                "fmi2OK",
                "fmi2Warning",
                "fmi2Discard",
                "fmi2Error",
                "fmi2Fatal",
                "fmi2Pending",
                "status 6 (not an fmi2Status)",
            ]
        );
        assert_eq!(
            v3,
            [
                "fmi3OK",
                "fmi3Warning",
                "fmi3Discard",
                "fmi3Error",
                "fmi3Fatal",
                "status 5 (not an fmi3Status)",
            ]
        );
    }
}
