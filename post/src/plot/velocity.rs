//! Velocity time histories, one panel per receiver.

use std::path::Path;

use plotters::prelude::*;

use super::common::{
    FAMILY, PlotError, canvas, colour, draw_err, draw_legend, ensure_font, finite_pairs,
    finite_range, legend_line, pad_linear, same_len,
};

/// Velocity components recorded at one surface receiver.
#[derive(Debug, Clone, Copy)]
pub struct ReceiverTrace<'a> {
    /// Distance from the road centre (x), m.
    pub distance_m: f64,
    /// Vertical velocity vz, mm/s, one value per time sample.
    pub vz_mm_s: &'a [f64],
    /// Transverse velocity vx, mm/s, one value per time sample.
    pub vx_mm_s: &'a [f64],
}

/// Velocity time histories: one panel per receiver (stacked, sharing the time
/// axis), vz and vx in mm/s against s.
pub fn velocity_histories(
    path: &Path,
    title: &str,
    time_s: &[f64],
    receivers: &[ReceiverTrace<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    if receivers.is_empty() {
        return Err(PlotError::NoData(title.into()));
    }
    for r in receivers {
        let what = format!("time and vz at x = {} m", r.distance_m);
        same_len(&what, time_s.len(), r.vz_mm_s.len())?;
        let what = format!("time and vx at x = {} m", r.distance_m);
        same_len(&what, time_s.len(), r.vx_mm_s.len())?;
    }
    let xr = finite_range(time_s, false).ok_or_else(|| PlotError::NoData(title.into()))?;
    let (x0, x1) = pad_linear(xr, 0.0);

    let panel_h = 220u32;
    let height = 60 + panel_h * receivers.len() as u32;
    let root = canvas(path, (1000, height))?;
    let root = root.titled(title, (FAMILY, 26)).map_err(draw_err)?;
    let panels = root.split_evenly((receivers.len(), 1));
    let last = receivers.len() - 1;
    for (p, (area, r)) in panels.iter().zip(receivers).enumerate() {
        let amp = finite_range(r.vz_mm_s.iter().chain(r.vx_mm_s), false)
            .map(|(lo, hi)| lo.abs().max(hi.abs()))
            .filter(|a| *a > 0.0)
            .unwrap_or(1.0)
            * 1.1;
        let mut chart = ChartBuilder::on(area)
            .caption(format!("receiver at x = {} m", r.distance_m), (FAMILY, 18))
            .margin(8)
            .x_label_area_size(if p == last { 45 } else { 25 })
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, -amp..amp)
            .map_err(draw_err)?;
        let mut mesh = chart.configure_mesh();
        mesh.y_desc("velocity (mm/s)")
            .label_style((FAMILY, 14))
            .axis_desc_style((FAMILY, 15));
        if p == last {
            mesh.x_desc("time t (s)");
        }
        mesh.draw().map_err(draw_err)?;
        for (j, (name, v)) in [("vz (vertical)", r.vz_mm_s), ("vx (transverse)", r.vx_mm_s)]
            .into_iter()
            .enumerate()
        {
            legend_line(&mut chart, finite_pairs(time_s, v), colour(j), 1, name)?;
        }
        draw_legend(&mut chart, 13, SeriesLabelPosition::UpperRight)?;
    }
    root.present().map_err(draw_err)?;
    Ok(())
}
