//! Tests against independent answers (closed forms, physics). Each prints
//! its observed figures (`cargo test -- --nocapture`).

// The validation ground (physics.md section 5) as TOML, written once for
// the tests that read it as a `[soil]` table (`input::EXAMPLE`) and those
// that lay it out as horizontal layers (`against_layered`). Macros, so
// that `concat!` can build constant tables from them.

/// The subgrade's five layers as `[[layer]]` tables, from the surface down
/// (the last is the half-space).
macro_rules! subgrade_toml {
    () => {
        r#"
[[layer]]
name = "loam 1"
thickness_m = 0.5
e_mpa = 57.0
poisson = 0.33
density_kg_m3 = 1900.0
[[layer]]
name = "loam 2"
thickness_m = 0.5
e_mpa = 133.0
poisson = 0.33
density_kg_m3 = 1900.0
[[layer]]
name = "loam 3"
thickness_m = 1.5
e_mpa = 223.0
poisson = 0.33
density_kg_m3 = 1900.0
[[layer]]
name = "layer 4"
thickness_m = 6.0
e_mpa = 322.0
poisson = 0.47
density_kg_m3 = 2000.0
[[layer]]
name = "layer 5"
thickness_m = 1.0
e_mpa = 1288.0
poisson = 0.47
density_kg_m3 = 2000.0
"#
    };
}

/// The pavement's three layers, from the top down, as tables of the array
/// `$table` (`"pavement.layer"` under `[pavement]`, or `"layer"`).
macro_rules! pavement_toml {
    ($table:literal) => {
        concat!(
            "\n[[",
            $table,
            "]]",
            r#"
name = "asphalt"
thickness_m = 0.15
e_mpa = 9150.0
poisson = 0.33
density_kg_m3 = 2100.0
"#,
            "[[",
            $table,
            "]]",
            r#"
name = "crushed stone"
thickness_m = 0.20
e_mpa = 500.0
poisson = 0.45
density_kg_m3 = 2000.0
"#,
            "[[",
            $table,
            "]]",
            r#"
name = "crushed concrete"
thickness_m = 0.25
e_mpa = 200.0
poisson = 0.45
density_kg_m3 = 1800.0
"#
        )
    };
}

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
mod slabs;
mod sources;

use crate::spec::{Absorbing, Bottom, DampingKind, DampingSpec, Domain, Lateral, SoilSpec};
use crate::{Parallelism, ReceiverSpec, WheelLoad};

/// A layer given by its wave speeds (the benchmark's layer).
pub(crate) use crate::bench::layer as layer_v;

/// How the tests' simulations run: on one thread each. `cargo test` already
/// runs one test per core, and a rayon pool per test on top of that puts
/// two spinning threads on each core, which made the small grids' thousands
/// of short parallel stages several times slower than one thread.
/// [`kernel::rayon_equals_sequential`] checks that both give the same bits.
pub(crate) const PAR: Parallelism = Parallelism::Sequential;

pub(crate) fn layer_e(t: f64, e: f64, nu: f64, rho: f64) -> crate::spec::LayerSpec {
    crate::spec::LayerSpec {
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

/// The box of `s`: x to `x_extent_m` from the road centre, y within
/// +-`y_half_m`, down to `depth_m`.
pub(crate) fn set_box(s: &mut SoilSpec, x_extent_m: f64, y_half_m: f64, depth_m: f64) {
    s.x_extent_m = x_extent_m;
    s.y_min_m = -y_half_m;
    s.y_max_m = y_half_m;
    s.depth_m = depth_m;
}

/// The ground of `s` as a laterally periodic column `depth_m` deep (plane
/// waves travelling in depth): `n` cells along x, `2 n` along y, the load's
/// footprint the whole top.
pub(crate) fn periodic_column(mut s: SoilSpec, n: f64, depth_m: f64) -> SoilSpec {
    let h = s.h_m;
    s.domain = Domain::Full;
    s.periodic_x = true;
    s.periodic_y = true;
    s.x_extent_m = n * h;
    s.y_min_m = 0.0;
    s.y_max_m = 2.0 * n * h;
    s.depth_m = depth_m;
    s.footprint_x_m = 2.0 * n * h;
    s.footprint_y_m = 2.0 * n * h;
    s
}

/// Rayleigh damping of `ratio` at `f1_hz` and `f2_hz`.
pub(crate) fn rayleigh(ratio: f64, f1_hz: f64, f2_hz: f64) -> DampingSpec {
    DampingSpec {
        kind: DampingKind::Rayleigh,
        ratio: Some(ratio),
        f1_hz: Some(f1_hz),
        f2_hz: Some(f2_hz),
        mechanisms: None,
        memory: None,
    }
}

/// Constant Q of `ratio` over `f1_hz..f2_hz`, the default mechanisms, the
/// memory variables `memory` (None: the default).
pub(crate) fn constant_q(ratio: f64, f1_hz: f64, f2_hz: f64, memory: Option<&str>) -> DampingSpec {
    DampingSpec {
        kind: DampingKind::ConstantQ,
        ratio: Some(ratio),
        f1_hz: Some(f1_hz),
        f2_hz: Some(f2_hz),
        mechanisms: None,
        memory: memory.map(str::to_string),
    }
}

/// Surface receivers on the line y = 0 at x = each of `xs`, each named
/// `prefix` and its x.
pub(crate) fn surface_line(prefix: &str, xs: &[f64]) -> Vec<ReceiverSpec> {
    xs.iter()
        .map(|&x| ReceiverSpec {
            name: format!("{prefix}{x}"),
            x_m: x,
            y_m: 0.0,
            depth_m: 0.0,
        })
        .collect()
}

/// Receivers at the points (x, y, depth), each named `prefix` and its
/// index.
pub(crate) fn receivers_at(prefix: &str, points: &[(f64, f64, f64)]) -> Vec<ReceiverSpec> {
    points
        .iter()
        .enumerate()
        .map(|(i, &(x, y, d))| ReceiverSpec {
            name: format!("{prefix}{i}"),
            x_m: x,
            y_m: y,
            depth_m: d,
        })
        .collect()
}

/// A point force (no footprint) at the origin; [`run_load`] gives it its
/// force.
pub(crate) fn point_load() -> WheelLoad {
    WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.0,
        y_m: 0.0,
        force_n: 0.0,
        footprint_x_m: 0.0,
        footprint_y_m: 0.0,
    }
}

/// A wheel of the 0.3 m x 0.3 m footprint at (`x_m`, `y_m`) pushing down
/// with `force_n`.
pub(crate) fn wheel(x_m: f64, y_m: f64, force_n: f64) -> WheelLoad {
    WheelLoad {
        wheel: crate::WheelId::default(),
        x_m,
        y_m,
        force_n,
        footprint_x_m: 0.3,
        footprint_y_m: 0.3,
    }
}

/// The energy `e` (J, one sample a step after the source stopped) never
/// grows by more than 1e-6 of its first sample in a step, and ends below
/// `end_below` times it; `what` names the run in the printed figures.
pub(crate) fn assert_energy_falls(what: &str, e: &[f64], end_below: f64) {
    let mut worst = 0.0f64;
    for w in e.windows(2) {
        worst = worst.max((w[1] - w[0]) / e[0]);
    }
    println!(
        "{what}: from {:.4e} J to {:.4e} J over {} steps, largest step-to-step increase {:.2e} of the initial",
        e[0],
        e[e.len() - 1],
        e.len(),
        worst
    );
    assert!(worst <= 1e-6, "energy grew by {worst}");
    assert!(e[e.len() - 1] < end_below * e[0]);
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
