//! `roadvib dispersion`: the JSON shape, the fundamental Rayleigh mode's
//! limits against the Rayleigh speed computed here from the Rayleigh
//! equation (top layer at high frequency, half-space at low frequency), the
//! PNG, bad input.

use roadvib_tests::{repo_root, roadvib, scratch, stderr, stdout, tiny_scenario};
use serde_json::Value;
use std::collections::HashSet;
use std::path::Path;
use std::process::Command;

const BIN: &str = env!("CARGO_BIN_EXE_roadvib-under-test");

/// Rayleigh speed (m/s) from the Rayleigh equation in its radical form,
/// (2 - xi)^2 = 4 sqrt(1 - xi) sqrt(1 - xi (vs/vp)^2), xi = (c / vs)^2, by
/// bisection on (0, 1) (independent of the roadvib code).
fn rayleigh(vs: f64, vp: f64) -> f64 {
    let e = (vs / vp).powi(2);
    let f = |x: f64| (2.0 - x).powi(2) - 4.0 * (1.0 - x).sqrt() * (1.0 - x * e).sqrt();
    let (mut lo, mut hi) = (1e-3, 1.0 - 1e-14);
    assert!(f(lo) * f(hi) < 0.0, "no bracket");
    let sign_lo = f(lo).signum();
    while hi - lo > 1e-15 {
        let mid = 0.5 * (lo + hi);
        if f(mid).signum() == sign_lo {
            lo = mid;
        } else {
            hi = mid;
        }
    }
    vs * (0.5 * (lo + hi)).sqrt()
}

/// vs, vp of a layer given by E (MPa), Poisson ratio, density.
fn speeds(e_mpa: f64, nu: f64, rho: f64) -> (f64, f64) {
    let e = e_mpa * 1e6;
    let mu = e / (2.0 * (1.0 + nu));
    let lambda = e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu));
    ((mu / rho).sqrt(), ((lambda + 2.0 * mu) / rho).sqrt())
}

fn dispersion_json(scn: &Path, extra: &[&str], png: &Path) -> Value {
    let s = scn.to_string_lossy().into_owned();
    let p = png.to_string_lossy().into_owned();
    let mut args = vec!["dispersion", &s, "--json", "--out", &p];
    args.extend_from_slice(extra);
    let o = roadvib(BIN, &args);
    assert!(o.status.success(), "{}", stderr(&o));
    serde_json::from_str(&stdout(&o)).expect("stdout is one JSON object")
}

/// The fundamental's phase velocity at `f` Hz.
fn at(mode: &Value, f: f64) -> f64 {
    let fs = mode["freq_hz"].as_array().expect("freq_hz");
    let i = fs
        .iter()
        .position(|x| (x.as_f64().unwrap() - f).abs() < 1e-9)
        .unwrap_or_else(|| panic!("no {f} Hz in mode {}", mode["mode"]));
    mode["phase_velocity_m_s"][i].as_f64().unwrap()
}

/// Every mode: numbered 0.. in order, matching arrays, frequencies rising
/// within 1..80 Hz, finite positive speeds; a higher mode exists only where
/// the lower one does and is faster there.
fn check_shape(v: &Value) {
    let modes = v["modes"].as_array().expect("modes array");
    assert!(!modes.is_empty());
    for (m, mode) in modes.iter().enumerate() {
        assert_eq!(mode["mode"].as_u64(), Some(m as u64));
        let f: Vec<f64> = mode["freq_hz"]
            .as_array()
            .expect("freq_hz")
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        let c: Vec<f64> = mode["phase_velocity_m_s"]
            .as_array()
            .expect("phase_velocity_m_s")
            .iter()
            .map(|x| x.as_f64().unwrap())
            .collect();
        assert_eq!(f.len(), c.len(), "mode {m}");
        assert!(!f.is_empty(), "mode {m} is empty");
        assert!(
            f.windows(2).all(|w| w[1] > w[0]),
            "mode {m}: freq not rising"
        );
        assert!(f[0] >= 1.0 - 1e-9 && *f.last().unwrap() <= 80.0 + 1e-9);
        assert!(c.iter().all(|x| x.is_finite() && *x > 0.0), "mode {m}");
        if m > 0 {
            for (fi, ci) in f.iter().zip(&c) {
                let lower = at(&modes[m - 1], *fi);
                assert!(
                    lower < *ci,
                    "mode {m} at {fi} Hz: {ci} <= mode {} {lower}",
                    m - 1
                );
            }
        }
    }
    let fund = &modes[0];
    assert_eq!(fund["freq_hz"][0].as_f64(), Some(1.0));
    assert_eq!(
        fund["freq_hz"].as_array().unwrap().last().unwrap().as_f64(),
        Some(80.0)
    );
}

fn assert_png(path: &Path) {
    let bytes = std::fs::read(path).unwrap_or_else(|e| panic!("{}: {e}", path.display()));
    assert_eq!(&bytes[..8], b"\x89PNG\r\n\x1a\n", "PNG signature");
    let img = image::load_from_memory(&bytes).expect("decodes").to_rgb8();
    let (w, h) = img.dimensions();
    assert!(w >= 600 && h >= 400, "{w}x{h}");
    let bg = *img.get_pixel(0, 0);
    let non_bg = img.pixels().filter(|p| **p != bg).count();
    let frac = non_bg as f64 / (w * h) as f64;
    // Coloured (not grey) pixels: the curves, not just axes and text.
    let coloured = img
        .pixels()
        .filter(|p| {
            let [r, g, b] = p.0;
            r.max(g).max(b) - r.min(g).min(b) > 60
        })
        .count();
    let colours: HashSet<[u8; 3]> = img.pixels().map(|p| p.0).collect();
    assert!(frac > 0.01, "{:.2}% non-background", 100.0 * frac);
    assert!(coloured > 500, "{coloured} coloured pixels");
    assert!(colours.len() > 10, "{} colours", colours.len());
}

#[test]
fn quick_ground_fundamental_limits_json_and_png() {
    let dir = scratch("dispersion-quick");
    let png = dir.join("beside.png");
    let v = dispersion_json(&repo_root().join("scenarios/quick.toml"), &[], &png);
    check_shape(&v);
    assert_eq!(v["ground"], "beside-road");
    let modes = v["modes"].as_array().unwrap();
    assert!(modes.len() >= 2, "higher modes at 80 Hz");
    // Higher modes exist only above their cut-off: mode 1 not at 1 Hz.
    assert!(modes[1]["freq_hz"][0].as_f64().unwrap() > 1.0);

    // The quick.toml subgrade: loam 1 on top, layer 5 the half-space.
    let (vs_top, vp_top) = speeds(57.0, 0.33, 1900.0);
    let (vs_bot, vp_bot) = speeds(1288.0, 0.47, 2000.0);
    let (cr_top, cr_bot) = (rayleigh(vs_top, vp_top), rayleigh(vs_bot, vp_bot));
    let fund = &modes[0];
    let (c1, c20, c40, c80) = (
        at(fund, 1.0),
        at(fund, 20.0),
        at(fund, 40.0),
        at(fund, 80.0),
    );
    eprintln!(
        "quick: c_R top {cr_top:.1}, half-space {cr_bot:.1}; fundamental {c1:.1} (1 Hz), {c20:.1}, {c40:.1}, {c80:.1} (80 Hz)"
    );
    assert!(
        (c1 - cr_bot).abs() / cr_bot < 0.02,
        "1 Hz: {c1} against the half-space's {cr_bot}"
    );
    // The 0.5 m top layer is a third of the 80 Hz wavelength: the
    // fundamental is still on its way down to the top layer's speed.
    assert!(c20 > c40 && c40 > c80 && c80 > cr_top, "{c20} {c40} {c80}");
    assert!(c80 < 1.35 * cr_top, "80 Hz: {c80} against {cr_top}");
    assert!((v["rayleigh_speed_top_layer_m_s"].as_f64().unwrap() - cr_top).abs() < 1e-3 * cr_top);
    assert_png(&png);

    // Under the road: the pavement over the subgrade.
    let png2 = dir.join("under.png");
    let u = dispersion_json(
        &repo_root().join("scenarios/quick.toml"),
        &["--under-road"],
        &png2,
    );
    check_shape(&u);
    assert_eq!(u["ground"], "under-road");
    assert_eq!(u["layers"].as_array().unwrap().len(), 8);
    assert_ne!(u["modes"], v["modes"]);
    assert_png(&png2);
}

/// A 10 m layer on a half-space: the fundamental within 1% of the layer's
/// Rayleigh speed at 80 Hz (wavelength 1.8 m), and rising toward the
/// half-space's as the frequency falls (within 4% at 1 Hz, wavelength 200 m).
#[test]
fn thick_layer_over_half_space_limits() {
    let dir = scratch("dispersion-thick");
    let text = tiny_scenario(
        "[[pass]]\nname = \"p\"\n[[pass.vehicle]]\nfile = \"@vehicles/volvo-fl6.toml\"\nspeed_kmh = 30.0\n",
        1.0,
        "half",
    )
    .replace("thickness_m = 1.5", "thickness_m = 10.0")
    .replace("depth_m = 4.0", "depth_m = 12.0");
    let scn = dir.join("thick.toml");
    std::fs::write(&scn, text).unwrap();
    let v = dispersion_json(&scn, &[], &dir.join("thick.png"));
    check_shape(&v);
    let fund = &v["modes"][0];
    let (cr_top, cr_bot) = (rayleigh(150.0, 300.0), rayleigh(220.0, 450.0));
    let (c1, c2, c5, c80) = (at(fund, 1.0), at(fund, 2.0), at(fund, 5.0), at(fund, 80.0));
    eprintln!(
        "thick: c_R {cr_top:.2} / {cr_bot:.2}; fundamental {c1:.2} {c2:.2} {c5:.2} ... {c80:.2}"
    );
    assert!((c80 - cr_top).abs() / cr_top < 0.01, "{c80} vs {cr_top}");
    assert!(c1 > c2 && c2 > c5, "{c1} {c2} {c5}");
    assert!((c1 - cr_bot).abs() / cr_bot < 0.04, "{c1} vs {cr_bot}");
    assert_png(&dir.join("thick.png"));
}

/// Without --out the PNG goes to the current folder; the table names it.
#[test]
fn default_png_in_the_current_folder() {
    let dir = scratch("dispersion-default");
    let o = Command::new(BIN)
        .args(["dispersion"])
        .arg(repo_root().join("scenarios/quick.toml"))
        .arg("--under-road")
        .current_dir(&dir)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", stderr(&o));
    assert!(stdout(&o).contains("dispersion-under-road.png"));
    assert_png(&dir.join("dispersion-under-road.png"));
}

#[test]
fn bad_input_exits_2_naming_the_file() {
    let dir = scratch("dispersion-bad");
    let base = tiny_scenario(
        "[[pass]]\nname = \"p\"\n[[pass.vehicle]]\nfile = \"@vehicles/volvo-fl6.toml\"\nspeed_kmh = 30.0\n",
        1.0,
        "half",
    );
    // No [soil] (and so no receivers).
    let i = base.find("[soil]").unwrap();
    let cases = [
        ("no-soil.toml", base[..i].to_string(), vec![], "[soil]"),
        (
            "no-pavement.toml",
            base.clone(),
            vec!["--under-road"],
            "soil.pavement",
        ),
        (
            "bad-layer.toml",
            base.replace("vs_m_s = 150.0", "vs_m_s = -150.0"),
            vec![],
            "vs_m_s",
        ),
        (
            "bad-engine.toml",
            base.replace("[soil]\n", "[soil]\nengine = \"fem\"\n"),
            vec![],
            "engine",
        ),
    ];
    for (name, text, extra, fragment) in cases {
        let scn = dir.join(name);
        std::fs::write(&scn, text).unwrap();
        let png = dir.join(format!("{name}.png"));
        let s = scn.to_string_lossy().into_owned();
        let p = png.to_string_lossy().into_owned();
        let mut args = vec!["dispersion", &s, "--json", "--out", &p];
        args.extend(extra);
        let o = roadvib(BIN, &args);
        let err = stderr(&o);
        assert_eq!(o.status.code(), Some(2), "{name}: {err}");
        assert!(err.contains(name), "{name}: {err}");
        assert!(err.contains(fragment), "{name}: lacks {fragment:?}: {err}");
        assert!(!err.contains("panicked"), "{name}: {err}");
        assert!(stdout(&o).is_empty(), "{name}: stdout {}", stdout(&o));
        assert!(!png.exists(), "{name}: a PNG was written");
    }
    let o = roadvib(BIN, &["dispersion", "no/such/file.toml"]);
    assert_eq!(o.status.code(), Some(2));
    assert!(stderr(&o).contains("no/such/file.toml"));
}

/// `--json` answers on stdout and writes no file unless `--out` says where.
#[test]
fn json_without_out_writes_no_file() {
    let dir = scratch("dispersion-json-no-file");
    let o = Command::new(BIN)
        .args(["dispersion", "--json"])
        .arg(repo_root().join("scenarios/quick.toml"))
        .current_dir(&dir)
        .output()
        .expect("spawn");
    assert!(o.status.success(), "{}", stderr(&o));
    let v: serde_json::Value = serde_json::from_str(&stdout(&o)).expect("json on stdout");
    check_shape(&v);
    assert!(v["png"].is_null(), "{}", v["png"]);
    let left: Vec<_> = std::fs::read_dir(&dir)
        .expect("read_dir")
        .map(|e| e.expect("entry").file_name())
        .collect();
    assert!(
        left.is_empty(),
        "files written into the current folder: {left:?}"
    );
}
