//! Surface snapshots, VTK files, the soil's timing account and progress
//! lines (issues 4 and 5), on a tiny run in one process and co-simulated.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Snapshot times of the test scenario, s from the start of the pass.
const TIMES: [f64; 2] = [0.2, 0.3];

/// The tiny scenario with a receiver exactly on a surface vz node
/// (x = (i + 1/2) h, y = y_min + j h with h = 0.5 m), explicit snapshot
/// times and both VTK outputs.
fn scenario(dir: &Path) -> PathBuf {
    let mut text = tiny_scenario(
        &pass_table(
            "truck",
            "contact = \"linear\"",
            &[("volvo-fl6", 30.0, 0.0, -2.0)],
        ),
        0.35,
        "half",
    );
    text = text.replace(
        "[soil]",
        &format!(
            "[output]\nsnapshot_times_s = [{}, {}]\nvtk = true\nvtk_volume = true\n\n[soil]",
            TIMES[0], TIMES[1]
        ),
    );
    text.push_str("[[receiver]]\nname = \"node\"\nx_m = 2.25\ny_m = 2.0\n");
    let p = dir.join("scenario.toml");
    std::fs::write(&p, text).expect("write scenario");
    p
}

/// Runs the scenario once in one process and once co-simulated.
fn runs() -> &'static (PathBuf, PathBuf, String) {
    static RUNS: OnceLock<(PathBuf, PathBuf, String)> = OnceLock::new();
    RUNS.get_or_init(|| {
        let dir = scratch("snapshots");
        let scn = scenario(&dir);
        let local = dir.join("local");
        run_ok(BIN, &scn, &local, &["--in-process"]);
        let cosim = dir.join("cosim");
        let o = run_ok(BIN, &scn, &cosim, &[]);
        (local, cosim, stderr(&o))
    })
}

/// Columns of a CSV file whose cells are all numbers.
fn columns(path: &Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let (names, rows) = read_table(path);
    let cols = (0..names.len())
        .map(|c| rows.iter().map(|r| r[c]).collect())
        .collect();
    (names, cols)
}

fn col<'a>(t: &'a (Vec<String>, Vec<Vec<f64>>), name: &str) -> &'a [f64] {
    let i = t.0.iter().position(|n| n == name).unwrap_or_else(|| {
        panic!("no column {name} in {:?}", t.0);
    });
    &t.1[i]
}

/// The snapshot at the receiver node equals the receiver's own record at
/// the snapshot's instant (the receiver's samples, every other soil step
/// here, linearly interpolated): the two come out of the grid by different
/// code (receiver taps, surface extraction), so this checks the snapshot's
/// layout, coordinates, sign and time.
#[test]
fn snapshot_matches_the_receiver_on_its_node() {
    let (local, _, _) = runs();
    let pdir = local.join("truck");
    let summary: serde_json::Value = summary(local);
    let dt = summary["solver"]["dt_s"].as_f64().expect("solver.dt_s");
    let snaps = columns(&pdir.join("surface_snapshots.csv"));
    let rec = columns(&pdir.join("receivers.csv"));
    let (k, ts, xs, ys, vz) = (
        col(&snaps, "snapshot"),
        col(&snaps, "time_s"),
        col(&snaps, "x_m"),
        col(&snaps, "y_m"),
        col(&snaps, "vz_mm_s"),
    );
    let (rt, rvz) = (col(&rec, "time_s"), col(&rec, "node_vz_mm_s"));
    let peak = rvz.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    assert!(peak > 1e-4, "the receiver moved: peak {peak} mm/s");
    for (s, &due) in TIMES.iter().enumerate() {
        let rows: Vec<usize> = (0..k.len()).filter(|&r| k[r] as usize == s).collect();
        assert!(!rows.is_empty(), "snapshot {s} missing");
        let t = ts[rows[0]];
        // Taken at the first window end at or after the requested time.
        assert!(
            t >= due - 1e-9 && t < due + 0.0005 + 1e-9,
            "snapshot {s} at {t} s"
        );
        let r = rows
            .iter()
            .copied()
            .find(|&r| (xs[r] - 2.25).abs() < 1e-6 && (ys[r] - 2.0).abs() < 1e-6)
            .expect("the receiver's node is on the snapshot grid");
        // Leapfrog: the velocity after the step ending at t belongs to the
        // half step t - dt / 2, the time the receivers stamp it with.
        let tv = t - 0.5 * dt;
        let i = rt
            .iter()
            .rposition(|&x| x <= tv + 1e-12)
            .expect("a sample before");
        let f = (tv - rt[i]) / (rt[i + 1] - rt[i]);
        let reference = rvz[i] + f * (rvz[i + 1] - rvz[i]);
        // Interpolating a 20 Hz signal sampled every 0.5 ms errs by about
        // (2 pi f dt)^2 / 8 = 5e-4 of its amplitude.
        let diff = (vz[r] - reference).abs();
        assert!(
            diff <= 2e-3 * peak,
            "snapshot {s}: vz {} mm/s, receiver {reference} mm/s at {tv} s (peak {peak})",
            vz[r],
        );
    }
    // The snapshot grid is the peak map's grid.
    let peaks = columns(&pdir.join("surface_peaks.csv"));
    let first: Vec<usize> = (0..k.len()).filter(|&r| k[r] == 0.0).collect();
    assert_eq!(first.len(), col(&peaks, "x_m").len());
    for (n, &r) in first.iter().enumerate() {
        assert_eq!(xs[r], col(&peaks, "x_m")[n]);
        assert_eq!(ys[r], col(&peaks, "y_m")[n]);
    }
}

/// The co-simulated run's snapshots equal the one-process run's.
#[test]
fn cosim_snapshots_equal_in_process() {
    let (local, cosim, _) = runs();
    let a = read_table(&local.join("truck/surface_snapshots.csv"));
    let b = read_table(&cosim.join("truck/surface_snapshots.csv"));
    assert_eq!(a.0, b.0);
    assert_eq!(a.1.len(), b.1.len());
    let d = max_rel_diff(&a.1, &b.1);
    assert!(d < 1e-6, "relative difference {d}");
    for f in ["surface_vz_000.png", "surface_vz_001.png"] {
        let png = std::fs::read(cosim.join("truck").join(f)).expect(f);
        assert!(png.starts_with(b"\x89PNG"), "{f}");
    }
}

/// Header of a legacy VTK file as (keyword, rest) pairs, and where the
/// data after `stop` starts.
fn vtk_header(bytes: &[u8], stop: &str) -> (Vec<(String, String)>, usize) {
    let mut out = Vec::new();
    let mut pos = 0;
    while let Some(n) = bytes[pos..].iter().position(|&b| b == b'\n') {
        let line = String::from_utf8_lossy(&bytes[pos..pos + n]).into_owned();
        pos += n + 1;
        let (k, v) = line.split_once(' ').unwrap_or((&line, ""));
        out.push((k.to_string(), v.to_string()));
        if line.starts_with(stop) {
            break;
        }
    }
    (out, pos)
}

fn header_value(h: &[(String, String)], key: &str) -> String {
    h.iter()
        .find(|(k, _)| k == key)
        .map(|(_, v)| v.clone())
        .unwrap_or_else(|| panic!("no {key} in the VTK header"))
}

/// The VTK files: the surface file holds the CSV's snapshot values on the
/// right grid, and the top layer of the binary volume file is the surface.
#[test]
fn vtk_files_hold_the_snapshots() {
    let (local, _, _) = runs();
    let pdir = local.join("truck");
    let snaps = columns(&pdir.join("surface_snapshots.csv"));
    let times = std::fs::read_to_string(pdir.join("vtk/times.csv")).expect("times.csv");
    assert_eq!(times.lines().count(), 1 + TIMES.len(), "{times}");
    for s in 0..TIMES.len() {
        let vz: Vec<f64> = (0..col(&snaps, "snapshot").len())
            .filter(|&r| col(&snaps, "snapshot")[r] as usize == s)
            .map(|r| col(&snaps, "vz_mm_s")[r])
            .collect();
        let (nx, ny) = {
            let xs = col(&snaps, "x_m");
            let n = xs[..vz.len()].iter().filter(|&&x| x == xs[0]).count();
            (vz.len() / n, n)
        };
        // Surface: ASCII, x fastest.
        let bytes = std::fs::read(pdir.join(format!("vtk/surface_vz_{s:03}.vtk"))).unwrap();
        let (h, start) = vtk_header(&bytes, "LOOKUP_TABLE");
        assert_eq!(header_value(&h, "DATASET"), "STRUCTURED_POINTS");
        assert_eq!(header_value(&h, "DIMENSIONS"), format!("{nx} {ny} 1"));
        assert_eq!(header_value(&h, "SPACING"), "0.5 0.5 1");
        let values: Vec<f64> = String::from_utf8_lossy(&bytes[start..])
            .split_whitespace()
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!(values.len(), vz.len());
        for (a, b) in values.iter().zip(&vz) {
            assert!((a - b).abs() <= 1e-5 * b.abs().max(1e-9), "{a} {b}");
        }
        // Volume: binary big-endian float32, vectors then vz, z up.
        let bytes = std::fs::read(pdir.join(format!("vtk/volume_v_{s:03}.vtk"))).unwrap();
        let (h, start) = vtk_header(&bytes, "VECTORS");
        let dims: Vec<usize> = header_value(&h, "DIMENSIONS")
            .split(' ')
            .map(|t| t.parse().unwrap())
            .collect();
        assert_eq!((dims[0], dims[1]), (nx, ny));
        assert_eq!(dims[2], 9, "4 m of ground at 0.5 m: 9 node rows");
        let origin = header_value(&h, "ORIGIN");
        assert!(origin.ends_with(" -4"), "{origin}");
        let n = dims.iter().product::<usize>();
        let word = |k: usize| {
            f32::from_be_bytes(bytes[start + 4 * k..start + 4 * k + 4].try_into().unwrap()) as f64
        };
        let top = (dims[2] - 1) * nx * ny;
        for (m, b) in vz.iter().enumerate() {
            let a = word(3 * (top + m) + 2);
            assert!(
                (a - b).abs() <= 1e-5 * b.abs().max(1e-6),
                "node {m}: {a} {b}"
            );
        }
        assert!(bytes.len() > start + 16 * n, "vectors and scalars present");
    }
    assert!(pdir.join("vtk/surface_peaks.vtk").exists());
}

/// The co-simulated summary carries the soil's account of its time, and
/// stderr the progress lines.
#[test]
fn timing_and_progress_are_reported() {
    let (_, cosim, err) = runs();
    let s: serde_json::Value = summary(cosim);
    let t = &s["passes"][0]["timing"];
    assert_eq!(t["windows"].as_u64(), Some(700), "{t}");
    let share = t["coupling_share"].as_f64().unwrap();
    assert!((0.0..1.0).contains(&share), "{share}");
    assert!(t["soil_compute_s"].as_f64().unwrap() > 0.0);
    assert!(t["mcell_per_s"].as_f64().unwrap() > 0.0);
    assert!(
        err.contains("pass truck: 100.0%") && err.contains("Mcell/s"),
        "{err}"
    );
}
