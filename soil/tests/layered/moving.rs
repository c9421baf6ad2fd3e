//! Moving loads on the thin-layer ground: quasi-static limit (Boussinesq),
//! superposition, a 30 km/h pass on the subgrade (finite, causal), timing.

use crate::{mat, subgrade_layers};
use num_complex::Complex64;
use soil::ReceiverSpec;
use soil::layered::{
    LayeredGround, MovingLoadOptions, ThinLayerOptions, WheelHistories, WheelHistory,
    receiver_velocities, receiver_velocities_cases,
};
use std::f64::consts::PI;

fn rec(name: &str, x: f64, y: f64) -> ReceiverSpec {
    ReceiverSpec {
        name: name.into(),
        x_m: x,
        y_m: y,
        depth_m: 0.0,
    }
}

/// Force envelope: zero for t < t_on, sin^2 ramp over `ramp`, flat, ramp off
/// before `t_end`.
fn envelope(t: f64, t_on: f64, ramp: f64, t_end: f64) -> f64 {
    if t < t_on || t > t_end {
        0.0
    } else if t < t_on + ramp {
        (0.5 * PI * (t - t_on) / ramp).sin().powi(2)
    } else if t > t_end - ramp {
        (0.5 * PI * (t_end - t) / ramp).sin().powi(2)
    } else {
        1.0
    }
}

#[allow(clippy::too_many_arguments)]
fn line_wheel(
    x: f64,
    y0: f64,
    v: f64,
    p: f64,
    dt: f64,
    n: usize,
    t_on: f64,
    ramp: f64,
) -> WheelHistory {
    let t_end = (n - 1) as f64 * dt;
    WheelHistory {
        x_m: vec![x; n],
        y_m: (0..n).map(|i| y0 + v * i as f64 * dt).collect(),
        force_n: (0..n)
            .map(|i| p * envelope(i as f64 * dt, t_on, ramp, t_end))
            .collect(),
    }
}

/// The engine's damping law (documented in `soil::layered`): moduli times
/// `(1 + 2 i xi) (f / f_ref)^(2 gamma)`, `tan(pi gamma) = 2 xi`, for f > 0.
fn modulus_factor(xi: f64, f: f64, f_ref: f64) -> Complex64 {
    let two_gamma = 2.0 * (2.0 * xi).atan() / PI;
    Complex64::new(1.0, 2.0 * xi) * (f / f_ref).powf(two_gamma)
}

#[test]
fn slow_load_gives_the_boussinesq_quasi_static_response() {
    let (vs, rho, nu, xi) = (200.0, 2000.0, 0.25, 0.02);
    let mu = rho * vs * vs;
    let opts = ThinLayerOptions::default();
    let f_ref = opts.damping_reference_hz.unwrap();
    let g = LayeredGround::new(&[mat(vs, nu, rho)], &[], &[xi], opts).unwrap();
    let (dt, n, v, p, f_max) = (0.005, 2001usize, 5.0, 1.0e4, 10.0);
    let w = line_wheel(0.0, -25.0, v, p, dt, n, 0.0, 2.0);
    let wheels = WheelHistories {
        wheels: vec![w.clone()],
    };
    let t = std::time::Instant::now();
    let tr = receiver_velocities(&g, &wheels, &[rec("r5", 5.0, 0.0)], dt, f_max).unwrap();
    println!("quasi-static run: {:?}", t.elapsed());
    // Reference: vz = d/dt [ -F(t) (1 - nu) / (2 pi mu r(t)) ] (z up), the
    // elastic Boussinesq solution, made viscoelastic by the correspondence
    // principle: lambda and mu carry the same complex factor D(omega), nu
    // is unchanged, so the quasi-static spectrum is the elastic one over
    // D(omega) (D is about 1 + 2 i xi: comparing with the elastic solution
    // alone would leave a 2 xi = 4% Hilbert-transform difference). Both are
    // band-limited the same way: the engine's cosine taper over the top 20%
    // below f_max (immaterial here, the response lies below 3 Hz).
    let c = (1.0 - nu) / (2.0 * PI * mu);
    let uz = |i: usize| {
        if i >= n {
            0.0
        } else {
            -w.force_n[i] * c / (5.0f64).hypot(w.y_m[i])
        }
    };
    let nfft = 8 * 4096; // long padding: the periodic extension plays no part
    let mut spec: Vec<Complex64> = (0..nfft)
        .map(|i| {
            let prev = if i == 0 { 0.0 } else { uz(i - 1) };
            Complex64::new((uz(i + 1) - prev) / (2.0 * dt), 0.0)
        })
        .collect();
    let mut planner = rustfft::FftPlanner::<f64>::new();
    planner.plan_fft_forward(nfft).process(&mut spec);
    let df = 1.0 / (nfft as f64 * dt);
    spec[0] = Complex64::default();
    for m in 1..=nfft / 2 {
        let f = m as f64 * df;
        let taper = if f <= 0.8 * f_max {
            1.0
        } else if f < f_max {
            0.5 * (1.0 + (PI * (f - 0.8 * f_max) / (0.2 * f_max)).cos())
        } else {
            0.0
        };
        let d = modulus_factor(xi, f, f_ref);
        spec[m] *= taper / d;
        if nfft - m != m {
            spec[nfft - m] *= taper / d.conj();
        }
    }
    planner.plan_fft_inverse(nfft).process(&mut spec);
    let reference: Vec<f64> = spec.iter().map(|z| z.re / nfft as f64).collect();
    let (mut num, mut den, mut num_el) = (0.0, 0.0, 0.0);
    let window = (3.0 / dt) as usize..(7.0 / dt) as usize;
    for (i, (v, r)) in tr[0].vz[window.clone()]
        .iter()
        .zip(&reference[window.clone()])
        .enumerate()
    {
        let i = i + window.start;
        let elastic = (uz(i + 1) - uz(i - 1)) / (2.0 * dt);
        num += (v - r).powi(2);
        num_el += (v - elastic).powi(2);
        den += r * r;
    }
    let rel = (num / den).sqrt();
    let peak = tr[0].vz.iter().fold(0.0f64, |a, b| a.max(b.abs()));
    println!(
        "quasi-static vz vs viscoelastic Boussinesq derivative: relative RMS {:.2}% (against the elastic one {:.2}%; peak {peak:.3e} m/s)",
        100.0 * rel,
        100.0 * (num_el / den).sqrt()
    );
    assert!(rel < 0.05, "{rel}");
}

fn subgrade() -> LayeredGround {
    LayeredGround::from_layer_specs(&subgrade_layers(), &[0.03], ThinLayerOptions::default())
        .unwrap()
}

#[test]
fn pass_at_30_km_h_is_finite_causal_and_linear() {
    let g = subgrade();
    let (dt, v) = (0.002, 30.0 / 3.6);
    let n = 1500usize; // 3 s: from y = -12.5 m to 12.5 m
    let t_on = 0.5;
    let a = line_wheel(1.0, -12.5, v, 29.2e3, dt, n, t_on, 0.2);
    let b = line_wheel(-1.0, -12.5 - 5.21, v, 40.0e3, dt, n, t_on, 0.2);
    let receivers: Vec<ReceiverSpec> = [4.0, 8.0, 12.0, 16.0, 20.0, 24.0]
        .iter()
        .map(|&x| rec(&format!("X{x}"), x, 0.0))
        .collect();
    let t = std::time::Instant::now();
    let both = receiver_velocities(
        &g,
        &WheelHistories {
            wheels: vec![a.clone(), b.clone()],
        },
        &receivers,
        dt,
        40.0,
    )
    .unwrap();
    println!(
        "two wheels, 6 receivers, 3 s at 30 km/h, f_max 40 Hz on the subgrade: {:?}",
        t.elapsed()
    );
    let ta = receiver_velocities(
        &g,
        &WheelHistories { wheels: vec![a] },
        &receivers,
        dt,
        40.0,
    )
    .unwrap();
    let tb = receiver_velocities(
        &g,
        &WheelHistories { wheels: vec![b] },
        &receivers,
        dt,
        40.0,
    )
    .unwrap();
    for (i, tr) in both.iter().enumerate() {
        let peak = tr.vz.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        // Causality: nothing may arrive before the load is switched on at
        // t_on, up to the band limit. The engine's output is band-limited
        // (cosine taper over [0.8, 1] f_max), and a band-limited signal
        // rings for about 1 / (taper band) = 1 / (0.2 f_max) = 0.125 s on
        // either side of a sudden change: the reference (zero before t_on)
        // band-limited the same way is zero only up to t_on - 0.125 s, so
        // that is where the window ends. Acausal damping (hysteretic, 2 xi
        // / pi of the response over the time to the change) fails this at
        // X4 with 1.6% of the peak.
        let early = tr.vz[..((t_on - 1.0 / (0.2 * 40.0)) / dt) as usize]
            .iter()
            .fold(0.0f64, |m, x| m.max(x.abs()));
        let sup = tr
            .vz
            .iter()
            .zip(ta[i].vz.iter().zip(&tb[i].vz))
            .fold(0.0f64, |m, (x, (y, z))| m.max((x - y - z).abs()));
        println!(
            "{}: peak vz {:.3} mm/s, peak vx {:.3} mm/s, before the load {:.2e} of peak, superposition error {:.1e}",
            tr.name,
            1e3 * peak,
            1e3 * tr.vx.iter().fold(0.0f64, |m, x| m.max(x.abs())),
            early / peak,
            sup / peak
        );
        assert!(
            tr.vz
                .iter()
                .chain(&tr.vx)
                .chain(&tr.vy)
                .all(|x| x.is_finite())
        );
        assert!(peak > 0.0);
        assert!(early < 1e-2 * peak, "not causal: {early} vs {peak}");
        assert!(sup < 1e-9 * peak);
    }
}

/// The speed sweep of the validation case (physics.md sections 5 and 6): a
/// two-axle truck (static axle loads 29.2 kN front, 68.9 kN rear, track
/// 2.0 m, wheelbase 5.21 m) with a synthetic dynamic load (body mode 2 Hz,
/// 10%; axle hop 11 Hz, 5%) on the subgrade at 15, 30, 45 and 60 km/h,
/// front axle from y = -25 m to 25 m, receivers 4 to 24 m from the road
/// centre line, f_max 40 Hz. The issue requires under a minute on 2 cores;
/// this prints the time (no timing assertion).
#[test]
#[ignore = "timing: run with --ignored --nocapture"]
fn speed_sweep_of_the_validation_case_timing() {
    let g = subgrade();
    let dt = 0.002;
    let (wheelbase, half_track) = (5.21f64, 1.0);
    let cases: Vec<WheelHistories> = [15.0, 30.0, 45.0, 60.0]
        .iter()
        .map(|&kmh| {
            let v = kmh / 3.6;
            let n = ((50.0f64 + wheelbase) / v / dt).ceil() as usize + 1;
            let t_end = (n - 1) as f64 * dt;
            let mut wheels = Vec::new();
            for (axle, y0) in [(29.2e3, -25.0), (68.9e3, -25.0 - wheelbase)] {
                for x in [-half_track, half_track] {
                    wheels.push(WheelHistory {
                        x_m: vec![x; n],
                        y_m: (0..n).map(|i| y0 + v * i as f64 * dt).collect(),
                        force_n: (0..n)
                            .map(|i| {
                                let t = i as f64 * dt;
                                let dynamic = 1.0
                                    + 0.1 * (2.0 * PI * 2.0 * t).sin()
                                    + 0.05 * (2.0 * PI * 11.0 * t).sin();
                                0.5 * axle * dynamic * envelope(t, 0.0, 0.3, t_end)
                            })
                            .collect(),
                    });
                }
            }
            WheelHistories { wheels }
        })
        .collect();
    let receivers: Vec<ReceiverSpec> = [4.0, 8.0, 12.0, 16.0, 20.0, 24.0]
        .iter()
        .map(|&x| rec(&format!("X{x}"), x, 0.0))
        .collect();
    let t = std::time::Instant::now();
    let out = receiver_velocities_cases(
        &g,
        &cases,
        &receivers,
        dt,
        40.0,
        &MovingLoadOptions::default(),
    )
    .unwrap();
    let elapsed = t.elapsed();
    println!(
        "speed sweep (4 speeds x 4 wheels x 6 receivers, f_max 40 Hz, {} threads): {elapsed:?}",
        rayon::current_num_threads()
    );
    for (kmh, traces) in [15, 30, 45, 60].iter().zip(&out) {
        let peaks: Vec<String> = traces
            .iter()
            .map(|tr| {
                let p = tr.vz.iter().fold(0.0f64, |m, x| m.max(x.abs()));
                format!("{} {:.3}", tr.name, 1e3 * p)
            })
            .collect();
        println!(
            "  {kmh} km/h ({} samples): peak vz (mm/s) {}",
            traces[0].vz.len(),
            peaks.join(", ")
        );
        assert!(traces.iter().all(|tr| tr.vz.iter().all(|x| x.is_finite())));
    }
}
