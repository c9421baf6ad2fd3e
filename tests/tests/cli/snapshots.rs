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
    let mut text = truck_scenario();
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

/// The tiny scenario with one truck pass of 0.35 s.
fn truck_scenario() -> String {
    tiny_scenario(&truck_pass("truck", "contact = \"linear\""), 0.35, "half")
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
        err.contains("pass truck: 100.0%")
            && err.contains("Mcell/s")
            && err.contains("; run: pass 1 of 1, ETA "),
        "{err}"
    );
}

/// The value of attribute `key` of one XML tag's text.
fn xml_attr(tag: &str, key: &str) -> String {
    let start = tag
        .find(&format!(" {key}=\""))
        .unwrap_or_else(|| panic!("no {key} in {tag}"))
        + key.len()
        + 3;
    let end = start + tag[start..].find('"').expect("closing quote");
    tag[start..end].to_string()
}

/// The time collections list every snapshot file, in order, at the time
/// the snapshot was taken (the CSV's `time_s`, within one window of the
/// requested time): the `.pvd` the XML copies (each also carrying its
/// time as `TimeValue`), the `.vtk.series` the legacy files.
#[test]
fn vtk_collections_give_every_file_its_time() {
    let (local, _, _) = runs();
    let vtk = local.join("truck/vtk");
    let snaps = columns(&local.join("truck/surface_snapshots.csv"));
    let taken: Vec<f64> = (0..TIMES.len())
        .map(|s| {
            let r = col(&snaps, "snapshot")
                .iter()
                .position(|&k| k as usize == s)
                .expect("snapshot rows");
            col(&snaps, "time_s")[r]
        })
        .collect();
    let window_s = 0.0005;
    for (t, want) in taken.iter().zip(TIMES) {
        assert!(
            *t >= want - 1e-9 && *t <= want + window_s + 1e-9,
            "{t} for {want}"
        );
    }
    let pvd = std::fs::read_to_string(vtk.join("surface_vz.pvd")).expect("surface_vz.pvd");
    assert!(pvd.contains("<VTKFile type=\"Collection\""), "{pvd}");
    let sets: Vec<(f64, String)> = pvd
        .split("<DataSet ")
        .skip(1)
        .map(|tag| {
            let tag = &tag[..tag.find("/>").expect("empty element")];
            let tag = format!(" {tag}");
            (
                xml_attr(&tag, "timestep").parse().expect("timestep"),
                xml_attr(&tag, "file"),
            )
        })
        .collect();
    assert_eq!(sets.len(), TIMES.len(), "{pvd}");
    for (s, (t, file)) in sets.iter().enumerate() {
        assert_eq!(file, &format!("surface_vz_{s:03}.vti"));
        assert!((t - taken[s]).abs() < 1e-6, "{t} against {}", taken[s]);
        let xml = std::fs::read_to_string(vtk.join(file)).expect("listed file exists");
        let at = xml.find("Name=\"TimeValue\"").expect("TimeValue field");
        let value: f64 = xml[at..]
            .split_once('>')
            .and_then(|(_, rest)| rest.split_once('<'))
            .map(|(v, _)| v.trim().parse().expect("number"))
            .expect("TimeValue value");
        assert_eq!(value, *t, "{file}");
        // The XML copy holds the same values as the legacy file.
        let data = xml.rsplit_once("format=\"ascii\">").expect("data").1;
        let vals: Vec<f64> = data[..data.find('<').unwrap()]
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        let legacy = std::fs::read(vtk.join(format!("surface_vz_{s:03}.vtk"))).unwrap();
        let (_, start) = vtk_header(&legacy, "LOOKUP_TABLE");
        let old: Vec<f64> = String::from_utf8_lossy(&legacy[start..])
            .split_whitespace()
            .map(|x| x.parse().unwrap())
            .collect();
        assert_eq!(vals, old, "{file}");
    }
    for (series, stem) in [
        ("surface_vz.vtk.series", "surface_vz"),
        ("volume_v.vtk.series", "volume_v"),
    ] {
        let v = read_json(&vtk.join(series));
        assert_eq!(v["file-series-version"], "1.0");
        let files = v["files"].as_array().expect("files");
        assert_eq!(files.len(), TIMES.len(), "{series}");
        for (s, f) in files.iter().enumerate() {
            let name = f["name"].as_str().unwrap();
            assert_eq!(name, format!("{stem}_{s:03}.vtk"));
            assert!(vtk.join(name).exists(), "{name}");
            let t = f["time"].as_f64().unwrap();
            assert!((t - taken[s]).abs() < 1e-6, "{series}: {t}");
        }
    }
}

/// Default snapshot times (`snapshots = 2`): the first map is taken when
/// the first wave from the front wheels on the hump reaches the nearest
/// receiver, not when the front axle reaches the hump (where the dynamic
/// wheel loads are still zero and the map is blank), and it shows the
/// ground moving; the last is at the end of this short pass.
#[test]
fn default_snapshots_fall_where_the_ground_moves() {
    let text = truck_scenario().replace("[soil]", "[output]\nsnapshots = 2\n\n[soil]");
    let (scn, out) = write_scenario("snapshots-default", &text);
    run_ok(BIN, &scn, &out, &["--in-process"]);
    // From the inputs: the truck's front axle (3.72 m ahead of its centre
    // of gravity, wheels 1 m either side of the centre line) reaches the
    // hump at y = 2 m from y = -2 + 3.72 at 30 km/h; the nearest receiver
    // (x = 2 m, y = 2.2 m) is hypot(1, 0.2) m from the wheel at the hump,
    // at the top layer's shear speed 150 m/s.
    let v = 30.0 / 3.6;
    let reach_s = (2.0 - (-2.0 + 3.72)) / v;
    let first_s = reach_s + (1.0f64 + 0.2 * 0.2).sqrt() / 150.0;
    let snaps = columns(&out.join("truck/surface_snapshots.csv"));
    let (k, t, vz) = (
        col(&snaps, "snapshot"),
        col(&snaps, "time_s"),
        col(&snaps, "vz_mm_s"),
    );
    let time_of = |s: f64| t[k.iter().position(|&x| x == s).expect("snapshot rows")];
    let window_s = 0.0005;
    let t0 = time_of(0.0);
    assert!(
        t0 >= first_s - 1e-9 && t0 <= first_s + window_s + 1e-9,
        "first snapshot at {t0} s, the wave reaches the nearest receiver at {first_s} s"
    );
    assert!((time_of(1.0) - 0.35).abs() < 1e-6, "{}", time_of(1.0));
    // Not blank: its largest |vz| is a fair part of the largest |vz| any
    // surface point reaches during the pass.
    let peaks = columns(&out.join("truck/surface_peaks.csv"));
    let peak = col(&peaks, "peak_vz_mm_s")
        .iter()
        .fold(0.0f64, |m, x| m.max(x.abs()));
    let first = k
        .iter()
        .zip(vz)
        .filter(|(s, _)| **s == 0.0)
        .fold(0.0f64, |m, (_, x)| m.max(x.abs()));
    assert!(peak > 0.0);
    assert!(
        first >= 0.05 * peak,
        "first map's largest |vz| {first} mm/s against the pass's {peak} mm/s"
    );
}
