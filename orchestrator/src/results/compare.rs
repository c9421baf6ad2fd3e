//! `roadvib compare`: PPVs of two or more runs side by side.

use super::summary::Summary;
use super::{ResultsError, write_text};
use crate::plot;
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// PPV per component of one receiver of one pass, from `summary.json`.
struct Rcv {
    name: String,
    x_m: f64,
    depth_m: f64,
    ppv: [f64; 3],
}

struct Pass {
    name: String,
    receivers: Vec<Rcv>,
}

/// The passes with results of a run (none for a run that stopped).
fn passes_of(summary: &Summary) -> Vec<Pass> {
    let Summary::Complete(summary) = summary else {
        return Vec::new();
    };
    summary
        .ok_passes()
        .map(|p| Pass {
            name: p.name.clone(),
            receivers: p
                .receivers
                .iter()
                .map(|r| Rcv {
                    name: r.name.clone(),
                    x_m: r.x_m,
                    depth_m: r.depth_m,
                    ppv: r.ppv_mm_s.xyz(),
                })
                .collect(),
        })
        .collect()
}

fn cell(v: Option<f64>) -> String {
    v.map_or(String::new(), |v| format!("{v}"))
}

/// A side-by-side table as text with aligned columns, for the terminal.
fn aligned(head: &[String], rows: &[Vec<String>]) -> String {
    let mut width: Vec<usize> = head.iter().map(|h| h.chars().count()).collect();
    for r in rows {
        for (w, c) in width.iter_mut().zip(r) {
            *w = (*w).max(c.chars().count());
        }
    }
    let line = |cells: &[String]| {
        let mut l = String::new();
        for (i, (c, w)) in cells.iter().zip(&width).enumerate() {
            if i > 0 {
                l.push_str("  ");
            }
            // Text left, numbers right.
            if i < 3 {
                let _ = write!(l, "{c:<w$}");
            } else {
                let _ = write!(l, "{c:>w$}");
            }
        }
        l.trim_end().to_string() + "\n"
    };
    let mut t = line(head);
    for r in rows {
        t.push_str(&line(r));
    }
    t
}

/// The comparison of the runs in `dirs`.
pub struct Comparison {
    /// The side-by-side PPV tables with the ratios, one per pass, with
    /// aligned columns (what `roadvib compare` prints).
    pub table: String,
    /// The paths written (with an output folder).
    pub written: Vec<PathBuf>,
}

/// Compares the runs in `dirs` (at least 2); the first run is the reference
/// of the ratios. Passes are matched by name, or by position when the names
/// differ and both runs have one pass; receivers by name. With `out` it
/// writes `compare.csv`, `compare.md` and `compare_ppv.png` there (created
/// if needed); without, nothing.
pub fn compare(dirs: &[PathBuf], out: Option<&Path>) -> Result<Comparison, ResultsError> {
    if dirs.len() < 2 {
        return Err(ResultsError::TooFewRuns);
    }
    let runs: Vec<Vec<Pass>> = dirs
        .iter()
        .map(|d| Summary::read(d).map(|s| passes_of(&s)))
        .collect::<Result<_, _>>()?;
    let mut t = Tables::new(dirs);
    for pa in &runs[0] {
        let matched: Vec<Option<&Pass>> = runs
            .iter()
            .map(|r| {
                r.iter()
                    .find(|p| p.name == pa.name)
                    .or_else(|| (r.len() == 1 && runs[0].len() == 1).then(|| &r[0]))
            })
            .collect();
        t.pass(pa, &matched);
    }
    t.md.push_str("![PPV vz against distance, one series per run](compare_ppv.png)\n");
    let Tables {
        table, csv, mut md, ..
    } = t;
    let mut written = Vec::new();
    let Some(out) = out else {
        return Ok(Comparison { table, written });
    };
    std::fs::create_dir_all(out).map_err(|source| ResultsError::Write {
        path: out.to_path_buf(),
        source,
    })?;
    let data = overlay(&runs, &run_labels(dirs));
    let series: Vec<plot::PpvSeries<'_>> = data
        .iter()
        .map(|s| plot::PpvSeries {
            label: &s.label,
            x_m: &s.x_m,
            ppv_mm_s: &s.ppv_mm_s,
            fit: s.fit,
        })
        .collect();
    let png = out.join("compare_ppv.png");
    match plot::ppv_vs_distance(&png, "PPV vz against distance", &series) {
        Ok(()) => written.push(png),
        Err(e) => {
            eprintln!("warning: {}: {e}", png.display());
            let _ = writeln!(md, "\n(plot not drawn: {e})");
        }
    }
    write_text(out.join("compare.csv"), &csv, &mut written)?;
    write_text(out.join("compare.md"), &md, &mut written)?;
    Ok(Comparison { table, written })
}

/// "run1 (folder name)", ... for the plot's legend.
fn run_labels(dirs: &[PathBuf]) -> Vec<String> {
    dirs.iter()
        .enumerate()
        .map(|(i, d)| {
            format!(
                "run{} ({})",
                i + 1,
                d.file_name().map_or_else(
                    || d.display().to_string(),
                    |n| n.to_string_lossy().into_owned()
                )
            )
        })
        .collect()
}

/// The three forms of the comparison, built pass by pass: the terminal
/// table, `compare.csv` and `compare.md`.
struct Tables {
    /// Runs compared.
    n: usize,
    table: String,
    csv: String,
    md: String,
}

impl Tables {
    /// The heads naming each run's folder.
    fn new(dirs: &[PathBuf]) -> Self {
        let n = dirs.len();
        let mut table = String::new();
        let mut csv = String::new();
        let mut md = String::from("# roadvib compare\n\n");
        for (i, d) in dirs.iter().enumerate() {
            let _ = writeln!(table, "run{} = {}", i + 1, d.display());
            let _ = writeln!(csv, "# run{} = {}", i + 1, d.display());
            let _ = writeln!(md, "- run{} = `{}`", i + 1, d.display());
        }
        csv.push_str("pass,receiver,x_m,component");
        for i in 1..=n {
            let _ = write!(csv, ",run{i}_ppv_mm_s");
        }
        for i in 2..=n {
            let _ = write!(csv, ",ratio_run{i}_over_run1");
        }
        csv.push('\n');
        let _ = writeln!(
            md,
            "\nRatios are relative to run1. Passes matched by name (or by position when each run has one pass); receivers by name.\n"
        );
        Tables { n, table, csv, md }
    }

    /// Run1's pass `pa` against its match in each run (`matched[0]` is
    /// `pa`): PPV per receiver and component, and the ratios to run1.
    fn pass(&mut self, pa: &Pass, matched: &[Option<&Pass>]) {
        let n = self.n;
        let names: Vec<&str> = matched
            .iter()
            .map(|m| m.map_or("–", |p| p.name.as_str()))
            .collect();
        let _ = writeln!(self.md, "## Pass {}\n", names.join(" / "));
        let mut head: Vec<String> = vec!["receiver".into(), "x (m)".into(), "component".into()];
        head.extend((1..=n).map(|i| format!("run{i} PPV (mm/s)")));
        head.extend((2..=n).map(|i| format!("run{i}/run1")));
        let _ = writeln!(self.md, "| {} |", head.join(" | "));
        self.md.push_str("|---|---|---|");
        self.md.push_str(&"---|".repeat(2 * n - 1));
        self.md.push('\n');
        let mut rows: Vec<Vec<String>> = Vec::new();
        for ra in &pa.receivers {
            for (k, c) in ["x", "y", "z"].iter().enumerate() {
                let vals: Vec<Option<f64>> = matched
                    .iter()
                    .map(|m| {
                        m.and_then(|p| p.receivers.iter().find(|r| r.name == ra.name))
                            .map(|r| r.ppv[k])
                    })
                    .collect();
                let ratios: Vec<Option<f64>> = vals[1..]
                    .iter()
                    .map(|v| match (vals[0], v) {
                        (Some(a), Some(b)) if a != 0.0 => Some(b / a),
                        _ => None,
                    })
                    .collect();
                let _ = write!(self.csv, "{},{},{},{c}", pa.name, ra.name, ra.x_m);
                let mut row = vec![ra.name.clone(), format!("{}", ra.x_m), (*c).to_string()];
                for v in &vals {
                    let _ = write!(self.csv, ",{}", cell(*v));
                    row.push(v.map_or("–".into(), super::markdown::sig3));
                }
                for r in &ratios {
                    let _ = write!(self.csv, ",{}", cell(*r));
                    row.push(r.map_or("–".into(), |v| format!("{v:.3}")));
                }
                self.csv.push('\n');
                let _ = writeln!(self.md, "| {} |", row.join(" | "));
                rows.push(row);
            }
        }
        self.md.push('\n');
        let _ = writeln!(self.table, "\npass {}", names.join(" / "));
        self.table.push_str(&aligned(&head, &rows));
    }
}

/// One series of the overlay: PPV vz of a pass's surface receivers
/// against distance, and its exponential fit.
struct Series {
    label: String,
    x_m: Vec<f64>,
    ppv_mm_s: Vec<f64>,
    fit: Option<plot::ExpCurve>,
}

/// The overlay's series, one per run (and pass).
fn overlay(runs: &[Vec<Pass>], labels: &[String]) -> Vec<Series> {
    let mut data: Vec<Series> = Vec::new();
    for (i, r) in runs.iter().enumerate() {
        for p in r {
            let mut rs: Vec<&Rcv> = p
                .receivers
                .iter()
                .filter(|x| x.depth_m.abs() < 1e-9 && x.x_m.is_finite())
                .collect();
            rs.sort_by(|a, b| a.x_m.total_cmp(&b.x_m));
            let x: Vec<f64> = rs.iter().map(|r| r.x_m).collect();
            let y: Vec<f64> = rs.iter().map(|r| r.ppv[2]).collect();
            let mut distinct = x.clone();
            distinct.dedup();
            // As in report.md: two points fit any line exactly.
            let fit = if distinct.len() >= super::pass::MIN_FIT_DISTANCES {
                crate::analysis::fit_exponential(&x, &y).ok()
            } else {
                None
            };
            let fit = fit.map(|e| plot::ExpCurve {
                a_per_m: e.a,
                b: e.b,
            });
            let label = if r.len() == 1 {
                labels[i].clone()
            } else {
                format!("{}: {}", labels[i], p.name)
            };
            data.push(Series {
                label,
                x_m: x,
                ppv_mm_s: y,
                fit,
            });
        }
    }
    data
}
