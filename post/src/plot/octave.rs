//! One-third-octave levels per receiver against an assessment curve.

use std::path::Path;

use plotters::prelude::*;

use super::common::{
    FAMILY, PlotError, canvas, colour, draw_err, draw_legend, ensure_font, finite_range, fmt_tick,
    legend_line, pad_linear, same_len, titled_chart,
};

/// Band values of one receiver (or the assessment curve).
#[derive(Debug, Clone, Copy)]
pub struct LevelCurve<'a> {
    /// Legend label, e.g. `"x = 8 m"` or `"assessment curve"`.
    pub label: &'a str,
    /// One value per band (unit given by the plot's `value_label`); NaN and
    /// infinite values (empty bands) are skipped.
    pub values: &'a [f64],
}

/// One-third-octave band values per receiver (markers and lines) against an
/// assessment curve (dashed, black), over band centre frequencies on a log
/// axis. `value_label` names the quantity with unit, e.g.
/// `"velocity level L_v (dB re 1e-9 m/s)"` or `"band RMS velocity (mm/s)"`.
pub fn third_octave_plot(
    path: &Path,
    title: &str,
    band_centres_hz: &[f64],
    value_label: &str,
    receivers: &[LevelCurve<'_>],
    assessment: Option<&LevelCurve<'_>>,
) -> Result<(), PlotError> {
    ensure_font()?;
    for r in receivers.iter().chain(assessment) {
        same_len(
            &format!("bands and values of '{}'", r.label),
            band_centres_hz.len(),
            r.values.len(),
        )?;
    }
    let fr = finite_range(band_centres_hz, true).ok_or_else(|| PlotError::NoData(title.into()))?;
    let yr = finite_range(
        receivers
            .iter()
            .chain(assessment)
            .flat_map(|r| r.values.iter()),
        false,
    )
    .ok_or_else(|| PlotError::NoData(title.into()))?;
    // Half a third-octave beyond the outer bands.
    let g = 10f64.powf(1.0 / 20.0);
    let (x0, x1) = (fr.0 / g, fr.1 * g);
    let (y0, y1) = pad_linear(yr, 0.1);

    let root = canvas(path, (1000, 620))?;
    let mut chart = titled_chart(&root, title, 26, 80)
        .build_cartesian_2d((x0..x1).log_scale(), y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("one-third-octave band centre frequency (Hz)")
        .y_desc(value_label)
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .x_label_formatter(&fmt_tick)
        .draw()
        .map_err(draw_err)?;
    let points = |v: &[f64]| -> Vec<(f64, f64)> {
        band_centres_hz
            .iter()
            .zip(v)
            .filter(|(f, v)| f.is_finite() && **f > 0.0 && v.is_finite())
            .map(|(f, v)| (*f, *v))
            .collect()
    };
    for (i, r) in receivers.iter().enumerate() {
        let c = colour(i);
        let pts = points(r.values);
        legend_line(&mut chart, pts.clone(), c, 2, r.label)?;
        chart
            .draw_series(pts.into_iter().map(|p| Circle::new(p, 4, c.filled())))
            .map_err(draw_err)?;
    }
    if let Some(a) = assessment {
        chart
            .draw_series(DashedLineSeries::new(
                points(a.values),
                10,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(draw_err)?
            .label(a.label)
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK.stroke_width(2)));
    }
    draw_legend(&mut chart, 15, SeriesLabelPosition::LowerRight)?;
    root.present().map_err(draw_err)?;
    Ok(())
}
