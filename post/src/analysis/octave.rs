//! One-third-octave band RMS velocities and levels.
//!
//! Band convention (IEC 61260-1:2014 / ANSI S1.11, base-10 system): band `k`
//! has the exact mid-band frequency `f_m = 1000 · 10^(k/10)` Hz and the exact
//! edges `f_m · 10^(∓1/20)`. The standard set for road vibration runs from the
//! 1 Hz band (`k = -30`) to the 80 Hz band (`k = -11`), labelled with the
//! nominal frequencies 1, 1.25, 1.6, 2, 2.5, 3.15, 4, 5, 6.3, 8, 10, 12.5, 16,
//! 20, 25, 31.5, 40, 50, 63, 80 Hz.
//!
//! Band RMS by FFT band summation (Parseval): with the rectangular window over
//! the whole record (averaging time = the record length `N dt`), the
//! single-sided power of bin `k` is `|X_k|²/N²` at `k = 0` and `k = N/2`
//! (even `N`) and `2 |X_k|²/N²` otherwise; the powers of all bins are summed
//! over the whole record's mean square. A band's mean square is the sum over
//! the bins with `f_lo <= f_k < f_hi`; its RMS is the square root. Levels are
//! `L_v = 20 log10(v_rms / 1e-9 m/s)` dB (ISO 1683 reference velocity).

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::{MM_PER_M, SignalIssue, check_signal};

/// Reference velocity of the vibration velocity level, m/s (ISO 1683).
pub const V_REF_M_S: f64 = 1e-9;

/// Description of the band convention, for CSV headers and plot notes.
pub const BAND_DESCRIPTION: &str = "one-third-octave bands, base 10 (IEC 61260-1 / ANSI S1.11): \
f_m = 1000*10^(k/10) Hz, edges f_m*10^(-+1/20); band RMS by FFT band summation (Parseval, \
rectangular window, averaging time = whole record); level dB re 1e-9 m/s";

/// Index of the 1 Hz band, `f_m = 1000 · 10^(-30/10)`.
pub const K_1_HZ: i32 = -30;
/// Index of the 80 Hz band (`f_m` = 79.43 Hz).
pub const K_80_HZ: i32 = -11;

/// Nominal mid-band frequencies of one decade, times 100.
const NOMINAL_X100: [u32; 10] = [100, 125, 160, 200, 250, 315, 400, 500, 630, 800];

/// One one-third-octave band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ThirdOctaveBand {
    /// Band index `k` (`f_m = 1000 · 10^(k/10)`).
    pub k: i32,
    /// Exact mid-band frequency, Hz.
    pub centre_hz: f64,
    /// Lower edge, Hz (`f_m · 10^(-1/20)`).
    pub lower_hz: f64,
    /// Upper edge, Hz (`f_m · 10^(1/20)`).
    pub upper_hz: f64,
    /// Nominal label, e.g. `"31.5"`.
    pub label: String,
}

impl ThirdOctaveBand {
    /// The band with index `k`.
    pub fn new(k: i32) -> Self {
        let centre_hz = 1000.0 * 10f64.powf(k as f64 / 10.0);
        let g = 10f64.powf(1.0 / 20.0);
        let idx = k.rem_euclid(10) as usize;
        // Nominal = NOMINAL_X100[idx] * 10^(decade + 3 - 2).
        let exp = k.div_euclid(10) + 1;
        let m = NOMINAL_X100[idx] as f64;
        let nominal = if exp >= 0 {
            m * 10f64.powi(exp)
        } else {
            m / 10f64.powi(-exp)
        };
        ThirdOctaveBand {
            k,
            centre_hz,
            lower_hz: centre_hz / g,
            upper_hz: centre_hz * g,
            label: format!("{nominal}"),
        }
    }

    /// Whether `f_hz` lies in the band, `lower_hz <= f_hz < upper_hz`.
    pub fn contains(&self, f_hz: f64) -> bool {
        f_hz >= self.lower_hz && f_hz < self.upper_hz
    }
}

/// Bands `k_min ..= k_max` (empty if `k_min > k_max`).
pub fn third_octave_bands(k_min: i32, k_max: i32) -> Vec<ThirdOctaveBand> {
    (k_min..=k_max).map(ThirdOctaveBand::new).collect()
}

/// The 20 bands with nominal centres 1 Hz to 80 Hz.
pub fn third_octave_bands_1_to_80_hz() -> Vec<ThirdOctaveBand> {
    third_octave_bands(K_1_HZ, K_80_HZ)
}

/// RMS velocity and level in one band.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct BandLevel {
    /// The band.
    pub band: ThirdOctaveBand,
    /// Band RMS velocity over the whole record, mm/s.
    pub rms_mm_s: f64,
    /// Level in dB re 1e-9 m/s; `-inf` for a band without energy (serialised
    /// by serde_json as `null`).
    pub level_db: f64,
}

/// Errors of [`band_mean_squares`] and [`third_octave_levels`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum OctaveError {
    /// The signal is unusable.
    #[error("one-third-octave: {0}")]
    Signal(#[from] SignalIssue),
}

/// Single-sided power per FFT bin (rectangular window) and the bin spacing.
/// The powers sum to the time-domain mean square.
pub(crate) fn bin_powers(signal: &[f64], dt_s: f64) -> (Vec<f64>, f64) {
    let n = signal.len();
    let mut buf: Vec<Complex<f64>> = signal.iter().map(|&x| Complex::new(x, 0.0)).collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let n2 = (n as f64) * (n as f64);
    let half = n / 2;
    let p = buf[..=half]
        .iter()
        .enumerate()
        .map(|(k, x)| {
            let edge = k == 0 || (n.is_multiple_of(2) && k == half);
            (if edge { 1.0 } else { 2.0 }) * x.norm_sqr() / n2
        })
        .collect();
    (p, 1.0 / (n as f64 * dt_s))
}

/// Mean square of `signal` in each band (unit of the signal, squared), by FFT
/// band summation over the whole record (see the module documentation).
pub fn band_mean_squares(
    signal: &[f64],
    dt_s: f64,
    bands: &[ThirdOctaveBand],
) -> Result<Vec<f64>, OctaveError> {
    check_signal(signal, dt_s, 1)?;
    let (p, df) = bin_powers(signal, dt_s);
    Ok(bands
        .iter()
        .map(|b| {
            p.iter()
                .enumerate()
                .filter(|(k, _)| b.contains(*k as f64 * df))
                .map(|(_, p)| p)
                .sum()
        })
        .collect())
}

/// One-third-octave RMS velocities (mm/s) and levels (dB re 1e-9 m/s) of a
/// velocity signal in m/s, for the 1 Hz to 80 Hz bands.
pub fn third_octave_levels(signal_m_s: &[f64], dt_s: f64) -> Result<Vec<BandLevel>, OctaveError> {
    let bands = third_octave_bands_1_to_80_hz();
    let ms = band_mean_squares(signal_m_s, dt_s, &bands)?;
    Ok(bands
        .into_iter()
        .zip(ms)
        .map(|(band, ms)| {
            let rms = ms.sqrt();
            BandLevel {
                band,
                rms_mm_s: rms * MM_PER_M,
                level_db: 20.0 * (rms / V_REF_M_S).log10(),
            }
        })
        .collect())
}
