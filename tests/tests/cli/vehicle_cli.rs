//! `roadvib modes` and `roadvib axle-loads` on the real files, checked
//! against the closed-form numbers of physics.md.

use roadvib_tests::{roadvib, scratch, stderr, stdout};

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");
const G: f64 = 9.81;

fn rel_err(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn modes_json_gives_the_volvo_eigenfrequencies() {
    let o = roadvib(
        BIN,
        &["modes", "scenarios/vehicles/volvo-fl6.toml", "--json"],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("one JSON object");
    let f: Vec<f64> = v["undamped_hz"]
        .as_array()
        .expect("undamped_hz")
        .iter()
        .map(|x| x.as_f64().unwrap())
        .collect();
    // physics.md section 3: eigen-analysis of M and K.
    let want = [1.44, 1.87, 10.77, 12.36];
    assert_eq!(f.len(), 4);
    for (got, want) in f.iter().zip(want) {
        assert!(
            rel_err(*got, want) < 0.005,
            "undamped {got} Hz, want {want} Hz"
        );
    }
    assert!(f.windows(2).all(|w| w[0] <= w[1]), "ascending");
    let damped = v["damped"].as_array().expect("damped");
    assert_eq!(damped.len(), 4);
    let mut fd: Vec<f64> = damped
        .iter()
        .map(|p| p["freq_hz"].as_f64().unwrap())
        .collect();
    fd.sort_by(f64::total_cmp);
    for (got, want) in fd.iter().zip([1.44, 1.87, 10.44, 12.11]) {
        assert!(
            rel_err(*got, want) < 0.01,
            "damped {got} Hz, want about {want} Hz"
        );
    }
    for p in damped {
        let z = p["damping_ratio"].as_f64().unwrap();
        assert!((0.05..0.3).contains(&z), "damping ratio {z}");
    }
}

#[test]
fn modes_table_names_every_mode() {
    let o = roadvib(BIN, &["modes", "scenarios/vehicles/passenger-car.toml"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    for name in ["bounce", "pitch", "roll", "hop"] {
        assert!(text.contains(name), "no {name} mode in:\n{text}");
    }
}

fn read_csv(path: &std::path::Path) -> (Vec<String>, Vec<Vec<f64>>) {
    let mut r = csv::Reader::from_path(path).expect("csv");
    let header = r.headers().unwrap().iter().map(str::to_string).collect();
    let rows = r
        .records()
        .map(|rec| {
            rec.unwrap()
                .iter()
                .map(|x| x.parse::<f64>().unwrap())
                .collect()
        })
        .collect();
    (header, rows)
}

#[test]
fn axle_loads_of_the_validation_pass() {
    let out = scratch("axle-loads-validation").join("out");
    let out_s = out.to_string_lossy().into_owned();
    let o = roadvib(
        BIN,
        &[
            "axle-loads",
            "scenarios/lombaert2003-plateau.toml",
            "--out",
            &out_s,
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let text = stdout(&o);
    assert!(text.contains("volvo-fl6_axle1"), "{text}");
    let (header, rows) = read_csv(&out.join("30kmh/axle_loads.csv"));
    assert_eq!(header, ["time_s", "volvo-fl6_axle1_n", "volvo-fl6_axle2_n"]);
    // Static shares from physics.md: (ms l2 / l + mu1) g and (ms l1 / l + mu2) g.
    let (ms, mu1, mu2, l1, l2) = (9000.0, 400.0, 600.0, 3.72, 1.49);
    let l = l1 + l2;
    let p1 = (ms * l2 / l + mu1) * G;
    let p2 = (ms * l1 / l + mu2) * G;
    assert!(
        rel_err(rows[0][1], p1) < 1e-6,
        "front static {} vs {p1}",
        rows[0][1]
    );
    assert!(
        rel_err(rows[0][2], p2) < 1e-6,
        "rear static {} vs {p2}",
        rows[0][2]
    );
    // Uniform time base at the 0.5 ms window.
    assert!((rows[1][0] - rows[0][0] - 0.0005).abs() < 1e-9);
    // Linear contact: the front axle load goes negative on the plateau
    // (physics.md: between about -19 kN and +70 kN at 30 km/h).
    let min1 = rows.iter().map(|r| r[1]).fold(f64::INFINITY, f64::min);
    let max1 = rows.iter().map(|r| r[1]).fold(f64::NEG_INFINITY, f64::max);
    assert!((-25e3..-14e3).contains(&min1), "front min {min1} N");
    assert!((60e3..80e3).contains(&max1), "front max {max1} N");
}

#[test]
fn speed_sweep_writes_one_folder_per_pass_and_loads_grow_with_speed() {
    let out = scratch("axle-loads-sweep").join("out");
    let out_s = out.to_string_lossy().into_owned();
    let o = roadvib(
        BIN,
        &["axle-loads", "scenarios/speed-sweep.toml", "--out", &out_s],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let mut peaks = Vec::new();
    for pass in ["15kmh", "30kmh", "45kmh", "60kmh"] {
        let (_, rows) = read_csv(&out.join(pass).join("axle_loads.csv"));
        peaks.push(rows.iter().map(|r| r[2]).fold(f64::NEG_INFINITY, f64::max));
    }
    assert!(
        peaks.windows(2).all(|w| w[1] > w[0]),
        "rear axle peaks {peaks:?}"
    );
}

#[test]
fn an_existing_result_folder_is_kept_without_force() {
    let out = scratch("axle-loads-force").join("out");
    let out_s = out.to_string_lossy().into_owned();
    let args = [
        "axle-loads",
        "scenarios/lombaert2003-plateau.toml",
        "--out",
        &out_s,
    ];
    assert!(roadvib(BIN, &args).status.success());
    let o = roadvib(BIN, &args);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("--force"), "{}", stderr(&o));
    let mut forced = args.to_vec();
    forced.push("--force");
    assert!(roadvib(BIN, &forced).status.success());
}
