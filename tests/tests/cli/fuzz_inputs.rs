//! Property test: arbitrary bytes and arbitrary mutations of valid scenarios
//! and vehicle files go through the parsers and the checks without a panic
//! (every outcome is a value or an error).

use proptest::prelude::*;
use roadvib::scenario::Scenario;
use roadvib_tests::repo_root;
use std::path::PathBuf;

fn valid_scenarios() -> Vec<String> {
    let vehicles = repo_root().join("scenarios/vehicles/");
    [
        "quick.toml",
        "lombaert2003-plateau.toml",
        "traffic.toml",
        "corridor.toml",
    ]
    .iter()
    .map(|f| {
        std::fs::read_to_string(repo_root().join("scenarios").join(f))
            .unwrap()
            .replace("\"vehicles/", &format!("\"{}", vehicles.display()))
    })
    .collect()
}

fn scratch_file() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadvib-fuzz-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(format!("s{:?}.toml", std::thread::current().id()).replace(['(', ')'], ""))
}

/// Loads and checks; returns whether it was accepted. Must never panic.
fn load_and_check(text: &str) -> bool {
    let path = scratch_file();
    std::fs::write(&path, text).unwrap();
    match Scenario::load(&path) {
        Ok(scn) => {
            let _ = roadvib::cmd::check::check(&scn, false);
            true
        }
        Err(e) => {
            assert!(!e.to_string().is_empty());
            false
        }
    }
}

/// A mutation of one line of a TOML text.
#[derive(Debug, Clone)]
enum Mutation {
    DeleteLine(usize),
    DuplicateLine(usize),
    ReplaceNumber(usize, f64),
    ReplaceValue(usize, String),
    Truncate(usize),
}

fn mutation() -> impl Strategy<Value = Mutation> {
    let number = prop_oneof![
        Just(0.0),
        Just(-1.0),
        Just(f64::NAN),
        Just(f64::INFINITY),
        Just(1e308),
        Just(1e-308),
        Just(0.5),
        -1e6..1e6f64
    ];
    prop_oneof![
        any::<usize>().prop_map(Mutation::DeleteLine),
        any::<usize>().prop_map(Mutation::DuplicateLine),
        (any::<usize>(), number).prop_map(|(l, x)| Mutation::ReplaceNumber(l, x)),
        (any::<usize>(), "[ -~]{0,12}").prop_map(|(l, s)| Mutation::ReplaceValue(l, s)),
        any::<usize>().prop_map(Mutation::Truncate),
    ]
}

fn apply(text: &str, muts: &[Mutation]) -> String {
    let mut lines: Vec<String> = text.lines().map(str::to_string).collect();
    for m in muts {
        if lines.is_empty() {
            break;
        }
        let n = lines.len();
        match m {
            Mutation::DeleteLine(i) => {
                lines.remove(i % n);
            }
            Mutation::DuplicateLine(i) => {
                let l = lines[i % n].clone();
                lines.insert(i % n, l);
            }
            Mutation::ReplaceNumber(i, x) => {
                let l = &mut lines[i % n];
                if let Some(eq) = l.find('=') {
                    let v = if x.is_nan() {
                        "nan".to_string()
                    } else if x.is_infinite() {
                        "inf".to_string()
                    } else {
                        format!("{x:?}")
                    };
                    *l = format!("{} = {v}", &l[..eq].trim_end());
                }
            }
            Mutation::ReplaceValue(i, s) => {
                let l = &mut lines[i % n];
                if let Some(eq) = l.find('=') {
                    *l = format!("{}= {s}", &l[..eq]);
                }
            }
            Mutation::Truncate(i) => {
                let joined = lines.join("\n");
                let mut cut = i % (joined.len() + 1);
                while !joined.is_char_boundary(cut) {
                    cut -= 1;
                }
                lines = joined[..cut].lines().map(str::to_string).collect();
            }
        }
    }
    lines.join("\n")
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 300, ..ProptestConfig::default() })]

    #[test]
    fn arbitrary_bytes_never_panic(bytes in proptest::collection::vec(any::<u8>(), 0..512)) {
        load_and_check(&String::from_utf8_lossy(&bytes));
        let _ = vehicle::Vehicle::from_toml_str(&String::from_utf8_lossy(&bytes));
    }

    #[test]
    fn mutated_scenarios_never_panic(which in 0usize..4, muts in proptest::collection::vec(mutation(), 1..4)) {
        let text = apply(&valid_scenarios()[which], &muts);
        load_and_check(&text);
    }

    #[test]
    fn mutated_vehicle_files_never_panic(which in 0usize..5, muts in proptest::collection::vec(mutation(), 1..4)) {
        let files = ["volvo-fl6", "volvo-fl6-air", "volvo-fl6-leaf", "passenger-car", "quarter-car"];
        let text = std::fs::read_to_string(repo_root().join(format!("scenarios/vehicles/{}.toml", files[which]))).unwrap();
        let mutated = apply(&text, &muts);
        if let Ok(v) = vehicle::Vehicle::from_toml_str(&mutated) {
            let _ = v.modes();
            let _ = v.static_axle_loads_n();
        }
    }
}

#[test]
fn the_unmutated_scenarios_are_accepted() {
    for t in valid_scenarios() {
        assert!(load_and_check(&t), "a shipped scenario is rejected");
    }
}
