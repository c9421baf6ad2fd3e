//! Lamb's problem (Pekeris 1955, nu = 0.25) and the Rayleigh speed.

use super::{PAR, base, parabolic, point_load, ricker, run_load, set_box, surface_line};
use crate::{Simulation, WheelLoad};

const SQ3: f64 = 1.732_050_807_568_877_2;

fn consts() -> (f64, f64, f64, f64, f64) {
    let g2 = (3.0 + SQ3) / 4.0;
    let a = (3.0 * SQ3 + 5.0).sqrt();
    let b = (3.0 * SQ3 - 5.0).sqrt();
    let c = (3.0 - SQ3) / 4.0;
    (g2.sqrt(), g2, a, b, c)
}

/// Pekeris' step response w pi mu r / P (positive along the force).
fn pekeris(tau: f64) -> f64 {
    let (g, g2, a, b, c) = consts();
    let tp = 1.0 / SQ3;
    if tau < tp {
        0.0
    } else if tau < 1.0 {
        (6.0 - a / (g2 - tau * tau).sqrt() + b / (tau * tau - c).sqrt()
            - SQ3 / (tau * tau - 0.25).sqrt())
            / 32.0
    } else if tau < g {
        (6.0 - a / (g2 - tau * tau).sqrt()) / 16.0
    } else {
        3.0 / 8.0
    }
}

/// Closed-form antiderivative G(tau) = integral_0^tau pekeris.
fn pekeris_int(tau: f64) -> f64 {
    let (g, _g2, a, b, c) = consts();
    let tp = 1.0 / SQ3;
    let p1 = |t: f64| {
        (6.0 * t - a * (t / g).asin() + b * (t / c.sqrt()).acosh() - SQ3 * (2.0 * t).acosh()) / 32.0
    };
    let p2 = |t: f64| (6.0 * t - a * (t / g).min(1.0).asin()) / 16.0;
    if tau <= tp {
        0.0
    } else if tau <= 1.0 {
        p1(tau) - p1(tp)
    } else {
        let g1 = p1(1.0) - p1(tp);
        if tau <= g {
            g1 + p2(tau) - p2(1.0)
        } else {
            g1 + p2(g) - p2(1.0) + 3.0 / 8.0 * (tau - g)
        }
    }
}

#[test]
fn pekeris_table_check_values() {
    // physics.md check values
    for (tau, want) in [(0.7, -0.00958), (0.9, -0.0285), (1.05, -0.328)] {
        let got = pekeris(tau);
        assert!(
            (got - want).abs() < 0.005 * want.abs() + 2e-5,
            "tau {tau}: {got} vs {want}"
        );
    }
    assert!(pekeris(1.0 / SQ3 + 1e-12).abs() < 1e-5);
    let (l, r) = (pekeris(1.0 - 1e-9), pekeris(1.0 + 1e-9));
    assert!(
        (l - -0.0915).abs() < 3e-4 && (r - -0.0915).abs() < 3e-4,
        "{l} {r}"
    );
    // second source: static limit = Boussinesq P (1 - nu) / (2 pi mu r) -> 3/8
    assert!((pekeris(2.0) - 0.75 / 2.0).abs() < 1e-15);
    // antiderivative against fine quadrature (away from the singularity)
    let n = 200_000;
    let (t0, t1) = (1.0 / SQ3, 1.08);
    let mut s = 0.0;
    for i in 0..n {
        let t = t0 + (i as f64 + 0.5) * (t1 - t0) / n as f64;
        s += pekeris(t) * (t1 - t0) / n as f64;
    }
    let g = pekeris_int(t1);
    assert!(
        (s - g).abs() < 1e-4 * g.abs().max(1e-3),
        "G {g} vs quadrature {s}"
    );
}

/// Analytic vertical surface velocity (z up) at distance r for a force
/// P0 ricker(t) pushing down: v_down = U * P0 ricker''' with U(t) =
/// G(vs t / r) / (pi mu vs).
fn lamb_vz_up(t: f64, r: f64, vs: f64, mu: f64, p0: f64, f0: f64, t0: f64) -> f64 {
    let n = 4000;
    let dt = t / n as f64;
    let mut s = 0.0;
    for i in 0..=n {
        let tp = i as f64 * dt;
        let w = if i == 0 || i == n { 0.5 } else { 1.0 };
        let u = pekeris_int(vs * (t - tp) / r) / (std::f64::consts::PI * mu * vs);
        s += w * u * ricker(tp, f0, t0, 3);
    }
    -p0 * s * dt
}

struct LambRun {
    h: f64,
    misfit: Vec<f64>,
    /// Steps of the deeper block per step of the top block.
    lower_substeps: usize,
}

fn lamb_run(h: f64) -> LambRun {
    lamb_run_on(h, None)
}

/// [`lamb_run`] with, if `block_top_m`, a block twice as coarse from that
/// depth down (the same homogeneous ground: the interface is numerical
/// only).
fn lamb_run_on(h: f64, block_top_m: Option<f64>) -> LambRun {
    let (vs, rho, f0) = (200.0, 2000.0, 10.0);
    let vp = vs * SQ3;
    let mut spec = base(h, vp, vs, rho, 20.0);
    if let Some(top_m) = block_top_m {
        // one step for all: the spatial interface alone
        spec.grid = super::blocks::blocks(&[(top_m, 2)]);
    }
    set_box(&mut spec, 55.0, 25.0, 25.0);
    let rs = [30.0, 40.0, 50.0];
    let rec = surface_line("r", &rs);
    let mut sim = Simulation::build(&spec, &rec, 1e-3, PAR).unwrap();
    let lower_substeps = sim.plan().lower_substeps;
    let t0 = 1.2 / f0;
    let p0 = 1e6;
    let t_end = 0.5;
    run_load(&mut sim, point_load(), |t| p0 * ricker(t, f0, t0, 0), t_end);
    let mu = rho * vs * vs;
    let mut misfit = vec![];
    for (k, &r) in rs.iter().enumerate() {
        let tr = &sim.traces()[k];
        let (mut num, mut den) = (0.0, 0.0);
        for (i, &t) in tr.time_s.iter().enumerate() {
            if t > t_end {
                break;
            }
            let a = lamb_vz_up(t, r, vs, mu, p0, f0, t0);
            num += (tr.vz[i] - a).powi(2);
            den += a * a;
        }
        misfit.push((num / den).sqrt());
    }
    println!(
        "Lamb h = {h} m ({} pts per lambda_s at f0): rms misfit at r = 30, 40, 50 m: {:?}",
        vs / (f0 * h),
        misfit
    );
    LambRun {
        h,
        misfit,
        lower_substeps,
    }
}

#[test]
fn lamb_pekeris_convergence() {
    let coarse = lamb_run(1.25);
    let fine = lamb_run(0.625);
    for (c, f) in coarse.misfit.iter().zip(&fine.misfit) {
        println!(
            "observed order {:.2} (h {} -> {})",
            (c / f).log2(),
            coarse.h,
            fine.h
        );
        assert!(f < c, "misfit must fall when h is halved: {c} -> {f}");
        assert!(*f < 0.05, "finest-grid misfit {f} >= 5%");
    }
    // The fine grid with a block of twice its spacing from 10 m down: the
    // body waves cross the interface on their way down and back, the
    // Rayleigh wave (wavelength about 18 m at 10 Hz) reaches through it.
    // Its misfit against Pekeris is no worse than the uniform grid's (to a
    // tenth of it: the interface's own echo is below 0.5 %).
    let blocks = lamb_run_on(fine.h, Some(10.0));
    // The same block at its own step, three per step of the top block
    // (forced: on this ground it could take the top block's), the
    // interface of both kinds.
    crate::model::FORCED_LOWER_SUBSTEPS.set(3);
    let own = lamb_run_on(fine.h, Some(10.0));
    crate::model::FORCED_LOWER_SUBSTEPS.set(0);
    assert_eq!((blocks.lower_substeps, own.lower_substeps), (1, 3));
    for (run, what) in [(&blocks, "one step"), (&own, "its own step")] {
        for (b, f) in run.misfit.iter().zip(&fine.misfit) {
            assert!(
                *b <= 1.1 * f,
                "a block interface at 10 m, the block at {what}: misfit {b} against the uniform grid's {f}"
            );
        }
    }
}

#[test]
fn rayleigh_speed_and_ellipticity_from_line_load() {
    // plane strain: line load along y (periodic y), half domain in x
    let (vs, rho, f0, h) = (200.0, 2000.0, 10.0, 0.625);
    let mut spec = base(h, vs * SQ3, vs, rho, 20.0);
    spec.x_extent_m = 110.0;
    spec.periodic_y = true;
    spec.y_min_m = 0.0;
    spec.y_max_m = 4.0 * h;
    spec.depth_m = 40.0;
    spec.footprint_y_m = 4.0 * h;
    let (r1, r2) = (40.0, 90.0);
    let rec = surface_line("", &[r1, r2]);
    let mut sim = Simulation::build(&spec, &rec, 1e-3, PAR).unwrap();
    let t0 = 1.2 / f0;
    let load = WheelLoad {
        y_m: 2.0 * h,
        footprint_y_m: 4.0 * h,
        ..point_load()
    };
    run_load(&mut sim, load, |t| 1e6 * ricker(t, f0, t0, 0), 0.85);
    let (a, b) = (&sim.traces()[0], &sim.traces()[1]);
    // The horizontal component: a plane Rayleigh wave's vx is the Hilbert
    // transform of its vz scaled by the ellipticity (0.6812 for nu = 0.25),
    // so the RMS ratio over the record is the ellipticity (the P and S
    // arrivals of a surface load carry little energy at the surface).
    for tr in [a, b] {
        let ex: f64 = tr.vx.iter().map(|v| v * v).sum();
        let ez: f64 = tr.vz.iter().map(|v| v * v).sum();
        let hv = (ex / ez).sqrt();
        println!(
            "x = {} m: RMS vx / vz = {hv:.4} (Rayleigh ellipticity 0.6812)",
            tr.x_m
        );
        assert!((hv / 0.6812 - 1.0).abs() < 0.06, "H/V {hv} at {} m", tr.x_m);
    }
    let dt = a.time_s[1] - a.time_s[0];
    let n = a.vz.len();
    let max_lag = n / 2;
    let cc: Vec<f64> = (0..max_lag)
        .map(|l| (0..n - l).map(|i| a.vz[i] * b.vz[i + l]).sum())
        .collect();
    let (mut best, mut bi) = (f64::MIN, 0);
    for (i, &c) in cc.iter().enumerate() {
        if c > best {
            (best, bi) = (c, i);
        }
    }
    let lags: Vec<f64> = (0..max_lag).map(|l| l as f64 * dt).collect();
    let (lag, _) = parabolic(&lags, &cc, bi);
    let c = (r2 - r1) / lag;
    // root of the Rayleigh cubic, nu = 0.25
    let eta2: f64 = 1.0 / 3.0;
    let mut xi = 0.8;
    for _ in 0..100 {
        let f = xi * xi * xi - 8.0 * xi * xi + 8.0 * (3.0 - 2.0 * eta2) * xi - 16.0 * (1.0 - eta2);
        let df = 3.0 * xi * xi - 16.0 * xi + 8.0 * (3.0 - 2.0 * eta2);
        xi -= f / df;
    }
    let cr = xi.sqrt() * vs;
    assert!((xi.sqrt() - 0.919402).abs() < 1e-5);
    let err = (c - cr) / cr;
    println!(
        "Rayleigh speed: measured {c:.3} m/s, theory {cr:.3} m/s (0.9194 vs), error {:.3}%",
        100.0 * err
    );
    assert!(err.abs() < 0.01);
}
