//! Every plot function writes a decodable, non-blank PNG.

use std::collections::HashSet;
use std::f64::consts::PI;
use std::path::PathBuf;

use roadvib_post::plot::{
    AxleLoad, AxleSpectrum, ExpCurve, FieldMap, LevelCurve, Marker, Outline, PlotError, PpvSeries,
    ReceiverTrace, axle_load_history, axle_load_spectrum, field_map, ppv_vs_distance,
    third_octave_plot, velocity_histories,
};

fn out(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadvib-plot-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

/// Decodes the PNG, checks its size and that it is not blank: more than 1 % of
/// pixels differ from the (white) background and there are several colours.
fn check_png(path: &PathBuf, min_w: u32, min_h: u32) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let img = image::load_from_memory(&bytes).unwrap().to_rgb8();
    let (w, h) = img.dimensions();
    assert!(w >= min_w && h >= min_h, "{w}x{h}");
    let bg = *img.get_pixel(0, 0);
    assert_eq!(bg.0, [255, 255, 255], "background should be white");
    let non_bg = img.pixels().filter(|p| **p != bg).count();
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    let frac = non_bg as f64 / (w * h) as f64;
    eprintln!(
        "{}: {w}x{h}, {:.1} % non-background, {} colours",
        path.file_name().unwrap().to_string_lossy(),
        100.0 * frac,
        colours.len()
    );
    assert!(frac > 0.01, "blank plot: {frac}");
    assert!(colours.len() >= 5, "only {} colours", colours.len());
}

fn time(n: usize, dt: f64) -> Vec<f64> {
    (0..n).map(|i| i as f64 * dt).collect()
}

#[test]
fn axle_load_history_png() {
    let t = time(500, 0.004);
    let front: Vec<f64> = t
        .iter()
        .map(|t| 45.0 + 8.0 * (2.0 * PI * 1.3 * t).sin() * (-t).exp())
        .collect();
    let rear: Vec<f64> = t
        .iter()
        .map(|t| 60.0 + 12.0 * (2.0 * PI * 11.0 * t).sin() * (-2.0 * t).exp())
        .collect();
    let p = out("axle_load_history.png");
    axle_load_history(
        &p,
        "Axle loads, 2-axle truck over a 70 mm hump at 30 km/h",
        &t,
        &[
            AxleLoad {
                label: "axle 1 (front)",
                load_kn: &front,
                static_kn: 45.0,
            },
            AxleLoad {
                label: "axle 2 (rear)",
                load_kn: &rear,
                static_kn: 60.0,
            },
        ],
    )
    .unwrap();
    check_png(&p, 800, 500);
    // Mismatched lengths and empty input are errors.
    let e = axle_load_history(
        &p,
        "x",
        &t[..10],
        &[AxleLoad {
            label: "a",
            load_kn: &front,
            static_kn: 1.0,
        }],
    );
    assert!(matches!(e, Err(PlotError::LengthMismatch { .. })));
    assert!(matches!(
        axle_load_history(&p, "x", &[], &[]),
        Err(PlotError::NoData(_))
    ));
}

#[test]
fn axle_load_spectrum_png() {
    let f: Vec<f64> = (0..400).map(|k| k as f64 * 0.1).collect();
    let peak = |f0: f64, a: f64| -> Vec<f64> {
        f.iter()
            .map(|f| a / (1.0 + ((f - f0) / 0.4).powi(2)))
            .collect()
    };
    let (a1, a2) = (peak(1.3, 5.0), peak(11.0, 3.0));
    let p = out("axle_load_spectrum.png");
    axle_load_spectrum(
        &p,
        "Dynamic axle-load spectrum",
        &[
            AxleSpectrum {
                label: "axle 1",
                freq_hz: &f,
                amplitude_kn: &a1,
            },
            AxleSpectrum {
                label: "axle 2",
                freq_hz: &f,
                amplitude_kn: &a2,
            },
        ],
        &[
            Marker {
                label: "body bounce 1.3 Hz",
                f_hz: 1.3,
            },
            Marker {
                label: "wheel hop 11 Hz",
                f_hz: 11.0,
            },
        ],
    )
    .unwrap();
    check_png(&p, 800, 500);
}

#[test]
fn velocity_histories_png() {
    let t = time(1000, 0.002);
    let traces: Vec<(f64, Vec<f64>, Vec<f64>)> = [4.0, 8.0, 16.0]
        .iter()
        .map(|&d| {
            let delay = d / 150.0;
            let pulse = |a: f64, f: f64| -> Vec<f64> {
                t.iter()
                    .map(|t| {
                        let s = t - 0.3 - delay;
                        a / d * (2.0 * PI * f * s).sin() * (-(s / 0.05).powi(2)).exp()
                    })
                    .collect()
            };
            (d, pulse(4.0, 12.0), pulse(2.0, 12.0))
        })
        .collect();
    let recv: Vec<ReceiverTrace> = traces
        .iter()
        .map(|(d, vz, vx)| ReceiverTrace {
            distance_m: *d,
            vz_mm_s: vz,
            vx_mm_s: vx,
        })
        .collect();
    let p = out("velocity_histories.png");
    velocity_histories(&p, "Surface velocity, 30 km/h", &t, &recv).unwrap();
    check_png(&p, 800, 3 * 200);
    assert!(velocity_histories(&p, "x", &t, &[]).is_err());
}

#[test]
fn ppv_vs_distance_png() {
    let x = [2.0, 4.0, 8.0, 16.0, 32.0];
    let series: Vec<(String, Vec<f64>, ExpCurve)> = [20.0, 30.0, 40.0]
        .iter()
        .map(|&v| {
            let c = ExpCurve {
                a_per_m: -0.06,
                b: (v / 20.0_f64).ln() + 0.5,
            };
            let y = x
                .iter()
                .map(|x| (c.a_per_m * x + c.b).exp() * (1.0 + 0.1 * (x * 0.7).sin()))
                .collect();
            (format!("{v} km/h"), y, c)
        })
        .collect();
    let passes: Vec<PpvSeries> = series
        .iter()
        .map(|(l, y, c)| PpvSeries {
            label: l,
            x_m: &x,
            ppv_mm_s: y,
            fit: Some(*c),
        })
        .collect();
    let p = out("ppv_vs_distance.png");
    ppv_vs_distance(&p, "PPV against distance, speed sweep", &passes).unwrap();
    check_png(&p, 800, 500);
    // Only non-positive values: nothing to draw on a log axis.
    let bad = [PpvSeries {
        label: "z",
        x_m: &[1.0],
        ppv_mm_s: &[0.0],
        fit: None,
    }];
    assert!(matches!(
        ppv_vs_distance(&p, "x", &bad),
        Err(PlotError::NoData(_))
    ));
}

#[test]
fn field_map_png() {
    let x: Vec<f64> = (0..60).map(|i| -15.0 + 0.5 * i as f64).collect();
    let y: Vec<f64> = (0..40).map(|j| -10.0 + 0.5 * j as f64).collect();
    let values: Vec<f64> = y
        .iter()
        .flat_map(|y| {
            x.iter()
                .map(move |x| 5.0 * (-(x * x + y * y).sqrt() / 6.0).exp())
        })
        .collect();
    let p = out("field_map.png");
    field_map(
        &p,
        "Peak vertical surface velocity",
        &FieldMap {
            x_m: &x,
            y_m: &y,
            values: &values,
            value_label: "peak |vz| (mm/s)",
            signed: false,
        },
        &[
            Outline {
                label: "road",
                x0_m: -3.5,
                x1_m: 3.5,
                y0_m: -10.25,
                y1_m: 9.75,
            },
            Outline {
                label: "hump",
                x0_m: -3.5,
                x1_m: 3.5,
                y0_m: -1.0,
                y1_m: 1.0,
            },
        ],
    )
    .unwrap();
    check_png(&p, 1000, 700);
    let bad = FieldMap {
        x_m: &x,
        y_m: &y,
        values: &values[..5],
        value_label: "v",
        signed: false,
    };
    assert!(field_map(&p, "x", &bad, &[]).is_err());
}

#[test]
fn third_octave_plot_png() {
    let centres: Vec<f64> = (-30..=-11)
        .map(|k| 1000.0 * 10f64.powf(k as f64 / 10.0))
        .collect();
    let r1: Vec<f64> = centres
        .iter()
        .map(|f| 90.0 - 8.0 * (f / 12.0_f64).log10().powi(2) * 4.0)
        .collect();
    let r2: Vec<f64> = r1.iter().map(|v| v - 9.0).collect();
    let limit: Vec<f64> = centres.iter().map(|f| 95.0 + 3.0 * f.log10()).collect();
    let mut r3 = r2.clone();
    r3[0] = f64::NEG_INFINITY; // an empty band is skipped
    let p = out("third_octave.png");
    third_octave_plot(
        &p,
        "One-third-octave velocity levels",
        &centres,
        "velocity level L_v (dB re 1e-9 m/s)",
        &[
            LevelCurve {
                label: "x = 4 m",
                values: &r1,
            },
            LevelCurve {
                label: "x = 8 m",
                values: &r2,
            },
            LevelCurve {
                label: "x = 16 m",
                values: &r3,
            },
        ],
        Some(&LevelCurve {
            label: "assessment curve",
            values: &limit,
        }),
    )
    .unwrap();
    check_png(&p, 800, 500);
}

#[test]
fn unwritable_path_is_an_error_not_a_panic() {
    let t = [0.0, 0.1, 0.2];
    let v = [1.0, 2.0, 1.5];
    let p = std::path::Path::new("/nonexistent-dir-roadvib/x.png");
    let e = axle_load_history(
        p,
        "x",
        &t,
        &[AxleLoad {
            label: "a",
            load_kn: &v,
            static_kn: 1.0,
        }],
    );
    assert!(matches!(e, Err(PlotError::Draw(_))), "{e:?}");
    // NaN-only data: nothing to draw.
    let nan = [f64::NAN; 3];
    let e = axle_load_history(
        &out("nan.png"),
        "x",
        &t,
        &[AxleLoad {
            label: "a",
            load_kn: &nan,
            static_kn: f64::NAN,
        }],
    );
    assert!(matches!(e, Err(PlotError::NoData(_))), "{e:?}");
    // A single-sample field with a NaN outline still draws.
    let f = FieldMap {
        x_m: &[0.0],
        y_m: &[0.0],
        values: &[2.0],
        value_label: "v (mm/s)",
        signed: false,
    };
    let bad = Outline {
        label: "nan",
        x0_m: f64::NAN,
        x1_m: 1.0,
        y0_m: 0.0,
        y1_m: 1.0,
    };
    field_map(&out("one_cell.png"), "one cell", &f, &[bad]).unwrap();
}
