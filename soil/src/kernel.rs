//! Fused row kernels of the two big stages.
//!
//! One pass over the grid per stage: for each row (fixed y plane j and
//! depth k, contiguous along x) the interior update of all components and,
//! if the row crosses a CPML layer, the memory-variable update and its
//! correction, while the row's neighbours are still in L1. Rows are visited
//! in depth blocks of [`Tuning::k_block_rows`] rows over a run of
//! consecutive y planes (the y-stencil planes stay in L2 between their four
//! uses).
//!
//! Every kernel is compiled twice: with AVX2 + FMA (chosen at run time when
//! the CPU has them, [`simd_available`]) and for the baseline target, where
//! `a * b + c` is not fused (a library `fmaf` call would be slow). The two
//! differ in rounding only.

#![allow(
    clippy::too_many_arguments,
    clippy::needless_range_loop,
    clippy::manual_memcpy
)]

use crate::fd::block::Coefs;
use crate::fd::cpml::{Axis, PmlInfo};
use crate::model::HALO;

/// How the two big stages walk the grid: speed only, never the physics
/// (the two builds differ in rounding only).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Tuning {
    /// Depth rows per cache block: rows k0..k0 + n of every plane of a work
    /// item are done before the next n (16 fits the y-stencil planes of the
    /// validation grid in a 1 MB L2).
    pub k_block_rows: std::num::NonZeroUsize,
    /// Run the AVX2 + FMA build where the CPU has it ([`simd_available`]);
    /// false forces the baseline build.
    pub simd: bool,
}

impl Default for Tuning {
    fn default() -> Self {
        Tuning {
            k_block_rows: std::num::NonZeroUsize::new(16).expect("16 > 0"),
            simd: true,
        }
    }
}

/// The stress stage's row scratch: six stress increments and their sum,
/// `nx` long each (used with damping only); one per work item, allocated
/// with the block.
pub(crate) type Scratch = [Vec<f32>; 7];

/// A work item's scratch for a row of `nx` nodes.
pub(crate) fn scratch(nx: usize) -> Scratch {
    std::array::from_fn(|_| vec![0.0; nx])
}

/// Per-plane CPML memory-variable rows: (region, its three arrays in plane j).
pub(crate) type Regs<'a> = Vec<(&'a PmlInfo, [&'a mut [f32]; 3])>;

/// Whether the AVX2 + FMA kernels can run on this CPU.
pub fn simd_available() -> bool {
    #[cfg(target_arch = "x86_64")]
    {
        std::arch::is_x86_feature_detected!("avx2") && std::arch::is_x86_feature_detected!("fma")
    }
    #[cfg(not(target_arch = "x86_64"))]
    {
        false
    }
}

/// Flush-to-zero and denormals-are-zero on this thread while alive (x86_64
/// MXCSR bits 15 and 6), the previous mode restored on drop. Waves leave
/// exponentially small tails ahead of their fronts and in the CPML; in the
/// subnormal range (< 1.2e-38) every operation on them costs ~100 cycles,
/// which made long runs 1.6x slower than short ones. Flushing them changes
/// nothing physical.
struct FlushDenormals {
    #[cfg(target_arch = "x86_64")]
    saved: u32,
}

impl FlushDenormals {
    fn new() -> Self {
        #[cfg(target_arch = "x86_64")]
        {
            let mut saved: u32 = 0;
            // SAFETY: stmxcsr/ldmxcsr only read/write the 4-byte operand and
            // the SSE control register (SSE is part of the x86_64 baseline).
            unsafe {
                std::arch::asm!("stmxcsr [{}]", in(reg) &mut saved, options(nostack));
                let mode = saved | 0x8040;
                std::arch::asm!("ldmxcsr [{}]", in(reg) &mode, options(nostack, readonly));
            }
            FlushDenormals { saved }
        }
        #[cfg(not(target_arch = "x86_64"))]
        {
            FlushDenormals {}
        }
    }
}

impl Drop for FlushDenormals {
    fn drop(&mut self) {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as in `new`, restoring the saved control word.
        unsafe {
            std::arch::asm!("ldmxcsr [{}]", in(reg) &self.saved, options(nostack, readonly));
        }
    }
}

/// Grid sizes and difference coefficients shared by all rows.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    pub nx: usize,
    pub nz: usize,
    /// Padded row length.
    pub px: usize,
    /// Padded plane length.
    pub pl: usize,
    pub c1: f32,
    pub c2: f32,
    /// 4th order (else 2nd, c1 = 1).
    pub o4: bool,
    /// Row k = 0 is the free surface (plane-stress normal stresses, szz
    /// not updated); false in the deeper grid blocks.
    pub fs: bool,
    /// Use the AVX2 + FMA build (only ever set where the CPU has it).
    pub simd: bool,
    /// Depth rows per cache block ([`Tuning::k_block_rows`]).
    pub kb: usize,
}

/// Where row k of plane j lies in the padded field arrays.
#[derive(Clone, Copy)]
struct Row {
    /// Nodes in the row.
    n: usize,
    /// Index of the row's first node within its plane.
    lo: usize,
    /// Index of the row's first node in the whole field.
    g0: usize,
    /// Index of the row's first node in the (x, depth) material arrays.
    rw: usize,
    /// Strides to the next plane (y) and the next row (depth).
    sy: isize,
    sz: isize,
}

impl Grid {
    #[inline(always)]
    fn row(&self, j: usize, k: usize) -> Row {
        let lo = (k + HALO) * self.px + HALO;
        Row {
            n: self.nx,
            lo,
            g0: (j + HALO) * self.pl + lo,
            rw: k * self.nx,
            sy: self.pl as isize,
            sz: self.px as isize,
        }
    }
}

/// One y plane of the velocity stage.
pub(crate) struct VelItem<'a> {
    pub j: usize,
    pub v: [&'a mut [f32]; 3],
    pub regs: Regs<'a>,
}

/// One y plane of the stress stage (`prev`: Rayleigh beta increments;
/// `mem`: constant-Q memory variables, one set of six per mechanism). The
/// state of the damping is only ever read at the node it belongs to, so
/// `prev` and `mem` hold the plane's own nodes without halo: row k starts
/// at k nx (the material arrays' layout).
pub(crate) struct StressItem<'a> {
    pub j: usize,
    pub s: [&'a mut [f32]; 6],
    pub prev: Option<[&'a mut [f32]; 6]>,
    pub mem: Vec<[&'a mut [f32]; 6]>,
    pub regs: Regs<'a>,
}

/// Damping of the stress stage: 0 none, 1 Rayleigh (beta term), 2 constant Q.
pub(crate) const DAMP_NONE: u8 = 0;
/// See [`DAMP_NONE`].
pub(crate) const DAMP_RAYLEIGH: u8 = 1;
/// See [`DAMP_NONE`].
pub(crate) const DAMP_Q: u8 = 2;

/// Stress-stage damping constants.
#[derive(Debug, Clone, Default)]
pub(crate) struct Damp {
    /// Rayleigh beta / dt.
    pub kb: f32,
    /// Constant Q, per mechanism (a, b): r' = a r + b D, with D the elastic
    /// (unrelaxed) stress increment of the step.
    pub q: Vec<(f32, f32)>,
    /// dt / 2: sigma' = sigma + D + dt/2 sum_l (r_l + r_l').
    pub qh: f32,
    /// Coarse-grained constant Q ([`crate::coarse`]): one mechanism per
    /// cell, (a, b) per node of a row for each row parity j % 2 + 2 (k % 2)
    /// (along a row the mechanism alternates with i % 2); `q` is then unused
    /// and there is one set of memory variables.
    pub cg: Option<[(Vec<f32>, Vec<f32>); 4]>,
}

#[inline(always)]
fn fm<const F: bool>(a: f32, b: f32, c: f32) -> f32 {
    if F { a.mul_add(b, c) } else { a * b + c }
}

#[inline(always)]
fn row(a: &[f32], g: usize, off: isize, n: usize) -> &[f32] {
    &a[(g as isize + off) as usize..][..n]
}

/// The four taps of a staggered difference along stride s at row start g0:
/// forward (between node and node + s) or backward;
/// d = c1 (t0 - t1) + c2 (t2 - t3).
#[inline(always)]
fn taps(src: &[f32], g0: usize, s: isize, n: usize, fwd: bool) -> [&[f32]; 4] {
    if fwd {
        [
            row(src, g0, s, n),
            row(src, g0, 0, n),
            row(src, g0, 2 * s, n),
            row(src, g0, -s, n),
        ]
    } else {
        [
            row(src, g0, 0, n),
            row(src, g0, -s, n),
            row(src, g0, s, n),
            row(src, g0, -2 * s, n),
        ]
    }
}

#[inline(always)]
fn d<const F: bool, const O4: bool>(t: &[&[f32]; 4], i: usize, c1: f32, c2: f32) -> f32 {
    let a = c1 * (t[0][i] - t[1][i]);
    if O4 {
        fm::<F>(c2, t[2][i] - t[3][i], a)
    } else {
        a
    }
}

/// A CPML profile value: per node (x layers) or one per row (y, z layers).
trait Prof: Copy {
    fn at(self, i: usize) -> f32;
}
impl Prof for f32 {
    #[inline(always)]
    fn at(self, _: usize) -> f32 {
        self
    }
}
impl Prof for &[f32] {
    #[inline(always)]
    fn at(self, i: usize) -> f32 {
        self[i]
    }
}

/// psi = b psi + a d.
#[inline(always)]
fn psi<const F: bool, const O4: bool, P: Prof>(
    q: &mut [f32],
    a: P,
    b: P,
    t: [&[f32]; 4],
    c1: f32,
    c2: f32,
) {
    for i in 0..q.len() {
        let dd = d::<F, O4>(&t, i, c1, c2);
        q[i] = fm::<F>(b.at(i), q[i], a.at(i) * dd);
    }
}

/// dst += coef q.
#[inline(always)]
fn axpy<const F: bool>(dst: &mut [f32], coef: &[f32], q: &[f32]) {
    let n = q.len();
    let (dst, coef) = (&mut dst[..n], &coef[..n]);
    for i in 0..n {
        dst[i] = fm::<F>(coef[i], q[i], dst[i]);
    }
}

/// dst *= f.
#[inline(always)]
fn scale<P: Prof>(dst: &mut [f32], f: P) {
    for i in 0..dst.len() {
        dst[i] *= f.at(i);
    }
}

/// The multiaxial damping of the CPML on the velocity rows of row k of
/// plane j (`fields`: rows from the row's first node; `stag`: per field
/// whether it sits at half positions along x, y and depth). Only the
/// velocities: damping the stresses as well would make the layer a Maxwell
/// body that creeps under a static wheel load (measured on the coarse
/// FD-against-layered case: relative RMS at 16 m 22.8% against 17.4% with
/// the velocities alone); the step only removes kinetic energy.
#[inline(always)]
fn multiaxial<const N: usize>(
    g: &Grid,
    j: usize,
    k: usize,
    fields: [&mut [f32]; N],
    stag: [[bool; 3]; N],
    regs: &Regs<'_>,
) {
    let n = g.nx;
    let mut fields = fields;
    for (info, _) in regs.iter() {
        if info.g_int.is_empty() {
            continue;
        }
        let gsel = |half: bool| if half { &info.g_half } else { &info.g_int };
        for (f, st) in fields.iter_mut().zip(stag) {
            match info.axis {
                Axis::X => {
                    let m = info.count;
                    scale(&mut f[info.start..][..m], &gsel(st[0])[..m]);
                }
                Axis::Y => scale(&mut f[..n], gsel(st[1])[j - info.start]),
                Axis::Z => {
                    if k >= info.start {
                        scale(&mut f[..n], gsel(st[2])[k - info.start]);
                    }
                }
            }
        }
    }
}

/// Velocity rows k of one plane: interior then CPML corrections.
#[inline(always)]
fn vel_row<const F: bool, const O4: bool>(
    g: &Grid,
    c: &Coefs,
    s: &[&[f32]; 6],
    a1: f32,
    j: usize,
    k: usize,
    v: &mut [&mut [f32]; 3],
    regs: &mut Regs<'_>,
) {
    let r = g.row(j, k);
    vel_interior::<F, O4>(g, c, s, a1, r, v);
    vel_pml::<F, O4>(g, c, s, j, k, r, v, regs);
}

/// The velocity row's update by the stress divergence (all nodes).
#[inline(always)]
fn vel_interior<const F: bool, const O4: bool>(
    g: &Grid,
    c: &Coefs,
    s: &[&[f32]; 6],
    a1: f32,
    r: Row,
    v: &mut [&mut [f32]; 3],
) {
    let Row {
        n,
        lo,
        g0,
        rw,
        sy,
        sz,
        ..
    } = r;
    let (c1, c2) = (g.c1, g.c2);
    let [sxx, syy, szz, sxy, sxz, syz] = *s;
    {
        let tx = taps(sxx, g0, 1, n, false);
        let ty = taps(sxy, g0, sy, n, false);
        let tz = taps(sxz, g0, sz, n, false);
        let cf = &c.cvx[rw..][..n];
        let vv = &mut v[0][lo..][..n];
        for i in 0..n {
            let dd = d::<F, O4>(&tx, i, c1, c2)
                + d::<F, O4>(&ty, i, c1, c2)
                + d::<F, O4>(&tz, i, c1, c2);
            vv[i] = fm::<F>(cf[i], dd, a1 * vv[i]);
        }
    }
    {
        let tx = taps(sxy, g0, 1, n, true);
        let ty = taps(syy, g0, sy, n, true);
        let tz = taps(syz, g0, sz, n, false);
        let cf = &c.cvy[rw..][..n];
        let vv = &mut v[1][lo..][..n];
        for i in 0..n {
            let dd = d::<F, O4>(&tx, i, c1, c2)
                + d::<F, O4>(&ty, i, c1, c2)
                + d::<F, O4>(&tz, i, c1, c2);
            vv[i] = fm::<F>(cf[i], dd, a1 * vv[i]);
        }
    }
    {
        let tx = taps(sxz, g0, 1, n, true);
        let ty = taps(syz, g0, sy, n, false);
        let tz = taps(szz, g0, sz, n, true);
        let cf = &c.cvz[rw..][..n];
        let vv = &mut v[2][lo..][..n];
        for i in 0..n {
            let dd = d::<F, O4>(&tx, i, c1, c2)
                + d::<F, O4>(&ty, i, c1, c2)
                + d::<F, O4>(&tz, i, c1, c2);
            vv[i] = fm::<F>(cf[i], dd, a1 * vv[i]);
        }
    }
}

/// The velocity row's CPML corrections (the row's nodes inside an
/// absorbing layer), then the multiaxial ones.
#[allow(clippy::too_many_arguments)]
#[inline(always)]
fn vel_pml<const F: bool, const O4: bool>(
    g: &Grid,
    c: &Coefs,
    s: &[&[f32]; 6],
    j: usize,
    k: usize,
    r: Row,
    v: &mut [&mut [f32]; 3],
    regs: &mut Regs<'_>,
) {
    let Row {
        n,
        lo,
        g0,
        rw,
        sy,
        sz,
        ..
    } = r;
    let (c1, c2) = (g.c1, g.c2);
    let [sxx, syy, szz, sxy, sxz, syz] = *s;
    for (info, [p0, p1, p2]) in regs.iter_mut() {
        match info.axis {
            Axis::X => {
                let m = info.count;
                let (l2, h2, r2, pr) = (lo + info.start, g0 + info.start, rw + info.start, k * m);
                let (ai, bi) = (&info.a_int[..m], &info.b_int[..m]);
                let (ah, bh) = (&info.a_half[..m], &info.b_half[..m]);
                let (q0, q1, q2) = (&mut p0[pr..][..m], &mut p1[pr..][..m], &mut p2[pr..][..m]);
                psi::<F, O4, _>(q0, ai, bi, taps(sxx, h2, 1, m, false), c1, c2);
                psi::<F, O4, _>(q1, ah, bh, taps(sxy, h2, 1, m, true), c1, c2);
                psi::<F, O4, _>(q2, ah, bh, taps(sxz, h2, 1, m, true), c1, c2);
                axpy::<F>(&mut v[0][l2..], &c.cvx[r2..], q0);
                axpy::<F>(&mut v[1][l2..], &c.cvy[r2..], q1);
                axpy::<F>(&mut v[2][l2..], &c.cvz[r2..], q2);
            }
            Axis::Y => {
                let jj = j - info.start;
                let pr = k * n;
                let (ai, bi, ah, bh) = (
                    info.a_int[jj],
                    info.b_int[jj],
                    info.a_half[jj],
                    info.b_half[jj],
                );
                let (q0, q1, q2) = (&mut p0[pr..][..n], &mut p1[pr..][..n], &mut p2[pr..][..n]);
                psi::<F, O4, _>(q0, ai, bi, taps(sxy, g0, sy, n, false), c1, c2);
                psi::<F, O4, _>(q1, ah, bh, taps(syy, g0, sy, n, true), c1, c2);
                psi::<F, O4, _>(q2, ai, bi, taps(syz, g0, sy, n, false), c1, c2);
                axpy::<F>(&mut v[0][lo..], &c.cvx[rw..], q0);
                axpy::<F>(&mut v[1][lo..], &c.cvy[rw..], q1);
                axpy::<F>(&mut v[2][lo..], &c.cvz[rw..], q2);
            }
            Axis::Z => {
                if k < info.start {
                    continue;
                }
                let kk = k - info.start;
                let pr = kk * n;
                let (ai, bi, ah, bh) = (
                    info.a_int[kk],
                    info.b_int[kk],
                    info.a_half[kk],
                    info.b_half[kk],
                );
                let (q0, q1, q2) = (&mut p0[pr..][..n], &mut p1[pr..][..n], &mut p2[pr..][..n]);
                psi::<F, O4, _>(q0, ai, bi, taps(sxz, g0, sz, n, false), c1, c2);
                psi::<F, O4, _>(q1, ai, bi, taps(syz, g0, sz, n, false), c1, c2);
                psi::<F, O4, _>(q2, ah, bh, taps(szz, g0, sz, n, true), c1, c2);
                axpy::<F>(&mut v[0][lo..], &c.cvx[rw..], q0);
                axpy::<F>(&mut v[1][lo..], &c.cvy[rw..], q1);
                axpy::<F>(&mut v[2][lo..], &c.cvz[rw..], q2);
            }
        }
    }
    let [v0, v1, v2] = v;
    multiaxial(
        g,
        j,
        k,
        [&mut v0[lo..], &mut v1[lo..], &mut v2[lo..]],
        [
            [false, false, false],
            [true, true, false],
            [true, false, true],
        ],
        regs,
    );
}

/// s += inc, or with the Rayleigh beta term s += inc + kb (inc - prev),
/// prev = inc.
#[inline(always)]
fn apply<const F: bool>(s: &mut [f32], inc: &[f32], p: Option<&mut [f32]>, kb: f32) {
    let n = inc.len();
    let s = &mut s[..n];
    match p {
        None => {
            for i in 0..n {
                s[i] += inc[i];
            }
        }
        Some(p) => {
            let p = &mut p[..n];
            for i in 0..n {
                s[i] += fm::<F>(kb, inc[i] - p[i], inc[i]);
                p[i] = inc[i];
            }
        }
    }
}

/// Constant Q: r_l' = a_l r_l + b_l inc for each mechanism, then
/// s += inc + h sum_l (r_l + r_l') (trapezoidal in time, second order);
/// coarse grained (`cg`), the one mechanism of each node with its own
/// (a, b).
#[inline(always)]
fn apply_q<const F: bool>(
    s: &mut [f32],
    inc: &[f32],
    mem: &mut [[&mut [f32]; 6]],
    comp: usize,
    rw: usize,
    dm: &Damp,
    cg: Option<(&[f32], &[f32])>,
    acc: &mut [f32],
) {
    let n = inc.len();
    if let Some((a, b)) = cg {
        // coarse grained: the cell's own mechanism, per-node constants
        let (s, a, b) = (&mut s[..n], &a[..n], &b[..n]);
        let r = &mut mem[0][comp][rw..][..n];
        for i in 0..n {
            let rn = fm::<F>(a[i], r[i], b[i] * inc[i]);
            s[i] += fm::<F>(dm.qh, r[i] + rn, inc[i]);
            r[i] = rn;
        }
        return;
    }
    let (s, acc) = (&mut s[..n], &mut acc[..n]);
    acc.fill(0.0);
    for (m, &(a, b)) in mem.iter_mut().zip(&dm.q) {
        let r = &mut m[comp][rw..][..n];
        for i in 0..n {
            let rn = fm::<F>(a, r[i], b * inc[i]);
            acc[i] += r[i] + rn;
            r[i] = rn;
        }
    }
    for i in 0..n {
        s[i] += fm::<F>(dm.qh, acc[i], inc[i]);
    }
}

/// The damped update of one stress component from its increment row;
/// `rw`: the row's first node in the damping state (see [`StressItem`]).
#[inline(always)]
fn finish<const F: bool, const D: u8>(
    s: &mut [f32],
    inc: &[f32],
    comp: usize,
    rw: usize,
    prev: &mut Option<[&mut [f32]; 6]>,
    mem: &mut [[&mut [f32]; 6]],
    dm: &Damp,
    cg: Option<(&[f32], &[f32])>,
    acc: &mut [f32],
) {
    if D == DAMP_RAYLEIGH {
        let p = prev.as_mut().expect("Rayleigh increments");
        apply::<F>(s, inc, Some(&mut p[comp][rw..]), dm.kb);
    } else if D == DAMP_Q {
        apply_q::<F>(s, inc, mem, comp, rw, dm, cg, acc);
    }
}

/// Stress row k of one plane: interior (direct update, or through `tmp`
/// with damping when D > 0) then CPML corrections (undamped).
#[inline(always)]
fn stress_row<const F: bool, const O4: bool, const D: u8>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    dm: &Damp,
    j: usize,
    k: usize,
    s: &mut [&mut [f32]; 6],
    prev: &mut Option<[&mut [f32]; 6]>,
    mem: &mut [[&mut [f32]; 6]],
    tmp: &mut Scratch,
    regs: &mut Regs<'_>,
) {
    let r = g.row(j, k);
    let Row { n, lo, rw, .. } = r;
    let nt = if D > 0 { n } else { 0 };
    let [t0, t1, t2, t3, t4, t5, acc] = tmp;
    let acc = &mut acc[..];
    let (t0, t1, t2) = (&mut t0[..nt], &mut t1[..nt], &mut t2[..nt]);
    let (t3, t4, t5) = (&mut t3[..nt], &mut t4[..nt], &mut t5[..nt]);
    stress_normal::<F, O4, D>(g, c, v, k, r, s, [&mut *t0, &mut *t1, &mut *t2]);
    stress_shear::<F, O4, D>(g, c, v, r, s, [&mut *t3, &mut *t4, &mut *t5]);
    // The CPML corrections complete the strain rate in the stretched
    // coordinates. With damping they go into the increments, so that the
    // damping (constant-Q memory variables, Rayleigh's beta term) acts on
    // the whole stretched strain rate: applied to the unstretched part only,
    // the relaxation makes the layer non-passive (measured: a constant-Q
    // pass grew without bound in the bottom PML after 0.7 s).
    if D > 0 {
        stress_pml::<F, O4>(
            g,
            c,
            v,
            j,
            k,
            [&mut *t0, &mut *t1, &mut *t2, &mut *t3, &mut *t4, &mut *t5],
            regs,
        );
        let [sxx, syy, szz, sxy, sxz, syz] = s;
        let cg = dm.cg.as_ref().map(|rows| {
            let (a, b) = &rows[(j & 1) | ((k & 1) << 1)];
            (&a[..], &b[..])
        });
        finish::<F, D>(&mut sxx[lo..][..n], t0, 0, rw, prev, mem, dm, cg, acc);
        finish::<F, D>(&mut syy[lo..][..n], t1, 1, rw, prev, mem, dm, cg, acc);
        if !(g.fs && k == 0) {
            finish::<F, D>(&mut szz[lo..][..n], t2, 2, rw, prev, mem, dm, cg, acc);
        }
        finish::<F, D>(&mut sxy[lo..][..n], t3, 3, rw, prev, mem, dm, cg, acc);
        finish::<F, D>(&mut sxz[lo..][..n], t4, 4, rw, prev, mem, dm, cg, acc);
        finish::<F, D>(&mut syz[lo..][..n], t5, 5, rw, prev, mem, dm, cg, acc);
    } else {
        let [sxx, syy, szz, sxy, sxz, syz] = s;
        stress_pml::<F, O4>(
            g,
            c,
            v,
            j,
            k,
            [
                &mut sxx[lo..][..n],
                &mut syy[lo..][..n],
                &mut szz[lo..][..n],
                &mut sxy[lo..][..n],
                &mut sxz[lo..][..n],
                &mut syz[lo..][..n],
            ],
            regs,
        );
    }
}

/// The normal stresses' elastic increments of the row: added to the
/// stresses (D = 0) or kept in `t` for the damping (D > 0). The free
/// surface's row takes the plane-stress form and szz = 0.
#[inline(always)]
fn stress_normal<const F: bool, const O4: bool, const D: u8>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    k: usize,
    r: Row,
    s: &mut [&mut [f32]; 6],
    [t0, t1, t2]: [&mut [f32]; 3],
) {
    let Row {
        n,
        lo,
        g0,
        rw,
        sy,
        sz,
        ..
    } = r;
    let (c1, c2) = (g.c1, g.c2);
    let [vx, vy, vz] = *v;
    let [sxx, syy, szz, _, _, _] = s;
    let (sxx, syy) = (&mut sxx[lo..][..n], &mut syy[lo..][..n]);
    let tx = taps(vx, g0, 1, n, true);
    let ty = taps(vy, g0, sy, n, false);
    if g.fs && k == 0 {
        let (p11, p12, p22) = (&c.ps11[..n], &c.ps12[..n], &c.ps22[..n]);
        for i in 0..n {
            let ex = d::<F, O4>(&tx, i, c1, c2);
            let ey = d::<F, O4>(&ty, i, c1, c2);
            let a = fm::<F>(p11[i], ex, p12[i] * ey);
            let b = fm::<F>(p22[i], ey, p12[i] * ex);
            if D > 0 {
                (t0[i], t1[i]) = (a, b);
            } else {
                sxx[i] += a;
                syy[i] += b;
            }
        }
        szz[lo..][..n].fill(0.0);
    } else {
        let szz = &mut szz[lo..][..n];
        let tz = taps(vz, g0, sz, n, false);
        let (c11, c12, c13) = (&c.c11[rw..][..n], &c.c12[rw..][..n], &c.c13[rw..][..n]);
        let (c22, c23, c33) = (&c.c22[rw..][..n], &c.c23[rw..][..n], &c.c33[rw..][..n]);
        for i in 0..n {
            let ex = d::<F, O4>(&tx, i, c1, c2);
            let ey = d::<F, O4>(&ty, i, c1, c2);
            let ez = d::<F, O4>(&tz, i, c1, c2);
            let (a, b, e) = (
                fm::<F>(c11[i], ex, fm::<F>(c12[i], ey, c13[i] * ez)),
                fm::<F>(c12[i], ex, fm::<F>(c22[i], ey, c23[i] * ez)),
                fm::<F>(c13[i], ex, fm::<F>(c23[i], ey, c33[i] * ez)),
            );
            if D > 0 {
                (t0[i], t1[i], t2[i]) = (a, b, e);
            } else {
                sxx[i] += a;
                syy[i] += b;
                szz[i] += e;
            }
        }
    }
}

/// The shear stresses' elastic increments of the row, as
/// [`stress_normal`].
#[inline(always)]
fn stress_shear<const F: bool, const O4: bool, const D: u8>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    r: Row,
    s: &mut [&mut [f32]; 6],
    [t3, t4, t5]: [&mut [f32]; 3],
) {
    let Row {
        n,
        lo,
        g0,
        rw,
        sy,
        sz,
        ..
    } = r;
    let (c1, c2) = (g.c1, g.c2);
    let [vx, vy, vz] = *v;
    let [_, _, _, sxy, sxz, syz] = s;
    let (sxy, sxz, syz) = (
        &mut sxy[lo..][..n],
        &mut sxz[lo..][..n],
        &mut syz[lo..][..n],
    );
    // sxy: F_y vx + B_x vy; sxz: F_z vx + B_x vz; syz: F_z vy + F_y vz
    let (xy_a, xy_b) = (taps(vx, g0, sy, n, true), taps(vy, g0, 1, n, false));
    let (xz_a, xz_b) = (taps(vx, g0, sz, n, true), taps(vz, g0, 1, n, false));
    let (yz_a, yz_b) = (taps(vy, g0, sz, n, true), taps(vz, g0, sy, n, true));
    let (cxy, cxz, cyz) = (&c.cmxy[rw..][..n], &c.cmxz[rw..][..n], &c.cmyz[rw..][..n]);
    for i in 0..n {
        let a = cxy[i] * (d::<F, O4>(&xy_a, i, c1, c2) + d::<F, O4>(&xy_b, i, c1, c2));
        let b = cxz[i] * (d::<F, O4>(&xz_a, i, c1, c2) + d::<F, O4>(&xz_b, i, c1, c2));
        let e = cyz[i] * (d::<F, O4>(&yz_a, i, c1, c2) + d::<F, O4>(&yz_b, i, c1, c2));
        if D > 0 {
            (t3[i], t4[i], t5[i]) = (a, b, e);
        } else {
            sxy[i] += a;
            sxz[i] += b;
            syz[i] += e;
        }
    }
}

/// The CPML corrections of stress row k of plane j, added to `out` (the
/// six components' rows, index 0 at the row's first node: the stresses
/// themselves, or their increments when damping follows).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn stress_pml<const F: bool, const O4: bool>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    j: usize,
    k: usize,
    out: [&mut [f32]; 6],
    regs: &mut Regs<'_>,
) {
    // `out` rows start at the row's first node: no `lo` offset here.
    let Row {
        n, g0, rw, sy, sz, ..
    } = g.row(j, k);
    let (c1, c2) = (g.c1, g.c2);
    let [vx, vy, vz] = *v;
    let [sxx, syy, szz, sxy, sxz, syz] = out;
    for (info, [p0, p1, p2]) in regs.iter_mut() {
        match info.axis {
            Axis::X => {
                let m = info.count;
                let i0 = info.start;
                let (l2, h2, r2, pr) = (i0, g0 + i0, rw + i0, k * m);
                // the coefficients of exx in sxx, syy, szz
                let (kx, ky, kz) = if g.fs && k == 0 {
                    (&c.ps11[i0..], &c.ps12[i0..], &c.ps12[i0..])
                } else {
                    (&c.c11[r2..], &c.c12[r2..], &c.c13[r2..])
                };
                let (ai, bi) = (&info.a_int[..m], &info.b_int[..m]);
                let (ah, bh) = (&info.a_half[..m], &info.b_half[..m]);
                let (q0, q1, q2) = (&mut p0[pr..][..m], &mut p1[pr..][..m], &mut p2[pr..][..m]);
                psi::<F, O4, _>(q0, ah, bh, taps(vx, h2, 1, m, true), c1, c2);
                axpy::<F>(&mut sxx[l2..], kx, q0);
                axpy::<F>(&mut syy[l2..], ky, q0);
                if !(g.fs && k == 0) {
                    axpy::<F>(&mut szz[l2..], kz, q0);
                }
                psi::<F, O4, _>(q1, ai, bi, taps(vy, h2, 1, m, false), c1, c2);
                axpy::<F>(&mut sxy[l2..], &c.cmxy[r2..], q1);
                psi::<F, O4, _>(q2, ai, bi, taps(vz, h2, 1, m, false), c1, c2);
                axpy::<F>(&mut sxz[l2..], &c.cmxz[r2..], q2);
            }
            Axis::Y => {
                let jj = j - info.start;
                let pr = k * n;
                // the coefficients of eyy in sxx, syy, szz
                let (kx, ky, kz) = if g.fs && k == 0 {
                    (&c.ps12[..], &c.ps22[..], &c.ps22[..])
                } else {
                    (&c.c12[rw..], &c.c22[rw..], &c.c23[rw..])
                };
                let (ai, bi, ah, bh) = (
                    info.a_int[jj],
                    info.b_int[jj],
                    info.a_half[jj],
                    info.b_half[jj],
                );
                let (q0, q1, q2) = (&mut p0[pr..][..n], &mut p1[pr..][..n], &mut p2[pr..][..n]);
                psi::<F, O4, _>(q0, ai, bi, taps(vy, g0, sy, n, false), c1, c2);
                axpy::<F>(&mut sxx[..], kx, q0);
                axpy::<F>(&mut syy[..], ky, q0);
                if !(g.fs && k == 0) {
                    axpy::<F>(&mut szz[..], kz, q0);
                }
                psi::<F, O4, _>(q1, ah, bh, taps(vx, g0, sy, n, true), c1, c2);
                axpy::<F>(&mut sxy[..], &c.cmxy[rw..], q1);
                psi::<F, O4, _>(q2, ah, bh, taps(vz, g0, sy, n, true), c1, c2);
                axpy::<F>(&mut syz[..], &c.cmyz[rw..], q2);
            }
            Axis::Z => {
                if k < info.start {
                    continue;
                }
                let kk = k - info.start;
                let pr = kk * n;
                // the coefficients of ezz in sxx, syy, szz
                let (kx, ky, kz) = (&c.c13[rw..], &c.c23[rw..], &c.c33[rw..]);
                let (ai, bi, ah, bh) = (
                    info.a_int[kk],
                    info.b_int[kk],
                    info.a_half[kk],
                    info.b_half[kk],
                );
                let (q0, q1, q2) = (&mut p0[pr..][..n], &mut p1[pr..][..n], &mut p2[pr..][..n]);
                psi::<F, O4, _>(q0, ai, bi, taps(vz, g0, sz, n, false), c1, c2);
                axpy::<F>(&mut sxx[..], kx, q0);
                axpy::<F>(&mut syy[..], ky, q0);
                axpy::<F>(&mut szz[..], kz, q0);
                psi::<F, O4, _>(q1, ah, bh, taps(vx, g0, sz, n, true), c1, c2);
                axpy::<F>(&mut sxz[..], &c.cmxz[rw..], q1);
                psi::<F, O4, _>(q2, ah, bh, taps(vy, g0, sz, n, true), c1, c2);
                axpy::<F>(&mut syz[..], &c.cmyz[rw..], q2);
            }
        }
    }
}

#[inline(always)]
fn vel_chunk_impl<const F: bool, const O4: bool>(
    g: &Grid,
    c: &Coefs,
    s: &[&[f32]; 6],
    a1: f32,
    items: &mut [VelItem<'_>],
) {
    let kbl = g.kb;
    for k0 in (0..g.nz).step_by(kbl) {
        for it in items.iter_mut() {
            for k in k0..(k0 + kbl).min(g.nz) {
                vel_row::<F, O4>(g, c, s, a1, it.j, k, &mut it.v, &mut it.regs);
            }
        }
    }
}

#[inline(always)]
fn stress_chunk_impl<const F: bool, const O4: bool, const D: u8>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    dm: &Damp,
    items: &mut [StressItem<'_>],
    tmp: &mut Scratch,
) {
    debug_assert!(D == DAMP_NONE || tmp.iter().all(|t| t.len() >= g.nx));
    let kbl = g.kb;
    for k0 in (0..g.nz).step_by(kbl) {
        for it in items.iter_mut() {
            for k in k0..(k0 + kbl).min(g.nz) {
                stress_row::<F, O4, D>(
                    g,
                    c,
                    v,
                    dm,
                    it.j,
                    k,
                    &mut it.s,
                    &mut it.prev,
                    &mut it.mem,
                    tmp,
                    &mut it.regs,
                );
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn vel_chunk_avx2<const O4: bool>(
    g: &Grid,
    c: &Coefs,
    s: &[&[f32]; 6],
    a1: f32,
    items: &mut [VelItem<'_>],
) {
    vel_chunk_impl::<true, O4>(g, c, s, a1, items);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn stress_chunk_avx2<const O4: bool, const D: u8>(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    dm: &Damp,
    items: &mut [StressItem<'_>],
    tmp: &mut Scratch,
) {
    stress_chunk_impl::<true, O4, D>(g, c, v, dm, items, tmp);
}

/// Velocity stage over a run of consecutive planes.
pub(crate) fn vel_chunk(g: &Grid, c: &Coefs, s: &[&[f32]; 6], a1: f32, items: &mut [VelItem<'_>]) {
    let _ftz = FlushDenormals::new();
    #[cfg(target_arch = "x86_64")]
    if g.simd {
        // SAFETY: `g.simd` is only set when `simd_available()` found AVX2 and FMA.
        unsafe {
            if g.o4 {
                vel_chunk_avx2::<true>(g, c, s, a1, items);
            } else {
                vel_chunk_avx2::<false>(g, c, s, a1, items);
            }
        }
        return;
    }
    if g.o4 {
        vel_chunk_impl::<false, true>(g, c, s, a1, items);
    } else {
        vel_chunk_impl::<false, false>(g, c, s, a1, items);
    }
}

/// Stress stage over a run of consecutive planes.
pub(crate) fn stress_chunk(
    g: &Grid,
    c: &Coefs,
    v: &[&[f32]; 3],
    dm: &Damp,
    items: &mut [StressItem<'_>],
    tmp: &mut Scratch,
) {
    let _ftz = FlushDenormals::new();
    let damp = match items.first() {
        Some(it) if it.prev.is_some() => DAMP_RAYLEIGH,
        Some(it) if !it.mem.is_empty() => DAMP_Q,
        _ => DAMP_NONE,
    };
    macro_rules! run {
        ($f:ident $(, $t:tt)*) => {
            match (g.o4, damp) {
                (true, DAMP_RAYLEIGH) => $f::<$($t,)* true, DAMP_RAYLEIGH>(g, c, v, dm, items, tmp),
                (true, DAMP_Q) => $f::<$($t,)* true, DAMP_Q>(g, c, v, dm, items, tmp),
                (true, _) => $f::<$($t,)* true, DAMP_NONE>(g, c, v, dm, items, tmp),
                (false, DAMP_RAYLEIGH) => $f::<$($t,)* false, DAMP_RAYLEIGH>(g, c, v, dm, items, tmp),
                (false, DAMP_Q) => $f::<$($t,)* false, DAMP_Q>(g, c, v, dm, items, tmp),
                (false, _) => $f::<$($t,)* false, DAMP_NONE>(g, c, v, dm, items, tmp),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if g.simd {
        // SAFETY: `g.simd` is only set when `simd_available()` found AVX2 and FMA.
        unsafe {
            run!(stress_chunk_avx2);
        }
        return;
    }
    run!(stress_chunk_impl, false);
}
