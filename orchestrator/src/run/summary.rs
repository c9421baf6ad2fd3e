//! What `summary.json` says of a run: each pass (its vehicles, its status,
//! the receivers' peaks) and the run's provenance (the resolved
//! configuration and the hashes of its input files).

use crate::results::summary::{
    PassStatus, PassSummary, Ppv, ReceiverSummary, RunSummary, Solver, VehicleSummary, WallTime,
};
use crate::run::Request;
use crate::run::peaks::ReceiverPeaks;
use crate::scenario::{PassSpec, PassVehicleSpec, Scenario, VehicleModel};
use serde_json::{Value, json};
use std::path::Path;

/// How a pass ended, as its summary tells it.
#[derive(Debug, Clone, PartialEq)]
pub enum PassOutcome {
    /// Ran to its end; the receivers' peaks.
    Done(ReceiverPeaks),
    /// Failed (the run went on); why.
    Failed(String),
}

/// The summary of `pass`, which took `wall_s` (s) and ended as `result`;
/// the peaks of a finished pass are logged.
pub fn pass_summary(
    scn: &Scenario,
    pass: &PassSpec,
    result: &PassOutcome,
    wall_s: f64,
) -> PassSummary {
    let (status, error, receivers) = match result {
        PassOutcome::Done(peaks) => (PassStatus::Ok, None, receivers(scn, peaks)),
        PassOutcome::Failed(e) => (PassStatus::Failed, Some(e.clone()), Vec::new()),
    };
    for r in &receivers {
        let [x, y, z] = r.ppv_mm_s.xyz();
        eprintln!(
            "  {} {:<10} PPV x {x:8.4}  y {y:8.4}  z {z:8.4} mm/s",
            pass.name, r.name
        );
    }
    PassSummary {
        name: pass.name.clone(),
        status,
        coupling: pass.coupling,
        vehicles: pass.vehicles.iter().map(|pv| vehicle(scn, pv)).collect(),
        error,
        receivers,
        wall_s,
        soil_pid: None,
        timing: None,
    }
}

/// The scenario's receivers with their peaks.
fn receivers(scn: &Scenario, peaks: &ReceiverPeaks) -> Vec<ReceiverSummary> {
    scn.file
        .receivers
        .iter()
        .map(|r| ReceiverSummary {
            name: r.name.clone(),
            x_m: r.x_m,
            y_m: r.y_m,
            depth_m: r.depth_m,
            ppv_mm_s: Ppv {
                x: peaks.get(&r.name, "x"),
                y: peaks.get(&r.name, "y"),
                z: peaks.get(&r.name, "z"),
            },
        })
        .collect()
}

/// What the summary says of one vehicle of a pass.
fn vehicle(scn: &Scenario, pv: &PassVehicleSpec) -> VehicleSummary {
    let common = VehicleSummary {
        name: scn.vehicle_name(pv).to_string(),
        model: String::new(),
        speed_kmh: pv.speed_kmh,
        lane_offset_m: pv.lane_offset_m,
        undamped_hz: None,
        static_axle_loads_n: None,
        fmu: None,
        fmu_model_name: None,
    };
    match scn.model(pv) {
        VehicleModel::Builtin(v) => VehicleSummary {
            model: v.model_kind().as_str().into(),
            undamped_hz: Some(v.modes().undamped_hz),
            static_axle_loads_n: Some(v.static_axle_loads_n()),
            ..common
        },
        // The FMU's static loads are found by stepping it, which this
        // process does not do (its vehicle process did: vehicle.<name>.json).
        VehicleModel::Fmu(f) => VehicleSummary {
            model: "fmu".into(),
            fmu: Some(f.path.display().to_string()),
            fmu_model_name: Some(f.description.model_name.clone()),
            ..common
        },
    }
}

/// What a run that went to its end knows of itself besides its passes.
#[derive(Debug, Clone)]
pub struct RunFacts<'a> {
    /// The run asked for.
    pub request: &'a Request<'a>,
    /// `in-process` or `co-simulation`.
    pub mode: &'static str,
    /// How many of the first passes were kept from an interrupted run.
    pub kept: usize,
    /// The inputs hash (`crate::run::resume::inputs_sha256`).
    pub inputs: String,
    /// The soil plan, as JSON.
    pub plan: Value,
    /// Wall time of the whole run, s.
    pub wall_s: f64,
}

/// The summary of the run of `facts` with `passes`.
pub fn run_summary(facts: RunFacts, passes: Vec<PassSummary>) -> RunSummary {
    let (scn, scenario) = (facts.request.scn, facts.request.scenario);
    let spec = scn.file.soil.as_ref().expect("checked by the caller");
    let fd_plan = scn.soil_plan.as_ref();
    RunSummary {
        roadvib_version: env!("CARGO_PKG_VERSION").into(),
        git_commit: env!("ROADVIB_GIT_COMMIT").into(),
        scenario_sha256: sha256_file(scenario),
        configuration: provenance(scn),
        scenario: scn.name.clone(),
        scenario_file: scenario.display().to_string(),
        complete: true,
        mode: facts.mode.into(),
        failed_passes: passes.iter().filter(|p| p.status != PassStatus::Ok).count(),
        resumed_passes: scn.file.passes[..facts.kept]
            .iter()
            .map(|p| p.name.clone())
            .collect(),
        inputs_sha256: Some(facts.inputs),
        solver: Solver {
            engine: spec.engine.as_str().into(),
            layered: crate::run::ground::summary(spec),
            h_m: spec.h_m,
            dt_s: fd_plan.map(|p| p.dt_s),
            cells: fd_plan.map(|p| p.cells),
            substeps_per_window: fd_plan.map(|p| p.substeps_per_window),
            window_s: scn.file.simulation.window_s,
            threads: facts.request.threads,
            soil_load: scn.file.simulation.soil_load,
            plan: facts.plan,
        },
        passes,
        wall_s: WallTime {
            total: facts.wall_s,
        },
    }
}

/// SHA-256 of a file's bytes as hex ("unreadable" if it cannot be read).
pub fn sha256_file(path: &Path) -> String {
    use sha2::Digest;
    match std::fs::read(path) {
        Ok(bytes) => sha2::Sha256::digest(&bytes)
            .iter()
            .map(|b| format!("{b:02x}"))
            .collect(),
        Err(_) => "unreadable".into(),
    }
}

/// The full resolved configuration: the scenario as parsed (defaults
/// filled in) and every vehicle file with its hash and parameters.
pub fn provenance(scn: &Scenario) -> Value {
    let base = scn.path.parent().unwrap_or(Path::new("."));
    let vehicles: Vec<Value> = scn
        .vehicles
        .keys()
        .map(|rel| {
            let path = base.join(rel);
            let parsed = std::fs::read_to_string(&path)
                .ok()
                .and_then(|t| vehicle::VehicleFile::parse(&t).ok())
                .and_then(|f| serde_json::to_value(f).ok())
                .unwrap_or(Value::Null);
            json!({"file": rel.display().to_string(), "sha256": sha256_file(&path), "parameters": parsed})
        })
        .collect();
    let fmus: Vec<Value> = scn
        .fmus
        .iter()
        .map(|(rel, d)| {
            json!({"file": rel.display().to_string(), "sha256": sha256_file(&base.join(rel)),
                   "model_name": d.model_name, "guid": d.guid, "fmi_version": d.fmi_version})
        })
        .collect();
    json!({"scenario": serde_json::to_value(&scn.file).unwrap_or(Value::Null), "vehicles": vehicles, "fmus": fmus})
}
