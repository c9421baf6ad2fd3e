//! Helpers for the system tests: run the real `roadvib` binary on real files.

use std::path::{Path, PathBuf};
use std::process::{Child, Command, Output, Stdio};

/// Starts `bin run SCN --out OUT` in the background from the repository
/// root, its output piped when `capture`, else discarded.
pub fn spawn_run(bin: &str, scn: &Path, out: &Path, capture: bool) -> Child {
    let io = || {
        if capture {
            Stdio::piped()
        } else {
            Stdio::null()
        }
    };
    Command::new(bin)
        .args([
            "run",
            &scn.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ])
        .current_dir(repo_root())
        .stdout(io())
        .stderr(io())
        .spawn()
        .expect("spawn roadvib run")
}

/// The repository root (parent of this package).
pub fn repo_root() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("tests/ has a parent")
        .to_path_buf()
}

/// A fresh, empty scratch folder for one test in the system's temporary
/// folder, unique to this test process.
pub fn scratch(name: &str) -> PathBuf {
    let base = std::env::temp_dir().join(format!("roadvib-tests-{}-{name}", std::process::id()));
    let _ = std::fs::remove_dir_all(&base);
    std::fs::create_dir_all(&base).expect("create scratch folder");
    base
}

/// Runs `roadvib` with `args` in the repository root and returns its output.
pub fn roadvib(bin: &str, args: &[&str]) -> Output {
    roadvib_env(bin, args, &[])
}

/// [`roadvib`] with the environment variables `env` (name, value) set.
pub fn roadvib_env(bin: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    Command::new(bin)
        .args(args)
        .envs(env.iter().copied())
        .current_dir(repo_root())
        .output()
        .expect("spawn roadvib")
}

/// Writes `text` as `scenario.toml` in a fresh scratch folder named
/// `name`; returns (scenario path, output folder to give `run --out`).
pub fn write_scenario(name: &str, text: &str) -> (PathBuf, PathBuf) {
    let dir = scratch(name);
    let scn = dir.join("scenario.toml");
    std::fs::write(&scn, text).expect("write scenario");
    (scn, dir.join("out"))
}

/// `roadvib run <scn> --out <out> [extra...]` with the binary `bin`.
pub fn run_scenario(bin: &str, scn: &Path, out: &Path, extra: &[&str]) -> Output {
    run_scenario_env(bin, scn, out, extra, &[])
}

/// [`run_scenario`] with the environment variables `env` (name, value) set.
pub fn run_scenario_env(
    bin: &str,
    scn: &Path,
    out: &Path,
    extra: &[&str],
    env: &[(&str, &str)],
) -> Output {
    let s = scn.to_string_lossy().into_owned();
    let o = out.to_string_lossy().into_owned();
    let mut args = vec!["run", &s, "--out", &o];
    args.extend_from_slice(extra);
    roadvib_env(bin, &args, env)
}

/// `roadvib run <scn> --out <out> [extra...]` with the binary `bin`, which
/// must succeed (the panic shows its standard error); returns its output.
pub fn run_ok(bin: &str, scn: &Path, out: &Path, extra: &[&str]) -> Output {
    let o = run_scenario(bin, scn, out, extra);
    assert!(
        o.status.success(),
        "roadvib run {} failed: {}",
        scn.display(),
        stderr(&o)
    );
    o
}

/// A JSON file, parsed.
pub fn read_json(path: &Path) -> serde_json::Value {
    let text =
        std::fs::read_to_string(path).unwrap_or_else(|e| panic!("read {}: {e}", path.display()));
    serde_json::from_str(&text).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

/// `out/summary.json` of a run, parsed.
pub fn summary(out: &Path) -> serde_json::Value {
    read_json(&out.join("summary.json"))
}

/// Standard output as text.
pub fn stdout(o: &Output) -> String {
    String::from_utf8_lossy(&o.stdout).into_owned()
}

/// Standard error as text.
pub fn stderr(o: &Output) -> String {
    String::from_utf8_lossy(&o.stderr).into_owned()
}

/// A small co-simulation scenario (coarse two-layer ground, one soil
/// substep per window) with the given `[[pass]]` tables, simulated
/// duration (s) and domain ("half" or "full"); vehicle files are named by
/// stem (`volvo-fl6`) and resolved to the repository's `scenarios/vehicles/`.
pub fn tiny_scenario(passes: &str, duration_s: f64, domain: &str) -> String {
    let vehicles = repo_root().join("scenarios/vehicles");
    let passes = passes.replace("@vehicles/", &format!("{}/", vehicles.display()));
    format!(
        r#"version = 1
name = "tiny"

[simulation]
window_s = 0.0005
duration_s = {duration_s}
threads = 1

[road]
[[road.obstacle]]
kind = "sine-hump"
start_m = 2.0
length_m = 0.42
height_m = 0.05

{passes}

[soil]
h_m = 0.5
f_max_hz = 20.0
domain = "{domain}"
x_extent_m = 6.0
y_min_m = -6.0
y_max_m = 9.0
depth_m = 4.0
pml_cells = 6
[[soil.layer]]
thickness_m = 1.5
vp_m_s = 300.0
vs_m_s = 150.0
density_kg_m3 = 1900.0
[[soil.layer]]
thickness_m = 2.5
vp_m_s = 450.0
vs_m_s = 220.0
density_kg_m3 = 2000.0

[[receiver]]
name = "x2"
x_m = 2.0
y_m = 2.2
[[receiver]]
name = "x5"
x_m = 5.0
y_m = 2.2
"#
    )
}

/// One `[[pass]]` table with one vehicle per `(file stem, speed_kmh,
/// lane_offset_m, start_y_m)`.
pub fn pass_table(name: &str, extra: &str, vehicles: &[(&str, f64, f64, f64)]) -> String {
    let mut s = format!("[[pass]]\nname = \"{name}\"\n{extra}\n");
    for (i, (stem, v, lane, y0)) in vehicles.iter().enumerate() {
        s.push_str(&format!(
            "[[pass.vehicle]]\nfile = \"@vehicles/{stem}.toml\"\nname = \"v{i}\"\nspeed_kmh = {v}\nlane_offset_m = {lane}\nstart_y_m = {y0}\n"
        ));
    }
    s
}

/// One `[[pass]]` table of the Volvo FL6 alone at 30 km/h on the centre
/// line from y = -2 m, the truck of most system tests.
pub fn truck_pass(name: &str, extra: &str) -> String {
    pass_table(name, extra, &[("volvo-fl6", 30.0, 0.0, -2.0)])
}

/// One `[[pass]]` table of the passenger car alone at 36 km/h on the
/// centre line from y = -1 m.
pub fn car_pass(name: &str, extra: &str) -> String {
    pass_table(name, extra, &[("passenger-car", 36.0, 0.0, -1.0)])
}

/// A CSV file's column names and rows of cells as text; with `comment`,
/// lines starting with that byte are skipped.
pub fn read_cells(path: &Path, comment: Option<u8>) -> (Vec<String>, Vec<Vec<String>>) {
    let mut r = csv::ReaderBuilder::new()
        .comment(comment)
        .from_path(path)
        .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    let header = r
        .headers()
        .expect("header")
        .iter()
        .map(str::to_string)
        .collect();
    let rows = r
        .records()
        .map(|rec| rec.expect("row").iter().map(str::to_string).collect())
        .collect();
    (header, rows)
}

/// A CSV table with a text first column (lines starting with `#` skipped):
/// column names and rows.
pub fn read_text_table(path: &Path) -> (Vec<String>, Vec<Vec<String>>) {
    read_cells(path, Some(b'#'))
}

/// A `receivers.csv`: column names and rows.
pub fn read_table(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let (header, cells) = read_cells(path, None);
    let rows = cells
        .iter()
        .map(|row| {
            row.iter()
                .map(|x| x.parse::<f64>().expect("number"))
                .collect()
        })
        .collect();
    (header, rows)
}

/// The rows of `<run>/<pass>/receivers.csv`, the time first.
pub fn receiver_rows(run: &Path, pass: &str) -> Vec<Vec<f64>> {
    read_table(&run.join(pass).join("receivers.csv")).1
}

/// [`max_rel_diff`] of the receivers of `pass` in the run folder `a`
/// against the same pass in the run folder `b`.
pub fn receivers_rel_diff(a: &Path, b: &Path, pass: &str) -> f64 {
    max_rel_diff(&receiver_rows(a, pass), &receiver_rows(b, pass))
}

/// The largest |value| in column `col` of `rows`.
pub fn peak(rows: &[Vec<f64>], col: usize) -> f64 {
    rows.iter().map(|r| r[col].abs()).fold(0.0, f64::max)
}

/// The PPV z (mm/s) of the first receiver in pass `pass` of a parsed
/// `summary.json`.
pub fn ppv_z(summary: &serde_json::Value, pass: usize) -> f64 {
    summary["passes"][pass]["receivers"][0]["ppv_mm_s"]["z"]
        .as_f64()
        .unwrap()
}

/// Largest |a - b| over all velocity columns, relative to the largest |b|.
pub fn max_rel_diff(a: &[Vec<f64>], b: &[Vec<f64>]) -> f64 {
    assert_eq!(a.len(), b.len(), "row counts differ");
    let mut diff: f64 = 0.0;
    let mut scale: f64 = 0.0;
    for (ra, rb) in a.iter().zip(b) {
        for (x, y) in ra.iter().zip(rb).skip(1) {
            diff = diff.max((x - y).abs());
            scale = scale.max(y.abs());
        }
    }
    diff / scale
}

/// Process ids whose parent is `pid` (from /proc).
pub fn children_of(pid: u32) -> Vec<u32> {
    let mut out = Vec::new();
    if let Ok(entries) = std::fs::read_dir("/proc") {
        for e in entries.flatten() {
            let Ok(p) = e.file_name().to_string_lossy().parse::<u32>() else {
                continue;
            };
            if let Ok(stat) = std::fs::read_to_string(format!("/proc/{p}/stat")) {
                // Field 4 (after the parenthesised command) is the parent id.
                if let Some(rest) = stat.rsplit(')').next() {
                    let f: Vec<&str> = rest.split_whitespace().collect();
                    if f.get(1).and_then(|x| x.parse::<u32>().ok()) == Some(pid) {
                        out.push(p);
                    }
                }
            }
        }
    }
    out
}

/// Waits until a child of `pid` whose command line contains `what` runs.
pub fn wait_child(pid: u32, what: &str) -> u32 {
    let t0 = std::time::Instant::now();
    loop {
        if let Some(c) = children_of(pid)
            .into_iter()
            .find(|c| cmdline(*c).contains(what))
        {
            return c;
        }
        assert!(
            t0.elapsed() < std::time::Duration::from_secs(60),
            "no {what} child appeared"
        );
        std::thread::sleep(std::time::Duration::from_millis(10));
    }
}

/// The command line of a process, arguments joined by spaces.
pub fn cmdline(pid: u32) -> String {
    std::fs::read(format!("/proc/{pid}/cmdline"))
        .map(|b| String::from_utf8_lossy(&b).replace('\0', " "))
        .unwrap_or_default()
}

/// Whether a process exists (and is not a zombie).
pub fn alive(pid: u32) -> bool {
    match std::fs::read_to_string(format!("/proc/{pid}/stat")) {
        Ok(stat) => !stat
            .rsplit(')')
            .next()
            .is_some_and(|r| r.trim_start().starts_with('Z')),
        Err(_) => false,
    }
}

/// `bin run scn --out out` started in the background (output piped),
/// returned once its soil server runs and so does the vehicle process whose
/// command line contains `vehicle`: (the run, the soil's id, the vehicle's).
pub fn start_run(bin: &str, scn: &Path, out: &Path, vehicle: &str) -> (Child, u32, u32) {
    let child = spawn_run(bin, scn, out, true);
    let orch = child.id();
    let soil = wait_child(orch, "soil serve");
    let vehicle = wait_child(orch, vehicle);
    (child, soil, vehicle)
}

/// A run of one 30 s truck pass in the scratch folder `name`, started as
/// [`start_run`] does and left running for 300 ms more: (the run, its output
/// folder, the soil's id, the vehicle's).
pub fn start_long_run(bin: &str, name: &str) -> (Child, PathBuf, u32, u32) {
    let long = truck_pass("long", "duration_s = 30.0");
    let (scn, out) = write_scenario(name, &tiny_scenario(&long, 0.5, "half"));
    let (child, soil, vehicle) = start_run(bin, &scn, &out, "vehicle run");
    std::thread::sleep(std::time::Duration::from_millis(300));
    (child, out, soil, vehicle)
}

/// Sends `signal` ("-9", "-INT", ...) to process `pid` with kill(1).
pub fn kill(pid: u32, signal: &str) {
    let _ = Command::new("kill")
        .args([signal, &pid.to_string()])
        .status();
}

/// Waits until none of `pids` is alive, at most `limit`.
pub fn wait_gone(pids: &[u32], limit: std::time::Duration) {
    let t0 = std::time::Instant::now();
    while pids.iter().any(|p| alive(*p)) && t0.elapsed() < limit {
        std::thread::sleep(std::time::Duration::from_millis(20));
    }
}

/// The run's token from a soil server's command line (`--run <token>`):
/// the name of the run's shared memory.
pub fn run_token(soil: u32) -> String {
    cmdline(soil)
        .split_whitespace()
        .skip_while(|a| *a != "--run")
        .nth(1)
        .expect("--run in the soil server's command line")
        .to_string()
}

/// The entries of `/dev/shm` whose names contain `token_hint`.
pub fn shm_entries(token_hint: &str) -> Vec<String> {
    std::fs::read_dir("/dev/shm")
        .map(|d| {
            d.flatten()
                .map(|e| e.file_name().to_string_lossy().into_owned())
                .filter(|n| n.contains(token_hint))
                .collect()
        })
        .unwrap_or_default()
}

/// The run `token`'s shared memory left in `/dev/shm`, but iceoryx2's
/// global management segment (shared by every run on the machine).
pub fn shm_left(token: &str) -> Vec<String> {
    shm_entries(token)
        .into_iter()
        .filter(|n| !n.ends_with("global_mgmt"))
        .collect()
}
