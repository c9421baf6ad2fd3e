//! Bad input, the full validation-ground example, load discretisation.

use std::collections::HashMap;

use super::{PAR, base, constant_q, layer_e, rayleigh, set_box, wheel};
use crate::spec::{DampingKind, DampingSpec, Domain, PavementSpec, SoilSpec};
use crate::{BuildError, Parallelism, ReceiverSpec, Simulation, WheelLoad, plan};

/// The physics.md validation ground as a `[soil]` table.
pub(crate) const EXAMPLE: &str = concat!(
    r#"
h_m = 0.25
order = 4
domain = "half"
x_extent_m = 30.0
y_min_m = -10.5
y_max_m = 10.5
depth_m = 15.0
f_max_hz = 40.0
cfl_safety = 0.9
bottom = "rigid"
absorbing = "pml"
pml_cells = 12
footprint_x_m = 0.3
footprint_y_m = 0.3
output_interval_s = 0.0005

# the uniform reference grid: the tests of this table check one grid's plan
[grid]
kind = "uniform"
time_stepping = "global"

[damping]
kind = "rayleigh"
ratio = 0.03
f1_hz = 5.0
f2_hz = 40.0
"#,
    subgrade_toml!(),
    r#"
[pavement]
width_m = 6.2
"#,
    pavement_toml!("pavement.layer")
);

/// [`EXAMPLE`], parsed.
pub(super) fn example() -> SoilSpec {
    toml::from_str(EXAMPLE).expect("example parses")
}

/// Without `[grid]` the ground gets the automatic blocks, each at its own
/// step, and the pavement strip its own step; with Rayleigh damping (whose
/// terms are tied to one step) one step for all, unless `time_stepping =
/// "local"` asks for it, which is then an error naming the key.
#[test]
fn the_default_grid_is_the_automatic_blocks_at_their_own_steps() {
    let no_grid = EXAMPLE.replace(
        "[grid]\nkind = \"uniform\"\ntime_stepping = \"global\"\n",
        "",
    );
    assert_ne!(no_grid, EXAMPLE);
    let q: SoilSpec = toml::from_str(&no_grid.replace("\"rayleigh\"", "\"constant-q\"")).unwrap();
    assert_eq!(q.grid, crate::spec::GridSpec::default());
    assert_eq!(q.grid.kind, crate::spec::GridKind::Auto);
    let p = plan(&q, &[], 0.0005).unwrap();
    assert_eq!(p.time_stepping(), crate::spec::TimeStepping::Local);
    assert!(p.blocks.len() >= 2, "{:#?}", p.blocks);
    assert!(p.lts.is_some(), "the pavement's own step");
    let uq: SoilSpec = toml::from_str(&EXAMPLE.replace("\"rayleigh\"", "\"constant-q\"")).unwrap();
    let u = plan(&uq, &[], 0.0005).unwrap();
    assert_eq!(u.blocks.len(), 1);
    assert_eq!(u.time_stepping(), crate::spec::TimeStepping::Global);
    assert!(u.lts.is_none() && u.lower_substeps == 1);
    assert!(p.cell_updates_per_step / p.dt_s < 0.2 * (u.cell_updates_per_step / u.dt_s));
    // Rayleigh damping: one step, by default
    let r: SoilSpec = toml::from_str(&no_grid).unwrap();
    let pr = plan(&r, &[], 0.0005).unwrap();
    assert_eq!(pr.time_stepping(), crate::spec::TimeStepping::Global);
    assert!(pr.lts.is_none() && pr.lower_substeps == 1);
    // and asked for, an error naming the key
    let asked = no_grid.replace(
        "[damping]",
        "[grid]\ntime_stepping = \"local\"\n\n[damping]",
    );
    let e = toml::from_str::<SoilSpec>(&asked)
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(e.to_string().contains("soil.grid.time_stepping"), "{e}");
}

/// `kind = "uniform"` without `time_stepping` is the reference grid: one
/// grid at one step for every cell, the pavement's asphalt setting it, even
/// where the spec would allow local steps (constant Q); `time_stepping =
/// "local"` on it gives the pavement its own step.
#[test]
fn the_uniform_grid_without_a_time_stepping_is_one_step() {
    let uniform = EXAMPLE
        .replace(
            "[grid]\nkind = \"uniform\"\ntime_stepping = \"global\"\n",
            "[grid]\nkind = \"uniform\"\n",
        )
        .replace("\"rayleigh\"", "\"constant-q\"");
    assert_ne!(uniform, EXAMPLE);
    let s: SoilSpec = toml::from_str(&uniform).unwrap();
    assert_eq!(s.grid.time_stepping, None);
    assert_eq!(s.time_stepping(), crate::spec::TimeStepping::Global);
    assert!(s.grid.is_uniform());
    let p = plan(&s, &[], 0.0005).unwrap();
    assert!(p.blocks.len() == 1 && p.lts.is_none() && p.lower_substeps == 1);
    assert_eq!(p.time_stepping(), crate::spec::TimeStepping::Global);
    assert_eq!(p.dt_limiting_layer, "asphalt");
    assert!(p.region_not_carried.is_none());
    let asked: SoilSpec = toml::from_str(&uniform.replace(
        "kind = \"uniform\"\n",
        "kind = \"uniform\"\ntime_stepping = \"local\"\n",
    ))
    .unwrap();
    assert!(!asked.grid.is_uniform());
    let l = plan(&asked, &[], 0.0005).unwrap();
    assert!(l.blocks.len() == 1 && l.lts.is_some());
    assert_eq!(l.time_stepping(), crate::spec::TimeStepping::Local);
    // the rest at layer 5's step, longer than the asphalt's
    assert!(l.dt_s > 1.2 * p.dt_s, "{} against {}", l.dt_s, p.dt_s);
}

#[test]
fn validation_ground_example_plans() {
    let s = example();
    s.validate().unwrap();
    let rec: Vec<ReceiverSpec> = [4.0, 8.0, 12.0, 16.0, 20.0, 24.0]
        .iter()
        .map(|&x| ReceiverSpec {
            name: format!("X{x}"),
            x_m: x,
            y_m: 0.0,
            depth_m: 0.0,
        })
        .collect();
    let p = plan(&s, &rec, 0.0005).unwrap();
    println!("{}", serde_json_like(&p));
    // wave speeds of physics.md section 5
    let want = [
        (1280.0, 2541.0),
        (294.0, 974.0),
        (196.0, 649.0),
        (106.0, 211.0),
        (162.0, 322.0),
        (210.0, 417.0),
        (234.0, 984.0),
        (468.0, 1967.0),
    ];
    for (l, (vs, vp)) in p.layers.iter().zip(want) {
        assert!(
            (l.vs_m_s - vs).abs() < 1.0 && (l.vp_m_s - vp).abs() < 1.0,
            "{}: {} {}",
            l.name,
            l.vs_m_s,
            l.vp_m_s
        );
    }
    assert_eq!(p.dt_limiting_layer, "asphalt");
    assert_eq!(p.ppw_limiting_layer, "loam 1");
    assert!((p.dt_s * p.substeps_per_window as f64 - 0.0005).abs() < 1e-15);
    assert!(p.dt_s <= p.dt_max_s);
}

fn serde_json_like(p: &crate::Plan) -> String {
    format!(
        "plan: {}x{}x{} = {} cells, {:.0} MB, dt {:.3e} s (max {:.3e}, CFL {:.3e}, damping factor {:.3}), {} substeps/window, min ppw {:.2} ({}), dt set by {}",
        p.nx,
        p.ny,
        p.nz,
        p.cells,
        p.memory_bytes as f64 / 1e6,
        p.dt_s,
        p.dt_max_s,
        p.dt_cfl_s,
        p.damping_dt_factor,
        p.substeps_per_window,
        p.min_points_per_wavelength,
        p.ppw_limiting_layer,
        p.dt_limiting_layer
    )
}

fn key_of(s: &SoilSpec) -> String {
    match s.validate() {
        Err(e) => {
            println!("  rejected: {e}");
            e.key
        }
        Ok(()) => "ok".into(),
    }
}

#[test]
fn bad_input_names_the_key() {
    let mut s = example();
    s.layers[1].thickness_m = 0.0;
    assert_eq!(key_of(&s), "soil.layer[1].thickness_m");
    let mut s = example();
    s.layers[2].poisson = Some(0.5);
    assert_eq!(key_of(&s), "soil.layer[2].poisson");
    let mut s = example();
    s.layers[0].poisson = Some(-1.0);
    assert_eq!(key_of(&s), "soil.layer[0].poisson");
    let mut s = example();
    s.pavement.as_mut().unwrap().layers[0].vp_m_s = Some(2000.0);
    assert_eq!(key_of(&s), "soil.pavement.layer[0]");
    let mut s = example();
    s.footprint_x_m = 7.0;
    assert_eq!(key_of(&s), "soil.footprint_x_m");
    let mut s = example();
    s.order = 3;
    assert_eq!(key_of(&s), "soil.order");
    let mut s = example();
    s.damping = rayleigh(0.03, 10.0, 5.0);
    assert_eq!(key_of(&s), "soil.damping.f2_hz");
    let q = |ratio: f64, f1: f64, f2: f64, m: Option<usize>| DampingSpec {
        mechanisms: m,
        ..constant_q(ratio, f1, f2, None)
    };
    for (d, key) in [
        (q(0.0, 5.0, 40.0, None), "soil.damping.ratio"),
        (q(0.5, 5.0, 40.0, None), "soil.damping.ratio"),
        (q(f64::NAN, 5.0, 40.0, None), "soil.damping.ratio"),
        (q(0.03, 40.0, 40.0, None), "soil.damping.f2_hz"),
        (q(0.03, 0.0, 40.0, None), "soil.damping.f1_hz"),
        (q(0.03, 5.0, 40.0, Some(0)), "soil.damping.mechanisms"),
        (q(0.03, 5.0, 40.0, Some(6)), "soil.damping.mechanisms"),
        (
            DampingSpec {
                f1_hz: None,
                ..q(0.03, 5.0, 40.0, None)
            },
            "soil.damping.f1_hz",
        ),
        (
            DampingSpec {
                kind: DampingKind::Rayleigh,
                ..q(0.03, 5.0, 40.0, Some(3))
            },
            "soil.damping.mechanisms",
        ),
        (q(0.03, 5.0, 40.0, Some(2)), "ok"),
    ] {
        let mut s = example();
        s.damping = d;
        assert_eq!(key_of(&s), key);
    }
    let mut s = example();
    s.h_m = -1.0;
    assert_eq!(key_of(&s), "soil.h_m");
    let mut s = example();
    s.y_max_m = s.y_min_m;
    assert_eq!(key_of(&s), "soil.y_max_m");
    let mut s = example();
    s.layers.clear();
    assert_eq!(key_of(&s), "soil.layer");
    // receivers outside the grid
    let s = example();
    for (r, key) in [
        (
            ReceiverSpec {
                name: "far".into(),
                x_m: 31.0,
                y_m: 0.0,
                depth_m: 0.0,
            },
            ".x_m",
        ),
        (
            ReceiverSpec {
                name: "neg".into(),
                x_m: -1.0,
                y_m: 0.0,
                depth_m: 0.0,
            },
            ".x_m",
        ),
        (
            ReceiverSpec {
                name: "y".into(),
                x_m: 1.0,
                y_m: 11.0,
                depth_m: 0.0,
            },
            ".y_m",
        ),
        (
            ReceiverSpec {
                name: "deep".into(),
                x_m: 1.0,
                y_m: 0.0,
                depth_m: 16.0,
            },
            ".depth_m",
        ),
    ] {
        match plan(&s, &[r], 0.0005) {
            Err(BuildError::Spec(e)) => {
                println!("  rejected: {e}");
                assert!(
                    e.key.starts_with("receiver[0]") && e.key.ends_with(key),
                    "{}",
                    e.key
                );
            }
            other => panic!("expected a receiver error, got {other:?}"),
        }
    }
    // too coarse
    let mut s = example();
    s.h_m = 0.5;
    match plan(&s, &[], 0.0005) {
        Err(e @ BuildError::UnderResolved { .. }) => {
            let m = e.to_string();
            println!("  rejected: {m}");
            assert!(m.contains("loam 1") && m.contains("h_m <= 0.33"), "{m}");
        }
        other => panic!("expected under-resolved, got {other:?}"),
    }
    s.allow_under_resolved = true;
    assert!(plan(&s, &[], 0.0005).is_ok());
    // unknown keys and ambiguous layer data are refused by the parser
    let bad = EXAMPLE.replace("cfl_safety = 0.9", "cfl_safty = 0.9");
    let e = toml::from_str::<SoilSpec>(&bad).unwrap_err().to_string();
    println!("  rejected: {e}");
    assert!(e.contains("cfl_safty"));
    let e = toml::from_str::<SoilSpec>(&EXAMPLE.replace("h_m = 0.25", "h_m = 0.25\nh_mm = 1"))
        .unwrap_err()
        .to_string();
    assert!(e.contains("h_mm"));
    // bad window
    assert!(matches!(
        plan(&example(), &[], 0.0),
        Err(BuildError::Window { .. })
    ));
}

/// A small homogeneous box (x to 3 m, y within +-3 m, 2 m deep, 4 absorbing
/// cells) at 40 Hz.
fn small_box() -> SoilSpec {
    let mut s = base(0.25, 400.0, 200.0, 2000.0, 40.0);
    set_box(&mut s, 3.0, 3.0, 2.0);
    s.pml_cells = 4;
    s
}

fn small_sim(domain: Domain) -> Simulation {
    let mut s = small_box();
    s.domain = domain;
    s.layers = vec![layer_e(1.0, 300.0, 0.3, 1900.0)];
    s.pavement = Some(PavementSpec {
        width_m: 2.0,
        layers: vec![layer_e(0.15, 9150.0, 0.33, 2100.0)],
    });
    s.allow_under_resolved = true;
    Simulation::build(&s, &[], 1e-3, Parallelism::Sequential).unwrap()
}

fn total(src: &[crate::PointSource]) -> f64 {
    src.iter().map(|p| p.weight).sum()
}

#[test]
fn footprint_force_is_conserved_at_any_position() {
    let sim = small_sim(Domain::Full);
    let mut seed = 12345u64;
    let mut rnd = || {
        seed = seed
            .wrapping_mul(6364136223846793005)
            .wrapping_add(1442695040888963407);
        (seed >> 11) as f64 / (1u64 << 53) as f64
    };
    for _ in 0..500 {
        let (fx, fy) = (0.6 * rnd(), 0.6 * rnd());
        let l = WheelLoad {
            wheel: crate::WheelId::default(),
            x_m: -1.5 + 3.0 * rnd(),
            y_m: -1.5 + 3.0 * rnd(),
            force_n: 1e4 * (0.1 + rnd()),
            footprint_x_m: fx,
            footprint_y_m: fy,
        };
        let s = total(&sim.discretise(&[l]));
        assert!(
            (s - l.force_n).abs() < 1e-12 * l.force_n,
            "{s} vs {}",
            l.force_n
        );
    }
    // half domain: a footprint straddling x = 0 contributes exactly half
    let half = small_sim(Domain::Half);
    for x in [0.0, 0.0] {
        let l = wheel(x, 0.37, 1e4);
        assert!((total(&half.discretise(&[l])) - 5e3).abs() < 1e-9);
    }
    let l = wheel(1.0, 0.37, 1e4);
    assert!((total(&half.discretise(&[l])) - 1e4).abs() < 1e-9);
}

#[test]
fn moving_load_has_no_jumps() {
    let sim = small_sim(Domain::Full);
    let h = 0.25;
    for (fx, fy) in [(0.3, 0.3), (0.1, 0.05), (0.0, 0.0)] {
        let step = h / 1000.0;
        let f = 1e4;
        let mut prev: Option<HashMap<usize, f64>> = None;
        let mut worst: f64 = 0.0;
        for n in 0..3000 {
            let l = WheelLoad {
                wheel: crate::WheelId::default(),
                x_m: 0.4 + 0.3 * n as f64 * step,
                y_m: -0.7 + n as f64 * step,
                force_n: f,
                footprint_x_m: fx,
                footprint_y_m: fy,
            };
            let mut m = HashMap::new();
            for p in sim.discretise(&[l]) {
                *m.entry(p.index).or_insert(0.0) += p.weight;
            }
            if let Some(pm) = &prev {
                for k in m.keys().chain(pm.keys()) {
                    let d = (m.get(k).unwrap_or(&0.0) - pm.get(k).unwrap_or(&0.0)).abs();
                    worst = worst.max(d);
                }
            }
            prev = Some(m);
        }
        // Lipschitz bound: each 1D weight changes by at most step/min(w, h)
        let bound = f * 1.3 * step / f64::min(if fx > 0.0 { fx.min(fy) } else { h }, h);
        println!(
            "moving load footprint {fx}x{fy}: largest node-force change per {step} m step {worst:.3} N (bound {bound:.3} N)"
        );
        assert!(worst <= bound);
    }
}

#[test]
fn blow_up_is_reported_with_step_and_location() {
    let mut s = small_box();
    s.blowup_check_steps = 1;
    let mut sim = Simulation::build(&s, &[], 1e-3, Parallelism::Sequential).unwrap();
    let bad = wheel(1.0, 0.5, f64::NAN);
    let err = sim.advance_window(&[bad], &[bad], 200).unwrap_err();
    println!("blow-up: {err}");
    assert_eq!(err.step, 1);
    assert!(
        (err.x_m - 1.0).abs() < 0.5 && (err.y_m - 0.5).abs() < 0.5 && err.depth_m < 0.5,
        "{err}"
    );
}

#[test]
fn reset_returns_to_rest_and_repeats_exactly() {
    let mut s = small_box();
    s.damping = rayleigh(0.03, 5.0, 40.0);
    let rec = [ReceiverSpec {
        name: "a".into(),
        x_m: 1.5,
        y_m: 0.0,
        depth_m: 0.0,
    }];
    let mut sim = Simulation::build(&s, &rec, 1e-3, PAR).unwrap();
    let n = sim.substeps_per_window();
    let a = wheel(0.5, -1.0, 1e4);
    let b = WheelLoad {
        y_m: 1.0,
        force_n: 2e4,
        ..a
    };
    let run = |sim: &mut Simulation| {
        for _ in 0..5 {
            sim.advance_window(&[a], &[b], n).unwrap();
        }
        (
            sim.traces()[0].vz.clone(),
            sim.surface_motion(&[(0.5, 0.0)])[0],
            sim.surface_peak_velocity(),
        )
    };
    let (v1, m1, p1) = run(&mut sim);
    assert!((sim.time_s() - 5e-3).abs() < 1e-12);
    sim.reset();
    assert_eq!(sim.time_s(), 0.0);
    assert!(sim.traces()[0].vz.is_empty());
    let (v2, m2, p2) = run(&mut sim);
    assert_eq!(v1, v2);
    assert_eq!(m1, m2);
    assert_eq!(p1.peak_speed_m_s, p2.peak_speed_m_s);
    // pushing down moves the surface under the load down (z up)
    assert!(m1.uz_m < 0.0, "{m1:?}");
    assert!(
        p1.peak_vz_m_s
            .iter()
            .all(|&v| v <= p1.peak_speed_m_s.iter().cloned().fold(0.0, f64::max) + 1e-30)
    );
}

/// Constant Q on the validation ground: the stable step is nearly the
/// undamped one (Rayleigh's beta term cuts it ~9x); memory is stated. The
/// full model (3 mechanisms, 18 fields) against Rayleigh's 6 fields; the
/// default, coarse grained, has 6 too.
#[test]
fn constant_q_keeps_the_time_step() {
    let ray = plan(&example(), &[], 0.0005).unwrap();
    let constant_q = EXAMPLE.replace("\"rayleigh\"", "\"constant-q\"");
    let toml_q: SoilSpec =
        toml::from_str(&constant_q.replace("[damping]\n", "[damping]\nmemory = \"full\"\n"))
            .unwrap();
    assert_eq!(toml_q.damping.kind, DampingKind::ConstantQ);
    let q = plan(&toml_q, &[], 0.0005).unwrap();
    println!("rayleigh   {}", serde_json_like(&ray));
    println!("constant-q {}", serde_json_like(&q));
    println!(
        "constant-q: mechanisms at {:?} Hz, Y {:?}, M_U / M {:.4}, fit error <= {:.2}% over the band",
        q.q_relaxation_hz,
        q.q_weights,
        q.q_modulus_factor,
        100.0 * q.q_fit_max_error
    );
    assert_eq!(q.q_relaxation_hz.len(), 3);
    assert!(q.damping_dt_factor > 0.95 && q.damping_dt_factor < 1.0);
    assert!(ray.damping_dt_factor < 0.2);
    assert!(q.q_fit_max_error < 0.05);
    // the damping's fields hold the grid's own nodes, without the halo
    let per_field = q.cells * 4;
    assert_eq!(q.memory_bytes - ray.memory_bytes, 12 * per_field);
    let default: SoilSpec = toml::from_str(&constant_q).unwrap();
    let cg = plan(&default, &[], 0.0005).unwrap();
    assert!(cg.q_coarse_grained && !q.q_coarse_grained);
    assert_eq!(cg.memory_bytes, ray.memory_bytes);
    assert!(cg.damping_dt_factor > 0.9 && cg.q_cube_harmonic_error < 0.05);
    // a mechanism count asks for the full model
    let three: SoilSpec =
        toml::from_str(&constant_q.replace("[damping]\n", "[damping]\nmechanisms = 3\n")).unwrap();
    assert!(!plan(&three, &[], 0.0005).unwrap().q_coarse_grained);
}
