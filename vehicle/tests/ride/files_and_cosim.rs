//! Every shipped vehicle file parses; the documented road example parses;
//! driving the Stepper window by window reproduces `simulate`.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use crate::common::{kmh, load, pass_input, plateau_road};
use vehicle::road::{Road, RoadSpec, TyreContact};
use vehicle::sim::{Stepper, simulate};
use vehicle::{ContactLaw, ModelKind};

#[test]
fn shipped_vehicle_files_parse() {
    let expect = [
        ("volvo-fl6.toml", ModelKind::HalfCar, ContactLaw::Linear),
        ("volvo-fl6-air.toml", ModelKind::HalfCar, ContactLaw::Linear),
        (
            "volvo-fl6-leaf.toml",
            ModelKind::HalfCar,
            ContactLaw::Linear,
        ),
        (
            "passenger-car.toml",
            ModelKind::FullCar,
            ContactLaw::Unilateral,
        ),
        (
            "quarter-car.toml",
            ModelKind::QuarterCar,
            ContactLaw::Unilateral,
        ),
    ];
    for (file, kind, contact) in expect {
        let v = load(file);
        assert_eq!(v.model_kind(), kind, "{file}");
        assert_eq!(v.default_contact(), contact, "{file}");
        let m = v.modes();
        println!(
            "{file}: {} ({} wheels) modes {:?}",
            v.name(),
            v.wheels().len(),
            m.undamped_hz
                .iter()
                .map(|f| (f * 100.0).round() / 100.0)
                .collect::<Vec<_>>()
        );
    }
    let car = load("passenger-car.toml");
    assert!((car.total_mass_kg() - 1611.0).abs() < 1e-9);
    // The stiffer leaf spring raises the body frequencies above the air suspension's.
    let air = load("volvo-fl6-air.toml").modes();
    let leaf = load("volvo-fl6-leaf.toml").modes();
    assert!(leaf.undamped_hz[0] > air.undamped_hz[0] && leaf.undamped_hz[1] > air.undamped_hz[1]);
}

#[test]
fn documented_road_example_parses() {
    let text = r#"
[road]
[[road.obstacle]]
kind = "plateau"
start_m = 20.0
height_m = 0.054
up_ramp_m = 0.3
top_m = 1.3
down_ramp_m = 0.3

[[road.obstacle]]
kind = "sine-hump"
start_m = 60.0
length_m = 0.42
height_m = 0.05
band = { x_min_m = 0.0, x_max_m = 2.0 }

[[road.obstacle]]
kind = "circular-hump"
start_m = 80.0
chord_m = 3.7
height_m = 0.1

[road.roughness]
class = "C"
seed = 42
length_m = 1024.0
n_min_cycles_m = 0.011
n_max_cycles_m = 2.83
same_seed_both_tracks = false
"#;
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Scenario {
        road: RoadSpec,
    }
    let s: Scenario = toml::from_str(text).unwrap();
    assert_eq!(s.road.obstacles.len(), 3);
    let road = Road::build(&s.road, std::path::Path::new(".")).unwrap();
    let z = road.height_m(21.0, 1.0, vehicle::Side::Right);
    assert!((z - 0.054).abs() < 0.05, "plateau plus roughness: {z}");
    // An empty [road] is a flat road, as is RoadSpec::default().
    let flat: Scenario = toml::from_str("[road]\n").unwrap();
    assert_eq!(flat.road, RoadSpec::default());
}

#[test]
fn window_by_window_stepping_reproduces_simulate() {
    let v = load("volvo-fl6.toml");
    let road = plateau_road(10.0);
    let foot = TyreContact::Footprint { length_m: 0.25 };
    let input = pass_input(kmh(30.0), 0.5, 3.0, ContactLaw::Unilateral, foot);
    let r = simulate(&v, &road, &input).unwrap();
    let mut st = Stepper::new(&v, ContactLaw::Unilateral, input.dt_s).unwrap();
    let wheels = v.wheels();
    let n = r.time_s.len();
    let mut zr = vec![0.0; wheels.len()];
    // Windows of 200 steps, as a co-simulation would drive it.
    let mut i = 1;
    while i < n {
        for _ in 0..200.min(n - i) {
            let t = i as f64 * input.dt_s;
            for (w, g) in wheels.iter().enumerate() {
                let y = input.start_y_m + input.speed_m_s * t + g.y_offset_m;
                zr[w] =
                    road.tyre_height_m(y, input.lane_offset_m + g.x_offset_m, g.side, input.tyre);
            }
            let f = st.try_step(&zr).unwrap();
            for w in 0..wheels.len() {
                assert_eq!(
                    f[w].to_bits(),
                    r.wheels[w].load_n[i].to_bits(),
                    "step {i} wheel {w}"
                );
            }
            i += 1;
        }
    }
    assert!((st.time_s() - 3.0).abs() < 1e-9);
}
