//! The mapping of an FMU vehicle checked against its model description:
//! the axles' places, which FMU variable each wheel takes and gives, and
//! the parameters, with a message naming the key, the value and what is
//! allowed when they do not fit.

use super::{FmuAxleSpec, FmuVehicle, FmuWheel, ForceSign, WheelInput};
use fmu::{Causality, ModelDescription};
use std::collections::BTreeMap;
use vehicle::{Side, WheelGeometry};

/// Why the mapping of an FMU vehicle does not fit its FMU; every message
/// names the key (its path in the scenario), the value and what is allowed.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum MappingError {
    /// No `[[pass.vehicle.axle]]`.
    #[error(
        "key `{key}.axle`: an FMU vehicle needs at least one `[[pass.vehicle.axle]]` (its wheels' places and FMU variables)"
    )]
    NoAxle {
        /// The vehicle's key.
        key: String,
    },
    /// More than eight axles.
    #[error("key `{key}.axle`: {axles} axles; at most 8")]
    TooManyAxles {
        /// The vehicle's key.
        key: String,
        /// Its axles.
        axles: usize,
    },
    /// More wheels than a window request holds.
    #[error(
        "key `{key}.axle`: {wheels} wheels; at most {}",
        protocol::wire::MAX_WHEELS
    )]
    TooManyWheels {
        /// The vehicle's key.
        key: String,
        /// Its wheels.
        wheels: usize,
    },
    /// A name the FMU has no variable of.
    #[error(
        "key `{key}` = {name:?}: the FMU has no variable of that name (its {float} {want}s: {names})"
    )]
    NoVariable {
        /// The key.
        key: String,
        /// The name given.
        name: String,
        /// The FMU's word for a 64-bit float (`Real`, `Float64`).
        float: &'static str,
        /// The causality needed.
        want: &'static str,
        /// The FMU's variables of that causality.
        names: String,
    },
    /// A variable of another type, shape or causality than needed.
    #[error(transparent)]
    WrongVariable(Box<WrongVariable>),
    /// An axle's `cg_offset_m` beyond 30 m.
    #[error("key `{key}.cg_offset_m` = {value}: must be from -30 to 30 m")]
    CgOffset {
        /// The axle's key.
        key: String,
        /// The value.
        value: f64,
    },
    /// Axles not listed front first.
    #[error(
        "key `{key}.cg_offset_m` = {value}: axles are listed front first, so it must be at most the previous axle's {previous}"
    )]
    AxleOrder {
        /// The axle's key.
        key: String,
        /// The value.
        value: f64,
        /// The previous axle's.
        previous: f64,
    },
    /// An axle's `track_m` outside 0..=5 m.
    #[error(
        "key `{key}.track_m` = {value}: must be from 0 to 5 m (0: one wheel on the centre line)"
    )]
    Track {
        /// The axle's key.
        key: String,
        /// The value.
        value: f64,
    },
    /// Both kinds of wheel inputs.
    #[error(
        "key `{key}`: give either `road_inputs` (the FMU takes the road height under each wheel) or `tyre_deflection_inputs` (it takes each tyre's deflection), not both"
    )]
    BothInputs {
        /// The axle's key.
        key: String,
    },
    /// Neither kind of wheel inputs.
    #[error(
        "key `{key}`: missing `road_inputs` (the FMU inputs that take the road height under each wheel) or `tyre_deflection_inputs` (the FMU inputs that take each tyre's deflection, with `wheel_z_outputs`)"
    )]
    NoInputs {
        /// The axle's key.
        key: String,
    },
    /// `wheel_z_outputs` beside `road_inputs`.
    #[error(
        "key `{key}.wheel_z_outputs`: only used with `tyre_deflection_inputs` (roadvib computes the deflection from the wheel heights); with `road_inputs` leave it out"
    )]
    UnusedWheelZ {
        /// The axle's key.
        key: String,
    },
    /// Not one name per wheel of the axle.
    #[error(
        "key `{key}.{field}` has {got} name(s): an axle with track_m = {track_m} has {wheels} wheel(s), so {wheels} name(s) ({})",
        if *wheels == 2 { "left, right" } else { "the centre wheel" }
    )]
    NameCount {
        /// The axle's key.
        key: String,
        /// The list.
        field: &'static str,
        /// Its names.
        got: usize,
        /// The axle's track, m.
        track_m: f64,
        /// Its wheels.
        wheels: usize,
    },
    /// One FMU input for two wheels.
    #[error(
        "key `{key}` = {input:?}: already the input of `{first}` (each wheel needs its own input)"
    )]
    SharedInput {
        /// The key.
        key: String,
        /// The input.
        input: String,
        /// The key that has it first.
        first: String,
    },
    /// A parameter value that is not a finite number.
    #[error("key `{key}` = {value}: must be a finite number")]
    NotFinite {
        /// The parameter's key.
        key: String,
        /// The value.
        value: f64,
    },
}

/// A variable of another type, shape or causality than its key needs.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
#[error(
    "key `{key}` = {name:?}: the FMU's variable is {article}{type_name} with causality {found:?}; a scalar {float} with causality {want:?} is needed (its {float} {want}s: {names})"
)]
pub struct WrongVariable {
    /// The key.
    pub key: String,
    /// The name given.
    pub name: String,
    /// `a ` or `an array of `.
    pub article: &'static str,
    /// The variable's type.
    pub type_name: String,
    /// Its causality.
    pub found: &'static str,
    /// The FMU's word for a 64-bit float.
    pub float: &'static str,
    /// The causality needed.
    pub want: &'static str,
    /// The FMU's variables of that causality.
    pub names: String,
}

fn list(vars: Vec<&str>) -> String {
    if vars.is_empty() {
        "none".into()
    } else {
        vars.join(", ")
    }
}

/// Checks the mapping of a pass vehicle (`key` is its key path, e.g.
/// `pass[0].vehicle[1]`) against `description`: every named input and
/// output exists with its causality as a scalar 64-bit float (`Real` in FMI
/// 2.0, `Float64` in 3.0), every parameter is such a parameter, each axle
/// maps either road heights or tyre deflections (with the wheel heights
/// these need), the geometry is in range. The message names the key, the
/// value and what is allowed.
pub fn build(
    key: &str,
    path: &std::path::Path,
    description: &ModelDescription,
    axles: &[FmuAxleSpec],
    parameters: &BTreeMap<String, f64>,
    force_sign: ForceSign,
) -> Result<FmuVehicle, MappingError> {
    if axles.is_empty() {
        return Err(MappingError::NoAxle { key: key.into() });
    }
    if axles.len() > 8 {
        return Err(MappingError::TooManyAxles {
            key: key.into(),
            axles: axles.len(),
        });
    }
    let vars = Variables::of(description);
    let mut wheels = Vec::new();
    let mut axle_names = Vec::new();
    let mut used = BTreeMap::new();
    for (a, ax) in axles.iter().enumerate() {
        let ak = format!("{key}.axle[{a}]");
        let inputs = axle_inputs(&ak, ax)?;
        if a > 0 && ax.cg_offset_m > axles[a - 1].cg_offset_m {
            return Err(MappingError::AxleOrder {
                key: ak,
                value: ax.cg_offset_m,
                previous: axles[a - 1].cg_offset_m,
            });
        }
        let name = ax.name.clone().unwrap_or_else(|| format!("axle{}", a + 1));
        axle_names.push(name);
        map_wheels(&vars, (&ak, a, ax), &inputs, &mut used, &mut wheels)?;
    }
    if wheels.len() > protocol::wire::MAX_WHEELS {
        return Err(MappingError::TooManyWheels {
            key: key.into(),
            wheels: wheels.len(),
        });
    }
    let parameters = map_parameters(&vars, key, parameters)?;
    Ok(FmuVehicle {
        path: path.to_path_buf(),
        description: description.clone(),
        axle_names,
        wheels,
        parameters,
        force_sign,
    })
}

/// The variables of a model description, looked up by name for a key.
struct Variables<'a> {
    description: &'a ModelDescription,
    /// `Real` in FMI 2.0, `Float64` in FMI 3.0: the messages use the FMU's word.
    float: &'static str,
}

impl<'a> Variables<'a> {
    /// The variables of `description`.
    fn of(description: &'a ModelDescription) -> Self {
        Self {
            description,
            float: description.version.float64_name(),
        }
    }

    /// The names of the scalar 64-bit floats of causality `c`.
    fn names_of(&self, c: Causality) -> Vec<&'a str> {
        self.description
            .with_causality(c)
            .filter(|v| v.is_scalar_float64())
            .map(|v| v.name.as_str())
            .collect()
    }

    /// The value reference of the scalar 64-bit float `name` of causality
    /// `want`, named by key `k`.
    fn find(&self, k: String, name: &str, want: Causality) -> Result<u32, MappingError> {
        let float = self.float;
        match self.description.variable(name) {
            None => Err(MappingError::NoVariable {
                key: k,
                name: name.into(),
                float,
                want: want.as_str(),
                names: list(self.names_of(want)),
            }),
            Some(v) if v.causality != want || !v.is_scalar_float64() => {
                Err(MappingError::WrongVariable(Box::new(WrongVariable {
                    key: k,
                    name: name.into(),
                    article: if v.array { "an array of " } else { "a " },
                    type_name: v.type_name.clone(),
                    found: v.causality.as_str(),
                    float,
                    want: want.as_str(),
                    names: list(self.names_of(want)),
                })))
            }
            Some(v) => Ok(v.value_reference),
        }
    }
}

/// What one axle's wheels take: the number of wheels and which list of
/// input names, road heights or tyre deflections.
struct AxleInputs<'a> {
    /// 2 wheels, or 1 on the centre line (`track_m = 0`).
    wheels: usize,
    /// The inputs take tyre deflections (with the wheel heights these need).
    deflection: bool,
    /// The key of the input names.
    field: &'static str,
    /// One input name per wheel.
    names: &'a [String],
}

/// Checks an axle's geometry (m) and its lists of names (one per wheel)
/// and says what its wheels take; `ak` is the axle's key.
fn axle_inputs<'a>(ak: &str, ax: &'a FmuAxleSpec) -> Result<AxleInputs<'a>, MappingError> {
    if !(ax.cg_offset_m.is_finite() && ax.cg_offset_m.abs() <= 30.0) {
        return Err(MappingError::CgOffset {
            key: ak.into(),
            value: ax.cg_offset_m,
        });
    }
    if !(ax.track_m.is_finite() && (0.0..=5.0).contains(&ax.track_m)) {
        return Err(MappingError::Track {
            key: ak.into(),
            value: ax.track_m,
        });
    }
    let n = if ax.track_m > 0.0 { 2 } else { 1 };
    let deflection = match (
        ax.road_inputs.is_empty(),
        ax.tyre_deflection_inputs.is_empty(),
    ) {
        (false, true) => false,
        (true, false) => true,
        (false, false) => {
            return Err(MappingError::BothInputs { key: ak.into() });
        }
        (true, true) => {
            return Err(MappingError::NoInputs { key: ak.into() });
        }
    };
    if !deflection && !ax.wheel_z_outputs.is_empty() {
        return Err(MappingError::UnusedWheelZ { key: ak.into() });
    }
    let (input_field, inputs) = if deflection {
        ("tyre_deflection_inputs", &ax.tyre_deflection_inputs)
    } else {
        ("road_inputs", &ax.road_inputs)
    };
    let mut counts = vec![
        (input_field, inputs.len()),
        ("force_outputs", ax.force_outputs.len()),
    ];
    if deflection {
        counts.push(("wheel_z_outputs", ax.wheel_z_outputs.len()));
    }
    for (field, got) in counts {
        if got != n {
            return Err(MappingError::NameCount {
                key: ak.into(),
                field,
                got,
                track_m: ax.track_m,
                wheels: n,
            });
        }
    }
    Ok(AxleInputs {
        wheels: n,
        deflection,
        field: input_field,
        names: inputs,
    })
}

/// The wheels of axle `a` (key `ak`): their places (m) and FMU variables,
/// each input used by one wheel only (`used`: input name to its key).
fn map_wheels(
    vars: &Variables,
    (ak, a, ax): (&str, usize, &FmuAxleSpec),
    inputs: &AxleInputs,
    used: &mut BTreeMap<String, String>,
    wheels: &mut Vec<FmuWheel>,
) -> Result<(), MappingError> {
    let (n, input_field) = (inputs.wheels, inputs.field);
    // The counts were checked: `inputs` has `n` names.
    for (w, input) in inputs.names.iter().enumerate() {
        let ik = format!("{ak}.{input_field}[{w}]");
        let ok = format!("{ak}.force_outputs[{w}]");
        let output = &ax.force_outputs[w];
        let ivr = vars.find(ik.clone(), input, Causality::Input)?;
        let ovr = vars.find(ok.clone(), output, Causality::Output)?;
        if let Some(first) = used.insert(input.clone(), ik.clone()) {
            return Err(MappingError::SharedInput {
                key: ik,
                input: input.clone(),
                first,
            });
        }
        let input_kind = if inputs.deflection {
            let zk = format!("{ak}.wheel_z_outputs[{w}]");
            let z = &ax.wheel_z_outputs[w];
            let zvr = vars.find(zk, z, Causality::Output)?;
            WheelInput::TyreDeflection {
                wheel_z: (z.clone(), zvr),
            }
        } else {
            WheelInput::RoadHeight
        };
        let (side, x) = match (n, w) {
            (1, _) => (Side::Left, 0.0),
            (_, 0) => (Side::Left, -0.5 * ax.track_m),
            _ => (Side::Right, 0.5 * ax.track_m),
        };
        wheels.push(FmuWheel {
            geometry: WheelGeometry {
                axle: a,
                x_offset_m: x,
                y_offset_m: ax.cg_offset_m,
                side,
            },
            input: (input.clone(), ivr),
            input_kind,
            force_output: (output.clone(), ovr),
        });
    }
    Ok(())
}

/// The parameters given, each a finite value of a parameter of the FMU.
fn map_parameters(
    vars: &Variables,
    key: &str,
    parameters: &BTreeMap<String, f64>,
) -> Result<Vec<(String, f64)>, MappingError> {
    let mut params = Vec::new();
    for (name, &value) in parameters {
        let pk = format!("{key}.parameters.{name}");
        if !value.is_finite() {
            return Err(MappingError::NotFinite { key: pk, value });
        }
        vars.find(pk, name, Causality::Parameter)?;
        params.push((name.clone(), value));
    }
    Ok(params)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_wrong_name_count_names_the_key_the_count_and_the_wheels() {
        let e = MappingError::NameCount {
            key: "pass[0].vehicle[0].axle[1]".into(),
            field: "force_outputs",
            got: 1,
            track_m: 1.8,
            wheels: 2,
        };
        assert_eq!(
            e.to_string(),
            "key `pass[0].vehicle[0].axle[1].force_outputs` has 1 name(s): an axle with track_m = 1.8 has 2 wheel(s), so 2 name(s) (left, right)"
        );
    }
}
