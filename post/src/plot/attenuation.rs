//! PPV against distance on semilog axes (PPV logarithmic, distance linear),
//! where the exponential attenuation fit ln V = aX + b is a straight line,
//! as in the seed paper.

use std::path::Path;

use plotters::prelude::*;
use plotters::style::text_anchor;

use super::common::{
    FAMILY, PlotError, canvas, colour, draw_err, draw_legend, ensure_font, finite_range,
    fmt_log10_tick, fmt_tick, pad_linear, pad_log, round_log_ticks, same_len, titled_chart,
};

/// An exponential attenuation curve `ln(PPV) = a X + b` (PPV in mm/s, X in m).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ExpCurve {
    /// Slope, 1/m.
    pub a_per_m: f64,
    /// Intercept, ln(mm/s).
    pub b: f64,
}

/// PPV against distance for one pass (e.g. one speed of a sweep).
#[derive(Debug, Clone, Copy)]
pub struct PpvSeries<'a> {
    /// Legend label, e.g. `"30 km/h"`.
    pub label: &'a str,
    /// Receiver distances from the road centre, m (> 0 for the log axis).
    pub x_m: &'a [f64],
    /// PPV at each distance, mm/s (> 0 for the log axis).
    pub ppv_mm_s: &'a [f64],
    /// Fitted curve drawn over the distance range, if any.
    pub fit: Option<ExpCurve>,
}

/// PPV (mm/s, log axis) against distance (m, linear axis); one colour per
/// pass: markers for the data, a straight line for the exponential fit.
/// (PPV is drawn in log10 coordinates with round ticks, 1, 2, 5 per decade.)
pub fn ppv_vs_distance(
    path: &Path,
    title: &str,
    passes: &[PpvSeries<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    for p in passes {
        same_len(
            &format!("distances and PPV of '{}'", p.label),
            p.x_m.len(),
            p.ppv_mm_s.len(),
        )?;
    }
    let xr = finite_range(passes.iter().flat_map(|p| p.x_m.iter()), true)
        .ok_or_else(|| PlotError::NoData(title.into()))?;
    let fit_vals: Vec<f64> = passes
        .iter()
        .filter_map(|p| p.fit)
        .flat_map(|c| [xr.0, xr.1].map(|x| (c.a_per_m * x + c.b).exp()))
        .collect();
    let yr = finite_range(
        passes
            .iter()
            .flat_map(|p| p.ppv_mm_s.iter())
            .chain(&fit_vals),
        true,
    )
    .ok_or_else(|| PlotError::NoData(title.into()))?;
    let (x0, x1) = pad_linear(xr, 0.08);
    let (y0, y1) = pad_log(yr, 1.4);
    let y_ticks: Vec<f64> = round_log_ticks(y0, y1)
        .into_iter()
        .map(f64::log10)
        .collect();

    let root = canvas(path, (1000, 650))?;
    let mut chart = titled_chart(&root, title, 26, 80)
        .build_cartesian_2d(x0..x1, y0.log10()..y1.log10())
        .map_err(draw_err)?;
    // The PPV axis gets its round ticks drawn by hand: plotters places log10
    // ticks at round log10 values (labels 6.3, 7.9, 13), and its
    // key-point decorator has no label formatter.
    chart
        .configure_mesh()
        .x_desc("distance from road centre x (m)")
        .y_desc("PPV (mm/s)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .x_labels(12)
        .y_labels(0)
        .x_label_formatter(&fmt_tick)
        .draw()
        .map_err(draw_err)?;
    let grid = RGBColor(220, 220, 220);
    let label_style = TextStyle::from((FAMILY, 16).into_font()).pos(text_anchor::Pos::new(
        text_anchor::HPos::Right,
        text_anchor::VPos::Center,
    ));
    for &t in &y_ticks {
        chart
            .draw_series(LineSeries::new([(x0, t), (x1, t)], grid.stroke_width(1)))
            .map_err(draw_err)?;
        let (px, py) = chart.backend_coord(&(x0, t));
        root.draw(&Text::new(
            fmt_log10_tick(&t),
            (px - 8, py),
            label_style.clone(),
        ))
        .map_err(draw_err)?;
    }
    for (i, p) in passes.iter().enumerate() {
        let c = colour(i);
        let pts: Vec<(f64, f64)> = p
            .x_m
            .iter()
            .zip(p.ppv_mm_s)
            .filter(|(x, v)| x.is_finite() && v.is_finite() && **x > 0.0 && **v > 0.0)
            .map(|(x, v)| (*x, v.log10()))
            .collect();
        chart
            .draw_series(pts.iter().map(|&pt| Circle::new(pt, 5, c.filled())))
            .map_err(draw_err)?
            .label(p.label)
            .legend(move |(x, y)| Circle::new((x + 10, y), 5, c.filled()));
        if let Some(f) = p.fit.filter(|f| f.a_per_m.is_finite() && f.b.is_finite()) {
            let n = 60;
            // A straight line on these axes; drawn from points all the same.
            let curve = (0..=n).map(|k| {
                let x = xr.0 + (xr.1 - xr.0) * k as f64 / n as f64;
                (x, (f.a_per_m * x + f.b) / std::f64::consts::LN_10)
            });
            chart
                .draw_series(LineSeries::new(curve, c.stroke_width(2)))
                .map_err(draw_err)?
                .label(format!(
                    "{} fit: ln PPV = {:.4} x {} {:.3}",
                    p.label,
                    f.a_per_m,
                    if f.b < 0.0 { '-' } else { '+' },
                    f.b.abs()
                ))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2))
                });
        }
    }
    draw_legend(&mut chart, 14, SeriesLabelPosition::UpperRight)?;
    root.present().map_err(draw_err)?;
    Ok(())
}
