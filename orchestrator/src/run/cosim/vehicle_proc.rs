//! `roadvib vehicle run`: one vehicle of one pass as its own process.
//!
//! It steps its ride model window by window, sends the wheel loads at each
//! window's start and end to the soil, and (two-way coupling) adds the
//! surface displacement the soil returns under each wheel to the road height
//! in the next window. At the end it writes its axle loads.

use crate::fmu_vehicle::FmuDriver;
use crate::fmu_vehicle::driver::{SettleError, StepError};
use crate::io::axle_loads::{self, AxleColumn, AxleLoads, WriteAxleLoadsError};
use crate::run::cosim::children::parent_alive;
use crate::run::passes::{duration_of, pass_input};
use crate::scenario::input::InputError;
use crate::scenario::{
    Coupling, PassSpec, PassVehicleSpec, Scenario, SimulationSpec, VehicleModel,
};
use protocol::transport::{
    AttachError, ConnectError, ExchangeError, RunConfig, RunConfigError, VehicleEndpoint,
    VehicleOptions,
};
use protocol::wire::{MAX_WHEELS, WheelForce};
use serde_json::json;
use std::path::{Path, PathBuf};
use std::time::Duration;
use thiserror::Error;
use vehicle::road::Road;
use vehicle::sim::{GroundLoad, PassDriver, PassInput, SimError, SoilDisplacementError};

/// Why a vehicle process stopped.
#[derive(Debug, Error)]
pub enum VehicleRunError {
    /// The scenario could not be read.
    #[error(transparent)]
    Scenario(#[from] InputError),
    /// `--pass` is not a pass of the scenario.
    #[error("vehicle run: --pass {pass}: the scenario has {passes} passes")]
    NoPass {
        /// The index given.
        pass: usize,
        /// The scenario's passes.
        passes: usize,
    },
    /// `--vehicle` is not a vehicle of the pass.
    #[error("vehicle run: --vehicle {vehicle}: pass {pass:?} has {vehicles} vehicles")]
    NoVehicle {
        /// The index given.
        vehicle: usize,
        /// The pass.
        pass: String,
        /// The pass's vehicles.
        vehicles: usize,
    },
    /// More wheels than a window request holds.
    #[error("vehicle {vehicle}: {wheels} wheels, at most {MAX_WHEELS}")]
    TooManyWheels {
        /// The vehicle.
        vehicle: String,
        /// Its wheels.
        wheels: usize,
    },
    /// `--run` is not a run token.
    #[error("vehicle run: --run {token}: {source}")]
    Token {
        /// The token given.
        token: String,
        /// Why it is refused.
        source: RunConfigError,
    },
    /// The vehicle failed while driving its pass.
    #[error("vehicle {vehicle} (pass {pass}): {failure}")]
    Vehicle {
        /// The vehicle.
        vehicle: String,
        /// The pass.
        pass: String,
        /// What failed (boxed: the error stays small on the happy path).
        #[source]
        failure: Box<VehicleFailure>,
    },
}

/// What failed in a vehicle process driving its pass.
#[derive(Debug, Error)]
pub enum VehicleFailure {
    /// The built-in model does not fit the pass.
    #[error("model: {0}")]
    Model(#[source] SimError),
    /// The FMU could not be loaded or settled.
    #[error("FMU: {0}")]
    Fmu(#[source] SettleError),
    /// The soil server could not be reached.
    #[error("connect: {0}")]
    Connect(#[source] ConnectError),
    /// The soil refused or did not answer the attach.
    #[error("attach: {0}")]
    Attach(#[source] AttachError),
    /// The orchestrator that started this process is gone.
    #[error("orchestrator: died; stopping")]
    OrchestratorDied,
    /// The vehicle's step of a window failed.
    #[error("window {window}: {source}")]
    Step {
        /// The window.
        window: usize,
        /// Why.
        source: WindowError,
    },
    /// The exchange of a window with the soil failed.
    #[error("window {window}: {source}")]
    Exchange {
        /// The window.
        window: usize,
        /// Why (an interrupt is [`ExchangeError::Interrupted`]).
        source: ExchangeError,
    },
    /// The detach at the end of the pass failed.
    #[error("detach: {0}")]
    Detach(#[source] ExchangeError),
    /// The pass folder or `vehicle.<name>.json` could not be written.
    #[error("{}: {source}", path.display())]
    Io {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// `axle_loads.<name>.csv` could not be written.
    #[error("axle loads: {0}")]
    AxleLoads(#[source] WriteAxleLoadsError),
}

/// How a failure of the vehicle becomes the process's error.
type Fail<'a> = &'a dyn Fn(VehicleFailure) -> VehicleRunError;

/// Runs vehicle `vehicle` (index in the pass) of pass `pass` (index) of
/// `scenario` against the soil of run `token` as vehicle id `id`; writes
/// `out/<pass>/axle_loads.<vehicle name>.csv` and `vehicle.<name>.json`.
pub fn run(
    scenario: &Path,
    token: &str,
    pass: usize,
    vehicle: usize,
    id: u32,
    out: &Path,
) -> Result<(), VehicleRunError> {
    let scn = Scenario::load(scenario)?;
    let (p, pv) = pass_vehicle(&scn, pass, vehicle)?;
    let model = scn.model(pv);
    let name = scn.vehicle_name(pv);
    let input = pass_input(&scn, p, pv);
    let fail = |failure: VehicleFailure| VehicleRunError::Vehicle {
        vehicle: name.clone(),
        pass: p.name.clone(),
        failure: Box::new(failure),
    };
    let mut driver = Driver::new(&model, &name, scn.road_of(p), &input, &fail)?;
    let n_wheels = driver.wheel_count();
    if n_wheels > MAX_WHEELS {
        return Err(VehicleRunError::TooManyWheels {
            vehicle: name.clone(),
            wheels: n_wheels,
        });
    }
    let run = RunConfig::new(token).map_err(|source| VehicleRunError::Token {
        token: token.to_string(),
        source,
    })?;
    let options = VehicleOptions {
        connect_timeout: Duration::from_secs(10),
        // A window of a large model takes long; a dead soil is still seen
        // within the liveness interval.
        reply_timeout: Duration::from_secs(600),
        ..VehicleOptions::default()
    };
    let mut ep = VehicleEndpoint::connect(&run, id, options)
        .map_err(|e| fail(VehicleFailure::Connect(e)))?;
    ep.attach(pass as u32, n_wheels as u32)
        .map_err(|e| fail(VehicleFailure::Attach(e)))?;
    let windows = (duration_of(&scn, p) / scn.file.simulation.window_s).round() as usize;
    let two_way = p.coupling == Coupling::TwoWay;
    let history = drive(
        &mut driver,
        &mut ep,
        windows,
        &scn.file.simulation,
        two_way,
        &fail,
    )?;
    ep.detach().map_err(|e| fail(VehicleFailure::Detach(e)))?;

    let io_fail = |path: &Path| {
        let path = path.to_path_buf();
        move |source| fail(VehicleFailure::Io { path, source })
    };
    let dir = out.join(&p.name);
    std::fs::create_dir_all(&dir).map_err(io_fail(&dir))?;
    let axle_of: Vec<usize> = scn.wheels(pv).iter().map(|w| w.axle).collect();
    let path = dir.join(axle_loads::part_file(&name));
    history
        .axle_loads(&name, &axle_of)
        .write(&path)
        .map_err(|e| fail(VehicleFailure::AxleLoads(e)))?;
    let mut static_axle_loads_n = vec![0.0; history.axle_count(&axle_of)];
    for (w, s) in driver.static_loads_n().iter().enumerate() {
        static_axle_loads_n[axle_of[w]] += s;
    }
    let (kind, contact) = match &model {
        VehicleModel::Builtin(v) => (v.model_kind().as_str(), json!(input.contact)),
        VehicleModel::Fmu(_) => ("fmu", json!("the FMU's own")),
    };
    let meta = json!({
        "name": name, "model": kind, "speed_kmh": pv.speed_kmh,
        "contact": contact, "coupling": p.coupling.as_str(), "windows": windows,
        "static_axle_loads_n": static_axle_loads_n,
    });
    let mpath = dir.join(format!("vehicle.{name}.json"));
    std::fs::write(&mpath, meta.to_string()).map_err(io_fail(&mpath))?;
    Ok(())
}

/// Pass `pass` and its vehicle `vehicle` (indices) of the scenario.
fn pass_vehicle(
    scn: &Scenario,
    pass: usize,
    vehicle: usize,
) -> Result<(&PassSpec, &PassVehicleSpec), VehicleRunError> {
    let p = scn.file.passes.get(pass).ok_or(VehicleRunError::NoPass {
        pass,
        passes: scn.file.passes.len(),
    })?;
    let pv = p
        .vehicles
        .get(vehicle)
        .ok_or_else(|| VehicleRunError::NoVehicle {
            vehicle,
            pass: p.name.clone(),
            vehicles: p.vehicles.len(),
        })?;
    Ok((p, pv))
}

/// The tyre forces of every wheel at every window boundary.
struct History {
    time_s: Vec<f64>,
    forces_n: Vec<Vec<f64>>,
}

impl History {
    fn record(&mut self, d: &Driver<'_>) {
        self.time_s.push(d.time_s());
        for (h, f) in self.forces_n.iter_mut().zip(d.forces_n()) {
            h.push(*f);
        }
    }

    fn axle_count(&self, axle_of: &[usize]) -> usize {
        axle_of.iter().max().map_or(0, |a| a + 1)
    }

    /// The axle loads: the sum of each axle's wheels, as in `roadvib
    /// axle-loads` (the same order of additions, so the same numbers).
    fn axle_loads(&self, name: &str, axle_of: &[usize]) -> AxleLoads {
        let mut columns: Vec<AxleColumn> = (0..self.axle_count(axle_of))
            .map(|k| AxleColumn {
                vehicle: name.to_string(),
                axle: k + 1,
                load_n: vec![0.0; self.time_s.len()],
            })
            .collect();
        for (w, h) in self.forces_n.iter().enumerate() {
            for (total, f) in columns[axle_of[w]].load_n.iter_mut().zip(h) {
                *total += f;
            }
        }
        AxleLoads {
            time_s: self.time_s.clone(),
            columns,
        }
    }
}

/// Steps `driver` through `windows` windows against the soil: the wheel
/// loads at each window's start and end out, the ground's displacement
/// under the wheels back (used with `two_way` coupling).
fn drive(
    driver: &mut Driver<'_>,
    ep: &mut VehicleEndpoint,
    windows: usize,
    sim: &SimulationSpec,
    two_way: bool,
    fail: Fail<'_>,
) -> Result<History, VehicleRunError> {
    let n_wheels = driver.wheel_count();
    let dt = sim.window_s;
    let mut uz = vec![0.0; n_wheels];
    let mut history = History {
        time_s: Vec::with_capacity(windows + 1),
        forces_n: vec![Vec::with_capacity(windows + 1); n_wheels],
    };
    history.record(driver);
    for k in 0..windows {
        if k % 200 == 0 && !parent_alive() {
            return Err(fail(VehicleFailure::OrchestratorDied));
        }
        let mut req = ep.window_request(k as u64, driver.time_s(), dt);
        for w in 0..n_wheels {
            req.wheels_start[w] = driver.wheel_force(w, sim);
        }
        driver
            .step(two_way.then_some(uz.as_slice()))
            .map_err(|source| fail(VehicleFailure::Step { window: k, source }))?;
        for w in 0..n_wheels {
            req.wheels_end[w] = driver.wheel_force(w, sim);
        }
        let reply = ep
            .exchange(&req)
            .map_err(|source| fail(VehicleFailure::Exchange { window: k, source }))?;
        for (w, m) in reply.motions().iter().enumerate().take(n_wheels) {
            uz[w] = m.uz_m;
        }
        history.record(driver);
    }
    Ok(history)
}

/// Why a window of a vehicle process's vehicle failed.
#[derive(Debug, Error)]
pub enum WindowError {
    /// The FMU failed.
    #[error(transparent)]
    Fmu(#[from] StepError),
    /// The soil's displacements do not fit the wheels.
    #[error(transparent)]
    Soil(#[from] SoilDisplacementError),
}

/// The vehicle a process steps: one of roadvib's own models or an FMU.
// One value per vehicle process, on the stack of `run`: its size does not
// matter, and boxing the built-in driver would only add an indirection to
// every step.
#[allow(clippy::large_enum_variant)]
enum Driver<'r> {
    Builtin(PassDriver<'r>),
    Fmu { driver: FmuDriver, road: &'r Road },
}

impl<'r> Driver<'r> {
    fn new(
        model: &VehicleModel<'_>,
        name: &str,
        road: &'r Road,
        input: &PassInput,
        fail: Fail<'_>,
    ) -> Result<Driver<'r>, VehicleRunError> {
        Ok(match model {
            VehicleModel::Builtin(v) => Driver::Builtin(
                PassDriver::new(v, road, input).map_err(|e| fail(VehicleFailure::Model(e)))?,
            ),
            VehicleModel::Fmu(fv) => {
                let d = FmuDriver::new(fv, name, road, input)
                    .map_err(|e| fail(VehicleFailure::Fmu(e)))?;
                eprintln!(
                    "FMU {} settled in {:.2} s (FMU time); static wheel loads {:?} N",
                    fv.path.display(),
                    d.settle_s(),
                    d.static_loads_n()
                );
                Driver::Fmu { driver: d, road }
            }
        })
    }

    fn wheel_count(&self) -> usize {
        match self {
            Driver::Builtin(d) => d.wheel_count(),
            Driver::Fmu { driver, .. } => driver.wheel_count(),
        }
    }

    fn time_s(&self) -> f64 {
        match self {
            Driver::Builtin(d) => d.time_s(),
            Driver::Fmu { driver, .. } => driver.time_s(),
        }
    }

    fn static_loads_n(&self) -> &[f64] {
        match self {
            Driver::Builtin(d) => d.static_loads_n(),
            Driver::Fmu { driver, .. } => driver.static_loads_n(),
        }
    }

    fn forces_n(&self) -> &[f64] {
        match self {
            Driver::Builtin(d) => d.forces_n(),
            Driver::Fmu { driver, .. } => driver.forces_n(),
        }
    }

    /// What wheel `w` gives the ground now, as sent to the soil.
    fn wheel_force(&self, w: usize, sim: &SimulationSpec) -> WheelForce {
        let g = match self {
            Driver::Builtin(d) => d.ground_load(w, sim.soil_load, sim.static_ramp_s),
            Driver::Fmu { driver: d, .. } => {
                let t = d.time_s();
                GroundLoad {
                    x_m: d.wheel_x_m(w),
                    y_m: d.wheel_y_m(w, t),
                    force_n: sim.soil_load.force_n(
                        d.forces_n()[w],
                        d.static_loads_n()[w],
                        t,
                        sim.static_ramp_s,
                    ),
                    in_contact: d.in_contact()[w],
                }
            }
        };
        WheelForce {
            x_m: g.x_m,
            y_m: g.y_m,
            force_n: g.force_n,
            in_contact: u32::from(g.in_contact),
            reserved: 0,
        }
    }

    /// Steps one window; `soil_uz_m` is the ground's vertical displacement
    /// under each wheel (m, z up) for two-way coupling, `None` for one-way.
    fn step(&mut self, soil_uz_m: Option<&[f64]>) -> Result<(), WindowError> {
        match (self, soil_uz_m) {
            (Driver::Builtin(d), None) => d.advance(),
            (Driver::Builtin(d), Some(uz)) => d.advance_on(uz)?,
            (Driver::Fmu { driver, road }, uz) => driver.step(road, uz)?,
        }
        Ok(())
    }
}
