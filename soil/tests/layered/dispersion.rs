//! Thin-layer dispersion of a layer over a half-space against an
//! independent secular-function root; sublayer convergence; timing on the
//! physics.md subgrade.

use crate::{mat, subgrade_layers};
use soil::Material;
// the root of the Rayleigh equation (a bisection of its cubic, none of the
// thin-layer code)
use soil::layered::{LayeredGround, ThinLayerOptions, rayleigh_speed};
use std::f64::consts::PI;

/// Real 6x6 secular determinant of a layer (thickness h) over a half-space
/// at phase velocity c (< half-space vs) and frequency f: displacement
/// solutions exp(s z) of each medium (u_z = i w), layer in the real basis
/// cosh(s z), s sinh(s z), sinh(s z)/s; free surface and continuity of
/// u, w, tau_xz, sigma_zz at the interface.
fn secular(l: &Material, hs: &Material, h: f64, f: f64, c: f64) -> f64 {
    let w = 2.0 * PI * f;
    let k = w / c;
    // Layer basis functions at z for s^2 = a: (C, s S, S/s).
    let basis = |a: f64, z: f64| -> (f64, f64, f64) {
        if a > 0.0 {
            let s = a.sqrt();
            ((s * z).cosh(), s * (s * z).sinh(), (s * z).sinh() / s)
        } else if a < 0.0 {
            let q = (-a).sqrt();
            (
                (q * z).cos(),
                -q * (q * z).sin(),
                if q * z == 0.0 { z } else { (q * z).sin() / q },
            )
        } else {
            (1.0, 0.0, z)
        }
    };
    let ap = k * k - (w / l.vp).powi(2);
    let as_ = k * k - (w / l.vs).powi(2);
    let (l2m, lam, mu) = (l.lambda + 2.0 * l.mu, l.lambda, l.mu);
    // Columns a1, a2 (P), b1, b2 (S): values of (U, W, tau, sigma) at z.
    let layer_cols = |z: f64| -> [[f64; 4]; 4] {
        let (cp, ssp, sdp) = basis(ap, z);
        let (cs, sss, sds) = basis(as_, z);
        // P: U = k(a1 C + a2 S/s), W = a1 sS + a2 C;
        //    U' = k(a1 sS + a2 C), W' = a1 s^2 C + a2 sS.
        let p1 = {
            let (u, ww, du, dw) = (k * cp, ssp, k * ssp, ap * cp);
            [u, ww, mu * (du + k * ww), l2m * dw - k * lam * u]
        };
        let p2 = {
            let (u, ww, du, dw) = (k * sdp, cp, k * cp, ssp);
            [u, ww, mu * (du + k * ww), l2m * dw - k * lam * u]
        };
        // S: U = b1 sS + b2 C, W = k(b1 C + b2 S/s);
        //    U' = b1 s^2 C + b2 sS, W' = k(b1 sS + b2 C).
        let s1 = {
            let (u, ww, du, dw) = (sss, k * cs, as_ * cs, k * sss);
            [u, ww, mu * (du + k * ww), l2m * dw - k * lam * u]
        };
        let s2 = {
            let (u, ww, du, dw) = (cs, k * sds, sss, k * cs);
            [u, ww, mu * (du + k * ww), l2m * dw - k * lam * u]
        };
        [p1, p2, s1, s2]
    };
    let top = layer_cols(0.0);
    let bot = layer_cols(h);
    // Half-space, decaying exp(-s z'): P (k, -sp), S (-ss, k).
    let sp = (k * k - (w / hs.vp).powi(2)).sqrt();
    let ss = (k * k - (w / hs.vs).powi(2)).sqrt();
    let (l2m2, lam2, mu2) = (hs.lambda + 2.0 * hs.mu, hs.lambda, hs.mu);
    let hp = [k, -sp, -2.0 * mu2 * k * sp, l2m2 * sp * sp - lam2 * k * k];
    let hsv = [-ss, k, mu2 * (ss * ss + k * k), -2.0 * mu2 * k * ss];
    let mut m = [[0.0f64; 6]; 6];
    for j in 0..4 {
        m[0][j] = top[j][2];
        m[1][j] = top[j][3];
        for r in 0..4 {
            m[2 + r][j] = bot[j][r];
        }
    }
    for r in 0..4 {
        m[2 + r][4] = -hp[r];
        m[2 + r][5] = -hsv[r];
    }
    // Row scaling (stress rows by 1/mu) keeps the determinant well scaled.
    for r in [0, 1, 4, 5] {
        for v in m[r].iter_mut() {
            *v /= l.mu;
        }
    }
    det6(m)
}

#[allow(clippy::needless_range_loop)]
fn det6(mut a: [[f64; 6]; 6]) -> f64 {
    let mut det = 1.0;
    for c in 0..6 {
        let p = (c..6)
            .max_by(|&i, &j| a[i][c].abs().total_cmp(&a[j][c].abs()))
            .unwrap();
        if a[p][c] == 0.0 {
            return 0.0;
        }
        if p != c {
            a.swap(p, c);
            det = -det;
        }
        det *= a[c][c];
        for r in c + 1..6 {
            let fct = a[r][c] / a[c][c];
            for k in c..6 {
                a[r][k] -= fct * a[c][k];
            }
        }
    }
    det
}

/// Slowest root of the secular function: scan upward, then bisect.
fn fundamental_by_secular(l: &Material, hs: &Material, h: f64, f: f64) -> f64 {
    let mut c0 = 0.5 * l.vs;
    let mut d0 = secular(l, hs, h, f, c0);
    let step = 0.0005 * hs.vs;
    while c0 < hs.vs * 0.9999 {
        let c1 = c0 + step;
        let d1 = secular(l, hs, h, f, c1);
        if d0 * d1 <= 0.0 {
            let (mut a, mut b, mut da) = (c0, c1, d0);
            for _ in 0..100 {
                let m = 0.5 * (a + b);
                let dm = secular(l, hs, h, f, m);
                if da * dm <= 0.0 {
                    b = m;
                } else {
                    a = m;
                    da = dm;
                }
            }
            return 0.5 * (a + b);
        }
        c0 = c1;
        d0 = d1;
    }
    panic!("no root");
}

#[test]
fn layer_over_half_space() {
    let layer = mat(100.0, 1.0 / 3.0, 1800.0);
    let hs = mat(250.0, 0.25, 2000.0);
    let h = 2.0;
    let g = LayeredGround::new(
        &[layer.clone(), hs.clone()],
        &[h],
        &[0.0],
        ThinLayerOptions::default(),
    )
    .unwrap();
    let cr_layer = rayleigh_speed(&layer);
    let cr_hs = rayleigh_speed(&hs);
    // Check of the secular function: a thin layer (f -> 0) gives the
    // half-space Rayleigh speed.
    let c_sec_low = fundamental_by_secular(&layer, &hs, h, 0.2);
    println!("secular at 0.2 Hz: {c_sec_low:.3} (half-space c_R {cr_hs:.3})");
    assert!((c_sec_low / cr_hs - 1.0).abs() < 0.01);

    let freqs = [0.5, 5.0, 10.0, 20.0, 40.0, 150.0];
    let t = std::time::Instant::now();
    let curves = g.dispersion(&freqs).unwrap();
    println!(
        "dispersion at {} frequencies: {:?}",
        freqs.len(),
        t.elapsed()
    );
    let fund = &curves[0];
    assert_eq!(fund.freq_hz, freqs.to_vec());
    for (f, c) in fund.freq_hz.iter().zip(&fund.phase_velocity_m_s) {
        println!("f = {f:6.1} Hz: c = {c:.3} m/s");
    }
    let c_low = fund.phase_velocity_m_s[0];
    let c_high = *fund.phase_velocity_m_s.last().unwrap();
    println!(
        "low-f limit {c_low:.3} vs c_R(half-space) {cr_hs:.3}; high-f {c_high:.3} vs c_R(layer) {cr_layer:.3}"
    );
    assert!((c_low / cr_hs - 1.0).abs() < 0.01);
    assert!((c_high / cr_layer - 1.0).abs() < 0.01);
    // Monotonic (normally dispersive profile).
    assert!(fund.phase_velocity_m_s.windows(2).all(|w| w[1] < w[0]));
    // Independent points (default discretisation at 10 and 40 Hz).
    for (i, f) in [(2usize, 10.0), (4, 40.0)] {
        let c_sec = fundamental_by_secular(&layer, &hs, h, f);
        let c_tlm = fund.phase_velocity_m_s[i];
        println!(
            "f = {f} Hz: TLM {c_tlm:.3} m/s, secular root {c_sec:.3} m/s, diff {:+.3}%",
            100.0 * (c_tlm / c_sec - 1.0)
        );
        assert!((c_tlm / c_sec - 1.0).abs() < 0.01);
    }
    // 20 Hz, the steep part of the curve: the default (14 sublayers per
    // wavelength) is 1.7% high; 28 per wavelength brings it within 1%.
    let c_sec = fundamental_by_secular(&layer, &hs, h, 20.0);
    for n in [14.0, 28.0] {
        let gg = LayeredGround::new(
            &[layer.clone(), hs.clone()],
            &[h],
            &[0.0],
            ThinLayerOptions {
                sublayers_per_wavelength: n,
                ..ThinLayerOptions::default()
            },
        )
        .unwrap();
        let c_tlm = gg.modes(20.0).unwrap()[0].phase_velocity_m_s;
        println!(
            "f = 20 Hz, {n} per wavelength: TLM {c_tlm:.3} m/s, secular root {c_sec:.3} m/s, diff {:+.3}%",
            100.0 * (c_tlm / c_sec - 1.0)
        );
        if n > 20.0 {
            assert!((c_tlm / c_sec - 1.0).abs() < 0.01);
        }
    }
    // Higher modes exist at 40 Hz (h = 0.8 shear wavelengths).
    assert!(curves.len() >= 2, "{curves:?}");
}

#[test]
fn sublayer_convergence_on_the_subgrade() {
    let ground = |n: f64, growth: f64| {
        LayeredGround::from_layer_specs(
            &subgrade_layers(),
            &[0.03],
            ThinLayerOptions {
                sublayers_per_wavelength: n,
                near_field_growth: growth,
                ..ThinLayerOptions::default()
            },
        )
        .unwrap()
    };
    let levels = [ground(14.0, 0.3), ground(28.0, 0.15), ground(56.0, 0.075)];
    let r = [4.0, 8.0, 16.0, 24.0];
    for f in [5.0, 20.0, 40.0] {
        let g: Vec<Vec<_>> = levels
            .iter()
            .map(|l| l.surface_green_vertical(f, &r).unwrap())
            .collect();
        let change = |a: usize, b: usize| {
            (0..r.len())
                .map(|i| (g[a][i] - g[b][i]).norm() / g[b][i].norm())
                .fold(0.0f64, f64::max)
        };
        let (d1, d2) = (change(0, 1), change(1, 2));
        println!(
            "f = {f} Hz, r = 4..24 m: max change on halving the sublayers {:.2}% ({} -> {}), then {:.2}% ({} -> {})",
            100.0 * d1,
            levels[0].sublayer_count(f),
            levels[1].sublayer_count(f),
            100.0 * d2,
            levels[1].sublayer_count(f),
            levels[2].sublayer_count(f)
        );
        // Stated tolerance: halving from 28 per wavelength changes the
        // response by < 5% (the first halving, from the default, by < 20%:
        // phase errors grow with r in this multi-mode profile).
        assert!(d2 < 0.05 && d1 < 0.2, "{d1} {d2}");
    }
}

#[test]
fn subgrade_dispersion_timing() {
    let g =
        LayeredGround::from_layer_specs(&subgrade_layers(), &[0.03], ThinLayerOptions::default())
            .unwrap();
    let freqs: Vec<f64> = (1..=80).map(f64::from).collect();
    let t = std::time::Instant::now();
    let curves = g.dispersion(&freqs).unwrap();
    println!(
        "subgrade dispersion 1-80 Hz (80 frequencies): {:?}, {} modes, {} sublayers at 80 Hz",
        t.elapsed(),
        curves.len(),
        g.sublayer_count(80.0)
    );
    let fund = &curves[0];
    for (f, c) in fund
        .freq_hz
        .iter()
        .zip(&fund.phase_velocity_m_s)
        .step_by(10)
    {
        println!("  f = {f} Hz: c0 = {c:.1} m/s");
    }
    // Normally dispersive: from near the deep layers' speeds at 1 Hz down
    // towards the top loam's (vs 106 m/s) at 80 Hz.
    assert_eq!(fund.freq_hz.len(), freqs.len());
    let c80 = *fund.phase_velocity_m_s.last().unwrap();
    assert!(c80 > 90.0 && c80 < 140.0, "{c80}");
    assert!(fund.phase_velocity_m_s[0] > 400.0 && fund.phase_velocity_m_s[0] < 468.0);
    let love = g
        .dispersion_of(&freqs, soil::layered::WaveType::Love)
        .unwrap();
    assert!(!love.is_empty());
}
