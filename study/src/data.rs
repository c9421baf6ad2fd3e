//! What the report reads from the finished studies: PPV per pass and
//! receiver from each run's `summary.json`, axle loads of each pass from the
//! vehicle model on the study's scenario, and the paper's Table 4.

use super::plan::Study;
use super::runner::{Source, Stamp, StudyFiles};
use roadvib::io::axle_loads::{AxleLoads, ReadAxleLoadsError};
use roadvib::results::summary::PassStatus;
use roadvib::results::{ResultsError, RunSummary, SummaryError};
use roadvib::run::passes::{PassLoads, SimulatePassError, simulate_pass};
use roadvib::scenario::Scenario;
use roadvib::scenario::input::InputError;
use std::path::{Path, PathBuf};

/// Why the report's input could not be read.
#[derive(Debug, thiserror::Error)]
pub enum DataError {
    /// A study's `summary.json`.
    #[error(transparent)]
    Summary(#[from] SummaryError),
    /// A study's derived scenario.
    #[error(transparent)]
    Scenario(#[from] InputError),
    /// A pass of a study's run did not finish.
    #[error("{}: pass {pass} did not finish ({status})", run_dir.display())]
    PassNotFinished {
        /// The run folder.
        run_dir: PathBuf,
        /// The pass.
        pass: String,
        /// Its status in `summary.json`.
        status: &'static str,
    },
    /// A pass of the run is not in the study's scenario.
    #[error("{}: no pass {pass}", scenario.display())]
    NoPass {
        /// The scenario file.
        scenario: PathBuf,
        /// The pass.
        pass: String,
    },
    /// The vehicles of a pass could not be simulated.
    #[error(transparent)]
    Simulate(#[from] SimulatePassError),
    /// A CSV table (the paper's Table 4) could not be read.
    #[error(transparent)]
    Table(#[from] ResultsError),
    /// A pass's `axle_loads.csv` could not be read.
    #[error(transparent)]
    AxleLoads(#[from] ReadAxleLoadsError),
    /// `axle_loads.csv` lacks an axle's column.
    #[error("{}: no column {column}", path.display())]
    NoColumn {
        /// The file.
        path: PathBuf,
        /// The column.
        column: String,
    },
    /// Table 4's first column is not `distance_m`.
    #[error("{}: the first column must be distance_m", path.display())]
    NoDistance {
        /// The file.
        path: PathBuf,
    },
    /// A Table 4 column is not `ppv_z_mm_s_<speed>kmh`.
    #[error("{}: column {column}: expected ppv_z_mm_s_<speed>kmh", path.display())]
    NotASpeed {
        /// The file.
        path: PathBuf,
        /// The column's header.
        column: String,
    },
}

/// PPV of one receiver, mm/s.
#[derive(Debug, Clone)]
pub struct StudyReceiver {
    /// Name (`x8`).
    pub name: String,
    /// Distance from the road centre line, m.
    pub x_m: f64,
    /// PPV of vx, vy, vz, mm/s.
    pub ppv_mm_s: [f64; 3],
}

/// One pass of a study: receivers and the vehicles' axle loads.
#[derive(Debug)]
pub struct Pass {
    /// Pass name.
    pub name: String,
    /// Speed of the first vehicle, km/h.
    pub speed_kmh: f64,
    /// Receivers in file order.
    pub receivers: Vec<StudyReceiver>,
    /// The vehicles' axle loads over the pass's road (in process).
    pub loads: PassLoads,
    /// Largest difference between the run's `axle_loads.csv` and `loads`,
    /// relative to the largest axle load (the co-simulation's loads against
    /// the vehicle model alone; 0 up to rounding for one-way coupling).
    pub csv_vs_model: f64,
}

impl Pass {
    /// The receiver named `name`.
    pub fn receiver(&self, name: &str) -> Option<&StudyReceiver> {
        self.receivers.iter().find(|r| r.name == name)
    }

    /// PPV vz at receiver `name`, mm/s (NaN if absent).
    pub fn vz(&self, name: &str) -> f64 {
        self.receiver(name).map_or(f64::NAN, |r| r.ppv_mm_s[2])
    }
}

/// A finished study.
#[derive(Debug)]
pub struct StudyResult {
    /// What was run.
    pub study: Study,
    /// Its stamp.
    pub stamp: Stamp,
    /// Where its results came from.
    pub source: Source,
    /// Its passes with status `ok`.
    pub passes: Vec<Pass>,
    /// `summary.json` of the run.
    pub summary: RunSummary,
    /// The study's derived scenario, loaded (vehicles, roads).
    pub scenario: Scenario,
}

impl StudyResult {
    /// The pass named `name`.
    pub fn pass(&self, name: &str) -> Option<&Pass> {
        self.passes.iter().find(|p| p.name == name)
    }

    /// The run's grid cells as the settings table writes them ("-" for
    /// the layered engine, which has no grid).
    pub fn cells(&self) -> String {
        self.summary
            .solver
            .cells
            .map_or_else(|| "-".into(), |c| c.to_string())
    }

    /// The run's grid spacing h (m) as the settings table writes it: as
    /// JSON writes the number (`0.25`, `1.0`), the form the archived
    /// documents hold.
    pub fn h_m(&self) -> String {
        serde_json::to_string(&self.summary.solver.h_m).unwrap_or_else(|_| "-".into())
    }
}

/// Reads study `study` from `dir` (its run folder and derived scenario).
pub fn load(
    dir: &Path,
    study: &Study,
    stamp: Stamp,
    source: Source,
) -> Result<StudyResult, DataError> {
    let files = StudyFiles::of(dir, &study.id);
    let summary = RunSummary::read(&files.run_dir)?;
    let scn = Scenario::load(&files.scenario)?;
    let mut passes = Vec::new();
    for p in &summary.passes {
        let name = p.name.clone();
        if p.status != PassStatus::Ok {
            return Err(DataError::PassNotFinished {
                run_dir: files.run_dir.clone(),
                pass: name,
                status: p.status.as_str(),
            });
        }
        let receivers = p
            .receivers
            .iter()
            .map(|r| StudyReceiver {
                name: r.name.clone(),
                x_m: r.x_m,
                ppv_mm_s: r.ppv_mm_s.xyz(),
            })
            .collect();
        let speed_kmh = p.vehicles.first().map_or(f64::NAN, |v| v.speed_kmh);
        let spec = scn
            .file
            .passes
            .iter()
            .find(|s| s.name == name)
            .ok_or_else(|| DataError::NoPass {
                scenario: files.scenario.clone(),
                pass: name.clone(),
            })?;
        let loads = simulate_pass(&scn, spec)?;
        let csv_vs_model =
            csv_difference(&files.run_dir.join(&name).join("axle_loads.csv"), &loads)?;
        passes.push(Pass {
            name,
            speed_kmh,
            receivers,
            loads,
            csv_vs_model,
        });
    }
    Ok(StudyResult {
        study: study.clone(),
        stamp,
        source,
        passes,
        summary,
        scenario: scn,
    })
}

/// Largest |csv - model| over all axles and samples the two share, relative
/// to the largest |model| load.
fn csv_difference(path: &Path, loads: &PassLoads) -> Result<f64, DataError> {
    let file = AxleLoads::read(path)?;
    let mut worst = 0.0f64;
    let mut scale = 0.0f64;
    for v in &loads.vehicles {
        for (k, a) in v.result.axles.iter().enumerate() {
            let col = file
                .columns
                .iter()
                .find(|c| c.vehicle == v.name && c.axle == k + 1)
                .ok_or_else(|| DataError::NoColumn {
                    path: path.to_path_buf(),
                    column: format!("{}_axle{}_n", v.name, k + 1),
                })?;
            for (c, m) in col.load_n.iter().zip(&a.load_n) {
                worst = worst.max((c - m).abs());
                scale = scale.max(m.abs());
            }
        }
    }
    Ok(if scale > 0.0 { worst / scale } else { 0.0 })
}

/// The paper's Table 4: distances (m), speeds (km/h) and PPV vz (mm/s),
/// `ppv[i][j]` at distance i and speed j.
#[derive(Debug, Clone)]
pub struct PaperTable {
    /// Receiver distances, m.
    pub x_m: Vec<f64>,
    /// Speeds, km/h.
    pub speed_kmh: Vec<f64>,
    /// PPV vz, mm/s.
    pub ppv: Vec<Vec<f64>>,
}

/// Reads a Table 4 CSV: `distance_m,ppv_z_mm_s_<v>kmh,...`.
pub fn paper_table(path: &Path) -> Result<PaperTable, DataError> {
    let t = roadvib::results::Table::read(path)?;
    if t.header.first().map(String::as_str) != Some("distance_m") {
        return Err(DataError::NoDistance {
            path: path.to_path_buf(),
        });
    }
    let speed_kmh = t.header[1..]
        .iter()
        .map(|h| {
            h.strip_prefix("ppv_z_mm_s_")
                .and_then(|s| s.strip_suffix("kmh"))
                .and_then(|s| s.parse::<f64>().ok())
                .ok_or_else(|| DataError::NotASpeed {
                    path: path.to_path_buf(),
                    column: h.clone(),
                })
        })
        .collect::<Result<Vec<_>, _>>()?;
    let ppv = (0..t.rows())
        .map(|i| t.cols[1..].iter().map(|c| c[i]).collect())
        .collect();
    Ok(PaperTable {
        x_m: t.cols[0].clone(),
        speed_kmh,
        ppv,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_shipped_table_4_reads() {
        let p =
            Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/reference/table4_ppv_vz.csv");
        let t = paper_table(&p).unwrap();
        assert_eq!(t.x_m, [4.0, 8.0, 12.0, 16.0, 20.0, 24.0]);
        assert_eq!(t.speed_kmh, [15.0, 30.0, 45.0, 60.0]);
        assert_eq!(t.ppv[1][1], 1.335);
        assert_eq!(t.ppv[5][3], 0.86);
    }

    /// The shipped copy holds the same numbers as physics.md's CSV (checked
    /// where `../shared` exists; a clean clone on the CI machine has none).
    #[test]
    fn the_copy_equals_the_shared_reference() {
        let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("..");
        let shared = root.join("../shared/reference/table4_ppv_vz.csv");
        if !shared.is_file() {
            eprintln!("{} absent: nothing to compare", shared.display());
            return;
        }
        let a = paper_table(&shared).unwrap();
        let b = paper_table(&root.join("scenarios/reference/table4_ppv_vz.csv")).unwrap();
        assert_eq!((a.x_m, a.speed_kmh, a.ppv), (b.x_m, b.speed_kmh, b.ppv));
    }

    #[test]
    fn a_table_4_column_that_is_not_a_speed_is_named_with_its_file() {
        let dir = std::env::temp_dir().join(format!("roadvib-data-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("table4.csv");
        std::fs::write(&path, "distance_m,ppv_z_mm_s_30kmh,ppv_x\n4,1.0,2.0\n").unwrap();
        let e = paper_table(&path).unwrap_err();
        assert!(
            matches!(&e, DataError::NotASpeed { column, .. } if column == "ppv_x"),
            "{e:?}"
        );
        assert_eq!(
            e.to_string(),
            format!(
                "{}: column ppv_x: expected ppv_z_mm_s_<speed>kmh",
                path.display()
            )
        );
        let _ = std::fs::remove_dir_all(&dir);
    }
}
