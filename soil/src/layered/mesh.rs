//! Division of the layered ground into thin sublayers at one frequency, and
//! the perfectly matched discrete layers (PMDL) under it.

use num_complex::Complex64;

use super::{LayeredGround, ThinLayerOptions};

/// One thin sublayer: linear displacement through its thickness.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Sublayer {
    /// Thickness (m); complex inside the PML (stretched coordinate).
    pub h: Complex64,
    /// Complex Lame lambda (Pa), damping included.
    pub lambda: Complex64,
    /// Complex shear modulus (Pa), damping included.
    pub mu: Complex64,
    /// Density (kg/m^3).
    pub rho: f64,
    /// Part of the PML.
    pub pml: bool,
}

/// Complex modulus factor at frequency `f` (Hz, > 0) for damping ratio
/// `xi`: `(1 + 2 i xi) (f / f_ref)^(2 gamma)`, `tan(pi gamma) = 2 xi`
/// (causal constant Q, Kjartansson 1979), or `1 + 2 i xi` (hysteretic)
/// without a reference frequency.
pub(crate) fn damping_factor(xi: f64, f: f64, f_ref: Option<f64>) -> Complex64 {
    let hysteretic = Complex64::new(1.0, 2.0 * xi);
    match f_ref {
        Some(fr) if xi > 0.0 => {
            let two_gamma = 2.0 * (2.0 * xi).atan() / std::f64::consts::PI;
            hysteretic * (f / fr).powf(two_gamma)
        }
        _ => hysteretic,
    }
}

/// Sublayers from the surface down, for frequency `f` (Hz, > 0). The node
/// under the last sublayer is fixed (end of the PML).
pub(crate) fn sublayers(ground: &LayeredGround, f: f64) -> Vec<Sublayer> {
    let o: &ThinLayerOptions = &ground.options;
    let mut out = Vec::new();
    let mut z = 0.0;
    let n_layers = ground.layers.len();
    let hmax_at = |z: f64, vs: f64| -> f64 {
        let by_wave = vs / f / o.sublayers_per_wavelength;
        let by_near = o.near_field_growth * (z + o.near_field_distance_m);
        by_wave.min(by_near)
    };
    for (i, l) in ground.layers.iter().enumerate() {
        let cplx = damping_factor(l.damping_ratio, f, o.damping_reference_hz);
        let lambda = l.material.lambda * cplx;
        let mu = l.material.mu * cplx;
        let rho = l.material.rho;
        let vs = l.material.vs;
        let last = i + 1 == n_layers;
        let thickness = if last {
            o.max_depth_factor * vs / f
        } else {
            l.thickness_m
        };
        let z1 = z + thickness;
        let mut zz = z;
        while zz < z1 - 1e-12 * z1.max(1.0) {
            let mut h = hmax_at(zz, vs);
            if zz + 1.25 * h >= z1 {
                h = z1 - zz;
            }
            out.push(Sublayer {
                h: Complex64::new(h, 0.0),
                lambda,
                mu,
                rho,
                pml: false,
            });
            zz += h;
        }
        z = z1;
        if last {
            let lpml = o.pml_depth_factor * vs / f;
            let n = o.pml_sublayers.max(1);
            let h = Complex64::new(lpml / n as f64, 0.0) * o.pml_stretch;
            for _ in 0..n {
                out.push(Sublayer {
                    h,
                    lambda,
                    mu,
                    rho,
                    pml: true,
                });
            }
        }
    }
    out
}
