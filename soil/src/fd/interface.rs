//! Coupling of two grid blocks stacked in depth: a fine block above, a
//! block `factor` (2 or 3) times coarser below.
//!
//! Method: the discontinuous staggered grid with an overlap zone, in the
//! form of Aoi & Fujiwara (BSSA 89, 1999, 918-930) and Kristek, Moczo &
//! Galis (GJI 183, 2010, 1401-1407). The two blocks overlap in one plane of
//! normal-stress nodes (the interface depth z_I: the last row of the fine
//! block, row 0 of the coarse one). Each block advances its own nodes with
//! its own unmodified 4th-order stencil; the only coupling is through the
//! two ghost rows each stencil reaches across z_I:
//!
//! * the fine block's two rows below its last row (all nine fields) are
//!   interpolated from the coarse block's own nodes (tricubic, 4-point
//!   Lagrange along each axis: exact for cubic fields, fourth order like
//!   the stencil: linear interpolation along x and y would lose
//!   cos(k_x h_c / 2) of an obliquely incident wave at the fine nodes
//!   between coarse ones, about 1 % at 10 points per wavelength, and send
//!   it back as an echo);
//! * the coarse block's two rows above its row 0 are restricted from the
//!   fine block's nodes. With an odd factor the staggered positions of both
//!   grids coincide and the restriction is plain injection (as in Kristek
//!   et al.). With factor 2 it is low-pass filtered along every axis: a
//!   coarse position on a fine node takes the 7-point weights [`NODE7`],
//!   one midway between two fine nodes the 8-point weights [`MID8`] (both
//!   exact for cubic fields, passing 99.6-99.7 % of a wave at 20 fine
//!   points per wavelength and 19-27 % at the coarse grid's Nyquist). In
//!   depth the filter is applied to the ghost row next to the interface,
//!   whose taps reach the fine block's ghost rows (filled from the coarse
//!   block in between, so the interface fills in three passes); the far
//!   ghost row takes cubic weights in depth. Near an open end of an axis
//!   the taps fall back to cubic interpolation; at the symmetry plane
//!   x = 0 they read the mirrored field.
//!
//!   Why filter: injection passes a fine-grid wave at the coarse grid's
//!   Nyquist whole, and the 4-point midpoint weights 88 % of it, so
//!   fine-grid waves the coarse grid cannot carry are aliased into it.
//!   Kristek, Moczo & Galis (GJI 183, 2010) name this as the cause of the
//!   instability of discontinuous grids and filter their restriction for
//!   it. Here a material contrast just below the interface (the
//!   validation ground with the coarse block from 2.0 m, layer 4 at 2.5 m)
//!   made the energy grow again after the source: sevenfold every 500
//!   steps unfiltered, and, filtered in depth alone, from 8,000 steps on.
//!   Filtered along every axis it decays to its floor
//!   (`tests::blocks::blocks_stable_with_a_contrast_below_the_interface`,
//!   and the validation pass on that layout).
//!
//! What it guarantees: consistency (a field cubic in space crosses into
//! the fine block unchanged), the same time step in both blocks, and no
//! change to either block's kernel. It does not conserve a discrete energy exactly, so
//! stability is a measured property: `tests::blocks` runs the validation
//! ground with its absorbing layers through the interface for many
//! thousand steps, and checks that the energy never grows after the source
//! stops. Reflection and transmission are measured against a uniform fine
//! grid on the same ground (plane waves at normal and oblique incidence, a
//! point source). Measured at 10 coarse points per wavelength (with the
//! filters): P and S at normal incidence below 0.7 % echo, oblique P
//! (30-60 degrees) below 0.5 %; the transmitted peaks within 0.25 % of the
//! closed form; a point source above the interface within 1.3 % RMS at
//! buried receivers below it.
//!
//! The absorbing layers run through the interface as one medium: every
//! block's CPML has the damping profile d(x) of the uniform fine grid at
//! the same positions (its own layer's cell count over the same metres,
//! the whole model's fastest P wave; `tests::blocks` checks it node by
//! node).

use std::ops::Range;

use rayon::prelude::*;

use super::halo::{Slab, exchange, planes};
use crate::model::{Geometry, HALO};

/// Offsets (x, y, depth) of the velocity components in cells (see
/// [`crate::model`]).
pub(crate) const V_OFFSETS: [[f64; 3]; 3] = [[0.0, 0.0, 0.0], [0.5, 0.5, 0.0], [0.5, 0.0, 0.5]];
/// Offsets of sxx, syy, szz, sxy, sxz, syz.
pub(crate) const S_OFFSETS: [[f64; 3]; 6] = [
    [0.5, 0.0, 0.0],
    [0.5, 0.0, 0.0],
    [0.5, 0.0, 0.0],
    [0.0, 0.5, 0.0],
    [0.0, 0.0, 0.5],
    [0.5, 0.5, 0.5],
];

/// Interpolation along one axis: for each destination node its source
/// nodes and their weights (up to [`TAPS`]; unused taps have weight 0).
#[derive(Debug, Clone)]
struct Interp {
    nodes: Vec<[usize; TAPS]>,
    w: Vec<[f32; TAPS]>,
    /// Taps in use: every weight past them is 0.
    taps: usize,
}

/// Lagrange weights at `x` of the nodes 0, 1, 2, 3.
fn lagrange4(x: f64) -> [f64; 4] {
    [
        -(x - 1.0) * (x - 2.0) * (x - 3.0) / 6.0,
        x * (x - 2.0) * (x - 3.0) / 2.0,
        -x * (x - 1.0) * (x - 3.0) / 2.0,
        x * (x - 1.0) * (x - 2.0) / 6.0,
    ]
}

/// How an axis of the source ends: the symmetry plane x = 0 mirrors the
/// field about node 0 (a field at integer offset: odd, zero on the plane)
/// or about -1/2 (half offset: even); otherwise the axis is periodic or
/// simply ends.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ends {
    Open,
    Periodic,
    /// Mirrored below node 0; `true`: about node 0, odd.
    Mirror(bool),
}

/// A source index `q` of an axis of `n` nodes: the node and the sign it
/// carries, or None past an open end.
fn source_node(q: i64, n: usize, ends: Ends) -> Option<(usize, f64)> {
    let n = n as i64;
    match ends {
        Ends::Periodic => Some((q.rem_euclid(n) as usize, 1.0)),
        _ if (0..n).contains(&q) => Some((q as usize, 1.0)),
        Ends::Mirror(true) if q < 0 && -q < n => Some(((-q) as usize, -1.0)),
        Ends::Mirror(false) if q < 0 && -1 - q < n => Some(((-1 - q) as usize, 1.0)),
        _ => None,
    }
}

/// The low-pass restriction's taps at the continuous source index `f`: a
/// node of the source takes [`NODE7`] around it, a midpoint [`MID8`]; None
/// where `f` is neither or the taps do not fit on the axis.
fn filtered(f: f64, n: usize, ends: Ends) -> Option<([usize; TAPS], [f32; TAPS])> {
    let r = f.round();
    let (first, w): (i64, &[f64]) = if (f - r).abs() < 1e-9 {
        (r as i64 - 3, &NODE7)
    } else if (f - f.floor() - 0.5).abs() < 1e-9 {
        (f.floor() as i64 - 3, &MID8)
    } else {
        return None;
    };
    let (mut nodes, mut ws) = ([0usize; TAPS], [0.0f32; TAPS]);
    for (t, &wt) in w.iter().enumerate() {
        let (m, sign) = source_node(first + t as i64, n, ends)?;
        nodes[t] = m;
        ws[t] = (sign * wt) as f32;
    }
    // the unused eighth tap of NODE7 reads its first node at weight 0
    for t in w.len()..TAPS {
        nodes[t] = nodes[0];
    }
    Some((nodes, ws))
}

/// The source nodes and weights at the continuous source index `f` of `n`
/// nodes. With `filter` (a restriction to a block twice as coarse), the
/// low-pass taps of [`filtered`] where they fit; otherwise cubic (4-point
/// Lagrange) interpolation, centred on the bracketing pair, shifted inward
/// at the ends of a non-periodic axis (a one-sided stencil of the same
/// order, which also extrapolates to a position past the last node), and a
/// node of the source takes that node alone.
fn stencil(f: f64, n: usize, ends: Ends, filter: bool) -> ([usize; TAPS], [f32; TAPS]) {
    if filter && let Some(t) = filtered(f, n, ends) {
        return t;
    }
    let periodic = ends == Ends::Periodic;
    let r = f.round();
    // a node of the source takes that node alone; past the last node (the
    // outermost half position of a coarser block) it is extrapolated
    if (f - r).abs() < 1e-9 && (periodic || (0.0..=(n - 1) as f64).contains(&r)) {
        let m = if periodic {
            (r as i64).rem_euclid(n as i64) as usize
        } else {
            r as usize
        };
        let mut w = [0.0f32; TAPS];
        w[0] = 1.0;
        return ([m; TAPS], w);
    }
    let mut base = f.floor() as i64 - 1;
    if !periodic {
        base = base.clamp(0, (n as i64 - 4).max(0));
    }
    let l = lagrange4(f - base as f64);
    let node = |q: i64| {
        if periodic {
            q.rem_euclid(n as i64) as usize
        } else {
            q.clamp(0, n as i64 - 1) as usize
        }
    };
    let (mut nodes, mut w) = ([node(base); TAPS], [0.0f32; TAPS]);
    for t in 0..4 {
        nodes[t] = node(base + t as i64);
        w[t] = l[t] as f32;
    }
    (nodes, w)
}

impl Interp {
    /// Destination nodes `0..n_dst` at positions `pos(i)` (m), source nodes
    /// at `x0 + (m + off) h`.
    #[allow(clippy::too_many_arguments)]
    fn new(
        n_dst: usize,
        pos: impl Fn(f64) -> f64,
        n_src: usize,
        x0: f64,
        h: f64,
        off: f64,
        ends: Ends,
        filter: bool,
    ) -> Self {
        let (nodes, w): (Vec<[usize; TAPS]>, Vec<[f32; TAPS]>) = (0..n_dst)
            .map(|i| stencil((pos(i as f64) - x0) / h - off, n_src, ends, filter))
            .unzip();
        let taps = w
            .iter()
            .map(|w| w.iter().rposition(|&x| x != 0.0).map_or(1, |t| t + 1))
            .max()
            .unwrap_or(1);
        Interp { nodes, w, taps }
    }
}

/// Cubic (4-point Lagrange) weights at fraction t between nodes 0 and 1 of
/// the nodes -1, 0, 1, 2.
fn cubic(t: f64) -> [f64; 4] {
    lagrange4(t + 1.0)
}

/// One ghost row of the destination: its row index, four source rows and
/// their cubic weights in depth.
type GhostRow = (isize, [isize; TAPS], [f32; TAPS]);

/// Source rows per ghost row at most.
const TAPS: usize = 8;

/// The restriction's low-pass midpoint weights for a factor-2 interface
/// (taps at -3.5 .. 3.5 fine cells from the coarse node): H(0) = 1,
/// H''(0) = 0 (exact for cubic fields, like the 4-point weights), zeros at
/// fine kh = 0.6 pi, 0.8 pi and pi. They pass 99.6 % of a wave at 20 fine
/// points per wavelength and 19 % at the coarse grid's Nyquist, at most
/// 8 % above 0.55 pi, where the 4-point weights pass 88 % at the coarse
/// Nyquist and up to 84 % above 0.55 pi.
const MID8: [f64; 8] = [
    -0.041_350_72,
    0.001_674_11,
    0.180_581_97,
    0.359_094_63,
    0.359_094_63,
    0.180_581_97,
    0.001_674_11,
    -0.041_350_72,
];

/// The restriction's low-pass weights at a coarse node that is a fine node
/// (taps at -3 .. 3 fine cells), for a factor-2 interface: H(0) = 1,
/// H''(0) = 0 (exact for cubic fields), zeros at fine kh = 0.6 pi and pi.
/// They pass 99.7 % of a wave at 20 fine points per wavelength, 27 % at the
/// coarse grid's Nyquist and at most 14 % above 0.55 pi, where plain
/// injection passes everything.
const NODE7: [f64; 7] = [
    -0.060_347_384,
    0.058_194_768,
    0.310_347_384,
    0.383_610_463,
    0.310_347_384,
    0.058_194_768,
    -0.060_347_384,
];

/// How a fill filters a restriction to a block twice as coarse.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Filter {
    /// Plain interpolation (the prolongation to a finer block).
    None,
    /// Low-pass along x and y; cubic in depth from the rows of the block
    /// above.
    Lateral,
    /// Low-pass along x, y and depth (the ghost row next to the interface,
    /// whose depth taps reach the upper block's ghost rows).
    Depth,
}

/// The ghost rows of one field of the destination block.
#[derive(Debug, Clone)]
struct Fill {
    field: usize,
    rows: Vec<GhostRow>,
    x: Interp,
    y: Interp,
    /// The source planes that a y tap of non-zero weight reads, ascending.
    planes: Vec<usize>,
    /// Position in `planes` of each source plane (unused ones: `u32::MAX`).
    slot: Vec<u32>,
}

/// The source planes (y) that `y` reads with a non-zero weight, and the
/// position of each in that list.
fn planes_read(y: &Interp) -> (Vec<usize>, Vec<u32>) {
    let reads = |j: usize| {
        let (nodes, w) = (&y.nodes[j][..y.taps], &y.w[j][..y.taps]);
        nodes
            .iter()
            .zip(w)
            .filter(|(_, w)| **w != 0.0)
            .map(|(n, _)| *n)
    };
    let top = (0..y.nodes.len())
        .flat_map(reads)
        .max()
        .map_or(0, |m| m + 1);
    let mut used = vec![false; top];
    for j in 0..y.nodes.len() {
        reads(j).for_each(|m| used[m] = true);
    }
    let planes: Vec<usize> = (0..top).filter(|&m| used[m]).collect();
    let mut slot = vec![u32::MAX; top];
    for (s, &m) in planes.iter().enumerate() {
        slot[m] = s as u32;
    }
    (planes, slot)
}

impl Fill {
    /// `src_rows`: the source rows that may be read (inclusive).
    fn new(
        field: usize,
        off: [f64; 3],
        rows: &[isize],
        dst: &Geometry,
        src: &Geometry,
        src_rows: (isize, isize),
        filter: Filter,
    ) -> Self {
        // a restriction to a block twice as coarse is low-pass filtered
        // along x and y
        let lateral = filter != Filter::None && (dst.h / src.h - 2.0).abs() < 1e-9;
        let x_ends = if src.periodic_x {
            Ends::Periodic
        } else if src.x_sym {
            Ends::Mirror(off[0] == 0.0)
        } else {
            Ends::Open
        };
        let y_ends = if src.periodic_y {
            Ends::Periodic
        } else {
            Ends::Open
        };
        let x = Interp::new(
            dst.nx,
            |i| dst.x_of(i + off[0]),
            src.nx,
            src.x0,
            src.h,
            off[0],
            x_ends,
            lateral,
        );
        let y = Interp::new(
            dst.ny,
            |j| dst.y_of(j + off[1]),
            src.ny,
            src.y0,
            src.h,
            off[1],
            y_ends,
            lateral,
        );
        let rows = rows
            .iter()
            .map(|&k| {
                let d = dst.z0 + (k as f64 + off[2]) * dst.h;
                let f = (d - src.z0) / src.h - off[2];
                // a node of the source within rounding: exactly that node
                let f = if (f - f.round()).abs() < 1e-9 {
                    f.round()
                } else {
                    f
                };
                // the four nodes inside the readable rows
                let lo = (f.floor() as isize).clamp(src_rows.0 + 1, src_rows.1 - 2);
                let t = f - lo as f64;
                let c = cubic(t);
                let mut ks = [lo - 1, lo, lo + 1, lo + 2, lo + 2, lo + 2, lo + 2, lo + 2];
                let mut w = [c[0], c[1], c[2], c[3], 0.0, 0.0, 0.0, 0.0];
                if filter == Filter::Depth && lateral {
                    // a midpoint takes MID8, a node NODE7 (its eighth tap
                    // at weight 0)
                    let mid = (f - f.floor() - 0.5).abs() < 1e-9;
                    let first = if mid { f.floor() as isize - 3 } else { f.round() as isize - 3 };
                    let last = first + if mid { 7 } else { 6 };
                    assert!(
                        first >= src_rows.0 && last <= src_rows.1,
                        "the filtered restriction reads rows {first} to {last}, outside {src_rows:?}"
                    );
                    ks = std::array::from_fn(|q| (first + q as isize).min(last));
                    w = if mid {
                        MID8
                    } else {
                        std::array::from_fn(|q| NODE7.get(q).copied().unwrap_or(0.0))
                    };
                }
                (k, ks, w.map(|x| x as f32))
            })
            .collect();
        let (planes, slot) = planes_read(&y);
        Fill {
            field,
            rows,
            x,
            y,
            planes,
            slot,
        }
    }

    /// This fill with only its taps on the source rows `first..=last` (the
    /// others' weights zero).
    fn taps_in(&self, first: isize, last: isize) -> Fill {
        let mut f = self.clone();
        for (_, ks, w) in &mut f.rows {
            for (k, w) in ks.iter().zip(w.iter_mut()) {
                if !(first..=last).contains(k) {
                    *w = 0.0;
                }
            }
        }
        f
    }

    /// Fill the rows, separably: first each source plane that the y taps
    /// read, its rows combined in depth for every destination row (whole
    /// source rows: contiguous, so it vectorises); then per destination
    /// plane those combinations along y. Separable, a destination row costs
    /// its depth taps once per source plane plus its y taps, instead of
    /// their product. The interpolation along x (a gather, the costly part)
    /// is done where there are fewer planes: on the source planes' rows
    /// when they are fewer than the destination's (a prolongation to a
    /// finer block), else on the destination's. With `add`, the result is
    /// added to the rows' values. Serial: [`run`] runs the fields in
    /// parallel.
    fn apply(
        &self,
        dst: &mut [f32],
        (dg, own): (&Geometry, Range<usize>),
        src: &[f32],
        sg: &Geometry,
        add: bool,
    ) {
        let (pl, px) = (dg.plane_len(), dg.padded().0);
        let (ty, n, nr) = (self.y.taps, sg.nx, self.rows.len());
        let x_first = self.planes.len() < dg.ny;
        // the length of the rows combined in depth
        let n1 = if x_first { dg.nx } else { n };
        let mut depth = vec![0.0f32; self.planes.len() * nr * n1];
        // the source planes the destination's own planes read (a slab of a
        // split grid fills only its own)
        let reads = |j: usize| {
            let (nodes, w) = (&self.y.nodes[j][..ty], &self.y.w[j][..ty]);
            nodes
                .iter()
                .zip(w)
                .filter(|(_, w)| **w != 0.0)
                .map(|(n, _)| *n)
        };
        let first = own.clone().flat_map(reads).min().unwrap_or(0);
        let last = own.clone().flat_map(reads).max().unwrap_or(0);
        let in_depth = |tmp: &mut Vec<f32>, (p, out): (usize, &mut [f32])| {
            let jp = self.planes[p] as isize;
            if !(first..=last).contains(&self.planes[p]) {
                return;
            }
            for ((_, ks, wz), o) in self.rows.iter().zip(out.chunks_mut(n1)) {
                let acc: &mut [f32] = if x_first { &mut tmp[..] } else { &mut o[..] };
                acc.fill(0.0);
                for (&kq, &wq) in ks.iter().zip(wz) {
                    if wq == 0.0 {
                        continue;
                    }
                    let ra = &src[sg.idx(0, jp, kq)..][..n];
                    for (t, &a) in acc.iter_mut().zip(ra) {
                        *t += wq * a;
                    }
                }
                if x_first {
                    self.along_x(tmp, o);
                }
            }
        };
        let mut tmp = vec![0.0f32; n];
        depth
            .chunks_mut(nr * n1)
            .enumerate()
            .for_each(|po| in_depth(&mut tmp, po));
        let depth = &depth;
        let one = |(tmp, out): &mut (Vec<f32>, Vec<f32>), (j, plane): (usize, &mut [f32])| {
            let (js, wy) = (&self.y.nodes[j][..ty], &self.y.w[j][..ty]);
            for (r, &(k, _, _)) in self.rows.iter().enumerate() {
                let row = &mut plane[(k + HALO as isize) as usize * px + HALO..][..dg.nx];
                if !add && x_first {
                    row.fill(0.0);
                }
                let acc: &mut [f32] = if x_first { &mut row[..] } else { &mut tmp[..] };
                if !x_first {
                    acc.fill(0.0);
                }
                for (&jp, &wp) in js.iter().zip(wy) {
                    if wp == 0.0 {
                        continue;
                    }
                    let c = &depth[(self.slot[jp] as usize * nr + r) * n1..][..n1];
                    for (t, &a) in acc.iter_mut().zip(c) {
                        *t += wp * a;
                    }
                }
                if !x_first {
                    if add {
                        self.along_x(tmp, out);
                        for (d, v) in row.iter_mut().zip(out.iter()) {
                            *d += v;
                        }
                    } else {
                        self.along_x(tmp, row);
                    }
                }
            }
        };
        let planes = &mut dst[dg.plane_start(own.start)..][..own.len() * pl];
        let mut scratch = (tmp, vec![0.0f32; dg.nx]);
        planes
            .chunks_mut(pl)
            .enumerate()
            .for_each(|(j, plane)| one(&mut scratch, (own.start + j, plane)));
    }

    /// `out` (the destination's nodes along x) interpolated from `row`
    /// (the source's).
    #[inline]
    fn along_x(&self, row: &[f32], out: &mut [f32]) {
        let tx = self.x.taps;
        for (i, d) in out.iter_mut().enumerate() {
            let (is, wx) = (&self.x.nodes[i][..tx], &self.x.w[i][..tx]);
            *d = is.iter().zip(wx).map(|(&m, &w)| w * row[m]).sum();
        }
    }
}

/// The fills of one kind of field (the 3 velocities or the 6 stresses)
/// across one interface.
#[derive(Debug, Clone)]
struct FillSet {
    /// The upper block's ghost rows below it, from the lower block.
    up: Vec<Fill>,
    /// The lower block's ghost rows above it, from the upper block (with
    /// factor 2 low-pass filtered along x and y).
    low: Vec<Fill>,
    /// Factor 2: the lower block's ghost row next to the interface again,
    /// low-pass filtered in depth too ([`NODE7`], [`MID8`]), from the upper
    /// block's rows and its ghost rows below (filled from the lower block
    /// in between).
    low8: Vec<Fill>,
    /// `low8` split by where its taps are: on the upper block's own rows,
    /// and on its ghost rows (added to the first). A deeper block at its
    /// own step takes the first from the upper block's step and the second
    /// at its own substeps ([`super::multirate`]).
    low8_own: Vec<Fill>,
    low8_ghost: Vec<Fill>,
}

/// The coupling of the block above (`upper`) and the block below.
#[derive(Debug, Clone)]
pub(crate) struct Interface {
    v: FillSet,
    s: FillSet,
}

/// Apply `fills` from `src` to `dst`, writing (or, with `add`, adding to)
/// the destination's ghost rows. With `par`, the fields in parallel, each
/// field's fill in one piece: a fill is a few hundred thousand
/// multiply-adds, so one fork-join per call instead of two per field and
/// fill keeps the threads busy.
fn run<'f, const N: usize>(
    fills: impl IntoIterator<Item = &'f Fill>,
    dst: &mut [Vec<f32>; N],
    (dg, ds): (&Geometry, &Option<Slab>),
    src: &[Vec<f32>; N],
    sg: &Geometry,
    par: bool,
    add: bool,
) {
    let own = planes(ds, dg);
    // one fill per field: the work items write disjoint fields
    let mut fields: Vec<Option<&mut Vec<f32>>> = dst.iter_mut().map(Some).collect();
    let work: Vec<(&Fill, &mut Vec<f32>)> = fills
        .into_iter()
        .map(|f| {
            let d = fields[f.field].take();
            (
                f,
                d.unwrap_or_else(|| panic!("two fills of field {}", f.field)),
            )
        })
        .collect();
    let one =
        |(f, d): (&Fill, &mut Vec<f32>)| f.apply(d, (dg, own.clone()), &src[f.field], sg, add);
    if par {
        work.into_par_iter().for_each(one);
    } else {
        work.into_iter().for_each(one);
    }
}

impl Interface {
    /// The ghost-row tables of two consecutive blocks.
    pub(crate) fn new(upper: &Geometry, lower: &Geometry) -> Self {
        let n = upper.nz as isize;
        let up_rows = [n, n + 1];
        let low_rows = [-1, -2];
        type Src<'a> = (&'a Geometry, (isize, isize));
        let fills = |offs: &[[f64; 3]], rows: &[isize], dst: &Geometry, src: Src, f: Filter| {
            offs.iter()
                .enumerate()
                .map(|(c, &o)| Fill::new(c, o, rows, dst, src.0, src.1, f))
                .collect()
        };
        // The lower block's ghosts are filled first, from the upper block's
        // own rows; the upper block's ghosts then read the lower block's
        // rows from -2 (its ghosts) down; with factor 2 the lower block's
        // ghost row next to the interface is then filtered in depth too.
        let from_upper = (upper, (0, n - 1));
        let from_lower = (lower, (-2, lower.nz as isize - 1));
        // the filtered rows read two rows further: the upper block's ghost
        // rows, which hold the lower block's field by then
        let rows8 = (0, n + 1);
        let factor2 = (lower.h / upper.h - 2.0).abs() < 1e-9;
        let filtered = |offs: &[[f64; 3]]| -> Vec<Fill> {
            if !factor2 {
                return vec![];
            }
            offs.iter()
                .enumerate()
                .map(|(c, &o)| Fill::new(c, o, &[-1], lower, upper, rows8, Filter::Depth))
                .collect()
        };
        let set = |offs: &[[f64; 3]]| {
            let low8: Vec<Fill> = filtered(offs);
            FillSet {
                up: fills(offs, &up_rows, upper, from_lower, Filter::None),
                low: fills(offs, &low_rows, lower, from_upper, Filter::Lateral),
                low8_own: low8.iter().map(|f| f.taps_in(0, n - 1)).collect(),
                low8_ghost: low8.iter().map(|f| f.taps_in(n, n + 1)).collect(),
                low8,
            }
        };
        Interface {
            v: set(&V_OFFSETS),
            s: set(&S_OFFSETS),
        }
    }

    /// Whether the lower block's ghost row next to the interface is
    /// filtered in depth (factor 2), reading the upper block's ghost rows.
    pub(crate) fn filtered(&self) -> bool {
        !self.v.low8.is_empty()
    }

    /// The fills of the 3 velocities (N = 3) or the 6 stresses (N = 6).
    fn set<const N: usize>(&self) -> &FillSet {
        if N == V_OFFSETS.len() {
            &self.v
        } else {
            &self.s
        }
    }

    #[cfg(test)]
    /// Fill both blocks' ghost rows of the 3 velocities or the 6 stresses
    /// across the interface, both blocks at the same time.
    pub(crate) fn fill<const N: usize>(
        &self,
        upper: &mut [Vec<f32>; N],
        ug: &Geometry,
        lower: &mut [Vec<f32>; N],
        lg: &Geometry,
        par: bool,
    ) {
        self.fill_slabs(upper, (ug, &None), lower, (lg, &None), par);
    }

    /// [`Self::fill`] on the blocks' slabs of a split grid: each pass
    /// reads the other block's planes next to the slab's faces as the
    /// previous pass left them, so they are exchanged before it.
    pub(crate) fn fill_slabs<const N: usize>(
        &self,
        upper: &mut [Vec<f32>; N],
        (ug, us): (&Geometry, &Option<Slab>),
        lower: &mut [Vec<f32>; N],
        (lg, ls): (&Geometry, &Option<Slab>),
        par: bool,
    ) {
        let f = self.set::<N>();
        exchange(us, ug, upper);
        run(&f.low, lower, (lg, ls), upper, ug, par, false);
        exchange(ls, lg, lower);
        run(&f.up, upper, (ug, us), lower, lg, par, false);
        if !f.low8.is_empty() {
            exchange(us, ug, upper);
            run(&f.low8, lower, (lg, ls), upper, ug, par, false);
        }
    }

    #[cfg(test)]
    /// Fill both blocks' velocity ghost rows across the interface.
    pub(crate) fn velocity(
        &self,
        upper: &mut [Vec<f32>; 3],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 3],
        lg: &Geometry,
        par: bool,
    ) {
        self.fill(upper, ug, lower, lg, par);
    }

    #[cfg(test)]
    /// Fill both blocks' stress ghost rows across the interface.
    pub(crate) fn stress(
        &self,
        upper: &mut [Vec<f32>; 6],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 6],
        lg: &Geometry,
        par: bool,
    ) {
        self.fill(upper, ug, lower, lg, par);
    }

    /// The lower block's ghost rows of the fields `only` from the upper
    /// block's own rows alone: all of them unfiltered in depth, or
    /// (`own_taps`) only the filtered row, with only the filter's taps on
    /// those rows; [`Self::add_ghost_taps`] completes it.
    pub(crate) fn to_lower<const N: usize>(
        &self,
        upper: &[Vec<f32>; N],
        ug: &Geometry,
        lower: &mut [Vec<f32>; N],
        lg: (&Geometry, &Option<Slab>),
        (only, own_taps): (&[usize], bool),
        par: bool,
    ) {
        let f = self.set::<N>();
        let fills = if own_taps { &f.low8_own } else { &f.low };
        run(of(fills, only), lower, lg, upper, ug, par, false);
    }

    /// The upper block's ghost rows of the fields `only` from the lower
    /// block's rows, its ghost rows included (unfiltered: fill them first);
    /// with `filtered_only`, only the fields that the filtered row reads.
    pub(crate) fn to_upper<const N: usize>(
        &self,
        upper: &mut [Vec<f32>; N],
        ug: (&Geometry, &Option<Slab>),
        lower: &[Vec<f32>; N],
        lg: &Geometry,
        (only, filtered_only): (&[usize], bool),
        par: bool,
    ) {
        let f = self.set::<N>();
        let read = |u: &&Fill| !filtered_only || f.low8.iter().any(|g| g.field == u.field);
        run(
            of(&f.up, only).filter(read),
            upper,
            ug,
            lower,
            lg,
            par,
            false,
        );
    }

    /// Add the filter's taps on the upper block's ghost rows (filled from
    /// the lower block) to the lower block's filtered row, of the fields
    /// `only`.
    pub(crate) fn add_ghost_taps<const N: usize>(
        &self,
        upper: &[Vec<f32>; N],
        ug: &Geometry,
        lower: &mut [Vec<f32>; N],
        lg: (&Geometry, &Option<Slab>),
        only: &[usize],
        par: bool,
    ) {
        let fills = of(&self.set::<N>().low8_ghost, only);
        run(fills, lower, lg, upper, ug, par, true);
    }
}

/// The fills of `fills` that write one of the fields `only`.
fn of<'f>(fills: &'f [Fill], only: &'f [usize]) -> impl Iterator<Item = &'f Fill> {
    fills.iter().filter(move |f| only.contains(&f.field))
}
