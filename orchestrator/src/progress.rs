//! Progress of a pass: a bar on a terminal (indicatif), plain periodic
//! lines on stderr otherwise (logs, CI).
//!
//! Shown: simulated time against the pass duration, soil steps per second,
//! Mcell-updates per second and the estimated time left. `ROADVIB_PROGRESS=off`
//! silences it.

use indicatif::{ProgressBar, ProgressDrawTarget, ProgressStyle};
use std::io::IsTerminal;
use std::time::{Duration, Instant};

/// Wall time between two plain progress lines, s.
const LINE_EVERY_S: f64 = 10.0;

/// Progress display of one pass.
pub struct Progress {
    name: String,
    duration_s: f64,
    dt_s: f64,
    cells: f64,
    started: Instant,
    last_line: Instant,
    bar: Option<ProgressBar>,
    enabled: bool,
    sim_s: f64,
}

impl Progress {
    /// Progress of pass `name`, `duration_s` of simulated time, on a soil
    /// model of `cells` cells stepped by `dt_s` (0 cells: no Mcell/s).
    pub fn new(name: &str, duration_s: f64, dt_s: f64, cells: usize) -> Progress {
        let enabled = std::env::var("ROADVIB_PROGRESS").map_or(true, |v| v != "off");
        let bar = (enabled && std::io::stderr().is_terminal()).then(|| {
            let b = ProgressBar::with_draw_target(
                Some((duration_s * 1e3).round().max(1.0) as u64),
                ProgressDrawTarget::stderr_with_hz(4),
            );
            b.set_style(
                ProgressStyle::with_template("{prefix:>12} [{bar:30.cyan/blue}] {msg} ETA {eta}")
                    .unwrap_or_else(|_| ProgressStyle::default_bar())
                    .progress_chars("=> "),
            );
            b.set_prefix(name.to_string());
            b
        });
        Progress {
            name: name.to_string(),
            duration_s,
            dt_s,
            cells: cells as f64,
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
                b.set_message(self.rates());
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
        if let Some(b) = self.bar.take() {
            b.finish_and_clear();
        }
        if self.enabled {
            eprintln!(
                "{} (done in {:.1} s)",
                self.line(),
                self.started.elapsed().as_secs_f64()
            );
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

    fn line(&self) -> String {
        let wall = self.started.elapsed().as_secs_f64();
        let frac = (self.sim_s / self.duration_s).clamp(0.0, 1.0);
        let eta = if frac > 0.0 {
            format!("{:.0} s", wall * (1.0 - frac) / frac)
        } else {
            "?".into()
        };
        format!(
            "pass {}: {:5.1}% {}, ETA {eta}",
            self.name,
            100.0 * frac,
            self.rates()
        )
    }
}

fn secs(s: f64) -> Duration {
    Duration::from_secs_f64(s)
}
