//! Section 4: PPV against distance, the attenuation fit ln(V) = aX + b at
//! each speed, and where it fits poorly, the step that flattens it.

use super::super::data::PaperTable;
use super::super::figures;
use super::super::plan::Engine;
use super::doc::Doc;
use super::format::{column, columns, g, table_head};
use super::table4::{Sweep, Tables};
use super::{FLAT_STEP_FALL, R2_LIMIT};
use roadvib::analysis::{ExpFit, fit_exponential};
use std::fmt::Write as _;

/// One speed's attenuation: its label, the PPV column along the receivers
/// (mm/s) and its fit, if any.
type SpeedFit = (String, Vec<f64>, Option<ExpFit>);

/// Section 4: the fits of our Table 4 `ours` (of `sweep`) and the paper's,
/// the check of their r², the speeds that fit poorly and the figures.
pub(super) fn attenuation(doc: &mut Doc, t: Tables<'_>) {
    let (paper, sweep, ours, other) = (t.paper, t.sweep, t.ours, t.other);
    doc.body
        .push_str("\n## 4. PPV against distance, with the attenuation fit ln(V) = aX + b\n\n");
    let fits = fit_table(doc, paper, ours, other);
    let min_r2 = fits
        .iter()
        .map(|f| f.2.map_or(f64::NAN, |f| f.r2))
        .fold(f64::INFINITY, f64::min);
    // a speed whose fit failed (a zero or missing PPV) fails the check
    let all_fit = fits.iter().all(|f| f.2.is_some());
    doc.check(
        "attenuation fit r² above 0.9 at every speed",
        all_fit && min_r2 > R2_LIMIT,
        if all_fit {
            format!("smallest r² {min_r2:.3}")
        } else {
            "a fit failed (zero or missing PPV)".into()
        },
    );
    let below: Vec<usize> = (0..paper.speed_kmh.len())
        .filter(|&j| fits[j].2.is_none_or(|f| f.r2 <= R2_LIMIT))
        .collect();
    if !below.is_empty() {
        doc.body
            .push_str("\nWhere our fit's r² is not above 0.9 (or there is no fit), the step between neighbouring receivers over which PPV falls least:\n\n");
    }
    for j in below {
        let col = &fits[j].1;
        let pcol = column(&paper.ppv, j);
        weak_attenuation(
            doc,
            &paper.x_m,
            paper.speed_kmh[j],
            col,
            &pcol,
            other.map(|(s, t)| (s.engine, column(t, j))),
        );
    }
    let x = paper.x_m.clone();
    doc.figure(
        "ppv_vs_distance.png",
        "PPV vz against distance, ours",
        |p| {
            figures::ppv_distance(
                p,
                &format!(
                    "PPV vz against distance ({} engine), with ln V = aX + b",
                    sweep.engine.as_str()
                ),
                &x,
                &fits,
            )
        },
    );
    let pfits: Vec<SpeedFit> = paper
        .speed_kmh
        .iter()
        .enumerate()
        .map(|(j, v)| {
            let col: Vec<f64> = paper.ppv.iter().map(|r| r[j]).collect();
            let f = fit_exponential(&x, &col).ok();
            (format!("{v} km/h"), col, f)
        })
        .collect();
    doc.figure(
        "ppv_vs_distance_paper.png",
        "PPV vz against distance, the paper's Table 4",
        |p| figures::ppv_distance(p, "The paper's Table 4, with ln V = aX + b", &x, &pfits),
    );
}

/// The table of the fits at each speed, ours, the paper's and the other
/// engine's r² when it ran; returns our fits, one a speed.
fn fit_table(
    doc: &mut Doc,
    paper: &PaperTable,
    ours: &[Vec<f64>],
    other: Option<&(Sweep<'_>, Vec<Vec<f64>>)>,
) -> Vec<SpeedFit> {
    let extra = other.map(|(os, _)| format!("r², {} engine", os.engine.as_str()));
    let names = [
        "speed",
        "a (1/m), ours",
        "b, ours",
        "r², ours",
        "a (1/m), paper",
        "b, paper",
        "r², paper",
    ];
    table_head(&mut doc.body, &columns(&names, extra));
    let other_fit =
        |j: usize| other.and_then(|(_, t)| fit_exponential(&paper.x_m, &column(t, j)).ok());
    let mut fits = Vec::new();
    for (j, v) in paper.speed_kmh.iter().enumerate() {
        let col = column(ours, j);
        let pcol = column(&paper.ppv, j);
        let f = fit_exponential(&paper.x_m, &col).ok();
        let fp = fit_exponential(&paper.x_m, &pcol).ok();
        let cell = |f: Option<ExpFit>| {
            f.map_or(("-".into(), "-".into(), "-".into()), |f| {
                (
                    format!("{:.4}", f.a),
                    format!("{:.3}", f.b),
                    format!("{:.3}", f.r2),
                )
            })
        };
        let (a, b, r2) = cell(f);
        let (pa, pb, pr2) = cell(fp);
        let _ = write!(
            doc.body,
            "| {v} km/h | {a} | {b} | {r2} | {pa} | {pb} | {pr2} |"
        );
        if other.is_some() {
            let _ = write!(doc.body, " {} |", cell(other_fit(j)).2);
        }
        doc.body.push('\n');
        fits.push((format!("{v} km/h"), col, f));
    }
    fits
}

/// Relative fall of PPV from receiver `i` to `i + 1`, 1 (negative: a rise).
pub(super) fn fall(col: &[f64], i: usize) -> f64 {
    1.0 - col[i + 1] / col[i]
}

/// The index `i` of the step `i -> i + 1` over which `col` falls least,
/// among the steps with a finite fall (0 when none has).
fn flattest_step(col: &[f64]) -> usize {
    (0..col.len().saturating_sub(1))
        .filter(|&k| fall(col, k).is_finite())
        .min_by(|&a, &b| fall(col, a).total_cmp(&fall(col, b)))
        .unwrap_or(0)
}

/// `v` with four significant digits (a small step must not print as none).
fn sig4(v: f64) -> String {
    if !v.is_finite() || v == 0.0 {
        return g(v);
    }
    let decimals = (3 - v.abs().log10().floor() as i32).max(0) as usize;
    format!("{v:.decimals$}")
}

/// "falls by 12.3%" or "rises by 4.0%".
fn fall_text(f: f64) -> String {
    if !f.is_finite() {
        "has no finite step".into()
    } else if f >= 0.0 {
        format!("falls by {:.1}%", 100.0 * f)
    } else {
        format!("rises by {:.1}%", -100.0 * f)
    }
}

/// Section 4: one speed whose attenuation fit is poor, its flattest step
/// beside the paper's and, when it ran, the other engine's over the same
/// step. The verdict's rule: none when the paper's column falls by less
/// than [`FLAT_STEP_FALL`] over that step itself (then every model is flat
/// there); else the other engine "flattens too" when it falls by less than
/// half of what the paper's column falls, and "falls as the paper does"
/// otherwise.
fn weak_attenuation(
    doc: &mut Doc,
    x_m: &[f64],
    speed_kmh: f64,
    ours: &[f64],
    paper: &[f64],
    other: Option<(Engine, Vec<f64>)>,
) {
    if ours.len() < 2 || ours.len() != x_m.len() {
        return;
    }
    let i = flattest_step(ours);
    let pi = flattest_step(paper);
    let (xa, xb) = (x_m[i], x_m[i + 1]);
    let _ = write!(
        doc.body,
        "- **{speed_kmh} km/h.** From {xa} to {xb} m our PPV {} ({} to {} mm/s); the paper's \
         {} there. The paper's own flattest step is {} to {} m, where it {}.",
        fall_text(fall(ours, i)),
        sig4(ours[i]),
        sig4(ours[i + 1]),
        fall_text(fall(paper, i)),
        x_m[pi],
        x_m[pi + 1],
        fall_text(fall(paper, pi)),
    );
    if fall(paper, pi) < FLAT_STEP_FALL {
        doc.body
            .push_str(" So the paper's column has a flat step of its own.");
    }
    if let Some((engine, col)) = other.filter(|(_, c)| c.len() == ours.len()) {
        let f = fall(&col, i);
        let r2 = fit_exponential(x_m, &col).map_or("-".into(), |f| format!("{:.3}", f.r2));
        let _ = write!(
            doc.body,
            " The {} engine over the same step {} (its r² at this speed: {r2}).",
            engine.as_str(),
            fall_text(f)
        );
        let pf = fall(paper, i);
        if pf.is_nan() || pf < FLAT_STEP_FALL {
            doc.body.push_str(
                " The paper's column is about as flat over this step, so no model's boundaries \
                 are singled out by it.",
            );
        } else if f < 0.5 * pf {
            doc.body.push_str(
                " It flattens there too, with neither lateral boundaries nor a finite depth, so \
                 the flat step likely belongs to the wave field of the pass (the waves of the two axles \
                 and of the plateau's two ramps add with a phase that changes with distance), \
                 not to the FD grid's boundaries.",
            );
        } else {
            doc.body.push_str(
                " It falls there as the paper does, so the flat step is likely the FD grid's: \
                 the body-mode waves (1-2 Hz) are long against the PMLs and the grid's depth, \
                 which absorb them least.",
            );
        }
    }
    doc.body.push('\n');
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_flattest_step_is_the_smallest_relative_fall() {
        // falls of 50%, 10%, -5% (a rise) and 20%
        let col = [4.0, 2.0, 1.8, 1.89, 1.512];
        assert_eq!(flattest_step(&col), 2);
        assert!((fall(&col, 2) + 0.05).abs() < 1e-12);
        assert!((fall(&col, 3) - 0.2).abs() < 1e-12);
        assert_eq!(fall_text(-0.05), "rises by 5.0%");
        assert_eq!(fall_text(0.1), "falls by 10.0%");
        assert_eq!(sig4(0.13486), "0.1349");
        assert_eq!(sig4(2.0), "2.000");
        assert_eq!(sig4(188.04), "188.0");
    }

    #[test]
    fn the_other_engines_verdict_follows_its_rule() {
        let x = [4.0, 8.0, 12.0, 16.0];
        // ours flat from 8 to 12 m; the paper falls by 20% there
        let ours = [1.0, 0.5, 0.499, 0.3];
        let paper = [1.0, 0.5, 0.4, 0.3];
        // the text for the other engine's PPV at 12 m (none: no other engine)
        let text = |other_12m: Option<f64>| {
            let mut d = Doc::empty();
            let other = other_12m.map(|v| (Engine::Layered, vec![1.0, 0.5, v, 0.3]));
            weak_attenuation(&mut d, &x, 15.0, &ours, &paper, other);
            d.body
        };
        // the other engine falls by 5% there: less than half of 20%
        let t = text(Some(0.475));
        assert!(!t.contains("a flat step of its own"), "{t}");
        for part in [
            "From 8 to 12 m our PPV falls by 0.2%",
            "the paper's falls by 20.0% there",
            "over the same step falls by 5.0%",
            "It flattens there too",
        ] {
            assert!(t.contains(part), "{part:?} not in {t}");
        }
        // by 15%: more than half of 20%
        let t = text(Some(0.425));
        assert!(t.contains("It falls there as the paper does"), "{t}");
        // the paper's column flat over the step too: no model singled out
        let mut d = Doc::empty();
        let flat_paper = [1.0, 0.5, 0.49, 0.3];
        let other = Some((Engine::Layered, vec![1.0, 0.5, 0.45, 0.3]));
        weak_attenuation(&mut d, &x, 15.0, &ours, &flat_paper, other);
        assert!(
            d.body.contains("about as flat over this step"),
            "{}",
            d.body
        );
        assert!(!d.body.contains("It f"), "{}", d.body);
        assert!(d.body.contains("a flat step of its own"), "{}", d.body);
        // without the other engine, no verdict
        let t = text(None);
        assert!(!t.contains("It f"), "{t}");
    }
}
