//! The result files of one pass: one module per product.

mod assessment;
mod attenuation;
mod axles;
mod octaves;
mod plots;
mod ppv;
mod spectra;

pub(crate) use attenuation::CompFit;
pub use attenuation::MIN_FIT_DISTANCES;
pub(crate) use plots::ppv_vs_distance_plot;

use assessment::{Assessed, ReceiverAssessment};
use attenuation::Attenuation;
use axles::Axles;
use octaves::third_octaves;
use plots::PassPlots;
use ppv::{ppv_csv, receiver_peaks};
use spectra::spectra_csv;

use super::config::ScenarioRecord;
use super::summary::PassSummary;
use super::{ResultsError, Table, TableProblem, time_step, write_text};
use crate::analysis::octave::{BAND_DESCRIPTION, V_REF_M_S};
use crate::analysis::{
    self, AssessError, Assessment, BuildingClass, ExpFit, FitError, MM_PER_M, PowerFit, Window,
};
use crate::io;
use crate::plot;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Velocity components, in file order.
pub(crate) const COMPONENTS: [&str; 3] = ["x", "y", "z"];

/// Peaks and dominant frequencies of one receiver.
#[derive(Debug, Clone)]
pub(crate) struct ReceiverPpv {
    pub name: String,
    pub x_m: f64,
    pub y_m: f64,
    pub depth_m: f64,
    pub ppv_mm_s: [f64; 3],
    pub t_peak_s: [f64; 3],
    pub vector_mm_s: f64,
    pub t_vector_s: f64,
    pub f_dom_hz: [f64; 3],
}

/// Everything the report needs of one pass.
#[derive(Debug, Clone)]
pub(crate) struct PassReport {
    pub name: String,
    pub receivers: Vec<ReceiverPpv>,
    pub surface_x_m: Vec<f64>,
    pub surface_ppv: [Vec<f64>; 3],
    pub fits: [CompFit; 3],
    pub class: Option<BuildingClass>,
    pub user_limit_mm_s: Option<f64>,
    pub assessment_note: Option<String>,
    pub assessments: Vec<ReceiverAssessment>,
    /// (file name, Ok or why it was not drawn).
    pub plots: Vec<(String, Result<(), plot::PlotError>)>,
}

/// Shortest round-trip text of `v` (negative zero written as 0).
fn f(v: f64) -> String {
    format!("{}", v + 0.0)
}

/// Builds the files of pass `p` of the run in `dir` (whose recorded
/// scenario is `config`) in `dir/<pass>/`: its peaks, attenuation fits,
/// spectra, one-third-octave levels, assessment and plots, in that order.
pub(crate) fn process(
    dir: &Path,
    config: &ScenarioRecord,
    p: &PassSummary,
    written: &mut Vec<PathBuf>,
) -> Result<PassReport, ResultsError> {
    let name = p.name.clone();
    let pdir = dir.join(&name);
    let rpath = pdir.join(crate::io::receivers::FILE);
    let rec = Receivers::read(rpath)?;
    let receivers = receiver_peaks(&rec, p)?;
    write_text(pdir.join("ppv.csv"), &ppv_csv(&receivers), written)?;
    let att = Attenuation::of(&receivers);
    write_text(
        pdir.join("attenuation.json"),
        &att.json(&receivers)?,
        written,
    )?;
    let axles = Axles::read(&pdir, p)?;
    write_text(
        pdir.join("spectra.csv"),
        &spectra_csv(&axles, &receivers, &rec),
        written,
    )?;
    let (octaves, vz_levels) = third_octaves(&receivers, &rec)?;
    write_text(pdir.join("third_octaves.csv"), &octaves, written)?;
    let assessed = Assessed::of(config, &receivers);
    write_text(pdir.join("assessment.json"), &assessed.json()?, written)?;
    let plots = PassPlots {
        pdir: &pdir,
        name: &name,
        config,
        p,
        rec: &rec,
        axles: &axles,
        surface: &att.surface(&receivers),
        vz_levels: &vz_levels,
        class: assessed.class,
        line: assessed.line,
    }
    .draw(written);
    Ok(PassReport {
        name,
        receivers,
        surface_x_m: att.surface_x_m,
        surface_ppv: att.surface_ppv,
        fits: att.fits,
        class: assessed.class,
        user_limit_mm_s: assessed.user_limit_mm_s,
        assessment_note: assessed.note,
        assessments: assessed.receivers,
        plots,
    })
}

/// A pass's `receivers.csv`: its columns and their time step.
struct Receivers {
    path: PathBuf,
    file: io::receivers::Receivers,
    dt_s: f64,
}

impl Receivers {
    fn read(path: PathBuf) -> Result<Self, ResultsError> {
        let file = io::receivers::Receivers::read(&path).map_err(ResultsError::Receivers)?;
        let dt_s = time_step(&path, &file.time_s)?;
        Ok(Receivers { path, file, dt_s })
    }

    /// The time column (s).
    fn time_s(&self) -> &[f64] {
        &self.file.time_s
    }

    /// Receiver `name`'s velocity component `c` (mm/s), if present.
    fn component(&self, name: &str, c: &str) -> Option<&[f64]> {
        self.file.component(name, c)
    }
}
