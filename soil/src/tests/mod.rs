//! Tests against independent answers (closed forms, physics). Each prints
//! its observed figures (`cargo test -- --nocapture`).

// The test harness starts the tests in the order of their names, and the
// FD engine against the layered one is the longest: its module's name puts
// it first, beside the other long runs rather than alone at the end.
mod against_layered;
pub(crate) mod blocks;
mod boundaries;
mod coarse;
mod input;
mod kernel;
mod lamb;
mod lts;
mod medium;
mod multirate;
mod plane;
mod pml_stability;
mod sources;

use crate::Parallelism;
use crate::spec::{Absorbing, Bottom, DampingSpec, Domain, Lateral, LayerSpec, SoilSpec};

/// How the tests' simulations run: on one thread each. `cargo test` already
/// runs one test per core, and a rayon pool per test on top of that puts
/// two spinning threads on each core, which made the small grids' thousands
/// of short parallel stages several times slower than one thread.
/// [`kernel::rayon_equals_sequential`] checks that both give the same bits.
pub(crate) const PAR: Parallelism = Parallelism::Sequential;

pub(crate) fn layer_v(t: f64, vp: f64, vs: f64, rho: f64) -> LayerSpec {
    LayerSpec {
        thickness_m: t,
        vp_m_s: Some(vp),
        vs_m_s: Some(vs),
        density_kg_m3: rho,
        ..Default::default()
    }
}

pub(crate) fn layer_e(t: f64, e: f64, nu: f64, rho: f64) -> LayerSpec {
    LayerSpec {
        thickness_m: t,
        e_mpa: Some(e),
        poisson: Some(nu),
        density_kg_m3: rho,
        ..Default::default()
    }
}

/// A homogeneous half-space spec.
pub(crate) fn base(h: f64, vp: f64, vs: f64, rho: f64, f_max: f64) -> SoilSpec {
    SoilSpec {
        engine: Default::default(),
        h_m: h,
        order: 4,
        domain: Domain::Half,
        x_extent_m: 10.0,
        y_min_m: -10.0,
        y_max_m: 10.0,
        depth_m: 10.0,
        f_max_hz: f_max,
        cfl_safety: 0.9,
        bottom: Bottom::Absorbing,
        absorbing: Absorbing::Pml,
        lateral: Lateral::Absorbing,
        periodic_x: false,
        periodic_y: false,
        pml_cells: 12,
        pml_reflection: 1e-3,
        pml_f0_hz: None,
        pml_multiaxial_ratio: 0.1,
        damping: DampingSpec::default(),
        // the reference grid: tests of blocks or local steps ask for them
        grid: crate::spec::GridSpec::uniform(),
        layers: vec![layer_v(1.0, vp, vs, rho)],
        pavement: None,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
        output_interval_s: 1e-9,
        allow_under_resolved: false,
        blowup_check_steps: 50,
        blowup_velocity_m_s: 1e6,
    }
}

/// Ricker wavelet and its derivatives: n-th time derivative of
/// (1 - 2u^2) exp(-u^2), u = pi f0 (t - t0).
pub(crate) fn ricker(t: f64, f0: f64, t0: f64, n: u32) -> f64 {
    let a = std::f64::consts::PI * f0;
    let u = a * (t - t0);
    let e = (-u * u).exp();
    let u2 = u * u;
    match n {
        0 => (1.0 - 2.0 * u2) * e,
        1 => a * (4.0 * u2 * u - 6.0 * u) * e,
        2 => a * a * (-8.0 * u2 * u2 + 24.0 * u2 - 6.0) * e,
        3 => a * a * a * (16.0 * u2 * u2 * u - 80.0 * u2 * u + 60.0 * u) * e,
        _ => unreachable!(),
    }
}

/// Run with one load whose force follows `f(t)` (N) sampled at t_n.
pub(crate) fn run_load(
    sim: &mut crate::Simulation,
    load: crate::WheelLoad,
    f: impl Fn(f64) -> f64,
    t_end: f64,
) {
    let dt = sim.dt_s();
    let n = (t_end / dt).ceil() as usize;
    for s in 0..n {
        let t = s as f64 * dt;
        let a = crate::WheelLoad {
            force_n: f(t),
            ..load
        };
        let b = crate::WheelLoad {
            force_n: f(t + dt),
            ..load
        };
        sim.advance_window(&[a], &[b], 1).expect("no blow-up");
    }
}

/// Peak with parabolic refinement around index i: (time, value).
pub(crate) fn parabolic(t: &[f64], y: &[f64], i: usize) -> (f64, f64) {
    if i == 0 || i + 1 >= y.len() {
        return (t[i], y[i]);
    }
    let (a, b, c) = (y[i - 1], y[i], y[i + 1]);
    let den = a - 2.0 * b + c;
    if den == 0.0 {
        return (t[i], b);
    }
    let p = 0.5 * (a - c) / den;
    let dt = t[i + 1] - t[i];
    (t[i] + p * dt, b - 0.25 * (a - c) * p)
}
