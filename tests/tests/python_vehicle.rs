//! Vehicles written in Python (clients/python) in a real co-simulation:
//! the package's half-car against the built-in one, and the protocol's bad
//! sequences seen from both sides. The Python dependencies are installed
//! with pinned versions (clients/python/requirements-test.txt) into a
//! virtual environment under target/, once per requirements file.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::process::Command;
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Runs `cmd`, panicking with its output if it fails.
fn sh(cmd: &mut Command, what: &str) {
    let o = cmd
        .output()
        .unwrap_or_else(|e| panic!("{what}: cannot start: {e} (is python3 on the PATH?)"));
    assert!(
        o.status.success(),
        "{what} failed ({}):\n{}\n{}",
        o.status,
        stdout(&o),
        stderr(&o)
    );
}

/// The Python of `target/python-venv` with the pinned requirements and this
/// checkout's `clients/python` installed.
fn python() -> &'static Path {
    static PY: OnceLock<PathBuf> = OnceLock::new();
    PY.get_or_init(|| {
        let root = repo_root();
        let venv = root.join("target/python-venv");
        let py = venv.join("bin/python");
        let req = root.join("clients/python/requirements-test.txt");
        let want = std::fs::read_to_string(&req).expect("requirements-test.txt");
        let stamp = venv.join("roadvib-requirements.txt");
        // `.ci/run` prepares the same venv while the workspace builds,
        // holding this lock (flock(1) on the same file): wait for it.
        std::fs::create_dir_all(root.join("target")).expect("create target/");
        let lock = std::fs::File::create(root.join("target/python-venv.lock"))
            .expect("create target/python-venv.lock");
        lock.lock().expect("lock target/python-venv.lock");
        if std::fs::read_to_string(&stamp).ok().as_deref() != Some(want.as_str()) {
            make_venv(&venv);
            pip_install(
                &py,
                &["-r"],
                &req,
                "pip install -r clients/python/requirements-test.txt",
            );
            std::fs::write(&stamp, &want).expect("write the venv stamp");
        }
        // The package itself from a copy, so that its build files stay out
        // of the source tree; reinstalled every time (it is small).
        let copy = root.join("target/python-venv-src");
        let _ = std::fs::remove_dir_all(&copy);
        copy_tree(&root.join("clients/python"), &copy);
        pip_install(
            &py,
            &["--no-deps", "--no-build-isolation", "--force-reinstall"],
            &copy,
            "pip install ./clients/python",
        );
        drop(lock);
        py
    })
}

/// `py -m pip install` (quiet) with `args` and then `target`; `what` names
/// it in a failure.
fn pip_install(py: &Path, args: &[&str], target: &Path, what: &str) {
    sh(
        Command::new(py)
            .args([
                "-m",
                "pip",
                "install",
                "--quiet",
                "--disable-pip-version-check",
            ])
            .args(args)
            .arg(target),
        what,
    );
}

/// Whether `python3 -m venv DIR` works; a failed attempt's folder removed.
fn try_venv(venv: &Path) -> Result<(), String> {
    let _ = std::fs::remove_dir_all(venv);
    let r = match Command::new("python3")
        .args(["-m", "venv"])
        .arg(venv)
        .output()
    {
        Ok(o) if o.status.success() => Ok(()),
        Ok(o) => Err(format!("{}: {}{}", o.status, stdout(&o), stderr(&o))),
        Err(e) => Err(format!("cannot start python3: {e}")),
    };
    if r.is_err() {
        let _ = std::fs::remove_dir_all(venv);
    }
    r
}

/// Makes the virtual environment. Debian and Ubuntu ship `venv` (its
/// `ensurepip`) in a package of its own, `python3-venv`, which a fresh
/// machine often lacks: as root with apt-get (CI's machine) the test
/// installs it, and python3 itself if missing; otherwise it says what to
/// install.
fn make_venv(venv: &Path) {
    let Err(first) = try_venv(venv) else {
        return;
    };
    let root = std::fs::read_to_string("/proc/self/status")
        .ok()
        .and_then(|s| {
            s.lines()
                .find(|l| l.starts_with("Uid:"))
                .map(|l| l.split_whitespace().nth(1) == Some("0"))
        })
        .unwrap_or(false);
    let apt = Path::new("/usr/bin/apt-get").exists();
    assert!(
        root && apt,
        "python3 -m venv target/python-venv failed ({first}); install Python 3.11 or newer \
         with venv (Debian/Ubuntu: apt-get install python3 python3-venv) and rerun"
    );
    eprintln!("python3 -m venv failed ({first}); installing python3-venv with apt-get");
    let install = || {
        Command::new("apt-get")
            .args([
                "install",
                "-y",
                "--no-install-recommends",
                "python3",
                "python3-venv",
            ])
            .env("DEBIAN_FRONTEND", "noninteractive")
            .status()
            .is_ok_and(|s| s.success())
    };
    if !install() {
        // A fresh machine has no package lists yet.
        let _ = Command::new("apt-get").arg("update").status();
        assert!(install(), "apt-get install python3 python3-venv failed");
    }
    if let Err(e) = try_venv(venv) {
        panic!("python3 -m venv target/python-venv failed after installing python3-venv: {e}");
    }
}

fn copy_tree(from: &Path, to: &Path) {
    std::fs::create_dir_all(to).expect("mkdir");
    for e in std::fs::read_dir(from).expect("read_dir").flatten() {
        let name = e.file_name();
        if name == "__pycache__" || name.to_string_lossy().ends_with(".egg-info") || name == "build"
        {
            continue;
        }
        let (src, dst) = (e.path(), to.join(&name));
        if src.is_dir() {
            copy_tree(&src, &dst);
        } else {
            std::fs::copy(&src, &dst).expect("copy");
        }
    }
}

/// A `command = [...]` line for the Python interpreter of the venv.
fn command_line(args: &[&str]) -> String {
    let mut all = vec![python().display().to_string()];
    all.extend(args.iter().map(|a| a.to_string()));
    let quoted: Vec<String> = all.iter().map(|a| format!("{a:?}")).collect();
    format!("command = [{}]\n", quoted.join(", "))
}

/// PPV (mm/s) of every velocity column of a `receivers.csv`.
fn ppv(rows: &[Vec<f64>]) -> Vec<f64> {
    let n = rows[0].len();
    (1..n)
        .map(|c| rows.iter().map(|r| r[c].abs()).fold(0.0, f64::max))
        .collect()
}

#[test]
fn python_half_car_gives_the_builtin_half_cars_axle_loads_and_ppv() {
    // Two passes on one soil (reset to rest between them), two-way coupled
    // so that the soil's replies move the Python tyres too: the built-in
    // Volvo FL6 and the Python half-car of the same vehicle file. The
    // Python model is the built-in's integrator (Newmark, average
    // acceleration) written again in numpy, so the two agree to rounding.
    let extra = "contact = \"linear\"\ncoupling = \"two-way\"";
    let builtin = pass_table("builtin", extra, &[("volvo-fl6", 30.0, 0.0, -2.0)]);
    let python = format!(
        "{}{}",
        pass_table("python", extra, &[("volvo-fl6", 30.0, 0.0, -2.0)]),
        command_line(&["-m", "roadvib_vehicle.examples.half_car"])
    );
    let (scn, out) = write_scenario(
        "python-half-car",
        &tiny_scenario(&format!("{builtin}\n{python}"), 0.5, "half"),
    );
    run_ok(BIN, &scn, &out, &[]);

    let (hb, b) = read_table(&out.join("builtin/axle_loads.csv"));
    let (hp, p) = read_table(&out.join("python/axle_loads.csv"));
    assert_eq!(hb, ["time_s", "v0_axle1_n", "v0_axle2_n"]);
    assert_eq!(hp, hb);
    let d = max_rel_diff(&p, &b);
    assert!(d < 1e-6, "axle loads differ by {d:e} (relative)");
    // The pass loaded the axles dynamically (the hump is 5 cm high).
    let swing = b.iter().map(|r| r[1]).fold(f64::MIN, f64::max)
        - b.iter().map(|r| r[1]).fold(f64::MAX, f64::min);
    assert!(swing > 5e3, "front axle load swing {swing} N");

    let (rb_h, rb) = read_table(&out.join("builtin/receivers.csv"));
    let (rp_h, rp) = read_table(&out.join("python/receivers.csv"));
    assert_eq!(rb_h, rp_h);
    let d = max_rel_diff(&rp, &rb);
    assert!(d < 1e-6, "receiver velocities differ by {d:e} (relative)");
    for (k, (a, b)) in ppv(&rp).iter().zip(ppv(&rb)).enumerate() {
        assert!(b > 0.0, "column {} did not move", rb_h[k + 1]);
        // receivers.csv has 7 significant digits: allow its last one too.
        let digit = 10f64.powf(b.log10().floor() - 6.0);
        assert!(
            (a - b).abs() <= 1e-6 * b + digit,
            "PPV of {}: python {a} mm/s, built-in {b} mm/s",
            rb_h[k + 1]
        );
    }
    // The road file the Python vehicle read stays with the pass.
    let road = std::fs::read_to_string(out.join("python/road.v0.csv")).expect("road file");
    assert!(road.starts_with("time_s,wheel1_x_m,wheel1_y_m,wheel1_road_m,"));
    assert_eq!(
        road.lines().count(),
        1 + 1000 + 1,
        "header and windows + 1 rows"
    );
}

/// A Python program that plays a vehicle wrongly in one of three ways.
const BAD_VEHICLE: &str = r#"
import sys
import roadvib_vehicle as rv
from roadvib_vehicle.examples.half_car import from_env

def go(mode):
    env = rv.RunEnv.from_environ()
    if mode == "version":
        conn = rv.Connection(env.token, env.vehicle_id, soil_node_id=env.soil_node_id)
        conn.attach(env.pass_index, env.n_wheels, env.window_s, protocol_version=3)
    elif mode == "attach-length":
        env.window_s *= 2.0
        rv.run(from_env(env), env)
    elif mode == "window-length":
        conn = rv.Connection(env.token, env.vehicle_id, soil_node_id=env.soil_node_id)
        conn.attach(env.pass_index, env.n_wheels)
        conn.exchange(conn.window_request(0, 0.0, 2.0 * env.window_s))

try:
    go(sys.argv[1])
except rv.VehicleError as e:
    print(f"roadvib vehicle: error: {e}", file=sys.stderr)
    sys.exit(e.exit_code)
"#;

#[test]
fn python_protocol_mismatch_and_wrong_window_length_are_clear_errors_on_both_sides() {
    let dir = scratch("python-bad");
    let script = dir.join("bad_vehicle.py");
    std::fs::write(&script, BAD_VEHICLE).expect("write script");
    let script = script.display().to_string();
    let mut passes = String::new();
    for mode in ["version", "attach-length", "window-length"] {
        passes.push_str(&pass_table(mode, "", &[("volvo-fl6", 30.0, 0.0, -2.0)]));
        passes.push_str(&command_line(&[&script, mode]));
    }
    let (scn, out) = write_scenario("python-bad-run", &tiny_scenario(&passes, 0.1, "half"));
    let o = run_scenario(BIN, &scn, &out, &[]);
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    let err = stderr(&o);
    let log = |pass: &str| {
        std::fs::read_to_string(out.join(pass).join("vehicle.v0.log")).expect("vehicle log")
    };
    let soil = std::fs::read_to_string(out.join("soil.log")).expect("soil log");

    // Protocol version 3 against the soil's 2.
    let v = log("version");
    assert!(
        v.contains("protocol version mismatch at attach: vehicle speaks v3, soil speaks v2"),
        "{v}"
    );
    assert!(
        soil.contains(
            "rejected attach from vehicle 1: protocol version mismatch: soil speaks v2, request has v3"
        ),
        "{soil}"
    );
    assert!(err.contains("pass version: FAILED"), "{err}");

    // A window length stated at attach that is not the scenario's.
    let a = log("attach-length");
    assert!(
        a.contains("the soil refused the attach: bad request (5): window length 0.001 s at attach, the soil's is 0.0005 s"),
        "{a}"
    );
    assert!(
        soil.contains("rejected attach from vehicle 65: window length 0.001 s at attach, the soil's is 0.0005 s"),
        "{soil}"
    );

    // A window of another length than the scenario's.
    let w = log("window-length");
    assert!(
        w.contains("the soil refused window 0: bad request (5) (window length 0.001 s"),
        "{w}"
    );
    assert!(
        soil.contains(
            "rejected window from vehicle 129: window length 0.001 s, the soil's is 0.0005 s"
        ),
        "{soil}"
    );
    let s = summary(&out);
    assert_eq!(s["failed_passes"], 3, "{s}");
}

/// Waits up to `limit` for `pid` to end; whether it did.
fn ends_within(pid: u32, limit: std::time::Duration) -> bool {
    let t0 = std::time::Instant::now();
    while alive(pid) && t0.elapsed() < limit {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
    !alive(pid)
}

/// Starts `roadvib run` on a long pass of the Python half-car and returns
/// (the run, its soil's pid, the Python vehicle's pid, the vehicle log).
fn long_python_run(name: &str) -> (std::process::Child, u32, u32, PathBuf) {
    let long = format!(
        "{}{}",
        pass_table(
            "long",
            "duration_s = 10.0",
            &[("volvo-fl6", 30.0, 0.0, -2.0)]
        ),
        command_line(&["-m", "roadvib_vehicle.examples.half_car"])
    );
    let (scn, out) = write_scenario(name, &tiny_scenario(&long, 0.5, "half"));
    let child = spawn_run(BIN, &scn, &out, false);
    let orch = child.id();
    let soil = wait_child(orch, "soil serve");
    let vehicle = wait_child(orch, "roadvib_vehicle.examples.half_car");
    // Wait until it is in its window loop (it imports numpy and iceoryx2
    // and reads 20001 road rows first: seconds on a loaded machine, and a
    // soil killed before the attach would be met by the connect timeout
    // instead): it logs its attach.
    let log = scn
        .parent()
        .unwrap()
        .join(format!(".out.partial-{orch}/long/vehicle.v0.log"));
    let t0 = std::time::Instant::now();
    while !std::fs::read_to_string(&log).is_ok_and(|t| t.contains("attached to pass 0"))
        && alive(vehicle)
        && t0.elapsed() < std::time::Duration::from_secs(60)
    {
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    std::thread::sleep(std::time::Duration::from_millis(300));
    assert!(
        alive(vehicle),
        "the Python vehicle ended early: {:?}",
        std::fs::read_to_string(&log)
    );
    let attached = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        attached.contains("attached to pass 0"),
        "the Python vehicle did not attach within 60 s: {attached:?}"
    );
    (child, soil, vehicle, log)
}

#[test]
fn a_python_vehicle_stops_by_itself_when_the_soil_or_the_orchestrator_dies() {
    python();
    // The soil dies while the orchestrator is frozen (so it cannot stop
    // the vehicle for it): the vehicle sees the soil's node dead.
    let (mut run, soil, vehicle, log) = long_python_run("python-soil-dies");
    let orch = run.id();
    kill(orch, "-STOP");
    kill(soil, "-9");
    let stopped = ends_within(vehicle, std::time::Duration::from_secs(5));
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    kill(orch, "-CONT");
    let status = run.wait().expect("wait for roadvib run");
    assert!(stopped, "the Python vehicle outlived the soil by 5 s");
    assert!(text.contains("is dead (no reply to the window"), "{text}");
    assert!(!status.success(), "a run whose soil died failed");

    // The orchestrator dies: the vehicle is no longer its child and stops
    // (it checks its parent before the soil, which stops for the same
    // reason a little later).
    let (mut run, soil, vehicle, log) = long_python_run("python-orchestrator-dies");
    kill(run.id(), "-9");
    let _ = run.wait();
    let stopped = ends_within(vehicle, std::time::Duration::from_secs(5));
    let text = std::fs::read_to_string(&log).unwrap_or_default();
    assert!(
        stopped,
        "the Python vehicle outlived the orchestrator by 5 s"
    );
    assert!(text.contains("the orchestrator died; stopping"), "{text}");
    assert!(
        ends_within(soil, std::time::Duration::from_secs(5)),
        "soil left behind"
    );
}
