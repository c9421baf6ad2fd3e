//! Sections 5 and 6: the three speed reducers and the two suspensions,
//! their axle loads, PPV and spectra.

use super::super::data::{Pass, StudyResult};
use super::super::figures;
use super::super::plan::HUMP_PASS;
use super::doc::Doc;
use super::format::{g, pct, yes};
use super::{PHYSICS_MD_MODES_HZ, ReportError};
use std::fmt::Write as _;

/// The axle-load table of `passes`: per pass and axle the static, peak,
/// minimum and peak dynamic load (kN), the dominant frequency (Hz) and how
/// far the co-simulation's loads are from the vehicle alone's.
fn axle_rows(doc: &mut Doc, passes: &[&Pass]) {
    doc.body.push_str(
        "| pass | axle | static (kN) | peak (kN) | min (kN) | peak dynamic (kN) | dominant frequency (Hz) | co-simulation against the vehicle alone |\n|---|---|---|---|---|---|---|---|\n",
    );
    for p in passes {
        let v = &p.loads.vehicles[0];
        for a in &v.result.axles {
            let dynamic = (a.peak_n - a.static_n).max(a.static_n - a.min_n);
            let _ = writeln!(
                doc.body,
                "| {} | {} | {} | {} | {} | {} | {} | {:.1e} |",
                p.name,
                a.name,
                g(a.static_n / 1e3),
                g(a.peak_n / 1e3),
                g(a.min_n / 1e3),
                g(dynamic / 1e3),
                g(a.dominant_freq_hz),
                p.csv_vs_model
            );
        }
    }
}

/// The PPV table of `passes` (mm/s, vz and vx at each receiver), with the
/// change of vz against `base` when given.
fn ppv_rows(doc: &mut Doc, passes: &[&Pass], base: Option<&Pass>) {
    let Some(first) = passes.first() else { return };
    let mut head = String::from("| receiver |");
    let mut rule = String::from("|---|");
    for p in passes {
        let _ = write!(head, " {} z | {} x |", p.name, p.name);
        rule.push_str("---|---|");
        if base.is_some() {
            head.push_str(" change of z |");
            rule.push_str("---|");
        }
    }
    let _ = writeln!(doc.body, "\nPPV (mm/s):\n\n{head}\n{rule}");
    for r in &first.receivers {
        let _ = write!(doc.body, "| {} ({} m) |", r.name, r.x_m);
        for p in passes {
            let q = p.receiver(&r.name);
            let (z, x) = q.map_or((f64::NAN, f64::NAN), |q| (q.ppv_mm_s[2], q.ppv_mm_s[0]));
            let _ = write!(doc.body, " {} | {} |", g(z), g(x));
            if let Some(b) = base {
                let _ = write!(doc.body, " {} |", pct(z, b.vz(&r.name)));
            }
        }
        doc.body.push('\n');
    }
}

/// A figure of the front axle's dynamic load spectrum of each pass, up to
/// 30 Hz, with the frequencies `markers` (Hz) marked.
fn spectra_figure(
    doc: &mut Doc,
    file: &str,
    title: &str,
    passes: &[&Pass],
    markers: &[(String, f64)],
) {
    let series: Vec<(String, Vec<f64>, Vec<f64>)> = passes
        .iter()
        .filter_map(|p| {
            let v = &p.loads.vehicles[0];
            let a = &v.result.axles[0];
            let dynamic: Vec<f64> = a.load_n.iter().map(|x| (x - a.static_n) / 1e3).collect();
            let s = roadvib::analysis::amplitude_spectrum(
                &dynamic,
                v.result.dt_s,
                roadvib::analysis::Window::Hann,
            )
            .ok()?;
            let keep = s.freq_hz.iter().take_while(|&&f| f <= 30.0).count();
            Some((
                format!("{}, front axle", p.name),
                s.freq_hz[..keep].to_vec(),
                s.amplitude[..keep].to_vec(),
            ))
        })
        .collect();
    doc.figure(file, title, |p| {
        figures::spectra(p, title, &series, markers)
    });
}

/// A figure of the front axle load (kN) of each pass against time.
fn history_figure(doc: &mut Doc, file: &str, title: &str, passes: &[&Pass]) {
    let n = passes
        .iter()
        .map(|p| p.loads.time_s.len())
        .min()
        .unwrap_or(0);
    let Some(first) = passes.first() else { return };
    let t = first.loads.time_s[..n].to_vec();
    let series: Vec<(String, Vec<f64>, f64)> = passes
        .iter()
        .map(|p| {
            let a = &p.loads.vehicles[0].result.axles[0];
            (
                format!("{}, front axle", p.name),
                a.load_n[..n].iter().map(|x| x / 1e3).collect(),
                a.static_n / 1e3,
            )
        })
        .collect();
    doc.figure(file, title, |p| {
        figures::axle_histories(p, title, &t, &series)
    });
}

/// The vehicle's eigenfrequencies as spectrum markers: (label, Hz).
fn eigen_markers() -> Vec<(String, f64)> {
    PHYSICS_MD_MODES_HZ
        .iter()
        .zip(["bounce", "pitch", "front hop", "rear hop"])
        .map(|(f, n)| (format!("{n} {f} Hz"), *f))
        .collect()
}

/// The passes of study `s`, which must have `expected` of them (`study`
/// names it in the error).
fn passes_of<'a>(
    s: &'a StudyResult,
    study: &'static str,
    expected: usize,
) -> Result<Vec<&'a Pass>, ReportError> {
    let passes: Vec<&Pass> = s.passes.iter().collect();
    if passes.len() != expected {
        return Err(ReportError::PassCount {
            study,
            found: passes.len(),
            expected,
        });
    }
    Ok(passes)
}

/// A section that compares the passes of one study: what it is called
/// and the titles of its figures.
struct Comparison {
    /// The section's heading.
    heading: &'static str,
    /// What the lead paragraph says after the study and its engine.
    lead: &'static str,
    /// The study, for errors ("speed reducers").
    study: &'static str,
    /// How many passes the study has.
    passes: usize,
    /// Whether the PPV table compares the other passes with the first.
    against_first: bool,
    /// The file names of the two figures (`<prefix>_axle_loads.png`,
    /// `<prefix>_spectra.png`).
    prefix: &'static str,
    /// The titles of the axle-load history and of its spectrum.
    titles: [&'static str; 2],
}

impl Comparison {
    /// Writes the heading, the axle-load and PPV tables and the two
    /// figures of study `s`, and gives its passes.
    fn open<'a>(&self, doc: &mut Doc, s: &'a StudyResult) -> Result<Vec<&'a Pass>, ReportError> {
        let _ = writeln!(
            doc.body,
            "\n## {}\n\nStudy `{}` ({} engine){}\n",
            self.heading,
            s.study.id,
            s.study.engine.as_str(),
            self.lead
        );
        let passes = passes_of(s, self.study, self.passes)?;
        axle_rows(doc, &passes);
        ppv_rows(doc, &passes, self.against_first.then(|| passes[0]));
        history_figure(
            doc,
            &format!("{}_axle_loads.png", self.prefix),
            self.titles[0],
            &passes,
        );
        spectra_figure(
            doc,
            &format!("{}_spectra.png", self.prefix),
            self.titles[1],
            &passes,
            &eigen_markers(),
        );
        Ok(passes)
    }
}

/// Section 5.
pub(super) fn reducers(doc: &mut Doc, s: &StudyResult) -> Result<(), ReportError> {
    let passes = Comparison {
        heading: "5. The three speed reducers at 36 km/h",
        lead: ": case 1 the speed cushion, case 2 the short sinusoidal hump, case 3 the trapezoidal plateau (physics.md section 4).",
        study: "speed reducers",
        passes: 3,
        against_first: false,
        prefix: "reducers",
        titles: [
            "Front axle load, speed reducers at 36 km/h",
            "Front axle dynamic load spectrum, speed reducers",
        ],
    }
    .open(doc, s)?;
    findings(doc, s, &passes)?;
    steeper_ramp(doc, s);
    Ok(())
}

/// The paper's findings on the reducers of study `s` (physics.md
/// section 6): the short hump's highest load and PPV and its axle hop
/// against the other two's body modes.
fn findings(doc: &mut Doc, s: &StudyResult, passes: &[&Pass]) -> Result<(), ReportError> {
    let hump = s.pass(HUMP_PASS).ok_or(ReportError::NoPass(HUMP_PASS))?;
    let others: Vec<&Pass> = passes
        .iter()
        .copied()
        .filter(|p| p.name != HUMP_PASS)
        .collect();
    let peak = |p: &Pass| {
        p.loads.vehicles[0]
            .result
            .axles
            .iter()
            .map(|a| a.peak_n)
            .fold(0.0, f64::max)
    };
    let fdom = |p: &Pass| p.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let near: Vec<&str> = hump.receivers.iter().map(|r| r.name.as_str()).collect();
    let hump_highest_ppv = near
        .iter()
        .all(|r| others.iter().all(|o| hump.vz(r) > o.vz(r)));
    let hump_highest_load = others.iter().all(|o| peak(hump) > peak(o));
    let hump_hop = (8.0..=14.0).contains(&fdom(hump));
    let others_body = others.iter().all(|o| fdom(o) < 4.0);
    let _ = writeln!(
        doc.body,
        "\nThe paper's findings (physics.md section 6) against these runs:\n\n\
         - The short hump gives the highest axle load: {} (peak {} kN against {}).\n\
         - The short hump gives the highest PPV vz at every receiver: {}.\n\
         - Its front axle load is dominated by axle hop (8-14 Hz): {} ({} Hz).\n\
         - The cushion and the trapezoidal plateau are dominated by body modes (below 4 Hz): {} ({}).",
        yes(hump_highest_load),
        g(peak(hump) / 1e3),
        others
            .iter()
            .map(|o| format!("{} kN ({})", g(peak(o) / 1e3), o.name))
            .collect::<Vec<_>>()
            .join(", "),
        yes(hump_highest_ppv),
        yes(hump_hop),
        g(fdom(hump)),
        yes(others_body),
        others
            .iter()
            .map(|o| format!("{} {} Hz", o.name, g(fdom(o))))
            .collect::<Vec<_>>()
            .join(", ")
    );
    doc.check(
        "reducers: the short hump gives the highest axle load and PPV",
        hump_highest_load && hump_highest_ppv,
        format!("peak {} kN", g(peak(hump) / 1e3)),
    );
    doc.check(
        "reducers: short hump axle hop, cushion and plateau body modes",
        hump_hop && others_body,
        format!(
            "{} Hz; {}",
            g(fdom(hump)),
            others
                .iter()
                .map(|o| format!("{} Hz", g(fdom(o))))
                .collect::<Vec<_>>()
                .join(", ")
        ),
    );
    Ok(())
}

/// The steeper ramp against the higher but gentler one: case 1 (0.06 m
/// over 0.5 m) against case 3 (0.10 m over 1 m), when study `s` has both.
fn steeper_ramp(doc: &mut Doc, s: &StudyResult) {
    if let (Some(c1), Some(c3)) = (s.pass("case1-cushion"), s.pass("case3-plateau")) {
        let steeper_more = c1.receivers.iter().all(|r| c1.vz(&r.name) > c3.vz(&r.name));
        let _ = writeln!(
            doc.body,
            "- A steeper ramp gives more vibration than a higher but gentler one (case 1, 0.06 m over a 0.5 m ramp, against case 3, 0.10 m over 1 m): {} (vz at {}: {} against {} mm/s).",
            yes(steeper_more),
            c1.receivers[0].name,
            g(c1.vz(&c1.receivers[0].name)),
            g(c3.vz(&c1.receivers[0].name))
        );
        doc.check(
            "reducers: the steeper ramp (case 1) above the higher, gentler one (case 3)",
            steeper_more,
            format!(
                "vz at {}: {} against {} mm/s",
                c1.receivers[0].name,
                g(c1.vz(&c1.receivers[0].name)),
                g(c3.vz(&c1.receivers[0].name))
            ),
        );
    }
}

/// Section 6.
pub(super) fn suspensions(doc: &mut Doc, s: &StudyResult) -> Result<(), ReportError> {
    let passes = Comparison {
        heading: "6. Air against leaf-spring suspension over the short hump at 36 km/h",
        lead: ", one soil process, the vehicle model swapped between the passes.",
        study: "suspensions",
        passes: 2,
        against_first: true,
        prefix: "suspensions",
        titles: [
            "Front axle load, air against leaf suspension",
            "Front axle dynamic load spectrum, air against leaf",
        ],
    }
    .open(doc, s)?;
    let (a, l) = (passes[0], passes[1]);
    let fa = a.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let fl = l.loads.vehicles[0].result.axles[0].dominant_freq_hz;
    let changes: Vec<f64> = a
        .receivers
        .iter()
        .map(|r| l.vz(&r.name) / a.vz(&r.name) - 1.0)
        .collect();
    let mean = changes.iter().sum::<f64>() / changes.len().max(1) as f64;
    let _ = writeln!(
        doc.body,
        "\nThe stiffer {} suspension moves the front axle's dominant frequency from {} Hz ({}) to {} Hz and changes PPV vz by {:+.1}% on average over the receivers ({:+.1}% to {:+.1}%). physics.md section 6 expects a change of the dominant frequency and of the level; it gives no direction.",
        l.name,
        g(fa),
        a.name,
        g(fl),
        100.0 * mean,
        100.0 * changes.iter().cloned().fold(f64::INFINITY, f64::min),
        100.0 * changes.iter().cloned().fold(f64::NEG_INFINITY, f64::max),
    );
    doc.check(
        "suspensions: the leaf spring changes the dominant axle-load frequency",
        (fl / fa - 1.0).abs() > 0.05,
        format!(
            "{} -> {} Hz; PPV vz {:+.1}% on average",
            g(fa),
            g(fl),
            100.0 * mean
        ),
    );
    Ok(())
}
