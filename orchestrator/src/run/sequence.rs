//! The passes of a run in order, whichever backend computes them: a pass
//! kept by `--resume` is summarised from its files; any other gets its
//! folder, is computed by the backend from rest or from where the last
//! pass left the ground, is marked finished for `--resume` if it ran to
//! its end, and is summarised.

use crate::results::summary::PassSummary;
use crate::run::RunError;
use crate::run::peaks::ReceiverPeaks;
use crate::run::progress::{Progress, RunShare};
use crate::run::soil_pass::PassStart;
use crate::run::summary::{PassOutcome, pass_summary};
use crate::scenario::{PassSpec, Scenario};
use std::path::Path;
use std::time::Instant;

/// One pass as a backend is asked to compute it.
#[derive(Debug)]
pub struct PassContext<'a> {
    /// Index of the pass in the scenario (0-based).
    pub index: usize,
    /// The pass.
    pub pass: &'a PassSpec,
    /// Its result folder `<run>/<pass>/`, made before the pass starts.
    pub dir: &'a Path,
    /// How it finds the ground: at rest (reset first), or as the previous
    /// pass left it.
    pub start: PassStart,
    /// Where it stands in the run, its simulated duration included (for the
    /// progress display).
    pub share: RunShare,
}

impl PassContext<'_> {
    /// The progress display of the pass, for a ground of time step `dt_s`
    /// and `cells` cells.
    pub fn progress(&self, dt_s: f64, cells: usize) -> Progress {
        Progress::in_run(&self.pass.name, dt_s, cells, self.share.clone())
    }
}

/// What computes the passes: this process, or the soil server and the
/// vehicle processes of a co-simulation.
pub trait Backend {
    /// `in-process` or `co-simulation`, as `summary.json` says.
    fn mode(&self) -> &'static str;

    /// Computes one pass and writes its files into `ctx.dir`. An error
    /// stops the run; a failed pass that lets the run go on is a
    /// [`PassOutcome::Failed`].
    fn run_pass(&mut self, ctx: &PassContext) -> Result<PassOutcome, RunError>;

    /// Adds what the backend knows of a pass (kept ones too) to its
    /// summary; `dir` is the pass folder.
    fn annotate(&self, summary: &mut PassSummary, dir: &Path) {
        let _ = (summary, dir);
    }
}

/// Runs every pass of `scn` into `out` on `backend`, except the first
/// `kept.len()` passes, kept from an interrupted run (their wall times in
/// s); `inputs` is the inputs hash the completion markers record.
pub fn run_passes(
    scn: &Scenario,
    out: &Path,
    kept: &[f64],
    inputs: &str,
    backend: &mut dyn Backend,
) -> Result<Vec<PassSummary>, RunError> {
    let durations: Vec<f64> = scn
        .file
        .passes
        .iter()
        .map(|pass| crate::run::passes::duration_of(scn, pass))
        .collect();
    let mut summaries = Vec::new();
    for (p, pass) in scn.file.passes.iter().enumerate() {
        let dir = out.join(&pass.name);
        let (result, wall_s) = match kept.get(p) {
            Some(&wall_s) => {
                let peaks = ReceiverPeaks::read_csv(&dir.join(crate::io::receivers::FILE))?;
                (PassOutcome::Done(peaks), wall_s)
            }
            None => {
                let t0 = Instant::now();
                std::fs::create_dir_all(&dir).map_err(|source| RunError::PassDir {
                    path: dir.clone(),
                    source,
                })?;
                let ctx = PassContext {
                    index: p,
                    pass,
                    dir: &dir,
                    start: PassStart::of(scn, p),
                    share: RunShare::of(p, &durations),
                };
                let result = backend.run_pass(&ctx)?;
                let wall_s = t0.elapsed().as_secs_f64();
                match &result {
                    // Last: the marker that lets `--resume` keep this pass.
                    PassOutcome::Done(_) => {
                        crate::run::resume::write_marker(&dir, p, &pass.name, inputs, wall_s)?
                    }
                    PassOutcome::Failed(e) => {
                        crate::run::progress::log_line(&format!("pass {}: FAILED: {e}", pass.name))
                    }
                }
                (result, wall_s)
            }
        };
        let mut summary = pass_summary(scn, pass, &result, wall_s);
        backend.annotate(&mut summary, &dir);
        summaries.push(summary);
    }
    Ok(summaries)
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::results::summary::PassStatus;

    /// Records what it is asked; fails the passes named in `fail`, writing
    /// a `receivers.csv` of one sample for the others.
    struct Fake {
        fail: Vec<&'static str>,
        calls: Vec<(usize, PassStart, usize)>,
    }

    impl Fake {
        fn failing(fail: Vec<&'static str>) -> Fake {
            Fake {
                fail,
                calls: Vec::new(),
            }
        }
    }

    impl Backend for Fake {
        fn mode(&self) -> &'static str {
            "fake"
        }
        fn run_pass(&mut self, ctx: &PassContext) -> Result<PassOutcome, RunError> {
            assert!(ctx.dir.is_dir());
            self.calls.push((ctx.index, ctx.start, ctx.share.number));
            if self.fail.contains(&ctx.pass.name.as_str()) {
                return Ok(PassOutcome::Failed("broken".into()));
            }
            std::fs::write(
                ctx.dir.join(crate::io::receivers::FILE),
                "time_s,x4_vx_mm_s,x4_vy_mm_s,x4_vz_mm_s\n0.0,1.0,-2.0,3.0\n",
            )
            .unwrap();
            Ok(PassOutcome::Done(ReceiverPeaks::read_csv(
                &ctx.dir.join(crate::io::receivers::FILE),
            )?))
        }
        fn annotate(&self, summary: &mut PassSummary, _dir: &Path) {
            summary.soil_pid = Some(7);
        }
    }

    fn scenario() -> Scenario {
        let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("../scenarios/quick.toml");
        let mut scn = Scenario::load(&path).unwrap();
        let mut third = scn.file.passes[1].clone();
        third.name = "car-again".into();
        third.continue_previous = true;
        scn.file.passes.push(third);
        // The first pass asks to continue too: there is nothing before it.
        scn.file.passes[0].continue_previous = true;
        scn
    }

    fn out(tag: &str) -> std::path::PathBuf {
        let d = std::env::temp_dir().join(format!("roadvib-seq-{tag}-{}", std::process::id()));
        let _ = std::fs::remove_dir_all(&d);
        std::fs::create_dir_all(&d).unwrap();
        d
    }

    #[test]
    fn passes_run_in_order_and_only_a_later_pass_continues_the_ground() {
        let scn = scenario();
        let out = out("order");
        let mut fake = Fake::failing(vec!["car-30kmh"]);
        let s = run_passes(&scn, &out, &[], "abc", &mut fake).unwrap();
        use PassStart::*;
        assert_eq!(
            fake.calls,
            [(0, AtRest, 1), (1, AtRest, 2), (2, Continue, 3)]
        );
        let status: Vec<_> = s.iter().map(|p| p.status).collect();
        assert_eq!(status, [PassStatus::Ok, PassStatus::Failed, PassStatus::Ok]);
        assert!(s.iter().all(|p| p.soil_pid == Some(7)));
        assert_eq!(s[1].error.as_deref(), Some("broken"));
        assert!(s[1].receivers.is_empty());
        // A finished pass is marked for --resume, a failed one is not.
        assert!(
            out.join("truck-30kmh")
                .join(crate::run::resume::MARKER)
                .is_file()
        );
        assert!(
            !out.join("car-30kmh")
                .join(crate::run::resume::MARKER)
                .exists()
        );
        let x4 = &s[0].receivers[0];
        assert_eq!(
            (x4.ppv_mm_s.x, x4.ppv_mm_s.y, x4.ppv_mm_s.z),
            (Some(1.0), Some(2.0), Some(3.0))
        );
        std::fs::remove_dir_all(&out).unwrap();
    }

    #[test]
    fn kept_passes_are_summarised_from_their_files_with_their_wall_times() {
        let scn = scenario();
        let out = out("kept");
        let mut fake = Fake::failing(Vec::new());
        run_passes(&scn, &out, &[], "abc", &mut fake).unwrap();
        fake.calls.clear();
        let s = run_passes(&scn, &out, &[12.5, 3.0], "abc", &mut fake).unwrap();
        assert_eq!(fake.calls, [(2, PassStart::Continue, 3)]);
        assert_eq!((s[0].wall_s, s[1].wall_s), (12.5, 3.0));
        assert_eq!(s[1].receivers[0].ppv_mm_s.z, Some(3.0));
        assert!(
            s.iter()
                .all(|p| p.status == PassStatus::Ok && p.soil_pid == Some(7))
        );
        std::fs::remove_dir_all(&out).unwrap();
    }
}
