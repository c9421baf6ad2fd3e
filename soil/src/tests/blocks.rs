//! Grid blocks coarsening with depth: plane waves across the interface
//! (closed form: a homogeneous medium transmits everything and reflects
//! nothing), a point source seen through the interface at oblique
//! incidence against the uniform fine grid, the layout rules, and long-run
//! stability on the validation ground.

use super::{
    PAR, base, constant_q, periodic_column, point_load, ricker, run_load, set_box, surface_line,
    wheel,
};
use crate::spec::{BlockSpec, Domain, GridKind, LayerSpec, PavementSpec, SoilSpec};
use crate::{Parallelism, ReceiverSpec, Simulation, WheelLoad};

pub(super) fn blocks(list: &[(f64, usize)]) -> crate::spec::GridSpec {
    crate::spec::GridSpec {
        kind: GridKind::Blocks,
        blocks: list
            .iter()
            .map(|&(top_m, factor)| BlockSpec { top_m, factor })
            .collect(),
        // one step for all blocks: the spatial interface alone
        time_stepping: Some(crate::spec::TimeStepping::Global),
    }
}

/// A laterally periodic column (plane waves travelling in depth).
pub(super) fn column(h: f64, depth: f64) -> SoilSpec {
    periodic_column(base(h, 400.0, 200.0, 2000.0, 30.0), 6.0, depth)
}

fn rec(name: &str, depth_m: f64) -> ReceiverSpec {
    ReceiverSpec {
        name: name.into(),
        x_m: 0.0,
        y_m: 0.0,
        depth_m,
    }
}

/// Traces (component c: 0 vx, 2 vz) at the receivers of a plane pulse
/// started as a Gaussian velocity profile exp(-((d - 5 m) / w)^2) (half of
/// it travels down, half up to the free surface and back).
fn plane_pulse(
    spec: &SoilSpec,
    c: usize,
    w: f64,
    recs: &[ReceiverSpec],
    t_end: f64,
) -> Vec<Vec<f64>> {
    let mut sim = Simulation::build(spec, recs, 1e-3, Parallelism::Sequential).unwrap();
    let d0 = 5.0;
    sim.set_v_profile(c, |d| (-((d - d0) / w).powi(2)).exp());
    let n = (t_end / sim.dt_s()).ceil() as usize;
    for _ in 0..n {
        sim.step_with(&[]).unwrap();
    }
    sim.traces()
        .iter()
        .map(|t| if c == 0 { t.vx.clone() } else { t.vz.clone() })
        .collect()
}

/// Normal incidence, P (vz) and S (vx) plane pulses, factor 2 and 3: the
/// downgoing half of the pulse arrives below the interface with the closed
/// form's peak (half the initial one; the receiver sits on a node of the
/// coarse block, so no interpolation lowers it), and nothing comes back
/// above it: the trace there equals the uniform grid's within 1 % of the
/// incident peak.
#[test]
fn plane_waves_cross_the_interface() {
    plane_wave_bounds();
}

/// The checks of [`plane_waves_cross_the_interface`] (also run with the
/// deeper block at its own step, `tests::multirate`).
pub(super) fn plane_wave_bounds() {
    let h = 0.25;
    for (c, name, speed) in [(2, "P", 400.0), (0, "S", 200.0)] {
        let uni = column(h, 40.0);
        for factor in [2usize, 3] {
            // a node of the component in the coarse block (top at 10 m)
            let below = match (c, factor) {
                (2, 2) => 18.25,
                (2, _) => 17.875,
                _ => 19.0,
            };
            let recs = [rec("above", 2.0), rec("below", below)];
            // three coarse cells wide: at f_max the coarse block keeps
            // about 9 points per shear wavelength, as the scenarios do
            let w = 3.0 * h * factor as f64;
            let t_end = (below - 5.0 + 2.5 * w) / speed;
            let reference = plane_pulse(&uni, c, w, &recs, t_end);
            let mut sp = uni.clone();
            sp.grid = blocks(&[(10.0, factor)]);
            let got = plane_pulse(&sp, c, w, &recs, t_end);
            let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
            // above: any difference from the uniform grid is the interface
            // echo of the downgoing half (it reaches 2 m at 13 m / c)
            let refl = reference[0]
                .iter()
                .zip(&got[0])
                .map(|(a, b)| (a - b).abs())
                .fold(0.0, f64::max)
                / 0.5;
            let trans = peak(&got[1]) / 0.5 - 1.0;
            let trans_uni = peak(&reference[1]) / 0.5 - 1.0;
            println!(
                "{name} factor {factor}: transmitted peak / closed form - 1 = {trans:+.5} \
                 (uniform grid {trans_uni:+.5}), largest difference above the interface \
                 {refl:.5} of the incident peak"
            );
            assert!(
                trans.abs() < 0.01,
                "{name} factor {factor}: transmission {trans}"
            );
            assert!(refl < 0.01, "{name} factor {factor}: reflection {refl}");
        }
    }
}

/// A plane wave packet at `theta_deg` from the vertical, travelling down
/// through a factor-2 interface in a homogeneous medium (vp 400, vs 200
/// m/s), laterally periodic so that the packet is a plane wave in x: the
/// traces at a receiver above the interface (left by the incident packet
/// before any echo returns, and kept until every echo, converted ones
/// included, has passed it) and at one in the coarse block, for the
/// uniform fine grid and for the blocks.
struct Oblique {
    /// Above the interface: the largest difference of vx and vz, blocks
    /// minus uniform, over the incident packet's peak speed there. Below
    /// it: the peaks of vx and vz (m/s), blocks and uniform (vz corrected
    /// for its interpolation).
    echo: f64,
    below_blocks: [f64; 2],
    below_uniform: [f64; 2],
    /// The closed form's peaks of vx and vz at the receivers below
    /// ([`Packet`], m/s).
    exact: [f64; 2],
}

/// A one-way plane-wave packet of one wave type in a homogeneous medium,
/// laterally periodic (horizontal wavenumber `kx`): a sum of plane waves
/// of vertical wavenumbers q > 0, each with its own direction n_q =
/// (kx, 0, q) / |k|, its own polarisation (n_q for P, n_q turned by 90
/// degrees in the x-depth plane for SV), its own frequency c |k| and the
/// stress that makes it travel down alone. The weights are the Fourier
/// transform of the envelope exp(-((d - d0) / w)^2) about the central
/// wavenumber `kz`, kept for q > 0 only (every mode goes down; with w one
/// vertical wavelength the weight dropped at q <= 0 is below 6e-5 of the
/// peak). The sum is the closed form of the initial-value problem at any
/// time: no part of the packet leaves as the other wave type or upwards,
/// which a single polarisation under an envelope does.
struct Packet {
    /// Horizontal wavenumber (1/m).
    kx: f64,
    /// Depth of the envelope's centre at t = 0 (m).
    d0: f64,
    modes: Vec<Mode>,
}

/// One plane wave of [`Packet`]: weight `a` (m/s per unit amplitude),
/// vertical wavenumber `q` (1/m), angular frequency `omega` (rad/s),
/// polarisation `p` (x, y, depth) and stress per unit velocity `s` (Pa
/// s/m; sxx, syy, szz, sxy, sxz, syz).
struct Mode {
    a: f64,
    q: f64,
    omega: f64,
    p: [f64; 3],
    s: [f64; 6],
}

impl Packet {
    /// Wavenumbers `kx`, `kz` (1/m), envelope half-width `w` and centre
    /// `d0` (m), wave speed `c` (vp or vs, m/s) of an SV (`s_wave`) or P
    /// packet, Lamé constants `lam`, `mu` (Pa); the modes are spaced so
    /// that the sum repeats only beyond four times `depth_m` (m).
    #[allow(clippy::too_many_arguments)]
    fn new(
        kx: f64,
        kz: f64,
        w: f64,
        d0: f64,
        c: f64,
        s_wave: bool,
        lam: f64,
        mu: f64,
        depth_m: f64,
    ) -> Self {
        let dq = std::f64::consts::TAU / (4.0 * depth_m);
        let q_max = kz + 10.0 / w;
        let pairs = [(0, 0), (1, 1), (2, 2), (0, 1), (0, 2), (1, 2)];
        let modes = (1..)
            .map(|m| m as f64 * dq)
            .take_while(|&q| q <= q_max)
            .map(|q| {
                let k = (kx * kx + q * q).sqrt();
                let n = [kx / k, 0.0, q / k];
                let p = if s_wave { [n[2], 0.0, -n[0]] } else { n };
                let np = n[0] * p[0] + n[2] * p[2];
                // sigma_ij = -C_ijkl n_k p_l v / c for v = p g(n.r - c t)
                let s = pairs.map(|(i, j)| {
                    let delta = if i == j { 1.0 } else { 0.0 };
                    -(lam * delta * np + mu * (n[i] * p[j] + n[j] * p[i])) / c
                });
                let a = dq * w / (2.0 * std::f64::consts::PI.sqrt())
                    * (-((q - kz) * w / 2.0).powi(2)).exp();
                Mode {
                    a,
                    q,
                    omega: c * k,
                    p,
                    s,
                }
            })
            .collect();
        Packet { kx, d0, modes }
    }

    /// Component `comp` (0-2 velocity in m/s, 3-8 stress in Pa, grid axes)
    /// at `x` and depth `d` (m) and time `t` (s).
    fn at(&self, comp: usize, x: f64, d: f64, t: f64) -> f64 {
        self.modes
            .iter()
            .map(|m| {
                let f = if comp < 3 { m.p[comp] } else { m.s[comp - 3] };
                m.a * f * (self.kx * x + m.q * (d - self.d0) - m.omega * t).cos()
            })
            .sum()
    }
}

fn oblique_packet(theta_deg: f64, s_wave: bool) -> Oblique {
    let (h, vp, vs, rho) = (0.25, 400.0, 200.0, 2000.0);
    let th = theta_deg.to_radians();
    // the period across x holds exactly one horizontal wavelength, a whole
    // number of metres (half of it a whole number of coarse cells, so that
    // the blocks keep the uniform grid's period): the wavelength along the
    // ray is then 4.9-5.4 m, 10-11 points in the coarse block (h 0.5 m)
    let lx = (4.9 / th.sin()).ceil();
    let lambda = lx * th.sin();
    let c = if s_wave { vs } else { vp };
    let k = std::f64::consts::TAU / lambda;
    let (kx, kz) = (k * th.sin(), k * th.cos());
    // the envelope in depth, 1/e half-width one vertical wavelength;
    // it is below 1e-4 of its peak at the interface and the free surface
    // (checked below)
    let lz = lambda / th.cos();
    let w = lz;
    let d0 = 3.2 * w;
    let iface = d0 + 3.2 * w;
    let iface = (iface / 0.5).ceil() * 0.5;
    let below_d = iface + 8.0 + 0.25;
    // the packet's front reaches the bottom PML after the receiver's peak
    let depth = below_d + 2.0 * w + 3.0;
    let mut spec = column(h, depth);
    spec.layers = vec![super::layer_v(1.0, vp, vs, rho)];
    spec.x_extent_m = lx / 2.0;
    spec.y_max_m = 2.0;
    spec.footprint_x_m = 0.3;
    spec.footprint_y_m = 0.3;
    // vx on a node of both grids; vz on a coarse node, midway between fine
    // nodes in x and depth (the uniform grid interpolates it linearly, which
    // lowers a plane wave by cos(kx h / 2) cos(kz h / 2))
    let x_vx = -lx / 2.0 + 0.5 * (lx / 2.0 / 0.5).ceil();
    let x_vz = -lx / 2.0 + 0.25 + 0.5 * ((lx / 2.0 - 0.25) / 0.5).ceil();
    let rec = |name: &str, x_m: f64, depth_m: f64| ReceiverSpec {
        name: name.into(),
        x_m,
        y_m: 0.0,
        depth_m,
    };
    let recs = [
        rec("above", 0.0, d0),
        rec("vx", x_vx, below_d - 0.25),
        rec("vz", x_vz, below_d),
    ];
    let (lam, mu) = (rho * (vp * vp - 2.0 * vs * vs), rho * vs * vs);
    let packet = Packet::new(kx, kz, w, d0, c, s_wave, lam, mu, depth);
    // the packet is where it should be: its tail at the free surface and
    // at the interface below 1e-4 of its peak
    // (the largest speed over a horizontal period, at depth d)
    let speed = |d: f64| {
        (0..8)
            .map(|i| {
                let x = lx * i as f64 / 8.0;
                (0..3)
                    .map(|m| packet.at(m, x, d, 0.0).powi(2))
                    .sum::<f64>()
                    .sqrt()
            })
            .fold(0.0, f64::max)
    };
    let tail = [speed(0.0), speed(iface)];
    let top = speed(d0);
    assert!(
        tail.iter().all(|&t| t < 1e-4 * top),
        "packet tail {tail:?} of peak {top}"
    );
    // The run lasts until the packet has passed the receivers below and
    // every echo the interface could send up has passed the one above: of
    // the same type, and of the other type where it propagates (the P of
    // an SV packet beyond asin(vs / vp) is evanescent). An echo's envelope
    // moves up at its vertical group speed c_e cos(theta_e) (Snell:
    // sin(theta_e) = c_e sin(theta) / c) and lasts as long as the
    // incident's, 2.5 w / (c cos(theta)) to its 1e-3 tail.
    let down = 1.0 / (c * th.cos());
    let last = 2.5 * w * down;
    let echo_end = [c, if s_wave { vp } else { vs }]
        .into_iter()
        .filter_map(|ce| {
            let sin_e = ce / c * th.sin();
            (sin_e < 1.0).then(|| (iface - d0) * (down + 1.0 / (ce * (1.0 - sin_e * sin_e).sqrt())))
        })
        .fold(0.0f64, f64::max)
        + last;
    let t_end = ((below_d - d0) * down + last).max(echo_end);
    let run = |spec: &SoilSpec| {
        let mut sim = Simulation::build(spec, &recs, 1e-3, PAR).unwrap();
        let dt = sim.dt_s();
        // velocities at -dt/2, stresses at 0 (the leapfrog's levels)
        sim.set_state(|comp, x, _y, d| {
            let t = if comp < 3 { -0.5 * dt } else { 0.0 };
            packet.at(comp, x, d, t)
        });
        for _ in 0..(t_end / dt).ceil() as usize {
            sim.step_with(&[]).unwrap();
        }
        sim.traces().to_vec()
    };
    let uni = run(&spec);
    let mut sb = spec.clone();
    sb.grid = blocks(&[(iface, 2)]);
    let blk = run(&sb);
    let peak = |v: &[f64]| v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    let diff = |a: &[f64], b: &[f64]| {
        a.iter()
            .zip(b)
            .map(|(x, y)| (x - y).abs())
            .fold(0.0, f64::max)
    };
    Oblique {
        // relative to the incident packet's peak speed there
        echo: diff(&uni[0].vx, &blk[0].vx).max(diff(&uni[0].vz, &blk[0].vz))
            / uni[0]
                .vx
                .iter()
                .zip(&uni[0].vz)
                .map(|(x, z)| x.hypot(*z))
                .fold(0.0, f64::max),
        below_blocks: [peak(&blk[1].vx), peak(&blk[2].vz)],
        below_uniform: [
            peak(&uni[1].vx),
            peak(&uni[2].vz) / ((kx * h / 2.0).cos() * (kz * h / 2.0).cos()),
        ],
        exact: {
            let times = &uni[1].time_s;
            let peak_at = |comp: usize, x: f64, d: f64| {
                times
                    .iter()
                    .map(|&t| packet.at(comp, x, d, t).abs())
                    .fold(0.0, f64::max)
            };
            [peak_at(0, x_vx, below_d - 0.25), peak_at(2, x_vz, below_d)]
        },
    }
}

/// Oblique plane-wave packets across a factor-2 interface in a homogeneous
/// medium, where the closed form reflects nothing and transmits
/// everything: the echo above the interface must stay below 1 % of the
/// incident peak speed, and the transmitted peaks must match the closed
/// form ([`Packet`]) and the uniform fine grid's within 1 %. The set-up
/// check: the uniform grid's peaks are the closed form's within 1 % too,
/// so the packet went down as the one-way wave it was started as. Returns
/// what failed.
pub(super) fn oblique_failures(s_wave: bool, angles: &[f64]) -> Vec<String> {
    let mut failed = vec![];
    let name = if s_wave { "SV" } else { "P" };
    for &theta in angles {
        let r = oblique_packet(theta, s_wave);
        println!(
            "{name} {theta} deg: echo {:.5}, below vx/vz blocks {:.4}/{:.4}, uniform {:.4}/{:.4}, closed form {:.4}/{:.4}",
            r.echo,
            r.below_blocks[0],
            r.below_blocks[1],
            r.below_uniform[0],
            r.below_uniform[1],
            r.exact[0],
            r.exact[1]
        );
        if r.echo >= 0.01 {
            failed.push(format!("{name} {theta} deg: echo {:.4}", r.echo));
        }
        for c in 0..2 {
            let checks = [
                ("blocks / closed form", r.below_blocks[c] / r.exact[c]),
                (
                    "blocks / uniform grid",
                    r.below_blocks[c] / r.below_uniform[c],
                ),
                (
                    "uniform grid / closed form",
                    r.below_uniform[c] / r.exact[c],
                ),
            ];
            for (what, ratio) in checks {
                if (ratio - 1.0).abs() >= 0.01 {
                    failed.push(format!(
                        "{name} {theta} deg, component {c}: {what} {ratio:.4}"
                    ));
                }
            }
        }
    }
    failed
}

/// P packets at 30, 45 and 60 degrees from the vertical. Measured: echo
/// 0.14-0.30 %, transmitted peaks within 0.25 % of the closed form (the
/// uniform grid's within 0.3 %).
#[test]
fn oblique_p_waves_cross_the_interface() {
    let failed = oblique_failures(false, &[30.0, 45.0, 60.0]);
    assert!(failed.is_empty(), "{failed:#?}");
}

/// SV packets at 40, 50 and 60 degrees (at 30 degrees, asin(vs / vp), the
/// P wave of the same horizontal slowness grazes). Measured: echo
/// 0.10-0.17 %, transmitted peaks within 0.2 % of the closed form.
#[test]
fn oblique_sv_waves_cross_the_interface() {
    let failed = oblique_failures(true, &[40.0, 50.0, 60.0]);
    assert!(failed.is_empty(), "{failed:#?}");
}

/// A homogeneous half-space under a surface point force (Lamb's problem):
/// the surface traces over a deeper interface and the buried receivers in
/// the coarse block, at 0 to 56 degrees from the source, see the uniform
/// fine grid's motion (whose convergence to Pekeris' closed form
/// `tests::lamb` shows).
#[test]
fn point_source_through_the_interface() {
    let (vs, rho, f0) = (200.0, 2000.0, 8.0);
    let vp = vs * 3f64.sqrt();
    let h = 0.625;
    let mut spec = base(h, vp, vs, rho, 16.0);
    set_box(&mut spec, 40.0, 20.0, 25.0);
    let mut recs = surface_line("s", &[15.0, 25.0]);
    for x in [0.0, 8.0, 18.0] {
        recs.push(ReceiverSpec {
            name: format!("b{x}"),
            x_m: x,
            y_m: 0.0,
            depth_m: 12.0,
        });
    }
    let run = |spec: &SoilSpec| {
        let mut sim = Simulation::build(spec, &recs, 1e-3, PAR).unwrap();
        let t0 = 1.2 / f0;
        run_load(&mut sim, point_load(), |t| 1e6 * ricker(t, f0, t0, 0), 0.45);
        println!(
            "{} cells, {} blocks",
            sim.plan().cells,
            sim.plan().blocks.len()
        );
        sim.traces().to_vec()
    };
    let uni = run(&spec);
    let mut sb = spec.clone();
    sb.grid = blocks(&[(5.0, 2)]);
    let blk = run(&sb);
    for (a, b) in uni.iter().zip(&blk) {
        let peak = |v: &[f64]| v.iter().fold(0.0f64, |m, x| m.max(x.abs()));
        let (rz, rx) = (
            peak(&b.vz) / peak(&a.vz) - 1.0,
            peak(&b.vx) / peak(&a.vx) - 1.0,
        );
        let num: f64 =
            a.vz.iter()
                .zip(&b.vz)
                .chain(a.vx.iter().zip(&b.vx))
                .map(|(p, q)| (p - q).powi(2))
                .sum();
        let den: f64 = a.vz.iter().chain(&a.vx).map(|p| p * p).sum();
        let rel = (num / den).sqrt();
        println!(
            "{}: peak vz, vx blocks / uniform - 1: {rz:+.4}, {rx:+.4}; relative rms difference {rel:.4}",
            a.name
        );
        // measured: peak vz within 0.5 %, vx within 1.9 %, RMS at most
        // 1.2 % (4-7 % RMS while the coarse block's CPML was weaker than
        // the fine block's)
        assert!(
            rz.abs() < 0.01 && rel < 0.02,
            "{}: vz {rz}, rms {rel}",
            a.name
        );
        if a.x_m > 0.0 {
            assert!(rx.abs() < 0.03, "{}: vx {rx}", a.name);
        }
    }
}

/// The ghost rows are fourth-order interpolation: a state cubic along each
/// axis (every field at its own staggered nodes) set in both blocks comes
/// out of the interface fills unchanged in the fine block's two rows below
/// the interface and the coarse block's two above it, near the lateral
/// ends too (one-sided stencils there), for factors 2 and 3.
#[test]
fn ghost_rows_hold_a_cubic_field() {
    let f = |c: usize, x: f64, y: f64, d: f64| {
        let c = c as f64;
        1.0 + 0.1 * c + 0.05 * x - 0.03 * y + 0.07 * d + 0.002 * x * y * d * (1.0 + c)
            - 0.001 * d * d * y
            + 2e-4 * x * x * x
            - 3e-4 * y * y * d
            + 1e-4 * d * d * d
    };
    for factor in [2, 3] {
        let mut spec = base(0.5, 400.0, 200.0, 2000.0, 10.0);
        spec.domain = Domain::Full;
        set_box(&mut spec, 6.0, 6.0, 12.0);
        spec.grid = blocks(&[(4.5, factor)]);
        let mut sim = Simulation::build(&spec, &[], 1e-3, PAR).unwrap();
        sim.set_state(f);
        for b in 0..2 {
            for c in 0..9 {
                let (g, off, a) = sim.block_field(b, c);
                let n = g.nz as isize;
                let rows = if b == 0 { [n, n + 1] } else { [-1, -2] };
                let (mut inner, mut edge) = (0.0f64, 0.0f64);
                for k in rows {
                    for j in 0..g.ny as isize {
                        for i in 0..g.nx as isize {
                            let want = f(
                                c,
                                g.x_of(i as f64 + off[0]),
                                g.y_of(j as f64 + off[1]),
                                g.z0 + (k as f64 + off[2]) * g.h,
                            );
                            let e = (a[g.idx(i, j, k)] as f64 - want).abs();
                            if i + 1 == g.nx as isize || j + 1 == g.ny as isize {
                                edge = edge.max(e);
                            } else {
                                inner = inner.max(e);
                            }
                        }
                    }
                }
                // f32 rounding of values up to about 3 (6e-8 relative);
                // the last node's half position of a coarse block lies past
                // the fine block's nodes and is extrapolated by one-sided
                // cubics, whose weights sum to about 30 in magnitude per
                // axis: 3 * 6e-8 * 30^2 = 1.6e-4 at a corner
                assert!(
                    inner < 1e-5 && edge < 2e-4,
                    "factor {factor}, block {b}, field {c}: ghost rows off by {inner:.3e} \
                     ({edge:.3e} at the outer edges)"
                );
            }
        }
    }
}

/// The absorbing layers are one medium across the blocks: every CPML node
/// of every block (integer and half positions, lateral layers and the
/// base) has the memory-variable coefficients of the uniform fine grid's
/// node at the same position. A coarse block's layer has fewer, larger
/// cells over the same metres, and its own ground is slower than the
/// pavement that sets the uniform grid's damping; scaling its profile by
/// either would make the layers differ from block to block, and the
/// waves running along them would reflect at every interface (measured
/// before this held: up to 21 % RMS difference from the uniform grid at
/// the surface 16 m from a point source, and the symmetry y -> -y broken by
/// 8 %).
#[test]
fn absorbing_layers_match_across_blocks() {
    // no rounding of the lateral extents: 14 / 0.25 and 16 / 0.25 cells
    // are multiples of the total factor, 12 / 0.25 + 12 is one of 4
    let spec = validation_ground(14.0, 8.0, 12.0);
    let blk = Simulation::build(&spec, &[], 1e-3, PAR).unwrap();
    let nb = blk.plan().blocks.len();
    assert!(nb >= 2, "the validation ground gets blocks");
    let mut us = spec.clone();
    us.grid = crate::spec::GridSpec::uniform();
    let uni = Simulation::build(&us, &[], 1e-3, PAR).unwrap();
    assert_eq!(blk.dt_s(), uni.dt_s());
    let reference = uni.pml_profile(0);
    let mut checked = 0;
    for b in 0..nb {
        for &(axis, pos, a, bb) in &blk.pml_profile(b) {
            // the half position past a block's last node lies outside the
            // domain
            let outer = reference
                .iter()
                .filter(|r| r.0 == axis)
                .fold(f64::NEG_INFINITY, |m, r| m.max(r.1));
            if pos > outer + 1e-9 {
                continue;
            }
            let found = reference
                .iter()
                .find(|r| r.0 == axis && (r.1 - pos).abs() < 1e-6);
            match found {
                Some(r) => assert!(
                    (r.2 - a).abs() < 1e-6 && (r.3 - bb).abs() < 1e-6,
                    "block {b}, {axis:?} {pos} m: (a, b) = ({a}, {bb}), uniform ({}, {})",
                    r.2,
                    r.3
                ),
                // a coarse half position between the uniform layer's inner
                // edge and its own: undamped, as on the uniform grid
                None => assert_eq!(a, 0.0, "block {b}, {axis:?} {pos} m is damped"),
            }
            checked += 1;
        }
    }
    println!("{checked} CPML nodes in {nb} blocks match the uniform grid's");
}

/// The validation ground (physics.md section 5) under the automatic
/// layout: one block twice as coarse from 2.0 m (two of its cells below
/// the top of loam 3, which keeps 10.5 points per wavelength at 0.5 m),
/// every block keeping at least 10 points per wavelength (the top block
/// has 10.6).
#[test]
fn auto_layout_of_the_validation_ground() {
    let spec = validation_ground(14.0, 8.0, 15.0);
    let plan = crate::plan(&spec, &[], 5e-4).unwrap();
    let b = &plan.blocks;
    for x in b {
        println!(
            "block {:.2}-{:.2} m, h {} m, {:?} nodes, ppw {:.2} ({})",
            x.top_m, x.bottom_m, x.h_m, x.nodes, x.min_points_per_wavelength, x.ppw_limiting_layer
        );
    }
    assert_eq!(b.len(), 2);
    assert!((b[1].top_m - 2.0).abs() < 1e-9 && (b[1].h_m - 0.5).abs() < 1e-12);
    assert!(b[1].min_points_per_wavelength >= 10.0);
    let mut uni = spec.clone();
    uni.grid = crate::spec::GridSpec::uniform();
    let pu = crate::plan(&uni, &[], 5e-4).unwrap();
    println!("cells: uniform {}, blocks {}", pu.cells, plan.cells);
    assert!(plan.cells * 5 < pu.cells * 2);
    assert_eq!(plan.dt_s, pu.dt_s, "the pavement sets the step of both");
}

/// The automatic layout keeps a coarse block's two ghost rows inside one
/// layer: on the validation ground at h = 0.5 m for 20 Hz (the CI's coarse
/// case) the block at h = 1 m may not start 2 cells below the top of loam 3
/// (3.0 m, with layer 4's top at 2.5 m between its ghost rows and its
/// top; that layout blew up after 0.5 s), so it starts 2 cells below the
/// top of layer 4, at 4.5 m.
#[test]
fn auto_layout_keeps_the_ghost_rows_in_one_layer() {
    let mut spec = validation_ground(14.0, 8.0, 10.0);
    spec.h_m = 0.5;
    spec.f_max_hz = 20.0;
    spec.damping.f2_hz = Some(20.0);
    let plan = crate::plan(&spec, &[], 5e-4).unwrap();
    let b = &plan.blocks;
    assert_eq!(b.len(), 2, "{b:#?}");
    assert!((b[1].top_m - 4.5).abs() < 1e-9, "{:?}", b[1]);
    assert!((b[1].h_m - 1.0).abs() < 1e-12);
}

/// A block interface with a layer's top between the block's first ghost
/// row and its top (the layout both blow-ups met so far had) is warned
/// about in the plan, with the key and the depth the automatic blocks
/// would keep; the automatic layout and blocks clear of it are not: the
/// CI's coarse validation case, where a block of 1 m cells from 3.0 m has
/// layer 4's top (2.5 m) between its ghost row at 2.0 m and its top.
#[test]
fn an_interface_across_a_layer_top_is_warned_about() {
    let mut spec = validation_ground(14.0, 8.0, 10.0);
    spec.h_m = 0.5;
    spec.f_max_hz = 20.0;
    spec.damping.f2_hz = Some(20.0);
    let warnings = |spec: &SoilSpec| crate::plan(spec, &[], 5e-4).unwrap().block_warnings;
    assert_eq!(
        warnings(&spec),
        Vec::<String>::new(),
        "the automatic blocks"
    );
    spec.grid = blocks(&[(3.0, 2)]);
    let w = warnings(&spec);
    assert_eq!(w.len(), 1, "{w:?}");
    for part in [
        "soil.grid.block[0].top_m = 3 m",
        "layer 'layer 4' begins at 2.5 m",
        "ghost row (2 m)",
        "top_m >= 4.5 m",
    ] {
        assert!(w[0].contains(part), "{part}: {}", w[0]);
    }
    for top in [3.5, 4.0, 4.5] {
        spec.grid = blocks(&[(top, 2)]);
        assert_eq!(warnings(&spec), Vec::<String>::new(), "top_m = {top}");
    }
}

/// Bad layouts are refused with the key named.
#[test]
fn bad_layouts_name_their_key() {
    let mut spec = validation_ground(14.0, 8.0, 15.0);
    for (list, key) in [
        (vec![(3.5, 4)], "soil.grid.block[0].factor"),
        (vec![(0.5, 2)], "soil.grid.block[0].top_m"),
        (vec![(3.6, 2)], "soil.grid.block[0].top_m"),
        (vec![(14.0, 2)], "soil.grid.block[0].top_m"),
        (vec![(3.5, 2), (8.5, 2)], "soil.pml_cells"),
    ] {
        spec.grid = blocks(&list);
        let e = crate::plan(&spec, &[], 5e-4).unwrap_err().to_string();
        assert!(e.contains(key), "{list:?}: {e}");
    }
}

/// The validation ground of physics.md section 5, constant Q (3 %): the
/// layers and the pavement of [`super::input::EXAMPLE`], unnamed (the plan
/// then names them by their place, "pavement 1" and so on).
pub(crate) fn validation_ground(x_extent: f64, y_half: f64, depth: f64) -> SoilSpec {
    let mut s = base(0.25, 400.0, 200.0, 2000.0, 40.0);
    set_box(&mut s, x_extent, y_half, depth);
    s.damping = constant_q(0.03, 2.0, 40.0, None);
    let unnamed = |layers: Vec<LayerSpec>| -> Vec<LayerSpec> {
        layers
            .into_iter()
            .map(|l| LayerSpec { name: None, ..l })
            .collect()
    };
    let example = super::input::example();
    s.layers = unnamed(example.layers);
    s.pavement = example.pavement.map(|p| PavementSpec {
        layers: unnamed(p.layers),
        ..p
    });
    s.grid.kind = GridKind::Auto;
    s
}

/// Energy after the source stops, every `every` steps, on the validation
/// ground with the automatic blocks in a box `x_extent` from the road
/// centre and +-`y_half` along it: the CPML crosses the interface on four
/// sides and the bottom layer is in the coarse block.
fn stability(steps: usize, every: usize, x_extent: f64, y_half: f64) -> Vec<f64> {
    stability_of(&validation_ground(x_extent, y_half, 9.0), steps, every)
}

/// [`stability`] on the ground `spec`: a Ricker load for 0.15 s, then the
/// energy every `every` steps (of the top block's step) until `steps`.
pub(super) fn stability_of(spec: &crate::spec::SoilSpec, steps: usize, every: usize) -> Vec<f64> {
    let mut sim = Simulation::build(spec, &[], 1e-3, PAR).unwrap();
    assert!(sim.plan().blocks.len() >= 2);
    let load = wheel(0.5, 0.0, 1e5);
    let (f0, t0) = (20.0, 0.06);
    let dt = sim.dt_s();
    let src_steps = (0.15 / dt) as usize;
    let mut out = vec![];
    for n in 0..steps {
        let t = n as f64 * dt;
        let src = if n < src_steps {
            let l = WheelLoad {
                force_n: 1e5 * ricker(t, f0, t0, 0),
                ..load
            };
            sim.discretise(&[l])
        } else {
            vec![]
        };
        if n >= src_steps && (n - src_steps).is_multiple_of(every) {
            out.push(sim.step_energy_all(&src).unwrap());
        } else {
            sim.step_with(&src).unwrap();
        }
    }
    out
}

pub(super) fn assert_never_grows(e: &[f64]) {
    let first = e[0];
    let mut low = first;
    for (i, &x) in e.iter().enumerate() {
        assert!(x.is_finite(), "energy not finite at sample {i}");
        assert!(
            x <= low * (1.0 + 1e-3) + 1e-12 * first,
            "energy grew at sample {i}: {x:.4e} after {low:.4e}"
        );
        low = low.min(x);
    }
    println!(
        "energy after the source: {:.4e} -> {:.4e} over {} samples",
        first,
        e[e.len() - 1],
        e.len()
    );
}

/// [`assert_never_grows`], and the energy at the end below 1e-9 of the
/// first sample: the floor a run that loses its waves through the
/// absorbing layers reaches.
pub(super) fn assert_decays(e: &[f64]) {
    assert_never_grows(e);
    assert!(e[e.len() - 1] < 1e-9 * e[0], "{e:?}");
}

/// 20,000 steps (0.77 s of ground motion) in a box of x 4 m, y +-3 m
/// (the pavement, 3.1 m from the centre, inside it; 6 m and +-5 m until
/// 2026-12-19, cut for the CI budget: 0.6 times the cells; the CPMLs
/// around it are the same).
#[test]
fn blocks_stable_on_the_validation_ground() {
    assert_never_grows(&stability(20_000, 500, 4.0, 3.0));
}

/// The interface above a material contrast: the validation ground without
/// its pavement, 12 m deep, the coarse block from 2.0 m, one coarse cell
/// above layer 4 (vp 983 m/s under loam 3's 417). With plain restriction
/// the energy grew again from 3,000 steps after the source, sevenfold
/// every 500 steps; with the filter in depth alone on the row next to the
/// interface it grew from 8,000 steps, 20 times by 12,000 and 1e9 times by
/// 28,500. With the restriction filtered along x, y and depth
/// ([`crate::fd::interface`]) 16,000 steps (1.6 s) decay to a floor of
/// 5e-11 of the start (asserted below 1e-9).
#[test]
fn blocks_stable_with_a_contrast_below_the_interface() {
    let mut s = validation_ground(6.0, 5.0, 12.0);
    s.pavement = None;
    s.grid.kind = GridKind::Blocks;
    s.grid.blocks = vec![crate::spec::BlockSpec {
        top_m: 2.0,
        factor: 2,
    }];
    let e = stability_of(&s, 16_000, 500);
    assert_decays(&e);
}

/// The long run: 200,000 steps (7.7 s of ground motion) in the larger box
/// (x 6 m, y +-5 m).
#[test]
#[ignore = "about 10 minutes on 2 cores"]
fn blocks_stable_on_the_validation_ground_long() {
    assert_never_grows(&stability(200_000, 2_000, 6.0, 5.0));
}
