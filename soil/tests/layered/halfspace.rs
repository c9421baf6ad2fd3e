//! Thin-layer engine on a homogeneous half-space (nu = 0.25): Rayleigh
//! speed, Lamb's problem against Pekeris' closed form, static limit.

use crate::mat;
use num_complex::Complex64;
use soil::layered::{LayeredGround, ThinLayerOptions, rayleigh_speed};
use std::f64::consts::PI;

const VS: f64 = 200.0;
const RHO: f64 = 2000.0;

fn half_space(opts: ThinLayerOptions) -> LayeredGround {
    LayeredGround::new(&[mat(VS, 0.25, RHO)], &[], &[0.0], opts).unwrap()
}

/// Rayleigh speed ratio c_R / vs of a half-space of Poisson's ratio `nu`:
/// the root of the Rayleigh equation (`rayleigh_speed`, a bisection of its
/// cubic, none of the thin-layer code).
fn rayleigh_ratio_nu(nu: f64) -> f64 {
    rayleigh_speed(&mat(VS, nu, RHO)) / VS
}

#[test]
fn fundamental_mode_is_the_rayleigh_wave() {
    let cr = rayleigh_ratio_nu(0.25);
    assert!((cr - 0.919402).abs() < 1e-6, "{cr}");
    let g = half_space(ThinLayerOptions::default());
    for f in [2.0, 10.0, 40.0, 80.0] {
        let modes = g.modes(f).unwrap();
        assert!(!modes.is_empty(), "no mode at {f} Hz");
        let c = modes[0].phase_velocity_m_s / VS;
        println!(
            "f = {f} Hz: c/vs = {c:.5} (exact {cr:.6}, error {:+.3}%), {} mode(s), ellipticity {:.4}",
            100.0 * (c / cr - 1.0),
            modes.len(),
            modes[0].ellipticity
        );
        assert!((c / cr - 1.0).abs() < 0.005, "f = {f}: c/vs = {c}");
        // A half-space has a single Rayleigh mode.
        assert_eq!(modes.len(), 1, "{modes:?}");
        // Ellipticity u_x/u_z of the Rayleigh wave, nu = 0.25: 0.6812.
        assert!(
            (modes[0].ellipticity / 0.6812 - 1.0).abs() < 0.03,
            "{}",
            modes[0].ellipticity
        );
    }
}

#[test]
fn static_limit_is_boussinesq() {
    let g = half_space(ThinLayerOptions::default());
    let mu = RHO * VS * VS;
    let nu = 0.25;
    // At 0.01 Hz the wavelength (20 km) is far above r: quasi-static.
    let r = [2.0, 5.0, 10.0];
    let gr = g.surface_green(0.01, &r).unwrap();
    for (r, x) in r.iter().zip(&gr) {
        let bz = -(1.0 - nu) / (2.0 * PI * mu * r); // z up, load pushing down
        let br = -(1.0 - 2.0 * nu) / (4.0 * PI * mu * r); // towards the load
        println!(
            "r = {r}: uz/Boussinesq = {:.4}, ur/Boussinesq = {:.4}",
            x.uz / bz,
            x.ur / br
        );
        assert!((x.uz / bz - 1.0).norm() < 0.01);
        assert!((x.ur / br - 1.0).norm() < 0.03);
    }
}

// ---- Lamb's problem: Pekeris' closed form (nu = 0.25) ----

const GAMMA2: f64 = (3.0 + 1.732_050_807_568_877_2) / 4.0;

/// w * pi mu r / P for a step load, tau = vs t / r (physics.md table).
fn pekeris(tau: f64) -> f64 {
    let s3 = 3f64.sqrt();
    let a = (3.0 * s3 + 5.0).sqrt();
    let b = (3.0 * s3 - 5.0).sqrt();
    let c = (3.0 - s3) / 4.0;
    if tau < 1.0 / s3 {
        0.0
    } else if tau < 1.0 {
        (6.0 - a / (GAMMA2 - tau * tau).sqrt() + b / (tau * tau - c).sqrt()
            - s3 / (tau * tau - 0.25).sqrt())
            / 32.0
    } else if tau < GAMMA2.sqrt() {
        (6.0 - a / (GAMMA2 - tau * tau).sqrt()) / 16.0
    } else {
        0.375
    }
}

#[test]
fn pekeris_check_values() {
    for (tau, w) in [
        (0.7, -0.00958),
        (0.9, -0.0285),
        (0.999_999, -0.0915),
        (1.000_001, -0.0915),
        (1.05, -0.328),
    ] {
        assert!(
            (pekeris(tau) - w).abs() < 2e-3 * w.abs().max(0.1) + 1e-4,
            "{tau}: {}",
            pekeris(tau)
        );
    }
}

const FC: f64 = 10.0;
const T0: f64 = 0.15;

fn ricker(t: f64) -> f64 {
    let a = (PI * FC * (t - T0)).powi(2);
    (1.0 - 2.0 * a) * (-a).exp()
}

fn ricker_dot(t: f64) -> f64 {
    let b = (PI * FC).powi(2);
    let tau = t - T0;
    let a = b * tau * tau;
    (-a).exp() * (-4.0 * b * tau - 2.0 * b * tau * (1.0 - 2.0 * a))
}

/// Downward displacement (per newton) for the force ricker(t), by
/// w(t) = int w_step(t') s'(t - t') dt', the Rayleigh singularity removed by
/// t' = t_R - u^2.
fn pekeris_ricker(r: f64, mu: f64, t: f64) -> f64 {
    let scale = 1.0 / (PI * mu * r);
    let tp = r / (3f64.sqrt() * VS);
    let ts = r / VS;
    let tr = GAMMA2.sqrt() * r / VS;
    let n = 4000;
    // [tp, ts], smooth: midpoint rule.
    let h1 = (ts - tp) / n as f64;
    let mut i1 = 0.0;
    for j in 0..n {
        let tq = tp + (j as f64 + 0.5) * h1;
        i1 += pekeris(VS * tq / r) * ricker_dot(t - tq) * h1;
    }
    // [ts, tr]: t' = tr - u^2.
    let umax = (tr - ts).sqrt();
    let h2 = umax / n as f64;
    let mut i2 = 0.0;
    for j in 0..n {
        let u = (j as f64 + 0.5) * h2;
        let tq = tr - u * u;
        i2 += pekeris(VS * tq / r) * ricker_dot(t - tq) * 2.0 * u * h2;
    }
    let i3 = 0.375 * ricker(t - tr);
    scale * (i1 + i2 + i3)
}

#[test]
fn lamb_problem_against_pekeris() {
    let g = half_space(ThinLayerOptions::default());
    let mu = RHO * VS * VS;
    let dt = 0.001;
    let n = 2048usize;
    let df = 1.0 / (n as f64 * dt);
    let nf = (60.0 / df) as usize;
    let rs = [5.0, 10.0, 20.0];
    // Green's functions at the frequencies.
    let t = std::time::Instant::now();
    let greens: Vec<Vec<Complex64>> = (1..=nf)
        .map(|m| g.surface_green_vertical(m as f64 * df, &rs).unwrap())
        .collect();
    println!("{nf} frequencies in {:?}", t.elapsed());
    let s: Vec<f64> = (0..n).map(|i| ricker(i as f64 * dt)).collect();
    for (ir, &r) in rs.iter().enumerate() {
        // Spectrum of u = G S, then the inverse transform (naive, real part).
        let spec: Vec<Complex64> = (1..=nf)
            .map(|m| {
                let w = 2.0 * PI * m as f64 * df;
                let sm: Complex64 = s
                    .iter()
                    .enumerate()
                    .map(|(i, v)| Complex64::from_polar(*v, -w * i as f64 * dt))
                    .sum();
                greens[m - 1][ir] * sm
            })
            .collect();
        let (mut num, mut den, mut peak_t, mut peak_r) = (0.0, 0.0, 0.0f64, 0.0f64);
        for i in 0..(0.6 / dt) as usize {
            let ti = i as f64 * dt;
            let mut u = 0.0;
            for (m, v) in spec.iter().enumerate() {
                let w = 2.0 * PI * (m + 1) as f64 * df;
                u += 2.0 * (v * Complex64::from_polar(1.0, w * ti)).re;
            }
            u /= n as f64;
            let reference = -pekeris_ricker(r, mu, ti); // z up
            num += (u - reference).powi(2);
            den += reference * reference;
            peak_t = peak_t.max(u.abs());
            peak_r = peak_r.max(reference.abs());
        }
        let rel = (num / den).sqrt();
        println!(
            "r = {r} m: relative RMS difference {:.3}%, peaks {peak_t:.4e} / {peak_r:.4e}",
            100.0 * rel
        );
        assert!(rel < 0.03, "r = {r}: {rel}");
    }
}
