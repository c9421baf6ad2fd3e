//! The document being written: its body and the verdicts that head it.

use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// One verdict of the summary table.
pub(super) struct Check {
    /// What is checked.
    pub(super) what: String,
    /// Whether it is met.
    pub(super) ok: bool,
    /// The numbers behind the verdict.
    pub(super) detail: String,
}

/// The document being written.
pub(super) struct Doc {
    /// The sections' Markdown, in order.
    pub(super) body: String,
    /// The verdicts, in the order the sections gave them.
    pub(super) checks: Vec<Check>,
    /// The folder the figures are drawn into.
    fig_dir: PathBuf,
    /// That folder as the document links it.
    fig_rel: String,
    /// Every figure drawn.
    pub(super) figures: Vec<PathBuf>,
}

impl Doc {
    /// An empty document whose figures go into `fig_dir`, linked as
    /// `<fig_rel>/<file>`.
    pub(super) fn new(fig_dir: PathBuf, fig_rel: String) -> Self {
        Self {
            body: String::new(),
            checks: Vec::new(),
            fig_dir,
            fig_rel,
            figures: Vec::new(),
        }
    }

    /// Adds a verdict to the summary table.
    pub(super) fn check(&mut self, what: impl Into<String>, ok: bool, detail: impl Into<String>) {
        self.checks.push(Check {
            what: what.into(),
            ok,
            detail: detail.into(),
        });
    }

    /// Draws a figure with `draw(path)` and links it, or notes why not.
    pub(super) fn figure(
        &mut self,
        file: &str,
        caption: &str,
        draw: impl FnOnce(&Path) -> Result<(), roadvib::plot::PlotError>,
    ) {
        let path = self.fig_dir.join(file);
        match draw(&path) {
            Ok(()) => {
                let _ = writeln!(self.body, "\n![{caption}]({}/{file})\n", self.fig_rel);
                self.figures.push(path);
            }
            Err(e) => {
                let _ = writeln!(self.body, "\n(figure {file} not drawn: {e})\n");
            }
        }
    }
}

#[cfg(test)]
impl Doc {
    /// An empty document without a figures' folder, for the sections' tests.
    pub(super) fn empty() -> Self {
        Self::new(PathBuf::new(), String::new())
    }
}
