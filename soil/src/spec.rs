//! The scenario's `[soil]` table ([`SoilSpec`]), receivers ([`ReceiverSpec`]) and
//! their validation.
//!
//! Every key carries its unit in its name (`_m`, `_hz`, `_s`, `_mpa`,
//! `_kg_m3`, `_m_s`). Errors name the key path (`soil.layer[2].poisson`), the
//! offending value and the allowed range.

use serde::{Deserialize, Serialize};
use thiserror::Error;

/// A validation error on the `[soil]` table or a receiver.
#[derive(Debug, Clone, PartialEq, Error)]
#[error("{key} = {value}: {expected}")]
pub struct SpecError {
    /// Key path, e.g. `soil.layer[2].poisson`.
    pub key: String,
    /// The offending value, as written.
    pub value: String,
    /// What is allowed.
    pub expected: String,
}

impl SpecError {
    pub(crate) fn new(
        key: impl Into<String>,
        value: impl ToString,
        expected: impl Into<String>,
    ) -> Self {
        Self {
            key: key.into(),
            value: value.to_string(),
            expected: expected.into(),
        }
    }
}

/// Whole domain or half of it with the symmetry plane x = 0.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Domain {
    /// x from 0 to `x_extent_m`; the plane x = 0 (road centre line) is a
    /// symmetry plane (vx = 0 on it).
    #[default]
    Half,
    /// x from `-x_extent_m` to `x_extent_m`.
    Full,
}

/// Bottom boundary condition.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Bottom {
    /// Absorbing (the kind chosen by `absorbing`).
    #[default]
    Absorbing,
    /// Rigid base (the paper's choice): all velocities zero at the bottom row.
    Rigid,
}

/// Kind of absorbing boundary on the lateral faces (and the bottom when
/// `bottom = "absorbing"`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Absorbing {
    /// Convolutional PML (Komatitsch & Martin 2007), `pml_cells` cells thick,
    /// added outside the physical extent, with multiaxial damping
    /// (`pml_multiaxial_ratio`) that keeps it stable on layered ground.
    #[default]
    Pml,
    /// Lysmer-Kuhlemeyer viscous dashpots on the outermost nodes (the paper's
    /// choice; exact only at normal incidence).
    Dashpot,
}

/// Lateral (x-far and y) faces.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Lateral {
    /// Absorbing, of the kind chosen by `absorbing`.
    #[default]
    Absorbing,
    /// Rigid (velocities zero on the outermost nodes); for checks.
    Rigid,
}

/// Which engine computes the ground (`[soil] engine`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum Engine {
    /// The 3D finite-difference grid ([`crate::Simulation`]): the pavement
    /// strip of finite width, boundaries, two-way coupling.
    #[default]
    Fd,
    /// The thin-layer engine ([`crate::layered::LayeredEngine`]):
    /// horizontally layered ground on a half-space, the pavement layers
    /// spread across the whole surface, one-way coupling only, surface
    /// receivers only.
    Layered,
}

impl Engine {
    /// The name used in scenario and result files (`fd`, `layered`).
    pub fn as_str(self) -> &'static str {
        match self {
            Engine::Fd => "fd",
            Engine::Layered => "layered",
        }
    }
}

/// Damping model kind.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum DampingKind {
    /// No material damping.
    #[default]
    None,
    /// Rayleigh damping with the ratio `ratio` held at `f1_hz` and `f2_hz`.
    Rayleigh,
    /// `"constant-q"`: the same damping ratio `ratio` (Q = 1 / (2 ratio), for
    /// P and S waves alike) held approximately constant over the band
    /// `f1_hz..f2_hz` by `mechanisms` standard linear solids (generalised
    /// Maxwell body, memory variables; Emmerich & Korn 1987, Robertsson,
    /// Blanch & Symes 1994), fitted to constant Q by least squares. The given
    /// wave speeds are the phase speeds at the band centre sqrt(f1 f2). The
    /// stable step shrinks only by sqrt(relaxed / unrelaxed modulus), a few
    /// per cent ([`crate::Plan::damping_dt_factor`]). By default the memory
    /// variables are coarse grained (one mechanism per cell, 6 f32 fields in
    /// all, [`crate::coarse`]); `memory = "full"` puts every mechanism in
    /// every cell (6 fields per mechanism, [`crate::Plan::memory_bytes`]).
    #[serde(rename = "constant-q")]
    ConstantQ,
}

/// `[soil.damping]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct DampingSpec {
    /// `"rayleigh"`, `"constant-q"` or `"none"`.
    pub kind: DampingKind,
    /// Damping ratio (dimensionless, e.g. 0.03): Rayleigh in [0, 0.5),
    /// constant Q in (0, 0.5) (Q = 1 / (2 ratio)).
    #[serde(default)]
    pub ratio: Option<f64>,
    /// First frequency where the ratio is held (Hz).
    #[serde(default)]
    pub f1_hz: Option<f64>,
    /// Second frequency where the ratio is held (Hz), > `f1_hz`.
    #[serde(default)]
    pub f2_hz: Option<f64>,
    /// Relaxation mechanisms of `"constant-q"` (1 to 5, default 3; not
    /// with `memory = "coarse-grained"`, which always has 4).
    #[serde(default)]
    pub mechanisms: Option<usize>,
    /// Memory variables of `"constant-q"`: `"coarse-grained"` (the default:
    /// Day & Bradley 2001, one mechanism per cell, 4 spread over each 2x2x2
    /// cube, 6 f32 fields in all; see [`crate::coarse`]) or `"full"` (every
    /// cell carries all `mechanisms`, 6 fields each; the default when
    /// `mechanisms` is given). Kept as text so
    /// that an unknown value is a [`SpecError`] naming the key.
    #[serde(default)]
    pub memory: Option<String>,
}

/// Storage of the constant-Q memory variables (`soil.damping.memory`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize)]
pub enum QMemory {
    /// Every mechanism in every cell.
    Full,
    /// One mechanism per cell, chosen by the cell's parity (Day & Bradley).
    #[default]
    CoarseGrained,
}

impl DampingSpec {
    /// The memory layout of constant Q, validating `memory`: coarse grained
    /// unless `memory = "full"`, or `mechanisms` is given without `memory`
    /// (a mechanism count is the full model's key).
    pub fn q_memory(&self) -> Result<QMemory, SpecError> {
        match self.memory.as_deref() {
            None if self.mechanisms.is_some() => Ok(QMemory::Full),
            None => Ok(QMemory::CoarseGrained),
            Some("full") => Ok(QMemory::Full),
            Some("coarse-grained") => Ok(QMemory::CoarseGrained),
            Some(other) => Err(SpecError::new(
                "soil.damping.memory",
                format!("\"{other}\""),
                "must be \"full\" or \"coarse-grained\"",
            )),
        }
    }
}

/// How the FD grid is laid out in depth (`[soil.grid]`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum GridKind {
    /// One grid at `h_m` from the surface to the bottom, at one time step
    /// unless `time_stepping = "local"` is asked for (the reference).
    Uniform,
    /// The blocks listed in `[[soil.grid.block]]`.
    Blocks,
    /// Blocks chosen from the layers (the default): each deeper block twice
    /// as coarse wherever every layer below keeps at least the top block's
    /// points per shear wavelength at `f_max_hz`
    /// (`soil/src/fd/layout.rs`).
    #[default]
    Auto,
}

/// One deeper grid block (`[[soil.grid.block]]`): from `top_m` down to the
/// next block (or the bottom), with a spacing `factor` times that of the
/// block above.
#[derive(Debug, Clone, Copy, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct BlockSpec {
    /// Depth of the block's top (m), a multiple of the spacing above. Keep
    /// the block's first two cells inside one layer, as `kind = "auto"`
    /// does: an interface with a layer boundary there can blow up (on the
    /// pavement's horizontal layers, a 0.125 m top block over a 0.25 m
    /// block from 0.75 m, with the loam boundary at 1.1 m, did after 1.1 s;
    /// soil/PERFORMANCE.md).
    pub top_m: f64,
    /// Spacing ratio to the block above: 2 or 3.
    pub factor: usize,
}

/// How the FD grid advances in time (`[soil.grid] time_stepping`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Deserialize, Serialize)]
#[serde(rename_all = "lowercase")]
pub enum TimeStepping {
    /// One time step for every cell, set by the fastest wave anywhere (the
    /// reference).
    Global,
    /// Each part of the grid at its own step (the default where the ground
    /// allows it, except on the uniform grid, [`SoilSpec::time_stepping`]):
    /// the pavement strip with a smaller step inside each step of the rest
    /// of the ground (`soil/src/fd/local.rs`), and the deeper blocks an odd
    /// number of steps per step of the top block where that costs fewer
    /// cell updates (`soil/src/fd/multirate.rs`).
    #[default]
    Local,
}

/// `[soil.grid]`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct GridSpec {
    /// `"auto"` (default), `"blocks"` or `"uniform"`.
    #[serde(default)]
    pub kind: GridKind,
    /// The deeper blocks of `kind = "blocks"`, top down.
    #[serde(default, rename = "block", skip_serializing_if = "Vec::is_empty")]
    pub blocks: Vec<BlockSpec>,
    /// `"local"` or `"global"`; when not given, global on `kind =
    /// "uniform"` and local elsewhere wherever the ground allows it
    /// ([`SoilSpec::time_stepping`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub time_stepping: Option<TimeStepping>,
}

impl GridSpec {
    /// The reference grid: one spacing from the surface to the bottom, one
    /// time step for every cell (`kind = "uniform"`, `time_stepping =
    /// "global"`, which `kind = "uniform"` also means without it).
    pub fn uniform() -> Self {
        GridSpec {
            kind: GridKind::Uniform,
            blocks: vec![],
            time_stepping: Some(TimeStepping::Global),
        }
    }

    /// Whether this is the default grid (`kind = "auto"`, the time stepping
    /// not given).
    pub fn is_default(&self) -> bool {
        *self == GridSpec::default()
    }

    /// The reference grid of [`GridSpec::uniform`], `time_stepping` given
    /// as `"global"` or not given.
    pub fn is_uniform(&self) -> bool {
        self.kind == GridKind::Uniform
            && self.blocks.is_empty()
            && self.time_stepping != Some(TimeStepping::Local)
    }
}

/// One horizontal layer: either (`e_mpa`, `poisson`) or (`vp_m_s`, `vs_m_s`),
/// plus `density_kg_m3`.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct LayerSpec {
    /// Optional name used in reports.
    #[serde(default)]
    pub name: Option<String>,
    /// Thickness (m). The last subgrade layer extends to the bottom whatever
    /// its thickness.
    pub thickness_m: f64,
    /// Young's modulus (MPa).
    #[serde(default)]
    pub e_mpa: Option<f64>,
    /// Poisson ratio, in (-1, 0.5).
    #[serde(default)]
    pub poisson: Option<f64>,
    /// P-wave speed (m/s), alternative to `e_mpa`/`poisson`.
    #[serde(default)]
    pub vp_m_s: Option<f64>,
    /// S-wave speed (m/s), alternative to `e_mpa`/`poisson`.
    #[serde(default)]
    pub vs_m_s: Option<f64>,
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
}

/// `[soil.pavement]`: a block of layers under the road, centred on x = 0.
#[derive(Debug, Clone, PartialEq, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct PavementSpec {
    /// Total road width (m), centred on x = 0.
    pub width_m: f64,
    /// Pavement layers from the surface down (`[[soil.pavement.layer]]`).
    #[serde(rename = "layer")]
    pub layers: Vec<LayerSpec>,
}

/// The scenario's `[soil]` table.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct SoilSpec {
    /// `"fd"` (default, finite differences) or `"layered"` (thin-layer
    /// Green's functions; see [`Engine`]).
    #[serde(default)]
    pub engine: Engine,
    /// Grid spacing (m), cubic cells.
    pub h_m: f64,
    /// Spatial order of the staggered differences: 2 or 4 (default 4).
    #[serde(default = "d_order")]
    pub order: u32,
    /// `"half"` (default, symmetry plane x = 0) or `"full"`.
    #[serde(default)]
    pub domain: Domain,
    /// Distance from the road centre line to the lateral boundary (m); the
    /// absorbing layer is added outside.
    pub x_extent_m: f64,
    /// Start of the physical domain along the road (m).
    pub y_min_m: f64,
    /// End of the physical domain along the road (m).
    pub y_max_m: f64,
    /// Depth of the physical domain (m); a PML base is added below.
    pub depth_m: f64,
    /// Highest frequency to resolve (Hz).
    pub f_max_hz: f64,
    /// Safety factor on the CFL limit, in (0, 1] (default 0.9).
    #[serde(default = "d_cfl")]
    pub cfl_safety: f64,
    /// `"absorbing"` (default) or `"rigid"`.
    #[serde(default)]
    pub bottom: Bottom,
    /// `"pml"` (default) or `"dashpot"`.
    #[serde(default)]
    pub absorbing: Absorbing,
    /// `"absorbing"` (default) or `"rigid"` lateral faces.
    #[serde(default)]
    pub lateral: Lateral,
    /// Periodic in x (full domain only; laterally uniform test columns).
    #[serde(default)]
    pub periodic_x: bool,
    /// Periodic in y (laterally uniform / line-load test models).
    #[serde(default)]
    pub periodic_y: bool,
    /// PML thickness in cells (default 12).
    #[serde(default = "d_pml")]
    pub pml_cells: usize,
    /// PML target reflection coefficient (default 1e-3).
    #[serde(default = "d_pml_r")]
    pub pml_reflection: f64,
    /// Frequency f0 of the CPML alpha_max = pi f0 (Hz, default f_max/2).
    #[serde(default)]
    pub pml_f0_hz: Option<f64>,
    /// Ratio p of the velocity damping p d0 rho^4 added inside the CPML
    /// (rho the depth into the layer over its thickness, d0 the CPML's
    /// largest damping; default 0.1, 0 the classical CPML, [0, 1]): a
    /// multiaxial PML in the sense of Meza-Fajardo and Papageorgiou 2008,
    /// damping the motion parallel to the layer too. The classical CPML has
    /// exponentially growing modes on this kind of ground: measured, a stiff
    /// asphalt layer over soft soil blew up in the corner of two lateral
    /// layers, and a stiff layer starting inside the bottom layer blew up
    /// along that interface, within 0.3 s. The damping stops them, at the
    /// price of a small reflection (see `tests::pml_stability`).
    #[serde(default = "d_pml_mpml")]
    pub pml_multiaxial_ratio: f64,
    /// `[soil.damping]` (default none).
    #[serde(default)]
    pub damping: DampingSpec,
    /// `[soil.grid]`: blocks coarsening with depth, chosen from the layers
    /// (default), listed, or the uniform reference grid. Not written when
    /// it is the default.
    #[serde(default, skip_serializing_if = "GridSpec::is_default")]
    pub grid: GridSpec,
    /// `[[soil.layer]]`: subgrade layers from the surface down; the last one
    /// extends to the bottom.
    #[serde(rename = "layer")]
    pub layers: Vec<LayerSpec>,
    /// `[soil.pavement]` (optional).
    #[serde(default)]
    pub pavement: Option<PavementSpec>,
    /// Wheel footprint across the road (m, default 0.3).
    #[serde(default = "d_fp")]
    pub footprint_x_m: f64,
    /// Wheel footprint along the road (m, default 0.3).
    #[serde(default = "d_fp")]
    pub footprint_y_m: f64,
    /// Receiver output interval (s, default 0.0005; rounded to a whole number
    /// of time steps, at least one).
    #[serde(default = "d_out")]
    pub output_interval_s: f64,
    /// Accept a grid below the scheme's minimum points per wavelength.
    #[serde(default)]
    pub allow_under_resolved: bool,
    /// Blow-up check every this many steps (default 50).
    #[serde(default = "d_blow_steps")]
    pub blowup_check_steps: usize,
    /// Velocity norm (m/s, L2 over the grid nodes) above which the run is
    /// declared unbounded (default 100).
    #[serde(default = "d_blow_v")]
    pub blowup_velocity_m_s: f64,
}

fn d_order() -> u32 {
    4
}
fn d_cfl() -> f64 {
    0.9
}
fn d_pml() -> usize {
    12
}
fn d_pml_r() -> f64 {
    1e-3
}
/// Default multiaxial ratio of the CPML (see `pml_multiaxial_ratio`).
fn d_pml_mpml() -> f64 {
    0.1
}
fn d_fp() -> f64 {
    0.3
}
fn d_out() -> f64 {
    0.0005
}
fn d_blow_steps() -> usize {
    50
}
fn d_blow_v() -> f64 {
    100.0
}

/// A receiver: a surface or buried point where vx, vy, vz are recorded.
#[derive(Debug, Clone, PartialEq, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct ReceiverSpec {
    /// Name used in the output.
    pub name: String,
    /// Distance from the road centre line (m).
    pub x_m: f64,
    /// Position along the road (m).
    pub y_m: f64,
    /// Depth below the surface (m, 0 = surface).
    #[serde(default)]
    pub depth_m: f64,
}

/// Elastic constants of one layer after conversion.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Material {
    /// Layer name.
    pub name: String,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Lame lambda (Pa).
    pub lambda: f64,
    /// Shear modulus (Pa).
    pub mu: f64,
    /// P speed (m/s).
    pub vp: f64,
    /// S speed (m/s).
    pub vs: f64,
}

fn finite_pos(key: &str, v: f64) -> Result<(), SpecError> {
    if v.is_finite() && v > 0.0 {
        Ok(())
    } else {
        Err(SpecError::new(key, v, "must be a finite number > 0"))
    }
}

impl LayerSpec {
    /// Convert to elastic constants, validating; `key` is the key path prefix.
    pub fn material(&self, key: &str, default_name: &str) -> Result<Material, SpecError> {
        finite_pos(&format!("{key}.thickness_m"), self.thickness_m)?;
        finite_pos(&format!("{key}.density_kg_m3"), self.density_kg_m3)?;
        let rho = self.density_kg_m3;
        let name = self
            .name
            .clone()
            .unwrap_or_else(|| default_name.to_string());
        let (lambda, mu) = match (self.e_mpa, self.poisson, self.vp_m_s, self.vs_m_s) {
            (Some(e), Some(nu), None, None) => {
                finite_pos(&format!("{key}.e_mpa"), e)?;
                if !(nu.is_finite() && nu > -1.0 && nu < 0.5) {
                    return Err(SpecError::new(
                        format!("{key}.poisson"),
                        nu,
                        "must be in (-1, 0.5)",
                    ));
                }
                let e = e * 1e6;
                (
                    e * nu / ((1.0 + nu) * (1.0 - 2.0 * nu)),
                    e / (2.0 * (1.0 + nu)),
                )
            }
            (None, None, Some(vp), Some(vs)) => {
                finite_pos(&format!("{key}.vs_m_s"), vs)?;
                finite_pos(&format!("{key}.vp_m_s"), vp)?;
                let min_vp = vs * (4.0f64 / 3.0).sqrt();
                if vp <= min_vp {
                    return Err(SpecError::new(
                        format!("{key}.vp_m_s"),
                        vp,
                        format!(
                            "must exceed sqrt(4/3) vs = {min_vp:.3} m/s (positive bulk modulus)"
                        ),
                    ));
                }
                let mu = rho * vs * vs;
                (rho * vp * vp - 2.0 * mu, mu)
            }
            _ => {
                return Err(SpecError::new(
                    key.to_string(),
                    format!(
                        "e_mpa={:?}, poisson={:?}, vp_m_s={:?}, vs_m_s={:?}",
                        self.e_mpa, self.poisson, self.vp_m_s, self.vs_m_s
                    ),
                    "give exactly one of (e_mpa, poisson) or (vp_m_s, vs_m_s)",
                ));
            }
        };
        Ok(Material {
            name,
            rho,
            lambda,
            mu,
            vp: ((lambda + 2.0 * mu) / rho).sqrt(),
            vs: (mu / rho).sqrt(),
        })
    }
}

impl SoilSpec {
    /// The time stepping asked for, or, when `[soil.grid] time_stepping` is
    /// not given, global on `kind = "uniform"` (the reference grid: one grid
    /// at one step) and otherwise local wherever the rest of the spec allows
    /// it: no
    /// Rayleigh damping (its terms are tied to one step), no periodic x, and
    /// absorbing (PML) lateral faces, which the pavement's own region needs.
    /// Where the pavement's region does not fit the top block, a model built
    /// from the default keeps the deeper blocks' own step and steps the
    /// pavement with the rest of the top block
    /// ([`crate::Plan::region_not_carried`], a warning of `roadvib check`).
    pub fn time_stepping(&self) -> TimeStepping {
        match self.grid.time_stepping {
            Some(t) => t,
            None if self.grid.kind == GridKind::Uniform => TimeStepping::Global,
            None if self.damping.kind != DampingKind::Rayleigh
                && !self.periodic_x
                && self.lateral == Lateral::Absorbing
                && self.absorbing == Absorbing::Pml =>
            {
                TimeStepping::Local
            }
            None => TimeStepping::Global,
        }
    }

    /// Subgrade materials, validated.
    pub fn subgrade(&self) -> Result<Vec<Material>, SpecError> {
        if self.layers.is_empty() {
            return Err(SpecError::new(
                "soil.layer",
                "[]",
                "at least one [[soil.layer]]",
            ));
        }
        self.layers
            .iter()
            .enumerate()
            .map(|(i, l)| l.material(&format!("soil.layer[{i}]"), &format!("subgrade {}", i + 1)))
            .collect()
    }

    /// Pavement materials, validated (empty without pavement).
    pub fn pavement_materials(&self) -> Result<Vec<Material>, SpecError> {
        let Some(p) = &self.pavement else {
            return Ok(vec![]);
        };
        if p.layers.is_empty() {
            return Err(SpecError::new(
                "soil.pavement.layer",
                "[]",
                "at least one [[soil.pavement.layer]]",
            ));
        }
        p.layers
            .iter()
            .enumerate()
            .map(|(i, l)| {
                l.material(
                    &format!("soil.pavement.layer[{i}]"),
                    &format!("pavement {}", i + 1),
                )
            })
            .collect()
    }

    /// Rayleigh coefficients (alpha 1/s, beta s); zero without damping.
    pub fn rayleigh_coefficients(&self) -> (f64, f64) {
        match self.damping.kind {
            DampingKind::None | DampingKind::ConstantQ => (0.0, 0.0),
            DampingKind::Rayleigh => {
                let xi = self.damping.ratio.unwrap_or(0.0);
                let w1 = 2.0 * std::f64::consts::PI * self.damping.f1_hz.unwrap_or(1.0);
                let w2 = 2.0 * std::f64::consts::PI * self.damping.f2_hz.unwrap_or(2.0);
                (2.0 * xi * w1 * w2 / (w1 + w2), 2.0 * xi / (w1 + w2))
            }
        }
    }

    /// Validate every key; the first error found is returned.
    pub fn validate(&self) -> Result<(), SpecError> {
        self.validate_extent()?;
        self.validate_absorbing()?;
        self.validate_time_stepping()?;
        self.validate_damping()?;
        self.subgrade()?;
        self.pavement_materials()?;
        self.validate_footprint()?;
        self.validate_output_and_blowup()
    }

    /// The grid spacing, scheme order, extents (m), band (Hz) and CFL safety.
    fn validate_extent(&self) -> Result<(), SpecError> {
        finite_pos("soil.h_m", self.h_m)?;
        if self.order != 2 && self.order != 4 {
            return Err(SpecError::new("soil.order", self.order, "must be 2 or 4"));
        }
        finite_pos("soil.x_extent_m", self.x_extent_m)?;
        finite_pos("soil.depth_m", self.depth_m)?;
        finite_pos("soil.f_max_hz", self.f_max_hz)?;
        if !self.y_min_m.is_finite() {
            return Err(SpecError::new(
                "soil.y_min_m",
                self.y_min_m,
                "must be finite",
            ));
        }
        if !(self.y_max_m.is_finite() && self.y_max_m > self.y_min_m) {
            return Err(SpecError::new(
                "soil.y_max_m",
                self.y_max_m,
                format!("must be > soil.y_min_m = {}", self.y_min_m),
            ));
        }
        for (key, v) in [
            ("soil.x_extent_m", self.x_extent_m),
            ("soil.depth_m", self.depth_m),
        ] {
            if v < 2.0 * self.h_m {
                return Err(SpecError::new(
                    key,
                    v,
                    format!("must be at least 2 h = {} m", 2.0 * self.h_m),
                ));
            }
        }
        if self.y_max_m - self.y_min_m < 2.0 * self.h_m {
            return Err(SpecError::new(
                "soil.y_max_m",
                self.y_max_m,
                "y_max_m - y_min_m must be at least 2 h",
            ));
        }
        if !(self.cfl_safety > 0.0 && self.cfl_safety <= 1.0) {
            return Err(SpecError::new(
                "soil.cfl_safety",
                self.cfl_safety,
                "must be in (0, 1]",
            ));
        }
        Ok(())
    }

    /// The PML's cells, reflection, multiaxial ratio and f0 (Hz), and the
    /// periodic x faces' domain.
    fn validate_absorbing(&self) -> Result<(), SpecError> {
        let uses_pml = self.absorbing == Absorbing::Pml
            && ((self.lateral == Lateral::Absorbing && !(self.periodic_x && self.periodic_y))
                || self.bottom == Bottom::Absorbing);
        if uses_pml && !(4..=100).contains(&self.pml_cells) {
            return Err(SpecError::new(
                "soil.pml_cells",
                self.pml_cells,
                "must be in [4, 100]",
            ));
        }
        if !(self.pml_reflection > 0.0 && self.pml_reflection < 1.0) {
            return Err(SpecError::new(
                "soil.pml_reflection",
                self.pml_reflection,
                "must be in (0, 1)",
            ));
        }
        if !(0.0..=1.0).contains(&self.pml_multiaxial_ratio) {
            return Err(SpecError::new(
                "soil.pml_multiaxial_ratio",
                self.pml_multiaxial_ratio,
                "must be in [0, 1]",
            ));
        }
        if let Some(f0) = self.pml_f0_hz
            && !(f0.is_finite() && f0 >= 0.0)
        {
            return Err(SpecError::new("soil.pml_f0_hz", f0, "must be >= 0"));
        }
        if self.periodic_x && self.domain != Domain::Full {
            return Err(SpecError::new(
                "soil.periodic_x",
                true,
                "needs domain = \"full\"",
            ));
        }
        Ok(())
    }

    /// An explicit `time_stepping = "local"` against the damping and the
    /// faces it cannot run with.
    fn validate_time_stepping(&self) -> Result<(), SpecError> {
        if self.grid.time_stepping != Some(TimeStepping::Local) {
            return Ok(());
        }
        if self.damping.kind == DampingKind::Rayleigh {
            return Err(SpecError::new(
                "soil.grid.time_stepping",
                "\"local\"",
                "needs soil.damping.kind = \"none\" or \"constant-q\" (Rayleigh's terms are tied to one time step)",
            ));
        }
        if self.periodic_x {
            return Err(SpecError::new(
                "soil.grid.time_stepping",
                "\"local\"",
                "needs soil.periodic_x = false",
            ));
        }
        if self.lateral == Lateral::Rigid {
            // the region's own block has no rigid faces either
            return Err(SpecError::new(
                "soil.grid.time_stepping",
                "\"local\"",
                "needs soil.lateral = \"absorbing\"",
            ));
        }
        if self.absorbing == Absorbing::Dashpot {
            // the pavement region's own block has no dashpot faces: it
            // would reflect where the road meets the ends of the model
            return Err(SpecError::new(
                "soil.grid.time_stepping",
                "\"local\"",
                "needs soil.absorbing = \"pml\"",
            ));
        }
        Ok(())
    }

    /// `[soil.damping]`: the ratio and band of a damping kind, then the
    /// constant-Q memory and mechanisms.
    fn validate_damping(&self) -> Result<(), SpecError> {
        let d = &self.damping;
        let kind = match d.kind {
            DampingKind::None => None,
            DampingKind::Rayleigh => Some("rayleigh"),
            DampingKind::ConstantQ => Some("constant-q"),
        };
        if let Some(kind) = kind {
            self.validate_damping_band(kind)?;
        }
        self.validate_damping_memory()
    }

    /// The damping ratio and its band f1..f2 (Hz), all required for `kind`.
    fn validate_damping_band(&self, kind: &str) -> Result<(), SpecError> {
        let d = &self.damping;
        let need = |key: &str, v: Option<f64>| {
            v.ok_or_else(|| {
                SpecError::new(
                    format!("soil.damping.{key}"),
                    "missing",
                    format!("required for kind = \"{kind}\""),
                )
            })
        };
        let xi = need("ratio", d.ratio)?;
        if d.kind == DampingKind::ConstantQ {
            if !(xi.is_finite() && xi > 0.0 && xi < 0.5) {
                return Err(SpecError::new(
                    "soil.damping.ratio",
                    xi,
                    "must be in (0, 0.5) (Q = 1 / (2 ratio) > 1)",
                ));
            }
        } else if !(xi.is_finite() && (0.0..0.5).contains(&xi)) {
            return Err(SpecError::new(
                "soil.damping.ratio",
                xi,
                "must be in [0, 0.5)",
            ));
        }
        let f1 = need("f1_hz", d.f1_hz)?;
        let f2 = need("f2_hz", d.f2_hz)?;
        finite_pos("soil.damping.f1_hz", f1)?;
        if !(f2.is_finite() && f2 > f1) {
            return Err(SpecError::new(
                "soil.damping.f2_hz",
                f2,
                format!("must be > soil.damping.f1_hz = {f1}"),
            ));
        }
        Ok(())
    }

    /// `memory` and `mechanisms`, which only constant-Q damping takes.
    fn validate_damping_memory(&self) -> Result<(), SpecError> {
        let d = &self.damping;
        let memory = d.q_memory()?;
        if d.memory.is_some() && d.kind != DampingKind::ConstantQ {
            return Err(SpecError::new(
                "soil.damping.memory",
                format!("\"{}\"", d.memory.as_deref().unwrap_or_default()),
                "only for kind = \"constant-q\"",
            ));
        }
        if let Some(m) = d.mechanisms {
            if memory == QMemory::CoarseGrained {
                return Err(SpecError::new(
                    "soil.damping.mechanisms",
                    m,
                    "must be left out with memory = \"coarse-grained\" (always 4 mechanisms, two cells each of every 2x2x2 cube)",
                ));
            }
            if d.kind != DampingKind::ConstantQ {
                return Err(SpecError::new(
                    "soil.damping.mechanisms",
                    m,
                    "only for kind = \"constant-q\"",
                ));
            }
            if !(1..=5).contains(&m) {
                return Err(SpecError::new(
                    "soil.damping.mechanisms",
                    m,
                    "must be in [1, 5]",
                ));
            }
        }
        Ok(())
    }

    /// The tyre footprint (m) against the pavement's width and the domain,
    /// and the pavement's width (m) against the domain.
    fn validate_footprint(&self) -> Result<(), SpecError> {
        finite_pos("soil.footprint_x_m", self.footprint_x_m)?;
        finite_pos("soil.footprint_y_m", self.footprint_y_m)?;
        if let Some(p) = &self.pavement {
            finite_pos("soil.pavement.width_m", p.width_m)?;
            let max_w = 2.0 * self.x_extent_m;
            if p.width_m > max_w {
                return Err(SpecError::new(
                    "soil.pavement.width_m",
                    p.width_m,
                    format!("must be <= 2 x_extent_m = {max_w} m"),
                ));
            }
            if self.footprint_x_m > p.width_m {
                return Err(SpecError::new(
                    "soil.footprint_x_m",
                    self.footprint_x_m,
                    format!("must be <= soil.pavement.width_m = {} m", p.width_m),
                ));
            }
        }
        let xspan = match self.domain {
            Domain::Half => self.x_extent_m,
            Domain::Full => 2.0 * self.x_extent_m,
        };
        if self.footprint_x_m > xspan {
            return Err(SpecError::new(
                "soil.footprint_x_m",
                self.footprint_x_m,
                format!("must be <= the domain width {xspan} m"),
            ));
        }
        if self.footprint_y_m > self.y_max_m - self.y_min_m {
            return Err(SpecError::new(
                "soil.footprint_y_m",
                self.footprint_y_m,
                format!(
                    "must be <= y_max_m - y_min_m = {} m",
                    self.y_max_m - self.y_min_m
                ),
            ));
        }
        Ok(())
    }

    /// The output interval (s) and the blow-up check's period (steps) and
    /// velocity (m/s).
    fn validate_output_and_blowup(&self) -> Result<(), SpecError> {
        finite_pos("soil.output_interval_s", self.output_interval_s)?;
        if self.blowup_check_steps == 0 {
            return Err(SpecError::new("soil.blowup_check_steps", 0, "must be >= 1"));
        }
        finite_pos("soil.blowup_velocity_m_s", self.blowup_velocity_m_s)?;
        Ok(())
    }
}

/// Validate receivers against the physical domain of a (valid) spec.
pub fn validate_receivers(spec: &SoilSpec, receivers: &[ReceiverSpec]) -> Result<(), SpecError> {
    let (xlo, xhi) = match spec.domain {
        Domain::Half => (0.0, spec.x_extent_m),
        Domain::Full => (-spec.x_extent_m, spec.x_extent_m),
    };
    for (i, r) in receivers.iter().enumerate() {
        let p = format!("receiver[{i}] ({})", r.name);
        if !(r.x_m.is_finite() && r.x_m >= xlo && r.x_m <= xhi) {
            return Err(SpecError::new(
                format!("{p}.x_m"),
                r.x_m,
                format!("must be in [{xlo}, {xhi}] m (physical domain)"),
            ));
        }
        if !(r.y_m.is_finite() && r.y_m >= spec.y_min_m && r.y_m <= spec.y_max_m) {
            return Err(SpecError::new(
                format!("{p}.y_m"),
                r.y_m,
                format!("must be in [{}, {}] m", spec.y_min_m, spec.y_max_m),
            ));
        }
        if !(r.depth_m.is_finite() && r.depth_m >= 0.0 && r.depth_m <= spec.depth_m) {
            return Err(SpecError::new(
                format!("{p}.depth_m"),
                r.depth_m,
                format!("must be in [0, {}] m", spec.depth_m),
            ));
        }
    }
    Ok(())
}
