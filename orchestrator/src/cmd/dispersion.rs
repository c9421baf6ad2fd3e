//! `roadvib dispersion <scenario.toml> [--under-road] [--json] [--out FILE.png]`:
//! Rayleigh-mode dispersion curves (phase velocity against frequency,
//! 1-80 Hz) of the scenario's ground, computed by the thin-layer method.
//!
//! Beside the road the ground is the `[[soil.layer]]` subgrade; with
//! `--under-road` the `[soil.pavement]` layers over it. The curves are those
//! of the elastic (undamped) ground, the last layer a half-space. Mode m is
//! the (m + 1)-th slowest surface-wave mode at each frequency; a higher mode
//! below its cut-off frequency does not exist there, so each mode has its
//! own `freq_hz` list holding only the frequencies where it was found (no
//! filler values).

use crate::cli::CliError;
use crate::plot;
use crate::scenario::Scenario;
use crate::scenario::input::InputError;
use serde_json::json;
use soil::layered::{ThinLayerOptions, frequency_grid, ground_of, rayleigh_speed};
use std::path::{Path, PathBuf};

/// Lowest frequency of the curves (Hz).
pub const F_MIN_HZ: f64 = 1.0;
/// Highest frequency of the curves (Hz).
pub const F_MAX_HZ: f64 = 80.0;
/// Frequency step (Hz).
pub const F_STEP_HZ: f64 = 0.5;
/// Elastic half-space modelled above the PML, in half-space shear
/// wavelengths ([`ThinLayerOptions::max_depth_factor`]).
pub const MAX_DEPTH_FACTOR: f64 = 2.0;

/// Runs `roadvib dispersion`: writes the PNG (`out`; without it, the table
/// writes `dispersion.png` or `dispersion-under-road.png` in the current
/// folder and the JSON answer writes none)
/// and prints a table, or with `json` one JSON object
/// `{"modes": [{"mode", "freq_hz", "phase_velocity_m_s"}], ...}`.
pub fn run(
    scenario: &Path,
    under_road: bool,
    json_out: bool,
    out: Option<PathBuf>,
) -> Result<(), CliError> {
    let d = Dispersion::of(scenario, under_road)?;
    // A JSON answer on stdout writes a file only where --out says; the
    // table names the PNG it drops in the current folder.
    let png = match out {
        Some(p) => Some(p),
        None if json_out => None,
        None => Some(PathBuf::from(if under_road {
            "dispersion-under-road.png"
        } else {
            "dispersion.png"
        })),
    };
    if let Some(png) = &png {
        d.plot(png)?;
    }
    if json_out {
        d.print_json(png.as_deref());
    } else {
        d.print_table(png.as_deref());
    }
    Ok(())
}

/// The dispersion curves of a scenario's ground and its reference speeds.
struct Dispersion {
    scenario_name: String,
    under_road: bool,
    curves: Vec<soil::layered::DispersionCurve>,
    /// The layers, top first (the pavement's too under the road).
    mats: Vec<soil::Material>,
    /// Rayleigh speed of the top layer and of the half-space (m/s).
    c_r_top: f64,
    c_r_bottom: f64,
}

impl Dispersion {
    fn of(scenario: &Path, under_road: bool) -> Result<Self, CliError> {
        let scn = Scenario::load(scenario)?;
        let Some(spec) = scn.file.soil.as_ref() else {
            return Err(InputError::invalid(
                scenario,
                "no `[soil]` table: `roadvib dispersion` needs the ground layers (`[[soil.layer]]`)",
            )
            .into());
        };
        if under_road && spec.pavement.is_none() {
            return Err(InputError::invalid(
                scenario,
                "key `soil.pavement` is missing: --under-road needs the pavement layers (`[[soil.pavement.layer]]`)",
            )
            .into());
        }
        // Two half-space shear wavelengths of elastic half-space above the PML
        // (default 0.5): at low frequency the fundamental mode reaches deep, and
        // with less it is taken for a PML mode and dropped.
        let options = ThinLayerOptions {
            max_depth_factor: MAX_DEPTH_FACTOR,
            ..ThinLayerOptions::default()
        };
        let ground = ground_of(spec, under_road, 0.0, options)
            .map_err(|e| InputError::invalid(scenario, format!("[soil]: {e}")))?;
        let freqs = frequency_grid(F_MIN_HZ, F_MAX_HZ, F_STEP_HZ);
        let curves = ground
            .dispersion(&freqs)
            .map_err(|e| CliError::Failed(format!("dispersion: {e}")))?;
        // Reference speeds: Rayleigh speed of the top layer, shear and
        // Rayleigh speed of the half-space.
        let mut mats = Vec::new();
        if under_road {
            mats.extend(
                spec.pavement_materials()
                    .map_err(|e| InputError::invalid(scenario, format!("[soil]: {e}")))?,
            );
        }
        mats.extend(
            spec.subgrade()
                .map_err(|e| InputError::invalid(scenario, format!("[soil]: {e}")))?,
        );
        let c_r_top = rayleigh_speed(&mats[0]);
        let c_r_bottom = rayleigh_speed(&mats[mats.len() - 1]);
        Ok(Dispersion {
            scenario_name: scn.name.clone(),
            under_road,
            curves,
            mats,
            c_r_top,
            c_r_bottom,
        })
    }

    fn where_(&self) -> &'static str {
        if self.under_road {
            "under the road (pavement over the subgrade)"
        } else {
            "beside the road (subgrade)"
        }
    }

    fn plot(&self, png: &Path) -> Result<(), CliError> {
        let labels: Vec<String> = self
            .curves
            .iter()
            .map(|c| {
                if c.mode == 0 {
                    "mode 0 (fundamental)".to_string()
                } else {
                    format!("mode {}", c.mode)
                }
            })
            .collect();
        let mode_curves: Vec<plot::ModeCurve<'_>> = self
            .curves
            .iter()
            .zip(&labels)
            .map(|(c, l)| plot::ModeCurve {
                label: l,
                freq_hz: &c.freq_hz,
                phase_velocity_m_s: &c.phase_velocity_m_s,
            })
            .collect();
        let lines = [
            plot::SpeedLine {
                label: "Rayleigh speed of the top layer",
                speed_m_s: self.c_r_top,
            },
            plot::SpeedLine {
                label: "Rayleigh speed of the half-space",
                speed_m_s: self.c_r_bottom,
            },
        ];
        plot::dispersion_curves(
            png,
            &format!(
                "{}: Rayleigh dispersion {}",
                self.scenario_name,
                self.where_()
            ),
            &mode_curves,
            &lines,
        )
        .map_err(|e| CliError::Failed(format!("{}: {e}", png.display())))
    }

    fn print_json(&self, png: Option<&Path>) {
        let modes: Vec<_> = self
            .curves
            .iter()
            .map(|c| {
                json!({"mode": c.mode, "freq_hz": c.freq_hz,
                       "phase_velocity_m_s": c.phase_velocity_m_s})
            })
            .collect();
        let layers: Vec<_> = self
            .mats
            .iter()
            .map(
                |m| json!({"name": m.name, "vs_m_s": m.vs, "vp_m_s": m.vp, "density_kg_m3": m.rho}),
            )
            .collect();
        println!(
            "{}",
            json!({
                "modes": modes,
                "ground": if self.under_road { "under-road" } else { "beside-road" },
                "layers": layers,
                "rayleigh_speed_top_layer_m_s": self.c_r_top,
                "rayleigh_speed_half_space_m_s": self.c_r_bottom,
                "png": png.map(|p| p.display().to_string()),
            })
        );
        if let Some(png) = png {
            eprintln!("wrote {}", png.display());
        }
    }

    fn print_table(&self, png: Option<&Path>) {
        let (c_r_top, c_r_bottom) = (self.c_r_top, self.c_r_bottom);
        println!(
            "{}: Rayleigh-mode dispersion {}",
            self.scenario_name,
            self.where_()
        );
        for m in &self.mats {
            println!(
                "  layer {:<22} vs {:7.1} m/s, vp {:7.1} m/s",
                m.name, m.vs, m.vp
            );
        }
        println!(
            "  Rayleigh speed of the top layer {c_r_top:.1} m/s, of the half-space {c_r_bottom:.1} m/s"
        );
        println!("  freq (Hz)  phase velocity (m/s) of modes 0, 1, ...");
        for f in [
            1.0, 2.0, 3.0, 5.0, 7.0, 10.0, 15.0, 20.0, 30.0, 40.0, 60.0, 80.0,
        ] {
            let cs: Vec<String> = self
                .curves
                .iter()
                .filter_map(|c| {
                    c.freq_hz
                        .iter()
                        .position(|&x| (x - f).abs() < 1e-9)
                        .map(|i| format!("{:7.1}", c.phase_velocity_m_s[i]))
                })
                .collect();
            println!("  {f:9.1}  {}", cs.join(" "));
        }
        if let Some(png) = png {
            println!("wrote {}", png.display());
        }
    }
}
