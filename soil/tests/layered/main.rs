//! The thin-layer (layered) engine's integration tests, one module per
//! subject, in one test binary (one link of the crate and faer instead of
//! four).

mod dispersion;
mod engine;
mod halfspace;
mod moving;

use soil::{LayerSpec, Material};

/// An isotropic material of shear speed `vs` (m/s), Poisson's ratio `nu`
/// and density `rho` (kg/m^3).
fn mat(vs: f64, nu: f64, rho: f64) -> Material {
    let mu = rho * vs * vs;
    let lambda = 2.0 * mu * nu / (1.0 - 2.0 * nu);
    Material {
        name: "m".into(),
        rho,
        lambda,
        mu,
        vp: ((lambda + 2.0 * mu) / rho).sqrt(),
        vs,
    }
}

/// The physics.md section 5 subgrade (loam 1-3, layers 4 and 5), from the
/// surface down; the last layer is the half-space.
fn subgrade_layers() -> Vec<LayerSpec> {
    let l = |t: f64, nu: f64, rho: f64, e: f64| LayerSpec {
        name: None,
        thickness_m: t,
        e_mpa: Some(e),
        poisson: Some(nu),
        vp_m_s: None,
        vs_m_s: None,
        density_kg_m3: rho,
    };
    vec![
        l(0.5, 0.33, 1900.0, 57.0),
        l(0.5, 0.33, 1900.0, 133.0),
        l(1.5, 0.33, 1900.0, 223.0),
        l(6.0, 0.47, 2000.0, 322.0),
        l(1.0, 0.47, 2000.0, 1288.0),
    ]
}
