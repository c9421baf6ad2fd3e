//! Shared helpers for the integration tests.
#![allow(dead_code)]

use std::path::PathBuf;

use vehicle::Vehicle;
use vehicle::road::{ObstacleSpec, Road, RoadSpec};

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
pub fn plateau_road(start_m: f64) -> Road {
    let spec = RoadSpec {
        obstacles: vec![ObstacleSpec::Plateau {
            start_m,
            band: None,
            height_m: 0.054,
            up_ramp_m: 0.3,
            top_m: 1.3,
            down_ramp_m: 0.3,
        }],
        roughness: None,
    };
    Road::build(&spec, std::path::Path::new(".")).expect("valid road")
}

/// The short sinusoidal hump of physics.md case 2 (0.42 m long, 0.05 m high).
pub fn sine_hump_road(start_m: f64) -> Road {
    let spec = RoadSpec {
        obstacles: vec![ObstacleSpec::SineHump {
            start_m,
            band: None,
            length_m: 0.42,
            height_m: 0.05,
        }],
        roughness: None,
    };
    Road::build(&spec, std::path::Path::new(".")).expect("valid road")
}

/// km/h to m/s.
pub fn kmh(v: f64) -> f64 {
    v / 3.6
}
