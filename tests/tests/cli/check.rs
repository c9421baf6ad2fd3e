//! `roadvib check`: derived numbers against independent arithmetic, and
//! the warnings and errors it must give.

use roadvib_tests::*;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

fn check_json(path: &str) -> serde_json::Value {
    let o = roadvib(BIN, &["check", path, "--json"]);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("json")
}

#[test]
fn check_of_the_validation_scenario_derives_the_right_numbers() {
    let d = check_json("scenarios/lombaert2003-plateau.toml");
    let s = &d["soil"];
    let n: Vec<u64> = s["grid_nodes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x.as_u64().unwrap())
        .collect();
    assert_eq!(s["cells"].as_u64().unwrap(), n[0] * n[1] * n[2]);
    // Asphalt (physics.md): E = 9150 MPa, nu = 0.33, rho = 2100 -> vp = 2541 m/s.
    let (e, nu, rho) = (9150e6_f64, 0.33_f64, 2100.0_f64);
    let vp = (e * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * rho)).sqrt();
    assert!((vp - 2541.0).abs() < 2.0, "{vp}");
    let dt = s["dt_s"].as_f64().unwrap();
    let h = s["h_m"].as_f64().unwrap();
    assert!(
        vp * dt / h <= 6.0 / (7.0 * 3f64.sqrt()) + 1e-12,
        "the 4th-order CFL limit is broken"
    );
    // The time step divides the 0.5 ms coupling window.
    let k = s["substeps_per_window"].as_f64().unwrap();
    assert!((k * dt - 0.0005).abs() < 1e-12);
    // Points per wavelength of loam 1: vs = sqrt(E / (2 (1 + nu) rho)) / (f h).
    let vs = (57e6_f64 / (2.0 * 1.33 * 1900.0)).sqrt();
    let want = vs / (40.0 * 0.25);
    let loam = s["points_per_wavelength"]
        .as_array()
        .unwrap()
        .iter()
        .find(|l| l["layer"] == "loam 1")
        .expect("loam 1");
    assert!(
        (loam["points_per_wavelength"].as_f64().unwrap() - want).abs() < 0.05,
        "{loam} vs {want}"
    );
    assert!(s["cost"]["estimated_soil_wall_s"].as_f64().unwrap() > 0.0);
    // The truck's crossing time: wheelbase 5.21 m plus the 1.9 m plateau at 30 km/h.
    let v = &d["passes"][0]["vehicles"][0];
    let crossing = v["crossing_s"].as_f64().unwrap();
    assert!(
        (crossing - (5.21 + 1.9) / (30.0 / 3.6)).abs() < 1e-9,
        "{crossing}"
    );
    let f = d["vehicles"][0]["undamped_hz"][0].as_f64().unwrap();
    assert!((f - 1.44).abs() < 0.01);
}

#[test]
fn check_warns_about_a_hump_shorter_than_the_tyre_with_point_contact() {
    let dir = scratch("check-short-hump");
    let text = std::fs::read_to_string(repo_root().join("scenarios/quick.toml"))
        .unwrap()
        .replace("vehicles/", &format!("{}/scenarios/vehicles/", repo_root().display()))
        .replace(
            "kind = \"plateau\"       # physics.md section 4: the validation traffic plateau\nstart_m = 0.0\nheight_m = 0.054\nup_ramp_m = 0.3\ntop_m = 1.3\ndown_ramp_m = 0.3",
            "kind = \"sine-hump\"\nstart_m = 0.0\nlength_m = 0.2\nheight_m = 0.03",
        );
    assert!(
        text.contains("length_m = 0.2"),
        "the quick scenario's road changed; update this test"
    );
    let path = dir.join("short.toml");
    std::fs::write(&path, text).unwrap();
    let o = roadvib(BIN, &["check", &path.to_string_lossy()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("shorter than the tyre footprint"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn run_refuses_a_scenario_that_check_rejects() {
    let out = scratch("check-refuse").join("out");
    let o = roadvib(
        BIN,
        &[
            "run",
            "scenarios/bad/scenario-half-domain-lane-offset.toml",
            "--out",
            &out.to_string_lossy(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(!out.exists());
    assert!(!std::path::PathBuf::from(format!("{}.incomplete", out.display())).exists());
}
