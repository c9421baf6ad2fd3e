//! Thin-layer method (TLM) for horizontally layered ground (Lysmer & Waas
//! 1972; Kausel 1981, Kausel & Peek 1982): modes, dispersion curves, surface
//! Green's functions of a vertical point load and receiver velocities under
//! moving wheel loads.
//!
//! # Conventions
//!
//! * Time factor `exp(i omega t)`; plane waves `exp(i (omega t - k x))`;
//!   outgoing cylindrical waves `H_n^(2)(k r)`; every wavenumber on the branch
//!   `Im k <= 0` (decaying away from the source).
//! * Causal constant-Q damping (Kjartansson 1979): `mu (1 + 2 i xi) (f /
//!   f_ref)^(2 gamma)`, the same factor on `lambda`, for `omega > 0`
//!   (negative frequencies by conjugate symmetry), with `tan(pi gamma) = 2
//!   xi` and `f_ref = ThinLayerOptions::damping_reference_hz`. The loss
//!   factor is `2 xi` at every frequency, as for hysteretic damping, and the
//!   moduli are the given ones at `f_ref`; the slow rise of the modulus with
//!   frequency is what makes the response causal (frequency-independent
//!   hysteretic damping `mu (1 + 2 i xi)` answers before the load acts, by
//!   about `2 xi / pi` of the response over the time since the load changed).
//!   `damping_reference_hz = None` selects the hysteretic model.
//! * Public results in the physics.md axes: z up; a load `P >= 0` pushes
//!   down. Internally depth is positive down.
//!
//! # Discretisation
//!
//! Each layer is cut into sublayers of thickness at most
//! `min(vs / (f * sublayers_per_wavelength), near_field_growth * (depth +
//! near_field_distance_m))` (the second term resolves the near field at
//! distances down to `near_field_distance_m`). The last layer (half-space)
//! is modelled over `max_depth_factor` of its shear wavelengths and then
//! closed by `pml_sublayers` perfectly matched discrete layers: ordinary
//! thin layers of complex thickness `h * pml_stretch` (de Oliveira Barbosa
//! & Kausel 2012), together `pml_depth_factor` shear wavelengths thick, on a
//! fixed base. See [`tlm`] for the matrices and the eigenproblem.
//!
//! Green's functions (vertical point load `P` at the origin, pushing down;
//! results per newton, z up, u_r positive away from the load):
//!
//! ```text
//! u_z(r) = (i/4) sum_j R_j H0^(2)(k_j r)
//! u_r(r) = (1/2 pi) sum_j (S_j / k_j^2) [1/r + (i pi/2) k_j H1^(2)(k_j r)]
//! ```
//!
//! with the residues `R_j`, `S_j` from the eigenvectors (see [`tlm`]).

mod engine;
mod ground;
pub mod hankel;
mod mesh;
pub mod moving;
pub mod tlm;

pub use engine::{
    LayeredCost, LayeredEngine, TRACK_JUMP_M, damping_ratio, frequency_grid, ground_of,
    layered_cost, rayleigh_speed, validate_layered,
};
pub use ground::{
    DispersionCurve, FrequencyResponse, LayeredGround, SurfaceGreen, SurfaceWaveMode, WaveType,
};
pub use moving::{
    MovingLoadOptions, WheelHistories, WheelHistory, receiver_velocities,
    receiver_velocities_cases, receiver_velocities_with,
};

use num_complex::Complex64;
use thiserror::Error;

/// Errors of the layered-ground engine.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum LayeredError {
    /// Bad input (key-like name, value, what is allowed).
    #[error("{what} = {value}: {expected}")]
    Input {
        /// What is wrong.
        what: String,
        /// The offending value.
        value: String,
        /// What is allowed.
        expected: String,
    },
    /// The eigen-solver failed.
    #[error("eigen-decomposition failed: {0}")]
    Eigen(String),
}

impl LayeredError {
    pub(crate) fn input(
        what: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Self::Input {
            what: what.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// Discretisation options of the thin-layer model.
#[derive(Debug, Clone, PartialEq)]
pub struct ThinLayerOptions {
    /// Sublayers per shear wavelength of each layer (default 14: about
    /// 0.35% Rayleigh phase-velocity error, linear sublayers err as (h/lambda)^2).
    pub sublayers_per_wavelength: f64,
    /// Smallest horizontal distance (m) at which the near field must be
    /// resolved (default 1.0): sublayers at depth z are at most
    /// `near_field_growth * (z + near_field_distance_m)` thick.
    pub near_field_distance_m: f64,
    /// Growth factor of the near-field grading (default 0.1): the
    /// sublayers are thinnest at the surface, where the loads' near field
    /// varies fastest in depth. Finer gradings converge PPV at the
    /// validation ground's receivers but cost more and, at very low
    /// frequencies, lose accuracy (`soil/PERFORMANCE.md`).
    pub near_field_growth: f64,
    /// Depth of the elastic part of the half-space modelled below the last
    /// interface, in half-space shear wavelengths (default 0.5).
    pub max_depth_factor: f64,
    /// Number of PML (PMDL) sublayers (default 10).
    pub pml_sublayers: usize,
    /// Real thickness of the PML, in half-space shear wavelengths
    /// (default 1.0).
    pub pml_depth_factor: f64,
    /// Complex stretch of the PML sublayer thickness, `alpha - i beta`
    /// (default 1 - 1.5 i; `Im < 0` absorbs for `exp(i omega t)`).
    pub pml_stretch: Complex64,
    /// Reference frequency (Hz) of the causal constant-Q damping: the
    /// moduli are the given ones, times `1 + 2 i xi`, at this frequency
    /// (default 10 Hz, the middle of the band of road-traffic vibration).
    /// `None`: frequency-independent hysteretic damping, which is not causal.
    pub damping_reference_hz: Option<f64>,
}

impl Default for ThinLayerOptions {
    fn default() -> Self {
        Self {
            sublayers_per_wavelength: 14.0,
            near_field_distance_m: 1.0,
            near_field_growth: 0.1,
            max_depth_factor: 0.5,
            pml_sublayers: 10,
            pml_depth_factor: 1.0,
            pml_stretch: Complex64::new(1.0, -1.5),
            damping_reference_hz: Some(10.0),
        }
    }
}

impl ThinLayerOptions {
    fn validate(&self) -> Result<(), LayeredError> {
        let pos = |name: &str, v: f64| {
            if v.is_finite() && v > 0.0 {
                Ok(())
            } else {
                Err(LayeredError::input(name, v, "must be a finite number > 0"))
            }
        };
        pos("sublayers_per_wavelength", self.sublayers_per_wavelength)?;
        pos("near_field_distance_m", self.near_field_distance_m)?;
        pos("near_field_growth", self.near_field_growth)?;
        pos("max_depth_factor", self.max_depth_factor)?;
        pos("pml_depth_factor", self.pml_depth_factor)?;
        if let Some(f) = self.damping_reference_hz {
            pos("damping_reference_hz", f)?;
        }
        if self.pml_sublayers == 0 {
            return Err(LayeredError::input("pml_sublayers", 0, "must be >= 1"));
        }
        if !(self.pml_stretch.re > 0.0 && self.pml_stretch.im < 0.0 && self.pml_stretch.is_finite())
        {
            return Err(LayeredError::input(
                "pml_stretch",
                self.pml_stretch,
                "must have Re > 0 and Im < 0",
            ));
        }
        Ok(())
    }
}
