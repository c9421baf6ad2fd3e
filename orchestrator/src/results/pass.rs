//! The result files of one pass.

use super::summary::{PassSummary, RunSummary};
use super::{ResultsError, Table, TableProblem, text, write_text};
use crate::analysis::octave::{BAND_DESCRIPTION, V_REF_M_S};
use crate::analysis::{
    self, AssessError, Assessment, BuildingClass, ExpFit, FitError, MM_PER_M, PowerFit, Window,
};
use crate::plot;
use serde_json::{Value, json};
use std::fmt::Write as _;
use std::path::{Path, PathBuf};

/// Velocity components, in file order.
pub(crate) const COMPONENTS: [&str; 3] = ["x", "y", "z"];

/// Peaks and dominant frequencies of one receiver.
#[derive(Debug, Clone)]
pub(crate) struct ReceiverPpv {
    pub name: String,
    pub x_m: f64,
    pub y_m: f64,
    pub depth_m: f64,
    pub ppv_mm_s: [f64; 3],
    pub t_peak_s: [f64; 3],
    pub vector_mm_s: f64,
    pub t_vector_s: f64,
    pub f_dom_hz: [f64; 3],
}

/// Distinct surface receiver distances an attenuation fit needs: two
/// points determine both laws' two parameters exactly, so only a third
/// point tests the law.
pub const MIN_FIT_DISTANCES: usize = 3;

/// Attenuation fits of one component.
#[derive(Debug, Clone)]
pub(crate) enum CompFit {
    /// Fewer than [`MIN_FIT_DISTANCES`] distinct surface distances (reason).
    Skipped(String),
    /// The two fits (or why each failed).
    Fitted {
        exp: Result<ExpFit, FitError>,
        pow: Result<PowerFit, FitError>,
    },
}

/// The assessment of one receiver.
#[derive(Debug, Clone)]
pub(crate) struct ReceiverAssessment {
    pub receiver: String,
    pub component: &'static str,
    pub result: Result<Assessment, AssessError>,
}

/// Everything the report needs of one pass.
#[derive(Debug, Clone)]
pub(crate) struct PassResult {
    pub name: String,
    pub receivers: Vec<ReceiverPpv>,
    pub surface_x_m: Vec<f64>,
    pub surface_ppv: [Vec<f64>; 3],
    pub fits: [CompFit; 3],
    pub class: Option<BuildingClass>,
    pub user_limit_mm_s: Option<f64>,
    pub assessment_note: Option<String>,
    pub assessments: Vec<ReceiverAssessment>,
    /// (file name, Ok or why it was not drawn).
    pub plots: Vec<(String, Result<(), plot::PlotError>)>,
}

/// Shortest round-trip text of `v` (negative zero written as 0).
fn f(v: f64) -> String {
    format!("{}", v + 0.0)
}

/// Builds the files of pass `p` in `dir/<pass>/`.
pub(crate) fn process(
    dir: &Path,
    summary: &RunSummary,
    p: &PassSummary,
    written: &mut Vec<PathBuf>,
) -> Result<PassResult, ResultsError> {
    let config = &summary.configuration;
    let name = p.name.clone();
    let pdir = dir.join(&name);
    let rpath = pdir.join("receivers.csv");
    let rec = Table::read(&rpath)?;
    let dt_r = rec.dt(&rpath)?;
    let time_r = rec.cols[0].clone();

    // Peaks.
    let mut receivers = Vec::new();
    for r in &p.receivers {
        let rname = r.name.clone();
        let mut cols: Vec<&[f64]> = Vec::new();
        for c in COMPONENTS {
            let key = format!("{rname}_v{c}_mm_s");
            cols.push(
                rec.col(&key)
                    .ok_or_else(|| ResultsError::table(&rpath, TableProblem::NoColumn(key)))?,
            );
        }
        let ms: Vec<Vec<f64>> = cols
            .iter()
            .map(|c| c.iter().map(|v| v / MM_PER_M).collect())
            .collect();
        let mut ppv = [0.0; 3];
        let mut tp = [0.0; 3];
        let mut fd = [f64::NAN; 3];
        for k in 0..3 {
            let pk = analysis::peak(&ms[k], dt_r).map_err(|e| {
                ResultsError::analysis(&rpath, format!("{rname} v{}", COMPONENTS[k]), e)
            })?;
            ppv[k] = cols[k][pk.index].abs();
            tp[k] = time_r[pk.index];
            fd[k] = analysis::dominant_frequency_hz(cols[k], dt_r).unwrap_or(f64::NAN);
        }
        let pv = analysis::peak_vector_sum(&ms[0], &ms[1], &ms[2], dt_r)
            .map_err(|e| ResultsError::analysis(&rpath, rname.clone(), e))?;
        receivers.push(ReceiverPpv {
            name: rname,
            x_m: r.x_m,
            y_m: r.y_m,
            depth_m: r.depth_m,
            ppv_mm_s: ppv,
            t_peak_s: tp,
            vector_mm_s: pv.value_mm_s,
            t_vector_s: time_r[pv.index],
            f_dom_hz: fd,
        });
    }
    let mut csv = String::from(
        "name,x_m,y_m,ppv_x_mm_s,ppv_y_mm_s,ppv_z_mm_s,ppv_vector_mm_s,t_peak_x_s,t_peak_y_s,\
         t_peak_z_s,t_peak_vector_s,f_dom_x_hz,f_dom_y_hz,f_dom_z_hz\n",
    );
    for r in &receivers {
        let _ = writeln!(
            csv,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            r.name,
            f(r.x_m),
            f(r.y_m),
            f(r.ppv_mm_s[0]),
            f(r.ppv_mm_s[1]),
            f(r.ppv_mm_s[2]),
            f(r.vector_mm_s),
            f(r.t_peak_s[0]),
            f(r.t_peak_s[1]),
            f(r.t_peak_s[2]),
            f(r.t_vector_s),
            f(r.f_dom_hz[0]),
            f(r.f_dom_hz[1]),
            f(r.f_dom_hz[2]),
        );
    }
    write_text(pdir.join("ppv.csv"), &csv, written)?;

    // Attenuation against x_m over the surface receivers.
    let mut surface: Vec<&ReceiverPpv> = receivers
        .iter()
        .filter(|r| r.depth_m.abs() < 1e-9 && r.x_m.is_finite())
        .collect();
    surface.sort_by(|a, b| a.x_m.total_cmp(&b.x_m));
    let surface_x_m: Vec<f64> = surface.iter().map(|r| r.x_m).collect();
    let surface_ppv: [Vec<f64>; 3] =
        std::array::from_fn(|k| surface.iter().map(|r| r.ppv_mm_s[k]).collect());
    let mut distinct = surface_x_m.clone();
    distinct.dedup();
    let fits: [CompFit; 3] = std::array::from_fn(|k| {
        if distinct.len() < MIN_FIT_DISTANCES {
            CompFit::Skipped(format!(
                "{} distinct surface receiver distance(s); an attenuation fit needs at least {MIN_FIT_DISTANCES} (two points fit either law exactly, r² = 1 says nothing)",
                distinct.len()
            ))
        } else {
            CompFit::Fitted {
                exp: analysis::fit_exponential(&surface_x_m, &surface_ppv[k]),
                pow: analysis::fit_power(&surface_x_m, &surface_ppv[k]),
            }
        }
    });
    let mut att = serde_json::Map::new();
    att.insert(
        "description".into(),
        json!("PPV (mm/s) of the surface receivers against X = x_m (m): exponential ln(PPV) = a X + b, power PPV = a_coef X^-n; least squares in log space"),
    );
    att.insert("x_m".into(), json!(surface_x_m));
    att.insert(
        "receivers".into(),
        json!(surface.iter().map(|r| r.name.clone()).collect::<Vec<_>>()),
    );
    for (k, c) in COMPONENTS.iter().enumerate() {
        let v = match &fits[k] {
            CompFit::Skipped(why) => json!({
                "ppv_mm_s": surface_ppv[k],
                "skipped": why,
                "exponential": {"skipped": why},
                "power": {"skipped": why},
            }),
            CompFit::Fitted { exp, pow } => json!({
                "ppv_mm_s": surface_ppv[k],
                "exponential": match exp {
                    Ok(e) => json!({"a": e.a, "b": e.b, "r2": e.r2}),
                    Err(why) => json!({"skipped": why.to_string()}),
                },
                "power": match pow {
                    Ok(p) => json!({"a_coef": p.a_coef, "n": p.n, "r2": p.r2}),
                    Err(why) => json!({"skipped": why.to_string()}),
                },
            }),
        };
        att.insert((*c).into(), v);
    }
    let att_text = serde_json::to_string_pretty(&Value::Object(att))?;
    write_text(pdir.join("attenuation.json"), &(att_text + "\n"), written)?;

    // Spectra of the dynamic axle loads and the receiver components.
    // A pass whose only vehicles are external programs that did not report
    // their axle loads has no axle_loads.csv: no axle spectra, no axle plots.
    let apath = pdir.join("axle_loads.csv");
    let axles = if apath.exists() {
        Some(Table::read(&apath)?)
    } else {
        None
    };
    let dt_a = match &axles {
        Some(t) => t.dt(&apath)?,
        None => 0.0,
    };
    let vehicles = &p.vehicles;
    let mut comments = String::new();
    let mut body = String::from("series,freq_hz,amplitude\n");
    let mut add = |series: &str, sig: &[f64], dt: f64| -> Option<analysis::Spectrum> {
        let s = analysis::amplitude_spectrum(sig, dt, Window::Hann).ok()?;
        let _ = writeln!(comments, "# {series}: {}", s.description());
        for (fr, a) in s.freq_hz.iter().zip(&s.amplitude) {
            let _ = writeln!(body, "{series},{},{}", f(*fr), f(*a));
        }
        Some(s)
    };
    struct Axle {
        label: String,
        load_kn: Vec<f64>,
        static_kn: f64,
        spectrum: Option<analysis::Spectrum>,
    }
    let mut axle_list = Vec::new();
    let no_axles = Table {
        header: Vec::new(),
        cols: Vec::new(),
    };
    let axles_t = axles.as_ref().unwrap_or(&no_axles);
    for (c, h) in axles_t.header.iter().enumerate().skip(1) {
        let stem = h.strip_suffix("_n").unwrap_or(h);
        let static_n = stem
            .rsplit_once("_axle")
            .and_then(|(veh, k)| {
                let k: usize = k.parse().ok()?;
                let v = vehicles.iter().find(|v| v.name == veh)?;
                v.static_axle_loads_n
                    .as_ref()?
                    .get(k.checked_sub(1)?)
                    .copied()
            })
            .or_else(|| axles_t.cols[c].first().copied())
            .unwrap_or(0.0);
        let load_kn: Vec<f64> = axles_t.cols[c].iter().map(|v| v / 1000.0).collect();
        let dynamic: Vec<f64> = axles_t.cols[c]
            .iter()
            .map(|v| (v - static_n) / 1000.0)
            .collect();
        let spectrum = add(&format!("{stem}_kn"), &dynamic, dt_a);
        axle_list.push(Axle {
            label: stem.to_string(),
            load_kn,
            static_kn: static_n / 1000.0,
            spectrum,
        });
    }
    for r in &receivers {
        for c in COMPONENTS {
            let key = format!("{}_v{c}_mm_s", r.name);
            if let Some(col) = rec.col(&key) {
                add(&key, col, dt_r);
            }
        }
    }
    let spectra = format!(
        "# amplitude spectra (window hann) of each axle load minus its static load (kN) and each receiver velocity component (mm/s)\n{comments}{body}"
    );
    write_text(pdir.join("spectra.csv"), &spectra, written)?;

    // One-third-octave bands.
    let bands = analysis::third_octave_bands_1_to_80_hz();
    let centres: Vec<f64> = bands.iter().map(|b| b.centre_hz).collect();
    let mut oct = format!(
        "# {BAND_DESCRIPTION}; band_hz = exact centre frequency\nreceiver,component,band_hz,rms_mm_s,level_db_re_1e-9_m_s\n"
    );
    let mut vz_levels: Vec<(String, Vec<f64>)> = Vec::new();
    for r in &receivers {
        for c in COMPONENTS {
            let key = format!("{}_v{c}_mm_s", r.name);
            let Some(col) = rec.col(&key) else { continue };
            let ms: Vec<f64> = col.iter().map(|v| v / MM_PER_M).collect();
            let levels = analysis::third_octave_levels(&ms, dt_r)
                .map_err(|e| ResultsError::analysis(&rpath, key.clone(), e))?;
            for l in &levels {
                let _ = writeln!(
                    oct,
                    "{},{c},{},{},{}",
                    r.name,
                    f(l.band.centre_hz),
                    f(l.rms_mm_s),
                    f(l.level_db)
                );
            }
            if c == "z" {
                vz_levels.push((
                    format!("{} vz", r.name),
                    levels.iter().map(|l| l.level_db).collect(),
                ));
            }
        }
    }
    write_text(pdir.join("third_octaves.csv"), &oct, written)?;

    // Assessment.
    let assessment_cfg = config
        .pointer("/scenario/assessment")
        .cloned()
        .unwrap_or(Value::Null);
    let line = assessment_cfg.get("din4150_class").and_then(Value::as_u64);
    let class = line
        .and_then(|l| u8::try_from(l).ok())
        .and_then(BuildingClass::from_line);
    let user_limit_mm_s = assessment_cfg
        .get("user_limit_mm_s")
        .and_then(Value::as_f64);
    let assessment_note = match (class, user_limit_mm_s) {
        (None, None) => Some(format!(
            "no DIN 4150-3 class (din4150_class = {:?}) and no user limit in the configuration",
            line
        )),
        _ => None,
    };
    let mut assessments = Vec::new();
    if assessment_note.is_none() {
        for r in &receivers {
            let k = (0..3)
                .max_by(|&a, &b| r.ppv_mm_s[a].total_cmp(&r.ppv_mm_s[b]))
                .unwrap_or(2);
            let result = analysis::assess(
                r.ppv_mm_s[k],
                r.f_dom_hz[k],
                class.unwrap_or(BuildingClass::Dwelling),
                user_limit_mm_s,
            );
            assessments.push(ReceiverAssessment {
                receiver: r.name.clone(),
                component: COMPONENTS[k],
                result,
            });
        }
    }
    let aj = json!({
        "description": "per receiver: the component with the largest PPV, its dominant frequency, the DIN 4150-3 guideline value of the building class at that frequency (or the user limit when set)",
        "din4150_class": line,
        "building_class": class,
        "user_limit_mm_s": user_limit_mm_s,
        "note": assessment_note,
        "receivers": assessments.iter().map(|a| match &a.result {
            Ok(s) => json!({
                "name": a.receiver, "component": a.component, "ppv_mm_s": s.ppv_mm_s,
                "f_hz": s.f_hz, "limit_mm_s": s.limit_mm_s, "user_limit": s.user_limit,
                "margin_mm_s": s.margin_mm_s, "ratio": s.ratio, "pass": s.pass,
            }),
            Err(why) => json!({"name": a.receiver, "component": a.component, "error": why.to_string()}),
        }).collect::<Vec<_>>(),
    });
    let aj = serde_json::to_string_pretty(&aj)?;
    write_text(pdir.join("assessment.json"), &(aj + "\n"), written)?;

    // Plots.
    let mut plots: Vec<(String, Result<(), plot::PlotError>)> = Vec::new();
    let mut draw = |file: &str, r: Result<(), plot::PlotError>, written: &mut Vec<PathBuf>| match r
    {
        Ok(()) => {
            written.push(pdir.join(file));
            plots.push((file.to_string(), Ok(())));
        }
        Err(e) => {
            eprintln!("warning: {}: {e}", pdir.join(file).display());
            plots.push((file.to_string(), Err(e)));
        }
    };
    let time_a = axles_t.cols.first().cloned().unwrap_or_default();
    let loads: Vec<plot::AxleLoad<'_>> = axle_list
        .iter()
        .map(|a| plot::AxleLoad {
            label: &a.label,
            load_kn: &a.load_kn,
            static_kn: a.static_kn,
        })
        .collect();
    let has_axles = !axle_list.is_empty();
    if has_axles {
        draw(
            "axle_loads.png",
            plot::axle_load_history(
                &pdir.join("axle_loads.png"),
                &format!("{name}: axle loads"),
                &time_a,
                &loads,
            ),
            written,
        );
    }
    let f_max_soil = config
        .pointer("/scenario/soil/f_max_hz")
        .and_then(Value::as_f64)
        .unwrap_or(25.0);
    let mut marker_labels = Vec::new();
    for v in vehicles {
        for (i, &fz) in v.undamped_hz.iter().flatten().enumerate() {
            marker_labels.push((format!("{} f{}", v.name, i + 1), fz));
        }
    }
    let f_plot = marker_labels
        .iter()
        .map(|m| 1.5 * m.1)
        .fold(2.0 * f_max_soil, f64::max);
    let cut: Vec<(usize, &Axle)> = axle_list
        .iter()
        .filter_map(|a| {
            let s = a.spectrum.as_ref()?;
            Some((s.freq_hz.iter().take_while(|&&x| x <= f_plot).count(), a))
        })
        .collect();
    let specs: Vec<plot::AxleSpectrum<'_>> = cut
        .iter()
        .filter_map(|(n, a)| {
            let s = a.spectrum.as_ref()?;
            Some(plot::AxleSpectrum {
                label: &a.label,
                freq_hz: &s.freq_hz[..*n],
                amplitude_kn: &s.amplitude[..*n],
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
    if has_axles {
        draw(
            "axle_load_spectrum.png",
            plot::axle_load_spectrum(
                &pdir.join("axle_load_spectrum.png"),
                &format!("{name}: spectrum of the dynamic axle loads (Hann)"),
                &specs,
                &markers,
            ),
            written,
        );
    }
    let traces: Vec<plot::ReceiverTrace<'_>> = surface
        .iter()
        .filter_map(|r| {
            Some(plot::ReceiverTrace {
                distance_m: r.x_m,
                vz_mm_s: rec.col(&format!("{}_vz_mm_s", r.name))?,
                vx_mm_s: rec.col(&format!("{}_vx_mm_s", r.name))?,
            })
        })
        .collect();
    draw(
        "velocities.png",
        plot::velocity_histories(
            &pdir.join("velocities.png"),
            &format!("{name}: surface velocities"),
            &time_r,
            &traces,
        ),
        written,
    );
    let curves: Vec<plot::LevelCurve<'_>> = vz_levels
        .iter()
        .map(|(l, v)| plot::LevelCurve {
            label: l,
            values: v,
        })
        .collect();
    let din_db: Option<(String, Vec<f64>)> = class.map(|c| {
        (
            format!("DIN 4150-3 line {} (as level)", line.unwrap_or(0)),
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
    draw(
        "third_octaves.png",
        plot::third_octave_plot(
            &pdir.join("third_octaves.png"),
            &format!("{name}: one-third-octave levels of vz"),
            &centres,
            "velocity level L_v (dB re 1e-9 m/s)",
            &curves,
            din_curve.as_ref(),
        ),
        written,
    );
    // The layered engine writes no surface_peaks.csv.
    if pdir.join("surface_peaks.csv").exists() {
        let surface_plot = surface_peaks_plot(&pdir, &name, config);
        draw("surface_peaks.png", surface_plot, written);
    }
    // Snapshots are optional (`[output] snapshots = 0`, the layered
    // engine, or a run made before they existed): no file, no plots.
    if pdir.join("surface_snapshots.csv").exists() {
        match snapshot_plots(&pdir, &name, config) {
            Ok(list) => {
                for (file, r) in list {
                    draw(&file, r, written);
                }
            }
            Err(e) => draw("surface_vz_snapshots", Err(e), written),
        }
    }

    Ok(PassResult {
        name,
        receivers,
        surface_x_m,
        surface_ppv,
        fits,
        class,
        user_limit_mm_s,
        assessment_note,
        assessments,
        plots,
    })
}

/// Sorted distinct values.
fn distinct(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
}

/// Length along the road of an obstacle of the configuration, if known.
fn obstacle_length_m(o: &Value) -> Option<f64> {
    let g = |k: &str| o.get(k).and_then(Value::as_f64);
    match text(o, "kind") {
        "plateau" => Some(g("up_ramp_m")? + g("top_m")? + g("down_ramp_m")?),
        "sine-hump" => g("length_m"),
        "circular-hump" => g("chord_m"),
        _ => None,
    }
}

/// A field on the surface grid read from columns of a CSV table.
struct SurfaceGrid {
    x_m: Vec<f64>,
    y_m: Vec<f64>,
    /// Row-major in y; NaN where the table has no row.
    values: Vec<f64>,
}

impl SurfaceGrid {
    /// The grid of the rows `rows` of `x`, `y`, `v`.
    fn from_rows(x: &[f64], y: &[f64], v: &[f64], rows: std::ops::Range<usize>) -> Self {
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
    fn draw(
        &self,
        path: &Path,
        pass: &str,
        title: &str,
        value_label: &str,
        signed: bool,
        config: &Value,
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
fn road_outlines(
    config: &Value,
    pass: &str,
    (xmin, xmax): (f64, f64),
    (ymin, ymax): (f64, f64),
) -> Vec<(String, f64, f64, f64, f64)> {
    let half = config
        .pointer("/scenario/soil/pavement/width_m")
        .and_then(Value::as_f64)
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
    let empty = Vec::new();
    // The pass's own road if it has one, else the scenario's.
    let own = config
        .pointer("/scenario/pass")
        .and_then(Value::as_array)
        .and_then(|ps| ps.iter().find(|p| text(p, "name") == pass))
        .and_then(|p| p.get("road"))
        .filter(|r| !r.is_null());
    let obstacles = match own {
        Some(r) => r.get("obstacle"),
        None => config.pointer("/scenario/road/obstacle"),
    }
    .and_then(Value::as_array)
    .unwrap_or(&empty);
    for (k, o) in obstacles.iter().enumerate() {
        let (Some(s), Some(len)) = (
            o.get("start_m").and_then(Value::as_f64),
            obstacle_length_m(o),
        ) else {
            continue;
        };
        rects.push((
            format!("obstacle {} ({})", k + 1, text(o, "kind")),
            x0,
            x1,
            s,
            s + len,
        ));
    }
    rects
}

fn surface_peaks_plot(pdir: &Path, name: &str, config: &Value) -> Result<(), plot::PlotError> {
    let path = pdir.join("surface_peaks.csv");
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
fn snapshot_plots(
    pdir: &Path,
    name: &str,
    config: &Value,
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
    passes: &[PassResult],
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
