//! Section 12: the Table 4 cells more than [`DISCUSS_REL`] from the paper,
//! how each sits along its column, and the likely causes by their pattern.

use super::super::data::PaperTable;
use super::super::plan::Engine;
use super::attenuation::fall;
use super::doc::Doc;
use super::format::{column, columns, table_head};
use super::table4::{Sweep, Tables};
use super::{DISCUSS_REL, PAPER_STEP_FALL};
use std::fmt::Write as _;

/// A discussed cell of Table 4: (distance m, speed km/h, ours / paper).
type Cell = (f64, f64, f64);

/// Section 12: the cells of our Table 4 `ours` (of `sweep`) that differ
/// from the paper's by more than [`DISCUSS_REL`].
pub(super) fn discussion(doc: &mut Doc, t: Tables<'_>) {
    let (paper, sweep, ours, other) = (t.paper, t.sweep, t.ours, t.other);
    doc.body
        .push_str("\n## 12. Differences larger than 30% from the paper\n\n");
    let mut cells = Vec::new();
    for (i, x) in paper.x_m.iter().enumerate() {
        for (j, v) in paper.speed_kmh.iter().enumerate() {
            let r = ours[i][j] / paper.ppv[i][j];
            if (r - 1.0).abs() > DISCUSS_REL {
                cells.push((*x, *v, r));
            }
        }
    }
    if cells.is_empty() {
        doc.body
            .push_str("No cell of Table 4 differs from the paper by more than 30%.\n");
        return;
    }
    let paper_step = cells_table(doc, paper, ours, other, &cells);
    likely_causes(doc, sweep, &cells, &paper_step);
}

/// The table of the discussed `cells`, with our and the paper's falls into
/// and out of each; returns the cells where the paper's column steps, as
/// "X m at V km/h".
fn cells_table(
    doc: &mut Doc,
    paper: &PaperTable,
    ours: &[Vec<f64>],
    other: Option<&(Sweep<'_>, Vec<Vec<f64>>)>,
    cells: &[Cell],
) -> Vec<String> {
    // How each cell sits against its neighbours along the receiver line:
    // a paper value out of line with its own column shows as a fall into
    // the cell unlike the fall out of it.
    doc.body.push_str(
        "Falls are of PPV along the receiver line, from the previous receiver into the cell and \
         from the cell to the next one, ours / the paper's.\n\n",
    );
    let extra = other.map(|(os, _)| format!("{} engine / paper", os.engine.as_str()));
    let names = [
        "X (m)",
        "speed (km/h)",
        "ours / paper",
        "fall into the cell",
        "fall out of the cell",
    ];
    table_head(&mut doc.body, &columns(&names, extra));
    let nx = paper.x_m.len();
    let mut paper_step = Vec::new();
    for &(x, v, r) in cells {
        let i = paper.x_m.iter().position(|&p| p == x).unwrap_or(0);
        let j = paper.speed_kmh.iter().position(|&p| p == v).unwrap_or(0);
        let ocol = column(ours, j);
        let pcol = column(&paper.ppv, j);
        // (ours, the paper's) relative fall over step k
        let step = |k: usize| (fall(&ocol, k), fall(&pcol, k));
        let into = (i > 0).then(|| step(i - 1));
        let out = (i + 1 < nx).then(|| step(i));
        let text = |f: Option<(f64, f64)>| {
            f.map_or("-".into(), |(o, p)| {
                format!("{:.0}% / {:.0}%", 100.0 * o, 100.0 * p)
            })
        };
        let _ = write!(
            doc.body,
            "| {x} | {v} | {r:.2} | {} | {} |",
            text(into),
            text(out)
        );
        if let Some((_, t)) = other {
            let _ = write!(doc.body, " {:.2} |", t[i][j] / paper.ppv[i][j]);
        }
        doc.body.push('\n');
        // the paper's column drops into the receiver and then flattens,
        // against ours: a step in the paper's column, not in ours
        if let (Some((o_in, p_in)), Some((o_out, p_out))) = (into, out)
            && r > 1.0
            && p_in > o_in + PAPER_STEP_FALL
            && p_out < o_out
        {
            paper_step.push(format!("{x} m at {v} km/h"));
        }
    }
    paper_step
}

/// The likely causes of the discussed `cells` by their pattern: where they
/// lie, at which speed, and the cells `paper_step` where the paper's column
/// steps.
fn likely_causes(doc: &mut Doc, sweep: &Sweep<'_>, cells: &[Cell], paper_step: &[String]) {
    let cells_n = |n: usize| format!("{n} cell{}", if n == 1 { "" } else { "s" });
    let high_far = cells.iter().filter(|c| c.2 > 1.0 && c.0 >= 12.0).count();
    let low_far = cells.iter().filter(|c| c.2 < 1.0 && c.0 >= 12.0).count();
    let near = cells.iter().filter(|c| c.0 < 12.0).count();
    let slow = cells.iter().filter(|c| c.1 <= 15.0).count();
    doc.body
        .push_str("\nLikely causes, by the pattern of the cells above:\n\n");
    if sweep.engine == Engine::Layered {
        doc.body.push_str(
            "- **The engine.** This Table 4 is the layered engine's: a horizontally layered \
             ground with the pavement spread over the whole surface and point loads, where the \
             paper's model (and our FD grid) holds a 6.2 m pavement strip with footprint loads. \
             Section 3 puts the FD grid's 30 km/h column beside it and section 9 compares the two \
             engines on the validation pass.\n",
        );
    }
    if !paper_step.is_empty() {
        let _ = writeln!(
            doc.body,
            "- **A step in the paper's column ({}).** Ours is above the paper there; into the \
             receiver the paper's PPV falls by more than {:.0} points more than ours, and out of \
             it by less than ours: the paper's column drops to the receiver and then flattens, \
             which ours does not. The difference there lies in the shape of the paper's column \
             (its mesh grading and its boundaries, below) more than in a level of ours; see the \
             neighbouring cells in section 3.",
            paper_step.join(", "),
            100.0 * PAPER_STEP_FALL
        );
    }
    if high_far > 0 {
        doc.body.push_str(&format!(
            "- **Ours above the paper at 12 m and beyond ({}).** The paper's mesh grows \
             from 0.3 m near the road toward its boundaries, so its far field is resolved by fewer \
             points per wavelength than ours (h uniform); a coarse mesh damps and disperses the short \
             waves numerically. Its Rayleigh damping also varies with frequency (it rises below the \
             lower of its two frequencies, where the body-mode band of 1-2 Hz lies), whereas our \
             constant Q holds the ratio over 2-40 Hz. And its viscous dashpots on the lateral \
             boundaries absorb less at oblique incidence than the PML; their reflections would raise \
             the paper's far field, so they do not explain ours being the higher.\n",
            cells_n(high_far)
        ));
    }
    if low_far > 0 {
        doc.body.push_str(&format!(
            "- **Ours below the paper at 12 m and beyond ({}).** The paper's rigid base at \
             15 m reflects the downgoing waves back to the surface, and its dashpots reflect part of \
             the waves that reach the lateral boundaries; our absorbing base and PML let that energy \
             go, as a real half-space does. The field data at 8 and 16 m (physics.md section 6) are \
             of the same order as the table, so the table itself carries this uncertainty.\n",
            cells_n(low_far)
        ));
    }
    if near > 0 {
        doc.body.push_str(&format!(
            "- **Differences within 8 m ({}).** Near the road the result depends most on how \
             the load reaches the ground: the footprint (0.3 m x 0.3 m in the paper's model and our FD grid, point loads in the layered engine), the pavement \
             strip (held by effective-medium averaging of the cells the 0.15 m asphalt cuts in our \
             grid) and the contact model (section 7 shows how much lift-off and the footprint filter \
             change the PPV).\n",
            cells_n(near)
        ));
    }
    if slow > 0 {
        doc.body.push_str(&format!(
            "- **At 15 km/h ({}).** At the lowest speed the axle loads are smallest and \
             dominated by the body modes; the ground response is then most sensitive to the damping \
             model's behaviour at 1-2 Hz, where Rayleigh damping and constant Q differ most.\n",
            cells_n(slow)
        ));
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Section 12 of `ours` against `paper`, without the other engine.
    fn discuss(paper: &PaperTable, sweep: &Sweep<'_>, ours: &[Vec<f64>]) -> Doc {
        let mut d = Doc::empty();
        let t = Tables {
            paper,
            sweep,
            ours,
            other: None,
        };
        discussion(&mut d, t);
        d
    }

    #[test]
    fn a_cell_where_the_papers_column_steps_is_named_as_such() {
        // one speed; the paper drops 40% into 16 m and 5% out, ours 8% and 20%
        let paper = PaperTable {
            x_m: vec![12.0, 16.0, 20.0],
            speed_kmh: vec![30.0],
            ppv: vec![vec![0.8], vec![0.48], vec![0.456]],
        };
        let ours = vec![vec![0.70], vec![0.644], vec![0.515]];
        let sweep = Sweep {
            engine: Engine::Fd,
            ids: "`s`".into(),
            count: 1,
            passes: Vec::new(),
        };
        let d = discuss(&paper, &sweep, &ours);
        assert!(
            d.body.contains("| 16 | 30 | 1.34 | 8% / 40% | 20% / 5% |"),
            "{}",
            d.body
        );
        assert!(
            d.body
                .contains("A step in the paper's column (16 m at 30 km/h)"),
            "{}",
            d.body
        );
        // the same cell level, but the paper's column falls as ours does
        let paper = PaperTable {
            ppv: vec![vec![0.6], vec![0.48], vec![0.384]],
            ..paper
        };
        let d = discuss(&paper, &sweep, &ours);
        assert!(d.body.contains("| 16 | 30 | 1.34 |"), "{}", d.body);
        assert!(
            !d.body.contains("A step in the paper's column"),
            "{}",
            d.body
        );
    }
}
