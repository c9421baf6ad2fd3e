//! Coarse-grained constant-Q memory variables (Day & Bradley 2001) against
//! closed forms and against the full model.

use super::input::EXAMPLE;
use super::{
    PAR, assert_energy_falls, base, constant_q, periodic_column, ricker, run_load, set_box,
    surface_line, wheel,
};
use crate::coarse::{self, CUBE, MECHANISMS, mechanism_of};
use crate::spec::{DampingSpec, SoilSpec};
use crate::{BuildError, Parallelism, ReceiverSpec, Simulation, plan};

/// Every mechanism sits in two cells of the cube, and every plane of cells
/// normal to an axis holds all four.
#[test]
fn coarse_mechanisms_fill_the_cube_with_balanced_faces() {
    let cell = |c: usize| mechanism_of(c & 1, (c >> 1) & 1, c >> 2);
    let mut count = [0; MECHANISMS];
    (0..CUBE).for_each(|c| count[cell(c)] += 1);
    assert_eq!(count, [CUBE / MECHANISMS; MECHANISMS]);
    for axis in 0..3 {
        for side in 0..2 {
            let mut seen = [false; MECHANISMS];
            (0..CUBE)
                .filter(|c| (c >> axis) & 1 == side)
                .for_each(|c| seen[cell(c)] = true);
            assert!(seen.iter().all(|&s| s), "axis {axis} side {side}");
        }
    }
}

/// The fit, through the kernel's own constants: per row parity and node,
/// the trapezoidal (a, b) are inverted to (w, weight), and the 2x2x2 cube's
/// harmonic-average modulus (Graves & Day's effective medium, the fit's
/// design) gives 1/Q within the full model's 5% of 2 ratio over the band.
/// The arithmetic average (Day & Bradley's design) is printed beside it.
#[test]
fn coarse_cube_average_is_constant_q_over_the_band() {
    // the last: the band of `roadvib validate --coarse`'s smoke grid
    for (ratio, f1, f2) in [
        (0.03, 2.0, 40.0),
        (0.01, 2.0, 40.0),
        (0.03, 5.0, 40.0),
        (0.03, 2.0, 10.0),
    ] {
        let mut s = base(0.25, 400.0, 200.0, 2000.0, 40.0);
        set_box(&mut s, 1.0, 1.0, 1.0);
        s.allow_under_resolved = true;
        s.damping = constant_q(ratio, f1, f2, Some("coarse-grained"));
        let sim = Simulation::build(&s, &[], 1e-3, Parallelism::Sequential)
            .unwrap_or_else(|e| panic!("{e}"));
        let p = sim.plan();
        assert!(p.q_coarse_grained);
        assert_eq!(p.q_relaxation_hz.len(), MECHANISMS);
        let dt = sim.dt_s();
        let rows = sim.damp.cg.as_ref().expect("coarse-grained constants");
        let mut cells = [(0.0, 0.0); MECHANISMS];
        let mut filled = [false; MECHANISMS];
        for (par, (a, b)) in rows.iter().enumerate() {
            for i in 0..2 {
                let (a, b) = (a[i] as f64, b[i] as f64);
                let wd = 2.0 * (1.0 - a) / (1.0 + a);
                let w = wd / dt;
                let y = -b * (1.0 + 0.5 * wd) / w;
                let l = mechanism_of(i, par & 1, par >> 1);
                // the two cells of a mechanism carry the same constants
                if filled[l] {
                    assert!(
                        (cells[l].0 / w - 1.0).abs() < 1e-5 && (cells[l].1 / y - 1.0).abs() < 1e-5
                    );
                }
                cells[l] = (w, y);
                filled[l] = true;
                assert!(y > 0.0 && y < 1.0, "cell weight {y}");
            }
        }
        assert!(filled.iter().all(|&f| f));
        let tau = 2.0 * std::f64::consts::PI;
        let qi = 2.0 * ratio;
        let (mut ea, mut eh) = (0.0f64, 0.0f64);
        for k in 0..=200 {
            let w = tau * f1 * (f2 / f1).powf(k as f64 / 200.0);
            let (mut re, mut im, mut hre, mut him) = (0.0, 0.0, 0.0, 0.0);
            for &(wl, yl) in &cells {
                // one SLS: M / M_U = 1 - y wl / (wl + i w)
                let d = wl * wl + w * w;
                let (r, i) = (1.0 - yl * wl * wl / d, yl * wl * w / d);
                let n = MECHANISMS as f64;
                re += r / n;
                im += i / n;
                let m2 = r * r + i * i;
                hre += r / m2 / n;
                him -= i / m2 / n;
            }
            ea = ea.max((im / re / qi - 1.0).abs());
            eh = eh.max((-him / hre / qi - 1.0).abs());
        }
        println!(
            "coarse fit ratio {ratio} ({f1}-{f2} Hz): mechanisms {:?} Hz, cell weights {:?}; \
             cube 1/Q error: arithmetic {:.2}% (plan {:.2}%), harmonic {:.1}% (plan {:.1}%)",
            p.q_relaxation_hz
                .iter()
                .map(|f| (f * 100.0).round() / 100.0)
                .collect::<Vec<_>>(),
            p.q_weights
                .iter()
                .map(|y| (MECHANISMS as f64 * 1000.0 * y).round() / 1000.0)
                .collect::<Vec<_>>(),
            100.0 * ea,
            100.0 * p.q_fit_max_error,
            100.0 * eh,
            100.0 * p.q_cube_harmonic_error
        );
        assert!(eh < 0.05, "harmonic cube average off by {eh}");
        assert!((eh - p.q_cube_harmonic_error).abs() < 1e-3);
        assert!((ea - p.q_fit_max_error).abs() < 1e-3);
    }
}

/// Keys: the memory value, and a Q too low for one mechanism per cell.
#[test]
fn coarse_bad_input_names_the_key() {
    let with = |extra: &str| EXAMPLE.replace("[damping]\n", &format!("[damping]\n{extra}\n"));
    let parse = |t: &str| -> SoilSpec { toml::from_str(t).unwrap() };
    let key = |s: &SoilSpec| match plan(s, &[], 0.0005) {
        Err(BuildError::Spec(e)) => {
            println!("  rejected: {e}");
            e.key
        }
        Err(e) => panic!("{e}"),
        Ok(_) => "ok".into(),
    };
    let bogus = parse(&with("memory = \"coarse\"")).damping;
    let e = bogus.q_memory().unwrap_err();
    assert!(e.expected.contains("\"full\" or \"coarse-grained\""));
    let q = |t: &str| parse(&with(t).replace("\"rayleigh\"", "\"constant-q\""));
    assert_eq!(key(&q("memory = \"coarse\"")), "soil.damping.memory");
    // memory is a constant-Q key
    assert_eq!(
        key(&parse(&with("memory = \"coarse-grained\""))),
        "soil.damping.memory"
    );
    assert_eq!(
        key(&q("memory = \"coarse-grained\"\nmechanisms = 3")),
        "soil.damping.mechanisms"
    );
    assert_eq!(key(&q("memory = \"coarse-grained\"")), "ok");
    assert_eq!(key(&q("memory = \"full\"")), "ok");
    let low = q("memory = \"coarse-grained\"").damping;
    let mut s = parse(EXAMPLE);
    s.damping = DampingSpec {
        ratio: Some(0.2),
        ..low
    };
    assert_eq!(key(&s), "soil.damping.ratio");
    // the memory chosen by its key: the message does not call it the default
    match plan(&s, &[], 0.0005) {
        Err(BuildError::Spec(e)) => {
            let text = e.to_string();
            assert!(!text.contains("default"), "{text}");
            assert!(text.contains("memory = \"full\""), "{text}");
        }
        other => panic!("{other:?}"),
    }
    // the same without a memory key: coarse grained is the default, and the
    // message says so and names the way out
    s.damping.memory = None;
    assert_eq!(key(&s), "soil.damping.ratio");
    match plan(&s, &[], 0.0005) {
        Err(BuildError::Spec(e)) => {
            let text = e.to_string();
            assert!(
                text.contains("constant Q's default") && text.contains("memory = \"full\""),
                "{text}"
            );
        }
        other => panic!("{other:?}"),
    }
    // Q = 2.5 is fine with every mechanism in every cell
    s.damping.memory = Some("full".into());
    assert_eq!(key(&s), "ok");
}

/// Memory: 6 fields instead of 6 L, stated by the plan; the time step and
/// band-centre modulus come from the same kind of fit.
#[test]
fn coarse_plan_memory_is_six_fields() {
    let q = |mem: &str| {
        let t = EXAMPLE
            .replace("\"rayleigh\"", "\"constant-q\"")
            .replace("[damping]\n", &format!("[damping]\nmemory = \"{mem}\"\n"));
        plan(&toml::from_str(&t).unwrap(), &[], 0.0005).unwrap()
    };
    let (full, cg) = (q("full"), q("coarse-grained"));
    // the damping's fields hold the grid's own nodes, without the halo
    let per_field = cg.cells * 4;
    assert_eq!(full.memory_bytes - cg.memory_bytes, 12 * per_field);
    println!(
        "plan: full {:.1} B per cell, coarse-grained {:.1} B per cell; dt factor {:.4} / {:.4}; \
         fit error {:.2}% / {:.2}%",
        full.memory_bytes as f64 / full.cells as f64,
        cg.memory_bytes as f64 / cg.cells as f64,
        full.damping_dt_factor,
        cg.damping_dt_factor,
        100.0 * full.q_fit_max_error,
        100.0 * cg.q_fit_max_error
    );
    assert!(cg.damping_dt_factor > 0.9 && cg.damping_dt_factor < 1.0);
    // the validation scenario's own ground, as `roadvib check` plans it
    let path = concat!(
        env!("CARGO_MANIFEST_DIR"),
        "/../scenarios/lombaert2003-plateau.toml"
    );
    let scen: toml::Value = toml::from_str(&std::fs::read_to_string(path).unwrap()).unwrap();
    let window = scen["simulation"]["window_s"].as_float().unwrap();
    let ground = |mem: &str| {
        let mut s: SoilSpec = scen["soil"].clone().try_into().unwrap();
        s.damping.memory = Some(mem.into());
        plan(&s, &[], window).unwrap()
    };
    let (full, cg) = (ground("full"), ground("coarse-grained"));
    println!(
        "lombaert2003-plateau ({} cells): full {:.1} B per cell ({:.0} MB), coarse-grained {:.1} B per cell ({:.0} MB); \
         substeps per window {} / {}; cube harmonic 1/Q error {:.1}%",
        cg.cells,
        full.memory_bytes as f64 / full.cells as f64,
        full.memory_bytes as f64 / 1e6,
        cg.memory_bytes as f64 / cg.cells as f64,
        cg.memory_bytes as f64 / 1e6,
        full.substeps_per_window,
        cg.substeps_per_window,
        100.0 * cg.q_cube_harmonic_error
    );
    assert!(cg.memory_bytes < full.memory_bytes);
}

/// A laterally uniform column (periodic 4 x 4 cells: two cubes each way).
fn column(memory: Option<&str>, ratio: f64) -> SoilSpec {
    let mut s = periodic_column(base(0.25, 400.0, 200.0, 2000.0, 40.0), 2.0, 60.0);
    s.damping = constant_q(ratio, 2.0, 40.0, memory);
    s
}

/// Plane P pulse down the column, recorded at two depths: the spectral
/// ratio gives Q(f) = -pi f dx / (c ln|U2 / U1|), and the phase of the
/// cross spectrum the phase speed c(f) = w dx / dphi.
fn plane_wave(memory: Option<&str>, ratio: f64, freqs: &[f64]) -> (Vec<f64>, Vec<f64>) {
    let s = column(memory, ratio);
    let (d1, d2) = (6.0, 26.0);
    let rec: Vec<ReceiverSpec> = [d1, d2]
        .iter()
        .map(|&d| ReceiverSpec {
            name: format!("d{d}"),
            x_m: 0.0,
            y_m: 0.0,
            depth_m: d,
        })
        .collect();
    let mut sim = Simulation::build(&s, &rec, 1e-3, Parallelism::Sequential).unwrap();
    let load = super::plane::uniform_load(s.h_m);
    let (f0, t0) = (20.0, 0.06);
    run_load(&mut sim, load, |t| 1e4 * ricker(t, f0, t0, 0), 0.22);
    let tr = sim.traces();
    let vp = 400.0;
    // the whole of each arrival (the Ricker is below 1e-4 of its peak
    // 0.05 s from its centre; the causal tail of the dispersion follows it),
    // so the transform of each window is that of the whole pulse
    let spec = |i: usize, d: f64, f: f64| {
        let tc = t0 + d / vp;
        let (mut re, mut im) = (0.0, 0.0);
        for (t, v) in tr[i].time_s.iter().zip(&tr[i].vz) {
            if *t < tc - 0.06 || *t > tc + 0.09 {
                continue;
            }
            let ph = 2.0 * std::f64::consts::PI * f * t;
            re += v * ph.cos();
            im -= v * ph.sin();
        }
        (re, im)
    };
    let dx = d2 - d1;
    let mut qs = vec![];
    let mut cs = vec![];
    for &f in freqs {
        let (a, b) = (spec(0, d1, f), spec(1, d2, f));
        let ratio_abs = ((b.0 * b.0 + b.1 * b.1) / (a.0 * a.0 + a.1 * a.1)).sqrt();
        // cross spectrum phase, after removing the elastic delay dx / vp
        let w = 2.0 * std::f64::consts::PI * f;
        let (cr, ci) = (a.0 * b.0 + a.1 * b.1, a.1 * b.0 - a.0 * b.1);
        let shift = w * dx / vp;
        let (cr, ci) = (
            cr * shift.cos() + ci * shift.sin(),
            ci * shift.cos() - cr * shift.sin(),
        );
        let dphi = shift + ci.atan2(cr);
        let c = w * dx / dphi;
        qs.push(-std::f64::consts::PI * f * dx / (c * ratio_abs.ln()));
        cs.push(c);
    }
    (qs, cs)
}

/// The closed-form phase speed of a fit's body at w (rad/s), with the
/// speed at the band centre vp: 1/c = Re sqrt(rho / M(w)), so
/// c = vp sqrt(M_U / M) / Re(m^-1/2), m = M(w) / M_U.
fn model_speed(q: &crate::model::QFit, vp: f64, w: f64) -> f64 {
    let (re, im) = q.relative_modulus(w);
    let r = (re * re + im * im).sqrt();
    let re_inv_sqrt = r.powf(-0.5) * (0.5 * im.atan2(re)).cos();
    vp * q.modulus_factor.sqrt() / re_inv_sqrt
}

/// The phase speed of the cube's harmonic-average modulus (Graves & Day),
/// as [`model_speed`].
fn cube_harmonic_speed(q: &crate::model::QFit, vp: f64, w: f64) -> f64 {
    let (mut hr, mut hi) = (0.0, 0.0);
    let cells = coarse::cell_mechanisms(q);
    let n = cells.len() as f64;
    for (wl, yl) in cells {
        let d = wl * wl + w * w;
        let (re, im) = (1.0 - yl * wl * wl / d, yl * wl * w / d);
        let m2 = re * re + im * im;
        hr += re / m2 / n;
        hi -= im / m2 / n;
    }
    // m = 1 / (hr + i hi)
    let m2 = hr * hr + hi * hi;
    let (re, im) = (hr / m2, -hi / m2);
    let r = (re * re + im * im).sqrt();
    let re_inv_sqrt = r.powf(-0.5) * (0.5 * im.atan2(re)).cos();
    vp * q.modulus_factor.sqrt() / re_inv_sqrt
}

/// Attenuation and dispersion of a plane P wave over 20 m (1.5 to 4
/// wavelengths at 10-30 Hz): full (3 mechanisms) and coarse-grained against
/// the closed-form exp(-pi f x / (Q c)) and the fits' phase speeds.
#[test]
fn coarse_plane_wave_attenuation_and_dispersion() {
    let freqs = [10.0, 15.0, 20.0, 25.0, 30.0];
    let mut failed = vec![];
    let mut check = |ok: bool, what: String| {
        if !ok {
            failed.push(what);
        }
    };
    for ratio in [0.03, 0.01] {
        let q_target = 0.5 / ratio;
        let full_fit = crate::model::constant_q_fit(ratio, 2.0, 40.0, 3);
        let cg_fit = coarse::fit(ratio, 2.0, 40.0, false).unwrap();
        let (qf, cf) = plane_wave(Some("full"), ratio, &freqs);
        let (qc, cc) = plane_wave(Some("coarse-grained"), ratio, &freqs);
        let (qe, ce) = plane_wave(Some("full"), 1e-7, &freqs);
        for (n, f) in freqs.iter().enumerate() {
            let w = 2.0 * std::f64::consts::PI * f;
            println!(
                "plane P {f:>4} Hz, Q target {q_target:.1}: Q full {:.2} ({:+.1}%), coarse {:.2} ({:+.1}%); \
                 c full {:.2} (fit {:.2}), coarse {:.2}, elastic run {:.2} m/s (Q {:.0})",
                qf[n],
                100.0 * (qf[n] / q_target - 1.0),
                qc[n],
                100.0 * (qc[n] / q_target - 1.0),
                cf[n],
                model_speed(&full_fit, 400.0, w),
                cc[n],
                ce[n],
                qe[n]
            );
            // the full model: the existing decay test's 10% on Q; the
            // elastic run bounds the grid's own dispersion
            check((qf[n] / q_target - 1.0).abs() < 0.10, format!("Q full {f}"));
            check((ce[n] / 400.0 - 1.0).abs() < 1e-3, format!("c elastic {f}"));
            let cf_fit = model_speed(&full_fit, 400.0, w);
            check((cf[n] / cf_fit - 1.0).abs() < 2e-3, format!("c full {f}"));
            // the coarse-grained medium follows its cube's harmonic
            // average (Graves & Day), the fit's design
            let cells = coarse::cell_mechanisms(&cg_fit);
            let (qa, qh) = coarse::cube_inverse_q(&cells, w);
            let ch = cube_harmonic_speed(&cg_fit, 400.0, w);
            println!(
                "  coarse: Q of the cube's arithmetic average {:.2}, harmonic {:.2}; c of the harmonic average {ch:.2}",
                1.0 / qa,
                1.0 / qh
            );
            // Q within 5% of the closed form (half the full model's bar)
            check(
                (qc[n] / q_target - 1.0).abs() < 0.05,
                format!("Q coarse {f}"),
            );
            // the phase speed within 0.2% of the harmonic average's and of
            // the full model's closed form (the grid's own dispersion, the
            // elastic run's, is below 0.01% here)
            check((cc[n] / ch - 1.0).abs() < 2e-3, format!("c coarse {f}"));
            check(
                (cc[n] / cf_fit - 1.0).abs() < 2e-3,
                format!("c coarse vs full {f}"),
            );
        }
    }
    assert!(failed.is_empty(), "{failed:?}");
}

/// Energy (unrelaxed moduli, free-energy terms of each cell's own
/// mechanism) in a closed box after the source stops: it never grows with
/// coarse-grained constant Q, and with a vanishing ratio it is conserved as
/// in the undamped case (the same 0.5% spread).
#[test]
fn coarse_energy_never_grows_and_is_conserved_as_ratio_vanishes() {
    use crate::spec::{Bottom, Lateral};
    let run = |ratio: f64, n: usize| {
        super::boundaries::energy_run_damped(
            Lateral::Rigid,
            Bottom::Rigid,
            true,
            n,
            constant_q(ratio, 2.0, 20.0, Some("coarse-grained")),
        )
    };
    let e = run(0.05, 1500);
    assert_energy_falls("coarse energy (ratio 0.05, 2-20 Hz)", &e, 0.5);
    let e = run(1e-7, 3001);
    let (mn, mx) = e
        .iter()
        .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
    println!(
        "coarse energy (ratio 1e-7): max-min spread {:.2e} of the initial over {} steps",
        (mx - mn) / e[0],
        e.len()
    );
    assert!((mx - mn) / e[0] < 0.005);
}

/// Full (3 mechanisms) against coarse-grained surface traces of a point
/// load on a homogeneous half-space, at 1/2 and 1 shear wavelength along x
/// and along y (the mechanisms alternate in other pairs along each axis):
/// (r, relative RMS difference of vz, bound). The two media differ by their
/// 1/Q (measured on the plane wave at Q 50: ~2% apart), so the Rayleigh
/// pulse's amplitude differs by about exp(pi (r / lambda) d(1/Q)) - 1: the
/// bound is pi (r / lambda) (2 ratio) 0.25 + 1% for the grid-scale
/// heterogeneity.
fn surface_traces(ratio: f64) -> Vec<(f64, f64, f64)> {
    let mut s = base(0.25, 200.0, 100.0, 1900.0, 40.0);
    set_box(&mut s, 7.0, 7.0, 6.0);
    s.pml_cells = 10;
    let f0 = 20.0;
    let lambda = 100.0 / f0;
    let rs = [0.5 * lambda, lambda];
    let mut rec = surface_line("r", &rs);
    rec.extend(super::receivers_at("ry", &rs.map(|r| (0.0, r, 0.0))));
    let run = |memory: Option<&str>| {
        let mut s = s.clone();
        s.damping = constant_q(ratio, 2.0, 40.0, memory);
        let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
        run_load(
            &mut sim,
            wheel(0.0, 0.0, 0.0),
            |t| 1e4 * ricker(t, f0, 0.06, 0),
            0.2,
        );
        sim.traces().to_vec()
    };
    let (a, b) = (run(Some("full")), run(Some("coarse-grained")));
    rs.iter()
        .chain(&rs)
        .enumerate()
        .map(|(n, &r)| {
            let (x, y) = (&a[n].vz, &b[n].vz);
            let num: f64 = x.iter().zip(y).map(|(p, q)| (p - q) * (p - q)).sum();
            let den: f64 = x.iter().map(|p| p * p).sum();
            let rel = (num / den).sqrt();
            let bound = std::f64::consts::PI * (r / lambda) * 2.0 * ratio * 0.25 + 0.01;
            println!(
                "full vs coarse, Q {:.1}, r = {r:.2} m along {} ({:.1} lambda_s): relative RMS difference {:.2}% (bound {:.2}%)",
                0.5 / ratio,
                if n < rs.len() { "x" } else { "y" },
                r / lambda,
                100.0 * rel,
                100.0 * bound
            );
            (r, rel, bound)
        })
        .collect()
}

#[test]
fn coarse_and_full_surface_traces_agree_at_q50() {
    for (r, rel, bound) in surface_traces(0.01) {
        assert!(rel < bound, "r = {r}: {rel} >= {bound}");
    }
}

/// The same at the validation ground's Q 16.7, where Day & Bradley's
/// arithmetic weights made the coarse-grained medium ~1% slower than the
/// full one and the Rayleigh pulse's phase felt it (6.7% and 12.6%).
#[test]
fn coarse_and_full_surface_traces_agree_at_q17() {
    for (r, rel, bound) in surface_traces(0.03) {
        assert!(rel < bound, "r = {r}: {rel} >= {bound}");
    }
}
