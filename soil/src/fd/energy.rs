//! The discrete energy of the staggered scheme (tests): strain energy of
//! the stresses (with the constant-Q memory springs) plus the kinetic
//! energy as the product of the two velocity half steps, which the
//! undamped scheme conserves exactly.

use super::Simulation;
use super::block::plan_qfit;
use super::step::BlowUp;
use crate::load::PointSource;

impl Simulation {
    /// The discrete energy of every block (J), as [`Self::step_energy`]
    /// but summed over the blocks (the overlap plane counted twice).
    #[cfg(test)]
    pub(crate) fn step_energy_all(&mut self, src: &[PointSource]) -> Result<f64, BlowUp> {
        let saved: Vec<_> = std::iter::once(&*self)
            .chain(self.lower.iter())
            .map(|b| (b.st.v.clone(), b.st.s.clone(), b.st.mem.clone()))
            .collect();
        if self.lts.is_some() || self.rate.is_some() {
            // the whole step (the pavement's substeps inside it): then the
            // velocities are at n + 1/2, with the region's values in it
            self.step_between(src, src)?;
            return Ok(std::iter::once(&*self)
                .chain(self.lower.iter())
                .zip(&saved)
                .map(|(b, (v, s, m))| b.energy_with(v, s, m))
                .sum());
        }
        self.half_step_velocity(src);
        let e: f64 = std::iter::once(&*self)
            .chain(self.lower.iter())
            .zip(&saved)
            .map(|(b, (v, s, m))| b.energy_with(v, s, m))
            .sum();
        self.half_step_stress();
        self.stage_record();
        self.finish_step()?;
        Ok(e)
    }

    /// Strain energy of the current stresses plus kinetic energy as the
    /// product of two velocity states (staggered-consistent energy when
    /// `v_prev` is v^{n-1/2} and the current velocities v^{n+1/2}).
    #[cfg(test)]
    pub(crate) fn energy_with(
        &self,
        v_prev: &[Vec<f32>; 3],
        stresses: &[Vec<f32>; 6],
        mem: &[[Vec<f32>; 6]],
    ) -> f64 {
        let g = &self.geo;
        // every plane is summed: the whole grid's arrays only
        assert!(g.store.is_none(), "the energy of a slab");
        let c = &self.c;
        let h3 = g.h * g.h * g.h;
        // constant Q (generalised Maxwell body, springs M_R and M_U Y_l):
        // W = 1/2 tau S_R tau + sum_l 1/2 r_l S_U r_l / (w_l^2 Y_l),
        // tau = sigma + sum_l r_l / w_l, S_R = S_U / (1 - sum Y)
        let wl: Vec<f64> = self
            .plan
            .q_relaxation_hz
            .iter()
            .map(|f| 2.0 * std::f64::consts::PI * f)
            .collect();
        let yl = &self.plan.q_weights;
        let relax = 1.0 / (1.0 - yl.iter().sum::<f64>());
        // coarse grained: the cell's one mechanism, weight 4 Y_l
        let cells = self
            .plan
            .q_coarse_grained
            .then(|| crate::coarse::cell_mechanisms(&plan_qfit(&self.plan)));
        let mut e = 0.0;
        for j in 0..g.ny {
            for k in 0..g.nz {
                let wz = if k == 0 && g.free_surface { 0.5 } else { 1.0 };
                for i in 0..g.nx {
                    let id = g.idx(i as isize, j as isize, k as isize);
                    let m = k * g.nx + i;
                    let kin = wz
                        * c.rho_x[m] as f64
                        * self.st.v[0][id] as f64
                        * v_prev[0][id] as f64
                        + wz * c.rho_n[m] as f64 * self.st.v[1][id] as f64 * v_prev[1][id] as f64
                        + c.rho_z[m] as f64 * self.st.v[2][id] as f64 * v_prev[2][id] as f64;
                    // 1/2 sigma S_U sigma with the surface and staggering weights
                    let w = |t: [f64; 6]| {
                        let [sxx, syy, szz, sxy, sxz, syz] = t;
                        let wn = crate::medium::normal_energy(
                            c.normal[m].map(|x| x as f64),
                            [sxx, syy, szz],
                        );
                        let ws = wz * sxy * sxy / (2.0 * c.mu_xy[m] as f64)
                            + sxz * sxz / (2.0 * c.mu_xz[m] as f64)
                            + syz * syz / (2.0 * c.mu_yz[m] as f64);
                        wz * wn + ws
                    };
                    let mut tau: [f64; 6] = std::array::from_fn(|q| stresses[q][id] as f64);
                    let mut wmem = 0.0;
                    let mut relax = relax;
                    for (l, r) in mem.iter().enumerate() {
                        let (wl, yl) = match &cells {
                            Some(cm) => cm[crate::coarse::mechanism_of(i, j, k)],
                            None => (wl[l], yl[l]),
                        };
                        if cells.is_some() {
                            relax = 1.0 / (1.0 - yl);
                        }
                        let rl: [f64; 6] = std::array::from_fn(|q| r[q][g.own_idx(i, j, k)] as f64);
                        for q in 0..6 {
                            tau[q] += rl[q] / wl;
                        }
                        wmem += w(rl) / (wl * wl * yl);
                    }
                    let ws = if mem.is_empty() {
                        w(tau)
                    } else {
                        relax * w(tau) + wmem
                    };
                    e += 0.5 * kin + ws;
                }
            }
        }
        e * h3
    }

    /// One step that also returns the conserved discrete energy E^n =
    /// 1/2 v^{n-1/2} M v^{n+1/2} + 1/2 sigma^n S sigma^n (J).
    #[cfg(test)]
    pub(crate) fn step_energy(&mut self, src: &[PointSource]) -> Result<f64, BlowUp> {
        assert!(
            self.lts.is_none(),
            "the top block's energy alone: use step_energy_all"
        );
        let v_prev = self.st.v.clone();
        let s_now = self.st.s.clone();
        let mem_now = self.st.mem.clone();
        self.stage_velocity();
        self.stage_loads(src);
        self.stage_velocity_boundary();
        self.stage_velocity_ghosts();
        let e = self.energy_with(&v_prev, &s_now, &mem_now);
        self.stage_stress();
        self.stage_stress_ghosts();
        self.stage_record();
        self.step += 1;
        if self.step.is_multiple_of(self.blow_every as u64) {
            self.check_blowup()?;
        }
        Ok(e)
    }
}
