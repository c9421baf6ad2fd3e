//! One grid block: its kernel coefficients (material sampled once, already
//! scaled by dt / h), its wave-field state and its damping constants.

use super::Simulation;
use super::cpml::{self, CpmlParams};
use super::exec::{Exec, field};
use crate::kernel;
use crate::model::{Geometry, GroundProfile, Plan};
use crate::spec::SoilSpec;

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

impl Simulation {
    /// One grid block with its own plan, no receivers; `pml_vp_m_s` (m/s)
    /// scales its CPML damping.
    pub(super) fn block(
        spec: &SoilSpec,
        geo: Geometry,
        plan: Plan,
        pml_vp_m_s: f64,
        ground: &GroundProfile,
        exec: Exec,
        chunks: usize,
    ) -> Self {
        let dt = plan.dt_s;
        let h = geo.h;
        let nx = geo.nx;
        let alpha = plan.rayleigh_alpha_per_s;
        let a2 = 1.0 / (1.0 + 0.5 * alpha * dt);
        let a1 = (1.0 - 0.5 * alpha * dt) * a2;
        let c = Coefs::sample(&geo, ground, &plan, a2);
        let st = State::zeros(&geo, &plan);
        // CPML regions
        let cp = CpmlParams {
            h,
            vp: pml_vp_m_s,
            f0: spec.pml_f0_hz.unwrap_or(0.5 * spec.f_max_hz),
            r: spec.pml_reflection,
            multiaxial: spec.pml_multiaxial_ratio,
            dt,
        };
        let (pml_info, pml_psi) = cpml::regions(&cp, &geo);
        let (c1, c2) = if spec.order == 2 {
            (1.0f32, 0.0f32)
        } else {
            (9.0 / 8.0, -1.0 / 24.0)
        };
        let damp = damping(&plan, nx);
        let kg = kernel::Grid {
            nx: geo.nx,
            nz: geo.nz,
            px: geo.padded().0,
            pl: geo.plane_len(),
            c1,
            c2,
            o4: spec.order != 2,
            fs: geo.free_surface,
            simd: kernel::simd_available(),
            kb: kernel::Tuning::default().k_block_rows.get(),
            j0: geo.stored().0,
        };
        let scratch = (0..chunks).map(|_| kernel::scratch(geo.nx)).collect();
        Simulation {
            chunks,
            lower: vec![],
            ifaces: vec![],
            lts: None,
            rate: None,
            kg,
            scratch,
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
            slab: None,
        }
    }
}

impl Coefs {
    /// The block's coefficients sampled from the ground at the staggered
    /// positions of its nodes (effective-medium averages over a cell);
    /// `a2` = 1 / (1 + alpha dt / 2), Rayleigh's mass term.
    fn sample(geo: &Geometry, ground: &GroundProfile, plan: &Plan, a2: f64) -> Coefs {
        let (dt, h) = (plan.dt_s, geo.h);
        let (nx, nz) = (geo.nx, geo.nz);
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
        c
    }
}

impl State {
    /// The state at rest: fields with the stencil's halo, the damping's
    /// state on the grid's own nodes.
    fn zeros(geo: &Geometry, plan: &Plan) -> State {
        let len = geo.len();
        // the damping state is read only at its own node: no halo
        let own = geo.stored_cells();
        State {
            v: std::array::from_fn(|_| field(len)),
            s: std::array::from_fn(|_| field(len)),
            prev: if plan.rayleigh_beta_s > 0.0 {
                Some(std::array::from_fn(|_| field(own)))
            } else {
                None
            },
            // coarse grained: one set, each cell's own mechanism
            mem: (0..if plan.q_coarse_grained {
                1
            } else {
                plan.q_relaxation_hz.len()
            })
                .map(|_| std::array::from_fn(|_| field(own)))
                .collect(),
        }
    }
}

/// The stress stage's damping constants of a block at its step.
fn damping(plan: &Plan, nx: usize) -> kernel::Damp {
    let dt = plan.dt_s;
    kernel::Damp {
        kb: (plan.rayleigh_beta_s / dt) as f32,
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
            .then(|| crate::coarse::row_coefficients(&plan_qfit(plan), dt, nx)),
    }
}

/// The constant-Q fit as the plan states it.
pub(super) fn plan_qfit(plan: &Plan) -> crate::model::QFit {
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
