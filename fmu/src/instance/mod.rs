//! One co-simulation instance of an FMU: the shared library loaded, the
//! instance created, initialised and stepped, and freed when dropped. The
//! FMI version picks the backend (`fmi2`, `fmi3`) when the instance is made;
//! from then on [`Instance`] is one interface whichever the version.

mod common;
mod fmi2;
mod fmi3;

use crate::archive::{ArchiveError, Unpacked};
use crate::description::{Causality, FmiVersion, ModelDescription};
use std::path::{Path, PathBuf};
use thiserror::Error;

/// Why an FMU could not be loaded and initialised.
#[derive(Debug, Error)]
pub enum LoadError {
    /// The archive or its description was refused.
    #[error(transparent)]
    Archive(#[from] ArchiveError),
    /// The FMU has no binary for this platform.
    #[error(
        "{fmu}: no shared library for this platform (FMI {version} platform {platform}): expected {library} in the archive"
    )]
    NoBinary {
        /// The FMU file.
        fmu: PathBuf,
        /// FMI version of the FMU.
        version: &'static str,
        /// FMI platform name.
        platform: &'static str,
        /// Expected path inside the unpacked archive.
        library: String,
    },
    /// The shared library cannot be loaded.
    #[error("{fmu}: cannot load its shared library: {source}")]
    Library {
        /// The FMU file.
        fmu: PathBuf,
        /// Cause.
        source: libloading::Error,
    },
    /// A function the co-simulation API of the FMU's version requires is
    /// missing.
    #[error(
        "{fmu}: the shared library does not export {symbol} (required by FMI {version} co-simulation)"
    )]
    Symbol {
        /// The FMU file.
        fmu: PathBuf,
        /// The missing function.
        symbol: &'static str,
        /// FMI version of the FMU.
        version: &'static str,
    },
    /// Instantiation returned null.
    #[error("{fmu}: {function} failed (returned no instance; see the FMU's log lines above)")]
    Instantiate {
        /// The FMU file.
        fmu: PathBuf,
        /// `fmi2Instantiate` or `fmi3InstantiateCoSimulation`.
        function: &'static str,
    },
    /// A parameter to set is not a 64-bit float parameter of the FMU.
    #[error("{fmu}: {name:?} is not a scalar {float} parameter of the FMU")]
    Parameter {
        /// The FMU file.
        fmu: PathBuf,
        /// The name given.
        name: String,
        /// `Real` or `Float64`.
        float: &'static str,
    },
    /// A call during set-up returned an error status.
    #[error(transparent)]
    Call(#[from] CallError),
}

/// An FMI function that returned an error status, or a step that ended in
/// a way roadvib cannot continue from.
#[derive(Debug, Error)]
#[error("{function} returned {status} at t = {time_s} s (FMU time)")]
pub struct CallError {
    /// The FMI function.
    pub function: &'static str,
    /// The status, named (and what else the call said).
    pub status: String,
    /// FMU time of the call, s.
    pub time_s: f64,
}

/// What a backend needs to create its instance.
struct Setup<'a> {
    library: &'a libloading::Library,
    unpacked: &'a Unpacked,
    fmu: &'a Path,
    name: &'a str,
    /// Parameters (value reference, value) set before initialisation.
    parameters: &'a [(u32, f64)],
    /// Inputs (value reference, value) set during initialisation.
    inputs: &'a [(u32, f64)],
    /// FMU start time, s.
    start_s: f64,
}

impl Setup<'_> {
    /// Function `name` of the library.
    ///
    /// # Safety
    /// `T` must be the FMI standard's signature of `name`.
    unsafe fn symbol<T: Copy>(&self, name: &'static str) -> Result<T, LoadError> {
        let mut c_name = name.as_bytes().to_vec();
        c_name.push(0);
        // SAFETY: the caller gives `name`'s signature as `T`.
        let s: Result<libloading::Symbol<T>, _> = unsafe { self.library.get(&c_name) };
        s.map(|s| *s).map_err(|_| LoadError::Symbol {
            fmu: self.fmu.into(),
            symbol: name,
            version: self.unpacked.description.version.as_str(),
        })
    }

    fn description(&self) -> &ModelDescription {
        &self.unpacked.description
    }
}

/// The version-specific half of an instance.
enum Backend {
    V2(fmi2::Fmi2),
    V3(fmi3::Fmi3),
}

/// A live co-simulation instance (FMI 2.0 or 3.0), initialised and ready
/// to step.
pub struct Instance {
    // Field order is drop order: the backend frees its instance before the
    // library is unloaded and the folder removed.
    backend: Backend,
    time_s: f64,
    fmu: PathBuf,
    _library: libloading::Library,
    unpacked: Unpacked,
}

impl std::fmt::Debug for Instance {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Instance")
            .field("fmu", &self.fmu)
            .field("version", &self.unpacked.description.version)
            .field("time_s", &self.time_s)
            .finish()
    }
}

impl Instance {
    /// Unpacks the FMU at `path`, loads its library, instantiates it as
    /// `name`, sets the 64-bit float `parameters` (by name), starts the
    /// experiment at `start_s` (s) and sets the inputs (value reference,
    /// value) during initialisation, so that the FMU can initialise its
    /// state from them. The inputs given here are the ones the FMU
    /// interpolates inside a step, if it can (see
    /// [`Instance::interpolates_inputs`]).
    pub fn new(
        path: &Path,
        name: &str,
        parameters: &[(String, f64)],
        inputs: &[(u32, f64)],
        start_s: f64,
    ) -> Result<Instance, LoadError> {
        let unpacked = Unpacked::new(path)?;
        let description = &unpacked.description;
        let lib_path = unpacked.library_path();
        if !lib_path.exists() {
            return Err(LoadError::NoBinary {
                fmu: path.into(),
                version: description.version.as_str(),
                platform: description.version.platform(),
                library: lib_path
                    .strip_prefix(&unpacked.dir)
                    .unwrap_or(&lib_path)
                    .display()
                    .to_string(),
            });
        }
        let mut params = Vec::with_capacity(parameters.len());
        for (pname, value) in parameters {
            match description.variable(pname) {
                Some(v) if v.causality == Causality::Parameter && v.is_scalar_float64() => {
                    params.push((v.value_reference, *value));
                }
                _ => {
                    return Err(LoadError::Parameter {
                        fmu: path.into(),
                        name: pname.clone(),
                        float: description.version.float64_name(),
                    });
                }
            }
        }
        // SAFETY: loading runs the library's initialisers; an FMU is code the
        // user chose to run, as a vehicle process of its own.
        let library = unsafe { libloading::Library::new(&lib_path) }.map_err(|source| {
            LoadError::Library {
                fmu: path.into(),
                source,
            }
        })?;
        let setup = Setup {
            library: &library,
            unpacked: &unpacked,
            fmu: path,
            name,
            parameters: &params,
            inputs,
            start_s,
        };
        let backend = match description.version {
            FmiVersion::V2 => Backend::V2(fmi2::Fmi2::new(&setup)?),
            FmiVersion::V3 => Backend::V3(fmi3::Fmi3::new(&setup)?),
        };
        Ok(Instance {
            backend,
            time_s: start_s,
            fmu: path.into(),
            _library: library,
            unpacked,
        })
    }

    /// The FMU's model description.
    pub fn description(&self) -> &ModelDescription {
        &self.unpacked.description
    }

    /// The FMU time of the current communication point, s.
    pub fn time_s(&self) -> f64 {
        self.time_s
    }

    /// Sets 64-bit float inputs (value reference, value) at the current
    /// communication point.
    pub fn set_inputs(&mut self, values: &[(u32, f64)]) -> Result<(), CallError> {
        match &mut self.backend {
            Backend::V2(b) => b.set_reals("fmi2SetReal", values, self.time_s),
            Backend::V3(b) => b.set_inputs(values, self.time_s),
        }
    }

    /// Whether the FMU follows a linear ramp of the inputs given at
    /// construction over a step: an FMI 2.0 FMU with
    /// `canInterpolateInputs`, an FMI 3.0 FMU with
    /// `providesIntermediateUpdate` whose inputs all have
    /// `intermediateUpdate = "true"`. Otherwise it holds each input over the
    /// step at the value set at its start.
    pub fn interpolates_inputs(&self) -> bool {
        match &self.backend {
            Backend::V2(b) => b.interpolates_inputs(),
            Backend::V3(b) => b.interpolates_inputs(),
        }
    }

    /// Sets the first time derivatives (per s) of inputs (value reference,
    /// derivative), so that the FMU ramps them linearly from the values last
    /// set over the next step: `fmi2SetRealInputDerivatives` in FMI 2.0; in
    /// FMI 3.0 roadvib sets the ramped values itself when the FMU calls back
    /// inside `fmi3DoStep`. A no-op for an FMU that does not interpolate.
    pub fn set_input_slopes(&mut self, slopes: &[(u32, f64)]) -> Result<(), CallError> {
        match &mut self.backend {
            Backend::V2(b) => b.set_input_slopes(slopes, self.time_s),
            Backend::V3(b) => {
                b.set_input_slopes(slopes);
                Ok(())
            }
        }
    }

    /// Advances the FMU by `step_s` (s) from the current communication
    /// point (`fmi2DoStep` or `fmi3DoStep`).
    pub fn do_step(&mut self, step_s: f64) -> Result<(), CallError> {
        match &mut self.backend {
            Backend::V2(b) => b.do_step(self.time_s, step_s)?,
            Backend::V3(b) => b.do_step(self.time_s, step_s)?,
        }
        self.time_s += step_s;
        Ok(())
    }

    /// Reads 64-bit float variables by value reference into `out`.
    pub fn get_reals(&mut self, vrs: &[u32], out: &mut [f64]) -> Result<(), CallError> {
        assert_eq!(vrs.len(), out.len(), "one value per value reference");
        match &mut self.backend {
            Backend::V2(b) => b.get_reals(vrs, out, self.time_s),
            Backend::V3(b) => b.get_float64(vrs, out, self.time_s),
        }
    }
}

/// Text of a C string from the FMU (empty for null).
///
/// # Safety
/// `p` is null or a NUL-terminated string (FMI 2.0 2.1.5; FMI 3.0 alike).
unsafe fn c_text(p: *const std::ffi::c_char) -> String {
    if p.is_null() {
        String::new()
    } else {
        // SAFETY: see the function's contract.
        unsafe { std::ffi::CStr::from_ptr(p) }
            .to_string_lossy()
            .into_owned()
    }
}

/// A C string of `s` (NULs dropped: FMI strings cannot hold them).
fn c_string(s: &str) -> std::ffi::CString {
    std::ffi::CString::new(s.replace('\0', "")).unwrap_or_default()
}
