//! Analysis of result signals: peaks, spectra, one-third-octave bands,
//! attenuation fits and the DIN 4150-3 assessment.
//!
//! Everything here is a pure function over slices. Conventions:
//!
//! * Velocity signals are given in m/s (SI) with a constant sample interval
//!   `dt_s` in seconds; peak values and band RMS values are returned in mm/s
//!   (names end in `_mm_s`).
//! * Spectra are single-sided and coherent-gain corrected: a sine of amplitude
//!   `A` shows amplitude `A` at its frequency (see [`spectrum`]).
//! * One-third-octave bands are base-10 (IEC 61260-1 / ANSI S1.11), levels in
//!   dB re 1e-9 m/s (see [`octave`]).
//! * Attenuation fits work on PPV against distance from the road centre, x in
//!   metres (see [`fit`]).
//! * Limits follow DIN 4150-3 Table 1, short-term vibration at the foundation
//!   (see [`din4150`]).

pub mod din4150;
pub mod fit;
pub mod octave;
pub mod parseval;
pub mod peak;
pub mod spectrum;

pub use din4150::{
    AssessError, Assessment, BuildingClass, assess, din4150_3_curve_mm_s, din4150_3_limit_mm_s,
};
pub use fit::{ExpFit, FitError, PowerFit, fit_exponential, fit_power};
pub use octave::{
    BandLevel, OctaveError, ThirdOctaveBand, band_mean_squares, third_octave_bands,
    third_octave_bands_1_to_80_hz, third_octave_levels,
};
pub use parseval::{ParsevalCheck, parseval_check};
pub use peak::{Peak, PeakError, peak, peak_index, peak_vector_sum};
pub use spectrum::{Spectrum, SpectrumError, Window, amplitude_spectrum, dominant_frequency_hz};

/// Metres per second to millimetres per second.
pub const MM_PER_M: f64 = 1000.0;

/// Checks a signal and its sample interval; shared by the analysis functions.
pub(crate) fn check_signal(signal: &[f64], dt_s: f64, min_len: usize) -> Result<(), SignalIssue> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(SignalIssue::BadDt(dt_s));
    }
    if signal.len() < min_len {
        return Err(SignalIssue::TooShort {
            len: signal.len(),
            min: min_len,
        });
    }
    if let Some(i) = signal.iter().position(|v| !v.is_finite()) {
        return Err(SignalIssue::NonFinite(i));
    }
    Ok(())
}

/// What is wrong with an input signal (shared by the per-operation errors).
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum SignalIssue {
    /// The sample interval is not a positive finite number (s).
    #[error("sample interval dt = {0} s is not positive and finite")]
    BadDt(f64),
    /// The signal has fewer samples than needed.
    #[error("signal has {len} samples, at least {min} needed")]
    TooShort {
        /// Number of samples given.
        len: usize,
        /// Minimum number of samples.
        min: usize,
    },
    /// A sample is NaN or infinite.
    #[error("sample {0} is not finite")]
    NonFinite(usize),
}
