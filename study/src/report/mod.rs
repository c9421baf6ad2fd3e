//! `docs/validation.md`: the seed study's results beside the paper's, every
//! number taken from the finished studies (see [`super::data`]).
//!
//! Each section appends its text to the document and its verdicts to the
//! list of checks that heads the document, so the summary and the body can
//! never disagree. [`write`] puts the sections in order; each file holds
//! the sections of one subject: [`vehicle`] 1-2, [`table4`] 3,
//! [`attenuation`] 4, [`reducers`] 5-6, [`contact`] 7, [`checks`] 8-11 and
//! [`discussion`] 12.

mod attenuation;
mod checks;
mod contact;
mod discussion;
mod doc;
mod format;
mod reducers;
mod table4;
mod vehicle;

use super::data::{PaperTable, Pass, StudyResult};
use super::plan::{Role, StudyGrid, StudyPlan};
use doc::Doc;
use format::yes;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};
use table4::{Sweep, Tables};

/// Undamped eigenfrequencies of the Volvo FL6 from physics.md section 3
/// (eigen-analysis of M and K), Hz: bounce, pitch, front hop, rear hop.
pub const PHYSICS_MD_MODES_HZ: [f64; 4] = [1.44, 1.87, 10.77, 12.36];

/// The same as quoted by the paper (physics.md section 3), Hz.
pub const PAPER_MODES_HZ: [f64; 4] = [1.4, 1.9, 10.8, 12.4];

/// physics.md section 3: the linear model's front axle load over the
/// validation plateau at 30 km/h swings between about these values, kN.
pub const PHYSICS_MD_FRONT_RANGE_KN: (f64, f64) = (-19.0, 70.0);

/// The validation's acceptance limits: every Table 4 cell within this
/// factor of the paper ...
pub const FACTOR_LIMIT: f64 = 2.0;
/// ... the goal within this relative difference ...
pub const GOAL_REL: f64 = 0.35;
/// ... differences above this are discussed ...
pub const DISCUSS_REL: f64 = 0.30;
/// ... and the grid-convergence change at 8 and 16 m below this.
pub const GRID_REL: f64 = 0.10;
/// The default grid (blocks, each part at its own step) against the uniform
/// reference grid: PPV vz within this relative difference at every
/// receiver ...
pub const DEFAULT_GRID_VZ_REL: f64 = 0.03;
/// ... and PPV vx within this.
pub const DEFAULT_GRID_VX_REL: f64 = 0.05;

/// Section 12 calls a discussed cell a step in the paper's column when the
/// paper's relative fall into the cell exceeds ours by more than this and
/// its fall out of the cell is below ours.
pub const PAPER_STEP_FALL: f64 = 0.15;

/// Section 4 calls a step between neighbouring receivers flat when PPV
/// falls over it by less than this, 1.
pub const FLAT_STEP_FALL: f64 = 0.10;

/// The attenuation fit's r² should be above this at every speed (the CI
/// case must meet it; the report asks it of the full study too).
pub const R2_LIMIT: f64 = 0.9;

/// Why the report could not be written.
#[derive(Debug, thiserror::Error)]
pub enum ReportError {
    /// A study's `summary.json` records a configuration or a soil plan
    /// that does not read.
    #[error("study {study}: summary.json: {source}")]
    Record {
        /// The study's id.
        study: String,
        /// Which record and why.
        source: roadvib::results::config::RecordError,
    },
    /// No finished study plays a role the report needs.
    #[error("no study with role {0:?}")]
    NoStudy(Role),
    /// A study has no pass.
    #[error("study {0} has no pass")]
    NoPassIn(String),
    /// The validation scenario lacks a vehicle or a pass.
    #[error("the validation scenario has no {0}")]
    ValidationScenarioHasNo(&'static str),
    /// A named pass is not in its study.
    #[error("no pass {0}")]
    NoPass(&'static str),
    /// A study has not the passes its section needs.
    #[error("{study}: {found} passes, expected {expected}")]
    PassCount {
        /// The study's section.
        study: &'static str,
        /// Its passes.
        found: usize,
        /// What the section needs.
        expected: usize,
    },
    /// The speed sweep has no pass at a speed of the paper's Table 4.
    #[error("the speed sweep ({sweep}) has no pass at {speed_kmh} km/h")]
    NoSpeed {
        /// The sweep's study ids.
        sweep: String,
        /// The speed, km/h.
        speed_kmh: f64,
    },
    /// A pass has no receiver at a distance of the paper's Table 4.
    #[error("pass {pass} has no receiver at {x_m} m")]
    NoReceiver {
        /// The pass.
        pass: String,
        /// The distance, m.
        x_m: f64,
    },
    /// The contact variants have no base pass to compare against.
    #[error("no linear point-contact validation pass on the variants' engine")]
    NoContactBase,
    /// The vehicles of a pass could not be simulated.
    #[error(transparent)]
    Simulate(#[from] roadvib::run::passes::SimulatePassError),
    /// The figures' folder or the document could not be written.
    #[error("{}: {source}", path.display())]
    Write {
        /// The file or folder.
        path: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
    /// The finished document could not be renamed into place.
    #[error("{} -> {}: {source}", from.display(), to.display())]
    Rename {
        /// The temporary file.
        from: PathBuf,
        /// The document.
        to: PathBuf,
        /// The operating system's reason.
        source: std::io::Error,
    },
}

/// Everything the report is made from.
pub struct Inputs<'a> {
    /// The study plan.
    pub plan: StudyPlan,
    /// The grid.
    pub grid: StudyGrid,
    /// The finished studies.
    pub studies: &'a [StudyResult],
    /// The paper's Table 4.
    pub paper: &'a PaperTable,
    /// The study folder (named in the runs table).
    pub dir: &'a Path,
    /// Commit the `roadvib` that wrote the report was built from.
    pub commit: String,
    /// UTC time of the report.
    pub date_utc: String,
}

/// The finished studies of `role`.
fn find(studies: &[StudyResult], role: Role) -> Vec<&StudyResult> {
    studies.iter().filter(|s| s.study.role == role).collect()
}

/// The first finished study of `role`.
fn one(studies: &[StudyResult], role: Role) -> Result<&StudyResult, ReportError> {
    find(studies, role)
        .into_iter()
        .next()
        .ok_or(ReportError::NoStudy(role))
}

/// The first pass of study `s`.
fn first_pass(s: &StudyResult) -> Result<&Pass, ReportError> {
    s.passes
        .first()
        .ok_or_else(|| ReportError::NoPassIn(s.study.id.clone()))
}

/// Writes the document `docs` and its figures into `<docs folder>/validation/`;
/// returns every file written.
pub fn write(inp: &Inputs<'_>, docs: &Path) -> Result<Vec<PathBuf>, ReportError> {
    let docs_dir = docs
        .parent()
        .filter(|p| !p.as_os_str().is_empty())
        .unwrap_or(Path::new("."));
    let stem = docs
        .file_stem()
        .map_or("validation".into(), |s| s.to_string_lossy().into_owned());
    let fig_dir = docs_dir.join(&stem);
    std::fs::create_dir_all(&fig_dir).map_err(|source| ReportError::Write {
        path: fig_dir.clone(),
        source,
    })?;
    let mut doc = Doc::new(fig_dir, stem);
    let st = inp.studies;
    vehicle::eigenfrequencies(&mut doc, inp)?;
    vehicle::axle_loads_30_58(&mut doc, inp)?;
    let sweep = Sweep::of(st, Role::SpeedSweep)?;
    let ours = table4::our_table(inp.paper, &sweep)?;
    // the full plan's layered sweep, a check of the FD grid's Table 4
    let other = match Sweep::of(st, Role::SweepOtherEngine) {
        // a check only: a layered sweep without some pass or receiver
        // leaves the check out rather than the report
        Ok(s) => table4::our_table(inp.paper, &s).ok().map(|t| (s, t)),
        Err(_) => None,
    };
    let tables = Tables {
        paper: inp.paper,
        sweep: &sweep,
        ours: &ours,
        other: other.as_ref(),
    };
    table4::table4(&mut doc, st, tables);
    attenuation::attenuation(&mut doc, tables);
    reducers::reducers(&mut doc, one(st, Role::Reducers)?)?;
    reducers::suspensions(&mut doc, one(st, Role::Suspensions)?)?;
    contact::contact_variants(&mut doc, st)?;
    checks::two_way(&mut doc, one(st, Role::Validation)?, one(st, Role::TwoWay)?)?;
    checks::engines(
        &mut doc,
        one(st, Role::Validation)?,
        one(st, Role::OtherEngine)?,
    )?;
    checks::grid_convergence(
        &mut doc,
        one(st, Role::Validation)?,
        one(st, Role::FineGrid)?,
    )?;
    checks::default_grid(&mut doc, st)?;
    discussion::discussion(&mut doc, tables);

    let mut out = header(inp);
    out.push_str("\n## Results at a glance\n\n| check | met | numbers |\n|---|---|---|\n");
    for c in &doc.checks {
        let _ = writeln!(out, "| {} | {} | {} |", c.what, yes(c.ok), c.detail);
    }
    out.push_str(&doc.body);
    out.push_str(&runs_table(inp));
    // written under a temporary name first: a report that fails half-way
    // must not leave a document that looks complete
    let tmp = docs.with_extension("md.partial");
    std::fs::write(&tmp, &out).map_err(|source| ReportError::Write {
        path: tmp.clone(),
        source,
    })?;
    std::fs::rename(&tmp, docs).map_err(|source| ReportError::Rename {
        from: tmp.clone(),
        to: docs.to_path_buf(),
        source,
    })?;
    let mut written = doc.figures;
    written.push(docs.to_path_buf());
    Ok(written)
}

fn header(inp: &Inputs<'_>) -> String {
    let mut s = String::from("# Validation: the seed study reproduced\n\n");
    let _ = writeln!(
        s,
        "Generated by `roadvib validate` built from commit `{}` on {} (UTC). \
         Every number and figure below comes from the runs listed at the end; \
         rerun `roadvib validate{}{}` to reproduce it.",
        inp.commit,
        inp.date_utc,
        if inp.plan == StudyPlan::Fast {
            " --fast"
        } else {
            ""
        },
        if inp.grid == StudyGrid::Coarse {
            " --coarse"
        } else {
            ""
        },
    );
    s.push('\n');
    match inp.plan {
        StudyPlan::Full => s.push_str(
            "Plan: **full**. Every study runs on the finite-difference (FD) grid of the shipped \
             scenarios; the layered (thin-layer) engine runs the validation pass and the speed \
             sweep as a check. The FD speed sweep runs one speed per study; its 30 km/h pass is \
             the validation pass.\n",
        ),
        StudyPlan::Fast => s.push_str(
            "Plan: **fast**. The speed sweep (Table 4), the speed reducers, the suspensions and \
             the contact variants run on the layered (thin-layer) engine, which spreads the \
             pavement over the whole surface (it cannot hold a strip); the validation pass, its \
             two-way run and the grid-convergence run are on the finite-difference (FD) grid. \
             Section 9 measures how far the two engines differ on the validation pass. The full \
             plan (`roadvib validate`) runs everything on the FD grid.\n",
        ),
    }
    if inp.grid == StudyGrid::Coarse {
        s.push_str(
            "\n**Coarse grid (h = 1 m, 10 Hz): a smoke test of the chain, not a result.** \
             The numbers below do not validate anything.\n",
        );
    }
    s.push_str(
        "\nReference: `../shared/reference/physics.md` (the truck, the ground, the obstacles, \
         the paper's Table 4; a copy of the table is `scenarios/reference/table4_ppv_vz.csv`). \
         PPV is the peak of |v| of one component in mm/s; z is vertical, x transverse to the road.\n",
    );
    s
}

fn runs_table(inp: &Inputs<'_>) -> String {
    let mut s = String::from(
        "\n## The runs\n\n| study | from | engine | what | cells | h (m) | ran at commit | finished (UTC) | wall time | reused |\n|---|---|---|---|---|---|---|---|---|---|\n",
    );
    for r in inp.studies {
        let _ = writeln!(
            s,
            "| `{}` | `scenarios/{}` | {} | {} | {} | {} | `{}` | {} | {:.0} s | {} |",
            r.study.id,
            r.study.scenario,
            r.study.engine.as_str(),
            r.study.what,
            r.cells(),
            r.h_m(),
            r.stamp.commit,
            r.stamp.finished_utc,
            r.stamp.wall_s,
            r.source.as_str()
        );
    }
    let _ = writeln!(
        s,
        "\nThe derived scenarios are in `{}/scenarios/`, the result folders of `roadvib run` in `{}/runs/`.",
        inp.dir.display(),
        inp.dir.display()
    );
    s
}
