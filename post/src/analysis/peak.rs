//! Peak values: absolute peak of one component and the vector-sum PPV.

use serde::{Deserialize, Serialize};

use super::{MM_PER_M, SignalIssue, check_signal};

/// A peak of a velocity signal.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Peak {
    /// Peak value in mm/s (absolute value for one component; the magnitude for
    /// a vector sum). Always >= 0.
    pub value_mm_s: f64,
    /// Time of the peak in s, `index * dt_s` (the first sample is at t = 0).
    /// The first occurrence wins on ties.
    pub time_s: f64,
    /// Sample index of the peak.
    pub index: usize,
}

/// Errors of [`peak`] and [`peak_vector_sum`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PeakError {
    /// The signal (or one component) is unusable.
    #[error("peak: {0}")]
    Signal(#[from] SignalIssue),
    /// The three components have different lengths.
    #[error("peak: component lengths differ (vx {vx}, vy {vy}, vz {vz})")]
    LengthMismatch {
        /// Samples in vx.
        vx: usize,
        /// Samples in vy.
        vy: usize,
        /// Samples in vz.
        vz: usize,
    },
}

/// Absolute peak of one velocity component.
///
/// `signal_m_s` is in m/s, sampled every `dt_s` seconds; the result is in mm/s.
/// Errors on an empty signal, a NaN/infinite sample or a bad `dt_s`.
pub fn peak(signal_m_s: &[f64], dt_s: f64) -> Result<Peak, PeakError> {
    check_signal(signal_m_s, dt_s, 1)?;
    let index = peak_index(signal_m_s).expect("a checked signal has a finite sample");
    Ok(Peak {
        value_mm_s: signal_m_s[index].abs() * MM_PER_M,
        time_s: index as f64 * dt_s,
        index,
    })
}

/// Index of the largest |sample| of `signal`: the PPV's definition, shared
/// by every PPV roadvib computes. The first of equal ones wins; a NaN
/// sample never does; None when no sample is a number.
pub fn peak_index(signal: &[f64]) -> Option<usize> {
    let mut best: Option<(usize, f64)> = None;
    for (i, v) in signal.iter().enumerate() {
        let a = v.abs();
        if best.is_none_or(|(_, b)| a > b) && !a.is_nan() {
            best = Some((i, a));
        }
    }
    best.map(|(i, _)| i)
}

/// Vector-sum peak particle velocity: max over t of sqrt(vx² + vy² + vz²).
///
/// Components in m/s, same length, sampled every `dt_s` seconds; the result is
/// in mm/s.
pub fn peak_vector_sum(
    vx_m_s: &[f64],
    vy_m_s: &[f64],
    vz_m_s: &[f64],
    dt_s: f64,
) -> Result<Peak, PeakError> {
    if vx_m_s.len() != vy_m_s.len() || vx_m_s.len() != vz_m_s.len() {
        return Err(PeakError::LengthMismatch {
            vx: vx_m_s.len(),
            vy: vy_m_s.len(),
            vz: vz_m_s.len(),
        });
    }
    check_signal(vx_m_s, dt_s, 1)?;
    check_signal(vy_m_s, dt_s, 1)?;
    check_signal(vz_m_s, dt_s, 1)?;
    let mag: Vec<f64> = vx_m_s
        .iter()
        .zip(vy_m_s)
        .zip(vz_m_s)
        .map(|((x, y), z)| (x * x + y * y + z * z).sqrt())
        .collect();
    peak(&mag, dt_s)
}
