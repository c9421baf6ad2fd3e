//! Sections 8 to 11: the validation pass against variants of the model,
//! two-way coupling, the other engine, a finer grid and the uniform grid.

use super::super::data::{Pass, StudyResult};
use super::super::plan::{Engine, HUMP_PASS, Role};
use super::doc::Doc;
use super::format::g;
use super::{DEFAULT_GRID_VX_REL, DEFAULT_GRID_VZ_REL, GRID_REL, ReportError, first_pass, one};
use roadvib::results::config::PlanRecord;
use std::fmt::Write as _;

/// The PPV table of pass `b` (labelled `lb`) against pass `a` (`la`) at
/// `a`'s receivers; returns (receiver, vz of `a`, vz of `b`) in mm/s.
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
pub(super) fn two_way(
    doc: &mut Doc,
    one_way: &StudyResult,
    two: &StudyResult,
) -> Result<(), ReportError> {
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
pub(super) fn engines(
    doc: &mut Doc,
    fd: &StudyResult,
    lay: &StudyResult,
) -> Result<(), ReportError> {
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
             within 10% in both (`soil/src/tests/against_layered.rs`: its CI tests; the figures in \
             `soil/PERFORMANCE.md`); the FD grid holds the thin asphalt by Backus' layered average of \
             the cells it cuts (`soil/src/medium.rs`). So the difference here is the ground \
             model, and the FD engine's horizontal PPV is the strip's."
        );
    }
    Ok(())
}

/// Section 10.
pub(super) fn grid_convergence(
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
pub(super) fn default_grid(doc: &mut Doc, st: &[StudyResult]) -> Result<(), ReportError> {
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
    let reducers = one(st, Role::Reducers)?;
    // the short hump's check where the reducers ran on FD (the full plan)
    if reducers.study.engine == Engine::Fd {
        match one(st, Role::HumpUniformGrid) {
            Ok(reference) => {
                let hump = reducers
                    .pass(HUMP_PASS)
                    .ok_or_else(|| ReportError::NoPassIn(reducers.study.id.clone()))?;
                cases.push(("short hump", reducers, hump, reference));
            }
            Err(_) => doc.check(
                default_grid_check("short hump"),
                false,
                "no study of the short hump on the uniform grid",
            ),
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
        // the check means something only if the two ran on different grids
        let grids = (
            has_blocks_or_own_steps(study)?,
            has_blocks_or_own_steps(reference)?,
        );
        let ok = missing.is_empty()
            && finite
            && !uniform.receivers.is_empty()
            && grids == (true, false)
            && vz < DEFAULT_GRID_VZ_REL
            && vx < DEFAULT_GRID_VX_REL;
        let detail = if !missing.is_empty() {
            format!("receivers missing: {}", missing.join(", "))
        } else if !finite || uniform.receivers.is_empty() {
            "a PPV of the uniform grid is zero or missing".to_string()
        } else if grids != (true, false) {
            format!(
                "the runs' grids are not the default's blocks and the uniform reference (blocks or \
                 own steps: {} and {})",
                grids.0, grids.1
            )
        } else {
            format!(
                "largest difference vz {:.2}%, vx {:.2}%",
                100.0 * vz,
                100.0 * vx
            )
        };
        let _ = writeln!(doc.body, "\n{detail}.");
        doc.check(default_grid_check(what), ok, detail);
    }
    Ok(())
}

/// The name of the default grid's check of `what`.
fn default_grid_check(what: &str) -> String {
    format!(
        "default grid against the uniform grid, {what}: PPV vz within {:.0}%, vx within {:.0}%",
        100.0 * DEFAULT_GRID_VZ_REL,
        100.0 * DEFAULT_GRID_VX_REL
    )
}

/// Whether a study's FD grid had more than one block or a part at its
/// own time step (from the soil plan in its `summary.json`).
fn has_blocks_or_own_steps(s: &StudyResult) -> Result<bool, ReportError> {
    PlanRecord::of(&s.summary)
        .map(|p| p.has_blocks_or_own_steps())
        .map_err(|source| ReportError::Record {
            study: s.study.id.to_string(),
            source,
        })
}
