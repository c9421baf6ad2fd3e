//! Full car: a symmetric obstacle excites no roll, a one-track obstacle does.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use crate::common::{kmh, load, pass_input};
use vehicle::ContactLaw;
use vehicle::road::{Band, ObstacleSpec, Road, RoadSpec, TyreContact};
use vehicle::sim::{PassInput, simulate};

fn road(band: Option<Band>) -> Road {
    let spec = RoadSpec {
        obstacles: vec![ObstacleSpec::Plateau {
            start_m: 8.0,
            band,
            height_m: 0.06,
            up_ramp_m: 0.5,
            top_m: 1.0,
            down_ramp_m: 0.5,
        }],
        roughness: None,
    };
    Road::build(&spec, std::path::Path::new(".")).unwrap()
}

fn max_roll(band: Option<Band>) -> (f64, vehicle::sim::PassResult) {
    let v = load("passenger-car.toml");
    let input = PassInput {
        dt_s: 1e-3,
        ..pass_input(
            kmh(25.0),
            0.0,
            4.0,
            ContactLaw::Unilateral,
            TyreContact::Point,
        )
    };
    let r = simulate(&v, &road(band), &input).unwrap();
    let roll = r.dof_names.iter().position(|n| n == "phi").unwrap();
    (
        r.dofs[roll].iter().fold(0.0, |m, x| f64::max(m, x.abs())),
        r,
    )
}

#[test]
fn symmetric_obstacle_excites_no_roll() {
    let (roll, r) = max_roll(None);
    println!("symmetric: max |roll| {roll:e} rad");
    assert!(roll < 1e-9);
    // Left and right wheels of each axle carry identical loads.
    for pair in r.wheels.chunks(2) {
        for (a, b) in pair[0].load_n.iter().zip(&pair[1].load_n) {
            assert!((a - b).abs() < 1e-9 * a.abs().max(1.0));
        }
    }
}

#[test]
fn one_track_cushion_excites_roll_on_the_right() {
    let (roll, r) = max_roll(Some(Band {
        x_min_m: 0.2,
        x_max_m: 2.0,
    }));
    println!("one-sided: max |roll| {roll:e} rad");
    assert!(roll > 1e-3, "roll {roll}");
    // The right wheels (x = +0.76 m) cross the cushion: their road moves, the left's does not.
    for w in &r.wheels {
        let max_road = w.road_m.iter().fold(0.0, |m: f64, &z| m.max(z));
        match w.side {
            vehicle::Side::Right => assert!((max_road - 0.06).abs() < 1e-12),
            vehicle::Side::Left => assert_eq!(max_road, 0.0),
        }
    }
    // Roll positive = right side up: the right side rises first onto the cushion.
    let phi = r.dof_names.iter().position(|n| n == "phi").unwrap();
    let first = r.dofs[phi]
        .iter()
        .find(|x| x.abs() > 1e-4)
        .copied()
        .unwrap();
    assert!(first > 0.0);
}
