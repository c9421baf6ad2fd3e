//! The FD ground model: the top grid block, which owns the deeper blocks
//! and the interfaces between them, its receivers and its clock.

use std::sync::{Arc, Mutex};

use super::block::{Coefs, State};
use super::cpml::{PmlInfo, PmlPsi};
use super::decomp::Decomposition;
use super::exec::Exec;
use super::halo::{Halo, Slab, SlabError, Tally};
use super::interface::Interface;
use super::layout;
use super::local::LocalStep;
use super::multirate::LowerRate;
use super::record::{Receiver, interp_taps, stored_taps};
#[cfg(test)]
use super::step::pair;
use crate::kernel::{self, Tuning};
use crate::model::{Geometry, GroundProfile, HALO, Plan, assign_stores, stack_plan};
use crate::output::Trace;
use crate::spec::{ReceiverSpec, SoilSpec, validate_receivers};
use crate::{BuildError, Parallelism};

/// The ground model and its state: the top grid block, which owns the
/// deeper blocks (`lower`, top down) and the interfaces between them
/// (`ifaces[b]` couples block b and b + 1, block 0 being this one).
pub struct Simulation {
    pub(crate) geo: Geometry,
    pub(super) plan: Plan,
    pub(super) c: Coefs,
    pub(crate) st: State,
    pub(super) lower: Vec<Simulation>,
    pub(super) ifaces: Vec<Interface>,
    /// Local time stepping of the pavement region (top block only).
    pub(super) lts: Option<Box<LocalStep>>,
    /// Local time stepping of the deeper blocks (top block only).
    pub(super) rate: Option<Box<LowerRate>>,
    pub(super) pml_info: Vec<PmlInfo>,
    pub(super) pml_psi: Vec<PmlPsi>,
    pub(super) exec: Exec,
    /// Work items (runs of consecutive y planes) per big stage.
    pub(super) chunks: usize,
    pub(crate) kg: kernel::Grid,
    /// The stress stage's row scratch, one per work item.
    pub(super) scratch: Vec<kernel::Scratch>,
    pub(super) receivers: Vec<Receiver>,
    pub(super) traces: Vec<Trace>,
    pub(super) uz: Vec<f64>,
    pub(super) peak_v: Vec<f64>,
    pub(super) peak_vz: Vec<f64>,
    pub(super) step: u64,
    pub(super) dt: f64,
    pub(super) a1: f32,
    pub(crate) damp: kernel::Damp,
    pub(super) fp: (f64, f64),
    pub(super) blow_every: usize,
    pub(super) blow_v: f64,
    pub(super) out_every: usize,
    /// This block's slab when the grid is split along y between ranks
    /// ([`super::halo`]): only its own planes are updated.
    pub(super) slab: Option<Slab>,
}

impl Simulation {
    /// Build the model: validate, plan, sample materials, allocate.
    pub fn build(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        Self::build_stored(spec, receivers, window_s, par, &[])
    }

    /// The model as [`Self::build`] whose arrays hold only the y planes
    /// `stores` gives for each part (the top block, the pavement region
    /// under local time stepping, the deeper blocks; None: all planes): a
    /// slab's own and its halo ([`super::decomp::Decomposition::stored`]),
    /// before it joins the split ([`Self::join_slabs`]).
    pub fn build_stored(
        spec: &SoilSpec,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
        stores: &[Option<(usize, usize)>],
    ) -> Result<Self, BuildError> {
        spec.validate()?;
        validate_receivers(spec, receivers)?;
        let ground = GroundProfile::from_spec(spec)?;
        let blocks = layout::block_specs(spec, &ground)?;
        let geos = layout::geometries(spec, &blocks);
        Self::stored_geometries(spec, geos, &ground, receivers, window_s, par, stores)
    }

    /// A one-block model on the given geometry (benchmarks, tests).
    pub(crate) fn from_geometry(
        spec: &SoilSpec,
        geo: Geometry,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        let ground = GroundProfile::from_spec(spec)?;
        Self::from_geometries(spec, vec![geo], &ground, receivers, window_s, par)
    }

    /// The model on grid blocks stacked in depth (top first), sharing one
    /// time step and one thread pool.
    pub(super) fn from_geometries(
        spec: &SoilSpec,
        geos: Vec<Geometry>,
        ground: &GroundProfile,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
    ) -> Result<Self, BuildError> {
        Self::stored_geometries(spec, geos, ground, receivers, window_s, par, &[])
    }

    /// [`Self::from_geometries`] holding the y planes `stores` gives per
    /// part ([`Self::build_stored`]).
    fn stored_geometries(
        spec: &SoilSpec,
        mut geos: Vec<Geometry>,
        ground: &GroundProfile,
        receivers: &[ReceiverSpec],
        window_s: f64,
        par: Parallelism,
        stores: &[Option<(usize, usize)>],
    ) -> Result<Self, BuildError> {
        let (whole, plans) = stack_plan(spec, &geos, ground, window_s)?;
        assign_stores(&mut geos, stores, whole.lts.is_some());
        let store = |part: usize| stores.get(part).copied().flatten();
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
        top.lts = LocalStep::new(&top.geo, &whole, store(1), |g, p| {
            Self::block(spec, g, p, pml_vp, ground, exec.clone(), chunks)
        })
        .map(Box::new);
        top.rate = blocks
            .first()
            .and_then(|b| LowerRate::new(whole.lower_substeps, &b.geo))
            .map(Box::new);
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
            // a slab records the receivers whose taps it holds
            let taps = [(0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.5, 0.0, 0.5)]
                .map(|o| stored_taps(g, rs.x_m, rs.y_m, rs.depth_m, o));
            let taps = if taps.iter().all(Option::is_some) {
                taps.map(Option::unwrap_or_default)
            } else {
                Default::default()
            };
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

    /// Make this model rank `rank`'s slab of `d`, the split of its grid
    /// along y ([`super::decomp::decompose`] of its plan), linked to the
    /// neighbouring ranks by `link`: from then on it updates only its own
    /// y planes in every block and the pavement region, and takes the
    /// planes next to its faces from its neighbours ([`super::halo`]).
    /// Its arrays may hold every plane ([`Self::build`]) or, as each rank
    /// of a split holds them, only its own and its halo
    /// ([`Self::build_stored`] with `d.stored(rank)`); fewer is refused.
    pub fn join_slabs(
        &mut self,
        d: &Decomposition,
        rank: usize,
        link: Arc<dyn Halo>,
    ) -> Result<(), SlabError> {
        let parts = 1 + usize::from(self.lts.is_some()) + self.lower.len();
        if d.parts.len() != parts {
            return Err(SlabError::Parts {
                want: d.parts.len(),
                got: parts,
            });
        }
        let tally = Arc::new(Mutex::new(Tally::default()));
        let slab = |p, g: &Geometry| Slab::new(d, rank, p, (g, link.clone()), tally.clone());
        self.slab = Some(slab(0, &self.geo)?);
        let mut p = 1;
        if let Some(l) = self.lts.as_deref_mut() {
            let sub = l.sub_mut();
            sub.slab = Some(slab(1, &sub.geo)?);
            p = 2;
        }
        for b in &mut self.lower {
            b.slab = Some(slab(p, &b.geo)?);
            p += 1;
        }
        Ok(())
    }

    /// Bytes of the 3D arrays the model holds: the wave fields, the
    /// damping's state and the CPML memory variables of every block, the
    /// pavement region's, and the deeper blocks' kept ghost rows (a slab's
    /// only over the y planes it holds;
    /// the material and surface arrays, a plane or less each, are not
    /// counted).
    pub fn field_bytes(&self) -> usize {
        let st = &self.st;
        let mut n: usize = st.v.iter().chain(&st.s).map(Vec::len).sum();
        n += st.prev.iter().flatten().map(Vec::len).sum::<usize>();
        n += st.mem.iter().flatten().map(Vec::len).sum::<usize>();
        n += (self.pml_psi.iter())
            .flat_map(|p| p.v.iter().chain(&p.s))
            .map(Vec::len)
            .sum::<usize>();
        4 * n
            + self.lts.as_ref().map_or(0, |l| l.field_bytes())
            + self.rate.as_ref().map_or(0, |r| r.field_bytes())
            + self
                .lower
                .iter()
                .map(Simulation::field_bytes)
                .sum::<usize>()
    }

    /// What this slab has exchanged with its neighbours (None for a
    /// whole grid).
    pub fn halo_tally(&self) -> Option<Tally> {
        self.slab.as_ref().map(Slab::tally)
    }

    /// The rank whose slab of `d` records receiver `r` (in the order the
    /// model was built with): the one owning the y plane of its first taps.
    pub fn receiver_rank(&self, d: &Decomposition, r: usize) -> usize {
        let rc = &self.receivers[r];
        let mut g = if rc.block == 0 {
            self.geo.clone()
        } else {
            self.lower[rc.block - 1].geo.clone()
        };
        // the taps on the whole grid's arrays (a slab holds only its
        // receivers')
        g.store = None;
        let t = &self.traces[r];
        let taps = [(0.0, 0.0, 0.0), (0.5, 0.5, 0.0), (0.5, 0.0, 0.5)]
            .map(|o| interp_taps(&g, t.x_m, t.y_m, t.depth_m, o));
        let part = if rc.block == 0 {
            0
        } else {
            rc.block + usize::from(self.lts.is_some())
        };
        let j = taps
            .iter()
            .flatten()
            .map(|&(id, _)| id / g.plane_len())
            .min()
            .map_or(0, |p| p.saturating_sub(HALO));
        d.slabs
            .iter()
            .position(|s| (s.nodes[part].0..s.nodes[part].1).contains(&j))
            .unwrap_or(d.slabs.len() - 1)
    }

    pub(super) fn wrap(&self, n: i64, len: usize, periodic: bool) -> Option<usize> {
        if periodic {
            Some(n.rem_euclid(len as i64) as usize)
        } else if n >= 0 && (n as usize) < len {
            Some(n as usize)
        } else {
            None
        }
    }

    /// Whether the AVX2 + FMA kernels run.
    pub fn simd(&self) -> bool {
        self.kg.simd
    }

    /// Sets the kernels' tuning in every block and the pavement region
    /// (default [`Tuning::default`]); `simd` takes effect only where the CPU
    /// has AVX2 and FMA.
    pub fn set_tuning(&mut self, t: Tuning) {
        self.kg.simd = t.simd && kernel::simd_available();
        self.kg.kb = t.k_block_rows.get();
        for b in &mut self.lower {
            b.set_tuning(t);
        }
        if let Some(l) = self.lts.as_deref_mut() {
            l.sub_mut().set_tuning(t);
        }
    }

    /// The kernels' tuning.
    pub fn tuning(&self) -> Tuning {
        Tuning {
            k_block_rows: std::num::NonZeroUsize::new(self.kg.kb).expect("set from a NonZeroUsize"),
            simd: self.kg.simd,
        }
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

    /// Back to rest without rebuilding: fields, memory variables, traces,
    /// surface arrays, time = 0.
    pub fn reset(&mut self) {
        if let Some(l) = &mut self.lts {
            l.reset();
        }
        if let Some(r) = &mut self.rate {
            r.reset();
        }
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
            for j in (0..g.ny).filter(|&j| g.stores(j)) {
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
            let (up, low) = pair(&mut self.st, &self.geo, &self.slab, &mut self.lower, b);
            self.exec
                .install(|par| f.velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par));
        }
        self.sync_rate();
    }

    /// The deeper blocks' kept restrictions from the current state (a state
    /// set by a test is steady history).
    #[cfg(test)]
    fn sync_rate(&mut self) {
        if let Some(mut r) = self.rate.take() {
            r.sync(self);
            self.rate = Some(r);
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
                for j in (0..g.ny).filter(|&j| g.stores(j)) {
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
            let (up, low) = pair(&mut self.st, &self.geo, &self.slab, &mut self.lower, b);
            self.exec.install(|par| {
                f.velocity(&mut up.0.v, up.1, &mut low.0.v, low.1, par);
                f.stress(&mut up.0.s, up.1, &mut low.0.s, low.1, par);
            });
        }
        self.sync_rate();
    }

    /// Grid block `b`, 0 the top one (this).
    #[cfg(test)]
    /// Every grid the kernels run on: the blocks, top first, then the
    /// pavement region's own block (if it has one).
    #[cfg(test)]
    pub(crate) fn kernel_grids(&self) -> Vec<&kernel::Grid> {
        let mut g: Vec<&kernel::Grid> = std::iter::once(&self.kg)
            .chain(self.lower.iter().map(|b| &b.kg))
            .collect();
        if let Some(l) = self.lts.as_deref() {
            g.push(&l.sub().kg);
        }
        g
    }

    #[cfg(test)]
    pub(super) fn nth_block(&self, b: usize) -> &Simulation {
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
}
