//! Time-step convergence of the Newmark integrator on the smooth sine hump.
#![allow(clippy::needless_range_loop)] // index loops read closer to the formulas

use crate::common::{kmh, load, pass_input, sine_hump_road};
use vehicle::ContactLaw;
use vehicle::road::TyreContact;
use vehicle::sim::{PassInput, simulate};

/// Peak of a sampled signal refined by a parabola through the top three samples.
fn refined_peak(x: &[f64]) -> f64 {
    let (k, _) = x
        .iter()
        .enumerate()
        .fold((0, f64::MIN), |b, (i, &v)| if v > b.1 { (i, v) } else { b });
    if k == 0 || k + 1 >= x.len() {
        return x[k];
    }
    let (a, b, c) = (x[k - 1], x[k], x[k + 1]);
    let den = a - 2.0 * b + c;
    if den == 0.0 {
        return b;
    }
    let d = 0.5 * (a - c) / den;
    b - 0.25 * (a - c) * d
}

fn run(dt: f64) -> (Vec<f64>, Vec<f64>) {
    let v = load("volvo-fl6.toml");
    let input = PassInput {
        dt_s: dt,
        ..pass_input(
            kmh(30.0),
            0.0,
            2.048,
            ContactLaw::Linear,
            TyreContact::Point,
        )
    };
    let r = simulate(&v, &sine_hump_road(10.0), &input).unwrap();
    (r.time_s, r.axles[0].load_n.clone())
}

#[test]
fn newmark_peak_load_converges_at_second_order() {
    let dt_ref = 2e-3 / 256.0;
    let (_, reference) = run(dt_ref);
    let p_ref = refined_peak(&reference);
    // 2 ms (50 samples per axle-hop period) is outside the asymptotic range of
    // the peak estimate (observed order 1.66 from 2 ms to 1 ms); the sequence
    // starts at 1 ms, twice the paper's 0.5 ms.
    let dts = [1e-3, 0.5e-3, 0.25e-3, 0.125e-3];
    let mut peak_err = Vec::new();
    let mut max_err = Vec::new();
    for &dt in &dts {
        let (_, load) = run(dt);
        peak_err.push((refined_peak(&load) - p_ref).abs());
        // Whole-history error at the coarsest grid's times.
        let stride_ref = (2e-3 / dt_ref).round() as usize;
        let stride = (2e-3 / dt).round() as usize;
        let e = (0..reference.len() / stride_ref)
            .map(|i| (load[i * stride] - reference[i * stride_ref]).abs())
            .fold(0.0, f64::max);
        max_err.push(e);
    }
    println!("reference peak front axle load {p_ref:.1} N");
    for i in 0..dts.len() {
        println!(
            "dt {:.2e}: peak error {:.4e} N, max history error {:.4e} N",
            dts[i], peak_err[i], max_err[i]
        );
    }
    for i in 1..dts.len() {
        let order_peak = (peak_err[i - 1] / peak_err[i]).log2();
        let order_hist = (max_err[i - 1] / max_err[i]).log2();
        println!(
            "order dt {:.2e} -> {:.2e}: peak {order_peak:.3}, history {order_hist:.3}",
            dts[i - 1],
            dts[i]
        );
        assert!((1.7..=2.3).contains(&order_peak), "peak order {order_peak}");
        assert!(
            (1.7..=2.3).contains(&order_hist),
            "history order {order_hist}"
        );
    }
}
