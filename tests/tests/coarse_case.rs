//! A coarse version of the seed's validation case, run in CI: the
//! Volvo FL6 over the traffic plateau at 30 and 60 km/h on the ground of
//! `scenarios/lombaert2003-plateau.toml`, with the grid coarsened to h =
//! 0.5 m for 20 Hz (the same points per wavelength as the validation grid
//! at 40 Hz), the same receiver line (4-24 m), and a shorter pass: the
//! truck starts with its front axle 1 m before the plateau instead of 5 m
//! (on a flat road in static equilibrium its dynamic loads are zero, and
//! the ground only takes the dynamic part, so the 4 m dropped are 0.48 s
//! of an idle ground at 30 km/h), and the domain ends 7 m behind the
//! plateau instead of 14. Before the CPML fix of the damped stress update,
//! this case blew up in the bottom PML at 0.7 s: it is also that regression
//! test. It checks physics-level properties, not stored numbers: PPV rises
//! with speed at every distance and falls with distance at every speed, the
//! exponential attenuation fit has r^2 above 0.9 at both speeds and its
//! rate at 30 km/h is within a factor 2 of the paper's, and the front axle
//! load is dominated by the body modes (its dominant frequency, from a
//! plain DFT in the test, in the band of the truck's bounce and pitch modes
//! from its eigenvalue problem, far below axle hop).
//!
//! Also the speed-reducer study at vehicle level (`scenarios/speed-reducers.toml`,
//! each pass on its own road): the short hump gives the highest axle loads,
//! dominated by axle hop, the cushion and the trapezoidal plateau are
//! dominated by body modes (physics.md section 6).
//!
//! The ground runs on the automatic grid blocks (h = 1 m below 4.5 m) at
//! the default time stepping (the pavement region at three substeps per
//! step, the coarse block at the top block's step), so that CI runs them
//! end to end: 7.9e8 cell updates instead of the uniform grid's 4.1e9 at
//! one step (`roadvib check`). Measured (2026-12-23): PPV z at 30 km/h 1.81, 1.03, 0.73,
//! 0.70, 0.56, 0.37 mm/s, r^2 0.938 at both speeds; the shipped grid's
//! validation run: 1.94, 0.99, 0.71, 0.65, 0.51, 0.36 (earlier
//! measurements: soil/PERFORMANCE.md).

use roadvib_tests::*;
use serde_json::Value;
use std::path::Path;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Distances of the coarse case's receivers from the road centre, m (the
/// validation case's line).
const X_M: [f64; 6] = [4.0, 8.0, 12.0, 16.0, 20.0, 24.0];

/// Distance (m) of the front axle before the plateau at the start of a pass.
const APPROACH_M: f64 = 1.0;

/// The coarse scenario text derived from the validation scenario.
fn coarse_scenario() -> String {
    let full = std::fs::read_to_string(repo_root().join("scenarios/lombaert2003-plateau.toml"))
        .expect("read the validation scenario");
    let vehicles = repo_root().join("scenarios/vehicles");
    // Everything before the first pass (version, road) and the ground
    // (from [soil] to the receivers), with the coarse settings.
    let head = &full[..full.find("[[pass]]").expect("a pass")];
    let soil =
        &full[full.find("[soil]").expect("[soil]")..full.find("[[receiver]]").expect("receivers")];
    let mut soil = soil.to_string();
    for (from, to) in [
        ("h_m = 0.25", "h_m = 0.5"),
        ("f_max_hz = 40.0", "f_max_hz = 20.0"),
        ("f2_hz = 40.0", "f2_hz = 20.0"),
        // receivers to 24 m, 5 m from the lateral PML
        ("x_extent_m = 26.0", "x_extent_m = 29.0"),
        // the rear axle starts 6.2 m before the plateau
        ("y_min_m = -14.0", "y_min_m = -7.0"),
        ("y_max_m = 14.0", "y_max_m = 11.0"),
        ("depth_m = 15.0", "depth_m = 10.0"),
        // the grid blocks: h = 1 m below 4.5 m, where layer 5's shear
        // wavelength allows it (`roadvib check` on the case prints them),
        // so that CI runs them end to end; their absorbing layers need 12
        // fine cells (6 in the coarse block)
        (
            "[soil.damping]",
            "[soil.grid]\nkind = \"auto\"\n\n[soil.damping]",
        ),
    ] {
        assert!(soil.contains(from), "the validation scenario has {from:?}");
        soil = soil.replace(from, to);
    }
    // The centre of gravity's start: the front axle APPROACH_M before the
    // plateau (which starts at y = 0), l1 ahead of the centre of gravity.
    let truck: toml::Value = toml::from_str(
        &std::fs::read_to_string(vehicles.join("volvo-fl6.toml")).expect("read the truck"),
    )
    .expect("the truck file is TOML");
    let l1 = truck["axle"][0]["cg_offset_m"].as_float().expect("l1");
    assert!(
        full.contains("start_m = 0.0"),
        "the plateau starts at y = 0"
    );
    let start_y_m = -APPROACH_M - l1;
    let mut text = head.to_string();
    for v in [30.0, 60.0] {
        text.push_str(&format!(
            "[[pass]]\nname = \"{v}kmh\"\ncontact = \"linear\"\n[[pass.vehicle]]\nfile = \"{}/volvo-fl6.toml\"\nspeed_kmh = {v}\nstart_y_m = {start_y_m}\n\n",
            vehicles.display()
        ));
    }
    text.push_str(&soil);
    for x in X_M {
        text.push_str(&format!(
            "[[receiver]]\nname = \"x{x}\"\nx_m = {x}\ny_m = 0.95\n"
        ));
    }
    text
}

/// The frequency (Hz) of the largest DFT amplitude of `x - mean(x)` between
/// `f_lo` and `f_hi`, on a 0.02 Hz grid (a plain DFT: independent of the
/// tool's FFT).
fn dominant_hz(x: &[f64], dt: f64, f_lo: f64, f_hi: f64) -> f64 {
    let mean = x.iter().sum::<f64>() / x.len() as f64;
    let mut best = (0.0, f_lo);
    let mut f = f_lo;
    while f <= f_hi {
        let w = 2.0 * std::f64::consts::PI * f * dt;
        let (mut re, mut im) = (0.0, 0.0);
        for (n, v) in x.iter().enumerate() {
            re += (v - mean) * (w * n as f64).cos();
            im -= (v - mean) * (w * n as f64).sin();
        }
        let a = re.hypot(im);
        if a > best.0 {
            best = (a, f);
        }
        f += 0.02;
    }
    best.1
}

/// The least-squares slope of ln(PPV) against X (1/m) of the paper's
/// Table 4 at 30 km/h (`scenarios/reference/table4_ppv_vz.csv`) over the
/// distances `x_m`.
fn paper_rate_30kmh(x_m: &[f64]) -> f64 {
    let path = repo_root().join("scenarios/reference/table4_ppv_vz.csv");
    let text = std::fs::read_to_string(&path).expect("read the paper's Table 4");
    let mut lines = text.lines().filter(|l| !l.starts_with('#'));
    let head: Vec<&str> = lines.next().expect("header").split(',').collect();
    let col = head
        .iter()
        .position(|h| *h == "ppv_z_mm_s_30kmh")
        .expect("a 30 km/h column");
    let rows: Vec<(f64, f64)> = lines
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|v| v.trim().parse().unwrap()).collect();
            (c[0], c[col])
        })
        .filter(|(x, _)| x_m.iter().any(|&d| (d - x).abs() < 1e-9))
        .collect();
    assert_eq!(rows.len(), x_m.len(), "the paper has every distance");
    let n = rows.len() as f64;
    let mx = rows.iter().map(|r| r.0).sum::<f64>() / n;
    let my = rows.iter().map(|r| r.1.ln()).sum::<f64>() / n;
    let sxy: f64 = rows.iter().map(|r| (r.0 - mx) * (r.1.ln() - my)).sum();
    let sxx: f64 = rows.iter().map(|r| (r.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// The time step (s) and the front axle load history (N) of an
/// `axle_loads.csv`.
fn front_axle(path: &Path) -> (f64, Vec<f64>) {
    let (names, rows) = read_table(path);
    let c = names
        .iter()
        .position(|n| n.ends_with("_axle1_n"))
        .expect("front axle");
    (rows[1][0] - rows[0][0], rows.iter().map(|r| r[c]).collect())
}

#[test]
fn coarse_validation_case_shows_the_seed_trends() {
    let dir = scratch("validation-coarse");
    let scn = dir.join("coarse.toml");
    std::fs::write(&scn, coarse_scenario()).expect("write scenario");
    let out = dir.join("out");
    run_ok(BIN, &scn, &out, &[]);
    let summary = read_json(&out.join("summary.json"));
    let ppv = |p: usize| -> Vec<f64> {
        summary["passes"][p]["receivers"]
            .as_array()
            .expect("receivers")
            .iter()
            .map(|r| r["ppv_mm_s"]["z"].as_f64().expect("ppv z"))
            .collect()
    };
    let (slow, fast) = (ppv(0), ppv(1));
    println!("PPV z at {X_M:?} m: 30 km/h {slow:?}, 60 km/h {fast:?} mm/s");
    for k in 0..X_M.len() {
        assert!(fast[k] > slow[k], "PPV rises with speed at {} m", X_M[k]);
    }
    for p in [&slow, &fast] {
        assert!(
            p.windows(2).all(|w| w[1] < w[0]),
            "PPV falls with distance: {p:?}"
        );
    }
    // The exponential law ln(PPV) = a X + b (physics.md section 6): a good
    // fit (r^2 above 0.9, the bound) at both speeds, PPV decaying,
    // and at 30 km/h (the validation pass) the decay rate a within a factor
    // 2 of the paper's own (its Table 4 over the same distances; a factor 2
    // is the tolerance for each Table 4 cell). The receivers span
    // 4-24 m as in the validation case: over 4-16 m alone PPV falls fast
    // from 4 to 8 m and flattens from 12 to 16 m, and r^2 is 0.88 there on
    // the shipped grid too, so a shorter line would test the line, not the
    // model.
    let paper_rate = paper_rate_30kmh(&X_M);
    for pass in ["30kmh", "60kmh"] {
        let a = read_json(&out.join(pass).join("attenuation.json"));
        let r2 = a["z"]["exponential"]["r2"].as_f64().expect("r2");
        let rate = a["z"]["exponential"]["a"].as_f64().expect("a");
        println!("{pass}: ln(PPV z) = {rate:.4} X + b, r^2 = {r2:.3}");
        assert!(rate < 0.0, "{pass}: PPV decays with distance");
        assert!(r2 > 0.9, "{pass}: r^2 {r2:.3} of the exponential fit");
        if pass == "30kmh" {
            println!("paper, 30 km/h, same distances: a = {paper_rate:.4} 1/m");
            let q = rate / paper_rate;
            assert!(
                (0.5..2.0).contains(&q),
                "{pass}: decay rate {rate:.4} 1/m against the paper's {paper_rate:.4}"
            );
        }
    }

    // Over the plateau the front axle load is dominated by the body modes
    // (physics.md section 6: about 2 Hz), not by axle hop: its dominant
    // frequency lies in the body-mode band (the damped response peak sits
    // near, not on, the bounce and pitch frequencies), far below the hops.
    let modes: Vec<f64> = summary["passes"][0]["vehicles"][0]["undamped_hz"]
        .as_array()
        .expect("undamped_hz")
        .iter()
        .map(|f| f.as_f64().unwrap())
        .collect();
    let (bounce, hop) = (modes[0], modes[2]);
    for pass in ["30kmh", "60kmh"] {
        let (dt, front) = front_axle(&out.join(pass).join("axle_loads.csv"));
        let f = dominant_hz(&front, dt, 0.5, 20.0);
        println!("{pass}: front axle dominant {f:.2} Hz; modes {modes:?}");
        assert!(
            f > 0.5 * bounce && f < 0.5 * hop,
            "{pass}: {f} Hz is not in the body-mode band of {modes:?}"
        );
    }
}

#[test]
fn speed_reducers_rank_as_in_the_seed() {
    let dir = scratch("speed-reducers");
    let out = dir.join("out");
    let o = roadvib(
        BIN,
        &[
            "axle-loads",
            "scenarios/speed-reducers.toml",
            "--out",
            &out.to_string_lossy(),
        ],
    );
    assert!(o.status.success(), "{}", stderr(&o));
    let modes = roadvib(
        BIN,
        &["modes", "scenarios/vehicles/volvo-fl6.toml", "--json"],
    );
    let modes: Value = serde_json::from_str(&stdout(&modes)).expect("modes json");
    let hz: Vec<f64> = modes["undamped_hz"]
        .as_array()
        .unwrap()
        .iter()
        .map(|f| f.as_f64().unwrap())
        .collect();
    // Body modes (bounce, pitch) are the two lowest, axle hops the others.
    let (body_max, hop_min) = (hz[1], hz[2]);
    let mut peaks = Vec::new();
    for pass in ["case1-cushion", "case2-short-hump", "case3-plateau"] {
        let (dt, front) = front_axle(&out.join(pass).join("axle_loads.csv"));
        let peak = front.iter().fold(0.0f64, |a, &b| a.max(b));
        let f = dominant_hz(&front, dt, 0.5, 20.0);
        println!(
            "{pass}: front axle peak {:.1} kN, dominant {f:.2} Hz",
            peak / 1e3
        );
        peaks.push(peak);
        if pass == "case2-short-hump" {
            assert!(f > 0.85 * hop_min, "{pass}: axle hop dominates ({f} Hz)");
        } else {
            assert!(f < 1.25 * body_max, "{pass}: body modes dominate ({f} Hz)");
        }
    }
    assert!(peaks[1] > peaks[0] && peaks[1] > peaks[2], "{peaks:?}");
}
