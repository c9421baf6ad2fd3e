//! The README's first command: `roadvib run scenarios/quick.toml` runs end
//! to end and writes what the co-simulation issue promises, and the same
//! bytes with the FD grid split into slabs (`--soil-ranks 3`).

use roadvib_tests::*;
use std::path::Path;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

#[test]
fn the_quick_scenario_runs_end_to_end() {
    let out = scratch("quick").join("out");
    let o = run_ok(BIN, Path::new("scenarios/quick.toml"), &out, &[]);
    // The README's first command prints no warning about its own scenario.
    assert!(!stderr(&o).contains("warning"), "{}", stderr(&o));
    let s: serde_json::Value = summary(&out);
    assert_eq!(s["complete"], true);
    for key in ["h_m", "dt_s", "cells", "substeps_per_window"] {
        assert!(s["solver"][key].is_number(), "solver.{key} missing: {s}");
    }
    let passes = s["passes"].as_array().unwrap();
    assert_eq!(passes.len(), 2);
    assert_eq!(passes[0]["soil_pid"], passes[1]["soil_pid"]);
    let models: Vec<&str> = passes
        .iter()
        .map(|p| p["vehicles"][0]["model"].as_str().unwrap())
        .collect();
    assert_eq!(models, ["half-car", "full-car"]);
    for p in passes {
        let name = p["name"].as_str().unwrap();
        let (h, rows) = read_table(&out.join(name).join("receivers.csv"));
        assert_eq!(h[0], "time_s");
        assert!(h.contains(&"x4_vz_mm_s".to_string()));
        assert!(rows.len() > 100);
        let (ha, _) = read_table(&out.join(name).join("axle_loads.csv"));
        assert_eq!(ha[0], "time_s");
        let r = p["receivers"].as_array().unwrap();
        let z4 = r[0]["ppv_mm_s"]["z"].as_f64().unwrap();
        let z8 = r[1]["ppv_mm_s"]["z"].as_f64().unwrap();
        assert!(
            z4 > z8 && z8 > 0.0,
            "{name}: PPV falls with distance ({z4}, {z8})"
        );
    }
    // The 10-tonne truck shakes the ground more than the 1.6-tonne car.
    let z = |i: usize| passes[i]["receivers"][0]["ppv_mm_s"]["z"].as_f64().unwrap();
    assert!(z(0) > 3.0 * z(1), "truck {} vs car {}", z(0), z(1));
    // The FD grid split into 3 slabs along y (threads of the soil server,
    // halos exchanged between them) writes the same bytes.
    let split = scratch("quick-split").join("out");
    run_ok(
        BIN,
        Path::new("scenarios/quick.toml"),
        &split,
        &["--soil-ranks", "3"],
    );
    for p in passes {
        let name = p["name"].as_str().unwrap();
        for file in [
            "receivers.csv",
            "axle_loads.csv",
            "surface_peaks.csv",
            "surface_snapshots.csv",
        ] {
            let read = |dir: &Path| std::fs::read(dir.join(name).join(file)).unwrap();
            assert!(
                read(&out) == read(&split),
                "{name}/{file}: 3 slabs differ from one"
            );
        }
    }
}
