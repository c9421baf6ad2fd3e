//! What an external vehicle program (`command = [...]` in `[[pass.vehicle]]`)
//! is given: its environment, the placeholders of its arguments, and the road
//! file `<out>/<pass>/road.<name>.csv` with the road under each of its wheels
//! at every window boundary, from the built-in vehicle's own wheel paths
//! (`vehicle::sim::WheelPaths`) so that an outside model sees exactly the
//! same road.

use crate::run::passes::{duration_of, pass_input};
use crate::scenario::{PassSpec, PassVehicleSpec, Scenario};
use std::path::{Path, PathBuf};
use vehicle::ContactLaw;
use vehicle::sim::{PassDriver, WheelPaths};

/// What the orchestrator knows about the run when it starts a vehicle.
#[derive(Debug, Clone)]
pub struct RunFacts<'a> {
    /// The run token: it names every shared-memory service of this run, so
    /// that two runs on one machine never meet, and it starts with the
    /// orchestrator's process id in hex (how a later run finds a stale one).
    pub token: &'a str,
    /// The run folder, still under its temporary name while the run lasts
    /// (`io::output_dir`); the vehicle's road file and log go below it.
    pub out: &'a Path,
    /// The scenario file as given on the command line.
    pub scenario: &'a Path,
    /// The soil server of the run.
    pub soil: SoilServer,
}

/// How an outside vehicle finds the soil server and tells that it is alive.
#[derive(Debug, Clone, Copy)]
pub struct SoilServer {
    /// iceoryx2 node id (`UniqueNodeId::value`).
    pub node_id: u128,
    /// Process id, for a binding that can watch processes but not iceoryx2
    /// nodes.
    pub pid: u32,
}

/// One external vehicle of one pass: its environment (names and values)
/// and the road file it was given.
#[derive(Debug, Clone)]
pub struct ExternalVehicle {
    /// `ROADVIB_*` variables, in a fixed order.
    pub env: Vec<(String, String)>,
    /// `<out>/<pass>/road.<name>.csv`.
    pub road_file: PathBuf,
}

/// Why an external vehicle could not be prepared.
#[derive(Debug, thiserror::Error)]
pub enum ExternalError {
    /// The vehicle has a `command` but no vehicle `file` to play.
    #[error("vehicle {vehicle} (pass {pass}): `command` needs a vehicle `file`")]
    NoFile {
        /// The vehicle.
        vehicle: String,
        /// The pass.
        pass: String,
    },
    /// The vehicle's model does not fit the pass.
    #[error("vehicle {vehicle} (pass {pass}): model: {source}")]
    Model {
        /// The vehicle.
        vehicle: String,
        /// The pass.
        pass: String,
        /// The model's reason.
        source: vehicle::sim::SimError,
    },
    /// The pass folder could not be created.
    #[error("vehicle {vehicle} (pass {pass}): {}: {source}", path.display())]
    Dir {
        /// The vehicle.
        vehicle: String,
        /// The pass.
        pass: String,
        /// The folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The road file could not be written.
    #[error("vehicle {vehicle} (pass {pass}): {}: {source}", path.display())]
    RoadFile {
        /// The vehicle.
        vehicle: String,
        /// The pass.
        pass: String,
        /// The road file.
        path: PathBuf,
        /// The CSV writer's reason.
        source: csv::Error,
    },
}

/// Number of windows of `pass`: its duration over the window length,
/// rounded, as the built-in vehicle steps.
pub fn windows_of(scn: &Scenario, pass: &PassSpec) -> usize {
    (duration_of(scn, pass) / scn.file.simulation.window_s).round() as usize
}

/// Writes the road file of vehicle `v` of pass `p` and returns its
/// environment. The placeholders of the command's arguments are the same
/// values ([`placeholders`]).
pub fn prepare(
    scn: &Scenario,
    p: usize,
    v: usize,
    id: u32,
    facts: &RunFacts<'_>,
) -> Result<ExternalVehicle, ExternalError> {
    let pass = &scn.file.passes[p];
    let pv = &pass.vehicles[v];
    let name = scn.vehicle_name(pv);
    // An external program plays a vehicle file's vehicle: the scenario
    // refuses `command` beside `fmu`, and one of `file` and `fmu` is given.
    let (Some(model), Some(file)) = (scn.builtin(pv), pv.file.as_ref()) else {
        return Err(ExternalError::NoFile {
            vehicle: name,
            pass: pass.name.clone(),
        });
    };
    let input = pass_input(scn, pass, pv);
    let road = scn.road_of(pass);
    // The built-in vehicle's driver: the same checks of the model and the
    // pass, and the same wheel paths.
    let driver = PassDriver::new(model, road, &input).map_err(|source| ExternalError::Model {
        vehicle: name.clone(),
        pass: pass.name.clone(),
        source,
    })?;
    let windows = windows_of(scn, pass);
    let dir = facts.out.join(&pass.name);
    std::fs::create_dir_all(&dir).map_err(|source| ExternalError::Dir {
        vehicle: name.clone(),
        pass: pass.name.clone(),
        path: dir.clone(),
        source,
    })?;
    let road_file = dir.join(format!("road.{name}.csv"));
    write_road_file(
        &road_file,
        driver.paths(),
        road,
        windows,
        scn.file.simulation.window_s,
    )
    .map_err(|source| ExternalError::RoadFile {
        vehicle: name.clone(),
        pass: pass.name.clone(),
        path: road_file.clone(),
        source,
    })?;

    let sim = &scn.file.simulation;
    let axles: Vec<String> = model
        .wheels()
        .iter()
        .map(|w| (w.axle + 1).to_string())
        .collect();
    let vehicle_file = scn.path.parent().unwrap_or(Path::new(".")).join(file);
    let mut env: Vec<(String, String)> = placeholders(scn, p, v, id, facts)
        .into_iter()
        .filter_map(|(k, val)| env_name(k).map(|n| (n.to_string(), val)))
        .collect();
    let more = [
        ("ROADVIB_WINDOW_S", sim.window_s.to_string()),
        ("ROADVIB_WINDOWS", windows.to_string()),
        ("ROADVIB_VEHICLE_FILE", vehicle_file.display().to_string()),
        ("ROADVIB_N_WHEELS", model.wheels().len().to_string()),
        ("ROADVIB_WHEEL_AXLES", axles.join(",")),
        ("ROADVIB_COUPLING", pass.coupling.as_str().to_string()),
        ("ROADVIB_CONTACT", contact_name(input.contact).to_string()),
        ("ROADVIB_SOIL_LOAD", sim.soil_load.as_str().to_string()),
        ("ROADVIB_STATIC_RAMP_S", sim.static_ramp_s.to_string()),
        ("ROADVIB_ROAD_FILE", road_file.display().to_string()),
        ("ROADVIB_SOIL_NODE_ID", facts.soil.node_id.to_string()),
        ("ROADVIB_SOIL_NODE_NAME", "roadvib-soil".to_string()),
        ("ROADVIB_SOIL_PID", facts.soil.pid.to_string()),
    ];
    env.extend(more.into_iter().map(|(k, val)| (k.to_string(), val)));
    Ok(ExternalVehicle { env, road_file })
}

/// The placeholders of a command's arguments (`{run}` is replaced by the
/// token, ...), in the order they are replaced.
pub fn placeholders(
    scn: &Scenario,
    p: usize,
    v: usize,
    id: u32,
    facts: &RunFacts<'_>,
) -> Vec<(&'static str, String)> {
    let pass = &scn.file.passes[p];
    let pv: &PassVehicleSpec = &pass.vehicles[v];
    vec![
        ("run", facts.token.to_string()),
        ("pass", p.to_string()),
        ("pass_name", pass.name.clone()),
        ("vehicle", v.to_string()),
        ("vehicle_name", scn.vehicle_name(pv)),
        ("id", id.to_string()),
        ("out", facts.out.display().to_string()),
        ("scenario", facts.scenario.display().to_string()),
    ]
}

/// The environment variable of a placeholder.
fn env_name(placeholder: &str) -> Option<&'static str> {
    Some(match placeholder {
        "run" => "ROADVIB_RUN_TOKEN",
        "pass" => "ROADVIB_PASS_INDEX",
        "pass_name" => "ROADVIB_PASS_NAME",
        "vehicle" => "ROADVIB_VEHICLE_INDEX",
        "vehicle_name" => "ROADVIB_VEHICLE_NAME",
        "id" => "ROADVIB_VEHICLE_ID",
        "out" => "ROADVIB_OUT",
        "scenario" => "ROADVIB_SCENARIO",
        _ => return None,
    })
}

fn contact_name(c: ContactLaw) -> &'static str {
    match c {
        ContactLaw::Linear => "linear",
        ContactLaw::Unilateral => "unilateral",
    }
}

/// Writes `time_s`, then per wheel `wheel<i>_x_m`, `wheel<i>_y_m`,
/// `wheel<i>_road_m` (i = 1.., the vehicle file's wheel order) at
/// `t = k * window_s`, k = 0..=windows. Numbers are written with the
/// shortest text that reads back to the same f64, so a reader gets the
/// built-in vehicle's values bit for bit.
fn write_road_file(
    path: &Path,
    paths: &WheelPaths,
    road: &vehicle::road::Road,
    windows: usize,
    window_s: f64,
) -> Result<(), csv::Error> {
    let mut w = csv::Writer::from_path(path)?;
    let n = paths.wheel_count();
    let mut header = vec!["time_s".to_string()];
    for i in 1..=n {
        header.extend([
            format!("wheel{i}_x_m"),
            format!("wheel{i}_y_m"),
            format!("wheel{i}_road_m"),
        ]);
    }
    w.write_record(&header)?;
    let mut row = Vec::with_capacity(1 + 3 * n);
    for k in 0..=windows {
        // The built-in vehicle's time of window k (PassDriver::time_s).
        let t = k as f64 * window_s;
        row.clear();
        row.push(t.to_string());
        for wheel in 0..n {
            row.push(paths.x_m(wheel).to_string());
            row.push(paths.y_m(wheel, t).to_string());
            row.push(paths.road_height_m(road, wheel, t).to_string());
        }
        w.write_record(&row)?;
    }
    w.flush()?;
    Ok(())
}
