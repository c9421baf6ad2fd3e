//! Axle-load history and axle-load spectrum plots.

use std::path::Path;

use plotters::coord::Shift;
use plotters::coord::types::RangedCoordf64;
use plotters::prelude::*;

use super::common::{
    FAMILY, PlotError, canvas, colour, draw_err, draw_legend, ensure_font, finite_pairs,
    finite_range, legend_line, pad_linear, same_len, titled_chart,
};

/// One axle's load history.
#[derive(Debug, Clone, Copy)]
pub struct AxleLoad<'a> {
    /// Legend label, e.g. `"axle 1 (front)"`.
    pub label: &'a str,
    /// Wheel-road contact load of the axle at each time sample, kN.
    pub load_kn: &'a [f64],
    /// Static axle load, kN (drawn dashed).
    pub static_kn: f64,
}

/// One axle's spectrum of the dynamic load.
#[derive(Debug, Clone, Copy)]
pub struct AxleSpectrum<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Frequencies, Hz.
    pub freq_hz: &'a [f64],
    /// Amplitude of the dynamic load (load minus static), kN.
    pub amplitude_kn: &'a [f64],
}

/// A labelled vertical marker, e.g. an eigenfrequency.
#[derive(Debug, Clone, Copy)]
pub struct Marker<'a> {
    /// Label drawn next to the line, e.g. `"body bounce 1.2 Hz"`.
    pub label: &'a str,
    /// Position, Hz.
    pub f_hz: f64,
}

/// Axle-load history of every axle (kN against s), each axle's static load as
/// a dashed line of the same colour. `time_s` is shared by all axles.
pub fn axle_load_history(
    path: &Path,
    title: &str,
    time_s: &[f64],
    axles: &[AxleLoad<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    for a in axles {
        same_len(
            &format!("time and load of '{}'", a.label),
            time_s.len(),
            a.load_kn.len(),
        )?;
    }
    let xr = finite_range(time_s, false).ok_or_else(|| PlotError::NoData(title.into()))?;
    let yr = finite_range(
        axles
            .iter()
            .flat_map(|a| a.load_kn.iter().chain(std::iter::once(&a.static_kn))),
        false,
    )
    .ok_or_else(|| PlotError::NoData(title.into()))?;
    let (x0, x1) = pad_linear(xr, 0.0);
    let (y0, y1) = pad_linear(yr, 0.08);

    let root = canvas(path, (1000, 600))?;
    let axes = ((x0, x1), (y0, y1));
    let mut chart = axle_chart(&root, title, axes, ("time t (s)", "axle load (kN)"))?;
    for (i, a) in axles.iter().enumerate() {
        let c = colour(i);
        legend_line(&mut chart, finite_pairs(time_s, a.load_kn), c, 2, a.label)?;
        if a.static_kn.is_finite() {
            chart
                .draw_series(DashedLineSeries::new(
                    [(x0, a.static_kn), (x1, a.static_kn)],
                    10,
                    6,
                    c.stroke_width(1),
                ))
                .map_err(draw_err)?
                .label(format!("{} static {:.1} kN", a.label, a.static_kn))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 8, y)], c.stroke_width(1))
                });
        }
    }
    draw_legend(&mut chart, 15, SeriesLabelPosition::UpperRight)?;
    root.present().map_err(draw_err)?;
    Ok(())
}

/// Amplitude spectrum of the dynamic axle loads (kN against Hz) with the given
/// eigenfrequencies as labelled dashed vertical lines. The caller passes the
/// spectrum of `load - static` (e.g. from `analysis::amplitude_spectrum`).
pub fn axle_load_spectrum(
    path: &Path,
    title: &str,
    axles: &[AxleSpectrum<'_>],
    eigenfrequencies: &[Marker<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    for a in axles {
        same_len(
            &format!("spectrum of '{}'", a.label),
            a.freq_hz.len(),
            a.amplitude_kn.len(),
        )?;
    }
    let xr = finite_range(
        axles
            .iter()
            .flat_map(|a| a.freq_hz.iter())
            .chain(eigenfrequencies.iter().map(|m| &m.f_hz)),
        false,
    )
    .ok_or_else(|| PlotError::NoData(title.into()))?;
    let yr = finite_range(axles.iter().flat_map(|a| a.amplitude_kn.iter()), false)
        .ok_or_else(|| PlotError::NoData(title.into()))?;
    let (x0, x1) = (xr.0.min(0.0), if xr.1 > xr.0 { xr.1 } else { xr.0 + 1.0 });
    let y1 = if yr.1 > 0.0 { yr.1 * 1.15 } else { 1.0 };
    let y0 = yr.0.min(0.0);

    let root = canvas(path, (1000, 600))?;
    let axes = ((x0, x1), (y0, y1));
    let desc = ("frequency f (Hz)", "dynamic axle load amplitude (kN)");
    let mut chart = axle_chart(&root, title, axes, desc)?;
    for (i, a) in axles.iter().enumerate() {
        legend_line(
            &mut chart,
            finite_pairs(a.freq_hz, a.amplitude_kn),
            colour(i),
            2,
            a.label,
        )?;
    }
    for (j, m) in eigenfrequencies.iter().enumerate() {
        if !m.f_hz.is_finite() {
            continue;
        }
        let c = RGBColor(60, 60, 60);
        chart
            .draw_series(DashedLineSeries::new(
                [(m.f_hz, y0), (m.f_hz, y1)],
                8,
                5,
                c.stroke_width(1),
            ))
            .map_err(draw_err)?;
        // Stagger the labels so neighbouring markers stay readable.
        let y_text = y1 * (0.97 - 0.06 * (j % 4) as f64);
        chart
            .draw_series(std::iter::once(Text::new(
                m.label.to_string(),
                (m.f_hz, y_text),
                (FAMILY, 14).into_font().color(&c),
            )))
            .map_err(draw_err)?;
    }
    draw_legend(&mut chart, 15, SeriesLabelPosition::MiddleRight)?;
    root.present().map_err(draw_err)?;
    Ok(())
}

/// The chart of an axle plot: `title`, the axes' ranges ((x0, x1), (y0, y1))
/// and descriptions (x, y).
fn axle_chart<'a, 'b>(
    root: &'a DrawingArea<BitMapBackend<'b>, Shift>,
    title: &str,
    ((x0, x1), (y0, y1)): ((f64, f64), (f64, f64)),
    (x_desc, y_desc): (&str, &str),
) -> Result<AxleChart<'a, 'b>, PlotError> {
    let mut chart = titled_chart(root, title, 26, 70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

/// An axle plot's chart.
type AxleChart<'a, 'b> =
    ChartContext<'a, BitMapBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;
