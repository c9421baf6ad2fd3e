//! Quarter-car steady-state sine response against its hand-derived transfer
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas
//! functions (not from the crate's matrices).
//!
//! Equations (deviation from equilibrium, road z_r = A sin(w t)):
//!   ms zs'' = -ks (zs - zu) - cs (zs' - zu')
//!   mu zu'' =  ks (zs - zu) + cs (zs' - zu') - kt (zu - zr)
//! With s = i w, D_s = -w^2 ms + s cs + ks, D_u = -w^2 mu + s cs + ks + kt,
//! N = s cs + ks:  Zs/Zr = kt N / (D_u D_s - N^2),  Zu/Zr = kt D_s / (D_u D_s - N^2),
//! and the dynamic tyre force kt (Zr - Zu) / (kt Zr) = 1 - Zu/Zr.
use crate::common;

use num_complex::Complex;
use vehicle::ContactLaw;
use vehicle::sim::Stepper;

// Parameters of scenarios/vehicles/quarter-car.toml, typed in again.
const MS: f64 = 2573.9;
const MU: f64 = 400.0;
const KS: f64 = 0.32e6;
const CS: f64 = 10050.0;
const KT: f64 = 1.5e6;

fn closed_form(w: f64) -> (Complex<f64>, Complex<f64>) {
    let s = Complex::new(0.0, w);
    let ds = Complex::new(KS - w * w * MS, 0.0) + s * CS;
    let du = Complex::new(KS + KT - w * w * MU, 0.0) + s * CS;
    let n = s * CS + KS;
    let den = du * ds - n * n;
    let zs = n * KT / den;
    let zu = ds * KT / den;
    (zs, Complex::new(1.0, 0.0) - zu)
}

/// Complex amplitude of `x` against `sin(w t)` (x ~ Re(X e^{i w t}) = |X| cos(w t + arg)).
/// Returns the phasor of x relative to the input phasor of A sin(w t) = Re(-i A e^{i w t}).
fn phasor(t: &[f64], x: &[f64], w: f64, amp: f64) -> Complex<f64> {
    let (mut c, mut s) = (0.0, 0.0);
    for (&ti, &xi) in t.iter().zip(x) {
        c += xi * (w * ti).cos();
        s += xi * (w * ti).sin();
    }
    let n = t.len() as f64;
    // x = a cos + b sin -> X = a - i b ; input phasor = -i amp.
    let x_ph = Complex::new(2.0 * c / n, -2.0 * s / n);
    x_ph / Complex::new(0.0, -amp)
}

#[test]
fn quarter_car_sine_response_matches_closed_form() {
    let text = std::fs::read_to_string(common::vehicle_path("quarter-car.toml")).unwrap();
    let v = vehicle::Vehicle::from_toml_str(&text).unwrap();
    let dt = 0.5e-3;
    let amp = 0.005;
    for f in [0.5, 1.5, 1.9, 4.0, 9.0, 12.0, 20.0] {
        let w = 2.0 * std::f64::consts::PI * f;
        let mut st = Stepper::new(&v, ContactLaw::Linear, dt).unwrap();
        let nw = v.wheels().len();
        let settle = 12.0;
        // Analyse a whole number of periods after the transient has died out.
        let periods = (4.0 * f).ceil().max(4.0);
        let n_an = ((periods / f) / dt).round() as usize;
        let n_settle = (settle / dt).round() as usize;
        let (mut ts, mut zs, mut p) = (Vec::new(), Vec::new(), Vec::new());
        let statics: f64 = v.static_wheel_loads_n().iter().sum();
        for i in 1..=(n_settle + n_an) {
            let t = i as f64 * dt;
            let zr = vec![amp * (w * t).sin(); nw];
            let forces = st.step(&zr);
            if i > n_settle {
                ts.push(t);
                p.push(forces.iter().sum::<f64>() - statics);
                zs.push(st.displacement()[0]);
            }
        }
        // Whole periods only: trim to an exact multiple of the sample count per period.
        let (hs, hp) = closed_form(w);
        let gs = phasor(&ts, &zs, w, amp);
        let gp = phasor(&ts, &p, w, amp) / KT;
        println!(
            "{f:5.1} Hz: |zs/zr| {:.4} (closed form {:.4}), |P/(kt zr)| {:.4} ({:.4})",
            gs.norm(),
            hs.norm(),
            gp.norm(),
            hp.norm()
        );
        assert!(
            (gs - hs).norm() < 0.01 * hs.norm().max(0.05),
            "body at {f} Hz: {gs} vs {hs}"
        );
        assert!(
            (gp - hp).norm() < 0.01 * hp.norm().max(0.05),
            "tyre force at {f} Hz: {gp} vs {hp}"
        );
    }
}
