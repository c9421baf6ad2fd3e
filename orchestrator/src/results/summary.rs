//! `summary.json`, the record of one run: written once by `roadvib run`,
//! read back by `roadvib report`, `roadvib compare` and `roadvib validate`.
//!
//! The field names are the file's keys, which other tools and the tests
//! read: a field is renamed only together with them. Unknown keys are
//! ignored on reading, so that runs archived by older versions still read;
//! a missing required key is an error naming the file.

use crate::scenario::Coupling;
use serde::{Deserialize, Serialize};
use serde_json::Value;
use std::path::{Path, PathBuf};
use vehicle::SoilLoad;

/// The file name of a run's summary in its run folder.
pub const FILE: &str = "summary.json";

/// A run's `summary.json`: a finished run, or the note of one that stopped.
#[derive(Debug, Clone, PartialEq)]
pub enum Summary {
    /// Every pass was attempted (some may have failed: see their status).
    Complete(Box<RunSummary>),
    /// The run stopped before its end (written by the abandoned run).
    Incomplete(IncompleteRun),
}

/// The summary of a run that went to its end.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct RunSummary {
    /// Version of the `roadvib` that ran it.
    pub roadvib_version: String,
    /// Commit `roadvib` was built from (`-dirty` for a modified tree).
    pub git_commit: String,
    /// SHA-256 (hex) of the scenario file's bytes.
    pub scenario_sha256: String,
    /// The resolved configuration: the scenario as parsed (defaults filled
    /// in) and each vehicle and FMU file with its hash. Kept as JSON: it
    /// mirrors the scenario and vehicle files, whose schemas have their own
    /// types and grow over time; what is derived from a run reads it as
    /// [`super::config::ConfigRecord`].
    pub configuration: Value,
    /// Scenario name.
    pub scenario: String,
    /// Scenario file as given on the command line.
    pub scenario_file: String,
    /// Always true here (the other form is [`IncompleteRun`]).
    pub complete: bool,
    /// `co-simulation` or `in-process`.
    pub mode: String,
    /// Passes whose status is not `ok`.
    pub failed_passes: usize,
    /// Passes kept from an interrupted run (`--resume`); absent in runs
    /// made before resuming existed.
    #[serde(default)]
    pub resumed_passes: Vec<String>,
    /// Hash of every input of the run, which `--resume` compares; absent in
    /// runs made before resuming existed.
    pub inputs_sha256: Option<String>,
    /// The ground model and the coupling.
    pub solver: Solver,
    /// The passes in scenario order.
    pub passes: Vec<PassSummary>,
    /// Wall times of the run.
    pub wall_s: WallTime,
}

/// The ground model of a run and its coupling settings.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Solver {
    /// `fd` or `layered`.
    pub engine: String,
    /// What the layered engine models and leaves out (null for `fd`).
    pub layered: Value,
    /// Grid spacing of the scenario, m.
    pub h_m: f64,
    /// Soil time step, s (None for the layered engine).
    pub dt_s: Option<f64>,
    /// Grid cells (None for the layered engine).
    pub cells: Option<usize>,
    /// Soil substeps per coupling window (None for the layered engine).
    pub substeps_per_window: Option<usize>,
    /// Coupling window, s.
    pub window_s: f64,
    /// Soil threads.
    pub threads: usize,
    /// Which part of the tyre force the ground receives.
    pub soil_load: SoilLoad,
    /// The soil crate's plan of the FD grid (null for the layered engine).
    /// Kept as JSON: it is that crate's record, with its own fields; what is
    /// derived from a run reads it as [`super::config::PlanRecord`].
    pub plan: Value,
}

/// Wall times of a run, s.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct WallTime {
    /// From start to the summary, s.
    pub total: f64,
}

/// Whether a pass produced results.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PassStatus {
    /// The pass finished: its receivers have PPVs.
    Ok,
    /// The pass failed (see its error): no receivers.
    Failed,
}

impl PassStatus {
    /// The status as the file writes it.
    pub fn as_str(self) -> &'static str {
        match self {
            Self::Ok => "ok",
            Self::Failed => "failed",
        }
    }
}

/// One pass of a run.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct PassSummary {
    /// Pass name (its folder in the run folder).
    pub name: String,
    /// Whether it produced results.
    pub status: PassStatus,
    /// How its vehicles and the ground were coupled.
    pub coupling: Coupling,
    /// Its vehicles, in scenario order.
    pub vehicles: Vec<VehicleSummary>,
    /// Why it failed (failed passes only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub error: Option<String>,
    /// Receivers with their PPVs, in scenario order (empty for a failed
    /// pass, which writes none).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub receivers: Vec<ReceiverSummary>,
    /// Wall time of the pass, s.
    pub wall_s: f64,
    /// Process id of the soil server (co-simulation only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub soil_pid: Option<u32>,
    /// The soil server's `soil_timing.json` of the pass (co-simulation
    /// only): kernel time against time spent waiting for the vehicles.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub timing: Option<crate::io::soil_timing::SoilTiming>,
}

/// One vehicle of a pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct VehicleSummary {
    /// Name of the vehicle in the pass (the axle columns' prefix).
    pub name: String,
    /// Model kind (`quarter-car`, `half-car`, ..., or `fmu`).
    pub model: String,
    /// Speed, km/h.
    pub speed_kmh: f64,
    /// Lateral offset from the lane centre, m.
    pub lane_offset_m: f64,
    /// Undamped eigenfrequencies, Hz, ascending (built-in models only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub undamped_hz: Option<Vec<f64>>,
    /// Static load of each axle, N, front first (built-in models only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub static_axle_loads_n: Option<Vec<f64>>,
    /// The FMU file (FMU vehicles only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu: Option<String>,
    /// The FMU's model name (FMU vehicles only).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub fmu_model_name: Option<String>,
}

/// One receiver of a finished pass.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReceiverSummary {
    /// Receiver name (the prefix of its `receivers.csv` columns).
    pub name: String,
    /// Distance from the road centre line, m.
    pub x_m: f64,
    /// Position along the road, m.
    pub y_m: f64,
    /// Depth below the surface, m (0 on the surface).
    pub depth_m: f64,
    /// Peak particle velocity per component.
    pub ppv_mm_s: Ppv,
}

/// Peak |v| of each velocity component of a receiver, mm/s; None where
/// `receivers.csv` has no column for it.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Ppv {
    /// Of vx (across the road), mm/s.
    pub x: Option<f64>,
    /// Of vy (along the road), mm/s.
    pub y: Option<f64>,
    /// Of vz (up), mm/s.
    pub z: Option<f64>,
}

impl Ppv {
    /// x, y, z in mm/s, NaN where absent.
    pub fn xyz(&self) -> [f64; 3] {
        [self.x, self.y, self.z].map(|v| v.unwrap_or(f64::NAN))
    }
}

/// What a run that stopped before its end leaves as its summary.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct IncompleteRun {
    /// Always false here (the other form is [`RunSummary`]).
    pub complete: bool,
    /// Why the run stopped.
    pub error: String,
    /// Scenario name.
    pub scenario: String,
}

/// Why a `summary.json` could not be read or written.
#[derive(Debug, thiserror::Error)]
pub enum SummaryError {
    /// The file could not be read or written.
    #[error("{}: {source}", path.display())]
    File {
        /// The file.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The file is not JSON.
    #[error("{}: not JSON: {source}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// Where and why it is not JSON.
        source: serde_json::Error,
    },
    /// A required key is missing or has the wrong type (serde's message
    /// names the key).
    #[error("{}: not a run summary: {source}", path.display())]
    Field {
        /// The file.
        path: PathBuf,
        /// The key and where.
        source: serde_json::Error,
    },
    /// The run stopped before its end, so there are no results to read.
    #[error("{}: the run did not finish ({error})", path.display())]
    Incomplete {
        /// The file.
        path: PathBuf,
        /// Why the run stopped, as it recorded.
        error: String,
    },
}

impl Summary {
    /// Reads `dir/summary.json`.
    pub fn read(dir: &Path) -> Result<Self, SummaryError> {
        let path = dir.join(FILE);
        let text = std::fs::read_to_string(&path).map_err(|source| SummaryError::File {
            path: path.clone(),
            source,
        })?;
        let value: Value = serde_json::from_str(&text).map_err(|source| SummaryError::Parse {
            path: path.clone(),
            source,
        })?;
        let field = |source| SummaryError::Field {
            path: path.clone(),
            source,
        };
        // The two forms differ in `complete`; reading the one it names
        // gives serde's message about the key that is missing from it.
        #[derive(Deserialize)]
        struct Form {
            complete: bool,
        }
        let form: Form = Form::deserialize(&value).map_err(field)?;
        Ok(if form.complete {
            Self::Complete(Box::new(RunSummary::deserialize(&value).map_err(field)?))
        } else {
            Self::Incomplete(IncompleteRun::deserialize(&value).map_err(field)?)
        })
    }

    /// The summary of the finished run, or why there is none.
    pub fn complete(self, dir: &Path) -> Result<RunSummary, SummaryError> {
        match self {
            Self::Complete(s) => Ok(*s),
            Self::Incomplete(i) => Err(SummaryError::Incomplete {
                path: dir.join(FILE),
                error: i.error,
            }),
        }
    }

    /// Scenario name.
    pub fn scenario(&self) -> &str {
        match self {
            Self::Complete(s) => &s.scenario,
            Self::Incomplete(i) => &i.scenario,
        }
    }
}

impl RunSummary {
    /// Reads `dir/summary.json` of a finished run.
    pub fn read(dir: &Path) -> Result<Self, SummaryError> {
        Summary::read(dir)?.complete(dir)
    }

    /// Writes the summary to `dir/summary.json`, pretty printed.
    pub fn write(&self, dir: &Path) -> Result<(), SummaryError> {
        write(dir, self, true)
    }

    /// The passes whose status is `ok`.
    pub fn ok_passes(&self) -> impl Iterator<Item = &PassSummary> {
        self.passes.iter().filter(|p| p.status == PassStatus::Ok)
    }
}

impl IncompleteRun {
    /// The note of a run of `scenario` that stopped because of `error`.
    pub fn new(scenario: &str, error: &str) -> Self {
        Self {
            complete: false,
            error: error.into(),
            scenario: scenario.into(),
        }
    }

    /// Writes the note to `dir/summary.json`, on one line.
    pub fn write(&self, dir: &Path) -> Result<(), SummaryError> {
        write(dir, self, false)
    }
}

/// Writes `value` as `dir/summary.json`.
fn write(dir: &Path, value: &impl Serialize, pretty: bool) -> Result<(), SummaryError> {
    let path = dir.join(FILE);
    // Through a JSON value, whose map orders keys by name: the file keeps
    // the key order of the runs already archived, so they diff cleanly.
    let value = serde_json::to_value(value).expect("a summary serialises");
    let text = if pretty {
        serde_json::to_string_pretty(&value)
    } else {
        serde_json::to_string(&value)
    }
    .expect("a JSON value serialises");
    std::fs::write(&path, text).map_err(|source| SummaryError::File { path, source })
}

/// A run of two passes, one failed, for tests of the summary's readers.
#[cfg(test)]
pub(crate) fn example() -> RunSummary {
    let vehicle = VehicleSummary {
        name: "truck".into(),
        model: "half-car".into(),
        speed_kmh: 30.0,
        lane_offset_m: 0.0,
        undamped_hz: Some(vec![1.4, 10.8]),
        static_axle_loads_n: Some(vec![29_000.0, 69_000.0]),
        fmu: None,
        fmu_model_name: None,
    };
    let ok = PassSummary {
        name: "30kmh".into(),
        status: PassStatus::Ok,
        coupling: Coupling::OneWay,
        vehicles: vec![vehicle.clone()],
        error: None,
        receivers: vec![ReceiverSummary {
            name: "x4".into(),
            x_m: 4.0,
            y_m: 0.95,
            depth_m: 0.0,
            ppv_mm_s: Ppv {
                x: Some(0.58),
                y: None,
                z: Some(1.94),
            },
        }],
        wall_s: 12.5,
        soil_pid: Some(4242),
        timing: Some(crate::io::soil_timing::SoilTiming::of(
            10, 13, 1000, 0.5, 0.1,
        )),
    };
    let failed = PassSummary {
        name: "60kmh".into(),
        status: PassStatus::Failed,
        error: Some("the vehicle process exited".into()),
        receivers: Vec::new(),
        soil_pid: None,
        timing: None,
        ..ok.clone()
    };
    RunSummary {
        roadvib_version: "0.1.0".into(),
        git_commit: "abc".into(),
        scenario_sha256: "00".into(),
        configuration: serde_json::json!({"scenario": {"name": "s"}}),
        scenario: "s".into(),
        scenario_file: "s.toml".into(),
        complete: true,
        mode: "co-simulation".into(),
        failed_passes: 1,
        resumed_passes: vec!["30kmh".into()],
        inputs_sha256: Some("11".into()),
        solver: Solver {
            engine: "fd".into(),
            layered: Value::Null,
            h_m: 0.25,
            dt_s: Some(3.8e-5),
            cells: Some(1000),
            substeps_per_window: Some(13),
            window_s: 5e-4,
            threads: 2,
            soil_load: SoilLoad::default(),
            plan: serde_json::json!({"nx": 10}),
        },
        passes: vec![ok, failed],
        wall_s: WallTime { total: 13.0 },
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scratch(name: &str) -> PathBuf {
        let dir =
            std::env::temp_dir().join(format!("roadvib-summary-{name}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&dir);
        std::fs::create_dir_all(&dir).unwrap();
        dir
    }

    #[test]
    fn a_summary_reads_back_as_written() {
        let dir = scratch("round-trip");
        let s = example();
        s.write(&dir).unwrap();
        assert_eq!(
            Summary::read(&dir).unwrap(),
            Summary::Complete(Box::new(s.clone()))
        );
        assert_eq!(RunSummary::read(&dir).unwrap(), s);
        assert_eq!(s.ok_passes().count(), 1);
    }

    #[test]
    fn an_incomplete_run_reads_back_and_is_no_run_summary() {
        let dir = scratch("incomplete");
        let i = IncompleteRun::new("s", "interrupted");
        i.write(&dir).unwrap();
        assert_eq!(
            std::fs::read_to_string(dir.join(FILE)).unwrap(),
            r#"{"complete":false,"error":"interrupted","scenario":"s"}"#
        );
        assert_eq!(Summary::read(&dir).unwrap(), Summary::Incomplete(i));
        let e = RunSummary::read(&dir).unwrap_err();
        assert!(matches!(e, SummaryError::Incomplete { .. }), "{e}");
    }

    #[test]
    fn a_missing_key_is_an_error_naming_the_file_and_the_key() {
        let dir = scratch("missing");
        let mut v = serde_json::to_value(example()).unwrap();
        v["passes"][0]["receivers"][0]
            .as_object_mut()
            .unwrap()
            .remove("x_m");
        std::fs::write(dir.join(FILE), v.to_string()).unwrap();
        let e = Summary::read(&dir).unwrap_err();
        let SummaryError::Field { path, .. } = &e else {
            panic!("not a field error: {e}");
        };
        assert_eq!(path, &dir.join(FILE));
        let text = e.to_string();
        assert!(
            text.contains(&dir.join(FILE).display().to_string()),
            "{text}"
        );
        assert!(text.contains("missing field `x_m`"), "{text}");
    }

    #[test]
    fn unknown_keys_are_ignored() {
        let dir = scratch("unknown");
        let mut v = serde_json::to_value(example()).unwrap();
        v["a_later_key"] = serde_json::json!(1);
        v["passes"][0]["another"] = serde_json::json!("x");
        std::fs::write(dir.join(FILE), v.to_string()).unwrap();
        assert_eq!(RunSummary::read(&dir).unwrap(), example());
    }

    #[test]
    fn every_archived_run_reads() {
        let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/validation/runs");
        let mut n = 0;
        for e in std::fs::read_dir(&runs).unwrap() {
            let dir = e.unwrap().path();
            if !dir.join(FILE).is_file() {
                continue;
            }
            let s = RunSummary::read(&dir).unwrap_or_else(|e| panic!("{e}"));
            assert!(!s.passes.is_empty(), "{}", dir.display());
            assert!(
                s.ok_passes().all(|p| !p.receivers.is_empty()),
                "{}",
                dir.display()
            );
            n += 1;
        }
        assert!(n > 0, "no archived runs in {}", runs.display());
    }

    /// Reading then writing an archived summary gives its keys and values
    /// back: the struct drops nothing that the writer writes.
    #[test]
    fn an_archived_summary_rewrites_to_the_same_json() {
        let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/validation/runs");
        for e in std::fs::read_dir(&runs).unwrap() {
            let dir = e.unwrap().path();
            if !dir.join(FILE).is_file() {
                continue;
            }
            let text = std::fs::read_to_string(dir.join(FILE)).unwrap();
            let mut before: Value = serde_json::from_str(&text).unwrap();
            let after = serde_json::to_value(RunSummary::read(&dir).unwrap()).unwrap();
            // Written since those runs were archived.
            let obj = before.as_object_mut().unwrap();
            obj.entry("resumed_passes").or_insert(serde_json::json!([]));
            obj.entry("inputs_sha256").or_insert(Value::Null);
            assert_eq!(before, after, "{}", dir.display());
        }
    }
}
