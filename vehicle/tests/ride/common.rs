//! Shared helpers for the integration tests (and the benchmarks, which
//! include this file as a module).
#![allow(dead_code)]

use std::path::PathBuf;

use vehicle::road::{ObstacleSpec, Road, RoadSpec, TyreContact};
use vehicle::sim::PassInput;
use vehicle::{ContactLaw, Vehicle};

/// Path of a file in `scenarios/vehicles/`.
pub fn vehicle_path(name: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
        .join("../scenarios/vehicles")
        .join(name)
}

/// Loads a vehicle file from `scenarios/vehicles/`.
pub fn load(name: &str) -> Vehicle {
    let text = std::fs::read_to_string(vehicle_path(name)).expect("vehicle file readable");
    Vehicle::from_toml_str(&text).expect("vehicle file valid")
}

/// The validation plateau of physics.md (0.054 m; 0.3 up, 1.3 top, 0.3 down) at `start_m`.
pub fn plateau(start_m: f64) -> ObstacleSpec {
    ObstacleSpec::Plateau {
        start_m,
        band: None,
        height_m: 0.054,
        up_ramp_m: 0.3,
        top_m: 1.3,
        down_ramp_m: 0.3,
    }
}

/// The short sinusoidal hump of physics.md case 2 (0.42 m long, 0.05 m high) at `start_m`.
pub fn sine_hump(start_m: f64) -> ObstacleSpec {
    ObstacleSpec::SineHump {
        start_m,
        band: None,
        length_m: 0.42,
        height_m: 0.05,
    }
}

/// A road of the one obstacle `o`, without roughness.
pub fn road_of(o: ObstacleSpec) -> Road {
    let spec = RoadSpec {
        obstacles: vec![o],
        roughness: None,
    };
    Road::build(&spec, std::path::Path::new(".")).expect("valid road")
}

/// The validation plateau of physics.md at `start_m`, alone on the road.
pub fn plateau_road(start_m: f64) -> Road {
    road_of(plateau(start_m))
}

/// The short sinusoidal hump of physics.md case 2 at `start_m`, alone on the road.
pub fn sine_hump_road(start_m: f64) -> Road {
    road_of(sine_hump(start_m))
}

/// A pass from y = 0 at the time step 0.5 ms: at `speed_m_s`, `lane_offset_m`
/// off the centre line, for `duration_s`, with `contact` and `tyre`.
pub fn pass_input(
    speed_m_s: f64,
    lane_offset_m: f64,
    duration_s: f64,
    contact: ContactLaw,
    tyre: TyreContact,
) -> PassInput {
    PassInput {
        speed_m_s,
        lane_offset_m,
        start_y_m: 0.0,
        duration_s,
        dt_s: 0.5e-3,
        contact,
        tyre,
    }
}

/// One pass of the four-speed sweep over [`plateau_road`] at 10 m, at
/// `speed_m_s` on the centre line, unilateral point contact: until the rear
/// axle is past the plateau's end, plus 3 s of decay.
pub fn sweep_input(speed_m_s: f64) -> PassInput {
    pass_input(
        speed_m_s,
        0.0,
        (10.0 + 1.9 + 1.49) / speed_m_s + 3.0,
        ContactLaw::Unilateral,
        TyreContact::Point,
    )
}

/// km/h to m/s.
pub fn kmh(v: f64) -> f64 {
    v / 3.6
}
