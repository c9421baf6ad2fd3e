//! The plots of a pass and the run's PPV against distance.

use super::*;

/// What the plots of one pass are drawn from.
pub(super) struct PassPlots<'a> {
    pub(super) pdir: &'a Path,
    pub(super) name: &'a str,
    pub(super) config: &'a ScenarioRecord,
    pub(super) p: &'a PassSummary,
    pub(super) rec: &'a Receivers,
    pub(super) axles: &'a Axles,
    pub(super) surface: &'a [&'a ReceiverPpv],
    pub(super) vz_levels: &'a [(String, Vec<f64>)],
    pub(super) class: Option<BuildingClass>,
    pub(super) line: Option<u64>,
}

/// The plots drawn: (file name, Ok or why it was not drawn).
pub(super) type Drawn = Vec<(String, Result<(), plot::PlotError>)>;

impl PassPlots<'_> {
    /// Draws every plot of the pass; one that fails is a warning.
    pub(super) fn draw(&self, written: &mut Vec<PathBuf>) -> Drawn {
        let pdir = self.pdir;
        let mut plots: Drawn = Vec::new();
        let mut draw = |file: &str, r: Result<(), plot::PlotError>| match r {
            Ok(()) => {
                written.push(pdir.join(file));
                plots.push((file.to_string(), Ok(())));
            }
            Err(e) => {
                eprintln!("warning: {}: {e}", pdir.join(file).display());
                plots.push((file.to_string(), Err(e)));
            }
        };
        if !self.axles.list.is_empty() {
            draw("axle_loads.png", self.axle_loads());
            draw("axle_load_spectrum.png", self.axle_spectra());
        }
        draw("velocities.png", self.velocities());
        draw("third_octaves.png", self.third_octaves());
        // The layered engine writes no surface_peaks.csv.
        if pdir.join(crate::io::surface_peaks::FILE).exists() {
            draw(
                "surface_peaks.png",
                surface_peaks_plot(pdir, self.name, self.config),
            );
        }
        // Snapshots are optional (`[output] snapshots = 0`, the layered
        // engine, or a run made before they existed): no file, no plots.
        if pdir.join("surface_snapshots.csv").exists() {
            match snapshot_plots(pdir, self.name, self.config) {
                Ok(list) => {
                    for (file, r) in list {
                        draw(&file, r);
                    }
                }
                Err(e) => draw("surface_vz_snapshots", Err(e)),
            }
        }
        plots
    }

    pub(super) fn axle_loads(&self) -> Result<(), plot::PlotError> {
        let loads: Vec<plot::AxleLoad<'_>> = self
            .axles
            .list
            .iter()
            .map(|a| plot::AxleLoad {
                label: &a.label,
                load_kn: &a.load_kn,
                static_kn: a.static_kn,
            })
            .collect();
        plot::axle_load_history(
            &self.pdir.join("axle_loads.png"),
            &format!("{}: axle loads", self.name),
            &self.axles.time_s,
            &loads,
        )
    }

    /// The dynamic axle loads' spectra up to 1.5 times the highest
    /// vehicle mode or twice the soil's f_max, with the modes marked.
    pub(super) fn axle_spectra(&self) -> Result<(), plot::PlotError> {
        let f_max_soil = self
            .config
            .soil
            .as_ref()
            .and_then(|s| s.f_max_hz)
            .unwrap_or(25.0);
        let mut marker_labels = Vec::new();
        for v in &self.p.vehicles {
            for (i, &fz) in v.undamped_hz.iter().flatten().enumerate() {
                marker_labels.push((format!("{} f{}", v.name, i + 1), fz));
            }
        }
        let f_plot = marker_labels
            .iter()
            .map(|m| 1.5 * m.1)
            .fold(2.0 * f_max_soil, f64::max);
        let specs: Vec<plot::AxleSpectrum<'_>> = self
            .axles
            .list
            .iter()
            .filter_map(|a| {
                let s = a.spectrum.as_ref()?;
                let n = s.freq_hz.iter().take_while(|&&x| x <= f_plot).count();
                Some(plot::AxleSpectrum {
                    label: &a.label,
                    freq_hz: &s.freq_hz[..n],
                    amplitude_kn: &s.amplitude[..n],
                })
            })
            .collect();
        let markers: Vec<plot::Marker<'_>> = marker_labels
            .iter()
            .map(|(l, fz)| plot::Marker {
                label: l,
                f_hz: *fz,
            })
            .collect();
        plot::axle_load_spectrum(
            &self.pdir.join("axle_load_spectrum.png"),
            &format!("{}: spectrum of the dynamic axle loads (Hann)", self.name),
            &specs,
            &markers,
        )
    }

    pub(super) fn velocities(&self) -> Result<(), plot::PlotError> {
        let traces: Vec<plot::ReceiverTrace<'_>> = self
            .surface
            .iter()
            .filter_map(|r| {
                Some(plot::ReceiverTrace {
                    distance_m: r.x_m,
                    vz_mm_s: self.rec.component(&r.name, "z")?,
                    vx_mm_s: self.rec.component(&r.name, "x")?,
                })
            })
            .collect();
        plot::velocity_histories(
            &self.pdir.join("velocities.png"),
            &format!("{}: surface velocities", self.name),
            self.rec.time_s(),
            &traces,
        )
    }

    /// The vz levels of every receiver, with the DIN 4150-3 line of the
    /// class (as a level) when one is configured.
    pub(super) fn third_octaves(&self) -> Result<(), plot::PlotError> {
        let centres: Vec<f64> = analysis::third_octave_bands_1_to_80_hz()
            .iter()
            .map(|b| b.centre_hz)
            .collect();
        let curves: Vec<plot::LevelCurve<'_>> = self
            .vz_levels
            .iter()
            .map(|(l, v)| plot::LevelCurve {
                label: l,
                values: v,
            })
            .collect();
        let din_db: Option<(String, Vec<f64>)> = self.class.map(|c| {
            (
                format!("DIN 4150-3 line {} (as level)", self.line.unwrap_or(0)),
                analysis::din4150_3_curve_mm_s(c, &centres)
                    .iter()
                    .map(|v| 20.0 * (v / MM_PER_M / V_REF_M_S).log10())
                    .collect(),
            )
        });
        let din_curve = din_db.as_ref().map(|(l, v)| plot::LevelCurve {
            label: l,
            values: v,
        });
        plot::third_octave_plot(
            &self.pdir.join("third_octaves.png"),
            &format!("{}: one-third-octave levels of vz", self.name),
            &centres,
            "velocity level L_v (dB re 1e-9 m/s)",
            &curves,
            din_curve.as_ref(),
        )
    }
}

/// Sorted distinct values.
pub(super) fn distinct(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
}

/// A field on the surface grid read from columns of a CSV table.
pub(super) struct SurfaceGrid {
    pub(super) x_m: Vec<f64>,
    pub(super) y_m: Vec<f64>,
    /// Row-major in y; NaN where the table has no row.
    pub(super) values: Vec<f64>,
}

impl SurfaceGrid {
    /// The grid of the rows `rows` of `x`, `y`, `v`.
    pub(super) fn from_rows(x: &[f64], y: &[f64], v: &[f64], rows: std::ops::Range<usize>) -> Self {
        let xs = distinct(&x[rows.clone()]);
        let ys = distinct(&y[rows.clone()]);
        let mut values = vec![f64::NAN; xs.len() * ys.len()];
        for r in rows {
            if let (Ok(i), Ok(j)) = (
                xs.binary_search_by(|a| a.total_cmp(&x[r])),
                ys.binary_search_by(|a| a.total_cmp(&y[r])),
            ) {
                values[j * xs.len() + i] = v[r];
            }
        }
        SurfaceGrid {
            x_m: xs,
            y_m: ys,
            values,
        }
    }

    /// Draws the grid as a map with the road and the obstacles outlined.
    #[allow(clippy::too_many_arguments)]
    pub(super) fn draw(
        &self,
        path: &Path,
        pass: &str,
        title: &str,
        value_label: &str,
        signed: bool,
        config: &ScenarioRecord,
    ) -> Result<(), plot::PlotError> {
        let (xs, ys) = (&self.x_m, &self.y_m);
        let (Some(&xmin), Some(&xmax), Some(&ymin), Some(&ymax)) =
            (xs.first(), xs.last(), ys.first(), ys.last())
        else {
            return Err(plot::PlotError::NoData(title.into()));
        };
        // Grid edges (half a spacing beyond the outer points).
        let edge = |c: &[f64], lo: f64, hi: f64| match c {
            [a, b, .., y, z] => (lo - (b - a) / 2.0, hi + (z - y) / 2.0),
            _ => (lo, hi),
        };
        let (xmin, xmax) = edge(xs, xmin, xmax);
        let (ymin, ymax) = edge(ys, ymin, ymax);
        let rects = road_outlines(config, pass, (xmin, xmax), (ymin, ymax));
        let outlines: Vec<plot::Outline<'_>> = rects
            .iter()
            .map(|(l, x0, x1, y0, y1)| plot::Outline {
                label: l,
                x0_m: *x0,
                x1_m: *x1,
                y0_m: *y0,
                y1_m: *y1,
            })
            .collect();
        plot::field_map(
            path,
            title,
            &plot::FieldMap {
                x_m: xs,
                y_m: ys,
                values: &self.values,
                value_label,
                signed,
            },
            &outlines,
        )
    }
}

/// The road strip and each obstacle as (label, x0, x1, y0, y1) in m,
/// clipped to the map's x range, from the run's configuration (as in the
/// summary) of `pass`.
pub(super) fn road_outlines(
    config: &ScenarioRecord,
    pass: &str,
    (xmin, xmax): (f64, f64),
    (ymin, ymax): (f64, f64),
) -> Vec<(String, f64, f64, f64, f64)> {
    let half = config
        .soil
        .as_ref()
        .and_then(|s| s.pavement.as_ref()?.width_m)
        .map(|w| w / 2.0);
    let mut rects = Vec::new();
    let Some(h) = half else {
        return rects;
    };
    let (x0, x1) = ((-h).max(xmin), h.min(xmax));
    if x1 <= x0 {
        return rects;
    }
    rects.push((format!("road |x| <= {h} m"), x0, x1, ymin, ymax));
    for (k, o) in config.road_of(pass).obstacles.iter().enumerate() {
        let Some((s0, s1)) = o.analytic_extent_m() else {
            continue;
        };
        rects.push((
            format!("obstacle {} ({})", k + 1, o.kind().name()),
            x0,
            x1,
            s0,
            s1,
        ));
    }
    rects
}

pub(super) fn surface_peaks_plot(
    pdir: &Path,
    name: &str,
    config: &ScenarioRecord,
) -> Result<(), plot::PlotError> {
    let path = pdir.join(crate::io::surface_peaks::FILE);
    let t = Table::read(&path).map_err(|e| plot::PlotError::Draw(e.to_string()))?;
    let (Some(x), Some(y), Some(v)) = (t.col("x_m"), t.col("y_m"), t.col("peak_speed_mm_s")) else {
        return Err(plot::PlotError::Draw(format!(
            "{}: needs columns x_m, y_m, peak_speed_mm_s",
            path.display()
        )));
    };
    SurfaceGrid::from_rows(x, y, v, 0..t.rows()).draw(
        &pdir.join("surface_peaks.png"),
        name,
        &format!("{name}: peak surface speed"),
        "peak speed |v| (mm/s)",
        false,
        config,
    )
}

/// `surface_vz_NNN.png`, one per snapshot of `surface_snapshots.csv`: the
/// file names with each drawing's result.
#[allow(clippy::type_complexity)]
pub(super) fn snapshot_plots(
    pdir: &Path,
    name: &str,
    config: &ScenarioRecord,
) -> Result<Vec<(String, Result<(), plot::PlotError>)>, plot::PlotError> {
    let path = pdir.join("surface_snapshots.csv");
    let t = Table::read(&path).map_err(|e| plot::PlotError::Draw(e.to_string()))?;
    let (Some(k), Some(time), Some(x), Some(y), Some(v)) = (
        t.col("snapshot"),
        t.col("time_s"),
        t.col("x_m"),
        t.col("y_m"),
        t.col("vz_mm_s"),
    ) else {
        return Err(plot::PlotError::Draw(format!(
            "{}: needs columns snapshot, time_s, x_m, y_m, vz_mm_s",
            path.display()
        )));
    };
    let mut out = Vec::new();
    let mut r0 = 0;
    while r0 < t.rows() {
        let r1 = (r0..t.rows()).find(|&r| k[r] != k[r0]).unwrap_or(t.rows());
        let file = format!("surface_vz_{:03}.png", k[r0] as usize);
        let drawn = SurfaceGrid::from_rows(x, y, v, r0..r1).draw(
            &pdir.join(&file),
            name,
            &format!("{name}: surface vz at t = {:.3} s", time[r0]),
            "vz, positive up (mm/s)",
            true,
            config,
        );
        out.push((file, drawn));
        r0 = r1;
    }
    Ok(out)
}

/// `DIR/ppv_vs_distance.png`: vz PPV of the surface receivers per pass with
/// the exponential fit. Returns why it was not drawn, if it was not.
pub(crate) fn ppv_vs_distance_plot(
    dir: &Path,
    scenario: &str,
    passes: &[PassReport],
    written: &mut Vec<PathBuf>,
) -> Option<String> {
    let series: Vec<plot::PpvSeries<'_>> = passes
        .iter()
        .map(|p| plot::PpvSeries {
            label: &p.name,
            x_m: &p.surface_x_m,
            ppv_mm_s: &p.surface_ppv[2],
            fit: match &p.fits[2] {
                CompFit::Fitted { exp: Ok(e), .. } => Some(plot::ExpCurve {
                    a_per_m: e.a,
                    b: e.b,
                }),
                _ => None,
            },
        })
        .collect();
    let path = dir.join("ppv_vs_distance.png");
    let title = format!("{scenario}: PPV vz against distance");
    match plot::ppv_vs_distance(&path, &title, &series) {
        Ok(()) => {
            written.push(path);
            None
        }
        Err(e) => {
            eprintln!("warning: {}: {e}", path.display());
            Some(e.to_string())
        }
    }
}
