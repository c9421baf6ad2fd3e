//! Colour map of a 2D field on (x, y) with outlines and a colour bar.

use std::path::Path;

use plotters::prelude::*;

use super::common::{
    FAMILY, PlotError, canvas, colormap, colormap_diverging, colour, draw_err, ensure_font,
    finite_range,
};

/// A field sampled on a rectilinear grid: `values[j * x_m.len() + i]` is the
/// value at `(x_m[i], y_m[j])`. The grid coordinates must be increasing.
#[derive(Debug, Clone, Copy)]
pub struct FieldMap<'a> {
    /// Grid x coordinates (transverse, distance from road centre), m.
    pub x_m: &'a [f64],
    /// Grid y coordinates (along the road), m.
    pub y_m: &'a [f64],
    /// Values, row-major in y (length `x_m.len() * y_m.len()`); NaN cells are
    /// left blank.
    pub values: &'a [f64],
    /// Colour-bar label with unit, e.g. `"peak vz (mm/s)"`.
    pub value_label: &'a str,
    /// A signed field: drawn with a diverging palette on a range symmetric
    /// about zero (white = 0); otherwise viridis over the data range.
    pub signed: bool,
}

/// A rectangle outline drawn over the map (road strip, obstacle, ...).
#[derive(Debug, Clone, Copy)]
pub struct Outline<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Lower x edge, m.
    pub x0_m: f64,
    /// Upper x edge, m.
    pub x1_m: f64,
    /// Lower y edge, m.
    pub y0_m: f64,
    /// Upper y edge, m.
    pub y1_m: f64,
}

/// Cell edges around grid points: midpoints, extended by half a spacing.
fn edges(c: &[f64]) -> Vec<f64> {
    let n = c.len();
    if n == 1 {
        return vec![c[0] - 0.5, c[0] + 0.5];
    }
    let mut e = Vec::with_capacity(n + 1);
    e.push(c[0] - 0.5 * (c[1] - c[0]));
    for w in c.windows(2) {
        e.push(0.5 * (w[0] + w[1]));
    }
    e.push(c[n - 1] + 0.5 * (c[n - 1] - c[n - 2]));
    e
}

/// Draws `field` as a colour map (x across, y up; equal-size plot, not equal
/// aspect) with a colour bar, and `outlines` as labelled rectangles. Usable for
/// snapshots of a field at one time as well as for peak maps.
pub fn field_map(
    path: &Path,
    title: &str,
    field: &FieldMap<'_>,
    outlines: &[Outline<'_>],
) -> Result<(), PlotError> {
    ensure_font()?;
    let (nx, ny) = (field.x_m.len(), field.y_m.len());
    let (vmin, vmax) = value_range(title, field)?;
    let palette = if field.signed {
        colormap_diverging
    } else {
        colormap
    };
    let span = if vmax > vmin { vmax - vmin } else { 1.0 };
    let (ex, ey) = (edges(field.x_m), edges(field.y_m));
    let (x0, x1) = (ex[0], ex[nx]);
    let (y0, y1) = (ey[0], ey[ny]);

    let root = canvas(path, (1100, 750))?;
    let root = root.titled(title, (FAMILY, 26)).map_err(draw_err)?;
    let (main, bar) = root.split_horizontally(950);

    let mut chart = ChartBuilder::on(&main)
        .margin(15)
        .x_label_area_size(50)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc("x, distance from road centre (m)")
        .y_desc("y, along the road (m)")
        .label_style((FAMILY, 16))
        .axis_desc_style((FAMILY, 18))
        .draw()
        .map_err(draw_err)?;
    let cells = (0..ny)
        .flat_map(|j| (0..nx).map(move |i| (i, j)))
        .filter_map(|(i, j)| {
            let v = field.values[j * nx + i];
            v.is_finite().then(|| {
                Rectangle::new(
                    [(ex[i], ey[j]), (ex[i + 1], ey[j + 1])],
                    palette((v - vmin) / span).filled(),
                )
            })
        });
    chart.draw_series(cells).map_err(draw_err)?;
    let finite = |o: &&Outline<'_>| {
        [o.x0_m, o.x1_m, o.y0_m, o.y1_m]
            .iter()
            .all(|v| v.is_finite())
    };
    for (k, o) in outlines.iter().filter(finite).enumerate() {
        // Outline colours from the end of the palette to contrast viridis.
        // (White would vanish on the diverging palette's zero.)
        let first = if field.signed {
            RGBColor(0, 0, 0)
        } else {
            RGBColor(255, 255, 255)
        };
        let c = [first, RGBColor(255, 0, 0), colour(1), colour(6)][k % 4];
        chart
            .draw_series(std::iter::once(Rectangle::new(
                [(o.x0_m, o.y0_m), (o.x1_m, o.y1_m)],
                c.stroke_width(3),
            )))
            .map_err(draw_err)?
            .label(o.label)
            .legend(move |(x, y)| Rectangle::new([(x, y - 6), (x + 20, y + 6)], c.stroke_width(3)));
    }
    if !outlines.is_empty() {
        chart
            .configure_series_labels()
            .label_font((FAMILY, 15))
            .background_style(RGBColor(200, 200, 200).mix(0.9))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(draw_err)?;
    }

    colour_bar(&bar, field.value_label, (vmin, vmax), palette)?;
    root.present().map_err(draw_err)?;
    Ok(())
}

/// The plotted value range of `field`, checked: a grid of at least one
/// node, as many values as nodes, finite increasing coordinates, a finite
/// value; symmetric about zero for a signed field.
fn value_range(title: &str, field: &FieldMap<'_>) -> Result<(f64, f64), PlotError> {
    let (nx, ny) = (field.x_m.len(), field.y_m.len());
    if nx == 0 || ny == 0 {
        return Err(PlotError::NoData(title.into()));
    }
    super::common::same_len("grid size and values", nx * ny, field.values.len())?;
    let increasing =
        |c: &[f64]| c.iter().all(|v| v.is_finite()) && c.windows(2).all(|w| w[1] > w[0]);
    if !increasing(field.x_m) || !increasing(field.y_m) {
        return Err(PlotError::Draw(
            "grid coordinates must be finite and increasing".into(),
        ));
    }
    let (vmin, vmax) =
        finite_range(field.values, false).ok_or_else(|| PlotError::NoData(title.into()))?;
    Ok(if field.signed {
        let m = vmin.abs().max(vmax.abs());
        (-m, m)
    } else {
        (vmin, vmax)
    })
}

/// The colour bar of the values `vmin..vmax` in `palette`, labelled
/// `value_label`.
fn colour_bar(
    bar: &DrawingArea<BitMapBackend<'_>, plotters::coord::Shift>,
    value_label: &str,
    (vmin, vmax): (f64, f64),
    palette: fn(f64) -> RGBColor,
) -> Result<(), PlotError> {
    let (b0, b1) = if vmax > vmin {
        (vmin, vmax)
    } else {
        (vmin - 0.5, vmin + 0.5)
    };
    let mut cb = ChartBuilder::on(bar)
        .margin_top(15)
        .margin_bottom(65)
        .margin_right(5)
        .y_label_area_size(70)
        .build_cartesian_2d(0.0..1.0, b0..b1)
        .map_err(draw_err)?;
    cb.configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_desc(value_label)
        .label_style((FAMILY, 14))
        .axis_desc_style((FAMILY, 16))
        .draw()
        .map_err(draw_err)?;
    let steps = 128;
    cb.draw_series((0..steps).map(|s| {
        let lo = b0 + (b1 - b0) * s as f64 / steps as f64;
        let hi = b0 + (b1 - b0) * (s + 1) as f64 / steps as f64;
        let t = (s as f64 + 0.5) / steps as f64;
        Rectangle::new([(0.0, lo), (1.0, hi)], palette(t).filled())
    }))
    .map_err(draw_err)?;
    Ok(())
}
