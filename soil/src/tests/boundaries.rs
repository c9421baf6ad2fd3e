//! Absorbing layer, energy conservation, half/full symmetry.

use super::{
    PAR, assert_energy_falls, base, constant_q, layer_e, point_load, rayleigh, receivers_at,
    ricker, run_load, set_box, wheel,
};
use crate::spec::{Bottom, DampingSpec, Domain, Lateral, PavementSpec, SoilSpec};
use crate::{Parallelism, ReceiverSpec, Simulation};

#[test]
fn pml_reflection_small_vs_large_domain() {
    let (h, vp, vs, rho, f0) = (1.0, 400.0, 200.0, 2000.0, 10.0);
    let rec = receivers_at(
        "r",
        &[
            (15.0, 0.0, 0.0),
            (10.0, 15.0, 0.0),
            (5.0, 5.0, 10.0),
            (18.0, -18.0, 0.0),
        ],
    );
    let run = |ext: f64| {
        let mut s = base(h, vp, vs, rho, 25.0);
        set_box(&mut s, ext, ext, ext);
        let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
        run_load(
            &mut sim,
            point_load(),
            |t| 1e6 * ricker(t, f0, 1.2 / f0, 0),
            0.3,
        );
        sim.traces().to_vec()
    };
    let small = run(20.0);
    let big = run(60.0);
    let mut peak = 0.0f64;
    let mut diff = 0.0f64;
    for (a, b) in small.iter().zip(&big) {
        for (x, y) in [(&a.vx, &b.vx), (&a.vy, &b.vy), (&a.vz, &b.vz)] {
            for (p, q) in x.iter().zip(y) {
                peak = peak.max(q.abs());
                diff = diff.max((p - q).abs());
            }
        }
    }
    println!(
        "PML (12 cells) reflection: max |small - large| / direct peak = {:.3}%",
        100.0 * diff / peak
    );
    assert!(diff / peak < 0.01);
}

fn energy_run(lateral: Lateral, bottom: Bottom, layered: bool, n_after: usize) -> Vec<f64> {
    energy_run_damped(lateral, bottom, layered, n_after, DampingSpec::default())
}

/// `s` on the layers `ground` (thickness m, E MPa, Poisson's ratio,
/// density kg/m^3; from the surface down) under a pavement strip `width_m`
/// wide of the layers `pavement`.
fn set_layers(
    s: &mut SoilSpec,
    ground: &[(f64, f64, f64, f64)],
    width_m: f64,
    pavement: &[(f64, f64, f64, f64)],
) {
    let layers = |l: &[(f64, f64, f64, f64)]| -> Vec<_> {
        l.iter()
            .map(|&(t, e, nu, rho)| layer_e(t, e, nu, rho))
            .collect()
    };
    s.layers = layers(ground);
    s.pavement = Some(PavementSpec {
        width_m,
        layers: layers(pavement),
    });
}

pub(super) fn energy_run_damped(
    lateral: Lateral,
    bottom: Bottom,
    layered: bool,
    n_after: usize,
    damping: DampingSpec,
) -> Vec<f64> {
    let mut s = base(1.0, 400.0, 200.0, 2000.0, 20.0);
    s.damping = damping;
    s.domain = Domain::Full;
    s.lateral = lateral;
    s.bottom = bottom;
    set_box(&mut s, 10.0, 10.0, 20.0);
    if layered {
        let ground = [
            (3.5, 300.0, 0.3, 1900.0),
            (4.0, 1000.0, 0.4, 2000.0),
            (1.0, 3000.0, 0.25, 2100.0),
        ];
        let pavement = [(0.6, 9000.0, 0.33, 2100.0), (0.7, 2000.0, 0.45, 2000.0)];
        set_layers(&mut s, &ground, 5.0, &pavement);
    }
    let mut sim = Simulation::build(&s, &[], 1e-3, Parallelism::Sequential).unwrap();
    let f0 = 10.0;
    let mut e = vec![];
    let dt = sim.dt_s();
    let n_src = (0.3 / dt) as usize;
    for n in 0..n_src + n_after {
        let t = n as f64 * dt;
        let force = if n < n_src {
            1e6 * ricker(t, f0, 0.12, 0)
        } else {
            0.0
        };
        let load = wheel(0.3, -0.2, force);
        let src = sim.discretise(&[load]);
        let en = sim.step_energy(&src).unwrap();
        if n > n_src {
            e.push(en);
        }
    }
    e
}

#[test]
fn energy_conserved_with_free_surface_and_rigid_sides() {
    for layered in [false, true] {
        let e = energy_run(Lateral::Rigid, Bottom::Rigid, layered, 5001);
        let (mn, mx) = e
            .iter()
            .fold((f64::MAX, f64::MIN), |(a, b), &x| (a.min(x), b.max(x)));
        let drift = (e[e.len() - 1] - e[0]) / e[0];
        println!(
            "energy ({}): over {} steps after the source: end-start drift {:.2e}, max-min spread {:.2e} (relative)",
            if layered {
                "layered + pavement"
            } else {
                "homogeneous"
            },
            e.len(),
            drift,
            (mx - mn) / e[0]
        );
        assert!(((mx - mn) / e[0]) < 0.005);
    }
}

#[test]
fn energy_never_grows_with_pml() {
    let e = energy_run(Lateral::Absorbing, Bottom::Absorbing, false, 1500);
    assert_energy_falls("energy with PML", &e, 0.01);
}

#[test]
fn half_domain_equals_full_domain_for_symmetric_load() {
    let mut s = base(0.25, 200.0, 100.0, 1900.0, 40.0);
    set_box(&mut s, 5.0, 5.0, 5.0);
    s.pml_cells = 8;
    let ground = [(1.0, 57.0, 0.33, 1900.0), (2.0, 133.0, 0.33, 1900.0)];
    let pavement = [(0.15, 9150.0, 0.33, 2100.0), (0.2, 500.0, 0.45, 2000.0)];
    set_layers(&mut s, &ground, 2.0, &pavement);
    s.damping = rayleigh(0.03, 5.0, 40.0);
    s.allow_under_resolved = true;
    let pts = [
        (1.0, 0.5, 0.0),
        (2.3, -1.0, 0.0),
        (0.7, 1.2, 1.0),
        (0.1, 0.0, 0.0),
    ];
    let rec = receivers_at("p", &pts);
    let mirrored: Vec<_> = pts.iter().map(|&(x, y, d)| (-x, y, d)).collect();
    let mut recf = rec.clone();
    recf.extend(receivers_at("m", &mirrored));
    // wheels at +-0.9 m (two wheels of an axle), and one footprint on x = 0
    let loads = |f: f64| {
        vec![
            wheel(0.9, 0.1, f),
            wheel(-0.9, 0.1, f),
            wheel(0.0, -0.4, 0.5 * f),
        ]
    };
    let run = |domain: Domain, rec: &[ReceiverSpec]| {
        let mut s = s.clone();
        s.domain = domain;
        let mut sim = Simulation::build(&s, rec, 1e-3, PAR).unwrap();
        let dt = sim.dt_s();
        for n in 0..250 {
            let t = n as f64 * dt;
            sim.advance_window(
                &loads(1e4 * ricker(t, 20.0, 0.06, 0)),
                &loads(1e4 * ricker(t + dt, 20.0, 0.06, 0)),
                1,
            )
            .unwrap();
        }
        sim.traces().to_vec()
    };
    let half = run(Domain::Half, &rec);
    let full = run(Domain::Full, &recf);
    let (mut peak, mut diff) = (0.0f64, 0.0f64);
    let n = pts.len();
    for i in 0..n {
        let (a, b, m) = (&half[i], &full[i], &full[n + i]);
        for k in 0..a.vz.len() {
            peak = peak
                .max(b.vz[k].abs())
                .max(b.vx[k].abs())
                .max(b.vy[k].abs());
            diff = diff
                .max((a.vz[k] - b.vz[k]).abs())
                .max((a.vx[k] - b.vx[k]).abs())
                .max((a.vy[k] - b.vy[k]).abs());
            // mirror in the full domain: vx antisymmetric, vy, vz symmetric
            diff = diff
                .max((b.vx[k] + m.vx[k]).abs())
                .max((b.vz[k] - m.vz[k]).abs())
                .max((b.vy[k] - m.vy[k]).abs());
        }
    }
    println!("symmetry: max |half - full| / peak = {:.2e}", diff / peak);
    assert!(diff / peak < 1e-4);
}

/// Constant Q in a closed box (free surface, rigid sides and base): the
/// elastic energy (unrelaxed moduli) never grows after the source stops.
#[test]
fn energy_never_grows_with_constant_q() {
    let damping = DampingSpec {
        mechanisms: Some(3),
        ..constant_q(0.05, 2.0, 20.0, Some("full"))
    };
    let e = energy_run_damped(Lateral::Rigid, Bottom::Rigid, true, 1500, damping);
    assert_energy_falls("energy with constant Q (ratio 0.05, 2-20 Hz)", &e, 0.5);
}

/// The largest difference, over the record, between vz at y = +2 m and at
/// y = -2 m (and vx the same, vy opposite) under a point load at y = 0,
/// relative to the peak: zero by the mirror symmetry y -> -y of the ground,
/// the load and the domain (y from -5 to 5 m), whatever the boundary.
fn y_mirror_asymmetry(absorbing: crate::spec::Absorbing) -> f64 {
    let mut s = base(0.25, 400.0, 200.0, 2000.0, 20.0);
    set_box(&mut s, 4.0, 5.0, 4.0);
    s.pml_cells = 8;
    s.absorbing = absorbing;
    let rec = receivers_at("y", &[(1.0, 2.0, 0.0), (1.0, -2.0, 0.0)]);
    let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
    // 400 windows of one step each
    let t_end = 399.5 * sim.dt_s();
    run_load(
        &mut sim,
        point_load(),
        |t| 1e4 * ricker(t, 20.0, 0.06, 0),
        t_end,
    );
    let (a, b) = (&sim.traces()[0], &sim.traces()[1]);
    let (mut peak, mut diff) = (0.0f64, 0.0f64);
    for k in 0..a.vz.len() {
        peak = peak.max(a.vz[k].abs()).max(a.vx[k].abs());
        diff = diff
            .max((a.vz[k] - b.vz[k]).abs())
            .max((a.vx[k] - b.vx[k]).abs())
            .max((a.vy[k] + b.vy[k]).abs());
    }
    diff / peak
}

/// The PML keeps the mirror symmetry in y (its profile is the same
/// function of the distance into the layer at both faces, on integer and
/// half nodes).
#[test]
fn pml_keeps_the_mirror_symmetry_in_y() {
    let d = y_mirror_asymmetry(crate::spec::Absorbing::Pml);
    println!("PML: max |v(y) - mirror v(-y)| / peak = {d:.2e}");
    assert!(d < 1e-4, "asymmetry {d:.3e}");
}

/// The dashpot boundary does not (README, known limitations): its faces
/// scale the velocity nodes of the first and the last node row, and the
/// staggered vy node of the last row lies half a cell outside the domain
/// while that of the first lies half a cell inside.
#[test]
#[ignore = "known defect of the dashpot boundary: not symmetric between the two y faces"]
fn dashpot_keeps_the_mirror_symmetry_in_y() {
    let d = y_mirror_asymmetry(crate::spec::Absorbing::Dashpot);
    println!("dashpot: max |v(y) - mirror v(-y)| / peak = {d:.2e}");
    assert!(d < 1e-2, "asymmetry {d:.3e}");
}
