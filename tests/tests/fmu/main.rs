//! FMU vehicles end to end: roadvib's own quarter-car FMUs (C, FMI 2.0 and
//! FMI 3.0 co-simulation, `tests/fmu/quarter_car/` and
//! `tests/fmu/quarter_car_fmi3/`) built with the system C compiler and zipped
//! here, then run by the real binary: against the built-in quarter-car (with
//! road heights or tyre deflections as inputs), beside a built-in vehicle in
//! one co-simulated pass, listed by `check`, refused when its description does
//! not fit, and crashing without taking the soil with it.

mod build;

use build::{FmuVariant, fmu};
use roadvib_tests::*;
use std::path::Path;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// The parameters of scenarios/vehicles/quarter-car.toml (the FMU's start
/// values are the same numbers, written in its own files).
const M_S_KG: f64 = 2573.9;
const M_U_KG: f64 = 400.0;
const G_M_S2: f64 = 9.81;

/// The outputs of both quarter-car FMUs, in the order of their descriptions.
const OUTPUTS: [&str; 4] = [
    "tyre_force_left_n",
    "tyre_force_right_n",
    "body_z_m",
    "axle_z_m",
];

/// The axle mapping of the quarter-car FMUs' road-height inputs.
const ROAD_MAPPING: &str = "road_inputs = [\"road_left_m\", \"road_right_m\"]\n";

/// The axle mapping of the FMI 3.0 quarter-car's tyre-deflection inputs:
/// both wheels hang on the one axle, so they share its height output.
const DEFLECTION_MAPPING: &str = "tyre_deflection_inputs = [\"tyre_deflection_left_m\", \"tyre_deflection_right_m\"]\nwheel_z_outputs = [\"axle_z_m\", \"axle_z_m\"]\n";

/// An FMU vehicle table for `[[pass]]`: the quarter-car FMU's two wheels on
/// one axle of track 2 m, as the built-in quarter-car's, taking road heights.
fn fmu_vehicle(fmu: &Path, name: &str, y0: f64, extra: &str) -> String {
    fmu_vehicle_mapped(fmu, name, y0, extra, ROAD_MAPPING)
}

/// As [`fmu_vehicle`] with the inputs' `mapping` lines of the axle table.
fn fmu_vehicle_mapped(fmu: &Path, name: &str, y0: f64, extra: &str, mapping: &str) -> String {
    format!(
        r#"[[pass.vehicle]]
fmu = "{}"
name = "{name}"
speed_kmh = 30.0
start_y_m = {y0}
{extra}
[[pass.vehicle.axle]]
name = "axle"
cg_offset_m = 0.0
track_m = 2.0
{mapping}force_outputs = ["tyre_force_left_n", "tyre_force_right_n"]
"#,
        fmu.display()
    )
}

/// The sprung mass (kg) the check tests give the FMU through the scenario's
/// parameters: heavier than its start value.
const HEAVIER_M_S_KG: f64 = 3000.0;

/// [`fmu_vehicle`] named `fmu` from y = -2 m with its body made
/// [`HEAVIER_M_S_KG`] and the parameter entries `more`.
fn heavier_fmu_vehicle(fmu: &Path, more: &str, mapping: &str) -> String {
    let params = format!("parameters = {{ m_s_kg = {HEAVIER_M_S_KG}{more} }}");
    fmu_vehicle_mapped(fmu, "fmu", -2.0, &params, mapping)
}

fn builtin_vehicle(name: &str, y0: f64) -> String {
    format!(
        "[[pass.vehicle]]\nfile = \"{}/scenarios/vehicles/quarter-car.toml\"\nname = \"{name}\"\nspeed_kmh = 30.0\nstart_y_m = {y0}\n",
        repo_root().display()
    )
}

/// A `[[pass]]` table `name` with the keys `keys` (each line ended) and the
/// vehicle tables `vehicles`.
fn pass(name: &str, keys: &str, vehicles: &[String]) -> String {
    format!("[[pass]]\nname = \"{name}\"\n{keys}{}", vehicles.concat())
}

/// A road-only scenario (no ground): the short sine hump at 2 m.
fn road_scenario(passes: &str) -> String {
    format!(
        "version = 1\nname = \"fmu-road\"\n[simulation]\nwindow_s = 0.0005\nduration_s = 1.2\n[road]\n[[road.obstacle]]\nkind = \"sine-hump\"\nstart_m = 2.0\nlength_m = 0.42\nheight_m = 0.05\n\n{passes}"
    )
}

/// Column `col` of a CSV table.
fn column(path: &Path, col: &str) -> Vec<f64> {
    let (h, rows) = read_table(path);
    let c = h
        .iter()
        .position(|x| x == col)
        .unwrap_or_else(|| panic!("{}: no column {col} in {h:?}", path.display()));
    rows.iter().map(|r| r[c]).collect()
}

/// `roadvib axle-loads scn --out out`.
fn axle_loads(scn: &Path, out: &Path) -> std::process::Output {
    let s = scn.to_string_lossy().into_owned();
    let o = out.to_string_lossy().into_owned();
    roadvib(BIN, &["axle-loads", &s, "--out", &o])
}

/// `roadvib check` of the road scenario with `passes`, written in the
/// scratch folder `name`: its `--json` object and its text form, both of
/// which must succeed.
fn check(name: &str, passes: &str) -> (serde_json::Value, String) {
    let (scn, _) = write_scenario(name, &road_scenario(passes));
    let s = scn.to_string_lossy().into_owned();
    let r = roadvib(BIN, &["check", &s, "--json"]);
    assert!(r.status.success(), "{}", stderr(&r));
    let v: serde_json::Value = serde_json::from_str(&stdout(&r)).expect("json");
    let r = roadvib(BIN, &["check", &s]);
    assert!(r.status.success(), "{}", stderr(&r));
    (v, stdout(&r))
}

/// The `name`s of the variables in the list `key` of an FMU vehicle of
/// `check --json`.
fn variable_names(fmu: &serde_json::Value, key: &str) -> Vec<String> {
    fmu[key]
        .as_array()
        .unwrap()
        .iter()
        .map(|x| x["name"].as_str().unwrap().to_string())
        .collect()
}

/// Largest difference of two load histories relative to the largest
/// dynamic swing of the reference around its static load `static_n`.
fn rel_to_swing(fmu: &[f64], reference: &[f64], static_n: f64) -> f64 {
    assert_eq!(fmu.len(), reference.len());
    let swing = reference
        .iter()
        .map(|p| (p - static_n).abs())
        .fold(0.0, f64::max);
    assert!(swing > 1000.0, "the hump excites the axle ({swing} N)");
    fmu.iter()
        .zip(reference)
        .map(|(a, b)| (a - b).abs())
        .fold(0.0, f64::max)
        / swing
}

/// Runs the FMU `variant` with `mapping` and the parameters `params`
/// (TOML inline-table entries) beside the built-in quarter-car over the hump,
/// once with linear tyres and once with lift-off, and returns the largest
/// difference of the two axle loads relative to the dynamic swing.
fn difference_to_builtin(label: &str, variant: FmuVariant, mapping: &str, params: &str) -> f64 {
    let fmu = fmu(variant);
    let with = |more: &str| {
        let all: Vec<&str> = [params, more]
            .into_iter()
            .filter(|p| !p.is_empty())
            .collect();
        if all.is_empty() {
            String::new()
        } else {
            format!("parameters = {{ {} }}", all.join(", "))
        }
    };
    let with_builtin = |name: &str, contact: &str, more: &str| {
        pass(
            name,
            &format!("contact = \"{contact}\"\n"),
            &[
                builtin_vehicle("builtin", -2.0),
                fmu_vehicle_mapped(&fmu, "fmu", -2.0, &with(more), mapping),
            ],
        )
    };
    let passes = format!(
        "{}\n{}",
        with_builtin("linear", "linear", ""),
        with_builtin("lift-off", "unilateral", "lift_off = 1.0")
    );
    let (scn, out) = write_scenario(label, &road_scenario(&passes));
    let r = axle_loads(&scn, &out);
    assert!(r.status.success(), "{label}: {}", stderr(&r));
    // The static axle load from the masses alone (static equilibrium).
    let static_n = (M_S_KG + M_U_KG) * G_M_S2;
    let mut worst: f64 = 0.0;
    for pass in ["linear", "lift-off"] {
        let path = out.join(pass).join("axle_loads.csv");
        let a = column(&path, "fmu_axle1_n");
        let b = column(&path, "builtin_axle1_n");
        assert!(
            (a[0] - static_n).abs() < 1e-4 * static_n,
            "{label} {pass}: the FMU starts at its static load {static_n} N, not {}",
            a[0]
        );
        let d = rel_to_swing(&a, &b, static_n);
        eprintln!(
            "{label} {pass}: FMU against built-in: {:.4} % of the dynamic swing",
            100.0 * d
        );
        worst = worst.max(d);
    }
    // The lift-off pass really lifts off (else it would test nothing more).
    let lifted = column(&out.join("lift-off/axle_loads.csv"), "builtin_axle1_n");
    assert!(
        lifted.contains(&0.0),
        "the quarter-car leaves the road over the hump"
    );
    worst
}

/// [`difference_to_builtin`] below half a percent of the dynamic swing;
/// `what` names the FMU's load in the message.
fn assert_within_half_a_percent_of_builtin(
    label: &str,
    variant: FmuVariant,
    mapping: &str,
    params: &str,
    what: &str,
) {
    let d = difference_to_builtin(label, variant, mapping, params);
    assert!(
        d < 0.005,
        "{what} differs from the built-in quarter-car's by {:.3} % of the dynamic swing",
        100.0 * d
    );
}

#[test]
fn fmu_quarter_car_reproduces_the_builtin_axle_load_within_half_a_percent() {
    assert_within_half_a_percent_of_builtin(
        "fmu-axle-loads",
        FmuVariant::Good,
        ROAD_MAPPING,
        "",
        "the FMI 2.0 FMU's axle load",
    );
}

#[test]
fn fmu_fmi3_quarter_car_reproduces_the_builtin_axle_load_within_half_a_percent() {
    assert_within_half_a_percent_of_builtin(
        "fmu3-axle-loads",
        FmuVariant::Fmi3,
        ROAD_MAPPING,
        "",
        "the FMI 3.0 FMU's axle load",
    );
}

#[test]
fn fmu_taking_tyre_deflections_reproduces_the_builtin_axle_load() {
    // roadvib makes each deflection from the road and the FMU's axle height
    // at the window's start, so the tyre spring is coupled explicitly, one
    // window behind; the slope over the window extrapolates the axle's rate.
    assert_within_half_a_percent_of_builtin(
        "fmu3-deflection",
        FmuVariant::Fmi3,
        DEFLECTION_MAPPING,
        "deflection_input = 1.0",
        "the axle load of the FMU fed tyre deflections",
    );
}

#[test]
fn fmu_and_builtin_vehicle_share_one_cosimulated_pass() {
    let fmu = fmu(FmuVariant::Good);
    let linear = "contact = \"linear\"\n";
    let together = pass(
        "together",
        linear,
        &[
            builtin_vehicle("builtin", -1.0),
            fmu_vehicle(&fmu, "fmu", -2.0, ""),
        ],
    );
    let fmu_alone = pass("fmu-alone", "", &[fmu_vehicle(&fmu, "fmu", -2.0, "")]);
    let builtin_alone = pass("builtin-alone", linear, &[builtin_vehicle("builtin", -2.0)]);
    let text = tiny_scenario(
        &format!("{together}\n{fmu_alone}\n{builtin_alone}"),
        0.6,
        "half",
    );
    let (scn, out) = write_scenario("fmu-cosim", &text);
    run_ok(BIN, &scn, &out, &[]);
    let s = summary(&out);
    assert_eq!(s["complete"], true, "{s}");
    // Both vehicles of the shared pass report their axle loads.
    let together_loads = out.join("together/axle_loads.csv");
    let (h, _) = read_table(&together_loads);
    assert!(
        h.contains(&"builtin_axle1_n".to_string()) && h.contains(&"fmu_axle1_n".to_string()),
        "{h:?}"
    );
    // One-way: the FMU's loads do not depend on the vehicle beside it.
    let a = column(&together_loads, "fmu_axle1_n");
    let b = column(&out.join("fmu-alone/axle_loads.csv"), "fmu_axle1_n");
    let d = a
        .iter()
        .zip(&b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max);
    assert!(
        d < 1e-6,
        "the FMU's loads changed by {d} N with a neighbour"
    );
    // Through the ground: the FMU alone moves the receivers as the built-in
    // quarter-car at the same place does, within 0.5 % of the PPV.
    let (_, f) = read_table(&out.join("fmu-alone/receivers.csv"));
    let (_, q) = read_table(&out.join("builtin-alone/receivers.csv"));
    let (_, t) = read_table(&out.join("together/receivers.csv"));
    for col in 1..f[0].len() {
        let ppv = |rows: &[Vec<f64>]| rows.iter().map(|r| r[col].abs()).fold(0.0, f64::max);
        let diff = f
            .iter()
            .zip(&q)
            .map(|(x, y)| (x[col] - y[col]).abs())
            .fold(0.0, f64::max);
        assert!(
            diff <= 0.005 * ppv(&q),
            "column {col}: FMU against built-in differs by {diff} mm/s, PPV {} mm/s",
            ppv(&q)
        );
        // The built-in vehicle beside the FMU adds its own waves.
        assert!(ppv(&t) > 0.0);
    }
    let moved = t
        .iter()
        .zip(&f)
        .map(|(x, y)| (x[3] - y[3]).abs())
        .fold(0.0, f64::max);
    assert!(
        moved > 1e-4,
        "the built-in vehicle of the shared pass moved the ground"
    );
}

#[test]
fn fmu_check_lists_inputs_outputs_and_settled_static_loads() {
    let fmu = fmu(FmuVariant::Good);
    let passes = pass("p", "", &[heavier_fmu_vehicle(&fmu, "", ROAD_MAPPING)]);
    let (v, text) = check("fmu-check", &passes);
    let f = &v["fmu_vehicles"][0];
    assert_eq!(variable_names(f, "inputs"), ["road_left_m", "road_right_m"]);
    assert_eq!(variable_names(f, "outputs"), OUTPUTS);
    // The parameter set in the scenario reaches the FMU: the static load is
    // that of the heavier body.
    let expect = (HEAVIER_M_S_KG + M_U_KG) * G_M_S2;
    let got = f["static_axle_loads_n"][0].as_f64().unwrap();
    assert!(
        (got - expect).abs() < 1e-4 * expect,
        "static axle load {got} N, expected {expect} N"
    );
    let wheels = f["static_wheel_loads_n"].as_array().unwrap();
    assert_eq!(wheels.len(), 2);
    // The text form names the variables with their units and the mapping.
    assert!(
        text.contains("inputs: road_left_m [m], road_right_m [m]"),
        "{text}"
    );
    assert!(
        text.contains("road height -> road_right_m, tyre force <- tyre_force_right_n"),
        "{text}"
    );
}

/// `roadvib check` on the FMU vehicle of `variant` with `extra` keys in its
/// table and `edit` applied to its axle table: must exit 2 with every piece
/// of `expect` in the message.
fn refused(name: &str, variant: FmuVariant, edit: &dyn Fn(String) -> String, expect: &[&str]) {
    let fmu = fmu(variant);
    let passes = edit(pass("p", "", &[fmu_vehicle(&fmu, "fmu", -2.0, "")]));
    let (scn, _) = write_scenario(name, &road_scenario(&passes));
    let s = scn.to_string_lossy().into_owned();
    let r = roadvib(BIN, &["check", &s]);
    let err = stderr(&r);
    assert_eq!(r.status.code(), Some(2), "{name}: {err}");
    for e in expect {
        assert!(err.contains(e), "{name}: {e:?} not in {err}");
    }
}

#[test]
fn fmu_that_does_not_fit_its_mapping_is_refused_with_exit_2() {
    let same = |t: String| t;
    refused(
        "fmu-bad-version",
        FmuVariant::Fmi1,
        &same,
        &[
            "fmiVersion = \"1.0\"",
            "not supported",
            "\"2.0\" or \"3.0\"",
            "pass[0].vehicle[0].fmu",
        ],
    );
    refused(
        "fmu-bad-fmi2-syntax-as-fmi3",
        FmuVariant::Fmi2LabelledFmi3,
        &same,
        &["<fmiModelDescription> has no attribute `instantiationToken`"],
    );
    refused(
        "fmu-bad-model-exchange",
        FmuVariant::ModelExchangeOnly,
        &same,
        &["no <CoSimulation>", "co-simulation"],
    );
    refused(
        "fmu-bad-missing-variable",
        FmuVariant::RenamedInput,
        &same,
        &[
            "pass[0].vehicle[0].axle[0].road_inputs[1]",
            "\"road_right_m\"",
            "no variable of that name",
            "road_left_m, road_r",
        ],
    );
    refused(
        "fmu-bad-causality",
        FmuVariant::Good,
        &|t| t.replace("\"road_right_m\"]", "\"body_z_m\"]"),
        &[
            "road_inputs[1]",
            "\"body_z_m\"",
            "causality \"output\"",
            "causality \"input\"",
        ],
    );
    refused(
        "fmu-bad-parameter",
        FmuVariant::Good,
        &|t| {
            t.replace(
                "speed_kmh = 30.0",
                "speed_kmh = 30.0\nparameters = { mass = 1.0 }",
            )
        },
        &["parameters.mass", "no variable of that name", "m_s_kg"],
    );
    refused(
        "fmu-bad-wheel-count",
        FmuVariant::Good,
        &|t| t.replace("track_m = 2.0", "track_m = 0.0"),
        &["axle[0].road_inputs", "track_m = 0", "1 name(s)"],
    );
    refused(
        "fmu-bad-track",
        FmuVariant::Good,
        &|t| t.replace("track_m = 2.0", "track_m = 9.0"),
        &["axle[0].track_m", "= 9", "from 0 to 5 m"],
    );
    refused(
        "fmu-bad-key",
        FmuVariant::Good,
        &|t| t.replace("track_m = 2.0", "track_m = 2.0\nwheel_base_m = 3.0"),
        &["wheel_base_m"],
    );
    refused(
        "fmu-bad-contact",
        FmuVariant::Good,
        &|t| t.replace("speed_kmh = 30.0", "speed_kmh = 30.0\ncontact = \"linear\""),
        &["`contact`"],
    );
    refused(
        "fmu-bad-not-zip",
        FmuVariant::NotZip,
        &same,
        &["not a valid FMU (zip) archive"],
    );
}

#[test]
fn fmu_fmi3_description_or_mapping_that_does_not_fit_is_refused_with_exit_2() {
    let same = |t: String| t;
    refused(
        "fmu3-bad-model-exchange",
        FmuVariant::Fmi3ModelExchangeOnly,
        &same,
        &["FMI 3.0", "no <CoSimulation>", "co-simulation FMU"],
    );
    refused(
        "fmu3-bad-local-input",
        FmuVariant::Fmi3LocalInput,
        &same,
        &[
            "pass[0].vehicle[0].axle[0].road_inputs[1]",
            "\"road_right_m\"",
            "a Float64 with causality \"local\"",
            "a scalar Float64 with causality \"input\" is needed",
            "road_left_m, tyre_deflection_left_m, tyre_deflection_right_m",
        ],
    );
    refused(
        "fmu3-bad-causality",
        FmuVariant::Fmi3BadCausality,
        &same,
        &[
            "\"road_right_m\"",
            "causality = \"inport\"",
            "structuralParameter",
        ],
    );
    refused(
        "fmu3-bad-platform-folder",
        FmuVariant::Fmi3In2Folder,
        &same,
        &[
            "no shared library for this platform",
            "FMI 3.0 platform x86_64-linux",
            "binaries/x86_64-linux/roadvib_quarter_car_fmi3.so",
        ],
    );
    refused(
        "fmu3-bad-both-mappings",
        FmuVariant::Fmi3,
        &|t| t.replace(ROAD_MAPPING, &format!("{ROAD_MAPPING}{DEFLECTION_MAPPING}")),
        &[
            "pass[0].vehicle[0].axle[0]",
            "road_inputs",
            "tyre_deflection_inputs",
            "not both",
        ],
    );
    refused(
        "fmu3-bad-deflection-without-wheel-z",
        FmuVariant::Fmi3,
        &|t| {
            t.replace(
                ROAD_MAPPING,
                "tyre_deflection_inputs = [\"tyre_deflection_left_m\", \"tyre_deflection_right_m\"]\n",
            )
        },
        &["axle[0].wheel_z_outputs", "0 name(s)", "2 name(s)"],
    );
    refused(
        "fmu3-bad-wheel-z-is-input",
        FmuVariant::Fmi3,
        &|t| {
            t.replace(
                ROAD_MAPPING,
                &DEFLECTION_MAPPING.replace("\"axle_z_m\"]", "\"road_left_m\"]"),
            )
        },
        &[
            "axle[0].wheel_z_outputs[1]",
            "causality \"input\"",
            "causality \"output\" is needed",
        ],
    );
    refused(
        "fmu3-bad-wheel-z-with-road",
        FmuVariant::Fmi3,
        &|t| {
            t.replace(
                ROAD_MAPPING,
                &format!("{ROAD_MAPPING}wheel_z_outputs = [\"axle_z_m\", \"axle_z_m\"]\n"),
            )
        },
        &[
            "axle[0].wheel_z_outputs",
            "only used with `tyre_deflection_inputs`",
        ],
    );
}

#[test]
fn fmu_fmi3_check_lists_inputs_outputs_mappings_and_static_loads() {
    let fmu = fmu(FmuVariant::Fmi3);
    let road = heavier_fmu_vehicle(&fmu, "", ROAD_MAPPING);
    let deflection = heavier_fmu_vehicle(&fmu, ", deflection_input = 1.0", DEFLECTION_MAPPING);
    let passes = format!(
        "{}\n{}",
        pass("road", "", &[road]),
        pass("deflection", "", &[deflection])
    );
    let (v, text) = check("fmu3-check", &passes);
    let all = v["fmu_vehicles"].as_array().unwrap();
    assert_eq!(all.len(), 2, "one entry per mapping: {v}");
    let expect = (HEAVIER_M_S_KG + M_U_KG) * G_M_S2;
    for f in all {
        assert_eq!(f["fmi_version"], "3.0", "{f}");
        assert_eq!(f["provides_intermediate_update"], true, "{f}");
        assert_eq!(
            variable_names(f, "inputs"),
            [
                "road_left_m",
                "road_right_m",
                "tyre_deflection_left_m",
                "tyre_deflection_right_m"
            ]
        );
        assert_eq!(variable_names(f, "outputs"), OUTPUTS);
        assert_eq!(f["inputs"][0]["type"], "Float64");
        // Either way of taking the road settles on the same static load.
        let got = f["static_axle_loads_n"][0].as_f64().unwrap();
        assert!(
            (got - expect).abs() < 1e-4 * expect,
            "static axle load {got} N, expected {expect} N: {f}"
        );
    }
    assert_eq!(all[0]["wheels"][1]["input_takes"], "road_height");
    assert_eq!(all[1]["wheels"][1]["input_takes"], "tyre_deflection");
    assert_eq!(all[1]["wheels"][1]["wheel_z_output"], "axle_z_m");
    for want in [
        "FMI 3.0",
        "inputs: road_left_m [m], road_right_m [m], tyre_deflection_left_m [m], tyre_deflection_right_m [m]",
        "outputs: tyre_force_left_n [N], tyre_force_right_n [N], body_z_m [m], axle_z_m [m]",
        "road height -> road_right_m, tyre force <- tyre_force_right_n",
        "tyre deflection (road height - axle_z_m) -> tyre_deflection_right_m, tyre force <- tyre_force_right_n",
    ] {
        assert!(text.contains(want), "{want:?} not in {text}");
    }
}

#[test]
fn fmu_fmi3_error_status_fails_the_pass_with_the_function_named() {
    let fmu = fmu(FmuVariant::Fmi3);
    let error = fmu_vehicle(&fmu, "fmu", 0.5, "parameters = { error_above_m = 0.01 }");
    let passes = pass("error", "", &[error]);
    let (scn, out) = write_scenario("fmu3-error", &road_scenario(&passes));
    let r = axle_loads(&scn, &out);
    let err = stderr(&r);
    assert!(!r.status.success(), "the pass fails: {err}");
    assert!(err.contains("fmi3DoStep returned fmi3Error"), "{err}");
    assert!(
        err.contains("error_above_m reached"),
        "the FMU's log line: {err}"
    );
}

#[test]
fn fmu_crash_or_error_fails_its_pass_and_the_soil_serves_the_next() {
    let fmu2 = fmu(FmuVariant::Good);
    let fmu3 = fmu(FmuVariant::Fmi3);
    // The vehicles start 1.5 m before the hump (at 2 m): they reach it
    // after 0.18 s, so short passes suffice.
    let hooked = |name: &str, fmu: &Path, vehicle: &str, hook: &str| {
        let params = format!("parameters = {{ {hook} = 0.01 }}");
        pass(name, "", &[fmu_vehicle(fmu, vehicle, 0.5, &params)])
    };
    let crash = hooked("crash", &fmu2, "fmu", "crash_above_m");
    let error = hooked("error", &fmu2, "fmu", "error_above_m");
    let error3 = hooked("error3", &fmu3, "fmu3", "error_above_m");
    // The FMI 3.0 FMU in its vehicle process beside a built-in vehicle.
    let next = pass(
        "next",
        "contact = \"linear\"\n",
        &[
            builtin_vehicle("builtin", 0.5),
            fmu_vehicle(&fmu3, "fmu3", -1.0, ""),
        ],
    );
    let text = tiny_scenario(&format!("{crash}\n{error}\n{error3}\n{next}"), 0.35, "half");
    let (scn, out) = write_scenario("fmu-crash", &text);
    let r = run_scenario(BIN, &scn, &out, &[]);
    assert_eq!(
        r.status.code(),
        Some(1),
        "a failed pass fails the run: {}",
        stderr(&r)
    );
    let s = summary(&out);
    assert_eq!(s["passes"][0]["status"], "failed", "{s}");
    let e0 = s["passes"][0]["error"].as_str().unwrap();
    assert!(
        e0.contains("vehicle fmu of pass crash") && e0.contains("signal 11"),
        "{e0}"
    );
    assert_eq!(s["passes"][1]["status"], "failed", "{s}");
    let e1 = s["passes"][1]["error"].as_str().unwrap();
    assert!(e1.contains("fmi2DoStep returned fmi2Error"), "{e1}");
    assert_eq!(s["passes"][2]["status"], "failed", "{s}");
    let e2 = s["passes"][2]["error"].as_str().unwrap();
    assert!(e2.contains("fmi3DoStep returned fmi3Error"), "{e2}");
    assert_eq!(s["passes"][3]["status"], "ok", "{s}");
    assert_eq!(
        s["passes"][0]["soil_pid"], s["passes"][3]["soil_pid"],
        "one soil process served every pass"
    );
    let (_, rows) = read_table(&out.join("next/receivers.csv"));
    assert!(
        rows.iter().any(|r| r[3].abs() > 1e-4),
        "the last pass moved the ground"
    );
    let loads = column(&out.join("next/axle_loads.csv"), "fmu3_axle1_n");
    let static_n = (M_S_KG + M_U_KG) * G_M_S2;
    assert!(
        (loads[0] - static_n).abs() < 1e-4 * static_n,
        "the FMI 3.0 FMU starts at its static load {static_n} N, not {}",
        loads[0]
    );
}
