//! The FMI 3.0 C types and function signatures roadvib calls, written from
//! the FMI 3.0 standard (`fmi3PlatformTypes.h`, `fmi3FunctionTypes.h`):
//! only what co-simulation with Float64 variables needs.

use super::Status;
use std::ffi::{c_char, c_void};

/// `fmi3Instance`: the FMU's opaque instance pointer.
pub type Instance = *mut c_void;
/// `fmi3InstanceEnvironment`: our opaque pointer handed back in callbacks.
pub type InstanceEnvironment = *mut c_void;
/// `fmi3ValueReference` (`uint32_t`).
pub type ValueReference = u32;
/// `fmi3Boolean`: a C99 `bool`, which Rust's `bool` matches in size and
/// calling convention.
pub type Boolean = bool;
/// `fmi3String`.
pub type FmiString = *const c_char;

/// `fmi3LogMessageCallback` (not variadic in FMI 3.0: the FMU formats
/// the message itself).
pub type LogMessageCallback =
    unsafe extern "C" fn(InstanceEnvironment, Status, FmiString, FmiString);

/// `fmi3IntermediateUpdateCallback`: environment, intermediate update time
/// (s), intermediateVariableSetRequested, intermediateVariableGetAllowed,
/// intermediateStepFinished, canReturnEarly, then the two answers
/// earlyReturnRequested and earlyReturnTime (s).
pub type IntermediateUpdateCallback = unsafe extern "C" fn(
    InstanceEnvironment,
    f64,
    Boolean,
    Boolean,
    Boolean,
    Boolean,
    *mut Boolean,
    *mut f64,
);

/// `fmi3InstantiateCoSimulation`: instanceName, instantiationToken,
/// resourcePath, visible, loggingOn, eventModeUsed, earlyReturnAllowed,
/// requiredIntermediateVariables and their count, instanceEnvironment,
/// logMessage, intermediateUpdate.
pub type InstantiateCoSimulation = unsafe extern "C" fn(
    FmiString,
    FmiString,
    FmiString,
    Boolean,
    Boolean,
    Boolean,
    Boolean,
    *const ValueReference,
    usize,
    InstanceEnvironment,
    Option<LogMessageCallback>,
    Option<IntermediateUpdateCallback>,
) -> Instance;
/// `fmi3EnterInitializationMode`: toleranceDefined, tolerance, startTime
/// (s), stopTimeDefined, stopTime (s).
pub type EnterInitializationMode =
    unsafe extern "C" fn(Instance, Boolean, f64, f64, Boolean, f64) -> Status;
/// `fmi3SetFloat64`: value references and their count, values and their
/// count (equal for scalar variables).
pub type SetFloat64 =
    unsafe extern "C" fn(Instance, *const ValueReference, usize, *const f64, usize) -> Status;
/// `fmi3GetFloat64`.
pub type GetFloat64 =
    unsafe extern "C" fn(Instance, *const ValueReference, usize, *mut f64, usize) -> Status;
/// `fmi3DoStep`: currentCommunicationPoint (s), communicationStepSize (s),
/// noSetFMUStatePriorToCurrentPoint, then the outputs eventHandlingNeeded,
/// terminateSimulation, earlyReturn and lastSuccessfulTime (s).
pub type DoStep = unsafe extern "C" fn(
    Instance,
    f64,
    f64,
    Boolean,
    *mut Boolean,
    *mut Boolean,
    *mut Boolean,
    *mut f64,
) -> Status;
