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
    // The default grid: blocks, the top one's nodes first, their cells in all.
    let blocks = s["blocks"].as_array().unwrap();
    assert_eq!(blocks.len(), 2, "{blocks:?}");
    let nodes = |b: &serde_json::Value| -> u64 {
        b["nodes"]
            .as_array()
            .unwrap()
            .iter()
            .map(|x| x.as_u64().unwrap())
            .product()
    };
    assert_eq!(nodes(&blocks[0]), n[0] * n[1] * n[2]);
    assert_eq!(
        s["cells"].as_u64().unwrap(),
        blocks.iter().map(nodes).sum::<u64>()
    );
    // P speeds (physics.md): vp = sqrt(E (1 - nu) / ((1 + nu) (1 - 2 nu) rho)).
    let vp = |e_mpa: f64, nu: f64, rho: f64| {
        (e_mpa * 1e6 * (1.0 - nu) / ((1.0 + nu) * (1.0 - 2.0 * nu) * rho)).sqrt()
    };
    let asphalt = vp(9150.0, 0.33, 2100.0);
    assert!((asphalt - 2541.0).abs() < 2.0, "{asphalt}");
    // The 4th-order CFL limit in every part at its own step: the pavement
    // region (the asphalt), the top block (loam 3, the fastest subgrade
    // layer above 2 m) and the coarse block (layer 5).
    let limit = 6.0 / (7.0 * 3f64.sqrt()) + 1e-12;
    let h = s["h_m"].as_f64().unwrap();
    let region = &s["pavement_region"];
    let dt_region = region["dt_s"].as_f64().unwrap();
    assert!(
        asphalt * dt_region / h <= limit,
        "the pavement region's step"
    );
    let top = blocks[0]["dt_s"].as_f64().unwrap();
    assert!(
        vp(223.0, 0.33, 1900.0) * top / h <= limit,
        "the top block's step"
    );
    assert!(
        asphalt * top / h > limit,
        "the top block steps past the asphalt's limit"
    );
    let low = &blocks[1];
    assert!(
        vp(1288.0, 0.47, 2000.0) * low["dt_s"].as_f64().unwrap() / low["h_m"].as_f64().unwrap()
            <= limit,
        "the coarse block's step"
    );
    let dt = s["dt_s"].as_f64().unwrap();
    assert_eq!(dt, top);
    assert_eq!(s["time_stepping"], "local", "the parts at their own steps");
    // The time step divides the 0.5 ms coupling window, the region's and
    // the coarse block's divide it.
    let k = s["substeps_per_window"].as_f64().unwrap();
    assert!((k * dt - 0.0005).abs() < 1e-12);
    for sub in [dt_region, low["dt_s"].as_f64().unwrap()] {
        let r = dt / sub;
        assert!(
            (r - r.round()).abs() < 1e-9 && r.round() as u64 % 2 == 1,
            "{r}"
        );
    }
    // The bar: at least 10 times fewer cell updates than the
    // uniform grid at one step.
    let ratio = s["uniform_cell_updates"].as_f64().unwrap() / s["cell_updates"].as_f64().unwrap();
    assert!(ratio >= 10.0, "{ratio}");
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

/// The README's first scenario checks clean: a newcomer's first command
/// prints no warning.
#[test]
fn quick_scenario_checks_without_a_warning() {
    let d = check_json("scenarios/quick.toml");
    assert_eq!(d["warnings"], serde_json::json!([]), "{}", d["warnings"]);
    let o = roadvib(BIN, &["check", "scenarios/quick.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(!out.contains("warning:"), "{out}");
    assert!(out.contains("ok: 0 warning(s)"), "{out}");
}

/// An explicit grid block whose first ghost row and top have a layer's
/// top between them is a warning of `check` and of the run's log, naming
/// the key: quick.toml with a block of 1 m cells from 3.0 m, over layer
/// 4's top at 2.5 m (the layout that blew up 0.85 s into a pass).
#[test]
fn a_block_interface_across_a_layer_top_is_a_warning() {
    let path = quick_with_a_block("check-block-hazard", 3.0);
    let d = check_json(&path);
    let w = warnings_with(&d, "soil.grid.block[0].top_m = 3 m");
    assert_eq!(w.len(), 1, "{}", d["warnings"]);
    assert!(
        w[0].contains("at 2.5 m") && w[0].contains("top_m >= 4.5 m"),
        "{}",
        w[0]
    );
    let o = roadvib(BIN, &["check", &path]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stdout(&o).contains("warning: soil.grid.block[0].top_m = 3 m"),
        "{}",
        stdout(&o)
    );
}

/// quick.toml with its text edited; the vehicle paths made absolute so the
/// copy can live in a scratch folder.
fn quick_variant(name: &str, edits: &[(&str, &str)]) -> String {
    let mut text = std::fs::read_to_string(repo_root().join("scenarios/quick.toml"))
        .unwrap()
        .replace(
            "vehicles/",
            &format!("{}/scenarios/vehicles/", repo_root().display()),
        );
    for (from, to) in edits {
        assert!(
            text.contains(from),
            "quick.toml has no {from:?}; update this test"
        );
        text = text.replace(from, to);
    }
    let path = scratch(name).join("variant.toml");
    std::fs::write(&path, text).unwrap();
    path.to_string_lossy().into_owned()
}

/// Receivers near reflecting boundaries give one warning line for all of
/// them, with each receiver's distances: quick.toml with dashpots puts x4
/// 6 m and x8 2 m from the lateral face (x_extent 10 m), both 8 m from the
/// bottom, all within one shear wavelength (106.2 m/s at 10 Hz = 10.6 m).
#[test]
fn boundary_warnings_are_one_line_listing_the_receivers() {
    let path = quick_variant(
        "check-dashpot",
        &[("absorbing = \"pml\"", "absorbing = \"dashpot\"")],
    );
    let d = check_json(&path);
    let w: Vec<&str> = d["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .map(|w| w.as_str().unwrap())
        .collect();
    let near: Vec<&&str> = w
        .iter()
        .filter(|w| w.contains("boundary that reflects"))
        .collect();
    assert_eq!(near.len(), 1, "{w:?}");
    for piece in [
        "(dashpot)",
        "10.62 m",
        "\"x4\" (lateral 6.00 m",
        "\"x8\" (lateral 2.00 m",
        "bottom 8.00 m",
    ] {
        assert!(near[0].contains(piece), "{piece:?} missing in {}", near[0]);
    }
    // The PML wants two cells (1 m) only: x8 moved to 0.5 m from it warns,
    // x4 at 6 m does not.
    let path = quick_variant("check-pml-edge", &[("x_m = 8.0", "x_m = 9.5")]);
    let d = check_json(&path);
    let w = d["warnings"].as_array().unwrap();
    assert_eq!(w.len(), 1, "{w:?}");
    let w = w[0].as_str().unwrap();
    assert!(w.contains("two cells (1.00 m) to the PML"), "{w}");
    assert!(
        w.contains("\"x8\" (lateral 0.50 m)") && !w.contains("x4"),
        "{w}"
    );
}

/// `run --dry-run` prints the processes, the files and the cost, writes
/// nothing and exits 0.
#[test]
fn run_dry_run_prints_the_plan_and_writes_nothing() {
    let out = scratch("dry-run").join("out");
    let o = roadvib(
        BIN,
        &[
            "run",
            "scenarios/quick.toml",
            "--out",
            &out.to_string_lossy(),
            "--dry-run",
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let s = stdout(&o);
    for piece in [
        "nothing is computed or written",
        "`roadvib soil serve`",
        "`roadvib vehicle run`",
        "pass truck-30kmh: 1.20 s simulated, volvo-fl6 at 30 km/h",
        "pass car-30kmh",
        "summary.json, report.md",
        "truck-30kmh/: receivers.csv, axle_loads.csv",
        "vehicle.volvo-fl6.log",
        "36975 cells",
        "estimated ground wall time",
    ] {
        assert!(s.contains(piece), "{piece:?} missing in {s}");
    }
    assert!(!out.exists(), "a dry run wrote {}", out.display());
    assert!(!std::path::PathBuf::from(format!("{}.incomplete", out.display())).exists());
}

/// quick.toml with one explicit grid block of twice its spacing from
/// `top_m`.
fn quick_with_a_block(name: &str, top_m: f64) -> String {
    let block = format!(
        "[soil.grid]\nkind = \"blocks\"\n[[soil.grid.block]]\ntop_m = {top_m:.1}\nfactor = 2\n\n[soil.damping]"
    );
    quick_variant(name, &[("[soil.damping]", &block)])
}

/// The warnings of a `check --json` value that contain `part`.
fn warnings_with<'a>(d: &'a serde_json::Value, part: &str) -> Vec<&'a str> {
    d["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|w| w.as_str())
        .filter(|w| w.contains(part))
        .collect()
}

/// A grid of blocks is laid out and printed block by block, without the
/// warning it carried while the blocks differed from the uniform grid on
/// the validation pass (they now agree within 0.5 % in PPV vz and 2.1 % in
/// vx, soil/PERFORMANCE.md), nor one about its interface (from 4.0 m, clear
/// of layer 4's top at 2.5 m).
#[test]
fn grid_blocks_are_laid_out_without_a_warning() {
    let path = quick_with_a_block("check-blocks", 4.0);
    let d = check_json(&path);
    let w = warnings_with(&d, "soil.grid");
    assert!(w.is_empty(), "{}", d["warnings"]);
    assert!(
        d["soil"]["blocks"].as_array().unwrap().len() == 2,
        "{}",
        d["soil"]
    );
}

/// A pavement region that reaches into the lateral absorbing layers goes
/// without its own time step under the default time stepping: `check`
/// says so in one warning line, and `--json` carries the reason under
/// `pavement_region_not_carried` (null when the region is carried).
#[test]
fn check_warns_when_the_pavement_region_goes_without_its_own_step() {
    let d = check_json("scenarios/quick.toml");
    assert!(
        d["soil"]["pavement_region_not_carried"].is_null(),
        "{}",
        d["soil"]
    );
    let path = quick_variant(
        "check-region-not-carried",
        &[
            ("x_extent_m = 10.0", "x_extent_m = 3.5"),
            ("x_m = 4.0", "x_m = 1.0"),
            ("x_m = 8.0", "x_m = 2.0"),
        ],
    );
    let d = check_json(&path);
    let why = d["soil"]["pavement_region_not_carried"]
        .as_str()
        .unwrap_or_else(|| panic!("no reason in {}", d["soil"]));
    assert!(why.contains("soil.x_extent_m"), "{why}");
    assert!(d["soil"]["pavement_region"].is_null(), "{}", d["soil"]);
    let w: Vec<&str> = d["warnings"]
        .as_array()
        .unwrap()
        .iter()
        .filter_map(|x| x.as_str())
        .collect();
    assert_eq!(w, [why], "{}", d["warnings"]);
    // local exactly when a part steps at its own rate: here only the
    // deeper blocks could
    let b = d["soil"]["blocks"].as_array().unwrap();
    let own = b.iter().any(|x| x["dt_s"] != b[0]["dt_s"]);
    let want = if own { "local" } else { "global" };
    assert_eq!(d["soil"]["time_stepping"], want, "{}", d["soil"]);
    let o = roadvib(BIN, &["check", &path]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(out.contains(&format!("warning: {why}")), "{out}");
}
