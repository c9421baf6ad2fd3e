//! Boundary stages: dashpot and rigid faces on the velocities, and the
//! ghost rows of the free surface (stress imaging), the symmetry plane
//! x = 0 and periodic axes.

use super::Simulation;
use super::exec::stored_planes;
use crate::model::HALO;

impl Simulation {
    pub(super) fn stage_velocity_boundary(&mut self) {
        // a slab of a split grid damps its own planes
        let own = self.own_planes();
        let g = self.geo.clone();
        let (nx, ny, nz) = (g.nx, g.ny, g.nz);
        let dt_h = (self.dt / g.h) as f32;
        let damp = |c: f32| {
            let q = c * dt_h;
            (1.0 - 0.5 * q) / (1.0 + 0.5 * q)
        };
        let rigid_lat = g.rigid_lateral;
        let dash_lat = g.dashpot_lateral;
        let cvp = &self.c.vp;
        let cvs = &self.c.vs;
        let [vx, vy, vz] = &mut self.st.v;
        // factor per component: (normal component index), apply
        let mut face = |i: usize, j: usize, k: usize, normal: usize, rigid: bool| {
            let id = g.idx(i as isize, j as isize, k as isize);
            let m = k * nx + i;
            if rigid {
                vx[id] = 0.0;
                vy[id] = 0.0;
                vz[id] = 0.0;
            } else {
                let (fp, fs) = (damp(cvp[m]), damp(cvs[m]));
                vx[id] *= if normal == 0 { fp } else { fs };
                vy[id] *= if normal == 1 { fp } else { fs };
                vz[id] *= if normal == 2 { fp } else { fs };
            }
        };
        if (rigid_lat || dash_lat) && !g.periodic_x {
            for j in own.clone() {
                for k in 0..nz {
                    face(nx - 1, j, k, 0, rigid_lat);
                    if !g.x_sym {
                        face(0, j, k, 0, rigid_lat);
                    }
                }
            }
        }
        if (rigid_lat || dash_lat) && !g.periodic_y {
            for i in 0..nx {
                for k in 0..nz {
                    if own.contains(&0) {
                        face(i, 0, k, 1, rigid_lat);
                    }
                    if own.contains(&(ny - 1)) {
                        face(i, ny - 1, k, 1, rigid_lat);
                    }
                }
            }
        }
        if g.rigid_bottom || g.dashpot_bottom {
            for j in own {
                for i in 0..nx {
                    face(i, j, nz - 1, 2, g.rigid_bottom);
                }
            }
        }
    }

    pub(super) fn stage_velocity_ghosts(&mut self) {
        let gr = GhostRows::new(&self.geo);
        let own = self.own_planes();
        let items: Vec<_> = stored_planes(&mut self.st.v, &self.geo)
            .filter(|(j, _)| own.contains(j))
            .map(|(_, p)| p)
            .collect();
        self.exec.for_each(items, |[vx, vy, vz]| {
            // free surface: vx, vy symmetric about k = 0; vz(-1/2) = vz(1/2)
            let (r1, rm1, r0) = (gr.row(1), gr.row(-1), gr.row(0));
            let nx = gr.nx;
            if gr.fs {
                vx.copy_within(r1..r1 + nx, rm1);
                vy.copy_within(r1..r1 + nx, rm1);
                vz.copy_within(r0..r0 + nx, rm1);
            }
            for k in -1..gr.nz as isize {
                // vx is normal to the symmetry plane
                gr.x_edges([&mut *vx, &mut *vy, &mut *vz], [true, false, false], k);
            }
        });
        if self.geo.periodic_y {
            let (pl, ny) = (self.geo.plane_len(), self.geo.ny);
            for f in self.st.v.iter_mut() {
                periodic_planes(f, pl, ny);
            }
        }
    }

    pub(super) fn stage_stress_ghosts(&mut self) {
        let gr = GhostRows::new(&self.geo);
        let own = self.own_planes();
        let items: Vec<_> = stored_planes(&mut self.st.s, &self.geo)
            .filter(|(j, _)| own.contains(j))
            .map(|(_, p)| p)
            .collect();
        self.exec.for_each(items, |[sxx, syy, szz, sxy, sxz, syz]| {
            let row = |k| gr.row(k);
            let (r0, r1, r2, rm1, rm2) = (row(0), row(1), row(2), row(-1), row(-2));
            if gr.fs {
                for i in 0..gr.nx {
                    szz[r0 + i] = 0.0;
                    szz[rm1 + i] = -szz[r1 + i];
                    szz[rm2 + i] = -szz[r2 + i];
                    sxz[rm1 + i] = -sxz[r0 + i];
                    sxz[rm2 + i] = -sxz[r1 + i];
                    syz[rm1 + i] = -syz[r0 + i];
                    syz[rm2 + i] = -syz[r1 + i];
                }
            }
            for k in 0..gr.nz as isize {
                // sxy and sxz are odd about the symmetry plane
                let odd = [false, false, false, true, true, false];
                let f = [
                    &mut *sxx, &mut *syy, &mut *szz, &mut *sxy, &mut *sxz, &mut *syz,
                ];
                gr.x_edges(f, odd, k);
            }
        });
        if self.geo.periodic_y {
            let (pl, ny) = (self.geo.plane_len(), self.geo.ny);
            for f in self.st.s.iter_mut() {
                periodic_planes(f, pl, ny);
            }
        }
    }
}

/// The ghost nodes of one y plane's rows: where row k starts in the padded
/// plane, and how its x ends are filled: mirrored about the symmetry
/// plane x = 0, on which the odd fields (vx; sxy and sxz) are zero and the
/// others even, or periodic x.
#[derive(Clone, Copy)]
struct GhostRows {
    nx: usize,
    nz: usize,
    px: usize,
    x_sym: bool,
    per_x: bool,
    fs: bool,
}

impl GhostRows {
    fn new(g: &crate::model::Geometry) -> Self {
        GhostRows {
            nx: g.nx,
            nz: g.nz,
            px: g.padded().0,
            x_sym: g.x_sym,
            per_x: g.periodic_x,
            fs: g.free_surface,
        }
    }

    /// The index of row k's first node (k = -1, -2: the ghost rows above
    /// the surface).
    fn row(&self, k: isize) -> usize {
        ((k + HALO as isize) as usize) * self.px + HALO
    }

    /// Fills the x ghosts of row k of each field: mirrored about the
    /// symmetry plane (odd fields are zero on it), or wrapped around.
    fn x_edges<const N: usize>(&self, fields: [&mut [f32]; N], odd: [bool; N], k: isize) {
        let (b, nx) = (self.row(k), self.nx);
        for (f, odd) in fields.into_iter().zip(odd) {
            if self.x_sym && odd {
                f[b] = 0.0;
                f[b - 1] = -f[b + 1];
                f[b - 2] = -f[b + 2];
            } else if self.x_sym {
                f[b - 1] = f[b];
                f[b - 2] = f[b + 1];
            } else if self.per_x {
                f[b - 1] = f[b + nx - 1];
                f[b - 2] = f[b + nx - 2];
                f[b + nx] = f[b];
                f[b + nx + 1] = f[b + 1];
            }
        }
    }
}

pub(super) fn periodic_planes(f: &mut [f32], pl: usize, ny: usize) {
    let p = |j: isize| ((j + HALO as isize) as usize) * pl;
    let ny = ny as isize;
    for (dst, src) in [(-1, ny - 1), (-2, ny - 2), (ny, 0), (ny + 1, 1)] {
        let (d, s) = (p(dst), p(src));
        f.copy_within(s..s + pl, d);
    }
}
