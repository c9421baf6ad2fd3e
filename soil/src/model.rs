//! Grid geometry, effective-medium material sampling and the cheap [`Plan`].
//!
//! # Staggering (internal grid axes: x, y, depth d positive DOWN)
//!
//! Field positions in units of h (offset 0 = "integer" node, 1/2 = "half"):
//!
//! | field | x | y | depth |
//! |---|---|---|---|
//! | sxx, syy, szz | 1/2 | 0 | 0 |
//! | vx | 0 | 0 | 0 |
//! | vy | 1/2 | 1/2 | 0 |
//! | vz | 1/2 | 0 | 1/2 |
//! | sxy | 0 | 1/2 | 0 |
//! | sxz | 0 | 0 | 1/2 |
//! | syz | 1/2 | 1/2 | 1/2 |
//!
//! The free surface is the plane of the normal stresses, depth index k = 0.
//! In the half domain the symmetry plane x = 0 passes through the vx nodes
//! with i = 0 (vx = 0 there). The material is y-invariant (horizontal layers
//! and a pavement block along the road), so it is stored as 2D (x, depth)
//! arrays: the kernels read a cache-resident row per (depth, x) row.

use serde::Serialize;

use crate::BuildError;
use crate::coarse;
use crate::fd::local::RegionPlan;
use crate::medium::{self, Effective};
use crate::spec::{
    Absorbing, Bottom, DampingKind, Domain, Lateral, Material, QMemory, SoilSpec, SpecError,
    TimeStepping,
};

/// Halo width (cells) around every field array.
pub(crate) const HALO: usize = 2;

/// Number of sub-samples per axis per cell for the effective-medium average.
const SUBSAMPLES: usize = 8;

/// Grid geometry.
#[derive(Debug, Clone, Serialize)]
pub(crate) struct Geometry {
    /// Grid spacing (m).
    pub h: f64,
    /// Depth of row k = 0 (m): 0 for the top block, the block's top below.
    pub z0: f64,
    /// Row k = 0 is the free surface (the top block); otherwise the block's
    /// top ghost rows are filled from the block above.
    pub free_surface: bool,
    pub nx: usize,
    pub ny: usize,
    pub nz: usize,
    /// x of integer node i = 0 (m).
    pub x0: f64,
    /// y of integer node j = 0 (m).
    pub y0: f64,
    pub x_sym: bool,
    pub periodic_x: bool,
    pub periodic_y: bool,
    pub pml_xlo: usize,
    pub pml_xhi: usize,
    pub pml_ylo: usize,
    pub pml_yhi: usize,
    pub pml_z: usize,
    pub rigid_bottom: bool,
    pub rigid_lateral: bool,
    pub dashpot_lateral: bool,
    pub dashpot_bottom: bool,
    /// The y planes [first, end) the block's arrays hold: a slab's own
    /// planes and its halo ([`crate::fd::halo`]), or (None) all `ny`. Plane
    /// indices j stay the whole grid's everywhere; only the arrays' offsets
    /// ([`Self::idx`], [`Self::own_idx`]) start at `first`.
    #[serde(skip)]
    pub store: Option<(usize, usize)>,
}

impl Geometry {
    /// The y planes [first, end) the arrays hold ([`Self::store`]).
    pub fn stored(&self) -> (usize, usize) {
        self.store.unwrap_or((0, self.ny))
    }
    /// Whether the arrays hold plane j.
    pub fn stores(&self, j: usize) -> bool {
        let (a, b) = self.stored();
        (a..b).contains(&j)
    }
    /// Padded nodes along x, y (the stored planes) and depth.
    pub fn padded(&self) -> (usize, usize, usize) {
        let (a, b) = self.stored();
        (self.nx + 2 * HALO, b - a + 2 * HALO, self.nz + 2 * HALO)
    }
    /// Nodes the arrays without halo hold (the damping's state).
    pub fn stored_cells(&self) -> usize {
        let (a, b) = self.stored();
        self.nx * (b - a) * self.nz
    }
    /// Index of the first value of plane j (possibly in the halo, >= -2
    /// from the first stored plane) in a field with halo.
    #[inline]
    pub fn plane_start(&self, j: usize) -> usize {
        (j + HALO - self.stored().0) * self.plane_len()
    }
    pub fn plane_len(&self) -> usize {
        let (px, _, pz) = self.padded();
        px * pz
    }
    pub fn len(&self) -> usize {
        let (px, py, pz) = self.padded();
        px * py * pz
    }
    /// Linear index of node (i, j, k), each possibly in the halo (>= -2).
    #[inline]
    pub fn idx(&self, i: isize, j: isize, k: isize) -> usize {
        let (px, _, pz) = self.padded();
        let j = j + HALO as isize - self.stored().0 as isize;
        ((j as usize * pz) + (k + HALO as isize) as usize) * px + (i + HALO as isize) as usize
    }
    /// Linear index of node (i, j, k) in a field without halo (the
    /// damping's state: row k of plane j starts at ((j - first) nz + k)
    /// nx, first the first plane held).
    #[inline]
    pub fn own_idx(&self, i: usize, j: usize, k: usize) -> usize {
        ((j - self.stored().0) * self.nz + k) * self.nx + i
    }
    pub fn x_of(&self, i: f64) -> f64 {
        self.x0 + i * self.h
    }
    pub fn y_of(&self, j: f64) -> f64 {
        self.y0 + j * self.h
    }
    pub fn cells(&self) -> usize {
        self.nx * self.ny * self.nz
    }
    /// Cells outside every absorbing layer.
    pub fn interior_cells(&self) -> usize {
        (self.nx - self.pml_xlo - self.pml_xhi)
            * (self.ny - self.pml_ylo - self.pml_yhi)
            * (self.nz - self.pml_z)
    }

    pub fn from_spec(spec: &SoilSpec) -> Self {
        let h = spec.h_m;
        let cells = |len: f64| ((len / h) - 1e-9).ceil().max(1.0) as usize;
        let n_x = cells(spec.x_extent_m);
        let n_y = cells(spec.y_max_m - spec.y_min_m);
        let n_z = cells(spec.depth_m);
        let pml = spec.absorbing == Absorbing::Pml;
        let lat_abs = spec.lateral == Lateral::Absorbing;
        let p_lat = if pml && lat_abs { spec.pml_cells } else { 0 };
        let (nx, x0, pxlo, pxhi, x_sym) = if spec.periodic_x {
            (2 * n_x, -(n_x as f64) * h, 0, 0, false)
        } else {
            match spec.domain {
                Domain::Half => (n_x + 1 + p_lat, 0.0, 0, p_lat, true),
                Domain::Full => (
                    2 * n_x + 1 + 2 * p_lat,
                    -((n_x + p_lat) as f64) * h,
                    p_lat,
                    p_lat,
                    false,
                ),
            }
        };
        let (ny, y0, pylo, pyhi) = if spec.periodic_y {
            (n_y, spec.y_min_m, 0, 0)
        } else {
            (
                n_y + 1 + 2 * p_lat,
                spec.y_min_m - (p_lat as f64) * h,
                p_lat,
                p_lat,
            )
        };
        let p_z = if spec.bottom == Bottom::Absorbing && pml {
            spec.pml_cells
        } else {
            0
        };
        let nz = n_z + 1 + p_z;
        Geometry {
            h,
            z0: 0.0,
            free_surface: true,
            nx,
            ny,
            nz,
            x0,
            y0,
            x_sym,
            periodic_x: spec.periodic_x,
            periodic_y: spec.periodic_y,
            pml_xlo: pxlo,
            pml_xhi: pxhi,
            pml_ylo: pylo,
            pml_yhi: pyhi,
            pml_z: p_z,
            rigid_bottom: spec.bottom == Bottom::Rigid,
            rigid_lateral: spec.lateral == Lateral::Rigid,
            dashpot_lateral: !pml && lat_abs,
            dashpot_bottom: !pml && spec.bottom == Bottom::Absorbing,
            store: None,
        }
    }

    /// Estimated bytes with `extra_fields` f32 fields of the damping beside
    /// the nine wave fields (6 for Rayleigh's beta term, 6 per constant-Q
    /// mechanism); the wave fields carry the stencil's halo, the damping's
    /// fields only the grid's own nodes. A slab's: over the y planes its
    /// arrays hold ([`Self::store`]).
    pub fn memory_bytes(&self, extra_fields: usize) -> usize {
        let (first, end) = self.stored();
        let held = end - first;
        let mut b = (9 * self.len() + extra_fields * self.stored_cells()) * 4;
        b += 10 * self.nx * self.nz * 4;
        let psi = 6 * 4;
        // the absorbing layers along y: their planes among those held
        let meet = |a: usize, e: usize| e.min(end).saturating_sub(a.max(first));
        let y_layers = if self.pml_yhi > 0 {
            meet(self.ny - 1 - self.pml_yhi, self.ny - 1)
        } else {
            0
        } + meet(0, self.pml_ylo);
        b += psi * (self.pml_xlo + self.pml_xhi) * held * self.nz;
        b += psi * y_layers * self.nx * self.nz;
        b += psi * self.pml_z * self.nx * held;
        b += 3 * 8 * self.nx * self.ny;
        b
    }
}

/// Sets each block's stored y planes ([`Geometry::store`]) from `stores`,
/// given per part: the top block, then the pavement region when `region`
/// (its planes are the top block's), then the deeper blocks; a part past
/// the list's end holds every plane.
pub(crate) fn assign_stores(
    geos: &mut [Geometry],
    stores: &[Option<(usize, usize)>],
    region: bool,
) {
    let region = usize::from(region);
    for (b, g) in geos.iter_mut().enumerate() {
        g.store = stores
            .get(if b == 0 { 0 } else { b + region })
            .copied()
            .flatten();
    }
}

/// Layered ground description used for sampling.
#[derive(Debug, Clone)]
pub(crate) struct GroundProfile {
    /// Subgrade layers with their top depth.
    pub subgrade: Vec<(f64, Material)>,
    /// Pavement layers with their top depth, and the pavement half width.
    pub pavement: Vec<(f64, Material)>,
    pub pavement_half_width: f64,
    pub pavement_depth: f64,
}

impl GroundProfile {
    pub fn from_spec(spec: &SoilSpec) -> Result<Self, BuildError> {
        let sub = spec.subgrade()?;
        let pav = spec.pavement_materials()?;
        let mut top = 0.0;
        let subgrade = sub
            .into_iter()
            .zip(&spec.layers)
            .map(|(m, l)| {
                let t = top;
                top += l.thickness_m;
                (t, m)
            })
            .collect();
        let mut top = 0.0;
        let pavement: Vec<(f64, Material)> = match &spec.pavement {
            Some(p) => pav
                .into_iter()
                .zip(&p.layers)
                .map(|(m, l)| {
                    let t = top;
                    top += l.thickness_m;
                    (t, m)
                })
                .collect(),
            None => vec![],
        };
        Ok(GroundProfile {
            subgrade,
            pavement,
            pavement_half_width: spec.pavement.as_ref().map_or(0.0, |p| 0.5 * p.width_m),
            pavement_depth: top,
        })
    }

    /// All layers (pavement first), for reports.
    pub fn all(&self) -> impl Iterator<Item = &Material> {
        self.pavement
            .iter()
            .chain(self.subgrade.iter())
            .map(|(_, m)| m)
    }

    /// The layers (pavement first) that reach into the depth range
    /// [z_lo, z_hi) (m).
    pub fn within(&self, z_lo: f64, z_hi: f64) -> impl Iterator<Item = &Material> {
        span(&self.pavement, self.pavement_depth, z_lo, z_hi)
            .into_iter()
            .chain(self.subgrade_within(z_lo, z_hi))
    }

    /// The subgrade layers that reach into the depth range [z_lo, z_hi) (m).
    pub fn subgrade_within(&self, z_lo: f64, z_hi: f64) -> impl Iterator<Item = &Material> {
        span(&self.subgrade, f64::INFINITY, z_lo, z_hi).into_iter()
    }

    /// Material at a point (x m, depth m). Pavement layers replace the
    /// subgrade inside the block |x| <= width/2, depth < pavement thickness;
    /// subgrade interfaces are horizontal at fixed depths.
    pub fn at(&self, x: f64, d: f64) -> &Material {
        let stack = if !self.pavement.is_empty()
            && x.abs() <= self.pavement_half_width
            && d < self.pavement_depth
        {
            &self.pavement
        } else {
            &self.subgrade
        };
        let mut m = &stack[0].1;
        for (top, mat) in stack {
            if d >= *top {
                m = mat;
            }
        }
        m
    }

    /// Effective medium of the cell of size h centred on (x, d), clipped to
    /// d >= 0: arithmetic mean density and Backus' layered average of the
    /// stiffness over SUBSAMPLES x SUBSAMPLES points (see [`medium`]).
    pub fn average(&self, x: f64, d: f64, h: f64) -> Effective {
        let d_lo = (d - 0.5 * h).max(0.0);
        let d_hi = d + 0.5 * h;
        let n = SUBSAMPLES;
        let columns: Vec<Vec<&Material>> = (0..n)
            .map(|a| {
                let xs = x - 0.5 * h + (a as f64 + 0.5) / n as f64 * h;
                (0..n)
                    .map(|b| {
                        let ds = d_lo + (b as f64 + 0.5) / n as f64 * (d_hi - d_lo);
                        self.at(xs, ds)
                    })
                    .collect()
            })
            .collect();
        medium::cell_average(&columns)
    }
}

/// The layers of `stack` (top depth, material; the last one ends at
/// `bottom`) that reach into [z_lo, z_hi) (m).
fn span(stack: &[(f64, Material)], bottom: f64, z_lo: f64, z_hi: f64) -> Vec<&Material> {
    (0..stack.len())
        .filter(|&i| {
            let top = stack[i].0;
            let bot = stack.get(i + 1).map_or(bottom, |n| n.0);
            top < z_hi && bot > z_lo
        })
        .map(|i| &stack[i].1)
        .collect()
}

/// Per-layer resolution report.
#[derive(Debug, Clone, Serialize)]
pub struct LayerReport {
    /// Layer name.
    pub name: String,
    /// P speed (m/s).
    pub vp_m_s: f64,
    /// S speed (m/s).
    pub vs_m_s: f64,
    /// Density (kg/m^3).
    pub density_kg_m3: f64,
    /// Points per minimum shear wavelength, vs / (f_max h).
    pub points_per_wavelength: f64,
}

/// The cheap plan of a model (no big allocation).
#[derive(Debug, Clone, Serialize)]
pub struct Plan {
    /// Grid nodes along x, y, depth (absorbing layers included).
    pub nx: usize,
    /// See `nx`.
    pub ny: usize,
    /// See `nx`.
    pub nz: usize,
    /// nx * ny * nz.
    pub cells: usize,
    /// Estimated memory (bytes).
    pub memory_bytes: usize,
    /// Grid spacing (m).
    pub h_m: f64,
    /// Spatial order.
    pub order: u32,
    /// Time step (s), dividing the coupling window exactly.
    pub dt_s: f64,
    /// Largest stable time step including the safety factor (s).
    pub dt_max_s: f64,
    /// Undamped CFL limit dt (s), without safety factor.
    pub dt_cfl_s: f64,
    /// Reduction factor of the stable step from damping: Rayleigh's
    /// stiffness-proportional term, or, for constant Q, sqrt(relaxed /
    /// unrelaxed modulus) = 1 / sqrt(`q_modulus_factor`).
    pub damping_dt_factor: f64,
    /// Courant number limit of the scheme (0.495 or 0.577).
    pub cfl_limit: f64,
    /// Courant number vp_max dt / h actually used.
    pub courant: f64,
    /// Highest P speed (m/s).
    pub vp_max_m_s: f64,
    /// Layer setting the time step.
    pub dt_limiting_layer: String,
    /// Coupling window (s).
    pub window_s: f64,
    /// Substeps per coupling window.
    pub substeps_per_window: usize,
    /// Receiver output every this many steps.
    pub output_every_steps: usize,
    /// Per-layer resolution.
    pub layers: Vec<LayerReport>,
    /// Smallest points per shear wavelength.
    pub min_points_per_wavelength: f64,
    /// Layer with the smallest points per wavelength.
    pub ppw_limiting_layer: String,
    /// The scheme's required minimum points per wavelength.
    pub required_points_per_wavelength: f64,
    /// Rayleigh damping alpha (1/s).
    pub rayleigh_alpha_per_s: f64,
    /// Rayleigh damping beta (s).
    pub rayleigh_beta_s: f64,
    /// Constant Q: relaxation frequencies of the mechanisms (Hz; empty
    /// otherwise).
    pub q_relaxation_hz: Vec<f64>,
    /// Constant Q: anelastic coefficients Y_l of the mechanisms (coarse
    /// grained: of the L = 4 fit; each cell carries one, weight 4 Y_l).
    pub q_weights: Vec<f64>,
    /// Constant Q: unrelaxed over elastic (band-centre) modulus, >= 1.
    pub q_modulus_factor: f64,
    /// Constant Q: largest relative error of the fitted 1/Q over the band
    /// (coarse-grained: of the 2x2x2 cube's arithmetic-average modulus, Day
    /// & Bradley's design).
    pub q_fit_max_error: f64,
    /// Constant Q with coarse-grained memory variables ([`crate::coarse`]):
    /// one mechanism per cell, cell weights 4 `q_weights`, 6 memory fields.
    pub q_coarse_grained: bool,
    /// Coarse-grained: largest relative error over the band of the 1/Q of the
    /// cube's harmonic-average modulus (Graves & Day 2003's effective medium,
    /// which the weights are fitted to); 0 otherwise.
    pub q_cube_harmonic_error: f64,
    /// Physical x range (m).
    pub x_range_m: (f64, f64),
    /// Physical y range (m).
    pub y_range_m: (f64, f64),
    /// Physical depth (m).
    pub depth_m: f64,
    /// Absorbing cells at x-low, x-high, y-low, y-high, bottom.
    pub pml_cells: [usize; 5],
    /// The grid wraps around along y (`soil.periodic_y`): node ny - 1
    /// neighbours node 0, and there are no y faces.
    pub periodic_y: bool,
    /// The grid blocks, top down (one for the uniform grid). `cells` above
    /// is their sum; `nx`, `ny`, `nz` and `h_m` are the top block's.
    pub blocks: Vec<BlockReport>,
    /// Local time stepping: the pavement region and its own step (None with
    /// one step for all cells).
    pub lts: Option<LtsReport>,
    /// Cell updates per step of `dt_s`: the top block's cells, the deeper
    /// blocks' cells times `lower_substeps`, and the pavement region's
    /// substeps under local time stepping.
    pub cell_updates_per_step: f64,
    /// Steps of every block below the top one per step of `dt_s` (odd,
    /// under local time stepping; 1: all blocks share `dt_s`).
    pub lower_substeps: usize,
    /// Why the pavement region steps with the rest of the top block although
    /// it would need its own step: the top block cannot carry it (the
    /// default time stepping only; an explicit `time_stepping = "local"` is
    /// then an error). None otherwise.
    pub region_not_carried: Option<String>,
    /// Block interfaces in a layout seen to be unstable (a layer boundary
    /// between a block's ghost rows and its top), one warning each; empty
    /// for the automatic blocks, which avoid it.
    pub block_warnings: Vec<String>,
}

impl Plan {
    /// The time stepping the model takes, from the steps of its parts:
    /// local exactly when the pavement region has its own substeps
    /// ([`Plan::lts`]) or the deeper blocks take more than one step per step
    /// of the top block ([`Plan::lower_substeps`]); global when every cell
    /// steps at `dt_s`, whatever the spec asked for.
    pub fn time_stepping(&self) -> TimeStepping {
        if self.lts.is_some() || self.lower_substeps > 1 {
            TimeStepping::Local
        } else {
            TimeStepping::Global
        }
    }
}

/// The region of the top block that advances with its own, smaller time
/// step under local time stepping (`[soil.grid] time_stepping = "local"`).
#[derive(Debug, Clone, Serialize)]
pub struct LtsReport {
    /// Substeps of the region per step of the rest of the ground.
    pub substeps: usize,
    /// The region's time step (s): [`Plan::dt_s`] / `substeps`.
    pub dt_s: f64,
    /// Its largest stable step, including the safety factor (s).
    pub dt_max_s: f64,
    /// Layer setting the region's step.
    pub dt_limiting_layer: String,
    /// x range of the region's cells (m).
    pub x_range_m: (f64, f64),
    /// Depth of the region's last row (m).
    pub depth_m: f64,
    /// Cells stepped at the region's step.
    pub cells: usize,
    /// Columns [first, end) and rows [0, end) of the region in the top
    /// block.
    pub columns: (usize, usize),
    /// See `columns`.
    pub rows: usize,
    /// Memory of the region's own block and of the top block's fields kept
    /// for its halo (bytes).
    pub memory_bytes: usize,
}

/// One grid block of a [`Plan`].
#[derive(Debug, Clone, Serialize)]
pub struct BlockReport {
    /// Depth of the block's top row (m).
    pub top_m: f64,
    /// Depth of its last physical row (m; the bottom absorbing layer lies
    /// below).
    pub bottom_m: f64,
    /// Grid spacing (m).
    pub h_m: f64,
    /// Nodes along x, y, depth (absorbing layers included).
    pub nodes: [usize; 3],
    /// nx * ny * nz.
    pub cells: usize,
    /// Cells inside absorbing layers.
    pub absorbing_cells: usize,
    /// Time step of the block (s).
    pub dt_s: f64,
    /// Largest stable step of the block alone (s).
    pub dt_max_s: f64,
    /// Layer setting the block's own stable step.
    pub dt_limiting_layer: String,
    /// Smallest points per shear wavelength at f_max in the block.
    pub min_points_per_wavelength: f64,
    /// Layer with that smallest value.
    pub ppw_limiting_layer: String,
    /// Estimated memory (bytes).
    pub memory_bytes: usize,
}

/// CFL limit of the staggered scheme (cubic cells, leapfrog).
pub fn cfl_limit(order: u32) -> f64 {
    if order == 2 {
        1.0 / 3f64.sqrt()
    } else {
        6.0 / (7.0 * 3f64.sqrt())
    }
}

/// Constant-Q fit of a generalised Maxwell body: M(w) = M_U (1 - sum_l Y_l
/// w_l / (w_l + i w)).
#[derive(Debug, Clone, PartialEq)]
pub struct QFit {
    /// Relaxation angular frequencies w_l (rad/s).
    pub omega: Vec<f64>,
    /// Anelastic coefficients Y_l.
    pub y: Vec<f64>,
    /// M_U / M at the band centre, chosen so the phase speed there is the
    /// elastic one.
    pub modulus_factor: f64,
    /// Largest |Q_fit^-1 / Q^-1 - 1| over the band.
    pub max_error: f64,
}

impl QFit {
    /// M(w) / M_U as (re, im).
    pub fn relative_modulus(&self, w: f64) -> (f64, f64) {
        let (mut re, mut im) = (1.0, 0.0);
        for (&wl, &yl) in self.omega.iter().zip(&self.y) {
            let d = wl * wl + w * w;
            re -= yl * wl * wl / d;
            im += yl * wl * w / d;
        }
        (re, im)
    }
    /// 1 / Q(w) of the fitted model (exact, not the small-loss form).
    pub fn inverse_q(&self, w: f64) -> f64 {
        let (re, im) = self.relative_modulus(w);
        im / re
    }
}

/// Fit `mechanisms` relaxation mechanisms, log-spaced over [0.8 f1, f2 / 0.8], to
/// 1/Q = 2 ratio by linear least squares on the exact relation
/// sum_l Y_l (w_l w + w_l^2 / Q) / (w_l^2 + w^2) = 1 / Q at 4 L + 1
/// log-spaced frequencies (Moczo & Kristek 2005).
pub fn constant_q_fit(ratio: f64, f1: f64, f2: f64, mechanisms: usize) -> QFit {
    let tau = 2.0 * std::f64::consts::PI;
    let (w1, w2) = (tau * f1, tau * f2);
    let l = mechanisms.max(1);
    let logw = |a: usize, n: usize| {
        if n == 1 {
            (w1 * w2).sqrt()
        } else {
            w1 * (w2 / w1).powf(a as f64 / (n - 1) as f64)
        }
    };
    // relaxation frequencies log-spaced over [0.8 f1, f2 / 0.8]: with them
    // at the band edges the middle weights of 3+ mechanisms come out
    // negative for 1-3 octave bands
    let (r1, r2) = (0.8 * w1, w2 / 0.8);
    let mut omega: Vec<f64> = (0..l)
        .map(|a| {
            if l == 1 {
                (w1 * w2).sqrt()
            } else {
                r1 * (r2 / r1).powf(a as f64 / (l - 1) as f64)
            }
        })
        .collect();
    let qi = 2.0 * ratio;
    // least squares; a mechanism with Y_l <= 0 (not a dissipative spring
    // and dashpot) is dropped and the rest refitted
    let y = loop {
        let y = q_least_squares(&omega, qi, logw);
        match y.iter().position(|&v| v <= 0.0) {
            Some(p) if omega.len() > 1 => {
                let worst = (0..y.len())
                    .min_by(|&a, &b| y[a].total_cmp(&y[b]))
                    .unwrap_or(p);
                omega.remove(worst);
            }
            _ => break y,
        }
    };
    QFit::finish(omega, y, ratio, f1, f2)
}

impl QFit {
    /// The fit of mechanisms `omega` (rad/s) with weights `y` to 1/Q =
    /// 2 ratio over f1..f2 (Hz): the modulus factor and the largest error.
    pub(crate) fn finish(omega: Vec<f64>, y: Vec<f64>, ratio: f64, f1: f64, f2: f64) -> QFit {
        let tau = 2.0 * std::f64::consts::PI;
        let (w1, w2) = (tau * f1, tau * f2);
        let qi = 2.0 * ratio;
        let mut fit = QFit {
            omega,
            y,
            modulus_factor: 1.0,
            max_error: 0.0,
        };
        fit.modulus_factor = fit.band_centre_factor(w1, w2);
        fit.max_error = fit.max_error_of(w1, w2, qi, |w| fit.inverse_q(w));
        fit
    }

    /// M_U / M with the phase speed at the band centre sqrt(w1 w2) equal to
    /// the elastic one.
    fn band_centre_factor(&self, w1: f64, w2: f64) -> f64 {
        // phase speed at the band centre equals the elastic one:
        // 1/c = sqrt(rho / M_U) Re(m^-1/2)  =>  M_U = M Re(m^-1/2)^2
        let (re, im) = self.relative_modulus((w1 * w2).sqrt());
        let r = (re * re + im * im).sqrt();
        let re_inv_sqrt = r.powf(-0.5) * (0.5 * im.atan2(re)).cos();
        re_inv_sqrt * re_inv_sqrt
    }

    /// Largest |q(w) / qi - 1| at 201 log-spaced w over [w1, w2] (rad/s).
    pub(crate) fn max_error_of(&self, w1: f64, w2: f64, qi: f64, q: impl Fn(f64) -> f64) -> f64 {
        (0..=200)
            .map(|k| (q(w1 * (w2 / w1).powf(k as f64 / 200.0)) / qi - 1.0).abs())
            .fold(0.0, f64::max)
    }
}

/// Least-squares Y_l for relaxation frequencies `omega` and target 1/Q at
/// 4 L + 1 frequencies `w(k, n)`.
#[allow(clippy::needless_range_loop)]
pub(crate) fn q_least_squares(omega: &[f64], qi: f64, w: impl Fn(usize, usize) -> f64) -> Vec<f64> {
    let l = omega.len();
    let nk = 4 * l + 1;
    // normal equations A^T A y = A^T b
    let mut ata = vec![vec![0.0; l]; l];
    let mut atb = vec![0.0; l];
    for k in 0..nk {
        let w = w(k, nk);
        let row: Vec<f64> = omega
            .iter()
            .map(|&wl| (wl * w + qi * wl * wl) / (wl * wl + w * w))
            .collect();
        for a in 0..l {
            atb[a] += row[a] * qi;
            for b in 0..l {
                ata[a][b] += row[a] * row[b];
            }
        }
    }
    solve(ata, atb)
}

/// x with A x = b (dense, Gaussian elimination with partial pivoting).
#[allow(clippy::needless_range_loop)]
pub(crate) fn solve(mut ata: Vec<Vec<f64>>, atb: Vec<f64>) -> Vec<f64> {
    let l = atb.len();
    let mut y = atb;
    for c in 0..l {
        let p = (c..l)
            .max_by(|&a, &b| ata[a][c].abs().total_cmp(&ata[b][c].abs()))
            .unwrap_or(c);
        ata.swap(c, p);
        y.swap(c, p);
        for r in c + 1..l {
            let f = ata[r][c] / ata[c][c];
            for q in c..l {
                ata[r][q] -= f * ata[c][q];
            }
            y[r] -= f * y[c];
        }
    }
    for c in (0..l).rev() {
        let mut v = y[c];
        for q in c + 1..l {
            v -= ata[c][q] * y[q];
        }
        y[c] = v / ata[c][c];
    }
    y
}

/// Stable-step reduction for stiffness-proportional damping beta with the
/// undamped limit dt0: dt = dt0 (sqrt(1 + xi^2) - xi), xi = beta / dt0.
pub fn damping_dt_factor(beta: f64, dt0: f64) -> f64 {
    let xi = beta / dt0;
    (1.0 + xi * xi).sqrt() - xi
}

/// The plan of one grid block: its spacing `geo.h`, the materials its cells
/// sample (from half a cell above its top; the deepest block to the bottom
/// of every layer), and a time step no longer than `dt_cap_s` (the blocks
/// share one step). `last`: the block reaches the bottom.
pub(crate) fn make_block_plan(
    spec: &SoilSpec,
    geo: &Geometry,
    ground: &GroundProfile,
    window_s: f64,
    dt_cap_s: Option<f64>,
    last: bool,
    without_pavement: bool,
) -> Result<Plan, BuildError> {
    if !(window_s.is_finite() && window_s > 0.0) {
        return Err(BuildError::Window { window_s });
    }
    let h = geo.h;
    let z_lo = if geo.free_surface {
        0.0
    } else {
        geo.z0 - 0.5 * h
    };
    let z_hi = if last {
        f64::INFINITY
    } else {
        geo.z0 + (geo.nz as f64 - 0.5) * h
    };
    let sampled = sample_layers(spec, ground, h, z_lo, z_hi)?;
    // under local time stepping the pavement has its own step: the block's
    // step is set by the subgrade alone (the CPML keeps vp_max)
    let (vp_dt, vp_dt_name) = if without_pavement {
        ground
            .subgrade_within(z_lo, z_hi)
            .fold((0.0, String::new()), |a, m| {
                if m.vp > a.0 {
                    (m.vp, m.name.clone())
                } else {
                    a
                }
            })
    } else {
        (sampled.vp_max, sampled.vp_name.clone())
    };
    let limit = cfl_limit(spec.order);
    let dt0 = limit * h / vp_dt;
    let damping = block_damping(spec, dt0)?;
    let dt_max = (spec.cfl_safety * dt0 * damping.fac).min(dt_cap_s.unwrap_or(f64::INFINITY));
    let n = (window_s / dt_max - 1e-9).ceil().max(1.0) as usize;
    let dt = window_s / n as f64;
    let step = BlockStep {
        limit,
        dt0,
        vp_dt,
        vp_dt_name,
        dt_max,
        substeps: n,
        dt,
        output_every: ((spec.output_interval_s / dt).round() as usize).max(1),
    };
    Ok(block_plan(spec, geo, window_s, sampled, step, damping))
}

/// The materials a block's cells sample, with the fastest P wave and the
/// coarsest resolution among them.
struct SampledLayers {
    /// Each material's speeds and points per shear wavelength.
    layers: Vec<LayerReport>,
    /// The fastest P speed (m/s) and its layer.
    vp_max: f64,
    /// See `vp_max`.
    vp_name: String,
    /// The fewest points per shear wavelength at `f_max_hz` and its layer.
    min_ppw: f64,
    /// See `min_ppw`.
    ppw_name: String,
    /// The points per wavelength the scheme's order needs.
    required: f64,
}

/// The materials between the depths `z_lo` and `z_hi` (m) at spacing `h`
/// (m); an error where they are under-resolved and that is not allowed.
fn sample_layers(
    spec: &SoilSpec,
    ground: &GroundProfile,
    h: f64,
    z_lo: f64,
    z_hi: f64,
) -> Result<SampledLayers, BuildError> {
    let mut vp_max = 0.0;
    let mut vp_name = String::new();
    let mut layers = vec![];
    let mut min_ppw = f64::INFINITY;
    let mut ppw_name = String::new();
    for m in ground.within(z_lo, z_hi) {
        if m.vp > vp_max {
            vp_max = m.vp;
            vp_name = m.name.clone();
        }
        let ppw = m.vs / (spec.f_max_hz * h);
        if ppw < min_ppw {
            min_ppw = ppw;
            ppw_name = m.name.clone();
        }
        layers.push(LayerReport {
            name: m.name.clone(),
            vp_m_s: m.vp,
            vs_m_s: m.vs,
            density_kg_m3: m.rho,
            points_per_wavelength: ppw,
        });
    }
    let required = if spec.order == 2 { 12.0 } else { 8.0 };
    if min_ppw < required && !spec.allow_under_resolved {
        let vs_min = layers
            .iter()
            .map(|l| l.vs_m_s)
            .fold(f64::INFINITY, f64::min);
        return Err(BuildError::UnderResolved {
            layer: ppw_name,
            ppw: min_ppw,
            required,
            order: spec.order,
            h_needed: vs_min / (spec.f_max_hz * required),
            h,
        });
    }
    Ok(SampledLayers {
        layers,
        vp_max,
        vp_name,
        min_ppw,
        ppw_name,
        required,
    })
}

/// A block's damping: Rayleigh's coefficients or the constant-Q fit, and
/// what they cost in time step and memory.
struct BlockDamping {
    /// Rayleigh's mass coefficient (1/s).
    alpha: f64,
    /// Rayleigh's stiffness coefficient (s).
    beta: f64,
    /// The constant-Q fit, for `kind = "constant-q"`.
    qfit: Option<QFit>,
    /// The fit's mechanisms are spread over the cells of each 2x2x2
    /// cube (`memory = "coarse-grained"`).
    coarse_grained: bool,
    /// The largest error of the cube's harmonic-average 1/Q over the band.
    q_harmonic_error: f64,
    /// The stable step's reduction by the damping.
    fac: f64,
    /// The memory variables' fields per cell.
    extra_fields: usize,
}

/// The damping of `spec` on a block whose undamped stable step is `dt0` (s).
fn block_damping(spec: &SoilSpec, dt0: f64) -> Result<BlockDamping, BuildError> {
    let (alpha, beta) = spec.rayleigh_coefficients();
    let d = &spec.damping;
    let q_memory = d.q_memory()?;
    let (ratio, f1, f2) = (
        d.ratio.unwrap_or(0.0),
        d.f1_hz.unwrap_or(1.0),
        d.f2_hz.unwrap_or(2.0),
    );
    let qfit = match (d.kind, q_memory) {
        (DampingKind::ConstantQ, QMemory::Full) => {
            Some(constant_q_fit(ratio, f1, f2, d.mechanisms.unwrap_or(3)))
        }
        (DampingKind::ConstantQ, QMemory::CoarseGrained) => {
            Some(coarse::fit(ratio, f1, f2, d.memory.is_none())?)
        }
        _ => None,
    };
    let coarse_grained = qfit.is_some() && q_memory == QMemory::CoarseGrained;
    // Graves & Day's effective medium: the cube's harmonic-average 1/Q
    let q_harmonic_error = match &qfit {
        Some(q) if coarse_grained => {
            let cells = coarse::cell_mechanisms(q);
            let tau = 2.0 * std::f64::consts::PI;
            q.max_error_of(tau * f1, tau * f2, 2.0 * ratio, |w| {
                coarse::cube_inverse_q(&cells, w).1
            })
        }
        _ => 0.0,
    };
    let fac = match &qfit {
        Some(q) => 1.0 / q.modulus_factor.sqrt(),
        None => damping_dt_factor(beta, dt0),
    };
    let extra_fields = match &qfit {
        Some(_) if coarse_grained => 6,
        Some(q) => 6 * q.omega.len(),
        None if beta > 0.0 => 6,
        None => 0,
    };
    Ok(BlockDamping {
        alpha,
        beta,
        qfit,
        coarse_grained,
        q_harmonic_error,
        fac,
        extra_fields,
    })
}

/// A block's time step and what limits it.
struct BlockStep {
    /// The scheme's CFL limit.
    limit: f64,
    /// The undamped stable step (s).
    dt0: f64,
    /// The P speed (m/s) that sets the step, and its layer.
    vp_dt: f64,
    /// See `vp_dt`.
    vp_dt_name: String,
    /// The longest step allowed (s).
    dt_max: f64,
    /// Steps per coupling window.
    substeps: usize,
    /// The step (s): the window over `substeps`.
    dt: f64,
    /// Steps between outputs.
    output_every: usize,
}

/// The plan of one block from its sampled layers, step and damping.
fn block_plan(
    spec: &SoilSpec,
    geo: &Geometry,
    window_s: f64,
    sampled: SampledLayers,
    step: BlockStep,
    damping: BlockDamping,
) -> Plan {
    let h = geo.h;
    let qfit = &damping.qfit;
    let x_range = match spec.domain {
        Domain::Half => (0.0, spec.x_extent_m),
        Domain::Full => (-spec.x_extent_m, spec.x_extent_m),
    };
    let block = block_report(spec, geo, &sampled, &step, &damping);
    Plan {
        nx: geo.nx,
        ny: geo.ny,
        nz: geo.nz,
        cells: geo.cells(),
        memory_bytes: geo.memory_bytes(damping.extra_fields),
        h_m: h,
        order: spec.order,
        dt_s: step.dt,
        dt_max_s: step.dt_max,
        dt_cfl_s: step.dt0,
        damping_dt_factor: damping.fac,
        cfl_limit: step.limit,
        courant: step.vp_dt * step.dt / h,
        vp_max_m_s: sampled.vp_max,
        dt_limiting_layer: step.vp_dt_name,
        window_s,
        substeps_per_window: step.substeps,
        output_every_steps: step.output_every,
        layers: sampled.layers,
        min_points_per_wavelength: sampled.min_ppw,
        ppw_limiting_layer: sampled.ppw_name,
        required_points_per_wavelength: sampled.required,
        rayleigh_alpha_per_s: damping.alpha,
        rayleigh_beta_s: damping.beta,
        q_relaxation_hz: qfit.as_ref().map_or(vec![], |q| {
            q.omega
                .iter()
                .map(|w| w / (2.0 * std::f64::consts::PI))
                .collect()
        }),
        q_weights: qfit.as_ref().map_or(vec![], |q| q.y.clone()),
        q_modulus_factor: qfit.as_ref().map_or(1.0, |q| q.modulus_factor),
        q_fit_max_error: qfit.as_ref().map_or(0.0, |q| q.max_error),
        q_coarse_grained: damping.coarse_grained,
        q_cube_harmonic_error: damping.q_harmonic_error,
        x_range_m: x_range,
        y_range_m: (spec.y_min_m, spec.y_max_m),
        depth_m: spec.depth_m,
        pml_cells: [
            geo.pml_xlo,
            geo.pml_xhi,
            geo.pml_ylo,
            geo.pml_yhi,
            geo.pml_z,
        ],
        periodic_y: geo.periodic_y,
        blocks: vec![block],
        lts: None,
        cell_updates_per_step: geo.cells() as f64,
        lower_substeps: 1,
        region_not_carried: None,
        block_warnings: vec![],
    }
}

/// The block's own entry of [`Plan::blocks`].
fn block_report(
    spec: &SoilSpec,
    geo: &Geometry,
    sampled: &SampledLayers,
    step: &BlockStep,
    damping: &BlockDamping,
) -> BlockReport {
    BlockReport {
        top_m: geo.z0,
        bottom_m: geo.z0 + (geo.nz - 1 - geo.pml_z) as f64 * geo.h,
        h_m: geo.h,
        nodes: [geo.nx, geo.ny, geo.nz],
        cells: geo.cells(),
        absorbing_cells: geo.cells() - geo.interior_cells(),
        dt_s: step.dt,
        dt_max_s: spec.cfl_safety * step.dt0 * damping.fac,
        dt_limiting_layer: step.vp_dt_name.clone(),
        min_points_per_wavelength: sampled.min_ppw,
        ppw_limiting_layer: sampled.ppw_name.clone(),
        memory_bytes: geo.memory_bytes(damping.extra_fields),
    }
}

/// The plans of grid blocks stacked in depth (top first) and the whole
/// model's plan: the top block's, with the cells and memory of all blocks,
/// the step and its limiting layer of the limiting block, and every block
/// in [`Plan::blocks`]. The blocks share one time step, the shortest of
/// their own stable steps; under local time stepping the deeper blocks may
/// instead take an odd number of steps per step of the top block
/// ([`Plan::lower_substeps`]), whichever costs fewer cell updates, and the
/// pavement region its own substeps. Where the top block cannot carry the
/// pavement's region, an explicit `time_stepping = "local"` is an error;
/// the default keeps the deeper blocks' own step and says why the region
/// steps with the top block ([`Plan::region_not_carried`]).
pub(crate) fn stack_plan(
    spec: &SoilSpec,
    geos: &[Geometry],
    ground: &GroundProfile,
    window_s: f64,
) -> Result<(Plan, Vec<Plan>), BuildError> {
    let local = spec.time_stepping() == TimeStepping::Local;
    let region = (local || crate::fd::local::forced_substeps() > 0) && !ground.pavement.is_empty();
    let mut not_carried = None;
    let stacked = match stack_plan_at(spec, geos, ground, window_s, local, region)? {
        // the default: the deeper blocks keep their own step, the pavement
        // goes without its own
        Stacked::RegionNotCarried(e) if spec.grid.time_stepping.is_none() => {
            not_carried = Some(e);
            stack_plan_at(spec, geos, ground, window_s, local, false)?
        }
        s => s,
    };
    match stacked {
        Stacked::Planned(whole, plans) => {
            let mut whole = *whole;
            whole.block_warnings = crate::fd::layout::interface_warnings(spec, ground, geos);
            whole.region_not_carried = not_carried.map(|e| {
                format!(
                    "the pavement region goes without its own time step (the top grid block steps at the \
                     pavement's): {} ({})",
                    e.expected, e.key
                )
            });
            Ok((whole, plans))
        }
        Stacked::RegionNotCarried(e) => Err(e.into()),
    }
}

/// What [`stack_plan_at`] made of a stack of blocks.
enum Stacked {
    /// The whole model's plan and its blocks'.
    Planned(Box<Plan>, Vec<Plan>),
    /// The pavement's region needs its own step and the top block cannot
    /// carry it.
    RegionNotCarried(SpecError),
}

/// [`stack_plan`] with (`local`) or without the deeper blocks' own steps,
/// and with (`region`) or without the pavement region's.
fn stack_plan_at(
    spec: &SoilSpec,
    geos: &[Geometry],
    ground: &GroundProfile,
    window_s: f64,
    local: bool,
    region: bool,
) -> Result<Stacked, BuildError> {
    let last = geos.len() - 1;
    let block_plan = |b: usize, g: &Geometry, cap: Option<f64>| {
        make_block_plan(spec, g, ground, window_s, cap, b == last, region && b == 0)
    };
    let own = geos
        .iter()
        .enumerate()
        .map(|(b, g)| block_plan(b, g, None))
        .collect::<Result<Vec<_>, _>>()?;
    // the top block with the pavement: the region's own stable step
    let fine = if region {
        Some(make_block_plan(
            spec,
            &geos[0],
            ground,
            window_s,
            None,
            last == 0,
            false,
        )?)
    } else {
        None
    };
    let (mut whole, mut plans) = if own.len() == 1 {
        (own[0].clone(), own)
    } else {
        let lock = own.iter().map(|p| p.dt_max_s).fold(f64::INFINITY, f64::min);
        let (n, q) = if local {
            rates(&geos[0], ground, &own, fine.as_ref(), window_s)
        } else {
            (steps_per_window(window_s, lock), 1)
        };
        #[cfg(test)]
        let (n, q) = match FORCED_LOWER_SUBSTEPS.get() {
            0 => (n, q),
            f => (steps_per_window(window_s, own[0].dt_max_s), f),
        };
        stack_of(geos, ground, &own, window_s, (n, q), block_plan)?
    };
    if let Some(fine) = &fine {
        match crate::fd::local::plan(&geos[0], ground, &whole, fine) {
            RegionPlan::Shared => {}
            RegionPlan::Own(r) => {
                // the region's cells are stepped p times, and once more as
                // part of the top block (then replaced)
                whole.cell_updates_per_step += (r.cells * r.substeps) as f64;
                whole.memory_bytes += r.memory_bytes;
                whole.blocks[0].memory_bytes += r.memory_bytes;
                plans[0].lts = Some(r.clone());
                whole.lts = Some(r);
            }
            RegionPlan::NotCarried(e) => return Ok(Stacked::RegionNotCarried(e)),
        }
    }
    Ok(Stacked::Planned(Box::new(whole), plans))
}

#[cfg(test)]
thread_local! {
    /// Tests: the deeper blocks' steps per step of the top block, forced
    /// on a model built on this thread (0: chosen by [`stack_plan`]), so
    /// that the multirate coupling can be run where one step would do.
    pub(crate) static FORCED_LOWER_SUBSTEPS: std::cell::Cell<usize> =
        const { std::cell::Cell::new(0) };
}

/// Steps per window of length `window_s` at a step of at most `dt_max_s`.
fn steps_per_window(window_s: f64, dt_max_s: f64) -> usize {
    (window_s / dt_max_s - 1e-9).ceil().max(1.0) as usize
}

/// The smallest odd integer at least `x`.
fn odd_at_least(x: f64) -> usize {
    ((x - 1e-9).ceil().max(1.0) as usize) | 1
}

/// The most top-block step counts per window [`rates`] tries beyond the
/// top block's own.
const MAX_RATES_TRIED: usize = 4096;

/// Local time stepping of a stack of blocks: the top block's steps per
/// window n and the deeper blocks' steps per top step q (odd), the
/// cheapest in cell updates (the pavement region's substeps included, when
/// `fine`, the top block's plan with the pavement, is given) from the top
/// block's own step (n smallest) to the deeper blocks' (q = 1, one step
/// for all).
fn rates(
    top: &Geometry,
    ground: &GroundProfile,
    own: &[Plan],
    fine: Option<&Plan>,
    window_s: f64,
) -> (usize, usize) {
    let lower_dt = own[1..]
        .iter()
        .map(|p| p.dt_max_s)
        .fold(f64::INFINITY, f64::min);
    let lower_cells: usize = own[1..].iter().map(|p| p.cells).sum();
    let n_top = steps_per_window(window_s, own[0].dt_max_s);
    let n_lock = steps_per_window(window_s, own[0].dt_max_s.min(lower_dt));
    let mut best: Option<(f64, usize, usize)> = None;
    let mut at = own[0].clone();
    // the top block's step counts tried: all of them up to a bound, and
    // the deeper blocks' own (q = 1); past the bound the deeper blocks
    // would need thousands of times the top block's steps, which only a
    // nonsensical ground asks for (a mutated scenario of the fuzz tests
    // kept `roadvib check` in this loop for minutes)
    let tried = (n_top..=n_lock.min(n_top + MAX_RATES_TRIED))
        .chain((n_lock > n_top + MAX_RATES_TRIED).then_some(n_lock));
    for n in tried {
        let dt = window_s / n as f64;
        let q = if n == n_lock {
            1
        } else {
            odd_at_least(dt / lower_dt)
        };
        at.dt_s = dt;
        // a region the top block cannot carry makes the whole plan go
        // without it ([`stack_plan`]), whatever the rate
        let region = match fine.map(|fine| crate::fd::local::plan(top, ground, &at, fine)) {
            Some(RegionPlan::Own(r)) => (r.cells * r.substeps) as f64,
            Some(RegionPlan::NotCarried(_) | RegionPlan::Shared) | None => 0.0,
        };
        let cost = n as f64 * (own[0].cells as f64 + region + (q * lower_cells) as f64);
        if best.is_none_or(|b| cost < b.0) {
            best = Some((cost, n, q));
        }
    }
    let (_, n, q) = best.expect("at least one rate");
    (n, q)
}

/// The plans of several blocks, the top one at `rates.0` steps per window
/// and the deeper ones `rates.1` times as many, and the whole model's (see
/// [`stack_plan`]).
fn stack_of(
    geos: &[Geometry],
    ground: &GroundProfile,
    own: &[Plan],
    window_s: f64,
    rates: (usize, usize),
    block_plan: impl Fn(usize, &Geometry, Option<f64>) -> Result<Plan, BuildError>,
) -> Result<(Plan, Vec<Plan>), BuildError> {
    let last = geos.len() - 1;
    let (n, q) = rates;
    let cap = |b: usize| window_s / (if b == 0 { n } else { n * q }) as f64;
    // the block whose own step limits the step it is given
    let lim = (0..own.len())
        .filter(|&b| q == 1 || b == 0)
        .min_by(|&a, &b| own[a].dt_max_s.total_cmp(&own[b].dt_max_s))
        .expect("at least one block");
    let plans = geos
        .iter()
        .enumerate()
        .map(|(b, g)| block_plan(b, g, Some(cap(b))))
        .collect::<Result<Vec<_>, _>>()?;
    let mut whole = plans[0].clone();
    whole.cells = plans.iter().map(|p| p.cells).sum();
    whole.cell_updates_per_step = (plans[0].cells + q * (whole.cells - plans[0].cells)) as f64;
    whole.lower_substeps = q;
    whole.memory_bytes = plans.iter().map(|p| p.memory_bytes).sum();
    let lp = &plans[lim];
    whole.dt_max_s = own[lim].dt_max_s;
    whole.dt_cfl_s = lp.dt_cfl_s;
    whole.damping_dt_factor = lp.damping_dt_factor;
    whole.vp_max_m_s = plans.iter().map(|p| p.vp_max_m_s).fold(0.0, f64::max);
    whole.dt_limiting_layer = lp.dt_limiting_layer.clone();
    whole.courant = plans.iter().map(|p| p.courant).fold(0.0, f64::max);
    let worst = plans
        .iter()
        .min_by(|a, b| {
            a.min_points_per_wavelength
                .total_cmp(&b.min_points_per_wavelength)
        })
        .expect("at least one block");
    whole.min_points_per_wavelength = worst.min_points_per_wavelength;
    whole.ppw_limiting_layer = worst.ppw_limiting_layer.clone();
    // each layer at the spacing of the coarsest block it reaches into
    whole.layers = ground
        .all()
        .filter_map(|m| {
            plans
                .iter()
                .rev()
                .find_map(|p| p.layers.iter().find(|q| q.name == m.name))
                .cloned()
        })
        .collect();
    let bottom = &plans[last];
    whole.pml_cells[4] = bottom.pml_cells[4];
    whole.blocks = plans.iter().flat_map(|p| p.blocks.clone()).collect();
    // the top block's restrictions block 1 keeps at its own steps
    if let Some(g1) = geos.get(1) {
        let kept = 4 * crate::fd::multirate::kept_values(q, g1);
        whole.memory_bytes += kept;
        whole.blocks[1].memory_bytes += kept;
    }
    Ok((whole, plans))
}
