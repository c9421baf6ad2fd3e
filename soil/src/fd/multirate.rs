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
//! stability over long runs is measured (`tests::multirate`), as are the
//! transmission and reflection of plane waves across the interface and the
//! agreement with all blocks at the deeper blocks' step.

use super::Simulation;
use super::step::pair;
use crate::model::{Geometry, HALO};

/// The deeper blocks' steps per step of the top block, and the top block's
/// recent restrictions to the first deeper block's ghost rows.
pub(crate) struct LowerRate {
    /// Steps of the deeper blocks per step of the top one (odd).
    q: usize,
    /// The restricted velocities at n - 1/2 and n + 1/2 (m/s, grid axes),
    /// the two ghost rows of every y plane of block 1.
    v_prev: [Vec<f32>; 3],
    v_now: [Vec<f32>; 3],
    /// The restricted stresses at n - 1, n and n + 1 (Pa).
    s_prev: [Vec<f32>; 6],
    s_now: [Vec<f32>; 6],
    s_next: [Vec<f32>; 6],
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
        let len = ghost_len(geo1);
        let z6 = || std::array::from_fn(|_| vec![0.0f32; len]);
        let z3 = || std::array::from_fn(|_| vec![0.0f32; len]);
        Some(LowerRate {
            q,
            v_prev: z3(),
            v_now: z3(),
            s_prev: z6(),
            s_now: z6(),
            s_next: z6(),
            mid: vec![],
        })
    }

    /// Steps of the deeper blocks per step of the top one.
    pub(crate) fn substeps(&self) -> usize {
        self.q
    }

    /// Back to rest.
    pub(crate) fn reset(&mut self) {
        for f in self
            .v_prev
            .iter_mut()
            .chain(self.v_now.iter_mut())
            .chain(self.s_prev.iter_mut())
            .chain(self.s_now.iter_mut())
            .chain(self.s_next.iter_mut())
        {
            f.fill(0.0);
        }
        self.mid.clear();
    }

    /// Take the current state of `top` as steady history: the restrictions
    /// of its velocities (at n - 1/2) and stresses (at n, and at n - 1).
    #[cfg(test)]
    pub(crate) fn sync(&mut self, top: &mut Simulation) {
        restrict_velocity(top, &mut self.v_prev);
        restrict_stress(top, &mut self.s_now);
        for (p, n) in self.s_prev.iter_mut().zip(&self.s_now) {
            p.copy_from_slice(n);
        }
    }

    /// Stage: the top block's velocities (the pavement region's included)
    /// are at n + 1/2; keep their restriction.
    pub(crate) fn top_velocity_done(&mut self, top: &mut Simulation) {
        restrict_velocity(top, &mut self.v_now);
    }

    /// The deeper blocks' substeps up to the velocity update of the middle
    /// one, then their velocities at n + 1/2 into the top block's ghost
    /// rows.
    pub(crate) fn to_mid(&mut self, top: &mut Simulation) {
        let mid = (self.q - 1) / 2;
        for m in 0..=mid {
            self.velocity_substep(top, m);
            if m < mid {
                self.stress_substep(top);
            }
        }
        // the ghost rows at n + 1/2 exactly, which the fill below reads
        set_ghosts(&top.lower[0].geo.clone(), &mut top.lower[0].st.v, &self.v_now, &self.v_now, 0.0, 1.0);
        self.mid = top
            .receivers
            .iter()
            .map(|rc| (rc.block > 0).then(|| top.receiver_velocity(rc)))
            .collect();
        let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, 0);
        top.exec.install(|par| {
            top.ifaces[0].velocity_to_upper(&mut up.0.v, up.1, &low.0.v, low.1, par)
        });
    }

    /// Stage: the top block's stresses (the pavement region's included)
    /// are at n + 1; keep their restriction, take the deeper blocks'
    /// remaining substeps, and their stresses at n + 1 into the top block's
    /// ghost rows.
    pub(crate) fn finish(&mut self, top: &mut Simulation) {
        restrict_stress(top, &mut self.s_next);
        let mid = (self.q - 1) / 2;
        self.stress_substep(top);
        for m in mid + 1..self.q {
            self.velocity_substep(top, m);
            self.stress_substep(top);
        }
        let g1 = top.lower[0].geo.clone();
        set_ghosts(&g1, &mut top.lower[0].st.s, &self.s_next, &self.s_next, 0.0, 1.0);
        let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, 0);
        top.exec.install(|par| {
            top.ifaces[0].stress_to_upper(&mut up.0.s, up.1, &low.0.s, low.1, par)
        });
        // n + 1 and n + 1/2 are the next step's n and n - 1/2
        std::mem::swap(&mut self.s_prev, &mut self.s_now);
        std::mem::swap(&mut self.s_now, &mut self.s_next);
        std::mem::swap(&mut self.v_prev, &mut self.v_now);
    }

    /// Substep m's velocity half in the deeper blocks: block 1's stress
    /// ghost rows at n + m/q, every deeper block's velocity stages and the
    /// interfaces between them, then block 1's velocity ghost rows at
    /// n + (m + 1/2)/q.
    fn velocity_substep(&mut self, top: &mut Simulation, m: usize) {
        let q = self.q as f32;
        let th = m as f32 / q;
        let mid = (self.q - 1) / 2;
        let g1 = top.lower[0].geo.clone();
        if m <= mid {
            set_ghosts(&g1, &mut top.lower[0].st.s, &self.s_now, &self.s_prev, 1.0 + th, -th);
        } else {
            set_ghosts(&g1, &mut top.lower[0].st.s, &self.s_now, &self.s_next, 1.0 - th, th);
        }
        for b in &mut top.lower {
            b.stage_velocity();
        }
        for b in &mut top.lower {
            b.stage_velocity_boundary();
            b.stage_velocity_ghosts();
        }
        for b in 1..top.ifaces.len() {
            let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, b);
            top.exec
                .install(|par| top.ifaces[b].velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par));
        }
        // v(n - 1/2) + tv (v(n + 1/2) - v(n - 1/2)) at n + (m + 1/2)/q
        let tv = (m as f32 + 0.5) / q + 0.5;
        set_ghosts(&g1, &mut top.lower[0].st.v, &self.v_prev, &self.v_now, 1.0 - tv, tv);
    }

    /// A substep's stress half in the deeper blocks, and the interfaces
    /// between them.
    fn stress_substep(&mut self, top: &mut Simulation) {
        for b in &mut top.lower {
            b.stage_stress();
            b.stage_stress_ghosts();
        }
        for b in 1..top.ifaces.len() {
            let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, b);
            top.exec
                .install(|par| top.ifaces[b].stress(&mut up.0.s, up.1, &mut low.0.s, low.1, par));
        }
    }
}

/// Floats in the two ghost rows above row 0 over the y planes 0..ny.
fn ghost_len(g: &Geometry) -> usize {
    g.ny * HALO * g.padded().0
}

/// The start of plane j's ghost rows (rows -HALO..0, every padded column).
fn ghost_start(g: &Geometry, j: usize) -> usize {
    g.idx(-(HALO as isize), j as isize, -(HALO as isize))
}

/// The top block's velocities restricted to block 1's ghost rows, kept in
/// `out`.
fn restrict_velocity(top: &mut Simulation, out: &mut [Vec<f32>; 3]) {
    let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, 0);
    top.exec
        .install(|par| top.ifaces[0].velocity_to_lower(&up.0.v, up.1, &mut low.0.v, low.1, par));
    save_ghosts(low.1, &low.0.v, out);
}

/// The top block's stresses restricted to block 1's ghost rows, kept in
/// `out`.
fn restrict_stress(top: &mut Simulation, out: &mut [Vec<f32>; 6]) {
    let (up, low) = pair(&mut top.st, &top.geo, &mut top.lower, 0);
    top.exec
        .install(|par| top.ifaces[0].stress_to_lower(&up.0.s, up.1, &mut low.0.s, low.1, par));
    save_ghosts(low.1, &low.0.s, out);
}

/// Copy the ghost rows of every field of block `g` into `out`.
fn save_ghosts<const N: usize>(g: &Geometry, f: &[Vec<f32>; N], out: &mut [Vec<f32>; N]) {
    let n = HALO * g.padded().0;
    for (o, f) in out.iter_mut().zip(f) {
        for j in 0..g.ny {
            o[j * n..][..n].copy_from_slice(&f[ghost_start(g, j)..][..n]);
        }
    }
}

/// Set the ghost rows of every field of block `g` to wa a + wb b.
fn set_ghosts<const N: usize>(
    g: &Geometry,
    f: &mut [Vec<f32>; N],
    a: &[Vec<f32>; N],
    b: &[Vec<f32>; N],
    wa: f32,
    wb: f32,
) {
    let n = HALO * g.padded().0;
    for ((f, a), b) in f.iter_mut().zip(a).zip(b) {
        for j in 0..g.ny {
            let dst = &mut f[ghost_start(g, j)..][..n];
            for ((d, &x), &y) in dst.iter_mut().zip(&a[j * n..][..n]).zip(&b[j * n..][..n]) {
                *d = wa * x + wb * y;
            }
        }
    }
}
