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
//! scenario's domain; `#[ignore]`, about 10 minutes on 2 cores) and a
//! coarse one run in CI (h = 0.5 m, 20 Hz, the same points per wavelength,
//! a smaller domain). The layered reference's sublayers are graded ten
//! times finer than the engine's default ([`thin_layer_options`]): at 20 Hz
//! converged to 0.3 %; at 40 Hz the last refinement still moved vx at 8 m
//! by 3 % ([`layered_vx_against_its_sublayers`]).
//!
//! The horizontal component is checked on a homogeneous half-space, where
//! the FD grid holds the ground exactly
//! (`fd_matches_layered_horizontally_on_a_homogeneous_half_space`), and
//! loosely on the layered ground, where the FD cells hold the 0.15 m
//! asphalt only as Backus' layered average (`crate::medium`) and vx is a
//! twentieth of vz at 8 m; `vx_against_the_top_block_spacing` studies its
//! convergence. The measured numbers of every run, and what earlier runs
//! found (the CPML defects, the isotropic cell average, the domain-size
//! dependence with dashpots), are in `soil/PERFORMANCE.md`.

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
const PAVEMENT: &str = pavement_toml!("layer");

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
const SUBGRADE: &str = subgrade_toml!();

/// The layered engine's damping made the FD engine's: the FD constant-Q
/// model (by default coarse grained, crate::coarse: standard linear solids
/// fitted to Q = 1 / (2 ratio) over f1..f2) takes the given wave speeds as
/// the phase speeds at the band centre sqrt(f1 f2); the layered engine's
/// causal constant Q (Kjartansson) has the given moduli (times 1 + 2 i xi)
/// at `damping_reference_hz`. With the reference at the same band centre
/// both engines model the same dispersive ground (the phase speeds there
/// differ by Re((1 + 2 i xi)^-1/2) - 1, about 1.5 xi^2 = 0.14%; the FD fit's
/// 1/Q ripple over the band is the remaining difference). The sublayers
/// are at most 0.03 (z + 0.3 m) thick, finer than the engine's default
/// 0.1 (z + 1 m) (eleven times at the surface, about three times at
/// depth), where PPV at 4-16 m is converged ([`layered_vx_against_its_sublayers`];
/// the numbers are in `soil/PERFORMANCE.md`).
fn thin_layer_options(f_max_hz: f64) -> ThinLayerOptions {
    ThinLayerOptions {
        damping_reference_hz: Some((Q_F1 * f_max_hz).sqrt()),
        near_field_growth: 0.03,
        near_field_distance_m: 0.3,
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
    let receivers = surface_receivers(c);
    let y0 = -c.path_half_m;
    let (y, force) = pass_history(c);
    let n = y.len();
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

    let t = Instant::now();
    let layered = layered_traces(
        &spec,
        c,
        (&y, &force),
        &receivers,
        thin_layer_options(c.f_max_hz),
    );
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

/// The receivers of case `c`: on the surface at its distances from the
/// road centre line (m), at y = 0.
fn surface_receivers(c: &Case) -> Vec<ReceiverSpec> {
    c.receivers_x_m
        .iter()
        .map(|&x| ReceiverSpec {
            name: format!("x{x}"),
            x_m: x,
            y_m: 0.0,
            depth_m: 0.0,
        })
        .collect()
}

/// The pass of case `c`, one sample per [`DT`]: the load's y (m) and its
/// force (N).
fn pass_history(c: &Case) -> (Vec<f64>, Vec<f64>) {
    let y0 = -c.path_half_m;
    let t_off = 2.0 * c.path_half_m / SPEED;
    let t_hump = (0.0 - y0) / SPEED - 0.075; // pulse centred where the load passes y = 0
    let n = ((t_off + TAIL) / DT).round() as usize + 1;
    let force = (0..n)
        .map(|i| axle_load(i as f64 * DT, t_off, t_hump, c.static_n))
        .collect();
    let y = (0..n).map(|i| y0 + SPEED * i as f64 * DT).collect();
    (y, force)
}

/// The layered engine's traces of the pass `(y, force)` (one sample per
/// [`DT`]) of case `c` on the ground `spec`, the footprint as 3 x 3 point
/// loads of 1/9 each, with the thin-layer options `options`.
fn layered_traces(
    spec: &SoilSpec,
    c: &Case,
    (y, force): (&[f64], &[f64]),
    receivers: &[ReceiverSpec],
    options: ThinLayerOptions,
) -> Vec<Trace> {
    let ground = LayeredGround::from_layer_specs(&spec.layers, &[c.damping], options)
        .expect("layered ground");
    let (fx, fy) = (spec.footprint_x_m, spec.footprint_y_m);
    let mut wheels = Vec::new();
    for a in [-1.0, 0.0, 1.0] {
        for b in [-1.0, 0.0, 1.0] {
            wheels.push(WheelHistory {
                x_m: vec![a * fx / 3.0; y.len()],
                y_m: y.iter().map(|y| y + b * fy / 3.0).collect(),
                force_n: force.iter().map(|f| f / 9.0).collect(),
            });
        }
    }
    crate::layered::receiver_velocities(
        &ground,
        &WheelHistories { wheels },
        receivers,
        DT,
        c.f_max_hz,
    )
    .expect("layered run")
}

/// PPV vx FD/layered within `tol` of 1 at every receiver.
fn check_vx(report: &Report, tol: f64) {
    for &(x, _, _, _, rx) in report {
        assert!(
            (rx - 1.0).abs() < tol,
            "x = {x} m: PPV vx FD/layered {rx:.4} differs by more than {}%",
            100.0 * tol
        );
    }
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
/// the validation scenario's boundaries (PML, 12 cells), on the automatic
/// blocks. x to 22 m keeps the 16 m receiver 6 m (12 cells) from the
/// layer. The load runs over y +-7 m in y +-9 m (2 m from the layer): the
/// hump pulse at 0.84 s and its 0.5 s of ringing end before the
/// switch-off ramp starts at 1.28 s. Against the converged layered
/// reference ([`thin_layer_options`]), measured 2026-12-24 with the
/// default coarse-grained constant Q: PPV vz FD/layered 1.000 and 1.012,
/// relative RMS of the vz difference 2.3 % and 2.6 % (asserted within 5 %
/// and below 10 %); PPV vx FD/layered 0.856 and 0.872 (asserted within
/// 20 %: the horizontal component is not converged at this spacing,
/// `vx_against_the_top_block_spacing`). With the full model (2026-12-23):
/// vz 1.002 and 1.014, RMS 2.7 % and 4.4 %, vx 0.863 and 0.894. The
/// history of these numbers is in `soil/PERFORMANCE.md`.
#[test]
fn fd_matches_layered_on_the_coarse_grid() {
    let report = compare(&COARSE);
    check(&report);
    for &(x, pf, pl, rel, _) in &report {
        assert!(
            (pf / pl - 1.0).abs() < 0.05 && rel < 0.10,
            "x = {x} m: PPV vz FD/layered {:.4}, relative RMS {rel:.3}: not within 5 % and 10 %",
            pf / pl
        );
    }
    check_vx(&report, 0.20);
}

/// The case `name` at spacing `h_m` and `f_max_hz` in the box
/// (`x_extent_m`, `y_half_m`, `depth_m`), the load moving over
/// +-`path_half_m`: the validation ground, 3 % damping and the 30 kN axle
/// load, a 12-cell PML, the receivers at [`RECEIVER_X`], the uniform grid.
const fn case(
    name: &'static str,
    h_m: f64,
    f_max_hz: f64,
    (x_extent_m, y_half_m, depth_m): (f64, f64, f64),
    path_half_m: f64,
) -> Case {
    Case {
        name,
        h_m,
        f_max_hz,
        x_extent_m,
        y_half_m,
        depth_m,
        path_half_m,
        absorbing: "pml",
        ground: Ground::Validation,
        damping: DAMPING,
        static_n: 30.0e3,
        grid: "",
        pml_cells: 12,
        receivers_x_m: &RECEIVER_X,
    }
}

/// The CI grid and domain (see `fd_matches_layered_on_the_coarse_grid`).
const COARSE: Case = Case {
    grid: "[grid]\nkind = \"auto\"\n",
    ..case("coarse grid", 0.5, 20.0, (22.0, 9.0, 12.0), 7.0)
};

/// The horizontal component on a homogeneous half-space (loam 3), where the
/// FD grid holds the ground exactly: PPV vx and vz within 10%, on the
/// coarse grid with one block twice as coarse from 4 m. Measured 2026-12-23
/// against the converged layered reference: vx FD/layered 1.002 at 8 m,
/// 0.984 at 16 m; vz 1.014 and 1.005, relative RMS 8.0 % and 13.6 %.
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
    check_vx(&report, 0.10);
}

/// The FD engine at its validation grid (h = 0.25 m, order 4, 40 Hz, the
/// domain and boundaries of scenarios/lombaert2003-plateau.toml).
const VALIDATION_GRID: Case = case("validation grid", 0.25, 40.0, (26.0, 14.0, 15.0), 11.0);

/// PPV vz of [`VALIDATION_GRID`] against the layered engine. Measured
/// 2026-12-24 on the automatic blocks with the default coarse-grained
/// constant Q: vz FD/layered 1.009 at 8 m and 0.955 at 16 m, relative RMS
/// 4.5 % and 6.3 %; vx 1.121 and 0.929 (2026-12-23, the full model: vz
/// 1.014 and 0.963, RMS 3.6 % and 5.1 %, vx 1.124 and 0.952).
#[test]
#[ignore = "validation grid, about 10 minutes on 2 cores"]
fn fd_matches_layered_on_the_validation_grid() {
    check(&compare(&VALIDATION_GRID));
}

/// Diagnostics on the coarse grid (printed, not asserted; their numbers
/// are in `soil/PERFORMANCE.md`). `FDCMP_DIAG` selects (default all; a comma list):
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
        absorbing: "dashpot",
        ..case("", 0.5, 20.0, (24.0, 14.0, 12.0), 10.0)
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

/// The layered engine's own convergence, the reference of every test
/// here: PPV vx and vz at 4, 8 and 16 m on the validation ground (the
/// pavement as horizontal layers) as its near-field grading (the sublayers'
/// largest thickness, growing with depth) is refined, at 20 Hz
/// ([`COARSE`]) and 40 Hz ([`VALIDATION_GRID`]), against the grading
/// 0.3 (z + 1 m), coarser than the engine's default. A study,
/// printed and not asserted (its numbers are in `soil/PERFORMANCE.md`).
#[test]
#[ignore = "study of the reference: about 5 minutes on 2 cores"]
fn layered_vx_against_its_sublayers() {
    let gradings: [&[(f64, f64)]; 2] = [
        &[(0.3, 1.0), (0.1, 1.0), (0.03, 0.3), (0.01, 0.3)],
        &[(0.3, 1.0), (0.1, 1.0), (0.03, 0.3), (0.01, 0.3)],
    ];
    // FDCMP_REF_HZ: one band only ("20" or "40"; default both)
    let only = std::env::var("FDCMP_REF_HZ").ok();
    for (case, gradings) in [COARSE, VALIDATION_GRID].into_iter().zip(gradings) {
        if only
            .as_deref()
            .is_some_and(|f| f.parse::<f64>().ok() != Some(case.f_max_hz))
        {
            continue;
        }
        let c = Case {
            receivers_x_m: &CONVERGENCE_X,
            ..case
        };
        let spec: SoilSpec = toml::from_str(&spec_toml(&c)).expect("spec parses");
        let receivers = surface_receivers(&c);
        let (y, force) = pass_history(&c);
        let mut first: Option<Vec<(f64, f64)>> = None;
        for &(growth, distance_m) in gradings {
            let options = ThinLayerOptions {
                near_field_growth: growth,
                near_field_distance_m: distance_m,
                damping_reference_hz: thin_layer_options(c.f_max_hz).damping_reference_hz,
                ..ThinLayerOptions::default()
            };
            let traces = layered_traces(&spec, &c, (&y, &force), &receivers, options);
            let peaks: Vec<(f64, f64)> =
                traces.iter().map(|t| (peak(&t.vx), peak(&t.vz))).collect();
            let first = first.get_or_insert_with(|| peaks.clone());
            for ((x, (px, pz)), (fx, fz)) in c.receivers_x_m.iter().zip(&peaks).zip(first.iter()) {
                println!(
                    "{} Hz, grading {growth} (z + {distance_m} m): x = {x} m: PPV vx {:.4} mm/s ({:.4} of grading 0.3's), vz {:.4} mm/s ({:.4})",
                    c.f_max_hz,
                    1e3 * px,
                    px / fx,
                    1e3 * pz,
                    pz / fz
                );
            }
        }
    }
}

/// The horizontal component against the top block's spacing on the
/// validation grid (40 Hz, the validation scenario's domain, the absorbing
/// layer 3 m thick): the automatic blocks under h = 0.25 m, and a top block
/// of h = 0.125 m over the top 1.625 m above a block of 0.25 m to 3.625 m
/// and 0.5 m below. Each block's first two cells lie in one layer (loam 3,
/// layer 4): with the 0.25 m block from 0.75 m, the loam boundary at 1.1 m
/// in its first cells, the run blew up after 1.1 s. This layout blew up
/// too, after 0.43 s in the y absorbing layer under the pavement layers:
/// the CPML defect that 24 absorbing cells show on this ground at 0.25 m
/// as well. So the 0.125 m case cannot run through until that is fixed. A
/// study, printed and not asserted: it fails only if a run blows up (its
/// numbers are in `soil/PERFORMANCE.md`); `FDCMP_TOP` selects the spacings
/// (a comma list, default "0.125").
#[test]
#[ignore = "convergence study: 10 minutes (0.25 m) and 35 minutes (0.125 m) alone on 2 cores"]
fn vx_on_the_validation_grid_against_the_top_block() {
    let which = std::env::var("FDCMP_TOP").unwrap_or_else(|_| "0.125".into());
    for h in which.split(',') {
        let c = match h.trim() {
            "0.25" => Case {
                name: "validation grid, top block 0.25 m",
                ..VALIDATION_GRID
            },
            "0.125" => Case {
                name: "validation grid, top block 0.125 m over 1.625 m",
                h_m: 0.125,
                pml_cells: 24,
                grid: "[grid]\nkind = \"blocks\"\n[[grid.block]]\ntop_m = 1.625\nfactor = 2\n[[grid.block]]\ntop_m = 3.625\nfactor = 2\n",
                ..VALIDATION_GRID
            },
            other => panic!("FDCMP_TOP: {other} is not 0.25 or 0.125"),
        };
        let report = compare(&Case {
            receivers_x_m: &CONVERGENCE_X,
            ..c
        });
        for &(x, pf, pl, rel, rx) in &report {
            println!(
                "  {}: x = {x} m: vz FD/layered {:.4} (relative RMS {:.1}%), vx FD/layered {rx:.4}",
                c.name,
                pf / pl,
                100.0 * rel
            );
        }
    }
}

/// Long-time stability of a thick CPML under the pavement layers: the
/// coarse case's ground and pass ([`COARSE`]) at h = 0.25 m with 24-cell
/// (6 m) absorbing layers, the pavement spread over the whole surface and
/// so through every lateral layer and their corners. The pass (2.28 s),
/// then free motion to 10 s: once the load is off (1.68 s) and its last
/// waves have had 0.6 s to reach the layers, the discrete energy never
/// grows (by more than 1e-3 per 0.05 s) and ends below 1e-3 of its value
/// then. It fails today, the open defect it reproduces: with the default
/// CPML (multiaxial ratio 0.1, CFS alpha = pi f_max / 2) this ground blows
/// up in the x-y corner of the layers inside the crushed stone (0.375 m
/// deep) at 1.52 s, about 3 minutes into the run. With the CFS alpha
/// doubled (`FDCMP_PML="pml_f0_hz = 20.0"`, f0 = f_max) it passes
/// (measured 2026-12-25, 18 minutes); a multiaxial ratio of 0.3 only
/// delays the blow-up to 3.9 s. With the default's 12 cells
/// (`FDCMP_PML_CELLS=12`) the energy grows too, from 3.6 s on, and the
/// doubled alpha holds it. `FDCMP_PML` adds the `[soil]` keys it holds;
/// the settings tried are in soil/PERFORMANCE.md.
#[test]
#[ignore = "reproduces an open defect (fails at 1.52 s); about 18 minutes on 2 cores once it holds"]
fn a_thick_cpml_is_stable_under_the_pavement_layers() {
    let c = Case {
        name: "thick CPML",
        h_m: 0.25,
        // FDCMP_PML_CELLS: another thickness (cells of 0.25 m)
        pml_cells: std::env::var("FDCMP_PML_CELLS")
            .map(|v| v.parse().expect("FDCMP_PML_CELLS: a number of cells"))
            .unwrap_or(24),
        receivers_x_m: &CONVERGENCE_X,
        // FDCMP_PML: [soil] keys to try against the defect, for example
        // "pml_f0_hz = 20.0" (top-level keys go before the grid's table)
        grid: Box::leak(
            format!(
                "{}\n{}",
                std::env::var("FDCMP_PML").unwrap_or_default(),
                COARSE.grid
            )
            .into_boxed_str(),
        ),
        ..COARSE
    };
    let spec: SoilSpec = toml::from_str(&spec_toml(&c)).expect("spec parses");
    let (y, force) = pass_history(&c);
    let mut sim = Simulation::build(&spec, &[], DT, Parallelism::Rayon(0)).expect("FD build");
    let load = |i: usize| WheelLoad {
        wheel: crate::WheelId::default(),
        x_m: 0.0,
        y_m: y[i],
        force_n: force[i],
        footprint_x_m: spec.footprint_x_m,
        footprint_y_m: spec.footprint_y_m,
    };
    let sub = sim.substeps_per_window();
    for i in 0..y.len() - 1 {
        sim.advance_window(&[load(i)], &[load(i + 1)], sub)
            .expect("the pass stays bounded");
    }
    let (dt, t_pass) = (sim.dt_s(), (y.len() - 1) as f64 * DT);
    let every = (0.05 / dt).round() as usize;
    let free = sim.discretise(&[]);
    let mut energy = vec![];
    for step in 0..((10.0 - t_pass) / dt) as usize {
        let t = t_pass + step as f64 * dt;
        if step % every == 0 {
            let e = sim
                .step_energy_all(&free)
                .expect("free motion stays bounded");
            println!("t {t:.2} s: E {e:.4e} J");
            energy.push((t, e));
        } else {
            sim.step_with(&free).expect("free motion stays bounded");
        }
    }
    let e0 = energy[0].1;
    assert!(e0.is_finite() && e0 > 0.0, "E({t_pass:.2} s) = {e0}");
    for w in energy.windows(2) {
        assert!(
            w[1].1 <= w[0].1 * (1.0 + 1e-3),
            "the energy grew from {:.3e} to {:.3e} J at t = {:.2} s",
            w[0].1,
            w[1].1,
            w[1].0
        );
    }
    let e_end = energy.last().expect("energy samples").1;
    assert!(
        e_end < 1e-3 * e0,
        "E(10 s) / E({t_pass:.2} s) = {:.3e}",
        e_end / e0
    );
}
