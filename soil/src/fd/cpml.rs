//! Convolutional PML (Komatitsch & Martin 2007, with the CFS alpha and a
//! multiaxial velocity damping): the regions along each absorbing face,
//! their memory-variable coefficients, and the per-plane rows the kernels
//! update.

use super::Simulation;
use super::exec::{field, planes, transpose};
use crate::kernel::Regs;
use crate::model::Geometry;

#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Axis {
    X,
    Y,
    Z,
}

/// CPML region: profile along its axis.
#[derive(Debug, Clone)]
pub(crate) struct PmlInfo {
    pub axis: Axis,
    pub start: usize,
    pub count: usize,
    pub a_int: Vec<f32>,
    pub b_int: Vec<f32>,
    pub a_half: Vec<f32>,
    pub b_half: Vec<f32>,
    /// Multiaxial damping factors exp(-gamma dt) of the velocities per step,
    /// at integer and half positions (empty: classical CPML; see
    /// `cpml_region`).
    pub g_int: Vec<f32>,
    pub g_half: Vec<f32>,
}

/// CPML memory variables of one region: 3 for the velocity stage, 3 for the
/// stress stage.
#[derive(Debug, Clone)]
pub(super) struct PmlPsi {
    pub(super) v: [Vec<f32>; 3],
    pub(super) s: [Vec<f32>; 3],
}

/// The settings shared by every CPML region.
pub(super) struct CpmlParams {
    /// Grid spacing (m).
    pub(super) h: f64,
    /// Largest P speed (m/s).
    pub(super) vp: f64,
    /// CFS alpha = pi f0 (f0 in Hz).
    pub(super) f0: f64,
    /// Target reflection coefficient.
    pub(super) r: f64,
    /// Multiaxial ratio p.
    pub(super) multiaxial: f64,
    /// Time step (s).
    pub(super) dt: f64,
}

/// One CPML region along `axis` from node `start`: a layer `cells` thick
/// and its inner edge, `cells + 1` nodes. The memory-variable coefficients
/// (a, b) at integer and half positions (Komatitsch and Martin 2007, with
/// d = d0 rho^2 and the CFS alpha = pi f0) and the multiaxial damping
/// factors (empty when the ratio is 0). `pos` maps a node position relative
/// to `start` (node units) to the distance into the layer in cells.
pub(super) fn cpml_region(
    p: &CpmlParams,
    axis: Axis,
    start: usize,
    cells: usize,
    pos: impl Fn(f64) -> f64,
) -> PmlInfo {
    // The profile follows this block's own layer: a coarse block's layer
    // has fewer cells of a larger spacing over the same metres, so d(x) is
    // the same function of position in every block.
    let (npml, count) = (cells as f64, cells + 1);
    let d0 = -3.0 * p.vp * p.r.ln() / (2.0 * npml * p.h);
    let coef = |dist_cells: f64| {
        let rho = (dist_cells / npml).max(0.0);
        let d = d0 * rho * rho;
        // alpha stays at its maximum through the layer: where alpha = 0
        // (the outer edge, in the usual linear taper) the stretching
        // 1 + d / (alpha + i w) is unbounded at w = 0 and a static or slowly
        // varying load makes the layer's displacement grow with time
        // (measured: a moving static wheel load put a late, growing signal
        // at 16 m). With alpha > 0 everywhere the zero-frequency stretch is
        // the finite 1 + d / alpha.
        let al = std::f64::consts::PI * p.f0;
        let b = (-(d + al) * p.dt).exp();
        let a = if d > 0.0 {
            d / (d + al) * (b - 1.0)
        } else {
            0.0
        };
        // The multiaxial damping p d0 rho^4 of the velocities (a viscous
        // body force -rho gamma v): it damps the motion in every direction,
        // also parallel to the layer, which is what stops the growing modes
        // (the idea of the multiaxial PML); it is not matched, so it rises
        // slower than d, staying small where waves enter (measured on
        // `pml_reflection_small_vs_large_domain`, p 0.1: 0.22% with rho^4,
        // 1.1% with rho^2 (on velocities and stresses)) and strong in the
        // outer part of the layer, where the growing modes of the classical
        // CPML were found. It leaves static fields alone (v = 0).
        let gamma = p.multiaxial * d0 * rho.powi(4);
        (a as f32, b as f32, (-gamma * p.dt).exp() as f32)
    };
    let mut r = PmlInfo {
        axis,
        start,
        count,
        a_int: vec![],
        b_int: vec![],
        a_half: vec![],
        b_half: vec![],
        g_int: vec![],
        g_half: vec![],
    };
    for ii in 0..count {
        let (a, b, g) = coef(pos(ii as f64));
        r.a_int.push(a);
        r.b_int.push(b);
        r.g_int.push(g);
        let (a, b, g) = coef(pos(ii as f64 + 0.5));
        r.a_half.push(a);
        r.b_half.push(b);
        r.g_half.push(g);
    }
    if p.multiaxial == 0.0 {
        r.g_int.clear();
        r.g_half.clear();
    }
    r
}

/// The CPML regions of a block of geometry `geo` (each absorbing face), and
/// their zeroed memory variables.
pub(super) fn regions(cp: &CpmlParams, geo: &Geometry) -> (Vec<PmlInfo>, Vec<PmlPsi>) {
    let (nx, ny, nzz) = (geo.nx, geo.ny, geo.nz);
    let stored = geo.stored();
    let held = stored.1 - stored.0;
    // each absorbing face: its axis, cells, the nodes along the axis and
    // whether it is the low end (the depth has only its bottom face)
    let faces = [
        (Axis::X, geo.pml_xlo, nx, true),
        (Axis::X, geo.pml_xhi, nx, false),
        (Axis::Y, geo.pml_ylo, ny, true),
        (Axis::Y, geo.pml_yhi, ny, false),
        (Axis::Z, geo.pml_z, nzz, false),
    ];
    let mut pml_info = vec![];
    for (axis, cells, n, low) in faces {
        if cells == 0 {
            continue;
        }
        // the depth into the layer of node position p along the axis, in cells
        let b = cells as f64;
        let into = move |p: f64| if low { b - p } else { p };
        let start = if low { 0 } else { n - 1 - cells };
        pml_info.push(cpml_region(cp, axis, start, cells, into));
    }
    let pml_psi = pml_info
        .iter()
        .map(|p| {
            // the memory variables of the y planes the block holds
            let n = match p.axis {
                Axis::X => p.count * held * nzz,
                Axis::Y => {
                    let (a, b) = y_span(p, stored);
                    (b - a) * nx * nzz
                }
                Axis::Z => p.count * nx * held,
            };
            PmlPsi {
                v: std::array::from_fn(|_| field(n)),
                s: std::array::from_fn(|_| field(n)),
            }
        })
        .collect();
    (pml_info, pml_psi)
}

/// The y planes [first, end) of region `p` (along y) among the planes
/// `stored` a block holds (empty where they do not meet).
fn y_span(p: &PmlInfo, stored: (usize, usize)) -> (usize, usize) {
    let a = p.start.max(stored.0);
    (a, (p.start + p.count).min(stored.1).max(a))
}

/// The CPML memory-variable rows of every y plane the block holds,
/// `stored` = [first, end) (empty outside the layers); item q is plane
/// first + q.
pub(super) fn plane_regs<'a>(
    info: &'a [PmlInfo],
    psi: &'a mut [PmlPsi],
    stored: (usize, usize),
    nx: usize,
    nz: usize,
    velocity: bool,
) -> Vec<Regs<'a>> {
    let ny = stored.1 - stored.0;
    let mut per_plane: Vec<Regs<'a>> = (0..ny).map(|_| vec![]).collect();
    for (inf, ps) in info.iter().zip(psi.iter_mut()) {
        let arrs = if velocity { &mut ps.v } else { &mut ps.s };
        let [a, b, c] = arrs;
        match inf.axis {
            Axis::X | Axis::Z => {
                let pl = if inf.axis == Axis::X {
                    inf.count * nz
                } else {
                    inf.count * nx
                };
                let t = transpose([
                    planes(a, pl, 0, ny),
                    planes(b, pl, 0, ny),
                    planes(c, pl, 0, ny),
                ]);
                for (j, p) in t.into_iter().enumerate() {
                    per_plane[j].push((inf, p));
                }
            }
            Axis::Y => {
                let (pl, (first, end)) = (nx * nz, y_span(inf, stored));
                let t = transpose([
                    planes(a, pl, 0, end - first),
                    planes(b, pl, 0, end - first),
                    planes(c, pl, 0, end - first),
                ]);
                for (jj, p) in t.into_iter().enumerate() {
                    per_plane[first - stored.0 + jj].push((inf, p));
                }
            }
        }
    }
    per_plane
}

impl Simulation {
    /// The CPML damping of block `b` (0 = top), node by node: the axis, the
    /// node's position along it (m; depth for z) and its memory-variable
    /// coefficients (a, b), integer and half positions alike.
    #[cfg(test)]
    pub(crate) fn pml_profile(&self, b: usize) -> Vec<(Axis, f64, f32, f32)> {
        let blk = self.nth_block(b);
        let g = &blk.geo;
        let mut out = vec![];
        for p in &blk.pml_info {
            let pos = |n: f64| match p.axis {
                Axis::X => g.x_of(n),
                Axis::Y => g.y_of(n),
                Axis::Z => g.z0 + n * g.h,
            };
            for ii in 0..p.count {
                let n = (p.start + ii) as f64;
                out.push((p.axis, pos(n), p.a_int[ii], p.b_int[ii]));
                out.push((p.axis, pos(n + 0.5), p.a_half[ii], p.b_half[ii]));
            }
        }
        out
    }
}
