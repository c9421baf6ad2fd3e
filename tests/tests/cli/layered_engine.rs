//! `[soil] engine = "layered"` end to end: the co-simulation (soil server
//! process with the thin-layer engine, one vehicle process per pass) equals
//! the in-process run, the outputs exist and the summary names the engine;
//! `check` prints the engine's cost; two-way coupling is refused.

use roadvib_tests::*;
use std::path::{Path, PathBuf};

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

fn layered(text: String) -> String {
    text.replace("[soil]\n", "[soil]\nengine = \"layered\"\n")
}

fn setup(name: &str, text: &str) -> (PathBuf, PathBuf) {
    write_scenario(name, text)
}

fn run(scn: &Path, out: &Path, extra: &[&str]) -> std::process::Output {
    run_scenario(BIN, scn, out, extra)
}

#[test]
fn layered_cosimulation_equals_in_process_and_names_the_engine() {
    let passes = [
        pass_table("truck", "", &[("volvo-fl6", 30.0, 0.0, -3.0)]),
        pass_table("car", "", &[("passenger-car", 40.0, 0.0, -2.0)]),
    ]
    .join("\n");
    let (scn, out) = setup(
        "layered-cosim",
        &layered(tiny_scenario(&passes, 0.8, "half")),
    );
    let o = run(&scn, &out.join("cosim"), &[]);
    assert!(o.status.success(), "co-simulation: {}", stderr(&o));
    let o = run(&scn, &out.join("local"), &["--in-process"]);
    assert!(o.status.success(), "in-process: {}", stderr(&o));
    for pass in ["truck", "car"] {
        let a = out.join("cosim").join(pass);
        let b = out.join("local").join(pass);
        for f in ["receivers.csv", "axle_loads.csv", "ppv.csv"] {
            assert!(a.join(f).exists(), "{}", a.join(f).display());
            assert!(b.join(f).exists(), "{}", b.join(f).display());
        }
        // The layered engine computes the receivers only.
        assert!(!a.join("surface_peaks.csv").exists());
        assert!(!b.join("surface_peaks.csv").exists());
        let (ha, ra) = read_table(&a.join("receivers.csv"));
        let (hb, rb) = read_table(&b.join("receivers.csv"));
        assert_eq!(ha, hb);
        assert_eq!(
            ha,
            [
                "time_s",
                "x2_vx_mm_s",
                "x2_vy_mm_s",
                "x2_vz_mm_s",
                "x5_vx_mm_s",
                "x5_vy_mm_s",
                "x5_vz_mm_s"
            ]
        );
        // 0.8 s at one sample per 0.5 ms window, from t = 0.
        assert_eq!(ra.len(), 1601, "{pass}");
        assert_eq!(ra[0][0], 0.0);
        let d = max_rel_diff(&ra, &rb);
        assert!(d < 1e-6, "{pass}: co-simulation differs by {d:e}");
        let peak = rb
            .iter()
            .flat_map(|r| r[1..].iter())
            .fold(0.0f64, |m, v| m.max(v.abs()));
        assert!(peak.is_finite() && peak > 1e-3, "{pass}: peak {peak} mm/s");
    }
    for mode in ["cosim", "local"] {
        let s = summary(&out.join(mode));
        assert_eq!(s["complete"], true);
        assert_eq!(s["solver"]["engine"], "layered", "{mode}");
        assert!(
            s["solver"]["layered"]["method"]
                .as_str()
                .unwrap_or("")
                .contains("thin-layer"),
            "{mode}: {}",
            s["solver"]
        );
        assert!(s["solver"]["layered"]["pavement"].is_string());
    }
}

#[test]
fn pavement_is_stated_as_spread_over_the_whole_surface() {
    let pavement = "[soil.pavement]\nwidth_m = 4.0\n[[soil.pavement.layer]]\nthickness_m = 0.2\nvp_m_s = 2500.0\nvs_m_s = 1250.0\ndensity_kg_m3 = 2100.0\n\n";
    let text = layered(tiny_scenario(
        &pass_table("truck", "", &[("volvo-fl6", 30.0, 0.0, -3.0)]),
        0.6,
        "half",
    ))
    .replacen("pml_cells = 6\n", &format!("pml_cells = 6\n{pavement}"), 1);
    let (scn, out) = setup("layered-pavement", &text);
    let s = scn.to_string_lossy().into_owned();
    let c = roadvib(BIN, &["check", &s]);
    assert!(c.status.success(), "{}{}", stdout(&c), stderr(&c));
    let t = stdout(&c);
    assert!(t.contains("layered engine"), "{t}");
    assert!(t.contains("sublayers"), "{t}");
    assert!(t.contains("frequencies"), "{t}");
    assert!(t.contains("pavement spread over the whole surface"), "{t}");
    let j = roadvib(BIN, &["check", &s, "--json"]);
    assert!(j.status.success());
    let v: serde_json::Value = serde_json::from_str(&stdout(&j)).expect("json");
    assert_eq!(v["soil"]["engine"], "layered");
    assert_eq!(v["soil"]["layers"], 3);
    assert!(v["soil"]["sublayers_at_f_max"].as_u64().unwrap() > 3);
    assert!(v["soil"]["frequencies"].as_u64().unwrap() > 5);

    let o = run(&scn, &out, &["--in-process"]);
    assert!(o.status.success(), "{}", stderr(&o));
    let s = summary(&out);
    assert_eq!(s["solver"]["engine"], "layered");
    assert_eq!(
        s["solver"]["layered"]["pavement_spread_over_whole_surface"],
        true
    );
    assert!(
        s["solver"]["layered"]["pavement"]
            .as_str()
            .unwrap()
            .contains("whole surface")
    );
}

#[test]
fn two_way_with_the_layered_engine_is_refused() {
    let text = layered(tiny_scenario(
        &pass_table(
            "tw",
            "coupling = \"two-way\"",
            &[("volvo-fl6", 30.0, 0.0, -3.0)],
        ),
        0.5,
        "half",
    ));
    let (scn, out) = setup("layered-two-way", &text);
    let s = scn.to_string_lossy().into_owned();
    for o in [roadvib(BIN, &["check", &s]), run(&scn, &out, &[])] {
        let err = format!("{}{}", stdout(&o), stderr(&o));
        assert_eq!(o.status.code(), Some(2), "{err}");
        assert!(err.contains("two-way") && err.contains("layered"), "{err}");
        assert!(err.contains("scenario.toml"), "{err}");
    }
    assert!(!out.exists());
}
