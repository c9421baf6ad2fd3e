//! `roadvib check --ranks N`: the split of the FD grid into slabs along y
//! for N processes, its cost, and the bad rank counts it refuses; `roadvib
//! run --soil-ranks N` refuses the same before anything runs.

use roadvib_tests::*;
use serde_json::Value;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

fn check_json(args: &[&str]) -> Value {
    let o = roadvib(BIN, args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("json")
}

#[test]
fn check_ranks_adds_the_decomposition_and_keeps_every_key() {
    let scn = "scenarios/lombaert2003-plateau.toml";
    let plain = check_json(&["check", scn, "--json"]);
    let d = check_json(&["check", scn, "--json", "--ranks", "3"]);
    for (k, _) in plain["soil"].as_object().unwrap() {
        assert!(d["soil"].get(k).is_some(), "soil.{k} is gone");
    }
    for k in plain.as_object().unwrap().keys() {
        assert!(d.get(k).is_some(), "{k} is gone");
    }
    assert!(plain["soil"].get("decomposition").is_none());
    let dec = &d["soil"]["decomposition"];
    assert_eq!(dec["ranks"], 3);
    assert_eq!(
        dec["max_ranks"], 23,
        "69 nodes of the coarse block along y, 3 per slab"
    );
    let share = dec["communication_share"].as_f64().unwrap();
    assert!(share > 0.0 && share < 1.0, "{share}");
    let ranks = dec["per_rank"].as_array().unwrap();
    assert_eq!(ranks.len(), 3);
    // y from the low absorbing layer's edge (-14 m - 12 cells of 0.25 m)
    // to the high one's, each slab starting where the one before ends
    let y = |r: &Value, k: &str| r[k].as_f64().unwrap();
    assert_eq!(y(&ranks[0], "y_min_m"), -17.0);
    assert_eq!(y(&ranks[2], "y_max_m"), 17.0);
    for w in ranks.windows(2) {
        assert_eq!(y(&w[0], "y_max_m"), y(&w[1], "y_min_m"));
    }
    // the slabs' updates sum to the grid's per step; the middle rank has
    // two faces, the end ones one
    let per_step =
        d["soil"]["cell_updates"].as_f64().unwrap() / d["soil"]["total_steps"].as_f64().unwrap();
    let sum: f64 = ranks
        .iter()
        .map(|r| r["cell_updates_per_step"].as_f64().unwrap())
        .sum();
    assert!(
        (sum / per_step - 1.0).abs() < 1e-9,
        "{sum} against {per_step}"
    );
    let cells: u64 = ranks.iter().map(|r| r["cells"].as_u64().unwrap()).sum();
    assert_eq!(cells, d["soil"]["cells"].as_u64().unwrap());
    let halo = |r: &Value| r["halo_bytes_per_step"].as_u64().unwrap();
    assert_eq!(halo(&ranks[1]), 2 * halo(&ranks[0]));
    assert_eq!(halo(&ranks[0]), halo(&ranks[2]));
    assert!(halo(&ranks[0]) > 0);
    // each rank's arrays hold its slab and halo: together the grid once
    // and the halos (the top block's 4 planes and the deeper block's 2
    // across each of the two faces, of 137 and 69 planes), the middle
    // rank's the most
    let memory = |r: &Value| r["memory_bytes"].as_f64().unwrap();
    let whole = d["soil"]["memory_bytes"].as_f64().unwrap();
    let total: f64 = ranks.iter().map(memory).sum();
    assert!(
        total > whole && total < 1.2 * whole,
        "{total} against {whole}"
    );
    assert!(ranks.iter().all(|r| memory(r) < 0.5 * whole));
    assert!(memory(&ranks[1]) > memory(&ranks[0]).max(memory(&ranks[2])));
    let one = check_json(&["check", scn, "--json", "--ranks", "1"]);
    assert_eq!(
        one["soil"]["decomposition"]["per_rank"][0]["memory_bytes"], one["soil"]["memory_bytes"],
        "one rank holds the whole grid"
    );
    let one = &one["soil"]["decomposition"];
    assert_eq!(one["per_rank"][0]["halo_bytes_per_step"], 0);
    assert_eq!(one["communication_share"], 0.0);
}

#[test]
fn check_ranks_prints_the_corridor_on_64_ranks() {
    let o = roadvib(BIN, &["check", "scenarios/corridor.toml", "--ranks", "64"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let out = stdout(&o);
    assert!(
        out.contains("decomposition (check only, nothing runs on 64 ranks): 64 slabs along y"),
        "{out}"
    );
    assert!(out.contains("halo bytes/step"), "{out}");
    let rows = out
        .lines()
        .filter(|l| {
            let f: Vec<&str> = l.split_whitespace().collect();
            f.len() == 7 && f.iter().all(|x| x.parse::<f64>().is_ok())
        })
        .count();
    assert_eq!(rows, 64, "{out}");
    assert!(out.contains("% communication, efficiency"), "{out}");
    assert!(out.contains("ok: "), "{out}");
}

#[test]
fn bad_rank_counts_exit_2_naming_the_option_and_the_range() {
    for n in ["0", "24"] {
        let o = roadvib(
            BIN,
            &["check", "scenarios/lombaert2003-plateau.toml", "--ranks", n],
        );
        assert_eq!(o.status.code(), Some(2), "--ranks {n}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(&format!("--ranks {n}")), "{err}");
        assert!(err.contains("1 to 23"), "{err}");
        assert!(stdout(&o).is_empty(), "{}", stdout(&o));
    }
    let o = roadvib(BIN, &["check", "--help"]);
    assert!(
        stdout(&o).contains("Check only: nothing runs on N ranks"),
        "{}",
        stdout(&o)
    );
}

#[test]
fn bad_soil_rank_counts_exit_2_before_anything_runs() {
    for (n, says) in [("0", "at least 1"), ("18", "1 to 17")] {
        let out = scratch(&format!("soil-ranks-{n}")).join("out");
        let o = run_scenario(
            BIN,
            std::path::Path::new("scenarios/quick.toml"),
            &out,
            &["--soil-ranks", n],
        );
        assert_eq!(o.status.code(), Some(2), "--soil-ranks {n}: {}", stderr(&o));
        let err = stderr(&o);
        assert!(err.contains(&format!("--soil-ranks {n}")), "{err}");
        assert!(err.contains(says), "{err}");
        assert!(!out.exists(), "--soil-ranks {n} left {}", out.display());
    }
}
