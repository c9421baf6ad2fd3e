//! Long-time stability of the CPML on layered ground.
//!
//! The classical CPML (multiaxial ratio 0) had exponentially growing modes
//! on the validation ground while the grid averaged cut cells
//! isotropically: under the stiff asphalt layer in the corner of the x and
//! y layers, and along a stiff interface inside the bottom layer (the
//! energy grew 100- to 1e6-fold per 0.05 s from about 0.25 s on). With
//! Backus' layered average both decay over the 0.5 s checked here; the
//! multiaxial damping (the default) decays on both over the 0.6 s checked
//! (these runs went to 1.0 and 0.8 s until 2026-12-16 and decayed there
//! too; 0.6 s, 15,000 steps, keeps the CI budget and is still more than
//! twice the time the old growing modes took to show: 100-fold per 0.05 s
//! from 0.25 s on). Since 2026-12-19 the CI box ends 3 m from the road
//! centre instead of 4 m (0.74 times the cells; the 3 m CPMLs, the layers
//! in them and the 0.6 s are unchanged); the 4 m box for 1.0 s is
//! `cpml_is_stable_long` (`--ignored`).

use super::{PAR, base, constant_q, ricker, set_box, wheel};
use crate::Simulation;
use crate::spec::SoilSpec;

/// The CI box's distance from the road centre to the lateral CPMLs (m).
const CI_HALF_M: f64 = 3.0;

/// The validation subgrade (physics.md section 5), optionally under the
/// pavement layers spread over the whole surface, at h = 0.25 m and 40 Hz,
/// a small half domain (`half_m` from the road centre, y +-`half_m`: 3 m
/// in CI since 2026-12-19, 4 m before, 6 m until 2026-12-16, cut for the CI
/// budget; the 3 m CPMLs around it are the same) with 12-cell CPMLs,
/// constant Q of 3% (the FD-against-layered setting; coarse grained, the
/// default).
fn ground(pavement: bool, depth_m: f64, multiaxial: f64, half_m: f64) -> SoilSpec {
    let mut s = base(0.25, 400.0, 200.0, 2000.0, 40.0);
    set_box(&mut s, half_m, half_m, depth_m);
    s.pml_multiaxial_ratio = multiaxial;
    // the layers of the validation-ground example (physics.md section 5)
    let ex = super::input::example();
    let mut layers = vec![];
    if pavement {
        layers.extend(ex.pavement.expect("example pavement").layers);
    }
    layers.extend(ex.layers);
    s.layers = layers;
    s.damping = constant_q(0.03, 2.0, 40.0, None);
    s.blowup_check_steps = 1_000_000_000;
    s
}

/// A 15 Hz Ricker pulse at the surface (x = y = 0), then free decay to
/// `t_end_s`: the discrete energy (J) every 0.05 s, with its time.
fn energy_history(spec: &SoilSpec, t_end_s: f64) -> Vec<(f64, f64)> {
    let mut sim = Simulation::build(spec, &[], 1e-3, PAR).unwrap();
    let dt = sim.dt_s();
    let f0 = 15.0;
    let every = (0.05 / dt).round() as usize;
    let mut out = vec![];
    for step in 0..(t_end_s / dt) as usize {
        let t = step as f64 * dt;
        let load = wheel(0.0, 0.0, 1e5 * ricker(t, f0, 1.2 / f0, 0));
        let src = sim.discretise(&[load]);
        if step % every == 0 {
            let e = sim.step_energy(&src).unwrap();
            out.push((t, e));
            if !e.is_finite() || e > 1e12 {
                break;
            }
        } else {
            sim.step_with(&src).unwrap();
        }
    }
    out
}

/// After the pulse has left the domain (t >= 0.3 s) the energy never grows
/// and ends below 1e-5 of its value at 0.15 s (the pulse in the domain).
fn check_decays(name: &str, e: &[(f64, f64)], t_end_s: f64) {
    let e_ref = e.iter().find(|(t, _)| *t >= 0.15).unwrap().1;
    for w in e.windows(2) {
        println!(
            "{name}: t {:.2} s, E / E(0.15 s) {:.3e}",
            w[1].0,
            w[1].1 / e_ref
        );
        if w[1].0 >= 0.3 {
            assert!(
                w[1].1 <= w[0].1 * (1.0 + 1e-3),
                "{name}: the energy grew from {:.3e} to {:.3e} J at t = {:.2} s",
                w[0].1,
                w[1].1,
                w[1].0
            );
        }
    }
    let (t_last, e_last) = *e.last().unwrap();
    assert!(t_last >= t_end_s - 0.06, "{name}: stopped at {t_last} s");
    assert!(
        e_last < 1e-5 * e_ref,
        "{name}: the energy at the end is {:.3e} of the pulse's",
        e_last / e_ref
    );
}

/// The stiff asphalt layer (E 9150 MPa over 57 MPa loam) runs through the
/// corner of the x and y layers (the classical CPML grew there under the
/// isotropic average; see below).
#[test]
fn cpml_is_stable_under_a_stiff_surface_layer() {
    let e = energy_history(&ground(true, 6.0, 0.1, CI_HALF_M), 0.6);
    check_decays("pavement, multiaxial 0.1", &e, 0.6);
}

/// The same with the full constant-Q model (every mechanism in every
/// cell), which the grounds above no longer take by default.
#[test]
fn cpml_is_stable_under_a_stiff_surface_layer_with_full_constant_q() {
    let mut s = ground(true, 6.0, 0.1, CI_HALF_M);
    s.damping.memory = Some("full".into());
    let e = energy_history(&s, 0.6);
    check_decays("pavement, multiaxial 0.1, full constant Q", &e, 0.6);
}

/// The domain ends at 6 m depth, so the interface to the stiff layer 5 (at
/// 8.5 m, E 322 over 1288 MPa) lies inside the bottom layer. Classical
/// CPML: grew along the interface from 0.2 s on under the isotropic
/// average.
#[test]
fn cpml_is_stable_with_an_interface_inside_the_bottom_layer() {
    let e = energy_history(&ground(false, 6.0, 0.1, CI_HALF_M), 0.6);
    check_decays("interface in the bottom layer, multiaxial 0.1", &e, 0.6);
}

/// The classical CPML (no multiaxial damping) on the same two grounds.
/// While the grid averaged cut cells isotropically (harmonic means of mu
/// and of lambda + 2 mu: a cell holding the asphalt, or the stiff layer 5's
/// top, far too soft along the layer) both grew 100- to 1e6-fold per 0.05 s
/// from about 0.25 s on, and this test asserted that. With Backus' layered
/// average (`crate::medium`) both decay (measured 2026-12-16: E(0.45 s) /
/// E(0.15 s) = 6.0e-7 under the pavement, 3.5e-6 with the bottom
/// interface, in this 4 m box; 4.3e-7 and 2.4e-6 in the 6 m box): the
/// growing modes lived in the mis-averaged cells. The
/// multiaxial damping stays on by default (`soil.pml_multiaxial_ratio` 0.1)
/// as a margin. Not in CI (about 2 minutes on 2 cores): no shipped
/// scenario uses the classical CPML, and the default's stability on the
/// same grounds is checked in CI above; run it with
/// `cargo test --release -p roadvib-soil --lib classical_cpml -- --ignored`.
#[test]
#[ignore = "the classical CPML (not a shipped setting), about 2 minutes on 2 cores"]
fn classical_cpml_decays_on_these_grounds_with_the_layered_average() {
    for (pavement, name) in [(true, "pavement"), (false, "bottom interface")] {
        let e = energy_history(&ground(pavement, 6.0, 0.0, 4.0), 0.5);
        check_decays(&format!("{name}, classical CPML"), &e, 0.5);
    }
}

/// The default CPML on both grounds in the 4 m box of 2026-12-16 to
/// 2026-12-19, for 1.0 s (the length these runs had until 2026-12-16).
/// Not in CI (about 10 minutes, one core): the two tests above check the
/// same grounds and the same CPMLs in the 3 m box for 0.6 s; run it with
/// `cargo test --release -p roadvib-soil --lib cpml_is_stable_long --
/// --ignored`.
#[test]
#[ignore = "the CI grounds in a larger box for longer, about 10 minutes"]
fn cpml_is_stable_long() {
    for (pavement, name) in [(true, "pavement"), (false, "bottom interface")] {
        let e = energy_history(&ground(pavement, 6.0, 0.1, 4.0), 1.0);
        check_decays(&format!("{name}, multiaxial 0.1, 4 m box"), &e, 1.0);
    }
}

/// `check_decays` fails on an energy that grows after the pulse has left.
#[test]
#[should_panic(expected = "the energy grew")]
fn the_decay_check_rejects_a_growing_energy() {
    let e: Vec<(f64, f64)> = (0..10)
        .map(|i| {
            let t = 0.05 * i as f64;
            (t, if t < 0.3 { 1.0 } else { 1e-6 * 10f64.powi(i) })
        })
        .collect();
    check_decays("synthetic", &e, 0.45);
}

/// The smallest of sin(theta) V_y (m/s) over directions theta from the
/// vertical in a vertical plane, for the qP, qSV and SH waves of a medium
/// transversely isotropic about the vertical (`h`: the horizontal modulus
/// C22, `v`: C33, `c`: C23, `s`: C44 the vertical shear, `sh`: C66 the
/// horizontal shear, all Pa; density `rho`), V_y being the group
/// velocity's horizontal component: the geometric stability condition of
/// a layer normal to the horizontal axis (Bécache, Fauqueux and Joly 2003,
/// J. Comput. Phys. 188, 399): the PML's slowness and group velocity
/// along its normal must not point opposite ways. In such a medium every
/// vertical plane is alike, so this plane decides for every direction.
fn lateral_condition(h: f64, v: f64, c: f64, s: f64, sh: f64, rho: f64) -> f64 {
    // phase speeds of the three waves at theta (Christoffel's equation)
    let speeds = |t: f64| {
        let (sn, cs) = t.sin_cos();
        let (a, d, b) = (
            h * sn * sn + s * cs * cs,
            s * sn * sn + v * cs * cs,
            (c + s) * sn * cs,
        );
        let (half, det) = (0.5 * (a + d), a * d - b * b);
        let disc = (half * half - det).max(0.0).sqrt();
        [
            ((half + disc) / rho).sqrt(),
            ((half - disc) / rho).sqrt(),
            ((sh * sn * sn + s * cs * cs) / rho).sqrt(),
        ]
    };
    let dt = 1e-6;
    let mut worst = f64::INFINITY;
    for n in 1..2000 {
        let t = n as f64 / 2000.0 * std::f64::consts::FRAC_PI_2;
        let (p, m, q) = (speeds(t), speeds(t - dt), speeds(t + dt));
        for w in 0..3 {
            let dv = (q[w] - m[w]) / (2.0 * dt);
            let vy = p[w] * t.sin() + dv * t.cos();
            worst = worst.min(t.sin() * vy);
        }
    }
    worst
}

/// Every cell of the validation ground's pavement layers (spread over the
/// surface, as in the grounds above) as the grid averages it (Backus,
/// transversely isotropic: the thin stiff asphalt far stiffer along the
/// layers than across them) meets the geometric stability condition of a
/// lateral layer, at h = 0.5, 0.25 and 0.125 m, on the normal-stress and
/// the shear depths of the top 1.5 m. So the growing modes that a thick
/// CPML still shows there
/// (`against_layered::a_thick_cpml_is_stable_under_the_pavement_layers`)
/// are not those of an anisotropic cell, but of the layered stack.
#[test]
fn the_pavement_cells_meet_the_geometric_stability_condition_of_lateral_layers() {
    let spec = ground(true, 6.0, 0.1, CI_HALF_M);
    let profile = crate::model::GroundProfile::from_spec(&spec).expect("ground");
    let mut anisotropic = 0;
    for h in [0.5f64, 0.25, 0.125] {
        for n in 0..=(1.5 / h * 2.0).round() as usize {
            let d = 0.5 * h * n as f64;
            let e = profile.average(0.0, d, h);
            let c = e.c;
            if (c.c22 / c.c33 - 1.0).abs() > 0.05 {
                anisotropic += 1;
            }
            let scale = c.c22 / e.rho;
            let w = lateral_condition(c.c22, c.c33, c.c23, c.c44, c.c66, e.rho);
            assert!(
                w >= -1e-9 * scale.sqrt(),
                "h {h} m, depth {d} m: sin(theta) V_y down to {w} m/s (C22 {:.3e}, C33 {:.3e}, C23 {:.3e}, C44 {:.3e} Pa)",
                c.c22,
                c.c33,
                c.c23,
                c.c44
            );
        }
    }
    // the check saw the anisotropic cells it is about
    assert!(anisotropic >= 6, "{anisotropic} anisotropic cells");
}

/// The check above flags an orthotropic medium with backward qS waves
/// (moduli 4 and 20 along and across the layer, coupling 7.5, shear 2,
/// density 1): slowness and group velocity along the layer's normal point
/// opposite ways, the kind of medium that Bécache, Fauqueux and Joly show
/// makes every PML unstable.
#[test]
fn the_geometric_condition_rejects_a_medium_with_backward_waves() {
    assert!(lateral_condition(4.0, 20.0, 7.5, 2.0, 2.0, 1.0) < -0.1);
    assert!(lateral_condition(20.0, 4.0, 7.5, 2.0, 2.0, 1.0) < -0.1);
    // an isotropic medium meets it
    assert!(lateral_condition(6.0, 6.0, 2.0, 2.0, 2.0, 1.0) > 0.0);
}
