//! The FMI 3.0 backend: `fmi3InstantiateCoSimulation` without event mode or
//! early return, Float64 variables, `fmi3DoStep` and its output arguments.
//!
//! FMI 3.0 has no input derivatives in co-simulation. Its way for a master
//! to give inputs inside a step is the intermediate update: an FMU with
//! `providesIntermediateUpdate` calls back at points of its choosing inside
//! `fmi3DoStep`, and there the master may set the inputs flagged
//! `intermediateUpdate`. roadvib answers each such call with the inputs
//! ramped linearly from their values at the step's start, which is what an
//! FMI 2.0 FMU with `canInterpolateInputs` does with the input derivatives.

use super::common::{Called, InstanceStrings, Lifecycle, check, log_line, set_values};
use super::{CallError, LoadError, Setup, c_text};
use crate::description::{Causality, FmiVersion};
use crate::ffi::{Status, WARNING, fmi3 as ffi, status_name};

/// This backend's version, for status names.
const VERSION: FmiVersion = FmiVersion::V3;

/// The FMI 3.0 functions of one loaded library used after instantiation.
struct Api {
    set_float64: ffi::SetFloat64,
    get_float64: ffi::GetFloat64,
    do_step: ffi::DoStep,
    /// Exit initialisation, terminate, free (loaded after the functions
    /// above, so a missing one of those is named first).
    life: Lifecycle,
}

/// What the callbacks see (the instance environment): the instance's name
/// for the log, and the input ramp of the current step.
struct Environment {
    name: String,
    set_float64: ffi::SetFloat64,
    /// The instance (null until instantiation returned).
    instance: ffi::Instance,
    /// The ramped inputs' value references (empty: the FMU does not
    /// interpolate).
    vrs: Vec<u32>,
    /// Their values at the step's start.
    start: Vec<f64>,
    /// Their slopes over the step, per s.
    slope: Vec<f64>,
    /// Scratch for the ramped values.
    values: Vec<f64>,
    /// The step's start (communication point), s.
    t0_s: f64,
    /// Inside `fmi3DoStep`: the only time the ramp is answered.
    stepping: bool,
    /// The first failed status of a `fmi3SetFloat64` inside a callback.
    failed: Option<Status>,
}

unsafe extern "C" fn log_message(
    env: ffi::InstanceEnvironment,
    status: Status,
    category: ffi::FmiString,
    message: ffi::FmiString,
) {
    // SAFETY: `env` is the `Environment` given at instantiation, alive until
    // after the instance is freed; the strings are NUL-terminated.
    let name = unsafe { env.cast::<Environment>().as_ref() }.map_or("", |e| e.name.as_str());
    let (category, message) = unsafe { (c_text(category), c_text(message)) };
    log_line(VERSION, name, status, &category, &message);
}

#[allow(clippy::too_many_arguments)]
unsafe extern "C" fn intermediate_update(
    env: ffi::InstanceEnvironment,
    time_s: f64,
    set_requested: ffi::Boolean,
    _get_allowed: ffi::Boolean,
    _step_finished: ffi::Boolean,
    _can_return_early: ffi::Boolean,
    early_return_requested: *mut ffi::Boolean,
    _early_return_time: *mut f64,
) {
    // SAFETY: the out-argument is the FMU's own (or null).
    if let Some(r) = unsafe { early_return_requested.as_mut() } {
        *r = false;
    }
    // SAFETY: as in `log_message`; no other reference to the environment
    // is alive while the FMU runs `fmi3DoStep`.
    let Some(e) = (unsafe { env.cast::<Environment>().as_mut() }) else {
        return;
    };
    if !set_requested || !e.stepping || e.instance.is_null() || e.vrs.is_empty() {
        return;
    }
    let dt = time_s - e.t0_s;
    for i in 0..e.vrs.len() {
        e.values[i] = e.start[i] + e.slope[i] * dt;
    }
    let n = e.vrs.len();
    // SAFETY: a live instance in intermediate update mode, where the
    // required intermediate variables may be set; lengths match.
    let s = unsafe { (e.set_float64)(e.instance, e.vrs.as_ptr(), n, e.values.as_ptr(), n) };
    if s > WARNING && e.failed.is_none() {
        e.failed = Some(s);
    }
}

/// A live FMI 3.0 co-simulation instance.
pub(super) struct Fmi3 {
    api: Api,
    instance: ffi::Instance,
    /// Owned (`Box::into_raw`), freed in Drop after the instance: the FMU
    /// holds the pointer, so no Rust reference to it is kept across calls.
    env: *mut Environment,
}

impl Fmi3 {
    /// Instantiates, sets the parameters and initialises with the inputs.
    pub(super) fn new(setup: &Setup) -> Result<Fmi3, LoadError> {
        let description = setup.description();
        // SAFETY (all `symbol` calls): the types are the FMI 3.0 signatures.
        let instantiate: ffi::InstantiateCoSimulation =
            unsafe { setup.symbol("fmi3InstantiateCoSimulation") }?;
        let enter_init: ffi::EnterInitializationMode =
            unsafe { setup.symbol("fmi3EnterInitializationMode") }?;
        let api = Api {
            set_float64: unsafe { setup.symbol("fmi3SetFloat64") }?,
            get_float64: unsafe { setup.symbol("fmi3GetFloat64") }?,
            do_step: unsafe { setup.symbol("fmi3DoStep") }?,
            life: Lifecycle::load(setup, VERSION)?,
        };
        // The inputs are ramped inside a step only if the FMU calls back and
        // lets every one of them be set there.
        let ramped = description.co_simulation.provides_intermediate_update
            && !setup.inputs.is_empty()
            && setup.inputs.iter().all(|&(vr, _)| {
                description.variables.iter().any(|v| {
                    v.value_reference == vr
                        && v.causality == Causality::Input
                        && v.intermediate_update
                })
            });
        let vrs: Vec<u32> = if ramped {
            setup.inputs.iter().map(|v| v.0).collect()
        } else {
            Vec::new()
        };
        let n = vrs.len();
        // A copy for the call: the environment is the FMU's to touch once
        // it has the pointer, so no reference into it is held meanwhile.
        let required = vrs.clone();
        let env = Box::into_raw(Box::new(Environment {
            name: setup.name.into(),
            set_float64: api.set_float64,
            instance: std::ptr::null_mut(),
            start: setup.inputs.iter().map(|v| v.1).take(n).collect(),
            slope: vec![0.0; n],
            values: vec![0.0; n],
            vrs,
            t0_s: setup.start_s,
            stepping: false,
            failed: None,
        }));
        let strings = InstanceStrings::new(setup, &setup.unpacked.resource_path());
        // SAFETY: the FMU copies the strings it keeps (FMI 3.0 requires it); `env`
        // lives until after fmi3FreeInstance; the required variables'
        // array is read during the call only.
        let instance = unsafe {
            instantiate(
                strings.name.as_ptr(),
                strings.token.as_ptr(),
                strings.resources.as_ptr(),
                false,
                false,
                false,
                false,
                required.as_ptr(),
                required.len(),
                env.cast(),
                Some(log_message),
                if ramped {
                    Some(intermediate_update)
                } else {
                    None
                },
            )
        };
        if instance.is_null() {
            // SAFETY: from Box::into_raw above; no instance holds it.
            drop(unsafe { Box::from_raw(env) });
            return Err(LoadError::Instantiate {
                fmu: setup.fmu.into(),
                function: "fmi3InstantiateCoSimulation",
            });
        }
        // SAFETY: no call into the FMU is running.
        unsafe { (*env).instance = instance };
        // From here on Drop frees the instance and the environment.
        let mut b = Fmi3 { api, instance, env };
        let t = setup.start_s;
        b.set_float64("fmi3SetFloat64 (parameters)", setup.parameters, t)?;
        // SAFETY: a live instance in the Instantiated state.
        let s = unsafe { enter_init(b.instance, false, 0.0, t, false, 0.0) };
        check(VERSION, "fmi3EnterInitializationMode", s, t)?;
        b.set_inputs(setup.inputs, t)?;
        // SAFETY: a live instance in Initialization Mode; without event mode
        // it leaves for Step Mode.
        let s = unsafe { (b.api.life.exit_init)(b.instance) };
        check(VERSION, "fmi3ExitInitializationMode", s, t)?;
        Ok(b)
    }

    fn set_float64(&mut self, what: &'static str, values: &[(u32, f64)], time_s: f64) -> Called {
        set_values(VERSION, what, values, time_s, |vr, x| {
            // SAFETY: a live instance; pointers and lengths match (scalars).
            unsafe {
                (self.api.set_float64)(self.instance, vr.as_ptr(), vr.len(), x.as_ptr(), x.len())
            }
        })
    }

    /// Sets inputs at the current communication point; a ramped input
    /// starts its next ramp there, flat until its slope is set.
    pub(super) fn set_inputs(&mut self, values: &[(u32, f64)], time_s: f64) -> Called {
        self.set_float64("fmi3SetFloat64", values, time_s)?;
        // SAFETY: no call into the FMU is running, so no other reference.
        let e = unsafe { &mut *self.env };
        for &(vr, x) in values {
            if let Some(i) = e.vrs.iter().position(|&r| r == vr) {
                e.start[i] = x;
                e.slope[i] = 0.0;
            }
        }
        Ok(())
    }

    pub(super) fn interpolates_inputs(&self) -> bool {
        // SAFETY: no call into the FMU is running.
        !unsafe { &*self.env }.vrs.is_empty()
    }

    /// Slopes (per s) of the ramped inputs over the next step; others are
    /// ignored (held by the FMU).
    pub(super) fn set_input_slopes(&mut self, slopes: &[(u32, f64)]) {
        // SAFETY: no call into the FMU is running.
        let e = unsafe { &mut *self.env };
        for &(vr, d) in slopes {
            if let Some(i) = e.vrs.iter().position(|&r| r == vr) {
                e.slope[i] = d;
            }
        }
    }

    pub(super) fn do_step(&mut self, time_s: f64, step_s: f64) -> Called {
        // SAFETY: no call into the FMU is running.
        unsafe {
            let e = &mut *self.env;
            e.t0_s = time_s;
            e.stepping = true;
            e.failed = None;
        }
        let mut event_handling_needed = false;
        let mut terminate = false;
        let mut early_return = false;
        let mut last_successful_s = time_s;
        // SAFETY: a live instance in Step Mode; the out-arguments are ours.
        // The environment is only touched by the callbacks during the call.
        let s = unsafe {
            (self.api.do_step)(
                self.instance,
                time_s,
                step_s,
                true,
                &mut event_handling_needed,
                &mut terminate,
                &mut early_return,
                &mut last_successful_s,
            )
        };
        // SAFETY: the call returned.
        let failed = unsafe {
            let e = &mut *self.env;
            e.stepping = false;
            e.failed.take()
        };
        check(VERSION, "fmi3DoStep", s, time_s)?;
        if let Some(f) = failed {
            return Err(CallError {
                function: "fmi3SetFloat64 (inputs at an intermediate update)",
                status: status_name(VERSION, f),
                time_s,
            });
        }
        if terminate {
            return Err(CallError {
                function: "fmi3DoStep",
                status: "terminateSimulation = true (the FMU ends the simulation)".into(),
                time_s,
            });
        }
        // Early return was not allowed at instantiation; an FMU that stops
        // short anyway has not reached the window's end.
        if early_return && last_successful_s < time_s + step_s {
            return Err(CallError {
                function: "fmi3DoStep",
                status: format!(
                    "earlyReturn = true at lastSuccessfulTime = {last_successful_s} s, before the step's end {} s (roadvib does not allow early return)",
                    time_s + step_s
                ),
                time_s,
            });
        }
        // Without event mode (eventModeUsed = false) the FMU handles its
        // events itself: eventHandlingNeeded is only information.
        let _ = event_handling_needed;
        Ok(())
    }

    pub(super) fn get_float64(&mut self, vrs: &[u32], out: &mut [f64], time_s: f64) -> Called {
        // SAFETY: a live instance; pointers and lengths match (scalars).
        let s = unsafe {
            (self.api.get_float64)(
                self.instance,
                vrs.as_ptr(),
                vrs.len(),
                out.as_mut_ptr(),
                out.len(),
            )
        };
        check(VERSION, "fmi3GetFloat64", s, time_s)
    }
}

impl Drop for Fmi3 {
    fn drop(&mut self) {
        // SAFETY: the instance is live, of this library, and freed once.
        // The environment is freed after the instance, which may call back
        // until then.
        unsafe {
            self.api.life.terminate_and_free(self.instance);
            drop(Box::from_raw(self.env));
        }
    }
}
