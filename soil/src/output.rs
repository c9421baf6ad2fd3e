//! The results both soil engines give (FD and layered): receiver traces,
//! surface motion under the wheels, surface peaks and snapshots, in the
//! physics.md axes (x from the road centre line, y along the road, z up).

use serde::{Deserialize, Serialize};

/// Convert a grid (depth-down) vertical quantity to z up. The only place the
/// axis flips.
#[inline]
pub fn grid_to_z_up(v_down: f64) -> f64 {
    -v_down
}

/// Recorded velocities of one receiver (m/s, z up).
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct Trace {
    /// Receiver name.
    pub name: String,
    /// x (m).
    pub x_m: f64,
    /// y (m).
    pub y_m: f64,
    /// Depth (m).
    pub depth_m: f64,
    /// Sample times (s); velocities live at half steps, t = (n + 1/2) dt.
    pub time_s: Vec<f64>,
    /// Transverse velocity (m/s), positive away from the road centre.
    pub vx: Vec<f64>,
    /// Longitudinal velocity (m/s).
    pub vy: Vec<f64>,
    /// Vertical velocity (m/s), positive up.
    pub vz: Vec<f64>,
}

/// Surface motion under a footprint (z up).
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
pub struct FootprintMotion {
    /// Vertical displacement (m), positive up.
    pub uz_m: f64,
    /// Vertical velocity (m/s), positive up.
    pub vz_m_s: f64,
}

/// Peak surface velocities since the last reset on the surface grid.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SurfacePeaks {
    /// x of the columns (m).
    pub x_m: Vec<f64>,
    /// y of the rows (m).
    pub y_m: Vec<f64>,
    /// Peak |v| (m/s), row-major `[iy * x_m.len() + ix]`.
    pub peak_speed_m_s: Vec<f64>,
    /// Peak |vz| (m/s), same layout.
    pub peak_vz_m_s: Vec<f64>,
}

/// The vertical surface velocity at one instant on the surface grid.
#[derive(Debug, Clone, Serialize, Deserialize)]
pub struct SurfaceField {
    /// Simulated time since the last reset (s).
    pub time_s: f64,
    /// x of the columns (m).
    pub x_m: Vec<f64>,
    /// y of the rows (m).
    pub y_m: Vec<f64>,
    /// Vertical velocity (m/s, z up), row-major `[iy * x_m.len() + ix]`.
    pub vz_m_s: Vec<f64>,
}

/// The velocity at one instant in the physical volume, on a uniform grid.
#[derive(Debug, Clone)]
pub struct VolumeField {
    /// Simulated time since the last reset (s).
    pub time_s: f64,
    /// Grid spacing (m).
    pub h_m: f64,
    /// x of the first column (m).
    pub x0_m: f64,
    /// y of the first row (m).
    pub y0_m: f64,
    /// Points along x.
    pub nx: usize,
    /// Points along y.
    pub ny: usize,
    /// Points in depth; the surface is the last.
    pub nz: usize,
    /// (vx, vy, vz) in m/s, z up; index `(kz * ny + iy) * nx + ix` with
    /// `kz = 0` at depth `(nz - 1) h` and `kz = nz - 1` at the surface.
    pub v_m_s: Vec<[f32; 3]>,
}
