//! Sections 1 and 2: the vehicle model alone, its eigenfrequencies and its
//! front axle load over the validation plateau.

use super::super::figures;
use super::super::plan::Role;
use super::doc::Doc;
use super::format::g;
use super::{
    Inputs, PAPER_MODES_HZ, PHYSICS_MD_FRONT_RANGE_KN, PHYSICS_MD_MODES_HZ, ReportError, one,
};
use roadvib::run::passes::simulate_pass;
use std::fmt::Write as _;

/// Section 1.
pub(super) fn eigenfrequencies(doc: &mut Doc, inp: &Inputs<'_>) -> Result<(), ReportError> {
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
pub(super) fn axle_loads_30_58(doc: &mut Doc, inp: &Inputs<'_>) -> Result<(), ReportError> {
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
