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
//!   fine block's own nodes at the same positions, with the same tricubic
//!   interpolation: with an odd factor the staggered positions of both
//!   grids coincide (plain injection, as in Kristek et al.); with factor 2
//!   the coarse half-cell positions fall midway between two fine ones and
//!   take the 4-point midpoint weights (-1, 9, 9, -1) / 16, which pass the
//!   coarse grid's wavelengths to fourth order and null the fine grid's
//!   Nyquist wave;
//! * with factor 2, the coarse block's ghost row next to the interface at
//!   half positions in depth (vz, sxz, syz) is then filtered in depth by
//!   8-point low-pass weights ([`MID8`]) that also reach the fine block's
//!   ghost rows (just filled from the coarse block). The 4-point weights pass 88 % of a
//!   wave at the coarse grid's Nyquist: fine-grid waves the coarse grid
//!   cannot carry are aliased into it. Kristek, Moczo & Galis (GJI 183,
//!   2010) name this as the cause of the instability of discontinuous
//!   grids and filter their restriction for it. Here, without the filter,
//!   a material contrast in the coarse block's first rows made the energy
//!   grow again a few thousand steps after the source (the validation
//!   ground with the interface above layer 4: sevenfold every 500 steps);
//!   with it the energy decays to its floor. The row next to the interface
//!   is the one that matters (filtering the far row alone does not cure
//!   it, and it is left unfiltered).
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
//! filter): P and S at normal incidence below 0.7 % echo, oblique P (30-60
//! degrees) below 0.5 %; the transmitted peaks within 0.25 % of the closed
//! form; a point source above the interface within 1.3 % RMS at buried
//! receivers below it.
//!
//! The absorbing layers run through the interface as one medium: every
//! block's CPML has the damping profile d(x) of the uniform fine grid at
//! the same positions (its own layer's cell count over the same metres,
//! the whole model's fastest P wave; `tests::blocks` checks it node by
//! node).

use rayon::prelude::*;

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

/// Cubic (4-point Lagrange) interpolation along one axis: for each
/// destination node its four source nodes and their weights (a node of the
/// source takes that node alone).
#[derive(Debug, Clone)]
struct Interp {
    nodes: Vec<[usize; 4]>,
    w: Vec<[f32; 4]>,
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

/// The four source nodes and their weights at the continuous source index
/// `f` of `n` nodes: centred on the bracketing pair, shifted inward at the
/// ends of a non-periodic axis (a one-sided stencil of the same order, which
/// also extrapolates to a position past the last node).
fn stencil(f: f64, n: usize, periodic: bool) -> ([usize; 4], [f32; 4]) {
    let r = f.round();
    // a node of the source takes that node alone; past the last node (the
    // outermost half position of a coarser block) it is extrapolated
    if (f - r).abs() < 1e-9 && (periodic || (0.0..=(n - 1) as f64).contains(&r)) {
        let m = if periodic {
            (r as i64).rem_euclid(n as i64) as usize
        } else {
            r as usize
        };
        return ([m; 4], [1.0, 0.0, 0.0, 0.0]);
    }
    let mut base = f.floor() as i64 - 1;
    if !periodic {
        base = base.clamp(0, (n as i64 - 4).max(0));
    }
    let w = lagrange4(f - base as f64).map(|x| x as f32);
    let node = |q: i64| {
        if periodic {
            q.rem_euclid(n as i64) as usize
        } else {
            q.clamp(0, n as i64 - 1) as usize
        }
    };
    (
        [node(base), node(base + 1), node(base + 2), node(base + 3)],
        w,
    )
}

impl Interp {
    /// Destination nodes `0..n_dst` at positions `pos(i)` (m), source nodes
    /// at `x0 + (m + off) h`.
    fn new(
        n_dst: usize,
        pos: impl Fn(f64) -> f64,
        n_src: usize,
        x0: f64,
        h: f64,
        off: f64,
        periodic: bool,
    ) -> Self {
        let (nodes, w) = (0..n_dst)
            .map(|i| stencil((pos(i as f64) - x0) / h - off, n_src, periodic))
            .unzip();
        Interp { nodes, w }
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

/// The ghost rows of one field of the destination block.
#[derive(Debug, Clone)]
struct Fill {
    field: usize,
    rows: Vec<GhostRow>,
    x: Interp,
    y: Interp,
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
        filter: bool,
    ) -> Self {
        let x = Interp::new(
            dst.nx,
            |i| dst.x_of(i + off[0]),
            src.nx,
            src.x0,
            src.h,
            off[0],
            src.periodic_x,
        );
        let y = Interp::new(
            dst.ny,
            |j| dst.y_of(j + off[1]),
            src.ny,
            src.y0,
            src.h,
            off[1],
            src.periodic_y,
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
                if filter && dst.h > src.h && (t - 0.5).abs() < 1e-9 {
                    let lo = f.floor() as isize;
                    assert!(
                        lo - 3 >= src_rows.0 && lo + 4 <= src_rows.1,
                        "the filtered restriction reads rows {} to {}, outside {src_rows:?}",
                        lo - 3,
                        lo + 4
                    );
                    ks = [lo - 3, lo - 2, lo - 1, lo, lo + 1, lo + 2, lo + 3, lo + 4];
                    w = MID8;
                }
                (k, ks, w.map(|x| x as f32))
            })
            .collect();
        Fill { field, rows, x, y }
    }

    /// Fill the rows: per destination plane, first the source rows
    /// combined in depth and y over the whole source row (contiguous, so it
    /// vectorises), then the interpolation along x. Planes in parallel when
    /// `par`.
    fn apply(&self, dst: &mut [f32], dg: &Geometry, src: &[f32], sg: &Geometry, par: bool) {
        let (pl, px) = (dg.plane_len(), dg.padded().0);
        let one = |(j, plane): (usize, &mut [f32])| {
            let (js, wy) = (self.y.nodes[j], self.y.w[j]);
            let mut tmp = vec![0.0f32; sg.nx];
            for &(k, ks, wz) in &self.rows {
                tmp.fill(0.0);
                for q in 0..TAPS {
                    for p in 0..4 {
                        let w = wz[q] * wy[p];
                        if w == 0.0 {
                            continue;
                        }
                        let ra = &src[sg.idx(0, js[p] as isize, ks[q])..][..sg.nx];
                        for (t, &a) in tmp.iter_mut().zip(ra) {
                            *t += w * a;
                        }
                    }
                }
                let row = &mut plane[(k + HALO as isize) as usize * px + HALO..][..dg.nx];
                for (i, d) in row.iter_mut().enumerate() {
                    let (is, wx) = (self.x.nodes[i], self.x.w[i]);
                    *d = wx[0] * tmp[is[0]]
                        + wx[1] * tmp[is[1]]
                        + wx[2] * tmp[is[2]]
                        + wx[3] * tmp[is[3]];
                }
            }
        };
        let planes = &mut dst[HALO * pl..][..dg.ny * pl];
        if par {
            planes.par_chunks_mut(pl).enumerate().for_each(one);
        } else {
            planes.chunks_mut(pl).enumerate().for_each(one);
        }
    }
}

/// The coupling of the block above (`upper`) and the block below.
#[derive(Debug, Clone)]
pub(crate) struct Interface {
    /// The upper block's ghost rows below it, from the lower block.
    v_up: Vec<Fill>,
    s_up: Vec<Fill>,
    /// The lower block's ghost rows above it, from the upper block.
    v_low: Vec<Fill>,
    s_low: Vec<Fill>,
    /// Factor 2: the lower block's ghost row next to the interface at half
    /// positions in depth (vz, sxz, syz) again, low-pass filtered in depth
    /// ([`MID8`]), from the upper block's rows and its ghost rows below
    /// (filled from the lower block in between).
    v_low8: Vec<Fill>,
    s_low8: Vec<Fill>,
}

impl Interface {
    /// The ghost-row tables of two consecutive blocks.
    pub(crate) fn new(upper: &Geometry, lower: &Geometry) -> Self {
        let n = upper.nz as isize;
        let up_rows = [n, n + 1];
        let low_rows = [-1, -2];
        type Src<'a> = (&'a Geometry, (isize, isize));
        let fills = |offs: &[[f64; 3]], rows: &[isize], dst: &Geometry, src: Src| {
            offs.iter()
                .enumerate()
                .map(|(c, &o)| Fill::new(c, o, rows, dst, src.0, src.1, false))
                .collect()
        };
        // The lower block's ghosts are filled first, from the upper block's
        // own rows; the upper block's ghosts then read the lower block's
        // rows from -2 (its ghosts) down; with factor 2 the lower block's
        // ghosts at half positions in depth are then filtered again.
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
                .filter(|(_, o)| o[2] != 0.0)
                .map(|(c, &o)| Fill::new(c, o, &[-1], lower, upper, rows8, true))
                .collect()
        };
        Interface {
            v_up: fills(&V_OFFSETS, &up_rows, upper, from_lower),
            s_up: fills(&S_OFFSETS, &up_rows, upper, from_lower),
            v_low: fills(&V_OFFSETS, &low_rows, lower, from_upper),
            s_low: fills(&S_OFFSETS, &low_rows, lower, from_upper),
            v_low8: filtered(&V_OFFSETS),
            s_low8: filtered(&S_OFFSETS),
        }
    }

    /// Fill both blocks' velocity ghost rows across the interface.
    pub(crate) fn velocity(
        &self,
        upper: &mut [Vec<f32>; 3],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 3],
        lg: &Geometry,
        par: bool,
    ) {
        for f in &self.v_low {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
        for f in &self.v_up {
            f.apply(&mut upper[f.field], ug, &lower[f.field], lg, par);
        }
        for f in &self.v_low8 {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
    }

    /// Fill both blocks' stress ghost rows across the interface.
    pub(crate) fn stress(
        &self,
        upper: &mut [Vec<f32>; 6],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 6],
        lg: &Geometry,
        par: bool,
    ) {
        for f in &self.s_low {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
        for f in &self.s_up {
            f.apply(&mut upper[f.field], ug, &lower[f.field], lg, par);
        }
        for f in &self.s_low8 {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
    }
}

impl Interface {
    /// The lower block's velocity ghost rows from the upper block's nodes
    /// (and, filtered, from its ghost rows as they are).
    pub(crate) fn velocity_to_lower(
        &self,
        upper: &[Vec<f32>; 3],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 3],
        lg: &Geometry,
        par: bool,
    ) {
        for f in self.v_low.iter().chain(&self.v_low8) {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
    }

    /// The upper block's velocity ghost rows from the lower block's rows
    /// (its ghost rows included: fill those first).
    pub(crate) fn velocity_to_upper(
        &self,
        upper: &mut [Vec<f32>; 3],
        ug: &Geometry,
        lower: &[Vec<f32>; 3],
        lg: &Geometry,
        par: bool,
    ) {
        for f in &self.v_up {
            f.apply(&mut upper[f.field], ug, &lower[f.field], lg, par);
        }
    }

    /// The lower block's stress ghost rows from the upper block's nodes
    /// (and, filtered, from its ghost rows as they are).
    pub(crate) fn stress_to_lower(
        &self,
        upper: &[Vec<f32>; 6],
        ug: &Geometry,
        lower: &mut [Vec<f32>; 6],
        lg: &Geometry,
        par: bool,
    ) {
        for f in self.s_low.iter().chain(&self.s_low8) {
            f.apply(&mut lower[f.field], lg, &upper[f.field], ug, par);
        }
    }

    /// The upper block's stress ghost rows from the lower block's rows (its
    /// ghost rows included: fill those first).
    pub(crate) fn stress_to_upper(
        &self,
        upper: &mut [Vec<f32>; 6],
        ug: &Geometry,
        lower: &[Vec<f32>; 6],
        lg: &Geometry,
        par: bool,
    ) {
        for f in &self.s_up {
            f.apply(&mut upper[f.field], ug, &lower[f.field], lg, par);
        }
    }
}
