//! Road obstacles: shapes, exact footprint averages, bands, CSV profiles.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use std::path::PathBuf;

use crate::common::{plateau_road, road_of, sine_hump_road};
use vehicle::Side;
use vehicle::road::{Band, ObstacleSpec, Road, RoadError, RoadSpec, TyreContact};

/// Numerical mean over [s - L/2, s + L/2] by a fine midpoint rule.
fn numeric_mean(r: &Road, s: f64, l: f64) -> f64 {
    let n = 20000;
    (0..n)
        .map(|i| {
            r.height_m(
                s - 0.5 * l + (i as f64 + 0.5) * l / n as f64,
                0.0,
                Side::Left,
            )
        })
        .sum::<f64>()
        / n as f64
}

#[test]
fn shapes_have_expected_heights() {
    let p = plateau_road(10.0);
    let h = |r: &Road, s: f64| r.height_m(s, 0.0, Side::Left);
    assert_eq!(h(&p, 9.99), 0.0);
    assert!((h(&p, 10.15) - 0.027).abs() < 1e-15);
    assert_eq!(h(&p, 11.0), 0.054);
    assert!((h(&p, 11.75) - 0.027).abs() < 1e-12);
    assert_eq!(h(&p, 11.91), 0.0);
    let s = sine_hump_road(0.0);
    assert!((h(&s, 0.21) - 0.05).abs() < 1e-15);
    assert!((h(&s, 0.105) - 0.025).abs() < 1e-12);
    let c = road_of(ObstacleSpec::CircularHump {
        start_m: 0.0,
        band: None,
        chord_m: 4.0,
        height_m: 0.1,
    });
    assert!((h(&c, 2.0) - 0.1).abs() < 1e-12);
    assert!(h(&c, 0.0).abs() < 1e-12 && h(&c, 4.0).abs() < 1e-12);
    // Circle through (0,0), (2,0.1), (4,0): R = (4 + 0.01) / 0.2 = 20.05 m.
    let r = 20.05f64;
    assert!((h(&c, 1.0) - ((r * r - 1.0).sqrt() - (r - 0.1))).abs() < 1e-12);
}

#[test]
fn footprint_mean_is_exact_average() {
    let roads = [
        plateau_road(10.0),
        sine_hump_road(10.0),
        road_of(ObstacleSpec::CircularHump {
            start_m: 10.0,
            band: None,
            chord_m: 3.0,
            height_m: 0.1,
        }),
    ];
    for r in &roads {
        for s in [9.8, 10.0, 10.1, 10.2, 10.35, 11.0, 11.8, 12.0, 13.0] {
            let exact = r.tyre_height_m(
                s,
                0.0,
                Side::Left,
                TyreContact::Footprint { length_m: 0.25 },
            );
            let num = numeric_mean(r, s, 0.25);
            assert!((exact - num).abs() < 1e-7, "s {s}: {exact} vs {num}");
        }
    }
    // On the flat top the footprint sees the full height.
    let v = roads[0].tyre_height_m(
        11.0,
        0.0,
        Side::Left,
        TyreContact::Footprint { length_m: 0.25 },
    );
    assert!((v - 0.054).abs() < 1e-15);
}

#[test]
fn band_obstacle_only_under_its_band() {
    let r = road_of(ObstacleSpec::SineHump {
        start_m: 0.0,
        band: Some(Band {
            x_min_m: 0.5,
            x_max_m: 1.5,
        }),
        length_m: 1.0,
        height_m: 0.06,
    });
    assert!((r.height_m(0.5, 1.0, Side::Right) - 0.06).abs() < 1e-15);
    assert_eq!(r.height_m(0.5, -1.0, Side::Left), 0.0);
    assert_eq!(r.height_m(0.5, 1.6, Side::Right), 0.0);
}

fn temp_csv(name: &str, text: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadvib-vehicle-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    std::fs::write(dir.join(name), text).unwrap();
    dir
}

fn measured(file: &str) -> RoadSpec {
    RoadSpec {
        obstacles: vec![ObstacleSpec::Measured {
            start_m: 5.0,
            band: None,
            file: file.into(),
        }],
        roughness: None,
    }
}

#[test]
fn measured_profile_interpolates_and_is_zero_outside() {
    let dir = temp_csv("ok.csv", "s_m,z_m\n0.0,0.0\n0.5,0.04\n1.0,0.0\n");
    let r = Road::build(&measured("ok.csv"), &dir).unwrap();
    assert!((r.height_m(5.25, 0.0, Side::Left) - 0.02).abs() < 1e-15);
    assert!((r.height_m(5.5, 0.0, Side::Left) - 0.04).abs() < 1e-15);
    assert_eq!(r.height_m(4.9, 0.0, Side::Left), 0.0);
    assert_eq!(r.height_m(6.1, 0.0, Side::Left), 0.0);
    let m = r.tyre_height_m(
        5.5,
        0.0,
        Side::Left,
        TyreContact::Footprint { length_m: 0.2 },
    );
    assert!((m - numeric_mean(&r, 5.5, 0.2)).abs() < 1e-9);
}

#[test]
fn bad_csv_names_file_and_line() {
    let dir = temp_csv("unsorted.csv", "s_m,z_m\n0.0,0.0\n0.5,0.04\n0.4,0.0\n");
    let e = Road::build(&measured("unsorted.csv"), &dir).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(matches!(e, RoadError::Csv { line: 4, .. }));
    assert!(
        msg.contains("unsorted.csv")
            && msg.contains("line 4")
            && msg.contains("road.obstacle[0].file")
    );

    let dir = temp_csv("nan.csv", "s_m,z_m\n0.0,0.0\n0.5,abc\n1.0,0.0\n");
    let e = Road::build(&measured("nan.csv"), &dir).unwrap_err();
    let msg = e.to_string();
    println!("{msg}");
    assert!(msg.contains("nan.csv") && msg.contains("line 3") && msg.contains("abc"));

    let dir = temp_csv("hdr.csv", "s,z\n0.0,0.0\n1.0,0.0\n");
    let msg = Road::build(&measured("hdr.csv"), &dir)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("line 1") && msg.contains("s_m,z_m"));

    let msg = Road::build(&measured("missing.csv"), &dir)
        .unwrap_err()
        .to_string();
    println!("{msg}");
    assert!(msg.contains("missing.csv"));
}

#[test]
fn overlapping_measured_profile_rejected_at_build() {
    let dir = temp_csv("long.csv", "s_m,z_m\n0.0,0.0\n3.0,0.0\n");
    let mut spec = measured("long.csv");
    spec.obstacles.push(ObstacleSpec::SineHump {
        start_m: 7.0,
        band: None,
        length_m: 0.4,
        height_m: 0.05,
    });
    let msg = Road::build(&spec, &dir).unwrap_err().to_string();
    println!("{msg}");
    assert!(msg.contains("road.obstacle[1].start_m"));
}
