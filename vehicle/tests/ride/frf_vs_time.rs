//! Time domain (Newmark) against the independent frequency-domain solution.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use crate::common::{kmh, load, pass_input, plateau_road};
use vehicle::ContactLaw;
use vehicle::frf::dynamic_axle_loads_n;
use vehicle::road::{Band, ObstacleSpec, Road, RoadSpec, TyreContact};
use vehicle::sim::{PassResult, simulate};

fn rel_l2(a: &[f64], b: &[f64]) -> f64 {
    let num: f64 = a.iter().zip(b).map(|(x, y)| (x - y) * (x - y)).sum();
    let den: f64 = b.iter().map(|y| y * y).sum();
    (num / den).sqrt()
}

fn compare(v: &vehicle::Vehicle, r: &PassResult) -> Vec<f64> {
    let road: Vec<Vec<f64>> = r.wheels.iter().map(|w| w.road_m.clone()).collect();
    let fd = dynamic_axle_loads_n(v, &road, r.dt_s).unwrap();
    r.axles
        .iter()
        .zip(&fd)
        .map(|(a, f)| {
            let td: Vec<f64> = a.load_n.iter().map(|p| p - a.static_n).collect();
            rel_l2(&td, f)
        })
        .collect()
}

#[test]
fn volvo_plateau_30kmh_time_domain_equals_frf() {
    let v = load("volvo-fl6.toml");
    let input = pass_input(kmh(30.0), 0.0, 5.0, ContactLaw::Linear, TyreContact::Point);
    let r = simulate(&v, &plateau_road(10.0), &input).unwrap();
    let errs = compare(&v, &r);
    println!("relative L2 (front, rear): {errs:?}");
    for e in errs {
        assert!(e < 0.01, "relative L2 {e}");
    }
}

#[test]
fn full_car_one_sided_cushion_time_domain_equals_frf() {
    let v = load("passenger-car.toml");
    let spec = RoadSpec {
        obstacles: vec![ObstacleSpec::Plateau {
            start_m: 8.0,
            band: Some(Band {
                x_min_m: 0.2,
                x_max_m: 2.0,
            }),
            height_m: 0.06,
            up_ramp_m: 0.5,
            top_m: 1.0,
            down_ramp_m: 0.5,
        }],
        roughness: None,
    };
    let road = Road::build(&spec, std::path::Path::new(".")).unwrap();
    let foot = TyreContact::Footprint { length_m: 0.2 };
    let input = pass_input(kmh(20.0), 0.0, 8.0, ContactLaw::Linear, foot);
    let r = simulate(&v, &road, &input).unwrap();
    let errs = compare(&v, &r);
    println!("relative L2 (front, rear): {errs:?}");
    for e in errs {
        assert!(e < 0.01, "relative L2 {e}");
    }
}
