//! The FD soil on the ranks of an MPI job (`--features mpi`; `.ci/run`
//! installs Open MPI and runs these): `roadvib run --soil-ranks N` starts
//! the soil server under `mpirun -np N`, and every file it writes is the
//! one-process run's, byte for byte; a killed rank or a killed orchestrator
//! stops everything and leaves nothing behind.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::process::{Child, Command, Stdio};
use std::time::{Duration, Instant};

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Runs `scn` on `ranks` soil ranks into a scratch folder named `name`.
fn run_on(scn: &str, ranks: usize, name: &str) -> PathBuf {
    let out = scratch(name).join("out");
    run_ok(
        BIN,
        Path::new(scn),
        &out,
        &["--soil-ranks", &ranks.to_string()],
    );
    out
}

/// Asserts that every result file (CSV) of every pass in `a` is in `b`
/// with the same bytes, `receivers.csv`, `axle_loads.csv` and
/// `surface_peaks.csv` among them.
fn same_files(a: &Path, b: &Path, passes: &[&str], what: &str) {
    for p in passes {
        let mut files: Vec<String> = std::fs::read_dir(a.join(p))
            .expect("a pass folder")
            .flatten()
            .map(|e| e.file_name().to_string_lossy().into_owned())
            .filter(|n| n.ends_with(".csv"))
            .collect();
        files.sort();
        for must in ["receivers.csv", "axle_loads.csv", "surface_peaks.csv"] {
            assert!(files.iter().any(|f| f == must), "{p}: no {must}");
        }
        for file in &files {
            let read = |d: &Path| {
                std::fs::read(d.join(p).join(file))
                    .unwrap_or_else(|e| panic!("{}: {e}", d.join(p).join(file).display()))
            };
            assert!(read(a) == read(b), "{what}: {p}/{file} differs");
        }
    }
}

/// The soil ran as MPI ranks: the run's soil log names them.
fn ran_on_ranks(out: &Path, ranks: usize) {
    let log = std::fs::read_to_string(out.join("soil.log")).unwrap_or_default();
    assert!(
        log.contains(&format!("soil: {ranks} MPI ranks")),
        "soil.log does not say it ran on {ranks} MPI ranks:\n{log}"
    );
}

#[test]
fn quick_on_2_and_3_mpi_ranks_writes_the_one_rank_bytes() {
    let one = run_on("scenarios/quick.toml", 1, "mpi-quick-1");
    for n in [2, 3] {
        let many = run_on("scenarios/quick.toml", n, &format!("mpi-quick-{n}"));
        ran_on_ranks(&many, n);
        same_files(
            &one,
            &many,
            &["truck-30kmh", "car-30kmh"],
            &format!("quick on {n} ranks"),
        );
    }
}

#[test]
fn obstacles_receivers_and_block_interfaces_across_the_faces_two_way_give_the_one_rank_bytes() {
    // two-way coupling: the surface motion under the wheels comes back
    // from the rank owning each footprint, every window
    let scn = "tests/scenarios/straddle.toml";
    let one = run_on(scn, 1, "mpi-straddle-1");
    assert!(
        one.join("car/surface_snapshots.csv").is_file(),
        "the snapshots (gathered from every rank) are compared too"
    );
    for n in [2, 3] {
        let many = run_on(scn, n, &format!("mpi-straddle-{n}"));
        ran_on_ranks(&many, n);
        same_files(&one, &many, &["car"], &format!("straddle on {n} ranks"));
    }
}

/// `roadvib run` of a 30 s truck pass on 3 soil ranks, in the background,
/// returned once the three ranks and the vehicle run: (the run, its output
/// folder, mpirun's id, the ranks' ids, the vehicle's id).
fn start_long_run_on_3_ranks(name: &str) -> (Child, PathBuf, u32, Vec<u32>, u32) {
    let long = truck_pass("long", "duration_s = 30.0");
    let (scn, out) = write_scenario(name, &tiny_scenario(&long, 0.5, "half"));
    let child = Command::new(BIN)
        .args([
            "run",
            &scn.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ])
        .args(["--soil-ranks", "3"])
        .current_dir(repo_root())
        .stdout(Stdio::piped())
        .stderr(Stdio::piped())
        .spawn()
        .expect("spawn roadvib run");
    let launcher = wait_child(child.id(), "mpirun");
    let t0 = Instant::now();
    let ranks = loop {
        let r: Vec<u32> = children_of(launcher)
            .into_iter()
            .filter(|c| cmdline(*c).contains("soil serve"))
            .collect();
        if r.len() == 3 {
            break r;
        }
        assert!(t0.elapsed() < Duration::from_secs(60), "no 3 ranks: {r:?}");
        std::thread::sleep(Duration::from_millis(10));
    };
    let vehicle = wait_child(child.id(), "vehicle run");
    // into the pass: the vehicle is exchanging windows
    std::thread::sleep(Duration::from_millis(1500));
    (child, out, launcher, ranks, vehicle)
}

/// A launched process's MPI rank (Open MPI puts it in the environment).
fn mpi_rank(pid: u32) -> Option<usize> {
    let env = std::fs::read(format!("/proc/{pid}/environ")).ok()?;
    env.split(|b| *b == 0)
        .filter_map(|kv| std::str::from_utf8(kv).ok())
        .find_map(|kv| kv.strip_prefix("OMPI_COMM_WORLD_RANK="))
        .and_then(|r| r.parse().ok())
}

#[test]
fn a_killed_rank_stops_the_run_within_seconds_and_leaves_nothing_behind() {
    let (child, out, launcher, ranks, vehicle) = start_long_run_on_3_ranks("mpi-kill-rank");
    let token = run_token(ranks[0]);
    // the last rank, not rank 0 (the server itself)
    let victim = ranks
        .iter()
        .copied()
        .find(|r| mpi_rank(*r) == Some(2))
        .expect("rank 2");
    let t0 = Instant::now();
    kill(victim, "-9");
    let o = child.wait_with_output().expect("wait");
    let took = t0.elapsed();
    assert!(took < Duration::from_secs(10), "took {took:?}");
    assert_eq!(o.status.code(), Some(1), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("soil server"),
        "no clear error: {}",
        stderr(&o)
    );
    let mut all = ranks.clone();
    all.extend([launcher, vehicle]);
    wait_gone(&all, Duration::from_secs(5));
    for p in &all {
        assert!(!alive(*p), "process {p} ({}) left behind", cmdline(*p));
    }
    assert!(!out.exists(), "a failed run must not look complete");
    let left = shm_left(&token);
    assert!(left.is_empty(), "shared memory left: {left:?}");
}

#[test]
fn a_killed_orchestrator_leaves_no_rank_behind() {
    let (mut child, _, launcher, ranks, vehicle) = start_long_run_on_3_ranks("mpi-kill-orch");
    let token = run_token(ranks[0]);
    kill(child.id(), "-9");
    let _ = child.wait();
    let mut all = ranks.clone();
    all.push(vehicle);
    // rank 0 sees the orchestrator gone within 0.2 s and aborts the job:
    // the launcher stops the other ranks and exits
    wait_gone(&all, Duration::from_secs(10));
    for p in &all {
        assert!(!alive(*p), "process {p} ({}) left behind", cmdline(*p));
    }
    // The launcher's own teardown once its ranks are gone is Open MPI's:
    // with the other MPI tests' ranks spinning beside it (9 ranks and the
    // lint on 2 cores in CI) it once took more than 10 s after the kill,
    // the ranks long gone. It must still end, not linger as an orphan.
    wait_gone(&[launcher], Duration::from_secs(60));
    assert!(
        !alive(launcher),
        "the launcher {launcher} ({}) left behind",
        cmdline(launcher)
    );
    // the dead run's shared memory is cleaned by the next run
    let p = car_pass("p", "");
    let (scn, out) = write_scenario("mpi-after-kill", &tiny_scenario(&p, 0.1, "half"));
    run_ok(BIN, &scn, &out, &[]);
    let left = shm_left(&token);
    assert!(left.is_empty(), "stale shared memory left: {left:?}");
}

/// (Refused by the same check as in a build without MPI, before the
/// launcher starts.)
#[test]
fn more_ranks_than_the_slabs_allow_is_refused_before_anything_starts() {
    let out = scratch("mpi-too-many").join("out");
    let o = run_scenario(
        BIN,
        Path::new("scenarios/quick.toml"),
        &out,
        &["--soil-ranks", "99"],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--soil-ranks 99"), "{}", stderr(&o));
    assert!(!out.exists());
}

/// The documented way to launch the ranks on a cluster: `ROADVIB_MPIRUN`
/// replaces the launcher, `{ranks}` standing for the rank count, here in
/// the form of docs/running.md with this machine's host name first (rank
/// 0, beside the vehicles) and its loopback name second, one slot and two,
/// so that 3 ranks fill them without oversubscribing. `--dry-run` prints
/// that line with the count in, and the run writes the one-rank bytes.
#[test]
fn the_launcher_from_the_environment_starts_the_ranks_on_the_hosts_it_names() {
    let host = std::fs::read_to_string("/proc/sys/kernel/hostname").expect("the host name");
    let line = format!(
        "mpirun --bind-to none -np {{ranks}} --host {}:1,localhost:2",
        host.trim()
    );
    let scn = "scenarios/quick.toml";
    let env = [("ROADVIB_MPIRUN", line.as_str())];
    let run = |out: &Path, extra: &[&str]| run_scenario_env(BIN, Path::new(scn), out, extra, &env);
    let dir = scratch("mpi-launcher");
    let dry = run(&dir.join("dry"), &["--soil-ranks", "3", "--dry-run"]);
    let want = line.replace("{ranks}", "3");
    assert!(dry.status.success(), "{}", stderr(&dry));
    assert!(
        stdout(&dry).contains(&format!("under `{want}`")),
        "the dry run does not name `{want}`:\n{}",
        stdout(&dry)
    );
    let many = dir.join("out-3");
    let o = run(&many, &["--soil-ranks", "3"]);
    assert!(o.status.success(), "{}", stderr(&o));
    ran_on_ranks(&many, 3);
    let one = run_on(scn, 1, "mpi-launcher-1");
    same_files(
        &one,
        &many,
        &["truck-30kmh", "car-30kmh"],
        "quick on 3 ranks from ROADVIB_MPIRUN",
    );
}
