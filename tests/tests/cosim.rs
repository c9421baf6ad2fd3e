//! The co-simulation with real processes and real shared memory: a soil
//! server process, one process per vehicle, the orchestrator.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

fn setup(name: &str, text: &str) -> (PathBuf, PathBuf) {
    write_scenario(name, text)
}

fn run(scn: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    run_scenario(BIN, scn, out, extra)
}

/// Runs `scn` co-simulated into `out/cosim` and in one process into
/// `out/local`; both must succeed.
fn run_cosim_and_local(scn: &Path, out: &Path) {
    run_ok(BIN, scn, &out.join("cosim"), &[]);
    run_ok(BIN, scn, &out.join("local"), &["--in-process"]);
}

/// The scenario of the truck pass `truck` and the car pass `car`,
/// `duration_s` long (half domain): (the car's pass table, the scenario).
fn truck_and_car(duration_s: f64) -> (String, String) {
    let truck = truck_pass("truck", "contact = \"linear\"");
    let car = car_pass("car", "");
    let text = tiny_scenario(&format!("{truck}\n{car}"), duration_s, "half");
    (car, text)
}

#[test]
fn one_way_cosimulation_equals_the_in_process_run() {
    let text = tiny_scenario(&truck_pass("truck", "contact = \"linear\""), 0.6, "half");
    let (scn, out) = setup("cosim-vs-local", &text);
    run_cosim_and_local(&scn, &out);
    let (ha, a) = read_table(&out.join("cosim/truck/receivers.csv"));
    let (hb, b) = read_table(&out.join("local/truck/receivers.csv"));
    assert_eq!(ha, hb);
    assert_eq!(ha[0], "time_s");
    assert!(ha.contains(&"x2_vz_mm_s".to_string()));
    let d = max_rel_diff(&a, &b);
    assert!(
        d < 1e-6,
        "co-simulation differs from the in-process run by {d:e}"
    );
    let peak = peak(&b, 3);
    assert!(peak > 1e-3, "the pass moved the ground ({peak} mm/s)");
    // One vehicle driver and one writer for both: the same file.
    let la = std::fs::read(out.join("cosim/truck/axle_loads.csv")).unwrap();
    let lb = std::fs::read(out.join("local/truck/axle_loads.csv")).unwrap();
    assert!(la == lb, "axle loads differ");
    let s = summary(&out.join("cosim"));
    assert_eq!(s["complete"], true);
    assert_eq!(s["mode"], "co-simulation");
    assert!(ppv_z(&s, 0) > 0.0, "{s}");
}

#[test]
fn every_path_writes_the_same_axle_loads_csv_for_two_vehicles() {
    // The vehicle processes' parts joined, the in-process run and
    // `roadvib axle-loads`: three writers once, one vehicle driver and one
    // file writer now, so the same bytes.
    let text = tiny_scenario(
        &pass_table(
            "pair",
            "",
            &[
                ("volvo-fl6", 30.0, 0.0, -2.0),
                ("passenger-car", 40.0, 0.0, -4.0),
            ],
        ),
        0.3,
        "half",
    );
    let (scn, out) = setup("axle-loads-every-path", &text);
    run_cosim_and_local(&scn, &out);
    let o = Command::new(BIN)
        .arg("axle-loads")
        .arg(&scn)
        .arg("--out")
        .arg(out.join("alone"))
        .arg("--force")
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let read =
        |run: &str| std::fs::read_to_string(out.join(run).join("pair/axle_loads.csv")).unwrap();
    let cosim = read("cosim");
    assert_eq!(
        cosim.lines().next(),
        Some("time_s,v0_axle1_n,v0_axle2_n,v1_axle1_n,v1_axle2_n")
    );
    assert_eq!(cosim.lines().count(), 2 + 600, "a row per window boundary");
    assert!(
        cosim == read("local"),
        "co-simulation and in-process differ"
    );
    assert!(
        cosim == read("alone"),
        "co-simulation and axle-loads differ"
    );
    for part in ["axle_loads.v0.csv", "axle_loads.v1.csv"] {
        let p = out.join("cosim/pair").join(part);
        assert!(!p.exists(), "{part} is joined and removed");
    }
}

#[test]
fn two_passes_share_one_soil_process_and_equal_their_single_runs() {
    let (car, text) = truck_and_car(0.5);
    let (scn, out) = setup("cosim-two-passes", &text);
    run_ok(BIN, &scn, &out, &[]);
    let s = summary(&out);
    let pids: Vec<_> = s["passes"]
        .as_array()
        .unwrap()
        .iter()
        .map(|p| p["soil_pid"].clone())
        .collect();
    assert_eq!(pids.len(), 2);
    assert_eq!(pids[0], pids[1], "one soil process for both passes");
    assert_eq!(s["passes"][1]["vehicles"][0]["model"], "full-car");
    // The second pass alone, in a run of its own.
    let (scn2, out2) = setup("cosim-second-alone", &tiny_scenario(&car, 0.5, "half"));
    run_ok(BIN, &scn2, &out2, &[]);
    let d = receivers_rel_diff(&out, &out2, "car");
    assert!(
        d < 1e-6,
        "second pass differs from its run alone by {d:e}: the reset to rest is not clean"
    );
}

#[test]
fn two_vehicles_at_once_superpose() {
    // A truck and a car in opposite halves of the road (full domain).
    let both = pass_table(
        "both",
        "",
        &[
            ("volvo-fl6", 30.0, -1.8, -2.0),
            ("passenger-car", 40.0, 1.8, -4.0),
        ],
    );
    let a = pass_table("both", "", &[("volvo-fl6", 30.0, -1.8, -2.0)]);
    let b = pass_table("both", "", &[("passenger-car", 40.0, 1.8, -4.0)]);
    let mut tables = Vec::new();
    for (name, p) in [
        ("traffic-both", &both),
        ("traffic-a", &a),
        ("traffic-b", &b),
    ] {
        let (scn, out) = setup(name, &tiny_scenario(p, 0.5, "full"));
        run_ok(BIN, &scn, &out, &[]);
        tables.push(receiver_rows(&out, "both"));
    }
    let sum: Vec<Vec<f64>> = tables[1]
        .iter()
        .zip(&tables[2])
        .map(|(ra, rb)| {
            ra.iter()
                .zip(rb)
                .enumerate()
                .map(|(i, (x, y))| if i == 0 { *x } else { x + y })
                .collect()
        })
        .collect();
    let d = max_rel_diff(&tables[0], &sum);
    assert!(
        d < 1e-4,
        "two vehicles at once differ from the sum of their single runs by {d:e}"
    );
}

/// The truck's pass `one` (one-way coupling) and its pass `two` (two-way),
/// both with linear tyres.
fn one_way_and_two_way() -> (String, String) {
    (
        truck_pass("one", "contact = \"linear\""),
        truck_pass("two", "contact = \"linear\"\ncoupling = \"two-way\""),
    )
}

#[test]
fn two_way_coupling_changes_the_ppv_little() {
    let (one, two) = one_way_and_two_way();
    let (scn, out) = setup(
        "cosim-two-way",
        &tiny_scenario(&format!("{one}\n{two}"), 0.6, "half"),
    );
    run_ok(BIN, &scn, &out, &[]);
    let s = summary(&out);
    assert_eq!(s["passes"][1]["coupling"], "two-way");
    let d = max_rel_diff(&receiver_rows(&out, "two"), &receiver_rows(&out, "one"));
    let (pa, pb) = (ppv_z(&s, 0), ppv_z(&s, 1));
    let change = (pb - pa).abs() / pa;
    println!(
        "two-way against one-way: PPV z at 2 m {pa:.5} -> {pb:.5} mm/s ({:.3} %), largest trace difference {d:.2e}",
        100.0 * change
    );
    assert!(
        d > 0.0,
        "two-way coupling had no effect at all: the soil displacement is not fed back"
    );
    // The seed's argument: the road is far stiffer than the tyres.
    assert!(
        change < 0.05,
        "two-way coupling changed the PPV by {:.1} %",
        100.0 * change
    );
}

/// The tiny scenario with `passes` on grid blocks (a coarse block under
/// 3 m, its interface crossing the lateral and bottom absorbing layers,
/// 10 m of ground): `grid` adds keys to `[soil.grid]`, `tables` adds tables
/// before the layers.
fn on_blocks(passes: &str, grid: &str, tables: &str) -> String {
    let text = tiny_scenario(passes, 0.6, "half")
        .replace("depth_m = 4.0\npml_cells = 6", "depth_m = 10.0\npml_cells = 8")
        .replace(
            "[[soil.layer]]\nthickness_m = 1.5",
            &format!(
                "[soil.grid]\nkind = \"blocks\"\n{grid}[[soil.grid.block]]\ntop_m = 3.0\nfactor = 2\n\n{tables}[[soil.layer]]\nthickness_m = 1.5"
            ),
        )
        .replace("thickness_m = 2.5", "thickness_m = 8.5");
    assert!(text.contains("kind = \"blocks\"") && text.contains("depth_m = 10.0"));
    text
}

/// Runs the passes `one` (one-way) and `two` (two-way) of the truck on the
/// scenario `text` builds, co-simulated, and `one` in process: the one-way
/// co-simulation equals the in-process run to 1e-6, and two-way coupling
/// changes the PPV at 2 m, by less than 5 %. Returns the co-simulated
/// scenario's path.
fn one_way_equals_in_process_and_two_way_differs_a_little(
    name: &str,
    text: impl Fn(&str) -> String,
) -> PathBuf {
    let (one, two) = one_way_and_two_way();
    let (scn, out) = setup(&format!("cosim-{name}"), &text(&format!("{one}\n{two}")));
    run_ok(BIN, &scn, &out.join("cosim"), &[]);
    let (scn1, out1) = setup(&format!("cosim-{name}-local"), &text(&one));
    run_ok(BIN, &scn1, &out1, &["--in-process"]);
    let (ha, a) = read_table(&out.join("cosim/one/receivers.csv"));
    let (hb, b) = read_table(&out1.join("one/receivers.csv"));
    assert_eq!(ha, hb);
    let d = max_rel_diff(&a, &b);
    let peak = peak(&b, 3);
    assert!(peak > 1e-3, "the ground moved ({peak} mm/s)");
    let s = summary(&out.join("cosim"));
    let change = (ppv_z(&s, 1) - ppv_z(&s, 0)).abs() / ppv_z(&s, 0);
    println!(
        "{name}: co-simulation against in-process {d:.2e}; two-way changes PPV z at 2 m by {:.3} %",
        100.0 * change
    );
    assert!(d < 1e-6, "co-simulation differs from in-process by {d:e}");
    let c = receiver_rows(&out.join("cosim"), "two");
    assert!(max_rel_diff(&c, &a) > 0.0, "two-way coupling had no effect");
    assert!(
        change < 0.05,
        "two-way coupling changed the PPV by {change}"
    );
    scn
}

/// On grid blocks: the one-way co-simulation equals the in-process run to
/// 1e-6, and two-way coupling (the surface motion returned to the vehicle
/// comes from the top block) changes the PPV a little, as on the uniform
/// grid.
#[test]
fn cosimulation_on_grid_blocks_equals_the_in_process_run() {
    one_way_equals_in_process_and_two_way_differs_a_little("blocks", |p| on_blocks(p, "", ""));
}

fn start(scn: &Path, out: &Path, vehicle: &str) -> (std::process::Child, u32, u32) {
    start_run(BIN, scn, out, vehicle)
}

#[test]
fn a_killed_vehicle_fails_its_pass_and_the_next_pass_is_right() {
    let long = truck_pass("long", "");
    let next = car_pass("next", "");
    let (scn, out) = setup(
        "cosim-kill-vehicle",
        &tiny_scenario(&format!("{long}\n{next}"), 0.5, "half"),
    );
    // Make the first pass long enough to kill it in mid-pass.
    let text = std::fs::read_to_string(&scn)
        .unwrap()
        .replace("name = \"long\"\n", "name = \"long\"\nduration_s = 30.0\n");
    std::fs::write(&scn, text).unwrap();
    let (child, soil, vehicle) = start(&scn, &out, "--pass 0");
    std::thread::sleep(Duration::from_millis(300));
    kill(vehicle, "-9");
    let o = child.wait_with_output().expect("wait");
    assert!(!o.status.success(), "a failed pass makes the run fail");
    assert!(
        !alive(soil),
        "the soil process is gone at the end of the run"
    );
    let s = summary(&out);
    assert_eq!(s["passes"][0]["status"], "failed", "{s}");
    let err = s["passes"][0]["error"].as_str().unwrap();
    assert!(err.contains("signal 9"), "{err}");
    assert_eq!(s["passes"][1]["status"], "ok", "{s}");
    assert_eq!(
        s["passes"][0]["soil_pid"], s["passes"][1]["soil_pid"],
        "the soil survived the vehicle"
    );
    // The next pass equals that pass run alone.
    let (scn2, out2) = setup("cosim-kill-vehicle-ref", &tiny_scenario(&next, 0.5, "half"));
    run_ok(BIN, &scn2, &out2, &[]);
    assert!(receivers_rel_diff(&out, &out2, "next") < 1e-6);
}

#[test]
fn a_killed_soil_stops_everything_within_five_seconds() {
    let (child, out, soil, vehicle) = start_long_run(BIN, "cosim-kill-soil");
    let t0 = Instant::now();
    kill(soil, "-9");
    let o = child.wait_with_output().expect("wait");
    let took = t0.elapsed();
    assert!(took < Duration::from_secs(5), "took {took:?}");
    assert_eq!(o.status.code(), Some(1));
    assert!(stderr(&o).contains("soil server stopped"), "{}", stderr(&o));
    assert!(!alive(vehicle), "the vehicle process is left behind");
    assert!(!out.exists(), "a failed run must not look complete");
    let marked = PathBuf::from(format!("{}.incomplete", out.display()));
    assert!(marked.join("INCOMPLETE").exists());
    let s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(marked.join("summary.json")).unwrap())
            .unwrap();
    assert_eq!(s["complete"], false);
}

#[test]
fn ctrl_c_stops_the_run_cleanly() {
    let (child, out, soil, vehicle) = start_long_run(BIN, "cosim-sigint");
    let token = run_token(soil);
    assert!(
        !shm_entries(&token).is_empty(),
        "the run uses shared memory named after its token"
    );
    kill(child.id(), "-INT");
    let o = child.wait_with_output().expect("wait");
    assert_eq!(o.status.code(), Some(130), "{}", stderr(&o));
    assert!(!alive(soil) && !alive(vehicle), "children left behind");
    assert!(
        shm_entries(&token).is_empty(),
        "shared memory left: {:?}",
        shm_entries(&token)
    );
    let marked = PathBuf::from(format!("{}.incomplete", out.display()));
    assert!(
        marked.join("INCOMPLETE").exists(),
        "output not marked incomplete"
    );
    assert!(!out.exists());
}

#[test]
fn two_runs_at_once_do_not_meet() {
    let p = truck_pass("p", "contact = \"linear\"");
    let (scn_a, out_a) = setup("cosim-parallel-a", &tiny_scenario(&p, 0.5, "half"));
    let q = car_pass("p", "");
    let (scn_b, out_b) = setup("cosim-parallel-b", &tiny_scenario(&q, 0.5, "half"));
    let a = spawn_run(BIN, &scn_a, &out_a, true);
    let b = spawn_run(BIN, &scn_b, &out_b, true);
    let oa = a.wait_with_output().unwrap();
    let ob = b.wait_with_output().unwrap();
    assert!(oa.status.success(), "{}", stderr(&oa));
    assert!(ob.status.success(), "{}", stderr(&ob));
    // Each equals its own in-process reference.
    for (scn, out) in [(&scn_a, &out_a), (&scn_b, &out_b)] {
        let local = out.with_extension("local");
        run_ok(BIN, scn, &local, &["--in-process"]);
        assert!(
            receivers_rel_diff(out, &local, "p") < 1e-6,
            "{}",
            out.display()
        );
    }
}

/// Removes the keys that describe the run rather than its results (wall
/// times, the soil server's timing account, process ids).
fn strip_run_facts(v: &mut serde_json::Value) {
    match v {
        serde_json::Value::Object(m) => {
            m.remove("wall_s");
            m.remove("timing");
            m.remove("soil_pid");
            for (_, x) in m.iter_mut() {
                strip_run_facts(x);
            }
        }
        serde_json::Value::Array(a) => a.iter_mut().for_each(strip_run_facts),
        _ => {}
    }
}

#[test]
fn the_same_scenario_twice_gives_bit_identical_results() {
    let (_, text) = truck_and_car(0.4);
    let (scn, out) = setup("cosim-twice", &text);
    for k in ["a", "b"] {
        run_ok(BIN, &scn, &out.join(k), &[]);
    }
    for f in [
        "truck/receivers.csv",
        "truck/axle_loads.csv",
        "car/receivers.csv",
        "car/axle_loads.csv",
    ] {
        let a = std::fs::read(out.join("a").join(f)).unwrap();
        let b = std::fs::read(out.join("b").join(f)).unwrap();
        assert!(a == b, "{f} differs between two runs");
    }
    let mut sa = summary(&out.join("a"));
    let mut sb = summary(&out.join("b"));
    assert_eq!(sa["scenario_sha256"].as_str().unwrap().len(), 64);
    assert!(sa["git_commit"].is_string());
    assert!(
        sa["configuration"]["scenario"]["passes"].is_array()
            || sa["configuration"]["scenario"]["pass"].is_array()
    );
    assert_eq!(sa["configuration"]["vehicles"].as_array().unwrap().len(), 2);
    strip_run_facts(&mut sa);
    strip_run_facts(&mut sb);
    assert_eq!(
        sa, sb,
        "summary.json differs beyond wall times and process ids"
    );
}

#[test]
fn an_external_command_can_play_a_vehicle() {
    // The external vehicle here is the roadvib binary itself, started as a
    // plain program from the scenario's `command` with the placeholders
    // filled in: the mechanism a vehicle written elsewhere uses.
    let builtin = truck_pass("p", "contact = \"linear\"");
    let external = format!(
        "{builtin}command = [\"{BIN}\", \"vehicle\", \"run\", \"--scenario\", \"{{scenario}}\", \"--run\", \"{{run}}\", \"--pass\", \"{{pass}}\", \"--vehicle\", \"{{vehicle}}\", \"--id\", \"{{id}}\", \"--out\", \"{{out}}\"]\n"
    );
    let (scn_a, out_a) = setup("cosim-external", &tiny_scenario(&external, 0.4, "half"));
    let (scn_b, out_b) = setup("cosim-external-ref", &tiny_scenario(&builtin, 0.4, "half"));
    run_ok(BIN, &scn_a, &out_a, &[]);
    run_ok(BIN, &scn_b, &out_b, &[]);
    assert!(receivers_rel_diff(&out_a, &out_b, "p") < 1e-9);
    let o = run(&scn_a, &out_a.with_extension("local"), &["--in-process"]);
    assert_eq!(
        o.status.code(),
        Some(2),
        "in-process cannot run an external vehicle"
    );
}

#[test]
fn a_lone_external_vehicle_that_reports_no_axle_loads_completes_its_run() {
    // The external program plays the vehicle (roadvib itself, through sh)
    // and then deletes its axle loads, as an outside program that writes
    // none; the pass name and vehicle name come from the new placeholders.
    let builtin = truck_pass("lone", "contact = \"linear\"");
    // sh is the program's parent: it tells roadvib so (its parent check
    // would otherwise see sh, not the orchestrator).
    let script = "ROADVIB_PARENT_PID=$$ \"$0\" vehicle run --scenario \"$1\" --run \"$2\" --pass \"$3\" --vehicle \"$4\" --id \"$5\" --out \"$6\" && rm \"$6/$7/axle_loads.$8.csv\"";
    let external = format!(
        "{builtin}command = [\"sh\", \"-c\", {script:?}, \"{BIN}\", \"{{scenario}}\", \"{{run}}\", \"{{pass}}\", \"{{vehicle}}\", \"{{id}}\", \"{{out}}\", \"{{pass_name}}\", \"{{vehicle_name}}\"]\n"
    );
    let (scn, out) = setup(
        "cosim-lone-external",
        &tiny_scenario(&external, 0.3, "half"),
    );
    run_ok(BIN, &scn, &out, &[]);
    let pass = out.join("lone");
    assert!(pass.join("receivers.csv").exists());
    assert!(
        !pass.join("axle_loads.csv").exists(),
        "no vehicle reported axle loads, so the pass has none"
    );
    assert!(!pass.join("axle_loads.png").exists());
    assert!(pass.join("ppv.csv").exists(), "the report still ran");
    // The external vehicle was given its road.
    assert!(pass.join("road.v0.csv").exists());
    assert_eq!(summary(&out)["failed_passes"], 0);
}

/// The pavement at its own time step (`time_stepping = "local"`, on grid
/// blocks): the one-way co-simulation equals the in-process run to 1e-6,
/// and two-way coupling (the surface motion under the wheels comes from
/// the pavement region's nodes) changes the PPV a little.
#[test]
fn cosimulation_with_local_time_stepping_equals_the_in_process_run() {
    let pavement = "[soil.pavement]\nwidth_m = 6.2\n\
         [[soil.pavement.layer]]\nthickness_m = 0.15\ne_mpa = 9150.0\npoisson = 0.33\ndensity_kg_m3 = 2100.0\n\
         [[soil.pavement.layer]]\nthickness_m = 0.45\ne_mpa = 500.0\npoisson = 0.45\ndensity_kg_m3 = 2000.0\n\n";
    let scn = one_way_equals_in_process_and_two_way_differs_a_little("lts", |p| {
        on_blocks(p, "time_stepping = \"local\"\n", pavement)
    });
    let o = Command::new(BIN)
        .args(["check", "--json"])
        .arg(&scn)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", stderr(&o));
    let check: serde_json::Value = serde_json::from_slice(&o.stdout).unwrap();
    let region = &check["soil"]["pavement_region"];
    assert!(
        region["substeps"].as_u64().unwrap_or(0) >= 3,
        "the pavement takes substeps of its own: {region}"
    );
}
