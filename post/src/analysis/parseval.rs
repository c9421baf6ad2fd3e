//! Parseval check: time-domain mean square against the sum of bin powers.

use serde::{Deserialize, Serialize};

use super::check_signal;
use super::octave::{OctaveError, bin_powers};

/// Both sides of Parseval's theorem for one signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ParsevalCheck {
    /// `Σ x_i² / N` (unit of the signal, squared).
    pub time_mean_square: f64,
    /// Sum of the single-sided bin powers used by the band analysis.
    pub spectral_mean_square: f64,
    /// `|spectral - time| / time`; 0 when both are 0.
    pub relative_error: f64,
}

/// Computes both sides of Parseval's theorem with the FFT conventions of
/// [`super::octave`].
pub fn parseval_check(signal: &[f64], dt_s: f64) -> Result<ParsevalCheck, OctaveError> {
    check_signal(signal, dt_s, 1)?;
    let time_mean_square = signal.iter().map(|x| x * x).sum::<f64>() / signal.len() as f64;
    let (p, _) = bin_powers(signal, dt_s);
    let spectral_mean_square: f64 = p.iter().sum();
    let diff = (spectral_mean_square - time_mean_square).abs();
    let relative_error = if time_mean_square == 0.0 {
        if diff == 0.0 { 0.0 } else { f64::INFINITY }
    } else {
        diff / time_mean_square
    };
    Ok(ParsevalCheck {
        time_mean_square,
        spectral_mean_square,
        relative_error,
    })
}
