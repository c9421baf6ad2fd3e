//! The finite-difference engine against the thin-layer (layered) engine on
//! the same ground: the check that matters for the FD engine.
//!
//! The validation ground (physics.md section 5) with the pavement spread
//! over the whole surface: the three pavement layers (asphalt 0.15 m,
//! crushed stone 0.20 m, crushed concrete 0.25 m) on top of the five
//! subgrade layers, horizontal in both engines (FD: the pavement layers are
//! the first `[[soil.layer]]`, no `[soil.pavement]` block). One vertical
//! load history (a synthetic dynamic axle load: static part, 2 Hz body mode,
//! 11 Hz axle hop, a hump pulse with the axle ringing after it, switched on
//! and off smoothly) moves at 30 km/h along the road centre line x = 0 (so
//! the FD half domain holds it exactly); receivers at x = 8 m and 16 m
//! beside the middle of the path. Compared: vz, PPV within 10% and the
//! relative RMS of the difference over the whole record within 20%.
//!
//! Both engines see the same sampled history (samples every `DT` s: the FD
//! engine through one coupling window per sample, the force and position
//! interpolated linearly inside it; the layered engine through
//! `WheelHistory` at the same `DT`), the same footprint (the FD engine's
//! `footprint_x_m` x `footprint_y_m` uniform pressure; the layered engine
//! takes it as 3 x 3 point loads at the midpoints of the footprint's
//! ninths), the same damping (3% everywhere, see [`thin_layer_options`]) and
//! the same band limit (the layered engine's cosine taper over [0.8, 1]
//! f_max, applied to the FD trace too).
//!
//! Two grids: the validation grid (h = 0.25 m, 40 Hz, the validation
//! scenario's domain; `#[ignore]`, about 25 minutes on 2 cores) and a coarse
//! one run in CI (h = 0.5 m, 20 Hz, the same points per wavelength, a
//! smaller domain). Same tolerances for both. Measured 2026-12-14 (with the
//! multiaxial CPML, `soil.pml_multiaxial_ratio` 0.1):
//!
//! * validation grid: PPV FD/layered 1.056 at 8 m and 1.005 at 16 m,
//!   relative RMS of the difference 7.5% and 8.0%; peaks at the same
//!   instants within 2 ms; FD 1442 s, layered 1.0 s.
//! * coarse grid: PPV FD/layered 1.046 at 8 m and 1.049 at 16 m, relative
//!   RMS 10.0% and 17.4%; with the Backus average (2026-12-16) 1.041 and
//!   1.034, 7.2% and 11.2%; on the shorter CI domain of 2026-12-16 (y +-9
//!   m, the load over +-7 m instead of +-12 and +-10) 1.033 and 1.051,
//!   6.8% and 11.8%. (The validation grid was not re-run with the Backus
//!   average.)
//!
//! # The horizontal component (vx)
//!
//! On the homogeneous half-space (loam 3, PML) PPV vx FD/layered is 1.011
//! at 8 m and 0.994 at 16 m (coarse grid, 2026-12-14; 1.014 and 0.995 on
//! the shorter CI domain), checked in CI by
//! `fd_matches_layered_horizontally_on_a_homogeneous_half_space`; the FD
//! Rayleigh wave's H/V on a homogeneous half-space is the ellipticity within
//! 5% (`soil/src/tests/lamb.rs`), and the layered engine's radial static
//! limit is Boussinesq's (`layered/halfspace.rs`).
//!
//! On the validation ground the FD vx was 2.618 and 2.197 times the layered
//! one (coarse grid, 2026-12-14; the subgrade alone 1.250 and 1.151) while
//! vz agreed. The cause was the FD engine's effective medium: an isotropic
//! harmonic mean of mu and lambda + 2 mu in each cell, right across
//! horizontal layers (C33, C44) but far too soft along them (C11, C66: the
//! 0.15 m asphalt in a cell over crushed stone had a harmonic mu of about
//! 400 MPa against an arithmetic 2100 MPa), so the thin stiff asphalt did
//! not hold the surface's horizontal motion. Since 2026-12-16 cut cells take
//! Backus' layered average (`crate::medium`), and the coarse grid gives vx
//! FD/layered 0.853 at 8 m and 0.985 at 16 m (vz 1.041 and 1.034, relative
//! RMS 7.2% and 11.2%, against 10.0% and 17.4% before; on the shorter CI
//! domain vx 0.883 and 0.942);
//! `fd_matches_layered_on_the_coarse_grid` now checks vx within 20% too.
//! The 8 m vx is 0.004 mm/s, a twentieth of vz there: the grid's 0.5 m
//! cells hold the 0.15 m asphalt only as an average.
//!
//! The multiaxial damping acts on the velocities only: on the stresses too
//! (an earlier variant) the layer creeps under the static part of the load
//! like a Maxwell body: the coarse grid's relative RMS rose to 16.1% and
//! 22.8%, the validation grid's to 14.3% and 16.9%.
//!
//! Before the multiaxial damping the validation-grid FD run blew up at
//! t = 0.645 s in the corner of the x and y PMLs under the stiff asphalt
//! layer (the classical CPML's growing modes; `soil/src/tests/pml_stability.rs`
//! reproduces them on a small grid).
//!
//! # Status (what these runs found; numbers from `coarse_grid_diagnostics`)
//!
//! Before two fixes of the FD engine's CPML (the damped stress update now
//! sees the whole stretched strain rate; the CFS alpha no longer tapers to
//! 0 at the outer edge) these tests could not run:
//!
//! * With the validation scenario's boundaries (CPML, 12 cells) and constant
//!   Q the FD run blows up within 0.1-0.2 s (h = 0.25 m: t = 0.098 s; h =
//!   0.5 m: t = 0.19 s), at a vz node next to x = 0 on the last row of the
//!   bottom PML (or in the y PML with a rigid base). Independent of the load
//!   (without its static part: the same time), of the time step (cfl_safety
//!   0.5: the same physical time), of the pavement (subgrade alone: also),
//!   of the half domain (full domain: also), of the number of mechanisms
//!   (1: also), of pml_f0_hz (2 Hz: also) and of the 0.47 Poisson ratios
//!   (0.33: also). Constant Q with dashpots or rigid faces, and the PML
//!   without damping over 0.5 s, are stable; the elastic PML run grows
//!   without bound over 3 s (0.6 mm/s at 8 m at the end, against a 0.08
//!   mm/s event).
//! * With dashpots (stable) the FD answer depends on the domain size far
//!   more than the tolerances allow (h = 0.5 m, 20 Hz; FD/layered PPV at 8
//!   and 16 m, relative RMS):
//!   x 24, y +-14, depth 12 m: 0.757, 0.682; 50%, 54%.
//!   x 36, y +-20, depth 20 m: 1.185, 0.901; 38%, 30%.
//!   x 48, y +-28, depth 30 m: 1.143, 1.031; 24%, 35% (the peaks now at
//!   the same instants, 1.430 / 1.430 s and 1.502 / 1.500 s; 95% of the
//!   energy is in 8-14 Hz, where the amplitude ratio is 1.10 and 1.15).
//!   The grid is not the cause: on a small dashpot domain h = 0.5 and 0.25
//!   m (f_max 20 Hz, 10.6 and 21.2 points per wavelength) give 0.0496 and
//!   0.0483 mm/s at 8 m; nor the pavement's effective-medium averaging: the
//!   subgrade alone disagrees as much (0.691, 0.619 on the 24 m domain);
//!   nor the time axes (best cross-correlation lag within +-6 ms).

use crate::layered::{LayeredGround, ThinLayerOptions, WheelHistories, WheelHistory};
use crate::{Parallelism, ReceiverSpec, Simulation, SoilSpec, Trace, WheelLoad};
use num_complex::Complex64;
use std::f64::consts::PI;
use std::time::Instant;

/// Sample interval of the load history (s), also the FD coupling window.
const DT: f64 = 0.002;
/// 30 km/h (m/s).
const SPEED: f64 = 30.0 / 3.6;
/// Receivers: distance from the road centre line (m), at y = 0.
const RECEIVER_X: [f64; 2] = [8.0, 16.0];
/// Damping ratio of every layer, in both engines.
const DAMPING: f64 = 0.03;
/// Lowest frequency of the FD constant-Q band (Hz); the top is f_max.
const Q_F1: f64 = 2.0;
/// Switch-on and switch-off ramp (s).
const RAMP: f64 = 0.4;
/// Record after the load is switched off (s): the waves pass the receivers.
const TAIL: f64 = 0.6;

/// One grid and domain.
struct Case {
    name: &'static str,
    h_m: f64,
    f_max_hz: f64,
    x_extent_m: f64,
    y_half_m: f64,
    depth_m: f64,
    /// The load moves from -path_half_m to +path_half_m.
    path_half_m: f64,
    /// FD absorbing boundary: "pml" or "dashpot" (see the module docs).
    absorbing: &'static str,
    /// The ground: `Ground::Validation` (pavement over the subgrade), or a
    /// diagnostic one.
    ground: Ground,
    /// Damping ratio of every layer (0: elastic, both engines).
    damping: f64,
    /// Static part of the axle load (N).
    static_n: f64,
    /// The `[grid]` table of the FD engine ("" for the default grid).
    grid: &'static str,
    /// Absorbing layer thickness (cells of the top block).
    pml_cells: usize,
    /// Receivers: distance from the road centre line (m), at y = 0.
    receivers_x_m: &'static [f64],
}

/// The horizontal layers of a case.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Ground {
    /// The pavement layers over the subgrade (physics.md section 5).
    Validation,
    /// The subgrade alone (diagnostic).
    Subgrade,
    /// A homogeneous half-space of loam 3 (diagnostic).
    Homogeneous,
}

/// The pavement layers (physics.md section 5), as horizontal layers.
const PAVEMENT: &str = r#"
[[layer]]
name = "asphalt"
thickness_m = 0.15
e_mpa = 9150.0
poisson = 0.33
density_kg_m3 = 2100.0
[[layer]]
name = "crushed stone"
thickness_m = 0.20
e_mpa = 500.0
poisson = 0.45
density_kg_m3 = 2000.0
[[layer]]
name = "crushed concrete"
thickness_m = 0.25
e_mpa = 200.0
poisson = 0.45
density_kg_m3 = 1800.0
"#;

/// The `[soil]` table: the validation scenario's (lombaert2003-plateau.toml)
/// with the pavement layers first among the horizontal layers.
fn spec_toml(c: &Case) -> String {
    format!(
        r#"
h_m = {h}
order = 4
f_max_hz = {f}
domain = "half"
x_extent_m = {x}
y_min_m = {ymin}
y_max_m = {ymax}
depth_m = {d}
bottom = "absorbing"
absorbing = "{a}"
pml_cells = {pml}
output_interval_s = 1e-9

{grid}
{damping}

{layers}"#,
        h = c.h_m,
        f = c.f_max_hz,
        x = c.x_extent_m,
        ymin = -c.y_half_m,
        ymax = c.y_half_m,
        d = c.depth_m,
        a = c.absorbing,
        grid = c.grid,
        pml = c.pml_cells,
        layers = match c.ground {
            Ground::Validation => format!("{PAVEMENT}{SUBGRADE}"),
            Ground::Subgrade => SUBGRADE.to_string(),
            Ground::Homogeneous => HOMOGENEOUS.to_string(),
        },
        damping = if c.damping > 0.0 {
            format!(
                "[damping]\nkind = \"constant-q\"\nratio = {}\nf1_hz = {Q_F1}\nf2_hz = {}\n",
                c.damping, c.f_max_hz
            )
        } else {
            String::new()
        },
    )
}

/// A homogeneous half-space with loam 3's properties (diagnostic).
const HOMOGENEOUS: &str = r#"
[[layer]]
name = "loam 3"
thickness_m = 1.0
e_mpa = 223.0
poisson = 0.33
density_kg_m3 = 1900.0
"#;

/// The subgrade (physics.md section 5).
const SUBGRADE: &str = r#"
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
name = "layer 5 (and below)"
thickness_m = 1.0
e_mpa = 1288.0
poisson = 0.47
density_kg_m3 = 2000.0
"#;

/// The layered engine's damping made the FD engine's: the FD constant-Q
/// model (generalised Maxwell body fitted to Q = 1 / (2 ratio) over
/// f1..f2) takes the given wave speeds as the phase speeds at the band
/// centre sqrt(f1 f2) (crate::model::constant_q_fit); the layered engine's
/// causal constant Q (Kjartansson) has the given moduli (times 1 + 2 i xi)
/// at `damping_reference_hz`. With the reference at the same band centre
/// both engines model the same dispersive ground (the phase speeds there
/// differ by Re((1 + 2 i xi)^-1/2) - 1, about 1.5 xi^2 = 0.14%; the FD fit's
/// 1/Q ripple over the band is the remaining difference).
fn thin_layer_options(f_max_hz: f64) -> ThinLayerOptions {
    ThinLayerOptions {
        damping_reference_hz: Some((Q_F1 * f_max_hz).sqrt()),
        ..ThinLayerOptions::default()
    }
}

/// sin^2 switch-on over `RAMP` from t = 0, switch-off over `RAMP` ending at
/// `t_off`, zero after.
fn envelope(t: f64, t_off: f64) -> f64 {
    if t <= 0.0 || t >= t_off {
        0.0
    } else if t < RAMP {
        (0.5 * PI * t / RAMP).sin().powi(2)
    } else if t > t_off - RAMP {
        (0.5 * PI * (t_off - t) / RAMP).sin().powi(2)
    } else {
        1.0
    }
}

/// The dynamic axle load (N, pushing down) at time t of a pass that is
/// switched off at `t_off`, with the hump crossed at `t_hump`: 30 kN static,
/// 2 Hz body mode (3 kN), 11 Hz axle hop (2 kN), a 0.15 s sin^2 hump pulse
/// (25 kN) and the axle ringing at 11 Hz after it (8 kN, sin^2 window of
/// 0.5 s).
fn axle_load(t: f64, t_off: f64, t_hump: f64, static_n: f64) -> f64 {
    let steady =
        static_n + 3.0e3 * (2.0 * PI * 2.0 * t).sin() + 2.0e3 * (2.0 * PI * 11.0 * t + 0.7).sin();
    let s = t - t_hump;
    let pulse = if (0.0..0.15).contains(&s) {
        25.0e3 * (PI * s / 0.15).sin().powi(2)
    } else {
        0.0
    };
    let ring = if (0.0..0.5).contains(&s) {
        8.0e3 * (PI * s / 0.5).sin().powi(2) * (2.0 * PI * 11.0 * s).sin()
    } else {
        0.0
    };
    envelope(t, t_off) * (steady + pulse + ring)
}

/// The cosine taper of the layered engine (MovingLoadOptions::taper_fraction
/// default 0.2): 1 up to 0.8 f_max, 0 from f_max.
fn taper(f: f64, f_max: f64) -> f64 {
    let f0 = 0.8 * f_max;
    if f <= f0 {
        1.0
    } else if f < f_max {
        0.5 * (1.0 + (PI * (f - f0) / (f_max - f0)).cos())
    } else {
        0.0
    }
}

/// Band-limit a uniformly sampled series with [`taper`] (zero padded to
/// twice its length, so no wrap-around).
fn band_limit(x: &[f64], dt: f64, f_max: f64) -> Vec<f64> {
    let n = (2 * x.len()).next_power_of_two();
    let mut buf: Vec<Complex64> = (0..n)
        .map(|i| Complex64::new(x.get(i).copied().unwrap_or(0.0), 0.0))
        .collect();
    let mut planner = rustfft::FftPlanner::<f64>::new();
    planner.plan_fft_forward(n).process(&mut buf);
    let df = 1.0 / (n as f64 * dt);
    for (m, b) in buf.iter_mut().enumerate() {
        let f = m.min(n - m) as f64 * df;
        *b *= taper(f, f_max) / n as f64;
    }
    planner.plan_fft_inverse(n).process(&mut buf);
    buf[..x.len()].iter().map(|z| z.re).collect()
}

/// Linear interpolation of the FD trace (samples at (s + 1/2) dt_fd) at t;
/// zero before the first sample (the ground is at rest).
fn sample_at(time: &[f64], v: &[f64], t: f64) -> f64 {
    if time.is_empty() || t <= time[0] {
        return if time.is_empty() {
            0.0
        } else {
            v[0] * (t / time[0]).max(0.0)
        };
    }
    let dtf = time[1] - time[0];
    let i = (((t - time[0]) / dtf).floor() as usize).min(time.len() - 2);
    let a = (t - time[i]) / dtf;
    v[i] + a * (v[i + 1] - v[i])
}

fn peak(x: &[f64]) -> f64 {
    x.iter().fold(0.0f64, |m, v| m.max(v.abs()))
}

/// Per receiver: (x, PPV FD, PPV layered, relative RMS of the difference).
/// Per receiver: x (m), PPV vz FD and layered (m/s), relative RMS of the
/// vz difference, PPV vx FD / layered.
type Report = Vec<(f64, f64, f64, f64, f64)>;

fn compare(c: &Case) -> Report {
    let spec: SoilSpec = toml::from_str(&spec_toml(c)).expect("spec parses");
    let receivers: Vec<ReceiverSpec> = c
        .receivers_x_m
        .iter()
        .map(|&x| ReceiverSpec {
            name: format!("x{x}"),
            x_m: x,
            y_m: 0.0,
            depth_m: 0.0,
        })
        .collect();
    let y0 = -c.path_half_m;
    let t_off = 2.0 * c.path_half_m / SPEED;
    let t_hump = (0.0 - y0) / SPEED - 0.075; // pulse centred where the load passes y = 0
    let n = ((t_off + TAIL) / DT).round() as usize + 1;
    let force: Vec<f64> = (0..n)
        .map(|i| axle_load(i as f64 * DT, t_off, t_hump, c.static_n))
        .collect();
    let y: Vec<f64> = (0..n).map(|i| y0 + SPEED * i as f64 * DT).collect();
    let (fx, fy) = (spec.footprint_x_m, spec.footprint_y_m);
    println!(
        "{}: h = {} m, f_max = {} Hz, domain x 0..{} m, y +-{} m, depth {} m, absorbing {}; load from y = {y0} m to {} m at {SPEED:.3} m/s, {n} samples of {DT} s, footprint {fx} x {fy} m, peak force {:.1} kN",
        c.name,
        c.h_m,
        c.f_max_hz,
        c.x_extent_m,
        c.y_half_m,
        c.depth_m,
        c.absorbing,
        -y0,
        peak(&force) / 1e3
    );

    // Layered engine: the footprint as 3 x 3 point loads of 1/9 each.
    let t = Instant::now();
    let ground =
        LayeredGround::from_layer_specs(&spec.layers, &[c.damping], thin_layer_options(c.f_max_hz))
            .expect("layered ground");
    let mut wheels = Vec::new();
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            wheels.push(WheelHistory {
                x_m: vec![a * fx / 3.0; n],
                y_m: y.iter().map(|y| y + b * fy / 3.0).collect(),
                force_n: force.iter().map(|f| f / 9.0).collect(),
            });
        }
    }
    let layered = crate::layered::receiver_velocities(
        &ground,
        &WheelHistories { wheels },
        &receivers,
        DT,
        c.f_max_hz,
    )
    .expect("layered run");
    let t_layered = t.elapsed();

    // FD engine: one coupling window per sample.
    let t = Instant::now();
    // The layered ground is the longest test of the crate: it takes every
    // core, so that it does not finish alone on one core after the others
    // (this module's name sorts it first, and the test threads then share
    // the cores with it); the homogeneous one takes a single thread, as
    // every other test does (`PAR`). The pool gives the same bits as one
    // thread (`kernel::rayon_equals_sequential`).
    let par = if c.ground == Ground::Homogeneous {
        Parallelism::Sequential
    } else {
        Parallelism::Rayon(0)
    };
    let mut sim = Simulation::build(&spec, &receivers, DT, par).expect("FD build");
    let plan = sim.plan().clone();
    println!(
        "  FD grid {} x {} x {} = {} cells, dt {:.3e} s ({} per window), {} steps, limiting layer {}, min {:.1} points per shear wavelength ({})",
        plan.nx,
        plan.ny,
        plan.nz,
        plan.cells,
        plan.dt_s,
        plan.substeps_per_window,
        plan.substeps_per_window * (n - 1),
        plan.dt_limiting_layer,
        plan.min_points_per_wavelength,
        plan.ppw_limiting_layer
    );
    let load = |i: usize| WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.0,
        y_m: y[i],
        force_n: force[i],
        footprint_x_m: fx,
        footprint_y_m: fy,
    };
    let sub = sim.substeps_per_window();
    for i in 0..n - 1 {
        sim.advance_window(&[load(i)], &[load(i + 1)], sub)
            .expect("FD run stays bounded");
    }
    let t_fd = t.elapsed();
    println!("  runtimes: layered {t_layered:.2?}, FD {t_fd:.2?}");

    let fd: &[Trace] = sim.traces();
    let mut report = Report::new();
    for (k, &x) in c.receivers_x_m.iter().enumerate() {
        let (tf, vf) = (&fd[k].time_s, &fd[k].vz);
        let vf = band_limit(vf, tf[1] - tf[0], c.f_max_hz);
        let lay = &layered[k];
        let fdv: Vec<f64> = lay.time_s.iter().map(|&t| sample_at(tf, &vf, t)).collect();
        let (pf, pl) = (peak(&fdv), peak(&lay.vz));
        let num: f64 = fdv.iter().zip(&lay.vz).map(|(a, b)| (a - b).powi(2)).sum();
        let den: f64 = lay.vz.iter().map(|b| b * b).sum();
        let rel = (num / den).sqrt();
        // where the peaks are, and the best shift (diagnostic of timing)
        let arg = |v: &[f64]| {
            v.iter()
                .enumerate()
                .fold(
                    (0, 0.0f64),
                    |m, (i, a)| if a.abs() > m.1 { (i, a.abs()) } else { m },
                )
                .0 as f64
                * DT
        };
        println!(
            "  x = {x} m: PPV vz FD {:.4} mm/s, layered {:.4} mm/s, ratio FD/layered {:.4}; relative RMS of the difference {:.2}%; peak at {:.3} s (FD) / {:.3} s (layered)",
            1e3 * pf,
            1e3 * pl,
            pf / pl,
            100.0 * rel,
            arg(&fdv),
            arg(&lay.vz)
        );
        // the radial (x) component: receivers at y = 0 beside the path
        let vxf = band_limit(&fd[k].vx, tf[1] - tf[0], c.f_max_hz);
        let fdx: Vec<f64> = lay.time_s.iter().map(|&t| sample_at(tf, &vxf, t)).collect();
        let (pfx, plx) = (peak(&fdx), peak(&lay.vx));
        println!(
            "  x = {x} m: PPV vx FD {:.4} mm/s, layered {:.4} mm/s, ratio FD/layered {:.4}",
            1e3 * pfx,
            1e3 * plx,
            pfx / plx
        );
        if let Ok(dir) = std::env::var("FDCMP_DUMP") {
            // diagnostic: both traces as CSV (time, FD, layered)
            let rows: String = (0..lay.time_s.len())
                .map(|i| {
                    format!(
                        "{},{},{},{},{}\n",
                        lay.time_s[i], fdv[i], lay.vz[i], fdx[i], lay.vx[i]
                    )
                })
                .collect();
            let file = format!("{dir}/{}_x{x}.csv", c.name.replace([' ', ','], "_"));
            std::fs::write(
                &file,
                format!("time_s,vz_fd,vz_layered,vx_fd,vx_layered\n{rows}"),
            )
            .expect("dump");
        }
        report.push((x, pf, pl, rel, pfx / plx));
    }
    report
}

fn check(report: &Report) {
    for &(x, pf, pl, rel, _) in report {
        assert!(
            (pf / pl - 1.0).abs() < 0.10,
            "x = {x} m: PPV FD {pf:.4e} vs layered {pl:.4e} m/s differ by more than 10%"
        );
        assert!(
            rel < 0.20,
            "x = {x} m: relative RMS difference {rel:.3} >= 20%"
        );
    }
}

/// CI version: h = 0.5 m at 20 Hz (the validation grid's 0.25 m at 40 Hz
/// halved in both: the same points per wavelength), a smaller domain with
/// the validation scenario's boundaries (PML, 12 cells). x to 22 m (was 18
/// m) keeps the 16 m receiver 6 m (12 cells) from the layer. The load runs
/// over y +-7 m in y +-9 m (2 m from the layer, as before; +-10 in +-12
/// until 2026-12-16, cut for the CI budget: 28,500 steps instead of
/// 37,500 on 16% fewer cells): the hump pulse at 0.84 s and its 0.5 s of
/// ringing end before the switch-off ramp starts at 1.28 s. Measured
/// 2026-12-16 (Backus-averaged cut cells, this domain): PPV vz FD/layered
/// 1.033 and 1.051, relative RMS 6.8% and 11.8%; PPV vx FD/layered 0.883
/// and 0.942 (on the longer domain 0.853 and 0.985; 2.618 and 2.197 with
/// the isotropic average the grid used before). On the automatic blocks
/// (h = 1 m below the top block; 54,310 cells instead of the uniform
/// grid's 128,649) at the default time stepping, measured 2026-12-23: vz
/// 1.036 and 1.057, relative RMS 7.7% and 12.9%; vx 0.890 and 0.944.
#[test]
fn fd_matches_layered_on_the_coarse_grid() {
    let report = compare(&COARSE);
    check(&report);
    for &(x, _, _, _, rx) in &report {
        assert!(
            (rx - 1.0).abs() < 0.20,
            "x = {x} m: PPV vx FD/layered {rx:.4} differs by more than 20%"
        );
    }
}

/// The CI grid and domain (see `fd_matches_layered_on_the_coarse_grid`).
const COARSE: Case = Case {
    name: "coarse grid",
    h_m: 0.5,
    f_max_hz: 20.0,
    x_extent_m: 22.0,
    y_half_m: 9.0,
    depth_m: 12.0,
    path_half_m: 7.0,
    absorbing: "pml",
    ground: Ground::Validation,
    damping: DAMPING,
    static_n: 30.0e3,
    grid: "[grid]\nkind = \"auto\"\n",
    pml_cells: 12,
    receivers_x_m: &RECEIVER_X,
};

/// The horizontal component on a homogeneous half-space (loam 3), where the
/// FD grid holds the ground exactly: PPV vx and vz within 10%, on the
/// coarse grid with one block twice as coarse from 4 m (the layered
/// ground above runs on its automatic blocks). Measured 2026-12-23 on the CI domain: vx
/// FD/layered 1.014 at 8 m, 0.994 at 16 m; vz 1.016 and 1.008, relative RMS
/// 8.1% and 13.7%; the uniform grid gives the same to 0.1% (vz 1.017 and
/// 1.009). The automatic blocks of the layered ground agree as closely
/// with its uniform grid: vz 1.036 and 1.057, vx 0.890 and 0.944, against
/// 1.033 and 1.051, 0.883 and 0.942 (soil/PERFORMANCE.md).
#[test]
fn fd_matches_layered_horizontally_on_a_homogeneous_half_space() {
    let report = compare(&Case {
        name: "coarse grid, homogeneous half-space",
        ground: Ground::Homogeneous,
        // explicit: "auto" keeps every layer's 21 points per wavelength of
        // the uniform grid and so lays out no block here; the factor-2
        // block's 10.5 are above the scheme's 8
        grid: "[grid]\nkind = \"blocks\"\n[[grid.block]]\ntop_m = 4.0\nfactor = 2\n",
        ..COARSE
    });
    check(&report);
    for &(x, _, _, _, rx) in &report {
        assert!(
            (rx - 1.0).abs() < 0.10,
            "x = {x} m: PPV vx FD/layered {rx:.4} differs by more than 10%"
        );
    }
}

/// The issue's check: the FD engine at its validation grid (h = 0.25 m,
/// order 4, 40 Hz, the domain and boundaries of
/// scenarios/lombaert2003-plateau.toml). About 25 min on 2 cores.
#[test]
#[ignore = "validation grid, about 25 minutes on 2 cores"]
fn fd_matches_layered_on_the_validation_grid() {
    let report = compare(&Case {
        name: "validation grid",
        h_m: 0.25,
        f_max_hz: 40.0,
        x_extent_m: 26.0,
        y_half_m: 14.0,
        depth_m: 15.0,
        path_half_m: 11.0,
        absorbing: "pml",
        ground: Ground::Validation,
        damping: DAMPING,
        static_n: 30.0e3,
        grid: "",
        pml_cells: 12,
        receivers_x_m: &RECEIVER_X,
    });
    check(&report);
}

/// Diagnostics on the coarse grid (printed, not asserted; the module docs
/// give their numbers). `FDCMP_DIAG` selects (default all; a comma list):
/// `subgrade` (no thin stiff pavement for the FD grid to average; constant
/// Q, dashpots), `subgrade-pml` (the same on the CI domain with the PML),
/// `homogeneous` (a homogeneous half-space on the CI domain),
/// `grid` (h 0.5 and 0.25 m at 20 Hz on a small dashpot domain),
/// `big-dashpot` and `huge-dashpot` (domain size), `dynamic-pml` (PML with
/// constant Q and no static load: blows up), `elastic-pml` (PML, no
/// damping: grows). `FDCMP_DUMP=dir` writes the compared traces as CSV.
#[test]
#[ignore = "diagnostics: run with --ignored --nocapture"]
fn coarse_grid_diagnostics() {
    let base = Case {
        name: "",
        h_m: 0.5,
        f_max_hz: 20.0,
        x_extent_m: 24.0,
        y_half_m: 14.0,
        depth_m: 12.0,
        path_half_m: 10.0,
        absorbing: "dashpot",
        ground: Ground::Validation,
        damping: DAMPING,
        static_n: 30.0e3,
        grid: "",
        pml_cells: 12,
        receivers_x_m: &RECEIVER_X,
    };
    let which = std::env::var("FDCMP_DIAG").unwrap_or_default();
    if which.is_empty() || which.split(',').any(|w| w == "subgrade") {
        compare(&Case {
            name: "coarse, subgrade only",
            ground: Ground::Subgrade,
            ..base
        });
    }
    if which.is_empty() || which.contains("homogeneous") {
        // the CI test fd_matches_layered_horizontally_on_a_homogeneous_half_space
        compare(&Case {
            name: "coarse, homogeneous half-space, PML",
            ground: Ground::Homogeneous,
            ..COARSE
        });
    }
    if which.is_empty() || which.contains("subgrade-pml") {
        compare(&Case {
            name: "coarse, subgrade only, PML",
            ground: Ground::Subgrade,
            ..COARSE
        });
    }
    if which.is_empty() || which.contains("grid") {
        // grid convergence at f_max 20 Hz on a small domain: h 0.5 and 0.25 m
        for h in [0.5, 0.25] {
            compare(&Case {
                name: if h == 0.5 {
                    "small domain, h 0.5"
                } else {
                    "small domain, h 0.25"
                },
                h_m: h,
                x_extent_m: 18.0,
                y_half_m: 8.0,
                depth_m: 10.0,
                path_half_m: 6.0,
                ..base
            });
        }
    }
    if which.is_empty() || which.contains("big-dashpot") {
        // domain size: the dashpots reflect, and the result depends on where
        compare(&Case {
            name: "coarse, large domain",
            x_extent_m: 36.0,
            y_half_m: 20.0,
            depth_m: 20.0,
            ..base
        });
    }
    if which.is_empty() || which.contains("huge-dashpot") {
        compare(&Case {
            name: "coarse, larger domain",
            x_extent_m: 48.0,
            y_half_m: 28.0,
            depth_m: 30.0,
            ..base
        });
    }
    if which.is_empty() || which.contains("dynamic-pml") {
        compare(&Case {
            name: "coarse, PML, no static load",
            absorbing: "pml",
            x_extent_m: 18.0,
            y_half_m: 12.0,
            static_n: 0.0,
            ..base
        });
    }
    if which.is_empty() || which.contains("elastic-pml") {
        compare(&Case {
            name: "coarse, elastic, PML",
            absorbing: "pml",
            x_extent_m: 18.0,
            y_half_m: 12.0,
            damping: 0.0,
            ..base
        });
    }
}

/// Receivers of the convergence study: 4 m as well, where the horizontal
/// near field is largest against vz.
const CONVERGENCE_X: [f64; 3] = [4.0, 8.0, 16.0];

/// The horizontal component against the top block's spacing, on the CI
/// domain at 20 Hz: a top block of h = 0.5 m (the CI grid's spacing; its 6
/// absorbing cells allow no coarser block, so it is uniform), 0.25 m and
/// 0.125 m, each over the automatic blocks, the absorbing layer 3 m thick
/// in each (the validation grid's). A study, printed and not asserted: it
/// fails only if a run blows up (its numbers are in `soil/PERFORMANCE.md`);
/// `FDCMP_TOP` selects the spacings (a comma list, default "0.5,0.25").
#[test]
#[ignore = "convergence study: 1 minute (0.5 m) to hours (0.125 m) per spacing on 2 cores"]
fn vx_against_the_top_block_spacing() {
    let which = std::env::var("FDCMP_TOP").unwrap_or_else(|_| "0.5,0.25".into());
    for h in which.split(',') {
        let (h_m, pml_cells, name) = match h.trim() {
            "0.5" => (0.5, 6, "top block 0.5 m"),
            "0.25" => (0.25, 12, "top block 0.25 m"),
            "0.125" => (0.125, 24, "top block 0.125 m"),
            other => panic!("FDCMP_TOP: {other} is not 0.5, 0.25 or 0.125"),
        };
        let report = compare(&Case {
            name,
            h_m,
            pml_cells,
            receivers_x_m: &CONVERGENCE_X,
            ..COARSE
        });
        for &(x, pf, pl, rel, rx) in &report {
            println!(
                "  {name}: x = {x} m: vz FD/layered {:.4} (relative RMS {:.1}%), vx FD/layered {rx:.4}",
                pf / pl,
                100.0 * rel
            );
        }
    }
}
