//! Broken vehicle files, road specs and pass inputs: each error names the key
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
//! (and line/column for TOML syntax and schema errors).
use crate::common;

use vehicle::road::{RoadSpec, TyreContact};
use vehicle::sim::{PassInput, simulate};
use vehicle::{ContactLaw, Vehicle, VehicleFileError};

fn volvo_text() -> String {
    std::fs::read_to_string(common::vehicle_path("volvo-fl6.toml")).unwrap()
}

fn vehicle_err(text: &str) -> (VehicleFileError, String) {
    let e = Vehicle::from_toml_str(text).unwrap_err();
    let msg = e.to_string();
    println!("{msg}\n---");
    (e, msg)
}

#[test]
fn negative_mass_names_key_value_and_range() {
    let (e, msg) = vehicle_err(&volvo_text().replace("mass_kg = 9000.0", "mass_kg = -9000.0"));
    assert!(matches!(e, VehicleFileError::Invalid(_)));
    assert!(msg.contains("body.mass_kg") && msg.contains("-9000") && msg.contains("> 0"));
}

#[test]
fn zero_tyre_stiffness_names_axle() {
    let (_, msg) = vehicle_err(
        &volvo_text().replace("tyre_stiffness_n_m = 3.0e6", "tyre_stiffness_n_m = 0.0"),
    );
    assert!(msg.contains("axle[1].tyre_stiffness_n_m") && msg.contains("> 0"));
}

#[test]
fn unknown_key_names_key_and_line() {
    let (e, msg) =
        vehicle_err(&volvo_text().replace("track_m = 2.0", "track_m = 2.0\ntrack_width = 2.0"));
    assert!(matches!(e, VehicleFileError::Parse(_)));
    assert!(msg.contains("track_width") && msg.contains("line"), "{msg}");
}

#[test]
fn wrong_type_names_line_and_column() {
    let (_, msg) = vehicle_err(&volvo_text().replace("mass_kg = 9000.0", "mass_kg = \"heavy\""));
    assert!(
        msg.contains("line") && msg.contains("column") && msg.contains("mass_kg"),
        "{msg}"
    );
}

#[test]
fn missing_and_wrong_version() {
    let (_, msg) = vehicle_err(&volvo_text().replace("version = 1\n", ""));
    assert!(msg.contains("version"));
    let (_, msg) = vehicle_err(&volvo_text().replace("version = 1\n", "version = 2\n"));
    assert!(msg.contains("version") && msg.contains('2'));
}

#[test]
fn model_specific_keys_checked() {
    let (_, msg) =
        vehicle_err(&volvo_text().replace("model = \"half-car\"", "model = \"full-car\""));
    assert!(msg.contains("body.roll_inertia_kg_m2"));
    let (_, msg) =
        vehicle_err(&volvo_text().replace("model = \"half-car\"", "model = \"unicycle\""));
    assert!(msg.contains("unicycle") && msg.contains("line"));
    let (_, msg) = vehicle_err(&volvo_text().replace("cg_offset_m = -1.49", "cg_offset_m = 1.49"));
    assert!(msg.contains("axle[1].cg_offset_m"));
    let (_, msg) =
        vehicle_err(&volvo_text().replace("contact = \"linear\"", "contact = \"sticky\""));
    assert!(msg.contains("sticky") && msg.contains("line"));
}

fn road_err(text: &str) -> String {
    #[derive(serde::Deserialize)]
    #[serde(deny_unknown_fields)]
    struct Scenario {
        road: RoadSpec,
    }
    let msg = match toml::from_str::<Scenario>(text) {
        Err(e) => e.to_string(),
        Ok(s) => s.road.validate().unwrap_err().to_string(),
    };
    println!("{msg}\n---");
    msg
}

#[test]
fn broken_road_specs() {
    let plateau = "[[road.obstacle]]\nkind = \"plateau\"\nstart_m = 10.0\nheight_m = 0.054\nup_ramp_m = 0.3\ntop_m = 1.3\ndown_ramp_m = 0.3\n";
    let msg = road_err(&format!("{plateau}colour = \"red\"\n"));
    assert!(msg.contains("colour") && msg.contains("line"));
    let msg = road_err(&plateau.replace("up_ramp_m = 0.3", "up_ramp_m = -0.3"));
    assert!(msg.contains("road.obstacle[0].up_ramp_m") && msg.contains("-0.3"));
    let msg = road_err(&plateau.replace("height_m = 0.054", "height_m = \"tall\""));
    assert!(msg.contains("line") && msg.contains("height_m"));
    let msg = road_err(&plateau.replace("plateau", "pothole"));
    assert!(msg.contains("pothole"));
    let overlap = format!(
        "{plateau}{}",
        plateau.replace("start_m = 10.0", "start_m = 11.0")
    );
    let msg = road_err(&overlap);
    assert!(msg.contains("road.obstacle[1].start_m") && msg.contains("overlapping"));
    // Same place, disjoint bands: allowed.
    let banded = format!(
        "{}band = {{ x_min_m = -2.0, x_max_m = 0.0 }}\n{}band = {{ x_min_m = 0.5, x_max_m = 2.0 }}\n",
        plateau, plateau
    );
    #[derive(serde::Deserialize)]
    struct S {
        road: RoadSpec,
    }
    let s: S = toml::from_str(&banded).unwrap();
    s.road.validate().unwrap();
    let msg = road_err(&format!(
        "{plateau}band = {{ x_min_m = 1.0, x_max_m = 0.5 }}\n"
    ));
    assert!(msg.contains("road.obstacle[0].band.x_max_m"));
    let msg = road_err("[road.roughness]\nclass = \"C\"\ngd_n0_m3 = 1e-4\nseed = 1\n");
    assert!(msg.contains("road.roughness.gd_n0_m3"));
    let msg = road_err("[road.roughness]\nclass = \"Z\"\nseed = 1\n");
    assert!(msg.contains("Z") && msg.contains("line"));
    let msg = road_err("[road.roughness]\nclass = \"C\"\nseed = 1\nn_min_cycles_m = 3.0\n");
    assert!(msg.contains("road.roughness.n_max_cycles_m"));
    let msg = road_err("[road.roughness]\nclass = \"C\"\nseed = 1\nlength_m = 0.2\n");
    assert!(msg.contains("road.roughness.length_m"));
}

#[test]
fn tyre_contact_serde_and_validation() {
    #[derive(serde::Deserialize)]
    struct T {
        tyre: TyreContact,
    }
    assert_eq!(
        toml::from_str::<T>("tyre = \"point\"").unwrap().tyre,
        TyreContact::Point
    );
    assert_eq!(
        toml::from_str::<T>("tyre = { footprint_m = 0.25 }")
            .unwrap()
            .tyre,
        TyreContact::Footprint { length_m: 0.25 }
    );
    let msg = toml::from_str::<T>("tyre = \"wide\"")
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("wide") && msg.contains("line"));
    let msg = toml::from_str::<T>("tyre = { length = 0.2 }")
        .err()
        .unwrap()
        .to_string();
    assert!(msg.contains("length") && msg.contains("footprint_m"));
    let msg = TyreContact::Footprint { length_m: -1.0 }
        .validate("tyre")
        .unwrap_err()
        .to_string();
    assert!(msg.contains("tyre.footprint_m"));
}

#[test]
fn bad_pass_input_and_stepper() {
    let v = common::load("volvo-fl6.toml");
    let mut input = PassInput {
        speed_m_s: 8.0,
        lane_offset_m: 0.0,
        start_y_m: 0.0,
        duration_s: 1.0,
        dt_s: -1e-3,
        contact: ContactLaw::Linear,
        tyre: TyreContact::Point,
    };
    let msg = simulate(&v, &vehicle::road::Road::flat(), &input)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("dt_s") && msg.contains("-0.001"));
    input.dt_s = 1e-3;
    input.speed_m_s = f64::NAN;
    let msg = simulate(&v, &vehicle::road::Road::flat(), &input)
        .unwrap_err()
        .to_string();
    assert!(msg.contains("speed_m_s"));
    let mut st = vehicle::sim::Stepper::new(&v, ContactLaw::Unilateral, 1e-3).unwrap();
    let msg = st.try_step(&[0.0; 3]).unwrap_err().to_string();
    assert!(msg.contains("road_height_m_per_wheel") && msg.contains('4'));
    assert!(vehicle::sim::Stepper::new(&v, ContactLaw::Linear, 0.0).is_err());
}
