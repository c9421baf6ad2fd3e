//! Progress of a run, pass by pass: a bar on a terminal (indicatif), plain
//! periodic lines on stderr otherwise (logs, CI).
//!
//! Shown: the pass's simulated time against its duration, soil steps per
//! second, Mcell-updates per second, the time left in the pass, and the
//! run's share: which pass of how many, and the time left in the whole run
//! (the rest of this pass plus the later passes' simulated time at this
//! pass's wall time per simulated second: the passes share one grid and
//! one time step). `ROADVIB_PROGRESS=off` silences it.
//!
//! The bar is drawn on one terminal line, cut to the terminal's width (a
//! wrapped line would be redrawn on the wrong row), and cleared when the
//! pass ends or the display is dropped (an error or Ctrl-C), so the lines
//! printed around it never share a row with it. Lines printed while a bar
//! is shown go through [`log_line`], which prints them above the bar.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::sync::Mutex;
use std::time::{Duration, Instant};

/// Wall time between two plain progress lines, s.
const LINE_EVERY_S: f64 = 10.0;

/// The bar being shown, if any: [`log_line`] prints above it.
static ACTIVE: Mutex<Option<ProgressBar>> = Mutex::new(None);

/// Prints `line` on stderr, above the progress bar when one is shown (so
/// that the bar and the line never share a row).
pub fn log_line(line: &str) {
    let active = ACTIVE.lock().unwrap_or_else(|e| e.into_inner());
    match active.as_ref() {
        Some(b) => b.suspend(|| eprintln!("{line}")),
        None => eprintln!("{line}"),
    }
}

/// Where a pass stands in its run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunShare {
    /// 1-based number of this pass.
    pub number: usize,
    /// Passes in the run.
    pub passes: usize,
    /// Simulated time of this pass, s.
    pub duration_s: f64,
    /// Simulated time of the passes after this one, s.
    pub later_duration_s: f64,
}

impl RunShare {
    /// The share of pass `index` (0-based) of a run whose passes last
    /// `durations_s` (simulated s each).
    pub fn of(index: usize, durations_s: &[f64]) -> RunShare {
        RunShare {
            number: index + 1,
            passes: durations_s.len().max(index + 1),
            duration_s: durations_s.get(index).copied().unwrap_or(0.0),
            later_duration_s: durations_s.iter().skip(index + 1).sum(),
        }
    }
}

/// Time left (s) in the pass and in the run after `wall_s` of wall time for
/// `sim_s` of the pass's `duration_s` (simulated s), with `later_sim_s` of
/// simulated time in the later passes; `None` before any progress.
pub fn time_left_s(
    wall_s: f64,
    sim_s: f64,
    duration_s: f64,
    later_sim_s: f64,
) -> Option<(f64, f64)> {
    if !(sim_s > 0.0 && wall_s >= 0.0) {
        return None;
    }
    let per_sim_s = wall_s / sim_s;
    let pass = per_sim_s * (duration_s - sim_s).max(0.0);
    Some((pass, pass + per_sim_s * later_sim_s.max(0.0)))
}

/// Progress display of one pass.
pub struct Progress {
    name: String,
    duration_s: f64,
    dt_s: f64,
    cells: f64,
    share: RunShare,
    started: Instant,
    last_line: Instant,
    bar: Option<ProgressBar>,
    enabled: bool,
    sim_s: f64,
}

impl Progress {
    /// Progress of pass `name` alone, `duration_s` of simulated time, on a
    /// soil model of `cells` cells stepped by `dt_s` (0 cells: no Mcell/s).
    pub fn new(name: &str, duration_s: f64, dt_s: f64, cells: usize) -> Progress {
        Progress::in_run(name, dt_s, cells, RunShare::of(0, &[duration_s]))
    }

    /// Progress of pass `name` as [`Self::new`], with its place in the run
    /// (which gives its simulated time, `share.duration_s`).
    pub fn in_run(name: &str, dt_s: f64, cells: usize, share: RunShare) -> Progress {
        let duration_s = share.duration_s;
        let enabled = std::env::var("ROADVIB_PROGRESS").map_or(true, |v| v != "off");
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(
                Some((duration_s * 1e3).round().max(1.0) as u64),
                ProgressDrawTarget::stderr_with_hz(4),
            );
            b.set_style(
                ProgressStyle::with_template("{prefix} [{bar:20.cyan/blue}] {wide_msg}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_prefix(name.to_string());
            b
        });
        if let Some(b) = &bar {
            *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = Some(b.clone());
        }
        Progress {
            name: name.to_string(),
            duration_s,
            dt_s,
            cells: cells as f64,
            share,
            started: Instant::now(),
            last_line: Instant::now(),
            bar,
            enabled,
            sim_s: 0.0,
        }
    }

    /// The pass has reached `sim_s` of simulated time.
    pub fn update(&mut self, sim_s: f64) {
        if !self.enabled {
            return;
        }
        self.sim_s = sim_s;
        match &self.bar {
            Some(b) => {
                b.set_position((sim_s * 1e3).round().max(0.0) as u64);
                // The times left first: a narrow terminal cuts the end.
                b.set_message(format!("{}; {}", self.times_left(), self.rates()));
            }
            None => {
                if self.last_line.elapsed().as_secs_f64() >= LINE_EVERY_S {
                    self.last_line = Instant::now();
                    eprintln!("{}", self.line());
                }
            }
        }
    }

    /// Whether the next [`Self::update`] would show anything: lets a caller
    /// that has to ask another process for the time skip asking.
    pub fn wants_update(&self, every: Duration) -> bool {
        self.enabled
            && (self.bar.is_some() || self.last_line.elapsed() + every >= secs(LINE_EVERY_S))
    }

    /// The pass is over.
    pub fn finish(&mut self) {
        self.clear();
        if self.enabled {
            eprintln!(
                "{} (done in {:.1} s)",
                self.line(),
                self.started.elapsed().as_secs_f64()
            );
        }
    }

    /// Removes the bar from the terminal (and from [`log_line`]'s sight).
    fn clear(&mut self) {
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
            // One pass shows a bar at a time.
            *ACTIVE.lock().unwrap_or_else(|e| e.into_inner()) = None;
        }
    }

    fn rates(&self) -> String {
        let wall = self.started.elapsed().as_secs_f64().max(1e-9);
        let steps_per_s = self.sim_s / self.dt_s / wall;
        format!(
            "t = {:.3}/{:.3} s, {:.0} steps/s, {:.1} Mcell/s",
            self.sim_s,
            self.duration_s,
            steps_per_s,
            steps_per_s * self.cells / 1e6
        )
    }

    /// "ETA 12 s; run: pass 1 of 2, ETA 40 s".
    fn times_left(&self) -> String {
        let left = time_left_s(
            self.started.elapsed().as_secs_f64(),
            self.sim_s,
            self.duration_s,
            self.share.later_duration_s,
        );
        let (pass, run) = match left {
            Some((p, r)) => (format!("{p:.0} s"), format!("{r:.0} s")),
            None => ("?".into(), "?".into()),
        };
        format!(
            "ETA {pass}; run: pass {} of {}, ETA {run}",
            self.share.number, self.share.passes
        )
    }

    fn line(&self) -> String {
        let frac = (self.sim_s / self.duration_s).clamp(0.0, 1.0);
        format!(
            "pass {}: {:5.1}% {}, {}",
            self.name,
            100.0 * frac,
            self.rates(),
            self.times_left()
        )
    }
}

impl Drop for Progress {
    /// A pass that stops early (an error, Ctrl-C) leaves no bar behind for
    /// the error message to be written into.
    fn drop(&mut self) {
        self.clear();
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The run's share and time left, worked by hand: 2 s of wall time for
    /// the first 0.5 s of a 2 s pass is 4 s per simulated s, so 1.5 s of
    /// the pass left take 6 s and the later passes' 1 + 3 s take 16 s more.
    #[test]
    fn run_eta_adds_the_later_passes() {
        let durations = [2.0, 1.0, 3.0];
        let share = RunShare::of(0, &durations);
        assert_eq!(
            share,
            RunShare {
                number: 1,
                passes: 3,
                duration_s: 2.0,
                later_duration_s: 4.0
            }
        );
        let (pass, run) = time_left_s(2.0, 0.5, 2.0, share.later_duration_s).unwrap();
        assert!((pass - 6.0).abs() < 1e-12, "{pass}");
        assert!((run - 22.0).abs() < 1e-12, "{run}");
        let last = RunShare::of(2, &durations);
        assert_eq!(
            (last.number, last.passes, last.later_duration_s),
            (3, 3, 0.0)
        );
        assert_eq!(time_left_s(1.0, 0.0, 2.0, 0.0), None);
        assert_eq!(time_left_s(1.0, f64::NAN, 2.0, 0.0), None);
        // A finished pass has nothing left of itself.
        assert_eq!(time_left_s(3.0, 2.0, 2.0, 0.0), Some((0.0, 0.0)));
    }

    /// Plain lines name the pass, its place in the run and both times left.
    #[test]
    fn the_plain_line_shows_the_run() {
        let mut p = Progress::in_run("a", 1e-3, 1000, RunShare::of(1, &[1.0, 2.0, 4.0]));
        p.sim_s = 1.0;
        let line = p.line();
        assert!(
            line.starts_with("pass a:  50.0% t = 1.000/2.000 s"),
            "{line}"
        );
        assert!(line.contains("; run: pass 2 of 3, ETA "), "{line}");
    }
}
