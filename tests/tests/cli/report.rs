//! Result files of a run: tables, plots and report.md written by
//! `roadvib run`, rebuilt by `roadvib report`, compared by `roadvib compare`.

use roadvib_tests::*;
use std::path::{Path, PathBuf};
use std::sync::OnceLock;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

const PASS_FILES: [&str; 5] = [
    "ppv.csv",
    "attenuation.json",
    "spectra.csv",
    "third_octaves.csv",
    "assessment.json",
];
const PASS_PLOTS: [&str; 6] = [
    "axle_loads.png",
    "axle_load_spectrum.png",
    "velocities.png",
    "third_octaves.png",
    "surface_peaks.png",
    "surface_vz_000.png",
];
const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

/// The tiny scenario with one truck pass (0.4 s) and the tables `more`,
/// run co-simulated in the scratch folder `name`; returns its output folder.
fn run_truck(name: &str, more: &str) -> PathBuf {
    let text = tiny_scenario(&truck_pass("truck", "contact = \"linear\""), 0.4, "half") + more;
    let (scn, out) = write_scenario(name, &text);
    run_ok(BIN, &scn, &out, &[]);
    out
}

/// One tiny co-simulated run (0.4 s, one truck pass), shared by the tests.
fn run_dir() -> &'static Path {
    static DIR: OnceLock<PathBuf> = OnceLock::new();
    DIR.get_or_init(|| run_truck("report-run", ""))
}

/// A copy of the run folder (files only, two levels) that a test may modify.
fn copy_run(name: &str) -> PathBuf {
    let dst = scratch(name).join("run");
    copy_tree(run_dir(), &dst);
    dst
}

fn copy_tree(src: &Path, dst: &Path) {
    std::fs::create_dir_all(dst).expect("mkdir");
    for e in std::fs::read_dir(src).expect("read_dir") {
        let e = e.expect("entry");
        let to = dst.join(e.file_name());
        if e.file_type().expect("type").is_dir() {
            copy_tree(&e.path(), &to);
        } else {
            std::fs::copy(e.path(), &to).expect("copy");
        }
    }
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert!(
        bytes.starts_with(&PNG_SIGNATURE),
        "{} is not a PNG",
        path.display()
    );
    assert!(
        bytes.len() > 5000,
        "{} is tiny ({} bytes)",
        path.display(),
        bytes.len()
    );
}

#[test]
fn run_writes_every_result_file() {
    let dir = run_dir();
    for f in PASS_FILES {
        let p = dir.join("truck").join(f);
        assert!(p.is_file(), "{} missing", p.display());
    }
    for f in PASS_PLOTS {
        assert_png(&dir.join("truck").join(f));
    }
    assert_png(&dir.join("ppv_vs_distance.png"));
    let md = std::fs::read_to_string(dir.join("report.md")).expect("report.md");
    assert!(md.contains("Run complete"), "{md}");
    assert!(md.contains("| x2 |") && md.contains("| x5 |"), "{md}");
    for f in PASS_PLOTS {
        assert!(md.contains(&format!("(truck/{f})")), "report.md embeds {f}");
    }
    let (h, _) = read_text_table(&dir.join("truck/third_octaves.csv"));
    assert_eq!(
        h,
        [
            "receiver",
            "component",
            "band_hz",
            "rms_mm_s",
            "level_db_re_1e-9_m_s"
        ]
    );
    let att: serde_json::Value = serde_json::from_str(
        &std::fs::read_to_string(dir.join("truck/attenuation.json")).expect("attenuation.json"),
    )
    .expect("json");
    // Two receivers: two points fit any two-parameter law exactly, so the
    // fit is skipped and says why rather than claiming r² = 1.
    for c in ["x", "y", "z"] {
        for key in ["exponential", "power"] {
            let why = att[c][key]["skipped"].as_str().unwrap_or("");
            assert!(why.contains("needs at least 3"), "{c}.{key}: {att}");
            assert!(att[c][key]["r2"].is_null(), "{c}.{key}: {att}");
        }
        assert_eq!(att[c]["ppv_mm_s"].as_array().map(Vec::len), Some(2));
    }
    assert!(md.contains("| z | skipped: 2 distinct surface receiver distance(s); an attenuation fit needs at least 3"), "{md}");
    report_numbers_have_the_stated_digits(&md);
    let spectra = std::fs::read_to_string(dir.join("truck/spectra.csv")).expect("spectra.csv");
    assert!(spectra.starts_with('#') && spectra.contains("hann"));
    assert!(spectra.contains("\nv0_axle1_kn,") && spectra.contains("\nx2_vz_mm_s,"));
}

/// The PPV table of report.md: PPV to 3 significant figures, the peak time
/// to 0.1 s, frequencies to 0.1 Hz; the vehicle table's speed as given
/// (`speed_kmh = 30`).
fn report_numbers_have_the_stated_digits(md: &str) {
    let significant = |t: &str| {
        t.trim_start_matches('-')
            .replace('.', "")
            .trim_start_matches('0')
            .len()
    };
    let decimals = |t: &str| t.split_once('.').map_or(0, |(_, d)| d.len());
    let rows: Vec<Vec<&str>> = md
        .lines()
        .filter(|l| l.starts_with("| x2 |") || l.starts_with("| x5 |"))
        .map(|l| l.trim_matches('|').split('|').map(str::trim).collect())
        .filter(|c: &Vec<&str>| c.len() == 12)
        .collect();
    assert_eq!(rows.len(), 2, "{md}");
    for r in rows {
        for ppv in &r[4..8] {
            assert!(
                significant(ppv) <= 3 && ppv.parse::<f64>().is_ok(),
                "PPV {ppv} in {r:?}"
            );
        }
        for t in &r[8..12] {
            assert_eq!(decimals(t), 1, "time/frequency {t} in {r:?}");
        }
    }
    let vehicle = md
        .lines()
        .find(|l| l.starts_with("| truck |"))
        .expect("vehicle row");
    assert!(
        vehicle.contains("| 30 | 0 |"),
        "speed and offset as given: {vehicle}"
    );
}

/// Three receivers: the attenuation fit is made, in attenuation.json and
/// report.md, with an r² below 1 (three PPVs off any one curve).
#[test]
fn attenuation_fit_with_three_receivers() {
    let out = run_truck(
        "report-three",
        "[[receiver]]\nname = \"x3\"\nx_m = 3.5\ny_m = 2.2\n",
    );
    let att = read_json(&out.join("truck/attenuation.json"));
    let r2 = att["z"]["exponential"]["r2"].as_f64().expect("r2");
    assert!(r2 > 0.0 && r2 < 1.0, "{att}");
    assert_eq!(att["z"]["ppv_mm_s"].as_array().map(Vec::len), Some(3));
    assert!(att["z"]["power"]["n"].is_f64(), "{att}");
    let md = std::fs::read_to_string(out.join("report.md")).expect("report.md");
    let row = md
        .lines()
        .find(|l| l.starts_with("| z | ") && !l.contains("skipped"))
        .unwrap_or_else(|| panic!("no fitted z row: {md}"));
    // r² to 3 significant figures: some cell of the row reads back within
    // half a unit of the third figure.
    let tol = 0.5 * 10f64.powi(r2.log10().floor() as i32 - 2) * (1.0 + 1e-9);
    assert!(
        row.split('|')
            .filter_map(|c| c.trim().parse::<f64>().ok())
            .any(|v| (v - r2).abs() <= tol),
        "{row} vs r² {r2}"
    );
}

#[test]
fn ppv_z_is_the_peak_of_abs_vz() {
    let dir = run_dir();
    let (rh, rows) = read_table(&dir.join("truck/receivers.csv"));
    let (ph, prow) = read_text_table(&dir.join("truck/ppv.csv"));
    let iz = ph
        .iter()
        .position(|h| h == "ppv_z_mm_s")
        .expect("ppv_z_mm_s");
    assert_eq!(prow.len(), 2);
    for r in &prow {
        let col = rh
            .iter()
            .position(|h| *h == format!("{}_vz_mm_s", r[0]))
            .expect("vz column");
        let peak = rows.iter().map(|row| row[col].abs()).fold(0.0, f64::max);
        let got: f64 = r[iz].parse().expect("number");
        assert_eq!(got, peak, "receiver {}", r[0]);
        assert!(peak > 0.0);
    }
}

#[test]
fn report_rebuilds_the_files_byte_for_byte() {
    let dir = copy_run("report-rebuild");
    let keep = ["ppv.csv", "third_octaves.csv", "attenuation.json"];
    let before: Vec<Vec<u8>> = keep
        .iter()
        .map(|f| std::fs::read(dir.join("truck").join(f)).expect("read"))
        .collect();
    for f in PASS_FILES.iter().chain(&PASS_PLOTS) {
        std::fs::remove_file(dir.join("truck").join(f)).expect("remove");
    }
    std::fs::remove_file(dir.join("report.md")).expect("remove");
    std::fs::remove_file(dir.join("ppv_vs_distance.png")).expect("remove");
    let o = roadvib(BIN, &["report", &dir.to_string_lossy()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("ppv.csv"), "prints what it wrote");
    for (f, b) in keep.iter().zip(&before) {
        let now = std::fs::read(dir.join("truck").join(f)).expect("rebuilt");
        assert!(now == *b, "{f} differs after `roadvib report`");
    }
    for f in PASS_PLOTS {
        assert_png(&dir.join("truck").join(f));
    }
    assert!(dir.join("report.md").is_file());
}

#[test]
fn report_of_a_folder_without_summary_is_bad_input() {
    let dir = scratch("report-empty");
    let o = roadvib(BIN, &["report", &dir.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
}

/// The summary `roadvib run` writes reads back into the typed summary the
/// report, compare and validate read, with the scenario's pass and
/// receivers.
#[test]
fn the_summary_of_a_run_reads_back_typed() {
    use roadvib::results::summary::PassStatus;
    let s = roadvib::results::RunSummary::read(run_dir()).expect("summary reads");
    assert!(s.complete);
    assert_eq!(s.failed_passes, 0);
    assert_eq!(s.passes.len(), 1);
    let p = &s.passes[0];
    assert_eq!((p.name.as_str(), p.status), ("truck", PassStatus::Ok));
    assert_eq!(p.vehicles.len(), 1);
    assert!(p.soil_pid.is_some() && p.timing.is_some(), "co-simulation");
    assert_eq!(p.receivers.len(), 2);
    for r in &p.receivers {
        assert!(
            r.ppv_mm_s.xyz().iter().all(|v| v.is_finite() && *v >= 0.0),
            "{r:?}"
        );
    }
    // Written again, the summary is the file as `roadvib run` wrote it.
    let copy = scratch("report-summary-rewrite");
    s.write(&copy).expect("write");
    assert_eq!(
        read_json(&copy.join("summary.json")),
        read_json(&run_dir().join("summary.json"))
    );
}

#[test]
fn compare_a_run_with_itself_gives_ratios_of_one() {
    let dir = run_dir().to_string_lossy().into_owned();
    let out = scratch("report-compare").join("cmp");
    let o = roadvib(
        BIN,
        &["compare", &dir, &dir, "--out", &out.to_string_lossy()],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_text_table(&out.join("compare.csv"));
    let ir = h
        .iter()
        .position(|h| h == "ratio_run2_over_run1")
        .expect("ratio column");
    assert_eq!(rows.len(), 2 * 3, "2 receivers x 3 components");
    for r in &rows {
        assert_eq!(r[ir].parse::<f64>().expect("ratio"), 1.0, "{r:?}");
    }
    assert!(
        std::fs::read_to_string(out.join("compare.md"))
            .expect("compare.md")
            .contains("run2/run1")
    );
    assert_png(&out.join("compare_ppv.png"));
}

#[test]
fn compare_matches_single_passes_by_position_when_names_differ() {
    let dir = copy_run("report-compare-renamed");
    let spath = dir.join("summary.json");
    let mut s: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(&spath).expect("summary")).expect("json");
    s["passes"][0]["name"] = serde_json::json!("truck-renamed");
    std::fs::write(&spath, s.to_string()).expect("write summary");
    let out = dir.parent().expect("parent").join("cmp");
    let a = run_dir().to_string_lossy().into_owned();
    let o = roadvib(
        BIN,
        &[
            "compare",
            &a,
            &dir.to_string_lossy(),
            "--out",
            &out.to_string_lossy(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let (h, rows) = read_text_table(&out.join("compare.csv"));
    let ir = h
        .iter()
        .position(|h| h == "ratio_run2_over_run1")
        .expect("ratio");
    assert_eq!(rows.len(), 6);
    for r in &rows {
        assert_eq!(r[ir].parse::<f64>().expect("ratio"), 1.0, "{r:?}");
    }
    let o = roadvib(BIN, &["compare", &a, "--out", &out.to_string_lossy()]);
    assert_eq!(o.status.code(), Some(2), "one folder is a usage error");
}

/// Without --out, compare prints the side-by-side table with its ratios and
/// writes nothing; with --out it prints the same table and writes the
/// files. Run B is run A with x5's PPV z doubled in its summary.
#[test]
fn compare_without_out_prints_the_table_and_writes_nothing() {
    let b = copy_run("report-compare-print");
    let spath = b.join("summary.json");
    let mut s = read_json(&spath);
    let z5 = s["passes"][0]["receivers"][1]["ppv_mm_s"]["z"]
        .as_f64()
        .expect("x5 ppv z");
    assert_eq!(s["passes"][0]["receivers"][1]["name"], "x5");
    s["passes"][0]["receivers"][1]["ppv_mm_s"]["z"] = serde_json::json!(2.0 * z5);
    std::fs::write(&spath, s.to_string()).expect("write summary");
    let a = run_dir().to_string_lossy().into_owned();
    let b_s = b.to_string_lossy().into_owned();
    let cwd = scratch("report-compare-cwd");
    let o = std::process::Command::new(BIN)
        .args(["compare", &a, &b_s])
        .current_dir(&cwd)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", stderr(&o));
    let table = stdout(&o);
    assert!(table.contains("run2/run1"), "{table}");
    let row = |rec: &str, comp: &str| {
        table
            .lines()
            .find(|l| {
                let w: Vec<&str> = l.split_whitespace().collect();
                w.first() == Some(&rec) && w.get(2) == Some(&comp)
            })
            .unwrap_or_else(|| panic!("no row {rec} {comp} in {table}"))
            .split_whitespace()
            .map(str::to_string)
            .collect::<Vec<_>>()
    };
    assert_eq!(row("x5", "z").last().map(String::as_str), Some("2.000"));
    assert_eq!(row("x2", "z").last().map(String::as_str), Some("1.000"));
    assert_eq!(row("x5", "x").last().map(String::as_str), Some("1.000"));
    assert_eq!(
        std::fs::read_dir(&cwd).expect("cwd").count(),
        0,
        "compare without --out wrote into the current folder"
    );
    assert!(!table.contains("wrote "), "{table}");

    let out = cwd.join("cmp");
    let o = roadvib(BIN, &["compare", &a, &b_s, "--out", &out.to_string_lossy()]);
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("2.000"), "{}", stdout(&o));
    for f in ["compare.csv", "compare.md"] {
        assert!(out.join(f).is_file(), "{f}");
    }
    assert_png(&out.join("compare_ppv.png"));
}
