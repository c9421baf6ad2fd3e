//! Property test of whole scenarios: every key of `[soil]` (with its
//! damping, grid, layers and pavement), `[[pass]]` (with its vehicles and
//! its own road), `[[receiver]]`, `[road]` (obstacles of every kind, band,
//! roughness) and `[output]` is set, kept, dropped or given a wild value
//! (NaN, infinities, zero, negatives, extremes, wrong types). Loading and
//! `check` never panic, and an error names its key: with one key changed,
//! every error names that key; with many changed, every error names one of
//! the scenario's keys.

use proptest::prelude::*;
use roadvib::scenario::Scenario;
use roadvib_tests::repo_root;
use std::path::PathBuf;

/// One key of the base scenario: its name as written in its table (a
/// dotted key for an inline table's field), its valid value, and other
/// valid values.
type Key = (&'static str, &'static str, &'static [&'static str]);

/// The base scenario, table by table (`@vehicles/` is replaced by the
/// repository's vehicle folder): small and valid, every key present.
const TABLES: &[(&str, &[Key])] = &[
    (
        "",
        &[("version", "1", &[]), ("name", "\"fuzz\"", &["\"f-2\""])],
    ),
    (
        "[simulation]",
        &[
            ("window_s", "0.0005", &["0.001"]),
            ("duration_s", "0.3", &["0.2"]),
            ("threads", "1", &["2"]),
        ],
    ),
    ("[road]", &[]),
    (
        "[[road.obstacle]]",
        &[
            ("kind", "\"sine-hump\"", &[]),
            ("start_m", "2.0", &["1.5"]),
            ("length_m", "0.42", &["0.6"]),
            ("height_m", "0.05", &["0.07"]),
            ("band.x_min_m", "-3.0", &["-2.0"]),
            ("band.x_max_m", "3.0", &["2.0"]),
        ],
    ),
    (
        "[[road.obstacle]]",
        &[
            ("kind", "\"plateau\"", &[]),
            ("start_m", "4.0", &["3.5"]),
            ("height_m", "0.05", &["0.03"]),
            ("up_ramp_m", "0.3", &["0.5"]),
            ("top_m", "1.0", &["1.3"]),
            ("down_ramp_m", "0.3", &["0.4"]),
        ],
    ),
    (
        "[road.roughness]",
        &[
            ("class", "\"B\"", &["\"A\"", "\"C\""]),
            ("seed", "42", &["7"]),
            ("length_m", "60.0", &["40.0"]),
            ("n_min_cycles_m", "0.05", &["0.1"]),
            ("n_max_cycles_m", "10.0", &["5.0"]),
            ("same_seed_both_tracks", "false", &["true"]),
        ],
    ),
    (
        "[[pass]]",
        &[
            ("name", "\"truck\"", &["\"t.1\""]),
            ("contact", "\"linear\"", &["\"unilateral\""]),
            ("duration_s", "0.3", &["0.25"]),
            ("coupling", "\"one-way\"", &["\"two-way\""]),
            ("continue", "false", &[]),
        ],
    ),
    (
        "[[pass.vehicle]]",
        &[
            (
                "file",
                "\"@vehicles/volvo-fl6.toml\"",
                &["\"@vehicles/volvo-fl6-air.toml\""],
            ),
            ("name", "\"fl6\"", &["\"v_1\""]),
            ("speed_kmh", "30.0", &["20.0", "45.0"]),
            ("lane_offset_m", "0.0", &["0.5"]),
            ("start_y_m", "-2.0", &["-1.0"]),
            ("entry_time_s", "0.0", &["0.05"]),
            ("contact", "\"linear\"", &["\"unilateral\""]),
            ("tyre", "\"point\"", &["{ footprint_m = 0.25 }"]),
        ],
    ),
    (
        "[[pass]]",
        &[
            ("name", "\"car\"", &["\"c2\""]),
            ("duration_s", "0.2", &["0.3"]),
            ("continue", "true", &["false"]),
        ],
    ),
    ("[pass.road]", &[]),
    (
        "[[pass.road.obstacle]]",
        &[
            ("kind", "\"circular-hump\"", &[]),
            ("start_m", "2.0", &["2.5"]),
            ("chord_m", "0.5", &["0.8"]),
            ("height_m", "0.05", &["0.06"]),
        ],
    ),
    (
        "[[pass.road.obstacle]]",
        &[
            ("kind", "\"measured\"", &[]),
            ("start_m", "4.0", &["3.0"]),
            ("file", "\"profile.csv\"", &[]),
        ],
    ),
    (
        "[pass.road.roughness]",
        &[("gd_n0_m3", "16e-6", &["64e-6"]), ("seed", "3", &["4"])],
    ),
    (
        "[[pass.vehicle]]",
        &[
            ("file", "\"@vehicles/passenger-car.toml\"", &[]),
            ("speed_kmh", "36.0", &["25.0"]),
            ("start_y_m", "-1.0", &["-0.5"]),
            ("command", "[\"true\"]", &["[\"sh\", \"-c\", \"true\"]"]),
        ],
    ),
    (
        "[output]",
        &[
            ("snapshots", "2", &["0", "5"]),
            ("snapshot_times_s", "[0.1, 0.2]", &["[0.05]"]),
            ("vtk", "true", &["false"]),
            ("vtk_volume", "false", &["true"]),
        ],
    ),
    (
        "[soil]",
        &[
            ("engine", "\"fd\"", &[]),
            ("h_m", "0.5", &["0.25"]),
            ("order", "4", &[]),
            ("domain", "\"full\"", &[]),
            ("x_extent_m", "6.0", &["7.0"]),
            ("y_min_m", "-6.0", &["-5.0"]),
            ("y_max_m", "9.0", &["10.0"]),
            ("depth_m", "8.0", &["9.0"]),
            ("f_max_hz", "20.0", &["15.0"]),
            ("cfl_safety", "0.9", &["0.8"]),
            ("bottom", "\"absorbing\"", &["\"rigid\""]),
            ("absorbing", "\"pml\"", &["\"dashpot\""]),
            ("lateral", "\"absorbing\"", &["\"rigid\""]),
            ("periodic_x", "false", &[]),
            ("periodic_y", "false", &[]),
            ("pml_cells", "8", &["12"]),
            ("pml_reflection", "1e-3", &["1e-4"]),
            ("pml_f0_hz", "10.0", &["8.0"]),
            ("pml_multiaxial_ratio", "0.1", &["0.2"]),
            ("footprint_x_m", "0.3", &["0.2"]),
            ("footprint_y_m", "0.3", &["0.25"]),
            ("output_interval_s", "0.0005", &["0.001"]),
            ("allow_under_resolved", "false", &["true"]),
            ("blowup_check_steps", "50", &["20"]),
            ("blowup_velocity_m_s", "100.0", &["50.0"]),
        ],
    ),
    (
        "[soil.damping]",
        &[
            ("kind", "\"constant-q\"", &[]),
            ("ratio", "0.03", &["0.02"]),
            ("f1_hz", "5.0", &["4.0"]),
            ("f2_hz", "20.0", &["25.0"]),
            ("mechanisms", "3", &["4"]),
            ("memory", "\"full\"", &[]),
        ],
    ),
    ("[soil.grid]", &[("kind", "\"blocks\"", &[])]),
    (
        "[[soil.grid.block]]",
        &[("top_m", "3.0", &["3.5"]), ("factor", "2", &[])],
    ),
    (
        "[[soil.layer]]",
        &[
            ("name", "\"top\"", &["\"clay\""]),
            ("thickness_m", "1.5", &["1.0"]),
            ("e_mpa", "115.0", &["120.0"]),
            ("poisson", "0.33", &["0.3"]),
            ("density_kg_m3", "1900.0", &["1800.0"]),
        ],
    ),
    (
        "[[soil.layer]]",
        &[
            ("thickness_m", "6.5", &["7.0"]),
            ("vp_m_s", "450.0", &["500.0"]),
            ("vs_m_s", "220.0", &["230.0"]),
            ("density_kg_m3", "2000.0", &["2100.0"]),
        ],
    ),
    ("[soil.pavement]", &[("width_m", "3.0", &["4.0"])]),
    (
        "[[soil.pavement.layer]]",
        &[
            ("thickness_m", "0.5", &["1.0"]),
            ("e_mpa", "9150.0", &["5000.0"]),
            ("poisson", "0.33", &["0.35"]),
            ("density_kg_m3", "2100.0", &["2200.0"]),
        ],
    ),
    (
        "[[receiver]]",
        &[
            ("name", "\"x2\"", &["\"r.2\""]),
            ("x_m", "2.0", &["3.0"]),
            ("y_m", "2.2", &["1.0"]),
            ("depth_m", "0.0", &["0.5"]),
        ],
    ),
    (
        "[[receiver]]",
        &[
            ("name", "\"x5\"", &[]),
            ("x_m", "5.0", &["-4.0"]),
            ("y_m", "2.2", &["3.0"]),
        ],
    ),
];

/// Values that are no number or of the wrong type for most keys: NaN,
/// infinities, strings, arrays, tables. A key's own check catches them, so
/// the error must name that key.
const NOT_A_VALUE: &[&str] = &[
    "nan",
    "+inf",
    "-inf",
    "\"\"",
    "\"x\"",
    "\"nan\"",
    "[]",
    "[nan]",
    "[1.0, nan]",
    "{}",
    "{ footprint_m = nan }",
];

/// Numbers at the edges (zero, negatives, extremes, beyond 64 bits) and a
/// boolean. A value in its own key's range may break a rule between keys
/// (a receiver outside a shrunk ground model, a layer too soft for the
/// grid), whose error names the other key of the rule.
const EXTREME: &[&str] = &[
    "0",
    "0.0",
    "-1.0",
    "-7",
    "1e308",
    "-1e308",
    "1e-308",
    "5e-324",
    "123456789012345",
    "18446744073709551615",
    "true",
];

/// The wild value `i`: the values that are no number first.
fn wild(i: usize) -> &'static str {
    let i = i % (NOT_A_VALUE.len() + EXTREME.len());
    NOT_A_VALUE
        .get(i)
        .copied()
        .unwrap_or_else(|| EXTREME[i - NOT_A_VALUE.len()])
}

/// What happens to one key.
#[derive(Debug, Clone)]
enum Change {
    Keep,
    Other(usize),
    Wild(usize),
    Drop,
}

/// Every key, flattened: (table index, key index).
fn all_keys() -> Vec<(usize, usize)> {
    TABLES
        .iter()
        .enumerate()
        .flat_map(|(t, (_, keys))| (0..keys.len()).map(move |k| (t, k)))
        .collect()
}

/// The scenario text with `change(t, k)` applied to each key.
fn render(change: &dyn Fn(usize, usize) -> Change) -> String {
    let vehicles = repo_root().join("scenarios/vehicles");
    let mut s = String::new();
    for (t, (header, keys)) in TABLES.iter().enumerate() {
        if !header.is_empty() {
            s.push_str(&format!("\n{header}\n"));
        }
        for (k, (name, base, other)) in keys.iter().enumerate() {
            let v = match change(t, k) {
                Change::Keep => *base,
                Change::Other(i) if !other.is_empty() => other[i % other.len()],
                Change::Other(_) => *base,
                Change::Wild(i) => wild(i),
                Change::Drop => continue,
            };
            s.push_str(&format!("{name} = {v}\n"));
        }
    }
    s.replace("@vehicles/", &format!("{}/", vehicles.display()))
}

/// A scratch scenario path for this thread, with the measured profile the
/// base scenario names beside it.
fn scratch_file() -> PathBuf {
    let dir = std::env::temp_dir().join(format!("roadvib-fuzz-scn-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let profile = dir.join("profile.csv");
    if !profile.exists() {
        std::fs::write(&profile, "s_m,z_m\n0.0,0.0\n0.2,0.03\n0.4,0.03\n0.6,0.0\n").unwrap();
    }
    dir.join(format!("s{:?}.toml", std::thread::current().id()).replace(['(', ')'], ""))
}

/// Loads and checks `text`; returns its error messages (empty when it is
/// accepted). A panic fails the property.
fn errors_of(text: &str) -> Vec<String> {
    let path = scratch_file();
    std::fs::write(&path, text).unwrap();
    match Scenario::load(&path) {
        Ok(scn) => roadvib::cmd::check::check(&scn, false).errors,
        Err(e) => vec![e.to_string()],
    }
}

/// The name a message must use for a key: its last dotted part.
fn leaf(name: &str) -> &str {
    name.rsplit('.').next().unwrap_or(name)
}

/// Whether a message names a key of the scenario (by its last part, as
/// in `soil.layer[1].vs_m_s` or the line `vs_m_s = ...` a parse error
/// quotes).
fn names_a_key(message: &str) -> bool {
    TABLES
        .iter()
        .flat_map(|(_, keys)| keys.iter())
        .any(|(name, _, _)| names(message, leaf(name)))
}

/// Whether `message` holds `key` as a key, not inside a word: after a
/// `.`, a backquote, a space or a line start, and before a space, a
/// backquote, `=`, `:`, `,`, `)`, `[` (an array element) or a line end (so
/// `name` is not found in "names").
fn names(message: &str, key: &str) -> bool {
    message.match_indices(key).any(|(i, _)| {
        let before = message[..i].chars().next_back();
        let after = message[i + key.len()..].chars().next();
        matches!(before, None | Some('.' | '`' | ' ' | '\n' | '|' | '('))
            && matches!(
                after,
                None | Some(' ' | '`' | '=' | ':' | ',' | ')' | '[' | '\n')
            )
    })
}

#[test]
fn the_base_scenario_is_accepted() {
    let errors = errors_of(&render(&|_, _| Change::Keep));
    assert!(errors.is_empty(), "{errors:#?}");
}

#[test]
fn every_other_valid_value_is_accepted() {
    for (t, k) in all_keys() {
        let (name, _, other) = TABLES[t].1[k];
        for (i, value) in other.iter().enumerate() {
            let errors = errors_of(&render(&|a, b| {
                if (a, b) == (t, k) {
                    Change::Other(i)
                } else {
                    Change::Keep
                }
            }));
            assert!(
                errors.is_empty(),
                "{} {name} = {value}: {errors:#?}",
                TABLES[t].0
            );
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 400, ..ProptestConfig::default() })]

    /// One key wild or dropped, the rest as in the base: no panic, and
    /// every error names that key when its value is no number or of the
    /// wrong type, or one of the scenario's keys otherwise.
    #[test]
    fn one_bad_key_is_named(which in 0usize..1000, w in 0usize..64, drop in 0u8..8) {
        let keys = all_keys();
        let (t, k) = keys[which % keys.len()];
        let change = if drop == 0 { Change::Drop } else { Change::Wild(w) };
        let text = render(&|a, b| if (a, b) == (t, k) { change.clone() } else { Change::Keep });
        let name = TABLES[t].1[k].0;
        let own = matches!(change, Change::Wild(_)) && NOT_A_VALUE.contains(&wild(w));
        for e in errors_of(&text) {
            if own {
                prop_assert!(
                    names(&e, leaf(name)),
                    "{} {name} = {}: the error does not name `{}`: {e}",
                    TABLES[t].0,
                    wild(w),
                    leaf(name)
                );
            } else {
                prop_assert!(names_a_key(&e), "{} {name} -> {change:?}: an error names no key: {e}", TABLES[t].0);
            }
        }
    }

    /// Many keys changed at once: no panic, and every error names one of
    /// the scenario's keys.
    #[test]
    fn many_changed_keys_never_panic(changes in proptest::collection::vec((0u8..20, 0usize..64), 150)) {
        let keys = all_keys();
        let change = |t: usize, k: usize| {
            let i = keys.iter().position(|&x| x == (t, k)).unwrap_or(0);
            let (c, v) = changes[i % changes.len()];
            match c {
                0 => Change::Drop,
                1 | 2 => Change::Wild(v),
                3..=5 => Change::Other(v),
                _ => Change::Keep,
            }
        };
        let text = render(&change);
        for e in errors_of(&text) {
            prop_assert!(names_a_key(&e), "an error names no key: {e}");
        }
    }
}
