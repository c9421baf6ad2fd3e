//! Amplitude spectrum and dominant frequency (FFT with rustfft).
//!
//! Convention: single-sided amplitude spectrum, coherent-gain corrected. For
//! `N` samples, window `w` and DFT `X_k = Σ w_i x_i e^{-2πi ik/N}`, the
//! amplitude at `f_k = k / (N dt)` is `2 |X_k| / Σ w_i` for `0 < k < N/2` and
//! `|X_k| / Σ w_i` at `k = 0` and (even `N`) `k = N/2`. A sine of amplitude
//! `A` whose frequency lies on a bin therefore reads `A` (exactly for the
//! rectangular window, and for the Hann window too since its main lobe peak is
//! the coherent gain); off a bin the Hann reading is low by at most 15 %
//! (scalloping, 1.42 dB), the rectangular by at most 36 %.

use std::fmt;

use rustfft::FftPlanner;
use rustfft::num_complex::Complex;
use serde::{Deserialize, Serialize};

use super::{SignalIssue, check_signal};

/// Window applied before the FFT.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
pub enum Window {
    /// Periodic Hann window `w_i = 0.5 (1 - cos(2π i / N))`, coherent gain 0.5.
    #[default]
    Hann,
    /// No window (all ones), coherent gain 1.
    Rectangular,
}

impl Window {
    /// The window coefficients for `n` samples.
    pub fn coefficients(self, n: usize) -> Vec<f64> {
        match self {
            Window::Rectangular => vec![1.0; n],
            Window::Hann => (0..n)
                .map(|i| 0.5 * (1.0 - (2.0 * std::f64::consts::PI * i as f64 / n as f64).cos()))
                .collect(),
        }
    }

    /// Short name used in descriptions and CSV headers: `hann` or `rectangular`.
    pub fn name(self) -> &'static str {
        match self {
            Window::Hann => "hann",
            Window::Rectangular => "rectangular",
        }
    }
}

impl fmt::Display for Window {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        f.write_str(self.name())
    }
}

/// A single-sided, coherent-gain corrected amplitude spectrum.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct Spectrum {
    /// Bin frequencies in Hz, `k / (N dt)` for `k = 0 ..= N/2`.
    pub freq_hz: Vec<f64>,
    /// Amplitude per bin, in the unit of the input signal (peak amplitude of a
    /// sine, not RMS).
    pub amplitude: Vec<f64>,
    /// Window used.
    pub window: Window,
    /// Number of samples in the record.
    pub n_samples: usize,
    /// Bin spacing in Hz, `1 / (N dt)`.
    pub df_hz: f64,
}

impl Spectrum {
    /// One-line description of the convention, for CSV headers and plot notes.
    pub fn description(&self) -> String {
        format!(
            "single-sided amplitude spectrum, window={}, coherent-gain corrected \
             (a sine of amplitude A reads A), N={}, df={} Hz, amplitude in the unit of the signal",
            self.window, self.n_samples, self.df_hz
        )
    }

    /// CSV header line (without newline): `freq_hz,amplitude_<window>`.
    pub fn csv_header(&self) -> String {
        format!("freq_hz,amplitude_{}", self.window)
    }

    /// Frequency (Hz) and amplitude of the largest bin above DC, if any.
    pub fn max_bin(&self) -> Option<(f64, f64)> {
        self.amplitude
            .iter()
            .enumerate()
            .skip(1)
            .max_by(|a, b| a.1.total_cmp(b.1))
            .map(|(k, a)| (self.freq_hz[k], *a))
    }
}

/// Errors of [`amplitude_spectrum`] and [`dominant_frequency_hz`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SpectrumError {
    /// The signal is unusable.
    #[error("spectrum: {0}")]
    Signal(#[from] SignalIssue),
    /// The signal is constant (no content above DC), so no dominant frequency.
    #[error("spectrum: signal has no content above DC")]
    NoContent,
}

/// Single-sided amplitude spectrum of `signal` sampled every `dt_s` seconds,
/// with `window`; see the module documentation for the convention. The mean is
/// not removed (it shows at 0 Hz). Needs at least 2 samples.
pub fn amplitude_spectrum(
    signal: &[f64],
    dt_s: f64,
    window: Window,
) -> Result<Spectrum, SpectrumError> {
    check_signal(signal, dt_s, 2)?;
    let n = signal.len();
    let w = window.coefficients(n);
    let sum_w: f64 = w.iter().sum();
    let mut buf: Vec<Complex<f64>> = signal
        .iter()
        .zip(&w)
        .map(|(x, w)| Complex::new(x * w, 0.0))
        .collect();
    FftPlanner::new().plan_fft_forward(n).process(&mut buf);
    let df_hz = 1.0 / (n as f64 * dt_s);
    let n_half = n / 2;
    let mut freq_hz = Vec::with_capacity(n_half + 1);
    let mut amplitude = Vec::with_capacity(n_half + 1);
    for (k, x) in buf.iter().enumerate().take(n_half + 1) {
        let edge = k == 0 || (n.is_multiple_of(2) && k == n_half);
        let scale = if edge { 1.0 } else { 2.0 };
        freq_hz.push(k as f64 * df_hz);
        amplitude.push(scale * x.norm() / sum_w);
    }
    Ok(Spectrum {
        freq_hz,
        amplitude,
        window,
        n_samples: n,
        df_hz,
    })
}

/// Largest zero-padded FFT length used by [`dominant_frequency_hz`].
const MAX_PADDED_LEN: usize = 1 << 22;

/// Frequency (Hz) of the highest peak of the amplitude spectrum.
///
/// Method: the mean is removed, a Hann window applied, the record zero-padded
/// to 8 × the next power of two (at most 2²² points), and the largest bin at or
/// above `1 / (N dt)` (one cycle per record; this excludes DC and its leakage)
/// refined by parabolic interpolation of the log-magnitude through the bin and
/// its two neighbours. Needs at least 4 samples; a constant signal gives
/// [`SpectrumError::NoContent`].
pub fn dominant_frequency_hz(signal: &[f64], dt_s: f64) -> Result<f64, SpectrumError> {
    check_signal(signal, dt_s, 4)?;
    let n = signal.len();
    let mean = signal.iter().sum::<f64>() / n as f64;
    let w = Window::Hann.coefficients(n);
    let n_pad = (n.next_power_of_two() * 8).min(MAX_PADDED_LEN).max(n);
    let mut buf = vec![Complex::new(0.0, 0.0); n_pad];
    for (i, (x, w)) in signal.iter().zip(&w).enumerate() {
        buf[i] = Complex::new((x - mean) * w, 0.0);
    }
    FftPlanner::new().plan_fft_forward(n_pad).process(&mut buf);
    let mag: Vec<f64> = buf[..=n_pad / 2].iter().map(|c| c.norm()).collect();
    // Bins per original bin; search from one cycle per record.
    let k_min = (n_pad / n).max(1);
    let (k, &m) = mag
        .iter()
        .enumerate()
        .skip(k_min)
        .max_by(|a, b| a.1.total_cmp(b.1))
        .ok_or(SpectrumError::NoContent)?;
    // Constant input leaves only rounding noise after removing the mean.
    let sig_scale = signal.iter().fold(0.0_f64, |acc, x| acc.max(x.abs()));
    if m <= 1e-12 * sig_scale * n as f64 {
        return Err(SpectrumError::NoContent);
    }
    let mut delta = 0.0;
    if k > 0 && k + 1 < mag.len() {
        let (a, b, c) = (mag[k - 1], m, mag[k + 1]);
        let (a, b, c) = if a > 0.0 && c > 0.0 {
            (a.ln(), b.ln(), c.ln())
        } else {
            (a, b, c)
        };
        let denom = a - 2.0 * b + c;
        if denom != 0.0 {
            delta = (0.5 * (a - c) / denom).clamp(-0.5, 0.5);
        }
    }
    Ok((k as f64 + delta) / (n_pad as f64 * dt_s))
}
