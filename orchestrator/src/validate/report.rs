//! `docs/validation.md`: the seed study's results beside the paper's, every
//! number taken from the finished studies (see [`super::data`]).
//!
//! Each section appends its text to the document and its verdicts to the
//! list of checks that heads the document, so the summary and the body can
//! never disagree.

use super::data::{PaperTable, Pass, StudyResult};
use super::figures;
use super::plan::{Engine, Grid, HUMP_PASS, Plan, Role};
use crate::analysis::{ExpFit, fit_exponential};
use crate::passes::simulate_pass;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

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
    Simulate(#[from] crate::passes::SimulatePassError),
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

/// One verdict of the summary table.
struct Check {
    what: String,
    ok: bool,
    detail: String,
}

/// The document being written.
struct Doc {
    body: String,
    checks: Vec<Check>,
    fig_dir: PathBuf,
    fig_rel: String,
    figures: Vec<PathBuf>,
}

impl Doc {
    fn check(&mut self, what: impl Into<String>, ok: bool, detail: impl Into<String>) {
        self.checks.push(Check {
            what: what.into(),
            ok,
            detail: detail.into(),
        });
    }

    /// Draws a figure with `draw(path)` and links it, or notes why not.
    fn figure(
        &mut self,
        file: &str,
        caption: &str,
        draw: impl FnOnce(&Path) -> Result<(), crate::plot::PlotError>,
    ) {
        let path = self.fig_dir.join(file);
        match draw(&path) {
            Ok(()) => {
                let _ = writeln!(self.body, "\n![{caption}]({}/{file})\n", self.fig_rel);
                self.figures.push(path);
            }
            Err(e) => {
                let _ = writeln!(self.body, "\n(figure {file} not drawn: {e})\n");
            }
        }
    }
}

/// Everything the report is made from.
pub struct Inputs<'a> {
    /// The study plan.
    pub plan: Plan,
    /// The grid.
    pub grid: Grid,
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

fn find(studies: &[StudyResult], role: Role) -> Vec<&StudyResult> {
    studies.iter().filter(|s| s.study.role == role).collect()
}

fn one(studies: &[StudyResult], role: Role) -> Result<&StudyResult, ReportError> {
    find(studies, role)
        .into_iter()
        .next()
        .ok_or(ReportError::NoStudy(role))
}

fn first_pass(s: &StudyResult) -> Result<&Pass, ReportError> {
    s.passes
        .first()
        .ok_or_else(|| ReportError::NoPassIn(s.study.id.clone()))
}

/// `100 (a / b - 1)` formatted with a sign.
fn pct(a: f64, b: f64) -> String {
    format!("{:+.1}%", 100.0 * (a / b - 1.0))
}

/// A number with 3 significant digits (at least 2 decimals below 10).
fn g(v: f64) -> String {
    if !v.is_finite() {
        return "-".into();
    }
    let a = v.abs();
    if a >= 100.0 {
        format!("{v:.0}")
    } else if a >= 10.0 {
        format!("{v:.1}")
    } else if a >= 1.0 {
        format!("{v:.2}")
    } else {
        format!("{v:.3}")
    }
}

fn yes(ok: bool) -> &'static str {
    if ok { "yes" } else { "**no**" }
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
    let mut doc = Doc {
        body: String::new(),
        checks: Vec::new(),
        fig_dir,
        fig_rel: stem.clone(),
        figures: Vec::new(),
    };
    let st = inp.studies;
    eigenfrequencies(&mut doc, inp)?;
    axle_loads_30_58(&mut doc, inp)?;
    let sweep = Sweep::of(st, Role::SpeedSweep)?;
    let ours = our_table(inp.paper, &sweep)?;
    // the full plan's layered sweep, a check of the FD grid's Table 4
    let other = match Sweep::of(st, Role::SweepOtherEngine) {
        // a check only: a layered sweep without some pass or receiver
        // leaves the check out rather than the report
        Ok(s) => our_table(inp.paper, &s).ok().map(|t| (s, t)),
        Err(_) => None,
    };
    table4(&mut doc, inp, &sweep, &ours, other.as_ref())?;
    reducers(&mut doc, one(st, Role::Reducers)?)?;
    suspensions(&mut doc, one(st, Role::Suspensions)?)?;
    contact_variants(&mut doc, st)?;
    two_way(&mut doc, one(st, Role::Validation)?, one(st, Role::TwoWay)?)?;
    engines(
        &mut doc,
        one(st, Role::Validation)?,
        one(st, Role::OtherEngine)?,
    )?;
    grid_convergence(
        &mut doc,
        one(st, Role::Validation)?,
        one(st, Role::FineGrid)?,
    )?;
    default_grid(&mut doc, st)?;
    discussion(&mut doc, inp.paper, &sweep, &ours, other.as_ref());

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
        if inp.plan == Plan::Fast {
            " --fast"
        } else {
            ""
        },
        if inp.grid == Grid::Coarse {
            " --coarse"
        } else {
            ""
        },
    );
    s.push('\n');
    match inp.plan {
        Plan::Full => s.push_str(
            "Plan: **full**. Every study runs on the finite-difference (FD) grid of the shipped \
             scenarios; the layered (thin-layer) engine runs the validation pass and the speed \
             sweep as a check. The FD speed sweep runs one speed per study; its 30 km/h pass is \
             the validation pass.\n",
        ),
        Plan::Fast => s.push_str(
            "Plan: **fast**. The speed sweep (Table 4), the speed reducers, the suspensions and \
             the contact variants run on the layered (thin-layer) engine, which spreads the \
             pavement over the whole surface (it cannot hold a strip); the validation pass, its \
             two-way run and the grid-convergence run are on the finite-difference (FD) grid. \
             Section 9 measures how far the two engines differ on the validation pass. The full \
             plan (`roadvib validate`) runs everything on the FD grid.\n",
        ),
    }
    if inp.grid == Grid::Coarse {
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

/// Section 1.
fn eigenfrequencies(doc: &mut Doc, inp: &Inputs<'_>) -> Result<(), ReportError> {
    doc.body.push_str("\n## 1. Vehicle eigenfrequencies\n\n");
    let v = one(inp.studies, Role::Validation)?;
    let truck = v
        .scenario
        .vehicles
        .values()
        .next()
        .ok_or(ReportError::ValidationScenarioHasNo("vehicle"))?;
    let modes = truck.modes();
    doc.body.push_str(
        "Undamped modes of the half-car model of the Volvo FL6 (`roadvib modes`), against the \
         eigen-analysis quoted in physics.md section 3 and the paper's rounded values.\n\n\
         | mode | roadvib (Hz) | physics.md (Hz) | ratio | paper (Hz) |\n|---|---|---|---|---|\n",
    );
    let mut worst = 0.0f64;
    for (k, m) in modes.modes.iter().enumerate().take(4) {
        let r = m.freq_hz / PHYSICS_MD_MODES_HZ[k];
        worst = worst.max((r - 1.0).abs());
        let _ = writeln!(
            doc.body,
            "| {} | {:.3} | {} | {:.4} | {} |",
            m.name, m.freq_hz, PHYSICS_MD_MODES_HZ[k], r, PAPER_MODES_HZ[k]
        );
    }
    doc.check(
        "eigenfrequencies within 1% of physics.md",
        modes.modes.len() >= 4 && worst < 0.01,
        format!("largest difference {:.2}%", 100.0 * worst),
    );
    // the two suspension variants
    if let Ok(s) = one(inp.studies, Role::Suspensions) {
        doc.body.push_str("\nThe suspension variants (physics.md section 3):\n\n| vehicle | modes (Hz) |\n|---|---|\n");
        for veh in s.scenario.vehicles.values() {
            let m = veh.modes();
            let list: Vec<String> = m
                .modes
                .iter()
                .map(|m| format!("{} {:.2}", m.name, m.freq_hz))
                .collect();
            let _ = writeln!(doc.body, "| {} | {} |", veh.name(), list.join(", "));
        }
    }
    Ok(())
}

/// Section 2.
fn axle_loads_30_58(doc: &mut Doc, inp: &Inputs<'_>) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 2. Front axle load over the plateau at 30 and 58 km/h\n\n\
         The vehicle model alone over the validation plateau (linear point contact, the seed's), \
         total axle load (static plus dynamic).\n\n\
         | speed | axle | static (kN) | peak (kN) | min (kN) | dominant frequency of the dynamic part (Hz) |\n|---|---|---|---|---|---|\n",
    );
    let v = one(inp.studies, Role::Validation)?;
    let scn = &v.scenario;
    let base = scn
        .file
        .passes
        .first()
        .ok_or(ReportError::ValidationScenarioHasNo("pass"))?;
    let mut at30 = None;
    let mut figs = Vec::new();
    for speed in [30.0, 58.0] {
        let mut pass = base.clone();
        for pv in &mut pass.vehicles {
            pv.speed_kmh = speed;
        }
        let loads = simulate_pass(scn, &pass)?;
        let veh = &loads.vehicles[0];
        for a in &veh.result.axles {
            let _ = writeln!(
                doc.body,
                "| {speed} km/h | {} | {} | {} | {} | {} |",
                a.name,
                g(a.static_n / 1e3),
                g(a.peak_n / 1e3),
                g(a.min_n / 1e3),
                g(a.dominant_freq_hz)
            );
        }
        let front = &veh.result.axles[0];
        if speed == 30.0 {
            at30 = Some((front.min_n / 1e3, front.peak_n / 1e3));
        }
        let t = loads.time_s.clone();
        let series: Vec<(String, Vec<f64>, f64)> = veh
            .result
            .axles
            .iter()
            .map(|a| {
                (
                    format!("{} axle", a.name),
                    a.load_n.iter().map(|x| x / 1e3).collect(),
                    a.static_n / 1e3,
                )
            })
            .collect();
        figs.push((speed, t, series));
    }
    for (speed, t, series) in figs {
        doc.figure(
            &format!("axle_loads_{speed:.0}kmh.png"),
            &format!("axle loads at {speed} km/h"),
            |p| {
                figures::axle_histories(
                    p,
                    &format!("Volvo FL6 over the plateau, {speed} km/h"),
                    &t,
                    &series,
                )
            },
        );
    }
    if let Some((lo, hi)) = at30 {
        let (rlo, rhi) = PHYSICS_MD_FRONT_RANGE_KN;
        let _ = writeln!(
            doc.body,
            "\nAt 30 km/h the front axle load swings between {} and {} kN; physics.md section 3 \
             quotes about {rlo} and +{rhi} kN for the same model.",
            g(lo),
            g(hi)
        );
        doc.check(
            "front axle load range at 30 km/h as physics.md (within 10%)",
            (lo / rlo - 1.0).abs() < 0.1 && (hi / rhi - 1.0).abs() < 0.1,
            format!("{} to {} kN against {rlo} to {rhi} kN", g(lo), g(hi)),
        );
    }
    Ok(())
}

/// The runs that make Table 4: the speed-sweep studies, and on the FD grid
/// the validation pass, which is the sweep's 30 km/h pass (the full plan
/// runs the FD sweep one speed per study).
struct Sweep<'a> {
    /// Their engine.
    engine: Engine,
    /// Their study ids, as `a`, `b` and `c`.
    ids: String,
    /// How many studies `ids` names.
    count: usize,
    /// Their passes.
    passes: Vec<&'a Pass>,
}

impl<'a> Sweep<'a> {
    /// The sweep of the studies of `role` ([`Role::SpeedSweep`] or
    /// [`Role::SweepOtherEngine`]), with the validation pass as its 30 km/h
    /// pass when it ran on the same engine.
    fn of(studies: &'a [StudyResult], role: Role) -> Result<Self, ReportError> {
        let mut from = find(studies, role);
        let engine = from.first().ok_or(ReportError::NoStudy(role))?.study.engine;
        if let Ok(v) = one(studies, Role::Validation)
            && v.study.engine == engine
            && from.len() > 1
        {
            from.push(v);
        }
        let names: Vec<String> = from.iter().map(|s| format!("`{}`", s.study.id)).collect();
        let ids = match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
            _ => names.join(""),
        };
        let passes = from.iter().flat_map(|s| &s.passes).collect();
        Ok(Self {
            engine,
            ids,
            count: from.len(),
            passes,
        })
    }
}

/// Our Table 4: `ours[i][j]` at the paper's distance i and speed j.
fn our_table(paper: &PaperTable, sweep: &Sweep<'_>) -> Result<Vec<Vec<f64>>, ReportError> {
    let mut t = vec![vec![f64::NAN; paper.speed_kmh.len()]; paper.x_m.len()];
    for (j, &v) in paper.speed_kmh.iter().enumerate() {
        let p = sweep
            .passes
            .iter()
            .find(|p| (p.speed_kmh - v).abs() < 1e-6)
            .ok_or_else(|| ReportError::NoSpeed {
                sweep: sweep.ids.clone(),
                speed_kmh: v,
            })?;
        for (i, &x) in paper.x_m.iter().enumerate() {
            let r = p
                .receivers
                .iter()
                .find(|r| (r.x_m - x).abs() < 1e-6)
                .ok_or_else(|| ReportError::NoReceiver {
                    pass: p.name.clone(),
                    x_m: x,
                })?;
            t[i][j] = r.ppv_mm_s[2];
        }
    }
    Ok(t)
}

/// Sections 3 and 4.
fn table4(
    doc: &mut Doc,
    inp: &Inputs<'_>,
    sweep: &Sweep<'_>,
    ours: &[Vec<f64>],
    other: Option<&(Sweep<'_>, Vec<Vec<f64>>)>,
) -> Result<(), ReportError> {
    let paper = inp.paper;
    let _ = writeln!(
        doc.body,
        "\n## 3. Table 4: PPV vz against speed and distance\n\n\
         {} {} ({} engine). Each cell: ours / paper (mm/s) and their ratio.\n",
        if sweep.count > 1 { "Studies" } else { "Study" },
        sweep.ids,
        sweep.engine.as_str()
    );
    table_head(&mut doc.body, &speed_columns(paper));
    let (mut in2, mut in35, mut n) = (0, 0, 0);
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    for (i, x) in paper.x_m.iter().enumerate() {
        let _ = write!(doc.body, "| {x} |");
        for (&o, &p) in ours[i].iter().zip(&paper.ppv[i]) {
            let r = o / p;
            (rmin, rmax) = (rmin.min(r), rmax.max(r));
            n += 1;
            in2 += usize::from((1.0 / FACTOR_LIMIT..=FACTOR_LIMIT).contains(&r));
            in35 += usize::from((r - 1.0).abs() <= GOAL_REL);
            let _ = write!(doc.body, " {} / {} ({:.2}) |", g(o), g(p), r);
        }
        doc.body.push('\n');
    }
    let _ = writeln!(
        doc.body,
        "\n{in2} of {n} cells are within a factor {FACTOR_LIMIT} of the paper, {in35} within {:.0}%; \
         the ratios range from {rmin:.2} to {rmax:.2}.",
        100.0 * GOAL_REL
    );
    doc.check(
        format!("Table 4: every cell within a factor {FACTOR_LIMIT}"),
        in2 == n,
        format!("{in2}/{n}, ratios {rmin:.2}-{rmax:.2}"),
    );
    doc.check(
        format!("Table 4 goal: cells within {:.0}%", 100.0 * GOAL_REL),
        in35 == n,
        format!("{in35}/{n}"),
    );
    // trends
    let mut rise_fail = Vec::new();
    for (i, x) in paper.x_m.iter().enumerate() {
        if ours[i].windows(2).any(|w| w[1] <= w[0]) {
            rise_fail.push(format!("{x} m"));
        }
    }
    let mut fall_fail = Vec::new();
    for (j, v) in paper.speed_kmh.iter().enumerate() {
        if (1..paper.x_m.len()).any(|i| ours[i][j] >= ours[i - 1][j]) {
            fall_fail.push(format!("{v} km/h"));
        }
    }
    doc.check(
        "PPV rises with speed at every distance",
        rise_fail.is_empty(),
        if rise_fail.is_empty() {
            "all 6 distances".into()
        } else {
            format!("not at {}", rise_fail.join(", "))
        },
    );
    doc.check(
        "PPV falls with distance at every speed",
        fall_fail.is_empty(),
        if fall_fail.is_empty() {
            "all 4 speeds".into()
        } else {
            format!("not at {}", fall_fail.join(", "))
        },
    );
    // FD validation pass beside the sweep when the sweep is layered
    if sweep.engine == Engine::Layered
        && let Ok(v) = one(inp.studies, Role::Validation)
        && let Ok(p) = first_pass(v)
    {
        let j30 = paper
            .speed_kmh
            .iter()
            .position(|&s| (s - 30.0).abs() < 1e-6);
        if let Some(j) = j30 {
            doc.body.push_str("\nThe 30 km/h column on the FD grid (study `validation`), the primary engine:\n\n| X (m) | FD | layered | paper | FD / paper |\n|---|---|---|---|---|\n");
            for (i, x) in paper.x_m.iter().enumerate() {
                let fd = p
                    .receivers
                    .iter()
                    .find(|r| (r.x_m - x).abs() < 1e-6)
                    .map_or(f64::NAN, |r| r.ppv_mm_s[2]);
                let _ = writeln!(
                    doc.body,
                    "| {x} | {} | {} | {} | {:.2} |",
                    g(fd),
                    g(ours[i][j]),
                    g(paper.ppv[i][j]),
                    fd / paper.ppv[i][j]
                );
            }
        }
    }

    if let Some((os, ot)) = other {
        other_engine_table(doc, paper, os, ot);
    }

    // section 4: attenuation
    doc.body
        .push_str("\n## 4. PPV against distance, with the attenuation fit ln(V) = aX + b\n\n");
    let mut cols: Vec<String> = [
        "speed",
        "a (1/m), ours",
        "b, ours",
        "r², ours",
        "a (1/m), paper",
        "b, paper",
        "r², paper",
    ]
    .map(String::from)
    .into();
    cols.extend(other.map(|(os, _)| format!("r², {} engine", os.engine.as_str())));
    table_head(&mut doc.body, &cols);
    let other_fit =
        |j: usize| other.and_then(|(_, t)| fit_exponential(&paper.x_m, &column(t, j)).ok());
    let mut fits = Vec::new();
    let mut min_r2 = f64::INFINITY;
    for (j, v) in paper.speed_kmh.iter().enumerate() {
        let col = column(ours, j);
        let pcol = column(&paper.ppv, j);
        let f = fit_exponential(&paper.x_m, &col).ok();
        let fp = fit_exponential(&paper.x_m, &pcol).ok();
        let cell = |f: Option<ExpFit>| {
            f.map_or(("-".into(), "-".into(), "-".into()), |f| {
                (
                    format!("{:.4}", f.a),
                    format!("{:.3}", f.b),
                    format!("{:.3}", f.r2),
                )
            })
        };
        let (a, b, r2) = cell(f);
        let (pa, pb, pr2) = cell(fp);
        let _ = write!(
            doc.body,
            "| {v} km/h | {a} | {b} | {r2} | {pa} | {pb} | {pr2} |"
        );
        if other.is_some() {
            let _ = write!(doc.body, " {} |", cell(other_fit(j)).2);
        }
        doc.body.push('\n');
        min_r2 = min_r2.min(f.map_or(f64::NAN, |f| f.r2));
        fits.push((format!("{v} km/h"), col, f));
    }
    // a speed whose fit failed (a zero or missing PPV) fails the check
    let all_fit = fits.iter().all(|f| f.2.is_some());
    doc.check(
        "attenuation fit r² above 0.9 at every speed",
        all_fit && min_r2 > R2_LIMIT,
        if all_fit {
            format!("smallest r² {min_r2:.3}")
        } else {
            "a fit failed (zero or missing PPV)".into()
        },
    );
    let below: Vec<usize> = (0..paper.speed_kmh.len())
        .filter(|&j| fits[j].2.is_none_or(|f| f.r2 <= R2_LIMIT))
        .collect();
    if !below.is_empty() {
        doc.body
            .push_str("\nWhere our fit's r² is not above 0.9 (or there is no fit), the step between neighbouring receivers over which PPV falls least:\n\n");
    }
    for j in below {
        let col = &fits[j].1;
        let pcol = column(&paper.ppv, j);
        weak_attenuation(
            doc,
            &paper.x_m,
            paper.speed_kmh[j],
            col,
            &pcol,
            other.map(|(s, t)| (s.engine, column(t, j))),
        );
    }
    let x = paper.x_m.clone();
    doc.figure(
        "ppv_vs_distance.png",
        "PPV vz against distance, ours",
        |p| {
            figures::ppv_distance(
                p,
                &format!(
                    "PPV vz against distance ({} engine), with ln V = aX + b",
                    sweep.engine.as_str()
                ),
                &x,
                &fits,
            )
        },
    );
    let pfits: Vec<(String, Vec<f64>, Option<ExpFit>)> = paper
        .speed_kmh
        .iter()
        .enumerate()
        .map(|(j, v)| {
            let col: Vec<f64> = paper.ppv.iter().map(|r| r[j]).collect();
            let f = fit_exponential(&x, &col).ok();
            (format!("{v} km/h"), col, f)
        })
        .collect();
    doc.figure(
        "ppv_vs_distance_paper.png",
        "PPV vz against distance, the paper's Table 4",
        |p| figures::ppv_distance(p, "The paper's Table 4, with ln V = aX + b", &x, &pfits),
    );
    Ok(())
}

/// The other engine's Table 4 (section 3): PPV and its ratio to the paper.
fn other_engine_table(doc: &mut Doc, paper: &PaperTable, s: &Sweep<'_>, t: &[Vec<f64>]) {
    let _ = writeln!(
        doc.body,
        "\nThe same sweep on the {} engine (study {}): a horizontally layered ground, the \
         pavement over the whole surface and point loads, with neither lateral boundaries nor a \
         finite depth. Each cell: PPV (mm/s) and its ratio to the paper.\n",
        s.engine.as_str(),
        s.ids
    );
    table_head(&mut doc.body, &speed_columns(paper));
    for (i, x) in paper.x_m.iter().enumerate() {
        let _ = write!(doc.body, "| {x} |");
        for (&o, &p) in t[i].iter().zip(&paper.ppv[i]) {
            let _ = write!(doc.body, " {} ({:.2}) |", g(o), o / p);
        }
        doc.body.push('\n');
    }
}

/// The column names of a Table 4 layout: the distance, then each speed.
fn speed_columns(paper: &PaperTable) -> Vec<String> {
    let mut cols = vec!["X (m)".to_string()];
    cols.extend(paper.speed_kmh.iter().map(|v| format!("{v} km/h")));
    cols
}

/// Appends a Markdown table's header row and rule for `columns`.
fn table_head(body: &mut String, columns: &[String]) {
    let _ = writeln!(
        body,
        "| {} |\n|{}",
        columns.join(" | "),
        "---|".repeat(columns.len())
    );
}

/// Column `j` (one speed) of a table indexed `[distance][speed]`.
fn column(t: &[Vec<f64>], j: usize) -> Vec<f64> {
    t.iter().map(|row| row[j]).collect()
}

/// Relative fall of PPV from receiver `i` to `i + 1`, 1 (negative: a rise).
fn fall(col: &[f64], i: usize) -> f64 {
    1.0 - col[i + 1] / col[i]
}

/// The index `i` of the step `i -> i + 1` over which `col` falls least,
/// among the steps with a finite fall (0 when none has).
fn flattest_step(col: &[f64]) -> usize {
    (0..col.len().saturating_sub(1))
        .filter(|&k| fall(col, k).is_finite())
        .min_by(|&a, &b| fall(col, a).total_cmp(&fall(col, b)))
        .unwrap_or(0)
}

/// `v` with four significant digits (a small step must not print as none).
fn sig4(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return g(v);
    }
    let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// "falls by 12.3%" or "rises by 4.0%".
fn fall_text(f: f64) -> String {
    if !f.is_finite() {
        "has no finite step".into()
    } else if f >= 0.0 {
        format!("falls by {:.1}%", 100.0 * f)
    } else {
        format!("rises by {:.1}%", -100.0 * f)
    }
}

/// Section 4: one speed whose attenuation fit is poor, its flattest step
/// beside the paper's and, when it ran, the other engine's over the same
/// step. The verdict's rule: none when the paper's column falls by less
/// than [`FLAT_STEP_FALL`] over that step itself (then every model is flat
/// there); else the other engine "flattens too" when it falls by less than
/// half of what the paper's column falls, and "falls as the paper does"
/// otherwise.
fn weak_attenuation(
    doc: &mut Doc,
    x_m: &[f64],
    speed_kmh: f64,
    ours: &[f64],
    paper: &[f64],
    other: Option<(Engine, Vec<f64>)>,
) {
    if ours.len() < 2 || ours.len() != x_m.len() {
        return;
    }
    let i = flattest_step(ours);
    let pi = flattest_step(paper);
    let (xa, xb) = (x_m[i], x_m[i + 1]);
    let _ = write!(
        doc.body,
        "- **{speed_kmh} km/h.** From {xa} to {xb} m our PPV {} ({} to {} mm/s); the paper's \
         {} there. The paper's own flattest step is {} to {} m, where it {}.",
        fall_text(fall(ours, i)),
        sig4(ours[i]),
        sig4(ours[i + 1]),
        fall_text(fall(paper, i)),
        x_m[pi],
        x_m[pi + 1],
        fall_text(fall(paper, pi)),
    );
    if fall(paper, pi) < FLAT_STEP_FALL {
        doc.body
            .push_str(" So the paper's column has a flat step of its own.");
    }
    if let Some((engine, col)) = other.filter(|(_, c)| c.len() == ours.len()) {
        let f = fall(&col, i);
        let r2 = fit_exponential(x_m, &col).map_or("-".into(), |f| format!("{:.3}", f.r2));
        let _ = write!(
            doc.body,
            " The {} engine over the same step {} (its r² at this speed: {r2}).",
            engine.as_str(),
            fall_text(f)
        );
        let pf = fall(paper, i);
        if pf.is_nan() || pf < FLAT_STEP_FALL {
            doc.body.push_str(
                " The paper's column is about as flat over this step, so no model's boundaries \
                 are singled out by it.",
            );
        } else if f < 0.5 * pf {
            doc.body.push_str(
                " It flattens there too, with neither lateral boundaries nor a finite depth, so \
                 the flat step likely belongs to the wave field of the pass (the waves of the two axles \
                 and of the plateau's two ramps add with a phase that changes with distance), \
                 not to the FD grid's boundaries.",
            );
        } else {
            doc.body.push_str(
                " It falls there as the paper does, so the flat step is likely the FD grid's: \
                 the body-mode waves (1-2 Hz) are long against the PMLs and the grid's depth, \
                 which absorb them least.",
            );
        }
    }
    doc.body.push('\n');
}

/// Per pass: (name, front peak kN, front dynamic amplitude kN, dominant
/// frequency of each axle Hz).
fn axle_rows(doc: &mut Doc, passes: &[&Pass]) {
    doc.body.push_str(
        "| pass | axle | static (kN) | peak (kN) | min (kN) | peak dynamic (kN) | dominant frequency (Hz) | co-simulation against the vehicle alone |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in passes {
        let v = &p.loads.vehicles[0];
        for a in &v.result.axles {
            let dynamic = (a.peak_n - a.static_n).max(a.static_n - a.min_n);
            let _ = writeln!(
                doc.body,
                "| {} | {} | {} | {} | {} | {} | {} | {:.1e} |",
                p.name,
                a.name,
                g(a.static_n / 1e3),
                g(a.peak_n / 1e3),
                g(a.min_n / 1e3),
                g(dynamic / 1e3),
                g(a.dominant_freq_hz),
                p.csv_vs_model
            );
        }
    }
}

fn ppv_rows(doc: &mut Doc, passes: &[&Pass], base: Option<&Pass>) {
    let Some(first) = passes.first() else { return };
    let mut head = String::from("| receiver |");
    let mut rule = String::from("|---|");
    for p in passes {
        let _ = write!(head, " {} z | {} x |", p.name, p.name);
        rule.push_str("---|---|");
        if base.is_some() {
            head.push_str(" change of z |");
            rule.push_str("---|");
        }
    }
    let _ = writeln!(doc.body, "\nPPV (mm/s):\n\n{head}\n{rule}");
    for r in &first.receivers {
        let _ = write!(doc.body, "| {} ({} m) |", r.name, r.x_m);
        for p in passes {
            let q = p.receiver(&r.name);
            let (z, x) = q.map_or((f64::NAN, f64::NAN), |q| (q.ppv_mm_s[2], q.ppv_mm_s[0]));
            let _ = write!(doc.body, " {} | {} |", g(z), g(x));
            if let Some(b) = base {
                let _ = write!(doc.body, " {} |", pct(z, b.vz(&r.name)));
            }
        }
        doc.body.push('\n');
    }
}

fn spectra_figure(
    doc: &mut Doc,
    file: &str,
    title: &str,
    passes: &[&Pass],
    markers: &[(String, f64)],
) {
    let series: Vec<(String, Vec<f64>, Vec<f64>)> = passes
        .iter()
        .filter_map(|p| {
            let v = &p.loads.vehicles[0];
            let a = &v.result.axles[0];
            let dynamic: Vec<f64> = a.load_n.iter().map(|x| (x - a.static_n) / 1e3).collect();
            let s = crate::analysis::amplitude_spectrum(
                &dynamic,
                v.result.dt_s,
                crate::analysis::Window::Hann,
            )
            .ok()?;
            let keep = s.freq_hz.iter().take_while(|&&f| f <= 30.0).count();
            Some((
                format!("{}, front axle", p.name),
                s.freq_hz[..keep].to_vec(),
                s.amplitude[..keep].to_vec(),
            ))
        })
        .collect();
    doc.figure(file, title, |p| {
        figures::spectra(p, title, &series, markers)
    });
}

fn history_figure(doc: &mut Doc, file: &str, title: &str, passes: &[&Pass]) {
    let n = passes
        .iter()
        .map(|p| p.loads.time_s.len())
        .min()
        .unwrap_or(0);
    let Some(first) = passes.first() else { return };
    let t = first.loads.time_s[..n].to_vec();
    let series: Vec<(String, Vec<f64>, f64)> = passes
        .iter()
        .map(|p| {
            let a = &p.loads.vehicles[0].result.axles[0];
            (
                format!("{}, front axle", p.name),
                a.load_n[..n].iter().map(|x| x / 1e3).collect(),
                a.static_n / 1e3,
            )
        })
        .collect();
    doc.figure(file, title, |p| {
        figures::axle_histories(p, title, &t, &series)
    });
}

fn eigen_markers() -> Vec<(String, f64)> {
    PHYSICS_MD_MODES_HZ
        .iter()
        .zip(["bounce", "pitch", "front hop", "rear hop"])
        .map(|(f, n)| (format!("{n} {f} Hz"), *f))
        .collect()
}

/// Section 5.
fn reducers(doc: &mut Doc, s: &StudyResult) -> Result<(), ReportError> {
    let _ = writeln!(
        doc.body,
        "\n## 5. The three speed reducers at 36 km/h\n\nStudy `{}` ({} engine): case 1 the speed cushion, case 2 the short sinusoidal hump, case 3 the trapezoidal plateau (physics.md section 4).\n",
        s.study.id,
        s.study.engine.as_str()
    );
    let passes: Vec<&Pass> = s.passes.iter().collect();
    if passes.len() != 3 {
        return Err(ReportError::PassCount {
            study: "speed reducers",
            found: passes.len(),
            expected: 3,
        });
    }
    axle_rows(doc, &passes);
    ppv_rows(doc, &passes, None);
    history_figure(
        doc,
        "reducers_axle_loads.png",
        "Front axle load, speed reducers at 36 km/h",
        &passes,
    );
    let markers = eigen_markers();
    spectra_figure(
        doc,
        "reducers_spectra.png",
        "Front axle dynamic load spectrum, speed reducers",
        &passes,
        &markers,
    );

    // the paper's findings (physics.md section 6)
    let hump = s.pass(HUMP_PASS).ok_or(ReportError::NoPass(HUMP_PASS))?;
    let others: Vec<&Pass> = passes
        .iter()
        .copied()
        .filter(|p| p.name != HUMP_PASS)
        .collect();
    let peak = |p: &Pass| {
        p.loads.vehicles[0]
            .result
            .axles
            .iter()
            .map(|a| a.peak_n)
            .fold(0.0, f64::max)
    };
    let fdom = |p: &Pass| p.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let near: Vec<&str> = hump.receivers.iter().map(|r| r.name.as_str()).collect();
    let hump_highest_ppv = near
        .iter()
        .all(|r| others.iter().all(|o| hump.vz(r) > o.vz(r)));
    let hump_highest_load = others.iter().all(|o| peak(hump) > peak(o));
    let hump_hop = (8.0..=14.0).contains(&fdom(hump));
    let others_body = others.iter().all(|o| fdom(o) < 4.0);
    let _ = writeln!(
        doc.body,
        "\nThe paper's findings (physics.md section 6) against these runs:\n\n\
         - The short hump gives the highest axle load: {} (peak {} kN against {}).\n\
         - The short hump gives the highest PPV vz at every receiver: {}.\n\
         - Its front axle load is dominated by axle hop (8-14 Hz): {} ({} Hz).\n\
         - The cushion and the trapezoidal plateau are dominated by body modes (below 4 Hz): {} ({}).",
        yes(hump_highest_load),
        g(peak(hump) / 1e3),
        others
            .iter()
            .map(|o| format!("{} kN ({})", g(peak(o) / 1e3), o.name))
            .collect::<Vec<_>>()
            .join(", "),
        yes(hump_highest_ppv),
        yes(hump_hop),
        g(fdom(hump)),
        yes(others_body),
        others
            .iter()
            .map(|o| format!("{} {} Hz", o.name, g(fdom(o))))
            .collect::<Vec<_>>()
            .join(", ")
    );
    doc.check(
        "reducers: the short hump gives the highest axle load and PPV",
        hump_highest_load && hump_highest_ppv,
        format!("peak {} kN", g(peak(hump) / 1e3)),
    );
    doc.check(
        "reducers: short hump axle hop, cushion and plateau body modes",
        hump_hop && others_body,
        format!(
            "{} Hz; {}",
            g(fdom(hump)),
            others
                .iter()
                .map(|o| format!("{} Hz", g(fdom(o))))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    // steeper ramp against higher but gentler: case 1 (0.06 m over 0.5 m) against case 3 (0.10 m over 1 m)
    if let (Some(c1), Some(c3)) = (s.pass("case1-cushion"), s.pass("case3-plateau")) {
        let steeper_more = c1.receivers.iter().all(|r| c1.vz(&r.name) > c3.vz(&r.name));
        let _ = writeln!(
            doc.body,
            "- A steeper ramp gives more vibration than a higher but gentler one (case 1, 0.06 m over a 0.5 m ramp, against case 3, 0.10 m over 1 m): {} (vz at {}: {} against {} mm/s).",
            yes(steeper_more),
            c1.receivers[0].name,
            g(c1.vz(&c1.receivers[0].name)),
            g(c3.vz(&c1.receivers[0].name))
        );
        doc.check(
            "reducers: the steeper ramp (case 1) above the higher, gentler one (case 3)",
            steeper_more,
            format!(
                "vz at {}: {} against {} mm/s",
                c1.receivers[0].name,
                g(c1.vz(&c1.receivers[0].name)),
                g(c3.vz(&c1.receivers[0].name))
            ),
        );
    }
    Ok(())
}

/// Section 6.
fn suspensions(doc: &mut Doc, s: &StudyResult) -> Result<(), ReportError> {
    let _ = writeln!(
        doc.body,
        "\n## 6. Air against leaf-spring suspension over the short hump at 36 km/h\n\nStudy `{}` ({} engine), one soil process, the vehicle model swapped between the passes.\n",
        s.study.id,
        s.study.engine.as_str()
    );
    let passes: Vec<&Pass> = s.passes.iter().collect();
    if passes.len() != 2 {
        return Err(ReportError::PassCount {
            study: "suspensions",
            found: passes.len(),
            expected: 2,
        });
    }
    axle_rows(doc, &passes);
    ppv_rows(doc, &passes, Some(passes[0]));
    history_figure(
        doc,
        "suspensions_axle_loads.png",
        "Front axle load, air against leaf suspension",
        &passes,
    );
    spectra_figure(
        doc,
        "suspensions_spectra.png",
        "Front axle dynamic load spectrum, air against leaf",
        &passes,
        &eigen_markers(),
    );
    let (a, l) = (passes[0], passes[1]);
    let fa = a.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let fl = l.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let changes: Vec<f64> = a
        .receivers
        .iter()
        .map(|r| l.vz(&r.name) / a.vz(&r.name) - 1.0)
        .collect();
    let mean = changes.iter().sum::<f64>() / changes.len().max(1) as f64;
    let _ = writeln!(
        doc.body,
        "\nThe stiffer {} suspension moves the front axle's dominant frequency from {} Hz ({}) to {} Hz and changes PPV vz by {:+.1}% on average over the receivers ({:+.1}% to {:+.1}%). physics.md section 6 expects a change of the dominant frequency and of the level; it gives no direction.",
        l.name,
        g(fa),
        a.name,
        g(fl),
        100.0 * mean,
        100.0 * changes.iter().cloned().fold(f64::INFINITY, f64::min),
        100.0 * changes.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    doc.check(
        "suspensions: the leaf spring changes the dominant axle-load frequency",
        (fl / fa - 1.0).abs() > 0.05,
        format!(
            "{} -> {} Hz; PPV vz {:+.1}% on average",
            g(fa),
            g(fl),
            100.0 * mean
        ),
    );
    Ok(())
}

/// Section 7.
fn contact_variants(doc: &mut Doc, st: &[StudyResult]) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 7. Contact variants: lift-off and the tyre footprint\n\n\
         The seed's runs use `linear` point contact (the tyre may pull). `unilateral` lets a wheel \
         leave the road; the footprint filter averages the road over 0.25 m, as a tyre envelopes \
         a short obstacle. Each variant against the linear point-contact run on the same engine.\n",
    );
    let val_contact = find(st, Role::ValidationContact);
    let hump_contact = find(st, Role::HumpContact);
    let engine = val_contact.first().map(|s| s.study.engine);
    // baselines on the same engine
    let val_base = st
        .iter()
        .find(|s| {
            matches!(s.study.role, Role::Validation | Role::OtherEngine)
                && Some(s.study.engine) == engine
        })
        .ok_or(ReportError::NoContactBase)?;
    let hump_base = one(st, Role::Reducers)?;
    for (label, base, variants) in [
        (
            "validation pass (plateau, 30 km/h)",
            first_pass(val_base)?,
            val_contact,
        ),
        (
            "short hump (case 2, 36 km/h)",
            hump_base
                .pass(HUMP_PASS)
                .ok_or(ReportError::NoPass(HUMP_PASS))?,
            hump_contact,
        ),
    ] {
        let _ = writeln!(
            doc.body,
            "\n**{label}**\n\n| contact | front peak (kN) | front min (kN) | front airborne (s) | rear peak (kN) | {} |\n|---|---|---|---|---|{}",
            base.receivers
                .iter()
                .map(|r| format!("vz {} (mm/s)", r.name))
                .collect::<Vec<_>>()
                .join(" | "),
            "---|".repeat(base.receivers.len())
        );
        let mut rows: Vec<(String, &Pass)> = vec![("linear, point".into(), base)];
        for v in &variants {
            rows.push((
                v.study
                    .what
                    .split(", ")
                    .last()
                    .unwrap_or(&v.study.id)
                    .to_string(),
                first_pass(v)?,
            ));
        }
        let mut max_change = 0.0f64;
        for (name, p) in &rows {
            let ax = &p.loads.vehicles[0].result.axles;
            let cells: Vec<String> = base
                .receivers
                .iter()
                .map(|r| {
                    let z = p.vz(&r.name);
                    if std::ptr::eq(*p, base) {
                        g(z)
                    } else {
                        max_change = max_change.max((z / base.vz(&r.name) - 1.0).abs());
                        format!("{} ({})", g(z), pct(z, base.vz(&r.name)))
                    }
                })
                .collect();
            let _ = writeln!(
                doc.body,
                "| {name} | {} | {} | {} | {} | {} |",
                g(ax[0].peak_n / 1e3),
                g(ax[0].min_n / 1e3),
                g(ax[0].lift_off.airborne_s),
                g(ax.get(1).map_or(f64::NAN, |a| a.peak_n / 1e3)),
                cells.join(" | ")
            );
        }
        let _ = writeln!(
            doc.body,
            "\nLargest change of PPV vz by a variant: {:.1}%.",
            100.0 * max_change
        );
    }
    Ok(())
}

fn pair_table(doc: &mut Doc, a: &Pass, b: &Pass, la: &str, lb: &str) -> Vec<(String, f64, f64)> {
    let _ = writeln!(
        doc.body,
        "| receiver | vz {la} | vz {lb} | {lb} / {la} | vx {la} | vx {lb} | {lb} / {la} |\n|---|---|---|---|---|---|---|"
    );
    let mut out = Vec::new();
    for r in &a.receivers {
        let Some(q) = b.receiver(&r.name) else {
            continue;
        };
        let _ = writeln!(
            doc.body,
            "| {} ({} m) | {} | {} | {:.3} | {} | {} | {:.3} |",
            r.name,
            r.x_m,
            g(r.ppv_mm_s[2]),
            g(q.ppv_mm_s[2]),
            q.ppv_mm_s[2] / r.ppv_mm_s[2],
            g(r.ppv_mm_s[0]),
            g(q.ppv_mm_s[0]),
            q.ppv_mm_s[0] / r.ppv_mm_s[0]
        );
        out.push((r.name.clone(), r.ppv_mm_s[2], q.ppv_mm_s[2]));
    }
    out
}

/// Section 8.
fn two_way(doc: &mut Doc, one_way: &StudyResult, two: &StudyResult) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 8. One-way against two-way coupling (validation pass)\n\n\
         Two-way coupling adds the ground's surface displacement under each wheel to the road \
         profile the tyre sees. The seed argues that the road is stiff enough for one-way coupling.\n\n",
    );
    let (a, b) = (first_pass(one_way)?, first_pass(two)?);
    let rows = pair_table(doc, a, b, "one-way", "two-way");
    let worst = rows
        .iter()
        .map(|(_, x, y)| (y / x - 1.0).abs())
        .fold(0.0, f64::max);
    let _ = writeln!(
        doc.body,
        "\nLargest PPV vz difference: {:.2}%. The two-way run's axle loads differ from the vehicle alone on the rigid road by at most {:.2e} of the peak load.",
        100.0 * worst,
        b.csv_vs_model
    );
    doc.check(
        "two-way against one-way: PPV vz difference small (below 5%)",
        worst < 0.05,
        format!("largest {:.2}%", 100.0 * worst),
    );
    Ok(())
}

/// Section 9.
fn engines(doc: &mut Doc, fd: &StudyResult, lay: &StudyResult) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 9. Finite differences against the layered engine (validation pass)\n\n\
         The same pass on both engines. The FD grid holds the pavement as the 6.2 m strip under \
         the road; the layered engine cannot, and spreads the pavement layers over the whole \
         surface, so the receivers beside the road stand on asphalt in the layered model and on \
         loam in the FD model. On identical layered ground the two engines agree in PPV within the \
         10% that `soil/src/tests/against_layered.rs` demands; what differs here is the ground model.\n\n",
    );
    let (a, b) = (first_pass(fd)?, first_pass(lay)?);
    let rows = pair_table(doc, a, b, "FD", "layered");
    let (lo, hi) = rows
        .iter()
        .map(|(_, x, y)| y / x)
        .fold((f64::INFINITY, 0.0f64), |(l, h), r| (l.min(r), h.max(r)));
    let _ = writeln!(doc.body, "\nPPV vz layered / FD from {lo:.2} to {hi:.2}.");
    let vx_ratio: Vec<f64> = a
        .receivers
        .iter()
        .filter_map(|r| b.receiver(&r.name).map(|q| q.ppv_mm_s[0] / r.ppv_mm_s[0]))
        .collect();
    if !vx_ratio.is_empty() && vx_ratio.iter().all(|&r| r < lo) {
        let top = vx_ratio.iter().cloned().fold(0.0, f64::max);
        let _ = writeln!(
            doc.body,
            "The horizontal component differs far more (vx layered / FD at most {top:.2}). The \
             stiff asphalt spread over the surface holds the surface's horizontal motion down in \
             the layered model, which the 6.2 m strip does not do beside the road. On identical \
             layered ground (the pavement spread in both engines) the two engines agree in vx \
             within 20% and in vz within 10% on the coarse grid, and on a homogeneous half-space \
             within 10% in both (`soil/src/tests/against_layered.rs`: its CI tests and the figures in \
             its module docs); the FD grid holds the thin asphalt by Backus' layered average of \
             the cells it cuts (`soil/src/medium.rs`). So the difference here is the ground \
             model, and the FD engine's horizontal PPV is the strip's."
        );
    }
    Ok(())
}

/// Section 10.
fn grid_convergence(
    doc: &mut Doc,
    base: &StudyResult,
    fine: &StudyResult,
) -> Result<(), ReportError> {
    let _ = writeln!(
        doc.body,
        "\n## 10. Grid convergence (validation pass)\n\n\
         h = {} m against h = {} m, everything else the same.\n",
        base.h_m(),
        fine.h_m()
    );
    let (a, b) = (first_pass(base)?, first_pass(fine)?);
    let rows = pair_table(doc, a, b, "h", "finer h");
    let mut ok = true;
    let mut detail = Vec::new();
    for key in ["x8", "x16"] {
        if let Some((_, x, y)) = rows.iter().find(|(n, _, _)| n == key) {
            let c = (y / x - 1.0).abs();
            ok &= c < GRID_REL;
            detail.push(format!("{key} {:+.1}%", 100.0 * (y / x - 1.0)));
        } else {
            ok = false;
            detail.push(format!("{key} missing"));
        }
    }
    let _ = writeln!(
        doc.body,
        "\nChange of PPV vz at 8 m and 16 m: {}.",
        detail.join(", ")
    );
    doc.check(
        format!(
            "grid convergence: PPV vz at 8 and 16 m changes by less than {:.0}%",
            100.0 * GRID_REL
        ),
        ok,
        detail.join(", "),
    );
    Ok(())
}

/// Section 11: the default grid against the uniform reference grid, for
/// the validation pass and, where the speed reducers ran on FD, the short
/// hump.
fn default_grid(doc: &mut Doc, st: &[StudyResult]) -> Result<(), ReportError> {
    doc.body.push_str(
        "\n## 11. The default grid against the uniform reference grid\n\n\
         The default FD grid stacks blocks that coarsen with depth, each at its own time step, \
         with the pavement strip at a smaller step of its own (`soil/src/fd/`). The uniform grid, \
         one spacing and one time step everywhere, is the reference it must reproduce: PPV vz \
         within 3% and PPV vx within 5% at every receiver.\n",
    );
    let validation = one(st, Role::Validation)?;
    let mut cases = vec![(
        "validation pass",
        validation,
        first_pass(validation)?,
        one(st, Role::UniformGrid)?,
    )];
    if let Ok(reference) = one(st, Role::HumpUniformGrid) {
        let reducers = one(st, Role::Reducers)?;
        if reducers.study.engine == Engine::Fd {
            let hump = reducers
                .pass(HUMP_PASS)
                .ok_or_else(|| ReportError::NoPassIn(reducers.study.id.clone()))?;
            cases.push(("short hump", reducers, hump, reference));
        }
    }
    for (what, study, default, reference) in cases {
        let _ = writeln!(
            doc.body,
            "\n{what}: study `{}` (default grid, {} cells) against `{}` (uniform grid, {} cells).\n",
            study.study.id,
            study.cells(),
            reference.study.id,
            reference.cells()
        );
        let uniform = first_pass(reference)?;
        pair_table(doc, uniform, default, "uniform", "default");
        let (mut vz, mut vx, mut finite) = (0.0f64, 0.0f64, true);
        let mut missing = Vec::new();
        for r in &uniform.receivers {
            match default.receiver(&r.name) {
                Some(q) => {
                    let dz = (q.ppv_mm_s[2] / r.ppv_mm_s[2] - 1.0).abs();
                    let dx = (q.ppv_mm_s[0] / r.ppv_mm_s[0] - 1.0).abs();
                    // a zero reference PPV is no agreement
                    finite &= dz.is_finite() && dx.is_finite();
                    vz = vz.max(dz);
                    vx = vx.max(dx);
                }
                None => missing.push(r.name.as_str()),
            }
        }
        let ok = missing.is_empty()
            && finite
            && !uniform.receivers.is_empty()
            && vz < DEFAULT_GRID_VZ_REL
            && vx < DEFAULT_GRID_VX_REL;
        let detail = if missing.is_empty() {
            format!(
                "largest difference vz {:.2}%, vx {:.2}%",
                100.0 * vz,
                100.0 * vx
            )
        } else {
            format!("receivers missing: {}", missing.join(", "))
        };
        let _ = writeln!(doc.body, "\n{detail}.");
        doc.check(
            format!(
                "default grid against the uniform grid, {what}: PPV vz within {:.0}%, vx within {:.0}%",
                100.0 * DEFAULT_GRID_VZ_REL,
                100.0 * DEFAULT_GRID_VX_REL
            ),
            ok,
            detail,
        );
    }
    Ok(())
}

/// Section 12.
fn discussion(
    doc: &mut Doc,
    paper: &PaperTable,
    sweep: &Sweep<'_>,
    ours: &[Vec<f64>],
    other: Option<&(Sweep<'_>, Vec<Vec<f64>>)>,
) {
    doc.body
        .push_str("\n## 12. Differences larger than 30% from the paper\n\n");
    let mut cells = Vec::new();
    for (i, x) in paper.x_m.iter().enumerate() {
        for (j, v) in paper.speed_kmh.iter().enumerate() {
            let r = ours[i][j] / paper.ppv[i][j];
            if (r - 1.0).abs() > DISCUSS_REL {
                cells.push((*x, *v, r));
            }
        }
    }
    if cells.is_empty() {
        doc.body
            .push_str("No cell of Table 4 differs from the paper by more than 30%.\n");
        return;
    }
    // How each cell sits against its neighbours along the receiver line:
    // a paper value out of line with its own column shows as a fall into
    // the cell unlike the fall out of it.
    doc.body.push_str(
        "Falls are of PPV along the receiver line, from the previous receiver into the cell and \
         from the cell to the next one, ours / the paper's.\n\n",
    );
    let mut cols: Vec<String> = [
        "X (m)",
        "speed (km/h)",
        "ours / paper",
        "fall into the cell",
        "fall out of the cell",
    ]
    .map(String::from)
    .into();
    cols.extend(other.map(|(os, _)| format!("{} engine / paper", os.engine.as_str())));
    table_head(&mut doc.body, &cols);
    let nx = paper.x_m.len();
    let mut paper_step = Vec::new();
    for &(x, v, r) in &cells {
        let i = paper.x_m.iter().position(|&p| p == x).unwrap_or(0);
        let j = paper.speed_kmh.iter().position(|&p| p == v).unwrap_or(0);
        let ocol = column(ours, j);
        let pcol = column(&paper.ppv, j);
        // (ours, the paper's) relative fall over step k
        let step = |k: usize| (fall(&ocol, k), fall(&pcol, k));
        let into = (i > 0).then(|| step(i - 1));
        let out = (i + 1 < nx).then(|| step(i));
        let text = |f: Option<(f64, f64)>| {
            f.map_or("-".into(), |(o, p)| {
                format!("{:.0}% / {:.0}%", 100.0 * o, 100.0 * p)
            })
        };
        let _ = write!(
            doc.body,
            "| {x} | {v} | {r:.2} | {} | {} |",
            text(into),
            text(out)
        );
        if let Some((_, t)) = other {
            let _ = write!(doc.body, " {:.2} |", t[i][j] / paper.ppv[i][j]);
        }
        doc.body.push('\n');
        // the paper's column drops into the receiver and then flattens,
        // against ours: a step in the paper's column, not in ours
        if let (Some((o_in, p_in)), Some((o_out, p_out))) = (into, out)
            && r > 1.0
            && p_in > o_in + PAPER_STEP_FALL
            && p_out < o_out
        {
            paper_step.push(format!("{x} m at {v} km/h"));
        }
    }
    let cells_n = |n: usize| format!("{n} cell{}", if n == 1 { "" } else { "s" });
    let high_far = cells.iter().filter(|c| c.2 > 1.0 && c.0 >= 12.0).count();
    let low_far = cells.iter().filter(|c| c.2 < 1.0 && c.0 >= 12.0).count();
    let near = cells.iter().filter(|c| c.0 < 12.0).count();
    let slow = cells.iter().filter(|c| c.1 <= 15.0).count();
    doc.body
        .push_str("\nLikely causes, by the pattern of the cells above:\n\n");
    if sweep.engine == Engine::Layered {
        doc.body.push_str(
            "- **The engine.** This Table 4 is the layered engine's: a horizontally layered \
             ground with the pavement spread over the whole surface and point loads, where the \
             paper's model (and our FD grid) holds a 6.2 m pavement strip with footprint loads. \
             Section 3 puts the FD grid's 30 km/h column beside it and section 9 compares the two \
             engines on the validation pass.\n",
        );
    }
    if !paper_step.is_empty() {
        let _ = writeln!(
            doc.body,
            "- **A step in the paper's column ({}).** Ours is above the paper there; into the \
             receiver the paper's PPV falls by more than {:.0} points more than ours, and out of \
             it by less than ours: the paper's column drops to the receiver and then flattens, \
             which ours does not. The difference there lies in the shape of the paper's column \
             (its mesh grading and its boundaries, below) more than in a level of ours; see the \
             neighbouring cells in section 3.",
            paper_step.join(", "),
            100.0 * PAPER_STEP_FALL
        );
    }
    if high_far > 0 {
        doc.body.push_str(&format!(
            "- **Ours above the paper at 12 m and beyond ({}).** The paper's mesh grows \
             from 0.3 m near the road toward its boundaries, so its far field is resolved by fewer \
             points per wavelength than ours (h uniform); a coarse mesh damps and disperses the short \
             waves numerically. Its Rayleigh damping also varies with frequency (it rises below the \
             lower of its two frequencies, where the body-mode band of 1-2 Hz lies), whereas our \
             constant Q holds the ratio over 2-40 Hz. And its viscous dashpots on the lateral \
             boundaries absorb less at oblique incidence than the PML; their reflections would raise \
             the paper's far field, so they do not explain ours being the higher.\n",
            cells_n(high_far)
        ));
    }
    if low_far > 0 {
        doc.body.push_str(&format!(
            "- **Ours below the paper at 12 m and beyond ({}).** The paper's rigid base at \
             15 m reflects the downgoing waves back to the surface, and its dashpots reflect part of \
             the waves that reach the lateral boundaries; our absorbing base and PML let that energy \
             go, as a real half-space does. The field data at 8 and 16 m (physics.md section 6) are \
             of the same order as the table, so the table itself carries this uncertainty.\n",
            cells_n(low_far)
        ));
    }
    if near > 0 {
        doc.body.push_str(&format!(
            "- **Differences within 8 m ({}).** Near the road the result depends most on how \
             the load reaches the ground: the footprint (0.3 m x 0.3 m in the paper's model and our FD grid, point loads in the layered engine), the pavement \
             strip (held by effective-medium averaging of the cells the 0.15 m asphalt cuts in our \
             grid) and the contact model (section 7 shows how much lift-off and the footprint filter \
             change the PPV).\n",
            cells_n(near)
        ));
    }
    if slow > 0 {
        doc.body.push_str(&format!(
            "- **At 15 km/h ({}).** At the lowest speed the axle loads are smallest and \
             dominated by the body modes; the ground response is then most sensitive to the damping \
             model's behaviour at 1-2 Hz, where Rayleigh damping and constant Q differ most.\n",
            cells_n(slow)
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn doc() -> Doc {
        Doc {
            body: String::new(),
            checks: Vec::new(),
            fig_dir: PathBuf::new(),
            fig_rel: String::new(),
            figures: Vec::new(),
        }
    }

    #[test]
    fn the_flattest_step_is_the_smallest_relative_fall() {
        // falls of 50%, 10%, -5% (a rise) and 20%
        let col = [4.0, 2.0, 1.8, 1.89, 1.512];
        assert_eq!(flattest_step(&col), 2);
        assert!((fall(&col, 2) + 0.05).abs() < 1e-12);
        assert!((fall(&col, 3) - 0.2).abs() < 1e-12);
        assert_eq!(fall_text(-0.05), "rises by 5.0%");
        assert_eq!(fall_text(0.1), "falls by 10.0%");
        assert_eq!(sig4(0.13486), "0.1349");
        assert_eq!(sig4(2.0), "2.000");
        assert_eq!(sig4(188.04), "188.0");
    }

    #[test]
    fn the_other_engines_verdict_follows_its_rule() {
        let x = [4.0, 8.0, 12.0, 16.0];
        // ours flat from 8 to 12 m; the paper falls by 20% there
        let ours = [1.0, 0.5, 0.499, 0.3];
        let paper = [1.0, 0.5, 0.4, 0.3];
        // the text for the other engine's PPV at 12 m (none: no other engine)
        let text = |other_12m: Option<f64>| {
            let mut d = doc();
            let other = other_12m.map(|v| (Engine::Layered, vec![1.0, 0.5, v, 0.3]));
            weak_attenuation(&mut d, &x, 15.0, &ours, &paper, other);
            d.body
        };
        // the other engine falls by 5% there: less than half of 20%
        let t = text(Some(0.475));
        assert!(!t.contains("a flat step of its own"), "{t}");
        for part in [
            "From 8 to 12 m our PPV falls by 0.2%",
            "the paper's falls by 20.0% there",
            "over the same step falls by 5.0%",
            "It flattens there too",
        ] {
            assert!(t.contains(part), "{part:?} not in {t}");
        }
        // by 15%: more than half of 20%
        let t = text(Some(0.425));
        assert!(t.contains("It falls there as the paper does"), "{t}");
        // the paper's column flat over the step too: no model singled out
        let mut d = doc();
        let flat_paper = [1.0, 0.5, 0.49, 0.3];
        let other = Some((Engine::Layered, vec![1.0, 0.5, 0.45, 0.3]));
        weak_attenuation(&mut d, &x, 15.0, &ours, &flat_paper, other);
        assert!(
            d.body.contains("about as flat over this step"),
            "{}",
            d.body
        );
        assert!(!d.body.contains("It f"), "{}", d.body);
        assert!(d.body.contains("a flat step of its own"), "{}", d.body);
        // without the other engine, no verdict
        let t = text(None);
        assert!(!t.contains("It f"), "{t}");
    }

    #[test]
    fn a_cell_where_the_papers_column_steps_is_named_as_such() {
        // one speed; the paper drops 40% into 16 m and 5% out, ours 8% and 20%
        let paper = PaperTable {
            x_m: vec![12.0, 16.0, 20.0],
            speed_kmh: vec![30.0],
            ppv: vec![vec![0.8], vec![0.48], vec![0.456]],
        };
        let ours = vec![vec![0.70], vec![0.644], vec![0.515]];
        let sweep = Sweep {
            engine: Engine::Fd,
            ids: "`s`".into(),
            count: 1,
            passes: Vec::new(),
        };
        let mut d = doc();
        discussion(&mut d, &paper, &sweep, &ours, None);
        assert!(
            d.body.contains("| 16 | 30 | 1.34 | 8% / 40% | 20% / 5% |"),
            "{}",
            d.body
        );
        assert!(
            d.body
                .contains("A step in the paper's column (16 m at 30 km/h)"),
            "{}",
            d.body
        );
        // the same cell level, but the paper's column falls as ours does
        let paper = PaperTable {
            ppv: vec![vec![0.6], vec![0.48], vec![0.384]],
            ..paper
        };
        let mut d = doc();
        discussion(&mut d, &paper, &sweep, &ours, None);
        assert!(d.body.contains("| 16 | 30 | 1.34 |"), "{}", d.body);
        assert!(
            !d.body.contains("A step in the paper's column"),
            "{}",
            d.body
        );
    }
}
