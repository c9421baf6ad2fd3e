//! Coarse-grained constant-Q memory variables (Day & Bradley, BSSA 91
//! (2001) 520-531, "Memory-efficient simulation of anelastic wave
//! propagation"; after Day, BSSA 88 (1998)), with the weights fitted to the
//! effective medium of Graves & Day (BSSA 93 (2003) 283-300).
//!
//! # The method
//!
//! The full model ([`crate::model::constant_q_fit`]) puts L standard linear
//! solids in every cell: 6 L memory fields. Here every cell carries ONE
//! standard linear solid (6 fields in all): the L = 4 mechanisms
//! (w_l, Y_l) of a constant-Q fit are spread over each 2x2x2 cube of
//! cells, each in two cells, the cell's mechanism chosen by its index
//! parity (i % 2, j % 2, k % 2) so that every plane of cells normal to an
//! axis holds all four ([`mechanism_of`]). A cell's weight is 4 Y_l, so
//! the cube's arithmetic-average modulus is the L = 4 body
//! M_U (1 - sum_l Y_l w_l / (w_l + i w)) (Day & Bradley's design). A
//! cell's relaxed modulus is M_U (1 - 4 Y_l): the fit must give
//! 4 Y_l < 1 ([`fit`] refuses it otherwise, naming `soil.damping.ratio`).
//!
//! The weights are not fitted to that arithmetic average but to the
//! harmonic average of the cells' moduli, the effective medium that Graves
//! & Day found the coarse-grained grid to follow below Q ~ 20: Gauss-Newton
//! on the exact 1/Q = Im M_H / Re M_H of M_H = 1 / mean(1 / M_cell), from
//! the arithmetic design's linear least squares ([`harmonic_weights`]). The
//! unrelaxed modulus is set so that the harmonic average's phase speed at
//! the band centre is the elastic one, as the full model does with its own
//! modulus.
//!
//! # Guarantee and limits
//!
//! * A wave sees the cube average only when its wavelength spans many
//!   cubes (2 h): the method is an effective-medium approximation, good at
//!   the 8+ points per wavelength the scheme needs anyway (4+ cubes).
//! * Four mechanisms, two cells each, keep the cells' contrast lower than
//!   eight (one cell each, weights 8 Y_l), and with all four in every plane
//!   normal to an axis a plane wave along x, y or depth crosses identical
//!   planes.
//! * The harmonic average is the medium the grid follows: on a plane P
//!   wave at Q 16.7 (the validation ground's ratio 0.03), a build of this
//!   layout with Day & Bradley's arithmetic weights measured Q and phase
//!   speeds on the harmonic average's closed form (soil/PERFORMANCE.md).
//!   Fitted to it (`tests/coarse.rs`), the measured
//!   Q is within 3% of the target at 10-30 Hz and the phase speed within
//!   0.2% of the full model's; surface traces of a point load agree with the
//!   full model's to 1.4% and 2.6% RMS at 1/2 and 1 shear wavelength.
//! * The relaxation frequencies are log-spaced over [s f1, f2 / s]; [`fit`]
//!   tries s from 0.8 down to 0.15 and keeps the spread whose fitted
//!   harmonic 1/Q is nearest the target over the band (s = 0.45 on the
//!   validation band 2-40 Hz: cell weights 0.20-0.29 at Q 16.7).

use crate::SpecError;
use num_complex::Complex64;

use crate::model::{QFit, q_least_squares, solve};

/// Cells of the 2x2x2 cube.
pub const CUBE: usize = 8;

/// Mechanisms of the fit, each in `CUBE / MECHANISMS` cells of the cube.
pub const MECHANISMS: usize = 4;

/// Mechanism (0 = lowest relaxation frequency .. 3) of the cell with index
/// parities a = i % 2, b = j % 2, c = k % 2: l = (a^b) + 2 (b^c). A linear
/// map over GF(2) whose restriction to every face of the cube (a, b or c
/// fixed) is one-to-one: every plane of cells normal to an axis holds all
/// four mechanisms.
#[inline]
pub fn mechanism_of(i: usize, j: usize, k: usize) -> usize {
    let (a, b, c) = (i & 1, j & 1, k & 1);
    (a ^ b) | ((b ^ c) << 1)
}

/// Relaxation-frequency spreads s tried (see the module docs).
const SPREADS: [f64; 6] = [0.8, 0.6, 0.45, 0.35, 0.25, 0.15];

/// The L = 4 fit of 1/Q = 2 ratio over f1..f2 (Hz) whose mechanisms are
/// spread over the cube; each cell's weight is 4 Y_l (< 1 checked). Of the
/// spreads whose harmonic-average weights are in range, the one whose
/// cube's harmonic-average 1/Q is nearest the target over the band; its
/// modulus factor gives the harmonic average the elastic phase speed at
/// the band centre.
pub fn fit(ratio: f64, f1: f64, f2: f64, by_default: bool) -> Result<QFit, SpecError> {
    let tau = 2.0 * std::f64::consts::PI;
    let (w1, w2) = (tau * f1, tau * f2);
    let qi = 2.0 * ratio;
    let sample = |a: usize, n: usize| w1 * (w2 / w1).powf(a as f64 / (n - 1) as f64);
    let mut best: Option<(f64, QFit)> = None;
    let mut lowest_weight = f64::INFINITY;
    for s in SPREADS {
        let (r1, r2) = (s * w1, w2 / s);
        let omega: Vec<f64> = (0..MECHANISMS)
            .map(|a| r1 * (r2 / r1).powf(a as f64 / (MECHANISMS - 1) as f64))
            .collect();
        let y0 = q_least_squares(&omega, qi, sample);
        let Some(y) = harmonic_weights(&omega, y0, qi, w1, w2) else {
            continue;
        };
        let ymax = MECHANISMS as f64 * y.iter().cloned().fold(0.0, f64::max);
        lowest_weight = lowest_weight.min(ymax);
        if ymax >= 1.0 {
            continue;
        }
        let mut q = QFit::finish(omega, y, ratio, f1, f2);
        let cells = cell_mechanisms(&q);
        q.modulus_factor = phase_factor(harmonic_modulus(&cells, (w1 * w2).sqrt()));
        let eh = q.max_error_of(w1, w2, qi, |w| cube_inverse_q(&cells, w).1);
        if best.as_ref().is_none_or(|(e, _)| eh < *e) {
            best = Some((eh, q));
        }
    }
    // the refusal says why this memory was used when no key chose it
    let which = if by_default {
        " (constant Q's default)"
    } else {
        ""
    };
    match best {
        Some((_, q)) => Ok(q),
        None if lowest_weight.is_finite() => Err(SpecError::new(
            "soil.damping.ratio",
            ratio,
            format!(
                "too low a Q for memory = \"coarse-grained\"{which}: a cell's weight 4 Y_l = {lowest_weight:.3} \
                 must be < 1 (positive relaxed modulus); use a smaller ratio or memory = \"full\""
            ),
        )),
        None => Err(SpecError::new(
            "soil.damping.f2_hz",
            f2,
            format!(
                "memory = \"coarse-grained\"{which}: no positive 4-mechanism fit over {f1}..{f2} Hz; \
                 use a wider band or memory = \"full\""
            ),
        )),
    }
}

/// (relaxation angular frequency rad/s, cell weight 4 Y_l) of each
/// mechanism, indexed by [`mechanism_of`].
pub fn cell_mechanisms(q: &QFit) -> [(f64, f64); MECHANISMS] {
    std::array::from_fn(|l| (q.omega[l], MECHANISMS as f64 * q.y[l]))
}

/// 1 / Q of the cube's moduli averaged arithmetically (Day & Bradley's
/// design) and harmonically (Graves & Day's effective medium) at w (rad/s),
/// from the cells' single mechanisms (exact ratios Im M / Re M).
pub fn cube_inverse_q(cells: &[(f64, f64); MECHANISMS], w: f64) -> (f64, f64) {
    let (mut ar, mut ai, mut hr, mut hi) = (0.0, 0.0, 0.0, 0.0);
    for &(wl, yl) in cells {
        // M / M_U = 1 - y wl / (wl + i w)
        let d = wl * wl + w * w;
        let (re, im) = (1.0 - yl * wl * wl / d, yl * wl * w / d);
        ar += re;
        ai += im;
        let m2 = re * re + im * im;
        hr += re / m2;
        hi -= im / m2;
    }
    (ai / ar, -hi / hr)
}

/// M / M_U of the cube's harmonic-average modulus at w (rad/s).
pub fn harmonic_modulus(cells: &[(f64, f64); MECHANISMS], w: f64) -> Complex64 {
    let inv: Complex64 = cells
        .iter()
        .map(|&(wl, yl)| 1.0 / (1.0 - yl * wl / Complex64::new(wl, w)))
        .sum();
    MECHANISMS as f64 / inv
}

/// M_U / M that makes the phase speed of a body with relative modulus m
/// (M / M_U) the elastic one: 1/c = sqrt(rho / M_U) Re(m^-1/2).
fn phase_factor(m: Complex64) -> f64 {
    let r = m.powf(-0.5).re;
    r * r
}

/// The weights (Y_l, cell weights MECHANISMS Y_l) for which the cube's
/// harmonic-average 1/Q is 1/Q = `qi` at 4 L + 1 log-spaced frequencies
/// over [w1, w2] in the least-squares sense: Gauss-Newton from `y0` (the
/// arithmetic design's linear fit). `None` if a weight turns non-positive;
/// the weights as they stand once a cell weight reaches 1 (no positive
/// relaxed modulus: [`fit`] refuses them).
fn harmonic_weights(omega: &[f64], y0: Vec<f64>, qi: f64, w1: f64, w2: f64) -> Option<Vec<f64>> {
    let l = omega.len();
    let nk = 4 * l + 1;
    let ws: Vec<f64> = (0..nk)
        .map(|k| w1 * (w2 / w1).powf(k as f64 / (nk - 1) as f64))
        .collect();
    let residuals = |y: &[f64]| -> Vec<f64> {
        let cells: [(f64, f64); MECHANISMS] =
            std::array::from_fn(|m| (omega[m], MECHANISMS as f64 * y[m]));
        ws.iter()
            .map(|&w| cube_inverse_q(&cells, w).1 - qi)
            .collect()
    };
    let mut y = y0;
    for _ in 0..50 {
        if !y.iter().all(|&v| v > 0.0) {
            return None;
        }
        if y.iter().any(|&v| MECHANISMS as f64 * v >= 1.0) {
            return Some(y);
        }
        let r = residuals(&y);
        let jac: Vec<Vec<f64>> = (0..l)
            .map(|m| {
                let dy = 1e-7 * y[m];
                let mut yp = y.clone();
                yp[m] += dy;
                residuals(&yp)
                    .iter()
                    .zip(&r)
                    .map(|(a, b)| (a - b) / dy)
                    .collect()
            })
            .collect();
        let ata: Vec<Vec<f64>> = (0..l)
            .map(|a| {
                (0..l)
                    .map(|b| (0..nk).map(|k| jac[a][k] * jac[b][k]).sum())
                    .collect()
            })
            .collect();
        let atr: Vec<f64> = (0..l)
            .map(|a| -(0..nk).map(|k| jac[a][k] * r[k]).sum::<f64>())
            .collect();
        let step = solve(ata, atr);
        let size = step
            .iter()
            .zip(&y)
            .map(|(d, v)| (d / v).abs())
            .fold(0.0, f64::max);
        y.iter_mut().zip(&step).for_each(|(v, d)| *v += d);
        if size < 1e-12 {
            break;
        }
    }
    y.iter().all(|&v| v > 0.0).then_some(y)
}

/// Stress-stage constants of the coarse-grained memory variables: for each
/// row parity p = j % 2 + 2 (k % 2), per node i of the row, (a, b) of the
/// trapezoidal update r' = a r + b D (as the full model's `Damp::q`).
pub(crate) fn row_coefficients(q: &QFit, dt: f64, nx: usize) -> [(Vec<f32>, Vec<f32>); 4] {
    let cells = cell_mechanisms(q);
    std::array::from_fn(|p| {
        let (j, k) = (p & 1, p >> 1);
        (0..nx)
            .map(|i| {
                let (w, y) = cells[mechanism_of(i, j, k)];
                let wd = w * dt;
                let den = 1.0 + 0.5 * wd;
                (((1.0 - 0.5 * wd) / den) as f32, (-w * y / den) as f32)
            })
            .unzip()
    })
}
