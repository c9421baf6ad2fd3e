//! The runs whose orchestrator is killed with `kill -9`, in a test binary
//! of their own. Every run removes the shared memory of runs whose
//! orchestrator is gone, so a run started by any other test at the same
//! time would clean the killed run before the test has looked at what it
//! left; cargo runs test binaries one after another, and the two tests
//! here take turns.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::time::Duration;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Held by each test here for its whole length: a run started by one of
/// them cleans the stale run the other killed.
static ORCHESTRATOR_KILLS: std::sync::Mutex<()> = std::sync::Mutex::new(());

fn setup(name: &str, text: &str) -> (PathBuf, PathBuf) {
    write_scenario(name, text)
}

fn run(scn: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    run_scenario(BIN, scn, out, extra)
}

fn start(scn: &Path, out: &Path, vehicle: &str) -> (std::process::Child, u32, u32) {
    start_run(BIN, scn, out, vehicle)
}

#[test]
fn a_killed_orchestrator_leaves_no_process_behind() {
    let _one_at_a_time = ORCHESTRATOR_KILLS.lock().unwrap_or_else(|e| e.into_inner());
    let (mut child, _, soil, vehicle) = start_long_run(BIN, "cosim-kill-orchestrator");
    let token = run_token(soil);
    kill(child.id(), "-9");
    let _ = child.wait();
    wait_gone(&[soil, vehicle], Duration::from_secs(5));
    assert!(!alive(soil), "soil left behind");
    assert!(!alive(vehicle), "vehicle left behind");
    // The dead run's shared memory is cleaned by the next run.
    assert!(
        std::path::Path::new(&format!("/tmp/iceoryx2/roadvib/{token}")).exists(),
        "nothing left to clean?"
    );
    let p = car_pass("p", "");
    let (scn2, out2) = setup("cosim-after-kill", &tiny_scenario(&p, 0.1, "half"));
    run_ok(BIN, &scn2, &out2, &[]);
    assert!(
        !std::path::Path::new(&format!("/tmp/iceoryx2/roadvib/{token}")).exists(),
        "stale run not cleaned"
    );
    let left = shm_left(&token);
    assert!(left.is_empty(), "stale shared memory left: {left:?}");
}

/// `run --resume` after a `kill -9` of the orchestrator in the second of
/// two passes: the folder left behind does not look complete (no result
/// folder, `INCOMPLETE`, no completion marker in the second pass); a
/// changed scenario refuses to resume (exit 2) and leaves it as it was;
/// the resumed run keeps the first pass as it was (same files, same
/// times) and computes only the second; every result equals a clean
/// run's.
#[test]
fn a_run_killed_in_its_second_pass_resumes_from_it() {
    let _one_at_a_time = ORCHESTRATOR_KILLS.lock().unwrap_or_else(|e| e.into_inner());
    let first = truck_pass("first", "duration_s = 0.1");
    // Short passes keep the test at a few seconds: the kill comes as soon
    // as the second pass's vehicle has started, long before its 0.3 s of
    // simulated time (about 3 s of wall time here) are done.
    let second = pass_table(
        "second",
        "duration_s = 0.3",
        &[("passenger-car", 20.0, 0.0, -1.0)],
    );
    let text = tiny_scenario(&format!("{first}\n{second}"), 0.5, "half");
    let (scn, out) = setup("cosim-resume", &text);
    let (child, soil, vehicle) = start(&scn, &out, "--pass 1");
    let orch = child.id();
    let partial = out.parent().unwrap().join(format!(".out.partial-{orch}"));
    assert!(
        partial.join("first/PASS_COMPLETE.json").exists(),
        "the first pass is marked finished before the second starts"
    );
    std::thread::sleep(Duration::from_millis(50));
    kill(orch, "-9");
    let o = child.wait_with_output().expect("wait");
    assert!(!o.status.success());
    wait_gone(&[soil, vehicle], Duration::from_secs(5));
    assert!(!out.exists(), "a killed run must not look complete");
    assert!(
        partial.join("INCOMPLETE").exists(),
        "no INCOMPLETE in the left folder"
    );
    assert!(
        !partial.join("second/PASS_COMPLETE.json").exists(),
        "the killed pass looks finished"
    );
    let kept_files = ["receivers.csv", "axle_loads.csv", "PASS_COMPLETE.json"];
    let before: Vec<(Vec<u8>, std::time::SystemTime)> = kept_files
        .iter()
        .map(|f| {
            let p = partial.join("first").join(f);
            (
                std::fs::read(&p).unwrap(),
                std::fs::metadata(&p).unwrap().modified().unwrap(),
            )
        })
        .collect();

    // A changed scenario (one comment) is refused and leaves the folder.
    let changed = scn.with_file_name("changed.toml");
    std::fs::write(&changed, format!("{text}\n# one more line\n")).unwrap();
    let o = run(&changed, &out, &["--resume"]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("changed since the interrupted run"),
        "{}",
        stderr(&o)
    );
    assert!(partial.join("first/PASS_COMPLETE.json").exists());

    run_ok(BIN, &scn, &out, &["--resume"]);
    assert!(!partial.exists(), "the interrupted folder was adopted");
    assert!(!out.join("INCOMPLETE").exists());
    let s = summary(&out);
    assert_eq!(s["resumed_passes"], serde_json::json!(["first"]), "{s}");
    assert_eq!(s["complete"], true);
    for (f, (bytes, mtime)) in kept_files.iter().zip(&before) {
        let p = out.join("first").join(f);
        assert_eq!(&std::fs::read(&p).unwrap(), bytes, "first/{f} changed");
        assert_eq!(
            &std::fs::metadata(&p).unwrap().modified().unwrap(),
            mtime,
            "first/{f} was written again"
        );
    }
    assert!(out.join("second/PASS_COMPLETE.json").exists());

    // The same scenario run without interruption.
    let (scn2, out2) = setup("cosim-resume-clean", &text);
    run_ok(BIN, &scn2, &out2, &[]);
    for pass in ["first", "second"] {
        for f in ["receivers.csv", "axle_loads.csv"] {
            let a = std::fs::read_to_string(out.join(pass).join(f)).unwrap();
            let b = std::fs::read_to_string(out2.join(pass).join(f)).unwrap();
            assert!(a == b, "{pass}/{f} differs from the clean run's");
        }
    }
    let ppv = |s: &serde_json::Value| s["passes"].clone();
    let mut a = ppv(&s);
    let mut b = ppv(&summary(&out2));
    for v in [&mut a, &mut b] {
        for p in v.as_array_mut().unwrap() {
            for k in ["wall_s", "soil_pid", "timing"] {
                p.as_object_mut().unwrap().remove(k);
            }
        }
    }
    assert_eq!(a, b, "the summaries' passes differ");
}
