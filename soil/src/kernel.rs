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
/// which made long runs much slower than short ones (soil/PERFORMANCE.md).
/// Flushing them changes nothing physical.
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
    /// The first y plane the fields hold (a slab's; 0 for a whole grid):
    /// plane j lies at j - j0 in the arrays.
    pub j0: usize,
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
            g0: (j + HALO - self.j0) * self.pl + lo,
            rw: k * self.nx,
            sy: self.pl as isize,
            sz: self.px as isize,
        }
    }
}

impl Row {
    /// The strides along x, y and depth.
    #[inline(always)]
    fn strides(&self) -> [isize; 3] {
        [1, self.sy, self.sz]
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

/// For each velocity, the stresses its divergence differences along x, y
/// and depth, and whether each difference is forward (taps at +1, 0, +2,
/// -1 strides, see [`taps`]) or backward (0, -1, +1, -2): vx from sxx,
/// sxy, sxz; vy from sxy, syy, syz; vz from sxz, syz, szz (stress index
/// order sxx, syy, szz, sxy, sxz, syz). A CPML layer along axis a corrects velocity c with the same
/// difference, and a forward difference puts the velocity at a half
/// position along a, where its profiles are the `_half` ones.
const VEL_TAPS: [[(usize, bool); 3]; 3] = [
    [(0, false), (3, false), (4, false)],
    [(3, true), (1, true), (5, false)],
    [(4, true), (5, false), (2, true)],
];

/// The strain rates of the stress stage by the axis of their difference:
/// (velocity, forward, stress fed). The first term of each axis is the
/// normal strain rate e_aa, fed to sxx, syy and szz through column a of
/// the stiffness; the other two feed a shear stress through its modulus
/// (sxy = F_y vx + B_x vy, sxz = F_z vx + B_x vz, syz = F_z vy + F_y vz).
/// As for [`VEL_TAPS`], forward differences meet the `_half` profiles. (The
/// first term's stress index, a, is not read: that term feeds all three.)
/// The CPML corrections read the table; the interior rows
/// ([`stress_normal`], [`stress_shear`]) write the same terms out; a
/// mismatch would show as reflection or growth in the CPML tests.
const STRESS_TAPS: [[(usize, bool, usize); 3]; 3] = [
    [(0, true, 0), (1, false, 3), (2, false, 4)],
    [(1, false, 1), (0, true, 3), (2, true, 5)],
    [(2, false, 2), (0, true, 4), (1, true, 5)],
];

/// The velocities' coefficients, dt / (rho h) times Rayleigh's mass-term
/// factor 1 / (1 + alpha dt / 2) (1 without it), by component.
#[inline(always)]
fn cv(c: &Coefs, comp: usize) -> &[f32] {
    [&c.cvx, &c.cvy, &c.cvz][comp]
}

/// The shear moduli of stress `comp` (3 sxy, 4 sxz, 5 syz), scaled by
/// dt / h.
#[inline(always)]
fn cm(c: &Coefs, comp: usize) -> &[f32] {
    [&c.cmxy, &c.cmxz, &c.cmyz][comp - 3]
}

/// The coefficients of e_aa (axis A: 0 x, 1 y, 2 depth) in sxx, syy and
/// szz: column A of the stiffness, indexed like the material arrays (node
/// i of row k at k nx + i); on the free surface's row the plane-stress
/// ones for x and y, one row long, which the same index reaches because
/// the surface row is k = 0 (szz is not updated there).
#[inline(always)]
fn normal_column<const A: usize>(c: &Coefs, surface: bool) -> [&[f32]; 3] {
    match (A, surface) {
        (0, true) => [&c.ps11, &c.ps12, &c.ps12],
        (1, true) => [&c.ps12, &c.ps22, &c.ps22],
        (0, false) => [&c.c11, &c.c12, &c.c13],
        (1, false) => [&c.c12, &c.c22, &c.c23],
        _ => [&c.c13, &c.c23, &c.c33],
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

/// How a region's profile arrays meet a row: per node over the row's part
/// in an x layer, or one value for the whole row in a y or depth layer.
trait Pick: Copy {
    type P<'a>: Prof;
    fn pick(self, v: &[f32]) -> Self::P<'_>;
}

/// The first `m` profile values, one per node of the part.
#[derive(Clone, Copy)]
struct PerNode(usize);
impl Pick for PerNode {
    type P<'a> = &'a [f32];
    #[inline(always)]
    fn pick(self, v: &[f32]) -> &[f32] {
        &v[..self.0]
    }
}

/// Profile value number `.0`, for the whole row.
#[derive(Clone, Copy)]
struct PerRow(usize);
impl Pick for PerRow {
    type P<'a> = f32;
    #[inline(always)]
    fn pick(self, v: &[f32]) -> f32 {
        v[self.0]
    }
}

/// The part of a row inside one CPML region: `m` nodes from node `i0` of
/// the row, differenced with stride `s` along the region's axis.
#[derive(Clone, Copy)]
struct Span {
    i0: usize,
    m: usize,
    s: isize,
}

impl Span {
    /// A whole row of `n` nodes, differenced with stride `s`.
    #[inline(always)]
    fn row(n: usize, s: isize) -> Span {
        Span { i0: 0, m: n, s }
    }
}

/// The part of a row inside one CPML region: the region, how its profiles
/// meet the row, and the span.
#[derive(Clone, Copy)]
struct RegionPart<'p, K> {
    info: &'p PmlInfo,
    pick: K,
    sp: Span,
}

impl<K: Pick> RegionPart<'_, K> {
    /// psi = b psi + a d along the span for a source difference that is
    /// forward or not (the `_half` or `_int` profiles), from row start g0.
    #[inline(always)]
    fn psi<const F: bool, const O4: bool>(
        &self,
        g: &Grid,
        q: &mut [f32],
        src: &[f32],
        g0: usize,
        fwd: bool,
    ) {
        let (info, pick, sp) = (self.info, self.pick, self.sp);
        let (a, b) = if fwd {
            (pick.pick(&info.a_half), pick.pick(&info.b_half))
        } else {
            (pick.pick(&info.a_int), pick.pick(&info.b_int))
        };
        let t = taps(src, g0 + sp.i0, sp.s, sp.m, fwd);
        let (c1, c2) = (g.c1, g.c2);
        for i in 0..q.len() {
            let dd = d::<F, O4>(&t, i, c1, c2);
            q[i] = fm::<F>(b.at(i), q[i], a.at(i) * dd);
        }
    }
}

/// What a stage does on the part of a row inside one CPML region along
/// axis A (0 x, 1 y, 2 depth: a constant, for the reason given at
/// [`vel_comp`]), given the region's three memory-variable rows for that
/// part.
trait RegionRow {
    fn part<const A: usize, K: Pick>(&mut self, p: RegionPart<'_, K>, q: [&mut [f32]; 3]);
}

/// Rows `pr..pr + m` of a region's three memory-variable arrays.
#[inline(always)]
fn mem_rows<'q>(p: &'q mut [&mut [f32]; 3], pr: usize, m: usize) -> [&'q mut [f32]; 3] {
    let [a, b, c] = p;
    [&mut a[pr..][..m], &mut b[pr..][..m], &mut c[pr..][..m]]
}

/// Visits the CPML regions that row k of plane j crosses, in order: x
/// layers over their nodes (memory rows m long), y layers over the whole
/// row of their planes, depth layers over the rows at and below their
/// start.
#[inline(always)]
fn each_region<V: RegionRow>(r: Row, j: usize, k: usize, regs: &mut Regs<'_>, vis: &mut V) {
    let n = r.n;
    for (info, p) in regs.iter_mut() {
        match info.axis {
            Axis::X => {
                let (i0, m) = (info.start, info.count);
                let q = mem_rows(p, k * m, m);
                let (pick, sp) = (PerNode(m), Span { i0, m, s: 1 });
                vis.part::<0, _>(RegionPart { info, pick, sp }, q);
            }
            Axis::Y => {
                let q = mem_rows(p, k * n, n);
                let (pick, sp) = (PerRow(j - info.start), Span::row(n, r.sy));
                vis.part::<1, _>(RegionPart { info, pick, sp }, q);
            }
            Axis::Z if k >= info.start => {
                let kk = k - info.start;
                let q = mem_rows(p, kk * n, n);
                let (pick, sp) = (PerRow(kk), Span::row(n, r.sz));
                vis.part::<2, _>(RegionPart { info, pick, sp }, q);
            }
            Axis::Z => {}
        }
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

/// The velocity stage's CPML corrections of one row: psi_c = b psi_c + a d
/// of [`VEL_TAPS`]'s difference along the layer's axis, v_c += cv psi_c.
struct VelPml<'r, 'a, 'v, const F: bool, const O4: bool> {
    x: &'r VelInputs<'a>,
    r: Row,
    v: &'r mut [&'v mut [f32]; 3],
}

impl<const F: bool, const O4: bool> VelPml<'_, '_, '_, F, O4> {
    /// psi_C and its correction of velocity C in a layer along axis A.
    #[inline(always)]
    fn comp<const A: usize, const C: usize, K: Pick>(
        &mut self,
        p: RegionPart<'_, K>,
        q: &mut [f32],
    ) {
        let (src, fwd) = VEL_TAPS[C][A];
        let (x, r) = (self.x, self.r);
        p.psi::<F, O4>(x.g, q, x.s[src], r.g0, fwd);
        let (l2, r2) = (r.lo + p.sp.i0, r.rw + p.sp.i0);
        axpy::<F>(&mut self.v[C][l2..], &cv(x.c, C)[r2..], q);
    }
}

impl<const F: bool, const O4: bool> RegionRow for VelPml<'_, '_, '_, F, O4> {
    #[inline(always)]
    fn part<const A: usize, K: Pick>(&mut self, p: RegionPart<'_, K>, q: [&mut [f32]; 3]) {
        let [q0, q1, q2] = q;
        self.comp::<A, 0, K>(p, q0);
        self.comp::<A, 1, K>(p, q1);
        self.comp::<A, 2, K>(p, q2);
    }
}

/// The multiaxial damping of the CPML on the velocity rows (`v`: rows from
/// the row's first node), each at its own positions ([`VEL_TAPS`]). Only
/// the velocities: damping the stresses as well would make the layer a
/// Maxwell body that creeps under a static wheel load (seen on the coarse
/// FD-against-layered case, soil/PERFORMANCE.md); the step only removes
/// kinetic energy.
struct Multiaxial<'r> {
    v: [&'r mut [f32]; 3],
}

impl RegionRow for Multiaxial<'_> {
    #[inline(always)]
    fn part<const A: usize, K: Pick>(&mut self, p: RegionPart<'_, K>, _: [&mut [f32]; 3]) {
        let (info, sp) = (p.info, p.sp);
        if info.g_int.is_empty() {
            return;
        }
        for (comp, f) in self.v.iter_mut().enumerate() {
            let half = VEL_TAPS[comp][A].1;
            let gp = p.pick.pick(if half { &info.g_half } else { &info.g_int });
            scale(&mut f[sp.i0..][..sp.m], gp);
        }
    }
}

/// The stress stage's CPML corrections of one row ([`STRESS_TAPS`] along
/// the layer's axis), added to `out` (the six components' rows from the
/// row's first node: the stresses themselves, or their increments when
/// damping follows).
struct StressPml<'r, 'a, const F: bool, const O4: bool> {
    x: &'r StressInputs<'a>,
    r: Row,
    /// Row k is the free surface's.
    surface: bool,
    out: [&'r mut [f32]; 6],
}

impl<const F: bool, const O4: bool> StressPml<'_, '_, F, O4> {
    /// Shear term E of axis A ([`STRESS_TAPS`]) and its correction.
    #[inline(always)]
    fn shear<const A: usize, const E: usize, K: Pick>(
        &mut self,
        p: RegionPart<'_, K>,
        q: &mut [f32],
    ) {
        let (vc, fwd, comp) = STRESS_TAPS[A][E];
        let (x, r) = (self.x, self.r);
        p.psi::<F, O4>(x.g, q, x.v[vc], r.g0, fwd);
        let (l2, r2) = (p.sp.i0, r.rw + p.sp.i0);
        axpy::<F>(&mut self.out[comp][l2..], &cm(x.c, comp)[r2..], q);
    }
}

impl<const F: bool, const O4: bool> RegionRow for StressPml<'_, '_, F, O4> {
    #[inline(always)]
    fn part<const A: usize, K: Pick>(&mut self, p: RegionPart<'_, K>, q: [&mut [f32]; 3]) {
        let (x, r) = (self.x, self.r);
        let [q0, q1, q2] = q;
        let (vc, fwd, _) = STRESS_TAPS[A][0];
        p.psi::<F, O4>(x.g, q0, x.v[vc], r.g0, fwd);
        let (l2, r2) = (p.sp.i0, r.rw + p.sp.i0);
        // a depth layer always feeds szz; the x and y layers skip it on the
        // free surface's row, where szz stays zero
        let [kx, ky, kz] = normal_column::<A>(x.c, self.surface);
        let [sxx, syy, szz, ..] = &mut self.out;
        axpy::<F>(&mut sxx[l2..], &kx[r2..], q0);
        axpy::<F>(&mut syy[l2..], &ky[r2..], q0);
        if !(self.surface && A != 2) {
            axpy::<F>(&mut szz[l2..], &kz[r2..], q0);
        }
        self.shear::<A, 1, K>(p, q1);
        self.shear::<A, 2, K>(p, q2);
    }
}

/// The inputs of the velocity stage: the grid, its coefficients, the
/// stresses and the velocity's decay factor a1 (1 without damping).
pub(crate) struct VelInputs<'a> {
    pub g: &'a Grid,
    pub c: &'a Coefs,
    pub s: [&'a [f32]; 6],
    pub a1: f32,
}

/// The inputs of the stress stage: the grid, its coefficients, the
/// velocities and the damping constants.
pub(crate) struct StressInputs<'a> {
    pub g: &'a Grid,
    pub c: &'a Coefs,
    pub v: [&'a [f32]; 3],
    pub dm: &'a Damp,
}

/// The interior update of velocity component C on the row (`vv`, from the
/// row's first node) by the stress divergence of [`VEL_TAPS`].
///
/// The component is a constant, so that every difference's source and
/// direction are known where the loop is compiled: chosen at run time, the
/// taps no longer share one base pointer at fixed offsets, and the loop
/// does not vectorise.
#[inline(always)]
fn vel_comp<const F: bool, const O4: bool, const C: usize>(
    x: &VelInputs<'_>,
    r: Row,
    vv: &mut [f32],
) {
    let Row { n, g0, rw, .. } = r;
    let (st, src) = (r.strides(), VEL_TAPS[C]);
    let t = [
        taps(x.s[src[0].0], g0, st[0], n, src[0].1),
        taps(x.s[src[1].0], g0, st[1], n, src[1].1),
        taps(x.s[src[2].0], g0, st[2], n, src[2].1),
    ];
    let cf = &cv(x.c, C)[rw..][..n];
    let vv = &mut vv[..n];
    let (c1, c2, a1) = (x.g.c1, x.g.c2, x.a1);
    for i in 0..n {
        let dd = d::<F, O4>(&t[0], i, c1, c2)
            + d::<F, O4>(&t[1], i, c1, c2)
            + d::<F, O4>(&t[2], i, c1, c2);
        vv[i] = fm::<F>(cf[i], dd, a1 * vv[i]);
    }
}

/// Velocity row k of one plane: interior, CPML corrections, then the
/// multiaxial damping.
#[inline(always)]
fn vel_row<const F: bool, const O4: bool>(
    x: &VelInputs<'_>,
    j: usize,
    k: usize,
    v: &mut [&mut [f32]; 3],
    regs: &mut Regs<'_>,
) {
    let r = x.g.row(j, k);
    let Row { n, lo, .. } = r;
    vel_comp::<F, O4, 0>(x, r, &mut v[0][lo..][..n]);
    vel_comp::<F, O4, 1>(x, r, &mut v[1][lo..][..n]);
    vel_comp::<F, O4, 2>(x, r, &mut v[2][lo..][..n]);
    each_region(r, j, k, regs, &mut VelPml::<F, O4> { x, r, v: &mut *v });
    let [v0, v1, v2] = v;
    let v = [&mut v0[lo..], &mut v1[lo..], &mut v2[lo..]];
    each_region(r, j, k, regs, &mut Multiaxial { v });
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

/// Stress row k of one plane: the elastic increments (added directly, or
/// through the scratch rows with damping when D > 0), the CPML
/// corrections, then the damping.
#[inline(always)]
fn stress_row<const F: bool, const O4: bool, const D: u8>(
    x: &StressInputs<'_>,
    k: usize,
    it: &mut StressItem<'_>,
    tmp: &mut Scratch,
) {
    let (g, j) = (x.g, it.j);
    let r = g.row(j, k);
    let Row { n, lo, rw, .. } = r;
    let surface = g.fs && k == 0;
    let nt = if D > 0 { n } else { 0 };
    let [t0, t1, t2, t3, t4, t5, acc] = tmp;
    let (t0, t1, t2) = (&mut t0[..nt], &mut t1[..nt], &mut t2[..nt]);
    let (t3, t4, t5) = (&mut t3[..nt], &mut t4[..nt], &mut t5[..nt]);
    let mut t = [t0, t1, t2, t3, t4, t5];
    {
        let [t0, t1, t2, t3, t4, t5] = &mut t;
        stress_normal::<F, O4, D>(x, surface, r, &mut it.s, [t0, t1, t2]);
        stress_shear::<F, O4, D>(x, r, &mut it.s, [t3, t4, t5]);
    }
    if D == 0 {
        let [s0, s1, s2, s3, s4, s5] = &mut it.s;
        let (s0, s1, s2) = (&mut s0[lo..][..n], &mut s1[lo..][..n], &mut s2[lo..][..n]);
        let (s3, s4, s5) = (&mut s3[lo..][..n], &mut s4[lo..][..n], &mut s5[lo..][..n]);
        let out = [s0, s1, s2, s3, s4, s5];
        let mut pml = StressPml::<F, O4> { x, r, surface, out };
        each_region(r, j, k, &mut it.regs, &mut pml);
        return;
    }
    // The CPML corrections complete the strain rate in the stretched
    // coordinates. With damping they go into the increments, so that the
    // damping (constant-Q memory variables, Rayleigh's beta term) acts on
    // the whole stretched strain rate: applied to the unstretched part only,
    // the relaxation makes the layer non-passive (a constant-Q pass grew
    // without bound in the bottom PML, soil/PERFORMANCE.md).
    let [t0, t1, t2, t3, t4, t5] = &mut t;
    let out = [
        &mut **t0, &mut **t1, &mut **t2, &mut **t3, &mut **t4, &mut **t5,
    ];
    let mut pml = StressPml::<F, O4> { x, r, surface, out };
    each_region(r, j, k, &mut it.regs, &mut pml);
    let cg = x.dm.cg.as_ref().map(|rows| {
        let (a, b) = &rows[(j & 1) | ((k & 1) << 1)];
        (&a[..], &b[..])
    });
    for (comp, (s, inc)) in it.s.iter_mut().zip(&t).enumerate() {
        // szz = 0 on the free surface
        if !(surface && comp == 2) {
            let s = &mut s[lo..][..n];
            finish::<F, D>(s, inc, comp, rw, &mut it.prev, &mut it.mem, x.dm, cg, acc);
        }
    }
}

/// Node i's elastic increments, each `(stress row, scratch row, value)`:
/// kept in the scratch rows for the damping (D > 0) or added to the
/// stresses. (A macro, so that the loops compile exactly as written out.)
macro_rules! put {
    ($d:expr, $i:expr, $(($s:ident, $t:ident, $v:ident)),+) => {
        if $d > 0 {
            $($t[$i] = $v;)+
        } else {
            $($s[$i] += $v;)+
        }
    };
}

/// The normal stresses' elastic increments of the row: added to the
/// stresses (D = 0) or kept in `t` for the damping (D > 0). The free
/// surface's row takes the plane-stress form and szz = 0.
#[inline(always)]
fn stress_normal<const F: bool, const O4: bool, const D: u8>(
    x: &StressInputs<'_>,
    surface: bool,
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
    let (c, c1, c2) = (x.c, x.g.c1, x.g.c2);
    let [vx, vy, vz] = x.v;
    let [sxx, syy, szz, _, _, _] = s;
    let (sxx, syy) = (&mut sxx[lo..][..n], &mut syy[lo..][..n]);
    let tx = taps(vx, g0, 1, n, true);
    let ty = taps(vy, g0, sy, n, false);
    if surface {
        let (p11, p12, p22) = (&c.ps11[..n], &c.ps12[..n], &c.ps22[..n]);
        for i in 0..n {
            let ex = d::<F, O4>(&tx, i, c1, c2);
            let ey = d::<F, O4>(&ty, i, c1, c2);
            let a = fm::<F>(p11[i], ex, p12[i] * ey);
            let b = fm::<F>(p22[i], ey, p12[i] * ex);
            put!(D, i, (sxx, t0, a), (syy, t1, b));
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
            put!(D, i, (sxx, t0, a), (syy, t1, b), (szz, t2, e));
        }
    }
}

/// The shear stresses' elastic increments of the row, as
/// [`stress_normal`].
#[inline(always)]
fn stress_shear<const F: bool, const O4: bool, const D: u8>(
    x: &StressInputs<'_>,
    r: Row,
    s: &mut [&mut [f32]; 6],
    [t3, t4, t5]: [&mut [f32]; 3],
) {
    let (n, g0, rw, [_, sy, sz]) = (r.n, r.g0, r.rw, r.strides());
    let [vx, vy, vz] = x.v;
    let [_, _, _, sxy, sxz, syz] = s;
    let lo = r.lo;
    let (sxy, sxz, syz) = (
        &mut sxy[lo..][..n],
        &mut sxz[lo..][..n],
        &mut syz[lo..][..n],
    );
    // sxy: F_y vx + B_x vy; sxz: F_z vx + B_x vz; syz: F_z vy + F_y vz
    let (xy_a, xy_b) = (taps(vx, g0, sy, n, true), taps(vy, g0, 1, n, false));
    let (xz_a, xz_b) = (taps(vx, g0, sz, n, true), taps(vz, g0, 1, n, false));
    let (yz_a, yz_b) = (taps(vy, g0, sz, n, true), taps(vz, g0, sy, n, true));
    let (cxy, cxz, cyz) = (
        &x.c.cmxy[rw..][..n],
        &x.c.cmxz[rw..][..n],
        &x.c.cmyz[rw..][..n],
    );
    let (c1, c2) = (x.g.c1, x.g.c2);
    for i in 0..n {
        let a = cxy[i] * (d::<F, O4>(&xy_a, i, c1, c2) + d::<F, O4>(&xy_b, i, c1, c2));
        let b = cxz[i] * (d::<F, O4>(&xz_a, i, c1, c2) + d::<F, O4>(&xz_b, i, c1, c2));
        let e = cyz[i] * (d::<F, O4>(&yz_a, i, c1, c2) + d::<F, O4>(&yz_b, i, c1, c2));
        put!(D, i, (sxy, t3, a), (sxz, t4, b), (syz, t5, e));
    }
}

/// The depth blocks of the cache blocking: rows k0..k0 + kb at a time
/// ([`Tuning::k_block_rows`]), each over every plane of the work item.
#[inline(always)]
fn blocked(g: &Grid) -> impl Iterator<Item = std::ops::Range<usize>> {
    let (nz, kb) = (g.nz, g.kb);
    (0..nz).step_by(kb).map(move |k0| k0..(k0 + kb).min(nz))
}

#[inline(always)]
fn vel_chunk_impl<const F: bool, const O4: bool>(x: &VelInputs<'_>, items: &mut [VelItem<'_>]) {
    for ks in blocked(x.g) {
        for it in items.iter_mut() {
            for k in ks.clone() {
                vel_row::<F, O4>(x, it.j, k, &mut it.v, &mut it.regs);
            }
        }
    }
}

#[inline(always)]
fn stress_chunk_impl<const F: bool, const O4: bool, const D: u8>(
    x: &StressInputs<'_>,
    items: &mut [StressItem<'_>],
    tmp: &mut Scratch,
) {
    debug_assert!(D == DAMP_NONE || tmp.iter().all(|t| t.len() >= x.g.nx));
    for ks in blocked(x.g) {
        for it in items.iter_mut() {
            for k in ks.clone() {
                stress_row::<F, O4, D>(x, k, it, tmp);
            }
        }
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn vel_chunk_avx2<const O4: bool>(x: &VelInputs<'_>, items: &mut [VelItem<'_>]) {
    vel_chunk_impl::<true, O4>(x, items);
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn stress_chunk_avx2<const O4: bool, const D: u8>(
    x: &StressInputs<'_>,
    items: &mut [StressItem<'_>],
    tmp: &mut Scratch,
) {
    stress_chunk_impl::<true, O4, D>(x, items, tmp);
}

/// Velocity stage over a run of consecutive planes.
pub(crate) fn vel_chunk(x: &VelInputs<'_>, items: &mut [VelItem<'_>]) {
    let _ftz = FlushDenormals::new();
    #[cfg(target_arch = "x86_64")]
    if x.g.simd {
        // SAFETY: `simd` is only set when `simd_available()` found AVX2 and FMA.
        unsafe {
            if x.g.o4 {
                vel_chunk_avx2::<true>(x, items);
            } else {
                vel_chunk_avx2::<false>(x, items);
            }
        }
        return;
    }
    if x.g.o4 {
        vel_chunk_impl::<false, true>(x, items);
    } else {
        vel_chunk_impl::<false, false>(x, items);
    }
}

/// Stress stage over a run of consecutive planes.
pub(crate) fn stress_chunk(x: &StressInputs<'_>, items: &mut [StressItem<'_>], tmp: &mut Scratch) {
    let _ftz = FlushDenormals::new();
    let damp = match items.first() {
        Some(it) if it.prev.is_some() => DAMP_RAYLEIGH,
        Some(it) if !it.mem.is_empty() => DAMP_Q,
        _ => DAMP_NONE,
    };
    macro_rules! run {
        ($f:ident $(, $t:tt)*) => {
            match (x.g.o4, damp) {
                (true, DAMP_RAYLEIGH) => $f::<$($t,)* true, DAMP_RAYLEIGH>(x, items, tmp),
                (true, DAMP_Q) => $f::<$($t,)* true, DAMP_Q>(x, items, tmp),
                (true, _) => $f::<$($t,)* true, DAMP_NONE>(x, items, tmp),
                (false, DAMP_RAYLEIGH) => $f::<$($t,)* false, DAMP_RAYLEIGH>(x, items, tmp),
                (false, DAMP_Q) => $f::<$($t,)* false, DAMP_Q>(x, items, tmp),
                (false, _) => $f::<$($t,)* false, DAMP_NONE>(x, items, tmp),
            }
        };
    }
    #[cfg(target_arch = "x86_64")]
    if x.g.simd {
        // SAFETY: `simd` is only set when `simd_available()` found AVX2 and FMA.
        unsafe {
            run!(stress_chunk_avx2);
        }
        return;
    }
    run!(stress_chunk_impl, false);
}
