//! Attenuation fits of PPV against distance.
//!
//! * Exponential: `ln(PPV) = a X + b`, least squares on `ln(PPV)`
//!   (`a` in 1/m, normally negative; `e^b` is PPV at X = 0).
//! * Power law: `PPV = A X^-n`, least squares on `ln(PPV) = ln(A) - n ln(X)`.
//!
//! `X` is the distance from the road centre in m; PPV may be in any unit
//! (normally mm/s) and `e^b` and `A` carry that unit. `r2` is the coefficient
//! of determination of the fitted (logarithmic) quantity; it is 1 for an exact
//! fit, including the case of all-equal PPV values.

use serde::{Deserialize, Serialize};

/// `ln(PPV) = a X + b`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct ExpFit {
    /// Slope of ln(PPV) against X, 1/m.
    pub a: f64,
    /// Intercept, ln of the PPV unit.
    pub b: f64,
    /// Coefficient of determination of ln(PPV).
    pub r2: f64,
}

impl ExpFit {
    /// Fitted PPV at distance `x_m` (unit of the fitted PPV).
    pub fn eval(&self, x_m: f64) -> f64 {
        (self.a * x_m + self.b).exp()
    }
}

/// `PPV = A X^-n`.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct PowerFit {
    /// Coefficient `A`: PPV at X = 1 m (unit of the fitted PPV).
    pub a_coef: f64,
    /// Exponent `n` (positive for decay).
    pub n: f64,
    /// Coefficient of determination of ln(PPV).
    pub r2: f64,
}

impl PowerFit {
    /// Fitted PPV at distance `x_m` (unit of the fitted PPV).
    pub fn eval(&self, x_m: f64) -> f64 {
        self.a_coef * x_m.powf(-self.n)
    }
}

/// Errors of [`fit_exponential`] and [`fit_power`].
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum FitError {
    /// Distances and PPVs have different lengths.
    #[error("fit: {x} distances but {y} PPV values")]
    LengthMismatch {
        /// Number of distances.
        x: usize,
        /// Number of PPV values.
        y: usize,
    },
    /// Fewer than two points.
    #[error("fit: {0} points, at least 2 needed")]
    TooFewPoints(usize),
    /// A PPV is not positive and finite (its logarithm is needed).
    #[error("fit: PPV[{index}] = {value} is not positive and finite")]
    BadPpv {
        /// Index of the point.
        index: usize,
        /// The value.
        value: f64,
    },
    /// A distance is not finite (exponential) or not positive (power law).
    #[error("fit: distance[{index}] = {value} m is not usable")]
    BadDistance {
        /// Index of the point.
        index: usize,
        /// The value, m.
        value: f64,
    },
    /// All distances are equal, so the slope is undetermined.
    #[error("fit: all distances are equal")]
    DegenerateDistances,
}

/// Least-squares line `y = s u + c` with its r².
fn line_fit(u: &[f64], y: &[f64]) -> Result<(f64, f64, f64), FitError> {
    let n = u.len() as f64;
    let mu = u.iter().sum::<f64>() / n;
    let my = y.iter().sum::<f64>() / n;
    let suu: f64 = u.iter().map(|u| (u - mu) * (u - mu)).sum();
    let suy: f64 = u.iter().zip(y).map(|(u, y)| (u - mu) * (y - my)).sum();
    let scale = u
        .iter()
        .fold(0.0_f64, |a, u| a.max(u.abs()))
        .max(f64::MIN_POSITIVE);
    if suu <= 1e-24 * scale * scale * n {
        return Err(FitError::DegenerateDistances);
    }
    let s = suy / suu;
    let c = my - s * mu;
    let ss_tot: f64 = y.iter().map(|y| (y - my) * (y - my)).sum();
    let ss_res: f64 = u
        .iter()
        .zip(y)
        .map(|(u, y)| (y - (s * u + c)).powi(2))
        .sum();
    let r2 = if ss_tot > 0.0 {
        (1.0 - ss_res / ss_tot).min(1.0)
    } else {
        1.0
    };
    Ok((s, c, r2))
}

fn check(x_m: &[f64], ppv: &[f64], positive_x: bool) -> Result<Vec<f64>, FitError> {
    if x_m.len() != ppv.len() {
        return Err(FitError::LengthMismatch {
            x: x_m.len(),
            y: ppv.len(),
        });
    }
    if x_m.len() < 2 {
        return Err(FitError::TooFewPoints(x_m.len()));
    }
    for (index, &value) in x_m.iter().enumerate() {
        if !value.is_finite() || (positive_x && value <= 0.0) {
            return Err(FitError::BadDistance { index, value });
        }
    }
    ppv.iter()
        .enumerate()
        .map(|(index, &value)| {
            if value.is_finite() && value > 0.0 {
                Ok(value.ln())
            } else {
                Err(FitError::BadPpv { index, value })
            }
        })
        .collect()
}

/// Fits `ln(PPV) = a X + b` by least squares on `ln(PPV)`; `x_m` in m.
pub fn fit_exponential(x_m: &[f64], ppv: &[f64]) -> Result<ExpFit, FitError> {
    let ln_y = check(x_m, ppv, false)?;
    let (a, b, r2) = line_fit(x_m, &ln_y)?;
    Ok(ExpFit { a, b, r2 })
}

/// Fits `PPV = A X^-n` by least squares in log-log; `x_m` in m, all > 0.
pub fn fit_power(x_m: &[f64], ppv: &[f64]) -> Result<PowerFit, FitError> {
    let ln_y = check(x_m, ppv, true)?;
    let ln_x: Vec<f64> = x_m.iter().map(|x| x.ln()).collect();
    let (s, c, r2) = line_fit(&ln_x, &ln_y)?;
    Ok(PowerFit {
        a_coef: c.exp(),
        n: -s,
        r2,
    })
}
