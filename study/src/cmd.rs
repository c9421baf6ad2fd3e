//! `roadvib validate [--out DIR] [--docs FILE] [--fast] [--coarse] [--archive DIR]`: the
//! seed study and its report (see [`crate`]).

use crate::plan::{StudyGrid, StudyPlan};
use crate::{Options, ValidateError, validate};
use roadvib::cli::CliError;
use std::path::PathBuf;

/// Arguments of `roadvib validate`.
#[derive(Debug, clap::Args)]
pub struct ValidateArgs {
    /// Study folder: derived scenarios, the runs' result folders, logs.
    #[arg(long, default_value = "out/validate")]
    pub out: PathBuf,
    /// The report to write; its figures go into a folder of the same stem
    /// beside it (docs/validation/).
    #[arg(long, default_value = "docs/validation.md")]
    pub docs: PathBuf,
    /// Folder of the shipped scenarios the studies derive from.
    #[arg(long, default_value = "scenarios")]
    pub scenarios: PathBuf,
    /// The paper's Table 4 (CSV: distance_m, ppv_z_mm_s_<speed>kmh, ...).
    #[arg(long, default_value = "scenarios/reference/table4_ppv_vz.csv")]
    pub table4: PathBuf,
    /// Run the speed sweep, the reducers, the suspensions and the contact
    /// variants on the layered engine (seconds each); the validation pass,
    /// its two-way run and the grid-convergence run stay on the FD grid.
    #[arg(long)]
    pub fast: bool,
    /// Every study on a coarse grid (h = 1 m, 10 Hz): a smoke test of the
    /// chain in about a minute, not a result.
    #[arg(long)]
    pub coarse: bool,
    /// Rerun every study even when a complete run of it exists.
    #[arg(long)]
    pub rerun: bool,
    /// The archive of finished shipped-grid studies: each study's stamp,
    /// summary.json and axle loads, committed with the document so that a
    /// clean clone regenerates it without rerunning the FD studies. A study
    /// is restored from it when its derived scenario is the same and git
    /// finds no change of the code that makes runs since the commit that ran
    /// it; every finished study is stored in it.
    #[arg(long, default_value = "docs/validation/runs")]
    pub archive: PathBuf,
    /// Neither read nor write the archive.
    #[arg(long)]
    pub no_archive: bool,
    /// Run only these studies (by id; repeatable) and write no report.
    #[arg(long, value_name = "ID")]
    pub only: Vec<String>,
    /// Run up to N studies at once, each its own `roadvib run` (the
    /// longest first). One FD run leaves part of 2 cores idle (its vehicle
    /// windows, its serial stages), which a second run fills.
    #[arg(long, value_name = "N", default_value_t = 1, value_parser = clap::value_parser!(u32).range(1..=64))]
    pub jobs: u32,
}

/// Runs `roadvib validate`.
pub fn run(args: &ValidateArgs) -> Result<(), CliError> {
    let opts = Options {
        out: args.out.clone(),
        docs: args.docs.clone(),
        scenarios: args.scenarios.clone(),
        table4: args.table4.clone(),
        plan: if args.fast {
            StudyPlan::Fast
        } else {
            StudyPlan::Full
        },
        grid: if args.coarse {
            StudyGrid::Coarse
        } else {
            StudyGrid::Shipped
        },
        rerun: args.rerun,
        archive: (!args.no_archive).then(|| args.archive.clone()),
        only: args.only.clone(),
        jobs: args.jobs as usize,
    };
    match validate(&opts) {
        Ok(written) => {
            if let Some(doc) = written.last() {
                println!("wrote {} and {} figures", doc.display(), written.len() - 1);
            }
            Ok(())
        }
        Err(e @ (ValidateError::Plan(_) | ValidateError::UnknownStudy(..))) => {
            Err(CliError::Usage(e.to_string()))
        }
        Err(e) => Err(CliError::Failed(e.to_string())),
    }
}
