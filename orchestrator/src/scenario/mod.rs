//! The scenario file: what the user asks roadvib to compute.
//!
//! A scenario (TOML, `version = 1`) holds the shared road, the passes (each
//! with one or more vehicles, which drive at the same time), and optionally
//! the ground model and its receivers. Paths inside it (vehicle files,
//! measured profiles) are relative to the scenario file's folder.
//!
//! ```toml
//! version = 1
//! name = "example"
//! [simulation]
//! window_s = 0.0005      # vehicle time step = coupling window
//! [road]                 # see vehicle::road::RoadSpec
//! [[road.obstacle]]
//! ...
//! [[pass]]
//! name = "30kmh"
//! [[pass.vehicle]]
//! file = "vehicles/volvo-fl6.toml"
//! speed_kmh = 30.0
//! ```

pub mod input;

use input::InputError;
use serde::{Deserialize, Serialize};
use std::collections::{BTreeMap, HashSet};
use std::path::{Path, PathBuf};
use vehicle::road::{Road, RoadSpec, TyreContact};
use vehicle::{ContactLaw, Vehicle};

/// The scenario file version this roadvib reads.
pub const SCENARIO_VERSION: i64 = 1;

/// The vehicle file version this roadvib reads.
pub const VEHICLE_VERSION: i64 = vehicle::file::VEHICLE_FILE_VERSION as i64;

/// Highest vehicle speed accepted, in km/h: beyond it the input is surely a
/// typing error (no road vehicle crosses a speed reducer at 200 km/h).
pub const MAX_SPEED_KMH: f64 = 200.0;

/// The scenario file as written (after TOML parsing, before validation).
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ScenarioFile {
    /// File format version; must be [`SCENARIO_VERSION`].
    pub version: i64,
    /// Scenario name (defaults to the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Free text shown in reports.
    #[serde(default)]
    pub description: Option<String>,
    /// Time stepping shared by all passes.
    #[serde(default)]
    pub simulation: SimulationSpec,
    /// The one road all vehicles share (flat if absent).
    #[serde(default)]
    pub road: RoadSpec,
    /// The passes, run one after another.
    #[serde(default, rename = "pass")]
    pub passes: Vec<PassSpec>,
    /// The ground model (absent: vehicle-only scenario).
    #[serde(default)]
    pub soil: Option<soil::SoilSpec>,
    /// Points where the ground velocity is recorded.
    #[serde(default, rename = "receiver")]
    pub receivers: Vec<soil::ReceiverSpec>,
    /// How results are assessed against limits (default: DIN 4150-3 class 2).
    #[serde(default)]
    pub assessment: AssessmentSpec,
    /// Field snapshots and VTK files a run writes besides the standard
    /// results.
    #[serde(default)]
    pub output: OutputSpec,
}

/// Most snapshots a pass may ask for (each is a surface map; with
/// `vtk_volume` each is also a volume file of 16 bytes per grid point).
pub const MAX_SNAPSHOTS: usize = 32;

/// `[output]`: snapshots of the surface velocity while the wheels cross the
/// obstacles, and ParaView (VTK) files.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct OutputSpec {
    /// Number of surface vz snapshots per pass, spread evenly over the part
    /// of the pass where the ground at the receivers moves: from the first
    /// wave of the first wheel reaching an obstacle arriving at the nearest
    /// receiver, to 0.2 s after the wave of the last rear axle leaving the
    /// last obstacle has reached the farthest one (over the whole pass on a
    /// road without obstacles; see `snapshots::moving_span_s`); 0 for none.
    /// Default 4.
    #[serde(default = "default_snapshots")]
    pub snapshots: usize,
    /// Explicit snapshot times (s from the start of each pass) instead of
    /// `snapshots`.
    #[serde(default)]
    pub snapshot_times_s: Option<Vec<f64>>,
    /// Also write the snapshots and the peak map as legacy VTK files
    /// (`<pass>/vtk/`, readable by ParaView). Default false.
    #[serde(default)]
    pub vtk: bool,
    /// Also write the velocity of the whole physical volume at each snapshot
    /// as a binary VTK file (16 bytes per grid point each: the velocity
    /// vector and its vertical component again as a scalar). Default false.
    #[serde(default)]
    pub vtk_volume: bool,
}

fn default_snapshots() -> usize {
    4
}

impl Default for OutputSpec {
    fn default() -> Self {
        OutputSpec {
            snapshots: default_snapshots(),
            snapshot_times_s: None,
            vtk: false,
            vtk_volume: false,
        }
    }
}

/// `[assessment]`: the limits the PPV is checked against.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct AssessmentSpec {
    /// DIN 4150-3 (short-term vibration, foundation) building class: 1
    /// commercial/industrial, 2 dwellings (default), 3 sensitive/listed.
    #[serde(default = "default_din_class")]
    pub din4150_class: u8,
    /// A user limit on PPV in mm/s, checked beside the DIN line.
    #[serde(default)]
    pub user_limit_mm_s: Option<f64>,
}

fn default_din_class() -> u8 {
    2
}

impl Default for AssessmentSpec {
    fn default() -> Self {
        AssessmentSpec {
            din4150_class: default_din_class(),
            user_limit_mm_s: None,
        }
    }
}

/// Time stepping shared by all passes.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SimulationSpec {
    /// Vehicle time step and coupling window length, in s (default 0.5 ms,
    /// the seed paper's vehicle time step).
    #[serde(default = "default_window_s")]
    pub window_s: f64,
    /// Simulated time of each pass in s; default: until the last axle of the
    /// last vehicle is `settle_s` past the last obstacle.
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// Time after the last axle leaves the last obstacle, in s, that a pass
    /// runs on by default (the body modes near 2 Hz have decayed by then).
    #[serde(default = "default_settle_s")]
    pub settle_s: f64,
    /// Worker threads for the soil kernel (default: all cores).
    #[serde(default)]
    pub threads: Option<usize>,
    /// Which part of the tyre forces the ground receives: `"dynamic"`
    /// (default, `P - P_static`) or `"total"` (see `vehicle::SoilLoad`).
    #[serde(default)]
    pub soil_load: vehicle::SoilLoad,
    /// With `soil_load = "total"`: time (s) over which the static loads are
    /// switched on with a raised-cosine ramp at the start of each pass.
    #[serde(default = "default_static_ramp_s")]
    pub static_ramp_s: f64,
}

fn default_static_ramp_s() -> f64 {
    0.5
}

fn default_window_s() -> f64 {
    0.0005
}
fn default_settle_s() -> f64 {
    1.5
}

impl Default for SimulationSpec {
    fn default() -> Self {
        SimulationSpec {
            window_s: default_window_s(),
            duration_s: None,
            settle_s: default_settle_s(),
            threads: None,
            soil_load: Default::default(),
            static_ramp_s: default_static_ramp_s(),
        }
    }
}

/// One pass: one or more vehicles crossing the road at the same time.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PassSpec {
    /// Pass name: the output folder's name, so letters, digits, `-`, `_`, `.`.
    pub name: String,
    /// Tyre contact law for every vehicle of this pass (overrides the
    /// vehicle files' defaults; a vehicle's own `contact` overrides this).
    #[serde(default)]
    pub contact: Option<ContactLaw>,
    /// Simulated time of this pass in s (overrides `simulation.duration_s`).
    #[serde(default)]
    pub duration_s: Option<f64>,
    /// This pass's road instead of the scenario's `[road]`: another speed
    /// reducer on the same ground and the same soil process (a comparison of
    /// designs in one run).
    #[serde(default)]
    pub road: Option<RoadSpec>,
    /// `"one-way"` (default, the seed's: the road under the tyre is the
    /// profile) or `"two-way"` (the ground's surface displacement under each
    /// wheel is added to the profile in the next window).
    #[serde(default)]
    pub coupling: Coupling,
    /// Keep the ground's motion from the previous pass instead of resetting
    /// it to rest (traffic in close succession).
    #[serde(default, rename = "continue")]
    pub continue_previous: bool,
    /// The vehicles of this pass.
    #[serde(default, rename = "vehicle")]
    pub vehicles: Vec<PassVehicleSpec>,
}

/// How the vehicles and the ground are coupled.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "kebab-case")]
pub enum Coupling {
    /// The ground receives the wheel loads; the vehicles see the profile.
    #[default]
    OneWay,
    /// The vehicles also see the ground's surface displacement.
    TwoWay,
}

impl Coupling {
    /// The name used in files (`one-way`, `two-way`).
    pub fn as_str(self) -> &'static str {
        match self {
            Coupling::OneWay => "one-way",
            Coupling::TwoWay => "two-way",
        }
    }
}

/// One vehicle in a pass.
#[derive(Debug, Clone, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PassVehicleSpec {
    /// Vehicle file, relative to the scenario file (one of `file` and `fmu`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub file: Option<PathBuf>,
    /// An FMI 2.0 or 3.0 co-simulation FMU that plays this vehicle,
    /// relative to the scenario file, instead of a vehicle file; `axle` maps
    /// its variables (see docs/fmu.md).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu: Option<PathBuf>,
    /// FMU vehicle: the axles, front first, with the FMU variables of their
    /// wheels.
    #[serde(default, rename = "axle", skip_serializing_if = "Vec::is_empty")]
    pub fmu_axles: Vec<crate::fmu_vehicle::FmuAxleSpec>,
    /// FMU vehicle: 64-bit float parameters (`Real` in FMI 2.0, `Float64`
    /// in 3.0) set before initialisation, by name.
    #[serde(default, skip_serializing_if = "BTreeMap::is_empty")]
    pub parameters: BTreeMap<String, f64>,
    /// FMU vehicle: the sign of its force outputs (`"down"`, default: `> 0`
    /// pushes the road down; `"up"`: `> 0` pulls the road up).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_sign: Option<crate::fmu_vehicle::ForceSign>,
    /// Name in outputs (default: the vehicle file's `name`); unique in a pass.
    #[serde(default)]
    pub name: Option<String>,
    /// Constant driving speed in km/h.
    pub speed_kmh: f64,
    /// Lateral position of the vehicle's centre line, x in m (0 = road centre).
    #[serde(default)]
    pub lane_offset_m: f64,
    /// Position along the road (y, m) of the vehicle's centre of gravity at
    /// `entry_time_s`; default: front axle [`DEFAULT_APPROACH_M`] before the
    /// first obstacle.
    #[serde(default)]
    pub start_y_m: Option<f64>,
    /// Time (s, from the start of the pass) at which the vehicle is at
    /// `start_y_m`; it drives at constant speed before and after.
    #[serde(default)]
    pub entry_time_s: f64,
    /// Tyre contact law of this vehicle in this pass.
    #[serde(default)]
    pub contact: Option<ContactLaw>,
    /// What the tyre sees of the road (default: point contact).
    #[serde(default)]
    pub tyre: Option<TyreContact>,
    /// An external program that plays this vehicle in the co-simulation
    /// instead of `roadvib vehicle run` (program and arguments; `{run}`,
    /// `{pass}`, `{pass_name}`, `{vehicle}`, `{vehicle_name}`, `{id}`,
    /// `{out}`, `{scenario}` are replaced, and the same values and more
    /// (the window, the wheels, the road file, the soil's node id) are in
    /// `ROADVIB_*` environment variables: protocol/README.md section 7,
    /// which is also the protocol it speaks). `file` still describes the
    /// vehicle's wheels. If it writes `<out>/<pass name>/axle_loads.<name>.csv`
    /// its axle loads are reported.
    #[serde(default)]
    pub command: Option<Vec<String>>,
}

/// Default distance (m) between the front axle and the first obstacle at the
/// start of a pass: long enough for a clean approach, short enough to keep
/// the ground model small.
pub const DEFAULT_APPROACH_M: f64 = 5.0;

/// A validated scenario with its vehicle files read and its road built.
#[derive(Debug)]
pub struct Scenario {
    /// The scenario file.
    pub path: PathBuf,
    /// Scenario name.
    pub name: String,
    /// The file as parsed.
    pub file: ScenarioFile,
    /// The built road of `[road]`.
    pub road: Road,
    /// The built roads of the passes that have their own (`[pass.road]`),
    /// by pass name.
    pub pass_roads: BTreeMap<String, Road>,
    /// Vehicle models by the path given in the scenario.
    pub vehicles: BTreeMap<PathBuf, Vehicle>,
    /// The model descriptions of the FMU vehicles, by the path given in the
    /// scenario (their libraries are loaded only where they are stepped).
    pub fmus: BTreeMap<PathBuf, fmu::ModelDescription>,
    /// The ground model's derived numbers (grid, time step, resolution),
    /// when the scenario has a `[soil]` table with `engine = "fd"`.
    pub soil_plan: Option<soil::Plan>,
}

impl Scenario {
    /// Reads, parses and validates a scenario and every file it names.
    pub fn load(path: &Path) -> Result<Scenario, InputError> {
        let text = input::read_text(path)?;
        input::check_version(path, &text, SCENARIO_VERSION)?;
        let file: ScenarioFile = input::parse_toml(path, &text)?;
        let src = Source {
            path,
            text: &text,
            base: path.parent().unwrap_or(Path::new(".")),
        };
        let (road, pass_roads) = build_roads(&src, &file)?;
        validate_settings(&src, &file)?;
        let models = load_pass_vehicles(&src, &file)?;
        validate_receiver_names(&src, &file.receivers)?;
        let soil_plan = plan_soil(&src, &file)?;
        let name = file.name.clone().unwrap_or_else(|| {
            path.file_stem()
                .map(|s| s.to_string_lossy().into_owned())
                .unwrap_or_default()
        });
        Ok(Scenario {
            path: path.to_path_buf(),
            name,
            file,
            road,
            pass_roads,
            vehicles: models.vehicles,
            fmus: models.fmus,
            soil_plan,
        })
    }

    /// The road `pass` runs on: its own `[pass.road]` or the scenario's.
    pub fn road_of(&self, pass: &PassSpec) -> &Road {
        self.pass_roads.get(&pass.name).unwrap_or(&self.road)
    }

    /// Every road of the scenario with its key path: `[road]` first, then
    /// each pass's own `[pass.road]`.
    pub fn roads(&self) -> Vec<(String, &RoadSpec, &Road)> {
        let mut out = vec![("road".to_string(), &self.file.road, &self.road)];
        for (k, p) in self.file.passes.iter().enumerate() {
            if let Some(spec) = &p.road {
                out.push((format!("pass[{k}].road"), spec, self.road_of(p)));
            }
        }
        out
    }

    /// The vehicle model of a pass vehicle: one of roadvib's own or an FMU.
    pub fn model(&self, pv: &PassVehicleSpec) -> VehicleModel<'_> {
        match (&pv.file, &pv.fmu) {
            (Some(file), _) => VehicleModel::Builtin(&self.vehicles[file]),
            (None, Some(fmu_path)) => {
                let base = self.path.parent().unwrap_or(Path::new("."));
                VehicleModel::Fmu(Box::new(
                    crate::fmu_vehicle::build(
                        "",
                        &base.join(fmu_path),
                        &self.fmus[fmu_path],
                        &pv.fmu_axles,
                        &pv.parameters,
                        pv.force_sign.unwrap_or_default(),
                    )
                    .expect("the FMU mapping was checked when the scenario was loaded"),
                ))
            }
            (None, None) => unreachable!("checked when the scenario was loaded"),
        }
    }

    /// The built-in vehicle model of a pass vehicle; `None` for an FMU.
    pub fn builtin(&self, pv: &PassVehicleSpec) -> Option<&Vehicle> {
        pv.file.as_ref().map(|f| &self.vehicles[f])
    }

    /// The wheel geometry of a pass vehicle, one entry per wheel.
    pub fn wheels(&self, pv: &PassVehicleSpec) -> Vec<vehicle::WheelGeometry> {
        match self.model(pv) {
            VehicleModel::Builtin(v) => v.wheels().to_vec(),
            VehicleModel::Fmu(f) => f.geometry(),
        }
    }

    /// The output name of a pass vehicle.
    pub fn vehicle_name(&self, pv: &PassVehicleSpec) -> String {
        vehicle_output_name(pv)
    }
}

/// The scenario file being loaded: the file its errors name, its text (for
/// their line and column) and the folder its paths are relative to.
struct Source<'a> {
    /// The scenario file.
    path: &'a Path,
    /// Its text.
    text: &'a str,
    /// Its folder.
    base: &'a Path,
}

impl Source<'_> {
    /// An error of the scenario file: `m` with the place of the key it names.
    fn bad(&self, m: String) -> InputError {
        InputError::invalid(self.path, input::with_location(self.text, &m))
    }

    /// [`Source::bad`] for a value outside what its key allows.
    fn bad_value(&self, e: ValueError) -> InputError {
        self.bad(e.to_string())
    }
}

/// The models the pass vehicles of a scenario name, each read once.
#[derive(Default)]
struct VehicleModels {
    /// Built-in vehicle models by the path given in the scenario.
    vehicles: BTreeMap<PathBuf, Vehicle>,
    /// FMU model descriptions by the path given in the scenario.
    fmus: BTreeMap<PathBuf, fmu::ModelDescription>,
}

/// Validates and builds `[road]` and every pass's own `[pass.road]` (by
/// pass name).
fn build_roads(
    src: &Source,
    file: &ScenarioFile,
) -> Result<(Road, BTreeMap<String, Road>), InputError> {
    file.road.validate().map_err(|e| src.bad(format!("{e}")))?;
    let road = Road::build(&file.road, src.base).map_err(|e| src.bad(format!("{e}")))?;
    let mut pass_roads = BTreeMap::new();
    for (p, pass) in file.passes.iter().enumerate() {
        if let Some(spec) = &pass.road {
            // The road's messages name keys from `road.`; this road is
            // the pass's.
            let at = |e: String| src.bad(e.replace("road.", &format!("pass[{p}].road.")));
            spec.validate().map_err(|e| at(format!("{e}")))?;
            let built = Road::build(spec, src.base).map_err(|e| at(format!("{e}")))?;
            pass_roads.insert(pass.name.clone(), built);
        }
    }
    Ok((road, pass_roads))
}

/// `[simulation]`, `[assessment]` and `[output]`.
fn validate_settings(src: &Source, file: &ScenarioFile) -> Result<(), InputError> {
    validate_simulation(&file.simulation).map_err(|e| src.bad_value(e))?;
    if !(1..=3).contains(&file.assessment.din4150_class) {
        return Err(src.bad(format!(
            "key `assessment.din4150_class` = {}: must be 1 (commercial), 2 (dwellings) or 3 (sensitive)",
            file.assessment.din4150_class
        )));
    }
    if let Some(l) = file.assessment.user_limit_mm_s {
        check_range("assessment.user_limit_mm_s", l, 0.0, 1000.0, "mm/s")
            .map_err(|e| src.bad_value(e))?;
    }
    validate_output(&file.output).map_err(|e| src.bad_value(e))
}

/// Validates every pass and its vehicles, reading each vehicle file and
/// FMU description once.
fn load_pass_vehicles(src: &Source, file: &ScenarioFile) -> Result<VehicleModels, InputError> {
    if file.passes.is_empty() {
        return Err(src.bad("no `[[pass]]`: a scenario needs at least one pass".into()));
    }
    let mut models = VehicleModels::default();
    let mut pass_names = HashSet::new();
    for (p, pass) in file.passes.iter().enumerate() {
        let key = format!("pass[{p}]");
        validate_pass(src, &key, pass, &mut pass_names)?;
        let mut names = HashSet::new();
        for (v, pv) in pass.vehicles.iter().enumerate() {
            let vkey = format!("{key}.vehicle[{v}]");
            validate_pass_vehicle_values(src, &vkey, pv)?;
            load_vehicle_model(src, &vkey, pv, &mut models)?;
            let vname = vehicle_output_name(pv);
            validate_name(&vname)
                .map_err(|m| src.bad(format!("key `{vkey}.name` = {vname:?}: {m}")))?;
            if !names.insert(vname.clone()) {
                return Err(src.bad(format!(
                    "key `{vkey}.name` = {vname:?}: duplicate vehicle name in pass {:?} (give each vehicle its own `name`)",
                    pass.name
                )));
            }
        }
    }
    Ok(models)
}

/// A pass's name (unique among `pass_names`), its vehicles (at least one)
/// and its duration (s).
fn validate_pass<'a>(
    src: &Source,
    key: &str,
    pass: &'a PassSpec,
    pass_names: &mut HashSet<&'a str>,
) -> Result<(), InputError> {
    validate_name(&pass.name)
        .map_err(|m| src.bad(format!("key `{key}.name` = {:?}: {m}", pass.name)))?;
    if !pass_names.insert(pass.name.as_str()) {
        return Err(src.bad(format!(
            "key `{key}.name` = {:?}: duplicate pass name (pass names must be unique)",
            pass.name
        )));
    }
    if pass.vehicles.is_empty() {
        return Err(src.bad(format!(
            "pass {:?} (`{key}`) has no `[[pass.vehicle]]`: a pass needs at least one vehicle",
            pass.name
        )));
    }
    if let Some(d) = pass.duration_s {
        check_range(&format!("{key}.duration_s"), d, 0.0, 600.0, "s")
            .map_err(|e| src.bad_value(e))?;
    }
    Ok(())
}

/// A pass vehicle's speed (km/h), lane offset (m), entry time (s), command
/// and start position (m).
fn validate_pass_vehicle_values(
    src: &Source,
    vkey: &str,
    pv: &PassVehicleSpec,
) -> Result<(), InputError> {
    check_range(
        &format!("{vkey}.speed_kmh"),
        pv.speed_kmh,
        0.0,
        MAX_SPEED_KMH,
        "km/h",
    )
    .map_err(|e| src.bad_value(e))?;
    check_finite(&format!("{vkey}.lane_offset_m"), pv.lane_offset_m)
        .map_err(|e| src.bad_value(e))?;
    check_finite(&format!("{vkey}.entry_time_s"), pv.entry_time_s).map_err(|e| src.bad_value(e))?;
    if pv
        .command
        .as_ref()
        .is_some_and(|c| c.is_empty() || c[0].trim().is_empty())
    {
        return Err(src.bad(format!(
            "key `{vkey}.command` is empty: give the program and its arguments"
        )));
    }
    if let Some(y) = pv.start_y_m {
        check_finite(&format!("{vkey}.start_y_m"), y).map_err(|e| src.bad_value(e))?;
    }
    Ok(())
}

/// A pass vehicle's model: its vehicle file or its FMU (exactly one),
/// read into `models` the first time it is named.
fn load_vehicle_model(
    src: &Source,
    vkey: &str,
    pv: &PassVehicleSpec,
    models: &mut VehicleModels,
) -> Result<(), InputError> {
    match (&pv.file, &pv.fmu) {
        (Some(file), None) => load_vehicle_file(src, vkey, pv, file, &mut models.vehicles),
        (None, Some(fmu_path)) => load_fmu_vehicle(src, vkey, pv, fmu_path, &mut models.fmus),
        (Some(_), Some(_)) => Err(src.bad(format!(
            "key `{vkey}`: give either `file` (a vehicle file) or `fmu` (an FMU), not both"
        ))),
        (None, None) => Err(src.bad(format!(
            "key `{vkey}`: missing `file` (a vehicle file) or `fmu` (an FMI 2.0 or 3.0 co-simulation FMU)"
        ))),
    }
}

/// A pass vehicle of a vehicle file: no FMU keys, and the file readable
/// and valid.
fn load_vehicle_file(
    src: &Source,
    vkey: &str,
    pv: &PassVehicleSpec,
    file: &Path,
    vehicles: &mut BTreeMap<PathBuf, Vehicle>,
) -> Result<(), InputError> {
    if !pv.fmu_axles.is_empty() || !pv.parameters.is_empty() || pv.force_sign.is_some() {
        return Err(src.bad(format!(
            "key `{vkey}`: `axle`, `parameters` and `force_sign` describe an FMU vehicle (`fmu = ...`); a vehicle file (`file`) has its own axles"
        )));
    }
    if !vehicles.contains_key(file) {
        let vpath = src.base.join(file);
        let vehicle = load_vehicle(&vpath).map_err(|e| match e {
            InputError::Read { source, .. } => src.bad(format!(
                "key `{vkey}.file` = {:?}: cannot read vehicle file {}: {source}",
                file.display(),
                vpath.display()
            )),
            other => other,
        })?;
        vehicles.insert(file.to_path_buf(), vehicle);
    }
    Ok(())
}

/// A pass vehicle of an FMU: no keys of a vehicle process, the FMU's
/// description readable, and the mapping fitting it.
fn load_fmu_vehicle(
    src: &Source,
    vkey: &str,
    pv: &PassVehicleSpec,
    fmu_path: &Path,
    fmus: &mut BTreeMap<PathBuf, fmu::ModelDescription>,
) -> Result<(), InputError> {
    if pv.command.is_some() || pv.contact.is_some() {
        return Err(src.bad(format!(
            "key `{vkey}`: an FMU vehicle takes neither `command` (roadvib runs the FMU itself) nor `contact` (the FMU's tyre model is its own)"
        )));
    }
    if !fmus.contains_key(fmu_path) {
        let fpath = src.base.join(fmu_path);
        let description = fmu::read_description(&fpath)
            .map_err(|e| src.bad(format!("key `{vkey}.fmu` = {:?}: {e}", fmu_path.display())))?;
        fmus.insert(fmu_path.to_path_buf(), description);
    }
    crate::fmu_vehicle::build(
        vkey,
        &src.base.join(fmu_path),
        &fmus[fmu_path],
        &pv.fmu_axles,
        &pv.parameters,
        pv.force_sign.unwrap_or_default(),
    )
    .map_err(|m| src.bad(format!("{m} (FMU {})", fmu_path.display())))?;
    Ok(())
}

/// Receiver names head the columns of receivers.csv (`<name>_vz_mm_s`)
/// and the rows of ppv.csv: a comma would split a column, a repeat would
/// give two columns one name.
fn validate_receiver_names(
    src: &Source,
    receivers: &[soil::ReceiverSpec],
) -> Result<(), InputError> {
    let mut receiver_names = HashSet::new();
    for (i, rc) in receivers.iter().enumerate() {
        let key = format!("receiver[{i}].name");
        validate_name(&rc.name)
            .map_err(|m| src.bad(format!("key `{key}` = {:?}: {m}", rc.name)))?;
        if !receiver_names.insert(rc.name.as_str()) {
            return Err(src.bad(format!(
                "key `{key}` = {:?}: duplicate receiver name (receiver names must be unique)",
                rc.name
            )));
        }
    }
    Ok(())
}

/// The FD plan of `[soil]`; the layered engine's own checks (it has no
/// grid, so no plan); no receivers without a `[soil]`.
fn plan_soil(src: &Source, file: &ScenarioFile) -> Result<Option<soil::Plan>, InputError> {
    match &file.soil {
        Some(spec) if spec.engine == soil::Engine::Layered => {
            soil::layered::validate_layered(spec, &file.receivers, file.simulation.window_s)
                .map_err(|e| src.bad(format!("[soil]: {e}")))?;
            Ok(None)
        }
        Some(spec) => Ok(Some(
            soil::plan(spec, &file.receivers, file.simulation.window_s)
                .map_err(|e| src.bad(format!("[soil]: {e}")))?,
        )),
        None if !file.receivers.is_empty() => {
            Err(src.bad("`[[receiver]]` given without a `[soil]` table to put them in".into()))
        }
        None => Ok(None),
    }
}

/// A pass vehicle's model.
#[derive(Debug)]
pub enum VehicleModel<'a> {
    /// One of roadvib's own ride models.
    Builtin(&'a Vehicle),
    /// An FMU with its checked mapping.
    Fmu(Box<crate::fmu_vehicle::FmuVehicle>),
}

/// The name of a pass vehicle in outputs: its `name`, or the vehicle file's
/// (or FMU's) stem (`volvo-fl6` for `vehicles/volvo-fl6.toml`), which is
/// safe in folder and column names where a vehicle's display name ("Volvo
/// FL6") may not be.
fn vehicle_output_name(pv: &PassVehicleSpec) -> String {
    pv.name.clone().unwrap_or_else(|| {
        pv.file
            .as_ref()
            .or(pv.fmu.as_ref())
            .and_then(|p| p.file_stem())
            .map(|s| s.to_string_lossy().into_owned())
            .unwrap_or_else(|| "vehicle".into())
    })
}

/// Reads and validates one vehicle file.
pub fn load_vehicle(path: &Path) -> Result<Vehicle, InputError> {
    let text = input::read_text(path)?;
    input::check_version(path, &text, VEHICLE_VERSION)?;
    Vehicle::from_toml_str(&text).map_err(|e| InputError::Invalid {
        file: path.to_path_buf(),
        message: input::with_location(&text, &e.to_string()),
    })
}

/// A scenario value outside what its key allows.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
enum ValueError {
    /// A number outside the open-closed range (lo, hi].
    #[error("key `{key}` = {value}: must be greater than {lo} and at most {hi} {unit}")]
    OutOfRange {
        /// The key's path.
        key: String,
        /// The value.
        value: f64,
        /// The range's open end.
        lo: f64,
        /// The range's closed end.
        hi: f64,
        /// The unit.
        unit: &'static str,
    },
    /// A number that must be finite is not.
    #[error("key `{key}` = {value}: must be a finite number")]
    NotFinite {
        /// The key's path.
        key: String,
        /// The value.
        value: f64,
    },
    /// `simulation.threads` outside 1..=1024.
    #[error("key `simulation.threads` = {0}: must be between 1 and 1024")]
    Threads(usize),
    /// `output.snapshots` beyond the limit.
    #[error("key `output.snapshots` = {0}: must be from 0 to {MAX_SNAPSHOTS}")]
    Snapshots(usize),
    /// More `output.snapshot_times_s` than the limit.
    #[error("key `output.snapshot_times_s`: {0} times; at most {MAX_SNAPSHOTS}")]
    SnapshotCount(usize),
    /// A snapshot time outside 0..=3600 s.
    #[error("key `output.snapshot_times_s[{index}]` = {time_s}: must be from 0 to 3600 s")]
    SnapshotTime {
        /// Its index.
        index: usize,
        /// The time, s.
        time_s: f64,
    },
    /// Snapshot times that do not increase.
    #[error("key `output.snapshot_times_s`: the times must increase strictly")]
    SnapshotOrder,
}

fn validate_simulation(s: &SimulationSpec) -> Result<(), ValueError> {
    check_range("simulation.window_s", s.window_s, 1e-5, 0.01, "s")?;
    if let Some(d) = s.duration_s {
        check_range("simulation.duration_s", d, 0.0, 600.0, "s")?;
    }
    check_range("simulation.settle_s", s.settle_s, -1e-300, 60.0, "s")?;
    check_range(
        "simulation.static_ramp_s",
        s.static_ramp_s,
        -1e-300,
        60.0,
        "s",
    )?;
    if let Some(t) = s.threads
        && (t == 0 || t > 1024)
    {
        return Err(ValueError::Threads(t));
    }
    Ok(())
}

/// A value in the open-closed range (lo, hi].
fn validate_output(o: &OutputSpec) -> Result<(), ValueError> {
    if o.snapshots > MAX_SNAPSHOTS {
        return Err(ValueError::Snapshots(o.snapshots));
    }
    if let Some(times) = &o.snapshot_times_s {
        if times.len() > MAX_SNAPSHOTS {
            return Err(ValueError::SnapshotCount(times.len()));
        }
        for (k, &t) in times.iter().enumerate() {
            if !(t.is_finite() && (0.0..=3600.0).contains(&t)) {
                return Err(ValueError::SnapshotTime {
                    index: k,
                    time_s: t,
                });
            }
        }
        if times.windows(2).any(|w| w[1] <= w[0]) {
            return Err(ValueError::SnapshotOrder);
        }
    }
    Ok(())
}

fn check_range(key: &str, v: f64, lo: f64, hi: f64, unit: &'static str) -> Result<(), ValueError> {
    if v.is_finite() && v > lo && v <= hi {
        Ok(())
    } else {
        Err(ValueError::OutOfRange {
            key: key.to_string(),
            value: v,
            lo,
            hi,
            unit,
        })
    }
}

fn check_finite(key: &str, v: f64) -> Result<(), ValueError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(ValueError::NotFinite {
            key: key.to_string(),
            value: v,
        })
    }
}

/// A pass, vehicle or receiver name that cannot be a folder name or a CSV
/// column prefix.
#[derive(Debug, Clone, Copy, PartialEq, Eq, thiserror::Error)]
#[error(
    "names must be 1 to 64 characters of letters, digits, `-`, `_` or `.`, not starting with `.`"
)]
struct BadName;

/// Names become folder names and CSV column prefixes.
fn validate_name(name: &str) -> Result<(), BadName> {
    let ok = !name.is_empty()
        && name.len() <= 64
        && name
            .chars()
            .all(|c| c.is_ascii_alphanumeric() || matches!(c, '-' | '_' | '.'))
        && !name.starts_with('.');
    if ok { Ok(()) } else { Err(BadName) }
}
