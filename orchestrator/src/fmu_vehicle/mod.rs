//! Vehicles played by an FMI 2.0 or 3.0 co-simulation FMU (`[[pass.vehicle]]
//! fmu = "model.fmu"`): the mapping of the scenario (which FMU input takes the
//! road height, or the tyre deflection, of each wheel, which output gives its
//! tyre force, where the wheels are), checked against the FMU's
//! `modelDescription.xml`; the driver
//! that steps the FMU window by window; the static loads found by letting it
//! settle on a flat road.
//!
//! The FMU's own library is loaded only by the process that steps it (the
//! vehicle process of a co-simulated pass), so a crash inside it ends that
//! process and fails its pass only.

pub mod driver;
mod mapping;
pub mod report;
pub mod simulate;
mod unit;

pub use driver::{FmuDriver, SettleError, settle_static_loads};
pub use mapping::{MappingError, build};

use fmu::ModelDescription;
use serde::{Deserialize, Serialize};
use vehicle::WheelGeometry;

/// One axle of an FMU vehicle (`[[pass.vehicle.axle]]`), front first: its
/// place on the vehicle and the FMU variables of its wheels.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct FmuAxleSpec {
    /// Axle name in outputs (default `axle<k>`, k = 1 front).
    #[serde(default)]
    pub name: Option<String>,
    /// Longitudinal offset from the vehicle's reference point (its centre of
    /// gravity for the built-in models), m, positive ahead.
    #[serde(default)]
    pub cg_offset_m: f64,
    /// Track width, m: two wheels at `-track/2` (left) and `+track/2`
    /// (right); 0 for one wheel on the vehicle's centre line.
    pub track_m: f64,
    /// The FMU inputs (64-bit float, causality input) that take the road
    /// height under each wheel, m, z up: left then right (one name when
    /// `track_m = 0`). One of `road_inputs` and `tyre_deflection_inputs`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub road_inputs: Vec<String>,
    /// The FMU inputs that take the tyre deflection of each wheel instead,
    /// m, positive compressing the tyre: the road height under the wheel
    /// less the wheel's height read from `wheel_z_outputs` (see
    /// [`WheelInput::TyreDeflection`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub tyre_deflection_inputs: Vec<String>,
    /// With `tyre_deflection_inputs`: the FMU outputs that give the height
    /// of each wheel, m, z up, in the FMU's own datum (see
    /// [`WheelInput::TyreDeflection`]). Two wheels may share one output (a
    /// rigid axle's centre).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wheel_z_outputs: Vec<String>,
    /// The FMU outputs (64-bit float, causality output) that give the
    /// vertical tyre force of each wheel, N (static plus dynamic), in the
    /// same order.
    pub force_outputs: Vec<String>,
}

/// What a wheel's FMU input takes.
#[derive(Debug, Clone, PartialEq)]
pub enum WheelInput {
    /// The road height under the wheel, m, z up (physics.md section 2),
    /// plus the ground's vertical displacement there in two-way coupling.
    RoadHeight,
    /// The tyre deflection, m, positive when the tyre is compressed:
    /// `delta = h - z_w`, with `h` the road height under the wheel as for
    /// `RoadHeight` and `z_w` the wheel's height (m, z up) read from this
    /// output (name, value reference) at the same communication point. `z_w`
    /// is in the FMU's own datum: with `z_w = 0` where the unloaded tyre
    /// touches a road at height 0, `delta` is the whole deflection (its
    /// static part included); with `z_w` from static equilibrium, it is the
    /// dynamic part only.
    TyreDeflection {
        /// The wheel height output.
        wheel_z: (String, u32),
    },
}

/// The sign convention of the FMU's force outputs.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum ForceSign {
    /// Positive when the tyre pushes the road down (roadvib's own
    /// convention; the force of the road on the tyre, z up). Default.
    #[default]
    Down,
    /// Positive up on the road (the tyre's force on the road, z up): roadvib
    /// negates it.
    Up,
}

impl ForceSign {
    /// The tyre force in roadvib's convention (N, `>= 0` pushes the road
    /// down) from the FMU's output value: the one place where the FMU's
    /// sign is converted.
    pub fn to_roadvib_n(self, output: f64) -> f64 {
        match self {
            ForceSign::Down => output,
            ForceSign::Up => -output,
        }
    }
}

/// One wheel of an FMU vehicle: where it is and its FMU variables.
#[derive(Debug, Clone, PartialEq)]
pub struct FmuWheel {
    /// Position on the vehicle.
    pub geometry: WheelGeometry,
    /// Input variable and its value reference.
    pub input: (String, u32),
    /// What the input takes.
    pub input_kind: WheelInput,
    /// Output variable (tyre force, N) and its value reference.
    pub force_output: (String, u32),
}

/// An FMU vehicle checked against its model description.
#[derive(Debug, Clone)]
pub struct FmuVehicle {
    /// The FMU file (as resolved against the scenario's folder).
    pub path: std::path::PathBuf,
    /// Its model description.
    pub description: ModelDescription,
    /// Axle names, front first.
    pub axle_names: Vec<String>,
    /// Wheels, axle by axle, left before right.
    pub wheels: Vec<FmuWheel>,
    /// Real parameters to set before initialisation, by name.
    pub parameters: Vec<(String, f64)>,
    /// Sign of the force outputs.
    pub force_sign: ForceSign,
}

impl FmuVehicle {
    /// Wheel geometry, one entry per wheel.
    pub fn geometry(&self) -> Vec<WheelGeometry> {
        self.wheels.iter().map(|w| w.geometry).collect()
    }
}
