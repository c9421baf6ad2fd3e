//! Section 3: Table 4, PPV vz against speed and distance, ours against the
//! paper's.

use super::super::data::{PaperTable, Pass, StudyReceiver, StudyResult};
use super::super::plan::{Engine, Role};
use super::doc::Doc;
use super::format::{g, table_head};
use super::{FACTOR_LIMIT, GOAL_REL, ReportError, find, first_pass, one};
use std::fmt::Write as _;

/// The runs that make Table 4: the speed-sweep studies, and on the FD grid
/// the validation pass, which is the sweep's 30 km/h pass (the full plan
/// runs the FD sweep one speed per study).
pub(super) struct Sweep<'a> {
    /// Their engine.
    pub(super) engine: Engine,
    /// Their study ids, as `a`, `b` and `c`.
    pub(super) ids: String,
    /// How many studies `ids` names.
    pub(super) count: usize,
    /// Their passes.
    pub(super) passes: Vec<&'a Pass>,
}

impl<'a> Sweep<'a> {
    /// The sweep of the studies of `role` ([`Role::SpeedSweep`] or
    /// [`Role::SweepOtherEngine`]), with the validation pass as its 30 km/h
    /// pass when it ran on the same engine.
    pub(super) fn of(studies: &'a [StudyResult], role: Role) -> Result<Self, ReportError> {
        let mut from = find(studies, role);
        let engine = from.first().ok_or(ReportError::NoStudy(role))?.study.engine;
        if let Ok(v) = one(studies, Role::Validation)
            && v.study.engine == engine
            && from.len() > 1
        {
            from.push(v);
        }
        let names: Vec<String> = from.iter().map(|s| format!("`{}`", s.study.id)).collect();
        let ids = match names.split_last() {
            Some((last, rest)) if !rest.is_empty() => format!("{} and {last}", rest.join(", ")),
            _ => names.join(""),
        };
        let passes = from.iter().flat_map(|s| &s.passes).collect();
        Ok(Self {
            engine,
            ids,
            count: from.len(),
            passes,
        })
    }
}

/// Table 4 three ways, for the sections built on it.
#[derive(Clone, Copy)]
pub(super) struct Tables<'a> {
    /// The paper's.
    pub(super) paper: &'a PaperTable,
    /// The sweep that made ours.
    pub(super) sweep: &'a Sweep<'a>,
    /// Ours (mm/s), `[distance][speed]` as the paper's.
    pub(super) ours: &'a [Vec<f64>],
    /// The other engine's sweep and table, when it ran.
    pub(super) other: Option<&'a (Sweep<'a>, Vec<Vec<f64>>)>,
}

/// Our Table 4: `ours[i][j]` at the paper's distance i and speed j.
pub(super) fn our_table(
    paper: &PaperTable,
    sweep: &Sweep<'_>,
) -> Result<Vec<Vec<f64>>, ReportError> {
    let mut t = vec![vec![f64::NAN; paper.speed_kmh.len()]; paper.x_m.len()];
    for (j, &v) in paper.speed_kmh.iter().enumerate() {
        let p = sweep
            .passes
            .iter()
            .find(|p| (p.speed_kmh - v).abs() < 1e-6)
            .ok_or_else(|| ReportError::NoSpeed {
                sweep: sweep.ids.clone(),
                speed_kmh: v,
            })?;
        for (i, &x) in paper.x_m.iter().enumerate() {
            let r = receiver_at(p, x).ok_or_else(|| ReportError::NoReceiver {
                pass: p.name.clone(),
                x_m: x,
            })?;
            t[i][j] = r.ppv_mm_s[2];
        }
    }
    Ok(t)
}

/// The receiver of pass `p` at `x_m` (m) from the road, if any.
fn receiver_at(p: &Pass, x_m: f64) -> Option<&StudyReceiver> {
    p.receivers.iter().find(|r| (r.x_m - x_m).abs() < 1e-6)
}

/// Section 3: our Table 4 `ours` of `sweep` against the paper's, its
/// trends, and beside it the FD grid's 30 km/h column and the other
/// engine's table when they ran.
pub(super) fn table4(doc: &mut Doc, studies: &[StudyResult], t: Tables<'_>) {
    let (paper, sweep, ours, other) = (t.paper, t.sweep, t.ours, t.other);
    let _ = writeln!(
        doc.body,
        "\n## 3. Table 4: PPV vz against speed and distance\n\n\
         {} {} ({} engine). Each cell: ours / paper (mm/s) and their ratio.\n",
        if sweep.count > 1 { "Studies" } else { "Study" },
        sweep.ids,
        sweep.engine.as_str()
    );
    ratio_table(doc, paper, ours);
    trends(doc, paper, ours);
    // FD validation pass beside the sweep when the sweep is layered
    if sweep.engine == Engine::Layered
        && let Ok(v) = one(studies, Role::Validation)
        && let Ok(p) = first_pass(v)
    {
        fd_column(doc, paper, p, ours);
    }
    if let Some((os, ot)) = other {
        other_engine_table(doc, paper, os, ot);
    }
}

/// Each cell of `ours` against the paper's, with the checks of their
/// ratios against [`FACTOR_LIMIT`] and [`GOAL_REL`].
fn ratio_table(doc: &mut Doc, paper: &PaperTable, ours: &[Vec<f64>]) {
    table_head(&mut doc.body, &speed_columns(paper));
    let (mut in2, mut in35, mut n) = (0, 0, 0);
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    for (i, x) in paper.x_m.iter().enumerate() {
        let _ = write!(doc.body, "| {x} |");
        for (&o, &p) in ours[i].iter().zip(&paper.ppv[i]) {
            let r = o / p;
            (rmin, rmax) = (rmin.min(r), rmax.max(r));
            n += 1;
            in2 += usize::from((1.0 / FACTOR_LIMIT..=FACTOR_LIMIT).contains(&r));
            in35 += usize::from((r - 1.0).abs() <= GOAL_REL);
            let _ = write!(doc.body, " {} / {} ({:.2}) |", g(o), g(p), r);
        }
        doc.body.push('\n');
    }
    let _ = writeln!(
        doc.body,
        "\n{in2} of {n} cells are within a factor {FACTOR_LIMIT} of the paper, {in35} within {:.0}%; \
         the ratios range from {rmin:.2} to {rmax:.2}.",
        100.0 * GOAL_REL
    );
    doc.check(
        format!("Table 4: every cell within a factor {FACTOR_LIMIT}"),
        in2 == n,
        format!("{in2}/{n}, ratios {rmin:.2}-{rmax:.2}"),
    );
    doc.check(
        format!("Table 4 goal: cells within {:.0}%", 100.0 * GOAL_REL),
        in35 == n,
        format!("{in35}/{n}"),
    );
}

/// The checks that `ours` rises with speed and falls with distance.
fn trends(doc: &mut Doc, paper: &PaperTable, ours: &[Vec<f64>]) {
    let mut rise_fail = Vec::new();
    for (i, x) in paper.x_m.iter().enumerate() {
        if ours[i].windows(2).any(|w| w[1] <= w[0]) {
            rise_fail.push(format!("{x} m"));
        }
    }
    let mut fall_fail = Vec::new();
    for (j, v) in paper.speed_kmh.iter().enumerate() {
        if (1..paper.x_m.len()).any(|i| ours[i][j] >= ours[i - 1][j]) {
            fall_fail.push(format!("{v} km/h"));
        }
    }
    trend_check(
        doc,
        "PPV rises with speed at every distance",
        &rise_fail,
        "all 6 distances",
    );
    trend_check(
        doc,
        "PPV falls with distance at every speed",
        &fall_fail,
        "all 4 speeds",
    );
}

/// A trend's verdict `what`: met when `fails` (where it fails) is empty,
/// with `all` as its numbers then.
fn trend_check(doc: &mut Doc, what: &str, fails: &[String], all: &str) {
    doc.check(
        what,
        fails.is_empty(),
        if fails.is_empty() {
            all.into()
        } else {
            format!("not at {}", fails.join(", "))
        },
    );
}

/// The 30 km/h column of the FD validation pass `p` beside the layered
/// sweep's `ours` and the paper's.
fn fd_column(doc: &mut Doc, paper: &PaperTable, p: &Pass, ours: &[Vec<f64>]) {
    let j30 = paper
        .speed_kmh
        .iter()
        .position(|&s| (s - 30.0).abs() < 1e-6);
    if let Some(j) = j30 {
        doc.body.push_str("\nThe 30 km/h column on the FD grid (study `validation`), the primary engine:\n\n| X (m) | FD | layered | paper | FD / paper |\n|---|---|---|---|---|\n");
        for (i, x) in paper.x_m.iter().enumerate() {
            let fd = receiver_at(p, *x).map_or(f64::NAN, |r| r.ppv_mm_s[2]);
            let _ = writeln!(
                doc.body,
                "| {x} | {} | {} | {} | {:.2} |",
                g(fd),
                g(ours[i][j]),
                g(paper.ppv[i][j]),
                fd / paper.ppv[i][j]
            );
        }
    }
}

/// The other engine's Table 4 (section 3): PPV and its ratio to the paper.
fn other_engine_table(doc: &mut Doc, paper: &PaperTable, s: &Sweep<'_>, t: &[Vec<f64>]) {
    let _ = writeln!(
        doc.body,
        "\nThe same sweep on the {} engine (study {}): a horizontally layered ground, the \
         pavement over the whole surface and point loads, with neither lateral boundaries nor a \
         finite depth. Each cell: PPV (mm/s) and its ratio to the paper.\n",
        s.engine.as_str(),
        s.ids
    );
    table_head(&mut doc.body, &speed_columns(paper));
    for (i, x) in paper.x_m.iter().enumerate() {
        let _ = write!(doc.body, "| {x} |");
        for (&o, &p) in t[i].iter().zip(&paper.ppv[i]) {
            let _ = write!(doc.body, " {} ({:.2}) |", g(o), o / p);
        }
        doc.body.push('\n');
    }
}

/// The column names of a Table 4 layout: the distance, then each speed.
fn speed_columns(paper: &PaperTable) -> Vec<String> {
    let mut cols = vec!["X (m)".to_string()];
    cols.extend(paper.speed_kmh.iter().map(|v| format!("{v} km/h")));
    cols
}
