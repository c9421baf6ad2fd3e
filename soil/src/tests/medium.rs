//! Backus' layered average of a cell whose interfaces are vertical (the
//! sides of the pavement strip): the closed forms with x as the stacking
//! axis, independent of the code's axis swap (`crate::medium`).

use crate::medium::cell_average;
use crate::spec::Material;

fn mat(name: &str, rho: f64, vp: f64, vs: f64) -> Material {
    let mu = rho * vs * vs;
    let lambda = rho * vp * vp - 2.0 * mu;
    Material {
        name: name.into(),
        rho,
        lambda,
        mu,
        vp,
        vs,
    }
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
    let (la, ma, pa) = (a.lambda, a.mu, a.lambda + 2.0 * a.mu);
    let (lb, mb, pb) = (b.lambda, b.mu, b.lambda + 2.0 * b.mu);
    let avg = |x: f64, y: f64| 0.5 * (x + y);
    let cn = 1.0 / avg(1.0 / pa, 1.0 / pb);
    let r = avg(la / pa, lb / pb);
    let along = avg(4.0 * ma * (la + ma) / pa, 4.0 * mb * (lb + mb) / pb) + r * r * cn;
    assert!(close(u.c11, cn));
    assert!(close(u.c12, r * cn) && close(u.c13, r * cn));
    assert!(close(u.c22, along) && close(u.c33, along));
    assert!(close(u.c23, along - 2.0 * avg(ma, mb)));
    assert!(close(u.c44, avg(ma, mb)));
    let harmonic_mu = 1.0 / avg(1.0 / ma, 1.0 / mb);
    assert!(close(u.c55, harmonic_mu) && close(u.c66, harmonic_mu));
}
