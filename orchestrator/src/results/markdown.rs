//! `DIR/report.md`.
//!
//! Numbers carry the digits the data supports (full precision stays in
//! the CSV and JSON files): speeds, offsets, positions and h as the
//! scenario gave them, PPV and other velocities to 3 significant figures,
//! frequencies to 0.1 Hz, times to 0.1 s.

use super::config::{PlanRecord, ScenarioRecord};
use super::pass::{COMPONENTS, CompFit, PassReport};
use super::summary::{IncompleteRun, PassStatus, RunSummary, Summary};
use super::{ResultsError, write_text};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// `v` to 3 significant figures (`0.0123`, `1.23`, `123`, `12300`); a dash
/// when not finite.
pub(crate) fn sig3(v: f64) -> String {
    if !v.is_finite() {
        return "–".into();
    }
    if v == 0.0 {
        return "0".into();
    }
    let mag = v.abs().log10().floor() as i32;
    let decimals = 2 - mag;
    if decimals >= 0 {
        // Rounding can carry into the next decade (9.996 -> 10.00): redo.
        let t = format!("{v:.*}", decimals as usize);
        let back: f64 = t.parse().unwrap_or(v);
        if back.abs() >= 10f64.powi(mag + 1) && decimals > 0 {
            return format!("{v:.*}", decimals as usize - 1);
        }
        t
    } else {
        let scale = 10f64.powi(-decimals);
        format!("{:.0}", (v / scale).round() * scale)
    }
}

/// `v` to one decimal (frequencies in Hz, times in s); a dash when not
/// finite.
pub(crate) fn one_decimal(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.1}")
    } else {
        "–".into()
    }
}

/// `v` as the number it is (the shortest text that reads back the same:
/// `30`, `0.95`), for values the user gave; a dash when not finite.
fn given(v: f64) -> String {
    if v.is_finite() {
        format!("{v}")
    } else {
        "–".into()
    }
}

/// `v` in scientific notation to 3 significant figures (time steps).
fn sci3(v: f64) -> String {
    if v.is_finite() {
        format!("{v:.2e}")
    } else {
        "–".into()
    }
}

/// Writes `DIR/report.md` from the summary, its recorded scenario
/// `config` and the pass results.
pub(crate) fn write(
    dir: &Path,
    summary: &Summary,
    config: &ScenarioRecord,
    passes: &[PassReport],
    ppv_plot_note: Option<&str>,
    written: &mut Vec<PathBuf>,
) -> Result<(), ResultsError> {
    let mut s = match summary {
        Summary::Complete(run) => {
            let plan = PlanRecord::of(run).map_err(|e| ResultsError::record(dir, e))?;
            run_sections(run, config, &plan)
        }
        Summary::Incomplete(stop) => stopped_sections(stop),
    };
    ppv_section(&mut s, ppv_plot_note);
    for p in passes {
        pass_section(&mut s, p);
    }
    write_text(dir.join("report.md"), &s, written)
}

/// The head of the report of a run that stopped: its name and why.
fn stopped_sections(stop: &IncompleteRun) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# roadvib report: {}\n", stop.scenario);
    let _ = writeln!(
        s,
        "**Run INCOMPLETE: results are partial** (0 failed pass(es)).\n"
    );
    let _ = writeln!(s, "## Scenario\n");
    let _ = writeln!(s, "- name: {}", stop.scenario);
    let _ = writeln!(s, "- stopped: {}", stop.error);
    s
}

/// The head of the report of a finished run: status, scenario, vehicles,
/// solver and wall times.
fn run_sections(summary: &RunSummary, config: &ScenarioRecord, plan: &PlanRecord) -> String {
    let mut s = run_status(summary);
    scenario_section(&mut s, summary, config);
    solver_section(&mut s, summary, plan);
    s
}

/// The title and whether the run is complete, with each failed pass.
fn run_status(summary: &RunSummary) -> String {
    let mut s = String::new();
    let _ = writeln!(s, "# roadvib report: {}\n", summary.scenario);
    let complete = summary.complete;
    let failed = summary.failed_passes;
    let _ = writeln!(
        s,
        "**Run {}** ({} failed pass(es)).\n",
        if complete {
            "complete"
        } else {
            "INCOMPLETE: results are partial"
        },
        failed
    );
    for p in &summary.passes {
        if p.status != PassStatus::Ok {
            let _ = writeln!(
                s,
                "- pass {} {}: {} (no results)",
                p.name,
                p.status.as_str(),
                p.error.as_deref().unwrap_or("")
            );
        }
    }
    if failed > 0 {
        s.push('\n');
    }
    s
}

/// The scenario: its identity and each pass's vehicles.
fn scenario_section(s: &mut String, summary: &RunSummary, config: &ScenarioRecord) {
    let _ = writeln!(s, "## Scenario\n");
    let _ = writeln!(s, "- name: {}", summary.scenario);
    if let Some(d) = config.description.as_deref().filter(|d| !d.is_empty()) {
        let _ = writeln!(s, "- description: {d}");
    }
    let _ = writeln!(s, "- scenario file: `{}`", summary.scenario_file);
    let _ = writeln!(s, "- scenario SHA-256: `{}`", summary.scenario_sha256);
    let _ = writeln!(
        s,
        "- roadvib {} (commit {}), mode {}",
        summary.roadvib_version, summary.git_commit, summary.mode
    );
    let _ = writeln!(
        s,
        "\n| pass | status | coupling | vehicle | model | speed (km/h) | lane offset (m) | undamped eigenfrequencies (Hz) | static axle loads (kN) | wall (s) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|");
    for p in &summary.passes {
        for v in &p.vehicles {
            let list = |values: &Option<Vec<f64>>, scale: f64| {
                values
                    .iter()
                    .flatten()
                    .map(|x| format!("{:.1}", x * scale))
                    .collect::<Vec<_>>()
                    .join(", ")
            };
            let _ = writeln!(
                s,
                "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
                p.name,
                p.status.as_str(),
                p.coupling.as_str(),
                v.name,
                v.model,
                given(v.speed_kmh),
                given(v.lane_offset_m),
                list(&v.undamped_hz, 1.0),
                list(&v.static_axle_loads_n, 1e-3),
                one_decimal(p.wall_s),
            );
        }
    }
}

/// The solver: engine, grid, time step, layers and wall times.
fn solver_section(s: &mut String, summary: &RunSummary, plan: &PlanRecord) {
    let solver = &summary.solver;
    // Counts print as the numbers they are, NaN where the engine has none.
    let count = |c: Option<usize>| c.map_or(f64::NAN, |c| c as f64);
    let num = |v: Option<f64>| v.unwrap_or(f64::NAN);
    let _ = writeln!(s, "\n## Solver\n");
    let _ = writeln!(s, "- engine: {}", solver.engine);
    let _ = writeln!(
        s,
        "- grid spacing h = {} m, time step dt = {} s",
        given(solver.h_m),
        sci3(solver.dt_s.unwrap_or(f64::NAN))
    );
    let _ = writeln!(
        s,
        "- cells: {} (nx × ny × nz = {} × {} × {}), order {}",
        count(solver.cells),
        count(plan.nx),
        count(plan.ny),
        count(plan.nz),
        count(plan.order.map(|o| o as usize))
    );
    let _ = writeln!(
        s,
        "- coupling window {} s, {} soil substeps per window, {} thread(s), soil load {}",
        given(solver.window_s),
        count(solver.substeps_per_window),
        solver.threads,
        solver.soil_load.as_str()
    );
    let _ = writeln!(
        s,
        "- Courant number {} (limit {}), dt limited by {}",
        sig3(num(plan.courant)),
        sig3(num(plan.cfl_limit)),
        plan.dt_limiting_layer.as_deref().unwrap_or("")
    );
    let _ = writeln!(
        s,
        "- points per wavelength: minimum {} in {} (required {})",
        one_decimal(num(plan.min_points_per_wavelength)),
        plan.ppw_limiting_layer.as_deref().unwrap_or(""),
        given(num(plan.required_points_per_wavelength))
    );
    let layers = &plan.layers;
    if !layers.is_empty() {
        let _ = writeln!(
            s,
            "\n| layer | vp (m/s) | vs (m/s) | density (kg/m³) | points per wavelength |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|");
        for l in layers {
            let _ = writeln!(
                s,
                "| {} | {:.1} | {:.1} | {:.0} | {:.1} |",
                l.name,
                num(l.vp_m_s),
                num(l.vs_m_s),
                num(l.density_kg_m3),
                num(l.points_per_wavelength)
            );
        }
    }
    let _ = writeln!(
        s,
        "\n- wall time: {} s in total",
        one_decimal(summary.wall_s.total)
    );
    for p in summary.ok_passes() {
        let _ = writeln!(s, "  - {}: {} s", p.name, one_decimal(p.wall_s));
    }
}

/// The PPV-against-distance plot of the run, or why it is not drawn.
fn ppv_section(s: &mut String, ppv_plot_note: Option<&str>) {
    let _ = writeln!(s, "\n## PPV against distance\n");
    match ppv_plot_note {
        None => {
            let _ = writeln!(s, "![PPV vz against distance](ppv_vs_distance.png)");
        }
        Some(why) => {
            let _ = writeln!(s, "(plot not drawn: {why})");
        }
    }
}

/// The section of one pass: PPVs, assessment, attenuation, plots.
fn pass_section(s: &mut String, p: &PassReport) {
    let _ = writeln!(s, "\n## Pass {}\n", p.name);
    let _ = writeln!(
        s,
        "Files: [ppv.csv]({0}/ppv.csv), [attenuation.json]({0}/attenuation.json), [spectra.csv]({0}/spectra.csv), [third_octaves.csv]({0}/third_octaves.csv), [assessment.json]({0}/assessment.json).\n",
        p.name
    );
    let _ = writeln!(s, "### Peak particle velocities\n");
    let _ = writeln!(
        s,
        "| receiver | x (m) | y (m) | depth (m) | PPV x (mm/s) | PPV y (mm/s) | PPV z (mm/s) | PPV vector (mm/s) | t peak z (s) | f dom x (Hz) | f dom y (Hz) | f dom z (Hz) |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|---|---|---|---|---|");
    for r in &p.receivers {
        let _ = writeln!(
            s,
            "| {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} | {} |",
            r.name,
            given(r.x_m),
            given(r.y_m),
            given(r.depth_m),
            sig3(r.ppv_mm_s[0]),
            sig3(r.ppv_mm_s[1]),
            sig3(r.ppv_mm_s[2]),
            sig3(r.vector_mm_s),
            one_decimal(r.t_peak_s[2]),
            one_decimal(r.f_dom_hz[0]),
            one_decimal(r.f_dom_hz[1]),
            one_decimal(r.f_dom_hz[2]),
        );
    }
    let _ = writeln!(s, "\n### Assessment (DIN 4150-3)\n");
    let class = match p.class {
        Some(c) => format!("{c:?}"),
        None => "none".into(),
    };
    let _ = writeln!(
        s,
        "Building class: {class}; user limit: {}. Per receiver the component with the largest PPV at its dominant frequency.\n",
        p.user_limit_mm_s
            .map_or("none".into(), |l| format!("{l} mm/s"))
    );
    if let Some(n) = &p.assessment_note {
        let _ = writeln!(s, "Not assessed: {n}.");
    } else {
        let _ = writeln!(
            s,
            "| receiver | component | PPV (mm/s) | f (Hz) | limit (mm/s) | margin (mm/s) | ratio | result |"
        );
        let _ = writeln!(s, "|---|---|---|---|---|---|---|---|");
        for a in &p.assessments {
            match &a.result {
                Ok(x) => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | {} | {} | {}{} | {} | {} | {} |",
                        a.receiver,
                        a.component,
                        sig3(x.ppv_mm_s),
                        one_decimal(x.f_hz),
                        sig3(x.limit_mm_s),
                        if x.user_limit { " (user)" } else { "" },
                        sig3(x.margin_mm_s),
                        sig3(x.ratio),
                        if x.pass { "pass" } else { "**FAIL**" }
                    );
                }
                Err(why) => {
                    let _ = writeln!(
                        s,
                        "| {} | {} | | | | | | not assessed: {why} |",
                        a.receiver, a.component
                    );
                }
            }
        }
    }
    let _ = writeln!(s, "\n### Attenuation (surface receivers, X = x_m)\n");
    let _ = writeln!(
        s,
        "| component | exponential a (1/m) | b | r² | power A | n | r² |"
    );
    let _ = writeln!(s, "|---|---|---|---|---|---|---|");
    for (k, c) in COMPONENTS.iter().enumerate() {
        match &p.fits[k] {
            CompFit::Skipped(why) => {
                let _ = writeln!(s, "| {c} | skipped: {why} | | | | | |");
            }
            CompFit::Fitted { exp, pow } => {
                let e = match exp {
                    Ok(e) => format!("{} | {} | {}", sig3(e.a), sig3(e.b), sig3(e.r2)),
                    Err(w) => format!("failed: {w} | | "),
                };
                let q = match pow {
                    Ok(q) => format!("{} | {} | {}", sig3(q.a_coef), sig3(q.n), sig3(q.r2)),
                    Err(w) => format!("failed: {w} | | "),
                };
                let _ = writeln!(s, "| {c} | {e} | {q} |");
            }
        }
    }
    let _ = writeln!(s, "\n### Plots\n");
    for (file, r) in &p.plots {
        match r {
            Ok(()) => {
                let _ = writeln!(s, "![{file}]({}/{file})\n", p.name);
            }
            Err(why) => {
                let _ = writeln!(s, "- {file}: not drawn ({why})\n");
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn three_significant_figures() {
        let cases = [
            (0.0123456, "0.0123"),
            (1.23456, "1.23"),
            (12.3456, "12.3"),
            (123.456, "123"),
            (12345.6, "12300"),
            (-0.98765, "-0.988"),
            (9.996, "10.0"),
            (0.0, "0"),
            (f64::NAN, "–"),
        ];
        for (v, want) in cases {
            assert_eq!(sig3(v), want, "{v}");
        }
    }

    #[test]
    fn one_decimal_and_given() {
        assert_eq!(one_decimal(17.0341), "17.0");
        assert_eq!(one_decimal(12.8652), "12.9");
        assert_eq!(given(30.0), "30");
        assert_eq!(given(0.95), "0.95");
        assert_eq!(given(0.0), "0");
    }
}
