//! Local time stepping of the pavement: the stiff strip under the road
//! advances with its own, smaller time step inside each step of the rest
//! of the ground.
//!
//! Why: the asphalt (vp about 2500 m/s) holds well under 1 % of the cells
//! but sets the stable step of all of them; the subgrade beside and below
//! it allows several times that step.
//!
//! # Method
//!
//! Multirate stepping with time interpolation at the region's edge, the
//! scheme of Tessmer (Geophysics 65, 2000, 1290-1293) for staggered
//! velocity-stress grids, also used by Kang & Baag (BSSA 94, 2004,
//! 1962-1975) between grid blocks. The region F (the cells whose material
//! the pavement reaches, with a two-cell margin in the subgrade, every y)
//! is a grid block of its own with the top block's spacing and p (odd)
//! steps of dt / p per step dt of the rest C. F carries all of its physics
//! at its own step: the free surface, the symmetry plane, the absorbing
//! layers along the road (its own CPML memory variables) and constant Q.
//! Its halo (the two cells its 4th-order stencil reaches beyond it) is
//! C's field at F's times; C's nodes inside F take F's values. One step
//! of C, from v(n - 1/2), s(n):
//!
//! 1. C's velocities to n + 1/2 (every block, loads, boundaries, ghosts);
//! 2. F's substeps m = 0 .. p - 1, each: F's halo stresses at n + m/p,
//!    F's velocities to n + (m + 1/2)/p with the loads interpolated
//!    linearly in time, F's halo velocities at that time, F's stresses to
//!    n + (m + 1)/p. After the velocity update of m = (p - 1)/2, when F is
//!    at n + 1/2: F's velocities into C, then C's stresses to n + 1 (every
//!    block);
//! 3. F's stresses into C.
//!
//! The halo takes C's values at F's times linearly: the velocities through
//! v(n - 1/2) and v(n + 1/2), the stresses through s(n - 1) and s(n) for
//! m <= (p - 1)/2 (before C's s(n + 1) exists) and through s(n) and
//! s(n + 1) after. Each is second order in time, as the scheme.
//!
//! # What it guarantees, and what is measured
//!
//! Each region keeps its own stable step and its own unmodified update, so
//! the absorbing layers and memory variables need no special form (the
//! energy-conserving local stepping of Diaz & Grote, tried first, has no
//! place for the CPML's memory terms in the substeps: it was unstable
//! where the pavement runs into the layers). The coupling is consistent
//! and second order but conserves no discrete energy, so stability over
//! long runs is a measured property (`tests::lts`), as is the agreement
//! with the same grid at the region's step for every cell.

use crate::load::PointSource;
use crate::model::{Geometry, GroundProfile, HALO, LtsReport, Plan};
use crate::spec::SpecError;

use super::Simulation;
use super::step::BlowUp;

/// Cells added around the cells whose material the pavement reaches: the
/// stencil couples a cell to its neighbours, so the region keeps its
/// boundary in the subgrade.
const MARGIN: usize = 2;

/// What the pavement region gets from [`plan`].
#[derive(Debug, Clone)]
pub(crate) enum RegionPlan {
    /// The region steps with the rest of the top block: there is no
    /// pavement, or the top block's step suits it.
    Shared,
    /// The region at its own step.
    Own(LtsReport),
    /// The region would need its own step but the top block cannot carry
    /// it: the error an explicit `time_stepping = "local"` reports.
    NotCarried(SpecError),
}

#[cfg(test)]
thread_local! {
    /// Tests: the pavement region's substeps per step of the rest, forced
    /// on a model built on this thread (0: chosen by [`plan`]), so that the
    /// region's time-step interface can be run where one step would do
    /// (also on a laterally periodic column, where the spec allows no local
    /// steps).
    pub(crate) static FORCED_REGION_SUBSTEPS: std::cell::Cell<usize> =
        const { std::cell::Cell::new(0) };
}

/// Tests: the substeps forced by [`FORCED_REGION_SUBSTEPS`] (0: none).
#[cfg(test)]
pub(crate) fn forced_substeps() -> usize {
    let f = FORCED_REGION_SUBSTEPS.get();
    // the region's half steps meet the rest's only at odd counts
    assert!(
        f == 0 || f % 2 == 1,
        "forced region substeps {f}: must be odd"
    );
    f
}

/// The region's substeps are never forced outside the tests.
#[cfg(not(test))]
pub(crate) fn forced_substeps() -> usize {
    0
}

/// The local time stepping of the top block `geo` when its step `whole.dt_s`
/// (set by the subgrade) is longer than the pavement allows (`fine`, the
/// same block's plan with the pavement): the region, its substeps and its
/// cost, or why the top block cannot carry it.
pub(crate) fn plan(
    geo: &Geometry,
    ground: &GroundProfile,
    whole: &Plan,
    fine: &Plan,
) -> RegionPlan {
    let p = (whole.dt_s / fine.dt_max_s - 1e-9).ceil().max(1.0) as usize;
    // odd, so that the region's velocity half steps meet the rest's
    let p = match forced_substeps() {
        0 => p | 1,
        f => f,
    };
    if p <= 1 || ground.pavement.is_empty() {
        return RegionPlan::Shared;
    }
    let (h, w, d) = (geo.h, ground.pavement_half_width, ground.pavement_depth);
    // a cell's nodes at x_i and x_i + h/2 average the ground over
    // [x_i - h/2, x_i + h]; in depth over [d_k - h/2, d_k + h]
    let touched: Vec<usize> = (0..geo.nx)
        .filter(|&i| {
            let x = geo.x_of(i as f64);
            x - 0.5 * h < w && x + h > -w
        })
        .collect();
    let rows = (0..geo.nz)
        .take_while(|&k| k as f64 * h - 0.5 * h < d)
        .count();
    let (Some(&first), Some(&last)) = (touched.first(), touched.last()) else {
        return RegionPlan::Shared;
    };
    // the first column even, so that a coarse-grained constant-Q pattern
    // (by index parity) is the same in the region as in the top block
    let cols = (
        first.saturating_sub(MARGIN) & !1,
        (last + 1 + MARGIN).min(geo.nx),
    );
    let rows = rows + MARGIN;
    // a region over every column of a laterally periodic block is periodic
    // itself: its x halo is its own images
    let all_around = geo.periodic_x && cols == (0, geo.nx);
    // the region's halo (its stencil's reach) lies in the subgrade, inside
    // the top block and its absorbing layers
    if !all_around
        && (cols.1 + HALO > geo.nx - geo.pml_xhi || (cols.0 > 0 && cols.0 < HALO + geo.pml_xlo))
    {
        let need = geo.x_of((cols.1 + HALO) as f64);
        return RegionPlan::NotCarried(SpecError::new(
            "soil.x_extent_m",
            geo.x_of((geo.nx - 1 - geo.pml_xhi) as f64),
            format!(
                "the pavement's own region (to x = {:.2} m) and its two-cell halo must lie inside the absorbing layers: \
                 at least {need:.2} m",
                geo.x_of(cols.1 as f64)
            ),
        ));
    }
    if rows + HALO > geo.nz - geo.pml_z {
        let need = (rows + HALO + geo.pml_z) as f64 * h;
        return RegionPlan::NotCarried(SpecError::new(
            "soil.grid.time_stepping",
            "\"local\"",
            format!(
                "the pavement's own region ({rows} rows of {h} m) and its two-row halo need the top grid block to reach \
                 {need} m: a first block (soil.grid.block[0].top_m) at least that deep, or a deeper soil.depth_m"
            ),
        ));
    }
    let sub = sub_geometry(geo, cols, rows);
    // the top block's bytes per cell (fields, damping memory, absorbing
    // layers) for the region's own block, and three time levels of the top
    // block's stresses and two of its velocities over its padded box
    let per_cell = whole.blocks[0].memory_bytes as f64 / geo.stored_cells() as f64;
    let memory_bytes =
        (per_cell * sub.stored_cells() as f64) as usize + 4 * sub.len() * (3 * 6 + 2 * 3);
    RegionPlan::Own(LtsReport {
        substeps: p,
        dt_s: whole.dt_s / p as f64,
        dt_max_s: fine.dt_max_s,
        dt_limiting_layer: fine.dt_limiting_layer.clone(),
        x_range_m: (geo.x_of(cols.0 as f64), geo.x_of(cols.1 as f64)),
        depth_m: (rows - 1) as f64 * h,
        cells: sub.cells(),
        columns: cols,
        rows,
        memory_bytes,
    })
}

/// The sub-box's geometry: columns `cols` and rows [0, `rows`) of the top
/// block `geo`, every y, no absorbing layers or boundaries of its own (its
/// halo holds the top block's values); periodic in x when it holds every
/// column of a periodic block.
fn sub_geometry(geo: &Geometry, cols: (usize, usize), rows: usize) -> Geometry {
    let mut g = geo.clone();
    g.nx = cols.1 - cols.0;
    g.nz = rows;
    g.x0 = geo.x_of(cols.0 as f64);
    g.x_sym = geo.x_sym && cols.0 == 0;
    g.periodic_x = geo.periodic_x && cols == (0, geo.nx);
    // the absorbing layers along y run through the pavement: the region
    // keeps them, at its own step; it reaches no other layer
    (g.pml_xlo, g.pml_xhi, g.pml_z) = (0, 0, 0);
    g.rigid_bottom = false;
    g.dashpot_bottom = false;
    g.rigid_lateral = false;
    g.dashpot_lateral = false;
    g
}

/// The region's plan: the top block's at the region's step.
fn sub_plan(whole: &Plan, r: &LtsReport) -> Plan {
    let mut p = whole.clone();
    p.dt_s = r.dt_s;
    p.lts = None;
    p
}

/// The pavement region's own block and the top block's recent fields over
/// its padded box (see the module docs). Snapshots are in the region's
/// padded layout.
pub(crate) struct LocalStep {
    /// The region as a grid block of its own at dt / p.
    sub: Box<Simulation>,
    /// The top block's column of the region's column 0.
    off: usize,
    /// The region's steps per step of the rest (odd).
    p: usize,
    /// The top block's stresses (Pa) at n - 1, n and n + 1.
    s_prev: [Vec<f32>; 6],
    s_now: [Vec<f32>; 6],
    s_next: [Vec<f32>; 6],
    /// The top block's velocities (m/s, grid axes) at n - 1/2 and n + 1/2.
    v_prev: [Vec<f32>; 3],
    v_now: [Vec<f32>; 3],
    /// This step's point sources on the region's nodes, at its start and
    /// end.
    src: (Vec<PointSource>, Vec<PointSource>),
}

impl LocalStep {
    /// The region of the top block `geo` planned in `whole.lts`, its block
    /// built by `block` from its geometry and plan.
    pub(crate) fn new(
        geo: &Geometry,
        whole: &Plan,
        store: Option<(usize, usize)>,
        block: impl FnOnce(Geometry, Plan) -> Simulation,
    ) -> Option<Self> {
        let r = whole.lts.as_ref()?;
        let mut g = sub_geometry(geo, r.columns, r.rows);
        g.store = store;
        let len = g.len();
        let sub = block(g, sub_plan(whole, r));
        let zeros6 = || std::array::from_fn(|_| vec![0.0f32; len]);
        let zeros3 = || std::array::from_fn(|_| vec![0.0f32; len]);
        Some(LocalStep {
            sub: Box::new(sub),
            off: r.columns.0,
            p: r.substeps,
            s_prev: zeros6(),
            s_now: zeros6(),
            s_next: zeros6(),
            v_prev: zeros3(),
            v_now: zeros3(),
            src: (vec![], vec![]),
        })
    }

    /// Bytes of the region's arrays: its block's and the top block's
    /// snapshots it steps between ([`Simulation::field_bytes`]).
    pub(crate) fn field_bytes(&self) -> usize {
        let snapshots: usize = (self.s_prev.iter())
            .chain(&self.s_now)
            .chain(&self.s_next)
            .chain(&self.v_prev)
            .chain(&self.v_now)
            .map(Vec::len)
            .sum();
        4 * snapshots + self.sub.field_bytes()
    }

    /// The region's own block.
    #[cfg(test)]
    pub(crate) fn sub(&self) -> &Simulation {
        &self.sub
    }

    /// The region's own block.
    pub(crate) fn sub_mut(&mut self) -> &mut Simulation {
        &mut self.sub
    }

    /// Back to rest.
    pub(crate) fn reset(&mut self) {
        self.sub.reset();
        for f in self
            .s_prev
            .iter_mut()
            .chain(self.s_now.iter_mut())
            .chain(self.s_next.iter_mut())
            .chain(self.v_prev.iter_mut())
            .chain(self.v_now.iter_mut())
        {
            f.fill(0.0);
        }
    }

    /// One step of `top` (every block, at one step) with the region's
    /// substeps; `now` and `next` are the point sources (top block) at the
    /// step's start and end, interpolated linearly in time for the
    /// substeps.
    pub(crate) fn step(
        &mut self,
        top: &mut Simulation,
        now: &[PointSource],
        next: &[PointSource],
    ) -> Result<(), BlowUp> {
        self.begin(top, now, next);
        top.half_step_velocity(now);
        self.velocity_done(top);
        self.substeps_to_mid(top);
        // the block interface read the top block's rows before they held
        // the region's values
        top.fill_interfaces_velocity(0);
        top.half_step_stress();
        self.finish(top);
        top.fill_interfaces_stress(0);
        self.end(top)
    }

    /// Stage: the start of a step of the top block (stresses at n); `now`
    /// and `next` are its point sources at the step's start and end.
    pub(crate) fn begin(&mut self, top: &Simulation, now: &[PointSource], next: &[PointSource]) {
        self.src = (self.local(&top.geo, now), self.local(&top.geo, next));
        gather(
            &top.geo,
            &top.st.s,
            (&self.sub.geo, self.own()),
            &mut self.s_now,
            self.off,
        );
    }

    /// Stage: the top block's velocities are at n + 1/2.
    pub(crate) fn velocity_done(&mut self, top: &Simulation) {
        gather(
            &top.geo,
            &top.st.v,
            (&self.sub.geo, self.own()),
            &mut self.v_now,
            self.off,
        );
    }

    /// The region's substeps up to the velocity update of the middle one,
    /// then its velocities at n + 1/2 into the top block.
    pub(crate) fn substeps_to_mid(&mut self, top: &mut Simulation) {
        let mid = (self.p - 1) / 2;
        for m in 0..=mid {
            self.velocity_substep(m);
            if m < mid {
                self.stress_substep(m);
            }
        }
        scatter(
            (&self.sub.geo, self.own()),
            &self.sub.st.v,
            &top.geo,
            &mut top.st.v,
            self.off,
        );
    }

    /// Stage: the top block's stresses are at n + 1; the region's remaining
    /// substeps, then its stresses and memory into the top block.
    pub(crate) fn finish(&mut self, top: &mut Simulation) {
        gather(
            &top.geo,
            &top.st.s,
            (&self.sub.geo, self.own()),
            &mut self.s_next,
            self.off,
        );
        let mid = (self.p - 1) / 2;
        self.stress_substep(mid);
        for m in mid + 1..self.p {
            self.velocity_substep(m);
            self.stress_substep(m);
        }
        scatter(
            (&self.sub.geo, self.own()),
            &self.sub.st.s,
            &top.geo,
            &mut top.st.s,
            self.off,
        );
        for (d, m) in top.st.mem.iter_mut().zip(&self.sub.st.mem) {
            scatter_own((&self.sub.geo, self.own()), m, &top.geo, d, self.off);
        }
    }

    /// Stage: the end of the top block's step: the history moves on, and
    /// the region's blow-up check.
    pub(crate) fn end(&mut self, top: &Simulation) -> Result<(), BlowUp> {
        // the snapshots at n and n + 1/2 are the next step's previous ones
        std::mem::swap(&mut self.s_prev, &mut self.s_now);
        std::mem::swap(&mut self.v_prev, &mut self.v_now);
        self.sub.step += self.p as u64;
        if (top.step + 1).is_multiple_of(top.blow_every as u64) {
            self.sub.check_blowup().map_err(|b| BlowUp {
                step: top.step + 1,
                time_s: (top.step + 1) as f64 * top.dt,
                ..b
            })?;
        }
        Ok(())
    }

    /// Substep m's velocity half: the halo stresses at n + m/p, the
    /// velocities to n + (m + 1/2)/p with the loads at that time.
    fn velocity_substep(&mut self, m: usize) {
        let (p, mid) = (self.p, (self.p - 1) / 2);
        let th = m as f32 / p as f32;
        let (sg, own) = (self.sub.geo.clone(), self.own());
        let s = &mut self.sub.st.s;
        if m <= mid {
            fill_halo((&sg, own), s, &self.s_now, &self.s_prev, 1.0 + th, -th);
        } else {
            fill_halo((&sg, own), s, &self.s_now, &self.s_next, 1.0 - th, th);
        }
        self.sub.stage_velocity();
        self.sub.stage_loads_scaled(&self.src.0, 1.0 - th as f64);
        self.sub.stage_loads_scaled(&self.src.1, th as f64);
        self.sub.stage_velocity_boundary();
        self.sub.stage_velocity_ghosts();
    }

    /// Substep m's stress half: the halo velocities at n + (m + 1/2)/p, the
    /// stresses to n + (m + 1)/p.
    fn stress_substep(&mut self, m: usize) {
        // v(n - 1/2) + tv (v(n + 1/2) - v(n - 1/2)) at n + (m + 1/2)/p
        let tv = (m as f32 + 0.5) / self.p as f32 + 0.5;
        let (sg, own) = (self.sub.geo.clone(), self.own());
        fill_halo(
            (&sg, own),
            &mut self.sub.st.v,
            &self.v_prev,
            &self.v_now,
            1.0 - tv,
            tv,
        );
        self.sub.stage_stress();
        self.sub.stage_stress_ghosts();
    }

    /// The region's own y planes on a slab of a split grid (None: all).
    fn own(&self) -> Own {
        self.sub.slab.as_ref().map(|s| s.own.0..s.own.1)
    }

    /// The point sources that fall on the region's nodes, in its indices.
    fn local(&self, geo: &Geometry, src: &[PointSource]) -> Vec<PointSource> {
        let sg = &self.sub.geo;
        let h = HALO as isize;
        src.iter()
            .filter(|q| (self.off..self.off + sg.nx).contains(&q.i))
            .filter_map(|q| {
                let j = (q.index / geo.plane_len() + geo.stored().0) as isize - h;
                // on a slab: the region's planes (its halo is shallower
                // than the top block's)
                (j >= 0 && sg.stores(j as usize)).then(|| PointSource {
                    index: sg.idx((q.i - self.off) as isize, j, 0),
                    i: q.i - self.off,
                    weight: q.weight,
                })
            })
            .collect()
    }
}

/// The y planes a copy between the region and the top block covers: a
/// slab's own, or (None) the whole grid's.
type Own = Option<std::ops::Range<usize>>;

/// The top block's fields `src` (geometry `geo`) over the whole padded box
/// of the region (geometry `sg`, column 0 at the top block's `off`), into
/// `dst` in the region's layout.
fn gather<const N: usize>(
    geo: &Geometry,
    src: &[Vec<f32>; N],
    (sg, own): (&Geometry, Own),
    dst: &mut [Vec<f32>; N],
    off: usize,
) {
    let h = HALO as isize;
    let px = sg.nx + 2 * HALO;
    let js = match own {
        Some(r) => r.start as isize..r.end as isize,
        None => -h..sg.ny as isize + h,
    };
    for (d, s) in dst.iter_mut().zip(src) {
        for j in js.clone() {
            for k in -h..sg.nz as isize + h {
                let a = sg.idx(-h, j, k);
                let b = geo.idx(off as isize - h, j, k);
                d[a..a + px].copy_from_slice(&s[b..b + px]);
            }
        }
    }
}

/// The region's own nodes (with its free-surface and symmetry ghosts) into
/// the top block's fields.
fn scatter<const N: usize>(
    (sg, own): (&Geometry, Own),
    src: &[Vec<f32>; N],
    geo: &Geometry,
    dst: &mut [Vec<f32>; N],
    off: usize,
) {
    let h = HALO as isize;
    // the symmetry plane's images, and with periodic x both sides' images,
    // are the region's own ghost columns
    let lo = if sg.x_sym || sg.periodic_x { -h } else { 0 };
    let hi = sg.nx as isize + if sg.periodic_x { h } else { 0 };
    let n = (hi - lo) as usize;
    // with periodic y the region's own ghost planes are its images too
    let js = match own {
        Some(r) => r.start as isize..r.end as isize,
        None if sg.periodic_y => -h..sg.ny as isize + h,
        None => 0..sg.ny as isize,
    };
    for (d, s) in dst.iter_mut().zip(src) {
        for j in js.clone() {
            for k in -h..sg.nz as isize {
                let a = sg.idx(lo, j, k);
                let b = geo.idx(off as isize + lo, j, k);
                d[b..b + n].copy_from_slice(&s[a..a + n]);
            }
        }
    }
}

/// The region's own nodes of a state without halo (the damping's, see
/// [`crate::kernel::StressItem`]) into the top block's.
fn scatter_own<const N: usize>(
    (sg, own): (&Geometry, Own),
    src: &[Vec<f32>; N],
    geo: &Geometry,
    dst: &mut [Vec<f32>; N],
    off: usize,
) {
    let n = sg.nx;
    for (d, s) in dst.iter_mut().zip(src) {
        for j in own.clone().unwrap_or(0..sg.ny) {
            for k in 0..sg.nz {
                let (a, b) = (sg.own_idx(0, j, k), geo.own_idx(off, j, k));
                d[b..b + n].copy_from_slice(&s[a..a + n]);
            }
        }
    }
}

/// The region's halo (its padded nodes outside its columns or below its
/// rows, in the y planes 0..ny; the region's own ghost stages fill the
/// others) set to wa a + wb b of two snapshots.
fn fill_halo<const N: usize>(
    (sg, own): (&Geometry, Own),
    dst: &mut [Vec<f32>; N],
    a: &[Vec<f32>; N],
    b: &[Vec<f32>; N],
    wa: f32,
    wb: f32,
) {
    let h = HALO as isize;
    let (nx, nz) = (sg.nx as isize, sg.nz as isize);
    let px = sg.nx + 2 * HALO;
    for c in 0..N {
        let (d, a, b) = (&mut dst[c], &a[c], &b[c]);
        let mut set = |lo: usize, n: usize| {
            for q in lo..lo + n {
                d[q] = wa * a[q] + wb * b[q];
            }
        };
        for j in own.clone().unwrap_or(0..sg.ny) {
            let j = j as isize;
            for k in -h..nz + h {
                let row = sg.idx(-h, j, k);
                if k >= nz {
                    set(row, px);
                } else {
                    // the columns beyond the region; on the symmetry plane
                    // and around a periodic region the region's own ghost
                    // stages keep its images
                    if !sg.x_sym && !sg.periodic_x {
                        set(row, HALO);
                    }
                    if !sg.periodic_x {
                        set(sg.idx(nx, j, k), HALO);
                    }
                }
            }
        }
    }
}
