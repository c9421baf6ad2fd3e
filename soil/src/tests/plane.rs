//! Laterally uniform columns (periodic x and y): plane P wave, interface
//! reflection, Rayleigh damping.

use super::{base, constant_q, layer_v, parabolic, periodic_column, rayleigh, ricker, run_load};
use crate::spec::{Absorbing, Bottom, DampingSpec, SoilSpec};
use crate::{Parallelism, ReceiverSpec, Simulation, WheelLoad};

/// A column of 2 x 4 cells of the homogeneous ground.
fn column(h: f64, vp: f64, vs: f64, rho: f64, depth: f64, f_max: f64) -> SoilSpec {
    periodic_column(base(h, vp, vs, rho, f_max), 2.0, depth)
}

/// The load over the whole top of a column of spacing `h` ([`column`]); its
/// force is given by [`run_load`].
pub(super) fn uniform_load(h: f64) -> WheelLoad {
    WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.0,
        y_m: 2.0 * h,
        force_n: 0.0,
        footprint_x_m: 4.0 * h,
        footprint_y_m: 4.0 * h,
    }
}

fn window(tr: &crate::Trace, a: f64, b: f64) -> Vec<(f64, f64)> {
    tr.time_s
        .iter()
        .zip(&tr.vz)
        .filter(|(t, _)| **t >= a && **t <= b)
        .map(|(t, v)| (*t, *v))
        .collect()
}

/// Step traction q: returns (plateau error, reflected fraction).
fn p_wave(absorbing: Absorbing) -> (f64, f64) {
    let (h, vp, vs, rho) = (0.25, 400.0, 200.0, 2000.0);
    let mut spec = column(h, vp, vs, rho, 40.0, 40.0);
    spec.absorbing = absorbing;
    let d = 5.0;
    let rec = [ReceiverSpec {
        name: "d5".into(),
        x_m: 0.0,
        y_m: 0.0,
        depth_m: d,
    }];
    let mut sim = Simulation::build(&spec, &rec, 1e-3, Parallelism::Sequential).unwrap();
    let q = 1e4; // Pa
    let area = (4.0 * h) * (4.0 * h);
    let tr_rise = 0.02;
    let ramp = move |t: f64| {
        if t < tr_rise {
            0.5 * (1.0 - (std::f64::consts::PI * t / tr_rise).cos())
        } else {
            1.0
        }
    };
    run_load(&mut sim, uniform_load(h), |t| q * area * ramp(t), 0.215);
    let tr = &sim.traces()[0];
    // pushing down: z-up velocity is -q / (rho vp)
    let expect = -q / (rho * vp);
    let plat = window(tr, 0.045, 0.18);
    let mean = plat.iter().map(|p| p.1).sum::<f64>() / plat.len() as f64;
    // reflection from the base (40 m) reaches 5 m at 0.1875 s; the free
    // surface echo of it returns at 0.2125 s
    let refl = window(tr, 0.183, 0.21)
        .iter()
        .map(|p| (p.1 - mean).abs())
        .fold(0.0, f64::max)
        / mean.abs();
    ((mean - expect) / expect, refl)
}

#[test]
fn plane_p_wave_step_traction_and_base_absorption() {
    let (err, refl) = p_wave(Absorbing::Pml);
    let (err_d, refl_d) = p_wave(Absorbing::Dashpot);
    println!(
        "plane P wave: v behind front error {:.4}% (PML run), {:.4}% (dashpot run)",
        100.0 * err,
        100.0 * err_d
    );
    println!(
        "base reflection: PML {:.3}%, Lysmer dashpot {:.3}%",
        100.0 * refl,
        100.0 * refl_d
    );
    assert!(err.abs() < 0.01);
    assert!(refl < 0.02);
}

#[test]
fn interface_normal_incidence_reflection() {
    let h = 0.25;
    let (vp1, vs1, r1) = (400.0, 200.0, 1800.0);
    let (vp2, vs2, r2) = (800.0, 400.0, 2000.0);
    let mut spec = column(h, vp1, vs1, r1, 80.0, 50.0);
    spec.layers = vec![layer_v(50.0, vp1, vs1, r1), layer_v(30.0, vp2, vs2, r2)];
    let rec = [ReceiverSpec {
        name: "d25".into(),
        x_m: 0.0,
        y_m: 0.0,
        depth_m: 25.0,
    }];
    let mut sim = Simulation::build(&spec, &rec, 1e-3, Parallelism::Sequential).unwrap();
    let (f0, t0) = (25.0, 0.048);
    run_load(
        &mut sim,
        uniform_load(h),
        |t| 1e4 * ricker(t, f0, t0, 0),
        0.3,
    );
    let tr = &sim.traces()[0];
    let peak = |a: f64, b: f64| {
        window(tr, a, b)
            .into_iter()
            .fold(
                (0.0f64, 0.0f64),
                |m, p| if p.1.abs() > m.1.abs() { p } else { m },
            )
            .1
    };
    let inc = peak(0.0, 0.17);
    let rfl = peak(0.18, 0.29);
    // velocity reflection coefficient (Z1 - Z2)/(Z1 + Z2) = -(Z2 - Z1)/(Z2 + Z1);
    // the upgoing reflected wave has its z-up velocity of the same sign
    // convention, so the measured ratio is directly comparable
    let (z1, z2) = (r1 * vp1, r2 * vp2);
    let r_exp = (z1 - z2) / (z1 + z2);
    let r_meas = rfl / inc;
    let err = (r_meas - r_exp) / r_exp;
    println!(
        "interface: R measured {r_meas:.5}, (Z1-Z2)/(Z1+Z2) = {r_exp:.5} [= -(Z2-Z1)/(Z2+Z1)], error {:.3}%",
        100.0 * err
    );
    assert!(err.abs() < 0.02);
}

/// Free decay of column mode n (1 or 2) with a rigid base; returns the
/// measured damping ratio and frequency.
fn decay(mode: u32, xi: f64, f1: f64, f2: f64) -> (f64, f64) {
    decay_with(mode, rayleigh(xi, f1, f2), 0.0)
}

/// Free decay of column mode n with `damping`; peaks below `min_rel` of the
/// first one are left out of the fit (a slowly relaxing offset, the
/// non-oscillating part of a viscoelastic solution, would bias them).
fn decay_with(mode: u32, damping: DampingSpec, min_rel: f64) -> (f64, f64) {
    let (h, vp, vs, rho) = (0.25, 400.0, 200.0, 2000.0);
    let mut spec = column(h, vp, vs, rho, 20.0, 40.0);
    spec.bottom = Bottom::Rigid;
    spec.damping = damping;
    let rec = [ReceiverSpec {
        name: "s".into(),
        x_m: 0.0,
        y_m: 0.0,
        depth_m: 0.0,
    }];
    let mut sim = Simulation::build(&spec, &rec, 1e-3, Parallelism::Sequential).unwrap();
    // vz = 0 at the rigid row: depth (n_z + 1/2) h
    let hh = (spec.depth_m / h + 0.5) * h;
    let k = (2 * mode - 1) as f64 * std::f64::consts::PI / (2.0 * hh);
    sim.set_vz_profile(|z| 1e-3 * (k * z).cos());
    let steps = (1.2 / sim.dt_s()) as usize;
    for _ in 0..steps {
        sim.step_with(&[]).unwrap();
    }
    let tr = &sim.traces()[0];
    let mut pk = vec![];
    for i in 1..tr.vz.len() - 1 {
        if tr.vz[i] > tr.vz[i - 1] && tr.vz[i] >= tr.vz[i + 1] && tr.vz[i] > 0.0 {
            pk.push(parabolic(&tr.time_s, &tr.vz, i));
        }
    }
    let first = pk[0].1;
    pk.retain(|p| p.1 >= min_rel * first);
    let n = pk.len() as f64;
    let (st, sl) = (
        pk.iter().map(|p| p.0).sum::<f64>() / n,
        pk.iter().map(|p| p.1.ln()).sum::<f64>() / n,
    );
    let slope = pk.iter().map(|p| (p.0 - st) * (p.1.ln() - sl)).sum::<f64>()
        / pk.iter().map(|p| (p.0 - st).powi(2)).sum::<f64>();
    let period = (pk[pk.len() - 1].0 - pk[0].0) / (n - 1.0);
    let wd = 2.0 * std::f64::consts::PI / period;
    let r = -slope / wd;
    let xi_m = r / (1.0 + r * r).sqrt();
    (xi_m, 1.0 / period / (1.0 - xi_m * xi_m).sqrt())
}

#[test]
fn rayleigh_damping_free_decay_at_both_frequencies() {
    let xi = 0.05;
    let hh = 20.0 + 0.125;
    let (f1, f2) = (400.0 / (4.0 * hh), 3.0 * 400.0 / (4.0 * hh));
    for (mode, f) in [(1, f1), (2, f2)] {
        let (xm, fm) = decay(mode, xi, f1, f2);
        let err = (xm - xi) / xi;
        println!(
            "damping: mode {mode} at {fm:.3} Hz (target {f:.3} Hz): ratio {xm:.5} vs {xi} requested, error {:.2}%",
            100.0 * err
        );
        assert!(err.abs() < 0.10);
    }
}

/// Constant Q: the free decay of the laterally uniform column modes 1, 2, 3
/// (4.97, 14.9, 24.8 Hz, inside the band 4-32 Hz) gives the requested
/// damping ratio (measured 1/(2Q) from the logarithmic decrement).
#[test]
fn constant_q_free_decay_at_three_frequencies() {
    let xi = 0.05;
    let hh = 20.0 + 0.125;
    let damping = DampingSpec {
        mechanisms: Some(3),
        ..constant_q(xi, 4.0, 32.0, Some("full"))
    };
    for mode in [1, 2, 3] {
        let f = (2 * mode - 1) as f64 * 400.0 / (4.0 * hh);
        let (xm, fm) = decay_with(mode, damping.clone(), 0.02);
        let err = (xm - xi) / xi;
        println!(
            "constant Q: mode {mode} at {fm:.3} Hz (elastic {f:.3} Hz): ratio {xm:.5} vs {xi} requested (Q {:.2} vs {:.1}), error {:.2}%",
            0.5 / xm,
            0.5 / xi,
            100.0 * err
        );
        assert!(err.abs() < 0.10);
        // phase speed held at the band centre: the mode frequencies move by
        // the dispersion of a constant-Q medium only, ln(f / fc) / (pi Q)
        let fc = (4.0f64 * 32.0).sqrt();
        let disp = (f / fc).ln() / (std::f64::consts::PI * 0.5 / xi);
        println!(
            "  frequency shift {:.2}% (constant-Q dispersion {:.2}%)",
            100.0 * (fm / f - 1.0),
            100.0 * disp
        );
        assert!((fm / f - 1.0 - disp).abs() < 0.01);
    }
}
