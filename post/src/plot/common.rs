//! Shared plot helpers: font registration, colours, ranges, errors.

use std::path::Path;
use std::sync::OnceLock;

use plotters::coord::{CoordTranslate, Shift};
use plotters::prelude::{
    BLACK, BitMapBackend, ChartBuilder, ChartContext, Color, DrawingArea, DrawingBackend,
    IntoDrawingArea, LineSeries, PathElement, SeriesLabelPosition, WHITE,
};
use plotters::style::{FontStyle, RGBColor, register_font};

/// Errors of the plot functions (one enum for the module: the failure modes
/// are the same for every plot).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// Nothing drawable was given (no series, or no finite / positive values).
    #[error("plot '{0}': no drawable data")]
    NoData(String),
    /// Two slices that must match have different lengths.
    #[error("plot: {what}: {a} vs {b} values")]
    LengthMismatch {
        /// Which data.
        what: String,
        /// First length.
        a: usize,
        /// Second length.
        b: usize,
    },
    /// The embedded font could not be registered.
    #[error("plot: embedded font could not be loaded")]
    Font,
    /// Drawing or writing the PNG failed.
    #[error("plot: drawing failed: {0}")]
    Draw(String),
}

static FONT: &[u8] = include_bytes!("../../assets/fonts/DejaVuSans.ttf");
static REGISTERED: OnceLock<bool> = OnceLock::new();

/// Font family name used by all plots.
pub(crate) const FAMILY: &str = "sans-serif";

/// A white canvas of `size` pixels (width, height) for the PNG at `path`.
pub(crate) fn canvas(
    path: &Path,
    size: (u32, u32),
) -> Result<DrawingArea<BitMapBackend<'_>, Shift>, PlotError> {
    let root = BitMapBackend::new(path, size).into_drawing_area();
    root.fill(&WHITE).map_err(draw_err)?;
    Ok(root)
}

/// The layout of a one-chart plot: `title` at `caption_px` pixels, 15-pixel
/// margins, 50 pixels for the x axis's labels and `y_labels_px` for the y
/// axis's.
pub(crate) fn titled_chart<'a, 'b, DB: DrawingBackend>(
    area: &'a DrawingArea<DB, Shift>,
    title: &str,
    caption_px: u32,
    y_labels_px: u32,
) -> ChartBuilder<'a, 'b, DB> {
    let mut builder = ChartBuilder::on(area);
    builder
        .caption(title, (FAMILY, caption_px))
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(y_labels_px);
    builder
}

/// Registers the embedded font (once per process).
pub(crate) fn ensure_font() -> Result<(), PlotError> {
    let ok = *REGISTERED.get_or_init(|| {
        ["sans-serif", "serif", "monospace"]
            .iter()
            .all(|name| register_font(name, FontStyle::Normal, FONT).is_ok())
    });
    if ok { Ok(()) } else { Err(PlotError::Font) }
}

/// Converts a plotters error into [`PlotError::Draw`].
pub(crate) fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// Draws the chart's series legend at `at`: labels in `font_px` px on a
/// translucent white box with a black border (the style of every line plot).
pub(crate) fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    font_px: u32,
    at: SeriesLabelPosition,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
{
    chart
        .configure_series_labels()
        .label_font((FAMILY, font_px))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(at)
        .draw()
        .map_err(draw_err)
}

/// Draws the line through `pts` in colour `c`, `line_px` wide, with its
/// legend entry `label` (a 20-pixel stroke, 2 wide, in every line plot).
pub(crate) fn legend_line<'a, DB, CT, P>(
    chart: &mut ChartContext<'a, DB, CT>,
    pts: P,
    c: RGBColor,
    line_px: u32,
    label: &str,
) -> Result<(), PlotError>
where
    DB: DrawingBackend + 'a,
    CT: CoordTranslate,
    P: IntoIterator<Item = CT::From>,
    CT::From: Clone + 'static,
{
    chart
        .draw_series(LineSeries::new(pts, c.stroke_width(line_px)))
        .map_err(draw_err)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    Ok(())
}

/// The pairs of `x` and `y` where both are finite.
pub(crate) fn finite_pairs<'a>(
    x: &'a [f64],
    y: &'a [f64],
) -> impl Iterator<Item = (f64, f64)> + 'a {
    x.iter()
        .zip(y)
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .map(|(x, y)| (*x, *y))
}

/// Distinct line colours (Tableau 10).
pub(crate) const PALETTE: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// Colour `i` of the palette (cycling).
pub(crate) fn colour(i: usize) -> RGBColor {
    PALETTE[i % PALETTE.len()]
}

/// Viridis-like colour for `t` in [0, 1] (clamped), linear between anchors.
pub(crate) fn colormap(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (68.0, 1.0, 84.0),
        (59.0, 82.0, 139.0),
        (33.0, 145.0, 140.0),
        (94.0, 201.0, 98.0),
        (253.0, 231.0, 37.0),
    ];
    interpolate(&A, t)
}

/// Diverging blue-white-red colour for `t` in [0, 1] (clamped): white at
/// 1/2, for signed fields drawn on a symmetric range.
pub(crate) fn colormap_diverging(t: f64) -> RGBColor {
    const A: [(f64, f64, f64); 5] = [
        (33.0, 102.0, 172.0),
        (146.0, 197.0, 222.0),
        (247.0, 247.0, 247.0),
        (244.0, 165.0, 130.0),
        (178.0, 24.0, 43.0),
    ];
    interpolate(&A, t)
}

/// Linear interpolation between equally spaced colour anchors.
fn interpolate(a: &[(f64, f64, f64); 5], t: f64) -> RGBColor {
    const A_LEN: usize = 5;
    let t = if t.is_finite() {
        t.clamp(0.0, 1.0)
    } else {
        0.0
    };
    let s = t * (A_LEN - 1) as f64;
    let i = (s.floor() as usize).min(A_LEN - 2);
    let f = s - i as f64;
    let mix = |a: f64, b: f64| (a + (b - a) * f).round() as u8;
    RGBColor(
        mix(a[i].0, a[i + 1].0),
        mix(a[i].1, a[i + 1].1),
        mix(a[i].2, a[i + 1].2),
    )
}

/// Min and max of the finite values (and > 0 when `positive`), if any.
pub(crate) fn finite_range<'a>(
    values: impl IntoIterator<Item = &'a f64>,
    positive: bool,
) -> Option<(f64, f64)> {
    values
        .into_iter()
        .filter(|v| v.is_finite() && (!positive || **v > 0.0))
        .fold(None, |acc, &v| match acc {
            None => Some((v, v)),
            Some((lo, hi)) => Some((lo.min(v), hi.max(v))),
        })
}

/// Widens a linear range by `frac` of its span (or ±1 / ±10 % if empty).
pub(crate) fn pad_linear((lo, hi): (f64, f64), frac: f64) -> (f64, f64) {
    let span = hi - lo;
    if span > 0.0 {
        (lo - frac * span, hi + frac * span)
    } else if lo == 0.0 {
        (-1.0, 1.0)
    } else {
        let d = 0.1 * lo.abs();
        (lo - d, hi + d)
    }
}

/// Widens a positive range by the factor `f` on each side (log axes).
pub(crate) fn pad_log((lo, hi): (f64, f64), f: f64) -> (f64, f64) {
    if hi > lo {
        (lo / f, hi * f)
    } else {
        (lo / 2.0, hi * 2.0)
    }
}

/// Round tick values of a log axis over `[lo, hi]` (both > 0): 1, 2, 5 per
/// decade (0.1, 0.2, 0.5, 1, 2, 5, 10, 20), or every integer mantissa
/// (1, 1.5, 2, 3, ..., 9) when that gives fewer than three ticks.
pub(crate) fn round_log_ticks(lo: f64, hi: f64) -> Vec<f64> {
    let pick = |mantissas: &[f64]| {
        let mut v = Vec::new();
        if !(lo > 0.0 && hi > lo && lo.is_finite() && hi.is_finite()) {
            return v;
        }
        let (d0, d1) = (lo.log10().floor() as i32, hi.log10().ceil() as i32);
        for d in d0..=d1 {
            for m in mantissas {
                // Decimal text and back: 0.2, not 0.20000000000000004.
                let t: f64 = format!("{m}e{d}").parse().unwrap_or(f64::NAN);
                if t >= lo * (1.0 - 1e-12) && t <= hi * (1.0 + 1e-12) {
                    v.push(t);
                }
            }
        }
        v
    };
    let coarse = pick(&[1.0, 2.0, 5.0]);
    if coarse.len() >= 3 {
        coarse
    } else {
        pick(&[1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 7.0, 8.0, 9.0])
    }
}

/// Tick label for an axis drawn in log10 units: `10^v` rounded to two
/// significant digits (`0.2 -> 1.6`, `1 -> 10`).
pub(crate) fn fmt_log10_tick(v: &f64) -> String {
    let x = 10f64.powf(*v);
    let mag = x.log10().floor();
    let unit = 10f64.powf(mag - 1.0);
    fmt_tick(&((x / unit).round() * unit))
}

/// Errors unless both lengths agree.
pub(crate) fn same_len(what: &str, a: usize, b: usize) -> Result<(), PlotError> {
    if a == b {
        Ok(())
    } else {
        Err(PlotError::LengthMismatch {
            what: what.to_string(),
            a,
            b,
        })
    }
}

/// Tick label with at most 3 significant digits and no trailing zeros
/// (`0.25`, `10`, `31.5`, `2e-5`).
pub(crate) fn fmt_tick(v: &f64) -> String {
    let v = *v;
    if v == 0.0 || !v.is_finite() {
        return format!("{v}");
    }
    let mag = v.abs().log10().floor() as i32;
    if !(-4..6).contains(&mag) {
        return format!("{v:.2e}");
    }
    let decimals = (2 - mag).max(0) as usize;
    let s = format!("{v:.decimals$}");
    if s.contains('.') {
        s.trim_end_matches('0').trim_end_matches('.').to_string()
    } else {
        s
    }
}

#[cfg(test)]
mod round_tick_tests {
    use super::round_log_ticks;

    #[test]
    fn one_two_five_per_decade() {
        assert_eq!(round_log_ticks(0.8, 30.0), vec![1.0, 2.0, 5.0, 10.0, 20.0]);
        assert_eq!(round_log_ticks(0.04, 0.3), vec![0.05, 0.1, 0.2]);
        // 6.3 to 13 holds only 10 of 1-2-5: every mantissa instead.
        assert_eq!(round_log_ticks(6.3, 13.0), vec![7.0, 8.0, 9.0, 10.0]);
        assert!(round_log_ticks(0.0, 1.0).is_empty());
    }
}
