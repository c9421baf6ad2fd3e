//! DIN 4150-3 guideline values for short-term vibration at the foundation.
//!
//! DIN 4150-3 (Structural vibration, part 3: effects of vibration on
//! structures), Table 1, columns for the foundation, as widely quoted in
//! monitoring literature (the numbers could not be checked against the
//! standard's own text here, which is not freely available):
//!
//! | line / class | 1–10 Hz | 10–50 Hz | 50–100 Hz | > 100 Hz |
//! |---|---|---|---|---|
//! | 1 commercial, industrial | 20 | 20 → 40 | 40 → 50 | 50 |
//! | 2 dwellings | 5 | 5 → 15 | 15 → 20 | 20 |
//! | 3 sensitive, listed | 3 | 3 → 8 | 8 → 10 | 10 |
//!
//! Values in mm/s (peak of a single velocity component). Between the corner
//! frequencies the line is interpolated linearly in frequency (as in the
//! standard's Figure 1 reading used by most monitoring software). Below 1 Hz
//! the 1 Hz value is used (the standard does not cover it); above 100 Hz the
//! 100 Hz value ("at least these values") is used.

use serde::{Deserialize, Serialize};

/// Building class (line of DIN 4150-3 Table 1).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
pub enum BuildingClass {
    /// Line 1: commercial and industrial buildings and similar.
    Commercial,
    /// Line 2: dwellings and buildings of similar design or use.
    Dwelling,
    /// Line 3: structures particularly sensitive to vibration (e.g. listed).
    Sensitive,
}

impl BuildingClass {
    /// The class from its line number 1, 2 or 3.
    pub fn from_line(line: u8) -> Option<Self> {
        match line {
            1 => Some(Self::Commercial),
            2 => Some(Self::Dwelling),
            3 => Some(Self::Sensitive),
            _ => None,
        }
    }

    /// Guideline values (mm/s) at 10, 50 and 100 Hz; the 1–10 Hz value equals
    /// the 10 Hz one.
    fn corners_mm_s(self) -> [f64; 3] {
        match self {
            Self::Commercial => [20.0, 40.0, 50.0],
            Self::Dwelling => [5.0, 15.0, 20.0],
            Self::Sensitive => [3.0, 8.0, 10.0],
        }
    }
}

/// Guideline value in mm/s for `class` at frequency `f_hz` (see the module
/// documentation). A NaN frequency gives NaN.
pub fn din4150_3_limit_mm_s(class: BuildingClass, f_hz: f64) -> f64 {
    let [v10, v50, v100] = class.corners_mm_s();
    if f_hz.is_nan() {
        f64::NAN
    } else if f_hz <= 10.0 {
        v10
    } else if f_hz <= 50.0 {
        v10 + (v50 - v10) * (f_hz - 10.0) / 40.0
    } else if f_hz <= 100.0 {
        v50 + (v100 - v50) * (f_hz - 50.0) / 50.0
    } else {
        v100
    }
}

/// The DIN 4150-3 line of `class` evaluated at each frequency of `f_hz`
/// (e.g. one-third-octave band centres), mm/s.
pub fn din4150_3_curve_mm_s(class: BuildingClass, f_hz: &[f64]) -> Vec<f64> {
    f_hz.iter()
        .map(|&f| din4150_3_limit_mm_s(class, f))
        .collect()
}

/// Result of comparing a PPV with a limit.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct Assessment {
    /// PPV assessed, mm/s.
    pub ppv_mm_s: f64,
    /// Frequency used for the DIN line, Hz.
    pub f_hz: f64,
    /// Limit applied, mm/s (the user's if given, else the DIN line).
    pub limit_mm_s: f64,
    /// Whether the limit is the user's rather than the DIN line.
    pub user_limit: bool,
    /// `limit - ppv`, mm/s (positive = headroom).
    pub margin_mm_s: f64,
    /// `ppv / limit` (below 1 passes).
    pub ratio: f64,
    /// `ppv <= limit`.
    pub pass: bool,
}

/// Errors of [`assess`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum AssessError {
    /// The PPV is negative or not finite.
    #[error("assess: PPV {0} mm/s is not a finite non-negative number")]
    BadPpv(f64),
    /// The frequency is not positive and finite (needed when no user limit).
    #[error("assess: frequency {0} Hz is not positive and finite")]
    BadFrequency(f64),
    /// The user limit is not positive and finite.
    #[error("assess: user limit {0} mm/s is not positive and finite")]
    BadLimit(f64),
}

/// Compares `ppv_mm_s` with the DIN 4150-3 line of `class` at `f_hz`, or with
/// `user_limit_mm_s` when given (which then overrides the DIN line; `f_hz` is
/// only recorded and may be NaN).
pub fn assess(
    ppv_mm_s: f64,
    f_hz: f64,
    class: BuildingClass,
    user_limit_mm_s: Option<f64>,
) -> Result<Assessment, AssessError> {
    if !(ppv_mm_s.is_finite() && ppv_mm_s >= 0.0) {
        return Err(AssessError::BadPpv(ppv_mm_s));
    }
    let limit_mm_s = match user_limit_mm_s {
        Some(l) if l.is_finite() && l > 0.0 => l,
        Some(l) => return Err(AssessError::BadLimit(l)),
        None => {
            if !(f_hz.is_finite() && f_hz > 0.0) {
                return Err(AssessError::BadFrequency(f_hz));
            }
            din4150_3_limit_mm_s(class, f_hz)
        }
    };
    Ok(Assessment {
        ppv_mm_s,
        f_hz,
        limit_mm_s,
        user_limit: user_limit_mm_s.is_some(),
        margin_mm_s: limit_mm_s - ppv_mm_s,
        ratio: ppv_mm_s / limit_mm_s,
        pass: ppv_mm_s <= limit_mm_s,
    })
}
