//! What `roadvib check` says of the FMU vehicles of a scenario: the FMU's
//! inputs and outputs with the ones the mapping uses, and the static loads
//! found by letting it settle on a flat road.

use super::WheelInput;
use super::driver::settle_static_loads;
use crate::scenario::{Scenario, VehicleModel};
use serde_json::{Value, json};

/// One entry per distinct FMU vehicle of `scn` (the same FMU with the same
/// mapping in several passes is settled once), and the errors met: an FMU
/// that cannot be loaded or does not settle. Loads and steps each FMU in
/// this process, at the scenario's window.
pub fn fmu_vehicles(scn: &Scenario) -> (Vec<Value>, Vec<String>) {
    let mut seen = Vec::new();
    let mut out = Vec::new();
    let mut errors = Vec::new();
    let dt = scn.file.simulation.window_s;
    for pass in &scn.file.passes {
        for pv in &pass.vehicles {
            let VehicleModel::Fmu(fv) = scn.model(pv) else {
                continue;
            };
            let key = (
                pv.fmu.clone(),
                serde_json::to_string(&pv.fmu_axles).unwrap_or_default(),
                serde_json::to_string(&pv.parameters).unwrap_or_default(),
                pv.force_sign,
            );
            if seen.contains(&key) {
                continue;
            }
            seen.push(key);
            let name = scn.vehicle_name(pv);
            let vars = |c: fmu::Causality| -> Vec<Value> {
                fv.description
                    .with_causality(c)
                    .map(|v| {
                        json!({"name": v.name, "type": v.type_name, "unit": v.unit,
                               "start": v.start, "description": v.description})
                    })
                    .collect()
            };
            let wheels: Vec<Value> = fv
                .wheels
                .iter()
                .map(|w| {
                    let (takes, wheel_z) = match &w.input_kind {
                        WheelInput::RoadHeight => ("road_height", None),
                        WheelInput::TyreDeflection { wheel_z } => {
                            ("tyre_deflection", Some(wheel_z.0.clone()))
                        }
                    };
                    json!({"axle": fv.axle_names[w.geometry.axle], "side": w.geometry.side,
                           "x_offset_m": w.geometry.x_offset_m, "y_offset_m": w.geometry.y_offset_m,
                           "input": w.input.0, "input_takes": takes, "wheel_z_output": wheel_z,
                           "force_output": w.force_output.0})
                })
                .collect();
            let (statics, static_axles, settle) = match settle_static_loads(&fv, dt) {
                Ok((loads, t)) => {
                    let mut axles = vec![0.0; fv.axle_names.len()];
                    for (w, l) in fv.wheels.iter().zip(&loads) {
                        axles[w.geometry.axle] += l;
                    }
                    (json!(loads), json!(axles), json!(t))
                }
                Err(e) => {
                    errors.push(format!(
                        "pass {:?}: FMU vehicle {name:?} ({}): {e}",
                        pass.name,
                        fv.path.display()
                    ));
                    (Value::Null, Value::Null, Value::Null)
                }
            };
            out.push(json!({
                "name": name, "fmu": fv.path.display().to_string(),
                "model_name": fv.description.model_name, "fmi_version": fv.description.fmi_version,
                "can_interpolate_inputs": fv.description.co_simulation.can_interpolate_inputs,
                "provides_intermediate_update": fv.description.co_simulation.provides_intermediate_update,
                "inputs": vars(fmu::Causality::Input), "outputs": vars(fmu::Causality::Output),
                "parameters": vars(fmu::Causality::Parameter),
                "wheels": wheels, "axles": fv.axle_names,
                "static_wheel_loads_n": statics, "static_axle_loads_n": static_axles,
                "settle_s": settle,
            }));
        }
    }
    (out, errors)
}
