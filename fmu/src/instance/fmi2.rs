//! The FMI 2.0 backend: `fmi2Instantiate` with the callback struct,
//! `fmi2SetupExperiment`, Real variables, `fmi2SetRealInputDerivatives` for
//! an FMU that interpolates its inputs, `fmi2DoStep`.

use super::common::{Called, InstanceStrings, Lifecycle, check, log_line, set_values};
use super::{LoadError, Setup, c_text};
use crate::description::FmiVersion;
use crate::ffi::{Status, fmi2 as ffi};
use std::ffi::c_void;

/// This backend's version, for status names.
const VERSION: FmiVersion = FmiVersion::V2;

/// The FMI 2.0 functions of one loaded library.
struct Api {
    /// Exit initialisation, terminate, free.
    life: Lifecycle,
    set_real: ffi::SetReal,
    get_real: ffi::GetReal,
    set_real_input_derivatives: Option<ffi::SetRealInputDerivatives>,
    do_step: ffi::DoStep,
}

/// The logger handed to the FMU. The standard declares it variadic
/// (printf-style arguments after `message`); stable Rust cannot define a
/// variadic function, so this fixed-argument function is passed in its place.
/// The C calling conventions of the platforms roadvib runs on (x86-64 System
/// V, AArch64 Linux) pass the fixed arguments of a variadic call exactly as
/// for a fixed-argument call, and the extra arguments are simply not read:
/// the message is printed with its format directives unexpanded.
unsafe extern "C" fn logger(
    _env: ffi::ComponentEnvironment,
    instance: ffi::FmiString,
    status: Status,
    category: ffi::FmiString,
    message: ffi::FmiString,
) {
    // SAFETY: the FMU passes NUL-terminated strings (FMI 2.0 2.1.5).
    let (instance, category, message) =
        unsafe { (c_text(instance), c_text(category), c_text(message)) };
    log_line(VERSION, &instance, status, &category, &message);
}

unsafe extern "C" fn allocate(n: usize, size: usize) -> *mut c_void {
    // SAFETY: calloc's contract; the FMU frees with `release`.
    unsafe { libc_calloc(n, size) }
}

unsafe extern "C" fn release(p: *mut c_void) {
    // SAFETY: p came from `allocate` (or is null).
    unsafe { libc_free(p) }
}

unsafe extern "C" {
    #[link_name = "calloc"]
    fn libc_calloc(n: usize, size: usize) -> *mut c_void;
    #[link_name = "free"]
    fn libc_free(p: *mut c_void);
}

/// A live FMI 2.0 component.
pub(super) struct Fmi2 {
    api: Api,
    component: ffi::Component,
    // The FMU may keep the pointer to the callbacks for its lifetime.
    _callbacks: Box<ffi::CallbackFunctions>,
}

impl Fmi2 {
    /// Instantiates, sets the parameters and initialises with the inputs.
    pub(super) fn new(setup: &Setup) -> Result<Fmi2, LoadError> {
        let description = setup.description();
        // SAFETY (all `symbol` calls): the types are the FMI 2.0 signatures.
        let instantiate: ffi::Instantiate = unsafe { setup.symbol("fmi2Instantiate") }?;
        let setup_experiment: ffi::SetupExperiment =
            unsafe { setup.symbol("fmi2SetupExperiment") }?;
        let enter_init: ffi::ComponentCall =
            unsafe { setup.symbol("fmi2EnterInitializationMode") }?;
        let api = Api {
            life: Lifecycle::load(setup, VERSION)?,
            set_real: unsafe { setup.symbol("fmi2SetReal") }?,
            get_real: unsafe { setup.symbol("fmi2GetReal") }?,
            set_real_input_derivatives: if description.co_simulation.can_interpolate_inputs {
                Some(unsafe { setup.symbol("fmi2SetRealInputDerivatives") }?)
            } else {
                None
            },
            do_step: unsafe { setup.symbol("fmi2DoStep") }?,
        };
        let callbacks = Box::new(ffi::CallbackFunctions {
            // SAFETY: see `logger`: the fixed arguments are passed alike.
            logger: unsafe {
                std::mem::transmute::<
                    unsafe extern "C" fn(
                        ffi::ComponentEnvironment,
                        ffi::FmiString,
                        Status,
                        ffi::FmiString,
                        ffi::FmiString,
                    ),
                    ffi::CallbackLogger,
                >(logger)
            },
            allocate_memory: allocate,
            free_memory: release,
            step_finished: None,
            component_environment: std::ptr::null_mut(),
        });
        let strings = InstanceStrings::new(setup, &setup.unpacked.resource_uri());
        // SAFETY: the strings are copied by the FMU (FMI 2.0 2.1.5); the
        // callbacks are kept in `Fmi2` for the component's lifetime.
        let component = unsafe {
            instantiate(
                strings.name.as_ptr(),
                ffi::CO_SIMULATION,
                strings.token.as_ptr(),
                strings.resources.as_ptr(),
                &*callbacks,
                0,
                0,
            )
        };
        if component.is_null() {
            return Err(LoadError::Instantiate {
                fmu: setup.fmu.into(),
                function: "fmi2Instantiate",
            });
        }
        // From here on Drop frees the component.
        let mut b = Fmi2 {
            api,
            component,
            _callbacks: callbacks,
        };
        let t = setup.start_s;
        // SAFETY (all calls below): `component` is a live instance of this
        // library.
        let s = unsafe { setup_experiment(b.component, 0, 0.0, t, 0, 0.0) };
        check(VERSION, "fmi2SetupExperiment", s, t)?;
        b.set_reals("fmi2SetReal (parameters)", setup.parameters, t)?;
        let s = unsafe { enter_init(b.component) };
        check(VERSION, "fmi2EnterInitializationMode", s, t)?;
        b.set_reals("fmi2SetReal (initial inputs)", setup.inputs, t)?;
        let s = unsafe { (b.api.life.exit_init)(b.component) };
        check(VERSION, "fmi2ExitInitializationMode", s, t)?;
        Ok(b)
    }

    pub(super) fn set_reals(
        &mut self,
        what: &'static str,
        values: &[(u32, f64)],
        time_s: f64,
    ) -> Called {
        set_values(VERSION, what, values, time_s, |vr, x| {
            // SAFETY: a live component; pointers and length match.
            unsafe { (self.api.set_real)(self.component, vr.as_ptr(), vr.len(), x.as_ptr()) }
        })
    }

    pub(super) fn interpolates_inputs(&self) -> bool {
        self.api.set_real_input_derivatives.is_some()
    }

    pub(super) fn set_input_slopes(&mut self, slopes: &[(u32, f64)], time_s: f64) -> Called {
        let Some(f) = self.api.set_real_input_derivatives else {
            return Ok(());
        };
        let what = "fmi2SetRealInputDerivatives";
        set_values(VERSION, what, slopes, time_s, |vr, x| {
            let order = vec![1; vr.len()];
            // SAFETY: a live component; pointers and lengths match.
            unsafe {
                f(
                    self.component,
                    vr.as_ptr(),
                    vr.len(),
                    order.as_ptr(),
                    x.as_ptr(),
                )
            }
        })
    }

    pub(super) fn do_step(&mut self, time_s: f64, step_s: f64) -> Called {
        // SAFETY: a live component.
        let s = unsafe { (self.api.do_step)(self.component, time_s, step_s, 1) };
        check(VERSION, "fmi2DoStep", s, time_s)
    }

    pub(super) fn get_reals(&mut self, vrs: &[u32], out: &mut [f64], time_s: f64) -> Called {
        // SAFETY: a live component; pointers and length match.
        let s = unsafe {
            (self.api.get_real)(self.component, vrs.as_ptr(), vrs.len(), out.as_mut_ptr())
        };
        check(VERSION, "fmi2GetReal", s, time_s)
    }
}

impl Drop for Fmi2 {
    fn drop(&mut self) {
        // SAFETY: the component is live, of this library, and freed once.
        unsafe { self.api.life.terminate_and_free(self.component) }
    }
}
