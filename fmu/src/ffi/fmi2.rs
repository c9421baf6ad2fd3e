//! The FMI 2.0 C types and function signatures roadvib calls, written from
//! the FMI 2.0.x standard (`fmi2TypesPlatform.h`, `fmi2FunctionTypes.h`):
//! only what co-simulation with Real variables needs.

use super::Status;
use std::ffi::{c_char, c_int, c_uint, c_void};

/// `fmi2Component`: the FMU's opaque instance pointer.
pub type Component = *mut c_void;
/// `fmi2ComponentEnvironment`: our opaque pointer handed back in callbacks.
pub type ComponentEnvironment = *mut c_void;
/// `fmi2ValueReference`.
pub type ValueReference = c_uint;
/// `fmi2Boolean` (an `int`: 0 false, 1 true).
pub type Boolean = c_int;
/// `fmi2String`.
pub type FmiString = *const c_char;

/// `fmi2Pending` (asynchronous steps only), the one status FMI 3.0 dropped.
pub const PENDING: Status = 5;

/// `fmi2Type`: `fmi2CoSimulation`.
pub const CO_SIMULATION: c_int = 1;

/// `fmi2CallbackLogger`. The standard's logger is variadic (`...` after the
/// message); see `instance::logger` for why a fixed-argument function is
/// passed for it.
pub type CallbackLogger =
    unsafe extern "C" fn(ComponentEnvironment, FmiString, Status, FmiString, FmiString, ...);
/// `fmi2CallbackAllocateMemory` (`calloc`'s signature).
pub type CallbackAllocateMemory = unsafe extern "C" fn(usize, usize) -> *mut c_void;
/// `fmi2CallbackFreeMemory`.
pub type CallbackFreeMemory = unsafe extern "C" fn(*mut c_void);
/// `fmi2StepFinished` (asynchronous steps only; roadvib passes null).
pub type StepFinished = Option<unsafe extern "C" fn(ComponentEnvironment, Status)>;

/// `fmi2CallbackFunctions`.
#[repr(C)]
pub struct CallbackFunctions {
    /// Logger.
    pub logger: CallbackLogger,
    /// Allocator.
    pub allocate_memory: CallbackAllocateMemory,
    /// Deallocator.
    pub free_memory: CallbackFreeMemory,
    /// Asynchronous step notification (null).
    pub step_finished: StepFinished,
    /// Handed back to the logger.
    pub component_environment: ComponentEnvironment,
}

/// `fmi2Instantiate`.
pub type Instantiate = unsafe extern "C" fn(
    FmiString,
    c_int,
    FmiString,
    FmiString,
    *const CallbackFunctions,
    Boolean,
    Boolean,
) -> Component;
/// `fmi2SetupExperiment`.
pub type SetupExperiment =
    unsafe extern "C" fn(Component, Boolean, f64, f64, Boolean, f64) -> Status;
/// `fmi2EnterInitializationMode` (exit and terminate: [`super::InstanceCall`]).
pub type ComponentCall = unsafe extern "C" fn(Component) -> Status;
/// `fmi2SetReal`.
pub type SetReal =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *const f64) -> Status;
/// `fmi2GetReal`.
pub type GetReal =
    unsafe extern "C" fn(Component, *const ValueReference, usize, *mut f64) -> Status;
/// `fmi2SetRealInputDerivatives`.
pub type SetRealInputDerivatives = unsafe extern "C" fn(
    Component,
    *const ValueReference,
    usize,
    *const c_int,
    *const f64,
) -> Status;
/// `fmi2DoStep`.
pub type DoStep = unsafe extern "C" fn(Component, f64, f64, Boolean) -> Status;
