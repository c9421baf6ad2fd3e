//! The result files of one pass.

use super::config::{ConfigRecord, ScenarioRecord, obstacle_kind};
use super::summary::{PassSummary, RunSummary};
use super::{ResultsError, Table, TableProblem, write_text};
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
pub(crate) struct PassReport {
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

/// Builds the files of pass `p` in `dir/<pass>/`: its peaks, attenuation
/// fits, spectra, one-third-octave levels, assessment and plots, in that
/// order.
pub(crate) fn process(
    dir: &Path,
    summary: &RunSummary,
    p: &PassSummary,
    written: &mut Vec<PathBuf>,
) -> Result<PassReport, ResultsError> {
    let config = &ConfigRecord::of(summary)
        .map_err(|source| ResultsError::record(dir, source))?
        .scenario;
    let name = p.name.clone();
    let pdir = dir.join(&name);
    let rpath = pdir.join("receivers.csv");
    let rec = Receivers::read(rpath)?;
    let receivers = receiver_peaks(&rec, p)?;
    write_text(pdir.join("ppv.csv"), &ppv_csv(&receivers), written)?;
    let att = Attenuation::of(&receivers);
    write_text(
        pdir.join("attenuation.json"),
        &att.json(&receivers)?,
        written,
    )?;
    let axles = Axles::read(&pdir, p)?;
    write_text(
        pdir.join("spectra.csv"),
        &spectra_csv(&axles, &receivers, &rec),
        written,
    )?;
    let (octaves, vz_levels) = third_octaves(&receivers, &rec)?;
    write_text(pdir.join("third_octaves.csv"), &octaves, written)?;
    let assessed = Assessed::of(config, &receivers);
    write_text(pdir.join("assessment.json"), &assessed.json()?, written)?;
    let plots = PassPlots {
        pdir: &pdir,
        name: &name,
        config,
        p,
        rec: &rec,
        axles: &axles,
        surface: &att.surface(&receivers),
        vz_levels: &vz_levels,
        class: assessed.class,
        line: assessed.line,
    }
    .draw(written);
    Ok(PassReport {
        name,
        receivers,
        surface_x_m: att.surface_x_m,
        surface_ppv: att.surface_ppv,
        fits: att.fits,
        class: assessed.class,
        user_limit_mm_s: assessed.user_limit_mm_s,
        assessment_note: assessed.note,
        assessments: assessed.receivers,
        plots,
    })
}

/// A pass's `receivers.csv`: its columns and their time step.
struct Receivers {
    path: PathBuf,
    table: Table,
    dt_s: f64,
}

impl Receivers {
    fn read(path: PathBuf) -> Result<Self, ResultsError> {
        let table = Table::read(&path)?;
        let dt_s = table.dt(&path)?;
        Ok(Receivers { path, table, dt_s })
    }

    /// The time column (s).
    fn time_s(&self) -> &[f64] {
        &self.table.cols[0]
    }

    /// Receiver `name`'s velocity component `c` (mm/s), if present.
    fn component(&self, name: &str, c: &str) -> Option<&[f64]> {
        self.table.col(&format!("{name}_v{c}_mm_s"))
    }
}

/// Peaks, their times and the dominant frequencies of every receiver.
fn receiver_peaks(rec: &Receivers, p: &PassSummary) -> Result<Vec<ReceiverPpv>, ResultsError> {
    let (rpath, dt_r, time_r) = (&rec.path, rec.dt_s, rec.time_s());
    let mut receivers = Vec::new();
    for r in &p.receivers {
        let rname = r.name.clone();
        let mut cols: Vec<&[f64]> = Vec::new();
        for c in COMPONENTS {
            cols.push(rec.component(&rname, c).ok_or_else(|| {
                ResultsError::table(rpath, TableProblem::NoColumn(format!("{rname}_v{c}_mm_s")))
            })?);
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
                ResultsError::analysis(rpath, format!("{rname} v{}", COMPONENTS[k]), e)
            })?;
            ppv[k] = cols[k][pk.index].abs();
            tp[k] = time_r[pk.index];
            fd[k] = analysis::dominant_frequency_hz(cols[k], dt_r).unwrap_or(f64::NAN);
        }
        let pv = analysis::peak_vector_sum(&ms[0], &ms[1], &ms[2], dt_r)
            .map_err(|e| ResultsError::analysis(rpath, rname.clone(), e))?;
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
    Ok(receivers)
}

/// `ppv.csv`: one row per receiver.
fn ppv_csv(receivers: &[ReceiverPpv]) -> String {
    let mut csv = String::from(
        "name,x_m,y_m,ppv_x_mm_s,ppv_y_mm_s,ppv_z_mm_s,ppv_vector_mm_s,t_peak_x_s,t_peak_y_s,\
         t_peak_z_s,t_peak_vector_s,f_dom_x_hz,f_dom_y_hz,f_dom_z_hz\n",
    );
    for r in receivers {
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
    csv
}

/// PPV against x_m over the surface receivers and its two fits per
/// component.
struct Attenuation {
    /// The surface receivers (indices into the pass's receivers), by x_m.
    surface: Vec<usize>,
    surface_x_m: Vec<f64>,
    surface_ppv: [Vec<f64>; 3],
    fits: [CompFit; 3],
}

impl Attenuation {
    fn of(receivers: &[ReceiverPpv]) -> Self {
        let mut surface: Vec<usize> = (0..receivers.len())
            .filter(|&i| receivers[i].depth_m.abs() < 1e-9 && receivers[i].x_m.is_finite())
            .collect();
        // stable, as the sort of the receivers themselves was
        surface.sort_by(|&a, &b| receivers[a].x_m.total_cmp(&receivers[b].x_m));
        let surface_x_m: Vec<f64> = surface.iter().map(|&i| receivers[i].x_m).collect();
        let surface_ppv: [Vec<f64>; 3] =
            std::array::from_fn(|k| surface.iter().map(|&i| receivers[i].ppv_mm_s[k]).collect());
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
        Attenuation {
            surface,
            surface_x_m,
            surface_ppv,
            fits,
        }
    }

    /// The surface receivers, by x_m.
    fn surface<'r>(&self, receivers: &'r [ReceiverPpv]) -> Vec<&'r ReceiverPpv> {
        self.surface.iter().map(|&i| &receivers[i]).collect()
    }

    /// `attenuation.json` of the pass's `receivers`.
    fn json(&self, receivers: &[ReceiverPpv]) -> Result<String, ResultsError> {
        let names: Vec<&str> = self
            .surface
            .iter()
            .map(|&i| receivers[i].name.as_str())
            .collect();
        let mut att = serde_json::Map::new();
        att.insert(
            "description".into(),
            json!("PPV (mm/s) of the surface receivers against X = x_m (m): exponential ln(PPV) = a X + b, power PPV = a_coef X^-n; least squares in log space"),
        );
        att.insert("x_m".into(), json!(self.surface_x_m));
        att.insert("receivers".into(), json!(names));
        for (k, c) in COMPONENTS.iter().enumerate() {
            let ppv = &self.surface_ppv[k];
            let v = match &self.fits[k] {
                CompFit::Skipped(why) => json!({
                    "ppv_mm_s": ppv,
                    "skipped": why,
                    "exponential": {"skipped": why},
                    "power": {"skipped": why},
                }),
                CompFit::Fitted { exp, pow } => json!({
                    "ppv_mm_s": ppv,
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
        Ok(serde_json::to_string_pretty(&Value::Object(att))? + "\n")
    }
}

/// One axle's load history (kN), its static load and the spectrum of its
/// dynamic part.
struct Axle {
    label: String,
    load_kn: Vec<f64>,
    static_kn: f64,
    spectrum: Option<analysis::Spectrum>,
}

/// A pass's `axle_loads.csv`, if it has one: a pass whose only vehicles
/// are external programs that did not report their axle loads has none
/// (no axle spectra, no axle plots).
struct Axles {
    time_s: Vec<f64>,
    list: Vec<Axle>,
}

impl Axles {
    fn read(pdir: &Path, p: &PassSummary) -> Result<Self, ResultsError> {
        let apath = pdir.join("axle_loads.csv");
        if !apath.exists() {
            return Ok(Axles {
                time_s: vec![],
                list: vec![],
            });
        }
        let t = Table::read(&apath)?;
        let dt_s = t.dt(&apath)?;
        let mut list = Vec::new();
        for (c, h) in t.header.iter().enumerate().skip(1) {
            let stem = h.strip_suffix("_n").unwrap_or(h);
            let static_n = stem
                .rsplit_once("_axle")
                .and_then(|(veh, k)| {
                    let k: usize = k.parse().ok()?;
                    let v = p.vehicles.iter().find(|v| v.name == veh)?;
                    v.static_axle_loads_n
                        .as_ref()?
                        .get(k.checked_sub(1)?)
                        .copied()
                })
                .or_else(|| t.cols[c].first().copied())
                .unwrap_or(0.0);
            let dynamic: Vec<f64> = t.cols[c].iter().map(|v| (v - static_n) / 1000.0).collect();
            list.push(Axle {
                label: stem.to_string(),
                load_kn: t.cols[c].iter().map(|v| v / 1000.0).collect(),
                static_kn: static_n / 1000.0,
                spectrum: analysis::amplitude_spectrum(&dynamic, dt_s, Window::Hann).ok(),
            });
        }
        Ok(Axles {
            time_s: t.cols.first().cloned().unwrap_or_default(),
            list,
        })
    }
}

/// `spectra.csv`: the amplitude spectra of each axle's dynamic load and of
/// each receiver component.
fn spectra_csv(axles: &Axles, receivers: &[ReceiverPpv], rec: &Receivers) -> String {
    let mut comments = String::new();
    let mut body = String::from("series,freq_hz,amplitude\n");
    let mut add = |series: &str, s: &analysis::Spectrum| {
        let _ = writeln!(comments, "# {series}: {}", s.description());
        for (fr, a) in s.freq_hz.iter().zip(&s.amplitude) {
            let _ = writeln!(body, "{series},{},{}", f(*fr), f(*a));
        }
    };
    for a in &axles.list {
        if let Some(s) = &a.spectrum {
            add(&format!("{}_kn", a.label), s);
        }
    }
    for r in receivers {
        for c in COMPONENTS {
            if let Some(col) = rec.component(&r.name, c)
                && let Ok(s) = analysis::amplitude_spectrum(col, rec.dt_s, Window::Hann)
            {
                add(&format!("{}_v{c}_mm_s", r.name), &s);
            }
        }
    }
    format!(
        "# amplitude spectra (window hann) of each axle load minus its static load (kN) and each receiver velocity component (mm/s)\n{comments}{body}"
    )
}

/// Each receiver's vz levels (dB) per band, labelled for the plot.
type VzLevels = Vec<(String, Vec<f64>)>;

/// `third_octaves.csv`, and the vz levels for the plot.
fn third_octaves(
    receivers: &[ReceiverPpv],
    rec: &Receivers,
) -> Result<(String, VzLevels), ResultsError> {
    let mut oct = format!(
        "# {BAND_DESCRIPTION}; band_hz = exact centre frequency\nreceiver,component,band_hz,rms_mm_s,level_db_re_1e-9_m_s\n"
    );
    let mut vz_levels: VzLevels = Vec::new();
    for r in receivers {
        for c in COMPONENTS {
            let Some(col) = rec.component(&r.name, c) else {
                continue;
            };
            let ms: Vec<f64> = col.iter().map(|v| v / MM_PER_M).collect();
            let levels = analysis::third_octave_levels(&ms, rec.dt_s).map_err(|e| {
                ResultsError::analysis(&rec.path, format!("{}_v{c}_mm_s", r.name), e)
            })?;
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
    Ok((oct, vz_levels))
}

/// The assessment of every receiver against the configuration's DIN 4150-3
/// class or user limit.
struct Assessed {
    /// The configured DIN 4150-3 line.
    line: Option<u64>,
    class: Option<BuildingClass>,
    user_limit_mm_s: Option<f64>,
    /// Why nothing was assessed.
    note: Option<String>,
    receivers: Vec<ReceiverAssessment>,
}

impl Assessed {
    fn of(config: &ScenarioRecord, receivers: &[ReceiverPpv]) -> Self {
        let cfg = config.assessment.as_ref();
        let line = cfg.map(|a| u64::from(a.din4150_class));
        let class = cfg.and_then(|a| BuildingClass::from_line(a.din4150_class));
        let user_limit_mm_s = cfg.and_then(|a| a.user_limit_mm_s);
        let note = match (class, user_limit_mm_s) {
            (None, None) => Some(format!(
                "no DIN 4150-3 class (din4150_class = {:?}) and no user limit in the configuration",
                line
            )),
            _ => None,
        };
        let mut assessed = Vec::new();
        if note.is_none() {
            for r in receivers {
                let k = (0..3)
                    .max_by(|&a, &b| r.ppv_mm_s[a].total_cmp(&r.ppv_mm_s[b]))
                    .unwrap_or(2);
                assessed.push(ReceiverAssessment {
                    receiver: r.name.clone(),
                    component: COMPONENTS[k],
                    result: analysis::assess(
                        r.ppv_mm_s[k],
                        r.f_dom_hz[k],
                        class.unwrap_or(BuildingClass::Dwelling),
                        user_limit_mm_s,
                    ),
                });
            }
        }
        Assessed {
            line,
            class,
            user_limit_mm_s,
            note,
            receivers: assessed,
        }
    }

    /// `assessment.json`.
    fn json(&self) -> Result<String, ResultsError> {
        let aj = json!({
            "description": "per receiver: the component with the largest PPV, its dominant frequency, the DIN 4150-3 guideline value of the building class at that frequency (or the user limit when set)",
            "din4150_class": self.line,
            "building_class": self.class,
            "user_limit_mm_s": self.user_limit_mm_s,
            "note": self.note,
            "receivers": self.receivers.iter().map(|a| match &a.result {
                Ok(s) => json!({
                    "name": a.receiver, "component": a.component, "ppv_mm_s": s.ppv_mm_s,
                    "f_hz": s.f_hz, "limit_mm_s": s.limit_mm_s, "user_limit": s.user_limit,
                    "margin_mm_s": s.margin_mm_s, "ratio": s.ratio, "pass": s.pass,
                }),
                Err(why) => json!({"name": a.receiver, "component": a.component, "error": why.to_string()}),
            }).collect::<Vec<_>>(),
        });
        Ok(serde_json::to_string_pretty(&aj)? + "\n")
    }
}

/// What the plots of one pass are drawn from.
struct PassPlots<'a> {
    pdir: &'a Path,
    name: &'a str,
    config: &'a ScenarioRecord,
    p: &'a PassSummary,
    rec: &'a Receivers,
    axles: &'a Axles,
    surface: &'a [&'a ReceiverPpv],
    vz_levels: &'a [(String, Vec<f64>)],
    class: Option<BuildingClass>,
    line: Option<u64>,
}

/// The plots drawn: (file name, Ok or why it was not drawn).
type Drawn = Vec<(String, Result<(), plot::PlotError>)>;

impl PassPlots<'_> {
    /// Draws every plot of the pass; one that fails is a warning.
    fn draw(&self, written: &mut Vec<PathBuf>) -> Drawn {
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
        if pdir.join("surface_peaks.csv").exists() {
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

    fn axle_loads(&self) -> Result<(), plot::PlotError> {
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
    fn axle_spectra(&self) -> Result<(), plot::PlotError> {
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

    fn velocities(&self) -> Result<(), plot::PlotError> {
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
    fn third_octaves(&self) -> Result<(), plot::PlotError> {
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
fn distinct(v: &[f64]) -> Vec<f64> {
    let mut d = v.to_vec();
    d.sort_by(f64::total_cmp);
    d.dedup();
    d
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
fn road_outlines(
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
            format!("obstacle {} ({})", k + 1, obstacle_kind(o)),
            x0,
            x1,
            s0,
            s1,
        ));
    }
    rects
}

fn surface_peaks_plot(
    pdir: &Path,
    name: &str,
    config: &ScenarioRecord,
) -> Result<(), plot::PlotError> {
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
