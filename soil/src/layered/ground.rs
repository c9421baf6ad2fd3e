//! [`LayeredGround`]: modes, dispersion curves and surface Green's functions.

use num_complex::Complex64;
use rayon::prelude::*;
use std::f64::consts::PI;

use super::hankel::hankel2_01;
use super::mesh::sublayers;
use super::tlm::{Modal, psv_modes, sh_modes};
use super::{LayeredError, ThinLayerOptions};
use crate::spec::{LayerSpec, Material};

/// One layer of the ground.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Layer {
    pub material: Material,
    pub thickness_m: f64,
    pub damping_ratio: f64,
}

/// A horizontally layered ground on a half-space, discretised per frequency
/// by the thin-layer method.
#[derive(Debug, Clone, PartialEq)]
pub struct LayeredGround {
    pub(crate) layers: Vec<Layer>,
    pub(crate) options: ThinLayerOptions,
}

/// Wave type of a mode.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum WaveType {
    /// P-SV (Rayleigh) modes.
    Rayleigh,
    /// SH (Love) modes.
    Love,
}

/// A propagating surface-wave mode at one frequency.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceWaveMode {
    /// Complex wavenumber (rad/m), `Re k > 0`, `Im k <= 0`.
    pub k: Complex64,
    /// Phase velocity `omega / Re k` (m/s).
    pub phase_velocity_m_s: f64,
    /// Attenuation `-Im k` (Np/m).
    pub attenuation_np_m: f64,
    /// Surface horizontal over vertical amplitude |u_x / u_z| (Rayleigh;
    /// NaN for Love).
    pub ellipticity: f64,
}

/// A dispersion curve: one mode over the frequencies where it exists.
#[derive(Debug, Clone, PartialEq)]
pub struct DispersionCurve {
    /// Mode number, 0 = fundamental (by phase velocity at each frequency).
    pub mode: usize,
    /// Frequencies (Hz) where the mode was found.
    pub freq_hz: Vec<f64>,
    /// Phase velocities (m/s) at those frequencies.
    pub phase_velocity_m_s: Vec<f64>,
}

/// Surface displacement at distance r from a unit vertical point load
/// (1 N, pushing down) at the surface.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SurfaceGreen {
    /// Vertical displacement (m/N), positive up.
    pub uz: Complex64,
    /// Radial displacement (m/N), positive away from the load.
    pub ur: Complex64,
}

/// The modal solution at one frequency, reusable for many distances.
#[derive(Debug, Clone)]
pub struct FrequencyResponse {
    /// Frequency (Hz).
    pub freq_hz: f64,
    k: Vec<Complex64>,
    rz: Vec<Complex64>,
    sk: Vec<Complex64>,
    static_ur: Complex64,
}

/// Modes whose |Im k| r exceeds this contribute below exp(-40).
const PRUNE: f64 = 40.0;

impl FrequencyResponse {
    fn from_modal(freq_hz: f64, m: &Modal) -> Self {
        let mut static_ur = Complex64::default();
        let mut k = Vec::new();
        let mut rz = Vec::new();
        let mut sk = Vec::new();
        for j in 0..m.k.len() {
            let kj = m.k[j];
            if !(kj.is_finite() && m.rz[j].is_finite() && m.sx[j].is_finite()) || kj.norm() == 0.0 {
                continue;
            }
            static_ur += m.sx[j] / (kj * kj);
            k.push(kj);
            rz.push(m.rz[j]);
            sk.push(m.sx[j] / kj);
        }
        Self {
            freq_hz,
            k,
            rz,
            sk,
            static_ur,
        }
    }

    /// Surface displacement per unit downward point load at distance `r_m`
    /// (> 0).
    pub fn at(&self, r_m: f64) -> SurfaceGreen {
        let i = Complex64::i();
        let r = r_m.max(1e-9);
        let mut uz = Complex64::default();
        let mut ur = Complex64::default();
        for j in 0..self.k.len() {
            let kj = self.k[j];
            if -kj.im * r > PRUNE {
                continue;
            }
            let (h0, h1) = hankel2_01(kj * r);
            uz += self.rz[j] * h0;
            ur += self.sk[j] * h1;
        }
        SurfaceGreen {
            uz: uz * (i / 4.0),
            ur: (self.static_ur / r + ur * (i * PI / 2.0)) / (2.0 * PI),
        }
    }
}

impl LayeredGround {
    /// A ground from its materials (surface down; the last is the
    /// half-space, its thickness ignored), the thicknesses of all layers but
    /// the last (`thicknesses_m.len() >= materials.len() - 1`), damping
    /// ratios (one for all layers, or one per layer) and options.
    pub fn new(
        materials: &[Material],
        thicknesses_m: &[f64],
        damping_ratio: &[f64],
        options: ThinLayerOptions,
    ) -> Result<Self, LayeredError> {
        options.validate()?;
        if materials.is_empty() {
            return Err(LayeredError::input("materials", "[]", "at least one layer"));
        }
        let n = materials.len();
        if thicknesses_m.len() + 1 < n {
            return Err(LayeredError::input(
                "thicknesses_m",
                thicknesses_m.len(),
                format!("needs at least {} thicknesses", n - 1),
            ));
        }
        if !(damping_ratio.len() == 1 || damping_ratio.len() == n) {
            return Err(LayeredError::input(
                "damping_ratio",
                damping_ratio.len(),
                format!("one value or {n} values"),
            ));
        }
        let mut layers = Vec::with_capacity(n);
        for (i, m) in materials.iter().enumerate() {
            let t = if i + 1 < n {
                thicknesses_m[i]
            } else {
                f64::INFINITY
            };
            if i + 1 < n && !(t.is_finite() && t > 0.0) {
                return Err(LayeredError::input(
                    format!("thicknesses_m[{i}]"),
                    t,
                    "must be a finite number > 0",
                ));
            }
            for (name, v) in [("rho", m.rho), ("mu", m.mu), ("vs", m.vs), ("vp", m.vp)] {
                if !(v.is_finite() && v > 0.0) {
                    return Err(LayeredError::input(
                        format!("materials[{i}].{name}"),
                        v,
                        "must be a finite number > 0",
                    ));
                }
            }
            if !(m.lambda.is_finite() && m.lambda + 2.0 / 3.0 * m.mu > 0.0) {
                return Err(LayeredError::input(
                    format!("materials[{i}].lambda"),
                    m.lambda,
                    "bulk modulus must be > 0",
                ));
            }
            let xi = damping_ratio[if damping_ratio.len() == 1 { 0 } else { i }];
            if !(xi.is_finite() && (0.0..0.5).contains(&xi)) {
                return Err(LayeredError::input(
                    "damping_ratio",
                    xi,
                    "must be in [0, 0.5)",
                ));
            }
            layers.push(Layer {
                material: m.clone(),
                thickness_m: t,
                damping_ratio: xi,
            });
        }
        Ok(Self { layers, options })
    }

    /// A ground from `[[soil.layer]]` specs (surface down, last = half-space).
    pub fn from_layer_specs(
        specs: &[LayerSpec],
        damping_ratio: &[f64],
        options: ThinLayerOptions,
    ) -> Result<Self, LayeredError> {
        let mats = specs
            .iter()
            .enumerate()
            .map(|(i, l)| l.material(&format!("soil.layer[{i}]"), &format!("subgrade {}", i + 1)))
            .collect::<Result<Vec<_>, _>>()
            .map_err(|e| LayeredError::input(e.key, e.value, e.expected))?;
        let th: Vec<f64> = specs.iter().map(|l| l.thickness_m).collect();
        Self::new(&mats, &th, damping_ratio, options)
    }

    /// The options.
    pub fn options(&self) -> &ThinLayerOptions {
        &self.options
    }

    /// Smallest shear speed of the layers (m/s).
    pub fn min_shear_speed(&self) -> f64 {
        self.layers
            .iter()
            .map(|l| l.material.vs)
            .fold(f64::INFINITY, f64::min)
    }

    /// Shear speed of the half-space (m/s).
    pub fn half_space_shear_speed(&self) -> f64 {
        self.layers
            .last()
            .map(|l| l.material.vs)
            .unwrap_or(f64::NAN)
    }

    fn check_freq(freq_hz: f64) -> Result<f64, LayeredError> {
        if freq_hz.is_finite() && freq_hz > 0.0 {
            Ok(2.0 * PI * freq_hz)
        } else {
            Err(LayeredError::input(
                "freq_hz",
                freq_hz,
                "must be a finite number > 0",
            ))
        }
    }

    /// Number of thin sublayers (including the PML) used at `freq_hz`.
    pub fn sublayer_count(&self, freq_hz: f64) -> usize {
        sublayers(self, freq_hz).len()
    }

    /// The modal solution at one frequency (for many distances).
    pub fn response(&self, freq_hz: f64) -> Result<FrequencyResponse, LayeredError> {
        let w = Self::check_freq(freq_hz)?;
        let m = psv_modes(&sublayers(self, freq_hz), w)?;
        Ok(FrequencyResponse::from_modal(freq_hz, &m))
    }

    /// Rayleigh (P-SV) surface-wave modes at `freq_hz`, sorted by phase
    /// velocity (fundamental first). PML and leaky modes are excluded: a
    /// mode is kept when `Re k > 0`, `|Im k| < 0.2 Re k`, its phase velocity
    /// is below the half-space shear speed, and its amplitude in the lower
    /// half of the PML is below 30% of its maximum (PML modes live there).
    pub fn modes(&self, freq_hz: f64) -> Result<Vec<SurfaceWaveMode>, LayeredError> {
        let w = Self::check_freq(freq_hz)?;
        let m = psv_modes(&sublayers(self, freq_hz), w)?;
        let mut out: Vec<SurfaceWaveMode> = (0..m.k.len())
            .filter_map(|j| {
                let k = m.k[j];
                self.keep(k, m.pml_share[j], w).then(|| SurfaceWaveMode {
                    k,
                    phase_velocity_m_s: w / k.re,
                    attenuation_np_m: -k.im,
                    ellipticity: m.hv[j].norm(),
                })
            })
            .collect();
        out.sort_by(|a, b| a.phase_velocity_m_s.total_cmp(&b.phase_velocity_m_s));
        Ok(out)
    }

    /// Love (SH) modes at `freq_hz`, same selection and order as [`Self::modes`].
    pub fn love_modes(&self, freq_hz: f64) -> Result<Vec<SurfaceWaveMode>, LayeredError> {
        let w = Self::check_freq(freq_hz)?;
        let m = sh_modes(&sublayers(self, freq_hz), w)?;
        let mut out: Vec<SurfaceWaveMode> = m
            .into_iter()
            .filter(|&(k, share)| self.keep(k, share, w))
            .map(|(k, _)| SurfaceWaveMode {
                k,
                phase_velocity_m_s: w / k.re,
                attenuation_np_m: -k.im,
                ellipticity: f64::NAN,
            })
            .collect();
        out.sort_by(|a, b| a.phase_velocity_m_s.total_cmp(&b.phase_velocity_m_s));
        Ok(out)
    }

    fn keep(&self, k: Complex64, pml_share: f64, w: f64) -> bool {
        k.is_finite()
            && k.re > 0.0
            && -k.im < 0.2 * k.re
            && w / k.re < self.half_space_shear_speed()
            && w / k.re > 0.5 * self.min_shear_speed()
            && pml_share < 0.3
    }

    /// Rayleigh dispersion curves at the given frequencies (computed in
    /// parallel): curve `m` holds the m-th slowest mode at each frequency
    /// where at least m + 1 modes exist.
    pub fn dispersion(&self, freq_hz: &[f64]) -> Result<Vec<DispersionCurve>, LayeredError> {
        self.dispersion_of(freq_hz, WaveType::Rayleigh)
    }

    /// Dispersion curves of the given wave type.
    pub fn dispersion_of(
        &self,
        freq_hz: &[f64],
        wave: WaveType,
    ) -> Result<Vec<DispersionCurve>, LayeredError> {
        let per_f: Vec<Vec<SurfaceWaveMode>> = freq_hz
            .par_iter()
            .map(|&f| match wave {
                WaveType::Rayleigh => self.modes(f),
                WaveType::Love => self.love_modes(f),
            })
            .collect::<Result<_, _>>()?;
        let n_modes = per_f.iter().map(Vec::len).max().unwrap_or(0);
        let mut curves: Vec<DispersionCurve> = (0..n_modes)
            .map(|mode| DispersionCurve {
                mode,
                freq_hz: Vec::new(),
                phase_velocity_m_s: Vec::new(),
            })
            .collect();
        for (f, modes) in freq_hz.iter().zip(&per_f) {
            for (m, mode) in modes.iter().enumerate() {
                curves[m].freq_hz.push(*f);
                curves[m].phase_velocity_m_s.push(mode.phase_velocity_m_s);
            }
        }
        Ok(curves)
    }

    /// Vertical surface displacement (m per N, z up) at distances `r_m`
    /// from a unit vertical point load pushing down, at `freq_hz`.
    pub fn surface_green_vertical(
        &self,
        freq_hz: f64,
        r_m: &[f64],
    ) -> Result<Vec<Complex64>, LayeredError> {
        let resp = self.response(freq_hz)?;
        Ok(r_m.iter().map(|&r| resp.at(r).uz).collect())
    }

    /// Vertical and radial surface displacement per unit vertical load.
    pub fn surface_green(
        &self,
        freq_hz: f64,
        r_m: &[f64],
    ) -> Result<Vec<SurfaceGreen>, LayeredError> {
        let resp = self.response(freq_hz)?;
        Ok(r_m.iter().map(|&r| resp.at(r)).collect())
    }
}
