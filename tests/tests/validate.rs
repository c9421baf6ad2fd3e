//! `roadvib validate` end to end on the coarse smoke-test grid:
//! every study runs through `roadvib run`, the report has every section
//! and figure, a second call reuses the runs, and the report's numbers come
//! from its inputs (a changed Table 4 changes the ratios).

use roadvib_tests::*;
use std::path::{Path, PathBuf};

// The coarse validation case and the README's quick scenario have their own
// files but run in this binary, so that its long runs share the two test
// threads. The harness starts tests in the order of their names: the
// longest, `coarse_case::coarse_validation_case_shows_the_seed_trends`,
// first, beside `coarse_fast_study_...`, then `quick::...`.
mod coarse_case;
mod quick;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");
const PNG_SIGNATURE: [u8; 8] = [0x89, b'P', b'N', b'G', b'\r', b'\n', 0x1a, b'\n'];

const SECTIONS: [&str; 14] = [
    "## Results at a glance",
    "## 1. Vehicle eigenfrequencies",
    "## 2. Front axle load over the plateau at 30 and 58 km/h",
    "## 3. Table 4",
    "## 4. PPV against distance",
    "## 5. The three speed reducers",
    "## 6. Air against leaf-spring suspension",
    "## 7. Contact variants",
    "## 8. One-way against two-way coupling",
    "## 9. Finite differences against the layered engine",
    "## 10. Grid convergence",
    "## 11. The default grid against the uniform reference grid",
    "## 12. Differences larger than 30%",
    "## The runs",
];

/// `roadvib validate --coarse` (the fast plan with `fast`, else the full
/// one) into `out`, the report at `docs`, the paper's table from `table4`.
fn validate(fast: bool, out: &Path, docs: &Path, table4: &Path) -> std::process::Output {
    let mut args = vec!["validate"];
    if fast {
        args.push("--fast");
    }
    args.extend([
        "--coarse",
        "--out",
        out.to_str().unwrap(),
        "--docs",
        docs.to_str().unwrap(),
        "--table4",
        table4.to_str().unwrap(),
    ]);
    roadvib(BIN, &args)
}

/// The cells "ours / paper (ratio)" of the Table 4 section, row by row.
fn table4_ratios(doc: &str) -> Vec<Vec<f64>> {
    let sec = &doc[doc.find("## 3. Table 4").unwrap()..];
    sec.lines()
        .skip_while(|l| !l.starts_with("| X (m)"))
        .skip(2)
        .take_while(|l| l.starts_with('|'))
        .map(|l| {
            l.split('|')
                .filter_map(|c| {
                    let c = c.trim();
                    let open = c.rfind('(')?;
                    c[open + 1..c.len() - 1].parse::<f64>().ok()
                })
                .collect()
        })
        .collect()
}

/// A coarse study's files: the scratch folder, the study folder, the
/// report's path, the paper's table, and the report.
struct Study {
    dir: PathBuf,
    out: PathBuf,
    docs: PathBuf,
    table4: PathBuf,
    doc: String,
}

/// [`validate`] (the fast plan with `fast`) in the fresh scratch folder
/// `name` with the paper's Table 4: it must succeed and write a report with
/// every section.
fn validate_coarse(fast: bool, name: &str) -> Study {
    let dir = scratch(name);
    let out = dir.join("study");
    let docs = dir.join("docs").join("validation.md");
    let table4 = repo_root().join("scenarios/reference/table4_ppv_vz.csv");
    let o = validate(fast, &out, &docs, &table4);
    assert!(o.status.success(), "validate failed: {}", stderr(&o));
    let doc = std::fs::read_to_string(&docs).expect("report written");
    for s in SECTIONS {
        assert!(doc.contains(s), "missing section {s:?}");
    }
    Study {
        dir,
        out,
        docs,
        table4,
        doc,
    }
}

/// Table 4 of the report: 6 distances x 4 speeds, each with its ratio.
fn assert_table4_has_every_ratio(doc: &str) {
    let ratios = table4_ratios(doc);
    assert_eq!(ratios.len(), 6);
    assert!(
        ratios
            .iter()
            .all(|r| r.len() == 4 && r.iter().all(|v| v.is_finite() && *v > 0.0))
    );
}

#[test]
fn coarse_fast_study_writes_every_section_and_reuses_its_runs() {
    let Study {
        dir,
        out,
        docs,
        table4,
        doc,
    } = validate_coarse(true, "validate");
    assert!(
        doc.contains("not a result"),
        "the coarse report must say it is a smoke test"
    );
    assert!(!docs.with_extension("md.partial").exists());
    // every linked figure exists and is a PNG
    let figs: Vec<PathBuf> = doc
        .match_indices("](validation/")
        .map(|(i, _)| {
            let rest = &doc[i + 2..];
            docs.parent()
                .unwrap()
                .join(&rest[..rest.find(')').unwrap()])
        })
        .collect();
    assert!(figs.len() >= 8, "{} figures linked", figs.len());
    for f in &figs {
        let bytes = std::fs::read(f).unwrap_or_else(|e| panic!("{}: {e}", f.display()));
        assert_eq!(bytes[..8], PNG_SIGNATURE, "{}", f.display());
    }
    assert_table4_has_every_ratio(&doc);
    // physics that holds on any grid: the truck's modes, and two-way coupling
    // on a stiff road changes little
    for check in [
        "| eigenfrequencies within 1% of physics.md | yes |",
        "| two-way against one-way: PPV vz difference small (below 5%) | yes |",
    ] {
        assert!(doc.contains(check), "{check}");
    }
    // the default grid's check against the uniform reference grid is there
    // (met or not: the coarse grid is no result), with both grids' cells
    assert!(
        doc.contains("| default grid against the uniform grid, validation pass: PPV vz within 3%, vx within 5% |"),
        "the default grid's check"
    );
    assert!(
        !doc.contains("default grid against the uniform grid, short hump"),
        "the fast plan has no hump on FD"
    );
    let line = doc
        .lines()
        .find(|l| l.starts_with("validation pass: study `validation` (default grid, "))
        .expect("the section names both studies");
    let cells: Vec<u64> = line
        .split(", ")
        .filter_map(|w| w.split(' ').next()?.parse().ok())
        .collect();
    assert_eq!(cells.len(), 2, "{line}");
    assert!(cells[0] < cells[1], "two different grids: {line}");
    // every study is a real run folder of `roadvib run`
    let runs = doc[doc.find("## The runs").unwrap()..]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .count();
    assert_eq!(runs, 12);
    for e in std::fs::read_dir(out.join("runs")).unwrap() {
        let p = e.unwrap().path();
        if p.is_dir() {
            assert!(p.join("summary.json").is_file(), "{}", p.display());
        }
    }

    // A second call reuses every run; the report's numbers come from its
    // inputs: Table 4 doubled halves every ratio.
    let doubled = dir.join("table4_doubled.csv");
    let mut text = String::new();
    for (k, line) in std::fs::read_to_string(&table4)
        .unwrap()
        .lines()
        .filter(|l| !l.starts_with('#'))
        .enumerate()
    {
        let row: Vec<String> = line
            .split(',')
            .enumerate()
            .map(|(c, v)| match (k, c) {
                (0, _) | (_, 0) => v.to_string(),
                _ => (2.0 * v.parse::<f64>().unwrap()).to_string(),
            })
            .collect();
        text += &(row.join(",") + "\n");
    }
    std::fs::write(&doubled, text).unwrap();
    let docs2 = dir.join("docs2").join("validation.md");
    let o = validate(true, &out, &docs2, &doubled);
    assert!(o.status.success(), "second validate failed: {}", stderr(&o));
    assert_eq!(
        stderr(&o).matches(": reused (").count(),
        12,
        "{}",
        stderr(&o)
    );
    let doc2 = std::fs::read_to_string(&docs2).unwrap();
    for (a, b) in table4_ratios(&doc)
        .iter()
        .flatten()
        .zip(table4_ratios(&doc2).iter().flatten())
    {
        // ratios are printed with 2 decimals
        assert!(
            (a / 2.0 - b).abs() <= 0.0051,
            "ratio {a} with the doubled table gave {b}"
        );
    }
}

/// All sixteen studies of the full plan on the coarse grid (h = 1 m),
/// through the whole report. Ignored in CI for its cost (about 3 minutes
/// on 2 cores); run with `cargo test --release -p roadvib-tests --test
/// validate -- --ignored`.
#[test]
#[ignore = "the full plan on the coarse grid, about 3 minutes on 2 cores"]
fn coarse_full_study_runs_every_study_on_fd_and_table_4_from_the_per_speed_studies() {
    let doc = validate_coarse(false, "validate-full").doc;
    assert!(doc.contains("Plan: **full**"));
    assert!(
        doc.contains(
            "Studies `speed-sweep-15kmh`, `speed-sweep-45kmh`, `speed-sweep-60kmh` and \
             `validation` (fd engine)"
        ),
        "Table 4 must name its four FD studies"
    );
    assert_table4_has_every_ratio(&doc);
    assert!(
        doc.contains("The same sweep on the layered engine (study `speed-sweep-layered`)"),
        "section 3 must show the layered engine's sweep beside the FD one"
    );
    assert!(doc.contains("r², layered engine |"));
    for what in ["validation pass", "short hump"] {
        assert!(
            doc.contains(&format!(
                "| default grid against the uniform grid, {what}: PPV vz within 3%, vx within 5% |"
            )),
            "the default grid's check of the {what}"
        );
    }
    // every study but the two engine checks on the FD grid
    let runs: Vec<&str> = doc[doc.find("## The runs").unwrap()..]
        .lines()
        .filter(|l| l.starts_with("| `"))
        .collect();
    assert_eq!(runs.len(), 16);
    for r in &runs {
        let engine = r.split('|').nth(3).unwrap().trim();
        let layered =
            r.starts_with("| `validation-layered`") || r.starts_with("| `speed-sweep-layered`");
        assert_eq!(engine, if layered { "layered" } else { "fd" }, "{r}");
    }
}

#[test]
fn bad_arguments_exit_2_with_a_clear_message() {
    let dir = scratch("validate-bad");
    let o = roadvib(
        BIN,
        &[
            "validate",
            "--only",
            "nosuch",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("--only nosuch: no such study") && stderr(&o).contains("speed-sweep")
    );
    let o = roadvib(
        BIN,
        &[
            "validate",
            "--scenarios",
            "/nonexistent",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("/nonexistent/"), "{}", stderr(&o));
    assert!(
        !dir.join("runs").exists(),
        "nothing runs when a scenario is broken"
    );
}

#[test]
fn a_shipped_grid_study_is_archived_and_restored_in_another_study_folder() {
    // the layered validation pass runs in seconds on the shipped settings
    let dir = scratch("validate-archive");
    let archive = dir.join("archive");
    let run = |out: &str| {
        roadvib(
            BIN,
            &[
                "validate",
                "--fast",
                "--only",
                "validation-layered",
                "--out",
                dir.join(out).to_str().unwrap(),
                "--archive",
                archive.to_str().unwrap(),
            ],
        )
    };
    let o = run("a");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("running"), "{}", stderr(&o));
    let kept = archive.join("validation-layered");
    for f in ["stamp.json", "summary.json", "30kmh/axle_loads.csv"] {
        assert!(kept.join(f).is_file(), "{f} not archived");
    }
    // only what the report reads back, not the bulk of the run folder
    let archived: Vec<_> = std::fs::read_dir(kept.join("30kmh"))
        .unwrap()
        .map(|e| e.unwrap().file_name())
        .collect();
    assert_eq!(archived, ["axle_loads.csv"]);

    // a fresh study folder (a clean clone) gets the run back from the archive
    let o = run("b");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(
        stderr(&o).contains("restored from the archive") && !stderr(&o).contains("running"),
        "{}",
        stderr(&o)
    );
    let summary = |out: &str| {
        std::fs::read_to_string(dir.join(out).join("runs/validation-layered/summary.json")).unwrap()
    };
    assert_eq!(summary("a"), summary("b"));

    // an archived run of another scenario text is not restored
    let stamp_file = kept.join("stamp.json");
    let stamp = std::fs::read_to_string(&stamp_file).unwrap();
    assert!(stamp.contains("h_m = 0.25"), "{stamp}");
    std::fs::write(&stamp_file, stamp.replace("h_m = 0.25", "h_m = 0.3")).unwrap();
    let o = run("c");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stderr(&o).contains("running"), "{}", stderr(&o));
}

/// SIGTERM to `roadvib validate` stops the study's `roadvib run` and with
/// it the run's soil and vehicle processes: nothing keeps computing.
#[test]
fn a_stopped_validate_leaves_no_run_behind() {
    let dir = scratch("validate-stop");
    let out = dir.join("study");
    let mut v = std::process::Command::new(BIN)
        .current_dir(repo_root())
        .args([
            "validate",
            "--coarse",
            "--only",
            "validation",
            "--no-archive",
        ])
        .arg("--out")
        .arg(&out)
        .stdout(std::process::Stdio::null())
        .stderr(std::process::Stdio::null())
        .spawn()
        .expect("start validate");
    // the run has started when validate has a child `roadvib run`, and
    // the run has its soil process
    let run = wait_child(v.id(), " run ");
    wait_child(run, "soil serve");
    let grandchildren = children_of(run);
    let k = std::process::Command::new("kill")
        .args(["-TERM", &v.id().to_string()])
        .status()
        .expect("kill");
    assert!(k.success());
    let status = v.wait().expect("validate ends");
    assert!(!status.success(), "a stopped validate does not succeed");
    let t1 = std::time::Instant::now();
    while alive(run) || grandchildren.iter().any(|p| alive(*p)) {
        assert!(
            t1.elapsed().as_secs() < 20,
            "the run ({run}) or its children {grandchildren:?} outlived validate"
        );
        std::thread::sleep(std::time::Duration::from_millis(100));
    }
}

#[test]
fn jobs_run_studies_at_once_and_zero_jobs_is_refused() {
    let dir = scratch("validate-jobs");
    let o = roadvib(
        BIN,
        &[
            "validate",
            "--fast",
            "--no-archive",
            "--jobs",
            "2",
            "--only",
            "validation-layered",
            "--only",
            "speed-sweep-layered",
            "--out",
            dir.to_str().unwrap(),
        ],
    );
    let err = stderr(&o);
    assert!(o.status.success(), "{err}");
    // both studies started before the first one finished
    let lines: Vec<&str> = err.lines().collect();
    let first_done = lines
        .iter()
        .position(|l| l.contains(": done ("))
        .expect(&err);
    let started = lines[..first_done]
        .iter()
        .filter(|l| l.contains("): running, log"))
        .count();
    assert_eq!(started, 2, "{err}");
    for id in ["validation-layered", "speed-sweep-layered"] {
        let runs = dir.join("runs");
        assert!(runs.join(id).join("summary.json").is_file(), "{id}: {err}");
        assert!(
            runs.join(format!("{id}.stamp.json")).is_file(),
            "{id}: {err}"
        );
    }
    let o = roadvib(
        BIN,
        &["validate", "--jobs", "0", "--out", dir.to_str().unwrap()],
    );
    assert_eq!(o.status.code(), Some(2), "{}", stderr(&o));
    assert!(stderr(&o).contains("--jobs"), "{}", stderr(&o));
}
