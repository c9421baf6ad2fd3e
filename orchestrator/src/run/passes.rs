//! The vehicle side of a pass: every vehicle of the pass over the shared
//! road, on one common time base, and the wheel loads the ground receives.

use crate::io::axle_loads::{AxleColumn, AxleLoads};
use crate::scenario::{DEFAULT_APPROACH_M, PassSpec, PassVehicleSpec, Scenario, VehicleModel};
use vehicle::ContactLaw;
use vehicle::sim::{PassInput, PassResult, simulate};

/// Converts a speed in km/h to m/s.
pub fn kmh_to_m_s(kmh: f64) -> f64 {
    kmh / 3.6
}

/// One vehicle's run in a pass.
#[derive(Debug)]
pub struct VehicleRun {
    /// Name in outputs.
    pub name: String,
    /// Model kind as written in files ("half-car", ...).
    pub model: String,
    /// Speed in km/h.
    pub speed_kmh: f64,
    /// The simulated axle and wheel loads.
    pub result: PassResult,
}

/// All vehicles of a pass on the common time base `time_s`.
#[derive(Debug)]
pub struct PassLoads {
    /// Sample times in s, from 0 at the window length.
    pub time_s: Vec<f64>,
    /// One entry per vehicle, in the order of the scenario.
    pub vehicles: Vec<VehicleRun>,
}

/// The simulated time of a pass in s: as given, or until the last axle of
/// the slowest vehicle is `settle_s` past the end of the last obstacle, but
/// not longer than the first vehicle's front wheels take to come within
/// `margin_m` of `y_end_m` (the end of the ground model, when there is one):
/// a load that left the model would stop abruptly and radiate a wave that
/// no vehicle makes.
pub fn pass_duration_s(
    scn: &Scenario,
    pass: &PassSpec,
    y_end_m: Option<f64>,
    margin_m: f64,
) -> f64 {
    if let Some(d) = pass.duration_s.or(scn.file.simulation.duration_s) {
        return d;
    }
    let mut t: f64 = 0.0;
    let mut t_leave = f64::INFINITY;
    for pv in &pass.vehicles {
        let v = kmh_to_m_s(pv.speed_kmh);
        let y0 = start_y_m(scn, pass, pv);
        let (front, _) = axle_offsets_m(&scn.wheels(pv));
        let (_, t_cross) = obstacle_crossing_s(scn, pass, pv);
        t = t.max(t_cross + scn.file.simulation.settle_s);
        if let Some(y_end) = y_end_m {
            t_leave = t_leave.min((y_end - margin_m - (y0 + front)) / v);
        }
    }
    t.min(t_leave).max(scn.file.simulation.window_s)
}

/// The start (first obstacle's start) and end (last obstacle's end) of the
/// road's local obstacles along y, in m; (0, 0) for a road without any.
pub fn obstacle_span(scn: &Scenario, pass: &PassSpec) -> (f64, f64) {
    let mut span: Option<(f64, f64)> = None;
    for o in scn.road_of(pass).obstacles() {
        let (u0, u1) = o.shape.extent();
        let (a, b) = (o.start_m + u0, o.start_m + u1);
        span = Some(span.map_or((a, b), |(lo, hi)| (lo.min(a), hi.max(b))));
    }
    span.unwrap_or((0.0, 0.0))
}

/// When a vehicle crosses the road's obstacles, in s from the start of the
/// pass: its front axle reaches the first obstacle's start, and its rear
/// axle leaves the last obstacle's end.
pub fn obstacle_crossing_s(scn: &Scenario, pass: &PassSpec, pv: &PassVehicleSpec) -> (f64, f64) {
    let (start, end) = obstacle_span(scn, pass);
    let v = kmh_to_m_s(pv.speed_kmh);
    let y0 = start_y_m(scn, pass, pv);
    let (front, rear) = axle_offsets_m(&scn.wheels(pv));
    ((start - (y0 + front)) / v, (end - (y0 + rear)) / v)
}

/// Longitudinal offsets (m, from the centre of gravity, positive ahead) of
/// the frontmost and the rearmost of `wheels`.
pub fn axle_offsets_m(wheels: &[vehicle::WheelGeometry]) -> (f64, f64) {
    let ys = wheels.iter().map(|w| w.y_offset_m);
    let front = ys.clone().fold(f64::NEG_INFINITY, f64::max);
    let rear = ys.fold(f64::INFINITY, f64::min);
    (front, rear)
}

/// Position along the road (m) of the vehicle's centre of gravity at t = 0.
pub fn start_y_m(scn: &Scenario, pass: &PassSpec, pv: &PassVehicleSpec) -> f64 {
    let v = kmh_to_m_s(pv.speed_kmh);
    let at_entry = pv.start_y_m.unwrap_or_else(|| {
        let (first, _) = obstacle_span(scn, pass);
        first - DEFAULT_APPROACH_M - axle_offsets_m(&scn.wheels(pv)).0
    });
    at_entry - v * pv.entry_time_s
}

/// The simulated time of `pass` in s (see [`pass_duration_s`]), with the
/// ground model's end as the limit when the scenario has one.
pub fn duration_of(scn: &Scenario, pass: &PassSpec) -> f64 {
    let (y_end, margin) = match &scn.file.soil {
        Some(s) => (Some(s.y_max_m), 0.5 * s.footprint_y_m + s.h_m),
        None => (None, 0.0),
    };
    pass_duration_s(scn, pass, y_end, margin)
}

/// What the vehicle simulation of `pv` in `pass` needs.
pub fn pass_input(scn: &Scenario, pass: &PassSpec, pv: &PassVehicleSpec) -> PassInput {
    // An FMU's contact law is its own: the value is not used for it.
    let default_contact = scn
        .builtin(pv)
        .map_or(ContactLaw::Unilateral, |v| v.default_contact());
    PassInput {
        speed_m_s: kmh_to_m_s(pv.speed_kmh),
        lane_offset_m: pv.lane_offset_m,
        start_y_m: start_y_m(scn, pass, pv),
        duration_s: duration_of(scn, pass),
        dt_s: scn.file.simulation.window_s,
        contact: pv.contact.or(pass.contact).unwrap_or(default_contact),
        tyre: pv.tyre.unwrap_or_default(),
    }
}

/// Why a vehicle of a pass could not be simulated over the road.
#[derive(Debug, thiserror::Error)]
#[error("pass {pass:?}, vehicle {vehicle:?}: {source}")]
pub struct SimulatePassError {
    /// The pass.
    pub pass: String,
    /// The vehicle.
    pub vehicle: String,
    /// What failed (boxed: the error stays small on the happy path).
    pub source: Box<VehicleSimError>,
}

/// The simulation of one vehicle that failed: a built-in model or an FMU.
#[derive(Debug, thiserror::Error)]
pub enum VehicleSimError {
    /// A built-in ride model.
    #[error(transparent)]
    Builtin(#[from] vehicle::sim::SimError),
    /// An FMU.
    #[error(transparent)]
    Fmu(#[from] crate::fmu_vehicle::simulate::SimulateError),
}

/// Simulates every vehicle of `pass` over the road.
pub fn simulate_pass(scn: &Scenario, pass: &PassSpec) -> Result<PassLoads, SimulatePassError> {
    let mut vehicles = Vec::new();
    for pv in &pass.vehicles {
        let input = pass_input(scn, pass, pv);
        let name = scn.vehicle_name(pv);
        let fail = |e: VehicleSimError| SimulatePassError {
            pass: pass.name.clone(),
            vehicle: name.clone(),
            source: Box::new(e),
        };
        let (model, result) = match scn.model(pv) {
            VehicleModel::Builtin(veh) => (
                veh.model_kind().as_str().to_string(),
                simulate(veh, scn.road_of(pass), &input).map_err(|e| fail(e.into()))?,
            ),
            VehicleModel::Fmu(fv) => (
                "fmu".to_string(),
                crate::fmu_vehicle::simulate::simulate(&fv, &name, scn.road_of(pass), &input)
                    .map_err(|e| fail(e.into()))?,
            ),
        };
        vehicles.push(VehicleRun {
            name,
            model,
            speed_kmh: pv.speed_kmh,
            result,
        });
    }
    let time_s = vehicles
        .first()
        .map(|v| v.result.time_s.clone())
        .unwrap_or_default();
    Ok(PassLoads { time_s, vehicles })
}

impl PassLoads {
    /// The pass's `axle_loads.csv`: the total (static plus dynamic) load of
    /// every axle of every vehicle, N, against time, s.
    pub fn axle_loads(&self) -> AxleLoads {
        let columns = self
            .vehicles
            .iter()
            .flat_map(|v| {
                v.result.axles.iter().enumerate().map(|(k, a)| AxleColumn {
                    vehicle: v.name.clone(),
                    axle: k + 1,
                    load_n: a.load_n.clone(),
                })
            })
            .collect();
        AxleLoads {
            time_s: self.time_s.clone(),
            columns,
        }
    }
}
