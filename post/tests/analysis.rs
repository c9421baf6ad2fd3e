//! Analysis functions against synthetic signals with known answers.

use std::f64::consts::PI;

use roadvib_post::analysis::{
    self, BuildingClass, Window, amplitude_spectrum, assess, band_mean_squares,
    din4150_3_limit_mm_s, dominant_frequency_hz, fit_exponential, fit_power, parseval_check, peak,
    peak_index, peak_vector_sum, third_octave_bands, third_octave_bands_1_to_80_hz,
    third_octave_levels,
};

fn sine(a: f64, f_hz: f64, dt_s: f64, n: usize, phase: f64) -> Vec<f64> {
    (0..n)
        .map(|i| a * (2.0 * PI * f_hz * i as f64 * dt_s + phase).sin())
        .collect()
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / b.abs()
}

#[test]
fn peak_of_sine_and_its_time() {
    // 0.002 m/s = 2 mm/s, 5 Hz; the first maximum of sin is at t = 1/(4f) = 0.05 s,
    // which is a sample (dt = 1 ms). A cosine-phase negative peak check follows.
    let dt = 1e-3;
    let s = sine(0.002, 5.0, dt, 2000, 0.0);
    let p = peak(&s, dt).unwrap();
    assert!(rel(p.value_mm_s, 2.0) < 1e-12, "{p:?}");
    assert!((p.time_s - 0.05).abs() < 1e-12, "{p:?}");
    // A single negative spike at 0.7 s dominates: abs peak.
    let mut s2 = s.clone();
    s2[700] = -0.01;
    let p2 = peak(&s2, dt).unwrap();
    assert!(rel(p2.value_mm_s, 10.0) < 1e-12);
    assert!((p2.time_s - 0.7).abs() < 1e-12);
}

/// The PPV's index: the largest magnitude, the first of a tie, never a
/// NaN, none for an empty or all-NaN signal.
#[test]
fn peak_index_is_the_first_largest_magnitude_and_never_nan() {
    assert_eq!(peak_index(&[0.1, -0.3, 0.2]), Some(1));
    assert_eq!(peak_index(&[0.3, -0.3, 0.2]), Some(0));
    assert_eq!(peak_index(&[f64::NAN, 0.1, -0.2]), Some(2));
    assert_eq!(peak_index(&[0.1, f64::NAN, 0.05]), Some(0));
    assert_eq!(peak_index(&[-0.0, 0.0]), Some(0));
    assert_eq!(peak_index(&[]), None);
    assert_eq!(peak_index(&[f64::NAN]), None);
}

#[test]
fn vector_sum_ppv() {
    // vx = A cos, vy = A sin: magnitude A everywhere except where vz adds.
    // vz = 0 except a pulse of 3 mm/s at sample 250 where vx = A cos(..).
    let dt = 1e-3;
    let n = 1000;
    let a = 0.004;
    let w = 2.0 * PI * 2.0;
    let vx: Vec<f64> = (0..n).map(|i| a * (w * i as f64 * dt).cos()).collect();
    let vy: Vec<f64> = (0..n).map(|i| a * (w * i as f64 * dt).sin()).collect();
    let mut vz = vec![0.0; n];
    vz[250] = 0.003;
    let p = peak_vector_sum(&vx, &vy, &vz, dt).unwrap();
    assert!(rel(p.value_mm_s, 5.0) < 1e-12, "{p:?}"); // sqrt(4² + 3²)
    assert!((p.time_s - 0.25).abs() < 1e-12);
    assert!(peak_vector_sum(&vx, &vy, &vz[..10], dt).is_err());
}

#[test]
fn odd_inputs_are_errors_not_panics() {
    assert!(peak(&[], 1e-3).is_err());
    assert!(peak(&[1.0, f64::NAN], 1e-3).is_err());
    assert!(peak(&[1.0], 0.0).is_err());
    assert!(peak(&[1.0], f64::NAN).is_err());
    assert!(dominant_frequency_hz(&[], 1e-3).is_err());
    assert!(dominant_frequency_hz(&[1.0; 100], 1e-3).is_err());
    assert!(dominant_frequency_hz(&[0.0; 100], 1e-3).is_err());
    assert!(amplitude_spectrum(&[1.0], 1e-3, Window::Hann).is_err());
    assert!(third_octave_levels(&[], 1e-3).is_err());
    assert!(fit_exponential(&[], &[]).is_err());
    assert!(fit_exponential(&[1.0, 1.0], &[1.0, 2.0]).is_err());
    assert!(fit_power(&[0.0, 1.0], &[1.0, 2.0]).is_err());
    assert!(fit_power(&[1.0, 2.0], &[1.0, -2.0]).is_err());
    assert!(fit_power(&[1.0, 2.0], &[1.0]).is_err());
    assert!(assess(f64::NAN, 10.0, BuildingClass::Dwelling, None).is_err());
    assert!(assess(1.0, 0.0, BuildingClass::Dwelling, None).is_err());
    assert!(assess(1.0, 10.0, BuildingClass::Dwelling, Some(-1.0)).is_err());
}

#[test]
fn dominant_frequency_on_and_off_bin() {
    let dt = 1e-3;
    let n = 4000; // 4 s record, bin 0.25 Hz
    for &f in &[12.0, 12.13, 7.37, 31.6] {
        let s = sine(0.001, f, dt, n, 0.3);
        let fd = dominant_frequency_hz(&s, dt).unwrap();
        eprintln!("dominant: true {f} Hz, found {fd} Hz");
        assert!(rel(fd, f) < 0.01, "f = {f}, found {fd}");
        assert!((fd - f).abs() < 0.5 * 0.25, "f = {f}, found {fd}");
    }
    // Two sines: the larger wins; an offset (DC) is ignored.
    let s: Vec<f64> = sine(1.0, 4.0, dt, n, 0.0)
        .iter()
        .zip(sine(2.0, 23.0, dt, n, 1.0))
        .map(|(a, b)| a + b + 5.0)
        .collect();
    let fd = dominant_frequency_hz(&s, dt).unwrap();
    assert!(rel(fd, 23.0) < 0.01, "{fd}");
}

#[test]
fn amplitude_spectrum_reads_sine_amplitude() {
    let dt = 1e-3;
    let n = 4000;
    let a = 0.0025;
    // On a bin: 10 Hz = bin 40. Hann and rectangular read A.
    for w in [Window::Hann, Window::Rectangular] {
        let sp = amplitude_spectrum(&sine(a, 10.0, dt, n, 0.4), dt, w).unwrap();
        let (f, amp) = sp.max_bin().unwrap();
        eprintln!("{w}: on-bin peak {amp} at {f} Hz (A = {a})");
        assert!((f - 10.0).abs() < 1e-9);
        assert!(rel(amp, a) < 1e-6, "{w}: {amp}");
        assert_eq!(sp.freq_hz.len(), n / 2 + 1);
        assert!(sp.description().contains(w.name()));
    }
    // Off a bin (half-way, worst case 10.125 Hz): Hann scalloping loss is
    // 1.42 dB (factor 0.849); at a quarter bin it is 0.95 (sinc/(1-x²) analytic).
    let sp = amplitude_spectrum(&sine(a, 10.0625, dt, n, 0.4), dt, Window::Hann).unwrap();
    let (_, amp) = sp.max_bin().unwrap();
    let x: f64 = 0.25;
    let expected = a * (PI * x).sin() / (PI * x) / (1.0 - x * x);
    eprintln!("Hann quarter-bin: {amp}, analytic {expected}");
    assert!(rel(amp, expected) < 0.01, "{amp} vs {expected}");
    assert!(rel(amp, a) < 0.06);
    // DC reads the mean.
    let sp = amplitude_spectrum(&vec![0.7; 64], dt, Window::Hann).unwrap();
    assert!(rel(sp.amplitude[0], 0.7) < 1e-12);
}

#[test]
fn band_definitions() {
    let bands = third_octave_bands_1_to_80_hz();
    let labels: Vec<&str> = bands.iter().map(|b| b.label.as_str()).collect();
    assert_eq!(
        labels,
        [
            "1", "1.25", "1.6", "2", "2.5", "3.15", "4", "5", "6.3", "8", "10", "12.5", "16", "20",
            "25", "31.5", "40", "50", "63", "80"
        ]
    );
    // Exact base-10 centres: 10 Hz band is exactly 10, 1 Hz exactly 1 (1000·10^-3).
    assert!(rel(bands[0].centre_hz, 1.0) < 1e-12);
    assert!(rel(bands[10].centre_hz, 10.0) < 1e-12);
    assert!(rel(bands[19].centre_hz, 79.432_823_472_428_15) < 1e-12);
    // Contiguous: upper edge of one = lower edge of the next; ratio 10^(1/10).
    for w in bands.windows(2) {
        assert!(rel(w[0].upper_hz, w[1].lower_hz) < 1e-12);
        assert!(rel(w[1].centre_hz / w[0].centre_hz, 10f64.powf(0.1)) < 1e-12);
    }
    assert!(rel(bands[10].lower_hz, 8.912_509_381_337_456) < 1e-12);
    assert!(analysis::octave::BAND_DESCRIPTION.contains("1e-9 m/s"));
}

#[test]
fn sine_lands_in_its_band_with_rms_and_level() {
    let dt = 1e-3;
    let n = 20_000; // 20 s, bin 0.05 Hz
    let a = 0.001; // 1 mm/s amplitude
    // 10 Hz on a bin, 10.37 Hz off a bin: band "10" (8.91–11.22 Hz) in both cases.
    for &f in &[10.0, 10.37] {
        let levels = third_octave_levels(&sine(a, f, dt, n, 0.2), dt).unwrap();
        let (i_max, best) = levels
            .iter()
            .enumerate()
            .max_by(|x, y| x.1.rms_mm_s.total_cmp(&y.1.rms_mm_s))
            .unwrap();
        let rms_expected_mm_s = 1.0 / 2f64.sqrt();
        // 20 log10(0.001/√2 / 1e-9) = 120 - 3.0103 = 116.99 dB
        let level_expected = 20.0 * (a / 2f64.sqrt() / 1e-9).log10();
        eprintln!(
            "f = {f}: band {} rms {} mm/s (expect {rms_expected_mm_s}), level {} dB (expect {level_expected})",
            best.band.label, best.rms_mm_s, best.level_db
        );
        assert_eq!(best.band.label, "10");
        assert_eq!(i_max, 10);
        assert!(rel(best.rms_mm_s, rms_expected_mm_s) < 0.02);
        assert!((best.level_db - level_expected).abs() < 0.2);
        assert!((level_expected - 116.9897).abs() < 1e-3);
    }
    // 31.5 Hz band for a 30 Hz sine; a zero signal has -inf levels.
    let levels = third_octave_levels(&sine(a, 30.0, dt, n, 0.0), dt).unwrap();
    let best = levels
        .iter()
        .max_by(|x, y| x.rms_mm_s.total_cmp(&y.rms_mm_s))
        .unwrap();
    assert_eq!(best.band.label, "31.5");
    let zero = third_octave_levels(&vec![0.0; 100], dt).unwrap();
    assert!(
        zero.iter()
            .all(|b| b.level_db == f64::NEG_INFINITY && b.rms_mm_s == 0.0)
    );
}

/// Deterministic pseudo-random numbers in [-0.5, 0.5) (xorshift).
fn noise(n: usize, mut state: u64) -> Vec<f64> {
    (0..n)
        .map(|_| {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        })
        .collect()
}

#[test]
fn parseval_band_energies_sum_to_mean_square() {
    let dt = 1e-3;
    let n = 5000; // bin 0.2 Hz, Nyquist 500 Hz
    // Broadband zero-mean signal: noise plus two sines.
    let mut s: Vec<f64> = noise(n, 0x9e37_79b9_7f4a_7c15)
        .iter()
        .zip(sine(1.0, 3.3, dt, n, 0.0))
        .zip(sine(0.5, 47.0, dt, n, 1.0))
        .map(|((a, b), c)| a + b + c)
        .collect();
    let mean = s.iter().sum::<f64>() / n as f64;
    s.iter_mut().for_each(|x| *x -= mean);
    let time_ms = s.iter().map(|x| x * x).sum::<f64>() / n as f64;
    // Bands k = -40 (0.1 Hz, lower edge 0.089 Hz < first bin 0.2 Hz) to
    // k = 27 (upper edge 561 Hz > Nyquist) cover every bin above DC.
    let bands = third_octave_bands(-40, 27);
    assert!(bands[0].lower_hz < 0.2 && bands.last().unwrap().upper_hz > 500.0);
    let ms = band_mean_squares(&s, dt, &bands).unwrap();
    let total: f64 = ms.iter().sum();
    eprintln!("Parseval: time mean square {time_ms}, band sum {total}");
    assert!(rel(total, time_ms) < 1e-9);
    let pc = parseval_check(&s, dt).unwrap();
    assert!(pc.relative_error < 1e-10, "{pc:?}");
    assert!(rel(pc.time_mean_square, time_ms) < 1e-12);
    // Odd length too.
    let pc = parseval_check(&s[..4999], dt).unwrap();
    assert!(pc.relative_error < 1e-10, "{pc:?}");
}

#[test]
fn exponential_fit_recovers_exact_and_noisy() {
    let x: Vec<f64> = (1..=12).map(|i| 2.0 * i as f64).collect();
    let (a, b) = (-0.085, 1.7);
    let y: Vec<f64> = x.iter().map(|x| (a * x + b).exp()).collect();
    let f = fit_exponential(&x, &y).unwrap();
    eprintln!("exp fit exact: {f:?}");
    assert!((f.a - a).abs() < 1e-12 && (f.b - b).abs() < 1e-12);
    assert!((f.r2 - 1.0).abs() < 1e-12);
    assert!(rel(f.eval(10.0), (a * 10.0 + b).exp()) < 1e-12);
    let e = noise(x.len(), 42);
    let yn: Vec<f64> = y.iter().zip(&e).map(|(y, e)| y * (0.4 * e).exp()).collect();
    let f = fit_exponential(&x, &yn).unwrap();
    eprintln!("exp fit noisy: {f:?}");
    assert!(f.r2 < 1.0 && f.r2 > 0.5);
    assert!((f.a - a).abs() < 0.03);
    let json = serde_json::to_string(&f).unwrap();
    assert!(json.contains("\"r2\""));
}

#[test]
fn power_fit_recovers_exact_and_noisy() {
    let x: Vec<f64> = [2.0, 4.0, 8.0, 12.0, 16.0, 24.0, 32.0, 48.0].to_vec();
    let (a_coef, n) = (35.0, 1.3);
    let y: Vec<f64> = x.iter().map(|x| a_coef * x.powf(-n)).collect();
    let f = fit_power(&x, &y).unwrap();
    eprintln!("power fit exact: {f:?}");
    assert!(rel(f.a_coef, a_coef) < 1e-12 && (f.n - n).abs() < 1e-12);
    assert!((f.r2 - 1.0).abs() < 1e-12);
    let e = noise(x.len(), 7);
    let yn: Vec<f64> = y.iter().zip(&e).map(|(y, e)| y * (0.3 * e).exp()).collect();
    let f = fit_power(&x, &yn).unwrap();
    eprintln!("power fit noisy: {f:?}");
    assert!(f.r2 < 1.0 && f.r2 > 0.8);
    assert!((f.n - n).abs() < 0.15);
    assert!(serde_json::to_string(&f).unwrap().contains("a_coef"));
}

#[test]
fn din4150_lines_at_corners() {
    use BuildingClass::*;
    // (class, f, expected mm/s): the table's corner values and midpoints.
    let cases = [
        (Commercial, 1.0, 20.0),
        (Commercial, 10.0, 20.0),
        (Commercial, 30.0, 30.0),
        (Commercial, 50.0, 40.0),
        (Commercial, 75.0, 45.0),
        (Commercial, 100.0, 50.0),
        (Commercial, 200.0, 50.0),
        (Dwelling, 1.0, 5.0),
        (Dwelling, 5.0, 5.0),
        (Dwelling, 10.0, 5.0),
        (Dwelling, 30.0, 10.0),
        (Dwelling, 50.0, 15.0),
        (Dwelling, 75.0, 17.5),
        (Dwelling, 100.0, 20.0),
        (Dwelling, 150.0, 20.0),
        (Sensitive, 1.0, 3.0),
        (Sensitive, 10.0, 3.0),
        (Sensitive, 30.0, 5.5),
        (Sensitive, 50.0, 8.0),
        (Sensitive, 75.0, 9.0),
        (Sensitive, 100.0, 10.0),
        (Sensitive, 1000.0, 10.0),
    ];
    for (c, f, v) in cases {
        let got = din4150_3_limit_mm_s(c, f);
        assert!(
            (got - v).abs() < 1e-12,
            "{c:?} at {f} Hz: {got}, expected {v}"
        );
    }
    assert!(din4150_3_limit_mm_s(Dwelling, f64::NAN).is_nan());
    assert_eq!(
        analysis::din4150_3_curve_mm_s(Sensitive, &[5.0, 30.0, 75.0]),
        vec![3.0, 5.5, 9.0]
    );
    assert_eq!(BuildingClass::from_line(2), Some(Dwelling));
    assert_eq!(BuildingClass::from_line(4), None);
}

#[test]
fn assessment_pass_fail_and_margin() {
    // Dwelling at 30 Hz: limit 10 mm/s.
    let ok = assess(4.0, 30.0, BuildingClass::Dwelling, None).unwrap();
    assert!(ok.pass && (ok.limit_mm_s - 10.0).abs() < 1e-12);
    assert!((ok.margin_mm_s - 6.0).abs() < 1e-12 && (ok.ratio - 0.4).abs() < 1e-12);
    let bad = assess(12.0, 30.0, BuildingClass::Dwelling, None).unwrap();
    assert!(!bad.pass && (bad.margin_mm_s + 2.0).abs() < 1e-12 && (bad.ratio - 1.2).abs() < 1e-12);
    // At the limit: passes.
    assert!(
        assess(3.0, 8.0, BuildingClass::Sensitive, None)
            .unwrap()
            .pass
    );
    // User limit overrides (even with no frequency).
    let u = assess(12.0, f64::NAN, BuildingClass::Dwelling, Some(15.0)).unwrap();
    assert!(u.pass && u.user_limit && (u.limit_mm_s - 15.0).abs() < 1e-12);
    let json = serde_json::to_string(&bad).unwrap();
    assert!(json.contains("\"pass\":false"));
}
