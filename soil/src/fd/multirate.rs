//! Local time stepping of the deeper grid blocks: every block below the
//! top one takes q (odd) steps of dt / q per step dt of the top block.
//!
//! Why: the fastest layer of a deeper block (on the validation ground
//! layer 5, vp about 2000 m/s) may allow a much shorter step than the top
//! block's loam, which then sets the step of the top block's many fine
//! cells. With its own step, the top block takes the step of its own
//! ground, and the deeper blocks, with a few times fewer cells, the step
//! of theirs.
//!
//! # Method
//!
//! The multirate coupling of [`super::local`] (Tessmer, Geophysics 65,
//! 2000; Kang & Baag, BSSA 94, 2004, between grid blocks of different
//! spacing and step), here across the block interface of
//! [`super::interface`]: the upper block U steps at dt, the blocks below
//! (L, in lockstep among themselves) at dt / q. The spatial coupling is
//! unchanged (the same ghost rows, filled by the same interpolation); only
//! the times at which they are filled differ. One step of U, from
//! v(n - 1/2), s(n):
//!
//! 1. U's velocities to n + 1/2 (the pavement region's substeps to its
//!    middle, when it has one); the restriction of U's velocities to L's
//!    ghost rows is kept as G_v(n + 1/2);
//! 2. L's substeps m = 0 .. (q - 1)/2, each with its stress ghost rows at
//!    n + m/q and its velocity ghost rows at n + (m + 1/2)/q, linear in
//!    time through the kept restrictions; at m = (q - 1)/2 L's velocities
//!    are at n + 1/2, and fill U's velocity ghost rows;
//! 3. U's stresses to n + 1 (and the pavement region's remaining
//!    substeps); their restriction is kept as G_s(n + 1);
//! 4. L's remaining substeps; L's stresses at n + 1 fill U's stress ghost
//!    rows.
//!
//! With factor 2, the first deeper block's ghost row next to the interface
//! is low-pass filtered in depth too ([`super::interface`]), and the filter
//! reads the top block's ghost rows, which hold L's own field. The filter
//! is linear, so it is split: its taps on U's rows are taken with the
//! restriction at U's times; its taps on U's ghost rows are added at each
//! of L's substeps, from U's ghost rows filled from L as it is then
//! (restricting the whole row at U's times would read U's ghost rows one U
//! step old).
//!
//! The ghost rows take the restrictions at L's times linearly: velocities
//! through G_v(n - 1/2) and G_v(n + 1/2); stresses through G_s(n - 1) and
//! G_s(n) (extrapolated) for m <= (q - 1)/2, before U's s(n + 1) exists,
//! and through G_s(n) and G_s(n + 1) after. Each is second order in time,
//! as the scheme; U's ghost rows are filled only at times that L's steps
//! reach exactly (q odd).
//!
//! # What it guarantees, and what is measured
//!
//! Each block keeps its own stable step and unmodified update (absorbing
//! layers, damping memory, no special form). The coupling is consistent
//! and second order but conserves no discrete energy exactly, so its
//! stability over long runs is measured (`tests::multirate`: loam over a
//! stiff layer, and the validation ground on its automatic layout, each
//! with the pavement region and constant Q), as is the agreement with all
//! blocks at the deeper blocks' step.

use super::Simulation;
use super::block::State;
use super::halo::{Slab, exchange, planes};
use super::step::pair;
use crate::model::{Geometry, HALO};

/// The fields of each kind whose ghost rows in block 1 a deeper block's
/// update reads: those differentiated in depth (the velocity update takes
/// the depth derivatives of szz, sxz and syz, the stress update those of
/// every velocity). The ghost rows of sxx, syy and sxy would feed only
/// their own fields' ghost rows (no fill or filter mixes fields), which no
/// update reads: while the deeper blocks take their own steps, neither
/// block's ghost rows of those three are filled across the interface, and
/// they hold no meaningful value.
const KEPT_VELOCITIES: [usize; 3] = [0, 1, 2];
const KEPT_STRESSES: [usize; 3] = [2, 4, 5];

/// The fields kept of the kind with `n` fields (3 velocities, 6 stresses).
const fn kept_fields(n: usize) -> [usize; 3] {
    if n == 3 {
        KEPT_VELOCITIES
    } else {
        KEPT_STRESSES
    }
}

/// The top block's field of the kind with N fields (3 velocities, 6
/// stresses) restricted to block 1's ghost rows at one time, for the
/// fields of [`kept_fields`]: unfiltered (`plain`, both ghost rows), and
/// the filtered row (row -1, next to the interface) taking only the
/// filter's taps on the top block's own rows (`own`; its row -2 would be
/// `plain`'s).
struct Kept<const N: usize> {
    plain: [Vec<f32>; 3],
    own: [Vec<f32>; 3],
}

impl<const N: usize> Kept<N> {
    /// The fields kept, as indices of the kind's N.
    const FIELDS: [usize; 3] = kept_fields(N);

    fn zeros(g: &Geometry) -> Self {
        let rows = |n: usize| std::array::from_fn(|_| vec![0.0f32; ghost_len(g, n)]);
        Kept {
            plain: rows(HALO),
            own: rows(1),
        }
    }

    fn clear(&mut self) {
        for f in self.plain.iter_mut().chain(self.own.iter_mut()) {
            f.fill(0.0);
        }
    }

    fn values(&self) -> usize {
        self.plain.iter().chain(&self.own).map(Vec::len).sum()
    }
}

/// The deeper blocks' steps per step of the top block, and the top block's
/// recent restrictions to the first deeper block's ghost rows.
pub(crate) struct LowerRate {
    /// Steps of the deeper blocks per step of the top one (odd).
    q: usize,
    /// The restricted velocities at n - 1/2 and n + 1/2 (m/s, grid axes),
    /// on the ghost rows of every y plane of block 1 ([`Kept`]).
    v_prev: Kept<3>,
    v_now: Kept<3>,
    /// The restricted stresses at n - 1, n and n + 1 (Pa).
    s_prev: Kept<6>,
    s_now: Kept<6>,
    s_next: Kept<6>,
    /// The deeper blocks' receivers' velocities at n + 1/2 (m/s, grid
    /// axes), by receiver index (None for the top block's receivers).
    pub(super) mid: Vec<Option<[f64; 3]>>,
}

impl LowerRate {
    /// The stepping of the blocks below `top` (geometry of block 1: `geo1`)
    /// at `q` steps per step of the top block; None for q = 1.
    pub(crate) fn new(q: usize, geo1: &Geometry) -> Option<Self> {
        if q <= 1 {
            return None;
        }
        debug_assert!(q % 2 == 1, "the deeper blocks' substeps must be odd");
        Some(LowerRate {
            q,
            v_prev: Kept::zeros(geo1),
            v_now: Kept::zeros(geo1),
            s_prev: Kept::zeros(geo1),
            s_now: Kept::zeros(geo1),
            s_next: Kept::zeros(geo1),
            mid: vec![],
        })
    }

    /// Steps of the deeper blocks per step of the top one.
    pub(crate) fn substeps(&self) -> usize {
        self.q
    }

    /// Bytes of the kept restrictions.
    pub(crate) fn field_bytes(&self) -> usize {
        let v = [&self.v_prev, &self.v_now].map(Kept::values);
        let s = [&self.s_prev, &self.s_now, &self.s_next].map(Kept::values);
        4 * v.iter().chain(&s).sum::<usize>()
    }

    /// Back to rest.
    pub(crate) fn reset(&mut self) {
        self.v_prev.clear();
        self.v_now.clear();
        self.s_prev.clear();
        self.s_now.clear();
        self.s_next.clear();
        self.mid.clear();
    }

    /// Take the current state of `top` as steady history: the restrictions
    /// of its velocities (at n - 1/2) and stresses (at n, and at n - 1).
    #[cfg(test)]
    pub(crate) fn sync(&mut self, top: &mut Simulation) {
        restrict(top, velocities, &mut self.v_prev);
        restrict(top, stresses, &mut self.s_now);
        restrict(top, stresses, &mut self.s_prev);
    }

    /// Stage: the top block's velocities (the pavement region's included)
    /// are at n + 1/2; keep their restriction.
    pub(crate) fn top_velocity_done(&mut self, top: &mut Simulation) {
        restrict(top, velocities, &mut self.v_now);
    }

    /// The deeper blocks' substeps up to the velocity update of the middle
    /// one, then their velocities at n + 1/2 into the top block's ghost
    /// rows.
    pub(crate) fn substeps_to_mid(&mut self, top: &mut Simulation) {
        let mid = (self.q - 1) / 2;
        for m in 0..=mid {
            self.velocity_substep(top, m);
            if m < mid {
                self.stress_substep(top);
            }
        }
        // the ghost rows on both sides at n + 1/2 exactly, as with one step
        couple(top, velocities, (&self.v_now, &self.v_now, 0.0, 1.0), true);
        // the receivers' taps reach the planes next to a slab's faces
        for b in &mut top.lower {
            exchange(&b.slab, &b.geo, &mut b.st.v);
        }
        self.mid = top
            .receivers
            .iter()
            .map(|rc| (rc.block > 0).then(|| top.receiver_velocity(rc)))
            .collect();
    }

    /// Stage: the top block's stresses (the pavement region's included)
    /// are at n + 1; keep their restriction, take the deeper blocks'
    /// remaining substeps, and their stresses at n + 1 into the top block's
    /// ghost rows.
    pub(crate) fn finish(&mut self, top: &mut Simulation) {
        restrict(top, stresses, &mut self.s_next);
        let mid = (self.q - 1) / 2;
        self.stress_substep(top);
        for m in mid + 1..self.q {
            self.velocity_substep(top, m);
            self.stress_substep(top);
        }
        couple(top, stresses, (&self.s_next, &self.s_next, 0.0, 1.0), true);
        // n + 1 and n + 1/2 are the next step's n and n - 1/2
        std::mem::swap(&mut self.s_prev, &mut self.s_now);
        std::mem::swap(&mut self.s_now, &mut self.s_next);
        std::mem::swap(&mut self.v_prev, &mut self.v_now);
    }

    /// Substep m's velocity half in the deeper blocks: block 1's stress
    /// ghost rows at n + m/q, every deeper block's velocity stages and the
    /// interfaces between them, then block 1's velocity ghost rows at
    /// n + (m + 1/2)/q (for the middle substep, n + 1/2, by
    /// [`Self::substeps_to_mid`]).
    fn velocity_substep(&mut self, top: &mut Simulation, m: usize) {
        let q = self.q as f32;
        let th = m as f32 / q;
        let mid = (self.q - 1) / 2;
        let w = if m <= mid {
            (&self.s_now, &self.s_prev, 1.0 + th, -th)
        } else {
            (&self.s_now, &self.s_next, 1.0 - th, th)
        };
        couple(top, stresses, w, false);
        for b in &mut top.lower {
            b.stage_velocity();
        }
        for b in &mut top.lower {
            b.stage_velocity_boundary();
            b.stage_velocity_ghosts();
        }
        top.fill_interfaces_velocity(1);
        // the middle substep reaches n + 1/2, where the caller fills both
        // sides at once
        if m != mid {
            // v(n - 1/2) + tv (v(n + 1/2) - v(n - 1/2)) at n + (m + 1/2)/q
            let tv = (m as f32 + 0.5) / q + 0.5;
            couple(
                top,
                velocities,
                (&self.v_prev, &self.v_now, 1.0 - tv, tv),
                false,
            );
        }
    }

    /// A substep's stress half in the deeper blocks, and the interfaces
    /// between them.
    fn stress_substep(&mut self, top: &mut Simulation) {
        for b in &mut top.lower {
            b.stage_stress();
            b.stage_stress_ghosts();
        }
        top.fill_interfaces_stress(1);
    }
}

/// The velocities of a block's state.
fn velocities(s: &mut State) -> &mut [Vec<f32>; 3] {
    &mut s.v
}

/// The stresses of a block's state.
fn stresses(s: &mut State) -> &mut [Vec<f32>; 6] {
    &mut s.s
}

/// Block 1's ghost rows of one kind of field (`field`) at one of its
/// times, `wa a + wb b` of two kept restrictions, with the filtered row
/// completed from the top block's ghost rows filled from block 1 as it is;
/// with `full`, all of the top block's ghost rows are left filled from
/// block 1 (at the top block's times), otherwise only those the filter
/// reads.
fn couple<const N: usize>(
    top: &mut Simulation,
    field: fn(&mut State) -> &mut [Vec<f32>; N],
    (a, b, wa, wb): (&Kept<N>, &Kept<N>, f32, f32),
    full: bool,
) {
    let (up, low) = pair(&mut top.st, &top.geo, &top.slab, &mut top.lower, 0);
    let ((uf, ug, us), (lf, lg, ls)) = ((field(up.0), up.1, up.2), (field(low.0), low.1, low.2));
    let iface = &top.ifaces[0];
    let kept = &Kept::<N>::FIELDS;
    top.exec.install(|par| {
        // the top block's ghost rows read block 1's unfiltered ghost rows,
        // as with one step for all
        set_ghosts((lg, ls), lf, kept, (&a.plain, &b.plain, wa, wb), 0);
        // the tests step with the ghost rows not kept poisoned: a read of
        // one would blow every multirate test up
        #[cfg(test)]
        poison_unkept((lg, ls), lf, (ug, us), uf, kept);
        exchange(ls, lg, lf);
        iface.to_upper(uf, (ug, us), lf, lg, (kept, !full), par);
        set_ghosts((lg, ls), lf, kept, (&a.own, &b.own, wa, wb), 1);
        if iface.filtered() {
            exchange(us, ug, uf);
            iface.add_ghost_taps(uf, ug, lf, (lg, ls), kept, par);
        }
    });
}

/// Floats in `rows` rows per y plane (the last `rows` of the two ghost
/// rows above row 0, every padded column) over the y planes the block's
/// arrays hold ([`Geometry::stored`]; plane j's at j - first).
fn ghost_len(g: &Geometry, rows: usize) -> usize {
    let (first, end) = g.stored();
    (end - first) * rows * g.padded().0
}

/// Floats of the top block's restrictions a model at `q` steps per top
/// step keeps for its block 1 of geometry `geo1` ([`LowerRate`]): the 3
/// kept velocities at two times and the 3 kept stresses at three, both
/// ghost rows unfiltered and the filtered row with the filter's own taps
/// (none for q = 1).
pub(crate) fn kept_values(q: usize, geo1: &Geometry) -> usize {
    if q <= 1 {
        0
    } else {
        (2 + 3) * 3 * (ghost_len(geo1, HALO) + ghost_len(geo1, 1))
    }
}

/// The start of plane j's ghost rows (rows -HALO..0, every padded column).
fn ghost_start(g: &Geometry, j: usize) -> usize {
    g.idx(-(HALO as isize), j as isize, -(HALO as isize))
}

/// The top block's field (`field`) restricted to block 1's ghost rows,
/// kept in `out`.
fn restrict<const N: usize>(
    top: &mut Simulation,
    field: fn(&mut State) -> &mut [Vec<f32>; N],
    out: &mut Kept<N>,
) {
    let (up, low) = pair(&mut top.st, &top.geo, &top.slab, &mut top.lower, 0);
    let ((uf, ug, us), (lf, lg, ls)) = ((field(up.0), up.1, up.2), (field(low.0), low.1, low.2));
    exchange(us, ug, uf);
    let uf = &*uf;
    let iface = &top.ifaces[0];
    let kept = &Kept::<N>::FIELDS;
    top.exec.install(|par| {
        iface.to_lower(uf, ug, lf, (lg, ls), (kept, false), par);
        save_ghosts((lg, ls), lf, kept, &mut out.plain, 0);
        iface.to_lower(uf, ug, lf, (lg, ls), (kept, true), par);
        save_ghosts((lg, ls), lf, kept, &mut out.own, 1);
    });
}

/// Copy the ghost rows from row `skip` - HALO on (0: both, 1: the one next
/// to the interface) of the fields `fields` of block `g` into `out`.
fn save_ghosts<const N: usize>(
    (g, slab): (&Geometry, &Option<Slab>),
    f: &[Vec<f32>; N],
    fields: &[usize; 3],
    out: &mut [Vec<f32>; 3],
    skip: usize,
) {
    let px = g.padded().0;
    let (n, first) = ((HALO - skip) * px, g.stored().0);
    for (o, &c) in out.iter_mut().zip(fields) {
        for j in planes(slab, g) {
            o[(j - first) * n..][..n].copy_from_slice(&f[c][ghost_start(g, j) + skip * px..][..n]);
        }
    }
}

/// Set the ghost rows from row `skip` - HALO on of the fields `fields` of
/// block `g` to wa a + wb b.
fn set_ghosts<const N: usize>(
    (g, slab): (&Geometry, &Option<Slab>),
    f: &mut [Vec<f32>; N],
    fields: &[usize; 3],
    (a, b, wa, wb): (&[Vec<f32>; 3], &[Vec<f32>; 3], f32, f32),
    skip: usize,
) {
    let px = g.padded().0;
    let (n, first) = ((HALO - skip) * px, g.stored().0);
    for ((&c, a), b) in fields.iter().zip(a).zip(b) {
        for j in planes(slab, g) {
            let dst = &mut f[c][ghost_start(g, j) + skip * px..][..n];
            let q = (j - first) * n;
            for ((d, &x), &y) in dst.iter_mut().zip(&a[q..][..n]).zip(&b[q..][..n]) {
                *d = wa * x + wb * y;
            }
        }
    }
}

/// Fill the ghost rows of the fields not in `kept` with NaN: block 1's
/// above it (`g`, `f`) and the top block's below it (`ug`, `uf`).
#[cfg(test)]
fn poison_unkept<const N: usize>(
    (g, slab): (&Geometry, &Option<Slab>),
    f: &mut [Vec<f32>; N],
    (ug, us): (&Geometry, &Option<Slab>),
    uf: &mut [Vec<f32>; N],
    kept: &[usize; 3],
) {
    let (n, un) = (HALO * g.padded().0, HALO * ug.padded().0);
    for c in (0..N).filter(|c| !kept.contains(c)) {
        for j in planes(slab, g) {
            f[c][ghost_start(g, j)..][..n].fill(f32::NAN);
        }
        for j in planes(us, ug) {
            let below = ug.idx(-(HALO as isize), j as isize, ug.nz as isize);
            uf[c][below..][..un].fill(f32::NAN);
        }
    }
}
