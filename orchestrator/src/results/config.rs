//! The configuration and the soil plan that `summary.json` records, read
//! back as types by what is derived from a run (the assessment, the maps'
//! road outlines, `report.md`, the seed study's checks).
//!
//! The summary writes both from the scenario's and the soil crate's own
//! types. These records read the part the derived products use: their
//! tables ignore unknown keys and take missing ones as absent, like the
//! summary itself, so that runs archived by older versions still read; the
//! road and the assessment are read as the scenario's own types.

use super::summary::RunSummary;
use crate::scenario::AssessmentSpec;
use serde::Deserialize;
use serde::de::IgnoredAny;
use vehicle::road::RoadSpec;

/// The run's configuration as recorded (`configuration` in `summary.json`).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct ConfigRecord {
    /// The scenario as parsed, defaults filled in.
    pub scenario: ScenarioRecord,
}

/// `configuration.scenario`: the parts of the scenario file the results read.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct ScenarioRecord {
    /// Free text of the scenario.
    pub description: Option<String>,
    /// The scenario's road (`[road]`).
    pub road: RoadSpec,
    /// The passes (`[[pass]]`), in scenario order.
    #[serde(rename = "pass")]
    pub passes: Vec<PassRecord>,
    /// The ground model (`[soil]`; absent for a vehicle-only run).
    pub soil: Option<SoilRecord>,
    /// The limits the PPV is checked against (`[assessment]`).
    pub assessment: Option<AssessmentSpec>,
}

/// One `[[pass]]` of the configuration.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct PassRecord {
    /// Pass name.
    pub name: String,
    /// The pass's own road, if it has one.
    pub road: Option<RoadSpec>,
}

/// `configuration.scenario.soil`: what the results read of the ground.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct SoilRecord {
    /// Highest frequency the grid resolves, Hz.
    pub f_max_hz: Option<f64>,
    /// The pavement strip under the road.
    pub pavement: Option<PavementRecord>,
}

/// `configuration.scenario.soil.pavement`.
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct PavementRecord {
    /// Total road width centred on x = 0, m.
    pub width_m: Option<f64>,
}

/// Why a run's recorded configuration or soil plan does not read.
#[derive(Debug, thiserror::Error)]
pub enum RecordError {
    /// `configuration` does not have the form of a scenario.
    #[error("key `configuration`: {0}")]
    Configuration(#[source] serde_json::Error),
    /// `solver.plan` does not have the form of the soil's plan.
    #[error("key `solver.plan`: {0}")]
    Plan(#[source] serde_json::Error),
}

impl ConfigRecord {
    /// The configuration `summary` records.
    pub fn of(summary: &RunSummary) -> Result<Self, RecordError> {
        ConfigRecord::deserialize(&summary.configuration).map_err(RecordError::Configuration)
    }
}

impl ScenarioRecord {
    /// The road of pass `pass`: its own if it has one, else the scenario's.
    pub fn road_of(&self, pass: &str) -> &RoadSpec {
        self.passes
            .iter()
            .find(|p| p.name == pass)
            .and_then(|p| p.road.as_ref())
            .unwrap_or(&self.road)
    }
}

/// The soil crate's plan of the FD grid as recorded (`solver.plan`; null
/// for the layered engine, which reads as every field absent).
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct PlanRecord {
    /// Grid nodes along x (absorbing layers included).
    pub nx: Option<usize>,
    /// Grid nodes along y.
    pub ny: Option<usize>,
    /// Grid nodes in depth.
    pub nz: Option<usize>,
    /// Spatial order of the scheme.
    pub order: Option<u32>,
    /// Courant number vp_max dt / h used.
    pub courant: Option<f64>,
    /// The scheme's Courant number limit.
    pub cfl_limit: Option<f64>,
    /// Layer setting the time step.
    pub dt_limiting_layer: Option<String>,
    /// Smallest points per shear wavelength.
    pub min_points_per_wavelength: Option<f64>,
    /// Layer with the smallest points per wavelength.
    pub ppw_limiting_layer: Option<String>,
    /// The scheme's required points per wavelength.
    pub required_points_per_wavelength: Option<f64>,
    /// Per-layer resolution, top down.
    pub layers: Vec<LayerRecord>,
    /// The grid blocks, top down (one for a uniform grid).
    pub blocks: Vec<IgnoredAny>,
    /// Local time stepping of the pavement region, if any.
    pub lts: Option<IgnoredAny>,
    /// Steps of each deeper block per step of the top block.
    pub lower_substeps: Option<u64>,
}

/// One layer of [`PlanRecord::layers`].
#[derive(Debug, Clone, Default, Deserialize)]
#[serde(default)]
pub struct LayerRecord {
    /// Layer name.
    pub name: String,
    /// P-wave speed, m/s.
    pub vp_m_s: Option<f64>,
    /// Shear-wave speed, m/s.
    pub vs_m_s: Option<f64>,
    /// Density, kg/m³.
    pub density_kg_m3: Option<f64>,
    /// Points per shear wavelength at f_max.
    pub points_per_wavelength: Option<f64>,
}

impl PlanRecord {
    /// The plan `summary` records.
    pub fn of(summary: &RunSummary) -> Result<Self, RecordError> {
        if summary.solver.plan.is_null() {
            return Ok(PlanRecord::default());
        }
        PlanRecord::deserialize(&summary.solver.plan).map_err(RecordError::Plan)
    }

    /// Whether the grid has more than one block or a part at its own time
    /// step.
    pub fn has_blocks_or_own_steps(&self) -> bool {
        self.blocks.len() > 1 || self.lts.is_some() || self.lower_substeps.unwrap_or(1) > 1
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::scenario::Scenario;
    use std::path::Path;

    /// Every shipped scenario, as `roadvib run` records it, reads back with
    /// the values of the scenario itself.
    #[test]
    fn every_shipped_configuration_reads_back_as_its_scenario() {
        let dir = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios");
        let mut read = 0;
        for entry in std::fs::read_dir(&dir).unwrap() {
            let path = entry.unwrap().path();
            if path.extension().is_none_or(|e| e != "toml") {
                continue;
            }
            let scn = Scenario::load(&path).unwrap();
            let json = crate::run::summary::provenance(&scn);
            let rec = ConfigRecord::deserialize(&json).unwrap().scenario;
            let file = &scn.file;
            let name = path.display();
            assert_eq!(rec.description, file.description, "{name}");
            assert_eq!(rec.road, file.road, "{name}");
            assert_eq!(rec.passes.len(), file.passes.len(), "{name}");
            for (r, p) in rec.passes.iter().zip(&file.passes) {
                assert_eq!(r.name, p.name, "{name}");
                assert_eq!(r.road, p.road, "{name}");
                assert_eq!(rec.road_of(&p.name), p.road.as_ref().unwrap_or(&file.road));
            }
            let soil = file.soil.as_ref();
            let rsoil = rec.soil.as_ref();
            assert_eq!(rsoil.and_then(|s| s.f_max_hz), soil.map(|s| s.f_max_hz));
            assert_eq!(
                rsoil.and_then(|s| s.pavement.as_ref()?.width_m),
                soil.and_then(|s| Some(s.pavement.as_ref()?.width_m)),
                "{name}"
            );
            let a = rec.assessment.as_ref().unwrap();
            assert_eq!(a.din4150_class, file.assessment.din4150_class);
            assert_eq!(a.user_limit_mm_s, file.assessment.user_limit_mm_s);
            for o in &file.road.obstacles {
                let tagged = serde_json::to_value(o).unwrap();
                assert_eq!(tagged["kind"], o.kind().name(), "{name}");
            }
            read += 1;
        }
        assert!(read >= 5, "only {read} scenarios in {}", dir.display());
    }

    /// Every archived run's configuration and soil plan read as records.
    #[test]
    fn every_archived_run_reads_as_records() {
        let runs = Path::new(env!("CARGO_MANIFEST_DIR")).join("../docs/validation/runs");
        let mut n = 0;
        for e in std::fs::read_dir(&runs).unwrap() {
            let dir = e.unwrap().path();
            if !dir.join(crate::results::summary::FILE).is_file() {
                continue;
            }
            let s = RunSummary::read(&dir).unwrap();
            let config = ConfigRecord::of(&s).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            let plan = PlanRecord::of(&s).unwrap_or_else(|e| panic!("{}: {e}", dir.display()));
            assert!(!config.scenario.passes.is_empty(), "{}", dir.display());
            assert_eq!(
                plan.nx.is_some(),
                s.solver.engine == "fd",
                "{}",
                dir.display()
            );
            n += 1;
        }
        assert!(n > 0, "no archived runs in {}", runs.display());
    }

    /// The soil's plan, as the summary records it, reads back with its own
    /// values; the layered engine's null plan reads as absent.
    #[test]
    fn the_soil_plan_reads_back_and_null_is_absent() {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/quick.toml");
        let scn = Scenario::load(&path).unwrap();
        let spec = scn.file.soil.as_ref().unwrap();
        let plan = soil::plan(spec, &scn.file.receivers, 0.0005).unwrap();
        let rec = PlanRecord::deserialize(serde_json::to_value(&plan).unwrap()).unwrap();
        assert_eq!(
            (rec.nx, rec.ny, rec.nz, rec.order),
            (
                Some(plan.nx),
                Some(plan.ny),
                Some(plan.nz),
                Some(plan.order)
            )
        );
        assert_eq!(rec.courant, Some(plan.courant));
        assert_eq!(rec.cfl_limit, Some(plan.cfl_limit));
        assert_eq!(
            rec.dt_limiting_layer.as_deref(),
            Some(&*plan.dt_limiting_layer)
        );
        assert_eq!(
            rec.ppw_limiting_layer.as_deref(),
            Some(&*plan.ppw_limiting_layer)
        );
        assert_eq!(
            rec.min_points_per_wavelength,
            Some(plan.min_points_per_wavelength)
        );
        assert_eq!(
            rec.required_points_per_wavelength,
            Some(plan.required_points_per_wavelength)
        );
        assert_eq!(rec.layers.len(), plan.layers.len());
        for (r, l) in rec.layers.iter().zip(&plan.layers) {
            assert_eq!(r.name, l.name);
            assert_eq!(r.vs_m_s, Some(l.vs_m_s));
            assert_eq!(r.points_per_wavelength, Some(l.points_per_wavelength));
        }
        assert_eq!(rec.blocks.len(), plan.blocks.len());
        assert_eq!(rec.lts.is_some(), plan.lts.is_some());
        assert_eq!(rec.lower_substeps, Some(plan.lower_substeps as u64));
        assert_eq!(
            rec.has_blocks_or_own_steps(),
            plan.blocks.len() > 1 || plan.time_stepping() == soil::TimeStepping::Local
        );
        let mut summary = crate::results::summary::example();
        summary.solver.plan = serde_json::Value::Null;
        let layered = PlanRecord::of(&summary).unwrap();
        assert_eq!((layered.nx, layered.courant), (None, None));
        assert!(!layered.has_blocks_or_own_steps());
        summary.solver.plan = serde_json::json!({"nx": "ten"});
        let err = PlanRecord::of(&summary).unwrap_err().to_string();
        assert!(err.contains("solver.plan"), "{err}");
    }
}
