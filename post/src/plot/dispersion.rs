//! Rayleigh-mode dispersion curves: phase velocity against frequency.

use std::path::Path;

use plotters::prelude::*;

use super::common::{
    FAMILY, PlotError, canvas, colour, draw_err, draw_legend, ensure_font, finite_pairs,
    finite_range, fmt_tick, legend_line, pad_linear, same_len, titled_chart,
};

/// One mode over the frequencies where it exists.
#[derive(Debug, Clone, Copy)]
pub struct ModeCurve<'a> {
    /// Legend label, e.g. `"mode 0 (fundamental)"`.
    pub label: &'a str,
    /// Frequencies, Hz.
    pub freq_hz: &'a [f64],
    /// Phase velocity at each frequency, m/s.
    pub phase_velocity_m_s: &'a [f64],
}

/// A horizontal reference line (a wave speed of one layer).
#[derive(Debug, Clone, Copy)]
pub struct SpeedLine<'a> {
    /// Legend label, e.g. `"Rayleigh speed of the top layer"`.
    pub label: &'a str,
    /// The speed, m/s.
    pub speed_m_s: f64,
}

/// Dispersion curves (phase velocity in m/s against frequency in Hz): one
/// colour per mode, lines with markers; dashed grey reference speeds.
pub fn dispersion_curves(
    path: &Path,
    title: &str,
    modes: &[ModeCurve<'_>],
    lines: &[SpeedLine<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    for m in modes {
        same_len(
            &format!("frequencies and phase velocities of '{}'", m.label),
            m.freq_hz.len(),
            m.phase_velocity_m_s.len(),
        )?;
    }
    let fr = finite_range(modes.iter().flat_map(|m| m.freq_hz.iter()), true)
        .ok_or_else(|| PlotError::NoData(title.into()))?;
    let cr = finite_range(
        modes
            .iter()
            .flat_map(|m| m.phase_velocity_m_s.iter())
            .chain(lines.iter().map(|l| &l.speed_m_s)),
        true,
    )
    .ok_or_else(|| PlotError::NoData(title.into()))?;
    let (c0, c1) = pad_linear(cr, 0.05);
    let c0 = c0.max(0.0);
    let (f0, f1) = (0.0, fr.1 * 1.02);

    let root = canvas(path, (1000, 700))?;
    let mut chart = titled_chart(&root, title, 24, 80)
        .build_cartesian_2d(f0..f1, c0..c1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("frequency f (Hz)")
        .y_desc("phase velocity c (m/s)")
        .x_label_formatter(&fmt_tick)
        .y_label_formatter(&fmt_tick)
        .label_style((FAMILY, 15))
        .axis_desc_style((FAMILY, 17))
        .draw()
        .map_err(draw_err)?;
    let grey = RGBColor(110, 110, 110);
    for (i, l) in lines.iter().enumerate() {
        if !l.speed_m_s.is_finite() {
            continue;
        }
        // Dashes as short segments.
        let n = 60;
        let step = (f1 - f0) / n as f64;
        let c = l.speed_m_s;
        let style = if i % 2 == 0 {
            grey.stroke_width(1)
        } else {
            BLACK.mix(0.5).stroke_width(1)
        };
        chart
            .draw_series((0..n).step_by(2).map(move |k| {
                let a = f0 + k as f64 * step;
                PathElement::new(vec![(a, c), (a + step, c)], style)
            }))
            .map_err(draw_err)?
            .label(format!("{} ({:.0} m/s)", l.label, c))
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
    }
    for (i, m) in modes.iter().enumerate() {
        let col = colour(i);
        let pts: Vec<(f64, f64)> = finite_pairs(m.freq_hz, m.phase_velocity_m_s).collect();
        legend_line(&mut chart, pts.clone(), col, 2, m.label)?;
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 2, col.filled())))
            .map_err(draw_err)?;
    }
    draw_legend(&mut chart, 14, SeriesLabelPosition::LowerLeft)?;
    root.present().map_err(draw_err)?;
    Ok(())
}
