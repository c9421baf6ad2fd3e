//! `roadvib axle-loads <scenario.toml> [--out DIR]`: every vehicle of every
//! pass over the road alone, without the ground.

use crate::cli::CliError;
use crate::io::axle_loads;
use crate::io::output_dir::OutputDir;
use crate::run::passes::simulate_pass;
use crate::scenario::Scenario;
use std::path::{Path, PathBuf};

/// Writes `DIR/<pass>/axle_loads.csv` for every pass and prints, per axle,
/// the static load, the peak and minimum load, the dominant frequency of the
/// dynamic part and the lift-off time.
pub fn run(scenario: &Path, out: Option<PathBuf>, force: bool) -> Result<(), CliError> {
    let scn = Scenario::load(scenario)?;
    let target =
        out.unwrap_or_else(|| PathBuf::from("out").join(format!("{}-axle-loads", scn.name)));
    let dir = OutputDir::create(&target, force)?;
    for pass in &scn.file.passes {
        let loads = simulate_pass(&scn, pass)?;
        let pdir = dir.subdir(&pass.name)?;
        loads
            .axle_loads()
            .write(&pdir.join(axle_loads::FILE))
            .map_err(|e| CliError::Failed(e.to_string()))?;
        println!(
            "pass {} ({:.2} s simulated)",
            pass.name,
            loads.time_s.last().copied().unwrap_or(0.0)
        );
        println!(
            "  {:<28} {:>11} {:>11} {:>11} {:>9} {:>10} {:>8} {:>7}",
            "axle", "static kN", "peak kN", "min kN", "dom. Hz", "lift-off s", "neg. s", "events"
        );
        for v in &loads.vehicles {
            for (k, a) in v.result.axles.iter().enumerate() {
                let f = a.dominant_freq_hz;
                let lo = &a.lift_off;
                println!(
                    "  {:<28} {:>11.2} {:>11.2} {:>11.2} {:>9.2} {:>10.4} {:>8.4} {:>7}",
                    format!("{}_axle{} ({})", v.name, k + 1, a.name),
                    a.static_n / 1e3,
                    a.peak_n / 1e3,
                    a.min_n / 1e3,
                    f,
                    lo.airborne_s,
                    lo.negative_load_s,
                    lo.events
                );
            }
        }
    }
    let path = dir.finish()?;
    println!("wrote {}", path.display());
    Ok(())
}
