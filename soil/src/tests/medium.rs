//! Backus' layered average of a cell whose interfaces are vertical (the
//! sides of the pavement strip): the closed forms with x as the stacking
//! axis, independent of the code's axis swap (`crate::medium`).

use crate::medium::cell_average;
use crate::spec::Material;

/// An isotropic material of density `rho` and wave speeds `vp`, `vs`, as a
/// layer of the spec makes it.
fn mat(name: &str, rho: f64, vp: f64, vs: f64) -> Material {
    super::layer_v(1.0, vp, vs, rho)
        .material("layer", name)
        .expect("a valid layer")
}

/// The P-wave modulus M = l + 2 m.
fn p_modulus(m: &Material) -> f64 {
    m.lambda + 2.0 * m.mu
}

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-9 * a.abs().max(b.abs()).max(1.0)
}

/// Two equally thick isotropic layers side by side along x (Mavko,
/// Mukerji and Dvorkin, The Rock Physics Handbook, section 4.13, with the
/// symmetry axis along x): C11 = <1/M>^-1, C12 = C13 = <l/M> C11, C22 = C33
/// = <4m(l+m)/M> + <l/M>^2 C11, C23 = C22 - 2 <m>, C44 = <m> (the yz shear,
/// along the layers), C55 = C66 = <1/m>^-1 (across them).
#[test]
fn a_vertically_layered_cell_has_the_closed_form_stiffness() {
    let a = mat("asphalt", 2500.0, 2400.0, 1300.0);
    let b = mat("stone", 2000.0, 600.0, 300.0);
    let u = cell_average(&[vec![&a, &a], vec![&b, &b]]).c;
    // <f> over the two equally thick layers, in the notation above
    let avg = |f: fn(&Material) -> f64| 0.5 * (f(&a) + f(&b));
    let cn = 1.0 / avg(|m| 1.0 / p_modulus(m));
    let r = avg(|m| m.lambda / p_modulus(m));
    let along = avg(|m| 4.0 * m.mu * (m.lambda + m.mu) / p_modulus(m)) + r * r * cn;
    let mean_mu = avg(|m| m.mu);
    assert!(close(u.c11, cn));
    assert!(close(u.c12, r * cn) && close(u.c13, r * cn));
    assert!(close(u.c22, along) && close(u.c33, along));
    assert!(close(u.c23, along - 2.0 * mean_mu));
    assert!(close(u.c44, mean_mu));
    let harmonic_mu = 1.0 / avg(|m| 1.0 / m.mu);
    assert!(close(u.c55, harmonic_mu) && close(u.c66, harmonic_mu));
}
