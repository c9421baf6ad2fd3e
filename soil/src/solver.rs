//! The time-stepping [`Simulation`].
//!
//! One step is an ordered list of stages over explicit state:
//! 1. velocity update: interior scheme and, inside the CPML layers, the
//!    memory variables and their correction, fused per row (module `kernel`),
//!    over runs of y planes in parallel,
//! 2. loads (point sources on the top vz row),
//! 3. velocity boundaries (dashpots / rigid),
//! 4. velocity ghosts (free-surface images, symmetry plane, periodic),
//! 5. stress update (free-surface row, Rayleigh beta term or constant-Q
//!    memory variables) and its CPML
//!    corrections, fused the same way,
//! 6. stress ghosts,
//! 7. record (receivers, surface displacement, surface peaks),
//! 8. blow-up check every `blowup_check_steps` steps.

#![allow(
    clippy::needless_range_loop,
    clippy::too_many_arguments,
    clippy::type_complexity,
    clippy::manual_memcpy
)]

use rayon::prelude::*;
use serde::Serialize;
use thiserror::Error;

use std::sync::Arc;

use crate::fd::interface::Interface;
use crate::fd::layout;
use crate::kernel::{self, Regs, StressItem, VelItem};
use crate::load::{PointSource, WheelLoad, weights_1d};
use crate::model::{Geometry, Ground, HALO, Plan, stack_plan};
use crate::spec::{ReceiverSpec, SoilSpec, validate_receivers};
use crate::{BuildError, Parallelism};

/// Convert a grid (depth-down) vertical quantity to z up. The only place the
/// axis flips.
#[inline]
pub fn grid_to_z_up(v_down: f64) -> f64 {
    -v_down
}

/// Blow-up of the time stepping.
#[derive(Debug, Clone, Error)]
#[error(
    "soil solver blew up at step {step} (t = {time_s:.6} s): {field} = {value} at x = {x_m:.3} m, y = {y_m:.3} m, depth = {depth_m:.3} m"
)]
pub struct BlowUp {
    /// Step number.
    pub step: u64,
    /// Time (s).
    pub time_s: f64,
    /// Field name.
    pub field: &'static str,
    /// Offending value (m/s).
    pub value: f64,
    /// Location x (m).
    pub x_m: f64,
    /// Location y (m).
    pub y_m: f64,
    /// Location depth (m).
    pub depth_m: f64,
}

/// Recorded velocities of one receiver (m/s, z up).
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SurfaceMotion {
    /// Vertical displacement (m), positive up.
    pub uz_m: f64,
    /// Vertical velocity (m/s), positive up.
    pub vz_m_s: f64,
}

/// Peak surface velocities since the last reset on the surface grid.
#[derive(Debug, Clone, Serialize)]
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
#[derive(Debug, Clone, Serialize)]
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

#[derive(Clone)]
enum Exec {
    Seq,
    Pool(Arc<rayon::ThreadPool>),
}

impl Exec {
    /// Run `f` inside the pool; its argument says whether rayon's parallel
    /// iterators may be used.
    fn install<R: Send>(&self, f: impl FnOnce(bool) -> R + Send) -> R {
        match self {
            Exec::Seq => f(false),
            Exec::Pool(p) => p.install(|| f(true)),
        }
    }

    fn for_each<T: Send, F: Fn(T) + Sync + Send>(&self, items: Vec<T>, f: F) {
        match self {
            Exec::Seq => items.into_iter().for_each(f),
            Exec::Pool(p) => p.install(|| items.into_par_iter().for_each(f)),
        }
    }
}

/// Kernel coefficients, 2D (depth k, x i) arrays `[k * nx + i]`, already
/// multiplied by dt / h.
#[derive(Debug, Clone, Default)]
pub(crate) struct Coefs {
    pub cvx: Vec<f32>,
    pub cvy: Vec<f32>,
    pub cvz: Vec<f32>,
    /// Normal-stress stiffness C11, C12, C13, C22, C23, C33 (see
    /// [`crate::medium::Stiffness`]).
    pub c11: Vec<f32>,
    pub c12: Vec<f32>,
    pub c13: Vec<f32>,
    pub c22: Vec<f32>,
    pub c23: Vec<f32>,
    pub c33: Vec<f32>,
    /// Shear stiffness at the sxy (C66), sxz (C55) and syz (C44) nodes.
    pub cmxy: Vec<f32>,
    pub cmxz: Vec<f32>,
    pub cmyz: Vec<f32>,
    /// Plane-stress stiffness on the surface row (szz = 0, len nx): the
    /// coefficients of exx and eyy in sxx (ps11, ps12) and syy (ps12, ps22).
    pub ps11: Vec<f32>,
    pub ps12: Vec<f32>,
    pub ps22: Vec<f32>,
    /// P speed across the layers, sqrt(C33 / rho), and S speed, sqrt(C55 /
    /// rho), at normal-stress positions (dashpots).
    pub vp: Vec<f32>,
    pub vs: Vec<f32>,
    /// Density at normal and vz positions (energy).
    pub rho_n: Vec<f32>,
    pub rho_x: Vec<f32>,
    pub rho_z: Vec<f32>,
    /// Moduli for the energy (unrelaxed under constant Q, Pa): the normal
    /// block C11, C12, C13, C22, C23, C33 and the shear moduli.
    pub normal: Vec<[f32; 6]>,
    pub mu_xy: Vec<f32>,
    pub mu_xz: Vec<f32>,
    pub mu_yz: Vec<f32>,
}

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
struct PmlPsi {
    v: [Vec<f32>; 3],
    s: [Vec<f32>; 3],
}

/// The wave-field state.
#[derive(Debug, Clone)]
pub(crate) struct State {
    pub v: [Vec<f32>; 3],
    /// sxx, syy, szz, sxy, sxz, syz.
    pub s: [Vec<f32>; 6],
    /// Previous elastic stress increments (Rayleigh beta term).
    pub prev: Option<[Vec<f32>; 6]>,
    /// Constant-Q memory variables r_l (stress units, at integer times), six
    /// per mechanism (empty without constant Q; one set of six with
    /// coarse-grained memory, each cell's own mechanism).
    pub mem: Vec<[Vec<f32>; 6]>,
}

#[derive(Debug, Clone)]
struct Receiver {
    /// The grid block it lies in (0 = top).
    block: usize,
    taps: [Vec<(usize, f64)>; 3],
}

/// The ground model and its state: the top grid block, which owns the
/// deeper blocks (`lower`, top down) and the interfaces between them
/// (`ifaces[b]` couples block b and b + 1, block 0 being this one).
pub struct Simulation {
    pub(crate) geo: Geometry,
    plan: Plan,
    c: Coefs,
    pub(crate) st: State,
    lower: Vec<Simulation>,
    ifaces: Vec<Interface>,
    pml_info: Vec<PmlInfo>,
    pml_psi: Vec<PmlPsi>,
    exec: Exec,
    /// Work items (runs of consecutive y planes) per big stage.
    chunks: usize,
    pub(crate) kg: kernel::Grid,
    receivers: Vec<Receiver>,
    traces: Vec<Trace>,
    uz: Vec<f64>,
    peak_v: Vec<f64>,
    peak_vz: Vec<f64>,
    step: u64,
    dt: f64,
    a1: f32,
    pub(crate) damp: kernel::Damp,
    fp: (f64, f64),
    blow_every: usize,
    blow_v: f64,
    out_every: usize,
}

/// A zeroed field array. On x86_64 Linux the kernel is asked to back it
/// with transparent huge pages (`madvise(MADV_HUGEPAGE)`; a hint, ignored
/// where THP is off): the stencils walk about twenty rows in different 4 KB
/// pages at once.
fn field(len: usize) -> Vec<f32> {
    let v = vec![0.0f32; len];
    #[cfg(all(target_os = "linux", target_arch = "x86_64"))]
    {
        const HUGE: usize = 2 << 20;
        let (a, b) = (v.as_ptr() as usize, v.as_ptr() as usize + 4 * len);
        let lo = a.div_ceil(HUGE) * HUGE;
        if b > lo + HUGE {
            let n = (b - lo) / HUGE * HUGE;
            // SAFETY: madvise(2) (syscall 28, MADV_HUGEPAGE = 14) on whole
            // pages inside this live allocation only changes how the kernel
            // backs them; the result is ignored (it is a hint).
            unsafe {
                std::arch::asm!(
                    "syscall",
                    inlateout("rax") 28usize => _,
                    in("rdi") lo,
                    in("rsi") n,
                    in("rdx") 14usize,
                    lateout("rcx") _,
                    lateout("r11") _,
                    options(nostack)
                );
            }
        }
    }
    v
}

fn planes(a: &mut [f32], plane_len: usize, skip: usize, count: usize) -> Vec<&mut [f32]> {
    a.chunks_mut(plane_len).skip(skip).take(count).collect()
}

fn transpose<const N: usize>(vs: [Vec<&mut [f32]>; N]) -> Vec<[&mut [f32]; N]> {
    let n = vs[0].len();
    let mut its = vs.map(|v| v.into_iter());
    (0..n)
        .map(|_| std::array::from_fn(|q| its[q].next().expect("same length")))
        .collect()
}

/// The settings shared by every CPML region.
struct CpmlParams {
    /// Grid spacing (m).
    h: f64,
    /// Largest P speed (m/s).
    vp: f64,
    /// CFS alpha = pi f0 (f0 in Hz).
    f0: f64,
    /// Target reflection coefficient.
    r: f64,
    /// Multiaxial ratio p.
    multiaxial: f64,
    /// Time step (s).
    dt: f64,
}

/// One CPML region along `axis` from node `start`: a layer `cells` thick
/// and its inner edge, `cells + 1` nodes. The memory-variable coefficients
/// (a, b) at integer and half positions (Komatitsch and Martin 2007, with
/// d = d0 rho^2 and the CFS alpha = pi f0) and the multiaxial damping
/// factors (empty when the ratio is 0). `pos` maps a node position relative
/// to `start` (node units) to the distance into the layer in cells.
fn cpml_region(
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

impl Simulation {
    /// Build the model: validate, plan, sample materials, allocate.
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        spec.validate()?;
        validate_receivers(spec, receivers)?;
        let ground = Ground::from_spec(spec)?;
        let blocks = layout::block_specs(spec, &ground)?;
        let geos = layout::geometries(spec, &blocks);
        Self::from_geometries(spec, geos, &ground, receivers, window_s, par)
    }

    /// A one-block model on the given geometry (benchmarks, tests).
    pub(crate) fn from_geometry(
        spec: &SoilSpec,
        geo: Geometry,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        let ground = Ground::from_spec(spec)?;
        Self::from_geometries(spec, vec![geo], &ground, receivers, window_s, par)
    }

    /// The model on grid blocks stacked in depth (top first), sharing one
    /// time step and one thread pool.
    fn from_geometries(
        spec: &SoilSpec,
        geos: Vec<Geometry>,
        ground: &Ground,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        let (whole, plans) = stack_plan(spec, &geos, ground, window_s)?;
        let chunks = match par {
            Parallelism::Sequential => 1,
            Parallelism::Rayon(0) => 4 * rayon::current_num_threads(),
            Parallelism::Rayon(n) => 4 * n,
        };
        let exec = match par {
            Parallelism::Sequential => Exec::Seq,
            Parallelism::Rayon(n) => Exec::Pool(Arc::new(
                rayon::ThreadPoolBuilder::new()
                    .num_threads(n)
                    .build()
                    .map_err(|e| BuildError::Pool(e.to_string()))?,
            )),
        };
        let ifaces: Vec<Interface> = geos
            .windows(2)
            .map(|w| Interface::new(&w[0], &w[1]))
            .collect();
        // every block's CPML is scaled by the whole model's fastest P wave,
        // as on the uniform grid: a block-local speed would change d(x)
        // from one block to the next inside the absorbing layers
        let pml_vp = whole.vp_max_m_s;
        let mut blocks: Vec<Simulation> = geos
            .into_iter()
            .zip(plans)
            .map(|(g, p)| Self::block(spec, g, p, pml_vp, ground, exec.clone(), chunks))
            .collect();
        let mut top = blocks.remove(0);
        top.plan = whole;
        top.lower = blocks;
        top.ifaces = ifaces;
        for rs in receivers {
            // the deepest block whose top lies above the receiver
            let b = top
                .lower
                .iter()
                .rposition(|l| l.geo.z0 < rs.depth_m)
                .map_or(0, |b| b + 1);
            let g = if b == 0 {
                &top.geo
            } else {
                &top.lower[b - 1].geo
            };
            let taps = [(0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.5, 0.0, 0.5)]
                .map(|o| interp_taps(g, rs.x_m, rs.y_m, rs.depth_m, o));
            top.receivers.push(Receiver { block: b, taps });
            top.traces.push(Trace {
                name: rs.name.clone(),
                x_m: rs.x_m,
                y_m: rs.y_m,
                depth_m: rs.depth_m,
                time_s: vec![],
                vx: vec![],
                vy: vec![],
                vz: vec![],
            });
        }
        Ok(top)
    }

    /// One grid block with its own plan, no receivers; `pml_vp_m_s` (m/s)
    /// scales its CPML damping.
    fn block(
        spec: &SoilSpec,
        geo: Geometry,
        plan: Plan,
        pml_vp_m_s: f64,
        ground: &Ground,
        exec: Exec,
        chunks: usize,
    ) -> Self {
        let dt = plan.dt_s;
        let h = geo.h;
        let (nx, nz) = (geo.nx, geo.nz);
        let (alpha, beta) = (plan.rayleigh_alpha_per_s, plan.rayleigh_beta_s);
        let a2 = 1.0 / (1.0 + 0.5 * alpha * dt);
        let a1 = (1.0 - 0.5 * alpha * dt) * a2;
        let mut c = Coefs::default();
        let q = dt / h;
        // stress coefficients carry the unrelaxed moduli under constant Q
        let qm = plan.q_modulus_factor;
        let qs = q * qm;
        for k in 0..nz {
            let di = geo.z0 + k as f64 * h;
            let dh = geo.z0 + (k as f64 + 0.5) * h;
            for i in 0..nx {
                let xi = geo.x_of(i as f64);
                let xh = geo.x_of(i as f64 + 0.5);
                let n = ground.average(xh, di, h);
                let cn = n.c.normal();
                for (v, x) in [
                    &mut c.c11, &mut c.c12, &mut c.c13, &mut c.c22, &mut c.c23, &mut c.c33,
                ]
                .into_iter()
                .zip(cn)
                {
                    v.push((qs * x) as f32);
                }
                c.cvy.push((q * a2 / n.rho) as f32);
                c.vp.push((n.c.c33 / n.rho).sqrt() as f32);
                c.vs.push((n.c.c55 / n.rho).sqrt() as f32);
                c.rho_n.push(n.rho as f32);
                c.normal.push(cn.map(|x| (qm * x) as f32));
                if k == 0 {
                    let (p11, p12, p22) = n.c.plane_stress();
                    c.ps11.push((qs * p11) as f32);
                    c.ps12.push((qs * p12) as f32);
                    c.ps22.push((qs * p22) as f32);
                }
                let xy = ground.average(xi, di, h);
                c.cvx.push((q * a2 / xy.rho) as f32);
                c.cmxy.push((qs * xy.c.c66) as f32);
                c.rho_x.push(xy.rho as f32);
                c.mu_xy.push((qm * xy.c.c66) as f32);
                let xz = ground.average(xi, dh, h).c.c55;
                c.cmxz.push((qs * xz) as f32);
                c.mu_xz.push((qm * xz) as f32);
                let yz = ground.average(xh, dh, h);
                c.cmyz.push((qs * yz.c.c44) as f32);
                c.cvz.push((q * a2 / yz.rho) as f32);
                c.rho_z.push(yz.rho as f32);
                c.mu_yz.push((qm * yz.c.c44) as f32);
            }
        }
        let len = geo.len();
        let st = State {
            v: std::array::from_fn(|_| field(len)),
            s: std::array::from_fn(|_| field(len)),
            prev: if beta > 0.0 {
                Some(std::array::from_fn(|_| field(len)))
            } else {
                None
            },
            // coarse grained: one set, each cell's own mechanism
            mem: (0..if plan.q_coarse_grained {
                1
            } else {
                plan.q_relaxation_hz.len()
            })
                .map(|_| std::array::from_fn(|_| field(len)))
                .collect(),
        };
        // CPML regions
        let cp = CpmlParams {
            h,
            vp: pml_vp_m_s,
            f0: spec.pml_f0_hz.unwrap_or(0.5 * spec.f_max_hz),
            r: spec.pml_reflection,
            multiaxial: spec.pml_multiaxial_ratio,
            dt,
        };
        let mut pml_info = vec![];
        let (ny, nzz) = (geo.ny, geo.nz);
        if geo.pml_xlo > 0 {
            let b = geo.pml_xlo as f64;
            pml_info.push(cpml_region(&cp, Axis::X, 0, geo.pml_xlo, |p| b - p));
        }
        if geo.pml_xhi > 0 {
            let start = nx - 1 - geo.pml_xhi;
            pml_info.push(cpml_region(&cp, Axis::X, start, geo.pml_xhi, |p| p));
        }
        if geo.pml_ylo > 0 {
            let b = geo.pml_ylo as f64;
            pml_info.push(cpml_region(&cp, Axis::Y, 0, geo.pml_ylo, |p| b - p));
        }
        if geo.pml_yhi > 0 {
            let start = ny - 1 - geo.pml_yhi;
            pml_info.push(cpml_region(&cp, Axis::Y, start, geo.pml_yhi, |p| p));
        }
        if geo.pml_z > 0 {
            let start = nzz - 1 - geo.pml_z;
            pml_info.push(cpml_region(&cp, Axis::Z, start, geo.pml_z, |p| p));
        }
        let pml_psi = pml_info
            .iter()
            .map(|p| {
                let n = match p.axis {
                    Axis::X => p.count * ny * nzz,
                    Axis::Y => p.count * nx * nzz,
                    Axis::Z => p.count * nx * ny,
                };
                PmlPsi {
                    v: std::array::from_fn(|_| field(n)),
                    s: std::array::from_fn(|_| field(n)),
                }
            })
            .collect();
        let (c1, c2) = if spec.order == 2 {
            (1.0f32, 0.0f32)
        } else {
            (9.0 / 8.0, -1.0 / 24.0)
        };
        let damp = kernel::Damp {
            kb: (beta / dt) as f32,
            q: plan
                .q_relaxation_hz
                .iter()
                .zip(&plan.q_weights)
                .map(|(&f, &y)| {
                    let wd = 2.0 * std::f64::consts::PI * f * dt;
                    let den = 1.0 + 0.5 * wd;
                    (((1.0 - 0.5 * wd) / den) as f32, (-wd / dt * y / den) as f32)
                })
                .collect(),
            qh: (0.5 * dt) as f32,
            cg: plan
                .q_coarse_grained
                .then(|| crate::coarse::row_coefficients(&plan_qfit(&plan), dt, nx)),
        };
        let kg = kernel::Grid {
            nx: geo.nx,
            nz: geo.nz,
            px: geo.padded().0,
            pl: geo.plane_len(),
            c1,
            c2,
            o4: spec.order != 2,
            fs: geo.free_surface,
            simd: kernel::simd_available() && std::env::var_os("ROADVIB_SOIL_NO_SIMD").is_none(),
        };
        Simulation {
            chunks,
            lower: vec![],
            ifaces: vec![],
            kg,
            receivers: vec![],
            traces: vec![],
            uz: vec![0.0; geo.nx * geo.ny],
            peak_v: vec![0.0; geo.nx * geo.ny],
            peak_vz: vec![0.0; geo.nx * geo.ny],
            out_every: plan.output_every_steps,
            geo,
            plan,
            c,
            st,
            pml_info,
            pml_psi,
            exec,
            step: 0,
            dt,
            a1: a1 as f32,
            damp,
            fp: (spec.footprint_x_m, spec.footprint_y_m),
            blow_every: spec.blowup_check_steps,
            blow_v: spec.blowup_velocity_m_s,
        }
    }

    fn wrap(&self, n: i64, len: usize, periodic: bool) -> Option<usize> {
        if periodic {
            Some(n.rem_euclid(len as i64) as usize)
        } else if n >= 0 && (n as usize) < len {
            Some(n as usize)
        } else {
            None
        }
    }

    /// Whether the AVX2 + FMA kernels run (detected at build; the
    /// environment variable `ROADVIB_SOIL_NO_SIMD` forces the baseline ones).
    pub fn simd(&self) -> bool {
        self.kg.simd
    }

    /// The plan.
    pub fn plan(&self) -> &Plan {
        &self.plan
    }
    /// Time step (s).
    pub fn dt_s(&self) -> f64 {
        self.dt
    }
    /// Substeps per coupling window.
    pub fn substeps_per_window(&self) -> usize {
        self.plan.substeps_per_window
    }
    /// Current time (s): stresses at n dt.
    pub fn time_s(&self) -> f64 {
        self.step as f64 * self.dt
    }
    /// Steps taken since the last reset.
    pub fn steps(&self) -> u64 {
        self.step
    }
    /// Recorded traces.
    pub fn traces(&self) -> &[Trace] {
        &self.traces
    }

    /// Discretise wheel loads into point sources on the top vz row
    /// (weight = force share in N).
    pub fn discretise(&self, loads: &[WheelLoad]) -> Vec<PointSource> {
        let g = &self.geo;
        let mut out = vec![];
        for l in loads {
            let wx = weights_1d(l.x_m, l.footprint_x_m, g.x0, 0.5, g.h);
            let wy = weights_1d(l.y_m, l.footprint_y_m, g.y0, 0.0, g.h);
            for &(i, a) in &wx {
                let Some(i) = self.wrap(i, g.nx, g.periodic_x) else {
                    continue;
                };
                for &(j, b) in &wy {
                    let Some(j) = self.wrap(j, g.ny, g.periodic_y) else {
                        continue;
                    };
                    out.push(PointSource {
                        index: g.idx(i as isize, j as isize, 0),
                        i,
                        weight: a * b * l.force_n,
                    });
                }
            }
        }
        out
    }

    /// Advance one coupling window of `n_substeps` steps, loads linearly
    /// interpolated (force and position) from `start` to `end`; the load
    /// applied in substep s is the one at t0 + s dt.
    pub fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
        n_substeps: usize,
    ) -> Result<(), BlowUp> {
        assert_eq!(
            start.len(),
            end.len(),
            "start and end load lists must correspond index by index"
        );
        for s in 0..n_substeps {
            let f = s as f64 / n_substeps as f64;
            let loads: Vec<WheelLoad> = start.iter().zip(end).map(|(a, b)| a.lerp(b, f)).collect();
            let src = self.discretise(&loads);
            self.step_with(&src)?;
        }
        Ok(())
    }

    /// One time step with the given point sources (N, pushing down).
    pub fn step_with(&mut self, src: &[PointSource]) -> Result<(), BlowUp> {
        self.half_step_velocity(src);
        self.half_step_stress();
        self.stage_record();
        self.finish_step()
    }

    /// Stages 1-4 in every block, then the velocity ghost rows across the
    /// block interfaces.
    fn half_step_velocity(&mut self, src: &[PointSource]) {
        self.stage_velocity();
        for b in &mut self.lower {
            b.stage_velocity();
        }
        self.stage_loads(src);
        self.stage_velocity_boundary();
        self.stage_velocity_ghosts();
        for b in &mut self.lower {
            b.stage_velocity_boundary();
            b.stage_velocity_ghosts();
        }
        for (b, f) in self.ifaces.iter().enumerate() {
            let (up, low) = pair(&mut self.st, &self.geo, &mut self.lower, b);
            self.exec
                .install(|par| f.velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par));
        }
    }

    /// Stages 5-6 in every block, then the stress ghost rows across the
    /// block interfaces.
    fn half_step_stress(&mut self) {
        self.stage_stress();
        self.stage_stress_ghosts();
        for b in &mut self.lower {
            b.stage_stress();
            b.stage_stress_ghosts();
        }
        for (b, f) in self.ifaces.iter().enumerate() {
            let (up, low) = pair(&mut self.st, &self.geo, &mut self.lower, b);
            self.exec
                .install(|par| f.stress(&mut up.0.s, up.1, &mut low.0.s, low.1, par));
        }
    }

    /// Stage 8: count the step, check for blow-up in every block.
    fn finish_step(&mut self) -> Result<(), BlowUp> {
        self.step += 1;
        for b in &mut self.lower {
            b.step += 1;
        }
        if self.step.is_multiple_of(self.blow_every as u64) {
            self.check_blowup()?;
            for b in &self.lower {
                b.check_blowup()?;
            }
        }
        Ok(())
    }

    /// Stage 1: velocity update of every node, interior scheme and CPML
    /// corrections fused per row ([`kernel`]), over runs of y planes.
    fn stage_velocity(&mut self) {
        let g = &self.geo;
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let pl = g.plane_len();
        let [vx, vy, vz] = &mut self.st.v;
        let [sxx, syy, szz, sxy, sxz, syz] = &self.st.s;
        let s: [&[f32]; 6] = [sxx, syy, szz, sxy, sxz, syz];
        let fields = transpose([
            planes(vx, pl, HALO, ny),
            planes(vy, pl, HALO, ny),
            planes(vz, pl, HALO, ny),
        ]);
        let regs = plane_regs(&self.pml_info, &mut self.pml_psi, ny, nx, nz, true);
        let mut items: Vec<VelItem> = fields
            .into_iter()
            .zip(regs)
            .enumerate()
            .map(|(j, (v, regs))| VelItem { j, v, regs })
            .collect();
        let (kg, c, a1) = (&self.kg, &self.c, self.a1);
        let per = ny.div_ceil(self.chunks).max(1);
        let work: Vec<&mut [VelItem]> = items.chunks_mut(per).collect();
        self.exec
            .for_each(work, |ch| kernel::vel_chunk(kg, c, &s, a1, ch));
    }

    /// Stage 5: stress update (free-surface row, Rayleigh beta term or
    /// constant-Q memory variables) and
    /// CPML corrections, fused per row.
    fn stage_stress(&mut self) {
        let g = &self.geo;
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let pl = g.plane_len();
        let [vx, vy, vz] = &self.st.v;
        let v: [&[f32]; 3] = [vx, vy, vz];
        let [sxx, syy, szz, sxy, sxz, syz] = &mut self.st.s;
        let fields = transpose([
            planes(sxx, pl, HALO, ny),
            planes(syy, pl, HALO, ny),
            planes(szz, pl, HALO, ny),
            planes(sxy, pl, HALO, ny),
            planes(sxz, pl, HALO, ny),
            planes(syz, pl, HALO, ny),
        ]);
        let prev: Vec<Option<[&mut [f32]; 6]>> = match &mut self.st.prev {
            Some(p) => {
                let [p0, p1, p2, p3, p4, p5] = p;
                transpose([
                    planes(p0, pl, HALO, ny),
                    planes(p1, pl, HALO, ny),
                    planes(p2, pl, HALO, ny),
                    planes(p3, pl, HALO, ny),
                    planes(p4, pl, HALO, ny),
                    planes(p5, pl, HALO, ny),
                ])
                .into_iter()
                .map(Some)
                .collect()
            }
            None => (0..ny).map(|_| None).collect(),
        };
        let mut mem: Vec<Vec<[&mut [f32]; 6]>> = (0..ny).map(|_| vec![]).collect();
        for m in self.st.mem.iter_mut() {
            let [p0, p1, p2, p3, p4, p5] = m;
            let t = transpose([
                planes(p0, pl, HALO, ny),
                planes(p1, pl, HALO, ny),
                planes(p2, pl, HALO, ny),
                planes(p3, pl, HALO, ny),
                planes(p4, pl, HALO, ny),
                planes(p5, pl, HALO, ny),
            ]);
            for (j, p) in t.into_iter().enumerate() {
                mem[j].push(p);
            }
        }
        let regs = plane_regs(&self.pml_info, &mut self.pml_psi, ny, nx, nz, false);
        let mut items: Vec<StressItem> = fields
            .into_iter()
            .zip(prev)
            .zip(mem)
            .zip(regs)
            .enumerate()
            .map(|(j, (((s, prev), mem), regs))| StressItem {
                j,
                s,
                prev,
                mem,
                regs,
            })
            .collect();
        let (kg, c, dm) = (&self.kg, &self.c, &self.damp);
        let per = ny.div_ceil(self.chunks).max(1);
        let work: Vec<&mut [StressItem]> = items.chunks_mut(per).collect();
        self.exec
            .for_each(work, |ch| kernel::stress_chunk(kg, c, &v, dm, ch));
    }

    fn stage_loads(&mut self, src: &[PointSource]) {
        let h2 = self.geo.h * self.geo.h;
        let vz = &mut self.st.v[2];
        for s in src {
            // + pushes down = + depth axis (the grid's vz is positive down)
            vz[s.index] += (self.c.cvz[s.i] as f64 * s.weight / h2) as f32;
        }
    }

    fn stage_velocity_boundary(&mut self) {
        let g = self.geo.clone();
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let dt_h = (self.dt / g.h) as f32;
        let damp = |c: f32| {
            let q = c * dt_h;
            (1.0 - 0.5 * q) / (1.0 + 0.5 * q)
        };
        let rigid_lat = g.rigid_lateral;
        let dash_lat = g.dashpot_lateral;
        let cvp = &self.c.vp;
        let cvs = &self.c.vs;
        let [vx, vy, vz] = &mut self.st.v;
        // factor per component: (normal component index), apply
        let mut face = |i: usize, j: usize, k: usize, normal: usize, rigid: bool| {
            let id = g.idx(i as isize, j as isize, k as isize);
            let m = k * nx + i;
            if rigid {
                vx[id] = 0.0;
                vy[id] = 0.0;
                vz[id] = 0.0;
            } else {
                let (fp, fs) = (damp(cvp[m]), damp(cvs[m]));
                vx[id] *= if normal == 0 { fp } else { fs };
                vy[id] *= if normal == 1 { fp } else { fs };
                vz[id] *= if normal == 2 { fp } else { fs };
            }
        };
        if (rigid_lat || dash_lat) && !g.periodic_x {
            for j in 0..ny {
                for k in 0..nz {
                    face(nx - 1, j, k, 0, rigid_lat);
                    if !g.x_sym {
                        face(0, j, k, 0, rigid_lat);
                    }
                }
            }
        }
        if (rigid_lat || dash_lat) && !g.periodic_y {
            for i in 0..nx {
                for k in 0..nz {
                    face(i, 0, k, 1, rigid_lat);
                    face(i, ny - 1, k, 1, rigid_lat);
                }
            }
        }
        if g.rigid_bottom || g.dashpot_bottom {
            for j in 0..ny {
                for i in 0..nx {
                    face(i, j, nz - 1, 2, g.rigid_bottom);
                }
            }
        }
    }

    fn stage_velocity_ghosts(&mut self) {
        let g = &self.geo;
        let (nx, ny) = (g.nx, g.ny);
        let (px, _, _) = g.padded();
        let pl = g.plane_len();
        let nz = g.nz;
        let (x_sym, per_x) = (g.x_sym, g.periodic_x);
        let [vx, vy, vz] = &mut self.st.v;
        let items = transpose([
            planes(vx, pl, HALO, ny),
            planes(vy, pl, HALO, ny),
            planes(vz, pl, HALO, ny),
        ]);
        let row = move |k: isize| ((k + HALO as isize) as usize) * px + HALO;
        let fs = g.free_surface;
        self.exec.for_each(items, |[vx, vy, vz]| {
            // free surface: vx, vy symmetric about k = 0; vz(-1/2) = vz(1/2)
            let (r1, rm1, r0) = (row(1), row(-1), row(0));
            if fs {
                vx.copy_within(r1..r1 + nx, rm1);
                vy.copy_within(r1..r1 + nx, rm1);
                vz.copy_within(r0..r0 + nx, rm1);
            }
            for k in -1..nz as isize {
                let b = row(k);
                if x_sym {
                    vx[b] = 0.0;
                    vx[b - 1] = -vx[b + 1];
                    vx[b - 2] = -vx[b + 2];
                    for f in [&mut *vy, &mut *vz] {
                        f[b - 1] = f[b];
                        f[b - 2] = f[b + 1];
                    }
                } else if per_x {
                    for f in [&mut *vx, &mut *vy, &mut *vz] {
                        f[b - 1] = f[b + nx - 1];
                        f[b - 2] = f[b + nx - 2];
                        f[b + nx] = f[b];
                        f[b + nx + 1] = f[b + 1];
                    }
                }
            }
        });
        if g.periodic_y {
            for f in self.st.v.iter_mut() {
                periodic_planes(f, pl, ny);
            }
        }
    }

    fn stage_stress_ghosts(&mut self) {
        let g = &self.geo;
        let (nx, ny) = (g.nx, g.ny);
        let (px, _, _) = g.padded();
        let pl = g.plane_len();
        let nz = g.nz;
        let (x_sym, per_x) = (g.x_sym, g.periodic_x);
        let [sxx, syy, szz, sxy, sxz, syz] = &mut self.st.s;
        let items = transpose([
            planes(sxx, pl, HALO, ny),
            planes(syy, pl, HALO, ny),
            planes(szz, pl, HALO, ny),
            planes(sxy, pl, HALO, ny),
            planes(sxz, pl, HALO, ny),
            planes(syz, pl, HALO, ny),
        ]);
        let row = move |k: isize| ((k + HALO as isize) as usize) * px + HALO;
        let fs = g.free_surface;
        self.exec.for_each(items, |[sxx, syy, szz, sxy, sxz, syz]| {
            let (r0, r1, r2, rm1, rm2) = (row(0), row(1), row(2), row(-1), row(-2));
            if fs {
                for i in 0..nx {
                    szz[r0 + i] = 0.0;
                    szz[rm1 + i] = -szz[r1 + i];
                    szz[rm2 + i] = -szz[r2 + i];
                    sxz[rm1 + i] = -sxz[r0 + i];
                    sxz[rm2 + i] = -sxz[r1 + i];
                    syz[rm1 + i] = -syz[r0 + i];
                    syz[rm2 + i] = -syz[r1 + i];
                }
            }
            for k in 0..nz as isize {
                let b = row(k);
                if x_sym {
                    for f in [&mut *sxx, &mut *syy, &mut *szz, &mut *syz] {
                        f[b - 1] = f[b];
                        f[b - 2] = f[b + 1];
                    }
                    for f in [&mut *sxy, &mut *sxz] {
                        f[b] = 0.0;
                        f[b - 1] = -f[b + 1];
                        f[b - 2] = -f[b + 2];
                    }
                } else if per_x {
                    for f in [
                        &mut *sxx, &mut *syy, &mut *szz, &mut *sxy, &mut *sxz, &mut *syz,
                    ] {
                        f[b - 1] = f[b + nx - 1];
                        f[b - 2] = f[b + nx - 2];
                        f[b + nx] = f[b];
                        f[b + nx + 1] = f[b + 1];
                    }
                }
            }
        });
        if g.periodic_y {
            for f in self.st.s.iter_mut() {
                periodic_planes(f, pl, ny);
            }
        }
    }

    fn stage_record(&mut self) {
        let g = &self.geo;
        let (nx, ny) = (g.nx, g.ny);
        let [vx, vy, vz] = &self.st.v;
        let lower = &self.lower;
        let dt = self.dt;
        let sy = g.plane_len();
        for j in 0..ny {
            let b = g.idx(0, j as isize, 0);
            for i in 0..nx {
                let id = b + i;
                let w = vz[id] as f64;
                let m = j * nx + i;
                self.uz[m] += dt * w;
                let ux = 0.5 * (vx[id] + vx[id + 1]) as f64;
                let uy = 0.5 * (vy[id] + vy[id - sy]) as f64;
                let sp = (ux * ux + uy * uy + w * w).sqrt();
                if sp > self.peak_v[m] {
                    self.peak_v[m] = sp;
                }
                if w.abs() > self.peak_vz[m] {
                    self.peak_vz[m] = w.abs();
                }
            }
        }
        if self.step.is_multiple_of(self.out_every as u64) {
            let t = (self.step as f64 + 0.5) * dt;
            for (rc, tr) in self.receivers.iter().zip(self.traces.iter_mut()) {
                let v = if rc.block == 0 {
                    &self.st.v
                } else {
                    &lower[rc.block - 1].st.v
                };
                let val = |c: usize| {
                    rc.taps[c]
                        .iter()
                        .map(|&(id, w)| w * v[c][id] as f64)
                        .sum::<f64>()
                };
                tr.time_s.push(t);
                tr.vx.push(val(0));
                tr.vy.push(val(1));
                tr.vz.push(grid_to_z_up(val(2)));
            }
        }
    }

    fn check_blowup(&self) -> Result<(), BlowUp> {
        let sum: f64 = self
            .st
            .v
            .iter()
            .map(|f| f.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>())
            .sum();
        if sum.is_finite() && sum.sqrt() <= self.blow_v {
            return Ok(());
        }
        let g = &self.geo;
        let names = ["vx", "vy", "vz"];
        let (mut best, mut bc, mut bid) = (-1.0f64, 0, 0);
        let phys = |id: usize| {
            let (px, _, pz) = g.padded();
            let (i, k, j) = (id % px, (id / px) % pz, id / (px * pz));
            (HALO..HALO + g.nx).contains(&i)
                && (HALO..HALO + g.nz).contains(&k)
                && (HALO..HALO + g.ny).contains(&j)
        };
        'outer: for (c, f) in self.st.v.iter().enumerate() {
            for (id, &x) in f.iter().enumerate().filter(|(id, _)| phys(*id)) {
                if !x.is_finite() {
                    (best, bc, bid) = (x as f64, c, id);
                    break 'outer;
                }
                if (x as f64).abs() > best {
                    (best, bc, bid) = ((x as f64).abs(), c, id);
                }
            }
        }
        let (px, _, pz) = g.padded();
        let i = (bid % px) as f64 - HALO as f64;
        let k = ((bid / px) % pz) as f64 - HALO as f64;
        let j = (bid / (px * pz)) as f64 - HALO as f64;
        let off = [(0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.5, 0.0, 0.5)][bc];
        Err(BlowUp {
            step: self.step,
            time_s: self.time_s(),
            field: names[bc],
            value: best,
            x_m: g.x_of(i + off.0),
            y_m: g.y_of(j + off.1),
            depth_m: g.z0 + (k + off.2) * g.h,
        })
    }

    /// Surface vertical displacement and velocity averaged over the spec
    /// footprint at each (x, y) (z up). In the half domain x < 0 mirrors.
    pub fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<SurfaceMotion> {
        let g = &self.geo;
        points
            .iter()
            .map(|&(x, y)| {
                let x = if g.x_sym { x.abs() } else { x };
                let wx = weights_1d(x, self.fp.0, g.x0, 0.5, g.h);
                let wy = weights_1d(y, self.fp.1, g.y0, 0.0, g.h);
                let (mut u, mut v, mut ws) = (0.0, 0.0, 0.0);
                for &(i, a) in &wx {
                    let i = if g.x_sym && i < 0 { -1 - i } else { i };
                    let Some(i) = self.wrap(i, g.nx, g.periodic_x) else {
                        continue;
                    };
                    for &(j, b) in &wy {
                        let Some(j) = self.wrap(j, g.ny, g.periodic_y) else {
                            continue;
                        };
                        let w = a * b;
                        u += w * self.uz[j * g.nx + i];
                        v += w * self.st.v[2][g.idx(i as isize, j as isize, 0)] as f64;
                        ws += w;
                    }
                }
                if ws > 0.0 {
                    u /= ws;
                    v /= ws;
                }
                SurfaceMotion {
                    uz_m: grid_to_z_up(u),
                    vz_m_s: grid_to_z_up(v),
                }
            })
            .collect()
    }

    /// Column and row indices of the physical surface grid: the top vz
    /// row's nodes, x at (i + 1/2) h, y at j h, inside the physical extent.
    fn surface_indices(&self) -> (Vec<usize>, Vec<usize>) {
        let g = &self.geo;
        let (xr, yr) = (self.plan.x_range_m, self.plan.y_range_m);
        let tol = 1e-9 * g.h;
        let is = (0..g.nx)
            .filter(|&i| {
                let x = g.x_of(i as f64 + 0.5);
                x >= xr.0 - tol && x <= xr.1 + tol
            })
            .collect();
        let js = (0..g.ny)
            .filter(|&j| {
                let y = g.y_of(j as f64);
                y >= yr.0 - tol && y <= yr.1 + tol
            })
            .collect();
        (is, js)
    }

    /// Peak surface |v| and |vz| since the last reset (physical part only;
    /// nodes of the top vz row, x at (i + 1/2) h, y at j h).
    pub fn surface_peak_velocity(&self) -> SurfacePeaks {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let mut pv = vec![];
        let mut pz = vec![];
        for &j in &js {
            for &i in &is {
                pv.push(self.peak_v[j * g.nx + i]);
                pz.push(self.peak_vz[j * g.nx + i]);
            }
        }
        SurfacePeaks {
            x_m: is.iter().map(|&i| g.x_of(i as f64 + 0.5)).collect(),
            y_m: js.iter().map(|&j| g.y_of(j as f64)).collect(),
            peak_speed_m_s: pv,
            peak_vz_m_s: pz,
        }
    }

    /// The vertical surface velocity now (m/s, z up), on the grid of
    /// [`Self::surface_peak_velocity`].
    pub fn surface_vz(&self) -> SurfaceField {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let vz = &self.st.v[2];
        let mut v = Vec::with_capacity(is.len() * js.len());
        for &j in &js {
            for &i in &is {
                v.push(grid_to_z_up(vz[g.idx(i as isize, j as isize, 0)] as f64));
            }
        }
        SurfaceField {
            time_s: self.time_s(),
            x_m: is.iter().map(|&i| g.x_of(i as f64 + 0.5)).collect(),
            y_m: js.iter().map(|&j| g.y_of(j as f64)).collect(),
            vz_m_s: v,
        }
    }

    /// The velocity now in the physical volume (m/s; x, y, z with z up),
    /// the three components averaged to the normal-stress nodes (x at
    /// (i + 1/2) h, y at j h, depth k h; at the surface row the top vz row
    /// is used, as for the receivers).
    pub fn volume_velocity(&self) -> VolumeField {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let tol = 1e-9 * g.h;
        let nk = (0..g.nz)
            .take_while(|&k| k as f64 * g.h <= self.plan.depth_m + tol)
            .count();
        let [vx, vy, vz] = &self.st.v;
        let mut v = Vec::with_capacity(is.len() * js.len() * nk);
        // VTK order: x fastest, then y, then z from the deepest row up.
        for k in (0..nk as isize).rev() {
            for &j in &js {
                for &i in &is {
                    let id = g.idx(i as isize, j as isize, k);
                    let ux = 0.5 * (vx[id] + vx[id + 1]);
                    let uy = 0.5 * (vy[id] + vy[g.idx(i as isize, j as isize - 1, k)]);
                    let uz = if k == 0 {
                        vz[id]
                    } else {
                        0.5 * (vz[id] + vz[g.idx(i as isize, j as isize, k - 1)])
                    };
                    v.push([ux, uy, grid_to_z_up(uz as f64) as f32]);
                }
            }
        }
        VolumeField {
            time_s: self.time_s(),
            h_m: g.h,
            x0_m: g.x_of(is.first().map_or(0.0, |&i| i as f64 + 0.5)),
            y0_m: g.y_of(js.first().map_or(0.0, |&j| j as f64)),
            nx: is.len(),
            ny: js.len(),
            nz: nk,
            v_m_s: v,
        }
    }

    /// Back to rest without rebuilding: fields, memory variables, traces,
    /// surface arrays, time = 0.
    pub fn reset(&mut self) {
        for f in self.st.v.iter_mut().chain(self.st.s.iter_mut()) {
            f.fill(0.0);
        }
        if let Some(p) = &mut self.st.prev {
            for f in p.iter_mut() {
                f.fill(0.0);
            }
        }
        for f in self.st.mem.iter_mut().flatten() {
            f.fill(0.0);
        }
        for p in &mut self.pml_psi {
            for f in p.v.iter_mut().chain(p.s.iter_mut()) {
                f.fill(0.0);
            }
        }
        for t in &mut self.traces {
            t.time_s.clear();
            t.vx.clear();
            t.vy.clear();
            t.vz.clear();
        }
        self.uz.fill(0.0);
        self.peak_v.fill(0.0);
        self.peak_vz.fill(0.0);
        self.step = 0;
        for b in &mut self.lower {
            b.reset();
        }
    }

    /// Reset only the surface peak maps.
    pub fn reset_peaks(&mut self) {
        self.peak_v.fill(0.0);
        self.peak_vz.fill(0.0);
    }

    // ---- test / diagnostic helpers ----

    /// Set vz (grid, depth down) from a function of depth, everywhere.
    #[cfg(test)]
    pub(crate) fn set_vz_profile(&mut self, f: impl Fn(f64) -> f64) {
        self.set_v_profile(2, f);
    }

    /// Set velocity component `c` (0 vx, 1 vy, 2 vz; grid axes, depth down)
    /// from a function of depth (m), in every block.
    #[cfg(test)]
    pub(crate) fn set_v_profile(&mut self, c: usize, f: impl Fn(f64) -> f64) {
        let off = crate::fd::interface::V_OFFSETS[c][2];
        let fill = |b: &mut Simulation| {
            let g = b.geo.clone();
            for j in 0..g.ny {
                for k in 0..g.nz {
                    let v = f(g.z0 + (k as f64 + off) * g.h) as f32;
                    for i in 0..g.nx {
                        b.st.v[c][g.idx(i as isize, j as isize, k as isize)] = v;
                    }
                }
            }
            b.stage_velocity_boundary();
            b.stage_velocity_ghosts();
        };
        fill(self);
        for b in &mut self.lower {
            fill(b);
        }
        for (b, f) in self.ifaces.iter().enumerate() {
            let (up, low) = pair(&mut self.st, &self.geo, &mut self.lower, b);
            self.exec
                .install(|par| f.velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par));
        }
    }

    /// Set every velocity and stress component from `f(component, x, y,
    /// depth)` (components 0-2 vx, vy, vz in m/s, 3-8 sxx, syy, szz, sxy,
    /// sxz, syz in Pa; grid axes, depth down, positions in m at each
    /// component's staggered node), in every block, then fill the boundary,
    /// ghost and interface rows.
    #[cfg(test)]
    pub(crate) fn set_state(&mut self, f: impl Fn(usize, f64, f64, f64) -> f64) {
        use crate::fd::interface::{S_OFFSETS, V_OFFSETS};
        let fill = |b: &mut Simulation| {
            let g = b.geo.clone();
            for c in 0..9 {
                let (off, field) = if c < 3 {
                    (V_OFFSETS[c], &mut b.st.v[c])
                } else {
                    (S_OFFSETS[c - 3], &mut b.st.s[c - 3])
                };
                for j in 0..g.ny {
                    let y = g.y_of(j as f64 + off[1]);
                    for k in 0..g.nz {
                        let d = g.z0 + (k as f64 + off[2]) * g.h;
                        for i in 0..g.nx {
                            let x = g.x_of(i as f64 + off[0]);
                            field[g.idx(i as isize, j as isize, k as isize)] = f(c, x, y, d) as f32;
                        }
                    }
                }
            }
            b.stage_velocity_boundary();
            b.stage_velocity_ghosts();
            b.stage_stress_ghosts();
        };
        fill(self);
        for b in &mut self.lower {
            fill(b);
        }
        for (b, f) in self.ifaces.iter().enumerate() {
            let (up, low) = pair(&mut self.st, &self.geo, &mut self.lower, b);
            self.exec.install(|par| {
                f.velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par);
                f.stress(&mut up.0.s, up.1, &mut low.0.s, low.1, par);
            });
        }
    }

    /// Grid block `b`, 0 the top one (this).
    #[cfg(test)]
    fn nth_block(&self, b: usize) -> &Simulation {
        if b == 0 { self } else { &self.lower[b - 1] }
    }

    /// Block `b`'s (0 = top) geometry, and field `c` (0-2 velocities, 3-8
    /// stresses, as [`Self::set_state`]) with its staggered offset (cells).
    #[cfg(test)]
    pub(crate) fn block_field(&self, b: usize, c: usize) -> (&Geometry, [f64; 3], &[f32]) {
        use crate::fd::interface::{S_OFFSETS, V_OFFSETS};
        let blk = self.nth_block(b);
        let (off, f) = if c < 3 {
            (V_OFFSETS[c], &blk.st.v[c])
        } else {
            (S_OFFSETS[c - 3], &blk.st.s[c - 3])
        };
        (&blk.geo, off, f)
    }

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

    /// The discrete energy of every block (J), as [`Self::step_energy`]
    /// but summed over the blocks (the overlap plane counted twice).
    #[cfg(test)]
    pub(crate) fn step_energy_all(&mut self, src: &[PointSource]) -> Result<f64, BlowUp> {
        let saved: Vec<_> = std::iter::once(&*self)
            .chain(self.lower.iter())
            .map(|b| (b.st.v.clone(), b.st.s.clone(), b.st.mem.clone()))
            .collect();
        self.half_step_velocity(src);
        let e: f64 = std::iter::once(&*self)
            .chain(self.lower.iter())
            .zip(&saved)
            .map(|(b, (v, s, m))| b.energy_with(v, s, m))
            .sum();
        self.half_step_stress();
        self.stage_record();
        self.finish_step()?;
        Ok(e)
    }

    /// Strain energy of the current stresses plus kinetic energy as the
    /// product of two velocity states (staggered-consistent energy when
    /// `v_prev` is v^{n-1/2} and the current velocities v^{n+1/2}).
    #[cfg(test)]
    pub(crate) fn energy_with(
        &self,
        v_prev: &[Vec<f32>; 3],
        stresses: &[Vec<f32>; 6],
        mem: &[[Vec<f32>; 6]],
    ) -> f64 {
        let g = &self.geo;
        let c = &self.c;
        let h3 = g.h * g.h * g.h;
        // constant Q (generalised Maxwell body, springs M_R and M_U Y_l):
        // W = 1/2 tau S_R tau + sum_l 1/2 r_l S_U r_l / (w_l^2 Y_l),
        // tau = sigma + sum_l r_l / w_l, S_R = S_U / (1 - sum Y)
        let wl: Vec<f64> = self
            .plan
            .q_relaxation_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect();
        let yl = &self.plan.q_weights;
        let relax = 1.0 / (1.0 - yl.iter().sum::<f64>());
        // coarse grained: the cell's one mechanism, weight 8 Y_l
        let cells = self
            .plan
            .q_coarse_grained
            .then(|| crate::coarse::cell_mechanisms(&plan_qfit(&self.plan)));
        let mut e = 0.0;
        for j in 0..g.ny {
            for k in 0..g.nz {
                let wz = if k == 0 && g.free_surface { 0.5 } else { 1.0 };
                for i in 0..g.nx {
                    let id = g.idx(i as isize, j as isize, k as isize);
                    let m = k * g.nx + i;
                    let kin = wz
                        * c.rho_x[m] as f64
                        * self.st.v[0][id] as f64
                        * v_prev[0][id] as f64
                        + wz * c.rho_n[m] as f64 * self.st.v[1][id] as f64 * v_prev[1][id] as f64
                        + c.rho_z[m] as f64 * self.st.v[2][id] as f64 * v_prev[2][id] as f64;
                    // 1/2 sigma S_U sigma with the surface and staggering weights
                    let w = |t: [f64; 6]| {
                        let [sxx, syy, szz, sxy, sxz, syz] = t;
                        let wn = crate::medium::normal_energy(
                            c.normal[m].map(|x| x as f64),
                            [sxx, syy, szz],
                        );
                        let ws = wz * sxy * sxy / (2.0 * c.mu_xy[m] as f64)
                            + sxz * sxz / (2.0 * c.mu_xz[m] as f64)
                            + syz * syz / (2.0 * c.mu_yz[m] as f64);
                        wz * wn + ws
                    };
                    let mut tau: [f64; 6] = std::array::from_fn(|q| stresses[q][id] as f64);
                    let mut wmem = 0.0;
                    let mut relax = relax;
                    for (l, r) in mem.iter().enumerate() {
                        let (wl, yl) = match &cells {
                            Some(cm) => cm[crate::coarse::mechanism_of(i, j, k)],
                            None => (wl[l], yl[l]),
                        };
                        if cells.is_some() {
                            relax = 1.0 / (1.0 - yl);
                        }
                        let rl: [f64; 6] = std::array::from_fn(|q| r[q][id] as f64);
                        for q in 0..6 {
                            tau[q] += rl[q] / wl;
                        }
                        wmem += w(rl) / (wl * wl * yl);
                    }
                    let ws = if mem.is_empty() {
                        w(tau)
                    } else {
                        relax * w(tau) + wmem
                    };
                    e += 0.5 * kin + ws;
                }
            }
        }
        e * h3
    }

    /// One step that also returns the conserved discrete energy E^n =
    /// 1/2 v^{n-1/2} M v^{n+1/2} + 1/2 sigma^n S sigma^n (J).
    #[cfg(test)]
    pub(crate) fn step_energy(&mut self, src: &[PointSource]) -> Result<f64, BlowUp> {
        let v_prev = self.st.v.clone();
        let s_now = self.st.s.clone();
        let mem_now = self.st.mem.clone();
        self.stage_velocity();
        self.stage_loads(src);
        self.stage_velocity_boundary();
        self.stage_velocity_ghosts();
        let e = self.energy_with(&v_prev, &s_now, &mem_now);
        self.stage_stress();
        self.stage_stress_ghosts();
        self.stage_record();
        self.step += 1;
        if self.step.is_multiple_of(self.blow_every as u64) {
            self.check_blowup()?;
        }
        Ok(e)
    }
}

/// Trilinear taps of a staggered component at (x, y, depth) with offsets o
/// in the block of geometry `g`.
fn interp_taps(g: &Geometry, x: f64, y: f64, d: f64, o: (f64, f64, f64)) -> Vec<(usize, f64)> {
    let fi = (x - g.x0) / g.h - o.0;
    let fj = (y - g.y0) / g.h - o.1;
    let fk = (d - g.z0) / g.h - o.2;
    // above the first node of a depth-staggered component (vz at h/2):
    // linear extrapolation from the two nodes below, not the image
    let (i0, j0, k0) = (fi.floor(), fj.floor(), fk.floor().max(0.0));
    let (wx, wy, wz) = (fi - i0, fj - j0, fk - k0);
    let mut taps = vec![];
    for (di, ax) in [(0, 1.0 - wx), (1, wx)] {
        for (dj, ay) in [(0, 1.0 - wy), (1, wy)] {
            for (dk, az) in [(0, 1.0 - wz), (1, wz)] {
                let w = ax * ay * az;
                if w == 0.0 {
                    continue;
                }
                let i = i0 as i64 + di;
                let j = j0 as i64 + dj;
                let k = (k0 as i64 + dk).min(g.nz as i64 - 1);
                let i = if g.periodic_x {
                    Some(i.rem_euclid(g.nx as i64))
                } else {
                    Some(i.clamp(-2, g.nx as i64 + 1))
                };
                let j = if g.periodic_y {
                    Some(j.rem_euclid(g.ny as i64))
                } else {
                    Some(j.clamp(-2, g.ny as i64 + 1))
                };
                if let (Some(i), Some(j)) = (i, j) {
                    taps.push((g.idx(i as isize, j as isize, k as isize), w));
                }
            }
        }
    }
    taps
}

/// The states and geometries of blocks b (upper) and b + 1 (lower), block 0
/// being the top block (`st`, `geo`) and block b >= 1 `lower[b - 1]`.
fn pair<'a>(
    st: &'a mut State,
    geo: &'a Geometry,
    lower: &'a mut [Simulation],
    b: usize,
) -> ((&'a mut State, &'a Geometry), (&'a mut State, &'a Geometry)) {
    if b == 0 {
        let l = &mut lower[0];
        ((st, geo), (&mut l.st, &l.geo))
    } else {
        let (a, c) = lower.split_at_mut(b);
        let (u, l) = (&mut a[b - 1], &mut c[0]);
        ((&mut u.st, &u.geo), (&mut l.st, &l.geo))
    }
}

/// The constant-Q fit as the plan states it.
fn plan_qfit(plan: &Plan) -> crate::model::QFit {
    crate::model::QFit {
        omega: plan
            .q_relaxation_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect(),
        y: plan.q_weights.clone(),
        modulus_factor: plan.q_modulus_factor,
        max_error: plan.q_fit_max_error,
    }
}

fn periodic_planes(f: &mut [f32], pl: usize, ny: usize) {
    let p = |j: isize| ((j + HALO as isize) as usize) * pl;
    let ny = ny as isize;
    for (dst, src) in [(-1, ny - 1), (-2, ny - 2), (ny, 0), (ny + 1, 1)] {
        let (d, s) = (p(dst), p(src));
        f.copy_within(s..s + pl, d);
    }
}

/// The CPML memory-variable rows of every y plane (empty outside the layers).
fn plane_regs<'a>(
    info: &'a [PmlInfo],
    psi: &'a mut [PmlPsi],
    ny: usize,
    nx: usize,
    nz: usize,
    velocity: bool,
) -> Vec<Regs<'a>> {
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
                let pl = nx * nz;
                let t = transpose([
                    planes(a, pl, 0, inf.count),
                    planes(b, pl, 0, inf.count),
                    planes(c, pl, 0, inf.count),
                ]);
                for (jj, p) in t.into_iter().enumerate() {
                    per_plane[inf.start + jj].push((inf, p));
                }
            }
        }
    }
    per_plane
}
