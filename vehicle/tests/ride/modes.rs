//! Modal analysis against physics.md and closed forms.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
use crate::common;

use crate::common::load;

#[test]
fn volvo_fl6_undamped_frequencies_match_physics_md() {
    let v = load("volvo-fl6.toml");
    let m = v.modes();
    let expected = [1.44, 1.87, 10.77, 12.36];
    println!("undamped Hz: {:?}", m.undamped_hz);
    for (got, want) in m.undamped_hz.iter().zip(expected) {
        assert!((got - want).abs() / want < 0.005, "{got} vs {want}");
    }
    let names: Vec<&str> = m.modes.iter().map(|m| m.name.as_str()).collect();
    assert_eq!(names, ["bounce", "pitch", "front hop", "rear hop"]);
}

#[test]
fn volvo_fl6_damped_poles_match_physics_md() {
    let v = load("volvo-fl6.toml");
    let m = v.modes();
    for p in &m.damped {
        println!(
            "pole Im {:.3} Hz, |lambda| {:.3} Hz, zeta {:.3}",
            p.freq_hz, p.natural_freq_hz, p.damping_ratio
        );
    }
    assert_eq!(m.damped.len(), 4);
    // physics.md: poles at about 1.44, 1.87, 10.44, 12.11 Hz (damped frequencies).
    let f = [1.44, 1.87, 10.44, 12.11];
    for i in 0..4 {
        assert!(
            (m.damped[i].freq_hz - f[i]).abs() / f[i] < 0.005,
            "pole {i}: {:?}",
            m.damped[i]
        );
    }
    // physics.md lists ratios of about 0.18, 0.20, 0.10, 0.15 without saying
    // which pole has which: compare as sets.
    let mut got: Vec<f64> = m.damped.iter().map(|p| p.damping_ratio).collect();
    got.sort_by(f64::total_cmp);
    let want = [0.10, 0.15, 0.18, 0.20];
    for i in 0..4 {
        assert!(
            (got[i] - want[i]).abs() < 0.01,
            "sorted ratios {got:?} vs {want:?}"
        );
    }
    // Which pole has which ratio: the first-order modal estimate
    // zeta_i ~ phi^T C phi / (2 w_i phi^T M phi), from the undamped shapes.
    let (mm, cc) = (v.mass_matrix(), v.damping_matrix());
    for (i, mode) in m.modes.iter().enumerate() {
        let phi = nalgebra::DVector::from_vec(mode.shape.clone());
        let w = 2.0 * std::f64::consts::PI * mode.freq_hz;
        let est = phi.dot(&(cc * &phi)) / (2.0 * w * phi.dot(&(mm * &phi)));
        println!("mode {} estimate zeta {est:.3}", mode.name);
        assert!(
            (m.damped[i].damping_ratio - est).abs() < 0.02,
            "pole {i}: {} vs estimate {est}",
            m.damped[i].damping_ratio
        );
    }
}

#[test]
fn quarter_car_frequencies_match_closed_form() {
    let v = load("quarter-car.toml");
    // 2x2 closed form: w^4 ms mu - w^2 (ms (ks + kt) + mu ks) + ks kt = 0.
    let (ms, mu, ks, kt): (f64, f64, f64, f64) = (2573.9, 400.0, 0.32e6, 1.5e6);
    let b = ms * (ks + kt) + mu * ks;
    let disc = (b * b - 4.0 * ms * mu * ks * kt).sqrt();
    let w2 = [(b - disc) / (2.0 * ms * mu), (b + disc) / (2.0 * ms * mu)];
    let m = v.modes();
    for i in 0..2 {
        let f = w2[i].sqrt() / (2.0 * std::f64::consts::PI);
        assert!(
            (m.undamped_hz[i] - f).abs() / f < 1e-10,
            "{} vs {f}",
            m.undamped_hz[i]
        );
    }
    assert_eq!(m.modes[0].name, "bounce");
    assert_eq!(m.modes[1].name, "wheel hop");
}

#[test]
fn full_car_modes_named_and_ascending() {
    let v = load("passenger-car.toml");
    let m = v.modes();
    println!("{}", serde_json_like(&m));
    assert_eq!(m.undamped_hz.len(), 7);
    assert!(m.undamped_hz.windows(2).all(|w| w[0] <= w[1]));
    let mut names: Vec<&str> = m.modes.iter().map(|m| m.name.as_str()).collect();
    names.sort();
    assert_eq!(
        names,
        [
            "bounce",
            "front hop",
            "front tramp",
            "pitch",
            "rear hop",
            "rear tramp",
            "roll"
        ]
    );
    // A full car built from a half-car's axles has the same bounce/pitch/hop
    // frequencies (roll and tramp added): compare with the Volvo as full car.
    let half = load("volvo-fl6.toml");
    let text = std::fs::read_to_string(common::vehicle_path("volvo-fl6.toml"))
        .unwrap()
        .replace("model = \"half-car\"", "model = \"full-car\"")
        .replace(
            "pitch_inertia_kg_m2 = 35000.0",
            "pitch_inertia_kg_m2 = 35000.0\nroll_inertia_kg_m2 = 8000.0",
        );
    let full = vehicle::Vehicle::from_toml_str(&text).unwrap();
    let fm = full.modes();
    for hm in half.modes().modes {
        let same = fm.modes.iter().find(|m| m.name == hm.name).unwrap();
        assert!(
            (same.freq_hz - hm.freq_hz).abs() < 1e-9 * hm.freq_hz,
            "{}",
            hm.name
        );
    }
}

fn serde_json_like(m: &vehicle::Modes) -> String {
    m.modes
        .iter()
        .map(|x| format!("{} {:.3} Hz", x.name, x.freq_hz))
        .collect::<Vec<_>>()
        .join(", ")
}

#[test]
fn modes_serialize_as_the_cli_prints_them() {
    let m = load("volvo-fl6.toml").modes();
    let j: serde_json::Value = serde_json::to_value(&m).unwrap();
    assert_eq!(j["undamped_hz"].as_array().unwrap().len(), 4);
    assert!(j["damped"][0]["freq_hz"].is_number() && j["damped"][0]["damping_ratio"].is_number());
    assert_eq!(j["modes"][0]["name"], "bounce");
    assert_eq!(j["modes"][3]["shape"].as_array().unwrap().len(), 4);
}
