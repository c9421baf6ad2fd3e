//! One time step as an ordered list of stages over every block:
//!
//! 1. velocity update: interior scheme and, inside the CPML layers, the
//!    memory variables and their correction, fused per row (module `kernel`),
//!    over runs of y planes in parallel,
//! 2. loads (point sources on the top vz row, [`super::sources`]),
//! 3. velocity boundaries (dashpots / rigid),
//! 4. velocity ghosts (free-surface images, symmetry plane, periodic), then
//!    the velocity ghost rows across the block interfaces,
//! 5. stress update (free-surface row, Rayleigh beta term or constant-Q
//!    memory variables) and its CPML corrections, fused the same way,
//! 6. stress ghosts, then across the block interfaces,
//! 7. record (receivers, surface displacement, surface peaks),
//! 8. blow-up check every `blowup_check_steps` steps.
//!
//! The energy check (`fd::energy`) runs the same stages. Under local time
//! stepping the pavement region's substeps run between stages 4 and 5 and
//! after 6, and the interface fills are repeated once the region's values
//! are in the top block ([`super::local`]); the deeper blocks' own substeps
//! run there too, half before the top block's stress update and half after
//! ([`super::multirate`]).

use thiserror::Error;

use super::Simulation;
use super::block::State;
use super::cpml::plane_regs;
use super::exec::plane_sets;
use super::halo::{Flight, Slab, begin, inner_planes};
use super::local::LocalStep;
use super::multirate::LowerRate;
use super::sources::max_travel_m;
use crate::kernel::{self, StressItem, VelItem};
use crate::load::{PointSource, WheelLoad};
use crate::model::{Geometry, HALO};

/// Pieces the interior update of a slab's stage is cut into while its
/// halo travels, each followed by a call into the transport (MPI moves a
/// large message only inside its calls).
const OVERLAP_PIECES: usize = 2;

/// Blow-up of the time stepping.
#[derive(Debug, Clone, Error, serde::Serialize)]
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

/// A [`BlowUp`] read back (a split grid's ranks send it): its field's
/// name as text.
#[derive(serde::Deserialize)]
struct BlowUpRead {
    step: u64,
    time_s: f64,
    field: String,
    value: f64,
    x_m: f64,
    y_m: f64,
    depth_m: f64,
}

impl<'de> serde::Deserialize<'de> for BlowUp {
    fn deserialize<D: serde::Deserializer<'de>>(d: D) -> Result<Self, D::Error> {
        BlowUpRead::deserialize(d).map(BlowUp::from)
    }
}

impl From<BlowUpRead> for BlowUp {
    fn from(b: BlowUpRead) -> Self {
        BlowUp {
            step: b.step,
            time_s: b.time_s,
            field: ["vx", "vy", "vz"]
                .into_iter()
                .find(|n| *n == b.field)
                .unwrap_or("velocity"),
            value: b.value,
            x_m: b.x_m,
            y_m: b.y_m,
            depth_m: b.depth_m,
        }
    }
}

impl Simulation {
    /// Advance one coupling window of `n_substeps` steps, loads linearly
    /// interpolated (force and position) from `start` to `end`; the load
    /// applied in substep s is the one at t0 + s dt, discretised once per
    /// window ([`super::sources`]).
    pub fn advance_window(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
        n_substeps: usize,
    ) -> Result<(), BlowUp> {
        self.advance_window_of(start, end, n_substeps, max_travel_m(start, end))
    }

    /// [`Self::advance_window`] under some of a window's loads, `travel_m`
    /// (m) the largest travel of all of them ([`max_travel_m`]): a slab
    /// given only the loads that reach its planes steps as it would under
    /// all of them.
    pub fn advance_window_of(
        &mut self,
        start: &[WheelLoad],
        end: &[WheelLoad],
        n_substeps: usize,
        travel_m: f64,
    ) -> Result<(), BlowUp> {
        assert_eq!(
            start.len(),
            end.len(),
            "start and end load lists must correspond index by index"
        );
        if n_substeps == 0 {
            return Ok(());
        }
        let src = self.window_sources(start, end, n_substeps, travel_m);
        // The whole window on one of the pool's threads: each stage's
        // parallel work then starts from inside the pool, instead of being
        // handed to it (and waited for) from outside at every stage.
        let exec = self.exec.clone();
        exec.install(|_| {
            let mut now = src.at(0, n_substeps);
            for s in 0..n_substeps {
                if self.lts.is_some() {
                    // the pavement's substeps see the load move inside the step
                    let next = src.at(s + 1, n_substeps);
                    self.step_between(&now, &next)?;
                    now = next;
                } else {
                    self.step_with(&now)?;
                    if s + 1 < n_substeps {
                        now = src.at(s + 1, n_substeps);
                    }
                }
            }
            Ok(())
        })
    }

    /// One time step with the given point sources (N, pushing down).
    pub fn step_with(&mut self, src: &[PointSource]) -> Result<(), BlowUp> {
        self.step_between(src, src)
    }

    /// One time step whose point sources go linearly from `now` at its
    /// start to `next` at its end (only the local time stepping of the
    /// pavement sees the difference; every other node takes `now`).
    pub fn step_between(
        &mut self,
        now: &[PointSource],
        next: &[PointSource],
    ) -> Result<(), BlowUp> {
        let region = match (self.lts.take(), self.rate.take()) {
            (None, None) => {
                self.half_step_velocity(now);
                self.half_step_stress();
                Ok(())
            }
            (Some(mut l), None) => {
                let r = l.step(self, now, next);
                self.lts = Some(l);
                r
            }
            (mut l, Some(mut q)) => {
                let r = self.step_multirate(l.as_deref_mut(), &mut q, now, next);
                self.lts = l;
                self.rate = Some(q);
                r
            }
        };
        if self.slab.is_none() {
            region?;
            self.stage_record();
            return self.finish_step();
        }
        // a slab of a split grid goes on to the step's end: its checks sum
        // over every rank, so every rank takes them and all stop together
        self.stage_record();
        region.and(self.finish_step())
    }

    /// One step of the top block with the deeper blocks' own substeps
    /// ([`super::multirate`]) and the pavement region's ([`super::local`]),
    /// when it has one.
    fn step_multirate(
        &mut self,
        mut lts: Option<&mut LocalStep>,
        rate: &mut LowerRate,
        now: &[PointSource],
        next: &[PointSource],
    ) -> Result<(), BlowUp> {
        if let Some(l) = lts.as_deref_mut() {
            l.begin(self, now, next);
        }
        self.top_half_step_velocity(now);
        if let Some(l) = lts.as_deref_mut() {
            l.velocity_done(self);
            l.substeps_to_mid(self);
        }
        rate.top_velocity_done(self);
        rate.substeps_to_mid(self);
        self.stage_stress();
        self.stage_stress_ghosts();
        if let Some(l) = lts.as_deref_mut() {
            l.finish(self);
        }
        rate.finish(self);
        match lts {
            Some(l) => l.end(self),
            None => Ok(()),
        }
    }

    /// Stages 1-4 in the top block alone.
    fn top_half_step_velocity(&mut self, src: &[PointSource]) {
        self.stage_velocity();
        self.stage_loads(src);
        self.stage_velocity_boundary();
        self.stage_velocity_ghosts();
    }

    /// Stages 1-4 in every block, then the velocity ghost rows across the
    /// block interfaces.
    pub(super) fn half_step_velocity(&mut self, src: &[PointSource]) {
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
        self.fill_interfaces_velocity(0);
    }

    /// The velocity ghost rows across every block interface from `first`
    /// down.
    pub(super) fn fill_interfaces_velocity(&mut self, first: usize) {
        for (b, f) in self.ifaces.iter().enumerate().skip(first) {
            let (up, low) = pair(&mut self.st, &self.geo, &self.slab, &mut self.lower, b);
            self.exec.install(|par| {
                f.fill_slabs(&mut up.0.v, (up.1, up.2), &mut low.0.v, (low.1, low.2), par)
            });
        }
    }

    /// The stress ghost rows across every block interface from `first`
    /// down.
    pub(super) fn fill_interfaces_stress(&mut self, first: usize) {
        for (b, f) in self.ifaces.iter().enumerate().skip(first) {
            let (up, low) = pair(&mut self.st, &self.geo, &self.slab, &mut self.lower, b);
            self.exec.install(|par| {
                f.fill_slabs(&mut up.0.s, (up.1, up.2), &mut low.0.s, (low.1, low.2), par)
            });
        }
    }

    /// Stages 5-6 in every block, then the stress ghost rows across the
    /// block interfaces.
    pub(super) fn half_step_stress(&mut self) {
        self.stage_stress();
        self.stage_stress_ghosts();
        for b in &mut self.lower {
            b.stage_stress();
            b.stage_stress_ghosts();
        }
        self.fill_interfaces_stress(0);
    }

    /// The y planes this block updates: all of them, or its slab's own.
    pub(super) fn own_planes(&self) -> std::ops::Range<usize> {
        super::halo::planes(&self.slab, &self.geo)
    }

    /// Stage 8: count the step, check for blow-up in every block.
    pub(super) fn finish_step(&mut self) -> Result<(), BlowUp> {
        self.step += 1;
        let q = self.rate.as_ref().map_or(1, |r| r.substeps()) as u64;
        for b in &mut self.lower {
            b.step += q;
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
    ///
    /// A slab of a split grid sends its stresses next to its faces, updates
    /// the planes that need none of its neighbours' while they travel, and
    /// the planes next to its faces once they have arrived.
    pub(super) fn stage_velocity(&mut self) {
        self.overlapped(|st| &mut st.s, Self::velocity_on);
    }

    /// Runs `update` over the planes that need none of the neighbours'
    /// halo while the fields `sent` picks (the ones `update` reads) travel
    /// to them, then over the planes next to the slab's faces once they
    /// have arrived; a block that is no slab updates every plane at once.
    fn overlapped<const N: usize>(
        &mut self,
        sent: fn(&mut State) -> &mut [Vec<f32>; N],
        update: fn(&mut Self, &dyn Fn(usize) -> bool, Option<&mut Flight>),
    ) {
        // the update reads no slab: the flight holds it meanwhile
        let slab = self.slab.take();
        let inner = inner_planes(&slab, &self.geo);
        {
            let mut flight = begin(&slab, &self.geo, sent(&mut self.st));
            update(self, &|j| inner.contains(&j), flight.as_mut());
            if let Some(f) = flight {
                f.end(&self.geo, sent(&mut self.st));
            }
        }
        self.slab = slab;
        if self.slab.is_some() {
            let own = self.own_planes();
            update(self, &|j| own.contains(&j) && !inner.contains(&j), None);
        }
    }

    /// The velocity update of the planes j with `keep(j)`, in
    /// [`OVERLAP_PIECES`] pieces with the exchange's progress between them
    /// when one is in flight.
    fn velocity_on(&mut self, keep: &dyn Fn(usize) -> bool, mut flight: Option<&mut Flight>) {
        let g = &self.geo;
        let (nx, nz) = (g.nx, g.nz);
        let stored = g.stored();
        let ny = stored.1 - stored.0;
        let pl = g.plane_len();
        let [sxx, syy, szz, sxy, sxz, syz] = &self.st.s;
        let s: [&[f32]; 6] = [sxx, syy, szz, sxy, sxz, syz];
        let fields = plane_sets(&mut self.st.v, pl, HALO, ny);
        let regs = plane_regs(&self.pml_info, &mut self.pml_psi, stored, nx, nz, true);
        let mut items: Vec<VelItem> = fields
            .into_iter()
            .zip(regs)
            .enumerate()
            .map(|(q, x)| (stored.0 + q, x))
            .filter(|(j, _)| keep(*j))
            .map(|(j, (v, regs))| VelItem { j, v, regs })
            .collect();
        let x = kernel::VelInputs {
            g: &self.kg,
            c: &self.c,
            s,
            a1: self.a1,
        };
        let pieces = if flight.is_some() { OVERLAP_PIECES } else { 1 };
        let size = items.len().div_ceil(pieces).max(1);
        for (n, piece) in items.chunks_mut(size).enumerate() {
            if n > 0
                && let Some(f) = flight.as_deref_mut()
            {
                f.progress();
            }
            let per = piece.len().div_ceil(self.chunks).max(1);
            let work: Vec<&mut [VelItem]> = piece.chunks_mut(per).collect();
            self.exec.for_each(work, |ch| kernel::vel_chunk(&x, ch));
        }
    }

    /// Stage 5: stress update (free-surface row, Rayleigh beta term or
    /// constant-Q memory variables) and
    /// CPML corrections, fused per row; a slab's velocities next to its
    /// faces travel meanwhile, as in [`Self::stage_velocity`].
    pub(super) fn stage_stress(&mut self) {
        self.overlapped(|st| &mut st.v, Self::stress_on);
    }

    /// The stress update of the planes j with `keep(j)`, in pieces as
    /// [`Self::velocity_on`].
    fn stress_on(&mut self, keep: &dyn Fn(usize) -> bool, mut flight: Option<&mut Flight>) {
        let g = &self.geo;
        let (nx, nz) = (g.nx, g.nz);
        let stored = g.stored();
        let ny = stored.1 - stored.0;
        let pl = g.plane_len();
        let [vx, vy, vz] = &self.st.v;
        let v: [&[f32]; 3] = [vx, vy, vz];
        let fields = plane_sets(&mut self.st.s, pl, HALO, ny);
        // the damping's state has no halo
        let prev: Vec<Option<[&mut [f32]; 6]>> = match &mut self.st.prev {
            Some(p) => plane_sets(p, nx * nz, 0, ny)
                .into_iter()
                .map(Some)
                .collect(),
            None => (0..ny).map(|_| None).collect(),
        };
        let mut mem: Vec<Vec<[&mut [f32]; 6]>> = (0..ny).map(|_| vec![]).collect();
        for m in self.st.mem.iter_mut() {
            for (j, p) in plane_sets(m, nx * nz, 0, ny).into_iter().enumerate() {
                mem[j].push(p);
            }
        }
        let regs = plane_regs(&self.pml_info, &mut self.pml_psi, stored, nx, nz, false);
        let mut items: Vec<StressItem> = fields
            .into_iter()
            .zip(prev)
            .zip(mem)
            .zip(regs)
            .enumerate()
            .map(|(q, x)| (stored.0 + q, x))
            .filter(|(j, _)| keep(*j))
            .map(|(j, (((s, prev), mem), regs))| StressItem {
                j,
                s,
                prev,
                mem,
                regs,
            })
            .collect();
        let x = kernel::StressInputs {
            g: &self.kg,
            c: &self.c,
            v,
            dm: &self.damp,
        };
        let pieces = if flight.is_some() { OVERLAP_PIECES } else { 1 };
        let size = items.len().div_ceil(pieces).max(1);
        for (n, piece) in items.chunks_mut(size).enumerate() {
            if n > 0
                && let Some(f) = flight.as_deref_mut()
            {
                f.progress();
            }
            let per = piece.len().div_ceil(self.chunks).max(1);
            // one scratch per work item: a missing one would skip planes
            assert!(
                piece.len().div_ceil(per) <= self.scratch.len(),
                "a work item without scratch"
            );
            let work: Vec<(&mut [StressItem], &mut kernel::Scratch)> =
                piece.chunks_mut(per).zip(self.scratch.iter_mut()).collect();
            self.exec
                .for_each(work, |(ch, tmp)| kernel::stress_chunk(&x, ch, tmp));
        }
    }

    pub(super) fn stage_loads(&mut self, src: &[PointSource]) {
        self.stage_loads_scaled(src, 1.0);
    }

    /// Stage 2 with every source's weight times `f` (the local stepping's
    /// loads interpolated in time).
    pub(super) fn stage_loads_scaled(&mut self, src: &[PointSource], f: f64) {
        let h2 = self.geo.h * self.geo.h;
        let pl = self.geo.plane_len();
        let vz = &mut self.st.v[2];
        // a split grid's slab takes the sources on its own planes
        let first = self.geo.stored().0;
        let theirs = |s: &PointSource| {
            self.slab
                .as_ref()
                .is_some_and(|sl| !sl.owns(s.index / pl + first - HALO))
        };
        for s in src.iter().filter(|s| !theirs(s)) {
            // + pushes down = + depth axis (the grid's vz is positive down)
            vz[s.index] += (self.c.cvz[s.i] as f64 * (s.weight * f) / h2) as f32;
        }
    }

    pub(super) fn check_blowup(&self) -> Result<(), BlowUp> {
        // a slab of a split grid checks its own planes, which alone it
        // updates (the others hold stale copies)
        let own = self.own_planes();
        let span = self.geo.plane_start(own.start)..self.geo.plane_start(own.end);
        let whole = self.slab.is_none();
        let mine: f64 = self
            .st
            .v
            .iter()
            .map(|f| {
                let f = if whole { &f[..] } else { &f[span.clone()] };
                f.iter().map(|&x| (x as f64) * (x as f64)).sum::<f64>()
            })
            .sum();
        // the whole grid's norm: every rank decides alike
        let sum = self.slab.as_ref().map_or(mine, |s| s.sum(mine));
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
                && (j + g.stored().0)
                    .checked_sub(HALO)
                    .is_some_and(|j| own.contains(&j))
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
        let j = (bid / (px * pz) + g.stored().0) as f64 - HALO as f64;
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
}

/// The states and geometries of blocks b (upper) and b + 1 (lower), block 0
/// being the top block (`st`, `geo`) and block b >= 1 `lower[b - 1]`.
pub(super) fn pair<'a>(
    st: &'a mut State,
    geo: &'a Geometry,
    slab: &'a Option<Slab>,
    lower: &'a mut [Simulation],
    b: usize,
) -> (Side<'a>, Side<'a>) {
    if b == 0 {
        let l = &mut lower[0];
        ((st, geo, slab), (&mut l.st, &l.geo, &l.slab))
    } else {
        let (a, c) = lower.split_at_mut(b);
        let (u, l) = (&mut a[b - 1], &mut c[0]);
        ((&mut u.st, &u.geo, &u.slab), (&mut l.st, &l.geo, &l.slab))
    }
}

/// One block of a [`pair`]: its state, geometry and slab.
pub(super) type Side<'a> = (&'a mut State, &'a Geometry, &'a Option<Slab>);
