//! The seed study as a list of runs: which shipped scenario each run starts
//! from and what it changes (engine, grid, contact law, tyre, coupling).
//!
//! A study's scenario is derived from the shipped file by editing its TOML
//! tree, never by a second hand-written copy, so the shipped scenarios stay
//! the one source of the study's ground, truck and obstacles.

use std::path::{Path, PathBuf};
use toml::Value;

/// Which engine the sweep-type studies (speed sweep, speed reducers,
/// suspensions, contact variants) use.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyPlan {
    /// Every study on the finite-difference grid (hours on 2 cores).
    Full,
    /// The sweep-type studies on the layered (thin-layer) engine, seconds
    /// each; the validation pass, its two-way run and the grid-convergence
    /// run stay on the FD grid.
    Fast,
}

/// The grid every study runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum StudyGrid {
    /// The shipped scenarios' grids (h = 0.25 m for 40 Hz).
    Shipped,
    /// h = 1 m for 10 Hz on a reduced domain: a smoke test of the whole
    /// chain in about a minute, not a result.
    Coarse,
}

/// The ratio of the finer grid's spacing to the study grid's in the
/// grid-convergence run (0.25 m -> 0.2 m on the shipped grid). A factor 0.8
/// instead of 0.5 keeps the finer run at about 2.4 times the cost of the
/// validation pass (cells x 1.95, steps x 1.25) instead of 16 times.
pub const FINE_GRID_FACTOR: f64 = 0.8;

/// Footprint length of the footprint-filtered tyre variant, m (physics.md
/// section 4: 0.2-0.3 m for a truck tyre).
pub const FOOTPRINT_M: f64 = 0.25;

/// The engine a study runs on (`[soil] engine`).
pub use soil::Engine;

/// What a study changes in its shipped scenario.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Edit {
    /// Keep only this pass.
    pub only_pass: Option<&'static str>,
    /// `contact` of every pass.
    pub contact: Option<&'static str>,
    /// `tyre = { footprint_m }` of every vehicle, m.
    pub footprint_m: Option<f64>,
    /// `coupling` of every pass.
    pub coupling: Option<&'static str>,
    /// Grid spacing factor against the scenario's `h_m`.
    pub h_factor: Option<f64>,
    /// The uniform reference grid (`[soil.grid] kind = "uniform"`, one time
    /// step) instead of the default blocks at their own steps.
    pub uniform_grid: bool,
}

/// What a study is for; decides where the report puts it.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Role {
    /// The seed's validation pass (30 km/h over the plateau).
    Validation,
    /// The validation pass on the other engine.
    OtherEngine,
    /// The validation pass with two-way coupling.
    TwoWay,
    /// The validation pass on the finer grid.
    FineGrid,
    /// Table 4: four speeds.
    SpeedSweep,
    /// The speed sweep on the other engine (the layered one, in the full
    /// plan): a check of Table 4's attenuation that has neither the FD
    /// grid's lateral boundaries nor its finite depth.
    SweepOtherEngine,
    /// The three speed reducers.
    Reducers,
    /// Air against leaf suspension.
    Suspensions,
    /// A contact variant of the validation pass.
    ValidationContact,
    /// A contact variant of the short hump.
    HumpContact,
    /// The validation pass on the uniform reference grid.
    UniformGrid,
    /// The short hump on the uniform reference grid.
    HumpUniformGrid,
}

/// One run of the study.
#[derive(Debug, Clone, PartialEq)]
pub struct Study {
    /// Folder and file name (`DIR/runs/<id>`, `DIR/scenarios/<id>.toml`);
    /// a sweep-type study on the layered engine ends in `-layered`, so the
    /// full and the fast plan can share one study folder (and its FD runs).
    pub id: String,
    /// Shipped scenario it starts from (file name in the scenarios folder).
    pub scenario: &'static str,
    /// One line for the report.
    pub what: &'static str,
    /// Its role in the report.
    pub role: Role,
    /// Its engine.
    pub engine: Engine,
    /// What it changes.
    pub edit: Edit,
}

/// The passes of `speed-sweep.toml` the full plan runs as studies of their
/// own (pass name, study id, what); its 30 km/h pass is the validation pass.
pub const SWEEP_FD_PASSES: [(&str, &str, &str); 3] = [
    (
        "15kmh",
        "speed-sweep-15kmh",
        "15 km/h over the plateau (Table 4)",
    ),
    (
        "45kmh",
        "speed-sweep-45kmh",
        "45 km/h over the plateau (Table 4)",
    ),
    (
        "60kmh",
        "speed-sweep-60kmh",
        "60 km/h over the plateau (Table 4)",
    ),
];

/// The pass of `speed-reducers.toml` that is the short hump (case 2).
pub const HUMP_PASS: &str = "case2-short-hump";

/// A study of `scenario` (a shipped file) with `edit`.
fn study(
    id: &str,
    scenario: &'static str,
    what: &'static str,
    role: Role,
    engine: Engine,
    edit: Edit,
) -> Study {
    Study {
        id: id.into(),
        scenario,
        what,
        role,
        engine,
        edit,
    }
}

/// The validation scenario and the speed reducers' (shipped files).
const VALIDATION: &str = "lombaert2003-plateau.toml";
const REDUCERS: &str = "speed-reducers.toml";

/// `edit` on the short hump only.
fn hump(edit: Edit) -> Edit {
    Edit {
        only_pass: Some(HUMP_PASS),
        ..edit
    }
}

/// The uniform reference grid.
fn uniform() -> Edit {
    Edit {
        uniform_grid: true,
        ..Edit::default()
    }
}

/// The studies both plans run (the contact variants, reducers and
/// suspensions on `sweep`'s engine), in their order before the sort.
fn common_studies(sweep: Engine) -> Vec<Study> {
    use Role::*;
    let (v, reducers) = (VALIDATION, REDUCERS);
    let e = Edit::default;
    let unilateral = || Edit {
        contact: Some("unilateral"),
        ..e()
    };
    let footprint = || Edit {
        footprint_m: Some(FOOTPRINT_M),
        ..e()
    };
    vec![
        study(
            "validation-layered",
            v,
            "validation pass, layered engine",
            OtherEngine,
            Engine::Layered,
            e(),
        ),
        study(
            "speed-reducers",
            reducers,
            "cases 1-3 at 36 km/h",
            Reducers,
            sweep,
            e(),
        ),
        study(
            "suspensions",
            "suspensions.toml",
            "air against leaf suspension over case 2 at 36 km/h",
            Suspensions,
            sweep,
            e(),
        ),
        study(
            "validation-unilateral",
            v,
            "validation pass, unilateral (lift-off) contact",
            ValidationContact,
            sweep,
            unilateral(),
        ),
        study(
            "validation-footprint",
            v,
            "validation pass, footprint-filtered tyre",
            ValidationContact,
            sweep,
            footprint(),
        ),
        study(
            "hump-unilateral",
            reducers,
            "short hump, unilateral (lift-off) contact",
            HumpContact,
            sweep,
            hump(unilateral()),
        ),
        study(
            "hump-footprint",
            reducers,
            "short hump, footprint-filtered tyre",
            HumpContact,
            sweep,
            hump(footprint()),
        ),
        study(
            "validation",
            v,
            "validation pass: Volvo FL6, 30 km/h, plateau, FD",
            Validation,
            Engine::Fd,
            e(),
        ),
        study(
            "validation-two-way",
            v,
            "validation pass, two-way coupling",
            TwoWay,
            Engine::Fd,
            Edit {
                coupling: Some("two-way"),
                ..e()
            },
        ),
        study(
            "validation-fine",
            v,
            "validation pass on the finer grid",
            FineGrid,
            Engine::Fd,
            Edit {
                h_factor: Some(FINE_GRID_FACTOR),
                ..e()
            },
        ),
        study(
            "validation-uniform",
            v,
            "validation pass on the uniform reference grid",
            UniformGrid,
            Engine::Fd,
            uniform(),
        ),
    ]
}

/// The studies of `plan`, in the order they run: the fast ones first, so a
/// mistake shows before hours of FD work.
pub fn studies(plan: StudyPlan) -> Vec<Study> {
    use Role::*;
    let sweep = match plan {
        StudyPlan::Full => Engine::Fd,
        StudyPlan::Fast => Engine::Layered,
    };
    let e = Edit::default;
    let mut list = common_studies(sweep);
    match plan {
        // seconds on the layered engine: the shipped sweep as it is, one
        // soil process for the four passes
        StudyPlan::Fast => list.insert(
            1,
            study(
                "speed-sweep",
                "speed-sweep.toml",
                "15, 30, 45, 60 km/h over the plateau (Table 4)",
                SpeedSweep,
                sweep,
                e(),
            ),
        ),
        // Hours on the FD grid: one study per speed, so that each finished
        // speed is kept (and archived) on its own, and the 30 km/h column is
        // the validation pass, which is the same run (a test checks that the
        // shipped files agree).
        StudyPlan::Full => {
            // the short hump's default grid is the speed-reducers study's, on
            // FD in the full plan only
            list.push(study(
                "hump-uniform",
                REDUCERS,
                "short hump on the uniform reference grid",
                HumpUniformGrid,
                Engine::Fd,
                hump(uniform()),
            ));
            // seconds: the whole sweep on the layered engine, beside the FD one
            list.insert(
                1,
                study(
                    "speed-sweep",
                    "speed-sweep.toml",
                    "15, 30, 45, 60 km/h over the plateau, layered engine (a check of Table 4)",
                    SweepOtherEngine,
                    Engine::Layered,
                    e(),
                ),
            );
            for (k, &(pass, id, what)) in SWEEP_FD_PASSES.iter().enumerate() {
                let edit = Edit {
                    only_pass: Some(pass),
                    ..e()
                };
                list.insert(
                    1 + k,
                    study(id, "speed-sweep.toml", what, SpeedSweep, sweep, edit),
                );
            }
        }
    }
    for s in &mut list {
        // the fast plan's sweep and the full plan's check are one study
        if s.engine == Engine::Layered && s.role != OtherEngine {
            s.id.push_str("-layered");
        }
    }
    // In the full plan the FD studies run before the long sweeps too, so the
    // validation pass is the first FD result to look at, and the default
    // grid's checks against the uniform grid come next.
    if plan == StudyPlan::Full {
        list.sort_by_key(|s| match s.role {
            OtherEngine | SweepOtherEngine => 0,
            Validation => 1,
            UniformGrid | Reducers | HumpUniformGrid => 2,
            _ => 3,
        });
    }
    list
}

/// Why a study's scenario could not be derived.
#[derive(Debug, thiserror::Error)]
pub enum PlanError {
    /// The shipped scenario could not be read.
    #[error("{}: cannot read: {source}", path.display())]
    Read {
        /// The file.
        path: PathBuf,
        /// The reason.
        source: std::io::Error,
    },
    /// The shipped scenario is not valid TOML.
    #[error("{}: {message}", path.display())]
    Parse {
        /// The file.
        path: PathBuf,
        /// The reader's message.
        message: String,
    },
    /// The shipped scenario lacks what the edit changes.
    #[error("{}: {message}", path.display())]
    Shape {
        /// The file.
        path: PathBuf,
        /// What is missing.
        message: String,
    },
}

/// The TOML text of `study`'s scenario, derived from the shipped file in
/// `scenarios_dir` with relative `file` paths made absolute (the derived
/// file is written elsewhere).
pub fn scenario_text(
    study: &Study,
    scenarios_dir: &Path,
    grid: StudyGrid,
) -> Result<String, PlanError> {
    let path = scenarios_dir.join(study.scenario);
    let text = std::fs::read_to_string(&path).map_err(|source| PlanError::Read {
        path: path.clone(),
        source,
    })?;
    let mut doc: toml::Table = toml::from_str(&text).map_err(|e| PlanError::Parse {
        path: path.clone(),
        message: e.to_string(),
    })?;
    let shape = |message: String| PlanError::Shape {
        path: path.clone(),
        message,
    };
    let base = scenarios_base(scenarios_dir)
        .map_err(|e| shape(format!("cannot resolve the scenario folder: {e}")))?;
    absolutize_files(&mut doc, Path::new(&base));
    apply(&mut doc, study, grid).map_err(|e| shape(e.to_string()))?;
    toml::to_string(&doc).map_err(|e| shape(format!("cannot write the derived scenario: {e}")))
}

/// The absolute folder, as text without a trailing `/`, that the derived
/// scenarios' `file` paths start with.
pub fn scenarios_base(scenarios_dir: &Path) -> std::io::Result<String> {
    let abs = std::path::absolute(scenarios_dir)?;
    let text = abs.to_string_lossy();
    let trimmed = text.trim_end_matches('/');
    Ok(if trimmed.is_empty() { "/" } else { trimmed }.to_string())
}

/// What a shipped scenario lacks that a study's edit changes.
#[derive(Debug, thiserror::Error)]
enum Missing {
    #[error("no [[pass]]")]
    Passes,
    #[error("no pass named {0:?}")]
    PassNamed(&'static str),
    #[error("a [[pass]] is not a table")]
    PassTable,
    #[error("no [soil]")]
    Soil,
    #[error("no soil.h_m")]
    SoilH,
}

/// Applies the study's engine and edit, and the coarse grid, to `doc`.
fn apply(doc: &mut toml::Table, study: &Study, grid: StudyGrid) -> Result<(), Missing> {
    let edit = &study.edit;
    if let Some(Value::String(name)) = doc.get("name").cloned() {
        doc.insert("name".into(), Value::String(format!("{name}.{}", study.id)));
    }
    let passes = doc
        .get_mut("pass")
        .and_then(Value::as_array_mut)
        .ok_or(Missing::Passes)?;
    if let Some(keep) = edit.only_pass {
        passes.retain(|p| p.get("name").and_then(Value::as_str) == Some(keep));
        if passes.is_empty() {
            return Err(Missing::PassNamed(keep));
        }
    }
    for p in passes.iter_mut() {
        let p = p.as_table_mut().ok_or(Missing::PassTable)?;
        if let Some(c) = edit.contact {
            p.insert("contact".into(), Value::String(c.into()));
            // a vehicle's own contact law would override the pass's
            for v in vehicles_mut(p) {
                v.remove("contact");
            }
        }
        if let Some(c) = edit.coupling {
            p.insert("coupling".into(), Value::String(c.into()));
        }
        if let Some(len) = edit.footprint_m {
            for v in vehicles_mut(p) {
                let mut t = toml::Table::new();
                t.insert("footprint_m".into(), Value::Float(len));
                v.insert("tyre".into(), Value::Table(t));
            }
        }
    }
    if grid == StudyGrid::Coarse {
        // a smoke test draws no snapshot maps
        let mut output = toml::Table::new();
        output.insert("snapshots".into(), Value::Integer(0));
        doc.insert("output".into(), Value::Table(output));
    }
    let soil = doc
        .get_mut("soil")
        .and_then(Value::as_table_mut)
        .ok_or(Missing::Soil)?;
    soil.insert("engine".into(), Value::String(study.engine.as_str().into()));
    // the layered engine has no grid: it keeps the shipped settings
    if grid == StudyGrid::Coarse && study.engine == Engine::Fd {
        coarsen(soil);
    }
    if let Some(f) = edit.h_factor {
        let h = soil
            .get("h_m")
            .and_then(Value::as_float)
            .ok_or(Missing::SoilH)?;
        soil.insert("h_m".into(), Value::Float(round6(h * f)));
    }
    if edit.uniform_grid {
        let mut g = toml::Table::new();
        g.insert("kind".into(), Value::String("uniform".into()));
        g.insert("time_stepping".into(), Value::String("global".into()));
        soil.insert("grid".into(), Value::Table(g));
    }
    Ok(())
}

/// The coarse smoke-test grid: h = 1 m for 10 Hz (10.6 points per shear
/// wavelength of the slowest layer, as the shipped grid at 40 Hz), 12 PML
/// cells, the shipped 15 m depth: deep enough for the default grid to lay
/// out a block twice as coarse (from 7 m, in layer 4), whose absorbing
/// layers keep 6 of its own cells.
fn coarsen(soil: &mut toml::Table) {
    soil.insert("h_m".into(), Value::Float(1.0));
    soil.insert("f_max_hz".into(), Value::Float(10.0));
    soil.insert("pml_cells".into(), Value::Integer(12));
    soil.insert("depth_m".into(), Value::Float(15.0));
    if let Some(Value::Table(d)) = soil.get_mut("damping")
        && d.get("f2_hz").and_then(Value::as_float).unwrap_or(0.0) > 10.0
    {
        d.insert("f2_hz".into(), Value::Float(10.0));
    }
}

/// 6 significant decimals: 0.25 * 0.8 is 0.2, not 0.20000000000000004.
fn round6(v: f64) -> f64 {
    (v * 1e6).round() / 1e6
}

/// The `[[pass.vehicle]]` tables of a pass.
fn vehicles_mut(p: &mut toml::Table) -> impl Iterator<Item = &mut toml::Table> {
    p.get_mut("vehicle")
        .and_then(Value::as_array_mut)
        .into_iter()
        .flatten()
        .filter_map(Value::as_table_mut)
}

/// Makes every relative string under a `file` key absolute against `base`
/// (vehicle files, measured profiles).
fn absolutize_files(t: &mut toml::Table, base: &Path) {
    for (k, v) in t.iter_mut() {
        match v {
            Value::String(s) if k == "file" && Path::new(s.as_str()).is_relative() => {
                *s = base.join(s.as_str()).to_string_lossy().into_owned();
            }
            Value::Table(sub) => absolutize_files(sub, base),
            Value::Array(a) => {
                for item in a {
                    if let Value::Table(sub) = item {
                        absolutize_files(sub, base);
                    }
                }
            }
            _ => {}
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn scenarios() -> PathBuf {
        Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios")
    }

    fn derived(id: &str, plan: StudyPlan, grid: StudyGrid) -> toml::Table {
        let s = studies(plan).into_iter().find(|s| s.id == id).unwrap();
        toml::from_str(&scenario_text(&s, &scenarios(), grid).unwrap()).unwrap()
    }

    #[test]
    fn ids_are_unique_and_every_role_is_present() {
        for plan in [StudyPlan::Full, StudyPlan::Fast] {
            let list = studies(plan);
            let mut ids: Vec<_> = list.iter().map(|s| s.id.clone()).collect();
            ids.sort();
            ids.dedup();
            assert_eq!(ids.len(), list.len());
            for role in [
                Role::Validation,
                Role::OtherEngine,
                Role::TwoWay,
                Role::FineGrid,
                Role::SpeedSweep,
                Role::Reducers,
                Role::Suspensions,
                Role::ValidationContact,
                Role::HumpContact,
                Role::UniformGrid,
            ] {
                assert!(list.iter().any(|s| s.role == role), "{role:?}");
            }
            // the short hump's reference where the reducers run on FD
            let hump = list.iter().any(|s| s.role == Role::HumpUniformGrid);
            assert_eq!(hump, plan == StudyPlan::Full, "{plan:?}");
            // the layered check of the FD sweep only where the sweep is FD
            let check = list.iter().any(|s| s.role == Role::SweepOtherEngine);
            assert_eq!(check, plan == StudyPlan::Full, "{plan:?}");
        }
    }

    #[test]
    fn edits_change_only_what_they_say() {
        let base = derived("validation", StudyPlan::Full, StudyGrid::Shipped);
        let fine = derived("validation-fine", StudyPlan::Full, StudyGrid::Shipped);
        assert_eq!(fine["soil"]["h_m"].as_float(), Some(0.2));
        assert_eq!(base["soil"]["h_m"].as_float(), Some(0.25));
        assert_eq!(base["soil"]["layer"], fine["soil"]["layer"]);
        let uni = derived("validation-unilateral", StudyPlan::Full, StudyGrid::Shipped);
        assert_eq!(uni["pass"][0]["contact"].as_str(), Some("unilateral"));
        assert_eq!(base["pass"][0]["contact"].as_str(), Some("linear"));
        let two = derived("validation-two-way", StudyPlan::Full, StudyGrid::Shipped);
        assert_eq!(two["pass"][0]["coupling"].as_str(), Some("two-way"));
        let foot = derived(
            "hump-footprint-layered",
            StudyPlan::Fast,
            StudyGrid::Shipped,
        );
        let passes = foot["pass"].as_array().unwrap();
        assert_eq!(passes.len(), 1);
        assert_eq!(passes[0]["name"].as_str(), Some(HUMP_PASS));
        assert_eq!(
            passes[0]["vehicle"][0]["tyre"]["footprint_m"].as_float(),
            Some(FOOTPRINT_M)
        );
        assert_eq!(foot["soil"]["engine"].as_str(), Some("layered"));
        // the default grid is the scenario's own; the reference says so
        assert!(base["soil"].get("grid").is_none());
        let uniform = derived("validation-uniform", StudyPlan::Full, StudyGrid::Shipped);
        assert_eq!(uniform["soil"]["grid"]["kind"].as_str(), Some("uniform"));
        assert_eq!(
            uniform["soil"]["grid"]["time_stepping"].as_str(),
            Some("global")
        );
        let mut same = uniform.clone();
        same["soil"].as_table_mut().unwrap().remove("grid");
        same.insert("name".into(), base["name"].clone());
        assert_eq!(same, base);
        let hump = derived("hump-uniform", StudyPlan::Full, StudyGrid::Shipped);
        assert_eq!(hump["pass"].as_array().unwrap().len(), 1);
        assert_eq!(hump["pass"][0]["name"].as_str(), Some(HUMP_PASS));
        assert_eq!(hump["soil"]["engine"].as_str(), Some("fd"));
        let file = base["pass"][0]["vehicle"][0]["file"].as_str().unwrap();
        assert!(
            Path::new(file).is_absolute() && Path::new(file).is_file(),
            "{file}"
        );
    }

    #[test]
    fn the_sweeps_30_kmh_pass_is_the_validation_pass() {
        // the full plan takes Table 4's 30 km/h column from the validation study
        let strip = |text: String| {
            let mut t: toml::Table = toml::from_str(&text).unwrap();
            t.remove("name");
            t.remove("description");
            for p in t["pass"].as_array_mut().unwrap() {
                p.as_table_mut().unwrap().remove("name");
            }
            t
        };
        let sweep30 = Study {
            id: "speed-sweep-30kmh".into(),
            scenario: "speed-sweep.toml",
            what: "",
            role: Role::SpeedSweep,
            engine: Engine::Fd,
            edit: Edit {
                only_pass: Some("30kmh"),
                ..Edit::default()
            },
        };
        let validation = studies(StudyPlan::Full)
            .into_iter()
            .find(|s| s.role == Role::Validation)
            .unwrap();
        for grid in [StudyGrid::Shipped, StudyGrid::Coarse] {
            let a = scenario_text(&sweep30, &scenarios(), grid).unwrap();
            let b = scenario_text(&validation, &scenarios(), grid).unwrap();
            assert_eq!(strip(a), strip(b), "{grid:?}");
        }
        // and the full plan's per-speed studies are the sweep's other passes
        let full = studies(StudyPlan::Full);
        let speeds: Vec<_> = full
            .iter()
            .filter(|s| s.role == Role::SpeedSweep)
            .map(|s| s.edit.only_pass.unwrap())
            .collect();
        assert_eq!(speeds, ["15kmh", "45kmh", "60kmh"]);
    }

    #[test]
    fn the_fast_plan_keeps_the_fd_checks_on_fd() {
        for s in studies(StudyPlan::Fast) {
            let fd = matches!(
                s.role,
                Role::Validation | Role::TwoWay | Role::FineGrid | Role::UniformGrid
            );
            assert_eq!(s.engine == Engine::Fd, fd, "{}", s.id);
        }
        assert!(
            studies(StudyPlan::Full)
                .iter()
                .all(|s| (s.engine == Engine::Fd)
                    != matches!(s.role, Role::OtherEngine | Role::SweepOtherEngine))
        );
        // the full plan's layered sweep is the fast plan's sweep, one study
        let full_check = studies(StudyPlan::Full)
            .into_iter()
            .find(|s| s.role == Role::SweepOtherEngine)
            .unwrap();
        let fast_sweep = studies(StudyPlan::Fast)
            .into_iter()
            .find(|s| s.role == Role::SpeedSweep)
            .unwrap();
        assert_eq!(full_check.id, fast_sweep.id);
        assert_eq!(
            scenario_text(&full_check, &scenarios(), StudyGrid::Shipped).unwrap(),
            scenario_text(&fast_sweep, &scenarios(), StudyGrid::Shipped).unwrap()
        );
    }
}
