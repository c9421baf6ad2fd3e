//! The record stage and the read-outs: receivers (trilinear taps of the
//! staggered nodes), surface displacement and peaks, surface motion under
//! footprints, and snapshots.

use super::Simulation;
use super::halo::exchange;
use crate::load::weights_1d;
use crate::model::Geometry;
use crate::output::{FootprintMotion, SurfaceField, SurfacePeaks, VolumeField, grid_to_z_up};

#[derive(Debug, Clone)]
pub(super) struct Receiver {
    /// The grid block it lies in (0 = top).
    pub(super) block: usize,
    pub(super) taps: [Vec<(usize, f64)>; 3],
}

/// A receiver's velocity (m/s, grid axes) from the top block's velocities
/// `top` or a deeper block's.
fn receiver_velocity(top: &[Vec<f32>; 3], lower: &[Simulation], rc: &Receiver) -> [f64; 3] {
    let v = if rc.block == 0 {
        top
    } else {
        &lower[rc.block - 1].st.v
    };
    std::array::from_fn(|c| rc.taps[c].iter().map(|&(id, w)| w * v[c][id] as f64).sum())
}

impl Simulation {
    pub(super) fn stage_record(&mut self) {
        // the receivers' taps and the surface speed reach the planes next
        // to a slab's faces
        exchange(&self.slab, &self.geo, &mut self.st.v);
        if self.rate.is_none() {
            for b in &mut self.lower {
                exchange(&b.slab, &b.geo, &mut b.st.v);
            }
        }
        let g = &self.geo;
        let nx = g.nx;
        let [vx, vy, vz] = &self.st.v;
        let lower = &self.lower;
        let dt = self.dt;
        let sy = g.plane_len();
        let own = self.own_planes();
        // a slab integrates the displacement in its halo too, which its
        // velocities hold exactly now: the surface motion under a wheel
        // that its own plane centres reads past its faces
        let d = self.slab.as_ref().map_or(0, |s| s.depth());
        let ext = own.start.saturating_sub(d)..(own.end + d).min(g.ny);
        for j in ext {
            let b = g.idx(0, j as isize, 0);
            for i in 0..nx {
                let id = b + i;
                let w = vz[id] as f64;
                let m = j * nx + i;
                self.uz[m] += dt * w;
                if !own.contains(&j) {
                    continue;
                }
                let ux = 0.5 * (vx[id] + vx[id + 1]) as f64;
                let uy = 0.5 * (vy[id] + vy[id - sy]) as f64;
                let sp = (ux * ux + uy * uy + w * w).sqrt();
                if sp > self.peak_v[m] {
                    self.peak_v[m] = sp;
                }
                if w.abs() > self.peak_vz[m] {
                    self.peak_vz[m] = w.abs();
                }
            }
        }
        if self.step.is_multiple_of(self.out_every as u64) {
            let t = (self.step as f64 + 0.5) * dt;
            for (r, (rc, tr)) in self
                .receivers
                .iter()
                .zip(self.traces.iter_mut())
                .enumerate()
            {
                // deeper blocks with steps of their own passed n + 1/2
                // inside the step
                let mid = self
                    .rate
                    .as_ref()
                    .and_then(|q| q.mid.get(r).copied().flatten());
                let v = mid.unwrap_or_else(|| receiver_velocity(&self.st.v, lower, rc));
                tr.time_s.push(t);
                tr.vx.push(v[0]);
                tr.vy.push(v[1]);
                tr.vz.push(grid_to_z_up(v[2]));
            }
        }
    }

    /// A receiver's velocity now (m/s, grid axes).
    pub(super) fn receiver_velocity(&self, rc: &Receiver) -> [f64; 3] {
        receiver_velocity(&self.st.v, &self.lower, rc)
    }

    /// Surface vertical displacement and velocity averaged over the spec
    /// footprint at each (x, y) (z up). In the half domain x < 0 mirrors.
    pub fn surface_motion(&self, points: &[(f64, f64)]) -> Vec<FootprintMotion> {
        let g = &self.geo;
        points
            .iter()
            .map(|&(x, y)| {
                let x = if g.x_sym { x.abs() } else { x };
                let wx = weights_1d(x, self.fp.0, g.x0, 0.5, g.h);
                let wy = weights_1d(y, self.fp.1, g.y0, 0.0, g.h);
                let (mut u, mut v, mut ws) = (0.0, 0.0, 0.0);
                for &(i, a) in &wx {
                    let i = if g.x_sym && i < 0 { -1 - i } else { i };
                    let Some(i) = self.wrap(i, g.nx, g.periodic_x) else {
                        continue;
                    };
                    for &(j, b) in &wy {
                        // a slab answers for footprints it holds
                        let Some(j) = self.wrap(j, g.ny, g.periodic_y).filter(|&j| g.stores(j))
                        else {
                            continue;
                        };
                        let w = a * b;
                        u += w * self.uz[j * g.nx + i];
                        v += w * self.st.v[2][g.idx(i as isize, j as isize, 0)] as f64;
                        ws += w;
                    }
                }
                if ws > 0.0 {
                    u /= ws;
                    v /= ws;
                }
                FootprintMotion {
                    uz_m: grid_to_z_up(u),
                    vz_m_s: grid_to_z_up(v),
                }
            })
            .collect()
    }

    /// Column and row indices of the physical surface grid: the top vz
    /// row's nodes, x at (i + 1/2) h, y at j h, inside the physical extent.
    pub(super) fn surface_indices(&self) -> (Vec<usize>, Vec<usize>) {
        let g = &self.geo;
        let (xr, yr) = (self.plan.x_range_m, self.plan.y_range_m);
        let tol = 1e-9 * g.h;
        let is = (0..g.nx)
            .filter(|&i| {
                let x = g.x_of(i as f64 + 0.5);
                x >= xr.0 - tol && x <= xr.1 + tol
            })
            .collect();
        let js = (0..g.ny)
            .filter(|&j| {
                let y = g.y_of(j as f64);
                y >= yr.0 - tol && y <= yr.1 + tol
            })
            .collect();
        (is, js)
    }

    /// Peak surface |v| and |vz| since the last reset (physical part only;
    /// nodes of the top vz row, x at (i + 1/2) h, y at j h).
    pub fn surface_peak_velocity(&self) -> SurfacePeaks {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let mut pv = vec![];
        let mut pz = vec![];
        for &j in &js {
            for &i in &is {
                pv.push(self.peak_v[j * g.nx + i]);
                pz.push(self.peak_vz[j * g.nx + i]);
            }
        }
        SurfacePeaks {
            x_m: is.iter().map(|&i| g.x_of(i as f64 + 0.5)).collect(),
            y_m: js.iter().map(|&j| g.y_of(j as f64)).collect(),
            peak_speed_m_s: pv,
            peak_vz_m_s: pz,
        }
    }

    /// The vertical surface velocity now (m/s, z up), on the grid of
    /// [`Self::surface_peak_velocity`].
    pub fn surface_vz(&self) -> SurfaceField {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let vz = &self.st.v[2];
        let mut v = Vec::with_capacity(is.len() * js.len());
        for &j in &js {
            for &i in &is {
                // a slab's rows beyond the planes it holds are 0
                v.push(if g.stores(j) {
                    grid_to_z_up(vz[g.idx(i as isize, j as isize, 0)] as f64)
                } else {
                    0.0
                });
            }
        }
        SurfaceField {
            time_s: self.time_s(),
            x_m: is.iter().map(|&i| g.x_of(i as f64 + 0.5)).collect(),
            y_m: js.iter().map(|&j| g.y_of(j as f64)).collect(),
            vz_m_s: v,
        }
    }

    /// The velocity now in the physical volume (m/s; x, y, z with z up),
    /// the three components averaged to the normal-stress nodes (x at
    /// (i + 1/2) h, y at j h, depth k h; at the surface row the top vz row
    /// is used, as for the receivers).
    pub fn volume_velocity(&self) -> VolumeField {
        let g = &self.geo;
        let (is, js) = self.surface_indices();
        let tol = 1e-9 * g.h;
        let nk = (0..g.nz)
            .take_while(|&k| k as f64 * g.h <= self.plan.depth_m + tol)
            .count();
        let [vx, vy, vz] = &self.st.v;
        let mut v = Vec::with_capacity(is.len() * js.len() * nk);
        // VTK order: x fastest, then y, then z from the deepest row up.
        for k in (0..nk as isize).rev() {
            for &j in &js {
                for &i in &is {
                    // a slab's rows beyond the planes it holds are 0
                    if !g.stores(j) {
                        v.push([0.0; 3]);
                        continue;
                    }
                    let id = g.idx(i as isize, j as isize, k);
                    let ux = 0.5 * (vx[id] + vx[id + 1]);
                    let uy = 0.5 * (vy[id] + vy[g.idx(i as isize, j as isize - 1, k)]);
                    let uz = if k == 0 {
                        vz[id]
                    } else {
                        0.5 * (vz[id] + vz[g.idx(i as isize, j as isize, k - 1)])
                    };
                    v.push([ux, uy, grid_to_z_up(uz as f64) as f32]);
                }
            }
        }
        VolumeField {
            time_s: self.time_s(),
            h_m: g.h,
            x0_m: g.x_of(is.first().map_or(0.0, |&i| i as f64 + 0.5)),
            y0_m: g.y_of(js.first().map_or(0.0, |&j| j as f64)),
            nx: is.len(),
            ny: js.len(),
            nz: nk,
            v_m_s: v,
        }
    }

    /// Reset only the surface peak maps.
    pub fn reset_peaks(&mut self) {
        self.peak_v.fill(0.0);
        self.peak_vz.fill(0.0);
    }
}

/// [`interp_taps`] where the block's arrays hold every plane the taps
/// read (a slab's own receivers), else None (the receivers its neighbours
/// record).
pub(super) fn stored_taps(
    g: &Geometry,
    x: f64,
    y: f64,
    d: f64,
    o: (f64, f64, f64),
) -> Option<Vec<(usize, f64)>> {
    let Some((first, end)) = g.store else {
        return Some(interp_taps(g, x, y, d, o));
    };
    let mut whole = g.clone();
    whole.store = None;
    let pl = g.plane_len();
    // the taps' planes with the halo's offset, as the arrays lay them out
    let (lo, hi) = (first * pl, (end + 2 * crate::model::HALO) * pl);
    interp_taps(&whole, x, y, d, o)
        .into_iter()
        .map(|(id, w)| (lo..hi).contains(&id).then(|| (id - lo, w)))
        .collect()
}

/// Trilinear taps of a staggered component at (x, y, depth) with offsets o
/// in the block of geometry `g`.
pub(super) fn interp_taps(
    g: &Geometry,
    x: f64,
    y: f64,
    d: f64,
    o: (f64, f64, f64),
) -> Vec<(usize, f64)> {
    let fi = (x - g.x0) / g.h - o.0;
    let fj = (y - g.y0) / g.h - o.1;
    let fk = (d - g.z0) / g.h - o.2;
    // above the first node of a depth-staggered component (vz at h/2):
    // linear extrapolation from the two nodes below, not the image
    let (i0, j0, k0) = (fi.floor(), fj.floor(), fk.floor().max(0.0));
    let (wx, wy, wz) = (fi - i0, fj - j0, fk - k0);
    let mut taps = vec![];
    for (di, ax) in [(0, 1.0 - wx), (1, wx)] {
        for (dj, ay) in [(0, 1.0 - wy), (1, wy)] {
            for (dk, az) in [(0, 1.0 - wz), (1, wz)] {
                let w = ax * ay * az;
                if w == 0.0 {
                    continue;
                }
                let i = i0 as i64 + di;
                let j = j0 as i64 + dj;
                let k = (k0 as i64 + dk).min(g.nz as i64 - 1);
                let i = if g.periodic_x {
                    Some(i.rem_euclid(g.nx as i64))
                } else {
                    Some(i.clamp(-2, g.nx as i64 + 1))
                };
                let j = if g.periodic_y {
                    Some(j.rem_euclid(g.ny as i64))
                } else {
                    Some(j.clamp(-2, g.ny as i64 + 1))
                };
                if let (Some(i), Some(j)) = (i, j) {
                    taps.push((g.idx(i as isize, j as isize, k as isize), w));
                }
            }
        }
    }
    taps
}
