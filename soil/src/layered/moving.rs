//! Receiver velocities under moving wheel loads, by superposition of point
//! Green's functions in the frequency domain.
//!
//! The displacement spectrum at a receiver is the Fourier integral of the
//! force times the Green's function at the wheel's current distance,
//! `u(omega) = sum_n F_n G(r_n, omega) exp(-i omega n dt)` summed over the
//! wheels: the load is applied where the wheel is at each sample (no
//! lumping of the path into points, whose stepping would add the spurious
//! frequencies `v / spacing` and their harmonics). Velocity = `i omega`
//! displacement; an inverse FFT (zero-padded by a tail long enough for the
//! waves to leave, so that wrap-around is negligible) gives the time
//! history. Frequencies above `f_max_hz` are dropped, with a cosine taper
//! over the top `taper_fraction` of the band (a band-limited response rings
//! for about `1 / (taper_fraction f_max)` on either side of a sudden change).
//!
//! The Green's functions come from a table in r per frequency, computed
//! once and shared by all wheels, receivers and load cases (see
//! [`receiver_velocities_cases`]: a speed sweep pays for the thin-layer
//! eigenproblems once). The table nodes depend only on the frequency and the
//! options, never on the loads, so the result is linear in the loads to
//! round-off.
//!
//! The force at the first sample appears suddenly (as if the vehicle
//! appeared there): start the histories with the vehicle far from the
//! receivers, or ramp the force on.

use num_complex::Complex64;
use rayon::prelude::*;
use rustfft::FftPlanner;
use std::f64::consts::PI;

use super::{FrequencyResponse, LayeredError, LayeredGround, SurfaceGreen};
use crate::output::Trace;
use crate::spec::ReceiverSpec;

/// One wheel's sampled history (all vectors of the same length, sample n at
/// time n dt).
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WheelHistory {
    /// Transverse position (m).
    pub x_m: Vec<f64>,
    /// Longitudinal position (m).
    pub y_m: Vec<f64>,
    /// Vertical force on the ground (N), >= 0 pushing down.
    pub force_n: Vec<f64>,
}

/// All wheels, sampled at the same instants.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct WheelHistories {
    /// The wheels.
    pub wheels: Vec<WheelHistory>,
}

/// Options of [`receiver_velocities_with`].
#[derive(Debug, Clone, PartialEq)]
pub struct MovingLoadOptions {
    /// Zero padding after the record (s); default `2 r_max / vs_min + 1`.
    pub tail_s: Option<f64>,
    /// Green's function table: nodes per shortest wavelength
    /// (`0.85 vs_min / f`) where that is the finer condition (default 24;
    /// cubic interpolation of `r G(r)`).
    pub table_points_per_wavelength: f64,
    /// Green's function table: nodes per unit of `ln r` where that is the
    /// finer condition, i.e. node spacing at most `r / n` near the load
    /// (default 8).
    pub table_points_per_log_distance: f64,
    /// Fraction of the band below f_max with a cosine taper (default 0.2).
    pub taper_fraction: f64,
}

impl Default for MovingLoadOptions {
    fn default() -> Self {
        Self {
            tail_s: None,
            table_points_per_wavelength: 24.0,
            table_points_per_log_distance: 8.0,
            taper_fraction: 0.2,
        }
    }
}

/// [`receiver_velocities_with`] with default options.
pub fn receiver_velocities(
    ground: &LayeredGround,
    wheels: &WheelHistories,
    receivers: &[ReceiverSpec],
    dt_s: f64,
    f_max_hz: f64,
) -> Result<Vec<Trace>, LayeredError> {
    receiver_velocities_with(
        ground,
        wheels,
        receivers,
        dt_s,
        f_max_hz,
        &MovingLoadOptions::default(),
    )
}

fn smooth_len(n: usize) -> usize {
    let mut best = n.next_power_of_two();
    for m in [3usize, 5, 9, 15] {
        let mut p = m;
        while p < n {
            p *= 2;
        }
        best = best.min(p);
    }
    best
}

/// Map of the distance r to the table coordinate s (nodes at integer s):
/// `s = a r` beyond `r_c = b / a`, `s = b (1 + ln(r / r_c))` inside, with
/// `a` nodes per metre and `b` nodes per unit of ln r (continuous with its
/// slope at `r_c`).
#[derive(Debug, Clone, Copy)]
struct Grid {
    a: f64,
    b: f64,
    rc: f64,
}

impl Grid {
    fn new(a: f64, b: f64) -> Self {
        Self { a, b, rc: b / a }
    }
    fn s(&self, r: f64) -> f64 {
        if r >= self.rc {
            self.a * r
        } else {
            self.b * (1.0 + (r / self.rc).ln())
        }
    }
    fn r(&self, s: f64) -> f64 {
        if s >= self.b {
            s / self.a
        } else {
            self.rc * (s / self.b - 1.0).exp()
        }
    }
}

/// Cubic (4-point Lagrange) interpolation table of `r G(r)` in the grid
/// coordinate; node `i` (integer) at `r = grid.r(i)`.
struct Table {
    grid: Grid,
    i0: i64,
    rg: Vec<SurfaceGreen>,
}

impl Table {
    fn new(resp: &FrequencyResponse, grid: Grid, rmin: f64, rmax: f64) -> Self {
        let i0 = grid.s(rmin).floor() as i64 - 1;
        let i1 = grid.s(rmax).ceil() as i64 + 2;
        let rg = (i0..=i1)
            .map(|i| {
                let r = grid.r(i as f64);
                let g = resp.at(r);
                SurfaceGreen {
                    uz: g.uz * r,
                    ur: g.ur * r,
                }
            })
            .collect();
        Self { grid, i0, rg }
    }
    fn at(&self, r: f64) -> SurfaceGreen {
        let u = self.grid.s(r) - self.i0 as f64;
        let i = (u.floor() as isize).clamp(1, self.rg.len() as isize - 3) as usize;
        let t = u - i as f64;
        let w = [
            -t * (t - 1.0) * (t - 2.0) / 6.0,
            (t + 1.0) * (t - 1.0) * (t - 2.0) / 2.0,
            -(t + 1.0) * t * (t - 2.0) / 2.0,
            (t + 1.0) * t * (t - 1.0) / 6.0,
        ];
        let mut uz = Complex64::default();
        let mut ur = Complex64::default();
        for (q, wq) in w.iter().enumerate() {
            uz += self.rg[i - 1 + q].uz * wq;
            ur += self.rg[i - 1 + q].ur * wq;
        }
        SurfaceGreen {
            uz: uz / r,
            ur: ur / r,
        }
    }
}

/// Velocities (m/s; vx transverse, vy longitudinal, vz up) at surface
/// receivers under the wheel loads, sampled at the wheel-history instants
/// `n dt_s`. Returns the same [`Trace`] type as the finite-difference engine.
pub fn receiver_velocities_with(
    ground: &LayeredGround,
    wheels: &WheelHistories,
    receivers: &[ReceiverSpec],
    dt_s: f64,
    f_max_hz: f64,
    opts: &MovingLoadOptions,
) -> Result<Vec<Trace>, LayeredError> {
    let mut out = receiver_velocities_cases(
        ground,
        std::slice::from_ref(wheels),
        receivers,
        dt_s,
        f_max_hz,
        opts,
    )?;
    Ok(out.pop().unwrap_or_default())
}

fn check_case(c: usize, wheels: &WheelHistories) -> Result<usize, LayeredError> {
    if wheels.wheels.is_empty() {
        return Err(LayeredError::input(
            format!("cases[{c}].wheels"),
            "[]",
            "at least one wheel",
        ));
    }
    let nt = wheels.wheels[0].force_n.len();
    for (i, w) in wheels.wheels.iter().enumerate() {
        if w.force_n.len() != nt || w.x_m.len() != nt || w.y_m.len() != nt || nt == 0 {
            return Err(LayeredError::input(
                format!("cases[{c}].wheels[{i}]"),
                format!(
                    "{}/{}/{} samples",
                    w.x_m.len(),
                    w.y_m.len(),
                    w.force_n.len()
                ),
                format!("x_m, y_m, force_n all of the first wheel's length {nt} (> 0)"),
            ));
        }
        if w.x_m
            .iter()
            .chain(&w.y_m)
            .chain(&w.force_n)
            .any(|v| !v.is_finite())
        {
            return Err(LayeredError::input(
                format!("cases[{c}].wheels[{i}]"),
                "non-finite",
                "finite samples",
            ));
        }
    }
    Ok(nt)
}

/// One loaded sample of one wheel: sample index, force (N), and per
/// receiver the distance (m) and the unit vector from the load (x, y).
struct Loaded {
    n: usize,
    f: f64,
    geo: Vec<(f64, f64, f64)>,
}

/// [`receiver_velocities_with`] for several load cases (e.g. the passes of
/// a speed sweep) on the same ground and receivers: the thin-layer
/// eigenproblem and the Green's function table of each frequency are
/// computed once and used for every case, wheel, sample and receiver. All
/// cases share `dt_s`, `f_max_hz` and one FFT length (that of the longest
/// record plus the tail); each case's traces have its own record length.
/// Returns one `Vec<Trace>` per case, in order.
pub fn receiver_velocities_cases(
    ground: &LayeredGround,
    cases: &[WheelHistories],
    receivers: &[ReceiverSpec],
    dt_s: f64,
    f_max_hz: f64,
    opts: &MovingLoadOptions,
) -> Result<Vec<Vec<Trace>>, LayeredError> {
    let nts = check_inputs(cases, receivers, dt_s, f_max_hz, opts)?;
    let vs_min = ground.min_shear_speed();
    let loads = loaded_samples(cases, receivers);
    let nt_max = nts.iter().copied().max().unwrap_or(1);
    let band = Band::new(nt_max, loads.rmax, vs_min, dt_s, f_max_hz, opts)?;
    // Per frequency: velocity spectra (vx, vy, vz) per case and receiver.
    let spectra: Vec<Vec<Vec<[Complex64; 3]>>> = (1..=band.nf)
        .into_par_iter()
        .map(|m| spectra_at(ground, &loads, &band, vs_min, receivers.len(), opts, m))
        .collect::<Result<_, _>>()?;
    Ok(time_histories(&spectra, &nts, receivers, &band))
}

/// The checks of [`receiver_velocities_cases`]' arguments; the record
/// length (samples) of each case.
fn check_inputs(
    cases: &[WheelHistories],
    receivers: &[ReceiverSpec],
    dt_s: f64,
    f_max_hz: f64,
    opts: &MovingLoadOptions,
) -> Result<Vec<usize>, LayeredError> {
    if !(dt_s.is_finite() && dt_s > 0.0) {
        return Err(LayeredError::input(
            "dt_s",
            dt_s,
            "must be a finite number > 0",
        ));
    }
    if !(f_max_hz.is_finite() && f_max_hz > 0.0 && f_max_hz <= 0.5 / dt_s) {
        return Err(LayeredError::input(
            "f_max_hz",
            f_max_hz,
            format!("must be in (0, {}] (Nyquist)", 0.5 / dt_s),
        ));
    }
    if cases.is_empty() {
        return Err(LayeredError::input("cases", "[]", "at least one load case"));
    }
    check_options(opts)?;
    let nts: Vec<usize> = cases
        .iter()
        .enumerate()
        .map(|(c, w)| check_case(c, w))
        .collect::<Result<_, _>>()?;
    for r in receivers {
        if r.depth_m != 0.0 || !r.x_m.is_finite() || !r.y_m.is_finite() {
            return Err(LayeredError::input(
                format!("receiver '{}'", r.name),
                format!("({}, {}, depth {})", r.x_m, r.y_m, r.depth_m),
                "finite x, y on the surface (depth_m = 0)",
            ));
        }
    }
    Ok(nts)
}

/// The table densities and the taper fraction of the options (the tail is
/// checked once it is known).
fn check_options(opts: &MovingLoadOptions) -> Result<(), LayeredError> {
    for (name, v) in [
        (
            "table_points_per_wavelength",
            opts.table_points_per_wavelength,
        ),
        (
            "table_points_per_log_distance",
            opts.table_points_per_log_distance,
        ),
    ] {
        if !(v.is_finite() && v >= 4.0) {
            return Err(LayeredError::input(name, v, "must be a finite number >= 4"));
        }
    }
    if !(opts.taper_fraction.is_finite() && (0.0..=1.0).contains(&opts.taper_fraction)) {
        return Err(LayeredError::input(
            "taper_fraction",
            opts.taper_fraction,
            "must be in [0, 1]",
        ));
    }
    Ok(())
}

/// The loaded samples of every wheel of every case, with the range of
/// their distances (m) to the receivers.
struct LoadedSamples {
    /// Per case, its loaded samples in wheel and sample order.
    cases: Vec<Vec<Loaded>>,
    /// The shortest load-receiver distance (m).
    rmin: f64,
    /// The longest load-receiver distance (m).
    rmax: f64,
}

/// The samples with a non-zero force of every wheel of every case, with
/// their geometry to each receiver; distances of 1 m without any.
fn loaded_samples(cases: &[WheelHistories], receivers: &[ReceiverSpec]) -> LoadedSamples {
    let (mut rmin, mut rmax) = (f64::INFINITY, 0.0f64);
    let loaded: Vec<Vec<Loaded>> = cases
        .iter()
        .map(|case| {
            let mut v = Vec::new();
            for w in &case.wheels {
                for (n, &f) in w.force_n.iter().enumerate() {
                    if f == 0.0 {
                        continue;
                    }
                    let geo = receivers
                        .iter()
                        .map(|q| {
                            let (dx, dy) = (q.x_m - w.x_m[n], q.y_m - w.y_m[n]);
                            let r = dx.hypot(dy).max(1e-3);
                            rmin = rmin.min(r);
                            rmax = rmax.max(r);
                            (r, dx / r, dy / r)
                        })
                        .collect();
                    v.push(Loaded { n, f, geo });
                }
            }
            v
        })
        .collect();
    if !rmin.is_finite() {
        (rmin, rmax) = (1.0, 1.0);
    }
    LoadedSamples {
        cases: loaded,
        rmin,
        rmax,
    }
}

/// The frequencies computed: the FFT length, the spacing and count of the
/// frequencies up to `f_max_hz`, and where the taper starts.
struct Band {
    /// Sample interval (s).
    dt_s: f64,
    /// Highest frequency kept (Hz).
    f_max_hz: f64,
    /// FFT length: the longest record plus the tail.
    nfft: usize,
    /// Frequency spacing (Hz).
    df: f64,
    /// Frequencies computed, `m df` for m = 1..=nf.
    nf: usize,
    /// Start of the cosine taper (Hz).
    f_taper: f64,
}

impl Band {
    /// The band of records up to `nt_max` samples, padded by the tail
    /// (`opts.tail_s`, by default twice the travel time (s) of the farthest
    /// load-receiver distance `rmax` (m) at the slowest shear speed `vs_min`
    /// (m/s), plus 1 s).
    fn new(
        nt_max: usize,
        rmax: f64,
        vs_min: f64,
        dt_s: f64,
        f_max_hz: f64,
        opts: &MovingLoadOptions,
    ) -> Result<Self, LayeredError> {
        let tail = opts.tail_s.unwrap_or(2.0 * rmax / vs_min + 1.0);
        if !(tail.is_finite() && tail >= 0.0) {
            return Err(LayeredError::input(
                "tail_s",
                tail,
                "must be a finite number >= 0",
            ));
        }
        let nfft = smooth_len(nt_max + (tail / dt_s).ceil() as usize);
        let df = 1.0 / (nfft as f64 * dt_s);
        let nf = ((f_max_hz / df).floor() as usize).min(nfft / 2);
        let f_taper = (1.0 - opts.taper_fraction) * f_max_hz;
        Ok(Self {
            dt_s,
            f_max_hz,
            nfft,
            df,
            nf,
            f_taper,
        })
    }
}

/// The velocity spectra (vx, vy, vz) per case and receiver at the
/// frequency `m df`, tapered.
fn spectra_at(
    ground: &LayeredGround,
    loads: &LoadedSamples,
    band: &Band,
    vs_min: f64,
    nr: usize,
    opts: &MovingLoadOptions,
    m: usize,
) -> Result<Vec<Vec<[Complex64; 3]>>, LayeredError> {
    let (dt_s, f_max_hz, f_taper) = (band.dt_s, band.f_max_hz, band.f_taper);
    let f = m as f64 * band.df;
    let w = 2.0 * PI * f;
    let taper = if f <= f_taper {
        1.0
    } else {
        0.5 * (1.0 + (PI * (f - f_taper) / (f_max_hz - f_taper)).cos())
    };
    let resp: FrequencyResponse = ground.response(f)?;
    let grid = Grid::new(
        opts.table_points_per_wavelength * f / (0.85 * vs_min),
        opts.table_points_per_log_distance,
    );
    let table = Table::new(&resp, grid, loads.rmin, loads.rmax);
    let rot = Complex64::from_polar(1.0, -w * dt_s);
    let iw = Complex64::new(0.0, w * taper);
    let mut per_case = Vec::with_capacity(loads.cases.len());
    for samples in &loads.cases {
        per_case.push(case_spectrum(samples, &table, nr, w, dt_s, rot, iw));
    }
    Ok(per_case)
}

/// One case's velocity spectra at one frequency (`w` rad/s): the sum over
/// its loaded samples of force, phase `exp(-i w n dt)` (`rot` one sample's
/// step of it) and Green's function, times `iw` (`i w`, tapered).
fn case_spectrum(
    samples: &[Loaded],
    table: &Table,
    nr: usize,
    w: f64,
    dt_s: f64,
    rot: Complex64,
    iw: Complex64,
) -> Vec<[Complex64; 3]> {
    let mut out = vec![[Complex64::default(); 3]; nr];
    // exp(-i w n dt) by recurrence, re-anchored at every wheel.
    let mut last_n = usize::MAX;
    let mut ph = Complex64::default();
    for s in samples {
        ph = if s.n == last_n.wrapping_add(1) {
            ph * rot
        } else {
            Complex64::from_polar(1.0, -w * dt_s * s.n as f64)
        };
        last_n = s.n;
        let fp = ph * s.f;
        for (o, &(r, ex, ey)) in out.iter_mut().zip(&s.geo) {
            let g = table.at(r);
            let gr = fp * g.ur;
            o[0] += gr * ex;
            o[1] += gr * ey;
            o[2] += fp * g.uz;
        }
    }
    for o in &mut out {
        for c in o.iter_mut() {
            *c *= iw;
        }
    }
    out
}

/// The receivers' velocity histories of every case (`nts` samples each)
/// from the spectra, by inverse FFT.
fn time_histories(
    spectra: &[Vec<Vec<[Complex64; 3]>>],
    nts: &[usize],
    receivers: &[ReceiverSpec],
    band: &Band,
) -> Vec<Vec<Trace>> {
    let (nfft, dt_s) = (band.nfft, band.dt_s);
    let mut planner = FftPlanner::<f64>::new();
    let ifft = planner.plan_fft_inverse(nfft);
    let mut all = Vec::with_capacity(nts.len());
    let mut buf = vec![Complex64::default(); nfft];
    for (c, &nt) in nts.iter().enumerate() {
        let time_s: Vec<f64> = (0..nt).map(|n| n as f64 * dt_s).collect();
        let mut traces = Vec::with_capacity(receivers.len());
        for (iq, q) in receivers.iter().enumerate() {
            let mut comps: [Vec<f64>; 3] = Default::default();
            for (k, comp) in comps.iter_mut().enumerate() {
                let line = spectra.iter().map(|at_f| at_f[c][iq][k]);
                *comp = inverse(line, nt, ifft.as_ref(), &mut buf);
            }
            let [vx, vy, vz] = comps;
            traces.push(Trace {
                name: q.name.clone(),
                x_m: q.x_m,
                y_m: q.y_m,
                depth_m: 0.0,
                time_s: time_s.clone(),
                vx,
                vy,
                vz,
            });
        }
        all.push(traces);
    }
    all
}

/// The first `nt` samples of the real signal whose spectrum at the
/// frequencies m = 1, 2, ... is `line` (zero elsewhere, Hermitian), by the
/// inverse FFT `ifft` in `buf`.
fn inverse(
    line: impl Iterator<Item = Complex64>,
    nt: usize,
    ifft: &dyn rustfft::Fft<f64>,
    buf: &mut [Complex64],
) -> Vec<f64> {
    let nfft = buf.len();
    buf.fill(Complex64::default());
    for (m, v) in (1..).zip(line) {
        buf[m] = v;
        if nfft - m != m {
            buf[nfft - m] = v.conj();
        }
    }
    ifft.process(buf);
    buf[..nt].iter().map(|v| v.re / nfft as f64).collect()
}
